//! `sepiida params`: list the flight software's parameters, check a parameter file, set one
//! parameter in a file with bounds checking and an atomic save.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, anyhow};
use clap::{Args, Subcommand};
use sepiida_fsw::params::{ParamKind, ParamSpec, Registry, SPECS};

use crate::failure::{Classify, Failure};
use sepiida_onboard::params_file;

#[derive(Debug, Args)]
pub struct ParamsArgs {
    #[command(subcommand)]
    command: ParamsCommand,
}

#[derive(Debug, Subcommand)]
enum ParamsCommand {
    /// List every parameter: name, value, default, unit, allowed range and description.
    List {
        /// Show the values of this parameter file (changed values are marked `*`); without
        /// it, the defaults.
        #[arg(long, value_name = "FILE")]
        params: Option<PathBuf>,
    },
    /// Check a parameter file: every key a parameter, every value within its bounds. Exit
    /// status 2, with each refused entry and why, if not.
    Check {
        /// Parameter file (TOML, `NAME = value` lines).
        #[arg(value_name = "FILE")]
        file: PathBuf,
    },
    /// Set one parameter in a parameter file (created with the defaults if missing). A value
    /// out of bounds is refused and the file left untouched; otherwise the file is rewritten
    /// whole (one commented line per parameter) with an atomic write-then-rename.
    Set {
        /// Parameter file (TOML); created if missing.
        #[arg(value_name = "FILE")]
        file: PathBuf,
        /// Parameter name, e.g. PIT_KP (`sepiida params list` shows them all).
        #[arg(value_name = "NAME")]
        name: String,
        /// New value, in the parameter's unit.
        #[arg(value_name = "VALUE", allow_negative_numbers = true)]
        value: f64,
    },
}

pub fn run(a: ParamsArgs) -> Result<ExitCode, Failure> {
    match a.command {
        ParamsCommand::List { params } => {
            let registry = match &params {
                Some(path) => params_file::load(path).bad_input()?,
                None => Registry::default(),
            };
            print!("{}", list(&registry));
            Ok(ExitCode::SUCCESS)
        }
        ParamsCommand::Check { file } => check(&file),
        ParamsCommand::Set { file, name, value } => set(&file, &name, value),
    }
}

/// The allowed values, as the registry's messages write them.
fn range(spec: &ParamSpec) -> String {
    let kind = match spec.kind {
        ParamKind::Real => "",
        ParamKind::Integer => " whole",
        ParamKind::Flag => " 0 or 1",
    };
    format!("[{}, {}]{kind}", spec.min, spec.max)
}

/// The table `params list` prints: columns padded to their widest entry, the description
/// last so that a long one runs on without pushing the others apart.
fn list(registry: &Registry) -> String {
    let header = ["NAME", "VALUE", "DEFAULT", "UNIT", "RANGE", "DESCRIPTION"].map(String::from);
    let mut rows = vec![header];
    for (spec, value) in registry.list() {
        let changed = if value == spec.default { "" } else { " *" };
        rows.push([
            spec.name.to_string(),
            format!("{value}{changed}"),
            spec.default.to_string(),
            spec.unit.to_string(),
            range(spec),
            spec.description.to_string(),
        ]);
    }
    let mut widths = [0usize; 5];
    for r in &rows {
        for (w, cell) in widths.iter_mut().zip(r) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let mut out = String::new();
    for r in &rows {
        for (w, cell) in widths.iter().zip(r) {
            out.push_str(cell);
            out.push_str(&" ".repeat(w - cell.chars().count() + 2));
        }
        out.push_str(&r[5]);
        out.push('\n');
    }
    out
}

/// The line (from 1) that sets the parameter a refusal names (`` `PIT_KD` = 99 refused…``).
fn entry_line(text: &str, refusal: &str) -> Option<usize> {
    let name = refusal.strip_prefix('`')?.split('`').next()?;
    text.lines()
        .position(|l| {
            l.trim_start()
                .strip_prefix(name)
                .is_some_and(|rest| rest.trim_start().starts_with('='))
        })
        .map(|n| n + 1)
}

/// A parameter file is flat `NAME = value` lines; one with `[tables]` is another kind of
/// file (a vehicle or mission file, most likely), and the parser's "expected a number" does
/// not say so.
fn not_a_parameter_file_hint(text: &str) -> &'static str {
    if text.lines().any(|l| l.trim_start().starts_with('[')) {
        "\nhint: a parameter file holds only `NAME = value` lines (`sepiida params list`), no \
         [tables]; this looks like a vehicle or mission file"
    } else {
        ""
    }
}

