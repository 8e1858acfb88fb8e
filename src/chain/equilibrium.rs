//! The exact relative equilibrium of the discrete chain (28), (30) along the local vertical: every point
//! on one line through the Earth's centre, the whole chain rotating rigidly about the centre at one rate
//! Omega, the links taut.
//!
//! A fully deployed chain started from this state stays in it (up to the integrator's errors): no axial
//! waves are excited, so the cost of integrating it measures what the model costs at rest, not the
//! resolution of waves a non-equilibrium start would launch (issue 5, the cost against the number of
//! points).
//!
//! # Derivation
//! Put the points at geocentric radii r_k on the X axis at t = 0, moving at Omega r_k along Y, and let
//! s = sign(r_1 - r_0) be the direction from point 0 to point n-1 along the line (s = -1: body 1 on top).
//! In rigid rotation each point's acceleration is the centripetal -Omega^2 r_k along the line, so eq. (28)
//! with exact central gravity and the link forces (30) along the line reads, per point,
//!
//! m_k Omega^2 r_k = m_k mu / r_k^2 - s (T_k - T_{k-1}),   T_{-1} = T_{n-1} = 0,
//!
//! with T_k >= 0 the tension of link k (between points k and k+1). Summing over all points cancels the
//! tensions and gives the rate,
//!
//! Omega^2 = sum_k m_k mu / r_k^2 / sum_k m_k r_k,
//!
//! and then, with a_k = mu / r_k^2 - Omega^2 r_k the net inward acceleration the links must supply,
//! T_k = s sum_{j <= k} m_j a_j (cumulative sums from body 1). The rest length of each link follows from
//! Hooke's law (30) as the model evaluates it (`ChainModel`'s tension c (d / l - 1)):
//! l_k = d_k / (1 + T_k / c) with d_k = |r_{k+1} - r_k|.
//!
//! # The chain is always taut
//! a(r) = mu / r^2 - Omega^2 r decreases strictly with r and sum m_k a_k = 0, so a_k changes sign once
//! along the chain and every partial sum s sum_{j <= k} m_j a_j (k < n-1) is strictly positive: for
//! strictly monotonic radii and positive masses the tensions are positive in exact arithmetic. What can
//! fail is their resolution: when the points are so close that the tidal differences a_k drown in the
//! round-off of the gravity terms mu / r_k^2 (for two bodies of 10 kg at 7000 km, spacings of order
//! 1e-8 m, a few units in the last place of the radius), a computed tension can come out at or below that
//! round-off, and [`radial_equilibrium`] then returns an error naming the link rather than a compressed
//! chain.
//!
//! # Reference orbit of the relative state
//! `ChainModel::rhs` with `Reference::Circular` returns g(r) - g(r_ref) for the relative acceleration: it
//! assumes the reference point is in free fall, i.e. that its circle is a Kepler orbit,
//! omega^2 = mu / radius^3. A reference at the centre of mass radius with omega = Omega is *not* one
//! (Omega differs from the Kepler rate there), and the model would then integrate a different motion. The
//! chain itself does not orbit at the Kepler rate of its centre of mass either, so
//! [`RadialEquilibrium::reference`] takes the one Kepler circle that rotates *with* the chain: rate Omega,
//! radius r_* = (mu / Omega^2)^(1/3) (the radius where a(r) = 0, between the end bodies; 26 m below the
//! centre of mass for the 30 km chain of the benches). Relative to it the state is the chain's fixed
//! shape rotated by Omega t: constant magnitudes, no secular drift.

use super::forces::Reference;
use super::{idx_l, Chain};
use crate::params::{positive, ParamError};

/// Which end of the chain is farther from the Earth (for [`evenly_spaced_radii`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Orientation {
    /// Body 1 (point 0, the releasing spacecraft) at the largest radius: radii decreasing.
    Body1Up,
    /// Body 1 at the smallest radius: radii increasing.
    Body1Down,
}

