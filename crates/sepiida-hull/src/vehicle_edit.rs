//! Writing results into a vehicle file's text, keeping its comments and layout (toml_edit),
//! with each changed value's comment saying where the new value came from.
//!
//! Text in, text out: the caller reads and writes the file.

use thiserror::Error;
use toml_edit::{DocumentMut, Value};

/// Why a vehicle file's text could not be updated.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EditError {
    /// The text is not TOML; the parser's message carries the line and column.
    #[error("{0}")]
    Parse(String),
    /// The key to update is not in the file.
    #[error("no `{key}` in table [{table}] to update")]
    MissingKey {
        /// Table name.
        table: String,
        /// Key.
        key: String,
    },
}

/// One value to write: `[table] key = value  # sepiida hull: <provenance> (was …)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Update {
    /// Table, e.g. `added_mass`.
    pub table: String,
    /// Key, e.g. `m_f3_kg`.
    pub key: String,
    /// New value, written to 6 significant digits.
    pub value: f64,
    /// How it was obtained, e.g. `strip theory on the Table I hull`.
    pub provenance: String,
}

impl Update {
    /// An update of `[table] key`.
    pub fn new(table: &str, key: &str, value: f64, provenance: impl Into<String>) -> Self {
        Self {
            table: table.into(),
            key: key.into(),
            value,
            provenance: provenance.into(),
        }
    }
}

/// `v` rounded to 6 significant digits, without a negative zero.
pub fn six_digits(v: f64) -> f64 {
    let r: f64 = format!("{v:.5e}").parse().unwrap_or(v);
    if r == 0.0 { 0.0 } else { r }
}

/// Apply `updates` to the vehicle file `text`. Each value keeps its place and the column of
/// its comment; the comment becomes `# sepiida hull: <provenance> (was <old>: <old comment>)`,
/// so the value it replaced and that value's source stay on record. A value already written
/// by a sepiida tool has its comment replaced, not nested.
pub fn apply(text: &str, updates: &[Update]) -> Result<String, EditError> {
    apply_as("sepiida hull", text, updates, false)
}

/// [`apply`] for another tool: its comments start with `tool` (e.g. `sepiida ident vehicle`).
/// With `add_missing`, a key the table lacks (an optional key) is added at the table's end,
/// its comment ending `(new key)`; the table itself must exist.
pub fn apply_as(
    tool: &str,
    text: &str,
    updates: &[Update],
    add_missing: bool,
) -> Result<String, EditError> {
    let mut doc: DocumentMut = text
        .parse()
        .map_err(|e: toml_edit::TomlError| EditError::Parse(e.to_string()))?;
    for u in updates {
        let missing = || EditError::MissingKey {
            table: u.table.clone(),
            key: u.key.clone(),
        };
        let table = doc
            .get_mut(&u.table)
            .and_then(|t| t.as_table_like_mut())
            .ok_or_else(missing)?;
        if add_missing && table.get(&u.key).is_none() {
            let value = Value::from(six_digits(u.value))
                .decorated(" ", format!("  # {tool}: {} (new key)", u.provenance));
            table.insert(&u.key, toml_edit::Item::Value(value));
            continue;
        }
        let item = table.get_mut(&u.key).ok_or_else(missing)?;
        let old = item.as_value_mut().ok_or_else(missing)?;
        let old_repr = old.clone().decorated("", "").to_string();
        let old_suffix = old
            .decor()
            .suffix()
            .and_then(|s| s.as_str())
            .unwrap_or("")
            .to_string();
        let (gap, comment) = match old_suffix.find('#') {
            Some(i) => (
                old_suffix[..i].len(),
                old_suffix[i + 1..].trim().to_string(),
            ),
            None => (2, String::new()),
        };
        // A comment a sepiida tool wrote holds the history already; it is not nested.
        let history = if comment.is_empty() || comment.starts_with("sepiida ") {
            format!("was {old_repr}")
        } else {
            format!("was {old_repr}: {comment}")
        };
        let new = Value::from(six_digits(u.value));
        let new_repr = new.clone().decorated("", "").to_string();
        // Keep the comment in its column when the new value is wider or narrower.
        let pad = (gap + old_repr.chars().count()).saturating_sub(new_repr.chars().count());
        let prefix = old
            .decor()
            .prefix()
            .and_then(|s| s.as_str())
            .unwrap_or(" ")
            .to_string();
        *old = new.decorated(
            prefix,
            format!(
                "{}# {tool}: {} ({history})",
                " ".repeat(pad.max(1)),
                u.provenance
            ),
        );
    }
    Ok(doc.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn another_tool_can_add_an_optional_key_the_file_lacks() {
        let text = "[movable_mass]\nstroke_cm = 10.16   # paper\n";
        let u = [Update::new("movable_mass", "end_stop_cm", 9.0, "fitted")];
        assert!(matches!(
            apply_as("sepiida ident vehicle", text, &u, false),
            Err(EditError::MissingKey { .. })
        ));
        let new = apply_as("sepiida ident vehicle", text, &u, true).unwrap();
        assert_eq!(
            new,
            "[movable_mass]\nstroke_cm = 10.16   # paper\nend_stop_cm = 9.0  # sepiida ident vehicle: fitted (new key)\n"
        );
    }

    const TEXT: &str = "# a vehicle\n[added_mass]\nm_f3_kg = 20.3778                 # paper Table III: −Z_ẇ, Myring\n# keep me\nj_f2_kg_m2 = 14.2225\n";

    #[test]
    fn value_and_comment_change_everything_else_stays() {
        let out = apply(
            TEXT,
            &[Update::new(
                "added_mass",
                "m_f3_kg",
                20.78123456,
                "strip theory",
            )],
        )
        .unwrap();
        assert_eq!(
            out,
            "# a vehicle\n[added_mass]\nm_f3_kg = 20.7812                 # sepiida hull: strip theory (was 20.3778: paper Table III: −Z_ẇ, Myring)\n# keep me\nj_f2_kg_m2 = 14.2225\n"
        );
        // A second write replaces the tool's own comment instead of nesting it.
        let again = apply(&out, &[Update::new("added_mass", "m_f3_kg", 21.0, "again")]).unwrap();
        assert!(
            again.contains(
                "m_f3_kg = 21.0                    # sepiida hull: again (was 20.7812)\n"
            ),
            "{again}"
        );
    }

    #[test]
    fn missing_key_is_named() {
        let e = apply(TEXT, &[Update::new("added_mass", "m_f1_kg", 1.0, "x")]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "no `m_f1_kg` in table [added_mass] to update"
        );
    }

    #[test]
    fn negative_zero_is_written_as_zero() {
        assert_eq!(six_digits(-0.0).to_string(), "0");
        assert_eq!(six_digits(-1.234567e-7), -1.23457e-7);
    }
}
