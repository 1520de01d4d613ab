//! The values the vehicle sends as NAMED_VALUE_FLOAT, named once for both ends.
//!
//! The vehicle end encodes a [`TelemetryValue`] with [`encode`], the ground end decodes one
//! with [`decode`]; ground stations show them by the enum, never by their text. The wire
//! names are what stock clients (pymavlink, MAVProxy, QGroundControl) see and plot: they
//! are part of the protocol and do not change. The table's order is the order in which the
//! vehicle sends them each time the stream is due.

use crate::mapping::{chars, text_of};
use mavlink::dialects::common::{MavMessage, NAMED_VALUE_FLOAT_DATA};

/// Longest name a NAMED_VALUE_FLOAT carries (its `name` is `char[10]`).
pub const MAX_NAME_LEN: usize = 10;

/// A value the vehicle sends as NAMED_VALUE_FLOAT.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum TelemetryValue {
    /// Movable-mass position: the actuator's report, or else its command.
    MassCm,
    /// Movable-mass command.
    MassCmd,
    /// Bladder volume command.
    BladderCmd,
    /// Depth estimate.
    DepthM,
    /// The running mission step.
    Step,
    /// Control deadlines missed.
    Missed,
    /// Bladder volume as the pump reports it.
    BladderCm3,
    /// Pitch reference.
    PitchRef,
    /// Pitch controller: proportional term.
    CtlP,
    /// Pitch controller: integral term.
    CtlI,
    /// Pitch controller: derivative term.
    CtlD,
    /// Pitch controller: feed-forward term.
    CtlFf,
    /// Pitch controller: the demand (sum of the terms).
    CtlDemand,
}

/// What the float of a value holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ValueKind {
    /// A real number in the value's unit.
    Real,
    /// A whole number ≥ 0, exact in the float below 2²⁴.
    Count,
    /// An index from 0, or −1 for none.
    Index,
}

/// One row of the table: how a value is spelled and what it means.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValueSpec {
    /// The value.
    pub value: TelemetryValue,
    /// Its NAMED_VALUE_FLOAT name (≤ [`MAX_NAME_LEN`] characters).
    pub wire_name: &'static str,
    /// Unit of the float ("" for counts and indices).
    pub unit: &'static str,
    /// What the float holds.
    pub kind: ValueKind,
    /// What it is, and when the vehicle sends it.
    pub description: &'static str,
}

const fn row(
    value: TelemetryValue,
    wire_name: &'static str,
    unit: &'static str,
    kind: ValueKind,
    description: &'static str,
) -> ValueSpec {
    ValueSpec {
        value,
        wire_name,
        unit,
        kind,
        description,
    }
}

/// Every value, in the enum's order, which is the order the vehicle sends them.
#[rustfmt::skip] // A table reads best as one.
pub const VALUES: [ValueSpec; 13] = {
    use TelemetryValue::*;
    use ValueKind::*;
    [
        row(MassCm,     "MASS_CM",  "cm",  Real,  "Movable-mass position: the actuator's report, or its command when it reports none. Always sent."),
        row(MassCmd,    "MASS_CMD", "cm",  Real,  "Movable-mass command. Always sent."),
        row(BladderCmd, "BLAD_CMD", "cm³", Real,  "Bladder volume command. Always sent."),
        row(DepthM,     "DEPTH_M",  "m",   Real,  "Depth estimate, positive down. Always sent."),
        row(Step,       "STEP",     "",    Index, "Running mission step from 0, −1 when none runs. Always sent."),
        row(Missed,     "MISSED",   "",    Count, "Control deadlines missed since the start. Always sent."),
        row(BladderCm3, "BLAD_CM3", "cm³", Real,  "Bladder volume as the pump reports it; only when it does."),
        row(PitchRef,   "PIT_REF",  "deg", Real,  "Pitch reference, nose up; only while a pitch controller runs."),
        row(CtlP,       "CTL_P",    "cm",  Real,  "Pitch controller's proportional term (movable-mass offset); only while one runs."),
        row(CtlI,       "CTL_I",    "cm",  Real,  "Pitch controller's integral term; only while one runs."),
        row(CtlD,       "CTL_D",    "cm",  Real,  "Pitch controller's derivative term; only while one runs."),
        row(CtlFf,      "CTL_FF",   "cm",  Real,  "Pitch controller's feed-forward term; only while one runs."),
        row(CtlDemand,  "CTL_DEM",  "cm",  Real,  "Pitch controller's demand, the sum of its terms; only while one runs."),
    ]
};

