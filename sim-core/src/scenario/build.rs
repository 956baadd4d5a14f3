//! Validation of a parsed scenario into the pieces of a run: every number is checked (finite, in range) and refused with its full path, degrees become radians, and the model, the initial state, the control law and the run options are built.

use std::collections::BTreeMap;
use std::sync::Arc;

use crate::control::{
    ControlLaw, EstimatorController, GammaSchedule, ShapingController, TactileController,
    TactileSensor,
};
use crate::equilibrium::{
    EquilibriumError, EquilibriumOptions, EquilibriumPrediction, predict_for_law,
};
use crate::geometry::{
    Circle, Ellipse, HalfDisk, MAX_EXPONENT, RoundedPolygon, Shape, ShapeError, SmoothCurve,
    Superellipse,
};
use crate::health::{Action, EventKind, HealthPolicy};
use crate::initial::make_consistent;
use crate::integrate::Dopri5Options;
use crate::math::{Vec2, deg_to_rad};
use crate::model::{
    FingerSpec, LinkSpec, MAX_DOF, MAX_LINKS, Model, ModelError, ModelSpec, ObjectSpec,
    Stabilization,
};
use crate::pipeline::State;
use crate::simulation::{IntegratorSpec, RunOptions, SimError, Simulation};

use super::{
    ControllerConfig, FilletRadii, FingerStart, GammaConfig, IntegratorConfig, PerFinger, Scenario,
    ScenarioError, ShapeConfig,
};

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

fn points(path: &str, pts: &[[f64; 2]], what: &str) -> Result<Vec<Vec2>, ScenarioError> {
    if pts.len() > MAX_POINTS {
        return Err(ScenarioError::invalid(
            path,
            format!(
                "at most {MAX_POINTS} {what} are accepted (the shape is built and searched \
                 point by point), got {}",
                pts.len()
            ),
        ));
    }
    pts.iter()
        .enumerate()
        .map(|(k, p)| {
            Ok(Vec2::new(
                bounded(&format!("{path}[{k}][0]"), p[0], MAX_LENGTH_M)?,
                bounded(&format!("{path}[{k}][1]"), p[1], MAX_LENGTH_M)?,
            ))
        })
        .collect()
}

fn build_shape(shape: &ShapeConfig) -> Result<Shape, ScenarioError> {
    const P: &str = "object.shape";
    let s = |e| shape_error(e, false);
    Ok(match shape {
        ShapeConfig::Circle(c) => Circle::new(positive(
            &format!("{P}.radius_m"),
            c.radius_m,
            MAX_LENGTH_M,
        )?)
        .map_err(s)?
        .into(),
        ShapeConfig::Ellipse(e) => Ellipse::new(
            positive(&format!("{P}.semi_axis_x_m"), e.semi_axis_x_m, MAX_LENGTH_M)?,
            positive(&format!("{P}.semi_axis_y_m"), e.semi_axis_y_m, MAX_LENGTH_M)?,
        )
        .map_err(s)?
        .into(),
        ShapeConfig::HalfDisk(h) => {
            let radius = positive(&format!("{P}.radius_m"), h.radius_m, MAX_LENGTH_M)?;
            let fillet = match h.fillet_radius_m {
                None => 0.0,
                Some(f) => non_negative(&format!("{P}.fillet_radius_m"), f, MAX_LENGTH_M)?,
            };
            HalfDisk::new(radius, fillet).map_err(s)?.into()
        }
        ShapeConfig::RoundedPolygon(p) => {
            let path = format!("{P}.vertices_m");
            let vertices = points(&path, &p.vertices_m, "vertices")?;
            let n = vertices.len();
            let fillet_path = format!("{P}.fillet_radii_m");
            let (radii, single) = match &p.fillet_radii_m {
                None => (vec![0.0; n], true),
                Some(FilletRadii::All(r)) => {
                    (vec![non_negative(&fillet_path, *r, MAX_LENGTH_M)?; n], true)
                }
                Some(FilletRadii::Each(list)) => {
                    if list.len() != n {
                        return Err(ScenarioError::invalid(
                            fillet_path,
                            format!(
                                "needs one radius per vertex ({n}) or one number, got {}",
                                list.len()
                            ),
                        ));
                    }
                    let radii = list
                        .iter()
                        .enumerate()
                        .map(|(k, r)| {
                            non_negative(&format!("{fillet_path}[{k}]"), *r, MAX_LENGTH_M)
                        })
                        .collect::<Result<Vec<_>, _>>()?;
                    (radii, false)
                }
            };
            RoundedPolygon::new(&vertices, &radii)
                .map_err(|e| shape_error(e, single))?
                .into()
        }
        ShapeConfig::Superellipse(e) => {
            let a = positive(&format!("{P}.a_m"), e.a_m, MAX_LENGTH_M)?;
            let b = positive(&format!("{P}.b_m"), e.b_m, MAX_LENGTH_M)?;
            let exponent = e.exponent;
            if !(exponent.is_finite() && (2.0..MAX_EXPONENT).contains(&exponent)) {
                return Err(ScenarioError::invalid(
                    format!("{P}.exponent"),
                    format!(
                        "must be finite, >= 2 and < {}, got {}",
                        show(MAX_EXPONENT),
                        show(exponent)
                    ),
                ));
            }
            Superellipse::new(a, b, exponent).map_err(s)?.into()
        }
        ShapeConfig::SmoothCurve(c) => {
            let pts = points(&format!("{P}.points_m"), &c.points_m, "points")?;
            SmoothCurve::new(&pts).map_err(s)?.into()
        }
    })
}

