//! The design tools: stability of the end state of law (24) (a*, b*, eigenvalues, the stability map),
//! the relay boundary-value problem of law (27), and the tuning of (a, b) of law (24).

use crate::convert::json_to_py;
use crate::errors::{bad_choice, detached, run as run_failure, Failure};
use crate::scenario::{Scenario, ScenarioArg};
use crate::table::{parse_csv, Table};
use numpy::{Complex64, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use tether_deploy::app::commands::tune::json_eval;
use tether_deploy::design::relay::{RelayEnd, RelayError, RelayProblem};
use tether_deploy::design::stability::{
    self as st, EndStateLaw, Equilibrium, StabilityError, VeInLaw,
};
use tether_deploy::design::tuning::TuningError;
use tether_deploy::scenario::{LawSection, NominalScenario};

impl From<StabilityError> for Failure {
    fn from(e: StabilityError) -> Self {
        match e {
            StabilityError::Param(p) => Failure::Param(p),
            e => Failure::Design(e.to_string()),
        }
    }
}

impl From<RelayError> for Failure {
    fn from(e: RelayError) -> Self {
        match e {
            RelayError::Param(p) => Failure::Param(p),
            RelayError::Nominal(n) => run_failure(n),
            e => Failure::Design(e.to_string()),
        }
    }
}

impl From<TuningError> for Failure {
    fn from(e: TuningError) -> Self {
        match e {
            TuningError::Param(p) => Failure::Param(p),
            e => Failure::Design(e.to_string()),
        }
    }
}

fn ve_in_law(name: &str) -> Result<VeInLaw, Failure> {
    match name {
        "variable" => Ok(VeInLaw::Variable),
        "frozen_at_end" => Ok(VeInLaw::FrozenAtEnd),
        _ => Err(bad_choice("ve", name, &["variable", "frozen_at_end"])),
    }
}

fn equilibrium(name: &str) -> Result<Equilibrium, Failure> {
    match name {
        "theta_zero" => Ok(Equilibrium::ThetaZero),
        "theta_pi" => Ok(Equilibrium::ThetaPi),
        _ => Err(bad_choice("equilibrium", name, &["theta_zero", "theta_pi"])),
    }
}

const VE_NAMES: [(&str, VeInLaw); 2] = [
    ("variable", VeInLaw::Variable),
    ("frozen_at_end", VeInLaw::FrozenAtEnd),
];
const EQ_NAMES: [(&str, Equilibrium); 2] = [
    ("theta_zero", Equilibrium::ThetaZero),
    ("theta_pi", Equilibrium::ThetaPi),
];

/// The gains (a, b) of a law (24) scenario.
fn law24_gains(s: &Scenario, ns: &NominalScenario, what: &str) -> Result<(f64, f64), Failure> {
    match ns.law_section {
        LawSection::Law24 { a, b, .. } => Ok((a, b)),
        _ => Err(Failure::Other(format!(
            "{}: `{what}` needs law.kind = \"law24\"",
            s.sc.path
        ))),
    }
}

fn gains(
    s: &Scenario,
    ns: &NominalScenario,
    a: Option<f64>,
    b: Option<f64>,
    what: &str,
) -> Result<(f64, f64), Failure> {
    match (a, b) {
        (Some(a), Some(b)) => Ok((a, b)),
        _ => {
            let (a0, b0) = law24_gains(s, ns, what)?;
            Ok((a.unwrap_or(a0), b.unwrap_or(b0)))
        }
    }
}

fn complex_array<'py>(py: Python<'py>, ev: Vec<Complex64>) -> Bound<'py, PyArray1<Complex64>> {
    PyArray1::from_vec(py, ev)
}

/// The critical gain a* of law (24): with b = 0 all eigenvalues are imaginary for a > a*.
#[pyfunction]
#[pyo3(signature = (scenario, ve = "variable", equilibrium = "theta_zero"))]
pub fn a_star(
    py: Python<'_>,
    scenario: ScenarioArg<'_>,
    ve: &str,
    equilibrium: &str,
) -> PyResult<f64> {
    let s = scenario.get(py)?;
    let s = s.get();
    detached(py, || {
        let (v, e) = (ve_in_law(ve)?, self::equilibrium(equilibrium)?);
        let ns = s.sc.nominal()?;
        Ok(st::a_star(&ns.deployment.model, ns.deployment.l_end, v, e)?)
    })
}

