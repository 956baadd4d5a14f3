//! Health events: what can happen to a grasp during a run, which events stop it (the model's
//! equations no longer describe the system) and which are only recorded, and the health
//! functions the run loop watches to locate them.
//!
//! Every kind has a default [`Action`] ([`EventKind::default_action`]); a [`HealthPolicy`]
//! overrides it per kind. A recorded event is located by the same root finding as a stop,
//! re-arms only after its health function has cleared by [`EventKind::rearm_margin`], and is
//! kept up to [`MAX_RECORDED_PER_KIND`] times per kind (the rest are counted).

use crate::dynamics::DynamicsError;
use crate::math::PI;
use crate::model::Model;
use crate::pipeline::{Data, State};

/// The kinds of health event, in a fixed order (the order of [`EventKind::ALL`]). In JSON, the
/// [`EventKind::key`].
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// A normal force reached zero: the contact would separate.
    ContactLost,
    /// The friction needed, `|λ_i| / f_i`, exceeded the friction coefficient μ (watched only
    /// when the run has one).
    Slipping,
    /// The contact reached a sharp corner: the end of the shape's smooth region.
    LeftSmoothRegion,
    /// `|φ_ti|` reached 90°: the contact would leave the hemisphere for the side of the link.
    ContactOffFingertip,
    /// The two fingertips touch each other.
    FingertipsCollide,
    /// A finger passes through a kinematic singularity of its 3 × n Jacobian `[J_v; J_ω]`
    /// (for three joints, the middle joint at 0 or π). Nothing in the step inverts that
    /// matrix, so the run can go on.
    FingerSingular,
    /// A matrix the step factorises lost rank: the contact constraints' Schur complement
    /// `Aᵀ M_s⁻¹ A`, or a finger's mass matrix. There are no accelerations to go on with.
    Singular,
    /// The state became non-finite, a speed exceeded its bound, or the integrator could not
    /// keep its tolerance.
    Diverged,
}

/// Number of event kinds.
pub const N_KINDS: usize = 8;

impl EventKind {
    /// Every kind, in order.
    pub const ALL: [Self; N_KINDS] = [
        Self::ContactLost,
        Self::Slipping,
        Self::LeftSmoothRegion,
        Self::ContactOffFingertip,
        Self::FingertipsCollide,
        Self::FingerSingular,
        Self::Singular,
        Self::Diverged,
    ];

    /// The stable machine-readable key (`contact_lost`, `finger_singular`, …).
    pub fn key(self) -> &'static str {
        match self {
            Self::ContactLost => "contact_lost",
            Self::Slipping => "slipping",
            Self::LeftSmoothRegion => "left_smooth_region",
            Self::ContactOffFingertip => "contact_off_fingertip",
            Self::FingertipsCollide => "fingertips_collide",
            Self::FingerSingular => "finger_singular",
            Self::Singular => "singular",
            Self::Diverged => "diverged",
        }
    }

    /// The kind with this key.
    pub fn from_key(key: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.key() == key)
    }

    /// Position in [`EventKind::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// What a run does by default: [`Action::Stop`] where the model's equations no longer
    /// describe the system, [`Action::Record`] for [`EventKind::FingerSingular`].
    pub fn default_action(self) -> Action {
        match self {
            Self::FingerSingular => Action::Record,
            _ => Action::Stop,
        }
    }

    /// Whether a run can go on after the event: not after [`EventKind::Singular`] or
    /// [`EventKind::Diverged`], which leave no accelerations or no finite state.
    pub fn can_record(self) -> bool {
        !matches!(self, Self::Singular | Self::Diverged)
    }

    /// How far past zero the kind's health function must come back before a recorded event of
    /// the kind can fire again (in the function's unit; see [`health_functions`]): 1 mN for
    /// normal forces and the friction margin, 1° for the contact angle on the hemisphere,
    /// 0.1 mm of tip clearance, a Jacobian measure back above twice its threshold.
    pub fn rearm_margin(self) -> f64 {
        match self {
            Self::ContactLost | Self::Slipping => 1e-3,
            Self::LeftSmoothRegion => 0.5,
            Self::ContactOffFingertip => PI / 180.0,
            Self::FingertipsCollide => 1e-4,
            Self::FingerSingular => SINGULAR_MANIPULABILITY_FRACTION,
            Self::Singular | Self::Diverged => 0.0,
        }
    }
}

