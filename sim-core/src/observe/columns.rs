//! The observables as named columns: [`ColumnName`], [`column_names`] and the one visitor that lists names and values in the same order.

use super::Observables;
use crate::math::Vec2;
use crate::model::MAX_LINKS;

/// The name of one column of [`Observables::columns`]: `{stem}{finger}_{index}_{unit}`, the
/// parts that are absent left out with their underscore (`t_s`, `q1_2_rad`, `f_c_1_n`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ColumnName {
    /// The quantity, e.g. `q`, `f_c`, `x_o`.
    pub stem: &'static str,
    /// The finger (1, 2) written right after the stem, for per-joint columns (`q1_…`).
    pub finger: Option<usize>,
    /// The joint (per-joint columns) or the finger (per-finger pairs), from 1.
    pub index: Option<usize>,
    /// The unit, e.g. `rad`, `n`, `m_per_s`.
    pub unit: &'static str,
}

impl core::fmt::Display for ColumnName {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.stem)?;
        if let Some(finger) = self.finger {
            write!(f, "{finger}")?;
        }
        if let Some(index) = self.index {
            write!(f, "_{index}")?;
        }
        write!(f, "_{}", self.unit)
    }
}

/// The names of [`Observables::columns`] for a hand with `n_joints` joints per finger, in
/// order (those of the server's samples CSV): `t_s`, the joint angles `q{i}_{k}_rad`, the
/// joint rates `qdot{i}_{k}_rad_per_s`, the object pose and velocity, then the forces, the
/// force errors, the angles, lengths, energies and residuals of [`Observables`].
pub fn column_names(n_joints: [usize; 2]) -> Vec<String> {
    let mut names = Vec::new();
    Observables::visit_columns(None, n_joints, &mut |name, _| names.push(name.to_string()));
    names
}

impl Observables {
    /// Appends this sample's values in the order of [`column_names`] for a hand with
    /// `n_joints` joints per finger (at most [`MAX_LINKS`] each). Allocates only to grow `out`.
    pub fn columns(&self, n_joints: [usize; 2], out: &mut Vec<f64>) {
        let mut copy = *self;
        Self::visit_columns(Some(&mut copy), n_joints, &mut |_, v| {
            out.push(v.map_or(f64::NAN, |v| *v));
        });
    }

    /// The sample back from a row of [`Observables::columns`] (e.g. a row of the samples CSV
    /// or of a live frame); the quantities that have no column (`tip_m`, `contact_point_m`)
    /// are NaN. `None` when the row's length is not that of [`column_names`]`(n_joints)`.
    pub fn from_columns(n_joints: [usize; 2], row: &[f64]) -> Option<Self> {
        let nan2 = [f64::NAN; 2];
        let nan_point = Vec2::new(f64::NAN, f64::NAN);
        let mut o = Self {
            t_secs: f64::NAN,
            q_rad: [[f64::NAN; MAX_LINKS]; 2],
            qdot_rad_per_s: [[f64::NAN; MAX_LINKS]; 2],
            object_pose: [f64::NAN; 3],
            object_velocity: [f64::NAN; 3],
            normal_force_n: nan2,
            tangential_force_n: nan2,
            contact_force_n: nan2,
            delta_f_n: nan2,
            delta_lambda_n: nan2,
            delta_n_n: nan2,
            s_n_nm: f64::NAN,
            force_angle_rad: nan2,
            force_angle_geometric_rad: nan2,
            alpha_rad: f64::NAN,
            phi0_rad: f64::NAN,
            phi_rad: f64::NAN,
            gamma_s_rad: f64::NAN,
            finger_angle_diff_rad: f64::NAN,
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
        };
        let mut values = row.iter();
        let mut complete = true;
        Self::visit_columns(
            Some(&mut o),
            n_joints,
            &mut |_, place| match (values.next(), place) {
                (Some(v), Some(place)) => *place = *v,
                _ => complete = false,
            },
        );
        (complete && values.next().is_none()).then_some(o)
    }

