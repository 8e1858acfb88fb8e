//! The validation report: every number the paper reports for a case beside ours, with the difference, the
//! tolerance and its reason, a verdict and the discrepancy entry; and the sensitivity of each of our numbers
//! to the assumptions the paper does not state.
//!
//! Sensitivities are measured by re-running the scenario with one key of the file changed (a
//! [`Perturbation`]), so they apply to any scenario, not only the paper's.

use crate::app::nominal::{CaseError, NominalResult};
use crate::app::studies::{Measure, Outcome};
use crate::scenario::claims::Claims;
use crate::scenario::plan::SweepParam;
use crate::scenario::{
    Bound, LawSection, NominalScenario, PaperValue, Quantity, Scenario, ScenarioKind, Verdict,
};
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
pub fn nominal_quantities(path: &str, text: &str) -> Result<BTreeMap<Quantity, f64>, CaseError> {
    let sc = Scenario::parse(path, text)?;
    let ns = sc.nominal()?;
    let r = NominalResult::run(&ns)?;
    Ok(r.quantities)
}

/// The verdict cell of a row: computed from the value, the bound and the tolerance ([`Bound::verdict`]),
/// with the discrepancy entry that explains a difference.
pub fn verdict_cell(pv: &PaperValue, ours: Option<f64>) -> String {
    match (
        pv.bound.verdict(ours, pv.value, pv.upper, pv.tolerance),
        &pv.discrepancy,
    ) {
        (Verdict::Agrees, _) => "agrees".to_string(),
        (Verdict::Differs, Some(d)) => format!("**differs**: see ERRATA {d}"),
        (Verdict::Differs, None) => "**differs** (no entry yet)".to_string(),
        (Verdict::NotComputed, Some(d)) => format!("**not computed**: see ERRATA {d}"),
        (Verdict::NotComputed, None) => "not computed".to_string(),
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

/// The paper-versus-ours table of `paper` values, with our values `ours` (a quantity missing from `ours`
/// is "not computed"): quantity, paper, ours, difference, tolerance, verdict, source, reason.
pub fn paper_table(paper: &[PaperValue], ours: &BTreeMap<Quantity, f64>) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "| quantity | paper | ours | ours - paper | tolerance | verdict | source | reason for the tolerance |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for pv in paper {
        let o = ours.get(&pv.quantity).copied();
        let upper = pv.upper.map_or(String::new(), fmt);
        let _ = writeln!(
            s,
            "| `{}` ({}) | {} | {} | {} | {} | {} | {} | {} |",
            pv.quantity.name(),
            pv.unit,
            pv.bound.describe(&fmt(pv.value), &upper),
            o.map_or("-".into(), fmt),
            match (o, pv.bound) {
                (Some(o), b) if b != Bound::Between => fmt(o - pv.value),
                _ => "-".into(),
            },
            fmt(pv.tolerance),
            verdict_cell(pv, o),
            pv.source.replace('|', "/"),
            pv.reason.replace('|', "/"),
        );
    }
    s
}

