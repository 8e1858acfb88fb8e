//! The constrained choice of the parameters (a, b) of law (24): the paper's "two-parameter problem of
//! constrained optimization min_{a,b} J" (text after eq. 26), optionally with the separation rate V0 as a
//! third variable ("the relative rate of separation ... can be given or included in the set of chosen
//! parameters").
//!
//! # The problem
//!
//! For given (a, b) (and V0) the nominal program of law (24) is built from the separation state
//! ([`NominalProgram::build`], model (20)-(22)), with the lower force limit F_min of (26) applied as the
//! clamp of the paper's "simple algorithm" (F_n = F_min while (24) gives less, as [`Law24`] does), until the
//! stop condition |L - L_end| <= delta_l and |V| <= delta_V holds (or t_max passes).
//!
//! - **Criterion** J ([`Criterion`]): by default the deployment time, the time after separation at which
//!   the stop condition is met; or any function of the built program. A program that reaches t_max
//!   before the stop condition is infeasible, whatever the criterion.
//! - **Constraints** ([`Constraint`]), evaluated at every knot (accepted step and switch instant) of the
//!   program, each extreme then refined on the program's dense output between the neighbouring knots
//!   (so a reported peak is never below the largest knot value, and the margins vary smoothly with the
//!   parameters):
//!   - V_min <= V (25), while the length has not yet reached the fraction
//!     [`TuningProblem::v_min_until_fraction`] of L_end (default 0.95). A deployment to the vertical
//!     necessarily ends with V -> 0 (eq. 24 is built so that L = L_end, V = 0 is an equilibrium), so the
//!     lower limit of (25) can only hold on the way out; the paper places its violation "in the initial
//!     section ... immediately after the separation". The value of V where L first reaches the fraction
//!     (located on the dense output) is included, so the margin does not jump with the step placement.
//!   - V <= V_max (25), along the whole program.
//!   - F_n <= F_max (26), along the whole program. Unlike a scenario's `F_max_N` (a clamp of the law), here
//!     F_max is a constraint: a clamp at F_max would change the end state of law (24).
//!   - no retraction, V >= 0 from the fraction on (on by default, [`TuningProblem::no_retraction`]): the
//!     paper's condition b > b_* for mechanisms that "only operate for deceleration and have no tether
//!     retraction". Without it, b < b_* gives an overshoot of L_end with V < 0.
//! - **Bounds**: a in [3 + 1e-3, 12] and b in [0.5, 12] by default. For a < a_* the end state is unstable;
//!   the paper gives a_* = 3 in the limit of a weightless tether and a massive base, and the linear
//!   stability analysis of this law ([`crate::design::stability`]) gives a_* = 3 for the law as
//!   implemented (v_e of the deployed system in F_n), hence the default lower bound just above 3.
//!
//! # The landscape
//!
//! For the paper's case (and the others tried) the feasible set is a thin curved band in the (a, b) box,
//! bounded by the stop condition within t_max (a near 3, or b large: slow), by V_max (large a: the tether
//! runs out fast while (24) stays below F_min) and by the no-retraction condition (small b: an overshoot).
//! The deployment time is piecewise smooth with jumps: the libration theta couples into L'' through
//! the tidal term, so the approach to L_end carries ripples, and the instant at which |V| <= delta_V and
//! |L - L_end| <= delta_l first hold together moves by a fraction of a libration period where a ripple
//! crosses the tolerance. Along a constraint boundary this makes many local minima; the global one is
//! typically the corner where V_max meets the no-retraction boundary. Hence starts spread over the box
//! and a denser start grid than 4 x 4. For the paper's case with V_max = 5 m/s (see
//! `benches/tuning.rs`): the three best 4 x 4 grid points by penalised cost, unspread, led to a local
//! minimum of 28258 s at (4.68, 7.21); spread starts from 4 x 4 reach 18715 s at (3.378, 1.742), and the
//! default 10 x 10 grid 18426 s at (3.3906, 1.7654), the corner.
//!
//! # The method
//!
//! 1. A coarse grid ([`OptimizerSettings::start_grid`], default 10 x 10, x 10 in V0 when it is a
//!    variable) over the box.
//! 2. Nelder-Mead ([`argmin`]) from the best grid points by penalised cost (default 6 starts, at least 1.5
//!    grid cells apart, [`OptimizerSettings::start_separation`]), on the exact (L1) penalty function
//!    phi = J / J_s + mu sum_i max(0, -m_i) / s_i, where m_i are the margins, s_i the limits' own values
//!    (V0 for the no-retraction margin), J_s the largest criterion on the coarse grid and mu = 10
//!    ([`OptimizerSettings::penalty`]); for mu above the (scaled) Lagrange multipliers the minimum of phi
//!    is the constrained minimum, and outside the feasible set phi grows with the violation. Programs that
//!    reach t_max cost mu (1 + the distance from the end state) more, failed programs more still, and
//!    points outside the box are evaluated at the nearest point of the box plus mu times the distance.
//!    The optimiser works in coordinates scaled to [0, 1] on each bound interval; the initial simplex has
//!    sides of half a grid cell.
//! 3. A polishing Nelder-Mead run from the best feasible point with a simplex of 1/20 of a cell.
//!
//! About 1200 programs for a two-variable problem (0.4 s for the paper's case at rtol 1e-8).
//!
//! The answer is the best *feasible* point evaluated (grid or iterate): the exact penalty's minimiser
//! lies on the boundary when a constraint binds, where Nelder-Mead's last simplex may straddle it. All of
//! it is deterministic. If no point is feasible, [`TuningError::Infeasible`] names the constraint that
//! cannot be met and by how much at the point where it comes closest.
//!
//! [`brute_force_grid`] evaluates the same criterion and margins on a regular grid (for checking the
//! optimiser, the CSV output and the contour figure of the application layer, `app::figures::tune_contour`);
//! `app::commands::tune::run_tune_command` is the
//! `tune` command of the command line.

