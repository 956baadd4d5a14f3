//! The quantities the paper plots, per sample (force errors eqs. 14–17, force angles eqs. 1 and 21, α, φ0, φ, l, V and W of eqs. 30–31, …), and the equilibrium report that checks each statement of section III-A against the end of a run.

use crate::contact::ContactData;
use crate::control::{Controller, EquilibriumTheory, phi0_from_angles, tip_line};
use crate::math::{Vec2, wrap_angle};
use crate::model::{MAX_LINKS, Model};
use crate::simulation::SampleView;

/// Everything the paper plots, at one sample. Angles in rad, lengths in m, forces in N.
/// Quantities a law does not define (φ and ΔN without γs, V without a potential) are NaN.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observables {
    /// Time (s).
    pub t_secs: f64,
    /// Joint angles per finger (rad); the first `n_i` entries are used.
    pub q_rad: [[f64; MAX_LINKS]; 2],
    /// Joint rates per finger (rad/s).
    pub qdot_rad_per_s: [[f64; MAX_LINKS]; 2],
    /// Object pose `[x_o, y_o, θ_o]` (m, m, rad).
    pub object_pose: [f64; 3],
    /// Object velocity `[ẋ_o, ẏ_o, θ̇_o]` (m/s, m/s, rad/s).
    pub object_velocity: [f64; 3],
    /// Normal forces `f_i` (N), positive when pushing into the object.
    pub normal_force_n: [f64; 2],
    /// Tangential forces `λ_i` (N).
    pub tangential_force_n: [f64; 2],
    /// Contact force magnitudes `f_ci = √(f_i² + λ_i²)` (N).
    pub contact_force_n: [f64; 2],
    /// `Δf_i` (eq. 14, N).
    pub delta_f_n: [f64; 2],
    /// `Δλ_i` (eq. 15, N).
    pub delta_lambda_n: [f64; 2],
    /// `ΔN_i` (eq. 16, N); NaN for laws without γs.
    pub delta_n_n: [f64; 2],
    /// `S_N` (eq. 17, N·m).
    pub s_n_nm: f64,
    /// Force angles `atan(λ_i / f_i)` (eq. 21, rad).
    pub force_angle_rad: [f64; 2],
    /// Force angles from the geometry, `φ_f1 = α + φ0`, `φ_f2 = α − φ0` (eq. 1, rad).
    pub force_angle_geometric_rad: [f64; 2],
    /// `α`: orientation of the interaction line relative to the bisector frame {δ} (rad).
    pub alpha_rad: f64,
    /// `φ0`: half the angle between the tangents at the contacts (eq. 2, rad).
    pub phi0_rad: f64,
    /// `φ = φ2 − φ1 − γs` (eq. 10, rad); NaN for laws without γs.
    pub phi_rad: f64,
    /// `γs` (rad); NaN for laws without it.
    pub gamma_s_rad: f64,
    /// `φ2 − φ1`: the finger shaping (rad).
    pub finger_angle_diff_rad: f64,
    /// Contact angles `φ_ti` (rad).
    pub contact_angle_rad: [f64; 2],
    /// Interaction length `l = ‖p_c2 − p_c1‖` (m).
    pub interaction_length_m: f64,
    /// Fingertip distance `‖p_t2 − p_t1‖` (m).
    pub tip_distance_m: f64,
    /// Angle between the fingertip line `t1t2` and the interaction line `c1c2` (rad).
    pub line_angle_rad: f64,
    /// Fingertip centres (m).
    pub tip_m: [Vec2; 2],
    /// Contact points on the object (m).
    pub contact_point_m: [Vec2; 2],
    /// `V` (eq. 30, J); NaN for laws without a potential.
    pub lyapunov_v_j: f64,
    /// `W` (eq. 31, W), with Remark 1's `γ̇s` term while γs moves.
    pub dissipation_w: f64,
    /// `∫₀ᵗ W dt` (J).
    pub dissipated_j: f64,
    /// Kinetic energy `½ ẋᵀ M_s ẋ` (J).
    pub kinetic_energy_j: f64,
    /// `∫₀ᵗ uᵀq̇ dt`: work of the joint torques (J).
    pub actuator_work_j: f64,
    /// Friction needed, `|λ_i| / f_i`.
    pub friction_needed: [f64; 2],
    /// Largest position residual of the four constraints (m).
    pub max_position_residual_m: f64,
    /// Largest velocity residual `|Aᵀẋ|` (m/s).
    pub max_velocity_residual_m_per_s: f64,
}

/// `φ0`, `α` and the interaction line from the contact geometry (eqs. 1–2).
fn bisector_angles(
    fingers: &[crate::kinematics::FingerKinematics; 2],
    contact: &ContactData,
) -> (f64, f64, Vec2) {
    let phi_t = [contact.frames[0].phi_t_rad, contact.frames[1].phi_t_rad];
    let phi0 = phi0_from_angles(fingers, phi_t);
    let c1c2 = contact.frames[1].point_m - contact.frames[0].point_m;
    // {δ}'s x axis is n_c1 turned by φ0 (R_c1δ = R(φ0)); {L}'s x axis is c1c2.
    let alpha = wrap_angle(c1c2.angle() - contact.frames[0].normal.angle() - phi0);
    (phi0, alpha, c1c2)
}

