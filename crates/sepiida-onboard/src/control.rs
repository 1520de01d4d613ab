//! The control loop: one thread, paced by wall-clock deadlines at the flight software's
//! LOOP_HZ.
//!
//! Each cycle, in this order: the link (datagrams still queued, through
//! [`VehicleLink::receive_from`]), a parameter save if the link changed one, the flight
//! software's step, telemetry, the link's streams, the cycle's log record, and the
//! signature timestamp when it is due to be saved. Between cycles, instead of sleeping
//! through the wait, the loop answers datagrams as they arrive, so a ground station's
//! request is answered within a millisecond rather than at the next cycle (an FTP download
//! is one request per reply: at one reply per cycle a log would come down at 12 kB/s,
//! slower than it grows).
//!
//! The work is bounded at three levels, so that no input, however packed, costs the loop a
//! deadline: the link examines at most a fixed number of frames per datagram and per second
//! ([`sepiida_link::LinkBudget`]: one 4 KiB datagram packed with 290 requests costs 32
//! frames' work, and the rest is dropped unread and counted); its answers that take many
//! frames are streams sent at a bounded rate to the requester only; and all link work of
//! one period shares one budget, [`BUDGET_DATAGRAMS`] or [`BUDGET_TIME`], whichever ends
//! first, with the rest waiting in the queue (and, past it, dropped by the receiver and
//! counted; a datagram that waited longer than [`MAX_QUEUE_AGE`] is dropped unread). Waiting
//! stops [`GUARD`] before the deadline.
//!
//! A cycle that starts more than one period late is a host overrun: the deadlines it
//! missed are skipped and counted, never made up by running cycles back to back (a burst
//! would command the actuators at the wrong rate and hide the lateness). Each overrun is
//! put down to one of two causes: the loop's own work, when the thread CPU time of the
//! loop's work since the last cycle began (that cycle, and each datagram's handling after
//! it, each measured on its own) came to more than a period, which bounded link work must
//! never cause; or the host, which ran something else while the loop was ready (another
//! process, the kernel's interrupt work, a virtual machine's steal time) and which no
//! program can rule out. The test is thread CPU time, not the wall clock, because on a busy
//! machine a preempted cycle looks on the wall clock exactly like one that did too much; and
//! it counts the work's own stretches only, because the thread's clock also advances
//! between them (128 ms in one period whose work took 5 ms was seen under a flood on a
//! loaded machine: [`super::cpu_clock`]).
//!
//! With `--sim` the simulated clock advances one period per cycle, so after a skip the
//! simulation runs behind the wall clock by the skipped periods (the summary counts them);
//! on the vehicle the flight software reads the real clock and counts the missed deadlines
//! itself.

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use sepiida_fsw::params::Registry;
use sepiida_fsw::{CycleRecord, Event};
use sepiida_link::{GliderMode, VehicleLink};

use super::cpu_clock::thread_cpu_time;
use super::data_dir::Storage;
use super::files::ServedFiles;
use super::net::{Datagram, MAX_QUEUE_AGE, Net, Peers};
use super::plant::FlightTarget;
use super::signal;

/// Datagrams handled per cycle at most: 100 000 a second at 50 Hz, ten times the flood the
/// vehicle is specified to survive.
pub const BUDGET_DATAGRAMS: usize = 2000;
/// Time spent on the link per cycle at most: a quarter of the 20 ms period.
pub const BUDGET_TIME: Duration = Duration::from_millis(5);
/// What the loop is given besides the plant.
pub struct Wiring<'a> {
    pub link: &'a mut VehicleLink<SocketAddr>,
    pub files: &'a mut ServedFiles,
    pub net: &'a mut Net,
    pub peers: Peers,
    /// Whether a peer that sent only unsigned frames gets telemetry (false with
    /// `--signed-only`).
    pub unsigned_peers: bool,
    pub storage: &'a Storage,
    /// Stop after this much wall time (None: until a signal).
    pub duration: Option<Duration>,
}

