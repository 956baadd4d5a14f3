//! Scenario files: the JSON description of one run (hand, object, initial pose, controller, integrator, sampling), parsed with errors that name the field path, validated into a `Model`, `State`, `ControlLaw` and `RunOptions`; the paper's presets and parameter sweeps. Pure: parses text, does no I/O.
//!
//! A scenario file, in full (every field is documented on its Rust type below):
//!
//! ```json
//! {
//!   "name": "fig7_shaping_90",
//!   "description": "optional free text",
//!   "hand": {
//!     "fingers": [
//!       { "base_m": [0, 0],
//!         "links": [
//!           { "length_m": 0.04, "mass_kg": 0.045, "inertia_kg_m2": 6e-6 },
//!           { "length_m": 0.03, "mass_kg": 0.03, "inertia_kg_m2": 4e-6 },
//!           { "length_m": 0.02, "mass_kg": 0.015, "inertia_kg_m2": 2e-6 } ] },
//!       { "base_m": [0.02, 0], "links": ["… as above …"] }
//!     ],
//!     "tip_radius_m": 0.01
//!   },
//!   "object": { "mass_kg": 0.08, "inertia_kg_m2": 6e-8,
//!               "shape": { "type": "half_disk", "radius_m": 0.0197 } },
//!   "initial": {
//!     "fingers": [ { "q_deg": [146.5335, -60.5216, -70] }, { "q_deg": [41.67, 54, 70] } ],
//!     "object": { "x_m": 0.01754, "y_m": 0.055, "theta_deg": 0 }
//!   },
//!   "controller": { "law": "shaping", "kv": 0.006, "f_d_n": 4, "gamma_s_deg": 90 },
//!   "duration_secs": 5,
//!   "integrator": { "method": "dopri5", "rtol": 1e-8, "atol": 1e-10 },
//!   "sample_interval_secs": 0.001
//! }
//! ```
//!
//! - [`Scenario::from_json`] refuses bad syntax, wrong types, missing and unknown fields with
//!   [`ScenarioError::Json`], whose path names the field (`controller.kv`, `object.shape.radus_m`).
//! - [`Scenario::build`] checks every number and gives a [`BuiltScenario`]; a refused value is a
//!   [`ScenarioError::Invalid`] whose message starts with the full path
//!   (`object.shape.radius_m: must be > 0, got -0.01`).
//! - [`BuiltScenario::start`] makes the initial state consistent and returns the
//!   [`Simulation`](crate::simulation::Simulation); a pose far from contact is reported under
//!   the path `initial`, naming the finger.
//!
//! For objects not known in advance (`docs/unknown-objects.md`): `"shape": {"type":
//! "random_convex", …}` draws a smooth convex shape from a seed, `"mass_from_density_kg_per_m2"`
//! replaces `mass_kg` and `inertia_kg_m2` by those of a uniform plate, and
//! `"initial": {"placement": "auto", …}` solves the fingers' joint angles so that both tips
//! touch, however far the given pose is from contact.
//!
//! Degrees appear only here, in `_deg` fields; everything built is in radians.

mod build;
mod comparison;
mod editor_schema;
mod json;
pub mod presets;
#[cfg(feature = "schema")]
pub mod schema;
mod sweep;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_unknown_objects;

use std::collections::BTreeMap;

use serde::{Deserialize, Deserializer, Serialize};

use crate::health::{Action, EventKind};

pub use build::{
    BuiltScenario, MAX_ANGLE_DEG, MAX_DURATION_SECS, MAX_GAIN, MAX_INERTIA_KG_M2, MAX_LENGTH_M,
    MAX_MASS_KG, MAX_POINTS, MAX_RK4_STEPS, MAX_SAMPLES, MAX_SPEED, MIN_RTOL,
};
pub use comparison::{COMPARED_LAWS, COMPARED_PATH, ComparisonConfig, DEFAULT_GAMMA_S_DEG};
pub use editor_schema::EditorSchema;
pub use sweep::{MAX_RUNS, PRESET_PATH, Sweep, SweepMode, SweepParameter, SweepPlan, SweepRun};

