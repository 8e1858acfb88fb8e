//! Analytic checks of the nominal model: the coefficient identities and limits the paper states, the
//! kinematics of eqs. (3), (11), (13), (15), the planar reduction and the beta -> -beta symmetry.

use num_dual::{first_derivative, Dual64};
use tether_deploy::nominal::coefficients::{
    delta, delta1, delta2, delta_rates, j_e, m1, m_e, r_e, v_e,
};
use tether_deploy::nominal::equations::accelerations;
use tether_deploy::nominal::lagrangian::{
    accelerations_lagrange, angular_velocity_eq11, kinetic_energy, kinetic_energy_inertial,
    relative_positions, relative_velocities, Gravity,
};
use tether_deploy::params::{Earth, Orbit, SystemParams};

/// Several parameter sets, none of them the paper's, spanning light and heavy tethers and both mass orders.
fn systems() -> Vec<SystemParams> {
    [
        (20.0, 10.0, 0.2e-3),
        (3.0, 7.5, 0.05e-3),
        (500.0, 2.0, 1.0e-3),
        (1.0, 1.0, 0.01e-3),
        (12.0, 40.0, 0.0),
    ]
    .iter()
    .map(|&(a, b, c)| SystemParams::new(a, b, c).unwrap())
    .collect()
}

fn lengths(sys: &SystemParams) -> Vec<f64> {
    let lmax = sys.max_length().min(200e3);
    [1e-3, 0.01, 0.1, 0.3, 0.6, 0.9]
        .iter()
        .map(|f| f * lmax)
        .collect()
}

/// Round-off level for coefficient identities evaluated in f64 (a few ulps of the largest term).
const COEF_TOL: f64 = 1e-13;

#[test]
fn val_analytic_dje_dl_equals_2_l_ve() {
    // Stated after eq. (19): dJ_e/dL = 2 L v_e; checked by forward-mode AD of J_e.
    for sys in systems() {
        for l in lengths(&sys) {
            let (_, dj) = first_derivative(|x: Dual64| j_e(&sys, x), l);
            let expect = 2.0 * l * v_e(&sys, l);
            assert!(
                (dj - expect).abs() <= COEF_TOL * expect.abs(),
                "L={l}: {dj} vs {expect}"
            );
        }
    }
}

#[test]
fn val_analytic_centre_of_mass_and_distances() {
    // Delta_1 + Delta_2 = L; m1 Delta_1 - m2 Delta_2 - rho L Delta = 0 (C is the centre of mass, eq. 2);
    // Delta = L/2 - Delta_1 (eq. 12); the rates (13) are the time derivatives of Delta_1, Delta_2; and
    // R_e = rho L' dDelta/dt (after eq. 22).
    for sys in systems() {
        for l in lengths(&sys) {
            let (d1, d2, d) = (delta1(&sys, l), delta2(&sys, l), delta(&sys, l));
            assert!((d1 + d2 - l).abs() <= COEF_TOL * l);
            assert!((d - (0.5 * l - d1)).abs() <= COEF_TOL * l);
            let moment = m1(&sys, l) * d1 - sys.m2() * d2 - sys.rho() * l * d;
            assert!(
                moment.abs() <= COEF_TOL * sys.total_mass() * l,
                "moment {moment}"
            );
            let ld = 2.7;
            let (r1, r2) = delta_rates(&sys, l, ld);
            let (_, dd1) = first_derivative(|x: Dual64| delta1(&sys, x), l);
            let (_, dd2) = first_derivative(|x: Dual64| delta2(&sys, x), l);
            let (_, ddelta) = first_derivative(|x: Dual64| delta(&sys, x), l);
            assert!((r1 - dd1 * ld).abs() <= COEF_TOL * ld);
            assert!((r2 - dd2 * ld).abs() <= COEF_TOL * ld);
            let re = r_e(&sys, l, ld);
            assert!(
                (re - sys.rho() * ld * ddelta * ld).abs()
                    <= COEF_TOL * sys.rho() * ld * ld + 1e-300
            );
        }
    }
}

