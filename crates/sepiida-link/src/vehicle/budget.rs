//! The receive path's frame budget: token buckets on link time, and the three lanes that
//! keep a flood from starving the operator.

use super::LinkBudget;

/// A token bucket on link time: `rate` per second, at most `burst` saved up.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TokenBucket {
    rate: f64,
    burst: f64,
    tokens: f64,
    last_s: Option<f64>,
}

impl TokenBucket {
    pub(crate) fn new(rate: f64, burst: f64) -> Self {
        let burst = if burst.is_finite() {
            burst.max(0.0)
        } else {
            0.0
        };
        Self {
            rate: if rate.is_finite() { rate.max(0.0) } else { 0.0 },
            burst,
            tokens: burst,
            last_s: None,
        }
    }

    /// Add what accrued up to `now_s` (a clock that goes backward adds nothing).
    pub(crate) fn refill(&mut self, now_s: f64) {
        if !now_s.is_finite() {
            return;
        }
        if let Some(t) = self.last_s {
            let dt = (now_s - t).max(0.0);
            self.tokens = (self.tokens + dt * self.rate).min(self.burst);
        }
        if self.last_s.is_none_or(|t| now_s > t) {
            self.last_s = Some(now_s);
        }
    }

    /// Whole tokens available.
    pub(crate) fn available(&self) -> usize {
        self.tokens.max(0.0) as usize
    }

    pub(crate) fn take(&mut self, n: usize) {
        self.tokens = (self.tokens - n as f64).max(0.0);
    }
}

/// Peers that proved the key are remembered this long (s) for the budget's first lane…
const KEY_HOLDER_S: f64 = 60.0;
/// … at most this many (the peer table's size; the one heard least recently goes).
const MAX_KEY_HOLDERS: usize = 8;

/// Which per-second frame budget a datagram draws on (see [`LinkBudget`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Lane {
    /// From a key holder or the preferred peer.
    Trusted,
    /// With a key: from anyone else, starting with a frame that says it is signed.
    SignedLooking,
    /// The rest.
    Other,
}

/// The three lanes of the frame budget and who may use the first.
#[derive(Debug, Clone)]
pub(super) struct Lanes<P> {
    trusted: TokenBucket,
    signed_looking: TokenBucket,
    other: TokenBucket,
    pub(super) preferred: Option<P>,
    /// Peers whose frame passed the signature check, and when (s, link time).
    key_holders: Vec<(P, f64)>,
}

impl<P: Copy + PartialEq> Lanes<P> {
    pub(super) fn new(b: &LinkBudget) -> Self {
        let bucket = || TokenBucket::new(b.frames_per_s, b.frame_burst);
        Self {
            trusted: bucket(),
            signed_looking: bucket(),
            other: bucket(),
            preferred: None,
            key_holders: Vec::with_capacity(MAX_KEY_HOLDERS),
        }
    }

    /// The lane for a datagram from `from` at `now_s`, its bucket refilled. Looking at the
    /// first frame's flags costs nothing; whether the signature is right is only known
    /// after the budget allowed the frame to be examined.
    pub(super) fn lane(&mut self, now_s: f64, from: P, signing: bool, datagram: &[u8]) -> Lane {
        self.key_holders
            .retain(|&(_, t)| now_s.is_finite() && now_s - t < KEY_HOLDER_S && now_s >= t);
        let lane = if self.preferred == Some(from) || self.key_holders.iter().any(|k| k.0 == from) {
            Lane::Trusted
        } else if signing
            && datagram.first() == Some(&crate::frame::STX_V2)
            && datagram.get(2).is_some_and(|flags| flags & 0x01 != 0)
        {
            Lane::SignedLooking
        } else {
            Lane::Other
        };
        self.bucket(lane).refill(now_s);
        lane
    }

    pub(super) fn bucket(&mut self, lane: Lane) -> &mut TokenBucket {
        match lane {
            Lane::Trusted => &mut self.trusted,
            Lane::SignedLooking => &mut self.signed_looking,
            Lane::Other => &mut self.other,
        }
    }

    /// `from` sent a frame that passed the signature check at `now_s`.
    pub(super) fn key_holder(&mut self, now_s: f64, from: P) {
        if let Some(k) = self.key_holders.iter_mut().find(|k| k.0 == from) {
            k.1 = now_s;
            return;
        }
        if self.key_holders.len() >= MAX_KEY_HOLDERS
            && let Some(oldest) = (0..self.key_holders.len())
                .min_by(|&a, &b| self.key_holders[a].1.total_cmp(&self.key_holders[b].1))
        {
            self.key_holders.swap_remove(oldest);
        }
        self.key_holders.push((from, now_s));
    }
}
