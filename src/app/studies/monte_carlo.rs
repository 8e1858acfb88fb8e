//! Monte Carlo of the separation errors: the separation speed and both direction angles drawn from the
//! distributions of the scenario's `[monte_carlo]` section, with a seed; percentiles and distributions of
//! the final length error, the final swing amplitude and the end point's position error.
//!
//! Reproducibility: run i draws its sample from its own stream of a ChaCha8 generator seeded with the
//! scenario's seed (stream i: speed, in-plane angle, out-of-plane angle, redrawing the speed while it is
//! not positive), so any subset of the runs, on any number of threads or machines, gives the same samples
//! as the whole study ([`sample`]). A run that fails is recorded with its error, never dropped. With a
//! sampled controller (`[controller]`), run i's measurement noise is stream i of the controller's seed.

use super::{run_case, StudyError, Variant};
use crate::chain::case::ChainCase;
use crate::chain::measures::{ChainErrors, Swing};
use crate::control::sampled::ControllerSpec;
use crate::params::ParamError;
use crate::scenario::schema::Distribution;
pub use crate::scenario::MonteCarloSpec;
use rand::SeedableRng;
use rand_distr::{Distribution as _, Normal, Uniform};

/// The sample of run `index` (speed m/s, in-plane error deg, out-of-plane error deg) about the centre
/// `(v0, a, b)`: from stream `index` of the generator seeded with `spec.seed`.
pub fn sample(
    spec: &MonteCarloSpec,
    centre: (f64, f64, f64),
    index: usize,
) -> Result<(f64, f64, f64), ParamError> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(spec.seed);
    rng.set_stream(index as u64);
    let normal = Normal::new(0.0, 1.0).expect("unit normal");
    let uniform = Uniform::new_inclusive(-1.0, 1.0).expect("unit interval");
    let unit = |r: &mut rand_chacha::ChaCha8Rng| match spec.spread {
        Distribution::Normal => normal.sample(r),
        Distribution::Uniform => uniform.sample(r),
    };
    let mut v = centre.0 + spec.v0_spread * unit(&mut rng);
    let mut tries = 0;
    while v <= 0.0 {
        tries += 1;
        if tries > 1000 {
            return Err(ParamError::new(
                "monte_carlo.V0_spread_m_per_s",
                spec.v0_spread,
                "too wide: the separation speed keeps coming out non-positive",
            ));
        }
        v = centre.0 + spec.v0_spread * unit(&mut rng);
    }
    let a = centre.1 + spec.d_theta_spread_deg * unit(&mut rng);
    let b = centre.2 + spec.d_beta_spread_deg * unit(&mut rng);
    Ok((v, a, b))
}

/// The samples of all `spec.runs` runs about the centre `(v0, a, b)`, in order ([`sample`]).
pub fn samples(
    spec: &MonteCarloSpec,
    centre: (f64, f64, f64),
) -> Result<Vec<(f64, f64, f64)>, ParamError> {
    spec.validate()?;
    (0..spec.runs).map(|i| sample(spec, centre, i)).collect()
}

/// The percentile `q` (0..=100) of `values` by linear interpolation between order statistics (NaN if
/// empty).
pub fn percentile(values: &[f64], q: f64) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let pos = q.clamp(0.0, 100.0) / 100.0 * (v.len() - 1) as f64;
    let (i, f) = (pos.floor() as usize, pos - pos.floor());
    if i + 1 < v.len() {
        v[i] + f * (v[i + 1] - v[i])
    } else {
        v[i]
    }
}

/// What a Monte Carlo keeps of a successful run.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct McResult {
    /// The paper's error measures.
    pub errors: ChainErrors,
    /// The libration amplitudes at the end.
    pub swing: Swing,
    /// Points at the end.
    pub n_points: usize,
    /// Accepted steps.
    pub steps: usize,
}

/// One run of a Monte Carlo: its index, its sample and its result or error.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct McRun {
    /// Index of the run (its random stream).
    pub index: usize,
    /// Separation speed (m/s), in-plane and out-of-plane direction errors (deg).
    pub sample: (f64, f64, f64),
    /// The result, or why the run failed.
    pub result: Result<McResult, String>,
}

impl McRun {
    /// The three reported quantities of a successful run ([`REPORTED`]).
    pub fn reported(&self) -> Option<[f64; 3]> {
        self.result.as_ref().ok().map(|r| {
            [
                r.errors.final_length_error_m.abs(),
                r.swing.in_plane_rad.to_degrees(),
                r.errors.end_body_offset_m,
            ]
        })
    }
}

