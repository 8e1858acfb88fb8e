//! Convergence of the chain model in the number of points: the paper's measures against the segment
//! length, the observed order of convergence and a Richardson-extrapolated limit.
//!
//! For a measure Q(h) with Q(h) = Q* + C h^p + o(h^p), three segment lengths h, r h, r^2 h give
//! p = ln[(Q(r^2 h) - Q(r h)) / (Q(r h) - Q(h))] / ln r and Q* = Q(h) + (Q(h) - Q(r h)) / (r^p - 1).
//! [`richardson`] uses the three finest lengths of the study (they must form a geometric sequence);
//! when the differences change sign the measure is not yet in its asymptotic range and no rate is given.

use super::{run_all, Measure, Outcome, StudyError, Variant};
use crate::chain::case::ChainCase;

/// The observed order and extrapolated limit of one measure.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Extrapolation {
    /// Observed order p (None when the three differences are not monotone).
    pub rate: Option<f64>,
    /// Richardson limit Q* (None without a rate).
    pub limit: Option<f64>,
    /// Error estimate of the finest value, |Q(h) - Q*|.
    pub finest_error: Option<f64>,
}

/// Richardson extrapolation from three values at h, r h, r^2 h (`q = [Q(h), Q(r h), Q(r^2 h)]`).
/// A rate is reported only for monotone convergence, (Q(r^2 h) - Q(r h)) / (Q(r h) - Q(h)) > 0; a zero
/// difference (converged to round-off) gives rate None, limit Q(h).
pub fn richardson(q: [f64; 3], r: f64) -> Extrapolation {
    let (d1, d2) = (q[1] - q[0], q[2] - q[1]);
    if d1 == 0.0 {
        return Extrapolation {
            rate: None,
            limit: Some(q[0]),
            finest_error: Some(0.0),
        };
    }
    let ratio = d2 / d1;
    if !(ratio > 0.0 && ratio.is_finite()) || ratio == 1.0 {
        return Extrapolation {
            rate: None,
            limit: None,
            finest_error: None,
        };
    }
    let p = ratio.ln() / r.ln();
    let limit = q[0] - d1 / (r.powf(p) - 1.0);
    Extrapolation {
        rate: Some(p),
        limit: Some(limit),
        finest_error: Some((q[0] - limit).abs()),
    }
}

/// The result of a convergence study.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Convergence {
    /// Segment lengths, m, as given (coarsest first).
    pub segments: Vec<f64>,
    /// One outcome per segment length.
    pub outcomes: Vec<Outcome>,
    /// Per measure of [`Measure::STUDIED`] (by name): its extrapolation from the three finest lengths.
    pub fits: Vec<(String, Extrapolation)>,
}

/// Run the scenario at each segment length (in parallel) and extrapolate. The three finest lengths must
/// form a geometric sequence (e.g. 1, 0.5, 0.25 km).
pub fn convergence(
    base: &ChainCase,
    segments: &[f64],
    done: &(dyn Fn() + Sync),
) -> Result<Convergence, StudyError> {
    if segments.len() < 3 {
        return Err(crate::params::ParamError::new(
            "segments",
            segments.len() as f64,
            "need at least three segment lengths",
        )
        .into());
    }
    let mut sorted = segments.to_vec();
    sorted.sort_by(|a, b| b.total_cmp(a));
    let k = sorted.len();
    let (h, rh, r2h) = (sorted[k - 1], sorted[k - 2], sorted[k - 3]);
    let r = rh / h;
    if ((r2h / rh) - r).abs() > 1e-9 * r || r <= 1.0 {
        return Err(crate::params::ParamError::new(
            "segments",
            r2h,
            format!("the three finest ({r2h}, {rh}, {h} m) must form a geometric sequence"),
        )
        .into());
    }
    let variants: Vec<Variant> = sorted.iter().map(|&s| Variant::Segment(s)).collect();
    let outcomes = run_all(base, &variants, false, done)?;
    let fits = Measure::STUDIED
        .iter()
        .map(|&m| {
            let q = [
                outcomes[k - 1].measure(m),
                outcomes[k - 2].measure(m),
                outcomes[k - 3].measure(m),
            ];
            (m.name().to_string(), richardson(q, r))
        })
        .collect();
    Ok(Convergence {
        segments: sorted,
        outcomes,
        fits,
    })
}
