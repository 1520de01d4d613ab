//! The Sepiida glider's MAVLink 2 link: the mapping between the flight software and the
//! protocol that QGroundControl, MAVProxy and pymavlink speak, as state machines that
//! take bytes and time in and give bytes out — no sockets, no clock.
//!
//! - [`VehicleLink`] (onboard): frames in → flight-software calls and replies
//!   ([`VehicleLink::receive`]); a [`CycleRecord`](sepiida_fsw::CycleRecord) each cycle →
//!   HEARTBEAT, SYS_STATUS, ATTITUDE, SCALED_PRESSURE, VFR_HUD (depth), NAMED_VALUE_FLOAT
//!   and STATUSTEXT ([`VehicleLink::telemetry`]). Parameters over the registry, commands
//!   with COMMAND_ACK, mission upload/download and log download over MAVLink FTP.
//! - [`GroundLink`] (shore): frames in → a [`VehicleView`]; and the request/response
//!   exchanges with timeouts and retries ([`ParamList`], [`ParamSet`], [`Command`],
//!   [`FtpUpload`], [`FtpDownload`], …), all driven by [`Exchange::step`].
//! - [`signing`]: the key file, the signature clock (the Pi 2 has no RTC: the host
//!   persists the last timestamp), verification with replay protection.
//! - [`Decoder`]: the byte-level parser, bounded and counted ([`LinkStats`]).
//!
//! How the glider is spelled in MAVLink (modes, units, parameter encoding) is in
//! [`mapping`], the values sent as NAMED_VALUE_FLOAT in [`named_values`]; the file transfer scheme in [`ftp`]; commands in [`VehicleLink`].
//!
//! ```
//! use sepiida_fsw::{FlightSoftware, params::Registry};
//! use sepiida_link::{Exchange, GroundConfig, GroundLink, Inbox, MemoryFiles, ParamSet, Retry,
//!     VehicleConfig, VehicleLink};
//! use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle};
//!
//! let vehicle = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
//! let mut fsw = FlightSoftware::new(vehicle, Registry::default());
//! let mut files = MemoryFiles::new();
//! let mut link = VehicleLink::new(VehicleConfig::default());
//! let mut ground = GroundLink::new(GroundConfig::default());
//!
//! // Tune a gain: the exchange sends PARAM_SET, the vehicle answers PARAM_VALUE.
//! let mut set = ParamSet::new(ground.target(), "PIT_KP", 0.35, Retry::default());
//! let (mut inbox, mut to_vehicle, mut to_ground) = (Inbox::default(), Vec::new(), Vec::new());
//! let mut t = 0.0;
//! let result = loop {
//!     to_vehicle.clear();
//!     if let Some(done) = set.step(t, &inbox, &mut to_vehicle) {
//!         break done;
//!     }
//!     inbox.clear();
//!     for m in &to_vehicle {
//!         let bytes = ground.encode(t, m);
//!         link.receive(t, &bytes, &mut fsw, &mut files, &mut to_ground);
//!     }
//!     for datagram in to_ground.drain(..) {
//!         ground.receive(t, &datagram, &mut inbox);
//!     }
//!     t += 0.02;
//! };
//! assert_eq!(result, Ok(0.35));
//! assert_eq!(fsw.params().get("PIT_KP"), Some(0.35));
//! ```
#![warn(missing_docs)]

pub mod frame;
pub mod ftp;
pub mod ground;
pub mod mapping;
pub mod named_values;
pub mod signing;
pub mod vehicle;

pub use frame::{Auth, Decoder, Encoder, Frame, LinkStats};
pub use ftp::{DirEntry, DirectoryFiles, FileError, MemoryFiles, VehicleFiles};
pub use ground::{
    Command, Exchange, FtpCrc, FtpDownload, FtpList, FtpUpload, GcsError, GroundConfig, GroundLink,
    Inbox, ParamEntry, ParamGet, ParamList, ParamSet, Retry, StatusText, Target, VehicleView,
};
pub use mapping::GliderMode;
pub use named_values::TelemetryValue;
pub use signing::{SignatureClock, SigningKey, SigningSetup};
pub use vehicle::{
    LinkBudget, Received, TelemetryRates, VehicleConfig, VehicleLink, mission_from_upload,
};

/// The `mavlink` crate, re-exported so users name the same message types.
pub use mavlink;
