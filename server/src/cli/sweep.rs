//! `grasplab sweep`: runs every point of a sweep in parallel on all cores (rayon), with a
//! progress bar; the rows are [`crate::outputs::sweep_rows`]'s.

use anyhow::Result;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use sim_core::scenario::Sweep;

use crate::outputs::sweep_rows::{SweepColumns, SweepRow};

/// Runs every point of `sweep` (in parallel, rayon's global pool); its columns and rows.
///
/// # Errors
/// A sweep that does not expand (bad path, too many points).
pub fn run_sweep(sweep: &Sweep, show_progress: bool) -> Result<(SweepColumns, Vec<SweepRow>)> {
    let points = sweep.expand()?;
    let columns = SweepColumns::of(&points);
    let bar = if show_progress {
        ProgressBar::new(points.len() as u64)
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
    let rows: Vec<SweepRow> = points
        .par_iter()
        .map(|p| {
            let row = columns.run_point(p);
            bar.inc(1);
            row
        })
        .collect();
    bar.finish();
    Ok((columns, rows))
}
