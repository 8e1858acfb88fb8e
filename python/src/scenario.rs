//! Scenarios from a file, a TOML string or a dict, validated as the command line validates them.

use crate::convert::{dict_to_toml, py_to_toml, table_to_py};
use crate::errors::{detached, Failure};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use tether_deploy::scenario::{Scenario as Sc, ScenarioError, ScenarioKind};

/// A validated scenario (module documentation of `tether_deploy`).
#[pyclass(frozen, module = "tether_deploy", name = "Scenario")]
pub struct Scenario {
    /// The parsed file.
    pub sc: Sc,
    /// Its TOML text (the file's bytes when it was read from a file).
    pub text: String,
}

/// Check the values of a parsed scenario as the command line does before it runs it.
fn validate(sc: &Sc) -> Result<(), ScenarioError> {
    match sc.file.kind {
        ScenarioKind::Nominal => sc.nominal().map(|_| ()),
        ScenarioKind::Chain => sc.chain().map(|_| ()),
        ScenarioKind::VeCurves => sc.ve_curves().map(|_| ()),
        ScenarioKind::Mission => sc.mission().map(|_| ()),
    }
}

fn parse(path: &str, text: String) -> Result<Scenario, Failure> {
    let sc = Sc::parse(path, &text)?;
    validate(&sc)?;
    Ok(Scenario { sc, text })
}

/// A scenario from a file path (str or os.PathLike).
pub fn load_path(py: Python<'_>, path: PathBuf) -> PyResult<Scenario> {
    detached(py, move || {
        let text = tether_deploy::scenario::read_text(&path)?;
        parse(&path.display().to_string(), text)
    })
}

/// A scenario or a path to one, as the functions of the module accept it.
#[derive(FromPyObject)]
pub enum ScenarioArg<'py> {
    /// A scenario.
    Scenario(Bound<'py, Scenario>),
    /// A path.
    Path(PathBuf),
}

impl<'py> ScenarioArg<'py> {
    /// The scenario (loaded and validated when a path was given).
    pub fn get(self, py: Python<'py>) -> PyResult<Bound<'py, Scenario>> {
        match self {
            ScenarioArg::Scenario(s) => Ok(s),
            ScenarioArg::Path(p) => Bound::new(py, load_path(py, p)?),
        }
    }
}

fn kind_name(k: ScenarioKind) -> &'static str {
    match k {
        ScenarioKind::Nominal => "nominal",
        ScenarioKind::Chain => "chain",
        ScenarioKind::VeCurves => "ve_curves",
        ScenarioKind::Mission => "mission",
    }
}

/// Set `value` at the dotted `key` of `table` (tables are created on the way; a table value is merged
/// into an existing table key by key); the error says what is wrong with the key.
fn set_key(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    let (head, rest) = match key.split_once('.') {
        Some((h, r)) => (h, Some(r)),
        None => (key, None),
    };
    if head.is_empty() {
        return Err("an empty section or key name (write \"section.key\")".into());
    }
    match rest {
        Some(r) => {
            let entry = table
                .entry(head.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            match entry {
                toml::Value::Table(t) => set_key(t, r, value),
                _ => Err(format!("`{head}` is a value, not a section")),
            }
        }
        None => {
            match (table.get_mut(head), value) {
                (Some(toml::Value::Table(old)), toml::Value::Table(new)) => {
                    for (k, v) in new {
                        set_key(old, &k, v)?;
                    }
                }
                (_, v) => {
                    table.insert(head.to_string(), v);
                }
            }
            Ok(())
        }
    }
}

#[pymethods]
impl Scenario {
    /// Read, parse and validate a scenario file (TOML, units in the keys).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        load_path(py, path)
    }

    /// Parse and validate a scenario from TOML text; `name` is used for messages and output names.
    #[staticmethod]
    #[pyo3(signature = (text, name = "scenario"))]
    fn from_toml(py: Python<'_>, text: String, name: &str) -> PyResult<Self> {
        let name = name.to_string();
        detached(py, move || parse(&name, text))
    }

    /// Build and validate a scenario from a dict of its sections (as the TOML file writes them, e.g.
    /// `{"kind": "nominal", "system": {"m1_kg": 20.0, ...}, ...}`).
    #[staticmethod]
    #[pyo3(signature = (sections, name = "scenario"))]
    fn from_dict(py: Python<'_>, sections: &Bound<'_, PyDict>, name: &str) -> PyResult<Self> {
        let table = dict_to_toml(sections, "")?;
        let text = toml::to_string(&table).map_err(|e| PyValueError::new_err(e.to_string()))?;
        let name = name.to_string();
        detached(py, move || parse(&name, text))
    }

    /// A copy with some values changed, by dotted key: `sc.with_values({"chain.segment_km": 10.0,
    /// "monte_carlo.runs": 20})`; validated again (same errors as a file).
    fn with_values(&self, py: Python<'_>, changes: &Bound<'_, PyDict>) -> PyResult<Self> {
        let mut table: toml::Table =
            toml::from_str(&self.text).map_err(|e| PyValueError::new_err(e.to_string()))?;
        for (k, v) in changes.iter() {
            let k: String = k
                .extract()
                .map_err(|_| PyTypeError::new_err("the keys of the changes are str"))?;
            set_key(&mut table, &k, py_to_toml(&v, &k)?)
                .map_err(|e| PyValueError::new_err(format!("`{k}`: {e}")))?;
        }
        let text = toml::to_string(&table).map_err(|e| PyValueError::new_err(e.to_string()))?;
        let path = self.sc.path.clone();
        detached(py, move || parse(&path, text))
    }

    /// The sections as written (a dict; defaults not filled in).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let table: toml::Table =
            toml::from_str(&self.text).map_err(|e| PyValueError::new_err(e.to_string()))?;
        table_to_py(py, &table)
    }

    /// The name (the file stem; output files are named after it).
    #[getter]
    fn name(&self) -> String {
        self.sc.name.clone()
    }

    /// The path as given (or the name given to a scenario from a string or a dict).
    #[getter]
    fn path(&self) -> String {
        self.sc.path.clone()
    }

    /// `"nominal"`, `"chain"` or `"ve_curves"`.
    #[getter]
    fn kind(&self) -> &'static str {
        kind_name(self.sc.file.kind)
    }

    /// The title.
    #[getter]
    fn title(&self) -> String {
        self.sc.file.title.clone()
    }

    /// The TOML text.
    #[getter]
    fn toml(&self) -> String {
        self.text.clone()
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario({:?}, kind={:?}, title={:?})",
            self.sc.path,
            kind_name(self.sc.file.kind),
            self.sc.file.title
        )
    }
}

/// Read, parse and validate a scenario file: the same as `Scenario.load(path)`.
#[pyfunction]
pub fn load(py: Python<'_>, path: PathBuf) -> PyResult<Scenario> {
    load_path(py, path)
}
