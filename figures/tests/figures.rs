//! End-to-end tests: rendered SVG and PNG checked for content, size, text and geometry.

// The helpers below are test code too (clippy.toml only exempts `#[test]` functions).
#![allow(clippy::expect_used, clippy::unwrap_used)]

use grasplab_figures::{
    FigureError, LineStyle, Panel, PoseFigure, RenderedFigure, Series, Shape2d, ShapeKind,
    TimeFigure, palette_colour, pose_figure_svg, render_pose_figure, render_time_figure,
    time_figure_svg, write_pose_figure, write_time_figure,
};
use resvg::usvg::roxmltree;
use std::path::PathBuf;

/// A decoded 8-bit RGB image.
struct Image {
    width: u32,
    height: u32,
    rgb: Vec<u8>,
}

impl Image {
    fn decode(bytes: &[u8]) -> Image {
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().expect("PNG header");
        let mut buf = vec![0; reader.output_buffer_size().expect("buffer size")];
        let info = reader.next_frame(&mut buf).expect("PNG frame");
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(info.bit_depth, png::BitDepth::Eight);
        buf.truncate(info.buffer_size());
        Image {
            width: info.width,
            height: info.height,
            rgb: buf,
        }
    }

    fn pixel(&self, x: u32, y: u32) -> (u8, u8, u8) {
        let i = ((y * self.width + x) * 3) as usize;
        (self.rgb[i], self.rgb[i + 1], self.rgb[i + 2])
    }

    /// Pixels in rows `rows` satisfying `pred`.
    fn count(&self, rows: std::ops::Range<u32>, pred: impl Fn((u8, u8, u8)) -> bool) -> usize {
        rows.flat_map(|y| (0..self.width).map(move |x| (x, y)))
            .filter(|&(x, y)| pred(self.pixel(x, y)))
            .count()
    }

    /// Bounding box `(x0, y0, x1, y1)` of the pixels satisfying `pred`.
    fn bbox(&self, pred: impl Fn((u8, u8, u8)) -> bool) -> Option<(u32, u32, u32, u32)> {
        let mut bb: Option<(u32, u32, u32, u32)> = None;
        for y in 0..self.height {
            for x in 0..self.width {
                if pred(self.pixel(x, y)) {
                    bb = Some(match bb {
                        None => (x, y, x, y),
                        Some((x0, y0, x1, y1)) => (x0.min(x), y0.min(y), x1.max(x), y1.max(y)),
                    });
                }
            }
        }
        bb
    }
}

fn is_background((r, g, b): (u8, u8, u8)) -> bool {
    r > 245 && g > 245 && b > 245
}

fn is_dark((r, g, b): (u8, u8, u8)) -> bool {
    u32::from(r) + u32::from(g) + u32::from(b) < 240
}

/// Within `tol` (per channel) of palette colour `index`.
fn near_palette(index: usize, tol: i32) -> impl Fn((u8, u8, u8)) -> bool {
    let (pr, pg, pb) = palette_colour(index);
    move |(r, g, b)| {
        (i32::from(r) - i32::from(pr)).abs() <= tol
            && (i32::from(g) - i32::from(pg)).abs() <= tol
            && (i32::from(b) - i32::from(pb)).abs() <= tol
    }
}

/// The text content of every `<text>` element, trimmed; the SVG must be well-formed XML.
fn svg_texts(svg: &str) -> Vec<String> {
    let doc = roxmltree::Document::parse(svg).expect("SVG is well-formed XML");
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_owned())
        .collect()
}

fn scratch_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("grasplab-figures-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn ramp(n: u32, f: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
    (0..=n)
        .map(|i| {
            let t = 5.0 * f64::from(i) / f64::from(n);
            (t, f(t))
        })
        .collect()
}

fn grasp_figure(panels: usize) -> TimeFigure {
    let panel = |k: usize| Panel {
        title: format!("Panel {k}"),
        x_label: "t (s)".into(),
        y_label: format!("f_{k} (N)"),
        series: vec![
            Series {
                label: format!("f_c1 & friends {k}"),
                points: ramp(400, |t| 4.0 + (-t).exp() * (5.0 * t).cos()),
                style: LineStyle::solid(0),
            },
            Series {
                label: format!("f_c2 <{k}>"),
                points: ramp(400, |t| 4.0 - (-t).exp() * (5.0 * t).sin()),
                style: LineStyle::dashed(1),
            },
        ],
        reference_lines: vec![("f_d = 4 N".into(), 4.0)],
    };
    TimeFigure {
        title: "Contact forces, γs = 90°".into(),
        panels: (0..panels).map(panel).collect(),
    }
}

