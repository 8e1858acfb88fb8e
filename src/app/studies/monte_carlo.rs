//! Monte Carlo of the separation errors: the separation speed and both direction angles drawn from the
//! distributions of the scenario's `[monte_carlo]` section, with a seed; percentiles and histograms of the
//! final length error, the final swing amplitude and the end point's position error.
//!
//! Reproducibility: all samples are drawn first, in order, from one ChaCha8 generator seeded with the
//! scenario's seed (speed, in-plane angle, out-of-plane angle for each run in turn); the runs are then
//! made in parallel and collected in order. The same seed gives identical results on any number of
//! threads.

use super::{run_all, Outcome, StudyError, Variant};
use crate::chain::case::ChainCase;
use crate::params::ParamError;
use crate::scenario::schema::Distribution;
pub use crate::scenario::MonteCarloSpec;
use rand::SeedableRng;
use rand_distr::{Distribution as _, Normal, Uniform};

/// The samples (speed m/s, in-plane error deg, out-of-plane error deg) about the centre `(v0, a, b)`.
pub fn samples(
    spec: &MonteCarloSpec,
    centre: (f64, f64, f64),
) -> Result<Vec<(f64, f64, f64)>, ParamError> {
    spec.validate()?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(spec.seed);
    let unit: Box<dyn Fn(&mut rand_chacha::ChaCha8Rng) -> f64> = match spec.spread {
        Distribution::Normal => {
            let d = Normal::new(0.0, 1.0).expect("unit normal");
            Box::new(move |r| d.sample(r))
        }
        Distribution::Uniform => {
            let d = Uniform::new_inclusive(-1.0, 1.0).expect("unit interval");
            Box::new(move |r| d.sample(r))
        }
    };
    let mut out = Vec::with_capacity(spec.runs);
    for _ in 0..spec.runs {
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
        out.push((v, a, b));
    }
    Ok(out)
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

/// The result of a Monte Carlo study.
#[derive(Debug, Clone)]
pub struct MonteCarlo {
    /// The samples (m/s, deg, deg), in order.
    pub samples: Vec<(f64, f64, f64)>,
    /// One outcome per sample.
    pub outcomes: Vec<Outcome>,
}

/// The three reported quantities of a run: |final length error| (m), final in-plane swing amplitude
/// (deg), end point's position error (m).
pub fn reported(o: &Outcome) -> [f64; 3] {
    [
        o.errors.final_length_error_m.abs(),
        o.swing.in_plane_rad.to_degrees(),
        o.errors.end_body_offset_m,
    ]
}

/// Names and units of [`reported`].
pub const REPORTED: [(&str, &str); 3] = [
    ("final length error abs(l - L)", "m"),
    ("final in-plane swing amplitude", "deg"),
    ("end point position error", "m"),
];

/// Draw the samples about the nominal separation (the scenario's speed, no direction error) and run them
/// (in parallel).
pub fn monte_carlo(
    base: &ChainCase,
    spec: &MonteCarloSpec,
    done: &(dyn Fn() + Sync),
) -> Result<MonteCarlo, StudyError> {
    // about the nominal separation: the scenario's speed, no direction error (the scenario's own
    // direction error, if any, is one case of its own, not the centre of the distribution)
    let centre = (base.separation.v0, 0.0, 0.0);
    let samples = samples(spec, centre)?;
    let variants: Vec<Variant> = samples
        .iter()
        .map(|&(v, a, b)| Variant::Separation(v, a, b))
        .collect();
    let outcomes = run_all(base, &variants, false, done)?;
    Ok(MonteCarlo { samples, outcomes })
}

/// CSV of the samples and their outcomes.
pub fn monte_carlo_csv(mc: &MonteCarlo) -> String {
    let mut s = String::from(
        "run,V0_m_per_s,d_theta_deg,d_beta_deg,final_length_error_m,final_rate_error_m_per_s,max_length_error_m,\
         swing_in_plane_deg,swing_out_of_plane_deg,end_body_offset_m\n",
    );
    for (i, ((v, a, b), o)) in mc.samples.iter().zip(&mc.outcomes).enumerate() {
        s.push_str(&format!(
            "{i},{v:.9e},{a:.9e},{b:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e}\n",
            o.errors.final_length_error_m,
            o.errors.final_rate_error_m_per_s,
            o.errors.max_length_error_m,
            o.swing.in_plane_rad.to_degrees(),
            o.swing.out_of_plane_rad.to_degrees(),
            o.errors.end_body_offset_m
        ));
    }
    s
}