/// Why a scenario (or a sweep) was refused. Every variant carries the path of the offending
/// field, e.g. `hand.fingers[0].links[2].length_m`; [`ScenarioError::field`] returns it.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The text is not JSON, or does not have the scenario's structure: a syntax error, a wrong
    /// type, a missing or an unknown field. `path` is `.` for the document itself.
    #[error("{path}: {message}")]
    Json {
        /// Path of the field, e.g. `controller.kv`.
        path: String,
        /// What is wrong, as the parser says it (with the line and column when known).
        message: String,
    },
    /// A value is out of range, or fields contradict each other.
    #[error("{path}: {reason}")]
    Invalid {
        /// Path of the field, e.g. `object.shape.radius_m`.
        path: String,
        /// What the value must satisfy and what was given, e.g. `must be > 0, got -0.01`.
        reason: String,
    },
    /// The initial pose could not be made consistent (e.g. a fingertip far from the object).
    #[error("{path}: {reason}")]
    InitialState {
        /// Always `initial`.
        path: String,
        /// The reason, naming the finger (part of this error's message, not a separate cause,
        /// so that it is reported once).
        reason: crate::initial::InitialStateError,
    },
}

impl ScenarioError {
    /// The same error with its path under `root`, for a scenario nested in a larger document
    /// (e.g. `object.mass_kg` under `scenario` is `scenario.object.mass_kg`).
    #[must_use]
    pub fn under(self, root: &str) -> Self {
        match self {
            Self::Json { path, message } => Self::Json {
                path: json::join_path(root, &path),
                message,
            },
            Self::Invalid { path, reason } => Self::Invalid {
                path: json::join_path(root, &path),
                reason,
            },
            Self::InitialState { path, reason } => Self::InitialState {
                path: json::join_path(root, &path),
                reason,
            },
        }
    }

    /// The path of the offending field (`.` for the whole document).
    pub fn field(&self) -> &str {
        match self {
            Self::Json { path, .. }
            | Self::Invalid { path, .. }
            | Self::InitialState { path, .. } => path,
        }
    }

    /// An [`ScenarioError::Invalid`] at `path`.
    pub(crate) fn invalid(path: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid {
            path: path.into(),
            reason: reason.into(),
        }
    }
}

/// One simulation run, as written in a scenario file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The file's JSON Schema, for editors (a URL or path, e.g.
    /// `/api/v1/schema/scenario.json`; any string). Optional; ignored: never written back.
    #[serde(rename = "$schema", default, skip_serializing)]
    pub schema: EditorSchema,
    /// A short name (not empty), e.g. `fig7_shaping_90`.
    pub name: String,
    /// Free text. Optional.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The two fingers and their fingertip radius.
    pub hand: HandConfig,
    /// The grasped object.
    pub object: ObjectConfig,
    /// The initial pose (and optionally velocities) of fingers and object.
    pub initial: InitialConfig,
    /// The control law and its gains.
    pub controller: ControllerConfig,
    /// Simulated time (s), > 0, at most [`MAX_DURATION_SECS`].
    pub duration_secs: f64,
    /// The integrator.
    pub integrator: IntegratorConfig,
    /// Spacing of the output samples (s), > 0; `duration_secs / sample_interval_secs` may give
    /// at most [`MAX_SAMPLES`] samples.
    pub sample_interval_secs: f64,
    /// Friction coefficient μ of the slip monitor, > 0. Optional: without it the run never
    /// stops for slip.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction_coefficient: Option<f64>,
    /// Largest initial gap `|d_i − r|` (m) that is projected away, >= 0. Optional, default
    /// 2.5e-3 m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_initial_gap_m: Option<f64>,
    /// Natural frequency ω of the constraint drift control (rad/s), >= 0 (0 disables).
    /// Optional, default 20 rad/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stabilization_omega_rad_per_s: Option<f64>,
    /// What a health event does, per kind: `"stop"` or `"record"`, e.g.
    /// `{"finger_singular": "stop", "slipping": "record"}`. Kinds not named keep their
    /// defaults: every kind stops the run except `finger_singular`, which is recorded;
    /// `singular` and `diverged` always stop. Optional.
    #[serde(
        default,
        skip_serializing_if = "BTreeMap::is_empty",
        deserialize_with = "health_map"
    )]
    pub health: BTreeMap<EventKind, Action>,
}

/// The `health` map: keys are read as text (so that an action's error names its kind in the
/// field path, `health.slipping`), then as [`EventKind`]s.
fn health_map<'de, D: Deserializer<'de>>(d: D) -> Result<BTreeMap<EventKind, Action>, D::Error> {
    BTreeMap::<String, Action>::deserialize(d)?
        .into_iter()
        .map(|(key, action)| match EventKind::from_key(&key) {
            Some(kind) => Ok((kind, action)),
            None => Err(serde::de::Error::custom(format!(
                "unknown health event kind `{key}`, expected one of {}",
                EventKind::ALL.map(EventKind::key).join(", ")
            ))),
        })
        .collect()
}

