//! The parameter exchanges: [`ParamList`], [`ParamGet`], [`ParamSet`]. A vehicle's
//! PARAM_ERROR (or, from a vehicle that predates it, a STATUSTEXT naming the parameter) ends
//! an exchange as refused.

use super::exchange::{Attempts, Due, Exchange, GcsError, Retry};
use super::{Inbox, StatusText, Target};
use crate::mapping::{chars, text_of, value_from_wire};
use mavlink::dialects::common::*;

/// One parameter as listed.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamEntry {
    /// Name.
    pub name: String,
    /// Value (as sent: f32 widened to the shortest matching decimal).
    pub value: f64,
    /// Index in the vehicle's list.
    pub index: u16,
    /// MAVLink type.
    pub param_type: MavParamType,
}

fn entry(p: &PARAM_VALUE_DATA) -> ParamEntry {
    ParamEntry {
        name: text_of(&p.param_id),
        value: value_from_wire(p.param_value),
        index: p.param_index,
        param_type: p.param_type,
    }
}

/// PARAM_REQUEST_LIST, then PARAM_REQUEST_READ by index for whatever did not arrive.
#[derive(Debug, Clone)]
pub struct ParamList {
    target: Target,
    attempts: Attempts,
    got: Vec<Option<ParamEntry>>,
}

impl ParamList {
    /// List every parameter of `target`.
    pub fn new(target: Target, retry: Retry) -> Self {
        Self {
            target,
            attempts: Attempts::new(retry),
            got: Vec::new(),
        }
    }
}

/// Largest parameter count believed (a corrupt count must not allocate without bound).
const MAX_PARAMS: usize = 4096;

impl Exchange for ParamList {
    type Output = Vec<ParamEntry>;

    fn step(
        &mut self,
        now_s: f64,
        inbox: &Inbox,
        out: &mut Vec<MavMessage>,
    ) -> Option<Result<Vec<ParamEntry>, GcsError>> {
        for f in &inbox.frames {
            if let MavMessage::PARAM_VALUE(p) = &f.message {
                let n = (p.param_count as usize).min(MAX_PARAMS);
                if self.got.len() != n {
                    self.got.resize(n, None);
                }
                if let Some(slot) = self.got.get_mut(p.param_index as usize) {
                    if slot.is_none() {
                        self.attempts.progress();
                    }
                    *slot = Some(entry(p));
                }
            }
        }
        if !self.got.is_empty() && self.got.iter().all(Option::is_some) {
            return Some(Ok(self.got.iter().flatten().cloned().collect()));
        }
        match self.attempts.due(now_s) {
            Due::Wait => None,
            Due::GiveUp => Some(Err(self.attempts.no_answer("the parameter list"))),
            Due::Send if self.got.is_empty() => {
                out.push(MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
                    target_system: self.target.system,
                    target_component: self.target.component,
                }));
                None
            }
            Due::Send => {
                // Ask for up to 16 of the missing ones at a time.
                for i in self
                    .got
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| v.is_none())
                    .map(|(i, _)| i)
                    .take(16)
                {
                    out.push(MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
                        param_index: i as i16,
                        target_system: self.target.system,
                        target_component: self.target.component,
                        param_id: chars(""),
                    }));
                }
                None
            }
        }
    }
}

/// True when `text` is the vehicle's reason about parameter `name` (every parameter
/// refusal names it in backquotes).
fn about_param(t: &StatusText, name: &str) -> bool {
    (t.severity as u8) <= MavSeverity::MAV_SEVERITY_WARNING as u8
        && t.text.contains(&format!("`{name}`"))
}

/// PARAM_REQUEST_READ by name or index.
#[derive(Debug, Clone)]
pub struct ParamGet {
    target: Target,
    attempts: Attempts,
    name: Option<String>,
    index: i16,
}

