//! The studies of the chain model: convergence in the segment length, one-parameter sweeps, the Monte
//! Carlo of the separation errors, and the shards and merge of a Monte Carlo campaign. Each runs its
//! variants in parallel (rayon, all cores) without the GIL; the tables are the command line's CSV.

use crate::convert::json_to_py;
use crate::errors::{bad_choice, detached, study_explained, Failure};
use crate::progress::RunCounter;
use crate::scenario::{Scenario, ScenarioArg};
use crate::table::{parse_csv, Table};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use tether_deploy::app::commands::campaign::{self, Shard};
use tether_deploy::app::io::FileSet;
use tether_deploy::app::studies::monte_carlo::{
    monte_carlo_csv, monte_carlo_runs, percentile, MonteCarlo, MonteCarloSpec, REPORTED,
};
use tether_deploy::app::studies::outcomes_csv;
use tether_deploy::chain::simulate::ChainMethod;
use tether_deploy::params::ParamError;
use tether_deploy::scenario::schema::{LinearAlgebraName, MethodName};
use tether_deploy::scenario::{ChainScenario, ScenarioKind};

/// The studies' override of the scenario's integration method (`--method`, `--verlet-fraction`).
fn method(name: Option<&str>, fraction: Option<f64>) -> Result<Option<ChainMethod>, Failure> {
    use tether_deploy::scenario::chain::{chain_method, check_verlet_fraction};
    let parse = |n: &str| -> Result<MethodName, Failure> {
        n.parse::<MethodName>()
            .map_err(|e| Failure::Param(ParamError::new("method", f64::NAN, e)))
    };
    match (name, fraction) {
        (None, None) => Ok(None),
        (None, Some(f)) => Err(Failure::Param(ParamError::new(
            "verlet_fraction",
            f,
            "needs method = \"verlet\"",
        ))),
        (Some(n), f) => match (parse(n)?, f) {
            (MethodName::Verlet, Some(f)) => {
                check_verlet_fraction("verlet_fraction", f)?;
                Ok(Some(chain_method(
                    MethodName::Verlet,
                    LinearAlgebraName::Sparse,
                    Some(f),
                )))
            }
            (_, Some(f)) => Err(Failure::Param(ParamError::new(
                "verlet_fraction",
                f,
                "needs method = \"verlet\"",
            ))),
            (m, None) => Ok(Some(chain_method(m, LinearAlgebraName::Sparse, None))),
        },
    }
}

/// The chain scenario of a study, with the method override (as app::commands::studies::load_chain).
fn load_chain(s: &Scenario, m: Option<ChainMethod>) -> Result<ChainScenario, Failure> {
    let sc = &s.sc;
    if sc.file.kind != ScenarioKind::Chain {
        return Err(Failure::Other(format!(
            "{}: the studies need a chain scenario (kind = \"chain\"), this one is {:?}",
            sc.path, sc.file.kind
        )));
    }
    let mut cs = sc.chain()?;
    if let Some(m) = m {
        if matches!(m, ChainMethod::Verlet { .. }) && cs.case.spec.params.damping > 0.0 {
            return Err(Failure::Other(format!(
                "{}: method Verlet needs undamped links (chain.damping_N_s = {})",
                sc.path, cs.case.spec.params.damping
            )));
        }
        cs.case.spec.method = m;
    }
    Ok(cs)
}

fn table(py: Python<'_>, csv: String) -> PyResult<Py<Table>> {
    let c = parse_csv(csv).map_err(|e| Failure::Other(e).into_pyerr(py))?;
    Table::from_csv(py, c)
}

