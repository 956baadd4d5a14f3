//! Stage 1, kinematics: forward kinematics, the Jacobians `J_v`, `J_ω` (eq. 6), the mass matrix `M_i(q)` and the Coriolis/centripetal vector `C_i(q, q̇)q̇` of each finger; exact, no contact information.

use crate::math::{Vec2, sin_cos};
use crate::model::{Finger, MAX_LINKS};

/// Everything stage 1 derives for one finger from `(q_i, q̇_i)`.
#[derive(Clone, Copy, Debug, Default)]
pub struct FingerKinematics {
    /// Number of joints.
    pub n: usize,
    /// Joint positions `P_0 … P_{n-1}` and `P_n` = the fingertip centre `p_t` (m, world).
    pub joints_m: [Vec2; MAX_LINKS + 1],
    /// Link centres of mass (m, world).
    pub coms_m: [Vec2; MAX_LINKS],
    /// `φ_i = Σ_j q_ij`, the fingertip frame's orientation (rad).
    pub phi_rad: f64,
    /// Columns of `J_v`: `∂p_t/∂q_k` (m/rad). `J_ω` is a row of ones.
    pub jv: [Vec2; MAX_LINKS],
    /// Fingertip centre velocity `ṗ_t = J_v q̇` (m/s).
    pub tip_velocity_m_per_s: Vec2,
    /// Fingertip angular velocity `ω_t = J_ω q̇` (rad/s).
    pub omega_rad_per_s: f64,
    /// `J̇_v q̇`: the fingertip centre's acceleration when `q̈ = 0` (m/s²).
    pub tip_bias_acceleration: Vec2,
    /// Mass matrix `M_i(q)` (kg·m²), symmetric positive definite.
    pub mass: [[f64; MAX_LINKS]; MAX_LINKS],
    /// `C_i(q, q̇)q̇` (N·m): the joint torques that hold `q̈ = 0` at velocity `q̇`.
    pub coriolis: [f64; MAX_LINKS],
}

impl FingerKinematics {
    /// The fingertip centre `p_t` (m, world).
    pub fn tip_m(&self) -> Vec2 {
        self.joints_m[self.n]
    }

    /// Kinetic energy `½ q̇ᵀ M q̇` (J).
    pub fn kinetic_energy_j(&self, qdot: &[f64]) -> f64 {
        let mut e = 0.0;
        for k in 0..self.n {
            for l in 0..self.n {
                e += qdot[k] * self.mass[k][l] * qdot[l];
            }
        }
        0.5 * e
    }

    /// The manipulability `√det(J Jᵀ)` of `J = [J_v; J_ω]` (3 × n), which vanishes where the
    /// finger cannot move its tip in every planar direction and orientation (m²). Zero for
    /// fingers with fewer than three joints.
    pub fn manipulability(&self) -> f64 {
        if self.n < 3 {
            return 0.0;
        }
        // G = J Jᵀ, rows (vx, vy, ω).
        let mut g = [[0.0; 3]; 3];
        for k in 0..self.n {
            let col = [self.jv[k].x, self.jv[k].y, 1.0];
            for a in 0..3 {
                for b in 0..3 {
                    g[a][b] += col[a] * col[b];
                }
            }
        }
        let det = g[0][0] * (g[1][1] * g[2][2] - g[1][2] * g[2][1])
            - g[0][1] * (g[1][0] * g[2][2] - g[1][2] * g[2][0])
            + g[0][2] * (g[1][0] * g[2][1] - g[1][1] * g[2][0]);
        libm::sqrt(det.max(0.0))
    }
}

/// Stage 1 for one finger: fills `out` from joint angles `q` (rad) and rates `qdot` (rad/s).
///
/// `∂P_n/∂q_k = (P_n − P_{k−1})^⊥` gives `J_v`; `M_kl = Σ_{j ≥ max(k,l)} m_j (G_j − P_{k−1})·(G_j −
/// P_{l−1}) + I_j`; `C q̇` is recursive Newton–Euler with `q̈ = 0`.
pub fn finger_kinematics(finger: &Finger, q: &[f64], qdot: &[f64], out: &mut FingerKinematics) {
    crate::linalg::with_joint_count!(finger.n_joints(), chain_kinematics(finger, q, qdot, out));
}

