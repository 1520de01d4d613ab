//! The input of a glider fit: one dive (or a mission) as plain SI time series.

use super::GliderError;

/// The time series a flight-model fit needs, one entry per sample (normally per CTD
/// sample), in SI units.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FlightSeries {
    /// Where the data came from, for reports and error messages.
    pub name: String,
    /// Time, s (strictly increasing).
    pub time_s: Vec<f64>,
    /// Sea (gauge) pressure, Pa.
    pub pressure_pa: Vec<f64>,
    /// Pitch, rad, positive nose up.
    pub pitch_rad: Vec<f64>,
    /// Buoyancy engine volume change ΔV, m³, positive = more displaced volume.
    pub buoyancy_change_m3: Vec<f64>,
    /// In-situ temperature, °C (used by the thermal expansion term).
    pub temperature_c: Vec<f64>,
    /// In-situ density, kg/m³.
    pub density_kg_m3: Vec<f64>,
}

impl FlightSeries {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    fn columns(&self) -> [(&'static str, &[f64]); 6] {
        [
            ("time_s", &self.time_s),
            ("pressure_pa", &self.pressure_pa),
            ("pitch_rad", &self.pitch_rad),
            ("buoyancy_change_m3", &self.buoyancy_change_m3),
            ("temperature_c", &self.temperature_c),
            ("density_kg_m3", &self.density_kg_m3),
        ]
    }

    /// Checks lengths, finiteness, increasing time and plausible ranges; the error names the
    /// series, the field, the sample and the allowed range.
    pub fn validate(&self) -> Result<(), GliderError> {
        let n = self.len();
        self.check_lengths()?;
        if n < 3 {
            return Err(GliderError::Series {
                series: self.name.clone(),
                why: format!("{n} samples: need at least 3"),
            });
        }
        let ranges: [(&str, &[f64], f64, f64); 5] = [
            ("pressure_pa", &self.pressure_pa, -1e5, 1.2e8),
            ("pitch_rad", &self.pitch_rad, -1.6, 1.6),
            ("buoyancy_change_m3", &self.buoyancy_change_m3, -0.01, 0.01),
            ("temperature_c", &self.temperature_c, -5.0, 45.0),
            ("density_kg_m3", &self.density_kg_m3, 900.0, 1100.0),
        ];
        for (field, col, lo, hi) in ranges {
            if let Some(i) = col.iter().position(|v| !(*v >= lo && *v <= hi)) {
                return Err(GliderError::Series {
                    series: self.name.clone(),
                    why: sepiida_model::validate::Invalid::new(
                        format!("{field}[{i}]"),
                        col[i],
                        format!("[{lo}, {hi}]"),
                    )
                    .to_string(),
                });
            }
        }
        if let Some(i) = (1..n).find(|&i| {
            self.time_s[i].partial_cmp(&self.time_s[i - 1]) != Some(std::cmp::Ordering::Greater)
        }) {
            return Err(GliderError::Series {
                series: self.name.clone(),
                why: format!(
                    "time_s must increase strictly: sample {i} ({}) follows {}",
                    self.time_s[i],
                    self.time_s[i - 1]
                ),
            });
        }
        Ok(())
    }

    /// Checks that every field has one value per time sample; the error names the series and
    /// the field.
    pub fn check_lengths(&self) -> Result<(), GliderError> {
        let n = self.len();
        for (field, col) in self.columns() {
            if col.len() != n {
                return Err(GliderError::Series {
                    series: self.name.clone(),
                    why: format!("{field} has {} samples, time_s has {n}", col.len()),
                });
            }
        }
        Ok(())
    }

    /// What a fit can use of a logged series: the samples with every field present (how many
    /// were dropped is returned beside), cut at gaps longer than `max_gap_s`, pieces of fewer
    /// than 3 samples left out. Fails only when the fields differ in length.
    pub fn usable_pieces(&self, max_gap_s: f64) -> Result<(Vec<FlightSeries>, usize), GliderError> {
        self.check_lengths()?;
        let (clean, dropped) = self.without_missing();
        let pieces = clean
            .split_at_gaps(max_gap_s)
            .into_iter()
            .filter(|s| s.len() >= 3)
            .collect();
        Ok((pieces, dropped))
    }

    /// The series without the samples where any field is NaN, and how many were dropped
    /// (the fields must have equal lengths: [`check_lengths`](Self::check_lengths)).
    pub fn without_missing(&self) -> (FlightSeries, usize) {
        let keep: Vec<bool> = (0..self.len())
            .map(|i| self.columns().iter().all(|(_, c)| c[i].is_finite()))
            .collect();
        let pick = |c: &[f64]| -> Vec<f64> {
            c.iter()
                .zip(&keep)
                .filter(|(_, k)| **k)
                .map(|(v, _)| *v)
                .collect()
        };
        let out = FlightSeries {
            name: self.name.clone(),
            time_s: pick(&self.time_s),
            pressure_pa: pick(&self.pressure_pa),
            pitch_rad: pick(&self.pitch_rad),
            buoyancy_change_m3: pick(&self.buoyancy_change_m3),
            temperature_c: pick(&self.temperature_c),
            density_kg_m3: pick(&self.density_kg_m3),
        };
        let dropped = self.len() - out.len();
        (out, dropped)
    }

    /// The series cut where consecutive samples are more than `max_gap_s` apart (a dynamic
    /// model restarts at each piece). Pieces keep the name, with `#k` appended when cut.
    pub fn split_at_gaps(&self, max_gap_s: f64) -> Vec<FlightSeries> {
        let n = self.len();
        let mut starts = vec![0];
        for i in 1..n {
            if self.time_s[i] - self.time_s[i - 1] > max_gap_s {
                starts.push(i);
            }
        }
        starts.push(n);
        let cut = starts.len() > 2;
        starts
            .windows(2)
            .enumerate()
            .map(|(k, w)| {
                let r = w[0]..w[1];
                FlightSeries {
                    name: if cut {
                        format!("{}#{}", self.name, k + 1)
                    } else {
                        self.name.clone()
                    },
                    time_s: self.time_s[r.clone()].to_vec(),
                    pressure_pa: self.pressure_pa[r.clone()].to_vec(),
                    pitch_rad: self.pitch_rad[r.clone()].to_vec(),
                    buoyancy_change_m3: self.buoyancy_change_m3[r.clone()].to_vec(),
                    temperature_c: self.temperature_c[r.clone()].to_vec(),
                    density_kg_m3: self.density_kg_m3[r].to_vec(),
                }
            })
            .collect()
    }
}

/// dx/dt by central differences (one-sided at the ends), on an uneven time grid.
pub fn central_derivative(t: &[f64], x: &[f64]) -> Vec<f64> {
    let n = t.len();
    (0..n)
        .map(|i| {
            let (a, b) = match i {
                0 => (0, 1.min(n - 1)),
                _ if i == n - 1 => (n - 2, n - 1),
                _ => (i - 1, i + 1),
            };
            (x[b] - x[a]) / (t[b] - t[a])
        })
        .collect()
}