/// What a run does when an event occurs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum Action {
    /// The run ends at the located time with the event as its status.
    Stop,
    /// The event is recorded with its located time and the run goes on.
    Record,
}

impl Action {
    /// `stop` or `record`.
    pub fn key(self) -> &'static str {
        match self {
            Self::Stop => "stop",
            Self::Record => "record",
        }
    }
}

/// The action of every event kind. The default is each kind's
/// [`default_action`](EventKind::default_action).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HealthPolicy {
    actions: [Action; N_KINDS],
}

impl Default for HealthPolicy {
    fn default() -> Self {
        Self {
            actions: EventKind::ALL.map(EventKind::default_action),
        }
    }
}

/// A policy that cannot be kept.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{} cannot be recorded: the run has no way to go on after it", kind.key())]
pub struct PolicyError {
    /// The kind asked to be recorded.
    pub kind: EventKind,
}

impl HealthPolicy {
    /// What the run does on `kind`.
    pub fn action(&self, kind: EventKind) -> Action {
        self.actions[kind.index()]
    }

    /// This policy with `kind` set to `action`.
    ///
    /// # Errors
    /// [`PolicyError`] for [`Action::Record`] of a kind that cannot be recorded.
    pub fn with(mut self, kind: EventKind, action: Action) -> Result<Self, PolicyError> {
        if action == Action::Record && !kind.can_record() {
            return Err(PolicyError { kind });
        }
        self.actions[kind.index()] = action;
        Ok(self)
    }
}

/// One health event: its kind and where it happened. Fingers are numbered as in the paper
/// (1, 2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Event {
    /// See [`EventKind::ContactLost`].
    ContactLost {
        /// The finger.
        finger: usize,
    },
    /// See [`EventKind::Slipping`].
    Slipping {
        /// The finger.
        finger: usize,
    },
    /// See [`EventKind::LeftSmoothRegion`].
    LeftSmoothRegion {
        /// The finger.
        finger: usize,
        /// The corner's index on the shape.
        corner: usize,
    },
    /// See [`EventKind::ContactOffFingertip`].
    ContactOffFingertip {
        /// The finger.
        finger: usize,
    },
    /// See [`EventKind::FingertipsCollide`].
    FingertipsCollide,
    /// See [`EventKind::FingerSingular`].
    FingerSingular {
        /// The finger.
        finger: usize,
    },
    /// See [`EventKind::Singular`].
    Singular {
        /// The finger whose mass matrix failed; `None` for the contact constraints.
        finger: Option<usize>,
    },
    /// See [`EventKind::Diverged`].
    Diverged,
}

impl Event {
    /// The event's kind.
    pub fn kind(&self) -> EventKind {
        match self {
            Self::ContactLost { .. } => EventKind::ContactLost,
            Self::Slipping { .. } => EventKind::Slipping,
            Self::LeftSmoothRegion { .. } => EventKind::LeftSmoothRegion,
            Self::ContactOffFingertip { .. } => EventKind::ContactOffFingertip,
            Self::FingertipsCollide => EventKind::FingertipsCollide,
            Self::FingerSingular { .. } => EventKind::FingerSingular,
            Self::Singular { .. } => EventKind::Singular,
            Self::Diverged => EventKind::Diverged,
        }
    }

