//! REMUS, the published torpedo hull with fins: Prestero, "Verification of a six-degree of
//! freedom simulation model for the REMUS autonomous underwater vehicle", MS thesis,
//! MIT/WHOI 2001.
//!
//! Geometry (Prestero's Myring parameters, his Table 2.1): a = 0.191 m, a_offset = 0.0165 m,
//! b = 0.654 m, c = 0.541 m, c_offset = 0.0368 m, n = 2, θ = 0.436 rad, d = 0.191 m;
//! ρ = 1030 kg/m³. Fins (his added-mass and fin-lift parameters): four fins in a cross, the
//! fin section from x_f2 = −0.611 m to x_f = −0.685 m about the origin, whose nose tip is at
//! x_b2 = +0.610 m (so the root leading edge is 1.221 m aft of the nose tip and the chord
//! 0.074 m); span b_fin = 0.0857 m from the hull (his S_fin = 6.65e-3 m² and effective aspect
//! ratio 2b²/S = 2.21 give the same span). We take the fins as rectangles of that chord and
//! span, on the tapering tail, the tip following the hull (a = r(x) + b_fin); their area is
//! 4.6 % below S_fin, whose chord S/b = 0.078 m does not fit the 0.074 m fin section.
//!
//! Published added mass with fins (his table of added-mass coefficients): X_u̇ = −0.930 kg,
//! Y_v̇ = Z_ẇ = −35.5 kg, M_q̇ = N_ṙ = −4.88 kg·m², Z_q̇ = M_ẇ = −1.93 kg·m,
//! Y_ṙ = N_v̇ = +1.93 kg·m, K_ṗ = −0.0704 kg·m². (The thesis itself could not be opened here;
//! these values and parameters are as two public re-implementations of it print them:
//! github.com/ArizaWilmerUTAS/Semiempirical-coefficients-for-underwater-vehicles and
//! github.com/ArizaWilmerUTAS/Path-Following; docs/hull.md §3.)

use sepiida_hull::{AddedMass, BodyProperties, LiftingSurface, MyringHull, Orientation};

const RHO: f64 = 1030.0;

fn remus_hull() -> MyringHull {
    MyringHull {
        nose_length_m: 0.191,
        nose_offset_m: 0.0165,
        mid_length_m: 0.654,
        flange_length_m: 0.0,
        flange_radius_m: 0.0955,
        tail_length_m: 0.541,
        tail_offset_m: 0.0368,
        diameter_m: 0.191,
        nose_exponent: 2.0,
        tail_angle_rad: 0.436,
    }
}

fn fin_pair(name: &str, orientation: Orientation) -> LiftingSurface {
    LiftingSurface {
        name: name.into(),
        root_chord_m: 0.074,
        tip_chord_m: 0.074,
        span_m: 0.0857,
        leading_edge_sweep_rad: 0.0,
        root_leading_edge_m: 0.610 + 0.611,
        orientation,
        thickness_ratio: 0.12,
    }
}

fn fins() -> [LiftingSurface; 2] {
    [
        fin_pair("stern planes", Orientation::Horizontal),
        fin_pair("rudders", Orientation::Vertical),
    ]
}

fn close(ours: f64, published: f64, tolerance: f64, what: &str) {
    let e = ours / published - 1.0;
    assert!(
        e.abs() < tolerance,
        "{what}: ours {ours:.4}, Prestero {published} ({:+.2} %)",
        100.0 * e
    );
}

#[test]
fn remus_hull_is_the_published_one() {
    let h = remus_hull();
    h.validate().unwrap();
    // Prestero: overall length 1.33 m (1.3327 in his simulation code).
    assert!((h.length() - 1.3327).abs() < 1e-9);
    // The fins lie on the tail: 0.0655 m of the tail cut off, the fin ends 37 mm before.
    let (_, te) = fins()[0].axial_extent_m();
    assert!(te < h.length() && fins()[0].root_leading_edge_m > h.tail_start_m());
}

