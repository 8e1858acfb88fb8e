//! The studies of the distributed model: Richardson extrapolation, convergence in the segment length,
//! Monte Carlo reproducibility, and the paper's sensitivity claims (each test fails if the claim does not
//! hold in our model).

mod common;

use tether_deploy::app::studies::convergence::{convergence, richardson};
use tether_deploy::app::studies::monte_carlo::{monte_carlo, samples, MonteCarloSpec};
use tether_deploy::app::studies::{run_case, Measure, Variant};
use tether_deploy::chain::case::ChainCase;
use tether_deploy::scenario::schema::Distribution as Spread;

/// The law (24) chain case with ideal separation.
fn law24_ideal() -> ChainCase {
    let mut case = common::chain("chain_law24_fig5a.toml").case;
    case.separation = case.ideal_separation();
    case
}

fn relay() -> ChainCase {
    common::chain("chain_relay27_fig5b.toml").case
}

#[test]
fn val_convergence_richardson_recovers_a_known_rate() {
    // Q(h) = 2 + 3 h^1.5 exactly: the rate and the limit come back to round-off (1e-12 allows for the
    // cancellation in the differences of O(1) numbers)
    let q = |h: f64| 2.0 + 3.0 * h.powf(1.5);
    let e = richardson([q(0.25), q(0.5), q(1.0)], 2.0);
    assert!((e.rate.unwrap() - 1.5).abs() < 1e-12, "{e:?}");
    assert!((e.limit.unwrap() - 2.0).abs() < 1e-12, "{e:?}");
    // non-monotone differences: no rate claimed
    let e = richardson([1.0, 2.0, 1.5], 2.0);
    assert!(e.rate.is_none() && e.limit.is_none());
}

#[test]
fn val_convergence_law24_final_length_error_is_first_order() {
    // Law (24), ideal separation, segments 2, 1, 0.5, 0.25 km. The growing first section's mass sits in
    // body 1 until an insertion moves it out, an O(segment) error in the mechanism's mass balance, so the
    // final length error should converge at first order. Rate band [0.75, 1.5]: first order with room for
    // the pre-asymptotic higher-order terms, and excluding both "not converging" (p <~ 0.5) and a
    // different leading error (p ~ 2). Independent check of the extrapolated limit: the first-order
    // two-point estimate of the 1 km error from the 1 and 2 km values, |Q(1) - Q(2)| / (2 - 1), must
    // cover the distance of the 1 km value from the Richardson limit of the three finest.
    let base = law24_ideal();
    let c = convergence(&base, &[2000.0, 1000.0, 500.0, 250.0], &|| {}).unwrap();
    let fit = c
        .fits
        .iter()
        .find(|(n, _)| n == "final_length_error_m")
        .unwrap()
        .1;
    let p = fit.rate.expect("monotone convergence");
    assert!((0.75..=1.5).contains(&p), "rate {p}");
    let q = |i: usize| c.outcomes[i].measure(Measure::FinalLengthError);
    let limit = fit.limit.unwrap();
    let est_1km = (q(1) - q(0)).abs();
    assert!(
        (q(1) - limit).abs() <= est_1km,
        "1 km value {} vs limit {limit}: distance {} > estimate {est_1km}",
        q(1),
        (q(1) - limit).abs()
    );
}

#[test]
fn val_monte_carlo_same_seed_same_results_on_one_thread_or_many() {
    // 4 runs of the relay case with 10 km segments (cheap); bitwise equality of every reported number
    let mut base = relay();
    let (spec, sep) = Variant::Segment(10e3).apply(&base).unwrap();
    base.spec = spec;
    base.separation = sep;
    let mc = MonteCarloSpec {
        runs: 4,
        seed: 7,
        spread: Spread::Normal,
        v0_spread: 0.25,
        d_theta_spread_deg: 10.0,
        d_beta_spread_deg: 10.0,
    };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| monte_carlo(&base, &mc, &|| {}).unwrap())
    };
    let (a, b) = (run(1), run(2));
    // every run's sample and result (errors, swing, steps), bitwise
    assert_eq!(a, b);
    // another seed draws other samples
    let other = samples(&MonteCarloSpec { seed: 8, ..mc }, (2.5, 0.0, 0.0)).unwrap();
    let ours: Vec<_> = a.runs.iter().map(|r| r.sample).collect();
    assert_ne!(other, ours);
    // any subset of the runs draws the same samples as the whole study (run i: stream i)
    let part = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
        .install(|| {
            tether_deploy::app::studies::monte_carlo::monte_carlo_runs(&base, &mc, 2..4, &|| {})
                .unwrap()
        });
    assert_eq!(part.runs[..], a.runs[2..4]);
}

