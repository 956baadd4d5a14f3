//! Tests of the unknown-object options of scenario files: the `random_convex` shape, the mass from a density (`object.mass_from_density_kg_per_m2`) and the automatic placement (`initial.placement`), each with its field-path errors.

use serde_json::{Value, json};

use super::*;
use crate::geometry::{ConvexShape, Shape};
use crate::math::PI;

fn fig7() -> Value {
    serde_json::to_value(presets::get("fig7_shaping_90").unwrap()).unwrap()
}

fn build(v: &Value) -> Result<BuiltScenario, ScenarioError> {
    Scenario::from_json(&v.to_string())?.build()
}

fn random_object(extra: &Value) -> Value {
    let mut v = fig7();
    let mut shape = json!({"type": "random_convex", "seed": 7, "mean_radius_m": 0.02,
                           "roughness": 0.3});
    for (k, value) in extra.as_object().unwrap() {
        shape[k] = value.clone();
    }
    v["object"]["shape"] = shape;
    v
}

#[test]
fn random_convex_builds_and_round_trips() {
    let v = random_object(&json!({"harmonics": 8}));
    let sc = Scenario::from_json(&v.to_string()).unwrap();
    assert_eq!(Scenario::from_json(&sc.to_json_pretty()).unwrap(), sc);
    let built = sc.build().unwrap();
    let Shape::RandomConvex(s) = built.model.shape() else {
        panic!("{:?}", built.model.shape())
    };
    assert_eq!((s.seed(), s.amplitudes().len()), (7, 7));
    // Without `harmonics`, K = 6: harmonics 2 to 6.
    let Shape::RandomConvex(s) = build(&random_object(&json!({})))
        .unwrap()
        .model
        .shape()
        .clone()
    else {
        panic!("not a random shape")
    };
    assert_eq!(s.amplitudes().len(), 5);
}

#[test]
fn random_convex_errors_name_the_field() {
    let cases = [
        (
            json!({"roughness": 1.0}),
            "object.shape.roughness: must be finite, >= 0 and < 1, got 1",
        ),
        (
            json!({"roughness": -0.5}),
            "object.shape.roughness: must be finite, >= 0 and < 1",
        ),
        (
            json!({"harmonics": 1}),
            "object.shape.harmonics: must be 2 to 32, got 1",
        ),
        (
            json!({"harmonics": 40}),
            "object.shape.harmonics: must be 2 to 32, got 40",
        ),
        (
            json!({"mean_radius_m": 0}),
            "object.shape.mean_radius_m: must be > 0, got 0",
        ),
    ];
    for (extra, says) in cases {
        let e = build(&random_object(&extra)).unwrap_err();
        assert!(e.to_string().starts_with(says), "{e}");
    }
    let e = build(&random_object(&json!({"seed": -1}))).unwrap_err();
    assert_eq!(e.field(), "object.shape.seed", "{e}");
    let e = build(&random_object(&json!({"roughnes": 0.1}))).unwrap_err();
    assert!(e.to_string().contains("roughnes"), "{e}");
}

