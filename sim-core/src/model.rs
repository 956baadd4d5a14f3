//! The validated, immutable description of the hand and the object (the paper's Table I and the object's mass, inertia and shape); a `Model` is valid by construction and never changes.

use crate::geometry::{ConvexShape, Shape};
use crate::math::Vec2;

/// The most links a finger may have (the paper's fingers have 3).
pub const MAX_LINKS: usize = 6;
/// The most generalised coordinates of the system: two fingers and the object's planar pose.
pub const MAX_DOF: usize = 2 * MAX_LINKS + 3;
/// Number of constraint rows: a normal and a rolling constraint per finger.
pub const N_CONSTRAINTS: usize = 4;

/// One rigid link of a finger.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkSpec {
    /// Joint-to-joint length (m).
    pub length_m: f64,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Moment of inertia about the link's centre of mass, around the plane normal (kg·m²).
    pub inertia_kg_m2: f64,
    /// Distance of the centre of mass from the proximal joint along the link (m); `None` means
    /// the midpoint.
    pub com_from_joint_m: Option<f64>,
}

/// A planar serial chain of revolute joints whose last link ends at the centre of the
/// hemispherical fingertip.
#[derive(Clone, Debug, PartialEq)]
pub struct FingerSpec {
    /// Position of the first joint in the world frame {P} (m).
    pub base_m: Vec2,
    /// The links from the base outward (at least one, at most [`MAX_LINKS`]).
    pub links: Vec<LinkSpec>,
}

/// The rigid object: its frame {O} is at its centre of mass.
#[derive(Clone, Debug)]
pub struct ObjectSpec {
    /// Mass `m_o` (kg).
    pub mass_kg: f64,
    /// Moment of inertia `I_o` about the centre of mass (kg·m²).
    pub inertia_kg_m2: f64,
    /// The boundary, in the object frame.
    pub shape: Shape,
}

/// Drift control of the constraints (Baumgarte stabilisation, critically damped).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stabilization {
    /// Natural frequency ω of the residual dynamics g̈ + 2ωġ + ω²g = 0 (rad/s); 0 disables.
    pub omega_rad_per_s: f64,
}

impl Default for Stabilization {
    /// ω = 20 rad/s: slow against the grasp's fast modes, so the system stays non-stiff.
    fn default() -> Self {
        Self {
            omega_rad_per_s: 20.0,
        }
    }
}

/// Everything needed to build a [`Model`].
#[derive(Clone, Debug)]
pub struct ModelSpec {
    /// The two fingers (index 0 is the paper's finger 1).
    pub fingers: [FingerSpec; 2],
    /// Radius `r` of both hemispherical fingertips (m).
    pub tip_radius_m: f64,
    /// The grasped object.
    pub object: ObjectSpec,
    /// Constraint drift control.
    pub stabilization: Stabilization,
}

/// Why a [`ModelSpec`] was refused; `field` is the path of the offending value.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A number outside its allowed range.
    #[error("{field}: {reason}, got {value}")]
    OutOfRange {
        /// Path of the field, e.g. `fingers[0].links[1].mass_kg`.
        field: String,
        /// What the value must satisfy, e.g. `must be > 0`.
        reason: &'static str,
        /// The refused value.
        value: f64,
    },
    /// A finger with no links or more than [`MAX_LINKS`].
    #[error("{field}: a finger needs 1 to {max} links, got {got}")]
    LinkCount {
        /// Path of the field.
        field: String,
        /// The largest count allowed.
        max: usize,
        /// The count given.
        got: usize,
    },
    /// The object's shape was refused.
    #[error("object.shape.{0}")]
    Shape(#[from] crate::geometry::ShapeError),
}

/// A validated link with its centre-of-mass position resolved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Link {
    /// Joint-to-joint length (m).
    pub length_m: f64,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Moment of inertia about the centre of mass (kg·m²).
    pub inertia_kg_m2: f64,
    /// Distance of the centre of mass from the proximal joint (m).
    pub com_from_joint_m: f64,
}

