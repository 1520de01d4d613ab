//! Reading the vehicle file, with errors that start with the file's path.
//!
//! The model's messages already name the key, the value and the allowed range; what it
//! cannot know is which file the text came from, so every error here is wrapped in
//! "vehicle file PATH". Shared by the onboard program and every desk command.

use std::fs;
use std::path::Path;

use anyhow::Context;
use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle};

use crate::failure::{Classify, Failure};

/// Where an input came from, for the summary and for error messages.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Origin(pub String);

impl std::fmt::Display for Origin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// The vehicle in `path`, or the built-in paper vehicle when there is none.
pub fn load_vehicle(path: Option<&Path>) -> Result<(Vehicle, Origin), Failure> {
    let Some(path) = path else {
        let origin = Origin("built-in paper vehicle, vehicles/sepiida.toml".into());
        let vehicle = Vehicle::from_toml_str(PAPER_VEHICLE_TOML)
            .with_context(|| origin.0.clone())
            .run_failed()?; // not the user's input: a broken build
        return Ok((vehicle, origin));
    };
    let what = format!("vehicle file {}", path.display());
    let text = read(path).with_context(|| what.clone()).bad_input()?;
    let vehicle = Vehicle::from_toml_str(&text)
        .with_context(|| what.clone())
        .bad_input()?;
    Ok((vehicle, Origin(path.display().to_string())))
}

/// The text of `path`, with the error every "cannot read" in the program uses.
pub fn read(path: &Path) -> anyhow::Result<String> {
    fs::read_to_string(path).context("cannot read the file")
}
