//! The inputs of `sitl` and `mission check`: parameters (a file, then `--param` sets on
//! top) and the mission, validated against the vehicle and those parameters, every error
//! naming the file or the argument it came from.

use std::fs;
use std::path::Path;

use anyhow::{Context, anyhow};
use sepiida_fsw::Mission;
use sepiida_fsw::params::Registry;
use sepiida_model::Vehicle;
use sepiida_model::validate::{Invalid, quoted};

use crate::failure::{Classify, Failure};
use sepiida_onboard::params_file;

/// One `--param NAME=VALUE`.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamOverride {
    pub name: String,
    pub value: f64,
}

/// Clap's parser for `--param`: the shape only; the bounds are the registry's to check.
pub fn parse_param_set(text: &str) -> Result<ParamOverride, String> {
    let shape = || {
        Invalid::new("--param", quoted(text), "NAME=VALUE")
            .because("e.g. PIT_KP=0.4")
            .to_string()
    };
    let (name, value) = text.split_once('=').ok_or_else(shape)?;
    let value: f64 = value.trim().parse().map_err(|_| {
        Invalid::new("--param", quoted(text), "NAME=VALUE with VALUE a number").to_string()
    })?;
    Ok(ParamOverride {
        name: name.trim().to_string(),
        value,
    })
}

/// For a name that is a parameter's in other letter case: the hint to write it as such.
fn case_hint(name: &str) -> String {
    let upper = name.to_ascii_uppercase();
    if upper != name && sepiida_fsw::params::SPECS.iter().any(|s| s.name == upper) {
        format!("\nhint: parameter names are upper case: {upper}")
    } else {
        String::new()
    }
}

/// The parameters in force, and where they came from (for the summary).
pub fn load_params(
    file: Option<&Path>,
    sets: &[ParamOverride],
) -> Result<(Registry, String), Failure> {
    let (mut registry, mut origin) = match file {
        Some(path) => (
            params_file::load(path).bad_input()?,
            format!("file {}", path.display()),
        ),
        None => (Registry::default(), "defaults".to_string()),
    };
    for s in sets {
        registry
            .set(&s.name, s.value)
            .map_err(|e| anyhow!("--param: {e}{}", case_hint(&s.name)))
            .bad_input()?;
    }
    if !sets.is_empty() {
        let list: Vec<String> = sets
            .iter()
            .map(|s| format!("{}={}", s.name, s.value))
            .collect();
        origin = format!("{origin}, with {}", list.join(" "));
    }
    Ok((registry, origin))
}

/// The mission in `path`, validated against the vehicle and the parameters in force (the
/// pitch limit and the warning depth bound what a step may ask).
pub fn load_mission(path: &Path, vehicle: &Vehicle, params: &Registry) -> Result<Mission, Failure> {
    let what = format!("mission file {}", path.display());
    let text = fs::read_to_string(path)
        .context("cannot read the file")
        .with_context(|| what.clone())
        .bad_input()?;
    Mission::from_toml_str(&text, vehicle, params.values())
        .with_context(|| what.clone())
        .bad_input()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn param_sets_parse_and_bad_shapes_say_why() {
        assert_eq!(
            parse_param_set("PIT_KP=0.4"),
            Ok(ParamOverride {
                name: "PIT_KP".into(),
                value: 0.4
            })
        );
        assert_eq!(
            parse_param_set("PIT_KP").unwrap_err(),
            "`--param` = \"PIT_KP\" is not allowed: NAME=VALUE (e.g. PIT_KP=0.4)"
        );
        assert_eq!(
            parse_param_set("PIT_KP=high").unwrap_err(),
            "`--param` = \"PIT_KP=high\" is not allowed: NAME=VALUE with VALUE a number"
        );
    }

    #[test]
    fn a_refused_set_names_the_parameter_and_the_range() {
        let sets = [ParamOverride {
            name: "PIT_KP".into(),
            value: 9.0,
        }];
        let e = load_params(None, &sets).unwrap_err();
        let text = format!("{:#}", e);
        assert!(text.contains("PIT_KP"), "{text}");
        assert!(text.contains("[0, 2] m/rad"), "{text}");
    }
}
