//! `sin` and `cos` of one angle in one inlined call, bit for bit `libm::sincos`: the same
//! fdlibm kernels (`__kernel_sin`, `__kernel_cos`, from the `libm` crate 0.2.16, MIT; fdlibm ©
//! Sun Microsystems) and the same reduction for `|x| ≤ 5π/4`, the range of the step's angles,
//! with no call, no table and no branch the range does not need; every other argument goes to
//! `libm::sincos` itself. The same operations in the same order, no fused multiply-add: the same
//! bits natively and on wasm32 (the golden hashes, `tests/golden.rs`, and the test below).

const S1: f64 = f64::from_bits(0xBFC5_5555_5555_5549); // -1.66666666666666324348e-1
const S2: f64 = f64::from_bits(0x3F81_1111_1110_F8A6); // 8.33333333332248946124e-3
const S3: f64 = f64::from_bits(0xBF2A_01A0_19C1_61D5); // -1.98412698298579493134e-4
const S4: f64 = f64::from_bits(0x3EC7_1DE3_57B1_FE7D); // 2.75573137070700676789e-6
const S5: f64 = f64::from_bits(0xBE5A_E5E6_8A2B_9CEB); // -2.50507602534068634195e-8
const S6: f64 = f64::from_bits(0x3DE5_D93A_5ACF_D57C); // 1.58969099521155010221e-10

const C1: f64 = f64::from_bits(0x3FA5_5555_5555_554C); // 4.16666666666666019037e-2
const C2: f64 = f64::from_bits(0xBF56_C16C_16C1_5177); // -1.38888888888741095749e-3
const C3: f64 = f64::from_bits(0x3EFA_01A0_19CB_1590); // 2.48015872894767294178e-5
const C4: f64 = f64::from_bits(0xBE92_7E4F_809C_52AD); // -2.75573143513906633035e-7
const C5: f64 = f64::from_bits(0x3E21_EE9E_BDB4_B1C4); // 2.08757232129817482790e-9
const C6: f64 = f64::from_bits(0xBDA8_FAE9_BE88_38D4); // -1.13596475577881948265e-11

/// π/2 to 33 bits, and the rest (fdlibm's `pio2_1`, `pio2_1t`).
const PIO2_1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000); // 1.57079632673412561417
const PIO2_1T: f64 = f64::from_bits(0x3DD0_B461_1A62_6331); // 6.07710050650619224932e-11

/// `sin(x + y)` for `|x + y| ≤ π/4`, `y` the tail of a reduced argument (`tail` false: `y` = 0).
#[inline(always)]
#[expect(
    clippy::inline_always,
    reason = "a kernel of `sincos`, inlined like it"
)]
fn k_sin(x: f64, y: f64, tail: bool) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    if tail {
        x - ((z * (0.5 * y - v * r) - y) - v * S1)
    } else {
        x + v * (S1 + z * r)
    }
}

/// `cos(x + y)` for `|x + y| ≤ π/4`.
#[inline(always)]
#[expect(
    clippy::inline_always,
    reason = "a kernel of `sincos`, inlined like it"
)]
fn k_cos(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

/// `(sin x, cos x)`, equal bit for bit to `libm::sincos(x)`.
#[inline(always)]
#[expect(
    clippy::inline_always,
    reason = "measured: the point is no call (callgrind, docs/performance.md)"
)]
pub(crate) fn sincos(x: f64) -> (f64, f64) {
    let bits = x.to_bits();
    // The high word, as fdlibm reads it (`u32::try_from` of a 32-bit shift cannot fail).
    let ix = u32::try_from(bits >> 32).unwrap_or(u32::MAX) & 0x7fff_ffff;
    let negative = bits >> 63 != 0;
    if ix <= 0x3fe9_21fb {
        // |x| ≤ π/4, not tiny (libm's own path for those: (x, 1) raising inexact).
        if ix < 0x3e46_a09e {
            return libm::sincos(x);
        }
        return (k_sin(x, 0.0, false), k_cos(x, 0.0));
    }
    // π/4 < |x| ≤ 5π/4, away from π/2 and π (there libm reduces in three rounds): one round of
    // k·π/2, k = ±1 or ±2, as libm's `rem_pio2`.
    if ix <= 0x400f_6a7a && (ix & 0xf_ffff) != 0x9_21fb {
        let k = if ix <= 0x4002_d97c { 1.0 } else { 2.0 };
        let (y0, y1) = if negative {
            let z = x + k * PIO2_1;
            let y0 = z + k * PIO2_1T;
            (y0, (z - y0) + k * PIO2_1T)
        } else {
            let z = x - k * PIO2_1;
            let y0 = z - k * PIO2_1T;
            (y0, (z - y0) - k * PIO2_1T)
        };
        let (s, c) = (k_sin(y0, y1, true), k_cos(y0, y1));
        // x = n·π/2 + y with n = ±1 or ±2; libm's `match n & 3`.
        return match (k == 1.0, negative) {
            (true, false) => (c, -s),
            (true, true) => (-c, s),
            (false, _) => (-s, -c),
        };
    }
    libm::sincos(x)
}

#[cfg(test)]
mod tests {
    use super::sincos;
    use crate::rng::splitmix64;

    fn same(x: f64) {
        let (s, c) = sincos(x);
        let (ls, lc) = libm::sincos(x);
        assert!(
            s.to_bits() == ls.to_bits() && c.to_bits() == lc.to_bits(),
            "x = {x:e} ({:#x}): ({s:e}, {c:e}) against libm's ({ls:e}, {lc:e})",
            x.to_bits()
        );
    }

    #[test]
    fn equals_libm_bit_for_bit() {
        // Every branch's edges: the high-word thresholds, multiples of π/4 and π/2 and their
        // neighbours, zeros, tiny, huge, infinities and NaN.
        let mut xs = vec![
            0.0,
            -0.0,
            1e-300,
            5e-324,
            1e-9,
            1e300,
            f64::INFINITY,
            f64::NAN,
        ];
        for k in -12..=12 {
            let centre = f64::from(k) * core::f64::consts::FRAC_PI_4;
            let mut up = centre;
            let mut down = centre;
            for _ in 0..200 {
                xs.extend([up, down]);
                up = f64::from_bits(up.to_bits() + 1);
                down = f64::from_bits(down.to_bits().wrapping_sub(1));
            }
        }
        for high in [
            0x3e46_a09e_u64,
            0x3fe9_21fb,
            0x4002_d97c,
            0x400f_6a7a,
            0x4009_21fb,
        ] {
            for low in [0, 1, 0xffff_ffff] {
                for sign in [0, 1_u64 << 63] {
                    for step in [0, 1] {
                        xs.push(f64::from_bits(sign | ((high + step) << 32) | low));
                    }
                }
            }
        }
        // A million arguments spread over ±10 (the step's angles are well inside ±5π/4).
        let mut state = 16_u64;
        for _ in 0..1_000_000 {
            state = splitmix64(state);
            xs.push(20.0 * ((state >> 11) as f64 / (1_u64 << 53) as f64 - 0.5));
        }
        for x in xs {
            same(x);
        }
    }
}
