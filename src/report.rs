//! The validation report: every number the paper reports for a case beside ours, with the difference, the
//! tolerance and its reason, a verdict and the discrepancy entry; and the sensitivity of each of our numbers
//! to the assumptions the paper does not state.
//!
//! Sensitivities are measured by re-running the scenario with one key of the file changed (a
//! [`Perturbation`]), so they apply to any scenario, not only the paper's.

use crate::cases::{CaseError, NominalResult};
use crate::scenario::{PaperValue, Scenario, ScenarioKind};
use std::collections::BTreeMap;
use std::fmt::Write;

/// A change of one scenario key, for the sensitivity tables.
pub struct Perturbation {
    /// What is changed, in words.
    pub label: &'static str,
    /// Edit the parsed TOML; return false when the key does not apply to this scenario.
    pub apply: fn(&mut toml::Table) -> bool,
}

fn get_f(t: &toml::Table, sec: &str, key: &str) -> Option<f64> {
    t.get(sec)?
        .as_table()?
        .get(key)
        .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
}
fn set_f(t: &mut toml::Table, sec: &str, key: &str, v: f64) -> bool {
    let s = t
        .entry(sec.to_string())
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    match s.as_table_mut() {
        Some(tab) => {
            tab.insert(key.to_string(), toml::Value::Float(v));
            true
        }
        None => false,
    }
}
fn is_kind(t: &toml::Table, kind: &str) -> bool {
    t.get("law")
        .and_then(|l| l.get("kind"))
        .and_then(|k| k.as_str())
        == Some(kind)
}

/// The perturbations reported for nominal scenarios.
pub const PERTURBATIONS: &[Perturbation] = &[
    Perturbation {
        label: "initial length L0 = 1 m (ours 0.01 m)",
        apply: |t| set_f(t, "initial", "L0_m", 1.0),
    },
    Perturbation {
        label: "initial length L0 = 0.1 m",
        apply: |t| set_f(t, "initial", "L0_m", 0.1),
    },
    Perturbation {
        label: "Earth radius 6378.137 km (equatorial; ours 6371 km)",
        apply: |t| set_f(t, "orbit", "earth_radius_km", 6378.137),
    },
    Perturbation {
        label: "K = 398600 km^3/s^2 (ours 398600.4418)",
        apply: |t| set_f(t, "orbit", "mu_km3_per_s2", 398600.0),
    },
    Perturbation {
        label: "solver rtol = 1e-8 (ours 1e-10)",
        apply: |t| set_f(t, "solver", "rtol", 1e-8),
    },
    Perturbation {
        label: "relay: t_n + 10 s",
        apply: |t| {
            is_kind(t, "relay27")
                && get_f(t, "law", "t_n_s").is_some_and(|v| set_f(t, "law", "t_n_s", v + 10.0))
        },
    },
    Perturbation {
        label: "relay: F_max + 1 %",
        apply: |t| {
            is_kind(t, "relay27")
                && get_f(t, "law", "F_max_N").is_some_and(|v| set_f(t, "law", "F_max_N", v * 1.01))
        },
    },
    Perturbation {
        label: "relay: F_min + 10 %",
        apply: |t| {
            is_kind(t, "relay27")
                && get_f(t, "law", "F_min_N").is_some_and(|v| set_f(t, "law", "F_min_N", v * 1.1))
        },
    },
    Perturbation {
        label: "law (24): no lower limit F_min (tension may fall below it)",
        apply: |t| {
            is_kind(t, "law24")
                && t.get_mut("law")
                    .and_then(|l| l.as_table_mut())
                    .is_some_and(|l| l.remove("F_min_N").is_some())
        },
    },
    Perturbation {
        label: "law (24): separation rate 3 m/s (ours 2.5)",
        apply: |t| is_kind(t, "law24") && set_f(t, "initial", "V0_m_per_s", 3.0),
    },
];

/// Our quantities for a nominal scenario's text.
pub fn nominal_quantities(
    path: &str,
    text: &str,
) -> Result<BTreeMap<&'static str, f64>, CaseError> {
    let sc = Scenario::parse(path, text)?;
    let ns = sc.nominal()?;
    let r = NominalResult::run(&ns)?;
    Ok(r.quantities)
}

