//! The chain model deploying the paper's law (24) program with the feedback (23), point insertion and the
//! mechanism's limits (3 km segments, so the test stays at a few seconds): the paper's final-error claim,
//! the energy balance over the whole deployment with every insertion booked, and the conservation at each
//! insertion.

mod common;

use tether_deploy::chain::insertion::VelocityRule;
use tether_deploy::chain::simulate::ChainMethod;
use tether_deploy::solver::{ImplicitMethod, LinearAlgebra};

/// Points when fully deployed: 3 km segments of the 30 km tether.
const N_FINAL: usize = 11;

/// The law (24) chain case (3 km segments) with ideal separation, the velocity rule `rule`, BDF at rtol
/// 1e-8 (an implicit method, independent of the default explicit one), sampled every 100 s.
fn run(rule: VelocityRule) -> (tether_deploy::chain::simulate::ChainRun, f64, f64, f64) {
    let mut case = common::chain("chain_law24_fig5a.toml").case;
    case.separation = case.ideal_separation();
    assert_eq!(case.spec.n_final, N_FINAL);
    case.spec.rule = rule;
    case.spec.method = ChainMethod::Implicit(ImplicitMethod::Bdf, LinearAlgebra::Sparse);
    case.spec.rtol = 1e-8;
    case.spec.dt_out = 100.0;
    case.spec.points_every = 0;
    let (prog, run) = case.run(|_, _| {}).unwrap();
    let last = run.samples.last().unwrap();
    let nominal = prog.at(last.t);
    let (dl, dv) = (last.l - nominal.l(), last.v_l - nominal.v());
    let max_dl = run
        .samples
        .iter()
        .map(|s| (s.l - prog.at(s.t).l()).abs())
        .fold(0.0, f64::max);
    (run, dl, dv, max_dl)
}

#[test]
fn val_chain_velocity_rule_transients() {
    // The two readings of the paper's velocity rule for a new point (chain::insertion::VelocityRule):
    // giving the new point the tether's along-link velocity (Material) keeps the mechanism on its program
    // through the insertions; interpolating between body 1 and the next point (Interpolated) gives the new
    // point the slower velocity of body 1's neighbourhood, the first link goes slack and the brake chatters.
    // Measured (3 km segments, sampled every 100 s): max |l - L| 0.05 m against 21 m, 12 mechanism
    // switches against 160 (sampled every 20 s: 0.3 m against 24 m). The
    // default is Material on this evidence; the test keeps the ordering with a factor 10 margin.
    let (ri, _, _, max_i) = run(VelocityRule::Interpolated);
    let (rm, _, _, max_m) = run(VelocityRule::Material);
    eprintln!(
        "max |dL|: interpolated {max_i:.3} m ({} switches), material {max_m:.3} m ({} switches)",
        ri.switches.len(),
        rm.switches.len()
    );
    assert!(max_m * 10.0 < max_i);
    assert!(rm.switches.len() * 5 < ri.switches.len());
}

#[test]
fn val_paper_chain_law24_ideal_separation_final_errors() {
    let (run, dl, dv, _) = run(VelocityRule::Material);
    let last = run.samples.last().unwrap();
    // paper: "the final deployment errors are slight, Delta L < 10 m, Delta V < 0.1 m/s" (ideal separation)
    eprintln!(
        "final errors: dL = {dl:.3} m, dV = {dv:.5} m/s; insertions {}; switches {}",
        run.insertions.len(),
        run.switches.len()
    );
    assert!(dl.abs() < 10.0 && dv.abs() < 0.1);
    // the chain starts with two points and gains one at each insertion
    assert_eq!(run.insertions.len(), N_FINAL - 2);
    assert_eq!(last.n, N_FINAL);
    // energy balance over the whole run: E + W_brake + W_rest - (insertion changes) = E(0); the integration
    // tolerance (rtol 1e-8 on metre-scale relative coordinates) leaves ~1e-3 J; the terms are ~1e3 J
    let e0 = run.samples[0].energy;
    let residual = last.energy + last.w_brake + last.w_rest - last.w_insert - e0;
    eprintln!(
        "energy balance residual {residual:e} J (W_brake {:e} J, insertions {:e} J)",
        last.w_brake, last.w_insert
    );
    assert!(
        residual.abs() < 1e-6 * last.w_brake.abs(),
        "residual {residual:e}"
    );
    // every insertion: mass and momentum to round-off, the tension continuous on both sides
    for rec in &run.insertions {
        assert!(rec.mass_change.abs() < 1e-12);
        assert!(
            rec.momentum_change < 1e-9,
            "momentum change {}",
            rec.momentum_change
        );
        let scale = rec.tension_before.max(1e-3);
        assert!((rec.tension_after.0 - rec.tension_before).abs() < 1e-9 * scale);
        assert!((rec.tension_after.1 - rec.tension_before).abs() < 1e-9 * scale);
    }
}
