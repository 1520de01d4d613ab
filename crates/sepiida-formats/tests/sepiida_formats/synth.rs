//! A test-only writer of Slocum files, written from the format description (see the crate's
//! `slocum` module docs): header, sensor list or cache, known-bytes cycle, data cycles, `X`.

use std::path::{Path, PathBuf};

/// One sensor-list entry.
#[derive(Clone, Debug)]
pub struct SynthSensor {
    pub name: String,
    pub units: String,
    pub bytes: u8,
    pub stored: bool,
}

pub fn sensor(name: &str, units: &str, bytes: u8) -> SynthSensor {
    SynthSensor {
        name: name.into(),
        units: units.into(),
        bytes,
        stored: true,
    }
}

/// What one stored sensor does in one cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cell {
    NotUpdated,
    Same,
    New(f64),
}

/// A synthetic file: the sensor list and, per cycle, one cell per *stored* sensor.
#[derive(Clone, Debug)]
pub struct SynthFile {
    pub extension: &'static str,
    pub sensors: Vec<SynthSensor>,
    pub cycles: Vec<Vec<Cell>>,
    pub big_endian: bool,
    pub factored: bool,
    pub end_tag: bool,
    pub crc: String,
    pub encoding_ver: u32,
}

impl SynthFile {
    pub fn new(extension: &'static str, sensors: Vec<SynthSensor>) -> SynthFile {
        SynthFile {
            extension,
            sensors,
            cycles: Vec::new(),
            big_endian: true,
            factored: false,
            end_tag: true,
            crc: "1a2b3c4d".into(),
            encoding_ver: 5,
        }
    }

    pub fn stored(&self) -> Vec<&SynthSensor> {
        self.sensors.iter().filter(|s| s.stored).collect()
    }

    /// The sensor-list lines (as in a file or a .cac).
    pub fn sensor_list(&self) -> String {
        let mut k = 0;
        let mut out = String::new();
        for (i, s) in self.sensors.iter().enumerate() {
            let storage = if s.stored {
                k += 1;
                (k - 1).to_string()
            } else {
                "-1".into()
            };
            out += &format!(
                "s: {} {:4} {:>4} {} {} {}\n",
                if s.stored { "T" } else { "F" },
                i,
                storage,
                s.bytes,
                s.name,
                s.units
            );
        }
        out
    }

    fn put(&self, out: &mut Vec<u8>, bytes: u8, v: f64) {
        macro_rules! push {
            ($x:expr) => {
                if self.big_endian {
                    out.extend_from_slice(&$x.to_be_bytes())
                } else {
                    out.extend_from_slice(&$x.to_le_bytes())
                }
            };
        }
        match bytes {
            1 => out.push(v as i8 as u8),
            2 => push!(v as i16),
            4 => push!(v as f32),
            8 => push!(v),
            _ => panic!("bytes {bytes}"),
        }
    }

    /// The uncompressed file.
    pub fn bytes(&self) -> Vec<u8> {
        let stored = self.stored();
        let header = [
            ("dbd_label", "DBD(dinkum_binary_data)file".to_string()),
            ("encoding_ver", self.encoding_ver.to_string()),
            ("num_ascii_tags", "14".into()),
            ("all_sensors", "T".into()),
            ("the8x3_filename", "01230000".into()),
            ("full_filename", "synth-2026-001-0-0".into()),
            ("filename_extension", self.extension.into()),
            ("mission_name", "SYNTH.MI".into()),
            ("fileopen_time", "Thu_Jan__1_00:00:00_2026".into()),
            ("total_num_sensors", self.sensors.len().to_string()),
            ("sensors_per_cycle", stored.len().to_string()),
            (
                "state_bytes_per_cycle",
                stored.len().div_ceil(4).to_string(),
            ),
            ("sensor_list_crc", self.crc.clone()),
            (
                "sensor_list_factored",
                if self.factored { "1" } else { "0" }.into(),
            ),
        ];
        let mut out = Vec::new();
        for (k, v) in header {
            out.extend_from_slice(format!("{k}:    {v}\n").as_bytes());
        }
        if !self.factored {
            out.extend_from_slice(self.sensor_list().as_bytes());
        }
        out.extend_from_slice(b"sa");
        self.put(&mut out, 2, f64::from(0x1234i16));
        self.put(&mut out, 4, f64::from(123.456f32));
        self.put(&mut out, 8, 123_456_789.123_45);
        for cycle in &self.cycles {
            assert_eq!(cycle.len(), stored.len());
            out.push(b'd');
            let mut states = vec![0u8; stored.len().div_ceil(4)];
            for (j, c) in cycle.iter().enumerate() {
                let st = match c {
                    Cell::NotUpdated => 0,
                    Cell::Same => 1,
                    Cell::New(_) => 2,
                };
                states[j / 4] |= st << (6 - 2 * (j % 4));
            }
            out.extend_from_slice(&states);
            for (c, s) in cycle.iter().zip(&stored) {
                if let Cell::New(v) = c {
                    self.put(&mut out, s.bytes, *v);
                }
            }
        }
        if self.end_tag {
            out.push(b'X');
        }
        out
    }

    /// Writes the file (and, if factored, its cache `<crc>.cac` into `cache_dir`).
    pub fn write(&self, dir: &Path, stem: &str, cache_dir: &Path, compressed: bool) -> PathBuf {
        let bytes = self.bytes();
        let (ext, data) = if compressed {
            let cext = self.extension.replace("bd", "cd");
            (cext, compress(&bytes))
        } else {
            (self.extension.to_string(), bytes)
        };
        let path = dir.join(format!("{stem}.{ext}"));
        std::fs::write(&path, data).unwrap();
        if self.factored {
            std::fs::create_dir_all(cache_dir).unwrap();
            std::fs::write(
                cache_dir.join(format!("{}.cac", self.crc)),
                self.sensor_list(),
            )
            .unwrap();
        }
        path
    }
}

/// The Slocum compressed form: frames of a big-endian u16 length and one LZ4 block, each block
/// compressing at most `chunk` bytes.
pub fn compress_chunked(bytes: &[u8], chunk: usize) -> Vec<u8> {
    let mut out = Vec::new();
    for piece in bytes.chunks(chunk) {
        let block = lz4_flex::block::compress(piece);
        out.extend_from_slice(&u16::try_from(block.len()).unwrap().to_be_bytes());
        out.extend_from_slice(&block);
    }
    out
}

pub fn compress(bytes: &[u8]) -> Vec<u8> {
    compress_chunked(bytes, 1000)
}

/// A deterministic pseudo-random generator (SplitMix64), so failures reproduce.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n
    }
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A fresh scratch folder under the target directory.
pub fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("sepiida-formats")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
