//! The scenario and the run's summary (with the equilibrium report) as markdown documents.

use sim_core::scenario::Scenario;

use crate::outputs::summary::{Check, Summary};

/// The scenario as a markdown document: its name, description and JSON.
pub fn scenario_markdown(scenario: &Scenario) -> String {
    let mut md = format!("# Scenario `{}`\n\n", scenario.name);
    if let Some(d) = &scenario.description {
        md.push_str(d);
        md.push_str("\n\n");
    }
    md.push_str("```json\n");
    md.push_str(&scenario.to_json_pretty());
    md.push_str("\n```\n");
    md
}

/// A run's summary as a markdown document: the status, the final state, the equilibrium report
/// (section III-A, one row per statement) and the numerical checks.
pub fn report_markdown(s: &Summary) -> String {
    use std::fmt::Write as _;
    let f = &s.final_state;
    let mut md = format!(
        "# {}: {} at t = {:.4} s\n\n",
        s.scenario, s.status, s.end_time_secs
    );
    if let Some(stop) = &s.stop {
        let finger = stop
            .finger
            .map_or(String::new(), |k| format!(" (finger {k})"));
        let _ = writeln!(
            md,
            "Stopped: `{}`{finger} at t = {:.9} s.\n",
            stop.reason, stop.time_secs
        );
    }
    md.push_str("| at the end | value |\n| --- | --- |\n");
    let _ = writeln!(
        md,
        "| f_c1, f_c2 | {:.6} N, {:.6} N |",
        f.contact_force_n[0], f.contact_force_n[1]
    );
    let _ = writeln!(md, "| α | {:.4}° |", f.alpha_deg);
    let _ = writeln!(md, "| φ0 | {:.4}° |", f.phi0_deg);
    let _ = writeln!(md, "| φ2 − φ1 | {:.4}° |", f.finger_angle_diff_deg);
    let _ = writeln!(
        md,
        "| object (x_o, y_o, θ_o) | {:.6} m, {:.6} m, {:.4}° |",
        f.object_pose.x_m, f.object_pose.y_m, f.object_pose.theta_deg
    );
    let _ = writeln!(md, "| tip distance | {:.6} m |", f.tip_distance_m);
    let _ = writeln!(
        md,
        "| interaction length l | {:.6} m |",
        f.interaction_length_m
    );
    if s.equilibrium.is_empty() {
        md.push_str("\nThe equilibrium theory does not cover this controller.\n");
    } else {
        md.push_str(
            "\n## Equilibrium (section III-A)\n\n\
             | statement | measured | predicted | difference | unit | holds | settled at |\n\
             | --- | --- | --- | --- | --- | --- | --- |\n",
        );
        for Check { check: c, holds } in &s.equilibrium {
            let settled = c
                .settled_at_secs
                .map_or("not settled".to_owned(), |t| format!("{t:.3} s"));
            let _ = writeln!(
                md,
                "| {} | {:.8} | {:.8} | {:.2e} | {} | {} | {settled} |",
                c.statement,
                c.measured,
                c.predicted,
                c.difference,
                c.unit,
                if *holds { "yes" } else { "no" }
            );
        }
    }
    let _ = write!(
        md,
        "\n## Checks\n\n| check | value |\n| --- | --- |\n\
         | energy balance (relative error) | {:.3e} |\n\
         | largest constraint residual | {:.3e} m |\n\
         | samples | {} |\n",
        s.checks.energy_balance_rel_err, s.checks.max_constraint_residual_m, s.samples
    );
    md
}
