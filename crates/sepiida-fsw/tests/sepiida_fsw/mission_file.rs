//! Mission files: every kind of bad input is refused before the mission starts, with a
//! message naming the key, the value and what is allowed.

use sepiida_fsw::Mission;
use sepiida_fsw::mission::StepKind;
use sepiida_fsw::params::Registry;
use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle};

const BASE: &str = r#"
[mission]
name = "check"
time_limit_s = 600

[[step]]
kind = "hold_pitch"
pitch_deg = 0.0
duration_s = 20.0
controller = "pid"

[[step]]
kind = "pitch_sine"
amplitude_deg = 30.0
period_s = 60.0
cycles = 2
controller = "model"

[[step]]
kind = "yo"
top_m = 2.0
bottom_m = 8.0
cycles = 1
glide_angle_deg = 30.0
speed_m_s = 0.3
controller = "pid"

[[step]]
kind = "pwm_staircase"
from_pwm = 5.0
to_pwm = 17.0
step_pwm = 1.0
dwell_s = 20.0
and_back = false

[[step]]
kind = "mass_steps"
r_m_cm = [0.0, 5.08]
dwell_s = 10.0

[[step]]
kind = "pwm_cycle"
pwm = [8.0, 14.0]
dwell_s = 5.0
cycles = 2
ballast_cm3 = 450.0

[[step]]
kind = "dive"
depth_m = 10.0
glide_angle_deg = 25.0
speed_m_s = 0.25
controller = "model"

[[step]]
kind = "wait"
duration_s = 5.0

[[step]]
kind = "surface"
"#;

fn check(text: &str) -> Result<Mission, String> {
    let v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    Mission::from_toml_str(text, &v, Registry::default().values()).map_err(|e| e.to_string())
}

fn with(from: &str, to: &str) -> String {
    assert_eq!(
        BASE.matches(from).count(),
        1,
        "test setup: `{from}` must occur once"
    );
    BASE.replacen(from, to, 1)
}

#[test]
fn every_step_kind_validates() {
    let m = check(BASE).unwrap();
    let kinds: Vec<&str> = m.steps.iter().map(|s| s.kind().file_name()).collect();
    assert_eq!(
        kinds,
        [
            "hold_pitch",
            "pitch_sine",
            "yo",
            "pwm_staircase",
            "mass_steps",
            "pwm_cycle",
            "dive",
            "wait",
            "surface"
        ]
    );
}

/// Logs (serde), STATUSTEXT and the operator's text (Display) write a step's kind as the
/// file does; `StepKind::ALL` holds every kind a file can name.
#[test]
fn step_kinds_are_written_as_the_file_names_them() {
    for kind in StepKind::ALL {
        let name = kind.file_name();
        assert_eq!(serde_json::to_string(&kind).unwrap(), format!("\"{name}\""));
        assert_eq!(kind.to_string(), name);
        assert_eq!(
            serde_json::from_str::<StepKind>(&format!("\"{name}\"")).unwrap(),
            kind
        );
    }
    let m = check(BASE).unwrap();
    let mut in_file: Vec<StepKind> = m.steps.iter().map(|s| s.kind()).collect();
    let mut all = StepKind::ALL.to_vec();
    in_file.sort_by_key(|k| k.file_name());
    all.sort_by_key(|k| k.file_name());
    assert_eq!(in_file, all);
}

#[test]
fn syntax_and_key_errors() {
    let e = check(&with("time_limit_s = 600", "")).unwrap_err();
    assert!(e.contains("missing field `time_limit_s`"), "{e}");
    let e = check(&with("period_s = 60.0", "periode_s = 60.0")).unwrap_err();
    assert!(e.contains("unknown field `periode_s`"), "{e}");
    let e = check(&with("kind = \"wait\"", "kind = \"loiter\"")).unwrap_err();
    assert_eq!(
        e,
        "`step[7].kind` = \"loiter\" is not allowed: one of \"pwm_staircase\", \"mass_steps\", \
         \"pwm_cycle\", \"hold_pitch\", \"pitch_sine\", \"dive\", \"yo\", \"surface\", \"wait\" \
         (the [[step]] of line 55)"
    );
    let e = check(&with(
        "controller = \"model\"\n\n[[step]]\nkind = \"yo\"",
        "controller = \"lqg\"\n\n[[step]]\nkind = \"yo\"",
    ))
    .unwrap_err();
    assert!(e.contains("unknown variant `lqg`"), "{e}");
    let e = check(&with("cycles = 1", "cycles = -1")).unwrap_err();
    assert!(e.contains("cycles") || e.contains("invalid value"), "{e}");
    let e = check("step = []\n[mission]\nname = \"x\"\ntime_limit_s = 10\n").unwrap_err();
    assert_eq!(e, "`step` = [] is not allowed: at least one [[step]]");
}

