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
