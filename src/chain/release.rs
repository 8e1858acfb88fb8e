//! Release of a capsule from the tether and its free flight down to the re-entry interface (issue 16,
//! low orbits; not in the paper).
//!
//! After release the capsule is a free body: central gravity, J2 ([`Environment::j2_acceleration`]) and
//! the drag of the co-rotating atmosphere on its C_d A ([`Environment::body_drag`]). [`propagate`]
//! integrates it from the release state until the geodetic altitude falls through the interface, or
//! (optionally) to the first perigee passage, or to a time limit, and reports where and how the capsule
//! arrives: geodetic latitude, longitude and altitude on WGS-84, flight-path angle and speed relative to
//! the atmosphere, the drag work and the residual of the energy ledger.
//!
//! # Frames, time and geodetic coordinates
//! [`EarthFrame`], [`julian_date`], [`gmst`], [`geodetic`] and the WGS-84 constants live in
//! [`super::earth`] (shared with the NRLMSISE-00 air density) and are re-exported here.
//!
//! # Energy ledger
//! Per unit mass (J/kg): E = v^2 / 2 - mu / r + V_J2(r) ([`Environment::j2_potential`]) and the drag
//! work W_drag = -int (F_drag / m) . v dt on the inertial velocity, a state component; the field is
//! static in the inertial frame (symmetric about the rotation axis), so E + W_drag is an invariant of
//! the exact flow and its drift measures the integration error ([`Flight::ledger_residual`]).

pub use super::earth::{
    ecef_from_geodetic, geodetic, geodetic_altitude, gmst, julian_date, EarthFrame, Geodetic,
    GEODETIC_MIN_RADIUS,
};
use super::environment::{Atmosphere, Environment, R_EQ_EARTH};
use crate::numerics::hermite;
use crate::params::{format_value, ParamError};
use crate::solver::{integrate, Control, Events, Settings, SolverError, StopReason, Tolerances};
use std::f64::consts::TAU;
use thiserror::Error;

/// Interval of the thinned trajectory [`Flight::track`], s. The samples come from the integrator's
/// dense output, except inside a step that ends at an event (an apogee passed over, the end), where the
/// solver's dense output is gone once it has been moved back to the event: there from the cubic
/// Hermite interpolant of the step's two ends ([`crate::numerics::hermite`]; error ~ h^4 n^4 r / 384,
/// below a metre for the steps of a low orbit at rtol <= 1e-8; a track for figures).
pub const TRACK_INTERVAL: f64 = 60.0;

/// Failure of a release computation.
#[derive(Debug, Clone, Error)]
pub enum ReleaseError {
    /// An input outside its allowed range (the quantity, its value in SI units, the range).
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The state has no osculating ellipse (hyperbolic, parabolic or rectilinear).
    #[error("no osculating ellipse: {reason} (r = {} m, v = {} m/s)", format_value(*.r), format_value(*.v))]
    NotElliptic {
        /// Why, in words.
        reason: String,
        /// Distance from the centre, m.
        r: f64,
        /// Speed, m/s.
        v: f64,
    },
    /// The integration of the free flight failed.
    #[error("free flight of the released body from t = {} s: {source}", format_value(*.t0))]
    Solver {
        /// Start time of the failed integration segment, s.
        t0: f64,
        /// The solver's error (time, state, reason).
        #[source]
        source: SolverError,
    },
}

/// Osculating two-body elements of a state (closed form).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Elements {
    /// Semi-major axis a = -mu / (2 E), m.
    pub a: f64,
    /// Eccentricity |e|, e = ((v^2 - mu / r) r - (r . v) v) / mu.
    pub e: f64,
    /// Perigee radius a (1 - e), m.
    pub r_perigee: f64,
    /// Apogee radius a (1 + e), m.
    pub r_apogee: f64,
    /// Specific orbital energy E = v^2 / 2 - mu / r, J/kg.
    pub energy: f64,
    /// Specific angular momentum |r x v|, m^2/s.
    pub h: f64,
    /// True anomaly nu, rad in (-pi, pi]: e cos nu = p / r - 1, e sin nu = (r . v) h / (mu r) with
    /// p = h^2 / mu (0 for a circle).
    pub true_anomaly: f64,
    /// Period 2 pi sqrt(a^3 / mu), s.
    pub period: f64,
}

