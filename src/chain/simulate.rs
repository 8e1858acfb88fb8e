//! Integrate the chain between insertions and mechanism switches, restart the solver with the new
//! dimension or mode, and log the insertions and the invariants.
//!
//! # The mechanism's limits
//! The mechanism only brakes, never pulls tether in, and cannot brake with less than its minimum force
//! F_min (`ChainSpec::f_min`, the paper's "minimum control force", 0.02 N in its cases; 0 allowed). These
//! limits are modes, switched by located events, never by clipping inside the right-hand side:
//! - `Release`: F from the feedback law (23); leaves when F falls through F_min (to `Free`) or V_l falls
//!   through 0 (to `Locked`);
//! - `Free`: F = F_min (the law asks for less than the brake can give); back to `Release` when the law's
//!   F rises through F_min, to `Locked` when V_l falls through 0 (possible only if F_min > 0);
//! - `Locked`: V_l = 0, l fixed (the brake holds); released when the tension T_0 rises through the
//!   brake force max(F, F_min), to `Release` or `Free` as F compares with F_min.

use super::controller::{FloorBrake, SampledLoop};
use super::forces::{Brake, ChainModel, ConstantBrake, KeplerOrbit, Mechanism, Reference};
use super::insertion::{insert, InsertionRecord, VelocityRule};
use super::rosenbrock::{integrate_rosenbrock, Axes, RosenbrockMethod, RosenbrockSettings};
use super::rotating::integrate_implicit_turning;
use super::verlet::{integrate_verlet, VerletSettings};
use super::{idx_l, tolerances, Chain, ChainParams};
use crate::control::sampled::{Floor, INSTANT_EPS};

/// Largest step of the Verlet method in a chain simulation, s: the slow dynamics (orbital rate
/// 1e-3 rad/s) are resolved to (h Omega)^2 ~ 1e-6 even at this step; the chain's stiffness bounds the
/// step far below it in practice.
pub const VERLET_H_MAX: f64 = 1.0;
/// Largest step of the Rosenbrock method in a chain simulation, s: a twentieth of the 105 min orbit
/// (its error control sets the step far below it in practice).
pub const ROSENBROCK_H_MAX: f64 = 300.0;
use crate::control::feedback::Feedback;
use crate::params::{Orbit, ParamError, SystemParams};
use crate::solver::{
    integrate, Control, Events, ImplicitMethod, LinearAlgebra, Settings, SolverError, StopReason,
};
use thiserror::Error;

/// The feedback law (23) ([`Feedback`]) as the mechanism's brake.
impl Brake for Feedback<'_, '_> {
    fn force(&self, t: f64, l: f64, v: f64) -> f64 {
        Feedback::force(self, t, l, v)
    }
    fn gradient(&self, _t: f64, _l: f64, _v: f64) -> (f64, f64) {
        (self.p_l, self.p_v)
    }
    fn breakpoints(&self) -> Vec<f64> {
        Feedback::breakpoints(self)
    }
    fn nominal(&self, t: f64) -> Option<(f64, f64)> {
        Some(Feedback::nominal(self, t))
    }
}

/// Mode of the mechanism (module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MechanismMode {
    /// Braking with the feedback force.
    Release,
    /// Brake at its minimum force (F = F_min).
    Free,
    /// Held: V_l = 0.
    Locked,
}

/// The separation of the two spacecraft.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Separation {
    /// Relative speed L'(0), m/s.
    pub v0: f64,
    /// Initial distance L0 along the separation direction, m (the chain starts with one link of this rest
    /// length).
    pub l0: f64,
    /// In-plane direction error: angle from the local vertical toward the along-track axis, rad.
    pub d_theta: f64,
    /// Out-of-plane direction error, rad.
    pub d_beta: f64,
}

/// Settings of a chain simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainSpec {
    /// The spacecraft and the tether.
    pub sys: SystemParams,
    /// The initial circular orbit of the centre of mass.
    pub orbit: Orbit,
    /// Stiffness, damping, mechanism inertia.
    pub params: ChainParams,
    /// Rest length of a formed section, m (L_end / (n - 1)).
    pub segment: f64,
    /// Rest length of the first link right after an insertion, m.
    pub first_min: f64,
    /// Number of points when fully deployed.
    pub n_final: usize,
    /// Velocity rule for new points.
    pub rule: VelocityRule,
    /// Feedback gains (N/m, N s/m).
    pub gains: (f64, f64),
    /// The brake's minimum force F_min, N (>= 0).
    pub f_min: f64,
    /// Integration method.
    pub method: ChainMethod,
    /// Relative tolerance.
    pub rtol: f64,
    /// End time, s.
    pub t_end: f64,
    /// Output interval, s.
    pub dt_out: f64,
    /// Every how many output intervals the positions of all points are kept (0: never).
    pub points_every: usize,
    /// Scale of the relative positions for the absolute tolerance, m (atol = rtol * scale).
    pub pos_scale: f64,
    /// Scale of the relative velocities for the absolute tolerance, m/s.
    pub vel_scale: f64,
    /// The initial orbit of the centre of mass when it is not the circular `orbit` (an ellipse, or a
    /// circle of another radius), in the model's frame ([`super::environment`]); None: `orbit`. The
    /// nominal program stays the one designed for `orbit`.
    pub initial_orbit: Option<KeplerOrbit>,
}

