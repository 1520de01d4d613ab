//! `sepiida-onboard`'s integration tests, one test binary: the built program under a flood
//! of datagrams, and every way `--hardware` refuses to start on a machine that is not the
//! vehicle. `common` holds the binary's path and the lock that gives the flood the machine's
//! cores to itself.
//!
//! Issue 14: `sepiida-onboard --sim` as a process, attacked over loopback UDP
//! (`packed_flood`: datagrams packed with requests from several ports; `replay_after_kill`: a
//! signed command replayed after a `kill -9` and restart). `vehicle` starts one and reads
//! its summary. Each test starts its own vehicle and lasts a few seconds.

mod common;
mod fly_flood;
mod fly_hardware;
mod host_pause;
mod packed_flood;
mod replay_after_kill;
mod vehicle;
