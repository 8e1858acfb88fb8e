//! A linearly implicit (Rosenbrock) integrator written for the chain: one factorization of a
//! block-tridiagonal matrix per step, one back-substitution per stage, an embedded error estimate that
//! does not see the axial waves the step does not resolve, events located on the dense output, and a
//! step size that survives insertions and mechanism switches.
//!
//! # Why
//! The chain's undamped axial modes (2 sqrt(c / rho) / segment, 11.9 rad/s at 1 km segments, and much
//! higher for the short first link after an insertion) bound every explicit method's step, and the
//! implicit methods of [`crate::solver`] restart at each of the insertions and mechanism switches and
//! then resolve the waves the restart excites (`validation/CHAIN.md`). Here an L-stable method whose
//! embedded method is L-stable too damps the waves that a step does not resolve, and its error estimate
//! R(z) - R^(z) tends to zero for them: the step is set by the slower dynamics (deployment, libration,
//! lateral motion, the reel's transients). A tether damped by its material would be another model; the
//! model here stays the undamped one of the paper, and the method's effect on the paper's measures is
//! measured against a tight explicit reference (`validation/CHAIN.md`, "Speed: the linearly implicit
//! method").
//!
//! # The scheme
//! An s-stage Rosenbrock method in the form of Hairer & Wanner (Solving ODEs II, 2nd ed., sec. IV.7, eq.
//! 7.25), with u_i = sum_j gamma_ij k_j and the time derivative f_t of the right-hand side:
//! ```text
//! (I / (h gamma) - J) u_i = f(t + alpha_i h, y + sum_{j<i} a_ij u_j) + sum_{j<i} (c_ij / h) u_j
//!                            + gamma_i h f_t
//! y_new = y + sum_i m_i u_i,        err = sum_i (m_i - m^_i) u_i
//! ```
//! with A = (alpha_ij) Gamma^{-1}, C = diag(1/gamma) - Gamma^{-1}, m = b Gamma^{-1}, gamma_i =
//! sum_{j<=i} gamma_ij, computed in [`Tableau::new`] from the published alpha_ij, gamma_ij, b, b^.
//!
//! - [`RosenbrockMethod::Rodas3`], the default: RODAS3 of Sandu, Verwer, Blom, Spee, Carmichael &
//!   Potra, "Benchmarking stiff ODE solvers for atmospheric chemistry problems II: Rosenbrock solvers"
//!   (Atmospheric Environment 31, 1997, 3459-3472): 4 stages, order 3, the method and its embedded
//!   order-2 method both
//!   stiffly accurate (R(inf) = R^(inf) = 0), gamma = 1/2. A Rosenbrock method: it needs the exact
//!   Jacobian and f_t, which are supplied.
//! - [`RosenbrockMethod::Ros34Pw2`]: ROS34PW2 of Rang & Angermann (BIT Numer. Math. 45, 2005, 761-787):
//!   4 stages, order 3 (also as a W-method), stiffly accurate and L-stable, but its embedded method has
//!   R^(inf) = 0.48, so its estimate keeps seeing unresolved axial waves; kept for comparison.
//! - [`RosenbrockMethod::Rodas4`]: RODAS4 of Hairer & Wanner (Solving ODEs II, 2nd ed., 1996, sec. VI.4,
//!   the code rodas.f): 6 stages, order 4, embedded order 3, both stiffly accurate, gamma = 1/4; entered
//!   in the u-form as rodas.f prints it ([`Tableau::from_u_form`]). Measured on the paper cases against
//!   RODAS3 (`validation/CHAIN.md`, "Fourth pass"): at the same tolerance 35-47 % fewer steps at 3 km,
//!   none fewer at 1 km ideal (there the steps follow the short first link's snaps), at 1.6-1.9 times
//!   the cost per step: 7-15 % fewer instructions on the -20 deg cases and the relay, 23-55 % more on
//!   the ideal ones; a choice, not the fast default.
//!
//! The order conditions of the three tableaus (up to order 3, and all eight of order 4 for RODAS4) are
//! checked in `tests/val_chain_rosenbrock.rs`.
//!
//! # Axes
//! [`Axes::Turning`] (the default of the simulation) integrates in axes turning with the reference
//! orbit, z = R(t)^T y ([`super::rotating`]): there gravity does not depend on t (the reference point is
//! fixed at (radius, 0, 0)), a hanging chain is nearly at rest, and f_t comes from the brake's program
//! alone (a forward difference of F in t). The Jacobian includes the turning axes' -Omega [e_z x] term
//! exactly. Measured on the 3 km paper case (ideal separation, rtol 1e-5): 5.3k steps and an end-body
//! error of 6.7 m after the first 3 km in turning axes, 9.4k steps and 23 m in inertial axes
//! (ROS34PW2; `validation/CHAIN.md`).
//!
//! # The linear system
//! Undamped links make the accelerations independent of the velocities, so the stage system of the
//! state (positions q, velocities v of every point, l, V_l, W_brake, W_rest) reduces to the positions and
//! l. With tau = h gamma, P = I / tau + Omega [e_z x] (Omega = 0 in inertial axes) and the right-hand side
//! r = (r_q, r_v, r_l, r_V, r_W):
//! ```text
//! (M P^2 - K) u_q - (df/dl) u_l = M (r_v + P r_q)                  (3 n rows, block tridiagonal)
//! w . u_q + s u_l = m_i r_V + (m_i / tau + F_V) r_l                (the mechanism's row, releasing)
//! u_v = P u_q - r_q,   u_V = u_l / tau - r_l,   u_W = tau (r_W + J_W u)
//! ```
//! K is the stiffness matrix dF/dq of the links and of gravity (3 x 3 blocks; each link couples its two
//! points), df/dl the dependence of the first link's force on the released length (through its rest
//! length), and the mechanism's row holds its coupling to points 0 and 1 and
//! s = m_i / tau^2 + F_V / tau + c d_0 / l_0^2 + F_l. The bordered system is solved by block Thomas
//! elimination ([`super::blocktri`]) and the Schur complement of the border (one extra
//! back-substitution per factorization). The rows J_W of the two work integrals are exact too: with them
//! the brake's work is integrated as consistently as the state (energy balance residual 2e-2 J at rtol
//! 1e-5 on the 3 km case, against 1.6 J with the work integrals by the trapezoidal rule at the step ends;
//! with zero rows, ROS34PW2 in inertial axes overestimated the brake's work by 10 %, 8e2 J). Cost per step: one Jacobian and factorization, O(n), and s right-hand
//! sides and back-substitutions, O(n) each.
//!
//! # The links' one-sided law
//! A link pulls only when taut. Within a step each link's status (taut or slack) is frozen at its value
//! at the step's start, with the linear law extended into compression for a taut link, so that the
//! stages see a smooth right-hand side; the internal stages of a linearly implicit method are poor
//! approximations of the stiff stretch (measured on the 3 km case: a stage strain of -1.9e-5 where the
//! solution's is +2.8e-6), and a stage that made the link slack turned the error estimate into noise and
//! the step size into a fifth. A change of status at the step's end is an event: located on the dense
//! output like the root functions, the step is cut there and the integration goes on with the new
//! status.
//!
//! # Error control, events and output
//! The error estimate is measured in the weighted RMS norm of [`crate::solver`] (weights atol_i +
//! rtol max(|y_i|, |y_new_i|)). The step size follows h_new = h min(5, max(0.2, 0.9 err^(-1/3))), with
//! no increase right after a rejection. The dense output is cubic Hermite from the states and rates at
//! both ends of the step (the rate at the end is the next step's first stage, so it costs nothing). Root
//! functions are watched for sign changes at the step ends and located on the dense output by the
//! Illinois method to 1e-13 max(1, |t|) s; the integration stops at the first instant where the function
//! has its new sign, as [`crate::solver::integrate`] does. Steps land on the given breakpoints (where the
//! brake's force is not smooth in t), the stages at the end evaluated at the left limit. The step size
//! in use is returned through `h` so that the next integration (after an insertion or a mechanism
//! switch, where the state's dimension or the right-hand side changes) starts from it instead of a cold
//! start: the method is one-step, so the step size is its whole history.
//!
//! Damped links (`ChainParams::damping` > 0) make the accelerations depend on the velocities and are
//! refused with an error (use the implicit methods of [`crate::solver`]); so are J2 and drag
//! ([`super::environment`]: drag depends on the velocities too, and the exact Jacobian here is the
//! central field's). An elliptic reference ([`Reference::Kepler`]) is integrated in inertial axes with
//! f_t by differences (only a circular reference is fixed in turning axes).

