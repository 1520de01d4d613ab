//! The ASCII header of a Slocum file: its `key: value` lines, the file kind they name.

use super::{MAX_HEADER_LINES, MAX_SENSORS, Stream};
use crate::error::{FormatError, Result};

/// The only `encoding_ver` this reader knows (every file in public circulation uses it).
pub const ENCODING_VERSION: u32 = 5;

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

pub(super) fn parse_header(s: &Stream) -> Result<(Header, usize)> {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_from_extensions() {
        assert_eq!(FileKind::from_extension("DCD"), Some(FileKind::Dbd));
        assert_eq!(FileKind::from_extension("tcd"), Some(FileKind::Tbd));
        assert!(FileKind::Ebd.is_science());
        assert_eq!(FileKind::Sbd.time_sensor(), "m_present_time");
        assert_eq!(FileKind::from_extension("mlg"), None);
    }
}