/// The hand: two planar fingers with hemispherical tips.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct HandConfig {
    /// Exactly two fingers; index 0 is the paper's finger 1.
    pub fingers: [FingerConfig; 2],
    /// Radius `r` of both fingertips (m), > 0.
    pub tip_radius_m: f64,
}

/// One finger: a serial chain of revolute joints.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct FingerConfig {
    /// Position `[x, y]` of the first joint in the world frame (m).
    pub base_m: [f64; 2],
    /// The links from the base outward: 1 to [`MAX_LINKS`](crate::model::MAX_LINKS).
    pub links: Vec<LinkConfig>,
}

/// One rigid link.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct LinkConfig {
    /// Joint-to-joint length (m), > 0.
    pub length_m: f64,
    /// Mass (kg), > 0.
    pub mass_kg: f64,
    /// Moment of inertia about the link's centre of mass (kg·m²), > 0.
    pub inertia_kg_m2: f64,
    /// Distance of the centre of mass from the proximal joint (m), between 0 and `length_m`.
    /// Optional, default the midpoint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub com_from_joint_m: Option<f64>,
}

/// The rigid object; its frame is at its centre of mass. Give either `mass_kg` and
/// `inertia_kg_m2`, or `mass_from_density_kg_per_m2` alone.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct ObjectConfig {
    /// Mass `m_o` (kg), > 0, with `inertia_kg_m2`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<f64>,
    /// Moment of inertia `I_o` about the centre of mass (kg·m²), > 0, with `mass_kg`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia_kg_m2: Option<f64>,
    /// Areal density ρ (kg/m²), > 0, instead of `mass_kg` and `inertia_kg_m2`: the object is a
    /// uniform plate of the shape, `m_o = ρ A` and `I_o = ρ ∫|c − c̄|² dA` (area and polar
    /// moment from the boundary by Green's theorem), and the shape is moved so that its
    /// centroid is the frame origin (`initial.object` then places the centroid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_from_density_kg_per_m2: Option<f64>,
    /// The boundary in the object frame.
    pub shape: ShapeConfig,
}

/// The object's boundary, tagged by `"type"`. Coordinates are in the object frame (origin at
/// the centre of mass), lengths in metres.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ShapeConfig {
    /// `{"type": "circle", "radius_m": …}`.
    Circle(CircleConfig),
    /// `{"type": "ellipse", "semi_axis_x_m": …, "semi_axis_y_m": …}`.
    Ellipse(EllipseConfig),
    /// `{"type": "half_disk", "radius_m": …, "fillet_radius_m": …}`: flat face on the frame's
    /// y axis, arc bulging toward −x.
    HalfDisk(HalfDiskConfig),
    /// `{"type": "rounded_polygon", "vertices_m": [[x, y], …], "fillet_radii_m": …}`.
    RoundedPolygon(RoundedPolygonConfig),
    /// `{"type": "superellipse", "a_m": …, "b_m": …, "exponent": …}`.
    Superellipse(SuperellipseConfig),
    /// `{"type": "smooth_curve", "points_m": [[x, y], …]}`: a closed periodic cubic spline.
    SmoothCurve(SmoothCurveConfig),
    /// `{"type": "random_convex", "seed": …, "mean_radius_m": …, "roughness": …,
    /// "harmonics": …}`: a seeded random smooth strictly convex shape.
    RandomConvex(RandomConvexConfig),
}

/// A circle centred at the origin.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct CircleConfig {
    /// Radius (m), > 0.
    pub radius_m: f64,
}

/// An axis-aligned ellipse centred at the origin.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct EllipseConfig {
    /// Semi-axis along the frame's x (m), > 0.
    pub semi_axis_x_m: f64,
    /// Semi-axis along the frame's y (m), > 0.
    pub semi_axis_y_m: f64,
}

/// A half disk (the paper's object as we read it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct HalfDiskConfig {
    /// Radius of the arc (m), > 0.
    pub radius_m: f64,
    /// Radius of the fillets rounding the two corners (m), >= 0. Optional, default 0 (sharp).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fillet_radius_m: Option<f64>,
}

