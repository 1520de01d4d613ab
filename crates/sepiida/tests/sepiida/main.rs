//! The `sepiida` binary's integration tests, one test binary (one link of the whole
//! workspace instead of one per file). Each module is one concern; `common` holds the
//! scratch folders and the run-the-binary helpers they share.

mod cli;
mod common;
mod gcs_e2e;
mod gcs_pymavlink;
mod hull_cli;
mod sitl_cli;
mod sweep_cli;