#[test]
fn val_analytic_je_is_the_moment_of_inertia_about_c() {
    // J_e of eq. (19) equals m1 Delta_1^2 + m2 Delta_2^2 + (tether about C: rho L Delta^2 + rho L^3/12).
    for sys in systems() {
        for l in lengths(&sys) {
            let direct = m1(&sys, l) * delta1(&sys, l).powi(2)
                + sys.m2() * delta2(&sys, l).powi(2)
                + sys.rho() * l * delta(&sys, l).powi(2)
                + sys.rho() * l.powi(3) / 12.0;
            let je = j_e(&sys, l);
            assert!((je - direct).abs() <= COEF_TOL * je, "{je} vs {direct}");
        }
    }
}

#[test]
fn val_analytic_massive_base_limit() {
    // m1^0 >> m2, rho L: M_e -> m2 + L rho, v_e -> m2 + L rho/2, J_e -> L^2 (m2 + L rho/3) (text after eq. 22).
    // With m1^0 = 1e9 m2 the relative corrections are O((m2 + rho L)/m1^0) = 1e-9 (or less); the tolerance
    // 3e-9 allows the largest of them, (m2 + rho L)/m1^0 with rho L = 2 m2.
    let (m2, rho) = (10.0, 0.2e-3);
    let sys = SystemParams::new(1e10, m2, rho).unwrap();
    for l in [10.0, 1e3, 3e4, 1e5] {
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        let bound = 3.0 * (m2 + rho * l) / sys.m1_0();
        assert!(rel(m_e(&sys, l), m2 + l * rho) <= bound);
        assert!(rel(v_e(&sys, l), m2 + l * rho / 2.0) <= bound);
        assert!(rel(j_e(&sys, l), l * l * (m2 + l * rho / 3.0)) <= bound);
    }
}

#[test]
fn val_analytic_weightless_dumbbell_limit() {
    // rho -> 0: the classical weightless dumbbell, M_e = v_e = m1 m2 / M (reduced mass), J_e = m_red L^2,
    // R_e = 0; exact at rho = 0, and continuous: at rho = 1e-12 kg/m the change is O(rho L / m).
    for (m10, m2) in [(20.0, 10.0), (3.0, 50.0), (1.0, 1.0)] {
        let sys = SystemParams::new(m10, m2, 0.0).unwrap();
        let mred = m10 * m2 / (m10 + m2);
        for l in [1.0, 500.0, 3e4] {
            assert!((m_e(&sys, l) - mred).abs() <= COEF_TOL * mred);
            assert!((v_e(&sys, l) - mred).abs() <= COEF_TOL * mred);
            assert!((j_e(&sys, l) - mred * l * l).abs() <= COEF_TOL * mred * l * l);
            assert_eq!(r_e(&sys, l, 3.0), 0.0);
            let near = SystemParams::new(m10, m2, 1e-12).unwrap();
            assert!((v_e(&near, l) - mred).abs() <= 10.0 * 1e-12 * l + COEF_TOL * mred);
        }
        // and the dumbbell equations: L'' = L((theta'+Omega)^2 + 3 Omega^2 cos^2 theta - Omega^2) - F/m_red
        let orbit = Orbit::paper();
        let om = orbit.omega();
        let y = [2e3, 1.5, 0.3, 2e-4, 0.0, 0.0];
        let f = 0.05;
        let a = accelerations(&sys, &orbit, &y, f);
        let l_dd =
            y[0] * ((y[3] + om).powi(2) + 3.0 * om * om * y[2].cos().powi(2) - om * om) - f / mred;
        let th_dd = -2.0 * y[1] / y[0] * (y[3] + om) - 1.5 * om * om * (2.0 * y[2]).sin();
        assert!((a[0] - l_dd).abs() <= 1e-12 * l_dd.abs());
        assert!((a[1] - th_dd).abs() <= 1e-12 * th_dd.abs());
    }
}

/// Kinematic states for the checks below: 3-D, with rates of orbital size and larger.
fn states() -> Vec<[f64; 6]> {
    vec![
        [1.2e3, 2.0, 0.4, 3e-4, -0.7, 1e-3],
        [2.5e4, -1.0, -1.1, -2e-3, 0.9, -5e-4],
        [50.0, 0.3, 2.5, 1e-2, 0.2, 2e-3],
        [7e3, 4.0, 0.0, 0.0, 1.3, 0.0],
    ]
}

