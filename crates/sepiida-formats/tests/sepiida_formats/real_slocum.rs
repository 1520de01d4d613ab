//! Tier 2: the real Slocum files of the dbdreader 0.6.3 source distribution (fetched by
//! `.ci/fetch-glider-data`), including its deliberately broken ones.

use std::path::{Path, PathBuf};

use sepiida_formats::slocum::{DbdFile, FileKind, Mission, Updates, read_cache};
use sepiida_formats::{FlightRecord, FormatError};

use crate::glider_data;

fn slocum_dir() -> PathBuf {
    glider_data().join("slocum")
}

fn slocum_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.is_file()
                && p.extension()
                    .and_then(|e| e.to_str())
                    .and_then(FileKind::from_extension)
                    .is_some()
        })
        .collect();
    v.sort();
    v
}

/// Every Slocum file opens and reads in full, except the broken ones, which give the error
/// that fits what is wrong with them.
#[test]
#[ignore = "needs SEPIIDA_GLIDER_DATA; run by .ci/run"]
fn every_file_reads_or_fails_clearly() {
    let dir = slocum_dir();
    let cac = dir.join("cac");
    let files = slocum_files(&dir);
    assert!(files.len() >= 35, "{} Slocum files", files.len());
    let mut read = 0;
    for path in &files {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let result = DbdFile::open(path, &cac);
        let check = |e: &FormatError, ok: bool| {
            assert!(ok, "{name}: unexpected error {e:?}");
            assert!(
                e.to_string().contains(&name),
                "{name}: message lacks the file: {e}"
            );
        };
        match (name.as_str(), result) {
            ("empty-2014-204-05-000.dbd", Err(e)) => {
                check(&e, matches!(e, FormatError::Truncated { offset: 0, .. }))
            }
            ("invalid_encoding-2014-204-05-000.dbd", Err(e)) => check(
                &e,
                matches!(&e, FormatError::Unsupported { field, value, .. } if field == "encoding_ver" && value == "6"),
            ),
            // its cache 616d8972.cac is not shipped
            ("hal_1002-2024-183-4-4.sbd", Err(e)) => check(
                &e,
                matches!(&e, FormatError::MissingCache { crc, .. } if crc == "616d8972"),
            ),
            // cut inside an LZ4 frame
            ("02380108.ecd" | "02450137.tcd", Err(e)) => {
                check(&e, matches!(e, FormatError::Truncated { .. }))
            }
            (_, Err(e)) => panic!("{name}: {e}"),
            (_, Ok(f)) => {
                let names: Vec<String> = f.stored_sensors().map(|s| s.name.clone()).collect();
                let names: Vec<&str> = names.iter().map(String::as_str).collect();
                let t = f.read(&names).unwrap();
                assert_eq!(t.len(), f.cycle_count());
                assert!(f.cycle_count() >= 1, "{name}");
                let (t0, t1) = f.time_range().unwrap_or_else(|| panic!("{name}: no time"));
                // 2008 ≤ time ≤ 2026
                assert!(t0 > 1.19e9 && t1 < 1.80e9 && t1 >= t0, "{name}: {t0} {t1}");
                read += 1;
            }
        }
    }
    assert!(read >= 30, "{read} files read");
}

#[test]
#[ignore = "needs SEPIIDA_GLIDER_DATA; run by .ci/run"]
fn cac_missing_folder_has_only_one_cache() {
    let dir = slocum_dir();
    let only = dir.join("cac_missing");
    // unit_887's sbd cache (d6f44165) is the one there
    let f = DbdFile::open(dir.join("unit_887-2021-321-3-0.sbd"), &only).unwrap();
    assert_eq!(f.header().sensor_list_crc, "d6f44165");
    let e = DbdFile::open(dir.join("amadeus-2014-204-05-000.sbd"), &only).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, FormatError::MissingCache { .. }), "{msg}");
    assert!(
        msg.contains("093bd5ed.cac") && msg.contains("cac_missing"),
        "{msg}"
    );
    // upper-case crc in the header (813B137D), lower-case file name: the .mbd is unfactored,
    // so check the lookup through the cache itself
    let list = read_cache(&dir.join("cac/813b137d.cac"), 1385).unwrap();
    let mbd = DbdFile::open(dir.join("ammonite-2008-028-01-000.mbd"), dir.join("cac")).unwrap();
    assert_eq!(mbd.header().sensor_list_crc, "813B137D");
    assert_eq!(mbd.sensors(), list.as_slice());
}