impl ParamGet {
    /// Read parameter `name`.
    pub fn by_name(target: Target, name: &str, retry: Retry) -> Self {
        Self {
            target,
            attempts: Attempts::new(retry),
            name: Some(name.to_string()),
            index: -1,
        }
    }

    /// Read the parameter at `index`.
    pub fn by_index(target: Target, index: u16, retry: Retry) -> Self {
        Self {
            target,
            attempts: Attempts::new(retry),
            name: None,
            index: index.min(i16::MAX as u16) as i16,
        }
    }
}

impl ParamGet {
    fn is_about(&self, e: &PARAM_ERROR_DATA) -> bool {
        match &self.name {
            Some(n) => text_of(&e.param_id) == *n,
            None => e.param_index == self.index,
        }
    }
}

impl Exchange for ParamGet {
    type Output = ParamEntry;

    fn step(
        &mut self,
        now_s: f64,
        inbox: &Inbox,
        out: &mut Vec<MavMessage>,
    ) -> Option<Result<ParamEntry, GcsError>> {
        for f in &inbox.frames {
            if let MavMessage::PARAM_VALUE(p) = &f.message {
                let e = entry(p);
                let matches = match &self.name {
                    Some(n) => e.name == *n,
                    None => e.index as i16 == self.index,
                };
                if matches {
                    return Some(Ok(e));
                }
            }
        }
        let what = match &self.name {
            Some(n) => n.clone(),
            None => format!("parameter #{}", self.index),
        };
        let reason = |e: &PARAM_ERROR_DATA| {
            inbox
                .texts
                .iter()
                .find(|t| (t.severity as u8) <= MavSeverity::MAV_SEVERITY_WARNING as u8)
                .map_or_else(|| format!("{:?}", e.error), |t| t.text.clone())
        };
        if let Some(e) = inbox.frames.iter().find_map(|f| match &f.message {
            MavMessage::PARAM_ERROR(e) if self.is_about(e) => Some(e),
            _ => None,
        }) {
            return Some(Err(GcsError::Refused {
                what,
                reason: reason(e),
            }));
        }
        if let Some(t) = inbox.texts.iter().find(|t| match &self.name {
            Some(n) => about_param(t, n),
            None => t.text.contains(&format!("index {}", self.index)),
        }) {
            return Some(Err(GcsError::Refused {
                what,
                reason: t.text.clone(),
            }));
        }
        match self.attempts.due(now_s) {
            Due::Wait => None,
            Due::GiveUp => Some(Err(self.attempts.no_answer(what))),
            Due::Send => {
                out.push(MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
                    param_index: self.index,
                    target_system: self.target.system,
                    target_component: self.target.component,
                    param_id: chars(self.name.as_deref().unwrap_or("")),
                }));
                None
            }
        }
    }
}

/// PARAM_SET, answered by PARAM_VALUE: the new value when accepted, the unchanged one
/// plus a STATUSTEXT reason when refused.
///
/// A PARAM_VALUE of the name with another value and no reason is not taken as the answer
/// at once: it may be an entry of a parameter list that the vehicle streamed before our
/// PARAM_SET reached it, or our PARAM_SET may still be queued behind a busy vehicle's other
/// work. When an attempt times out with only the old value heard, the set is sent again;
/// it is refused with that value only when the old value is all that answers
/// [`SILENT_REFUSAL_TRIES`] sets in a row (a stock vehicle refuses silently).
#[derive(Debug, Clone)]
pub struct ParamSet {
    target: Target,
    attempts: Attempts,
    name: String,
    value: f32,
    reason: Option<String>,
    /// The last other value heard since our latest PARAM_SET went out.
    other: Option<f64>,
}

/// Sets answered by the old value alone before the set counts as refused: one resend, so
/// that a value streamed before the vehicle read our set is never taken for its answer.
pub const SILENT_REFUSAL_TRIES: u32 = 2;

