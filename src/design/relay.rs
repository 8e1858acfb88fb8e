//! The boundary-value choice of the relay law (27): given F_min and any one of F_max, t_n or the end time,
//! find the others so that the release rate returns to zero (V = 0) exactly when L = L_end.
//!
//! The end of a relay program is where V falls through zero ([`StopCondition::RateZero`]); its length
//! L_stop grows with t_n and falls with F_max, so each one-parameter problem is a scalar root of
//! L_stop - L_end, bracketed and solved by the Illinois (modified regula falsi) method; the end-time
//! problem nests two of them. When no parameter value reaches L_end, the error gives the nearest
//! reachable end state.

use crate::control::laws::Relay27;
use crate::control::program::{NominalProgram, ProgramEnd, ProgramSpec, StopCondition};
use crate::nominal::{NominalError, NominalModel, NominalState};
use crate::params::ParamError;
use thiserror::Error;

/// The relay boundary-value problem.
#[derive(Debug, Clone, PartialEq)]
pub struct RelayProblem {
    /// The model.
    pub model: NominalModel,
    /// The separation state (at `t0`).
    pub initial: NominalState,
    /// Start time t0 = L0/V0, s.
    pub t0: f64,
    /// Tension before the switch F_min, N.
    pub f_min: f64,
    /// Target end length, m (matched to 1e-6 m).
    pub l_end: f64,
    /// Latest end time considered, s.
    pub t_max: f64,
    /// Relative tolerance of each program.
    pub rtol: f64,
}

/// End state of one relay program.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelayEnd {
    /// F_max, N.
    pub f_max: f64,
    /// t_n, s.
    pub t_n: f64,
    /// Time at which V returned to zero (or t_max), s.
    pub t_end: f64,
    /// Length there, m.
    pub l_end: f64,
    /// Rate there, m/s (0 when the program stopped).
    pub v_end: f64,
    /// In-plane angle theta there, rad.
    pub theta_end: f64,
    /// Did V return to zero before t_max?
    pub stopped: bool,
    /// Did V return to zero before the switch (a stall in the F_min phase)?
    pub stalled: bool,
}

/// A solution of the relay problem.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelaySolution {
    /// The law's parameters and the end state.
    pub end: RelayEnd,
    /// Programs integrated to find it.
    pub evaluations: usize,
}

/// Failure of the relay problem.
#[derive(Debug, Clone, Error)]
pub enum RelayError {
    /// Invalid input.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// A program failed.
    #[error(transparent)]
    Nominal(#[from] NominalError),
    /// No parameter value gives V = 0 at L_end.
    #[error("no relay law with {given} reaches L_end = {l_end:.3} m with V = 0: {why}; nearest reachable end state: L = {:.3} m at t = {:.3} s (F_max = {:.6} N, t_n = {:.3} s)", nearest.l_end, nearest.t_end, nearest.f_max, nearest.t_n)]
    NoSolution {
        /// What was given.
        given: String,
        /// Target, m.
        l_end: f64,
        /// Why.
        why: String,
        /// The end state closest to the target.
        nearest: RelayEnd,
    },
}

impl RelayProblem {
    /// Validate and build.
    pub fn new(
        model: NominalModel,
        initial: NominalState,
        f_min: f64,
        l_end: f64,
        t_max: f64,
        rtol: f64,
    ) -> Result<Self, ParamError> {
        crate::params::positive("V0", initial.l_dot)?;
        crate::params::positive("L0", initial.l)?;
        let t0 = initial.l / initial.l_dot;
        Self::from_state(model, initial, t0, f_min, l_end, t_max, rtol)
    }

