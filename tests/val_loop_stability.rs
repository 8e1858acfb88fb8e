//! The sampled length loop's linearisation (`design::loop_stability`) against closed forms, the
//! continuous loop, and the nonlinear chain simulation.

mod common;
use tether_deploy::chain::controller::simulate_sampled;
use tether_deploy::control::feedback::Feedback;
use tether_deploy::control::sampled::ControllerSpec;
use tether_deploy::design::loop_stability::*;

/// The paper's mechanism and gains: m_i = 0.3 kg, p_l = 0.243 N/m, p_V = 7.824 N s/m.
const M_I: f64 = 0.3;
const P_L: f64 = 0.243;
const P_V: f64 = 7.824;

fn law(period: f64, delay: f64, rate: RateMeasure) -> SampledLaw {
    SampledLaw {
        p_l: P_L,
        p_v: P_V,
        period,
        delay,
        rate,
    }
}

#[test]
fn val_loop_delay_closed_forms() {
    // The rate loop alone (no spring, p_l = 0, exact rate): V_(k+1) = V_k - a [(1 - theta) V_k +
    // theta V_(k-1)], a = p_V T_s / m_i, for a delay tau = theta T_s (0 <= theta < 1), and
    // V_(k+1) = V_k - a V_(k-1) for tau = T_s. Jury's test on z^2 - (1 - a (1 - theta)) z + a theta gives the
    // stable range a < 2 (theta = 0), a < 4 (theta = 1/4: both a theta < 1 and a < 2 / (1 - 2 theta)),
    // a < 2 (theta = 1/2), a < 1 (tau = T_s): the critical T_s = a_c m_i / p_V. Onsets found by bisection of
    // the spectral radius agree to 1e-6 relative (the double root at theta = 1/4 makes the radius
    // sensitive to round-off, ~sqrt(eps)).
    let plant = LoopPlant {
        m_i: M_I,
        k_s: 0.0,
        far_mass: f64::INFINITY,
    };
    for (theta, a_c) in [(0.0, 2.0), (0.25, 4.0), (0.5, 2.0), (1.0, 1.0)] {
        // the length is a free integrator here (pole exactly 1); look at the rate loop's poles only
        let rho_rate = |ts: f64| {
            let p = discrete_poles(
                &plant,
                &SampledLaw {
                    p_l: 0.0,
                    ..law(ts, theta * ts, RateMeasure::Exact)
                },
            );
            p.iter()
                .filter(|z| (z.re - 1.0).abs() > 1e-9 || z.im.abs() > 1e-9)
                .map(|z| z.norm())
                .fold(0.0, f64::max)
        };
        let tc = onset(rho_rate, 1e-4, 0.5, 500).expect("an onset");
        let want = a_c * M_I / P_V;
        assert!(
            (tc / want - 1.0).abs() < 1e-6,
            "theta {theta}: T_c {tc} vs {want}"
        );
    }
}

