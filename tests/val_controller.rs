//! The sampled controller (issue 15, `control::sampled`, `chain::controller`): the ideal limit is today's
//! code bit for bit, the sampled loop converges to the continuous one as T_s -> 0 at first order, the
//! measurements have the statistics specified, the energy ledger closes, a Monte Carlo with noise does
//! not depend on the thread count, and bad `[controller]` keys are refused by name.

mod common;

use std::collections::BTreeMap;
use tether_deploy::chain::case::ChainCase;
use tether_deploy::chain::controller::simulate_sampled;
use tether_deploy::chain::simulate::{simulate, ChainMethod, ChainRun};
use tether_deploy::control::feedback::Feedback;
use tether_deploy::control::sampled::{quantise, ControllerSpec, Encoder, Record};

/// FNV-1a 64 of a file's bytes (the hashes of `tests/data/ideal_chain_e892a52.txt`).
fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

#[test]
fn val_controller_ideal_is_byte_identical_to_main_before_it() {
    // No [controller] section: `tether-deploy run` of both paper chain cases writes the same bytes as the
    // code before the controller existed (main at commit e892a52, hashes and sizes recorded from its binary).
    let root = env!("CARGO_MANIFEST_DIR");
    let expected =
        std::fs::read_to_string(format!("{root}/tests/data/ideal_chain_e892a52.txt")).unwrap();
    let mut want = BTreeMap::new();
    for line in expected.lines().filter(|l| !l.starts_with('#')) {
        let f: Vec<&str> = line.split_whitespace().collect();
        want.insert(
            f[0].to_string(),
            (f[1].parse::<usize>().unwrap(), f[2].to_string()),
        );
    }
    assert_eq!(want.len(), 8);
    let out = std::env::temp_dir().join(format!("val_controller_ideal_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    std::env::set_current_dir(root).unwrap();
    let mut got = BTreeMap::new();
    for case in ["chain_law24_fig5a", "chain_relay27_fig5b"] {
        let dir = out.join(case);
        tether_deploy::app::commands::run(
            std::path::Path::new(&format!("paper-cases/{case}.toml")),
            Some(dir.clone()),
        )
        .unwrap();
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            let b = std::fs::read(&p).unwrap();
            got.insert(
                p.file_name().unwrap().to_string_lossy().to_string(),
                (b.len(), format!("{:016x}", fnv1a64(&b))),
            );
        }
    }
    let _ = std::fs::remove_dir_all(&out);
    assert_eq!(got, want);
}

fn law24_case() -> ChainCase {
    common::chain("chain_law24_fig5a.toml").case
}

/// The first `t_len` seconds of the case's chain, continuous (`ctl` None) or sampled; the lengths on the
/// output grid by grid index, and the controller's log.
fn short_run(
    case: &ChainCase,
    t_len: f64,
    method: ChainMethod,
    ctl: Option<&ControllerSpec>,
) -> (ChainRun, BTreeMap<i64, f64>, Vec<Record>) {
    let prog = case.deployment.program().unwrap();
    let mut spec = case.spec.clone();
    spec.t_end = prog.t_start() + t_len;
    spec.method = method;
    let fb = Feedback::new(&prog, spec.gains.0, spec.gains.1, spec.sys.rho());
    let l_end = case.deployment.l_end;
    let (run, log) = match ctl {
        None => (
            simulate(&spec, &fb, &case.separation, l_end, |_| {}).unwrap(),
            Vec::new(),
        ),
        Some(c) => simulate_sampled(&spec, &fb, c, &case.separation, l_end, |_| {}).unwrap(),
    };
    let grid = run
        .samples
        .iter()
        .filter_map(|s| {
            let k = s.t / spec.dt_out;
            ((k - k.round()).abs() < 1e-9).then(|| (k.round() as i64, s.l))
        })
        .collect();
    (run, grid, log)
}

fn max_diff(a: &BTreeMap<i64, f64>, b: &BTreeMap<i64, f64>) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().map(|(k, x)| (x - b[k]).abs()).fold(0.0, f64::max)
}

