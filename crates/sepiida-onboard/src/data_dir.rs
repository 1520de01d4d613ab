//! The vehicle's data folder (`--data-dir`, default `./fly-data`) and the storage thread
//! that writes into it.
//!
//! ```text
//! fly-data/
//!   logs/flight-<n>.mcap   one per start; n is one more than the highest there, never reused
//!   mission.toml           the last mission accepted over the link (loaded at start)
//!   params.toml            the parameters in force (loaded at start unless --params)
//!   signing-timestamp      with --key: the last signature timestamp, 10 µs ticks since 2015
//! ```
//!
//! Saving a file atomically costs an fsync, which on an SD card takes milliseconds to tens
//! of milliseconds, a whole control period. So the control loop never saves: it hands the
//! text to [`Storage`], whose thread writes the newest version of each file.

use std::fs;
use std::io::ErrorKind;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::thread::JoinHandle;

use anyhow::{Context, anyhow};

use crate::params_file;

/// The folder and the paths in it.
#[derive(Debug, Clone)]
pub struct DataDir {
    pub root: PathBuf,
}

impl DataDir {
    /// `root`, with its `logs/` folder created.
    pub fn open(root: &Path) -> anyhow::Result<Self> {
        let logs = root.join("logs");
        fs::create_dir_all(&logs)
            .with_context(|| format!("cannot create the data folder {}", logs.display()))?;
        Ok(Self {
            root: root.to_path_buf(),
        })
    }

    pub fn logs(&self) -> PathBuf {
        self.root.join("logs")
    }

    pub fn params(&self) -> PathBuf {
        self.root.join("params.toml")
    }

    pub fn mission(&self) -> PathBuf {
        self.root.join("mission.toml")
    }

    pub fn signing_timestamp(&self) -> PathBuf {
        self.root.join("signing-timestamp")
    }

    /// The log number after the highest `flight-<n>.mcap` in `logs/` (1 in an empty one).
    /// Numbers are never reused, even after a log is deleted below the highest, so that a
    /// name always means one flight.
    pub fn next_log_number(&self) -> anyhow::Result<u64> {
        let dir = self.logs();
        let mut highest = 0;
        for e in fs::read_dir(&dir).with_context(|| format!("cannot list {}", dir.display()))? {
            let e = e.with_context(|| format!("cannot list {}", dir.display()))?;
            if let Some(n) = e
                .file_name()
                .to_str()
                .and_then(|n| n.strip_prefix("flight-"))
                .and_then(|n| n.strip_suffix(".mcap"))
                .and_then(|n| n.parse::<u64>().ok())
            {
                highest = highest.max(n);
            }
        }
        Ok(highest + 1)
    }

    pub fn log_path(&self, n: u64) -> PathBuf {
        self.logs().join(format!("flight-{n}.mcap"))
    }

    /// The persisted signature timestamp, or None when there is none yet.
    pub fn load_signing_timestamp(&self) -> anyhow::Result<Option<u64>> {
        let path = self.signing_timestamp();
        let text = match fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
        };
        // Refused rather than guessed: starting the signature clock from a wrong value
        // could reuse timestamps, which is what replay protection rests on.
        text.trim().parse::<u64>().map(Some).map_err(|_| {
            anyhow!(
                "{}: `{}` is not a signature timestamp (a whole number of 10 µs ticks since \
                 2015); it is rewritten every 10 s, so a damaged one can be deleted: the clock \
                 then starts from the system time",
                path.display(),
                text.trim()
            )
        })
    }
}

/// A file the storage thread writes.
enum Save {
    Params(String),
    SigningTimestamp(u64),
}

/// The storage thread: saves the parameter file and the signature timestamp atomically,
/// off the control loop. The first error of each file is reported on stderr (the loop goes
/// on: a vehicle in the water keeps flying on the values it has) and counted.
pub struct Storage {
    tx: Option<Sender<Save>>,
    thread: Option<JoinHandle<StorageReport>>,
}

/// What the storage thread did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct StorageReport {
    pub params_saved: u64,
    pub timestamps_saved: u64,
    pub errors: Vec<String>,
}

