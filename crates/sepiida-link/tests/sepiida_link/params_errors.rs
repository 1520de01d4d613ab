//! PARAM_ERROR for names and indexes the vehicle does not have (the dialect has the
//! message; before, only a STATUSTEXT said so).

use crate::common::Bench;
use sepiida_link::mapping::{chars, text_of};
use sepiida_link::mavlink::dialects::common::*;

#[test]
fn unknown_parameters_are_answered_with_param_error() {
    let mut b = Bench::new();
    b.send(&MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: -1,
        target_system: 1,
        target_component: 1,
        param_id: chars("NOPE"),
    }));
    b.send(&MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: 999,
        target_system: 1,
        target_component: 1,
        param_id: chars(""),
    }));
    b.send(&MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: 1.0,
        target_system: 1,
        target_component: 1,
        param_id: chars("NOPE"),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    }));
    b.send(&MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: 99.0,
        target_system: 1,
        target_component: 1,
        param_id: chars("PIT_KP"),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    }));
    let errors: Vec<(String, i16, MavParamError)> = b
        .seen
        .iter()
        .filter_map(|m| match m {
            MavMessage::PARAM_ERROR(e) => Some((text_of(&e.param_id), e.param_index, e.error)),
            _ => None,
        })
        .collect();
    use MavParamError::*;
    let kp = sepiida_fsw::params::SPECS
        .iter()
        .position(|s| s.name == "PIT_KP")
        .unwrap() as i16;
    assert_eq!(
        errors,
        [
            ("NOPE".to_string(), -1, MAV_PARAM_ERROR_DOES_NOT_EXIST),
            (String::new(), 999, MAV_PARAM_ERROR_DOES_NOT_EXIST),
            ("NOPE".to_string(), -1, MAV_PARAM_ERROR_DOES_NOT_EXIST),
            ("PIT_KP".to_string(), kp, MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE),
        ]
    );
}