#[test]
fn val_controller_zoh_converges_to_the_continuous_loop_at_first_order() {
    // The paper's law (24) case (-20 deg), its first 1500 s (two points, then the first insertion at
    // 3 km), sampled at T_s = 0.02 ... 0.0025 s with no delay, exact measurements and the rate over one
    // sample, against the continuous law. The hold and the backward difference each act as a delay of
    // T_s / 2, so max |l_s - l_c| = O(T_s): the fitted slope of log error against log T_s is 1. T_s stays
    // four times below the predicted stability limit of the rate loop, 2 m_i / p_V = 0.077 s (at 0.1 s the
    // loop is unstable: validation/CONTROL.md), where the next term, relative O(T_s / 0.077) <= 0.26,
    // can bend the fitted slope by about 0.1-0.2: tolerance 0.2.
    let case = law24_case();
    let (_, cont, _) = short_run(&case, 1500.0, ChainMethod::Explicit, None);
    let periods = [0.02, 0.01, 0.005, 0.0025];
    let mut errs = Vec::new();
    for ts in periods {
        let ctl = ControllerSpec::sampled_only(ts, case.spec.f_min);
        let (_, grid, _) = short_run(&case, 1500.0, ChainMethod::Explicit, Some(&ctl));
        errs.push(max_diff(&grid, &cont));
    }
    let x: Vec<f64> = periods.iter().map(|t| t.ln()).collect();
    let y: Vec<f64> = errs.iter().map(|e| e.ln()).collect();
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let slope = x
        .iter()
        .zip(&y)
        .map(|(a, b)| (a - mx) * (b - my))
        .sum::<f64>()
        / x.iter().map(|a| (a - mx).powi(2)).sum::<f64>();
    eprintln!("T_s {periods:?}: max |l_s - l_c| = {errs:?} m, slope {slope:.3}");
    assert!((slope - 1.0).abs() < 0.2, "order {slope}, errors {errs:?}");
}

/// Mean and standard deviation (n - 1) of `v`.
fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let s = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    (m, s)
}