use crate::control::laws::Law24;
use crate::control::program::{
    NominalProgram, ProgramEnd, ProgramPoint, ProgramSpec, StopCondition,
};
use crate::nominal::{NominalModel, NominalState};
use crate::params::ParamError;
use std::fmt;
use std::sync::Arc;

mod grid;
mod optimise;

pub use grid::{brute_force_grid, GridResult};
pub use optimise::{fmt_point, tune, tune_search, tune_with};

/// Default lower bound of a: just above a_* = 3 (see the module documentation).
pub const DEFAULT_A_LO: f64 = 3.0 + 1e-3;
/// Default upper bound of a.
pub const DEFAULT_A_HI: f64 = 12.0;
/// Default bounds of b.
pub const DEFAULT_B_BOUNDS: (f64, f64) = (0.5, 12.0);
/// Default fraction of L_end up to which V_min of (25) is enforced.
pub const DEFAULT_V_MIN_FRACTION: f64 = 0.95;

/// A constraint of the tuning problem (inequalities (25), (26) and the no-retraction condition).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Constraint {
    /// V_min <= V (25) until L first reaches the fraction of L_end, m/s.
    VMin,
    /// V <= V_max (25), m/s.
    VMax,
    /// F_n <= F_max (26), N.
    FMax,
    /// V >= 0 once L has reached the fraction of L_end (no retraction: b > b_*), m/s.
    NoRetraction,
}

impl Constraint {
    /// All constraints, in report order.
    pub const ALL: [Constraint; 4] = [
        Constraint::VMin,
        Constraint::VMax,
        Constraint::FMax,
        Constraint::NoRetraction,
    ];

    /// Short name (`V_min`, `V_max`, `F_max`, `no_retraction`), used in errors, CSV and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Constraint::VMin => "V_min",
            Constraint::VMax => "V_max",
            Constraint::FMax => "F_max",
            Constraint::NoRetraction => "no_retraction",
        }
    }

    /// Unit of the limit, the value and the margin.
    pub fn unit(self) -> &'static str {
        match self {
            Constraint::FMax => "N",
            _ => "m/s",
        }
    }

    /// Unit as written in CSV headers (`m_per_s`, `N`).
    pub fn unit_key(self) -> &'static str {
        match self {
            Constraint::FMax => "N",
            _ => "m_per_s",
        }
    }

    /// Whether the constraint is an upper limit (value <= limit) rather than a lower one.
    pub fn is_upper(self) -> bool {
        matches!(self, Constraint::VMax | Constraint::FMax)
    }

    /// What the constrained value is, in words.
    fn quantity(self) -> &'static str {
        match self {
            Constraint::VMin => "rate V before the length reaches the fraction of L_end",
            Constraint::VMax => "rate V",
            Constraint::FMax => "tension F_n",
            Constraint::NoRetraction => "rate V after the length reaches the fraction of L_end",
        }
    }
}