use super::blocktri::BlockTridiagonal;
use super::forces::{ChainModel, Mechanism, Reference};
use super::idx_l;
use crate::numerics::{clip_step, ClippedStep};
use crate::solver::{Control, Events, Outcome, SolverError, StepView, StopReason, Tolerances};
use nalgebra::{Matrix3, Vector3};

/// Largest number of stages of the tableaus here.
pub const MAX_STAGES: usize = 6;

/// The Rosenbrock methods available ([`Tableau::of`] gives the coefficients; sources in the module
/// documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RosenbrockMethod {
    /// RODAS3 (Sandu et al. 1997): 4 stages, order 3, embedded order 2, both stiffly accurate.
    Rodas3,
    /// ROS34PW2 (Rang & Angermann 2005): 4 stages, order 3, stiffly accurate, L-stable, embedded order
    /// 2 with R^(inf) = 0.48.
    Ros34Pw2,
    /// RODAS4 (Hairer & Wanner 1996): 6 stages, order 4, embedded order 3, both stiffly accurate.
    Rodas4,
}

/// The axes in which [`integrate_rosenbrock`] integrates (its inputs and results are always in the
/// model's inertial axes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axes {
    /// The model's geocentric inertial axes; f_t by a forward difference of the whole right-hand side.
    Inertial,
    /// Axes turning with the reference orbit, z = R(t)^T y (module documentation).
    Turning,
}

/// The coefficients of a Rosenbrock method in the published (alpha, gamma, b, b^) form and the derived
/// coefficients of the u-form used here (module documentation). Arrays are padded with zeros to
/// [`MAX_STAGES`].
#[derive(Debug, Clone, PartialEq)]
pub struct Tableau {
    /// Number of stages s.
    pub stages: usize,
    /// Diagonal gamma of Gamma (the same for every stage).
    pub gamma: f64,
    /// alpha_ij (i > j), the stage arguments.
    pub alpha: [[f64; MAX_STAGES]; MAX_STAGES],
    /// gamma_ij (i > j), the Jacobian's couplings.
    pub gamma_ij: [[f64; MAX_STAGES]; MAX_STAGES],
    /// Weights b of the method.
    pub b: [f64; MAX_STAGES],
    /// Weights b^ of the embedded method.
    pub b_hat: [f64; MAX_STAGES],
    /// Order of the method.
    pub order: usize,
    /// Order of the embedded method.
    pub embedded_order: usize,
    /// a_ij of the u-form, (alpha_ij) Gamma^{-1}.
    pub a: [[f64; MAX_STAGES]; MAX_STAGES],
    /// c_ij of the u-form, diag(1/gamma) - Gamma^{-1} (below the diagonal).
    pub c: [[f64; MAX_STAGES]; MAX_STAGES],
    /// m = b Gamma^{-1}.
    pub m: [f64; MAX_STAGES],
    /// m - m^ (m^ = b^ Gamma^{-1}): the error estimate's weights.
    pub e: [f64; MAX_STAGES],
    /// Stage times alpha_i = sum_j alpha_ij, fractions of the step.
    pub t: [f64; MAX_STAGES],
    /// gamma_i = sum_{j <= i} gamma_ij (diagonal included): the weights of h f_t.
    pub gamma_sum: [f64; MAX_STAGES],
    /// Whether stage i evaluates f at the step's start point (alpha_i = 0 and a_ij = 0 for all j), so
    /// that the first stage's rates serve again (RODAS3's second stage).
    pub same_point: [bool; MAX_STAGES],
}

/// The inverse of the lower triangular s x s matrix `l` (the leading block of the array), by forward
/// substitution column by column.
fn lower_inverse(l: &[[f64; MAX_STAGES]; MAX_STAGES], s: usize) -> [[f64; MAX_STAGES]; MAX_STAGES] {
    let mut inv = [[0.0; MAX_STAGES]; MAX_STAGES];
    #[allow(clippy::needless_range_loop)] // forward substitution, column by column
    for col in 0..s {
        for i in col..s {
            let mut acc = if i == col { 1.0 } else { 0.0 };
            for k in col..i {
                acc -= l[i][k] * inv[k][col];
            }
            inv[i][col] = acc / l[i][i];
        }
    }
    inv
}

