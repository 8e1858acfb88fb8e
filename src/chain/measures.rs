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
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ChainErrors {
    /// Final l - L, m.
    pub final_length_error_m: f64,
    /// Final V_l - V, m/s.
    pub final_rate_error_m_per_s: f64,
    /// max over the samples and every accepted step of |l - L|, m.
    pub max_length_error_m: f64,
    /// max over the samples and every accepted step of |V_l - V|, m/s.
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
        mv = mv.max((s.v_l - if s.t > p.t_end() { 0.0 } else { q.v() }).abs());
        let r = (s.cm[0].powi(2) + s.cm[1].powi(2) + s.cm[2].powi(2)).sqrt();
        ma = ma.max((r - rc).abs());
    }
    // the maxima over every accepted step, where the brake knows the program (Brake::nominal)
    ml = ml.max(run.step_extremes.0);
    mv = mv.max(run.step_extremes.1);
    let a = end_body_relative(last);
    let b = nominal_end_body_relative(p, last.t);
    let e0 = run.samples[0].energy;
    ChainErrors {
        final_length_error_m: last.l - q.l(),
        final_rate_error_m_per_s: last.v_l - if last.t > p.t_end() { 0.0 } else { q.v() },
        max_length_error_m: ml,
        max_rate_error_m_per_s: mv,
        end_body_offset_m: ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2))
            .sqrt(),
        max_cm_altitude_deviation_m: ma,
        energy_balance_residual_j: last.energy + last.w_brake + last.w_rest + last.w_drag
            - last.w_insert
            - e0,
    }
}

/// Libration amplitudes of the deployed tether at the end of a run, rad: the direction of body 2 seen from
/// body 1 gives the angles theta (in-plane, from the local vertical) and beta (out of plane), and the
/// small-oscillation frequencies sqrt(3) Omega and 2 Omega of the nominal model turn angle and rate into
/// an amplitude, A = sqrt(angle^2 + (rate / frequency)^2). The rates are exact (from the velocities),
/// not differences of samples, so the amplitude does not depend on the output interval.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Swing {
    /// In-plane amplitude, rad.
    pub in_plane_rad: f64,
    /// Out-of-plane amplitude, rad.
    pub out_of_plane_rad: f64,
}

/// The angles (theta, beta) of the tether direction e (from body 2 toward body 1, orbital axes) and their
/// rates (rad/s) from the rate of e in the turning orbital axes, de/dt.
fn tether_angles_and_rates(e: [f64; 3], de: [f64; 3]) -> ((f64, f64), (f64, f64)) {
    let theta = e[1].clamp(-1.0, 1.0).asin();
    let beta = e[2].atan2(e[0]);
    let c2 = (1.0 - e[1] * e[1]).max(1e-300);
    let rho2 = (e[0] * e[0] + e[2] * e[2]).max(1e-300);
    (
        (theta, beta),
        (de[1] / c2.sqrt(), (e[0] * de[2] - e[2] * de[0]) / rho2),
    )
}

/// The tether's direction at a sample: the angles (theta, beta) of the direction e from body 2 toward
/// body 1 in the centre of mass's orbital axes (theta in-plane from the local vertical, positive with
/// body 2 behind the vertical, as the nominal model's theta; beta out of plane) and their rates
/// (theta', beta') in those turning axes (rad, rad/s), from the end bodies' positions and velocities
/// (the axes turn at |r_cm x v_cm| / |r_cm|^2 about the orbit normal). The rates are exact, not
/// differences of samples.
pub fn tether_angles(s: &Sample) -> ((f64, f64), (f64, f64)) {
    let d: [f64; 3] = std::array::from_fn(|j| s.body2[j] - s.body1[j]);
    let dv: [f64; 3] = std::array::from_fn(|j| s.body2[j + 3] - s.body1[j + 3]);
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let r2 = s.cm.iter().map(|x| x * x).sum::<f64>();
    let h = cross(s.cm, s.cm_v);
    let w = h.map(|x| x / r2);
    // the rate of d seen in the turning axes, then both in those axes
    let wxd = cross(w, d);
    let d_rot: [f64; 3] = std::array::from_fn(|j| dv[j] - wxd[j]);
    let (p, q) = (to_orbital(s, d), to_orbital(s, d_rot));
    let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    let pq = p[0] * q[0] + p[1] * q[1] + p[2] * q[2];
    // e = -p / |p|, de/dt = -(q / |p| - p (p.q) / |p|^3)
    let e = p.map(|x| -x / n);
    let de: [f64; 3] = std::array::from_fn(|j| -(q[j] / n - p[j] * pq / (n * n * n)));
    tether_angles_and_rates(e, de)
}

/// The swing amplitudes at the last sample of a run, with the orbital rate `omega` (rad/s): the angles
/// and rates of [`tether_angles`] turned into amplitudes.
pub fn swing(run: &ChainRun, omega: f64) -> Swing {
    let s = run.samples.last().expect("a run has samples");
    let ((tb, bb), (rt, rb)) = tether_angles(s);
    Swing {
        in_plane_rad: (tb * tb + (rt / (3f64.sqrt() * omega)).powi(2)).sqrt(),
        out_of_plane_rad: (bb * bb + (rb / (2.0 * omega)).powi(2)).sqrt(),
    }
}