impl ParamSet {
    /// Set `name` to `value`.
    pub fn new(target: Target, name: &str, value: f64, retry: Retry) -> Self {
        Self {
            target,
            attempts: Attempts::new(retry),
            name: name.to_string(),
            value: value as f32,
            reason: None,
            other: None,
        }
    }

    fn refused(&self, current: Option<f64>) -> Option<Result<f64, GcsError>> {
        Some(Err(GcsError::ParamRefused {
            name: self.name.clone(),
            current,
            reason: self.reason.clone(),
        }))
    }
}

impl Exchange for ParamSet {
    type Output = f64;

    fn step(
        &mut self,
        now_s: f64,
        inbox: &Inbox,
        out: &mut Vec<MavMessage>,
    ) -> Option<Result<f64, GcsError>> {
        if let Some(t) = inbox.texts.iter().find(|t| about_param(t, &self.name)) {
            self.reason = Some(t.text.clone());
        }
        for f in &inbox.frames {
            if let MavMessage::PARAM_ERROR(e) = &f.message
                && text_of(&e.param_id) == self.name
                && self.reason.is_none()
            {
                self.reason = Some(format!("{:?}", e.error));
            }
        }
        for f in &inbox.frames {
            if let MavMessage::PARAM_VALUE(p) = &f.message
                && text_of(&p.param_id) == self.name
            {
                let v = value_from_wire(p.param_value);
                if p.param_value == self.value && self.reason.is_none() {
                    return Some(Ok(v));
                }
                if self.reason.is_some() {
                    return self.refused(Some(v));
                }
                // Heard before our first PARAM_SET went out, it cannot be its answer.
                if self.attempts.sent_s.is_some() {
                    self.other = Some(v);
                }
            }
        }
        // A reason and the unchanged value: the vehicle's refusal, whichever came first.
        if self.reason.is_some() && self.other.is_some() {
            return self.refused(self.other);
        }
        match self.attempts.due(now_s) {
            Due::Wait => None,
            // A reason without a value: the parameter does not exist there.
            _ if self.reason.is_some() => self.refused(self.other),
            // Only the old value answered each of the last sets (`due` has just counted
            // the next one): refused silently.
            _ if self.other.is_some() && self.attempts.tries > SILENT_REFUSAL_TRIES => {
                self.refused(self.other)
            }
            Due::GiveUp if self.other.is_some() => self.refused(self.other),
            Due::GiveUp => Some(Err(self
                .attempts
                .no_answer(format!("setting {}", self.name)))),
            Due::Send => {
                // What answers this set is judged afresh: an old value heard before it
                // may have crossed it on the way.
                self.other = None;
                // The type the registry gives it (a vehicle of another build may have
                // parameters we do not know: those go as REAL32).
                let param_type = sepiida_fsw::params::Registry::spec(&self.name)
                    .map_or(MavParamType::MAV_PARAM_TYPE_REAL32, |s| {
                        crate::mapping::param_type(s.kind)
                    });
                out.push(MavMessage::PARAM_SET(PARAM_SET_DATA {
                    param_value: self.value,
                    target_system: self.target.system,
                    target_component: self.target.component,
                    param_id: chars(&self.name),
                    param_type,
                }));
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::{Auth, Frame};
    use mavlink::{MavHeader, MavlinkVersion};

    const TARGET: Target = Target {
        system: 1,
        component: 1,
    };

    fn value(name: &str, v: f32) -> Inbox {
        Inbox {
            frames: vec![Frame {
                version: MavlinkVersion::V2,
                header: MavHeader::default(),
                message: MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
                    param_value: v,
                    param_count: 20,
                    param_index: 3,
                    param_id: chars(name),
                    param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
                }),
                auth: Auth::Unsigned,
                signature: None,
                clock_sync: false,
            }],
            texts: vec![],
        }
    }

    fn sent_set(out: &[MavMessage]) -> bool {
        out.iter().any(|m| matches!(m, MavMessage::PARAM_SET(_)))
    }

    #[test]
    fn an_old_value_streamed_before_the_answer_is_not_taken_for_a_refusal() {
        let mut set = ParamSet::new(TARGET, "PIT_KP", 0.35, Retry::default());
        let mut out = Vec::new();
        // A list entry already on its way when the set starts: ignored, the set goes out.
        assert!(set.step(0.0, &value("PIT_KP", 0.3), &mut out).is_none());
        assert!(sent_set(&out));
        // Another one after it: still not the answer…
        assert!(set.step(0.1, &value("PIT_KP", 0.3), &mut out).is_none());
        // …the answer with the new value is.
        let got = set.step(0.2, &value("PIT_KP", 0.35), &mut out);
        assert_eq!(got.unwrap().unwrap(), value_from_wire(0.35));
    }

    #[test]
    fn an_old_value_then_a_timeout_sends_the_set_again_and_its_answer_counts() {
        // A busy vehicle: the old value (a list entry) arrives, and our set's answer takes
        // longer than one timeout.
        let mut set = ParamSet::new(TARGET, "PIT_KP", 0.35, Retry::default());
        let mut out = Vec::new();
        assert!(set.step(0.0, &Inbox::default(), &mut out).is_none());
        assert!(sent_set(&out));
        assert!(set.step(0.1, &value("PIT_KP", 0.3), &mut out).is_none());
        out.clear();
        let t = Retry::default().timeout_s + 0.01;
        assert!(
            set.step(t, &Inbox::default(), &mut out).is_none(),
            "not a refusal yet"
        );
        assert!(sent_set(&out), "the set goes out again");
        let got = set.step(t + 0.2, &value("PIT_KP", 0.35), &mut out);
        assert_eq!(got.unwrap().unwrap(), value_from_wire(0.35));
    }

    #[test]
    fn the_old_value_alone_after_a_resend_is_a_silent_refusal() {
        let timeout = Retry::default().timeout_s;
        let mut set = ParamSet::new(TARGET, "PIT_KP", 0.35, Retry::default());
        let mut out = Vec::new();
        assert!(set.step(0.0, &Inbox::default(), &mut out).is_none());
        assert!(set.step(0.1, &value("PIT_KP", 0.3), &mut out).is_none());
        assert!(set.step(0.5, &Inbox::default(), &mut out).is_none());
        // The first timeout resends…
        assert!(
            set.step(timeout + 0.01, &Inbox::default(), &mut out)
                .is_none()
        );
        // …and the old value answers that one too.
        assert!(
            set.step(timeout + 0.1, &value("PIT_KP", 0.3), &mut out)
                .is_none()
        );
        out.clear();
        match set.step(2.0 * timeout + 0.02, &Inbox::default(), &mut out) {
            Some(Err(GcsError::ParamRefused {
                current, reason, ..
            })) => {
                assert_eq!(current, Some(value_from_wire(0.3)));
                assert_eq!(reason, None);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_reason_with_the_old_value_refuses_at_once() {
        let mut set = ParamSet::new(TARGET, "PIT_KP", 9.0, Retry::default());
        let mut out = Vec::new();
        assert!(set.step(0.0, &Inbox::default(), &mut out).is_none());
        // The value first, then the vehicle's reason in the next batch.
        assert!(set.step(0.1, &value("PIT_KP", 0.3), &mut out).is_none());
        let reason = Inbox {
            frames: vec![],
            texts: vec![StatusText {
                severity: MavSeverity::MAV_SEVERITY_WARNING,
                text: "`PIT_KP` = 9 is not allowed: allowed [0, 2]".into(),
                t_s: 0.2,
            }],
        };
        match set.step(0.2, &reason, &mut out) {
            Some(Err(GcsError::ParamRefused {
                current, reason, ..
            })) => {
                assert_eq!(current, Some(value_from_wire(0.3)));
                assert!(reason.unwrap().contains("allowed [0, 2]"));
            }
            other => panic!("{other:?}"),
        }
    }
}
