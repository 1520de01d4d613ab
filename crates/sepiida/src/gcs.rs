//! `sepiida gcs`: the ground station on the shore, over the MAVLink link to `sepiida fly`.
//!
//! Everything protocol-shaped (framing, signing, the exchanges with their timeouts and
//! retries) is `sepiida-link`'s; this module owns the UDP socket and the wall clock, turns
//! the arguments into exchanges, prints what came back, and maps failures to exit statuses
//! a script can act on: 2 when the vehicle (or this command) refused, 3 when the vehicle
//! did not answer.

mod key;
mod serve;
mod session;
mod show;
mod transfer;

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use anyhow::anyhow;
use clap::{Args, Subcommand};
use sepiida_link::mavlink::dialects::common::MavResult;
use sepiida_link::{Command, GcsError, ParamGet, ParamList, ParamSet, Retry, StatusText};
use sepiida_model::validate::{End, Invalid, check};

use crate::failure::Failure;
use session::{Endpoints, Session};

/// Exit statuses of `gcs`.
pub const EXIT_STATUS_HELP: &str = "\
Exit status:
  0  success
  1  another failure (a file could not be written, a protocol error)
  2  refused: the vehicle said no (the message gives its reason), or a bad argument or
     input file
  3  no answer: the vehicle did not answer within --timeout after --retries tries";

/// No answer from the vehicle.
const EXIT_NO_ANSWER: u8 = 3;

#[derive(Debug, Args)]
pub struct GcsArgs {
    /// The vehicle's address (`sepiida fly` prints it: `listening on ADDR`).
    #[arg(
        long,
        value_name = "ADDR",
        default_value = "127.0.0.1:14555",
        global = true
    )]
    vehicle: String,
    /// Our local address; port 0 takes any free port (the vehicle answers whoever sends).
    #[arg(
        long,
        value_name = "ADDR",
        default_value = "127.0.0.1:0",
        global = true
    )]
    listen: String,
    /// Signing key file (64 hex digits, `gcs key generate`). With the key the vehicle was
    /// started with, parameter sets, commands and uploads are signed; without it the vehicle
    /// refuses them and only answers reads.
    #[arg(long, value_name = "FILE", global = true)]
    key: Option<PathBuf>,
    /// Wait for each answer this long (s) before asking again.
    #[arg(long, value_name = "S", default_value_t = 1.0, global = true)]
    timeout: f64,
    /// Tries before giving up (`status` and `watch` wait --timeout × --retries for the
    /// first heartbeat).
    #[arg(long, value_name = "N", default_value_t = 3, global = true)]
    retries: u32,
    #[command(subcommand)]
    command: GcsCommand,
}

#[derive(Debug, Subcommand)]
enum GcsCommand {
    /// Wait for a heartbeat and print mode, depth, pitch, mass, bladder, battery, sensor
    /// health and link counters.
    Status,
    /// Live view: time, mode, depth, pitch, mass, bladder and the last STATUSTEXT every
    /// 0.5 s (one refreshed line on a terminal, table rows otherwise); STATUSTEXTs print as
    /// they come, aborts marked `!!`.
    Watch {
        /// Stop after this many seconds (default: until interrupted).
        #[arg(long = "for", value_name = "S")]
        for_s: Option<f64>,
    },
    /// The vehicle's parameters: list, get, set.
    #[command(subcommand)]
    Param(ParamCommand),
    /// The mission: upload (checked here first, then by the vehicle), download, start, stop,
    /// abort.
    #[command(subcommand)]
    Mission(MissionCommand),
    /// Flight logs on the vehicle: list, download (resumes a partial file).
    #[command(subcommand)]
    Log(LogCommand),
    /// Signing keys: generate one, show its fingerprint.
    #[command(subcommand)]
    Key(KeyCommand),
    /// The web ground station: keeps the link (and the key) here and serves a page with
    /// live plots, abort, parameters, the mission editor with a shore-side prediction, and
    /// logs (docs/web-gcs.md). Runs until interrupted.
    Serve(serve::ServeArgs),
}

#[derive(Debug, Subcommand)]
enum ParamCommand {
    /// Every parameter with its value, unit and range.
    List,
    /// One parameter's value.
    Get {
        /// Parameter name, e.g. PIT_KP (`sepiida params list` shows them all).
        name: String,
    },
    /// Set a parameter; a refused value prints the vehicle's reason and the value it kept.
    Set {
        /// Parameter name, e.g. PIT_KP.
        name: String,
        /// The new value.
        #[arg(allow_negative_numbers = true)]
        value: f64,
    },
}