impl Elements {
    /// Perigee altitude above the equatorial radius, r_perigee - [`R_EQ_EARTH`], m.
    pub fn perigee_altitude(&self) -> f64 {
        self.r_perigee - R_EQ_EARTH
    }

    /// Apogee altitude above the equatorial radius, r_apogee - [`R_EQ_EARTH`], m.
    pub fn apogee_altitude(&self) -> f64 {
        self.r_apogee - R_EQ_EARTH
    }
}

/// Osculating elements of the position `r` (m) and velocity `v` (m/s) about a centre of gravitational
/// parameter `mu` (m^3/s^2), two-body closed form (Vallado, 4th ed., algorithm 9). A state with
/// E >= 0 (parabolic or hyperbolic), a zero position or a rectilinear one (|r x v| <= 1e-12 |r| |v|) is
/// an error, never NaN.
pub fn osculating(mu: f64, r: [f64; 3], v: [f64; 3]) -> Result<Elements, ReleaseError> {
    crate::params::positive("mu", mu)?;
    let (rn, vn) = (norm(r), norm(v));
    let fail = |reason: &str| ReleaseError::NotElliptic {
        reason: reason.to_string(),
        r: rn,
        v: vn,
    };
    if !(rn.is_finite() && vn.is_finite()) {
        return Err(fail("the state is not finite"));
    }
    if rn == 0.0 {
        return Err(fail("the position is at the centre"));
    }
    let energy = 0.5 * vn * vn - mu / rn;
    if energy >= 0.0 {
        return Err(fail(&format!(
            "the energy {} J/kg is not negative (parabolic or hyperbolic)",
            format_value(energy)
        )));
    }
    let h = norm(cross(r, v));
    if h <= 1e-12 * rn * vn || h == 0.0 {
        return Err(fail("the angular momentum vanishes (rectilinear motion)"));
    }
    let a = -mu / (2.0 * energy);
    let rv = dot(r, v);
    let c = vn * vn - mu / rn;
    let ev = [
        (c * r[0] - rv * v[0]) / mu,
        (c * r[1] - rv * v[1]) / mu,
        (c * r[2] - rv * v[2]) / mu,
    ];
    let e = norm(ev);
    let p = h * h / mu;
    Ok(Elements {
        a,
        e,
        r_perigee: a * (1.0 - e),
        r_apogee: a * (1.0 + e),
        energy,
        h,
        true_anomaly: (rv * h / (mu * rn)).atan2(p / rn - 1.0),
        period: TAU * (a * a * a / mu).sqrt(),
    })
}

/// The released body: a point mass under gravity, J2 and drag.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeBody {
    /// Gravitational parameter mu, m^3/s^2.
    pub mu: f64,
    /// J2 (if `env.j2 != 0`), the atmosphere and the Earth's rotation; its `pole` (and NRLMSISE-00's
    /// frame) is replaced by the frame's ([`Environment::with_frame`]) in [`propagate`], so that the two
    /// cannot disagree. Its
    /// `body_cda` and `tether` are not used (the body's C_d A is [`Self::cda`]).
    pub env: Environment,
    /// C_d A of the body, m^2 (>= 0; 0: no drag).
    pub cda: f64,
    /// Mass, kg (> 0).
    pub mass: f64,
}