/// Markdown section for one scenario: the paper-versus-ours table and the sensitivity table.
pub fn scenario_section(
    sc: &Scenario,
    text: &str,
    ours: &BTreeMap<Quantity, f64>,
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
        s.push_str(&paper_table(&sc.file.paper, ours));
        s.push('\n');
    }
    if with_sensitivity && sc.file.kind == ScenarioKind::Nominal && !sc.file.paper.is_empty() {
        let base: toml::Table =
            toml::from_str(text).map_err(|e| crate::scenario::ScenarioError::Parse {
                path: sc.path.clone(),
                message: e.to_string(),
            })?;
        let names: Vec<Quantity> = sc.file.paper.iter().map(|p| p.quantity).collect();
        let _ = writeln!(s, "Sensitivity of our values to assumptions the paper does not state (each row changes one key; entries are the changed value, then the change):\n");
        let _ = writeln!(
            s,
            "| change | {} |",
            names
                .iter()
                .map(|n| format!("`{}`", n.name()))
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

/// The design tools on the paper's system, beside the paper's claims (`claims`, of kind design): the
/// critical gains a*, b* of law (24) for the law (24) case `law24` (its path and scenario) (at its a; eigenvalues at its (a, b)),
/// and the relay boundary-value problem for the relay case `relay` (its F_min, F_max, t_n; the end time
/// of the claim `relay_end_time_given_f_max_h`). Returns the markdown and the data of the two design
/// figures: the stability maps and the relay family (F_max, t_n, end time).
pub fn design_section(
    claims: &Claims,
    (law24_path, law24): (&str, &NominalScenario),
    (relay_path, relay): (&str, &NominalScenario),
) -> Result<DesignSection, crate::app::AnyError> {
    use crate::design::relay::RelayError;
    use crate::design::stability::{
        a_star, b_star, eigenvalues, stability_map, EndStateLaw, Equilibrium, VeInLaw,
    };
    let LawSection::Law24 { a, b, .. } = law24.law_section else {
        return Err("the design section needs a law24 case for the stability analysis".into());
    };
    let Some(relay_case) = relay.relay_case() else {
        return Err(
            "the design section needs a relay27 case for the boundary-value problem".into(),
        );
    };
    let crate::scenario::RelayCase {
        problem: p,
        f_min,
        f_max,
        t_n,
    } = relay_case?;
    let (model, l_end) = (&law24.deployment.model, law24.deployment.l_end);
    let mut ours = BTreeMap::new();
    let mut maps = Vec::new();
    let mut eig = Vec::new();
    for (ve, qa, qb) in [
        (
            VeInLaw::Variable,
            Quantity::AStarVeVariable,
            Quantity::BStarVeVariable,
        ),
        (
            VeInLaw::FrozenAtEnd,
            Quantity::AStarVeFrozen,
            Quantity::BStarVeFrozen,
        ),
    ] {
        let m = stability_map(model, l_end, ve, (3.0 * a).max(12.0), 60)?;
        ours.insert(qa, m.a_star);
        ours.insert(qb, b_star(model, a, l_end, ve, Equilibrium::ThetaZero)?);
        eig.push(eigenvalues(
            model,
            &EndStateLaw::new(model, a, b, l_end, ve)?,
            Equilibrium::ThetaZero,
        ));
        maps.push(m);
    }
    let weightless = crate::nominal::NominalModel::new(
        crate::params::SystemParams::new(1e9, model.sys.m2(), 0.0)?,
        model.orbit,
    );
    ours.insert(
        Quantity::AStarWeightlessMassiveBase,
        a_star(
            &weightless,
            l_end,
            VeInLaw::Variable,
            Equilibrium::ThetaZero,
        )?,
    );

    let mut notes = String::new();
    let sol = p.solve_t_n(f_max)?;
    ours.insert(Quantity::RelayTnGivenFMaxS, sol.end.t_n);
    ours.insert(Quantity::RelayEndTimeGivenFMaxH, sol.end.t_end / 3600.0);
    match p.solve_f_max(t_n) {
        Ok(x) => {
            ours.insert(Quantity::RelayFMaxGivenTnN, x.end.f_max);
        }
        Err(RelayError::NoSolution { nearest, why, .. }) => {
            let _ = writeln!(
                notes,
                "- Given t_n = {t_n} s there is no F_max: {why}; the nearest reachable end state is L = {:.1} m at \
                 F_max = {:.6} N.",
                nearest.l_end, nearest.f_max
            );
        }
        Err(e) => return Err(e.into()),
    }
    let f_lo = p.min_feasible_f_max(f_min * 2.0, f_min * 100.0, 1e-7)?;
    let end_time = claims
        .file
        .paper
        .iter()
        .find(|c| c.quantity == Quantity::RelayEndTimeGivenFMaxH)
        .map(|c| c.value * 3600.0);
    if let Some(te) = end_time {
        match p.solve_end_time(te, (f_lo, f_min * 100.0)) {
            Ok(x) => {
                ours.insert(Quantity::RelayFMaxGivenEndTimeN, x.end.f_max);
                ours.insert(Quantity::RelayTnGivenEndTimeS, x.end.t_n);
            }
            Err(e) => {
                let _ = writeln!(notes, "- Given the end time {te} s: {e}.");
            }
        }
    }

    let mut s = String::from("## Design tools\n\n");
    let _ = writeln!(
        s,
        "Claims: `{}`. Stability of the end state of law (24): linearisation of (20)-(22) with (24) about \
         theta = 0 (theta = pi gives the same eigenvalues), by automatic differentiation; checked against the \
         closed-form characteristic polynomial in `tests/val_stability.rs`, where the paper's four propositions \
         are tested over random parameters. System of `{}`, L_end = {:.0} km, a = {a}, b = {b}. Relay \
         boundary-value problem: F_min = {f_min} N, F_max = {f_max} N, t_n = {t_n} s of `{}`.\n",
        claims.path,
        law24_path,
        l_end * 1e-3,
        relay_path,
    );
    s.push_str(&paper_table(&claims.file.paper, &ours));
    let evs = |ev: &Vec<nalgebra::Complex<f64>>| {
        ev.iter()
            .map(|l| format!("{:.4}{:+.4}i", l.re, l.im))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let _ = writeln!(
        s,
        "\n- Eigenvalues / Omega at a = {a}, b = {b}: v_e(L) in (24): {}; v_e(L_end): {}.",
        evs(&eig[0]),
        evs(&eig[1])
    );
    s.push_str(&notes);
    let _ = writeln!(
        s,
        "- The smallest F_max with a solution is {f_lo:.6} N: below it the tidal force outgrows the braking and \
         no switching time stops the deployment at L_end."
    );
    let h = 1.0;
    let (ep, em) = (p.end_state(f_max, t_n + h)?, p.end_state(f_max, t_n - h)?);
    let _ = writeln!(
        s,
        "- Sensitivity of the end length to t_n at F_max = {f_max} N, t_n = {t_n} s: dL_end/dt_n = {:.3} m/s \
         (central difference, +-{h} s); so 1 km of end length is about {:.0} s of t_n.\n",
        (ep.l_end - em.l_end) / (2.0 * h),
        1000.0 / ((ep.l_end - em.l_end) / (2.0 * h))
    );
    let family = crate::app::nominal::relay_family(&p, f_lo, f_min);
    Ok((s, maps, family))
}

/// The paper's claims on the distributed model that the studies test (`claims`, of kind study), beside
/// our values computed from the studies of the law (24) case: its convergence study with the separation
/// error (`convergence`), its sweeps (`sweeps`: the parameter and the outcomes at `values`), and its
/// in-plane separation error `d_theta_deg` (the sweep point at which the direction error is taken).
pub fn study_claims_section(
    claims: &Claims,
    convergence: Option<&crate::app::studies::convergence::Convergence>,
    sweeps: &[(SweepParam, Vec<f64>, Vec<Outcome>)],
    d_theta_deg: f64,
) -> String {
    let outcomes = |p: SweepParam| sweeps.iter().find(|(q, _, _)| *q == p);
    let spread = |p: SweepParam, m: Measure| -> Option<f64> {
        let (_, _, os) = outcomes(p)?;
        let v: Vec<f64> = os.iter().map(|o| o.measure(m)).collect();
        let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        (!v.is_empty()).then_some(hi - lo)
    };
    let largest = |p: SweepParam, m: Measure| -> Option<f64> {
        let (_, _, os) = outcomes(p)?;
        os.iter().map(|o| o.measure(m)).reduce(f64::max)
    };
    let mut ours = BTreeMap::new();
    let mut put = |q: Quantity, v: Option<f64>| {
        if let Some(v) = v {
            ours.insert(q, v);
        }
    };
    use Measure::*;
    use SweepParam::*;
    put(
        Quantity::MiSweepFinalLengthErrorSpreadM,
        spread(MechanismInertia, FinalLengthError),
    );
    put(
        Quantity::MiSweepMaxLengthErrorSpreadM,
        spread(MechanismInertia, MaxLengthError),
    );
    put(
        Quantity::V0SweepFinalLengthErrorSpreadM,
        spread(SeparationSpeed, FinalLengthError),
    );
    put(
        Quantity::V0SweepMaxLengthErrorSpreadM,
        spread(SeparationSpeed, MaxLengthError),
    );
    let at_error = outcomes(InPlane).and_then(|(_, xs, os)| {
        xs.iter()
            .position(|x| (x - d_theta_deg).abs() <= 1e-9 * d_theta_deg.abs().max(1.0))
            .map(|i| os[i].measure(EndBodyOffset))
    });
    let others = match (
        largest(SeparationSpeed, EndBodyOffset),
        largest(MechanismInertia, EndBodyOffset),
    ) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (a, b) => a.or(b),
    };
    put(
        Quantity::DirectionOffsetRatio,
        at_error.zip(others).map(|(a, b)| a / b),
    );
    if let Some(c) = convergence {
        let change = |m: Measure| -> Option<f64> {
            let (coarse, fine) = (
                c.outcomes.first()?.measure(m),
                c.outcomes.last()?.measure(m),
            );
            Some((coarse - fine).abs() / fine.abs())
        };
        put(
            Quantity::CoarseSegmentEndOffsetChange,
            change(EndBodyOffset),
        );
        put(
            Quantity::CoarseSegmentMaxLengthErrorChange,
            change(MaxLengthError),
        );
    }
    let mut s = format!(
        "### The paper's claims on the distributed model, tested by the studies\n\n\
         Claims: `{}`. Law (24) case; the sweeps and the convergence study above. Tests: \
         `tests/val_studies.rs`, `tests/val_paper_chain.rs`.\n\n",
        claims.path
    );
    s.push_str(&paper_table(&claims.file.paper, &ours));
    s.push('\n');
    s
}
