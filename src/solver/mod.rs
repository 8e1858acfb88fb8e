//! The one place that calls diffsol: integration of an ODE y' = f(t, y) with events and dense output.
//!
//! diffsol's API changes between minor versions (the crate is pinned exactly in `Cargo.toml`); everything
//! else in this crate talks to this small module only.
//!
//! Error control: diffsol accepts a step when the weighted RMS norm of the local error estimate, with
//! weights `atol_i + rtol |y_i|`, is at most one. [`Tolerances`] carries those two numbers; each model
//! documents the absolute tolerances it chooses for its components.
//!
//! Events: root functions g(t, y) are watched for sign changes; diffsol locates a root by bisection of its
//! dense output to about 100 machine epsilons of t (so about 1e-12 s at t ~ 1e4 s) and the solver is moved
//! back to that instant before the root is reported.

use diffsol::{
    FaerSparseLU, FaerSparseMat, NalgebraLU, NalgebraMat, OdeBuilder, OdeSolverMethod,
    OdeSolverStopReason, Vector,
};
use thiserror::Error;

mod known_pattern;

/// Failure of an integration, with the time and the state where it happened.
#[derive(Debug, Clone, Error)]
pub enum SolverError {
    /// diffsol reported an error (step size underflow, too many steps, non-convergence, ...).
    #[error("integration failed at t = {t:.9e} s ({reason}); {}", state_summary(y))]
    Failed {
        /// Time reached, s.
        t: f64,
        /// State at that time (model units, see the model's state layout).
        y: Vec<f64>,
        /// diffsol's message.
        reason: String,
    },
    /// The right-hand side produced a non-finite value.
    #[error("non-finite state at t = {t:.9e} s; {}", state_summary(y))]
    NonFinite {
        /// Time, s.
        t: f64,
        /// State.
        y: Vec<f64>,
    },
    /// Invalid integration settings.
    #[error("invalid solver setting `{field}` = {value}: {allowed}")]
    Setting {
        /// Name of the setting.
        field: &'static str,
        /// Its value.
        value: f64,
        /// Allowed range.
        allowed: &'static str,
    },
}

/// A short description of a state vector for messages (never the whole vector): its length, the first
/// non-finite component or the largest one.
pub fn state_summary(y: &[f64]) -> String {
    if let Some(i) = y.iter().position(|v| !v.is_finite()) {
        return format!("state of {} components, component {i} is {}", y.len(), y[i]);
    }
    match y
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
    {
        Some((i, v)) => format!(
            "state of {} components, the largest |y[{i}]| = {}",
            y.len(),
            crate::params::format_value(v.abs())
        ),
        None => "empty state".to_string(),
    }
}

/// Relative and absolute error tolerances (see the module documentation for the norm).
#[derive(Debug, Clone, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance (dimensionless), in (0, 1).
    pub rtol: f64,
    /// Absolute tolerance per component, in the component's unit; one value is broadcast to all.
    pub atol: Vec<f64>,
}

impl Tolerances {
    /// Tolerances with one absolute tolerance for every component.
    pub fn new(rtol: f64, atol: f64) -> Self {
        Self {
            rtol,
            atol: vec![atol],
        }
    }

    fn validate(&self, n: usize) -> Result<Vec<f64>, SolverError> {
        if !(self.rtol.is_finite() && self.rtol > 0.0 && self.rtol < 1.0) {
            return Err(SolverError::Setting {
                field: "rtol",
                value: self.rtol,
                allowed: "must be in (0, 1)",
            });
        }
        let atol = match self.atol.len() {
            1 => vec![self.atol[0]; n],
            k if k == n => self.atol.clone(),
            k => {
                return Err(SolverError::Setting {
                    field: "atol",
                    value: k as f64,
                    allowed: "needs one value or one per state component",
                })
            }
        };
        if let Some(&bad) = atol.iter().find(|a| !(a.is_finite() && **a > 0.0)) {
            return Err(SolverError::Setting {
                field: "atol",
                value: bad,
                allowed: "must be finite and > 0",
            });
        }
        Ok(atol)
    }
}

