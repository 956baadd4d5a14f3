//! [`QUANTITIES`]: the one table of what grasplab reports — per sample (the columns of the
//! samples CSV, live frames and the wasm readers) and per run (such as the largest position
//! residual) — each with its key, unit, description, index structure and figure panel.

use serde::Serialize;

use super::Unit;
use crate::observe::{Observables, RunChecks};

/// How a quantity is indexed: one value, one per finger, or one per joint of each finger (as
/// many as the model's fingers have).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Indexing {
    /// One value.
    Scalar,
    /// One value per finger (`_1`, `_2`).
    PerFinger,
    /// One value per joint of each finger (`_1_1` … `_2_n`).
    PerJoint,
}

/// Whether a quantity has a value at every sample or one for the whole run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Scope {
    /// A column: one value per sample.
    Sample,
    /// One value for the run, from all its samples.
    Run,
}

/// Where a quantity's value lives, to read it or to write it. Indices from 0.
#[derive(Clone, Copy)]
pub(super) enum Place {
    /// In a sample: `(sample, finger, joint)`.
    Sample(fn(&mut Observables, usize, usize) -> &mut f64),
    /// In the run's checks.
    Run(fn(&mut RunChecks) -> &mut f64),
}

/// One quantity of [`QUANTITIES`].
#[derive(Clone, Copy)]
pub struct Quantity {
    /// The key's stem, `snake_case` (`q`, `f_c`, `theta_o`); a column's key adds the finger, the
    /// joint and the unit's suffix: `q_1_2_rad`.
    pub name: &'static str,
    /// The paper's symbol (`f_c`, `φ0`, `θ̇_o`), for labels.
    pub symbol: &'static str,
    /// Its SI unit.
    pub unit: Unit,
    /// One value, per finger or per joint.
    pub indexing: Indexing,
    /// Per sample or per run.
    pub scope: Scope,
    /// What it is, with the paper's equation where it has one.
    pub description: &'static str,
    /// The figure panel ([`super::PANELS`]) it is drawn in, if any.
    pub panel: Option<&'static str>,
    pub(super) place: Place,
}

impl core::fmt::Debug for Quantity {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Quantity")
            .field("name", &self.name)
            .field("unit", &self.unit)
            .field("indexing", &self.indexing)
            .field("scope", &self.scope)
            .finish_non_exhaustive()
    }
}

const fn sample(
    name: &'static str,
    symbol: &'static str,
    unit: Unit,
    indexing: Indexing,
    panel: Option<&'static str>,
    description: &'static str,
    place: fn(&mut Observables, usize, usize) -> &mut f64,
) -> Quantity {
    Quantity {
        name,
        symbol,
        unit,
        indexing,
        scope: Scope::Sample,
        description,
        panel,
        place: Place::Sample(place),
    }
}

const fn scalar(
    name: &'static str,
    symbol: &'static str,
    unit: Unit,
    panel: &'static str,
    description: &'static str,
    place: fn(&mut Observables, usize, usize) -> &mut f64,
) -> Quantity {
    sample(
        name,
        symbol,
        unit,
        Indexing::Scalar,
        Some(panel),
        description,
        place,
    )
}

const fn per_finger(
    name: &'static str,
    symbol: &'static str,
    unit: Unit,
    panel: &'static str,
    description: &'static str,
    place: fn(&mut Observables, usize, usize) -> &mut f64,
) -> Quantity {
    sample(
        name,
        symbol,
        unit,
        Indexing::PerFinger,
        Some(panel),
        description,
        place,
    )
}

const fn run_wide(
    name: &'static str,
    symbol: &'static str,
    unit: Unit,
    description: &'static str,
    place: fn(&mut RunChecks) -> &mut f64,
) -> Quantity {
    Quantity {
        name,
        symbol,
        unit,
        indexing: Indexing::Scalar,
        scope: Scope::Run,
        description,
        panel: None,
        place: Place::Run(place),
    }
}

use Unit::{
    Dimensionless, Joule, Metre, MetrePerSecond, Newton, NewtonMetre, Radian, RadianPerSecond,
    Second, Watt,
};

