//! Files over MAVLink FTP: the mission (`/mission.toml`) and the flight logs (`/logs/`).

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow};
use sepiida_fsw::Mission;
use sepiida_fsw::params::Registry;
use sepiida_link::ftp::{FtpError, LOG_DIR, MAX_DATA, MISSION_PATH};
use sepiida_link::{FtpDownload, FtpList, FtpUpload, GcsError, Refusal};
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
            match texts.iter().find(|t| t.text.contains("loaded")) {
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
            GcsError::Refused {
                refusal: Refusal::Ftp(FtpError::FileNotFound),
                reason,
                ..
            } => Fail::bad_input(anyhow!("the vehicle has no mission loaded ({reason})")),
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
    println!("{} logs in {LOG_DIR}", entries.len());
    Ok(())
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

    // Resume: ask again for the last chunk we hold as well, and compare. A file at --out
    // that is not the start of this log (another flight's, an edited one) shows up there,
    // and is then downloaded whole rather than patched into something that reads as a log.
    let overlap = have.len().min(MAX_DATA);
    let held = have.len();
    let mut resumed = held > 0;
    let mut download =
        FtpDownload::resume(s.target(), &path, have[..held - overlap].to_vec(), s.retry);
    let mut result = s.run(&mut download);
    if resumed && let Ok(bytes) = &result {
        if bytes.len() < held {
            // Shorter than what we held: FtpDownload already started over.
            println!(
                "{} is longer than {path}: downloaded it whole",
                out.display()
            );
            resumed = false;
        } else if bytes[held - overlap..held] != have[held - overlap..] {
            println!(
                "{} is not the start of {path}: downloading it whole",
                out.display()
            );
            resumed = false;
            download = FtpDownload::new(s.target(), &path, s.retry);
            result = s.run(&mut download);
        }
    }
    let bytes = match result {
        Ok(b) => b,
        Err(e) => {
            // Keep what came, so that the same command resumes from there.
            let got = download.received();
            let kept = if got.len() > held {
                match fs::write(&out, got) {
                    Ok(()) => format!(
                        "; {} bytes kept in {}: run the same command again to resume",
                        got.len(),
                        out.display()
                    ),
                    Err(w) => format!("; could not keep the partial download: {w}"),
                }
            } else {
                String::new()
            };
            let e = match e {
                GcsError::Refused {
                    refusal: Refusal::Ftp(FtpError::FileNotFound),
                    reason,
                    ..
                } => Fail::bad_input(anyhow!(
                    "no log {name} on the vehicle ({reason}); `gcs log list` shows them"
                )),
                e => Fail::link(e),
            };
            return Err(e.context(format!("download of {path}{kept}")));
        }
    };
    fs::write(&out, &bytes)
        .with_context(|| format!("cannot write {}", out.display()))
        .map_err(Fail::other)?;
    let how = if resumed {
        format!(", resumed at byte {}", held - overlap)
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
