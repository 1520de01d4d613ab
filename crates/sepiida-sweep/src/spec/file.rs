//! The sweep spec as written: the TOML tables, before any check.

use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SpecFile {
    pub(super) sweep: SweepSection,
    #[serde(default, rename = "parameter")]
    pub(super) parameters: Vec<ParameterSection>,
    #[serde(default, rename = "metric")]
    pub(super) metrics: Vec<MetricSection>,
    pub(super) series: Option<SeriesSection>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SeriesSection {
    pub(super) every_s: f64,
    pub(super) columns: Vec<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SweepSection {
    pub(super) name: String,
    pub(super) method: String,
    #[serde(default = "default_seed")]
    pub(super) seed: u64,
    pub(super) members: Option<u64>,
    pub(super) vehicle: Option<String>,
    pub(super) scenario: Option<String>,
    pub(super) mission: Option<String>,
    pub(super) params: Option<String>,
    pub(super) max_duration_s: Option<f64>,
}

pub(super) fn default_seed() -> u64 {
    1
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ParameterSection {
    pub(super) key: String,
    pub(super) distribution: Option<String>,
    pub(super) values: Option<Vec<f64>>,
    pub(super) min: Option<f64>,
    pub(super) max: Option<f64>,
    pub(super) count: Option<u64>,
    pub(super) mean: Option<f64>,
    pub(super) sd: Option<f64>,
    pub(super) median: Option<f64>,
    pub(super) sigma: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct MetricSection {
    pub(super) name: String,
    pub(super) kind: String,
    pub(super) column: String,
    pub(super) reference: Option<String>,
}
