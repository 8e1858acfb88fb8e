//! The distributed model (28)-(30): the tether as a chain of material points joined by one-sided Hooke
//! links, in the geocentric inertial frame, coupled to the braking mechanism (29).
//!
//! - [`forces`]: state layout, forces, the mechanism (29), the analytic Jacobian-vector product, the
//!   invariants;
//! - [`insertion`]: the introduction of a new point;
//! - [`simulate`]: integration between insertions and mechanism switches, the feedback law (23) as the
//!   brake, the log of samples, insertions and switches;
//! - [`verlet`], [`rotating`]: the Verlet integrator and the turning axes of the implicit methods;
//! - [`equilibrium`]: the exact radial relative equilibrium;
//! - [`environment`]: J2, atmospheric drag on the segments and the bodies, the air density (Vallado's
//!   table or NRLMSISE-00);
//! - [`earth`]: the model frame in the Earth (ECI, ECEF, sidereal time), the epoch, WGS-84 geodetic
//!   coordinates;
//! - [`release`]: the released capsule's free flight to the re-entry interface;
//! - [`controller`]: the sampled controller of `control::sampled` as the brake (zero-order hold, delay,
//!   measured values, actuator limits), integrated without stepping across its instants;
//! - [`release`], [`tether_flight`]: after a cut, the free flight of a released body alone, or of the
//!   end body with the tether beyond the cut, to the re-entry interface;
//! - [`case`]: a whole chain case (program + chain + separation) as typed values, and its run;
//! - [`measures`]: the paper's error measures of a run against its program.
//!
//! # State layout
//! For n points (point 0 is body 1, which releases the tether; point n-1 is body 2), the flat vector is
//! `[r_0, v_0, r_1, v_1, ..., r_{n-1}, v_{n-1}, l, V_l, W_brake, W_rest]`: positions (m) and velocities (m/s)
//! in the geocentric inertial frame, the released length l (m) and release rate V_l (m/s) of the mechanism,
//! and two work integrals (J) kept for the energy balance (see [`forces`]). Length 6 n + 4, and one more,
//! the drag work W_drag (J), when a drag force acts ([`environment`]).
//!
//! # Rest lengths
//! Links 1..n-2 have fixed rest lengths. The first link (from body 1) has the rest length
//! l - (sum of the others): it grows as tether is released (paper, text after eq. 30).

pub mod blocktri;
pub mod case;
pub mod controller;
pub mod earth;
pub mod environment;
pub mod equilibrium;
pub mod forces;
pub mod insertion;
pub mod measures;
pub mod mission;
pub mod release;
pub mod rosenbrock;
pub mod rotating;
pub mod simulate;
pub mod tether_flight;
pub mod verlet;

use crate::params::ParamError;

/// Number of mechanism and bookkeeping components after the points.
pub const EXTRA: usize = 4;

/// Index of the released length l in a state of `n` points.
pub fn idx_l(n: usize) -> usize {
    6 * n
}

/// Physical parameters of the chain model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainParams {
    /// Gravitational parameter K, m^3/s^2.
    pub mu: f64,
    /// Stiffness c = EA of the tether, N (eq. 30).
    pub stiffness: f64,
    /// Optional internal damping of the links, N s (tension += damping * (rate of stretch) / rest length);
    /// 0 by default: the paper has none.
    pub damping: f64,
    /// Inertia m_i of the braking mechanism, kg (eq. 29).
    pub m_i: f64,
    /// J2, drag and the air density ([`environment`]); [`environment::Environment::OFF`] by default:
    /// the paper's central field without atmosphere.
    pub env: environment::Environment,
}

impl ChainParams {
    /// Validate: mu > 0, stiffness > 0, damping >= 0, m_i > 0, all finite.
    pub fn new(mu: f64, stiffness: f64, damping: f64, m_i: f64) -> Result<Self, ParamError> {
        Ok(Self {
            mu: crate::params::positive("mu", mu)?,
            stiffness: crate::params::positive("c", stiffness)?,
            damping: crate::params::non_negative("damping", damping)?,
            m_i: crate::params::positive("m_i", m_i)?,
            env: environment::Environment::OFF,
        })
    }

    /// The same parameters in the environment `env`.
    pub fn with_environment(self, env: environment::Environment) -> Self {
        Self { env, ..self }
    }
}

/// The discrete structure of the chain at one dimension: masses of the points and rest lengths of the
/// links 1..n-2 (the first link's rest length follows from the released length).
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// Masses of the points, kg (point 0 = body 1, point n-1 = body 2).
    pub masses: Vec<f64>,
    /// Rest lengths of links 1..n-2, m (`fixed_rest[k-1]` is link k, between points k and k+1).
    pub fixed_rest: Vec<f64>,
}

impl Chain {
    /// Validate and build: at least two points, positive finite masses, positive finite rest lengths.
    pub fn new(masses: Vec<f64>, fixed_rest: Vec<f64>) -> Result<Self, ParamError> {
        if masses.len() < 2 {
            return Err(ParamError::new(
                "masses",
                masses.len() as f64,
                "the chain needs at least 2 points",
            ));
        }
        if fixed_rest.len() + 2 != masses.len() {
            return Err(ParamError::new(
                "fixed_rest",
                fixed_rest.len() as f64,
                format!(
                    "needs n - 2 = {} rest lengths for n = {} points",
                    masses.len() - 2,
                    masses.len()
                ),
            ));
        }
        for (k, m) in masses.iter().enumerate() {
            crate::params::positive(&format!("masses[{k}]"), *m)?;
        }
        for (k, l) in fixed_rest.iter().enumerate() {
            crate::params::positive(&format!("rest length of link {}", k + 1), *l)?;
        }
        Ok(Self { masses, fixed_rest })
    }

    /// Number of points.
    pub fn n(&self) -> usize {
        self.masses.len()
    }

    /// Length of the state vector, 6 n + [`EXTRA`].
    pub fn state_len(&self) -> usize {
        6 * self.n() + EXTRA
    }

    /// Rest length of link 0 for a released length `l` (m): l - sum of the fixed rest lengths.
    pub fn first_rest(&self, l: f64) -> f64 {
        l - self.fixed_rest.iter().sum::<f64>()
    }

    /// Rest length of link k for a released length `l`.
    pub fn rest(&self, k: usize, l: f64) -> f64 {
        if k == 0 {
            self.first_rest(l)
        } else {
            self.fixed_rest[k - 1]
        }
    }
}

/// Error tolerances for a chain state of `n` points: relative `rtol`, absolute `rtol` times `pos_scale`
/// (m) for positions and l, `vel_scale` (m/s) for velocities and V_l, and `energy_scale` (J) for the work
/// integrals. Pick the scales of the quantities to be resolved (with relative coordinates, the segment's
/// stretch; with absolute ones, the orbit radius), so that components near zero do not force tiny steps.
pub fn tolerances(
    rtol: f64,
    pos_scale: f64,
    vel_scale: f64,
    n: usize,
    energy_scale: f64,
) -> crate::solver::Tolerances {
    let mut atol = Vec::with_capacity(6 * n + EXTRA);
    for _ in 0..n {
        atol.extend_from_slice(&[rtol * pos_scale; 3]);
        atol.extend_from_slice(&[rtol * vel_scale; 3]);
    }
    atol.extend_from_slice(&[
        rtol * pos_scale,
        rtol * vel_scale,
        rtol * energy_scale,
        rtol * energy_scale,
    ]);
    crate::solver::Tolerances { rtol, atol }
}