impl Tableau {
    /// Derive the u-form from the published coefficients.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        stages: usize,
        gamma: f64,
        alpha: [[f64; MAX_STAGES]; MAX_STAGES],
        gamma_ij: [[f64; MAX_STAGES]; MAX_STAGES],
        b: [f64; MAX_STAGES],
        b_hat: [f64; MAX_STAGES],
        order: usize,
        embedded_order: usize,
    ) -> Self {
        let s = stages;
        // Gamma (lower triangular, diagonal gamma) and its inverse
        let mut g = [[0.0; MAX_STAGES]; MAX_STAGES];
        for i in 0..s {
            g[i][..i].copy_from_slice(&gamma_ij[i][..i]);
            g[i][i] = gamma;
        }
        let gi = lower_inverse(&g, s);
        let mut a = [[0.0; MAX_STAGES]; MAX_STAGES];
        let mut c = [[0.0; MAX_STAGES]; MAX_STAGES];
        let mut t = [0.0; MAX_STAGES];
        let mut gamma_sum = [0.0; MAX_STAGES];
        for i in 0..s {
            for j in 0..i {
                a[i][j] = (j..i).map(|k| alpha[i][k] * gi[k][j]).sum();
                c[i][j] = -gi[i][j];
                t[i] += alpha[i][j];
            }
            gamma_sum[i] = gamma + gamma_ij[i][..i].iter().sum::<f64>();
        }
        let mut same_point = [false; MAX_STAGES];
        for i in 0..s {
            same_point[i] = t[i] == 0.0 && a[i][..i].iter().all(|&x| x == 0.0);
        }
        let mut m = [0.0; MAX_STAGES];
        let mut e = [0.0; MAX_STAGES];
        for j in 0..s {
            m[j] = (j..s).map(|i| b[i] * gi[i][j]).sum();
            let mh: f64 = (j..s).map(|i| b_hat[i] * gi[i][j]).sum();
            e[j] = m[j] - mh;
        }
        Self {
            stages,
            gamma,
            alpha,
            gamma_ij,
            b,
            b_hat,
            order,
            embedded_order,
            a,
            c,
            m,
            e,
            t,
            gamma_sum,
            same_point,
        }
    }

    /// Derive the published form from the u-form as Hairer & Wanner print it (rodas.f): `a`, `c` (below
    /// the diagonal), `m`, the error weights `e` and gamma; the published (alpha, gamma_ij, b, b^) follow
    /// from Gamma^{-1} = diag(1/gamma) - C, alpha = A Gamma, b = m Gamma, b^ = (m - e) Gamma, and with them
    /// every derived coefficient of [`Tableau::new`] (the stage times and the weights of f_t come out
    /// of the published form, so that a test can hold them against the printed c_i and d_i).
    #[allow(clippy::too_many_arguments)]
    pub fn from_u_form(
        stages: usize,
        gamma: f64,
        a: [[f64; MAX_STAGES]; MAX_STAGES],
        c: [[f64; MAX_STAGES]; MAX_STAGES],
        m: [f64; MAX_STAGES],
        e: [f64; MAX_STAGES],
        order: usize,
        embedded_order: usize,
    ) -> Self {
        let s = stages;
        // Gamma^{-1} (lower triangular) and Gamma
        let mut gi = [[0.0; MAX_STAGES]; MAX_STAGES];
        for i in 0..s {
            for j in 0..i {
                gi[i][j] = -c[i][j];
            }
            gi[i][i] = 1.0 / gamma;
        }
        let g = lower_inverse(&gi, s);
        let mut alpha = [[0.0; MAX_STAGES]; MAX_STAGES];
        let mut gamma_ij = [[0.0; MAX_STAGES]; MAX_STAGES];
        for i in 0..s {
            for j in 0..i {
                alpha[i][j] = (j..i).map(|k| a[i][k] * g[k][j]).sum();
                gamma_ij[i][j] = g[i][j];
            }
        }
        let mut b = [0.0; MAX_STAGES];
        let mut b_hat = [0.0; MAX_STAGES];
        for j in 0..s {
            b[j] = (j..s).map(|i| m[i] * g[i][j]).sum();
            b_hat[j] = (j..s).map(|i| (m[i] - e[i]) * g[i][j]).sum();
        }
        Self::new(
            stages,
            gamma,
            alpha,
            gamma_ij,
            b,
            b_hat,
            order,
            embedded_order,
        )
    }

    /// The tableau of `method`, coefficients as published (sources in the module documentation; those
    /// of ROS34PW2 with the 20 digits of the paper, which f64 rounds).
    #[allow(clippy::excessive_precision)]
    pub fn of(method: RosenbrockMethod) -> Self {
        // the 4-stage tableaus padded to MAX_STAGES with zeros
        fn m4(x: [[f64; 4]; 4]) -> [[f64; MAX_STAGES]; MAX_STAGES] {
            let mut out = [[0.0; MAX_STAGES]; MAX_STAGES];
            for (o, r) in out.iter_mut().zip(x) {
                o[..4].copy_from_slice(&r);
            }
            out
        }
        fn v4(x: [f64; 4]) -> [f64; MAX_STAGES] {
            let mut out = [0.0; MAX_STAGES];
            out[..4].copy_from_slice(&x);
            out
        }
        match method {
            RosenbrockMethod::Rodas3 => Self::new(
                4,
                0.5,
                m4([
                    [0.0; 4],
                    [0.0; 4],
                    [1.0, 0.0, 0.0, 0.0],
                    [0.75, -0.25, 0.5, 0.0],
                ]),
                m4([
                    [0.0; 4],
                    [1.0, 0.0, 0.0, 0.0],
                    [-0.25, -0.25, 0.0, 0.0],
                    [1.0 / 12.0, 1.0 / 12.0, -2.0 / 3.0, 0.0],
                ]),
                v4([5.0 / 6.0, -1.0 / 6.0, -1.0 / 6.0, 0.5]),
                v4([0.75, -0.25, 0.5, 0.0]),
                3,
                2,
            ),
            RosenbrockMethod::Ros34Pw2 => Self::new(
                4,
                0.435_866_521_508_458_999_4,
                m4([
                    [0.0; 4],
                    [0.871_733_043_016_918_007_77, 0.0, 0.0, 0.0],
                    [
                        0.844_570_600_153_694_231_67,
                        -0.112_990_642_364_841_855_60,
                        0.0,
                        0.0,
                    ],
                    [0.0, 0.0, 1.0, 0.0],
                ]),
                m4([
                    [0.0; 4],
                    [-0.871_733_043_016_918_007_77, 0.0, 0.0, 0.0],
                    [
                        -0.903_380_570_130_440_828_45,
                        0.054_180_672_388_095_326_679,
                        0.0,
                        0.0,
                    ],
                    [
                        0.242_123_807_060_953_465_92,
                        -1.223_250_583_904_514_729_7,
                        0.545_260_255_335_102_149_25,
                        0.0,
                    ],
                ]),
                v4([
                    0.242_123_807_060_953_465_92,
                    -1.223_250_583_904_514_729_7,
                    1.545_260_255_335_102_029_3,
                    0.435_866_521_508_458_999_4,
                ]),
                v4([
                    0.378_109_031_458_193_690_83,
                    -0.096_042_292_212_423_178_565,
                    0.5,
                    0.217_933_260_754_229_499_7,
                ]),
                3,
                2,
            ),
            RosenbrockMethod::Rodas4 => {
                // u-form as printed in rodas.f (Hairer & Wanner), METH = 1: the sixth stage's
                // argument is the embedded solution, the solution less its last increment u_6 (the
                // error estimate), so both are stiffly accurate
                let mut a = [[0.0; MAX_STAGES]; MAX_STAGES];
                let mut c = [[0.0; MAX_STAGES]; MAX_STAGES];
                a[1][0] = 1.544;
                a[2][..2].copy_from_slice(&[0.946_678_528_081_582_6, 0.255_701_169_898_328_4]);
                a[3][..3].copy_from_slice(&[
                    3.314_825_187_068_521,
                    2.896_124_015_972_201,
                    0.998_641_913_997_781_7,
                ]);
                a[4][..4].copy_from_slice(&[
                    1.221_224_509_226_641,
                    6.019_134_481_288_629,
                    12.537_083_329_320_87,
                    -0.687_886_036_105_895,
                ]);
                let a5 = a[4];
                a[5][..4].copy_from_slice(&a5[..4]);
                a[5][4] = 1.0;
                c[1][0] = -5.668_8;
                c[2][..2].copy_from_slice(&[-2.430_093_356_833_875, -0.206_359_915_709_191_5]);
                c[3][..3].copy_from_slice(&[
                    -0.107_352_905_815_137_5,
                    -9.594_562_251_023_355,
                    -20.470_286_148_096_16,
                ]);
                c[4][..4].copy_from_slice(&[
                    7.496_443_313_967_647,
                    -10.246_804_314_643_52,
                    -33.999_903_528_199_05,
                    11.708_908_932_061_6,
                ]);
                c[5][..5].copy_from_slice(&[
                    8.083_246_795_921_522,
                    -7.981_132_988_064_893,
                    -31.521_594_328_743_71,
                    16.319_305_431_231_36,
                    -6.058_818_238_834_054,
                ]);
                let mut m = [0.0; MAX_STAGES];
                m[..4].copy_from_slice(&a5[..4]);
                m[4] = 1.0;
                m[5] = 1.0;
                let mut e = [0.0; MAX_STAGES];
                e[5] = 1.0;
                Self::from_u_form(6, 0.25, a, c, m, e, 4, 3)
            }
        }
    }

    /// The stability function R(z) = 1 + z b^T (I - z B)^{-1} 1 of the method (`embedded` false) or of
    /// the embedded method, with B = (alpha_ij + gamma_ij) and gamma on the diagonal, at z = x + i y
    /// (returned as (re, im)).
    pub fn stability(&self, z: (f64, f64), embedded: bool) -> (f64, f64) {
        let s = self.stages;
        let w = if embedded { &self.b_hat } else { &self.b };
        let mul = |a: (f64, f64), b: (f64, f64)| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
        let div = |a: (f64, f64), b: (f64, f64)| {
            let d = b.0 * b.0 + b.1 * b.1;
            ((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
        };
        let mut x = [(0.0, 0.0); MAX_STAGES];
        for i in 0..s {
            let mut acc = (1.0, 0.0);
            for (j, xj) in x[..i].iter().enumerate() {
                let bij = self.alpha[i][j] + self.gamma_ij[i][j];
                let p = mul(z, *xj);
                acc = (acc.0 + bij * p.0, acc.1 + bij * p.1);
            }
            x[i] = div(acc, (1.0 - self.gamma * z.0, -self.gamma * z.1));
        }
        let mut sum = (0.0, 0.0);
        for i in 0..s {
            sum = (sum.0 + w[i] * x[i].0, sum.1 + w[i] * x[i].1);
        }
        let zs = mul(z, sum);
        (1.0 + zs.0, zs.1)
    }
}

/// Settings of [`integrate_rosenbrock`].
#[derive(Debug, Clone, PartialEq)]
pub struct RosenbrockSettings {
    /// The method.
    pub method: RosenbrockMethod,
    /// Error tolerances (one absolute tolerance per state component, or one for all).
    pub tol: Tolerances,
    /// The integration axes.
    pub axes: Axes,
    /// First step, s, when the caller has none (`h` <= 0 in [`integrate_rosenbrock`]).
    pub h0: f64,
    /// Largest step, s.
    pub h_max: f64,
    /// Largest number of accepted steps.
    pub max_steps: usize,
    /// Times (s, ascending) at which steps must end (where the forces are not smooth in t).
    pub breakpoints: Vec<f64>,
}

/// Counters of one integration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RosenbrockStats {
    /// Accepted steps (including those cut at a link's change of status).
    pub accepted: usize,
    /// Rejected steps (error test, a non-finite trial or a singular stage matrix).
    pub rejected: usize,
    /// Steps cut at a link's change of status (taut to slack or back).
    pub link_events: usize,
}

/// The integration axes of one integration: the rate of the turning axes and where the reference point
/// is.
#[derive(Debug, Clone)]
struct Frame {
    /// Rate of the axes, rad/s (0: inertial axes).
    omega: f64,
    /// The reference point in turning axes (fixed), if turning.
    fixed_ref: Option<[f64; 3]>,
    /// Number of points.
    n: usize,
    /// The last angle turned by and its sine and cosine (the same instant is turned several times).
    last: std::cell::Cell<(f64, f64, f64)>,
}

impl Frame {
    fn new(model: &ChainModel, axes: Axes) -> Self {
        let n = model.chain.n();
        match (axes, model.reference) {
            (Axes::Turning, Reference::Circular { radius, omega }) => Self {
                omega,
                fixed_ref: Some([radius, 0.0, 0.0]),
                n,
                last: std::cell::Cell::new((0.0, 0.0, 1.0)),
            },
            _ => Self {
                omega: 0.0,
                fixed_ref: None,
                n,
                last: std::cell::Cell::new((0.0, 0.0, 1.0)),
            },
        }
    }

    /// Position of the reference point in the integration axes at time t, m.
    fn r_ref(&self, model: &ChainModel, t: f64) -> [f64; 3] {
        self.fixed_ref.unwrap_or_else(|| model.reference.at(t).0)
    }

