//! Helpers shared by the integration tests.
#![allow(dead_code)]

use tether_deploy::nominal::coefficients::{r_e, v_e};
use tether_deploy::nominal::{tolerances, NominalModel, NominalState};
use tether_deploy::solver::{Control, Events, Settings};

/// Tension that holds the length fixed: F_n = v_e L [bracket of eq. 20] - R_e, so that L'' = 0.
pub fn holding_tension(model: &NominalModel, y: &[f64]) -> f64 {
    let om = model.orbit.omega();
    let (l, ld, th, thd, be, bed) = (y[0], y[1], y[2], y[3], y[4], y[5]);
    let c2 = th.cos().powi(2);
    let (sb, cb) = be.sin_cos();
    let bracket = thd * thd + 2.0 * thd * om * cb + bed * bed * c2 - om * om * c2 * sb * sb
        + om * bed * sb * (2.0 * th).sin()
        + 3.0 * om * om * c2 * cb * cb;
    v_e(&model.sys, l) * l * bracket - r_e(&model.sys, l, ld)
}

/// Times where component `k` of the state crosses zero upward, located by bisection of the solver's dense
/// output to 1e-9 s.
pub fn upward_crossings(
    model: &NominalModel,
    s0: &NominalState,
    t_end: f64,
    rtol: f64,
    k: usize,
) -> Vec<f64> {
    let settings = Settings::new(tolerances(rtol));
    let mut out = Vec::new();
    let mut prev: Option<f64> = None;
    model
        .integrate(
            s0,
            (0.0, t_end),
            &settings,
            |_, y| holding_tension(model, y),
            Events::none(),
            |v| {
                let now = v.y[k];
                if let Some(p) = prev {
                    if p < 0.0 && now >= 0.0 {
                        let (mut a, mut b) = (v.t_prev, v.t);
                        while b - a > 1e-9 {
                            let m = 0.5 * (a + b);
                            if v.interpolate(m).unwrap()[k] < 0.0 {
                                a = m;
                            } else {
                                b = m;
                            }
                        }
                        out.push(0.5 * (a + b));
                    }
                }
                prev = Some(now);
                Control::Continue
            },
        )
        .unwrap();
    out
}

/// The separation state of the nominal programs in the tests: L0 = 1 cm along the local vertical at rate
/// `v0` (m/s).
pub fn separation_state(v0: f64) -> NominalState {
    NominalState {
        l: 0.01,
        l_dot: v0,
        theta: 0.0,
        theta_dot: 0.0,
        beta: 0.0,
        beta_dot: 0.0,
    }
}

/// The command-line binary.
pub fn bin() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_BIN_EXE_tether-deploy"))
}

