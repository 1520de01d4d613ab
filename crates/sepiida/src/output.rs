//! Output helpers shared by the commands that write results (`simulate`, `sitl`, `hull`,
//! `ident`): the progress bar, the CSV, and the output folder.

use anyhow::{Context, anyhow};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::fs;
use std::path::{Path, PathBuf};

use crate::failure::{Classify, Failure};

/// Resolution of the progress bars: fine enough to move smoothly, coarse enough that the
/// position is an integer (the fraction done, in thousandths).
pub const PROGRESS_STEPS: u64 = 1000;

/// A bar on stderr showing `message`. indicatif hides it when stderr is not a terminal, so
/// piped output and the tests see nothing of it; it is cleared when the run ends, leaving the
/// summary alone.
pub fn progress_bar(message: String) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(PROGRESS_STEPS), ProgressDrawTarget::stderr());
    // The template is a constant; should it ever fail to parse, the default bar still works.
    let style = ProgressStyle::with_template("{msg} [{wide_bar}] {percent:>3}%  eta {eta}")
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
    bar.set_style(style);
    bar.set_message(message);
    bar
}

/// Write `table` as CSV to `path`, naming the path in any error.
pub fn write_csv(table: &sepiida_report::TimeTable, path: &Path) -> anyhow::Result<()> {
    let file =
        fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    table
        .write_csv(file)
        .with_context(|| format!("cannot write {}", path.display()))
}

/// Make `dir` ready for a run that writes the files named `ours` (and nothing else): created
/// if missing. A folder of an earlier run of the same command is reused, its files of those
/// names removed first so that none is left stale (a figure `--no-plots` would not redraw).
/// Refused, naming what is there, when `dir` is a file or holds anything else: a folder the
/// user keeps other files in is never written into.
pub fn prepare_out_dir(dir: &Path, ours: &[&str]) -> Result<(), Failure> {
    if dir.exists() && !dir.is_dir() {
        return Err(anyhow!(
            "--out {}: is a file, not a folder; give a folder (created if missing)",
            dir.display()
        ))
        .bad_input();
    }
    if dir.is_dir() {
        let mut others: Vec<String> = fs::read_dir(dir)
            .and_then(|entries| {
                entries
                    .map(|e| e.map(|e| e.file_name().to_string_lossy().into_owned()))
                    .collect::<Result<Vec<_>, _>>()
            })
            .with_context(|| format!("cannot list the output folder {}", dir.display()))
            .run_failed()?
            .into_iter()
            .filter(|name| !ours.contains(&name.as_str()))
            .collect();
        if !others.is_empty() {
            others.sort();
            let shown = others
                .iter()
                .take(5)
                .cloned()
                .collect::<Vec<_>>()
                .join(", ");
            let more = if others.len() > 5 { ", …" } else { "" };
            return Err(anyhow!(
                "--out {}: the folder holds files this command does not write ({shown}{more}); \
                 give an empty or new folder (this command writes {})",
                dir.display(),
                ours.join(", ")
            ))
            .bad_input();
        }
        for name in ours {
            let path = dir.join(name);
            if path.exists() {
                fs::remove_file(&path)
                    .with_context(|| format!("cannot replace {}", path.display()))
                    .run_failed()?;
            }
        }
    }
    fs::create_dir_all(dir)
        .with_context(|| format!("cannot create the output folder {}", dir.display()))
        .run_failed()
}

/// Where a run writes its files (`ours`; `marker` is the one every finished run leaves):
/// with `--out`, that folder, made ready by [`prepare_out_dir`] (a folder holding only this
/// command's files is reused, anything else refused); without it a fresh folder per run,
/// `default`, then `default-2`, … ([`fresh_run_dir`]), so that a rerun never replaces the
/// results of the one before.
pub fn run_out_dir(
    out: Option<&Path>,
    default: &Path,
    marker: &str,
    ours: &[&str],
) -> Result<PathBuf, Failure> {
    let dir = match out {
        Some(dir) => dir.to_path_buf(),
        None => fresh_run_dir(default, marker),
    };
    prepare_out_dir(&dir, ours)?;
    Ok(dir)
}