    /// Whether gravity in these axes is independent of t (turning axes, or an absolute reference).
    fn autonomous_gravity(&self, model: &ChainModel) -> bool {
        self.fixed_ref.is_some() || matches!(model.reference, Reference::Absolute)
    }

    /// Turn every point's 3-vectors of `x` by the angle sign * omega * t about Z, in place (sign +1:
    /// from the integration axes to inertial axes).
    fn turn(&self, t: f64, sign: f64, x: &mut [f64]) {
        if self.omega == 0.0 {
            return;
        }
        let angle = sign * self.omega * t;
        let (a0, s0, c0) = self.last.get();
        let (sn, cs) = if angle == a0 {
            (s0, c0)
        } else {
            let (sn, cs) = angle.sin_cos();
            self.last.set((angle, sn, cs));
            (sn, cs)
        };
        for v in x[..6 * self.n].chunks_exact_mut(3) {
            let (a, b) = (v[0], v[1]);
            v[0] = cs * a - sn * b;
            v[1] = sn * a + cs * b;
        }
    }
}

/// What the right-hand side needs of the chain, precomputed once per integration.
struct Geometry {
    /// 1 / m_k, 1/kg.
    inv_mass: Vec<f64>,
    /// Rest lengths of links 1..n-2 (index k - 1), m.
    fixed_rest: Vec<f64>,
    /// Their inverses, 1/m.
    inv_fixed_rest: Vec<f64>,
    /// Their sum, m.
    fixed_sum: f64,
}

impl Geometry {
    fn new(model: &ChainModel) -> Self {
        Self {
            inv_mass: model.chain.masses.iter().map(|m| 1.0 / m).collect(),
            fixed_rest: model.chain.fixed_rest.clone(),
            inv_fixed_rest: model.chain.fixed_rest.iter().map(|l| 1.0 / l).collect(),
            fixed_sum: model.chain.fixed_rest.iter().sum(),
        }
    }

    fn rest(&self, k: usize, first_rest: f64) -> f64 {
        if k == 0 {
            first_rest
        } else {
            self.fixed_rest[k - 1]
        }
    }
}

/// Gravity at r = r_ref + q minus that at r_ref (m/s^2), the Encke-type formula of
/// [`super::forces::gravity_difference`] with two divisions instead of five (`big` = |r_ref|,
/// `inv_big3` = 1 / |r_ref|^3, both 0 for an absolute reference).
#[inline(always)]
fn gravity_difference_fast(mu: f64, rr: [f64; 3], big: f64, inv_big3: f64, q: &[f64]) -> [f64; 3] {
    let r = [rr[0] + q[0], rr[1] + q[1], rr[2] + q[2]];
    let rn2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    let rn = rn2.sqrt();
    let inv_rn3 = 1.0 / (rn2 * rn);
    if big == 0.0 {
        return [
            -mu * r[0] * inv_rn3,
            -mu * r[1] * inv_rn3,
            -mu * r[2] * inv_rn3,
        ];
    }
    // R^2 - |r|^2, R - |r|, R^3 - |r|^3, and 1/|r|^3 - 1/R^3 = (R^3 - |r|^3) / (|r|^3 R^3)
    let d2 = -(2.0 * (rr[0] * q[0] + rr[1] * q[1] + rr[2] * q[2])
        + (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]));
    let d1 = d2 / (big + rn);
    let d3 = d1 * (big * big + big * rn + rn2);
    let diff = d3 * inv_rn3 * inv_big3;
    [
        -mu * (q[0] * inv_rn3 + rr[0] * diff),
        -mu * (q[1] * inv_rn3 + rr[1] * diff),
        -mu * (q[2] * inv_rn3 + rr[2] * diff),
    ]
}

/// The vector from point k to point k+1 and its length.
#[inline(always)]
fn link_vector(y: &[f64], k: usize) -> ([f64; 3], f64) {
    let (a, b) = (6 * k, 6 * k + 6);
    let dr = [y[b] - y[a], y[b + 1] - y[a + 1], y[b + 2] - y[a + 2]];
    (dr, (dr[0] * dr[0] + dr[1] * dr[1] + dr[2] * dr[2]).sqrt())
}

/// The rates in the integration axes with the links' statuses frozen (module documentation); returns
/// the brake force F used (N, 0 when locked).
#[allow(clippy::too_many_arguments)]
fn rates(
    model: &ChainModel,
    geo: &Geometry,
    frame: &Frame,
    t: f64,
    y: &[f64],
    taut: &[bool],
    dy: &mut [f64],
) -> f64 {
    let n = frame.n;
    let mu = model.params.mu;
    let c = model.params.stiffness;
    let rr = frame.r_ref(model, t);
    let big = (rr[0] * rr[0] + rr[1] * rr[1] + rr[2] * rr[2]).sqrt();
    let inv_big3 = if big == 0.0 {
        0.0
    } else {
        1.0 / (big * big * big)
    };
    let il = idx_l(n);
    let first_rest = y[il] - geo.fixed_sum;
    let mut t0 = 0.0;
    // one pass over the points: gravity, minus the pull of link k - 1 (carried), plus that of link k,
    // the operations of a loop over points then one over the taut links, so bitwise the same
    let points = &y[..6 * n];
    let mut next_points = points.chunks_exact(6).skip(1);
    let mut links = taut
        .iter()
        .zip(std::iter::once(1.0 / first_rest).chain(geo.inv_fixed_rest.iter().copied()));
    let mut carried: Option<[f64; 3]> = None;
    for (k, ((yk, dk), &inv_m)) in points
        .chunks_exact(6)
        .zip(dy[..6 * n].chunks_exact_mut(6))
        .zip(&geo.inv_mass[..n])
        .enumerate()
    {
        let mut a = gravity_difference_fast(mu, rr, big, inv_big3, yk);
        dk[..3].copy_from_slice(&yk[3..6]);
        if let Some(f) = carried.take() {
            for j in 0..3 {
                a[j] -= f[j] * inv_m;
            }
        }
        if let (Some(yn), Some((&is_taut, inv_rest))) = (next_points.next(), links.next()) {
            if is_taut {
                let dr = [yn[0] - yk[0], yn[1] - yk[1], yn[2] - yk[2]];
                let d = (dr[0] * dr[0] + dr[1] * dr[1] + dr[2] * dr[2]).sqrt();
                let tk = c * (d * inv_rest - 1.0);
                if k == 0 {
                    t0 = tk;
                }
                let s = tk / d;
                let f = [s * dr[0], s * dr[1], s * dr[2]];
                for j in 0..3 {
                    a[j] += f[j] * inv_m;
                }
                carried = Some(f);
            }
        }
        dk[3..6].copy_from_slice(&a);
    }
    let force = match model.mechanism {
        Mechanism::Locked => {
            dy[il..il + 4].fill(0.0);
            0.0
        }
        Mechanism::Release(brake) => {
            let (l, v) = (y[il], y[il + 1]);
            let f = brake.force(t, l, v);
            dy[il] = v;
            dy[il + 1] = (t0 - f) / model.params.m_i;
            dy[il + 2] = f * v;
            dy[il + 3] = t0 * t0 / (2.0 * c) * v;
            f
        }
    };
    let om = frame.omega;
    if om != 0.0 {
        // - Omega e_z x (a, b, c) = Omega (b, -a, 0) for every position and velocity
        for v in dy[..6 * n]
            .chunks_exact_mut(3)
            .zip(y[..6 * n].chunks_exact(3))
        {
            v.0[0] += om * v.1[1];
            v.0[1] -= om * v.1[0];
        }
    }
    force
}

/// The chain's rates in the model's inertial axes with the links' taut or slack status given: the
/// model's right-hand side ([`ChainModel::rhs`] to round-off when `taut[k]` is link k's status at `y`;
/// not bitwise: gravity and the links are computed with fewer divisions),
/// except that a link marked taut pulls with c (d / l_k - 1) even when d < l_k (the linear law extended
/// into compression) and a link marked slack does not pull. [`integrate_rosenbrock`] freezes the
/// statuses within a step (module documentation). Undamped links only (the damping is ignored).
pub fn rates_with_status(model: &ChainModel, t: f64, y: &[f64], taut: &[bool], dy: &mut [f64]) {
    let geo = Geometry::new(model);
    let frame = Frame::new(model, Axes::Inertial);
    rates(model, &geo, &frame, t, y, taut, dy);
}

/// d_k - l_k of every link k at `y` (m): >= 0 taut, < 0 slack.
fn link_gaps(geo: &Geometry, y: &[f64], il: usize, gaps: &mut [f64]) {
    let first_rest = y[il] - geo.fixed_sum;
    for (k, gap) in gaps.iter_mut().enumerate() {
        *gap = link_vector(y, k).1 - geo.rest(k, first_rest);
    }
}