fn build_model(sc: &Scenario) -> Result<Model, ScenarioError> {
    let mut fingers = Vec::with_capacity(2);
    for (i, f) in sc.hand.fingers.iter().enumerate() {
        let path = format!("hand.fingers[{i}]");
        let n = f.links.len();
        if n == 0 || n > MAX_LINKS {
            return Err(ScenarioError::invalid(
                format!("{path}.links"),
                format!("a finger needs 1 to {MAX_LINKS} links, got {n}"),
            ));
        }
        let base = Vec2::new(
            bounded(&format!("{path}.base_m[0]"), f.base_m[0], MAX_LENGTH_M)?,
            bounded(&format!("{path}.base_m[1]"), f.base_m[1], MAX_LENGTH_M)?,
        );
        let mut links = Vec::with_capacity(n);
        for (j, l) in f.links.iter().enumerate() {
            let lp = |name: &str| format!("{path}.links[{j}].{name}");
            let length_m = positive(&lp("length_m"), l.length_m, MAX_LENGTH_M)?;
            let com_from_joint_m = match l.com_from_joint_m {
                None => None,
                Some(c) => Some(check(
                    &lp("com_from_joint_m"),
                    c,
                    Low::AtLeast(0.0),
                    length_m,
                )?),
            };
            links.push(LinkSpec {
                length_m,
                mass_kg: positive(&lp("mass_kg"), l.mass_kg, MAX_MASS_KG)?,
                inertia_kg_m2: positive(&lp("inertia_kg_m2"), l.inertia_kg_m2, MAX_INERTIA_KG_M2)?,
                com_from_joint_m,
            });
        }
        fingers.push(FingerSpec {
            base_m: base,
            links,
        });
    }
    let tip_radius_m = positive("hand.tip_radius_m", sc.hand.tip_radius_m, MAX_LENGTH_M)?;
    let mass_kg = positive("object.mass_kg", sc.object.mass_kg, MAX_MASS_KG)?;
    let inertia_kg_m2 = positive(
        "object.inertia_kg_m2",
        sc.object.inertia_kg_m2,
        MAX_INERTIA_KG_M2,
    )?;
    let shape = build_shape(&sc.object.shape)?;
    let stabilization = match sc.stabilization_omega_rad_per_s {
        None => Stabilization::default(),
        Some(w) => Stabilization {
            omega_rad_per_s: non_negative("stabilization_omega_rad_per_s", w, MAX_GAIN)?,
        },
    };
    let [f1, f2]: [FingerSpec; 2] = fingers
        .try_into()
        .map_err(|_| ScenarioError::invalid("hand.fingers", "needs exactly 2 fingers"))?;
    Model::new(ModelSpec {
        fingers: [f1, f2],
        tip_radius_m,
        object: ObjectSpec {
            mass_kg,
            inertia_kg_m2,
            shape,
        },
        stabilization,
    })
    .map_err(model_error)
}

