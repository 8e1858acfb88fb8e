//! The Jacobi-type energy integral of the nominal model in the orbital frame, and its balance with the
//! work of the tension.
//!
//! In the orbital frame the Lagrangian T - Pi (eqs. 4-19, with [`super::coefficients`]) does not depend on
//! time explicitly, T = T2 + T1 + T0 with
//! - T2 = (1/2) M_e L'^2 + (1/2) J_e (theta'^2 + beta'^2 cos^2 theta) (quadratic in the rates),
//! - T1 = J_e Omega (theta' cos beta + beta' sin theta cos theta sin beta) (linear, gyroscopic),
//! - T0 = (1/2) J_e Omega^2 (1 - cos^2 theta sin^2 beta) (free of the rates),
//!
//! and Pi = -K M / R_c - (1/2) Omega^2 J_e (3 cos^2 theta cos^2 beta - 1). The Jacobi function
//! h = sum q'_i dT/dq'_i - (T - Pi) = T2 - T0 + Pi then obeys dh/dt = sum Q_i q'_i = -F_n L' along every
//! solution of (20)-(22): the only non-potential force is the tension, working on delta L. Derivation in
//! `validation/derivation.md`.

use super::coefficients::{j_e, m_e};
use crate::params::{Orbit, SystemParams};

/// The parts of the Jacobi function at state `y = (L, L', theta, theta', beta, beta')`, J.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JacobiParts {
    /// T2, the part of the kinetic energy quadratic in the rates, J.
    pub t2: f64,
    /// T0, the part of the kinetic energy free of the rates (centrifugal), J.
    pub t0: f64,
    /// Pi + K M / R_c, the potential less its constant monopole, J.
    pub pi: f64,
}

impl JacobiParts {
    /// h = T2 - T0 + Pi (without the constant -K M / R_c), J.
    pub fn h(&self) -> f64 {
        self.t2 - self.t0 + self.pi
    }
    /// A scale for relative residuals of the balance: |T2| + |T0| + |Pi|, J.
    pub fn scale(&self) -> f64 {
        self.t2.abs() + self.t0.abs() + self.pi.abs()
    }
}

/// Evaluate T2, T0 and Pi (second-order gravity, eq. 19) at `y`.
pub fn jacobi_parts(sys: &SystemParams, orbit: &Orbit, y: &[f64; 6]) -> JacobiParts {
    let [l, ld, th, thd, be, bed] = *y;
    let om = orbit.omega();
    let je = j_e(sys, l);
    let c2 = th.cos().powi(2);
    let (sb, cb) = be.sin_cos();
    JacobiParts {
        t2: 0.5 * m_e(sys, l) * ld * ld + 0.5 * je * (thd * thd + bed * bed * c2),
        t0: 0.5 * je * om * om * (1.0 - c2 * sb * sb),
        pi: -0.5 * om * om * je * (3.0 * c2 * cb * cb - 1.0),
    }
}

/// The Jacobi function h = T2 - T0 + Pi + K M / R_c at `y`, J.
pub fn jacobi_integral(sys: &SystemParams, orbit: &Orbit, y: &[f64; 6]) -> f64 {
    jacobi_parts(sys, orbit, y).h()
}
