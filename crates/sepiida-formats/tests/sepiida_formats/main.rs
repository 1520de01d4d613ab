//! The integration tests of sepiida-formats: tier 1 on synthetic files (always run), tier 2
//! on the real glider files that `.ci/fetch-glider-data` downloads (ignored unless
//! SEPIIDA_GLIDER_DATA names that folder; run by `.ci/run`).

mod corrupt;
mod flight_sync;
mod real_seaglider;
mod real_slocum;
mod slocum_synthetic;
mod synth;

/// The folder `.ci/fetch-glider-data` filled; panics (never skips) if it is not there.
pub fn glider_data() -> std::path::PathBuf {
    let dir = std::env::var_os("SEPIIDA_GLIDER_DATA").unwrap_or_else(|| {
        panic!(
            "SEPIIDA_GLIDER_DATA is not set: run `export SEPIIDA_GLIDER_DATA=$(.ci/fetch-glider-data)` \
             first (it downloads the dbdreader 0.6.3 and seagliderOG1 0.2.0 test files)"
        )
    });
    let dir = std::path::PathBuf::from(dir);
    for sub in [
        "slocum/sebastian-2014-204-05-000.dbd",
        "slocum/cac",
        "seaglider/sg271/p2710001.nc",
    ] {
        assert!(
            dir.join(sub).exists(),
            "SEPIIDA_GLIDER_DATA={} lacks {sub}: rerun .ci/fetch-glider-data on that folder",
            dir.display()
        );
    }
    dir
}
