//! Small oscillations at fixed length: in-plane libration at sqrt(3) Omega, out-of-plane at 2 Omega,
//! measured from integrations of (20)-(22) (the classical results for a dumbbell on a circular orbit, which
//! the mass distribution does not change: J_e cancels from the linearised angle equations).

mod common;
use common::upward_crossings;
use tether_deploy::nominal::{NominalModel, NominalState};
use tether_deploy::params::{Earth, Orbit, SystemParams};

/// Amplitude 1 mrad: the nonlinear frequency shift is ~ amplitude^2 / 4 = 2.5e-7 relative; the period is
/// averaged over several cycles from crossings located to 1e-9 s (on periods of ~3000 s). 2e-6 relative
/// leaves room for both and fails for any wrong coefficient (a 1% change in a coefficient moves the
/// frequency by ~0.5%).
const REL_TOL: f64 = 2e-6;

fn mean_period(times: &[f64]) -> f64 {
    (times[times.len() - 1] - times[0]) / (times.len() - 1) as f64
}

#[test]
fn val_analytic_librations_sqrt3_and_2_omega() {
    let cases = [
        (SystemParams::new(20.0, 10.0, 0.2e-3).unwrap(), 1000e3, 30e3),
        (SystemParams::new(3.0, 8.0, 0.05e-3).unwrap(), 400e3, 5e3),
        (
            SystemParams::new(150.0, 1.0, 1.0e-3).unwrap(),
            20000e3,
            60e3,
        ),
    ];
    for (sys, h, l) in cases {
        let model = NominalModel::new(sys, Orbit::circular(Earth::default(), h).unwrap());
        let om = model.orbit.omega();
        let n_orbits = 6.0;
        let in_plane = NominalState {
            l,
            l_dot: 0.0,
            theta: -1e-3,
            theta_dot: 0.0,
            beta: 0.0,
            beta_dot: 0.0,
        };
        let t = upward_crossings(&model, &in_plane, n_orbits * model.orbit.period(), 1e-11, 2);
        assert!(t.len() >= 8, "{} crossings", t.len());
        let p = mean_period(&t);
        let expect = 2.0 * std::f64::consts::PI / (3f64.sqrt() * om);
        assert!(
            ((p - expect) / expect).abs() <= REL_TOL,
            "in-plane period {p} vs {expect}"
        );

        let out_plane = NominalState {
            l,
            l_dot: 0.0,
            theta: 0.0,
            theta_dot: 0.0,
            beta: -1e-3,
            beta_dot: 0.0,
        };
        let t = upward_crossings(
            &model,
            &out_plane,
            n_orbits * model.orbit.period(),
            1e-11,
            4,
        );
        assert!(t.len() >= 10);
        let p = mean_period(&t);
        let expect = 2.0 * std::f64::consts::PI / (2.0 * om);
        assert!(
            ((p - expect) / expect).abs() <= REL_TOL,
            "out-of-plane period {p} vs {expect}"
        );
    }
}
