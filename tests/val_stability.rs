//! The linear stability of the end state of law (24): the paper's four propositions, tested over random
//! parameters; the AD Jacobian against the closed-form characteristic polynomial; a* = 3 in the
//! weightless, massive-base limit; and the reading under which a* < 3 (ERRATA E11).

mod common;
use proptest::prelude::*;
use tether_deploy::design::stability::*;
use tether_deploy::nominal::NominalModel;
use tether_deploy::params::{Earth, Orbit, SystemParams};

fn model(m1: f64, m2: f64, rho_kg_per_km: f64, h_km: f64) -> NominalModel {
    NominalModel::new(
        SystemParams::new(m1, m2, rho_kg_per_km * 1e-3).unwrap(),
        Orbit::circular(Earth::default(), h_km * 1e3).unwrap(),
    )
}

/// Eigenvalues agree with the companion-matrix roots of the closed form to 1e-12 (in units of Omega): both
/// are ~1e-15 accurate (the eigenvalues since they come from the balanced Jacobian,
/// `dimensionless_jacobian`; before that the tolerance was 1e-9 and a random case failed it) except near
/// multiple roots, where the error grows like eps over the root spacing; the draws avoid those (the
/// fixed seed and five other seeds pass).
const ROOT_TOL: f64 = 1e-12;

proptest! {
    // common::proptest_config: a fixed seed (a random one found the two cases kept as tests below)
    #![proptest_config(common::proptest_config(200))]

    #[test]
    fn prop_stability_propositions_hold_for_any_parameters(
        m1 in 1.0f64..300.0, m2f in 0.05f64..3.0, rho in 0.0f64..1.0, h in 300.0f64..20000.0,
        lf in 0.05f64..0.9, da in 0.05f64..8.0, b in 0.05f64..10.0, frozen in any::<bool>(),
    ) {
        let m = model(m1, m2f * m1, rho, h);
        let l_end = lf * m.sys.max_length().min(100e3);
        let ve = if frozen { VeInLaw::FrozenAtEnd } else { VeInLaw::Variable };
        let a_st = a_star(&m, l_end, ve, Equilibrium::ThetaZero).unwrap();
        let (_, _, sigma) = polynomial_coefficients(&m, &EndStateLaw::new(&m, 0.0, 0.0, l_end, ve).unwrap());
        // a* from the eigenvalues equals the closed form sigma (to the bisection tolerance and the
        // classification tolerance: the eigenvalues near a* are ~sqrt(a - a*))
        prop_assert!((a_st - sigma).abs() < 1e-6, "a* {a_st} vs sigma {sigma}");
        let a = a_st + da;
        for eq in [Equilibrium::ThetaZero, Equilibrium::ThetaPi] {
            // (1) the out-of-plane equations separate and have purely imaginary eigenvalues +-2i
            let law = EndStateLaw::new(&m, a, b, l_end, ve).unwrap();
            let j = jacobian_at_end(&m, &law, eq);
            for r in 0..4 { for c in 4..6 { prop_assert_eq!(j[(r, c)], 0.0); prop_assert_eq!(j[(c, r)], 0.0); } }
            let om = m.orbit.omega();
            prop_assert!((j[(5, 4)] / (om * om) + 4.0).abs() < 1e-9);
            prop_assert_eq!(j[(5, 5)], 0.0);
            // (2) b = 0, a > a*: all eigenvalues purely imaginary
            let law0 = EndStateLaw::new(&m, a, 0.0, l_end, ve).unwrap();
            prop_assert!(all_imaginary(&eigenvalues(&m, &law0, eq)));
            // (3) b > 0, a > a*: the planar motion is asymptotically stable
            prop_assert!(planar_asymptotically_stable(&m, &law, eq));
            // (4) a b* > 0 exists beyond which two eigenvalues are real and negative
            let bs = b_star(&m, a, l_end, ve, eq).unwrap();
            prop_assert!(bs > 0.0);
            for bb in [bs * 1.01 + 1e-6, bs * 2.0, bs * 10.0] {
                let l = EndStateLaw::new(&m, a, bb, l_end, ve).unwrap();
                prop_assert_eq!(real_negative_count(&eigenvalues(&m, &l, eq)), 2);
            }
            // AD eigenvalues vs the closed-form polynomial
            let ev: Vec<_> = eigenvalues(&m, &law, eq).into_iter().filter(|l| (l.im.abs() - 2.0).abs() > 1e-6 || l.re.abs() > 1e-6).collect();
            let roots = polynomial_roots(&inplane_polynomial(&m, &law));
            prop_assert_eq!(ev.len(), 4);
            for r in &roots {
                let d = ev.iter().map(|e| (e - r).norm()).fold(f64::INFINITY, f64::min);
                prop_assert!(d < ROOT_TOL * r.norm().max(1.0), "root {r} not among {ev:?}");
            }
        }
        // below a*, b = 0: a real pair (unstable)
        let below = EndStateLaw::new(&m, a_st - 0.1, 0.0, l_end, ve).unwrap();
        prop_assert!(!all_imaginary(&eigenvalues(&m, &below, Equilibrium::ThetaZero)));
    }
}

