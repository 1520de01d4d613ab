//! Decoding a data file: the known-bytes cycle, the state bits and values of every cycle,
//! read into tables or samples.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use super::compressed::LABEL;
use super::compressed::{load, unpack};
use super::header::{Header, parse_header};
use super::sensors::{Sensor, ValueType, find_cache, parse_sensor_list, read_cache};
use super::{Stream, describe_byte};
use crate::error::{FormatError, Result};

/// Byte order of the values, as set by the known-bytes cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ByteOrder {
    /// Most significant byte first.
    Big,
    /// Least significant byte first.
    Little,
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
    pub(super) path: PathBuf,
    compressed: bool,
    pub(super) header: Header,
    sensors: Vec<Sensor>,
    /// Indices into `sensors` of the stored sensors, in storage order.
    stored: Vec<usize>,
    byte_order: ByteOrder,
    data: Vec<u8>,
    /// Offset of each `d` tag.
    cycles: Vec<usize>,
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
    /// file's time sensor ([`FileKind::time_sensor`](super::FileKind::time_sensor)).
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn state_bits_first_sensor_is_high_bits() {
        let states = [0b10_01_00_10u8, 0b01_000000];
        assert_eq!(state_of(&states, 0), 2);
        assert_eq!(state_of(&states, 1), 1);
        assert_eq!(state_of(&states, 2), 0);
        assert_eq!(state_of(&states, 3), 2);
        assert_eq!(state_of(&states, 4), 1);
    }
}
