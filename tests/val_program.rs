//! The nominal program: switches located as events, dense output, determinism of the outputs, and the
//! errors for bad scenario files.

mod common;
use common::{assert_rejected, bin, run_text, separation_state, tmp};

use std::path::Path;
use tether_deploy::control::laws::{law24_mode, Law24, Relay27, TensionLaw};
use tether_deploy::control::program::{NominalProgram, ProgramSpec, StopCondition};
use tether_deploy::nominal::{tolerances, NominalModel, NominalState};
use tether_deploy::params::{Earth, Orbit, SystemParams};
use tether_deploy::solver::{Control, Events, Settings};

/// A system and law that are not the paper's: heavier base, lighter tether, 3-D initial state.
fn other_case() -> (NominalModel, Law24, NominalState) {
    let model = NominalModel::new(
        SystemParams::new(45.0, 6.0, 0.1e-3).unwrap(),
        Orbit::circular(Earth::default(), 700e3).unwrap(),
    );
    let law = Law24::new(
        5.0,
        3.0,
        12e3,
        model.orbit.omega(),
        model.sys,
        Some(0.01),
        Some(0.3),
    )
    .unwrap();
    let s = NominalState {
        l: 0.01,
        l_dot: 2.0,
        theta: 0.1,
        theta_dot: 0.0,
        beta: 0.15,
        beta_dot: 1e-5,
    };
    (model, law, s)
}

#[test]
fn val_program_clamp_release_located_to_1e_6_s() {
    // The release of the F_min clamp is where formula (24) rises through F_min. Locate that instant
    // independently: integrate with the clamp's constant tension only (no events) at rtol 1e-13 and bisect
    // the formula along the dense output; the program's event (rtol 1e-10) must agree to 1e-6 s.
    for (model, law, s) in [
        {
            let m = NominalModel::paper();
            let l = Law24::new(4.0, 4.0, 30e3, m.orbit.omega(), m.sys, Some(0.02), None).unwrap();
            (m, l, separation_state(2.5))
        },
        other_case(),
    ] {
        let spec = ProgramSpec {
            stop: StopCondition::Time,
            t0: s.l / s.l_dot,
            t_max: 8000.0,
            rtol: 1e-10,
        };
        let p = NominalProgram::build(&model, &law, &s, &spec).unwrap();
        let ev = p
            .switches
            .iter()
            .find(|e| e.from == "F_min")
            .expect("the clamp is released");
        let f_min = law.f_min.unwrap();
        let mut found = None;
        let mut prev: Option<(f64, f64)> = None;
        model
            .integrate(
                &s,
                (spec.t0, 8000.0),
                &Settings::new(tolerances(1e-13)),
                |_, _| f_min,
                Events::none(),
                |v| {
                    let g = law.formula(v.y) - f_min;
                    if let Some((_, gp)) = prev {
                        if gp < 0.0 && g >= 0.0 && found.is_none() {
                            let (mut a, mut b) = (v.t_prev, v.t);
                            while b - a > 1e-9 {
                                let m = 0.5 * (a + b);
                                if law.formula(&v.interpolate(m).unwrap()) - f_min < 0.0 {
                                    a = m
                                } else {
                                    b = m
                                }
                            }
                            found = Some(0.5 * (a + b));
                            return Control::Stop;
                        }
                    }
                    prev = Some((v.t, g));
                    Control::Continue
                },
            )
            .unwrap();
        let t_ref = found.expect("reference crossing");
        assert!(
            (ev.t - t_ref).abs() <= 1e-6,
            "event {} vs reference {t_ref}",
            ev.t
        );
    }
}

#[test]
fn val_program_modes_consistent_at_every_knot() {
    // No switch is stepped over: in the formula mode the formula lies within [F_min, F_max] at every
    // accepted step, and in a clamped mode outside it (to round-off of the event location, 1e-12 N).
    let (model, law, s) = other_case();
    let spec = ProgramSpec {
        stop: StopCondition::Time,
        t0: s.l / s.l_dot,
        t_max: 5.0 * model.orbit.period(),
        rtol: 1e-9,
    };
    let p = NominalProgram::build(&model, &law, &s, &spec).unwrap();
    assert!(!p.switches.is_empty());
    let eps = 1e-12;
    for k in p.knots() {
        let f = law.formula(&k.y);
        match k.mode {
            law24_mode::FORMULA => assert!(f >= 0.01 - eps && f <= 0.3 + eps, "t {} f {f}", k.t),
            law24_mode::AT_MIN => assert!(f <= 0.01 + eps, "t {} f {f}", k.t),
            law24_mode::AT_MAX => assert!(f >= 0.3 - eps, "t {} f {f}", k.t),
            _ => unreachable!(),
        }
    }
}

