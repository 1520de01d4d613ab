//! The files `sepiida hull` writes besides its text: the hull's profile table and the side
//! and plan views (the hull's outline and the planform of each lifting surface it shows).

use std::path::Path;

use anyhow::Context;
use sepiida_hull::LiftingSurface;
use sepiida_report::{Figure, Line, Panel, TimeTable, render_png, render_svg};

use super::report::Request;

/// How much of a surface's span a view shows: |sin φ| from the side, |cos φ| from above.
fn span_shown(f: &LiftingSurface, side: bool) -> f64 {
    let phi = f.orientation.roll_rad();
    if side { phi.sin() } else { phi.cos() }.abs()
}

/// Whether a view shows the surface at all, rather than edge-on.
fn seen_in(f: &LiftingSurface, side: bool) -> bool {
    span_shown(f, side) >= 1e-3
}

/// A view's title. It names the surfaces it shows: wings seen edge-on from the side are not
/// drawn there, so the side view does not claim them.
fn view_title(req: &Request, side: bool) -> String {
    let hull = &req.hull;
    let names: Vec<&str> = req
        .surfaces
        .iter()
        .filter(|f| seen_in(f, side))
        .map(|f| f.name.as_str())
        .collect();
    format!(
        "Myring hull (paper Table I; n = {}, θ = {:.0}°){}: {} view",
        hull.nose_exponent,
        hull.tail_angle_rad.to_degrees(),
        if names.is_empty() {
            String::new()
        } else {
            format!(" with {}", names.join(", "))
        },
        if side { "side" } else { "plan" }
    )
}

/// The outline of the hull, top then bottom, as one closed line, and the planform of every
/// surface whose projection on the view is not edge-on, NaN between the pieces; both
/// coordinates in mm. `side`: the x–z view (vertical fins show), else the x–y view (wings
/// show).
fn outline(req: &Request, side: bool) -> (Vec<f64>, Vec<f64>) {
    let body = req.hull.body();
    let pts = body.sample(600);
    let mm = |m: f64| m * 1e3;
    let mut x: Vec<f64> = pts.iter().map(|p| mm(p.0)).collect();
    let mut y: Vec<f64> = pts.iter().map(|p| mm(p.1)).collect();
    for p in pts.iter().rev() {
        x.push(mm(p.0));
        y.push(-mm(p.1));
    }
    for f in &req.surfaces {
        if !seen_in(f, side) {
            continue;
        }
        let shown = span_shown(f, side);
        let root = |xr: f64| body.radius(xr);
        let (le0, te0) = (f.leading_edge_at(0.0), f.trailing_edge_at(0.0));
        let (le1, te1) = (f.leading_edge_at(f.span_m), f.trailing_edge_at(f.span_m));
        for sign in [1.0, -1.0] {
            let y_at = |xr: f64, span: f64| sign * mm(root(xr) + span * shown);
            x.push(mm(le0));
            y.push(f64::NAN);
            for (xx, yy) in [
                (le0, y_at(le0, 0.0)),
                (le1, y_at(le0, f.span_m)),
                (te1, y_at(te0, f.span_m)),
                (te0, y_at(te0, 0.0)),
            ] {
                x.push(mm(xx));
                y.push(yy);
            }
        }
    }
    (x, y)
}

/// The report's file, written by every run.
pub const REPORT: &str = "report.txt";

/// Every file `hull` writes in its output folder.
pub const OUTPUT_FILES: [&str; 6] = [
    REPORT,
    "profile.csv",
    "profile.png",
    "profile.svg",
    "planform.png",
    "planform.svg",
];

