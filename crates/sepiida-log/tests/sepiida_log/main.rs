//! Integration tests of `sepiida-log`, one binary (`tests/sepiida_log/`), one module per
//! concern.

mod clock;
mod durability;
mod recover;
mod roundtrip;
mod schema;
mod sync;
mod truncation;
