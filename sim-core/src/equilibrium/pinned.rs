//! The predictor's results pinned as its hand-written dense linear algebra (Householder QR,
//! cyclic Jacobi eigen-decomposition, 4 × 4 Gaussian elimination) computed them, before the move
//! to nalgebra (`sim-core/tests/data/equilibrium_pinned.json`, written by a capture test at
//! `ffa2999`; it also keeps each case's iteration counts, which are not compared), for every
//! preset with an equilibrium prediction and the other cases of `tests.rs`; and the comparison
//! of today's results with them.
//!
//! Tolerances. Everything the physics determines agrees to 1e-12 relative, that is
//! `|a − b| ≤ 1e-12 max(|b|, scale)` with the quantity's natural scale (`f_d` for forces, 1 rad
//! for angles, the model's length scale `L` for lengths, `f_d L` for `V`) for the values that
//! are zero in exact arithmetic (`α`, the gradient, the residuals: round-off of the solver's
//! tolerances, whose relative difference means nothing): the contact forces, `V`, `α`, `φ0`,
//! `φ`, `φ2 − φ1`, `φ_ti`, `l`, the tip distance, the distance from the start, the reduced
//! gradient and the residuals, and the resting pose projected off the neutral directions,
//! `‖P⊥ W Δx‖ ≤ 1e-12 L` (measured: at most 3.8e-14 L, forces 1.2e-13 relative).
//!
//! The pose *along* the neutral family is not determined by the physics (`V` is constant on
//! it) but by the recentre steps towards the start, which project the scaled displacement from
//! the start, of length `D`, onto the neutral subspace of the difference Hessian. That Hessian
//! carries round-off: the chart gradient's (the two implementations' gradients at rest differ
//! by up to 5e-15 N) over the difference step times the stiffness (`1e-4 L σ` ≈ 4e-6 N), about
//! 1e-9 relative, which tilts the neutral subspace by an angle `θ` of that order; the recentre
//! then converges to a point fixed only to `θ D` along the family, where its steps stagnate
//! (fig6: 35 steps of 1.4–8.1e-10 L, `D` = 11.4 L, until the step limit). So the pose along the
//! family is compared to `1e-9 D + 2 · RECENTRE_TOLERANCE_REL · L` (the second term: each run
//! stops within one step of the recentre's tolerance); measured: at most 9.3e-11 D. The smallest
//! stiffness is that Hessian's eigenvalue: 1e-8 relative (measured 1.1e-10).
use super::tests::{four_and_two_links, shaping};
use super::*;
use crate::geometry::{Ellipse, Shape};
use crate::initial::make_consistent;
use crate::scenario::{Scenario, presets};
use crate::testing::{between_tips, half_gap_m, trapezoid_between_tips};
use serde::Deserialize;

/// The fixture, read at build time.
const PINNED: &str = include_str!("../../tests/data/equilibrium_pinned.json");

/// How the fixture was written: by a capture test at commit `ffa2999`, the last with the
/// hand-written QR, Jacobi eigen and LU (it cannot be written again: the code it pins is gone).
const COMMAND: &str =
    "cargo test -p sim-core --release equilibrium::pinned::capture -- --ignored (at ffa2999)";

/// One case: the model, the controller and its consistent initial state.
struct Case {
    name: String,
    model: Model,
    controller: ShapingController,
    initial: State,
}

/// Every preset with an equilibrium prediction (the shaping ones), then the cases of
/// `tests.rs`: other shapes, a finger through its singularity, 4 + 2 links (the γs ramp of
/// `tests.rs` rests where `fig7_shaping_90` does).
fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    let from_built = |name: &str, built: crate::scenario::BuiltScenario| -> Option<Case> {
        let ControlLaw::Shaping(controller) = built.law else {
            return None;
        };
        let mut initial = built.initial;
        make_consistent(&built.model, &mut initial, built.options.max_initial_gap_m)
            .expect("consistent");
        Some(Case {
            name: name.to_owned(),
            model: built.model,
            controller,
            initial,
        })
    };
    for name in presets::names() {
        let built = presets::get(name).expect("preset").build().expect("build");
        out.extend(from_built(name, built));
    }
    let half_gap = half_gap_m();
    let shapes: [(&str, Shape, f64); 2] = [
        (
            "ellipse",
            Ellipse::new(half_gap, 0.012).expect("ellipse").into(),
            90.0,
        ),
        ("trapezoid", trapezoid_between_tips().into(), 120.0),
    ];
    for (name, shape, gamma) in shapes {
        let (model, mut initial) = between_tips(shape);
        make_consistent(&model, &mut initial, 0.01).expect("consistent");
        out.push(Case {
            name: name.to_owned(),
            model,
            controller: shaping(gamma),
            initial,
        });
    }
    let through = Scenario::from_json(include_str!(
        "../../tests/data/ellipse_finger1_through_q2_zero.json"
    ))
    .expect("fixture")
    .build()
    .expect("build");
    out.extend(from_built("ellipse_finger1_through_q2_zero", through));
    let (model, mut initial) =
        four_and_two_links(Ellipse::new(half_gap, 0.012).expect("ellipse").into());
    make_consistent(&model, &mut initial, 0.01).expect("consistent");
    out.push(Case {
        name: "four_and_two_links".to_owned(),
        model,
        controller: shaping(60.0),
        initial,
    });
    out
}