impl Storage {
    pub fn start(dir: &DataDir) -> anyhow::Result<Self> {
        let (tx, rx) = channel();
        let (params, timestamp) = (dir.params(), dir.signing_timestamp());
        let thread = std::thread::Builder::new()
            .name("fly-storage".into())
            .spawn(move || store(&rx, &params, &timestamp))
            .context("cannot start the storage thread")?;
        Ok(Self {
            tx: Some(tx),
            thread: Some(thread),
        })
    }

    /// Save this parameter file text (the newest queued wins).
    pub fn save_params(&self, toml: String) {
        self.send(Save::Params(toml));
    }

    /// Save this signature timestamp.
    pub fn save_signing_timestamp(&self, ticks: u64) {
        self.send(Save::SigningTimestamp(ticks));
    }

    fn send(&self, s: Save) {
        if let Some(tx) = &self.tx {
            // A storage thread that died has reported why; the loop does not stop for it.
            let _ = tx.send(s);
        }
    }

    /// Write what is queued, stop the thread and say what it did.
    pub fn finish(mut self) -> StorageReport {
        self.tx = None;
        self.thread
            .take()
            .and_then(|t| t.join().ok())
            .unwrap_or_else(|| StorageReport {
                errors: vec!["the storage thread stopped unexpectedly".into()],
                ..StorageReport::default()
            })
    }
}

fn store(rx: &Receiver<Save>, params: &Path, timestamp: &Path) -> StorageReport {
    let mut report = StorageReport::default();
    let fail = |report: &mut StorageReport, e: anyhow::Error| {
        let text = format!("{e:#}");
        if !report.errors.contains(&text) {
            eprintln!("error: {text}");
            report.errors.push(text);
        }
    };
    while let Ok(first) = rx.recv() {
        // Only the newest of each kind is worth a write: skip what a later one replaces.
        let (mut p, mut t) = (None, None);
        for s in std::iter::once(first).chain(rx.try_iter()) {
            match s {
                Save::Params(text) => p = Some(text),
                Save::SigningTimestamp(ticks) => t = Some(ticks),
            }
        }
        if let Some(text) = p {
            match params_file::save_atomically(params, &text) {
                Ok(()) => report.params_saved += 1,
                Err(e) => fail(&mut report, e),
            }
        }
        if let Some(ticks) = t {
            match params_file::save_atomically(timestamp, &format!("{ticks}\n")) {
                Ok(()) => report.timestamps_saved += 1,
                Err(e) => fail(&mut report, e),
            }
        }
    }
    report
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("sepiida-fly-data-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn log_numbers_go_past_the_highest_and_ignore_other_files() {
        let root = scratch("numbers");
        let d = DataDir::open(&root).unwrap();
        assert_eq!(d.next_log_number().unwrap(), 1);
        for name in [
            "flight-1.mcap",
            "flight-7.mcap",
            "flight-x.mcap",
            "notes.txt",
        ] {
            fs::write(d.logs().join(name), b"").unwrap();
        }
        assert_eq!(d.next_log_number().unwrap(), 8);
        assert_eq!(d.log_path(8), root.join("logs/flight-8.mcap"));
        let _ = fs::remove_dir_all(&root);
    }

    #[test]
    fn storage_writes_the_newest_files_and_timestamps_load_back() {
        let root = scratch("storage");
        let d = DataDir::open(&root).unwrap();
        assert_eq!(d.load_signing_timestamp().unwrap(), None);
        let s = Storage::start(&d).unwrap();
        s.save_params("PIT_KP = 0.2\n".into());
        s.save_params("PIT_KP = 0.25\n".into());
        s.save_signing_timestamp(41);
        s.save_signing_timestamp(42);
        let r = s.finish();
        assert!(r.errors.is_empty(), "{r:?}");
        assert!(r.params_saved >= 1 && r.timestamps_saved >= 1, "{r:?}");
        assert_eq!(fs::read_to_string(d.params()).unwrap(), "PIT_KP = 0.25\n");
        assert_eq!(d.load_signing_timestamp().unwrap(), Some(42));

        fs::write(d.signing_timestamp(), "soon").unwrap();
        let e = format!("{:#}", d.load_signing_timestamp().unwrap_err());
        assert!(e.contains("signing-timestamp: `soon` is not"), "{e}");
        let _ = fs::remove_dir_all(&root);
    }
}
