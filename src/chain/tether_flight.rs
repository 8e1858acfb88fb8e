//! The free flight of a piece of the chain cut loose from the deployer: the end body with the tether
//! beyond the cut (issue 16, low orbits; not in the paper).
//!
//! [`super::release::propagate`] flies a body alone (the capsule). When the tether is cut at one of its
//! links instead, the freed piece is the chain's points beyond the cut — the end body and the formed
//! tether sections between it and the cut — still joined by their one-sided Hooke links (eq. 30) and
//! now free of the mechanism. [`cut_piece`] takes them out of a chain state; [`propagate_piece`]
//! integrates them under central gravity, J2 on every point, the cross-flow drag of every link and the
//! drag of the end body ([`super::environment`], the same forces as the chain's), to the interface
//! altitude of the end body, to its first perigee, or to a time limit.
//!
//! # Where the cut falls
//! A formed section's mass sits on the point at its inner end (point k carries link k, between points k
//! and k+1; link 0, the one growing out of the mechanism, is still lumped in body 1:
//! [`super::insertion`]). Cutting link j - 1 therefore frees points j..n-1 with links j..n-2 and their
//! masses exactly, and leaves the cut link's material with the remaining system: mass and momentum are
//! split without any interpolation, and the cut can fall anywhere in link j - 1 (its tension, and so the
//! state after the cut, does not depend on where). The tether kept with the end body is the sum of the
//! rest lengths of links j..n-2; [`link_for_kept_length`] picks the j whose kept length is nearest to the
//! one asked for (the resolution is one segment).
//!
//! # Coordinates
//! The state is the end body's absolute position and velocity in the model's inertial frame and, for
//! every other point, its position and velocity relative to the end body:
//! `[r_b, v_b, p_0, u_0, ..., p_{n-2}, u_{n-2}, W_drag, W_damp]` (m, m/s, J). Relative coordinates resolve
//! the centimetre stretches of the links to the solver's absolute tolerance, which absolute ones (7e6 m)
//! would lose; the relative gravity g(r_b + p) - g(r_b) is the cancellation-free
//! [`super::forces::gravity_difference`].
//!
//! # Energy ledger
//! E = sum m_k (|v_k|^2 / 2 - mu / |r_k| + V_J2(r_k)) + sum c (d - l)^2 / (2 l) over taut links (J), the
//! drag work W_drag = -int sum F_drag . v dt and the work of the links' damping
//! W_damp = int sum eta (d')^2 / l dt (zero without damping): E + W_drag + W_damp is an invariant of the
//! exact flow (the J2 field is static in the inertial frame), and its drift over the flight measures the
//! integration error ([`PieceFlight::ledger_residual`]).

use super::environment::{Atmosphere, Environment};
use super::forces::gravity_difference;
use super::release::{
    geodetic, geodetic_altitude, osculating, path_angle, segment_end, EarthFrame, Elements,
    EndKind, Geodetic, ReleaseError, Stop, TrackPoint, TRACK_INTERVAL,
};
use super::Chain;
use crate::params::{format_value, ParamError};
use crate::solver::{integrate, Control, Events, Settings, Tolerances};

/// A freed piece of tether with its end body (module documentation). SI units. Point 0 is the cut end,
/// the last point the end body.
#[derive(Debug, Clone, PartialEq)]
pub struct FreePiece {
    /// Gravitational parameter mu, m^3/s^2.
    pub mu: f64,
    /// J2, the atmosphere, the Earth's rotation and the tether's drag (`env.tether`); its `pole` (and an
    /// NRLMSISE-00 atmosphere's frame) is replaced by the frame's ([`Environment::with_frame`]) and its
    /// `body_cda` is not used (the end body's
    /// C_d A is [`Self::end_cda`]).
    pub env: Environment,
    /// Axial stiffness c = EA of the tether, N (eq. 30).
    pub stiffness: f64,
    /// Internal damping eta of the links, N s (tension += eta d' / l when taut; 0 in the paper).
    pub damping: f64,
    /// Masses of the points, kg, the cut end first and the end body last.
    pub masses: Vec<f64>,
    /// Rest lengths of the links between consecutive points, m (one fewer than the points).
    pub rest: Vec<f64>,
    /// C_d A of the end body, m^2 (>= 0).
    pub end_cda: f64,
}

