//! Flight logs: every cycle's estimate, command, mode and event as JSON messages in an MCAP
//! file that Foxglove and the `mcap` tools open, written so that a killed process loses at
//! most the last second, and read back whether the writer finished or not.
//!
//! The flight-software core does no I/O; the host processes (the SITL runner, `sepiida fly`)
//! hand its records to a [`FlightLogWriter`]. The ground station lists and downloads logs and
//! reads them with [`read_log`].
//!
//! ```
//! use serde::Serialize;
//! use sepiida_log::{FlightLogWriter, LogMeta, read_log};
//!
//! #[derive(Serialize)]
//! struct Estimate { depth_m: f64, pitch_rad: f64 }
//!
//! let meta = LogMeta { vehicle: "sepiida-1".into(), ..LogMeta::default() };
//! let mut log = FlightLogWriter::create(std::io::Cursor::new(Vec::new()), &meta)?;
//! let estimate = log.channel("estimate")?;
//! for i in 0..100u64 {
//!     let t_ns = i * 20_000_000; // 50 Hz
//!     log.write(estimate, t_ns, &Estimate { depth_m: 0.01 * i as f64, pitch_rad: -0.4 })?;
//! }
//! let bytes = log.finish()?.into_inner();
//!
//! let contents = read_log(&bytes)?;
//! assert!(contents.is_complete());
//! assert_eq!(contents.meta.unwrap().vehicle, "sepiida-1");
//! assert_eq!(contents.messages.len(), 100);
//! assert_eq!(contents.messages[99].value["depth_m"], 0.99);
//! # Ok::<(), sepiida_log::LogError>(())
//! ```
//!
//! # File layout and why
//!
//! - **JSON messages, `jsonschema` schemas.** Foxglove plots any numeric field of a JSON
//!   message by path (`/estimate.depth_m`), `mcap cat --json` prints them, and the records are
//!   the flight software's own `serde` types, so nothing has to be kept in step with an IDL.
//!   [`FlightLogWriter::channel_for`] gives a channel the JSON Schema that `schemars` derives
//!   from the record type (fields, types, and the units written in the field docs);
//!   [`FlightLogWriter::channel`] gives the permissive `{"type":"object"}`. Records must
//!   serialize to JSON objects.
//! - **Chunks closed every half second of log time, written whole.** The MCAP writer's
//!   summary (the index) is written only by `finish()`, and a chunk only becomes readable when
//!   it is closed. The writer assembles each chunk in memory and writes it whole when it closes
//!   (the `disable_seeking` option), and [`FlightLogWriter::write`] closes it and flushes the
//!   file whenever a record's log time is [`WriterOptions::flush_interval_ns`] (default 0.5 s)
//!   past the last flush. So a killed process leaves a file of whole chunks, plus at most one
//!   torn one. Chunks rather than bare messages: only chunked files get chunk and message
//!   indexes in the summary, which is what lets Foxglove seek in a long log.
//! - **Uncompressed by default.** The `mcap` crate's codecs are C libraries behind features
//!   ([`Compression`]).
//! - **Flush on the loop, fdatasync in the background.** A flush hands the bytes to the
//!   operating system, which keeps them when the process is killed. For a log opened with
//!   [`FlightLogWriter::create_file`], a background thread then puts closed chunks on the disk
//!   at most once per [`WriterOptions::sync_interval`] (default 0.25 s), so a power cut loses
//!   a bounded amount and the writer's thread never waits for the card.
//! - **Log time on the wall clock, the flush schedule on log time.** The times given to
//!   `write` are the host's (monotonic, from boot on the vehicle); the writer adds one offset
//!   read at creation ([`TimeBase`]) and records it in a `sepiida.clock` metadata record
//!   ([`LogClock`]). The flush schedule follows log time, so a lockstep simulation running 100×
//!   real time flushes once per simulated half second and the guarantee reads the same.
//! - **Sequence numbers.** Each channel counts its messages from 0, so a reader can tell a
//!   gap from a quiet channel.
//! - **A `sepiida.log` metadata record** first in the file: vehicle, software version, start
//!   time and free-form keys ([`LogMeta`]), so a listing needs only the first few hundred bytes.
//!
//! # Reading a log the writer did not finish
//!
//! [`read_log`] scans records from the start and never needs the summary. It checks each
//! chunk's CRC before taking its messages, stops at the first record that is cut short or
//! damaged, and returns everything before it with [`LogContents::end`] saying what happened
//! ([`LogEnd::Complete`], [`LogEnd::Truncated`] or [`LogEnd::Damaged`]).
//!
//! # Looking at a log with standard tools
//!
//! The `mcap` CLI (from the MCAP project's releases) and Foxglove read the files directly:
//!
//! ```text
//! mcap info flight.mcap                     # channels, message counts, time range
//! mcap cat flight.mcap --json               # every message, one JSON object per line
//! mcap cat flight.mcap --topics estimate --json
//! mcap get metadata flight.mcap --name sepiida.log
//! mcap doctor flight.mcap                   # structural check
//! mcap recover killed.mcap -o repaired.mcap # rebuild the summary of a killed log
//! ```
//!
//! A killed log lacks its summary and footer. Readers that start from the summary (`mcap info`,
//! the Python `mcap` library's default `make_reader`, indexed loaders) fail on it, while
//! streaming readers read every whole chunk. [`recover`] (`sepiida log recover FILE -o OUT`)
//! rewrites it into a finished, indexed file that those readers open; `read_log` needs no
//! repair.
//! `cargo run -p sepiida-log --example write_log -- demo.mcap [--kill]` writes a 60 s demo log
//! (finished, or abandoned the way a killed process leaves it) to try the tools on.
#![warn(missing_docs)]

mod clock;
mod error;
mod meta;
mod reader;
mod recover;
mod writer;

pub use clock::{CLOCK_RECORD_NAME, ClockTrust, LogClock, TimeBase};
pub use error::LogError;
pub use meta::{LogMeta, META_RECORD_NAME};
pub use reader::{LogChannel, LogContents, LogEnd, LogMessage, read_log};
pub use recover::{Recovered, recover};
pub use writer::{ChannelId, Compression, FlightLogWriter, PERMISSIVE_SCHEMA, WriterOptions};
