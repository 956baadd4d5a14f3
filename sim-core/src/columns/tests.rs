use super::*;
use crate::control::{ControlLaw, ShapingController};
use crate::math::deg_to_rad;
use crate::observe::{ChecksTracker, Observables, RunChecks};
use crate::paper;
use crate::simulation::{RunOptions, Simulation};
use std::sync::Arc;

/// Samples of the paper's Fig. 7 run (γs = 90°) for `duration_secs`.
fn fig7_samples(duration_secs: f64) -> Vec<Observables> {
    let model = Arc::new(paper::model().expect("paper model"));
    let law = ControlLaw::Shaping(ShapingController::constant(
        [paper::KV; 2],
        paper::F_D_N,
        deg_to_rad(90.0),
    ));
    let options = RunOptions {
        duration_secs,
        sample_interval_secs: 1e-2,
        ..RunOptions::default()
    };
    let mut sim =
        Simulation::new(model, Box::new(law), paper::table_ii_state(), options).expect("start");
    sim.run_to_end(Observables::from_view).1
}

#[test]
fn the_papers_hand_has_these_columns_key_by_key() {
    let table = ColumnTable::new([3, 3]);
    let keys: Vec<&str> = table.samples().iter().map(|c| c.key.as_str()).collect();
    let expected = "t_s,q_1_1_rad,q_1_2_rad,q_1_3_rad,q_2_1_rad,q_2_2_rad,q_2_3_rad,\
        qdot_1_1_rad_per_s,qdot_1_2_rad_per_s,qdot_1_3_rad_per_s,qdot_2_1_rad_per_s,\
        qdot_2_2_rad_per_s,qdot_2_3_rad_per_s,x_o_m,y_o_m,theta_o_rad,xdot_o_m_per_s,\
        ydot_o_m_per_s,thetadot_o_rad_per_s,f_1_n,f_2_n,lambda_1_n,lambda_2_n,f_c_1_n,\
        f_c_2_n,f_d_n,delta_f_1_n,delta_f_2_n,delta_lambda_1_n,delta_lambda_2_n,delta_n_1_n,\
        delta_n_2_n,s_n_n_m,phi_f_1_rad,phi_f_2_rad,phi_f_geometric_1_rad,\
        phi_f_geometric_2_rad,alpha_rad,phi0_rad,phi_rad,gamma_s_rad,\
        phi2_minus_phi1_rad,phi0_plus_gamma_s_rad,phi_t_1_rad,phi_t_2_rad,\
        interaction_length_m,tip_distance_m,line_angle_rad,v_j,w_w,dissipated_j,\
        kinetic_energy_j,actuator_work_j,friction_needed_1,friction_needed_2,\
        position_residual_m,velocity_residual_m_per_s";
    assert_eq!(keys.join(","), expected);
    let run: Vec<&str> = table.run_wide().iter().map(|c| c.key.as_str()).collect();
    assert_eq!(
        run,
        [
            "max_position_residual_m",
            "max_velocity_residual_m_per_s",
            "energy_balance_rel_err"
        ]
    );
    assert_eq!(column_names([3, 3]), keys);
}

#[test]
fn every_key_follows_the_scheme_and_is_unique() {
    for n_joints in [[3, 3], [4, 2], [1, 6]] {
        let table = ColumnTable::new(n_joints);
        let mut seen = std::collections::BTreeSet::new();
        for c in table.samples().iter().chain(table.run_wide()) {
            assert!(seen.insert(c.key.clone()), "{} twice", c.key);
            let mut parts = vec![c.quantity.name.to_owned()];
            parts.extend(
                [c.finger, c.joint]
                    .into_iter()
                    .flatten()
                    .map(|i| i.to_string()),
            );
            parts.push(c.quantity.unit.suffix().to_owned());
            let expected = parts.join("_");
            let expected = expected.trim_end_matches('_');
            assert_eq!(c.key, expected);
            assert!(
                c.key
                    .bytes()
                    .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_'),
                "{} is not snake_case",
                c.key
            );
            match c.quantity.indexing {
                Indexing::Scalar => assert_eq!((c.finger, c.joint), (None, None)),
                Indexing::PerFinger => assert!(c.finger.is_some() && c.joint.is_none()),
                Indexing::PerJoint => {
                    let (i, k) = (c.finger.expect("finger"), c.joint.expect("joint"));
                    assert!(k <= n_joints[i - 1], "{}", c.key);
                }
            }
        }
        // Per-joint columns follow the model: as many as each finger has joints.
        assert_eq!(table.keys_of("q").len(), n_joints[0] + n_joints[1]);
    }
}

