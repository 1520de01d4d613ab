//! Flight software core of the Sepiida glider: estimation, pitch and depth control, missions,
//! the abort supervisor and the parameter registry — with no I/O and no clock of its own.
//!
//! The host (the SITL runner in `sepiida-sim`, or `sepiida fly` on the Raspberry Pi) owns the
//! devices behind the [`hal`] traits and calls [`FlightSoftware::step`] at LOOP_HZ (50 Hz by
//! default); each step returns a [`CycleRecord`] for the log.
//!
//! ```
//! use sepiida_fsw::{FlightSoftware, Mission, params::Registry};
//! use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle};
//! let vehicle = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
//! let params = Registry::default();
//! let mission = Mission::from_toml_str(r#"
//!     [mission]
//!     name = "hold"
//!     time_limit_s = 120
//!     [[step]]
//!     kind = "hold_pitch"
//!     pitch_deg = 10
//!     duration_s = 60
//!     controller = "pid"
//! "#, &vehicle, params.values()).unwrap();
//! let mut fsw = FlightSoftware::new(vehicle, params);
//! fsw.load_mission(mission).unwrap();
//! fsw.start_mission().unwrap();
//! assert_eq!(fsw.mode().kind(), sepiida_fsw::ModeKind::Mission);
//! ```
#![warn(missing_docs)]

pub mod abort;
pub mod control;
pub mod estimate;
pub mod flight;
pub mod hal;
pub mod mission;
pub mod params;

pub use abort::AbortReason;
pub use flight::{CommandError, CycleRecord, Event, FlightSoftware, Mode, ModeKind};
pub use hal::Device;
pub use mission::{Mission, MissionError};