impl fmt::Display for Constraint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A user criterion: a function of the built program (smaller is better).
pub type CriterionFn = Arc<dyn Fn(&NominalProgram<'_>) -> f64 + Send + Sync>;

/// The optimality criterion J of the paper's min_{a,b} J.
#[derive(Clone, Default)]
pub enum Criterion {
    /// The deployment time: the time after separation (s) at which the stop condition is met.
    #[default]
    DeploymentTime,
    /// A function of the program (called only for programs that met the stop condition).
    Custom {
        /// Name for reports.
        name: String,
        /// Unit for reports and the CSV header (e.g. `s`, `J`).
        unit: String,
        /// The function.
        f: CriterionFn,
    },
}

impl Criterion {
    /// A user criterion named `name` in `unit`.
    pub fn custom(
        name: impl Into<String>,
        unit: impl Into<String>,
        f: impl Fn(&NominalProgram<'_>) -> f64 + Send + Sync + 'static,
    ) -> Self {
        Criterion::Custom {
            name: name.into(),
            unit: unit.into(),
            f: Arc::new(f),
        }
    }

    /// Name for reports.
    pub fn name(&self) -> &str {
        match self {
            Criterion::DeploymentTime => "deployment time",
            Criterion::Custom { name, .. } => name,
        }
    }

    /// Unit.
    pub fn unit(&self) -> &str {
        match self {
            Criterion::DeploymentTime => "s",
            Criterion::Custom { unit, .. } => unit,
        }
    }

    fn eval(&self, p: &NominalProgram<'_>) -> f64 {
        match self {
            Criterion::DeploymentTime => p.t_end(),
            Criterion::Custom { f, .. } => f(p),
        }
    }
}

impl fmt::Debug for Criterion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Criterion::DeploymentTime => f.write_str("DeploymentTime"),
            Criterion::Custom { name, unit, .. } => f
                .debug_struct("Custom")
                .field("name", name)
                .field("unit", unit)
                .finish_non_exhaustive(),
        }
    }
}

/// Settings of the multistart Nelder-Mead search.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizerSettings {
    /// Points per variable of the coarse start grid (>= 2; default 10).
    pub start_grid: usize,
    /// Number of Nelder-Mead starts taken from the best grid points (>= 1; default 6).
    pub starts: usize,
    /// Smallest distance between two starts, in cells of the start grid (largest coordinate difference;
    /// finite, >= 0; default 1.5): spreads the starts over the box rather than around one local minimum.
    pub start_separation: f64,
    /// Iterations per start (>= 1; default 80).
    pub max_iters: u64,
    /// Iterations of the polishing run (default 60; 0: no polish).
    pub polish_iters: u64,
    /// Penalty weight mu of the exact penalty (finite, > 0; default 10).
    pub penalty: f64,
    /// Nelder-Mead stops when the standard deviation of the simplex's penalised costs falls below this
    /// (finite, >= 0; default 1e-10; the costs are scaled by the largest grid criterion).
    pub cost_tolerance: f64,
}

impl Default for OptimizerSettings {
    fn default() -> Self {
        Self {
            start_grid: 10,
            starts: 6,
            start_separation: 1.5,
            max_iters: 80,
            polish_iters: 60,
            penalty: 10.0,
            cost_tolerance: 1e-10,
        }
    }
}

