//! Every discrepancy entry of `validation/ERRATA.md` (D1-D9) pinned: our number, as the entry prints it,
//! asserted to half a unit of its last printed digit, so that a change of model (or of the entry) shows
//! up as a failing test instead of a stale sentence. The integration changes each of these numbers by far
//! less than that unit (the nominal cases run at rtol 1e-10, and rtol 1e-8 moves them by ~1e-8 relative:
//! REPORT.md, sensitivity tables; the chain cases run with Tsit45 at rtol 1e-7, accurate to ~1e-4 m:
//! validation/CHAIN.md, work-precision). That the paper's value itself is NOT reproduced is asserted in
//! `val_paper_nominal.rs`, `val_paper_chain.rs` and `val_studies.rs` (the rows with a discrepancy entry
//! must differ).

mod common;

use tether_deploy::app::nominal::NominalResult;
use tether_deploy::app::studies::{run_case, Measure, Variant};
use tether_deploy::scenario::Quantity;

/// `ours` equals `printed` to half a unit of its last printed digit (`unit`).
fn pinned(entry: &str, what: &str, ours: f64, printed: f64, unit: f64) {
    assert!(
        (ours - printed).abs() <= 0.5 * unit,
        "ERRATA {entry}: {what} is {ours}, the entry prints {printed} (to {unit}): update the entry and its pin"
    );
}

fn nominal_quantities(case: &str) -> std::collections::BTreeMap<Quantity, f64> {
    let ns = common::nominal(case);
    NominalResult::run(&ns).unwrap().quantities
}

#[test]
fn val_errata_d1_law24_three_orbits() {
    let q = nominal_quantities("law24_fig2.toml");
    pinned(
        "D1",
        "time to the 0.2 % band (orbits)",
        q[&Quantity::TimeTo0p2PercentOrbits],
        3.66,
        0.01,
    );
    pinned(
        "D1",
        "|L - L_end| / L_end at 3 orbits (%)",
        q[&Quantity::AbsLengthErrorPercentAt3Orbits],
        0.72,
        0.01,
    );
}

#[test]
fn val_errata_d2_d3_relay_end_state() {
    let q = nominal_quantities("relay27_fig4.toml");
    pinned(
        "D2",
        "end length (km)",
        q[&Quantity::EndLengthKm],
        29.07,
        0.01,
    );
    pinned(
        "D2",
        "tether mass at the end (kg)",
        q[&Quantity::TetherMassEndKg],
        5.81,
        0.01,
    );
    pinned(
        "D3",
        "end rate difference (m/s)",
        q[&Quantity::EndRateDifferenceMPerS],
        2.45,
        0.01,
    );
}

#[test]
fn val_errata_d2_relay_t_n_for_the_paper_f_max() {
    use tether_deploy::design::relay::RelayProblem;
    let ns = common::nominal("relay27_fig4.toml");
    let d = &ns.deployment;
    let tether_deploy::scenario::LawSection::Relay27 {
        F_min_N, F_max_N, ..
    } = ns.law_section
    else {
        panic!("relay27_fig4.toml has a relay27 law");
    };
    let p = RelayProblem::new(
        d.model,
        d.initial,
        F_min_N,
        d.l_end,
        d.spec.t_max,
        d.spec.rtol,
    )
    .unwrap();
    let s = p.solve_t_n(F_max_N).unwrap();
    pinned(
        "D2",
        "t_n that stops at 30 km with the paper's F_max (s)",
        s.end.t_n,
        4765.0,
        0.1,
    );
}

#[test]
fn val_errata_d4_d8_law24_minus_20_deg_max_length_error() {
    // 3 km segments (the paper's) and 0.5 km (converged: 0.25 km gives 0.4861 m, REPORT.md convergence)
    let cs = common::chain("chain_law24_fig5a.toml");
    let q = common::chain_quantities(&cs);
    let at_3km = q[&Quantity::MaxLengthErrorM];
    pinned("D4", "max |l - L| at 3 km segments (m)", at_3km, 59.0, 1.0);
    let fine = run_case(&cs.case, &Variant::Segment(500.0), false).unwrap();
    let at_half_km = fine.measure(Measure::MaxLengthError);
    pinned(
        "D4",
        "max |l - L| at 0.5 km segments (m)",
        at_half_km,
        0.49,
        0.01,
    );
    pinned(
        "D8",
        "ratio of max |l - L| at 3 km to 0.5 km",
        at_3km / at_half_km,
        120.0,
        1.0,
    );
}

#[test]
fn val_errata_d5_d6_relay_chain() {
    let cs = common::chain("chain_relay27_fig5b.toml");
    let q = common::chain_quantities(&cs);
    pinned(
        "D5",
        "ideal max |l - L| (m)",
        q[&Quantity::IdealMaxLengthErrorM],
        4.8,
        0.1,
    );
    pinned(
        "D5",
        "ideal max |V_l - V| (m/s)",
        q[&Quantity::IdealMaxRateErrorMPerS],
        0.225,
        0.001,
    );
    pinned(
        "D5",
        "ideal end body offset (km)",
        q[&Quantity::IdealEndBodyOffsetKm],
        0.77,
        0.01,
    );
    pinned(
        "D6",
        "-20 deg end body offset (km)",
        q[&Quantity::EndBodyOffsetKm],
        15.3,
        0.1,
    );
}

#[test]
fn val_errata_d7_brake_minimum_force_reading() {
    // reading (b): the brake itself cannot go below 0.02 N (3 km segments, -20 deg; rtol 1e-7 as the
    // scenario, 1e-8 gives the same to 0.02 m)
    let mut case = common::chain("chain_law24_fig5a.toml").case;
    case.spec.f_min = 0.02;
    let (prog, run) = case.run(|_, _| {}).unwrap();
    let e = tether_deploy::chain::measures::errors(&case.spec, &prog, &run);
    pinned(
        "D7",
        "max |l - L| with the brake's minimum at 0.02 N (m)",
        e.max_length_error_m,
        1245.5,
        0.1,
    );
}

#[test]
fn val_errata_d9_separation_speed_and_the_maximum_error() {
    // the L'(0) sweep of the report (2 to 3 m/s, 9 values, about the ideal direction; the study claim
    // `V0_sweep_max_length_error_spread_m`): the spread of max |l - L| comes from the start transient at
    // the extreme speeds
    use tether_deploy::app::studies::sweep::{linspace, sweep, SweepParam};
    let mut case = common::chain("chain_law24_fig5a.toml").case;
    case.separation = case.ideal_separation();
    let os = sweep(
        &case,
        SweepParam::SeparationSpeed,
        &linspace(2.0, 3.0, 9),
        &|| {},
    )
    .unwrap();
    let v: Vec<f64> = os
        .iter()
        .map(|o| o.measure(Measure::MaxLengthError))
        .collect();
    let spread = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - v.iter().cloned().fold(f64::INFINITY, f64::min);
    pinned(
        "D9",
        "spread of max |l - L| over L'(0) in [2, 3] m/s (m)",
        spread,
        41.6,
        0.1,
    );
}
