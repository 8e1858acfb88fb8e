//! The relay boundary-value problem of law (27): solutions reach V = 0 exactly at L_end, the families are
//! consistent, infeasible data give the nearest reachable end state, and the paper's parameters stand
//! beside ours.

mod common;
use common::separation_state;
use tether_deploy::control::laws::Relay27;
use tether_deploy::control::program::{NominalProgram, ProgramSpec, StopCondition};
use tether_deploy::design::relay::{RelayError, RelayProblem};
use tether_deploy::nominal::NominalModel;
use tether_deploy::params::{Earth, Orbit, SystemParams};

fn paper_problem() -> RelayProblem {
    RelayProblem::new(
        NominalModel::paper(),
        separation_state(2.5),
        0.02,
        30e3,
        20000.0,
        1e-10,
    )
    .unwrap()
}

/// Not the paper's: heavier tether, other orbit and end length.
fn other_problem() -> RelayProblem {
    let model = NominalModel::new(
        SystemParams::new(30.0, 12.0, 0.35e-3).unwrap(),
        Orbit::circular(Earth::default(), 650e3).unwrap(),
    );
    RelayProblem::new(model, separation_state(3.0), 0.015, 20e3, 20000.0, 1e-10).unwrap()
}

/// Re-run the relay program independently and return (L, V, t) where V returns to zero.
fn rerun(p: &RelayProblem, f_max: f64, t_n: f64) -> (f64, f64, f64) {
    let law = Relay27::new(p.f_min, f_max, t_n).unwrap();
    let spec = ProgramSpec {
        stop: StopCondition::RateZero,
        t0: p.t0,
        t_max: p.t_max,
        rtol: 1e-12,
    };
    let e = NominalProgram::build(&p.model, &law, &p.initial, &spec)
        .unwrap()
        .last();
    (e.l(), e.v(), e.t)
}

#[test]
fn val_relay_solutions_end_at_l_end_with_zero_rate() {
    // The root is found to 1e-6 m at rtol 1e-10; re-run at rtol 1e-12 the end length agrees to 0.05 m
    // (the end length moves ~26 m per second of t_n, so the integration error of the two runs dominates).
    for p in [paper_problem(), other_problem()] {
        let lo = p
            .min_feasible_f_max(p.f_min * 2.0, p.f_min * 200.0, 1e-6)
            .unwrap();
        for f_max in [lo * 1.2, lo * 2.0] {
            let s = p.solve_t_n(f_max).unwrap();
            assert!(
                (s.end.l_end - p.l_end).abs() < 1e-5,
                "L {} vs {}",
                s.end.l_end,
                p.l_end
            );
            let (l, v, t) = rerun(&p, f_max, s.end.t_n);
            assert!((l - p.l_end).abs() < 0.05, "re-run L {l}");
            assert!(v.abs() < 1e-9 && (t - s.end.t_end).abs() < 1e-3);
        }
        // given t_n: F_max; given the end time: both
        let f_mid = lo * 1.5;
        let s = p.solve_t_n(f_mid).unwrap();
        let back = p.solve_f_max(s.end.t_n).unwrap();
        assert!(
            (back.end.f_max - f_mid).abs() < 1e-6 * f_mid,
            "F_max {} vs {f_mid}",
            back.end.f_max
        );
        let target = s.end.t_end;
        let e = p.solve_end_time(target, (lo, p.f_min * 200.0)).unwrap();
        assert!((e.end.t_end - target).abs() < 1e-5 && (e.end.l_end - p.l_end).abs() < 1e-5);
        assert!((e.end.f_max - f_mid).abs() < 1e-4 * f_mid);
    }
}

#[test]
fn val_relay_family_is_monotone() {
    // Stronger braking starts later and ends earlier.
    let p = other_problem();
    let lo = p
        .min_feasible_f_max(p.f_min * 2.0, p.f_min * 100.0, 1e-6)
        .unwrap();
    let fam = p.family(&[lo * 1.01, lo * 1.2, lo * 1.5, lo * 3.0]);
    let sols: Vec<_> = fam.iter().map(|(_, s)| s.as_ref().unwrap().end).collect();
    for w in sols.windows(2) {
        assert!(w[1].t_n > w[0].t_n && w[1].t_end < w[0].t_end, "{:?}", w);
    }
    // below the smallest feasible F_max there is no solution, and the error says how near it gets
    match p.solve_t_n(lo * 0.98) {
        Err(RelayError::NoSolution { nearest, .. }) => {
            assert!(nearest.l_end < p.l_end && nearest.stopped)
        }
        other => panic!("expected no solution, got {other:?}"),
    }
}

#[test]
fn val_relay_infeasible_data_give_the_nearest_end_state() {
    let p = paper_problem();
    // t_n far too late: past L_end before braking
    match p.solve_f_max(6000.0) {
        Err(e @ RelayError::NoSolution { .. }) => {
            let msg = e.to_string();
            assert!(
                msg.contains("too late") && msg.contains("nearest reachable"),
                "{msg}"
            );
        }
        other => panic!("{other:?}"),
    }
    // the paper's t_n = 4730 s: no F_max reaches 30 km in our model; the nearest is ~29.6 km (ERRATA D2)
    match p.solve_f_max(4730.0) {
        Err(RelayError::NoSolution { nearest, .. }) => {
            assert!(nearest.l_end < 30e3 && nearest.l_end > 29e3, "{nearest:?}");
        }
        other => panic!("{other:?}"),
    }
    // bad input
    let e = RelayProblem::new(
        NominalModel::paper(),
        separation_state(2.5),
        -0.02,
        30e3,
        2e4,
        1e-10,
    )
    .unwrap_err();
    assert_eq!(e.field, "F_min");
    let e = RelayProblem::new(
        NominalModel::paper(),
        separation_state(2.5),
        0.02,
        f64::NAN,
        2e4,
        1e-10,
    )
    .unwrap_err();
    assert_eq!(e.field, "L_end");
    assert!(p.solve_t_n(f64::NAN).is_err());
}

#[test]
fn val_paper_relay_bvp_deployment_time_1p5_h() {
    // With the paper's F_max the solution's end time is 1.48 h: the paper's "1.5 h" (two figures, 0.05 h).
    let s = paper_problem().solve_t_n(0.434).unwrap();
    assert!(
        (s.end.t_end / 3600.0 - 1.5).abs() < 0.05,
        "end time {} h",
        s.end.t_end / 3600.0
    );
}