/// [`finger_kinematics`] for a chain of exactly `N` joints.
#[inline]
fn chain_kinematics<const N: usize>(
    finger: &Finger,
    q: &[f64],
    qdot: &[f64],
    out: &mut FingerKinematics,
) {
    let links = &finger.links()[..N];
    let (q, qdot) = (&q[..N], &qdot[..N]);
    let n = N;
    out.n = n;
    let mut angle = 0.0;
    let mut omega = 0.0;
    let mut p = finger.base_m;
    // Accelerations with q̈ = 0 of the current joint and of each link's centre of mass.
    let mut acc_joint = Vec2::ZERO;
    let mut acc_com = [Vec2::ZERO; MAX_LINKS];
    let mut tip_velocity = Vec2::ZERO;
    out.joints_m[0] = p;
    for (j, link) in links.iter().enumerate() {
        angle += q[j];
        omega += qdot[j];
        let (s, c) = sin_cos(angle);
        let u = Vec2::new(c, s);
        out.coms_m[j] = p + link.com_from_joint_m * u;
        acc_com[j] = acc_joint - (link.com_from_joint_m * omega * omega) * u;
        acc_joint -= (link.length_m * omega * omega) * u;
        tip_velocity += (link.length_m * omega) * u.perp();
        p += link.length_m * u;
        out.joints_m[j + 1] = p;
    }
    out.phi_rad = angle;
    out.omega_rad_per_s = omega;
    out.tip_velocity_m_per_s = tip_velocity;
    out.tip_bias_acceleration = acc_joint;
    let tip = p;
    for k in 0..n {
        out.jv[k] = (tip - out.joints_m[k]).perp();
    }
    for k in 0..n {
        for l in k..n {
            let mut m = 0.0;
            for j in l..n {
                let g = out.coms_m[j];
                m += links[j].mass_kg * (g - out.joints_m[k]).dot(g - out.joints_m[l])
                    + links[j].inertia_kg_m2;
            }
            out.mass[k][l] = m;
            out.mass[l][k] = m;
        }
    }
    for k in 0..n {
        let mut h = 0.0;
        for j in k..n {
            h += links[j].mass_kg * (out.coms_m[j] - out.joints_m[k]).cross(acc_com[j]);
        }
        out.coriolis[k] = h;
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::model::{FingerSpec, LinkSpec};

    /// The paper's Table I finger at base `base`.
    pub(crate) fn paper_finger_spec(base: Vec2) -> FingerSpec {
        let link = |length_m: f64, mass_kg: f64, inertia: f64| LinkSpec {
            length_m,
            mass_kg,
            inertia_kg_m2: inertia,
            com_from_joint_m: None,
        };
        FingerSpec {
            base_m: base,
            links: vec![
                link(0.04, 0.045, 6e-6),
                link(0.03, 0.03, 4e-6),
                link(0.02, 0.015, 2e-6),
            ],
        }
    }

    fn finger() -> Finger {
        crate::model::tests::finger_from_spec(&paper_finger_spec(Vec2::new(0.02, 0.0)))
    }

    fn kin(f: &Finger, q: &[f64], qd: &[f64]) -> FingerKinematics {
        let mut k = FingerKinematics::default();
        finger_kinematics(f, q, qd, &mut k);
        k
    }

    const Q: [f64; 3] = [0.727, 0.942, 1.22];
    const QD: [f64; 3] = [0.8, -1.3, 2.1];

    #[test]
    fn jacobians_match_central_differences() {
        let f = finger();
        let k0 = kin(&f, &Q, &QD);
        let h = 1e-6;
        for j in 0..3 {
            let mut qp = Q;
            let mut qm = Q;
            qp[j] += h;
            qm[j] -= h;
            let (kp, km) = (kin(&f, &qp, &QD), kin(&f, &qm, &QD));
            let fd = (kp.tip_m() - km.tip_m()) / (2.0 * h);
            assert!(
                (fd - k0.jv[j]).norm() < 1e-9,
                "J_v column {j}: {fd:?} vs {:?}",
                k0.jv[j]
            );
            // J_ω is a row of ones: ∂φ/∂q_j = 1.
            assert!(((kp.phi_rad - km.phi_rad) / (2.0 * h) - 1.0).abs() < 1e-9);
        }
        // ṗ_t = J_v q̇, and J̇_v q̇ is the second derivative of p_t along q(t) = q + q̇ t.
        let mut jv_qd = Vec2::ZERO;
        for j in 0..3 {
            jv_qd += QD[j] * k0.jv[j];
        }
        assert!((jv_qd - k0.tip_velocity_m_per_s).norm() < 1e-15);
        let dt = 1e-4;
        let along = |s: f64| {
            let q: Vec<f64> = (0..3).map(|j| Q[j] + QD[j] * s).collect();
            kin(&f, &q, &QD).tip_m()
        };
        let second = (along(dt) - 2.0 * along(0.0) + along(-dt)) / (dt * dt);
        assert!(
            (second - k0.tip_bias_acceleration).norm() < 1e-6,
            "{second:?} vs {:?}",
            k0.tip_bias_acceleration
        );
    }

    #[test]
    fn mass_matrix_is_symmetric_positive_definite_and_gives_kinetic_energy() {
        let f = finger();
        let k = kin(&f, &Q, &QD);
        for a in 0..3 {
            for b in 0..3 {
                assert_eq!(k.mass[a][b], k.mass[b][a]);
            }
        }
        let mut m = [[0.0; 3]; 3];
        for a in 0..3 {
            m[a][..3].copy_from_slice(&k.mass[a][..3]);
        }
        assert!(crate::linalg::ldlt_in_place(&mut m, 3).is_some());
        // Kinetic energy from the links directly: Σ ½ m v_G² + ½ I ω².
        let h = 1e-7;
        let mut qp = Q;
        for j in 0..3 {
            qp[j] += QD[j] * h;
        }
        let kp = kin(&f, &qp, &QD);
        let mut e = 0.0;
        let mut omega = 0.0;
        for (j, link) in f.links().iter().enumerate() {
            omega += QD[j];
            let v = (kp.coms_m[j] - k.coms_m[j]) / h;
            e += 0.5 * link.mass_kg * v.norm_squared() + 0.5 * link.inertia_kg_m2 * omega * omega;
        }
        let e_m = k.kinetic_energy_j(&QD);
        assert!((e - e_m).abs() < 1e-6 * e_m, "{e} vs {e_m}");
    }

    /// Christoffel symbols of the first kind from central differences of `M`.
    fn coriolis_matrix_fd(f: &Finger, q: &[f64; 3], qd: &[f64; 3]) -> [[f64; 3]; 3] {
        let h = 1e-6;
        let mut dm = [[[0.0; 3]; 3]; 3]; // dm[m][k][l] = ∂M_kl/∂q_m
        for (mi, dmm) in dm.iter_mut().enumerate() {
            let mut qp = *q;
            let mut qm = *q;
            qp[mi] += h;
            qm[mi] -= h;
            let (kp, km) = (kin(f, &qp, qd), kin(f, &qm, qd));
            for k in 0..3 {
                for l in 0..3 {
                    dmm[k][l] = (kp.mass[k][l] - km.mass[k][l]) / (2.0 * h);
                }
            }
        }
        let mut c = [[0.0; 3]; 3];
        for k in 0..3 {
            for l in 0..3 {
                for m in 0..3 {
                    c[k][l] += 0.5 * (dm[m][k][l] + dm[l][k][m] - dm[k][l][m]) * qd[m];
                }
            }
        }
        c
    }

    #[test]
    fn coriolis_vector_matches_christoffel_form_and_mdot_minus_2c_is_skew() {
        let f = finger();
        let k = kin(&f, &Q, &QD);
        let c = coriolis_matrix_fd(&f, &Q, &QD);
        for row in 0..3 {
            let cqd: f64 = (0..3).map(|l| c[row][l] * QD[l]).sum();
            assert!(
                (cqd - k.coriolis[row]).abs() < 1e-9,
                "row {row}: Christoffel {cqd} vs RNEA {}",
                k.coriolis[row]
            );
        }
        // Ṁ along q̇ by central differences.
        let h = 1e-6;
        let qp: Vec<f64> = (0..3).map(|j| Q[j] + QD[j] * h).collect();
        let qm: Vec<f64> = (0..3).map(|j| Q[j] - QD[j] * h).collect();
        let (kp, km) = (kin(&f, &qp, &QD), kin(&f, &qm, &QD));
        let scale = k.mass[0][0] * QD.iter().map(|v| v.abs()).fold(0.0, f64::max);
        for a in 0..3 {
            for b in 0..3 {
                let n_ab = (kp.mass[a][b] - km.mass[a][b]) / (2.0 * h) - 2.0 * c[a][b];
                let n_ba = (kp.mass[b][a] - km.mass[b][a]) / (2.0 * h) - 2.0 * c[b][a];
                assert!(
                    (n_ab + n_ba).abs() < 1e-8 * scale,
                    "N[{a}][{b}] + N[{b}][{a}] ≠ 0"
                );
            }
        }
    }

    #[test]
    fn manipulability_vanishes_for_an_outstretched_finger() {
        let f = finger();
        // √det(J Jᵀ) scales as (length)²; 0.09 m reach → 8.1e-3 m².
        let straight = kin(&f, &[0.3, 0.0, 0.0], &[0.0; 3]).manipulability();
        let bent = kin(&f, &Q, &[0.0; 3]).manipulability();
        assert!(straight < 1e-9, "{straight}");
        assert!(bent > 1e-4, "{bent}");
    }
}

#[cfg(test)]
mod energy_tests {
    //! A free finger (no object, no torque) is a conservative system: its kinetic energy is
    //! constant, which only holds when `M` and `C q̇` agree.
    use super::tests::paper_finger_spec;
    use super::*;
    use crate::integrate::{Dopri5, Dopri5Options, OdeSystem, Stepper};
    use crate::linalg::{ldlt_in_place, ldlt_solve};

    struct FreeFinger {
        finger: Finger,
        kin: FingerKinematics,
    }

    impl OdeSystem for FreeFinger {
        type Error = ();
        fn dim(&self) -> usize {
            6
        }
        fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), ()> {
            finger_kinematics(&self.finger, &y[..3], &y[3..], &mut self.kin);
            let mut l = self.kin.mass;
            ldlt_in_place(&mut l, 3).ok_or(())?;
            let mut acc = [
                -self.kin.coriolis[0],
                -self.kin.coriolis[1],
                -self.kin.coriolis[2],
            ];
            ldlt_solve(&l, 3, &mut acc);
            dydt[..3].copy_from_slice(&y[3..]);
            dydt[3..].copy_from_slice(&acc);
            Ok(())
        }
    }

    #[test]
    fn a_free_finger_conserves_kinetic_energy() {
        let finger = crate::model::tests::finger_from_spec(&paper_finger_spec(Vec2::ZERO));
        let mut sys = FreeFinger {
            finger,
            kin: FingerKinematics::default(),
        };
        let y0 = [0.4, 0.9, -0.6, 3.0, -5.0, 8.0];
        let opts = Dopri5Options {
            rtol: 1e-10,
            atol: 1e-12,
            ..Dopri5Options::default()
        };
        let mut integ = Dopri5::new(opts, 0.0, &y0).expect("options");
        let energy = |sys: &mut FreeFinger, y: &[f64]| {
            finger_kinematics(&sys.finger, &y[..3], &y[3..], &mut sys.kin);
            sys.kin.kinetic_energy_j(&y[3..])
        };
        let e0 = energy(&mut sys, &y0);
        let mut worst = 0.0_f64;
        while integ.t_secs() < 1.0 {
            integ.step(&mut sys, 1.0).expect("step");
            let y = integ.y().to_vec();
            worst = worst.max((energy(&mut sys, &y) - e0).abs() / e0);
        }
        assert!(worst < 1e-9, "relative kinetic energy drift {worst:e}");
        // The motion is not trivial: the joints turned by more than a radian in all.
        let turned: f64 = (0..3).map(|j| (integ.y()[j] - y0[j]).abs()).sum();
        assert!(turned > 1.0, "joints turned by {turned} rad");
    }
}