impl Observables {
    /// The observables of a sample.
    pub fn from_view(view: &SampleView<'_>) -> Self {
        let model: &Model = view.model;
        let (state, data) = (view.state, view.data);
        let controller: &dyn Controller = view.controller;
        let fingers = &data.fingers;
        let contact = &data.contact;
        let lambda = data.dynamics.multipliers_n;
        let f_d = controller.desired_force_n();
        let (e, tip_distance_m) = tip_line(fingers);
        let (phi0, alpha, c1c2) = bisector_angles(fingers, contact);
        let gamma = controller.gamma_s_rad(state.t_secs).unwrap_or(f64::NAN);
        let finger_angle_diff = fingers[1].phi_rad - fingers[0].phi_rad;
        let phi = wrap_angle(finger_angle_diff - gamma);
        let sin_phi = libm::sin(phi);
        let mut out = Self {
            t_secs: state.t_secs,
            q_rad: [[0.0; MAX_LINKS]; 2],
            qdot_rad_per_s: [[0.0; MAX_LINKS]; 2],
            object_pose: [0.0; 3],
            object_velocity: [0.0; 3],
            normal_force_n: [lambda[0], lambda[1]],
            tangential_force_n: [lambda[2], lambda[3]],
            contact_force_n: [
                libm::hypot(lambda[0], lambda[2]),
                libm::hypot(lambda[1], lambda[3]),
            ],
            delta_f_n: [0.0; 2],
            delta_lambda_n: [0.0; 2],
            delta_n_n: [0.0; 2],
            s_n_nm: (contact.frames[0].object_to_contact_m.hat()
                - contact.frames[1].object_to_contact_m.hat())
            .dot(e)
                * f_d,
            force_angle_rad: [
                libm::atan2(lambda[2], lambda[0]),
                libm::atan2(lambda[3], lambda[1]),
            ],
            force_angle_geometric_rad: [alpha + phi0, alpha - phi0],
            alpha_rad: alpha,
            phi0_rad: phi0,
            phi_rad: phi,
            gamma_s_rad: gamma,
            finger_angle_diff_rad: wrap_angle(finger_angle_diff),
            contact_angle_rad: [contact.frames[0].phi_t_rad, contact.frames[1].phi_t_rad],
            interaction_length_m: c1c2.norm(),
            tip_distance_m,
            line_angle_rad: libm::asin((e.cross(c1c2) / c1c2.norm()).clamp(-1.0, 1.0)),
            tip_m: [fingers[0].tip_m(), fingers[1].tip_m()],
            contact_point_m: [contact.frames[0].point_m, contact.frames[1].point_m],
            lyapunov_v_j: view.lyapunov_v_j().unwrap_or(f64::NAN),
            dissipation_w: data.control.dissipation_w,
            dissipated_j: state.dissipated_j,
            kinetic_energy_j: view.kinetic_energy_j(),
            actuator_work_j: state.actuator_work_j,
            friction_needed: [(lambda[2] / lambda[0]).abs(), (lambda[3] / lambda[1]).abs()],
            max_position_residual_m: contact
                .position_residual_m
                .iter()
                .fold(0.0, |m, v| m.max(v.abs())),
            max_velocity_residual_m_per_s: contact
                .velocity_residual_m_per_s
                .iter()
                .fold(0.0, |m, v| m.max(v.abs())),
        };
        for i in 0..2 {
            let off = model.joint_offset(i);
            for k in 0..fingers[i].n {
                out.q_rad[i][k] = state.x[off + k];
                out.qdot_rad_per_s[i][k] = state.xdot[off + k];
            }
            // (−1)^{i+1}: finger 1 → +1, finger 2 → −1.
            let sign = if i == 0 { 1.0 } else { -1.0 };
            let (n, t) = (contact.frames[i].normal, contact.frames[i].tangent);
            out.delta_f_n[i] = lambda[i] - sign * f_d * n.dot(e);
            out.delta_lambda_n[i] = lambda[2 + i] - sign * f_d * t.dot(e);
            out.delta_n_n[i] = sign * f_d * t.dot(e) - sign * f_d * sin_phi;
        }
        let o = model.object_offset();
        out.object_pose.copy_from_slice(&state.x[o..o + 3]);
        out.object_velocity.copy_from_slice(&state.xdot[o..o + 3]);
        out
    }
}

/// The name of one column of [`Observables::columns`]: `{stem}{finger}_{index}_{unit}`, the
/// parts that are absent left out with their underscore (`t_s`, `q1_2_rad`, `f_c_1_n`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ColumnName {
    /// The quantity, e.g. `q`, `f_c`, `x_o`.
    pub stem: &'static str,
    /// The finger (1, 2) written right after the stem, for per-joint columns (`q1_…`).
    pub finger: Option<usize>,
    /// The joint (per-joint columns) or the finger (per-finger pairs), from 1.
    pub index: Option<usize>,
    /// The unit, e.g. `rad`, `n`, `m_per_s`.
    pub unit: &'static str,
}

