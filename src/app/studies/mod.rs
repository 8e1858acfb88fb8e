//! Studies on the distributed model: convergence in the number of points, work-precision of the
//! integration methods, one-parameter sweeps and Monte Carlo of the separation errors.
//!
//! Every study runs variants of one chain case ([`ChainCase`]): [`Variant`] changes one input
//! (segment length, mechanism inertia, separation speed or direction, method and tolerance) and
//! [`run_case`] runs it and reduces the run to the paper's error measures ([`Outcome`]). Studies run their
//! variants in parallel with rayon; the result of each variant depends only on its inputs, so results are
//! identical on one thread or many.

pub mod controller;
pub mod convergence;
pub mod gains;
pub mod monte_carlo;
pub mod sweep;
pub mod work_precision;

use crate::chain::case::ChainCase;
use crate::chain::measures::{end_body_relative, errors, swing, ChainErrors, Swing};
use crate::chain::simulate::{ChainMethod, ChainSpec, Separation};
use crate::chain::ChainParams;
use crate::params::ParamError;
use thiserror::Error;

/// Failure of a study.
#[derive(Debug, Error)]
pub enum StudyError {
    /// A study setting or a variant is out of range.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// One run failed; the variant is named.
    #[error("run `{variant}` failed: {source}")]
    Run {
        /// The variant that failed.
        variant: String,
        /// The case's error (its nominal program, or the chain: time, number of points, reason).
        #[source]
        source: crate::chain::case::CaseError,
    },
    /// Writing an output failed.
    #[error("cannot write {path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The reason.
        message: String,
    },
}

/// One change to a chain scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Variant {
    /// The scenario as written.
    Base,
    /// Segment length (rest length of a formed section), m; must divide L_end into a whole number of
    /// segments. The first link's length after an insertion keeps its fraction of the segment.
    Segment(f64),
    /// Mechanism inertia m_i, kg.
    MechanismInertia(f64),
    /// Separation speed L'(0), m/s. The nominal program is not changed: this is a separation error
    /// against the program designed for the scenario's V0.
    SeparationSpeed(f64),
    /// In-plane separation direction error, deg (replaces the scenario's).
    InPlaneError(f64),
    /// Out-of-plane separation direction error, deg (replaces the scenario's).
    OutOfPlaneError(f64),
    /// Speed and both direction errors at once (m/s, deg, deg): one Monte Carlo sample.
    Separation(f64, f64, f64),
    /// Integration method and relative tolerance.
    Method(ChainMethod, f64),
}

impl Variant {
    /// A short description, e.g. "segment = 1000 m".
    pub fn label(&self) -> String {
        match self {
            Variant::Base => "as written".into(),
            Variant::Segment(s) => format!("segment = {s} m"),
            Variant::MechanismInertia(m) => format!("m_i = {m} kg"),
            Variant::SeparationSpeed(v) => format!("L'(0) = {v} m/s"),
            Variant::InPlaneError(d) => format!("in-plane error = {d} deg"),
            Variant::OutOfPlaneError(d) => format!("out-of-plane error = {d} deg"),
            Variant::Separation(v, a, b) => {
                format!("L'(0) = {v} m/s, in-plane {a} deg, out-of-plane {b} deg")
            }
            Variant::Method(m, r) => format!("{} at rtol {r:e}", m.label()),
        }
    }

