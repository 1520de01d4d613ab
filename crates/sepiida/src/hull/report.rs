//! The text report of `sepiida hull`, side by side with the paper; the numbers are
//! `sepiida_hull::analysis`'s, the files beside it `views`'.

use std::fmt::Write as _;

pub use sepiida_hull::analysis::HullAnalysis;
use sepiida_hull::analysis::{self, AnalysisError};
use sepiida_hull::drag_lift::Contribution;
use sepiida_hull::paper::{self, Published};
use sepiida_hull::vehicle_sections::{AftClosureKind, NoseCapKind, PressureHullSpec};
use sepiida_hull::{AddedMass, EdgeSupport, LiftingSurface, MyringHull, Orientation};
use sepiida_model::Vehicle;

use crate::inputs::Origin;

pub use super::views::{OUTPUT_FILES, REPORT, write_outputs};

/// What the report was asked for.
#[derive(Debug, Clone)]
pub struct Request {
    pub hull: MyringHull,
    pub surfaces: Vec<LiftingSurface>,
    pub pressure: PressureHullSpec,
    /// Whether the pressure hull is the file's `[pressure_hull]` (else the defaults).
    pub pressure_from_file: bool,
    pub depth_m: f64,
    pub reference_speed_m_s: f64,
}

/// The library's analysis of the request, on the vehicle's water, mass and bladder.
pub fn compute(vehicle: &Vehicle, req: &Request) -> anyhow::Result<HullAnalysis> {
    let inputs = analysis::Inputs {
        hull: &req.hull,
        surfaces: &req.surfaces,
        pressure: &req.pressure,
        depth_m: req.depth_m,
        reference_speed_m_s: req.reference_speed_m_s,
        water: analysis::Water {
            density_kg_m3: vehicle.water_density_kg_m3,
            gravity_m_s2: vehicle.gravity_m_s2,
        },
        vehicle_mass_kg: vehicle.mass_total_kg,
        bladder_capacity_m3: vehicle.bladder.capacity_m3,
    };
    analysis::analyse(&inputs).map_err(|e| match e {
        AnalysisError::Tube(e) => anyhow::anyhow!("--wall-mm/--unsupported-mm: {e}"),
        e @ AnalysisError::Estimate(_) => e.into(),
    })
}

/// "+2.7 %" of `ours` against `paper`, or the difference itself when the paper's is 0.
fn difference(ours: f64, paper: f64) -> String {
    if paper == 0.0 {
        format!("{:+.4}", ours - paper)
    } else {
        let pct = 100.0 * (ours - paper) / paper.abs();
        // No "−0.0 %": a match to the printed precision reads as one.
        format!("{:+.1} %", if pct.abs() < 0.05 { 0.0 } else { pct })
    }
}

/// Zero for values below the printed precision, so that a symmetric zero does not print as
/// −0.0000.
fn clean(v: f64) -> f64 {
    if v.abs() < 5e-5 { 0.0 } else { v }
}

/// `text` padded to `width` columns, not counting combining marks (the dot of u̇).
pub fn pad(text: &str, width: usize) -> String {
    let shown = text
        .chars()
        .filter(|c| !('\u{300}'..='\u{36f}').contains(c))
        .count();
    format!("{text}{}", " ".repeat(width.saturating_sub(shown)))
}

/// `text` right-aligned in `width` columns, not counting combining marks.
fn rpad(text: &str, width: usize) -> String {
    let shown = text
        .chars()
        .filter(|c| !('\u{300}'..='\u{36f}').contains(c))
        .count();
    format!("{}{text}", " ".repeat(width.saturating_sub(shown)))
}

fn find(table: &[Published], symbol: &str) -> Published {
    *table
        .iter()
        .find(|p| p.symbol == symbol)
        .expect("symbol in the paper's table")
}

/// A comparison table with one column per contribution (hull, each surface), the total,
/// the paper's value and the difference.
struct Table {
    text: String,
}

const COL: usize = 10;

impl Table {
    fn new(title: &str, parts: &[String]) -> Self {
        let mut text = String::new();
        let _ = writeln!(text, "\n{title}");
        let mut head = format!("  {:<6}", "");
        for p in parts {
            let name: String = p.chars().take(COL).collect();
            head += &format!(" {}", rpad(&name, COL));
        }
        let _ = writeln!(
            text,
            "{head} {} {} {}  {:<12} note",
            rpad("total", COL),
            rpad("paper", COL),
            rpad("diff", 9),
            "unit"
        );
        Self { text }
    }

