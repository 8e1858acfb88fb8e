//! The chain's implicit integration in coordinates that turn with the reference orbit.
//!
//! The model ([`ChainModel`]) is written in the geocentric inertial frame: each point's position q and
//! velocity w relative to the reference point of the circular orbit, in inertial axes. A deployed tether
//! hangs near the local vertical, which turns at the orbital rate Omega in those axes, and so does the
//! stiff axial block of the Jacobian: an implicit method that keeps its Jacobian (and the factorization of
//! I - h gamma J) over several steps sees it go stale, its Newton iteration fails more often, and each
//! failure costs a new Jacobian and factorization (measured: 93 Jacobians per 1000 s at 61 points, 208 at
//! 121; `validation/CHAIN.md`, "Speed").
//!
//! Here the solver's state holds the same vectors in axes turned by the angle Omega t about the orbit
//! normal Z: z = R(t)^T y for each point's q and w (the mechanism's four components unchanged), with
//! R(t) the rotation by Omega t about Z. Then
//!
//! z' = R^T f(t, R z) - Omega e_z x z,    dz'/dz = R^T J(t, R z) R - Omega [e_z x],
//!
//! which is the same ODE in other variables (no approximation): the velocities are still inertial
//! velocities, only expressed in turning axes, so the model and its invariants are untouched. A chain at
//! its radial relative equilibrium is a fixed point of z' (the test `val_chain_rotating_*` checks this to
//! round-off), and its Jacobian is constant in time. The error norm is not quite the same: its absolute
//! part is (the three components of a point's position, and of its velocity, have equal absolute
//! tolerances, and a rotation keeps their sum of squares), but its relative part rtol |y_i| follows the
//! components, and in turning axes the along-track components of a hanging chain stay small. So the
//! turning axes can take more steps at the same tolerance (measured in `validation/CHAIN.md`, "Speed").

use super::forces::{ChainModel, Reference};
use crate::solver::{
    integrate_implicit_with_pattern, Control, Events, ImplicitMethod, Outcome, Settings,
    SolverError, StepView,
};
use std::cell::RefCell;

/// The change of coordinates z = R(t)^T y of a chain state of `n` points: the rotation by `omega t`
/// about Z (rad/s, the reference orbit's rate, [`Reference::turning_rate`]; 0 for
/// [`Reference::Absolute`], where it is the identity). The change of variables is exact at any constant
/// rate and for any forces, so J2 and drag ([`super::environment`]) pass through it, and an elliptic
/// reference ([`Reference::Kepler`]) turns at its mean motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotating {
    /// Rate of the turning axes about Z, rad/s.
    pub omega: f64,
    /// Number of points.
    pub n: usize,
}

impl Rotating {
    /// The turning axes of `reference` for a state of `n` points.
    pub fn new(reference: Reference, n: usize) -> Self {
        Self {
            omega: reference.turning_rate(),
            n,
        }
    }

    /// Apply R(t) (sign +1, to inertial axes) or R(t)^T (sign -1, to turning axes) to every 3-vector
    /// of the points of `x`, in place; the mechanism's components are left as they are.
    fn turn(&self, t: f64, sign: f64, x: &mut [f64]) {
        let (s, c) = (sign * self.omega * t).sin_cos();
        for k in 0..2 * self.n {
            let i = 3 * k;
            let (a, b) = (x[i], x[i + 1]);
            x[i] = c * a - s * b;
            x[i + 1] = s * a + c * b;
        }
    }

    /// The inertial-axes state y = R(t) z of the turning-axes state `z`.
    pub fn to_inertial(&self, t: f64, z: &[f64]) -> Vec<f64> {
        let mut y = z.to_vec();
        self.turn(t, 1.0, &mut y);
        y
    }

    /// The turning-axes state z = R(t)^T y of the inertial-axes state `y`.
    pub fn to_turning(&self, t: f64, y: &[f64]) -> Vec<f64> {
        let mut z = y.to_vec();
        self.turn(t, -1.0, &mut z);
        z
    }

    /// Subtract Omega e_z x x from `out` for every 3-vector of the points of `x`.
    fn minus_omega_cross(&self, x: &[f64], out: &mut [f64]) {
        for k in 0..2 * self.n {
            let i = 3 * k;
            // e_z x (a, b, c) = (-b, a, 0)
            out[i] += self.omega * x[i + 1];
            out[i + 1] -= self.omega * x[i];
        }
    }

    /// Right-hand side in turning axes: z' = R^T f(t, R z) - Omega e_z x z (units of the model's
    /// state rates).
    pub fn rhs(&self, model: &ChainModel<'_>, t: f64, z: &[f64], dz: &mut [f64]) {
        self.rhs_in(model, t, z, dz, &mut vec![0.0; z.len()]);
    }

