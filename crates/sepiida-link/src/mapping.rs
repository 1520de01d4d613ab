//! How the glider's states, values and parameters are spelled in MAVLink.
//!
//! # Mode
//! HEARTBEAT carries `type` = MAV_TYPE_SUBMARINE, `autopilot` = MAV_AUTOPILOT_GENERIC, and:
//!
//! | flight software | custom_mode | base_mode flags               | system_status |
//! |-----------------|-------------|-------------------------------|---------------|
//! | IDLE            | 1           | CUSTOM                        | STANDBY       |
//! | MISSION         | 2           | CUSTOM, AUTO, SAFETY_ARMED    | ACTIVE        |
//! | COMPLETE        | 3           | CUSTOM                        | STANDBY       |
//! | ABORT           | 4           | CUSTOM, AUTO, SAFETY_ARMED    | EMERGENCY     |
//! | SURFACED        | 5           | CUSTOM                        | CRITICAL      |
//!
//! "Armed" means the flight software is driving the actuators on its own (a mission or the
//! recovery); in IDLE and COMPLETE it holds them. SURFACED is CRITICAL, not EMERGENCY: the
//! vehicle is safe at the surface but aborted and waiting to be picked up. custom_mode 0
//! is never sent (it is what a GCS shows before the first heartbeat).
//!
//! # Parameters
//! Real parameters go as MAV_PARAM_TYPE_REAL32, Integer and Flag parameters as
//! MAV_PARAM_TYPE_INT32 with the **C-cast** encoding (the value field holds the number as a
//! float, as ArduPilot and pymavlink's `param_set_send` do; announced by
//! MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST in AUTOPILOT_VERSION). Every integer
//! parameter is below 2²⁴, so the cast is exact. A float from the wire becomes the f64
//! with the shortest decimal form that rounds to it (0.35f32 → 0.35), so bounds such as
//! `PIT_I_MAX ≤ 0.1` accept the 0.1 a user typed.

use mavlink::dialects::common::*;
use mavlink::types::CharArray;
use sepiida_fsw::params::{ParamKind, ParamSpec};
use sepiida_fsw::{Mode, ModeKind};

/// The flight-software mode as MAVLink sees it (the `custom_mode` values).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum GliderMode {
    /// No mission running; actuators held.
    Idle = 1,
    /// A mission is running.
    Mission = 2,
    /// The mission finished.
    Complete = 3,
    /// Recovering after an abort.
    Abort = 4,
    /// At the surface after an abort.
    Surfaced = 5,
}

impl GliderMode {
    /// Every mode.
    pub const ALL: [GliderMode; 5] = [
        GliderMode::Idle,
        GliderMode::Mission,
        GliderMode::Complete,
        GliderMode::Abort,
        GliderMode::Surfaced,
    ];

    /// The flight software's mode as MAVLink spells it.
    pub fn of(mode: &Mode) -> Self {
        mode.kind().into()
    }

    /// From HEARTBEAT or DO_SET_MODE `custom_mode`.
    pub fn from_custom_mode(v: u32) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.custom_mode() == v)
    }

    /// The flight software's mode.
    pub fn kind(self) -> ModeKind {
        match self {
            GliderMode::Idle => ModeKind::Idle,
            GliderMode::Mission => ModeKind::Mission,
            GliderMode::Complete => ModeKind::Complete,
            GliderMode::Abort => ModeKind::Abort,
            GliderMode::Surfaced => ModeKind::Surfaced,
        }
    }

    /// The flight software's name of the mode.
    pub fn name(self) -> &'static str {
        self.kind().name()
    }

    /// HEARTBEAT `custom_mode`.
    pub fn custom_mode(self) -> u32 {
        self as u32
    }

    /// Driving the actuators autonomously (mission or recovery).
    pub fn armed(self) -> bool {
        matches!(self, GliderMode::Mission | GliderMode::Abort)
    }

    /// HEARTBEAT `base_mode`.
    pub fn base_mode(self) -> MavModeFlag {
        let mut f = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
        if self.armed() {
            f |= MavModeFlag::MAV_MODE_FLAG_AUTO_ENABLED | MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
        }
        f
    }

    /// HEARTBEAT `system_status`.
    pub fn system_status(self) -> MavState {
        match self {
            GliderMode::Idle | GliderMode::Complete => MavState::MAV_STATE_STANDBY,
            GliderMode::Mission => MavState::MAV_STATE_ACTIVE,
            GliderMode::Abort => MavState::MAV_STATE_EMERGENCY,
            GliderMode::Surfaced => MavState::MAV_STATE_CRITICAL,
        }
    }
}