/// What is pinned of one prediction.
#[derive(Clone, Debug, Deserialize)]
struct Pinned {
    name: String,
    /// The resting configuration, every coordinate.
    x: Vec<f64>,
    /// `[f1 f2 λ1 λ2]` (N).
    multipliers_n: [f64; N_CONSTRAINTS],
    potential_j: f64,
    /// Invariants along the neutral family (observables at rest).
    phi0_rad: f64,
    alpha_rad: f64,
    phi_rad: f64,
    finger_angle_diff_rad: f64,
    contact_angle_rad: [f64; 2],
    interaction_length_m: f64,
    tip_distance_m: f64,
    contact_force_n: [f64; 2],
    /// `‖W (x − x_0)‖` (m).
    distance_from_initial_m: f64,
    min_stiffness_n_per_m: f64,
    neutral_directions: usize,
    /// Convergence at rest (round-off; compared against the solver's tolerances).
    gradient_norm_n: f64,
    constraint_residual_m: f64,
}

#[derive(Debug, Deserialize)]
struct Fixture {
    command: String,
    cases: Vec<Pinned>,
}

fn pin(case: &Case) -> Pinned {
    let p = predict_equilibrium(
        &case.model,
        &case.controller,
        &case.initial,
        &EquilibriumOptions::default(),
    )
    .unwrap_or_else(|e| panic!("{}: {e}", case.name));
    let o = p.observables(&case.model).expect("observables");
    Pinned {
        name: case.name.clone(),
        x: p.state.x[..case.model.n_dof()].to_vec(),
        multipliers_n: p.multipliers_n,
        potential_j: p.potential_j,
        phi0_rad: o.phi0_rad,
        alpha_rad: o.alpha_rad,
        phi_rad: o.phi_rad,
        finger_angle_diff_rad: o.finger_angle_diff_rad,
        contact_angle_rad: o.contact_angle_rad,
        interaction_length_m: o.interaction_length_m,
        tip_distance_m: o.tip_distance_m,
        contact_force_n: o.contact_force_n,
        distance_from_initial_m: p.distance_from_initial_m,
        min_stiffness_n_per_m: p.min_stiffness_n_per_m,
        neutral_directions: p.neutral_directions,
        gradient_norm_n: p.gradient_norm_n,
        constraint_residual_m: p.constraint_residual_m,
    }
}

/// `1e-12` relative, with the quantity's natural scale for values near zero.
const TOLERANCE_REL: f64 = 1e-12;
/// The pose along the neutral family, relative to the scaled distance from the start.
const NEUTRAL_TOLERANCE_REL: f64 = 1e-9;
/// The smallest stiffness (an eigenvalue of the difference Hessian), relative.
const STIFFNESS_TOLERANCE_REL: f64 = 1e-8;

fn close(name: &str, what: &str, got: f64, want: f64, scale: f64) {
    let bound = TOLERANCE_REL * want.abs().max(scale);
    assert!(
        (got - want).abs() <= bound,
        "{name}: {what} = {got:e}, pinned {want:e} (difference {:e}, bound {bound:e})",
        got - want
    );
}

/// Orthonormal basis (scaled coordinates) of the neutral modes at a prediction.
fn neutral_basis(model: &Model, p: &EquilibriumPrediction) -> Vec<[f64; MAX_DOF]> {
    let problem = Problem::new(
        model,
        &p.controller,
        &p.state,
        &EquilibriumOptions::default(),
    );
    let point = problem.evaluate(&p.state.x, [None; 2]).expect("evaluate");
    let frame = problem.frame(&point).expect("frame");
    let hessian = problem.hessian(&point, &frame, &mut 0).expect("hessian");
    let (sigma, v) = symmetric_eigen(&hessian, problem.m);
    let neutral = neutral_modes(&sigma, problem.m);
    (0..problem.m)
        .filter(|k| neutral[*k])
        .map(|k| {
            let mut t = [0.0; MAX_DOF];
            for (j, tj) in t.iter_mut().enumerate().take(problem.n) {
                *tj = (0..problem.m)
                    .map(|a| frame.q[j][N_CONSTRAINTS + a] * v[a][k])
                    .sum();
            }
            t
        })
        .collect()
}

