//! The sampling methods: grid combinations, Monte Carlo moments, Latin hypercube strata,
//! and the member seed's independence from the shard it runs in.

use sepiida_sweep::{Shard, plan, plan_shard};

use crate::common::{scratch, short_scenario, spec_in};

#[test]
fn a_grid_runs_every_combination_first_parameter_slowest() {
    let dir = scratch("grid");
    short_scenario(&dir, 1.0);
    let spec = spec_in(
        &dir,
        r#"
[sweep]
name = "grid"
method = "grid"
scenario = "short.toml"
[[parameter]]
key = "vehicle.hydrodynamics.k_d0"
values = [4.0, 5.0]
[[parameter]]
key = "scenario.initial.depth_m"
min = 1.0
max = 3.0
count = 3
"#,
    );
    let values: Vec<Vec<f64>> = plan(&spec).into_iter().map(|m| m.values).collect();
    assert_eq!(
        values,
        vec![
            vec![4.0, 1.0],
            vec![4.0, 2.0],
            vec![4.0, 3.0],
            vec![5.0, 1.0],
            vec![5.0, 2.0],
            vec![5.0, 3.0]
        ]
    );
}

fn mc_spec(dir: &std::path::Path, method: &str, members: u64) -> sepiida_sweep::Spec {
    short_scenario(dir, 1.0);
    spec_in(
        dir,
        &format!(
            r#"
[sweep]
name = "draws"
method = "{method}"
members = {members}
seed = 11
scenario = "short.toml"
[[parameter]]
key = "vehicle.hydrodynamics.k_d0"
distribution = "normal"
mean = 4.0
sd = 0.5
[[parameter]]
key = "vehicle.hydrodynamics.k_l0"
distribution = "uniform"
min = -1.0
max = 1.0
[[parameter]]
key = "vehicle.hydrodynamics.k_alpha"
distribution = "log-normal"
median = 100.0
sigma = 0.3
"#
        ),
    )
}

#[test]
fn monte_carlo_draws_have_their_distributions_moments() {
    let dir = scratch("mc");
    let n = 20_000;
    let members = plan(&mc_spec(&dir, "monte-carlo", n));
    let col = |i: usize| members.iter().map(|m| m.values[i]).collect::<Vec<f64>>();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let sd = |v: &[f64]| {
        let m = mean(v);
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
    };
    // Bounds: 5 standard errors (sd/√n for the mean, ≈ sd/√(2n) for the sd).
    let se = 1.0 / (n as f64).sqrt();
    let normal = col(0);
    assert!(
        (mean(&normal) - 4.0).abs() < 5.0 * 0.5 * se,
        "{}",
        mean(&normal)
    );
    assert!(
        (sd(&normal) - 0.5).abs() < 5.0 * 0.5 * se,
        "{}",
        sd(&normal)
    );
    let uniform = col(1);
    assert!(uniform.iter().all(|x| (-1.0..=1.0).contains(x)));
    let usd = 2.0 / 12f64.sqrt();
    assert!(mean(&uniform).abs() < 5.0 * usd * se);
    assert!((sd(&uniform) - usd).abs() < 5.0 * usd * se);
    let logs: Vec<f64> = col(2).iter().map(|x| x.ln()).collect();
    assert!((mean(&logs) - 100f64.ln()).abs() < 5.0 * 0.3 * se);
    assert!((sd(&logs) - 0.3).abs() < 5.0 * 0.3 * se);
    // Seeds differ between members.
    let mut seeds: Vec<u64> = members.iter().map(|m| m.seed).collect();
    seeds.sort();
    seeds.dedup();
    assert_eq!(seeds.len(), members.len());
}

#[test]
fn latin_hypercube_puts_one_member_in_each_stratum() {
    let dir = scratch("lhs");
    let n = 50;
    let members = plan(&mc_spec(&dir, "latin-hypercube", n));
    // The uniform parameter: member values fall one in each of the n equal strata of [-1, 1].
    let mut strata: Vec<usize> = members
        .iter()
        .map(|m| (((m.values[1] + 1.0) / 2.0) * n as f64) as usize)
        .collect();
    strata.sort();
    assert_eq!(strata, (0..n as usize).collect::<Vec<_>>());
}

#[test]
fn a_member_is_the_same_in_any_shard() {
    let dir = scratch("shard-plan");
    for method in ["monte-carlo", "latin-hypercube"] {
        let spec = mc_spec(&dir, method, 37);
        let all = plan(&spec);
        let mut joined = Vec::new();
        for index in 0..5 {
            joined.extend(plan_shard(&spec, Shard { index, count: 5 }));
        }
        assert_eq!(all, joined, "{method}");
    }
}
