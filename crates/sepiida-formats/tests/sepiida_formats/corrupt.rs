//! Tier 1: truncated, corrupt and mutated Slocum files give errors that name the file and the
//! byte offset, never panics (a bounded fuzz-lite over every prefix and many mutations).

use sepiida_formats::FormatError;
use sepiida_formats::slocum::DbdFile;

use crate::synth::{Cell, Rng, SynthFile, compress, scratch, sensor};

fn small_file() -> SynthFile {
    let mut f = SynthFile::new(
        "ebd",
        vec![
            sensor("sci_m_present_time", "timestamp", 8),
            sensor("sci_water_pressure", "bar", 4),
            sensor("sci_flag", "bool", 1),
            sensor("sci_count", "nodim", 2),
            sensor("sci_water_temp", "degc", 4),
        ],
    );
    f.cycles = (0..20)
        .map(|i| {
            let t = 1.7e9 + f64::from(i);
            vec![
                Cell::New(t),
                if i % 3 == 0 {
                    Cell::Same
                } else {
                    Cell::New(f64::from(i) * 0.5)
                },
                Cell::New(f64::from(i % 2)),
                if i % 4 == 0 {
                    Cell::NotUpdated
                } else {
                    Cell::New(f64::from(i) * 100.0)
                },
                Cell::New(10.0 + f64::from(i) * 0.125),
            ]
        })
        .collect();
    f
}

fn open_bytes(dir: &std::path::Path, name: &str, bytes: &[u8]) -> sepiida_formats::Result<DbdFile> {
    // in memory: the same parsing as DbdFile::open without a slow file write per case
    DbdFile::from_file_bytes(dir.join(name), bytes.to_vec(), dir)
}

/// Reads everything the file offers (so the value decoding runs too).
fn read_all(d: &DbdFile) {
    let names: Vec<String> = d.stored_sensors().map(|s| s.name.clone()).collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let t = d.read(&names).unwrap();
    assert_eq!(t.len(), d.cycle_count());
}

#[test]
fn every_prefix_is_an_error_or_a_shorter_valid_file() {
    let dir = scratch("prefixes");
    let full_file = small_file();
    for compressed in [false, true] {
        let full = full_file.bytes();
        let reference = open_bytes(&dir, "full.ebd", &full).unwrap();
        let want = reference.read(&["sci_water_temp"]).unwrap().columns[0].clone();
        let data = if compressed {
            compress(&full)
        } else {
            full.clone()
        };
        let name = if compressed { "p.ecd" } else { "p.ebd" };
        let mut ok = 0;
        for len in 0..data.len() {
            match open_bytes(&dir, name, &data[..len]) {
                Ok(d) => {
                    // a file cut exactly after a cycle is a valid shorter file
                    ok += 1;
                    assert!(d.cycle_count() <= 20);
                    let got = d.read(&["sci_water_temp"]).unwrap().columns[0].clone();
                    assert_eq!(got, want[..got.len()].to_vec());
                }
                Err(e) => {
                    let msg = e.to_string();
                    assert!(msg.contains(name), "{msg}");
                    assert!(
                        matches!(
                            e,
                            FormatError::Truncated { .. } | FormatError::Corrupt { .. }
                        ),
                        "prefix {len}: {e:?}"
                    );
                }
            }
        }
        assert!(ok >= 1, "some prefixes end at a cycle boundary");
    }
}

#[test]
fn mutated_files_never_panic() {
    let dir = scratch("mutations");
    let base = small_file().bytes();
    let mut rng = Rng(2026);
    let mut opened = 0;
    for i in 0..3000 {
        let mut b = base.clone();
        for _ in 0..1 + rng.below(4) {
            let at = rng.below(b.len() as u64) as usize;
            match rng.below(4) {
                0 => b[at] = rng.below(256) as u8,
                1 => b[at] ^= 1 << rng.below(8),
                2 => {
                    b.remove(at);
                }
                _ => b.insert(at, rng.below(256) as u8),
            }
        }
        if i % 3 == 0 {
            b = compress(&b);
            let at = rng.below(b.len() as u64) as usize;
            if i % 2 == 0 {
                b[at] = rng.below(256) as u8;
            }
        }
        if let Ok(d) = open_bytes(&dir, "m.ebd", &b) {
            opened += 1;
            read_all(&d);
        }
    }
    // Most mutations of values keep a valid file; most of the header or tags do not.
    assert!(opened > 100 && opened < 3000, "{opened}");
}

#[test]
fn specific_corruptions_name_offset_and_expectation() {
    let dir = scratch("specific");
    let f = small_file();
    let good = f.bytes();
    let sa = good.windows(2).position(|w| w == b"sa").unwrap();

    let mut b = good.clone();
    b[sa + 4] ^= 0xff; // the float32 123.456
    let e = open_bytes(&dir, "k.ebd", &b).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains(&format!("byte {}", sa + 4)) && msg.contains("123.456"),
        "{msg}"
    );

    let mut b = good.clone();
    b[sa + 2] = 0x99; // neither byte order
    let msg = open_bytes(&dir, "k.ebd", &b).unwrap_err().to_string();
    assert!(msg.contains("0x1234"), "{msg}");

    let mut b = good.clone();
    b[sa + 16] = b'q'; // first cycle tag
    let msg = open_bytes(&dir, "k.ebd", &b).unwrap_err().to_string();
    assert!(
        msg.contains(&format!("byte {}", sa + 16)) && msg.contains("`d`") && msg.contains("'q'"),
        "{msg}"
    );

    let mut b = good.clone();
    b[sa + 17] = 0b1100_0000; // state 3 for the first sensor
    let msg = open_bytes(&dir, "k.ebd", &b).unwrap_err().to_string();
    assert!(
        msg.contains("sci_m_present_time") && msg.contains("state bits"),
        "{msg}"
    );

    let mut g = f.clone();
    g.encoding_ver = 6;
    let e = open_bytes(&dir, "v.ebd", &g.bytes()).unwrap_err();
    assert!(matches!(e, FormatError::Unsupported { .. }), "{e}");
    assert!(e.to_string().contains("encoding_ver"));

    let e = open_bytes(&dir, "empty.ebd", &[]).unwrap_err();
    assert!(matches!(e, FormatError::Truncated { offset: 0, .. }), "{e}");

    let e = open_bytes(&dir, "text.ebd", b"hello world, not a glider file\n").unwrap_err();
    assert!(e.to_string().contains("dbd_label"), "{e}");

    // a bad sensor line: bytes 3
    let line = b"s: T    2    2 1 sci_flag";
    let at = good.windows(line.len()).position(|w| w == line).unwrap();
    let mut b = good.clone();
    b[at + line.len() - 10] = b'3';
    let msg = open_bytes(&dir, "s.ebd", &b).unwrap_err().to_string();
    assert!(
        msg.contains("sensor 2") && msg.contains("bytes not 1, 2, 4 or 8"),
        "{msg}"
    );

    // cut in the middle of a compressed frame
    let c = compress(&good);
    let e = open_bytes(&dir, "c.ecd", &c[..c.len() - 3]).unwrap_err();
    assert!(matches!(e, FormatError::Truncated { .. }), "{e}");
    assert!(e.to_string().contains("compressed frame"), "{e}");
}
