//! A nominal scenario (`kind = "nominal"`, and the nominal part of a chain scenario): `[system]`, `[orbit]`,
//! `[initial]`, `[law]`, `[stop]`, `[solver]`, `[output]`, `[comparison]` -> a [`Deployment`] of the core
//! with its comparison run and output settings, in SI.

use super::limits::*;
use super::schema::{ComparisonLaw, ComparisonSection, LawSection, StopSection};
use super::{value_err, Scenario, ScenarioError};
use crate::control::laws::{Law24, Relay27, TensionLaw};
use crate::control::program::{Deployment, ProgramSpec, StopCondition};
use crate::design::relay::RelayProblem;
use crate::design::tuning::{TuningError, TuningProblem};
use crate::nominal::{NominalModel, NominalState};
use crate::params::ParamError;
use std::sync::Arc;

/// The comparison run of a nominal scenario: the same law (or its own v_e) on a modified system (the
/// paper's weightless tether), from the same initial state.
#[derive(Clone)]
pub struct Comparison {
    /// The comparison's model.
    pub model: NominalModel,
    /// Its law.
    pub law: Arc<dyn TensionLaw>,
    /// The section as written.
    pub section: ComparisonSection,
}

/// A validated nominal scenario, in SI.
#[derive(Clone)]
pub struct NominalScenario {
    /// The deployment: model, law, initial state, program settings, end length.
    pub deployment: Deployment,
    /// The law section as written (for reports).
    pub law_section: LawSection,
    /// Rate limits (25), m/s, if given.
    pub rate_limits: (Option<f64>, Option<f64>),
    /// Output interval, s.
    pub dt_out: f64,
    /// The comparison run, if any.
    pub comparison: Option<Comparison>,
}

