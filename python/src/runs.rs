//! Runs of a scenario: the nominal program (with its comparison) and the chain model. The tables are the
//! command line's CSV files (the same library functions write them), the summaries its JSON files.

use crate::convert::json_text_to_py;
use crate::errors::{detached, run as run_failure, Failure};
use crate::progress::Progress;
use crate::scenario::{Scenario, ScenarioArg};
use crate::table::{parse_csv, Csv, Table};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use tether_deploy::app::io::FileSet;
use tether_deploy::scenario::ScenarioKind;

/// Output files: (file name, text), written together by `write`.
#[derive(Debug, Clone, Default)]
pub struct Outputs {
    files: Vec<(String, String)>,
}

impl Outputs {
    fn add(&mut self, name: String, text: &str) {
        self.files.push((name, text.to_string()));
    }

    /// Write every file into `dir` (all or none, as the command line does); the paths written.
    pub fn write(&self, dir: &std::path::Path) -> Result<Vec<String>, Failure> {
        let mut set = FileSet::new();
        for (name, text) in &self.files {
            set.add(&dir.join(name), text.as_bytes())?;
        }
        Ok(set
            .publish()?
            .iter()
            .map(|p| p.display().to_string())
            .collect())
    }
}

fn csv(text: String) -> Result<Csv, Failure> {
    parse_csv(text).map_err(Failure::Other)
}

fn out_dir(out: Option<PathBuf>, name: &str) -> PathBuf {
    out.unwrap_or_else(|| PathBuf::from("out").join(name))
}

/// The result of a nominal run.
#[pyclass(frozen, module = "tether_deploy", name = "NominalResult")]
pub struct NominalResult {
    series: Py<Table>,
    events: Py<Table>,
    comparison: Option<Py<Table>>,
    summary: String,
    name: String,
    outputs: Outputs,
}

struct NominalTexts {
    series: Csv,
    events: Csv,
    comparison: Option<Csv>,
    summary: String,
    name: String,
    outputs: Outputs,
}

/// The texts of `tether-deploy run` for a nominal scenario: series, events, comparison, summary.
struct NominalFiles {
    series: String,
    events: String,
    comparison: Option<String>,
    summary: String,
}

/// The run and the texts of its files, all in Rust (what the command line does before it writes them).
fn nominal_files(s: &Scenario) -> Result<NominalFiles, Failure> {
    use tether_deploy::app::nominal::{
        events_csv, output_times, series_csv, summary_json, NominalResult as R,
    };
    let sc = &s.sc;
    let ns = sc.nominal()?;
    let r = R::run(&ns)
        .map_err(|e| run_failure(tether_deploy::app::commands::explain_nominal(sc, e)))?;
    Ok(NominalFiles {
        series: series_csv(&r.program, &output_times(&r.program, ns.dt_out)),
        events: events_csv(&r.program),
        summary: summary_json(&r, &sc.file.title, &sc.path),
        comparison: r
            .comparison
            .as_ref()
            .map(|c| series_csv(c, &output_times(c, ns.dt_out))),
    })
}

fn nominal_texts(s: &Scenario) -> Result<NominalTexts, Failure> {
    let f = nominal_files(s)?;
    let name = s.sc.name.clone();
    // the files of `run` (app::nominal::stage_nominal), in its order
    let mut outputs = Outputs::default();
    outputs.add(format!("{name}.csv"), &f.series);
    outputs.add(format!("{name}_events.csv"), &f.events);
    outputs.add(format!("{name}_summary.json"), &f.summary);
    if let Some(c) = &f.comparison {
        outputs.add(format!("{name}_comparison.csv"), c);
    }
    Ok(NominalTexts {
        series: csv(f.series)?,
        events: csv(f.events)?,
        comparison: f.comparison.map(csv).transpose()?,
        summary: f.summary,
        name,
        outputs,
    })
}

/// A measurement for the binding's cost (python/bench/binding_cost.py): the wall-clock time, s, of each of
/// `repeats` nominal runs of `scenario` made in Rust alone (the run and the texts of its files, as the
/// command line makes them, without writing them), timed in Rust without the GIL.
#[pyfunction]
#[pyo3(name = "_rust_nominal_seconds")]
pub fn rust_nominal_seconds(
    py: Python<'_>,
    scenario: ScenarioArg<'_>,
    repeats: usize,
) -> PyResult<Vec<f64>> {
    let s = scenario.get(py)?;
    let sc = s.get();
    detached(py, || {
        let mut out = Vec::with_capacity(repeats);
        for _ in 0..repeats {
            let t0 = std::time::Instant::now();
            std::hint::black_box(nominal_files(sc)?);
            out.push(t0.elapsed().as_secs_f64());
        }
        Ok(out)
    })
}