/// The tuning problem of law (24): model, separation state, targets, limits (25)-(26), bounds and criterion.
///
/// All quantities SI. Build with [`TuningProblem::new`] (defaults) or from a scenario
/// (`crate::scenario::NominalScenario::tuning_problem`),
/// then set fields; every entry point calls [`TuningProblem::validate`].
#[derive(Debug, Clone)]
pub struct TuningProblem {
    /// The nominal model (20)-(22).
    pub model: NominalModel,
    /// State at the start of the integration, L = L0 (small) and L' = V0: the program starts at
    /// t0 = L0 / V0, the time the separation takes to reach L0 (as in [`crate::scenario`]). When V0 is a
    /// variable ([`Self::v0_bounds`]), `l_dot` is replaced by the trial V0.
    pub initial: NominalState,
    /// End length L_end, m.
    pub l_end: f64,
    /// Lower force limit F_min of (26), N: applied as the clamp of law (24) (F_n = F_min while (24) gives
    /// less), not as a constraint.
    pub f_min: f64,
    /// Upper force limit F_max of (26), N: a constraint F_n <= F_max along the program (None: none).
    pub f_max: Option<f64>,
    /// Lower rate limit V_min of (25), m/s (> 0; None: none), enforced until L first reaches
    /// [`Self::v_min_until_fraction`] L_end.
    pub v_min: Option<f64>,
    /// Upper rate limit V_max of (25), m/s (None: none).
    pub v_max: Option<f64>,
    /// Fraction of L_end up to which V_min is enforced (0 < fraction < 1; default 0.95): V tends to 0 at
    /// the end of any deployment to the vertical, so (25)'s lower limit can only hold on the way out.
    pub v_min_until_fraction: f64,
    /// Require V >= 0 once L has reached the fraction (no retraction; default true).
    pub no_retraction: bool,
    /// Length tolerance delta_l of the stop condition, m.
    pub delta_l: f64,
    /// Rate tolerance delta_V of the stop condition, m/s.
    pub delta_v: f64,
    /// Latest end time, s after separation: a program that has not stopped by then is infeasible.
    pub t_max: f64,
    /// Relative tolerance of the integration.
    pub rtol: f64,
    /// Bounds (lo, hi) of a (dimensionless; default (3 + 1e-3, 12)).
    pub a_bounds: (f64, f64),
    /// Bounds (lo, hi) of b (dimensionless; default (0.5, 12)).
    pub b_bounds: (f64, f64),
    /// Bounds (lo, hi) of V0, m/s, when the separation rate is a third variable (None: V0 fixed at
    /// `initial.l_dot`).
    pub v0_bounds: Option<(f64, f64)>,
    /// The criterion J.
    pub criterion: Criterion,
    /// Optimiser settings.
    pub optimizer: OptimizerSettings,
}

impl TuningProblem {
    /// A problem with the defaults: separation along the local vertical at `v0` (m/s) from L0 = 0.01 m, the
    /// clamp `f_min` (N), no F_max, V_min, V_max, the stop tolerances delta_l = 0.2 % of L_end and
    /// delta_V = 0.01 m/s (those of `paper-cases/law24_fig2.toml`), t_max = 60000 s, rtol = 1e-8, the
    /// default bounds, the deployment time as criterion. Values are checked by [`Self::validate`].
    pub fn new(model: NominalModel, l_end: f64, v0: f64, f_min: f64) -> Self {
        Self {
            model,
            initial: NominalState {
                l: 0.01,
                l_dot: v0,
                theta: 0.0,
                theta_dot: 0.0,
                beta: 0.0,
                beta_dot: 0.0,
            },
            l_end,
            f_min,
            f_max: None,
            v_min: None,
            v_max: None,
            v_min_until_fraction: DEFAULT_V_MIN_FRACTION,
            no_retraction: true,
            delta_l: 2e-3 * l_end,
            delta_v: 0.01,
            t_max: 60_000.0,
            rtol: 1e-8,
            a_bounds: (DEFAULT_A_LO, DEFAULT_A_HI),
            b_bounds: DEFAULT_B_BOUNDS,
            v0_bounds: None,
            criterion: Criterion::DeploymentTime,
            optimizer: OptimizerSettings::default(),
        }
    }

