//! The station: the one MAVLink session with the vehicle, as a task on the async runtime.
//!
//! It owns the UDP socket and the [`GroundLink`], sends our heartbeat, turns telemetry into
//! plot rows and state snapshots for the browsers, and runs the link crate's exchanges that
//! the HTTP handlers ask for. Exchanges run in lanes, one at a time per lane and the lanes
//! side by side, so that an abort never waits behind a log download or a parameter set
//! that is retrying: [`Lane::Abort`] holds nothing else.

use std::collections::VecDeque;
use std::io::ErrorKind;
use std::net::SocketAddr;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use sepiida_fsw::ModeKind;
use sepiida_link::mapping;
use sepiida_link::mavlink::dialects::common::{MavMessage, MavSeverity};
use sepiida_link::signing::{EPOCH_2015_UNIX_S, TICKS_PER_S};
use sepiida_link::{
    Exchange, GcsError, GliderMode, GroundConfig, GroundLink, Inbox, LinkStats, Retry,
    SigningSetup, StatusText, Target,
};
use serde::Serialize;
use tokio::net::UdpSocket;
use tokio::sync::{broadcast, mpsc, oneshot};

/// How often the exchanges are stepped when nothing arrives (their retries keep time).
/// What the station asks of the kernel for the link's receive buffer.
const RECEIVE_BUFFER_BYTES: usize = 1 << 20;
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

/// One plot row: the vehicle's time and whatever arrived since the row before (None for
/// what did not: depth comes at 2 Hz, pitch at 10 Hz).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Row {
    /// Vehicle time (s, flight-software clock, from ATTITUDE time_boot_ms).
    pub t_s: f64,
    /// Depth (m, positive down).
    pub depth_m: Option<f64>,
    /// Pitch (deg, nose up).
    pub pitch_deg: Option<f64>,
    /// Pitch reference (deg), while a pitch controller runs.
    pub pitch_ref_deg: Option<f64>,
    /// Movable-mass position (cm).
    pub mass_cm: Option<f64>,
    /// Movable-mass command (cm).
    pub mass_cmd_cm: Option<f64>,
    /// Bladder volume (cm³).
    pub bladder_cm3: Option<f64>,
    /// Bladder command (cm³).
    pub bladder_cmd_cm3: Option<f64>,
    /// Battery (V).
    pub battery_v: Option<f64>,
    /// When the station received the row's ATTITUDE (Unix ms).
    pub rx_unix_ms: f64,
    /// When the vehicle signed it (Unix ms, from the MAVLink 2 signature timestamp): only
    /// with signing on.
    pub vehicle_unix_ms: Option<f64>,
}

impl Serialize for Row {
    /// A compact array (the browser's plots take columns): `[t, depth, pitch, pitch_ref,
    /// mass, mass_cmd, bladder, bladder_cmd, battery, rx_ms, vehicle_ms]`.
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        (
            round(self.t_s, 3),
            self.depth_m.map(|v| round(v, 3)),
            self.pitch_deg.map(|v| round(v, 2)),
            self.pitch_ref_deg.map(|v| round(v, 2)),
            self.mass_cm.map(|v| round(v, 3)),
            self.mass_cmd_cm.map(|v| round(v, 3)),
            self.bladder_cm3.map(|v| round(v, 2)),
            self.bladder_cmd_cm3.map(|v| round(v, 2)),
            self.battery_v.map(|v| round(v, 3)),
            round(self.rx_unix_ms, 1),
            self.vehicle_unix_ms.map(|v| round(v, 1)),
        )
            .serialize(s)
    }
}

/// `x` to `digits` decimals: what a plot can show, in fewer bytes.
pub fn round(x: f64, digits: i32) -> f64 {
    let k = 10f64.powi(digits);
    (x * k).round() / k
}

/// A STATUSTEXT as the browsers get it.
#[derive(Debug, Clone, Serialize)]
pub struct TextItem {
    /// Severity name (EMERGENCY … DEBUG).
    pub severity: &'static str,
    /// MAVLink severity number (0 worst).
    pub level: u8,
    /// The text.
    pub text: String,
    /// An abort (EMERGENCY, or the vehicle's `ABORT …` texts).
    pub abort: bool,
    /// Errors and worse.
    pub error: bool,
    /// Vehicle time when it came (s), if telemetry had come by then.
    pub vehicle_t_s: Option<f64>,
    /// When it came (Unix ms).
    pub unix_ms: f64,
}