impl From<ModeKind> for GliderMode {
    fn from(k: ModeKind) -> Self {
        match k {
            ModeKind::Idle => GliderMode::Idle,
            ModeKind::Mission => GliderMode::Mission,
            ModeKind::Complete => GliderMode::Complete,
            ModeKind::Abort => GliderMode::Abort,
            ModeKind::Surfaced => GliderMode::Surfaced,
        }
    }
}

/// How an abort's STATUSTEXT begins (`ABORT <code>: <reason>`, sent at EMERGENCY severity),
/// so that a ground station can tell one from the vehicle's other texts.
pub const ABORT_TEXT_PREFIX: &str = "ABORT ";

/// The STATUSTEXT of an abort.
pub fn abort_text(reason: &sepiida_fsw::abort::AbortReason) -> String {
    format!("{ABORT_TEXT_PREFIX}{}: {reason}", reason.code())
}

/// A STATUSTEXT that reports an abort: EMERGENCY severity, or an abort's text.
pub fn is_abort_text(severity: MavSeverity, text: &str) -> bool {
    severity == MavSeverity::MAV_SEVERITY_EMERGENCY || text.starts_with(ABORT_TEXT_PREFIX)
}

/// The STATUSTEXT a vehicle sends when it has taken an uploaded mission:
/// `mission NAME loaded (N steps)`. Made and recognised by this pair only, so the ground's
/// reading cannot drift from the vehicle's wording.
pub fn mission_loaded_text(name: &str, steps: usize) -> String {
    format!("mission {name} loaded ({steps} steps)")
}

/// Whether a STATUSTEXT is [`mission_loaded_text`]'s.
pub fn is_mission_loaded_text(text: &str) -> bool {
    text.starts_with("mission ") && text.ends_with(" steps)") && text.contains(" loaded (")
}

/// A STATUSTEXT severity as people read it (EMERGENCY … DEBUG).
pub fn severity_name(s: MavSeverity) -> &'static str {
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

/// Errors and worse (ERROR, CRITICAL, ALERT, EMERGENCY): the severities of refusals,
/// faults and aborts.
pub fn is_error_severity(s: MavSeverity) -> bool {
    (s as u8) <= MavSeverity::MAV_SEVERITY_ERROR as u8
}

/// The vehicle's HEARTBEAT in `mode`.
pub fn heartbeat(mode: GliderMode) -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: mode.custom_mode(),
        mavtype: MavType::MAV_TYPE_SUBMARINE,
        autopilot: MavAutopilot::MAV_AUTOPILOT_GENERIC,
        base_mode: mode.base_mode(),
        system_status: mode.system_status(),
        mavlink_version: 3,
    })
}

/// Text in a fixed MAVLink char array: cut at a character boundary, NUL-padded.
pub fn chars<const N: usize>(text: &str) -> CharArray<N> {
    let mut data = [0u8; N];
    let mut end = text.len().min(N);
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    data[..end].copy_from_slice(&text.as_bytes()[..end]);
    CharArray::new(data)
}

/// A MAVLink char array as text (invalid UTF-8 replaced, stops at the first NUL).
pub fn text_of<const N: usize>(c: &CharArray<N>) -> String {
    let bytes: &[u8; N] = c;
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(N);
    String::from_utf8_lossy(&bytes[..end]).into_owned()
}

/// Longest STATUSTEXT we send, in chunks of 50 bytes (the rest is cut).
pub const MAX_STATUSTEXT_LEN: usize = 4 * 50;

