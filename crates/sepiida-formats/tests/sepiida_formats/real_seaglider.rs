//! Tier 2: the three Seaglider dives of the seagliderOG1 0.2.0 wheel (sg271, dives 1–3).
//!
//! Reference values were read once with h5py 3.16.0 over libhdf5 2.0.0 (an independent
//! reader of the same files), `f[name][()][index]`, and are written here.

use sepiida_formats::FlightRecord;
use sepiida_formats::seaglider::SeagliderDive;
use sepiida_formats::seawater;

use crate::glider_data;

fn dive(k: u32) -> SeagliderDive {
    SeagliderDive::open(glider_data().join(format!("seaglider/sg271/p271000{k}.nc"))).unwrap()
}

/// (dive, CTD samples, ctd_time[100], ctd_pressure[100], eng_pitchAng[10], eng_vbdCC[10],
/// time[10], temperature[100], conductivity[100], salinity[100], vert_speed_gsm[100],
/// sg_cal_hd_b, sg_cal_vbdbias, sg_cal_abs_compress), from h5py.
#[allow(clippy::type_complexity)]
const H5PY: [(u32, usize, [f64; 12]); 3] = [
    (
        1,
        492,
        [
            1772480630.022,
            0.414,
            -58.2,
            373.6720027923584,
            1772480577.665,
            -0.8559589756415138,
            2.75406,
            33.894846519435035,
            -3.4519967640014957,
            0.017916666666666664,
            53.27577790863802,
            8.136373307830023e-06,
        ],
    ),
    (
        2,
        1246,
        [
            1772483205.893,
            0.574,
            -46.9,
            371.8548421859741,
            1772483153.715,
            -0.8860917355039795,
            2.748149990000724,
            33.849344986875536,
            0.0,
            0.016708333333333332,
            11.290716313574919,
            8.636267999730203e-07,
        ],
    ),
    (
        3,
        2166,
        [
            1772485546.974,
            0.623,
            -47.6,
            339.60103607177734,
            1772485494.695,
            -0.9295071128521888,
            2.7466769692597834,
            33.878162147409675,
            -1.2046676868714725,
            0.017916666666666664,
            25.654282694487364,
            4.451298970090325e-06,
        ],
    ),
];

#[test]
#[ignore = "needs SEPIIDA_GLIDER_DATA; run by .ci/run"]
fn three_dives_read_the_values_h5py_reads() {
    for (k, n, r) in H5PY {
        let d = dive(k);
        let v = |name: &str| d.variable(name).unwrap();
        let ctd_time = v("ctd_time");
        assert_eq!(ctd_time.values.len(), n);
        assert_eq!(ctd_time.dimensions, vec!["ctd_data_point".to_string()]);
        let at = |name: &str, i: usize| v(name).values[i];
        let got = [
            at("ctd_time", 100),
            at("ctd_pressure", 100),
            at("eng_pitchAng", 10),
            at("eng_vbdCC", 10),
            at("time", 10),
            at("temperature", 100),
            at("conductivity", 100),
            at("salinity", 100),
            at("vert_speed_gsm", 100),
            d.scalar("sg_cal_hd_b").unwrap(),
            d.scalar("sg_cal_vbdbias").unwrap(),
            d.scalar("sg_cal_abs_compress").unwrap(),
        ];
        assert_eq!(got, r, "dive {k}");
        assert_eq!(v("ctd_pressure").units, "dbar");
        assert_eq!(v("eng_pitchAng").units, "degrees");
        assert_eq!(v("vert_speed_gsm").units, "cm/s");
        for name in [
            "ctd_depth",
            "eng_elaps_t",
            "density",
            "speed_gsm",
            "vert_speed",
            "glide_angle",
            "sg_cal_hd_a",
            "sg_cal_hd_c",
            "sg_cal_mass",
            "sg_cal_volmax",
            "sg_cal_rho0",
            "sg_cal_therm_expan",
            "sg_cal_temp_ref",
        ] {
            assert!(!v(name).values.is_empty(), "dive {k}: {name}");
        }
        let fm = d.flight_model().unwrap();
        assert_eq!(fm.hd_a, 0.001584893192461114);
        assert_eq!(fm.hd_c, 5.7e-6);
        assert_eq!(fm.mass_kg, 72.867);
        assert_eq!(fm.rho0_kg_m3, 1027.5);
        assert!((fm.volmax_m3 - 0.071_497_401).abs() < 1e-9);
        assert!((fm.vbdbias_m3 - r[10] * 1e-6).abs() < 1e-15);
        assert!((fm.abs_compress_per_pa - r[11] * 1e-4).abs() < 1e-20);
        assert_eq!(
            (fm.therm_expan_per_k, fm.temp_ref_c, fm.hd_s),
            (7.05e-5, 15.0, -0.25)
        );
    }
    let e = dive(1).variable("no_such_thing").unwrap_err().to_string();
    assert!(
        e.contains("no_such_thing") && e.contains("p2710001.nc"),
        "{e}"
    );
}

