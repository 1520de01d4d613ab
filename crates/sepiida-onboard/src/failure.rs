//! Why a command's exit status is not 0. Shared by the onboard program and the desk
//! commands of the `sepiida` binary, so that both speak one exit-status vocabulary, listed
//! once here ([`EXIT_STATUSES`]) and in the README.

use std::process::ExitCode;

/// Every exit status of both binaries, as `--help` prints it. A status other than 0 always
/// ends with a last line on stderr that says which one it is and why ([`report_exit`]).
pub const EXIT_STATUSES: &str = "\
Exit status:
  0  success
  1  the run, or writing its results, failed
  2  an input file or argument is invalid (gcs: or the vehicle refused the request)
  3  trim: the glide exists but this vehicle cannot fly it;
     gcs: the vehicle did not answer within --timeout after --retries tries
  4  sitl: the run worked but the mission did not complete (aborted, or the time cap came
     first)";

/// A command that did not succeed: what to print and the exit status it maps to.
///
/// The kind is fixed where the failure is first seen (loading an input, running, writing),
/// because only there is it known whether the user's input was at fault.
#[derive(Debug)]
pub enum Failure {
    /// An input file or argument is invalid: exit status 2, like clap's own argument errors.
    BadInput(anyhow::Error),
    /// The run, or writing its results, failed: exit status 1.
    Run(anyhow::Error),
    /// (gcs) The vehicle did not answer: exit status 3.
    NoAnswer(anyhow::Error),
    /// (trim) The glide exists but this vehicle cannot fly it: exit status 3. The report
    /// already printed says why; this is its one-line reason.
    NotFlyable(String),
    /// (sitl) The run worked but the mission did not complete: exit status 4, with how it
    /// ended (the abort reason, or the time cap).
    MissionIncomplete(String),
}

impl Failure {
    /// The error, with its context chain, for the failures that are errors.
    pub fn error(&self) -> Option<&anyhow::Error> {
        match self {
            Failure::BadInput(e) | Failure::Run(e) | Failure::NoAnswer(e) => Some(e),
            Failure::NotFlyable(_) | Failure::MissionIncomplete(_) => None,
        }
    }

    /// The process exit status.
    pub fn status(&self) -> u8 {
        match self {
            Failure::Run(_) => 1,
            Failure::BadInput(_) => 2,
            Failure::NoAnswer(_) | Failure::NotFlyable(_) => 3,
            Failure::MissionIncomplete(_) => 4,
        }
    }

    /// The process exit status, for `main`.
    pub fn exit_code(&self) -> ExitCode {
        ExitCode::from(self.status())
    }

    /// The last line on stderr: `exit status N: why`.
    pub fn status_line(&self) -> String {
        let why = match self {
            Failure::Run(_) => "the run, or writing its results, failed (the error above)",
            Failure::BadInput(_) => "an input file or argument is invalid (the error above)",
            Failure::NoAnswer(_) => "the vehicle did not answer",
            Failure::NotFlyable(why) => {
                return format!("exit status 3: the vehicle cannot fly this glide: {why}");
            }
            Failure::MissionIncomplete(why) => {
                return format!("exit status 4: the mission did not complete: {why}");
            }
        };
        format!("exit status {}: {why}", self.status())
    }
}

/// The error with its causes (`context: cause`), or the reason of a status that is not an
/// error.
impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::BadInput(e) | Failure::Run(e) | Failure::NoAnswer(e) => write!(f, "{e:#}"),
            Failure::NotFlyable(why) => write!(f, "the vehicle cannot fly this glide: {why}"),
            Failure::MissionIncomplete(why) => write!(f, "the mission did not complete: {why}"),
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

/// The exit status of a finished command, after printing on stderr, when it did not
/// succeed, its error (`error: <context>: <cause>`) and then the status line
/// ([`Failure::status_line`]). The one place both binaries turn a result into a status.
pub fn report_exit(result: Result<ExitCode, Failure>) -> ExitCode {
    match result {
        Ok(code) => code,
        Err(failure) => {
            eprint!("{}", stderr_text(&failure));
            failure.exit_code()
        }
    }
}

/// What [`report_exit`] prints for `failure`.
fn stderr_text(failure: &Failure) -> String {
    let mut text = String::new();
    if let Some(e) = failure.error() {
        // `{:#}` prints the causes after the context ("vehicle file X: <why>"); a TOML
        // parser message ends in a newline of its own, which would leave a blank line.
        let message = format!("{e:#}");
        text.push_str(&format!("error: {}\n", message.trim_end()));
    }
    text.push_str(&failure.status_line());
    text.push('\n');
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_failure_ends_with_its_status_and_why() {
        let cases = [
            (Failure::Run(anyhow::anyhow!("disk full")), 1, "failed"),
            (Failure::BadInput(anyhow::anyhow!("bad key")), 2, "invalid"),
            (
                Failure::NoAnswer(anyhow::anyhow!("timeout")),
                3,
                "did not answer",
            ),
            (
                Failure::NotFlyable("stroke".into()),
                3,
                "cannot fly this glide: stroke",
            ),
            (
                Failure::MissionIncomplete("aborted: LEAK".into()),
                4,
                "did not complete: aborted: LEAK",
            ),
        ];
        for (failure, status, why) in cases {
            let text = stderr_text(&failure);
            let last = text.lines().last().unwrap();
            assert!(
                last.starts_with(&format!("exit status {status}: ")),
                "{text}"
            );
            assert!(last.contains(why), "{text}");
            assert_eq!(failure.status(), status);
            // Every status this program uses is listed in --help.
            assert!(EXIT_STATUSES.contains(&format!("  {status}  ")), "{status}");
        }
        let text = stderr_text(&Failure::BadInput(anyhow::anyhow!("vehicle file x: bad\n")));
        assert_eq!(
            text,
            "error: vehicle file x: bad\n\
             exit status 2: an input file or argument is invalid (the error above)\n"
        );
    }
}
