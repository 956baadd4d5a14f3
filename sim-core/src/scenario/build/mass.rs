//! The object's mass and inertia: given (`mass_kg`, `inertia_kg_m2`), or from a uniform areal density (`mass_from_density_kg_per_m2`: the shape's area and polar moment, the shape moved so that its centroid is the frame origin).

use crate::geometry::{ConvexShape, RoundedPolygon, Shape, SmoothCurve};
use crate::math::Vec2;

use super::{MAX_INERTIA_KG_M2, MAX_MASS_KG, positive, shape_error, show};
use crate::scenario::{ObjectConfig, ScenarioError};

/// Largest areal density accepted (kg/m²): a 1 m plate of it weighs at most `MAX_MASS_KG`.
const MAX_DENSITY_KG_PER_M2: f64 = MAX_MASS_KG;
/// Centroid offsets at or below this fraction of the bounding radius count as centred (the
/// symmetric shapes' quadrature leaves ~1e-17 of it).
const CENTRED: f64 = 1e-12;

/// The object's mass, inertia and shape: `shape` as built, moved onto its centroid when the
/// mass comes from a density.
pub(super) fn mass_properties(
    object: &ObjectConfig,
    shape: Shape,
) -> Result<(f64, f64, Shape), ScenarioError> {
    const P: &str = "object";
    const DENSITY: &str = "mass_from_density_kg_per_m2";
    const BOTH: &str = "give either mass_kg and inertia_kg_m2, or mass_from_density_kg_per_m2";
    match (
        object.mass_kg,
        object.inertia_kg_m2,
        object.mass_from_density_kg_per_m2,
    ) {
        (Some(m), Some(i), None) => Ok((
            positive(&format!("{P}.mass_kg"), m, MAX_MASS_KG)?,
            positive(&format!("{P}.inertia_kg_m2"), i, MAX_INERTIA_KG_M2)?,
            shape,
        )),
        (None, None, Some(rho)) => from_density(
            positive(&format!("{P}.{DENSITY}"), rho, MAX_DENSITY_KG_PER_M2)?,
            shape,
        ),
        (m, _, Some(_)) => {
            // Not both missing: that is the arm above.
            let given = if m.is_some() {
                "mass_kg"
            } else {
                "inertia_kg_m2"
            };
            Err(ScenarioError::invalid(
                format!("{P}.{DENSITY}"),
                format!("{given} is given too; {BOTH}"),
            ))
        }
        (m, _, None) => {
            let missing = if m.is_none() {
                "mass_kg"
            } else {
                "inertia_kg_m2"
            };
            Err(ScenarioError::invalid(
                format!("{P}.{missing}"),
                format!("missing: {BOTH}"),
            ))
        }
    }
}

/// Mass and inertia of a uniform plate of density `rho` (kg/m²), and the shape moved onto its
/// centroid.
fn from_density(rho: f64, shape: Shape) -> Result<(f64, f64, Shape), ScenarioError> {
    let moments = shape.area_moments();
    let offset = moments.centroid_m;
    let shape = if offset.norm() <= CENTRED * shape.bounding_radius_m() {
        shape
    } else {
        recentred(shape, -offset)?
    };
    let mass = moments.mass_kg(rho);
    let inertia = moments.inertia_kg_m2(rho);
    let path = "object.mass_from_density_kg_per_m2";
    if !(mass > 0.0 && mass <= MAX_MASS_KG && inertia > 0.0 && inertia <= MAX_INERTIA_KG_M2) {
        return Err(ScenarioError::invalid(
            path,
            format!(
                "gives a mass of {} kg and an inertia of {} kg·m² (area {} m²); both must be > 0 \
                 and at most {} kg, {} kg·m²",
                show(mass),
                show(inertia),
                show(moments.area_m2),
                show(MAX_MASS_KG),
                show(MAX_INERTIA_KG_M2)
            ),
        ));
    }
    Ok((mass, inertia, shape))
}

/// `shape` moved by `offset` (m). The shapes centred by construction (circle, ellipse,
/// superellipse: symmetric about the origin; the random convex shape: recentred on its
/// centroid) never get here.
fn recentred(shape: Shape, offset: Vec2) -> Result<Shape, ScenarioError> {
    let moved = |points: &[Vec2]| points.iter().map(|&p| p + offset).collect::<Vec<_>>();
    Ok(match shape {
        Shape::HalfDisk(h) => h.translated(offset).into(),
        Shape::RoundedPolygon(p) => RoundedPolygon::new(&moved(p.vertices()), p.fillet_radii_m())
            .map_err(|e| shape_error(e, false))?
            .into(),
        Shape::SmoothCurve(c) => SmoothCurve::new(&moved(c.points()))
            .map_err(|e| shape_error(e, false))?
            .into(),
        other @ (Shape::Circle(_)
        | Shape::Ellipse(_)
        | Shape::Superellipse(_)
        | Shape::RandomConvex(_)) => other,
    })
}