    /// The kind's key.
    pub fn key(&self) -> &'static str {
        self.kind().key()
    }

    /// The finger (1 or 2), when one finger is concerned.
    pub fn finger(&self) -> Option<usize> {
        match *self {
            Self::ContactLost { finger }
            | Self::Slipping { finger }
            | Self::LeftSmoothRegion { finger, .. }
            | Self::ContactOffFingertip { finger }
            | Self::FingerSingular { finger } => Some(finger),
            Self::Singular { finger } => finger,
            Self::FingertipsCollide | Self::Diverged => None,
        }
    }

    /// The sharp corner reached, for [`Event::LeftSmoothRegion`].
    pub fn corner(&self) -> Option<usize> {
        match *self {
            Self::LeftSmoothRegion { corner, .. } => Some(corner),
            _ => None,
        }
    }

    /// The event a failed stage 4 stands for: a factorisation that lost rank is
    /// [`Event::Singular`] (naming the finger for its mass matrix), a non-finite state
    /// [`Event::Diverged`].
    pub fn of_dynamics_error(e: &DynamicsError) -> Self {
        match *e {
            DynamicsError::SingularConstraints { .. } => Self::Singular { finger: None },
            DynamicsError::MassMatrix { finger } => Self::Singular {
                finger: Some(finger + 1),
            },
            DynamicsError::NonFinite => Self::Diverged,
        }
    }
}

/// An event as it happened in a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimedEvent {
    /// What happened.
    pub event: Event,
    /// When (s), located to within the run's event tolerance.
    pub time_secs: f64,
    /// What the run did.
    pub action: Action,
}

/// At most this many events of one kind are kept in a run's [`EventLog`]; the rest are counted.
pub const MAX_RECORDED_PER_KIND: usize = 100;

/// The events of a run in time order: every recorded one (up to [`MAX_RECORDED_PER_KIND`] of a
/// kind, the rest counted) and the stop, if the run stopped.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EventLog {
    events: Vec<TimedEvent>,
    kept: [usize; N_KINDS],
    suppressed: [u64; N_KINDS],
}

impl EventLog {
    /// An empty log with room for every event it can keep (so that recording allocates
    /// nothing during the step).
    pub fn with_capacity() -> Self {
        Self {
            events: Vec::with_capacity(N_KINDS * MAX_RECORDED_PER_KIND + 1),
            ..Self::default()
        }
    }

    /// Adds an event (a stop is always kept).
    pub fn push(&mut self, e: TimedEvent) {
        let k = e.event.kind().index();
        if e.action == Action::Record && self.kept[k] >= MAX_RECORDED_PER_KIND {
            self.suppressed[k] += 1;
            return;
        }
        self.kept[k] += 1;
        self.events.push(e);
    }

    /// The kept events, in time order.
    pub fn events(&self) -> &[TimedEvent] {
        &self.events
    }

    /// Recorded events of each kind (in [`EventKind::ALL`] order) beyond the kept ones.
    pub fn suppressed(&self) -> &[u64; N_KINDS] {
        &self.suppressed
    }

    /// Every recorded (not stopping) event, kept or counted.
    pub fn warnings(&self) -> u64 {
        let kept = self
            .events
            .iter()
            .filter(|e| e.action == Action::Record)
            .count() as u64;
        kept + self.suppressed.iter().sum::<u64>()
    }
}

/// Manipulability `√det(J Jᵀ)` below this fraction of the finger's squared reach counts as a
/// finger passing through a kinematic singularity ([`EventKind::FingerSingular`]). For the
/// paper's fingers (reach 0.09 m, `l1 l2 = 1.2e-3 m²`) that is `|sin q2| < 6.75e-4`, within
/// 0.039° of the outstretched middle joint.
pub const SINGULAR_MANIPULABILITY_FRACTION: f64 = 1e-4;

/// Number of health functions watched per step.
pub const N_HEALTH: usize = 12;

