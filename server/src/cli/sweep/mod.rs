//! `grasplab sweep`: a sweep's runs in parallel on all cores, streamed in index order to one
//! CSV ([`stream`]); one shard of it, on a cluster node ([`shard`]); the shards merged back
//! into that CSV byte for byte ([`merge`]); `grasplab sweep plot` is [`super::sweep_plot`]. The rows are [`crate::outputs::sweep_rows`]'s.

pub mod merge;
pub mod shard;
pub mod stream;

use std::fs;
use std::io::{BufWriter, Write};
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use sim_core::scenario::{Sweep, SweepPlan};

use crate::outputs::sweep_rows::SweepColumns;
use crate::outputs::sweep_shards::ShardId;
use stream::{Progress, run_rows};

/// `grasplab sweep FILE …`, or `grasplab sweep merge …`.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    /// Merge shards instead of running a sweep.
    #[command(subcommand)]
    pub action: Option<SweepAction>,
    /// Running a sweep, or one shard of it.
    #[command(flatten)]
    pub run: RunArgs,
}

/// What `grasplab sweep` does besides running.
#[derive(clap::Subcommand, Debug)]
pub enum SweepAction {
    /// Merge the shards in a folder into the one CSV a single machine writes, byte for byte;
    /// refuses missing, incomplete, duplicated or foreign shards.
    Merge {
        /// The folder of `shard-K-of-N.csv` and `.json` files.
        dir: PathBuf,
        /// The merged file.
        #[arg(long)]
        out: PathBuf,
        /// The merged file's format.
        #[arg(long, value_enum, default_value_t = Format::Csv)]
        format: Format,
    },
    /// Draw a sweep's CSV: a final value over one swept parameter (a line) or two (a heatmap),
    /// the runs that stopped coloured by their stop reason; writes SVG and PNG.
    Plot(super::sweep_plot::PlotArgs),
}

/// The format of a sweep's table.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// CSV, one line per run (what shards hold).
    Csv,
    /// Apache Parquet, typed columns (needs the `parquet` feature).
    Parquet,
}

/// Running a sweep, or one shard of it.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The sweep file (a base scenario or preset and the parameters to vary).
    #[arg(required = true)]
    pub sweep: Option<PathBuf>,
    /// The CSV file (default: standard output); for a shard, the folder of its files.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run shard K of N: the runs whose index is K modulo N, into `OUT/shard-K-of-N.csv` and
    /// `.json`. Without it, a Slurm array task runs shard (ID − MIN) / STEP of COUNT.
    #[arg(long, value_name = "K/N", value_parser = shard::parse_shard)]
    pub shard: Option<ShardId>,
    /// The number of shards: with `--count`, the runs of each; otherwise the shard is
    /// Kubernetes' `JOB_COMPLETION_INDEX` of N.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub shards: Option<u64>,
    /// Print the number of runs (the first line), and each shard's with `--shards`; run none.
    #[arg(long)]
    pub count: bool,
    /// The format of the table (`--out FILE`; shards are always CSV).
    #[arg(long, value_enum, default_value_t = Format::Csv)]
    pub format: Format,
}

