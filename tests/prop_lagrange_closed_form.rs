//! The closed form (20)-(22) against the Lagrange equations (1) formed by automatic differentiation of
//! T_c and Pi (eqs. 4-19), on random states and parameters.

mod common;
use proptest::prelude::*;
use tether_deploy::nominal::equations::accelerations;
use tether_deploy::nominal::lagrangian::{accelerations_lagrange, Gravity};
use tether_deploy::params::{Earth, Orbit, SystemParams};

/// Relative agreement demanded: both sides are evaluated in f64 from the same coefficients; the AD side
/// solves a 3x3 system and sums terms of size up to ~(Omega L)^2 J_e / J_e, so 1e-10 leaves four orders of
/// magnitude above round-off (~1e-14 observed) while any wrong term (size >= 1e-6 relative) fails.
const REL_TOL: f64 = 1e-10;

fn scale(acc: &[f64; 3], y: &[f64; 6], omega: f64, f_over_m: f64) -> [f64; 3] {
    // Natural magnitudes of each acceleration: Omega^2 L and the tension's L'' for the length,
    // Omega^2 + rates^2 for the angles. A relative error is taken against the larger of |acc| and these.
    let rate2 = y[3] * y[3] + y[5] * y[5] + omega * omega;
    let l_scale = y[0] * rate2 + y[1] * y[1] / y[0] + f_over_m;
    let a_scale = rate2 + (y[1] / y[0]).abs() * (y[3].abs() + y[5].abs() + omega);
    [
        acc[0].abs().max(l_scale),
        acc[1].abs().max(a_scale),
        acc[2].abs().max(a_scale),
    ]
}

proptest! {
    // common::proptest_config: a fixed seed, so that CI runs the same cases every time
    #![proptest_config(common::proptest_config(400))]

    #[test]
    fn prop_closed_form_equals_lagrange_ad(
        m1_0 in 1.0f64..500.0,
        m2_frac in 0.01f64..3.0,
        rho_kg_per_km in 0.0f64..2.0,
        alt_km in 200.0f64..36_000.0,
        l_frac in 0.001f64..0.95,
        l_dot in -10.0f64..10.0,
        theta in -1.4f64..1.4,
        theta_dot in -5e-3f64..5e-3,
        beta in -1.4f64..1.4,
        beta_dot in -5e-3f64..5e-3,
        f_n in 0.0f64..5.0,
        t in 0.0f64..1e5,
    ) {
        let rho = rho_kg_per_km * 1e-3;
        let sys = SystemParams::new(m1_0, m2_frac * m1_0, rho).unwrap();
        let orbit = Orbit::circular(Earth::default(), alt_km * 1e3).unwrap();
        // length up to 95% of what the tether on board allows, and at most 100 km
        let l = l_frac * sys.max_length().min(100e3);
        let y = [l, l_dot, theta, theta_dot, beta, beta_dot];
        let closed = accelerations(&sys, &orbit, &y, f_n);
        let ad = accelerations_lagrange(&sys, &orbit, &y, t, f_n, Gravity::SecondOrder).unwrap();
        let s = scale(&closed, &y, orbit.omega(), f_n / sys.m2().min(m1_0 - rho * l));
        for i in 0..3 {
            let rel = (closed[i] - ad[i]).abs() / s[i];
            prop_assert!(rel <= REL_TOL, "component {i}: closed {} vs AD {} (rel {rel:e})", closed[i], ad[i]);
        }
    }
}

/// The printed (OCR) variants of eq. (22) and of R_e disagree with the Lagrange equations: evidence for
/// ERRATA E4-E6, and a check that the comparison above can fail. Each printed variant is the closed form
/// plus the difference between the printed and the derived term.
#[test]
fn val_analytic_printed_variants_disagree_with_lagrange() {
    use tether_deploy::nominal::coefficients::{dm_e_dl, j_e, m_e, v_e};
    let sys = SystemParams::new(20.0, 10.0, 0.2e-3).unwrap();
    let orbit = Orbit::paper();
    let om = orbit.omega();
    let y = [8e3, 2.0, 0.4, 2e-4, 0.3, -1e-4];
    let f = 0.03;
    let ad = accelerations_lagrange(&sys, &orbit, &y, 0.0, f, Gravity::SecondOrder).unwrap();
    let closed = accelerations(&sys, &orbit, &y, f);
    let (l, ld, th, be) = (y[0], y[1], y[2], y[4]);
    let c2 = th.cos().powi(2);
    // E5: printed "Omega sin 2theta sin beta" instead of (1/2) Omega sin 2theta sin beta in (22)
    let k = 2.0 * v_e(&sys, l) * l * ld / j_e(&sys, l);
    let e5 = closed[2] - k * 0.5 * om * (2.0 * th).sin() * be.sin() / c2;
    // E6: printed "-2 L^2 Omega^2 cos^2 theta sin 2beta" instead of -2 Omega^2 cos^2 theta sin 2beta
    let e6 = closed[2] - 2.0 * (l * l - 1.0) * om * om * (2.0 * be).sin();
    // E4: printed R_e = rho L^2 (...)/(2M), i.e. L^2 in place of L'^2
    let e4 = closed[0] - 0.5 * dm_e_dl(&sys, l) * (l * l - ld * ld) / m_e(&sys, l);
    let rel = |a: f64, b: f64| ((a - b) / b).abs();
    assert!(rel(closed[2], ad[2]) < 1e-10);
    assert!(
        rel(e5, ad[2]) > 1e-3,
        "E5 variant agrees: {}",
        rel(e5, ad[2])
    );
    assert!(rel(e6, ad[2]) > 1.0, "E6 variant agrees");
    assert!(rel(e4, ad[0]) > 1.0, "E4 variant agrees");
}
