//! [`FlightRecord`]: what a flight-model fit needs from a dive, in plain SI time series, built
//! from a Slocum flight/science pair (or a mission of pairs) or from a Seaglider dive.
//!
//! # The Slocum sync convention
//! The flight computer (`.dbd`, time `m_present_time`) and the science computer (`.ebd`, time
//! `sci_m_present_time`) log on their own cycles; the CTD stamps each record with its own clock
//! (`sci_ctd41cp_timestamp`). One record per CTD sample:
//! - a CTD sample is a science cycle in which `sci_ctd41cp_timestamp` carries a new value
//!   greater than 1 (its first value is 0) and `sci_water_cond` is positive (it reads 0 in air);
//! - `m_*` sensors are interpolated linearly in `m_present_time` at the record's
//!   `sci_m_present_time` (both clocks are the glider's); outside the span of a sensor's
//!   samples the record gets NaN (latitude/longitude instead hold the nearest fix);
//! - the record's time is the CTD timestamp; records are sorted by it and repeated times are
//!   dropped;
//! - `sci_water_pressure` is in bar (1 bar = 1e5 Pa), sea (gauge) pressure;
//! - buoyancy: `m_ballast_pumped` (cc, shallow gliders) or, where absent, `m_de_oil_vol` (cc,
//!   deep gliders); both are positive when oil/water has been pushed out (the glider displaces
//!   more: buoyant) and negative when pumped in (heavy).
//!
//! # Seaglider
//! The basestation's per-dive file carries the CTD on its own time axis (`ctd_time`,
//! `ctd_pressure` dbar, `temperature`, `conductivity`, `salinity`) and the engineering data on
//! another (`time`, `eng_pitchAng` deg, `eng_vbdCC` cc: positive = buoyant). Engineering values
//! are interpolated linearly in time at each CTD sample (NaN outside their span). Practical
//! salinity is the basestation's `salinity` (corrected for the unpumped cell's thermal lag,
//! which PSS-78 on the stored `conductivity` and `temperature` cannot redo: that differs by
//! ~0.07 on the test dives); where the file has none it is computed from `conductivity`.
//! Density is computed here with the same TEOS-10 code as for a Slocum: the basestation's
//! `density` / `density_insitu` in the test files lack the pressure term (they differ from
//! the in-situ density by ~0.004 kg/m³ per dbar) and are not used.

use std::path::Path;

use crate::error::{FormatError, Result};
use crate::seaglider::SeagliderDive;
use crate::seawater;
use crate::slocum::{DbdFile, Mission, Samples, Updates, nmea_to_degrees};

/// One dive (or a mission) as plain SI time series of equal length, one entry per CTD sample.
///
/// Every field is a column; NaN marks a value that is not available at that sample.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FlightRecord {
    /// Where the data came from (file names), for reports.
    pub source: String,
    /// Time, s since 1970-01-01 UTC (strictly increasing).
    pub time_s: Vec<f64>,
    /// Sea (gauge) pressure, Pa.
    pub pressure_pa: Vec<f64>,
    /// Pitch angle, rad, positive nose up.
    pub pitch_rad: Vec<f64>,
    /// Buoyancy engine volume change, m³: positive = more displaced volume (buoyant), relative
    /// to the vehicle's own zero (Slocum: `m_ballast_pumped` or `m_de_oil_vol`; Seaglider:
    /// `eng_vbdCC`).
    pub buoyancy_change_m3: Vec<f64>,
    /// In-situ temperature, °C (ITS-90).
    pub temperature_c: Vec<f64>,
    /// Conductivity, S/m.
    pub conductivity_s_m: Vec<f64>,
    /// Practical salinity (PSS-78), from conductivity, temperature and pressure.
    pub practical_salinity: Vec<f64>,
    /// In-situ density, kg/m³ (TEOS-10, Absolute Salinity taken as Reference Salinity).
    pub density_kg_m3: Vec<f64>,
    /// Latitude, degrees north.
    pub lat_deg: Vec<f64>,
    /// Longitude, degrees east.
    pub lon_deg: Vec<f64>,
}

/// Linear interpolation of samples (sorted by time, finite) at `t`; NaN outside their span.
fn interp(ts: &[f64], vs: &[f64], t: f64) -> f64 {
    if ts.is_empty() || !t.is_finite() || t < ts[0] || t > ts[ts.len() - 1] {
        return f64::NAN;
    }
    let i = ts.partition_point(|&x| x <= t);
    if i == 0 {
        return vs[0];
    }
    if i >= ts.len() {
        return vs[ts.len() - 1];
    }
    let (t0, t1, v0, v1) = (ts[i - 1], ts[i], vs[i - 1], vs[i]);
    if t1 == t0 {
        return v1;
    }
    v0 + (v1 - v0) * (t - t0) / (t1 - t0)
}