/// Run a nominal scenario (also the nominal program of a chain scenario).
pub fn nominal(py: Python<'_>, s: &Bound<'_, Scenario>) -> PyResult<NominalResult> {
    let sc = s.get();
    let t = detached(py, || nominal_texts(sc))?;
    Ok(NominalResult {
        series: Table::from_csv(py, t.series)?,
        events: Table::from_csv(py, t.events)?,
        comparison: t.comparison.map(|c| Table::from_csv(py, c)).transpose()?,
        summary: t.summary,
        name: t.name,
        outputs: t.outputs,
    })
}

#[pymethods]
impl NominalResult {
    /// The time series (`<name>.csv` of `run`): t_s, L_m, V_m_per_s, theta_deg, ..., F_n_N, mode, the end
    /// bodies' positions relative to the centre of mass x1_m .. z2_m, work_J.
    #[getter]
    fn series(&self, py: Python<'_>) -> Py<Table> {
        self.series.clone_ref(py)
    }

    /// The law's switch events (`<name>_events.csv`).
    #[getter]
    fn events(&self, py: Python<'_>) -> Py<Table> {
        self.events.clone_ref(py)
    }

    /// The comparison run's time series (`<name>_comparison.csv`), or None.
    #[getter]
    fn comparison(&self, py: Python<'_>) -> Option<Py<Table>> {
        self.comparison.as_ref().map(|c| c.clone_ref(py))
    }

    /// The summary (`<name>_summary.json`) as a dict: end state, switches, extremes, rate limits, steps,
    /// quantities.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_text_to_py(py, &self.summary)
    }

    /// Our value of each quantity the paper reports (the summary's `quantities`): name -> value.
    #[getter]
    fn quantities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_text_to_py(py, &self.summary)?.get_item("quantities")
    }

    /// Write the files of `run` into `out` (default `out/<name>`); the paths written.
    #[pyo3(signature = (out = None))]
    fn write(&self, py: Python<'_>, out: Option<PathBuf>) -> PyResult<Vec<String>> {
        let dir = out_dir(out, &self.name);
        detached(py, || self.outputs.write(&dir))
    }

    fn __repr__(&self) -> String {
        format!(
            "NominalResult({:?}: {} samples{})",
            self.name,
            self.series.get().__len__(),
            if self.comparison.is_some() {
                ", with comparison"
            } else {
                ""
            }
        )
    }
}

/// The result of a chain run.
#[pyclass(frozen, module = "tether_deploy", name = "ChainResult")]
pub struct ChainResult {
    series: Py<Table>,
    insertions: Py<Table>,
    points: Py<Table>,
    summary: String,
    swing: (f64, f64),
    name: String,
    outputs: Outputs,
}

struct ChainTexts {
    series: Csv,
    insertions: Csv,
    points: Csv,
    summary: String,
    swing: (f64, f64),
    name: String,
    outputs: Outputs,
}

fn chain_texts(s: &Scenario, ideal: bool, progress: &mut Progress) -> Result<ChainTexts, Failure> {
    use tether_deploy::app::chain::{insertions_csv, points_csv, series_csv};
    use tether_deploy::chain::measures::{errors, swing};
    let sc = &s.sc;
    if sc.file.kind != ScenarioKind::Chain {
        return Err(Failure::Other(format!(
            "{}: a chain run needs a chain scenario (kind = \"chain\"), this one is {:?}",
            sc.path, sc.file.kind
        )));
    }
    let cs = sc.chain()?;
    let case = &cs.case;
    let sep = if ideal {
        case.ideal_separation()
    } else {
        case.separation
    };
    let mut t_last = (0.0, 0.0);
    let (prog, run) = case
        .run_with(&case.spec, &sep, |t, t_end| {
            t_last = (t, t_end);
            progress.report(t, t_end, false);
        })
        .map_err(|e| run_failure(tether_deploy::app::commands::explain_chain(sc, &e)))?;
    progress.report(t_last.1, t_last.1, true);
    let errs = errors(&case.spec, &prog, &run);
    let sw = swing(&run, case.spec.orbit.omega());
    // the summary of `run` (app::chain::stage_chain)
    let summary = serde_json::json!({
        "title": sc.file.title, "scenario": sc.path, "points_final": run.samples.last().map(|s| s.n),
        "insertions": run.insertions.len(), "mechanism_switches": run.switches.len(), "steps": run.steps,
        "errors": errs,
    });
    let summary = serde_json::to_string_pretty(&summary).unwrap_or_else(|_| "{}".into()) + "\n";
    let series = series_csv(&case.spec, &prog, &run);
    let insertions = insertions_csv(&run);
    let points = points_csv(&run);
    let name = sc.name.clone();
    let mut outputs = Outputs::default();
    outputs.add(format!("{name}_chain.csv"), &series);
    outputs.add(format!("{name}_insertions.csv"), &insertions);
    outputs.add(format!("{name}_points.csv"), &points);
    outputs.add(format!("{name}_chain_summary.json"), &summary);
    Ok(ChainTexts {
        series: csv(series)?,
        insertions: csv(insertions)?,
        points: csv(points)?,
        summary,
        swing: (
            sw.in_plane_rad.to_degrees(),
            sw.out_of_plane_rad.to_degrees(),
        ),
        name,
        outputs,
    })
}

