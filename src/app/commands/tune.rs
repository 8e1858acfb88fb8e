//! The `tune` command: the constrained choice of (a, b) (and V0) of law (24) for a nominal scenario
//! ([`crate::design::tuning`]), written as the grid CSV, a JSON summary and the contour figures.

use crate::app::figures::tune_contour;
use crate::app::io::FileSet;
use crate::design::tuning::{brute_force_grid, fmt_point, tune_search, Evaluation, GridResult};
use crate::params::ParamError;
use crate::scenario::{LawSection, Scenario, ScenarioKind};
use std::path::Path;

/// Options of the `tune` command.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneOptions {
    /// Points per axis of the brute-force grid written to `tune.csv` and drawn (>= 2; default 25).
    pub grid: usize,
    /// Include the separation rate V0 as a third variable (`--with-v0`).
    pub with_v0: bool,
    /// Bounds of V0, m/s, with `with_v0` (default [V0 / 2, 2 V0] of the scenario's V0, the upper bound
    /// capped at V_max when it is set).
    pub v0_bounds: Option<(f64, f64)>,
}

impl Default for TuneOptions {
    fn default() -> Self {
        Self {
            grid: 25,
            with_v0: false,
            v0_bounds: None,
        }
    }
}

fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{:.12e}", v + 0.0)
    } else {
        "nan".into()
    }
}

fn json_num(v: f64) -> serde_json::Value {
    if v.is_finite() {
        serde_json::json!(v)
    } else {
        serde_json::Value::Null
    }
}

/// An evaluation as `tune.json` writes it: a, b, V0 (m/s), the criterion, the end time (s), how the program
/// ended, feasibility, and each margin with its unit, limit, worst value and the time of the worst value
/// (non-finite numbers as JSON null).
pub fn json_eval(e: &Evaluation) -> serde_json::Value {
    let margins: serde_json::Map<String, serde_json::Value> = e
        .margins
        .iter()
        .map(|m| {
            (
                m.constraint.name().to_string(),
                serde_json::json!({
                    "unit": m.constraint.unit(),
                    "limit": m.limit,
                    "worst_value": json_num(m.value),
                    "t_s": json_num(m.t),
                    "margin": json_num(m.margin),
                }),
            )
        })
        .collect();
    serde_json::json!({
        "a": e.a,
        "b": e.b,
        "V0_m_per_s": e.v0,
        "criterion": json_num(e.criterion),
        "end_time_s": json_num(e.t_end),
        "end": e.outcome.name(),
        "feasible": e.feasible(),
        "margins": margins,
    })
}

/// The grid as CSV text: a, b, the criterion, how the program ended, feasibility, and each margin with the
/// time of its worst value (units in the header; margins >= 0 when satisfied; `nan` where not defined).
pub fn grid_csv(grid: &GridResult) -> String {
    let mut s = format!(
        "# law (24) tuning grid at V0 = {} m/s; criterion: {}; margin = limit - worst value for upper limits, \
         worst value - limit for lower ones (>= 0: satisfied)\n",
        grid.v0, grid.criterion_name
    );
    s.push_str(&format!(
        "a,b,criterion_{},end,feasible",
        grid.criterion_unit
    ));
    for c in &grid.constraints {
        s.push_str(&format!(
            ",margin_{}_{},t_worst_{}_s",
            c.name(),
            c.unit_key(),
            c.name()
        ));
    }
    s.push('\n');
    for e in &grid.evals {
        s.push_str(&format!(
            "{},{},{},{},{}",
            num(e.a),
            num(e.b),
            num(e.criterion),
            e.outcome.name(),
            e.feasible()
        ));
        for c in &grid.constraints {
            let (m, t) = e
                .margin(*c)
                .map_or((f64::NAN, f64::NAN), |m| (m.margin, m.t));
            s.push_str(&format!(",{},{}", num(m), num(t)));
        }
        s.push('\n');
    }
    s
}