/// A strictly convex polygon with optionally rounded corners.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct RoundedPolygonConfig {
    /// The vertices `[x, y]` (m), counter-clockwise: 3 to [`MAX_POINTS`].
    pub vertices_m: Vec<[f64; 2]>,
    /// Fillet radius per vertex (m, >= 0), or one number for all. Optional, default 0 (sharp).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fillet_radii_m: Option<FilletRadii>,
}

/// `|x/a|^n + |y/b|^n = 1`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct SuperellipseConfig {
    /// Semi-axis along x (m), > 0.
    pub a_m: f64,
    /// Semi-axis along y (m), > 0.
    pub b_m: f64,
    /// Exponent `n`, at least 2 and below [`MAX_EXPONENT`](crate::geometry::MAX_EXPONENT).
    pub exponent: f64,
}

/// A closed, convex periodic cubic spline through points.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct SmoothCurveConfig {
    /// The points `[x, y]` (m), counter-clockwise, up to [`MAX_POINTS`].
    pub points_m: Vec<[f64; 2]>,
}

/// A random smooth convex shape: the polar radius
/// `r(θ) = R (1 + Σ_{k=2}^{K} a_k cos(kθ + φ_k))` with `a_k`, `φ_k` drawn from `seed` and
/// scaled so that `Σ (1 + k²)|a_k| = roughness`, which keeps the curvature positive for any
/// roughness below 1 (see [`RandomConvex`](crate::geometry::RandomConvex)). The frame origin
/// is the shape's centroid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct RandomConvexConfig {
    /// Seed of the coefficients (any unsigned 64-bit integer): the same seed gives the same
    /// shape on every target.
    pub seed: u64,
    /// Mean radius `R` (m), > 0: the mean of `r(θ)` over the polar angle.
    pub mean_radius_m: f64,
    /// Roughness, in `[0, 1)`: the fraction of the convexity bound used; 0 is the circle of
    /// radius `R`, values near 1 come close to a flat spot (curvature numerator down to
    /// `(1 − roughness)² R²`).
    pub roughness: f64,
    /// The highest harmonic `K`, 2 to [`MAX_HARMONICS`](crate::geometry::MAX_HARMONICS).
    /// Optional, default 6.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub harmonics: Option<u32>,
}

/// Fillet radii of a polygon: one number for every vertex, or one per vertex.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(untagged)]
pub enum FilletRadii {
    /// The same radius at every vertex (m).
    All(f64),
    /// One radius per vertex (m).
    Each(Vec<f64>),
}

/// A gain given once for both fingers, or as `[finger 1, finger 2]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(untagged)]
pub enum PerFinger {
    /// The same value for both fingers.
    Both(f64),
    /// `[finger 1, finger 2]`.
    Each([f64; 2]),
}

impl PerFinger {
    /// The value of each finger.
    pub fn values(&self) -> [f64; 2] {
        match *self {
            Self::Both(v) => [v, v],
            Self::Each(v) => v,
        }
    }
}

/// The initial configuration. Positions are projected onto contact (by moving the object
/// first) when `Simulation::new` starts, if the gaps are within `max_initial_gap_m`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct InitialConfig {
    /// Joint angles (and rates) of finger 1 and finger 2; with `"placement": "auto"` the
    /// angles are the solver's starting point.
    pub fingers: [FingerStart; 2],
    /// The object's pose (and velocity).
    pub object: ObjectStart,
    /// How the fingertips are brought onto the object. Optional, default `"project"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub placement: Option<Placement>,
}

/// How the initial pose is brought onto contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Placement {
    /// The given pose is projected onto contact, moving the object first, if both gaps are
    /// within `max_initial_gap_m` (the default).
    Project,
    /// The object stays at `initial.object`; each finger's joint angles are solved from the
    /// given ones (damped Newton, [`crate::placement`]) so that its tip touches the boundary,
    /// whatever the gap. For shapes drawn or drawn at random, whose size is not known when
    /// the angles are written.
    Auto,
}

/// A finger's initial joint angles: exactly one of `q_deg` and `q_rad`, one entry per link.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct FingerStart {
    /// Joint angles (deg), each relative to the previous link (the first to the world x axis).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q_deg: Option<Vec<f64>>,
    /// Joint angles (rad), as `q_deg`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q_rad: Option<Vec<f64>>,
    /// Joint rates (rad/s), one per link. Optional, default at rest.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub qdot_rad_per_s: Option<Vec<f64>>,
}

