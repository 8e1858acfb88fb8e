//! The linearly implicit chain integrator (`chain::rosenbrock`: RODAS3, ROS34PW2 and RODAS4 with a
//! block-tridiagonal stage solve): the tableaus' order conditions and stability, the observed order on a
//! 3-D chain, the reduced stage solve against a dense solve of the Jacobian from the model's
//! Jacobian-vector product, its rates against the model's, the energy ledger, and a deployment with
//! insertions and mechanism switches against Tsit45 at a tight tolerance. All set-ups are 3-D and none is
//! a paper case.

mod common;

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use tether_deploy::app::studies::Variant;
use tether_deploy::chain::blocktri::{BlockTridiagonal, SingularPivot};
use tether_deploy::chain::forces::{Brake, ChainModel, Mechanism, Reference};
use tether_deploy::chain::measures::{errors, swing};
use tether_deploy::chain::rosenbrock::{
    integrate_rosenbrock, integrate_rosenbrock_stats, rates_with_status, Axes, RosenbrockMethod,
    RosenbrockSettings, StageMatrix, Tableau, MAX_STAGES,
};
use tether_deploy::chain::simulate::{ChainMethod, ChainRun};
use tether_deploy::chain::{idx_l, tolerances, Chain, ChainParams};
use tether_deploy::scenario::Scenario;
use tether_deploy::solver::{integrate, Control, Events, LinearAlgebra, Settings, SolverError};

const MU: f64 = 398600.4418e9;
const R0: f64 = 6371e3 + 850e3;

/// An affine brake F = f0 + p_l (l - l_ref) + p_V V, as the feedback law (23) is.
struct Affine {
    f0: f64,
    l_ref: f64,
    p_l: f64,
    p_v: f64,
}
impl Brake for Affine {
    fn force(&self, _t: f64, l: f64, v: f64) -> f64 {
        self.f0 + self.p_l * (l - self.l_ref) + self.p_v * v
    }
    fn gradient(&self, _t: f64, _l: f64, _v: f64) -> (f64, f64) {
        (self.p_l, self.p_v)
    }
}

/// A brake whose force depends on t (so that the method's f_t matters): an affine brake plus
/// `amp` sin(t / 40 s).
struct Varying(Affine, f64);
impl Brake for Varying {
    fn force(&self, t: f64, l: f64, v: f64) -> f64 {
        self.0.force(t, l, v) + self.1 * (t / 40.0).sin()
    }
    fn gradient(&self, t: f64, l: f64, v: f64) -> (f64, f64) {
        self.0.gradient(t, l, v)
    }
}

fn reference() -> Reference {
    Reference::Circular {
        radius: R0,
        omega: (MU / R0.powi(3)).sqrt(),
    }
}

/// A chain of `masses` along a direction out of the orbital plane (3-D), relative to the Kepler circle
/// of radius R0, spinning at `spin` rad/s about a tilted axis normal to it (so that the centrifugal
/// tension of the end body keeps every link taut and the motion smooth), the first link's rest length
/// `first`, the others `spacing` (m), each stretched by that tension; a small perturbation of every
/// velocity excites the axial and lateral modes.
fn spinning(masses: &[f64], spacing: f64, first: f64, spin: f64, c: f64) -> (Chain, Vec<f64>) {
    assert_eq!(
        c, 7070.0,
        "common::tilted_chain stretches the links for 7070 N"
    );
    common::tilted_chain(masses, spacing, first, spin, (MU / R0.powi(3)).sqrt())
}

/// Largest difference of two states: positions (m) and l, velocities and V_l scaled by 100 s.
fn max_diff(a: &[f64], b: &[f64], n: usize) -> f64 {
    let mut e = 0.0f64;
    for k in 0..n {
        for j in 0..3 {
            e = e.max((a[6 * k + j] - b[6 * k + j]).abs());
            e = e.max(100.0 * (a[6 * k + 3 + j] - b[6 * k + 3 + j]).abs());
        }
    }
    let il = idx_l(n);
    e.max((a[il] - b[il]).abs())
        .max(100.0 * (a[il + 1] - b[il + 1]).abs())
}

fn tsit45(model: &ChainModel, y0: &[f64], span: (f64, f64), rtol: f64) -> Vec<f64> {
    let n = model.chain.n();
    let settings = Settings {
        tol: tolerances(rtol, 1.0, 1.0, n, 1e3),
        h0: 1e-4,
        max_steps: 50_000_000,
        linear: LinearAlgebra::Sparse,
    };
    integrate(
        |t, y, dy| model.rhs(t, y, dy),
        Events::none(),
        y0,
        span,
        &settings,
        |_| Control::Continue,
    )
    .unwrap()
    .y
}

/// Settings that make every step h: tolerances so loose that every step is accepted and grows to
/// h_max = h.
fn fixed_step(method: RosenbrockMethod, axes: Axes, h: f64) -> RosenbrockSettings {
    RosenbrockSettings {
        method,
        tol: tether_deploy::solver::Tolerances::new(0.5, 1e30),
        axes,
        h0: h,
        h_max: h,
        max_steps: 100_000_000,
        breakpoints: Vec::new(),
    }
}