/// Two independent checks of our seawater code on the basestation's own numbers: PSS-78 on the
/// raw conductivity and temperature gives the file's `salinity_raw`, and Conservative
/// Temperature from the file's `absolute_salinity` and `temperature` gives its
/// `conservative_temperature` (both computed by the basestation with the GSW toolbox).
#[test]
#[ignore = "needs SEPIIDA_GLIDER_DATA; run by .ci/run"]
fn basestation_salinity_and_conservative_temperature_agree_with_ours() {
    for k in 1..=3 {
        let d = dive(k);
        let v = |name: &str| d.variable(name).unwrap().values;
        let (p, tr, cr, sr) = (
            v("ctd_pressure"),
            v("temperature_raw"),
            v("conductivity_raw"),
            v("salinity_raw"),
        );
        let (t, sa, ct) = (
            v("temperature"),
            v("absolute_salinity"),
            v("conservative_temperature"),
        );
        let mut n_sp = 0;
        let mut n_ct = 0;
        for i in 0..p.len() {
            if sr[i].is_finite() {
                let ours = seawater::practical_salinity(cr[i], tr[i], p[i]);
                assert!(
                    (ours - sr[i]).abs() < 1e-9,
                    "dive {k} #{i}: {ours} vs {}",
                    sr[i]
                );
                n_sp += 1;
            }
            if ct[i].is_finite() {
                let ours = seawater::conservative_temperature(sa[i], t[i], p[i]);
                assert!(
                    (ours - ct[i]).abs() < 1e-5,
                    "dive {k} #{i}: {ours} vs {}",
                    ct[i]
                );
                n_ct += 1;
            }
        }
        assert!(n_sp > 450 && n_ct > 450, "dive {k}: {n_sp} {n_ct}");
    }
}

#[test]
#[ignore = "needs SEPIIDA_GLIDER_DATA; run by .ci/run"]
fn flight_records_of_the_three_dives() {
    let mut records = Vec::new();
    for (k, n, p_max_dbar) in [(1, 492, 62.6), (2, 1246, 53.8), (3, 2166, 108.7)] {
        let d = dive(k);
        let r = FlightRecord::from_seaglider(&d).unwrap();
        r.validate().unwrap();
        assert_eq!(r.len(), n);
        let p_max = r.pressure_pa.iter().copied().fold(0.0, f64::max) / 1e4;
        assert!((p_max - p_max_dbar).abs() < 0.1, "dive {k}: {p_max}");
        // Ross Sea, March: near-freezing water, salinity ~34, density ~1027–1028.5
        let finite = |x: &[f64]| {
            x.iter()
                .copied()
                .filter(|v| v.is_finite())
                .collect::<Vec<_>>()
        };
        for rho in finite(&r.density_kg_m3) {
            assert!((1027.0..1028.5).contains(&rho), "dive {k}: {rho}");
        }
        assert!(finite(&r.density_kg_m3).len() > n * 9 / 10);
        for lat in finite(&r.lat_deg) {
            assert!((lat + 72.98).abs() < 0.05);
        }
        // the pitch column is the engineering pitch in radians, interpolated
        let pitch = finite(&r.pitch_rad);
        assert!(pitch.iter().all(|x| x.abs() < 1.2) && pitch.iter().any(|x| *x < -0.3));
        // VBD in m³: a few hundred cc at most
        assert!(
            finite(&r.buoyancy_change_m3)
                .iter()
                .all(|x| x.abs() < 700e-6)
        );
        records.push(r);
    }
    let all = FlightRecord::concat(&records);
    all.validate().unwrap();
    assert_eq!(all.len(), 492 + 1246 + 2166);
}
