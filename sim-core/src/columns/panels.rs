//! [`PANELS`] and [`FIGURES`]: the one grouping of the quantities into the paper's plots, used
//! by the SVG/PNG figures, the Rerun blueprint and the playground's plots alike.

use super::Unit;
use super::quantities::{QUANTITIES, Quantity, Scope, quantity};

/// One time-series plot: the quantities whose [`Quantity::panel`] is its id, against time,
/// with reference lines (dashed) drawn from other quantities.
#[derive(Clone, Copy, Debug)]
pub struct Panel {
    /// Its id: a `snake_case` name (also the Rerun entity path under `plots/`).
    pub id: &'static str,
    /// Its title, with the paper's figure or equation where it has one.
    pub title: &'static str,
    /// The y axis' label, without the unit.
    pub axis: &'static str,
    /// The quantities drawn as reference lines (what the others converge to), by name.
    pub references: &'static [&'static str],
    /// Whether the playground shows it without being asked.
    pub playground: bool,
}

impl Panel {
    /// The quantities it plots as data, in the order of [`QUANTITIES`] (references excluded).
    pub fn series(&self) -> impl Iterator<Item = &'static Quantity> + '_ {
        QUANTITIES.iter().filter(move |q| {
            q.scope == Scope::Sample
                && q.panel == Some(self.id)
                && !self.references.contains(&q.name)
        })
    }

    /// Its reference quantities.
    pub fn reference_quantities(&self) -> impl Iterator<Item = &'static Quantity> + '_ {
        self.references.iter().filter_map(|name| quantity(name))
    }

    /// The unit of its values (every series and reference of a panel has the same unit).
    pub fn unit(&self) -> Unit {
        self.series().next().map_or(Unit::Dimensionless, |q| q.unit)
    }
}

const fn panel(
    id: &'static str,
    title: &'static str,
    axis: &'static str,
    references: &'static [&'static str],
    playground: bool,
) -> Panel {
    Panel {
        id,
        title,
        axis,
        references,
        playground,
    }
}

/// Every panel: the paper's figures first (in the playground's order), then the rest.
pub const PANELS: &[Panel] = &[
    panel(
        "grasping_force",
        "Grasping force f_ci and f_d (Figs. 11, 16)",
        "f_c",
        &["f_d"],
        true,
    ),
    panel(
        "shaping",
        "Finger shaping: φ2 − φ1 → φ0 + γs (eq. 27)",
        "angle",
        &["phi0_plus_gamma_s"],
        true,
    ),
    panel(
        "force_angles",
        "Force angles atan(λ_i / f_i) → ±φ0 (eq. 21, Fig. 12a)",
        "angle",
        &["phi0"],
        true,
    ),
    panel(
        "force_angles_geometric",
        "Force angles from the geometry, α ± φ0 (eq. 1, Figs. 12b, 14)",
        "angle",
        &["phi0"],
        false,
    ),
    panel("angles", "α, φ0 and φ (Fig. 13)", "angle", &[], true),
    panel(
        "normal_force_errors",
        "Normal force errors Δf_i (eq. 14, Fig. 10a)",
        "Δf",
        &[],
        true,
    ),
    panel(
        "tangential_force_errors",
        "Tangential force errors Δλ_i (eq. 15, Fig. 10b)",
        "Δλ",
        &[],
        true,
    ),
    panel(
        "shaping_force_errors",
        "ΔN_i (eq. 16, Fig. 10c)",
        "ΔN",
        &[],
        true,
    ),
    panel(
        "energy",
        "V (eq. 30), ∫W, kinetic energy and actuator work",
        "energy",
        &[],
        true,
    ),
    panel(
        "joint_velocities",
        "Joint velocities q̇ (Fig. 8)",
        "q̇",
        &[],
        true,
    ),
    panel(
        "object_velocity",
        "Object velocity (Fig. 9)",
        "velocity",
        &[],
        true,
    ),
    panel(
        "object_angular_velocity",
        "Object angular velocity (Fig. 9)",
        "θ̇_o",
        &[],
        true,
    ),
    panel(
        "object_position",
        "Object position (Fig. 15)",
        "position",
        &[],
        false,
    ),
    panel(
        "object_orientation",
        "Object orientation θ_o (Fig. 15)",
        "θ_o",
        &[],
        false,
    ),
    panel("joint_angles", "Joint angles q", "q", &[], false),
    panel("dissipation", "W (eq. 31)", "W", &[], false),
    panel(
        "contact_forces",
        "Normal f_i and tangential λ_i contact forces",
        "force",
        &[],
        false,
    ),
    panel("s_n", "S_N (eq. 17)", "S_N", &[], false),
    panel(
        "contact_angles",
        "Contact angles φ_ti and the angle of t1t2 to c1c2",
        "angle",
        &[],
        false,
    ),
    panel(
        "lengths",
        "Interaction length l and fingertip distance",
        "length",
        &[],
        false,
    ),
    panel(
        "friction",
        "Friction needed |λ_i| / f_i",
        "|λ|/f",
        &[],
        false,
    ),
    panel(
        "position_residual",
        "Largest constraint position residual",
        "residual",
        &[],
        false,
    ),
    panel(
        "velocity_residual",
        "Largest constraint velocity residual",
        "residual",
        &[],
        false,
    ),
];

/// The panel with id `id`.
pub fn panel_of(id: &str) -> Option<&'static Panel> {
    PANELS.iter().find(|p| p.id == id)
}

/// A figure: panels drawn one above the other under one title.
#[derive(Clone, Copy, Debug)]
pub struct Figure {
    /// Its id (the name of the service's figure artifact).
    pub id: &'static str,
    /// Its title.
    pub title: &'static str,
    /// Its panels, by id.
    pub panels: &'static [&'static str],
}

impl Figure {
    /// Its panels.
    pub fn panel_list(&self) -> impl Iterator<Item = &'static Panel> + '_ {
        self.panels.iter().filter_map(|id| panel_of(id))
    }
}

const fn figure(id: &'static str, title: &'static str, panels: &'static [&'static str]) -> Figure {
    Figure { id, title, panels }
}

/// The paper's time-response figures (Figs. 8–16), each a list of [`PANELS`].
pub const FIGURES: &[Figure] = &[
    figure(
        "joint_velocities",
        "joint angular velocities (Fig. 8)",
        &["joint_velocities"],
    ),
    figure(
        "object_velocities",
        "object translational and angular velocities (Fig. 9)",
        &["object_velocity", "object_angular_velocity"],
    ),
    figure(
        "force_errors",
        "force errors (Fig. 10)",
        &[
            "normal_force_errors",
            "tangential_force_errors",
            "shaping_force_errors",
        ],
    ),
    figure(
        "grasping_force",
        "grasping force (Figs. 11, 16)",
        &["grasping_force"],
    ),
    figure(
        "force_angles",
        "force angles (Fig. 12)",
        &["force_angles", "force_angles_geometric"],
    ),
    figure("angles", "angles α, φ0 and φ (Fig. 13)", &["angles"]),
    figure(
        "force_angles_and_phi0",
        "force angles and φ0 (Fig. 14)",
        &["force_angles_geometric"],
    ),
    figure(
        "object_pose",
        "object position and orientation (Fig. 15)",
        &["object_position", "object_orientation"],
    ),
];

/// The figure with id `id`.
pub fn figure_of(id: &str) -> Option<&'static Figure> {
    FIGURES.iter().find(|f| f.id == id)
}
