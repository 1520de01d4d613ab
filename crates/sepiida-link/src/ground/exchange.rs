//! What every exchange shares: the [`Exchange`] trait, [`Retry`] and the send-and-wait
//! bookkeeping, and [`GcsError`].

use crate::ftp::FtpError;
use mavlink::dialects::common::{MavMessage, MavResult};

use super::Inbox;

/// Why an exchange failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GcsError {
    /// No answer after every retry.
    #[error("the vehicle did not answer {what} ({attempts} tries, {timeout_s} s each)")]
    NoAnswer {
        /// What was asked.
        what: String,
        /// Tries made.
        attempts: u32,
        /// Wait per try (s).
        timeout_s: f64,
    },
    /// The vehicle answered a command with a COMMAND_ACK other than ACCEPTED.
    #[error("{what} refused: {}", refusal_text(*result, reason.as_deref()))]
    CommandRefused {
        /// The command.
        what: String,
        /// The ACK's result.
        result: MavResult,
        /// The vehicle's reason (the STATUSTEXT before the ACK), when it gave one.
        reason: Option<String>,
    },
    /// The vehicle refused, with its reason when it gave one.
    #[error("{what} refused: {reason}")]
    Refused {
        /// What was asked.
        what: String,
        /// The vehicle's reason.
        reason: String,
    },
    /// An FTP request was answered with a NAK.
    #[error("{what} refused: {}", if text.is_empty() { format!("{code:?}") } else { text.clone() })]
    FtpRefused {
        /// What was asked.
        what: String,
        /// The NAK's error code.
        code: FtpError,
        /// The vehicle's message, when it gave one.
        text: String,
    },
    /// A parameter set was refused; the value stayed.
    #[error("{name} not set: {}", param_refusal(reason.as_deref(), *current))]
    ParamRefused {
        /// The parameter.
        name: String,
        /// The value it kept, when the vehicle said.
        current: Option<f64>,
        /// The vehicle's reason, when it gave one.
        reason: Option<String>,
    },
    /// An answer that makes no sense.
    #[error("protocol error: {0}")]
    Protocol(String),
}

/// How long to wait for an answer and how often to ask.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Retry {
    /// Wait per try (s).
    pub timeout_s: f64,
    /// Tries before giving up.
    pub attempts: u32,
}

impl Default for Retry {
    /// 1 s × 5: a UDP link on the water either answers in well under a second or is gone.
    fn default() -> Self {
        Self {
            timeout_s: 1.0,
            attempts: 5,
        }
    }
}

/// A request/response state machine. Call `step` in a loop with the messages received
/// since the last call; it puts what to send in `out` and returns the result when done.
pub trait Exchange {
    /// What a successful exchange gives.
    type Output;
    /// Advance to `now_s`.
    fn step(
        &mut self,
        now_s: f64,
        inbox: &Inbox,
        out: &mut Vec<MavMessage>,
    ) -> Option<Result<Self::Output, GcsError>>;
}

/// Send-and-wait bookkeeping shared by the exchanges.
#[derive(Debug, Clone)]
pub(super) struct Attempts {
    pub(super) retry: Retry,
    pub(super) sent_s: Option<f64>,
    pub(super) tries: u32,
}

pub(super) enum Due {
    Send,
    Wait,
    GiveUp,
}

impl Attempts {
    pub(super) fn new(retry: Retry) -> Self {
        Self {
            retry,
            sent_s: None,
            tries: 0,
        }
    }

    pub(super) fn due(&mut self, now_s: f64) -> Due {
        match self.sent_s {
            Some(t) if now_s - t < self.retry.timeout_s => Due::Wait,
            _ if self.tries >= self.retry.attempts.max(1) => Due::GiveUp,
            _ => {
                self.sent_s = Some(now_s);
                self.tries += 1;
                Due::Send
            }
        }
    }

    /// An answer came: the next request starts a fresh count.
    pub(super) fn progress(&mut self) {
        self.sent_s = None;
        self.tries = 0;
    }

    pub(super) fn no_answer(&self, what: impl Into<String>) -> GcsError {
        GcsError::NoAnswer {
            what: what.into(),
            attempts: self.tries,
            timeout_s: self.retry.timeout_s,
        }
    }
}

fn refusal_text(result: MavResult, reason: Option<&str>) -> String {
    match reason {
        Some(t) => format!("{result:?}: {t}"),
        None => format!("{result:?}"),
    }
}

fn param_refusal(reason: Option<&str>, current: Option<f64>) -> String {
    match (reason, current) {
        (Some(r), _) => r.to_string(),
        (None, Some(v)) => format!("the vehicle kept {v}"),
        (None, None) => "refused without a reason".to_string(),
    }
}