impl Scenario {
    /// Validate a nominal scenario and convert it to SI.
    pub fn nominal(&self) -> Result<NominalScenario, ScenarioError> {
        let ve = value_err(&self.path);
        let sys = self.system()?;
        let orbit = self.orbit()?;
        let model = NominalModel::new(sys, orbit);
        let when = "nominal\" or \"chain";
        let init = self
            .file
            .initial
            .as_ref()
            .ok_or_else(|| self.missing("initial", when))?;
        let law_s = self
            .file
            .law
            .clone()
            .ok_or_else(|| self.missing("law", when))?;
        let stop_s = self
            .file
            .stop
            .as_ref()
            .ok_or_else(|| self.missing("stop", when))?;
        let v0 = check(
            "initial.V0_m_per_s",
            init.V0_m_per_s,
            SPEED_M_PER_S,
            "1 mm/s to 100 m/s",
        )
        .map_err(&ve)?;
        let l0 = check("initial.L0_m", init.L0_m, L0_M, "1 um to 1000 km").map_err(&ve)?;
        check(
            "initial.theta0_deg",
            init.theta0_deg,
            THETA_DEG,
            "the model is singular where cos(theta) = 0",
        )
        .map_err(&ve)?;
        check("initial.beta0_deg", init.beta0_deg, BETA_DEG, "an angle").map_err(&ve)?;
        for (k, v) in [
            ("initial.theta_dot0_deg_per_s", init.theta_dot0_deg_per_s),
            ("initial.beta_dot0_deg_per_s", init.beta_dot0_deg_per_s),
        ] {
            check(
                k,
                v,
                ANGLE_RATE_DEG_PER_S,
                "170 times the orbital rate at 1000 km",
            )
            .map_err(&ve)?;
        }
        let initial = NominalState {
            l: l0,
            l_dot: v0,
            theta: init.theta0_deg.to_radians(),
            theta_dot: init.theta_dot0_deg_per_s.to_radians(),
            beta: init.beta0_deg.to_radians(),
            beta_dot: init.beta_dot0_deg_per_s.to_radians(),
        };
        let rtol = check(
            "solver.rtol",
            self.file.solver.rtol,
            RTOL,
            "relative tolerance",
        )
        .map_err(&ve)?;
        let (law, l_end, rate_limits): (Box<dyn TensionLaw>, f64, _) = match &law_s {
            LawSection::Law24 {
                a,
                b,
                L_end_km,
                F_min_N,
                F_max_N,
                V_min_m_per_s,
                V_max_m_per_s,
            } => {
                let l_end = self.end_length(*L_end_km, l0)?;
                check("law.a", *a, GAIN_AB, "a dimensionless gain").map_err(&ve)?;
                check("law.b", *b, GAIN_AB, "a dimensionless gain").map_err(&ve)?;
                let f = |k: &str, v: &Option<f64>| -> Result<Option<f64>, ScenarioError> {
                    v.map(|v| check(k, v, TENSION_N, "a tension up to 10 kN").map_err(&ve))
                        .transpose()
                };
                let (f_min, f_max) = (f("law.F_min_N", F_min_N)?, f("law.F_max_N", F_max_N)?);
                if let (Some(lo), Some(hi)) = (f_min, f_max) {
                    if hi <= lo {
                        return Err(ve(ParamError::new(
                            "law.F_max_N",
                            hi,
                            format!("must be > law.F_min_N = {lo} N"),
                        )));
                    }
                }
                let r = |k: &str, v: &Option<f64>| -> Result<Option<f64>, ScenarioError> {
                    v.map(|v| check(k, v, RATE_LIMIT_M_PER_S, "a release rate").map_err(&ve))
                        .transpose()
                };
                let (v_min, v_max) = (
                    r("law.V_min_m_per_s", V_min_m_per_s)?,
                    r("law.V_max_m_per_s", V_max_m_per_s)?,
                );
                if let (Some(lo), Some(hi)) = (v_min, v_max) {
                    if hi <= lo {
                        return Err(ve(ParamError::new(
                            "law.V_max_m_per_s",
                            hi,
                            format!("must be > law.V_min_m_per_s = {lo} m/s"),
                        )));
                    }
                }
                let law =
                    Law24::new(*a, *b, l_end, orbit.omega(), sys, f_min, f_max).map_err(&ve)?;
                (Box::new(law), l_end, (v_min, v_max))
            }
            LawSection::Relay27 {
                F_min_N,
                F_max_N,
                t_n_s,
                L_end_km,
            } => {
                let l_end = self.end_length(*L_end_km, l0)?;
                check("law.F_min_N", *F_min_N, TENSION_N, "a tension up to 10 kN").map_err(&ve)?;
                check("law.F_max_N", *F_max_N, TENSION_N, "a tension up to 10 kN").map_err(&ve)?;
                if F_max_N <= F_min_N {
                    return Err(ve(ParamError::new(
                        "law.F_max_N",
                        *F_max_N,
                        format!("must be > law.F_min_N = {F_min_N} N (the relay brakes harder after t_n)"),
                    )));
                }
                check("law.t_n_s", *t_n_s, TIME_S, "a time of the run").map_err(&ve)?;
                (
                    Box::new(Relay27::new(*F_min_N, *F_max_N, *t_n_s).map_err(&ve)?),
                    l_end,
                    (None, None),
                )
            }
        };
        let t0 = l0 / v0;
        let (stop, t_max) = match *stop_s {
            StopSection::Time { t_max_s } => (StopCondition::Time, t_max_s),
            StopSection::LengthAndRate {
                delta_l_m,
                delta_V_m_per_s,
                t_max_s,
            } => (
                StopCondition::LengthAndRate {
                    l_end,
                    delta_l: check(
                        "stop.delta_l_m",
                        delta_l_m,
                        Range::above(0.0, l_end),
                        "at most the end length",
                    )
                    .map_err(&ve)?,
                    delta_v: check(
                        "stop.delta_V_m_per_s",
                        delta_V_m_per_s,
                        DELTA_V_M_PER_S,
                        "a release rate",
                    )
                    .map_err(&ve)?,
                },
                t_max_s,
            ),
            StopSection::RateZero { t_max_s } => (StopCondition::RateZero, t_max_s),
        };
        check(
            "stop.t_max_s",
            t_max,
            Range::above(t0, MAX_RUN_S),
            &format!(
                "after the start t0 = L0/V0 = {} s, at most 1e7 s",
                crate::params::format_value(t0)
            ),
        )
        .map_err(&ve)?;
        if let LawSection::Relay27 { t_n_s, .. } = &law_s {
            if *t_n_s >= t_max {
                return Err(ve(ParamError::new(
                    "law.t_n_s",
                    *t_n_s,
                    format!(
                        "must be before stop.t_max_s = {t_max} s (the relay would never switch)"
                    ),
                )));
            }
        }
        let dt_out = check(
            "output.dt_s",
            self.file.output.dt_s,
            Range::closed(t_max / MAX_ROWS, t_max),
            "at most 1e6 rows up to stop.t_max_s",
        )
        .map_err(&ve)?;
        let law: Arc<dyn TensionLaw> = Arc::from(law);
        let comparison = match &self.file.comparison {
            None => None,
            Some(c) => {
                let rho = check(
                    "comparison.rho_kg_per_km",
                    c.rho_kg_per_km,
                    RHO_KG_PER_KM,
                    "0 (weightless) to a steel cable",
                )
                .map_err(&ve)?
                    * 1e-3;
                let csys = sys.with_rho(rho).map_err(&ve)?;
                if csys.rho() * l_end >= csys.m1_0() {
                    return Err(ve(ParamError::new(
                        "comparison.rho_kg_per_km",
                        c.rho_kg_per_km,
                        format!(
                            "a tether of law.L_end_km at this density would weigh {} kg, not less than system.m1_kg",
                            crate::params::format_value(csys.rho() * l_end)
                        ),
                    )));
                }
                let cmodel = NominalModel::new(csys, orbit);
                let claw: Box<dyn TensionLaw> = match &law_s {
                    LawSection::Law24 {
                        a,
                        b,
                        F_min_N,
                        F_max_N,
                        ..
                    } => {
                        let ve_sys = if c.law == ComparisonLaw::OwnVe {
                            csys
                        } else {
                            sys
                        };
                        Box::new(
                            Law24::new(*a, *b, l_end, orbit.omega(), ve_sys, *F_min_N, *F_max_N)
                                .map_err(&ve)?,
                        )
                    }
                    LawSection::Relay27 {
                        F_min_N,
                        F_max_N,
                        t_n_s,
                        ..
                    } => Box::new(Relay27::new(*F_min_N, *F_max_N, *t_n_s).map_err(&ve)?),
                };
                Some(Comparison {
                    model: cmodel,
                    law: Arc::from(claw),
                    section: c.clone(),
                })
            }
        };
        Ok(NominalScenario {
            deployment: Deployment {
                model,
                law,
                initial,
                spec: ProgramSpec {
                    stop,
                    t0,
                    t_max,
                    rtol,
                },
                l_end,
            },
            law_section: law_s,
            rate_limits,
            dt_out,
            comparison,
        })
    }
}