/// As [`interp`], holding the first/last value outside the span.
fn interp_hold(ts: &[f64], vs: &[f64], t: f64) -> f64 {
    match ts {
        [] => f64::NAN,
        _ if !t.is_finite() => f64::NAN,
        _ if t <= ts[0] => vs[0],
        _ if t >= ts[ts.len() - 1] => vs[ts.len() - 1],
        _ => interp(ts, vs, t),
    }
}

/// Keeps finite (time, value) pairs whose value passes `keep`, sorted by time.
fn clean(t: &[f64], v: &[f64], keep: impl Fn(f64) -> bool) -> (Vec<f64>, Vec<f64>) {
    let mut pairs: Vec<(f64, f64)> = t
        .iter()
        .zip(v)
        .filter(|(t, v)| t.is_finite() && v.is_finite() && keep(**v))
        .map(|(t, v)| (*t, *v))
        .collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    pairs.into_iter().unzip()
}

fn has_sensor(m: &Mission, name: &str) -> bool {
    m.files().iter().any(|f| f.sensor(name).is_some())
}

fn source_of(m: &Mission) -> String {
    m.files()
        .iter()
        .map(|f| {
            f.path().file_name().map_or_else(
                || f.path().display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

impl FlightRecord {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// Checks that every column has the record's length and time is strictly increasing.
    pub fn validate(&self) -> Result<()> {
        let n = self.len();
        let columns: [(&str, &Vec<f64>); 10] = [
            ("pressure_pa", &self.pressure_pa),
            ("pitch_rad", &self.pitch_rad),
            ("buoyancy_change_m3", &self.buoyancy_change_m3),
            ("temperature_c", &self.temperature_c),
            ("conductivity_s_m", &self.conductivity_s_m),
            ("practical_salinity", &self.practical_salinity),
            ("density_kg_m3", &self.density_kg_m3),
            ("lat_deg", &self.lat_deg),
            ("lon_deg", &self.lon_deg),
            ("time_s", &self.time_s),
        ];
        for (name, c) in columns {
            if c.len() != n {
                return Err(FormatError::Inconsistent {
                    what: format!(
                        "{}: column {name} has {} values, time_s has {n}",
                        self.source,
                        c.len()
                    ),
                });
            }
        }
        if let Some(i) =
            (1..n).find(|&i| self.time_s[i] <= self.time_s[i - 1] || self.time_s[i].is_nan())
        {
            return Err(FormatError::Inconsistent {
                what: format!(
                    "{}: time_s not strictly increasing at sample {i} ({} after {})",
                    self.source,
                    self.time_s[i],
                    self.time_s[i - 1]
                ),
            });
        }
        Ok(())
    }

    /// Appends another record (e.g. the next dive); the result is re-sorted by time and
    /// repeated times are dropped.
    pub fn concat(records: &[FlightRecord]) -> FlightRecord {
        let mut rows: Vec<[f64; 10]> = Vec::new();
        for r in records {
            for i in 0..r.len() {
                rows.push([
                    r.time_s[i],
                    r.pressure_pa[i],
                    r.pitch_rad[i],
                    r.buoyancy_change_m3[i],
                    r.temperature_c[i],
                    r.conductivity_s_m[i],
                    r.practical_salinity[i],
                    r.density_kg_m3[i],
                    r.lat_deg[i],
                    r.lon_deg[i],
                ]);
            }
        }
        let source = records
            .iter()
            .map(|r| r.source.as_str())
            .collect::<Vec<_>>()
            .join("; ");
        Self::from_rows(source, rows)
    }

    fn from_rows(source: String, mut rows: Vec<[f64; 10]>) -> FlightRecord {
        rows.retain(|r| r[0].is_finite());
        rows.sort_by(|a, b| a[0].total_cmp(&b[0]));
        rows.dedup_by(|b, a| b[0] <= a[0]);
        let col = |k: usize| rows.iter().map(|r| r[k]).collect::<Vec<f64>>();
        FlightRecord {
            source,
            time_s: col(0),
            pressure_pa: col(1),
            pitch_rad: col(2),
            buoyancy_change_m3: col(3),
            temperature_c: col(4),
            conductivity_s_m: col(5),
            practical_salinity: col(6),
            density_kg_m3: col(7),
            lat_deg: col(8),
            lon_deg: col(9),
        }
    }

    /// Builds the record from Slocum flight-computer files (`.dbd`, `.sbd`, …) and
    /// science-computer files (`.ebd`, `.tbd`, …) of the same dives, with the sync convention
    /// of the module notes. `cache_dir` holds the `.cac` sensor-list caches.
    pub fn from_slocum_files<P: AsRef<Path>, Q: AsRef<Path>>(
        flight: &[P],
        science: &[Q],
        cache_dir: impl AsRef<Path>,
    ) -> Result<FlightRecord> {
        let cache_dir = cache_dir.as_ref();
        let open_all = |paths: &[&Path]| -> Result<Vec<DbdFile>> {
            paths.iter().map(|p| DbdFile::open(p, cache_dir)).collect()
        };
        let f: Vec<&Path> = flight.iter().map(AsRef::as_ref).collect();
        let s: Vec<&Path> = science.iter().map(AsRef::as_ref).collect();
        let flight = Mission::from_files(open_all(&f)?)?;
        let science = Mission::from_files(open_all(&s)?)?;
        Self::from_slocum(&flight, &science)
    }

    /// Builds the record from an opened flight mission and science mission (see
    /// [`FlightRecord::from_slocum_files`]).
    pub fn from_slocum(flight: &Mission, science: &Mission) -> Result<FlightRecord> {
        let source = format!("{} + {}", source_of(flight), source_of(science));
        let expect_kind = |m: &Mission, science: bool, what: &str| -> Result<()> {
            match m.files().first() {
                Some(f) if f.header().kind.is_science() == science => Ok(()),
                Some(f) => Err(FormatError::Inconsistent {
                    what: format!(
                        "{}: a {:?} file given as the {what} file",
                        f.path().display(),
                        f.header().kind
                    ),
                }),
                None => Err(FormatError::Inconsistent {
                    what: format!("no {what} files given"),
                }),
            }
        };
        expect_kind(flight, false, "flight-computer (.dbd/.sbd/.mbd)")?;
        expect_kind(science, true, "science (.ebd/.tbd/.nbd)")?;

        // Science: one row per cycle; the CTD timestamp counts only where newly transmitted.
        let ctd = science.read(&[
            "sci_m_present_time",
            "sci_water_pressure",
            "sci_water_temp",
            "sci_water_cond",
        ])?;
        let stamp = science.read_with(&["sci_ctd41cp_timestamp"], Updates::NewOnly)?;
        let (sci_t, p_bar, temp, cond) = (
            &ctd.columns[0],
            &ctd.columns[1],
            &ctd.columns[2],
            &ctd.columns[3],
        );
        let stamp = &stamp.columns[0];

        // Flight: updated samples of each m_* sensor, time m_present_time.
        let buoyancy_sensor = ["m_ballast_pumped", "m_de_oil_vol"]
            .into_iter()
            .find(|n| has_sensor(flight, n))
            .ok_or_else(|| FormatError::Inconsistent {
                what: format!(
                    "{source}: the flight files have neither m_ballast_pumped nor m_de_oil_vol"
                ),
            })?;
        let mut names = vec!["m_pitch", buoyancy_sensor];
        let gps = has_sensor(flight, "m_gps_lat") && has_sensor(flight, "m_gps_lon");
        if gps {
            names.extend(["m_gps_lat", "m_gps_lon"]);
        }
        let samples = flight.read_samples(&names, Updates::All)?;
        let series = |s: &Samples, keep: &dyn Fn(f64) -> bool| clean(&s.time_s, &s.values, keep);
        let (pitch_t, pitch_v) = series(&samples[0], &|_| true);
        let (buoy_t, buoy_v) = series(&samples[1], &|_| true);
        let (lat, lon) = if gps {
            let lat: Vec<f64> = samples[2]
                .values
                .iter()
                .map(|&v| nmea_to_degrees(v))
                .collect();
            let lon: Vec<f64> = samples[3]
                .values
                .iter()
                .map(|&v| nmea_to_degrees(v))
                .collect();
            (
                clean(&samples[2].time_s, &lat, |_| true),
                clean(&samples[3].time_s, &lon, |_| true),
            )
        } else {
            ((vec![], vec![]), (vec![], vec![]))
        };
        if pitch_t.is_empty() {
            return Err(FormatError::Inconsistent {
                what: format!("{source}: no m_pitch samples with a time"),
            });
        }

        let mut rows = Vec::new();
        for i in 0..ctd.len() {
            let (ts, c, t_sci) = (stamp[i], cond[i], sci_t[i]);
            if !(ts > 1.0
                && c > 0.0
                && t_sci.is_finite()
                && p_bar[i].is_finite()
                && temp[i].is_finite())
            {
                continue;
            }
            let p_dbar = p_bar[i] * 10.0;
            let sp = seawater::practical_salinity(c, temp[i], p_dbar);
            rows.push([
                ts,
                p_bar[i] * 1e5,
                interp(&pitch_t, &pitch_v, t_sci),
                interp(&buoy_t, &buoy_v, t_sci) * 1e-6,
                temp[i],
                c,
                sp,
                seawater::density(sp, temp[i], p_dbar),
                interp_hold(&lat.0, &lat.1, t_sci),
                interp_hold(&lon.0, &lon.1, t_sci),
            ]);
        }
        if rows.is_empty() {
            return Err(FormatError::Inconsistent {
                what: format!(
                    "{source}: no CTD sample (sci_ctd41cp_timestamp > 1 and sci_water_cond > 0) in the science files"
                ),
            });
        }
        Ok(Self::from_rows(source, rows))
    }
}

impl FlightRecord {
    /// Builds the record from a Seaglider basestation dive file (see the module notes).
    pub fn from_seaglider(dive: &SeagliderDive) -> Result<FlightRecord> {
        let v = |n: &str| dive.variable(n).map(|v| v.values);
        let ctd_t = v("ctd_time")?;
        let p_dbar = v("ctd_pressure")?;
        let temp = v("temperature")?;
        let cond = v("conductivity")?;
        let eng_t = v("time")?;
        let pitch_deg = v("eng_pitchAng")?;
        let vbd_cc = v("eng_vbdCC")?;
        let (lat, lon) = (v("latitude").ok(), v("longitude").ok());
        let salinity = v("salinity").ok().filter(|s| s.len() == ctd_t.len());
        let n = ctd_t.len();
        for (name, len) in [
            ("ctd_pressure", p_dbar.len()),
            ("temperature", temp.len()),
            ("conductivity", cond.len()),
        ] {
            if len != n {
                return Err(FormatError::Inconsistent {
                    what: format!(
                        "{}: {name} has {len} values, ctd_time {n}",
                        dive.path().display()
                    ),
                });
            }
        }
        if pitch_deg.len() != eng_t.len() || vbd_cc.len() != eng_t.len() {
            return Err(FormatError::Inconsistent {
                what: format!(
                    "{}: eng_pitchAng ({}) / eng_vbdCC ({}) not on the `time` axis ({})",
                    dive.path().display(),
                    pitch_deg.len(),
                    vbd_cc.len(),
                    eng_t.len()
                ),
            });
        }
        let (pt, pv) = clean(&eng_t, &pitch_deg, |_| true);
        let (bt, bv) = clean(&eng_t, &vbd_cc, |_| true);
        let on_ctd = |x: &Option<Vec<f64>>, i: usize| {
            x.as_ref()
                .and_then(|x| x.get(i))
                .copied()
                .unwrap_or(f64::NAN)
        };
        let mut rows = Vec::with_capacity(n);
        for i in 0..n {
            let t = ctd_t[i];
            let sp = match &salinity {
                Some(s) => s[i],
                None => seawater::practical_salinity(cond[i], temp[i], p_dbar[i]),
            };
            rows.push([
                t,
                p_dbar[i] * 1e4,
                interp(&pt, &pv, t).to_radians(),
                interp(&bt, &bv, t) * 1e-6,
                temp[i],
                cond[i],
                sp,
                seawater::density(sp, temp[i], p_dbar[i]),
                on_ctd(&lat, i),
                on_ctd(&lon, i),
            ]);
        }
        let source = dive.path().file_name().map_or_else(
            || dive.path().display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        Ok(Self::from_rows(source, rows))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_inside_and_outside() {
        let t = [0.0, 1.0, 3.0];
        let v = [0.0, 10.0, 30.0];
        assert_eq!(interp(&t, &v, 2.0), 20.0);
        assert_eq!(interp(&t, &v, 3.0), 30.0);
        assert_eq!(interp(&t, &v, 0.0), 0.0);
        assert!(interp(&t, &v, -0.1).is_nan());
        assert!(interp(&t, &v, 3.1).is_nan());
        assert_eq!(interp_hold(&t, &v, 5.0), 30.0);
        assert_eq!(interp_hold(&t, &v, -5.0), 0.0);
        assert!(interp(&[], &[], 1.0).is_nan());
    }

    #[test]
    fn concat_sorts_and_drops_repeated_times() {
        let rec = |t: &[f64]| FlightRecord {
            source: "x".into(),
            time_s: t.to_vec(),
            pressure_pa: t.to_vec(),
            pitch_rad: t.to_vec(),
            buoyancy_change_m3: t.to_vec(),
            temperature_c: t.to_vec(),
            conductivity_s_m: t.to_vec(),
            practical_salinity: t.to_vec(),
            density_kg_m3: t.to_vec(),
            lat_deg: t.to_vec(),
            lon_deg: t.to_vec(),
        };
        let r = FlightRecord::concat(&[rec(&[3.0, 4.0]), rec(&[1.0, 2.0, 3.0])]);
        assert_eq!(r.time_s, vec![1.0, 2.0, 3.0, 4.0]);
        assert_eq!(r.pressure_pa, vec![1.0, 2.0, 3.0, 4.0]);
        r.validate().unwrap();
        let mut bad = r.clone();
        bad.pitch_rad.pop();
        assert!(bad.validate().is_err());
    }
}
