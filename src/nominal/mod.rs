//! The nominal 3-DOF model of the paper (eqs. 1-22): tether length L, in-plane angle theta and
//! out-of-plane angle beta, with the centre of mass on a circular orbit.
//!
//! - [`coefficients`]: Delta_1, Delta_2, Delta, v_e, J_e, M_e, R_e (eqs. 3, 12, 13, 19, after 22);
//! - [`lagrangian`]: T_c and Pi (eqs. 4-19) and the Lagrange equations (1) by automatic differentiation;
//! - [`equations`]: the closed form (20)-(22), the fast path;
//! - [`invariants`]: the Jacobi-type energy integral and its balance with the work of the tension;
//! - [`NominalModel`]: the model as an ODE driven by a tension F_n(t, state), integrated by
//!   [`crate::solver`].

pub mod coefficients;
pub mod equations;
pub mod invariants;
pub mod lagrangian;

use crate::params::{Orbit, ParamError, SystemParams};
use crate::solver::{self, Control, Events, Outcome, Settings, SolverError, StepView, Tolerances};

/// Layout of the nominal state vector: `[L, L', theta, theta', beta, beta', W]` in m, m/s, rad, rad/s, rad,
/// rad/s, J, where W = int F_n L' dt is the work done against the tension (kept for the energy balance).
pub const STATE_LEN: usize = 7;

/// The nominal model: system and orbit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NominalModel {
    /// The two spacecraft and the tether.
    pub sys: SystemParams,
    /// The circular orbit of the centre of mass.
    pub orbit: Orbit,
}

/// The state of the nominal model with its named components (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NominalState {
    /// Tether length L, m (> 0).
    pub l: f64,
    /// Rate L', m/s.
    pub l_dot: f64,
    /// In-plane angle theta from the local vertical, rad.
    pub theta: f64,
    /// theta', rad/s.
    pub theta_dot: f64,
    /// Out-of-plane angle beta, rad.
    pub beta: f64,
    /// beta', rad/s.
    pub beta_dot: f64,
}

impl NominalState {
    /// The six mechanical components as `(L, L', theta, theta', beta, beta')`.
    pub fn to_array(&self) -> [f64; 6] {
        [
            self.l,
            self.l_dot,
            self.theta,
            self.theta_dot,
            self.beta,
            self.beta_dot,
        ]
    }
    /// From `(L, L', theta, theta', beta, beta')`.
    pub fn from_slice(y: &[f64]) -> Self {
        Self {
            l: y[0],
            l_dot: y[1],
            theta: y[2],
            theta_dot: y[3],
            beta: y[4],
            beta_dot: y[5],
        }
    }
}

/// Absolute tolerances of the nominal state for a relative tolerance `rtol`: `rtol` times the floor scales
/// 1 m (L), 1 mm/s (L'), 1 mrad (angles), 1 urad/s (angular rates), 1 mJ (work). These are far below any
/// value of interest in a deployment, so the relative tolerance governs.
pub fn tolerances(rtol: f64) -> Tolerances {
    Tolerances {
        rtol,
        atol: vec![
            rtol,
            rtol * 1e-3,
            rtol * 1e-3,
            rtol * 1e-6,
            rtol * 1e-3,
            rtol * 1e-6,
            rtol * 1e-3,
        ],
    }
}

impl NominalModel {
    /// Model of `sys` on `orbit`.
    pub fn new(sys: SystemParams, orbit: Orbit) -> Self {
        Self { sys, orbit }
    }

    /// The paper's system and orbit ([`SystemParams::paper`], [`Orbit::paper`]).
    pub fn paper() -> Self {
        Self::new(SystemParams::paper(), Orbit::paper())
    }

    /// (L'', theta'', beta'') by the closed form (20)-(22); see [`equations::accelerations`].
    pub fn accelerations(&self, y: &[f64; 6], f_n: f64) -> [f64; 3] {
        equations::accelerations(&self.sys, &self.orbit, y, f_n)
    }

    /// Right-hand side of the first-order system for the state layout [`STATE_LEN`], with tension `f_n`.
    pub fn rhs(&self, y: &[f64], f_n: f64, dy: &mut [f64]) {
        let m = [y[0], y[1], y[2], y[3], y[4], y[5]];
        let [l_dd, th_dd, be_dd] = self.accelerations(&m, f_n);
        dy[0] = y[1];
        dy[1] = l_dd;
        dy[2] = y[3];
        dy[3] = th_dd;
        dy[4] = y[5];
        dy[5] = be_dd;
        dy[6] = f_n * y[1];
    }

