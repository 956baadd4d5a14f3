//! `grasplab reproduce`: runs every preset of the paper's simulations, writes one figure per simulated figure (SVG and PNG) and a summary of every number the paper reports beside ours.

use std::fmt::Write as _;
use std::fs;
use std::path::Path;

use anyhow::{Context, Result};
use grasplab_figures::TimeFigure;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;
use sim_core::columns::figure_of;
use sim_core::math::rad_to_deg;
use sim_core::scenario::presets;
use sim_core::simulation::Status;

use crate::outputs::plots;
use crate::outputs::record::{RunRecord, record};
use crate::outputs::summary::Summary;

/// One number the paper reports, beside ours.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    /// What it is.
    pub quantity: String,
    /// Where the paper says it.
    pub source: &'static str,
    /// The paper's value, as printed.
    pub paper: String,
    /// Ours.
    pub ours: String,
    /// `ours − paper` where both are numbers.
    pub difference: Option<f64>,
    /// Whether ours agrees with the paper within `tolerance`.
    pub agrees: bool,
    /// The tolerance of the comparison, in the quantity's unit.
    pub tolerance: Option<f64>,
}

/// The machine-readable result of `reproduce`.
#[derive(Clone, Debug, Serialize)]
pub struct Reproduction {
    /// Every number of the paper beside ours.
    pub comparisons: Vec<Comparison>,
    /// The run summaries, by preset.
    pub runs: Vec<Summary>,
    /// The figure files written (without extension).
    pub figures: Vec<String>,
}

fn numeric(
    quantity: &str,
    source: &'static str,
    paper: f64,
    ours: f64,
    unit: &str,
    tolerance: f64,
) -> Comparison {
    let difference = ours - paper;
    Comparison {
        quantity: quantity.to_owned(),
        source,
        paper: format!("{paper} {unit}"),
        ours: format!("{ours:.4} {unit}"),
        difference: Some(difference),
        agrees: difference.abs() <= tolerance,
        tolerance: Some(tolerance),
    }
}

fn unstable(quantity: &str, source: &'static str, r: &RunRecord) -> Comparison {
    let (ours, agrees) = if let Status::Stopped { reason, time_secs } = r.status {
        (
            format!("unstable: {} at t = {time_secs:.3} s", reason.key()),
            true,
        )
    } else {
        let drift = r.last().map_or(f64::NAN, |o| {
            libm::hypot(o.object_velocity[0], o.object_velocity[1])
        });
        (
            format!("no stop within the run; object speed at the end {drift:.2e} m/s"),
            drift > 1e-4,
        )
    };
    Comparison {
        quantity: quantity.to_owned(),
        source,
        paper: "unstable".into(),
        ours,
        difference: None,
        agrees,
        tolerance: None,
    }
}

fn final_force(r: &RunRecord) -> f64 {
    r.last().map_or(f64::NAN, |o| {
        0.5 * (o.contact_force_n[0] + o.contact_force_n[1])
    })
}