    /// The chain settings and separation of the scenario with this change, validated.
    pub fn apply(&self, base: &ChainCase) -> Result<(ChainSpec, Separation), ParamError> {
        let mut spec = base.spec.clone();
        let mut sep = base.separation;
        let l_end = base.deployment.l_end;
        let theta0 = base.deployment.initial.theta;
        let beta0 = base.deployment.initial.beta;
        match *self {
            Variant::Base => {}
            Variant::Segment(seg) => {
                crate::params::positive("segment", seg)?;
                let k = l_end / seg;
                if (k - k.round()).abs() > 1e-9 * k || k.round() < 1.0 {
                    return Err(ParamError::new(
                        "segment",
                        seg,
                        format!("must divide L_end = {l_end} m into a whole number of segments"),
                    ));
                }
                let frac = base.spec.first_min / base.spec.segment;
                spec.segment = seg;
                spec.first_min = frac * seg;
                spec.n_final = k.round() as usize + 1;
            }
            Variant::MechanismInertia(m_i) => {
                let p = &base.spec.params;
                spec.params = ChainParams::new(p.mu, p.stiffness, p.damping, m_i)?;
            }
            Variant::SeparationSpeed(v0) => {
                sep.v0 = crate::params::positive("separation speed", v0)?;
            }
            Variant::InPlaneError(d) => {
                sep.d_theta = theta0 + crate::params::finite("in-plane error", d)?.to_radians();
            }
            Variant::OutOfPlaneError(d) => {
                sep.d_beta = beta0 + crate::params::finite("out-of-plane error", d)?.to_radians();
            }
            Variant::Separation(v0, a, b) => {
                sep.v0 = crate::params::positive("separation speed", v0)?;
                sep.d_theta = theta0 + crate::params::finite("in-plane error", a)?.to_radians();
                sep.d_beta = beta0 + crate::params::finite("out-of-plane error", b)?.to_radians();
            }
            Variant::Method(m, rtol) => {
                spec.method = m;
                spec.rtol = rtol;
            }
        }
        spec.validate(l_end)?;
        Ok((spec, sep))
    }
}

/// What a study keeps of one run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Outcome {
    /// The variant.
    pub variant: String,
    /// The paper's error measures against the nominal program.
    pub errors: ChainErrors,
    /// Libration amplitudes at the end.
    pub swing: Swing,
    /// Number of points at the end.
    pub n_points: usize,
    /// Accepted steps.
    pub steps: usize,
    /// Wall-clock time of the run, s (a measurement: varies between runs).
    pub wall_s: f64,
    /// Body 2 relative to body 1 in orbital axes at the output times (t, x, y, z), m; kept only when
    /// asked for (work-precision comparisons).
    #[serde(skip)]
    pub track: Vec<(f64, [f64; 3])>,
}

/// Run one variant of a scenario and reduce it to an [`Outcome`]; `keep_track` keeps the end body's
/// relative trajectory at the output times.
pub fn run_case(
    base: &ChainCase,
    variant: &Variant,
    keep_track: bool,
) -> Result<Outcome, StudyError> {
    let (spec, sep) = variant.apply(base)?;
    let t0 = std::time::Instant::now();
    let (prog, run) = base
        .run_with(&spec, &sep, |_, _| {})
        .map_err(|source| StudyError::Run {
            variant: variant.label(),
            source,
        })?;
    let wall_s = t0.elapsed().as_secs_f64();
    let om = spec.orbit.omega();
    let dt = spec.dt_out;
    let track = if keep_track {
        run.samples
            .iter()
            .filter(|s| {
                let k = s.t / dt;
                (k - k.round()).abs() < 1e-9 * k.max(1.0)
            })
            .map(|s| (s.t, end_body_relative(s)))
            .collect()
    } else {
        Vec::new()
    };
    Ok(Outcome {
        variant: variant.label(),
        errors: errors(&spec, &prog, &run),
        swing: swing(&run, om),
        n_points: run.samples.last().map_or(0, |s| s.n),
        steps: run.steps,
        wall_s,
        track,
    })
}

/// Run many variants in parallel (rayon), in order, calling `done()` after each finishes.
pub fn run_all(
    base: &ChainCase,
    variants: &[Variant],
    keep_track: bool,
    done: &(dyn Fn() + Sync),
) -> Result<Vec<Outcome>, StudyError> {
    use rayon::prelude::*;
    variants
        .par_iter()
        .map(|v| {
            let r = run_case(base, v, keep_track);
            done();
            r
        })
        .collect()
}