/// The critical gain b*(a) of law (24): for b > b* two eigenvalues are real and negative.
#[pyfunction]
#[pyo3(signature = (scenario, a = None, ve = "variable", equilibrium = "theta_zero"))]
pub fn b_star(
    py: Python<'_>,
    scenario: ScenarioArg<'_>,
    a: Option<f64>,
    ve: &str,
    equilibrium: &str,
) -> PyResult<f64> {
    let s = scenario.get(py)?;
    let s = s.get();
    detached(py, || {
        let (v, e) = (ve_in_law(ve)?, self::equilibrium(equilibrium)?);
        let ns = s.sc.nominal()?;
        let (a, _) = gains(s, &ns, a, Some(0.0), "b_star")?;
        Ok(st::b_star(
            &ns.deployment.model,
            a,
            ns.deployment.l_end,
            v,
            e,
        )?)
    })
}

/// The eigenvalues of law (24)'s closed loop linearised at the end state, divided by Omega.
#[pyfunction]
#[pyo3(signature = (scenario, a = None, b = None, ve = "variable", equilibrium = "theta_zero"))]
pub fn eigenvalues<'py>(
    py: Python<'py>,
    scenario: ScenarioArg<'py>,
    a: Option<f64>,
    b: Option<f64>,
    ve: &str,
    equilibrium: &str,
) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
    let s = scenario.get(py)?;
    let s = s.get();
    let ev = detached(py, || {
        let (v, e) = (ve_in_law(ve)?, self::equilibrium(equilibrium)?);
        let ns = s.sc.nominal()?;
        let (a, b) = gains(s, &ns, a, b, "eigenvalues")?;
        let model = &ns.deployment.model;
        let law = EndStateLaw::new(model, a, b, ns.deployment.l_end, v)?;
        Ok(st::eigenvalues(model, &law, e))
    })?;
    Ok(complex_array(py, ev))
}

fn map_dict<'py>(py: Python<'py>, m: &st::StabilityMap) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("a_star", m.a_star)?;
    d.set_item(
        "a",
        PyArray1::from_vec(py, m.b_star.iter().map(|p| p.0).collect()),
    )?;
    d.set_item(
        "b_star",
        PyArray1::from_vec(py, m.b_star.iter().map(|p| p.1).collect()),
    )?;
    Ok(d)
}

/// The stability map of the (a, b) plane at theta = 0: a* and the curve b*(a) on `n` points of
/// (a*, a_max] (default a_max: max(3 a, 12) for the scenario's a, as the command line draws it).
#[pyfunction]
#[pyo3(signature = (scenario, ve = "variable", a_max = None, n = 60))]
pub fn stability_map<'py>(
    py: Python<'py>,
    scenario: ScenarioArg<'py>,
    ve: &str,
    a_max: Option<f64>,
    n: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let s = scenario.get(py)?;
    let s = s.get();
    let m = detached(py, || {
        let v = ve_in_law(ve)?;
        let ns = s.sc.nominal()?;
        let a_max = match a_max {
            Some(x) => x,
            None => (3.0 * law24_gains(s, &ns, "stability_map")?.0).max(12.0),
        };
        Ok(st::stability_map(
            &ns.deployment.model,
            ns.deployment.l_end,
            v,
            a_max,
            n,
        )?)
    })?;
    map_dict(py, &m)
}

struct Reading {
    map: st::StabilityMap,
    b_star: Result<f64, String>,
    eigenvalues: Vec<Vec<Complex64>>,
    stable: Vec<bool>,
}

