//! The brute-force grid of the tuning problem: the criterion and the margins on a regular (a, b) grid,
//! for checking the optimiser, the CSV output and the contour figure.

use super::optimise::best_feasible;
use super::*;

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

    /// The field `f(evaluation)` as `z[j][i]` (rows in b), the layout of the contour tracer (`app::plot::contour_lines`).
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
