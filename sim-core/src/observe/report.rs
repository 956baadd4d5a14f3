//! The equilibrium report: each statement of section III-A ([`EquilibriumCheck`]) checked against the end of a run within [`SettleBands`].

use super::Observables;
use crate::control::EquilibriumTheory;
use crate::math::wrap_angle;

/// One statement of the equilibrium manifold (section III-A) checked at the end of a run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct EquilibriumCheck {
    /// The statement, e.g. `f_c1 = f_d`.
    pub statement: String,
    /// Unit of the values (`N`, `rad`, `m`).
    pub unit: &'static str,
    /// The measured value at the end.
    pub measured: f64,
    /// What the theory predicts at the end.
    pub predicted: f64,
    /// `measured − predicted`.
    pub difference: f64,
    /// The band within which the difference counts as settled.
    pub tolerance: f64,
    /// The earliest time from which the difference stayed within the band to the end (s);
    /// `None` when it is outside the band at the end.
    pub settled_at_secs: Option<f64>,
}

impl EquilibriumCheck {
    /// Whether the statement holds at the end, within its band.
    pub fn holds(&self) -> bool {
        self.difference.abs() <= self.tolerance
    }
}

/// Bands within which a statement counts as settled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SettleBands {
    /// For forces (N). Default 1e-3.
    pub force_n: f64,
    /// For angles (rad). Default 1e-4 (0.0057°).
    pub angle_rad: f64,
    /// For lengths (m). Default 1e-6.
    pub length_m: f64,
}

impl Default for SettleBands {
    fn default() -> Self {
        Self {
            force_n: 1e-3,
            angle_rad: 1e-4,
            length_m: 1e-6,
        }
    }
}

/// The equilibrium report: each statement of section III-A that applies to the law.
#[derive(Clone, Debug, PartialEq)]
pub struct EquilibriumReport {
    /// The checks, in the paper's order.
    pub checks: Vec<EquilibriumCheck>,
}

impl EquilibriumReport {
    /// Checks the statements of `theory` over a run's samples (the last sample is the end).
    pub fn new(
        theory: EquilibriumTheory,
        tip_radius_m: f64,
        samples: &[Observables],
        bands: SettleBands,
    ) -> Self {
        type Quantity = fn(&Observables, f64, f64) -> (f64, f64);
        let mut specs: Vec<(String, &'static str, f64, Quantity)> = Vec::new();
        let (f_d, kind) = match theory {
            EquilibriumTheory::Shaping { f_d_n } => (f_d_n, 0),
            EquilibriumTheory::ForceAlongInteractionLine { f_d_n } => (f_d_n, 1),
            EquilibriumTheory::Estimator { f_d_n } => (f_d_n, 2),
        };
        let force: [Quantity; 2] = if kind == 2 {
            [
                |o, f_d, r| {
                    (
                        o.contact_force_n[0],
                        f_d / (2.0 * r)
                            * (o.interaction_length_m + 2.0 * r * libm::cos(o.phi0_rad)),
                    )
                },
                |o, f_d, r| {
                    (
                        o.contact_force_n[1],
                        f_d / (2.0 * r)
                            * (o.interaction_length_m + 2.0 * r * libm::cos(o.phi0_rad)),
                    )
                },
            ]
        } else {
            [
                |o, f_d, _| (o.contact_force_n[0], f_d),
                |o, f_d, _| (o.contact_force_n[1], f_d),
            ]
        };
        let force_statement = if kind == 2 {
            "f_c{} = f_d/(2r)(l + 2r cos φ0)"
        } else {
            "f_c{} = f_d"
        };
        for (i, q) in force.into_iter().enumerate() {
            specs.push((
                force_statement.replace("{}", &(i + 1).to_string()),
                "N",
                bands.force_n,
                q,
            ));
        }
        specs.push(("t1t2 ∥ c1c2".into(), "rad", bands.angle_rad, |o, _, _| {
            (o.line_angle_rad, 0.0)
        }));
        specs.push(("α = 0".into(), "rad", bands.angle_rad, |o, _, _| {
            (o.alpha_rad, 0.0)
        }));
        if kind == 0 {
            specs.push(("φ = φ0".into(), "rad", bands.angle_rad, |o, _, _| {
                (o.phi_rad, o.phi0_rad)
            }));
            specs.push((
                "φ2 − φ1 = φ0 + γs".into(),
                "rad",
                bands.angle_rad,
                |o, _, _| {
                    (
                        o.finger_angle_diff_rad,
                        wrap_angle(o.phi0_rad + o.gamma_s_rad),
                    )
                },
            ));
        }
        specs.push((
            "‖p_t2 − p_t1‖ = l + 2r cos φ0".into(),
            "m",
            bands.length_m,
            |o, _, r| {
                (
                    o.tip_distance_m,
                    o.interaction_length_m + 2.0 * r * libm::cos(o.phi0_rad),
                )
            },
        ));
        let r = tip_radius_m;
        let checks = specs
            .into_iter()
            .map(|(statement, unit, tolerance, quantity)| {
                let diff = |o: &Observables| {
                    let (m, p) = quantity(o, f_d, r);
                    if unit == "rad" {
                        wrap_angle(m - p)
                    } else {
                        m - p
                    }
                };
                let (measured, predicted) = samples
                    .last()
                    .map_or((f64::NAN, f64::NAN), |o| quantity(o, f_d, r));
                let difference = samples.last().map_or(f64::NAN, diff);
                // The last sample outside the band; settled from the next one on.
                let settled_at_secs = match samples.iter().rposition(|o| {
                    // Outside the band, NaN included.
                    !matches!(
                        diff(o).abs().partial_cmp(&tolerance),
                        Some(core::cmp::Ordering::Less | core::cmp::Ordering::Equal)
                    )
                }) {
                    None => samples.first().map(|o| o.t_secs),
                    Some(k) if k + 1 < samples.len() => Some(samples[k + 1].t_secs),
                    Some(_) => None,
                };
                EquilibriumCheck {
                    statement,
                    unit,
                    measured,
                    predicted,
                    difference,
                    tolerance,
                    settled_at_secs,
                }
            })
            .collect();
        Self { checks }
    }

    /// Whether every statement holds at the end.
    pub fn all_hold(&self) -> bool {
        self.checks.iter().all(EquilibriumCheck::holds)
    }
}
