//! Tiny dense linear algebra on fixed-capacity stack arrays: `LDLᵀ` factor and solve for symmetric positive definite matrices up to `N × N`; no allocation.

/// Square-root-free Cholesky factorisation `A = L D Lᵀ` in place of the lower triangle of `a`
/// (the first `n` rows and columns): the unit lower factor below the diagonal, `1/D_jj` on it.
/// Returns the smallest pivot `D_jj` relative to the largest diagonal entry of `A`, or `None`
/// when a pivot is not positive (the matrix is not positive definite).
#[inline]
pub fn ldlt_in_place<const N: usize>(a: &mut [[f64; N]; N], n: usize) -> Option<f64> {
    let mut max_diag = 0.0_f64;
    for (k, row) in a.iter().enumerate().take(n) {
        max_diag = max_diag.max(row[k]);
    }
    let mut pivots = [0.0; N];
    let mut min_pivot = f64::INFINITY;
    for j in 0..n {
        // v_k = L_jk D_k
        let mut v = [0.0; N];
        let mut d = a[j][j];
        for k in 0..j {
            v[k] = a[j][k] * pivots[k];
            d -= a[j][k] * v[k];
        }
        if d <= 0.0 || d.is_nan() {
            return None;
        }
        pivots[j] = d;
        min_pivot = min_pivot.min(d);
        let inv = 1.0 / d;
        a[j][j] = inv;
        for i in (j + 1)..n {
            let mut s = a[i][j];
            for k in 0..j {
                s -= a[i][k] * v[k];
            }
            a[i][j] = s * inv;
        }
    }
    Some(if max_diag > 0.0 {
        min_pivot / max_diag
    } else {
        0.0
    })
}

/// Solves `L D Lᵀ x = b` in place of `b`, with `l` from [`ldlt_in_place`].
#[inline]
pub fn ldlt_solve<const N: usize>(l: &[[f64; N]; N], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * b[k];
        }
        b[i] = s;
    }
    for i in 0..n {
        b[i] *= l[i][i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in (i + 1)..n {
            s -= l[k][i] * b[k];
        }
        b[i] = s;
    }
}

/// Calls `$f::<N>(args…)` with the const generic `N` equal to the runtime joint count `$n`
/// (1 ..= [`crate::model::MAX_LINKS`]), so that loops over a finger's joints have constant
/// bounds and unroll.
macro_rules! with_joint_count {
    ($n:expr, $f:ident ( $($arg:expr),* $(,)? )) => {
        match $n {
            1 => $f::<1>($($arg),*),
            2 => $f::<2>($($arg),*),
            3 => $f::<3>($($arg),*),
            4 => $f::<4>($($arg),*),
            5 => $f::<5>($($arg),*),
            _ => $f::<{ crate::model::MAX_LINKS }>($($arg),*),
        }
    };
}
pub(crate) use with_joint_count;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_spd_system_to_round_off() {
        let a0 = [[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]];
        let mut l = a0;
        let rel_pivot = ldlt_in_place(&mut l, 3).expect("spd");
        assert!(rel_pivot > 0.0 && rel_pivot <= 1.0);
        let x_true = [0.3, -1.0, 2.5];
        let mut b = [0.0; 3];
        for i in 0..3 {
            b[i] = (0..3).map(|j| a0[i][j] * x_true[j]).sum();
        }
        ldlt_solve(&l, 3, &mut b);
        for i in 0..3 {
            assert!((b[i] - x_true[i]).abs() < 1e-14, "{i}: {}", b[i]);
        }
    }

    #[test]
    fn refuses_an_indefinite_matrix() {
        let mut a = [[1.0, 2.0], [2.0, 1.0]];
        assert!(ldlt_in_place(&mut a, 2).is_none());
    }
}
