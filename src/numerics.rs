//! Small numerical tools shared by the models and the design tools: bracketing root finders and cubic
//! Hermite interpolation. One implementation of each, so that a fix reaches every caller.
//!
//! - [`bisect`]: bisection on a predicate that changes from false to true inside a bracket (the critical
//!   gains a*, b* of the stability analysis, the smallest feasible F_max of the relay problem, the time a
//!   program enters a length band).
//! - [`Illinois`]: the Illinois variant of regula falsi (Dowell & Jarratt, BIT 11 (1971) 168-174) on a
//!   function with a sign change, with bisection whenever the secant step leaves the bracket or a value is
//!   not finite (the relay boundary-value problem, event location in the Verlet integrator).
//! - [`hermite`]: the cubic Hermite interpolant of two values and two derivatives on one interval (dense
//!   output of the nominal program and of the Verlet integrator).
//! - [`clip_step`]: a proposed step shortened to land on the next breakpoint and on the end time, without
//!   leaving a sliver of a step (the Verlet and Rosenbrock chain integrators).

/// Bisection of `[lo, hi]` on a predicate that is false at `lo` and true at `hi`, until
/// `hi - lo <= tol(hi)`. Returns the final bracket `(lo, hi)`: `pred(lo)` is false and `pred(hi)` true
/// (for the values the predicate was evaluated at). The caller checks the bracket's ends beforehand; an
/// error of the predicate is returned as it is.
pub fn bisect<E>(
    mut lo: f64,
    mut hi: f64,
    tol: impl Fn(f64) -> f64,
    mut pred: impl FnMut(f64) -> Result<bool, E>,
) -> Result<(f64, f64), E> {
    while hi - lo > tol(hi) {
        let m = 0.5 * (lo + hi);
        if pred(m)? {
            hi = m;
        } else {
            lo = m;
        }
    }
    Ok((lo, hi))
}

/// A bracket of a sign change: `g(a) = ga` and `g(b) = gb` of opposite signs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bracket {
    /// One end.
    pub a: f64,
    /// Value at `a` (may have been scaled down by the Illinois rule).
    pub ga: f64,
    /// The other end: the side where the function has its new sign.
    pub b: f64,
    /// Value at `b` (may have been scaled down by the Illinois rule).
    pub gb: f64,
}

/// The Illinois variant of regula falsi on a [`Bracket`]: [`Illinois::next_point`] gives the point to
/// evaluate, [`Illinois::update`] takes its value. The caller owns the loop and its stopping rules (a
/// tolerance on the value, on the bracket's width, a count), so that each use keeps its own.
///
/// The point is the secant point of the bracket when both values are finite and differ and the point
/// lies strictly inside (else the midpoint). The end whose sign the new value has is replaced; when the
/// same end is replaced twice in a row, the other end's value is halved (the Illinois rule, which keeps
/// the convergence superlinear where plain regula falsi would keep one end fixed). A value of exactly 0
/// moves `a` (so `b` stays where the function already has its new sign); an infinite value counts with
/// its sign.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Illinois {
    br: Bracket,
    side: i8,
}

impl Illinois {
    /// Start from a bracket.
    pub fn new(bracket: Bracket) -> Self {
        Self {
            br: bracket,
            side: 0,
        }
    }

    /// The current bracket.
    pub fn bracket(&self) -> Bracket {
        self.br
    }

    /// The next point to evaluate.
    pub fn next_point(&self) -> f64 {
        let br = &self.br;
        let (lo, hi) = (br.a.min(br.b), br.a.max(br.b));
        if br.ga.is_finite() && br.gb.is_finite() && br.gb != br.ga {
            let x = br.b - br.gb * (br.b - br.a) / (br.gb - br.ga);
            if x > lo && x < hi {
                return x;
            }
        }
        0.5 * (br.a + br.b)
    }

    /// Take the value `gx` at `x` (normally the last [`Self::next_point`]).
    pub fn update(&mut self, x: f64, gx: f64) {
        let br = &mut self.br;
        if gx != 0.0 && (gx < 0.0) == (br.gb < 0.0) {
            br.b = x;
            br.gb = gx;
            if self.side == 1 {
                br.ga *= 0.5;
            }
            self.side = 1;
        } else {
            br.a = x;
            if gx != 0.0 {
                br.ga = gx;
            }
            if self.side == -1 {
                br.gb *= 0.5;
            }
            self.side = -1;
        }
    }
}