/// Run a chain scenario.
pub fn chain(
    py: Python<'_>,
    s: &Bound<'_, Scenario>,
    progress: Option<Py<PyAny>>,
    ideal: bool,
) -> PyResult<ChainResult> {
    let sc = s.get();
    let mut p = Progress::new(progress);
    let t = detached(py, || chain_texts(sc, ideal, &mut p));
    p.finish()?;
    let t = t?;
    Ok(ChainResult {
        series: Table::from_csv(py, t.series)?,
        insertions: Table::from_csv(py, t.insertions)?,
        points: Table::from_csv(py, t.points)?,
        summary: t.summary,
        swing: t.swing,
        name: t.name,
        outputs: t.outputs,
    })
}

#[pymethods]
impl ChainResult {
    /// The time series (`<name>_chain.csv` of `run`): t_s, n_points, l_m, V_l_m_per_s, the nominal L and
    /// V, their differences, T0_N, mode, body 2 relative to body 1 (x21_m ..) and its nominal position,
    /// the centre of mass's altitude deviation and the energy balance.
    #[getter]
    fn series(&self, py: Python<'_>) -> Py<Table> {
        self.series.clone_ref(py)
    }

    /// The insertion log (`<name>_insertions.csv`).
    #[getter]
    fn insertions(&self, py: Python<'_>) -> Py<Table> {
        self.insertions.clone_ref(py)
    }

    /// The positions of all points at the decimated output times (`<name>_points.csv`), relative to
    /// body 1: one row per point and time.
    #[getter]
    fn points(&self, py: Python<'_>) -> Py<Table> {
        self.points.clone_ref(py)
    }

    /// The summary (`<name>_chain_summary.json`) as a dict: points, insertions, switches, steps, errors.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_text_to_py(py, &self.summary)
    }

    /// The paper's error measures against the nominal program (the summary's `errors`).
    #[getter]
    fn errors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_text_to_py(py, &self.summary)?.get_item("errors")
    }

    /// The libration amplitudes at the end, deg: {"in_plane_deg": .., "out_of_plane_deg": ..}.
    #[getter]
    fn swing<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("in_plane_deg", self.swing.0)?;
        d.set_item("out_of_plane_deg", self.swing.1)?;
        Ok(d)
    }

    /// Write the files of `run` into `out` (default `out/<name>`); the paths written.
    #[pyo3(signature = (out = None))]
    fn write(&self, py: Python<'_>, out: Option<PathBuf>) -> PyResult<Vec<String>> {
        let dir = out_dir(out, &self.name);
        detached(py, || self.outputs.write(&dir))
    }

    fn __repr__(&self) -> String {
        format!(
            "ChainResult({:?}: {} samples)",
            self.name,
            self.series.get().__len__()
        )
    }
}

/// The v_e curves of Fig. 3 (a `ve_curves` scenario): label -> (L_km, v_e/m2) arrays.
pub fn ve_curves<'py>(py: Python<'py>, s: &Bound<'py, Scenario>) -> PyResult<Bound<'py, PyDict>> {
    let sc = s.get();
    let curves = detached(py, || {
        tether_deploy::app::nominal::ve_curves(&sc.sc).map_err(|e| match e {
            tether_deploy::app::nominal::CaseError::Scenario(s) => Failure::Scenario(s),
            e => run_failure(e),
        })
    })?;
    let d = PyDict::new(py);
    for (label, pts) in curves {
        let l: Vec<f64> = pts.iter().map(|p| p.0).collect();
        let v: Vec<f64> = pts.iter().map(|p| p.1).collect();
        d.set_item(
            label,
            (
                numpy::PyArray1::from_vec(py, l),
                numpy::PyArray1::from_vec(py, v),
            ),
        )?;
    }
    Ok(d)
}

