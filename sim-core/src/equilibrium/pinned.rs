//! The predictor's results pinned as its hand-written dense linear algebra (Householder QR,
//! cyclic Jacobi eigen-decomposition, 4 × 4 Gaussian elimination) computed them, before the move
//! to nalgebra: `sim-core/tests/data/equilibrium_pinned.json`, for every preset with an
//! equilibrium prediction and the other cases of `tests.rs`.

use super::tests::{four_and_two_links, shaping};
use super::*;
use crate::geometry::{Ellipse, Shape};
use crate::initial::make_consistent;
use crate::scenario::{Scenario, presets};
use crate::testing::{between_tips, half_gap_m, trapezoid_between_tips};
use serde::{Deserialize, Serialize};

const FIXTURE: &str = "tests/data/equilibrium_pinned.json";

/// How the fixture was written.
const COMMAND: &str = "cargo test -p sim-core --release equilibrium::pinned::capture -- --ignored";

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
#[derive(Clone, Debug, Serialize, Deserialize)]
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
    /// The path (not compared).
    iterations: usize,
    evaluations: usize,
    recentre_steps: usize,
}

#[derive(Debug, Serialize, Deserialize)]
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
        iterations: p.iterations,
        evaluations: p.evaluations,
        recentre_steps: p.recentre_steps,
    }
}

/// Writes the fixture from the current code. Only when the results change on purpose.
#[test]
#[ignore = "writes the fixture; run by hand (COMMAND)"]
#[expect(
    clippy::disallowed_methods,
    reason = "a test writing its fixture; the library itself does no I/O"
)]
fn capture() {
    let fixture = Fixture {
        command: COMMAND.to_owned(),
        cases: cases().iter().map(pin).collect(),
    };
    let text = serde_json::to_string_pretty(&fixture).expect("json") + "\n";
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(FIXTURE);
    std::fs::write(&path, text).expect("write the fixture");
}