#[test]
fn val_monte_carlo_samples_follow_their_distributions() {
    // 40000 draws: the sample mean is within 4 standard errors (sigma / sqrt(N)) of the centre and the
    // sample standard deviation within 4 of its standard errors (sigma / sqrt(2N)); uniform draws stay
    // in their interval. A 4-sigma band fails by chance with probability 6e-5 per check.
    let n = 40_000;
    let spec = MonteCarloSpec {
        runs: n,
        seed: 1,
        spread: Spread::Normal,
        v0_spread: 0.25,
        d_theta_spread_deg: 10.0,
        d_beta_spread_deg: 5.0,
    };
    let s = samples(&spec, (2.5, -3.0, 1.0)).unwrap();
    let stats = |f: &dyn Fn(&(f64, f64, f64)) -> f64| {
        let m = s.iter().map(f).sum::<f64>() / n as f64;
        let v = s.iter().map(|x| (f(x) - m).powi(2)).sum::<f64>() / (n - 1) as f64;
        (m, v.sqrt())
    };
    for (f, c, sd) in [
        (
            &(|x: &(f64, f64, f64)| x.0) as &dyn Fn(&(f64, f64, f64)) -> f64,
            2.5,
            0.25,
        ),
        (&|x: &(f64, f64, f64)| x.1, -3.0, 10.0),
        (&|x: &(f64, f64, f64)| x.2, 1.0, 5.0),
    ] {
        let (m, d) = stats(f);
        assert!(
            (m - c).abs() < 4.0 * sd / (n as f64).sqrt(),
            "mean {m} vs {c}"
        );
        assert!(
            (d - sd).abs() < 4.0 * sd / (2.0 * n as f64).sqrt(),
            "sd {d} vs {sd}"
        );
    }
    let u = samples(
        &MonteCarloSpec {
            spread: Spread::Uniform,
            ..spec
        },
        (2.5, 0.0, 0.0),
    )
    .unwrap();
    assert!(u
        .iter()
        .all(|x| (x.0 - 2.5).abs() <= 0.25 && x.1.abs() <= 10.0 && x.2.abs() <= 5.0));
    // bad settings are errors naming the field
    let e = samples(&MonteCarloSpec { runs: 0, ..spec }, (2.5, 0.0, 0.0)).unwrap_err();
    assert!(e.to_string().contains("monte_carlo.runs"), "{e}");
}

/// The final errors and the maximum length error of the law (24) case (3 km segments, as the paper's
/// cases) for a variant about the ideal separation.
fn law24_errors(v: Variant) -> (f64, f64, f64) {
    let o = run_case(&law24_ideal(), &v, false).unwrap();
    (
        o.errors.final_length_error_m,
        o.errors.final_rate_error_m_per_s,
        o.errors.max_length_error_m,
    )
}

#[test]
fn val_paper_chain_mechanism_inertia_has_no_noticeable_effect() {
    // Paper: "The inertia of the control mechanism in a fairly wide range m_i in [0.2, 1] kg has almost no
    // effect on the magnitude of errors." Read as: the final errors stay within the paper's own bounds
    // (10 m, 0.1 m/s) and change by less than a tenth of them across the range.
    let (l2, v2, _) = law24_errors(Variant::MechanismInertia(0.2));
    let (l10, v10, _) = law24_errors(Variant::MechanismInertia(1.0));
    for (l, v) in [(l2, v2), (l10, v10)] {
        assert!(
            l.abs() < 10.0 && v.abs() < 0.1,
            "final errors {l} m, {v} m/s"
        );
    }
    assert!((l2 - l10).abs() < 1.0, "final dL {l2} vs {l10}");
    assert!((v2 - v10).abs() < 0.01, "final dV {v2} vs {v10}");
}

