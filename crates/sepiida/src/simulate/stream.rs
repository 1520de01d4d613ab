//! `timeseries.csv` written while the run goes, one row per sample, so that a run of any
//! duration needs the same memory; the figures get every sample of a short run and an
//! evenly thinned copy of a long one.

use std::fs::File;
use std::io::{self, BufWriter};
use std::path::Path;

use anyhow::Context;
use sepiida_model::Vehicle;
use sepiida_report::CsvWriter;
use sepiida_sim::{Sample, Scenario};

use sepiida_sim::columns;

/// Most samples kept for the figures: a 1200 px wide plot shows no more, and 20 000 samples
/// keep every sample of the paper scenarios (5001 at most).
pub const MAX_PLOT_SAMPLES: usize = 20_000;

/// The CSV file being written, and the samples kept for the figures.
pub struct SampleSink<'a> {
    vehicle: &'a Vehicle,
    csv: CsvWriter<BufWriter<File>>,
    rest_pitch: bool,
    row: Vec<f64>,
    /// The first write error; later samples are dropped, the run finishes, and the error is
    /// reported then.
    error: Option<io::Error>,
    keep_every: usize,
    seen: usize,
    /// Samples for the figures (none when no figure is drawn).
    pub kept: Vec<Sample>,
    last: Option<Sample>,
}

impl<'a> SampleSink<'a> {
    /// Create `path` and write the header; `plots` keeps samples for the figures.
    pub fn create(
        path: &Path,
        vehicle: &'a Vehicle,
        scenario: &Scenario,
        plots: bool,
    ) -> anyhow::Result<Self> {
        let file =
            File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
        let headers: Vec<String> = columns::columns(vehicle)
            .iter()
            .map(|c| c.header.to_string())
            .collect();
        let csv = CsvWriter::new(BufWriter::with_capacity(1 << 16, file), &headers)
            .with_context(|| format!("cannot write {}", path.display()))?;
        let expected = (scenario.duration_s / scenario.sample_interval_s).ceil() as usize + 1;
        Ok(Self {
            vehicle,
            csv,
            rest_pitch: columns::has_rest_pitch(vehicle),
            row: Vec::with_capacity(headers.len()),
            error: None,
            keep_every: if plots {
                expected.div_ceil(MAX_PLOT_SAMPLES).max(1)
            } else {
                0
            },
            seen: 0,
            kept: Vec::new(),
            last: None,
        })
    }

    /// Write one sample (and keep it for the figures when it falls on the stride).
    #[inline]
    pub fn push(&mut self, s: &Sample) {
        if self.error.is_none() {
            columns::row(s, self.vehicle, self.rest_pitch, &mut self.row);
            if let Err(e) = self.csv.write_row(&self.row) {
                self.error = Some(e);
            }
        }
        if self.keep_every > 0 {
            if self.seen.is_multiple_of(self.keep_every) {
                self.kept.push(*s);
                self.last = None;
            } else {
                self.last = Some(*s);
            }
        }
        self.seen += 1;
    }

    /// Flush the file; the figures' samples end with the run's last sample.
    pub fn finish(mut self, path: &Path) -> anyhow::Result<Vec<Sample>> {
        if let Some(e) = self.error.take() {
            return Err(e).with_context(|| format!("cannot write {}", path.display()));
        }
        self.csv
            .finish()
            .with_context(|| format!("cannot write {}", path.display()))?;
        self.kept.extend(self.last);
        Ok(self.kept)
    }
}
