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
//! optimiser, the CSV output and the contour figure [`contour_figure`]); [`run_tune_command`] is the
//! `tune` command of the command line.

use crate::control::laws::Law24;
use crate::control::program::{
    NominalProgram, ProgramEnd, ProgramPoint, ProgramSpec, StopCondition,
};
use crate::nominal::{NominalModel, NominalState};
use crate::params::ParamError;
use crate::plots::{
    contour_lines, format_number, join_polylines, render, Dash, Figure, LegendPos, PlotError,
    Series,
};
use crate::scenario::{LawSection, NominalScenario, Scenario, ScenarioKind};
use argmin::core::{CostFunction, Executor};
use argmin::solver::neldermead::NelderMead;
use std::cell::RefCell;
use std::fmt;
use std::path::Path;
use std::sync::Arc;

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
    fn unit_key(self) -> &'static str {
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
/// All quantities SI. Build with [`TuningProblem::new`] (defaults) or [`TuningProblem::from_scenario`],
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

    /// The problem of a nominal scenario with law (24): its model, initial state, L_end, F_min_N (the clamp;
    /// required), F_max_N (here a constraint), V_min/V_max, stop tolerances, t_max and rtol; default bounds.
    /// The scenario's stop condition must be `length_and_rate`.
    pub fn from_scenario(sc: &NominalScenario) -> Result<Self, TuningError> {
        let LawSection::Law24 {
            F_min_N, F_max_N, ..
        } = &sc.law_section
        else {
            return Err(
                ParamError::new("law.kind", f64::NAN, "tuning needs law kind = \"law24\"").into(),
            );
        };
        let f_min = F_min_N.ok_or_else(|| {
            ParamError::new(
                "law.F_min_N",
                f64::NAN,
                "is required for tuning (the lower limit F_min of (26), applied as the clamp)",
            )
        })?;
        let StopCondition::LengthAndRate {
            delta_l, delta_v, ..
        } = sc.spec.stop
        else {
            return Err(ParamError::new(
                "stop.kind",
                f64::NAN,
                "tuning needs kind = \"length_and_rate\" (the criterion is the time the stop condition is met)",
            )
            .into());
        };
        let mut p = Self::new(sc.model, sc.l_end, sc.initial.l_dot, f_min);
        p.initial = sc.initial;
        p.f_max = *F_max_N;
        (p.v_min, p.v_max) = sc.rate_limits;
        p.delta_l = delta_l;
        p.delta_v = delta_v;
        p.t_max = sc.spec.t_max;
        p.rtol = sc.spec.rtol;
        p.validate()?;
        Ok(p)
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

/// Cost function for argmin: penalised objective in scaled coordinates u in [0, 1]^n; records every
/// evaluation.
struct Penalised<'p> {
    problem: &'p TuningProblem,
    bounds: Vec<(f64, f64)>,
    j_scale: f64,
    history: RefCell<Vec<Evaluation>>,
}

impl Penalised<'_> {
    fn to_x(&self, u: &[f64]) -> Vec<f64> {
        u.iter()
            .zip(&self.bounds)
            .map(|(u, (lo, hi))| lo + u * (hi - lo))
            .collect()
    }

    fn eval_x(&self, x: &[f64]) -> Evaluation {
        let v0 = x.get(2).copied().unwrap_or(self.problem.initial.l_dot);
        self.problem.evaluate(x[0], x[1], v0)
    }

    fn phi(&self, u: &[f64]) -> f64 {
        let outside: f64 = u
            .iter()
            .map(|u| {
                if u.is_finite() {
                    (u.clamp(0.0, 1.0) - u).abs()
                } else {
                    1e3
                }
            })
            .sum();
        let uc: Vec<f64> = u
            .iter()
            .map(|u| {
                if u.is_finite() {
                    u.clamp(0.0, 1.0)
                } else {
                    0.5
                }
            })
            .collect();
        let e = self.eval_x(&self.to_x(&uc));
        let phi =
            self.problem.penalised(&e, self.j_scale) + self.problem.optimizer.penalty * outside;
        self.history.borrow_mut().push(e);
        phi
    }
}

/// Solve the tuning problem: coarse grid, multistart Nelder-Mead on the exact penalty, polish (see the
/// module documentation). Deterministic.
pub fn tune(problem: &TuningProblem) -> Result<TuningResult, TuningError> {
    tune_with(problem, &[])
}

