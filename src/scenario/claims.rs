//! The paper's claims on the design tools and on the studies of the chain model (claims files,
//! `paper-cases/claims/*.toml`): like a scenario's `[[paper]]` table, each claim names a [`super::Quantity`],
//! the paper's value or bound, its source, a tolerance and the reason for it; the application layer
//! computes our value and the verdict.

use super::quantity::QuantityKind;
use super::schema::PaperValue;
use super::{check_paper_value, ScenarioError};
use serde::Deserialize;
use std::path::Path;

/// A claims file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClaimsFile {
    /// Title for the report.
    pub title: String,
    /// What the claims are about; the kind of their quantities: "design" or "study".
    pub kind: ClaimsKind,
    /// Longer description.
    #[serde(default)]
    pub description: String,
    /// The scenario files (in the cases folder) the claims are computed on: for the design tools, the
    /// law (24) case and the relay case.
    #[serde(default)]
    pub cases: Vec<String>,
    /// The claims.
    #[serde(default)]
    pub paper: Vec<PaperValue>,
}

/// What a claims file is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ClaimsKind {
    /// The design tools: stability of law (24), the relay boundary-value problem.
    Design,
    /// The studies of the chain model: sweeps and convergence.
    Study,
}

/// A loaded, checked claims file.
#[derive(Debug, Clone)]
pub struct Claims {
    /// Path as given.
    pub path: String,
    /// The file.
    pub file: ClaimsFile,
}

impl Claims {
    /// Read, parse and check a claims file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = super::read_text(path)?;
        Self::parse(&path.display().to_string(), &text)
    }

    /// Parse and check claims text; `path` is used in messages.
    pub fn parse(path: &str, text: &str) -> Result<Self, ScenarioError> {
        let perr = |message: String| ScenarioError::Parse {
            path: path.to_string(),
            message,
        };
        let file: ClaimsFile = super::parse_toml(path, text)?;
        let kind = match file.kind {
            ClaimsKind::Design => QuantityKind::Design,
            ClaimsKind::Study => QuantityKind::Study,
        };
        for (i, pv) in file.paper.iter().enumerate() {
            if pv.quantity.kind() != kind {
                return Err(perr(format!(
                    "paper[{i}].quantity = `{}` is not a quantity of a {:?} claims file",
                    pv.quantity.name(),
                    file.kind
                )));
            }
            check_paper_value(pv, &format!("paper[{i}]")).map_err(perr)?;
        }
        Ok(Self {
            path: path.to_string(),
            file,
        })
    }
}
