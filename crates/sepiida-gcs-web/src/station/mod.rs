//! The station: the one MAVLink session with the vehicle, as a task on the async runtime.
//!
//! It owns the UDP socket and the [`GroundLink`], sends our heartbeat, turns telemetry into
//! plot rows and state snapshots for the browsers, and runs the link crate's exchanges that
//! the HTTP handlers ask for. Exchanges run in lanes, one at a time per lane and the lanes
//! side by side, so that an abort never waits behind a log download or a parameter set
//! that is retrying: [`Lane::Abort`] holds nothing else.
//!
//! Cut by job: this module runs the session and the lanes; `browser` is what the browsers
//! get (plot rows, texts, the state snapshot); `telemetry` turns the vehicle's frames into
//! those; `quality` judges the link from the vehicle's sequence numbers.

mod browser;
mod quality;
mod telemetry;

use std::collections::VecDeque;
use std::io::ErrorKind;
use std::net::SocketAddr;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use sepiida_link::mavlink::dialects::common::MavMessage;
use sepiida_link::{
    Exchange, GcsError, GliderMode, GroundConfig, GroundLink, Inbox, Retry, SigningSetup,
    StatusText, Target,
};
use tokio::net::UdpSocket;
use tokio::sync::{broadcast, mpsc, oneshot};

pub use browser::{
    LinkQuality, Row, Snapshot, TextItem, is_error, round, signature_unix_ms, unix_ms,
};
use quality::Quality;
use telemetry::Named;

/// What the station asks of the kernel for the link's receive buffer.
const RECEIVE_BUFFER_BYTES: usize = 1 << 20;
/// How often the exchanges are stepped when nothing arrives (their retries keep time).
const TICK: Duration = Duration::from_millis(20);
/// Plot rows kept for a browser that connects late: 30 min at the 10 Hz attitude rate.
pub const HISTORY_ROWS: usize = 18_000;
/// STATUSTEXTs kept for a browser that connects late.
pub const TEXTS_KEPT: usize = 200;
/// Jobs waiting per lane; more are refused (busy) rather than queued without bound.
const LANE_QUEUE: usize = 8;
/// How often a state snapshot goes to the browsers.
const STATE_PERIOD_S: f64 = 0.5;
/// Link quality is judged over this window.
const QUALITY_WINDOW_S: f64 = 10.0;
/// No heartbeat for this long: the link is shown as lost.
pub const LINK_LOST_S: f64 = 3.0;

/// Where exchanges run; one exchange at a time per lane.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lane {
    /// Aborts only: never behind anything.
    Abort,
    /// Mission start and stop.
    Command,
    /// Parameter list and sets.
    Param,
    /// MAVLink FTP: mission upload and download, log listing and download (the vehicle
    /// serves one FTP session at a time).
    Ftp,
}

const LANES: [Lane; 4] = [Lane::Abort, Lane::Command, Lane::Param, Lane::Ftp];

impl Lane {
    fn index(self) -> usize {
        match self {
            Lane::Abort => 0,
            Lane::Command => 1,
            Lane::Param => 2,
            Lane::Ftp => 3,
        }
    }
}

/// What an exchange ended with, and the STATUSTEXTs that came while it ran (the vehicle's
/// reasons for a refusal come as texts).
pub struct Outcome<E: Exchange> {
    /// The exchange's result.
    pub result: Result<E::Output, GcsError>,
    /// Texts received while it ran.
    pub texts: Vec<StatusText>,
    /// The exchange, handed back (a failed download still holds what it received).
    pub exchange: E,
}

/// Why a job could not be run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum JobError {
    /// The lane's queue is full.
    #[error("the ground station is busy with earlier requests; try again")]
    Busy,
    /// The station task has stopped.
    #[error("the ground station's link task has stopped")]
    Gone,
}

/// A running exchange, type-erased so that the lanes can hold any of them.
trait Job: Send {
    /// Advance; true once finished (the reply has been sent).
    fn step(&mut self, now_s: f64, inbox: &Inbox, out: &mut Vec<MavMessage>) -> bool;
}

/// Called after every step of an exchange (a download's progress).
pub type OnStep<E> = Box<dyn FnMut(&E) + Send>;

struct Pending<E: Exchange> {
    exchange: Option<E>,
    texts: Vec<StatusText>,
    reply: Option<oneshot::Sender<Outcome<E>>>,
    on_step: Option<OnStep<E>>,
}