/// A relay (27) case that is not the paper's (12 kg / 8 kg, 0.3 kg/km, 900 km, t_n = 3000 s), to V = 0,
/// with its program's rtol.
fn relay_case(rtol: f64) -> (NominalModel, Relay27, NominalState, ProgramSpec) {
    let model = NominalModel::new(
        SystemParams::new(12.0, 8.0, 0.3e-3).unwrap(),
        Orbit::circular(Earth::default(), 900e3).unwrap(),
    );
    let relay = Relay27::new(0.015, 0.3, 3000.0).unwrap();
    let s = separation_state(3.0);
    let spec = ProgramSpec {
        stop: StopCondition::RateZero,
        t0: s.l / s.l_dot,
        t_max: 20000.0,
        rtol,
    };
    (model, relay, s, spec)
}

#[test]
fn val_program_relay_switch_at_t_n_and_dense_output() {
    // The relay switch happens at t_n exactly (to the event location, 1e-9 s), and the dense output
    // agrees with an independent integration stopped at the query times (relative 1e-7: Hermite
    // interpolation error on steps of rtol 1e-10).
    let (model, relay, s, spec) = relay_case(1e-10);
    let p = NominalProgram::build(&model, &relay, &s, &spec).unwrap();
    assert_eq!(p.switches.len(), 1);
    assert!((p.switches[0].t - 3000.0).abs() < 1e-9);
    assert!(
        p.last().v().abs() < 1e-9,
        "stops at V = 0: {}",
        p.last().v()
    );
    assert!(p.t_end() > 3100.0);
    for tq in [500.0, 2999.0, 3050.0, 3100.0, p.t_end() - 1.0] {
        let direct = model
            .integrate(
                &s,
                (spec.t0, tq),
                &Settings::new(tolerances(1e-12)),
                |t, y| relay.tension(relay.initial_mode(t, y), t, y),
                Events {
                    roots: |t: f64, _: &[f64], g: &mut [f64]| g[0] = t - 3000.0,
                    count: 1,
                },
                |_| Control::Continue,
            )
            .unwrap();
        // the direct run stops at the switch when tq > t_n: finish it in the second mode
        let y = if direct.t < tq {
            model
                .integrate_from(
                    &NominalState::from_slice(&direct.y),
                    direct.y[6],
                    (direct.t, tq),
                    &Settings::new(tolerances(1e-12)),
                    |_, _| 0.3,
                    Events::none(),
                    |_| Control::Continue,
                )
                .unwrap()
                .y
        } else {
            direct.y
        };
        let pt = p.at(tq);
        assert!(
            (pt.l() - y[0]).abs() <= 1e-7 * y[0],
            "L at {tq}: {} vs {}",
            pt.l(),
            y[0]
        );
        assert!(
            (pt.v() - y[1]).abs() <= 1e-7 * y[1].abs().max(1.0),
            "V at {tq}"
        );
    }
}

#[test]
fn val_program_same_run_twice_gives_identical_bytes() {
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("paper-cases/relay27_fig4.toml");
    let (a, b) = (tmp("det_a"), tmp("det_b"));
    for d in [&a, &b] {
        let st = std::process::Command::new(bin())
            .arg("run")
            .arg(&case)
            .arg("--out")
            .arg(d)
            .status()
            .unwrap();
        assert!(st.success());
    }
    let mut n = 0;
    for f in std::fs::read_dir(&a).unwrap() {
        let f = f.unwrap().path();
        let other = b.join(f.file_name().unwrap());
        assert_eq!(
            std::fs::read(&f).unwrap(),
            std::fs::read(&other).unwrap(),
            "{}",
            f.display()
        );
        n += 1;
    }
    assert!(
        n >= 4,
        "expected the series, comparison, events and summary files, found {n}"
    );
}

