//! 64-bit FNV-1a, the one FNV of the project: [`fnv1a64`] over bytes (content hashes), and
//! [`TrajectoryHash`] over the bit patterns of `f64` values, to compare trajectories across
//! targets (native, wasm) bit for bit.

use crate::simulation::SampleView;

/// FNV-1a (64-bit) of `bytes`.
///
/// ```
/// use sim_core::hash::fnv1a64;
/// assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
/// assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
/// ```
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    fnv1a64_continue(OFFSET_BASIS, bytes)
}

/// FNV-1a (64-bit) continued from the hash `h` of what came before over `bytes`.
fn fnv1a64_continue(mut h: u64, bytes: &[u8]) -> u64 {
    for byte in bytes {
        h ^= u64::from(*byte);
        h = h.wrapping_mul(PRIME);
    }
    h
}

/// Incremental FNV-1a (64-bit) over `f64` bit patterns: the [`fnv1a64`] of their little-endian
/// bytes, one value after another.
///
/// ```
/// use sim_core::hash::TrajectoryHash;
/// let mut a = TrajectoryHash::new();
/// a.add_all(&[1.0, 2.0]);
/// let mut b = TrajectoryHash::new();
/// b.add(1.0);
/// b.add(2.0);
/// assert_eq!(a.finish(), b.finish());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TrajectoryHash(u64);

const OFFSET_BASIS: u64 = 0xcbf2_9ce4_8422_2325;
const PRIME: u64 = 0x0000_0100_0000_01b3;

impl Default for TrajectoryHash {
    fn default() -> Self {
        Self::new()
    }
}

impl TrajectoryHash {
    /// The empty hash.
    pub fn new() -> Self {
        Self(OFFSET_BASIS)
    }

    /// Adds one value (its IEEE-754 bits, little-endian bytes).
    pub fn add(&mut self, value: f64) {
        self.0 = fnv1a64_continue(self.0, &value.to_bits().to_le_bytes());
    }

    /// Adds every value of a slice in order.
    pub fn add_all(&mut self, values: &[f64]) {
        for v in values {
            self.add(*v);
        }
    }

    /// Adds one sample of a run, as the cross-target trajectory hashes do: its time, the
    /// positions `x` and velocities `ẋ` (all degrees of freedom) and the contact forces
    /// `[f1 f2 λ1 λ2]`.
    pub fn add_sample(&mut self, view: &SampleView<'_>) {
        let n = view.model.n_dof();
        self.add(view.state.t_secs);
        self.add_all(&view.state.x[..n]);
        self.add_all(&view.state.xdot[..n]);
        self.add_all(&view.data.dynamics.multipliers_n);
    }

    /// The hash so far.
    pub fn finish(&self) -> u64 {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_match_the_reference_fnv1a_vectors() {
        // The FNV-1a 64 test vectors of Fowler, Noll and Vo (draft-eastlake-fnv, appendix C).
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn a_trajectory_hash_is_the_fnv1a_of_the_values_bytes() {
        let values = [0.0, 1.5, -2.25e-300, f64::MAX];
        let mut bytes = Vec::new();
        for v in values {
            bytes.extend_from_slice(&v.to_bits().to_le_bytes());
        }
        let mut h = TrajectoryHash::new();
        h.add_all(&values);
        assert_eq!(h.finish(), fnv1a64(&bytes));
    }

    #[test]
    fn matches_the_reference_fnv1a_and_sees_single_bits() {
        // FNV-1a 64 of the 8 zero bytes of 0.0_f64.
        let mut h = TrajectoryHash::new();
        h.add(0.0);
        let mut reference = OFFSET_BASIS;
        for _ in 0..8 {
            reference = reference.wrapping_mul(PRIME);
        }
        assert_eq!(h.finish(), reference);
        let mut a = TrajectoryHash::new();
        a.add(1.0);
        let mut b = TrajectoryHash::new();
        b.add(f64::from_bits(1.0_f64.to_bits() + 1));
        assert_ne!(a.finish(), b.finish());
    }
}
