//! Bad chain scenarios give a message naming the key and write nothing.

use std::path::PathBuf;

fn run_text(name: &str, text: &str) -> (bool, String, usize) {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("chain_bad_{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join(format!("{name}.toml"));
    std::fs::write(&f, text).unwrap();
    let out = dir.join("out");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_tether-deploy"))
        .arg("run")
        .arg(&f)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let files = std::fs::read_dir(&out).map(|d| d.count()).unwrap_or(0);
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        files,
    )
}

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
    ];
    for (name, text, key) in cases {
        let (ok, err, files) = run_text(name, &text);
        assert!(!ok, "{name} was accepted");
        assert!(
            err.contains(key),
            "{name}: message does not name `{key}`: {err}"
        );
        assert_eq!(files, 0, "{name}: something was written");
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
}