impl FreePiece {
    /// Number of points.
    pub fn n(&self) -> usize {
        self.masses.len()
    }

    /// Total mass, kg.
    pub fn mass(&self) -> f64 {
        self.masses.iter().sum()
    }

    /// Total rest length of the tether kept with the end body, m.
    pub fn tether_length(&self) -> f64 {
        self.rest.iter().sum()
    }

    /// Validate: mu, stiffness and masses > 0, damping and end C_d A >= 0, rest lengths > 0, one fewer
    /// than the points, at least one point.
    pub fn validate(&self) -> Result<(), ParamError> {
        crate::params::positive("mu", self.mu)?;
        crate::params::positive("c", self.stiffness)?;
        crate::params::non_negative("damping", self.damping)?;
        crate::params::non_negative("end body CdA", self.end_cda)?;
        if self.masses.is_empty() || self.rest.len() + 1 != self.masses.len() {
            return Err(ParamError::new(
                "rest",
                self.rest.len() as f64,
                format!(
                    "a piece of {} points needs {} rest lengths",
                    self.masses.len(),
                    self.masses.len().saturating_sub(1)
                ),
            ));
        }
        for (k, m) in self.masses.iter().enumerate() {
            crate::params::positive(&format!("masses[{k}]"), *m)?;
        }
        for (k, l) in self.rest.iter().enumerate() {
            crate::params::positive(&format!("rest[{k}]"), *l)?;
        }
        crate::params::finite("env.j2", self.env.j2)?;
        crate::params::positive("env.r_eq", self.env.r_eq)?;
        crate::params::finite("env.earth_rate", self.env.earth_rate)?;
        self.env.atmosphere.validate()?;
        Ok(())
    }
}

/// The freed points of a cut chain ([`cut_piece`]), the cut end first. SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct Cut {
    /// Masses of the freed points, kg.
    pub masses: Vec<f64>,
    /// Rest lengths of the links between them, m.
    pub rest: Vec<f64>,
    /// Absolute positions, model frame, m.
    pub r: Vec<[f64; 3]>,
    /// Absolute velocities, model frame, m/s.
    pub v: Vec<[f64; 3]>,
}

/// The points of a chain beyond a cut of link `j - 1` (module documentation): for `j` in 1..=n-1, the
/// masses of points j..n-1 (kg), the rest lengths of links j..n-2 (m) and the absolute positions and
/// velocities (model frame, m and m/s) given by `absolute(k)` for each freed point k.
pub fn cut_piece(
    chain: &Chain,
    j: usize,
    absolute: impl Fn(usize) -> ([f64; 3], [f64; 3]),
) -> Result<Cut, ParamError> {
    let n = chain.n();
    if !(1..n).contains(&j) {
        return Err(ParamError::new(
            "cut link",
            j as f64,
            format!(
                "the first freed point must be in 1..={} for {n} points",
                n - 1
            ),
        ));
    }
    let masses = chain.masses[j..].to_vec();
    // link k (1..n-2) has rest fixed_rest[k - 1]
    let rest = chain.fixed_rest[j - 1..].to_vec();
    let (r, v): (Vec<_>, Vec<_>) = (j..n).map(absolute).unzip();
    Ok(Cut { masses, rest, r, v })
}

/// The first freed point j (1..=n-1) for which the tether kept with the end body, the sum of the rest
/// lengths of links j..n-2 (m), is nearest to `kept` (m); ties go to the longer piece. Returns j and
/// that length.
pub fn link_for_kept_length(chain: &Chain, kept: f64) -> (usize, f64) {
    let n = chain.n();
    let mut best = (n - 1, 0.0);
    let mut length = 0.0;
    for j in (1..n).rev() {
        if j < n - 1 {
            length += chain.fixed_rest[j - 1];
        }
        if (length - kept).abs() <= (best.1 - kept).abs() {
            best = (j, length);
        }
    }
    best
}

