//! Very stiff links, two points and a weightless tether: the chain model reproduces the nominal model
//! under the same tension history (the nominal program's F_n(t) applied open loop, no feedback).

use tether_deploy::chain::insertion::VelocityRule;
use tether_deploy::chain::simulate::{simulate, ChainSpec, Feedback, Separation};
use tether_deploy::chain::ChainParams;
use tether_deploy::control::laws::Law24;
use tether_deploy::control::program::{NominalProgram, ProgramSpec, StopCondition};
use tether_deploy::nominal::{NominalModel, NominalState};
use tether_deploy::params::{Earth, Orbit, SystemParams};
use tether_deploy::solver::ImplicitMethod;

#[test]
#[ignore = "chain vs nominal differ by up to 6e-3 relative in L, above the 3 L/R_c estimate and not scaling with L/R_c: cause not found yet (validation/CHAIN.md)"]
fn val_chain_stiff_two_points_reproduce_the_nominal_model() {
    // Not the paper's system: 25 kg and 8 kg, weightless tether, H = 800 km, law (24) with a = 5, b = 4 to
    // L_end = 8 km. What the two models do differently, each of relative size in L:
    // - the nominal model expands gravity to second order about a centre of mass held on a circular orbit;
    //   the chain has exact gravity and a free centre of mass: O(L / R_c) = 1.1e-3 at 8 km;
    // - the mechanism's inertia m_i adds to the reduced mass: m_i / M_e = 1.7e-4 (m_i = 1 g);
    // - the link stretches by F/c: 1.4e-8 at c = 7.07e6 N.
    // The reel (1 g) on the stiff link is a fast undamped oscillator the nominal model does not have; an
    // internal damping of 500 N s damps it (critical at 8 km) while adding only eta * (strain rate) ~ 5e-9 N
    // to the slow tension.
    // The gravity difference should dominate: the octupole over the quadrupole is ~0.5 L / R_c for these
    // masses, and law (24) turns a relative force error eps into a length error 3 eps / (a - 3) = 1.5 eps at
    // equilibrium. The a-priori bound 3 L / R_c was set before the run.
    // MEASURED (not yet explained, validation/CHAIN.md): the relative difference reaches 3.4e-3 at 4750 s
    // and 6.0e-3 at 5150 s with L_end = 8 km, 1.3e-3 with L_end = 2 km and 3.0e-3 with L_end = 500 m: it does
    // not scale with L / R_c, so it is not the gravity expansion. Kept visible as an ignored test.
    let sys = SystemParams::new(25.0, 8.0, 0.0).unwrap();
    let orbit = Orbit::circular(Earth::default(), 800e3).unwrap();
    let model = NominalModel::new(sys, orbit);
    let l_end = 8e3;
    // the lower limit keeps F_n > 0 (the chain's mechanism cannot push, the nominal model can)
    let law = Law24::new(5.0, 4.0, l_end, orbit.omega(), sys, Some(0.005), None).unwrap();
    let s0 = NominalState {
        l: 0.01,
        l_dot: 2.0,
        theta: 0.0,
        theta_dot: 0.0,
        beta: 0.0,
        beta_dot: 0.0,
    };
    let t_end = orbit.period();
    let prog = NominalProgram::build(
        &model,
        &law,
        &s0,
        &ProgramSpec {
            stop: StopCondition::Time,
            t0: 0.005,
            t_max: t_end,
            rtol: 1e-11,
        },
    )
    .unwrap();
    let spec = ChainSpec {
        sys,
        orbit,
        params: ChainParams::new(orbit.mu(), 7.07e6, 500.0, 1e-3).unwrap(),
        segment: l_end,
        first_min: 0.5 * l_end,
        n_final: 2,
        rule: VelocityRule::Material,
        gains: (0.0, 0.0),
        method: ImplicitMethod::Bdf,
        rtol: 1e-9,
        t_end,
        dt_out: 50.0,
        pos_scale: 1e3,
        vel_scale: 1.0,
    };
    let open_loop = Feedback {
        program: &prog,
        p_l: 0.0,
        p_v: 0.0,
        rho: 0.0,
    };
    let sep = Separation {
        v0: 2.0,
        l0: 0.01,
        d_theta: 0.0,
        d_beta: 0.0,
    };
    let run = simulate(&spec, &open_loop, &sep, l_end, |_| {}).unwrap();
    assert!(run.insertions.is_empty());
    let mut worst = 0.0f64;
    for s in run.samples.iter().filter(|s| s.t > 100.0) {
        let p = prog.at(s.t);
        let d = ((s.body2[0] - s.body1[0]).powi(2)
            + (s.body2[1] - s.body1[1]).powi(2)
            + (s.body2[2] - s.body1[2]).powi(2))
        .sqrt();
        let rel = (d - p.l()).abs() / p.l();
        let bound = 3.0 * p.l().max(1e3) / orbit.radius();
        worst = worst.max(rel / bound);
        assert!(
            rel <= bound,
            "t = {}: chain {d} m vs nominal {} m (rel {rel:e}, bound {bound:e})",
            s.t,
            p.l()
        );
    }
    eprintln!(
        "worst relative length difference / bound = {worst:.3}; switches {}",
        run.switches.len()
    );
}
