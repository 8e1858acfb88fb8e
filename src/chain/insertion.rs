//! Introduction of a new material point (paper, text after eq. 30).
//!
//! When the rest length of the first link (from body 1) reaches `segment + first_min`, the link is split at
//! the point where both parts have the same strain, so the tension on both sides equals the tension of the
//! link before (eq. 30 with d_a / l_a = d_b / l_b = d / l_0). The outer part becomes a formed section of
//! rest length `segment`; the inner part, of rest length `first_min`, is the new first link. The sum of the
//! rest lengths stays equal to the released length l.
//!
//! Mass: the mass rho * segment of the formed section moves from body 1 (where released tether stays until
//! it forms a section: our choice, documented in `validation/CHAIN.md`) to the new point. Moving that mass
//! a first-link length away from body 1 would move the system's centre of mass by
//! rho segment first_min / M (0.6 m at 3 km segments); the whole chain is translated back by that amount,
//! which keeps every link's length and tension, the velocities and the centre of mass: an insertion is a
//! change of the discretisation, not a force on the system. The potential energy that the translation
//! changes (by ~1e-6 of the orbital energy's variation) is booked with the insertion's energy change.
//!
//! Velocity of the new point, relative to body 1, "from the known relative velocity of the nearest point
//! through appropriate proportions": [`VelocityRule`]. Linear momentum then fixes body 1's new velocity.

use super::Chain;

/// How the new point's velocity is set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VelocityRule {
    /// v = v_0 + alpha (v_1 - v_0), alpha = l_a / l_0: the velocity of the link's point at the split if the
    /// link moved as a rigid rod between its ends (the paper's "proportions").
    Interpolated,
    /// The new point is tether material that has left the mechanism: its velocity along the link is that
    /// of the far end (the deployed tether moves with it, as in the nominal model) and its transverse
    /// velocity is interpolated as in `Interpolated`.
    Material,
}

/// What an insertion changed, for the logs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InsertionRecord {
    /// Time, s.
    pub t: f64,
    /// Number of points after the insertion.
    pub n_after: usize,
    /// Tension of the first link before, N.
    pub tension_before: f64,
    /// Tensions of the two new links after, N.
    pub tension_after: (f64, f64),
    /// Change of the kinetic energy, J (the energy balance books it).
    pub kinetic_energy_change: f64,
    /// Change of the elastic energy, J.
    pub elastic_energy_change: f64,
    /// Largest component of the change of linear momentum, kg m/s (round-off).
    pub momentum_change: f64,
    /// Change of the total mass, kg (round-off).
    pub mass_change: f64,
    /// Length of the translation that keeps the centre of mass in place, m.
    pub translation: f64,
}

/// Insert a point into the first link of `chain` at state `y` (released length `l`, stiffness `c`),
/// returning the new chain and state. `segment` is the rest length of the new formed section, `rho` the
/// linear density (kg/m).
#[allow(clippy::too_many_arguments)]
pub fn insert(
    chain: &Chain,
    y: &[f64],
    t: f64,
    segment: f64,
    rho: f64,
    stiffness: f64,
    rule: VelocityRule,
) -> (Chain, Vec<f64>, InsertionRecord) {
    let n = chain.n();
    let l = y[6 * n];
    let l0 = chain.first_rest(l);
    let la = l0 - segment;
    let alpha = la / l0;
    let r0 = [y[0], y[1], y[2]];
    let v0 = [y[3], y[4], y[5]];
    let r1 = [y[6], y[7], y[8]];
    let v1 = [y[9], y[10], y[11]];
    let dr: Vec<f64> = (0..3).map(|j| r1[j] - r0[j]).collect();
    let d = (dr[0] * dr[0] + dr[1] * dr[1] + dr[2] * dr[2]).sqrt();
    let e: Vec<f64> = dr.iter().map(|x| x / d).collect();
    let rp: Vec<f64> = (0..3).map(|j| r0[j] + alpha * dr[j]).collect();
    let vi: Vec<f64> = (0..3).map(|j| v0[j] + alpha * (v1[j] - v0[j])).collect();
    let vp: Vec<f64> = match rule {
        VelocityRule::Interpolated => vi,
        VelocityRule::Material => {
            // along-link component of v_1, transverse component interpolated
            let along1: f64 = (0..3).map(|j| v1[j] * e[j]).sum();
            let along_i: f64 = (0..3).map(|j| vi[j] * e[j]).sum();
            (0..3).map(|j| vi[j] + (along1 - along_i) * e[j]).collect()
        }
    };
    let mp = rho * segment;
    let m0 = chain.masses[0];
    let m0n = m0 - mp;
    let v0n: Vec<f64> = (0..3).map(|j| (m0 * v0[j] - mp * vp[j]) / m0n).collect();
    // new chain: point 0, new point, old points 1..n-1; formed links: segment, then the old fixed ones
    let mut masses = Vec::with_capacity(n + 1);
    masses.push(m0n);
    masses.push(mp);
    masses.extend_from_slice(&chain.masses[1..]);
    let mut fixed = Vec::with_capacity(n - 1);
    fixed.push(segment);
    fixed.extend_from_slice(&chain.fixed_rest);
    let new_chain = Chain {
        masses,
        fixed_rest: fixed,
    };
    let mut yn = Vec::with_capacity(y.len() + 6);
    yn.extend_from_slice(&r0);
    yn.extend_from_slice(&v0n);
    yn.extend_from_slice(&rp);
    yn.extend_from_slice(&vp);
    yn.extend_from_slice(&y[6..6 * n]);
    // the mechanism and the work integrals (with drag, W_drag too)
    yn.extend_from_slice(&y[6 * n..]);
    // translate the chain so that the centre of mass stays where it was (module documentation)
    let total: f64 = new_chain.masses.iter().sum();
    let shift: Vec<f64> = (0..3).map(|j| -mp * (rp[j] - r0[j]) / total).collect();
    for k in 0..n + 1 {
        for j in 0..3 {
            yn[6 * k + j] += shift[j];
        }
    }
    // bookkeeping
    let ke = |m: f64, v: &[f64]| 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    let dke = ke(m0n, &v0n) + ke(mp, &vp) - ke(m0, &v0);
    let strain = d / l0 - 1.0;
    let t_before = if strain > 0.0 {
        stiffness * strain
    } else {
        0.0
    };
    let el = |dd: f64, rest: f64| {
        if dd > rest {
            stiffness * (dd - rest).powi(2) / (2.0 * rest)
        } else {
            0.0
        }
    };
    let (da, db) = (alpha * d, (1.0 - alpha) * d);
    let del = el(da, la) + el(db, segment) - el(d, l0);
    let tens = |dd: f64, rest: f64| {
        if dd > rest {
            stiffness * (dd / rest - 1.0)
        } else {
            0.0
        }
    };
    let dp = (0..3)
        .map(|j| (m0n * v0n[j] + mp * vp[j] - m0 * v0[j]).abs())
        .fold(0.0, f64::max);
    let rec = InsertionRecord {
        t,
        n_after: n + 1,
        tension_before: t_before,
        tension_after: (tens(da, la), tens(db, segment)),
        kinetic_energy_change: dke,
        elastic_energy_change: del,
        momentum_change: dp,
        mass_change: new_chain.masses.iter().sum::<f64>() - chain.masses.iter().sum::<f64>(),
        translation: (shift[0] * shift[0] + shift[1] * shift[1] + shift[2] * shift[2]).sqrt(),
    };
    (new_chain, yn, rec)
}