/// When [`propagate`] stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stop {
    /// Geodetic altitude of the re-entry interface, m (> 0; 120 km is customary).
    pub interface_altitude: f64,
    /// Latest end time, s (> t0).
    pub t_max: f64,
    /// Also stop at the first perigee passage after release (r . v through 0 upward) when the interface
    /// has not been crossed before it: the lowest point of the first descent, for a release that misses
    /// the interface. A release exactly at a perigee (r . v = 0 at t0) ends at the next one, a
    /// revolution later. With `false` the flight goes on (many revolutions under drag) to the interface
    /// or `t_max`.
    pub at_perigee: bool,
}

/// How a flight ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EndKind {
    /// The geodetic altitude fell through the interface.
    Interface,
    /// The first perigee passage after release, above the interface ([`Stop::at_perigee`]).
    Perigee,
    /// `t_max` was reached.
    TimeLimit,
}

/// One sample of the thinned trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackPoint {
    /// Model time, s.
    pub t: f64,
    /// Geodetic altitude, m.
    pub altitude: f64,
    /// Geodetic latitude, rad.
    pub latitude: f64,
    /// Longitude east of Greenwich, rad.
    pub longitude: f64,
}

/// The free flight of a released body ([`propagate`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Flight {
    /// Osculating elements at release (two-body, about `mu`).
    pub release: Elements,
    /// Geodetic altitude at release, m.
    pub release_altitude: f64,
    /// How the flight ended.
    pub end: EndKind,
    /// End time, s.
    pub t_end: f64,
    /// Position at the end, model frame, m.
    pub r_end: [f64; 3],
    /// Inertial velocity at the end, model frame, m/s.
    pub v_end: [f64; 3],
    /// Geodetic latitude, longitude and altitude at the end.
    pub end_geodetic: Geodetic,
    /// Inertial flight-path angle at the end, rad: asin(r . v / (|r| |v|)) (above the geocentric
    /// horizontal; negative descending).
    pub flight_path_angle: f64,
    /// Flight-path angle of the velocity relative to the rotating atmosphere at the end, rad.
    pub relative_flight_path_angle: f64,
    /// Speed relative to the rotating atmosphere at the end, m/s.
    pub relative_speed: f64,
    /// Drag work per unit mass W_drag = -int (F_drag / m) . v dt, J/kg (>= 0).
    pub w_drag: f64,
    /// Energy per unit mass at release E_0 = v^2 / 2 - mu / r + V_J2, J/kg.
    pub energy0: f64,
    /// Largest |E + W_drag - E_0| over the accepted steps and the end, J/kg (module documentation).
    pub ledger_residual: f64,
    /// Thinned trajectory: the release, one sample every [`TRACK_INTERVAL`], the end.
    pub track: Vec<TrackPoint>,
    /// Accepted steps of the integrator.
    pub steps: usize,
}

impl Flight {
    /// Latitude, longitude (deg) and altitude (m) at the end.
    pub fn end_degrees(&self) -> (f64, f64, f64) {
        let (lat, lon) = self.end_geodetic.degrees();
        (lat, lon, self.end_geodetic.altitude)
    }
}

/// Most consecutive event restarts without progress in time before [`propagate`] gives up.
const MAX_STALLS: usize = 8;

