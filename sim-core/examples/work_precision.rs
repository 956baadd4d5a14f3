//! The integrators' error against their work on every preset: each preset run with DOPRI5 at
//! several tolerances (and RK4 at several steps), its error against a DOPRI5 run at
//! `rtol = 1e-13` (the final pose, and the largest deviation of the sampled trajectory), against
//! the right-hand-side evaluations it took; and the same for DOPRI5 switching to RODAS4 where a
//! stiff mode holds its step (`dopri5_rodas4`). Prints one CSV row per run (docs/performance.md),
//! then each preset's evaluations in its first and its last simulated second with its own
//! integrator (a step set by accuracy grows once the grasp has settled; one set by stability
//! does not), and the eigenvalues of largest modulus of the right-hand side's Jacobian at the
//! end of the run (central differences of stages 1–4 over `(x, ẋ)`): what bounds that step.

mod common;

use sim_core::pipeline::{Data, forward};
use sim_core::scenario::{Dopri5Config, IntegratorConfig, Rk4Config, Scenario, presets};
use sim_core::simulation::Simulation;

/// A run's samples (`x` at each sample) and its evaluations.
struct Trajectory {
    samples: Vec<Vec<f64>>,
    evaluations: u64,
    status: &'static str,
}

fn run(scenario: &Scenario) -> Result<Trajectory, Box<dyn std::error::Error>> {
    let mut sim = scenario.build()?.start()?;
    let n = sim.model().n_dof();
    let mut samples = Vec::new();
    let status = sim.advance(f64::INFINITY, &mut |view| {
        samples.push(view.state.x[..n].to_vec());
    });
    Ok(Trajectory {
        samples,
        evaluations: sim.integrator_stats().rhs_evals,
        status: status.key(),
    })
}

/// The largest absolute difference of `a` and `b` over the first `len` samples, and at the last
/// common sample (rad or m; joint angles, object position and angle alike).
fn errors(a: &Trajectory, b: &Trajectory) -> (f64, f64) {
    let len = a.samples.len().min(b.samples.len());
    let diff = |k: usize| {
        a.samples[k]
            .iter()
            .zip(&b.samples[k])
            .map(|(u, v)| (u - v).abs())
            .fold(0.0, f64::max)
    };
    let worst = (0..len).map(diff).fold(0.0, f64::max);
    let last = if len == 0 { f64::NAN } else { diff(len - 1) };
    (last, worst)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    common::report(format_args!(
        "preset,method,setting,evaluations,status,final_error,max_sample_error"
    ));
    for name in presets::names() {
        let base = presets::get(name).ok_or("preset missing")?;
        let mut reference = base.clone();
        reference.integrator = IntegratorConfig::Dopri5(Dopri5Config {
            rtol: 1e-13,
            atol: 1e-15,
            h_init_secs: None,
            h_max_secs: None,
            max_steps: Some(10_000_000),
        });
        let truth = run(&reference)?;
        let mut cases: Vec<(String, String, IntegratorConfig)> = Vec::new();
        cases.push(("default".into(), "preset".into(), base.integrator.clone()));
        // atol = rtol/100, written out (rtol·1e-2 is not always the decimal literal).
        let tolerances = [
            (1e-6, 1e-8),
            (1e-7, 1e-9),
            (1e-8, 1e-10),
            (1e-9, 1e-11),
            (1e-10, 1e-12),
            (1e-11, 1e-13),
        ];
        for (method, skip) in [("dopri5", 0), ("dopri5_rodas4", 1)] {
            for &(rtol, atol) in &tolerances[skip..] {
                let config = Dopri5Config {
                    rtol,
                    atol,
                    h_init_secs: None,
                    h_max_secs: None,
                    max_steps: Some(10_000_000),
                };
                let integrator = if skip == 0 {
                    IntegratorConfig::Dopri5(config)
                } else {
                    IntegratorConfig::Dopri5Rodas4(config)
                };
                cases.push((method.into(), format!("rtol={rtol:e}"), integrator));
            }
        }
        for dt_secs in [1e-4, 5e-5, 2.5e-5] {
            cases.push((
                "rk4".into(),
                format!("dt={dt_secs:e}"),
                IntegratorConfig::Rk4(Rk4Config { dt_secs }),
            ));
        }
        for (method, setting, integrator) in cases {
            let mut s = base.clone();
            s.integrator = integrator;
            let t = run(&s)?;
            let (last, worst) = errors(&t, &truth);
            common::report(format_args!(
                "{name},{method},{setting},{},{},{last:.3e},{worst:.3e}",
                t.evaluations, t.status
            ));
        }
    }
    common::report(format_args!(
        "\npreset,end_secs,evaluations_first_second,evaluations_last_second"
    ));
    for name in presets::names() {
        let base = presets::get(name).ok_or("preset missing")?;
        let whole = run(&base)?;
        let end = (whole.samples.len().saturating_sub(1)) as f64 * base.sample_interval_secs;
        let evaluations_until = |secs: f64| -> Result<u64, Box<dyn std::error::Error>> {
            let mut s = base.clone();
            s.duration_secs = secs;
            Ok(run(&s)?.evaluations)
        };
        let first = evaluations_until(1.0)?;
        let last = whole.evaluations - evaluations_until(end - 1.0)?;
        common::report(format_args!("{name},{end:.3},{first},{last}"));
    }
    common::report(format_args!("\npreset,largest_eigenvalues_per_s"));
    for name in presets::names() {
        let mut sim = presets::get(name)
            .ok_or("preset missing")?
            .build()?
            .start()?;
        sim.advance(f64::INFINITY, &mut |_| ());
        let eig = jacobian_eigenvalues(&sim)?;
        let text: Vec<String> = eig
            .iter()
            .take(4)
            .map(|(re, im)| format!("{re:.0}{im:+.0}i"))
            .collect();
        common::report(format_args!("{name},{}", text.join(" ")));
    }
    Ok(())
}

/// The eigenvalues of `∂(ẋ, ẍ)/∂(x, ẋ)` at the simulation's state, largest modulus first.
fn jacobian_eigenvalues(sim: &Simulation) -> Result<Vec<(f64, f64)>, Box<dyn std::error::Error>> {
    let model = sim.model();
    let state = *sim.state();
    let n = model.n_dof();
    let f = |y: &[f64]| -> Result<Vec<f64>, Box<dyn std::error::Error>> {
        let mut data = Data::default();
        forward(
            model,
            sim.controller(),
            state.t_secs,
            &y[..n],
            &y[n..],
            &state.anchors,
            &state.memory,
            &mut data,
        )?;
        Ok(y[n..]
            .iter()
            .chain(&data.dynamics.xddot[..n])
            .copied()
            .collect())
    };
    let y0: Vec<f64> = state.x[..n]
        .iter()
        .chain(&state.xdot[..n])
        .copied()
        .collect();
    let mut jac = nalgebra::DMatrix::zeros(2 * n, 2 * n);
    for j in 0..2 * n {
        let h = 1e-7 * y0[j].abs().max(1e-3);
        let (mut yp, mut ym) = (y0.clone(), y0.clone());
        yp[j] += h;
        ym[j] -= h;
        let (fp, fm) = (f(&yp)?, f(&ym)?);
        for i in 0..2 * n {
            jac[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    let mut eig: Vec<(f64, f64)> = jac
        .complex_eigenvalues()
        .iter()
        .map(|c| (c.re, c.im))
        .collect();
    eig.sort_by(|a, b| libm::hypot(b.0, b.1).total_cmp(&libm::hypot(a.0, a.1)));
    Ok(eig)
}