fn severity_name(s: MavSeverity) -> &'static str {
    use MavSeverity::*;
    match s {
        MAV_SEVERITY_EMERGENCY => "EMERGENCY",
        MAV_SEVERITY_ALERT => "ALERT",
        MAV_SEVERITY_CRITICAL => "CRITICAL",
        MAV_SEVERITY_ERROR => "ERROR",
        MAV_SEVERITY_WARNING => "WARNING",
        MAV_SEVERITY_NOTICE => "NOTICE",
        MAV_SEVERITY_INFO => "INFO",
        MAV_SEVERITY_DEBUG => "DEBUG",
    }
}

/// True for errors and worse: refusals, faults, aborts.
pub fn is_error(t: &StatusText) -> bool {
    (t.severity as u8) <= MavSeverity::MAV_SEVERITY_ERROR as u8
}

impl TextItem {
    fn new(t: &StatusText, vehicle_t_s: Option<f64>) -> Self {
        Self {
            severity: severity_name(t.severity),
            level: t.severity as u8,
            abort: mapping::is_abort_text(t.severity, &t.text),
            error: is_error(t),
            text: t.text.clone(),
            vehicle_t_s,
            unix_ms: unix_ms(),
        }
    }
}

/// The link counters and what they mean for the operator.
#[derive(Debug, Clone, Default, Serialize)]
pub struct LinkQuality {
    /// A heartbeat came within [`LINK_LOST_S`].
    pub ok: bool,
    /// Seconds since the last heartbeat (None: never).
    pub heartbeat_age_s: Option<f64>,
    /// Frames lost over the last 10 s, from gaps in the vehicle's sequence numbers (%).
    pub loss_pct: f64,
    /// Frames received per second over the last 10 s.
    pub frames_per_s: f64,
    /// Frames with a bad CRC, ever.
    pub crc_errors: u64,
    /// Frames signed with another key, ever.
    pub bad_signatures: u64,
    /// Replayed or stale signed frames, ever.
    pub replayed: u64,
    /// Frames that did not decode, ever.
    pub malformed: u64,
    /// The operating system said nothing listens at the vehicle's address.
    pub port_closed: bool,
}

/// Everything the top bar of the page shows, sent twice a second.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Snapshot {
    /// Mode (written IDLE, MISSION, COMPLETE, ABORT, SURFACED), None before a heartbeat.
    pub mode: Option<ModeKind>,
    /// Armed (driving its actuators).
    pub armed: bool,
    /// Link quality.
    pub link: LinkQuality,
    /// Pitch sensors (gyro and accelerometer) healthy.
    pub pitch_healthy: Option<bool>,
    /// Pressure sensor healthy.
    pub depth_healthy: Option<bool>,
    /// Battery (V).
    pub battery_v: Option<f64>,
    /// Depth (m).
    pub depth_m: Option<f64>,
    /// Pitch (deg).
    pub pitch_deg: Option<f64>,
    /// Mission step, None when no mission runs.
    pub step: Option<u32>,
    /// Control deadlines the vehicle missed.
    pub missed: Option<u32>,
    /// Vehicle time now (s), extrapolated from the last ATTITUDE.
    pub vehicle_t_s: Option<f64>,
    /// Vehicle time at which the running (or last) mission started (s).
    pub mission_start_t_s: Option<f64>,
    /// Vehicle time at which the last mission left MISSION (complete, aborted, stopped);
    /// None while it runs. The page draws the prediction only up to here: after an abort
    /// the vehicle is not going where the mission would have taken it.
    pub mission_end_t_s: Option<f64>,
    /// What each lane is doing (e.g. "download of /logs/flight-1.mcap").
    pub busy: Vec<String>,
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

/// Frames received and lost, per second, for the last [`QUALITY_WINDOW_S`].
#[derive(Default)]
struct Quality {
    last_seq: Option<u8>,
    buckets: VecDeque<(i64, u64, u64)>,
}

impl Quality {
    fn frame(&mut self, now_s: f64, seq: u8) {
        let lost = match self.last_seq {
            // A gap of more than half the sequence space is a restart or reordering, not
            // 200 lost frames.
            Some(last) => match seq.wrapping_sub(last.wrapping_add(1)) {
                g if g < 128 => g as u64,
                _ => 0,
            },
            None => 0,
        };
        self.last_seq = Some(seq);
        let second = now_s.floor() as i64;
        match self.buckets.back_mut() {
            Some(b) if b.0 == second => {
                b.1 += 1;
                b.2 += lost;
            }
            _ => self.buckets.push_back((second, 1, lost)),
        }
        self.trim(now_s);
    }

