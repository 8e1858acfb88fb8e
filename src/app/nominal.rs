//! Running a nominal scenario: the program (and its comparison), our value of every nominal quantity the
//! paper reports ([`Quantity`] of kind `Nominal`), and the output files (time series, switch events,
//! summary). Also the v_e curves of Fig. 3.
//!
//! CSV numbers are printed with a fixed format (`{:.12e}`), so the same run gives the same bytes.

use super::io::{FileSet, WriteError};
use crate::control::program::{NominalProgram, ProgramEnd, ProgramPoint};
use crate::nominal::coefficients::{delta1, delta2};
use crate::nominal::lagrangian::tether_direction_orbital;
use crate::nominal::{NominalError, NominalModel};
use crate::scenario::schema::VeModel;
use crate::scenario::{NominalScenario, Quantity, Scenario, ScenarioError};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Failure of a case.
#[derive(Debug, Error)]
pub enum CaseError {
    /// Bad scenario.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The nominal integration failed.
    #[error(transparent)]
    Nominal(#[from] NominalError),
}

/// Positions of body 1 and body 2 relative to C in orbital axes (x radial up, y along-track, z normal), m.
pub fn body_positions(model: &NominalModel, y: &[f64]) -> ([f64; 3], [f64; 3]) {
    let e = tether_direction_orbital(y[2], y[4]);
    let d1 = delta1(&model.sys, y[0]);
    let d2 = delta2(&model.sys, y[0]);
    (e.map(|c| c * d1), e.map(|c| -c * d2))
}

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Results of a nominal scenario.
pub struct NominalResult<'a> {
    /// The validated scenario.
    pub scenario: &'a NominalScenario,
    /// The main program.
    pub program: NominalProgram<'a>,
    /// The comparison program, if the scenario has one (integrated to the main run's end time).
    pub comparison: Option<NominalProgram<'a>>,
    /// Our value of every applicable nominal [`Quantity`].
    pub quantities: BTreeMap<Quantity, f64>,
}

/// Output times: a uniform grid of `dt` from the start, the switch instants and the end.
pub fn output_times(p: &NominalProgram<'_>, dt: f64) -> Vec<f64> {
    let (t0, t1) = (p.t_start(), p.t_end());
    let n = ((t1 - t0) / dt).floor() as usize;
    let mut ts: Vec<f64> = (0..=n).map(|i| t0 + i as f64 * dt).collect();
    ts.extend(p.switches.iter().map(|s| s.t));
    ts.push(t1);
    ts.sort_by(f64::total_cmp);
    ts.dedup();
    ts
}

impl<'a> NominalResult<'a> {
    /// Run the main program and the comparison, and compute the quantities.
    pub fn run(scenario: &'a NominalScenario) -> Result<Self, CaseError> {
        let d = &scenario.deployment;
        let program = d.program()?;
        let t_end = program.t_end();
        let comparison = match &scenario.comparison {
            None => None,
            Some(c) => {
                let spec = crate::control::program::ProgramSpec {
                    stop: crate::control::program::StopCondition::Time,
                    t_max: t_end,
                    ..d.spec.clone()
                };
                Some(NominalProgram::build(
                    &c.model,
                    c.law.as_ref(),
                    &d.initial,
                    &spec,
                )?)
            }
        };
        let mut r = Self {
            scenario,
            program,
            comparison,
            quantities: BTreeMap::new(),
        };
        r.compute_quantities();
        Ok(r)
    }

