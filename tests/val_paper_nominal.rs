//! The paper's numbers for the nominal cases (Figs. 2-4): every `[[paper]]` row of `paper-cases/*.toml`
//! (the single source of the reference values) is compared with ours by the report's own verdict
//! ([`Bound::verdict`]): rows without a discrepancy entry must agree, rows with one must differ (if a
//! change of model makes one agree, its ERRATA entry must be revisited). The discrepancies' own numbers
//! are pinned in `tests/val_errata.rs`.

mod common;

use tether_deploy::app::nominal::NominalResult;
use tether_deploy::scenario::{Quantity, Verdict};

/// Run the nominal paper case `case` and check every row of its `[[paper]]` table; returns the number of
/// rows with a discrepancy entry.
fn check_case(case: &str) -> usize {
    let sc = common::scenario(case);
    let ns = sc.nominal().unwrap();
    let r = NominalResult::run(&ns).unwrap();
    let mut differing = 0;
    for pv in &sc.file.paper {
        let ours = r.quantities.get(&pv.quantity).copied();
        let v = pv.bound.verdict(ours, pv.value, pv.upper, pv.tolerance);
        let want = if pv.discrepancy.is_some() {
            differing += 1;
            Verdict::Differs
        } else {
            Verdict::Agrees
        };
        assert_eq!(
            v,
            want,
            "{case}: {} ours {ours:?} vs paper {:?} {} +/- {} ({}; discrepancy {:?})",
            pv.quantity.name(),
            pv.bound,
            pv.value,
            pv.tolerance,
            pv.reason,
            pv.discrepancy
        );
    }
    differing
}

#[test]
fn val_paper_fig2_rows() {
    // agree: the end bodies of the weighted and weightless runs differ by almost 3 km; the tether mass is
    // 6 kg. Differ (D1): the time to 0.2 % of L_end and the error at three orbits.
    assert_eq!(check_case("law24_fig2.toml"), 2);
}

#[test]
fn val_paper_fig4_rows() {
    // agree: 1.5 h, the length difference reaching 1.5 km, the end bodies almost 3.5 km apart. Differ:
    // the end length and the tether mass (D2), the end rate difference "almost 2.3 m/s" (D3).
    assert_eq!(check_case("relay27_fig4.toml"), 4);
}

#[test]
fn val_paper_nominal_quantities_are_all_of_the_nominal_kind() {
    // every quantity a nominal case names is computed for it (none is silently "not computed")
    for case in ["law24_fig2.toml", "relay27_fig4.toml"] {
        let sc = common::scenario(case);
        let ns = sc.nominal().unwrap();
        let r = NominalResult::run(&ns).unwrap();
        for pv in &sc.file.paper {
            assert!(
                r.quantities.contains_key(&pv.quantity),
                "{case}: {} not computed",
                pv.quantity.name()
            );
        }
    }
    assert!(Quantity::ALL.len() > 40);
}