/// Geocentric radii (m) of `masses.len()` points evenly spaced along the local vertical, the chain
/// (deformed) `length` (m) long, with its centre of mass (of `masses`, kg) at `cm_radius` (m), body 1 at
/// the end given by `orientation`. The input of [`radial_equilibrium`] for a uniform deployed tether.
///
/// Errors: fewer than 2 masses, a non-positive or non-finite mass, length or radius, or a chain that would
/// reach the Earth's centre (`length` too large for `cm_radius`).
pub fn evenly_spaced_radii(
    masses: &[f64],
    cm_radius: f64,
    length: f64,
    orientation: Orientation,
) -> Result<Vec<f64>, ParamError> {
    let n = check_masses(masses)?;
    positive("cm_radius", cm_radius)?;
    positive("length", length)?;
    let seg = length / (n - 1) as f64;
    let total: f64 = masses.iter().sum();
    // distances below body 1 along the chain, h_k = k seg; the centre of mass is at h_cm below body 1
    let h_cm = masses
        .iter()
        .enumerate()
        .map(|(k, m)| m * k as f64 * seg)
        .sum::<f64>()
        / total;
    let sign = match orientation {
        Orientation::Body1Up => -1.0,
        Orientation::Body1Down => 1.0,
    };
    let radii: Vec<f64> = (0..n)
        .map(|k| cm_radius + sign * (k as f64 * seg - h_cm))
        .collect();
    if let Some(bad) = radii.iter().find(|r| !(r.is_finite() && **r > 0.0)) {
        return Err(ParamError::new(
            "length",
            length,
            format!(
                "the chain must stay above the Earth's centre (a point would be at radius {bad} m)"
            ),
        ));
    }
    Ok(radii)
}

/// The relative equilibrium of a chain along the local vertical (see the [module](self) documentation):
/// the chain structure, its rotation rate and tensions, and the states it starts from. SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct RadialEquilibrium {
    /// Gravitational parameter mu = K, m^3/s^2.
    pub mu: f64,
    /// Stiffness c of the links (eq. 30), N.
    pub stiffness: f64,
    /// Masses (kg) of the points and the fixed rest lengths (m) of links 1..n-2 that hold the equilibrium.
    pub chain: Chain,
    /// Rest length of link 0 (between body 1 and point 1), m.
    pub first_rest: f64,
    /// Released length l = sum of all rest lengths (m): the mechanism's `l` in the state.
    pub released_length: f64,
    /// Rate Omega of the rigid rotation about the Earth's centre, rad/s (positive: counter-clockwise about
    /// +Z, the direction of the reference orbits of `Reference::Circular`).
    pub omega: f64,
    /// Tension T_k of each link k = 0..n-2 at the equilibrium, N (all > 0).
    pub tensions: Vec<f64>,
    /// Geocentric radii r_k of the points, m (as given: strictly monotonic).
    pub radii: Vec<f64>,
}