/// A validated finger.
#[derive(Clone, Debug, PartialEq)]
pub struct Finger {
    /// Base position in {P} (m).
    pub base_m: Vec2,
    links: [Link; MAX_LINKS],
    n_links: usize,
}

impl Finger {
    /// The links, base first.
    pub fn links(&self) -> &[Link] {
        &self.links[..self.n_links]
    }

    /// Number of joints (= links).
    pub fn n_joints(&self) -> usize {
        self.n_links
    }

    /// Sum of link lengths: the reach from the base to the tip centre (m).
    pub fn reach_m(&self) -> f64 {
        self.links().iter().map(|l| l.length_m).sum()
    }
}

/// The validated object.
#[derive(Clone, Debug)]
pub struct Object {
    /// Mass (kg).
    pub mass_kg: f64,
    /// Moment of inertia about the centre of mass (kg·m²).
    pub inertia_kg_m2: f64,
    /// Boundary in the object frame.
    pub shape: Shape,
}

/// The immutable system description. Coordinates are ordered as the paper's
/// `x = [q1ᵀ q2ᵀ p_oᵀ θ_o]ᵀ`.
#[derive(Clone, Debug)]
pub struct Model {
    fingers: [Finger; 2],
    tip_radius_m: f64,
    object: Object,
    /// `M_o⁻¹` on `(x_o, y_o, θ_o)`, computed once: stage 4 needs it every evaluation.
    object_inverse_mass: [f64; 3],
    stabilization: Stabilization,
}

fn check_positive(field: impl FnOnce() -> String, value: f64) -> Result<f64, ModelError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ModelError::OutOfRange {
            field: field(),
            reason: "must be finite and > 0",
            value,
        })
    }
}

fn check_finite(field: impl FnOnce() -> String, value: f64) -> Result<f64, ModelError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ModelError::OutOfRange {
            field: field(),
            reason: "must be finite",
            value,
        })
    }
}

impl Finger {
    fn new(spec: &FingerSpec, index: usize) -> Result<Self, ModelError> {
        let n = spec.links.len();
        if n == 0 || n > MAX_LINKS {
            return Err(ModelError::LinkCount {
                field: format!("fingers[{index}].links"),
                max: MAX_LINKS,
                got: n,
            });
        }
        check_finite(|| format!("fingers[{index}].base_m.x"), spec.base_m.x)?;
        check_finite(|| format!("fingers[{index}].base_m.y"), spec.base_m.y)?;
        let mut links = [Link {
            length_m: 0.0,
            mass_kg: 0.0,
            inertia_kg_m2: 0.0,
            com_from_joint_m: 0.0,
        }; MAX_LINKS];
        for (j, link) in spec.links.iter().enumerate() {
            let path = |name: &str| format!("fingers[{index}].links[{j}].{name}");
            let length_m = check_positive(|| path("length_m"), link.length_m)?;
            let mass_kg = check_positive(|| path("mass_kg"), link.mass_kg)?;
            let inertia_kg_m2 = check_positive(|| path("inertia_kg_m2"), link.inertia_kg_m2)?;
            let com_from_joint_m = match link.com_from_joint_m {
                None => 0.5 * length_m,
                Some(c) if c.is_finite() && (0.0..=length_m).contains(&c) => c,
                Some(c) => {
                    return Err(ModelError::OutOfRange {
                        field: path("com_from_joint_m"),
                        reason: "must lie on the link, between 0 and length_m",
                        value: c,
                    });
                }
            };
            links[j] = Link {
                length_m,
                mass_kg,
                inertia_kg_m2,
                com_from_joint_m,
            };
        }
        Ok(Self {
            base_m: spec.base_m,
            links,
            n_links: n,
        })
    }
}

