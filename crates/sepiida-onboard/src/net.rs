//! The UDP side of `sepiida fly`: one socket, a receiver thread that only moves datagrams
//! into a bounded queue, and the table of peers that telemetry goes to.
//!
//! The control loop never blocks on the network: it takes what is queued (within its
//! budget) and sends with a short write timeout. Under a flood the queue fills and the
//! receiver drops the newest datagrams and counts them, so what is lost is link traffic,
//! never a cycle or its log record; a datagram that waited in the queue longer than
//! [`MAX_QUEUE_AGE`] is dropped unread (its sender has asked again by then), so the backlog
//! of a flood ends with the flood.
//!
//! Replies go to the address that asked, never to the table ([`Net::send_to`]); the table
//! ([`Peers`]) is who gets telemetry.

use std::io::ErrorKind;
use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::Context;

/// Datagrams queued between the receiver and the control loop: 8192 is almost a second of
/// a 10 000 message/s flood, and many seconds of any real ground station.
pub const QUEUE_DATAGRAMS: usize = 8192;
/// Largest datagram queued (bytes). MAVLink frames are at most 280 bytes and routers pack
/// them up to the MTU; the bound keeps a full queue to 8192 × 4 KiB = 32 MiB on a Pi.
pub const MAX_DATAGRAM: usize = 4096;
/// How often the receiver looks at the stop flag while the link is quiet.
const RECEIVE_POLL: Duration = Duration::from_millis(100);
/// A send that cannot go out in this long is dropped and counted: the loop does not wait
/// on the network.
const SEND_TIMEOUT: Duration = Duration::from_millis(2);
/// A peer that sent no valid frame for this long no longer gets telemetry.
pub const PEER_TIMEOUT: Duration = Duration::from_secs(10);
/// Peers remembered besides the configured ground station.
pub const MAX_PEERS: usize = 8;
/// A peer quiet for this long may give its place to a new one (a ground station sends a
/// heartbeat every second, so a live one is never quiet this long).
pub const PEER_QUIET: Duration = Duration::from_secs(2);
/// A datagram older than this when the loop gets to it is dropped unread.
pub const MAX_QUEUE_AGE: Duration = Duration::from_secs(1);

/// One received datagram, where it came from and when.
#[derive(Debug)]
pub struct Datagram {
    pub bytes: Vec<u8>,
    pub from: SocketAddr,
    pub at: Instant,
}

/// What the receiver thread counted.
#[derive(Debug, Default)]
pub struct ReceiveCounters {
    /// Datagrams read from the socket.
    pub datagrams: AtomicU64,
    /// Put in the queue.
    pub enqueued: AtomicU64,
    /// Dropped because the queue was full.
    pub dropped_full: AtomicU64,
    /// Dropped because they were longer than [`MAX_DATAGRAM`].
    pub oversize: AtomicU64,
    /// Socket read errors other than a timeout.
    pub errors: AtomicU64,
}

/// The counters as plain numbers, for the summary.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ReceiveStats {
    pub datagrams: u64,
    pub dropped_full: u64,
    pub oversize: u64,
    pub errors: u64,
}

impl ReceiveCounters {
    pub fn snapshot(&self) -> ReceiveStats {
        ReceiveStats {
            datagrams: self.datagrams.load(Ordering::Relaxed),
            dropped_full: self.dropped_full.load(Ordering::Relaxed),
            oversize: self.oversize.load(Ordering::Relaxed),
            errors: self.errors.load(Ordering::Relaxed),
        }
    }
}

/// The socket, its receiver thread and the queue.
pub struct Net {
    socket: UdpSocket,
    pub local: SocketAddr,
    queue: Receiver<Datagram>,
    dequeued: u64,
    pub counters: Arc<ReceiveCounters>,
    stop: Arc<AtomicBool>,
    receiver: Option<JoinHandle<()>>,
    pub send_errors: u64,
}

