//! Flight logs on the shore: the folder downloads go to, the names a browser may ask for,
//! and what the log viewer plots (read with `sepiida-log`).

use std::path::{Path, PathBuf};

use sepiida_log::{LogEnd, read_log};
use serde::Serialize;

use crate::station::round;

/// Largest log downloaded or read for a plot (bytes).
pub const MAX_LOG_BYTES: u64 = 512 << 20;
/// Points per plotted series.
pub const PLOT_POINTS: usize = 5000;

/// A log name as the vehicle lists it (`flight-3.mcap`): letters, digits, `-`, `_`, `.`,
/// not starting with a dot, at most 64 characters. Anything else (a path, `..`) is refused
/// before it reaches the file system or the vehicle.
pub fn valid_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= 64
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
}

/// The shore's log folder.
#[derive(Debug, Clone)]
pub struct LogStore {
    dir: PathBuf,
}

impl LogStore {
    /// Logs go to `dir` (created when the first download starts).
    pub fn new(dir: PathBuf) -> Self {
        Self { dir }
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Where log `name` is kept (the name must be [`valid_name`]).
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Bytes held of `name` (0 when none).
    pub fn held(&self, name: &str) -> u64 {
        std::fs::metadata(self.path(name)).map_or(0, |m| m.len())
    }
}

/// What the log viewer plots.
#[derive(Debug, Clone, Serialize)]
pub struct LogPlot {
    /// The file's name.
    pub name: String,
    /// `complete`, `truncated …`, `damaged: …`.
    pub state: String,
    /// Flight-software time (s).
    pub t_s: Vec<f64>,
    /// Depth estimate (m).
    pub depth_m: Vec<f64>,
    /// Pitch estimate (deg).
    pub pitch_deg: Vec<f64>,
    /// Pitch reference (deg).
    pub pitch_ref_deg: Vec<Option<f64>>,
    /// Movable mass, measured or else commanded (cm).
    pub mass_cm: Vec<f64>,
    /// Bladder, reported or else commanded (cm³).
    pub bladder_cm3: Vec<f64>,
    /// Mode per point.
    pub mode: Vec<String>,
    /// Events: (time s, kind, text).
    pub events: Vec<(f64, String, String)>,
    /// Cycle records in the log.
    pub cycles: usize,
}

/// Why a log could not be plotted.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The file is not there or unreadable.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        source: std::io::Error,
    },
    /// Too big to read into memory for a plot.
    #[error("{path} is {size} bytes; the viewer reads at most {MAX_LOG_BYTES}")]
    TooBig {
        /// The file.
        path: String,
        /// Its size.
        size: u64,
    },
    /// Not a flight log.
    #[error("{path} is not readable as a flight log: {reason}")]
    NotALog {
        /// The file.
        path: String,
        /// The reader's reason.
        reason: String,
    },
}

fn num(v: &serde_json::Value, path: &[&str]) -> Option<f64> {
    path.iter().try_fold(v, |v, k| v.get(k))?.as_f64()
}

/// Read `path` and pick the viewer's series out of its `cycle` and `event` channels.
pub fn plot(path: &Path, name: &str) -> Result<LogPlot, PlotError> {
    let shown = path.display().to_string();
    let size = std::fs::metadata(path)
        .map_err(|source| PlotError::Io {
            path: shown.clone(),
            source,
        })?
        .len();
    if size > MAX_LOG_BYTES {
        return Err(PlotError::TooBig { path: shown, size });
    }
    let bytes = std::fs::read(path).map_err(|source| PlotError::Io {
        path: shown.clone(),
        source,
    })?;
    let log = read_log(&bytes).map_err(|e| PlotError::NotALog {
        path: shown.clone(),
        reason: e.to_string(),
    })?;
    let state = match &log.end {
        LogEnd::Complete => "complete".to_string(),
        LogEnd::Truncated => {
            "truncated (still being written when downloaded, or the writer stopped)".into()
        }
        LogEnd::Damaged(why) => format!("damaged: {why}"),
    };
    let cycles: Vec<&serde_json::Value> = log.topic("cycle").map(|m| &m.value).collect();
    let stride = cycles.len().div_ceil(PLOT_POINTS).max(1);
    let mut p = LogPlot {
        name: name.to_string(),
        state,
        t_s: Vec::new(),
        depth_m: Vec::new(),
        pitch_deg: Vec::new(),
        pitch_ref_deg: Vec::new(),
        mass_cm: Vec::new(),
        bladder_cm3: Vec::new(),
        mode: Vec::new(),
        events: Vec::new(),
        cycles: cycles.len(),
    };
    let last = cycles.len().saturating_sub(1);
    for (i, c) in cycles.iter().enumerate() {
        if i % stride != 0 && i != last {
            continue;
        }
        let Some(t) = num(c, &["t_s"]) else { continue };
        p.t_s.push(round(t, 3));
        p.depth_m
            .push(round(num(c, &["depth", "depth_m"]).unwrap_or(f64::NAN), 3));
        p.pitch_deg.push(round(
            num(c, &["pitch", "pitch_rad"])
                .unwrap_or(f64::NAN)
                .to_degrees(),
            2,
        ));
        p.pitch_ref_deg
            .push(num(c, &["reference", "pitch_rad"]).map(|r| round(r.to_degrees(), 2)));
        let mass = num(c, &["mass_position_m"]).or_else(|| num(c, &["mass_command_m"]));
        p.mass_cm.push(round(mass.unwrap_or(f64::NAN) * 100.0, 3));
        let blad = num(c, &["bladder_volume_m3"]).or_else(|| num(c, &["bladder_command_m3"]));
        p.bladder_cm3.push(round(blad.unwrap_or(f64::NAN) * 1e6, 2));
        p.mode
            .push(c.get("mode").and_then(|m| m.as_str()).unwrap_or("").into());
    }
    for e in log.topic("event").take(1000) {
        let v = &e.value;
        let kind = v
            .get("kind")
            .and_then(|k| k.as_str())
            .unwrap_or("")
            .to_string();
        let text = match v.get("reason").and_then(|r| r.as_str()) {
            Some(r) => r.to_string(),
            None => v.get("event").map_or(String::new(), |e| e.to_string()),
        };
        // NaN is not JSON: a missing time reads as 0.
        let t = num(v, &["t_s"]).unwrap_or(0.0);
        p.events.push((t, kind, text.chars().take(200).collect()));
    }
    // serde_json writes NaN as null, which the plots draw as gaps.
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_plain_names_pass() {
        for ok in ["flight-1.mcap", "flight_22.mcap", "a"] {
            assert!(valid_name(ok), "{ok}");
        }
        for bad in [
            "",
            ".",
            "..",
            "../x",
            "/etc/passwd",
            "a/b",
            "a\\b",
            ".hidden",
            "x y",
            "é.mcap",
            &"a".repeat(65),
        ] {
            assert!(!valid_name(bad), "{bad:?}");
        }
    }
}
