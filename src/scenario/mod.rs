//! The scenario layer: scenario files (TOML, units in the keys) -> validated, typed values of the core.
//!
//! Every key carries its unit (`m1_kg`, `rho_kg_per_km`, `altitude_km`, `F_min_N`, `theta0_deg`, ...) and is
//! converted to SI once, here. Unknown keys are rejected; choices (methods, quantities, distributions) are
//! typed enums checked when the file is parsed; every value is validated when the file is converted, and
//! an error names the key (as `section.key`), the value and the allowed range.
//!
//! - [`schema`]: the file as written (serde structures of every section);
//! - [`quantity`]: the quantities the paper reports, and the verdict of a comparison;
//! - [`nominal`]: a nominal scenario -> [`NominalScenario`] (a [`Deployment`] of the core, its comparison
//!   run, its outputs);
//! - [`chain`]: a chain scenario -> [`ChainScenario`] (a [`crate::chain::case::ChainCase`] of the core and
//!   its Monte Carlo settings);
//! - [`claims`]: the paper's claims on the design tools and the studies, and the study plan of
//!   `reproduce`.
//!
//! A scenario may carry the paper's reported values (`[[paper]]`), each with its source, a tolerance and
//! the reason for that tolerance; the application layer computes our value of each and the verdict.

pub mod chain;
pub mod claims;
pub mod controller;
pub mod environment;
pub mod hints;
pub mod limits;
pub mod mission;
pub mod nominal;
pub mod plan;
pub mod quantity;
pub mod schema;
pub mod ve;

pub use chain::{ChainScenario, MonteCarloSpec};
pub use nominal::{Comparison, NominalScenario, RelayCase};
pub use quantity::{Bound, Quantity, QuantityKind, Verdict};
pub use schema::{LawSection, PaperValue, ScenarioFile, ScenarioKind};

pub use crate::control::program::Deployment;
use crate::params::{Earth, Orbit, ParamError, SystemParams};
use std::path::Path;
use thiserror::Error;

/// An error in a scenario file, naming the key.
#[derive(Debug, Clone, Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario `{path}`: {reason}")]
    Read {
        /// Path.
        path: String,
        /// OS error.
        reason: String,
    },
    /// TOML syntax, unknown key, missing field or wrong type (the parser's message names the key).
    #[error("scenario `{path}`: {message}")]
    Parse {
        /// Path.
        path: String,
        /// The parser's message.
        message: String,
    },
    /// A value outside its allowed range.
    #[error("scenario `{path}`: {source}")]
    Value {
        /// Path.
        path: String,
        /// Which key and why.
        #[source]
        source: ParamError,
    },
}

/// A loaded scenario.
pub struct Scenario {
    /// File stem (used for output names).
    pub name: String,
    /// Path as given.
    pub path: String,
    /// The file's contents, parsed.
    pub file: ScenarioFile,
}

/// Map a [`ParamError`] to a [`ScenarioError`] of the file at `path`.
pub(crate) fn value_err(path: &str) -> impl Fn(ParamError) -> ScenarioError + '_ {
    move |source| ScenarioError::Value {
        path: path.to_string(),
        source,
    }
}

