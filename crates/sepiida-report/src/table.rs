//! The run's data (one time axis, named columns) and its CSV form.

use std::io::{self, Write};

use crate::ReportError;
use crate::number::CsvWriter;

/// One named column of a run, with its unit, e.g. name "pitch", unit "deg".
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Name used to refer to the column, e.g. in a figure [`Line`](crate::Line).
    pub name: String,
    /// Unit of the values, e.g. "deg", "m/s"; empty for a dimensionless quantity.
    pub unit: String,
    /// One value per time sample; NaN marks a missing sample.
    pub values: Vec<f64>,
}

impl Column {
    /// The column's CSV header: `<name>_<unit>`, or just `<name>` for an empty unit, both
    /// put through [`csv_identifier`].
    pub fn csv_header(&self) -> String {
        let name = csv_identifier(&self.name);
        let unit = csv_identifier(&self.unit);
        if unit.is_empty() {
            name
        } else {
            format!("{name}_{unit}")
        }
    }
}

/// Time series sharing one time axis (seconds).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TimeTable {
    /// Sample times in seconds, normally increasing.
    pub time_s: Vec<f64>,
    /// The data columns, each as long as `time_s`.
    pub columns: Vec<Column>,
}

impl TimeTable {
    /// A table with the given time axis and no columns yet.
    pub fn new(time_s: Vec<f64>) -> Self {
        Self {
            time_s,
            columns: Vec::new(),
        }
    }

    /// Number of time samples.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// Whether the table has no time samples.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// Adds a column; it must have one value per time sample and a name not yet used.
    pub fn push_column(
        &mut self,
        name: impl Into<String>,
        unit: impl Into<String>,
        values: Vec<f64>,
    ) -> Result<(), ReportError> {
        let name = name.into();
        if values.len() != self.time_s.len() {
            return Err(ReportError::LengthMismatch {
                name,
                expected: self.time_s.len(),
                got: values.len(),
            });
        }
        if self.column(&name).is_some() {
            return Err(ReportError::DuplicateColumn(name));
        }
        self.columns.push(Column {
            name,
            unit: unit.into(),
            values,
        });
        Ok(())
    }

    /// The column with this name, if any.
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.columns.iter().find(|c| c.name == name)
    }

    /// Checks that every column has one value per time sample. [`push_column`] guarantees
    /// it, but the fields are public, so a table built by hand may not.
    ///
    /// [`push_column`]: TimeTable::push_column
    pub fn check_lengths(&self) -> Result<(), ReportError> {
        match self.columns.iter().find(|c| c.values.len() != self.len()) {
            Some(c) => Err(ReportError::LengthMismatch {
                name: c.name.clone(),
                expected: self.len(),
                got: c.values.len(),
            }),
            None => Ok(()),
        }
    }

    /// Writes the table as CSV: a header `time_s,<name>_<unit>,…` (see
    /// [`Column::csv_header`]), then one row per time sample.
    ///
    /// Numbers are written as `f64`'s `Display` writes them (through [`push_f64`](crate::push_f64)),
    /// the shortest form that reads back to the same value;
    /// non-finite values come out as `NaN`, `inf` and `-inf`. A table whose columns do not
    /// match the time axis in length is refused with [`io::ErrorKind::InvalidInput`].
    pub fn write_csv<W: Write>(&self, w: W) -> io::Result<()> {
        self.check_lengths()
            .map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, e))?;
        // One write per field: unbuffered writers (a File) would otherwise see a syscall each.
        let mut headers = vec!["time_s".to_string()];
        headers.extend(self.columns.iter().map(Column::csv_header));
        let mut w = CsvWriter::new(io::BufWriter::new(w), &headers)?;
        let mut row = vec![0.0; headers.len()];
        for (i, t) in self.time_s.iter().enumerate() {
            row[0] = *t;
            for (slot, c) in row[1..].iter_mut().zip(&self.columns) {
                *slot = c.values[i];
            }
            w.write_row(&row)?;
        }
        w.finish().map(drop)
    }
}

