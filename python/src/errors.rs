//! The errors of the library as the Python exceptions of `tether_deploy.errors` (pure Python, so that
//! they can inherit from two bases): every message is the command line's (`error: ...` without the
//! prefix and the trailing newline), and a value error carries the key, the value and the allowed range as attributes.

use pyo3::prelude::*;
use pyo3::types::PyDict;
use tether_deploy::params::ParamError;
use tether_deploy::scenario::ScenarioError;

/// A failure computed without the GIL, turned into a Python exception once it is held again.
#[derive(Debug)]
pub enum Failure {
    /// A scenario that cannot be read, parsed or validated.
    Scenario(ScenarioError),
    /// A setting or an argument out of range.
    Param(ParamError),
    /// A run failed (message with the hint the command line gives), with the study's variant.
    Run {
        /// The message.
        message: String,
        /// The variant of a study's run.
        variant: Option<String>,
    },
    /// A design tool found no answer.
    Design(String),
    /// Anything else (files, campaigns): a `TetherError`.
    Other(String),
    /// A Python exception (from a progress callback).
    Python(PyErr),
}

impl From<ScenarioError> for Failure {
    fn from(e: ScenarioError) -> Self {
        Failure::Scenario(e)
    }
}

impl From<ParamError> for Failure {
    fn from(e: ParamError) -> Self {
        Failure::Param(e)
    }
}

impl From<tether_deploy::app::io::WriteError> for Failure {
    fn from(e: tether_deploy::app::io::WriteError) -> Self {
        Failure::Other(e.to_string())
    }
}

impl From<PyErr> for Failure {
    fn from(e: PyErr) -> Self {
        Failure::Python(e)
    }
}

impl From<tether_deploy::app::AnyError> for Failure {
    /// The library's boxed errors: the typed ones keep their type, the rest are a `TetherError`.
    fn from(e: tether_deploy::app::AnyError) -> Self {
        let e = match e.downcast::<ScenarioError>() {
            Ok(s) => return Failure::Scenario(*s),
            Err(e) => e,
        };
        let e = match e.downcast::<ParamError>() {
            Ok(p) => return Failure::Param(*p),
            Err(e) => e,
        };
        let e = match e.downcast::<tether_deploy::app::studies::StudyError>() {
            Ok(s) => return study(*s),
            Err(e) => e,
        };
        Failure::Other(e.to_string())
    }
}

/// A study's error: a setting out of range, or one of its runs failed.
pub fn study(e: tether_deploy::app::studies::StudyError) -> Failure {
    use tether_deploy::app::studies::StudyError;
    match e {
        StudyError::Param(p) => Failure::Param(p),
        StudyError::Run { ref variant, .. } => Failure::Run {
            variant: Some(variant.clone()),
            message: e.to_string(),
        },
        StudyError::Io { .. } => Failure::Other(e.to_string()),
    }
}

/// A study's error with the hint of the command line when one of its runs failed.
pub fn study_explained(
    sc: &tether_deploy::scenario::Scenario,
    e: tether_deploy::app::studies::StudyError,
) -> Failure {
    use tether_deploy::app::studies::StudyError;
    match e {
        StudyError::Run { variant, source } => Failure::Run {
            message: format!(
                "run `{variant}` failed: {}",
                tether_deploy::app::commands::explain_chain(sc, &source)
            ),
            variant: Some(variant),
        },
        e => study(e),
    }
}

/// A run's failure with its message.
pub fn run(message: impl std::fmt::Display) -> Failure {
    Failure::Run {
        message: message.to_string(),
        variant: None,
    }
}