    /// As [`Self::new`], from any state `initial` at any time `t0` (s): the start of a later phase of a
    /// mission (`crate::chain::mission`), e.g. from a hold with L' = 0. The rate must be >= 0 and the
    /// length > 0.
    pub fn from_state(
        model: NominalModel,
        initial: NominalState,
        t0: f64,
        f_min: f64,
        l_end: f64,
        t_max: f64,
        rtol: f64,
    ) -> Result<Self, ParamError> {
        crate::params::positive("F_min", f_min)?;
        crate::params::positive("L_end", l_end)?;
        model.sys.check_length("L_end", l_end)?;
        crate::params::non_negative("V0", initial.l_dot)?;
        crate::params::positive("L0", initial.l)?;
        crate::params::finite("t0", t0)?;
        if !(t_max.is_finite() && t_max > t0) {
            return Err(ParamError::new(
                "t_max",
                t_max,
                "must be finite and after the start t0",
            ));
        }
        if !(1e-14..=1e-3).contains(&rtol) {
            return Err(ParamError::new("rtol", rtol, "must be in [1e-14, 1e-3]"));
        }
        Ok(Self {
            model,
            initial,
            t0,
            f_min,
            l_end,
            t_max,
            rtol,
        })
    }

    /// Integrate the relay program with `f_max`, `t_n` to V = 0 (or t_max).
    pub fn end_state(&self, f_max: f64, t_n: f64) -> Result<RelayEnd, RelayError> {
        let law = Relay27::new(self.f_min, f_max, t_n)?;
        let spec = ProgramSpec {
            stop: StopCondition::RateZero,
            t0: self.t0,
            t_max: self.t_max,
            rtol: self.rtol,
        };
        let p = match NominalProgram::build(&self.model, &law, &self.initial, &spec) {
            Ok(p) => p,
            // the whole tether on board runs out before V returns to zero: L_stop is beyond any L_end
            Err(NominalError::Domain { t, y, .. })
                if y[0] >= 0.99 * self.model.sys.max_length() =>
            {
                return Ok(RelayEnd {
                    f_max,
                    t_n,
                    t_end: t,
                    l_end: y[0],
                    v_end: y[1],
                    theta_end: y[2],
                    stopped: false,
                    stalled: false,
                })
            }
            Err(e) => return Err(e.into()),
        };
        let e = p.last();
        Ok(RelayEnd {
            f_max,
            t_n,
            t_end: e.t,
            l_end: e.l(),
            v_end: e.v(),
            theta_end: e.y[2],
            stopped: p.end == ProgramEnd::Stopped,
            stalled: p.end == ProgramEnd::Stopped && e.t < t_n,
        })
    }

    /// Given F_max, find t_n. L_stop increases with t_n: bracketed in [t0, t_max].
    pub fn solve_t_n(&self, f_max: f64) -> Result<RelaySolution, RelayError> {
        crate::params::positive("F_max", f_max)?;
        let mut evals = 0;
        let mut f = |t_n: f64| -> Result<(f64, RelayEnd), RelayError> {
            evals += 1;
            let e = self.end_state(f_max, t_n)?;
            let g = if e.stopped {
                e.l_end - self.l_end
            } else {
                f64::INFINITY
            };
            Ok((g, e))
        };
        let (g_lo, e_lo) = f(self.t0)?;
        if g_lo >= 0.0 {
            return Err(RelayError::NoSolution {
                given: format!("F_max = {f_max} N"),
                l_end: self.l_end,
                why: "even braking with F_max from the start goes past L_end".into(),
                nearest: e_lo,
            });
        }
        // grow the upper end until L_stop passes L_end (or the F_min phase alone stalls short of it)
        let mut hi = self.t0 + 600.0;
        let (mut g_hi, mut e_hi) = f(hi)?;
        while g_hi < 0.0 {
            if e_hi.stalled {
                return Err(RelayError::NoSolution {
                    given: format!("F_max = {f_max} N"),
                    l_end: self.l_end,
                    why: "the deployment stalls (V = 0) in the F_min phase before any switch could help".into(),
                    nearest: e_hi,
                });
            }
            if hi >= self.t_max {
                return Err(RelayError::NoSolution {
                    given: format!("F_max = {f_max} N"),
                    l_end: self.l_end,
                    why: "no switching time before t_max reaches L_end".into(),
                    nearest: e_hi,
                });
            }
            hi = (hi * 1.5).min(self.t_max);
            (g_hi, e_hi) = f(hi)?;
        }
        let (end, ok, finite) = illinois(self.t0, hi, g_lo, g_hi, 1e-12, 1e-6, &mut f)?;
        if !ok {
            return Err(RelayError::NoSolution {
                given: format!("F_max = {f_max} N"),
                l_end: self.l_end,
                why: format!(
                    "at t_n = {:.6} s the end length jumps from short of L_end to a deployment that F_max cannot stop \
                     (the tidal force outgrows F_max)",
                    end.t_n
                ),
                nearest: finite.unwrap_or(end),
            });
        }
        Ok(RelaySolution {
            end,
            evaluations: evals,
        })
    }