impl<E> Job for Pending<E>
where
    E: Exchange + Send,
    E::Output: Send,
{
    fn step(&mut self, now_s: f64, inbox: &Inbox, out: &mut Vec<MavMessage>) -> bool {
        let Some(exchange) = self.exchange.as_mut() else {
            return true;
        };
        self.texts.extend(inbox.texts.iter().cloned());
        let done = exchange.step(now_s, inbox, out);
        if let Some(f) = self.on_step.as_mut() {
            f(exchange);
        }
        match done {
            None => false,
            Some(result) => {
                if let (Some(tx), Some(exchange)) = (self.reply.take(), self.exchange.take()) {
                    // A browser that went away does not stop the exchange; nobody reads it.
                    let _ = tx.send(Outcome {
                        result,
                        texts: std::mem::take(&mut self.texts),
                        exchange,
                    });
                }
                true
            }
        }
    }
}

/// State shared by the station task and the handlers.
#[derive(Debug, Default)]
pub struct SharedState {
    /// Plot rows, oldest first.
    pub history: VecDeque<Row>,
    /// STATUSTEXTs, oldest first.
    pub texts: VecDeque<TextItem>,
    /// The latest snapshot.
    pub snapshot: Snapshot,
    /// The last ATTITUDE's vehicle time and when it came (station clock, s).
    pub last_attitude: Option<(f64, f64)>,
}

/// The station's side of everything, shared with the handlers.
#[derive(Debug)]
pub struct Shared {
    state: Mutex<SharedState>,
    /// Every message to the browsers (JSON text), fanned out by the WebSocket handlers.
    pub events: broadcast::Sender<Arc<str>>,
    started: Instant,
    /// The vehicle's address.
    pub vehicle: SocketAddr,
    /// Whether we sign.
    pub signing: bool,
}

impl Shared {
    /// The state, for a moment (never held across an await).
    pub fn lock(&self) -> MutexGuard<'_, SharedState> {
        // A panic elsewhere while holding it leaves data that is still worth showing.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Seconds since the station started: the clock the exchanges run on.
    pub fn now(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// The vehicle's clock now, extrapolated from the last ATTITUDE.
    pub fn vehicle_now_s(&self) -> Option<f64> {
        let now = self.now();
        self.lock().last_attitude.map(|(vt, at)| vt + (now - at))
    }

    /// Send a message to every browser (none connected is fine).
    pub fn publish(&self, json: String) {
        let _ = self.events.send(Arc::from(json));
    }
}

/// The handlers' end: queue exchanges, read the shared state.
#[derive(Clone)]
pub struct Station {
    tx: mpsc::Sender<(Lane, String, Box<dyn Job>)>,
    /// State shared with the task.
    pub shared: Arc<Shared>,
    /// Whom exchanges address.
    pub target: Target,
    /// Wait per try and tries.
    pub retry: Retry,
}

impl std::fmt::Debug for Station {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Station")
            .field("vehicle", &self.shared.vehicle)
            .finish()
    }
}

impl Station {
    /// Run `exchange` in `lane`; `what` names it in the busy list.
    pub async fn run<E>(&self, lane: Lane, what: &str, exchange: E) -> Result<Outcome<E>, JobError>
    where
        E: Exchange + Send + 'static,
        E::Output: Send + 'static,
    {
        self.run_with(lane, what, exchange, None).await
    }

    /// As [`Station::run`], calling `on_step` after every step.
    pub async fn run_with<E>(
        &self,
        lane: Lane,
        what: &str,
        exchange: E,
        on_step: Option<OnStep<E>>,
    ) -> Result<Outcome<E>, JobError>
    where
        E: Exchange + Send + 'static,
        E::Output: Send + 'static,
    {
        let (tx, rx) = oneshot::channel();
        let job = Pending {
            exchange: Some(exchange),
            texts: Vec::new(),
            reply: Some(tx),
            on_step,
        };
        self.tx
            .try_send((lane, what.to_string(), Box::new(job)))
            .map_err(|e| match e {
                mpsc::error::TrySendError::Full(_) => JobError::Busy,
                mpsc::error::TrySendError::Closed(_) => JobError::Gone,
            })?;
        rx.await.map_err(|_| JobError::Busy)
    }
}

/// How to reach the vehicle.
#[derive(Debug, Clone)]
pub struct LinkConfig {
    /// The vehicle's address.
    pub vehicle: SocketAddr,
    /// Our UDP address (port 0: any).
    pub listen: SocketAddr,
    /// Signing, with our clock.
    pub signing: Option<SigningSetup>,
    /// Wait per try and tries.
    pub retry: Retry,
}