/// What each health function watches: its kind and its finger (0-based), if any.
pub const HEALTH_FUNCTIONS: [(EventKind, Option<usize>); N_HEALTH] = [
    (EventKind::ContactLost, Some(0)),
    (EventKind::ContactLost, Some(1)),
    (EventKind::Slipping, Some(0)),
    (EventKind::Slipping, Some(1)),
    (EventKind::LeftSmoothRegion, Some(0)),
    (EventKind::LeftSmoothRegion, Some(1)),
    (EventKind::ContactOffFingertip, Some(0)),
    (EventKind::ContactOffFingertip, Some(1)),
    (EventKind::FingertipsCollide, None),
    (EventKind::FingerSingular, Some(0)),
    (EventKind::FingerSingular, Some(1)),
    (EventKind::Diverged, None),
];

/// The health functions (positive = healthy) at a state, in [`HEALTH_FUNCTIONS`] order:
/// normal forces `f_i` (N); the friction margins `μ f_i − |λ_i|` (N, 1 without μ); ±1 for a
/// contact in the smooth region or at a corner; `90° − |φ_ti|` (rad); the tip clearance
/// `‖p_t2 − p_t1‖ − 2r` (m); each finger's manipulability over its squared reach minus
/// [`SINGULAR_MANIPULABILITY_FRACTION`] (1 for fingers of fewer than three joints, which are
/// never full rank); the speed margin `max_speed − max |ẋ_k|` (−1 when not finite).
pub fn health_functions(
    model: &Model,
    friction_coefficient: Option<f64>,
    max_speed: f64,
    state: &State,
    data: &Data,
) -> [f64; N_HEALTH] {
    let mut h = [1.0; N_HEALTH];
    let forces = &data.dynamics.multipliers_n;
    for i in 0..2 {
        h[i] = forces[i];
        if let Some(mu) = friction_coefficient {
            h[2 + i] = mu * forces[i] - forces[2 + i].abs();
        }
        h[4 + i] = if data.contact.frames[i].corner.is_some() {
            -1.0
        } else {
            1.0
        };
        h[6 + i] = 0.5 * PI - data.contact.frames[i].phi_t_rad.abs();
        let finger = &model.fingers()[i];
        if finger.n_joints() >= 3 {
            let reach = finger.reach_m();
            h[9 + i] = data.fingers[i].manipulability() / (reach * reach)
                - SINGULAR_MANIPULABILITY_FRACTION;
        }
    }
    h[8] = (data.fingers[1].tip_m() - data.fingers[0].tip_m()).norm() - 2.0 * model.tip_radius_m();
    let n = model.n_dof();
    let speed = state.xdot[..n].iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    h[11] = if speed.is_finite() {
        max_speed - speed
    } else {
        -1.0
    };
    h
}

