//! The two things the process asks of the operating system that the standard library does
//! not offer: an orderly stop on a signal, and a real-time priority for the control loop.
//!
//! SIGINT and SIGTERM ask for an orderly stop: the loop ends at its next cycle, the pump is
//! stopped, the log finished and the summary printed. `systemctl stop` sends SIGTERM, and a
//! vehicle whose process simply died would leave its pump output as it last was.
//!
//! The standard library has no signal API and the workspace pins no crate for it, so this
//! is the C library's `signal(2)`, with a handler that only stores to an atomic (one of the
//! few things a signal handler may safely do).

use std::sync::atomic::{AtomicBool, Ordering};

static STOP: AtomicBool = AtomicBool::new(false);

/// Whether a stop was asked for.
pub fn requested() -> bool {
    STOP.load(Ordering::Relaxed)
}

#[cfg(target_os = "linux")]
pub fn install() {
    use std::ffi::c_int;

    extern "C" fn on_signal(_: c_int) {
        STOP.store(true, Ordering::Relaxed);
    }

    unsafe extern "C" {
        /// `sighandler_t signal(int signum, sighandler_t handler)`; glibc and musl give it
        /// BSD semantics (the handler stays installed, interrupted calls restart).
        fn signal(signum: c_int, handler: extern "C" fn(c_int)) -> usize;
    }
    // The signal numbers Linux uses on every architecture.
    const SIGINT: c_int = 2;
    const SIGTERM: c_int = 15;
    // SAFETY: `signal` is called with valid signal numbers and a handler of the C ABI that
    // only performs an atomic store, which is async-signal-safe. The previous handlers
    // (returned) are the defaults and are not needed.
    unsafe {
        signal(SIGINT, on_signal);
        signal(SIGTERM, on_signal);
    }
}

/// Elsewhere the process stops the default way.
#[cfg(not(target_os = "linux"))]
pub fn install() {}

/// Priority of the control loop under SCHED_FIFO: above every normal process (a compiler, a
/// log rotation), below the kernel's own real-time threads (50 and up). The loop sleeps
/// most of each period, and the kernel's real-time throttling keeps 5 % for the rest.
#[cfg(target_os = "linux")]
const LOOP_PRIORITY: i32 = 10;

/// Put the calling thread under SCHED_FIFO. Without the privilege (CAP_SYS_NICE, or
/// `LimitRTPRIO` in the systemd unit) the loop runs at normal priority; the answer says
/// which, for the summary.
#[cfg(target_os = "linux")]
pub fn realtime_priority() -> String {
    use std::ffi::c_int;

    #[repr(C)]
    struct SchedParam {
        sched_priority: c_int,
    }
    unsafe extern "C" {
        fn sched_setscheduler(pid: c_int, policy: c_int, param: *const SchedParam) -> c_int;
    }
    const SCHED_FIFO: c_int = 1;
    let param = SchedParam {
        sched_priority: LOOP_PRIORITY,
    };
    // SAFETY: `param` is a valid sched_param for the duration of the call; pid 0 is the
    // calling thread, whose scheduling is all this changes.
    let rc = unsafe { sched_setscheduler(0, SCHED_FIFO, &param) };
    if rc == 0 {
        format!("SCHED_FIFO priority {LOOP_PRIORITY}")
    } else {
        format!(
            "normal (SCHED_FIFO refused: {})",
            std::io::Error::last_os_error()
        )
    }
}

#[cfg(not(target_os = "linux"))]
pub fn realtime_priority() -> String {
    "normal".to_string()
}