#[derive(Debug, Subcommand)]
enum MissionCommand {
    /// Check a mission file here, then upload it; the vehicle checks it again against its
    /// own parameters before loading it.
    Upload {
        /// Mission file (TOML), e.g. missions/pitch-sine-pid.toml.
        file: PathBuf,
        /// Vehicle file for the local check (default: the built-in paper vehicle).
        #[arg(long, value_name = "FILE")]
        vehicle_file: Option<PathBuf>,
        /// Skip the local check and let the vehicle decide.
        #[arg(long)]
        no_local_check: bool,
    },
    /// Download the loaded mission.
    Download {
        /// Write it here instead of to stdout.
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
    },
    /// Start the loaded mission.
    Start,
    /// Stop the mission and hold the actuators (an orderly stop).
    Stop,
    /// Abort: the vehicle recovers to the surface. Cannot be undone.
    Abort,
}

#[derive(Debug, Subcommand)]
enum LogCommand {
    /// The flight logs on the vehicle, with their sizes.
    List,
    /// Download a log and read it back; an existing --out that is the start of the log is
    /// resumed rather than downloaded again.
    Download {
        /// Log name, as `log list` shows it (flight-1.mcap).
        name: String,
        /// Where to write it (default: NAME in the current folder).
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
    },
}

#[derive(Debug, Subcommand)]
enum KeyCommand {
    /// Write a new random key (readable by its owner only); never overwrites a file.
    Generate {
        /// Key file to create.
        file: PathBuf,
    },
    /// Show the key's fingerprint (never the key).
    Show {
        /// Key file.
        file: PathBuf,
    },
}

/// A failed gcs command: the error and the exit status it maps to.
#[derive(Debug)]
pub struct Fail {
    code: u8,
    error: anyhow::Error,
}

impl Fail {
    fn new(code: u8, error: impl Into<anyhow::Error>) -> Self {
        Self {
            code,
            error: error.into(),
        }
    }

    /// The vehicle refused, or the input is bad: 2.
    pub fn bad_input(error: impl Into<anyhow::Error>) -> Self {
        Self::new(2, error)
    }

    /// The vehicle did not answer: 3.
    pub fn no_answer(error: impl Into<anyhow::Error>) -> Self {
        Self::new(EXIT_NO_ANSWER, error)
    }

    /// Anything else: 1.
    pub fn other(error: impl Into<anyhow::Error>) -> Self {
        Self::new(1, error)
    }

    /// An exchange's failure, by kind.
    pub fn link(e: GcsError) -> Self {
        match e {
            GcsError::NoAnswer { .. } => Self::no_answer(e),
            GcsError::Refused { .. }
            | GcsError::CommandRefused { .. }
            | GcsError::FtpRefused { .. }
            | GcsError::ParamRefused { .. } => Self::bad_input(e),
            GcsError::Protocol(_) => Self::other(e),
        }
    }

    fn context(self, c: String) -> Self {
        Self {
            code: self.code,
            error: self.error.context(c),
        }
    }
}

pub fn run(a: GcsArgs) -> Result<ExitCode, Failure> {
    match dispatch(a) {
        Ok(()) => Ok(ExitCode::SUCCESS),
        Err(f) if f.code == EXIT_NO_ANSWER => Err(Failure::NoAnswer(f.error)),
        Err(f) if f.code == 2 => Err(Failure::BadInput(f.error)),
        Err(f) => Err(Failure::Run(f.error)),
    }
}

