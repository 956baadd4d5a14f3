//! Test fixtures shared by the stage tests: the paper's fingers (Table I) and Table II joint angles around a given object.

use crate::geometry::{Circle, Shape};
use crate::initial::make_consistent;
use crate::kinematics::tests::paper_finger_spec;
use crate::math::{Vec2, deg_to_rad};
use crate::model::{Model, ModelSpec, ObjectSpec, Stabilization};
use crate::observe::EquilibriumReport;
use crate::pipeline::State;

/// Table II joint angles (deg): finger 1 then finger 2.
pub const TABLE_II_Q_DEG: [f64; 6] = [146.5335, -60.5216, -70.0, 41.67, 54.0, 70.0];

/// The paper's hand (Table I, bases (0,0) and (0.02,0), r = 0.01) holding `shape`.
pub fn paper_model(shape: Shape) -> Model {
    Model::new(ModelSpec {
        fingers: [
            paper_finger_spec(Vec2::ZERO),
            paper_finger_spec(Vec2::new(0.02, 0.0)),
        ],
        tip_radius_m: 0.01,
        object: ObjectSpec {
            mass_kg: 0.08,
            inertia_kg_m2: 6e-8,
            shape,
        },
        stabilization: Stabilization::default(),
    })
    .expect("valid paper model")
}

/// Table II joint angles with the object at `object_pose` (x, y, θ), projected onto contact.
pub fn consistent_state(model: &Model, object_pose: [f64; 3]) -> State {
    let mut x = [0.0; 9];
    for (k, q) in TABLE_II_Q_DEG.iter().enumerate() {
        x[k] = deg_to_rad(*q);
    }
    x[6..9].copy_from_slice(&object_pose);
    let mut state = State::at_rest(&x);
    make_consistent(model, &mut state, 0.005).expect("consistent initial state");
    state
}

/// A circle through both Table II fingertips' contact points, centred between the tips.
pub fn circle_between_tips() -> (Shape, [f64; 3]) {
    let t1 = Vec2::new(-0.012_057_768_499_820_36, 0.057_502_068_678_010_22);
    let t2 = Vec2::new(0.027_537_768_556_568_68, 0.061_396_923_189_416_82);
    let centre = (t1 + t2) * 0.5;
    let radius_m = (t2 - t1).norm() * 0.5 - 0.01;
    (
        Circle::new(radius_m).expect("radius > 0").into(),
        [centre.x, centre.y, 0.3],
    )
}

/// Half the gap between the Table II fingertip surfaces (m): the half-width of an object that
/// fits between them.
pub fn half_gap_m() -> f64 {
    (crate::paper::table_ii_tip_m(1) - crate::paper::table_ii_tip_m(0)).norm() * 0.5
        - crate::paper::TIP_RADIUS_M
}

/// A rounded trapezoid (the paper's polygonal example) that fits between the Table II tips:
/// base `2·half_gap`, top `1.2·half_gap`, height 24 mm, 2 mm fillets.
pub fn trapezoid_between_tips() -> crate::geometry::RoundedPolygon {
    let half_gap = half_gap_m();
    crate::geometry::RoundedPolygon::new(
        &[
            Vec2::new(-half_gap, -0.012),
            Vec2::new(half_gap, -0.012),
            Vec2::new(0.6 * half_gap, 0.012),
            Vec2::new(-0.6 * half_gap, 0.012),
        ],
        &[0.002; 4],
    )
    .expect("trapezoid")
}

/// Fails, naming `what` and the first statement off its band, unless every statement of
/// `report` holds.
pub fn assert_report_holds(what: &str, report: &EquilibriumReport) {
    for check in &report.checks {
        assert!(
            check.holds(),
            "{what}: {} off by {:e} {}",
            check.statement,
            check.difference,
            check.unit
        );
    }
}

/// The paper's hand at Table II holding `shape`, the object centred between the fingertips and
/// turned along the line between them (to be projected onto contact).
pub fn between_tips(shape: Shape) -> (Model, State) {
    let model = crate::paper::model_with_shape(shape).expect("model");
    let (t1, t2) = (
        crate::paper::table_ii_tip_m(0),
        crate::paper::table_ii_tip_m(1),
    );
    let centre = (t1 + t2) * 0.5;
    let mut initial = crate::paper::table_ii_state();
    initial.x[6] = centre.x;
    initial.x[7] = centre.y;
    initial.x[8] = (t2 - t1).angle();
    (model, initial)
}