/// profile.csv, report.txt and (with `plots`) the side and plan views in `out`.
pub fn write_outputs(out: &Path, req: &Request, text: &str, plots: bool) -> anyhow::Result<()> {
    let hull = &req.hull;
    let pts = hull.body().sample(600);
    let mut table = TimeTable::new(pts.iter().map(|p| p.0).collect());
    table.push_column("r", "mm", pts.iter().map(|p| p.1 * 1e3).collect())?;
    table.push_column("r_lower", "mm", pts.iter().map(|p| -p.1 * 1e3).collect())?;
    let csv = out.join("profile.csv");
    let mut buf = Vec::new();
    table.write_csv(&mut buf)?;
    // The table's time axis is the axial coordinate here: say so in the header.
    let csv_text = String::from_utf8(buf)?.replacen("time_s", "x_m", 1);
    std::fs::write(&csv, csv_text).with_context(|| format!("cannot write {}", csv.display()))?;
    let report = out.join(REPORT);
    std::fs::write(&report, text).with_context(|| format!("cannot write {}", report.display()))?;
    if plots {
        // One closed outline per view, in its own figure: a single line needs no legend,
        // so nothing covers the nose.
        let (xs, side) = outline(req, true);
        let mut fig_table = TimeTable::new(xs);
        fig_table.push_column("side", "mm", side)?;
        let (xp, plan) = outline(req, false);
        let mut plan_table = TimeTable::new(xp);
        plan_table.push_column("plan", "mm", plan)?;
        // The same unit on both axes, so that the shape is not distorted in the reading.
        let x_label = "axial position x aft of the nose tip (mm)".to_string();
        let side_fig = Figure {
            title: view_title(req, true),
            x_label: x_label.clone(),
            panels: vec![Panel::new(
                "height z (mm)",
                vec![Line::solid("side", "side view")],
            )],
            markers: Vec::new(),
        };
        let plan_fig = Figure {
            title: view_title(req, false),
            x_label,
            panels: vec![Panel::new(
                "half-width y (mm)",
                vec![Line::solid("plan", "plan view")],
            )],
            markers: Vec::new(),
        };
        render_png(&fig_table, &side_fig, &out.join("profile.png"))?;
        render_svg(&fig_table, &side_fig, &out.join("profile.svg"))?;
        render_png(&plan_table, &plan_fig, &out.join("planform.png"))?;
        render_svg(&plan_table, &plan_fig, &out.join("planform.svg"))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use sepiida_hull::vehicle_sections::PressureHullSpec;
    use sepiida_hull::{MyringHull, Orientation};

    fn request(surfaces: Vec<LiftingSurface>) -> Request {
        let hull = MyringHull::paper();
        Request {
            pressure: PressureHullSpec::default_choices(&hull),
            hull,
            surfaces,
            pressure_from_file: false,
            depth_m: 100.0,
            reference_speed_m_s: 0.3,
        }
    }

    fn surface(name: &str, orientation: Orientation) -> LiftingSurface {
        LiftingSurface {
            name: name.into(),
            root_chord_m: 0.1,
            tip_chord_m: 0.05,
            span_m: 0.2,
            leading_edge_sweep_rad: 0.3,
            root_leading_edge_m: 0.4,
            orientation,
            thickness_ratio: 0.12,
        }
    }

    #[test]
    fn each_view_names_only_the_surfaces_it_shows() {
        let req = request(vec![
            surface("wings", Orientation::Horizontal),
            surface("fin", Orientation::Vertical),
        ]);
        let side = view_title(&req, true);
        let plan = view_title(&req, false);
        assert!(side.ends_with("with fin: side view"), "{side}");
        assert!(plan.ends_with("with wings: plan view"), "{plan}");
        let bare = view_title(
            &request(vec![surface("wings", Orientation::Horizontal)]),
            true,
        );
        assert!(!bare.contains("with"), "{bare}");
    }

    #[test]
    fn the_outline_is_in_mm_on_both_axes() {
        let req = request(Vec::new());
        let (x, z) = outline(&req, true);
        let props = sepiida_hull::BodyProperties::of(&req.hull.body());
        let x_max = x.iter().copied().fold(f64::NAN, f64::max);
        let z_max = z.iter().copied().fold(f64::NAN, f64::max);
        let (length_mm, radius_mm) = (1e3 * props.length_m, 0.5e3 * props.max_diameter_m);
        assert!(
            (x_max - length_mm).abs() < 1.0,
            "{x_max} mm, length {length_mm} mm"
        );
        assert!(
            (z_max - radius_mm).abs() < 1.0,
            "{z_max} mm, radius {radius_mm} mm"
        );
    }
}
