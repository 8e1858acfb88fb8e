//! The constrained choice of (a, b) of law (24) (`design::tuning`): the tuned program satisfies (25)-(26)
//! at every knot, the optimiser agrees with a brute-force grid, infeasible limits and bad inputs give
//! errors that name the constraint or the field, the `tune` command writes its outputs, and the marching
//! squares of `plots::contour_lines` are checked on fields with known iso-lines.

use std::path::PathBuf;
use tether_deploy::app::commands::tune::{run_tune_command, TuneOptions};
use tether_deploy::app::plot::{contour_lines, join_polylines};
use tether_deploy::control::laws::Law24;
use tether_deploy::control::program::{NominalProgram, ProgramEnd};
use tether_deploy::design::tuning::*;
use tether_deploy::nominal::NominalModel;
use tether_deploy::params::{Earth, Orbit, SystemParams};

/// The paper's case (m1 = 20 kg, m2 = 10 kg, rho = 0.2 kg/km, H = 1000 km, L_end = 30 km, V0 = 2.5 m/s,
/// F_min = 0.02 N) with limits of which V_max binds (the unlimited optimum has a peak rate above 5 m/s).
fn paper_problem() -> TuningProblem {
    let mut p = TuningProblem::new(NominalModel::paper(), 30e3, 2.5, 0.02);
    p.v_min = Some(0.02);
    p.v_max = Some(5.0);
    p.f_max = Some(0.6);
    p
}

/// Not the paper's system: heavier base, lighter tether, lower orbit, shorter tether.
fn other_problem() -> TuningProblem {
    let model = NominalModel::new(
        SystemParams::new(45.0, 6.0, 0.1e-3).unwrap(),
        Orbit::circular(Earth::default(), 700e3).unwrap(),
    );
    let mut p = TuningProblem::new(model, 12e3, 2.0, 0.01);
    p.v_min = Some(0.05);
    p.v_max = Some(3.0);
    p.f_max = Some(0.3);
    p
}

