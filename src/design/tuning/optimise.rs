//! The optimiser of the tuning problem: a coarse start grid, multistart Nelder-Mead (argmin) on the exact
//! L1 penalty function, a polishing run, and the report of the constraint that cannot be met when nothing
//! is feasible (the module documentation of [`super`]).

use super::*;
use argmin::core::{CostFunction, Executor};
use argmin::solver::neldermead::NelderMead;
use std::cell::RefCell;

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
pub(super) fn best_feasible<'e>(
    evals: impl IntoIterator<Item = &'e Evaluation>,
) -> Option<&'e Evaluation> {
    let mut best: Option<&Evaluation> = None;
    for e in evals {
        if e.feasible() && best.is_none_or(|b| e.criterion < b.criterion) {
            best = Some(e);
        }
    }
    best
}

/// "a = .., b = .." (and ", V0 = .. m/s" with `with_v0`): an evaluated point for messages.
pub fn fmt_point(e: &Evaluation, with_v0: bool) -> String {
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

/// The search of `tether-deploy tune` (and of the Python `tune`): the multistart of [`tune_with`] with the
/// evaluations of an `n_grid` x `n_grid` [`brute_force_grid`] at the problem's separation rate and
/// `scenario_point` (the scenario's own (a, b, V0), evaluated) added to its starts. With V0 a variable
/// (`problem.v0_bounds` set) the feasible set can be a thin band in (a, b) that a coarse 3-D start grid
/// misses, so the search then alternates with (a, b) grids at the optimal V0 while they find better
/// points (at most 3 rounds). Returns the result and the last (a, b) grid (at the optimal V0 when V0 is a
/// variable). Deterministic.
pub fn tune_search(
    problem: &TuningProblem,
    n_grid: usize,
    scenario_point: &Evaluation,
) -> Result<(TuningResult, GridResult), TuningError> {
    if problem.v0_bounds.is_none() {
        let g = brute_force_grid(problem, n_grid, n_grid)?;
        let mut extra = g.evals.clone();
        extra.push(scenario_point.clone());
        return Ok((tune_with(problem, &extra)?, g));
    }
    let grid_at = |v0: f64| {
        let mut q = problem.clone();
        q.v0_bounds = None;
        q.initial.l_dot = v0;
        brute_force_grid(&q, n_grid, n_grid)
    };
    let mut extra = grid_at(problem.initial.l_dot)?.evals;
    extra.push(scenario_point.clone());
    let mut r = tune_with(problem, &extra)?;
    let mut g = grid_at(r.optimum.v0)?;
    for _ in 0..3 {
        match g.best() {
            Some(b) if b.criterion < r.optimum.criterion => {
                extra.extend(g.evals.iter().cloned());
                r = tune_with(problem, &extra)?;
                g = grid_at(r.optimum.v0)?;
            }
            _ => break,
        }
    }
    Ok((r, g))
}