    fn compute_quantities(&mut self) {
        let sc = &self.scenario.deployment;
        let p = &self.program;
        let period = sc.model.orbit.period();
        let last = p.last();
        let q = &mut self.quantities;
        if p.end == ProgramEnd::Stopped {
            q.insert(Quantity::EndTimeS, last.t);
            q.insert(Quantity::EndTimeOrbits, last.t / period);
            q.insert(Quantity::EndTimeH, last.t / 3600.0);
        }
        q.insert(Quantity::EndLengthKm, last.l() * 1e-3);
        q.insert(
            Quantity::EndLengthErrorPercent,
            (last.l() - sc.l_end) / sc.l_end * 100.0,
        );
        q.insert(Quantity::EndRateMPerS, last.v());
        if p.t_end() >= 3.0 * period {
            q.insert(
                Quantity::AbsLengthErrorPercentAt3Orbits,
                (p.at(3.0 * period).l() - sc.l_end).abs() / sc.l_end * 100.0,
            );
        }
        // last knot outside the 0.2 % band; the band is entered for good at the next crossing
        let knots = p.knots();
        let tol = 2e-3 * sc.l_end;
        if let Some(i) = knots.iter().rposition(|k| (k.l() - sc.l_end).abs() > tol) {
            if i + 1 < knots.len() {
                let (a, b) = (&knots[i], &knots[i + 1]);
                let t = bisect(a.t, b.t, |t| (p.at(t).l() - sc.l_end).abs() - tol);
                q.insert(Quantity::TimeTo0p2PercentOrbits, t / period);
            }
        }
        q.insert(Quantity::TetherMassEndKg, sc.model.sys.rho() * last.l());
        if let Some(s) = p.switches.iter().find(|s| s.from == "F_min") {
            q.insert(Quantity::ClampReleaseTimeS, s.t);
        }
        let t_switch = p.switches.first().map_or(f64::INFINITY, |s| s.t);
        let vmin1 = knots
            .iter()
            .filter(|k| k.t < t_switch)
            .map(|k| k.v())
            .fold(f64::INFINITY, f64::min);
        q.insert(Quantity::MinRateFirstPhaseMPerS, vmin1);
        let (vmin, vmax, _fmin, fmax) = p.extremes();
        q.insert(Quantity::MinRateMPerS, vmin);
        q.insert(Quantity::MaxRateMPerS, vmax);
        q.insert(Quantity::MaxTensionN, fmax);
        if let (Some(c), Some(cmp)) = (&self.comparison, &self.scenario.comparison) {
            let t_end = p.t_end();
            let ce = c.at(t_end);
            q.insert(Quantity::ComparisonEndRateMPerS, ce.v());
            q.insert(Quantity::EndRateDifferenceMPerS, last.v() - ce.v());
            let bodies = |a: &ProgramPoint, b: &ProgramPoint| {
                let (a1, a2) = body_positions(&sc.model, &a.y);
                let (b1, b2) = body_positions(&cmp.model, &b.y);
                dist(&a1, &b1).max(dist(&a2, &b2))
            };
            let n = 4000;
            let (mut dl, mut db) = (0.0f64, 0.0f64);
            for i in 0..=n {
                let t = p.t_start() + (t_end - p.t_start()) * i as f64 / n as f64;
                let (a, b) = (p.at(t), c.at(t));
                dl = dl.max((a.l() - b.l()).abs());
                db = db.max(bodies(&a, &b));
            }
            q.insert(Quantity::MaxLengthDifferenceKm, dl * 1e-3);
            q.insert(Quantity::MaxBodyDistanceKm, db * 1e-3);
            q.insert(Quantity::EndBodyDistanceKm, bodies(&last, &ce) * 1e-3);
        }
    }
}

/// Root of a continuous `f` with a sign change on [a, b], by bisection to [`BAND_ENTRY_TOL_S`].
fn bisect(a: f64, b: f64, f: impl Fn(f64) -> f64) -> f64 {
    let fa = f(a) > 0.0;
    let (lo, hi) =
        crate::numerics::bisect::<()>(a, b, |_| BAND_ENTRY_TOL_S, |m| Ok((f(m) > 0.0) != fa))
            .unwrap_or((a, b));
    0.5 * (lo + hi)
}

/// Resolution of the time a program enters the 0.2 % length band, s: far below the paper's precision
/// (orbits to two digits), far above the round-off of the dense output's time argument.
pub const BAND_ENTRY_TOL_S: f64 = 1e-9;

/// A labelled curve: (legend label, points).
pub type Curve = (String, Vec<(f64, f64)>);

/// The curves of Fig. 3: for each curve, (label, points (L km, v_e/m2)).
pub fn ve_curves(sc: &Scenario) -> Result<Vec<Curve>, CaseError> {
    let spec = sc.ve_curves()?;
    let (sys, l_max) = (spec.sys, spec.l_max);
    Ok(spec
        .curves
        .iter()
        .map(|c| {
            let pts = (0..=300)
                .map(|k| {
                    let l = l_max * k as f64 / 300.0;
                    let ve = match c.model {
                        VeModel::Full => crate::nominal::coefficients::v_e(&c.sys, l),
                        VeModel::MassiveBase => sys.m2() + sys.rho() * l / 2.0,
                        VeModel::WeightlessMassiveBase => sys.m2(),
                    };
                    (l * 1e-3, ve / sys.m2())
                })
                .collect();
            (c.label.clone(), pts)
        })
        .collect())
}

/// Header of the nominal time series.
pub const SERIES_HEADER: &str =
    "t_s,L_m,V_m_per_s,theta_deg,theta_dot_deg_per_s,beta_deg,beta_dot_deg_per_s,F_n_N,mode,\
x1_m,y1_m,z1_m,x2_m,y2_m,z2_m,work_J";

/// The time series of a program at `times` as CSV text: state, tension, mode and the end bodies' positions
/// relative to C in orbital axes (x radial up, y along-track, z orbit normal).
pub fn series_csv(p: &NominalProgram<'_>, times: &[f64]) -> String {
    let mut s = String::from("# positions relative to the centre of mass in orbital axes: x radial (up), y along-track, z orbit normal\n");
    s.push_str(SERIES_HEADER);
    s.push('\n');
    for &t in times {
        let pt = p.at(t);
        let (b1, b2) = body_positions(p.model(), &pt.y);
        let y = pt.y;
        let vals = [
            pt.t,
            y[0],
            y[1],
            y[2].to_degrees(),
            y[3].to_degrees(),
            y[4].to_degrees(),
            y[5].to_degrees(),
            pt.f_n,
        ];
        for v in vals {
            s.push_str(&format!("{:.12e},", v + 0.0));
        }
        s.push_str(p.law().mode_name(pt.mode));
        for v in b1.iter().chain(b2.iter()).chain(std::iter::once(&y[6])) {
            s.push_str(&format!(",{:.12e}", v + 0.0));
        }
        s.push('\n');
    }
    s
}