fn comparisons(runs: &[RunRecord]) -> Vec<Comparison> {
    let find = |name: &str| runs.iter().find(|r| r.name == name);
    let mut out = Vec::new();
    let phi0 = |r: &RunRecord| r.last().map_or(f64::NAN, |o| rad_to_deg(o.phi0_rad));
    if let Some(r) = find("fig6_shaping_0") {
        out.push(numeric(
            "φ0 at equilibrium, shaping γs = 0°",
            "section IV, Fig. 6",
            -14.19,
            phi0(r),
            "°",
            0.01,
        ));
    }
    if let Some(r) = find("fig7_shaping_90") {
        out.push(numeric(
            "φ0 at equilibrium, shaping γs = 90°",
            "section IV, Fig. 7",
            -1.25,
            phi0(r),
            "°",
            0.01,
        ));
        out.push(numeric(
            "grasping force f_c, shaping γs = 90°",
            "Fig. 11",
            4.0,
            final_force(r),
            "N",
            1e-3,
        ));
        let largest = |f: fn(&sim_core::observe::Observables) -> [f64; 2]| {
            r.samples
                .iter()
                .flat_map(f)
                .fold(0.0_f64, |m, a| m.max(rad_to_deg(a).abs()))
        };
        let claim = |quantity: &str, largest: f64| Comparison {
            quantity: quantity.to_owned(),
            source: "Fig. 12 (\"staying less than 20 degrees during grasping\")",
            paper: "< 20 °".into(),
            ours: format!("{largest:.2} °"),
            difference: None,
            agrees: largest < 20.0,
            tolerance: None,
        };
        out.push(claim(
            "largest force angle φ_fi = α ± φ0 (eq. 1), shaping γs = 90°",
            largest(|o| o.force_angle_geometric_rad),
        ));
        out.push(claim(
            "largest force angle atan(λ_i/f_i) (eq. 21), shaping γs = 90° (its peak is the first instant)",
            largest(|o| o.force_angle_rad),
        ));
    }
    if let Some(r) = find("fig5_estimator") {
        out.push(numeric(
            "grasping force at equilibrium, controller [23]",
            "section IV, Fig. 16",
            7.78,
            final_force(r),
            "N",
            0.01,
        ));
    }
    if let Some(r) = find("fig4_tactile") {
        out.push(numeric(
            "grasping force at equilibrium, controller [24] without error",
            "Fig. 4",
            4.0,
            final_force(r),
            "N",
            1e-3,
        ));
    }
    if let Some(r) = find("fig14_tactile_error_5deg") {
        out.push(unstable(
            "controller [24] with +5°/−5° contact-direction error",
            "Figs. 14–15",
            r,
        ));
    }
    if let Some(r) = find("tactile_error_1deg") {
        out.push(unstable(
            "controller [24] with +1°/−1° contact-direction error",
            "section IV (\"even smaller errors (1°)\")",
            r,
        ));
    }
    out
}

fn markdown(repro: &Reproduction) -> String {
    let mut md = String::from("# grasplab reproduce: the paper's numbers beside ours\n\n");
    md.push_str("| quantity | where | paper | ours | difference | agrees |\n| --- | --- | --- | --- | --- | --- |\n");
    for c in &repro.comparisons {
        let diff = c
            .difference
            .map_or(String::from("—"), |d| format!("{d:+.4}"));
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} |",
            c.quantity,
            c.source,
            c.paper,
            c.ours,
            diff,
            if c.agrees { "yes" } else { "**no**" }
        );
    }
    md.push_str("\n## Runs\n\n");
    for s in &repro.runs {
        let _ = writeln!(md, "```text\n{}```\n", s.to_text());
    }
    md.push_str("## Figures\n\n");
    for f in &repro.figures {
        let _ = writeln!(md, "- [{f}]({f}.svg) ([png]({f}.png))");
    }
    md
}

