//! The report of a glider fit: the printed tables (also summary.txt), series.csv and the
//! residual figures.

use std::fmt::Write as _;
use std::fs;
use std::path::Path;

use anyhow::Context;
use sepiida_ident::glider::{GliderConfig, GliderModel, ModelKind, Prediction, Stats};
use sepiida_ident::{BoundSide, FitReport, Termination};
use sepiida_report::{Figure, Line, Panel, TimeTable, render_png, render_svg};

use super::GliderArgs;
use super::load::{Loaded, Source};
use crate::failure::{Classify, Failure};
use crate::output::write_csv;

/// Everything a report needs.
pub struct Run<'a> {
    pub args: &'a GliderArgs,
    pub loaded: &'a Loaded,
    pub config: &'a GliderConfig,
    pub model: &'a GliderModel,
    pub fitted: &'a FitReport,
    pub predictions: &'a [Prediction],
    pub fit_flags: &'a [Vec<bool>],
    pub score_flags: &'a [Vec<bool>],
    pub fit_stats: Stats,
    pub score_stats: Stats,
    /// Whether the score is on held-out samples.
    pub held_out: bool,
    pub cut_time: Option<f64>,
    pub fit_seconds: f64,
    pub dmin: f64,
    pub dmax: f64,
    pub smin: f64,
    pub smax: f64,
}

/// A number in a short, readable form: fixed for ordinary magnitudes, scientific otherwise.
fn num(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if !v.is_finite() {
        format!("{v}")
    } else if (1e-3..1e5).contains(&v.abs()) {
        let digits = (5 - v.abs().log10().floor() as i32).clamp(0, 7) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.4e}")
    }
}

fn bound(v: f64) -> String {
    if v.is_finite() { num(v) } else { "–".into() }
}

fn window(lo: f64, hi: f64) -> String {
    // Shortest form that reads back the same number (10, 2.5, …).
    let side = |v: f64| {
        if v.is_finite() {
            format!("{v}")
        } else {
            String::new()
        }
    };
    format!("{}..{} m", side(lo), side(hi))
}

