//! A nominal scenario (`kind = "nominal"`, and the nominal part of a chain scenario): `[system]`, `[orbit]`,
//! `[initial]`, `[law]`, `[stop]`, `[solver]`, `[output]`, `[comparison]` -> a [`Deployment`] of the core
//! with its comparison run and output settings, in SI.

use super::schema::{ComparisonLaw, ComparisonSection, LawSection, StopSection};
use super::{pos, value_err, Scenario, ScenarioError};
use crate::control::laws::{Law24, Relay27, TensionLaw};
use crate::control::program::{Deployment, ProgramSpec, StopCondition};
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
        let init = self
            .file
            .initial
            .as_ref()
            .ok_or_else(|| self.missing("initial", "nominal\" or \"chain"))?;
        let law_s = self
            .file
            .law
            .clone()
            .ok_or_else(|| self.missing("law", "nominal\" or \"chain"))?;
        let stop_s = self
            .file
            .stop
            .as_ref()
            .ok_or_else(|| self.missing("stop", "nominal\" or \"chain"))?;
        let v0 = pos("initial.V0_m_per_s", init.V0_m_per_s).map_err(&ve)?;
        let l0 = pos("initial.L0_m", init.L0_m).map_err(&ve)?;
        for (k, v) in [
            ("initial.theta0_deg", init.theta0_deg),
            ("initial.beta0_deg", init.beta0_deg),
            ("initial.theta_dot0_deg_per_s", init.theta_dot0_deg_per_s),
            ("initial.beta_dot0_deg_per_s", init.beta_dot0_deg_per_s),
        ] {
            crate::params::finite(k, v).map_err(&ve)?;
        }
        if init.theta0_deg.abs() >= 89.0 {
            return Err(ve(ParamError::new(
                "initial.theta0_deg",
                init.theta0_deg,
                "must be within (-89, 89) deg",
            )));
        }
        let initial = NominalState {
            l: l0,
            l_dot: v0,
            theta: init.theta0_deg.to_radians(),
            theta_dot: init.theta_dot0_deg_per_s.to_radians(),
            beta: init.beta0_deg.to_radians(),
            beta_dot: init.beta_dot0_deg_per_s.to_radians(),
        };
        let rtol = self.file.solver.rtol;
        if !(1e-14..=1e-3).contains(&rtol) {
            return Err(ve(ParamError::new(
                "solver.rtol",
                rtol,
                "must be in [1e-14, 1e-3]",
            )));
        }
        let dt_out = pos("output.dt_s", self.file.output.dt_s).map_err(&ve)?;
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
                let l_end = pos("law.L_end_km", *L_end_km).map_err(&ve)? * 1e3;
                sys.check_length("law.L_end_km", l_end).map_err(&ve)?;
                for (k, v) in [
                    ("law.V_min_m_per_s", V_min_m_per_s),
                    ("law.V_max_m_per_s", V_max_m_per_s),
                ] {
                    if let Some(v) = v {
                        pos(k, *v).map_err(&ve)?;
                    }
                }
                let law = Law24::new(*a, *b, l_end, orbit.omega(), sys, *F_min_N, *F_max_N)
                    .map_err(&ve)?;
                (Box::new(law), l_end, (*V_min_m_per_s, *V_max_m_per_s))
            }
            LawSection::Relay27 {
                F_min_N,
                F_max_N,
                t_n_s,
                L_end_km,
            } => {
                let l_end = pos("law.L_end_km", *L_end_km).map_err(&ve)? * 1e3;
                sys.check_length("law.L_end_km", l_end).map_err(&ve)?;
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
                    delta_l: pos("stop.delta_l_m", delta_l_m).map_err(&ve)?,
                    delta_v: pos("stop.delta_V_m_per_s", delta_V_m_per_s).map_err(&ve)?,
                },
                t_max_s,
            ),
            StopSection::RateZero { t_max_s } => (StopCondition::RateZero, t_max_s),
        };
        pos("stop.t_max_s", t_max).map_err(&ve)?;
        if t_max <= t0 {
            return Err(ve(ParamError::new(
                "stop.t_max_s",
                t_max,
                format!("must be after the start t0 = L0/V0 = {t0} s"),
            )));
        }
        let law: Arc<dyn TensionLaw> = Arc::from(law);
        let comparison = match &self.file.comparison {
            None => None,
            Some(c) => {
                let rho = crate::params::non_negative("comparison.rho_kg_per_km", c.rho_kg_per_km)
                    .map_err(&ve)?
                    * 1e-3;
                let csys = sys.with_rho(rho).map_err(&ve)?;
                csys.check_length("law.L_end_km", l_end).map_err(&ve)?;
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

impl NominalScenario {
    /// The problem of a nominal scenario with law (24): its model, initial state, L_end, F_min_N (the clamp;
    /// required), F_max_N (here a constraint), V_min/V_max, stop tolerances, t_max and rtol; default bounds.
    /// The scenario's stop condition must be `length_and_rate`.
    pub fn tuning_problem(&self) -> Result<TuningProblem, TuningError> {
        let sc = self;
        let LawSection::Law24 {
            F_min_N, F_max_N, ..
        } = &sc.law_section
        else {
            return Err(
                ParamError::new("law.kind", f64::NAN, "tuning needs law kind = \"law24\"").into(),
            );
        };
        let f_min = F_min_N.ok_or_else(|| {
            ParamError::new(
                "law.F_min_N",
                f64::NAN,
                "is required for tuning (the lower limit F_min of (26), applied as the clamp)",
            )
        })?;
        let StopCondition::LengthAndRate {
            delta_l, delta_v, ..
        } = sc.deployment.spec.stop
        else {
            return Err(ParamError::new(
                "stop.kind",
                f64::NAN,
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
