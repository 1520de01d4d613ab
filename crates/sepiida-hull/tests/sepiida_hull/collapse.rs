//! Collapse of an out-of-round tube under external pressure, DNVGL-ST-F101 (2017) §5.4.4.2.
//!
//! The published worked example: PDover2t's "Pipe collapse (local buckling - system
//! collapse) according to DNVGL-ST-F101" (github.com/qwilka/PDover2t,
//! examples/DNVGL-ST-F101_pipe_collapse_external_pressure.ipynb, S. McEntee 2018, MIT
//! licence): D = 0.660 m, t₁ = t − t_corr − t_fab = 0.0212 − 0.0005 − 0.001 = 0.0197 m,
//! E = 207 GPa, ν = 0.3, f_y = SMYS 450 MPa less the 6 MPa de-rating at 60 °C = 444 MPa,
//! α_fab = 0.85, f0 = 0.005 (D_max = D_min, raised to the standard's floor) →
//! p_el = 12 098 341.0 Pa, p_p = 22 529 636.4 Pa, p_c = 10 831 164.1 Pa (numerical and
//! analytic alike).

use sepiida_hull::pressure_hull::{
    dnv_collapse_pressure, dnv_elastic_pressure, dnv_plastic_pressure,
};
use sepiida_hull::{CollapseInputs, Material, Tube};

fn example() -> (Material, f64, f64) {
    let steel = Material::new("CMn steel, SMYS 450 MPa at 60 °C", 444e6, 207e9, 0.3).unwrap();
    (steel, 0.660, 0.0197)
}

#[test]
fn dnv_collapse_worked_example() {
    let (m, d, t) = example();
    let p_el = dnv_elastic_pressure(d, t, &m);
    let p_p = dnv_plastic_pressure(d, t, m.yield_pa, 0.85);
    let p_c = dnv_collapse_pressure(p_el, p_p, 0.005, d / t);
    for (ours, published, what) in [
        (p_el, 12_098_341.0, "p_el"),
        (p_p, 22_529_636.4, "p_p"),
        (p_c, 10_831_164.1, "p_c"),
    ] {
        assert!(
            (ours / published - 1.0).abs() < 1e-6,
            "{what}: ours {ours:.1} Pa, published {published} Pa"
        );
    }
    // Through the tube: a long tube collapses at the standard's value.
    let tube = Tube {
        outer_radius_m: 0.5 * d,
        wall_m: t,
        unsupported_length_m: 1000.0,
    };
    let c = tube.collapse(
        &m,
        &CollapseInputs {
            ovality: 0.005,
            fabrication_factor: 0.85,
        },
    );
    assert!((c.collapse_pa / 10_831_164.1 - 1.0).abs() < 1e-6, "{c:?}");
    // The perfect long tube (Roark, mean radius) would put it 22 % higher: on the unsafe
    // side, as the out-of-roundness term says.
    let perfect = tube.long_tube_buckling(&m);
    assert!((perfect / c.collapse_pa - 1.223).abs() < 0.005, "{perfect}");
}

#[test]
fn the_bisection_finds_the_standards_analytic_root() {
    // DNV-OS-F101 (2000) Sec. 13 gives the root in closed form: b = −p_el,
    // c = −(p_p² + p_el p_p f0 D/t), d = p_el p_p², u = (−b²/3 + c)/3,
    // v = (2b³/27 − bc/3 + d)/2, Φ = acos(−v/√(−u³)), y = −2√(−u) cos(Φ/3 + 60°),
    // p_c = y − b/3. Checked here over thin and thick walls and a range of ovalities.
    let cases: [(f64, f64, f64); 3] = [
        (12.1e6, 22.5e6, 33.5),
        (0.69e6, 9.1e6, 60.8),
        (40e6, 20e6, 15.0),
    ];
    for (p_el, p_p, d_t) in cases {
        for f0 in [0.0f64, 0.005, 0.01, 0.03] {
            let b = -p_el;
            let c = -(p_p * p_p + p_el * p_p * f0 * d_t);
            let dd = p_el * p_p * p_p;
            let u = (-b * b / 3.0 + c) / 3.0;
            let v = 0.5 * (2.0 * b.powi(3) / 27.0 - b * c / 3.0 + dd);
            let phi = (-v / (-u.powi(3)).sqrt()).clamp(-1.0, 1.0).acos();
            let y = -2.0 * (-u).sqrt() * (phi / 3.0 + 60f64.to_radians()).cos();
            let analytic = y - b / 3.0;
            let ours = dnv_collapse_pressure(p_el, p_p, f0, d_t);
            assert!(
                (ours / analytic - 1.0).abs() < 1e-9,
                "p_el {p_el}, p_p {p_p}, f0 {f0}: {ours} vs {analytic}"
            );
        }
    }
}