/// Build the relative equilibrium of the discrete chain (28), (30) whose points, of `masses` (kg; point 0
/// = body 1, point n-1 = body 2), sit at the geocentric `radii` (m) on one line through the Earth's centre,
/// in central gravity `mu` (m^3/s^2) with link stiffness `stiffness` (c, N). The radii must be strictly
/// monotonic, either way (decreasing: body 1 on top).
///
/// Returns the rotation rate Omega^2 = sum m_k mu / r_k^2 / sum m_k r_k, the tensions
/// T_k = s sum_{j <= k} m_j (mu / r_j^2 - Omega^2 r_j) and the rest lengths d_k / (1 + T_k / c) (module
/// documentation).
///
/// Errors ([`ParamError`] naming the field): `mu` or `stiffness` not finite and > 0, fewer than 2 points,
/// `radii` of another length than `masses`, a mass or radius not finite and > 0, radii not strictly
/// monotonic (`radii[k]`), and a link whose tension is not resolved above the round-off of the gravity
/// terms (`tension of link k`: the points are too close for the tidal tension to be computed; the chain
/// would not be reliably taut).
pub fn radial_equilibrium(
    mu: f64,
    stiffness: f64,
    masses: &[f64],
    radii: &[f64],
) -> Result<RadialEquilibrium, ParamError> {
    positive("mu", mu)?;
    positive("stiffness", stiffness)?;
    let n = check_masses(masses)?;
    if radii.len() != n {
        return Err(ParamError::new(
            "radii",
            radii.len() as f64,
            format!("needs one radius per point ({n})"),
        ));
    }
    for (k, r) in radii.iter().enumerate() {
        positive(&format!("radii[{k}]"), *r)?;
    }
    let s = if radii[1] > radii[0] { 1.0 } else { -1.0 };
    for k in 0..n - 1 {
        if s * (radii[k + 1] - radii[k]) <= 0.0 {
            return Err(ParamError::new(
                format!("radii[{}]", k + 1),
                radii[k + 1],
                format!(
                    "the radii must be strictly {} (as from radii[0] to radii[1]); radii[{k}] = {}",
                    if s > 0.0 { "increasing" } else { "decreasing" },
                    radii[k]
                ),
            ));
        }
    }
    // Omega^2 from the sum of the n balances (the tensions cancel)
    let weight: f64 = masses
        .iter()
        .zip(radii)
        .map(|(m, r)| m * mu / (r * r))
        .sum();
    let moment: f64 = masses.iter().zip(radii).map(|(m, r)| m * r).sum();
    let omega2 = weight / moment;
    // tensions by cumulative sums from body 1: T_k = s sum_{j <= k} m_j a_j
    let mut tensions = Vec::with_capacity(n - 1);
    let mut sum = 0.0;
    for k in 0..n - 1 {
        let r = radii[k];
        sum += masses[k] * (mu / (r * r) - omega2 * r);
        tensions.push(s * sum);
    }
    // Each term m_j mu / r_j^2 is rounded to eps of itself and the sums add at most n such errors: a
    // tension within that bound of zero is not resolved (see the module documentation).
    let floor = 4.0 * n as f64 * f64::EPSILON * weight;
    for (k, t) in tensions.iter().enumerate() {
        if t.is_nan() || *t <= floor {
            return Err(ParamError::new(
                format!("tension of link {k}"),
                *t,
                format!(
                    "must be > {floor:.3e} N (taut, above the round-off of the gravity terms): the points \
                     are too close together for the tidal tension to be resolved"
                ),
            ));
        }
    }
    let rest: Vec<f64> = (0..n - 1)
        .map(|k| (radii[k + 1] - radii[k]).abs() / (1.0 + tensions[k] / stiffness))
        .collect();
    let first_rest = rest[0];
    let fixed_rest = rest[1..].to_vec();
    let released_length = first_rest + fixed_rest.iter().sum::<f64>();
    let chain = Chain::new(masses.to_vec(), fixed_rest)?;
    Ok(RadialEquilibrium {
        mu,
        stiffness,
        chain,
        first_rest,
        released_length,
        omega: omega2.sqrt(),
        tensions,
        radii: radii.to_vec(),
    })
}

fn check_masses(masses: &[f64]) -> Result<usize, ParamError> {
    if masses.len() < 2 {
        return Err(ParamError::new(
            "masses",
            masses.len() as f64,
            "the chain needs at least 2 points",
        ));
    }
    for (k, m) in masses.iter().enumerate() {
        positive(&format!("masses[{k}]"), *m)?;
    }
    Ok(masses.len())
}

impl RadialEquilibrium {
    /// Number of points n.
    pub fn n(&self) -> usize {
        self.chain.n()
    }

    /// Radius r_* = (mu / Omega^2)^(1/3) of the Kepler circle at the chain's rate Omega, m.
    pub fn reference_radius(&self) -> f64 {
        (self.mu / (self.omega * self.omega)).cbrt()
    }

    /// The reference orbit for the relative state: the Kepler circle that rotates with the chain,
    /// `Reference::Circular { radius: r_*, omega: Omega }` (module documentation: `ChainModel::rhs` needs a
    /// free-fall reference; this one also keeps the relative state at constant magnitude).
    pub fn reference(&self) -> Reference {
        Reference::Circular {
            radius: self.reference_radius(),
            omega: self.omega,
        }
    }