/// What the observer wants after a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    /// Go on integrating.
    Continue,
    /// Stop here (the outcome reports [`StopReason::Observer`]).
    Stop,
}

/// Why an integration ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StopReason {
    /// The final time was reached.
    EndTime,
    /// Root function `index` changed sign at the reported time.
    Root {
        /// Index of the root function.
        index: usize,
    },
    /// The observer asked to stop.
    Observer,
}

/// One accepted step, as seen by an observer: the step covers `[t_prev, t]`, and `interpolate` gives the
/// solver's dense output anywhere inside it.
pub struct StepView<'s> {
    /// Start of the step, s.
    pub t_prev: f64,
    /// End of the step, s.
    pub t: f64,
    /// State at `t`.
    pub y: &'s [f64],
    /// The root function that ended the integration at `t`, if any.
    pub root: Option<usize>,
    interp: &'s dyn Fn(f64) -> Result<Vec<f64>, SolverError>,
}

impl<'s> StepView<'s> {
    /// A view of the step `[t_prev, t]` ending in state `y`, for integrators outside this module that
    /// drive the same observers; `interp` gives the dense output inside the step.
    pub fn new(
        t_prev: f64,
        t: f64,
        y: &'s [f64],
        root: Option<usize>,
        interp: &'s dyn Fn(f64) -> Result<Vec<f64>, SolverError>,
    ) -> Self {
        Self {
            t_prev,
            t,
            y,
            root,
            interp,
        }
    }

    /// Dense output at `tq` in `[t_prev, t]`.
    pub fn interpolate(&self, tq: f64) -> Result<Vec<f64>, SolverError> {
        (self.interp)(tq)
    }
}

/// Result of [`integrate`].
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Final time, s.
    pub t: f64,
    /// Final state.
    pub y: Vec<f64>,
    /// Why the integration ended.
    pub reason: StopReason,
    /// Number of accepted steps.
    pub steps: usize,
}

/// Settings of one integration.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Error tolerances.
    pub tol: Tolerances,
    /// Initial step size, s (diffsol adapts it).
    pub h0: f64,
    /// Largest number of accepted steps before the integration fails.
    pub max_steps: usize,
    /// Storage and factorization of the Jacobian in the implicit methods (unused by the explicit one).
    pub linear: LinearAlgebra,
}

/// How the implicit methods store and factorize the Newton matrix I - h gamma J.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinearAlgebra {
    /// Dense matrix (nalgebra) and dense LU: O(N^3) per factorization, every column of J from one
    /// Jacobian-vector product.
    Dense,
    /// Sparse matrix and sparse LU (faer): the sparsity pattern is found once per integration by
    /// propagating NaN through the Jacobian-vector product (one product per column, O(N^2) for N
    /// components), or given by the caller ([`integrate_implicit_with_pattern`]), and J is assembled from
    /// one product per colour of the column-intersection graph. The pattern must not change during the
    /// integration, so the Jacobian-vector product must keep structurally possible entries even where
    /// they vanish (and a given pattern must hold them).
    Sparse,
}

impl Settings {
    /// Settings with the given tolerances, `h0 = 1e-3` s and at most 10^6 steps.
    pub fn new(tol: Tolerances) -> Self {
        Self {
            tol,
            h0: 1e-3,
            max_steps: 1_000_000,
            linear: LinearAlgebra::Dense,
        }
    }
}

/// Root functions g(t, y) watched for sign changes: `roots(t, y, g)` fills `g[..count]`.
pub struct Events<G> {
    /// The root functions.
    pub roots: G,
    /// How many there are.
    pub count: usize,
}

/// The type of [`Events::none`].
pub type NoEvents = Events<fn(f64, &[f64], &mut [f64])>;