/// As [`tune`], with `extra` evaluations (e.g. a [`brute_force_grid`]'s, of the same problem) added to the
/// candidate starts, to the candidates for the answer and to the infeasibility report.
pub fn tune_with(
    problem: &TuningProblem,
    extra: &[Evaluation],
) -> Result<TuningResult, TuningError> {
    problem.validate()?;
    let bounds = problem.bounds();
    let n = bounds.len();
    let o = &problem.optimizer;
    // 1. coarse grid (node values in scaled coordinates)
    let g = o.start_grid;
    let nodes: Vec<f64> = (0..g).map(|i| i as f64 / (g - 1) as f64).collect();
    let mut grid_u: Vec<Vec<f64>> = vec![Vec::new()];
    for _ in 0..n {
        grid_u = grid_u
            .into_iter()
            .flat_map(|p| {
                nodes.iter().map(move |&u| {
                    let mut q = p.clone();
                    q.push(u);
                    q
                })
            })
            .collect();
    }
    let mut cf = Penalised {
        problem,
        bounds: bounds.clone(),
        j_scale: 1.0,
        history: RefCell::new(Vec::new()),
    };
    let start_grid: Vec<Evaluation> = grid_u.iter().map(|u| cf.eval_x(&cf.to_x(u))).collect();
    let j_scale = start_grid
        .iter()
        .chain(extra)
        .filter(|e| e.outcome == Outcome::Stopped)
        .map(|e| e.criterion.abs())
        .fold(0.0f64, f64::max);
    cf.j_scale = if j_scale > 0.0 { j_scale } else { 1.0 };
    let to_u = |e: &Evaluation| -> Vec<f64> {
        let mut x = vec![e.a, e.b];
        if n == 3 {
            x.push(e.v0);
        }
        x.iter()
            .zip(&bounds)
            .map(|(x, (lo, hi))| ((x - lo) / (hi - lo)).clamp(0.0, 1.0))
            .collect()
    };
    // 2. starts: the best candidates by penalised cost, feasible ones first, distinct
    let mut cands: Vec<(f64, &Evaluation)> = start_grid
        .iter()
        .chain(extra)
        .map(|e| (problem.penalised(e, cf.j_scale), e))
        .collect();
    cands.sort_by(|x, y| x.0.total_cmp(&y.0));
    let min_sep = o.start_separation / (g - 1) as f64;
    let mut starts_u: Vec<Vec<f64>> = Vec::new();
    for (_, e) in &cands {
        let u = to_u(e);
        let far = starts_u
            .iter()
            .all(|s| s.iter().zip(&u).any(|(p, q)| (p - q).abs() >= min_sep));
        if far {
            starts_u.push(u);
        }
        if starts_u.len() >= o.starts {
            break;
        }
    }
    let cell = 1.0 / (g - 1) as f64;
    let mut local_optima = Vec::new();
    for u0 in &starts_u {
        let before = cf.history.borrow().len();
        run_nelder_mead(&cf, u0, 0.5 * cell, o.max_iters)?;
        local_optima.push(best_feasible(&cf.history.borrow()[before..]).cloned());
    }
    // 3. polish from the best feasible point so far
    let all_best =
        best_feasible(cf.history.borrow().iter().chain(&start_grid).chain(extra)).cloned();
    if let (Some(b), true) = (&all_best, o.polish_iters > 0) {
        let before = cf.history.borrow().len();
        run_nelder_mead(&cf, &to_u(b), 0.05 * cell, o.polish_iters)?;
        local_optima.push(best_feasible(&cf.history.borrow()[before..]).cloned());
    }
    let history = cf.history.into_inner();
    let evaluations = start_grid.len() + history.len();
    let optimum = best_feasible(history.iter().chain(&start_grid).chain(extra)).cloned();
    match optimum {
        Some(optimum) => Ok(TuningResult {
            optimum,
            start_grid: start_grid.clone(),
            starts: starts_u
                .iter()
                .map(|u| {
                    let x = cf_to_x(&bounds, u);
                    (
                        x[0],
                        x[1],
                        x.get(2).copied().unwrap_or(problem.initial.l_dot),
                    )
                })
                .collect(),
            local_optima,
            evaluations,
        }),
        None => Err(infeasibility(
            problem,
            history.iter().chain(&start_grid).chain(extra),
        )),
    }
}

fn cf_to_x(bounds: &[(f64, f64)], u: &[f64]) -> Vec<f64> {
    u.iter()
        .zip(bounds)
        .map(|(u, (lo, hi))| lo + u * (hi - lo))
        .collect()
}

/// One Nelder-Mead run from `u0` with a simplex of size `h` (scaled units), pointed into the box.
fn run_nelder_mead(cf: &Penalised<'_>, u0: &[f64], h: f64, iters: u64) -> Result<(), TuningError> {
    let mut simplex = vec![u0.to_vec()];
    for k in 0..u0.len() {
        let mut v = u0.to_vec();
        v[k] += if u0[k] + h <= 1.0 { h } else { -h };
        simplex.push(v);
    }
    let tol = cf.problem.optimizer.cost_tolerance;
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(tol)
        .map_err(|e| TuningError::Optimizer(e.to_string()))?;
    let res = Executor::new(cf, solver)
        .configure(|s| s.max_iters(iters))
        .timer(false)
        .run()
        .map_err(|e| TuningError::Optimizer(e.to_string()))?;
    drop(res);
    Ok(())
}

impl CostFunction for &Penalised<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, u: &Self::Param) -> Result<f64, argmin::core::Error> {
        Ok(self.phi(u))
    }
}

/// The feasible evaluation with the smallest criterion (first of equals).
fn best_feasible<'e>(evals: impl IntoIterator<Item = &'e Evaluation>) -> Option<&'e Evaluation> {
    let mut best: Option<&Evaluation> = None;
    for e in evals {
        if e.feasible() && best.is_none_or(|b| e.criterion < b.criterion) {
            best = Some(e);
        }
    }
    best
}