/// A fresh, empty folder `name` under the test target folder.
pub fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Run `tether-deploy run` on a scenario text written to a fresh folder `name`; return (success, stderr,
/// number of files in the output folder).
pub fn run_text(name: &str, text: &str) -> (bool, String, usize) {
    let dir = tmp(name);
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join(format!("{name}.toml"));
    std::fs::write(&f, text).unwrap();
    let out = dir.join("out");
    let o = std::process::Command::new(bin())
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

/// The scenario text `name` is rejected with a message that names `key`, without a panic, and nothing is
/// written.
pub fn assert_rejected(name: &str, text: &str, key: &str) {
    let (ok, err, files) = run_text(name, text);
    assert!(!ok, "{name} was accepted");
    assert!(
        err.contains(key),
        "{name}: message does not name `{key}`: {err}"
    );
    assert_eq!(files, 0, "{name}: something was written");
    assert!(!err.contains("panicked"), "{name}: panic: {err}");
}

/// The property tests' configuration: `cases` cases from a fixed seed, so that CI runs the same cases
/// every time; setting PROPTEST_RNG_SEED (proptest's own variable) explores others.
pub fn proptest_config(cases: u32) -> proptest::test_runner::Config {
    let default = proptest::test_runner::Config::default();
    proptest::test_runner::Config {
        cases,
        rng_seed: if std::env::var("PROPTEST_RNG_SEED").is_ok() {
            default.rng_seed
        } else {
            proptest::test_runner::RngSeed::Fixed(20261214)
        },
        ..default
    }
}

/// Direction number `dir` of the chain Jacobian-vector product checks: components in [-1, 1] (a fixed
/// pseudo-random pattern), scaled by 1e-3 on the velocity and mechanism-rate slots (i mod 6 >= 3) so that
/// a central difference with step h moves positions by ~h m and velocities by ~1e-3 h m/s.
pub fn chain_direction(nn: usize, dir: usize) -> Vec<f64> {
    (0..nn)
        .map(|i| {
            (((i * 7 + dir * 13) % 11) as f64 - 5.0) / 5.0 * if i % 6 < 3 { 1.0 } else { 1e-3 }
        })
        .collect()
}

/// The path of a paper case, `paper-cases/<name>` (e.g. "law24_fig2.toml").
pub fn case_path(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("paper-cases")
        .join(name)
}

/// A paper case, loaded (not yet validated).
pub fn scenario(name: &str) -> tether_deploy::scenario::Scenario {
    tether_deploy::scenario::Scenario::load(&case_path(name))
        .unwrap_or_else(|e| panic!("paper case {name}: {e}"))
}

/// A nominal paper case, validated.
pub fn nominal(name: &str) -> tether_deploy::scenario::NominalScenario {
    scenario(name)
        .nominal()
        .unwrap_or_else(|e| panic!("paper case {name}: {e}"))
}

/// A chain paper case, validated.
pub fn chain(name: &str) -> tether_deploy::scenario::ChainScenario {
    scenario(name)
        .chain()
        .unwrap_or_else(|e| panic!("paper case {name}: {e}"))
}

/// The paper's value of `quantity` in a scenario's `[[paper]]` table.
pub fn paper_value(
    sc: &tether_deploy::scenario::Scenario,
    quantity: tether_deploy::scenario::Quantity,
) -> tether_deploy::scenario::PaperValue {
    sc.file
        .paper
        .iter()
        .find(|p| p.quantity == quantity)
        .cloned()
        .unwrap_or_else(|| panic!("{}: no [[paper]] entry for {}", sc.path, quantity.name()))
}

/// Our quantities of a chain paper case (the run as written and the one with ideal separation), as
/// `reproduce` computes them.
pub fn chain_quantities(
    cs: &tether_deploy::scenario::ChainScenario,
) -> std::collections::BTreeMap<tether_deploy::scenario::Quantity, f64> {
    use tether_deploy::app::chain::{chain_quantities, measures};
    let case = &cs.case;
    let (prog, run) = case.run(|_, _| {}).unwrap();
    let mut ideal = case.clone();
    ideal.separation = case.ideal_separation();
    let (_, irun) = ideal.run(|_, _| {}).unwrap();
    let (ei, si) = measures(&ideal.spec, &prog, &irun);
    let (ep, sp) = measures(&case.spec, &prog, &run);
    chain_quantities((&ei, &si), (&ep, &sp))
}

/// A cheap campaign: the relay chain case with 10 km segments (4 points), 12 runs.
pub fn campaign_scenario(dir: &std::path::Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(case_path("chain_relay27_fig5b.toml"))
        .unwrap()
        .replace("segment_km = 3.0", "segment_km = 10.0")
        .replace("runs = 1000", "runs = 12");
    assert!(text.contains("segment_km = 10.0") && text.contains("runs = 12"));
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join("campaign.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// The three outputs of a Monte Carlo in `dir`.
pub fn mc_outputs(dir: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    ["csv", "json", "png"]
        .iter()
        .map(|ext| {
            let f = dir.join(format!("campaign_monte_carlo.{ext}"));
            (
                ext.to_string(),
                std::fs::read(&f).unwrap_or_else(|e| panic!("{}: {e}", f.display())),
            )
        })
        .collect()
}

/// A chain of `masses` along a direction tilted out of the orbital plane (3-D), relative to the Kepler
/// circle of orbital rate `om` (rad/s) (positions and velocities relative to its moving point), spinning about its first
/// point at `spin` rad/s about an axis normal to the chain and tilted too, on top of the orbital rotation;
/// the first link's rest length is `first`, the others `spacing` (m). With spin 0 the links are
/// stretched by 1e-4. With spin > 0 the links are stretched by the centrifugal tension of the end body,
/// m_end spin^2 L / 7070 N (the interior masses are small), so that they stay taut: the motion is smooth.
/// Used by the Verlet and the Rosenbrock tests (none of it is a paper case).
pub fn tilted_chain(
    masses: &[f64],
    spacing: f64,
    first: f64,
    spin: f64,
    om: f64,
) -> (tether_deploy::chain::Chain, Vec<f64>) {
    use tether_deploy::chain::{idx_l, Chain};
    let n = masses.len();
    let unit = |v: [f64; 3]| {
        let nn = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        [v[0] / nn, v[1] / nn, v[2] / nn]
    };
    let e = unit([-0.9, 0.3, 0.3]);
    // a spin axis normal to e
    let a = unit([0.3 * 0.3 + 0.3 * 0.3, 0.9 * 0.3, 0.9 * 0.3]);
    let length = first + spacing * (n - 2) as f64;
    let strain = if spin > 0.0 {
        masses[n - 1] * spin * spin * length / 7070.0
    } else {
        1e-4
    };
    let mut y = vec![0.0; 6 * n + 4];
    let mut s = 0.0;
    for k in 0..n {
        if k > 0 {
            s += if k == 1 { first } else { spacing } * (1.0 + strain);
        }
        let q = [s * e[0], s * e[1], s * e[2]];
        y[6 * k..6 * k + 3].copy_from_slice(&q);
        // orbital rotation of the offset, spin (a x q), and a small perturbation
        let sx = [
            a[1] * q[2] - a[2] * q[1],
            a[2] * q[0] - a[0] * q[2],
            a[0] * q[1] - a[1] * q[0],
        ];
        let w = [
            -om * q[1] + spin * sx[0] + 1e-3 * (k as f64).sin(),
            om * q[0] + spin * sx[1] + 2e-3 * (k as f64).cos(),
            spin * sx[2] + 5e-4 * k as f64,
        ];
        y[6 * k + 3..6 * k + 6].copy_from_slice(&w);
    }
    let fixed = vec![spacing; n - 2];
    let chain = Chain::new(masses.to_vec(), fixed).unwrap();
    y[idx_l(n)] = length;
    (chain, y)
}

/// A small mission scenario at 800 km (the tests of `val_mission` and `val_program_phase`): a 60 kg and
/// an 8 kg body, law (24) to 2 km as the first phase, then `phases`; `kind` is the scenario kind and
/// `extra` is inserted before the phases (environment, release).
pub fn small_mission(kind: &str, phases: &str, extra: &str) -> String {
    format!(
        r#"title = "test mission"
kind = "{kind}"
[system]
m1_kg = 60.0
m2_kg = 8.0
rho_kg_per_km = 0.25
[orbit]
altitude_km = 800.0
[initial]
V0_m_per_s = 2.0
L0_m = 0.01
[law]
kind = "law24"
a = 4.0
b = 4.0
L_end_km = 2.0
F_min_N = 0.005
[stop]
kind = "length_and_rate"
delta_l_m = 20.0
delta_V_m_per_s = 0.01
t_max_s = 30000.0
[solver]
rtol = 1e-10
[chain]
segment_km = 0.5
stiffness_N = 5000.0
m_i_kg = 0.2
p_l_N_per_m = 0.243
p_V_N_s_per_m = 7.824
rtol = 1e-8
dt_out_s = 10.0
points_every = 0
{extra}
{phases}
"#
    )
}
