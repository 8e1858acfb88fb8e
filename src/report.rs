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
        let (v, tol) = (self.paper.value, self.paper.tolerance);
        self.ours.map(|o| match self.paper.bound.as_deref() {
            Some("at_most") => o <= v + tol,
            Some("at_least") => o >= v - tol,
            _ => (o - v).abs() <= tol,
        })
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
                match pv.bound.as_deref() {
                    Some("at_most") => format!("<= {}", fmt(pv.value)),
                    Some("at_least") => format!(">= {}", fmt(pv.value)),
                    _ => fmt(pv.value),
                },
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

/// The design section's markdown, the stability maps and the relay family (F_max, t_n, end time).
pub type DesignSection = (
    String,
    Vec<crate::design::stability::StabilityMap>,
    Vec<(f64, f64, f64)>,
);

/// Markdown section on the design tools for the paper's system: a*, b*, the eigenvalues at the paper's
/// a = b = 4, and the relay boundary-value problem for F_min beside the paper's F_max, t_n and end time.
/// Also returns the data of the two design figures: the stability maps and the relay family
/// (F_max, t_n, end time).
pub fn design_section(
    model: &crate::nominal::NominalModel,
    initial: &crate::nominal::NominalState,
    l_end: f64,
    relay_f_min: f64,
    paper_relay: (f64, f64, f64),
) -> Result<DesignSection, Box<dyn std::error::Error>> {
    use crate::design::relay::RelayProblem;
    use crate::design::stability::{
        b_star, eigenvalues, stability_map, EndStateLaw, Equilibrium, VeInLaw,
    };
    let mut s =
        String::from("## Design tools (issue 4)\n\n### Stability of the end state of law (24)\n\n");
    let _ = writeln!(
        s,
        "Linearisation of (20)-(22) with (24) about theta = 0 (theta = pi gives the same eigenvalues), by automatic \
         differentiation; checked against the closed-form characteristic polynomial in `tests/val_stability.rs`, \
         where the paper's four propositions are tested over random parameters. Paper's system, L_end = {:.0} km.\n",
        l_end * 1e-3
    );
    let _ = writeln!(s, "| quantity | paper | ours, v_e(L) in (24) as printed | ours, v_e(L_end) in (24) | verdict |");
    let _ = writeln!(s, "|---|---|---|---|---|");
    let mut maps = Vec::new();
    let mut cells = Vec::new();
    for ve in [VeInLaw::Variable, VeInLaw::FrozenAtEnd] {
        let m = stability_map(model, l_end, ve, 12.0, 60)?;
        let bs = b_star(model, 4.0, l_end, ve, Equilibrium::ThetaZero)?;
        let ev = eigenvalues(
            model,
            &EndStateLaw::new(model, 4.0, 4.0, l_end, ve)?,
            Equilibrium::ThetaZero,
        );
        cells.push((m.a_star, bs, ev));
        maps.push(m);
    }
    let weightless = crate::nominal::NominalModel::new(
        crate::params::SystemParams::new(1e9, model.sys.m2(), 0.0)?,
        model.orbit,
    );
    let a_lim = crate::design::stability::a_star(
        &weightless,
        l_end,
        VeInLaw::Variable,
        Equilibrium::ThetaZero,
    )?;
    let _ = writeln!(
        s,
        "| a* in the weightless, massive-base limit | 3 | {a_lim:.6} | {a_lim:.6} | agrees |"
    );
    let _ = writeln!(
        s,
        "| a* for the paper's system | 0 < a* < 3 | {:.6} | {:.6} | **differs** as printed: a* = 3 for every system; the v_e(L_end) reading gives a* < 3 here (ERRATA E11) |",
        cells[0].0, cells[1].0
    );
    let _ = writeln!(
        s,
        "| b*(a = 4) | 0 < b* < 4 (b = 4 > b* is required) | {:.6} | {:.6} | agrees |",
        cells[0].1, cells[1].1
    );
    let evs = |ev: &Vec<nalgebra::Complex<f64>>| {
        ev.iter()
            .map(|l| format!("{:.4}{:+.4}i", l.re, l.im))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let _ = writeln!(
        s,
        "| eigenvalues / Omega at a = b = 4 | - | {} | {} | - |\n",
        evs(&cells[0].2),
        evs(&cells[1].2)
    );

    let p = RelayProblem::new(*model, *initial, relay_f_min, l_end, 20000.0, 1e-10)?;
    let (pf, pt, pte) = paper_relay;
    let _ = writeln!(
        s,
        "### The relay boundary-value problem, F_min = {relay_f_min} N\n"
    );
    let _ = writeln!(s, "| given | paper | ours | verdict |");
    let _ = writeln!(s, "|---|---|---|---|");
    let sol = p.solve_t_n(pf)?;
    let _ = writeln!(
        s,
        "| F_max = {pf} N | t_n = {pt} s, end after {:.2} h | t_n = {:.3} s, end after {:.4} h ({:.1} s) | t_n **differs** by {:+.1} s (ERRATA D2); end time agrees |",
        pte / 3600.0,
        sol.end.t_n,
        sol.end.t_end / 3600.0,
        sol.end.t_end,
        sol.end.t_n - pt
    );
    match p.solve_f_max(pt) {
        Ok(x) => {
            let _ = writeln!(
                s,
                "| t_n = {pt} s | F_max = {pf} N | F_max = {:.6} N | - |",
                x.end.f_max
            );
        }
        Err(crate::design::relay::RelayError::NoSolution { nearest, why, .. }) => {
            let _ = writeln!(
                s,
                "| t_n = {pt} s | F_max = {pf} N | no solution: {why}; nearest reachable end state L = {:.1} m at F_max = {:.6} N | **differs** (ERRATA D2) |",
                nearest.l_end, nearest.f_max
            );
        }
        Err(e) => return Err(e.into()),
    }
    let f_lo = p.min_feasible_f_max(relay_f_min * 2.0, relay_f_min * 100.0, 1e-7)?;
    match p.solve_end_time(pte, (f_lo, relay_f_min * 100.0)) {
        Ok(x) => {
            let _ = writeln!(
                s,
                "| end time {pte} s | F_max = {pf} N, t_n = {pt} s | F_max = {:.6} N, t_n = {:.3} s | differs by {:+.4} N, {:+.1} s |",
                x.end.f_max,
                x.end.t_n,
                x.end.f_max - pf,
                x.end.t_n - pt
            );
        }
        Err(e) => {
            let _ = writeln!(
                s,
                "| end time {pte} s | F_max = {pf} N, t_n = {pt} s | {e} | - |"
            );
        }
    }
    let _ = writeln!(
        s,
        "\nThe smallest F_max with a solution is {f_lo:.6} N: below it the tidal force outgrows the braking and no \
         switching time stops the deployment at L_end."
    );
    let h = 1.0;
    let (ep, em) = (p.end_state(pf, pt + h)?, p.end_state(pf, pt - h)?);
    let _ = writeln!(
        s,
        "Sensitivity of the end length to t_n at the paper's F_max, t_n: dL_end/dt_n = {:.3} m/s (central difference, +-{h} s); \
         so 1 km of end length is about {:.0} s of t_n.\n",
        (ep.l_end - em.l_end) / (2.0 * h),
        1000.0 / ((ep.l_end - em.l_end) / (2.0 * h))
    );
    let family = p.family_curve(f_lo, relay_f_min * 60.0, 40);
    Ok((s, maps, family))
}

/// Our values of [`crate::cases::CHAIN_QUANTITIES`] from the two runs of a chain scenario: with ideal
/// separation and as written (with its separation error).
pub fn chain_quantities(
    ideal: (&crate::chain::output::ChainErrors, &crate::studies::Swing),
    perturbed: (&crate::chain::output::ChainErrors, &crate::studies::Swing),
) -> BTreeMap<&'static str, f64> {
    let (ei, _) = ideal;
    let (ep, sp) = perturbed;
    BTreeMap::from([
        (
            "ideal_final_length_error_abs_m",
            ei.final_length_error_m.abs(),
        ),
        (
            "ideal_final_rate_error_abs_m_per_s",
            ei.final_rate_error_m_per_s.abs(),
        ),
        ("ideal_max_length_error_m", ei.max_length_error_m),
        ("ideal_max_rate_error_m_per_s", ei.max_rate_error_m_per_s),
        ("ideal_end_body_offset_km", ei.end_body_offset_m * 1e-3),
        ("final_length_error_abs_m", ep.final_length_error_m.abs()),
        ("max_length_error_m", ep.max_length_error_m),
        ("max_rate_error_m_per_s", ep.max_rate_error_m_per_s),
        ("end_body_offset_km", ep.end_body_offset_m * 1e-3),
        ("final_swing_in_plane_deg", sp.in_plane_rad.to_degrees()),
        (
            "max_cm_altitude_deviation_km",
            ei.max_cm_altitude_deviation_m
                .max(ep.max_cm_altitude_deviation_m)
                * 1e-3,
        ),
    ])
}