    /// Check every field: names the field (`tuning.<field>`) and the allowed range on failure.
    pub fn validate(&self) -> Result<(), ParamError> {
        use crate::params::{finite, positive};
        positive("tuning.l_end", self.l_end)?;
        self.model.sys.check_length("tuning.l_end", self.l_end)?;
        self.model.check_state(&self.initial)?;
        positive("tuning.initial.l_dot (V0)", self.initial.l_dot)?;
        if self.initial.l >= self.l_end {
            return Err(ParamError::new(
                "tuning.initial.l (L0)",
                self.initial.l,
                format!("must be < L_end = {} m", self.l_end),
            ));
        }
        positive("tuning.f_min", self.f_min)?;
        if let Some(f) = self.f_max {
            positive("tuning.f_max", f)?;
            if f <= self.f_min {
                return Err(ParamError::new(
                    "tuning.f_max",
                    f,
                    format!("must be > F_min = {} N", self.f_min),
                ));
            }
        }
        if let Some(v) = self.v_min {
            positive("tuning.v_min", v)?;
        }
        if let Some(v) = self.v_max {
            positive("tuning.v_max", v)?;
            if let Some(lo) = self.v_min {
                if v <= lo {
                    return Err(ParamError::new(
                        "tuning.v_max",
                        v,
                        format!("must be > V_min = {lo} m/s"),
                    ));
                }
            }
        }
        let fr = finite("tuning.v_min_until_fraction", self.v_min_until_fraction)?;
        if !(fr > 0.0 && fr < 1.0) {
            return Err(ParamError::new(
                "tuning.v_min_until_fraction",
                fr,
                "must be in (0, 1)",
            ));
        }
        positive("tuning.delta_l", self.delta_l)?;
        if self.delta_l >= self.l_end {
            return Err(ParamError::new(
                "tuning.delta_l",
                self.delta_l,
                format!("must be < L_end = {} m", self.l_end),
            ));
        }
        positive("tuning.delta_v", self.delta_v)?;
        if !(1e-14..=1e-3).contains(&self.rtol) {
            return Err(ParamError::new(
                "tuning.rtol",
                self.rtol,
                "must be in [1e-14, 1e-3]",
            ));
        }
        check_bounds("tuning.a_bounds", self.a_bounds, Some(0.0), false)?;
        check_bounds("tuning.b_bounds", self.b_bounds, Some(0.0), true)?;
        let v0_lo = match self.v0_bounds {
            Some(b) => {
                check_bounds("tuning.v0_bounds", b, Some(0.0), false)?;
                b.0
            }
            None => self.initial.l_dot,
        };
        let t0 = self.initial.l / v0_lo;
        if !(self.t_max.is_finite() && self.t_max > t0) {
            return Err(ParamError::new(
                "tuning.t_max",
                self.t_max,
                format!("must be finite and after the start t0 = L0/V0 = {t0} s"),
            ));
        }
        let o = &self.optimizer;
        if o.start_grid < 2 {
            return Err(ParamError::new(
                "tuning.optimizer.start_grid",
                o.start_grid as f64,
                "must be >= 2",
            ));
        }
        if o.starts < 1 {
            return Err(ParamError::new(
                "tuning.optimizer.starts",
                o.starts as f64,
                "must be >= 1",
            ));
        }
        if o.max_iters < 1 {
            return Err(ParamError::new(
                "tuning.optimizer.max_iters",
                o.max_iters as f64,
                "must be >= 1",
            ));
        }
        positive("tuning.optimizer.penalty", o.penalty)?;
        crate::params::non_negative("tuning.optimizer.start_separation", o.start_separation)?;
        crate::params::non_negative("tuning.optimizer.cost_tolerance", o.cost_tolerance)?;
        Ok(())
    }

    /// Number of variables: 2 (a, b) or 3 (a, b, V0).
    pub fn dimension(&self) -> usize {
        if self.v0_bounds.is_some() {
            3
        } else {
            2
        }
    }

    fn bounds(&self) -> Vec<(f64, f64)> {
        let mut b = vec![self.a_bounds, self.b_bounds];
        if let Some(v) = self.v0_bounds {
            b.push(v);
        }
        b
    }

    /// The law (24) for (a, b), with the F_min clamp (and no F_max clamp: F_max is a constraint here).
    pub fn law(&self, a: f64, b: f64) -> Result<Law24, ParamError> {
        Law24::new(
            a,
            b,
            self.l_end,
            self.model.orbit.omega(),
            self.model.sys,
            Some(self.f_min),
            None,
        )
    }

    /// The program settings for separation rate `v0` (m/s): stop at |L - L_end| <= delta_l and
    /// |V| <= delta_V, from t0 = L0 / V0 to t_max.
    pub fn spec(&self, v0: f64) -> ProgramSpec {
        ProgramSpec {
            stop: StopCondition::LengthAndRate {
                l_end: self.l_end,
                delta_l: self.delta_l,
                delta_v: self.delta_v,
            },
            t0: self.initial.l / v0,
            t_max: self.t_max,
            rtol: self.rtol,
        }
    }

