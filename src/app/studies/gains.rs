//! The gain design of the law (23) on a chain scenario (issue 15): the Monte Carlo objective of
//! `design::gains` and the evaluation of the designed and the paper's gains on fresh samples.
//!
//! # The objective
//! J(p_l, p_V) = the `percentile` (default 95th) of max_t |l - L| over the runs 0..n of the scenario's
//! `[monte_carlo]` of separation errors (speed and both direction angles, `monte_carlo::sample`), flown
//! by the ideal (continuous) law (23) with the gains (p_l, p_V). Every evaluation uses the same samples
//! (common random numbers: the same seed and run indices), so J is a deterministic function of the
//! gains, the same on any number of threads. A failed run counts as an infinite error (it makes J
//! infinite when it reaches the percentile). The sampled controller enters through the constraint of the
//! search (the least damping ratio of the linearised sampled loop at the scenario's T_s, delay and rate
//! window, `design::gains::StabilityConstraint`), not through the objective: a sampled run at 20 Hz
//! restarts the integration 1.2e6 times (about 5 s per run), too slow inside a search; the designed
//! gains are then flown with the scenario's `[controller]` on a fresh sample ([`evaluate`]).

use super::monte_carlo::{monte_carlo_runs, MonteCarloSpec};
use super::StudyError;
use crate::chain::case::ChainCase;
use crate::design::gains::StabilityConstraint;
use crate::design::loop_stability::{LoopPlant, RateMeasure};

/// The distributions of one gain set over one Monte Carlo sample.
#[derive(Debug, Clone, PartialEq)]
pub struct GainStats {
    /// p_l, N/m.
    pub p_l: f64,
    /// p_V, N s/m.
    pub p_v: f64,
    /// max_t |l - L| of each run, m (infinity: the run failed).
    pub max_length_error: Vec<f64>,
    /// The end body's offset from its nominal position at the end of each run, m (infinity: failed).
    pub end_body_offset: Vec<f64>,
    /// The failed runs' errors.
    pub failures: Vec<String>,
}

/// The percentile `q` (0..=100) of `values` by linear interpolation between order statistics, with
/// infinite values (failed runs) sorted last: infinite when an order statistic used is (NaN if empty).
pub fn tail_percentile(values: &[f64], q: f64) -> f64 {
    let mut v: Vec<f64> = values
        .iter()
        .map(|x| if x.is_nan() { f64::INFINITY } else { *x })
        .collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let pos = q.clamp(0.0, 100.0) / 100.0 * (v.len() - 1) as f64;
    let (i, f) = (pos.floor() as usize, pos - pos.floor());
    if i + 1 < v.len() && f > 0.0 {
        if v[i + 1].is_infinite() {
            return f64::INFINITY;
        }
        v[i] + f * (v[i + 1] - v[i])
    } else {
        v[i]
    }
}

impl GainStats {
    /// The percentile `q` of max |l - L|, m.
    pub fn length_percentile(&self, q: f64) -> f64 {
        tail_percentile(&self.max_length_error, q)
    }

    /// The percentile `q` of the end body's offset, m.
    pub fn offset_percentile(&self, q: f64) -> f64 {
        tail_percentile(&self.end_body_offset, q)
    }
}

/// The case with the gains (p_l, p_V) (N/m, N s/m) and the controller `sampled` (true: the scenario's
/// `[controller]`, false: the ideal law).
pub fn with_gains(base: &ChainCase, gains: (f64, f64), sampled: bool) -> ChainCase {
    let mut c = base.clone();
    c.spec.gains = gains;
    if !sampled {
        c.controller = None;
    }
    c
}

/// Fly the runs 0..`spec.runs` of the Monte Carlo `spec` with the gains (p_l, p_V), ideal or under the
/// scenario's controller (`sampled`), in parallel; `done()` after each run.
pub fn evaluate(
    base: &ChainCase,
    spec: &MonteCarloSpec,
    gains: (f64, f64),
    sampled: bool,
    done: &(dyn Fn() + Sync),
) -> Result<GainStats, StudyError> {
    let case = with_gains(base, gains, sampled);
    let mc = monte_carlo_runs(&case, spec, 0..spec.runs, done)?;
    let mut s = GainStats {
        p_l: gains.0,
        p_v: gains.1,
        max_length_error: Vec::with_capacity(mc.runs.len()),
        end_body_offset: Vec::with_capacity(mc.runs.len()),
        failures: Vec::new(),
    };
    for r in &mc.runs {
        match &r.result {
            Ok(o) => {
                s.max_length_error.push(o.errors.max_length_error_m);
                s.end_body_offset.push(o.errors.end_body_offset_m);
            }
            Err(e) => {
                s.max_length_error.push(f64::INFINITY);
                s.end_body_offset.push(f64::INFINITY);
                s.failures.push(format!("run {}: {e}", r.index));
            }
        }
    }
    Ok(s)
}

/// The fractions of the segment length at which the first section's rest length is taken for the
/// constraint's plants (the range the controller study draws its predicted onsets from).
pub const SECTION_FRACTIONS: [f64; 3] = [0.5, 0.75, 1.0];

/// The linearised plant of the case's mechanism with the first section at rest length `l_rest` (m), its
/// far end the reduced mass of the spacecraft (the chain's two-point phase).
pub fn plant(base: &ChainCase, l_rest: f64) -> LoopPlant {
    let (m1, m2) = (base.spec.sys.m1_0(), base.spec.sys.m2());
    LoopPlant {
        m_i: base.spec.params.m_i,
        k_s: base.spec.params.stiffness / l_rest,
        far_mass: m1 * m2 / (m1 + m2),
    }
}

/// The damping constraint of the case's sampled loop: its controller's period, delay and rate window
/// (`None` without a controller), the plants at [`SECTION_FRACTIONS`] of the segment, least damping
/// ratio `zeta_min`.
pub fn constraint(base: &ChainCase, zeta_min: f64) -> Option<StabilityConstraint> {
    let c = base.controller.as_ref()?;
    Some(StabilityConstraint {
        plants: SECTION_FRACTIONS
            .iter()
            .map(|f| plant(base, f * base.spec.segment))
            .collect(),
        period: c.sample_period,
        delay: c.delay,
        rate: RateMeasure::Difference(c.rate_window),
        zeta_min,
    })
}
