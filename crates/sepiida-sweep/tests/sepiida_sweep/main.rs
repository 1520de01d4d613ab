//! `sepiida-sweep`'s integration tests, one test binary: determinism across threads and
//! shards, the sampling methods, metrics against a direct run, failing members, spec errors.

mod common;
mod determinism;
mod methods;
mod metrics;
mod series;
mod spec_errors;
