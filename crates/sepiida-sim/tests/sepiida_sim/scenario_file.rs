//! Scenario files: every kind of bad input gets a message naming the key, the value and what
//! is allowed.

use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle};
use sepiida_sim::{Scenario, paper_scenarios};

fn vehicle() -> Vehicle {
    Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap()
}

fn error_of(text: &str) -> String {
    Scenario::from_toml_str(text, &vehicle())
        .unwrap_err()
        .to_string()
}

fn fig18_with(from: &str, to: &str) -> String {
    assert!(
        paper_scenarios::FIG18.contains(from),
        "test setup: `{from}` not in the file"
    );
    paper_scenarios::FIG18.replacen(from, to, 1)
}

#[test]
fn paper_scenarios_validate() {
    for (name, text) in paper_scenarios::ALL {
        Scenario::from_toml_str(text, &vehicle()).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

#[test]
fn missing_key_is_named() {
    let e = error_of(&fig18_with("duration_s = 200.0", ""));
    assert!(e.contains("missing field `duration_s`"), "{e}");
}

#[test]
fn typo_key_is_named() {
    let e = error_of(&fig18_with("dwell_s = 40.0", "dwel_s = 40.0"));
    assert!(e.contains("unknown field `dwel_s`"), "{e}");
}

#[test]
fn unknown_program_is_named() {
    let e = error_of(&fig18_with("program = \"steps\"", "program = \"ramp\""));
    assert!(e.contains("unknown variant `ramp`"), "{e}");
    assert!(e.contains("`staircase`"), "lists the programs: {e}");
}

#[test]
fn stroke_position_beyond_the_vehicle_is_refused() {
    let e = error_of(&fig18_with(
        "r_m_cm = [0.0, 5.08, 10.16",
        "r_m_cm = [0.0, 5.08, 12.0",
    ));
    assert_eq!(
        e,
        "`movable_mass.r_m_cm[2]` = 12 is not allowed: [0, 10.16] cm, the stroke of vehicle Sepiida"
    );
}

#[test]
fn pwm_beyond_the_actuator_is_refused() {
    let e = error_of(&paper_scenarios::FIG15.replacen("to_pwm = 17.0", "to_pwm = 30.0", 1));
    assert_eq!(
        e,
        "`movable_mass.to_pwm` = 30 is not allowed: [0, 22] counts (vehicle Sepiida)"
    );
    let e = error_of(&paper_scenarios::FIG21.replacen("pwm = [8.0, 14.0]", "pwm = [8.0, -1.0]", 1));
    assert!(
        e.starts_with("`movable_mass.pwm[1]` = -1 is not allowed: [0, 22] counts"),
        "{e}"
    );
}

#[test]
fn both_pwm_and_position_is_refused() {
    let e = error_of(&fig18_with("r_m_cm = [", "pwm = [1.0]\nr_m_cm = ["));
    assert!(e.contains("one of `pwm` or `r_m_cm`"), "{e}");
}

#[test]
fn bladder_beyond_capacity_is_refused() {
    let e = error_of(&fig18_with("volume_cm3 = 500.0", "volume_cm3 = 1200.0"));
    assert_eq!(
        e,
        "`ballast.volume_cm3` = 1200 is not allowed: [0, 1000] cm³, the bladder of vehicle Sepiida"
    );
}

#[test]
fn integrator_step_longer_than_the_sample_is_refused() {
    let e = error_of(&fig18_with("step_s = 0.01", "step_s = 0.5"));
    assert_eq!(
        e,
        "`integrator.step_s` = 0.5 is not allowed: (0, 0.1] s (at most scenario.sample_interval_s)"
    );
}

#[test]
fn negative_duration_is_refused() {
    let e = error_of(&fig18_with("duration_s = 200.0", "duration_s = -5.0"));
    assert!(
        e.starts_with("`scenario.duration_s` = -5 is not allowed"),
        "{e}"
    );
}

#[test]
fn program_longer_than_the_run_is_refused() {
    let e = error_of(&fig18_with("duration_s = 200.0", "duration_s = 150.0"));
    assert!(e.contains("last change is at 160 s"), "{e}");
}

#[test]
fn trim_without_a_glide_table_is_refused() {
    let text =
        paper_scenarios::GLIDE.replace("[glide]\nglide_angle_deg = -30.0\nspeed_m_s = 0.3\n", "");
    let e = error_of(&text);
    assert!(e.contains("needs a [glide] table"), "{e}");
}

#[test]
fn unflyable_glide_is_refused_with_the_reason() {
    let e = error_of(&paper_scenarios::GLIDE.replace("speed_m_s = 0.3", "speed_m_s = 2.0"));
    assert!(
        e.starts_with("`glide` = -30° at 2 m/s is not allowed: vehicle Sepiida cannot fly it"),
        "{e}"
    );
    assert!(e.contains("bladder"), "{e}");
}

#[test]
fn level_glide_is_refused() {
    let e = error_of(
        &paper_scenarios::GLIDE.replace("glide_angle_deg = -30.0", "glide_angle_deg = 0.0"),
    );
    assert!(e.contains("no steady glide"), "{e}");
}

#[test]
fn stop_depth_above_the_start_is_refused() {
    let e = error_of(&paper_scenarios::GLIDE.replace("depth_m = 200.0", "depth_m = 1.0"));
    assert!(
        e.starts_with("`stop.depth_m` = 1 is not allowed: (2, 11000] m"),
        "{e}"
    );
}

#[test]
fn bad_scenario_name_is_refused() {
    let e = error_of(&fig18_with(
        "name = \"fig18-mass-steps\"",
        "name = \"../etc\"",
    ));
    assert!(
        e.starts_with("`scenario.name` = \"../etc\" is not allowed"),
        "{e}"
    );
}