/// Every quantity, per-sample ones first in the order of their columns.
pub const QUANTITIES: &[Quantity] = &[
    sample(
        "t",
        "t",
        Second,
        Indexing::Scalar,
        None,
        "time since the start of the run",
        |o, _, _| &mut o.t_secs,
    ),
    sample(
        "q",
        "q",
        Radian,
        Indexing::PerJoint,
        Some("joint_angles"),
        "joint angle q_ik: finger i, joint k from the base",
        |o, i, k| &mut o.q_rad[i][k],
    ),
    sample(
        "qdot",
        "q̇",
        RadianPerSecond,
        Indexing::PerJoint,
        Some("joint_velocities"),
        "joint rate q̇_ik (Fig. 8)",
        |o, i, k| &mut o.qdot_rad_per_s[i][k],
    ),
    scalar(
        "x_o",
        "x_o",
        Metre,
        "object_position",
        "object centre of mass, x (Fig. 15)",
        |o, _, _| &mut o.object_pose[0],
    ),
    scalar(
        "y_o",
        "y_o",
        Metre,
        "object_position",
        "object centre of mass, y (Fig. 15)",
        |o, _, _| &mut o.object_pose[1],
    ),
    scalar(
        "theta_o",
        "θ_o",
        Radian,
        "object_orientation",
        "object orientation (Fig. 15)",
        |o, _, _| &mut o.object_pose[2],
    ),
    scalar(
        "xdot_o",
        "ẋ_o",
        MetrePerSecond,
        "object_velocity",
        "object velocity, x (Fig. 9)",
        |o, _, _| &mut o.object_velocity[0],
    ),
    scalar(
        "ydot_o",
        "ẏ_o",
        MetrePerSecond,
        "object_velocity",
        "object velocity, y (Fig. 9)",
        |o, _, _| &mut o.object_velocity[1],
    ),
    scalar(
        "thetadot_o",
        "θ̇_o",
        RadianPerSecond,
        "object_angular_velocity",
        "object angular velocity (Fig. 9)",
        |o, _, _| &mut o.object_velocity[2],
    ),
    per_finger(
        "f",
        "f",
        Newton,
        "contact_forces",
        "normal contact force f_i, positive when pushing into the object",
        |o, i, _| &mut o.normal_force_n[i],
    ),
    per_finger(
        "lambda",
        "λ",
        Newton,
        "contact_forces",
        "tangential contact force λ_i",
        |o, i, _| &mut o.tangential_force_n[i],
    ),
    per_finger(
        "f_c",
        "f_c",
        Newton,
        "grasping_force",
        "grasping force f_ci = √(f_i² + λ_i²) (Figs. 11, 16)",
        |o, i, _| &mut o.contact_force_n[i],
    ),
    scalar(
        "f_d",
        "f_d",
        Newton,
        "grasping_force",
        "the law's desired grasping force f_d",
        |o, _, _| &mut o.desired_force_n,
    ),
    per_finger(
        "delta_f",
        "Δf",
        Newton,
        "normal_force_errors",
        "normal force error Δf_i (eq. 14, Fig. 10a)",
        |o, i, _| &mut o.delta_f_n[i],
    ),
    per_finger(
        "delta_lambda",
        "Δλ",
        Newton,
        "tangential_force_errors",
        "tangential force error Δλ_i (eq. 15, Fig. 10b)",
        |o, i, _| &mut o.delta_lambda_n[i],
    ),
    per_finger(
        "delta_n",
        "ΔN",
        Newton,
        "shaping_force_errors",
        "ΔN_i (eq. 16, Fig. 10c); NaN for laws without γs",
        |o, i, _| &mut o.delta_n_n[i],
    ),
    scalar(
        "s_n",
        "S_N",
        NewtonMetre,
        "s_n",
        "S_N (eq. 17)",
        |o, _, _| &mut o.s_n_n_m,
    ),
    per_finger(
        "phi_f",
        "φ_f",
        Radian,
        "force_angles",
        "force angle atan(λ_i / f_i) (eq. 21, Fig. 12a)",
        |o, i, _| &mut o.force_angle_rad[i],
    ),
    per_finger(
        "phi_f_geometric",
        "φ_f (eq. 1)",
        Radian,
        "force_angles_geometric",
        "force angle from the geometry: φ_f1 = α + φ0, φ_f2 = α − φ0 (eq. 1, Figs. 12b, 14)",
        |o, i, _| &mut o.force_angle_geometric_rad[i],
    ),
    scalar(
        "alpha",
        "α",
        Radian,
        "angles",
        "orientation α of the interaction line in the bisector frame {δ} (Fig. 13)",
        |o, _, _| &mut o.alpha_rad,
    ),
    scalar(
        "phi0",
        "φ0",
        Radian,
        "angles",
        "φ0: half the angle between the tangents at the contacts (eq. 2, Fig. 13)",
        |o, _, _| &mut o.phi0_rad,
    ),
    scalar(
        "phi",
        "φ",
        Radian,
        "angles",
        "φ = φ2 − φ1 − γs (eq. 10, Fig. 13); NaN for laws without γs",
        |o, _, _| &mut o.phi_rad,
    ),
    scalar(
        "gamma_s",
        "γs",
        Radian,
        "shaping",
        "the finger shaping angle γs; NaN for laws without it",
        |o, _, _| &mut o.gamma_s_rad,
    ),
    scalar(
        "phi2_minus_phi1",
        "φ2 − φ1",
        Radian,
        "shaping",
        "the finger shaping φ2 − φ1",
        |o, _, _| &mut o.finger_angle_diff_rad,
    ),
    scalar(
        "phi0_plus_gamma_s",
        "φ0 + γs",
        Radian,
        "shaping",
        "where eq. 27 drives φ2 − φ1: φ0 + γs; NaN for laws without γs",
        |o, _, _| &mut o.phi0_plus_gamma_s_rad,
    ),
    per_finger(
        "phi_t",
        "φ_t",
        Radian,
        "contact_angles",
        "contact angle φ_ti on the fingertip",
        |o, i, _| &mut o.contact_angle_rad[i],
    ),
    scalar(
        "interaction_length",
        "l",
        Metre,
        "lengths",
        "interaction length l = ‖p_c2 − p_c1‖",
        |o, _, _| &mut o.interaction_length_m,
    ),
    scalar(
        "tip_distance",
        "‖t1t2‖",
        Metre,
        "lengths",
        "distance between the fingertip centres",
        |o, _, _| &mut o.tip_distance_m,
    ),
    scalar(
        "line_angle",
        "∠(t1t2, c1c2)",
        Radian,
        "contact_angles",
        "angle from the fingertip line t1t2 to the interaction line c1c2",
        |o, _, _| &mut o.line_angle_rad,
    ),
    scalar(
        "v",
        "V",
        Joule,
        "energy",
        "V (eq. 30); NaN for laws without a potential",
        |o, _, _| &mut o.lyapunov_v_j,
    ),
    scalar(
        "w",
        "W",
        Watt,
        "dissipation",
        "W (eq. 31), with Remark 1's γ̇s term while γs moves",
        |o, _, _| &mut o.dissipation_w,
    ),
    scalar(
        "dissipated",
        "∫W",
        Joule,
        "energy",
        "∫₀ᵗ W dt",
        |o, _, _| &mut o.dissipated_j,
    ),
    scalar(
        "kinetic_energy",
        "K",
        Joule,
        "energy",
        "kinetic energy ½ ẋᵀ M_s ẋ",
        |o, _, _| &mut o.kinetic_energy_j,
    ),
    scalar(
        "actuator_work",
        "∫uᵀq̇",
        Joule,
        "energy",
        "work of the joint torques ∫₀ᵗ uᵀq̇ dt",
        |o, _, _| &mut o.actuator_work_j,
    ),
    per_finger(
        "friction_needed",
        "|λ|/f",
        Dimensionless,
        "friction",
        "friction coefficient needed at contact i, |λ_i| / f_i",
        |o, i, _| &mut o.friction_needed[i],
    ),
    scalar(
        "position_residual",
        "position residual",
        Metre,
        "position_residual",
        "largest |residual| of the four contact and rolling position constraints",
        |o, _, _| &mut o.max_position_residual_m,
    ),
    scalar(
        "velocity_residual",
        "velocity residual",
        MetrePerSecond,
        "velocity_residual",
        "largest |Aᵀẋ|: the constraints' velocity residual",
        |o, _, _| &mut o.max_velocity_residual_m_per_s,
    ),
    run_wide(
        "max_position_residual",
        "max position residual",
        Metre,
        "largest position_residual over the run's samples",
        |c| &mut c.max_position_residual_m,
    ),
    run_wide(
        "max_velocity_residual",
        "max velocity residual",
        MetrePerSecond,
        "largest velocity_residual over the run's samples",
        |c| &mut c.max_velocity_residual_m_per_s,
    ),
    run_wide(
        "energy_balance_rel_err",
        "energy balance error",
        Dimensionless,
        "largest relative error of the energy balance: |V + ∫W − V(0)| / V(0) for laws with a \
         potential (eqs. 30–31), else |K − K(0) − ∫uᵀq̇| over the largest energy seen",
        |c| &mut c.energy_balance_rel_err,
    ),
];

/// The quantity named `name`.
pub fn quantity(name: &str) -> Option<&'static Quantity> {
    QUANTITIES.iter().find(|q| q.name == name)
}