#[test]
fn val_analytic_a_star_is_3_in_the_weightless_massive_base_limit() {
    // rho = 0, m2/m1^0 -> 0: mu = kappa = 1 and the characteristic polynomial with b = 0 is
    // s^4 + (a + 4) s^2 + 3 (a - 3): both roots in s^2 are negative iff a > 3 (the discriminant
    // a^2 - 4a + 52 is positive). Check the polynomial and a* from the eigenvalues against it.
    let m = model(1e9, 10.0, 0.0, 1000.0);
    let l_end = 30e3;
    let law = EndStateLaw::new(&m, 5.0, 0.0, l_end, VeInLaw::Variable).unwrap();
    let p = inplane_polynomial(&m, &law);
    let expect = [1.0, 0.0, 5.0 + 4.0, 0.0, 3.0 * 2.0];
    for k in 0..5 {
        assert!(
            (p[k] - expect[k]).abs() < 1e-7,
            "coefficient {k}: {} vs {}",
            p[k],
            expect[k]
        );
    }
    let a = a_star(&m, l_end, VeInLaw::Variable, Equilibrium::ThetaZero).unwrap();
    assert!((a - 3.0).abs() < 1e-8, "a* = {a}");
    // the frozen reading agrees in this limit (v_e' = 0 when rho = 0)
    let af = a_star(&m, l_end, VeInLaw::FrozenAtEnd, Equilibrium::ThetaZero).unwrap();
    assert!((af - 3.0).abs() < 1e-8);
}

#[test]
fn val_analytic_a_star_readings_for_the_paper_system() {
    // ERRATA E11: as printed (v_e(L) in law 24), a* = 3 for every system; with v_e frozen at L_end,
    // a* = 3 (1 + L_end v_e'/v_e), which is 2.4066 for the paper's system (in (0, 3), as the paper says)
    // and 3.5008 for m1^0 = 100 kg (above 3, against the paper's "0 < a* < 3 in other cases").
    let paper = NominalModel::paper();
    let a_var = a_star(&paper, 30e3, VeInLaw::Variable, Equilibrium::ThetaZero).unwrap();
    let a_frz = a_star(&paper, 30e3, VeInLaw::FrozenAtEnd, Equilibrium::ThetaZero).unwrap();
    assert!((a_var - 3.0).abs() < 1e-8);
    // closed form: v_e' = rho (m1^0/2 - m2 - rho L)/M = 2e-4 (10 - 10 - 6)/30 = -4e-5 kg/m; v_e(30 km) = 14*13/30
    let ve = 14.0 * 13.0 / 30.0;
    let expect = 3.0 * (1.0 + 30e3 * (-4e-5) / ve);
    assert!((a_frz - expect).abs() < 1e-8, "{a_frz} vs {expect}");
    let heavy = model(100.0, 10.0, 0.2, 1000.0);
    let a_heavy = a_star(&heavy, 30e3, VeInLaw::FrozenAtEnd, Equilibrium::ThetaZero).unwrap();
    assert!(a_heavy > 3.0);
}

#[test]
fn val_stability_a_star_of_an_extreme_system_is_found() {
    // Found by the property test above: a 1 kg body 1 paying out a tether of 0.89 of its own mass with
    // v_e frozen has a* below the first search interval [-20, 50]; the search widens it. a* must
    // equal the closed form sigma as in the property test (1e-6 relative: bisection to 1e-10 relative,
    // classification near a* ~ sqrt(a - a*)).
    let m = model(1.0, 1.5032464873348217, 0.33639659747761513, 300.0);
    let l_end = 0.8933140757990441 * m.sys.max_length().min(100e3);
    let ve = VeInLaw::FrozenAtEnd;
    let a_st = a_star(&m, l_end, ve, Equilibrium::ThetaZero).unwrap();
    let (_, _, sigma) =
        polynomial_coefficients(&m, &EndStateLaw::new(&m, 0.0, 0.0, l_end, ve).unwrap());
    assert!(
        (a_st - sigma).abs() <= 1e-6 * sigma.abs().max(1.0),
        "a* {a_st} vs sigma {sigma}"
    );
    assert!(
        !(-20.0..=50.0).contains(&a_st),
        "a* = {a_st}: the case should need the widened interval"
    );
}

#[test]
fn val_stability_closed_form_matches_ad_for_a_heavy_high_system() {
    // Found by the property test (random seed): the closed-form quartic and the AD eigenvalues differed by
    // 1.9e-9 against ROOT_TOL = 1e-9. The quartic's roots were accurate (Newton polishing moves them by
    // 6e-15); the eigenvalues were not: in SI units the Jacobian couples L (m) and theta (rad) with
    // entries a factor ~L_end^2 apart, and the eigen-solver's round-off grows with that imbalance. With
    // the balanced, dimensionless Jacobian (`dimensionless_jacobian`) the gap is 2e-15.
    let m1 = 210.58084034742092;
    let m = model(
        m1,
        2.5624216172078276 * m1,
        0.42133160660450947,
        5920.810407258981,
    );
    let l_end = 0.28174307525662434 * m.sys.max_length().min(100e3);
    let ve = VeInLaw::Variable;
    let a_st = a_star(&m, l_end, ve, Equilibrium::ThetaZero).unwrap();
    let law =
        EndStateLaw::new(&m, a_st + 2.9786819667470623, 0.2688556975998563, l_end, ve).unwrap();
    let ev = eigenvalues(&m, &law, Equilibrium::ThetaZero);
    for r in &polynomial_roots(&inplane_polynomial(&m, &law)) {
        let d = ev
            .iter()
            .map(|e| (e - r).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(d < ROOT_TOL * r.norm().max(1.0), "root {r}: {d:e}");
    }
}
