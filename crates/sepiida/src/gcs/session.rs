//! One ground-station session over UDP: the socket, the clock, and the loop that drives
//! the link crate's exchanges (the loop `sepiida_link::ground` documents).

use std::io::ErrorKind;
use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::path::Path;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use anyhow::{Context, anyhow};
use sepiida_link::mavlink::dialects::common::MavMessage;
use sepiida_link::{
    Exchange, GcsError, GroundConfig, GroundLink, Inbox, LinkStats, Retry, SignatureClock,
    SigningKey, SigningSetup, StatusText, Target, VehicleView,
};

use super::Fail;

/// How long one receive wait lasts: short enough that retries and heartbeats keep their
/// schedule, long enough not to spin.
const POLL: Duration = Duration::from_millis(20);

/// What the session was asked to connect to.
#[derive(Debug, Clone)]
pub struct Endpoints {
    /// The vehicle (`--vehicle`).
    pub vehicle: String,
    /// Our local address (`--listen`).
    pub listen: String,
    /// The signing key file (`--key`).
    pub key: Option<std::path::PathBuf>,
    /// Wait per try and tries (`--timeout`, `--retries`).
    pub retry: Retry,
}

impl Endpoints {
    /// `--listen` parsed, and `--vehicle` resolved to an address of the same family.
    pub fn addresses(&self) -> Result<(SocketAddr, SocketAddr), Fail> {
        let listen: SocketAddr = self
            .listen
            .parse()
            .with_context(|| {
                format!(
                    "--listen {}: not an address such as 127.0.0.1:0",
                    self.listen
                )
            })
            .map_err(Fail::bad_input)?;
        // A name may resolve to several addresses; take one of the family we listen on, so
        // that `localhost` works with the default 127.0.0.1 listen address.
        let vehicle = self
            .vehicle
            .to_socket_addrs()
            .with_context(|| format!("--vehicle {}: not an address", self.vehicle))
            .map_err(Fail::bad_input)?
            .find(|a| a.is_ipv4() == listen.is_ipv4())
            .ok_or_else(|| {
                anyhow!(
                    "--vehicle {} has no {} address to reach from --listen {listen}",
                    self.vehicle,
                    if listen.is_ipv4() { "IPv4" } else { "IPv6" }
                )
            })
            .map_err(Fail::bad_input)?;
        Ok((listen, vehicle))
    }
}

/// What the link crate's view does not keep but the operator wants to see.
#[derive(Debug, Clone, Default)]
pub struct Extra {
    /// The vehicle's flight-software clock (s), from the telemetry's time_boot_ms.
    pub vehicle_time_s: Option<f64>,
    /// SYS_STATUS errors_comm: frames the vehicle could not use (CRC or malformed).
    pub vehicle_errors_comm: Option<u16>,
}

/// An open session with one vehicle.
pub struct Session {
    socket: UdpSocket,
    pub vehicle: SocketAddr,
    ground: GroundLink,
    started: Instant,
    inbox: Inbox,
    out: Vec<MavMessage>,
    pub retry: Retry,
    pub signing: bool,
    /// Set when the operating system reported the vehicle's port closed (ICMP port
    /// unreachable on loopback): nothing listens there, which the error message says.
    pub port_closed: bool,
    pub extra: Extra,
    /// Every STATUSTEXT since the last [`Session::take_texts`].
    texts: Vec<StatusText>,
}

impl Session {
    /// Bind `--listen`, aim at `--vehicle`, load the key.
    pub fn open(ep: &Endpoints) -> Result<Self, Fail> {
        let (listen, vehicle) = ep.addresses()?;
        let socket = UdpSocket::bind(listen)
            .with_context(|| format!("cannot listen on {listen}"))
            .map_err(Fail::other)?;
        // Connected: the kernel keeps datagrams from anyone but the vehicle away, and tells
        // us when its port is closed.
        socket
            .connect(vehicle)
            .with_context(|| format!("cannot reach {vehicle} from {listen}"))
            .map_err(Fail::other)?;
        let signing = match &ep.key {
            None => None,
            Some(path) => Some(load_signing(path)?),
        };
        let is_signing = signing.is_some();
        let ground = GroundLink::new(GroundConfig {
            signing,
            ..GroundConfig::default()
        });
        Ok(Self {
            socket,
            vehicle,
            ground,
            started: Instant::now(),
            inbox: Inbox::default(),
            out: Vec::new(),
            retry: ep.retry,
            signing: is_signing,
            port_closed: false,
            extra: Extra::default(),
            texts: Vec::new(),
        })
    }

