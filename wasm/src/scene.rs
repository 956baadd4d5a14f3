//! What to draw, flat: sim-core's [`Scene`] of a state (and the contact frames' tangents and
//! the two parts of each contact force) in one `Float64Array`. The same layout for the run's
//! own samples ([`Sim::scene`](crate::Sim::scene), [`Sim::scene_at`](crate::Sim::scene_at)),
//! the ghost ([`Sim::equilibrium_scene`](crate::Sim::equilibrium_scene)) and any state
//! ([`Sim::scene_of`](crate::Sim::scene_of), [`Geometry::scene_of`]):
//!
//! `[t, r, n1, n2, m, joints1 (n1 + 1 points), joints2 (n2 + 1 points), contour (m points),
//! p_o, contact points (2), contact forces on the object (2), inward normals n_ci (2),
//! tangents t_ci (2), normal parts f_i n_ci (2), tangential parts λ_i t_ci (2)]`,
//!
//! every point or vector as `x, y` (m, N), in the world frame. A finger's points run from its
//! base to its fingertip centre; the contour (counter-clockwise, closed) has `m` points (at
//! least 3).

use sim_core::control::{ControlLaw, Controller};
use sim_core::model::Model;
use sim_core::observe::Scene;
use sim_core::pipeline::{Data, State, kinematics_and_contact};
use sim_core::scenario::{Scenario, presets};
use sim_core::simulation::SampleView;
use wasm_bindgen::prelude::*;

use crate::{Error, error, unknown_preset};

/// A scenario's hand and object, for drawing states that come from elsewhere (a live
/// session's frames): the flat scene of any state, as [`Sim::scene_of`](crate::Sim::scene_of).
#[wasm_bindgen]
pub struct Geometry {
    model: Model,
    /// The scenario's law (a [`SampleView`] needs one; the scene does not depend on it).
    law: ControlLaw,
}

impl core::fmt::Debug for Geometry {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Geometry")
            .field("n_dof", &self.model.n_dof())
            .finish_non_exhaustive()
    }
}

#[wasm_bindgen]
impl Geometry {
    /// Parses and validates a scenario given as JSON text and keeps its model.
    ///
    /// # Errors
    /// The scenario's error, its message starting with the field path.
    #[wasm_bindgen(constructor)]
    pub fn new(scenario_json: &str) -> Result<Geometry, Error> {
        Self::from_scenario(&Scenario::from_json(scenario_json).map_err(error)?)
    }

    /// The model of the built-in scenario `name`.
    ///
    /// # Errors
    /// When there is no such preset.
    #[wasm_bindgen(js_name = fromPreset)]
    pub fn from_preset(name: &str) -> Result<Geometry, Error> {
        Self::from_scenario(&presets::get(name).ok_or_else(|| unknown_preset(name))?)
    }

    fn from_scenario(scenario: &Scenario) -> Result<Geometry, Error> {
        let built = scenario.build().map_err(error)?;
        Ok(Self {
            model: built.model,
            law: built.law,
        })
    }

    /// Joints per finger, `[n1, n2]`.
    #[wasm_bindgen(js_name = jointCounts)]
    pub fn joint_counts(&self) -> Vec<usize> {
        let f = self.model.fingers();
        vec![f[0].n_joints(), f[1].n_joints()]
    }

    /// What to draw at the state `x = [q1…, q2…, x_o, y_o, θ_o]` (rad, m; optionally followed
    /// by `ẋ`, which the drawing does not depend on) at time `t_secs`, with the contact forces
    /// `[f1, f2, λ1, λ2]` (N; zero when not given), in the layout of
    /// [`Sim::scene`](crate::Sim::scene). sim-core's stages 1 and 2 (kinematics and contact)
    /// evaluated at `x`; nothing is integrated.
    ///
    /// # Errors
    /// `state: …` when `x` does not have `n1 + n2 + 3` (or twice as many) finite values;
    /// `forces: …` when the forces are not 4 values.
    #[wasm_bindgen(js_name = sceneOf)]
    #[expect(
        clippy::needless_pass_by_value,
        reason = "wasm-bindgen takes an optional array only by value"
    )]
    pub fn scene_of(
        &self,
        t_secs: f64,
        x: &[f64],
        forces: Option<Vec<f64>>,
        contour_points: usize,
    ) -> Result<Vec<f64>, Error> {
        scene_of(
            &self.model,
            &self.law,
            t_secs,
            x,
            forces.as_deref(),
            contour_points,
        )
    }
}

/// The flat scene of any state of `model` (see [`Geometry::scene_of`]).
pub(crate) fn scene_of(
    model: &Model,
    law: &dyn Controller,
    t_secs: f64,
    x: &[f64],
    forces: Option<&[f64]>,
    contour_points: usize,
) -> Result<Vec<f64>, Error> {
    let n = model.n_dof();
    if x.len() != n && x.len() != 2 * n {
        return Err(Error(format!(
            "state: {} values, expected {n} (x = [q1…, q2…, x_o, y_o, θ_o]) or {} (x, then ẋ)",
            x.len(),
            2 * n
        )));
    }
    if let Some((i, v)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(Error(format!(
            "state: value {i} is {v}, not a finite number"
        )));
    }
    let multipliers = match forces {
        None => [0.0; 4],
        Some(&[f1, f2, l1, l2]) => [f1, f2, l1, l2],
        Some(f) => {
            return Err(Error(format!(
                "forces: {} values, expected 4 ([f1, f2, λ1, λ2], N)",
                f.len()
            )));
        }
    };
    let mut state = State::at_rest(&x[..n]);
    state.t_secs = t_secs;
    if x.len() == 2 * n {
        state.xdot[..n].copy_from_slice(&x[n..]);
    }
    let mut data = Data::default();
    kinematics_and_contact(model, &state.x, &state.xdot, &state.anchors, &mut data);
    data.dynamics.multipliers_n = multipliers;
    Ok(flat_scene(
        &SampleView {
            model,
            controller: law,
            state: &state,
            data: &data,
        },
        contour_points,
    ))
}

/// The scene of a sample, flat, in the layout of the module's documentation: sim-core's
/// [`Scene`], then the contact frames' tangents and the two parts of each force (which `Scene`
/// does not carry) from the same data.
pub(crate) fn flat_scene(view: &SampleView<'_>, contour_points: usize) -> Vec<f64> {
    let scene = Scene::from_view(view, contour_points);
    let [j1, j2] = &scene.finger_joints_m;
    let mut out = vec![
        scene.t_secs,
        scene.tip_radius_m,
        (j1.len() - 1) as f64,
        (j2.len() - 1) as f64,
        scene.contour_m.len() as f64,
    ];
    let frames = &view.data.contact.frames;
    let lambda = view.data.dynamics.multipliers_n;
    let tangents = [frames[0].tangent, frames[1].tangent];
    let normal_parts = [0, 1].map(|i| frames[i].normal * lambda[i]);
    let tangential_parts = [0, 1].map(|i| frames[i].tangent * lambda[2 + i]);
    let points = j1
        .iter()
        .chain(j2)
        .chain(&scene.contour_m)
        .chain([&scene.object_position_m])
        .chain(&scene.contact_points_m)
        .chain(&scene.contact_forces_n)
        .chain(&scene.normals)
        .chain(&tangents)
        .chain(&normal_parts)
        .chain(&tangential_parts);
    for p in points {
        out.extend([p.x, p.y]);
    }
    out
}