    fn row(&mut self, p: &Published, parts: &[f64], total: f64, note: &str) {
        let total = clean(total);
        let mut line = format!("  {}", pad(p.symbol, 6));
        for v in parts {
            line += &format!(" {:>COL$.4}", clean(*v));
        }
        let _ = writeln!(
            self.text,
            "{line} {total:>COL$.4} {:>COL$.4} {:>9}  {:<12} {note}",
            p.value,
            difference(total, p.value),
            p.unit
        );
    }
}

fn orientation_text(o: &Orientation) -> String {
    match o {
        Orientation::Horizontal => "horizontal (x–y plane)".into(),
        Orientation::Vertical => "vertical (x–z plane)".into(),
        Orientation::Roll(phi) => format!("rolled {:.1}° from the x–y plane", phi.to_degrees()),
    }
}

pub fn render(vehicle: &Vehicle, origin: &Origin, req: &Request, r: &HullAnalysis) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "Hull of {} ({origin})", vehicle.name);
    geometry(&mut s, vehicle, req, r);
    surfaces(&mut s, req, r);
    hydrostatics(&mut s, vehicle, r);
    added_mass(&mut s, req, r);
    hydrodynamics(&mut s, req, r);
    pressure(&mut s, req, r, vehicle);
    s
}

fn geometry(s: &mut String, vehicle: &Vehicle, req: &Request, r: &HullAnalysis) {
    let h = &req.hull;
    let p = &r.props;
    let mm = |m: f64| m * 1e3;
    let _ = writeln!(
        s,
        "\nGeometry (Myring profile, paper Table I; n = {} and θ = {:.1}° are the file's choices)",
        h.nose_exponent,
        h.tail_angle_rad.to_degrees()
    );
    let mut line = |label: &str, value: String| {
        let _ = writeln!(s, "  {label:<26} {value}");
    };
    line(
        "a, b (b2), c",
        format!(
            "{:.2}, {:.1} ({:.1}), {:.1} mm; offsets {:.1}, {:.1} mm",
            mm(h.nose_length_m),
            mm(h.mid_length_m),
            mm(h.flange_length_m),
            mm(h.tail_length_m),
            mm(h.nose_offset_m),
            mm(h.tail_offset_m)
        ),
    );
    line(
        "d, r_c, flange r_m",
        format!(
            "{:.2} mm, {:.2} mm, {:.2} mm",
            mm(h.diameter_m),
            mm(0.5 * h.diameter_m),
            mm(h.flange_radius_m)
        ),
    );
    line(
        "length",
        format!(
            "{:.1} mm (the file's length_m, from §4: {:.0} mm; {:+.1} %)",
            mm(p.length_m),
            mm(vehicle.length_m),
            100.0 * (p.length_m - vehicle.length_m) / vehicle.length_m
        ),
    );
    line(
        "diameter d",
        format!(
            "{:.2} mm = {:.3} in (6 in nominal pipe is {:.3} in outside; §4's 6 in = {:.1} mm)",
            mm(h.diameter_m),
            h.diameter_m / 0.0254,
            paper::NPS6_OUTSIDE_DIAMETER_M / 0.0254,
            mm(vehicle.diameter_m)
        ),
    );
    line(
        "largest diameter",
        format!(
            "{:.2} mm (the flange ring, r_m > d/2)",
            mm(p.max_diameter_m)
        ),
    );
    line("volume", format!("{:.3} L", p.volume_m3 * 1e3));
    line(
        "centre of buoyancy",
        format!(
            "{:.1} mm aft of the nose tip ({:.1} % of the length)",
            mm(p.centre_of_buoyancy_m),
            100.0 * p.centre_of_buoyancy_m / p.length_m
        ),
    );
    line("wetted area", format!("{:.4} m²", p.wetted_area_m2));
    line("frontal area", format!("{:.5} m²", p.frontal_area_m2));
    line("plan area", format!("{:.4} m²", p.plan_area_m2));
}