/// The stage matrix I / tau - J at one state in reduced form (module documentation): the Jacobian's
/// parts, the factored block-tridiagonal matrix and the Schur complement of the mechanism's border.
struct StageSystem {
    /// Stiffness K_k = dF/d(dr) of each link (force on its first point per unit of r_{k+1} - r_k), N/m.
    link: Vec<Matrix3<f64>>,
    /// m_k times gravity's gradient at each point, N/m.
    grav: Vec<Matrix3<f64>>,
    /// -(df/dl) on points 0 and 1, N/m.
    col: [Vector3<f64>; 2],
    /// The mechanism's row (times m_i) on u_q of points 0 and 1, N/m.
    row: [Vector3<f64>; 2],
    /// c d_0 / l_0^2 + dF/dl, N/m.
    l_stiff: f64,
    /// dF/dV_l, N s/m.
    f_v: f64,
    /// Whether the mechanism releases (else its rows are zero).
    releasing: bool,
    /// dW_brake/dt on (l, V_l): (F_l V, F + F_V V), N.
    wb: [f64; 2],
    /// dW_rest/dt on u_q of points 0 and 1, N.
    wr_q: [Vector3<f64>; 2],
    /// dW_rest/dt on (l, V_l), N.
    wr: [f64; 2],
    /// The reduced matrix M P^2 - K and its factors.
    tri: BlockTridiagonal,
    /// S^{-1} (the border column), 3 n values.
    x_col: Vec<f64>,
    /// Schur complement of the border: s - w . S^{-1} col.
    schur: f64,
    tau: f64,
    omega: f64,
    m_i: f64,
    /// Masses, kg.
    masses: Vec<f64>,
    /// Work vector of 3 n values.
    work: Vec<f64>,
}

fn v3(x: &[f64], i: usize) -> Vector3<f64> {
    Vector3::new(x[i], x[i + 1], x[i + 2])
}

impl StageSystem {
    fn new(model: &ChainModel) -> Self {
        let n = model.chain.n();
        Self {
            link: vec![Matrix3::zeros(); n - 1],
            grav: vec![Matrix3::zeros(); n],
            col: [Vector3::zeros(); 2],
            row: [Vector3::zeros(); 2],
            l_stiff: 0.0,
            f_v: 0.0,
            releasing: false,
            wb: [0.0; 2],
            wr_q: [Vector3::zeros(); 2],
            wr: [0.0; 2],
            tri: BlockTridiagonal::new(n),
            x_col: vec![0.0; 3 * n],
            schur: 1.0,
            tau: 0.0,
            omega: 0.0,
            m_i: model.params.m_i,
            masses: model.chain.masses.clone(),
            work: vec![0.0; 3 * n],
        }
    }

    /// The Jacobian's parts at (t, y) with the statuses `taut`; `force` is the brake force F(t, l, V_l)
    /// (from the rates at the same point). The same formulas as [`ChainModel::jvp`] without damping.
    #[allow(clippy::too_many_arguments)]
    fn jacobian(
        &mut self,
        model: &ChainModel,
        geo: &Geometry,
        frame: &Frame,
        t: f64,
        y: &[f64],
        taut: &[bool],
        force: f64,
    ) {
        let n = frame.n;
        let il = idx_l(n);
        let c = model.params.stiffness;
        let mu = model.params.mu;
        let rr = frame.r_ref(model, t);
        for (k, g) in self.grav.iter_mut().enumerate() {
            let r = Vector3::new(rr[0] + y[6 * k], rr[1] + y[6 * k + 1], rr[2] + y[6 * k + 2]);
            let rn2 = r.norm_squared();
            let rn = rn2.sqrt();
            let s = -mu * self.masses[k] / (rn2 * rn);
            // m mu (3 r r^T / r^5 - I / r^3)
            *g = (r * r.transpose()) * (-3.0 * s / rn2) + Matrix3::from_diagonal_element(s);
        }
        let first_rest = y[il] - geo.fixed_sum;
        let mut d0 = 0.0;
        let mut e0 = Vector3::zeros();
        let mut taut0 = false;
        for (k, kk) in self.link.iter_mut().enumerate() {
            if !taut[k] {
                *kk = Matrix3::zeros();
                continue;
            }
            let rest = geo.rest(k, first_rest);
            let (dr, d) = link_vector(y, k);
            let e = Vector3::new(dr[0], dr[1], dr[2]) / d;
            let tk = c * (d / rest - 1.0);
            *kk =
                Matrix3::from_diagonal_element(tk / d) + (e * e.transpose()) * (c / rest - tk / d);
            if k == 0 {
                (d0, e0, taut0) = (d, e, true);
            }
        }
        let cl = if taut0 {
            c * d0 / (first_rest * first_rest)
        } else {
            0.0
        };
        self.col = [e0 * cl, -e0 * cl];
        match model.mechanism {
            Mechanism::Locked => {
                self.releasing = false;
                self.row = [Vector3::zeros(); 2];
                self.l_stiff = 0.0;
                self.f_v = 0.0;
                self.wb = [0.0; 2];
                self.wr_q = [Vector3::zeros(); 2];
                self.wr = [0.0; 2];
            }
            Mechanism::Release(brake) => {
                let (l, v) = (y[il], y[il + 1]);
                let (fl, fv) = brake.gradient(t, l, v);
                let cr = if taut0 { c / first_rest } else { 0.0 };
                self.releasing = true;
                self.row = [e0 * cr, -e0 * cr];
                self.l_stiff = cl + fl;
                self.f_v = fv;
                self.wb = [fl * v, force + fv * v];
                // W_rest' = T_0^2 V / (2 c), T_0 = c (d_0 / l_0 - 1) when taut
                let t0 = if taut0 {
                    c * (d0 / first_rest - 1.0)
                } else {
                    0.0
                };
                let a = t0 * v * cr / c;
                self.wr_q = [-e0 * a, e0 * a];
                self.wr = [-t0 * v * cl / c, t0 * t0 / (2.0 * c)];
            }
        }
    }

    /// Assemble and factor for tau = h gamma in axes turning at `omega` (rad/s; 0 inertial). Errors
    /// with the block row of a singular pivot.
    fn factor(&mut self, tau: f64, omega: f64) -> Result<(), usize> {
        let n = self.masses.len();
        let it2 = 1.0 / (tau * tau);
        // P^2 with P = I / tau + Omega [e_z x]
        let a = 2.0 * omega / tau;
        let w2 = omega * omega;
        let p2 = Matrix3::new(it2 - w2, -a, 0.0, a, it2 - w2, 0.0, 0.0, 0.0, it2);
        for k in 0..n {
            let mut d = p2 * self.masses[k] - self.grav[k];
            if k > 0 {
                d += self.link[k - 1];
            }
            if k + 1 < n {
                d += self.link[k];
                self.tri.upper[k] = -self.link[k];
                self.tri.lower[k] = -self.link[k];
            }
            self.tri.diag[k] = d;
        }
        self.tri.factor().map_err(|e| e.0)?;
        self.tau = tau;
        self.omega = omega;
        if self.releasing {
            self.x_col.fill(0.0);
            self.x_col[0..3].copy_from_slice(self.col[0].as_slice());
            self.x_col[3..6].copy_from_slice(self.col[1].as_slice());
            self.tri.solve(&mut self.x_col);
            let s = self.m_i * it2 + self.f_v / tau + self.l_stiff;
            let wx = self.row[0].dot(&v3(&self.x_col, 0)) + self.row[1].dot(&v3(&self.x_col, 3));
            self.schur = s - wx;
            if !(self.schur.is_finite() && self.schur != 0.0) {
                return Err(0);
            }
        }
        Ok(())
    }