fn tmp(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Rebuild the program of an evaluation independently of the tuning module and check (25)-(26) and the
/// no-retraction condition at every knot, and the stop condition at the end.
fn check_program_at_every_knot(p: &TuningProblem, e: &Evaluation) {
    let law = Law24::new(
        e.a,
        e.b,
        p.l_end,
        p.model.orbit.omega(),
        p.model.sys,
        Some(p.f_min),
        None,
    )
    .unwrap();
    let s0 = p.initial_state(e.v0);
    let prog = NominalProgram::build(&p.model, &law, &s0, &p.spec(e.v0)).unwrap();
    assert_eq!(prog.end, ProgramEnd::Stopped);
    assert!((prog.t_end() - e.criterion).abs() < 1e-6 * e.criterion);
    let last = prog.last();
    assert!((last.l() - p.l_end).abs() <= p.delta_l * (1.0 + 1e-6));
    assert!(last.v().abs() <= p.delta_v * (1.0 + 1e-6));
    let mut reached = false;
    let knots = prog.knots();
    assert!(knots.len() > 50);
    for k in &knots {
        reached |= k.l() >= p.v_min_until_fraction * p.l_end;
        if !reached {
            assert!(
                k.v() >= p.v_min.unwrap(),
                "V_min violated at t = {}: V = {}",
                k.t,
                k.v()
            );
        } else {
            assert!(k.v() >= 0.0, "retraction at t = {}: V = {}", k.t, k.v());
        }
        assert!(
            k.v() <= p.v_max.unwrap(),
            "V_max violated at t = {}: V = {}",
            k.t,
            k.v()
        );
        // (26): the lower limit by the clamp (to rounding at the switch instants), the upper as a constraint
        assert!(
            k.f_n >= p.f_min * (1.0 - 1e-9),
            "F_min at t = {}: {}",
            k.t,
            k.f_n
        );
        assert!(
            k.f_n <= p.f_max.unwrap(),
            "F_max violated at t = {}: {}",
            k.t,
            k.f_n
        );
    }
}

#[test]
fn val_tuning_tuned_program_satisfies_25_26_at_every_knot() {
    for p in [paper_problem(), other_problem()] {
        let r = tune(&p).unwrap();
        let opt = &r.optimum;
        assert!(opt.feasible());
        check_program_at_every_knot(&p, opt);
        // a constrained optimum: the peak rate sits on V_max (within 1 %)
        let vmax = opt.margin(Constraint::VMax).unwrap();
        assert!(
            vmax.margin >= 0.0 && vmax.margin < 0.01 * vmax.limit,
            "V_max margin {} at {:?}",
            vmax.margin,
            (opt.a, opt.b)
        );
        // the reported peak is not below the largest knot value (refined on the dense output)
        assert!(vmax.value <= vmax.limit);
    }
}

#[test]
fn val_tuning_optimiser_agrees_with_brute_force_grid() {
    // The optimiser (coarse 10 x 10 grid, 6 Nelder-Mead starts, polish) runs independently of the 25 x 25
    // grid. Tolerance on the criterion: 1 s. Within one basin the optimiser's answer is a local minimum
    // of the exact penalty and lies below every grid node of that basin; the criterion is resolved to far
    // better than 1 s (event location at rtol 1e-8). So any grid node better by more than 1 s would mean a
    // basin the optimiser missed. Location: the grid's best feasible node must lie within one cell of
    // the optimum in a and b, unless the criterion is flat there (grid best within 2 % of the optimum).
    for (name, p) in [("paper", paper_problem()), ("other", other_problem())] {
        let grid = brute_force_grid(&p, 25, 25).unwrap();
        let best = grid.best().expect("the grid has a feasible point");
        let r = tune(&p).unwrap();
        let opt = &r.optimum;
        assert!(
            opt.criterion <= best.criterion + 1.0,
            "{name}: optimiser {} s at {:?} vs grid {} s at {:?}",
            opt.criterion,
            (opt.a, opt.b),
            best.criterion,
            (best.a, best.b)
        );
        let (da, db) = grid.cell();
        let near = (opt.a - best.a).abs() <= da && (opt.b - best.b).abs() <= db;
        let flat = (best.criterion - opt.criterion).abs() <= 0.02 * opt.criterion;
        assert!(
            near || flat,
            "{name}: optimum {:?} far from the grid's best {:?} (cell {da} x {db})",
            (opt.a, opt.b),
            (best.a, best.b)
        );
        assert!(r.evaluations < 3000, "{} programs", r.evaluations);
    }
}

#[test]
fn val_tuning_is_deterministic() {
    let p = other_problem();
    let (r1, r2) = (tune(&p).unwrap(), tune(&p).unwrap());
    assert_eq!(r1.optimum, r2.optimum);
    assert_eq!(r1.evaluations, r2.evaluations);
}

#[test]
fn val_tuning_separation_rate_as_third_variable() {
    // V_min = 0.3 m/s cannot hold at V0 = 2.5 m/s (the F_min phase slows the separation to 0.025 m/s at
    // t ~ 1500 s whatever a, b); with V0 in [2, 4] m/s the tuning raises V0 until it does.
    let mut p = paper_problem();
    p.v_min = Some(0.3);
    let err = tune(&p).unwrap_err();
    assert!(
        matches!(&err, TuningError::Infeasible { constraint, .. } if constraint == "V_min"),
        "{err}"
    );
    p.v0_bounds = Some((2.0, 4.0));
    p.optimizer.start_grid = 5;
    let r = tune(&p).unwrap();
    let opt = &r.optimum;
    assert!(opt.feasible() && opt.v0 > 2.5, "{opt:?}");
    check_program_at_every_knot(&p, opt);
}

#[test]
fn val_tuning_custom_criterion_is_used() {
    let mut p = other_problem();
    p.criterion = Criterion::custom("peak tension", "N", |prog| prog.extremes().3);
    p.optimizer.start_grid = 4;
    p.optimizer.starts = 2;
    let r = tune(&p).unwrap();
    let e = &r.optimum;
    let fmax = e.margin(Constraint::FMax).unwrap();
    // the refined peak is at least the knots' peak, which is the criterion
    assert!(fmax.value >= e.criterion && fmax.value - e.criterion < 1e-6);
    // the smallest peak tension is the end tension 3 v_e Omega^2 L_end of the overdamped approach
    assert!(e.criterion < 0.26, "{}", e.criterion);
}

#[test]
fn val_tuning_infeasible_limits_name_the_constraint() {
    // V_max below the separation rate: the peak rate is at least V0 = 2.5 m/s at the start
    let mut p = paper_problem();
    p.v_max = Some(0.5);
    p.v_min = None;
    match tune(&p).unwrap_err() {
        TuningError::Infeasible {
            constraint,
            shortfall,
            message,
            ..
        } => {
            assert_eq!(constraint, "V_max");
            assert!((shortfall - 2.0).abs() < 1e-9, "{shortfall}");
            assert!(
                message.starts_with("V_max = 0.5 m/s cannot be met"),
                "{message}"
            );
            assert!(
                message.contains("smallest peak rate V") && message.contains("2.5000 m/s"),
                "{message}"
            );
            assert!(
                message.contains("a in [3.001, 12], b in [0.5, 12]"),
                "{message}"
            );
        }
        e => panic!("{e}"),
    }
    // F_max below the end tension 3 v_e Omega^2 L_end (about 0.54 N for the paper's case)
    let mut p = paper_problem();
    p.f_max = Some(0.3);
    let err = tune(&p).unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(&err, TuningError::Infeasible { constraint, .. } if constraint == "F_max"),
        "{msg}"
    );
    assert!(msg.starts_with("F_max = 0.3 N cannot be met"), "{msg}");
    // a t_max too short for any deployment
    let mut p = other_problem();
    p.t_max = 3000.0;
    p.v_min = None;
    let err = tune(&p).unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(&err, TuningError::Infeasible { constraint, .. } if constraint == "stop_condition"),
        "{msg}"
    );
    assert!(msg.contains("is not met before t_max = 3000 s"), "{msg}");
}