/// How the chain is integrated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ChainMethod {
    /// A stiff implicit method with the Jacobian from [`ChainModel::jvp`], dense or sparse.
    Implicit(ImplicitMethod, LinearAlgebra),
    /// The explicit Tsitouras 5(4) pair, for comparison: its step is bounded by the highest axial
    /// frequency of the chain (the short first link after an insertion), not by accuracy.
    Explicit,
    /// Velocity Verlet with the brake treated implicitly ([`super::verlet`]), at `fraction` of its
    /// stability limit (in (0, 1)); no error estimate, second order. Undamped links only.
    Verlet {
        /// Fraction of the stability limit h omega_max = 2.
        fraction: f64,
    },
    /// A linearly implicit Rosenbrock method written for the chain ([`super::rosenbrock`]): one
    /// block-tridiagonal factorization per step, error-controlled, in axes turning with the orbit, its
    /// step size kept through insertions and mechanism switches. Undamped links only.
    Rosenbrock {
        /// The method's coefficients.
        method: RosenbrockMethod,
        /// Its relative tolerance, in place of the scenario's `rtol` (None: the scenario's).
        rtol: Option<f64>,
    },
}

impl ChainMethod {
    /// The Verlet method's default fraction of its stability limit (validation/CHAIN.md, work-precision).
    pub const VERLET_FRACTION: f64 = 0.5;

    /// The relative tolerance of "rodas3": the loosest of those measured at which RODAS3 meets the
    /// accuracy bar of issue 14 on the law (24) paper cases at 1 km and 3 km segments, ideal and -20 deg
    /// (validation/CHAIN.md, "Speed: the linearly implicit method").
    pub const RODAS3_RTOL: f64 = 3e-6;

    /// The default, chosen on the work-precision comparison in `validation/CHAIN.md`: the explicit Tsit45.
    /// On the paper's cases (1-3 km segments) the undamped axial modes are excited at amplitudes far above
    /// any useful tolerance, so the implicit methods must resolve them too; Tsit45's step, bounded by its
    /// stability limit, is then as short as theirs, four times cheaper, and already accurate to 1e-6 m.
    /// ESDIRK34 with the sparse Jacobian is the choice for stiffer set-ups (much shorter first links,
    /// stiffer tethers, damped links).
    pub const DEFAULT: ChainMethod = ChainMethod::Explicit;

    /// The relative tolerance the method runs at, given the scenario's `rtol`: a Rosenbrock method's own
    /// tolerance where it has one, the scenario's otherwise (the Verlet method has none and ignores it).
    pub fn rtol(&self, scenario_rtol: f64) -> f64 {
        match self {
            ChainMethod::Rosenbrock { rtol: Some(r), .. } => *r,
            _ => scenario_rtol,
        }
    }

    /// The method without its setting: [`Self::label`], except "Verlet" for every fraction and the
    /// Rosenbrock methods' name without their tolerance.
    pub fn family(&self) -> String {
        match self {
            ChainMethod::Verlet { .. } => "Verlet".to_string(),
            ChainMethod::Rosenbrock { method, .. } => ChainMethod::Rosenbrock {
                method: *method,
                rtol: None,
            }
            .label(),
            m => m.label(),
        }
    }

    /// A short label, e.g. "ESDIRK34 (sparse)".
    pub fn label(&self) -> String {
        match self {
            ChainMethod::Implicit(m, la) => {
                let m = match m {
                    ImplicitMethod::Bdf => "BDF",
                    ImplicitMethod::TrBdf2 => "TR-BDF2",
                    ImplicitMethod::Esdirk34 => "ESDIRK34",
                };
                let la = match la {
                    LinearAlgebra::Sparse => "sparse",
                    LinearAlgebra::Dense => "dense",
                };
                format!("{m} ({la})")
            }
            ChainMethod::Explicit => "Tsit45 (explicit)".to_string(),
            ChainMethod::Verlet { fraction } => format!("Verlet ({fraction} of stability)"),
            ChainMethod::Rosenbrock { method, rtol } => {
                let m = match method {
                    RosenbrockMethod::Rodas3 => "RODAS3",
                    RosenbrockMethod::Ros34Pw2 => "ROS34PW2",
                    RosenbrockMethod::Rodas4 => "RODAS4",
                };
                match rtol {
                    Some(r) => format!("{m} (rtol {r:e})"),
                    None => m.to_string(),
                }
            }
        }
    }
}

