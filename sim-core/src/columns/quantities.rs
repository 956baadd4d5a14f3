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
    sample(
        "x_o",
        "x_o",
        Metre,
        Indexing::Scalar,
        Some("object_position"),
        "object centre of mass, x (Fig. 15)",
        |o, _, _| &mut o.object_pose[0],
    ),
    sample(
        "y_o",
        "y_o",
        Metre,
        Indexing::Scalar,
        Some("object_position"),
        "object centre of mass, y (Fig. 15)",
        |o, _, _| &mut o.object_pose[1],
    ),
    sample(
        "theta_o",
        "θ_o",
        Radian,
        Indexing::Scalar,
        Some("object_orientation"),
        "object orientation (Fig. 15)",
        |o, _, _| &mut o.object_pose[2],
    ),
    sample(
        "xdot_o",
        "ẋ_o",
        MetrePerSecond,
        Indexing::Scalar,
        Some("object_velocity"),
        "object velocity, x (Fig. 9)",
        |o, _, _| &mut o.object_velocity[0],
    ),
    sample(
        "ydot_o",
        "ẏ_o",
        MetrePerSecond,
        Indexing::Scalar,
        Some("object_velocity"),
        "object velocity, y (Fig. 9)",
        |o, _, _| &mut o.object_velocity[1],
    ),
    sample(
        "thetadot_o",
        "θ̇_o",
        RadianPerSecond,
        Indexing::Scalar,
        Some("object_angular_velocity"),
        "object angular velocity (Fig. 9)",
        |o, _, _| &mut o.object_velocity[2],
    ),
    sample(
        "f",
        "f",
        Newton,
        Indexing::PerFinger,
        Some("contact_forces"),
        "normal contact force f_i, positive when pushing into the object",
        |o, i, _| &mut o.normal_force_n[i],
    ),
    sample(
        "lambda",
        "λ",
        Newton,
        Indexing::PerFinger,
        Some("contact_forces"),
        "tangential contact force λ_i",
        |o, i, _| &mut o.tangential_force_n[i],
    ),
    sample(
        "f_c",
        "f_c",
        Newton,
        Indexing::PerFinger,
        Some("grasping_force"),
        "grasping force f_ci = √(f_i² + λ_i²) (Figs. 11, 16)",
        |o, i, _| &mut o.contact_force_n[i],
    ),
    sample(
        "f_d",
        "f_d",
        Newton,
        Indexing::Scalar,
        Some("grasping_force"),
        "the law's desired grasping force f_d",
        |o, _, _| &mut o.desired_force_n,
    ),
    sample(
        "delta_f",
        "Δf",
        Newton,
        Indexing::PerFinger,
        Some("normal_force_errors"),
        "normal force error Δf_i (eq. 14, Fig. 10a)",
        |o, i, _| &mut o.delta_f_n[i],
    ),
    sample(
        "delta_lambda",
        "Δλ",
        Newton,
        Indexing::PerFinger,
        Some("tangential_force_errors"),
        "tangential force error Δλ_i (eq. 15, Fig. 10b)",
        |o, i, _| &mut o.delta_lambda_n[i],
    ),
    sample(
        "delta_n",
        "ΔN",
        Newton,
        Indexing::PerFinger,
        Some("shaping_force_errors"),
        "ΔN_i (eq. 16, Fig. 10c); NaN for laws without γs",
        |o, i, _| &mut o.delta_n_n[i],
    ),
    sample(
        "s_n",
        "S_N",
        NewtonMetre,
        Indexing::Scalar,
        Some("s_n"),
        "S_N (eq. 17)",
        |o, _, _| &mut o.s_n_n_m,
    ),
    sample(
        "phi_f",
        "φ_f",
        Radian,
        Indexing::PerFinger,
        Some("force_angles"),
        "force angle atan(λ_i / f_i) (eq. 21, Fig. 12a)",
        |o, i, _| &mut o.force_angle_rad[i],
    ),
    sample(
        "phi_f_geometric",
        "φ_f (eq. 1)",
        Radian,
        Indexing::PerFinger,
        Some("force_angles_geometric"),
        "force angle from the geometry: φ_f1 = α + φ0, φ_f2 = α − φ0 (eq. 1, Figs. 12b, 14)",
        |o, i, _| &mut o.force_angle_geometric_rad[i],
    ),
    sample(
        "alpha",
        "α",
        Radian,
        Indexing::Scalar,
        Some("angles"),
        "orientation α of the interaction line in the bisector frame {δ} (Fig. 13)",
        |o, _, _| &mut o.alpha_rad,
    ),
    sample(
        "phi0",
        "φ0",
        Radian,
        Indexing::Scalar,
        Some("angles"),
        "φ0: half the angle between the tangents at the contacts (eq. 2, Fig. 13)",
        |o, _, _| &mut o.phi0_rad,
    ),
    sample(
        "phi",
        "φ",
        Radian,
        Indexing::Scalar,
        Some("angles"),
        "φ = φ2 − φ1 − γs (eq. 10, Fig. 13); NaN for laws without γs",
        |o, _, _| &mut o.phi_rad,
    ),
    sample(
        "gamma_s",
        "γs",
        Radian,
        Indexing::Scalar,
        Some("shaping"),
        "the finger shaping angle γs; NaN for laws without it",
        |o, _, _| &mut o.gamma_s_rad,
    ),
    sample(
        "phi2_minus_phi1",
        "φ2 − φ1",
        Radian,
        Indexing::Scalar,
        Some("shaping"),
        "the finger shaping φ2 − φ1",
        |o, _, _| &mut o.finger_angle_diff_rad,
    ),
    sample(
        "phi0_plus_gamma_s",
        "φ0 + γs",
        Radian,
        Indexing::Scalar,
        Some("shaping"),
        "where eq. 27 drives φ2 − φ1: φ0 + γs; NaN for laws without γs",
        |o, _, _| &mut o.phi0_plus_gamma_s_rad,
    ),
    sample(
        "phi_t",
        "φ_t",
        Radian,
        Indexing::PerFinger,
        Some("contact_angles"),
        "contact angle φ_ti on the fingertip",
        |o, i, _| &mut o.contact_angle_rad[i],
    ),
    sample(
        "interaction_length",
        "l",
        Metre,
        Indexing::Scalar,
        Some("lengths"),
        "interaction length l = ‖p_c2 − p_c1‖",
        |o, _, _| &mut o.interaction_length_m,
    ),
    sample(
        "tip_distance",
        "‖t1t2‖",
        Metre,
        Indexing::Scalar,
        Some("lengths"),
        "distance between the fingertip centres",
        |o, _, _| &mut o.tip_distance_m,
    ),
    sample(
        "line_angle",
        "∠(t1t2, c1c2)",
        Radian,
        Indexing::Scalar,
        Some("contact_angles"),
        "angle from the fingertip line t1t2 to the interaction line c1c2",
        |o, _, _| &mut o.line_angle_rad,
    ),
    sample(
        "v",
        "V",
        Joule,
        Indexing::Scalar,
        Some("energy"),
        "V (eq. 30); NaN for laws without a potential",
        |o, _, _| &mut o.lyapunov_v_j,
    ),
    sample(
        "w",
        "W",
        Watt,
        Indexing::Scalar,
        Some("dissipation"),
        "W (eq. 31), with Remark 1's γ̇s term while γs moves",
        |o, _, _| &mut o.dissipation_w,
    ),
    sample(
        "dissipated",
        "∫W",
        Joule,
        Indexing::Scalar,
        Some("energy"),
        "∫₀ᵗ W dt",
        |o, _, _| &mut o.dissipated_j,
    ),
    sample(
        "kinetic_energy",
        "K",
        Joule,
        Indexing::Scalar,
        Some("energy"),
        "kinetic energy ½ ẋᵀ M_s ẋ",
        |o, _, _| &mut o.kinetic_energy_j,
    ),
    sample(
        "actuator_work",
        "∫uᵀq̇",
        Joule,
        Indexing::Scalar,
        Some("energy"),
        "work of the joint torques ∫₀ᵗ uᵀq̇ dt",
        |o, _, _| &mut o.actuator_work_j,
    ),
    sample(
        "friction_needed",
        "|λ|/f",
        Dimensionless,
        Indexing::PerFinger,
        Some("friction"),
        "friction coefficient needed at contact i, |λ_i| / f_i",
        |o, i, _| &mut o.friction_needed[i],
    ),
    sample(
        "position_residual",
        "position residual",
        Metre,
        Indexing::Scalar,
        Some("position_residual"),
        "largest |residual| of the four contact and rolling position constraints",
        |o, _, _| &mut o.max_position_residual_m,
    ),
    sample(
        "velocity_residual",
        "velocity residual",
        MetrePerSecond,
        Indexing::Scalar,
        Some("velocity_residual"),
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