fn surfaces(s: &mut String, req: &Request, r: &HullAnalysis) {
    let mm = |m: f64| m * 1e3;
    if req.surfaces.is_empty() {
        let _ = writeln!(
            s,
            "\nLifting surfaces: none in the file ([[lifting_surface]]): a bare hull."
        );
        return;
    }
    let _ = writeln!(
        s,
        "\nLifting surfaces (the file's [[lifting_surface]]; C_Lα Helmbold–Polhamus, κ = 0.9;\n\
         interference K_W(B), K_B(W) of slender-body theory; docs/hull.md §3–4)"
    );
    for (f, a) in req.surfaces.iter().zip(&r.estimate.surfaces) {
        let _ = writeln!(
            s,
            "  {}: {}, root {:.0} / tip {:.0} mm chord, span {:.0} mm from the hull, sweep {:.1}°, t/c {:.2}\n    \
             S {:.4} m² (pair), A {:.2}, λ {:.2}, mean chord {:.0} mm; its quarter chord {:.0} mm aft of\n    \
             the nose tip, {:.0} mm {} CB; τ = r/s {:.3}, K_W(B) {:.3}, K_B(W) {:.3}; C_Lα {:.3}/rad;\n    \
             normal-force slope {:.2} kg/m/rad; profile drag {:.4} kg/m (Re {:.2e})",
            f.name,
            orientation_text(&f.orientation),
            mm(f.root_chord_m),
            mm(f.tip_chord_m),
            mm(f.span_m),
            f.leading_edge_sweep_rad.to_degrees(),
            f.thickness_ratio,
            f.area_m2(),
            f.aspect_ratio(),
            f.taper(),
            mm(f.mean_chord_m()),
            mm(f.quarter_chord_m()),
            mm(a.centre_forward_of_cb_m.abs()),
            if a.centre_forward_of_cb_m < 0.0 {
                "aft of"
            } else {
                "forward of"
            },
            a.radius_ratio,
            a.k_wing_body,
            a.k_body_wing,
            a.lift_slope_per_rad,
            a.normal_force_slope_kg_m,
            a.profile_drag_kg_m,
            a.reynolds
        );
    }
}

fn hydrostatics(s: &mut String, vehicle: &Vehicle, r: &HullAnalysis) {
    let b = &r.balance;
    let _ = writeln!(
        s,
        "\nHydrostatics (ρ = {} kg/m³; the hull's volume, lifting surfaces not counted)",
        vehicle.water_density_kg_m3
    );
    let mut line = |label: &str, value: String| {
        let _ = writeln!(s, "  {label:<26} {value}");
    };
    line(
        "displaced mass ρV",
        format!("{:.3} kg", b.displaced_mass_kg),
    );
    line(
        "vehicle mass",
        format!("{:.3} kg (paper §4)", b.vehicle_mass_kg),
    );
    line(
        "net heaviness, bladder 0",
        format!(
            "{:+.3} kg ({})",
            b.net_heaviness_empty_kg,
            if b.net_heaviness_empty_kg < 0.0 {
                "light: floats"
            } else {
                "heavy: sinks"
            }
        ),
    );
    line(
        "bladder for neutral",
        format!(
            "{:.0} cm³ (the bladder holds 0–{:.0} cm³: {})",
            b.neutral_bladder_m3 * 1e6,
            b.bladder_capacity_m3 * 1e6,
            if b.bladder_covers_neutral() {
                "covered"
            } else {
                "NOT covered"
            }
        ),
    );
    if !b.bladder_covers_neutral() {
        let _ = writeln!(
            s,
            "  The sealed Table I hull displaces {:.2} kg more than the vehicle weighs; neutral at\n  \
             half the bladder needs {:+.2} kg of ballast, or that much of the hull free-flooding.\n  \
             The simulator does not use this volume: it derives V_hull = m_total/ρ − V_neutral\n  \
             = {:.2} L from the mass (docs/model.md §2), which is what the paper's experiments imply.",
            -b.net_heaviness_empty_kg,
            b.ballast_for_half_bladder_kg(vehicle.water_density_kg_m3),
            vehicle.hull_volume_m3() * 1e3
        );
    }
}

fn part_names(req: &Request) -> Vec<String> {
    std::iter::once("hull".to_string())
        .chain(req.surfaces.iter().map(|f| f.name.clone()))
        .collect()
}