/// The Rosenbrock order conditions up to `order` (at most 4; Hairer & Wanner II, table IV.7.1) of the
/// weights `w` of a tableau: their residuals.
fn order_residuals(tab: &Tableau, w: &[f64; MAX_STAGES], order: usize) -> Vec<f64> {
    let s = tab.stages;
    let g = tab.gamma;
    let beta = |i: usize, j: usize| {
        if i == j {
            g
        } else {
            tab.alpha[i][j] + tab.gamma_ij[i][j]
        }
    };
    let betap: Vec<f64> = (0..s).map(|i| (0..i).map(|j| beta(i, j)).sum()).collect();
    let alpha: Vec<f64> = (0..s)
        .map(|i| (0..i).map(|j| tab.alpha[i][j]).sum())
        .collect();
    let mut r = vec![w[..s].iter().sum::<f64>() - 1.0];
    if order >= 2 {
        r.push((0..s).map(|i| w[i] * betap[i]).sum::<f64>() - (0.5 - g));
    }
    if order >= 3 {
        r.push((0..s).map(|i| w[i] * alpha[i] * alpha[i]).sum::<f64>() - 1.0 / 3.0);
        let t4: f64 = (0..s)
            .map(|i| (0..i).map(|j| w[i] * beta(i, j) * betap[j]).sum::<f64>())
            .sum();
        r.push(t4 - (1.0 / 6.0 - g + g * g));
    }
    if order >= 4 {
        // the four trees of order 4 (Hairer & Wanner, Solving ODEs II, Table IV.7.1)
        r.push((0..s).map(|i| w[i] * alpha[i].powi(3)).sum::<f64>() - 0.25);
        let mut t6 = 0.0;
        let mut t7 = 0.0;
        let mut t8 = 0.0;
        for i in 0..s {
            for j in 0..i {
                t6 += w[i] * alpha[i] * tab.alpha[i][j] * betap[j];
                t7 += w[i] * beta(i, j) * alpha[j] * alpha[j];
                for (k, bk) in betap[..j].iter().enumerate() {
                    t8 += w[i] * beta(i, j) * beta(j, k) * bk;
                }
            }
        }
        r.push(t6 - (1.0 / 8.0 - g / 3.0));
        r.push(t7 - (1.0 / 12.0 - g / 3.0));
        r.push(t8 - (1.0 / 24.0 - g / 2.0 + 1.5 * g * g - g * g * g));
    }
    r
}

#[test]
fn val_rosenbrock_tableaus_order_conditions_and_stability() {
    // Sums of a few O(1) coefficients given to 20 digits: their residuals are round-off.
    const ORDER_CONDITION_TOL: f64 = 1e-14;
    // RODAS3's method and embedded method are stiffly accurate: R(z) ~ c / z at infinity, so
    // |R(1e8 i)| ~ 1e-8; ROS34PW2's embedded method keeps R^(inf) = 0.478 (Rang & Angermann).
    const STIFF_LIMIT_TOL: f64 = 1e-6;
    for method in [
        RosenbrockMethod::Rodas3,
        RosenbrockMethod::Ros34Pw2,
        RosenbrockMethod::Rodas4,
    ] {
        let tab = Tableau::of(method);
        for r in order_residuals(&tab, &tab.b, tab.order) {
            assert!(r.abs() < ORDER_CONDITION_TOL, "{method:?}: residual {r:e}");
        }
        for r in order_residuals(&tab, &tab.b_hat, tab.embedded_order) {
            assert!(
                r.abs() < ORDER_CONDITION_TOL,
                "{method:?} embedded: residual {r:e}"
            );
        }
        // the embedded method is not of the method's order (else the estimate would vanish)
        let missing = order_residuals(&tab, &tab.b_hat, tab.order);
        assert!(
            missing.iter().any(|r| r.abs() > 1e-3),
            "{method:?}: the embedded method satisfies the order-{} conditions: {missing:?}",
            tab.order
        );
        // nor is a method of order 3 of order 4 (the order-4 conditions can fail; those of order 5
        // are not written out)
        let beyond = order_residuals(&tab, &tab.b, tab.order + 1);
        assert!(
            tab.order >= 4 || beyond.iter().any(|r| r.abs() > 1e-3),
            "{method:?}: satisfies the order-{} conditions: {beyond:?}",
            tab.order + 1
        );
        // A-stable on the imaginary axis, and L-stable
        for k in 0..400 {
            let y = 10f64.powf(-3.0 + 0.03 * k as f64);
            let r = tab.stability((0.0, y), false);
            assert!(r.0.hypot(r.1) <= 1.0 + 1e-12, "{method:?}: |R({y} i)| > 1");
        }
        let r = tab.stability((0.0, 1e8), false);
        assert!(
            r.0.hypot(r.1) < STIFF_LIMIT_TOL,
            "{method:?}: R(inf) = {r:?}"
        );
        let rh = tab.stability((0.0, 1e8), true);
        match method {
            RosenbrockMethod::Rodas3 | RosenbrockMethod::Rodas4 => {
                assert!(rh.0.hypot(rh.1) < STIFF_LIMIT_TOL)
            }
            RosenbrockMethod::Ros34Pw2 => assert!((rh.0.hypot(rh.1) - 0.478).abs() < 1e-3),
        }
    }
    // RODAS4 is entered in the u-form of rodas.f; the published form derived from it must give back
    // the stage times c_i and the weights d_i of f_t printed beside it (rodas.f, Hairer & Wanner), which
    // the u-form does not contain: a check of the entered a and c to DERIVED_TOL (their entries, up to
    // 34 in size, go through two triangular inversions and products over six stages: round-off, measured
    // 6.7e-16; a digit mistyped in about the 12th place or before shows)
    const DERIVED_TOL: f64 = 1e-12;
    let tab = Tableau::of(RosenbrockMethod::Rodas4);
    let printed_c = [0.0, 0.386, 0.21, 0.63, 1.0, 1.0];
    let printed_d = [0.25, -0.1043, 0.1035, -0.3620000000000023e-1, 0.0, 0.0];
    let worst = (0..6)
        .map(|i| {
            (tab.t[i] - printed_c[i])
                .abs()
                .max((tab.gamma_sum[i] - printed_d[i]).abs())
        })
        .fold(0.0, f64::max);
    eprintln!("RODAS4: derived stage times and f_t weights within {worst:.1e} of rodas.f's");
    for i in 0..6 {
        assert!(
            (tab.t[i] - printed_c[i]).abs() < DERIVED_TOL,
            "RODAS4 stage time {i}: {} against {}",
            tab.t[i],
            printed_c[i]
        );
        assert!(
            (tab.gamma_sum[i] - printed_d[i]).abs() < DERIVED_TOL,
            "RODAS4 d_{i}: {} against {}",
            tab.gamma_sum[i],
            printed_d[i]
        );
    }
    // negative control: one weight off by 1e-3 breaks the first condition by as much
    let mut tab = Tableau::of(RosenbrockMethod::Rodas3);
    tab.b[0] += 1e-3;
    let r = order_residuals(&tab, &tab.b, 3);
    assert!((r[0] - 1e-3).abs() < 1e-12);
}