/// A progress bar over `n` runs on a terminal (hidden otherwise, as indicatif does when stderr is not a
/// terminal).
pub fn progress_bar(n: usize, what: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(n as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{what} {{bar:40}} {{pos}}/{{len}} runs, {{elapsed}} elapsed, eta {{eta}}"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

/// A measure of an [`Outcome`] that the studies tabulate and plot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Measure {
    /// Final l - L, m.
    FinalLengthError,
    /// Final V_l - V, m/s.
    FinalRateError,
    /// max |l - L|, m.
    MaxLengthError,
    /// max |V_l - V|, m/s.
    MaxRateError,
    /// End body offset from its nominal position, m.
    EndBodyOffset,
    /// Final in-plane swing amplitude, deg.
    SwingInPlane,
    /// Final out-of-plane swing amplitude, deg.
    SwingOutOfPlane,
    /// max centre of mass altitude deviation, m.
    MaxCmAltitudeDeviation,
}

impl Measure {
    /// The measures the convergence and sweep studies tabulate and plot, in order.
    pub const STUDIED: [Measure; 7] = [
        Measure::FinalLengthError,
        Measure::FinalRateError,
        Measure::MaxLengthError,
        Measure::MaxRateError,
        Measure::EndBodyOffset,
        Measure::SwingInPlane,
        Measure::MaxCmAltitudeDeviation,
    ];

    /// Column name with unit, e.g. `max_length_error_m`.
    pub fn name(self) -> &'static str {
        match self {
            Measure::FinalLengthError => "final_length_error_m",
            Measure::FinalRateError => "final_rate_error_m_per_s",
            Measure::MaxLengthError => "max_length_error_m",
            Measure::MaxRateError => "max_rate_error_m_per_s",
            Measure::EndBodyOffset => "end_body_offset_m",
            Measure::SwingInPlane => "swing_in_plane_deg",
            Measure::SwingOutOfPlane => "swing_out_of_plane_deg",
            Measure::MaxCmAltitudeDeviation => "max_cm_altitude_deviation_m",
        }
    }

    /// The unit.
    pub fn unit(self) -> &'static str {
        match self {
            Measure::FinalRateError | Measure::MaxRateError => "m/s",
            Measure::SwingInPlane | Measure::SwingOutOfPlane => "deg",
            _ => "m",
        }
    }
}

impl Outcome {
    /// The value of a measure.
    pub fn measure(&self, m: Measure) -> f64 {
        let e = &self.errors;
        match m {
            Measure::FinalLengthError => e.final_length_error_m,
            Measure::FinalRateError => e.final_rate_error_m_per_s,
            Measure::MaxLengthError => e.max_length_error_m,
            Measure::MaxRateError => e.max_rate_error_m_per_s,
            Measure::EndBodyOffset => e.end_body_offset_m,
            Measure::SwingInPlane => self.swing.in_plane_rad.to_degrees(),
            Measure::SwingOutOfPlane => self.swing.out_of_plane_rad.to_degrees(),
            Measure::MaxCmAltitudeDeviation => e.max_cm_altitude_deviation_m,
        }
    }
}

/// The columns of [`outcomes_csv`] after the parameter's, with units.
pub const OUTCOME_COLUMNS: &str =
    "final_length_error_m,final_rate_error_m_per_s,max_length_error_m,\
    max_rate_error_m_per_s,end_body_offset_m,swing_in_plane_deg,swing_out_of_plane_deg,\
    max_cm_altitude_deviation_m,n_points,steps";

/// CSV of outcomes: one row per run, the variant's parameter value in the first column.
pub fn outcomes_csv(param: &str, values: &[f64], outcomes: &[Outcome]) -> String {
    let mut s = format!("{param},{OUTCOME_COLUMNS}\n");
    for (v, o) in values.iter().zip(outcomes) {
        let e = &o.errors;
        s.push_str(&format!(
            "{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{},{}\n",
            v,
            e.final_length_error_m,
            e.final_rate_error_m_per_s,
            e.max_length_error_m,
            e.max_rate_error_m_per_s,
            e.end_body_offset_m,
            o.swing.in_plane_rad.to_degrees(),
            o.swing.out_of_plane_rad.to_degrees(),
            e.max_cm_altitude_deviation_m,
            o.n_points,
            o.steps
        ));
    }
    s
}