fn fmt_point(e: &Evaluation, with_v0: bool) -> String {
    if with_v0 {
        format!("a = {:.4}, b = {:.4}, V0 = {:.4} m/s", e.a, e.b, e.v0)
    } else {
        format!("a = {:.4}, b = {:.4}", e.a, e.b)
    }
}

/// The error for a problem with no feasible evaluated point: which constraint cannot be met, by how much.
fn infeasibility<'e>(
    problem: &TuningProblem,
    evals: impl Iterator<Item = &'e Evaluation> + Clone,
) -> TuningError {
    let with_v0 = problem.v0_bounds.is_some();
    let mut region = format!(
        "a in [{}, {}], b in [{}, {}]",
        problem.a_bounds.0, problem.a_bounds.1, problem.b_bounds.0, problem.b_bounds.1
    );
    if let Some((lo, hi)) = problem.v0_bounds {
        region.push_str(&format!(", V0 in [{lo}, {hi}] m/s"));
    } else {
        region.push_str(&format!(" (V0 = {} m/s)", problem.initial.l_dot));
    }
    let n_eval = evals.clone().count();
    let stopped: Vec<&Evaluation> = evals
        .clone()
        .filter(|e| e.outcome == Outcome::Stopped)
        .collect();
    if stopped.is_empty() {
        let closest = evals
            .clone()
            .filter_map(|e| match e.outcome {
                Outcome::TimeLimit { l, v } => Some(((l - problem.l_end).abs(), v, e)),
                _ => None,
            })
            .min_by(|x, y| x.0.total_cmp(&y.0));
        return match closest {
            Some((dl, v, e)) => TuningError::Infeasible {
                constraint: "stop_condition".into(),
                shortfall: dl,
                at: (e.a, e.b, e.v0),
                message: format!(
                    "the stop condition (|L - L_end| <= {} m and |V| <= {} m/s) is not met before t_max = {} s \
                     anywhere over {} ({} programs): the closest end state is |L - L_end| = {:.1} m, V = {:.4} m/s \
                     at {}",
                    problem.delta_l,
                    problem.delta_v,
                    problem.t_max,
                    region,
                    n_eval,
                    dl,
                    v,
                    fmt_point(e, with_v0)
                ),
            },
            None => {
                let why = evals
                    .clone()
                    .find_map(|e| match &e.outcome {
                        Outcome::Failed(m) => Some((m.clone(), e)),
                        _ => None,
                    });
                let (msg, at) = why.map_or_else(
                    || ("no point was evaluated".to_string(), (f64::NAN, f64::NAN, f64::NAN)),
                    |(m, e)| (format!("{m} (at {})", fmt_point(e, with_v0)), (e.a, e.b, e.v0)),
                );
                TuningError::Infeasible {
                    constraint: "program".into(),
                    shortfall: f64::INFINITY,
                    at,
                    message: format!("no program over {region} could be built: {msg}"),
                }
            }
        };
    }
    // constraints that no evaluated point meets, worst (scaled) shortfall first
    let mut unmet: Vec<(f64, Constraint, &Margin, &Evaluation)> = Vec::new();
    for c in Constraint::ALL {
        let best = stopped
            .iter()
            .filter_map(|e| e.margin(c).map(|m| (m, *e)))
            .filter(|(m, _)| !m.margin.is_nan())
            .max_by(|x, y| x.0.margin.total_cmp(&y.0.margin));
        if let Some((m, e)) = best {
            if m.margin < 0.0 {
                unmet.push((-m.margin / problem.scale(c), c, m, e));
            }
        }
    }
    unmet.sort_by(|x, y| y.0.total_cmp(&x.0));
    if let Some((_, c, m, e)) = unmet.first() {
        let (best_word, lim_word) = if c.is_upper() {
            ("smallest peak", "above")
        } else {
            ("largest minimum", "below")
        };
        let mut message = format!(
            "{} = {} {} cannot be met: the {} {} over {} (among the {} of {} programs evaluated that meet the \
             stop condition) is {:.4} {} at {} (t = {:.1} s), {:.4} {} {} the limit",
            c.name(),
            m.limit,
            c.unit(),
            best_word,
            c.quantity(),
            region,
            stopped.len(),
            n_eval,
            m.value,
            c.unit(),
            fmt_point(e, with_v0),
            m.t,
            -m.margin,
            c.unit(),
            lim_word,
        );
        if *c == Constraint::VMin {
            message.push_str(&format!(
                " (V_min is enforced until L first reaches {} L_end)",
                problem.v_min_until_fraction
            ));
        }
        for (_, c2, m2, e2) in unmet.iter().skip(1) {
            message.push_str(&format!(
                "; {} = {} {} cannot be met either (best {:.4} {} at {})",
                c2.name(),
                m2.limit,
                c2.unit(),
                m2.value,
                c2.unit(),
                fmt_point(e2, with_v0)
            ));
        }
        return TuningError::Infeasible {
            constraint: c.name().to_string(),
            shortfall: -m.margin,
            at: (e.a, e.b, e.v0),
            message,
        };
    }
    // every constraint can be met alone, not all together
    let (v, e) = stopped
        .iter()
        .map(|e| (problem.violation(e), *e))
        .min_by(|x, y| x.0.total_cmp(&y.0))
        .expect("stopped is not empty");
    let detail: Vec<String> = e
        .margins
        .iter()
        .filter(|m| m.margin < 0.0)
        .map(|m| {
            format!(
                "{} = {} {} violated by {:.4} {} at t = {:.1} s",
                m.constraint,
                m.limit,
                m.constraint.unit(),
                -m.margin,
                m.constraint.unit(),
                m.t
            )
        })
        .collect();
    let first = e
        .margins
        .iter()
        .find(|m| m.margin < 0.0)
        .map_or("constraints_together", |m| m.constraint.name());
    TuningError::Infeasible {
        constraint: "constraints_together".into(),
        shortfall: v,
        at: (e.a, e.b, e.v0),
        message: format!(
            "the constraints cannot be met together over {} (each can be met alone by a program that meets \
             the stop condition before t_max = {} s; {} programs): the least violation among the {} that stop \
             is at {}: {} (first: {first})",
            region,
            problem.t_max,
            n_eval,
            stopped.len(),
            fmt_point(e, with_v0),
            detail.join(", ")
        ),
    }
}