/// The printed report.
pub fn text(r: &Run) -> String {
    let mut s = String::new();
    let f = r.fitted;
    let kind = r.config.kind.name();
    let _ = writeln!(
        s,
        "sepiida ident glider: {} model, {}",
        kind,
        r.config.family.name()
    );
    for (k, label) in r.loaded.labels.iter().enumerate() {
        let n: usize = r
            .loaded
            .series
            .iter()
            .zip(&r.loaded.origin)
            .filter(|(_, o)| **o == k)
            .map(|(s, _)| s.len())
            .sum();
        let _ = writeln!(
            s,
            "  data: {label}: {n} samples ({} dropped for a missing field)",
            r.loaded.dropped[k]
        );
    }
    let _ = writeln!(
        s,
        "  fitted samples: depth {}{}{}; measured w = −dP/dt / (ρ0 g), ρ0 = {} kg/m³",
        window(r.dmin, r.dmax),
        if r.args.min_pitch_deg > 0.0 {
            format!(", |pitch| ≥ {}°", num(r.args.min_pitch_deg))
        } else {
            String::new()
        },
        if r.args.pump_guard_s > 0.0 {
            format!(
                ", none while pumping or {} s after",
                num(r.args.pump_guard_s)
            )
        } else {
            String::new()
        },
        num(r.config.rho0_kg_m3)
    );
    if let Some(cut) = r.cut_time {
        let t0 = r.model.time_s(0)[0];
        let which = match r.args.fit_half {
            Some(super::Half::Second) => "after",
            _ => "before",
        };
        let _ = writeln!(
            s,
            "  split: fitted on samples {which} t0 + {:.0} s; scored on the other part, depth {}",
            cut - t0,
            window(r.smin, r.smax)
        );
    }
    if r.config.kind == ModelKind::Dynamic {
        let _ = writeln!(
            s,
            "  dynamic: added mass k1 = {}, k2 = {} (fractions of the mass), RK4 with steps ≤ {} s{}",
            num(r.config.added_mass_axial),
            num(r.config.added_mass_normal),
            num(r.config.max_step_s),
            if r.config.momentum_form {
                ", momentum form (M v̇ = F − Ṁ v)"
            } else {
                ""
            }
        );
    }
    s.push('\n');

    // The parameter table, with the basestation's values beside a Seaglider's.
    let basestation = r.loaded.basestation.first();
    let _ = writeln!(
        s,
        "{:<20} {:>14} {:>12} {:>9}  {:<7} {:>12} {:>12}{}",
        "parameter",
        "value",
        "±σ",
        "unit",
        "status",
        "lower",
        "upper",
        if basestation.is_some() {
            format!(" {:>14}", "basestation")
        } else {
            String::new()
        }
    );
    let ids = r.config.family.parameter_ids();
    for (p, id) in f.parameters.iter().zip(ids) {
        let status = status(p);
        let se = p.std_error.map_or("–".to_string(), num);
        let base = basestation
            .map(|_| format!(" {:>14}", basestation_value(r, *id).map_or("–".into(), num)));
        let _ = writeln!(
            s,
            "{:<20} {:>14} {:>12} {:>9}  {:<7} {:>12} {:>12}{}",
            p.spec.name,
            num(p.value),
            se,
            id.unit(),
            status,
            bound(p.spec.lower),
            bound(p.spec.upper),
            base.unwrap_or_default()
        );
    }
    if let Some(b) = basestation {
        let _ = writeln!(
            s,
            "  basestation column: the sg_cal_* values stored in {} (volume: volmax + (C_VBD − VBD_MIN)·VBD_CNV − vbdbias)",
            b.file.display()
        );
        // Our volume in the basestation's own terms: the vbdbias that gives it at its volmax.
        let volume = ids
            .iter()
            .position(|&id| id == sepiida_ident::glider::ParamId::VolumeM3)
            .map(|j| &f.parameters[j]);
        if let (Some(v0), Some(p)) = (b.volume0_m3, volume) {
            let ours = b.model.vbdbias_m3 + (v0 - p.value);
            let se = p
                .std_error
                .map_or(String::new(), |e| format!(" ± {}", num(e * 1e6)));
            let _ = writeln!(
                s,
                "  in the basestation's terms: volmax {} cc; vbdbias basestation {} cc, ours {}{se} cc",
                num(b.model.volmax_m3 * 1e6),
                num(b.model.vbdbias_m3 * 1e6),
                num(ours * 1e6),
            );
        }
    }

    // Correlations and the verdict.
    if let Some(corr) = &f.correlation
        && f.estimated.len() > 1
    {
        s.push_str("\ncorrelation matrix\n");
        let names: Vec<&str> = f
            .estimated
            .iter()
            .map(|&j| f.parameters[j].spec.name.as_str())
            .collect();
        let _ = write!(s, "{:<20}", "");
        for n in &names {
            let _ = write!(s, " {:>10}", truncate(n, 10));
        }
        s.push('\n');
        for (a, n) in names.iter().enumerate() {
            let _ = write!(s, "{:<20}", n);
            for b in 0..names.len() {
                let _ = write!(s, " {:>10.3}", corr[(a, b)]);
            }
            s.push('\n');
        }
    }
    let c = &f.constraint;
    let _ = writeln!(
        s,
        "\nconstraint: condition number of the scaled JᵀJ {}, largest |correlation| {:.3}{}",
        if c.condition_number.is_finite() {
            format!("{:.3e}", c.condition_number)
        } else {
            "∞ (singular)".into()
        },
        c.max_abs_correlation,
        c.most_correlated
            .as_ref()
            .map_or(String::new(), |(a, b)| format!(" ({a}, {b})"))
    );
    let _ = writeln!(s, "verdict: {}", c.verdict.describe());

    // Residuals.
    let cm = |v: f64| v * 100.0;
    let _ = writeln!(
        s,
        "\nresidual w (model − measured), cm/s: RMS, mean, samples"
    );
    let _ = writeln!(
        s,
        "  fitted        {:>8.4} {:>8.4} {:>6}",
        cm(r.fit_stats.rms_m_s),
        cm(r.fit_stats.mean_m_s),
        r.fit_stats.n
    );
    if r.held_out {
        let _ = writeln!(
            s,
            "  held out      {:>8.4} {:>8.4} {:>6}",
            cm(r.score_stats.rms_m_s),
            cm(r.score_stats.mean_m_s),
            r.score_stats.n
        );
    } else {
        let _ = writeln!(s, "  held out      (no split: use --split or --fit-half)");
    }
    if r.loaded.source == Source::Seaglider {
        // The basestation's own model on the same samples.
        let stat = |flags: &[Vec<bool>]| {
            let mut v = Vec::new();
            for (k, fl) in flags.iter().enumerate() {
                let base = &r.loaded.basestation[k].vert_speed_m_s;
                let meas = r.model.measured_w(k);
                for (i, &on) in fl.iter().enumerate() {
                    if on && base[i].is_finite() {
                        v.push(base[i] - meas[i]);
                    }
                }
            }
            Stats::of(v)
        };
        let b = stat(r.fit_flags);
        let _ = writeln!(
            s,
            "  basestation's vert_speed on the fitted samples {:>8.4} {:>8.4} {:>6}",
            cm(b.rms_m_s),
            cm(b.mean_m_s),
            b.n
        );
        if r.held_out {
            let b = stat(r.score_flags);
            let _ = writeln!(
                s,
                "  basestation's vert_speed on the held-out samples {:>8.4} {:>8.4} {:>6}",
                cm(b.rms_m_s),
                cm(b.mean_m_s),
                b.n
            );
        }
    }
    let _ = writeln!(
        s,
        "\nfit: {} residual evaluations, {}, {:.3} s wall; σ = {:.4} cm/s over {} degrees of freedom",
        f.evaluations,
        match &f.termination {
            Termination::Converged => "converged".to_string(),
            Termination::MaxEvaluations => "stopped at the evaluation limit".to_string(),
            Termination::Failed(why) => format!("stopped: {why}"),
        },
        r.fit_seconds,
        f.sigma * 100.0,
        f.degrees_of_freedom
    );
    s
}

