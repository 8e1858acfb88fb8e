//! The paper's claims on the distributed model (`[[paper]]` of `paper-cases/chain_*.toml`): every claim we
//! reproduce is asserted here; the ones we do not (ERRATA D4-D6) are ignored tests that assert the paper's
//! value, with the entry explaining why they fail.

use std::path::Path;
use tether_deploy::report::{chain_quantities, Row};
use tether_deploy::scenario::Scenario;

/// Our quantities and the paper's rows of a chain paper case (ideal and as-written runs).
fn check(file: &str, with_discrepancy: bool) {
    let sc = Scenario::load(Path::new(file)).unwrap();
    let cs = sc.chain().unwrap();
    let (prog, run) = tether_deploy::chain::output::run_chain(&cs, |_, _| {}).unwrap();
    let mut ideal = sc.chain().unwrap();
    ideal.separation.d_theta = ideal.nominal.initial.theta;
    let (_, irun) = tether_deploy::chain::output::run_chain(&ideal, |_, _| {}).unwrap();
    let om = cs.spec.orbit.omega();
    let q = chain_quantities(
        (
            &tether_deploy::chain::output::errors(&ideal.spec, &prog, &irun),
            &tether_deploy::studies::swing(&irun, om),
        ),
        (
            &tether_deploy::chain::output::errors(&cs.spec, &prog, &run),
            &tether_deploy::studies::swing(&run, om),
        ),
    );
    let mut checked = 0;
    for pv in sc
        .file
        .paper
        .iter()
        .filter(|p| p.discrepancy.is_some() == with_discrepancy)
    {
        let row = Row {
            paper: pv,
            ours: q.get(pv.quantity.as_str()).copied(),
        };
        assert_eq!(
            row.agrees(),
            Some(true),
            "{file}: {} paper {} ours {:?} (tolerance {}, {:?})",
            pv.quantity,
            pv.value,
            row.ours,
            pv.tolerance,
            pv.discrepancy
        );
        checked += 1;
    }
    assert!(checked > 0);
}

#[test]
fn val_paper_chain_law24_claims() {
    // final errors below 10 m and 0.1 m/s with ideal separation; a final swing with -20 deg; the centre
    // of mass within 16 km of the initial altitude
    check("paper-cases/chain_law24_fig5a.toml", false);
}

#[test]
fn val_paper_chain_relay_claims() {
    // final length error near zero with ideal separation; the centre of mass within 16 km
    check("paper-cases/chain_relay27_fig5b.toml", false);
}

#[test]
#[ignore = "ERRATA D4: with -20 deg our max |l - L| is 59 m at 3 km segments and converges to 0.5 m; the paper's 1.5 km is not reproduced"]
fn val_paper_chain_law24_discrepancies() {
    check("paper-cases/chain_law24_fig5a.toml", true);
}

#[test]
#[ignore = "ERRATA D5, D6: our relay errors are far smaller (max |l - L| 5 m vs 1.7 km) and the -20 deg end offset larger"]
fn val_paper_chain_relay_discrepancies() {
    check("paper-cases/chain_relay27_fig5b.toml", true);
}
