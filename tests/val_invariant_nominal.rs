//! The Jacobi-type energy balance of the nominal model along integrated 3-D trajectories:
//! h(t) - h(0) + W(t) = 0, with W = int F_n L' dt the work against the tension (see
//! `tether_deploy::nominal::invariants`), and a negative control in which the variable-mass term R_e of
//! eq. (20) is dropped.

use tether_deploy::nominal::coefficients::r_e;
use tether_deploy::nominal::invariants::jacobi_parts;
use tether_deploy::nominal::{tolerances, NominalModel, NominalState};
use tether_deploy::params::{Earth, Orbit, SystemParams};
use tether_deploy::solver::{self, Control, Events, Settings};

/// A smooth tension law that is none of the paper's (N): of the form of law (24) with a = 5, b = 3,
/// L_end = 6 km and v_e = 8 kg fixed, so it brakes the deployment without the clamp (26).
fn tension(y: &[f64]) -> f64 {
    let om2: f64 = 1.0e-6;
    8.0 * om2 * (5.0 * (y[0] - 6e3) + 3.0 * y[1] / om2.sqrt() + 3.0 * 6e3)
}

/// Max over the trajectory of |h - h0 + W| / max(|T2| + |T0| + |Pi| + |W|).
fn max_residual(
    model: &NominalModel,
    s0: &NominalState,
    t_end: f64,
    rtol: f64,
    drop_r_e: bool,
) -> f64 {
    let y0 = [s0.l, s0.l_dot, s0.theta, s0.theta_dot, s0.beta, s0.beta_dot];
    let h0 = jacobi_parts(&model.sys, &model.orbit, &y0).h();
    let mut worst = 0.0f64;
    let mut scale = 0.0f64;
    let mut y_init = y0.to_vec();
    y_init.push(0.0);
    let observe = |v: &solver::StepView<'_>| {
        let m = [v.y[0], v.y[1], v.y[2], v.y[3], v.y[4], v.y[5]];
        let parts = jacobi_parts(&model.sys, &model.orbit, &m);
        scale = scale.max(parts.scale() + v.y[6].abs());
        worst = worst.max((parts.h() - h0 + v.y[6]).abs());
        Control::Continue
    };
    let settings = Settings::new(tolerances(rtol));
    if drop_r_e {
        // negative control: the tension reaching the length equation lacks R_e (F -> F - R_e), while the
        // work is still that of F
        solver::integrate(
            |_, y, dy| {
                let f = tension(y);
                model.rhs(y, f - r_e(&model.sys, y[0], y[1]), dy);
                dy[6] = f * y[1];
            },
            Events::none(),
            &y_init,
            (0.0, t_end),
            &settings,
            observe,
        )
        .unwrap();
    } else {
        model
            .integrate(
                s0,
                (0.0, t_end),
                &settings,
                |_, y| tension(y),
                Events::none(),
                observe,
            )
            .unwrap();
    }
    worst / scale
}

fn cases() -> Vec<(NominalModel, NominalState)> {
    vec![
        (
            NominalModel::new(
                SystemParams::new(7.0, 3.0, 0.1e-3).unwrap(),
                Orbit::circular(Earth::default(), 600e3).unwrap(),
            ),
            NominalState {
                l: 100.0,
                l_dot: 2.0,
                theta: 0.3,
                theta_dot: 1e-4,
                beta: 0.2,
                beta_dot: -1e-4,
            },
        ),
        (
            NominalModel::new(
                SystemParams::new(40.0, 25.0, 0.5e-3).unwrap(),
                Orbit::circular(Earth::default(), 1500e3).unwrap(),
            ),
            NominalState {
                l: 500.0,
                l_dot: 3.0,
                theta: -0.5,
                theta_dot: -2e-4,
                beta: -0.4,
                beta_dot: 3e-4,
            },
        ),
    ]
}

/// Relative residual demanded at rtol = 1e-12 (issue 2): the balance is exact for the equations, so
/// only the integration error remains; it stays near 1e-11 over one orbit.
const TOL: f64 = 1e-9;

#[test]
fn val_invariant_nominal_energy_balance_3d() {
    for (model, s0) in cases() {
        let r = max_residual(&model, &s0, model.orbit.period(), 1e-12, false);
        eprintln!("energy balance residual {r:e}");
        assert!(r <= TOL, "residual {r:e}");
    }
}

#[test]
fn val_invariant_nominal_energy_balance_negative_control() {
    // Dropping R_e breaks the balance by the work of R_e, a few 1e-5 of the energy scale here: at least
    // 1000 times the tolerance, so the test above can fail.
    for (model, s0) in cases() {
        let r = max_residual(&model, &s0, model.orbit.period(), 1e-12, true);
        eprintln!("negative control residual {r:e}");
        assert!(r >= 1e3 * TOL, "negative control residual only {r:e}");
    }
}

#[test]
fn val_invariant_nominal_energy_balance_converges_with_tolerance() {
    // The residual is integration error: it falls as the tolerance is tightened.
    let (model, s0) = cases().remove(0);
    let loose = max_residual(&model, &s0, model.orbit.period(), 1e-7, false);
    let tight = max_residual(&model, &s0, model.orbit.period(), 1e-11, false);
    assert!(tight < loose / 100.0, "loose {loose:e}, tight {tight:e}");
}