/// The `tune` command: read a nominal law-(24) scenario, choose (a, b) (and V0 with `with_v0`) under its
/// limits, and write into `out_dir`: `tune.csv` (the brute-force grid, [`grid_csv`]), `tune.json` (the
/// optimum with its margins, the grid's best point, the scenario's own (a, b) evaluated, settings),
/// `tune_contour.png` ([`tune_contour`] of the grid; with `with_v0` the grid is taken at the optimal V0)
/// and `tune_contour_zoom.png` (a second grid of the same size over +-3 cells about the optimum: the
/// feasible set is often a thin band). The files are staged in `files` (published together by the
/// caller). Returns a human-readable summary.
///
/// The (a, b) grid's evaluations (and the scenario's own point) are added to the optimiser's candidate
/// starts ([`crate::design::tuning::tune_with`]).
///
/// The scenario's `F_min_N` is the clamp (required), `F_max_N` a constraint, `V_min_m_per_s`,
/// `V_max_m_per_s` the limits of (25); its stop tolerances, t_max and rtol are used as they are.
pub fn run_tune_command(
    files: &mut FileSet,
    scenario: &Path,
    out_dir: &Path,
    opts: TuneOptions,
) -> Result<String, super::AnyError> {
    let sc = Scenario::load(scenario)?;
    if sc.file.kind != ScenarioKind::Nominal {
        return Err(Box::new(ParamError::choice(
            "kind",
            match sc.file.kind {
                ScenarioKind::Nominal => "nominal",
                ScenarioKind::VeCurves => "ve_curves",
                ScenarioKind::Chain => "chain",
                ScenarioKind::Mission => "mission",
            },
            "tuning needs a scenario with kind = \"nominal\"",
        )));
    }
    let ns = sc.nominal()?;
    let mut problem = ns.tuning_problem()?;
    let (a_sc, b_sc) = match ns.law_section {
        LawSection::Law24 { a, b, .. } => (a, b),
        LawSection::Relay27 { .. } => (f64::NAN, f64::NAN),
    };
    let v0_sc = problem.initial.l_dot;
    if opts.with_v0 {
        let hi = problem.v_max.map_or(2.0 * v0_sc, |v| v.min(2.0 * v0_sc));
        problem.v0_bounds = Some(opts.v0_bounds.unwrap_or((0.5 * v0_sc, hi)));
    }
    problem.validate()?;
    let scenario_point = problem.evaluate(a_sc, b_sc, v0_sc);
    let (result, grid) = tune_search(&problem, opts.grid, &scenario_point)?;
    let opt = &result.optimum;
    files.add(&out_dir.join("tune.csv"), grid_csv(&grid).as_bytes())?;
    // the feasible set is often a thin band: a second grid of the same size, +-3 cells about the optimum
    let (da, db) = grid.cell();
    let mut zoom = problem.clone();
    zoom.v0_bounds = None;
    zoom.initial.l_dot = grid.v0;
    let clip = |c: f64, d: f64, (lo, hi): (f64, f64)| {
        let (l, h) = ((c - 3.0 * d).max(lo), (c + 3.0 * d).min(hi));
        if h > l {
            (l, h)
        } else {
            (lo, hi)
        }
    };
    zoom.a_bounds = clip(opt.a, da, problem.a_bounds);
    zoom.b_bounds = clip(opt.b, db, problem.b_bounds);
    let zoom_grid = brute_force_grid(&zoom, opts.grid, opts.grid)?;
    let json = serde_json::json!({
        "scenario": sc.path,
        "criterion": { "name": problem.criterion.name(), "unit": problem.criterion.unit() },
        "variables": if opts.with_v0 { "a, b, V0" } else { "a, b" },
        "bounds": {
            "a": [problem.a_bounds.0, problem.a_bounds.1],
            "b": [problem.b_bounds.0, problem.b_bounds.1],
            "V0_m_per_s": problem.v0_bounds.map(|(l, h)| vec![l, h]),
        },
        "limits": {
            "F_min_N_clamp": problem.f_min,
            "F_max_N": problem.f_max,
            "V_min_m_per_s": problem.v_min,
            "V_min_until_fraction_of_L_end": problem.v_min_until_fraction,
            "V_max_m_per_s": problem.v_max,
            "no_retraction": problem.no_retraction,
        },
        "stop": { "L_end_m": problem.l_end, "delta_l_m": problem.delta_l, "delta_V_m_per_s": problem.delta_v,
                  "t_max_s": problem.t_max, "rtol": problem.rtol },
        "optimum": json_eval(opt),
        "grid": {
            "na": grid.a.len(), "nb": grid.b.len(), "V0_m_per_s": grid.v0,
            "best": grid.best().map(json_eval),
            "feasible_points": grid.evals.iter().filter(|e| e.feasible()).count(),
        },
        "zoom_grid": {
            "na": zoom_grid.a.len(), "nb": zoom_grid.b.len(),
            "a": [zoom.a_bounds.0, zoom.a_bounds.1], "b": [zoom.b_bounds.0, zoom.b_bounds.1],
            "best": zoom_grid.best().map(json_eval),
        },
        "scenario_point": json_eval(&scenario_point),
        "evaluations": result.evaluations,
    });
    let text = serde_json::to_string_pretty(&json)? + "\n";
    files.add(&out_dir.join("tune.json"), text.as_bytes())?;
    let png = out_dir.join("tune_contour.png");
    files.add_with(&png, |p| -> Result<(), super::AnyError> {
        tune_contour(&grid, opt, p)?;
        Ok(())
    })?;
    let png_zoom = out_dir.join("tune_contour_zoom.png");
    files.add_with(&png_zoom, |p| -> Result<(), super::AnyError> {
        tune_contour(&zoom_grid, opt, p)?;
        Ok(())
    })?;
    let mut s = format!(
        "tune {}: {} minimised over a in [{}, {}], b in [{}, {}]{}\n",
        sc.path,
        problem.criterion.name(),
        problem.a_bounds.0,
        problem.a_bounds.1,
        problem.b_bounds.0,
        problem.b_bounds.1,
        problem
            .v0_bounds
            .map_or(String::new(), |(l, h)| format!(", V0 in [{l}, {h}] m/s"))
    );
    s.push_str(&format!(
        "  optimum: {}: {} = {:.2} {} ({:.3} orbits)\n",
        fmt_point(opt, opts.with_v0),
        problem.criterion.name(),
        opt.criterion,
        problem.criterion.unit(),
        opt.t_end / problem.model.orbit.period()
    ));
    for m in &opt.margins {
        s.push_str(&format!(
            "    {:<13} limit {:>8.4} {:<3}  worst {:>9.4} at t = {:>8.1} s  margin {:>9.4}\n",
            m.constraint.name(),
            m.limit,
            m.constraint.unit(),
            m.value,
            m.t,
            m.margin
        ));
    }
    match grid.best() {
        Some(b) => s.push_str(&format!(
            "  grid {}x{} best: {}: {:.2} {}\n",
            grid.a.len(),
            grid.b.len(),
            fmt_point(b, false),
            b.criterion,
            problem.criterion.unit()
        )),
        None => s.push_str("  grid: no feasible point\n"),
    }
    if let Some(z) = zoom_grid.best() {
        s.push_str(&format!(
            "  zoom grid {}x{} over a in [{:.4}, {:.4}], b in [{:.4}, {:.4}] best: {}: {:.2} {}{}\n",
            zoom_grid.a.len(),
            zoom_grid.b.len(),
            zoom.a_bounds.0,
            zoom.a_bounds.1,
            zoom.b_bounds.0,
            zoom.b_bounds.1,
            fmt_point(z, false),
            z.criterion,
            problem.criterion.unit(),
            if z.criterion < opt.criterion {
                " (better than the optimiser's answer: try a finer start grid)"
            } else {
                ""
            }
        ));
    }
    s.push_str(&format!(
        "  scenario's a = {}, b = {}: {} ({})\n",
        a_sc,
        b_sc,
        if scenario_point.feasible() {
            format!(
                "{:.2} {}",
                scenario_point.criterion,
                problem.criterion.unit()
            )
        } else {
            "infeasible".to_string()
        },
        scenario_point.outcome.name()
    ));
    s.push_str(&format!(
        "  {} programs; wrote {}, {}, {}, {}\n",
        result.evaluations + grid.evals.len() + zoom_grid.evals.len() + 1,
        out_dir.join("tune.csv").display(),
        out_dir.join("tune.json").display(),
        png.display(),
        png_zoom.display()
    ));
    Ok(s)
}