#[test]
fn val_tuning_bad_inputs_name_the_field() {
    let field = |p: &TuningProblem| match tune(p).unwrap_err() {
        TuningError::Param(e) => e.field,
        e => panic!("expected a parameter error, got {e}"),
    };
    type Setter = Box<dyn Fn(&mut TuningProblem)>;
    let cases: Vec<(&str, Setter)> = vec![
        ("tuning.a_bounds.lo", Box::new(|p| p.a_bounds.0 = f64::NAN)),
        (
            "tuning.a_bounds.hi",
            Box::new(|p| p.a_bounds.1 = f64::INFINITY),
        ),
        ("tuning.a_bounds", Box::new(|p| p.a_bounds = (8.0, 4.0))),
        ("tuning.b_bounds", Box::new(|p| p.b_bounds = (2.0, 2.0))),
        ("tuning.b_bounds.lo", Box::new(|p| p.b_bounds.0 = -1.0)),
        (
            "tuning.v0_bounds",
            Box::new(|p| p.v0_bounds = Some((3.0, 1.0))),
        ),
        (
            "tuning.v0_bounds.lo",
            Box::new(|p| p.v0_bounds = Some((f64::NAN, 1.0))),
        ),
        ("tuning.v_min", Box::new(|p| p.v_min = Some(0.0))),
        ("tuning.v_max", Box::new(|p| p.v_max = Some(0.01))),
        ("tuning.f_max", Box::new(|p| p.f_max = Some(0.01))),
        ("tuning.f_min", Box::new(|p| p.f_min = f64::NAN)),
        (
            "tuning.v_min_until_fraction",
            Box::new(|p| p.v_min_until_fraction = 1.5),
        ),
        ("tuning.delta_l", Box::new(|p| p.delta_l = -1.0)),
        ("tuning.t_max", Box::new(|p| p.t_max = f64::NAN)),
        ("tuning.rtol", Box::new(|p| p.rtol = 0.5)),
        ("tuning.l_end", Box::new(|p| p.l_end = 1e9)),
        (
            "tuning.optimizer.start_grid",
            Box::new(|p| p.optimizer.start_grid = 1),
        ),
        (
            "tuning.optimizer.penalty",
            Box::new(|p| p.optimizer.penalty = f64::NAN),
        ),
    ];
    for (want, set) in cases {
        let mut p = paper_problem();
        set(&mut p);
        assert_eq!(field(&p), want);
        // the grid validates the same way
        assert!(brute_force_grid(&p, 3, 3).is_err());
    }
    let p = paper_problem();
    match brute_force_grid(&p, 1, 5).unwrap_err() {
        TuningError::Param(e) => assert_eq!(e.field, "grid.na"),
        e => panic!("{e}"),
    }
}