/// One logged sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// Number of points.
    pub n: usize,
    /// Released length l, m.
    pub l: f64,
    /// Release rate V_l, m/s.
    pub v_l: f64,
    /// Tension of the first link, N.
    pub t0: f64,
    /// Body 1 position and velocity (inertial), m and m/s.
    pub body1: [f64; 6],
    /// Body 2 position and velocity (inertial).
    pub body2: [f64; 6],
    /// Position of the centre of mass of the whole system, m (inertial).
    pub cm: [f64; 3],
    /// Velocity of the centre of mass, m/s (inertial).
    pub cm_v: [f64; 3],
    /// Energy, J.
    pub energy: f64,
    /// Work of the brake, J.
    pub w_brake: f64,
    /// Work of the growing first link, J.
    pub w_rest: f64,
    /// Work of the drag forces, J (energy removed; 0 without drag, [`super::environment`]).
    pub w_drag: f64,
    /// Sum of the energy changes at insertions so far, J.
    pub w_insert: f64,
    /// Mechanism mode.
    pub mode: MechanismMode,
    /// Inertial positions of all points, m (body 1 first), at every `points_every`-th output time;
    /// empty otherwise.
    pub points: Vec<[f64; 3]>,
}

/// A finished chain simulation.
#[derive(Debug, Clone)]
pub struct ChainRun {
    /// Samples at the output interval (and at every insertion and switch).
    pub samples: Vec<Sample>,
    /// The insertions.
    pub insertions: Vec<InsertionRecord>,
    /// Mechanism switches (time, from, to).
    pub switches: Vec<(f64, MechanismMode, MechanismMode)>,
    /// Accepted steps.
    pub steps: usize,
    /// The largest |l - L(t)| and |V_l - V(t)| over every accepted step and sample, m and m/s, against the
    /// nominal length and rate of the brake ([`Brake::nominal`]); zero for a brake without a program.
    pub step_extremes: (f64, f64),
}

/// Failure of a chain simulation.
#[derive(Debug, Clone, Error)]
pub enum ChainError {
    /// Invalid input.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The solver failed.
    #[error("chain solver failed with {n} points: {source}")]
    Solver {
        /// Number of points at the failure.
        n: usize,
        /// The solver's error (time, state, reason).
        #[source]
        source: SolverError,
    },
}

impl ChainSpec {
    /// The origin of the state's coordinates: the initial orbit of the centre of mass (a circle, or the
    /// Kepler ellipse of [`Self::initial_orbit`]).
    pub fn reference(&self) -> Reference {
        match self.initial_orbit {
            Some(k) if k.e > 0.0 => Reference::Kepler(k),
            Some(k) => Reference::Circular {
                radius: k.a,
                omega: k.mean_motion,
            },
            None => Reference::Circular {
                radius: self.orbit.radius(),
                omega: self.orbit.omega(),
            },
        }
    }

    /// Check the settings: a positive segment no longer than the end length it divides, etc.
    pub fn validate(&self, l_end: f64) -> Result<(), ParamError> {
        crate::params::positive("segment", self.segment)?;
        if self.segment > l_end {
            return Err(ParamError::new(
                "segment",
                self.segment,
                format!("must be <= L_end = {l_end} m"),
            ));
        }
        crate::params::positive("first_min", self.first_min)?;
        if self.first_min >= self.segment {
            return Err(ParamError::new(
                "first_min",
                self.first_min,
                "must be < segment",
            ));
        }
        if self.n_final < 2 {
            return Err(ParamError::new(
                "n_final",
                self.n_final as f64,
                "must be >= 2",
            ));
        }
        crate::params::non_negative("p_l", self.gains.0)?;
        crate::params::non_negative("p_V", self.gains.1)?;
        crate::params::non_negative("F_min", self.f_min)?;
        crate::params::positive("t_end", self.t_end)?;
        crate::params::positive("dt_out", self.dt_out)?;
        if !(1e-14..=1e-3).contains(&self.rtol) {
            return Err(ParamError::new(
                "rtol",
                self.rtol,
                "must be in [1e-14, 1e-3]",
            ));
        }
        let env = &self.params.env;
        match self.method {
            ChainMethod::Verlet { .. } if env.has_drag() => {
                return Err(ParamError::new(
                    "drag",
                    1.0,
                    "must be off with the Verlet method (drag depends on the velocities)",
                ))
            }
            ChainMethod::Rosenbrock { .. } if env.has_j2() => {
                return Err(ParamError::new(
                    "J2",
                    env.j2,
                    "must be 0 with the Rosenbrock methods (their exact Jacobian is the central field's)",
                ))
            }
            ChainMethod::Rosenbrock { .. } if env.has_drag() => {
                return Err(ParamError::new(
                    "drag",
                    1.0,
                    "must be off with the Rosenbrock methods (drag depends on the velocities)",
                ))
            }
            _ => {}
        }
        let tether = self.sys.rho() * self.segment * (self.n_final - 2) as f64;
        if tether >= self.sys.m1_0() {
            return Err(ParamError::new(
                "n_final",
                self.n_final as f64,
                "the formed sections would weigh more than body 1",
            ));
        }
        Ok(())
    }
}