fn added_mass(s: &mut String, req: &Request, r: &HullAnalysis) {
    let b = &r.added;
    let parts: Vec<AddedMass> = std::iter::once(b.hull)
        .chain(b.surfaces.iter().copied())
        .collect();
    let col = |pick: fn(&AddedMass) -> f64| parts.iter().map(pick).collect::<Vec<f64>>();
    let mut t = Table::new(
        "Added mass (paper Table III), strip theory about CB, each contribution; X_u̇ from Lamb's k1",
        &part_names(req),
    );
    let myring = &paper::TABLE_III_MYRING;
    let cfd = &paper::TABLE_III_CFD;
    let p = &r.props;
    let a = &b.total;
    t.row(
        &find(cfd, "X_u̇"),
        &col(|a| a.x_udot),
        a.x_udot,
        &format!(
            "vs CFD (no Myring value); k1 = {:.4} for L/d = {:.2}",
            r.lamb.axial,
            p.length_m / p.max_diameter_m
        ),
    );
    t.row(
        &find(myring, "Y_v̇"),
        &col(|a| a.y_vdot),
        a.y_vdot,
        "sway: vertical fins add here, wings do not",
    );
    t.row(
        &find(myring, "Z_ẇ"),
        &col(|a| a.z_wdot),
        a.z_wdot,
        "heave: hull −ρV plus the wings' finned sections",
    );
    t.row(
        &find(cfd, "K_ṗ"),
        &col(|a| a.k_pdot),
        a.k_pdot,
        "vs CFD; a body of revolution has none",
    );
    t.row(
        &find(myring, "M_q̇"),
        &col(|a| a.m_qdot),
        a.m_qdot,
        "see below",
    );
    t.row(
        &find(myring, "N_ṙ"),
        &col(|a| a.n_rdot),
        a.n_rdot,
        "see below",
    );
    s.push_str(&t.text);
    let _ = writeln!(
        s,
        "  M_ẇ = Z_q̇ = {:.4} kg·m (zero about the centroid of a bare hull); N_v̇ = Y_ṙ = {:.4} kg·m",
        clean(a.m_wdot),
        clean(a.n_vdot)
    );
    let half = p
        .centre_of_buoyancy_m
        .max(p.length_m - p.centre_of_buoyancy_m);
    let z_paper = find(myring, "Z_ẇ").value;
    let _ = writeln!(
        s,
        "  Why M_q̇ and N_ṙ differ so much: strip theory gives |M_q̇| ≤ |Z_ẇ| × (largest distance\n  \
         from CB)², at most {:.2} kg·m² with the paper's own Z_ẇ and this {:.0} mm hull, yet the\n  \
         paper prints {:.2}. About the nose tip (the origin of §4.2) the bare hull's is {:.2} kg·m²:\n  \
         the paper's value is not reproducible from its hull; we keep ours about CB, as the model needs.",
        z_paper.abs() * half * half,
        p.length_m * 1e3,
        find(myring, "M_q̇").value,
        r.added_about_nose.m_qdot
    );
    let _ = writeln!(
        s,
        "  Y_v̇ ≠ Z_ẇ in the paper (docs/model.md §6, where the paper is inconsistent): wings in the\n  \
         x–y plane add to Z_ẇ, not Y_v̇; the paper's Y_v̇ − Z_ẇ = {:.1} kg would be the wings' share\n  \
         with the axes swapped, yet its N_ṙ is smaller than its M_q̇.",
        find(myring, "Y_v̇").value - z_paper
    );
}

