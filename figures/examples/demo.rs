//! Writes a sample time figure and pose figure (SVG + PNG) into the directory given as the first
//! argument (default: the current directory).

use grasplab_figures::{
    LineStyle, Panel, PoseFigure, Series, Shape2d, ShapeKind, TimeFigure, write_pose_figure,
    write_time_figure,
};
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    let t: Vec<f64> = (0..=500).map(|i| f64::from(i) * 0.01).collect();
    let force = |k: f64, phase: f64| -> Vec<(f64, f64)> {
        t.iter()
            .map(|&t| (t, 4.0 + 1.5 * (-k * t).exp() * (6.0 * t + phase).cos()))
            .collect()
    };
    let time = TimeFigure {
        title: "Grasp with γs = 90° (Fig. 7)".into(),
        panels: vec![
            Panel {
                title: "Contact forces".into(),
                x_label: "t (s)".into(),
                y_label: "f (N)".into(),
                series: vec![
                    Series {
                        label: "f_c1".into(),
                        points: force(1.2, 0.0),
                        style: LineStyle::solid(0),
                    },
                    Series {
                        label: "f_c2".into(),
                        points: force(0.9, 1.0),
                        style: LineStyle::dashed(1),
                    },
                ],
                reference_lines: vec![("f_d = 4 N".into(), 4.0)],
            },
            Panel {
                title: "Object orientation".into(),
                x_label: "t (s)".into(),
                y_label: "φ0 (deg)".into(),
                series: vec![Series {
                    label: "φ0".into(),
                    points: t
                        .iter()
                        .map(|&t| (t, -1.25 * (1.0 - (-2.0 * t).exp())))
                        .collect(),
                    style: LineStyle::solid(2),
                }],
                reference_lines: vec![("paper: −1.25°".into(), -1.25)],
            },
        ],
    };
    write_time_figure(&time, &dir.join("time.svg"), &dir.join("time.png"))?;

    let r = 0.0197;
    let arc: Vec<(f64, f64)> = (0..=64)
        .map(|i| {
            let a = std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * f64::from(i) / 64.0;
            (r * a.cos(), r * a.sin())
        })
        .collect();
    let pose = PoseFigure {
        title: "Final pose, γs = 90°".into(),
        x_label: "x (m)".into(),
        y_label: "y (m)".into(),
        shapes: vec![
            Shape2d {
                label: Some("object".into()),
                kind: ShapeKind::Polyline {
                    points: arc,
                    closed: true,
                },
                style: LineStyle::solid(6),
            },
            Shape2d {
                label: Some("finger 1".into()),
                kind: ShapeKind::Polyline {
                    points: vec![(-0.09, -0.05), (-0.07, -0.01), (-0.045, 0.0)],
                    closed: false,
                },
                style: LineStyle::solid(0),
            },
            Shape2d {
                label: None,
                kind: ShapeKind::Circle {
                    centre: (-0.0297, 0.0),
                    radius: 0.01,
                },
                style: LineStyle::solid(0),
            },
            Shape2d {
                label: Some("f_c1".into()),
                kind: ShapeKind::Arrow {
                    from: (-0.0197, 0.0),
                    to: (0.0, 0.0),
                },
                style: LineStyle::solid(1),
            },
            Shape2d {
                label: Some("joints".into()),
                kind: ShapeKind::Points {
                    points: vec![(-0.09, -0.05), (-0.07, -0.01)],
                },
                style: LineStyle::solid(2),
            },
        ],
    };
    write_pose_figure(&pose, &dir.join("pose.svg"), &dir.join("pose.png"))?;
    Ok(())
}