/// The time at which the chain starts, s: when the separation, at `sep.v0` from t = 0, has opened the
/// distance `sep.l0` (the nominal program starts at t0 = L0/V0 the same way, so with the program's own
/// speed both start together and l = L at the start).
pub fn start_time(sep: &Separation) -> f64 {
    sep.l0 / sep.v0
}

/// The initial chain at [`start_time`]: two points at the centre of mass's circular orbit, separated by
/// `sep.l0` along the separation direction, with relative velocity `sep.v0` along it, both rotating with
/// the orbit; positions and velocities relative to the reference circular orbit (see [`Reference`]), in
/// the orbital axes of the reference point at that time (turned by Omega t from those at t = 0).
pub fn initial_state(spec: &ChainSpec, sep: &Separation) -> (Chain, Vec<f64>) {
    let reference = spec.reference();
    if let Reference::Kepler(k) = reference {
        return initial_state_elliptic(spec, sep, &k);
    }
    let (m1, m2) = (spec.sys.m1_0(), spec.sys.m2());
    let m = m1 + m2;
    let om = reference.turning_rate();
    // orbital axes at u = 0: x radial, y along-track, z normal; direction from body 2 to body 1
    let e = [
        sep.d_theta.cos() * sep.d_beta.cos(),
        sep.d_theta.sin(),
        sep.d_theta.cos() * sep.d_beta.sin(),
    ];
    let mut y = vec![0.0; 6 * 2 + super::EXTRA + usize::from(spec.params.env.has_drag())];
    for (k, (dist, dv)) in [
        (m2 / m * sep.l0, m2 / m * sep.v0),
        (-m1 / m * sep.l0, -m1 / m * sep.v0),
    ]
    .iter()
    .enumerate()
    {
        // relative to the reference point (rc, 0, 0), velocity (0, om rc, 0): the orbital rotation of the
        // offset, om z x (dist e), plus the separation velocity
        let r = [dist * e[0], dist * e[1], dist * e[2]];
        let v = [-om * r[1] + dv * e[0], om * r[0] + dv * e[1], dv * e[2]];
        y[6 * k..6 * k + 3].copy_from_slice(&r);
        y[6 * k + 3..6 * k + 6].copy_from_slice(&v);
    }
    // turn into the orbital axes at the start time (about the orbit normal, the inertial z axis)
    let (sn, cs) = (om * start_time(sep)).sin_cos();
    for k in 0..2 {
        for off in [0, 3] {
            let i = 6 * k + off;
            let (a, b) = (y[i], y[i + 1]);
            y[i] = cs * a - sn * b;
            y[i + 1] = sn * a + cs * b;
        }
    }
    y[idx_l(2)] = sep.l0;
    y[idx_l(2) + 1] = sep.v0;
    (
        Chain {
            masses: vec![m1, m2],
            fixed_rest: vec![],
        },
        y,
    )
}

/// [`initial_state`] on an elliptic orbit: the offsets along the separation direction in the local
/// orbital axes of the reference point at [`start_time`] (radial, along-track, normal), turning with
/// the reference's instantaneous angular rate |r x v| / r^2, plus the separation velocity; the state
/// carries W_drag too when drag acts.
fn initial_state_elliptic(
    spec: &ChainSpec,
    sep: &Separation,
    k: &KeplerOrbit,
) -> (Chain, Vec<f64>) {
    let (m1, m2) = (spec.sys.m1_0(), spec.sys.m2());
    let m = m1 + m2;
    let (r, v) = k.at(start_time(sep));
    let rn = (r[0] * r[0] + r[1] * r[1]).sqrt();
    let x = [r[0] / rn, r[1] / rn, 0.0];
    let yv = [-x[1], x[0], 0.0];
    let om = (r[0] * v[1] - r[1] * v[0]) / (rn * rn);
    let el = [
        sep.d_theta.cos() * sep.d_beta.cos(),
        sep.d_theta.sin(),
        sep.d_theta.cos() * sep.d_beta.sin(),
    ];
    let e = [
        el[0] * x[0] + el[1] * yv[0],
        el[0] * x[1] + el[1] * yv[1],
        el[2],
    ];
    let extra = super::EXTRA + usize::from(spec.params.env.has_drag());
    let mut y = vec![0.0; 6 * 2 + extra];
    for (kk, (dist, dv)) in [
        (m2 / m * sep.l0, m2 / m * sep.v0),
        (-m1 / m * sep.l0, -m1 / m * sep.v0),
    ]
    .iter()
    .enumerate()
    {
        let q = [dist * e[0], dist * e[1], dist * e[2]];
        let w = [-om * q[1] + dv * e[0], om * q[0] + dv * e[1], dv * e[2]];
        y[6 * kk..6 * kk + 3].copy_from_slice(&q);
        y[6 * kk + 3..6 * kk + 6].copy_from_slice(&w);
    }
    y[idx_l(2)] = sep.l0;
    y[idx_l(2) + 1] = sep.v0;
    (
        Chain {
            masses: vec![m1, m2],
            fixed_rest: vec![],
        },
        y,
    )
}

