//! The paper's claims on the distributed model (`[[paper]]` of `paper-cases/chain_*.toml`), by the report's
//! own verdict: rows without a discrepancy entry must agree, rows with one (ERRATA D4-D6) must differ. The
//! discrepancies' own numbers are pinned in `tests/val_errata.rs`.

mod common;

use tether_deploy::scenario::Verdict;

/// Check every row of a chain paper case; returns the number of rows with a discrepancy entry.
fn check_case(case: &str) -> usize {
    let sc = common::scenario(case);
    let q = common::chain_quantities(&sc.chain().unwrap());
    let mut differing = 0;
    for pv in &sc.file.paper {
        let ours = q.get(&pv.quantity).copied();
        let want = if pv.discrepancy.is_some() {
            differing += 1;
            Verdict::Differs
        } else {
            Verdict::Agrees
        };
        assert_eq!(
            pv.bound.verdict(ours, pv.value, pv.upper, pv.tolerance),
            want,
            "{case}: {} ours {ours:?} vs paper {:?} {} +/- {} ({:?})",
            pv.quantity.name(),
            pv.bound,
            pv.value,
            pv.tolerance,
            pv.discrepancy
        );
    }
    differing
}

#[test]
fn val_paper_chain_law24_rows() {
    // agree: final errors below 10 m and 0.1 m/s with ideal separation; a final swing with -20 deg; the
    // centre of mass within 16 km of the initial altitude. Differs: the -20 deg maximum length error (D4).
    assert_eq!(check_case("chain_law24_fig5a.toml"), 1);
}

#[test]
fn val_paper_chain_relay_rows() {
    // agree: final length error near zero with ideal separation; the centre of mass within 16 km. Differ:
    // the maximum errors and end point with ideal separation (D5), the -20 deg end point (D6).
    assert_eq!(check_case("chain_relay27_fig5b.toml"), 4);
}
