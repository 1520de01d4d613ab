//! The control loop's thread CPU time: what the loop's own work costs, whatever else the host
//! runs.
//!
//! Wall-clock time cannot tell the loop's work from the host's: a cycle that the kernel
//! preempted for a compiler takes as long on the wall clock as one that did too much. The
//! CPU time of the loop's thread counts only what the thread ran, so "the loop's own work
//! took more than a period" is a property of the program, on a busy machine as on an idle
//! one.
//!
//! Two clocks, because the kernel's share is not all ours: on a kernel built without
//! `CONFIG_IRQ_TIME_ACCOUNTING` (common, and the case on the CI machines), interrupt and
//! softirq work is charged to whichever thread was running, and under a UDP flood that is
//! the network stack delivering the flood, often while the loop's real-time thread holds the
//! CPU (92 ms of it in one period was seen so). The user-space time is the loop's own
//! computation alone: [`thread_user_time`] is what decides whether an overrun was the
//! loop's; [`thread_cpu_time`] (user and kernel) is reported beside it. The standard library
//! has neither clock; these are the C library's `clock_gettime(CLOCK_THREAD_CPUTIME_ID)` and
//! `getrusage(RUSAGE_THREAD)`.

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

/// CPU time the calling thread has used in user space since it started: its own
/// computation. (The kernel splits the thread's exact run time between user and kernel in
/// proportion to the timer ticks that found it in each, so this is exact in sum and right
/// to a tick or so in its share; a period is several ticks long.)
#[cfg(target_os = "linux")]
pub fn thread_user_time() -> Duration {
    use std::ffi::{c_int, c_long};

    /// `struct timeval`: `time_t` and `suseconds_t` are the C `long` on these ABIs.
    #[repr(C)]
    #[derive(Clone, Copy)]
    struct Timeval {
        tv_sec: c_long,
        tv_usec: c_long,
    }
    /// `struct rusage`: the user and system times, then fourteen `long` counters.
    #[repr(C)]
    struct Rusage {
        ru_utime: Timeval,
        ru_stime: Timeval,
        counters: [c_long; 14],
    }
    unsafe extern "C" {
        fn getrusage(who: c_int, usage: *mut Rusage) -> c_int;
    }
    /// Linux's `who` for the calling thread alone.
    const RUSAGE_THREAD: c_int = 1;
    let zero = Timeval {
        tv_sec: 0,
        tv_usec: 0,
    };
    let mut usage = Rusage {
        ru_utime: zero,
        ru_stime: zero,
        counters: [0; 14],
    };
    // SAFETY: `usage` is a valid, writable `struct rusage` for the duration of the call, and
    // RUSAGE_THREAD is a `who` Linux has had since 2.6.26.
    let rc = unsafe { getrusage(RUSAGE_THREAD, &mut usage) };
    if rc != 0 {
        return Duration::ZERO;
    }
    let t = usage.ru_utime;
    Duration::new(
        u64::try_from(t.tv_sec).unwrap_or(0),
        u32::try_from(t.tv_usec).unwrap_or(0).saturating_mul(1000),
    )
}

/// Elsewhere there is no thread clock to read: every overrun is then put down to the host.
#[cfg(not(target_os = "linux"))]
pub fn thread_cpu_time() -> Duration {
    Duration::ZERO
}

/// Elsewhere there is no thread clock to read: every overrun is then put down to the host.
#[cfg(not(target_os = "linux"))]
pub fn thread_user_time() -> Duration {
    Duration::ZERO
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spinning_advances_the_thread_clocks_and_sleeping_does_not() {
        let (cpu0, user0) = (thread_cpu_time(), thread_user_time());
        // Compute until 40 ms of this thread's CPU time have gone, however busy the host is
        // (the clock is read between batches: reading it is a system call).
        let mut x = 0u64;
        while thread_cpu_time() - cpu0 < Duration::from_millis(40) {
            for i in 0..100_000u64 {
                x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(i);
            }
            std::hint::black_box(x);
        }
        let (cpu1, user1) = (thread_cpu_time(), thread_user_time());
        assert!(cpu1 - cpu0 >= Duration::from_millis(40));
        // Computation is user time.
        assert!(
            user1 - user0 >= Duration::from_millis(20),
            "{:?}",
            user1 - user0
        );
        assert!(user1 - user0 <= cpu1 - cpu0 + Duration::from_millis(10));
        std::thread::sleep(Duration::from_millis(50));
        let (cpu2, user2) = (thread_cpu_time(), thread_user_time());
        // A sleep costs a few microseconds of CPU for the system calls, never its length.
        assert!(cpu2 - cpu1 < Duration::from_millis(5), "{:?}", cpu2 - cpu1);
        assert!(
            user2 - user1 < Duration::from_millis(5),
            "{:?}",
            user2 - user1
        );
    }
}
