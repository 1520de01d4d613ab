//! The parameter protocol over the flight software's registry.

use super::common;

use common::{Bench, Dir};
use sepiida_fsw::params::SPECS;
use sepiida_link::mapping::chars;
use sepiida_link::mavlink::dialects::common::*;
use sepiida_link::{GcsError, ParamGet, ParamList, ParamSet, Retry};

#[test]
fn list_streams_every_parameter_with_count_and_index() {
    let mut b = Bench::new();
    b.send(&MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 1,
    }));
    let values: Vec<&PARAM_VALUE_DATA> = b
        .seen
        .iter()
        .filter_map(|m| match m {
            MavMessage::PARAM_VALUE(p) => Some(p),
            _ => None,
        })
        .collect();
    assert_eq!(values.len(), SPECS.len());
    for (i, (p, spec)) in values.iter().zip(SPECS).enumerate() {
        assert_eq!(p.param_count as usize, SPECS.len());
        assert_eq!(p.param_index as usize, i);
        assert_eq!(sepiida_link::mapping::text_of(&p.param_id), spec.name);
        assert_eq!(p.param_value, spec.default as f32);
    }
    let loop_hz = values.iter().find(|p| p.param_index == 0).unwrap();
    assert_eq!(loop_hz.param_type, MavParamType::MAV_PARAM_TYPE_INT32);
    assert_eq!(loop_hz.param_value, 50.0, "INT32 values are C-cast floats");
    assert_eq!(values[1].param_type, MavParamType::MAV_PARAM_TYPE_REAL32);
}

#[test]
fn list_client_fills_gaps_when_values_are_lost() {
    let mut b = Bench::new();
    // Lose every fifth PARAM_VALUE of the first burst.
    let mut n = 0u32;
    b.drop = Box::new(move |dir, _| {
        n += 1;
        dir == Dir::ToGround && n.is_multiple_of(5) && n < 40
    });
    let target = b.ground.target();
    let list = b
        .run(&mut ParamList::new(target, Retry::default()))
        .unwrap();
    assert_eq!(list.len(), SPECS.len());
    for (e, s) in list.iter().zip(SPECS) {
        assert_eq!(e.name, s.name);
    }
}

#[test]
fn read_by_name_and_by_index() {
    let mut b = Bench::new();
    let target = b.ground.target();
    let by_name = b
        .run(&mut ParamGet::by_name(target, "PIT_KD", Retry::default()))
        .unwrap();
    assert_eq!(by_name.value, 0.5);
    assert_eq!(
        by_name.index as usize,
        SPECS.iter().position(|s| s.name == "PIT_KD").unwrap()
    );
    let by_index = b
        .run(&mut ParamGet::by_index(
            target,
            by_name.index,
            Retry::default(),
        ))
        .unwrap();
    assert_eq!(by_index, by_name);
    let e = b
        .run(&mut ParamGet::by_name(target, "NOPE", Retry::default()))
        .unwrap_err();
    assert!(
        matches!(&e, GcsError::Refused { reason, .. } if reason == "no parameter named `NOPE`"),
        "{e}"
    );
}

#[test]
fn accepted_set_answers_the_new_value_and_changes_the_registry() {
    let mut b = Bench::new();
    let target = b.ground.target();
    let v = b
        .run(&mut ParamSet::new(target, "PIT_KP", 0.35, Retry::default()))
        .unwrap();
    assert_eq!(v, 0.35);
    // The f32 on the wire becomes the decimal the user meant, not 0.3499999940395355.
    assert_eq!(b.fsw.params().get("PIT_KP"), Some(0.35));
    // At the bound: f32(0.1) > 0.1, yet 0.1 is accepted for PIT_I_MAX ≤ 0.1.
    assert_eq!(
        b.run(&mut ParamSet::new(
            target,
            "PIT_I_MAX",
            0.1,
            Retry::default()
        )),
        Ok(0.1)
    );
    assert_eq!(
        b.run(&mut ParamSet::new(
            target,
            "LOOP_HZ",
            100.0,
            Retry::default()
        )),
        Ok(100.0)
    );
    assert_eq!(b.fsw.params().get("LOOP_HZ"), Some(100.0));
}

#[test]
fn echoing_the_shown_value_keeps_the_exact_value() {
    let mut b = Bench::new();
    b.fsw.set_param("WATER_RHO", 1025.3).unwrap();
    b.send(&MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: 1025.3f32,
        target_system: 1,
        target_component: 1,
        param_id: chars("WATER_RHO"),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    }));
    assert_eq!(b.fsw.params().get("WATER_RHO"), Some(1025.3));
}

#[test]
fn refused_set_answers_the_unchanged_value_and_a_statustext_reason() {
    let mut b = Bench::new();
    b.send(&MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: 5.0,
        target_system: 1,
        target_component: 1,
        param_id: chars("PIT_KP"),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    }));
    let text = b.seen.iter().find_map(|m| match m {
        MavMessage::STATUSTEXT(s) => Some(sepiida_link::mapping::text_of(&s.text)),
        _ => None,
    });
    assert_eq!(
        text.as_deref(),
        Some("`PIT_KP` = 5 is not allowed: [0, 2] m/rad")
    );
    let value = b.seen.iter().find_map(|m| match m {
        MavMessage::PARAM_VALUE(p) => Some(p.param_value),
        _ => None,
    });
    assert_eq!(value, Some(0.3), "the unchanged value");
    assert_eq!(b.fsw.params().get("PIT_KP"), Some(0.3));

    // Through the client: the reason and the value it kept.
    let target = b.ground.target();
    let e = b
        .run(&mut ParamSet::new(
            target,
            "LOOP_HZ",
            50.5,
            Retry::default(),
        ))
        .unwrap_err();
    assert_eq!(
        e,
        GcsError::ParamRefused {
            name: "LOOP_HZ".into(),
            current: Some(50.0),
            reason: Some("`LOOP_HZ` = 50.5 is not allowed: [10, 200] Hz (whole number)".into()),
        }
    );
    // A rule across parameters is a refusal like any other.
    let e = b
        .run(&mut ParamSet::new(
            target,
            "DEP_WARN",
            70.0,
            Retry::default(),
        ))
        .unwrap_err();
    assert!(e.to_string().contains("less than DEP_ABORT"), "{e}");
    // An unknown name has no value to answer with: the reason alone.
    let e = b
        .run(&mut ParamSet::new(target, "NOPE", 1.0, Retry::default()))
        .unwrap_err();
    assert_eq!(
        e,
        GcsError::ParamRefused {
            name: "NOPE".into(),
            current: None,
            reason: Some("no parameter named `NOPE`".into())
        }
    );
}

#[test]
fn a_dead_link_gives_a_clear_error_after_the_retries() {
    let mut b = Bench::new();
    b.drop = Box::new(|_, _| true);
    let target = b.ground.target();
    let retry = Retry {
        timeout_s: 0.5,
        attempts: 3,
    };
    let t0 = b.t;
    let e = b
        .run(&mut ParamSet::new(target, "PIT_KP", 0.2, retry))
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "the vehicle did not answer setting PIT_KP (3 tries, 0.5 s each)"
    );
    assert!(b.t - t0 >= 1.5 - 1e-9);
}

#[test]
fn messages_for_another_system_are_ignored() {
    let mut b = Bench::new();
    b.send(&MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: 0.1,
        target_system: 42,
        target_component: 1,
        param_id: chars("PIT_KP"),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    }));
    assert!(b.seen.is_empty());
    assert_eq!(b.fsw.params().get("PIT_KP"), Some(0.3));
    assert_eq!(b.link.stats().not_for_us, 1);
}
