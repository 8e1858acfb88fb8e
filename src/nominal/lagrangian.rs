//! The kinetic energy T_c (eqs. 4-15) and the potential energy Pi (eqs. 16-19) of the nominal model,
//! written once, generic over the scalar, and the Lagrange equations (1) formed from them by automatic
//! differentiation (num-dual), with no use of the closed form (20)-(22).
//!
//! This is the independent check of the hand-written equations in [`super::equations`]: the tests compare
//! the two on random states and parameters to 1e-10 relative.
//!
//! # Kinematics (eqs. 2-6, 8-15)
//! The centre of mass C moves on a circular orbit of radius R_c at rate Omega, with argument of latitude
//! u = Omega t. The orbital axes are x_o (radial, outward), y_o (along-track), z_o (orbit normal). The unit
//! vector along the tether from C toward body 1 is, in orbital axes,
//! e = (cos(theta) cos(beta), sin(theta), cos(theta) sin(beta))
//! (a rotation by beta about y_o, then by theta about the new z axis: the rotation sequence of the paper,
//! whose angular velocities are eq. 11). Body 1 is at R_c + Delta_1 e and body 2 at R_c - Delta_2 e (eq. 3,
//! 5, 6). The tether is inextensible and fixed to body 2: the material at arc distance s from body 2 is at
//! r_2 + s e and moves with velocity v_2 + s de/dt. Its kinetic energy is therefore
//! (1/2) rho L |V_t|^2 + (1/2) J_t |de/dt|^2 with V_t = v_2 + (L/2) de/dt and J_t = rho L^3 / 12: eq. (7),
//! with V_r = dDelta_2/dt directed toward body 2 (eq. 14) and |de/dt|^2 = omega_sy^2 + omega_sz^2 (eq. 15).
//!
//! Velocities are obtained by differentiating the inertial positions with respect to time (a nested dual
//! number along the direction (q', 1) in (q, t)), so eq. (11) is not used here; the tests check eq. (11)
//! against these derivatives.

use super::coefficients::{delta1, delta2, m1, Scalar};
use crate::params::{Orbit, SystemParams};
use nalgebra::{Matrix3, SVector, Vector3};
use num_dual::{gradient, hessian, Dual, Dual2SVec64, DualSVec64};

/// Which gravity potential the Lagrangian uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gravity {
    /// The second-order expansion (18) in Delta_1/R_c, Delta_2/R_c, x/R_c: the potential behind eqs.
    /// (19)-(22). The closed form must agree with this one.
    SecondOrder,
    /// The exact central potential (16)-(17), the tether integral done in closed form. Used to measure the
    /// error of the expansion; the centre of mass is still held on its circular orbit.
    Exact,
}

/// Inertial positions relative to the centre of mass C: body 1, body 2 and the unit vector e (C toward
/// body 1), in the fixed axes OXYZ (m, m, dimensionless).
#[derive(Debug, Clone, Copy)]
pub struct RelativePositions<S> {
    /// r_1 - R_c, m.
    pub r1: [S; 3],
    /// r_2 - R_c, m.
    pub r2: [S; 3],
    /// Unit vector along the tether, from C toward body 1.
    pub e: [S; 3],
}

/// Unit vector from C toward body 1 in orbital axes: (cos(theta) cos(beta), sin(theta), cos(theta) sin(beta)).
pub fn tether_direction_orbital<S: Scalar>(theta: S, beta: S) -> [S; 3] {
    let (st, ct) = theta.sin_cos();
    let (sb, cb) = beta.sin_cos();
    [ct * cb, st, ct * sb]
}

/// Rotate a vector from orbital axes (at argument of latitude u) into the fixed axes OXYZ.
fn orbital_to_inertial<S: Scalar>(u: S, v: [S; 3]) -> [S; 3] {
    let (su, cu) = u.sin_cos();
    [v[0] * cu - v[1] * su, v[0] * su + v[1] * cu, v[2]]
}

/// Positions of body 1, body 2 and the tether direction relative to C, in the fixed axes, for generalized
/// coordinates q = (L, theta, beta) at time t (eqs. 3, 5, 6, with the sin(theta) factors the OCR lost).
pub fn relative_positions<S: Scalar>(
    sys: &SystemParams,
    orbit: &Orbit,
    q: [S; 3],
    t: S,
) -> RelativePositions<S> {
    let u = t * orbit.omega();
    let e = orbital_to_inertial(u, tether_direction_orbital(q[1], q[2]));
    let d1 = delta1(sys, q[0]);
    let d2 = delta2(sys, q[0]);
    RelativePositions {
        r1: [e[0] * d1, e[1] * d1, e[2] * d1],
        r2: [-(e[0] * d2), -(e[1] * d2), -(e[2] * d2)],
        e,
    }
}