/// Convergence of a chain scenario in the segment length (`tether-deploy converge`, one case): the
/// paper's measures at each segment length, and the observed order and Richardson limit of each from the
/// three finest (which must form a geometric sequence).
#[pyfunction]
#[pyo3(signature = (scenario, segments_km = vec![3.0, 2.0, 1.0, 0.5, 0.25], ideal_separation = false, method = None, verlet_fraction = None, progress = None))]
#[allow(clippy::too_many_arguments)]
pub fn convergence<'py>(
    py: Python<'py>,
    scenario: ScenarioArg<'py>,
    segments_km: Vec<f64>,
    ideal_separation: bool,
    method: Option<&str>,
    verlet_fraction: Option<f64>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    use tether_deploy::app::studies::convergence::convergence as run;
    let s = scenario.get(py)?;
    let s = s.get();
    let counter = RunCounter::new(progress, segments_km.len());
    let r = detached(py, || {
        let cs = load_chain(s, self::method(method, verlet_fraction)?)?;
        let mut base = cs.case.clone();
        if ideal_separation {
            base.separation = base.ideal_separation();
        }
        let segs: Vec<f64> = segments_km.iter().map(|s| s * 1e3).collect();
        run(&base, &segs, &|| counter.done()).map_err(|e| study_explained(&s.sc, e))
    });
    counter.finish()?;
    let c = r?;
    let d = PyDict::new(py);
    d.set_item(
        "segments_m",
        numpy::PyArray1::from_vec(py, c.segments.clone()),
    )?;
    d.set_item(
        "outcomes",
        table(py, outcomes_csv("segment_m", &c.segments, &c.outcomes))?,
    )?;
    let fits = PyDict::new(py);
    for (m, f) in &c.fits {
        let e = PyDict::new(py);
        e.set_item("rate", f.rate)?;
        e.set_item("limit", f.limit)?;
        e.set_item("finest_error", f.finest_error)?;
        fits.set_item(m, e)?;
    }
    d.set_item("fits", fits)?;
    d.set_item(
        "wall_s",
        numpy::PyArray1::from_vec(py, c.outcomes.iter().map(|o| o.wall_s).collect()),
    )?;
    Ok(d)
}

/// A sweep of one parameter of a chain scenario (`tether-deploy sweep`): `param` is "m-i" (kg), "v0"
/// (m/s), "d-theta" or "d-beta" (deg); the values are `values`, or `n` values evenly spaced from `start`
/// to `stop` (the command line's --from, --to, --n). As on the command line, every sweep but "d-theta" is
/// made about the ideal in-plane direction.
#[pyfunction]
#[pyo3(signature = (scenario, param, values = None, start = None, stop = None, n = 9, method = None, verlet_fraction = None, progress = None))]
#[allow(clippy::too_many_arguments)]
pub fn sweep<'py>(
    py: Python<'py>,
    scenario: ScenarioArg<'py>,
    param: &str,
    values: Option<Vec<f64>>,
    start: Option<f64>,
    stop: Option<f64>,
    n: usize,
    method: Option<&str>,
    verlet_fraction: Option<f64>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Py<Table>> {
    use tether_deploy::app::studies::sweep::{linspace, sweep as run, SweepParam};
    let s = scenario.get(py)?;
    let s = s.get();
    let p: SweepParam = param.parse().map_err(|_| {
        bad_choice("param", param, &["m-i", "v0", "d-theta", "d-beta"]).into_pyerr(py)
    })?;
    let values = match (values, start, stop) {
        (Some(v), None, None) => v,
        (None, Some(a), Some(b)) => linspace(a, b, n),
        _ => {
            return Err(Failure::Param(ParamError::new(
                "values",
                f64::NAN,
                "give either `values` or both `start` and `stop`",
            ))
            .into_pyerr(py))
        }
    };
    let counter = RunCounter::new(progress, values.len());
    let r = detached(py, || {
        let mut cs = load_chain(s, self::method(method, verlet_fraction)?)?;
        if p != SweepParam::InPlane {
            cs.case.separation.d_theta = cs.case.deployment.initial.theta;
        }
        let os =
            run(&cs.case, p, &values, &|| counter.done()).map_err(|e| study_explained(&s.sc, e))?;
        Ok(outcomes_csv(p.column(), &values, &os))
    });
    counter.finish()?;
    table(py, r?)
}

/// The Monte Carlo settings of a chain scenario with the overrides.
fn mc_spec(
    s: &Scenario,
    cs: &ChainScenario,
    runs: Option<usize>,
    seed: Option<u64>,
) -> Result<MonteCarloSpec, Failure> {
    let mut spec = cs.monte_carlo.ok_or_else(|| {
        Failure::Other(format!(
            "{}: no [monte_carlo] section (runs, seed, distribution, V0_spread_m_per_s, d_theta_spread_deg, d_beta_spread_deg)",
            s.sc.path
        ))
    })?;
    if let Some(r) = runs {
        spec.runs = r;
    }
    if let Some(x) = seed {
        spec.seed = x;
    }
    spec.validate()?;
    Ok(spec)
}

/// The result of a Monte Carlo study.
#[pyclass(frozen, module = "tether_deploy", name = "MonteCarloResult")]
pub struct MonteCarloResult {
    runs: Py<Table>,
    mc: MonteCarlo,
    spec: MonteCarloSpec,
    name: String,
    wall_s: f64,
}