    /// Seconds since the session opened: the time the link crate runs on.
    pub fn now(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// Whom exchanges address.
    pub fn target(&self) -> Target {
        self.ground.target()
    }

    pub fn view(&self) -> &VehicleView {
        self.ground.view()
    }

    pub fn stats(&self) -> LinkStats {
        self.ground.stats()
    }

    /// The STATUSTEXTs received since the last call.
    pub fn take_texts(&mut self) -> Vec<StatusText> {
        std::mem::take(&mut self.texts)
    }

    fn send(&mut self, now: f64, m: &MavMessage) {
        let bytes = self.ground.encode(now, m);
        // A lost datagram is what retries are for; a closed port shows up on receive.
        if let Err(e) = self.socket.send(&bytes)
            && e.kind() == ErrorKind::ConnectionRefused
        {
            self.port_closed = true;
        }
    }

    /// Receive for up to `wait`, sending our heartbeat when it is due (the vehicle learns
    /// where we are from it, and its link-loss abort counts on it). With `early`, return
    /// after the first datagram: an exchange answers at once, and waiting out the poll
    /// after each answer would cap a download at one chunk per poll.
    fn pump(&mut self, wait: Duration, early: bool) {
        let deadline = Instant::now() + wait;
        let mut buf = [0u8; 2048];
        let mut got = false;
        loop {
            let now = self.now();
            // With a key, our time first: a vehicle without a real-time clock that is behind
            // takes it as a clock sync and then accepts the heartbeat right after it.
            if let Some(sync) = self.ground.time_sync_due(now) {
                self.send(now, &sync);
            }
            if let Some(hb) = self.ground.heartbeat_due(now) {
                self.send(now, &hb);
            }
            let left = deadline.saturating_duration_since(Instant::now());
            // Not a short timeout to drain the queue: the kernel rounds a receive timeout
            // up to a timer tick (4 ms), which would cost a download as much as the poll.
            // The next call finds whatever else is queued at once.
            if left.is_zero() || early && got {
                return;
            }
            // A zero timeout means "block forever" to the OS; `left` is never zero here.
            if self.socket.set_read_timeout(Some(left)).is_err() {
                return;
            }
            match self.socket.recv(&mut buf) {
                Ok(n) => {
                    got = true;
                    let now = self.now();
                    let before = (self.inbox.frames.len(), self.inbox.texts.len());
                    self.ground.receive(now, &buf[..n], &mut self.inbox);
                    self.note(before.0);
                    self.texts
                        .extend(self.inbox.texts[before.1..].iter().cloned());
                }
                Err(e) if e.kind() == ErrorKind::ConnectionRefused => {
                    // Reported once per send to a closed port; the next recv waits again.
                    self.port_closed = true;
                }
                // Timed out (WouldBlock or TimedOut, by platform).
                Err(_) => return,
            }
        }
    }

    fn note(&mut self, from: usize) {
        for f in &self.inbox.frames[from..] {
            match &f.message {
                MavMessage::ATTITUDE(a) => {
                    self.extra.vehicle_time_s = Some(a.time_boot_ms as f64 / 1000.0)
                }
                MavMessage::SYS_STATUS(s) => self.extra.vehicle_errors_comm = Some(s.errors_comm),
                _ => {}
            }
        }
    }

    /// Drive `exchange` to its end. Borrowed, so that a failed download can still hand
    /// over what it received.
    pub fn run<E: Exchange>(&mut self, exchange: &mut E) -> Result<E::Output, GcsError> {
        self.run_observed(exchange, &mut |_: &E| {})
    }

    /// [`Session::run`], calling `each` after every step (a download saves what it has).
    pub fn run_observed<E: Exchange>(
        &mut self,
        exchange: &mut E,
        each: &mut dyn FnMut(&E),
    ) -> Result<E::Output, GcsError> {
        loop {
            let now = self.now();
            self.out.clear();
            let done = exchange.step(now, &self.inbox, &mut self.out);
            self.inbox.clear();
            let out = std::mem::take(&mut self.out);
            for m in &out {
                self.send(now, m);
            }
            self.out = out;
            if let Some(result) = done {
                return result;
            }
            each(exchange);
            self.pump(POLL, true);
        }
    }

    /// Listen until the first heartbeat, at most `within` seconds.
    pub fn wait_heartbeat(&mut self, within: f64) -> Result<(), Fail> {
        let until = self.now() + within;
        while self.view().last_heartbeat_s.is_none() {
            if self.now() >= until {
                return Err(self.no_heartbeat(within));
            }
            self.pump(POLL, true);
            self.inbox.clear();
        }
        Ok(())
    }

    /// Listen for `wait` without an exchange (the view keeps updating).
    pub fn listen(&mut self, wait: Duration) {
        self.pump(wait, false);
        self.inbox.clear();
    }

    /// How long `status` and `watch` wait for the first heartbeat: every try's wait.
    pub fn heartbeat_window_s(&self) -> f64 {
        self.retry.timeout_s * self.retry.attempts.max(1) as f64
    }

    pub fn no_heartbeat(&self, within: f64) -> Fail {
        let closed = if self.port_closed {
            " (nothing listens on that port)"
        } else {
            ""
        };
        let bad = self.stats().bad_signatures;
        let signing = if bad > 0 {
            format!(
                "; {bad} frames came signed with another key than --key: give the key the \
                 vehicle was started with"
            )
        } else if self.signing {
            "; with --key, the vehicle must have the same key".to_string()
        } else {
            "; a vehicle started with --signed-only answers only signed frames: pass its --key"
                .to_string()
        };
        Fail::no_answer(anyhow!(
            "no heartbeat from {} within {} s: is `sepiida fly` running and is --vehicle \
             right?{closed}{signing}",
            self.vehicle,
            fmt_s(within)
        ))
    }
}

/// Seconds without a trailing `.0` (3, 0.5).
pub fn fmt_s(s: f64) -> String {
    format!("{s}")
}

fn load_signing(path: &Path) -> Result<SigningSetup, Fail> {
    let key = SigningKey::load(path)
        .with_context(|| "--key: the signing key (make one with `sepiida gcs key generate FILE`)")
        .map_err(Fail::bad_input)?;
    let unix_s = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0);
    Ok(SigningSetup {
        key,
        // One link id per process: two ground stations with the same key (a `watch` in one
        // terminal, a `param set` in another) then sign separate streams, and neither's
        // frames look replayed next to the other's.
        link_id: (std::process::id() % 255 + 1) as u8,
        // The shore has a real clock; the vehicle (no RTC) catches up with it from our
        // first signed heartbeat.
        clock: SignatureClock::from_unix_s(unix_s),
    })
}