/// The event health function `k` stands for at `data` (a corner is read from the contact).
pub fn event_of(k: usize, data: &Data) -> Event {
    let (kind, finger_index) = HEALTH_FUNCTIONS[k];
    let finger = finger_index.map_or(0, |i| i + 1);
    match kind {
        EventKind::ContactLost => Event::ContactLost { finger },
        EventKind::Slipping => Event::Slipping { finger },
        EventKind::LeftSmoothRegion => Event::LeftSmoothRegion {
            finger,
            corner: data.contact.frames[finger - 1].corner.unwrap_or(0),
        },
        EventKind::ContactOffFingertip => Event::ContactOffFingertip { finger },
        EventKind::FingertipsCollide => Event::FingertipsCollide,
        EventKind::FingerSingular => Event::FingerSingular { finger },
        EventKind::Singular => Event::Singular {
            finger: finger_index.map(|i| i + 1),
        },
        EventKind::Diverged => Event::Diverged,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_round_trip_and_are_unique() {
        for (i, kind) in EventKind::ALL.into_iter().enumerate() {
            assert_eq!(kind.index(), i);
            assert_eq!(EventKind::from_key(kind.key()), Some(kind));
        }
        assert_eq!(EventKind::from_key("nope"), None);
    }

    #[test]
    fn serde_names_are_the_keys() {
        for kind in EventKind::ALL {
            let json = serde_json::to_string(&kind).expect("json");
            assert_eq!(json, format!("\"{}\"", kind.key()));
        }
        for action in [Action::Stop, Action::Record] {
            let json = serde_json::to_string(&action).expect("json");
            assert_eq!(json, format!("\"{}\"", action.key()));
        }
    }

    #[test]
    fn every_kind_stops_by_default_except_finger_singular() {
        let policy = HealthPolicy::default();
        for kind in EventKind::ALL {
            let expected = if kind == EventKind::FingerSingular {
                Action::Record
            } else {
                Action::Stop
            };
            assert_eq!(policy.action(kind), expected, "{}", kind.key());
            assert_eq!(kind.default_action(), expected, "{}", kind.key());
        }
    }

    #[test]
    fn a_policy_overrides_one_kind_and_refuses_to_record_what_cannot_go_on() {
        let policy = HealthPolicy::default()
            .with(EventKind::FingerSingular, Action::Stop)
            .and_then(|p| p.with(EventKind::Slipping, Action::Record))
            .expect("valid");
        assert_eq!(policy.action(EventKind::FingerSingular), Action::Stop);
        assert_eq!(policy.action(EventKind::Slipping), Action::Record);
        assert_eq!(policy.action(EventKind::ContactLost), Action::Stop);
        for kind in [EventKind::Singular, EventKind::Diverged] {
            let err = HealthPolicy::default()
                .with(kind, Action::Record)
                .expect_err("cannot go on");
            assert_eq!(err.kind, kind);
            assert!(err.to_string().starts_with(kind.key()), "{err}");
        }
    }

    #[test]
    fn health_functions_name_their_own_finger() {
        let data = Data::default();
        for (k, (kind, finger)) in HEALTH_FUNCTIONS.into_iter().enumerate() {
            let event = event_of(k, &data);
            assert_eq!(event.kind(), kind, "function {k}");
            assert_eq!(event.finger(), finger.map(|i| i + 1), "function {k}");
        }
        assert_eq!(event_of(9, &data), Event::FingerSingular { finger: 1 });
        assert_eq!(event_of(10, &data), Event::FingerSingular { finger: 2 });
    }

    #[test]
    fn a_failed_factorisation_is_singular_and_a_non_finite_state_diverged() {
        assert_eq!(
            Event::of_dynamics_error(&DynamicsError::MassMatrix { finger: 0 }),
            Event::Singular { finger: Some(1) }
        );
        assert_eq!(
            Event::of_dynamics_error(&DynamicsError::SingularConstraints {
                relative_pivot: 0.0
            }),
            Event::Singular { finger: None }
        );
        assert_eq!(
            Event::of_dynamics_error(&DynamicsError::NonFinite),
            Event::Diverged
        );
    }

    #[test]
    fn the_log_keeps_a_bounded_number_per_kind_and_counts_the_rest() {
        let mut log = EventLog::with_capacity();
        let capacity = log.events.capacity();
        for k in 0..(MAX_RECORDED_PER_KIND + 7) {
            log.push(TimedEvent {
                event: Event::FingerSingular { finger: 1 },
                time_secs: k as f64,
                action: Action::Record,
            });
        }
        log.push(TimedEvent {
            event: Event::ContactLost { finger: 2 },
            time_secs: 1e3,
            action: Action::Stop,
        });
        assert_eq!(log.events().len(), MAX_RECORDED_PER_KIND + 1);
        assert_eq!(log.suppressed()[EventKind::FingerSingular.index()], 7);
        assert_eq!(log.warnings(), (MAX_RECORDED_PER_KIND + 7) as u64);
        assert_eq!(log.events.capacity(), capacity, "no reallocation");
    }
}