fn check(file: &std::path::Path) -> Result<ExitCode, Failure> {
    let what = format!("parameter file {}", file.display());
    let text = std::fs::read_to_string(file)
        .context("cannot read the file")
        .with_context(|| what.clone())
        .bad_input()?;
    match Registry::from_toml(&text) {
        Ok(registry) => {
            let changed: Vec<String> = registry
                .list()
                .filter(|(s, v)| *v != s.default)
                .map(|(s, v)| format!("  {} = {v} {} (default {})", s.name, s.unit, s.default))
                .collect();
            println!(
                "{what}: valid; {} of {} parameters differ from their default",
                changed.len(),
                SPECS.len()
            );
            for c in changed {
                println!("{}", c.trim_end());
            }
            Ok(ExitCode::SUCCESS)
        }
        Err(e) => {
            let message = e.to_string();
            // A TOML syntax error is one multi-line message from the parser, with the line;
            // otherwise the registry has joined the refused entries with "; ".
            if message.contains('\n') {
                return Err(anyhow!(
                    "{what}: {}{}",
                    message.trim_end(),
                    not_a_parameter_file_hint(&text)
                ))
                .bad_input();
            }
            let entries: Vec<String> = message
                .split("; ")
                .map(|e| match entry_line(&text, e) {
                    Some(line) => format!("  line {line}: {e}"),
                    None => format!("  {e}"),
                })
                .collect();
            let n = entries.len();
            Err(anyhow!(
                "{what}: {n} {} refused:\n{}",
                if n == 1 { "entry" } else { "entries" },
                entries.join("\n")
            ))
            .bad_input()
        }
    }
}

fn set(file: &std::path::Path, name: &str, value: f64) -> Result<ExitCode, Failure> {
    // A file that exists but does not load is refused rather than replaced by defaults:
    // its other values would be lost.
    let existed = file.exists();
    let mut registry = if existed {
        params_file::load(file).bad_input()?
    } else {
        Registry::default()
    };
    let was = registry.get(name);
    registry
        .set(name, value)
        .map_err(|e| {
            let kept = if existed {
                "the file is unchanged"
            } else {
                "no file written"
            };
            anyhow!("{}: {e}; {kept}", file.display())
        })
        .bad_input()?;
    params_file::save_atomically(file, &registry.to_toml()).run_failed()?;
    let unit = Registry::spec(name).map_or(String::new(), |s| format!(" {}", s.unit));
    match was {
        Some(was) if existed => println!("{}: {name} = {value}{unit} (was {was})", file.display()),
        _ => println!(
            "{}: {name} = {value}{unit} (new file, the rest defaults)",
            file.display()
        ),
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_list_has_every_parameter_and_marks_changed_values() {
        let mut r = Registry::default();
        r.set("PIT_KP", 0.4).unwrap();
        let text = list(&r);
        assert_eq!(text.lines().count(), SPECS.len() + 1);
        let kp = text.lines().find(|l| l.starts_with("PIT_KP ")).unwrap();
        assert!(kp.contains("0.4 *"), "{kp}");
        assert!(kp.contains("[0, 2]"), "{kp}");
        let hz = text.lines().find(|l| l.starts_with("LOOP_HZ ")).unwrap();
        assert!(hz.contains("[10, 200] whole"), "{hz}");
    }
}
