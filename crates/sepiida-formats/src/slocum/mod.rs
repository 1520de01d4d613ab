//! Slocum glider binary data ("dinkum binary data"): `.dbd .ebd .sbd .tbd .mbd .nbd`, their
//! LZ4-compressed forms `.dcd .ecd .scd .tcd .mcd .ncd`, and the `.cac` sensor-list caches.
//!
//! Layout of a file, as the format is publicly described:
//! 1. an ASCII header of `num_ascii_tags` lines `key: value`;
//! 2. unless `sensor_list_factored: 1`, `total_num_sensors` lines
//!    `s: T|F index storage-index bytes name units` (a factored file leaves them out; they are in
//!    the cache file `<sensor_list_crc>.cac`, shared by every file with the same list);
//! 3. one known-bytes cycle: `s`, `a`, the int16 0x1234, the float32 123.456 and the float64
//!    123456789.12345, whose byte order is the byte order of every value that follows;
//! 4. data cycles: `d`, then 2 state bits per stored sensor (first sensor in the two highest bits
//!    of the first byte; 0 not updated, 1 updated with the same value, 2 new value follows), then
//!    the new values in storage order (1-byte and 2-byte values are signed integers, 4 and 8
//!    bytes IEEE floats);
//! 5. the end tag `X` (left out by newer glider software, whose files end after the last
//!    complete cycle).
//!
//! A compressed file is a chain of frames, each a big-endian u16 length followed by one LZ4
//! block; their decompressed concatenation is the uncompressed file.
//!
//! The whole file is validated when it is opened (every cycle walked), so a truncated or
//! corrupt file fails at [`DbdFile::open`] with the byte offset, never later and never with a
//! panic.
//!
//! One file per stage: `header` (the ASCII header), `sensors` (the sensor list and the
//! `.cac` cache), `compressed` (the LZ4 frames), `decode` (opening a file, walking its
//! cycles, reading sensors) and `mission` (several files read as one time series). This one
//! holds what they share: the limits and the byte stream that names its file in errors.

mod compressed;
mod decode;
mod header;
mod mission;
mod sensors;

pub use decode::{ByteOrder, DbdFile, Samples, Table, Updates};
pub use header::{ENCODING_VERSION, FileKind, Header};
pub use mission::Mission;
pub use sensors::{Sensor, ValueType, read_cache};

use std::path::Path;

use crate::error::{FormatError, Result};

/// Upper bound on header lines and sensor counts, so a corrupt count cannot make the reader
/// allocate or loop without end. Real files have 14 header lines and at most a few thousand
/// sensors.
const MAX_HEADER_LINES: usize = 1000;
const MAX_SENSORS: usize = 100_000;

/// The byte stream of a file with its origin, for error messages.
struct Stream<'a> {
    path: &'a Path,
    compressed: bool,
    bytes: &'a [u8],
}

impl Stream<'_> {
    fn stream_note(&self) -> &'static str {
        if self.compressed {
            " of the decompressed stream"
        } else {
            ""
        }
    }

    fn corrupt(
        &self,
        offset: usize,
        expected: impl Into<String>,
        found: impl Into<String>,
    ) -> FormatError {
        FormatError::Corrupt {
            path: self.path.to_path_buf(),
            offset: offset as u64,
            stream: self.stream_note(),
            expected: expected.into(),
            found: found.into(),
        }
    }

    fn truncated(&self, offset: usize, what: impl Into<String>) -> FormatError {
        FormatError::Truncated {
            path: self.path.to_path_buf(),
            offset: offset as u64,
            stream: self.stream_note(),
            what: what.into(),
        }
    }

    /// One `\n`-terminated text line starting at `pos`; returns the line and the next offset.
    fn line(&self, pos: usize, what: &str) -> Result<(&str, usize)> {
        let rest = self.bytes.get(pos..).unwrap_or(&[]);
        let Some(len) = rest.iter().take(4096).position(|&b| b == b'\n') else {
            return if rest.len() < 4096 {
                Err(self.truncated(pos, format!("{what} (a text line ending in a newline)")))
            } else {
                Err(self.corrupt(
                    pos,
                    format!("{what} (a text line)"),
                    "no newline in 4096 bytes",
                ))
            };
        };
        let raw = &rest[..len];
        let text = std::str::from_utf8(raw)
            .ok()
            .filter(|t| {
                t.bytes()
                    .all(|b| b.is_ascii() && (b >= 0x20 || b == b'\t' || b == b'\r'))
            })
            .ok_or_else(|| self.corrupt(pos, format!("{what} (ASCII text)"), "non-text bytes"))?;
        Ok((text.trim_end_matches('\r'), pos + len + 1))
    }
}

fn describe_byte(b: Option<&u8>) -> String {
    match b {
        Some(&b) if b.is_ascii_graphic() => format!("{:?} (0x{b:02x})", b as char),
        Some(&b) => format!("0x{b:02x}"),
        None => "the end of the file".into(),
    }
}

/// Converts a Slocum NMEA-style coordinate `±DDDMM.mmmm` to decimal degrees
/// (5415.9907 → 54.266511…). Returns NaN for Slocum's "no fix" markers (|x| > 18000, e.g.
/// 69696969) and non-finite input.
pub fn nmea_to_degrees(ddmm: f64) -> f64 {
    if !ddmm.is_finite() || ddmm.abs() > 18000.0 {
        return f64::NAN;
    }
    let a = ddmm.abs();
    let deg = (a / 100.0).trunc();
    let min = a - 100.0 * deg;
    if min >= 60.0 {
        return f64::NAN;
    }
    (deg + min / 60.0).copysign(ddmm)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nmea_conversion() {
        assert!((nmea_to_degrees(5415.9907) - 54.266_511_666).abs() < 1e-8);
        assert!((nmea_to_degrees(-739.5) + 7.658_333_333).abs() < 1e-8);
        assert!(nmea_to_degrees(69_696_969.0).is_nan());
        assert!(nmea_to_degrees(1075.0).is_nan()); // 75 minutes
    }
}
