//! Tier 1: synthetic Slocum files written by `synth` read back exactly, in both byte orders,
//! with the sensor list in the file or factored into a cache, plain or compressed.

use sepiida_formats::FormatError;
use sepiida_formats::slocum::{ByteOrder, DbdFile, Mission, Updates};

use crate::synth::{Cell, Rng, SynthFile, SynthSensor, scratch, sensor};

/// A flight-computer file with every value type, a not-stored (F) sensor, and random states.
fn random_file(seed: u64, cycles: usize) -> SynthFile {
    let mut sensors = vec![
        sensor("m_present_time", "timestamp", 8),
        sensor("m_pitch", "rad", 4),
        sensor("c_mode", "enum", 1),
        sensor("m_counts", "nodim", 2),
        sensor("m_depth", "m", 4),
        sensor("m_not_here", "X", 4),
        sensor("m_gps_lat", "lat", 8),
    ];
    sensors[5].stored = false;
    let mut f = SynthFile::new("dbd", sensors);
    let mut rng = Rng(seed);
    let n_stored = f.stored().len();
    let bytes: Vec<u8> = f.stored().iter().map(|s| s.bytes).collect();
    for c in 0..cycles {
        let mut cycle = Vec::with_capacity(n_stored);
        for (j, &b) in bytes.iter().enumerate() {
            let value = match b {
                1 => (rng.below(256) as i64 - 128) as f64,
                2 => (rng.below(65536) as i64 - 32768) as f64,
                4 => f64::from((rng.unit() * 200.0 - 100.0) as f32),
                _ => 1.7e9 + c as f64 * 4.0 + rng.unit(),
            };
            // the time is new every cycle; the first cycle sends everything, as real files do
            cycle.push(if j == 0 || c == 0 {
                Cell::New(value)
            } else {
                match rng.below(3) {
                    0 => Cell::NotUpdated,
                    1 => Cell::Same,
                    _ => Cell::New(value),
                }
            });
        }
        f.cycles.push(cycle);
    }
    f
}

/// The table the reader must produce, computed from the cells.
fn expected(f: &SynthFile, updates: Updates) -> Vec<Vec<f64>> {
    let n = f.stored().len();
    let mut last = vec![f64::NAN; n];
    let mut cols = vec![Vec::new(); n];
    for cycle in &f.cycles {
        for (j, c) in cycle.iter().enumerate() {
            let v = match (c, updates) {
                (Cell::NotUpdated, _) => f64::NAN,
                (Cell::Same, Updates::All) => last[j],
                (Cell::Same, Updates::NewOnly) => f64::NAN,
                (Cell::New(v), _) => {
                    last[j] = *v;
                    *v
                }
            };
            cols[j].push(v);
        }
    }
    cols
}

fn same(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
}

#[test]
fn round_trip_both_byte_orders_factored_or_not_plain_or_compressed() {
    let dir = scratch("round_trip");
    let cache = dir.join("cache");
    std::fs::create_dir_all(&cache).unwrap();
    let mut k = 0;
    for big_endian in [true, false] {
        for factored in [false, true] {
            for compressed in [false, true] {
                for end_tag in [true, false] {
                    k += 1;
                    let mut f = random_file(k, 300);
                    f.big_endian = big_endian;
                    f.factored = factored;
                    f.end_tag = end_tag;
                    f.crc = format!("{:08x}", 0xabc0_0000u32 + k as u32);
                    let path = f.write(&dir, &format!("file{k}"), &cache, compressed);
                    let d = DbdFile::open(&path, &cache).unwrap_or_else(|e| panic!("{e}"));
                    assert_eq!(
                        d.byte_order(),
                        if big_endian {
                            ByteOrder::Big
                        } else {
                            ByteOrder::Little
                        }
                    );
                    assert_eq!(d.is_compressed(), compressed);
                    assert_eq!(d.header().sensor_list_factored, factored);
                    assert_eq!(d.cycle_count(), 300);
                    assert_eq!(d.sensors().len(), 7);
                    let names: Vec<String> = f.stored().iter().map(|s| s.name.clone()).collect();
                    let names: Vec<&str> = names.iter().map(String::as_str).collect();
                    for updates in [Updates::All, Updates::NewOnly] {
                        let t = d.read_with(&names, updates).unwrap();
                        let want = expected(&f, updates);
                        for (j, name) in names.iter().enumerate() {
                            assert!(same(&t.columns[j], &want[j]), "{name} ({k}, {updates:?})");
                        }
                    }
                    assert_eq!(d.read(&["m_pitch"]).unwrap().units, vec!["rad".to_string()]);
                }
            }
        }
    }
}

