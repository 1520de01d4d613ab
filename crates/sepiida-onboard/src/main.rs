//! `sepiida-onboard`: the program the vehicle runs. The same code as `sepiida fly`, built
//! without the desk tools (no plotting, hull or report code), for the Raspberry Pi.

use std::process::ExitCode;

use clap::Parser;
use sepiida_onboard::{EXIT_STATUS_HELP, FlyArgs, report_exit};

#[derive(Debug, Parser)]
#[command(
    name = "sepiida-onboard",
    version,
    about = "The onboard process of the Sepiida glider: flight software, MAVLink on UDP and \
             the flight log, against the simulated vehicle in real time (--sim) or the \
             vehicle's drivers (--hardware)",
    after_help = EXIT_STATUS_HELP
)]
struct Cli {
    #[command(flatten)]
    fly: FlyArgs,
}

fn main() -> ExitCode {
    report_exit(sepiida_onboard::run(Cli::parse().fly))
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn cli_definition_is_consistent() {
        Cli::command().debug_assert();
    }
}
