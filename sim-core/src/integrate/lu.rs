//! Dense LU factorisation with partial pivoting of the small `n × n` iteration matrices of the
//! Rosenbrock method, in place and allocation-free.
//!
//! Written here rather than taken from nalgebra (which sim-core uses elsewhere) because
//! `nalgebra::LU::new` takes an owned matrix and builds a new permutation on every call, while a
//! Rosenbrock step refactors the same buffer after every change of its step size; and the
//! operation order here is fixed and plain (`+ - * /`, no fused multiply-add), so the factors
//! are the same bits natively and in WebAssembly.

/// An `n × n` matrix stored row-major in `a`, factorised in place as `P·A = L·U` (unit lower
/// `L` below the diagonal, `U` on and above it), with the row permutation in `pivot`.
#[derive(Debug, Clone)]
pub(super) struct Lu {
    n: usize,
    /// Row-major `n × n`: the matrix, then its factors.
    pub(super) a: Vec<f64>,
    /// `pivot[k]`: the row swapped with row `k` at elimination step `k`.
    pivot: Vec<usize>,
}

impl Lu {
    /// A zero `n × n` matrix.
    pub(super) fn new(n: usize) -> Self {
        Self {
            n,
            a: vec![0.0; n * n],
            pivot: vec![0; n],
        }
    }

    /// Factorises `a` in place. Returns `false` if a pivot is exactly zero or not finite (the
    /// matrix is singular or the entries overflowed); the factors are then unusable.
    pub(super) fn factor(&mut self) -> bool {
        let n = self.n;
        let a = &mut self.a[..n * n];
        for k in 0..n {
            let mut p = k;
            let mut best = a[k * n + k].abs();
            for i in k + 1..n {
                let v = a[i * n + k].abs();
                if v > best {
                    best = v;
                    p = i;
                }
            }
            self.pivot[k] = p;
            if best == 0.0 || !best.is_finite() {
                return false;
            }
            if p != k {
                let (upper, lower) = a.split_at_mut(p * n);
                upper[k * n..(k + 1) * n].swap_with_slice(&mut lower[..n]);
            }
            let (upper, lower) = a.split_at_mut((k + 1) * n);
            let pivot_row = &upper[k * n..];
            let inv = 1.0 / pivot_row[k];
            for row in lower.chunks_exact_mut(n) {
                let l = row[k] * inv;
                row[k] = l;
                if l != 0.0 {
                    for (x, u) in row[k + 1..].iter_mut().zip(&pivot_row[k + 1..]) {
                        *x -= l * u;
                    }
                }
            }
        }
        true
    }

    /// Solves `A·x = b` in place (`b` becomes `x`) with the factors of [`Lu::factor`].
    pub(super) fn solve(&self, b: &mut [f64]) {
        let n = self.n;
        let a = &self.a[..n * n];
        let b = &mut b[..n];
        for k in 0..n {
            b.swap(k, self.pivot[k]);
        }
        for (i, row) in a.chunks_exact(n).enumerate().skip(1) {
            let (solved, rest) = b.split_at_mut(i);
            let mut s = rest[0];
            for (l, x) in row[..i].iter().zip(solved.iter()) {
                s -= l * x;
            }
            rest[0] = s;
        }
        for (i, row) in a.chunks_exact(n).enumerate().rev() {
            let (head, solved) = b.split_at_mut(i + 1);
            let mut s = head[i];
            for (u, x) in row[i + 1..].iter().zip(solved.iter()) {
                s -= u * x;
            }
            head[i] = s / row[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Lu;

    #[test]
    fn solves_a_system_that_needs_pivoting_to_round_off() {
        // A zero in the first pivot position: fails without row exchanges.
        let m = [0.0, 2.0, 1.0, 1.0, 1.0, 1.0, 4.0, -1.0, 3.0];
        let x_true = [1.0, -2.0, 0.5];
        let mut b: Vec<f64> = (0..3)
            .map(|i| (0..3).map(|j| m[i * 3 + j] * x_true[j]).sum())
            .collect();
        let mut lu = Lu::new(3);
        lu.a.copy_from_slice(&m);
        assert!(lu.factor());
        lu.solve(&mut b);
        for (x, t) in b.iter().zip(x_true) {
            assert!((x - t).abs() < 1e-14, "{x} vs {t}");
        }
    }

    #[test]
    fn reports_a_singular_matrix() {
        let mut lu = Lu::new(2);
        lu.a.copy_from_slice(&[1.0, 2.0, 2.0, 4.0]);
        assert!(!lu.factor());
    }
}