#[test]
fn val_controller_encoder_statistics_are_as_specified() {
    let n = 100_000;
    // 1. quantiser alone, q = 0.1 m, the length swept over 7310 counts: the error is uniform on
    // [-q/2, q/2]: mean 0 and standard deviation q / sqrt(12) = 0.028868 m; the sweep is deterministic and
    // equidistributed, so the mean is within 3 standard errors 3 (q / sqrt 12) / sqrt(n) = 2.7e-4 m and
    // the standard deviation within 1 % (the sample std of n uniform values has a relative standard error
    // of 0.45 / sqrt(n) = 0.14 %); every reading is a whole number of counts (to round-off 1e-9).
    let q = 0.1;
    let mut enc = Encoder::new(q, 0.0, 0.0, 1, 0);
    let (mut errs, mut off_count) = (Vec::with_capacity(n), 0.0f64);
    for k in 0..n {
        let l = 1000.0 + 0.00731 * k as f64;
        let m = enc.measure(l);
        errs.push(m - l);
        off_count = off_count.max((m / q - (m / q).round()).abs());
    }
    let (m, s) = mean_std(&errs);
    let sd = q / 12f64.sqrt();
    assert!(m.abs() < 3.0 * sd / (n as f64).sqrt(), "quantiser mean {m}");
    assert!((s / sd - 1.0).abs() < 0.01, "quantiser std {s} vs {sd}");
    assert!(off_count < 1e-9, "a reading off the counts by {off_count}");
    assert!(errs.iter().all(|e| e.abs() <= q / 2.0 + 1e-9));
    // 2. noise sigma = 0.5 m and bias 0.2 m without quantiser: mean 0.2 within 3 sigma / sqrt(n) =
    // 4.7e-3 m, std 0.5 within 3 standard errors 3 sigma / sqrt(2 n) = 3.4e-3 m (Gaussian)
    let mut enc = Encoder::new(0.0, 0.5, 0.2, 7, 0);
    let errs: Vec<f64> = (0..n).map(|_| enc.measure(100.0) - 100.0).collect();
    let (m, s) = mean_std(&errs);
    assert!(
        (m - 0.2).abs() < 3.0 * 0.5 / (n as f64).sqrt(),
        "noise mean {m}"
    );
    assert!(
        (s - 0.5).abs() < 3.0 * 0.5 / (2.0 * n as f64).sqrt(),
        "noise std {s}"
    );
    // 3. both: Sheppard, std^2 = sigma^2 + q^2/12 (sigma = 0.05 > q / 2 = 0.05: the correction holds to
    // 1e-4 relative for sigma >= q), within 3 standard errors
    let mut enc = Encoder::new(q, 0.05, 0.0, 11, 0);
    let errs: Vec<f64> = (0..n)
        .map(|k| {
            let l = 500.0 + 0.00731 * k as f64;
            enc.measure(l) - l
        })
        .collect();
    let (_, s) = mean_std(&errs);
    let want = (0.05f64.powi(2) + q * q / 12.0).sqrt();
    assert!(
        (s - want).abs() < 3.0 * want / (2.0 * n as f64).sqrt(),
        "std {s} vs {want}"
    );
    // 4. the seed and stream fix the sequence; another stream gives another
    let draw = |seed, stream| {
        let mut e = Encoder::new(0.0, 1.0, 0.0, seed, stream);
        (0..5).map(|_| e.measure(0.0)).collect::<Vec<_>>()
    };
    assert_eq!(draw(3, 4), draw(3, 4));
    assert_ne!(draw(3, 4), draw(3, 5));
    assert_eq!(quantise(0.26, 0.1), 0.1 * 3.0);
}

#[test]
fn val_controller_measurements_in_the_loop_are_as_specified() {
    // In a sampled run (T_s = 0.05 s, q = 1 cm, sigma = 2 cm, b = 5 cm, rate over 4 samples) the logged
    // measurements are the specified ones: l_m - l has mean b and standard deviation
    // sqrt(sigma^2 + q^2/12) within 3 standard errors; every rate is the backward difference of the
    // logged lengths over 4 samples (bit for bit from the 5th sample on); samples are T_s apart.
    let case = law24_case();
    let ctl = ControllerSpec {
        encoder_count: 0.01,
        length_noise: 0.02,
        length_bias: 0.05,
        rate_window: 4,
        seed: 99,
        ..ControllerSpec::sampled_only(0.05, case.spec.f_min)
    };
    let (_, _, log) = short_run(&case, 1000.0, ChainMethod::Explicit, Some(&ctl));
    assert_eq!(
        log.len(),
        20_000,
        "samples at t0 + k T_s before the end t0 + 1000 s"
    );
    let errs: Vec<f64> = log.iter().map(|r| r.l_meas - r.l_true).collect();
    let (m, s) = mean_std(&errs);
    let n = errs.len() as f64;
    let want = (0.02f64.powi(2) + 0.01f64.powi(2) / 12.0).sqrt();
    assert!((m - 0.05).abs() < 3.0 * want / n.sqrt(), "bias {m}");
    assert!(
        (s - want).abs() < 3.0 * want / (2.0 * n).sqrt(),
        "std {s} vs {want}"
    );
    for k in 4..log.len() {
        let v = (log[k].l_meas - log[k - 4].l_meas) / (4.0 * 0.05);
        assert_eq!(log[k].v_meas, v, "rate at sample {k}");
        let dt = log[k].t - log[k - 1].t;
        assert!((dt - 0.05).abs() < 1e-9, "sample spacing {dt}");
    }
}

