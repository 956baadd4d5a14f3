//! Bracketing root finder for event location on the dense output.

/// Hard cap on the number of evaluations of the event function in one [`locate_root`] call.
pub const MAX_ROOT_ITERATIONS: u32 = 64;

/// Locates a sign change of a scalar event function `g` inside one step `[t_lo_secs, t_hi_secs]`.
///
/// `g_lo = g(t_lo_secs)` and `g_hi = g(t_hi_secs)` are passed in (the caller already has them);
/// `g` evaluates the event function at an intermediate time, normally on the integrator's dense
/// output ([`super::Stepper::interpolate`]).
///
/// **Which side is returned:** the result is the upper end of the final bracket, i.e. the point
/// *just after* the crossing: `g(t_event)` has already changed sign (or is exactly 0) relative to
/// `g_lo`, and the true crossing lies in `[t_event − tol_secs, t_event]`. Restarting a simulation
/// at `t_event` therefore starts on the new side of the event surface.
///
/// "Changed sign" means: if `g_lo > 0`, `g ≤ 0`; if `g_lo < 0`, `g ≥ 0` (a NaN value counts as
/// not changed). Returns `Ok(None)` if `g_hi` has not changed sign relative to `g_lo`, if
/// `g_lo` is 0 or NaN (no reference sign: a zero at the start of a step belongs to the previous
/// step's event), or if `t_hi_secs < t_lo_secs` or either time is not finite.
///
/// Method: Illinois-modified regula falsi with a bisection safeguard. A bracket with
/// `g(t_lo)` unchanged and `g(t_hi)` changed is kept at all times. A secant step is only taken
/// while enough iterations remain to finish by pure bisection, so the function stops after at
/// most [`MAX_ROOT_ITERATIONS`] evaluations of `g` and returns a bracket end within `tol_secs` of
/// the crossing whenever `(t_hi − t_lo) / tol_secs ≤ 2⁶⁴` (it also stops when the bracket can
/// no longer be split in floating point). If `g` crosses zero several times inside the step, a
/// crossing is found but not necessarily the earliest: keep steps short compared to the
/// spacing of events (e.g. via `h_max_secs`). `tol_secs ≤ 0` means "as tight as floating point
/// allows".
///
/// # Errors
///
/// The first error returned by `g`, unchanged.
pub fn locate_root<E>(
    t_lo_secs: f64,
    t_hi_secs: f64,
    g_lo: f64,
    g_hi: f64,
    mut g: impl FnMut(f64) -> Result<f64, E>,
    tol_secs: f64,
) -> Result<Option<f64>, E> {
    if g_lo.is_nan() || g_lo == 0.0 || !t_lo_secs.is_finite() || !t_hi_secs.is_finite() {
        return Ok(None);
    }
    let lo_positive = g_lo > 0.0;
    let changed = |v: f64| if lo_positive { v <= 0.0 } else { v >= 0.0 };
    if !changed(g_hi) || t_hi_secs < t_lo_secs {
        return Ok(None);
    }
    let (mut a, mut b) = (t_lo_secs, t_hi_secs);
    let (mut ga, mut gb) = (g_lo, g_hi);
    // +1: the last update moved `a`; -1: it moved `b`; 0: none yet (Illinois bookkeeping).
    let mut last_side = 0_i8;
    for iter in 0..MAX_ROOT_ITERATIONS {
        let width = b - a;
        if width <= tol_secs {
            break;
        }
        // Bisections still needed to reach the tolerance from the current bracket.
        let remaining = MAX_ROOT_ITERATIONS - iter;
        let use_secant = bisections_needed(width, tol_secs) < remaining;
        let mid = a + 0.5 * width;
        let t = if use_secant && ga.is_finite() && gb.is_finite() && ga != gb {
            let s = b - gb * (width / (gb - ga));
            if s > a && s < b { s } else { mid }
        } else {
            mid
        };
        if t <= a || t >= b {
            // The bracket cannot be split any further in floating point.
            break;
        }
        let v = g(t)?;
        if changed(v) {
            b = t;
            gb = v;
            if last_side == -1 {
                ga *= 0.5;
            }
            last_side = -1;
        } else {
            a = t;
            // A NaN is "not changed"; keep a usable secant value.
            ga = if v.is_nan() { ga } else { v };
            if last_side == 1 {
                gb *= 0.5;
            }
            last_side = 1;
        }
    }
    Ok(Some(b))
}

/// Number of halvings of `width` needed to get to `tol` or below (saturates at `u32::MAX`).
fn bisections_needed(width: f64, tol: f64) -> u32 {
    if tol <= 0.0 {
        return u32::MAX;
    }
    let mut w = width;
    let mut n = 0_u32;
    while w > tol && n < u32::MAX {
        w *= 0.5;
        n += 1;
    }
    n
}