#[test]
fn mass_from_density_of_a_circle_and_a_half_disk() {
    let rho = 80.0;
    let mut v = fig7();
    v["object"] = json!({"mass_from_density_kg_per_m2": rho,
                         "shape": {"type": "circle", "radius_m": 0.02}});
    let m = build(&v).unwrap().model;
    let r: f64 = 0.02;
    let close = |got: f64, want: f64| (got - want).abs() <= 1e-13 * want;
    assert!(
        close(m.object().mass_kg, rho * PI * r * r),
        "{}",
        m.object().mass_kg
    );
    assert!(close(
        m.object().inertia_kg_m2,
        0.5 * rho * PI * (r * r * r * r)
    ));
    // A half disk is moved onto its centroid, 4R/3π from the flat face's middle.
    v["object"]["shape"] = json!({"type": "half_disk", "radius_m": r});
    let m = build(&v).unwrap().model;
    let Shape::HalfDisk(h) = m.shape() else {
        panic!("{:?}", m.shape())
    };
    let offset = 4.0 * r / (3.0 * PI);
    assert!(
        (h.arc_centre_m().x - offset).abs() <= 1e-15,
        "{:?}",
        h.arc_centre_m()
    );
    assert!(m.shape().area_moments().centroid_m.norm() <= 1e-16);
    assert!(close(m.object().mass_kg, 0.5 * rho * PI * r * r));
    let polar = 0.25 * PI * (r * r * r * r) - 0.5 * PI * r * r * offset * offset;
    assert!(close(m.object().inertia_kg_m2, rho * polar));
    // A polygon and a spline off centre are moved too.
    v["object"]["shape"] = json!({"type": "rounded_polygon",
        "vertices_m": [[0.0, 0.0], [0.03, 0.0], [0.0, 0.03]], "fillet_radii_m": 0.002});
    let m = build(&v).unwrap().model;
    assert!(m.shape().area_moments().centroid_m.norm() <= 1e-15);
}

#[test]
fn mass_options_are_exactly_one_of() {
    let mut v = fig7();
    v["object"]["mass_from_density_kg_per_m2"] = json!(80);
    let e = build(&v).unwrap_err();
    assert_eq!(
        e.to_string(),
        "object.mass_from_density_kg_per_m2: mass_kg is given too; give either mass_kg and \
         inertia_kg_m2, or mass_from_density_kg_per_m2"
    );
    v["object"].as_object_mut().unwrap().remove("mass_kg");
    let e = build(&v).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("object.mass_from_density_kg_per_m2: inertia_kg_m2 is given too")
    );
    v["object"].as_object_mut().unwrap().remove("inertia_kg_m2");
    v["object"]["mass_from_density_kg_per_m2"] = json!(-3);
    let e = build(&v).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("object.mass_from_density_kg_per_m2: must be > 0, got -3")
    );
    v["object"]
        .as_object_mut()
        .unwrap()
        .remove("mass_from_density_kg_per_m2");
    let e = build(&v).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("object.mass_kg: missing: give either"),
        "{e}"
    );
    v["object"]["mass_kg"] = json!(0.08);
    let e = build(&v).unwrap_err();
    assert!(
        e.to_string().starts_with("object.inertia_kg_m2: missing"),
        "{e}"
    );
}

#[test]
fn auto_placement_solves_far_poses_and_refuses_unreachable_ones() {
    // The object 8 mm toward finger 1: refused by the projection, solved by the placement.
    let mut v = fig7();
    v["initial"]["object"]["x_m"] = json!(0.0095);
    let e = build(&v).and_then(BuiltScenario::start).unwrap_err();
    assert_eq!(e.field(), "initial", "{e}");
    v["initial"]["placement"] = json!("auto");
    let sc = Scenario::from_json(&v.to_string()).unwrap();
    assert_eq!(Scenario::from_json(&sc.to_json_pretty()).unwrap(), sc);
    let sim = sc.build().and_then(BuiltScenario::start).unwrap();
    let a = sim.initial_adjustment();
    assert!(
        a.gap_before_m[0].abs().max(a.gap_before_m[1].abs()) <= 1e-14,
        "{a:?}"
    );
    // `project` is the default, and can be said.
    v["initial"]["placement"] = json!("project");
    assert_eq!(
        build(&v)
            .and_then(BuiltScenario::start)
            .unwrap_err()
            .field(),
        "initial"
    );
    // Out of reach: 0.5 m up.
    v["initial"]["placement"] = json!("auto");
    v["initial"]["object"]["y_m"] = json!(0.5);
    let e = build(&v).unwrap_err();
    assert!(
        e.to_string().starts_with("initial.placement: finger 1: no joint angles near the given ones put the fingertip on the object"),
        "{e}"
    );
    v["initial"]["placement"] = json!("automatic");
    let e = build(&v).unwrap_err();
    assert_eq!(e.field(), "initial.placement", "{e}");
}