    /// The column table, the one list of the columns: calls `f` with each column's name and
    /// its place in `o` (none without a sample), to read or to write.
    fn visit_columns(
        o: Option<&mut Self>,
        n_joints: [usize; 2],
        f: &mut dyn FnMut(ColumnName, Option<&mut f64>),
    ) {
        let mut c = ColumnVisitor { o, f };
        c.single("t", "s", |o| &mut o.t_secs);
        for (i, &n) in n_joints.iter().enumerate() {
            for k in 0..n.min(MAX_LINKS) {
                c.emit("q", Some(i + 1), Some(k + 1), "rad", &|o| {
                    &mut o.q_rad[i][k]
                });
            }
        }
        for (i, &n) in n_joints.iter().enumerate() {
            for k in 0..n.min(MAX_LINKS) {
                c.emit("qdot", Some(i + 1), Some(k + 1), "rad_per_s", &|o| {
                    &mut o.qdot_rad_per_s[i][k]
                });
            }
        }
        c.single("x_o", "m", |o| &mut o.object_pose[0]);
        c.single("y_o", "m", |o| &mut o.object_pose[1]);
        c.single("theta_o", "rad", |o| &mut o.object_pose[2]);
        c.single("xdot_o", "m_per_s", |o| &mut o.object_velocity[0]);
        c.single("ydot_o", "m_per_s", |o| &mut o.object_velocity[1]);
        c.single("thetadot_o", "rad_per_s", |o| &mut o.object_velocity[2]);
        c.pair("f", "n", |o| &mut o.normal_force_n);
        c.pair("lambda", "n", |o| &mut o.tangential_force_n);
        c.pair("f_c", "n", |o| &mut o.contact_force_n);
        c.pair("delta_f", "n", |o| &mut o.delta_f_n);
        c.pair("delta_lambda", "n", |o| &mut o.delta_lambda_n);
        c.pair("delta_n", "n", |o| &mut o.delta_n_n);
        c.single("s_n", "nm", |o| &mut o.s_n_nm);
        c.pair("phi_f", "rad", |o| &mut o.force_angle_rad);
        c.pair("phi_f_geometric", "rad", |o| {
            &mut o.force_angle_geometric_rad
        });
        c.single("alpha", "rad", |o| &mut o.alpha_rad);
        c.single("phi0", "rad", |o| &mut o.phi0_rad);
        c.single("phi", "rad", |o| &mut o.phi_rad);
        c.single("gamma_s", "rad", |o| &mut o.gamma_s_rad);
        c.single("phi2_minus_phi1", "rad", |o| &mut o.finger_angle_diff_rad);
        c.pair("phi_t", "rad", |o| &mut o.contact_angle_rad);
        c.single("interaction_length", "m", |o| &mut o.interaction_length_m);
        c.single("tip_distance", "m", |o| &mut o.tip_distance_m);
        c.single("line_angle", "rad", |o| &mut o.line_angle_rad);
        c.single("v", "j", |o| &mut o.lyapunov_v_j);
        c.single("w", "w", |o| &mut o.dissipation_w);
        c.single("dissipated", "j", |o| &mut o.dissipated_j);
        c.single("kinetic_energy", "j", |o| &mut o.kinetic_energy_j);
        c.single("actuator_work", "j", |o| &mut o.actuator_work_j);
        c.pair("friction_needed", "1", |o| &mut o.friction_needed);
        c.single("max_position_residual", "m", |o| {
            &mut o.max_position_residual_m
        });
        c.single("max_velocity_residual", "m_per_s", |o| {
            &mut o.max_velocity_residual_m_per_s
        });
    }
}

/// Walks the column table of [`Observables::visit_columns`].
pub(super) struct ColumnVisitor<'a, 'f> {
    pub(super) o: Option<&'a mut Observables>,
    pub(super) f: &'f mut dyn FnMut(ColumnName, Option<&mut f64>),
}

impl ColumnVisitor<'_, '_> {
    fn emit(
        &mut self,
        stem: &'static str,
        finger: Option<usize>,
        index: Option<usize>,
        unit: &'static str,
        place: &dyn Fn(&mut Observables) -> &mut f64,
    ) {
        let name = ColumnName {
            stem,
            finger,
            index,
            unit,
        };
        (self.f)(name, self.o.as_deref_mut().map(place));
    }

    fn single(
        &mut self,
        stem: &'static str,
        unit: &'static str,
        place: fn(&mut Observables) -> &mut f64,
    ) {
        self.emit(stem, None, None, unit, &place);
    }

    fn pair(
        &mut self,
        stem: &'static str,
        unit: &'static str,
        place: fn(&mut Observables) -> &mut [f64; 2],
    ) {
        for i in 0..2 {
            self.emit(stem, None, Some(i + 1), unit, &|o| &mut place(o)[i]);
        }
    }
}