/// What happened, for the summary.
#[derive(Debug, Default)]
pub struct LoopReport {
    pub cycles: u64,
    /// Cycles that started more than one period late.
    pub host_overruns: u64,
    /// Those of them whose lateness the loop's own work caused: the thread CPU time of the
    /// cycle before and the link work after it came to more than a period. The rest are the
    /// host's.
    pub work_overruns: u64,
    /// The loop's own work in one period (the cycle and the link work until the next),
    /// thread CPU time, worst.
    pub work_cpu_worst: Duration,
    /// The loop thread's whole CPU time in one period (its work, and whatever the kernel
    /// charged it for between), worst: what a wall-clock-free rule would otherwise blame.
    pub thread_cpu_worst: Duration,
    /// Deadlines skipped by those cycles.
    pub skipped_deadlines: u64,
    /// Latest start after its deadline (sleep jitter, or an overrun).
    pub worst_start_late: Duration,
    /// Work per cycle (wall): link, step, telemetry, log.
    pub cycle_total: Duration,
    pub cycle_worst: Duration,
    /// Link work in one period (between cycles and at the cycle's start), worst.
    pub link_worst: Duration,
    pub datagrams_handled: u64,
    /// Cycles whose link budget ran out with datagrams still queued.
    pub budget_cut_cycles: u64,
    pub log_records: u64,
    pub log_errors: u64,
    pub first_log_error: Option<String>,
    pub params_changes: u64,
    pub wall: Duration,
    /// LOOP_HZ at the end (a parameter: the link may have changed it in flight).
    pub loop_hz: f64,
    pub last: Option<CycleRecord>,
    pub peers_at_end: usize,
    pub peers_evicted: u64,
    /// Newcomers the full peer table did not take.
    pub peers_refused: u64,
    /// Datagrams dropped unread because they had waited longer than MAX_QUEUE_AGE.
    pub stale_datagrams: u64,
    /// Frames the link's streams sent (parameter lists, downloads).
    pub stream_frames: u64,
    /// The plant failed (the simulation could not be integrated): the loop stopped.
    pub failure: Option<anyhow::Error>,
    /// Stopped by SIGINT/SIGTERM rather than --duration.
    pub stopped_by_signal: bool,
    /// How the loop's thread was scheduled.
    pub scheduling: String,
}

impl LoopReport {
    pub fn cycle_mean(&self) -> Duration {
        match u32::try_from(self.cycles) {
            Ok(n) if n > 0 => self.cycle_total / n,
            _ => Duration::ZERO,
        }
    }
}

/// Link work done in the current period, against the budget.
#[derive(Debug, Clone, Copy, Default)]
struct Budget {
    datagrams: usize,
    time: Duration,
    /// The same work in the loop thread's CPU time.
    cpu: Duration,
}

impl Budget {
    fn exhausted(&self) -> bool {
        self.datagrams >= BUDGET_DATAGRAMS || self.time >= BUDGET_TIME
    }
}

/// The link side of the loop: what handling one datagram needs.
struct LinkSide<'a> {
    link: &'a mut VehicleLink<SocketAddr>,
    files: &'a mut ServedFiles,
    net: &'a mut Net,
    peers: Peers,
    unsigned_peers: bool,
    out: Vec<Vec<u8>>,
    streamed: Vec<(SocketAddr, Vec<u8>)>,
    to: Vec<SocketAddr>,
    stale: u64,
    stream_frames: u64,
}