/// The criterion and the margins on a regular grid over the (a, b) bounds.
#[derive(Debug, Clone)]
pub struct GridResult {
    /// Grid values of a (na, increasing).
    pub a: Vec<f64>,
    /// Grid values of b (nb, increasing).
    pub b: Vec<f64>,
    /// The separation rate of every program, m/s.
    pub v0: f64,
    /// Evaluations, row by row in b: `evals[j * na + i]` is at `(a[i], b[j])`.
    pub evals: Vec<Evaluation>,
    /// Name of the criterion.
    pub criterion_name: String,
    /// Unit of the criterion.
    pub criterion_unit: String,
    /// The constraints that were set, in the order of [`Constraint::ALL`].
    pub constraints: Vec<Constraint>,
    /// The limits used, for labels: (constraint, limit).
    pub limits: Vec<(Constraint, f64)>,
}

impl GridResult {
    /// The evaluation at `(a[i], b[j])`.
    pub fn at(&self, i: usize, j: usize) -> &Evaluation {
        &self.evals[j * self.a.len() + i]
    }

    /// The feasible grid point with the smallest criterion.
    pub fn best(&self) -> Option<&Evaluation> {
        best_feasible(&self.evals)
    }

    /// Grid spacing (delta a, delta b).
    pub fn cell(&self) -> (f64, f64) {
        let d = |v: &[f64]| (v[v.len() - 1] - v[0]) / (v.len() - 1) as f64;
        (d(&self.a), d(&self.b))
    }

    /// The field `f(evaluation)` as `z[j][i]` (rows in b), the layout of [`contour_lines`].
    pub fn field(&self, f: impl Fn(&Evaluation) -> f64) -> Vec<Vec<f64>> {
        (0..self.b.len())
            .map(|j| (0..self.a.len()).map(|i| f(self.at(i, j))).collect())
            .collect()
    }

    /// The criterion field (NaN where the program did not stop).
    pub fn criterion_field(&self) -> Vec<Vec<f64>> {
        self.field(|e| e.criterion)
    }

    /// The margin field of constraint `c` (NaN where the program failed), or None if `c` is not set.
    pub fn margin_field(&self, c: Constraint) -> Option<Vec<Vec<f64>>> {
        if !self.constraints.contains(&c) {
            return None;
        }
        Some(self.field(|e| {
            e.margin(c).map_or(f64::NAN, |m| {
                if m.margin.is_finite() {
                    m.margin
                } else {
                    m.margin.signum()
                }
            })
        }))
    }
}

/// Evaluate the criterion and the margins on an `na` x `nb` grid spanning `problem.a_bounds` x
/// `problem.b_bounds`, at the separation rate `problem.initial.l_dot` (serially). `na`, `nb` >= 2.
pub fn brute_force_grid(
    problem: &TuningProblem,
    na: usize,
    nb: usize,
) -> Result<GridResult, TuningError> {
    problem.validate()?;
    for (name, n) in [("grid.na", na), ("grid.nb", nb)] {
        if !(2..=10_000).contains(&n) {
            return Err(ParamError::new(name, n as f64, "must be in [2, 10000]").into());
        }
    }
    let lin = |(lo, hi): (f64, f64), n: usize| -> Vec<f64> {
        (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .collect()
    };
    let a = lin(problem.a_bounds, na);
    let b = lin(problem.b_bounds, nb);
    let v0 = problem.initial.l_dot;
    let mut evals = Vec::with_capacity(na * nb);
    for &bj in &b {
        for &ai in &a {
            evals.push(problem.evaluate(ai, bj, v0));
        }
    }
    let mut limits = Vec::new();
    if let Some(v) = problem.v_min {
        limits.push((Constraint::VMin, v));
    }
    if let Some(v) = problem.v_max {
        limits.push((Constraint::VMax, v));
    }
    if let Some(f) = problem.f_max {
        limits.push((Constraint::FMax, f));
    }
    if problem.no_retraction {
        limits.push((Constraint::NoRetraction, 0.0));
    }
    Ok(GridResult {
        a,
        b,
        v0,
        evals,
        criterion_name: problem.criterion.name().to_string(),
        criterion_unit: problem.criterion.unit().to_string(),
        constraints: limits.iter().map(|(c, _)| *c).collect(),
        limits,
    })
}

/// "Nice" contour levels: about `n` round values strictly inside (lo, hi).
fn nice_levels(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Vec::new();
    }
    let raw = (hi - lo) / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut v = (lo / step).floor() * step + step;
    let mut out = Vec::new();
    while v < hi && out.len() < 100 {
        if v > lo {
            out.push(v);
        }
        v += step;
    }
    out
}

