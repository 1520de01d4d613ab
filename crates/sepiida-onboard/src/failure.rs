//! How a command failed, which decides the exit status. Shared by the onboard program and
//! the desk commands of the `sepiida` binary, so that both speak one exit-status vocabulary.

use std::process::ExitCode;

/// A failed command: the error to print and the kind of failure.
///
/// The kind is fixed where the error is first seen (loading an input, running, writing),
/// because only there is it known whether the user's input was at fault.
#[derive(Debug)]
pub enum Failure {
    /// An input file or argument is invalid: exit status 2, like clap's own argument errors.
    BadInput(anyhow::Error),
    /// The run, or writing its results, failed: exit status 1.
    Run(anyhow::Error),
}

impl Failure {
    /// The error, with its context chain.
    pub fn error(&self) -> &anyhow::Error {
        match self {
            Failure::BadInput(e) | Failure::Run(e) => e,
        }
    }

    /// The process exit status for this failure.
    pub fn exit_code(&self) -> ExitCode {
        match self {
            Failure::BadInput(_) => ExitCode::from(2),
            Failure::Run(_) => ExitCode::from(1),
        }
    }
}

/// Classify an error where it arises: `.bad_input()?` or `.run_failed()?`.
pub trait Classify<T> {
    /// The error is the user's input: exit status 2.
    fn bad_input(self) -> Result<T, Failure>;
    /// The error happened running or writing: exit status 1.
    fn run_failed(self) -> Result<T, Failure>;
}

impl<T, E: Into<anyhow::Error>> Classify<T> for Result<T, E> {
    fn bad_input(self) -> Result<T, Failure> {
        self.map_err(|e| Failure::BadInput(e.into()))
    }

    fn run_failed(self) -> Result<T, Failure> {
        self.map_err(|e| Failure::Run(e.into()))
    }
}

/// The exit status of a finished command, after printing its error (if any) on stderr as
/// `error: <context>: <cause>`. The one place both binaries turn a result into a status.
pub fn report_exit(result: Result<ExitCode, Failure>) -> ExitCode {
    match result {
        Ok(code) => code,
        Err(failure) => {
            // `{:#}` prints the causes after the context ("vehicle file X: <why>"); a TOML
            // parser message ends in a newline of its own, which would leave a blank line.
            let message = format!("{:#}", failure.error());
            eprintln!("error: {}", message.trim_end());
            failure.exit_code()
        }
    }
}