fn hydrodynamics(s: &mut String, req: &Request, r: &HullAnalysis) {
    let e = &r.estimate;
    let parts: Vec<&Contribution> = std::iter::once(&e.hull)
        .chain(e.surface_contributions.iter())
        .collect();
    let col =
        |pick: &dyn Fn(&Contribution) -> f64| parts.iter().map(|c| pick(c)).collect::<Vec<f64>>();
    let k = &e.polynomials;
    let mut t = Table::new(
        &format!(
            "Hydrodynamic coefficients (paper Table II), each contribution, at {} m/s (hull Re = {:.2e}), fitted over |α| ≤ 10°",
            req.reference_speed_m_s, e.reynolds
        ),
        &part_names(req),
    );
    let t2 = &paper::TABLE_II;
    t.row(
        &find(t2, "K_D0"),
        &col(&|c| c.polynomials.k_d0.value),
        k.k_d0.value,
        &format!(
            "hull C_f {:.5} (ITTC-57) × form factor {:.3} × S_wet; panels 2C_f(1 + 2t/c + 60(t/c)⁴)",
            e.skin_friction_coefficient, e.form_factor
        ),
    );
    t.row(
        &find(t2, "K_D"),
        &col(&|c| c.polynomials.k_d.value),
        k.k_d.value,
        "ours: drag grows with α (normal forces tilted, cross-flow); the paper's < 0",
    );
    t.row(
        &find(t2, "K_L0"),
        &col(&|c| c.polynomials.k_l0.value),
        k.k_l0.value,
        "zero by symmetry; the paper's is the asymmetry of its CAD/fit",
    );
    t.row(
        &find(t2, "K_α"),
        &col(&|c| c.polynomials.k_alpha.value),
        k.k_alpha.value,
        &format!(
            "hull: body lift {:.2} + cross-flow − K_D0; panels: normal force − drag",
            e.body_lift_slope_kg_m
        ),
    );
    t.row(
        &find(t2, "K_M0"),
        &col(&|c| c.polynomials.k_m0.value),
        k.k_m0.value,
        "zero by symmetry",
    );
    t.row(
        &find(t2, "K_M"),
        &col(&|c| c.polynomials.k_m.value),
        k.k_m.value,
        "without the Munk moment, which the model adds from m_f3 − m_f1",
    );
    t.row(
        &find(t2, "K_q"),
        &col(&|c| c.k_q),
        e.k_q,
        "panels' damping x_ac² and −Z_q̇, over V at the reference speed",
    );
    s.push_str(&t.text);
    let _ = writeln!(
        s,
        "  Also: cross-flow pitch damping K_Ω2 ≈ {:.3} N·m·s²/rad² (not written; the file's K_Ω1/K_Ω2\n  \
         are calibrated).",
        e.k_omega2
    );
    if !req.surfaces.is_empty() {
        let _ = writeln!(
            s,
            "  The paper gives no span or chord for its wings: the file's are estimates (docs/hull.md §3\n  \
             says how they were chosen and how far the result is from Tables II and III)."
        );
    }
}