    /// Solve (I / tau - J) u = r (full state layout, 6 n + 4 values) with the last factorization.
    ///
    /// The reduced right-hand side M (r_v + P r_q) is formed block by block inside the elimination's
    /// forward sweep and the velocities u_v = P u_q - r_q inside the last pass (one pass over the points
    /// fewer each way than forming, solving and expanding in turn, with the same operations in the same
    /// order, so bitwise the same result).
    fn solve(&mut self, r: &[f64], u: &mut [f64]) {
        let n = self.masses.len();
        let il = 6 * n;
        let tau = self.tau;
        let it = 1.0 / tau;
        let om = self.omega;
        let m_i = self.m_i;
        // P x = x / tau + Omega e_z x x
        let p = |x: &[f64]| [x[0] * it - om * x[1], x[1] * it + om * x[0], x[2] * it];
        let masses = &self.masses;
        // block k of M (r_v + P r_q)
        let reduced = |k: usize| {
            let rk = &r[6 * k..6 * k + 6];
            let pr = p(&rk[..3]);
            let mk = masses[k];
            Vector3::new(
                mk * (rk[3] + pr[0]),
                mk * (rk[4] + pr[1]),
                mk * (rk[5] + pr[2]),
            )
        };
        // u_l, and with it the border's share x_col u_l of u_q, when releasing; when locked u_l = tau r_l
        // is known and its column enters the right-hand side of blocks 0 and 1 instead
        let ul = if self.releasing {
            self.tri.solve_from(&mut self.work, |_, k| reduced(k));
            let bl = m_i * r[il + 1] + (m_i * it + self.f_v) * r[il];
            let wx = self.row[0].dot(&v3(&self.work, 0)) + self.row[1].dot(&v3(&self.work, 3));
            let ul = (bl - wx) / self.schur;
            u[il] = ul;
            u[il + 1] = ul * it - r[il];
            Some(ul)
        } else {
            let ul = tau * r[il];
            let col = self.col;
            self.tri.solve_from(&mut self.work, |_, k| {
                let w = reduced(k);
                if k < 2 {
                    Vector3::new(
                        w[0] - col[k][0] * ul,
                        w[1] - col[k][1] * ul,
                        w[2] - col[k][2] * ul,
                    )
                } else {
                    w
                }
            });
            u[il] = ul;
            u[il + 1] = tau * r[il + 1];
            None
        };
        for (((uk, rk), wk), xk) in u[..6 * n]
            .chunks_exact_mut(6)
            .zip(r[..6 * n].chunks_exact(6))
            .zip(self.work.chunks_exact(3))
            .zip(self.x_col.chunks_exact(3))
        {
            let q = match ul {
                Some(ul) => [wk[0] - xk[0] * ul, wk[1] - xk[1] * ul, wk[2] - xk[2] * ul],
                None => [wk[0], wk[1], wk[2]],
            };
            let pu = p(&q);
            uk[..3].copy_from_slice(&q);
            uk[3] = pu[0] - rk[0];
            uk[4] = pu[1] - rk[1];
            uk[5] = pu[2] - rk[2];
        }
        // the work integrals' rows: u_W / tau - J_W u = r_W
        let (ul, uv) = (u[il], u[il + 1]);
        let jb = self.wb[0] * ul + self.wb[1] * uv;
        let jr = self.wr[0] * ul
            + self.wr[1] * uv
            + self.wr_q[0].dot(&v3(u, 0))
            + self.wr_q[1].dot(&v3(u, 6));
        u[il + 2] = tau * (r[il + 2] + jb);
        u[il + 3] = tau * (r[il + 3] + jr);
    }
}

/// The stage matrix I / tau - J(t, y) of the chain's state equations in the model's inertial axes
/// (module documentation), with the links' statuses at `y`, assembled in reduced block-tridiagonal form
/// and factored: the linear algebra of one step of [`integrate_rosenbrock`], exposed for checks against
/// a dense solve.
pub struct StageMatrix(StageSystem);

impl StageMatrix {
    /// Assemble and factor at time `t` (s), state `y` (layout of [`super`]) and `tau` = h gamma (s).
    /// Errors: a damped chain, or a singular pivot block (with its block row).
    pub fn new(model: &ChainModel, t: f64, y: &[f64], tau: f64) -> Result<Self, SolverError> {
        if model.params.damping != 0.0 {
            return Err(damping_error(model.params.damping));
        }
        let n = model.chain.n();
        let geo = Geometry::new(model);
        let frame = Frame::new(model, Axes::Inertial);
        let mut gaps = vec![0.0; n - 1];
        link_gaps(&geo, y, idx_l(n), &mut gaps);
        let taut: Vec<bool> = gaps.iter().map(|g| *g >= 0.0).collect();
        let force = match model.mechanism {
            Mechanism::Release(b) => b.force(t, y[idx_l(n)], y[idx_l(n) + 1]),
            Mechanism::Locked => 0.0,
        };
        let mut sys = StageSystem::new(model);
        sys.jacobian(model, &geo, &frame, t, y, &taut, force);
        sys.factor(tau, 0.0).map_err(|row| SolverError::Failed {
            t,
            y: y.to_vec(),
            reason: format!("singular stage matrix at block row {row}"),
        })?;
        Ok(Self(sys))
    }

    /// Solve (I / tau - J) u = r (both of the state's length 6 n + 4).
    pub fn solve(&mut self, r: &[f64], u: &mut [f64]) {
        self.0.solve(r, u);
    }
}

/// Refuse J2 and drag ([`super::environment`]): the rates and the exact Jacobian here are written for
/// the central field, the reduced stage system needs accelerations independent of the velocities (drag
/// is not), and in turning axes f_t would need the time derivative of J2 on an inclined orbit.
fn environment_check(model: &ChainModel) -> Result<(), SolverError> {
    let env = &model.params.env;
    if env.has_j2() {
        return Err(SolverError::Setting {
            field: "J2",
            value: env.j2,
            allowed: "must be 0 for the Rosenbrock methods (their exact Jacobian is the central \
                      field's): use tsit45, esdirk34, tr_bdf2, bdf or verlet",
        });
    }
    if env.has_drag() {
        return Err(SolverError::Setting {
            field: "drag",
            value: 1.0,
            allowed:
                "must be off for the Rosenbrock methods (drag depends on the velocities, which \
                      their reduced stage system excludes): use tsit45, esdirk34, tr_bdf2 or bdf",
        });
    }
    Ok(())
}

fn damping_error(damping: f64) -> SolverError {
    SolverError::Setting {
        field: "damping",
        value: damping,
        allowed: "must be 0 for the Rosenbrock method (damped links: use an implicit method)",
    }
}

/// out = base + sum_j c_j u_j, with u_j the j-th block of `len = out.len()` values of `u`, summed from
/// j = 0 on (in one pass for up to four terms: bitwise the sum term by term).
fn combine(out: &mut [f64], base: &[f64], u: &[f64], c: &[f64]) {
    let len = out.len();
    let blk = |j: usize| &u[j * len..(j + 1) * len];
    match *c {
        [] => out.copy_from_slice(base),
        [c0] => {
            for ((o, b), x0) in out.iter_mut().zip(base).zip(blk(0)) {
                *o = b + c0 * x0;
            }
        }
        [c0, c1] => {
            for (((o, b), x0), x1) in out.iter_mut().zip(base).zip(blk(0)).zip(blk(1)) {
                *o = b + c0 * x0 + c1 * x1;
            }
        }
        [c0, c1, c2] => {
            for ((((o, b), x0), x1), x2) in
                out.iter_mut().zip(base).zip(blk(0)).zip(blk(1)).zip(blk(2))
            {
                *o = b + c0 * x0 + c1 * x1 + c2 * x2;
            }
        }
        [c0, c1, c2, c3] => {
            for (((((o, b), x0), x1), x2), x3) in out
                .iter_mut()
                .zip(base)
                .zip(blk(0))
                .zip(blk(1))
                .zip(blk(2))
                .zip(blk(3))
            {
                *o = b + c0 * x0 + c1 * x1 + c2 * x2 + c3 * x3;
            }
        }
        // five terms and more (RODAS4): term by term, in the same order as the arms above
        _ => {
            out.copy_from_slice(base);
            for (j, cj) in c.iter().enumerate() {
                for (o, x) in out.iter_mut().zip(blk(j)) {
                    *o += cj * x;
                }
            }
        }
    }
}

/// Cubic Hermite interpolation between (y0, f0) and (y1, f1) over a step of length h, at fraction s.
fn hermite_into(h: f64, y0: &[f64], f0: &[f64], y1: &[f64], f1: &[f64], s: f64, out: &mut [f64]) {
    let (s2, s3) = (s * s, s * s * s);
    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
    let h10 = (s3 - 2.0 * s2 + s) * h;
    let h01 = -2.0 * s3 + 3.0 * s2;
    let h11 = (s3 - s2) * h;
    for i in 0..out.len() {
        out[i] = h00 * y0[i] + h10 * f0[i] + h01 * y1[i] + h11 * f1[i];
    }
}

fn changed(g0: f64, g1: f64) -> bool {
    g0 != 0.0 && g1 != 0.0 && (g0 < 0.0) != (g1 < 0.0)
}