/// Colour ramp for iso-lines: viridis from dark purple (small) to yellow-green (large), without its
/// palest end (hard to see on white).
fn ramp(s: f64) -> (u8, u8, u8) {
    let stops = [
        (0.0, (68.0, 1.0, 84.0)),
        (0.25, (59.0, 82.0, 139.0)),
        (0.5, (33.0, 145.0, 140.0)),
        (0.75, (94.0, 201.0, 98.0)),
        (1.0, (170.0, 205.0, 30.0)),
    ];
    let s = s.clamp(0.0, 1.0);
    for w in stops.windows(2) {
        let ((s0, c0), (s1, c1)) = (w[0], w[1]);
        if s <= s1 {
            let f = (s - s0) / (s1 - s0);
            let mix = |a: f64, b: f64| (a + f * (b - a)).round() as u8;
            return (mix(c0.0, c1.0), mix(c0.1, c1.1), mix(c0.2, c1.2));
        }
    }
    (170, 205, 30)
}

/// Contour figure of a grid: iso-lines of the criterion (marching squares, [`contour_lines`]; drawn wherever
/// the program stopped, feasible or not), the boundary of each constraint (zero iso-line of its margin),
/// the boundary of the feasible region (zero iso-line of the smallest scaled margin, the programs that did
/// not stop counting as infeasible; a wide grey band under the constraint lines, so that it shows which
/// constraint bounds the region where), the feasible grid points (plus signs), the grid's box, and
/// `optimum` = (a, b) as a marker. Axes "a (dimensionless)" and "b (dimensionless)"; the horizontal axis is
/// extended past the grid to make room for the legend. Written as PNG at `path`.
pub fn contour_figure(
    grid: &GridResult,
    optimum: (f64, f64),
    path: &Path,
) -> Result<(), PlotError> {
    let (a_lo, a_hi) = (grid.a[0], grid.a[grid.a.len() - 1]);
    let (b_lo, b_hi) = (grid.b[0], grid.b[grid.b.len() - 1]);
    let z = grid.criterion_field();
    let finite: Vec<f64> = z
        .iter()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    let mut fig = Figure::new(
        format!(
            "Law (24): {} ({}) over (a, b), V0 = {} m/s",
            grid.criterion_name,
            grid.criterion_unit,
            format_number(grid.v0, 4)
        ),
        "a (dimensionless)",
        "b (dimensionless)",
    )
    .size(1300, 900)
    .x_range(a_lo, a_hi + 0.36 * (a_hi - a_lo))
    .y_range(b_lo, b_hi)
    .legend(LegendPos::UpperRight);
    // iso-lines of the criterion
    if let (Some(lo), Some(hi)) = (
        finite.iter().copied().reduce(f64::min),
        finite.iter().copied().reduce(f64::max),
    ) {
        let levels = nice_levels(lo, hi, 10);
        let nl = levels.len().max(2) - 1;
        for (k, (level, lines)) in contour_lines(&grid.a, &grid.b, &z, &levels)
            .into_iter()
            .enumerate()
        {
            if lines.is_empty() {
                continue;
            }
            let (r, g, b) = ramp(k as f64 / nl as f64);
            let label = format!(
                "{} = {} {}",
                if grid.criterion_unit == "s" { "T" } else { "J" },
                format_number(level, 5),
                grid.criterion_unit
            );
            fig = fig.series(
                Series::new(label, join_polylines(&lines))
                    .color(r, g, b)
                    .width(2),
            );
        }
    }
    // boundary of the feasible region: zero iso-line of the smallest scaled margin (-1 where the program
    // did not stop)
    let scale: Vec<(Constraint, f64)> = grid
        .limits
        .iter()
        .map(|(c, v)| (*c, if *v > 0.0 { *v } else { grid.v0 }))
        .collect();
    let feas = grid.field(|e| match e.outcome {
        Outcome::Stopped => e
            .margins
            .iter()
            .map(|m| {
                let s = scale
                    .iter()
                    .find(|(c, _)| *c == m.constraint)
                    .map_or(1.0, |(_, s)| *s);
                (m.margin / s).clamp(-1.0, 1.0)
            })
            .fold(1.0, f64::min),
        _ => -1.0,
    });
    let lines: Vec<Vec<(f64, f64)>> = contour_lines(&grid.a, &grid.b, &feas, &[0.0])
        .into_iter()
        .flat_map(|(_, l)| l)
        .collect();
    if !lines.is_empty() {
        fig = fig.series(
            Series::new("feasible region boundary", join_polylines(&lines))
                .color(175, 175, 175)
                .width(9),
        );
    }
    // the grid's box (no legend entry) and the feasible grid points (small black plus signs)
    fig = fig.series(
        Series::new(
            "",
            [
                (a_lo, b_lo),
                (a_hi, b_lo),
                (a_hi, b_hi),
                (a_lo, b_hi),
                (a_lo, b_lo),
            ],
        )
        .color(120, 120, 120)
        .width(1),
    );
    let (da, db) = grid.cell();
    let (ha, hb) = (0.16 * da, 0.16 * db);
    let mut plus = Vec::new();
    for e in grid.evals.iter().filter(|e| e.feasible()) {
        if !plus.is_empty() {
            plus.push((f64::NAN, f64::NAN));
        }
        plus.extend([(e.a - ha, e.b), (e.a + ha, e.b)]);
        plus.push((f64::NAN, f64::NAN));
        plus.extend([(e.a, e.b - hb), (e.a, e.b + hb)]);
    }
    if !plus.is_empty() {
        fig = fig.series(
            Series::new("feasible grid point", plus)
                .color(0, 0, 0)
                .width(1),
        );
    }
    // constraint boundaries
    let styles = [
        (Constraint::VMin, (214, 39, 40), Dash::Dashed),
        (Constraint::VMax, (255, 127, 14), Dash::Dashed),
        (Constraint::FMax, (140, 86, 75), Dash::DashDot),
        (Constraint::NoRetraction, (227, 119, 194), Dash::Dotted),
    ];
    for (c, (r, g, b), dash) in styles {
        let Some(field) = grid.margin_field(c) else {
            continue;
        };
        let lines = contour_lines(&grid.a, &grid.b, &field, &[0.0])
            .into_iter()
            .flat_map(|(_, l)| l)
            .collect::<Vec<_>>();
        if lines.is_empty() {
            continue;
        }
        let limit = grid
            .limits
            .iter()
            .find(|(k, _)| *k == c)
            .map_or(0.0, |(_, v)| *v);
        let label = match c {
            Constraint::VMin => format!("V = V_min = {} m/s", format_number(limit, 4)),
            Constraint::VMax => format!("V = V_max = {} m/s", format_number(limit, 4)),
            Constraint::FMax => format!("F_n = F_max = {} N", format_number(limit, 4)),
            Constraint::NoRetraction => "V = 0 (retraction onset)".to_string(),
        };
        fig = fig.series(
            Series::new(label, join_polylines(&lines))
                .color(r, g, b)
                .dash(dash)
                .width(3),
        );
    }
    fig = fig.marker(
        optimum.0,
        optimum.1,
        format!(
            "optimum a = {}, b = {}",
            format_number(optimum.0, 4),
            format_number(optimum.1, 4)
        ),
    );
    render(&fig, path)
}