fn pressure(s: &mut String, req: &Request, r: &HullAnalysis, vehicle: &Vehicle) {
    let (rho, g) = (vehicle.water_density_kg_m3, vehicle.gravity_m_s2);
    let mm = |m: f64| m * 1e3;
    let mpa = |pa: f64| pa * 1e-6;
    let spec = &req.pressure;
    let ph = &r.pressure;
    let m = &ph.material;
    let _ = writeln!(
        s,
        "\nPressure hull ({})",
        if req.pressure_from_file {
            "the file's [pressure_hull], with any command-line overrides".to_string()
        } else {
            "no [pressure_hull] in the file: the default choices of docs/hull.md §6; the paper gives no wall"
                .to_string()
        }
    );
    let mut line = |label: &str, value: String| {
        let _ = writeln!(s, "  {label:<26} {value}");
    };
    line(
        "material",
        format!(
            "{} (yield {:.0} MPa, E {:.1} GPa, ν {})",
            m.name,
            mpa(m.yield_pa),
            m.youngs_pa * 1e-9,
            m.poisson
        ),
    );
    let t = &ph.tube;
    line(
        "body tube",
        format!(
            "r_o {:.2} mm, wall {:.2} mm, D/t {:.1}; unsupported length {:.0} mm (critical {:.0} mm)",
            mm(t.outer_radius_m),
            mm(t.wall_m),
            t.d_over_t(),
            mm(t.unsupported_length_m),
            mm(t.critical_length())
        ),
    );
    line(
        "out-of-roundness",
        format!(
            "f0 {}{}, fabrication factor α_fab {}",
            ph.collapse.ovality,
            if ph.collapse.ovality < 0.005 {
                " (below DNV-ST-F101's floor of 0.005)"
            } else {
                ""
            },
            ph.collapse.fabrication_factor
        ),
    );
    let edge = |e: EdgeSupport| match e {
        EdgeSupport::Clamped => "clamped",
        EdgeSupport::SimplySupported => "simply supported",
    };
    line(
        "nose cap",
        match spec.nose_cap {
            NoseCapKind::Hemisphere => format!(
                "hemisphere of r {:.2} mm, wall {:.2} mm (paper §4.4: a spherical nose)",
                mm(t.outer_radius_m),
                mm(spec.nose_cap_thickness_m)
            ),
            NoseCapKind::Flat(e) => format!(
                "flat plate, {}, {:.2} mm thick",
                edge(e),
                mm(spec.nose_cap_thickness_m)
            ),
        },
    );
    line(
        "aft closure",
        match spec.aft_closure {
            AftClosureKind::Tail => format!(
                "the Myring tail carries the pressure, wall {:.2} mm (paper §4.1 checks it)",
                mm(spec.aft_thickness_m)
            ),
            AftClosureKind::Flat(e) => format!(
                "flat bulkhead, {}, {:.2} mm thick; the tail free-floods",
                edge(e),
                mm(spec.aft_thickness_m)
            ),
        },
    );
    let c = &r.check;
    line(
        &format!("at {} m", req.depth_m),
        format!(
            "p = ρgh {:.4} MPa; body thin-wall hoop {:.2}, axial {:.2} MPa; Lamé hoop {:.2}, Mises {:.2} MPa",
            mpa(c.pressure_pa),
            mpa(c.thin_hoop_pa),
            mpa(c.thin_axial_pa),
            mpa(c.lame_hoop_pa),
            mpa(c.von_mises_pa)
        ),
    );
    let col = &r.collapse;
    line(
        "collapse terms",
        format!(
            "p_el {:.3} MPa (long pipe, D outside) × {:.3} for the length; p_p {:.2} MPa",
            mpa(col.elastic_long_pa),
            col.length_factor,
            mpa(col.plastic_pa)
        ),
    );
    let p = c.pressure_pa;
    let _ = writeln!(
        s,
        "\n  {:<13} {:<23} {:>11} {:>8} {:>10}  method",
        "part",
        "mode",
        "limit (MPa)",
        format!("SF {} m", req.depth_m),
        "depth (m)"
    );
    let gov = r.rating.governing();
    for mode in &r.rating.modes {
        let mark = if std::ptr::eq(mode, gov) {
            "  ← governs"
        } else if !mode.rated {
            "  (reference, not rated)"
        } else {
            ""
        };
        let _ = writeln!(
            s,
            "  {:<13} {:<23} {:>11.3} {:>8.2} {:>10.0}  {}{mark}",
            mode.part.to_string(),
            mode.mode.to_string(),
            mpa(mode.limit_pa),
            mode.limit_pa / p,
            mode.limit_pa / (rho * g),
            mode.method
        );
    }
    let depth = r.rating.rated_depth_m(rho, g);
    let sf = gov.limit_pa / p;
    let _ = writeln!(
        s,
        "  Depth rating: {depth:.0} m, governed by {} {} ({}).\n  \
         Can it go to {} m? {}: the smallest safety factor there is {sf:.2} ({} {}).",
        gov.part,
        gov.mode,
        gov.method,
        req.depth_m,
        if sf >= 1.0 { "yes" } else { "NO" },
        gov.part,
        gov.mode
    );
    let wall = |w: Option<f64>| w.map_or("none".into(), |w| format!("{:.2} mm", mm(w)));
    let (tail_vm, body_vm) = r.tail_and_body_stress_per_pa;
    let _ = writeln!(
        s,
        "\n  Paper §4.1 (FEA, wall not given): safety factor {} (body) and {} (tail) at 100 m.\n  \
         Wall our formulas need for the body's {}: thin-wall hoop {}, Lamé von Mises {}, perfect\n  \
         buckling {}, collapse with ovality {}. The paper's is a yield factor: at its wall\n  \
         collapse, not yield, limits the depth.\n  \
         The tail: by membrane theory its largest von Mises stress is {:.1} p against the body's\n  \
         {:.1} p for one wall ({:+.0} %): a uniform-wall tail is no weaker than the body, and the tail\n  \
         wall our analysis needs for the FEA's {} is {}. The FEA's weaker tail points to what\n  \
         membrane formulas leave out: bending where the tail meets the flange, or a thinner tail.",
        paper::SAFETY_FACTOR_BODY_100M,
        paper::SAFETY_FACTOR_TAIL_100M,
        paper::SAFETY_FACTOR_BODY_100M,
        wall(r.walls_for_body[0]),
        wall(r.walls_for_body[1]),
        wall(r.walls_for_body[2]),
        wall(r.walls_for_body[3]),
        tail_vm,
        body_vm,
        100.0 * (tail_vm / body_vm - 1.0),
        paper::SAFETY_FACTOR_TAIL_100M,
        wall(r.tail_wall_for_tail)
    );
}