const OTHER_SCENARIO: &str = r#"
title = "tuning test: not the paper's system"
kind = "nominal"

[system]
m1_kg = 45.0
m2_kg = 6.0
rho_kg_per_km = 0.1

[orbit]
altitude_km = 700.0

[initial]
V0_m_per_s = 2.0

[law]
kind = "law24"
a = 4.0
b = 4.0
L_end_km = 12.0
F_min_N = 0.01
F_max_N = 0.3
V_min_m_per_s = 0.05
V_max_m_per_s = 3.0

[stop]
kind = "length_and_rate"
delta_l_m = 24.0
delta_V_m_per_s = 0.01
t_max_s = 60000.0

[solver]
rtol = 1e-8
"#;

/// The `tune` command with its files published, as the command line runs it.
fn tune_command(
    sc: &std::path::Path,
    out: &std::path::Path,
    opts: TuneOptions,
) -> Result<String, tether_deploy::app::commands::AnyError> {
    let mut files = tether_deploy::app::io::FileSet::new();
    let s = run_tune_command(&mut files, sc, out, opts)?;
    files.publish()?;
    Ok(s)
}

#[test]
fn val_tuning_command_writes_csv_json_png() {
    let dir = tmp("val_tuning_command");
    let sc = dir.join("other.toml");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(&sc, OTHER_SCENARIO).unwrap();
    let out = dir.join("out");
    let opts = TuneOptions {
        grid: 9,
        ..TuneOptions::default()
    };
    let summary = tune_command(&sc, &out, opts).unwrap();
    assert!(summary.contains("optimum: a = "), "{summary}");
    let csv = std::fs::read_to_string(out.join("tune.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(
        lines[0],
        "a,b,criterion_s,end,feasible,margin_V_min_m_per_s,t_worst_V_min_s,margin_V_max_m_per_s,\
         t_worst_V_max_s,margin_F_max_N,t_worst_F_max_s,margin_no_retraction_m_per_s,t_worst_no_retraction_s"
    );
    assert_eq!(lines.len(), 1 + 81);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("tune.json")).unwrap()).unwrap();
    assert_eq!(json["optimum"]["feasible"], true);
    assert!(
        json["optimum"]["margins"]["V_max"]["margin"]
            .as_f64()
            .unwrap()
            >= 0.0
    );
    assert_eq!(json["limits"]["F_max_N"], 0.3);
    // the optimum is no worse than the grid's best point (the grid's points are among the candidates)
    let t_opt = json["optimum"]["criterion"].as_f64().unwrap();
    let t_grid = json["grid"]["best"]["criterion"].as_f64().unwrap();
    assert!(t_opt <= t_grid);
    for png in ["tune_contour.png", "tune_contour_zoom.png"] {
        let bytes = std::fs::read(out.join(png)).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
    }
    // not a law (24) scenario, and a scenario without F_min
    let relay = OTHER_SCENARIO.replace(
        "kind = \"law24\"\na = 4.0\nb = 4.0\nL_end_km = 12.0\nF_min_N = 0.01\nF_max_N = 0.3\nV_min_m_per_s = 0.05\nV_max_m_per_s = 3.0",
        "kind = \"relay27\"\nF_min_N = 0.01\nF_max_N = 0.3\nt_n_s = 4000.0\nL_end_km = 12.0",
    );
    std::fs::write(&sc, relay).unwrap();
    let e = tune_command(&sc, &out, TuneOptions::default()).unwrap_err();
    assert!(e.to_string().contains("law.kind"), "{e}");
    std::fs::write(&sc, OTHER_SCENARIO.replace("F_min_N = 0.01\n", "")).unwrap();
    let e = tune_command(&sc, &out, TuneOptions::default()).unwrap_err();
    assert!(e.to_string().contains("law.F_min_N"), "{e}");
}

