//! The sensor list: in the file, or factored out into the `<sensor_list_crc>.cac` cache.

use std::fs;
use std::path::{Path, PathBuf};

use super::compressed::{decompress_frames, first_literals_start_with};
use super::decode::ByteOrder;
use super::{MAX_SENSORS, Stream};
use crate::error::{FormatError, Result};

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

    pub(super) fn decode(self, b: &[u8], order: ByteOrder) -> f64 {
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

/// Parses `count` sensor lines starting at `pos`; returns the list and the next offset.
pub(super) fn parse_sensor_list(
    s: &Stream,
    mut pos: usize,
    count: usize,
) -> Result<(Vec<Sensor>, usize)> {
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
pub(super) fn find_cache(dir: &Path, crc: &str) -> Result<Option<PathBuf>> {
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
