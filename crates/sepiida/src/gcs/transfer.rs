//! Files over MAVLink FTP: the mission (`/mission.toml`) and the flight logs (`/logs/`).

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow};
use sepiida_fsw::Mission;
use sepiida_fsw::params::Registry;
use sepiida_link::ftp::{FtpError, LOG_DIR, MISSION_PATH, crc32};
use sepiida_link::{FtpCrc, FtpDownload, FtpList, FtpUpload, GcsError};
use sepiida_log::{LogEnd, read_log};

use super::Fail;
use super::session::{Endpoints, Session};
use crate::inputs::load_vehicle;

pub fn mission_upload(
    ep: &Endpoints,
    file: &Path,
    vehicle_file: Option<&Path>,
    local_check: bool,
) -> Result<(), Fail> {
    let what = format!("mission file {}", file.display());
    let text = fs::read_to_string(file)
        .context("cannot read the file")
        .with_context(|| what.clone())
        .map_err(Fail::bad_input)?;
    if local_check {
        // Catch a typo before it goes over a slow link. The parameters are the defaults:
        // the vehicle checks again against the ones in force there, and has the last word.
        let (vehicle, origin) =
            load_vehicle(vehicle_file).map_err(|f| Fail::bad_input(anyhow!("{:#}", f)))?;
        Mission::from_toml_str(&text, &vehicle, Registry::default().values())
            .with_context(|| {
                format!(
                    "{what} (checked here against {origin} and the default parameters; \
                     --no-local-check leaves it to the vehicle)"
                )
            })
            .map_err(Fail::bad_input)?;
    }
    let mut s = Session::open(ep)?;
    let mut upload = FtpUpload::new(s.target(), MISSION_PATH, text.into_bytes(), s.retry);
    let result = s.run(&mut upload);
    let texts = s.take_texts();
    match result {
        Ok(()) => {
            // The vehicle names what it loaded ("mission X loaded (N steps)").
            match texts
                .iter()
                .find(|t| sepiida_link::mapping::is_mission_loaded_text(&t.text))
            {
                Some(t) => println!("uploaded {}: {}", file.display(), t.text),
                None => println!("uploaded {} to {MISSION_PATH}", file.display()),
            }
            Ok(())
        }
        Err(e) => Err(Fail::link(e).context(format!("{what} on {}", s.vehicle))),
    }
}

pub fn mission_download(ep: &Endpoints, out: Option<&Path>) -> Result<(), Fail> {
    let mut s = Session::open(ep)?;
    let bytes = s
        .run(&mut FtpDownload::new(s.target(), MISSION_PATH, s.retry))
        .map_err(|e| match e {
            GcsError::FtpRefused {
                code: FtpError::FileNotFound,
                ..
            } => Fail::bad_input(anyhow!("the vehicle has no mission loaded ({e})")),
            e => Fail::link(e),
        })?;
    match out {
        Some(path) => {
            fs::write(path, &bytes)
                .with_context(|| format!("cannot write {}", path.display()))
                .map_err(Fail::other)?;
            println!("wrote {} ({} bytes)", path.display(), bytes.len());
        }
        None => print!("{}", String::from_utf8_lossy(&bytes)),
    }
    Ok(())
}

pub fn log_list(ep: &Endpoints) -> Result<(), Fail> {
    let mut s = Session::open(ep)?;
    let mut entries = s
        .run(&mut FtpList::new(s.target(), LOG_DIR, s.retry))
        .map_err(Fail::link)?;
    entries.retain(|e| !e.is_dir);
    entries.sort_by(|a, b| a.name.cmp(&b.name));
    for e in &entries {
        println!("{:<32} {:>12} bytes", e.name, e.size);
    }
    println!("{}", log_count(entries.len()));
    Ok(())
}