#[test]
fn val_tuning_contour_lines_of_known_fields() {
    let x: Vec<f64> = (0..41).map(|i| -2.0 + 0.1 * i as f64).collect();
    let y: Vec<f64> = (0..31).map(|j| -1.5 + 0.1 * j as f64).collect();
    // z = x^2 + y^2: the level 1 is one closed circle of radius 1 (chords of a 0.1 grid: error < 0.01)
    let z: Vec<Vec<f64>> = y
        .iter()
        .map(|yy| x.iter().map(|xx| xx * xx + yy * yy).collect())
        .collect();
    let out = contour_lines(&x, &y, &z, &[1.0, 100.0, f64::NAN]);
    assert_eq!(out.len(), 3);
    let (level, lines) = &out[0];
    assert_eq!(*level, 1.0);
    assert_eq!(lines.len(), 1);
    let c = &lines[0];
    assert_eq!(c.first(), c.last(), "closed");
    assert!(c.len() > 40);
    for (px, py) in c {
        assert!((px.hypot(*py) - 1.0).abs() < 0.01, "{px} {py}");
    }
    assert!(out[1].1.is_empty() && out[2].1.is_empty());
    // z = x: the level 0.35 is the straight line x = 0.35, exactly (linear interpolation), one open piece
    let zx: Vec<Vec<f64>> = y.iter().map(|_| x.clone()).collect();
    let out = contour_lines(&x, &y, &zx, &[0.35]);
    assert_eq!(out[0].1.len(), 1);
    let line = &out[0].1[0];
    assert_eq!(line.len(), y.len());
    assert!(line.iter().all(|(px, _)| (px - 0.35).abs() < 1e-12));
    // NaN cuts the line: a row of NaN in the middle splits it into two pieces
    let mut zn = zx.clone();
    zn[15] = vec![f64::NAN; x.len()];
    let out = contour_lines(&x, &y, &zn, &[0.35]);
    assert_eq!(out[0].1.len(), 2);
    // saddle z = x y at level 0: the two axes, each crossing through the cells' centres
    let zs: Vec<Vec<f64>> = y
        .iter()
        .map(|yy| x.iter().map(|xx| (xx + 0.05) * (yy + 0.05)).collect())
        .collect();
    let out = contour_lines(&x, &y, &zs, &[0.0]);
    let pts: Vec<(f64, f64)> = out[0].1.iter().flatten().copied().collect();
    assert!(pts
        .iter()
        .all(|(px, py)| (px + 0.05).abs() < 1e-9 || (py + 0.05).abs() < 1e-9));
    // ragged or empty input: no panic
    assert!(contour_lines(&x, &y, &[vec![1.0]], &[0.5])[0].1.is_empty());
    assert!(contour_lines(&[], &[], &[], &[0.5])[0].1.is_empty());
    // join: NaN separators between pieces
    let j = join_polylines(&[vec![(0.0, 0.0), (1.0, 1.0)], vec![(2.0, 2.0), (3.0, 3.0)]]);
    assert_eq!(j.len(), 5);
    assert!(j[2].0.is_nan() && j[2].1.is_nan());
}