/// The percentiles of the reported quantities, as `<name>_monte_carlo.json` writes them
/// (app::commands::campaign::stage_outputs).
fn summary_json(mc: &MonteCarlo) -> serde_json::Value {
    let reported = mc.reported();
    let mut summary = serde_json::Map::new();
    for (j, (qname, unit)) in REPORTED.iter().enumerate() {
        let v: Vec<f64> = reported.iter().map(|r| r[j]).collect();
        let p = [5.0, 50.0, 95.0, 100.0].map(|q| percentile(&v, q));
        summary.insert(
            qname.to_string(),
            serde_json::json!({"unit": unit, "p5": p[0], "p50": p[1], "p95": p[2], "max": p[3]}),
        );
    }
    summary.insert("runs".into(), serde_json::json!(mc.runs.len()));
    summary.insert("failed_runs".into(), serde_json::json!(mc.failures()));
    serde_json::Value::Object(summary)
}

#[pymethods]
impl MonteCarloResult {
    /// One row per run (`<name>_monte_carlo.csv`): run, the sample (V0_m_per_s, d_theta_deg,
    /// d_beta_deg), the measures, and the error of a failed run (empty measures).
    #[getter]
    fn runs(&self, py: Python<'_>) -> Py<Table> {
        self.runs.clone_ref(py)
    }

    /// The percentiles (5, 50, 95 %, max) of |final l - L|, the final in-plane swing and the end point's
    /// position error, with the numbers of runs and failed runs (`<name>_monte_carlo.json`).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &summary_json(&self.mc))
    }

    /// The number of failed runs.
    #[getter]
    fn failures(&self) -> usize {
        self.mc.failures()
    }

    /// The seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.spec.seed
    }

    /// Wall-clock time of the study, s (a measurement).
    #[getter]
    fn wall_s(&self) -> f64 {
        self.wall_s
    }

    /// Write the files of `tether-deploy monte-carlo` (CSV, JSON, PNG: byte for byte the command line's)
    /// into `out` (default `out/<name>`); the paths written.
    #[pyo3(signature = (out = None))]
    fn write(&self, py: Python<'_>, out: Option<PathBuf>) -> PyResult<Vec<String>> {
        let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&self.name));
        detached(py, || {
            let mut files = FileSet::new();
            campaign::stage_outputs(
                &mut files,
                &self.name,
                &self.spec,
                self.mc.runs.iter().cloned().map(Ok),
                &dir,
                &dir,
            )?;
            Ok(files
                .publish()?
                .iter()
                .map(|p| p.display().to_string())
                .collect())
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "MonteCarloResult({:?}: {} runs, seed {}, {} failed)",
            self.name,
            self.mc.runs.len(),
            self.spec.seed,
            self.mc.failures()
        )
    }
}

/// The Monte Carlo of the separation errors of a chain scenario with a `[monte_carlo]` section
/// (`tether-deploy monte-carlo`): run i draws its sample from stream i of the seeded generator, so the
/// results are the command line's on any number of threads. `runs` and `seed` override the scenario's.
#[pyfunction]
#[pyo3(signature = (scenario, runs = None, seed = None, method = None, verlet_fraction = None, progress = None))]
pub fn monte_carlo(
    py: Python<'_>,
    scenario: ScenarioArg<'_>,
    runs: Option<usize>,
    seed: Option<u64>,
    method: Option<&str>,
    verlet_fraction: Option<f64>,
    progress: Option<Py<PyAny>>,
) -> PyResult<MonteCarloResult> {
    let s = scenario.get(py)?;
    let s = s.get();
    let prepared = (|| {
        let cs = load_chain(s, self::method(method, verlet_fraction)?)?;
        let spec = mc_spec(s, &cs, runs, seed)?;
        Ok((cs, spec))
    })();
    let (cs, spec) = prepared.map_err(|e: Failure| e.into_pyerr(py))?;
    let counter = RunCounter::new(progress, spec.runs);
    let r = detached(py, || {
        let t0 = std::time::Instant::now();
        let mc = monte_carlo_runs(&cs.case, &spec, 0..spec.runs, &|| counter.done())
            .map_err(|e| study_explained(&s.sc, e))?;
        let wall = t0.elapsed().as_secs_f64();
        let csv = monte_carlo_csv(&mc);
        Ok((mc, spec, wall, parse_csv(csv).map_err(Failure::Other)?))
    });
    counter.finish()?;
    let (mc, spec, wall_s, csv) = r?;
    Ok(MonteCarloResult {
        runs: Table::from_csv(py, csv)?,
        mc,
        spec,
        name: s.sc.name.clone(),
        wall_s,
    })
}

