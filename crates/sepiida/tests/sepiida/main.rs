//! Integration tests of the `sepiida` binary, one test binary (`tests/sepiida/`), one module
//! per concern; the built binary is run in scratch folders.

#[path = "../common/mod.rs"]
mod common;

mod log_recover;
mod sitl_faults;