#[test]
fn range_errors_name_the_step_and_field() {
    let cases = [
        (
            "amplitude_deg = 30.0",
            "amplitude_deg = 95.0",
            "`step[1].amplitude_deg` = 95 is not allowed: [0, 70] deg (bias ± amplitude within ±PIT_LIMIT)",
        ),
        (
            "pitch_deg = 0.0",
            "pitch_deg = 80.0",
            "`step[0].pitch_deg` = 80 is not allowed: [-70, 70] deg (within ±PIT_LIMIT)",
        ),
        (
            "period_s = 60.0",
            "period_s = 1.0",
            "`step[1].period_s` = 1 is not allowed: [5, 3600] s",
        ),
        (
            "to_pwm = 17.0",
            "to_pwm = 25.0",
            "`step[3].to_pwm` = 25 is not allowed: [0, 22] counts (vehicle Sepiida)",
        ),
        (
            "r_m_cm = [0.0, 5.08]",
            "r_m_cm = [0.0, 11.0]",
            "`step[4].r_m_cm[1]` = 11 is not allowed: [0, 10.16] cm (stroke of vehicle Sepiida)",
        ),
        (
            "ballast_cm3 = 450.0",
            "ballast_cm3 = 1450.0",
            "`step[5].ballast_cm3` = 1450 is not allowed: [0, 1000] cm³ (bladder of vehicle Sepiida)",
        ),
        (
            "bottom_m = 8.0",
            "bottom_m = 2.5",
            "`step[2].bottom_m` = 2.5 is not allowed: at least 1 m deeper than top_m = 2",
        ),
        (
            "depth_m = 10.0",
            "depth_m = 45.0",
            "`step[6].depth_m` = 45 is not allowed: [0, 40] m (shallower than DEP_WARN)",
        ),
        (
            "duration_s = 5.0",
            "duration_s = 0.0",
            "`step[7].duration_s` = 0 is not allowed: (0, 86400] s",
        ),
        (
            "time_limit_s = 600",
            "time_limit_s = -1",
            "`mission.time_limit_s` = -1 is not allowed: (0, 604800] s",
        ),
        (
            "name = \"check\"",
            "name = \"a b\"",
            "`mission.name` = \"a b\" is not allowed: letters, digits, '-' and '_'",
        ),
        (
            "glide_angle_deg = 25.0",
            "glide_angle_deg = 2.0",
            "`step[6].glide_angle_deg` = 2 is not allowed: [5, 80] deg (magnitude: dives use −ξ, climbs +ξ)",
        ),
        (
            "step_pwm = 1.0",
            "step_pwm = 20.0",
            "`step[3].step_pwm` = 20 is not allowed: (0, 12] counts (the span from_pwm → to_pwm)",
        ),
        (
            "pwm = [8.0, 14.0]",
            "pwm = [8.0]",
            "`step[5].pwm` = [8.0] is not allowed: at least two values to cycle through",
        ),
    ];
    for (from, to, expected) in cases {
        assert_eq!(check(&with(from, to)).unwrap_err(), expected);
    }
}

#[test]
fn a_glide_the_vehicle_cannot_fly_is_refused_with_the_reason() {
    let e = check(&with("speed_m_s = 0.25", "speed_m_s = 1.5")).unwrap_err();
    assert!(e.starts_with("`step[6].glide_angle_deg` = -25° at 1.5 m/s is not allowed: vehicle Sepiida cannot fly it"), "{e}");
    assert!(e.contains("bladder"), "{e}");
}

#[test]
fn limits_follow_the_parameters() {
    // A deeper warning depth allows a deeper dive; the abort depth itself is never reachable
    // by a mission (it must stay shallower than DEP_WARN).
    let v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    let mut r = Registry::default();
    r.set("DEP_ABORT", 90.0).unwrap();
    r.set("DEP_WARN", 80.0).unwrap();
    let deep = with("depth_m = 10.0", "depth_m = 45.0");
    Mission::from_toml_str(&deep, &v, r.values()).unwrap();
}
