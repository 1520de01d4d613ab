//! Published and analytic cases of the bare hull and the tube: Roark's long tube, Lamb's
//! spheroid, the paper's Table III.

use std::f64::consts::PI;

use sepiida_hull::pressure_hull::water_pressure;
use sepiida_hull::{
    AddedMass, Body, BodyProperties, LambFactors, Material, MyringHull, Segment, Tube,
};

const INCH: f64 = 0.0254;
const PSI: f64 = 6894.757293168;

/// Roark's Formulas for Stress and Strain (6th ed.), Table 35 case 19a, "thin tube under
/// uniform lateral external pressure, very long tube with free ends", as worked in the
/// Mathcad "Roark's Formulas for Stress and Strain" worksheet for that case: r = 6.75 in,
/// t = 0.375 in, E = 29·10⁶ psi, ν = 0.290 → q' = 1.357·10³ psi, critical depth 3048 ft at
/// 1 atm per 33 ft of water.
#[test]
fn roark_table35_case19a_long_tube_worked_example() {
    let steel = Material::new("steel", 250e6, 29e6 * PSI, 0.29).unwrap();
    let t = 0.375 * INCH;
    let tube = Tube {
        // Roark's r is the mean radius.
        outer_radius_m: 6.75 * INCH + 0.5 * t,
        wall_m: t,
        unsupported_length_m: 100_000.0 * INCH,
    };
    let (p, long) = tube.buckling_pressure(&steel);
    assert!(long, "100 000 in is past the critical length");
    let psi = p / PSI;
    assert!((psi / 1357.0 - 1.0).abs() < 0.005, "{psi} psi");
    // The worksheet's depth: 1 atm (14.696 psi) per 33 ft.
    let depth_ft = psi / 14.696 * 33.0;
    assert!((depth_ft / 3048.0 - 1.0).abs() < 0.005, "{depth_ft} ft");
}

#[test]
fn pressure_at_100_m_is_0_981_mpa() {
    assert!((water_pressure(100.0, 1000.0, 9.81) - 981_000.0).abs() < 1e-6);
}

#[test]
fn prolate_spheroid_volume_centroid_and_lamb_factors() {
    // A 2:1 spheroid built from two elliptic ends.
    let (a, b) = (0.4, 0.2);
    let body = Body::new(vec![
        Segment::Nose {
            length_m: a,
            offset_m: 0.0,
            radius_m: b,
            exponent: 2.0,
        },
        Segment::RoundTail {
            length_m: a,
            radius_m: b,
            exponent: 2.0,
        },
    ]);
    let p = BodyProperties::of(&body);
    let v = 4.0 / 3.0 * PI * a * b * b;
    assert!((p.volume_m3 / v - 1.0).abs() < 1e-12);
    assert!((p.centre_of_buoyancy_m - a).abs() < 1e-9);
    // Lamb's table: k1 = 0.210, k2 = 0.704 at a/b = 2; k1 = 0.059 at a/b = 5.
    let k = LambFactors::prolate(a / b);
    assert!((k.axial - 0.2100).abs() < 5e-5 && (k.transverse - 0.7042).abs() < 5e-5);
    assert!((LambFactors::prolate(5.0).axial - 0.0591).abs() < 5e-5);
    // Strip theory on a spheroid gives the displaced mass in heave, where the exact
    // potential-flow value is k2 times it: strip theory overestimates by 1/k2 at 2:1.
    let s = AddedMass::strip_theory(&body, &[], a, 1000.0);
    assert!((s.z_wdot + 1000.0 * v).abs() < 1e-9 * 1000.0 * v);
}

#[test]
fn paper_hull_heave_added_mass_is_within_5_percent_of_table_iii() {
    let body = MyringHull::paper().body();
    let p = BodyProperties::of(&body);
    let a = AddedMass::strip_theory(&body, &[], p.centre_of_buoyancy_m, 1000.0);
    let paper = -20.3778;
    assert!((a.z_wdot / paper - 1.0).abs() < 0.05, "{} kg", a.z_wdot);
}
