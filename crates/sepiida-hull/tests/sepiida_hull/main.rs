//! The hull crate's published and analytic cases, one test binary (tests/<crate>/main.rs).

mod collapse;
mod fit_sweep;
mod published_cases;
mod remus;
