//! The choice of the feedback gains (p_l, p_V) of the law (23) (issue 15; the paper: "the problem of
//! optimal choice of the feedback coefficients was not solved because it requires separate
//! consideration"). The pieces that need no files: the stability constraint of the sampled loop, an LQR
//! design on the linearised loop, and a constrained Nelder-Mead search (argmin) over any objective the
//! caller supplies (the application layer supplies a Monte Carlo of the separation errors,
//! `app::studies::gains`).
//!
//! # The constraint: a minimum damping ratio of the sampled loop
//! The sampled loop of [`crate::design::loop_stability`] (mechanism on the first section, far mass, the
//! scenario's T_s, delay and rate window) has the poles z_j of [`closed_loop`]; each maps to
//! s_j = ln(z_j) / T_s (principal logarithm) with damping ratio zeta_j = -Re(s_j) / |s_j| (zeta = 1 for
//! z = 0, the buffers' poles). The constraint is min_j zeta_j >= zeta_min over every plant of
//! [`StabilityConstraint::plants`] (the first section at several rest lengths): zeta_min > 0 implies
//! spectral radius < 1, and zeta_min is a margin against the fast oscillatory instability of
//! `validation/CONTROL.md` section 3 (critical poles at z = +-i).
//!
//! A bound on the spectral radius itself (rho <= 1 - m) is reported ([`StabilityConstraint::radius`])
//! but is not the constraint: the slow mode of the loop (the length error decaying at about p_l / p_V,
//! 0.031 1/s for the paper's gains) has z = e^(-T_s p_l / p_V) = 0.9984 at T_s = 0.05 s, so any
//! useful m would constrain the slow tracking mode and not the fast loop whose margin it is meant to
//! give.
//!
//! # The LQR design ([`lqr`])
//! The plant (A, B) of [`LoopPlant::matrices`] (state dl, dV, dd, dW with a far mass) with a zero-order
//! hold at T_s (no delay, exact state) gives (Phi, Gamma). With Bryson's weights Q = diag(1 / l_s^2,
//! 1 / V_s^2, 0, 0), R = 1 / F_s^2 the discrete algebraic Riccati equation
//! P = Phi' P Phi - Phi' P Gamma (R + Gamma' P Gamma)^-1 Gamma' P Phi + Q is solved by the structured
//! doubling algorithm (Chu, Fan, Lin & Wang, 2004; quadratic convergence), and the state feedback is
//! u = K x, K = (R + Gamma' P Gamma)^-1 Gamma' P Phi (the brake force increases with K x: B holds the
//! minus sign). The law (23) feeds back dl and dV only; its gains are taken as the slow-mode projection
//! p_l = K_1 + K_3, p_V = K_2 + K_4 (for motions slow against the first section's vibration, dd = dl
//! and dW = dV), a starting point of the search, checked against the constraint like any other.
//!
//! # The search ([`design_gains`])
//! Nelder-Mead (argmin) in x = (log10 p_l, log10 p_V) inside a box, on phi(x) = J(p) / J(p_start) for
//! feasible points, and an extreme barrier for the others: a point that violates the damping constraint
//! (or lies outside the box) is not given to the objective (no simulation) and costs
//! [`BARRIER`] + its violation (so the simplex is pushed back toward the feasible set). An objective
//! that fails (non-finite) costs [`BARRIER`] too. The answer is the best feasible evaluated point, so it
//! satisfies the constraint and is never worse than a feasible start on J. Deterministic when J is.

use super::loop_stability::{closed_loop, LoopPlant, RateMeasure, SampledLaw};
use argmin::core::{CostFunction, Executor};
use argmin::solver::neldermead::NelderMead;
use nalgebra::{DMatrix, DVector};
use std::cell::RefCell;
use thiserror::Error;

/// The cost of a point outside the feasible set (before its violation is added); feasible points cost
/// J / J_start, about 1.
pub const BARRIER: f64 = 1e3;