    fn trim(&mut self, now_s: f64) {
        let oldest = (now_s - QUALITY_WINDOW_S).floor() as i64;
        while self.buckets.front().is_some_and(|b| b.0 < oldest) {
            self.buckets.pop_front();
        }
    }

    /// (frames per second, loss in %).
    fn judge(&mut self, now_s: f64) -> (f64, f64) {
        self.trim(now_s);
        let (got, lost) = self
            .buckets
            .iter()
            .fold((0, 0), |(g, l), b| (g + b.1, l + b.2));
        let loss = if got + lost == 0 {
            0.0
        } else {
            100.0 * lost as f64 / (got + lost) as f64
        };
        (got as f64 / QUALITY_WINDOW_S, loss)
    }
}

/// The named values the station keeps between rows.
#[derive(Default)]
struct Named {
    step: Option<u32>,
    missed: Option<u32>,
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

    /// Telemetry and texts from the frames `from..` of the inbox.
    fn note(&mut self, now: f64, from: usize, texts_from: usize) {
        let rx_ms = unix_ms();
        let mut rows = Vec::new();
        let mut mode_changed = None;
        for f in &self.inbox.frames[from..] {
            self.quality.frame(now, f.header.sequence);
            let p = &mut self.partial;
            match &f.message {
                MavMessage::ATTITUDE(a) => {
                    p.t_s = a.time_boot_ms as f64 / 1000.0;
                    p.pitch_deg = Some((a.pitch as f64).to_degrees());
                    p.rx_unix_ms = rx_ms;
                    p.vehicle_unix_ms = f.signature.map(|(_, ticks)| signature_unix_ms(ticks));
                    rows.push(*p);
                    *p = Row::default();
                    let mut s = self.shared.lock();
                    s.last_attitude = Some((a.time_boot_ms as f64 / 1000.0, now));
                }
                MavMessage::VFR_HUD(v) => p.depth_m = Some(-v.alt as f64),
                MavMessage::SYS_STATUS(s) if s.voltage_battery != u16::MAX => {
                    p.battery_v = Some(s.voltage_battery as f64 / 1000.0)
                }
                MavMessage::NAMED_VALUE_FLOAT(n) => {
                    let name = sepiida_link::mapping::text_of(&n.name);
                    let v = Some(n.value as f64);
                    match name.as_str() {
                        "MASS_CM" => p.mass_cm = v,
                        "MASS_CMD" => p.mass_cmd_cm = v,
                        "BLAD_CM3" => p.bladder_cm3 = v,
                        "BLAD_CMD" => p.bladder_cmd_cm3 = v,
                        "PIT_REF" => p.pitch_ref_deg = v,
                        "STEP" => self.named.step = (n.value >= 0.0).then_some(n.value as u32),
                        "MISSED" => self.named.missed = Some(n.value.max(0.0) as u32),
                        _ => {}
                    }
                }
                MavMessage::HEARTBEAT(_) => {
                    let mode = self.ground.view().mode;
                    if mode != self.mode {
                        mode_changed = Some((self.mode, mode));
                        self.mode = mode;
                    }
                }
                _ => {}
            }
        }
        let vt = self.shared.vehicle_now_s();
        let texts: Vec<TextItem> = self.inbox.texts[texts_from..]
            .iter()
            .map(|t| TextItem::new(t, vt))
            .collect();
        if let Some((_, Some(GliderMode::Mission))) = mode_changed {
            // The start command's ACK sets the start precisely when it came from us; a
            // mission started by another station shows here, within a heartbeat (1 s).
            let mut s = self.shared.lock();
            let stale = match (s.snapshot.mission_start_t_s, vt) {
                (Some(start), Some(vt)) => vt - start > 5.0,
                _ => true,
            };
            if stale {
                s.snapshot.mission_start_t_s = vt;
            }
            s.snapshot.mission_end_t_s = None;
        }
        // Any mode but MISSION ends the mission, also when its MISSION heartbeat was never
        // seen (an abort within a second of the start).
        if let Some((_, new)) = mode_changed
            && new != Some(GliderMode::Mission)
        {
            let mut s = self.shared.lock();
            if s.snapshot.mission_end_t_s.is_none() {
                s.snapshot.mission_end_t_s = vt;
            }
        }
        {
            let mut s = self.shared.lock();
            for r in &rows {
                if s.history.len() >= HISTORY_ROWS {
                    s.history.pop_front();
                }
                s.history.push_back(*r);
            }
            for t in &texts {
                if s.texts.len() >= TEXTS_KEPT {
                    s.texts.pop_front();
                }
                s.texts.push_back(t.clone());
            }
        }
        if !rows.is_empty() {
            self.shared
                .publish(serde_json::json!({"type": "rows", "rows": rows}).to_string());
        }
        for t in texts {
            self.shared
                .publish(serde_json::json!({"type": "text", "text": t}).to_string());
        }
        if mode_changed.is_some() {
            self.publish_state(now);
        }
    }