/// The result of a Monte Carlo study (or of a shard of one): its runs, in order of their index.
#[derive(Debug, Clone, PartialEq)]
pub struct MonteCarlo {
    /// The runs.
    pub runs: Vec<McRun>,
}

impl MonteCarlo {
    /// The reported quantities of the successful runs, in order.
    pub fn reported(&self) -> Vec<[f64; 3]> {
        self.runs.iter().filter_map(McRun::reported).collect()
    }

    /// The number of failed runs.
    pub fn failures(&self) -> usize {
        self.runs.iter().filter(|r| r.result.is_err()).count()
    }
}

/// Names and units of [`McRun::reported`]: |final length error| (m), final in-plane swing amplitude (deg),
/// end point's position error (m).
pub const REPORTED: [(&str, &str); 3] = [
    ("final length error abs(l - L)", "m"),
    ("final in-plane swing amplitude", "deg"),
    ("end point position error", "m"),
];

/// The centre of the distributions: the case's separation speed, no direction error (the case's own
/// direction error, if any, is one case of its own, not the centre of the distribution).
pub fn centre(base: &ChainCase) -> (f64, f64, f64) {
    (base.separation.v0, 0.0, 0.0)
}

/// Run the runs `indices` of the Monte Carlo `spec` about the case's nominal separation, in parallel,
/// in order, calling `done()` after each; a failing run is kept with its error.
pub fn monte_carlo_runs(
    base: &ChainCase,
    spec: &MonteCarloSpec,
    indices: std::ops::Range<usize>,
    done: &(dyn Fn() + Sync),
) -> Result<MonteCarlo, StudyError> {
    use rayon::prelude::*;
    spec.validate()?;
    let c = centre(base);
    let samples: Vec<(usize, (f64, f64, f64))> = indices
        .map(|i| sample(spec, c, i).map(|s| (i, s)))
        .collect::<Result<_, _>>()?;
    let runs = samples
        .par_iter()
        .map(|&(index, s)| {
            // a sampled controller's noise: stream `index` of its seed (the same on any thread count)
            let noisy;
            let case = match &base.controller {
                Some(c) => {
                    noisy = ChainCase {
                        controller: Some(ControllerSpec {
                            stream: index as u64,
                            ..*c
                        }),
                        ..base.clone()
                    };
                    &noisy
                }
                None => base,
            };
            let result = match run_case(case, &Variant::Separation(s.0, s.1, s.2), false) {
                Ok(o) => Ok(McResult {
                    errors: o.errors,
                    swing: o.swing,
                    n_points: o.n_points,
                    steps: o.steps,
                }),
                Err(e) => Err(e.to_string()),
            };
            done();
            McRun {
                index,
                sample: s,
                result,
            }
        })
        .collect();
    Ok(MonteCarlo { runs })
}

/// All the runs of the Monte Carlo `spec` ([`monte_carlo_runs`] over 0..runs).
pub fn monte_carlo(
    base: &ChainCase,
    spec: &MonteCarloSpec,
    done: &(dyn Fn() + Sync),
) -> Result<MonteCarlo, StudyError> {
    monte_carlo_runs(base, spec, 0..spec.runs, done)
}

/// The header of the Monte Carlo CSV.
pub const MC_CSV_HEADER: &str = "run,V0_m_per_s,d_theta_deg,d_beta_deg,final_length_error_m,\
final_rate_error_m_per_s,max_length_error_m,swing_in_plane_deg,swing_out_of_plane_deg,end_body_offset_m,error\n";

/// One run as a CSV row of [`MC_CSV_HEADER`] (a failed run: its sample, empty measures and the error).
pub fn mc_csv_row(r: &McRun) -> String {
    let (v, a, b) = r.sample;
    match &r.result {
        Ok(o) => format!(
            "{},{v:.9e},{a:.9e},{b:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},\n",
            r.index,
            o.errors.final_length_error_m,
            o.errors.final_rate_error_m_per_s,
            o.errors.max_length_error_m,
            o.swing.in_plane_rad.to_degrees(),
            o.swing.out_of_plane_rad.to_degrees(),
            o.errors.end_body_offset_m
        ),
        Err(e) => format!(
            "{},{v:.9e},{a:.9e},{b:.9e},,,,,,,\"{}\"\n",
            r.index,
            e.replace('"', "'").replace('\n', " ")
        ),
    }
}

/// CSV of the runs ([`MC_CSV_HEADER`], one [`mc_csv_row`] per run).
pub fn monte_carlo_csv(mc: &MonteCarlo) -> String {
    let mut s = String::from(MC_CSV_HEADER);
    for r in &mc.runs {
        s.push_str(&mc_csv_row(r));
    }
    s
}
