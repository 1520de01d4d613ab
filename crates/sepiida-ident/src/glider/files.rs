//! Reading the dives: Slocum flight/science pairs and Seaglider basestation files, into the
//! identification's [`FlightSeries`], with what the basestation stored about its own model.
//!
//! The one module of the crate that reads files (through `sepiida-formats`); the models and
//! the fit take numbers only. `sepiida ident glider` and `sepiida.ident_glider` both read
//! their files here.

use std::path::{Path, PathBuf};

use sepiida_formats::seaglider::{BasestationFlightModel, SeagliderDive};
use sepiida_formats::slocum::FileKind;
use sepiida_formats::{FlightRecord, FormatError};
use thiserror::Error;

use super::FlightSeries;
use super::workflow::{BasestationValues, Glider};
use crate::error::causes;

/// Files that cannot be read as glider dives; the message names the file.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{message}")]
pub struct LoadError {
    /// What is wrong, with the file's name (and its causes, joined by ": ").
    pub message: String,
    /// Whether a file is missing or the system could not read it (rather than its contents
    /// being wrong).
    pub unreadable: bool,
}

impl LoadError {
    fn invalid(message: String) -> Self {
        Self {
            message,
            unreadable: false,
        }
    }

    fn missing(message: String) -> Self {
        Self {
            message,
            unreadable: true,
        }
    }

    /// `context: error: its source: …`, as a chain of causes reads in one line.
    fn reading(context: String, e: &FormatError) -> Self {
        Self {
            message: format!("{context}: {}", causes(e)),
            unreadable: matches!(e, FormatError::Io { .. }),
        }
    }
}

macro_rules! bail {
    ($($arg:tt)*) => {
        return Err(LoadError::invalid(format!($($arg)*)))
    };
}

/// Which kind of glider the files come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// Slocum `.dbd/.ebd` (and the other Slocum kinds).
    Slocum,
    /// Seaglider basestation `p*.nc`.
    Seaglider,
}

/// What the basestation stored in one Seaglider dive file: its flight-model values, the
/// buoyancy-engine constants that turn them into a displaced volume, and its own modelled
/// vertical velocity.
#[derive(Debug, Clone)]
pub struct Basestation {
    /// The file.
    pub file: PathBuf,
    /// `sg_cal_*` values.
    pub model: BasestationFlightModel,
    /// The basestation's volume at ΔV = 0 (eng_vbdCC = 0), p = 0, T = temp_ref, m³:
    /// volmax + (C_VBD − VBD_MIN)·VBD_CNV − vbdbias (`log_*` values, in cc).
    pub volume0_m3: Option<f64>,
    /// `sg_cal_glider_length`, m (the length in its lift/drag law), when stored.
    pub length_m: Option<f64>,
    /// The basestation's hydrodynamic-model vertical velocity (`vert_speed`), m/s, at the
    /// series' samples (by time); NaN where it has none.
    pub vert_speed_m_s: Vec<f64>,
}

impl Basestation {
    /// The basestation's values as the fit takes them.
    pub fn values(&self) -> BasestationValues {
        let m = &self.model;
        BasestationValues {
            mass_kg: m.mass_kg,
            hd_a: m.hd_a,
            hd_b: m.hd_b,
            hd_c: m.hd_c,
            hd_s: m.hd_s,
            compress_per_pa: m.abs_compress_per_pa,
            expan_per_k: m.therm_expan_per_k,
            rho0_kg_m3: m.rho0_kg_m3,
            temperature_ref_c: m.temp_ref_c,
            volume0_m3: self.volume0_m3,
            length_m: self.length_m,
        }
    }
}

/// The dives read from a set of files.
#[derive(Debug)]
pub struct Loaded {
    /// Which glider.
    pub source: Source,
    /// One series per Slocum pair or Seaglider file, cut at long gaps.
    pub series: Vec<FlightSeries>,
    /// Per series: the index of the file (pair) it came from, into `labels`.
    pub origin: Vec<usize>,
    /// One label per file (pair), for tables.
    pub labels: Vec<String>,
    /// Samples dropped because a field was missing (NaN), per file (pair).
    pub dropped: Vec<usize>,
    /// Seaglider only: what the basestation stored, one entry per series (from its file).
    pub basestation: Vec<Basestation>,
}

impl Loaded {
    /// The glider, with the basestation's values of the first Seaglider file.
    pub fn glider(&self) -> Glider {
        match self.source {
            Source::Slocum => Glider::Slocum,
            Source::Seaglider => {
                Glider::Seaglider(self.basestation.first().map(Basestation::values))
            }
        }
    }
}

