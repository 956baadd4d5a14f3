//! The equilibrium predictor's results pinned as they were with its hand-written dense linear
//! algebra (Householder QR, Jacobi eigen-decomposition, 4 × 4 Gaussian elimination), before it
//! moved to nalgebra: the predicted resting state `x` (every coordinate), the contact forces
//! `[f1 f2 λ1 λ2]` and the potential at rest, for the paper's shaping presets.
//!
//! Tolerance: 1e-12 relative, with an absolute floor of 1e-14 for values near zero (none of the
//! pinned values is below 1e-2 in magnitude, so the relative bound is the one that applies).

#![expect(
    clippy::unreadable_literal,
    reason = "the pinned values as printed with `{:e}`, digit for digit"
)]

use sim_core::equilibrium::EquilibriumOptions;
use sim_core::scenario::presets;

/// `|a − b| ≤ 1e-12 |b| + 1e-14`.
const TOLERANCE_REL: f64 = 1e-12;
const TOLERANCE_ABS: f64 = 1e-14;

type Pin = (&'static str, &'static [f64], [f64; 4], f64);

const PINNED: [Pin; 3] = [
    (
        "fig3_shaping_140",
        &[
            2.531387587953549e0,
            -1.097685776826444e0,
            -1.225610467026672e0,
            7.35770393528093e-1,
            8.91623996628703e-1,
            1.1284772676350592e0,
            2.0470397701102917e-2,
            5.9416697336912405e-2,
            2.9780745662876396e-1,
        ],
        [
            3.9782546729653023e0,
            3.978254672964373e0,
            4.165210163225252e-1,
            -4.1652101634397326e-1,
        ],
        1.572994387724185e-1,
    ),
    (
        "fig6_shaping_0",
        &[
            1.9375240040270265e0,
            -4.5743807230802286e-1,
            3.20367564410156e-1,
            1.3782386835611362e0,
            4.2689539160156487e-1,
            -2.523676728373409e-1,
            1.2244200061356082e-2,
            9.531420013815754e-2,
            -2.0082714565840779e-1,
        ],
        [
            3.877928206981674e0,
            3.8779282069206826e0,
            -9.806491837228868e-1,
            9.806491839277982e-1,
        ],
        1.5029318193817548e-1,
    ),
    (
        "fig7_shaping_90",
        &[
            2.371335294010497e0,
            -9.150292419276288e-1,
            -6.98618357298356e-1,
            9.041215728672537e-1,
            7.556736965226518e-1,
            6.468334646449339e-1,
            1.8650303126630546e-2,
            7.559316272482053e-2,
            9.789828872491951e-2,
        ],
        [
            3.9990447308379005e0,
            3.9990447308383343e0,
            -8.741419083946826e-2,
            8.741419083407954e-2,
        ],
        1.5873843843792235e-1,
    ),
];

fn close(name: &str, what: &str, got: f64, want: f64) {
    let bound = TOLERANCE_REL * want.abs() + TOLERANCE_ABS;
    assert!(
        (got - want).abs() <= bound,
        "{name}: {what} = {got:e}, pinned {want:e} (difference {:e}, bound {bound:e})",
        got - want
    );
}

#[test]
fn the_shaping_presets_rest_where_they_did_with_the_hand_written_linear_algebra() {
    for (name, x, multipliers, potential) in PINNED {
        let built = presets::get(name).expect("preset").build().expect("build");
        let p = built
            .predict_equilibrium(&EquilibriumOptions::default())
            .expect("prediction");
        assert_eq!(built.model.n_dof(), x.len(), "{name}");
        for (j, want) in x.iter().enumerate() {
            close(name, &format!("x[{j}]"), p.state.x[j], *want);
        }
        for (c, want) in multipliers.iter().enumerate() {
            close(name, &format!("multiplier {c}"), p.multipliers_n[c], *want);
        }
        close(name, "V", p.potential_j, potential);
    }
}