/// Why a gain design failed.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum GainError {
    /// A setting is out of range.
    #[error("{0}")]
    Setting(String),
    /// The Riccati iteration did not converge.
    #[error("the discrete Riccati equation did not converge in {0} doubling steps")]
    Riccati(usize),
    /// No evaluated point satisfies the constraint.
    #[error("no gains satisfy the damping constraint zeta >= {zeta_min}: the best found has zeta = {best}")]
    Infeasible {
        /// The required damping ratio.
        zeta_min: f64,
        /// The largest damping ratio among the evaluated points.
        best: f64,
    },
    /// argmin failed.
    #[error("optimiser: {0}")]
    Optimizer(String),
}

/// The stability constraint of the sampled loop: the least damping ratio of its poles over a set of
/// plants (module documentation) at least `zeta_min`.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityConstraint {
    /// The linearised plants (the first section at several rest lengths).
    pub plants: Vec<LoopPlant>,
    /// Sampling period T_s, s.
    pub period: f64,
    /// Delay tau, s.
    pub delay: f64,
    /// The rate measurement.
    pub rate: RateMeasure,
    /// The least damping ratio allowed (dimensionless, in (0, 1)).
    pub zeta_min: f64,
}

/// The damping ratio of the discrete pole `z` at the period `ts`: zeta = -Re(s) / |s|, s = ln(z) / T_s
/// (1 for z = 0).
pub fn damping_ratio(z: nalgebra::Complex<f64>, ts: f64) -> f64 {
    let r = z.norm();
    if r < 1e-300 {
        return 1.0;
    }
    let s = nalgebra::Complex::new(r.ln(), z.im.atan2(z.re)) / ts;
    let m = s.norm();
    if m == 0.0 {
        0.0
    } else {
        -s.re / m
    }
}

impl StabilityConstraint {
    fn law(&self, p_l: f64, p_v: f64) -> SampledLaw {
        SampledLaw {
            p_l,
            p_v,
            period: self.period,
            delay: self.delay,
            rate: self.rate,
        }
    }

    /// The least damping ratio of the sampled loop's poles over the plants.
    pub fn damping(&self, p_l: f64, p_v: f64) -> f64 {
        let law = self.law(p_l, p_v);
        self.plants
            .iter()
            .flat_map(|p| {
                closed_loop(p, &law)
                    .complex_eigenvalues()
                    .iter()
                    .map(|z| damping_ratio(*z, self.period))
                    .collect::<Vec<_>>()
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The largest spectral radius of the sampled loop over the plants (stable below 1).
    pub fn radius(&self, p_l: f64, p_v: f64) -> f64 {
        let law = self.law(p_l, p_v);
        self.plants
            .iter()
            .map(|p| super::loop_stability::spectral_radius(p, &law))
            .fold(0.0, f64::max)
    }

    /// How far (p_l, p_V) is from the constraint: max(0, zeta_min - damping), 0 when it holds.
    pub fn violation(&self, p_l: f64, p_v: f64) -> f64 {
        let d = self.damping(p_l, p_v);
        if d.is_nan() {
            return 1.0;
        }
        (self.zeta_min - d).max(0.0)
    }
}

/// Bryson's weights of the LQR design: the length error l_s (m), the rate error V_s (m/s) and the
/// brake force change F_s (N) regarded as equally costly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LqrWeights {
    /// l_s, m (> 0).
    pub length: f64,
    /// V_s, m/s (> 0).
    pub rate: f64,
    /// F_s, N (> 0).
    pub force: f64,
}

/// The result of the LQR design on the sampled plant.
#[derive(Debug, Clone, PartialEq)]
pub struct Lqr {
    /// The full state feedback u = K x (N per state unit; state dl, dV[, dd, dW]).
    pub k: DVector<f64>,
    /// The Riccati solution P.
    pub p: DMatrix<f64>,
    /// The Riccati residual |P - Phi'P Phi + Phi'P Gamma (R + Gamma'P Gamma)^-1 Gamma'P Phi - Q|_F / |P|_F.
    pub residual: f64,
    /// The spectral radius of Phi - Gamma K (the sampled state feedback; stable below 1).
    pub closed_loop_radius: f64,
    /// The gains of the law (23), (p_l, p_V) = (K_1 + K_3, K_2 + K_4) (slow-mode projection; K_1, K_2
    /// with a rigid far end), N/m and N s/m.
    pub gains: (f64, f64),
    /// Doubling steps taken.
    pub steps: usize,
}

/// (e^(A t), int_0^t e^(A s) ds B): the zero-order hold of (A, B) over `t`.
fn zoh(a: &DMatrix<f64>, b: &DVector<f64>, t: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    let mut m = DMatrix::zeros(n + 1, n + 1);
    m.view_mut((0, 0), (n, n)).copy_from(&(a * t));
    m.view_mut((0, n), (n, 1)).copy_from(&(b * t));
    let e = m.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, 1)).into_owned(),
    )
}

