//! The cheap run end is the long one bit for bit: every preset, and perturbed scenarios that stop
//! early (slip, a large tactile sensor error, an unhealthy start), record warnings, use smooth
//! shapes (whose contact searches start from warm starts), sensor noise or RK4.

use super::RunEnd;
use crate::columns::ColumnTable;
use crate::scenario::{Scenario, presets};
use crate::simulation::{Simulation, Status};

/// A preset with some fields replaced (`(JSON pointer, value)`); `None` to remove the field.
fn perturbed(preset: &str, changes: &[(&str, Option<serde_json::Value>)]) -> Scenario {
    let base = presets::get(preset).expect("preset");
    let mut v: serde_json::Value = serde_json::from_str(&base.to_json_pretty()).expect("JSON");
    for (pointer, value) in changes {
        let (parent, key) = pointer.rsplit_once('/').expect("a pointer");
        let object = v
            .pointer_mut(parent)
            .and_then(serde_json::Value::as_object_mut)
            .unwrap_or_else(|| panic!("{pointer} in {preset}"));
        match value {
            Some(value) => object.insert(key.to_owned(), value.clone()),
            None => object.remove(key),
        };
    }
    Scenario::from_json(&v.to_string()).expect("a valid scenario")
}

fn start(scenario: &Scenario) -> Simulation {
    scenario
        .build()
        .and_then(crate::scenario::BuiltScenario::start)
        .expect("starts")
}

/// A row's value columns (what `grasplab sweep` writes), as bits.
fn row_bits(table: &ColumnTable, end: &RunEnd) -> Vec<u64> {
    let mut values = Vec::new();
    match &end.last {
        Some(o) => table.sample_values(o, &mut values),
        None => values.resize(table.samples().len(), f64::NAN),
    }
    table.run_values(&end.checks, &mut values);
    values.into_iter().map(f64::to_bits).collect()
}

/// Runs `scenario` both ways and requires the same row bit for bit; returns the status and the
/// warnings.
fn check(label: &str, scenario: &Scenario) -> (Status, u64) {
    let (mut long, mut cheap) = (start(scenario), start(scenario));
    let expected = RunEnd::observing_every_sample(&mut long);
    let got = RunEnd::run(&mut cheap);
    assert_eq!(got.status, expected.status, "{label}: status");
    assert_eq!(
        cheap.events().warnings(),
        long.events().warnings(),
        "{label}: warnings"
    );
    assert!(expected.last.is_some(), "{label}: a sample");
    let table = ColumnTable::new(scenario.hand.fingers.each_ref().map(|f| f.links.len()));
    assert_eq!(
        row_bits(&table, &got),
        row_bits(&table, &expected),
        "{label}: the row's values"
    );
    // Every field of the last sample, the ones no column shows too (Debug prints each f64
    // exactly).
    assert_eq!(
        format!("{:?}", got.last),
        format!("{:?}", expected.last),
        "{label}: the last sample"
    );
    for (a, b) in [
        (
            got.checks.energy_balance_rel_err,
            expected.checks.energy_balance_rel_err,
        ),
        (
            got.checks.max_position_residual_m,
            expected.checks.max_position_residual_m,
        ),
        (
            got.checks.max_velocity_residual_m_per_s,
            expected.checks.max_velocity_residual_m_per_s,
        ),
    ] {
        assert_eq!(a.to_bits(), b.to_bits(), "{label}: the checks");
    }
    // The run itself is unchanged: same end state.
    assert_eq!(cheap.state(), long.state(), "{label}: the final state");
    (got.status, cheap.events().warnings())
}

#[test]
fn every_preset_gives_the_same_row_both_ways() {
    for name in presets::names() {
        check(name, &presets::get(name).expect("preset"));
    }
}

#[test]
fn perturbed_scenarios_give_the_same_row_both_ways() {
    use serde_json::json;
    let short = |s: f64| ("/duration_secs", Some(json!(s)));
    let slipping = perturbed(
        "fig7_shaping_90",
        &[("/friction_coefficient", Some(json!(0.05)))],
    );
    let (status, _) = check("fig7, slipping (stops)", &slipping);
    assert!(matches!(status, Status::Stopped { .. }), "{status:?}");

    let unhealthy_start = perturbed(
        "fig7_shaping_90",
        &[("/friction_coefficient", Some(json!(1e-6)))],
    );
    let (status, _) = check("fig7, slipping from the start", &unhealthy_start);
    assert!(
        matches!(status, Status::Stopped { time_secs, .. } if time_secs == 0.0),
        "{status:?}"
    );

    let slip_recorded = perturbed(
        "fig7_shaping_90",
        &[
            ("/friction_coefficient", Some(json!(0.05))),
            ("/health", Some(json!({ "slipping": "record" }))),
            short(1.0),
        ],
    );
    let (_, warnings) = check("fig7, slipping recorded", &slip_recorded);
    assert!(warnings > 0, "slipping is recorded");

    let large_error = perturbed(
        "fig4_tactile",
        &[("/controller/sensor/angle_error_deg", Some(json!([25, -25])))],
    );
    let (status, _) = check("tactile, 25° sensor error (stops)", &large_error);
    assert!(matches!(status, Status::Stopped { .. }), "{status:?}");

    let noisy = perturbed(
        "fig4_tactile",
        &[
            ("/controller/sensor/noise_std_deg", Some(json!(2))),
            short(1.0),
        ],
    );
    check("tactile, sensor noise", &noisy);

    let ellipse = perturbed(
        "fig7_shaping_90",
        &[
            (
                "/object/shape",
                Some(
                    json!({ "type": "ellipse", "semi_axis_x_m": 0.0108, "semi_axis_y_m": 0.0115 }),
                ),
            ),
            ("/initial/object/x_m", Some(json!(0.0086))),
            short(1.0),
        ],
    );
    check("fig7, ellipse", &ellipse);

    let superellipse = perturbed(
        "fig5_estimator",
        &[
            (
                "/object/shape",
                Some(
                    json!({ "type": "superellipse", "a_m": 0.0108, "b_m": 0.0108, "exponent": 3 }),
                ),
            ),
            ("/initial/object/x_m", Some(json!(0.0086))),
            short(1.0),
        ],
    );
    check("estimator, superellipse", &superellipse);

    let rk4 = perturbed(
        "fig6_shaping_0",
        &[
            (
                "/integrator",
                Some(json!({ "method": "rk4", "dt_secs": 1e-4 })),
            ),
            short(0.5),
        ],
    );
    check("fig6, RK4", &rk4);
}
