//! The flight log's `cycle` channel carries a JSON Schema derived from `CycleRecord`: every
//! field is there with its type, and every number says its unit, so that Foxglove lists the
//! fields and a reader knows what they measure.

use schemars::SchemaGenerator;
use sepiida_fsw::CycleRecord;
use serde_json::Value;

/// Units a description may name, in parentheses at the start of its unit clause.
const UNITS: &[&str] = &[
    "s",
    "m",
    "m/s",
    "rad",
    "rad/s",
    "rad/s²",
    "m³",
    "Pa",
    "V",
    "deg",
    "°C",
    "periods",
    "count",
    "index",
    "m or m³",
    "dimensionless",
];

/// Every numeric leaf of `schema` as (path, description), following `$ref`s into `$defs`.
fn numeric_leaves(root: &Value, schema: &Value, path: &str, out: &mut Vec<(String, String)>) {
    if let Some(r) = schema.get("$ref").and_then(Value::as_str) {
        let name = r.trim_start_matches("#/$defs/");
        let target = &root["$defs"][name];
        assert!(!target.is_null(), "{path}: dangling {r}");
        // A description beside the $ref belongs to the field.
        let mut merged = target.clone();
        if let (Some(d), Some(obj)) = (schema.get("description"), merged.as_object_mut()) {
            obj.insert("description".into(), d.clone());
        }
        return numeric_leaves(root, &merged, path, out);
    }
    for key in ["oneOf", "anyOf", "allOf"] {
        if let Some(alts) = schema.get(key).and_then(Value::as_array) {
            for (i, a) in alts.iter().enumerate() {
                let mut a = a.clone();
                if let (Some(d), Some(obj)) = (schema.get("description"), a.as_object_mut())
                    && !obj.contains_key("description")
                {
                    obj.insert("description".into(), d.clone());
                }
                numeric_leaves(root, &a, &format!("{path}|{key}[{i}]"), out);
            }
        }
    }
    if let Some(props) = schema.get("properties").and_then(Value::as_object) {
        for (k, v) in props {
            // An enum variant with data is an object of one property: the variant's
            // description is that of its data.
            let mut v = v.clone();
            if props.len() == 1
                && let (Some(d), Some(obj)) = (schema.get("description"), v.as_object_mut())
                && !obj.contains_key("description")
            {
                obj.insert("description".into(), d.clone());
            }
            numeric_leaves(root, &v, &format!("{path}.{k}"), out);
        }
    }
    if let Some(items) = schema.get("items") {
        numeric_leaves(root, items, &format!("{path}[]"), out);
    }
    let types: Vec<&str> = match schema.get("type") {
        Some(Value::String(t)) => vec![t.as_str()],
        Some(Value::Array(ts)) => ts.iter().filter_map(Value::as_str).collect(),
        _ => vec![],
    };
    if types.iter().any(|t| *t == "number" || *t == "integer") {
        let d = schema
            .get("description")
            .and_then(Value::as_str)
            .unwrap_or("")
            .to_string();
        out.push((path.to_string(), d));
    }
}

/// The unit a description names: the first parenthesised group that starts with one, as in
/// "Time (s).", "Pitch (rad, nose up).", "Proportional (or LQR) part of r_p1 (m)."
fn unit_of(description: &str) -> Option<&'static str> {
    description.match_indices('(').find_map(|(open, _)| {
        let inner = &description[open + 1..];
        let close = inner.find([')', ','])?;
        let unit = inner[..close].trim();
        UNITS.iter().copied().find(|u| *u == unit)
    })
}

#[test]
fn every_number_in_the_cycle_record_names_its_unit() {
    let schema = SchemaGenerator::default().into_root_schema_for::<CycleRecord>();
    let root = schema.as_value();
    assert_eq!(root["type"], "object");
    let props = root["properties"].as_object().expect("properties");
    for field in ["t_s", "mode", "pitch", "depth", "mass_command_m", "events"] {
        assert!(props.contains_key(field), "no `{field}` in {props:?}");
    }
    let mut leaves = Vec::new();
    numeric_leaves(root, root, "cycle", &mut leaves);
    assert!(leaves.len() >= 25, "{leaves:?}");
    let missing: Vec<String> = leaves
        .iter()
        .filter(|(_, d)| unit_of(d).is_none())
        .map(|(p, d)| format!("{p}: {d:?}"))
        .collect();
    assert!(
        missing.is_empty(),
        "numbers without a unit:\n{}",
        missing.join("\n")
    );
}

/// The values a schema of a unit-variant enum allows: `enum`, or `oneOf` of `const`s (what
/// schemars writes when the variants have doc comments).
fn allowed_values(schema: &Value) -> Vec<Value> {
    if let Some(e) = schema.get("enum").and_then(Value::as_array) {
        return e.clone();
    }
    schema
        .get("oneOf")
        .and_then(Value::as_array)
        .map(|alts| {
            alts.iter()
                .filter_map(|a| a.get("const").cloned())
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn modes_devices_and_yo_ends_are_closed_sets_in_the_schema() {
    use sepiida_fsw::ModeKind;
    use sepiida_fsw::hal::Device;
    let schema = SchemaGenerator::default().into_root_schema_for::<CycleRecord>();
    let root = schema.as_value();
    let defs = &root["$defs"];
    // Each written value is one the schema allows, and the schema allows nothing else.
    let check = |def: &str, written: Vec<Value>| {
        let allowed = allowed_values(&defs[def]);
        assert_eq!(allowed, written, "{def}: {}", defs[def]);
    };
    check(
        "ModeKind",
        ModeKind::ALL
            .iter()
            .map(|k| serde_json::to_value(k).unwrap())
            .collect(),
    );
    let mut devices: Vec<Value> = Device::ALL
        .iter()
        .map(|d| serde_json::to_value(d).unwrap())
        .collect();
    // The schema lists them in declaration order; ALL is the self-test's order.
    let mut allowed = allowed_values(&defs["Device"]);
    devices.sort_by_key(Value::to_string);
    allowed.sort_by_key(Value::to_string);
    assert_eq!(allowed, devices, "{}", defs["Device"]);
    check("TurnAt", vec!["bottom".into(), "top".into()]);
    // The record's mode and the abort reasons' sensor and actuator name those sets.
    assert_eq!(root["properties"]["mode"]["$ref"], "#/$defs/ModeKind");
    let reasons = defs["AbortReason"].to_string();
    assert!(
        reasons.matches("#/$defs/Device").count() >= 2,
        "sensor and actuator are devices: {reasons}"
    );
    // The written names are the ones text and STATUSTEXT use.
    for k in ModeKind::ALL {
        assert_eq!(serde_json::to_value(k).unwrap(), k.name());
    }
    for d in Device::ALL {
        assert_eq!(serde_json::to_value(d).unwrap(), d.name());
    }
}
