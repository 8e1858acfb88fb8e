//! One-parameter sweeps of a chain scenario: the mechanism inertia, the separation speed, and the in-plane
//! and out-of-plane separation direction errors.

use super::{run_all, Outcome, StudyError, Variant};
use crate::scenario::ChainScenario;

/// The swept parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SweepParam {
    /// Mechanism inertia m_i, kg.
    #[value(name = "m-i")]
    MechanismInertia,
    /// Separation speed L'(0), m/s (the program keeps the scenario's V0).
    #[value(name = "v0")]
    SeparationSpeed,
    /// In-plane separation direction error, deg.
    #[value(name = "d-theta")]
    InPlane,
    /// Out-of-plane separation direction error, deg.
    #[value(name = "d-beta")]
    OutOfPlane,
}

impl SweepParam {
    /// Column name with unit.
    pub fn column(&self) -> &'static str {
        match self {
            SweepParam::MechanismInertia => "m_i_kg",
            SweepParam::SeparationSpeed => "V0_m_per_s",
            SweepParam::InPlane => "d_theta_deg",
            SweepParam::OutOfPlane => "d_beta_deg",
        }
    }

    /// Axis label.
    pub fn axis(&self) -> &'static str {
        match self {
            SweepParam::MechanismInertia => "mechanism inertia m_i, kg",
            SweepParam::SeparationSpeed => "separation speed L'(0), m/s",
            SweepParam::InPlane => "in-plane separation error, deg",
            SweepParam::OutOfPlane => "out-of-plane separation error, deg",
        }
    }

    /// The variant at value `v`.
    pub fn variant(&self, v: f64) -> Variant {
        match self {
            SweepParam::MechanismInertia => Variant::MechanismInertia(v),
            SweepParam::SeparationSpeed => Variant::SeparationSpeed(v),
            SweepParam::InPlane => Variant::InPlaneError(v),
            SweepParam::OutOfPlane => Variant::OutOfPlaneError(v),
        }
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
    base: &ChainScenario,
    param: SweepParam,
    values: &[f64],
    done: &(dyn Fn() + Sync),
) -> Result<Vec<Outcome>, StudyError> {
    let variants: Vec<Variant> = values.iter().map(|&v| param.variant(v)).collect();
    run_all(base, &variants, false, done)
}
