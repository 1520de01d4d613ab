//! Writing the hull results into a vehicle file, checked by loading the result before it is
//! written, so that `--write` never leaves a file the simulator refuses.

use std::fs;
use std::path::Path;

use anyhow::Context;
use sepiida_hull::vehicle_edit::{self, Update};
use sepiida_model::Vehicle;

use super::report::HullAnalysis;
use crate::failure::{Classify, Failure};

/// Zero for round-off: K_L0, K_M0 and K_q of a bare hull are zero by symmetry and come out
/// of the integrals as ~1e-16; no coefficient in these tables means anything below 1e-9.
fn snap(v: f64) -> f64 {
    if v.abs() < 1e-9 { 0.0 } else { v }
}

/// The values `sepiida hull --write` puts in the vehicle file.
pub fn updates(r: &HullAnalysis, hydrodynamics: bool) -> Vec<Update> {
    let a = &r.added.total;
    let on = if r.added.surfaces.is_empty() {
        "the [hull] Myring profile".to_string()
    } else {
        format!(
            "the [hull] Myring profile and {} [[lifting_surface]]",
            r.added.surfaces.len()
        )
    };
    let mut u = vec![
        Update::new(
            "added_mass",
            "m_f1_kg",
            -a.x_udot,
            format!(
                "−X_u̇, Lamb k1 = {:.4} on the spheroid L/2 × d/2 (paper §4.3, Blevins)",
                r.lamb.axial
            ),
        ),
        Update::new(
            "added_mass",
            "m_f3_kg",
            -a.z_wdot,
            format!("−Z_ẇ, strip theory on {on}"),
        ),
        Update::new(
            "added_mass",
            "j_f2_kg_m2",
            -a.m_qdot,
            format!("−M_q̇ about CB, strip theory on {on}"),
        ),
    ];
    if hydrodynamics {
        let e = &r.estimate;
        let k = &e.polynomials;
        let what = format!(
            "estimate (hull: skin friction, body lift, cross-flow{}), fit |α| ≤ 10°, Re {:.2e}",
            if r.added.surfaces.is_empty() {
                "; no lifting surfaces"
            } else {
                "; lifting surfaces: lift, interference, profile drag"
            },
            e.reynolds
        );
        for (key, v) in [
            ("k_d0", k.k_d0.value),
            ("k_d", k.k_d.value),
            ("k_l0", k.k_l0.value),
            ("k_alpha", k.k_alpha.value),
            ("k_m0", k.k_m0.value),
            ("k_m", k.k_m.value),
        ] {
            u.push(Update::new("hydrodynamics", key, snap(v), what.clone()));
        }
        u.push(Update::new(
            "hydrodynamics",
            "k_q",
            snap(e.k_q),
            "lifting surfaces' damping and −Z_q̇ at the reference speed (none on a bare hull)",
        ));
    }
    u
}

/// Apply `updates` to `text`, check that the result loads as a vehicle, write it to `target`.
pub fn write_vehicle(text: &str, updates: &[Update], target: &Path) -> Result<(), Failure> {
    let what = format!("vehicle file {}", target.display());
    let new = vehicle_edit::apply(text, updates)
        .with_context(|| what.clone())
        .bad_input()?;
    Vehicle::from_toml_str(&new)
        .with_context(|| format!("{what}: the updated file would not load; not written"))
        .bad_input()?;
    fs::write(target, new)
        .with_context(|| format!("cannot write {}", target.display()))
        .run_failed()
}