impl Events<fn(f64, &[f64], &mut [f64])> {
    /// No root functions.
    pub fn none() -> NoEvents {
        fn nothing(_: f64, _: &[f64], _: &mut [f64]) {}
        Events {
            roots: nothing,
            count: 0,
        }
    }
}

/// Integrate y' = `rhs(t, y, dy)` from `y0` over `span = (t0, t_end)` with the explicit Tsitouras 5(4)
/// method of diffsol, watching the root functions of `events` for sign changes and calling `observer` after
/// every accepted step (and at a located root).
///
/// The integration stops at `t_end`, at the first root, or when the observer returns [`Control::Stop`].
pub fn integrate<F, G, O>(
    rhs: F,
    events: Events<G>,
    y0: &[f64],
    span: (f64, f64),
    settings: &Settings,
    mut observer: O,
) -> Result<Outcome, SolverError>
where
    F: Fn(f64, &[f64], &mut [f64]),
    G: Fn(f64, &[f64], &mut [f64]),
    O: FnMut(&StepView<'_>) -> Control,
{
    let (t0, t_end) = span;
    let Events {
        roots,
        count: nroots,
    } = events;
    let n = y0.len();
    let atol = settings.tol.validate(n)?;
    check_span_and_state(t0, t_end, y0)?;
    let y_init = y0.to_vec();
    let nr = nroots.max(1);
    let roots_ref = &roots;
    let mut problem = OdeBuilder::<NalgebraMat<f64>>::new()
        .t0(t0)
        .h0(settings.h0)
        .rtol(settings.tol.rtol)
        .atol(atol)
        .rhs(|x: &[f64], _p: &[f64], t: f64, dy: &mut [f64]| rhs(t, x, dy))
        .root(
            |x: &[f64], _p: &[f64], t: f64, g: &mut [f64]| {
                if nroots == 0 {
                    g[0] = 1.0;
                } else {
                    roots_ref(t, x, g)
                }
            },
            nr,
        )
        .init(
            move |_p: &[f64], _t: f64, y: &mut [f64]| y.copy_from_slice(&y_init),
            n,
        )
        .build()
        .map_err(|e| fail(t0, y0, e))?;
    problem.ode_options.max_number_timesteps = settings.max_steps;
    let solver = problem.tsit45().map_err(|e| fail(t0, y0, e))?;
    drive(solver, roots_ref, nr, y0, span, &mut observer)
}

/// Which implicit method [`integrate_implicit`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImplicitMethod {
    /// Variable-order BDF (NDF, as ode15s).
    Bdf,
    /// TR-BDF2 (ESDIRK, order 2).
    TrBdf2,
    /// ESDIRK34 (order 3).
    Esdirk34,
}

