//! The chain model deploying the paper's law (24) program with the feedback (23), point insertion and the
//! mechanism's limits (3 km segments, so the test stays at a few seconds): the paper's final-error claim,
//! the energy balance over the whole deployment with every insertion booked, and the conservation at each
//! insertion.

use tether_deploy::chain::insertion::VelocityRule;
use tether_deploy::chain::simulate::{simulate, ChainMethod, ChainSpec, Feedback, Separation};
use tether_deploy::chain::ChainParams;
use tether_deploy::control::program::NominalProgram;
use tether_deploy::scenario::Scenario;
use tether_deploy::solver::{ImplicitMethod, LinearAlgebra};

/// Points when fully deployed: 3 km segments of the 30 km tether.
const N_FINAL: usize = 11;

fn run(rule: VelocityRule) -> (tether_deploy::chain::simulate::ChainRun, f64, f64, f64) {
    let path = format!("{}/paper-cases/law24_fig2.toml", env!("CARGO_MANIFEST_DIR"));
    let ns = Scenario::load(std::path::Path::new(&path))
        .unwrap()
        .nominal()
        .unwrap();
    let prog = NominalProgram::build(&ns.model, ns.law.as_ref(), &ns.initial, &ns.spec).unwrap();
    let seg = ns.l_end / (N_FINAL - 1) as f64;
    let spec = ChainSpec {
        sys: ns.model.sys,
        orbit: ns.model.orbit,
        params: ChainParams::new(ns.model.orbit.mu(), 7070.0, 0.0, 0.3).unwrap(),
        segment: seg,
        first_min: 0.01 * seg,
        n_final: N_FINAL,
        rule,
        gains: (0.243, 7.824),
        f_min: 0.0,
        method: ChainMethod::Implicit(ImplicitMethod::Bdf, LinearAlgebra::Sparse),
        rtol: 1e-8,
        t_end: prog.t_end(),
        dt_out: 100.0,
        points_every: 0,
        pos_scale: 1e3,
        vel_scale: 1.0,
    };
    let fb = Feedback {
        program: &prog,
        p_l: 0.243,
        p_v: 7.824,
        rho: ns.model.sys.rho(),
    };
    let sep = Separation {
        v0: 2.5,
        l0: 0.01,
        d_theta: 0.0,
        d_beta: 0.0,
    };
    let run = simulate(&spec, &fb, &sep, 30e3, |_| {}).unwrap();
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
    // switches against 160 (examples/chain_paper_cases.rs, sampled every 20 s: 0.3 m against 24 m). The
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