#[test]
fn samples_carry_the_cycle_time_and_only_updates() {
    let dir = scratch("samples");
    let f = random_file(99, 200);
    let path = f.write(&dir, "s", &dir, false);
    let d = DbdFile::open(&path, &dir).unwrap();
    let want_all = expected(&f, Updates::All);
    for (updates, states) in [
        (Updates::All, &[1u8, 2][..]),
        (Updates::NewOnly, &[2u8][..]),
    ] {
        let s = d.read_samples(&["m_pitch", "m_counts"], updates).unwrap();
        for (col, j) in [(0usize, 1usize), (1, 3)] {
            let mut t = Vec::new();
            let mut v = Vec::new();
            for (c, cycle) in f.cycles.iter().enumerate() {
                let st = match cycle[j] {
                    Cell::NotUpdated => 0,
                    Cell::Same => 1,
                    Cell::New(_) => 2,
                };
                if states.contains(&st) {
                    t.push(want_all[0][c]);
                    v.push(want_all[j][c]);
                }
            }
            assert!(same(&s[col].time_s, &t), "{updates:?} time");
            assert!(same(&s[col].values, &v), "{updates:?} values");
        }
    }
}

#[test]
fn not_stored_and_unknown_sensors_are_named_in_the_error() {
    let dir = scratch("unknown");
    let path = random_file(3, 5).write(&dir, "u", &dir, false);
    let d = DbdFile::open(&path, &dir).unwrap();
    let e = d.read(&["m_not_here"]).unwrap_err().to_string();
    assert!(e.contains("m_not_here") && e.contains("marked F"), "{e}");
    let e = d.read(&["m_nope"]).unwrap_err().to_string();
    assert!(e.contains("m_nope") && e.contains("u.dbd"), "{e}");
}

#[test]
fn cache_lookup_ignores_letter_case_and_a_missing_cache_is_named() {
    let dir = scratch("cache_case");
    let cache = dir.join("cac");
    let mut f = random_file(4, 10);
    f.factored = true;
    f.crc = "DEADBEEF".into();
    let path = f.write(&dir, "c", &cache, false);
    // the writer named the cache DEADBEEF.cac; rename it to lower case
    std::fs::rename(cache.join("DEADBEEF.cac"), cache.join("deadbeef.CAC")).unwrap();
    let d = DbdFile::open(&path, &cache).unwrap();
    assert_eq!(d.cycle_count(), 10);
    std::fs::remove_file(cache.join("deadbeef.CAC")).unwrap();
    let e = DbdFile::open(&path, &cache).unwrap_err();
    assert!(matches!(e, FormatError::MissingCache { .. }));
    let msg = e.to_string();
    assert!(
        msg.contains("deadbeef.cac")
            && msg.contains(&cache.display().to_string())
            && msg.contains("c.dbd"),
        "{msg}"
    );
}

#[test]
fn compressed_cache_ccc_is_read() {
    let dir = scratch("ccc");
    let cache = dir.join("cac");
    let mut f = random_file(5, 10);
    f.factored = true;
    f.crc = "0badcafe".into();
    let path = f.write(&dir, "c", &cache, true);
    let list = std::fs::read(cache.join("0badcafe.cac")).unwrap();
    std::fs::remove_file(cache.join("0badcafe.cac")).unwrap();
    std::fs::write(cache.join("0badcafe.ccc"), crate::synth::compress(&list)).unwrap();
    let d = DbdFile::open(&path, &cache).unwrap();
    assert_eq!(d.sensors().len(), 7);
    assert!(same(
        &d.read(&["m_pitch"]).unwrap().columns[0],
        &expected(&f, Updates::All)[1]
    ));
}

