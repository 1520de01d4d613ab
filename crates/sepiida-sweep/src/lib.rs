//! Many runs of the Sepiida simulator: Monte Carlo and design sweeps.
//!
//! A sweep is a TOML spec ([`Spec`]): a base vehicle and an open-loop scenario or a mission
//! flown by the flight software (SITL), the keys to vary (any number in the vehicle,
//! scenario or mission file by its path, or a flight-software parameter), how (grid,
//! uniform / normal / log-normal Monte Carlo, Latin hypercube), a seed and the metrics to
//! keep. [`plan()`] gives each member its values and seed from (seed, member index) alone;
//! [`run`] runs the members on a thread pool, in row groups of [`output::ROW_GROUP`], and
//! streams them to Parquet in member order, so the file is the same bytes whatever the
//! thread count, and shards merged with [`output::merge`] are the same bytes as one run.
//!
//! ```no_run
//! use sepiida_sweep::{Shard, Spec, run};
//! let spec = Spec::from_file("sweeps/fig15-drag.toml".as_ref()).unwrap();
//! let n = run(&spec, Shard::ALL, None, "results.parquet".as_ref(), &|_done| {}).unwrap();
//! println!("{n} members");
//! ```
#![warn(missing_docs)]

pub mod member;
pub mod output;
pub mod plan;
pub mod spec;
pub mod summary;

use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;

pub use member::{MemberError, MemberResult, Outcome, run_member};
pub use output::{OutputError, ROW_GROUP, ResultsWriter, SeriesWriter, merge, read_results};
pub use plan::{Member, Shard, plan, plan_shard};
pub use spec::{Spec, SpecError};

/// Members handed to the batch integrator at a time: two batches of
/// [`sepiida_sim::LANES`], small enough that a row group still spreads over every thread.
pub const BATCH: usize = 2 * sepiida_sim::LANES;

/// Run `shard` of the sweep on `threads` threads (None: one per core) and write its rows to
/// `out` (and, with `[series]`, each member's decimated series to
/// [`output::series_path`]`(out)`). `progress` is called with the number of members done after each one finishes
/// (from the worker threads). Failing members are rows with their error; only trouble with
/// the output file stops the sweep. Returns the number of members run.
pub fn run(
    spec: &Spec,
    shard: Shard,
    threads: Option<usize>,
    out: &Path,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<u64, OutputError> {
    let mut writer = ResultsWriter::create(spec, shard, out)?;
    let mut series = SeriesWriter::create(spec, shard, &output::series_path(out))?;
    let n = run_with(spec, shard, threads, progress, |rows| {
        writer.write(spec, rows)?;
        match &mut series {
            Some(s) => s.write(rows),
            None => Ok(()),
        }
    })?;
    writer.close()?;
    if let Some(s) = series {
        s.close()?;
    }
    Ok(n)
}

/// [`run`] with the rows handed to `sink` a row group at a time, in member order, instead of
/// written to a file (e.g. to collect them in memory, or send them elsewhere).
pub fn run_with<E>(
    spec: &Spec,
    shard: Shard,
    threads: Option<usize>,
    progress: &(dyn Fn(u64) + Sync),
    mut sink: impl FnMut(&[MemberResult]) -> Result<(), E>,
) -> Result<u64, E> {
    let members = plan_shard(spec, shard);
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        builder = builder.num_threads(t.max(1));
    }
    let pool = builder.build().expect("a thread pool can be built");
    let done = AtomicU64::new(0);
    // Scenario members run in groups of BATCH consecutive members (by index, never by
    // thread) through the batch integrator; a member's result does not depend on its group.
    let reference = member::reference_scenario(spec);
    for chunk in members.chunks(ROW_GROUP) {
        // Collected in input order whatever the order the threads finish in.
        let rows: Vec<MemberResult> = pool.install(|| match &reference {
            Some(reference) => chunk
                .par_chunks(BATCH)
                .flat_map_iter(|group| {
                    let r = member::run_members(spec, group, reference);
                    progress(
                        done.fetch_add(group.len() as u64, Ordering::Relaxed) + group.len() as u64,
                    );
                    r
                })
                .collect(),
            None => chunk
                .par_iter()
                .map(|m| {
                    let r = run_member(spec, m);
                    progress(done.fetch_add(1, Ordering::Relaxed) + 1);
                    r
                })
                .collect(),
        });
        sink(&rows)?;
    }
    Ok(members.len() as u64)
}