/// Solve the discrete algebraic Riccati equation P = A'PA - A'PB (R + B'PB)^-1 B'PA + Q by the
/// structured doubling algorithm; returns P and the number of doubling steps.
pub fn dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, usize), GainError> {
    let n = a.nrows();
    let rinv = r
        .clone()
        .try_inverse()
        .ok_or_else(|| GainError::Setting("R is singular".into()))?;
    let mut ak = a.clone();
    let mut gk = b * rinv * b.transpose();
    let mut hk = q.clone();
    let id = DMatrix::<f64>::identity(n, n);
    const MAX: usize = 200;
    for step in 1..=MAX {
        let w = (&id + &gk * &hk)
            .try_inverse()
            .ok_or(GainError::Riccati(step))?;
        let a_next = &ak * &w * &ak;
        let g_next = &gk + &ak * &w * &gk * ak.transpose();
        let h_next = &hk + ak.transpose() * &hk * &w * &ak;
        let change = (&h_next - &hk).norm();
        let scale = h_next.norm().max(1e-300);
        ak = a_next;
        gk = g_next;
        hk = h_next;
        if !hk.iter().all(|v| v.is_finite()) {
            return Err(GainError::Riccati(step));
        }
        if change <= 1e-14 * scale {
            let p = 0.5 * (&hk + hk.transpose());
            return Ok((p, step));
        }
    }
    Err(GainError::Riccati(MAX))
}

/// The relative residual of the discrete Riccati equation at `p` (Frobenius norms).
pub fn riccati_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> f64 {
    let s = r + b.transpose() * p * b;
    let sinv = s.try_inverse().unwrap_or_else(|| DMatrix::zeros(1, 1));
    let rhs = a.transpose() * p * a - a.transpose() * p * b * sinv * b.transpose() * p * a + q;
    (p - rhs).norm() / p.norm().max(1e-300)
}

/// The LQR design on `plant` sampled at `period` (s) with Bryson's weights `w` (module documentation).
pub fn lqr(plant: &LoopPlant, period: f64, w: &LqrWeights) -> Result<Lqr, GainError> {
    for (name, v) in [
        ("period", period),
        ("length weight", w.length),
        ("rate weight", w.rate),
        ("force weight", w.force),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(GainError::Setting(format!(
                "LQR {name} must be > 0, got {v}"
            )));
        }
    }
    let (a, b) = plant.matrices();
    let n = a.nrows();
    let (phi, gamma) = zoh(&a, &b, period);
    let mut q = DMatrix::zeros(n, n);
    q[(0, 0)] = 1.0 / (w.length * w.length);
    q[(1, 1)] = 1.0 / (w.rate * w.rate);
    let r = DMatrix::from_element(1, 1, 1.0 / (w.force * w.force));
    let (p, steps) = dare(&phi, &gamma, &q, &r)?;
    let residual = riccati_residual(&phi, &gamma, &q, &r, &p);
    let s = &r + gamma.transpose() * &p * &gamma;
    let kstd = s.try_inverse().ok_or(GainError::Riccati(steps))? * gamma.transpose() * &p * &phi;
    // the optimal control of x_(k+1) = Phi x_k + Gamma u_k is u = -Kstd x; Gamma already holds the
    // brake's minus sign, so the law's u = K x has K = -Kstd
    let k: DVector<f64> = (-kstd.row(0).transpose()).into_owned();
    let acl = &phi - &gamma * kstd.row(0).into_owned();
    let closed_loop_radius = acl
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max);
    let gains = if n == 4 {
        (k[0] + k[2], k[1] + k[3])
    } else {
        (k[0], k[1])
    };
    Ok(Lqr {
        k,
        p,
        residual,
        closed_loop_radius,
        gains,
        steps,
    })
}