/// A folder for a run that must not reuse an earlier one (its flight log is a record):
/// `base`, or when that already holds `log`, the first of `base-2`, `base-3`, … that does
/// not. Not created here.
pub fn fresh_run_dir(base: &Path, log: &str) -> PathBuf {
    if !base.join(log).exists() {
        return base.to_path_buf();
    }
    let name = base
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    (2u32..)
        .map(|n| base.with_file_name(format!("{name}-{n}")))
        .find(|dir| !dir.join(log).exists())
        .expect("some run number is free")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("sepiida-output-{}-{tag}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn an_out_dir_is_created_reused_and_never_written_over_foreign_files() {
        let root = scratch("prepare");
        let dir = root.join("run");
        prepare_out_dir(&dir, &["a.csv", "b.png"]).unwrap();
        assert!(dir.is_dir());
        // A rerun: the old files of ours go, so that none is left stale.
        fs::write(dir.join("b.png"), "old").unwrap();
        prepare_out_dir(&dir, &["a.csv", "b.png"]).unwrap();
        assert!(!dir.join("b.png").exists());
        // Someone else's file: refused, named, left alone.
        fs::write(dir.join("notes.txt"), "mine").unwrap();
        fs::write(dir.join("a.csv"), "old").unwrap();
        let e = format!(
            "{:#}",
            prepare_out_dir(&dir, &["a.csv"])
                .unwrap_err()
                .error()
                .unwrap()
        );
        assert!(
            e.contains("notes.txt") && e.contains("empty or new folder"),
            "{e}"
        );
        assert_eq!(fs::read_to_string(dir.join("a.csv")).unwrap(), "old");
        // A file given as the folder.
        let file = root.join("file");
        fs::write(&file, "x").unwrap();
        let e = format!(
            "{:#}",
            prepare_out_dir(&file, &["a.csv"])
                .unwrap_err()
                .error()
                .unwrap()
        );
        assert!(e.contains("is a file, not a folder"), "{e}");
        let _ = fs::remove_dir_all(&root);
    }

    #[test]
    fn a_run_without_out_gets_a_fresh_folder_and_one_with_out_reuses_it() {
        let root = scratch("run");
        let base = root.join("fig15");
        let ours = ["summary.txt", "a.csv"];
        assert_eq!(
            run_out_dir(None, &base, "summary.txt", &ours).unwrap(),
            base
        );
        fs::write(base.join("summary.txt"), "first run").unwrap();
        let second = run_out_dir(None, &base, "summary.txt", &ours).unwrap();
        assert_eq!(second, root.join("fig15-2"));
        assert!(second.is_dir());
        assert_eq!(
            fs::read_to_string(base.join("summary.txt")).unwrap(),
            "first run",
            "the first run's results are kept"
        );
        // Named with --out: the same folder, this command's old files cleared.
        assert_eq!(
            run_out_dir(Some(&base), &base, "summary.txt", &ours).unwrap(),
            base
        );
        assert!(!base.join("summary.txt").exists());
        let _ = fs::remove_dir_all(&root);
    }

    #[test]
    fn a_fresh_run_dir_never_holds_a_log() {
        let root = scratch("fresh");
        let base = root.join("sitl-yo");
        assert_eq!(fresh_run_dir(&base, "flight.mcap"), base);
        fs::create_dir_all(&base).unwrap();
        assert_eq!(
            fresh_run_dir(&base, "flight.mcap"),
            base,
            "an empty folder is fresh"
        );
        fs::write(base.join("flight.mcap"), "log").unwrap();
        assert_eq!(fresh_run_dir(&base, "flight.mcap"), root.join("sitl-yo-2"));
        fs::create_dir_all(root.join("sitl-yo-2")).unwrap();
        fs::write(root.join("sitl-yo-2/flight.mcap"), "log").unwrap();
        assert_eq!(fresh_run_dir(&base, "flight.mcap"), root.join("sitl-yo-3"));
        let _ = fs::remove_dir_all(&root);
    }
}
