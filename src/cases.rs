//! Running a scenario: the nominal program (and its comparison), the quantities the paper reports,
//! computed from the results, and the time series for output.
//!
//! Every quantity a scenario's `[[paper]]` table may name is listed in [`QUANTITIES`] with its definition.

use crate::control::program::{NominalProgram, ProgramEnd, ProgramPoint};
use crate::nominal::coefficients::{delta1, delta2};
use crate::nominal::lagrangian::tether_direction_orbital;
use crate::nominal::{NominalError, NominalModel};
use crate::scenario::{NominalScenario, Scenario, ScenarioError, ScenarioKind, VeModel};
use std::collections::BTreeMap;
use thiserror::Error;

/// The quantities a scenario can compare with the paper, with their definitions.
pub const QUANTITIES: &[(&str, &str)] = &[
    ("end_time_s", "time at which the stop condition is met, s after separation"),
    ("end_time_orbits", "the same, in orbital periods 2 pi / Omega"),
    ("end_time_h", "the same, in hours"),
    ("end_length_km", "tether length at the end, km"),
    ("end_length_error_percent", "(L at the end - L_end) / L_end, percent"),
    ("end_rate_m_per_s", "release rate V at the end, m/s"),
    ("abs_length_error_percent_at_3_orbits", "|L - L_end| / L_end at t = 3 orbital periods, percent"),
    ("time_to_0p2_percent_orbits", "first time after which |L - L_end| <= 0.2 % L_end holds, orbits"),
    ("tether_mass_end_kg", "rho L at the end, kg"),
    ("clamp_release_time_s", "first switch of law (24) from F_min to the formula, s"),
    ("min_rate_m_per_s", "smallest V along the program, m/s"),
    ("min_rate_first_phase_m_per_s", "smallest V before the first switch of the law (the whole run if none), m/s"),
    ("max_rate_m_per_s", "largest V along the program, m/s"),
    ("max_tension_N", "largest F_n along the program, N"),
    ("comparison_end_rate_m_per_s", "V of the comparison run at the main run's end time, m/s"),
    ("end_rate_difference_m_per_s", "V(main) - V(comparison) at the main run's end time, m/s"),
    ("max_length_difference_km", "max over time of |L(main) - L(comparison)|, km"),
    ("max_body_distance_km", "max over time and over both end bodies of the distance between their positions (relative to C, orbital axes) in the two runs, km"),
    ("end_body_distance_km", "the same at the main run's end time, km"),
];