/// The free flight of a piece ([`propagate_piece`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PieceFlight {
    /// How the flight ended (the end body's interface or perigee, or the time limit).
    pub end: EndKind,
    /// End time, s.
    pub t_end: f64,
    /// The end body's position and inertial velocity at the end, model frame, m and m/s.
    pub body_end: ([f64; 3], [f64; 3]),
    /// The end body's geodetic coordinates at the end.
    pub body_geodetic: Geodetic,
    /// The end body's inertial flight-path angle at the end, rad (negative descending).
    pub flight_path_angle: f64,
    /// The flight-path angle of the end body's velocity relative to the rotating atmosphere, rad.
    pub relative_flight_path_angle: f64,
    /// The end body's speed relative to the rotating atmosphere at the end, m/s.
    pub relative_speed: f64,
    /// Osculating elements of the end body at release (two-body).
    pub body_release: Elements,
    /// Osculating elements of the piece's centre of mass at release (two-body).
    pub cm_release: Elements,
    /// Geodetic altitude of the end body at release, m.
    pub release_altitude: f64,
    /// Lowest and highest geodetic altitude of the piece's points at the end, m.
    pub altitude_span_end: (f64, f64),
    /// Distance between the piece's two ends at the end, m.
    pub span_end: f64,
    /// Largest link tension over the accepted steps, N.
    pub max_tension: f64,
    /// Drag work W_drag at the end, J.
    pub w_drag: f64,
    /// Work of the links' damping W_damp at the end, J.
    pub w_damp: f64,
    /// Energy at release, J (module documentation).
    pub energy0: f64,
    /// Largest |E + W_drag + W_damp - E_0| over the accepted steps, J.
    pub ledger_residual: f64,
    /// Largest relative change of the angular momentum's component along the Earth's axis over the
    /// accepted steps (conserved without drag: the central and the J2 fields are symmetric about it).
    pub axial_momentum_drift: f64,
    /// The end body's track: the release, the first accepted step after every [`TRACK_INTERVAL`], the
    /// end (times of the steps themselves, not interpolated).
    pub track: Vec<TrackPoint>,
    /// Accepted steps.
    pub steps: usize,
}