impl Scenario {
    /// Read and parse a scenario file (no validation of values yet).
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = read_text(path)?;
        Self::parse(&path.display().to_string(), &text)
    }

    /// Parse scenario text; `path` is used for messages and the name.
    pub fn parse(path: &str, text: &str) -> Result<Self, ScenarioError> {
        let file: ScenarioFile = parse_toml(path, text)?;
        let name = Path::new(path).file_stem().map_or_else(
            || "scenario".to_string(),
            |s| s.to_string_lossy().into_owned(),
        );
        let sc = Self {
            name,
            path: path.to_string(),
            file,
        };
        environment::check_kind(&sc.file).map_err(|m| sc.parse_err(m))?;
        sc.check_paper_values()?;
        controller::check_kind(&sc.file).map_err(|m| sc.parse_err(m))?;
        mission::check_kind(&sc.file).map_err(|m| sc.parse_err(m))?;
        Ok(sc)
    }

    pub(crate) fn parse_err(&self, message: String) -> ScenarioError {
        ScenarioError::Parse {
            path: self.path.clone(),
            message,
        }
    }

    fn check_paper_values(&self) -> Result<(), ScenarioError> {
        let kind = match self.file.kind {
            ScenarioKind::Chain | ScenarioKind::Mission => QuantityKind::Chain,
            _ => QuantityKind::Nominal,
        };
        for (i, pv) in self.file.paper.iter().enumerate() {
            if pv.quantity.kind() != kind {
                let known: Vec<&str> = Quantity::ALL
                    .iter()
                    .filter(|q| q.kind() == kind)
                    .map(|q| q.name())
                    .collect();
                return Err(self.parse_err(format!(
                    "paper[{i}].quantity = `{}` is not a quantity of a {:?} scenario; known: {}",
                    pv.quantity.name(),
                    self.file.kind,
                    known.join(", ")
                )));
            }
            check_paper_value(pv, &format!("paper[{i}]")).map_err(|m| self.parse_err(m))?;
        }
        Ok(())
    }

    /// The system of `[system]`, validated.
    pub fn system(&self) -> Result<SystemParams, ScenarioError> {
        use limits::*;
        let s = &self.file.system;
        let ve = value_err(&self.path);
        check("system.m1_kg", s.m1_kg, MASS_KG, "1 g to 10,000 t").map_err(&ve)?;
        check("system.m2_kg", s.m2_kg, MASS_KG, "1 g to 10,000 t").map_err(&ve)?;
        check(
            "system.rho_kg_per_km",
            s.rho_kg_per_km,
            RHO_KG_PER_KM,
            "0 (weightless) to a steel cable",
        )
        .map_err(&ve)?;
        SystemParams::new(s.m1_kg, s.m2_kg, s.rho_kg_per_km * 1e-3).map_err(ve)
    }

    /// The orbit of `[orbit]`, validated.
    pub fn orbit(&self) -> Result<Orbit, ScenarioError> {
        use limits::*;
        let o = &self.file.orbit;
        let ve = value_err(&self.path);
        check(
            "orbit.mu_km3_per_s2",
            o.mu_km3_per_s2,
            MU_KM3_PER_S2,
            "a small moon to beyond Jupiter",
        )
        .map_err(&ve)?;
        check(
            "orbit.earth_radius_km",
            o.earth_radius_km,
            RADIUS_KM,
            "a central body's radius",
        )
        .map_err(&ve)?;
        check(
            "orbit.altitude_km",
            o.altitude_km,
            ALTITUDE_KM,
            "above the surface",
        )
        .map_err(&ve)?;
        let earth = Earth::new(o.mu_km3_per_s2 * 1e9, o.earth_radius_km * 1e3).map_err(&ve)?;
        Orbit::circular(earth, o.altitude_km * 1e3).map_err(ve)
    }

    pub(crate) fn missing(&self, section: &str, when: &str) -> ScenarioError {
        self.parse_err(format!(
            "missing section `[{section}]`, required when kind = \"{when}\""
        ))
    }
}

/// Read a text file; bytes that are not UTF-8 are an error that gives the line, the column and the byte
/// offset of the first of them.
pub fn read_text(path: &Path) -> Result<String, ScenarioError> {
    let p = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| ScenarioError::Read {
        path: p.clone(),
        reason: e.to_string(),
    })?;
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let head = &e.as_bytes()[..at];
        let line = head.iter().filter(|b| **b == b'\n').count() + 1;
        let col = at - head.iter().rposition(|b| *b == b'\n').map_or(0, |i| i + 1) + 1;
        ScenarioError::Read {
            path: p,
            reason: format!(
                "not UTF-8 text: invalid byte at line {line}, column {col} (byte {at})"
            ),
        }
    })
}

/// Parse TOML text into `T`; an error names the key path as the file writes it (`chain.method`,
/// `paper[2].bound`), with the parser's message (line, column, the offending text).
pub fn parse_toml<T: serde::de::DeserializeOwned>(
    path: &str,
    text: &str,
) -> Result<T, ScenarioError> {
    let perr = |message: String| ScenarioError::Parse {
        path: path.to_string(),
        message,
    };
    let de = toml::Deserializer::parse(text).map_err(|e| perr(e.to_string()))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let key = e.path().to_string();
        let inner = e.into_inner().to_string();
        if key.is_empty() || key == "." {
            perr(inner)
        } else {
            perr(format!("`{key}`: {inner}"))
        }
    })
}

/// Checks of one paper value that do not depend on the scenario (`key` is its place, e.g. `paper[2]`):
/// the unit is the quantity's, the value and tolerance are finite (tolerance >= 0), a "between" bound has
/// its `upper` above `value` and only it has one.
pub(crate) fn check_paper_value(pv: &PaperValue, key: &str) -> Result<(), String> {
    if pv.unit != pv.quantity.unit() {
        return Err(format!(
            "{key}.unit = `{}`: the unit of `{}` is `{}`",
            pv.unit,
            pv.quantity.name(),
            pv.quantity.unit()
        ));
    }
    if !pv.value.is_finite() {
        return Err(format!("{key}.value = {}: must be finite", pv.value));
    }
    if !(pv.tolerance.is_finite() && pv.tolerance >= 0.0) {
        return Err(format!(
            "{key}.tolerance = {}: must be finite and >= 0",
            pv.tolerance
        ));
    }
    match (pv.bound, pv.upper) {
        (Bound::Between, Some(u)) if u.is_finite() && u >= pv.value => Ok(()),
        (Bound::Between, Some(u)) => Err(format!(
            "{key}.upper = {u}: must be finite and >= value = {}",
            pv.value
        )),
        (Bound::Between, None) => Err(format!("{key}: bound = \"between\" needs `upper`")),
        (_, Some(u)) => Err(format!(
            "{key}.upper = {u}: only a bound = \"between\" has an upper end"
        )),
        (_, None) => Ok(()),
    }
}
