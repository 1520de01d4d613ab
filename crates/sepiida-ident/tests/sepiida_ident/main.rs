//! Integration tests of `sepiida-ident`: the least-squares core on synthetic problems, and
//! the glider flight models on synthetic dives. Tests that need the real glider files are
//! `#[ignore]`d and run by `.ci/run` with SEPIIDA_GLIDER_DATA set.

mod common;
mod core_lm;
mod glider_synthetic;
mod vehicle_sitl;