/// Propagate the body released at the model time `t0` (s) at `r0` (m), `v0` (m/s, inertial), both in
/// the model frame, until the geodetic altitude falls through `stop.interface_altitude`, or the first
/// perigee passage ([`Stop::at_perigee`]), or `stop.t_max`.
///
/// Equations: r' = v, v' = -mu r / r^3 + a_J2(r) + F_drag(r, v) / m, W_drag' = -(F_drag / m) . v
/// (state [r, v, W_drag], W per unit mass). Explicit Tsitouras 5(4) ([`crate::solver::integrate`]) at
/// the relative tolerance `rtol` with absolute tolerances `rtol |r0|`, `rtol |v0|` and `rtol mu / |r0|`;
/// the interface and the perigee are events (root functions h_geodetic - h_interface and r . v), located
/// on the dense output. A root of r . v at an apogee (downward) is passed over by restarting there.
/// Roots are seen as sign changes between accepted steps: a graze that enters and leaves the interface
/// within one step (a few tens of seconds) is not seen.
///
/// Errors: non-positive mu or mass, negative C_d A, non-positive interface altitude, `t_max <= t0`,
/// `rtol` outside [1e-14, 1e-3], a non-finite state or frame, a release at or below the interface, a
/// release state without an osculating ellipse, and a solver failure.
pub fn propagate(
    body: &FreeBody,
    frame: &EarthFrame,
    t0: f64,
    r0: [f64; 3],
    v0: [f64; 3],
    stop: &Stop,
    rtol: f64,
) -> Result<Flight, ReleaseError> {
    let mu = crate::params::positive("mu", body.mu)?;
    let mass = crate::params::positive("mass", body.mass)?;
    let cda = crate::params::non_negative("cda", body.cda)?;
    crate::params::finite("env.j2", body.env.j2)?;
    crate::params::positive("env.r_eq", body.env.r_eq)?;
    crate::params::finite("env.earth_rate", body.env.earth_rate)?;
    body.env.atmosphere.validate()?;
    frame.validate()?;
    let h_int = crate::params::positive("interface_altitude", stop.interface_altitude)?;
    crate::params::finite("t0", t0)?;
    if !(stop.t_max.is_finite() && stop.t_max > t0) {
        return Err(ParamError::new(
            "t_max",
            stop.t_max,
            format!("must be finite and after t0 = {} s", format_value(t0)),
        )
        .into());
    }
    if !(rtol.is_finite() && (1e-14..=1e-3).contains(&rtol)) {
        return Err(ParamError::new("rtol", rtol, "must be in [1e-14, 1e-3]").into());
    }
    for (k, c) in r0.iter().enumerate() {
        crate::params::finite(&format!("r0[{k}]"), *c)?;
    }
    for (k, c) in v0.iter().enumerate() {
        crate::params::finite(&format!("v0[{k}]"), *c)?;
    }
    let env = body.env.with_frame(frame);
    let pole = env.pole;
    let h0 = geodetic_altitude(pole, r0);
    if h0.is_nan() || h0 <= h_int {
        return Err(ParamError::new(
            "release altitude",
            h0,
            format!(
                "the geodetic altitude at release must be above the interface altitude {} m",
                format_value(h_int)
            ),
        )
        .into());
    }
    let release = osculating(mu, r0, v0)?;
    let j2 = env.has_j2();
    let drag = env.atmosphere != Atmosphere::None && cda > 0.0;
    let energy = |r: [f64; 3], v: [f64; 3]| {
        let e = 0.5 * dot(v, v) - mu / norm(r);
        if j2 {
            e + env.j2_potential(mu, r)
        } else {
            e
        }
    };
    let energy0 = energy(r0, v0);
    let rhs = |t: f64, y: &[f64], dy: &mut [f64]| {
        let r = [y[0], y[1], y[2]];
        let v = [y[3], y[4], y[5]];
        let rn = norm(r);
        let k = -mu / (rn * rn * rn);
        let mut a = [k * r[0], k * r[1], k * r[2]];
        if j2 {
            let aj = env.j2_acceleration(mu, r);
            a = [a[0] + aj[0], a[1] + aj[1], a[2] + aj[2]];
        }
        let mut dw = 0.0;
        if drag {
            let f = env.body_drag(t, cda, r, v);
            let ad = [f[0] / mass, f[1] / mass, f[2] / mass];
            a = [a[0] + ad[0], a[1] + ad[1], a[2] + ad[2]];
            dw = -dot(ad, v);
        }
        dy[..3].copy_from_slice(&v);
        dy[3..6].copy_from_slice(&a);
        dy[6] = dw;
    };
    let nroots = if stop.at_perigee { 2 } else { 1 };
    let roots = |_t: f64, y: &[f64], g: &mut [f64]| {
        let r = [y[0], y[1], y[2]];
        g[0] = geodetic_altitude(pole, r) - h_int;
        if g.len() > 1 && nroots > 1 {
            g[1] = y[0] * y[3] + y[1] * y[4] + y[2] * y[5];
        }
    };
    let tol = Tolerances {
        rtol,
        atol: vec![
            rtol * norm(r0),
            rtol * norm(r0),
            rtol * norm(r0),
            rtol * norm(v0).max(1.0),
            rtol * norm(v0).max(1.0),
            rtol * norm(v0).max(1.0),
            rtol * mu / norm(r0),
        ],
    };
    let settings = Settings::new(tol);
    let sample = |t: f64, y: &[f64]| -> Result<TrackPoint, ParamError> {
        let g = geodetic(frame.to_ecef(t, [y[0], y[1], y[2]]))?;
        Ok(TrackPoint {
            t,
            altitude: g.altitude,
            latitude: g.latitude,
            longitude: g.longitude,
        })
    };

    let mut y = vec![r0[0], r0[1], r0[2], v0[0], v0[1], v0[2], 0.0];
    let mut t = t0;
    let mut track = vec![sample(t0, &y)?];
    let mut next_sample = t0 + TRACK_INTERVAL;
    let mut ledger = 0.0_f64;
    let mut steps = 0usize;
    let mut stalls = 0usize;
    let end = loop {
        let mut failure: Option<ReleaseError> = None;
        // the previous accepted step's end, for the samples of a step that ends at an event
        let (mut t_last, mut y_last) = (t, y.clone());
        let mut observer = |view: &crate::solver::StepView<'_>| {
            while next_sample <= view.t {
                let yq = if view.root.is_none() {
                    view.interpolate(next_sample)
                } else {
                    // the solver has been moved back to the event: its dense output is gone
                    let (mut f0, mut f1) = (vec![0.0; 7], vec![0.0; 7]);
                    rhs(t_last, &y_last, &mut f0);
                    rhs(view.t, view.y, &mut f1);
                    let mut out = vec![0.0; 7];
                    hermite(
                        t_last,
                        &y_last,
                        &f0,
                        view.t,
                        view.y,
                        &f1,
                        next_sample,
                        &mut out,
                    );
                    Ok(out)
                };
                let point = yq
                    .map_err(|source| ReleaseError::Solver { t0: t, source })
                    .and_then(|yq| sample(next_sample, &yq).map_err(ReleaseError::from));
                match point {
                    Ok(p) => track.push(p),
                    Err(e) => {
                        failure = Some(e);
                        return Control::Stop;
                    }
                }
                next_sample += TRACK_INTERVAL;
            }
            let yv = view.y;
            let res = energy([yv[0], yv[1], yv[2]], [yv[3], yv[4], yv[5]]) + yv[6] - energy0;
            ledger = ledger.max(res.abs());
            t_last = view.t;
            y_last.copy_from_slice(yv);
            Control::Continue
        };
        let out = integrate(
            rhs,
            Events {
                roots,
                count: nroots,
            },
            &y,
            (t, stop.t_max),
            &settings,
            &mut observer,
        )
        .map_err(|source| ReleaseError::Solver { t0: t, source })?;
        if let Some(e) = failure {
            return Err(e);
        }
        steps += out.steps;
        let progressed = out.t > t;
        t = out.t;
        y = out.y;
        if let Some(end) = segment_end(out.reason, t, &y, progressed, &mut stalls)? {
            break end;
        }
    };
    let r_end = [y[0], y[1], y[2]];
    let v_end = [y[3], y[4], y[5]];
    ledger = ledger.max((energy(r_end, v_end) + y[6] - energy0).abs());
    let end_point = sample(t, &y)?;
    if track.last().map(|p| p.t) != Some(t) {
        track.push(end_point);
    }
    let vrel = env.relative_velocity(r_end, v_end);
    Ok(Flight {
        release,
        release_altitude: h0,
        end,
        t_end: t,
        r_end,
        v_end,
        end_geodetic: Geodetic {
            latitude: end_point.latitude,
            longitude: end_point.longitude,
            altitude: end_point.altitude,
        },
        flight_path_angle: path_angle(r_end, v_end),
        relative_flight_path_angle: path_angle(r_end, vrel),
        relative_speed: norm(vrel),
        w_drag: y[6],
        energy0,
        ledger_residual: ledger,
        track,
        steps,
    })
}

