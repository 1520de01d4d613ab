//! The UDP side of `sepiida fly`: one socket, a receiver thread that only moves datagrams
//! into a bounded queue, and the table of peers that replies and telemetry go to.
//!
//! The control loop never blocks on the network: it takes what is queued (within its
//! budget) and sends with a short write timeout. Under a flood the queue fills and the
//! receiver drops the newest datagrams and counts them, so what is lost is link traffic,
//! never a cycle or its log record.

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
/// A peer that sent no valid frame for this long no longer gets replies and telemetry.
pub const PEER_TIMEOUT: Duration = Duration::from_secs(10);
/// Peers remembered; the oldest is forgotten to make room.
pub const MAX_PEERS: usize = 8;

/// One received datagram and where it came from.
pub type Datagram = (Vec<u8>, SocketAddr);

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
                if self.socket.send_to(d, addr).is_err() {
                    self.send_errors += 1;
                }
            }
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
                match tx.try_send((buf[..n].to_vec(), from)) {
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

/// Who gets replies and telemetry: the configured ground station, and every address a
/// valid frame came from within [`PEER_TIMEOUT`] (a GCS on an ephemeral port, pymavlink).
#[derive(Debug, Clone)]
pub struct Peers {
    gcs: SocketAddr,
    heard: Vec<(SocketAddr, Instant)>,
    /// Peers forgotten to make room.
    pub evicted: u64,
}

impl Peers {
    pub fn new(gcs: SocketAddr) -> Self {
        Self {
            gcs,
            heard: Vec::with_capacity(MAX_PEERS),
            evicted: 0,
        }
    }

    /// A valid frame came from `addr` at `now`.
    pub fn heard(&mut self, addr: SocketAddr, now: Instant) {
        if let Some(p) = self.heard.iter_mut().find(|(a, _)| *a == addr) {
            p.1 = now;
            return;
        }
        if self.heard.len() >= MAX_PEERS
            && let Some(oldest) = (0..self.heard.len()).min_by_key(|&i| self.heard[i].1)
        {
            self.heard.swap_remove(oldest);
            self.evicted += 1;
        }
        self.heard.push((addr, now));
    }

    /// The destinations at `now`, each once, the configured GCS first.
    pub fn destinations(&self, now: Instant, out: &mut Vec<SocketAddr>) {
        out.clear();
        out.push(self.gcs);
        for (addr, t) in &self.heard {
            if now.saturating_duration_since(*t) < PEER_TIMEOUT && !out.contains(addr) {
                out.push(*addr);
            }
        }
    }

    /// Peers heard within the timeout at `now`.
    pub fn active(&self, now: Instant) -> usize {
        self.heard
            .iter()
            .filter(|(_, t)| now.saturating_duration_since(*t) < PEER_TIMEOUT)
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
    fn peers_expire_after_ten_seconds_and_the_oldest_makes_room() {
        let t0 = Instant::now();
        let mut p = Peers::new(addr(14550));
        let mut out = Vec::new();
        p.heard(addr(40000), t0);
        p.heard(addr(14550), t0); // the GCS itself: listed once
        p.destinations(t0 + Duration::from_secs(9), &mut out);
        assert_eq!(out, [addr(14550), addr(40000)]);
        p.destinations(t0 + Duration::from_secs(11), &mut out);
        assert_eq!(out, [addr(14550)]);

        let mut p = Peers::new(addr(14550));
        for i in 0..9u16 {
            p.heard(addr(50000 + i), t0 + Duration::from_millis(u64::from(i)));
        }
        assert_eq!(p.evicted, 1);
        p.destinations(t0 + Duration::from_secs(1), &mut out);
        assert_eq!(out.len(), 1 + MAX_PEERS);
        assert!(!out.contains(&addr(50000)), "the oldest went: {out:?}");
        assert!(out.contains(&addr(50008)));
    }

    #[test]
    fn datagrams_reach_the_queue_and_a_full_queue_drops_and_counts() {
        let mut net = Net::bind(addr(0)).unwrap();
        let tx = UdpSocket::bind(addr(0)).unwrap();
        let n = QUEUE_DATAGRAMS + 500;
        for i in 0..n {
            tx.send_to(&(i as u32).to_le_bytes(), net.local).unwrap();
            if i % 64 == 0 {
                // Let the receiver keep up with the socket buffer; the queue is not read.
                std::thread::sleep(Duration::from_millis(1));
            }
        }
        tx.send_to(&[0u8; MAX_DATAGRAM + 1], net.local).unwrap();
        let deadline = Instant::now() + Duration::from_secs(5);
        while net.counters.snapshot().datagrams < n as u64 + 1 && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(5));
        }
        let s = net.counters.snapshot();
        assert_eq!(s.datagrams, n as u64 + 1, "{s:?}");
        assert_eq!(s.oversize, 1);
        assert_eq!(s.dropped_full, 500);
        assert_eq!(net.queued(), QUEUE_DATAGRAMS as u64);
        let (first, from) = net.try_recv().unwrap();
        assert_eq!(first, 0u32.to_le_bytes());
        assert_eq!(from, tx.local_addr().unwrap());
        assert_eq!(net.shut_down(), QUEUE_DATAGRAMS - 1);
    }
}