/// The object's initial pose: position, and exactly one of `theta_deg` and `theta_rad`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct ObjectStart {
    /// `x_o` (m).
    pub x_m: f64,
    /// `y_o` (m).
    pub y_m: f64,
    /// `θ_o` (deg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta_deg: Option<f64>,
    /// `θ_o` (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta_rad: Option<f64>,
    /// `ẋ_o` (m/s). Optional, default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_dot_m_per_s: Option<f64>,
    /// `ẏ_o` (m/s). Optional, default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y_dot_m_per_s: Option<f64>,
    /// `θ̇_o` (rad/s). Optional, default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta_dot_rad_per_s: Option<f64>,
}

/// The control law, tagged by `"law"`.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "law", rename_all = "snake_case")]
pub enum ControllerConfig {
    /// The paper's controller (eqs. 9–10): `{"law": "shaping", "kv", "f_d_n", "gamma_s_deg"}`.
    Shaping(ShapingConfig),
    /// The tactile controller of \[24\]: `{"law": "tactile", "kv", "f_d_n", "sensor"}`.
    Tactile(TactileConfig),
    /// The estimator controller of \[23\]: `{"law": "estimator", "kv", "f_d_n", "gain"}`.
    Estimator(EstimatorConfig),
}

/// The shaping controller. Give exactly one of `gamma_s_deg` (a constant) and `gamma_s` (a
/// schedule).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct ShapingConfig {
    /// Joint damping `k_vi` (N·m·s/rad), > 0: one number or `[k1, k2]`.
    pub kv: PerFinger,
    /// Desired grasping force `f_d` (N), > 0.
    pub f_d_n: f64,
    /// Constant finger shaping `γ_s` (deg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma_s_deg: Option<f64>,
    /// Time-varying finger shaping (Remark 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma_s: Option<GammaConfig>,
}

/// A γs schedule, tagged by `"type"`; angles in degrees, times in seconds.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum GammaConfig {
    /// `{"type": "constant", "value_deg"}`.
    Constant(ConstantGamma),
    /// `{"type": "step", "initial_deg", "final_deg", "at_secs"}`.
    Step(StepGamma),
    /// `{"type": "linear_ramp", "initial_deg", "final_deg", "start_secs", "duration_secs"}`.
    LinearRamp(RampGamma),
    /// `{"type": "smooth_ramp", …}` as `linear_ramp`, with a cosine profile (zero rate at both
    /// ends).
    SmoothRamp(RampGamma),
}

/// A constant γs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct ConstantGamma {
    /// γs (deg).
    pub value_deg: f64,
}

/// γs jumps at one time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct StepGamma {
    /// γs before the step (deg).
    pub initial_deg: f64,
    /// γs from the step on (deg).
    pub final_deg: f64,
    /// Time of the step (s), >= 0.
    pub at_secs: f64,
}

/// γs moves from one value to another over an interval.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct RampGamma {
    /// γs before the ramp (deg).
    pub initial_deg: f64,
    /// γs after the ramp (deg).
    pub final_deg: f64,
    /// Start of the ramp (s), >= 0.
    pub start_secs: f64,
    /// Length of the ramp (s), > 0.
    pub duration_secs: f64,
}

/// The tactile controller of \[24\].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct TactileConfig {
    /// Joint damping `k_vi` (N·m·s/rad), > 0: one number or `[k1, k2]`.
    pub kv: PerFinger,
    /// Desired grasping force `f_d` (N), > 0.
    pub f_d_n: f64,
    /// The tactile sensor's errors. Optional, default a perfect sensor.
    #[serde(default)]
    pub sensor: SensorConfig,
}

/// How the tactile sensor errs; every field is optional and defaults to a perfect sensor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct SensorConfig {
    /// Fixed error on each measured contact-frame angle `[finger 1, finger 2]` (deg), within
    /// ±180. Default `[0, 0]`.
    #[serde(default)]
    pub angle_error_deg: [f64; 2],
    /// Standard deviation of Gaussian noise on those angles (deg), 0 to 180. Default 0.
    #[serde(default)]
    pub noise_std_deg: f64,
    /// Rate at which a new noise value is drawn (Hz), > 0. Default 1000.
    #[serde(default = "default_noise_rate_hz")]
    pub noise_rate_hz: f64,
    /// Seed of the noise. Default 0.
    #[serde(default)]
    pub seed: u64,
}

