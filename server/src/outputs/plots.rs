//! The paper's figures built from run records: poses at the start and end (Figs. 3–7) and the time responses (Figs. 8–16), as plain figure data for `grasplab-figures`.

use grasplab_figures::{LineStyle, Panel, PoseFigure, Series, Shape2d, ShapeKind, TimeFigure};
use sim_core::math::{Vec2, rad_to_deg};
use sim_core::observe::{Observables, Scene};

use crate::outputs::record::RunRecord;

/// Metres of arrow per newton of contact force in pose figures (and Rerun scenes).
pub const FORCE_SCALE_M_PER_N: f64 = 0.002;

fn xy(v: Vec2) -> (f64, f64) {
    (v.x, v.y)
}

/// The shapes of one scene, in one colour and dash.
fn scene_shapes(scene: &Scene, label: &str, style: LineStyle, forces: bool) -> Vec<Shape2d> {
    let mut shapes = vec![Shape2d {
        label: Some(format!("object ({label})")),
        kind: ShapeKind::Polyline {
            points: scene.contour_m.iter().copied().map(xy).collect(),
            closed: true,
        },
        style,
    }];
    for (i, joints) in scene.finger_joints_m.iter().enumerate() {
        shapes.push(Shape2d {
            label: (i == 0).then(|| format!("fingers ({label})")),
            kind: ShapeKind::Polyline {
                points: joints.iter().copied().map(xy).collect(),
                closed: false,
            },
            style,
        });
        shapes.push(Shape2d {
            label: None,
            kind: ShapeKind::Points {
                points: joints[..joints.len() - 1].iter().copied().map(xy).collect(),
            },
            style,
        });
        if let Some(tip) = joints.last() {
            shapes.push(Shape2d {
                label: None,
                kind: ShapeKind::Circle {
                    centre: xy(*tip),
                    radius: scene.tip_radius_m,
                },
                style,
            });
        }
    }
    shapes.push(Shape2d {
        label: None,
        kind: ShapeKind::Points {
            points: scene.contact_points_m.iter().copied().map(xy).collect(),
        },
        style,
    });
    if forces {
        for (i, (p, f)) in scene
            .contact_points_m
            .iter()
            .zip(&scene.contact_forces_n)
            .enumerate()
        {
            shapes.push(Shape2d {
                label: (i == 0)
                    .then(|| format!("contact forces ({} mm/N)", FORCE_SCALE_M_PER_N * 1e3)),
                // The force on the object points into it; draw it arriving at the contact.
                kind: ShapeKind::Arrow {
                    from: xy(*p - *f * FORCE_SCALE_M_PER_N),
                    to: xy(*p),
                },
                style: LineStyle::solid(style.colour + 2),
            });
        }
    }
    shapes
}

/// Poses at the start (dashed) and at the end (solid), as in Figs. 3–7.
pub fn pose_figure(title: &str, record: &RunRecord) -> Option<PoseFigure> {
    let (start, end) = record.scenes.as_ref()?;
    let mut shapes = scene_shapes(
        start,
        &format!("t = {:.0} s", start.t_secs),
        LineStyle::dashed(0),
        false,
    );
    shapes.extend(scene_shapes(
        end,
        &format!("t = {:.2} s", end.t_secs),
        LineStyle::solid(1),
        true,
    ));
    Some(PoseFigure {
        title: title.to_owned(),
        x_label: "x (m)".into(),
        y_label: "y (m)".into(),
        shapes,
    })
}

fn series(
    label: &str,
    colour: usize,
    samples: &[Observables],
    f: impl Fn(&Observables) -> f64,
) -> Series {
    Series {
        label: label.to_owned(),
        points: samples.iter().map(|o| (o.t_secs, f(o))).collect(),
        style: LineStyle::solid(colour),
    }
}

fn panel(title: &str, y_label: &str, series: Vec<Series>) -> Panel {
    Panel {
        title: title.to_owned(),
        x_label: "t (s)".into(),
        y_label: y_label.to_owned(),
        series,
        reference_lines: Vec::new(),
    }
}

/// Fig. 8: joint angular velocities.
pub fn joint_velocities(record: &RunRecord, title: &str) -> TimeFigure {
    let s = &record.samples;
    let mut all = Vec::new();
    for i in 0..2 {
        for k in 0..record.n_joints[i] {
            all.push(series(
                &format!("q̇{}{}", i + 1, k + 1),
                all.len(),
                s,
                move |o| o.qdot_rad_per_s[i][k],
            ));
        }
    }
    TimeFigure {
        title: title.to_owned(),
        panels: vec![panel("", "q̇ (rad/s)", all)],
    }
}

/// Fig. 9: object translational and angular velocities.
pub fn object_velocities(record: &RunRecord, title: &str) -> TimeFigure {
    let s = &record.samples;
    TimeFigure {
        title: title.to_owned(),
        panels: vec![
            panel(
                "translational",
                "velocity (m/s)",
                vec![
                    series("ẋ_o", 0, s, |o| o.object_velocity[0]),
                    series("ẏ_o", 1, s, |o| o.object_velocity[1]),
                ],
            ),
            panel(
                "angular",
                "θ̇_o (rad/s)",
                vec![series("θ̇_o", 2, s, |o| o.object_velocity[2])],
            ),
        ],
    }
}

