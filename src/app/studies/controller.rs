//! The sampled controller's study (issue 15): the case flown with the law (23) sampled at a list of
//! periods (no delay, exact measurements, rate over one sample), the paper's error measures of each
//! run beside the ideal loop's, and the stability boundary the linearised loop predicts
//! (`design::loop_stability`).

use crate::chain::case::ChainCase;
use crate::chain::measures::errors;
use crate::control::sampled::{ControllerSpec, Record};
use crate::design::loop_stability::{
    critical_period, spectral_radius, LoopPlant, RateMeasure, SampledLaw,
};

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

/// Run the case sampled at `period` (s) with each delay of `delays` (s), exact measurements, rate over
/// one sample, in parallel, in order; the points' `period` field holds the delay (and the first point,
/// `None`, is the ideal law).
pub fn delay_sweep(base: &ChainCase, period: f64, delays: &[f64]) -> Vec<PeriodPoint> {
    use rayon::prelude::*;
    let mut all: Vec<Option<f64>> = vec![None];
    all.extend(delays.iter().map(|d| Some(*d)));
    all.par_iter()
        .map(|d| {
            let ctl = d.map(|tau| ControllerSpec {
                delay: tau,
                ..ControllerSpec::sampled_only(period, base.spec.f_min)
            });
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
            PeriodPoint { period: *d, result }
        })
        .collect()
}

/// The critical delay (s) of the linearised loop of the case (as [`predicted_period`]) sampled at
/// `period` (s): the least delay at which the spectral radius reaches 1 (scan of (0, 1 s]); `None` if
/// unstable without delay or no onset below 1 s.
pub fn predicted_delay(base: &ChainCase, l_rest: f64, period: f64) -> Option<f64> {
    let plant = plant_at(base, l_rest);
    let law = SampledLaw {
        p_l: base.spec.gains.0,
        p_v: base.spec.gains.1,
        period,
        delay: 0.0,
        rate: RateMeasure::Difference(1),
    };
    crate::design::loop_stability::onset(
        |tau| spectral_radius(&plant, &SampledLaw { delay: tau, ..law }),
        0.0,
        1.0,
        1000,
    )
}

fn plant_at(base: &ChainCase, l_rest: f64) -> LoopPlant {
    let (m1, m2) = (base.spec.sys.m1_0(), base.spec.sys.m2());
    LoopPlant {
        m_i: base.spec.params.m_i,
        k_s: base.spec.params.stiffness / l_rest,
        far_mass: m1 * m2 / (m1 + m2),
    }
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
    let fb =
        crate::control::feedback::Feedback::new(&prog, spec.gains.0, spec.gains.1, spec.sys.rho());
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

/// The stability boundary of the sampled loop, predicted by the linearisation and found by simulation
/// (`validation/CONTROL.md` section 3), in one parameter x of the controller (the sampling period or
/// the delay).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryCheck {
    /// The predicted onset at the window's first and last first-section lengths.
    pub predicted: (f64, f64),
    /// The simulated onset (bisection).
    pub simulated: f64,
    /// The first section's length at the window's end, m.
    pub l_last: f64,
}

impl BoundaryCheck {
    /// The distance of the simulated onset from the predicted range (0 inside it), in units of x.
    pub fn outside(&self) -> f64 {
        let (a, b) = (
            self.predicted.0.min(self.predicted.1),
            self.predicted.0.max(self.predicted.1),
        );
        (a - self.simulated).max(self.simulated - b).max(0.0)
    }
}