const GOOD: &str = r#"
title = "t"
kind = "nominal"
[system]
m1_kg = 20.0
m2_kg = 10.0
rho_kg_per_km = 0.2
[initial]
V0_m_per_s = 2.5
[law]
kind = "relay27"
F_min_N = 0.02
F_max_N = 0.434
t_n_s = 4730.0
L_end_km = 30.0
[stop]
kind = "rate_zero"
t_max_s = 20000.0
"#;

#[test]
fn val_input_bad_scenarios_name_the_key_and_write_nothing() {
    let (ok, _, files) = run_text("bad_good", GOOD);
    assert!(ok && files >= 3);
    let cases = [
        (
            "unknown_key",
            GOOD.replace("m2_kg = 10.0", "m2_kg = 10.0\nm3_kg = 1.0"),
            "m3_kg",
        ),
        ("missing_field", GOOD.replace("m2_kg = 10.0\n", ""), "m2_kg"),
        (
            "negative",
            GOOD.replace("m2_kg = 10.0", "m2_kg = -10.0"),
            "system.m2_kg",
        ),
        (
            "non_finite",
            GOOD.replace("V0_m_per_s = 2.5", "V0_m_per_s = nan"),
            "initial.V0_m_per_s",
        ),
        (
            "infinite",
            GOOD.replace("F_max_N = 0.434", "F_max_N = inf"),
            "law.F_max",
        ),
        (
            "unreachable_length",
            GOOD.replace("L_end_km = 30.0", "L_end_km = 150.0"),
            "law.L_end_km",
        ),
        (
            "bad_kind",
            GOOD.replace("kind = \"relay27\"", "kind = \"relay99\""),
            "relay99",
        ),
        (
            "bad_rtol",
            format!("{GOOD}[solver]\nrtol = 0.5\n"),
            "solver.rtol",
        ),
        (
            "wrong_type",
            GOOD.replace("m1_kg = 20.0", "m1_kg = \"twenty\""),
            "m1_kg",
        ),
    ];
    for (name, text, key) in cases {
        assert_rejected(&format!("bad_{name}"), &text, key);
    }
}

#[test]
fn val_program_cursor_lookups_are_bitwise_the_plain_lookups() {
    // NominalProgram::at_from (the cursor the feedback keeps) must return exactly what at returns,
    // whatever the cursor holds: every knot time (where the intervals change), the switch instant,
    // times between knots, before the start and after the end, visited forwards, backwards and at
    // random, each from a cursor left by the previous lookup and from a stale or out-of-range one.
    use proptest::prelude::*;
    use tether_deploy::control::program::ProgramCursor;
    let (model, relay, s, spec) = relay_case(1e-8);
    let p = NominalProgram::build(&model, &relay, &s, &spec).unwrap();
    assert_eq!(p.switches.len(), 1, "two segments");
    let bits = |q: &tether_deploy::control::program::ProgramPoint| {
        let mut v: Vec<u64> = q.y.iter().map(|x| x.to_bits()).collect();
        v.extend([q.t.to_bits(), q.f_n.to_bits(), q.mode as u64]);
        v
    };
    let mut times: Vec<f64> = p.knots().iter().map(|k| k.t).collect();
    let mids: Vec<f64> = times.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    times.extend(mids);
    times.extend([
        p.switches[0].t,
        p.t_start() - 5.0,
        p.t_end() + 5.0,
        f64::NAN,
    ]);
    times.sort_by(f64::total_cmp);
    let mut cursor = ProgramCursor::default();
    for order in [false, true] {
        let seq: Vec<f64> = if order {
            times.iter().rev().copied().collect()
        } else {
            times.clone()
        };
        for &t in &seq {
            assert_eq!(bits(&p.at_from(t, &mut cursor)), bits(&p.at(t)), "t = {t}");
        }
    }
    let n = times.len();
    proptest!(ProptestConfig::with_cases(2000), |(i in 0..n, seg in 0usize..4, knot in 0usize..5000)| {
        let mut c = ProgramCursor { segment: seg, knot };
        prop_assert_eq!(bits(&p.at_from(times[i], &mut c)), bits(&p.at(times[i])));
        // and from the cursor that lookup left, at the next time
        let j = (i + 1) % n;
        prop_assert_eq!(bits(&p.at_from(times[j], &mut c)), bits(&p.at(times[j])));
    });
}