impl Net {
    /// Bind `listen` and start the receiver thread.
    pub fn bind(listen: SocketAddr) -> anyhow::Result<Self> {
        let socket = UdpSocket::bind(listen)
            .with_context(|| format!("cannot bind the UDP address {listen} (--listen)"))?;
        let local = socket
            .local_addr()
            .context("cannot read the bound UDP address")?;
        socket
            .set_write_timeout(Some(SEND_TIMEOUT))
            .context("cannot set the UDP write timeout")?;
        let rx_socket = socket
            .try_clone()
            .context("cannot share the UDP socket with the receiver thread")?;
        rx_socket
            .set_read_timeout(Some(RECEIVE_POLL))
            .context("cannot set the UDP read timeout")?;
        let (tx, queue) = sync_channel(QUEUE_DATAGRAMS);
        let counters = Arc::new(ReceiveCounters::default());
        let stop = Arc::new(AtomicBool::new(false));
        let receiver = {
            let (counters, stop) = (counters.clone(), stop.clone());
            std::thread::Builder::new()
                .name("fly-udp-rx".into())
                .spawn(move || receive(rx_socket, tx, &counters, &stop))
                .context("cannot start the UDP receiver thread")?
        };
        Ok(Self {
            socket,
            local,
            queue,
            dequeued: 0,
            counters,
            stop,
            receiver: Some(receiver),
            send_errors: 0,
        })
    }

    /// The next queued datagram, if any (never waits).
    pub fn try_recv(&mut self) -> Option<Datagram> {
        let d = self.queue.try_recv().ok()?;
        self.dequeued += 1;
        Some(d)
    }

    /// The next datagram, waiting for one at most `timeout`.
    pub fn recv_timeout(&mut self, timeout: Duration) -> Option<Datagram> {
        let d = self.queue.recv_timeout(timeout).ok()?;
        self.dequeued += 1;
        Some(d)
    }

    /// Datagrams waiting in the queue (a snapshot: the receiver keeps adding).
    pub fn queued(&self) -> u64 {
        self.counters
            .enqueued
            .load(Ordering::Relaxed)
            .saturating_sub(self.dequeued)
    }

    /// Send each datagram to each destination. Failures are counted, never fatal: a ground
    /// station that went away must not stop the vehicle.
    pub fn send(&mut self, datagrams: &[Vec<u8>], to: &[SocketAddr]) {
        for d in datagrams {
            for addr in to {
                self.send_to(d, *addr);
            }
        }
    }

    /// Send one datagram to one address (a reply to the peer that asked).
    pub fn send_to(&mut self, datagram: &[u8], to: SocketAddr) {
        if self.socket.send_to(datagram, to).is_err() {
            self.send_errors += 1;
        }
    }

    /// Stop the receiver thread (within [`RECEIVE_POLL`]) and return what is still queued.
    pub fn shut_down(&mut self) -> usize {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.receiver.take() {
            // A receiver that panicked has nothing left to give; its counters stand.
            let _ = h.join();
        }
        self.queue.try_iter().count()
    }
}

impl Drop for Net {
    fn drop(&mut self) {
        self.shut_down();
    }
}

fn receive(
    socket: UdpSocket,
    tx: SyncSender<Datagram>,
    counters: &ReceiveCounters,
    stop: &AtomicBool,
) {
    // Large enough for any UDP datagram, so that an oversize one is seen whole and
    // counted rather than silently cut to a buffer's length.
    let mut buf = vec![0u8; 65_536];
    while !stop.load(Ordering::Relaxed) {
        match socket.recv_from(&mut buf) {
            Ok((n, from)) => {
                counters.datagrams.fetch_add(1, Ordering::Relaxed);
                if n > MAX_DATAGRAM {
                    counters.oversize.fetch_add(1, Ordering::Relaxed);
                    continue;
                }
                let d = Datagram {
                    bytes: buf[..n].to_vec(),
                    from,
                    at: Instant::now(),
                };
                match tx.try_send(d) {
                    Ok(()) => {
                        counters.enqueued.fetch_add(1, Ordering::Relaxed);
                    }
                    Err(TrySendError::Full(_)) => {
                        counters.dropped_full.fetch_add(1, Ordering::Relaxed);
                    }
                    Err(TrySendError::Disconnected(_)) => return,
                }
            }
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(_) => {
                counters.errors.fetch_add(1, Ordering::Relaxed);
                // An error that repeats (a socket gone bad) must not spin a core.
                std::thread::sleep(Duration::from_millis(1));
            }
        }
    }
}