#[test]
fn val_controller_energy_ledger_closes_with_a_limited_brake() {
    // The brake's work is integrated in the right-hand side whatever the force, so the balance
    // E + W_brake + W_rest - W_insert - E_0 closes as well as under the continuous law: the continuous run
    // of the same 1500 s closes to |r_c|; the sampled one with a passive floor growing with V^2, a
    // ceiling, a lag and a slew limit (all active: see the asserts on the modes) must close within
    // 10 |r_c| + 1e-4 J, i.e. at the integration tolerance, against a brake work of order 1e2 J.
    let case = law24_case();
    let residual = |run: &ChainRun| {
        let (a, b) = (&run.samples[0], run.samples.last().unwrap());
        (
            b.energy + b.w_brake + b.w_rest - b.w_insert - a.energy,
            b.w_brake,
        )
    };
    let (cont, _, _) = short_run(&case, 1500.0, ChainMethod::Explicit, None);
    let (rc, _) = residual(&cont);
    // the ceiling at half the largest command of the loop without limits, so that it acts
    let free = ControllerSpec::sampled_only(0.02, case.spec.f_min);
    let (_, _, log) = short_run(&case, 1500.0, ChainMethod::Explicit, Some(&free));
    let f_top = log.iter().map(|r| r.command).fold(0.0, f64::max);
    let ctl = ControllerSpec {
        brake_floor: 0.01,
        brake_floor_per_speed2: 0.005,
        brake_max: 0.5 * f_top,
        brake_lag: 0.02,
        brake_slew: 50.0,
        ..ControllerSpec::sampled_only(0.02, case.spec.f_min)
    };
    let (run, _, log) = short_run(&case, 1500.0, ChainMethod::Explicit, Some(&ctl));
    let (rs, wb) = residual(&run);
    eprintln!(
        "residual continuous {rc:e} J, sampled {rs:e} J, brake work {wb} J, top command {f_top} N, switches {}",
        run.switches.len()
    );
    assert!(
        rs.abs() < 10.0 * rc.abs() + 1e-4,
        "residual {rs} J (continuous {rc} J)"
    );
    assert!(
        log.iter().any(|r| r.command == 0.5 * f_top),
        "the ceiling was reached"
    );
    assert!(
        run.switches
            .iter()
            .any(|s| s.2 == tether_deploy::chain::simulate::MechanismMode::Free),
        "the floor was reached"
    );
    assert!(wb.abs() > 1.0);
}

#[test]
fn val_controller_monte_carlo_with_noise_is_the_same_on_1_and_2_threads() {
    // Run i's noise is stream i of the controller's seed and its separation stream i of the Monte Carlo
    // seed: 4 runs of the relay case with a noisy sampled controller give identical results (every
    // field, bit for bit) on pools of 1 and 2 threads; and the noise is really there: the results differ
    // from the same runs with a noise-free encoder.
    use tether_deploy::app::studies::monte_carlo::monte_carlo_runs;
    let cs = common::chain("chain_relay27_fig5b.toml");
    let mut case = cs.case.clone();
    let noisy = ControllerSpec {
        encoder_count: 0.01,
        length_noise: 0.05,
        seed: 5,
        ..ControllerSpec::sampled_only(0.05, case.spec.f_min)
    };
    case.controller = Some(noisy);
    let mut mc = cs
        .monte_carlo
        .expect("the relay case has a [monte_carlo] section");
    mc.runs = 4;
    let on = |threads: usize, case: &ChainCase| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| monte_carlo_runs(case, &mc, 0..mc.runs, &|| {}).unwrap())
    };
    let one = on(1, &case);
    let two = on(2, &case);
    assert_eq!(one.failures(), 0, "{:?}", one.runs);
    assert_eq!(one, two);
    case.controller = Some(ControllerSpec {
        length_noise: 0.0,
        ..noisy
    });
    let quiet = on(2, &case);
    for (a, b) in one.runs.iter().zip(&quiet.runs) {
        assert_ne!(a.result, b.result, "run {}: noise changes the run", a.index);
    }
}

