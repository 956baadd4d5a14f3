//! The samples of a run as CSV: one row per sample, one column per observable, a header whose names carry the units.

use std::fmt::Write as _;
use std::io::{self, Write};

use sim_core::observe::Observables;

type Column = (String, Box<dyn Fn(&Observables) -> f64>);

fn pair(name: &str, unit: &str, f: fn(&Observables) -> [f64; 2]) -> [Column; 2] {
    [0, 1].map(|i| -> Column {
        (
            format!("{name}_{}_{unit}", i + 1),
            Box::new(move |o| f(o)[i]),
        )
    })
}

fn single(name: &str, unit: &str, f: fn(&Observables) -> f64) -> Column {
    (format!("{name}_{unit}"), Box::new(f))
}

/// The columns for a hand with `n_joints` joints per finger, in order.
fn columns(n_joints: [usize; 2]) -> Vec<Column> {
    let mut cols: Vec<Column> = vec![single("t", "s", |o| o.t_secs)];
    for (i, &n) in n_joints.iter().enumerate() {
        for k in 0..n {
            cols.push((
                format!("q{}_{}_rad", i + 1, k + 1),
                Box::new(move |o| o.q_rad[i][k]),
            ));
        }
    }
    for (i, &n) in n_joints.iter().enumerate() {
        for k in 0..n {
            cols.push((
                format!("qdot{}_{}_rad_per_s", i + 1, k + 1),
                Box::new(move |o| o.qdot_rad_per_s[i][k]),
            ));
        }
    }
    let pose = ["x_o_m", "y_o_m", "theta_o_rad"];
    for (k, name) in pose.iter().enumerate() {
        cols.push(((*name).to_owned(), Box::new(move |o| o.object_pose[k])));
    }
    let twist = ["xdot_o_m_per_s", "ydot_o_m_per_s", "thetadot_o_rad_per_s"];
    for (k, name) in twist.iter().enumerate() {
        cols.push(((*name).to_owned(), Box::new(move |o| o.object_velocity[k])));
    }
    cols.extend(pair("f", "n", |o| o.normal_force_n));
    cols.extend(pair("lambda", "n", |o| o.tangential_force_n));
    cols.extend(pair("f_c", "n", |o| o.contact_force_n));
    cols.extend(pair("delta_f", "n", |o| o.delta_f_n));
    cols.extend(pair("delta_lambda", "n", |o| o.delta_lambda_n));
    cols.extend(pair("delta_n", "n", |o| o.delta_n_n));
    cols.push(single("s_n", "nm", |o| o.s_n_nm));
    cols.extend(pair("phi_f", "rad", |o| o.force_angle_rad));
    cols.extend(pair("phi_f_geometric", "rad", |o| {
        o.force_angle_geometric_rad
    }));
    cols.push(single("alpha", "rad", |o| o.alpha_rad));
    cols.push(single("phi0", "rad", |o| o.phi0_rad));
    cols.push(single("phi", "rad", |o| o.phi_rad));
    cols.push(single("gamma_s", "rad", |o| o.gamma_s_rad));
    cols.push(single("phi2_minus_phi1", "rad", |o| {
        o.finger_angle_diff_rad
    }));
    cols.extend(pair("phi_t", "rad", |o| o.contact_angle_rad));
    cols.push(single("interaction_length", "m", |o| {
        o.interaction_length_m
    }));
    cols.push(single("tip_distance", "m", |o| o.tip_distance_m));
    cols.push(single("line_angle", "rad", |o| o.line_angle_rad));
    cols.push(single("v", "j", |o| o.lyapunov_v_j));
    cols.push(single("w", "w", |o| o.dissipation_w));
    cols.push(single("dissipated", "j", |o| o.dissipated_j));
    cols.push(single("kinetic_energy", "j", |o| o.kinetic_energy_j));
    cols.push(single("actuator_work", "j", |o| o.actuator_work_j));
    cols.extend(pair("friction_needed", "1", |o| o.friction_needed));
    cols.push(single("max_position_residual", "m", |o| {
        o.max_position_residual_m
    }));
    cols.push(single("max_velocity_residual", "m_per_s", |o| {
        o.max_velocity_residual_m_per_s
    }));
    cols
}

/// The CSV header for a hand with `n_joints` joints per finger.
pub fn header(n_joints: [usize; 2]) -> Vec<String> {
    columns(n_joints)
        .into_iter()
        .map(|(name, _)| name)
        .collect()
}

/// The columns of a hand's samples, to format one sample at a time (e.g. for storage).
pub struct SampleColumns(Vec<Column>);

impl SampleColumns {
    /// The columns for a hand with `n_joints` joints per finger.
    pub fn new(n_joints: [usize; 2]) -> Self {
        Self(columns(n_joints))
    }

    /// The header line (no newline).
    pub fn header(&self) -> String {
        let names: Vec<&str> = self.0.iter().map(|(n, _)| n.as_str()).collect();
        names.join(",")
    }

    /// One sample as a CSV line (no newline): shortest round-trip decimals (`{:?}`), NaN as an
    /// empty cell.
    pub fn line(&self, o: &Observables) -> String {
        let mut line = String::new();
        self.push_line(&mut line, o);
        line
    }

    fn push_line(&self, line: &mut String, o: &Observables) {
        for (k, (_, f)) in self.0.iter().enumerate() {
            if k > 0 {
                line.push(',');
            }
            let v = f(o);
            if v.is_finite() {
                let _ = write!(line, "{v:?}");
            }
        }
    }
}

/// Writes the header and one row per sample (see [`SampleColumns::line`]).
///
/// # Errors
/// The writer's I/O error.
pub fn write_samples(
    out: &mut impl Write,
    n_joints: [usize; 2],
    samples: &[Observables],
) -> io::Result<()> {
    let cols = SampleColumns::new(n_joints);
    writeln!(out, "{}", cols.header())?;
    let mut line = String::new();
    for o in samples {
        line.clear();
        cols.push_line(&mut line, o);
        writeln!(out, "{line}")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::tests::paper_record;

    #[test]
    fn every_row_has_a_cell_per_column_and_the_values_read_back() {
        let run = paper_record(90.0, 0.3);
        let mut bytes = Vec::new();
        write_samples(&mut bytes, run.n_joints, &run.samples).expect("write");
        let text = String::from_utf8(bytes).expect("utf-8");
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().expect("header").split(',').collect();
        assert_eq!(header[0], "t_s");
        assert!(
            header.contains(&"f_c_1_n")
                && header.contains(&"q2_3_rad")
                && header.contains(&"phi0_rad")
        );
        let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        assert_eq!(rows.len(), run.samples.len());
        for (row, o) in rows.iter().zip(&run.samples) {
            assert_eq!(row.len(), header.len());
            let t: f64 = row[col("t_s")].parse().expect("t");
            assert_eq!(t, o.t_secs, "full precision");
            let f: f64 = row[col("f_1_n")].parse().expect("f");
            let l: f64 = row[col("lambda_1_n")].parse().expect("lambda");
            let fc: f64 = row[col("f_c_1_n")].parse().expect("f_c");
            assert!((libm::hypot(f, l) - fc).abs() < 1e-12);
        }
    }
}