impl LinkSide<'_> {
    /// Decode and act on one datagram, send the replies to its sender, run the streams,
    /// and count the cost in `budget`.
    fn handle<P: FlightTarget>(&mut self, plant: &mut P, d: Datagram, budget: &mut Budget) {
        let t0 = Instant::now();
        let cpu0 = thread_cpu_time();
        budget.datagrams += 1;
        if t0.saturating_duration_since(d.at) > MAX_QUEUE_AGE {
            // Its sender has asked again by now; answering the backlog of a flood would
            // only keep the flood going after it stopped.
            self.stale += 1;
            budget.time += t0.elapsed();
            budget.cpu += thread_cpu_time().saturating_sub(cpu0);
            return;
        }
        self.out.clear();
        let now_s = plant.now_s();
        let received = self.link.receive_from(
            now_s,
            d.from,
            &d.bytes,
            plant.flight_software(),
            self.files,
            &mut self.out,
        );
        let now = Instant::now();
        // A key holder whose frame was refused for its time is a signed peer too: it gets the
        // vehicle's time from the telemetry.
        let signed = received.signed || received.key_holder;
        if (received.frames > 0 || received.key_holder) && (signed || self.unsigned_peers) {
            self.peers.heard(d.from, now, signed);
        }
        for reply in &self.out {
            self.net.send_to(reply, d.from);
        }
        self.stream(plant);
        budget.time += t0.elapsed();
        budget.cpu += thread_cpu_time().saturating_sub(cpu0);
    }

    /// Send what the link's streams have due, each frame to the peer that asked for it.
    fn stream<P: FlightTarget>(&mut self, plant: &mut P) {
        self.streamed.clear();
        let now_s = plant.now_s();
        self.link.poll(
            now_s,
            plant.flight_software(),
            self.files,
            &mut self.streamed,
        );
        self.stream_frames += self.streamed.len() as u64;
        for (to, frame) in &self.streamed {
            self.net.send_to(frame, *to);
        }
    }

    /// Telemetry: to the configured ground station and every peer in the table.
    fn send(&mut self, datagrams: &[Vec<u8>]) {
        if !datagrams.is_empty() {
            self.peers.destinations(Instant::now(), &mut self.to);
            self.net.send(datagrams, &self.to);
        }
    }
}

/// Between-cycle link work stops this long before the deadline, so that one slow datagram
/// (a mission upload ends with an fsync) cannot make the cycle late.
pub const GUARD: Duration = Duration::from_micros(500);

