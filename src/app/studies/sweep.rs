//! One-parameter sweeps of a chain scenario: the mechanism inertia, the separation speed, and the in-plane
//! and out-of-plane separation direction errors.

use super::{run_all, Outcome, StudyError, Variant};
use crate::chain::case::ChainCase;
pub use crate::scenario::plan::SweepParam;

/// The variant of a chain case at value `v` of a swept parameter.
pub fn variant(param: SweepParam, v: f64) -> Variant {
    match param {
        SweepParam::MechanismInertia => Variant::MechanismInertia(v),
        SweepParam::SeparationSpeed => Variant::SeparationSpeed(v),
        SweepParam::InPlane => Variant::InPlaneError(v),
        SweepParam::OutOfPlane => Variant::OutOfPlaneError(v),
    }
}

/// One case of a sweep figure: its label, the parameter values and the outcomes.
pub type SweepCase = (String, Vec<f64>, Vec<Outcome>);

/// `n` values evenly spaced over `[lo, hi]` (n >= 2), or `[lo]` for n = 1.
pub fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if n <= 1 {
        return vec![lo];
    }
    (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect()
}

/// Run the scenario at each value of the parameter (in parallel).
pub fn sweep(
    base: &ChainCase,
    param: SweepParam,
    values: &[f64],
    done: &(dyn Fn() + Sync),
) -> Result<Vec<Outcome>, StudyError> {
    let variants: Vec<Variant> = values.iter().map(|&v| variant(param, v)).collect();
    run_all(base, &variants, false, done)
}