/// Cubic Hermite interpolation on `[t0, t1]` of the values `y0`, `y1` with derivatives `f0`, `f1`, at
/// `tq`, into `out` (all of one length). With `t1 <= t0` the interpolant is `y1`.
#[allow(clippy::too_many_arguments)]
pub fn hermite(
    t0: f64,
    y0: &[f64],
    f0: &[f64],
    t1: f64,
    y1: &[f64],
    f1: &[f64],
    tq: f64,
    out: &mut [f64],
) {
    let h = t1 - t0;
    if h <= 0.0 {
        out.copy_from_slice(y1);
        return;
    }
    let s = (tq - t0) / h;
    let (s2, s3) = (s * s, s * s * s);
    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
    let h10 = s3 - 2.0 * s2 + s;
    let h01 = -2.0 * s3 + 3.0 * s2;
    let h11 = s3 - s2;
    for (i, o) in out.iter_mut().enumerate() {
        *o = h00 * y0[i] + h10 * h * f0[i] + h01 * y1[i] + h11 * h * f1[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_is_exact_for_cubics() {
        // p(t) = t^3 - 2 t + 1 on [1, 3]: a cubic is reproduced to round-off
        let p = |t: f64| t * t * t - 2.0 * t + 1.0;
        let dp = |t: f64| 3.0 * t * t - 2.0;
        let mut out = [0.0];
        hermite(
            1.0,
            &[p(1.0)],
            &[dp(1.0)],
            3.0,
            &[p(3.0)],
            &[dp(3.0)],
            2.3,
            &mut out,
        );
        assert!((out[0] - p(2.3)).abs() < 1e-12);
    }

    #[test]
    fn illinois_converges_superlinearly_on_a_smooth_root() {
        // g(x) = x^3 - 2 on [0, 2]: the Illinois rule reaches |g| < 1e-14 in a few dozen evaluations
        // (bisection would need about 50)
        let g = |x: f64| x * x * x - 2.0;
        let mut it = Illinois::new(Bracket {
            a: 0.0,
            ga: g(0.0),
            b: 2.0,
            gb: g(2.0),
        });
        let mut n = 0;
        let root = loop {
            n += 1;
            let x = it.next_point();
            if g(x).abs() < 1e-14 || n > 100 {
                break x;
            }
            it.update(x, g(x));
        };
        assert!(n < 30, "{n} evaluations");
        assert!((root - 2f64.cbrt()).abs() < 1e-13);
    }

    #[test]
    fn bisect_keeps_the_predicate_bracket() {
        let (lo, hi) = bisect::<()>(0.0, 1.0, |_| 1e-12, |x| Ok(x > 0.3)).unwrap();
        assert!(lo <= 0.3 && hi > 0.3 && hi - lo <= 1e-12);
    }
}

/// A step of a one-step integrator after [`clip_step`]: its size `h`, its end `t1`, the breakpoint it ends on
/// (if any) and whether it is the last step of the interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClippedStep {
    /// The step size, s (`t1 - t` up to round-off; `t_end - t` for the last step).
    pub h: f64,
    /// The step's end time, s: exactly `t_end` for the last step, exactly the breakpoint when it ends on one.
    pub t1: f64,
    /// The breakpoint the step ends on (`None` for the last step, which ends on `t_end`).
    pub at_break: Option<f64>,
    /// The step ends on `t_end`.
    pub last: bool,
    /// The first breakpoint after `t` (beyond the slack) and before `t_end`, whether or not the step reaches it.
    pub next_break: Option<f64>,
}

/// The step from `t` of proposed size `h` towards `t_end`, clipped to land on the first of the sorted
/// `breakpoints` that lies in `(t + 1e-12 max(|t|, 1), t_end)` and on `t_end`: a step that would reach within
/// 1 % of either is stretched or shortened to end on it exactly, so no sliver of a step is left behind
/// (times in s). Breakpoints within the slack of `t` count as already passed.
pub fn clip_step(t: f64, h: f64, t_end: f64, breakpoints: &[f64]) -> ClippedStep {
    let slack = 1e-12 * t.abs().max(1.0);
    let mut h = h;
    let mut at_break = None;
    let next_break = breakpoints
        .iter()
        .copied()
        .find(|&b| b > t + slack && b < t_end);
    if let Some(bp) = next_break {
        if t + 1.01 * h >= bp {
            h = bp - t;
            at_break = Some(bp);
        }
    }
    let last = t + 1.01 * h >= t_end;
    if last {
        h = t_end - t;
        at_break = None;
    }
    let t1 = if last {
        t_end
    } else {
        at_break.unwrap_or(t + h)
    };
    ClippedStep {
        h,
        t1,
        at_break,
        last,
        next_break,
    }
}

#[cfg(test)]
mod clip_tests {
    use super::clip_step;

    #[test]
    fn clip_step_lands_on_breakpoints_and_the_end() {
        // a free step, a step stretched by < 1 % onto a breakpoint, a step cut at one, the last step
        let b = [1.0, 2.0];
        let s = clip_step(0.0, 0.5, 3.0, &b);
        assert_eq!((s.h, s.t1, s.at_break, s.last), (0.5, 0.5, None, false));
        let s = clip_step(0.5, 0.496, 3.0, &b);
        assert_eq!((s.t1, s.at_break, s.last), (1.0, Some(1.0), false));
        let s = clip_step(0.5, 10.0, 3.0, &b);
        assert_eq!((s.h, s.t1, s.at_break), (0.5, 1.0, Some(1.0)));
        // a breakpoint within the slack of t counts as passed; the end is reached exactly
        let s = clip_step(2.0 + 1e-13, 0.995, 3.0, &b);
        assert_eq!((s.t1, s.at_break, s.last), (3.0, None, true));
    }
}
