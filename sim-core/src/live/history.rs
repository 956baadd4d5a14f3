//! [`SampleHistory`]: the bounded ring of a live run's sample rows (the values of
//! [`Observables::columns`](crate::observe::Observables::columns), in the table's column order),
//! numbered from the run's first sample; the oldest rows make way for new ones.

use std::collections::VecDeque;

/// The newest sample rows of a run, at most [`SampleHistory::capacity`] of them: sample
/// [`SampleHistory::first`] is the oldest kept, [`SampleHistory::end`] the number of samples
/// pushed so far (kept or not). Memory grows with what is kept, up to the capacity.
#[derive(Clone, Debug)]
pub struct SampleHistory {
    /// Values per row.
    width: usize,
    /// Most rows kept.
    capacity: usize,
    /// The kept rows, flat, oldest first.
    values: VecDeque<f64>,
    /// The number of the oldest kept row.
    first: u64,
}

/// Rows to reserve room for at least when the ring first grows.
const MIN_GROWTH_ROWS: usize = 64;

impl SampleHistory {
    /// An empty history of rows of `width` values keeping at most `capacity` rows (at least 1).
    pub fn new(width: usize, capacity: usize) -> Self {
        Self {
            width,
            capacity: capacity.max(1),
            values: VecDeque::new(),
            first: 0,
        }
    }

    /// Values per row.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Most rows kept.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Keeps at most `rows` rows from now on (at least 1), dropping the oldest beyond.
    pub fn set_capacity(&mut self, rows: usize) {
        self.capacity = rows.max(1);
        self.trim();
        // Saturating: a capacity of `usize::MAX` rows ("keep everything") must not overflow.
        self.values
            .shrink_to(self.capacity.saturating_mul(self.width));
    }

    /// Rows kept.
    pub fn len(&self) -> usize {
        self.values.len().checked_div(self.width).unwrap_or(0)
    }

    /// Whether no row is kept.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// The number of the oldest kept row (= [`SampleHistory::end`] when none is kept).
    pub fn first(&self) -> u64 {
        self.first
    }

    /// The number of rows pushed so far: one past the newest.
    pub fn end(&self) -> u64 {
        self.first + self.len() as u64
    }

    /// Forgets every row; numbering starts again at 0.
    pub fn clear(&mut self) {
        self.values.clear();
        self.first = 0;
    }

    /// Forgets the rows older than sample `k` (a reader took them), keeping the numbering:
    /// the history then holds only what is still to be read.
    pub fn forget_before(&mut self, k: u64) {
        let drop = usize::try_from(k.saturating_sub(self.first))
            .unwrap_or(usize::MAX)
            .min(self.len());
        self.values.drain(..drop * self.width);
        self.first += drop as u64;
    }

    /// Appends one row (its first [`SampleHistory::width`] values; missing ones are NaN),
    /// dropping the oldest beyond the capacity.
    pub fn push(&mut self, row: &[f64]) {
        let w = self.width;
        if self.values.len() + w > self.values.capacity() {
            // Grow by doubling, but never past the capacity (and the row that comes and goes).
            let rows = (2 * self.len())
                .max(MIN_GROWTH_ROWS)
                .min(self.capacity.saturating_add(1));
            let target = rows.max(self.len() + 1) * w;
            self.values
                .reserve_exact(target.saturating_sub(self.values.len()));
        }
        let given = row.len().min(w);
        self.values.extend(&row[..given]);
        self.values
            .extend(core::iter::repeat_n(f64::NAN, w - given));
        self.trim();
    }

    fn trim(&mut self) {
        let excess = self.len().saturating_sub(self.capacity);
        if excess > 0 {
            self.values.drain(..excess * self.width);
            self.first += excess as u64;
        }
    }

