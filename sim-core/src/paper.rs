//! The paper's simulation setup (section IV): Table I fingers, Table II pose, the half-disk object and the gains; every number as printed, the object's contour as we read it.
//!
//! The paper does not give the contour. Our reading of Table II: a half-disk whose flat face
//! lies on the object frame's y axis and whose arc of radius `R`, centred at the frame origin,
//! bulges toward local −x; finger 2 touches the flat face, finger 1 the arc. `R` makes finger 1
//! tangent at the Table II pose, `R = ‖p_t1 − p_o‖ − r` (≈ 0.0197 m), and the initial-state
//! projection moves the object by a few µm so that finger 2 is tangent to the face. The frame
//! origin is the centre of mass, as the paper's convention says.

use crate::geometry::{HalfDisk, Shape, ShapeError};
use crate::math::{Vec2, deg_to_rad};
use crate::model::{FingerSpec, LinkSpec, Model, ModelError, ModelSpec, ObjectSpec, Stabilization};
use crate::pipeline::State;

/// Fingertip radius `r` (m).
pub const TIP_RADIUS_M: f64 = 0.01;
/// Base positions of finger 1 and finger 2 (m): the fingers stand `d = 0.02` m apart.
pub const FINGER_BASES_M: [Vec2; 2] = [Vec2::new(0.0, 0.0), Vec2::new(0.02, 0.0)];
/// Table I: link masses (kg).
pub const LINK_MASSES_KG: [f64; 3] = [0.045, 0.03, 0.015];
/// Table I: link lengths (m).
pub const LINK_LENGTHS_M: [f64; 3] = [0.04, 0.03, 0.02];
/// Table I: link inertias `I_z` (kg·m²).
pub const LINK_INERTIAS_KG_M2: [f64; 3] = [6e-6, 4e-6, 2e-6];
/// Table II: initial joint angles (deg), finger 1 then finger 2.
pub const TABLE_II_Q_DEG: [[f64; 3]; 2] = [[146.5335, -60.5216, -70.0], [41.67, 54.0, 70.0]];
/// Table II: initial object pose `x_o` (m), `y_o` (m), `θ_o` (deg).
pub const TABLE_II_OBJECT: [f64; 3] = [0.01752, 0.055, 0.0];
/// Object mass `m_o` (kg).
pub const OBJECT_MASS_KG: f64 = 0.08;
/// Object inertia `I_o` (kg·m²).
pub const OBJECT_INERTIA_KG_M2: f64 = 6e-8;
/// Joint damping `k_vi` (N·m·s/rad), both fingers.
pub const KV: f64 = 0.006;
/// Desired grasping force `f_d` (N).
pub const F_D_N: f64 = 4.0;
/// Estimator gain `γ_i` of the controller of the paper's reference \[23\].
pub const ESTIMATOR_GAIN: f64 = 0.001;

/// A Table I finger at `base_m`, centres of mass at mid-length.
pub fn table_i_finger(base_m: Vec2) -> FingerSpec {
    FingerSpec {
        base_m,
        links: (0..3)
            .map(|j| LinkSpec {
                length_m: LINK_LENGTHS_M[j],
                mass_kg: LINK_MASSES_KG[j],
                inertia_kg_m2: LINK_INERTIAS_KG_M2[j],
                com_from_joint_m: None,
            })
            .collect(),
    }
}

/// Table II as the coordinate vector `x = [q1 q2 x_o y_o θ_o]` (rad, m), with `x_o` from
/// [`object_x_m`].
pub fn table_ii_x() -> [f64; 9] {
    let mut x = [0.0; 9];
    for i in 0..2 {
        for j in 0..3 {
            x[3 * i + j] = deg_to_rad(TABLE_II_Q_DEG[i][j]);
        }
    }
    x[6] = object_x_m();
    x[7] = TABLE_II_OBJECT[1];
    x[8] = deg_to_rad(TABLE_II_OBJECT[2]);
    x
}

/// Fingertip centre of finger `finger` (0 or 1) at the Table II pose (m).
pub fn table_ii_tip_m(finger: usize) -> Vec2 {
    let mut angle = 0.0;
    let mut tip = FINGER_BASES_M[finger];
    for j in 0..3 {
        angle += deg_to_rad(TABLE_II_Q_DEG[finger][j]);
        tip += LINK_LENGTHS_M[j] * Vec2::from_angle(angle);
    }
    tip
}

/// `x_o` nudged so that finger 2 is tangent to the flat face at the Table II pose:
/// `x_o = x_t2 − r` (m); 1.78e-5 m more than the printed 0.01752.
pub fn object_x_m() -> f64 {
    table_ii_tip_m(1).x - TIP_RADIUS_M
}

/// The half-disk radius that makes finger 1 tangent at the Table II pose with the nudged
/// `x_o`: `R = ‖p_t1 − p_o‖ − r` (m).
pub fn half_disk_radius_m() -> f64 {
    let p_o = Vec2::new(object_x_m(), TABLE_II_OBJECT[1]);
    (table_ii_tip_m(0) - p_o).norm() - TIP_RADIUS_M
}

/// The paper's object: the half-disk of radius [`half_disk_radius_m`] with sharp corners.
///
/// # Errors
/// Never for the printed numbers; shape construction is fallible in general.
pub fn half_disk() -> Result<Shape, ShapeError> {
    Ok(HalfDisk::new(half_disk_radius_m(), 0.0)?.into())
}

/// The paper's hand holding `shape` with the paper's object mass and inertia.
///
/// # Errors
/// [`ModelError`] if `shape`-independent data were invalid (never for the printed numbers).
pub fn model_with_shape(shape: Shape) -> Result<Model, ModelError> {
    Model::new(ModelSpec {
        fingers: [
            table_i_finger(FINGER_BASES_M[0]),
            table_i_finger(FINGER_BASES_M[1]),
        ],
        tip_radius_m: TIP_RADIUS_M,
        object: ObjectSpec {
            mass_kg: OBJECT_MASS_KG,
            inertia_kg_m2: OBJECT_INERTIA_KG_M2,
            shape,
        },
        stabilization: Stabilization::default(),
    })
}

/// The paper's model: Table I hand and the half-disk object.
///
/// # Errors
/// Never for the printed numbers; model construction is fallible in general.
pub fn model() -> Result<Model, ModelError> {
    model_with_shape(half_disk()?)
}

/// The Table II state at rest (not yet projected onto contact).
pub fn table_ii_state() -> State {
    State::at_rest(&table_ii_x())
}