    /// The initial state for separation rate `v0`, m/s.
    pub fn initial_state(&self, v0: f64) -> NominalState {
        NominalState {
            l_dot: v0,
            ..self.initial
        }
    }

    /// Build the program of (a, b, V0) and evaluate the criterion and the margins of every set constraint.
    /// Never fails: a program that cannot be built is an [`Outcome::Failed`] evaluation.
    pub fn evaluate(&self, a: f64, b: f64, v0: f64) -> Evaluation {
        let mut e = Evaluation {
            a,
            b,
            v0,
            criterion: f64::NAN,
            t_end: f64::NAN,
            outcome: Outcome::Failed(String::new()),
            margins: Vec::new(),
        };
        let law = match self.law(a, b) {
            Ok(l) => l,
            Err(err) => {
                e.outcome = Outcome::Failed(err.to_string());
                return e;
            }
        };
        let s0 = self.initial_state(v0);
        let p = match NominalProgram::build(&self.model, &law, &s0, &self.spec(v0)) {
            Ok(p) => p,
            Err(err) => {
                e.outcome = Outcome::Failed(err.to_string());
                return e;
            }
        };
        e.t_end = p.t_end();
        e.margins = self.margins(&p);
        match p.end {
            ProgramEnd::Stopped => {
                e.outcome = Outcome::Stopped;
                e.criterion = self.criterion.eval(&p);
                if !e.criterion.is_finite() {
                    e.outcome = Outcome::Failed(format!(
                        "the criterion `{}` is not finite ({})",
                        self.criterion.name(),
                        e.criterion
                    ));
                }
            }
            ProgramEnd::TimeLimit => {
                let last = p.last();
                e.outcome = Outcome::TimeLimit {
                    l: last.l(),
                    v: last.v(),
                };
            }
        }
        e
    }

    /// The margins of the set constraints along a built program (see the module documentation).
    pub fn margins(&self, p: &NominalProgram<'_>) -> Vec<Margin> {
        let knots = p.knots();
        let l_frac = self.v_min_until_fraction * self.l_end;
        // first knot at or beyond the fraction; the crossing instant is located on the dense output
        let k_cross = knots.iter().position(|k| k.l() >= l_frac);
        let t_cross = k_cross.map(|k| {
            if k == 0 {
                return knots[0].t;
            }
            let (mut lo, mut hi) = (knots[k - 1].t, knots[k].t);
            for _ in 0..60 {
                if hi - lo <= 1e-9 * hi.abs().max(1.0) {
                    break;
                }
                let m = 0.5 * (lo + hi);
                if p.at(m).l() >= l_frac {
                    hi = m;
                } else {
                    lo = m;
                }
            }
            hi
        });
        let all = 0..knots.len();
        let before = 0..k_cross.unwrap_or(knots.len());
        let after = k_cross.unwrap_or(knots.len())..knots.len();
        let mut out = Vec::new();
        let v = |q: &ProgramPoint| q.v();
        let f = |q: &ProgramPoint| q.f_n;
        if let Some(lim) = self.v_min {
            let (mut t, mut val) = extreme(p, &knots, before, v, false, t_cross);
            if let Some(tc) = t_cross {
                let vc = p.at(tc).v();
                if vc < val {
                    (t, val) = (tc, vc);
                }
            }
            out.push(Margin::new(Constraint::VMin, lim, val, t));
        }
        if let Some(lim) = self.v_max {
            let (t, val) = extreme(p, &knots, all.clone(), v, true, None);
            out.push(Margin::new(Constraint::VMax, lim, val, t));
        }
        if let Some(lim) = self.f_max {
            let (t, val) = extreme(p, &knots, all, f, true, None);
            out.push(Margin::new(Constraint::FMax, lim, val, t));
        }
        if self.no_retraction {
            let (t, val) = if after.is_empty() {
                (f64::NAN, f64::INFINITY)
            } else {
                extreme(p, &knots, after, v, false, None)
            };
            out.push(Margin::new(Constraint::NoRetraction, 0.0, val, t));
        }
        out
    }