/// Everything `tether-deploy stability` prints, for a law (24) scenario: for both readings of v_e in
/// (24), a*, b*(a), the eigenvalues at (a, b) at both equilibria and whether the planar motion is
/// asymptotically stable, and the stability map.
#[pyfunction]
pub fn stability<'py>(py: Python<'py>, scenario: ScenarioArg<'py>) -> PyResult<Bound<'py, PyDict>> {
    let s = scenario.get(py)?;
    let s = s.get();
    let (a, b, readings) = detached(py, || {
        let ns = s.sc.nominal()?;
        let (a, b) = law24_gains(s, &ns, "stability")?;
        let (model, l_end) = (&ns.deployment.model, ns.deployment.l_end);
        let mut out = Vec::new();
        for (_, ve) in VE_NAMES {
            let map = st::stability_map(model, l_end, ve, (3.0 * a).max(12.0), 60)?;
            let b_star =
                st::b_star(model, a, l_end, ve, Equilibrium::ThetaZero).map_err(|e| e.to_string());
            let law = EndStateLaw::new(model, a, b, l_end, ve)?;
            let mut eigenvalues = Vec::new();
            let mut stable = Vec::new();
            for (_, eq) in EQ_NAMES {
                eigenvalues.push(st::eigenvalues(model, &law, eq));
                stable.push(st::planar_asymptotically_stable(model, &law, eq));
            }
            out.push(Reading {
                map,
                b_star,
                eigenvalues,
                stable,
            });
        }
        Ok((a, b, out))
    })?;
    let d = PyDict::new(py);
    d.set_item("a", a)?;
    d.set_item("b", b)?;
    for ((name, _), r) in VE_NAMES.iter().zip(readings) {
        let e = PyDict::new(py);
        e.set_item("a_star", r.map.a_star)?;
        match r.b_star {
            Ok(x) => {
                e.set_item("b_star", x)?;
                e.set_item("b_star_error", py.None())?;
            }
            Err(m) => {
                e.set_item("b_star", py.None())?;
                e.set_item("b_star_error", m)?;
            }
        }
        let ev = PyDict::new(py);
        let stable = PyDict::new(py);
        for (((eq, _), v), st) in EQ_NAMES.iter().zip(r.eigenvalues).zip(r.stable) {
            ev.set_item(eq, complex_array(py, v))?;
            stable.set_item(eq, st)?;
        }
        e.set_item("eigenvalues", ev)?;
        e.set_item("planar_asymptotically_stable", stable)?;
        e.set_item("map", map_dict(py, &r.map)?)?;
        d.set_item(*name, e)?;
    }
    Ok(d)
}

fn relay_end<'py>(py: Python<'py>, e: &RelayEnd) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("F_max_N", e.f_max)?;
    d.set_item("t_n_s", e.t_n)?;
    d.set_item("t_end_s", e.t_end)?;
    d.set_item("L_end_m", e.l_end)?;
    d.set_item("V_end_m_per_s", e.v_end)?;
    d.set_item("stopped", e.stopped)?;
    d.set_item("stalled", e.stalled)?;
    Ok(d)
}

fn relay_problem(s: &Scenario) -> Result<(RelayProblem, f64, f64, f64), Failure> {
    let ns = s.sc.nominal()?;
    let case = ns.relay_case().ok_or_else(|| {
        Failure::Other(format!(
            "{}: `relay-bvp` needs law.kind = \"relay27\"",
            s.sc.path
        ))
    })??;
    Ok((case.problem, case.f_min, case.f_max, case.t_n))
}

/// The relay boundary-value problem of a relay27 scenario (`tether-deploy relay-bvp`): given F_min and
/// one of F_max (`given = "f_max"`), t_n (`"t_n"`) or the end time (`"end_time"`, `value` required),
/// find the others so that V = 0 exactly at L_end.
#[pyfunction]
#[pyo3(signature = (scenario, given = "f_max", value = None, family = true))]
pub fn relay_bvp<'py>(
    py: Python<'py>,
    scenario: ScenarioArg<'py>,
    given: &str,
    value: Option<f64>,
    family: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let s = scenario.get(py)?;
    let s = s.get();
    let (f_min, sol, f_lo, fam) = detached(py, || {
        let (p, f_min, f_max, t_n) = relay_problem(s)?;
        // as app::commands::relay_bvp
        let f_lo = p.min_feasible_f_max(f_min * 1.5, f_min * 500.0, 1e-7);
        let sol = match given {
            "f_max" => p.solve_t_n(value.unwrap_or(f_max))?,
            "t_n" => p.solve_f_max(value.unwrap_or(t_n))?,
            "end_time" => {
                let t = value.ok_or_else(|| {
                    Failure::Param(tether_deploy::params::ParamError::new(
                        "value",
                        f64::NAN,
                        "given = \"end_time\" needs the end time (s)",
                    ))
                })?;
                let lo = *f_lo.as_ref().map_err(|e| Failure::Design(e.to_string()))?;
                p.solve_end_time(t, (lo, f_min * 500.0))?
            }
            g => return Err(bad_choice("given", g, &["f_max", "t_n", "end_time"])),
        };
        let f_lo = f_lo.ok();
        let fam = match (family, f_lo) {
            (true, Some(lo)) => {
                let fam = tether_deploy::app::nominal::relay_family(&p, lo, f_min);
                let csv = tether_deploy::app::nominal::relay_family_csv(&fam);
                Some(parse_csv(csv).map_err(Failure::Other)?)
            }
            _ => None,
        };
        Ok((f_min, sol, f_lo, fam))
    })?;
    let d = relay_end(py, &sol.end)?;
    d.set_item("F_min_N", f_min)?;
    d.set_item("evaluations", sol.evaluations)?;
    d.set_item("min_feasible_F_max_N", f_lo)?;
    d.set_item("family", fam.map(|c| Table::from_csv(py, c)).transpose()?)?;
    Ok(d)
}