#[test]
fn predictions_agree_with_the_hand_written_linear_algebra() {
    let fixture: Fixture = serde_json::from_str(PINNED).expect("fixture");
    assert_eq!(fixture.command, COMMAND);
    let cases = cases();
    let names = |v: Vec<&str>| v.join(", ");
    assert_eq!(
        names(cases.iter().map(|c| c.name.as_str()).collect()),
        names(fixture.cases.iter().map(|c| c.name.as_str()).collect())
    );
    for (case, want) in cases.iter().zip(&fixture.cases) {
        let name = case.name.as_str();
        let p = predict_equilibrium(
            &case.model,
            &case.controller,
            &case.initial,
            &EquilibriumOptions::default(),
        )
        .unwrap_or_else(|e| panic!("{name}: {e}"));
        let got = pin(case);
        let f_d = case.controller.f_d_n;
        let l = case.model.length_scale_m();
        assert_eq!(got.neutral_directions, want.neutral_directions, "{name}");
        for c in 0..N_CONSTRAINTS {
            let what = format!("multiplier {c} (N)");
            close(
                name,
                &what,
                got.multipliers_n[c],
                want.multipliers_n[c],
                f_d,
            );
        }
        for i in 0..2 {
            let (g, w) = (got.contact_force_n[i], want.contact_force_n[i]);
            close(name, &format!("f_c{} (N)", i + 1), g, w, f_d);
            let (g, w) = (got.contact_angle_rad[i], want.contact_angle_rad[i]);
            close(name, &format!("φ_t{} (rad)", i + 1), g, w, 1.0);
        }
        let pairs = [
            ("V (J)", got.potential_j, want.potential_j, f_d * l),
            ("φ0 (rad)", got.phi0_rad, want.phi0_rad, 1.0),
            ("α (rad)", got.alpha_rad, want.alpha_rad, 1.0),
            ("φ (rad)", got.phi_rad, want.phi_rad, 1.0),
            (
                "φ2 − φ1 (rad)",
                got.finger_angle_diff_rad,
                want.finger_angle_diff_rad,
                1.0,
            ),
            (
                "l (m)",
                got.interaction_length_m,
                want.interaction_length_m,
                l,
            ),
            (
                "tip distance (m)",
                got.tip_distance_m,
                want.tip_distance_m,
                l,
            ),
            (
                "distance from the start (m)",
                got.distance_from_initial_m,
                want.distance_from_initial_m,
                l,
            ),
            (
                "gradient (N)",
                got.gradient_norm_n,
                want.gradient_norm_n,
                f_d,
            ),
            (
                "residual (m)",
                got.constraint_residual_m,
                want.constraint_residual_m,
                l,
            ),
        ];
        for (what, g, w, scale) in pairs {
            close(name, what, g, w, scale);
        }
        let stiffness = (got.min_stiffness_n_per_m - want.min_stiffness_n_per_m).abs();
        assert!(
            stiffness <= STIFFNESS_TOLERANCE_REL * want.min_stiffness_n_per_m,
            "{name}: min stiffness {} vs {}",
            got.min_stiffness_n_per_m,
            want.min_stiffness_n_per_m
        );
        // The pose: scaled difference split along and off the neutral directions.
        let problem = Problem::new(
            &case.model,
            &p.controller,
            &p.state,
            &EquilibriumOptions::default(),
        );
        let n = problem.n;
        assert_eq!(want.x.len(), n, "{name}");
        let d: Vec<f64> = (0..n)
            .map(|j| problem.weight[j] * (got.x[j] - want.x[j]))
            .collect();
        let mut along = vec![0.0; n];
        for t in neutral_basis(&case.model, &p) {
            let c: f64 = (0..n).map(|j| t[j] * d[j]).sum();
            for j in 0..n {
                along[j] += c * t[j];
            }
        }
        let off: Vec<f64> = (0..n).map(|j| d[j] - along[j]).collect();
        assert!(
            norm(&off) <= TOLERANCE_REL * l,
            "{name}: pose off the neutral family differs by {:e} L",
            norm(&off) / l
        );
        let bound =
            NEUTRAL_TOLERANCE_REL * want.distance_from_initial_m + 2.0 * RECENTRE_TOLERANCE_REL * l;
        assert!(
            norm(&along) <= bound,
            "{name}: pose along the neutral family differs by {:e} m (bound {bound:e})",
            norm(&along)
        );
    }
}