// `spec` indexes the table by the enum's discriminant: the rows must be in its order.
const _: () = {
    let mut i = 0;
    while i < VALUES.len() {
        assert!(
            VALUES[i].value as usize == i,
            "VALUES is not in TelemetryValue's order"
        );
        i += 1;
    }
};

impl TelemetryValue {
    /// Every value, in the order the vehicle sends them.
    pub fn all() -> impl Iterator<Item = TelemetryValue> {
        VALUES.iter().map(|s| s.value)
    }

    /// Its row of the table.
    pub fn spec(self) -> &'static ValueSpec {
        &VALUES[self as usize]
    }

    /// Its NAMED_VALUE_FLOAT name.
    pub fn wire_name(self) -> &'static str {
        self.spec().wire_name
    }

    /// Its unit ("" for counts and indices).
    pub fn unit(self) -> &'static str {
        self.spec().unit
    }

    /// The value a NAMED_VALUE_FLOAT name stands for (None: not one we send).
    pub fn from_wire(name: &str) -> Option<Self> {
        VALUES.iter().find(|s| s.wire_name == name).map(|s| s.value)
    }
}

impl std::fmt::Display for TelemetryValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.wire_name())
    }
}

/// The NAMED_VALUE_FLOAT that sends `value` of `what` at vehicle time `time_boot_ms`.
pub fn encode(what: TelemetryValue, value: f32, time_boot_ms: u32) -> MavMessage {
    MavMessage::NAMED_VALUE_FLOAT(NAMED_VALUE_FLOAT_DATA {
        time_boot_ms,
        value,
        name: chars(what.wire_name()),
    })
}

/// The value a NAMED_VALUE_FLOAT carries, if its name is one of ours.
pub fn decode(m: &NAMED_VALUE_FLOAT_DATA) -> Option<(TelemetryValue, f32)> {
    TelemetryValue::from_wire(&text_of(&m.name)).map(|v| (v, m.value))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_fit_named_value_float_and_are_unique() {
        let mut seen = std::collections::HashSet::new();
        for s in &VALUES {
            assert!(
                !s.wire_name.is_empty() && s.wire_name.len() <= MAX_NAME_LEN,
                "{} does not fit NAMED_VALUE_FLOAT's {MAX_NAME_LEN} characters",
                s.wire_name
            );
            assert!(s.wire_name.is_ascii(), "{} is not ASCII", s.wire_name);
            assert!(seen.insert(s.wire_name), "{} twice", s.wire_name);
            assert!(!s.description.is_empty(), "{} undescribed", s.wire_name);
        }
    }

    /// The names are the protocol: stock clients and people's scripts plot them by name.
    /// This list changes only with the protocol.
    #[test]
    fn wire_names_are_the_protocols() {
        let names: Vec<&str> = VALUES.iter().map(|s| s.wire_name).collect();
        assert_eq!(
            names,
            [
                "MASS_CM", "MASS_CMD", "BLAD_CMD", "DEPTH_M", "STEP", "MISSED", "BLAD_CM3",
                "PIT_REF", "CTL_P", "CTL_I", "CTL_D", "CTL_FF", "CTL_DEM",
            ]
        );
    }

    #[test]
    fn every_value_encodes_and_decodes_to_itself() {
        for v in TelemetryValue::all() {
            assert_eq!(TelemetryValue::from_wire(v.wire_name()), Some(v));
            let MavMessage::NAMED_VALUE_FLOAT(m) = encode(v, -12.5, 7) else {
                panic!("{v} is not a NAMED_VALUE_FLOAT")
            };
            assert_eq!(decode(&m), Some((v, -12.5)), "{v}");
        }
        assert_eq!(TelemetryValue::from_wire("MASS"), None);
        assert_eq!(TelemetryValue::from_wire("mass_cm"), None);
    }
}