fn dispatch(a: GcsArgs) -> Result<(), Fail> {
    let seconds = |option: &str, v: f64| {
        check(option, v, End::Open(0.0), End::Open(f64::INFINITY), "s").map_err(Fail::bad_input)
    };
    seconds("--timeout", a.timeout)?;
    if a.retries == 0 {
        return Err(Fail::bad_input(
            Invalid::new("--retries", 0, "at least 1").because("at least one try"),
        ));
    }
    let ep = Endpoints {
        vehicle: a.vehicle,
        listen: a.listen,
        key: a.key,
        retry: Retry {
            timeout_s: a.timeout,
            attempts: a.retries,
        },
    };
    match a.command {
        // Keys are local files: no socket.
        GcsCommand::Key(KeyCommand::Generate { file }) => key::generate(&file),
        GcsCommand::Key(KeyCommand::Show { file }) => key::show(&file),
        GcsCommand::Status => status(&ep),
        GcsCommand::Watch { for_s } => watch(&ep, for_s),
        GcsCommand::Param(p) => param(&ep, p),
        GcsCommand::Mission(MissionCommand::Upload {
            file,
            vehicle_file,
            no_local_check,
        }) => transfer::mission_upload(&ep, &file, vehicle_file.as_deref(), !no_local_check),
        GcsCommand::Mission(MissionCommand::Download { out }) => {
            transfer::mission_download(&ep, out.as_deref())
        }
        GcsCommand::Mission(MissionCommand::Start) => command(&ep, Action::Start),
        GcsCommand::Mission(MissionCommand::Stop) => command(&ep, Action::Stop),
        GcsCommand::Mission(MissionCommand::Abort) => command(&ep, Action::Abort),
        GcsCommand::Log(LogCommand::List) => transfer::log_list(&ep),
        GcsCommand::Log(LogCommand::Download { name, out }) => {
            transfer::log_download(&ep, &name, out.as_deref())
        }
        GcsCommand::Serve(a) => serve::run(&ep, a),
    }
}

fn status(ep: &Endpoints) -> Result<(), Fail> {
    let mut s = Session::open(ep)?;
    let window = s.heartbeat_window_s();
    s.wait_heartbeat(window)?;
    // The streams run at 1–10 Hz: a little longer brings SYS_STATUS and the named values
    // that came after the heartbeat.
    let until = s.now() + 1.2;
    while s.now() < until && !show::view_is_full(s.view()) {
        s.listen(Duration::from_millis(50));
    }
    print!("{}", show::status(&s));
    Ok(())
}

fn watch(ep: &Endpoints, for_s: Option<f64>) -> Result<(), Fail> {
    if let Some(f) = for_s {
        check("--for", f, End::Open(0.0), End::Open(f64::INFINITY), "s")
            .map_err(Fail::bad_input)?;
    }
    let mut s = Session::open(ep)?;
    let window = s.heartbeat_window_s();
    s.wait_heartbeat(window)?;
    let started = s.now();
    let mut screen = show::Watch::new();
    let mut last: Option<StatusText> = s.view().texts.back().cloned();
    let mut next_row = started;
    loop {
        let now = s.now();
        for t in s.take_texts() {
            screen.text(&t, s.extra.vehicle_time_s);
            last = Some(t);
        }
        if now >= next_row {
            let silent_s = s.view().last_heartbeat_s.map_or(f64::INFINITY, |h| now - h);
            screen.row(s.view(), &s.extra, last.as_ref(), silent_s > window);
            next_row += 0.5;
        }
        if for_s.is_some_and(|f| now - started >= f) {
            break;
        }
        s.listen(Duration::from_millis(50));
    }
    screen.finish();
    Ok(())
}

fn param(ep: &Endpoints, p: ParamCommand) -> Result<(), Fail> {
    let mut s = Session::open(ep)?;
    let target = s.target();
    match p {
        ParamCommand::List => {
            let list = s
                .run(&mut ParamList::new(target, s.retry))
                .map_err(Fail::link)?;
            print!("{}", show::param_table(&list));
        }
        ParamCommand::Get { name } => {
            let e = s
                .run(&mut ParamGet::by_name(target, &name, s.retry))
                .map_err(Fail::link)?;
            println!("{} = {}", e.name, e.value);
        }
        ParamCommand::Set { name, value } => {
            // The value before, to show what changed; a vehicle that does not know the name
            // says so here already.
            let before = s
                .run(&mut ParamGet::by_name(target, &name, s.retry))
                .map_err(Fail::link)?;
            let result = s.run(&mut ParamSet::new(target, &name, value, s.retry));
            let texts = s.take_texts();
            match result {
                Ok(v) => println!("{name} = {v} (was {})", before.value),
                Err(GcsError::ParamRefused {
                    current, reason, ..
                }) => {
                    let kept = current.unwrap_or(before.value);
                    let why = with_vehicle_texts(reason.as_deref(), kept, &texts, s.signing);
                    return Err(Fail::bad_input(anyhow!(
                        "{name} not set to {value}: {why}; it stays {kept}"
                    )));
                }
                Err(e) => return Err(Fail::link(e)),
            }
        }
    }
    Ok(())
}

