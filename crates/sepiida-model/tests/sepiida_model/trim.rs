//! The steady-glide solver against the published ROGUE glides (docs/model.md §5, Leonard &
//! Graver 2001) and against the vehicle's limits.

use sepiida_model::{
    PAPER_VEHICLE_TOML, ROGUE_VEHICLE_TOML, Shortfall, SteadyGlide, TrimError, Vehicle,
};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

struct Published {
    xi_deg: f64,
    speed: f64,
    alpha_deg: f64,
    theta_deg: f64,
    m0: f64,
    r_p1: f64,
}

const ROGUE_GLIDES: [Published; 2] = [
    Published {
        xi_deg: -30.0,
        speed: 0.30,
        alpha_deg: 6.3,
        theta_deg: -23.7,
        m0: 0.36,
        r_p1: 0.0041,
    },
    Published {
        xi_deg: -45.0,
        speed: 0.37,
        alpha_deg: 3.5,
        theta_deg: -41.5,
        m0: 0.36,
        r_p1: 0.022,
    },
];

#[test]
fn rogue_glides_match_leonard_graver() {
    let rogue = Vehicle::from_toml_str(ROGUE_VEHICLE_TOML).unwrap();
    for p in &ROGUE_GLIDES {
        let g = SteadyGlide::solve(&rogue, p.xi_deg.to_radians(), p.speed).unwrap();
        assert!(
            rel(g.alpha_rad.to_degrees(), p.alpha_deg) < 0.02,
            "α {} vs {}",
            g.alpha_rad.to_degrees(),
            p.alpha_deg
        );
        assert!(
            rel(g.pitch_rad.to_degrees(), p.theta_deg) < 0.02,
            "θ {} vs {}",
            g.pitch_rad.to_degrees(),
            p.theta_deg
        );
        assert!(
            rel(g.net_heaviness_kg, p.m0) < 0.03,
            "m0 {} vs {}",
            g.net_heaviness_kg,
            p.m0
        );
        assert!(
            rel(g.r_p1_m, p.r_p1) < 0.05,
            "r_p1 {} vs {}",
            g.r_p1_m,
            p.r_p1
        );
        assert!(g.is_flyable(), "{:?}", g.shortfalls);
    }
}

#[test]
fn ascending_glide_mirrors_descending_for_symmetric_coefficients() {
    // ROGUE has K_L0 = K_M0 = 0: climbing at +30° is the mirror image of diving at −30°.
    let rogue = Vehicle::from_toml_str(ROGUE_VEHICLE_TOML).unwrap();
    let down = SteadyGlide::solve(&rogue, (-30f64).to_radians(), 0.3).unwrap();
    let up = SteadyGlide::solve(&rogue, 30f64.to_radians(), 0.3).unwrap();
    assert!((up.alpha_rad + down.alpha_rad).abs() < 1e-12);
    assert!((up.net_heaviness_kg + down.net_heaviness_kg).abs() < 1e-12);
    assert!((up.r_p1_m + down.r_p1_m).abs() < 1e-12);
}

#[test]
fn sepiida_glide_is_flyable_and_consistent() {
    let v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    let g = SteadyGlide::solve(&v, (-30f64).to_radians(), 0.3).unwrap();
    assert!(g.is_flyable(), "{:?}", g.shortfalls);
    // Force balance along and across the path with the solved α.
    let c = &v.hydro;
    let v2 = 0.09;
    let drag = (c.k_d0 + c.k_d * g.alpha_rad.powi(2)) * v2;
    let lift = (c.k_l0 + c.k_alpha * g.alpha_rad) * v2;
    let weight = g.net_heaviness_kg * v.gravity_m_s2;
    let xi = g.glide_path_rad;
    // Along the path the weight component drives the drag, across it lift carries the rest.
    assert!((weight * -xi.sin() - drag).abs() < 1e-9);
    assert!((weight * xi.cos() - lift).abs() < 1e-9);
    assert!((v.net_heaviness_kg(g.bladder_m3) - g.net_heaviness_kg).abs() < 1e-12);
    assert!((g.pwm - g.r_m / v.movable.stroke_m * 22.0).abs() < 1e-12);
}

#[test]
fn level_flight_is_not_admissible() {
    let v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    let err = SteadyGlide::solve(&v, 0.0, 0.3).unwrap_err();
    assert!(matches!(err, TrimError::NotAdmissible { .. }), "{err}");
    assert!(
        err.to_string().contains("no steady glide at ξ = 0.00°"),
        "{err}"
    );
}

#[test]
fn fast_glide_needs_more_bladder_than_the_vehicle_has() {
    let v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    // At 1.5 m/s the heaviness needed is ~25× that at 0.3 m/s: far beyond ±0.5 kg.
    let g = SteadyGlide::solve(&v, (-30f64).to_radians(), 1.5).unwrap();
    assert!(!g.is_flyable());
    let msg: Vec<String> = g.shortfalls.iter().map(|s| s.to_string()).collect();
    assert!(
        g.shortfalls
            .iter()
            .any(|s| matches!(s, Shortfall::Bladder { .. })),
        "{msg:?}"
    );
    assert!(
        msg.iter().any(|m| m.contains("bladder holds 0–1000 cm³")),
        "{msg:?}"
    );
}

#[test]
fn steep_glide_needs_more_stroke_than_the_vehicle_has() {
    let v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    let g = SteadyGlide::solve(&v, (-75f64).to_radians(), 0.2).unwrap();
    let msg: Vec<String> = g.shortfalls.iter().map(|s| s.to_string()).collect();
    assert!(
        g.shortfalls
            .iter()
            .any(|s| matches!(s, Shortfall::Stroke { .. })),
        "{msg:?}"
    );
    assert!(
        msg.iter().any(|m| m.contains("stroke is 0–10.16 cm")),
        "{msg:?}"
    );
}

#[test]
fn bad_requests_are_refused() {
    let v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    let e = SteadyGlide::solve(&v, -0.5, -1.0).unwrap_err();
    assert_eq!(
        e.to_string(),
        "`speed_m_s` = -1 is not allowed: (0, 10] m/s"
    );
    let e = SteadyGlide::solve(&v, 2.0, 0.3).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("`glide_angle_deg` = 114.59155902616465 is not allowed: [-90, 90] deg"),
        "{e}"
    );
    let e = SteadyGlide::solve(&v, f64::NAN, 0.3).unwrap_err();
    assert_eq!(
        e.to_string(),
        "`glide_angle_deg` = NaN is not allowed: [-90, 90] deg"
    );
}
