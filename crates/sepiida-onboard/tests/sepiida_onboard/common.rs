//! What the onboard tests share: the built binary, and a lock on the machine's cores.

use std::sync::{PoisonError, RwLock, RwLockReadGuard, RwLockWriteGuard};

/// The `sepiida-onboard` binary Cargo built for these tests.
pub const BIN: &str = env!("CARGO_BIN_EXE_sepiida-onboard");

/// Tests that start the onboard process share the cores (read); the flood test, whose
/// failure is a missed control deadline, takes them all (write), so that the other tests of
/// this binary, which the harness runs on parallel threads, cannot cause one.
static CORES: RwLock<()> = RwLock::new(());

/// Hold while the test's process runs, alongside other tests of this kind.
pub fn sharing_the_cores() -> RwLockReadGuard<'static, ()> {
    // A test that panicked while holding the lock leaves nothing to repair.
    CORES.read().unwrap_or_else(PoisonError::into_inner)
}

/// Hold for the whole test: no other process of these tests runs meanwhile.
pub fn the_cores_to_itself() -> RwLockWriteGuard<'static, ()> {
    CORES.write().unwrap_or_else(PoisonError::into_inner)
}