/// Runs `grasplab sweep`; `tty` says whether stderr is a terminal (a progress bar) or not
/// (plain progress lines, as under Slurm).
///
/// # Errors
/// A sweep file that does not read or plan, a shard that cannot be chosen, I/O.
pub fn main(args: SweepArgs, tty: bool) -> Result<()> {
    match args.action {
        Some(SweepAction::Merge { dir, out, format }) => {
            let runs = match format {
                Format::Csv => merge::merge(&dir, &out)?,
                Format::Parquet => merge::merge_parquet(&dir, &out)?,
            };
            eprintln!(
                "merged {runs} runs from {} into {}",
                dir.display(),
                out.display()
            );
            return Ok(());
        }
        Some(SweepAction::Plot(args)) => {
            let (svg, png) = super::sweep_plot::plot(&args)?;
            eprintln!("wrote {} and {}", svg.display(), png.display());
            return Ok(());
        }
        None => {}
    }
    let RunArgs {
        sweep,
        out,
        shard,
        shards,
        count,
        format,
    } = args.run;
    let path = sweep.context("the sweep file is missing")?;
    let plan = load(&path)?;
    let shards = shards.map(|n| usize::try_from(n).unwrap_or(usize::MAX));
    if count {
        println!("{}", plan.len());
        if let Some(n) = shards {
            for k in 0..n.min(plan.len().max(1)) {
                println!("shard-{k}-of-{n}: {}", plan.shard_len(k, n));
            }
        }
        return Ok(());
    }
    let columns = SweepColumns::of(&plan)?;
    if let Some(id) = shard::select(shard, shards, &|name| std::env::var(name).ok())? {
        if format != Format::Csv {
            bail!("a shard is written as CSV; merge the shards with --format {format:?}");
        }
        let dir = out.context("a shard writes into a folder: give --out DIR")?;
        let run = shard::run_shard(&plan, &columns, id, &dir, tty)?;
        eprintln!(
            "shard {} of {}: {} runs ({} from an earlier attempt) in {}",
            id.shard,
            id.shards,
            run.resumed + run.ran,
            run.resumed,
            run.csv.display()
        );
        return Ok(());
    }
    let mut progress = Progress::new(plan.len(), tty, false);
    if format == Format::Parquet {
        let file = out.context("a Parquet table is a file: give --out FILE")?;
        let rows = write_parquet(&plan, &columns, &file, &mut progress)?;
        eprintln!("wrote {rows} runs to {}", file.display());
    } else if let Some(file) = &out {
        let f =
            fs::File::create(file).with_context(|| format!("cannot write {}", file.display()))?;
        let rows = write_all(&plan, &columns, &mut BufWriter::new(f), &mut progress)
            .with_context(|| format!("cannot write {}", file.display()))?;
        eprintln!("wrote {rows} runs to {}", file.display());
    } else {
        write_all(
            &plan,
            &columns,
            &mut std::io::stdout().lock(),
            &mut progress,
        )?;
    }
    Ok(())
}

/// Reads and plans a sweep file.
///
/// # Errors
/// The file does not read, or is not a valid sweep.
pub fn load(path: &std::path::Path) -> Result<SweepPlan> {
    let text =
        fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    Sweep::from_json(&text)
        .and_then(|s| s.plan())
        .with_context(|| format!("{} is not a valid sweep", path.display()))
}

/// Writes every run's row of `plan` under the header, in index order, as they finish.
///
/// # Errors
/// The writer's.
pub fn write_all(
    plan: &SweepPlan,
    columns: &SweepColumns,
    out: &mut impl Write,
    progress: &mut Progress,
) -> std::io::Result<u64> {
    writeln!(out, "{}", columns.header())?;
    let rows = run_rows(plan, columns, 0..plan.len(), progress, 0, |row| {
        writeln!(out, "{}", columns.csv_line(row))
    })?;
    out.flush()?;
    Ok(rows)
}

/// Writes every run's row of `plan` as Parquet to `file`.
///
/// # Errors
/// I/O, Parquet's.
#[cfg(feature = "parquet")]
fn write_parquet(
    plan: &SweepPlan,
    columns: &SweepColumns,
    file: &std::path::Path,
    progress: &mut Progress,
) -> Result<u64> {
    use crate::outputs::parquet::ParquetRows;
    let f = fs::File::create(file).with_context(|| format!("cannot write {}", file.display()))?;
    let mut table = ParquetRows::new(f, &columns.keys(), &plan.numeric_parameters())?;
    let mut failed = None;
    let rows = run_rows(plan, columns, 0..plan.len(), progress, 0, |row| {
        table.push(columns.record(row)).map_err(|e| {
            failed = Some(e);
            std::io::Error::other("parquet")
        })
    });
    if let Some(e) = failed {
        return Err(e).with_context(|| format!("cannot write {}", file.display()));
    }
    let rows = rows.with_context(|| format!("cannot write {}", file.display()))?;
    table
        .finish()
        .with_context(|| format!("cannot write {}", file.display()))?;
    Ok(rows)
}

/// Without the `parquet` feature: the flag's error, before anything runs.
#[cfg(not(feature = "parquet"))]
fn write_parquet(
    _: &SweepPlan,
    _: &SweepColumns,
    _: &std::path::Path,
    _: &mut Progress,
) -> Result<u64> {
    bail!("{}", merge::NO_PARQUET)
}