/// The quantities of a chain scenario (`crate::report::chain_quantities`): "ideal_" ones from the run with
/// ideal separation, the others from the run as written (with its separation error).
pub const CHAIN_QUANTITIES: &[(&str, &str)] = &[
    ("ideal_final_length_error_abs_m", "|l - L| at the end, ideal separation, m"),
    ("ideal_final_rate_error_abs_m_per_s", "|V_l - V| at the end, ideal separation, m/s"),
    ("ideal_max_length_error_m", "max over time of |l - L|, ideal separation, m"),
    ("ideal_max_rate_error_m_per_s", "max over time of |V_l - V|, ideal separation, m/s"),
    ("ideal_end_body_offset_km", "distance of body 2 (relative to body 1, orbital axes) from its nominal position at the end, ideal separation, km"),
    ("final_length_error_abs_m", "|l - L| at the end, with the separation error, m"),
    ("max_length_error_m", "max over time of |l - L|, with the separation error, m"),
    ("max_rate_error_m_per_s", "max over time of |V_l - V|, with the separation error, m/s"),
    ("end_body_offset_km", "end point's distance from its nominal position, with the separation error, km"),
    ("final_swing_in_plane_deg", "in-plane libration amplitude at the end, with the separation error, deg"),
    ("max_cm_altitude_deviation_km", "max over time and both runs of the centre of mass's altitude deviation from the initial orbit, km"),
];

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
    /// Our value of every applicable quantity of [`QUANTITIES`].
    pub quantities: BTreeMap<&'static str, f64>,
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
        let program = NominalProgram::build(
            &scenario.model,
            scenario.law.as_ref(),
            &scenario.initial,
            &scenario.spec,
        )?;
        let t_end = program.t_end();
        let comparison = match &scenario.comparison {
            None => None,
            Some((cmodel, claw, _)) => {
                let spec = crate::control::program::ProgramSpec {
                    stop: crate::control::program::StopCondition::Time,
                    t_max: t_end,
                    ..scenario.spec.clone()
                };
                Some(NominalProgram::build(
                    cmodel,
                    claw.as_ref(),
                    &scenario.initial,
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
        let sc = self.scenario;
        let p = &self.program;
        let period = sc.model.orbit.period();
        let last = p.last();
        let q = &mut self.quantities;
        if p.end == ProgramEnd::Stopped {
            q.insert("end_time_s", last.t);
            q.insert("end_time_orbits", last.t / period);
            q.insert("end_time_h", last.t / 3600.0);
        }
        q.insert("end_length_km", last.l() * 1e-3);
        q.insert(
            "end_length_error_percent",
            (last.l() - sc.l_end) / sc.l_end * 100.0,
        );
        q.insert("end_rate_m_per_s", last.v());
        if p.t_end() >= 3.0 * period {
            q.insert(
                "abs_length_error_percent_at_3_orbits",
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
                q.insert("time_to_0p2_percent_orbits", t / period);
            }
        }
        q.insert("tether_mass_end_kg", sc.model.sys.rho() * last.l());
        if let Some(s) = p.switches.iter().find(|s| s.from == "F_min") {
            q.insert("clamp_release_time_s", s.t);
        }
        let t_switch = p.switches.first().map_or(f64::INFINITY, |s| s.t);
        let vmin1 = knots
            .iter()
            .filter(|k| k.t < t_switch)
            .map(|k| k.v())
            .fold(f64::INFINITY, f64::min);
        q.insert("min_rate_first_phase_m_per_s", vmin1);
        let (vmin, vmax, _fmin, fmax) = p.extremes();
        q.insert("min_rate_m_per_s", vmin);
        q.insert("max_rate_m_per_s", vmax);
        q.insert("max_tension_N", fmax);
        if let (Some(c), Some((cmodel, _, _))) = (&self.comparison, &sc.comparison) {
            let t_end = p.t_end();
            let ce = c.at(t_end);
            q.insert("comparison_end_rate_m_per_s", ce.v());
            q.insert("end_rate_difference_m_per_s", last.v() - ce.v());
            let bodies = |a: &ProgramPoint, b: &ProgramPoint| {
                let (a1, a2) = body_positions(&sc.model, &a.y);
                let (b1, b2) = body_positions(cmodel, &b.y);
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
            q.insert("max_length_difference_km", dl * 1e-3);
            q.insert("max_body_distance_km", db * 1e-3);
            q.insert("end_body_distance_km", bodies(&last, &ce) * 1e-3);
        }
    }
}

/// Root of a continuous `f` with a sign change on [a, b], by bisection to 1e-9 s.
fn bisect(mut a: f64, mut b: f64, f: impl Fn(f64) -> f64) -> f64 {
    let fa = f(a);
    while b - a > 1e-9 {
        let m = 0.5 * (a + b);
        if (f(m) > 0.0) == (fa > 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// A labelled curve: (legend label, points).
pub type Curve = (String, Vec<(f64, f64)>);

/// The curves of Fig. 3: for each curve, (label, points (L km, v_e/m2)).
pub fn ve_curves(sc: &Scenario) -> Result<Vec<Curve>, CaseError> {
    if sc.file.kind != ScenarioKind::VeCurves {
        return Err(ScenarioError::Parse {
            path: sc.path.clone(),
            message: "not a ve_curves scenario".into(),
        }
        .into());
    }
    let sys = sc.system()?;
    let f = sc.file.fig3.as_ref().ok_or_else(|| ScenarioError::Parse {
        path: sc.path.clone(),
        message: "missing section `[fig3]`, required when kind = \"ve_curves\"".into(),
    })?;
    let err = |source| ScenarioError::Value {
        path: sc.path.clone(),
        source,
    };
    let l_max = crate::params::positive("fig3.L_max_km", f.L_max_km).map_err(err)? * 1e3;
    let mut out = Vec::new();
    for (i, c) in f.curve.iter().enumerate() {
        let m1 = match (c.model, c.m1_kg) {
            (VeModel::Full, Some(m)) => m,
            (VeModel::Full, None) => sys.m1_0(),
            (_, _) => f64::INFINITY,
        };
        let csys = if m1.is_finite() {
            crate::params::SystemParams::new(m1, sys.m2(), sys.rho()).map_err(|e| {
                err(crate::params::ParamError::new(
                    format!("fig3.curve[{i}].m1_kg"),
                    e.value,
                    e.allowed,
                ))
            })?
        } else {
            sys
        };
        if m1.is_finite() {
            csys.check_length(&format!("fig3.L_max_km (curve {i})"), l_max)
                .map_err(err)?;
        }
        let pts = (0..=300)
            .map(|k| {
                let l = l_max * k as f64 / 300.0;
                let ve = match c.model {
                    VeModel::Full => crate::nominal::coefficients::v_e(&csys, l),
                    VeModel::MassiveBase => sys.m2() + sys.rho() * l / 2.0,
                    VeModel::WeightlessMassiveBase => sys.m2(),
                };
                (l * 1e-3, ve / sys.m2())
            })
            .collect();
        out.push((c.label.clone(), pts));
    }
    Ok(out)
}