/// Settings of the gain search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchSettings {
    /// Bounds of p_l, N/m (0 < lo < hi).
    pub p_l_bounds: (f64, f64),
    /// Bounds of p_V, N s/m (0 < lo < hi).
    pub p_v_bounds: (f64, f64),
    /// Side of the initial simplex in log10 units (0.2: a factor 1.6).
    pub simplex: f64,
    /// Most Nelder-Mead iterations.
    pub max_iters: u64,
    /// Stop when the standard deviation of the simplex's costs is below this (relative to J_start).
    pub sd_tolerance: f64,
}

impl Default for SearchSettings {
    fn default() -> Self {
        Self {
            p_l_bounds: (1e-3, 10.0),
            p_v_bounds: (1e-2, 100.0),
            simplex: 0.2,
            max_iters: 40,
            sd_tolerance: 1e-7,
        }
    }
}

/// One evaluated point of the search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainPoint {
    /// p_l, N/m.
    pub p_l: f64,
    /// p_V, N s/m.
    pub p_v: f64,
    /// The least damping ratio of the sampled loop.
    pub damping: f64,
    /// The objective J, or `None` when the point was not simulated (infeasible or outside the box).
    pub objective: Option<f64>,
}

impl GainPoint {
    /// Whether the point satisfies the constraint and its objective is finite.
    pub fn feasible(&self, zeta_min: f64) -> bool {
        self.damping >= zeta_min && self.objective.is_some_and(f64::is_finite)
    }
}

/// The result of [`design_gains`].
#[derive(Debug, Clone, PartialEq)]
pub struct GainDesign {
    /// The start of the search, evaluated.
    pub start: GainPoint,
    /// The best feasible point evaluated.
    pub best: GainPoint,
    /// Every point evaluated, in order (the start first).
    pub history: Vec<GainPoint>,
}

struct Search<'a> {
    objective: &'a (dyn Fn(f64, f64) -> f64 + Sync),
    constraint: &'a StabilityConstraint,
    settings: SearchSettings,
    j_scale: f64,
    history: RefCell<Vec<GainPoint>>,
}

impl Search<'_> {
    fn bounds(&self) -> [(f64, f64); 2] {
        let s = &self.settings;
        [
            (s.p_l_bounds.0.log10(), s.p_l_bounds.1.log10()),
            (s.p_v_bounds.0.log10(), s.p_v_bounds.1.log10()),
        ]
    }

    fn point(&self, p_l: f64, p_v: f64) -> GainPoint {
        let damping = self.constraint.damping(p_l, p_v);
        let objective = if damping >= self.constraint.zeta_min {
            Some((self.objective)(p_l, p_v))
        } else {
            None
        };
        GainPoint {
            p_l,
            p_v,
            damping,
            objective,
        }
    }

    fn phi(&self, x: &[f64]) -> f64 {
        let b = self.bounds();
        let outside: f64 = x
            .iter()
            .zip(&b)
            .map(|(x, (lo, hi))| {
                if x.is_finite() {
                    (x.clamp(*lo, *hi) - x).abs()
                } else {
                    1e3
                }
            })
            .sum();
        if outside > 0.0 {
            return BARRIER + outside;
        }
        let (p_l, p_v) = (10f64.powf(x[0]), 10f64.powf(x[1]));
        let p = self.point(p_l, p_v);
        self.history.borrow_mut().push(p);
        match p.objective {
            None => {
                BARRIER + (self.constraint.zeta_min - p.damping).max(0.0) / self.constraint.zeta_min
            }
            Some(j) if j.is_finite() => j / self.j_scale,
            Some(_) => BARRIER,
        }
    }
}

