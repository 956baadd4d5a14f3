//! Unknown objects: random convex shapes (`object.shape.type = "random_convex"`) with their
//! mass from a density and the fingers placed automatically, under the paper's hand and the
//! proposed controller.

#![expect(
    clippy::expect_used,
    reason = "test code: a failed expectation is a failed test, with its message"
)]
#![expect(
    clippy::disallowed_macros,
    reason = "the tests print what they measured (`--nocapture`), for the record"
)]

use sim_core::contact::RollingAnchors;
use sim_core::model::MAX_DOF;
use sim_core::pipeline::{Data, kinematics_and_contact};
use sim_core::scenario::{BuiltScenario, ControllerConfig, Scenario, presets};

/// The fig7 preset (γs = 90°) holding the random shape `seed` of `roughness`, its mass from a
/// density of 80 kg/m², the fingers placed from Table II's angles.
fn random_scenario(seed: u64, roughness: f64, duration_secs: f64) -> Scenario {
    let mut v = serde_json::to_value(presets::get("fig7_shaping_90").expect("preset"))
        .expect("scenario as JSON");
    v["object"] = serde_json::json!({
        "mass_from_density_kg_per_m2": 80,
        "shape": {"type": "random_convex", "seed": seed, "mean_radius_m": 0.02,
                  "roughness": roughness, "harmonics": 6}
    });
    v["initial"]["placement"] = serde_json::json!("auto");
    // Midway between the finger bases, a little above Table II's fingertips.
    v["initial"]["object"]["x_m"] = serde_json::json!(0.01);
    v["initial"]["object"]["y_m"] = serde_json::json!(0.06);
    v["duration_secs"] = serde_json::json!(duration_secs);
    Scenario::from_json(&v.to_string()).expect("scenario")
}

/// The largest `|d_i − r|` at the built (not yet projected) initial state.
fn largest_gap(built: &BuiltScenario) -> f64 {
    let mut data = Data::default();
    let m = &built.model;
    kinematics_and_contact(
        m,
        &built.initial.x[..m.n_dof()],
        &[0.0; MAX_DOF],
        &RollingAnchors::default(),
        &mut data,
    );
    let r = m.tip_radius_m();
    (0..2)
        .map(|i| (data.contact.frames[i].center_distance_m - r).abs())
        .fold(0.0, f64::max)
}

#[test]
fn auto_placement_closes_both_gaps_for_many_seeds() {
    let mut worst = 0.0_f64;
    let mut worst_shift = 0.0_f64;
    for seed in 0..40 {
        for roughness in [0.0, 0.3, 0.6, 0.9] {
            let built = random_scenario(seed, roughness, 0.01)
                .build()
                .expect("placement succeeds");
            let gap = largest_gap(&built);
            assert!(gap <= 1e-12, "seed {seed} ρ {roughness}: gap {gap:e} m");
            worst = worst.max(gap);
            // The projection of `start` then has nothing left to do.
            let sim = built.start().expect("start");
            let a = sim.initial_adjustment();
            let shift = a.object_shift_m.norm() + a.object_rotation_rad.abs() * 0.02;
            assert!(
                shift <= 1e-12,
                "seed {seed}: the projection moves by {shift:e} m"
            );
            worst_shift = worst_shift.max(shift);
            // The normal constraints' residuals after the projection.
            let e = sim.data().contact.position_residual_m;
            assert!(e[0].abs().max(e[1].abs()) <= 1e-12, "seed {seed}: {e:?}");
        }
    }
    println!("largest gap after placement {worst:e} m, largest projection {worst_shift:e} m");
}

#[test]
fn placement_centres_the_contacts_on_the_tips() {
    // Both equations are solved, not only the gap: φ_ti = 0 leaves ±90° of rolling room.
    for seed in 0..10 {
        let sim = random_scenario(seed, 0.5, 0.01)
            .build()
            .and_then(BuiltScenario::start)
            .expect("start");
        for f in sim.data().contact.frames {
            assert!(
                f.phi_t_rad.abs() <= 1e-12,
                "seed {seed}: φ_t {}",
                f.phi_t_rad
            );
        }
    }
}

/// The status of a 5 s run of the random shape `seed` under the shaping law with γs = 140°
/// (fig3's, close to the finger shaping the placement gives).
fn shaping_status(seed: u64, roughness: f64) -> String {
    let mut sc = random_scenario(seed, roughness, 5.0);
    let ControllerConfig::Shaping(s) = &mut sc.controller else {
        unreachable!("fig7 is a shaping preset")
    };
    s.gamma_s_deg = Some(140.0);
    let mut sim = sc.build().and_then(BuiltScenario::start).expect("start");
    sim.advance(f64::INFINITY, &mut |_| {}).key().to_owned()
}

#[test]
fn shaping_controller_holds_random_shapes() {
    // Over 30 seeds, measured 26 held at roughness 0.3 (the other 4 roll a contact off its
    // fingertip while the controller settles) and 30 at roughness 0.1; at least 24 and 28 must.
    for (roughness, at_least) in [(0.1, 28), (0.3, 24)] {
        let held: Vec<u64> = (0..30)
            .filter(|&seed| shaping_status(seed, roughness) == "finished")
            .collect();
        println!("roughness {roughness}: held {} of 30: {held:?}", held.len());
        assert!(
            held.len() >= at_least,
            "roughness {roughness}: held {held:?}"
        );
    }
}