/// Who gets telemetry: the configured ground station (`--gcs`), always, and up to
/// [`MAX_PEERS`] addresses a valid frame came from within [`PEER_TIMEOUT`] (a GCS on an
/// ephemeral port, pymavlink).
///
/// When the table is full, a newcomer takes the place of the peer heard least recently only
/// if that one has been quiet for [`PEER_QUIET`] (so a flood of new source ports cannot push
/// out a ground station that is talking), and otherwise is not added (counted in
/// `refused`; its requests are still answered, replies go to whoever asks). With a key, a
/// peer that sent a signed frame is never replaced by one that did not: an unsigned newcomer
/// may only replace an unsigned peer, and a signed newcomer replaces the least recently heard
/// unsigned peer at once. The configured ground station is not in the table, so nothing
/// replaces it: without a key, run the operator's `gcs` on that address (`--listen`).
#[derive(Debug, Clone)]
pub struct Peers {
    gcs: SocketAddr,
    heard: Vec<Peer>,
    /// Peers forgotten to make room.
    pub evicted: u64,
    /// Newcomers not added because every place was taken by a peer they may not replace.
    pub refused: u64,
}

#[derive(Debug, Clone, Copy)]
struct Peer {
    addr: SocketAddr,
    last: Instant,
    signed: bool,
}

impl Peers {
    pub fn new(gcs: SocketAddr) -> Self {
        Self {
            gcs,
            heard: Vec::with_capacity(MAX_PEERS),
            evicted: 0,
            refused: 0,
        }
    }

    /// A valid frame came from `addr` at `now`; `signed`: it was signed with our key.
    pub fn heard(&mut self, addr: SocketAddr, now: Instant, signed: bool) {
        if addr == self.gcs {
            return;
        }
        if let Some(p) = self.heard.iter_mut().find(|p| p.addr == addr) {
            p.last = now;
            p.signed |= signed;
            return;
        }
        self.heard
            .retain(|p| now.saturating_duration_since(p.last) < PEER_TIMEOUT);
        if self.heard.len() >= MAX_PEERS {
            let quiet = |p: &Peer| now.saturating_duration_since(p.last) >= PEER_QUIET;
            // Whom the newcomer may replace: never a signed peer unless it is signed too;
            // a talking peer only when a signed newcomer takes an unsigned one's place.
            let victim = (0..self.heard.len())
                .filter(|&i| {
                    let p = &self.heard[i];
                    (signed || !p.signed) && (quiet(p) || (signed && !p.signed))
                })
                .min_by_key(|&i| (self.heard[i].signed, self.heard[i].last));
            match victim {
                Some(i) => {
                    self.heard.swap_remove(i);
                    self.evicted += 1;
                }
                None => {
                    self.refused += 1;
                    return;
                }
            }
        }
        self.heard.push(Peer {
            addr,
            last: now,
            signed,
        });
    }

    /// The destinations at `now`, each once, the configured GCS first.
    pub fn destinations(&self, now: Instant, out: &mut Vec<SocketAddr>) {
        out.clear();
        out.push(self.gcs);
        for p in &self.heard {
            if now.saturating_duration_since(p.last) < PEER_TIMEOUT && !out.contains(&p.addr) {
                out.push(p.addr);
            }
        }
    }

