//! The paper's simulated figures as built-in scenarios (Tables I–II, the half-disk of `paper.rs`, `kv` = 0.006, `f_d` = 4, `γ_i` = 0.001, samples every 1 ms); each is also the file `scenarios/NAME.json`.
//!
//! Durations: 5 s for the shaping cases (they settle within about 2 s), for \[24\] without error
//! and for \[23\] (both settle within about 1 s), and for \[24\] with ±5° (it leaves the fingertip
//! at about 1.6 s); 10 s for \[24\] with ±1°, which drifts slowly and leaves the fingertip at
//! about 8 s.
//!
//! Integrators (docs/performance.md, the error-versus-work study): DOPRI5 switching to RODAS4 once
//! the grasp settles (`dopri5_rodas4`) for Figs. 3, 4, 5 and 7, at the tolerance at which the
//! final pose and the sampled trajectory stay as close to an rtol-1e-13 run as with DOPRI5 at
//! rtol 1e-8 (rtol 1e-8 for Figs. 4 and 5, 1e-9 for Figs. 3 and 7; atol = rtol/100). DOPRI5 at
//! rtol 1e-8, atol 1e-10 for the rest: Fig. 6 (switching took 9 % fewer evaluations but 12 %
//! more instructions) and the two runs that leave the fingertip before DOPRI5's step is held by
//! stability.

use crate::paper;

use super::{
    ControllerConfig, Dopri5Config, EditorSchema, EstimatorConfig, FingerConfig, FingerStart,
    HalfDiskConfig, HandConfig, InitialConfig, IntegratorConfig, LinkConfig, ObjectConfig,
    ObjectStart, PerFinger, Scenario, SensorConfig, ShapeConfig, ShapingConfig, TactileConfig,
};

/// The preset names, in the paper's figure order.
const NAMES: [&str; 7] = [
    "fig3_shaping_140",
    "fig4_tactile",
    "fig5_estimator",
    "fig6_shaping_0",
    "fig7_shaping_90",
    "fig14_tactile_error_5deg",
    "tactile_error_1deg",
];

/// The names of the presets.
pub fn names() -> &'static [&'static str] {
    &NAMES
}

/// The preset called `name`, if there is one.
pub fn get(name: &str) -> Option<Scenario> {
    let shaping = |gamma_deg: f64| {
        ControllerConfig::Shaping(ShapingConfig {
            kv: PerFinger::Both(paper::KV),
            f_d_n: paper::F_D_N,
            gamma_s_deg: Some(gamma_deg),
            gamma_s: None,
        })
    };
    let tactile = |e1: f64, e2: f64| {
        ControllerConfig::Tactile(TactileConfig {
            kv: PerFinger::Both(paper::KV),
            f_d_n: paper::F_D_N,
            sensor: SensorConfig {
                angle_error_deg: [e1, e2],
                ..SensorConfig::default()
            },
        })
    };
    let (description, controller, duration_secs, integrator) = match name {
        "fig3_shaping_140" => (
            "Fig. 3: the proposed controller with γs = 140°, close to the initial finger shaping.",
            shaping(140.0),
            5.0,
            switching(1e-9, 1e-11),
        ),
        "fig4_tactile" => (
            "Fig. 4: the tactile controller [24] with exact contact directions.",
            tactile(0.0, 0.0),
            5.0,
            switching(1e-8, 1e-10),
        ),
        "fig5_estimator" => (
            "Fig. 5 and Fig. 16: the controller [23] with its tangential-force estimator \
             (γ_i = 0.001); the grasping force settles near 7.78 N instead of f_d = 4 N.",
            ControllerConfig::Estimator(EstimatorConfig {
                kv: PerFinger::Both(paper::KV),
                f_d_n: paper::F_D_N,
                gain: PerFinger::Both(paper::ESTIMATOR_GAIN),
            }),
            5.0,
            switching(1e-8, 1e-10),
        ),
        "fig6_shaping_0" => (
            "Fig. 6: the proposed controller with γs = 0°, fingers almost parallel (φ0 = −14.19°).",
            shaping(0.0),
            5.0,
            dopri5(1e-8, 1e-10),
        ),
        "fig7_shaping_90" => (
            "Fig. 7 (time responses in Figs. 8–13): the proposed controller with γs = 90°, \
             fingers almost perpendicular (φ0 = −1.25°).",
            shaping(90.0),
            5.0,
            switching(1e-9, 1e-11),
        ),
        "fig14_tactile_error_5deg" => (
            "Figs. 14–15: the tactile controller [24] with contact-direction errors of +5° \
             (finger 1) and −5° (finger 2); unstable.",
            tactile(5.0, -5.0),
            5.0,
            dopri5(1e-8, 1e-10),
        ),
        "tactile_error_1deg" => (
            "Section IV: the tactile controller [24] with errors of +1° and −1°; even these \
             lead to instability (a slow drift until the contact leaves the fingertip).",
            tactile(1.0, -1.0),
            10.0,
            dopri5(1e-8, 1e-10),
        ),
        _ => return None,
    };
    let mut scenario = paper_scenario(name, description, controller, duration_secs);
    scenario.integrator = integrator;
    Some(scenario)
}