/// Exactly one of two alternative fields.
fn one_of<'a, T>(
    path: &str,
    (a_name, a): (&str, Option<&'a T>),
    (b_name, b): (&str, Option<&'a T>),
    hint: &str,
) -> Result<(bool, &'a T), ScenarioError> {
    match (a, b) {
        (Some(a), None) => Ok((true, a)),
        (None, Some(b)) => Ok((false, b)),
        (Some(_), Some(_)) => Err(ScenarioError::invalid(
            format!("{path}.{b_name}"),
            format!("{a_name} is given too; give exactly one of {a_name} and {b_name}"),
        )),
        (None, None) => Err(ScenarioError::invalid(
            format!("{path}.{a_name}"),
            format!("missing: give {a_name} or {b_name} ({hint})"),
        )),
    }
}

fn finger_angles(
    i: usize,
    start: &FingerStart,
    n_links: usize,
) -> Result<(Vec<f64>, Vec<f64>), ScenarioError> {
    let path = format!("initial.fingers[{i}]");
    let (in_deg, q) = one_of(
        &path,
        ("q_deg", start.q_deg.as_ref()),
        ("q_rad", start.q_rad.as_ref()),
        "one joint angle per link",
    )?;
    let name = if in_deg { "q_deg" } else { "q_rad" };
    let count = |(one, many): (&str, &str), name: &str, got: usize| {
        let (noun, verb) = if got == 1 {
            (one, "was")
        } else {
            (many, "were")
        };
        ScenarioError::invalid(
            format!("{path}.{name}"),
            format!(
                "finger {} has {n_links} links but {got} {noun} {verb} given",
                i + 1
            ),
        )
    };
    if q.len() != n_links {
        return Err(count(("angle", "angles"), name, q.len()));
    }
    let bound = if in_deg {
        MAX_ANGLE_DEG
    } else {
        deg_to_rad(MAX_ANGLE_DEG)
    };
    let mut angles = Vec::with_capacity(n_links);
    for (k, v) in q.iter().enumerate() {
        let v = bounded(&format!("{path}.{name}[{k}]"), *v, bound)?;
        angles.push(if in_deg { deg_to_rad(v) } else { v });
    }
    let rates = match &start.qdot_rad_per_s {
        None => vec![0.0; n_links],
        Some(r) => {
            if r.len() != n_links {
                return Err(count(("rate", "rates"), "qdot_rad_per_s", r.len()));
            }
            r.iter()
                .enumerate()
                .map(|(k, v)| bounded(&format!("{path}.qdot_rad_per_s[{k}]"), *v, MAX_SPEED))
                .collect::<Result<_, _>>()?
        }
    };
    Ok((angles, rates))
}

fn build_state(sc: &Scenario, model: &Model) -> Result<State, ScenarioError> {
    let mut x = [0.0; MAX_DOF];
    let mut xdot = [0.0; MAX_DOF];
    for i in 0..2 {
        let n = model.fingers()[i].n_joints();
        let (q, qdot) = finger_angles(i, &sc.initial.fingers[i], n)?;
        let off = model.joint_offset(i);
        x[off..off + n].copy_from_slice(&q);
        xdot[off..off + n].copy_from_slice(&qdot);
    }
    let o = &sc.initial.object;
    let p = "initial.object";
    let (in_deg, theta) = one_of(
        p,
        ("theta_deg", o.theta_deg.as_ref()),
        ("theta_rad", o.theta_rad.as_ref()),
        "the object's orientation",
    )?;
    let theta = if in_deg {
        deg_to_rad(bounded(&format!("{p}.theta_deg"), *theta, MAX_ANGLE_DEG)?)
    } else {
        bounded(&format!("{p}.theta_rad"), *theta, deg_to_rad(MAX_ANGLE_DEG))?
    };
    let off = model.object_offset();
    x[off] = bounded(&format!("{p}.x_m"), o.x_m, MAX_LENGTH_M)?;
    x[off + 1] = bounded(&format!("{p}.y_m"), o.y_m, MAX_LENGTH_M)?;
    x[off + 2] = theta;
    let speeds = [
        ("x_dot_m_per_s", o.x_dot_m_per_s),
        ("y_dot_m_per_s", o.y_dot_m_per_s),
        ("theta_dot_rad_per_s", o.theta_dot_rad_per_s),
    ];
    for (k, (name, v)) in speeds.into_iter().enumerate() {
        if let Some(v) = v {
            xdot[off + k] = bounded(&format!("{p}.{name}"), v, MAX_SPEED)?;
        }
    }
    let mut state = State::at_rest(&x[..model.n_dof()]);
    state.xdot = xdot;
    Ok(state)
}

fn build_gamma(shaping: &super::ShapingConfig) -> Result<GammaSchedule, ScenarioError> {
    const P: &str = "controller";
    let angle = |name: &str, v: f64| bounded(&format!("{P}.gamma_s.{name}"), v, MAX_ANGLE_DEG);
    let time =
        |name: &str, v: f64| non_negative(&format!("{P}.gamma_s.{name}"), v, MAX_DURATION_SECS);
    match (shaping.gamma_s_deg, &shaping.gamma_s) {
        (Some(_), Some(_)) => Err(ScenarioError::invalid(
            format!("{P}.gamma_s"),
            "gamma_s_deg is given too; give exactly one of gamma_s_deg (a constant) and \
             gamma_s (a schedule)",
        )),
        (None, None) => Err(ScenarioError::invalid(
            format!("{P}.gamma_s_deg"),
            "missing: give gamma_s_deg (a constant, deg) or gamma_s (a schedule)",
        )),
        (Some(g), None) => Ok(GammaSchedule::Constant {
            value_rad: deg_to_rad(bounded(&format!("{P}.gamma_s_deg"), g, MAX_ANGLE_DEG)?),
        }),
        (None, Some(GammaConfig::Constant(c))) => Ok(GammaSchedule::Constant {
            value_rad: deg_to_rad(angle("value_deg", c.value_deg)?),
        }),
        (None, Some(GammaConfig::Step(s))) => Ok(GammaSchedule::Step {
            initial_rad: deg_to_rad(angle("initial_deg", s.initial_deg)?),
            final_rad: deg_to_rad(angle("final_deg", s.final_deg)?),
            at_secs: time("at_secs", s.at_secs)?,
        }),
        (None, Some(GammaConfig::LinearRamp(r) | GammaConfig::SmoothRamp(r))) => {
            let initial_rad = deg_to_rad(angle("initial_deg", r.initial_deg)?);
            let final_rad = deg_to_rad(angle("final_deg", r.final_deg)?);
            let start_secs = time("start_secs", r.start_secs)?;
            let duration_secs = positive(
                &format!("{P}.gamma_s.duration_secs"),
                r.duration_secs,
                MAX_DURATION_SECS,
            )?;
            Ok(
                if matches!(shaping.gamma_s, Some(GammaConfig::LinearRamp(_))) {
                    GammaSchedule::LinearRamp {
                        initial_rad,
                        final_rad,
                        start_secs,
                        duration_secs,
                    }
                } else {
                    GammaSchedule::SmoothRamp {
                        initial_rad,
                        final_rad,
                        start_secs,
                        duration_secs,
                    }
                },
            )
        }
    }
}

fn build_law(c: &ControllerConfig) -> Result<ControlLaw, ScenarioError> {
    let f_d = |v: f64| positive("controller.f_d_n", v, MAX_GAIN);
    Ok(match c {
        ControllerConfig::Shaping(s) => ControlLaw::Shaping(ShapingController {
            kv: per_finger("controller.kv", s.kv, MAX_GAIN)?,
            f_d_n: f_d(s.f_d_n)?,
            gamma_s: build_gamma(s)?,
        }),
        ControllerConfig::Tactile(t) => {
            let p = "controller.sensor";
            let e = &t.sensor;
            ControlLaw::Tactile(TactileController {
                kv: per_finger("controller.kv", t.kv, MAX_GAIN)?,
                f_d_n: f_d(t.f_d_n)?,
                sensor: TactileSensor {
                    angle_error_rad: [
                        deg_to_rad(bounded(
                            &format!("{p}.angle_error_deg[0]"),
                            e.angle_error_deg[0],
                            180.0,
                        )?),
                        deg_to_rad(bounded(
                            &format!("{p}.angle_error_deg[1]"),
                            e.angle_error_deg[1],
                            180.0,
                        )?),
                    ],
                    noise_std_rad: deg_to_rad(non_negative(
                        &format!("{p}.noise_std_deg"),
                        e.noise_std_deg,
                        180.0,
                    )?),
                    noise_rate_hz: positive(
                        &format!("{p}.noise_rate_hz"),
                        e.noise_rate_hz,
                        MAX_RATE_HZ,
                    )?,
                    seed: e.seed,
                },
            })
        }
        ControllerConfig::Estimator(s) => ControlLaw::Estimator(EstimatorController {
            kv: per_finger("controller.kv", s.kv, MAX_GAIN)?,
            f_d_n: f_d(s.f_d_n)?,
            gain: per_finger("controller.gain", s.gain, MAX_GAIN)?,
        }),
    })
}

fn build_options(sc: &Scenario) -> Result<RunOptions, ScenarioError> {
    let duration = positive("duration_secs", sc.duration_secs, MAX_DURATION_SECS)?;
    let interval = positive(
        "sample_interval_secs",
        sc.sample_interval_secs,
        MAX_DURATION_SECS,
    )?;
    let samples = duration / interval;
    if samples > MAX_SAMPLES {
        return Err(ScenarioError::invalid(
            "sample_interval_secs",
            format!(
                "duration_secs / sample_interval_secs gives {} samples, more than the {} \
                 allowed; use a larger interval, got {}",
                show(samples),
                show(MAX_SAMPLES),
                show(interval)
            ),
        ));
    }
    let integrator = match &sc.integrator {
        IntegratorConfig::Dopri5(d) => {
            let rtol = check("integrator.rtol", d.rtol, Low::AtLeast(MIN_RTOL), 1.0)?;
            if rtol >= 1.0 {
                return Err(ScenarioError::invalid(
                    "integrator.rtol",
                    format!("must be < 1, got {}", show(rtol)),
                ));
            }
            let defaults = Dopri5Options::default();
            IntegratorSpec::Dopri5(Dopri5Options {
                rtol,
                atol: positive("integrator.atol", d.atol, 1.0)?,
                h_init_secs: d
                    .h_init_secs
                    .map(|h| positive("integrator.h_init_secs", h, MAX_DURATION_SECS))
                    .transpose()?,
                h_max_secs: d
                    .h_max_secs
                    .map(|h| positive("integrator.h_max_secs", h, MAX_DURATION_SECS))
                    .transpose()?
                    .unwrap_or(defaults.h_max_secs),
                max_steps: match d.max_steps {
                    None => defaults.max_steps,
                    Some(0) => {
                        return Err(ScenarioError::invalid(
                            "integrator.max_steps",
                            "must be >= 1, got 0",
                        ));
                    }
                    Some(n) => n,
                },
            })
        }
        IntegratorConfig::Rk4(r) => {
            let dt = positive("integrator.dt_secs", r.dt_secs, MAX_DURATION_SECS)?;
            let steps = duration / dt;
            if steps > MAX_RK4_STEPS {
                return Err(ScenarioError::invalid(
                    "integrator.dt_secs",
                    format!(
                        "duration_secs / dt_secs gives {} steps, more than the {} allowed; \
                         use a larger step, got {}",
                        show(steps),
                        show(MAX_RK4_STEPS),
                        show(dt)
                    ),
                ));
            }
            IntegratorSpec::Rk4 { dt_secs: dt }
        }
    };
    let defaults = RunOptions::default();
    let options = RunOptions {
        duration_secs: duration,
        sample_interval_secs: interval,
        integrator,
        friction_coefficient: sc
            .friction_coefficient
            .map(|mu| positive("friction_coefficient", mu, MAX_GAIN))
            .transpose()?,
        max_initial_gap_m: match sc.max_initial_gap_m {
            None => defaults.max_initial_gap_m,
            Some(g) => non_negative("max_initial_gap_m", g, MAX_LENGTH_M)?,
        },
        health: build_health(&sc.health)?,
        ..defaults
    };
    options.validate().map_err(sim_error)?;
    Ok(options)
}

fn build_health(overrides: &BTreeMap<EventKind, Action>) -> Result<HealthPolicy, ScenarioError> {
    overrides
        .iter()
        .try_fold(HealthPolicy::default(), |policy, (&kind, &action)| {
            policy.with(kind, action).map_err(|_| {
                ScenarioError::invalid(
                    format!("health.{}", kind.key()),
                    "must be \"stop\": the run has no way to go on after it, got \"record\"",
                )
            })
        })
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
