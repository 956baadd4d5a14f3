//! The `grasplab` command line: `run`, `reproduce`, `sweep`, `shape`, `bench` and `presets`.

use std::fs;
use std::io::{BufWriter, IsTerminal};
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use grasplab::cli::{bench, load_scenario, reproduce, shape, sweep};
use grasplab::outputs::csv;
use grasplab::outputs::record::{RunRecord, record};
use grasplab::outputs::rerun_target::Target;
use grasplab::outputs::summary::Summary;

/// grasplab: the two-finger grasp of "A controller for stable grasping and desired finger
/// shaping without contact sensing", as a tool.
#[derive(Parser, Debug)]
#[command(name = "grasplab", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run one scenario (a JSON file, or a preset name) and print its summary.
    Run {
        /// Scenario file, or the name of a preset (see `grasplab presets`).
        scenario: String,
        /// Write `samples.csv` (one column per observable) and `summary.json` here.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print the summary as one JSON object instead of text.
        #[arg(long)]
        json: bool,
        /// Also write a Rerun recording of the run to this `.rrd` file (needs the `rerun`
        /// feature; see docs/rerun.md).
        #[arg(long, value_name = "FILE", conflicts_with = "rerun_connect")]
        rrd: Option<PathBuf>,
        /// Also stream the run to a Rerun viewer's gRPC address, e.g.
        /// `rerun+http://127.0.0.1:9876/proxy` (start one with `rerun --serve-grpc`; needs the
        /// `rerun` feature).
        #[arg(long, value_name = "URL")]
        rerun_connect: Option<String>,
    },
    /// Run every preset of the paper and write its figures (SVG and PNG) and summary.md/json.
    Reproduce {
        /// Output folder.
        #[arg(long, default_value = "out/reproduce")]
        out: PathBuf,
    },
    /// Run a sweep file in parallel on all cores, one CSV row per run, or one shard of it on a
    /// cluster (`--shard K/N`, a Slurm array task, a Kubernetes Indexed Job); merge shards
    /// (`grasplab sweep merge DIR --out FILE`); draw its rows (`grasplab sweep plot`).
    Sweep(sweep::SweepArgs),
    /// Measure evaluations per second and the wall time of each preset.
    Bench {
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
        /// Runs per preset (the best is reported).
        #[arg(long, default_value_t = 3)]
        repeat: usize,
        /// Also count each preset's `grasplab run PRESET --json` instructions with
        /// `valgrind --tool=callgrind` (load-independent; valgrind must be installed).
        #[arg(long)]
        callgrind: bool,
    },
    /// Import a shape: `grasplab shape import FILE --out shape.json` (an SVG's first closed
    /// path or a CSV of points, as a smooth convex `object.shape`).
    Shape(shape::ShapeArgs),
    /// List the built-in presets.
    Presets,
    /// Run the service: REST API, WebSocket live sessions, batch jobs and the playground.
    Serve(grasplab::service::config::ServeConfig),
}

/// Runs `scenario` and records it to Rerun (the sink is opened first: a bad path or URL fails
/// before the run); reports what was logged on stderr.
#[cfg(feature = "rerun")]
fn record_with_rerun(
    scenario: &sim_core::scenario::Scenario,
    target: &Target,
) -> Result<RunRecord> {
    use grasplab::outputs::rerun::{RerunError, record_to};
    let flag = target.flag();
    let (run, written) = record_to(scenario, target).map_err(|e| match e {
        RerunError::Scenario(e) => anyhow::Error::new(e),
        e => anyhow::Error::new(e).context(format!("{flag}: no recording was made")),
    })?;
    eprintln!(
        "rerun: {} samples, {} scenes and {} health events on the {} timeline to {target}",
        written.samples,
        written.scenes,
        written.events,
        grasplab::outputs::rerun::TIMELINE
    );
    Ok(run)
}

/// Without the `rerun` feature: the flag's error, before anything runs.
#[cfg(not(feature = "rerun"))]
fn record_with_rerun(_: &sim_core::scenario::Scenario, target: &Target) -> Result<RunRecord> {
    anyhow::bail!(
        "{} needs Rerun support, and this grasplab was built without it: build with \
         `cargo build --release -p grasplab --features rerun`",
        target.flag()
    )
}

/// Structured logs on stderr (`RUST_LOG` filters; default `info`).
fn init_logging(json: bool) {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr);
    if json {
        builder.json().init();
    } else {
        builder.init();
    }
}