impl core::fmt::Display for ColumnName {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.stem)?;
        if let Some(finger) = self.finger {
            write!(f, "{finger}")?;
        }
        if let Some(index) = self.index {
            write!(f, "_{index}")?;
        }
        write!(f, "_{}", self.unit)
    }
}

/// The names of [`Observables::columns`] for a hand with `n_joints` joints per finger, in
/// order (those of the server's samples CSV): `t_s`, the joint angles `q{i}_{k}_rad`, the
/// joint rates `qdot{i}_{k}_rad_per_s`, the object pose and velocity, then the forces, the
/// force errors, the angles, lengths, energies and residuals of [`Observables`].
pub fn column_names(n_joints: [usize; 2]) -> Vec<String> {
    let mut names = Vec::new();
    Observables::visit_columns(None, n_joints, &mut |name, _| names.push(name.to_string()));
    names
}

impl Observables {
    /// Appends this sample's values in the order of [`column_names`] for a hand with
    /// `n_joints` joints per finger (at most [`MAX_LINKS`] each). Allocates only to grow `out`.
    pub fn columns(&self, n_joints: [usize; 2], out: &mut Vec<f64>) {
        let mut copy = *self;
        Self::visit_columns(Some(&mut copy), n_joints, &mut |_, v| {
            out.push(v.map_or(f64::NAN, |v| *v));
        });
    }

    /// The sample back from a row of [`Observables::columns`] (e.g. a row of the samples CSV
    /// or of a live frame); the quantities that have no column (`tip_m`, `contact_point_m`)
    /// are NaN. `None` when the row's length is not that of [`column_names`]`(n_joints)`.
    pub fn from_columns(n_joints: [usize; 2], row: &[f64]) -> Option<Self> {
        let nan2 = [f64::NAN; 2];
        let nan_point = Vec2::new(f64::NAN, f64::NAN);
        let mut o = Self {
            t_secs: f64::NAN,
            q_rad: [[f64::NAN; MAX_LINKS]; 2],
            qdot_rad_per_s: [[f64::NAN; MAX_LINKS]; 2],
            object_pose: [f64::NAN; 3],
            object_velocity: [f64::NAN; 3],
            normal_force_n: nan2,
            tangential_force_n: nan2,
            contact_force_n: nan2,
            delta_f_n: nan2,
            delta_lambda_n: nan2,
            delta_n_n: nan2,
            s_n_nm: f64::NAN,
            force_angle_rad: nan2,
            force_angle_geometric_rad: nan2,
            alpha_rad: f64::NAN,
            phi0_rad: f64::NAN,
            phi_rad: f64::NAN,
            gamma_s_rad: f64::NAN,
            finger_angle_diff_rad: f64::NAN,
            contact_angle_rad: nan2,
            interaction_length_m: f64::NAN,
            tip_distance_m: f64::NAN,
            line_angle_rad: f64::NAN,
            tip_m: [nan_point; 2],
            contact_point_m: [nan_point; 2],
            lyapunov_v_j: f64::NAN,
            dissipation_w: f64::NAN,
            dissipated_j: f64::NAN,
            kinetic_energy_j: f64::NAN,
            actuator_work_j: f64::NAN,
            friction_needed: nan2,
            max_position_residual_m: f64::NAN,
            max_velocity_residual_m_per_s: f64::NAN,
        };
        let mut values = row.iter();
        let mut complete = true;
        Self::visit_columns(
            Some(&mut o),
            n_joints,
            &mut |_, place| match (values.next(), place) {
                (Some(v), Some(place)) => *place = *v,
                _ => complete = false,
            },
        );
        (complete && values.next().is_none()).then_some(o)
    }