/// The count under `log list`: the logs are on the vehicle, not in a folder of this machine
/// (the FTP path would read like one).
fn log_count(n: usize) -> String {
    format!("{n} {} on the vehicle", if n == 1 { "log" } else { "logs" })
}

pub fn log_download(ep: &Endpoints, name: &str, out: Option<&Path>) -> Result<(), Fail> {
    // A bare name: the vehicle's paths are /logs/<name>, and a default --out must not be
    // able to point outside the current folder.
    if name.is_empty() || name.contains(['/', '\\']) || name == "." || name == ".." {
        return Err(Fail::bad_input(anyhow!(
            "log name `{name}`: a name as `log list` shows it, e.g. flight-1.mcap"
        )));
    }
    let out: PathBuf = out.map_or_else(|| PathBuf::from(name), Path::to_path_buf);
    let have = match fs::read(&out) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
        Err(e) => {
            return Err(Fail::other(
                anyhow::Error::new(e).context(format!("cannot read {}", out.display())),
            ));
        }
    };
    let path = format!("{LOG_DIR}/{name}");
    let mut s = Session::open(ep)?;

    // Resume only from a local file the vehicle vouches for: the CRC-32 of its whole length
    // against the vehicle's CRC of the same prefix of the log. Anything else (another
    // flight's log, a copy with a byte changed anywhere, a file longer than the log) is
    // downloaded whole rather than patched into something that reads as a log.
    let mut keep = 0usize;
    if !have.is_empty() {
        let remote = s
            .run(&mut FtpCrc::new(
                s.target(),
                &path,
                have.len() as u64,
                s.retry,
            ))
            .map_err(|e| match e {
                GcsError::FtpRefused {
                    code: FtpError::FileNotFound,
                    ..
                } => Fail::bad_input(anyhow!(
                    "no log {name} on the vehicle ({e}); `gcs log list` shows them"
                )),
                e => Fail::link(e).context(format!("checking {} against {path}", out.display())),
            })?;
        match remote {
            Some(crc) if crc == crc32(0, &have) => keep = have.len(),
            Some(_) => println!(
                "{} is not the start of {path} (CRC-32 differs): downloading it whole",
                out.display()
            ),
            None => println!(
                "{} is longer than {path}: downloading it whole",
                out.display()
            ),
        }
    }

    // What arrives goes to the file as it arrives (appended after the verified prefix, synced
    // every 256 KiB), so a `kill -9` of this command keeps what was received and the same
    // command resumes from there.
    let mut sink = Sink::open(&out, keep as u64).map_err(Fail::other)?;
    let mut download = FtpDownload::resume(s.target(), &path, have[..keep].to_vec(), s.retry);
    let result = s.run_observed(&mut download, &mut |d: &FtpDownload| {
        sink.keep(d.received())
    });
    // A finished download hands its bytes over in the result; a failed one still holds them.
    let (saved, result) = match result {
        Ok(b) => (sink.finish(&b), Ok(b)),
        Err(e) => (sink.finish(download.received()), Err(e)),
    };
    let bytes = match result {
        Ok(b) => b,
        Err(e) => {
            let kept = match saved {
                Ok(n) if n > 0 => format!(
                    "; {n} bytes kept in {}: run the same command again to resume",
                    out.display()
                ),
                Ok(_) => String::new(),
                Err(w) => format!("; could not keep the partial download: {w:#}"),
            };
            let e = match e {
                GcsError::FtpRefused {
                    code: FtpError::FileNotFound,
                    ..
                } => Fail::bad_input(anyhow!(
                    "no log {name} on the vehicle ({e}); `gcs log list` shows them"
                )),
                e => Fail::link(e),
            };
            return Err(e.context(format!("download of {path}{kept}")));
        }
    };
    saved.map_err(Fail::other)?;
    let how = if keep > 0 {
        format!(", resumed at byte {keep} (the {keep} bytes held matched the vehicle's CRC-32)")
    } else {
        String::new()
    };
    println!(
        "downloaded {path}: {} bytes to {}{how}",
        bytes.len(),
        out.display()
    );
    // A log that does not read is worth knowing about, but the bytes are what the vehicle
    // has: the download itself worked.
    println!("{}", log_summary(&bytes));
    Ok(())
}