#[test]
fn val_analytic_eq11_angular_velocity_and_eq15() {
    // The angular velocity of the tether frame printed in (11), checked against the time derivative of
    // the tether direction obtained from the positions: de/dt = omega x e, so
    // |de/dt|^2 = omega_sy^2 + omega_sz^2 (eq. 15), and omega_sx is the spin about e (not seen by e).
    let sys = SystemParams::new(7.0, 3.0, 0.1e-3).unwrap();
    let orbit = Orbit::circular(Earth::default(), 600e3).unwrap();
    for y in states() {
        let q = [y[0], y[2], y[4]];
        let qd = [y[1], y[3], y[5]];
        for t in [0.0, 1234.5, 7e4] {
            let v = relative_velocities(&sys, &orbit, q, qd, t);
            let e_dot2 = v.e.iter().map(|x| x * x).sum::<f64>();
            let w = angular_velocity_eq11(y[2], y[4], y[3], y[5], orbit.omega());
            let perp2 = w[1] * w[1] + w[2] * w[2];
            assert!(
                (e_dot2 - perp2).abs() <= 1e-13 * perp2,
                "{e_dot2} vs {perp2}"
            );
            // full |omega|^2 = theta'^2 + beta'^2 + Omega^2 + 2 theta' Omega cos(beta) for this rotation
            // sequence (beta about y_o, then theta about the new z axis)
            let full = y[3] * y[3]
                + y[5] * y[5]
                + orbit.omega().powi(2)
                + 2.0 * y[3] * orbit.omega() * y[4].cos();
            let w2 = w.iter().map(|x| x * x).sum::<f64>();
            assert!((w2 - full).abs() <= 1e-13 * full);
        }
    }
}

#[test]
fn val_analytic_kinetic_energy_reduces_to_me_and_je() {
    // T_c - M V_c^2/2 = (1/2) M_e L'^2 + (1/2) J_e |de/dt|^2: the radial part carries M_e (after eq. 22),
    // the rotational part J_e (eq. 19). The inertial T_c of eq. (4) adds exactly M V_c^2/2: the cross term
    // vanishes because C is the centre of mass. Tolerance: T_c is ~1e9 J and the relative part ~1e2 J, so the
    // difference is known to ~1e-16 * 1e9 J, checked at 1e-5 J.
    let orbit = Orbit::paper();
    let vc = orbit.omega() * orbit.radius();
    for sys in systems() {
        for y in states() {
            if sys.rho() * y[0] >= sys.m1_0() {
                continue;
            }
            let q = [y[0], y[2], y[4]];
            let qd = [y[1], y[3], y[5]];
            let t_rel = kinetic_energy(&sys, &orbit, q, qd, 321.0);
            let v = relative_velocities(&sys, &orbit, q, qd, 321.0);
            let e_dot2: f64 = v.e.iter().map(|x| x * x).sum();
            let expect = 0.5 * m_e(&sys, y[0]) * y[1] * y[1] + 0.5 * j_e(&sys, y[0]) * e_dot2;
            assert!(
                (t_rel - expect).abs() <= 1e-12 * expect.abs(),
                "{t_rel} vs {expect}"
            );
            let t_in = kinetic_energy_inertial(&sys, &orbit, q, qd, 321.0);
            let diff = t_in - 0.5 * sys.total_mass() * vc * vc - t_rel;
            assert!(diff.abs() <= 1e-5, "cross term {diff}");
            // positions: C is the centre of mass of bodies and tether
            let p = relative_positions(&sys, &orbit, q, 321.0);
            let (m1v, m2v, mt) = (m1(&sys, y[0]), sys.m2(), sys.rho() * y[0]);
            for k in 0..3 {
                let mid = 0.5 * (p.r1[k] + p.r2[k]);
                let s = m1v * p.r1[k] + m2v * p.r2[k] + mt * mid;
                assert!(s.abs() <= 1e-12 * sys.total_mass() * y[0]);
            }
        }
    }
}