    fn publish_state(&mut self, now: f64) {
        let v = self.ground.view();
        let stats: LinkStats = self.ground.stats();
        let (frames_per_s, loss_pct) = self.quality.judge(now);
        let age = v.last_heartbeat_s.map(|h| round(now - h, 2));
        let busy: Vec<String> = self
            .lanes
            .iter()
            .filter_map(|l| l.active.as_ref().map(|(w, _)| w.clone()))
            .collect();
        let vt = self.shared.vehicle_now_s().map(|t| round(t, 2));
        let snap = {
            let mut s = self.shared.lock();
            s.snapshot = Snapshot {
                mode: v.mode.map(GliderMode::kind),
                armed: v.armed,
                link: LinkQuality {
                    ok: age.is_some_and(|a| a < LINK_LOST_S),
                    heartbeat_age_s: age,
                    loss_pct: round(loss_pct, 1),
                    frames_per_s: round(frames_per_s, 1),
                    crc_errors: stats.crc_errors,
                    bad_signatures: stats.bad_signatures,
                    replayed: stats.replayed,
                    malformed: stats.malformed,
                    port_closed: self.port_closed,
                },
                pitch_healthy: v.pitch_healthy,
                depth_healthy: v.depth_healthy,
                battery_v: v.battery_v,
                depth_m: v.depth_m.map(|d| round(d, 2)),
                pitch_deg: v.pitch_rad.map(|p| round(p.to_degrees(), 1)),
                step: self.named.step,
                missed: self.named.missed,
                vehicle_t_s: vt,
                mission_start_t_s: s.snapshot.mission_start_t_s,
                mission_end_t_s: s.snapshot.mission_end_t_s,
                busy,
            };
            s.snapshot.clone()
        };
        self.shared
            .publish(serde_json::json!({"type": "state", "state": snap}).to_string());
    }
}

/// Now, in Unix milliseconds.
pub fn unix_ms() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64() * 1000.0)
}

/// A MAVLink 2 signature timestamp (10 µs ticks since 2015-01-01) in Unix milliseconds.
pub fn signature_unix_ms(ticks: u64) -> f64 {
    (EPOCH_2015_UNIX_S as f64 + ticks as f64 / TICKS_PER_S) * 1000.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sequence_gaps_count_as_loss() {
        let mut q = Quality::default();
        for (i, seq) in [0u8, 1, 2, 5, 6].into_iter().enumerate() {
            q.frame(100.0 + i as f64 * 0.1, seq);
        }
        let (fps, loss) = q.judge(100.5);
        // 5 received, 2 lost (3 and 4).
        assert!((loss - 100.0 * 2.0 / 7.0).abs() < 1e-9, "{loss}");
        assert!((fps - 0.5).abs() < 1e-9, "{fps}");
        // Wrapping is not loss; a big jump back (a restart) is not either.
        q.frame(100.6, 7);
        q.frame(100.7, 3);
        assert!((q.judge(100.8).1 - 100.0 * 2.0 / 9.0).abs() < 1e-9);
        // Old seconds fall out of the window.
        assert_eq!(q.judge(200.0), (0.0, 0.0));
    }

    #[test]
    fn signature_time_is_unix_time() {
        // 2015-01-01 plus one second.
        assert_eq!(signature_unix_ms(100_000), 1_420_070_401_000.0);
    }

    #[test]
    fn rows_are_compact_arrays() {
        let r = Row {
            t_s: 1.23456,
            pitch_deg: Some(-1.23456),
            rx_unix_ms: 5.0,
            ..Row::default()
        };
        assert_eq!(
            serde_json::to_string(&r).unwrap(),
            "[1.235,null,-1.23,null,null,null,null,null,null,5.0,null]"
        );
    }
}
