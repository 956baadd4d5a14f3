//! The model of a scenario: the object's shape (polygon and spline points, fillets) and the fingers, links and stabilisation.

use crate::geometry::{
    Circle, Ellipse, HalfDisk, MAX_EXPONENT, MAX_HARMONICS, RandomConvex, RoundedPolygon, Shape,
    SmoothCurve, Superellipse,
};
use crate::math::Vec2;
use crate::model::{FingerSpec, LinkSpec, MAX_LINKS, Model, ModelSpec, ObjectSpec, Stabilization};

use super::mass::mass_properties;
use super::{
    Low, MAX_GAIN, MAX_INERTIA_KG_M2, MAX_LENGTH_M, MAX_MASS_KG, MAX_POINTS, bounded, check,
    model_error, non_negative, positive, shape_error, show,
};

/// The highest harmonic of a random convex shape when `harmonics` is not given.
pub(crate) const DEFAULT_HARMONICS: u32 = 6;
use crate::scenario::{FilletRadii, Scenario, ScenarioError, ShapeConfig};

pub(super) fn points(path: &str, pts: &[[f64; 2]], what: &str) -> Result<Vec<Vec2>, ScenarioError> {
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

pub(super) fn build_shape(shape: &ShapeConfig) -> Result<Shape, ScenarioError> {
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
        ShapeConfig::RandomConvex(c) => {
            let radius = positive(&format!("{P}.mean_radius_m"), c.mean_radius_m, MAX_LENGTH_M)?;
            let roughness = c.roughness;
            if !(roughness.is_finite() && (0.0..1.0).contains(&roughness)) {
                return Err(ScenarioError::invalid(
                    format!("{P}.roughness"),
                    format!("must be finite, >= 0 and < 1, got {}", show(roughness)),
                ));
            }
            let harmonics = c.harmonics.unwrap_or(DEFAULT_HARMONICS);
            let max = MAX_HARMONICS;
            let harmonics = usize::try_from(harmonics)
                .ok()
                .filter(|k| (2..=max).contains(k))
                .ok_or_else(|| {
                    ScenarioError::invalid(
                        format!("{P}.harmonics"),
                        format!("must be 2 to {max}, got {harmonics}"),
                    )
                })?;
            RandomConvex::new(c.seed, radius, roughness, harmonics)
                .map_err(s)?
                .into()
        }
    })
}

pub(super) fn build_model(sc: &Scenario) -> Result<Model, ScenarioError> {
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
    let (mass_kg, inertia_kg_m2, shape) =
        mass_properties(&sc.object, build_shape(&sc.object.shape)?)?;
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