    /// Given F_max, find F_min in [`f_lo`, `f_hi`] (N) and t_n ([`Self::solve_t_n`] for each F_min) so that
    /// the program stops (L' = 0) at L_end with the in-plane angle `theta_end` (rad): a swing deployment
    /// that ends leading (theta < 0) or trailing the vertical by a chosen angle. The angle at the stop
    /// is not monotone in F_min in general (it is for the YES2-class case, where a slower deployment
    /// is deflected less; in `tests/val_mission.rs` it falls with F_min): the target must lie between
    /// the angles at the two ends, which bracket the root, found by the Illinois method to 1e-6 rad.
    /// Returns the problem with the F_min found (its `f_min`) and the solution.
    pub fn solve_f_min_for_angle(
        &self,
        f_max: f64,
        theta_end: f64,
        f_lo: f64,
        f_hi: f64,
    ) -> Result<(RelayProblem, RelaySolution), RelayError> {
        crate::params::positive("F_min lower end", f_lo)?;
        if !(f_hi > f_lo && f_hi < f_max) {
            return Err(ParamError::new(
                "F_min upper end",
                f_hi,
                format!("must be in (F_min lower end = {f_lo} N, F_max = {f_max} N)").as_str(),
            )
            .into());
        }
        crate::params::finite("theta_end", theta_end)?;
        let mut evals = 0;
        let mut last: Option<(RelayProblem, RelaySolution)> = None;
        let mut f = |f_min: f64| -> Result<(f64, RelayEnd), RelayError> {
            let p = RelayProblem {
                f_min,
                ..self.clone()
            };
            let sol = p.solve_t_n(f_max)?;
            evals += sol.evaluations;
            let g = sol.end.theta_end - theta_end;
            let e = sol.end;
            last = Some((p, sol));
            Ok((g, e))
        };
        let (g_lo, e_lo) = f(f_lo)?;
        let (g_hi, e_hi) = f(f_hi)?;
        if g_lo.signum() == g_hi.signum() {
            return Err(RelayError::NoSolution {
                given: format!(
                    "F_max = {f_max} N and an end angle of {:.3} deg",
                    theta_end.to_degrees()
                ),
                l_end: self.l_end,
                why: format!(
                    "the end angle is {:.3} deg at F_min = {f_lo} N and {:.3} deg at F_min = {f_hi} N: the \
                     target is not between them",
                    e_lo.theta_end.to_degrees(),
                    e_hi.theta_end.to_degrees()
                ),
                nearest: if g_lo.abs() < g_hi.abs() { e_lo } else { e_hi },
            });
        }
        let mut it = crate::numerics::Illinois::new(crate::numerics::Bracket {
            a: f_lo,
            ga: g_lo,
            b: f_hi,
            gb: g_hi,
        });
        for _ in 0..100 {
            let x = it.next_point();
            let (gx, _) = f(x)?;
            if gx.abs() <= 1e-6 {
                break;
            }
            it.update(x, gx);
        }
        let (p, mut sol) = last.expect("evaluated");
        if (sol.end.theta_end - theta_end).abs() > 1e-6 {
            return Err(RelayError::NoSolution {
                given: format!(
                    "F_max = {f_max} N and an end angle of {:.3} deg",
                    theta_end.to_degrees()
                ),
                l_end: self.l_end,
                why: "the end angle jumps across the target (no continuous F_min reaches it)"
                    .into(),
                nearest: sol.end,
            });
        }
        sol.evaluations = evals;
        Ok((p, sol))
    }