/// The end state of one relay program of a relay27 scenario with `f_max` (N) and `t_n` (s).
#[pyfunction]
pub fn relay_end_state<'py>(
    py: Python<'py>,
    scenario: ScenarioArg<'py>,
    f_max: f64,
    t_n: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let s = scenario.get(py)?;
    let s = s.get();
    let e = detached(py, || {
        let (p, ..) = relay_problem(s)?;
        Ok(p.end_state(f_max, t_n)?)
    })?;
    relay_end(py, &e)
}

/// The tuning of (a, b) (and V0 with `with_v0`) of law (24) under the scenario's limits (25)-(26), by
/// the search of `tether-deploy tune`: the brute-force grid (`grid` points per axis) and the scenario's
/// own point are starts of the multistart Nelder-Mead; with `with_v0`, (a, b) grids at the optimal V0
/// are added while they find better points (at most 3 rounds).
#[pyfunction]
#[pyo3(signature = (scenario, grid = 25, with_v0 = false, v0_bounds = None))]
pub fn tune<'py>(
    py: Python<'py>,
    scenario: ScenarioArg<'py>,
    grid: usize,
    with_v0: bool,
    v0_bounds: Option<(f64, f64)>,
) -> PyResult<Bound<'py, PyAny>> {
    use tether_deploy::app::commands::tune::grid_csv;
    use tether_deploy::design::tuning::tune_search;
    let s = scenario.get(py)?;
    let s = s.get();
    let (json, csv) = detached(py, || {
        let ns = s.sc.nominal()?;
        let mut problem = ns.tuning_problem()?;
        let (a_sc, b_sc) = law24_gains(s, &ns, "tune")?;
        let v0_sc = problem.initial.l_dot;
        if with_v0 {
            let hi = problem.v_max.map_or(2.0 * v0_sc, |v| v.min(2.0 * v0_sc));
            problem.v0_bounds = Some(v0_bounds.unwrap_or((0.5 * v0_sc, hi)));
        }
        problem.validate()?;
        let scenario_point = problem.evaluate(a_sc, b_sc, v0_sc);
        let (result, g) = tune_search(&problem, grid, &scenario_point)?;
        let json = serde_json::json!({
            "criterion": { "name": problem.criterion.name(), "unit": problem.criterion.unit() },
            "variables": if with_v0 { "a, b, V0" } else { "a, b" },
            "bounds": {
                "a": [problem.a_bounds.0, problem.a_bounds.1],
                "b": [problem.b_bounds.0, problem.b_bounds.1],
                "V0_m_per_s": problem.v0_bounds.map(|(l, h)| vec![l, h]),
            },
            "optimum": json_eval(&result.optimum),
            "grid_best": g.best().map(json_eval),
            "scenario_point": json_eval(&scenario_point),
            "evaluations": result.evaluations,
            "period_s": problem.model.orbit.period(),
        });
        Ok((json, parse_csv(grid_csv(&g)).map_err(Failure::Other)?))
    })?;
    let d = json_to_py(py, &json)?;
    d.set_item("grid", Table::from_csv(py, csv)?)?;
    Ok(d)
}

/// One point (a, b, V0) of the tuning problem of a law (24) scenario: the criterion and the margins of
/// the limits (25)-(26) (V0 default: the scenario's).
#[pyfunction]
#[pyo3(signature = (scenario, a, b, v0 = None))]
pub fn evaluate_gains<'py>(
    py: Python<'py>,
    scenario: ScenarioArg<'py>,
    a: f64,
    b: f64,
    v0: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let s = scenario.get(py)?;
    let s = s.get();
    let json = detached(py, || {
        let ns = s.sc.nominal()?;
        let problem = ns.tuning_problem()?;
        problem.validate()?;
        let v0 = v0.unwrap_or(problem.initial.l_dot);
        Ok(json_eval(&problem.evaluate(a, b, v0)))
    })?;
    json_to_py(py, &json)
}
