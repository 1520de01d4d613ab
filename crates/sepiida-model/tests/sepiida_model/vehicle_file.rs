//! Vehicle files: the shipped ones load, and every kind of bad input gets a message that
//! names the key, the value and the allowed range.

use sepiida_model::{Invalid, PAPER_VEHICLE_TOML, ROGUE_VEHICLE_TOML, Vehicle, VehicleError};

fn with(original: &str, replacement: &str) -> String {
    assert!(
        PAPER_VEHICLE_TOML.contains(original),
        "test setup: `{original}` not in the file"
    );
    PAPER_VEHICLE_TOML.replacen(original, replacement, 1)
}

fn error_of(text: &str) -> String {
    Vehicle::from_toml_str(text).unwrap_err().to_string()
}

#[test]
fn shipped_vehicles_load() {
    let s = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    assert_eq!(s.name, "Sepiida");
    assert!((s.movable.stroke_m - 0.1016).abs() < 1e-15);
    assert!((s.hull_mass_kg() - 8.76).abs() < 1e-12);
    // Neutral at half the bladder: V_hull = 10.85 L − 0.5 L.
    assert!((s.hull_volume_m3() - 10.35e-3).abs() < 1e-15);
    assert!(s.net_heaviness_kg(s.bladder.neutral_m3).abs() < 1e-12);
    Vehicle::from_toml_str(ROGUE_VEHICLE_TOML).unwrap();
}

#[test]
fn paper_rest_pitch_spans_fifty_degrees_for_pwm_5_to_17() {
    let s = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    let at = |pwm: f64| {
        let (r_m, _) = s.movable.position_for_pwm(pwm);
        s.rest_pitch_rad(r_m, s.bladder.neutral_m3)
            .unwrap()
            .to_degrees()
    };
    assert!((at(5.0) - 50.0).abs() < 0.2, "{}", at(5.0));
    assert!((at(17.0) + 50.0).abs() < 0.2, "{}", at(17.0));
    assert!(at(11.0).abs() < 1e-12);
}

#[test]
fn missing_key_is_named() {
    let e = error_of(&with("mass_kg = 2.09", ""));
    assert!(e.contains("missing field `mass_kg`"), "{e}");
    assert!(e.contains("[movable_mass]"), "names the table: {e}");
}

#[test]
fn typo_key_is_named_with_the_keys_allowed() {
    let e = error_of(&with("total_kg = 10.85", "totl_kg = 10.85"));
    assert!(e.contains("unknown field `totl_kg`"), "{e}");
    assert!(e.contains("`total_kg`"), "lists the expected keys: {e}");
    assert!(e.contains("line "), "gives the line: {e}");
}

#[test]
fn wrong_type_is_named() {
    let e = error_of(&with("stroke_cm = 10.16", "stroke_cm = \"ten\""));
    assert!(e.contains("stroke_cm") || e.contains("line 40"), "{e}");
    assert!(e.contains("invalid type"), "{e}");
}

#[test]
fn negative_mass_is_out_of_range() {
    let e = Vehicle::from_toml_str(&with("total_kg = 10.85", "total_kg = -10.85")).unwrap_err();
    assert_eq!(
        e,
        VehicleError::Invalid(Invalid::new("mass.total_kg", -10.85, "(0, 10000] kg"))
    );
    assert_eq!(
        e.to_string(),
        "`mass.total_kg` = -10.85 is not allowed: (0, 10000] kg"
    );
}

#[test]
fn stroke_longer_than_the_hull_is_refused() {
    let e = error_of(&with("stroke_cm = 10.16", "stroke_cm = 95"));
    assert_eq!(
        e,
        "`movable_mass.stroke_cm` = 95 is not allowed: (0, 90] cm (no longer than the hull)"
    );
}

#[test]
fn water_density_outside_990_1050_is_refused() {
    for bad in ["1200.0", "980.0"] {
        let e = error_of(&with(
            "water_density_kg_m3 = 1000.0",
            &format!("water_density_kg_m3 = {bad}"),
        ));
        assert!(e.starts_with("`environment.water_density_kg_m3` = "), "{e}");
        assert!(e.ends_with("is not allowed: [990, 1050] kg/m³"), "{e}");
    }
    // Sea water is fine.
    Vehicle::from_toml_str(&with(
        "water_density_kg_m3 = 1000.0",
        "water_density_kg_m3 = 1025.0",
    ))
    .unwrap();
}

