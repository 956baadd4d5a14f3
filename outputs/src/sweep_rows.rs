//! The rows of a sweep: one run per point ([`run_point`]) and its row as CSV and JSON — the
//! point's parameters, its status and its final values (`grasplab sweep` and sweep jobs).

use std::io::Write;

use sim_core::math::rad_to_deg;
use sim_core::observe::Observables;
use sim_core::scenario::SweepRun;
use sim_core::simulation::Status;

use crate::csv::{json_number, push_cell};

/// The outcome of one sweep point.
#[derive(Clone, Debug)]
pub struct SweepRow {
    /// Index of the point in the sweep.
    pub index: usize,
    /// `(path, value)` of each varied parameter.
    pub parameters: Vec<(String, f64)>,
    /// The status key, or `error`.
    pub status: String,
    /// When the run stopped early (s).
    pub stop_time_s: Option<f64>,
    /// Health events recorded without stopping the run (kept or counted).
    pub warnings: u64,
    /// The error message, for points that could not start.
    pub error: Option<String>,
    /// The last sample.
    pub last: Option<Observables>,
    /// The largest constraint residual seen (m).
    pub max_residual_m: f64,
}

/// Runs one point of a sweep to its end (a point that cannot start is a row with its error).
pub fn run_point(point: &SweepRun) -> SweepRow {
    let mut row = SweepRow {
        index: point.index,
        parameters: point.parameters.clone(),
        status: "error".into(),
        stop_time_s: None,
        warnings: 0,
        error: None,
        last: None,
        max_residual_m: f64::NAN,
    };
    let started = point
        .scenario
        .build()
        .and_then(sim_core::scenario::BuiltScenario::start);
    match started {
        Err(e) => row.error = Some(e.to_string()),
        Ok(mut sim) => {
            let mut last = None;
            let mut max_residual = 0.0_f64;
            let status: Status = sim.advance(f64::INFINITY, &mut |v| {
                let o = Observables::from_view(v);
                max_residual = max_residual.max(o.max_position_residual_m);
                last = Some(o);
            });
            status.key().clone_into(&mut row.status);
            if let Status::Stopped { time_secs, .. } = status {
                row.stop_time_s = Some(time_secs);
            }
            row.warnings = sim.events().warnings();
            row.last = last;
            row.max_residual_m = max_residual;
        }
    }
    row
}

fn cell(v: f64) -> String {
    let mut s = String::new();
    push_cell(&mut s, v);
    s
}

/// The final values of a sweep row, in CSV order after the parameters, status and error.
const VALUE_COLUMNS: [&str; 13] = [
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
];

/// The CSV header line of a sweep whose varied parameters are `params` (dotted paths).
pub fn header_line(params: &[String]) -> String {
    let mut header = vec!["index".to_owned()];
    header.extend(params.iter().cloned());
    header.extend(["status", "stop_time_s", "warnings", "error"].map(str::to_owned));
    header.extend(VALUE_COLUMNS.map(str::to_owned));
    header.join(",")
}

impl SweepRow {
    /// The final values, in the order of the CSV's value columns (NaN when there is none).
    fn values(&self) -> [f64; 13] {
        let o = self.last.as_ref();
        let g = |f: fn(&Observables) -> f64| o.map_or(f64::NAN, f);
        [
            g(|o| o.t_secs),
            g(|o| o.contact_force_n[0]),
            g(|o| o.contact_force_n[1]),
            g(|o| rad_to_deg(o.alpha_rad)),
            g(|o| rad_to_deg(o.phi0_rad)),
            g(|o| rad_to_deg(o.phi_rad)),
            g(|o| rad_to_deg(o.finger_angle_diff_rad)),
            g(|o| o.tip_distance_m),
            g(|o| o.interaction_length_m),
            g(|o| o.object_pose[0]),
            g(|o| o.object_pose[1]),
            g(|o| rad_to_deg(o.object_pose[2])),
            self.max_residual_m,
        ]
    }

    /// The row as a CSV line (no newline).
    pub fn csv_line(&self) -> String {
        let mut line = vec![self.index.to_string()];
        line.extend(self.parameters.iter().map(|(_, v)| cell(*v)));
        line.push(self.status.clone());
        line.push(self.stop_time_s.map_or(String::new(), cell));
        line.push(self.warnings.to_string());
        line.push(
            self.error
                .as_deref()
                .map_or(String::new(), |e| format!("\"{}\"", e.replace('"', "'"))),
        );
        line.extend(self.values().map(cell));
        line.join(",")
    }

    /// The row as a JSON object with the same keys as the CSV header (null for no value).
    pub fn to_json(&self) -> serde_json::Value {
        let mut map = serde_json::Map::new();
        map.insert("index".into(), self.index.into());
        for (path, v) in &self.parameters {
            map.insert(path.clone(), json_number(*v));
        }
        map.insert("status".into(), self.status.clone().into());
        map.insert(
            "stop_time_s".into(),
            self.stop_time_s
                .map_or(serde_json::Value::Null, json_number),
        );
        map.insert("warnings".into(), self.warnings.into());
        map.insert(
            "error".into(),
            self.error
                .clone()
                .map_or(serde_json::Value::Null, Into::into),
        );
        for (name, v) in VALUE_COLUMNS.iter().zip(self.values()) {
            map.insert((*name).to_owned(), json_number(v));
        }
        serde_json::Value::Object(map)
    }
}

/// Writes the rows as CSV: index, the parameters, status, stop time, warnings, error, end time
/// and final values.
///
/// # Errors
/// The writer's I/O error.
pub fn write_rows(out: &mut impl Write, rows: &[SweepRow]) -> std::io::Result<()> {
    let params: Vec<String> = rows.first().map_or_else(Vec::new, |r| {
        r.parameters.iter().map(|(p, _)| p.clone()).collect()
    });
    writeln!(out, "{}", header_line(&params))?;
    for r in rows {
        writeln!(out, "{}", r.csv_line())?;
    }
    Ok(())
}