/// Runs the command; an error is printed once, as its chain of causes (no backtrace: these are
/// the user's errors, such as an invalid scenario, not the program's), with exit status 1.
fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    let tty = std::io::stderr().is_terminal();
    match cli.command {
        Command::Run {
            scenario,
            out,
            json,
            rrd,
            rerun_connect,
        } => {
            let scenario = load_scenario(&scenario)?;
            let rerun = match (rrd, rerun_connect) {
                (Some(path), _) => Some(Target::File(path)),
                (None, Some(url)) => Some(Target::Connect(url)),
                (None, None) => None,
            };
            let run = match rerun {
                None => {
                    let sim = scenario.build()?.start()?;
                    record(&scenario.name, sim, &mut |_| ())
                }
                Some(to) => record_with_rerun(&scenario, &to)?,
            };
            let summary = Summary::of(&run);
            if let Some(dir) = out {
                fs::create_dir_all(&dir)
                    .with_context(|| format!("cannot create {}", dir.display()))?;
                let csv_path = dir.join("samples.csv");
                let file = fs::File::create(&csv_path)
                    .with_context(|| format!("cannot write {}", csv_path.display()))?;
                csv::write_samples(&mut BufWriter::new(file), run.n_joints, &run.samples)
                    .with_context(|| format!("cannot write {}", csv_path.display()))?;
                let json_path = dir.join("summary.json");
                fs::write(&json_path, serde_json::to_string_pretty(&summary)?)
                    .with_context(|| format!("cannot write {}", json_path.display()))?;
            }
            if json {
                println!("{}", serde_json::to_string(&summary)?);
            } else {
                print!("{}", summary.to_text());
            }
        }
        Command::Reproduce { out } => {
            let repro = reproduce::reproduce(&out, tty)?;
            for c in &repro.comparisons {
                println!(
                    "{:<64} paper {:<12} ours {:<44} {}",
                    c.quantity,
                    c.paper,
                    c.ours,
                    if c.agrees { "agrees" } else { "DIFFERS" }
                );
            }
            println!(
                "wrote {} figures, summary.md and summary.json to {}",
                repro.figures.len(),
                out.display()
            );
        }
        Command::Sweep(args) => sweep::main(args, tty)?,
        Command::Bench {
            json,
            repeat,
            callgrind,
        } => {
            let report = bench::bench(repeat, callgrind)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                println!(
                    "constrained-dynamics evaluation: {:.0} ns ({:.2} M/s)",
                    report.ns_per_evaluation,
                    report.evaluations_per_sec / 1e6
                );
                for p in &report.presets {
                    println!(
                        "{:<26} {:>6.2} s simulated in {:>8.2} ms ({} steps, {} rejected, {} evaluations; {})",
                        p.preset,
                        p.simulated_secs,
                        p.wall_ms,
                        p.accepted_steps,
                        p.rejected_steps,
                        p.evaluations,
                        p.status
                    );
                }
                println!(
                    "\nper preset, best of {repeat} (ms): evaluations alone (estimated), the run \
                     unsampled, a full run, `run --json` in process, a sweep row the old way and the new way"
                );
                println!(
                    "{:<26} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>8}  same",
                    "preset",
                    "evals",
                    "unsampled",
                    "run",
                    "run json",
                    "row old",
                    "row new",
                    "speed-up"
                );
                for p in &report.presets {
                    println!(
                        "{:<26} {:>9.2} {:>9.2} {:>9.2} {:>9.2} {:>9.2} {:>9.2} {:>7.3}×  {}",
                        p.preset,
                        p.evaluations_ms,
                        p.unsampled_ms,
                        p.record_ms,
                        p.run_json_ms,
                        p.row_full_ms,
                        p.row_ms,
                        p.row_speedup,
                        if p.rows_identical { "yes" } else { "NO" }
                    );
                }
                println!(
                    "sweep rows, all presets: {:.3}× faster than the old way",
                    report.row_speedup_all_presets
                );
                if callgrind {
                    println!(
                        "\n`grasplab run PRESET --json` under callgrind: instructions, per evaluation, beside the wall time of `run --json` in process"
                    );
                    println!(
                        "{:<26} {:>14} {:>10} {:>9}",
                        "preset", "instructions", "per eval", "run json"
                    );
                    for p in &report.presets {
                        if let Some(c) = p.callgrind {
                            println!(
                                "{:<26} {:>14} {:>10.0} {:>9.2}",
                                p.preset, c.instructions, c.per_evaluation, p.run_json_ms
                            );
                        }
                    }
                }
            }
        }
        Command::Shape(args) => println!("{}", shape::main(args)?),
        Command::Presets => {
            for name in sim_core::scenario::presets::names() {
                println!("{name}");
            }
        }
        Command::Serve(config) => {
            init_logging(config.log_json);
            let runtime = tokio::runtime::Builder::new_multi_thread()
                .enable_all()
                .build()
                .context("cannot start the async runtime")?;
            runtime.block_on(grasplab::service::server::serve(config))?;
        }
    }
    Ok(())
}