#[test]
fn other_ranges_name_their_key() {
    let cases = [
        (
            "mass_kg = 2.09",
            "mass_kg = 12.0",
            "`movable_mass.mass_kg` = 12",
        ),
        (
            "neutral_cm3 = 500.0",
            "neutral_cm3 = 1500.0",
            "`ballast.neutral_cm3` = 1500",
        ),
        (
            "alpha_max_deg = 25.0",
            "alpha_max_deg = 95.0",
            "`hydrodynamics.alpha_max_deg` = 95",
        ),
        (
            "k_omega1 = -1.6",
            "k_omega1 = 1.6",
            "`hydrodynamics.k_omega1` = 1.6",
        ),
        (
            "z_offset_cm = 2.32",
            "z_offset_cm = 9.0",
            "`movable_mass.z_offset_cm` = 9",
        ),
        (
            "diameter_m = 0.1524",
            "diameter_m = 1.5",
            "`hull.diameter_m` = 1.5",
        ),
        (
            "gravity_m_s2 = 9.81",
            "gravity_m_s2 = 98.1",
            "`environment.gravity_m_s2` = 98.1",
        ),
        (
            "max_speed_cm_s = 1.0",
            "max_speed_cm_s = 0.0",
            "`movable_mass.max_speed_cm_s` = 0",
        ),
    ];
    for (from, to, start) in cases {
        let e = error_of(&with(from, to));
        assert!(e.starts_with(start), "{e}");
        assert!(e.contains("allowed"), "{e}");
    }
}

#[test]
fn not_a_number_is_refused() {
    let e = error_of(&with("k_d0 = 4.4214", "k_d0 = nan"));
    assert!(e.starts_with("`hydrodynamics.k_d0` = NaN"), "{e}");
}

#[test]
fn paper_hull_shape_is_table_i_in_si() {
    let s = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    let h = s.hull_shape;
    assert!((h.nose_length_m - 0.08414).abs() < 1e-15);
    assert!((h.mid_length_m - 0.793).abs() < 1e-15);
    assert!((h.flange_length_m - 0.043).abs() < 1e-15);
    assert!((h.flange_radius_m - 0.09025).abs() < 1e-15);
    assert!((h.tail_length_m - 0.190).abs() < 1e-15);
    assert!((h.max_diameter_m - 0.16828).abs() < 1e-15);
    assert_eq!(h.nose_exponent, 2.0);
    assert!((h.tail_angle_rad - 25f64.to_radians()).abs() < 1e-15);
    // The §4 envelope the range checks use is unchanged.
    assert_eq!((s.length_m, s.diameter_m), (0.90, 0.1524));
}

#[test]
fn hull_shape_ranges_have_exact_messages() {
    let cases = [
        (
            "tail_angle_deg = 25.0",
            "tail_angle_deg = 60.0",
            "`hull.tail_angle_deg` = 60 is not allowed: [0, 53] deg (atan(3d/(2c)): a steeper Myring tail bulges out)",
        ),
        (
            "nose_offset_mm = 0.0",
            "nose_offset_mm = 84.14",
            "`hull.nose_offset_mm` = 84.14 is not allowed: [0, 84.14) mm (shorter than hull.nose_length_mm)",
        ),
        (
            "flange_length_mm = 43.0",
            "flange_length_mm = 800.0",
            "`hull.flange_length_mm` = 800 is not allowed: [0, 793] mm (part of hull.mid_length_mm)",
        ),
        (
            "flange_radius_mm = 90.25",
            "flange_radius_mm = 200.0",
            "`hull.flange_radius_mm` = 200 is not allowed: (0, 168.28] mm (at most twice the body radius)",
        ),
        (
            "nose_exponent = 2.0",
            "nose_exponent = 0.5",
            "`hull.nose_exponent` = 0.5 is not allowed: [1, 10]",
        ),
        (
            "max_diameter_mm = 168.28",
            "max_diameter_mm = -1.0",
            "`hull.max_diameter_mm` = -1 is not allowed: (0, 10000] mm",
        ),
        (
            "tail_length_mm = 190.0",
            "tail_length_mm = 0.0",
            "`hull.tail_length_mm` = 0 is not allowed: (0, 100000] mm",
        ),
    ];
    for (from, to, message) in cases {
        assert_eq!(error_of(&with(from, to)), message);
    }
}

#[test]
fn missing_hull_shape_key_is_named() {
    let e = error_of(&with("nose_exponent = 2.0", ""));
    assert!(e.contains("missing field `nose_exponent`"), "{e}");
    assert!(e.contains("[hull]"), "names the table: {e}");
}

#[test]
fn the_end_stop_is_optional_and_must_lie_within_the_stroke() {
    let paper = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    assert_eq!(paper.movable.end_stop_m, paper.movable.stroke_m);
    // A file from before the end stop was modelled: the mass reaches the full stroke.
    let without = with("end_stop_cm = 10.16\n", "");
    let v = Vehicle::from_toml_str(&without).unwrap();
    assert_eq!(v.movable.end_stop_m, v.movable.stroke_m);
    let v = Vehicle::from_toml_str(&with("end_stop_cm = 10.16", "end_stop_cm = 8.0")).unwrap();
    assert!((v.movable.end_stop_m - 0.08).abs() < 1e-15);
    let e = error_of(&with("end_stop_cm = 10.16", "end_stop_cm = 11.0"));
    assert!(
        e.contains("movable_mass.end_stop_cm") && e.contains("within movable_mass.stroke_cm"),
        "{e}"
    );
}