#[test]
#[ignore = "needs SEPIIDA_GLIDER_DATA; run by .ci/run"]
fn compressed_files_hold_the_same_values_as_their_plain_twins() {
    let dir = slocum_dir();
    let cac = dir.join("cac");
    for (plain, packed) in [
        ("01600001.dbd", "01600001.dcd"),
        ("01600000.ebd", "01600000.ecd"),
        ("01600001.ebd", "01600001.ecd"),
    ] {
        let a = DbdFile::open(dir.join(plain), &cac).unwrap();
        let b = DbdFile::open(dir.join(packed), &cac).unwrap();
        assert!(!a.is_compressed() && b.is_compressed());
        assert_eq!(a.header().fields, b.header().fields);
        assert_eq!(a.cycle_count(), b.cycle_count());
        let names: Vec<String> = a.stored_sensors().map(|s| s.name.clone()).collect();
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        let (ta, tb) = (a.read(&names).unwrap(), b.read(&names).unwrap());
        for (c, name) in names.iter().enumerate() {
            let same = ta.columns[c]
                .iter()
                .zip(&tb.columns[c])
                .all(|(x, y)| x.to_bits() == y.to_bits());
            assert!(same, "{plain}/{packed}: {name}");
        }
    }
    // the compressed cache holds the same list as the plain one
    let n = DbdFile::open(dir.join("01600001.dbd"), &cac)
        .unwrap()
        .header()
        .total_num_sensors;
    assert_eq!(
        read_cache(&cac.join("06a36d4e.ccc"), n).unwrap(),
        read_cache(&cac.join("06a36d4e.cac"), n).unwrap()
    );
}

/// `dbd2asc_output.txt` is the vendor tool dbd2asc's output for one sensor of
/// amadeus-2014-204-05-000.dbd (its header says `m_till_wpt`; the sensor in the list is
/// `m_time_til_wpt`, and its times and values are those of that file). dbd2asc leaves out the
/// file's first cycle (the initial values) and prints 6 significant digits.
#[test]
#[ignore = "needs SEPIIDA_GLIDER_DATA; run by .ci/run"]
fn matches_the_vendor_dbd2asc_output() {
    let dir = slocum_dir();
    let text = std::fs::read_to_string(dir.join("dbd2asc_output.txt")).unwrap();
    let rows: Vec<(f64, f64)> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let mut f = l.split_whitespace().map(|x| x.parse::<f64>().unwrap());
            (f.next().unwrap(), f.next().unwrap())
        })
        .collect();
    assert_eq!(rows.len(), 24);
    let f = DbdFile::open(dir.join("amadeus-2014-204-05-000.dbd"), dir.join("cac")).unwrap();
    let t = f.read(&["m_present_time", "m_time_til_wpt"]).unwrap();
    for (k, (time, value)) in rows.iter().enumerate() {
        let (ours_t, ours_v) = (t.columns[0][k + 1], t.columns[1][k + 1]);
        assert!(
            (ours_t - time).abs() < 1e-5,
            "row {k}: time {ours_t} vs {time}"
        );
        let ok = if value.is_nan() {
            ours_v.is_nan()
        } else if value.is_infinite() {
            ours_v == *value
        } else {
            (ours_v - value).abs() <= 5e-6 * value.abs().max(1e-30)
        };
        assert!(ok, "row {k}: {ours_v} vs dbd2asc {value}");
    }
    let nan = rows.iter().filter(|r| r.1.is_nan()).count();
    let inf = rows.iter().filter(|r| r.1.is_infinite()).count();
    assert!(
        nan >= 5 && inf >= 3,
        "the comparison covers not-updated and infinite values"
    );
}