fn sample(model: &ChainModel, t: f64, y: &[f64], w_insert: f64, mode: MechanismMode) -> Sample {
    let abs = |k: usize| {
        let (r, v) = model.absolute(t, y, k);
        [r[0], r[1], r[2], v[0], v[1], v[2]]
    };
    let n = model.chain.n();
    let il = idx_l(n);
    let mut cm = [0.0; 3];
    let mut cm_v = [0.0; 3];
    let mt: f64 = model.chain.masses.iter().sum();
    for k in 0..n {
        let a = abs(k);
        for j in 0..3 {
            cm[j] += model.chain.masses[k] * a[j] / mt;
            cm_v[j] += model.chain.masses[k] * a[j + 3] / mt;
        }
    }
    let b1 = abs(0);
    let b2 = abs(n - 1);
    Sample {
        t,
        n,
        l: y[il],
        v_l: y[il + 1],
        t0: model.tension(y, 0),
        body1: b1,
        body2: b2,
        cm,
        cm_v,
        energy: model.energy(t, y),
        w_brake: y[il + 2],
        w_rest: y[il + 3],
        w_drag: if model.params.env.has_drag() {
            y[il + 4]
        } else {
            0.0
        },
        w_insert,
        mode,
        points: Vec::new(),
    }
}

fn all_points(model: &ChainModel, t: f64, y: &[f64]) -> Vec<[f64; 3]> {
    (0..model.chain.n())
        .map(|k| model.absolute(t, y, k).0)
        .collect()
}

/// Simulate the deployment: the chain from the separation, braked by `feedback`, with insertions, to
/// `spec.t_end`. `l_end` is the final length (for validation). `progress(t)` is called after each step.
pub fn simulate(
    spec: &ChainSpec,
    feedback: &dyn Brake,
    sep: &Separation,
    l_end: f64,
    progress: impl FnMut(f64),
) -> Result<ChainRun, ChainError> {
    simulate_inner(spec, feedback, None, sep, l_end, progress)
}

/// [`simulate`], with the brake force held by a sampled controller when `ctl` is given
/// ([`super::controller`]): the integration then stops at every instant of the controller, which acts
/// there on the true mechanism state, and restarts with the new held force; the brake's minimum is the
/// controller's passive floor. Without `ctl`, the continuous law `feedback` and the constant minimum
/// `spec.f_min`, exactly as before the controller existed.
pub(super) fn simulate_inner(
    spec: &ChainSpec,
    feedback: &dyn Brake,
    mut ctl: Option<&mut SampledLoop<'_>>,
    sep: &Separation,
    l_end: f64,
    progress: impl FnMut(f64),
) -> Result<ChainRun, ChainError> {
    spec.validate(l_end)?;
    let ChainState { chain, y, t, .. } = start_state(spec, sep)?;
    let floor = ctl
        .as_ref()
        .map_or(Floor::constant(spec.f_min), |c| c.floor());
    if let Some(c) = ctl.as_deref_mut() {
        c.advance(t, y[idx_l(2)], y[idx_l(2) + 1]);
    }
    // start braking, or at the brake's minimum if the law asks for less (the events only see crossings)
    let held0 = ctl.as_ref().map(|c| c.held());
    let law0: &dyn Brake = held0.as_ref().map_or(feedback, |h| h as &dyn Brake);
    let mode = if law0.force(t, y[idx_l(2)], y[idx_l(2) + 1]) < floor.at(y[idx_l(2) + 1]) {
        MechanismMode::Free
    } else {
        MechanismMode::Release
    };
    let mut run = ChainRun {
        samples: Vec::new(),
        insertions: Vec::new(),
        switches: Vec::new(),
        steps: 0,
        step_extremes: (0.0, 0.0),
    };
    let mut state = ChainState {
        chain,
        y,
        t,
        mode,
        w_insert: 0.0,
    };
    let leg = Leg {
        t_end: spec.t_end,
        stop: None,
    };
    fly_leg(spec, feedback, ctl, &mut state, &leg, &mut run, progress)?;
    Ok(run)
}

/// The chain at the separation ([`initial_state`] at [`start_time`]), ready for its first leg: the
/// separation checked (speed and distance > 0, the start before `spec.t_end`); mode `Release` (the
/// caller decides the mode for its brake, [`mode_for`]), no insertion energy yet.
pub fn start_state(spec: &ChainSpec, sep: &Separation) -> Result<ChainState, ChainError> {
    crate::params::positive("separation.v0", sep.v0)?;
    crate::params::positive("separation.l0", sep.l0)?;
    let (chain, y) = initial_state(spec, sep);
    let t = start_time(sep);
    if t.partial_cmp(&spec.t_end) != Some(std::cmp::Ordering::Less) {
        return Err(ParamError::new(
            "t_end",
            spec.t_end,
            format!("must be after the start L0 / V0 = {t} s").as_str(),
        )
        .into());
    }
    Ok(ChainState {
        chain,
        y,
        t,
        mode: MechanismMode::Release,
        w_insert: 0.0,
    })
}