/// How a free flight's integration segment ended (shared with [`super::tether_flight`], whose state also
/// starts with the tracked body's r and v): `Some(end)` to stop there, `None` at an apogee (go on from
/// it: the perigee root fires at both apsides), an error after [`MAX_STALLS`] apogee restarts without
/// progress in time or for a stop without a cause. `stalls` counts the restarts.
pub(crate) fn segment_end(
    reason: StopReason,
    t: f64,
    y: &[f64],
    progressed: bool,
    stalls: &mut usize,
) -> Result<Option<EndKind>, ReleaseError> {
    let failed = |reason: String| ReleaseError::Solver {
        t0: t,
        source: SolverError::Failed {
            t,
            y: y.to_vec(),
            reason,
        },
    };
    match reason {
        StopReason::EndTime => Ok(Some(EndKind::TimeLimit)),
        StopReason::Root { index: 0 } => Ok(Some(EndKind::Interface)),
        StopReason::Root { .. } => {
            if y[0] * y[3] + y[1] * y[4] + y[2] * y[5] > 0.0 {
                return Ok(Some(EndKind::Perigee));
            }
            *stalls = if progressed { 0 } else { *stalls + 1 };
            if *stalls > MAX_STALLS {
                return Err(failed(format!(
                    "{MAX_STALLS} restarts at an apogee without progress in time"
                )));
            }
            Ok(None)
        }
        StopReason::Observer => Err(failed(
            "the integration stopped without a cause".to_string(),
        )),
    }
}

