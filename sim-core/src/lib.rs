//! sim-core: the exact planar model of two fingers with hemispherical tips grasping a smooth convex object by rolling contact, after `shared/paper.md`.
//!
//! The step is a pipeline of numbered stages, each a plain function of (model, state, data):
//!
//! 1. [`kinematics`] — forward kinematics, `J_v`, `J_ω`, `M_i(q)`, `C_i(q, q̇)q̇` (eq. 6);
//! 2. [`contact`] — contact frames, `φ_ti`, the constraint matrix `A` (eqs. 2–5), `Ȧᵀẋ`;
//! 3. [`control`] — joint torques from what the controller's sensors give (eqs. 9–10);
//! 4. [`dynamics`] — `ẍ` and the contact forces `λ` as Lagrange multipliers (eqs. 7–8);
//! 5. [`integrate`] — RK4 or Dormand–Prince 5(4), with dense output and event location.
//!
//! Pure: no I/O, no clock, no threads, no allocation in the step; transcendental functions come
//! from `libm`, so a run gives the same bits on every target (x86-64, wasm32).

pub mod columns;
pub mod contact;
pub mod control;
pub mod dynamics;
pub mod equilibrium;
pub mod geometry;
pub mod hash;
pub mod health;
pub mod initial;
mod inline_libm;
pub mod integrate;
pub mod json;
pub mod kinematics;
pub mod linalg;
pub mod live;
pub mod math;
pub mod model;
pub mod observe;
pub mod paper;
pub mod pipeline;
pub mod placement;
pub mod rng;
pub mod scenario;
pub mod simulation;
#[cfg(test)]
mod testing;
