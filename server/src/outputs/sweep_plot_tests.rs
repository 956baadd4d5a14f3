//! The sweep table read into a figure: axes numeric or categorical, stop reasons, units, and the
//! errors that name the column.

use super::*;

fn cells(texts: &[&str]) -> Vec<TableCell> {
    texts.iter().map(|t| TableCell::from_text(t)).collect()
}

fn table(param_cells: &[(&str, &str, &str)]) -> SweepTable {
    let columns = [
        "index",
        "controller.law",
        "controller.f_d_n",
        "status",
        "stop_time_s",
        "warnings",
        "error",
        "phi0_rad",
    ]
    .map(str::to_owned)
    .to_vec();
    let rows = param_cells
        .iter()
        .enumerate()
        .map(|(k, (law, f_d, status))| {
            let index = k.to_string();
            cells(&[&index, law, f_d, status, "", "0", "", "0.5"])
        })
        .collect();
    SweepTable::new(columns, rows).expect("a sweep table")
}

fn three() -> SweepTable {
    table(&[
        ("\"shaping\"", "2", "finished"),
        ("{\"kind\":\"tactile\",\"gain\":1}", "4", "slipping"),
        ("\"shaping\"", "4", "ok"),
    ])
}

#[test]
fn numbers_make_a_numeric_axis_and_json_text_a_categorical_one() {
    let t = three();
    assert_eq!(t.parameters(), ["controller.law", "controller.f_d_n"]);
    let request = PlotRequest {
        x: "controller.law",
        y: Some("controller.f_d_n"),
        value: "phi0_rad",
    };
    let fig = figure(&t, &request).expect("figure");
    assert_eq!(
        fig.x.scale,
        AxisScale::Categorical(vec![
            "shaping".into(),
            "{\"kind\":\"tactile\",\"gain\":1}".into()
        ])
    );
    assert_eq!(fig.y.as_ref().map(|y| &y.scale), Some(&AxisScale::Numeric));
    let xs: Vec<f64> = fig.points.iter().map(|p| p.x).collect();
    let ys: Vec<f64> = fig.points.iter().map(|p| p.y).collect();
    assert_eq!((xs, ys), (vec![0.0, 1.0, 0.0], vec![2.0, 4.0, 4.0]));
    let stops: Vec<Option<&str>> = fig.points.iter().map(|p| p.stop.as_deref()).collect();
    assert_eq!(stops, [None, Some("slipping"), None]);
}

#[test]
fn angles_are_shown_in_degrees_under_the_column_tables_label() {
    let fig = figure(
        &three(),
        &PlotRequest {
            x: "controller.f_d_n",
            y: None,
            value: "phi0_rad",
        },
    )
    .expect("figure");
    assert_eq!(fig.value_label, "φ0 (deg)");
    assert!((fig.points[0].value - 0.5_f64.to_degrees()).abs() < 1e-12);
    assert_eq!(fig.title, "final phi0_rad over controller.f_d_n");
    assert!(
        svg(
            &three(),
            &PlotRequest {
                x: "controller.f_d_n",
                y: None,
                value: "phi0_rad"
            }
        )
        .is_ok()
    );
}

#[test]
fn a_missing_column_is_named_with_the_ones_there_are() {
    let t = three();
    let e = figure(
        &t,
        &PlotRequest {
            x: "controller.gamma_s_deg",
            y: None,
            value: "phi0_rad",
        },
    )
    .expect_err("no such parameter");
    assert_eq!(e.field(), Some("x"));
    assert_eq!(
        e.to_string(),
        "\"controller.gamma_s_deg\" is not a parameter of this sweep; its parameters: \
         controller.law, controller.f_d_n"
    );
    let e = figure(
        &t,
        &PlotRequest {
            x: "controller.law",
            y: None,
            value: "status",
        },
    )
    .expect_err("status is not a value");
    assert_eq!(e.field(), Some("value"));
    assert!(
        e.to_string()
            .ends_with("its columns: stop_time_s, warnings, phi0_rad"),
        "{e}"
    );
    let e = figure(
        &t,
        &PlotRequest {
            x: "controller.law",
            y: Some("controller.law"),
            value: "phi0_rad",
        },
    )
    .expect_err("same parameter twice");
    assert_eq!(e.field(), Some("y"));
    assert!(matches!(
        SweepTable::new(vec!["t_s".into()], Vec::new()),
        Err(PlotError::NotASweep { missing: "index" })
    ));
}

#[test]
fn json_cells_read_as_csv_cells_do() {
    let json = serde_json::json!([1, "\"tactile\"", null, "finished", {"a": 1}]);
    let read: Vec<TableCell> = json
        .as_array()
        .expect("array")
        .iter()
        .map(TableCell::from_json)
        .collect();
    assert_eq!(
        read,
        [
            TableCell::Number(1.0),
            TableCell::Text("\"tactile\"".into()),
            TableCell::Empty,
            TableCell::Text("finished".into()),
            TableCell::Text("{\"a\":1}".into()),
        ]
    );
}