/// The boundary in x of the case's loop, predicted and simulated: the chain with two points from
/// l = 2 km (before the first insertion), ideal separation, 300 s, the controller `ctl(x)`. A value x is
/// unstable in simulation when the high-passed rate error (sample-to-sample change of V_l - V) in the
/// last 50 s exceeds 1 % of that in the first 50 s (stable runs decay to 1e-6 of it, unstable ones
/// keep a limit cycle bounded by the brake's limits); bisection in `bracket` (stable, unstable) to
/// 1e-4 of its width. `predicted(k_s plant)` gives the linearised onset for a plant.
pub fn boundary_check(
    base: &ChainCase,
    ctl: &(dyn Fn(f64) -> ControllerSpec + Sync),
    bracket: (f64, f64),
    predicted: &dyn Fn(&LoopPlant) -> Option<f64>,
) -> Result<BoundaryCheck, String> {
    let mut case = base.clone();
    case.separation = case.ideal_separation();
    let l0 = 2000.0;
    case.separation.l0 = l0;
    case.deployment.initial.l = l0;
    case.deployment.spec.t0 = l0 / case.deployment.initial.l_dot;
    let prog = case.deployment.program().map_err(|e| e.to_string())?;
    let mut spec = case.spec.clone();
    spec.t_end = prog.t_start() + 300.0;
    let fb =
        crate::control::feedback::Feedback::new(&prog, spec.gains.0, spec.gains.1, spec.sys.rho());
    let t0 = prog.t_start();
    let sim = |x: f64| -> Result<(f64, f64), String> {
        let (run, log) = crate::chain::controller::simulate_sampled(
            &spec,
            &fb,
            &ctl(x),
            &case.separation,
            case.deployment.l_end,
            |_| {},
        )
        .map_err(|e| e.to_string())?;
        let e: Vec<(f64, f64)> = log
            .iter()
            .map(|r| (r.t - t0, r.v_true - prog.at(r.t).v()))
            .collect();
        let hp: Vec<(f64, f64)> = e.windows(2).map(|w| (w[1].0, w[1].1 - w[0].1)).collect();
        let block = |a: f64, b: f64| {
            hp.iter()
                .filter(|x| x.0 >= a && x.0 < b)
                .map(|x| x.1.abs())
                .fold(0.0, f64::max)
        };
        Ok((
            block(250.0, 300.0) / block(0.0, 50.0),
            run.samples.last().map_or(l0, |s| s.l),
        ))
    };
    let (lo0, hi0) = bracket;
    let (r_lo, l_last) = sim(lo0)?;
    let (r_hi, _) = sim(hi0)?;
    if !(r_lo < 0.01 && r_hi >= 0.01) {
        return Err(format!(
            "the bracket ({lo0}, {hi0}) does not hold the onset (decay ratios {r_lo:.3e}, {r_hi:.3e})"
        ));
    }
    let (mut lo, mut hi) = bracket;
    while hi - lo > 1e-4 * (hi0 - lo0) {
        let m = 0.5 * (lo + hi);
        if sim(m)?.0 >= 0.01 {
            hi = m;
        } else {
            lo = m;
        }
    }
    let p = |l: f64| predicted(&plant_at(&case, l)).ok_or("no predicted onset".to_string());
    Ok(BoundaryCheck {
        predicted: (p(l0)?, p(l_last)?),
        simulated: 0.5 * (lo + hi),
        l_last,
    })
}

/// [`boundary_check`] in the sampling period (no delay, exact measurements, rate over one sample),
/// bracket (0.06, 0.09) s; predicted by [`critical_period`].
pub fn period_boundary(base: &ChainCase) -> Result<BoundaryCheck, String> {
    let f_min = base.spec.f_min;
    let gains = base.spec.gains;
    boundary_check(
        base,
        &|ts| ControllerSpec::sampled_only(ts, f_min),
        (0.06, 0.09),
        &|plant| {
            critical_period(
                plant,
                &SampledLaw {
                    p_l: gains.0,
                    p_v: gains.1,
                    period: 0.01,
                    delay: 0.0,
                    rate: RateMeasure::Difference(1),
                },
                1e-3,
                0.3,
            )
        },
    )
}

/// [`boundary_check`] in the delay at the sampling period `period` (s; exact measurements, rate over
/// one sample), bracket `bracket` (s); predicted as in [`predicted_delay`].
pub fn delay_boundary(
    base: &ChainCase,
    period: f64,
    bracket: (f64, f64),
) -> Result<BoundaryCheck, String> {
    let f_min = base.spec.f_min;
    let gains = base.spec.gains;
    boundary_check(
        base,
        &|tau| ControllerSpec {
            delay: tau,
            ..ControllerSpec::sampled_only(period, f_min)
        },
        bracket,
        &|plant| {
            let law = SampledLaw {
                p_l: gains.0,
                p_v: gains.1,
                period,
                delay: 0.0,
                rate: RateMeasure::Difference(1),
            };
            crate::design::loop_stability::onset(
                |tau| spectral_radius(plant, &SampledLaw { delay: tau, ..law }),
                0.0,
                1.0,
                1000,
            )
        },
    )
}
