//! The vehicle's files as the FTP server sees them: [`MemoryFiles`] for tests,
//! [`DirectoryFiles`] for the vehicle.

use super::LOG_DIR;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One entry of a directory listing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DirEntry {
    /// Name within the directory.
    pub name: String,
    /// Size (bytes); 0 for directories.
    pub size: u64,
    /// A directory.
    pub is_dir: bool,
}

/// Why a file operation failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FileError {
    /// No such file or directory.
    #[error("no such file: {0}")]
    NotFound(String),
    /// The path is not one the vehicle serves (or writes).
    #[error("not allowed: {0}")]
    Protected(String),
    /// The store failed.
    #[error("{0}")]
    Io(String),
}

/// The vehicle's files as the link sees them: absolute, `/`-separated paths (`/logs/…`,
/// `/mission.toml`). Tests use [`MemoryFiles`]; the vehicle uses [`DirectoryFiles`].
pub trait VehicleFiles {
    /// Entries of directory `dir`.
    fn list(&self, dir: &str) -> Result<Vec<DirEntry>, FileError>;
    /// Size of file `path` (bytes).
    fn size(&self, path: &str) -> Result<u64, FileError>;
    /// Read up to `buf.len()` bytes at `offset`; 0 at or past the end.
    fn read_at(&self, path: &str, offset: u64, buf: &mut [u8]) -> Result<usize, FileError>;
    /// Replace file `path` with `data`.
    fn write(&mut self, path: &str, data: &[u8]) -> Result<(), FileError>;
}

/// Files in memory.
#[derive(Debug, Clone, Default)]
pub struct MemoryFiles {
    files: BTreeMap<String, Vec<u8>>,
}

impl MemoryFiles {
    /// No files.
    pub fn new() -> Self {
        Self::default()
    }

    /// Add or replace a file.
    pub fn insert(&mut self, path: &str, data: Vec<u8>) {
        self.files.insert(path.to_string(), data);
    }

    /// A file's bytes.
    pub fn get(&self, path: &str) -> Option<&[u8]> {
        self.files.get(path).map(Vec::as_slice)
    }
}

impl VehicleFiles for MemoryFiles {
    fn list(&self, dir: &str) -> Result<Vec<DirEntry>, FileError> {
        let prefix = format!("{}/", dir.trim_end_matches('/'));
        let mut out: Vec<DirEntry> = Vec::new();
        for (path, data) in &self.files {
            let Some(rest) = path.strip_prefix(&prefix) else {
                continue;
            };
            match rest.split_once('/') {
                None => out.push(DirEntry {
                    name: rest.to_string(),
                    size: data.len() as u64,
                    is_dir: false,
                }),
                Some((d, _)) => {
                    if !out.iter().any(|e| e.is_dir && e.name == d) {
                        out.push(DirEntry {
                            name: d.to_string(),
                            size: 0,
                            is_dir: true,
                        });
                    }
                }
            }
        }
        if out.is_empty() && dir != "/" && dir != LOG_DIR {
            return Err(FileError::NotFound(dir.to_string()));
        }
        Ok(out)
    }

    fn size(&self, path: &str) -> Result<u64, FileError> {
        self.files
            .get(path)
            .map(|d| d.len() as u64)
            .ok_or_else(|| FileError::NotFound(path.to_string()))
    }

    fn read_at(&self, path: &str, offset: u64, buf: &mut [u8]) -> Result<usize, FileError> {
        let d = self
            .files
            .get(path)
            .ok_or_else(|| FileError::NotFound(path.to_string()))?;
        let start = usize::try_from(offset).unwrap_or(usize::MAX).min(d.len());
        let n = buf.len().min(d.len() - start);
        buf[..n].copy_from_slice(&d[start..start + n]);
        Ok(n)
    }

    fn write(&mut self, path: &str, data: &[u8]) -> Result<(), FileError> {
        self.files.insert(path.to_string(), data.to_vec());
        Ok(())
    }
}

/// Files under a directory on disk: `/logs/x` is `<root>/logs/x`. Only plain path
/// components are accepted (no `..`, `.`, empty or backslash), so nothing outside the root
/// can be named.
#[derive(Debug, Clone)]
pub struct DirectoryFiles {
    root: PathBuf,
}

impl DirectoryFiles {
    /// Serve the files under `root`.
    pub fn new(root: impl Into<PathBuf>) -> Self {
        Self { root: root.into() }
    }

    fn resolve(&self, path: &str) -> Result<PathBuf, FileError> {
        let rel = path.strip_prefix('/').unwrap_or(path);
        let mut out = self.root.clone();
        for c in rel.split('/').filter(|c| !c.is_empty()) {
            if c == "." || c == ".." || c.contains('\\') || c.contains('\0') {
                return Err(FileError::Protected(path.to_string()));
            }
            out.push(c);
        }
        Ok(out)
    }
}

fn io_error(path: &str, e: std::io::Error) -> FileError {
    if e.kind() == std::io::ErrorKind::NotFound {
        FileError::NotFound(path.to_string())
    } else {
        FileError::Io(format!("{path}: {e}"))
    }
}

impl VehicleFiles for DirectoryFiles {
    fn list(&self, dir: &str) -> Result<Vec<DirEntry>, FileError> {
        let p = self.resolve(dir)?;
        let mut out = Vec::new();
        for e in std::fs::read_dir(&p).map_err(|e| io_error(dir, e))? {
            let e = e.map_err(|e| io_error(dir, e))?;
            let Ok(name) = e.file_name().into_string() else {
                continue;
            };
            let Ok(meta) = e.metadata() else { continue };
            out.push(DirEntry {
                name,
                size: if meta.is_dir() { 0 } else { meta.len() },
                is_dir: meta.is_dir(),
            });
        }
        out.sort_by(|a, b| a.name.cmp(&b.name));
        Ok(out)
    }

    fn size(&self, path: &str) -> Result<u64, FileError> {
        let m = std::fs::metadata(self.resolve(path)?).map_err(|e| io_error(path, e))?;
        if m.is_dir() {
            return Err(FileError::NotFound(path.to_string()));
        }
        Ok(m.len())
    }

    fn read_at(&self, path: &str, offset: u64, buf: &mut [u8]) -> Result<usize, FileError> {
        use std::io::{Read, Seek, SeekFrom};
        let mut f = std::fs::File::open(self.resolve(path)?).map_err(|e| io_error(path, e))?;
        f.seek(SeekFrom::Start(offset))
            .map_err(|e| io_error(path, e))?;
        let mut n = 0;
        while n < buf.len() {
            match f.read(&mut buf[n..]) {
                Ok(0) => break,
                Ok(k) => n += k,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(io_error(path, e)),
            }
        }
        Ok(n)
    }

    fn write(&mut self, path: &str, data: &[u8]) -> Result<(), FileError> {
        use std::io::Write;
        let target = self.resolve(path)?;
        let parent = target.parent().unwrap_or(Path::new("."));
        std::fs::create_dir_all(parent).map_err(|e| io_error(path, e))?;
        // Write then rename, so a power cut leaves the old file or the new one, never half.
        let tmp = target.with_extension("part");
        let mut f = std::fs::File::create(&tmp).map_err(|e| io_error(path, e))?;
        f.write_all(data)
            .and_then(|_| f.sync_all())
            .map_err(|e| io_error(path, e))?;
        std::fs::rename(&tmp, &target).map_err(|e| io_error(path, e))
    }
}