fn truncate(s: &str, n: usize) -> String {
    s.chars().take(n).collect()
}

/// The summary, written last by every run.
pub const SUMMARY: &str = "summary.txt";

/// Every file `ident glider` writes in its output folder.
pub const OUTPUT_FILES: [&str; 8] = [
    "series.csv",
    "w.png",
    "w.svg",
    "residual_depth.png",
    "residual_depth.svg",
    "parameters.csv",
    "fit.csv",
    SUMMARY,
];

/// Prints the report and writes the files into `out`, a folder made ready for them.
pub fn write(r: &Run, out: &Path) -> Result<(), Failure> {
    let mut report = text(r);
    let mut files = Vec::new();

    // One table for every series, in time order, NaN rows between series.
    let t0 = r.model.time_s(0)[0];
    let mut time = Vec::new();
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); 13];
    for s in 0..r.model.series_count() {
        if s > 0 {
            time.push(f64::NAN);
            for c in cols.iter_mut() {
                c.push(f64::NAN);
            }
        }
        let series = &r.loaded.series[s];
        let pred = &r.predictions[s];
        let meas = r.model.measured_w(s);
        let depth = r.model.depth_m(s);
        for i in 0..series.len() {
            let res = pred.w_m_s[i] - meas[i];
            time.push(series.time_s[i] - t0);
            let fit = r.fit_flags[s][i];
            let score = r.score_flags[s][i] && r.held_out;
            let row = [
                s as f64,
                depth[i],
                series.pitch_rad[i].to_degrees(),
                series.buoyancy_change_m3[i] * 1e6,
                series.density_kg_m3[i],
                meas[i] * 100.0,
                pred.w_m_s[i] * 100.0,
                res * 100.0,
                pred.speed_m_s[i] * 100.0,
                pred.alpha_rad[i].to_degrees(),
                f64::from(u8::from(fit)),
                if fit { res * 100.0 } else { f64::NAN },
                if score { res * 100.0 } else { f64::NAN },
            ];
            for (c, v) in cols.iter_mut().zip(row) {
                c.push(v);
            }
        }
    }
    let names: [(&str, &str); 13] = [
        ("series", ""),
        ("depth", "m"),
        ("pitch", "deg"),
        ("buoyancy_change", "cm3"),
        ("density", "kg/m3"),
        ("w_measured", "cm/s"),
        ("w_model", "cm/s"),
        ("residual", "cm/s"),
        ("speed_model", "cm/s"),
        ("alpha_model", "deg"),
        ("in_fit", ""),
        ("residual_fitted", "cm/s"),
        ("residual_held_out", "cm/s"),
    ];
    let mut table = TimeTable::new(time);
    for ((name, unit), values) in names.iter().zip(cols) {
        table.push_column(*name, *unit, values).run_failed()?;
    }
    // The CSV holds the samples only (no separator rows), with absolute time.
    let mut csv = TimeTable::new(
        (0..r.model.series_count())
            .flat_map(|s| r.model.time_s(s).to_vec())
            .collect(),
    );
    for c in &table.columns {
        let values = c
            .values
            .iter()
            .zip(&table.time_s)
            .filter(|(_, t)| t.is_finite())
            .map(|(v, _)| *v)
            .collect();
        csv.push_column(c.name.clone(), c.unit.clone(), values)
            .run_failed()?;
    }
    let csv_path = out.join("series.csv");
    write_csv(&csv, &csv_path).run_failed()?;
    files.push(csv_path);

    if !r.args.no_plots {
        let fig = Figure {
            title: format!(
                "{} model: measured and modelled vertical velocity",
                r.config.kind.name()
            ),
            x_label: "time since the first sample (s)".into(),
            panels: vec![
                Panel::new(
                    "w (cm/s, up)",
                    vec![
                        Line::solid("w_measured", "measured −dP/dt/(ρ0 g)"),
                        Line::solid("w_model", "model"),
                    ],
                ),
                Panel::new(
                    "residual (cm/s)",
                    if r.held_out {
                        vec![
                            Line::solid("residual_fitted", "fitted samples"),
                            Line::solid("residual_held_out", "held-out samples"),
                        ]
                    } else {
                        vec![Line::solid("residual_fitted", "fitted samples")]
                    },
                ),
                Panel::new("depth (m)", vec![Line::solid("depth", "depth")]).y_increasing_down(),
            ],
            markers: Vec::new(),
        };
        for ext in ["png", "svg"] {
            let p = out.join(format!("w.{ext}"));
            if ext == "png" {
                render_png(&table, &fig, &p).run_failed()?;
            } else {
                render_svg(&table, &fig, &p).run_failed()?;
            }
            files.push(p);
        }
        // Residual against depth: mean and RMS in 1 m bins, fitted and held-out samples.
        let depth_table = depth_bins(r)?;
        let mut panels = vec![Panel::new(
            "mean residual (cm/s)",
            if r.held_out {
                vec![
                    Line::solid("mean_fitted", "fitted samples"),
                    Line::solid("mean_held_out", "held-out samples"),
                ]
            } else {
                vec![Line::solid("mean_fitted", "fitted samples")]
            },
        )];
        panels.push(Panel::new(
            "RMS residual (cm/s)",
            if r.held_out {
                vec![
                    Line::solid("rms_fitted", "fitted samples"),
                    Line::solid("rms_held_out", "held-out samples"),
                ]
            } else {
                vec![Line::solid("rms_fitted", "fitted samples")]
            },
        ));
        let fig = Figure {
            title: format!(
                "{} model: residual against depth (1 m bins)",
                r.config.kind.name()
            ),
            x_label: "depth (m)".into(),
            panels,
            markers: Vec::new(),
        };
        for ext in ["png", "svg"] {
            let p = out.join(format!("residual_depth.{ext}"));
            if ext == "png" {
                render_png(&depth_table, &fig, &p).run_failed()?;
            } else {
                render_svg(&depth_table, &fig, &p).run_failed()?;
            }
            files.push(p);
        }
    }
    let params_path = out.join("parameters.csv");
    fs::write(&params_path, parameters_csv(r))
        .with_context(|| format!("cannot write {}", params_path.display()))
        .run_failed()?;
    files.push(params_path);
    let fit_path = out.join("fit.csv");
    fs::write(&fit_path, fit_csv(r))
        .with_context(|| format!("cannot write {}", fit_path.display()))
        .run_failed()?;
    files.push(fit_path);
    let summary = out.join(SUMMARY);
    files.push(summary.clone());
    report.push_str("\nfiles written:\n");
    for f in &files {
        let _ = writeln!(report, "  {}", f.display());
    }
    fs::write(&summary, &report)
        .with_context(|| format!("cannot write {}", summary.display()))
        .run_failed()?;
    print!("{report}");
    Ok(())
}

