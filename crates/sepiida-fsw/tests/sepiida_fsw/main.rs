//! Integration tests of `sepiida-fsw`, one binary (`tests/sepiida_fsw/`), one module per
//! concern.

mod mission_file;
mod record_schema;