#[test]
fn the_columns_are_the_rows_transposed_bit_for_bit() {
    let samples = fig7_samples(0.05);
    let table = ColumnTable::new([3, 3]);
    let columns = table.sample_columns(&samples);
    let n = samples.len();
    assert!(n > 1);
    assert_eq!(columns.len(), table.samples().len() * n);
    let mut row = Vec::new();
    for (r, o) in samples.iter().enumerate() {
        row.clear();
        table.sample_values(o, &mut row);
        for (c, v) in row.iter().enumerate() {
            assert_eq!(
                columns[c * n + r].to_bits(),
                v.to_bits(),
                "column {c}, sample {r}"
            );
        }
    }
    assert!(table.sample_columns(&[]).is_empty());
}

#[test]
fn a_row_carries_every_value_and_gives_the_sample_back_bit_for_bit() {
    let samples = fig7_samples(0.05);
    let o = samples.last().expect("samples");
    let table = ColumnTable::new([3, 3]);
    let mut values = Vec::new();
    table.sample_values(o, &mut values);
    assert_eq!(values.len(), table.samples().len());
    let at = |key: &str| values[table.sample_column(key).expect(key).0];
    assert_eq!(at("t_s"), o.t_secs);
    assert_eq!(at("q_2_3_rad"), o.q_rad[1][2]);
    assert_eq!(at("qdot_1_2_rad_per_s"), o.qdot_rad_per_s[0][1]);
    assert_eq!(at("theta_o_rad"), o.object_pose[2]);
    assert_eq!(at("f_c_2_n"), o.contact_force_n[1]);
    assert_eq!(at("f_d_n"), paper::F_D_N);
    assert_eq!(at("s_n_n_m"), o.s_n_n_m);
    assert_eq!(at("phi0_plus_gamma_s_rad"), o.phi0_rad + deg_to_rad(90.0));
    assert_eq!(at("friction_needed_2"), o.friction_needed[1]);
    assert_eq!(
        at("velocity_residual_m_per_s"),
        o.max_velocity_residual_m_per_s
    );

    let back = table.sample_of(&values).expect("a whole row");
    let mut again = Vec::new();
    table.sample_values(&back, &mut again);
    assert_eq!(
        again.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        values.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
    assert!(back.tip_m[0].x.is_nan(), "no column, so unknown");
    assert!(table.sample_of(&values[1..]).is_none());
    assert!(ColumnTable::new([3, 2]).sample_of(&values).is_none());
}

#[test]
fn run_wide_values_are_the_checks_and_the_tracker_agrees_with_the_batch() {
    let samples = fig7_samples(0.3);
    let mut tracker = ChecksTracker::default();
    for o in &samples {
        tracker.add(o);
    }
    let checks = RunChecks::from_samples(&samples);
    assert_eq!(tracker.checks(), checks);
    let largest = samples
        .iter()
        .fold(0.0_f64, |m, o| m.max(o.max_position_residual_m));
    assert_eq!(checks.max_position_residual_m, largest);
    let table = ColumnTable::new([3, 3]);
    let mut values = Vec::new();
    table.run_values(&checks, &mut values);
    assert_eq!(
        values,
        [
            checks.max_position_residual_m,
            checks.max_velocity_residual_m_per_s,
            checks.energy_balance_rel_err
        ]
    );
    assert!(
        ChecksTracker::default()
            .checks()
            .energy_balance_rel_err
            .is_nan()
    );
}

#[test]
fn every_plotted_quantity_is_in_one_panel_of_one_unit() {
    for q in QUANTITIES {
        match q.scope {
            Scope::Sample if q.name != "t" => {
                let id = q.panel.unwrap_or_else(|| panic!("{} has no panel", q.name));
                assert!(panel_of(id).is_some(), "{}: no panel {id}", q.name);
            }
            _ => assert!(q.panel.is_none(), "{}", q.name),
        }
    }
    for p in PANELS {
        let unit = p.unit();
        let all: Vec<_> = p.series().chain(p.reference_quantities()).collect();
        assert!(p.series().next().is_some(), "{} plots nothing", p.id);
        assert_eq!(
            all.len(),
            p.series().count() + p.references.len(),
            "{}",
            p.id
        );
        for q in all {
            assert_eq!(q.unit, unit, "{} in {}", q.name, p.id);
        }
    }
    let mut ids: Vec<_> = PANELS.iter().map(|p| p.id).collect();
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids.len(), PANELS.len());
    for f in FIGURES {
        assert_eq!(f.panel_list().count(), f.panels.len(), "{}", f.id);
    }
}