/// Flies a freed piece from its release state (absolute positions `r0` and velocities `v0` of its points,
/// model frame, m and m/s, the cut end first) at time `t0` (s) until `stop` (the interface or the first
/// perigee of the end body, or `stop.t_max`), with Tsit45 at relative tolerance `rtol` (module
/// documentation). Errors: invalid input, a release below the interface, a failed integration.
pub fn propagate_piece(
    piece: &FreePiece,
    frame: &EarthFrame,
    t0: f64,
    r0: &[[f64; 3]],
    v0: &[[f64; 3]],
    stop: &Stop,
    rtol: f64,
) -> Result<PieceFlight, ReleaseError> {
    piece.validate()?;
    frame.validate()?;
    let n = piece.n();
    if r0.len() != n || v0.len() != n {
        return Err(ParamError::new(
            "release state",
            r0.len().min(v0.len()) as f64,
            format!("needs a position and a velocity for each of the {n} points"),
        )
        .into());
    }
    for (k, (r, v)) in r0.iter().zip(v0).enumerate() {
        for j in 0..3 {
            crate::params::finite(&format!("r0[{k}][{j}]"), r[j])?;
            crate::params::finite(&format!("v0[{k}][{j}]"), v[j])?;
        }
    }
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
    let env = piece.env.with_frame(frame);
    let pole = env.pole;
    let b = n - 1;
    let h0 = geodetic_altitude(pole, r0[b]);
    if h0.is_nan() || h0 <= h_int {
        return Err(ParamError::new(
            "release altitude",
            h0,
            format!(
                "the geodetic altitude of the end body at release must be above the interface altitude {} m",
                format_value(h_int)
            ),
        )
        .into());
    }
    let mu = piece.mu;
    let total = piece.mass();
    let cm = |r: &[[f64; 3]]| -> [f64; 3] {
        std::array::from_fn(|j| {
            r.iter()
                .zip(&piece.masses)
                .map(|(x, m)| m * x[j])
                .sum::<f64>()
                / total
        })
    };
    let cm_release = osculating(mu, cm(r0), cm(v0))?;
    let body_release = osculating(mu, r0[b], v0[b])?;
    let dim = 6 * n + 2;
    let (iw_drag, iw_damp) = (6 * n, 6 * n + 1);
    // state from absolute positions and velocities (module documentation)
    let mut y = vec![0.0; dim];
    y[..3].copy_from_slice(&r0[b]);
    y[3..6].copy_from_slice(&v0[b]);
    for k in 0..b {
        for j in 0..3 {
            y[6 * (k + 1) + j] = r0[k][j] - r0[b][j];
            y[6 * (k + 1) + 3 + j] = v0[k][j] - v0[b][j];
        }
    }
    let drag = env.has_drag() || (env.atmosphere != Atmosphere::None && piece.end_cda > 0.0);
    let j2 = env.has_j2();
    let model = Model {
        piece,
        env,
        mu,
        drag,
        j2,
    };
    let energy0 = model.energy(&y);
    let h_axis0 = model.axial_momentum(&y);
    let rhs = |t: f64, y: &[f64], dy: &mut [f64]| model.rhs(t, y, dy);
    let nroots = if stop.at_perigee { 2 } else { 1 };
    let roots = |_t: f64, y: &[f64], g: &mut [f64]| {
        g[0] = geodetic_altitude(pole, [y[0], y[1], y[2]]) - h_int;
        if g.len() > 1 && nroots > 1 {
            g[1] = y[0] * y[3] + y[1] * y[4] + y[2] * y[5];
        }
    };
    let rn = norm(r0[b]);
    let vn = norm(v0[b]).max(1.0);
    // relative coordinates: the tether's length and the speed of its waves set the scales
    let lscale = piece.tether_length().max(1.0);
    let wscale = (piece.stiffness / (total / lscale)).sqrt().min(vn);
    let mut atol = vec![0.0; dim];
    for k in 0..n {
        let (ps, vs) = if k == 0 {
            (rn, vn)
        } else {
            (lscale * 1e-3, wscale * 1e-3)
        };
        atol[6 * k..6 * k + 3].fill(rtol * ps);
        atol[6 * k + 3..6 * k + 6].fill(rtol * vs);
    }
    let escale = total * mu / rn;
    atol[iw_drag] = rtol * escale;
    atol[iw_damp] = rtol * escale;
    let settings = Settings {
        max_steps: 10_000_000,
        ..Settings::new(Tolerances { rtol, atol })
    };
    let sample = |t: f64, y: &[f64]| -> Result<TrackPoint, ParamError> {
        let g = geodetic(frame.to_ecef(t, [y[0], y[1], y[2]]))?;
        Ok(TrackPoint {
            t,
            altitude: g.altitude,
            latitude: g.latitude,
            longitude: g.longitude,
        })
    };
    let mut t = t0;
    let mut track = vec![sample(t0, &y)?];
    let mut next_sample = t0 + TRACK_INTERVAL;
    let (mut ledger, mut h_drift, mut max_tension) = (0.0_f64, 0.0_f64, model.max_tension(&y));
    let mut steps = 0usize;
    let mut stalls = 0usize;
    let end = loop {
        let mut failure: Option<ParamError> = None;
        let mut observer = |view: &crate::solver::StepView<'_>| {
            let yv = view.y;
            let res = model.energy(yv) + yv[iw_drag] + yv[iw_damp] - energy0;
            ledger = ledger.max(res.abs());
            h_drift = h_drift.max(((model.axial_momentum(yv) - h_axis0) / h_axis0).abs());
            max_tension = max_tension.max(model.max_tension(yv));
            if view.t >= next_sample {
                match sample(view.t, yv) {
                    Ok(p) => track.push(p),
                    Err(e) => {
                        failure = Some(e);
                        return Control::Stop;
                    }
                }
                while next_sample <= view.t {
                    next_sample += TRACK_INTERVAL;
                }
            }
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
            return Err(e.into());
        }
        steps += out.steps;
        let progressed = out.t > t;
        t = out.t;
        y = out.y;
        if let Some(end) = segment_end(out.reason, t, &y, progressed, &mut stalls)? {
            break end;
        }
    };
    ledger = ledger.max((model.energy(&y) + y[iw_drag] + y[iw_damp] - energy0).abs());
    let end_point = sample(t, &y)?;
    if track.last().map(|p| p.t) != Some(t) {
        track.push(end_point);
    }
    let rb = [y[0], y[1], y[2]];
    let vb = [y[3], y[4], y[5]];
    let vrel = env.relative_velocity(rb, vb);
    let mut span = (f64::INFINITY, f64::NEG_INFINITY);
    for k in 0..n {
        let h = geodetic_altitude(pole, model.position(&y, k));
        span = (span.0.min(h), span.1.max(h));
    }
    Ok(PieceFlight {
        end,
        t_end: t,
        body_end: (rb, vb),
        body_geodetic: Geodetic {
            latitude: end_point.latitude,
            longitude: end_point.longitude,
            altitude: end_point.altitude,
        },
        flight_path_angle: path_angle(rb, vb),
        relative_flight_path_angle: path_angle(rb, vrel),
        relative_speed: norm(vrel),
        body_release,
        cm_release,
        release_altitude: h0,
        altitude_span_end: span,
        span_end: norm(sub(model.position(&y, 0), rb)),
        max_tension,
        w_drag: y[iw_drag],
        w_damp: y[iw_damp],
        energy0,
        ledger_residual: ledger,
        axial_momentum_drift: h_drift,
        track,
        steps,
    })
}