    /// Given t_n, find F_max. L_stop decreases with F_max: bracketed in (F_min, 1000 F_min].
    pub fn solve_f_max(&self, t_n: f64) -> Result<RelaySolution, RelayError> {
        crate::params::non_negative("t_n", t_n)?;
        let mut evals = 0;
        let mut f = |f_max: f64| -> Result<(f64, RelayEnd), RelayError> {
            evals += 1;
            let e = self.end_state(f_max, t_n)?;
            let g = if e.stopped {
                e.l_end - self.l_end
            } else {
                f64::INFINITY
            };
            Ok((g, e))
        };
        let hi = 1000.0 * self.f_min;
        let (g_hi, e_hi) = f(hi)?;
        if g_hi > 0.0 {
            return Err(RelayError::NoSolution {
                given: format!("t_n = {t_n} s"),
                l_end: self.l_end,
                why: "t_n is too late: the tether is already past L_end when the braking starts"
                    .into(),
                nearest: e_hi,
            });
        }
        let lo = self.f_min * (1.0 + 1e-9);
        let (g_lo, e_lo) = f(lo)?;
        if g_lo < 0.0 {
            return Err(RelayError::NoSolution {
                given: format!("t_n = {t_n} s"),
                l_end: self.l_end,
                why: if e_lo.stalled {
                    "the deployment stalls in the F_min phase before t_n".into()
                } else {
                    "t_n is too early: even the weakest braking stops short of L_end".into()
                },
                nearest: e_lo,
            });
        }
        let (end, ok, finite) = illinois(lo, hi, g_lo, g_hi, 1e-12, 1e-6, &mut f)?;
        if !ok {
            return Err(RelayError::NoSolution {
                given: format!("t_n = {t_n} s"),
                l_end: self.l_end,
                why: format!(
                    "at F_max = {:.9} N the end length jumps from short of L_end to a deployment that F_max cannot stop",
                    end.f_max
                ),
                nearest: finite.unwrap_or(end),
            });
        }
        Ok(RelaySolution {
            end,
            evaluations: evals,
        })
    }

    /// Given the end time (s), find F_max and t_n: the outer root over F_max of t_end(F_max) - T, where
    /// t_n(F_max) solves the inner problem [`Self::solve_t_n`]; t_end decreases as F_max grows.
    pub fn solve_end_time(
        &self,
        t_end: f64,
        f_max_range: (f64, f64),
    ) -> Result<RelaySolution, RelayError> {
        crate::params::positive("t_end", t_end)?;
        let (lo, hi) = f_max_range;
        if !(lo > self.f_min && hi > lo && hi.is_finite()) {
            return Err(ParamError::new(
                "F_max range",
                hi,
                format!("needs F_min = {} < lo < hi, finite", self.f_min),
            )
            .into());
        }
        let mut evals = 0;
        let mut f = |f_max: f64| -> Result<(f64, RelayEnd), RelayError> {
            let s = self.solve_t_n(f_max)?;
            evals += s.evaluations;
            Ok((s.end.t_end - t_end, s.end))
        };
        let (g_lo, e_lo) = f(lo)?;
        let (g_hi, e_hi) = f(hi)?;
        if g_lo.signum() == g_hi.signum() {
            let nearest = if g_lo.abs() < g_hi.abs() { e_lo } else { e_hi };
            return Err(RelayError::NoSolution {
                given: format!("end time {t_end} s and F_max in [{lo}, {hi}] N"),
                l_end: self.l_end,
                why: format!(
                    "the end times of the solutions span [{:.3}, {:.3}] s only",
                    e_hi.t_end.min(e_lo.t_end),
                    e_hi.t_end.max(e_lo.t_end)
                ),
                nearest,
            });
        }
        let (end, ok, _) = illinois(lo, hi, g_lo, g_hi, 1e-12, 1e-6, &mut f)?;
        if !ok {
            return Err(RelayError::NoSolution {
                given: format!("end time {t_end} s"),
                l_end: self.l_end,
                why: "the end time of the solutions jumps across the target".into(),
                nearest: end,
            });
        }
        Ok(RelaySolution {
            end,
            evaluations: evals,
        })
    }