/// The vehicle's reason, with the STATUSTEXT errors that came with the refusal when the
/// reason itself says nothing (an unsigned set is refused by a text that does not name the
/// parameter).
fn with_vehicle_texts(
    reason: Option<&str>,
    kept: f64,
    texts: &[StatusText],
    signing: bool,
) -> String {
    let extra: Vec<&str> = texts
        .iter()
        .filter(|t| t.is_error() && reason.is_none_or(|r| !r.contains(&t.text)))
        .map(|t| t.text.as_str())
        .collect();
    let mut why = reason.map_or_else(|| format!("the vehicle kept {kept}"), str::to_string);
    if !extra.is_empty() {
        why = format!("{why} ({})", extra.join("; "));
    }
    if !signing && reason.is_none() && extra.is_empty() {
        why.push_str(" (if the vehicle was started with --key, pass the same --key)");
    }
    why
}

#[derive(Debug, Clone, Copy)]
enum Action {
    Start,
    Stop,
    Abort,
}

fn command(ep: &Endpoints, action: Action) -> Result<(), Fail> {
    let mut s = Session::open(ep)?;
    let target = s.target();
    let (mut exchange, done, what) = match action {
        Action::Start => (
            Command::start_mission(target, s.retry),
            "mission started",
            "mission start",
        ),
        Action::Stop => (
            Command::stop_mission(target, s.retry),
            "mission stopped: the vehicle holds its actuators",
            "mission stop",
        ),
        Action::Abort => (
            Command::abort(target, s.retry),
            "abort accepted: the vehicle is recovering to the surface",
            "abort",
        ),
    };
    let result = s.run(&mut exchange);
    let texts = s.take_texts();
    match result {
        Ok(()) => {
            println!("{done}");
            // What the vehicle said about it (the abort's reason, the first step).
            for t in texts.iter().filter(|t| !t.is_error()) {
                println!("vehicle: {}", t.text);
            }
            Ok(())
        }
        Err(GcsError::CommandRefused {
            what: w,
            result: MavResult::MAV_RESULT_DENIED,
            reason: None,
        }) if !s.signing => {
            // The vehicle says why once every 5 s; a refusal without a reason from a
            // vehicle that answers is most often one that wants signed commands.
            Err(Fail::bad_input(anyhow!(
                "{w} refused: MAV_RESULT_DENIED (if the vehicle was started with --key, pass \
                 the same --key)"
            ))
            .context(format!("{what} on {}", s.vehicle)))
        }
        Err(e) => Err(Fail::link(e).context(format!("{what} on {}", s.vehicle))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sepiida_link::mavlink::dialects::common::MavSeverity;

    fn text(sev: MavSeverity, t: &str) -> StatusText {
        StatusText {
            severity: sev,
            text: t.into(),
            t_s: 0.0,
        }
    }

    #[test]
    fn refused_set_without_reason_names_the_signing_text() {
        let texts = [text(
            MavSeverity::MAV_SEVERITY_ERROR,
            "signing required: unsigned PARAM_SET refused",
        )];
        let why = with_vehicle_texts(None, 0.3, &texts, false);
        assert!(why.contains("signing required"), "{why}");
    }

    #[test]
    fn refused_set_without_any_text_hints_at_the_key() {
        let why = with_vehicle_texts(None, 0.3, &[], false);
        assert!(why.contains("--key"), "{why}");
    }

    #[test]
    fn a_reason_is_not_repeated() {
        let r = "`PIT_KP` = 9 is not allowed: [0, 2]";
        let texts = [text(MavSeverity::MAV_SEVERITY_ERROR, r)];
        assert_eq!(with_vehicle_texts(Some(r), 9.0, &texts, false), r);
    }

    #[test]
    fn exchange_failures_map_to_exit_statuses() {
        let no = GcsError::NoAnswer {
            what: "x".into(),
            attempts: 3,
            timeout_s: 1.0,
        };
        assert_eq!(Fail::link(no).code, 3);
        let refused = GcsError::Refused {
            what: "x".into(),
            reason: "y".into(),
        };
        assert_eq!(Fail::link(refused).code, 2);
        let denied = GcsError::CommandRefused {
            what: "x".into(),
            result: MavResult::MAV_RESULT_DENIED,
            reason: None,
        };
        assert_eq!(Fail::link(denied).code, 2);
        assert_eq!(Fail::link(GcsError::Protocol("z".into())).code, 1);
    }
}