#[test]
fn val_loop_poles_tend_to_exp_s_t() {
    // Exact rate, no delay: the sampled loop's poles z tend to e^(s T_s), s the continuous poles of the
    // first section's loop (l_rest = 2 km, far mass the reduced mass of the two spacecraft); ln(z) / T_s -> s
    // with an error O(T_s) (the hold is the first-order part of e^(A T)): the error halves when T_s halves,
    // ratio 2 within 5 %, and is below 1 % of |s| at T_s = 1e-4 s.
    let plant = LoopPlant {
        m_i: M_I,
        k_s: 7070.0 / 2000.0,
        far_mass: 20.0 * 10.0 / 30.0,
    };
    let s = plant.continuous_poles(P_L, P_V);
    let err = |ts: f64| {
        let z = discrete_poles(&plant, &law(ts, 0.0, RateMeasure::Exact));
        s.iter()
            .map(|si| {
                z.iter()
                    .filter(|zi| zi.norm() > 1e-12)
                    .map(|zi| (zi.ln() / ts - si).norm() / si.norm())
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max)
    };
    let (e1, e2, e3) = (err(4e-4), err(2e-4), err(1e-4));
    eprintln!("relative pole errors {e1:e} {e2:e} {e3:e}");
    assert!((e1 / e2 / 2.0 - 1.0).abs() < 0.05, "{e1} {e2}");
    assert!((e2 / e3 / 2.0 - 1.0).abs() < 0.05, "{e2} {e3}");
    assert!(e3 < 0.01);
}

#[test]
fn val_loop_boundary_predicted_vs_simulated() {
    // The chain (two points, before the first insertion) from l = 2 km with the paper's gains and
    // m_i, ideal separation, 300 s, sampled with no delay, exact measurements and the rate over one
    // sample. Predicted: the onset T_c of the linearised loop at the window's first and last lengths
    // (k_s = c / l, far mass the reduced mass of the spacecraft, 6.67 kg); it moves by 0.8 % over the
    // window. Simulated: a period is unstable if the high-passed rate error (sample-to-sample change of
    // V_l - V) in the last 50 s is above 1 % of that in the first 50 s (stable runs decay to 1e-6 of it,
    // unstable ones keep a saturated limit cycle); bisection to 1e-5 s. The simulated onset must lie in
    // the predicted range widened by 0.5 % (the finite window: a decay of 1 % over 50 s is a radius
    // 1 - 1e-3 per sample, a shift of the onset by about 0.2 %).
    let mut case = common::chain("chain_law24_fig5a.toml").case;
    case.separation = case.ideal_separation();
    case.separation.l0 = 2000.0;
    case.deployment.initial.l = 2000.0;
    case.deployment.spec.t0 = 2000.0 / case.deployment.initial.l_dot;
    let prog = case.deployment.program().unwrap();
    let mut spec = case.spec.clone();
    spec.t_end = prog.t_start() + 300.0;
    let fb = Feedback::new(&prog, spec.gains.0, spec.gains.1, spec.sys.rho());
    let t0 = prog.t_start();
    let sim = |ts: f64| {
        let ctl = ControllerSpec::sampled_only(ts, spec.f_min);
        let (run, log) = simulate_sampled(
            &spec,
            &fb,
            &ctl,
            &case.separation,
            case.deployment.l_end,
            |_| {},
        )
        .unwrap();
        let e: Vec<(f64, f64)> = log
            .iter()
            .map(|r| (r.t - t0, r.v_true - prog.at(r.t).v()))
            .collect();
        let hp: Vec<(f64, f64)> = e.windows(2).map(|w| (w[1].0, w[1].1 - w[0].1)).collect();
        let block = |a: f64, b: f64| {
            hp.iter()
                .filter(|x| x.0 >= a && x.0 < b)
                .map(|x| x.1.abs())
                .fold(0.0, f64::max)
        };
        (block(250.0, 300.0) / block(0.0, 50.0), run, hp)
    };
    let (_, run, _) = sim(0.07);
    let l_last = run.samples.last().unwrap().l;
    assert_eq!(
        run.samples.last().unwrap().n,
        2,
        "no insertion in the window"
    );
    let far = spec.sys.m1_0() * spec.sys.m2() / (spec.sys.m1_0() + spec.sys.m2());
    let predicted = |l: f64| {
        let plant = LoopPlant {
            m_i: spec.params.m_i,
            k_s: spec.params.stiffness / l,
            far_mass: far,
        };
        critical_period(
            &plant,
            &law(0.01, 0.0, RateMeasure::Difference(1)),
            1e-3,
            0.3,
        )
        .unwrap()
    };
    let (p0, p1) = (predicted(2000.0), predicted(l_last));
    let (mut lo, mut hi) = (0.06, 0.09);
    assert!(sim(lo).0 < 0.01 && sim(hi).0 >= 0.01);
    while hi - lo > 1e-5 {
        let m = 0.5 * (lo + hi);
        if sim(m).0 >= 0.01 {
            hi = m;
        } else {
            lo = m;
        }
    }
    let onset = 0.5 * (lo + hi);
    eprintln!("predicted T_c {p0:.6} s (l = 2000 m) .. {p1:.6} s (l = {l_last:.0} m); simulated onset {onset:.6} s");
    assert!(
        onset > p0.min(p1) * 0.995 && onset < p0.max(p1) * 1.005,
        "simulated {onset} vs predicted {p0} .. {p1}"
    );
    // the unstable mode is the predicted one: at T_c the critical poles are z = +-i (a period of 4
    // samples), so the high-passed error of an unstable run changes sign every 2 samples: its
    // autocorrelation at lag 2 is near -1 (below -0.9) in the last 50 s
    let z = discrete_poles(
        &LoopPlant {
            m_i: spec.params.m_i,
            k_s: spec.params.stiffness / l_last,
            far_mass: far,
        },
        &law(p1, 0.0, RateMeasure::Difference(1)),
    );
    let crit = z
        .iter()
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))
        .unwrap();
    assert!(
        crit.re.abs() < 0.01 && (crit.im.abs() - 1.0).abs() < 0.01,
        "critical pole {crit}"
    );
    let (_, _, hp) = sim(p1.max(p0) * 1.01);
    let x: Vec<f64> = hp.iter().filter(|p| p.0 >= 250.0).map(|p| p.1).collect();
    let c2 = x.windows(3).map(|w| w[0] * w[2]).sum::<f64>() / x.iter().map(|v| v * v).sum::<f64>();
    assert!(c2 < -0.9, "lag-2 autocorrelation {c2}");
}