/// Options of the `tune` command.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneOptions {
    /// Points per axis of the brute-force grid written to `tune.csv` and drawn (>= 2; default 25).
    pub grid: usize,
    /// Include the separation rate V0 as a third variable (`--with-v0`).
    pub with_v0: bool,
    /// Bounds of V0, m/s, with `with_v0` (default [V0 / 2, 2 V0] of the scenario's V0, the upper bound
    /// capped at V_max when it is set).
    pub v0_bounds: Option<(f64, f64)>,
}

impl Default for TuneOptions {
    fn default() -> Self {
        Self {
            grid: 25,
            with_v0: false,
            v0_bounds: None,
        }
    }
}

fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{:.12e}", v + 0.0)
    } else {
        "nan".into()
    }
}

fn json_num(v: f64) -> serde_json::Value {
    if v.is_finite() {
        serde_json::json!(v)
    } else {
        serde_json::Value::Null
    }
}

fn json_eval(e: &Evaluation) -> serde_json::Value {
    let margins: serde_json::Map<String, serde_json::Value> = e
        .margins
        .iter()
        .map(|m| {
            (
                m.constraint.name().to_string(),
                serde_json::json!({
                    "unit": m.constraint.unit(),
                    "limit": m.limit,
                    "worst_value": json_num(m.value),
                    "t_s": json_num(m.t),
                    "margin": json_num(m.margin),
                }),
            )
        })
        .collect();
    serde_json::json!({
        "a": e.a,
        "b": e.b,
        "V0_m_per_s": e.v0,
        "criterion": json_num(e.criterion),
        "end_time_s": json_num(e.t_end),
        "end": e.outcome.name(),
        "feasible": e.feasible(),
        "margins": margins,
    })
}

