//! Integration tests of sepiida-sim added with issue 10 (one test binary; the older test
//! files beside this folder are being moved into it).

mod run_loop;
