//! What a sweep gave, in a few numbers and pictures: the distribution of every metric
//! (count, mean, standard deviation, percentiles), the ends and abort causes counted, a
//! histogram per metric and a parameter-against-metric scatter for every pair.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use crate::member::{MemberError, MemberResult};
use crate::spec::Spec;

/// The distribution of one column over the members that have a number in it.
#[derive(Debug, Clone, PartialEq)]
pub struct Distribution {
    /// Column name.
    pub name: String,
    /// Members with a finite value.
    pub count: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation.
    pub sd: f64,
    /// Smallest.
    pub min: f64,
    /// 5th percentile.
    pub p05: f64,
    /// Median.
    pub p50: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Largest.
    pub max: f64,
}

/// One named numeric column of the results, with a value per member (NaN where none).
pub fn numeric_columns(spec: &Spec, rows: &[MemberResult]) -> Vec<(String, Vec<f64>)> {
    let mut cols = Vec::new();
    for (i, p) in spec.parameters.iter().enumerate() {
        cols.push((p.key.clone(), rows.iter().map(|r| r.values[i]).collect()));
    }
    let ok = |f: &dyn Fn(&crate::member::Outcome) -> f64| -> Vec<f64> {
        rows.iter()
            .map(|r| r.outcome.as_ref().map_or(f64::NAN, f))
            .collect()
    };
    cols.push(("end_time_s".into(), ok(&|o| o.end_time_s)));
    cols.push(("max_depth_m".into(), ok(&|o| o.max_depth_m)));
    cols.push((
        "time_outside_envelope_s".into(),
        ok(&|o| o.time_outside_envelope_s.unwrap_or(f64::NAN)),
    ));
    cols.push((
        "abort_time_s".into(),
        ok(&|o| o.abort_time_s.unwrap_or(f64::NAN)),
    ));
    for (i, m) in spec.metrics.iter().enumerate() {
        cols.push((m.name.clone(), ok(&|o| o.metrics[i])));
    }
    cols
}

/// The distribution of `values` (non-finite values left out); None when none is finite.
pub fn distribution(name: &str, values: &[f64]) -> Option<Distribution> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let mean = v.iter().sum::<f64>() / n as f64;
    let sd = if n > 1 {
        (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    } else {
        0.0
    };
    // Linear interpolation between order statistics (the "type 7" percentile).
    let pct = |p: f64| {
        let h = p * (n - 1) as f64;
        let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
        v[lo] + (h - lo as f64) * (v[hi] - v[lo])
    };
    Some(Distribution {
        name: name.to_string(),
        count: n,
        mean,
        sd,
        min: v[0],
        p05: pct(0.05),
        p50: pct(0.5),
        p95: pct(0.95),
        max: v[n - 1],
    })
}

/// How many failing members the summary lists by name.
pub const FIRST_FAILURES: usize = 5;

/// The members whose input is refused (their values make an invalid vehicle, scenario,
/// mission or parameter), in member order: a sweep with any is itself invalid input.
pub fn invalid_members(rows: &[MemberResult]) -> Vec<(u64, &MemberError)> {
    rows.iter()
        .filter_map(|r| match &r.outcome {
            Err(e) if e.invalid_input => Some((r.member, e)),
            _ => None,
        })
        .collect()
}

/// The summary as Markdown: counts of ends, aborts and errors, the first failing members
/// with their reason, then one line per column.
pub fn markdown(spec: &Spec, rows: &[MemberResult]) -> String {
    let mut s = String::new();
    let failures: Vec<(u64, &MemberError)> = rows
        .iter()
        .filter_map(|r| r.outcome.as_ref().err().map(|e| (r.member, e)))
        .collect();
    let failed = failures.len();
    let invalid = failures.iter().filter(|(_, e)| e.invalid_input).count();
    let _ = writeln!(s, "# Sweep {}\n", spec.name);
    let _ = writeln!(
        s,
        "{} members, {} ran, {} failed: {} with invalid input, {} whose run failed (see the \
         `error` column).\n",
        rows.len(),
        rows.len() - failed,
        failed,
        invalid,
        failed - invalid
    );
    if failed > 0 {
        let _ = writeln!(s, "First failing members:\n");
        for (member, e) in failures.iter().take(FIRST_FAILURES) {
            let kind = if e.invalid_input {
                "invalid input"
            } else {
                "run failed"
            };
            let why = e.message.lines().next().unwrap_or("");
            let _ = writeln!(s, "- member {member}, {kind}: {why}");
        }
        if failed > FIRST_FAILURES {
            let _ = writeln!(s, "- … and {} more", failed - FIRST_FAILURES);
        }
        let _ = writeln!(s);
    }
    let mut ends: BTreeMap<String, usize> = BTreeMap::new();
    for r in rows {
        let key = match &r.outcome {
            Ok(o) => match &o.abort_cause {
                Some(c) => format!("{} (abort: {c})", o.end),
                None => o.end.clone(),
            },
            Err(e) => format!("failed: {}", e.message.lines().next().unwrap_or("")),
        };
        *ends.entry(key).or_default() += 1;
    }
    let _ = writeln!(s, "| how it ended | members |\n|---|---:|");
    for (k, n) in &ends {
        let _ = writeln!(s, "| {k} | {n} |");
    }
    let _ = writeln!(
        s,
        "\n| column | n | mean | sd | min | p5 | median | p95 | max |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|"
    );
    for (name, values) in numeric_columns(spec, rows) {
        if let Some(d) = distribution(&name, &values) {
            let _ = writeln!(
                s,
                "| {} | {} | {:.6} | {:.6} | {:.6} | {:.6} | {:.6} | {:.6} | {:.6} |",
                d.name, d.count, d.mean, d.sd, d.min, d.p05, d.p50, d.p95, d.max
            );
        }
    }
    s
}

