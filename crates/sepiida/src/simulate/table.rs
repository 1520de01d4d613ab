//! The run's samples as a table with units, for the figures; the columns and their values
//! are `sepiida_sim::columns`, the same that `timeseries.csv` holds.

use sepiida_model::Vehicle;
use sepiida_report::{ReportError, TimeTable};
use sepiida_sim::Sample;
use sepiida_sim::columns::{self, has_rest_pitch};

/// Name of the rest-pitch column (present when the vehicle is bottom-heavy).
pub const REST_PITCH: &str = columns::REST_PITCH.name;

/// One column per quantity, one row per sample.
pub fn time_table(samples: &[Sample], vehicle: &Vehicle) -> Result<TimeTable, ReportError> {
    let rest = has_rest_pitch(vehicle);
    let specs = columns::columns(vehicle);
    let mut cols: Vec<Vec<f64>> = vec![Vec::with_capacity(samples.len()); specs.len()];
    let mut r = Vec::with_capacity(specs.len());
    for s in samples {
        columns::row(s, vehicle, rest, &mut r);
        for (c, v) in cols.iter_mut().zip(&r) {
            c.push(*v);
        }
    }
    let mut cols = cols.into_iter();
    let mut t = TimeTable::new(cols.next().unwrap_or_default());
    for (spec, values) in specs[1..].iter().zip(cols) {
        t.push_column(spec.name, spec.unit, values)?;
    }
    Ok(t)
}

#[cfg(test)]
mod tests {
    use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle};
    use sepiida_report::csv_identifier;

    #[test]
    fn headers_are_name_and_unit_in_identifier_form() {
        let v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
        for c in sepiida_sim::columns::columns(&v) {
            let id = format!("{}_{}", csv_identifier(c.name), csv_identifier(c.unit));
            assert_eq!(c.header, id, "{c:?}");
        }
    }
}
