//! [`RunChecks`]: the numerical health of a run, from its samples — all at once
//! ([`RunChecks::from_samples`]) or one sample at a time ([`ChecksTracker`]), with the same
//! result; [`CheckValues`], the six scalars of a sample they read.

use super::Observables;
use crate::simulation::SampleView;

/// The six scalars of one sample that the run checks read, and nothing else: what
/// [`Observables`] holds under the same names, computed by the same code
/// ([`CheckValues::from_view`] is how [`Observables::from_view`] fills them), from stages 1–2
/// and the state only.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CheckValues {
    /// `V` (eq. 30, J); NaN for laws without a potential.
    pub lyapunov_v_j: f64,
    /// `∫₀ᵗ W dt` (J).
    pub dissipated_j: f64,
    /// Kinetic energy `½ ẋᵀ M_s ẋ` (J).
    pub kinetic_energy_j: f64,
    /// `∫₀ᵗ uᵀq̇ dt`: work of the joint torques (J).
    pub actuator_work_j: f64,
    /// Largest position residual of the four constraints (m).
    pub max_position_residual_m: f64,
    /// Largest velocity residual `|Aᵀẋ|` (m/s).
    pub max_velocity_residual_m_per_s: f64,
}

impl CheckValues {
    /// The values of a sample. Reads only the state and stages 1–2 of the view's data
    /// (kinematics, contact), so it may be given a sample evaluated no further
    /// ([`crate::simulation::GeometrySample`]).
    pub fn from_view(view: &SampleView<'_>) -> Self {
        let contact = &view.data.contact;
        // `V` as [`SampleView::lyapunov_v_j`] adds them, the kinetic energy evaluated once.
        let kinetic_energy_j = view.kinetic_energy_j();
        Self {
            lyapunov_v_j: view
                .potential_j()
                .map_or(f64::NAN, |p| p + kinetic_energy_j),
            dissipated_j: view.state.dissipated_j,
            kinetic_energy_j,
            actuator_work_j: view.state.actuator_work_j,
            max_position_residual_m: contact
                .position_residual_m
                .iter()
                .fold(0.0, |m, v| m.max(v.abs())),
            max_velocity_residual_m_per_s: contact
                .velocity_residual_m_per_s
                .iter()
                .fold(0.0, |m, v| m.max(v.abs())),
        }
    }

    /// The values an [`Observables`] holds.
    pub fn of(o: &Observables) -> Self {
        Self {
            lyapunov_v_j: o.lyapunov_v_j,
            dissipated_j: o.dissipated_j,
            kinetic_energy_j: o.kinetic_energy_j,
            actuator_work_j: o.actuator_work_j,
            max_position_residual_m: o.max_position_residual_m,
            max_velocity_residual_m_per_s: o.max_velocity_residual_m_per_s,
        }
    }
}

/// Numerical health of a run, from its samples: the run-wide quantities of the column table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunChecks {
    /// For laws with a potential (the shaping controller), the largest
    /// `|V(t) + ∫₀ᵗ W dt − V(0)| / V(0)` (eqs. 30–31); for the others the largest
    /// `|T(t) − T(0) − ∫₀ᵗ uᵀq̇ dt|` relative to the largest kinetic energy or work seen
    /// (the work–energy balance: constraint forces do no work).
    pub energy_balance_rel_err: f64,
    /// The largest position residual of the contact and rolling constraints (m).
    pub max_position_residual_m: f64,
    /// The largest velocity residual of the constraints (m/s).
    pub max_velocity_residual_m_per_s: f64,
}

impl RunChecks {
    /// The checks over a run's samples (NaN for an empty run).
    pub fn from_samples(samples: &[Observables]) -> Self {
        let mut tracker = ChecksTracker::default();
        for o in samples {
            tracker.add(o);
        }
        tracker.checks()
    }
}

/// [`RunChecks`] kept up to date sample by sample (live sessions, sweeps), without keeping the
/// samples: the same values as [`RunChecks::from_samples`] over the samples added.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ChecksTracker {
    /// `V(0)` (laws with a potential) or `T(0)`, from the first sample.
    first: Option<(f64, f64)>,
    /// Largest absolute energy-balance error.
    max_error: f64,
    /// Largest kinetic energy or |work| (laws without a potential).
    scale: f64,
    max_position_residual_m: f64,
    max_velocity_residual_m_per_s: f64,
}

impl ChecksTracker {
    /// Takes one more sample into account.
    pub fn add(&mut self, o: &Observables) {
        self.add_values(&CheckValues::of(o));
    }

    /// Takes one more sample into account from its [`CheckValues`] alone: the same as
    /// [`ChecksTracker::add`] of its observables.
    pub fn add_values(&mut self, o: &CheckValues) {
        let (v0, t0) = *self
            .first
            .get_or_insert((o.lyapunov_v_j, o.kinetic_energy_j));
        let error = if v0.is_finite() {
            o.lyapunov_v_j + o.dissipated_j - v0
        } else {
            self.scale = self
                .scale
                .max(o.kinetic_energy_j)
                .max(o.actuator_work_j.abs());
            o.kinetic_energy_j - t0 - o.actuator_work_j
        };
        self.max_error = self.max_error.max(error.abs());
        self.max_position_residual_m = self.max_position_residual_m.max(o.max_position_residual_m);
        self.max_velocity_residual_m_per_s = self
            .max_velocity_residual_m_per_s
            .max(o.max_velocity_residual_m_per_s);
    }

    /// The checks over the samples added so far (NaN before the first).
    pub fn checks(&self) -> RunChecks {
        let Some((v0, _)) = self.first else {
            return RunChecks {
                energy_balance_rel_err: f64::NAN,
                max_position_residual_m: f64::NAN,
                max_velocity_residual_m_per_s: f64::NAN,
            };
        };
        let scale = if v0.is_finite() {
            v0
        } else {
            self.scale.max(f64::MIN_POSITIVE)
        };
        RunChecks {
            energy_balance_rel_err: self.max_error / scale,
            max_position_residual_m: self.max_position_residual_m,
            max_velocity_residual_m_per_s: self.max_velocity_residual_m_per_s,
        }
    }
}