/// The basestation's value of a parameter, where it stores one.
fn basestation_value(r: &Run, id: sepiida_ident::glider::ParamId) -> Option<f64> {
    use sepiida_ident::glider::ParamId as P;
    let b = r.loaded.basestation.first()?;
    match id {
        P::MassKg => Some(b.model.mass_kg),
        P::VolumeM3 => b.volume0_m3,
        P::HdA => Some(b.model.hd_a),
        P::HdB => Some(b.model.hd_b),
        P::HdC => Some(b.model.hd_c),
        P::CompressPerPa => Some(b.model.abs_compress_per_pa),
        P::ExpanPerK => Some(b.model.therm_expan_per_k),
        _ => None,
    }
}

fn status(p: &sepiida_ident::FittedParameter) -> &'static str {
    match (p.spec.free, p.at_bound) {
        (false, _) => "fixed",
        (true, Some(BoundSide::Lower)) => "at low",
        (true, Some(BoundSide::Upper)) => "at high",
        (true, None) => "free",
    }
}

/// parameters.csv: one row per parameter, full precision, for scripts.
fn parameters_csv(r: &Run) -> String {
    let mut s = String::from("name,unit,value,std_error,status,lower,upper,start,basestation\n");
    let opt = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:e}"));
    for (p, id) in r
        .fitted
        .parameters
        .iter()
        .zip(r.config.family.parameter_ids())
    {
        let _ = writeln!(
            s,
            "{},{},{:e},{},{},{:e},{:e},{:e},{}",
            p.spec.name,
            id.unit(),
            p.value,
            opt(p.std_error),
            status(p),
            p.spec.lower,
            p.spec.upper,
            p.spec.value,
            opt(basestation_value(r, *id))
        );
    }
    s
}