/// The set-up of the order tests: a spinning (taut, smooth) releasing 6-point chain in 3-D (its
/// parameters, chain and state) and a brake that varies in time, so that f_t matters.
fn order_case() -> (ChainParams, Chain, Vec<f64>, Varying) {
    let params = ChainParams::new(MU, 7070.0, 0.0, 0.3).unwrap();
    let (chain, y0) = spinning(
        &[16.0, 0.2, 0.2, 0.2, 0.2, 10.0],
        800.0,
        300.0,
        0.01,
        7070.0,
    );
    let l0 = y0[idx_l(chain.n())];
    let brake = Varying(
        Affine {
            f0: 10.0 * 0.01f64.powi(2) * l0,
            l_ref: l0,
            p_l: 0.243,
            p_v: 7.824,
        },
        0.05,
    );
    (params, chain, y0, brake)
}

/// The final state of `method` at the fixed step h over `span`.
fn fixed_run(
    model: &ChainModel,
    y0: &[f64],
    span: (f64, f64),
    method: RosenbrockMethod,
    axes: Axes,
    h: f64,
) -> Vec<f64> {
    let mut hh = h;
    integrate_rosenbrock(
        model,
        Events::none(),
        y0,
        span,
        &fixed_step(method, axes, h),
        &mut hh,
        |_| Control::Continue,
    )
    .unwrap()
    .y
}