#[test]
fn the_document_lists_each_column_with_its_unit_and_panel() {
    let doc = ColumnTable::new([3, 3]).document();
    let json = serde_json::to_value(&doc).expect("json");
    let columns = json["columns"].as_array().expect("columns");
    assert_eq!(columns.len(), column_names([3, 3]).len());
    let theta = columns
        .iter()
        .find(|c| c["key"] == "theta_o_rad")
        .expect("theta_o");
    assert_eq!(theta["unit"], "radian");
    assert_eq!(theta["display_unit"], "deg");
    assert_eq!(theta["panel"], "object_orientation");
    let force = json["panels"]
        .as_array()
        .expect("panels")
        .iter()
        .find(|p| p["id"] == "grasping_force")
        .expect("grasping_force");
    assert_eq!(force["series"], serde_json::json!(["f_c_1_n", "f_c_2_n"]));
    assert_eq!(force["references"], serde_json::json!(["f_d_n"]));
    assert_eq!(json["run_wide"][0]["scope"], "run");
}

#[test]
fn old_keys_map_to_current_ones() {
    let current = column_names([3, 3]);
    let old = "t_s,q1_1_rad,q1_2_rad,q1_3_rad,q2_1_rad,q2_2_rad,q2_3_rad,\
        qdot1_1_rad_per_s,qdot1_2_rad_per_s,qdot1_3_rad_per_s,qdot2_1_rad_per_s,\
        qdot2_2_rad_per_s,qdot2_3_rad_per_s,x_o_m,y_o_m,theta_o_rad,xdot_o_m_per_s,\
        ydot_o_m_per_s,thetadot_o_rad_per_s,f_1_n,f_2_n,lambda_1_n,lambda_2_n,f_c_1_n,\
        f_c_2_n,delta_f_1_n,delta_f_2_n,delta_lambda_1_n,delta_lambda_2_n,delta_n_1_n,\
        delta_n_2_n,s_n_nm,phi_f_1_rad,phi_f_2_rad,phi_f_geometric_1_rad,\
        phi_f_geometric_2_rad,alpha_rad,phi0_rad,phi_rad,gamma_s_rad,\
        phi2_minus_phi1_rad,phi_t_1_rad,phi_t_2_rad,interaction_length_m,\
        tip_distance_m,line_angle_rad,v_j,w_w,dissipated_j,kinetic_energy_j,\
        actuator_work_j,friction_needed_1_1,friction_needed_2_1,\
        max_position_residual_m,max_velocity_residual_m_per_s";
    for key in old.split(',') {
        let new = current_sample_key(key);
        assert!(current.contains(&new.key), "{key} → {}", new.key);
        assert_eq!(new.factor, 1.0);
    }
    let table = ColumnTable::new([3, 3]);
    for key in [
        "end_time_s",
        "f_c1_n",
        "f_c2_n",
        "alpha_deg",
        "phi0_deg",
        "phi_deg",
        "phi2_minus_phi1_deg",
        "tip_distance_m",
        "interaction_length_m",
        "x_o_m",
        "y_o_m",
        "theta_o_deg",
        "max_position_residual_m",
    ] {
        let new = current_sweep_key(key);
        let known = table.sample_column(&new.key).is_some()
            || table.run_wide().iter().any(|c| c.key == new.key);
        assert!(known, "{key} → {}", new.key);
        let degrees = key.ends_with("_deg");
        assert_eq!(new.factor == 1.0, !degrees, "{key}");
    }
}