/// As [`integrate`], with an implicit method for stiff problems and the Jacobian supplied as a
/// Jacobian-vector product `jvp(t, y, v, jv)`; diffsol forms the Jacobian from it, dense or sparse as
/// `settings.linear` says. With sparse linear algebra the pattern of the Jacobian is found by probing
/// every column of `jvp` with NaN when the solver is built (O(N^2) for N components); give it with
/// [`integrate_implicit_with_pattern`] when it is known.
#[allow(clippy::too_many_arguments)]
pub fn integrate_implicit<F, J, G, O>(
    rhs: F,
    jvp: J,
    events: Events<G>,
    y0: &[f64],
    span: (f64, f64),
    settings: &Settings,
    method: ImplicitMethod,
    observer: O,
) -> Result<Outcome, SolverError>
where
    F: Fn(f64, &[f64], &mut [f64]),
    J: Fn(f64, &[f64], &[f64], &mut [f64]),
    G: Fn(f64, &[f64], &mut [f64]),
    O: FnMut(&StepView<'_>) -> Control,
{
    implicit(rhs, jvp, None, events, y0, span, settings, method, observer)
}

/// As [`integrate_implicit`], with the sparsity pattern of the Jacobian df/dy given instead of found by
/// probing: `pattern` lists its structural non-zeros as (row, column) = (component of f, component of
/// y), both below `y0.len()`, in any order, duplicates allowed; the diagonal need not be listed (the
/// Newton matrix I - h gamma J always has it).
///
/// With [`LinearAlgebra::Sparse`] the Jacobian is stored in this pattern and assembled from one
/// Jacobian-vector product per colour of its column-intersection graph, exactly as diffsol does with the
/// probed pattern (the list is put in the probe's column-major order first), so a pattern equal to the
/// probed one gives bitwise the same integration. The pattern must hold every entry `jvp` can make
/// non-zero during the integration: a missing entry is silently dropped or added into another entry of
/// its row, which leaves the solution correct (the residual is exact) but slows or breaks the Newton
/// iteration. Extra entries (structural zeros) cost storage and fill-in and change the round-off. With
/// [`LinearAlgebra::Dense`] the pattern is checked and otherwise ignored (a dense Jacobian has every
/// entry).
///
/// A row or column index not below `y0.len()` is a [`SolverError::Setting`] naming `pattern`.
#[allow(clippy::too_many_arguments)]
pub fn integrate_implicit_with_pattern<F, J, G, O>(
    rhs: F,
    jvp: J,
    pattern: &[(usize, usize)],
    events: Events<G>,
    y0: &[f64],
    span: (f64, f64),
    settings: &Settings,
    method: ImplicitMethod,
    observer: O,
) -> Result<Outcome, SolverError>
where
    F: Fn(f64, &[f64], &mut [f64]),
    J: Fn(f64, &[f64], &[f64], &mut [f64]),
    G: Fn(f64, &[f64], &mut [f64]),
    O: FnMut(&StepView<'_>) -> Control,
{
    implicit(
        rhs,
        jvp,
        Some(pattern),
        events,
        y0,
        span,
        settings,
        method,
        observer,
    )
}

/// Check a Jacobian pattern against the state length `n` and put it in column-major order without
/// duplicates (the order of diffsol's own probe, so that the colouring is the same).
fn sorted_pattern(
    pattern: &[(usize, usize)],
    n: usize,
) -> Result<Vec<(usize, usize)>, SolverError> {
    if let Some(&(i, j)) = pattern.iter().find(|&&(i, j)| i >= n || j >= n) {
        return Err(SolverError::Setting {
            field: "pattern",
            value: i.max(j) as f64,
            allowed: "every (row, column) index must be below the state length",
        });
    }
    let mut nz = pattern.to_vec();
    nz.sort_unstable_by_key(|&(i, j)| (j, i));
    nz.dedup();
    Ok(nz)
}

/// The body of [`integrate_implicit`] and [`integrate_implicit_with_pattern`].
#[allow(clippy::too_many_arguments)]
fn implicit<F, J, G, O>(
    rhs: F,
    jvp: J,
    pattern: Option<&[(usize, usize)]>,
    events: Events<G>,
    y0: &[f64],
    span: (f64, f64),
    settings: &Settings,
    method: ImplicitMethod,
    mut observer: O,
) -> Result<Outcome, SolverError>
where
    F: Fn(f64, &[f64], &mut [f64]),
    J: Fn(f64, &[f64], &[f64], &mut [f64]),
    G: Fn(f64, &[f64], &mut [f64]),
    O: FnMut(&StepView<'_>) -> Control,
{
    let (t0, t_end) = span;
    let Events {
        roots,
        count: nroots,
    } = events;
    let n = y0.len();
    let atol = settings.tol.validate(n)?;
    check_span_and_state(t0, t_end, y0)?;
    let pattern = pattern.map(|p| sorted_pattern(p, n)).transpose()?;
    let y_init = y0.to_vec();
    let nr = nroots.max(1);
    let roots_ref = &roots;
    // diffsol's closures: parameters unused; one dummy root function when there are none
    let rhs_c = |x: &[f64], _p: &[f64], t: f64, dy: &mut [f64]| rhs(t, x, dy);
    let jvp_c = |x: &[f64], _p: &[f64], t: f64, v: &[f64], jv: &mut [f64]| jvp(t, x, v, jv);
    let root_c = |x: &[f64], _p: &[f64], t: f64, g: &mut [f64]| {
        if nroots == 0 {
            g[0] = 1.0;
        } else {
            roots_ref(t, x, g)
        }
    };
    macro_rules! builder {
        ($mat:ty) => {
            OdeBuilder::<$mat>::new()
                .t0(t0)
                .h0(settings.h0)
                .rtol(settings.tol.rtol)
                .atol(atol)
        };
    }
    // One expansion per matrix type: diffsol's builder is generic over it, but the bounds needed to write
    // this as a generic function span several of its traits, which change between versions.
    macro_rules! solve_with {
        ($problem:expr, $lu:ty) => {{
            let mut problem = $problem.map_err(|e| fail(t0, y0, e))?;
            problem.ode_options.max_number_timesteps = settings.max_steps;
            match method {
                ImplicitMethod::Bdf => {
                    let s = problem.bdf::<$lu>().map_err(|e| fail(t0, y0, e))?;
                    drive(s, roots_ref, nr, y0, span, &mut observer)
                }
                ImplicitMethod::TrBdf2 => {
                    let s = problem.tr_bdf2::<$lu>().map_err(|e| fail(t0, y0, e))?;
                    drive(s, roots_ref, nr, y0, span, &mut observer)
                }
                ImplicitMethod::Esdirk34 => {
                    let s = problem.esdirk34::<$lu>().map_err(|e| fail(t0, y0, e))?;
                    drive(s, roots_ref, nr, y0, span, &mut observer)
                }
            }
        }};
    }
    match (settings.linear, pattern) {
        (LinearAlgebra::Dense, _) => solve_with!(
            builder!(NalgebraMat<f64>)
                .rhs_implicit(rhs_c, jvp_c)
                .root(root_c, nr)
                .init(
                    move |_p: &[f64], _t: f64, y: &mut [f64]| y.copy_from_slice(&y_init),
                    n
                )
                .build(),
            NalgebraLU<f64>
        ),
        (LinearAlgebra::Sparse, None) => solve_with!(
            builder!(FaerSparseMat<f64>)
                .rhs_implicit(rhs_c, jvp_c)
                .root(root_c, nr)
                .init(
                    move |_p: &[f64], _t: f64, y: &mut [f64]| y.copy_from_slice(&y_init),
                    n
                )
                .build(),
            FaerSparseLU<f64>
        ),
        (LinearAlgebra::Sparse, Some(nz)) => {
            let eqn = known_pattern::Equations::new(rhs_c, jvp_c, root_c, nr, y_init, &nz)
                .map_err(|e| fail(t0, y0, e))?;
            solve_with!(
                builder!(FaerSparseMat<f64>).build_from_eqn(eqn),
                FaerSparseLU<f64>
            )
        }
    }
}

/// Whether every component of `y` is finite: the same answer as `y.iter().all(|v| v.is_finite())`,
/// without the early exit, so that the compiler vectorizes it (the integrators check every step's
/// state; the early-exit loop cost ~10 instructions per component, about a tenth of a Verlet run at 31
/// points: validation/CHAIN.md, "Speed (issue 14)").
pub(crate) fn all_finite(y: &[f64]) -> bool {
    y.iter().fold(true, |ok, v| ok & v.is_finite())
}

/// Check an integration span (finite, t_end after t0) and a finite initial state.
pub(crate) fn check_span_and_state(t0: f64, t_end: f64, y0: &[f64]) -> Result<(), SolverError> {
    if !(t_end.is_finite() && t0.is_finite() && t_end > t0) {
        return Err(SolverError::Setting {
            field: "t_end",
            value: t_end,
            allowed: "must be finite and after t0",
        });
    }
    if let Some(bad) = y0.iter().find(|v| !v.is_finite()) {
        return Err(SolverError::Setting {
            field: "y0",
            value: *bad,
            allowed: "every component must be finite",
        });
    }
    Ok(())
}

/// The step loop shared by every method: events, observer, errors with context.
fn drive<'a, Eqn, S, G, O>(
    mut solver: S,
    roots_ref: &G,
    nr: usize,
    y0: &[f64],
    span: (f64, f64),
    observer: &mut O,
) -> Result<Outcome, SolverError>
where
    Eqn: diffsol::OdeEquations<T = f64> + 'a,
    S: OdeSolverMethod<'a, Eqn>,
    G: Fn(f64, &[f64], &mut [f64]),
    O: FnMut(&StepView<'_>) -> Control,
{
    let (t0, t_end) = span;
    solver.set_stop_time(t_end).map_err(|e| fail(t0, y0, e))?;
    let mut steps = 0usize;
    let mut t_prev = t0;
    loop {
        let res = solver.step();
        let reason = match res {
            Ok(r) => r,
            Err(e) => {
                let st = solver.state();
                return Err(fail(st.t, &st.y.clone_as_vec(), e));
            }
        };
        let (t_now, stop) = match reason {
            OdeSolverStopReason::InternalTimestep => (solver.state().t, None),
            OdeSolverStopReason::TstopReached => (solver.state().t, Some(StopReason::EndTime)),
            OdeSolverStopReason::RootFound(t_root, index) => {
                // diffsol locates a root by bisection to ~100 eps of t, and the reported time may lie on
                // either side of the crossing. Report instead the first of
                // t_root + {0, 1e-14, 1e-13, ...} * max(1, |t|) (up to the end of the step) at which the root
                // function already has the sign it has at the end of the step, so that a restart from that
                // instant cannot see the same crossing again.
                let t_end_step = solver.state().t;
                let y_step = solver.state().y.clone_as_vec();
                let mut g = vec![0.0; nr];
                roots_ref(t_end_step, &y_step, &mut g);
                let new_sign = g[index].signum();
                let mut t_at = t_root;
                let mut delta = 0.0;
                let unit = t_root.abs().max(1.0);
                loop {
                    let tq = (t_root + delta).min(t_end_step);
                    let yq = solver
                        .interpolate(tq)
                        .map_err(|e| fail(tq, &y_step, e))?
                        .clone_as_vec();
                    roots_ref(tq, &yq, &mut g);
                    if (g[index] != 0.0 && g[index].signum() == new_sign) || tq >= t_end_step {
                        t_at = tq.max(t_at);
                        break;
                    }
                    delta = if delta == 0.0 {
                        1e-14 * unit
                    } else {
                        delta * 10.0
                    };
                }
                solver
                    .state_mut_back(t_at)
                    .map_err(|e| fail(t_at, &y_step, e))?;
                (t_at, Some(StopReason::Root { index }))
            }
        };
        steps += 1;
        let y_now: Vec<f64> = solver.state().y.clone_as_vec();
        if !all_finite(&y_now) {
            return Err(SolverError::NonFinite { t: t_now, y: y_now });
        }
        let interp = |tq: f64| -> Result<Vec<f64>, SolverError> {
            solver
                .interpolate(tq)
                .map(|v| v.clone_as_vec())
                .map_err(|e| fail(tq, &y_now, e))
        };
        let view = StepView {
            t_prev,
            t: t_now,
            y: &y_now,
            root: match stop {
                Some(StopReason::Root { index }) => Some(index),
                _ => None,
            },
            interp: &interp,
        };
        let ctl = observer(&view);
        if let Some(reason) = stop {
            return Ok(Outcome {
                t: t_now,
                y: y_now,
                reason,
                steps,
            });
        }
        if ctl == Control::Stop {
            return Ok(Outcome {
                t: t_now,
                y: y_now,
                reason: StopReason::Observer,
                steps,
            });
        }
        t_prev = t_now;
    }
}

fn fail(t: f64, y: &[f64], e: impl std::fmt::Display) -> SolverError {
    SolverError::Failed {
        t,
        y: y.to_vec(),
        reason: e.to_string(),
    }
}
