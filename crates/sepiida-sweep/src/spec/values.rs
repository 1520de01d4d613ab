//! A `[[parameter]]`'s values: a grid's list, or a distribution to draw from, checked.

use sepiida_model::validate::{End, Invalid, check, quoted};

use super::Distribution;
use super::file::ParameterSection;

/// The distributions a file may name.
const DISTRIBUTIONS: [&str; 3] = ["uniform", "normal", "log-normal"];

/// Above `lo` (open) with no upper bound, for a spread or a scale.
fn above(key: String, value: f64, lo: f64, why: &str) -> Result<f64, Invalid> {
    check(&key, value, End::Open(lo), End::Open(f64::INFINITY), "")
        .map_err(|e| if why.is_empty() { e } else { e.because(why) })
}

/// A number the table must give.
fn need(key: String, v: Option<f64>) -> Result<f64, Invalid> {
    match v {
        Some(x) if x.is_finite() => Ok(x),
        Some(x) => Err(Invalid::new(key, x, "a finite number")),
        None => Err(Invalid::new(key, "nothing", "a finite number")),
    }
}

/// The values of a grid parameter. `key` names a field of this `[[parameter]]`.
pub(super) fn grid_values(
    p: &ParameterSection,
    key: &dyn Fn(&str) -> String,
) -> Result<Vec<f64>, Invalid> {
    let drawn = [
        ("mean", p.mean),
        ("sd", p.sd),
        ("median", p.median),
        ("sigma", p.sigma),
    ];
    if let Some(d) = &p.distribution {
        return Err(not_for_grid(key("distribution"), quoted(d)));
    }
    if let Some((field, Some(v))) = drawn.iter().find(|(_, v)| v.is_some()) {
        return Err(not_for_grid(key(field), v));
    }
    let values = match (&p.values, p.min, p.max, p.count) {
        (Some(v), None, None, None) => v.clone(),
        (None, Some(lo), Some(hi), Some(n)) => {
            need(key("min"), Some(lo))?;
            check(
                &key("max"),
                hi,
                End::Closed(lo),
                End::Open(f64::INFINITY),
                "",
            )
            .map_err(|e| e.because("at least min"))?;
            if !(1..=1_000_000).contains(&n) {
                return Err(Invalid::new(key("count"), n, "[1, 1000000]"));
            }
            if n == 1 {
                vec![lo]
            } else {
                // lo + i·(hi − lo)/(n − 1): the ends exactly, no running sum.
                (0..n)
                    .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
                    .collect()
            }
        }
        (values, min, max, count) => {
            let given: Vec<&str> = [
                ("values", values.is_some()),
                ("min", min.is_some()),
                ("max", max.is_some()),
                ("count", count.is_some()),
            ]
            .iter()
            .filter(|(_, g)| *g)
            .map(|(f, _)| *f)
            .collect();
            return Err(Invalid::new(
                key("values"),
                format!("{{{}}}", given.join(", ")),
                "values = [...], or all of min, max and count",
            )
            .because("the fields a grid parameter gives"));
        }
    };
    if values.is_empty() {
        return Err(Invalid::new(key("values"), "[]", "at least one value"));
    }
    if let Some(x) = values.iter().find(|x| !x.is_finite()) {
        return Err(Invalid::new(key("values"), x, "finite numbers"));
    }
    Ok(values)
}

fn not_for_grid(key: String, value: impl std::fmt::Display) -> Invalid {
    Invalid::new(key, value, "absent for method = \"grid\"").because(
        "a grid takes values = [...] or min, max and count; distributions are for \
         monte-carlo and latin-hypercube",
    )
}

/// The distribution of a drawn parameter (Monte Carlo, Latin hypercube).
pub(super) fn distribution(
    p: &ParameterSection,
    key: &dyn Fn(&str) -> String,
) -> Result<Distribution, Invalid> {
    if let Some(v) = &p.values {
        return Err(not_drawn(key("values"), format!("{v:?}")));
    }
    if let Some(n) = p.count {
        return Err(not_drawn(key("count"), n));
    }
    let unused =
        |fields: &[(&str, Option<f64>)], name: &str| match fields.iter().find(|(_, v)| v.is_some())
        {
            Some((field, Some(v))) => Err(Invalid::new(
                key(field),
                v,
                format!("absent for the {name} distribution"),
            )),
            _ => Ok(()),
        };
    match p.distribution.as_deref() {
        Some("uniform") => {
            unused(
                &[
                    ("mean", p.mean),
                    ("sd", p.sd),
                    ("median", p.median),
                    ("sigma", p.sigma),
                ],
                "uniform",
            )?;
            let min = need(key("min"), p.min)?;
            let max = above(key("max"), need(key("max"), p.max)?, min, "more than min")?;
            Ok(Distribution::Uniform { min, max })
        }
        Some("normal") => {
            unused(
                &[
                    ("min", p.min),
                    ("max", p.max),
                    ("median", p.median),
                    ("sigma", p.sigma),
                ],
                "normal",
            )?;
            let mean = need(key("mean"), p.mean)?;
            let sd = above(key("sd"), need(key("sd"), p.sd)?, 0.0, "")?;
            Ok(Distribution::Normal { mean, sd })
        }
        Some("log-normal") => {
            unused(
                &[
                    ("min", p.min),
                    ("max", p.max),
                    ("mean", p.mean),
                    ("sd", p.sd),
                ],
                "log-normal",
            )?;
            let median = above(key("median"), need(key("median"), p.median)?, 0.0, "")?;
            let sigma = above(key("sigma"), need(key("sigma"), p.sigma)?, 0.0, "")?;
            Ok(Distribution::LogNormal { median, sigma })
        }
        Some(other) => Err(Invalid::one_of(key("distribution"), other, &DISTRIBUTIONS)),
        None => Err(Invalid::new(
            key("distribution"),
            "nothing",
            format!("one of \"{}\"", DISTRIBUTIONS.join("\", \"")),
        )),
    }
}

fn not_drawn(key: String, value: impl std::fmt::Display) -> Invalid {
    Invalid::new(key, value, "absent for a drawn parameter")
        .because("values and count are for method = \"grid\"; monte-carlo and latin-hypercube take a distribution")
}
