//! Validation of a parsed scenario into the pieces of a run: every number is checked (finite, in range) and refused with its full path, degrees become radians, and the model, the initial state, the control law and the run options are built.

use std::sync::Arc;

use crate::control::ControlLaw;
use crate::equilibrium::{
    EquilibriumError, EquilibriumOptions, EquilibriumPrediction, predict_for_law,
};
use crate::geometry::ShapeError;
use crate::initial::make_consistent;
use crate::model::{Model, ModelError};
use crate::pipeline::State;
use crate::simulation::{RunOptions, SimError, Simulation};

use super::{PerFinger, Scenario, ScenarioError};

mod law;
mod mass;
mod model;
mod options;
mod state;

use law::build_law;
use model::build_model;
use options::build_options;
use state::build_state;

/// Largest length or coordinate accepted (m): keeps squares and sums of lengths far from
/// overflow.
pub const MAX_LENGTH_M: f64 = 1e3;
/// Largest mass accepted (kg).
pub const MAX_MASS_KG: f64 = 1e6;
/// Largest moment of inertia accepted (kg·m²).
pub const MAX_INERTIA_KG_M2: f64 = 1e6;
/// Largest angle magnitude accepted (deg): ten turns.
pub const MAX_ANGLE_DEG: f64 = 3600.0;
/// Largest initial speed accepted (m/s or rad/s): a faster state counts as diverged at once.
pub const MAX_SPEED: f64 = 1e3;
/// Largest gain accepted (`k_v`, `f_d`, the estimator gain, ω of the drift control, μ).
pub const MAX_GAIN: f64 = 1e6;
/// Most vertices of a polygon, or points of a spline.
pub const MAX_POINTS: usize = 10_000;
/// Longest simulated time accepted (s).
pub const MAX_DURATION_SECS: f64 = 1e6;
/// Most output samples of a run.
pub const MAX_SAMPLES: f64 = 1e7;
/// Most RK4 steps of a run.
pub const MAX_RK4_STEPS: f64 = 1e9;
/// Smallest DOPRI5 relative tolerance accepted (below it, round-off dominates the error).
pub const MIN_RTOL: f64 = 1e-14;
/// Largest noise rate of the tactile sensor (Hz).
const MAX_RATE_HZ: f64 = 1e9;

/// Everything a run needs, validated.
#[derive(Clone, Debug)]
pub struct BuiltScenario {
    /// The hand and the object.
    pub model: Model,
    /// The initial state (not yet projected onto contact; `Simulation::new` does that).
    pub initial: State,
    /// The control law.
    pub law: ControlLaw,
    /// How the run is carried out.
    pub options: RunOptions,
}

impl BuiltScenario {
    /// Starts the simulation: projects the initial state onto contact and prepares the
    /// integrator.
    ///
    /// # Errors
    /// [`ScenarioError::InitialState`] with the path `initial` when the pose cannot be made
    /// consistent (the message names the finger that is too far from contact).
    pub fn start(self) -> Result<Simulation, ScenarioError> {
        Simulation::new(
            Arc::new(self.model),
            Box::new(self.law),
            self.initial,
            self.options,
        )
        .map_err(sim_error)
    }

    /// Predicts the resting state of the run without integrating it (see
    /// [`crate::equilibrium`]): makes the initial state consistent as [`Self::start`] does,
    /// then minimises the shaping controller's potential on the contact manifold of its
    /// rolling anchors. A γs schedule counts with its final value.
    ///
    /// # Errors
    /// [`EquilibriumError::NotShaping`] when the law is not the shaping controller,
    /// [`EquilibriumError::InitialState`] when the pose cannot be made consistent, and the
    /// other [`EquilibriumError`]s of [`predict_equilibrium`](crate::equilibrium::predict_equilibrium).
    pub fn predict_equilibrium(
        &self,
        options: &EquilibriumOptions,
    ) -> Result<EquilibriumPrediction, EquilibriumError> {
        let mut initial = self.initial;
        if let ControlLaw::Shaping(_) = self.law {
            make_consistent(&self.model, &mut initial, self.options.max_initial_gap_m)?;
        }
        predict_for_law(&self.model, &self.law, &initial, options)
    }
}

/// A number for messages: plain for ordinary magnitudes, scientific otherwise.
fn show(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-4..1e6).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// The lower bound of a range.
#[derive(Clone, Copy)]
enum Low {
    /// `> v`.
    Above(f64),
    /// `>= v`.
    AtLeast(f64),
}