/// fit.csv: key,value rows of the fit's numbers, for scripts.
fn fit_csv(r: &Run) -> String {
    let f = r.fitted;
    let mut rows: Vec<(String, String)> = vec![
        ("model".into(), r.config.kind.name().into()),
        ("fit_wall_s".into(), format!("{:e}", r.fit_seconds)),
        ("evaluations".into(), f.evaluations.to_string()),
        (
            "condition_number".into(),
            format!("{:e}", f.constraint.condition_number),
        ),
        (
            "max_abs_correlation".into(),
            format!("{:e}", f.constraint.max_abs_correlation),
        ),
        ("verdict".into(), format!("{:?}", f.constraint.verdict)),
        (
            "rms_fitted_cm_s".into(),
            format!("{:e}", r.fit_stats.rms_m_s * 100.0),
        ),
        (
            "mean_fitted_cm_s".into(),
            format!("{:e}", r.fit_stats.mean_m_s * 100.0),
        ),
        ("n_fitted".into(), r.fit_stats.n.to_string()),
    ];
    if r.held_out {
        rows.push((
            "rms_held_out_cm_s".into(),
            format!("{:e}", r.score_stats.rms_m_s * 100.0),
        ));
        rows.push((
            "mean_held_out_cm_s".into(),
            format!("{:e}", r.score_stats.mean_m_s * 100.0),
        ));
        rows.push(("n_held_out".into(), r.score_stats.n.to_string()));
    }
    let mut s = String::from("key,value\n");
    for (k, v) in rows {
        let _ = writeln!(s, "{k},{v}");
    }
    s
}

/// Mean and RMS residual per 1 m depth bin (`sepiida_ident`'s), as a table whose "time"
/// axis is depth, in cm/s.
fn depth_bins(r: &Run) -> Result<TimeTable, Failure> {
    let held_out = r.held_out.then_some(r.score_flags);
    let bins = sepiida_ident::glider::depth_bins::depth_bins(
        r.model,
        r.predictions,
        r.fit_flags,
        held_out,
    );
    let mut t = TimeTable::new(bins.iter().map(|b| b.depth_m).collect());
    let cm_s = |f: fn(&sepiida_ident::glider::depth_bins::DepthBin) -> f64| {
        bins.iter().map(|b| f(b) * 100.0).collect::<Vec<f64>>()
    };
    t.push_column("mean_fitted", "cm/s", cm_s(|b| b.fitted.mean_m_s))
        .run_failed()?;
    t.push_column("rms_fitted", "cm/s", cm_s(|b| b.fitted.rms_m_s))
        .run_failed()?;
    t.push_column("mean_held_out", "cm/s", cm_s(|b| b.held_out.mean_m_s))
        .run_failed()?;
    t.push_column("rms_held_out", "cm/s", cm_s(|b| b.held_out.rms_m_s))
        .run_failed()?;
    Ok(t)
}