    /// [`Self::rhs`] with the inertial-axes state built in `y` (of the state's length) instead of a new
    /// vector: the integrators call it at every stage, without allocating.
    pub fn rhs_in(&self, model: &ChainModel<'_>, t: f64, z: &[f64], dz: &mut [f64], y: &mut [f64]) {
        y.copy_from_slice(z);
        self.turn(t, 1.0, y);
        model.rhs(t, y, dz);
        self.turn(t, -1.0, dz);
        self.minus_omega_cross(z, dz);
    }

    /// Jacobian-vector product in turning axes: (R^T J(t, R z) R - Omega [e_z x]) u.
    pub fn jvp(&self, model: &ChainModel<'_>, t: f64, z: &[f64], u: &[f64], out: &mut [f64]) {
        let len = z.len();
        self.jvp_in(
            model,
            t,
            z,
            u,
            out,
            (&mut vec![0.0; len], &mut vec![0.0; len]),
        );
    }

    /// [`Self::jvp`] with R z and R u built in the two vectors of `scratch` (of the state's length),
    /// without allocating.
    pub fn jvp_in(
        &self,
        model: &ChainModel<'_>,
        t: f64,
        z: &[f64],
        u: &[f64],
        out: &mut [f64],
        (y, ru): (&mut [f64], &mut [f64]),
    ) {
        y.copy_from_slice(z);
        self.turn(t, 1.0, y);
        ru.copy_from_slice(u);
        self.turn(t, 1.0, ru);
        model.jvp(t, y, ru, out);
        self.turn(t, -1.0, out);
        self.minus_omega_cross(u, out);
    }

    /// The Jacobian's pattern in turning axes: the model's (its 3x3 blocks are full, or the identity,
    /// which R^T . R keeps) with the x-y couplings of -Omega [e_z x] of each point's position and
    /// velocity added; row-major, without duplicates.
    pub fn jacobian_pattern(&self, model: &ChainModel<'_>) -> Vec<(usize, usize)> {
        let mut nz = model.jacobian_pattern();
        if self.omega != 0.0 {
            for k in 0..2 * self.n {
                let i = 3 * k;
                nz.extend([(i, i + 1), (i + 1, i)]);
            }
            nz.sort_unstable();
            nz.dedup();
        }
        nz
    }
}

/// Integrate `model` with an implicit method in turning axes ([`Rotating`]), with the known Jacobian
/// pattern: the same arguments and results as [`integrate_implicit_with_pattern`] for the model's own
/// right-hand side, all in inertial axes (the initial state, the root functions `events` and the
/// observer's states and dense output, the final state and the state of a failure).
#[allow(clippy::too_many_arguments)]
pub fn integrate_implicit_turning<G, O>(
    model: &ChainModel<'_>,
    events: Events<G>,
    y0: &[f64],
    span: (f64, f64),
    settings: &Settings,
    method: ImplicitMethod,
    mut observer: O,
) -> Result<Outcome, SolverError>
where
    G: Fn(f64, &[f64], &mut [f64]),
    O: FnMut(&StepView<'_>) -> Control,
{
    let rot = Rotating::new(model.reference, model.chain.n());
    let Events { roots, count } = events;
    let z0 = rot.to_turning(span.0, y0);
    let pattern = rot.jacobian_pattern(model);
    // scratch states in inertial axes for the right-hand side, the Jacobian-vector product and the
    // root functions (each closure has its own: diffsol may call one from inside another)
    let scratch = || RefCell::new(vec![0.0; y0.len()]);
    let (ys_rhs, ys_jvp, us_jvp, ys_roots) = (scratch(), scratch(), scratch(), scratch());
    let out = integrate_implicit_with_pattern(
        |t, z, dz| rot.rhs_in(model, t, z, dz, &mut ys_rhs.borrow_mut()),
        |t, z, u, jv| {
            let (mut y, mut ru) = (ys_jvp.borrow_mut(), us_jvp.borrow_mut());
            rot.jvp_in(model, t, z, u, jv, (&mut y, &mut ru))
        },
        &pattern,
        Events {
            roots: |t: f64, z: &[f64], g: &mut [f64]| {
                let mut y = ys_roots.borrow_mut();
                y.copy_from_slice(z);
                rot.turn(t, 1.0, &mut y);
                roots(t, &y, g)
            },
            count,
        },
        &z0,
        span,
        settings,
        method,
        |v: &StepView<'_>| {
            let y = rot.to_inertial(v.t, v.y);
            let interp = |tq: f64| -> Result<Vec<f64>, SolverError> {
                Ok(rot.to_inertial(tq, &v.interpolate(tq)?))
            };
            observer(&StepView::new(v.t_prev, v.t, &y, v.root, &interp))
        },
    )
    .map_err(|e| match e {
        SolverError::Failed { t, y, reason } => SolverError::Failed {
            t,
            y: rot.to_inertial(t, &y),
            reason,
        },
        SolverError::NonFinite { t, y } => SolverError::NonFinite {
            t,
            y: rot.to_inertial(t, &y),
        },
        other => other,
    })?;
    Ok(Outcome {
        y: rot.to_inertial(out.t, &out.y),
        ..out
    })
}
