//! Bad chain scenarios give a message naming the key and write nothing.

mod common;
use common::assert_rejected;

#[test]
fn val_input_bad_chain_scenarios_name_the_key() {
    let good = std::fs::read_to_string(format!(
        "{}/paper-cases/chain_relay27_fig5b.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let cases = [
        (
            "segment_too_long",
            good.replace("segment_km = 3.0", "segment_km = 45.0"),
            "chain.segment_km",
        ),
        (
            "zero_segment",
            good.replace("segment_km = 3.0", "segment_km = 0.0"),
            "chain.segment_km",
        ),
        (
            "zero_stiffness",
            good.replace("stiffness_N = 7070.0", "stiffness_N = 0.0"),
            "chain.stiffness_N",
        ),
        (
            "negative_mi",
            good.replace("m_i_kg = 0.3", "m_i_kg = -0.3"),
            "chain.m_i_kg",
        ),
        (
            "zero_mass",
            good.replace("m2_kg = 10.0", "m2_kg = 0.0"),
            "system.m2_kg",
        ),
        (
            "bad_rule",
            good.replace("[chain]", "[chain]\nvelocity_rule = \"magic\""),
            "chain.velocity_rule",
        ),
        (
            "nan_angle",
            good.replace("d_theta_deg = -20.0", "d_theta_deg = nan"),
            "chain.d_theta_deg",
        ),
        (
            "unknown_key",
            good.replace("[chain]", "[chain]\nsegments = 3"),
            "segments",
        ),
        (
            "bad_method",
            good.replace("method = \"tsit45\"", "method = \"rk4\""),
            "chain.method",
        ),
        (
            "bad_linear_algebra",
            good.replace("[chain]", "[chain]\nlinear_algebra = \"banded\""),
            "chain.linear_algebra",
        ),
        (
            "negative_brake_minimum",
            good.replace("[chain]", "[chain]\nF_min_N = -0.02"),
            "chain.F_min_N",
        ),
        (
            "bad_distribution",
            good.replace("distribution = \"normal\"", "distribution = \"cauchy\""),
            "monte_carlo.distribution",
        ),
        (
            "negative_spread",
            good.replace("d_theta_spread_deg = 10.0", "d_theta_spread_deg = -1.0"),
            "monte_carlo.d_theta_spread_deg",
        ),
        (
            "verlet_fraction_at_the_stability_limit",
            good.replace(
                "method = \"tsit45\"",
                "method = \"verlet\"\nverlet_fraction = 1.0",
            ),
            "chain.verlet_fraction",
        ),
        (
            "verlet_fraction_without_verlet",
            good.replace("[chain]", "[chain]\nverlet_fraction = 0.25"),
            "chain.verlet_fraction",
        ),
        (
            "verlet_with_damped_links",
            good.replace(
                "method = \"tsit45\"",
                "method = \"verlet\"\ndamping_N_s = 5.0",
            ),
            "chain.damping_N_s",
        ),
        (
            "rodas3_with_damped_links",
            good.replace(
                "method = \"tsit45\"",
                "method = \"rodas3\"\ndamping_N_s = 5.0",
            ),
            "chain.damping_N_s",
        ),
        (
            // the law's tensions are positive (the brake's own minimum, chain.F_min_N, may be 0)
            "zero_law_tension",
            good.replace("F_min_N = 0.02", "F_min_N = 0.0"),
            "law.F_min_N",
        ),
        (
            "bad_bound",
            good.replace("bound = \"at_most\"", "bound = \"under\""),
            "bound",
        ),
    ];
    for (name, text, key) in cases {
        assert_rejected(&format!("chain_bad_{name}"), &text, key);
    }
}