/// Position of the centre of mass C in the fixed axes at time t (m): R_c (cos u, sin u, 0), u = Omega t.
pub fn centre_of_mass<S: Scalar>(orbit: &Orbit, t: S) -> [S; 3] {
    let (su, cu) = (t * orbit.omega()).sin_cos();
    [cu * orbit.radius(), su * orbit.radius(), S::zero()]
}

fn dot<S: Scalar>(a: &[S; 3], b: &[S; 3]) -> S {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Velocities (time derivatives of the relative positions in the fixed axes) at (q, q', t): the eps part of
/// the positions evaluated at (q + eps q', t + eps). The `e` field is de/dt (1/s).
pub fn relative_velocities<S: Scalar>(
    sys: &SystemParams,
    orbit: &Orbit,
    q: [S; 3],
    qd: [S; 3],
    t: S,
) -> RelativePositions<S> {
    let qq = [
        Dual::new(q[0], qd[0]),
        Dual::new(q[1], qd[1]),
        Dual::new(q[2], qd[2]),
    ];
    let p = relative_positions(sys, orbit, qq, Dual::new(t, S::one()));
    let eps = |v: [Dual<S>; 3]| [v[0].eps, v[1].eps, v[2].eps];
    RelativePositions {
        r1: eps(p.r1),
        r2: eps(p.r2),
        e: eps(p.e),
    }
}

/// Projections on the tether axes (x_t along e) of the angular velocity of the tether frame relative to the
/// fixed axes, eq. (11) as printed (rad/s): omega_sx = beta' sin(theta) - Omega cos(theta) sin(beta),
/// omega_sy = beta' cos(theta) + Omega sin(theta) sin(beta), omega_sz = theta' + Omega cos(beta).
///
/// Not used by the equations of motion (which differentiate positions instead); kept so that the tests can
/// check eq. (11), and |de/dt|^2 = omega_sy^2 + omega_sz^2 of eq. (15), against the kinematics.
pub fn angular_velocity_eq11(
    theta: f64,
    beta: f64,
    theta_dot: f64,
    beta_dot: f64,
    omega: f64,
) -> [f64; 3] {
    let (st, ct) = theta.sin_cos();
    let (sb, cb) = beta.sin_cos();
    [
        beta_dot * st - omega * ct * sb,
        beta_dot * ct + omega * st * sb,
        theta_dot + omega * cb,
    ]
}

/// Kinetic energy of the motion relative to the centre of mass, T_c - M V_c^2 / 2 (J), eqs. (4), (7), (15):
/// (1/2) m1 |v1|^2 + (1/2) m2 |v2|^2 + (1/2) rho L |V_t|^2 + (1/2) J_t |de/dt|^2.
///
/// The omitted part of T_c is the constant (1/2) M V_c^2 (V_c = Omega R_c) plus a cross term V_c . (total
/// relative momentum), which vanishes identically because C is the centre of mass; [`kinetic_energy_inertial`]
/// keeps both and the tests check the difference. Dropping them keeps the automatic derivatives free of
/// the cancellation of terms of size M V_c |v|.
pub fn kinetic_energy<S: Scalar>(
    sys: &SystemParams,
    orbit: &Orbit,
    q: [S; 3],
    qd: [S; 3],
    t: S,
) -> S {
    let v = relative_velocities(sys, orbit, q, qd, t);
    tether_and_bodies_energy(sys, q[0], &v.r1, &v.r2, &v.e)
}

fn tether_and_bodies_energy<S: Scalar>(
    sys: &SystemParams,
    l: S,
    v1: &[S; 3],
    v2: &[S; 3],
    e_dot: &[S; 3],
) -> S {
    let rho = sys.rho();
    let half_l = l * 0.5;
    let v_t = [
        v2[0] + e_dot[0] * half_l,
        v2[1] + e_dot[1] * half_l,
        v2[2] + e_dot[2] * half_l,
    ];
    let j_t = l * l * l * (rho / 12.0);
    (m1(sys, l) * dot(v1, v1)
        + dot(v2, v2) * sys.m2()
        + l * dot(&v_t, &v_t) * rho
        + j_t * dot(e_dot, e_dot))
        * 0.5
}

/// The full inertial kinetic energy T_c of eq. (4) (J), including the orbital motion of the centre of
/// mass: bodies and tether with their absolute velocities V_c + relative velocity.
pub fn kinetic_energy_inertial<S: Scalar>(
    sys: &SystemParams,
    orbit: &Orbit,
    q: [S; 3],
    qd: [S; 3],
    t: S,
) -> S {
    let v = relative_velocities(sys, orbit, q, qd, t);
    let rc = centre_of_mass(orbit, Dual::new(t, S::one()));
    let vc = [rc[0].eps, rc[1].eps, rc[2].eps];
    let add = |a: [S; 3]| [a[0] + vc[0], a[1] + vc[1], a[2] + vc[2]];
    tether_and_bodies_energy(sys, q[0], &add(v.r1), &add(v.r2), &v.e)
}

/// Potential energy of the system in the central field (J), eqs. (16)-(18), for q = (L, theta, beta).
///
/// Depends only on the radial component c = cos(theta) cos(beta) of e. With [`Gravity::SecondOrder`] each
/// of 1/r_1, 1/r_2 and 1/r_t is expanded to second order in (distance from C)/R_c, as in (18), and the
/// tether integral (17) is done term by term. NOTE: the OCR of (18) drops the 1/R_c on Delta_1, Delta_2, x
/// inside the brackets (ERRATA E2).
pub fn potential<S: Scalar>(sys: &SystemParams, orbit: &Orbit, q: [S; 3], gravity: Gravity) -> S {
    let k = orbit.mu();
    let r = orbit.radius();
    let c = q[1].cos() * q[2].cos();
    let d1 = delta1(sys, q[0]);
    let d2 = delta2(sys, q[0]);
    let m1 = m1(sys, q[0]);
    let rho = sys.rho();
    match gravity {
        Gravity::SecondOrder => {
            let p2 = c * c * 3.0 - 1.0;
            let e1 = d1 / r;
            let e2 = d2 / r;
            let pi1 = -(m1 * (-(e1 * c) + e1 * e1 * p2 * 0.5 + 1.0)) * (k / r);
            let pi2 = -((e2 * c + e2 * e2 * p2 * 0.5 + 1.0) * (k * sys.m2() / r));
            // integral over x from -Delta_1 to Delta_2 of 1 + (x/R) c + (1/2)(x/R)^2 (3c^2 - 1)
            let integral = (d1 + d2)
                + c * (d2 * d2 - d1 * d1) / (2.0 * r)
                + p2 * (d2 * d2 * d2 + d1 * d1 * d1) / (6.0 * r * r);
            let pit = -(integral * (k * rho / r));
            pi1 + pi2 + pit
        }
        Gravity::Exact => {
            // Each term is written as its monopole plus a perturbation computed without cancellation,
            // 1/r - 1/R = -(r^2 - R^2) / (R r (R + r)); the monopoles add up to the constant -K M / R.
            // r_1^2 - R^2 = Delta_1^2 + 2 Delta_1 R c,  r_2^2 - R^2 = Delta_2^2 - 2 Delta_2 R c (eq. 16).
            let pert = |s2_minus: S| {
                let r_s = (s2_minus + r * r).sqrt();
                -(s2_minus / ((r_s + r) * r_s * r))
            };
            let p1 = pert(d1 * d1 + d1 * c * (2.0 * r));
            let p2 = pert(d2 * d2 - d2 * c * (2.0 * r));
            // eq. (17) with x from -Delta_1 (body 1) to Delta_2 (body 2), r(x)^2 = R^2 + x^2 - 2 x R c, by
            // Gauss-Legendre quadrature of the smooth perturbation (error ~ (L/R)^(2n), n = 12 nodes).
            let (nodes, weights) = gauss_legendre_12();
            let half = (d1 + d2) * 0.5;
            let mid = (d2 - d1) * 0.5;
            let mut integral = S::zero();
            for (xi, wi) in nodes.iter().zip(weights.iter()) {
                let x = half * *xi + mid;
                integral += pert(x * x - x * c * (2.0 * r)) * *wi;
            }
            integral *= half;
            -(m1 * p1 + p2 * sys.m2() + integral * rho) * k - k * sys.total_mass() / r
        }
    }
}

/// Nodes and weights of the 12-point Gauss-Legendre rule on [-1, 1], computed once by Newton's method on
/// the Legendre polynomial P_12 (nodes to machine precision).
fn gauss_legendre_12() -> &'static ([f64; 12], [f64; 12]) {
    static RULE: std::sync::OnceLock<([f64; 12], [f64; 12])> = std::sync::OnceLock::new();
    RULE.get_or_init(gauss_legendre::<12>)
}

/// n-point Gauss-Legendre rule on [-1, 1].
pub fn gauss_legendre<const N: usize>() -> ([f64; N], [f64; N]) {
    let mut x = [0.0; N];
    let mut w = [0.0; N];
    let n = N as f64;
    for i in 0..N {
        // Chebyshev-like initial guess, then Newton on P_n
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=N {
                let kf = k as f64;
                let p2 = ((2.0 * kf - 1.0) * z * p1 - (kf - 1.0) * p0) / kf;
                p0 = p1;
                p1 = p2;
            }
            dp = n * (z * p1 - p0) / (z * z - 1.0);
            let dz = p1 / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
    (x, w)
}

/// Generalized accelerations (L'', theta'', beta'') from the Lagrange equations (1), formed by automatic
/// differentiation of [`kinetic_energy`] and [`potential`], with the nominal tension `f_n` (N) as the
/// non-potential generalized force Q_L = -F_n (work on delta L only), Q_theta = Q_beta = 0.
///
/// `y = (L, L', theta, theta', beta, beta')` in m, m/s, rad, rad/s; `t` in s (the result does not depend on
/// it; it enters through the rotation of the orbital axes). Returns `None` where the mass matrix is
/// singular (L = 0, or cos(theta) = 0 where beta is not defined).
///
/// With z = (q, q', t): d/dt dT/dq'_i = sum_j (d2T/dq'_i dq'_j q''_j + d2T/dq'_i dq_j q'_j) + d2T/dq'_i dt,
/// so q'' solves A q'' = dT/dq - B q' - d2T/dq' dt - dPi/dq + Q with A = d2T/dq'^2, B = d2T/dq' dq.
pub fn accelerations_lagrange(
    sys: &SystemParams,
    orbit: &Orbit,
    y: &[f64; 6],
    t: f64,
    f_n: f64,
    gravity: Gravity,
) -> Option<[f64; 3]> {
    let z = SVector::<f64, 7>::from([y[0], y[2], y[4], y[1], y[3], y[5], t]);
    let (_, g, h) = hessian(
        |z: SVector<Dual2SVec64<7>, 7>| {
            kinetic_energy(sys, orbit, [z[0], z[1], z[2]], [z[3], z[4], z[5]], z[6])
        },
        &z,
    );
    let q = Vector3::new(y[0], y[2], y[4]);
    let qd = Vector3::new(y[1], y[3], y[5]);
    let (_, dpi) = gradient(
        |q: SVector<DualSVec64<3>, 3>| potential(sys, orbit, [q[0], q[1], q[2]], gravity),
        &q,
    );
    let a = Matrix3::from_fn(|i, j| h[(3 + i, 3 + j)]);
    let b = Matrix3::from_fn(|i, j| h[(3 + i, j)]);
    let dt = Vector3::from_fn(|i, _| h[(3 + i, 6)]);
    let dtdq = Vector3::new(g[0], g[1], g[2]);
    let forces = Vector3::new(-f_n, 0.0, 0.0);
    let rhs = dtdq - b * qd - dt - dpi + forces;
    let sol = a.lu().solve(&rhs)?;
    if sol.iter().all(|v| v.is_finite()) {
        Some([sol[0], sol[1], sol[2]])
    } else {
        None
    }
}

/// The nominal model with the inertia of the braking mechanism: the generalized accelerations
/// (L'', theta'', beta'') and the tension T (N) when the brake force `f` (N) acts on a mechanism of
/// equivalent mass `m_i` (kg) that pays out the tether rigidly (V_l = L').
///
/// The mechanism's equation (29), m_i dV_l/dt = T - F, with dV_l/dt = L'' gives T = F + m_i L'': the
/// tension the Lagrange equations (1) see is the brake force plus the mechanism's inertial force. Since
/// the accelerations of [`accelerations_lagrange`] are affine in its generalized force, L'' = A + K T,
/// T is solved exactly: T = (F + m_i A) / (1 - m_i K) (K < 0: the tension slows the release, so the
/// denominator exceeds 1). This is the rigid, stiff-link limit of the chain model with its mechanism
/// (`crate::chain`), which the nominal model with T = F (m_i = 0) is not: the difference is m_i L''.
///
/// `y`, `t` and `gravity` as in [`accelerations_lagrange`]; returns `None` where it does, or where
/// `m_i` is negative or not finite.
pub fn accelerations_with_mechanism(
    sys: &SystemParams,
    orbit: &Orbit,
    y: &[f64; 6],
    t: f64,
    f: f64,
    m_i: f64,
    gravity: Gravity,
) -> Option<(f64, [f64; 3])> {
    if !(m_i.is_finite() && m_i >= 0.0) {
        return None;
    }
    let a0 = accelerations_lagrange(sys, orbit, y, t, 0.0, gravity)?;
    let a1 = accelerations_lagrange(sys, orbit, y, t, 1.0, gravity)?;
    let k = a1[0] - a0[0];
    let tension = (f + m_i * a0[0]) / (1.0 - m_i * k);
    let q = [0, 1, 2].map(|i| a0[i] + (a1[i] - a0[i]) * tension);
    Some((tension, q))
}