#[test]
fn val_rosenbrock_observed_orders() {
    // A spinning (taut, smooth) releasing 6-point chain in 3-D under a brake that varies in time (f_t
    // matters), 200 s, no events, at fixed steps h, h/2, h/4 with h omega <= 0.2 for its top axial mode
    // (~20 rad/s) and h p_V / m_i <= 0.5 for the reel at the largest, so that the steps resolve every
    // mode and the classical order 3 shows: h = 0.01 s for RODAS3 (from 0.02 s it is still
    // pre-asymptotic: 2.81), 0.02 s for ROS34PW2 (whose errors are ten times smaller, and would reach
    // the reference's floor at 0.0025 s). Reference: Tsit45 at rtol 1e-13; its difference from the run
    // at rtol 1e-12 (which bounds the error of the more accurate run) must be below the smallest error
    // measured. The observed orders over both halvings, for both methods and both axes, must be within
    // ORDER_TOL of 3.
    //
    // RODAS4 (order 4): its errors reach the reference's floor from h = 0.01 s on (the floor is about
    // the round-off of the fixed-step runs themselves: runs at h/2^k differ by ~1e-8 from h = 0.01 s
    // on), so its asymptotic order cannot be shown here. Measured from h = 0.16 to 0.02 s (h omega = 3.2
    // .. 0.4): observed orders 3.23, 3.33, 3.60 (turning axes), rising toward 4 as h falls. Asserted,
    // from h = 0.08 s, both axes: the observed orders lie above the band accepted for order 3 (3 +-
    // ORDER_TOL) and below 4 + ORDER_TOL. Its order conditions (all eight of order 4, to round-off) are
    // in `val_rosenbrock_tableaus_order_conditions_and_stability`.
    const ORDER_TOL: f64 = 0.2;
    let (params, chain, y0, brake) = order_case();
    let n = chain.n();
    let model = ChainModel {
        params: &params,
        chain: &chain,
        mechanism: Mechanism::Release(&brake),
        reference: reference(),
    };
    let span = (0.0, 200.0);
    let exact = tsit45(&model, &y0, span, 1e-13);
    let floor = max_diff(&exact, &tsit45(&model, &y0, span, 1e-12), n);
    for (method, h) in [
        (RosenbrockMethod::Rodas3, 0.01),
        (RosenbrockMethod::Ros34Pw2, 0.02),
        (RosenbrockMethod::Rodas4, 0.08),
    ] {
        // the accepted band of observed orders
        let (lo, hi) = match Tableau::of(method).order {
            3 => (3.0 - ORDER_TOL, 3.0 + ORDER_TOL),
            _ => (3.0 + ORDER_TOL, 4.0 + ORDER_TOL),
        };
        for axes in [Axes::Turning, Axes::Inertial] {
            let errs: Vec<f64> = [h, h / 2.0, h / 4.0]
                .iter()
                .map(|&h| max_diff(&fixed_run(&model, &y0, span, method, axes, h), &exact, n))
                .collect();
            let p1 = (errs[0] / errs[1]).log2();
            let p2 = (errs[1] / errs[2]).log2();
            eprintln!(
                "{method:?} {axes:?}: errors {errs:?} (reference floor {floor:.1e}), observed orders {p1:.3} {p2:.3}"
            );
            assert!(errs[2] > floor, "the reference is not accurate enough");
            assert!(
                [p1, p2].iter().all(|p| *p > lo && *p < hi),
                "{method:?} {axes:?}: orders {p1} {p2} outside ({lo}, {hi})"
            );
        }
    }
}

/// A 3-D chain of 7 points with link 3 slack (shortened), for the linear-algebra checks.
fn test_chain() -> (Chain, Vec<f64>) {
    let (chain, mut y) = spinning(
        &[16.0, 0.3, 0.2, 0.25, 0.2, 0.3, 10.0],
        700.0,
        40.0,
        0.01,
        7070.0,
    );
    // pull point 4 back toward point 3: link 3 slack, link 4 more stretched
    for j in 0..3 {
        let d = y[6 * 4 + j] - y[6 * 3 + j];
        y[6 * 4 + j] -= 0.01 * d;
    }
    let n = chain.n();
    y[idx_l(n) + 1] = 0.7;
    (chain, y)
}

/// The dense matrix I / tau - J with J from the model's Jacobian-vector product, column by column.
fn stage_matrix_dense(model: &ChainModel, t: f64, y: &[f64], tau: f64) -> DMatrix<f64> {
    let len = y.len();
    let mut a = DMatrix::<f64>::zeros(len, len);
    let mut e = vec![0.0; len];
    let mut col = vec![0.0; len];
    for j in 0..len {
        e.fill(0.0);
        e[j] = 1.0;
        model.jvp(t, y, &e, &mut col);
        for i in 0..len {
            a[(i, j)] = -col[i] + if i == j { 1.0 / tau } else { 0.0 };
        }
    }
    a
}

#[test]
fn val_rosenbrock_stage_solve_matches_a_dense_solve() {
    // The reduced block-tridiagonal solve with the mechanism's border against nalgebra's dense LU of the
    // full (6 n + 4)-matrix built column by column from ChainModel::jvp, releasing and locked, with a
    // slack link, at tau from 1e-3 s (the identity dominates) to 50 s (the links and the reel
    // dominate). Backward error |A u - r| / (|A| |u| + |r|): a backward-stable dense LU leaves ~eps;
    // the reduction recovers u_v = P u_q - r_q, which rounds at eps |r_q| and leaves a velocity-row
    // residual of eps |r_q| / tau, 1e3 eps at tau = 1e-3 s (measured 1.5e-13): BACKWARD_TOL 1e-12.
    // Forward difference from the dense solution: bounded by cond(A) times the backward errors; the
    // reduced matrix M P^2 - K is itself worse conditioned than A at large tau (the rigid motions of
    // the chain against M / tau^2; the u_v recovery at small tau), measured up to 7e-14 cond(A): 1e-12 cond(A).
    const BACKWARD_TOL: f64 = 1e-12;
    const FORWARD_PER_COND: f64 = 1e-12;
    let params = ChainParams::new(MU, 7070.0, 0.0, 0.3).unwrap();
    let (chain, y) = test_chain();
    let brake = Affine {
        f0: 0.1,
        l_ref: 0.0,
        p_l: 0.243,
        p_v: 7.824,
    };
    let len = y.len();
    let r: Vec<f64> = (0..len)
        .map(|i| ((i * 7919) % 101) as f64 / 50.0 - 1.0)
        .collect();
    for mechanism in [Mechanism::Release(&brake), Mechanism::Locked] {
        let model = ChainModel {
            params: &params,
            chain: &chain,
            mechanism,
            reference: reference(),
        };
        for tau in [1e-3, 0.5, 50.0] {
            let a = stage_matrix_dense(&model, 30.0, &y, tau);
            let dense = a
                .clone()
                .lu()
                .solve(&DVector::from_column_slice(&r))
                .unwrap();
            let mut ours = vec![0.0; len];
            StageMatrix::new(&model, 30.0, &y, tau)
                .unwrap()
                .solve(&r, &mut ours);
            let ours = DVector::from_column_slice(&ours);
            let rv = DVector::from_column_slice(&r);
            let backward =
                |x: &DVector<f64>| (&a * x - &rv).amax() / (a.amax() * x.amax() + rv.amax());
            let sv = a.clone().singular_values();
            let cond = sv.max() / sv.min();
            let forward = (&ours - &dense).amax() / dense.amax();
            eprintln!(
                "tau {tau}: backward error ours {:.2e}, dense LU {:.2e}; forward difference {forward:.2e}, cond {cond:.2e}",
                backward(&ours),
                backward(&dense)
            );
            assert!(
                backward(&ours) < BACKWARD_TOL,
                "tau {tau}: {:e}",
                backward(&ours)
            );
            assert!(forward < FORWARD_PER_COND * cond, "tau {tau}: {forward:e}");
        }
    }
}

