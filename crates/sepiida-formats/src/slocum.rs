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

use std::collections::HashMap;
use std::fs;
use std::path::{Path, PathBuf};

use crate::error::{FormatError, Result};

/// The only `encoding_ver` this reader knows (every file in public circulation uses it).
pub const ENCODING_VERSION: u32 = 5;

/// Upper bound on header lines and sensor counts, so a corrupt count cannot make the reader
/// allocate or loop without end. Real files have 14 header lines and at most a few thousand
/// sensors.
const MAX_HEADER_LINES: usize = 1000;
const MAX_SENSORS: usize = 100_000;
/// The largest decompressed size of one LZ4 frame we accept (real frames decompress to at most
/// 64 KiB; a u16 compressed length cannot expand to more than ~16 MiB).
const MAX_FRAME_BYTES: usize = 1 << 24;

/// Which kind of Slocum file this is (from its `filename_extension` header field).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FileKind {
    /// `.dbd`: all flight-computer sensors.
    Dbd,
    /// `.sbd`: the flight-computer subset sent home over Iridium.
    Sbd,
    /// `.mbd`: the flight-computer "medium" subset.
    Mbd,
    /// `.ebd`: all science-computer sensors.
    Ebd,
    /// `.tbd`: the science subset sent home.
    Tbd,
    /// `.nbd`: the science "medium" subset.
    Nbd,
}

impl FileKind {
    /// From the extension (either the plain or the compressed form, any case).
    pub fn from_extension(ext: &str) -> Option<FileKind> {
        match ext.to_ascii_lowercase().as_str() {
            "dbd" | "dcd" => Some(FileKind::Dbd),
            "sbd" | "scd" => Some(FileKind::Sbd),
            "mbd" | "mcd" => Some(FileKind::Mbd),
            "ebd" | "ecd" => Some(FileKind::Ebd),
            "tbd" | "tcd" => Some(FileKind::Tbd),
            "nbd" | "ncd" => Some(FileKind::Nbd),
            _ => None,
        }
    }

    /// Whether the file comes from the science computer (`sci_*` sensors).
    pub fn is_science(self) -> bool {
        matches!(self, FileKind::Ebd | FileKind::Tbd | FileKind::Nbd)
    }

    /// The sensor that holds the cycle time (s since 1970) in this kind of file.
    pub fn time_sensor(self) -> &'static str {
        if self.is_science() {
            "sci_m_present_time"
        } else {
            "m_present_time"
        }
    }
}

/// Byte order of the values, as set by the known-bytes cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ByteOrder {
    /// Most significant byte first.
    Big,
    /// Least significant byte first.
    Little,
}

/// Storage type of a sensor's values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ValueType {
    /// 1-byte signed integer.
    I8,
    /// 2-byte signed integer.
    I16,
    /// IEEE float32.
    F32,
    /// IEEE float64.
    F64,
}

impl ValueType {
    fn from_bytes(bytes: u32) -> Option<ValueType> {
        match bytes {
            1 => Some(ValueType::I8),
            2 => Some(ValueType::I16),
            4 => Some(ValueType::F32),
            8 => Some(ValueType::F64),
            _ => None,
        }
    }

    /// Bytes per value.
    pub fn bytes(self) -> usize {
        match self {
            ValueType::I8 => 1,
            ValueType::I16 => 2,
            ValueType::F32 => 4,
            ValueType::F64 => 8,
        }
    }

    fn decode(self, b: &[u8], order: ByteOrder) -> f64 {
        match (self, order) {
            (ValueType::I8, _) => f64::from(b[0] as i8),
            (ValueType::I16, ByteOrder::Big) => f64::from(i16::from_be_bytes([b[0], b[1]])),
            (ValueType::I16, ByteOrder::Little) => f64::from(i16::from_le_bytes([b[0], b[1]])),
            (ValueType::F32, ByteOrder::Big) => {
                f64::from(f32::from_be_bytes([b[0], b[1], b[2], b[3]]))
            }
            (ValueType::F32, ByteOrder::Little) => {
                f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            }
            (ValueType::F64, ByteOrder::Big) => {
                f64::from_be_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]])
            }
            (ValueType::F64, ByteOrder::Little) => {
                f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]])
            }
        }
    }
}

/// One entry of a sensor list.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensor {
    /// Position in the full sensor list.
    pub index: usize,
    /// Position among the sensors stored in this file (`None` for an `F` entry: listed but not
    /// stored, as most sensors of an `.sbd`).
    pub storage_index: Option<usize>,
    /// Sensor name, e.g. `m_pitch`.
    pub name: String,
    /// Units as written in the list (`rad`, `cc`, `bar`, `nodim`, …).
    pub units: String,
    /// Storage type.
    pub value_type: ValueType,
}

