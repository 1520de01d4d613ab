//! Helpers shared by the binary's integration tests: scratch folders and the built binary.
// Each test binary uses a different part of this module.
#![allow(dead_code)]

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The `sepiida` binary Cargo built for these tests.
pub const BIN: &str = env!("CARGO_BIN_EXE_sepiida");

/// A fresh, empty folder under the system temp dir for one test. Its name carries the tag,
/// the process id and a counter, so tests running in parallel never share one. Removed when
/// dropped, whether the test passed or failed (a failed run must not leave the temp dir
/// filling up); set `SEPIIDA_KEEP_SCRATCH=1` to keep them to look at.
pub struct Scratch(PathBuf);

impl Scratch {
    /// A new folder `sepiida-<tag>-<pid>-<n>`.
    pub fn new(tag: &str) -> Self {
        static COUNTER: AtomicUsize = AtomicUsize::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("sepiida-{tag}-{}-{n}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).expect("create the scratch folder");
        Scratch(dir)
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.0
    }

    /// The path of `name` in the folder, as text for a command line.
    pub fn file(&self, name: &str) -> String {
        self.0.join(name).to_string_lossy().into_owned()
    }

    /// Write `text` to `name` in the folder; returns its path.
    pub fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.0.join(name);
        fs::write(&p, text).expect("write a test input");
        p
    }
}

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if std::env::var_os(KEEP_SCRATCH).is_none() {
            let _ = fs::remove_dir_all(&self.0);
        }
    }
}

/// The variable that keeps the scratch folders after the tests.
pub const KEEP_SCRATCH: &str = "SEPIIDA_KEEP_SCRATCH";

/// Run the binary with `args` in `cwd` and wait for it.
pub fn sepiida(args: &[&str], cwd: &Path) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run the sepiida binary")
}

/// Its standard output, as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Its standard error, as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Assert the exit status, showing both streams when it is wrong.
pub fn assert_status(o: &Output, code: i32) {
    assert_eq!(
        o.status.code(),
        Some(code),
        "status {:?}\n--- stdout\n{}\n--- stderr\n{}",
        o.status,
        stdout(o),
        stderr(o)
    );
}

#[test]
fn a_scratch_folder_is_removed_even_when_its_test_panics() {
    if std::env::var_os(KEEP_SCRATCH).is_some() {
        return;
    }
    let (tx, rx) = std::sync::mpsc::channel();
    let failed = std::thread::spawn(move || {
        let dir = Scratch::new("guard");
        dir.write("left.txt", "from a failed test");
        tx.send(dir.path().to_path_buf()).unwrap();
        panic!("a failing test");
    })
    .join();
    assert!(failed.is_err());
    let path = rx.recv().unwrap();
    assert!(!path.exists(), "{} left behind", path.display());
}