#[test]
fn val_loop_boundary_in_delay_and_gains() {
    // The boundary of the paper's loop (first section at 2 km, far mass 6.67 kg, rate over one sample) in
    // the delay and in the gains, and a consistency check of the two searches: the critical p_V at
    // T_s = T_c(p_V = 7.824) is 7.824 again (1e-6 relative, the bisections' tolerance 1e-10 times the
    // slope of the radius). Printed for validation/CONTROL.md.
    let plant = LoopPlant {
        m_i: M_I,
        k_s: 7070.0 / 2000.0,
        far_mass: 20.0 * 10.0 / 30.0,
    };
    let rate = RateMeasure::Difference(1);
    let tc = critical_period(&plant, &law(0.01, 0.0, rate), 1e-4, 0.5).unwrap();
    let pv = onset(
        |p| {
            spectral_radius(
                &plant,
                &SampledLaw {
                    p_v: p,
                    ..law(tc, 0.0, rate)
                },
            )
        },
        0.1,
        20.0,
        400,
    )
    .unwrap();
    assert!((pv / P_V - 1.0).abs() < 1e-6, "p_V {pv}");
    for tau in [0.0, 0.005, 0.01, 0.02, 0.05, 0.1] {
        let t = critical_period(&plant, &law(0.01, tau, rate), 1e-4, 0.5);
        eprintln!("tau = {tau} s: T_c = {t:?} s");
    }
    for ts in [0.01, 0.02, 0.05, 0.1, 0.5] {
        let p = onset(
            |p| {
                spectral_radius(
                    &plant,
                    &SampledLaw {
                        p_v: p,
                        ..law(ts, 0.0, rate)
                    },
                )
            },
            0.01,
            100.0,
            2000,
        );
        // the most stable p_V on a grid (None above: unstable already at the scan's low end)
        let best = (1..=400)
            .map(|i| {
                let p = 0.05 * i as f64;
                let r = spectral_radius(
                    &plant,
                    &SampledLaw {
                        p_v: p,
                        ..law(ts, 0.0, rate)
                    },
                );
                (r, p)
            })
            .fold((f64::INFINITY, 0.0), |a, b| if b.0 < a.0 { b } else { a });
        let r_at = |p: f64| {
            spectral_radius(
                &plant,
                &SampledLaw {
                    p_v: p,
                    ..law(ts, 0.0, rate)
                },
            )
        };
        let (upper, lower) = if best.0 < 1.0 {
            (
                onset(r_at, best.1, 100.0, 2000),
                onset(|x| r_at(best.1 - x), 0.0, best.1, 400).map(|x| best.1 - x),
            )
        } else {
            (None, None)
        };
        eprintln!(
            "T_s = {ts} s: first onset above 0.01 {p:?}; least radius {:.6} at p_V = {}; stable p_V in ({lower:?}, {upper:?}) N s/m (p_l = {P_L})",
            best.0, best.1
        );
    }
    for n in [1, 2, 4, 8] {
        let t = critical_period(
            &plant,
            &law(0.01, 0.0, RateMeasure::Difference(n)),
            1e-4,
            0.5,
        );
        eprintln!("rate window {n}: T_c = {t:?} s");
    }
    let t = critical_period(&plant, &law(0.01, 0.0, RateMeasure::Exact), 1e-4, 0.5);
    eprintln!(
        "exact rate: T_c = {t:?} s; 2 m_i / p_V = {} s",
        2.0 * M_I / P_V
    );
}