/// The grid as CSV text: a, b, the criterion, how the program ended, feasibility, and each margin with the
/// time of its worst value (units in the header; margins >= 0 when satisfied; `nan` where not defined).
pub fn grid_csv(grid: &GridResult) -> String {
    let mut s = format!(
        "# law (24) tuning grid at V0 = {} m/s; criterion: {}; margin = limit - worst value for upper limits, \
         worst value - limit for lower ones (>= 0: satisfied)\n",
        grid.v0, grid.criterion_name
    );
    s.push_str(&format!(
        "a,b,criterion_{},end,feasible",
        grid.criterion_unit
    ));
    for c in &grid.constraints {
        s.push_str(&format!(
            ",margin_{}_{},t_worst_{}_s",
            c.name(),
            c.unit_key(),
            c.name()
        ));
    }
    s.push('\n');
    for e in &grid.evals {
        s.push_str(&format!(
            "{},{},{},{},{}",
            num(e.a),
            num(e.b),
            num(e.criterion),
            e.outcome.name(),
            e.feasible()
        ));
        for c in &grid.constraints {
            let (m, t) = e
                .margin(*c)
                .map_or((f64::NAN, f64::NAN), |m| (m.margin, m.t));
            s.push_str(&format!(",{},{}", num(m), num(t)));
        }
        s.push('\n');
    }
    s
}