impl CostFunction for &Search<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, x: &Self::Param) -> Result<f64, argmin::core::Error> {
        Ok(self.phi(x))
    }
}

/// Choose (p_l, p_V) minimising `objective` subject to `constraint`, by Nelder-Mead from `start`
/// (module documentation). `objective` is called only at feasible points inside the box.
pub fn design_gains(
    objective: &(dyn Fn(f64, f64) -> f64 + Sync),
    constraint: &StabilityConstraint,
    start: (f64, f64),
    settings: &SearchSettings,
) -> Result<GainDesign, GainError> {
    let s = settings;
    for (name, (lo, hi)) in [("p_l", s.p_l_bounds), ("p_V", s.p_v_bounds)] {
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
            return Err(GainError::Setting(format!(
                "bounds of {name} must satisfy 0 < lo < hi, got ({lo}, {hi})"
            )));
        }
    }
    if !(constraint.zeta_min > 0.0 && constraint.zeta_min < 1.0) {
        return Err(GainError::Setting(format!(
            "the least damping ratio must be in (0, 1), got {}",
            constraint.zeta_min
        )));
    }
    if !(s.simplex > 0.0 && s.simplex.is_finite()) {
        return Err(GainError::Setting(format!(
            "the simplex side must be > 0, got {}",
            s.simplex
        )));
    }
    let mut search = Search {
        objective,
        constraint,
        settings: *s,
        j_scale: 1.0,
        history: RefCell::new(Vec::new()),
    };
    let x0 = vec![
        start.0.clamp(s.p_l_bounds.0, s.p_l_bounds.1).log10(),
        start.1.clamp(s.p_v_bounds.0, s.p_v_bounds.1).log10(),
    ];
    let p0 = search.point(10f64.powf(x0[0]), 10f64.powf(x0[1]));
    search.history.borrow_mut().push(p0);
    search.j_scale = match p0.objective {
        Some(j) if j.is_finite() && j > 0.0 => j,
        _ => 1.0,
    };
    let b = search.bounds();
    let mut simplex = vec![x0.clone()];
    for k in 0..2 {
        let mut v = x0.clone();
        v[k] += if x0[k] + s.simplex <= b[k].1 {
            s.simplex
        } else {
            -s.simplex
        };
        simplex.push(v);
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(s.sd_tolerance)
        .map_err(|e| GainError::Optimizer(e.to_string()))?;
    Executor::new(&search, solver)
        .configure(|st| st.max_iters(s.max_iters))
        .timer(false)
        .run()
        .map_err(|e| GainError::Optimizer(e.to_string()))?;
    let history = search.history.into_inner();
    let mut best: Option<GainPoint> = None;
    for p in &history {
        if p.feasible(constraint.zeta_min)
            && best.is_none_or(|b| p.objective.unwrap() < b.objective.unwrap())
        {
            best = Some(*p);
        }
    }
    match best {
        Some(best) => Ok(GainDesign {
            start: p0,
            best,
            history,
        }),
        None => Err(GainError::Infeasible {
            zeta_min: constraint.zeta_min,
            best: history
                .iter()
                .map(|p| p.damping)
                .fold(f64::NEG_INFINITY, f64::max),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn damping_ratio_of_a_known_pole() {
        // s = -1 + 2i (zeta = 1 / sqrt 5) sampled at 0.1 s
        let ts = 0.1;
        let s = nalgebra::Complex::new(-1.0, 2.0);
        let z = (s * ts).exp();
        assert!((damping_ratio(z, ts) - 1.0 / 5f64.sqrt()).abs() < 1e-12);
        assert_eq!(damping_ratio(nalgebra::Complex::new(0.0, 0.0), ts), 1.0);
    }
}
