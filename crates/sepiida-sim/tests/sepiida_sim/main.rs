//! Integration tests of `sepiida-sim`, one binary (`tests/sepiida_sim/`), one module per
//! concern.

mod fault_table;