#[test]
fn val_blocktri_matches_a_dense_solve_and_reports_singular_pivots() {
    // Random block-tridiagonal matrices: a symmetric positive definite one (B^T B + I, with B
    // block bidiagonal) and a non-symmetric diagonally dominant one, 40 blocks, against nalgebra's dense
    // LU. Both are well conditioned (below 1e3 here), so the solves agree to 1e-12.
    const SOLVE_TOL: f64 = 1e-12;
    let n = 40;
    let mut seed = 12345u64;
    let mut rnd = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut random3 = || Matrix3::from_fn(|_, _| rnd());
    let dense_of = |t: &BlockTridiagonal| {
        let mut a = DMatrix::<f64>::zeros(3 * n, 3 * n);
        for k in 0..n {
            a.view_mut((3 * k, 3 * k), (3, 3)).copy_from(&t.diag[k]);
            if k + 1 < n {
                a.view_mut((3 * k, 3 * k + 3), (3, 3))
                    .copy_from(&t.upper[k]);
                a.view_mut((3 * k + 3, 3 * k), (3, 3))
                    .copy_from(&t.lower[k]);
            }
        }
        a
    };
    // SPD: A = B^T B + I with B lower block bidiagonal (diagonal D_k, sub-diagonal E_k)
    let d: Vec<Matrix3<f64>> = (0..n).map(|_| random3()).collect();
    let e: Vec<Matrix3<f64>> = (0..n - 1).map(|_| random3()).collect();
    let mut spd = BlockTridiagonal::new(n);
    for k in 0..n {
        let mut blk = d[k].transpose() * d[k] + Matrix3::identity();
        if k + 1 < n {
            blk += e[k].transpose() * e[k];
            spd.upper[k] = e[k].transpose() * d[k + 1];
            spd.lower[k] = spd.upper[k].transpose();
        }
        spd.diag[k] = blk;
    }
    let mut dd = BlockTridiagonal::new(n);
    for k in 0..n {
        dd.diag[k] = random3() + Matrix3::identity() * 4.0;
        if k + 1 < n {
            dd.upper[k] = random3();
            dd.lower[k] = random3();
        }
    }
    for mut m in [spd, dd] {
        let a = dense_of(&m);
        let b: Vec<f64> = (0..3 * n).map(|i| (i as f64 * 0.37).sin()).collect();
        let x_dense = a
            .clone()
            .lu()
            .solve(&DVector::from_column_slice(&b))
            .unwrap();
        m.factor().unwrap();
        let mut x = b.clone();
        m.solve(&mut x);
        let err = x
            .iter()
            .zip(x_dense.iter())
            .fold(0.0f64, |s, (p, q)| s.max((p - q).abs()));
        let scale = x_dense.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        assert!(
            err < SOLVE_TOL * scale,
            "difference {err:e} (scale {scale})"
        );
        // and the product of the stored blocks gives b back
        let mut ax = vec![0.0; 3 * n];
        m.mul(&x, &mut ax);
        let res = ax
            .iter()
            .zip(&b)
            .fold(0.0f64, |s, (p, q)| s.max((p - q).abs()));
        assert!(res < SOLVE_TOL * scale, "residual {res:e}");
        // the right-hand side given block by block (the stage solve's fused form): the same
        // operations, so the same bits
        let mut x_from = vec![f64::NAN; 3 * n];
        m.solve_from(&mut x_from, |_, k| {
            Vector3::new(b[3 * k], b[3 * k + 1], b[3 * k + 2])
        });
        assert!(
            x_from
                .iter()
                .zip(&x)
                .all(|(p, q)| p.to_bits() == q.to_bits()),
            "solve_from differs from solve"
        );
    }
    // negative control: a zero pivot block is reported with its block row
    let mut sing = BlockTridiagonal::new(3);
    for k in 0..3 {
        sing.diag[k] = Matrix3::identity();
    }
    sing.diag[1] = Matrix3::zeros();
    assert_eq!(sing.factor(), Err(SingularPivot(1)));
}

