//! The paper's figures built from run records: poses at the start and end (Figs. 3–7) and the time responses (Figs. 8–16, sim-core's figure-panel table), as plain figure data for `grasplab-figures`.

use grasplab_figures::{LineStyle, Panel, PoseFigure, Series, Shape2d, ShapeKind, TimeFigure};
use sim_core::columns::{ColumnTable, Figure};
use sim_core::math::Vec2;
use sim_core::observe::Scene;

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

/// The panels of `figure` (sim-core's [`FIGURES`](sim_core::columns::FIGURES)) drawn from a
/// run's samples under `title`: each panel's quantities solid, its reference quantities (such as
/// `f_d` and `φ0 + γs`) dashed, values as a person reads them (angles in degrees).
pub fn time_figure(record: &RunRecord, figure: &Figure, title: &str) -> TimeFigure {
    let table = ColumnTable::new(record.n_joints);
    let mut rows = Vec::with_capacity(record.samples.len());
    let mut values = Vec::new();
    for o in &record.samples {
        values.clear();
        table.sample_values(o, &mut values);
        rows.push(values.clone());
    }
    let t = |row: &Vec<f64>| row[0];
    let panels = figure
        .panel_list()
        .map(|p| {
            let (unit, scale) = p.unit().display();
            let mut series = Vec::new();
            let quantities = p
                .series()
                .map(|q| (q, false))
                .chain(p.reference_quantities().map(|q| (q, true)));
            for (q, reference) in quantities {
                for (i, c) in table.samples().iter().enumerate() {
                    if c.quantity.name != q.name {
                        continue;
                    }
                    let colour = series.len();
                    series.push(Series {
                        label: c.label(),
                        points: rows.iter().map(|r| (t(r), r[i] * scale)).collect(),
                        style: if reference {
                            LineStyle::dashed(colour)
                        } else {
                            LineStyle::solid(colour)
                        },
                    });
                }
            }
            Panel {
                title: p.title.to_owned(),
                x_label: "t (s)".into(),
                y_label: if unit.is_empty() {
                    p.axis.to_owned()
                } else {
                    format!("{} ({unit})", p.axis)
                },
                series,
                reference_lines: Vec::new(),
            }
        })
        .collect();
    TimeFigure {
        title: title.to_owned(),
        panels,
    }
}