/// Draw a histogram of each metric (and the built-in depth and envelope columns) and a
/// scatter of each parameter against each metric into `dir` as SVG. Returns the files.
pub fn plots(spec: &Spec, rows: &[MemberResult], dir: &Path) -> Result<Vec<PathBuf>, String> {
    sepiida_report::register_font(dir).map_err(|e| e.to_string())?;
    let cols = numeric_columns(spec, rows);
    let np = spec.parameters.len();
    let mut files = Vec::new();
    for (name, values) in &cols[np..] {
        let finite: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        if finite.is_empty() {
            continue;
        }
        let path = dir.join(format!("hist-{}.svg", file_name(name)));
        histogram(name, &finite, &path).map_err(|e| format!("{}: {e}", path.display()))?;
        files.push(path);
    }
    for (pname, pvalues) in &cols[..np] {
        for (mname, mvalues) in &cols[np..] {
            let points: Vec<(f64, f64)> = pvalues
                .iter()
                .zip(mvalues)
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .map(|(x, y)| (*x, *y))
                .collect();
            if points.is_empty() {
                continue;
            }
            let path = dir.join(format!(
                "scatter-{}-vs-{}.svg",
                file_name(mname),
                file_name(pname)
            ));
            scatter(pname, mname, &points, &path)
                .map_err(|e| format!("{}: {e}", path.display()))?;
            files.push(path);
        }
    }
    Ok(files)
}

fn file_name(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '-'
            }
        })
        .collect()
}

/// A range that plotters can draw even when every value is the same.
fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if hi > lo {
        let pad = 0.02 * (hi - lo);
        (lo - pad, hi + pad)
    } else {
        let pad = if lo == 0.0 { 1.0 } else { 0.01 * lo.abs() };
        (lo - pad, hi + pad)
    }
}

fn histogram(name: &str, v: &[f64], path: &Path) -> Result<(), Box<dyn std::error::Error>> {
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let bins = ((v.len() as f64).sqrt().ceil() as usize).clamp(1, 60);
    let (lo, hi) = padded(lo, hi);
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0u32; bins];
    for &x in v {
        counts[(((x - lo) / width) as usize).min(bins - 1)] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(1).max(1);
    let root = SVGBackend::new(path, (720, 440)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{name} ({} members)", v.len()), ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(lo..hi, 0u32..(top + top / 10 + 1))?;
    chart
        .configure_mesh()
        .x_desc(name)
        .y_desc("members")
        .draw()?;
    chart.draw_series(counts.iter().enumerate().map(|(i, &c)| {
        let x0 = lo + width * i as f64;
        Rectangle::new([(x0, 0), (x0 + width, c)], BLUE.mix(0.6).filled())
    }))?;
    root.present()?;
    Ok(())
}

fn scatter(
    x_name: &str,
    y_name: &str,
    points: &[(f64, f64)],
    path: &Path,
) -> Result<(), Box<dyn std::error::Error>> {
    let fold = |f: fn(&(f64, f64)) -> f64| {
        points
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            })
    };
    let (x0, x1) = fold(|p| p.0);
    let (y0, y1) = fold(|p| p.1);
    let (x0, x1) = padded(x0, x1);
    let (y0, y1) = padded(y0, y1);
    let root = SVGBackend::new(path, (720, 440)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{y_name} against {x_name}"), ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(x_name)
        .y_desc(y_name)
        .draw()?;
    // At most 5,000 points are drawn (every k-th member): enough to see the shape, and
    // the file stays small for a 1e6-member sweep.
    let k = points.len().div_ceil(5000).max(1);
    chart.draw_series(
        points
            .iter()
            .step_by(k)
            .map(|&p| Circle::new(p, 2, BLUE.mix(0.5).filled())),
    )?;
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_of_a_known_sample() {
        let v: Vec<f64> = (1..=101).map(f64::from).collect();
        let d = distribution("x", &v).unwrap();
        assert_eq!(
            (d.min, d.p05, d.p50, d.p95, d.max),
            (1.0, 6.0, 51.0, 96.0, 101.0)
        );
        assert!((d.mean - 51.0).abs() < 1e-12);
        // sd of 1..=101 (sample): sqrt(n(n+1)/12) with n = 101 → sqrt(101·102/12).
        assert!((d.sd - (101.0f64 * 102.0 / 12.0).sqrt()).abs() < 1e-9);
        assert!(distribution("x", &[f64::NAN]).is_none());
    }
}
