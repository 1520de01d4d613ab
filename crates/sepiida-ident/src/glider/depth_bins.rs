//! The residual of a glider fit by depth: mean and RMS of (modelled − measured) vertical
//! velocity in 1 m bins, for the fitted samples and the held-out ones apart. A depth band
//! whose mean stands off zero is where the model misses (a pycnocline the density misses, a
//! compressibility error growing with depth), which one overall RMS hides.

use super::{GliderModel, Prediction};

/// Deepest bin kept (m): deeper samples are not a glider's, whatever a file says.
const MAX_DEPTH_M: usize = 12_000;

/// Mean and RMS of the residual over the samples of one bin (NaN for both when it has none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BinStats {
    /// Samples in the bin.
    pub n: usize,
    /// Mean residual, m/s (modelled − measured, positive up).
    pub mean_m_s: f64,
    /// RMS residual, m/s.
    pub rms_m_s: f64,
}

/// One 1 m depth bin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthBin {
    /// The bin's centre (m): bin k holds depths in [k, k + 1).
    pub depth_m: f64,
    /// Over the samples the fit used.
    pub fitted: BinStats,
    /// Over the held-out samples (none when nothing was held out).
    pub held_out: BinStats,
}

#[derive(Default, Clone, Copy)]
struct Sums {
    n: usize,
    sum: f64,
    sum_sq: f64,
}

impl Sums {
    fn add(&mut self, r: f64) {
        self.n += 1;
        self.sum += r;
        self.sum_sq += r * r;
    }

    fn stats(self) -> BinStats {
        if self.n == 0 {
            return BinStats {
                n: 0,
                mean_m_s: f64::NAN,
                rms_m_s: f64::NAN,
            };
        }
        let n = self.n as f64;
        BinStats {
            n: self.n,
            mean_m_s: self.sum / n,
            rms_m_s: (self.sum_sq / n).sqrt(),
        }
    }
}

/// The residuals of `predictions` (one per series of `model`) by depth, from the surface to
/// the deepest sample. `fitted[s][i]` marks the samples the fit used; `held_out`, when
/// something was held out, the samples it was scored on. Samples above the surface or with
/// no depth are left out. At least one bin is returned (empty when no sample counts).
pub fn depth_bins(
    model: &GliderModel,
    predictions: &[Prediction],
    fitted: &[Vec<bool>],
    held_out: Option<&[Vec<bool>]>,
) -> Vec<DepthBin> {
    let mut sums: Vec<[Sums; 2]> = Vec::new();
    for (s, prediction) in predictions.iter().enumerate().take(model.series_count()) {
        let depth = model.depth_m(s);
        let measured = model.measured_w(s);
        for (i, d) in depth.iter().enumerate() {
            if !d.is_finite() || *d < 0.0 {
                continue;
            }
            let bin = d.floor() as usize;
            if bin >= MAX_DEPTH_M {
                continue;
            }
            let (Some(w), Some(m)) = (prediction.w_m_s.get(i), measured.get(i)) else {
                continue;
            };
            if sums.len() <= bin {
                sums.resize(bin + 1, [Sums::default(); 2]);
            }
            let residual = w - m;
            if fitted.get(s).and_then(|f| f.get(i)).copied() == Some(true) {
                sums[bin][0].add(residual);
            }
            if held_out
                .and_then(|h| h.get(s))
                .and_then(|h| h.get(i))
                .copied()
                == Some(true)
            {
                sums[bin][1].add(residual);
            }
        }
    }
    if sums.is_empty() {
        sums.push([Sums::default(); 2]);
    }
    sums.iter()
        .enumerate()
        .map(|(k, [f, h])| DepthBin {
            depth_m: k as f64 + 0.5,
            fitted: f.stats(),
            held_out: h.stats(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_give_the_mean_and_rms_and_nan_when_empty() {
        let mut s = Sums::default();
        for r in [0.01, -0.03, 0.02] {
            s.add(r);
        }
        let st = s.stats();
        assert_eq!(st.n, 3);
        assert!(st.mean_m_s.abs() < 1e-15);
        let rms = ((0.0001 + 0.0009 + 0.0004) / 3.0f64).sqrt();
        assert!((st.rms_m_s - rms).abs() < 1e-15);
        let empty = Sums::default().stats();
        assert!(empty.mean_m_s.is_nan() && empty.rms_m_s.is_nan() && empty.n == 0);
    }
}