/// The partner extension of a Slocum file kind (flight ↔ science), in the same letter
/// case and compression as `ext`.
fn partner_extension(ext: &str) -> Option<String> {
    let lower = ext.to_ascii_lowercase();
    let partner = match lower.as_str() {
        "dbd" => "ebd",
        "ebd" => "dbd",
        "sbd" => "tbd",
        "tbd" => "sbd",
        "mbd" => "nbd",
        "nbd" => "mbd",
        "dcd" => "ecd",
        "ecd" => "dcd",
        "scd" => "tcd",
        "tcd" => "scd",
        "mcd" => "ncd",
        "ncd" => "mcd",
        _ => return None,
    };
    Some(if ext.chars().all(|c| c.is_ascii_uppercase()) {
        partner.to_ascii_uppercase()
    } else {
        partner.to_string()
    })
}

fn extension(p: &Path) -> String {
    p.extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Reads every file: Slocum files are paired by stem (give either one of a pair, or both;
/// the missing partner is looked for beside it), Seaglider files one by one. `cache` is the
/// Slocum `.cac` folder (default: `cac/` beside the first file, else the file's folder).
pub fn load(files: &[PathBuf], cache: Option<&Path>, max_gap_s: f64) -> Result<Loaded, LoadError> {
    match source_of(files)? {
        Source::Seaglider => load_seaglider(files, max_gap_s),
        Source::Slocum => load_slocum(files, cache, max_gap_s),
    }
}

/// Which glider the files come from, by their extensions (all must agree).
pub fn source_of(files: &[PathBuf]) -> Result<Source, LoadError> {
    if files.is_empty() {
        bail!("no input file: give Slocum .dbd/.ebd files or Seaglider p*.nc files");
    }
    let mut found: Option<Source> = None;
    for f in files {
        let ext = extension(f);
        let this = if ext.eq_ignore_ascii_case("nc") {
            Source::Seaglider
        } else if FileKind::from_extension(&ext).is_some() {
            Source::Slocum
        } else {
            bail!(
                "{}: not a glider file this command reads (Slocum .dbd/.ebd/.sbd/.tbd/.mbd/.nbd or their compressed .dcd/.ecd/…, Seaglider .nc)",
                f.display()
            );
        };
        if found.is_some_and(|s| s != this) {
            bail!("Slocum and Seaglider files given together: fit one glider at a time");
        }
        found = Some(this);
    }
    Ok(found.expect("at least one file"))
}

/// Converts a record to a series: drops incomplete samples, cuts at gaps.
fn to_series(
    record: &FlightRecord,
    name: &str,
    max_gap_s: f64,
) -> Result<(Vec<FlightSeries>, usize), LoadError> {
    let full = FlightSeries {
        name: name.to_string(),
        time_s: record.time_s.clone(),
        pressure_pa: record.pressure_pa.clone(),
        pitch_rad: record.pitch_rad.clone(),
        buoyancy_change_m3: record.buoyancy_change_m3.clone(),
        temperature_c: record.temperature_c.clone(),
        density_kg_m3: record.density_kg_m3.clone(),
    };
    full.usable_pieces(max_gap_s)
        .map_err(|e| LoadError::invalid(e.to_string()))
}

fn load_slocum(
    files: &[PathBuf],
    cache: Option<&Path>,
    max_gap_s: f64,
) -> Result<Loaded, LoadError> {
    // Pairs by stem, in the order first named.
    let mut pairs: Vec<(PathBuf, PathBuf)> = Vec::new();
    for f in files {
        let ext = extension(f);
        let kind = FileKind::from_extension(&ext).expect("checked by the caller");
        let Some(partner_ext) = partner_extension(&ext) else {
            bail!(
                "{}: a .{ext} file has no science/flight partner kind",
                f.display()
            );
        };
        let partner = f.with_extension(&partner_ext);
        let (flight, science) = if kind.is_science() {
            (partner, f.clone())
        } else {
            (f.clone(), partner)
        };
        if pairs.iter().any(|(a, b)| *a == flight && *b == science) {
            continue;
        }
        for (p, what) in [(&flight, "flight-computer"), (&science, "science-computer")] {
            if !p.exists() {
                return Err(LoadError::missing(format!(
                    "{}: the {what} file of this pair is missing (a Slocum fit needs the flight file for pitch and buoyancy and the science file for the CTD, with the same name)",
                    p.display()
                )));
            }
        }
        pairs.push((flight, science));
    }
    let cache_dir = match cache {
        Some(c) => c.to_path_buf(),
        None => {
            let dir = pairs[0]
                .0
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_default();
            let cac = dir.join("cac");
            if cac.is_dir() { cac } else { dir }
        }
    };
    let mut loaded = Loaded {
        source: Source::Slocum,
        series: Vec::new(),
        origin: Vec::new(),
        labels: Vec::new(),
        dropped: Vec::new(),
        basestation: Vec::new(),
    };
    for (k, (flight, science)) in pairs.iter().enumerate() {
        let record = FlightRecord::from_slocum_files(
            std::slice::from_ref(flight),
            std::slice::from_ref(science),
            &cache_dir,
        )
        .map_err(|e| {
            LoadError::reading(
                format!(
                    "reading {} + {} (sensor-list caches from {})",
                    flight.display(),
                    science.display(),
                    cache_dir.display()
                ),
                &e,
            )
        })?;
        let label = stem(flight);
        let (pieces, dropped) = to_series(&record, &label, max_gap_s)?;
        if pieces.is_empty() {
            bail!(
                "{} + {}: no usable samples (need time, pressure, pitch, buoyancy, temperature and density together in at least 3 CTD samples; {} of {} lack one)",
                flight.display(),
                science.display(),
                dropped,
                record.len()
            );
        }
        for s in pieces {
            loaded.series.push(s);
            loaded.origin.push(k);
        }
        loaded.labels.push(label);
        loaded.dropped.push(dropped);
    }
    Ok(loaded)
}

fn stem(p: &Path) -> String {
    p.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| p.display().to_string())
}

fn load_seaglider(files: &[PathBuf], max_gap_s: f64) -> Result<Loaded, LoadError> {
    let mut loaded = Loaded {
        source: Source::Seaglider,
        series: Vec::new(),
        origin: Vec::new(),
        labels: Vec::new(),
        dropped: Vec::new(),
        basestation: Vec::new(),
    };
    for (k, f) in files.iter().enumerate() {
        let reading = |e: FormatError| LoadError::reading(format!("reading {}", f.display()), &e);
        let dive = SeagliderDive::open(f).map_err(reading)?;
        let record = FlightRecord::from_seaglider(&dive).map_err(reading)?;
        let model = dive.flight_model().map_err(|e| {
            LoadError::reading(
                format!("{}: the basestation's flight-model values", f.display()),
                &e,
            )
        })?;
        let log = |n: &str| dive.scalar(n).ok();
        let volume0_m3 = match (log("log_C_VBD"), log("log_VBD_MIN"), log("log_VBD_CNV")) {
            (Some(c), Some(min), Some(cnv)) => {
                Some(model.volmax_m3 + (c - min) * cnv * 1e-6 - model.vbdbias_m3)
            }
            _ => None,
        };
        let label = stem(f);
        let (pieces, dropped) = to_series(&record, &label, max_gap_s)?;
        if pieces.is_empty() {
            bail!(
                "{}: no usable samples (need pressure, pitch, VBD, temperature and density together in at least 3 CTD samples)",
                f.display()
            );
        }
        // The basestation's own modelled vertical speed on the CTD axis, matched by time.
        let ctd_t = dive
            .variable("ctd_time")
            .map(|v| v.values)
            .unwrap_or_default();
        let vs = dive
            .variable("vert_speed")
            .map(|v| v.values)
            .unwrap_or_default();
        for s in pieces {
            let vert: Vec<f64> = s
                .time_s
                .iter()
                .map(|t| {
                    ctd_t
                        .iter()
                        .position(|c| c == t)
                        .and_then(|i| vs.get(i))
                        .map_or(f64::NAN, |v| v * 0.01)
                })
                .collect();
            loaded.basestation.push(Basestation {
                file: f.clone(),
                model,
                volume0_m3,
                length_m: log("sg_cal_glider_length"),
                vert_speed_m_s: vert,
            });
            loaded.series.push(s);
            loaded.origin.push(k);
        }
        loaded.labels.push(label);
        loaded.dropped.push(dropped);
    }
    Ok(loaded)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn partners_keep_case_and_compression() {
        assert_eq!(partner_extension("dbd").as_deref(), Some("ebd"));
        assert_eq!(partner_extension("EBD").as_deref(), Some("DBD"));
        assert_eq!(partner_extension("SBD").as_deref(), Some("TBD"));
        assert_eq!(partner_extension("ecd").as_deref(), Some("dcd"));
        assert_eq!(partner_extension("txt"), None);
    }
}
