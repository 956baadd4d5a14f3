//! Sweep figures: what is drawn (markers, cells, legend entries, captions) counted in the SVG,
//! and the PNG's size.

use super::*;
use crate::{render_sweep_figure, sweep_figure_svg};

fn point(x: f64, y: f64, value: f64, stop: Option<&str>) -> SweepPoint {
    SweepPoint {
        x,
        y,
        value,
        stop: stop.map(str::to_owned),
    }
}

fn line(points: Vec<SweepPoint>, scale: AxisScale) -> SweepFigure {
    SweepFigure {
        title: "φ0 over γs".into(),
        x: SweepAxis {
            label: "controller.gamma_s_deg".into(),
            scale,
        },
        y: None,
        value_label: "φ0 (deg)".into(),
        points,
    }
}

fn heatmap(points: Vec<SweepPoint>) -> SweepFigure {
    SweepFigure {
        y: Some(SweepAxis {
            label: "controller.f_d_n".into(),
            scale: AxisScale::Numeric,
        }),
        ..line(points, AxisScale::Numeric)
    }
}

/// A grid of finished runs, `value = x + 10 y`.
fn grid(xs: &[f64], ys: &[f64]) -> Vec<SweepPoint> {
    ys.iter()
        .flat_map(|&y| xs.iter().map(move |&x| point(x, y, x + 10.0 * y, None)))
        .collect()
}

fn elements(svg: &str, tag: &str) -> usize {
    svg.matches(&format!("<{tag} ")).count()
}

#[test]
fn a_line_draws_every_run_and_a_legend_entry_per_stop_reason() {
    let points = vec![
        point(0.0, f64::NAN, 1.0, None),
        point(0.0, f64::NAN, 1.5, None),
        point(45.0, f64::NAN, 2.0, None),
        point(45.0, f64::NAN, 2.5, Some("slipping")),
        point(90.0, f64::NAN, 3.0, None),
        point(90.0, f64::NAN, f64::NAN, Some("error")),
    ];
    let svg = sweep_figure_svg(&line(points, AxisScale::Numeric)).expect("svg");
    // Four finished markers and the legend's sample; one stopped marker drawn (the error has
    // no value) and a triangle sample for each of the two reasons.
    assert_eq!(elements(&svg, "circle"), 4 + 1, "{svg}");
    assert_eq!(elements(&svg, "polygon"), 1 + 2, "{svg}");
    for text in [
        "finished (4 runs)",
        "slipping (1 run)",
        "error (1 run)",
        "mean of the finished runs at each x",
        "up to 2 runs per x",
        "1 run without a value not drawn",
        "controller.gamma_s_deg",
        "φ0 (deg)",
    ] {
        assert!(svg.contains(text), "{text:?} missing");
    }
}

#[test]
fn a_line_with_one_run_per_x_says_nothing_of_means() {
    let points = (0..5)
        .map(|i| point(f64::from(i), f64::NAN, f64::from(i * i), None))
        .collect();
    let svg = sweep_figure_svg(&line(points, AxisScale::Numeric)).expect("svg");
    assert_eq!(elements(&svg, "circle"), 5 + 1);
    assert_eq!(elements(&svg, "polygon"), 0);
    assert!(svg.contains("finished (5 runs)"));
    assert!(!svg.contains("mean") && !svg.contains("runs per x"));
}

#[test]
fn categorical_axes_are_labelled_by_name_in_their_order() {
    let names = ["shaping", "tactile", "{\"kind\":\"estimator\",\"gain\":2}"];
    let points = (0..3)
        .map(|i| point(f64::from(i), f64::NAN, f64::from(i) + 1.0, None))
        .collect();
    let scale = AxisScale::Categorical(names.iter().map(|n| (*n).to_owned()).collect());
    let svg = sweep_figure_svg(&line(points, scale)).expect("svg");
    let (s, t) = (svg.find("\nshaping\n"), svg.find("\ntactile\n"));
    assert!(s.is_some() && t.is_some(), "{svg}");
    assert!(s < t, "first-appearance order");
    // A long JSON value is shortened (and escaped in the SVG).
    assert!(svg.contains("…\n</text>") && !svg.contains("gain"), "{svg}");
}

