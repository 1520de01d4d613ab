//! Reading the vehicle and scenario files, with errors that start with the file's path.
//!
//! The libraries' messages already name the key, the value and the allowed range; what they
//! cannot know is which file the text came from, so every error here is wrapped in
//! "vehicle file PATH" or "scenario file PATH".

use std::path::Path;

use anyhow::Context;
use sepiida_model::Vehicle;
use sepiida_sim::{Scenario, paper_scenarios};

use crate::failure::{Classify, Failure};
// The vehicle loader is the onboard program's too; one copy, in the onboard crate.
use sepiida_onboard::vehicle_file::read;
pub use sepiida_onboard::vehicle_file::{Origin, load_vehicle};

/// The scenario in `path`, validated against `vehicle`: the file when there is one, else
/// the built-in paper scenario of that name (`fig18-mass-steps`, `fig18-mass-steps.toml`,
/// or a prefix naming one, `fig18`); with no `path`, the built-in Fig. 15 staircase.
pub fn load_scenario(
    path: Option<&Path>,
    vehicle: &Vehicle,
) -> Result<(Scenario, Origin), Failure> {
    let Some(path) = path else {
        return load_builtin(DEFAULT_SCENARIO, paper_scenarios::FIG15, vehicle);
    };
    // A file wins over a built-in of the same name, so that a scenario the user wrote is
    // never silently replaced by ours.
    if !path.is_file()
        && let Some((file, text)) = builtin_named(path)
    {
        return load_builtin(file, text, vehicle);
    }
    let what = format!("scenario file {}", path.display());
    let names = builtin_names().join(", ");
    let text = match read(path) {
        Ok(text) => text,
        Err(e) if names_no_file(path) => {
            // A bare word is a name, not a file: say that no scenario has it.
            return Err(anyhow::anyhow!(
                "scenario {}: no built-in scenario of that name and no file of that name \
                 ({e})\nhint: the built-in names are {names} (`sepiida scenarios` lists them)",
                path.display()
            ))
            .bad_input();
        }
        Err(e) => {
            // The hint goes on a line of its own after the whole message, so that the error
            // still reads as every other "cannot read" does.
            let e = e.context(what);
            return Err(anyhow::anyhow!(
                "{e:#}\nhint: not a built-in scenario name either; those are {names} \
                 (`sepiida scenarios` lists them)"
            ))
            .bad_input();
        }
    };
    let scenario = match Scenario::from_toml_str(&text, vehicle) {
        Ok(scenario) => scenario,
        Err(e) if is_mission(&text) => {
            let e = anyhow::Error::new(e).context(what);
            return Err(anyhow::anyhow!(
                "{:#}\nhint: this is a mission for the flight software, not a scenario: fly \
                 it with `sepiida sitl {}`",
                e,
                path.display()
            ))
            .bad_input();
        }
        Err(e) => return Err(anyhow::Error::new(e).context(what)).bad_input(),
    };
    Ok((scenario, Origin(path.display().to_string())))
}

/// A mission file has a `[mission]` table; a scenario never does.
fn is_mission(text: &str) -> bool {
    text.lines().any(|l| l.trim() == "[mission]")
}

/// `path` can only have been meant as a scenario name: one word, no folder, no extension.
fn names_no_file(path: &Path) -> bool {
    path.to_str()
        .is_some_and(|p| !p.contains(std::path::is_separator) && Path::new(p).extension().is_none())
}

/// The file name of the scenario `sepiida simulate` runs without an argument.
const DEFAULT_SCENARIO: &str = "fig15-pwm-staircase.toml";

/// The built-in scenario `path` names: a bare name, with or without `.toml`. A path with
/// a folder in it names a file, never a built-in.
fn builtin_named(path: &Path) -> Option<(&'static str, &'static str)> {
    let name = path
        .to_str()
        .filter(|n| !n.contains(std::path::is_separator))?;
    let exact = paper_scenarios::ALL
        .into_iter()
        .find(|(file, _)| *file == name || file.strip_suffix(".toml") == Some(name));
    // `fig15` for `fig15-pwm-staircase`: a prefix up to a '-' that names exactly one.
    exact.or_else(|| {
        let prefix = format!("{name}-");
        let mut matching = paper_scenarios::ALL
            .into_iter()
            .filter(|(file, _)| file.starts_with(&prefix));
        match (matching.next(), matching.next()) {
            (Some(one), None) => Some(one),
            _ => None,
        }
    })
}

/// The names `sepiida simulate NAME` accepts, without `.toml`.
fn builtin_names() -> Vec<&'static str> {
    paper_scenarios::ALL
        .iter()
        .map(|(file, _)| file.strip_suffix(".toml").unwrap_or(file))
        .collect()
}

fn load_builtin(file: &str, text: &str, vehicle: &Vehicle) -> Result<(Scenario, Origin), Failure> {
    let origin = Origin(format!("built-in scenarios/paper/{file}"));
    // A vehicle file given with --vehicle can make a built-in scenario invalid (a
    // different PWM range, no bottom-heaviness): that is the user's input at fault.
    let scenario = Scenario::from_toml_str(text, vehicle)
        .with_context(|| format!("{origin} on vehicle {}", vehicle.name))
        .bad_input()?;
    Ok((scenario, origin))
}