#[test]
fn time_svg_is_xml_with_title_axis_and_series_labels() {
    let fig = grasp_figure(2);
    let svg = time_figure_svg(&fig).unwrap();
    let texts = svg_texts(&svg);
    for expected in [
        "Contact forces, γs = 90°",
        "Panel 0",
        "Panel 1",
        "t (s)",
        "f_0 (N)",
        "f_1 (N)",
        "f_c1 & friends 0",
        "f_c2 <1>",
        "f_d = 4 N",
    ] {
        assert!(
            texts.iter().any(|t| t == expected),
            "missing text {expected:?} in {texts:?}"
        );
    }
    // The embedded font is named first, so viewers that have DejaVu Sans use it.
    assert!(svg.contains(r#"font-family="DejaVu Sans, sans-serif""#));
    // Output size in the header, the 2× layout grid in the viewBox.
    assert!(svg.starts_with(r#"<svg width="1200" height="800" viewBox="0 0 2400 1600""#));
}

#[test]
fn time_png_has_expected_size_content_and_rendered_title() {
    let rendered = render_time_figure(&grasp_figure(2)).unwrap();
    assert_eq!((rendered.width, rendered.height), (1200, 800));
    let img = Image::decode(&rendered.png);
    assert_eq!((img.width, img.height), (1200, 800));

    let total = (img.width * img.height) as usize;
    let ink = img.count(0..img.height, |p| !is_background(p));
    assert!(
        ink > total / 50,
        "only {ink} of {total} pixels are not background"
    );

    // The title band (top 60 px) holds only the title: dark pixels there are rendered glyphs.
    let title_ink = img.count(0..60, is_dark);
    assert!(title_ink > 1500, "title band has {title_ink} dark pixels");
    // ...and they sit in the middle (the title is centred), not at the edges.
    let bb = img.bbox(is_dark).unwrap();
    assert!(bb.1 < 30, "text starts at row {}", bb.1);

    // Both series colours are drawn.
    assert!(img.count(60..img.height, near_palette(0, 40)) > 500);
    assert!(img.count(60..img.height, near_palette(1, 40)) > 300);
}

#[test]
fn more_panels_make_a_taller_figure() {
    let heights: Vec<u32> = [1, 2, 3, 4]
        .into_iter()
        .map(|n| Image::decode(&render_time_figure(&grasp_figure(n)).unwrap().png).height)
        .collect();
    assert_eq!(heights[0], 800);
    assert_eq!(heights[1], 800);
    assert!(
        heights[2] > heights[1] && heights[3] > heights[2],
        "{heights:?}"
    );
}

#[test]
fn rendering_is_deterministic_and_files_match_memory() {
    let fig = grasp_figure(2);
    let a = render_time_figure(&fig).unwrap();
    let b = render_time_figure(&fig).unwrap();
    assert_eq!(a, b);

    let dir = scratch_dir("files");
    let (svg_path, png_path) = (dir.join("t.svg"), dir.join("t.png"));
    write_time_figure(&fig, &svg_path, &png_path).unwrap();
    assert_eq!(std::fs::read_to_string(&svg_path).unwrap(), a.svg);
    assert_eq!(std::fs::read(&png_path).unwrap(), a.png);
    std::fs::remove_dir_all(dir).unwrap();
}

fn circle_figure() -> PoseFigure {
    PoseFigure {
        title: "Unit circle".into(),
        x_label: "x (m)".into(),
        y_label: "y (m)".into(),
        shapes: vec![
            // Wide, flat extra geometry: the data range is 8 m × 2 m, so unequal scales would
            // show at once as an ellipse.
            Shape2d {
                label: None,
                kind: ShapeKind::Points {
                    points: vec![(-4.0, 0.0), (4.0, 0.0)],
                },
                style: LineStyle::solid(2),
            },
            Shape2d {
                label: None,
                kind: ShapeKind::Circle {
                    centre: (0.0, 0.0),
                    radius: 1.0,
                },
                style: LineStyle::solid(1),
            },
        ],
    }
}

#[test]
fn pose_figure_keeps_equal_aspect() {
    let img = Image::decode(&render_pose_figure(&circle_figure()).unwrap().png);
    assert_eq!((img.width, img.height), (1200, 800));
    let (x0, y0, x1, y1) = img.bbox(near_palette(1, 60)).expect("circle drawn");
    let (w, h) = (x1 - x0, y1 - y0);
    assert!(w > 100, "circle only {w} px wide");
    assert!(
        w.abs_diff(h) <= 3,
        "circle bounding box {w}×{h} px is not square"
    );
    // The two dots 8 m apart are 4 circle diameters apart.
    let (dx0, _, dx1, _) = img.bbox(near_palette(2, 60)).expect("dots drawn");
    let dots = f64::from(dx1 - dx0) - 10.0; // minus one dot diameter (5 px radius)
    let ratio = dots / f64::from(w);
    eprintln!("circle {w}×{h} px, dots {dots} px apart, ratio {ratio}");
    assert!(
        (ratio - 4.0).abs() < 0.05,
        "dot spacing / diameter = {ratio}"
    );
}

#[test]
fn pose_svg_has_labels_and_legend_entries() {
    let mut fig = circle_figure();
    fig.shapes.push(Shape2d {
        label: Some("contact force".into()),
        kind: ShapeKind::Arrow {
            from: (0.0, 0.0),
            to: (1.0, 0.5),
        },
        style: LineStyle::solid(0),
    });
    fig.shapes.push(Shape2d {
        label: Some("finger 1".into()),
        kind: ShapeKind::Polyline {
            points: vec![(-3.0, -1.0), (-2.0, 0.5), (-1.0, 0.0)],
            closed: false,
        },
        style: LineStyle::dotted(3),
    });
    let texts = svg_texts(&pose_figure_svg(&fig).unwrap());
    for expected in ["Unit circle", "x (m)", "y (m)", "contact force", "finger 1"] {
        assert!(texts.iter().any(|t| t == expected), "missing {expected:?}");
    }
}

#[test]
fn non_finite_points_are_skipped() {
    let fig = TimeFigure {
        title: "gaps".into(),
        panels: vec![
            Panel {
                title: String::new(),
                x_label: "t (s)".into(),
                y_label: "q (rad)".into(),
                series: vec![Series {
                    label: "q1".into(),
                    points: vec![
                        (0.0, 1.0),
                        (0.5, f64::NAN),
                        (1.0, 2.0),
                        (1.5, 3.0),
                        (f64::INFINITY, 50.0),
                        (2.0, f64::NEG_INFINITY),
                        (f64::NAN, f64::NAN),
                        (3.0, 2.0),
                    ],
                    style: LineStyle::solid(0),
                }],
                reference_lines: vec![("bad".into(), f64::NAN)],
            },
            // A panel whose only series is all NaN still renders (as an empty plot).
            Panel {
                title: "nothing".into(),
                x_label: "t (s)".into(),
                y_label: "y".into(),
                series: vec![Series {
                    label: "all NaN".into(),
                    points: vec![(f64::NAN, 1.0); 5],
                    style: LineStyle::dashed(1),
                }],
                reference_lines: vec![],
            },
        ],
    };
    let rendered = render_time_figure(&fig).unwrap();
    let texts = svg_texts(&rendered.svg);
    // "NaN" appears once: in the label "all NaN", never as a coordinate.
    assert_eq!(rendered.svg.matches("NaN").count(), 1);
    for t in &texts {
        assert!(
            !t.contains("inf") && t != "NaN",
            "non-finite value leaked: {t:?}"
        );
    }
    // The x axis ends at the last finite x (3), and the y axis is fitted to 1..3, not 50.
    assert!(texts.iter().any(|t| t == "3.0"), "{texts:?}");
    assert!(
        !texts
            .iter()
            .any(|t| t == "50" || t == "50.0" || t == "40.0")
    );
    assert!(texts.iter().any(|t| t == "no data"));
    let img = Image::decode(&rendered.png);
    assert!(img.count(0..img.height, near_palette(0, 40)) > 300);
}

#[test]
fn degenerate_data_gives_a_sensible_figure() {
    let one = |points: Vec<(f64, f64)>| TimeFigure {
        title: "degenerate".into(),
        panels: vec![Panel {
            title: String::new(),
            x_label: "t (s)".into(),
            y_label: "y".into(),
            series: vec![
                Series {
                    label: "s".into(),
                    points,
                    style: LineStyle::solid(0),
                },
                Series {
                    label: "empty".into(),
                    points: vec![],
                    style: LineStyle::solid(1),
                },
            ],
            reference_lines: vec![],
        }],
    };
    // A single point: drawn as a dot.
    let img = Image::decode(&render_time_figure(&one(vec![(2.0, 3.0)])).unwrap().png);
    assert!(img.count(60..img.height, near_palette(0, 40)) > 20);
    // Identical x values, identical y values, zeros.
    for points in [
        vec![(1.0, 0.0), (1.0, 1.0), (1.0, 2.0)],
        vec![(0.0, 7.0), (1.0, 7.0)],
        vec![(0.0, 0.0), (0.0, 0.0)],
        vec![(1e-300, 1e300), (2e-300, -1e300)],
    ] {
        let r = render_time_figure(&one(points.clone())).unwrap();
        assert!(Image::decode(&r.png).height == 800, "{points:?}");
    }
    // A pose figure with a single point or a zero-radius circle.
    let pose = PoseFigure {
        title: "dot".into(),
        x_label: "x (m)".into(),
        y_label: "y (m)".into(),
        shapes: vec![
            Shape2d {
                label: Some("p".into()),
                kind: ShapeKind::Points {
                    points: vec![(0.1, 0.2)],
                },
                style: LineStyle::solid(0),
            },
            Shape2d {
                label: None,
                kind: ShapeKind::Circle {
                    centre: (0.1, 0.2),
                    radius: 0.0,
                },
                style: LineStyle::solid(1),
            },
            Shape2d {
                label: None,
                kind: ShapeKind::Arrow {
                    from: (0.1, 0.2),
                    to: (0.1, 0.2),
                },
                style: LineStyle::solid(2),
            },
        ],
    };
    let img = Image::decode(&render_pose_figure(&pose).unwrap().png);
    assert!(img.count(60..img.height, near_palette(0, 40)) > 20);
}

#[test]
fn empty_figures_error_clearly() {
    let empty = TimeFigure {
        title: "nothing here".into(),
        panels: vec![],
    };
    let err = render_time_figure(&empty).unwrap_err();
    assert!(matches!(&err, FigureError::NoPanels { title } if title == "nothing here"));
    assert_eq!(err.to_string(), r#"figure "nothing here" has no panels"#);

    let no_points = TimeFigure {
        title: "all empty".into(),
        panels: vec![Panel {
            series: vec![Series::default()],
            ..Panel::default()
        }],
    };
    let err = render_time_figure(&no_points).unwrap_err();
    assert!(matches!(err, FigureError::NoData { .. }), "{err}");
    assert!(err.to_string().contains("all empty"));

    let no_shapes = PoseFigure {
        title: "no shapes".into(),
        ..PoseFigure::default()
    };
    assert!(matches!(
        render_pose_figure(&no_shapes),
        Err(FigureError::NoData { .. })
    ));

    let too_wide = TimeFigure {
        title: "wide".into(),
        panels: vec![Panel {
            series: vec![Series {
                points: vec![(0.0, -1e308), (1.0, 1e308)],
                ..Series::default()
            }],
            ..Panel::default()
        }],
    };
    assert!(matches!(
        render_time_figure(&too_wide),
        Err(FigureError::RangeTooWide { axis: "y", .. })
    ));

    let many = grasp_figure(200);
    assert!(matches!(
        render_time_figure(&many),
        Err(FigureError::TooManyPanels { count: 200, .. })
    ));
}

#[test]
fn unwritable_path_names_the_path() {
    let dir = scratch_dir("unwritable");
    let missing = dir.join("no-such-dir").join("fig.svg");
    let ok_png = dir.join("fig.png");
    let err = write_time_figure(&grasp_figure(1), &missing, &ok_png).unwrap_err();
    match &err {
        FigureError::Write { path, source } => {
            assert_eq!(path, &missing);
            assert_eq!(source.kind(), std::io::ErrorKind::NotFound);
        }
        other => panic!("expected a write error, got {other:?}"),
    }
    assert!(
        err.to_string().contains(&missing.display().to_string()),
        "{err}"
    );

    // The PNG path is checked too: a directory cannot be written as a file.
    let err = write_pose_figure(&circle_figure(), &dir.join("p.svg"), &dir).unwrap_err();
    assert!(
        matches!(&err, FigureError::Write { path, .. } if path == &dir),
        "{err}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn svg_to_png_rasterises_the_same_svg() {
    let RenderedFigure { svg, png, .. } = render_time_figure(&grasp_figure(1)).unwrap();
    assert_eq!(grasplab_figures::svg_to_png(&svg).unwrap(), png);
    assert!(matches!(
        grasplab_figures::svg_to_png("<svg"),
        Err(FigureError::Raster { .. })
    ));
}
