//! The gain design of the law (23) (issue 15): the LQR's Riccati solution against a closed form and a
//! second method, the damping constraint, the constrained search on an objective with a known answer,
//! and the Monte Carlo objective's determinism (`design::gains`, `app::studies::gains`,
//! `app::commands::gains`).

mod common;
use nalgebra::DMatrix;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use tether_deploy::design::gains::*;
use tether_deploy::design::loop_stability::{LoopPlant, RateMeasure};

/// The paper's mechanism on a 3 km first section, far end the reduced mass of 20 kg and 10 kg.
fn paper_plant(l_rest: f64) -> LoopPlant {
    LoopPlant {
        m_i: 0.3,
        k_s: 7070.0 / l_rest,
        far_mass: 20.0 * 10.0 / 30.0,
    }
}

fn encoder_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("validation/controller/chain_law24_fig5a_encoder.toml")
}

/// The constraint at 20 Hz, rate over two samples, no delay (the encoder scenario's controller).
fn constraint_20hz(zeta_min: f64) -> StabilityConstraint {
    StabilityConstraint {
        plants: [1500.0, 2250.0, 3000.0].map(paper_plant).to_vec(),
        period: 0.05,
        delay: 0.0,
        rate: RateMeasure::Difference(2),
        zeta_min,
    }
}

#[test]
fn val_gains_riccati_scalar_closed_form_and_fixed_point() {
    // Scalar DARE p = a^2 p - a^2 b^2 p^2 / (r + b^2 p) + q has the positive root of
    // b^2 p^2 + (r - q b^2 - a^2 r) p - q r = 0; the doubling algorithm agrees to 1e-12 relative (it
    // converges quadratically to the fixed point; the remaining error is round-off).
    for (a, b, q, r) in [
        (1.0f64, 0.5f64, 2.0f64, 1.0f64),
        (0.9, -0.05, 1e-2, 1.0),
        (1.2, 1.0, 1.0, 10.0),
    ] {
        let c = r - q * b * b - a * a * r;
        let want = (-c + (c * c + 4.0 * b * b * q * r).sqrt()) / (2.0 * b * b);
        let m = |v: f64| DMatrix::from_element(1, 1, v);
        let (p, _) = dare(&m(a), &m(b), &m(q), &m(r)).unwrap();
        assert!(
            (p[(0, 0)] / want - 1.0).abs() < 1e-12,
            "a {a}: {} vs {want}",
            p[(0, 0)]
        );
    }
}

#[test]
fn val_gains_lqr_on_the_sampled_loop() {
    // The LQR on the paper's plant (first section 3 km, far mass 6.67 kg) at T_s = 0.05 s with Bryson's
    // weights 10 m, 0.1 m/s, 1 N: (1) the Riccati residual is at round-off (< 1e-12 relative: P's
    // entries span ~1e4, so 1e-12 is ~1e4 eps); (2) the doubling solution equals 20000 steps of the plain
    // Riccati recursion from P = Q (an independent method, linear convergence at the slowest closed-loop
    // pole's rate; 1e-8 relative); (3) the sampled state feedback is stable; (4) the measured gains are
    // pinned: K = (-1.2052, 4.6677, 1.2521, 0.052466) in the law's sign (u = K x: the force grows with
    // the stretch dd - dl of the first section, 1.2 N/m, and with the release rate), law gains
    // (K1 + K3, K2 + K4) = (0.0469, 4.720) N/m, N s/m, to 1e-3 relative (printed to 4-5 digits by
    // design-gains).
    let w = LqrWeights {
        length: 10.0,
        rate: 0.1,
        force: 1.0,
    };
    let l = lqr(&paper_plant(3000.0), 0.05, &w).unwrap();
    assert!(l.residual < 1e-12, "residual {}", l.residual);
    assert!(
        l.closed_loop_radius < 1.0,
        "radius {}",
        l.closed_loop_radius
    );
    // the plain recursion on the same discretisation
    let (a, b) = paper_plant(3000.0).matrices();
    let n = a.nrows();
    let mut big = DMatrix::zeros(n + 1, n + 1);
    big.view_mut((0, 0), (n, n)).copy_from(&(&a * 0.05));
    big.view_mut((0, n), (n, 1)).copy_from(&(&b * 0.05));
    let e = big.exp();
    let phi = e.view((0, 0), (n, n)).into_owned();
    let gam = e.view((0, n), (n, 1)).into_owned();
    let mut q = DMatrix::zeros(n, n);
    q[(0, 0)] = 1e-2;
    q[(1, 1)] = 1e2;
    let r = DMatrix::from_element(1, 1, 1.0);
    let mut p = q.clone();
    for _ in 0..20000 {
        let s = &r + gam.transpose() * &p * &gam;
        let si = s.try_inverse().unwrap();
        p = phi.transpose() * &p * &phi
            - phi.transpose() * &p * &gam * si * gam.transpose() * &p * &phi
            + &q;
    }
    let rel = (&p - &l.p).norm() / l.p.norm();
    assert!(rel < 1e-8, "doubling vs recursion: {rel}");
    let want = [-1.2052, 4.6677, 1.2521, 0.052466];
    for (k, w) in l.k.iter().zip(want) {
        assert!((k / w - 1.0).abs() < 1e-3, "K {:?}", l.k);
    }
    assert!((l.gains.0 / 0.0469 - 1.0).abs() < 2e-3, "{:?}", l.gains);
    assert!((l.gains.1 / 4.7201 - 1.0).abs() < 1e-3, "{:?}", l.gains);
}