/// Checks that `v` is finite, above `low` and at most `high`.
fn check(path: &str, v: f64, low: Low, high: f64) -> Result<f64, ScenarioError> {
    let reason = if v.is_finite() {
        match low {
            Low::Above(lo) if v <= lo => format!("must be > {}", show(lo)),
            Low::AtLeast(lo) if v < lo => format!("must be >= {}", show(lo)),
            _ if v > high => format!("must be <= {}", show(high)),
            _ => return Ok(v),
        }
    } else {
        "must be finite".to_owned()
    };
    Err(ScenarioError::invalid(
        path,
        format!("{reason}, got {}", show(v)),
    ))
}

fn positive(path: &str, v: f64, high: f64) -> Result<f64, ScenarioError> {
    check(path, v, Low::Above(0.0), high)
}

fn non_negative(path: &str, v: f64, high: f64) -> Result<f64, ScenarioError> {
    check(path, v, Low::AtLeast(0.0), high)
}

/// Finite with `|v| <= bound`.
fn bounded(path: &str, v: f64, bound: f64) -> Result<f64, ScenarioError> {
    check(path, v, Low::AtLeast(-bound), bound)
}

fn per_finger(path: &str, v: PerFinger, high: f64) -> Result<[f64; 2], ScenarioError> {
    match v {
        PerFinger::Both(x) => positive(path, x, high).map(|x| [x, x]),
        PerFinger::Each([a, b]) => Ok([
            positive(&format!("{path}[0]"), a, high)?,
            positive(&format!("{path}[1]"), b, high)?,
        ]),
    }
}

/// Maps a shape constructor's error onto the scenario path (`object.shape.…`), renaming the
/// constructor's field names to the file's.
fn shape_error(e: ShapeError, single_fillet: bool) -> ScenarioError {
    let text = e.to_string();
    let (field, reason) = text.split_once(": ").unwrap_or(("", text.as_str()));
    let ident_end = field.find('[').unwrap_or(field.len());
    let (ident, index) = field.split_at(ident_end);
    let ident = match ident {
        "vertices" => "vertices_m",
        "points" => "points_m",
        other => other,
    };
    let index = if single_fillet && ident == "fillet_radii_m" {
        ""
    } else {
        index
    };
    ScenarioError::invalid(format!("object.shape.{ident}{index}"), reason)
}

/// Maps a model error onto the scenario path.
fn model_error(e: ModelError) -> ScenarioError {
    match e {
        ModelError::Shape(s) => shape_error(s, false),
        other => {
            let text = other.to_string();
            let (field, reason) = text.split_once(": ").unwrap_or(("", text.as_str()));
            let path = if field.starts_with("fingers") || field == "tip_radius_m" {
                format!("hand.{field}")
            } else if field.starts_with("stabilization") {
                "stabilization_omega_rad_per_s".to_owned()
            } else {
                field.to_owned()
            };
            ScenarioError::invalid(path, reason)
        }
    }
}

/// Maps a simulation error onto the scenario path.
#[expect(
    clippy::needless_pass_by_value,
    reason = "used as `map_err(sim_error)`, which passes the error by value"
)]
fn sim_error(e: SimError) -> ScenarioError {
    match e {
        SimError::InitialState(reason) => ScenarioError::InitialState {
            path: "initial".into(),
            reason,
        },
        SimError::Option {
            field,
            reason,
            value,
        } => ScenarioError::invalid(field, format!("{reason}, got {}", show(value))),
        SimError::Integrator(o) => ScenarioError::invalid(
            format!("integrator.{}", o.field),
            format!("{}, got {}", o.requirement, show(o.value)),
        ),
    }
}

impl Scenario {
    /// Validates every value and builds the pieces of the run.
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] whose path names the first offending field, e.g.
    /// `object.shape.radius_m: must be > 0, got -0.01` or
    /// `initial.fingers[0].q_deg: finger 1 has 3 links but 2 angles were given`.
    pub fn build(&self) -> Result<BuiltScenario, ScenarioError> {
        if self.name.trim().is_empty() {
            return Err(ScenarioError::invalid("name", "must not be empty"));
        }
        let model = build_model(self)?;
        let initial = build_state(self, &model)?;
        let law = build_law(&self.controller)?;
        let options = build_options(self)?;
        Ok(BuiltScenario {
            model,
            initial,
            law,
            options,
        })
    }
}
