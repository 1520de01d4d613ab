//! Parameter files on disk: loaded with errors that name the file, and saved atomically.
//!
//! A parameter file is what the vehicle flies with; a half-written one (power cut, full
//! disk, a killed process) would be refused at the next start, or worse, read as defaults
//! for what it lost. So a save writes the whole text to a temporary file in the same folder,
//! puts it on the disk, and only then renames it over the target: a rename within one file
//! system is atomic, so a reader sees the old file or the new one, never a mix.

use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, anyhow};
use sepiida_fsw::params::Registry;

/// The parameters in the file at `path`. Every error names the file; the registry's own
/// messages name each refused key, its value and the allowed range.
pub fn load(path: &Path) -> anyhow::Result<Registry> {
    let what = format!("parameter file {}", path.display());
    let text = fs::read_to_string(path)
        .context("cannot read the file")
        .with_context(|| what.clone())?;
    Registry::from_toml(&text).with_context(|| what.clone())
}

/// Replace the file at `path` with `text`, so that a crash at any moment leaves either the
/// old file or the new one whole.
pub fn save_atomically(path: &Path, text: &str) -> anyhow::Result<()> {
    let temp = write_temp(path, text)?;
    if let Err(e) = fs::rename(&temp, path) {
        // Best effort: the temporary file is ours and useless now.
        let _ = fs::remove_file(&temp);
        return Err(e).with_context(|| format!("cannot replace {}", path.display()));
    }
    sync_dir(path);
    Ok(())
}

/// The temporary file a save of `path` writes first: hidden, in the same folder (a rename
/// is only atomic within one file system), and named by the process so that two processes
/// saving at once do not write into each other's.
fn temp_path(path: &Path) -> anyhow::Result<PathBuf> {
    let name = path
        .file_name()
        .ok_or_else(|| anyhow!("{} is not a file name", path.display()))?;
    let temp_name = format!(".{}.tmp-{}", name.to_string_lossy(), std::process::id());
    Ok(path.with_file_name(temp_name))
}

/// The first half of a save: `text` written to the temporary file and put on the disk, the
/// target untouched. On error no temporary file is left behind.
fn write_temp(path: &Path, text: &str) -> anyhow::Result<PathBuf> {
    let temp = temp_path(path)?;
    let write = || -> std::io::Result<()> {
        // Truncate rather than create_new: a leftover of a crashed process with the same id
        // is stale by definition.
        let mut file = OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(true)
            .open(&temp)?;
        file.write_all(text.as_bytes())?;
        file.flush()?;
        // Without this the rename can reach the disk before the data, and a power cut
        // leaves an empty file under the target's name.
        file.sync_all()
    };
    if let Err(e) = write() {
        let _ = fs::remove_file(&temp);
        return Err(e).with_context(|| format!("cannot write {}", path.display()));
    }
    Ok(temp)
}

/// Put the rename itself on the disk (the folder entry), where the platform allows it. Best
/// effort: the file's data is already safe, and some file systems refuse to sync a folder.
fn sync_dir(path: &Path) {
    #[cfg(target_os = "linux")]
    {
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = path;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh, empty folder for one test.
    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("sepiida-params-file-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn saved_parameters_load_back_exactly() {
        let dir = scratch("round-trip");
        let path = dir.join("params.toml");
        let mut reg = Registry::default();
        reg.set("PIT_KP", 0.1 + 0.2).unwrap();
        reg.set("WATER_RHO", 1025.0).unwrap();
        save_atomically(&path, &reg.to_toml()).unwrap();
        assert_eq!(load(&path).unwrap(), reg);
        assert_eq!(entries(&dir), ["params.toml"], "no temporary file left");
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn failed_write_leaves_no_temporary_file_and_names_the_path() {
        let dir = scratch("failed-write");
        let path = dir.join("missing-folder").join("params.toml");
        let e = save_atomically(&path, "PIT_KP = 0.4\n").unwrap_err();
        assert!(
            format!("{e:#}").contains(&path.display().to_string()),
            "{e:#}"
        );
        assert!(entries(&dir).is_empty(), "{:?}", entries(&dir));
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn an_existing_file_is_replaced_whole() {
        let dir = scratch("replace");
        let path = dir.join("params.toml");
        // A longer old file: a write in place without truncation would leave its tail.
        fs::write(&path, "# old\n".repeat(500)).unwrap();
        save_atomically(&path, "PIT_KP = 0.4\n").unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "PIT_KP = 0.4\n");
        assert_eq!(entries(&dir), ["params.toml"]);
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_crash_between_write_and_rename_leaves_the_old_file_intact() {
        let dir = scratch("crash");
        let path = dir.join("params.toml");
        let mut old = Registry::default();
        old.set("PIT_KP", 0.4).unwrap();
        save_atomically(&path, &old.to_toml()).unwrap();
        let before = fs::read(&path).unwrap();

        // The process dies after the temporary file is written, before the rename.
        let mut new = old.clone();
        new.set("PIT_KP", 0.2).unwrap();
        let temp = write_temp(&path, &new.to_toml()).unwrap();
        assert!(temp.exists());

        assert_eq!(fs::read(&path).unwrap(), before);
        assert_eq!(load(&path).unwrap(), old);
        // The next save (same process id here) takes over the leftover.
        save_atomically(&path, &new.to_toml()).unwrap();
        assert_eq!(load(&path).unwrap(), new);
        assert_eq!(entries(&dir), ["params.toml"]);
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn load_errors_name_the_file() {
        let dir = scratch("load-errors");
        let missing = dir.join("nope.toml");
        let e = format!("{:#}", load(&missing).unwrap_err());
        assert!(
            e.starts_with(&format!("parameter file {}", missing.display())),
            "{e}"
        );
        let bad = dir.join("bad.toml");
        fs::write(&bad, "PIT_KP = 9\n").unwrap();
        let e = format!("{:#}", load(&bad).unwrap_err());
        assert!(e.contains(&bad.display().to_string()), "{e}");
        assert!(
            e.contains("`PIT_KP` = 9 is not allowed: [0, 2] m/rad"),
            "{e}"
        );
        let _ = fs::remove_dir_all(&dir);
    }
}