#[test]
fn val_loop_critical_delay_tends_to_the_continuous_one() {
    // The rate loop alone with a continuous delay, m_i V' = -p_V V(t - tau), is stable for
    // tau < pi m_i / (2 p_V) = 0.06023 s (the crossing at omega = p_V / m_i with phase pi/2). Sampled at
    // T_s = 1 ms with exact rate, the hold adds a delay of T_s / 2 to first order: tau_c + T_s / 2 must
    // equal it within 0.2 % (the remainder is O(T_s^2) relative to O(T_s) = 0.8 %).
    let plant = LoopPlant {
        m_i: M_I,
        k_s: 0.0,
        far_mass: f64::INFINITY,
    };
    let ts = 1e-3;
    let rho_rate = |tau: f64| {
        discrete_poles(
            &plant,
            &SampledLaw {
                p_l: 0.0,
                ..law(ts, tau, RateMeasure::Exact)
            },
        )
        .iter()
        .filter(|z| (z.re - 1.0).abs() > 1e-9 || z.im.abs() > 1e-9)
        .map(|z| z.norm())
        .fold(0.0, f64::max)
    };
    let tau_c = onset(rho_rate, 0.0, 0.1, 100).unwrap();
    let want = std::f64::consts::PI * M_I / (2.0 * P_V);
    eprintln!("tau_c = {tau_c} s at T_s = {ts} s; continuous {want} s");
    assert!(
        ((tau_c + ts / 2.0) / want - 1.0).abs() < 2e-3,
        "{tau_c} vs {want}"
    );
}

#[test]
fn val_loop_delay_boundary_predicted_vs_simulated() {
    // The boundary in the delay at T_s = 0.05 s, by the same procedure as the period's above (the
    // library's `boundary_check`: two points from l = 2 km, 300 s, bisection of the nonlinear chain on
    // the decay of the high-passed rate error): the simulated critical delay must lie within 2.5e-4 s
    // (0.5 % of T_s, the finite window's resolution carried to the delay) of the predicted range. And the
    // period's boundary through the same library function agrees with the test above (0.5 %).
    use tether_deploy::app::studies::controller::{delay_boundary, period_boundary};
    let case = common::chain("chain_law24_fig5a.toml").case;
    let d = delay_boundary(&case, 0.05, (0.005, 0.03)).unwrap();
    eprintln!(
        "delay: predicted {:?}, simulated {}",
        d.predicted, d.simulated
    );
    assert!(d.outside() <= 2.5e-4, "{d:?}");
    let p = period_boundary(&case).unwrap();
    eprintln!(
        "period: predicted {:?}, simulated {}",
        p.predicted, p.simulated
    );
    assert!(
        p.outside() <= 0.005 * p.predicted.0.min(p.predicted.1),
        "{p:?}"
    );
}