#[test]
fn val_gains_paper_gains_are_unstable_at_20_hz_with_a_two_sample_rate() {
    // The encoder scenario's controller (20 Hz, rate over 2 samples): validation/CONTROL.md section 3
    // gives T_c = 0.04964 s < 0.05 s for the paper's gains, so the linearised loop is unstable there:
    // spectral radius above 1 and a negative least damping ratio. The slow mode alone keeps any
    // stable radius near 1: with the LQR's gains, stable, the radius is still 0.9995 (why the
    // constraint is a damping ratio, not 1 - radius).
    let c = constraint_20hz(0.2);
    let rho = c.radius(0.243, 7.824);
    assert!(rho > 1.0 && rho < 1.02, "radius {rho}");
    assert!(c.damping(0.243, 7.824) < 0.0);
    assert!(c.violation(0.243, 7.824) > 0.2);
    let rho_slow = c.radius(0.0469, 4.7201);
    assert!(rho_slow < 1.0 && rho_slow > 0.999, "radius {rho_slow}");
}

#[test]
fn val_gains_search_meets_the_constraint_on_a_known_objective() {
    // A smooth objective whose unconstrained minimum (p_l, p_V) = (0.3, 20) is unstable at 20 Hz with a
    // two-sample rate: the search must (1) never call the objective at an infeasible point, (2) return a
    // point that satisfies the constraint exactly (it is an evaluated feasible point), (3) be no worse
    // than its feasible start, (4) end on the constraint (the optimum of a convex objective over this
    // set is on its boundary): least damping within 0.02 of zeta_min (Nelder-Mead's simplex shrinks
    // against the barrier; measured 0.20000001 at (0.298, 4.436)), and (5) be deterministic.
    let c = constraint_20hz(0.2);
    let calls = AtomicUsize::new(0);
    let bad = AtomicUsize::new(0);
    let j = |pl: f64, pv: f64| {
        calls.fetch_add(1, Ordering::Relaxed);
        if c.damping(pl, pv) < 0.2 {
            bad.fetch_add(1, Ordering::Relaxed);
        }
        1.0 + (pl / 0.3).ln().powi(2) + (pv / 20.0).ln().powi(2)
    };
    let settings = SearchSettings {
        max_iters: 200,
        ..SearchSettings::default()
    };
    let start = (0.05, 1.0);
    assert!(c.damping(start.0, start.1) >= 0.2);
    let d = design_gains(&j, &c, start, &settings).unwrap();
    assert_eq!(bad.load(Ordering::Relaxed), 0);
    assert!(calls.load(Ordering::Relaxed) > 10);
    let best = d.best;
    eprintln!(
        "best {best:?} after {} calls; start {:?}",
        calls.load(Ordering::Relaxed),
        d.start
    );
    assert!(best.damping >= 0.2);
    assert!(best.objective.unwrap() <= d.start.objective.unwrap());
    assert!(best.damping - 0.2 < 0.02, "damping {}", best.damping);
    assert!(best.p_v > 1.0, "moved toward the minimum: {best:?}");
    let again = design_gains(&j, &c, start, &settings).unwrap();
    assert_eq!(d, again);
    // the unconstrained minimum is infeasible indeed
    assert!(c.damping(0.3, 20.0) < 0.2);
}