    /// The solved part of the family on `n` values of F_max from just above `f_lo` (the smallest feasible
    /// F_max, [`Self::min_feasible_f_max`]) to `f_hi`, spaced quadratically (dense near the lower end, where
    /// the solutions change fastest): (F_max, t_n, end time) in N, s, s.
    pub fn family_curve(&self, f_lo: f64, f_hi: f64, n: usize) -> Vec<(f64, f64, f64)> {
        let grid: Vec<f64> = (0..n)
            .map(|i| {
                f_lo * (1.0 + 1e-6) + (f_hi - f_lo) * (i as f64 / (n.max(2) - 1) as f64).powi(2)
            })
            .collect();
        self.family(&grid)
            .into_iter()
            .filter_map(|(f, r)| r.ok().map(|x| (f, x.end.t_n, x.end.t_end)))
            .collect()
    }

    /// The family of solutions for `f_max` values: (F_max, the solution or the error) for each.
    pub fn family(&self, f_max: &[f64]) -> Vec<(f64, Result<RelaySolution, RelayError>)> {
        f_max.iter().map(|&f| (f, self.solve_t_n(f))).collect()
    }

    /// The smallest F_max (N) in [lo, hi] for which [`Self::solve_t_n`] has a solution, by bisection to
    /// `tol` N (below it the tidal force outgrows the braking and no switching time stops the deployment at
    /// L_end).
    pub fn min_feasible_f_max(&self, lo: f64, hi: f64, tol: f64) -> Result<f64, RelayError> {
        if self.solve_t_n(hi).is_err() {
            return Err(
                ParamError::new("F_max range", hi, "the upper end has no solution either").into(),
            );
        }
        if self.solve_t_n(lo).is_ok() {
            return Ok(lo);
        }
        let (_, b) = crate::numerics::bisect(
            lo,
            hi,
            |_| tol,
            |m| Ok::<_, RelayError>(self.solve_t_n(m).is_ok()),
        )?;
        Ok(b)
    }
}

/// Illinois method ([`crate::numerics::Illinois`]) on [a, b] with g(a), g(b) of opposite signs (an
/// infinite value counts as positive), until |g| <= `gtol` or the bracket is shorter than `xtol`
/// (relative to max(1, |x|)), at most 200 evaluations. Returns the end state at the root (true), or, when
/// the bracket collapses without |g| <= `gtol` (g jumps across zero), the evaluation with the smallest
/// |g| (false) and the one with the smallest finite |g|.
#[allow(clippy::too_many_arguments)]
fn illinois<F>(
    a: f64,
    b: f64,
    ga: f64,
    gb: f64,
    xtol: f64,
    gtol: f64,
    f: &mut F,
) -> Result<(RelayEnd, bool, Option<RelayEnd>), RelayError>
where
    F: FnMut(f64) -> Result<(f64, RelayEnd), RelayError>,
{
    let mut it = crate::numerics::Illinois::new(crate::numerics::Bracket { a, ga, b, gb });
    let mut best: Option<(f64, RelayEnd)> = None;
    let mut best_finite: Option<(f64, RelayEnd)> = None;
    for _ in 0..200 {
        let x = it.next_point();
        let (gx, ex) = f(x)?;
        if best.as_ref().is_none_or(|(g, _)| gx.abs() < g.abs()) {
            best = Some((gx, ex));
        }
        if gx.is_finite() && best_finite.as_ref().is_none_or(|(g, _)| gx.abs() < g.abs()) {
            best_finite = Some((gx, ex));
        }
        if gx.abs() <= gtol {
            return Ok((ex, true, None));
        }
        let br = it.bracket();
        if (br.b - br.a).abs() < xtol * x.abs().max(1.0) {
            break;
        }
        it.update(x, gx);
    }
    // the bracket collapsed without |g| <= gtol: g jumps across zero (a discontinuity)
    let (_, e) = best.expect("at least one iteration");
    Ok((e, false, best_finite.map(|(_, e)| e)))
}