    /// Scale of a constraint's margin in the penalty: the limit itself (V0 for no retraction).
    fn scale(&self, c: Constraint) -> f64 {
        let s = match c {
            Constraint::VMin => self.v_min,
            Constraint::VMax => self.v_max,
            Constraint::FMax => self.f_max,
            Constraint::NoRetraction => None,
        };
        s.unwrap_or(self.initial.l_dot).max(1e-12)
    }

    /// Sum of the scaled violations max(0, -m_i) / s_i of an evaluation (0 when all constraints hold).
    pub fn violation(&self, e: &Evaluation) -> f64 {
        e.margins
            .iter()
            .map(|m| (-m.margin).max(0.0) / self.scale(m.constraint))
            .sum()
    }

    /// The exact penalty function phi of an evaluation, with criterion scale `j_scale`.
    fn penalised(&self, e: &Evaluation, j_scale: f64) -> f64 {
        let mu = self.optimizer.penalty;
        let viol = self.violation(e);
        match e.outcome {
            Outcome::Stopped => e.criterion / j_scale + mu * viol,
            Outcome::TimeLimit { l, v } => {
                let dist =
                    (l - self.l_end).abs() / self.l_end + v.abs() / self.initial.l_dot.max(1e-12);
                // above any stopped program's cost (criteria are scaled to at most about 1)
                2.0 + mu * (1.0 + viol + dist)
            }
            Outcome::Failed(_) => 2.0 + 100.0 * mu,
        }
    }
}

/// Checks `(lo, hi)`: both finite, lo < hi, and lo above (or at, if `inclusive`) `min`.
fn check_bounds(
    field: &str,
    (lo, hi): (f64, f64),
    min: Option<f64>,
    inclusive: bool,
) -> Result<(), ParamError> {
    crate::params::finite(&format!("{field}.lo"), lo)?;
    crate::params::finite(&format!("{field}.hi"), hi)?;
    if let Some(m) = min {
        let ok = if inclusive { lo >= m } else { lo > m };
        if !ok {
            let rel = if inclusive { ">=" } else { ">" };
            return Err(ParamError::new(
                format!("{field}.lo"),
                lo,
                format!("must be {rel} {m}"),
            ));
        }
    }
    if lo >= hi {
        return Err(ParamError::new(
            field,
            lo,
            format!("the lower bound must be < the upper bound {hi}"),
        ));
    }
    Ok(())
}

/// The extreme (max if `max`, else min) of `g` over the knots in `range`, refined by golden-section search
/// on the dense output between the neighbouring knots (not beyond `t_limit`). (t, value); (NaN, -+inf) for
/// an empty range.
fn extreme(
    p: &NominalProgram<'_>,
    knots: &[ProgramPoint],
    range: std::ops::Range<usize>,
    g: impl Fn(&ProgramPoint) -> f64,
    max: bool,
    t_limit: Option<f64>,
) -> (f64, f64) {
    let sign = if max { 1.0 } else { -1.0 };
    let mut best: Option<(usize, f64)> = None;
    for k in range.clone() {
        let val = sign * g(&knots[k]);
        if best.is_none_or(|(_, b)| val > b) {
            best = Some((k, val));
        }
    }
    let Some((k, val)) = best else {
        return (f64::NAN, -sign * f64::INFINITY);
    };
    let (mut t_best, mut v_best) = (knots[k].t, val);
    let lo = knots[k.saturating_sub(1).max(range.start)].t;
    let mut hi = knots[(k + 1).min(range.end - 1)].t;
    if let Some(tl) = t_limit {
        hi = hi.min(tl);
    }
    // golden-section search for the maximum of sign * g on [lo, hi]
    let h = |t: f64| sign * g(&p.at(t));
    if hi > lo {
        let r = 0.5 * (5f64.sqrt() - 1.0);
        let (mut x0, mut x3) = (lo, hi);
        let mut x1 = x3 - r * (x3 - x0);
        let mut x2 = x0 + r * (x3 - x0);
        let (mut f1, mut f2) = (h(x1), h(x2));
        for _ in 0..40 {
            if f1 > f2 {
                x3 = x2;
                x2 = x1;
                f2 = f1;
                x1 = x3 - r * (x3 - x0);
                f1 = h(x1);
            } else {
                x0 = x1;
                x1 = x2;
                f1 = f2;
                x2 = x0 + r * (x3 - x0);
                f2 = h(x2);
            }
        }
        for (t, v) in [(x1, f1), (x2, f2)] {
            if v > v_best {
                (t_best, v_best) = (t, v);
            }
        }
    }
    (t_best, sign * v_best)
}

