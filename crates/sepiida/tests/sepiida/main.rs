//! The `sepiida` binary's integration tests, one test binary (one link of the whole
//! workspace instead of one per file). Each module is one concern; `common` holds the
//! scratch folders and the run-the-binary helpers they share. Tests that need outside
//! programs or real glider files are `#[ignore]`d and run by `.ci/run`.

mod cli;
mod common;
mod gcs_e2e;
mod gcs_pymavlink;
mod hull_cli;
mod ident;
mod sitl_cli;