/// Bind the socket and start the task on the current runtime.
pub async fn start(cfg: LinkConfig) -> std::io::Result<Station> {
    let socket = UdpSocket::bind(cfg.listen).await?;
    // The vehicle answers a parameter list or an FTP burst in one control cycle. With the
    // kernel's default buffer (208 KiB, some 160 small datagrams on Linux) a station that is
    // not scheduled for a few tens of ms loses frames: seen as 23 % loss after one parameter
    // read on a loaded machine, the kernel's drop counter for the socket agreeing. 1 MiB
    // holds several bursts; the kernel caps it at its rmem_max, which is not an error.
    let _ = socket2::SockRef::from(&socket).set_recv_buffer_size(RECEIVE_BUFFER_BYTES);
    // Connected: the kernel keeps datagrams from anyone but the vehicle away, and reports
    // a closed port.
    socket.connect(cfg.vehicle).await?;
    let signing = cfg.signing.is_some();
    let ground = GroundLink::new(GroundConfig {
        signing: cfg.signing,
        ..GroundConfig::default()
    });
    let target = ground.target();
    let (events, _) = broadcast::channel(1024);
    let shared = Arc::new(Shared {
        state: Mutex::new(SharedState::default()),
        events,
        started: Instant::now(),
        vehicle: cfg.vehicle,
        signing,
    });
    let (tx, rx) = mpsc::channel(4 * LANE_QUEUE);
    let task = Task {
        socket,
        ground,
        shared: shared.clone(),
        rx,
        inbox: Inbox::default(),
        lanes: LANES.map(|_| LaneState::default()),
        partial: Row::default(),
        quality: Quality::default(),
        port_closed: false,
        next_state_s: 0.0,
        mode: None,
        named: Named::default(),
    };
    tokio::spawn(task.run());
    Ok(Station {
        tx,
        shared,
        target,
        retry: cfg.retry,
    })
}

#[derive(Default)]
struct LaneState {
    active: Option<(String, Box<dyn Job>)>,
    queue: VecDeque<(String, Box<dyn Job>)>,
}

struct Task {
    socket: UdpSocket,
    ground: GroundLink,
    shared: Arc<Shared>,
    rx: mpsc::Receiver<(Lane, String, Box<dyn Job>)>,
    inbox: Inbox,
    lanes: [LaneState; 4],
    partial: Row,
    quality: Quality,
    port_closed: bool,
    next_state_s: f64,
    mode: Option<GliderMode>,
    named: Named,
}

impl Task {
    async fn run(mut self) {
        let mut buf = vec![0u8; 4096];
        let mut tick = tokio::time::interval(TICK);
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        let mut out = Vec::new();
        loop {
            tokio::select! {
                r = self.socket.recv(&mut buf) => match r {
                    Ok(n) => {
                        self.port_closed = false;
                        let now = self.shared.now();
                        let from = (self.inbox.frames.len(), self.inbox.texts.len());
                        self.ground.receive(now, &buf[..n], &mut self.inbox);
                        self.note(now, from.0, from.1);
                    }
                    Err(e) if e.kind() == ErrorKind::ConnectionRefused => self.port_closed = true,
                    // Any other receive error is the next receive's problem.
                    Err(_) => {}
                },
                job = self.rx.recv() => match job {
                    Some((lane, what, job)) => self.enqueue(lane, what, job),
                    // Every handle is gone: the server has stopped.
                    None => return,
                },
                _ = tick.tick() => {}
            }
            let now = self.shared.now();
            self.step_lanes(now, &mut out);
            if let Some(hb) = self.ground.heartbeat_due(now) {
                self.send(now, &hb).await;
            }
            let msgs = std::mem::take(&mut out);
            for m in &msgs {
                self.send(now, m).await;
            }
            // The allocation is kept for the next round.
            out = msgs;
            out.clear();
            if now >= self.next_state_s {
                self.next_state_s = now + STATE_PERIOD_S;
                self.publish_state(now);
            }
        }
    }

    async fn send(&mut self, now: f64, m: &MavMessage) {
        let bytes = self.ground.encode(now, m);
        // A lost datagram is what the exchanges' retries are for.
        if let Err(e) = self.socket.send(&bytes).await
            && e.kind() == ErrorKind::ConnectionRefused
        {
            self.port_closed = true;
        }
    }

    fn enqueue(&mut self, lane: Lane, what: String, job: Box<dyn Job>) {
        let l = &mut self.lanes[lane.index()];
        if l.queue.len() >= LANE_QUEUE {
            // Dropping the job drops its reply sender: the handler sees Busy.
            return;
        }
        l.queue.push_back((what, job));
    }

    /// Step every lane's active exchange with what came in, start queued ones, clear the
    /// inbox (each exchange sees each frame once).
    fn step_lanes(&mut self, now: f64, out: &mut Vec<MavMessage>) {
        let empty = Inbox::default();
        for l in &mut self.lanes {
            if let Some((_, job)) = l.active.as_mut()
                && job.step(now, &self.inbox, out)
            {
                l.active = None;
            }
            // A job that finishes at once lets the next one start in the same round.
            while l.active.is_none() {
                let Some((what, mut job)) = l.queue.pop_front() else {
                    break;
                };
                if !job.step(now, &empty, out) {
                    l.active = Some((what, job));
                }
            }
        }
        self.inbox.clear();
    }
}
