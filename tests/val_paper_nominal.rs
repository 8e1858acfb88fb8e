//! The paper's numbers for the nominal cases (Figs. 2-4), each compared with ours within the tolerance
//! written, with its reason, beside the value in `paper-cases/*.toml` (the single source of the reference
//! values). Known non-reproductions stay visible as ignored tests with the ERRATA entry that explains them.

use tether_deploy::cases::NominalResult;
use tether_deploy::scenario::Scenario;

fn case_path(name: &str) -> String {
    format!("{}/paper-cases/{name}.toml", env!("CARGO_MANIFEST_DIR"))
}

/// Run `case` and compare `quantity` with the paper's value and tolerance from the scenario file.
fn check(case: &str, quantity: &str) {
    let sc = Scenario::load(std::path::Path::new(&case_path(case))).unwrap();
    let pv = sc
        .file
        .paper
        .iter()
        .find(|p| p.quantity == quantity)
        .expect("quantity listed in the scenario");
    let ns = sc.nominal().unwrap();
    let r = NominalResult::run(&ns).unwrap();
    let ours = *r.quantities.get(quantity).expect("quantity computed");
    assert!(
        (ours - pv.value).abs() <= pv.tolerance,
        "{case}: {quantity} ours {ours} vs paper {} +/- {} ({})",
        pv.value,
        pv.tolerance,
        pv.reason
    );
}

#[test]
fn val_paper_fig2_end_bodies_weighted_vs_weightless_almost_3_km() {
    check("law24_fig2", "max_body_distance_km");
}

#[test]
fn val_paper_fig2_tether_mass_6_kg() {
    check("law24_fig2", "tether_mass_end_kg");
}

#[test]
#[ignore = "ERRATA D1: our law (24) run reaches 0.2 % of L_end after 3.66 orbits, not about 3"]
fn val_paper_fig2_deployment_about_three_orbits() {
    check("law24_fig2", "time_to_0p2_percent_orbits");
}

#[test]
#[ignore = "ERRATA D1: at 3 orbits our length error is 0.72 %, not 0.2 %"]
fn val_paper_fig2_length_error_0p2_percent_at_three_orbits() {
    check("law24_fig2", "abs_length_error_percent_at_3_orbits");
}

#[test]
fn val_paper_fig4_deployment_time_1p5_h() {
    check("relay27_fig4", "end_time_h");
}

#[test]
#[ignore = "ERRATA D2: with the paper's F_max, t_n our relay run ends at 29.07 km, not 30 km"]
fn val_paper_fig4_end_length_30_km() {
    check("relay27_fig4", "end_length_km");
}

#[test]
#[ignore = "ERRATA D2: the end length is 29.07 km, so the tether mass is 5.81 kg, not 6 kg"]
fn val_paper_fig4_tether_mass_6_kg() {
    check("relay27_fig4", "tether_mass_end_kg");
}

#[test]
fn val_paper_fig4a_end_rate_difference_almost_2p3() {
    check("relay27_fig4", "end_rate_difference_m_per_s");
}

#[test]
fn val_paper_fig4a_weightless_end_rate_negative() {
    check("relay27_fig4", "comparison_end_rate_m_per_s");
}

#[test]
fn val_paper_fig4b_length_difference_reaches_1p5_km() {
    check("relay27_fig4", "max_length_difference_km");
}

#[test]
fn val_paper_fig4_end_bodies_differ_almost_3p5_km() {
    check("relay27_fig4", "max_body_distance_km");
}