/// The `tune` command: read a nominal law-(24) scenario, choose (a, b) (and V0 with `with_v0`) under its
/// limits, and write into `out_dir`: `tune.csv` (the brute-force grid, [`grid_csv`]), `tune.json` (the
/// optimum with its margins, the grid's best point, the scenario's own (a, b) evaluated, settings),
/// `tune_contour.png` ([`contour_figure`] of the grid; with `with_v0` the grid is taken at the optimal V0)
/// and `tune_contour_zoom.png` (a second grid of the same size over +-3 cells about the optimum: the
/// feasible set is often a thin band). The text files are written atomically (the PNGs too, by
/// [`crate::plots::render`]). Returns a human-readable summary.
///
/// The (a, b) grid's evaluations (and the scenario's own point) are added to the optimiser's candidate
/// starts ([`tune_with`]).
///
/// The scenario's `F_min_N` is the clamp (required), `F_max_N` a constraint, `V_min_m_per_s`,
/// `V_max_m_per_s` the limits of (25); its stop tolerances, t_max and rtol are used as they are.
pub fn run_tune_command(
    scenario: &Path,
    out_dir: &Path,
    opts: TuneOptions,
) -> Result<String, Box<dyn std::error::Error>> {
    let sc = Scenario::load(scenario)?;
    if sc.file.kind != ScenarioKind::Nominal {
        return Err(Box::new(ParamError::new(
            "kind",
            f64::NAN,
            "tuning needs a scenario with kind = \"nominal\"",
        )));
    }
    let ns = sc.nominal()?;
    let mut problem = TuningProblem::from_scenario(&ns)?;
    let (a_sc, b_sc) = match ns.law_section {
        LawSection::Law24 { a, b, .. } => (a, b),
        LawSection::Relay27 { .. } => (f64::NAN, f64::NAN),
    };
    let v0_sc = problem.initial.l_dot;
    if opts.with_v0 {
        let hi = problem.v_max.map_or(2.0 * v0_sc, |v| v.min(2.0 * v0_sc));
        problem.v0_bounds = Some(opts.v0_bounds.unwrap_or((0.5 * v0_sc, hi)));
    }
    problem.validate()?;
    let scenario_point = problem.evaluate(a_sc, b_sc, v0_sc);
    let (result, grid) = if opts.with_v0 {
        // The feasible set can be a thin band in (a, b) that a coarse 3-D start grid misses: start also
        // from the (a, b) grid at the scenario's V0, then alternate with (a, b) grids at the optimal V0
        // while they find better points (at most 3 rounds).
        let grid_at = |v0: f64| {
            let mut q = problem.clone();
            q.v0_bounds = None;
            q.initial.l_dot = v0;
            brute_force_grid(&q, opts.grid, opts.grid)
        };
        let mut extra = grid_at(v0_sc)?.evals;
        extra.push(scenario_point.clone());
        let mut r = tune_with(&problem, &extra)?;
        let mut g = grid_at(r.optimum.v0)?;
        for _ in 0..3 {
            match g.best() {
                Some(b) if b.criterion < r.optimum.criterion => {
                    extra.extend(g.evals.iter().cloned());
                    r = tune_with(&problem, &extra)?;
                    g = grid_at(r.optimum.v0)?;
                }
                _ => break,
            }
        }
        (r, g)
    } else {
        let g = brute_force_grid(&problem, opts.grid, opts.grid)?;
        let mut extra = g.evals.clone();
        extra.push(scenario_point.clone());
        (tune_with(&problem, &extra)?, g)
    };
    let opt = &result.optimum;
    std::fs::create_dir_all(out_dir)?;
    crate::output::write_atomic(&out_dir.join("tune.csv"), grid_csv(&grid).as_bytes())?;
    // the feasible set is often a thin band: a second grid of the same size, +-3 cells about the optimum
    let (da, db) = grid.cell();
    let mut zoom = problem.clone();
    zoom.v0_bounds = None;
    zoom.initial.l_dot = grid.v0;
    let clip = |c: f64, d: f64, (lo, hi): (f64, f64)| {
        let (l, h) = ((c - 3.0 * d).max(lo), (c + 3.0 * d).min(hi));
        if h > l {
            (l, h)
        } else {
            (lo, hi)
        }
    };
    zoom.a_bounds = clip(opt.a, da, problem.a_bounds);
    zoom.b_bounds = clip(opt.b, db, problem.b_bounds);
    let zoom_grid = brute_force_grid(&zoom, opts.grid, opts.grid)?;
    let json = serde_json::json!({
        "scenario": sc.path,
        "criterion": { "name": problem.criterion.name(), "unit": problem.criterion.unit() },
        "variables": if opts.with_v0 { "a, b, V0" } else { "a, b" },
        "bounds": {
            "a": [problem.a_bounds.0, problem.a_bounds.1],
            "b": [problem.b_bounds.0, problem.b_bounds.1],
            "V0_m_per_s": problem.v0_bounds.map(|(l, h)| vec![l, h]),
        },
        "limits": {
            "F_min_N_clamp": problem.f_min,
            "F_max_N": problem.f_max,
            "V_min_m_per_s": problem.v_min,
            "V_min_until_fraction_of_L_end": problem.v_min_until_fraction,
            "V_max_m_per_s": problem.v_max,
            "no_retraction": problem.no_retraction,
        },
        "stop": { "L_end_m": problem.l_end, "delta_l_m": problem.delta_l, "delta_V_m_per_s": problem.delta_v,
                  "t_max_s": problem.t_max, "rtol": problem.rtol },
        "optimum": json_eval(opt),
        "grid": {
            "na": grid.a.len(), "nb": grid.b.len(), "V0_m_per_s": grid.v0,
            "best": grid.best().map(json_eval),
            "feasible_points": grid.evals.iter().filter(|e| e.feasible()).count(),
        },
        "zoom_grid": {
            "na": zoom_grid.a.len(), "nb": zoom_grid.b.len(),
            "a": [zoom.a_bounds.0, zoom.a_bounds.1], "b": [zoom.b_bounds.0, zoom.b_bounds.1],
            "best": zoom_grid.best().map(json_eval),
        },
        "scenario_point": json_eval(&scenario_point),
        "evaluations": result.evaluations,
    });
    let text = serde_json::to_string_pretty(&json)? + "\n";
    crate::output::write_atomic(&out_dir.join("tune.json"), text.as_bytes())?;
    let png = out_dir.join("tune_contour.png");
    contour_figure(&grid, (opt.a, opt.b), &png)?;
    let png_zoom = out_dir.join("tune_contour_zoom.png");
    contour_figure(&zoom_grid, (opt.a, opt.b), &png_zoom)?;
    let mut s = format!(
        "tune {}: {} minimised over a in [{}, {}], b in [{}, {}]{}\n",
        sc.path,
        problem.criterion.name(),
        problem.a_bounds.0,
        problem.a_bounds.1,
        problem.b_bounds.0,
        problem.b_bounds.1,
        problem
            .v0_bounds
            .map_or(String::new(), |(l, h)| format!(", V0 in [{l}, {h}] m/s"))
    );
    s.push_str(&format!(
        "  optimum: {}: {} = {:.2} {} ({:.3} orbits)\n",
        fmt_point(opt, opts.with_v0),
        problem.criterion.name(),
        opt.criterion,
        problem.criterion.unit(),
        opt.t_end / problem.model.orbit.period()
    ));
    for m in &opt.margins {
        s.push_str(&format!(
            "    {:<13} limit {:>8.4} {:<3}  worst {:>9.4} at t = {:>8.1} s  margin {:>9.4}\n",
            m.constraint.name(),
            m.limit,
            m.constraint.unit(),
            m.value,
            m.t,
            m.margin
        ));
    }
    match grid.best() {
        Some(b) => s.push_str(&format!(
            "  grid {}x{} best: {}: {:.2} {}\n",
            grid.a.len(),
            grid.b.len(),
            fmt_point(b, false),
            b.criterion,
            problem.criterion.unit()
        )),
        None => s.push_str("  grid: no feasible point\n"),
    }
    if let Some(z) = zoom_grid.best() {
        s.push_str(&format!(
            "  zoom grid {}x{} over a in [{:.4}, {:.4}], b in [{:.4}, {:.4}] best: {}: {:.2} {}{}\n",
            zoom_grid.a.len(),
            zoom_grid.b.len(),
            zoom.a_bounds.0,
            zoom.a_bounds.1,
            zoom.b_bounds.0,
            zoom.b_bounds.1,
            fmt_point(z, false),
            z.criterion,
            problem.criterion.unit(),
            if z.criterion < opt.criterion {
                " (better than the optimiser's answer: try a finer start grid)"
            } else {
                ""
            }
        ));
    }
    s.push_str(&format!(
        "  scenario's a = {}, b = {}: {} ({})\n",
        a_sc,
        b_sc,
        if scenario_point.feasible() {
            format!(
                "{:.2} {}",
                scenario_point.criterion,
                problem.criterion.unit()
            )
        } else {
            "infeasible".to_string()
        },
        scenario_point.outcome.name()
    ));
    s.push_str(&format!(
        "  {} programs; wrote {}, {}, {}, {}\n",
        result.evaluations + grid.evals.len() + zoom_grid.evals.len() + 1,
        out_dir.join("tune.csv").display(),
        out_dir.join("tune.json").display(),
        png.display(),
        png_zoom.display()
    ));
    Ok(s)
}
