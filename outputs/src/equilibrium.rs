//! The predicted equilibrium of a scenario as the service's `POST /api/v1/equilibrium` and the
//! Python package's `grasplab.equilibrium` give it: the resting values under the run summary's
//! `final` keys, section III-A's statements under its `equilibrium` keys, and the solver's
//! figures (sim-core's `equilibrium`, no integration).

use serde::Serialize;
use sim_core::equilibrium::{EquilibriumError, EquilibriumOptions};
use sim_core::observe::SettleBands;
use sim_core::scenario::BuiltScenario;

use crate::summary::{Check, Final};

/// The equilibrium document. Key names are part of the public interface: add, never rename.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EquilibriumSummary {
    /// The predicted resting values (pose: the equilibrium nearest to the start).
    #[serde(rename = "final")]
    pub final_state: Final,
    /// Each statement of section III-A at the predicted state.
    pub equilibrium: Vec<Check>,
    /// How the prediction was found.
    pub solver: SolverInfo,
}

/// How the prediction was found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SolverInfo {
    /// Trust-region iterations.
    pub iterations: usize,
    /// Potential evaluations.
    pub evaluations: usize,
    /// Norm of the reduced gradient at the end (N).
    pub gradient_norm_n: f64,
    /// Largest constraint residual at the end (m).
    pub constraint_residual_m: f64,
    /// Directions along which the potential is flat (the grasp moving rigidly).
    pub neutral_directions: usize,
    /// Distance of the predicted state from the initial one (m).
    pub distance_from_initial_m: f64,
    /// What the pose given means.
    pub note: &'static str,
}

/// What [`SolverInfo::note`] says.
const NOTE: &str = "forces and angles are those of every equilibrium; the equilibria form a family along the neutral directions (the grasp moving rigidly), and the pose given is the member nearest to the start";

impl EquilibriumSummary {
    /// Predicts `built`'s equilibrium with the default options and bands.
    ///
    /// # Errors
    /// sim-core's: not the shaping controller ([`EquilibriumError::NotShaping`]), an
    /// inconsistent start, no convergence, ….
    pub fn predict(built: &BuiltScenario) -> Result<Self, EquilibriumError> {
        let prediction = built.predict_equilibrium(&EquilibriumOptions::default())?;
        let o = prediction.observables(&built.model)?;
        let report = prediction.report(&built.model, SettleBands::default())?;
        Ok(Self {
            final_state: Final::of(Some(&o)),
            equilibrium: Check::all_of(&report),
            solver: SolverInfo {
                iterations: prediction.iterations,
                evaluations: prediction.evaluations,
                gradient_norm_n: prediction.gradient_norm_n,
                constraint_residual_m: prediction.constraint_residual_m,
                neutral_directions: prediction.neutral_directions,
                distance_from_initial_m: prediction.distance_from_initial_m,
                note: NOTE,
            },
        })
    }
}
