//! The paper's measures of a chain run against its nominal program: the length and rate errors, the end
//! body's offset from its nominal position, the centre of mass's altitude deviation, the energy balance
//! residual ([`errors`]) and the libration amplitudes at the end ([`swing`]).
//!
//! "Orbital axes" here are those of the system's centre of mass at time t ([`cm_orbital_axes`]): x radial,
//! y along-track, z normal.

use super::simulate::{ChainRun, ChainSpec, Sample};
use crate::control::program::NominalProgram;
use crate::nominal::lagrangian::tether_direction_orbital;

/// The orbital axes of the centre of mass at a sample: x along its radius vector, z along its orbital
/// angular momentum, y = z x x (along-track). These are the paper's orbital axes; the centre of mass does
/// not stay on the initial circular orbit (its altitude deviation is one of the reported measures), so
/// axes of the reference circular orbit would turn slowly against these (about 25 m at 30 km after four
/// orbits for a 160 m altitude offset).
pub fn cm_orbital_axes(s: &Sample) -> [[f64; 3]; 3] {
    let unit = |v: [f64; 3]| {
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        [v[0] / n, v[1] / n, v[2] / n]
    };
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let x = unit(s.cm);
    let z = unit(cross(s.cm, s.cm_v));
    let y = cross(z, x);
    [x, y, z]
}

/// Components of an inertial vector in the centre of mass's orbital axes at a sample.
pub fn to_orbital(s: &Sample, d: [f64; 3]) -> [f64; 3] {
    let [x, y, z] = cm_orbital_axes(s);
    let dot = |a: [f64; 3]| a[0] * d[0] + a[1] * d[1] + a[2] * d[2];
    [dot(x), dot(y), dot(z)]
}

/// Body 2 relative to body 1 in the centre of mass's orbital axes ([`cm_orbital_axes`]) at a sample, m.
pub fn end_body_relative(s: &Sample) -> [f64; 3] {
    to_orbital(
        s,
        [
            s.body2[0] - s.body1[0],
            s.body2[1] - s.body1[1],
            s.body2[2] - s.body1[2],
        ],
    )
}

/// Body 2 relative to body 1 in orbital axes for the nominal program at time t: -L e(theta, beta), m.
pub fn nominal_end_body_relative(p: &NominalProgram<'_>, t: f64) -> [f64; 3] {
    let q = p.at(t);
    let e = tether_direction_orbital(q.y[2], q.y[4]);
    [-e[0] * q.l(), -e[1] * q.l(), -e[2] * q.l()]
}

/// The paper's error measures of a chain run against its nominal program.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ChainErrors {
    /// Final l - L, m.
    pub final_length_error_m: f64,
    /// Final V_l - V, m/s.
    pub final_rate_error_m_per_s: f64,
    /// max over the samples of |l - L|, m.
    pub max_length_error_m: f64,
    /// max over the samples of |V_l - V|, m/s.
    pub max_rate_error_m_per_s: f64,
    /// Distance of the end body (relative to body 1) from its nominal position at the end, m.
    pub end_body_offset_m: f64,
    /// max over the samples of | |r_cm| - R_c |, m.
    pub max_cm_altitude_deviation_m: f64,
    /// Energy balance residual at the end, J.
    pub energy_balance_residual_j: f64,
}

/// Compute the error measures of a run made with `spec`.
pub fn errors(spec: &ChainSpec, p: &NominalProgram<'_>, run: &ChainRun) -> ChainErrors {
    let rc = spec.orbit.radius();
    let last = run.samples.last().expect("a run has samples");
    let q = p.at(last.t);
    let (mut ml, mut mv, mut ma) = (0.0f64, 0.0f64, 0.0f64);
    for s in &run.samples {
        let q = p.at(s.t);
        ml = ml.max((s.l - q.l()).abs());
        mv = mv.max((s.v_l - if s.t >= p.t_end() { 0.0 } else { q.v() }).abs());
        let r = (s.cm[0].powi(2) + s.cm[1].powi(2) + s.cm[2].powi(2)).sqrt();
        ma = ma.max((r - rc).abs());
    }
    let a = end_body_relative(last);
    let b = nominal_end_body_relative(p, last.t);
    let e0 = run.samples[0].energy;
    ChainErrors {
        final_length_error_m: last.l - q.l(),
        final_rate_error_m_per_s: last.v_l - if last.t >= p.t_end() { 0.0 } else { q.v() },
        max_length_error_m: ml,
        max_rate_error_m_per_s: mv,
        end_body_offset_m: ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2))
            .sqrt(),
        max_cm_altitude_deviation_m: ma,
        energy_balance_residual_j: last.energy + last.w_brake + last.w_rest - last.w_insert - e0,
    }
}

/// Libration amplitudes of the deployed tether at the end of a run, rad: the direction of body 2 seen from
/// body 1 gives the angles theta (in-plane, from the local vertical) and beta (out of plane), and the
/// small-oscillation frequencies sqrt(3) Omega and 2 Omega of the nominal model turn angle and rate into
/// an amplitude, A = sqrt(angle^2 + (rate / frequency)^2).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Swing {
    /// In-plane amplitude, rad.
    pub in_plane_rad: f64,
    /// Out-of-plane amplitude, rad.
    pub out_of_plane_rad: f64,
}

/// The angles (theta, beta) of the tether direction (from body 2 toward body 1) in orbital axes.
fn tether_angles(r21: [f64; 3]) -> (f64, f64) {
    let n = (r21[0].powi(2) + r21[1].powi(2) + r21[2].powi(2)).sqrt();
    let e = [-r21[0] / n, -r21[1] / n, -r21[2] / n];
    (e[1].clamp(-1.0, 1.0).asin(), e[2].atan2(e[0]))
}

/// The swing amplitudes from the last two samples of a run (rates by a backward difference over the
/// output interval), with the orbital rate `omega` (rad/s).
pub fn swing(run: &ChainRun, omega: f64) -> Swing {
    let s = &run.samples;
    let (a, b) = (&s[s.len().saturating_sub(2)], &s[s.len() - 1]);
    let (ta, ba) = tether_angles(end_body_relative(a));
    let (tb, bb) = tether_angles(end_body_relative(b));
    let dt = b.t - a.t;
    let (rt, rb) = if dt > 0.0 {
        ((tb - ta) / dt, (bb - ba) / dt)
    } else {
        (0.0, 0.0)
    };
    Swing {
        in_plane_rad: (tb * tb + (rt / (3f64.sqrt() * omega)).powi(2)).sqrt(),
        out_of_plane_rad: (bb * bb + (rb / (2.0 * omega)).powi(2)).sqrt(),
    }
}
