//! A scratch folder per test and a short Fig. 15 scenario, so that debug-build tests stay
//! quick.

use std::path::PathBuf;

use sepiida_sweep::Spec;

/// A fresh, empty folder for `test`.
pub fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sepiida-sweep-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The Fig. 15 staircase squeezed into `duration_s` (its 24 PWM steps closer together),
/// written as `short.toml` in `dir`.
pub fn short_scenario(dir: &std::path::Path, duration_s: f64) {
    let dwell_s = duration_s / 25.0;
    let text = sepiida_sim::paper_scenarios::FIG15
        .replace(
            "duration_s = 500.0",
            &format!("duration_s = {duration_s:?}"),
        )
        .replace("dwell_s = 20.0", &format!("dwell_s = {dwell_s:?}"));
    assert!(text.contains(&format!("duration_s = {duration_s:?}")));
    assert!(text.contains(&format!("dwell_s = {dwell_s:?}")));
    std::fs::write(dir.join("short.toml"), text).unwrap();
}

/// `spec` (TOML text) written as `spec.toml` in `dir` and read back.
pub fn spec_in(dir: &std::path::Path, text: &str) -> Spec {
    let path = dir.join("spec.toml");
    std::fs::write(&path, text).unwrap();
    Spec::from_file(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// The repository's yo-2-8m mission, copied into `dir` as `yo.toml` (for SITL specs).
pub fn yo_mission(dir: &std::path::Path) {
    let mission = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../missions/yo-2-8m.toml"),
    )
    .unwrap();
    std::fs::write(dir.join("yo.toml"), mission).unwrap();
}