#[test]
fn mission_concatenates_in_time_order_with_nan_for_missing_sensors() {
    let dir = scratch("mission");
    let mut a = SynthFile::new(
        "sbd",
        vec![
            sensor("m_present_time", "timestamp", 8),
            sensor("m_pitch", "rad", 4),
        ],
    );
    a.cycles = (0..3)
        .map(|i| vec![Cell::New(100.0 + f64::from(i)), Cell::New(-0.5)])
        .collect();
    let mut b = SynthFile::new(
        "sbd",
        vec![
            sensor("m_present_time", "timestamp", 8),
            sensor("m_pitch", "rad", 4),
            sensor("m_depth", "m", 4),
        ],
    );
    b.crc = "22222222".into();
    b.cycles = (0..2)
        .map(|i| {
            vec![
                Cell::New(10.0 + f64::from(i)),
                Cell::New(0.25),
                Cell::New(3.0),
            ]
        })
        .collect();
    let pa = a.write(&dir, "a", &dir, false);
    let pb = b.write(&dir, "b", &dir, true);
    let m = Mission::open(&[pa, pb], &dir).unwrap();
    let t = m.read(&["m_present_time", "m_pitch", "m_depth"]).unwrap();
    assert_eq!(t.columns[0], vec![10.0, 11.0, 100.0, 101.0, 102.0]);
    assert_eq!(t.columns[1], vec![0.25, 0.25, -0.5, -0.5, -0.5]);
    assert!(same(
        &t.columns[2],
        &[3.0, 3.0, f64::NAN, f64::NAN, f64::NAN]
    ));
    assert_eq!(t.units[2], "m");
    let s = m.read_samples(&["m_depth"], Updates::All).unwrap();
    assert_eq!(s[0].time_s, vec![10.0, 11.0]);
    assert!(
        m.read(&["m_nowhere"])
            .unwrap_err()
            .to_string()
            .contains("m_nowhere")
    );
}

#[test]
fn mixing_flight_and_science_files_in_a_mission_is_refused() {
    let dir = scratch("mix");
    let mut a = SynthFile::new("dbd", vec![sensor("m_present_time", "timestamp", 8)]);
    a.cycles = vec![vec![Cell::New(1.0)]];
    let mut b = SynthFile::new("ebd", vec![sensor("sci_m_present_time", "timestamp", 8)]);
    b.cycles = vec![vec![Cell::New(1.0)]];
    let paths = [
        a.write(&dir, "a", &dir, false),
        b.write(&dir, "b", &dir, false),
    ];
    let e = Mission::open(&paths, &dir).unwrap_err().to_string();
    assert!(e.contains("mix"), "{e}");
}

#[test]
fn many_sensors_state_bits_span_bytes() {
    // 13 stored sensors: 4 state bytes, the last one partly padding.
    let dir = scratch("many");
    let sensors: Vec<SynthSensor> = (0..13)
        .map(|i| sensor(&format!("x_{i}"), "nodim", 4))
        .collect();
    let mut f = SynthFile::new("tbd", sensors);
    f.big_endian = false;
    f.cycles = (0..4)
        .map(|c| {
            (0..13)
                .map(|j| {
                    if (j + c) % 2 == 0 {
                        Cell::New((10 * c + j) as f64)
                    } else {
                        Cell::NotUpdated
                    }
                })
                .collect()
        })
        .collect();
    let d = DbdFile::open(f.write(&dir, "m", &dir, false), &dir).unwrap();
    assert_eq!(d.header().state_bytes_per_cycle, 4);
    let t = d.read(&["x_12", "x_0", "x_5"]).unwrap();
    assert!(same(&t.columns[0], &[12.0, f64::NAN, 32.0, f64::NAN]));
    assert!(same(&t.columns[1], &[0.0, f64::NAN, 20.0, f64::NAN]));
    assert!(same(&t.columns[2], &[f64::NAN, 15.0, f64::NAN, 35.0]));
}
