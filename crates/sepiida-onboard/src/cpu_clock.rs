//! The control loop's thread CPU time: what the loop's own work costs, whatever else the host
//! runs.
//!
//! Wall-clock time cannot tell the loop's work from the host's: a cycle that the kernel
//! preempted for a compiler takes as long on the wall clock as one that did too much. The
//! CPU time of the loop's thread counts only what the thread ran, so "the loop's own work
//! took more than a period" is a property of the program, on a busy machine as on an idle
//! one.
//!
//! The thread's clock also counts what is not the loop's work: on a kernel built without
//! `CONFIG_IRQ_TIME_ACCOUNTING` (common, and the case on the CI machines) interrupt and
//! softirq work is charged to whichever thread was running, and under a flood on a loaded
//! machine the clock was seen to advance 128 ms in one period whose measured work took 5 ms
//! (where, exactly, the loop's code does not decide). So the loop reads the clock around
//! its own work only (each datagram's handling, each cycle) and adds those up; the thread's
//! whole CPU time per period is reported beside it. The standard library has no thread clock; this is the
//! C library's `clock_gettime(CLOCK_THREAD_CPUTIME_ID)`.

use std::time::Duration;

/// CPU time the calling thread has used since it started, in user space and in the kernel
/// (including interrupt work the kernel charged to it).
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

    #[test]
    fn computing_advances_the_thread_clock_and_sleeping_does_not() {
        let cpu0 = thread_cpu_time();
        // Compute until 40 ms of this thread's CPU time have gone, however busy the host is
        // (the clock is read between batches).
        let mut x = 0u64;
        while thread_cpu_time() - cpu0 < Duration::from_millis(40) {
            for i in 0..100_000u64 {
                x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(i);
            }
            std::hint::black_box(x);
        }
        let cpu1 = thread_cpu_time();
        assert!(cpu1 - cpu0 >= Duration::from_millis(40));
        std::thread::sleep(Duration::from_millis(50));
        // A sleep costs a few microseconds of CPU for the system calls, never its length.
        let slept = thread_cpu_time() - cpu1;
        assert!(slept < Duration::from_millis(5), "{slept:?}");
    }
}
