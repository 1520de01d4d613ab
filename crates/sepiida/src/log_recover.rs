//! `sepiida log recover`: rewrite a flight log whose writer was killed (no summary, no footer)
//! into a finished, indexed MCAP file that every reader opens — readers that start from the
//! summary (the Python `mcap` library's default reader, `mcap info`, indexed loaders) cannot
//! open the killed one.

use std::fs::{self, OpenOptions};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, anyhow};
use clap::{Args, Subcommand};
use sepiida_log::{LogEnd, LogError, recover};

use crate::failure::{Classify, Failure};

#[derive(Debug, Args)]
pub struct LogArgs {
    #[command(subcommand)]
    command: LogCommand,
}

#[derive(Debug, Subcommand)]
enum LogCommand {
    /// Copy every whole chunk of a killed (or finished) log into a finished one: metadata,
    /// schemas, channels and messages with their sequence numbers and times. The input is not
    /// changed; the output is never overwritten.
    Recover(RecoverArgs),
}

#[derive(Debug, Args)]
struct RecoverArgs {
    /// The log to recover (MCAP), e.g. a flight.mcap left by a killed `sepiida fly`.
    #[arg(value_name = "FILE")]
    file: PathBuf,
    /// Where to write the finished log [default: FILE with `.recovered.mcap` for `.mcap`].
    #[arg(short = 'o', long = "out", value_name = "OUT")]
    out: Option<PathBuf>,
}

pub fn run(a: LogArgs) -> Result<ExitCode, Failure> {
    match a.command {
        LogCommand::Recover(r) => recover_cmd(&r),
    }
}

fn default_out(file: &Path) -> PathBuf {
    let stem = file
        .file_stem()
        .map_or_else(|| "log".into(), |s| s.to_string_lossy().into_owned());
    file.with_file_name(format!("{stem}.recovered.mcap"))
}

fn recover_cmd(a: &RecoverArgs) -> Result<ExitCode, Failure> {
    let bytes = fs::read(&a.file)
        .with_context(|| format!("cannot read the log {}", a.file.display()))
        .bad_input()?;
    let out_path = a.out.clone().unwrap_or_else(|| default_out(&a.file));
    if out_path.exists() {
        return Err(anyhow!(
            "{} already exists: choose another -o (logs are never overwritten)",
            out_path.display()
        ))
        .bad_input();
    }
    if !bytes.starts_with(b"\x89MCAP0\r\n") {
        return Err(anyhow!(
            "{} is not an MCAP file (it does not start with the MCAP magic)",
            a.file.display()
        ))
        .bad_input();
    }
    let file = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&out_path)
        .with_context(|| format!("cannot create {}", out_path.display()))
        .run_failed()?;
    let result = recover(&bytes, file);
    let (done, file) = match result {
        Ok(x) => x,
        Err(e) => {
            // Nothing half-written is left behind under the output's name.
            let _ = fs::remove_file(&out_path);
            let what = format!("cannot recover {}", a.file.display());
            return match e {
                LogError::NotMcap => Err(e).context(what).bad_input(),
                e => Err(e).context(what).run_failed(),
            };
        }
    };
    file.sync_all()
        .with_context(|| format!("cannot put {} on the disk", out_path.display()))
        .run_failed()?;
    let input = match &done.input_end {
        LogEnd::Complete => "finished".to_string(),
        LogEnd::Truncated => "cut short (a killed writer): read up to its last whole chunk".into(),
        LogEnd::Damaged(why) => format!("damaged, read up to the damage: {why}"),
    };
    let span = done
        .log_time_ns
        .map_or("no messages".to_string(), |(a, b)| {
            format!("{:.2} s of log time", (b - a) as f64 / 1e9)
        });
    println!("input     {} ({input})", a.file.display());
    println!(
        "recovered {} messages on {} channels, {} metadata records, {span}",
        done.messages, done.channels, done.metadata
    );
    println!("written   {} (finished, indexed)", out_path.display());
    Ok(ExitCode::SUCCESS)
}