#[test]
fn val_rosenbrock_rates_match_the_model() {
    // With every link's status as it is at the state, the integrator's rates are the model's right-hand
    // side; they compute gravity and the links with fewer divisions, so they agree to round-off: 1e-13
    // of each group's scale (velocities, accelerations, the mechanism's rates).
    const RATES_TOL: f64 = 1e-13;
    let params = ChainParams::new(MU, 7070.0, 0.0, 0.3).unwrap();
    let (chain, y) = test_chain();
    let brake = Affine {
        f0: 0.1,
        l_ref: 0.0,
        p_l: 0.243,
        p_v: 7.824,
    };
    let n = chain.n();
    let model = ChainModel {
        params: &params,
        chain: &chain,
        mechanism: Mechanism::Release(&brake),
        reference: reference(),
    };
    let rest = |k: usize| chain.rest(k, y[idx_l(n)]);
    let taut: Vec<bool> = (0..n - 1)
        .map(|k| {
            let d: f64 = (0..3)
                .map(|j| (y[6 * k + 6 + j] - y[6 * k + j]).powi(2))
                .sum::<f64>()
                .sqrt();
            d >= rest(k)
        })
        .collect();
    assert!(taut.iter().any(|t| !t), "the test chain has a slack link");
    let mut a = vec![0.0; y.len()];
    let mut b = vec![0.0; y.len()];
    model.rhs(30.0, &y, &mut a);
    rates_with_status(&model, 30.0, &y, &taut, &mut b);
    let group = |idx: &dyn Fn(usize) -> bool| {
        let scale = (0..y.len())
            .filter(|&i| idx(i))
            .fold(0.0f64, |m, i| m.max(a[i].abs()));
        (0..y.len())
            .filter(|&i| idx(i))
            .fold(0.0f64, |m, i| m.max((a[i] - b[i]).abs()))
            / scale
    };
    let vel = group(&|i| i < 6 * n && i % 6 < 3);
    let acc = group(&|i| i < 6 * n && i % 6 >= 3);
    let mech = group(&|i| i >= 6 * n);
    assert!(
        vel < RATES_TOL && acc < RATES_TOL && mech < RATES_TOL,
        "{vel:e} {acc:e} {mech:e}"
    );
    // a link marked taut while slack pulls (the law extended into compression): it pushes here
    let all = vec![true; n - 1];
    rates_with_status(&model, 30.0, &y, &all, &mut b);
    assert!((0..y.len()).any(|i| (a[i] - b[i]).abs() > 1e-6));
}

#[test]
fn val_rosenbrock_energy_ledger() {
    // (a) Mechanism locked: the work integrals stay exactly 0 and the energy is conserved; the method
    // dissipates what it does not resolve, so the drift is bounded through the tolerance: over 1000 s
    // of the perturbed spinning chain at rtol 1e-4, 1e-5, 1e-6 the relative energy drift must fall with
    // the tolerance and stay below DRIFT_PER_RTOL times it (measured 0.9e-5 to 1.4e-5 times rtol; the
    // energy is -5e8 J, dominated by the orbit, so 1e-14 of it, reached from rtol 1e-8 on, is the
    // round-off of its evaluation). (b) Releasing: E + W_brake + W_rest is the invariant; the same
    // bound (measured 1.8e-6 to 3e-7 times rtol).
    const DRIFT_PER_RTOL: f64 = 1e-4;
    let params = ChainParams::new(MU, 7070.0, 0.0, 0.3).unwrap();
    let (chain, y0) = spinning(
        &[16.0, 0.2, 0.2, 0.2, 0.2, 10.0],
        800.0,
        300.0,
        0.01,
        7070.0,
    );
    let n = chain.n();
    let il = idx_l(n);
    let l0 = y0[il];
    let brake = Affine {
        f0: 10.0 * 0.01f64.powi(2) * l0,
        l_ref: l0,
        p_l: 0.243,
        p_v: 7.824,
    };
    for release in [false, true] {
        let model = ChainModel {
            params: &params,
            chain: &chain,
            mechanism: if release {
                Mechanism::Release(&brake)
            } else {
                Mechanism::Locked
            },
            reference: reference(),
        };
        let e0 = model.energy_with_work(0.0, &y0);
        let mut drifts = Vec::new();
        for rtol in [1e-4, 1e-5, 1e-6] {
            let settings = RosenbrockSettings {
                method: RosenbrockMethod::Rodas3,
                tol: tolerances(rtol, 1.0, 1.0, n, 1e3),
                axes: Axes::Turning,
                h0: 1e-3,
                h_max: 100.0,
                max_steps: 10_000_000,
                breakpoints: Vec::new(),
            };
            let mut h = 0.0;
            let out = integrate_rosenbrock(
                &model,
                Events::none(),
                &y0,
                (0.0, 1000.0),
                &settings,
                &mut h,
                |_| Control::Continue,
            )
            .unwrap();
            if !release {
                assert_eq!((out.y[il + 2], out.y[il + 3]), (0.0, 0.0));
            }
            let drift = ((model.energy_with_work(1000.0, &out.y) - e0) / e0).abs();
            eprintln!("release {release}, rtol {rtol:e}: relative drift {drift:.3e}");
            assert!(drift < DRIFT_PER_RTOL * rtol, "{drift:e} at rtol {rtol:e}");
            drifts.push(drift);
        }
        assert!(
            drifts[1] < drifts[0] && drifts[2] < drifts[1],
            "the drift falls with the tolerance: {drifts:?}"
        );
    }
}

