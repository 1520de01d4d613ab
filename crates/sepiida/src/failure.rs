//! How a command failed, which decides the exit status: the onboard program's vocabulary,
//! shared so that `sepiida fly` and the desk commands exit alike.

pub use sepiida_onboard::failure::{Classify, EXIT_STATUSES, Failure, report_exit};