    /// The column table, the one list of the columns: calls `f` with each column's name and
    /// its place in `o` (none without a sample), to read or to write.
    fn visit_columns(
        o: Option<&mut Self>,
        n_joints: [usize; 2],
        f: &mut dyn FnMut(ColumnName, Option<&mut f64>),
    ) {
        let mut c = ColumnVisitor { o, f };
        c.single("t", "s", |o| &mut o.t_secs);
        for (i, &n) in n_joints.iter().enumerate() {
            for k in 0..n.min(MAX_LINKS) {
                c.emit("q", Some(i + 1), Some(k + 1), "rad", &|o| {
                    &mut o.q_rad[i][k]
                });
            }
        }
        for (i, &n) in n_joints.iter().enumerate() {
            for k in 0..n.min(MAX_LINKS) {
                c.emit("qdot", Some(i + 1), Some(k + 1), "rad_per_s", &|o| {
                    &mut o.qdot_rad_per_s[i][k]
                });
            }
        }
        c.single("x_o", "m", |o| &mut o.object_pose[0]);
        c.single("y_o", "m", |o| &mut o.object_pose[1]);
        c.single("theta_o", "rad", |o| &mut o.object_pose[2]);
        c.single("xdot_o", "m_per_s", |o| &mut o.object_velocity[0]);
        c.single("ydot_o", "m_per_s", |o| &mut o.object_velocity[1]);
        c.single("thetadot_o", "rad_per_s", |o| &mut o.object_velocity[2]);
        c.pair("f", "n", |o| &mut o.normal_force_n);
        c.pair("lambda", "n", |o| &mut o.tangential_force_n);
        c.pair("f_c", "n", |o| &mut o.contact_force_n);
        c.pair("delta_f", "n", |o| &mut o.delta_f_n);
        c.pair("delta_lambda", "n", |o| &mut o.delta_lambda_n);
        c.pair("delta_n", "n", |o| &mut o.delta_n_n);
        c.single("s_n", "nm", |o| &mut o.s_n_nm);
        c.pair("phi_f", "rad", |o| &mut o.force_angle_rad);
        c.pair("phi_f_geometric", "rad", |o| {
            &mut o.force_angle_geometric_rad
        });
        c.single("alpha", "rad", |o| &mut o.alpha_rad);
        c.single("phi0", "rad", |o| &mut o.phi0_rad);
        c.single("phi", "rad", |o| &mut o.phi_rad);
        c.single("gamma_s", "rad", |o| &mut o.gamma_s_rad);
        c.single("phi2_minus_phi1", "rad", |o| &mut o.finger_angle_diff_rad);
        c.pair("phi_t", "rad", |o| &mut o.contact_angle_rad);
        c.single("interaction_length", "m", |o| &mut o.interaction_length_m);
        c.single("tip_distance", "m", |o| &mut o.tip_distance_m);
        c.single("line_angle", "rad", |o| &mut o.line_angle_rad);
        c.single("v", "j", |o| &mut o.lyapunov_v_j);
        c.single("w", "w", |o| &mut o.dissipation_w);
        c.single("dissipated", "j", |o| &mut o.dissipated_j);
        c.single("kinetic_energy", "j", |o| &mut o.kinetic_energy_j);
        c.single("actuator_work", "j", |o| &mut o.actuator_work_j);
        c.pair("friction_needed", "1", |o| &mut o.friction_needed);
        c.single("max_position_residual", "m", |o| {
            &mut o.max_position_residual_m
        });
        c.single("max_velocity_residual", "m_per_s", |o| {
            &mut o.max_velocity_residual_m_per_s
        });
    }
}

/// Walks the column table of [`Observables::visit_columns`].
struct ColumnVisitor<'a, 'f> {
    o: Option<&'a mut Observables>,
    f: &'f mut dyn FnMut(ColumnName, Option<&mut f64>),
}

impl ColumnVisitor<'_, '_> {
    fn emit(
        &mut self,
        stem: &'static str,
        finger: Option<usize>,
        index: Option<usize>,
        unit: &'static str,
        place: &dyn Fn(&mut Observables) -> &mut f64,
    ) {
        let name = ColumnName {
            stem,
            finger,
            index,
            unit,
        };
        (self.f)(name, self.o.as_deref_mut().map(place));
    }

    fn single(
        &mut self,
        stem: &'static str,
        unit: &'static str,
        place: fn(&mut Observables) -> &mut f64,
    ) {
        self.emit(stem, None, None, unit, &place);
    }

    fn pair(
        &mut self,
        stem: &'static str,
        unit: &'static str,
        place: fn(&mut Observables) -> &mut [f64; 2],
    ) {
        for i in 0..2 {
            self.emit(stem, None, Some(i + 1), unit, &|o| &mut place(o)[i]);
        }
    }
}

/// One statement of the equilibrium manifold (section III-A) checked at the end of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct EquilibriumCheck {
    /// The statement, e.g. `f_c1 = f_d`.
    pub statement: String,
    /// Unit of the values (`N`, `rad`, `m`).
    pub unit: &'static str,
    /// The measured value at the end.
    pub measured: f64,
    /// What the theory predicts at the end.
    pub predicted: f64,
    /// `measured − predicted`.
    pub difference: f64,
    /// The band within which the difference counts as settled.
    pub tolerance: f64,
    /// The earliest time from which the difference stayed within the band to the end (s);
    /// `None` when it is outside the band at the end.
    pub settled_at_secs: Option<f64>,
}

impl EquilibriumCheck {
    /// Whether the statement holds at the end, within its band.
    pub fn holds(&self) -> bool {
        self.difference.abs() <= self.tolerance
    }
}

/// Bands within which a statement counts as settled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SettleBands {
    /// For forces (N). Default 1e-3.
    pub force_n: f64,
    /// For angles (rad). Default 1e-4 (0.0057°).
    pub angle_rad: f64,
    /// For lengths (m). Default 1e-6.
    pub length_m: f64,
}