#[test]
fn remus_added_mass_with_fins_matches_prestero() {
    let h = remus_hull();
    let body = h.body();
    let cb = BodyProperties::of(&body).centre_of_buoyancy_m;
    // His origin (the centre of buoyancy) is 0.610 m aft of the nose tip; ours 0.606 m.
    assert!((cb - 0.610).abs() < 0.005, "{cb}");
    let b = AddedMass::breakdown(&body, &fins(), cb, RHO);
    let a = b.total;
    close(a.z_wdot, -35.5, 0.02, "Z_ẇ");
    close(a.y_vdot, -35.5, 0.02, "Y_v̇");
    close(a.m_qdot, -4.88, 0.02, "M_q̇");
    close(a.n_rdot, -4.88, 0.02, "N_ṙ");
    close(a.x_udot, -0.930, 0.05, "X_u̇");
    // The first moments are the fins' ∫x m less the hull's, which is zero about the hull's
    // own centroid but 0.14 kg·m about Prestero's origin 4 mm aft of it: they depend on the
    // moment centre, so they are checked about his (ours about our centroid: −2.03, +5 %).
    let his = AddedMass::strip_theory(&body, &fins(), 0.610, RHO);
    close(his.m_wdot, -1.93, 0.05, "M_ẇ = Z_q̇");
    close(his.n_vdot, 1.93, 0.05, "N_v̇ = Y_ṙ");
    close(
        his.z_wdot,
        a.z_wdot,
        1e-12,
        "Z_ẇ does not depend on the centre",
    );
    close(his.m_qdot, a.m_qdot, 0.005, "M_q̇ about either centre");
    // Without fins: Z_ẇ 8 % and M_q̇ 27 % short of the published values, so the fins'
    // share, not the hull's, is what the test above checks.
    close(b.hull.z_wdot, -35.5 * 0.918, 0.01, "bare-hull Z_ẇ");
    close(b.hull.m_qdot, -4.88 * 0.727, 0.01, "bare-hull M_q̇");
}

#[test]
fn remus_fins_with_a_constant_tip_radius_as_prestero_wrote_it() {
    // Prestero integrates the finned section with one a_fin over the fin section; with the
    // tip at the hull radius at mid-fin plus the span the result is the same within 2 %:
    // the tip following the tapering tail is not what makes the agreement.
    let h = remus_hull();
    let body = h.body();
    let cb = BodyProperties::of(&body).centre_of_buoyancy_m;
    let f = &fins()[0];
    let a_fin = body.radius(f.root_leading_edge_m + 0.5 * f.root_chord_m) + f.span_m;
    let n = 2000;
    let dx = f.root_chord_m / n as f64;
    let (mut z, mut m) = (0.0, 0.0);
    for i in 0..n {
        let x = f.root_leading_edge_m + (i as f64 + 0.5) * dx;
        let r = body.radius(x);
        let extra = sepiida_hull::added_mass::finned_section_added_mass(RHO, r, a_fin)
            - RHO * std::f64::consts::PI * r * r;
        z += extra * dx;
        m += extra * (cb - x).powi(2) * dx;
    }
    let ours = AddedMass::surface_increment(&body, f, cb, RHO);
    assert!(
        (-ours.z_wdot / z - 1.0).abs() < 0.02,
        "{} vs {z}",
        ours.z_wdot
    );
    assert!(
        (-ours.m_qdot / m - 1.0).abs() < 0.02,
        "{} vs {m}",
        ours.m_qdot
    );
}

#[test]
fn remus_fins_described_in_a_vehicle_file_give_the_same_added_mass() {
    // The same two pairs written as a user writes them in `[[lifting_surface]]`.
    let text = r#"
[[lifting_surface]]
name = "stern planes"
root_chord_mm = 74.0
tip_chord_mm = 74.0
span_mm = 85.7
sweep_deg = 0.0
root_leading_edge_mm = 1221.0
orientation = "horizontal"
section = "NACA0012"

[[lifting_surface]]
name = "rudders"
root_chord_mm = 74.0
tip_chord_mm = 74.0
span_mm = 85.7
sweep_deg = 0.0
root_leading_edge_mm = 1221.0
orientation = "vertical"
thickness_ratio = 0.12
"#;
    let h = remus_hull();
    let design =
        sepiida_model::hull_design::HullDesign::from_toml_str(text, h.length(), h.diameter_m)
            .unwrap();
    let read = sepiida_hull::vehicle_sections::VehicleSections::of(&design);
    let body = h.body();
    let cb = BodyProperties::of(&body).centre_of_buoyancy_m;
    let from_file = AddedMass::strip_theory(&body, &read.surfaces, cb, RHO);
    let direct = AddedMass::strip_theory(&body, &fins(), cb, RHO);
    close(from_file.z_wdot, direct.z_wdot, 1e-9, "Z_ẇ");
    close(from_file.n_rdot, direct.n_rdot, 1e-9, "N_ṙ");
    close(from_file.z_wdot, -35.5, 0.02, "Z_ẇ from the file");
}