/// The key path a parse message of the scenario layer names: `` `chain.method`: ... `` gives
/// `chain.method` (and `` `system`: unknown field `m3_kg` `` or ``missing field `m2_kg` `` gives
/// `system.m3_kg`, `system.m2_kg`; `` `system.m3_kg`: unknown field `m3_kg` `` gives `system.m3_kg`); a
/// section chosen by its `kind` (`[law]`) is named as a whole: a wrong type in it gives `law`; `paper[0].unit = ...` gives `paper[0].unit`; ``missing section
/// `[law]` `` gives `law`. None when the message names no key (a TOML syntax error).
pub fn parse_key(message: &str) -> Option<String> {
    let field_in = |rest: &str| {
        for marker in ["unknown field `", "missing field `"] {
            if let Some(i) = rest.find(marker) {
                let tail = &rest[i + marker.len()..];
                return tail.find('`').map(|j| tail[..j].to_string());
            }
        }
        None
    };
    if let Some(rest) = message.strip_prefix('`') {
        let end = rest.find("`: ")?;
        let key = &rest[..end];
        // the path may already end with the field (`system.m3_kg`: ... unknown field `m3_kg`)
        return Some(match field_in(&rest[end + 3..]) {
            Some(f) if key != f && !key.ends_with(&format!(".{f}")) => format!("{key}.{f}"),
            _ => key.to_string(),
        });
    }
    if let Some(rest) = message.strip_prefix("missing section `[") {
        return rest.find("]`").map(|j| rest[..j].to_string());
    }
    if let Some(f) = field_in(message) {
        // at the top level of the file, serde names the field only
        if message.starts_with("unknown field `") || message.starts_with("missing field `") {
            return Some(f);
        }
    }
    // `paper[0].unit = ...`, `paper[0]: ...`: a key path of the checks of the scenario layer
    let head: String = message
        .chars()
        .take_while(|c| c.is_ascii_alphanumeric() || "_.[]".contains(*c))
        .collect();
    let after = &message[head.len()..];
    if !head.is_empty()
        && (head.contains('.') || head.contains('['))
        && (after.starts_with(" = ") || after.starts_with(": "))
    {
        return Some(head);
    }
    None
}

fn exception(py: Python<'_>, class: &str, message: String, kw: &Bound<'_, PyDict>) -> PyErr {
    // the TOML parser's messages end with a newline (the command line prints it as is)
    let message = message.trim_end().to_string();
    let made = py
        .import("tether_deploy.errors")
        .and_then(|m| m.getattr(class))
        .and_then(|c| c.call((message.clone(),), Some(kw)));
    match made {
        Ok(v) => PyErr::from_value(v),
        Err(e) => e,
    }
}

fn set(kw: &Bound<'_, PyDict>, k: &str, v: impl for<'py> IntoPyObject<'py>) {
    // setting a str, float or None in a fresh dict does not fail
    let _ = kw.set_item(k, v);
}

impl Failure {
    /// The Python exception.
    pub fn into_pyerr(self, py: Python<'_>) -> PyErr {
        let kw = PyDict::new(py);
        match self {
            Failure::Scenario(e) => {
                let message = e.to_string();
                match &e {
                    ScenarioError::Read { path, .. } => {
                        set(&kw, "path", path.as_str());
                        set(&kw, "kind", "read");
                    }
                    ScenarioError::Parse { path, message } => {
                        set(&kw, "path", path.as_str());
                        set(&kw, "kind", "parse");
                        set(&kw, "key", parse_key(message));
                    }
                    ScenarioError::Value { path, source } => {
                        set(&kw, "path", path.as_str());
                        set(&kw, "kind", "value");
                        set(&kw, "key", source.field.as_str());
                        set(&kw, "value", source.value);
                        set(&kw, "allowed", source.allowed.as_str());
                    }
                }
                exception(py, "ScenarioError", message, &kw)
            }
            Failure::Param(p) => {
                set(&kw, "key", p.field.as_str());
                set(&kw, "value", p.value);
                set(&kw, "allowed", p.allowed.as_str());
                exception(py, "InputError", p.to_string(), &kw)
            }
            Failure::Run { message, variant } => {
                set(&kw, "variant", variant);
                exception(py, "RunError", message, &kw)
            }
            Failure::Design(m) => exception(py, "DesignError", m, &kw),
            Failure::Other(m) => exception(py, "TetherError", m, &kw),
            Failure::Python(e) => e,
        }
    }
}

/// Run `f` without the GIL and turn its failure into the Python exception.
pub fn detached<T: Send>(
    py: Python<'_>,
    f: impl FnOnce() -> Result<T, Failure> + Send,
) -> PyResult<T> {
    py.detach(f).map_err(|e| e.into_pyerr(py))
}

/// An argument error (`InputError`) for a bad choice among names.
pub fn bad_choice(what: &str, got: &str, names: &[&str]) -> Failure {
    Failure::Param(ParamError::new(
        what,
        f64::NAN,
        format!("`{got}` is not one of: {}", names.join(", ")),
    ))
}