/// The relay boundary-value problem of a law (27) scenario ([`NominalScenario::relay_case`]): the problem
/// (model, initial state, F_min, L_end, t_max and rtol of the scenario) and the scenario's own F_min, F_max
/// (N) and t_n (s).
#[derive(Debug, Clone)]
pub struct RelayCase {
    /// The boundary-value problem (V = 0 exactly at L_end).
    pub problem: RelayProblem,
    /// `law.F_min_N`, N.
    pub f_min: f64,
    /// `law.F_max_N`, N.
    pub f_max: f64,
    /// `law.t_n_s`, s.
    pub t_n: f64,
}

impl NominalScenario {
    /// The relay boundary-value problem of this scenario, `None` when its law is not relay27 (the caller
    /// says which command needed one). The one construction used by `relay-bvp`, the report's design
    /// section and the Python module.
    pub fn relay_case(&self) -> Option<Result<RelayCase, ParamError>> {
        let LawSection::Relay27 {
            F_min_N: f_min,
            F_max_N: f_max,
            t_n_s: t_n,
            ..
        } = self.law_section
        else {
            return None;
        };
        let d = &self.deployment;
        Some(
            RelayProblem::new(
                d.model,
                d.initial,
                f_min,
                d.l_end,
                d.spec.t_max,
                d.spec.rtol,
            )
            .map(|problem| RelayCase {
                problem,
                f_min,
                f_max,
                t_n,
            }),
        )
    }