/// Run the loop until the duration is over, a signal asks for a stop, or the plant fails.
pub fn run<P: FlightTarget>(plant: &mut P, w: Wiring<'_>) -> LoopReport {
    let Wiring {
        link,
        files,
        net,
        peers,
        unsigned_peers,
        storage,
        duration,
    } = w;
    let mut side = LinkSide {
        link,
        files,
        net,
        peers,
        unsigned_peers,
        out: Vec::with_capacity(64),
        streamed: Vec::with_capacity(64),
        to: Vec::with_capacity(9),
        stale: 0,
        stream_frames: 0,
    };
    let mut r = LoopReport {
        // Every other thread is started by now, so none inherits the priority.
        scheduling: signal::realtime_priority(),
        ..LoopReport::default()
    };
    let start = Instant::now();
    let end = duration.map(|d| start + d);
    let mut period = Duration::from_secs_f64(plant.flight_software().period_s());
    let mut deadline = start;
    let mut budget = Budget::default();
    let mut saved_params: Registry = plant.flight_software().params().clone();
    let mut telemetry: Vec<Vec<u8>> = Vec::with_capacity(64);
    // The thread's CPU clock when the last cycle began, and the CPU time of that cycle's own
    // work (the link work of the period is counted in `budget.cpu`).
    let mut cpu_mark = thread_cpu_time();
    let mut cycle_cpu = Duration::ZERO;

    loop {
        if end.is_some_and(|e| deadline >= e) {
            break;
        }
        if signal::requested() {
            r.stopped_by_signal = true;
            break;
        }
        // Until the deadline: answer the link as it speaks, while the budget lasts.
        loop {
            let now = Instant::now();
            let Some(left) = deadline.checked_duration_since(now + GUARD) else {
                break;
            };
            if budget.exhausted() {
                std::thread::sleep(left);
                break;
            }
            let Some(d) = side.net.recv_timeout(left) else {
                break;
            };
            side.handle(plant, d, &mut budget);
        }
        if let Some(rest) = deadline.checked_duration_since(Instant::now()) {
            std::thread::sleep(rest);
        }

        let started = Instant::now();
        let cpu_now = thread_cpu_time();
        let own_work = cycle_cpu + budget.cpu;
        r.work_cpu_worst = r.work_cpu_worst.max(own_work);
        r.thread_cpu_worst = r.thread_cpu_worst.max(cpu_now.saturating_sub(cpu_mark));
        cpu_mark = cpu_now;
        let late = started.saturating_duration_since(deadline);
        r.worst_start_late = r.worst_start_late.max(late);
        if late > period {
            r.host_overruns += 1;
            if own_work > period {
                r.work_overruns += 1;
            }
            // Re-anchor on the deadline just before now: the next one is in the future.
            let skip = (late.as_nanos() / period.as_nanos().max(1)) as u64;
            // With --duration, a skip that reaches its end skips the deadlines left and
            // stops: every deadline of the run is flown or counted as skipped, once.
            let left = end.map(|e| {
                let span = e.saturating_duration_since(deadline).as_nanos();
                span.div_ceil(period.as_nanos().max(1)) as u64
            });
            if let Some(left) = left.filter(|&left| skip >= left) {
                r.skipped_deadlines += left;
                break;
            }
            r.skipped_deadlines += skip;
            deadline += period.saturating_mul(u32::try_from(skip).unwrap_or(u32::MAX));
        }
        // A new period, a new budget; first what queued up while the last one ran out.
        r.datagrams_handled += budget.datagrams as u64;
        r.link_worst = r.link_worst.max(budget.time);
        budget = Budget::default();
        while !budget.exhausted() {
            let Some(d) = side.net.try_recv() else {
                break;
            };
            side.handle(plant, d, &mut budget);
        }
        if budget.exhausted() && side.net.queued() > 0 {
            r.budget_cut_cycles += 1;
        }
        let cycle_cpu0 = thread_cpu_time();

        // A PARAM_SET the link accepted: save the new values (off the loop's thread).
        if plant.flight_software().params() != &saved_params {
            saved_params = plant.flight_software().params().clone();
            storage.save_params(saved_params.to_toml());
            r.params_changes += 1;
        }

        // The step, its telemetry and its log record.
        let (rec, logged) = match plant.cycle() {
            Ok(x) => x,
            Err(e) => {
                r.failure = Some(e);
                break;
            }
        };
        r.cycles += 1;
        match logged {
            Ok(()) => r.log_records += 1,
            Err(e) => {
                r.log_errors += 1;
                if r.first_log_error.is_none() {
                    let text = format!("cannot write the flight log: {e}");
                    eprintln!("error: {text} (flying on; the summary counts what was lost)");
                    r.first_log_error = Some(text);
                }
            }
        }
        telemetry.clear();
        let mode = GliderMode::of(plant.flight_software().mode());
        side.link.telemetry(rec.t_s, mode, &rec, &mut telemetry);
        side.send(&telemetry);
        side.stream(plant);
        announce(&rec);

        // The signature clock, whenever it has moved far enough since the last save (the
        // link's rule, which is what makes a replay after a restart impossible).
        if let Some(ts) = side.link.timestamp_to_persist() {
            storage.save_signing_timestamp(ts);
        }

        let work = started.elapsed();
        cycle_cpu = thread_cpu_time().saturating_sub(cycle_cpu0);
        r.cycle_total += work;
        r.cycle_worst = r.cycle_worst.max(work);
        r.last = Some(rec);
        deadline += period;
        // LOOP_HZ is a parameter: a new rate applies from the next deadline on.
        period = Duration::from_secs_f64(plant.flight_software().period_s());
    }
    r.datagrams_handled += budget.datagrams as u64;
    r.wall = start.elapsed();
    r.loop_hz = plant.flight_software().params().values().loop_hz;
    r.peers_at_end = side.peers.active(Instant::now());
    r.peers_evicted = side.peers.evicted;
    r.peers_refused = side.peers.refused;
    r.stale_datagrams = side.stale;
    r.stream_frames = side.stream_frames;
    r
}

/// Mission events and aborts on stderr (the journal on the vehicle); the rest is in the
/// log and the telemetry.
fn announce(rec: &CycleRecord) {
    for e in &rec.events {
        match e {
            Event::Mission(m) => eprintln!("t {:.2} s: {m}", rec.t_s),
            Event::Abort(reason) => {
                eprintln!("t {:.2} s: ABORT {}: {reason}", rec.t_s, reason.code())
            }
            Event::Surfaced => eprintln!("t {:.2} s: surfaced after the abort", rec.t_s),
            _ => {}
        }
    }
}
