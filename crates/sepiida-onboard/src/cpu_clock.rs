//! The control loop's thread CPU time: what the loop's own work costs, whatever else the host
//! runs.
//!
//! Wall-clock time cannot tell the loop's work from the host's: a cycle that the kernel
//! preempted for a compiler takes as long on the wall clock as one that did too much. The
//! CPU time of the loop's thread counts only what the thread itself ran, so "the loop's own
//! work took more than a period" is a property of the program, true or false on a busy
//! machine as on an idle one. The standard library has no thread CPU clock; this is the C
//! library's `clock_gettime(CLOCK_THREAD_CPUTIME_ID)`.

use std::time::Duration;

/// CPU time the calling thread has used since it started.
#[cfg(target_os = "linux")]
pub fn thread_cpu_time() -> Duration {
    use std::ffi::{c_int, c_long};

    /// `struct timespec` as `clock_gettime` fills it: `time_t` and `long` are both the C
    /// `long` on the Linux ABIs this program is built for (x86_64, and the Pi's 32-bit ARM,
    /// whose `clock_gettime` symbol keeps the 32-bit `time_t`).
    #[repr(C)]
    struct Timespec {
        tv_sec: c_long,
        tv_nsec: c_long,
    }
    unsafe extern "C" {
        fn clock_gettime(clock: c_int, tp: *mut Timespec) -> c_int;
    }
    /// The clock id Linux gives the calling thread's CPU time on every architecture.
    const CLOCK_THREAD_CPUTIME_ID: c_int = 3;
    let mut ts = Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec for the duration of the call, and the clock
    // id is one Linux always has.
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return Duration::ZERO;
    }
    Duration::new(
        u64::try_from(ts.tv_sec).unwrap_or(0),
        u32::try_from(ts.tv_nsec).unwrap_or(0),
    )
}

/// Elsewhere there is no thread clock to read: every overrun is then put down to the host.
#[cfg(not(target_os = "linux"))]
pub fn thread_cpu_time() -> Duration {
    Duration::ZERO
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Instant;

    #[test]
    fn spinning_advances_the_thread_clock_and_sleeping_does_not() {
        let before = thread_cpu_time();
        let start = Instant::now();
        // Spin until 20 ms of this thread's CPU time have gone, however busy the host is.
        while thread_cpu_time() - before < Duration::from_millis(20) {
            std::hint::black_box(start.elapsed());
        }
        let spun = thread_cpu_time() - before;
        assert!(spun >= Duration::from_millis(20), "{spun:?}");
        let mark = thread_cpu_time();
        std::thread::sleep(Duration::from_millis(50));
        let slept = thread_cpu_time() - mark;
        // A sleep costs a few microseconds of CPU for the system calls, never its length.
        assert!(slept < Duration::from_millis(5), "{slept:?}");
    }
}