    /// The problem of a nominal scenario with law (24): its model, initial state, L_end, F_min_N (the clamp;
    /// required), F_max_N (here a constraint), V_min/V_max, stop tolerances, t_max and rtol; default bounds.
    /// The scenario's stop condition must be `length_and_rate`.
    pub fn tuning_problem(&self) -> Result<TuningProblem, TuningError> {
        let sc = self;
        let LawSection::Law24 {
            F_min_N, F_max_N, ..
        } = &sc.law_section
        else {
            return Err(ParamError::choice(
                "law.kind",
                "relay27",
                "tuning needs law kind = \"law24\"",
            )
            .into());
        };
        let f_min = F_min_N.ok_or_else(|| {
            ParamError::choice(
                "law.F_min_N",
                "(missing)",
                "is required for tuning (the lower limit F_min of (26), applied as the clamp)",
            )
        })?;
        let StopCondition::LengthAndRate {
            delta_l, delta_v, ..
        } = sc.deployment.spec.stop
        else {
            return Err(ParamError::choice(
                "stop.kind",
                match sc.deployment.spec.stop {
                    StopCondition::Time => "time",
                    StopCondition::RateZero => "rate_zero",
                    StopCondition::LengthAndRate { .. } => "length_and_rate",
                },
                "tuning needs kind = \"length_and_rate\" (the criterion is the time the stop condition is met)",
            )
            .into());
        };
        let d = &sc.deployment;
        let mut p = TuningProblem::new(d.model, d.l_end, d.initial.l_dot, f_min);
        p.initial = d.initial;
        p.f_max = *F_max_N;
        (p.v_min, p.v_max) = sc.rate_limits;
        p.delta_l = delta_l;
        p.delta_v = delta_v;
        p.t_max = d.spec.t_max;
        p.rtol = d.spec.rtol;
        p.validate()?;
        Ok(p)
    }
}

impl Scenario {
    /// `law.L_end_km` (km, as written) checked and converted to m: in [1 m, 10,000 km], longer than
    /// `initial.L0_m` = `l0` (m), lighter than body 1 (rho L < m1^0), shorter than the orbit's altitude
    /// (the tether must stay above the surface).
    fn end_length(&self, l_end_km: f64, l0: f64) -> Result<f64, ScenarioError> {
        let ve = value_err(&self.path);
        check("law.L_end_km", l_end_km, LENGTH_KM, "1 m to 10,000 km").map_err(&ve)?;
        let s = &self.file.system;
        let rho = s.rho_kg_per_km; // kg/km
        if rho * l_end_km >= s.m1_kg {
            return Err(ve(ParamError::new(
                "law.L_end_km",
                l_end_km,
                format!(
                    "a tether this long weighs {} kg (system.rho_kg_per_km x L), not less than the mass on board \
                     system.m1_kg = {} kg: must be < {} km",
                    crate::params::format_value(rho * l_end_km),
                    s.m1_kg,
                    crate::params::format_value(s.m1_kg / rho)
                ),
            )));
        }
        if l_end_km >= self.file.orbit.altitude_km {
            return Err(ve(ParamError::new(
                "law.L_end_km",
                l_end_km,
                format!(
                    "must be below orbit.altitude_km = {} km (the tether must stay above the surface)",
                    self.file.orbit.altitude_km
                ),
            )));
        }
        if l0 >= l_end_km * 1e3 {
            return Err(ve(ParamError::new(
                "initial.L0_m",
                l0,
                format!("must be below law.L_end_km = {l_end_km} km"),
            )));
        }
        Ok(l_end_km * 1e3)
    }
}