    /// Peers heard within the timeout at `now`.
    pub fn active(&self, now: Instant) -> usize {
        self.heard
            .iter()
            .filter(|p| now.saturating_duration_since(p.last) < PEER_TIMEOUT)
            .count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn addr(port: u16) -> SocketAddr {
        SocketAddr::from(([127, 0, 0, 1], port))
    }

    #[test]
    fn peers_expire_after_ten_seconds_and_a_quiet_one_makes_room() {
        let t0 = Instant::now();
        let mut p = Peers::new(addr(14550));
        let mut out = Vec::new();
        p.heard(addr(40000), t0, false);
        p.heard(addr(14550), t0, false); // the GCS itself: listed once
        p.destinations(t0 + Duration::from_secs(9), &mut out);
        assert_eq!(out, [addr(14550), addr(40000)]);
        p.destinations(t0 + Duration::from_secs(11), &mut out);
        assert_eq!(out, [addr(14550)]);

        let mut p = Peers::new(addr(14550));
        for i in 0..9u16 {
            p.heard(
                addr(50000 + i),
                t0 + Duration::from_millis(u64::from(i)),
                false,
            );
        }
        // All eight are talking: the ninth is not added.
        assert_eq!((p.evicted, p.refused), (0, 1));
        // Three seconds on, the first has been quiet: a newcomer takes its place.
        let later = t0 + Duration::from_secs(3);
        for i in 1..8u16 {
            p.heard(addr(50000 + i), later, false);
        }
        p.heard(addr(50009), later, false);
        assert_eq!(p.evicted, 1);
        p.destinations(later, &mut out);
        assert_eq!(out.len(), 1 + MAX_PEERS);
        assert!(!out.contains(&addr(50000)), "the quiet one went: {out:?}");
        assert!(out.contains(&addr(50009)));
    }

    /// Item 3 of issue 14: unsigned heartbeats from 16 source ports pushed the operator's
    /// `gcs status` out of the table (48 k evictions; "no heartbeat within 3 s").
    #[test]
    fn a_flood_of_unsigned_ports_never_evicts_a_signed_peer_or_the_configured_gcs() {
        let t0 = Instant::now();
        let mut p = Peers::new(addr(14550));
        let operator = addr(41000);
        let mut out = Vec::new();
        p.heard(operator, t0, true);
        // 16 ports, each heard every millisecond for 3 s, unsigned.
        for ms in 0..3000u64 {
            let now = t0 + Duration::from_millis(ms);
            for port in 0..16u16 {
                p.heard(addr(60000 + port), now, false);
            }
            if ms % 1000 == 0 {
                p.heard(operator, now, true);
            }
            p.destinations(now, &mut out);
            assert!(out.contains(&operator), "at {ms} ms: {out:?}");
            assert_eq!(out[0], addr(14550));
        }
        // Even quiet for 9 s, the signed operator keeps its place against unsigned ports.
        for s in 3..12u64 {
            let now = t0 + Duration::from_millis(s * 1000 - 1000 + 1);
            for port in 16..32u16 {
                p.heard(addr(60000 + port), now, false);
            }
        }
        p.destinations(t0 + Duration::from_millis(9999), &mut out);
        assert!(out.contains(&operator), "{out:?}");

        // Without a key the configured ground station is never in question.
        let mut p = Peers::new(addr(14550));
        for ms in 0..1000u64 {
            for port in 0..16u16 {
                p.heard(addr(60000 + port), t0 + Duration::from_millis(ms), false);
            }
        }
        p.destinations(t0 + Duration::from_secs(1), &mut out);
        assert_eq!(out[0], addr(14550));
    }

    #[test]
    fn a_signed_newcomer_takes_an_unsigned_peers_place_at_once() {
        let t0 = Instant::now();
        let mut p = Peers::new(addr(14550));
        for port in 0..MAX_PEERS as u16 {
            p.heard(addr(60000 + port), t0, false);
        }
        p.heard(addr(41000), t0, true);
        let mut out = Vec::new();
        p.destinations(t0, &mut out);
        assert!(out.contains(&addr(41000)));
        assert_eq!(p.evicted, 1);
    }

    #[test]
    fn datagrams_reach_the_queue_and_a_full_queue_drops_and_counts() {
        let mut net = Net::bind(addr(0)).unwrap();
        let tx = UdpSocket::bind(addr(0)).unwrap();
        let n = QUEUE_DATAGRAMS + 500;
        // Wait until the receiver has taken `count` datagrams off the socket (bounded).
        let received = |count: u64| {
            let deadline = Instant::now() + Duration::from_secs(10);
            while net.counters.snapshot().datagrams < count && Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(1));
            }
        };
        for i in 0..n {
            tx.send_to(&(i as u32).to_le_bytes(), net.local).unwrap();
            if i % 64 == 63 {
                // The socket buffer must not overflow, however loaded the machine: what
                // this test counts is the queue's drops, not the kernel's.
                received(i as u64 + 1);
            }
        }
        tx.send_to(&[0u8; MAX_DATAGRAM + 1], net.local).unwrap();
        received(n as u64 + 1);
        let s = net.counters.snapshot();
        assert_eq!(s.datagrams, n as u64 + 1, "{s:?}");
        assert_eq!(s.oversize, 1);
        assert_eq!(s.dropped_full, 500);
        assert_eq!(net.queued(), QUEUE_DATAGRAMS as u64);
        let first = net.try_recv().unwrap();
        assert_eq!(first.bytes, 0u32.to_le_bytes());
        assert_eq!(first.from, tx.local_addr().unwrap());
        assert_eq!(net.shut_down(), QUEUE_DATAGRAMS - 1);
    }
}