/// One row of the paper-versus-ours table.
pub struct Row<'a> {
    /// The paper's value with its metadata.
    pub paper: &'a PaperValue,
    /// Ours, if computed.
    pub ours: Option<f64>,
}

impl Row<'_> {
    /// Does ours agree within the tolerance?
    pub fn agrees(&self) -> Option<bool> {
        self.ours
            .map(|o| (o - self.paper.value).abs() <= self.paper.tolerance)
    }
}

fn fmt(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e4 || v.abs() < 1e-3 {
        format!("{v:.4e}")
    } else {
        format!("{:.4}", v)
    }
}

/// Markdown section for one scenario: the paper-versus-ours table and the sensitivity table.
pub fn scenario_section(
    sc: &Scenario,
    text: &str,
    ours: &BTreeMap<&'static str, f64>,
    with_sensitivity: bool,
) -> Result<String, CaseError> {
    let mut s = String::new();
    let _ = writeln!(s, "## {}\n", sc.file.title);
    let _ = writeln!(
        s,
        "Scenario: `paper-cases/{}.toml`. {}\n",
        sc.name,
        sc.file.description.replace('\n', " ").trim()
    );
    if !sc.file.paper.is_empty() {
        let _ = writeln!(s, "| quantity | paper | ours | ours - paper | tolerance | verdict | source | reason for the tolerance |");
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
        for pv in &sc.file.paper {
            let row = Row {
                paper: pv,
                ours: ours.get(pv.quantity.as_str()).copied(),
            };
            let verdict = match (row.agrees(), &pv.discrepancy) {
                (Some(true), _) => "agrees".to_string(),
                (Some(false), Some(d)) => format!("**differs**: see ERRATA {d}"),
                (Some(false), None) => "**differs** (no entry yet)".to_string(),
                (None, _) => "not computed".to_string(),
            };
            let _ = writeln!(
                s,
                "| `{}` ({}) | {} | {} | {} | {} | {} | {} | {} |",
                pv.quantity,
                pv.unit,
                fmt(pv.value),
                row.ours.map_or("-".into(), fmt),
                row.ours.map_or("-".into(), |o| fmt(o - pv.value)),
                fmt(pv.tolerance),
                verdict,
                pv.source.replace('|', "/"),
                pv.reason.replace('|', "/"),
            );
        }
        s.push('\n');
    }
    if with_sensitivity && sc.file.kind == ScenarioKind::Nominal && !sc.file.paper.is_empty() {
        let base: toml::Table =
            toml::from_str(text).map_err(|e| crate::scenario::ScenarioError::Parse {
                path: sc.path.clone(),
                message: e.to_string(),
            })?;
        let names: Vec<&str> = sc.file.paper.iter().map(|p| p.quantity.as_str()).collect();
        let _ = writeln!(s, "Sensitivity of our values to assumptions the paper does not state (each row changes one key; entries are the changed value, then the change):\n");
        let _ = writeln!(
            s,
            "| change | {} |",
            names
                .iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(" | ")
        );
        let _ = writeln!(s, "|---|{}", "---|".repeat(names.len()));
        for pert in PERTURBATIONS {
            let mut t = base.clone();
            if !(pert.apply)(&mut t) {
                continue;
            }
            let txt = toml::to_string(&t).unwrap_or_default();
            let cells: Vec<String> = match nominal_quantities(&sc.path, &txt) {
                Ok(q) => names
                    .iter()
                    .map(|n| match (q.get(n), ours.get(n)) {
                        (Some(v), Some(o)) => format!("{} ({:+.3e})", fmt(*v), v - o),
                        (Some(v), None) => fmt(*v),
                        _ => "-".into(),
                    })
                    .collect(),
                Err(e) => vec![format!("run failed: {e}"); names.len()],
            };
            let _ = writeln!(s, "| {} | {} |", pert.label, cells.join(" | "));
        }
        s.push('\n');
    }
    Ok(s)
}