impl Default for SettleBands {
    fn default() -> Self {
        Self {
            force_n: 1e-3,
            angle_rad: 1e-4,
            length_m: 1e-6,
        }
    }
}

/// The equilibrium report: each statement of section III-A that applies to the law.
#[derive(Clone, Debug, PartialEq)]
pub struct EquilibriumReport {
    /// The checks, in the paper's order.
    pub checks: Vec<EquilibriumCheck>,
}

impl EquilibriumReport {
    /// Checks the statements of `theory` over a run's samples (the last sample is the end).
    pub fn new(
        theory: EquilibriumTheory,
        tip_radius_m: f64,
        samples: &[Observables],
        bands: SettleBands,
    ) -> Self {
        type Quantity = fn(&Observables, f64, f64) -> (f64, f64);
        let mut specs: Vec<(String, &'static str, f64, Quantity)> = Vec::new();
        let (f_d, kind) = match theory {
            EquilibriumTheory::Shaping { f_d_n } => (f_d_n, 0),
            EquilibriumTheory::ForceAlongInteractionLine { f_d_n } => (f_d_n, 1),
            EquilibriumTheory::Estimator { f_d_n } => (f_d_n, 2),
        };
        let force: [Quantity; 2] = if kind == 2 {
            [
                |o, f_d, r| {
                    (
                        o.contact_force_n[0],
                        f_d / (2.0 * r)
                            * (o.interaction_length_m + 2.0 * r * libm::cos(o.phi0_rad)),
                    )
                },
                |o, f_d, r| {
                    (
                        o.contact_force_n[1],
                        f_d / (2.0 * r)
                            * (o.interaction_length_m + 2.0 * r * libm::cos(o.phi0_rad)),
                    )
                },
            ]
        } else {
            [
                |o, f_d, _| (o.contact_force_n[0], f_d),
                |o, f_d, _| (o.contact_force_n[1], f_d),
            ]
        };
        let force_statement = if kind == 2 {
            "f_c{} = f_d/(2r)(l + 2r cos φ0)"
        } else {
            "f_c{} = f_d"
        };
        for (i, q) in force.into_iter().enumerate() {
            specs.push((
                force_statement.replace("{}", &(i + 1).to_string()),
                "N",
                bands.force_n,
                q,
            ));
        }
        specs.push(("t1t2 ∥ c1c2".into(), "rad", bands.angle_rad, |o, _, _| {
            (o.line_angle_rad, 0.0)
        }));
        specs.push(("α = 0".into(), "rad", bands.angle_rad, |o, _, _| {
            (o.alpha_rad, 0.0)
        }));
        if kind == 0 {
            specs.push(("φ = φ0".into(), "rad", bands.angle_rad, |o, _, _| {
                (o.phi_rad, o.phi0_rad)
            }));
            specs.push((
                "φ2 − φ1 = φ0 + γs".into(),
                "rad",
                bands.angle_rad,
                |o, _, _| {
                    (
                        o.finger_angle_diff_rad,
                        wrap_angle(o.phi0_rad + o.gamma_s_rad),
                    )
                },
            ));
        }
        specs.push((
            "‖p_t2 − p_t1‖ = l + 2r cos φ0".into(),
            "m",
            bands.length_m,
            |o, _, r| {
                (
                    o.tip_distance_m,
                    o.interaction_length_m + 2.0 * r * libm::cos(o.phi0_rad),
                )
            },
        ));
        let r = tip_radius_m;
        let checks = specs
            .into_iter()
            .map(|(statement, unit, tolerance, quantity)| {
                let diff = |o: &Observables| {
                    let (m, p) = quantity(o, f_d, r);
                    if unit == "rad" {
                        wrap_angle(m - p)
                    } else {
                        m - p
                    }
                };
                let (measured, predicted) = samples
                    .last()
                    .map_or((f64::NAN, f64::NAN), |o| quantity(o, f_d, r));
                let difference = samples.last().map_or(f64::NAN, diff);
                // The last sample outside the band; settled from the next one on.
                let settled_at_secs = match samples.iter().rposition(|o| {
                    // Outside the band, NaN included.
                    !matches!(
                        diff(o).abs().partial_cmp(&tolerance),
                        Some(core::cmp::Ordering::Less | core::cmp::Ordering::Equal)
                    )
                }) {
                    None => samples.first().map(|o| o.t_secs),
                    Some(k) if k + 1 < samples.len() => Some(samples[k + 1].t_secs),
                    Some(_) => None,
                };
                EquilibriumCheck {
                    statement,
                    unit,
                    measured,
                    predicted,
                    difference,
                    tolerance,
                    settled_at_secs,
                }
            })
            .collect();
        Self { checks }
    }

    /// Whether every statement holds at the end.
    pub fn all_hold(&self) -> bool {
        self.checks.iter().all(EquilibriumCheck::holds)
    }
}

/// What a viewer draws at one sample, in the world frame (m): the fingers' joints (base to tip
/// centre), the tip circles, the object's contour, the contact points and the contact forces.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Time (s).
    pub t_secs: f64,
    /// Joint positions of each finger, base first, ending at the fingertip centre.
    pub finger_joints_m: [Vec<Vec2>; 2],
    /// Fingertip radius `r`.
    pub tip_radius_m: f64,
    /// The object's contour, counter-clockwise, closed by joining the last point to the first.
    pub contour_m: Vec<Vec2>,
    /// The object's centre of mass `p_o`.
    pub object_position_m: Vec2,
    /// Contact points `p_ci` on the object.
    pub contact_points_m: [Vec2; 2],
    /// Contact forces on the object, `n_ci f_i + t_ci λ_i` (N).
    pub contact_forces_n: [Vec2; 2],
    /// Inward normals `n_ci`.
    pub normals: [Vec2; 2],
}