/// The switch events as CSV text.
pub fn events_csv(p: &NominalProgram<'_>) -> String {
    let mut s = String::from("t_s,from,to,L_m,V_m_per_s\n");
    for e in &p.switches {
        s.push_str(&format!(
            "{:.12e},{},{},{:.12e},{:.12e}\n",
            e.t, e.from, e.to, e.l, e.v
        ));
    }
    s
}

/// Summary of a nominal result as JSON (keys sorted).
pub fn summary_json(r: &NominalResult<'_>, title: &str, path: &str) -> String {
    let p = &r.program;
    let last = p.last();
    let (vmin, vmax, fmin, fmax) = p.extremes();
    let (lo, hi) = r.scenario.rate_limits;
    let below: f64 = if let Some(lo) = lo {
        p.knots()
            .windows(2)
            .filter(|w| w[0].v() < lo)
            .map(|w| w[1].t - w[0].t)
            .sum()
    } else {
        0.0
    };
    let above: f64 = if let Some(hi) = hi {
        p.knots()
            .windows(2)
            .filter(|w| w[0].v() > hi)
            .map(|w| w[1].t - w[0].t)
            .sum()
    } else {
        0.0
    };
    let v = serde_json::json!({
        "title": title,
        "scenario": path,
        "law": p.law().name(),
        "end": match p.end { ProgramEnd::Stopped => "stop condition met", ProgramEnd::TimeLimit => "t_max reached" },
        "end_state": {
            "t_s": last.t, "L_m": last.l(), "V_m_per_s": last.v(),
            "theta_deg": last.y[2].to_degrees(), "beta_deg": last.y[4].to_degrees(), "F_n_N": last.f_n,
        },
        "switches": p.switches.iter().map(|e| serde_json::json!({"t_s": e.t, "from": e.from, "to": e.to, "L_m": e.l, "V_m_per_s": e.v})).collect::<Vec<_>>(),
        "extremes": {"V_min_m_per_s": vmin, "V_max_m_per_s": vmax, "F_n_min_N": fmin, "F_n_max_N": fmax},
        "rate_limits_25": {"V_min_m_per_s": lo, "V_max_m_per_s": hi, "time_below_V_min_s": below, "time_above_V_max_s": above},
        "steps": p.steps,
        "quantities": r.quantities.iter().map(|(q, v)| (q.name(), *v)).collect::<BTreeMap<_, _>>(),
    });
    let mut s = serde_json::to_string_pretty(&v).unwrap_or_else(|_| "{}".into());
    s.push('\n');
    s
}

/// Stage every output of a nominal run in `dir`: `<name>.csv`, `<name>_events.csv`, `<name>_summary.json`
/// and `<name>_comparison.csv` (if any). Everything is computed before the first file is written; the
/// caller publishes the set ([`FileSet::publish`]).
pub fn stage_nominal(
    files: &mut FileSet,
    dir: &Path,
    name: &str,
    r: &NominalResult<'_>,
    title: &str,
    path: &str,
) -> Result<(), WriteError> {
    let times = output_times(&r.program, r.scenario.dt_out);
    let mut texts: Vec<(PathBuf, String)> = vec![
        (
            dir.join(format!("{name}.csv")),
            series_csv(&r.program, &times),
        ),
        (
            dir.join(format!("{name}_events.csv")),
            events_csv(&r.program),
        ),
        (
            dir.join(format!("{name}_summary.json")),
            summary_json(r, title, path),
        ),
    ];
    if let Some(c) = &r.comparison {
        texts.push((
            dir.join(format!("{name}_comparison.csv")),
            series_csv(c, &output_times(c, r.scenario.dt_out)),
        ));
    }
    for (p, text) in &texts {
        files.add(p, text.as_bytes())?;
    }
    Ok(())
}

/// The relay family that `relay-bvp` and the report draw: the programs of law (27) that reach V = 0 at
/// L_end, for 40 values of F_max from the smallest feasible one `f_lo` to 60 F_min (N), as
/// (F_max N, t_n s, end time s) ([`crate::design::relay::RelayProblem::family_curve`]).
pub fn relay_family(
    p: &crate::design::relay::RelayProblem,
    f_lo: f64,
    f_min: f64,
) -> Vec<(f64, f64, f64)> {
    p.family_curve(f_lo, f_min * 60.0, 40)
}

/// The relay family as the CSV text of `relay_family.csv`: header `F_max_N,t_n_s,t_end_s`, one row per
/// program (`{:.12e}`).
pub fn relay_family_csv(family: &[(f64, f64, f64)]) -> String {
    let mut csv = String::from("F_max_N,t_n_s,t_end_s\n");
    for (f, tn, te) in family {
        csv.push_str(&format!("{f:.12e},{tn:.12e},{te:.12e}\n"));
    }
    csv
}