#[test]
fn val_controller_runs_under_verlet_and_esdirk34() {
    // The controller only cuts the integration at its instants, so every method integrates the sampled
    // loop as it integrates the continuous one: over 300 s (T_s = 0.02 s) Verlet (second order, fixed
    // step) and ESDIRK34 differ from Tsit45 on the sampled loop by no more than 10 times (+ 1 mm) what
    // they differ by on the continuous loop.
    use tether_deploy::solver::{ImplicitMethod, LinearAlgebra};
    let case = law24_case();
    let ctl = ControllerSpec::sampled_only(0.02, case.spec.f_min);
    let (_, c_ref, _) = short_run(&case, 300.0, ChainMethod::Explicit, None);
    let (_, s_ref, _) = short_run(&case, 300.0, ChainMethod::Explicit, Some(&ctl));
    for m in [
        ChainMethod::Verlet { fraction: 0.5 },
        ChainMethod::Implicit(ImplicitMethod::Esdirk34, LinearAlgebra::Sparse),
    ] {
        let (_, c, _) = short_run(&case, 300.0, m, None);
        let (_, s, _) = short_run(&case, 300.0, m, Some(&ctl));
        let (dc, ds) = (max_diff(&c, &c_ref), max_diff(&s, &s_ref));
        eprintln!("{}: continuous {dc:e} m, sampled {ds:e} m", m.label());
        assert!(ds < 10.0 * dc + 1e-3, "{}: {ds} m vs {dc} m", m.label());
    }
}