impl Scene {
    /// The scene of a sample, with the contour sampled at `contour_points` boundary parameters.
    pub fn from_view(view: &SampleView<'_>, contour_points: usize) -> Self {
        use crate::geometry::ConvexShape;
        let model = view.model;
        let data = view.data;
        let o = model.object_offset();
        let p_o = Vec2::new(view.state.x[o], view.state.x[o + 1]);
        let theta = view.state.x[o + 2];
        let shape = model.shape();
        let period = shape.period();
        let n = contour_points.max(3);
        let contour_m = (0..n)
            .map(|k| {
                p_o + shape
                    .eval(period * k as f64 / n as f64)
                    .point
                    .rotated(theta)
            })
            .collect();
        let lambda = data.dynamics.multipliers_n;
        let frames = &data.contact.frames;
        Self {
            t_secs: view.state.t_secs,
            finger_joints_m: [0, 1]
                .map(|i| data.fingers[i].joints_m[..=data.fingers[i].n].to_vec()),
            tip_radius_m: model.tip_radius_m(),
            contour_m,
            object_position_m: p_o,
            contact_points_m: [frames[0].point_m, frames[1].point_m],
            contact_forces_n: [0, 1]
                .map(|i| frames[i].normal * lambda[i] + frames[i].tangent * lambda[2 + i]),
            normals: [frames[0].normal, frames[1].normal],
        }
    }
}

/// Numerical health of a run, from its samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunChecks {
    /// For laws with a potential (the shaping controller), the largest
    /// `|V(t) + ∫₀ᵗ W dt − V(0)| / V(0)` (eqs. 30–31); for the others the largest
    /// `|T(t) − T(0) − ∫₀ᵗ uᵀq̇ dt|` relative to the largest kinetic energy or work seen
    /// (the work–energy balance: constraint forces do no work).
    pub energy_balance_rel_err: f64,
    /// The largest position residual of the contact and rolling constraints (m).
    pub max_constraint_residual_m: f64,
}

