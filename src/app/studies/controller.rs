//! The sampled controller's study (issue 15): the case flown with the law (23) sampled at a list of
//! periods (no delay, exact measurements, rate over one sample), the paper's error measures of each
//! run beside the ideal loop's, and the stability boundary the linearised loop predicts
//! (`design::loop_stability`).

use crate::chain::case::ChainCase;
use crate::chain::measures::errors;
use crate::control::sampled::{ControllerSpec, Record};
use crate::design::loop_stability::{critical_period, LoopPlant, RateMeasure, SampledLaw};

/// One run of the sweep: the period and the measures, or the run's error.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodPoint {
    /// Sampling period T_s, s (`None`: the ideal continuous law).
    pub period: Option<f64>,
    /// max |l - L| (m), max |V_l - V| (m/s), final l - L (m), or why the run failed.
    pub result: Result<(f64, f64, f64), String>,
}

/// Run the case ideal and sampled at each of `periods` (s), in parallel, in order.
pub fn period_sweep(base: &ChainCase, periods: &[f64]) -> Vec<PeriodPoint> {
    use rayon::prelude::*;
    let mut all: Vec<Option<f64>> = vec![None];
    all.extend(periods.iter().map(|p| Some(*p)));
    all.par_iter()
        .map(|p| {
            let ctl = p.map(|ts| ControllerSpec::sampled_only(ts, base.spec.f_min));
            let result = base
                .run_controlled(&base.spec, &base.separation, ctl.as_ref(), |_, _| {})
                .map(|(prog, run, _)| {
                    let e = errors(&base.spec, &prog, &run);
                    (
                        e.max_length_error_m,
                        e.max_rate_error_m_per_s,
                        e.final_length_error_m,
                    )
                })
                .map_err(|e| e.to_string());
            PeriodPoint { period: *p, result }
        })
        .collect()
}

/// The onset period T_c (s) of the linearised loop of the case's mechanism and gains with the first
/// section at rest length `l_rest` (m), its far end the reduced mass of the spacecraft (the chain's
/// two-point phase), rate over one sample, no delay; `None` if no onset below 1 s.
pub fn predicted_period(base: &ChainCase, l_rest: f64) -> Option<f64> {
    let (m1, m2) = (base.spec.sys.m1_0(), base.spec.sys.m2());
    let plant = LoopPlant {
        m_i: base.spec.params.m_i,
        k_s: base.spec.params.stiffness / l_rest,
        far_mass: m1 * m2 / (m1 + m2),
    };
    let law = SampledLaw {
        p_l: base.spec.gains.0,
        p_v: base.spec.gains.1,
        period: 0.01,
        delay: 0.0,
        rate: RateMeasure::Difference(1),
    };
    critical_period(&plant, &law, 1e-4, 1.0)
}

/// The controller's record of every sample, and the program's (L, V) (m, m/s) at each sample time.
pub type History = (Vec<Record>, Vec<(f64, f64)>);

/// The first `t_len` seconds of the case under `ctl`: the controller's record of every sample and the
/// program's length and rate at each sample time (m, m/s).
pub fn history(base: &ChainCase, ctl: &ControllerSpec, t_len: f64) -> Result<History, String> {
    let prog = base.deployment.program().map_err(|e| e.to_string())?;
    let mut spec = base.spec.clone();
    spec.t_end = prog.t_start() + t_len;
    let fb = crate::control::feedback::Feedback {
        program: &prog,
        p_l: spec.gains.0,
        p_v: spec.gains.1,
        rho: spec.sys.rho(),
    };
    let (_, log) = crate::chain::controller::simulate_sampled(
        &spec,
        &fb,
        ctl,
        &base.separation,
        base.deployment.l_end,
        |_| {},
    )
    .map_err(|e| e.to_string())?;
    let nominal = log.iter().map(|r| fb.nominal(r.t)).collect();
    Ok((log, nominal))
}