#[test]
fn val_rosenbrock_axes_agree() {
    // Turning and inertial axes integrate the same equations: at rtol 1e-10 both agree with Tsit45 at
    // rtol 1e-12 to 1e-5 (m, and m/s times 100 s) after 200 s of the releasing spinning chain.
    const AGREE_TOL: f64 = 1e-5;
    let params = ChainParams::new(MU, 7070.0, 0.0, 0.3).unwrap();
    let (chain, y0) = spinning(&[16.0, 0.2, 0.2, 0.2, 10.0], 800.0, 300.0, 0.01, 7070.0);
    let n = chain.n();
    let l0 = y0[idx_l(n)];
    let brake = Varying(
        Affine {
            f0: 10.0 * 0.01f64.powi(2) * l0,
            l_ref: l0,
            p_l: 0.243,
            p_v: 7.824,
        },
        0.05,
    );
    let model = ChainModel {
        params: &params,
        chain: &chain,
        mechanism: Mechanism::Release(&brake),
        reference: reference(),
    };
    let exact = tsit45(&model, &y0, (0.0, 200.0), 1e-12);
    for axes in [Axes::Turning, Axes::Inertial] {
        let settings = RosenbrockSettings {
            method: RosenbrockMethod::Rodas3,
            tol: tolerances(1e-10, 1.0, 1.0, n, 1e3),
            axes,
            h0: 1e-3,
            h_max: 100.0,
            max_steps: 10_000_000,
            breakpoints: Vec::new(),
        };
        let mut h = 0.0;
        let (out, stats) = integrate_rosenbrock_stats(
            &model,
            Events::none(),
            &y0,
            (0.0, 200.0),
            &settings,
            &mut h,
            |_| Control::Continue,
        )
        .unwrap();
        let d = max_diff(&out.y, &exact, n);
        eprintln!("{axes:?}: {} steps, difference {d:.3e}", stats.accepted);
        assert!(d < AGREE_TOL, "{axes:?}: {d:e}");
    }
}

/// A chain scenario that is not a paper case: other masses, orbit, law (24) coefficients, length,
/// segment, stiffness, mechanism and a 3-D separation error.
const NON_PAPER: &str = r#"
title = "non-paper chain case for the Rosenbrock tests"
kind = "chain"

[system]
m1_kg = 22.0
m2_kg = 9.0
rho_kg_per_km = 0.22

[orbit]
altitude_km = 900.0

[initial]
V0_m_per_s = 2.2
L0_m = 0.01

[law]
kind = "law24"
a = 4.0
b = 4.0
L_end_km = 20.0
F_min_N = 0.02

[stop]
kind = "length_and_rate"
delta_l_m = 30.0
delta_V_m_per_s = 0.01
t_max_s = 40000.0

[solver]
rtol = 1e-10

[chain]
segment_km = 2.0
stiffness_N = 6000.0
m_i_kg = 0.4
p_l_N_per_m = 0.25
p_V_N_s_per_m = 8.0
d_theta_deg = -5.0
d_beta_deg = 3.0
method = "tsit45"
rtol = 1e-7
dt_out_s = 20.0
"#;

