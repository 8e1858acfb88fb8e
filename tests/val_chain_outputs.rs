//! The chain's reported figures do not depend on how the run is sampled: it starts where its program
//! starts (t0 = L0/V0, with l = L), its end figures are taken at the program's end, and its maxima are
//! taken over every step. The law (24) case with 10 km segments (4 points: fast) and ideal separation.

mod common;

use tether_deploy::app::studies::Variant;
use tether_deploy::chain::measures::{errors, swing};

fn case_10km() -> tether_deploy::chain::case::ChainCase {
    let mut case = common::chain("chain_law24_fig5a.toml").case;
    case.separation = case.ideal_separation();
    let (spec, sep) = Variant::Segment(10e3).apply(&case).unwrap();
    case.spec = spec;
    case.separation = sep;
    case
}

#[test]
fn val_chain_starts_with_its_program_and_ends_at_its_end() {
    // L0 = 1 m (instead of 1 cm) makes a late start visible: a chain started at t = 0 against a program
    // started at t0 = L0/V0 would carry a built-in length error of L0 = 1 m
    let mut case = case_10km();
    case.separation.l0 = 1.0;
    case.deployment.initial.l = 1.0;
    case.deployment.spec.t0 = 1.0 / case.deployment.initial.l_dot;
    let (prog, run) = case.run(|_, _| {}).unwrap();
    let first = &run.samples[0];
    assert_eq!(first.t, prog.t_start(), "the chain starts at t0 = L0/V0");
    // at the start l = L exactly (both are L0): round-off of 1 m
    assert!((first.l - prog.at(first.t).l()).abs() < 1e-12);
    let last = run.samples.last().unwrap();
    assert_eq!(last.t, prog.t_end(), "the last sample is the program's end");
    // and the final length error is small against L0: the start no longer puts 1 m in it
    let e = errors(&case.spec, &prog, &run);
    assert!(
        e.final_length_error_m.abs() < 0.5,
        "final error {} m",
        e.final_length_error_m
    );
}

#[test]
fn val_chain_figures_do_not_depend_on_the_output_interval() {
    // The same run sampled every 20 s and every 7 s: the integration is the same (dense output does not
    // change the steps of the explicit method), so the end figures are bitwise equal; the maxima are
    // taken over every accepted step, so they agree to the change that the extra samples can add between
    // steps: 1e-6 relative (the steps are far shorter than 7 s; measured 0 here).
    let a = case_10km();
    let mut b = case_10km();
    b.spec.dt_out = 7.0;
    let (pa, ra) = a.run(|_, _| {}).unwrap();
    let (pb, rb) = b.run(|_, _| {}).unwrap();
    let (ea, eb) = (errors(&a.spec, &pa, &ra), errors(&b.spec, &pb, &rb));
    assert_eq!(ea.final_length_error_m, eb.final_length_error_m);
    assert_eq!(ea.final_rate_error_m_per_s, eb.final_rate_error_m_per_s);
    assert_eq!(ea.end_body_offset_m, eb.end_body_offset_m);
    let om = a.spec.orbit.omega();
    assert_eq!(swing(&ra, om), swing(&rb, om));
    for (x, y) in [
        (ea.max_length_error_m, eb.max_length_error_m),
        (ea.max_rate_error_m_per_s, eb.max_rate_error_m_per_s),
    ] {
        assert!((x - y).abs() <= 1e-6 * x.abs(), "{x} vs {y}");
    }
    assert!(rb.samples.len() > 2 * ra.samples.len());
}