/// `text` in ASCII: the units and signs our messages use (m·s, cm³, µs, °, ≤, −, …) spelt
/// out, anything else as `?`. STATUSTEXT is a `char` array: pymavlink decodes it as ASCII,
/// and a client that does not reassemble UTF-8 across chunks would show broken characters.
pub fn ascii_safe(text: &str) -> std::borrow::Cow<'_, str> {
    if text.is_ascii() {
        return std::borrow::Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            c if c.is_ascii() => out.push(c),
            '·' | '×' => out.push('*'),
            '²' => out.push_str("^2"),
            '³' => out.push_str("^3"),
            'µ' | 'μ' => out.push('u'),
            '°' => out.push_str(" deg"),
            '≤' => out.push_str("<="),
            '≥' => out.push_str(">="),
            '±' => out.push_str("+/-"),
            '−' | '–' | '—' => out.push('-'),
            '…' => out.push_str("..."),
            '→' => out.push_str("->"),
            '‘' | '’' => out.push('\''),
            '“' | '”' => out.push('"'),
            'θ' => out.push_str("theta"),
            _ => out.push('?'),
        }
    }
    std::borrow::Cow::Owned(out)
}

/// STATUSTEXT messages for `text` (made ASCII by [`ascii_safe`]): one when it fits in 50
/// bytes, else chunks sharing the non-zero `id` with `chunk_seq` 0, 1, … (MAVLink 2 long
/// STATUSTEXT); the last chunk is shorter than 50 bytes (an empty one is added if needed) so
/// the receiver knows it ended.
pub fn statustext(severity: MavSeverity, text: &str, id: u16) -> Vec<MavMessage> {
    let text = ascii_safe(text);
    let text = text.as_ref();
    let mut end = text.len().min(MAX_STATUSTEXT_LEN);
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let text = &text[..end];
    if text.len() <= 50 {
        return vec![MavMessage::STATUSTEXT(STATUSTEXT_DATA {
            severity,
            text: chars(text),
            id: 0,
            chunk_seq: 0,
        })];
    }
    // Chunks of exactly 50 bytes, the last one shorter (NUL-terminated; an empty one when
    // the text fills its chunks exactly), as the MAVLink spec has it. A chunk may end inside
    // a multi-byte character: the receiver reassembles bytes before decoding.
    let mut out = Vec::new();
    let mut rest = text.as_bytes();
    let mut seq = 0u8;
    loop {
        let cut = rest.len().min(50);
        let mut data = [0u8; 50];
        data[..cut].copy_from_slice(&rest[..cut]);
        out.push(MavMessage::STATUSTEXT(STATUSTEXT_DATA {
            severity,
            text: CharArray::new(data),
            id: id.max(1),
            chunk_seq: seq,
        }));
        rest = &rest[cut..];
        seq += 1;
        if cut < 50 {
            break;
        }
    }
    out
}

/// The MAVLink type of a parameter kind.
pub fn param_type(kind: ParamKind) -> MavParamType {
    match kind {
        ParamKind::Real => MavParamType::MAV_PARAM_TYPE_REAL32,
        ParamKind::Integer | ParamKind::Flag => MavParamType::MAV_PARAM_TYPE_INT32,
    }
}

/// PARAM_VALUE for parameter `index` of `count`.
pub fn param_value(spec: &ParamSpec, value: f64, index: usize, count: usize) -> MavMessage {
    MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
        param_value: value as f32,
        param_count: count.min(u16::MAX as usize) as u16,
        param_index: index.min(u16::MAX as usize) as u16,
        param_id: chars(spec.name),
        param_type: param_type(spec.kind),
    })
}

/// A parameter value from the wire (C-cast float) as the f64 a person meant: the shortest
/// decimal that rounds to the same f32.
pub fn value_from_wire(v: f32) -> f64 {
    if !v.is_finite() {
        return v as f64;
    }
    // Display prints the shortest string that round-trips to the same f32.
    format!("{v}").parse().unwrap_or(v as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mission_loaded_text_is_recognised_and_others_are_not() {
        let t = mission_loaded_text("yo-2-8m", 5);
        assert_eq!(t, "mission yo-2-8m loaded (5 steps)");
        assert!(is_mission_loaded_text(&t));
        for other in [
            "cannot start: no mission loaded (upload /mission.toml)",
            "mission rejected: step[1].depth_m",
            "log loaded",
        ] {
            assert!(!is_mission_loaded_text(other), "{other}");
        }
    }
}