/// The worst value of one constraint along a program.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margin {
    /// Which constraint.
    pub constraint: Constraint,
    /// The limit (m/s or N; 0 for no retraction).
    pub limit: f64,
    /// The worst value along the program: the largest V or F_n for an upper limit, the smallest V for a
    /// lower one (m/s or N); +inf for no retraction when L never reaches the fraction.
    pub value: f64,
    /// When the worst value occurs, s after separation (NaN if the constraint had no point to check).
    pub t: f64,
    /// Margin: limit - value for an upper limit, value - limit for a lower one; >= 0 when satisfied.
    pub margin: f64,
}

impl Margin {
    fn new(constraint: Constraint, limit: f64, value: f64, t: f64) -> Self {
        let margin = if constraint.is_upper() {
            limit - value
        } else {
            value - limit
        };
        Self {
            constraint,
            limit,
            value,
            t,
            margin,
        }
    }
}

/// How the program of an evaluation ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// The stop condition was met: the criterion is defined.
    Stopped,
    /// t_max passed first (infeasible); the length (m) and rate (m/s) at t_max.
    TimeLimit {
        /// L at t_max, m.
        l: f64,
        /// V at t_max, m/s.
        v: f64,
    },
    /// The program could not be built (the message says why; infeasible).
    Failed(String),
}

impl Outcome {
    /// `stopped`, `time_limit` or `failed`.
    pub fn name(&self) -> &'static str {
        match self {
            Outcome::Stopped => "stopped",
            Outcome::TimeLimit { .. } => "time_limit",
            Outcome::Failed(_) => "failed",
        }
    }
}

/// The criterion and the constraint margins at one point (a, b, V0).
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// Gain a (dimensionless).
    pub a: f64,
    /// Gain b (dimensionless).
    pub b: f64,
    /// Separation rate V0, m/s.
    pub v0: f64,
    /// The criterion J (in [`Criterion::unit`]; NaN unless the program stopped).
    pub criterion: f64,
    /// End time of the program, s after separation (NaN if it failed).
    pub t_end: f64,
    /// How the program ended.
    pub outcome: Outcome,
    /// One margin per set constraint, in the order of [`Constraint::ALL`].
    pub margins: Vec<Margin>,
}

impl Evaluation {
    /// Stopped and every margin >= 0.
    pub fn feasible(&self) -> bool {
        self.outcome == Outcome::Stopped && self.margins.iter().all(|m| m.margin >= 0.0)
    }

    /// The margin of constraint `c`, if it is set.
    pub fn margin(&self, c: Constraint) -> Option<&Margin> {
        self.margins.iter().find(|m| m.constraint == c)
    }
}

/// The result of [`tune`].
#[derive(Debug, Clone)]
pub struct TuningResult {
    /// The best feasible point evaluated (grid or optimiser iterate).
    pub optimum: Evaluation,
    /// The coarse start grid's evaluations.
    pub start_grid: Vec<Evaluation>,
    /// The Nelder-Mead starts (a, b, V0).
    pub starts: Vec<(f64, f64, f64)>,
    /// The best feasible point of each start's run (None: that run found none), then of the polish.
    pub local_optima: Vec<Option<Evaluation>>,
    /// Programs built in all (grid, optimiser, polish; not counting `extra` points).
    pub evaluations: usize,
}

/// Failure of the tuning.
#[derive(Debug, Clone, thiserror::Error)]
pub enum TuningError {
    /// Invalid input; names the field.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// No evaluated point is feasible.
    #[error("{message}")]
    Infeasible {
        /// The constraint that cannot be met (a [`Constraint::name`], `stop_condition`, `program`, or
        /// `constraints_together` when each can be met alone but not all at once).
        constraint: String,
        /// The smallest violation found (in the constraint's unit; for `constraints_together`, the scaled
        /// sum), > 0.
        shortfall: f64,
        /// Where it was found: (a, b, V0).
        at: (f64, f64, f64),
        /// The full explanation.
        message: String,
    },
    /// The optimiser failed (argmin's error message).
    #[error("optimizer failed: {0}")]
    Optimizer(String),
}