/// Flight-path angle of the velocity v at r, rad: asin(r . v / (|r| |v|)) (0 for a zero vector).
pub(crate) fn path_angle(r: [f64; 3], v: [f64; 3]) -> f64 {
    let d = norm(r) * norm(v);
    if d == 0.0 {
        0.0
    } else {
        (dot(r, v) / d).clamp(-1.0, 1.0).asin()
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    const MU: f64 = 3.986_004_418e14;

    fn body() -> FreeBody {
        FreeBody {
            mu: MU,
            env: Environment::OFF,
            cda: 1.0,
            mass: 50.0,
        }
    }

    fn frame() -> EarthFrame {
        EarthFrame::new(0.9, 0.3, 0.2, 1.0).unwrap()
    }

    fn stop() -> Stop {
        Stop {
            interface_altitude: 120e3,
            t_max: 1e4,
            at_perigee: true,
        }
    }

    fn circular(radius: f64) -> ([f64; 3], [f64; 3]) {
        ([radius, 0.0, 0.0], [0.0, (MU / radius).sqrt(), 0.0])
    }

    fn field_of(e: ReleaseError) -> String {
        match e {
            ReleaseError::Param(p) => p.field,
            other => panic!("expected a parameter error, got {other}"),
        }
    }

    /// Every bad input is an error naming the quantity (never a panic).
    #[test]
    fn bad_inputs_name_the_quantity() {
        let (r, v) = circular(6.9e6);
        let f = frame();
        let s = stop();
        let run = |b: FreeBody, f: EarthFrame, t0: f64, r: [f64; 3], s: Stop, rtol: f64| {
            propagate(&b, &f, t0, r, v, &s, rtol).map(|_| ())
        };
        let cases: Vec<(&str, Result<(), ReleaseError>)> = vec![
            (
                "mass",
                run(
                    FreeBody {
                        mass: 0.0,
                        ..body()
                    },
                    f,
                    0.0,
                    r,
                    s,
                    1e-9,
                ),
            ),
            (
                "cda",
                run(
                    FreeBody {
                        cda: -1.0,
                        ..body()
                    },
                    f,
                    0.0,
                    r,
                    s,
                    1e-9,
                ),
            ),
            (
                "mu",
                run(FreeBody { mu: -1.0, ..body() }, f, 0.0, r, s, 1e-9),
            ),
            (
                "interface_altitude",
                run(
                    body(),
                    f,
                    0.0,
                    r,
                    Stop {
                        interface_altitude: 0.0,
                        ..s
                    },
                    1e-9,
                ),
            ),
            (
                "t_max",
                run(body(), f, 0.0, r, Stop { t_max: -5.0, ..s }, 1e-9),
            ),
            ("t0", run(body(), f, f64::NAN, r, s, 1e-9)),
            ("rtol", run(body(), f, 0.0, r, s, 0.5)),
            (
                "r0[1]",
                run(body(), f, 0.0, [7e6, f64::INFINITY, 0.0], s, 1e-9),
            ),
            (
                "inclination",
                run(
                    body(),
                    EarthFrame {
                        inclination: 4.0,
                        ..f
                    },
                    0.0,
                    r,
                    s,
                    1e-9,
                ),
            ),
            (
                "release altitude",
                run(body(), f, 0.0, [R_EQ_EARTH + 100e3, 0.0, 0.0], s, 1e-9),
            ),
        ];
        for (name, res) in cases {
            let e = res.expect_err(name);
            let msg = e.to_string();
            assert_eq!(field_of(e), name, "{msg}");
        }
        // a hyperbolic release
        let e = propagate(&body(), &f, 0.0, r, [0.0, 2e4, 0.0], &s, 1e-9).unwrap_err();
        assert!(matches!(e, ReleaseError::NotElliptic { .. }), "{e}");
    }

    /// Osculating elements of a state built from known elements (a = 7000 km, e = 0.1, nu = 60 deg)
    /// come back to 1e-12 relative (a handful of roundings in the closed forms).
    #[test]
    fn osculating_recovers_the_elements() {
        let (a, e, nu) = (7.0e6, 0.1, 60f64.to_radians());
        let p = a * (1.0 - e * e);
        let r = p / (1.0 + e * nu.cos());
        let s = (MU / p).sqrt();
        let pos = [r * nu.cos(), r * nu.sin(), 0.0];
        let vel = [-s * nu.sin(), s * (e + nu.cos()), 0.0];
        let el = osculating(MU, pos, vel).unwrap();
        assert!((el.a / a - 1.0).abs() < 1e-12, "{}", el.a);
        assert!((el.e - e).abs() < 1e-12, "{}", el.e);
        assert!((el.r_perigee / (a * (1.0 - e)) - 1.0).abs() < 1e-12);
        assert!((el.r_apogee / (a * (1.0 + e)) - 1.0).abs() < 1e-12);
        assert!((el.true_anomaly - nu).abs() < 1e-12, "{}", el.true_anomaly);
    }

    /// Hyperbolic, parabolic-or-worse, rectilinear and central states are errors, not NaN.
    #[test]
    fn osculating_rejects_unbound_and_degenerate_states() {
        let r = [7e6, 0.0, 0.0];
        let vesc = (2.0 * MU / 7e6).sqrt();
        for v in [[0.0, 1.01 * vesc, 0.0], [3e3, 0.0, 0.0], [0.0, 0.0, 0.0]] {
            assert!(matches!(
                osculating(MU, r, v),
                Err(ReleaseError::NotElliptic { .. })
            ));
        }
        assert!(osculating(MU, [0.0; 3], [0.0, 7e3, 0.0]).is_err());
        assert!(osculating(-1.0, r, [0.0, 7e3, 0.0]).is_err());
    }
}