#[test]
fn val_analytic_planar_reduction_and_beta_symmetry() {
    // At beta = beta' = 0 the out-of-plane acceleration vanishes and L'', theta'' are the planar
    // equations of [2]: L'' = (v_e/M_e) L ((theta' + Omega)^2 - Omega^2 + 3 Omega^2 cos^2 theta) - (F+R_e)/M_e,
    // theta'' = -2 (v_e/J_e) L L' (theta' + Omega) - (3/2) Omega^2 sin 2 theta.
    // Under beta -> -beta (and beta' -> -beta') the accelerations map to (L'', theta'', -beta'').
    let orbit = Orbit::circular(Earth::default(), 800e3).unwrap();
    let om = orbit.omega();
    for sys in systems() {
        for y in states() {
            if sys.rho() * y[0] >= sys.m1_0() {
                continue;
            }
            let f = 0.07;
            let planar = [y[0], y[1], y[2], y[3], 0.0, 0.0];
            let a = accelerations(&sys, &orbit, &planar, f);
            let l = y[0];
            let l_dd = v_e(&sys, l) / m_e(&sys, l)
                * l
                * ((y[3] + om).powi(2) - om * om + 3.0 * om * om * y[2].cos().powi(2))
                - (f + r_e(&sys, l, y[1])) / m_e(&sys, l);
            let th_dd = -2.0 * v_e(&sys, l) / j_e(&sys, l) * l * y[1] * (y[3] + om)
                - 1.5 * om * om * (2.0 * y[2]).sin();
            assert_eq!(a[2], 0.0);
            assert!((a[0] - l_dd).abs() <= 1e-12 * (l_dd.abs() + om * om * l));
            assert!((a[1] - th_dd).abs() <= 1e-12 * (th_dd.abs() + om * om));
            let mirrored = [y[0], y[1], y[2], y[3], -y[4], -y[5]];
            let b = accelerations(&sys, &orbit, &y, f);
            let m = accelerations(&sys, &orbit, &mirrored, f);
            assert_eq!(b[0], m[0]);
            assert_eq!(b[1], m[1]);
            assert_eq!(b[2], -m[2]);
        }
    }
}

#[test]
fn val_analytic_exact_gravity_differs_by_third_order() {
    // The closed form rests on the second-order expansion (18). With the exact potential (16)-(17) the
    // accelerations change by terms of relative order (L/R_c): checked to be below 3 L/R_c of the tidal
    // scale Omega^2 L (length) and Omega^2 (angles), and above round-off, so the expansion error is
    // measured, not assumed.
    let sys = SystemParams::new(20.0, 10.0, 0.2e-3).unwrap();
    let orbit = Orbit::circular(Earth::default(), 1000e3).unwrap();
    let om2 = orbit.omega().powi(2);
    for y in states() {
        let e2 = accelerations_lagrange(&sys, &orbit, &y, 0.0, 0.01, Gravity::SecondOrder).unwrap();
        let ex = accelerations_lagrange(&sys, &orbit, &y, 0.0, 0.01, Gravity::Exact).unwrap();
        let ratio = y[0] / orbit.radius();
        let dl = (ex[0] - e2[0]).abs() / (om2 * y[0]);
        let dth = (ex[1] - e2[1]).abs() / om2;
        assert!(dl <= 3.0 * ratio, "L'': {dl:e} vs L/R {ratio:e}");
        assert!(dth <= 3.0 * ratio, "theta'': {dth:e} vs L/R {ratio:e}");
        assert!(
            dl > 1e-3 * ratio * ratio,
            "difference {dl:e} suspiciously small"
        );
    }
    // The neglected octupole term makes the relative difference grow linearly with L/R_c: quadrupling L
    // at the same tether mass rho L (so the same mass distribution, every distance scaled by 4) quadruples
    // it, to within the next order (relative L/R_c < 1e-2 here; 1% allowed).
    let rel_diff = |l: f64, rho: f64| {
        let sys = SystemParams::new(20.0, 10.0, rho).unwrap();
        let y = [l, 0.0, 0.5, 0.0, 0.3, 0.0];
        let e2 = accelerations_lagrange(&sys, &orbit, &y, 0.0, 0.0, Gravity::SecondOrder).unwrap();
        let ex = accelerations_lagrange(&sys, &orbit, &y, 0.0, 0.0, Gravity::Exact).unwrap();
        (ex[1] - e2[1]).abs() / e2[1].abs()
    };
    for l in [500.0, 2e3, 8e3] {
        let rho = 4.0 / l; // rho L = 4 kg
        let growth = rel_diff(4.0 * l, rho / 4.0) / rel_diff(l, rho);
        assert!((growth - 4.0).abs() <= 0.04, "L = {l}: growth {growth}");
    }
}