#[test]
fn val_controller_bad_keys_are_refused_by_name() {
    let good = std::fs::read_to_string(format!(
        "{}/paper-cases/chain_relay27_fig5b.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let with = |section: &str| {
        good.replace(
            "[monte_carlo]",
            &format!("[controller]\n{section}\n\n[monte_carlo]"),
        )
    };
    let cases = [
        (
            "ctl_zero_period",
            with("sample_period_s = 0.0"),
            "controller.sample_period_s",
        ),
        // the sample budget: 1e6 samples over the run
        (
            "ctl_tiny_period",
            with("sample_period_s = 1e-6"),
            "controller.sample_period_s",
        ),
        (
            "ctl_nan_period",
            with("sample_period_s = nan"),
            "controller.sample_period_s",
        ),
        (
            "ctl_negative_delay",
            with("sample_period_s = 0.1\ndelay_s = -1.0"),
            "controller.delay_s",
        ),
        (
            "ctl_huge_delay",
            with("sample_period_s = 0.1\ndelay_s = 5000.0"),
            "controller.delay_s",
        ),
        (
            "ctl_coarse_encoder",
            with("sample_period_s = 0.1\nencoder_count_m = 1000.0"),
            "controller.encoder_count_m",
        ),
        (
            "ctl_negative_noise",
            with("sample_period_s = 0.1\nlength_noise_m = -0.1"),
            "controller.length_noise_m",
        ),
        (
            "ctl_zero_window",
            with("sample_period_s = 0.1\nrate_window_samples = 0"),
            "controller.rate_window_samples",
        ),
        (
            "ctl_max_below_floor",
            with("sample_period_s = 0.1\nbrake_floor_N = 2.0\nbrake_max_N = 1.0"),
            "controller.brake_max_N",
        ),
        (
            "ctl_zero_slew",
            with("sample_period_s = 0.1\nbrake_slew_N_per_s = 0.0"),
            "controller.brake_slew_N_per_s",
        ),
        (
            "ctl_negative_lag",
            with("sample_period_s = 0.1\nbrake_lag_s = -1.0"),
            "controller.brake_lag_s",
        ),
        ("ctl_no_unit", with("sample_period = 0.1"), "sample_period"),
    ];
    for (name, text, key) in cases {
        common::assert_rejected(name, &text, key);
    }
}

#[test]
fn val_controller_study_refuses_bad_periods_and_writes_nothing() {
    use tether_deploy::app::commands::controller::controller_study;
    let root = env!("CARGO_MANIFEST_DIR");
    let f = std::path::PathBuf::from(format!("{root}/paper-cases/chain_relay27_fig5b.toml"));
    let out = common::tmp("ctl_study_bad");
    for (periods, history, key) in [
        (vec![], 10.0, "--periods"),
        (vec![0.0], 10.0, "--periods"),
        (vec![f64::NAN], 10.0, "--periods"),
        (vec![1e3], 10.0, "--periods"),
        (vec![0.05], 0.0, "--history-s"),
        (vec![0.05], f64::NAN, "--history-s"),
    ] {
        let e = controller_study(&f, Some(out.clone()), &periods, history).unwrap_err();
        assert!(e.to_string().contains(key), "{e}");
        assert!(!out.exists(), "nothing written");
    }
    // the delay sweep's values
    use tether_deploy::app::commands::controller::{controller_study_with, DelaySweep};
    for (delays, period, key) in [
        (vec![0.0], 0.05, "--delays"),
        (vec![f64::NAN], 0.05, "--delays"),
        (vec![20.0], 0.05, "--delays"),
        (vec![0.01], 0.0, "--delay-period"),
    ] {
        let sweep = DelaySweep { delays, period };
        let e = controller_study_with(&f, Some(out.clone()), &[0.05], 10.0, &sweep).unwrap_err();
        assert!(e.to_string().contains(key), "{e}");
        assert!(!out.exists(), "nothing written");
    }
}

#[test]
fn val_controller_no_step_crosses_an_instant() {
    // Every sample instant t_k and every application instant t_k + tau (tau = 0.013 s, T_s = 0.05 s,
    // with a slew-limited actuator) is the end of an accepted step (to 1e-9 s): no step has one inside,
    // for Tsit45 and Verlet.
    let case = law24_case();
    let ctl = ControllerSpec {
        delay: 0.013,
        brake_slew: 20.0,
        ..ControllerSpec::sampled_only(0.05, case.spec.f_min)
    };
    for method in [ChainMethod::Explicit, ChainMethod::Verlet { fraction: 0.5 }] {
        let prog = case.deployment.program().unwrap();
        let mut spec = case.spec.clone();
        spec.t_end = prog.t_start() + 100.0;
        spec.method = method;
        let fb = Feedback::new(&prog, spec.gains.0, spec.gains.1, spec.sys.rho());
        let mut ends = Vec::new();
        let (_, log) = simulate_sampled(
            &spec,
            &fb,
            &ctl,
            &case.separation,
            case.deployment.l_end,
            |t| ends.push(t),
        )
        .unwrap();
        ends.sort_by(f64::total_cmp);
        let is_end = |t: f64| {
            let i = ends.partition_point(|e| *e < t - 1e-9);
            i < ends.len() && (ends[i] - t).abs() <= 1e-9
        };
        let mut checked = 0;
        for r in &log[1..] {
            assert!(is_end(r.t), "{}: sample at {} s", method.label(), r.t);
            if r.t + ctl.delay < spec.t_end {
                assert!(
                    is_end(r.t + ctl.delay),
                    "{}: application at {} s",
                    method.label(),
                    r.t + ctl.delay
                );
            }
            checked += 1;
        }
        assert_eq!(checked, 1999);
    }
}

#[test]
fn val_controller_capstan_brake_follows_the_capstan_equation() {
    // A capstan brake (mu = 0.3, F_in = 5 mN) with its wrap range set so that both ends act: the least
    // wrap gives a tenth of the way from the smallest to the largest command of the loop without limits,
    // the largest wrap half the largest command. Every command is F_in e^(mu theta) for a theta in the
    // range (the wrap angle recovered from the command lies in [theta_min, theta_max] and gives the
    // command back to 1e-13 relative, one log and one exp); both limits are reached (the force at the
    // limit angle, bit for bit); and the energy ledger closes as in the ledger test above (10 x the
    // continuous run's residual + 1e-4 J), since the brake's work is integrated whatever the force.
    use tether_deploy::control::sampled::Capstan;
    let case = law24_case();
    let residual = |run: &ChainRun| {
        let (a, b) = (&run.samples[0], run.samples.last().unwrap());
        b.energy + b.w_brake + b.w_rest - b.w_insert - a.energy
    };
    let (cont, _, _) = short_run(&case, 1500.0, ChainMethod::Explicit, None);
    let rc = residual(&cont);
    let free = ControllerSpec::sampled_only(0.02, case.spec.f_min);
    let (_, _, log) = short_run(&case, 1500.0, ChainMethod::Explicit, Some(&free));
    let f_top = log.iter().map(|r| r.command).fold(0.0, f64::max);
    let f_bot = log.iter().map(|r| r.command).fold(f64::INFINITY, f64::min);
    let (mu, f_in) = (0.3, 0.005);
    let low = f_bot + 0.1 * (f_top - f_bot);
    let cap = Capstan {
        mu,
        f_in,
        theta_min: (low / f_in).ln() / mu,
        theta_max: (0.5 * f_top / f_in).ln() / mu,
    };
    assert!(cap.theta_min > 0.0 && cap.theta_max > cap.theta_min);
    let ctl = ControllerSpec {
        capstan: Some(cap),
        ..free
    };
    let (run, _, log) = short_run(&case, 1500.0, ChainMethod::Explicit, Some(&ctl));
    for r in &log {
        let theta = (r.command / f_in).ln() / mu;
        assert!(
            theta >= cap.theta_min - 1e-12 && theta <= cap.theta_max + 1e-12,
            "theta {theta}"
        );
        assert!((cap.force(theta) / r.command - 1.0).abs() < 1e-13);
    }
    assert!(log.iter().any(|r| r.command == cap.force(cap.theta_max)));
    assert!(log.iter().any(|r| r.command == cap.force(cap.theta_min)));
    let rs = residual(&run);
    eprintln!(
        "capstan: residual {rs:e} J (continuous {rc:e} J), wrap [{}, {}] rad",
        cap.theta_min, cap.theta_max
    );
    assert!(rs.abs() < 10.0 * rc.abs() + 1e-4, "residual {rs} J");
}

#[test]
fn val_controller_capstan_keys_are_refused_by_name() {
    // A capstan key without its partner, mu out of range, a wrap range upside down: errors naming the key.
    let base = std::fs::read_to_string(common::case_path("chain_law24_fig5a.toml")).unwrap();
    for (extra, key) in [
        ("capstan_mu = 0.3", "controller.capstan_input_tension_N"),
        ("capstan_mu = 5.0\ncapstan_input_tension_N = 0.01", "controller.capstan_mu"),
        (
            "capstan_mu = 0.3\ncapstan_input_tension_N = 0.01\ncapstan_wrap_min_rad = 3.0\ncapstan_wrap_max_rad = 1.0",
            "controller.capstan_wrap_max_rad",
        ),
    ] {
        let text = format!("{base}\n[controller]\nsample_period_s = 0.05\n{extra}\n");
        let e = tether_deploy::scenario::Scenario::parse("capstan.toml", &text)
            .and_then(|s| s.chain().map(|_| ()))
            .unwrap_err()
            .to_string();
        assert!(e.contains(key), "{extra}: {e}");
    }
}

#[test]
fn val_controller_section_is_refused_in_a_nominal_scenario() {
    // Before: `[controller]` in a nominal scenario was parsed and silently ignored (only the chain reads
    // it). Now the file is refused with the section named and the way out.
    let base = std::fs::read_to_string(common::case_path("law24_fig2.toml")).unwrap();
    let text = format!("{base}\n[controller]\nsample_period_s = 0.05\n");
    let e = tether_deploy::scenario::Scenario::parse("nominal_ctl.toml", &text)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(e.contains("[controller]") && e.contains("nominal"), "{e}");
    // the file without the section still loads
    assert!(tether_deploy::scenario::Scenario::parse("nominal.toml", &base).is_ok());
}
