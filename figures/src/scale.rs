//! Axis ranges from finite data (degenerate ranges widened) and tick-label formatting.

use crate::error::FigureError;

/// The closed interval `[min, max]` covered by some finite values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Extent {
    pub min: f64,
    pub max: f64,
}

impl Extent {
    /// The extent of the finite values of `values`, or `None` if there are none.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Option<Self> {
        values
            .into_iter()
            .filter(|v| v.is_finite())
            .fold(None, |acc: Option<Self>, v| {
                Some(match acc {
                    None => Self { min: v, max: v },
                    Some(e) => Self {
                        min: e.min.min(v),
                        max: e.max.max(v),
                    },
                })
            })
    }

    /// The smallest extent holding both.
    pub fn union(self, other: Self) -> Self {
        Self {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    /// `max - min`.
    pub fn span(self) -> f64 {
        self.max - self.min
    }

    /// The midpoint, computed without overflow.
    pub fn centre(self) -> f64 {
        self.min / 2.0 + self.max / 2.0
    }

    /// Checks that the span is finite, so that plotting arithmetic cannot overflow.
    pub fn checked(self, title: &str, axis: &'static str) -> Result<Self, FigureError> {
        // Leave headroom: margins and tick arithmetic multiply the span by small factors.
        if (self.span() * 4.0).is_finite() {
            Ok(self)
        } else {
            Err(FigureError::RangeTooWide {
                title: title.to_owned(),
                axis,
                min: self.min,
                max: self.max,
            })
        }
    }

    /// Widens a zero or vanishing span (one value, identical values) to a readable interval.
    pub fn widened(self) -> Self {
        let magnitude = self.min.abs().max(self.max.abs());
        if self.span() > magnitude * 1e-9 && self.span() > f64::MIN_POSITIVE * 1e6 {
            return self;
        }
        let half = if magnitude > 0.0 {
            magnitude * 0.05
        } else {
            0.5
        };
        let c = self.centre();
        Self {
            min: c - half,
            max: c + half,
        }
    }

    /// Adds `fraction` of the span on both sides.
    pub fn padded(self, fraction: f64) -> Self {
        let pad = self.span() * fraction;
        Self {
            min: self.min - pad,
            max: self.max + pad,
        }
    }

    /// Grows the extent symmetrically about its centre to span `span` (never shrinks).
    pub fn grown_to(self, span: f64) -> Self {
        if span <= self.span() {
            return self;
        }
        let c = self.centre();
        Self {
            min: c - span / 2.0,
            max: c + span / 2.0,
        }
    }
}

/// A tick-label formatter for an axis over `extent` with about `ticks` labels: fixed decimals
/// just fine enough for the tick step, or scientific notation for very large or small values.
pub(crate) fn tick_formatter(extent: Extent, ticks: usize) -> impl Fn(&f64) -> String {
    let magnitude = extent.min.abs().max(extent.max.abs());
    let step = extent.span() / ticks.max(1) as f64;
    let scientific = magnitude >= 1e6 || (magnitude > 0.0 && magnitude < 1e-4);
    // The fewest decimals whose last digit is no coarser than the step (at most 9).
    let decimals = (0..=9)
        .find(|&d| step >= 10f64.powi(-d))
        .map_or(9, |d| usize::try_from(d).unwrap_or(9));
    move |v: &f64| {
        let v = *v;
        // Values within a tiny fraction of a step of zero are zero ("-0.00" otherwise).
        let v = if v.abs() < step * 1e-6 { 0.0 } else { v };
        if scientific {
            format!("{v:.2e}")
        } else {
            format!("{v:.decimals$}")
        }
    }
}

/// Splits `points` into maximal runs of consecutive finite points.
pub(crate) fn finite_runs(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut current = Vec::new();
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            current.push((x, y));
        } else if !current.is_empty() {
            runs.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        runs.push(current);
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extent_skips_non_finite_and_widens_degenerate() {
        let e = Extent::of([f64::NAN, 2.0, f64::INFINITY, 2.0, f64::NEG_INFINITY]).unwrap();
        assert_eq!(e, Extent { min: 2.0, max: 2.0 });
        let w = e.widened();
        assert!(w.min < 2.0 && w.max > 2.0 && (w.centre() - 2.0).abs() < 1e-12);
        let z = Extent { min: 0.0, max: 0.0 }.widened();
        assert_eq!((z.min, z.max), (-0.5, 0.5));
        assert!(Extent::of([f64::NAN]).is_none());
    }

    #[test]
    fn overflowing_span_is_an_error() {
        let e = Extent::of([-1e308, 1e308]).unwrap();
        assert!(matches!(
            e.checked("t", "y"),
            Err(FigureError::RangeTooWide { axis: "y", .. })
        ));
    }

    #[test]
    fn runs_break_at_non_finite_points() {
        let runs = finite_runs(&[(0.0, 1.0), (1.0, f64::NAN), (2.0, 3.0), (3.0, 4.0)]);
        assert_eq!(runs, vec![vec![(0.0, 1.0)], vec![(2.0, 3.0), (3.0, 4.0)]]);
    }

    #[test]
    fn tick_labels_have_just_enough_decimals() {
        let f = tick_formatter(Extent { min: 0.0, max: 5.0 }, 10);
        assert_eq!(f(&2.5), "2.5");
        let f = tick_formatter(
            Extent {
                min: -0.02,
                max: 0.05,
            },
            8,
        );
        assert_eq!(f(&0.01), "0.010");
        assert_eq!(f(&-1e-18), "0.000");
        let f = tick_formatter(Extent { min: 0.0, max: 1e7 }, 5);
        assert_eq!(f(&2e6), "2.00e6");
    }
}