/// The parsed ASCII header.
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    /// Every `key: value` line in file order.
    pub fields: Vec<(String, String)>,
    /// `encoding_ver`.
    pub encoding_version: u32,
    /// `filename_extension` as a kind.
    pub kind: FileKind,
    /// `full_filename` (e.g. `sebastian-2014-204-5-0`).
    pub full_filename: String,
    /// `the8x3_filename` (e.g. `01320000`).
    pub the8x3_filename: String,
    /// `mission_name`.
    pub mission_name: String,
    /// `fileopen_time` as written (e.g. `Thu_Jul_24_12:58:11_2014`).
    pub fileopen_time: String,
    /// `total_num_sensors`.
    pub total_num_sensors: usize,
    /// `sensors_per_cycle`: how many sensors are stored in this file.
    pub sensors_per_cycle: usize,
    /// `state_bytes_per_cycle`.
    pub state_bytes_per_cycle: usize,
    /// `sensor_list_crc`, as written (case kept).
    pub sensor_list_crc: String,
    /// `sensor_list_factored`: the sensor list is in the cache, not in the file.
    pub sensor_list_factored: bool,
}

impl Header {
    /// The value of a header field, if present.
    pub fn get(&self, key: &str) -> Option<&str> {
        self.fields
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
}

/// A column table: one row per data cycle of the file (or mission), one column per requested
/// sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Column names, in the order requested.
    pub names: Vec<String>,
    /// Units per column, from the sensor list.
    pub units: Vec<String>,
    /// Values; NaN where the sensor was not updated in that cycle (state 0). A "same value"
    /// update (state 1) repeats the sensor's previous value.
    pub columns: Vec<Vec<f64>>,
}

impl Table {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The column of a sensor, if requested.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }
}

/// The updated samples of one sensor: only the cycles where it was updated (state 1 or 2),
/// with the cycle time from the file's time sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct Samples {
    /// Sensor name.
    pub name: String,
    /// Units from the sensor list.
    pub units: String,
    /// Cycle time (s since 1970) of each sample; NaN where the time sensor itself was not
    /// updated in that cycle.
    pub time_s: Vec<f64>,
    /// The values.
    pub values: Vec<f64>,
}

/// Which updates [`DbdFile::read_samples`] keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Updates {
    /// New values (state 2) and "same value" updates (state 1).
    #[default]
    All,
    /// Only new values (state 2).
    NewOnly,
}

/// One Slocum data file, opened and validated, with its sensor list.
#[derive(Debug, Clone)]
pub struct DbdFile {
    path: PathBuf,
    compressed: bool,
    header: Header,
    sensors: Vec<Sensor>,
    /// Indices into `sensors` of the stored sensors, in storage order.
    stored: Vec<usize>,
    byte_order: ByteOrder,
    data: Vec<u8>,
    /// Offset of each `d` tag.
    cycles: Vec<usize>,
}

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

/// Decompresses a chain of `[u16 big-endian length][LZ4 block]` frames.
fn decompress_frames(path: &Path, raw: &[u8]) -> Result<Vec<u8>> {
    let mut out = Vec::with_capacity(raw.len() * 4);
    let mut pos = 0;
    let mut frame = 0usize;
    let mut buf = vec![0u8; 1 << 16];
    while pos < raw.len() {
        let Some(len_bytes) = raw.get(pos..pos + 2) else {
            return Err(FormatError::Truncated {
                path: path.to_path_buf(),
                offset: pos as u64,
                stream: "",
                what: format!("the 2-byte length of compressed frame {frame}"),
            });
        };
        let len = usize::from(u16::from_be_bytes([len_bytes[0], len_bytes[1]]));
        let Some(block) = raw.get(pos + 2..pos + 2 + len) else {
            return Err(FormatError::Truncated {
                path: path.to_path_buf(),
                offset: raw.len() as u64,
                stream: "",
                what: format!(
                    "compressed frame {frame} at byte {pos} declares {len} bytes, {} present",
                    raw.len() - pos - 2
                ),
            });
        };
        // The decompressed size is not stored: grow the buffer until the block fits.
        let n = loop {
            match lz4_flex::block::decompress_into(block, &mut buf) {
                Ok(n) => break n,
                Err(lz4_flex::block::DecompressError::OutputTooSmall { .. })
                    if buf.len() < MAX_FRAME_BYTES =>
                {
                    let bigger = buf.len() * 4;
                    buf.resize(bigger, 0);
                }
                Err(e) => {
                    return Err(FormatError::Corrupt {
                        path: path.to_path_buf(),
                        offset: pos as u64,
                        stream: "",
                        expected: format!("an LZ4 block (compressed frame {frame}, {len} bytes)"),
                        found: format!("undecodable data ({e})"),
                    });
                }
            }
        };
        out.extend_from_slice(&buf[..n]);
        pos += 2 + len;
        frame += 1;
    }
    Ok(out)
}

const LABEL: &[u8] = b"dbd_label:";