#[test]
fn a_heatmap_draws_one_cell_per_parameter_pair() {
    let small = sweep_figure_svg(&heatmap(grid(&[0.0, 45.0, 90.0], &[2.0, 4.0]))).expect("svg");
    let large =
        sweep_figure_svg(&heatmap(grid(&[0.0, 45.0, 90.0], &[2.0, 4.0, 6.0]))).expect("svg");
    assert_eq!(elements(&large, "rect") - elements(&small, "rect"), 3);
    // Uneven spacing: the cells span the midpoints (still one each).
    let uneven = sweep_figure_svg(&heatmap(grid(&[0.0, 10.0, 90.0], &[2.0, 4.0]))).expect("svg");
    assert_eq!(elements(&uneven, "rect"), elements(&small, "rect"));
    assert!(!small.contains("stopped runs") && !small.contains("up to"));
}

#[test]
fn stopped_cells_are_hatched_and_named_in_the_legend() {
    let finished = grid(&[0.0, 45.0, 90.0], &[2.0, 4.0]);
    let plain = sweep_figure_svg(&heatmap(finished.clone())).expect("svg");
    let mut points = finished;
    // The extremes (0, 2) and (90, 4) stay finished, so the colour bar and its ticks stay.
    points[1].stop = Some("slipping".into()); // (45, 2): its only run stopped
    points.push(point(45.0, 4.0, 7.0, Some("contact_lost"))); // (45, 4): one of two stopped
    let svg = sweep_figure_svg(&heatmap(points)).expect("svg");
    for text in [
        "stopped runs:",
        "slipping (1 run)",
        "contact_lost (1 run)",
        "outlined: some runs stopped",
        "up to 2 runs a cell",
    ] {
        assert!(svg.contains(text), "{text:?} missing");
    }
    // The stopped cell's three hatch lines, three on each of the two legend swatches, and the
    // outline of the mixed cell.
    assert_eq!(
        elements(&svg, "polyline") - elements(&plain, "polyline"),
        3 + 2 * 3 + 1
    );
    // The two legend swatches.
    assert_eq!(elements(&svg, "rect") - elements(&plain, "rect"), 2);
}

#[test]
fn a_heatmap_over_categories_and_one_without_a_finished_run_render() {
    let mut fig = heatmap(vec![
        point(0.0, 0.0, f64::NAN, Some("error")),
        point(1.0, 0.0, f64::NAN, Some("error")),
    ]);
    fig.x.scale = AxisScale::Categorical(vec!["a".into(), "b".into()]);
    let svg = sweep_figure_svg(&fig).expect("svg");
    assert!(svg.contains("no run finished") && svg.contains("error (2 runs)"));
}

#[test]
fn the_png_has_the_figures_size() {
    for fig in [
        line(grid(&[1.0, 2.0], &[0.0]), AxisScale::Numeric),
        heatmap(grid(&[1.0, 2.0], &[3.0, 4.0])),
    ] {
        let rendered = render_sweep_figure(&fig).expect("render");
        let decoder = png::Decoder::new(std::io::Cursor::new(&rendered.png));
        let reader = decoder.read_info().expect("a PNG");
        let info = reader.info();
        assert_eq!((info.width, info.height), (crate::FIGURE_WIDTH, HEIGHT));
        assert_eq!(
            (rendered.width, rendered.height),
            (crate::FIGURE_WIDTH, HEIGHT)
        );
    }
}

#[test]
fn nothing_to_place_is_an_error() {
    let fig = line(vec![point(1.0, 0.0, f64::NAN, None)], AxisScale::Numeric);
    assert!(matches!(
        sweep_figure_svg(&fig),
        Err(FigureError::NoData { .. })
    ));
    let fig = heatmap(vec![point(1.0, f64::NAN, 1.0, None)]);
    assert!(matches!(
        sweep_figure_svg(&fig),
        Err(FigureError::NoData { .. })
    ));
}

#[test]
fn stop_reasons_keep_their_first_appearance_order() {
    let points = [
        point(0.0, 0.0, 0.0, Some("b")),
        point(0.0, 0.0, 0.0, None),
        point(0.0, 0.0, 0.0, Some("a")),
        point(0.0, 0.0, 0.0, Some("b")),
    ];
    let reasons: Vec<&str> = stop_reasons(&points).into_iter().map(|r| r.0).collect();
    assert_eq!(reasons, ["b", "a"]);
}