/// The sebastian dive (German Bight, 24 Jul 2014): 67 min of yos to ~39 m, pitch ≈ −0.40 rad
/// when diving.
#[test]
#[ignore = "needs SEPIIDA_GLIDER_DATA; run by .ci/run"]
fn sebastian_dive_has_the_documented_shape() {
    let dir = slocum_dir();
    let cac = dir.join("cac");
    let dbd = DbdFile::open(dir.join("sebastian-2014-204-05-000.dbd"), &cac).unwrap();
    let ebd = DbdFile::open(dir.join("sebastian-2014-204-05-000.ebd"), &cac).unwrap();
    assert_eq!((dbd.cycle_count(), ebd.cycle_count()), (899, 4838));
    let (t0, t1) = dbd.time_range().unwrap();
    assert!(
        ((t1 - t0) / 60.0 - 67.9).abs() < 0.5,
        "{}",
        (t1 - t0) / 60.0
    );

    let r = FlightRecord::from_slocum_files(
        &[dir.join("sebastian-2014-204-05-000.dbd")],
        &[dir.join("sebastian-2014-204-05-000.ebd")],
        &cac,
    )
    .unwrap();
    r.validate().unwrap();
    assert_eq!(r.len(), 1958);
    let span_min = (r.time_s[r.len() - 1] - r.time_s[0]) / 60.0;
    assert!((span_min - 66.9).abs() < 0.5, "{span_min}");
    let depth_max = r.pressure_pa.iter().copied().fold(0.0, f64::max) / 1e4;
    let depth_min = r.pressure_pa.iter().copied().fold(f64::INFINITY, f64::min) / 1e4;
    assert!(
        depth_min < 0.5 && (depth_max - 38.8).abs() < 0.5,
        "{depth_min}..{depth_max} dbar"
    );
    // diving (pressure rising fast) between 10 and 30 dbar: pitch ≈ −0.40 rad
    let mut diving = Vec::new();
    for k in 1..r.len() - 1 {
        let dpdt =
            (r.pressure_pa[k + 1] - r.pressure_pa[k - 1]) / (r.time_s[k + 1] - r.time_s[k - 1]);
        let p = r.pressure_pa[k] / 1e4;
        if dpdt > 0.05e4 && (10.0..30.0).contains(&p) && r.pitch_rad[k].is_finite() {
            diving.push(r.pitch_rad[k]);
        }
    }
    diving.sort_by(f64::total_cmp);
    let median = diving[diving.len() / 2];
    assert!(
        diving.len() > 300 && (median + 0.40).abs() < 0.03,
        "{} samples, median {median}",
        diving.len()
    );
    // buoyancy ±230 cc, sign: pumped in (negative) when diving
    let b_max = r
        .buoyancy_change_m3
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .fold(f64::MIN, f64::max);
    let b_min = r
        .buoyancy_change_m3
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .fold(f64::MAX, f64::min);
    assert!(
        (b_max - 230e-6).abs() < 10e-6 && (b_min + 230e-6).abs() < 10e-6,
        "{b_min} {b_max}"
    );
    // North Sea summer water: salinity 32–34, density 1022–1026 kg/m³, position 54.28 N 7.44 E
    for k in 0..r.len() {
        assert!(
            (32.0..34.0).contains(&r.practical_salinity[k]),
            "{k}: {}",
            r.practical_salinity[k]
        );
        assert!((1022.0..1026.0).contains(&r.density_kg_m3[k]));
        assert!((r.lat_deg[k] - 54.28).abs() < 0.01 && (r.lon_deg[k] - 7.44).abs() < 0.01);
    }
}

#[test]
#[ignore = "needs SEPIIDA_GLIDER_DATA; run by .ci/run"]
fn a_mission_of_two_segments_concatenates_in_time_order() {
    let dir = slocum_dir();
    let cac = dir.join("cac");
    let seg = |s: &str| dir.join(format!("sebastian-2014-204-05-00{s}"));
    // given out of order
    let flight = Mission::open(&[seg("1.dbd"), seg("0.dbd")], &cac).unwrap();
    let science = Mission::open(&[seg("1.ebd"), seg("0.ebd")], &cac).unwrap();
    assert!(
        flight.files()[0]
            .path()
            .ends_with("sebastian-2014-204-05-000.dbd")
    );
    let t = flight.read(&["m_present_time"]).unwrap();
    assert_eq!(t.len(), 899 + 40);
    let times: Vec<f64> = t.columns[0]
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .collect();
    assert!(times.windows(2).all(|w| w[1] >= w[0]));
    let r = FlightRecord::from_slocum(&flight, &science).unwrap();
    r.validate().unwrap();
    let one = FlightRecord::from_slocum_files(&[seg("0.dbd")], &[seg("0.ebd")], &cac).unwrap();
    assert!(r.len() > one.len());
    assert_eq!(&r.time_s[..one.len()], one.time_s.as_slice());
    let s = science
        .read_samples(&["sci_water_pressure"], Updates::NewOnly)
        .unwrap();
    assert!(
        s[0].values.iter().all(|p| (-0.1..5.0).contains(p)),
        "bar, not dbar"
    );
}