#[test]
fn val_paper_chain_separation_speed_does_not_add_to_errors_but_direction_does() {
    // Paper: "The change in the relative separation rate in a fairly wide range L'(0) = 2.5 +/- 0.5 m/s does
    // not add up to control errors. The highest effect on the accuracy of OTS reduction to a given state
    // is based on the errors associated with the direction of the relative separation rate." Read as: with
    // L'(0) = 2 or 3 m/s the final errors stay within the ideal case's bounds (10 m, 0.1 m/s); and the
    // -20 deg direction error moves the final state (end point offset from nominal, final swing) at least
    // ten times more than the speed and inertia extremes do. (The maximum length error during the
    // deployment is NOT ranked this way in our model: a 0.5 m/s speed error gives 42 m, -20 deg 59 m at
    // 3 km segments and 0.5 m converged; see validation/CHAIN.md.)
    let base = law24_ideal();
    let (mut off, mut sw) = (0.0f64, 0.0f64);
    for v in [
        Variant::SeparationSpeed(2.0),
        Variant::SeparationSpeed(3.0),
        Variant::MechanismInertia(0.2),
        Variant::MechanismInertia(1.0),
    ] {
        let o = run_case(&base, &v, false).unwrap();
        if matches!(v, Variant::SeparationSpeed(_)) {
            let (l, dv) = (
                o.errors.final_length_error_m,
                o.errors.final_rate_error_m_per_s,
            );
            assert!(
                l.abs() < 10.0 && dv.abs() < 0.1,
                "{v:?}: final {l} m, {dv} m/s"
            );
        }
        off = off.max(o.errors.end_body_offset_m);
        sw = sw.max(o.swing.in_plane_rad);
    }
    let o = run_case(&base, &Variant::InPlaneError(-20.0), false).unwrap();
    assert!(
        o.errors.end_body_offset_m > 10.0 * off,
        "-20 deg offset {} m vs others {off} m",
        o.errors.end_body_offset_m
    );
    assert!(
        o.swing.in_plane_rad > 10.0 * sw,
        "-20 deg swing {} vs others {sw} rad",
        o.swing.in_plane_rad
    );
}

#[test]
fn val_study_claims_agree_or_differ_as_their_entries_say() {
    // The study claims of paper-cases/claims/studies.toml on the sweeps of the report's plan (m_i and
    // L'(0), 9 values each, about the ideal direction; the in-plane error at the case's -20 deg only, the
    // one point the claim uses). The convergence claims need the 0.25 km runs and are pinned instead
    // (ERRATA D8, tests/val_errata.rs): here they are "not computed". A claim without a discrepancy entry
    // must agree, one with an entry must differ.
    use tether_deploy::app::studies::sweep::{linspace, sweep, SweepParam};
    use tether_deploy::scenario::claims::Claims;
    let claims = Claims::load(&common::case_path("claims/studies.toml")).unwrap();
    let cs = common::chain("chain_law24_fig5a.toml");
    let d_theta = cs.case.direction_errors().0.to_degrees();
    let base = law24_ideal();
    let mut sweeps = Vec::new();
    for (p, xs) in [
        (SweepParam::MechanismInertia, linspace(0.2, 1.0, 9)),
        (SweepParam::SeparationSpeed, linspace(2.0, 3.0, 9)),
        (SweepParam::InPlane, vec![d_theta]),
    ] {
        let os = sweep(&base, p, &xs, &|| {}).unwrap();
        sweeps.push((p, xs, os));
    }
    let md = tether_deploy::app::report::study_claims_section(&claims, None, &sweeps, d_theta);
    let mut checked = 0;
    for c in &claims.file.paper {
        let r = md
            .lines()
            .find(|l| l.starts_with(&format!("| `{}`", c.quantity.name())))
            .unwrap();
        if r.contains("not computed") {
            assert!(c.quantity.name().starts_with("coarse_segment"), "{r}");
            continue;
        }
        match &c.discrepancy {
            None => assert!(r.contains("| agrees |"), "{r}"),
            Some(d) => assert!(r.contains(&format!("**differs**: see ERRATA {d}")), "{r}"),
        }
        checked += 1;
    }
    assert_eq!(checked, 5);
}
