//! Other gliders' data as plain time series, read natively in Rust:
//!
//! - [`slocum`]: Slocum `.dbd/.ebd/.sbd/.tbd/.mbd/.nbd` files and their LZ4-compressed forms
//!   (`.dcd/.ecd/…`), with the `.cac` sensor-list caches;
//! - [`seaglider`]: Seaglider basestation per-dive NetCDF-4 files (`p*.nc`), pure Rust;
//! - [`seawater`]: practical salinity from conductivity (PSS-78) and density (TEOS-10);
//! - [`flight`]: the [`FlightRecord`] that the flight-model identification fits, built from a
//!   Slocum flight/science pair (or a mission of them) or a Seaglider dive, in SI units.
//!
//! Nothing here is specific to a glider model beyond the file formats and their conventions,
//! and nothing plots. Every error names the file, and for binary formats the byte offset and
//! what was expected there; no input makes the readers panic.
#![warn(missing_docs)]

mod error;
pub mod flight;
pub mod seaglider;
pub mod seawater;
pub mod slocum;

pub use error::{FormatError, Result};
pub use flight::FlightRecord;
pub use slocum::{DbdFile, Mission, Table};