/// The piece's equations in end-body-centred coordinates (module documentation).
struct Model<'a> {
    piece: &'a FreePiece,
    env: Environment,
    mu: f64,
    drag: bool,
    j2: bool,
}

impl Model<'_> {
    /// State slot of point k (the end body, point n - 1, is slot 0; point k < n - 1 is slot k + 1).
    fn slot(&self, k: usize) -> usize {
        if k + 1 == self.piece.n() {
            0
        } else {
            k + 1
        }
    }

    /// Absolute position of point k, m.
    fn position(&self, y: &[f64], k: usize) -> [f64; 3] {
        let s = 6 * self.slot(k);
        if s == 0 {
            [y[0], y[1], y[2]]
        } else {
            [y[0] + y[s], y[1] + y[s + 1], y[2] + y[s + 2]]
        }
    }

    /// Absolute velocity of point k, m/s.
    fn velocity(&self, y: &[f64], k: usize) -> [f64; 3] {
        let s = 6 * self.slot(k) + 3;
        if s == 3 {
            [y[3], y[4], y[5]]
        } else {
            [y[3] + y[s], y[4] + y[s + 1], y[5] + y[s + 2]]
        }
    }

    /// Tension of link k (between points k and k + 1), N, and its damping part.
    fn tension(&self, y: &[f64], k: usize) -> (f64, f64, [f64; 3], f64) {
        let dr = sub(self.position(y, k + 1), self.position(y, k));
        let d = norm(dr);
        let rest = self.piece.rest[k];
        if d <= rest {
            return (0.0, 0.0, dr, d);
        }
        let te = self.piece.stiffness * (d / rest - 1.0);
        if self.piece.damping == 0.0 {
            return (te, 0.0, dr, d);
        }
        let dv = sub(self.velocity(y, k + 1), self.velocity(y, k));
        let td = self.piece.damping * dot(dr, dv) / (d * rest);
        (te + td, td, dr, d)
    }

    /// Largest link tension, N.
    fn max_tension(&self, y: &[f64]) -> f64 {
        (0..self.piece.n().saturating_sub(1))
            .map(|k| self.tension(y, k).0)
            .fold(0.0, f64::max)
    }

    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let n = self.piece.n();
        let b = n - 1;
        let masses = &self.piece.masses;
        let rb = [y[0], y[1], y[2]];
        // forces other than the central field on each point (N), then accelerations
        let mut f = vec![[0.0; 3]; n];
        let mut damp_power = 0.0;
        for k in 0..n - 1 {
            let (tt, td, dr, d) = self.tension(y, k);
            if tt != 0.0 {
                let s = tt / d;
                for j in 0..3 {
                    f[k][j] += s * dr[j];
                    f[k + 1][j] -= s * dr[j];
                }
                if td != 0.0 {
                    let dv = sub(self.velocity(y, k + 1), self.velocity(y, k));
                    // the damping force's power on the link's stretch rate, as a positive dissipation
                    damp_power += td * dot(dr, dv) / d;
                }
            }
        }
        let mut drag_power = 0.0;
        if self.drag {
            for k in 0..n - 1 {
                let (ra, va) = (self.position(y, k), self.velocity(y, k));
                let (rc, vc) = (self.position(y, k + 1), self.velocity(y, k + 1));
                let fs = self.env.segment_drag(t, ra, va, rc, vc);
                for j in 0..3 {
                    f[k][j] += 0.5 * fs[j];
                    f[k + 1][j] += 0.5 * fs[j];
                }
                drag_power += 0.5 * (dot(fs, va) + dot(fs, vc));
            }
            if self.piece.end_cda > 0.0 {
                let vb = self.velocity(y, b);
                let fb = self.env.body_drag(t, self.piece.end_cda, rb, vb);
                for j in 0..3 {
                    f[b][j] += fb[j];
                }
                drag_power += dot(fb, vb);
            }
        }
        let acc = |k: usize, r: [f64; 3]| -> [f64; 3] {
            let mut a = [
                f[k][0] / masses[k],
                f[k][1] / masses[k],
                f[k][2] / masses[k],
            ];
            if self.j2 {
                let aj = self.env.j2_acceleration(self.mu, r);
                for j in 0..3 {
                    a[j] += aj[j];
                }
            }
            a
        };
        // the end body: absolute
        let rbn = norm(rb);
        let g = -self.mu / (rbn * rbn * rbn);
        let ab = acc(b, rb);
        dy[..3].copy_from_slice(&y[3..6]);
        for j in 0..3 {
            dy[3 + j] = g * rb[j] + ab[j];
        }
        // the others: relative to the end body
        for k in 0..b {
            let s = 6 * (k + 1);
            let p = [y[s], y[s + 1], y[s + 2]];
            let gd = gravity_difference(self.mu, rb, p);
            let ak = acc(k, [rb[0] + p[0], rb[1] + p[1], rb[2] + p[2]]);
            for j in 0..3 {
                dy[s + j] = y[s + 3 + j];
                dy[s + 3 + j] = gd[j] + ak[j] - ab[j];
            }
        }
        dy[6 * n] = -drag_power;
        dy[6 * n + 1] = damp_power;
    }

    /// Energy E (module documentation), J.
    fn energy(&self, y: &[f64]) -> f64 {
        let n = self.piece.n();
        let mut e = 0.0;
        for k in 0..n {
            let (r, v) = (self.position(y, k), self.velocity(y, k));
            let m = self.piece.masses[k];
            e += m * (0.5 * dot(v, v) - self.mu / norm(r));
            if self.j2 {
                e += m * self.env.j2_potential(self.mu, r);
            }
        }
        for k in 0..n - 1 {
            let d = norm(sub(self.position(y, k + 1), self.position(y, k)));
            let rest = self.piece.rest[k];
            if d > rest {
                e += self.piece.stiffness * (d - rest).powi(2) / (2.0 * rest);
            }
        }
        e
    }

    /// Angular momentum about the Earth's centre along the Earth's axis, kg m^2/s.
    fn axial_momentum(&self, y: &[f64]) -> f64 {
        let p = self.env.pole;
        (0..self.piece.n())
            .map(|k| {
                let (r, v) = (self.position(y, k), self.velocity(y, k));
                let h = [
                    r[1] * v[2] - r[2] * v[1],
                    r[2] * v[0] - r[0] * v[2],
                    r[0] * v[1] - r[1] * v[0],
                ];
                self.piece.masses[k] * dot(h, p)
            })
            .sum()
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
