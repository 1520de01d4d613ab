//! Integration tests of `sepiida-log`, one binary (`tests/sepiida_log/`), one module per
//! concern. (The older files beside it predate this layout.)

mod clock;
mod recover;
mod schema;
mod sync;
