//! The step's transcendental functions inlined, bit for bit `libm`'s: `sincos` (the same fdlibm
//! kernels `__kernel_sin`, `__kernel_cos` and the same reduction for `|x| ≤ 5π/4`, the range of
//! the step's angles) and `atan2` (fdlibm's `atan` for finite non-zero arguments of ordinary
//! ratio), from the `libm` crate 0.2.16 (MIT; fdlibm © Sun Microsystems), with no call and no
//! branch those ranges do not need; every other argument goes to `libm` itself. The same
//! operations in the same order, no fused multiply-add: the same bits natively and on wasm32
//! (the golden hashes, `tests/golden.rs`, and the tests below, against `libm`).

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

const ATAN_HI: [f64; 4] = [
    f64::from_bits(0x3FDD_AC67_0561_BB4F), // atan(0.5)
    f64::from_bits(0x3FE9_21FB_5444_2D18), // atan(1)
    f64::from_bits(0x3FEF_730B_D281_F69B), // atan(1.5)
    f64::from_bits(0x3FF9_21FB_5444_2D18), // atan(inf)
];
const ATAN_LO: [f64; 4] = [
    f64::from_bits(0x3C7A_2B7F_222F_65E2),
    f64::from_bits(0x3C81_A626_3314_5C07),
    f64::from_bits(0x3C70_0788_7AF0_CBBD),
    f64::from_bits(0x3C91_A626_3314_5C07),
];
const AT: [f64; 11] = [
    f64::from_bits(0x3FD5_5555_5555_550D),
    f64::from_bits(0xBFC9_9999_9998_EBC4),
    f64::from_bits(0x3FC2_4924_9200_83FF),
    f64::from_bits(0xBFBC_71C6_FE23_1671),
    f64::from_bits(0x3FB7_45CD_C54C_206E),
    f64::from_bits(0xBFB3_B0F2_AF74_9A6D),
    f64::from_bits(0x3FB1_0D66_A0D0_3D51),
    f64::from_bits(0xBFAD_DE2D_52DE_FD9A),
    f64::from_bits(0x3FA9_7B4B_2476_0DEB),
    f64::from_bits(0xBFA2_B444_2C6A_6C2F),
    f64::from_bits(0x3F90_AD3A_E322_DA11),
];
/// π and its tail (fdlibm's `pi`, `pi_lo`).
const PI: f64 = f64::from_bits(0x4009_21FB_5444_2D18);
const PI_LO: f64 = f64::from_bits(0x3CA1_A626_3314_5C07);

/// The high word without its sign, as fdlibm reads it.
#[inline(always)]
#[expect(clippy::inline_always, reason = "two instructions")]
fn high_word(x: f64) -> u32 {
    u32::try_from(x.to_bits() >> 32).unwrap_or(u32::MAX) & 0x7fff_ffff
}

/// `atan2(y, x)`, equal bit for bit to `libm::atan2(y, x)`.
#[inline(always)]
#[expect(
    clippy::inline_always,
    reason = "measured: the point is no call (callgrind, docs/performance.md)"
)]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    let (ix, iy) = (high_word(x), high_word(y));
    // libm's general case only: both finite and non-zero, x ≠ 1, exponents within 64 of each
    // other (else ±π/2 or 0 and π exactly), the ratio's atan on fdlibm's polynomial path.
    let ordinary = ix < 0x7ff0_0000
        && iy < 0x7ff0_0000
        && x != 0.0
        && y != 0.0
        && x != 1.0
        && ix.wrapping_add(64 << 20) >= iy
        && iy.wrapping_add(64 << 20) >= ix;
    if !ordinary {
        return libm::atan2(y, x);
    }
    let v = (y / x).abs();
    let iv = high_word(v);
    if !(0x3e40_0000..0x4410_0000).contains(&iv) {
        return libm::atan2(y, x);
    }
    // fdlibm's atan(v), v > 0: reduction to |t| < 7/16 around 0, 0.5, 1, 1.5 or ∞.
    let (t, id) = if iv < 0x3fdc_0000 {
        (v, None)
    } else if iv < 0x3fe6_0000 {
        ((2. * v - 1.) / (2. + v), Some(0))
    } else if iv < 0x3ff3_0000 {
        ((v - 1.) / (v + 1.), Some(1))
    } else if iv < 0x4003_8000 {
        ((v - 1.5) / (1. + 1.5 * v), Some(2))
    } else {
        (-1. / v, Some(3))
    };
    let z = t * t;
    let w = z * z;
    let s1 = z * (AT[0] + w * (AT[2] + w * (AT[4] + w * (AT[6] + w * (AT[8] + w * AT[10])))));
    let s2 = w * (AT[1] + w * (AT[3] + w * (AT[5] + w * (AT[7] + w * AT[9]))));
    let a = match id {
        None => t - t * (s1 + s2),
        Some(k) => ATAN_HI[k] - (t * (s1 + s2) - ATAN_LO[k] - t),
    };
    match (y.is_sign_negative(), x.is_sign_negative()) {
        (false, false) => a,
        (true, false) => -a,
        (false, true) => PI - (a - PI_LO),
        (true, true) => (a - PI_LO) - PI,
    }
}

#[cfg(test)]
mod tests {
    use super::{atan2, sincos};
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

    #[test]
    fn atan2_equals_libm_bit_for_bit() {
        let special = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            5e-324,
            1e-300,
            1e300,
            f64::MAX,
            f64::INFINITY,
            -f64::INFINITY,
            f64::NAN,
        ];
        let mut pairs = Vec::new();
        for &a in &special {
            for &b in &special {
                pairs.push((a, b));
            }
        }
        // Ratios at every reduction threshold of atan (7/16, 11/16, 19/16, 39/16, 2^-27, 2^66)
        // and their neighbours, in every quadrant, and exponent gaps of about 64.
        for r in [
            0.4375,
            0.6875,
            1.1875,
            2.4375,
            7.450_580_596_923_828e-9,
            7.378_697_629_483_821e19,
            1.0,
            1.5,
        ] {
            let mut up = r;
            for _ in 0..50 {
                for (sy, sx) in [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
                    pairs.push((sy * up, sx * 1.0));
                    pairs.push((sy * up * 3.7, sx * 3.7));
                }
                up = f64::from_bits(up.to_bits() + 1);
            }
        }
        for gap in 60..70 {
            let big = f64::from_bits((1023_u64 + gap) << 52);
            pairs.extend([(big, 1.5), (1.5, big), (-big, -1.5), (-1.5, -big)]);
        }
        let mut state = 20_u64;
        let mut uniform = || {
            state = splitmix64(state);
            (state >> 11) as f64 / (1_u64 << 53) as f64 - 0.5
        };
        for _ in 0..1_000_000 {
            let (y, x) = (uniform(), uniform());
            pairs.push((y, x));
            // Spread over many magnitudes too.
            pairs.push((y * 1e-6, x));
            pairs.push((y, x * 1e-6));
        }
        for (y, x) in pairs {
            let (ours, theirs) = (atan2(y, x), libm::atan2(y, x));
            assert!(
                ours.to_bits() == theirs.to_bits(),
                "atan2({y:e}, {x:e}) = {ours:e} against libm's {theirs:e}"
            );
        }
    }
}
