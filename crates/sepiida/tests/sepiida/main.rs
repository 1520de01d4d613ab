//! Integration tests of the `sepiida` binary in the one-binary layout (new tests go here,
//! one module per concern). Tests that need real glider files are `#[ignore]`d and run by
//! `.ci/run` with SEPIIDA_GLIDER_DATA set.

#[path = "../common/mod.rs"]
mod common;
mod ident;
