//! What the vehicle serves over MAVLink FTP: `/logs/*` and `/mission.toml` from the data
//! folder, through [`DirectoryFiles`], and nothing else in it.
//!
//! The data folder also holds `params.toml`, the signature timestamp, temporary files and
//! possibly the operator's signing key; reads are allowed unsigned (so a plain viewer can
//! list logs), so everything but the logs and the mission is hidden, not merely unlisted.
//!
//! # Downloading the log being written
//!
//! `/logs/flight-<n>.mcap` of the running flight is listed with its current size and can be
//! downloaded while it grows. The FTP server runs on the control loop's thread, between log
//! writes, so the size given at OpenFileRO always ends on a record boundary: the download
//! holds the metadata record and every chunk closed before the open (chunks close every
//! second of log time), without the summary and footer the writer adds at exit.
//! `sepiida_log::read_log` reads it as `LogEnd::Truncated` with every record up to at most
//! a second before the download began; download it again after the flight for the whole
//! indexed file.

use sepiida_link::ftp::{LOG_DIR, MISSION_PATH};
use sepiida_link::{DirEntry, DirectoryFiles, FileError, VehicleFiles};

/// [`DirectoryFiles`] over the data folder, limited to the logs and the mission.
#[derive(Debug, Clone)]
pub struct ServedFiles {
    inner: DirectoryFiles,
}

impl ServedFiles {
    pub fn new(root: &std::path::Path) -> Self {
        Self {
            inner: DirectoryFiles::new(root),
        }
    }
}

/// `/logs/<name>` with one plain name, or the mission file.
fn served_file(path: &str) -> bool {
    // Clients differ on the leading slash; the store resolves both the same way.
    let path = format!("/{}", path.trim_start_matches('/'));
    path == MISSION_PATH
        || path
            .strip_prefix(LOG_DIR)
            .and_then(|p| p.strip_prefix('/'))
            .is_some_and(|name| !name.is_empty() && !name.contains('/') && !name.starts_with('.'))
}

fn hidden(path: &str) -> FileError {
    FileError::NotFound(path.to_string())
}

impl VehicleFiles for ServedFiles {
    fn list(&self, dir: &str) -> Result<Vec<DirEntry>, FileError> {
        let dir = format!("/{}", dir.trim_matches('/'));
        match dir.as_str() {
            "/" => {
                let mut entries = self.inner.list("/")?;
                entries.retain(|e| {
                    (e.is_dir && e.name == "logs")
                        || (!e.is_dir && format!("/{}", e.name) == MISSION_PATH)
                });
                Ok(entries)
            }
            LOG_DIR => {
                let mut entries = self.inner.list(LOG_DIR)?;
                entries.retain(|e| !e.is_dir && !e.name.starts_with('.'));
                Ok(entries)
            }
            _ => Err(hidden(&dir)),
        }
    }

    fn size(&self, path: &str) -> Result<u64, FileError> {
        if !served_file(path) {
            return Err(hidden(path));
        }
        self.inner.size(path)
    }

    fn read_at(&self, path: &str, offset: u64, buf: &mut [u8]) -> Result<usize, FileError> {
        if !served_file(path) {
            return Err(hidden(path));
        }
        self.inner.read_at(path, offset, buf)
    }

    fn write(&mut self, path: &str, data: &[u8]) -> Result<(), FileError> {
        // The link writes only the mission (after validating it); the guard is for the day
        // it writes something else.
        if path != MISSION_PATH {
            return Err(FileError::Protected(path.to_string()));
        }
        self.inner.write(path, data)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;

    #[test]
    fn only_the_logs_and_the_mission_are_served() {
        let root = std::env::temp_dir().join(format!("sepiida-fly-files-{}", std::process::id()));
        let _ = fs::remove_dir_all(&root);
        fs::create_dir_all(root.join("logs")).unwrap();
        fs::write(root.join("logs/flight-1.mcap"), b"mcap").unwrap();
        fs::write(root.join("logs/.hidden"), b"x").unwrap();
        fs::write(root.join("params.toml"), b"PIT_KP = 0.3\n").unwrap();
        fs::write(root.join("key"), b"secret").unwrap();
        let mut f = ServedFiles::new(&root);

        fn names(f: &ServedFiles, d: &str) -> Vec<String> {
            f.list(d).unwrap().into_iter().map(|e| e.name).collect()
        }
        assert_eq!(names(&f, "/"), ["logs"]);
        assert_eq!(names(&f, "/logs"), ["flight-1.mcap"]);
        assert_eq!(f.size("/logs/flight-1.mcap"), Ok(4));
        for p in [
            "/params.toml",
            "/key",
            "/logs/.hidden",
            "/logs/../key",
            "/logs",
        ] {
            assert!(f.size(p).is_err(), "{p} must not be served");
            assert!(f.read_at(p, 0, &mut [0; 8]).is_err(), "{p}");
        }
        assert!(f.write("/params.toml", b"x").is_err());
        f.write(MISSION_PATH, b"[mission]\n").unwrap();
        assert_eq!(names(&f, "/"), ["logs", "mission.toml"]);
        let mut buf = [0u8; 32];
        assert_eq!(f.read_at(MISSION_PATH, 0, &mut buf), Ok(10));
        let _ = fs::remove_dir_all(&root);
    }
}