/// Run a nominal scenario: the program of its law (and its comparison run, if it has one).
#[pyfunction]
pub fn run_nominal(py: Python<'_>, scenario: ScenarioArg<'_>) -> PyResult<NominalResult> {
    let s = scenario.get(py)?;
    nominal(py, &s)
}

/// Run a chain scenario: the nominal program, then the chain model following it with the feedback (23).
#[pyfunction]
#[pyo3(signature = (scenario, progress = None, ideal_separation = false))]
pub fn run_chain(
    py: Python<'_>,
    scenario: ScenarioArg<'_>,
    progress: Option<Py<PyAny>>,
    ideal_separation: bool,
) -> PyResult<ChainResult> {
    let s = scenario.get(py)?;
    chain(py, &s, progress, ideal_separation)
}

/// Run a scenario of any kind, as `tether-deploy run` does.
#[pyfunction]
#[pyo3(signature = (scenario, progress = None))]
pub fn run<'py>(
    py: Python<'py>,
    scenario: ScenarioArg<'py>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let s = scenario.get(py)?;
    let kind = s.get().sc.file.kind;
    Ok(match kind {
        ScenarioKind::Nominal => Bound::new(py, nominal(py, &s)?)?.into_any(),
        ScenarioKind::Chain => Bound::new(py, chain(py, &s, progress, false)?)?.into_any(),
        ScenarioKind::VeCurves => ve_curves(py, &s)?.into_any(),
        ScenarioKind::Mission => mission(py, &s)?,
    })
}

/// A mission (`kind = "mission"`), as `tether-deploy run` flies it: a dict with `phases` (one dict per
/// phase: name, start and end time in s, whether its end event ended it, its design's parameters in SI,
/// the largest length error against its program in m) and, with a `[release]`, `release` (the command
/// line's `<name>_release.json` as a dict).
fn mission<'py>(py: Python<'py>, s: &Bound<'_, Scenario>) -> PyResult<Bound<'py, PyAny>> {
    let sc = &s.get().sc;
    let text = detached(py, || -> Result<String, Failure> {
        let ms = sc.mission()?;
        let mr = ms
            .mission
            .fly(|_| {})
            .map_err(|e| run_failure(format!("{}: {e}", sc.path)))?;
        let phases: Vec<serde_json::Value> = mr
            .phases
            .iter()
            .map(|p| {
                let design: serde_json::Map<String, serde_json::Value> = p
                    .design
                    .iter()
                    .map(|(n, v)| (n.to_string(), serde_json::json!(v)))
                    .collect();
                serde_json::json!({
                    "name": p.name, "t_start_s": p.t_start, "t_end_s": p.t_end,
                    "ended_by_event": p.by_event, "design": design,
                    "max_length_error_m": p.max_errors.0,
                })
            })
            .collect();
        let mut out = serde_json::json!({ "phases": phases });
        if let Some(rs) = &ms.release {
            let from = mr.phases.last().map_or(0, |p| p.samples.0);
            let r = tether_deploy::app::mission::release_capsule(
                &ms.mission.first.spec,
                &mr.run,
                from,
                rs,
            )
            .map_err(|e| run_failure(format!("{}: release: {e}", sc.path)))?;
            let rel: serde_json::Value =
                serde_json::from_str(&tether_deploy::app::mission::release_json(&r))
                    .map_err(|e| run_failure(e.to_string()))?;
            out["release"] = rel;
            if let Some(tc) = &rs.tether_cut {
                let c =
                    tether_deploy::app::mission::cut_tether(&ms.mission.first.spec, &mr, rs, tc)
                        .map_err(|e| run_failure(format!("{}: tether cut: {e}", sc.path)))?;
                out["tether_cut"] =
                    serde_json::from_str(&tether_deploy::app::mission::tether_cut_json(&c))
                        .map_err(|e| run_failure(e.to_string()))?;
            }
        }
        Ok(out.to_string())
    })?;
    json_text_to_py(py, &text)
}

/// The v_e curves of Fig. 3 for a `ve_curves` scenario: label -> (L_km, v_e / m2), the unrounded doubles
/// (the command line's CSV prints them with `{:.12e}`).
#[pyfunction]
#[pyo3(name = "ve_curves")]
pub fn ve_curves_fn<'py>(
    py: Python<'py>,
    scenario: ScenarioArg<'py>,
) -> PyResult<Bound<'py, PyDict>> {
    let s = scenario.get(py)?;
    ve_curves(py, &s)
}
