//! `sepiida sweep`: many members of one scenario or mission, varied as a spec says, on every
//! core, into one Parquet file with a summary and plots; `--shard i/N` runs a slice for a
//! cluster job, and `sepiida sweep merge` joins the slices into the file one run would give.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context;
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use sepiida_sweep::{MemberResult, Shard, Spec, read_results};

use crate::failure::{Classify, Failure};

#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    command: Option<SweepCommand>,
    /// Sweep spec (TOML): base vehicle and scenario or mission, the keys to vary and how,
    /// the seed and the metrics (docs/sweep.md).
    #[arg(value_name = "SPEC", required = true)]
    spec: Option<PathBuf>,
    /// Output folder, created if missing [default: out/sweep-<sweep name>].
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Worker threads [default: one per core]. The results do not depend on it.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Run only slice i of N (0 ≤ i < N), e.g. a job-array index; writes
    /// results-shard-i-of-N.parquet for `sepiida sweep merge`.
    #[arg(long, value_name = "i/N")]
    shard: Option<Shard>,
    /// Leave out the SVG histograms and scatter plots.
    #[arg(long)]
    no_plots: bool,
}

#[derive(Debug, Subcommand)]
enum SweepCommand {
    /// Join the shard files of one sweep into results.parquet, byte for byte the file one
    /// run of the whole sweep writes, with its summary and plots.
    Merge(MergeArgs),
}

#[derive(Debug, Args)]
struct MergeArgs {
    /// The sweep spec the shards were run from.
    #[arg(value_name = "SPEC")]
    spec: PathBuf,
    /// The shard files (results-shard-*-of-N.parquet), in any order.
    #[arg(value_name = "SHARD", required = true)]
    shards: Vec<PathBuf>,
    /// Output folder, created if missing [default: out/sweep-<sweep name>].
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Leave out the SVG histograms and scatter plots.
    #[arg(long)]
    no_plots: bool,
}

pub fn run(a: SweepArgs) -> Result<ExitCode, Failure> {
    if let Some(SweepCommand::Merge(m)) = a.command {
        return merge(m);
    }
    let spec_path = a.spec.expect("clap requires SPEC without a subcommand");
    let spec = Spec::from_file(&spec_path).bad_input()?;
    let out_dir = out_dir(&a.out, &spec)?;
    let shard = a.shard.unwrap_or(Shard::ALL);
    let file = if shard == Shard::ALL {
        out_dir.join("results.parquet")
    } else {
        out_dir.join(format!(
            "results-shard-{}-of-{}.parquet",
            shard.index, shard.count
        ))
    };
    let n = shard.range(spec.members).count() as u64;
    let threads = a
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let bar = progress_bar(n, format!("sweep {} {shard}", spec.name));
    let started = Instant::now();
    sepiida_sweep::run(&spec, shard, Some(threads), &file, &|_| bar.inc(1))
        .context("writing the results")
        .run_failed()?;
    let wall = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    println!(
        "{n} members in {wall:.2} s ({:.1} members/s) on {threads} threads → {}",
        n as f64 / wall.max(1e-9),
        file.display()
    );
    if let Some(series) = &spec.series {
        println!(
            "each member's series (every {} s) → {}",
            series.every_s,
            sepiida_sweep::output::series_path(&file).display()
        );
    }
    if shard != Shard::ALL {
        println!(
            "shard {shard}: members {}..{}; join the shards with `sepiida sweep merge`",
            shard.range(spec.members).start,
            shard.range(spec.members).end
        );
        let rows = read_results(&spec, &file).run_failed()?.rows;
        refuse_invalid_members(&rows)?;
        return Ok(ExitCode::SUCCESS);
    }
    report(&spec, &file, &out_dir, !a.no_plots)
}

fn merge(m: MergeArgs) -> Result<ExitCode, Failure> {
    let spec = Spec::from_file(&m.spec).bad_input()?;
    let out_dir = out_dir(&m.out, &spec)?;
    let file = out_dir.join("results.parquet");
    let inputs: Vec<&Path> = m.shards.iter().map(PathBuf::as_path).collect();
    let n = sepiida_sweep::merge(&spec, &inputs, &file).bad_input()?;
    println!(
        "{n} members from {} shards → {}",
        inputs.len(),
        file.display()
    );
    if spec.series.is_some() {
        println!(
            "their series → {}",
            sepiida_sweep::output::series_path(&file).display()
        );
    }
    report(&spec, &file, &out_dir, !m.no_plots)
}

fn out_dir(out: &Option<PathBuf>, spec: &Spec) -> Result<PathBuf, Failure> {
    let dir = out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(format!("sweep-{}", spec.name)));
    fs::create_dir_all(&dir)
        .with_context(|| format!("cannot create the output folder {}", dir.display()))
        .run_failed()?;
    Ok(dir)
}

/// summary.md (printed too) and the plots, from the results file as written.
fn report(spec: &Spec, file: &Path, out_dir: &Path, plots: bool) -> Result<ExitCode, Failure> {
    let rows: Vec<MemberResult> = read_results(spec, file).run_failed()?.rows;
    let md = sepiida_sweep::summary::markdown(spec, &rows);
    let summary = out_dir.join("summary.md");
    fs::write(&summary, &md)
        .with_context(|| format!("cannot write {}", summary.display()))
        .run_failed()?;
    println!("{md}");
    if plots {
        let dir = out_dir.join("plots");
        fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create {}", dir.display()))
            .run_failed()?;
        let files = sepiida_sweep::summary::plots(spec, &rows, &dir)
            .map_err(anyhow::Error::msg)
            .run_failed()?;
        println!("{} plots in {}", files.len(), dir.display());
    }
    refuse_invalid_members(&rows)?;
    Ok(ExitCode::SUCCESS)
}

/// A sweep that asked for members with invalid input (values that make a vehicle, scenario,
/// mission or parameter refused) is itself invalid input, exit status 2, once its results
/// are written: the members that ran are kept. A valid member whose mission aborts, or whose
/// run fails, is a result, not this.
fn refuse_invalid_members(rows: &[MemberResult]) -> Result<(), Failure> {
    let invalid = sepiida_sweep::summary::invalid_members(rows);
    match invalid.first() {
        None => Ok(()),
        Some((member, e)) => Err(anyhow::anyhow!(
            "{} of {} members have invalid input (the summary lists them); the first, member \
             {member}: {e}",
            invalid.len(),
            rows.len()
        ))
        .bad_input(),
    }
}

fn progress_bar(members: u64, message: String) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(members), ProgressDrawTarget::stderr());
    let style = ProgressStyle::with_template(
        "{msg} [{wide_bar}] {pos}/{len} members  {per_sec}  eta {eta}",
    )
    .unwrap_or_else(|_| ProgressStyle::default_bar())
    .progress_chars("=> ");
    bar.set_style(style);
    bar.set_message(message);
    bar
}