#[test]
fn val_gains_monte_carlo_objective_is_the_same_on_1_and_2_threads() {
    // Common random numbers: the objective's runs use the scenario's seed and indices 0..n whatever the
    // gains, so J is a function of the gains alone, the same on pools of 1 and 2 threads (bit for bit),
    // and two gain sets see the same separation samples.
    use tether_deploy::app::studies::gains::evaluate;
    let sc = tether_deploy::scenario::Scenario::load(&encoder_path()).unwrap();
    let cs = sc.chain().unwrap();
    let mut case = cs.case.clone();
    case.spec.method = tether_deploy::chain::simulate::ChainMethod::Rosenbrock {
        method: tether_deploy::chain::rosenbrock::RosenbrockMethod::Rodas3,
        rtol: Some(tether_deploy::chain::simulate::ChainMethod::RODAS3_RTOL),
    };
    let mut mc = cs.monte_carlo.unwrap();
    mc.runs = 4;
    let on = |threads: usize, g: (f64, f64)| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| evaluate(&case, &mc, g, false, &|| {}).unwrap())
    };
    let one = on(1, (0.243, 7.824));
    let two = on(2, (0.243, 7.824));
    assert!(one.failures.is_empty(), "{:?}", one.failures);
    assert_eq!(one, two);
    let other = on(2, (0.1, 3.0));
    assert_ne!(one.max_length_error, other.max_length_error);
}

#[test]
fn val_gains_design_is_no_worse_than_its_start_and_validates_on_a_fresh_sample() {
    // A test-sized design (8 in-sample runs, 8 fresh, no sampled runs, 6 iterations): the best point
    // satisfies the constraint, its in-sample objective is at most the start's, and the fresh sample is
    // another sample (other separation errors: other results at the same gains).
    use tether_deploy::app::commands::gains::{gain_design, objective_of, GainOptions};
    let o = GainOptions {
        runs: 8,
        validation_runs: 8,
        sampled_runs: 0,
        search: SearchSettings {
            max_iters: 6,
            ..SearchSettings::default()
        },
        ..GainOptions::default()
    };
    let r = gain_design(&encoder_path(), &o).unwrap();
    let best = r.design.best;
    assert!(best.damping >= o.zeta_min);
    if let Some(j0) = r.design.start.objective {
        assert!(best.objective.unwrap() <= j0);
    }
    assert!(r.lqr.residual < 1e-12);
    assert_ne!(
        r.in_sample[0].max_length_error, r.fresh[0].max_length_error,
        "a fresh sample"
    );
    // the start's objective, where simulated, is that of the in-sample statistics
    let jp = objective_of(&r.in_sample[0], o.percentile, o.median_weight);
    assert!(jp.is_finite());
}

#[test]
fn val_gains_command_refuses_bad_input_and_writes_nothing() {
    // No [controller] (the paper case), the scenario's own seed as the fresh one, a percentile of 100:
    // each an error naming the section or flag; the output folder is not created.
    use tether_deploy::app::commands::gains::{design_gains_command, GainOptions};
    let out = common::tmp("gains_bad");
    let _ = std::fs::remove_dir_all(&out);
    let e = design_gains_command(
        &common::case_path("chain_law24_fig5a.toml"),
        Some(out.clone()),
        &GainOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("[controller]"), "{e}");
    let e = design_gains_command(
        &encoder_path(),
        Some(out.clone()),
        &GainOptions {
            validation_seed: 20261214,
            ..GainOptions::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("--validation-seed"), "{e}");
    let e = design_gains_command(
        &encoder_path(),
        Some(out.clone()),
        &GainOptions {
            percentile: 100.0,
            ..GainOptions::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("--percentile"), "{e}");
    assert!(!out.exists());
}

#[test]
#[ignore = "slow: the reproduce-sized controller study and gain design (about 6 minutes on 2 cores)"]
fn slow_reproduce_controller_section() {
    // The section `reproduce` writes for issue 15, into a temporary folder: the claims rows are there
    // with computed verdicts, and the figures are staged.
    use tether_deploy::app::io::FileSet;
    let figs = common::tmp("gains_reproduce");
    let _ = std::fs::remove_dir_all(&figs);
    let mut files = FileSet::new();
    let cases = Path::new(env!("CARGO_MANIFEST_DIR")).join("paper-cases");
    let s = tether_deploy::app::commands::controller::reproduce_section(&mut files, &cases, &figs)
        .unwrap();
    println!("{s}");
    for q in [
        "sampled_onset_period_outside_prediction",
        "sampled_critical_delay_outside_prediction_s",
        "designed_over_paper_gains_p95",
    ] {
        assert!(s.contains(q), "{q} in the section");
    }
    files.publish().unwrap();
    assert!(figs
        .join("controller/chain_law24_fig5a_encoder_gain_distributions.png")
        .exists());
}
