//! Tier 1: the Slocum sync convention on a synthetic flight/science pair.

use sepiida_formats::{FlightRecord, seawater};

use crate::synth::{Cell, SynthFile, scratch, sensor};

const T0: f64 = 1.7e9;

fn pair(dir: &std::path::Path, ballast: &str) -> (std::path::PathBuf, std::path::PathBuf) {
    // Flight computer: one cycle every 4 s; pitch ramps linearly, buoyancy ramps, a GPS fix
    // at the start only (later cycles do not update it), NMEA coordinates.
    let mut dbd = SynthFile::new(
        "dbd",
        vec![
            sensor("m_present_time", "timestamp", 8),
            sensor("m_pitch", "rad", 4),
            sensor(ballast, "cc", 4),
            sensor("m_gps_lat", "lat", 8),
            sensor("m_gps_lon", "lon", 8),
        ],
    );
    dbd.cycles = (0..30)
        .map(|i| {
            let t = T0 + 4.0 * f64::from(i);
            vec![
                Cell::New(t),
                Cell::New(f64::from(-0.01f32 * i as f32)),
                if i % 2 == 0 {
                    Cell::New(f64::from(200 - 10 * i))
                } else {
                    Cell::NotUpdated
                },
                if i == 0 {
                    Cell::New(5415.9907)
                } else {
                    Cell::NotUpdated
                },
                if i == 0 {
                    Cell::New(-726.5)
                } else {
                    Cell::Same
                },
            ]
        })
        .collect();
    // Science computer: every 2 s, CTD timestamp 0.5 s behind; the first CTD stamp is 0,
    // one record has conductivity 0 (in air), one repeats its stamp (state "same").
    let mut ebd = SynthFile::new(
        "ebd",
        vec![
            sensor("sci_m_present_time", "timestamp", 8),
            sensor("sci_ctd41cp_timestamp", "timestamp", 8),
            sensor("sci_water_pressure", "bar", 4),
            sensor("sci_water_temp", "degc", 4),
            sensor("sci_water_cond", "s/m", 4),
        ],
    );
    ebd.big_endian = false;
    ebd.cycles = (0..50)
        .map(|i| {
            let t = T0 + 1.0 + 2.0 * f64::from(i);
            let stamp = match i {
                0 => Cell::New(0.0),
                7 => Cell::Same,
                _ => Cell::New(t - 0.5),
            };
            vec![
                Cell::New(t),
                stamp,
                Cell::New(f64::from(0.1f32 * i as f32)),
                Cell::New(f64::from(15.0f32 - 0.05 * i as f32)),
                Cell::New(if i == 10 { 0.0 } else { f64::from(4.0f32) }),
            ]
        })
        .collect();
    (
        dbd.write(dir, "f", dir, false),
        ebd.write(dir, "s", dir, true),
    )
}

#[test]
fn slocum_sync_follows_the_documented_convention() {
    for ballast in ["m_ballast_pumped", "m_de_oil_vol"] {
        let dir = scratch(&format!("sync_{ballast}"));
        let (f, s) = pair(&dir, ballast);
        let r = FlightRecord::from_slocum_files(&[f], &[s], &dir).unwrap();
        r.validate().unwrap();
        // 50 science cycles: stamp 0 dropped (i = 0), repeated stamp dropped (i = 7), conductivity
        // 0 dropped (i = 10); and cycles past the last flight cycle (t > T0 + 116) keep NaN pitch.
        assert_eq!(r.len(), 47);
        for k in 0..r.len() {
            let t_sci = r.time_s[k] + 0.5;
            let i = ((t_sci - T0 - 1.0) / 2.0).round();
            assert!(![0.0, 7.0, 10.0].contains(&i));
            let i = i as i32;
            // pressure: bar → Pa
            assert!((r.pressure_pa[k] - f64::from(0.1f32 * i as f32) * 1e5).abs() < 1e-6);
            // pitch interpolated linearly in m_present_time at sci_m_present_time
            let pitch = if t_sci <= T0 + 116.0 {
                -0.01 * (t_sci - T0) / 4.0
            } else {
                f64::NAN
            };
            if pitch.is_nan() {
                assert!(r.pitch_rad[k].is_nan(), "{k}");
            } else {
                assert!(
                    (r.pitch_rad[k] - pitch).abs() < 1e-6,
                    "{k}: {} vs {pitch}",
                    r.pitch_rad[k]
                );
            }
            // buoyancy: cc → m³, samples every 8 s, 200 − 10 i cc at T0 + 4 i
            if t_sci <= T0 + 112.0 {
                let cc = 200.0 - 10.0 * (t_sci - T0) / 4.0;
                assert!((r.buoyancy_change_m3[k] - cc * 1e-6).abs() < 1e-12, "{k}");
            }
            // one fix: held for every record
            assert!((r.lat_deg[k] - (54.0 + 15.9907 / 60.0)).abs() < 1e-9);
            assert!((r.lon_deg[k] + (7.0 + 26.5 / 60.0)).abs() < 1e-9);
            let p_dbar = r.pressure_pa[k] / 1e4;
            let sp = seawater::practical_salinity(4.0, r.temperature_c[k], p_dbar);
            assert_eq!(r.practical_salinity[k], sp);
            assert_eq!(
                r.density_kg_m3[k],
                seawater::density(sp, r.temperature_c[k], p_dbar)
            );
            assert!(r.density_kg_m3[k] > 1020.0 && r.density_kg_m3[k] < 1030.0);
        }
        assert!(r.source.contains("f.dbd") && r.source.contains("s.ecd"));
    }
}

#[test]
fn swapped_or_missing_inputs_are_named() {
    let dir = scratch("sync_errors");
    let (f, s) = pair(&dir, "m_ballast_pumped");
    let e =
        FlightRecord::from_slocum_files(std::slice::from_ref(&s), std::slice::from_ref(&f), &dir)
            .unwrap_err()
            .to_string();
    assert!(e.contains("s.ecd") && e.contains("flight-computer"), "{e}");
    let none: [&std::path::Path; 0] = [];
    let e = FlightRecord::from_slocum_files(&[f], &none, &dir)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no science"), "{e}");
}
