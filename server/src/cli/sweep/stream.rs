//! Runs a sweep's runs in parallel on all cores (rayon) and hands their rows over in index
//! order as they finish, a bounded chunk at a time: memory stays flat however many runs there
//! are. Progress goes to stderr: a bar on a terminal, plain lines otherwise (as under Slurm).

use std::io;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use sim_core::scenario::SweepPlan;

use crate::outputs::sweep_rows::{SweepColumns, SweepRow};

/// Runs per worker thread in one chunk: enough that the wait for a chunk's slowest run is
/// small beside the chunk, few enough that a chunk's rows are a few hundred kilobytes.
const RUNS_PER_THREAD: usize = 32;

/// How often a plain progress line is printed.
const PLAIN_EVERY: Duration = Duration::from_secs(10);

/// Progress of a sweep on stderr.
pub struct Progress {
    bar: ProgressBar,
    plain: Option<Plain>,
}

/// Plain progress lines, for a stderr that is not a terminal.
struct Plain {
    total: u64,
    started: Instant,
    last: Instant,
}

impl Progress {
    /// A bar when `tty`, plain lines otherwise, over `total` runs; nothing at all when `quiet`.
    pub fn new(total: usize, tty: bool, quiet: bool) -> Self {
        let total = total as u64;
        let bar = if tty && !quiet {
            ProgressBar::new(total)
        } else {
            ProgressBar::hidden()
        };
        bar.set_style(
            ProgressStyle::with_template(
                "sweep [{bar:40}] {pos}/{len} runs {elapsed_precise} (eta {eta})",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        let now = Instant::now();
        let plain = (!tty && !quiet).then_some(Plain {
            total,
            started: now,
            last: now,
        });
        Self { bar, plain }
    }

    /// `done` runs are behind us, `resumed` of them from an earlier attempt.
    pub fn set(&mut self, done: u64, resumed: u64) {
        self.bar.set_position(done);
        if let Some(p) = &mut self.plain {
            let now = Instant::now();
            if now.duration_since(p.last) >= PLAIN_EVERY || done == p.total {
                p.last = now;
                let secs = now.duration_since(p.started).as_secs_f64();
                let rate = (done - resumed) as f64 / secs.max(1e-9);
                let left = (p.total - done) as f64 / rate.max(1e-9);
                eprintln!(
                    "sweep: {done}/{} runs ({:.0}%), {rate:.1} runs/s, {left:.0} s left",
                    p.total,
                    100.0 * done as f64 / p.total.max(1) as f64
                );
            }
        }
    }

    /// The end.
    pub fn finish(&self) {
        self.bar.finish();
    }
}

/// Runs the runs `indices` of `plan` (in parallel) and passes each row to `sink` in the order
/// of `indices`; `progress` counts from `resumed` rows already done. Returns the rows passed.
///
/// # Errors
/// The first error of `sink` (the runs after it are not run).
pub fn run_rows(
    plan: &SweepPlan,
    columns: &SweepColumns,
    indices: impl Iterator<Item = usize>,
    progress: &mut Progress,
    resumed: u64,
    mut sink: impl FnMut(&SweepRow) -> io::Result<()>,
) -> io::Result<u64> {
    let chunk_len = rayon::current_num_threads().max(1) * RUNS_PER_THREAD;
    let mut indices = indices.peekable();
    let mut chunk = Vec::with_capacity(chunk_len);
    let mut done = 0;
    while indices.peek().is_some() {
        chunk.clear();
        chunk.extend(indices.by_ref().take(chunk_len));
        let rows: Vec<SweepRow> = chunk
            .par_iter()
            .map(|&i| columns.run_index(plan, i))
            .collect();
        for row in &rows {
            sink(row)?;
        }
        done += rows.len() as u64;
        progress.set(resumed + done, resumed);
    }
    progress.finish();
    Ok(done)
}