    /// Check an initial state: finite, 0 < L < m1^0/rho, |theta| < pi/2 excluded only at cos(theta) = 0.
    pub fn check_state(&self, s: &NominalState) -> Result<(), ParamError> {
        for (name, v) in [
            ("L", s.l),
            ("L_dot", s.l_dot),
            ("theta", s.theta),
            ("theta_dot", s.theta_dot),
            ("beta", s.beta),
            ("beta_dot", s.beta_dot),
        ] {
            crate::params::finite(name, v)?;
        }
        if s.l <= 0.0 {
            return Err(ParamError::new(
                "L",
                s.l,
                "must be > 0 (L = 0 is singular in theta'')",
            ));
        }
        self.sys.check_length("L", s.l)?;
        if s.theta.cos().abs() < 1e-6 {
            return Err(ParamError::new(
                "theta",
                s.theta,
                "must keep away from +-pi/2 (|cos theta| >= 1e-6), where beta is not defined",
            ));
        }
        Ok(())
    }

    /// Integrate from `s0` over `span = (t0, t_end)` (s) under the tension `tension(t, y)` (N), watching the
    /// root functions of `events`, with an observer called after each step; see [`solver::integrate`].
    ///
    /// The state passed to `tension`, the root functions and the observer has the layout [`STATE_LEN`]. The
    /// integration fails with context if L leaves (0, m1^0/rho) or cos(theta) reaches 0.
    pub fn integrate<F, G, O>(
        &self,
        s0: &NominalState,
        span: (f64, f64),
        settings: &Settings,
        tension: F,
        events: Events<G>,
        observer: O,
    ) -> Result<Outcome, NominalError>
    where
        F: Fn(f64, &[f64]) -> f64,
        G: Fn(f64, &[f64], &mut [f64]),
        O: FnMut(&StepView<'_>) -> Control,
    {
        self.integrate_from(s0, 0.0, span, settings, tension, events, observer)
    }

    /// As [`Self::integrate`], with the work integral starting at `w0` (J) (for restarts).
    #[allow(clippy::too_many_arguments)]
    pub fn integrate_from<F, G, O>(
        &self,
        s0: &NominalState,
        w0: f64,
        span: (f64, f64),
        settings: &Settings,
        tension: F,
        events: Events<G>,
        mut observer: O,
    ) -> Result<Outcome, NominalError>
    where
        F: Fn(f64, &[f64]) -> f64,
        G: Fn(f64, &[f64], &mut [f64]),
        O: FnMut(&StepView<'_>) -> Control,
    {
        self.check_state(s0)?;
        let mut y0 = s0.to_array().to_vec();
        y0.push(w0);
        let l_max = self.sys.max_length();
        let mut bad: Option<(f64, Vec<f64>, &'static str)> = None;
        let out = solver::integrate(
            |t, y, dy| self.rhs(y, tension(t, y), dy),
            events,
            &y0,
            span,
            settings,
            |v| {
                let why = if v.y[0] <= 0.0 {
                    Some("the tether length reached zero")
                } else if v.y[0] >= l_max {
                    Some("the tether on board is exhausted (rho L >= m1_0)")
                } else if v.y[2].cos().abs() < 1e-6 {
                    Some("cos(theta) reached zero, where beta is not defined")
                } else {
                    None
                };
                if let Some(w) = why {
                    bad = Some((v.t, v.y.to_vec(), w));
                    return Control::Stop;
                }
                observer(v)
            },
        )
        .map_err(|e| match e {
            // M_e -> 0 as body 1 empties: the step size collapses before an accepted step shows it
            SolverError::Failed { t, y, .. } if y.first().is_some_and(|l| *l >= 0.999 * l_max) => {
                NominalError::Domain {
                    t,
                    y,
                    reason: "the tether on board is (nearly) exhausted (rho L -> m1_0) and the step size collapsed",
                }
            }
            e => NominalError::Solver(e),
        })?;
        if let Some((t, y, reason)) = bad {
            return Err(NominalError::Domain { t, y, reason });
        }
        Ok(out)
    }
}

/// The nominal state [L, L', theta, theta', beta, beta', (work)] in words, for messages.
pub fn describe_state(y: &[f64]) -> String {
    if y.len() < 6 {
        return crate::solver::state_summary(y);
    }
    let f = crate::params::format_value;
    format!(
        "L = {} m, L' = {} m/s, theta = {} deg, theta' = {} deg/s, beta = {} deg, beta' = {} deg/s",
        f(y[0]),
        f(y[1]),
        f(y[2].to_degrees()),
        f(y[3].to_degrees()),
        f(y[4].to_degrees()),
        f(y[5].to_degrees())
    )
}

/// Failure of a nominal integration.
#[derive(Debug, Clone, thiserror::Error)]
pub enum NominalError {
    /// Invalid input.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The solver failed.
    #[error(transparent)]
    Solver(#[from] SolverError),
    /// The state left the domain of the model.
    #[error(
        "the nominal model left its domain at t = {t:.6} s: {reason} ({})",
        describe_state(y)
    )]
    Domain {
        /// Time, s.
        t: f64,
        /// State, layout [`STATE_LEN`].
        y: Vec<f64>,
        /// What happened.
        reason: &'static str,
    },
}