/// Runs the presets, writes the figures and `summary.md` / `summary.json` into `out_dir`.
///
/// # Errors
/// A preset that does not build, or a file that cannot be written.
pub fn reproduce(out_dir: &Path, show_progress: bool) -> Result<Reproduction> {
    fs::create_dir_all(out_dir).with_context(|| format!("cannot create {}", out_dir.display()))?;
    let bar = if show_progress {
        ProgressBar::new(100 * presets::names().len() as u64)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{msg:>10} [{bar:40}] {percent:>3}% {elapsed_precise}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_message("simulating");
    // Every preset is one of the paper's simulated figures.
    let runs: Vec<RunRecord> = presets::names()
        .par_iter()
        .map(|name| -> Result<RunRecord> {
            let scenario = presets::get(name).with_context(|| format!("no preset named {name}"))?;
            let sim = scenario.build()?.start()?;
            let duration = sim.options().duration_secs;
            let mut reported = 0_u64;
            let run = record(name, sim, &mut |t| {
                #[expect(
                    clippy::cast_possible_truncation,
                    clippy::cast_sign_loss,
                    reason = "a percentage in 0..=100"
                )]
                let done = (100.0 * t / duration).clamp(0.0, 100.0) as u64;
                bar.inc(done.saturating_sub(reported));
                reported = reported.max(done);
            });
            bar.inc(100 - reported);
            Ok(run)
        })
        .collect::<Result<_>>()?;
    bar.set_message("plotting");
    let find = |name: &str| {
        runs.iter()
            .find(|r| r.name == name)
            .with_context(|| format!("missing run {name}"))
    };
    let mut figures = Vec::new();
    let mut write_pose = |file: &str, title: &str, run: &RunRecord| -> Result<()> {
        if let Some(fig) = plots::pose_figure(title, run) {
            grasplab_figures::write_pose_figure(
                &fig,
                &out_dir.join(format!("{file}.svg")),
                &out_dir.join(format!("{file}.png")),
            )?;
            figures.push(file.to_owned());
        }
        Ok(())
    };
    write_pose(
        "fig03_shaping_140",
        "Fig. 3: proposed controller, γs = 140°",
        find("fig3_shaping_140")?,
    )?;
    write_pose(
        "fig04_tactile",
        "Fig. 4: controller [24]",
        find("fig4_tactile")?,
    )?;
    write_pose(
        "fig05_estimator",
        "Fig. 5: controller [23]",
        find("fig5_estimator")?,
    )?;
    write_pose(
        "fig06_shaping_0",
        "Fig. 6: proposed controller, γs = 0°",
        find("fig6_shaping_0")?,
    )?;
    write_pose(
        "fig07_shaping_90",
        "Fig. 7: proposed controller, γs = 90°",
        find("fig7_shaping_90")?,
    )?;
    let g90 = find("fig7_shaping_90")?;
    let err5 = find("fig14_tactile_error_5deg")?;
    let est = find("fig5_estimator")?;
    let est_final = final_force(est);
    let fig = |id: &str, run: &RunRecord, title: &str| -> Result<TimeFigure> {
        let figure = figure_of(id).with_context(|| format!("no figure {id}"))?;
        Ok(plots::time_figure(run, figure, title))
    };
    let mut fig16 = fig(
        "grasping_force",
        est,
        "Fig. 16: grasping force with controller [23]",
    )?;
    if let Some(panel) = fig16.panels.first_mut() {
        panel
            .reference_lines
            .push((format!("final {est_final:.2} N"), est_final));
    }
    let time_figures = [
        (
            "fig08_joint_velocities",
            fig(
                "joint_velocities",
                g90,
                "Fig. 8: joint angular velocities (γs = 90°)",
            )?,
        ),
        (
            "fig09_object_velocities",
            fig(
                "object_velocities",
                g90,
                "Fig. 9: object translational and angular velocities (γs = 90°)",
            )?,
        ),
        (
            "fig10_force_errors",
            fig("force_errors", g90, "Fig. 10: force errors (γs = 90°)")?,
        ),
        (
            "fig11_grasping_force",
            fig("grasping_force", g90, "Fig. 11: grasping force (γs = 90°)")?,
        ),
        (
            "fig12_force_angles",
            fig("force_angles", g90, "Fig. 12: force angles (γs = 90°)")?,
        ),
        (
            "fig13_angles",
            fig("angles", g90, "Fig. 13: angles α, φ0 and φ (γs = 90°)")?,
        ),
        (
            "fig14_tactile_error_force_angles",
            fig(
                "force_angles_and_phi0",
                err5,
                "Fig. 14: force angles and φ0, controller [24] with ±5° contact-direction error",
            )?,
        ),
        (
            "fig15_tactile_error_object",
            fig(
                "object_pose",
                err5,
                "Fig. 15: object position and orientation, controller [24] with ±5° error",
            )?,
        ),
        ("fig16_estimator_force", fig16),
    ];
    for (file, fig) in &time_figures {
        grasplab_figures::write_time_figure(
            fig,
            &out_dir.join(format!("{file}.svg")),
            &out_dir.join(format!("{file}.png")),
        )?;
        figures.push((*file).to_owned());
    }
    let repro = Reproduction {
        comparisons: comparisons(&runs),
        runs: runs.iter().map(Summary::of).collect(),
        figures,
    };
    fs::write(
        out_dir.join("summary.json"),
        serde_json::to_string_pretty(&repro)?,
    )
    .with_context(|| format!("cannot write {}", out_dir.join("summary.json").display()))?;
    fs::write(out_dir.join("summary.md"), markdown(&repro))
        .with_context(|| format!("cannot write {}", out_dir.join("summary.md").display()))?;
    bar.finish_with_message("done");
    Ok(repro)
}
