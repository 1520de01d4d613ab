//! Run reports: the time series of a simulation run written as a CSV file and drawn as
//! stacked time-series figures (PNG and SVG).
//!
//! The crate knows nothing about the vehicle: a [`TimeTable`] is one time axis with named,
//! unit-carrying columns, and a [`Figure`] says which columns go into which panel. The
//! panels are stacked vertically on a shared time axis, the way a paper shows "pitch angle
//! vs time" next to "depth vs time". A panel can have its values increase downward
//! ([`Panel::y_increasing_down`]), the way depth is drawn in oceanography.
//!
//! Text in the PNG is drawn with a bundled DejaVu Sans (see `fonts/LICENSE-DejaVu.txt`), so
//! rendering does not depend on the fonts installed on the machine.
//!
//! ```
//! use sepiida_report::TimeTable;
//!
//! let mut table = TimeTable::new(vec![0.0, 0.5, 1.0]);
//! table.push_column("pitch", "deg", vec![0.0, -12.5, -25.0])?;
//! table.push_column("w", "m/s", vec![0.0, 0.05, 0.1])?;
//!
//! let mut csv = Vec::new();
//! table.write_csv(&mut csv)?;
//! assert_eq!(
//!     String::from_utf8(csv)?,
//!     "time_s,pitch_deg,w_m_s\n0,0,0\n0.5,-12.5,0.05\n1,-25,0.1\n"
//! );
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! A figure names the columns to draw; rendering writes files, so this part is not run:
//!
//! ```no_run
//! # use sepiida_report::{Figure, Line, Panel, TimeTable};
//! # let mut table = TimeTable::new(vec![0.0, 0.5, 1.0]);
//! # table.push_column("pitch", "deg", vec![0.0, -12.5, -25.0])?;
//! # table.push_column("pitch_cmd", "deg", vec![-25.0; 3])?;
//! let figure = Figure {
//!     title: "Dive".into(),
//!     x_label: "time (s)".into(),
//!     panels: vec![Panel::new(
//!         "pitch θ (deg)",
//!         vec![Line::solid("pitch", "θ"), Line::dashed("pitch_cmd", "θ command")],
//!     )],
//!     markers: Vec::new(),
//! };
//! sepiida_report::render_png(&table, &figure, "dive.png".as_ref())?;
//! sepiida_report::render_svg(&table, &figure, "dive.svg".as_ref())?;
//! # Ok::<(), sepiida_report::ReportError>(())
//! ```
#![warn(missing_docs)]

mod axes;
mod number;
mod plot;
mod table;

use std::path::PathBuf;

pub use number::{CsvWriter, push_f64};
pub use plot::{
    Figure, Line, LineStyle, MAX_PANELS, Marker, PANEL_HEIGHT_PX, Panel, WIDTH_PX, register_font,
    render_png, render_svg,
};
pub use table::{Column, TimeTable, csv_identifier};

/// What can go wrong building a table or rendering a report.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A column does not have one value per time sample.
    #[error("column `{name}` has {got} values but the time axis has {expected} samples")]
    LengthMismatch {
        /// The column's name.
        name: String,
        /// Number of time samples.
        expected: usize,
        /// Number of values in the column.
        got: usize,
    },
    /// A column with this name is already in the table.
    #[error("column `{0}` is already in the table")]
    DuplicateColumn(String),
    /// A figure line names a column the table does not have.
    #[error("unknown column `{name}` (available: {})", available.join(", "))]
    UnknownColumn {
        /// The name the figure asked for.
        name: String,
        /// The columns the table has.
        available: Vec<String>,
    },
    /// The table has no time samples, so there is nothing to draw.
    #[error("the table has no time samples")]
    EmptyTable,
    /// The figure has no panels.
    #[error("the figure has no panels")]
    EmptyFigure,
    /// The figure has more panels than fit one readable image.
    #[error("the figure has {count} panels; at most {max} fit one figure")]
    TooManyPanels {
        /// Panels asked for.
        count: usize,
        /// The limit, [`MAX_PANELS`].
        max: usize,
    },
    /// Writing the output file failed.
    #[error("cannot write {}", path.display())]
    Io {
        /// The file being written.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The plotting backend failed (text layout, encoding, …).
    #[error("cannot render {}: {message}", path.display())]
    Plot {
        /// The file being rendered.
        path: PathBuf,
        /// The backend's own message.
        message: String,
    },
}
