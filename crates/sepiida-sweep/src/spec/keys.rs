//! Key paths into the base documents (`vehicle.hydrodynamics.k_d0`, `mission.step[1].depth_m`,
//! `params.PIT_KP`): where each points, checked once, and setting a member's value there.

use sepiida_fsw::params::Registry;
use sepiida_model::validate::{Invalid, quoted};
use toml::{Table, Value};

use super::{Base, Segment, Target};

/// Parse a key path after its document name: `a.b[2].c`.
pub(super) fn parse_segments(path: &str) -> Option<Vec<Segment>> {
    path.split('.')
        .map(|part| {
            let (key, index) = match part.split_once('[') {
                Some((k, rest)) => (k, Some(rest.strip_suffix(']')?.parse().ok()?)),
                None => (part, None),
            };
            (!key.is_empty()).then(|| Segment {
                key: key.to_string(),
                index,
            })
        })
        .collect()
}

/// Where `key` (the spec's `field`) points, and whether its base value is an integer; an
/// error says which part of the path is not there and what is.
pub(super) fn resolve_key(
    field: &str,
    key: &str,
    vehicle: &Table,
    base: &Base,
) -> Result<(Target, bool), Invalid> {
    let refused = |allowed: &str| Invalid::new(field, quoted(key), allowed);
    const STARTS: &str = "a key path that starts with vehicle., scenario., mission. or params.";
    let (doc_name, rest) = key
        .split_once('.')
        .ok_or_else(|| refused(STARTS).because("e.g. vehicle.hydrodynamics.k_d0"))?;
    if doc_name == "params" {
        let spec = Registry::spec(rest)
            .ok_or_else(|| refused(&format!("params. and {}", sepiida_fsw::params::KNOWN_NAMES)))?;
        let integer = !matches!(spec.kind, sepiida_fsw::params::ParamKind::Real);
        return Ok((Target::FlightSoftware(rest.to_string()), integer));
    }
    let segments =
        parse_segments(rest).ok_or_else(|| refused("a key path of the form doc.a.b[2].c"))?;
    let (doc, target) = match (doc_name, base) {
        ("vehicle", _) => (vehicle, Target::Vehicle(segments.clone())),
        ("scenario", Base::Scenario { doc, .. }) => (doc, Target::Scenario(segments.clone())),
        ("mission", Base::Mission { doc, .. }) => (doc, Target::Mission(segments.clone())),
        ("scenario", Base::Mission { .. }) | ("mission", Base::Scenario { .. }) => {
            let other = if doc_name == "scenario" {
                "mission"
            } else {
                "scenario"
            };
            return Err(refused(&format!(
                "a key path that starts with vehicle., {other}. or params."
            ))
            .because(format!("this sweep has no {doc_name}")));
        }
        _ => return Err(refused(STARTS)),
    };
    let number = format!("a key path to a number of the {doc_name} file");
    let value = lookup(doc, &segments).map_err(|m| refused(&number).because(m))?;
    match value {
        Value::Float(_) => Ok((target, false)),
        Value::Integer(_) => Ok((target, true)),
        other => Err(refused(&number).because(format!("it is a {}", other.type_str()))),
    }
}

fn lookup<'a>(doc: &'a Table, segments: &[Segment]) -> Result<&'a Value, String> {
    let mut table = doc;
    let mut value: Option<&Value> = None;
    for (n, seg) in segments.iter().enumerate() {
        if n > 0 {
            table = value
                .and_then(Value::as_table)
                .ok_or_else(|| format!("{} is not a table", seg.key))?;
        }
        let v = table.get(&seg.key).ok_or_else(|| {
            let keys: Vec<&str> = table.keys().map(String::as_str).collect();
            format!(
                "no key {:?} here; the keys are {}",
                seg.key,
                keys.join(", ")
            )
        })?;
        value = Some(match seg.index {
            None => v,
            Some(i) => {
                let a = v
                    .as_array()
                    .ok_or_else(|| format!("{} is not an array", seg.key))?;
                a.get(i).ok_or_else(|| {
                    format!(
                        "{}[{i}]: allowed indices are 0 to {}",
                        seg.key,
                        a.len().saturating_sub(1)
                    )
                })?
            }
        });
    }
    value.ok_or_else(|| "empty key path".to_string())
}

/// Set the number at `segments` (checked to exist by [`Spec::from_toml_str`]).
pub(crate) fn set_number(doc: &mut Table, segments: &[Segment], value: f64, integer: bool) {
    let mut table = doc;
    for (n, seg) in segments.iter().enumerate() {
        let last = n + 1 == segments.len();
        let mut v = table.get_mut(&seg.key).expect("key checked");
        if let Some(i) = seg.index {
            v = v
                .as_array_mut()
                .and_then(|a| a.get_mut(i))
                .expect("index checked");
        }
        if last {
            *v = if integer {
                Value::Integer(value as i64)
            } else {
                Value::Float(value)
            };
            return;
        }
        table = v.as_table_mut().expect("table checked");
    }
}