/// The state of a chain simulation between two legs ([`fly_leg`]): the chain, its state vector (as
/// [`initial_state`] lays it out), the time, the mechanism's mode and the energy added at insertions so
/// far (J).
#[derive(Debug, Clone, PartialEq)]
pub struct ChainState {
    /// The chain's points and fixed rest lengths.
    pub chain: Chain,
    /// The state vector.
    pub y: Vec<f64>,
    /// Time, s.
    pub t: f64,
    /// Mode of the mechanism.
    pub mode: MechanismMode,
    /// Sum of the energy changes at insertions so far, J.
    pub w_insert: f64,
}

impl ChainState {
    /// Absolute position and velocity of point k (m, m/s, model frame), the state being relative to
    /// `reference` (layout of [`super`]).
    pub fn absolute(&self, reference: &Reference, k: usize) -> ([f64; 3], [f64; 3]) {
        let (rr, vr) = reference.at(self.t);
        let y = &self.y[6 * k..6 * k + 6];
        (
            [rr[0] + y[0], rr[1] + y[1], rr[2] + y[2]],
            [vr[0] + y[3], vr[1] + y[4], vr[2] + y[5]],
        )
    }
}

/// A root function that ends a leg where it changes sign: of the model in force, the time (s) and the
/// state vector.
pub type LegStop<'a> = &'a dyn Fn(&ChainModel<'_>, f64, &[f64]) -> f64;

/// How far one leg of a simulation goes: to `t_end` (s), or to the first sign change of `stop`.
pub struct Leg<'a> {
    /// Latest end, s.
    pub t_end: f64,
    /// The leg's end event, if any.
    pub stop: Option<LegStop<'a>>,
}

/// The mode of the mechanism for the brake force `f` (N) at rate `v` (m/s) and tension `tension` of the
/// first link (N), coming from mode `mode`: a held mechanism stays held unless the tension exceeds the
/// brake's force (module documentation); otherwise it brakes with `f`, or at the floor if `f` is below
/// it.
pub fn mode_for(mode: MechanismMode, f: f64, floor: &Floor, v: f64, tension: f64) -> MechanismMode {
    match mode {
        MechanismMode::Locked => {
            if f.max(floor.at(0.0)) < tension {
                if f < floor.at(0.0) {
                    MechanismMode::Free
                } else {
                    MechanismMode::Release
                }
            } else {
                MechanismMode::Locked
            }
        }
        _ if f < floor.at(v) => MechanismMode::Free,
        _ => MechanismMode::Release,
    }
}

