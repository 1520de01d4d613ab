//! `sepiida-onboard`'s integration tests, one test binary: the built program under a flood
//! of datagrams, and every way `--hardware` refuses to start on a machine that is not the
//! vehicle. `common` holds the binary's path and the lock that gives the flood the machine's
//! cores to itself.

mod common;
mod fly_flood;
mod fly_hardware;