/// Maps a name or unit to identifier form for a CSV header, so that headers need no
/// quoting and read as variable names in pandas, MATLAB or R.
///
/// - ASCII letters, digits and `_` are kept.
/// - `^` is dropped, so exponents run on: `cm^3` → `cm3`, `m/s^2` → `m_s2`.
/// - Superscript digits become digits (`m³` → `m3`), `°` becomes `deg`, `%` becomes `pct`,
///   `µ`/`μ` become `u`.
/// - Anything else (`/`, space, `*`, `·`, `-`, `.`, …) separates words: each run of them
///   becomes one `_`, and none is left at either end: `m/s` → `m_s`, `N m` → `N_m`.
/// - The empty string stays empty, so a dimensionless column's header is its name alone.
pub fn csv_identifier(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut pending_sep = false;
    for ch in s.chars() {
        let mapped = match ch {
            'a'..='z' | 'A'..='Z' | '0'..='9' | '_' => Some(ch.to_string()),
            '^' => continue,
            '°' => Some("deg".into()),
            '%' => Some("pct".into()),
            'µ' | 'μ' => Some("u".into()),
            '⁰' | '¹' | '²' | '³' | '⁴' | '⁵' | '⁶' | '⁷' | '⁸' | '⁹' => {
                let digit = "⁰¹²³⁴⁵⁶⁷⁸⁹".chars().position(|c| c == ch).unwrap_or(0);
                Some(digit.to_string())
            }
            _ => None,
        };
        match mapped {
            Some(text) => {
                if pending_sep && !out.is_empty() {
                    out.push('_');
                }
                pending_sep = false;
                out.push_str(&text);
            }
            None => pending_sep = true,
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_header_and_rows_exact() {
        let mut t = TimeTable::new(vec![0.0, 0.1]);
        t.push_column("pitch", "deg", vec![-1.5, 0.1 + 0.2])
            .unwrap();
        t.push_column("r_m", "cm", vec![f64::NAN, f64::INFINITY])
            .unwrap();
        t.push_column("n", "", vec![1.0, -0.0]).unwrap();
        let mut out = Vec::new();
        t.write_csv(&mut out).unwrap();
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "time_s,pitch_deg,r_m_cm,n\n0,-1.5,NaN,1\n0.1,0.30000000000000004,inf,-0\n"
        );
    }

    #[test]
    fn unit_mapping() {
        for (unit, id) in [
            ("m/s", "m_s"),
            ("cm^3", "cm3"),
            ("", ""),
            ("deg", "deg"),
            ("m/s^2", "m_s2"),
            ("N m", "N_m"),
            ("kg·m²", "kg_m2"),
            ("°C", "degC"),
            ("%", "pct"),
            ("µs", "us"),
            (" / ", ""),
            ("rad s^-1", "rad_s_1"),
        ] {
            assert_eq!(csv_identifier(unit), id, "unit {unit:?}");
        }
    }

    #[test]
    fn length_mismatch_is_an_error() {
        let mut t = TimeTable::new(vec![0.0, 1.0, 2.0]);
        let err = t.push_column("depth", "m", vec![1.0]).unwrap_err();
        assert!(matches!(
            err,
            ReportError::LengthMismatch {
                expected: 3,
                got: 1,
                ..
            }
        ));
        assert!(err.to_string().contains("depth"));
        assert!(t.columns.is_empty());

        // A column smuggled in through the public field is caught when writing.
        t.columns.push(Column {
            name: "bad".into(),
            unit: String::new(),
            values: vec![],
        });
        let err = t.write_csv(Vec::new()).unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::InvalidInput);
    }

    #[test]
    fn duplicate_column_is_an_error() {
        let mut t = TimeTable::new(vec![0.0]);
        t.push_column("depth", "m", vec![1.0]).unwrap();
        let err = t.push_column("depth", "m", vec![2.0]).unwrap_err();
        assert!(matches!(err, ReportError::DuplicateColumn(n) if n == "depth"));
    }
}