/// Shard `k` of `n` of the scenario's Monte Carlo campaign (`tether-deploy monte-carlo --shard K/N`):
/// runs [k runs / n, (k + 1) runs / n), written as the shard file for `merge` into `out` (default
/// `out/<name>`); a complete shard file of the same campaign already there is kept and nothing is run.
/// Returns the command line's message.
#[pyfunction]
#[pyo3(signature = (scenario, k, n, out = None, runs = None, seed = None, method = None, verlet_fraction = None, progress = None))]
#[allow(clippy::too_many_arguments)]
pub fn monte_carlo_shard(
    py: Python<'_>,
    scenario: ScenarioArg<'_>,
    k: usize,
    n: usize,
    out: Option<PathBuf>,
    runs: Option<usize>,
    seed: Option<u64>,
    method: Option<&str>,
    verlet_fraction: Option<f64>,
    progress: Option<Py<PyAny>>,
) -> PyResult<String> {
    use campaign::{shard_complete, stage_shard, ShardHeader};
    let s = scenario.get(py)?;
    let s = s.get();
    if n == 0 || k >= n {
        return Err(Failure::Param(ParamError::new(
            "shard",
            k as f64,
            format!("shard k of n needs 0 <= k < n (n = {n})"),
        ))
        .into_pyerr(py));
    }
    let shard = Shard { k, n };
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&s.sc.name));
    let prepared = (|| {
        let cs = load_chain(s, self::method(method, verlet_fraction)?)?;
        let spec = mc_spec(s, &cs, runs, seed)?;
        Ok((cs, spec))
    })();
    let (cs, spec) = prepared.map_err(|e: Failure| e.into_pyerr(py))?;
    let range = shard.range(spec.runs);
    let counter = RunCounter::new(progress, range.len());
    // as app::commands::studies::monte_carlo_command with a shard
    let r = detached(py, || {
        let camp = campaign::campaign(
            &s.sc.name,
            s.text.as_bytes(),
            &spec,
            &cs.case.spec.method.label(),
        );
        if shard_complete(&dir, &camp, shard) {
            return Ok(format!(
                "shard {}/{} of `{}` (runs {}..{}) is already complete in {}\n",
                k,
                n,
                s.sc.name,
                range.start,
                range.end,
                dir.display()
            ));
        }
        let t0 = std::time::Instant::now();
        let mc = monte_carlo_runs(&cs.case, &spec, range.clone(), &|| counter.done())
            .map_err(|e| study_explained(&s.sc, e))?;
        let wall = t0.elapsed().as_secs_f64();
        let header = ShardHeader {
            campaign: camp,
            shard: k,
            shards: n,
            first: range.start,
            end: range.end,
        };
        let mut files = FileSet::new();
        let f = stage_shard(&mut files, &dir, &header, &mc.runs)?;
        files.publish()?;
        Ok(format!(
            "shard {}/{} of `{}`: runs {}..{} ({} failed) in {:.1} s on {} threads; {}\n",
            k,
            n,
            s.sc.name,
            range.start,
            range.end,
            mc.failures(),
            wall,
            rayon::current_num_threads(),
            f.display()
        ))
    });
    counter.finish()?;
    r
}

/// Merge the shard files of a Monte Carlo campaign found in `dirs` (`tether-deploy merge`): checks that
/// they are one campaign covering its runs exactly once and writes the single-run CSV, JSON and PNG into
/// `out` (default: the first folder). Returns the command line's message.
#[pyfunction]
#[pyo3(signature = (dirs, out = None))]
pub fn merge(py: Python<'_>, dirs: Vec<PathBuf>, out: Option<PathBuf>) -> PyResult<String> {
    let Some(first) = dirs.first().cloned() else {
        return Err(
            Failure::Param(ParamError::new("dirs", 0.0, "give at least one folder")).into_pyerr(py),
        );
    };
    let out = out.unwrap_or(first);
    detached(py, || {
        let mut files = FileSet::new();
        let text = campaign::merge(&mut files, &dirs, &out)?;
        files.publish()?;
        Ok(text)
    })
}

/// The code version written into shard files (crate version and git commit).
#[pyfunction]
pub fn code_version() -> String {
    campaign::code_version()
}