impl RunChecks {
    /// The checks over a run's samples (NaN for an empty run).
    pub fn from_samples(samples: &[Observables]) -> Self {
        let Some(first) = samples.first() else {
            return Self {
                energy_balance_rel_err: f64::NAN,
                max_constraint_residual_m: f64::NAN,
            };
        };
        let max_constraint_residual_m = samples
            .iter()
            .fold(0.0_f64, |m, o| m.max(o.max_position_residual_m));
        let energy_balance_rel_err = if first.lyapunov_v_j.is_finite() {
            let v0 = first.lyapunov_v_j;
            samples.iter().fold(0.0_f64, |m, o| {
                m.max((o.lyapunov_v_j + o.dissipated_j - v0).abs() / v0)
            })
        } else {
            let scale = samples.iter().fold(f64::MIN_POSITIVE, |m, o| {
                m.max(o.kinetic_energy_j).max(o.actuator_work_j.abs())
            });
            samples.iter().fold(0.0_f64, |m, o| {
                m.max(
                    (o.kinetic_energy_j - first.kinetic_energy_j - o.actuator_work_j).abs() / scale,
                )
            })
        };
        Self {
            energy_balance_rel_err,
            max_constraint_residual_m,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{
        ControlLaw, EstimatorController, ShapingController, TactileController, TactileSensor,
    };
    use crate::health::Event;
    use crate::math::{deg_to_rad, rad_to_deg};
    use crate::paper;
    use crate::simulation::{RunOptions, Simulation, Status};
    use std::sync::Arc;

    fn run(law: ControlLaw, duration_secs: f64) -> (Status, Vec<Observables>) {
        let model = Arc::new(paper::model().expect("paper model"));
        let options = RunOptions {
            duration_secs,
            sample_interval_secs: 1e-2,
            ..RunOptions::default()
        };
        let mut sim =
            Simulation::new(model, Box::new(law), paper::table_ii_state(), options).expect("start");
        sim.run_to_end(Observables::from_view)
    }

    fn shaping(gamma_s_deg: f64) -> ControlLaw {
        ControlLaw::Shaping(ShapingController::constant(
            [paper::KV; 2],
            paper::F_D_N,
            deg_to_rad(gamma_s_deg),
        ))
    }

    #[test]
    fn the_columns_are_those_of_the_samples_csv_and_carry_the_values() {
        let names = column_names([3, 3]);
        // The server's samples CSV header for the paper's hand (server/src/csv.rs).
        let csv = "t_s,q1_1_rad,q1_2_rad,q1_3_rad,q2_1_rad,q2_2_rad,q2_3_rad,\
            qdot1_1_rad_per_s,qdot1_2_rad_per_s,qdot1_3_rad_per_s,qdot2_1_rad_per_s,\
            qdot2_2_rad_per_s,qdot2_3_rad_per_s,x_o_m,y_o_m,theta_o_rad,xdot_o_m_per_s,\
            ydot_o_m_per_s,thetadot_o_rad_per_s,f_1_n,f_2_n,lambda_1_n,lambda_2_n,f_c_1_n,\
            f_c_2_n,delta_f_1_n,delta_f_2_n,delta_lambda_1_n,delta_lambda_2_n,delta_n_1_n,\
            delta_n_2_n,s_n_nm,phi_f_1_rad,phi_f_2_rad,phi_f_geometric_1_rad,\
            phi_f_geometric_2_rad,alpha_rad,phi0_rad,phi_rad,gamma_s_rad,\
            phi2_minus_phi1_rad,phi_t_1_rad,phi_t_2_rad,interaction_length_m,\
            tip_distance_m,line_angle_rad,v_j,w_w,dissipated_j,kinetic_energy_j,\
            actuator_work_j,friction_needed_1_1,friction_needed_2_1,\
            max_position_residual_m,max_velocity_residual_m_per_s";
        assert_eq!(names.join(","), csv);
        let (_, samples) = run(shaping(90.0), 0.05);
        let o = samples.last().expect("samples");
        let mut values = Vec::new();
        o.columns([3, 3], &mut values);
        assert_eq!(values.len(), names.len());
        let at = |name: &str| values[names.iter().position(|n| n == name).expect(name)];
        assert_eq!(at("t_s"), o.t_secs);
        assert_eq!(at("q2_3_rad"), o.q_rad[1][2]);
        assert_eq!(at("qdot1_2_rad_per_s"), o.qdot_rad_per_s[0][1]);
        assert_eq!(at("theta_o_rad"), o.object_pose[2]);
        assert_eq!(at("f_c_2_n"), o.contact_force_n[1]);
        assert_eq!(at("phi0_rad"), o.phi0_rad);
        assert_eq!(
            at("max_velocity_residual_m_per_s"),
            o.max_velocity_residual_m_per_s
        );

        // And back: a row gives the sample again, bit for bit in every column.
        let back = Observables::from_columns([3, 3], &values).expect("a whole row");
        let mut again = Vec::new();
        back.columns([3, 3], &mut again);
        assert_eq!(
            again.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            values.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(back.line_angle_rad, o.line_angle_rad);
        assert!(back.tip_m[0].x.is_nan(), "no column, so unknown");
        assert!(Observables::from_columns([3, 3], &values[1..]).is_none());
        assert!(Observables::from_columns([3, 2], &values).is_none());
    }

    #[test]
    fn shaping_settles_on_the_equilibrium_manifold_for_the_papers_three_shapings() {
        for gamma in [140.0, 90.0, 0.0] {
            let (status, samples) = run(shaping(gamma), 8.0);
            assert_eq!(status, Status::Finished, "γs = {gamma}°");
            let report = EquilibriumReport::new(
                EquilibriumTheory::Shaping {
                    f_d_n: paper::F_D_N,
                },
                paper::TIP_RADIUS_M,
                &samples,
                SettleBands {
                    force_n: 1e-6,
                    angle_rad: 1e-6,
                    length_m: 1e-9,
                },
            );
            crate::testing::assert_report_holds(&format!("γs = {gamma}°"), &report);
        }
    }

    #[test]
    fn the_papers_phi0_for_gamma_s_0_and_90_degrees() {
        // Section IV: φ0 = −14.19° for γs = 0° and −1.25° for γs = 90° (printed to 0.01°).
        for (gamma, printed_deg) in [(0.0, -14.19), (90.0, -1.25)] {
            let (_, samples) = run(shaping(gamma), 8.0);
            let phi0_deg = rad_to_deg(samples.last().expect("samples").phi0_rad);
            assert!(
                (phi0_deg - printed_deg).abs() < 0.01,
                "γs = {gamma}°: φ0 = {phi0_deg}°"
            );
        }
    }

    #[test]
    fn the_estimator_law_settles_at_the_papers_7_78_newtons() {
        let law = ControlLaw::Estimator(EstimatorController {
            kv: [paper::KV; 2],
            f_d_n: paper::F_D_N,
            gain: [paper::ESTIMATOR_GAIN; 2],
        });
        let (status, samples) = run(law, 10.0);
        assert_eq!(status, Status::Finished);
        let last = samples.last().expect("samples");
        for f in last.contact_force_n {
            assert!((f - 7.78).abs() < 0.01, "f_c = {f} N");
        }
        // And it is the value its theory predicts: f_d/(2r)(l + 2r cos φ0).
        let report = EquilibriumReport::new(
            EquilibriumTheory::Estimator {
                f_d_n: paper::F_D_N,
            },
            paper::TIP_RADIUS_M,
            &samples,
            SettleBands::default(),
        );
        assert!(report.all_hold(), "{report:#?}");
        let checks = RunChecks::from_samples(&samples);
        assert!(checks.energy_balance_rel_err < 1e-6, "{checks:?}");
        assert!(checks.max_constraint_residual_m < 1e-8, "{checks:?}");
    }

    #[test]
    fn the_tactile_law_is_stable_with_a_perfect_sensor_and_unstable_with_5_and_1_degree_errors() {
        let tactile = |e1: f64, e2: f64| {
            ControlLaw::Tactile(TactileController {
                kv: [paper::KV; 2],
                f_d_n: paper::F_D_N,
                sensor: TactileSensor {
                    angle_error_rad: [deg_to_rad(e1), deg_to_rad(e2)],
                    ..TactileSensor::PERFECT
                },
            })
        };
        let (status, samples) = run(tactile(0.0, 0.0), 8.0);
        assert_eq!(status, Status::Finished);
        let report = EquilibriumReport::new(
            EquilibriumTheory::ForceAlongInteractionLine {
                f_d_n: paper::F_D_N,
            },
            paper::TIP_RADIUS_M,
            &samples,
            SettleBands::default(),
        );
        assert!(report.all_hold(), "{report:#?}");
        // With the paper's +5°/−5° error the object is carried away until a contact reaches the
        // side of a fingertip; with 1° it drifts too, more slowly.
        for (error, latest_secs) in [(5.0, 3.0), (1.0, 12.0)] {
            let (status, samples) = run(tactile(error, -error), 15.0);
            let Status::Stopped {
                reason: Event::ContactOffFingertip { .. },
                time_secs,
            } = status
            else {
                panic!("±{error}°: expected the contact to leave the fingertip, got {status:?}");
            };
            assert!(
                time_secs < latest_secs,
                "±{error}°: stopped only at {time_secs} s"
            );
            // Not a settled grasp at any time: the object keeps moving.
            let speed = samples
                .iter()
                .rev()
                .take(10)
                .map(|o| libm::hypot(o.object_velocity[0], o.object_velocity[1]));
            assert!(
                speed.fold(0.0, f64::max) > 1e-4,
                "±{error}°: the object came to rest"
            );
        }
    }

    /// An object of `shape` between the Table II fingertips, centred between them.
    fn run_shape(
        shape: crate::geometry::Shape,
        gamma_s_deg: f64,
        duration_secs: f64,
    ) -> (Status, Vec<Observables>) {
        let (model, initial) = crate::testing::between_tips(shape);
        let model = Arc::new(model);
        let options = RunOptions {
            duration_secs,
            sample_interval_secs: 1e-2,
            max_initial_gap_m: 0.01,
            ..RunOptions::default()
        };
        let mut sim = Simulation::new(model, Box::new(shaping(gamma_s_deg)), initial, options)
            .expect("start");
        sim.run_to_end(Observables::from_view)
    }

    #[test]
    fn shaping_settles_on_the_equilibrium_manifold_for_other_shapes_and_poses() {
        use crate::geometry::{Ellipse, Superellipse};
        let half_gap = crate::testing::half_gap_m();
        let trapezoid = crate::testing::trapezoid_between_tips();
        // (name, shape, γs in degrees, seconds to settle to the tight bands below)
        let shapes: [(&str, crate::geometry::Shape, f64, f64); 3] = [
            (
                "ellipse",
                Ellipse::new(half_gap, 0.012).expect("ellipse").into(),
                90.0,
                8.0,
            ),
            ("trapezoid", trapezoid.into(), 120.0, 8.0),
            (
                "superellipse",
                Superellipse::new(half_gap, 0.011, 4.0)
                    .expect("superellipse")
                    .into(),
                60.0,
                16.0,
            ),
        ];
        for (name, shape, gamma, duration) in shapes {
            let (status, samples) = run_shape(shape, gamma, duration);
            assert_eq!(status, Status::Finished, "{name}");
            let report = EquilibriumReport::new(
                EquilibriumTheory::Shaping {
                    f_d_n: paper::F_D_N,
                },
                paper::TIP_RADIUS_M,
                &samples,
                SettleBands {
                    force_n: 1e-6,
                    angle_rad: 1e-6,
                    length_m: 1e-9,
                },
            );
            crate::testing::assert_report_holds(name, &report);
            let v0 = samples[0].lyapunov_v_j;
            for o in &samples {
                let balance = (o.lyapunov_v_j + o.dissipated_j - v0) / v0;
                assert!(
                    balance.abs() < 1e-7,
                    "{name}: V + ∫W − V(0) = {balance:e} V(0) at t = {}",
                    o.t_secs
                );
            }
        }
    }
}