/// The local copy of a download: always a prefix of the remote file, written as bytes arrive.
struct Sink {
    file: fs::File,
    path: PathBuf,
    written: u64,
    synced: u64,
    error: Option<anyhow::Error>,
}

/// Sync the local copy after this many new bytes (a power cut loses at most that much).
const SYNC_EVERY: u64 = 256 * 1024;

impl Sink {
    /// `path`, cut to its first `keep` bytes (the verified prefix).
    fn open(path: &Path, keep: u64) -> anyhow::Result<Self> {
        let file = fs::OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .with_context(|| format!("cannot write {}", path.display()))?;
        file.set_len(keep)
            .with_context(|| format!("cannot cut {} to {keep} bytes", path.display()))?;
        Ok(Self {
            file,
            path: path.to_path_buf(),
            written: keep,
            synced: keep,
            error: None,
        })
    }

    /// The download holds `received` now: append what is new.
    fn keep(&mut self, received: &[u8]) {
        if self.error.is_some() {
            return;
        }
        if let Err(e) = self.append(received, false) {
            self.error = Some(e);
        }
    }

    fn append(&mut self, received: &[u8], sync: bool) -> anyhow::Result<()> {
        use std::io::{Seek, SeekFrom, Write};
        let io = |e: std::io::Error| anyhow!("cannot write {}: {e}", self.path.display());
        if (received.len() as u64) < self.written {
            // The download started over (the vehicle's file became shorter than what we
            // had): so does the copy.
            self.file.set_len(0).map_err(io)?;
            self.written = 0;
            self.synced = 0;
        }
        let new = &received[self.written as usize..];
        if !new.is_empty() {
            self.file.seek(SeekFrom::Start(self.written)).map_err(io)?;
            self.file.write_all(new).map_err(io)?;
            self.written += new.len() as u64;
        }
        if sync || self.written - self.synced >= SYNC_EVERY {
            self.file.sync_data().map_err(io)?;
            self.synced = self.written;
        }
        Ok(())
    }

    /// Append the rest and sync; the bytes on disk.
    fn finish(mut self, received: &[u8]) -> anyhow::Result<u64> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.append(received, true)?;
        Ok(self.written)
    }
}

/// What `read_log` makes of the bytes: complete or truncated, and what is in it.
fn log_summary(bytes: &[u8]) -> String {
    match read_log(bytes) {
        Err(e) => format!("not readable as a flight log: {e}"),
        Ok(c) => {
            let state = match &c.end {
                LogEnd::Complete => "complete".to_string(),
                // The vehicle is still writing it, or was killed: everything up to the last
                // whole chunk (at most a second behind) is there.
                LogEnd::Truncated => {
                    "truncated (still being written, or the writer stopped)".to_string()
                }
                LogEnd::Damaged(why) => format!("damaged: {why}"),
            };
            let topics: Vec<String> = c
                .channels
                .iter()
                .map(|ch| format!("{} {}", ch.topic, ch.message_count))
                .collect();
            let span = match (c.messages.first(), c.messages.last()) {
                (Some(a), Some(b)) => format!(
                    ", {:.1} s of flight",
                    (b.log_time_ns.saturating_sub(a.log_time_ns)) as f64 / 1e9
                ),
                _ => String::new(),
            };
            format!(
                "log {state}: {} records ({}){span}",
                c.messages.len(),
                topics.join(", ")
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_log_count_is_singular_for_one() {
        assert_eq!(log_count(0), "0 logs on the vehicle");
        assert_eq!(log_count(1), "1 log on the vehicle");
        assert_eq!(log_count(2), "2 logs on the vehicle");
    }
}
