//! The `sepiida` binary's integration tests, one test binary (one link of the whole
//! workspace instead of one per file). Each module is one concern; `common` holds the
//! scratch folders and the run-the-binary helpers they share, `fly` a `sepiida fly --sim`
//! on loopback for the ground-station tests.
//!
//! Issue 14: `resume` checks the whole local prefix of a resumed log download (CRC32 over
//! FTP) and survives a `kill -9` of `gcs`; `stock_clients` has pymavlink and MAVProxy list
//! and set parameters, list the mission, list and download logs over LOG_* and MAVLink FTP
//! (ignored tier: they need the pip packages, which `.ci/run` installs).
//!
//! Tests that need real glider files are `#[ignore]`d and run by `.ci/run` with
//! SEPIIDA_GLIDER_DATA set.

mod cli;
mod common;
mod fly;
mod gcs_e2e;
mod gcs_pymavlink;
mod hull_cli;
mod ident;
mod ident_vehicle;
mod log_recover;
mod peer_flood;
mod resume;
mod sitl_cli;
mod sitl_faults;
mod stock_clients;
mod sweep_cli;
