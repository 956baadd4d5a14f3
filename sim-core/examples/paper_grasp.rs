//! Runs the paper's grasp (Table I–II, half-disk object) with the shaping controller for each γs of Figs. 3, 6 and 7 and prints the final state.

mod common;

use std::sync::Arc;

use sim_core::math::{rad_to_deg, wrap_angle};
use sim_core::paper;
use sim_core::simulation::RunOptions;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = Arc::new(paper::model()?);
    for gamma_s_deg in [140.0, 90.0, 0.0] {
        let options = RunOptions {
            duration_secs: 5.0,
            ..RunOptions::default()
        };
        let mut sim = common::paper_simulation(&model, gamma_s_deg, options)?;
        let adj = *sim.initial_adjustment();
        let ((status, _), wall_secs) = common::timed(|| sim.run_to_end(|_| ()));
        let stats = sim.integrator_stats();
        common::report(format_args!(
            "  {:.1} ms wall, {} accepted + {} rejected steps, {} evaluations",
            wall_secs * 1e3,
            stats.accepted_steps,
            stats.rejected_steps,
            stats.rhs_evals
        ));
        let d = sim.data();
        let s = sim.state();
        let f = d.dynamics.multipliers_n;
        let phi_diff = d.fingers[1].phi_rad - d.fingers[0].phi_rad;
        let phi_t = [d.contact.frames[0].phi_t_rad, d.contact.frames[1].phi_t_rad];
        // Eq. 2: 2φ0 + π = φ2 − φ1 + φt2 − φt1.
        let phi0 = 0.5 * wrap_angle(phi_diff + phi_t[1] - phi_t[0] - std::f64::consts::PI);
        common::report(format_args!(
            "γs = {gamma_s_deg:>5}°: {} at t = {:.3} s; f_c = [{:.6}, {:.6}] N; φ0 = {:.4}°; φ2 − φ1 = {:.4}°; object ({:.6}, {:.6}, {:.4}°); start shift ({:.2e}, {:.2e}) m, {:.2e} rad",
            status.key(),
            s.t_secs,
            libm::hypot(f[0], f[2]),
            libm::hypot(f[1], f[3]),
            rad_to_deg(phi0),
            rad_to_deg(wrap_angle(phi_diff)),
            s.x[6],
            s.x[7],
            rad_to_deg(s.x[8]),
            adj.object_shift_m.x,
            adj.object_shift_m.y,
            adj.object_rotation_rad,
        ));
    }
    Ok(())
}
