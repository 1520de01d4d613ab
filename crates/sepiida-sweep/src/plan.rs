//! The plan: which parameter values each member runs with, and its seed. A member's values
//! and seed are a function of (spec, member index) alone, never of thread count, order or
//! shard, so any slice of a sweep can be run anywhere and give the same rows.

use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::spec::{Distribution, Method, Spec};

/// One member of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Member {
    /// Index in the sweep, 0-based.
    pub index: u64,
    /// Its own seed (the SITL sensor noise), from the sweep seed and the index.
    pub seed: u64,
    /// The value of each varied parameter, in the spec's order.
    pub values: Vec<f64>,
}

/// A deterministic slice of a sweep: shard `index` of `count`, 0-based, members
/// `[index·M/count, (index+1)·M/count)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// Which slice, 0 ≤ index < count.
    pub index: u64,
    /// How many slices.
    pub count: u64,
}

impl Shard {
    /// The whole sweep.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// The member indices of this shard of a sweep of `members`.
    pub fn range(&self, members: u64) -> std::ops::Range<u64> {
        let at = |i: u64| (i as u128 * members as u128 / self.count as u128) as u64;
        at(self.index)..at(self.index + 1)
    }
}

impl std::str::FromStr for Shard {
    type Err = sepiida_model::validate::Invalid;
    /// `i/N`, e.g. `3/8`, with 0 ≤ i < N.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let shape = || {
            sepiida_model::validate::Invalid::new(
                "shard",
                sepiida_model::validate::quoted(s),
                "i/N with 0 ≤ i < N",
            )
            .because("e.g. 0/4")
        };
        let (i, n) = s.split_once('/').ok_or_else(shape)?;
        let (index, count): (u64, u64) = (
            i.trim().parse().map_err(|_| shape())?,
            n.trim().parse().map_err(|_| shape())?,
        );
        if count == 0 || index >= count {
            return Err(shape());
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The random stream of member `index`: ChaCha8 keyed by the sweep seed, stream `index`
/// (ChaCha's 2⁶⁴ independent streams: no two members share draws).
fn member_rng(seed: u64, index: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index);
    rng
}

/// The members of `shard` of the sweep, in index order.
pub fn plan_shard(spec: &Spec, shard: Shard) -> Vec<Member> {
    let range = shard.range(spec.members);
    // Latin hypercube strata: one permutation per parameter, drawn from the sweep seed on
    // streams counted down from the top, far from any member's stream.
    let strata: Vec<Vec<u64>> = match spec.method {
        Method::LatinHypercube => (0..spec.parameters.len() as u64)
            .map(|d| {
                let mut rng = member_rng(spec.seed, u64::MAX - d);
                let mut perm: Vec<u64> = (0..spec.members).collect();
                rand::seq::SliceRandom::shuffle(perm.as_mut_slice(), &mut rng);
                perm
            })
            .collect(),
        _ => Vec::new(),
    };
    range
        .map(|index| {
            let mut rng = member_rng(spec.seed, index);
            let seed = rng.next_u64();
            let values = match spec.method {
                Method::Grid => grid_point(spec, index),
                Method::MonteCarlo => spec
                    .parameters
                    .iter()
                    .map(|p| quantile(p.distribution.expect("checked"), open_unit(&mut rng)))
                    .collect(),
                Method::LatinHypercube => spec
                    .parameters
                    .iter()
                    .enumerate()
                    .map(|(d, p)| {
                        let stratum = strata[d][index as usize] as f64;
                        let u = (stratum + open_unit(&mut rng)) / spec.members as f64;
                        quantile(p.distribution.expect("checked"), u)
                    })
                    .collect(),
            };
            let values = values
                .into_iter()
                .zip(&spec.parameters)
                .map(|(v, p)| if p.integer { v.round() } else { v })
                .collect();
            Member {
                index,
                seed,
                values,
            }
        })
        .collect()
}

/// Every member of the sweep.
pub fn plan(spec: &Spec) -> Vec<Member> {
    plan_shard(spec, Shard::ALL)
}

/// Grid point `index`: the first parameter varies slowest.
fn grid_point(spec: &Spec, mut index: u64) -> Vec<f64> {
    let mut values = vec![0.0; spec.parameters.len()];
    for (slot, p) in values.iter_mut().zip(&spec.parameters).rev() {
        let n = p.values.len() as u64;
        *slot = p.values[(index % n) as usize];
        index /= n;
    }
    values
}

/// A uniform draw in (0, 1), never 0 or 1 (the normal quantile is infinite there).
fn open_unit(rng: &mut ChaCha8Rng) -> f64 {
    // 53 random bits, offset by half a unit: (k + ½)/2⁵³.
    ((rng.random::<u64>() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

/// The value of `d` with cumulative probability `u`.
pub fn quantile(d: Distribution, u: f64) -> f64 {
    match d {
        Distribution::Uniform { min, max } => min + (max - min) * u,
        Distribution::Normal { mean, sd } => mean + sd * normal_quantile(u),
        Distribution::LogNormal { median, sigma } => median * (sigma * normal_quantile(u)).exp(),
    }
}

/// Φ⁻¹(p) of the standard normal, 0 < p < 1: P. J. Acklam's rational approximation,
/// relative error below 1.2e-9 (far below any sampling error of a sweep; tested against
/// tabulated values).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    const LOW: f64 = 0.02425;
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p <= 1.0 - LOW {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_quantile_matches_tabulated_values() {
        // Standard normal table values (to 1e-9 as printed in statistics tables).
        for (p, z) in [
            (0.5, 0.0),
            (0.975, 1.959_963_985),
            (0.841_344_746, 1.0),
            (0.001, -3.090_232_306),
            (1e-9, -5.997_807_015),
        ] {
            let got = normal_quantile(p);
            assert!((got - z).abs() < 2e-8, "Φ⁻¹({p}) = {got}, expected {z}");
        }
        // Symmetry.
        for p in [0.01, 0.2, 0.4] {
            assert!((normal_quantile(p) + normal_quantile(1.0 - p)).abs() < 1e-9);
        }
    }

    #[test]
    fn shards_tile_the_sweep() {
        for members in [0u64, 1, 7, 10, 1001] {
            for count in 1..=5 {
                let mut next = 0;
                for index in 0..count {
                    let r = Shard { index, count }.range(members);
                    assert_eq!(r.start, next);
                    next = r.end;
                }
                assert_eq!(next, members);
            }
        }
        assert!("4/4".parse::<Shard>().is_err());
        assert!("1/0".parse::<Shard>().is_err());
        assert_eq!("2/4".parse::<Shard>(), Ok(Shard { index: 2, count: 4 }));
    }
}
