//! Work-precision of the chain integration methods: computing time against the error of the run, for
//! each method at several relative tolerances (the Verlet method, which has no error estimate, at several
//! fractions of its stability limit), against a reference run at a tighter tolerance.
//!
//! The error of a run is the largest distance, over the common output times, between its end body
//! (relative to body 1, orbital axes) and the reference's: the quantity of Figs. 5a, 5b. Runs are made one
//! after the other (never in parallel), so that their times are comparable.

use super::{run_case, Outcome, StudyError, Variant};
use crate::chain::case::ChainCase;
use crate::chain::simulate::ChainMethod;

/// One point of the work-precision diagram.
#[derive(Debug, Clone, serde::Serialize)]
pub struct WorkPoint {
    /// The method's family (one series of the diagram), e.g. "ESDIRK34 (sparse)" or "Verlet".
    pub method: String,
    /// Relative tolerance (NaN for the Verlet method, which has none).
    pub rtol: f64,
    /// Fraction of the stability limit of the Verlet method (NaN for the others).
    pub fraction: f64,
    /// Wall-clock time, s.
    pub wall_s: f64,
    /// Accepted steps.
    pub steps: usize,
    /// Largest end-body position difference from the reference, m (infinite if the run failed).
    pub error_m: f64,
    /// The run's maximum length error |l - L|, m (to show which tolerances change the answer).
    pub max_length_error_m: f64,
    /// The run's energy balance residual at the end, J (`chain::measures::ChainErrors`): the mechanical
    /// energy plus the work of the brake, the rest force and drag, less the energy the insertions booked,
    /// against its initial value; zero for an exact solution (NaN if the run failed).
    pub energy_residual_j: f64,
    /// Why the run failed, if it did.
    pub failure: Option<String>,
}

/// The largest distance between two end-body tracks at their common times, m.
pub fn track_difference(a: &[(f64, [f64; 3])], b: &[(f64, [f64; 3])]) -> f64 {
    let mut j = 0;
    let mut worst = 0.0f64;
    for (t, p) in a {
        while j < b.len() && b[j].0 < *t - 1e-9 * t.abs().max(1.0) {
            j += 1;
        }
        if j < b.len() && (b[j].0 - t).abs() <= 1e-9 * t.abs().max(1.0) {
            let q = b[j].1;
            let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
            worst = worst.max(d);
        }
    }
    worst
}

/// Run the reference (`reference` method at `reference_rtol`) and every `(method, rtol)` of `runs`, in
/// turn (the rtol is ignored by the Verlet method); `done()` after each run. A failed run is kept as a
/// point with infinite error and its reason.
pub fn work_precision(
    base: &ChainCase,
    runs: &[(ChainMethod, f64)],
    reference: (ChainMethod, f64),
    done: &dyn Fn(),
) -> Result<(Outcome, Vec<WorkPoint>), StudyError> {
    let r = run_case(base, &Variant::Method(reference.0, reference.1), true)?;
    done();
    let mut points = Vec::new();
    for &(m, rtol) in runs {
        let (rtol, fraction) = match m {
            ChainMethod::Verlet { fraction } => (f64::NAN, fraction),
            _ => (rtol, f64::NAN),
        };
        let run_rtol = if rtol.is_nan() { base.spec.rtol } else { rtol };
        let p = match run_case(base, &Variant::Method(m, run_rtol), true) {
            Ok(o) => WorkPoint {
                method: m.family(),
                rtol,
                fraction,
                wall_s: o.wall_s,
                steps: o.steps,
                error_m: track_difference(&o.track, &r.track),
                max_length_error_m: o.errors.max_length_error_m,
                energy_residual_j: o.errors.energy_balance_residual_j,
                failure: None,
            },
            Err(StudyError::Run { source, .. }) => WorkPoint {
                method: m.family(),
                rtol,
                fraction,
                wall_s: f64::NAN,
                steps: 0,
                error_m: f64::INFINITY,
                max_length_error_m: f64::NAN,
                energy_residual_j: f64::NAN,
                failure: Some(source.to_string()),
            },
            Err(e) => return Err(e),
        };
        done();
        points.push(p);
    }
    Ok((r, points))
}

/// CSV of the work-precision points.
pub fn work_precision_csv(points: &[WorkPoint]) -> String {
    let mut s = String::from(
        "method,rtol,verlet_fraction,wall_s,steps,error_m,max_length_error_m,energy_residual_j,failure\n",
    );
    for p in points {
        s.push_str(&format!(
            "{},{:e},{},{:.4},{},{:.6e},{:.6e},{:.3e},{}\n",
            p.method,
            p.rtol,
            p.fraction,
            p.wall_s,
            p.steps,
            p.error_m,
            p.max_length_error_m,
            p.energy_residual_j,
            p.failure.as_deref().unwrap_or("").replace(',', ";")
        ));
    }
    s
}
