//! [`ColumnTable`]: the quantities of [`QUANTITIES`] expanded into named columns for one hand
//! (per finger, per joint as the model has them), with the values of a sample or a run.

use super::quantities::{Indexing, Place, QUANTITIES, Quantity, Scope};
use crate::math::Vec2;
use crate::model::MAX_LINKS;
use crate::observe::{Observables, RunChecks};

/// One column: a quantity at one finger and joint, under its key
/// `<quantity>[_<finger>][_<joint>]_<unit>` (1-based indices; no unit suffix when
/// dimensionless): `t_s`, `q_1_2_rad`, `f_c_2_n`, `s_n_n_m`, `friction_needed_1`.
#[derive(Clone, Debug)]
pub struct Column {
    /// The key.
    pub key: String,
    /// The quantity it is a value of.
    pub quantity: &'static Quantity,
    /// The finger, from 1, for per-finger and per-joint quantities.
    pub finger: Option<usize>,
    /// The joint, from 1 at the base, for per-joint quantities.
    pub joint: Option<usize>,
}

impl Column {
    fn new(quantity: &'static Quantity, finger: Option<usize>, joint: Option<usize>) -> Self {
        let mut key = quantity.name.to_owned();
        for index in [finger, joint].into_iter().flatten() {
            key.push('_');
            key.push_str(&index.to_string());
        }
        let suffix = quantity.unit.suffix();
        if !suffix.is_empty() {
            key.push('_');
            key.push_str(suffix);
        }
        Self {
            key,
            quantity,
            finger,
            joint,
        }
    }

    /// A readable label: the paper's symbol with the finger and joint, e.g. `q̇12`, `f_c1`.
    pub fn label(&self) -> String {
        let mut label = self.quantity.symbol.to_owned();
        for index in [self.finger, self.joint].into_iter().flatten() {
            label.push_str(&index.to_string());
        }
        label
    }

    fn indices(&self) -> (usize, usize) {
        (
            self.finger.map_or(0, |f| f - 1),
            self.joint.map_or(0, |k| k - 1),
        )
    }
}

/// The columns of a hand with `n_joints` joints per finger: the per-sample columns in the
/// order of [`QUANTITIES`], then the run-wide quantities.
#[derive(Clone, Debug)]
pub struct ColumnTable {
    n_joints: [usize; 2],
    samples: Vec<Column>,
    run: Vec<Column>,
}

impl ColumnTable {
    /// The table for fingers with `n_joints` joints (at most [`MAX_LINKS`] each are listed).
    pub fn new(n_joints: [usize; 2]) -> Self {
        let n_joints = n_joints.map(|n| n.min(MAX_LINKS));
        let (mut samples, mut run) = (Vec::new(), Vec::new());
        for q in QUANTITIES {
            let out = match q.scope {
                Scope::Sample => &mut samples,
                Scope::Run => &mut run,
            };
            match q.indexing {
                Indexing::Scalar => out.push(Column::new(q, None, None)),
                Indexing::PerFinger => {
                    out.extend((1..=2).map(|i| Column::new(q, Some(i), None)));
                }
                Indexing::PerJoint => {
                    for (i, &n) in n_joints.iter().enumerate() {
                        out.extend((1..=n).map(|k| Column::new(q, Some(i + 1), Some(k))));
                    }
                }
            }
        }
        Self {
            n_joints,
            samples,
            run,
        }
    }

    /// Joints per finger.
    pub fn n_joints(&self) -> [usize; 2] {
        self.n_joints
    }

    /// The per-sample columns, in row order.
    pub fn samples(&self) -> &[Column] {
        &self.samples
    }

    /// The run-wide quantities.
    pub fn run_wide(&self) -> &[Column] {
        &self.run
    }

    /// The per-sample column with key `key`, and its place in a row.
    pub fn sample_column(&self, key: &str) -> Option<(usize, &Column)> {
        self.samples.iter().enumerate().find(|(_, c)| c.key == key)
    }

    /// The key of `quantity` at `finger` and `joint` (from 1), if the table has that column.
    pub fn key_of(
        &self,
        quantity: &str,
        finger: Option<usize>,
        joint: Option<usize>,
    ) -> Option<&str> {
        self.samples
            .iter()
            .chain(&self.run)
            .find(|c| c.quantity.name == quantity && c.finger == finger && c.joint == joint)
            .map(|c| c.key.as_str())
    }