    /// Row `k` (a sample number), if it is kept.
    pub fn row(&self, k: u64) -> Option<impl Iterator<Item = f64> + '_> {
        let i = usize::try_from(k.checked_sub(self.first)?).ok()?;
        (i < self.len()).then(|| {
            self.values
                .range(i * self.width..(i + 1) * self.width)
                .copied()
        })
    }

    /// The kept rows from sample `k` on (from [`SampleHistory::first`] if `k` is older): where
    /// they start and how many there are.
    pub fn since(&self, k: u64) -> (u64, usize) {
        let from = k.clamp(self.first, self.end());
        (from, usize::try_from(self.end() - from).unwrap_or(0))
    }

    /// Appends the kept rows from sample `k` on to `out`, row after row, every value of each
    /// (`columns` `None`) or the values at `columns` in that order (each index below
    /// [`SampleHistory::width`]; others give NaN); returns the number of the first row
    /// written and how many rows were. `out` is any sink of numbers: a `Vec<f64>`, or an
    /// encoder that writes them straight into a message.
    pub fn copy_since(
        &self,
        k: u64,
        columns: Option<&[usize]>,
        out: &mut impl Extend<f64>,
    ) -> (u64, usize) {
        self.copy_range(k, u64::MAX, columns, out)
    }

    /// [`SampleHistory::copy_since`] of the kept rows from sample `k` up to, not including,
    /// sample `until`.
    pub fn copy_range(
        &self,
        k: u64,
        until: u64,
        columns: Option<&[usize]>,
        out: &mut impl Extend<f64>,
    ) -> (u64, usize) {
        let (from, kept) = self.since(k);
        let count = kept.min(usize::try_from(until.saturating_sub(from)).unwrap_or(usize::MAX));
        let skip = usize::try_from(from - self.first).unwrap_or(0) * self.width;
        match columns {
            None => out.extend(self.values.range(skip..skip + count * self.width).copied()),
            Some(columns) => {
                let (a, b) = self.values.as_slices();
                let at = |i: usize| {
                    if i < a.len() {
                        a[i]
                    } else {
                        b.get(i - a.len()).copied().unwrap_or(f64::NAN)
                    }
                };
                for r in 0..count {
                    let base = skip + r * self.width;
                    out.extend(columns.iter().map(|&c| {
                        if c < self.width {
                            at(base + c)
                        } else {
                            f64::NAN
                        }
                    }));
                }
            }
        }
        (from, count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows_of(h: &SampleHistory, k: u64, columns: Option<&[usize]>) -> (u64, usize, Vec<f64>) {
        let mut out = Vec::new();
        let (from, count) = h.copy_since(k, columns, &mut out);
        (from, count, out)
    }

    #[test]
    fn a_range_stops_before_its_end_and_within_what_is_kept() {
        let mut h = SampleHistory::new(2, 4);
        for k in 0..10 {
            h.push(&[f64::from(k), -f64::from(k)]);
        }
        let mut out = Vec::new();
        // Kept: 6..10. From 7 up to (not including) 9, all columns and one column.
        assert_eq!(h.copy_range(7, 9, None, &mut out), (7, 2));
        assert_eq!(out, [7.0, -7.0, 8.0, -8.0]);
        out.clear();
        assert_eq!(h.copy_range(0, 8, Some(&[1]), &mut out), (6, 2));
        assert_eq!(out, [-6.0, -7.0]);
        out.clear();
        assert_eq!(h.copy_range(8, 5, None, &mut out), (8, 0));
        assert_eq!(
            h.copy_range(3, u64::MAX, None, &mut out),
            h.copy_since(3, None, &mut Vec::new())
        );
    }

    #[test]
    fn the_largest_capacities_do_not_overflow() {
        // `Sim::setHistoryLimit(n)` passes any count a caller gives; in debug builds
        // `capacity * width` and `capacity + 1` overflowed for `usize::MAX`.
        let mut h = SampleHistory::new(3, usize::MAX);
        h.set_capacity(usize::MAX);
        for k in 0..100 {
            h.push(&[f64::from(k); 3]);
        }
        assert_eq!((h.first(), h.end(), h.len()), (0, 100, 100));
        assert_eq!(rows_of(&h, u64::MAX, None), (100, 0, vec![]));
        let (from, count, out) = rows_of(&h, 99, Some(&[2, 7]));
        assert_eq!((from, count, out[0]), (99, 1, 99.0));
        assert!(out[1].is_nan(), "a column past the width is NaN");
        h.set_capacity(usize::MAX - 1);
        assert_eq!(h.len(), 100);
    }

    #[test]
    fn the_ring_keeps_the_newest_rows_numbered_from_the_first_sample() {
        let mut h = SampleHistory::new(3, 4);
        assert_eq!((h.first(), h.end(), h.len()), (0, 0, 0));
        for k in 0..10 {
            let v = f64::from(k);
            h.push(&[v, 10.0 * v, 100.0 * v]);
        }
        assert_eq!((h.first(), h.end(), h.len()), (6, 10, 4));
        assert!(
            h.values.capacity() < 3 * 4 * 2 + 3 * MIN_GROWTH_ROWS,
            "bounded memory"
        );
        assert!(h.row(5).is_none());
        assert_eq!(
            h.row(7).map(Iterator::collect::<Vec<_>>),
            Some(vec![7.0, 70.0, 700.0])
        );
        assert!(h.row(10).is_none());
        // From an older sample: what is kept; from a later one: nothing.
        assert_eq!(rows_of(&h, 0, None).0, 6);
        assert_eq!(
            rows_of(&h, 8, None),
            (8, 2, vec![8.0, 80.0, 800.0, 9.0, 90.0, 900.0])
        );
        assert_eq!(rows_of(&h, 12, None), (10, 0, vec![]));
        // A subset of columns, in the order asked, across the wrap of the ring.
        assert_eq!(
            rows_of(&h, 8, Some(&[2, 0])),
            (8, 2, vec![800.0, 8.0, 900.0, 9.0])
        );
        let (_, _, out) = rows_of(&h, 0, Some(&[1, 5]));
        assert_eq!((out.len(), out[0], out[2]), (8, 60.0, 70.0));
        assert!(out[1].is_nan(), "a column past the width is NaN");
        // A short row is padded with NaN.
        h.push(&[1.0]);
        let last: Vec<f64> = h.row(10).map(Iterator::collect).unwrap_or_default();
        assert_eq!(last[0], 1.0);
        assert!(last[1].is_nan() && last[2].is_nan());
        h.set_capacity(2);
        assert_eq!((h.first(), h.end()), (9, 11));
        h.forget_before(10);
        assert_eq!((h.first(), h.end(), h.len()), (10, 11, 1));
        h.forget_before(99);
        assert_eq!((h.first(), h.end(), h.len()), (11, 11, 0));
        h.clear();
        assert_eq!((h.first(), h.end(), h.is_empty()), (0, 0, true));
    }
}
