//! Several Slocum files of one kind read as one time series, in time order.

use std::path::Path;

use super::decode::{DbdFile, Samples, Table, Updates};
use crate::error::{FormatError, Result};

/// Several Slocum files of one kind read as one time series, in time order (by the first
/// value of their time sensor).
#[derive(Debug, Clone)]
pub struct Mission {
    files: Vec<DbdFile>,
}

impl Mission {
    /// Opens every file and orders them by time. Files without any cycle time are kept (at the
    /// end) but contribute rows only to [`Mission::read`].
    pub fn open<P: AsRef<Path>>(paths: &[P], cache_dir: impl AsRef<Path>) -> Result<Mission> {
        let files = paths
            .iter()
            .map(|p| DbdFile::open(p, cache_dir.as_ref()))
            .collect::<Result<Vec<_>>>()?;
        Mission::from_files(files)
    }

    /// Orders already opened files by time. All must be flight-computer files or all science
    /// files.
    pub fn from_files(files: Vec<DbdFile>) -> Result<Mission> {
        if let Some(first) = files.first() {
            let science = first.header.kind.is_science();
            if let Some(other) = files.iter().find(|f| f.header.kind.is_science() != science) {
                return Err(FormatError::Inconsistent {
                    what: format!(
                        "{} ({:?}) and {} ({:?}) mix flight-computer and science files in one mission",
                        first.path.display(),
                        first.header.kind,
                        other.path.display(),
                        other.header.kind
                    ),
                });
            }
        }
        // each file's first time, read once
        let mut keyed: Vec<(f64, DbdFile)> = files
            .into_iter()
            .map(|f| (f.time_range().map_or(f64::INFINITY, |r| r.0), f))
            .collect();
        keyed.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(Mission {
            files: keyed.into_iter().map(|(_, f)| f).collect(),
        })
    }

    /// The files in time order.
    pub fn files(&self) -> &[DbdFile] {
        &self.files
    }

    /// Concatenates [`DbdFile::read`] over the files. A sensor missing from some files reads
    /// as NaN there; a sensor in none of them is an error.
    pub fn read(&self, names: &[&str]) -> Result<Table> {
        self.read_with(names, Updates::All)
    }

    /// As [`Mission::read`], with the choice of [`DbdFile::read_with`].
    pub fn read_with(&self, names: &[&str], updates: Updates) -> Result<Table> {
        self.check_names(names)?;
        let mut out = Table {
            names: names.iter().map(|s| s.to_string()).collect(),
            units: vec![String::new(); names.len()],
            columns: vec![Vec::new(); names.len()],
        };
        for f in &self.files {
            let present: Vec<&str> = names
                .iter()
                .copied()
                .filter(|n| f.sensor(n).is_some())
                .collect();
            let t = f.read_with(&present, updates)?;
            for (c, name) in names.iter().enumerate() {
                match t.column(name) {
                    Some(col) => {
                        out.columns[c].extend_from_slice(col);
                        if out.units[c].is_empty() {
                            out.units[c] =
                                f.sensor(name).map_or(String::new(), |x| x.units.clone());
                        }
                    }
                    None => out.columns[c].extend(std::iter::repeat_n(f64::NAN, f.cycle_count())),
                }
            }
        }
        Ok(out)
    }

    /// Concatenates [`DbdFile::read_samples`] over the files (files lacking a sensor add
    /// nothing to it).
    pub fn read_samples(&self, names: &[&str], updates: Updates) -> Result<Vec<Samples>> {
        self.check_names(names)?;
        let mut out: Vec<Samples> = names
            .iter()
            .map(|n| Samples {
                name: n.to_string(),
                units: String::new(),
                time_s: Vec::new(),
                values: Vec::new(),
            })
            .collect();
        for f in &self.files {
            let present: Vec<&str> = names
                .iter()
                .copied()
                .filter(|n| f.sensor(n).is_some())
                .collect();
            if f.sensor(f.header.kind.time_sensor()).is_none() {
                continue;
            }
            for s in f.read_samples(&present, updates)? {
                let c = names.iter().position(|n| *n == s.name).unwrap_or(0);
                if out[c].units.is_empty() {
                    out[c].units = s.units;
                }
                out[c].time_s.extend(s.time_s);
                out[c].values.extend(s.values);
            }
        }
        Ok(out)
    }

    fn check_names(&self, names: &[&str]) -> Result<()> {
        let Some(first) = self.files.first() else {
            return Err(FormatError::Inconsistent {
                what: "a mission with no files".into(),
            });
        };
        for name in names {
            if !self.files.iter().any(|f| f.sensor(name).is_some()) {
                return Err(FormatError::NoSuchVariable {
                    path: first.path.clone(),
                    kind: "sensor",
                    name: name.to_string(),
                    hint: format!(
                        " nor in the other {} files of the mission",
                        self.files.len() - 1
                    ),
                });
            }
        }
        Ok(())
    }
}