fn default_noise_rate_hz() -> f64 {
    crate::control::TactileSensor::PERFECT.noise_rate_hz
}

impl Default for SensorConfig {
    /// A perfect sensor.
    fn default() -> Self {
        Self {
            angle_error_deg: [0.0; 2],
            noise_std_deg: 0.0,
            noise_rate_hz: default_noise_rate_hz(),
            seed: 0,
        }
    }
}

/// The estimator controller of \[23\].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct EstimatorConfig {
    /// Joint damping `k_vi` (N·m·s/rad), > 0: one number or `[k1, k2]`.
    pub kv: PerFinger,
    /// The force constant `f_d` (N), > 0.
    pub f_d_n: f64,
    /// Estimator gain `γ_i`, > 0: one number or `[γ1, γ2]`.
    pub gain: PerFinger,
}

/// The integrator, tagged by `"method"`.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum IntegratorConfig {
    /// Adaptive Dormand–Prince 5(4): `{"method": "dopri5", "rtol", "atol", …}`.
    Dopri5(Dopri5Config),
    /// Fixed-step Runge–Kutta 4: `{"method": "rk4", "dt_secs"}`.
    Rk4(Rk4Config),
    /// DOPRI5 that switches to the Rosenbrock method RODAS4 while a fast damped mode, not
    /// accuracy, would hold DOPRI5's step, and back: `{"method": "dopri5_rodas4", "rtol",
    /// "atol", …}`, the options of `dopri5`, applied to both methods.
    Dopri5Rodas4(Dopri5Config),
}

/// Options of DOPRI5.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Dopri5Config {
    /// Relative tolerance, at least [`MIN_RTOL`] and below 1.
    pub rtol: f64,
    /// Absolute tolerance, > 0 and at most 1.
    pub atol: f64,
    /// First step (s), > 0. Optional, default chosen automatically.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub h_init_secs: Option<f64>,
    /// Largest step (s), > 0. Optional, default no limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub h_max_secs: Option<f64>,
    /// Most step attempts in a run, >= 1. Optional, default 100000.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_steps: Option<u64>,
}

/// Options of RK4.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Rk4Config {
    /// Step (s), > 0; `duration_secs / dt_secs` may give at most [`MAX_RK4_STEPS`] steps.
    pub dt_secs: f64,
}

json::deserialize_tagged!(ShapeConfig, "type", "shape", {
    "circle" => Circle,
    "ellipse" => Ellipse,
    "half_disk" => HalfDisk,
    "rounded_polygon" => RoundedPolygon,
    "superellipse" => Superellipse,
    "smooth_curve" => SmoothCurve,
    "random_convex" => RandomConvex,
});

json::deserialize_tagged!(ControllerConfig, "law", "control law", {
    "shaping" => Shaping,
    "tactile" => Tactile,
    "estimator" => Estimator,
});

json::deserialize_tagged!(GammaConfig, "type", "γs schedule", {
    "constant" => Constant,
    "step" => Step,
    "linear_ramp" => LinearRamp,
    "smooth_ramp" => SmoothRamp,
});

json::deserialize_tagged!(IntegratorConfig, "method", "integrator", {
    "dopri5" => Dopri5,
    "dopri5_rodas4" => Dopri5Rodas4,
    "rk4" => Rk4,
});

impl<'de> Deserialize<'de> for PerFinger {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let each = |v: Vec<f64>| Self::Each([v[0], v[1]]);
        json::number_or_list::<_, 2, _>(d, "a number or [finger 1, finger 2]", Self::Both, each)
    }
}

impl<'de> Deserialize<'de> for FilletRadii {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let expecting = "a number or a list of numbers (one per vertex)";
        json::number_or_list::<_, 0, _>(d, expecting, Self::All, Self::Each)
    }
}

impl Scenario {
    /// Parses a scenario file.
    ///
    /// # Errors
    /// [`ScenarioError::Json`] naming the field path and the reason, for a syntax error, a wrong
    /// type, a missing or an unknown field. Values are not range-checked here: see
    /// [`Scenario::build`].
    pub fn from_json(text: &str) -> Result<Self, ScenarioError> {
        json::parse(text)
    }

    /// The scenario as pretty JSON (two-space indents, arrays of numbers on one line, whole
    /// numbers without a decimal point); [`Scenario::from_json`] reads it back exactly.
    pub fn to_json_pretty(&self) -> String {
        json::pretty(&json::to_value(self))
    }
}