fn check_settings(s: &RosenbrockSettings, len: usize) -> Result<Vec<f64>, SolverError> {
    let bad = |field, value, allowed| {
        Err(SolverError::Setting {
            field,
            value,
            allowed,
        })
    };
    if !(s.tol.rtol.is_finite() && s.tol.rtol > 0.0 && s.tol.rtol < 1.0) {
        return bad("rtol", s.tol.rtol, "must be in (0, 1)");
    }
    let atol = match s.tol.atol.len() {
        1 => vec![s.tol.atol[0]; len],
        k if k == len => s.tol.atol.clone(),
        k => {
            return bad(
                "atol",
                k as f64,
                "needs one value or one per state component",
            )
        }
    };
    if let Some(&a) = atol.iter().find(|a| !(a.is_finite() && **a > 0.0)) {
        return bad("atol", a, "must be finite and > 0");
    }
    if !(s.h_max.is_finite() && s.h_max > 0.0) {
        return bad("h_max", s.h_max, "must be finite and > 0");
    }
    if !(s.h0.is_finite() && s.h0 > 0.0) {
        return bad("h0", s.h0, "must be finite and > 0");
    }
    Ok(atol)
}

/// Integrate the chain `model` from `y0` over `span` with a Rosenbrock method (module documentation),
/// watching the root functions of `events` and calling `observer` after every accepted step, with the
/// semantics of [`crate::solver::integrate`]: the integration stops at the end time, at the first sign
/// change of a root function (reported at the first instant where it has its new sign), or when the
/// observer asks. The initial state, the root functions' and the observer's states and the final state
/// are in the model's inertial axes, whatever `settings.axes`.
///
/// `h` is the step size to start with (s; <= 0 or not finite: `settings.h0`) and, on return, the step
/// size the controller proposes next, for the integration that continues from the returned state.
///
/// Errors: invalid settings or a damped chain ([`SolverError::Setting`]), a non-finite state
/// ([`SolverError::NonFinite`]), more than `max_steps` steps, a step size below 1e-14 max(1, |t|) or a
/// singular stage matrix at a step below 1e-6 s ([`SolverError::Failed`]), each with the time and the
/// state (inertial axes).
pub fn integrate_rosenbrock<G, O>(
    model: &ChainModel,
    events: Events<G>,
    y0: &[f64],
    span: (f64, f64),
    settings: &RosenbrockSettings,
    h: &mut f64,
    observer: O,
) -> Result<Outcome, SolverError>
where
    G: Fn(f64, &[f64], &mut [f64]),
    O: FnMut(&StepView<'_>) -> Control,
{
    integrate_rosenbrock_stats(model, events, y0, span, settings, h, observer).map(|(o, _)| o)
}

/// As [`integrate_rosenbrock`], with the integration's counters.
pub fn integrate_rosenbrock_stats<G, O>(
    model: &ChainModel,
    events: Events<G>,
    y0: &[f64],
    span: (f64, f64),
    settings: &RosenbrockSettings,
    h: &mut f64,
    mut observer: O,
) -> Result<(Outcome, RosenbrockStats), SolverError>
where
    G: Fn(f64, &[f64], &mut [f64]),
    O: FnMut(&StepView<'_>) -> Control,
{
    let (t0, t_end) = span;
    environment_check(model)?;
    let len = model.chain.state_len();
    if y0.len() != len {
        return Err(SolverError::Setting {
            field: "y0",
            value: y0.len() as f64,
            allowed: "must have the chain's state length 6 n + 4",
        });
    }
    if model.params.damping != 0.0 {
        return Err(damping_error(model.params.damping));
    }
    let atol = check_settings(settings, len)?;
    crate::solver::check_span_and_state(t0, t_end, y0)?;
    let rtol = settings.tol.rtol;
    let tab = Tableau::of(settings.method);
    let s = tab.stages;
    let n = model.chain.n();
    let il = idx_l(n);
    let nl = n - 1;
    let Events { roots, count: nr } = events;
    let frame = Frame::new(model, settings.axes);
    let geo = Geometry::new(model);
    let mut sys = StageSystem::new(model);
    let mut stats = RosenbrockStats::default();
    // a state of the integration axes in inertial axes (for failures and the final state)
    let inertial = |t: f64, z: &[f64]| {
        let mut y = z.to_vec();
        frame.turn(t, 1.0, &mut y);
        y
    };

    let mut u = vec![0.0; s * len];
    let mut ys = vec![0.0; len];
    let mut r = vec![0.0; len];
    let mut fs = vec![0.0; len];
    let mut y1 = vec![0.0; len];
    let mut f1 = vec![0.0; len];
    let mut yq = vec![0.0; len];
    let mut ft = vec![0.0; len];
    let mut err = vec![0.0; len];
    let zeros = vec![0.0; len];
    // whether f_t has entries beyond those of the brake (V_l, W_brake)
    let ft_dense = !frame.autonomous_gravity(model);
    // root functions then link gaps, at the step's start, end and a trial point
    let mut g0 = vec![0.0; nr + nl];
    let mut g1 = vec![0.0; nr + nl];
    let mut gq = vec![0.0; nr + nl];
    let mut taut = vec![true; nl];
    // a state in inertial axes, for the root functions
    let yi = std::cell::RefCell::new(vec![0.0; len]);
    let eval_g = |tt: f64, z: &[f64], g: &mut [f64]| {
        if nr > 0 {
            let mut yb = yi.borrow_mut();
            yb.copy_from_slice(z);
            frame.turn(tt, 1.0, &mut yb);
            roots(tt, &yb, &mut g[..nr]);
        }
        link_gaps(&geo, z, il, &mut g[nr..]);
    };
    // (re)start at (t, y): the links' statuses, the rates (returns the brake force), the root functions
    let restart = |t: f64, y: &[f64], taut: &mut [bool], f: &mut [f64], g0: &mut [f64]| -> f64 {
        eval_g(t, y, g0);
        for (st, g) in taut.iter_mut().zip(&g0[nr..]) {
            *st = *g >= 0.0;
        }
        rates(model, &geo, &frame, t, y, taut, f)
    };

    let mut t = t0;
    let mut y = y0.to_vec();
    frame.turn(t, -1.0, &mut y);
    let mut f = vec![0.0; len];
    let mut force = restart(t, &y, &mut taut, &mut f, &mut g0);
    let mut hh = if h.is_finite() && *h > 0.0 {
        *h
    } else {
        settings.h0
    };
    let expo = 1.0 / (tab.embedded_order as f64 + 1.0);
    let mut rejected_last = false;
    // whether the stage system holds the Jacobian at (t, y) (kept through rejected steps)
    let mut jac_fresh = false;
    loop {
        if stats.accepted >= settings.max_steps {
            return Err(SolverError::Failed {
                t,
                y: inertial(t, &y),
                reason: format!("more than {} Rosenbrock steps", settings.max_steps),
            });
        }
        hh = hh.min(settings.h_max);
        // land on the next breakpoint and on the end time, without leaving a sliver of a step
        let ClippedStep {
            h: step_h,
            t1,
            at_break,
            last,
            next_break,
        } = clip_step(t, hh, t_end, &settings.breakpoints);
        if step_h < 1e-14 * t.abs().max(1.0) {
            return Err(SolverError::Failed {
                t,
                y: inertial(t, &y),
                reason: format!("step size {step_h:e} s below the round-off of t"),
            });
        }
        // the forces at the step's end: the left limit at a breakpoint
        let t_stage_max = if at_break.is_some() {
            t1.next_down()
        } else {
            t1
        };
        if !jac_fresh {
            sys.jacobian(model, &geo, &frame, t, &y, &taut, force);
            // f_t at (t, y), by a difference in t that does not cross the next breakpoint
            let dt = 1e-7 * t.abs().max(1.0);
            let dt = if next_break.is_some_and(|b| t + dt >= b) {
                -dt
            } else {
                dt
            };
            if frame.autonomous_gravity(model) {
                ft.fill(0.0);
                if let Mechanism::Release(brake) = model.mechanism {
                    let (l, v) = (y[il], y[il + 1]);
                    let f_t = (brake.force(t + dt, l, v) - force) / dt;
                    ft[il + 1] = -f_t / model.params.m_i;
                    ft[il + 2] = f_t * v;
                }
            } else {
                rates(model, &geo, &frame, t + dt, &y, &taut, &mut ft);
                for (a, b) in ft.iter_mut().zip(&f) {
                    *a = (*a - b) / dt;
                }
            }
            jac_fresh = true;
        }
        let tau = step_h * tab.gamma;
        if let Err(row) = sys.factor(tau, frame.omega) {
            stats.rejected += 1;
            if step_h < 1e-6 {
                return Err(SolverError::Failed {
                    t,
                    y: inertial(t, &y),
                    reason: format!("singular stage matrix at block row {row}, h = {step_h:e} s"),
                });
            }
            hh = 0.25 * step_h;
            rejected_last = true;
            continue;
        }
        // stages
        for i in 0..s {
            let mut coef = [0.0; MAX_STAGES];
            if i > 0 && !tab.same_point[i] {
                combine(&mut ys, &y, &u, &tab.a[i][..i]);
                let ti = (t + tab.t[i] * step_h).min(t_stage_max);
                rates(model, &geo, &frame, ti, &ys, &taut, &mut fs);
            }
            let fi = if i > 0 && !tab.same_point[i] { &fs } else { &f };
            for (cf, cij) in coef.iter_mut().zip(&tab.c[i][..i]) {
                *cf = cij / step_h;
            }
            combine(&mut r, fi, &u, &coef[..i]);
            let gh = tab.gamma_sum[i] * step_h;
            if ft_dense {
                for (rv, fv) in r.iter_mut().zip(&ft) {
                    *rv += gh * fv;
                }
            } else {
                r[il + 1] += gh * ft[il + 1];
                r[il + 2] += gh * ft[il + 2];
            }
            sys.solve(&r, &mut u[i * len..(i + 1) * len]);
        }
        combine(&mut y1, &y, &u, &tab.m[..s]);
        let mut sum = 0.0;
        let mut finite = true;
        {
            // err_k = sum_i e_i u_ik, summed from the first stage on (RODAS3's four terms in the order
            // of the former unrolled loop); from 0 + e_0 u_0k, which differs from e_0 u_0k only in the
            // sign of a zero, which q^2 does not see: the norm is bitwise that of the sum from e_0 u_0k
            combine(&mut err, &zeros, &u, &tab.e[..s]);
            for (((yk, y1k), ak), ek) in y[..len].iter().zip(&y1[..len]).zip(&atol[..len]).zip(&err)
            {
                let w = ak + rtol * yk.abs().max(y1k.abs());
                let q = ek / w;
                sum += q * q;
                finite &= y1k.is_finite();
            }
        }
        let en = (sum / len as f64).sqrt();
        if !en.is_finite() || !finite {
            stats.rejected += 1;
            hh = 0.25 * step_h;
            rejected_last = true;
            if hh < 1e-14 * t.abs().max(1.0) {
                return Err(SolverError::NonFinite {
                    t: t1,
                    y: inertial(t1, &y1),
                });
            }
            continue;
        }
        let fac = if en == 0.0 {
            5.0
        } else {
            (0.9 * en.powf(-expo)).clamp(0.2, 5.0)
        };
        if en > 1.0 {
            stats.rejected += 1;
            hh = step_h * fac.min(0.9);
            rejected_last = true;
            continue;
        }
        // accepted
        let h_next = if rejected_last {
            step_h * fac.min(1.0)
        } else {
            step_h * fac
        };
        // keep the controller's step when this one was shortened to land on a time
        hh = if at_break.is_some() || last {
            h_next.max(hh)
        } else {
            h_next
        };
        rejected_last = false;
        let force1 = rates(model, &geo, &frame, t_stage_max, &y1, &taut, &mut f1);
        stats.accepted += 1;
        let hs = t1 - t;
        // events: the user's root functions and the links' changes of status
        eval_g(t1, &y1, &mut g1);
        let crossed = |k: usize, g0: &[f64], g1: &[f64]| -> bool {
            if k < nr {
                changed(g0[k], g1[k])
            } else {
                taut[k - nr] != (g1[k] >= 0.0)
            }
        };
        let estimate = |k: usize, g0: &[f64], g1: &[f64]| -> f64 {
            let d = g0[k] - g1[k];
            if d == 0.0 {
                0.0
            } else {
                g0[k] / d
            }
        };
        let earliest = |g0: &[f64], g1: &[f64], skip: Option<usize>| {
            (0..nr + nl)
                .filter(|&k| Some(k) != skip && crossed(k, g0, g1))
                .min_by(|&i, &j| estimate(i, g0, g1).total_cmp(&estimate(j, g0, g1)))
        };
        let mut t_stop = t1;
        let mut event = None;
        let mut hi = 1.0;
        let mut cand = earliest(&g0, &g1, None);
        while let Some(idx) = cand {
            let is_link = idx >= nr;
            let new_taut = g1[idx] >= 0.0;
            let new_negative = g1[idx] < 0.0;
            let b = locate(
                |sf, out: &mut [f64], g: &mut [f64]| {
                    hermite_into(hs, &y, &f, &y1, &f1, sf, out);
                    eval_g(t + sf * hs, out, g);
                },
                |g: f64| {
                    if is_link {
                        (g >= 0.0) == new_taut
                    } else {
                        g != 0.0 && (g < 0.0) == new_negative
                    }
                },
                (idx, &mut yq, &mut gq),
                (g0[idx], hi, g1[idx]),
                1e-13 * t.abs().max(1.0) / hs,
            );
            hi = b;
            hermite_into(hs, &y, &f, &y1, &f1, b, &mut yq);
            t_stop = if b >= 1.0 { t1 } else { t + b * hs };
            eval_g(t_stop, &yq, &mut g1);
            event = Some(idx);
            cand = earliest(&g0, &g1, Some(idx));
        }
        let user_root = event.filter(|&k| k < nr);
        let cut = event.is_some() && t_stop < t1;
        // the step as the observer sees it, in inertial axes: [t, t_end_step] with the dense output
        let t_end_step = if cut { t_stop } else { t1 };
        let ctl = {
            let (yp, fp, yn, fnx) = (&y, &f, &y1, &f1);
            let interp = |tq: f64| -> Result<Vec<f64>, SolverError> {
                let slack = 1e-12 * t_end_step.abs().max(1.0);
                if tq < t - slack || tq > t_end_step + slack {
                    return Err(SolverError::Failed {
                        t: tq,
                        y: inertial(t_end_step, if cut { &yq } else { yn }),
                        reason: format!("interpolation outside the step [{t}, {t_end_step}]"),
                    });
                }
                let mut out = vec![0.0; yp.len()];
                hermite_into(hs, yp, fp, yn, fnx, (tq - t) / hs, &mut out);
                frame.turn(tq, 1.0, &mut out);
                Ok(out)
            };
            let mut yb = yi.borrow_mut();
            // without an event, the root functions' last evaluation (at t1, of y1) left y1 turned to
            // inertial axes in yb: the observer's state as it is
            if nr == 0 || event.is_some() {
                yb.copy_from_slice(if cut { &yq } else { &y1 });
                frame.turn(t_end_step, 1.0, &mut yb);
            }
            observer(&StepView::new(t, t_end_step, &yb, user_root, &interp))
        };
        if cut {
            // the step ends at the event, the state there from the dense output
            std::mem::swap(&mut y, &mut yq);
        } else {
            std::mem::swap(&mut y, &mut y1);
        }
        t = t_end_step;
        jac_fresh = false;
        if at_break.is_some() || event.is_some() {
            // the rates after the breakpoint (the step ended on the left limit), or with the new
            // status of a link
            force = restart(t, &y, &mut taut, &mut f, &mut g0);
            if event.is_some_and(|k| k >= nr) {
                stats.link_events += 1;
            }
        } else {
            std::mem::swap(&mut f, &mut f1);
            std::mem::swap(&mut g0, &mut g1);
            force = force1;
        }
        let reason = match user_root {
            Some(index) => Some(StopReason::Root { index }),
            None if last && !cut => Some(StopReason::EndTime),
            None if ctl == Control::Stop => Some(StopReason::Observer),
            None => None,
        };
        if let Some(reason) = reason {
            *h = hh;
            frame.turn(t, 1.0, &mut y);
            return Ok((
                Outcome {
                    t,
                    y,
                    reason,
                    steps: stats.accepted,
                },
                stats,
            ));
        }
    }
}

/// Locate the change of root function `idx` on the dense output: the fraction of the step, in (0, `b`],
/// at which it first satisfies `is_new` (as it does at fraction `b`; `ga` its value at the start), by
/// the Illinois variant of regula falsi to `tol` (a fraction of the step). `eval(s, y, g)` fills the
/// interpolated state and the root functions at fraction s.
fn locate<E, P>(
    mut eval: E,
    is_new: P,
    (idx, yq, g): (usize, &mut [f64], &mut [f64]),
    (ga, b, gb): (f64, f64, f64),
    tol: f64,
) -> f64
where
    E: FnMut(f64, &mut [f64], &mut [f64]),
    P: Fn(f64) -> bool,
{
    let (mut a, mut ga, mut b, mut gb) = (0.0, ga, b, gb);
    let mut side = 0i8;
    for _ in 0..200 {
        if b - a <= tol {
            break;
        }
        let mut s = if gb != ga {
            b - gb * (b - a) / (gb - ga)
        } else {
            0.5 * (a + b)
        };
        if !(s > a && s < b) {
            s = 0.5 * (a + b);
        }
        eval(s, yq, g);
        let gs = g[idx];
        if is_new(gs) {
            (b, gb) = (s, gs);
            if side == 1 {
                ga *= 0.5;
            }
            side = 1;
        } else {
            a = s;
            ga = gs;
            if side == -1 {
                gb *= 0.5;
            }
            side = -1;
        }
    }
    b
}