/// Whether `raw` looks like a compressed file whose text starts with `text`: the first frame's
/// first LZ4 sequence is a run of literals (token high nibble, extended by 255-bytes) that
/// begins with `text`, or with as much of it as the run holds. This tells a compressed Slocum
/// file (even a truncated one) from any other file before decoding.
fn first_literals_start_with(raw: &[u8], text: &[u8]) -> bool {
    let Some(&token) = raw.get(2) else {
        return false;
    };
    let mut len = usize::from(token >> 4);
    let mut pos = 3;
    if len == 15 {
        loop {
            let Some(&b) = raw.get(pos) else {
                return false;
            };
            pos += 1;
            len += usize::from(b);
            if b != 255 {
                break;
            }
        }
    }
    let n = len.min(text.len());
    n > 0 && raw.get(pos..pos + n) == Some(&text[..n])
}

/// Reads a file from disk; see [`unpack`].
fn load(path: &Path) -> Result<(Vec<u8>, bool)> {
    let raw = fs::read(path).map_err(|source| FormatError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    unpack(path, raw)
}

/// Decompresses the file's bytes if it is a compressed Slocum file (recognised by its bytes:
/// an uncompressed file starts with `dbd_label:`, a compressed one with a frame whose first
/// literals are that label).
fn unpack(path: &Path, raw: Vec<u8>) -> Result<(Vec<u8>, bool)> {
    if raw.is_empty() {
        return Err(FormatError::Truncated {
            path: path.to_path_buf(),
            offset: 0,
            stream: "",
            what: "the header (the file is empty)".into(),
        });
    }
    if raw.starts_with(LABEL) {
        return Ok((raw, false));
    }
    if !first_literals_start_with(&raw, LABEL) {
        return Err(FormatError::Corrupt {
            path: path.to_path_buf(),
            offset: 0,
            stream: "",
            expected: "`dbd_label:` (a Slocum binary file) or an LZ4 frame whose text starts with it (a compressed one)".into(),
            found: format!("{:?}", String::from_utf8_lossy(&raw[..raw.len().min(16)])),
        });
    }
    let bytes = decompress_frames(path, &raw)?;
    Ok((bytes, true))
}

fn parse_header(s: &Stream) -> Result<(Header, usize)> {
    let mut fields = Vec::new();
    let mut pos = 0;
    let mut n_tags: Option<usize> = None;
    while fields.len() < n_tags.unwrap_or(MAX_HEADER_LINES) {
        let (line, next) = s.line(pos, "a header line `key: value`")?;
        let Some((k, v)) = line.split_once(':') else {
            return Err(s.corrupt(pos, "a header line `key: value`", format!("{line:?}")));
        };
        let (k, v) = (k.trim().to_string(), v.trim().to_string());
        if k == "num_ascii_tags" {
            let n: usize = v
                .parse()
                .ok()
                .filter(|n| (3..=MAX_HEADER_LINES).contains(n))
                .ok_or_else(|| {
                    s.corrupt(
                        pos,
                        format!("num_ascii_tags in 3..={MAX_HEADER_LINES}"),
                        v.clone(),
                    )
                })?;
            n_tags = Some(n);
        }
        fields.push((k, v));
        pos = next;
        if n_tags.is_none() && fields.len() >= 3 {
            return Err(s.corrupt(0, "num_ascii_tags among the first 3 header lines", "none"));
        }
    }
    let get = |key: &str| -> Result<&str> {
        fields
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
            .ok_or_else(|| s.corrupt(0, format!("a header field `{key}`"), "none"))
    };
    let num = |key: &str, max: usize| -> Result<usize> {
        let v = get(key)?;
        v.parse::<usize>()
            .ok()
            .filter(|n| *n <= max)
            .ok_or_else(|| s.corrupt(0, format!("header `{key}` an integer 0..={max}"), v))
    };
    let encoding_version = num("encoding_ver", u32::MAX as usize)? as u32;
    if encoding_version != ENCODING_VERSION {
        return Err(FormatError::Unsupported {
            path: s.path.to_path_buf(),
            field: "encoding_ver".into(),
            value: encoding_version.to_string(),
            allowed: ENCODING_VERSION.to_string(),
        });
    }
    let ext = get("filename_extension")?;
    let kind = FileKind::from_extension(ext).ok_or_else(|| FormatError::Unsupported {
        path: s.path.to_path_buf(),
        field: "filename_extension".into(),
        value: ext.into(),
        allowed: "dbd, sbd, mbd, ebd, tbd, nbd".into(),
    })?;
    let factored = match get("sensor_list_factored").unwrap_or("0") {
        "0" => false,
        "1" => true,
        other => {
            return Err(s.corrupt(0, "header `sensor_list_factored` 0 or 1", other));
        }
    };
    let text = |key: &str| get(key).unwrap_or("").to_string();
    let header = Header {
        encoding_version,
        kind,
        full_filename: text("full_filename"),
        the8x3_filename: text("the8x3_filename"),
        mission_name: text("mission_name"),
        fileopen_time: text("fileopen_time"),
        total_num_sensors: num("total_num_sensors", MAX_SENSORS)?,
        sensors_per_cycle: num("sensors_per_cycle", MAX_SENSORS)?,
        state_bytes_per_cycle: num("state_bytes_per_cycle", MAX_SENSORS)?,
        sensor_list_crc: get("sensor_list_crc")?.to_string(),
        sensor_list_factored: factored,
        fields: fields.clone(),
    };
    if header.sensors_per_cycle > header.total_num_sensors {
        return Err(s.corrupt(
            0,
            format!(
                "sensors_per_cycle ≤ total_num_sensors ({})",
                header.total_num_sensors
            ),
            header.sensors_per_cycle.to_string(),
        ));
    }
    if header.state_bytes_per_cycle != header.sensors_per_cycle.div_ceil(4) {
        return Err(s.corrupt(
            0,
            format!(
                "state_bytes_per_cycle = ceil(sensors_per_cycle / 4) = {}",
                header.sensors_per_cycle.div_ceil(4)
            ),
            header.state_bytes_per_cycle.to_string(),
        ));
    }
    Ok((header, pos))
}

/// Parses `count` sensor lines starting at `pos`; returns the list and the next offset.
fn parse_sensor_list(s: &Stream, mut pos: usize, count: usize) -> Result<(Vec<Sensor>, usize)> {
    let mut sensors = Vec::with_capacity(count.min(MAX_SENSORS));
    let expected = "a sensor line `s: T|F index storage-index bytes name units`";
    for i in 0..count {
        let (line, next) = s.line(pos, expected)?;
        let f: Vec<&str> = line.split_whitespace().collect();
        let bad = |why: &str| {
            s.corrupt(
                pos,
                format!("{expected} for sensor {i}"),
                format!("{line:?} ({why})"),
            )
        };
        if f.len() < 6 || f[0] != "s:" {
            return Err(bad("not that shape"));
        }
        let stored = match f[1] {
            "T" => true,
            "F" => false,
            _ => return Err(bad("second field not T or F")),
        };
        let index: usize = f[2].parse().map_err(|_| bad("index not an integer"))?;
        if index != i {
            return Err(bad(&format!("index {index}, expected {i}")));
        }
        let storage: i64 = f[3]
            .parse()
            .map_err(|_| bad("storage index not an integer"))?;
        let bytes: u32 = f[4].parse().map_err(|_| bad("bytes not an integer"))?;
        let value_type =
            ValueType::from_bytes(bytes).ok_or_else(|| bad("bytes not 1, 2, 4 or 8"))?;
        let storage_index = match (stored, usize::try_from(storage)) {
            (true, Ok(k)) => Some(k),
            (true, Err(_)) => return Err(bad("stored (T) with a negative storage index")),
            (false, _) => None,
        };
        sensors.push(Sensor {
            index,
            storage_index,
            name: f[5].to_string(),
            units: f.get(6).map_or(String::new(), |u| (*u).to_string()),
            value_type,
        });
        pos = next;
    }
    Ok((sensors, pos))
}

/// Finds `<crc>.cac` (or the compressed `<crc>.ccc`) in `dir`, comparing names without regard
/// to letter case.
fn find_cache(dir: &Path, crc: &str) -> Result<Option<PathBuf>> {
    let entries = fs::read_dir(dir).map_err(|source| FormatError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let want_cac = format!("{}.cac", crc.to_ascii_lowercase());
    let want_ccc = format!("{}.ccc", crc.to_ascii_lowercase());
    let mut ccc = None;
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().to_ascii_lowercase();
        if name == want_cac {
            return Ok(Some(e.path()));
        }
        if name == want_ccc {
            ccc = Some(e.path());
        }
    }
    Ok(ccc)
}

fn check_known_bytes(s: &Stream, pos: usize) -> Result<(ByteOrder, usize)> {
    let b = s.bytes;
    let what =
        "the known-bytes cycle (`s`, `a`, int16 0x1234, float32 123.456, float64 123456789.12345)";
    let Some(k) = b.get(pos..pos + 16) else {
        return Err(s.truncated(pos, what));
    };
    if k[0] != b's' || k[1] != b'a' {
        return Err(s.corrupt(
            pos,
            "`sa` (the known-bytes cycle) after the sensor list",
            format!("{} {}", describe_byte(k.first()), describe_byte(k.get(1))),
        ));
    }
    let order = match [k[2], k[3]] {
        [0x12, 0x34] => ByteOrder::Big,
        [0x34, 0x12] => ByteOrder::Little,
        other => {
            return Err(s.corrupt(
                pos + 2,
                "the int16 0x1234 in either byte order",
                format!("{other:02x?}"),
            ));
        }
    };
    let f32v = ValueType::F32.decode(&k[4..8], order);
    if f32v != f64::from(123.456f32) {
        return Err(s.corrupt(pos + 4, "the float32 123.456", f32v.to_string()));
    }
    let f64v = ValueType::F64.decode(&k[8..16], order);
    if f64v != 123_456_789.123_45 {
        return Err(s.corrupt(pos + 8, "the float64 123456789.12345", f64v.to_string()));
    }
    Ok((order, pos + 16))
}

/// What [`DbdFile::walk`] reports.
enum Event {
    /// A requested sensor was updated in a cycle.
    Value {
        cycle: usize,
        column: usize,
        state: u8,
        value: f64,
    },
    /// A cycle ended.
    EndOfCycle,
}

#[inline]
fn state_of(states: &[u8], j: usize) -> u8 {
    (states[j / 4] >> (6 - 2 * (j % 4))) & 0b11
}

impl DbdFile {
    /// Opens and validates a Slocum file. `cache_dir` is where `<sensor_list_crc>.cac` files are
    /// looked up when the file's sensor list is factored out (`sensor_list_factored: 1`).
    pub fn open(path: impl AsRef<Path>, cache_dir: impl AsRef<Path>) -> Result<DbdFile> {
        let path = path.as_ref();
        let (data, compressed) = load(path)?;
        Self::from_bytes(path, data, compressed, cache_dir.as_ref())
    }

    /// Parses a file already in memory (its bytes as on disk, plain or compressed). `path` is
    /// used in messages only.
    pub fn from_file_bytes(
        path: impl AsRef<Path>,
        raw: Vec<u8>,
        cache_dir: impl AsRef<Path>,
    ) -> Result<DbdFile> {
        let path = path.as_ref();
        let (data, compressed) = unpack(path, raw)?;
        Self::from_bytes(path, data, compressed, cache_dir.as_ref())
    }

    fn from_bytes(
        path: &Path,
        data: Vec<u8>,
        compressed: bool,
        cache_dir: &Path,
    ) -> Result<DbdFile> {
        let s = Stream {
            path,
            compressed,
            bytes: &data,
        };
        if !data.starts_with(LABEL) {
            return Err(s.corrupt(
                0,
                "`dbd_label:` (a Slocum binary file)",
                format!("{:?}", String::from_utf8_lossy(&data[..data.len().min(16)])),
            ));
        }
        let (header, mut pos) = parse_header(&s)?;
        let sensors = if header.sensor_list_factored {
            let cache = find_cache(cache_dir, &header.sensor_list_crc)?.ok_or_else(|| {
                FormatError::MissingCache {
                    path: path.to_path_buf(),
                    crc: header.sensor_list_crc.to_ascii_lowercase(),
                    cache_dir: cache_dir.to_path_buf(),
                }
            })?;
            read_cache(&cache, header.total_num_sensors)?
        } else {
            let (list, next) = parse_sensor_list(&s, pos, header.total_num_sensors)?;
            pos = next;
            list
        };
        // The storage order: the stored sensors sorted by storage index, which must be 0..n.
        let mut stored: Vec<usize> = sensors
            .iter()
            .filter(|x| x.storage_index.is_some())
            .map(|x| x.index)
            .collect();
        stored.sort_by_key(|&i| sensors[i].storage_index);
        if stored.len() != header.sensors_per_cycle
            || stored
                .iter()
                .enumerate()
                .any(|(k, &i)| sensors[i].storage_index != Some(k))
        {
            return Err(s.corrupt(
                0,
                format!(
                    "a sensor list with sensors_per_cycle = {} stored (T) sensors numbered 0..{}",
                    header.sensors_per_cycle, header.sensors_per_cycle
                ),
                format!("{} stored sensors", stored.len()),
            ));
        }
        let (byte_order, first_cycle) = check_known_bytes(&s, pos)?;
        let mut file = DbdFile {
            path: path.to_path_buf(),
            compressed,
            header,
            sensors,
            stored,
            byte_order,
            data: Vec::new(),
            cycles: Vec::new(),
        };
        file.cycles = file.index_cycles(&s, first_cycle)?;
        file.data = data;
        Ok(file)
    }

    /// Walks every cycle once, checking tags, state bits and lengths.
    fn index_cycles(&self, s: &Stream, mut pos: usize) -> Result<Vec<usize>> {
        let b = s.bytes;
        let nstate = self.header.state_bytes_per_cycle;
        let sizes: Vec<usize> = self
            .stored
            .iter()
            .map(|&i| self.sensors[i].value_type.bytes())
            .collect();
        let mut cycles = Vec::new();
        loop {
            match b.get(pos) {
                Some(b'd') => {}
                Some(b'X') => return Ok(cycles),
                // Newer glider software closes files without the `X` tag; the data then end
                // exactly at a cycle boundary (a file cut inside a cycle fails below).
                None => return Ok(cycles),
                other => {
                    return Err(s.corrupt(
                        pos,
                        format!("`d` (data cycle {}) or `X` (end of data)", cycles.len()),
                        describe_byte(other),
                    ));
                }
            }
            let Some(states) = b.get(pos + 1..pos + 1 + nstate) else {
                return Err(s.truncated(
                    pos + 1,
                    format!("the {nstate} state bytes of data cycle {}", cycles.len()),
                ));
            };
            let mut len = 0;
            for (j, size) in sizes.iter().enumerate() {
                match state_of(states, j) {
                    0 | 1 => {}
                    2 => len += size,
                    _ => {
                        let name = &self.sensors[self.stored[j]].name;
                        return Err(s.corrupt(
                            pos + 1 + j / 4,
                            format!(
                                "state bits 0, 1 or 2 for `{name}` in data cycle {}",
                                cycles.len()
                            ),
                            "3",
                        ));
                    }
                }
            }
            let end = pos + 1 + nstate + len;
            if end > b.len() {
                return Err(s.truncated(
                    b.len(),
                    format!(
                        "data cycle {} at byte {pos} needs {} bytes of values",
                        cycles.len(),
                        len
                    ),
                ));
            }
            cycles.push(pos);
            pos = end;
        }
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Whether the file was LZ4-compressed on disk.
    pub fn is_compressed(&self) -> bool {
        self.compressed
    }

    /// The header.
    pub fn header(&self) -> &Header {
        &self.header
    }

    /// The full sensor list (stored and not stored).
    pub fn sensors(&self) -> &[Sensor] {
        &self.sensors
    }

    /// The sensors stored in this file, in storage order.
    pub fn stored_sensors(&self) -> impl Iterator<Item = &Sensor> {
        self.stored.iter().map(|&i| &self.sensors[i])
    }

    /// A sensor by name, if stored in this file.
    pub fn sensor(&self, name: &str) -> Option<&Sensor> {
        self.sensors
            .iter()
            .find(|x| x.name == name && x.storage_index.is_some())
    }

    /// Byte order of the values.
    pub fn byte_order(&self) -> ByteOrder {
        self.byte_order
    }

    /// Number of data cycles.
    pub fn cycle_count(&self) -> usize {
        self.cycles.len()
    }

    fn storage_indices(&self, names: &[&str]) -> Result<Vec<usize>> {
        names
            .iter()
            .map(|&name| match self.sensors.iter().find(|x| x.name == name) {
                Some(Sensor {
                    storage_index: Some(k),
                    ..
                }) => Ok(*k),
                Some(_) => Err(FormatError::NoSuchVariable {
                    path: self.path.clone(),
                    kind: "sensor",
                    name: name.to_string(),
                    hint: " (it is in the sensor list but marked F: not stored in this file)"
                        .into(),
                }),
                None => Err(FormatError::NoSuchVariable {
                    path: self.path.clone(),
                    kind: "sensor",
                    name: name.to_string(),
                    hint: String::new(),
                }),
            })
            .collect()
    }

    /// Walks the cycles and reports, for every requested sensor (by column) that was updated
    /// in a cycle, its state (1 same value, 2 new value) and value, then the end of the cycle.
    fn walk(&self, columns: &[usize], mut on: impl FnMut(Event)) {
        // column(s) per storage index
        let mut wanted: HashMap<usize, Vec<usize>> = HashMap::new();
        for (c, &k) in columns.iter().enumerate() {
            wanted.entry(k).or_default().push(c);
        }
        let last_needed = columns.iter().copied().max().unwrap_or(0);
        let mut last = vec![f64::NAN; columns.len()];
        let nstate = self.header.state_bytes_per_cycle;
        for (cycle, &start) in self.cycles.iter().enumerate() {
            // Offsets were validated by index_cycles, so the slicing below cannot fail.
            let states = &self.data[start + 1..start + 1 + nstate];
            let mut pos = start + 1 + nstate;
            for (j, &i) in self.stored.iter().enumerate().take(last_needed + 1) {
                let state = state_of(states, j);
                let vt = self.sensors[i].value_type;
                let value = if state == 2 {
                    let v = vt.decode(&self.data[pos..pos + vt.bytes()], self.byte_order);
                    pos += vt.bytes();
                    Some(v)
                } else {
                    None
                };
                if state != 0
                    && let Some(cols) = wanted.get(&j)
                {
                    for &column in cols {
                        if let Some(v) = value {
                            last[column] = v;
                        }
                        on(Event::Value {
                            cycle,
                            column,
                            state,
                            value: last[column],
                        });
                    }
                }
            }
            on(Event::EndOfCycle);
        }
    }

    /// Reads sensors into a table with one row per data cycle: NaN where a sensor was not
    /// updated, the previous value where it was updated with the same value.
    pub fn read(&self, names: &[&str]) -> Result<Table> {
        self.read_with(names, Updates::All)
    }

    /// As [`DbdFile::read`]; with [`Updates::NewOnly`] a "same value" update (state 1) reads
    /// as NaN too, so that only cycles with a newly transmitted value are finite.
    pub fn read_with(&self, names: &[&str], updates: Updates) -> Result<Table> {
        let ks = self.storage_indices(names)?;
        let n = self.cycles.len();
        let mut columns = vec![vec![f64::NAN; n]; names.len()];
        self.walk(&ks, |event| {
            if let Event::Value {
                cycle,
                column,
                state,
                value,
            } = event
                && (state == 2 || updates == Updates::All)
            {
                columns[column][cycle] = value;
            }
        });
        Ok(Table {
            names: names.iter().map(|s| s.to_string()).collect(),
            units: ks
                .iter()
                .map(|&k| self.sensors[self.stored[k]].units.clone())
                .collect(),
            columns,
        })
    }

    /// Reads only the updated samples of each sensor, each with the cycle time from the
    /// file's time sensor ([`FileKind::time_sensor`]).
    pub fn read_samples(&self, names: &[&str], updates: Updates) -> Result<Vec<Samples>> {
        self.read_samples_timed(names, self.header.kind.time_sensor(), updates)
    }

    /// As [`DbdFile::read_samples`], with the time taken from `time_sensor`.
    pub fn read_samples_timed(
        &self,
        names: &[&str],
        time_sensor: &str,
        updates: Updates,
    ) -> Result<Vec<Samples>> {
        let mut all: Vec<&str> = vec![time_sensor];
        all.extend_from_slice(names);
        let ks = self.storage_indices(&all)?;
        let mut out: Vec<Samples> = names
            .iter()
            .zip(&ks[1..])
            .map(|(name, &k)| Samples {
                name: name.to_string(),
                units: self.sensors[self.stored[k]].units.clone(),
                time_s: Vec::new(),
                values: Vec::new(),
            })
            .collect();
        // The time sensor may be stored after the sensors: collect the cycle's values and
        // attach the time at the end of the cycle.
        let mut t_now = f64::NAN;
        let mut pending: Vec<(usize, f64)> = Vec::new();
        self.walk(&ks, |event| match event {
            Event::Value {
                column: 0, value, ..
            } => t_now = value,
            Event::Value {
                column,
                state,
                value,
                ..
            } => {
                if updates == Updates::All || state == 2 {
                    pending.push((column - 1, value));
                }
            }
            Event::EndOfCycle => {
                for (c, v) in pending.drain(..) {
                    out[c].time_s.push(t_now);
                    out[c].values.push(v);
                }
                t_now = f64::NAN;
            }
        });
        Ok(out)
    }

    /// The first and last finite value of the file's time sensor, if it has any.
    pub fn time_range(&self) -> Option<(f64, f64)> {
        let t = self.read(&[self.header.kind.time_sensor()]).ok()?;
        let col = &t.columns[0];
        let first = col.iter().copied().find(|v| v.is_finite())?;
        let last = col.iter().rev().copied().find(|v| v.is_finite())?;
        Some((first, last))
    }
}

/// Reads a sensor-list cache (`.cac`, or LZ4-compressed `.ccc`).
pub fn read_cache(path: &Path, expected_sensors: usize) -> Result<Vec<Sensor>> {
    let raw = fs::read(path).map_err(|source| FormatError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let (bytes, compressed) = if raw.starts_with(b"s:") {
        (raw, false)
    } else if first_literals_start_with(&raw, b"s:") {
        (decompress_frames(path, &raw)?, true)
    } else {
        return Err(FormatError::Corrupt {
            path: path.to_path_buf(),
            offset: 0,
            stream: "",
            expected: "sensor lines `s: …` (a .cac cache) or LZ4 frames of them (a .ccc)".into(),
            found: format!("{:?}", String::from_utf8_lossy(&raw[..raw.len().min(16)])),
        });
    };
    let s = Stream {
        path,
        compressed,
        bytes: &bytes,
    };
    let (list, _) = parse_sensor_list(&s, 0, expected_sensors)?;
    Ok(list)
}

/// Several Slocum files of one kind read as one time series, in time order (by the first
/// value of their time sensor).
#[derive(Debug, Clone)]
pub struct Mission {
    files: Vec<DbdFile>,
}

impl Mission {
    /// Opens every file and orders them by time. Files without any cycle time are kept (at the
    /// end) but contribute rows only to [`Mission::read`].
    pub fn open<P: AsRef<Path>>(paths: &[P], cache_dir: impl AsRef<Path>) -> Result<Mission> {
        let files = paths
            .iter()
            .map(|p| DbdFile::open(p, cache_dir.as_ref()))
            .collect::<Result<Vec<_>>>()?;
        Mission::from_files(files)
    }

    /// Orders already opened files by time. All must be flight-computer files or all science
    /// files.
    pub fn from_files(files: Vec<DbdFile>) -> Result<Mission> {
        if let Some(first) = files.first() {
            let science = first.header.kind.is_science();
            if let Some(other) = files.iter().find(|f| f.header.kind.is_science() != science) {
                return Err(FormatError::Inconsistent {
                    what: format!(
                        "{} ({:?}) and {} ({:?}) mix flight-computer and science files in one mission",
                        first.path.display(),
                        first.header.kind,
                        other.path.display(),
                        other.header.kind
                    ),
                });
            }
        }
        // each file's first time, read once
        let mut keyed: Vec<(f64, DbdFile)> = files
            .into_iter()
            .map(|f| (f.time_range().map_or(f64::INFINITY, |r| r.0), f))
            .collect();
        keyed.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(Mission {
            files: keyed.into_iter().map(|(_, f)| f).collect(),
        })
    }

    /// The files in time order.
    pub fn files(&self) -> &[DbdFile] {
        &self.files
    }

    /// Concatenates [`DbdFile::read`] over the files. A sensor missing from some files reads
    /// as NaN there; a sensor in none of them is an error.
    pub fn read(&self, names: &[&str]) -> Result<Table> {
        self.read_with(names, Updates::All)
    }

    /// As [`Mission::read`], with the choice of [`DbdFile::read_with`].
    pub fn read_with(&self, names: &[&str], updates: Updates) -> Result<Table> {
        self.check_names(names)?;
        let mut out = Table {
            names: names.iter().map(|s| s.to_string()).collect(),
            units: vec![String::new(); names.len()],
            columns: vec![Vec::new(); names.len()],
        };
        for f in &self.files {
            let present: Vec<&str> = names
                .iter()
                .copied()
                .filter(|n| f.sensor(n).is_some())
                .collect();
            let t = f.read_with(&present, updates)?;
            for (c, name) in names.iter().enumerate() {
                match t.column(name) {
                    Some(col) => {
                        out.columns[c].extend_from_slice(col);
                        if out.units[c].is_empty() {
                            out.units[c] =
                                f.sensor(name).map_or(String::new(), |x| x.units.clone());
                        }
                    }
                    None => out.columns[c].extend(std::iter::repeat_n(f64::NAN, f.cycle_count())),
                }
            }
        }
        Ok(out)
    }

    /// Concatenates [`DbdFile::read_samples`] over the files (files lacking a sensor add
    /// nothing to it).
    pub fn read_samples(&self, names: &[&str], updates: Updates) -> Result<Vec<Samples>> {
        self.check_names(names)?;
        let mut out: Vec<Samples> = names
            .iter()
            .map(|n| Samples {
                name: n.to_string(),
                units: String::new(),
                time_s: Vec::new(),
                values: Vec::new(),
            })
            .collect();
        for f in &self.files {
            let present: Vec<&str> = names
                .iter()
                .copied()
                .filter(|n| f.sensor(n).is_some())
                .collect();
            if f.sensor(f.header.kind.time_sensor()).is_none() {
                continue;
            }
            for s in f.read_samples(&present, updates)? {
                let c = names.iter().position(|n| *n == s.name).unwrap_or(0);
                if out[c].units.is_empty() {
                    out[c].units = s.units;
                }
                out[c].time_s.extend(s.time_s);
                out[c].values.extend(s.values);
            }
        }
        Ok(out)
    }

    fn check_names(&self, names: &[&str]) -> Result<()> {
        let Some(first) = self.files.first() else {
            return Err(FormatError::Inconsistent {
                what: "a mission with no files".into(),
            });
        };
        for name in names {
            if !self.files.iter().any(|f| f.sensor(name).is_some()) {
                return Err(FormatError::NoSuchVariable {
                    path: first.path.clone(),
                    kind: "sensor",
                    name: name.to_string(),
                    hint: format!(
                        " nor in the other {} files of the mission",
                        self.files.len() - 1
                    ),
                });
            }
        }
        Ok(())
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

    #[test]
    fn state_bits_first_sensor_is_high_bits() {
        let states = [0b10_01_00_10u8, 0b01_000000];
        assert_eq!(state_of(&states, 0), 2);
        assert_eq!(state_of(&states, 1), 1);
        assert_eq!(state_of(&states, 2), 0);
        assert_eq!(state_of(&states, 3), 2);
        assert_eq!(state_of(&states, 4), 1);
    }

    #[test]
    fn kinds_from_extensions() {
        assert_eq!(FileKind::from_extension("DCD"), Some(FileKind::Dbd));
        assert_eq!(FileKind::from_extension("tcd"), Some(FileKind::Tbd));
        assert!(FileKind::Ebd.is_science());
        assert_eq!(FileKind::Sbd.time_sensor(), "m_present_time");
        assert_eq!(FileKind::from_extension("mlg"), None);
    }
}