/// DOPRI5 at these tolerances.
fn dopri5(rtol: f64, atol: f64) -> IntegratorConfig {
    IntegratorConfig::Dopri5(tolerances(rtol, atol))
}

/// DOPRI5 switching to RODAS4 ([`crate::integrate::Dopri5Rodas4`]) at these tolerances.
fn switching(rtol: f64, atol: f64) -> IntegratorConfig {
    IntegratorConfig::Dopri5Rodas4(tolerances(rtol, atol))
}

fn tolerances(rtol: f64, atol: f64) -> Dopri5Config {
    Dopri5Config {
        rtol,
        atol,
        h_init_secs: None,
        h_max_secs: None,
        max_steps: None,
    }
}

/// A Table I finger at `base_m`.
fn table_i_finger(base_m: [f64; 2]) -> FingerConfig {
    FingerConfig {
        base_m,
        links: (0..3)
            .map(|j| LinkConfig {
                length_m: paper::LINK_LENGTHS_M[j],
                mass_kg: paper::LINK_MASSES_KG[j],
                inertia_kg_m2: paper::LINK_INERTIAS_KG_M2[j],
                com_from_joint_m: None,
            })
            .collect(),
    }
}

/// The paper's hand, object and Table II pose under `controller`.
fn paper_scenario(
    name: &str,
    description: &str,
    controller: ControllerConfig,
    duration_secs: f64,
) -> Scenario {
    let base = |i: usize| [paper::FINGER_BASES_M[i].x, paper::FINGER_BASES_M[i].y];
    let start = |i: usize| FingerStart {
        q_deg: Some(paper::TABLE_II_Q_DEG[i].to_vec()),
        q_rad: None,
        qdot_rad_per_s: None,
    };
    Scenario {
        schema: EditorSchema,
        name: name.to_owned(),
        description: Some(description.to_owned()),
        hand: HandConfig {
            fingers: [table_i_finger(base(0)), table_i_finger(base(1))],
            tip_radius_m: paper::TIP_RADIUS_M,
        },
        object: ObjectConfig {
            mass_kg: Some(paper::OBJECT_MASS_KG),
            inertia_kg_m2: Some(paper::OBJECT_INERTIA_KG_M2),
            mass_from_density_kg_per_m2: None,
            shape: ShapeConfig::HalfDisk(HalfDiskConfig {
                radius_m: paper::half_disk_radius_m(),
                fillet_radius_m: None,
            }),
        },
        initial: InitialConfig {
            fingers: [start(0), start(1)],
            object: ObjectStart {
                x_m: paper::object_x_m(),
                y_m: paper::TABLE_II_OBJECT[1],
                theta_deg: Some(paper::TABLE_II_OBJECT[2]),
                theta_rad: None,
                x_dot_m_per_s: None,
                y_dot_m_per_s: None,
                theta_dot_rad_per_s: None,
            },
            placement: None,
        },
        controller,
        duration_secs,
        integrator: dopri5(1e-8, 1e-10),
        sample_interval_secs: 1e-3,
        friction_coefficient: None,
        max_initial_gap_m: None,
        stabilization_omega_rad_per_s: None,
        health: std::collections::BTreeMap::new(),
    }
}