impl Model {
    /// Validates a specification.
    ///
    /// # Errors
    /// [`ModelError`] naming the first offending field.
    pub fn new(spec: ModelSpec) -> Result<Self, ModelError> {
        let fingers = [
            Finger::new(&spec.fingers[0], 0)?,
            Finger::new(&spec.fingers[1], 1)?,
        ];
        let tip_radius_m = check_positive(|| "tip_radius_m".into(), spec.tip_radius_m)?;
        let mass_kg = check_positive(|| "object.mass_kg".into(), spec.object.mass_kg)?;
        let inertia_kg_m2 =
            check_positive(|| "object.inertia_kg_m2".into(), spec.object.inertia_kg_m2)?;
        let omega = spec.stabilization.omega_rad_per_s;
        if !(omega.is_finite() && omega >= 0.0) {
            return Err(ModelError::OutOfRange {
                field: "stabilization.omega_rad_per_s".into(),
                reason: "must be finite and >= 0",
                value: omega,
            });
        }
        Ok(Self {
            fingers,
            tip_radius_m,
            object_inverse_mass: [1.0 / mass_kg, 1.0 / mass_kg, 1.0 / inertia_kg_m2],
            object: Object {
                mass_kg,
                inertia_kg_m2,
                shape: spec.object.shape,
            },
            stabilization: spec.stabilization,
        })
    }

    /// The two fingers.
    pub fn fingers(&self) -> &[Finger; 2] {
        &self.fingers
    }

    /// Fingertip radius `r` (m).
    pub fn tip_radius_m(&self) -> f64 {
        self.tip_radius_m
    }

    /// The object.
    pub fn object(&self) -> &Object {
        &self.object
    }

    /// The diagonal of the object's inverse mass matrix `M_o⁻¹` (1/kg, 1/kg, 1/(kg·m²)).
    pub fn object_inverse_mass(&self) -> [f64; 3] {
        self.object_inverse_mass
    }

    /// The object's shape.
    pub fn shape(&self) -> &Shape {
        &self.object.shape
    }

    /// Constraint drift control.
    pub fn stabilization(&self) -> Stabilization {
        self.stabilization
    }

    /// Number of generalised coordinates `n1 + n2 + 3`.
    pub fn n_dof(&self) -> usize {
        self.fingers[0].n_joints() + self.fingers[1].n_joints() + 3
    }

    /// Index of finger `i`'s first joint in `x`.
    pub fn joint_offset(&self, finger: usize) -> usize {
        if finger == 0 {
            0
        } else {
            self.fingers[0].n_joints()
        }
    }

    /// Index of the object's `x_o` in `x` (followed by `y_o`, `θ_o`).
    pub fn object_offset(&self) -> usize {
        self.fingers[0].n_joints() + self.fingers[1].n_joints()
    }

    /// A length that sets the scale of the scene: the larger of the object's bounding radius
    /// and the fingertip radius (m).
    pub fn length_scale_m(&self) -> f64 {
        self.object.shape.bounding_radius_m().max(self.tip_radius_m)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A validated finger for tests of the stages below the model.
    pub(crate) fn finger_from_spec(spec: &FingerSpec) -> Finger {
        Finger::new(spec, 0).expect("valid finger")
    }

    #[test]
    fn errors_name_the_field_and_the_reason() {
        let mut spec = crate::kinematics::tests::paper_finger_spec(Vec2::ZERO);
        spec.links[1].mass_kg = -0.03;
        let err = Finger::new(&spec, 1).expect_err("negative mass");
        assert_eq!(
            err.to_string(),
            "fingers[1].links[1].mass_kg: must be finite and > 0, got -0.03"
        );
        spec.links[1].mass_kg = 0.03;
        spec.links[2].com_from_joint_m = Some(0.05);
        let err = Finger::new(&spec, 0).expect_err("centre of mass off the link");
        assert!(
            err.to_string()
                .starts_with("fingers[0].links[2].com_from_joint_m"),
            "{err}"
        );
        spec.links.clear();
        assert!(matches!(
            Finger::new(&spec, 0),
            Err(ModelError::LinkCount { got: 0, .. })
        ));
    }
}