    /// Geocentric radius of the centre of mass, sum m_k r_k / sum m_k (m); constant in the equilibrium.
    pub fn centre_of_mass_radius(&self) -> f64 {
        let m = &self.chain.masses;
        m.iter().zip(&self.radii).map(|(m, r)| m * r).sum::<f64>() / m.iter().sum::<f64>()
    }

    /// Length d_k = |r_{k+1} - r_k| (m) of each link k = 0..n-2 in the equilibrium.
    pub fn link_lengths(&self) -> Vec<f64> {
        self.radii.windows(2).map(|w| (w[1] - w[0]).abs()).collect()
    }

    /// The state at t = 0 (layout of [`super`]) relative to `reference`: the points on the X axis at r_k,
    /// moving at Omega r_k along Y, minus the reference point's position and velocity at t = 0; then
    /// (l, V_l, W_brake, W_rest) = (released length, 0, 0, 0). With [`Self::reference`] this is the
    /// equilibrium the model holds; with another reference it is the same physical state, which the model
    /// follows only if that reference is a Kepler circle (module documentation).
    pub fn state(&self, reference: Reference) -> Vec<f64> {
        self.state_at(0.0, reference)
    }

    /// The exact equilibrium motion at time t (s): the state of [`Self::state`] with the chain rotated by
    /// Omega t, relative to `reference` at t. When the reference rotates at Omega itself, the relative
    /// positions are formed as the rotated differences r_k - radius (no cancellation against the orbit
    /// radius); otherwise as the difference of the two absolute positions.
    pub fn state_at(&self, t: f64, reference: Reference) -> Vec<f64> {
        let n = self.n();
        let om = self.omega;
        let (s, c) = (om * t).sin_cos();
        let mut y = vec![0.0; self.chain.state_len()];
        let co_rotating = match reference {
            Reference::Circular { radius, omega } if omega == om => Some(radius),
            _ => None,
        };
        let (rr, vr) = reference.at(t);
        for (k, &r) in self.radii.iter().enumerate() {
            let (pos, vel) = match co_rotating {
                Some(radius) => {
                    let q = r - radius;
                    ([q * c, q * s, 0.0], [-om * q * s, om * q * c, 0.0])
                }
                None => (
                    [r * c - rr[0], r * s - rr[1], -rr[2]],
                    [-om * r * s - vr[0], om * r * c - vr[1], -vr[2]],
                ),
            };
            y[6 * k..6 * k + 3].copy_from_slice(&pos);
            y[6 * k + 3..6 * k + 6].copy_from_slice(&vel);
        }
        y[idx_l(n)] = self.released_length;
        y
    }

    /// A librating start (t = 0, layout of [`super`], relative to `reference`): the equilibrium chain
    /// turned rigidly by `angle` (rad, in the orbit plane, positive counter-clockwise about +Z) about its
    /// centre of mass, every point moving with the centre of mass plus the rotation at Omega, so that the
    /// chain starts at rest in the frame turning with it, `angle` away from the local vertical. The links
    /// keep their equilibrium lengths; the tidal load along the chain drops by about sin^2(angle), so the
    /// start launches a libration (period 2 pi / (sqrt(3) Omega) for small angles) and small axial waves.
    /// A dynamic case for the cost of a simulated second (`benches/chain.rs`); `angle` = 0 gives
    /// [`Self::state`] up to the round-off of the absolute positions (~1e-9 m).
    pub fn librating_state(&self, angle: f64, reference: Reference) -> Vec<f64> {
        let n = self.n();
        let om = self.omega;
        let r_cm = self.centre_of_mass_radius();
        let (s, c) = angle.sin_cos();
        let (rr, vr) = reference.at(0.0);
        let mut y = vec![0.0; self.chain.state_len()];
        for (k, &r) in self.radii.iter().enumerate() {
            let d = r - r_cm;
            let pos = [r_cm + d * c - rr[0], d * s - rr[1], -rr[2]];
            let vel = [-om * d * s - vr[0], om * (r_cm + d * c) - vr[1], -vr[2]];
            y[6 * k..6 * k + 3].copy_from_slice(&pos);
            y[6 * k + 3..6 * k + 6].copy_from_slice(&vel);
        }
        y[idx_l(n)] = self.released_length;
        y
    }
}
