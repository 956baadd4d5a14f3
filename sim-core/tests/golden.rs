//! Every preset's status and trajectory hash, pinned. The hash is FNV-1a over every sample's
//! state (sim-core's `TrajectoryHash`, the `trajectory_hash` of `grasplab run --json`), so a
//! change of any bit of any preset's trajectory fails here. After an intended change of the
//! numerics, update the table from the failure message, and say why in the commit.

use sim_core::hash::TrajectoryHash;
use sim_core::scenario::presets;

/// `(preset, status, trajectory hash)`, as `grasplab run PRESET --json` gives them.
const GOLDEN: [(&str, &str, &str); 7] = [
    ("fig3_shaping_140", "finished", "e63b6e4670d4b35e"),
    ("fig4_tactile", "finished", "64112f9f85ed5808"),
    ("fig5_estimator", "finished", "e5c473548439795e"),
    ("fig6_shaping_0", "finished", "23ed28abd036c6a4"),
    ("fig7_shaping_90", "finished", "4163fe7d63546a76"),
    (
        "fig14_tactile_error_5deg",
        "contact_off_fingertip",
        "6df4e6fc5f97106f",
    ),
    (
        "tactile_error_1deg",
        "contact_off_fingertip",
        "da769447009c981d",
    ),
];

#[test]
fn every_preset_keeps_its_status_and_trajectory_hash() {
    let names: Vec<&str> = GOLDEN.iter().map(|g| g.0).collect();
    assert_eq!(names, presets::names(), "the table lists every preset");
    let mut got = Vec::new();
    for (name, _, _) in GOLDEN {
        let mut sim = presets::get(name)
            .expect("preset")
            .build()
            .and_then(sim_core::scenario::BuiltScenario::start)
            .expect("start");
        let mut hash = TrajectoryHash::new();
        let status = sim.advance(f64::INFINITY, &mut |v| hash.add_sample(v));
        got.push((name, status.key(), format!("{:016x}", hash.finish())));
    }
    let want: Vec<(&str, &str, String)> = GOLDEN
        .iter()
        .map(|(n, s, h)| (*n, *s, (*h).to_owned()))
        .collect();
    assert_eq!(got, want, "status and hash of every preset");
}