/// Fig. 10: force errors `Δf_i`, `Δλ_i`, `ΔN_i` (eqs. 14–16).
pub fn force_errors(record: &RunRecord, title: &str) -> TimeFigure {
    let s = &record.samples;
    let two = |name: &str, f: fn(&Observables) -> [f64; 2]| {
        vec![
            series(&format!("{name}1"), 0, s, move |o| f(o)[0]),
            series(&format!("{name}2"), 1, s, move |o| f(o)[1]),
        ]
    };
    TimeFigure {
        title: title.to_owned(),
        panels: vec![
            panel(
                "(a) normal force error",
                "Δf (N)",
                two("Δf", |o| o.delta_f_n),
            ),
            panel(
                "(b) tangential force error",
                "Δλ (N)",
                two("Δλ", |o| o.delta_lambda_n),
            ),
            panel("(c) ΔN", "ΔN (N)", two("ΔN", |o| o.delta_n_n)),
        ],
    }
}

/// Figs. 11 and 16: the grasping forces `f_ci` with a reference value.
pub fn grasping_force(record: &RunRecord, title: &str, reference: (String, f64)) -> TimeFigure {
    let s = &record.samples;
    let mut p = panel(
        "",
        "f_c (N)",
        vec![
            series("f_c1", 0, s, |o| o.contact_force_n[0]),
            series("f_c2", 1, s, |o| o.contact_force_n[1]),
        ],
    );
    p.reference_lines.push(reference);
    TimeFigure {
        title: title.to_owned(),
        panels: vec![p],
    }
}

/// Fig. 12: the force angles, as the forces give them (`atan(λ_i/f_i)`, eq. 21) and as the
/// geometry gives them (`φ_f1 = α + φ0`, `φ_f2 = α − φ0`, eq. 1); both converge to `±φ0`.
pub fn force_angles(record: &RunRecord, title: &str) -> TimeFigure {
    let s = &record.samples;
    TimeFigure {
        title: title.to_owned(),
        panels: vec![
            panel(
                "(a) from the contact forces, atan(λ_i / f_i) (eq. 21)",
                "angle (deg)",
                vec![
                    series("atan(λ1/f1)", 0, s, |o| rad_to_deg(o.force_angle_rad[0])),
                    series("atan(λ2/f2)", 1, s, |o| rad_to_deg(o.force_angle_rad[1])),
                ],
            ),
            panel(
                "(b) from the geometry, φ_f1 = α + φ0, φ_f2 = α − φ0 (eq. 1)",
                "angle (deg)",
                vec![
                    series("φ_f1", 0, s, |o| {
                        rad_to_deg(o.force_angle_geometric_rad[0])
                    }),
                    series("φ_f2", 1, s, |o| {
                        rad_to_deg(o.force_angle_geometric_rad[1])
                    }),
                ],
            ),
        ],
    }
}

/// Fig. 14: the force angles (eq. 1) and φ0 under a contact-direction measurement error.
pub fn force_angles_and_phi0(record: &RunRecord, title: &str) -> TimeFigure {
    let s = &record.samples;
    TimeFigure {
        title: title.to_owned(),
        panels: vec![panel(
            "",
            "angle (deg)",
            vec![
                series("φ_f1", 0, s, |o| {
                    rad_to_deg(o.force_angle_geometric_rad[0])
                }),
                series("φ_f2", 1, s, |o| {
                    rad_to_deg(o.force_angle_geometric_rad[1])
                }),
                series("φ0", 2, s, |o| rad_to_deg(o.phi0_rad)),
            ],
        )],
    }
}

/// Fig. 13: α, φ0 and φ.
pub fn angles(record: &RunRecord, title: &str) -> TimeFigure {
    let s = &record.samples;
    TimeFigure {
        title: title.to_owned(),
        panels: vec![panel(
            "",
            "angle (deg)",
            vec![
                series("α", 0, s, |o| rad_to_deg(o.alpha_rad)),
                series("φ0", 1, s, |o| rad_to_deg(o.phi0_rad)),
                series("φ", 2, s, |o| rad_to_deg(o.phi_rad)),
            ],
        )],
    }
}

/// Fig. 15: object position and orientation.
pub fn object_pose(record: &RunRecord, title: &str) -> TimeFigure {
    let s = &record.samples;
    TimeFigure {
        title: title.to_owned(),
        panels: vec![
            panel(
                "position",
                "position (m)",
                vec![
                    series("x_o", 0, s, |o| o.object_pose[0]),
                    series("y_o", 1, s, |o| o.object_pose[1]),
                ],
            ),
            panel(
                "orientation",
                "θ_o (deg)",
                vec![series("θ_o", 2, s, |o| rad_to_deg(o.object_pose[2]))],
            ),
        ],
    }
}