#[test]
fn val_rosenbrock_deployment_agrees_with_tsit45() {
    // The whole simulation (insertions, mechanism switches, link events, the program's breakpoints) of
    // the non-paper case with RODAS3 at its default tolerance, and RODAS4 at that tolerance (the one at
    // which it meets the bar on the paper cases, validation/CHAIN.md "Fourth pass"), against Tsit45 at
    // rtol 1e-10: the measures within the accuracy bar of issue 14 (1 % or 1 cm / 0.01 deg, whichever is
    // larger), and every insertion located within INSERTION_TOL of Tsit45's (the insertion time moves
    // with the state's error: a length error of 1 mm at a release rate of ~0.5 m/s is 2 ms; measured
    // 1e-3 s).
    const BAR_REL: f64 = 0.01;
    const BAR_M: f64 = 0.01;
    const BAR_DEG: f64 = 0.01;
    const INSERTION_TOL: f64 = 0.05;
    let cs = Scenario::parse("non_paper.toml", NON_PAPER)
        .unwrap()
        .chain()
        .unwrap()
        .case;
    // each method run once: its measures (as `run_case` reduces them) and its insertions
    let run = |method: ChainMethod, rtol: f64| {
        let (spec, sep) = Variant::Method(method, rtol).apply(&cs).unwrap();
        let (prog, run) = cs.run_with(&spec, &sep, |_, _| {}).unwrap();
        let errors = errors(&spec, &prog, &run);
        let swing = swing(&run, spec.orbit.omega());
        (errors, swing, run)
    };
    let (ref_errors, ref_swing, run_t) = run(ChainMethod::Explicit, 1e-10);
    let rodas4 = ChainMethod::Rosenbrock {
        method: RosenbrockMethod::Rodas4,
        rtol: Some(ChainMethod::RODAS3_RTOL),
    };
    for method in [method_named("rodas3"), rodas4] {
        let label = method.label();
        let (our_errors, our_swing, run_r) = run(method, cs.spec.rtol);
        for (name, a, b, floor) in [
            (
                "final length error",
                our_errors.final_length_error_m,
                ref_errors.final_length_error_m,
                BAR_M,
            ),
            (
                "max length error",
                our_errors.max_length_error_m,
                ref_errors.max_length_error_m,
                BAR_M,
            ),
            (
                "end-body offset",
                our_errors.end_body_offset_m,
                ref_errors.end_body_offset_m,
                BAR_M,
            ),
            (
                "final swing in plane (deg)",
                our_swing.in_plane_rad.to_degrees(),
                ref_swing.in_plane_rad.to_degrees(),
                BAR_DEG,
            ),
            (
                "final swing out of plane (deg)",
                our_swing.out_of_plane_rad.to_degrees(),
                ref_swing.out_of_plane_rad.to_degrees(),
                BAR_DEG,
            ),
        ] {
            eprintln!("{name}: {label} {a:.6e}, Tsit45 {b:.6e}");
            assert!(
                (a - b).abs() <= (BAR_REL * b.abs()).max(floor),
                "{label}, {name}: {a} vs {b}"
            );
        }
        let points = |r: &ChainRun| r.samples.last().map_or(0, |s| s.n);
        assert_eq!(points(&run_r), points(&run_t));
        // the insertions, located as events: the same count, at the same times
        assert_eq!(run_r.insertions.len(), run_t.insertions.len());
        let worst = run_r
            .insertions
            .iter()
            .zip(&run_t.insertions)
            .map(|(a, b)| (a.t - b.t).abs())
            .fold(0.0, f64::max);
        eprintln!(
            "{label}: {} insertions, largest time difference {worst:.3e} s; switches {} vs {}",
            run_r.insertions.len(),
            run_r.switches.len(),
            run_t.switches.len()
        );
        assert!(
            worst < INSERTION_TOL,
            "{label}: insertion times differ by {worst} s"
        );
    }
}

#[test]
fn val_rosenbrock_refuses_bad_input() {
    let (chain, y0) = spinning(&[16.0, 0.2, 10.0], 800.0, 300.0, 0.01, 7070.0);
    let n = chain.n();
    let ok = RosenbrockSettings {
        method: RosenbrockMethod::Rodas3,
        tol: tolerances(1e-6, 1.0, 1.0, n, 1e3),
        axes: Axes::Turning,
        h0: 1e-3,
        h_max: 100.0,
        max_steps: 1000,
        breakpoints: Vec::new(),
    };
    let run = |params: &ChainParams, settings: &RosenbrockSettings, y: &[f64]| {
        let model = ChainModel {
            params,
            chain: &chain,
            mechanism: Mechanism::Locked,
            reference: reference(),
        };
        let mut h = 0.0;
        integrate_rosenbrock(
            &model,
            Events::none(),
            y,
            (0.0, 10.0),
            settings,
            &mut h,
            |_| Control::Continue,
        )
    };
    let field = |r: Result<tether_deploy::solver::Outcome, SolverError>| match r {
        Err(SolverError::Setting { field, .. }) => field,
        other => panic!("expected a setting error, got {:?}", other.map(|o| o.t)),
    };
    let damped = ChainParams::new(MU, 7070.0, 10.0, 0.3).unwrap();
    let params = ChainParams::new(MU, 7070.0, 0.0, 0.3).unwrap();
    assert_eq!(field(run(&damped, &ok, &y0)), "damping");
    let mut s = ok.clone();
    s.tol.rtol = 0.0;
    assert_eq!(field(run(&params, &s, &y0)), "rtol");
    let mut s = ok.clone();
    s.h0 = -1.0;
    assert_eq!(field(run(&params, &s, &y0)), "h0");
    let mut s = ok.clone();
    s.tol.atol = vec![1.0, 2.0];
    assert_eq!(field(run(&params, &s, &y0)), "atol");
    assert_eq!(field(run(&params, &ok, &y0[1..])), "y0");
    // too many steps: a failure naming the time
    let mut s = ok.clone();
    s.max_steps = 3;
    s.h_max = 1e-3;
    assert!(matches!(
        run(&params, &s, &y0),
        Err(SolverError::Failed { .. })
    ));
}

/// The chain method of a scenario's `[chain] method` name, with sparse linear algebra and the method's
/// default setting.
fn method_named(name: &str) -> ChainMethod {
    use tether_deploy::scenario::chain::chain_method;
    use tether_deploy::scenario::schema::{LinearAlgebraName, MethodName};
    let m: MethodName = name.parse().unwrap_or_else(|e| panic!("{name}: {e}"));
    chain_method(m, LinearAlgebraName::Sparse, None)
}