/// Fly one leg: from `state`, braked by `feedback` (or by the sampled controller `ctl`), to `leg.t_end`
/// or to the leg's end event, appending to `run` (samples, insertions, switches, steps; the largest
/// errors against the brake's nominal program into `run.step_extremes`). On return `state` is the state
/// at the leg's end, and the result tells whether the end event (`true`) or the end time ended it.
/// The first leg of a run pushes the first sample; every leg ends with a sample at its end.
pub fn fly_leg(
    spec: &ChainSpec,
    feedback: &dyn Brake,
    mut ctl: Option<&mut SampledLoop<'_>>,
    state: &mut ChainState,
    leg: &Leg<'_>,
    run: &mut ChainRun,
    mut progress: impl FnMut(f64),
) -> Result<bool, ChainError> {
    let t_end = leg.t_end;
    let floor = ctl
        .as_ref()
        .map_or(Floor::constant(spec.f_min), |c| c.floor());
    let ChainState {
        chain,
        y,
        t,
        mode,
        w_insert,
    } = state;
    let (mut chain, mut y, mut t, mut mode, mut w_insert) =
        (chain.clone(), std::mem::take(y), *t, *mode, *w_insert);
    let mut extremes = run.step_extremes;
    let mut track = |tt: f64, l: f64, v: f64, ex: &mut (f64, f64)| {
        if let Some((ln, vn)) = feedback.nominal(tt) {
            ex.0 = ex.0.max((l - ln).abs());
            ex.1 = ex.1.max((v - vn).abs());
        }
    };
    let free_constant = ConstantBrake(spec.f_min);
    let free_floor = FloorBrake(floor);
    let free: &dyn Brake = if ctl.is_some() {
        &free_floor
    } else {
        &free_constant
    };
    let mut breakpoints = feedback.breakpoints();
    breakpoints.sort_by(f64::total_cmp);
    // samples at the multiples of dt_out and at the program's breakpoints (its switches and its end)
    let extra_out: Vec<f64> = breakpoints
        .iter()
        .copied()
        .filter(|b| *b > t && *b < t_end)
        .collect();
    let e_scale = 1e9;
    // the Rosenbrock method's step size, kept from one integration to the next
    let mut h_rosenbrock = 0.0;
    let mut stopped = false;
    while t < t_end {
        let n = chain.n();
        let il = idx_l(n);
        // the law in force over this interval: the continuous one, or the controller's held force until
        // its next instant (the end of this interval)
        let held = ctl.as_ref().map(|c| c.held());
        let law: &dyn Brake = held.as_ref().map_or(feedback, |h| h as &dyn Brake);
        let t_stop = ctl.as_ref().map_or(t_end, |c| c.next_instant().min(t_end));
        // a held force constant over the interval against a constant floor cannot cross it: no root
        // function that would be zero throughout
        let fixed_gap = floor.k == 0.0
            && held
                .as_ref()
                .is_some_and(|h| h.actuator.a0 == h.actuator.target);
        let brake: &dyn Brake = match mode {
            MechanismMode::Release => law,
            _ => free,
        };
        let mech = match mode {
            MechanismMode::Locked => Mechanism::Locked,
            _ => Mechanism::Release(brake),
        };
        let reference = spec.reference();
        let model = ChainModel {
            params: &spec.params,
            chain: &chain,
            mechanism: mech,
            reference,
        };
        let can_insert = n < spec.n_final;
        let fixed_sum: f64 = chain.fixed_rest.iter().sum();
        let threshold = spec.segment + spec.first_min;
        // roots: 0 insertion; 1 and 2 the mode's exits; 3 the leg's end event, if any
        let n_roots = if leg.stop.is_some() { 4 } else { 3 };
        let roots = |tt: f64, yy: &[f64], g: &mut [f64]| {
            if let Some(stop) = leg.stop {
                g[3] = stop(&model, tt, yy);
            }
            g[0] = if can_insert {
                yy[il] - fixed_sum - threshold
            } else {
                -1.0
            };
            let f = law.force(tt, yy[il], yy[il + 1]);
            match mode {
                MechanismMode::Release => {
                    g[1] = if fixed_gap {
                        1.0
                    } else {
                        f - floor.at(yy[il + 1])
                    };
                    g[2] = yy[il + 1];
                }
                MechanismMode::Free => {
                    g[1] = if fixed_gap {
                        1.0
                    } else {
                        floor.at(yy[il + 1]) - f
                    };
                    g[2] = if floor.at(0.0) > 0.0 { yy[il + 1] } else { 1.0 };
                }
                MechanismMode::Locked => {
                    g[1] = f.max(floor.at(0.0)) - model.tension(yy, 0);
                    g[2] = 1.0;
                }
            }
        };
        let mut tol = tolerances(spec.rtol, spec.pos_scale, spec.vel_scale, n, e_scale);
        if spec.params.env.has_drag() {
            // W_drag, at the scale of the other work integrals
            tol.atol.push(spec.rtol * e_scale);
        }
        let settings = Settings {
            tol,
            h0: 1e-4,
            max_steps: 20_000_000,
            linear: LinearAlgebra::Sparse,
        };
        if run.samples.is_empty() {
            let mut first = sample(&model, t, &y, w_insert, mode);
            if spec.points_every > 0 {
                first.points = all_points(&model, t, &y);
            }
            track(t, first.l, first.v_l, &mut extremes);
            run.samples.push(first);
        }
        // the next multiple of dt_out after the last sample, and the next breakpoint after it
        let last_t = run.samples.last().map_or(t, |s: &Sample| s.t);
        let mut k_out = (last_t / spec.dt_out).floor() as u64 + 1;
        let mut next_extra = extra_out.iter().position(|b| *b > last_t);
        let mut samples = Vec::new();
        let ex = &mut extremes;
        let tr = &mut track;
        let mut observer = |v: &crate::solver::StepView<'_>| {
            loop {
                let t_grid = k_out as f64 * spec.dt_out;
                let t_extra = next_extra.map_or(f64::INFINITY, |i| extra_out[i]);
                let tq = t_grid.min(t_extra);
                if tq > v.t {
                    break;
                }
                if let Ok(yq) = v.interpolate(tq) {
                    let mut smp = sample(&model, tq, &yq, w_insert, mode);
                    if tq == t_grid
                        && spec.points_every > 0
                        && k_out.is_multiple_of(spec.points_every as u64)
                    {
                        smp.points = all_points(&model, tq, &yq);
                    }
                    tr(tq, smp.l, smp.v_l, ex);
                    samples.push(smp);
                }
                if tq == t_grid {
                    k_out += 1;
                }
                if tq == t_extra {
                    next_extra =
                        next_extra.and_then(|i| (i + 1 < extra_out.len()).then_some(i + 1));
                }
            }
            tr(v.t, v.y[il], v.y[il + 1], ex);
            progress(v.t);
            Control::Continue
        };
        let out = match spec.method {
            // in axes turning with the orbit (the Jacobian's stiff block then stays put), with the
            // Jacobian's known pattern (block tridiagonal: no probing at each rebuild)
            ChainMethod::Implicit(method, linear) => integrate_implicit_turning(
                &model,
                Events {
                    roots,
                    count: n_roots,
                },
                &y,
                (t, t_stop),
                &Settings { linear, ..settings },
                method,
                &mut observer,
            ),
            ChainMethod::Explicit => integrate(
                |tt, yy, dy| model.rhs(tt, yy, dy),
                Events {
                    roots,
                    count: n_roots,
                },
                &y,
                (t, t_stop),
                &settings,
                &mut observer,
            ),
            ChainMethod::Verlet { fraction } => integrate_verlet(
                &model,
                Events {
                    roots,
                    count: n_roots,
                },
                &y,
                (t, t_stop),
                &VerletSettings {
                    fraction,
                    h_max: VERLET_H_MAX,
                    max_steps: settings.max_steps,
                    breakpoints: breakpoints.clone(),
                },
                &mut observer,
            ),
            ChainMethod::Rosenbrock { method, .. } => integrate_rosenbrock(
                &model,
                Events {
                    roots,
                    count: n_roots,
                },
                &y,
                (t, t_stop),
                &RosenbrockSettings {
                    method,
                    tol: tolerances(
                        spec.method.rtol(spec.rtol),
                        spec.pos_scale,
                        spec.vel_scale,
                        n,
                        e_scale,
                    ),
                    axes: Axes::Turning,
                    h0: settings.h0,
                    h_max: ROSENBROCK_H_MAX,
                    max_steps: settings.max_steps,
                    breakpoints: breakpoints.clone(),
                },
                &mut h_rosenbrock,
                &mut observer,
            ),
        }
        .map_err(|source| ChainError::Solver { n, source })?;
        run.samples.extend(samples);
        run.steps += out.steps;
        t = out.t;
        y = out.y;
        match out.reason {
            StopReason::Root { index: 3 } => {
                // the leg's end event: a sample there, and the leg ends
                if run.samples.last().is_none_or(|s| s.t < t) {
                    let mut last = sample(&model, t, &y, w_insert, mode);
                    if spec.points_every > 0 {
                        last.points = all_points(&model, t, &y);
                    }
                    run.samples.push(last);
                }
                stopped = true;
                break;
            }
            StopReason::Root { index: 0 } => {
                let e_before = model.energy(t, &y);
                let (c2, y2, rec) = insert(
                    &chain,
                    &y,
                    t,
                    spec.segment,
                    spec.sys.rho(),
                    spec.params.stiffness,
                    spec.rule,
                );
                chain = c2;
                y = y2;
                let m2 = ChainModel {
                    params: &spec.params,
                    chain: &chain,
                    mechanism: mech,
                    reference,
                };
                w_insert += m2.energy(t, &y) - e_before;
                run.insertions.push(rec);
                run.samples.push(sample(&m2, t, &y, w_insert, mode));
            }
            StopReason::Root { index } => {
                let new = match (mode, index) {
                    (MechanismMode::Release, 1) => MechanismMode::Free,
                    (MechanismMode::Release | MechanismMode::Free, 2) => MechanismMode::Locked,
                    (MechanismMode::Locked, _) if law.force(t, y[il], 0.0) < floor.at(0.0) => {
                        MechanismMode::Free
                    }
                    _ => MechanismMode::Release,
                };
                if new == MechanismMode::Locked {
                    y[il + 1] = 0.0;
                }
                run.switches.push((t, mode, new));
                mode = new;
            }
            _ if t < t_end && ctl.is_some() => {}
            _ => {
                // the end: a sample at the final time, unless the grid already has one there
                let model = ChainModel {
                    params: &spec.params,
                    chain: &chain,
                    mechanism: mech,
                    reference,
                };
                if run.samples.last().is_none_or(|s| s.t < t) {
                    let mut last = sample(&model, t, &y, w_insert, mode);
                    if spec.points_every > 0 {
                        last.points = all_points(&model, t, &y);
                    }
                    run.samples.push(last);
                }
                break;
            }
        }
        // an instant of the controller (the end of the interval, or a root found there): it acts on the
        // true state, then the mode is decided again for the new held force (a jump of the force is no
        // crossing the events could see)
        if let Some(c) = ctl.as_deref_mut() {
            if t < t_end && t + INSTANT_EPS >= c.next_instant() {
                let il = idx_l(chain.n());
                c.advance(t, y[il], y[il + 1]);
                let (l, v) = (y[il], y[il + 1]);
                let f = c.held().force(t, l, v);
                let model = ChainModel {
                    params: &spec.params,
                    chain: &chain,
                    mechanism: Mechanism::Locked,
                    reference: spec.reference(),
                };
                let new = mode_for(mode, f, &floor, v, model.tension(&y, 0));
                if new != mode {
                    run.switches.push((t, mode, new));
                    mode = new;
                }
            }
        }
    }
    run.step_extremes = extremes;
    *state = ChainState {
        chain,
        y,
        t,
        mode,
        w_insert,
    };
    Ok(stopped)
}