    /// Appends `o`'s values in the order of [`ColumnTable::samples`]. Allocates only to grow `out`.
    pub fn sample_values(&self, o: &Observables, out: &mut Vec<f64>) {
        let mut copy = *o;
        out.extend(self.samples.iter().map(|c| match c.quantity.place {
            Place::Sample(place) => {
                let (i, k) = c.indices();
                *place(&mut copy, i, k)
            }
            Place::Run(_) => f64::NAN,
        }));
    }

    /// The values of every sample of `samples`, column by column in one buffer:
    /// `out[c * samples.len() + r]` is column `c`'s value (in the order of
    /// [`ColumnTable::samples`]) at sample `r`, the transpose of [`ColumnTable::sample_values`]'s
    /// rows. One allocation; each column is a contiguous slice (a row view of a 2-D array).
    pub fn sample_columns(&self, samples: &[Observables]) -> Vec<f64> {
        let n = samples.len();
        if n == 0 {
            return Vec::new();
        }
        let places: Vec<_> = self
            .samples
            .iter()
            .map(|c| match c.quantity.place {
                Place::Sample(place) => Some((place, c.indices())),
                Place::Run(_) => None,
            })
            .collect();
        let mut out = vec![f64::NAN; places.len() * n];
        for (r, o) in samples.iter().enumerate() {
            let mut copy = *o;
            for (column, place) in out.chunks_exact_mut(n).zip(&places) {
                if let Some((place, (i, k))) = place {
                    column[r] = *place(&mut copy, *i, *k);
                }
            }
        }
        out
    }

    /// Appends the run-wide values of `checks` in the order of [`ColumnTable::run_wide`].
    pub fn run_values(&self, checks: &RunChecks, out: &mut Vec<f64>) {
        let mut copy = *checks;
        out.extend(self.run.iter().map(|c| match c.quantity.place {
            Place::Run(place) => *place(&mut copy),
            Place::Sample(_) => f64::NAN,
        }));
    }

    /// The sample back from a row of [`ColumnTable::sample_values`] (a row of the samples CSV or
    /// of a live frame); the quantities that have no column (`tip_m`, `contact_point_m`) are NaN.
    /// `None` when the row's length is not the table's.
    pub fn sample_of(&self, row: &[f64]) -> Option<Observables> {
        if row.len() != self.samples.len() {
            return None;
        }
        let mut o = unknown_sample();
        for (c, v) in self.samples.iter().zip(row) {
            if let Place::Sample(place) = c.quantity.place {
                let (i, k) = c.indices();
                *place(&mut o, i, k) = *v;
            }
        }
        Some(o)
    }
}

/// A sample whose every quantity is NaN.
fn unknown_sample() -> Observables {
    let nan2 = [f64::NAN; 2];
    let nan_point = Vec2::new(f64::NAN, f64::NAN);
    Observables {
        t_secs: f64::NAN,
        q_rad: [[f64::NAN; MAX_LINKS]; 2],
        qdot_rad_per_s: [[f64::NAN; MAX_LINKS]; 2],
        object_pose: [f64::NAN; 3],
        object_velocity: [f64::NAN; 3],
        normal_force_n: nan2,
        tangential_force_n: nan2,
        contact_force_n: nan2,
        desired_force_n: f64::NAN,
        delta_f_n: nan2,
        delta_lambda_n: nan2,
        delta_n_n: nan2,
        s_n_n_m: f64::NAN,
        force_angle_rad: nan2,
        force_angle_geometric_rad: nan2,
        alpha_rad: f64::NAN,
        phi0_rad: f64::NAN,
        phi_rad: f64::NAN,
        gamma_s_rad: f64::NAN,
        finger_angle_diff_rad: f64::NAN,
        phi0_plus_gamma_s_rad: f64::NAN,
        contact_angle_rad: nan2,
        interaction_length_m: f64::NAN,
        tip_distance_m: f64::NAN,
        line_angle_rad: f64::NAN,
        tip_m: [nan_point; 2],
        contact_point_m: [nan_point; 2],
        lyapunov_v_j: f64::NAN,
        dissipation_w: f64::NAN,
        dissipated_j: f64::NAN,
        kinetic_energy_j: f64::NAN,
        actuator_work_j: f64::NAN,
        friction_needed: nan2,
        max_position_residual_m: f64::NAN,
        max_velocity_residual_m_per_s: f64::NAN,
    }
}

/// The names of the per-sample columns of a hand with `n_joints` joints per finger, in row
/// order (the samples CSV's header).
pub fn column_names(n_joints: [usize; 2]) -> Vec<String> {
    ColumnTable::new(n_joints)
        .samples
        .into_iter()
        .map(|c| c.key)
        .collect()
}
