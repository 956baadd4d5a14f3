//! The initial projection moves a nearly consistent pose by about its gaps, also where the
//! object alone can hardly close them (both contact normals nearly through its centre of mass).

use sim_core::scenario::Scenario;

#[test]
fn nanometre_gaps_get_a_nanometre_correction_where_the_object_alone_is_ill_conditioned() {
    // The fixture with its joint angles rounded to 1e-4°: gaps of about 5e-8 m. Both contacts
    // sit on the ellipse's long-axis vertices, normals opposite through the centre: turning the
    // object changes the gaps only at second order, so the object-only Newton system is nearly
    // singular (it used to turn the object by 24° and shift it by 12 mm).
    let mut v: serde_json::Value =
        serde_json::from_str(include_str!("data/ellipse_finger1_through_q2_zero.json"))
            .expect("fixture");
    for finger in 0..2 {
        for q in v["initial"]["fingers"][finger]["q_deg"]
            .as_array_mut()
            .expect("q_deg")
        {
            let rounded = (q.as_f64().expect("angle") * 1e4).round() / 1e4;
            *q = serde_json::json!(rounded);
        }
    }
    let sim = Scenario::from_json(&v.to_string())
        .and_then(|s| s.build())
        .and_then(sim_core::scenario::BuiltScenario::start)
        .expect("start");
    let a = sim.initial_adjustment();
    let gap = a.gap_before_m[0].abs().max(a.gap_before_m[1].abs());
    assert!(
        gap > 1e-8 && gap < 1e-6,
        "the rounding leaves gaps of {gap:e} m"
    );
    let shift = libm::hypot(a.object_shift_m.x, a.object_shift_m.y);
    let joints = a
        .joint_change_rad
        .iter()
        .flatten()
        .fold(0.0_f64, |m, c| m.max(c.abs()));
    // Lengths within 10 gaps; angles within 10 gaps over the shortest link (0.02 m).
    assert!(
        shift <= 10.0 * gap,
        "object shift {shift:e} m for gaps {gap:e} m"
    );
    assert!(
        a.object_rotation_rad.abs() <= 10.0 * gap / 0.02,
        "object rotation {:e} rad",
        a.object_rotation_rad
    );
    assert!(joints <= 10.0 * gap / 0.02, "joint change {joints:e} rad");
}
