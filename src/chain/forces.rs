//! Forces of the distributed model: exact central gravity and one-sided Hooke links (28), (30), the
//! braking mechanism (29), the right-hand side, its analytic Jacobian-vector product, and the invariants.
//!
//! Link k joins points k and k+1 with rest length l_k; with d = |r_{k+1} - r_k| its tension is
//! T_k = c (d / l_k - 1) when d >= l_k and 0 when slack (eq. 30: the link takes no compression), plus the
//! optional damping eta (d' / l_k) when taut. The elastic energy is c (d - l_k)^2 / (2 l_k) when taut.
//!
//! Energy balance with the mechanism releasing (damping off): with E the kinetic energy of the points and
//! of the mechanism (m_i V_l^2 / 2), plus elastic and gravitational energy,
//! dE/dt = -F V_l - T_0^2 V_l / (2 c), where the second term is the elastic energy the growing first link
//! gives up as unstretched rest length is added at the exit. The state carries both integrals
//! (`W_brake`, `W_rest`), so E + W_brake + W_rest is an invariant of every solution.

use super::{idx_l, Chain, ChainParams};

/// The force of the braking mechanism on the tether, F(t, l, V_l) (N), and its partial derivatives.
pub trait Brake {
    /// Brake force F, N (positive: resists the release).
    fn force(&self, t: f64, l: f64, v: f64) -> f64;
    /// (dF/dl, dF/dV_l) in N/m and N s/m.
    fn gradient(&self, t: f64, l: f64, v: f64) -> (f64, f64);
    /// Times (s) at which F is not smooth in t (e.g. the switches of the nominal program it follows):
    /// a fixed-step integrator lands on them to keep its order. None by default.
    fn breakpoints(&self) -> Vec<f64> {
        Vec::new()
    }
    /// The nominal length and rate (m, m/s) the brake steers to at time t, if it follows a program: the
    /// simulation then records the largest |l - L| and |V_l - V| over every accepted step. None by
    /// default.
    fn nominal(&self, _t: f64) -> Option<(f64, f64)> {
        None
    }
}

/// A constant brake force (N), for tests and studies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstantBrake(pub f64);

impl Brake for ConstantBrake {
    fn force(&self, _t: f64, _l: f64, _v: f64) -> f64 {
        self.0
    }
    fn gradient(&self, _t: f64, _l: f64, _v: f64) -> (f64, f64) {
        (0.0, 0.0)
    }
}

/// State of the mechanism.
#[derive(Clone, Copy)]
pub enum Mechanism<'a> {
    /// Locked: l and V_l are frozen (no release).
    Locked,
    /// Releasing under the brake, eq. (29): m_i dV_l/dt = T_0 - F, dl/dt = V_l.
    Release(&'a dyn Brake),
}

/// The origin of the position and velocity components of the state.
///
/// The geocentric inertial frame is kept (non-rotating axes, exact central gravity); with a reference
/// circular orbit the state holds each point's position and velocity *relative to a point moving on that
/// orbit*, r = r_ref(t) + q, v = v_ref(t) + w, so that metre-scale stretches of the links are resolved to
/// the solver's absolute tolerance instead of being lost against the 7e6 m of the orbit radius (with
/// absolute coordinates a relative tolerance of 1e-7 is 0.7 m of position, far more than a 1 cm stretch).
/// The gravity difference g(r) - g(r_ref) is computed without cancellation (an Encke-type formula).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reference {
    /// Absolute geocentric coordinates.
    Absolute,
    /// Relative to the circular orbit of radius `radius` (m) at rate `omega` (rad/s) in the XY plane,
    /// starting on the X axis at t = 0.
    Circular {
        /// Radius, m.
        radius: f64,
        /// Rate, rad/s.
        omega: f64,
    },
    /// Relative to a point on the Kepler ellipse of the central field in the XY plane (prograde about
    /// +Z), on the X axis at t = 0: the initial orbit of the centre of mass when it is elliptic. The
    /// reference point follows the central field exactly, so the state's equations stay exact (the
    /// relative acceleration is g(r) - g(r_ref) plus the other forces).
    Kepler(KeplerOrbit),
}

/// A Kepler ellipse in the XY plane, prograde about +Z, for [`Reference::Kepler`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeplerOrbit {
    /// Semi-major axis a, m.
    pub a: f64,
    /// Eccentricity e, in [0, 1).
    pub e: f64,
    /// Mean motion sqrt(mu / a^3), rad/s.
    pub mean_motion: f64,
    /// Mean anomaly at t = 0, rad.
    pub m0: f64,
    /// Angle of the perigee from the X axis in the XY plane, rad (minus the true anomaly at t = 0).
    pub perigee_angle: f64,
}

impl KeplerOrbit {
    /// The ellipse of semi-major axis `a` (m) and eccentricity `e` in the field `mu` (m^3/s^2), with
    /// the point on the X axis at true anomaly `nu0` (rad) at t = 0.
    pub fn new(mu: f64, a: f64, e: f64, nu0: f64) -> Self {
        // eccentric and mean anomaly at t = 0
        let e0 = ((1.0 - e * e).sqrt() * nu0.sin()).atan2(e + nu0.cos());
        Self {
            a,
            e,
            mean_motion: (mu / (a * a * a)).sqrt(),
            m0: e0 - e * e0.sin(),
            perigee_angle: -nu0,
        }
    }

    /// Eccentric anomaly at time t (rad), by Newton's method on Kepler's equation to 1e-15 rad.
    pub fn eccentric_anomaly(&self, t: f64) -> f64 {
        let m = self.m0 + self.mean_motion * t;
        let e = self.e;
        let mut x = if e < 0.8 { m } else { std::f64::consts::PI };
        for _ in 0..50 {
            let (s, c) = x.sin_cos();
            let dx = (x - e * s - m) / (1.0 - e * c);
            x -= dx;
            if dx.abs() < 1e-15 * x.abs().max(1.0) {
                break;
            }
        }
        x
    }

    /// Position and velocity at time t (m, m/s).
    pub fn at(&self, t: f64) -> ([f64; 3], [f64; 3]) {
        let big_e = self.eccentric_anomaly(t);
        let (s, c) = big_e.sin_cos();
        let b = (1.0 - self.e * self.e).sqrt();
        let (x, y) = (self.a * (c - self.e), self.a * b * s);
        let f = self.a * self.mean_motion / (1.0 - self.e * c);
        let (vx, vy) = (-f * s, f * b * c);
        let (sw, cw) = self.perigee_angle.sin_cos();
        (
            [cw * x - sw * y, sw * x + cw * y, 0.0],
            [cw * vx - sw * vy, sw * vx + cw * vy, 0.0],
        )
    }
}

impl Reference {
    /// Position and velocity of the reference point at time t (m, m/s).
    pub fn at(&self, t: f64) -> ([f64; 3], [f64; 3]) {
        match *self {
            Reference::Absolute => ([0.0; 3], [0.0; 3]),
            Reference::Circular { radius, omega } => {
                let (s, c) = (omega * t).sin_cos();
                (
                    [radius * c, radius * s, 0.0],
                    [-radius * omega * s, radius * omega * c, 0.0],
                )
            }
            Reference::Kepler(k) => k.at(t),
        }
    }

    /// The rate of the axes that turn with this reference ([`super::rotating`]), rad/s: the circular
    /// orbit's rate, the ellipse's mean motion, 0 for absolute coordinates.
    pub fn turning_rate(&self) -> f64 {
        match *self {
            Reference::Absolute => 0.0,
            Reference::Circular { omega, .. } => omega,
            Reference::Kepler(k) => k.mean_motion,
        }
    }
}

/// The model at one dimension: parameters, chain structure, mechanism and coordinate origin.
#[derive(Clone, Copy)]
pub struct ChainModel<'a> {
    /// Physical parameters.
    pub params: &'a ChainParams,
    /// Masses and rest lengths.
    pub chain: &'a Chain,
    /// The mechanism.
    pub mechanism: Mechanism<'a>,
    /// Origin of the positions and velocities of the state.
    pub reference: Reference,
}

fn v3(y: &[f64], i: usize) -> [f64; 3] {
    [y[i], y[i + 1], y[i + 2]]
}
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// Position index of point k.
fn ir(k: usize) -> usize {
    6 * k
}
/// Velocity index of point k.
fn iv(k: usize) -> usize {
    6 * k + 3
}

impl ChainModel<'_> {
    /// Tensions (total, elastic) of link k, N, given its rest length and the vector dr between its ends
    /// with length d: elastic c (d/l_k - 1) plus damping on the strain rate if taut, (0, 0) if slack. The
    /// one formula behind [`Self::tension`], [`Self::elastic_tension`] and [`Self::rhs`].
    #[inline(always)]
    fn link_tensions(&self, y: &[f64], k: usize, rest: f64, dr: [f64; 3], d: f64) -> (f64, f64) {
        if d < rest {
            return (0.0, 0.0);
        }
        let te = self.params.stiffness * (d / rest - 1.0);
        let eta = self.params.damping;
        if eta == 0.0 {
            return (te, te);
        }
        let dv = sub(v3(y, iv(k + 1)), v3(y, iv(k)));
        let rest_rate = self.rest_rate(y, k);
        // damping on the strain rate d/dt (d / l - 1) = d'/l - d l'/l^2 (l' = V_l for link 0)
        (
            te + eta * (dot(dr, dv) / (d * rest) - d * rest_rate / (rest * rest)),
            te,
        )
    }

    /// (total, elastic) tensions of link k at the state, N.
    fn tensions_at(&self, y: &[f64], k: usize) -> (f64, f64) {
        let rest = self.chain.rest(k, y[idx_l(self.chain.n())]);
        let dr = sub(v3(y, ir(k + 1)), v3(y, ir(k)));
        self.link_tensions(y, k, rest, dr, norm(dr))
    }

    /// Elastic tension of link k at the state (N): c (d/l_k - 1) if taut, else 0.
    pub fn elastic_tension(&self, y: &[f64], k: usize) -> f64 {
        self.tensions_at(y, k).1
    }

    /// Total tension of link k (elastic plus damping), N.
    pub fn tension(&self, y: &[f64], k: usize) -> f64 {
        self.tensions_at(y, k).0
    }

    /// Rate of change of the rest length of link k (m/s): V_l for the first link while releasing, else 0.
    fn rest_rate(&self, y: &[f64], k: usize) -> f64 {
        match (k, self.mechanism) {
            (0, Mechanism::Release(_)) => y[idx_l(self.chain.n()) + 1],
            _ => 0.0,
        }
    }

    /// Right-hand side of eqs. (28)-(30) with the mechanism (29), state layout of [`super`].
    pub fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let (t0, t0e) = self.point_rates(t, y, dy);
        let il = idx_l(self.chain.n());
        match self.mechanism {
            Mechanism::Locked => dy[il..il + 4].fill(0.0),
            Mechanism::Release(brake) => {
                let (l, v) = (y[il], y[il + 1]);
                let f = brake.force(t, l, v);
                dy[il] = v;
                dy[il + 1] = (t0 - f) / self.params.m_i;
                dy[il + 2] = f * v;
                dy[il + 3] = t0e * t0e / (2.0 * self.params.stiffness) * v;
            }
        }
    }

    /// The points' part of [`Self::rhs`]: fills the position and velocity rates of every point in `dy`
    /// (velocities, m/s, and accelerations, m/s^2, from gravity and the links, eqs. 28 and 30) and
    /// returns the (total, elastic) tension of the first link, N, which drives the mechanism (29). The
    /// mechanism's four components of `dy` are left untouched.
    pub fn point_rates(&self, t: f64, y: &[f64], dy: &mut [f64]) -> (f64, f64) {
        // One pass over the points, without index arithmetic: point p gets its gravity, then the pull
        // of link p - 1 (carried from the previous point), then that of link p, in the order (and with
        // the operations) of the two-pass form g_p - f_{p-1} / m_p + f_p / m_p, so that the rates are
        // bitwise those of the loops over points and over links (checked by `cmp` of the paper cases'
        // outputs, validation/CHAIN.md, "Speed (issue 14)").
        let n = self.chain.n();
        let mu = self.params.mu;
        let (rr, _) = self.reference.at(t);
        let big = norm(rr);
        let il = idx_l(n);
        let first_rest = self.chain.first_rest(y[il]);
        let points = &y[..6 * n];
        let mut next_points = points.chunks_exact(6).skip(1);
        let mut rests = std::iter::once(first_rest).chain(self.chain.fixed_rest.iter().copied());
        // the force of link p - 1 on point p - 1 (its reaction acts on point p), if taut
        let mut carried: Option<[f64; 3]> = None;
        let (mut t0, mut t0e) = (0.0, 0.0);
        for (k, ((yk, dk), &mk)) in points
            .chunks_exact(6)
            .zip(dy[..6 * n].chunks_exact_mut(6))
            .zip(&self.chain.masses[..n])
            .enumerate()
        {
            let q = [yk[0], yk[1], yk[2]];
            let mut a = gravity_difference_from(mu, rr, big, q);
            dk[..3].copy_from_slice(&yk[3..6]);
            let inv = 1.0 / mk;
            if let Some(f) = carried.take() {
                for j in 0..3 {
                    a[j] -= f[j] * inv;
                }
            }
            if let (Some(yn), Some(rest)) = (next_points.next(), rests.next()) {
                let dr = [yn[0] - yk[0], yn[1] - yk[1], yn[2] - yk[2]];
                let d = norm(dr);
                let (tk, te) = self.link_tensions(y, k, rest, dr, d);
                if k == 0 {
                    (t0, t0e) = (tk, te);
                }
                if tk != 0.0 {
                    let s = tk / d;
                    let f = [s * dr[0], s * dr[1], s * dr[2]];
                    for j in 0..3 {
                        a[j] += f[j] * inv;
                    }
                    carried = Some(f);
                }
            }
            dk[3..6].copy_from_slice(&a);
        }
        if self.params.env.is_on() {
            self.environment_rates(t, y, dy);
        }
        (t0, t0e)
    }

    /// Length of the state vector of this model: 6 n + 4, plus W_drag when a drag force acts.
    pub fn state_len(&self) -> usize {
        self.chain.state_len() + usize::from(self.params.env.has_drag())
    }

    /// Adds the J2 and drag accelerations to the velocity rates of `dy` and, with drag, writes the drag
    /// work's rate dW_drag/dt = -sum F . v (W) at index 6 n + 4 ([`super::environment`]).
    fn environment_rates(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let env = &self.params.env;
        let n = self.chain.n();
        let masses = &self.chain.masses;
        // the reference point once (an ellipse's costs a Kepler solve)
        let (rr, vr) = self.reference.at(t);
        let absolute = |k: usize| {
            let (q, w) = (v3(y, ir(k)), v3(y, iv(k)));
            (
                [rr[0] + q[0], rr[1] + q[1], rr[2] + q[2]],
                [vr[0] + w[0], vr[1] + w[1], vr[2] + w[2]],
            )
        };
        if env.has_j2() {
            for k in 0..n {
                let (r, _) = absolute(k);
                let a = env.j2_acceleration(self.params.mu, r);
                for j in 0..3 {
                    dy[iv(k) + j] += a[j];
                }
            }
        }
        if !env.has_drag() {
            return;
        }
        let mut power = 0.0;
        let mut apply = |dy: &mut [f64], k: usize, f: [f64; 3], v: [f64; 3]| {
            for j in 0..3 {
                dy[iv(k) + j] += f[j] / masses[k];
            }
            power += f[0] * v[0] + f[1] * v[1] + f[2] * v[2];
        };
        // the density of this right-hand side: per point, or NRLMSISE-00's profile of the chain
        let field = env.density_field(t, (0..n).map(|k| (absolute(k).0, masses[k])));
        let mut prev = absolute(0);
        for k in 0..n - 1 {
            let next = absolute(k + 1);
            let f = env.segment_drag_in(&field, prev.0, prev.1, next.0, next.1);
            let half = [0.5 * f[0], 0.5 * f[1], 0.5 * f[2]];
            apply(dy, k, half, prev.1);
            apply(dy, k + 1, half, next.1);
            prev = next;
        }
        for (b, k) in [(0, 0), (1, n - 1)] {
            if env.body_cda[b] > 0.0 {
                let (r, v) = absolute(k);
                apply(dy, k, env.body_drag_in(&field, env.body_cda[b], r, v), v);
            }
        }
        dy[idx_l(n) + 4] = -power;
    }

    /// Jacobian-vector product J(t, y) u of [`Self::rhs`], analytic. Slack links contribute nothing (a
    /// zero stiffness, not a skipped entry: the Jacobian is formed from this product, and a pattern
    /// probed from it must hold the links that are slack at the probe; [`Self::jacobian_pattern`] lists
    /// the same entries without probing).
    pub fn jvp(&self, t: f64, y: &[f64], u: &[f64], out: &mut [f64]) {
        let n = self.chain.n();
        let mu = self.params.mu;
        let (c, eta) = (self.params.stiffness, self.params.damping);
        let il = idx_l(n);
        // l enters the rest length of link 0 in either mode (locked: l is frozen, but still a state)
        let dl = u[il];
        let (rr, _) = self.reference.at(t);
        for k in 0..n {
            let q = v3(y, ir(k));
            let r = [rr[0] + q[0], rr[1] + q[1], rr[2] + q[2]];
            let ur = v3(u, ir(k));
            let rn = norm(r);
            let rn3 = rn * rn * rn;
            let rdu = dot(r, ur);
            for j in 0..3 {
                out[ir(k) + j] = u[iv(k) + j];
                // d(-mu r / |r|^3) = -mu (u / |r|^3 - 3 r (r.u) / |r|^5)
                out[iv(k) + j] = -mu * (ur[j] / rn3 - 3.0 * r[j] * rdu / (rn3 * rn * rn));
            }
            if self.params.env.has_j2() {
                let dj = self.params.env.j2_jvp(mu, r, ur);
                for j in 0..3 {
                    out[iv(k) + j] += dj[j];
                }
            }
        }
        if self.params.env.has_drag() {
            // the drag's terms are left out of the Jacobian (module documentation of `environment`:
            // the Newton iterations of the implicit methods converge with it; the Rosenbrock methods,
            // which need the exact Jacobian, refuse drag)
            out[il + 4] = 0.0;
        }
        let mut dt0 = 0.0; // variation of the total tension of link 0
        let mut dt0e = 0.0; // variation of its elastic tension
        for k in 0..n - 1 {
            let rest = self.chain.rest(k, y[il]);
            let dr = sub(v3(y, ir(k + 1)), v3(y, ir(k)));
            let d = norm(dr);
            // A slack link contributes nothing, but its entries are kept (multiplied by 0) rather than
            // skipped: the sparse Jacobian's pattern may be found once per integration by propagating
            // NaN through this product (when it is not given by `jacobian_pattern`), and a link that is
            // slack then may be taut later.
            let taut = if d < rest { 0.0 } else { 1.0 };
            let e = [dr[0] / d, dr[1] / d, dr[2] / d];
            let dv = sub(v3(y, iv(k + 1)), v3(y, iv(k)));
            let udr = sub(v3(u, ir(k + 1)), v3(u, ir(k)));
            let udv = sub(v3(u, iv(k + 1)), v3(u, iv(k)));
            // variations of the rest length and of its rate (link 0 while releasing: l and V_l)
            let drest = if k == 0 { dl } else { 0.0 };
            let rest_rate = self.rest_rate(y, k);
            let drest_rate = if k == 0 && matches!(self.mechanism, Mechanism::Release(_)) {
                u[il + 1]
            } else {
                0.0
            };
            // T = c (d/l - 1) + eta (s/(d l) - d l'/l^2), s = dr . dv; F = T e
            let dd = dot(e, udr);
            let s = dot(dr, dv);
            let ds = dot(udr, dv) + dot(dr, udv);
            let t_el = c * (d / rest - 1.0);
            let dt_el = c * (dd / rest - d * drest / (rest * rest));
            let (t_d, dt_d) = if eta > 0.0 {
                let t_d = eta * (s / (d * rest) - d * rest_rate / (rest * rest));
                let dt_d = eta
                    * (ds / (d * rest)
                        - s * dd / (d * d * rest)
                        - s * drest / (d * rest * rest)
                        - (dd * rest_rate + d * drest_rate) / (rest * rest)
                        + 2.0 * d * rest_rate * drest / (rest * rest * rest));
                (t_d, dt_d)
            } else {
                (0.0, 0.0)
            };
            let (tk, dtk) = (taut * (t_el + t_d), taut * (dt_el + dt_d));
            // d e = (udr - e (e . udr)) / d
            let mut df = [0.0; 3];
            for j in 0..3 {
                df[j] = dtk * e[j] + tk * (udr[j] - e[j] * dd) / d;
            }
            for j in 0..3 {
                out[iv(k) + j] += df[j] / self.chain.masses[k];
                out[iv(k + 1) + j] -= df[j] / self.chain.masses[k + 1];
            }
            if k == 0 {
                dt0e = taut * dt_el;
                dt0 = dtk;
            }
        }
        match self.mechanism {
            Mechanism::Locked => out[il..il + 4].fill(0.0),
            Mechanism::Release(brake) => {
                let (l, v) = (y[il], y[il + 1]);
                let (du_l, du_v) = (u[il], u[il + 1]);
                let f = brake.force(t, l, v);
                let (fl, fv) = brake.gradient(t, l, v);
                let df = fl * du_l + fv * du_v;
                let t0e = self.elastic_tension(y, 0);
                out[il] = du_v;
                out[il + 1] = (dt0 - df) / self.params.m_i;
                out[il + 2] = df * v + f * du_v;
                out[il + 3] = (t0e * dt0e * v + t0e * t0e / 2.0 * du_v) / c;
            }
        }
    }

    /// The structural non-zeros of the Jacobian d(rhs)/dy of this model, as (row, column) indices of the
    /// state layout of [`super`] (length 6 n + 4), for
    /// [`crate::solver::integrate_implicit_with_pattern`], so that the sparse solver need not probe
    /// [`Self::jvp`] column by column (O(n^2)) at every build. Exactly the entries [`Self::jvp`] can make
    /// non-zero, read off its formulas:
    /// - position rows of point k: its own velocity (identity, 3 entries);
    /// - velocity rows of point k: the positions of points k-1, k, k+1 (full 3 x 3 blocks: gravity of
    ///   point k, and the tension and direction of the links to its neighbours); with damping > 0 also
    ///   their velocities (the strain rate);
    /// - velocity rows of points 0 and 1 (the ends of link 0): the released length l, which sets the
    ///   rest length of link 0; with damping > 0 and the mechanism releasing also V_l (the rest length's
    ///   rate);
    /// - mechanism rows, releasing only (locked, they are zero): dl/dt on V_l; dV_l/dt on r_0, r_1, l, V_l
    ///   (the tension of link 0 and the brake), with damping > 0 also on v_0, v_1; dW_brake/dt on l and
    ///   V_l; dW_rest/dt on r_0, r_1, l, V_l. The work integrals' columns are empty.
    ///
    /// It depends only on n, on the mechanism's mode and on whether damping is on, so it is a superset of
    /// the non-zeros of J at every time and state of this model: a slack link's entries are listed
    /// although they vanish while it is slack (the link may tighten during the integration; [`Self::jvp`]
    /// keeps them, multiplied by 0, for the same reason, so NaN probing finds them too). A change of mode
    /// needs the pattern of the model in the new mode (the simulation rebuilds the solver there anyway).
    /// Block tridiagonal in the points: 30 n - 12 entries locked without damping, 57 n - 30 locked with
    /// damping, 30 n + 7 and 57 n + 1 releasing. In row-major order, without duplicates.
    pub fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        let n = self.chain.n();
        let il = idx_l(n);
        let damped = self.params.damping > 0.0;
        let releasing = matches!(self.mechanism, Mechanism::Release(_));
        let mut nz = Vec::with_capacity(60 * n + 40);
        for k in 0..n {
            nz.extend((0..3).map(|j| (ir(k) + j, iv(k) + j)));
            let neighbours = k.saturating_sub(1)..(k + 2).min(n);
            for a in 0..3 {
                let row = iv(k) + a;
                for m in neighbours.clone() {
                    nz.extend((0..3).map(|b| (row, ir(m) + b)));
                    if damped {
                        nz.extend((0..3).map(|b| (row, iv(m) + b)));
                    }
                }
                if k < 2 && n >= 2 {
                    nz.push((row, il));
                    if damped && releasing {
                        nz.push((row, il + 1));
                    }
                }
            }
        }
        if releasing {
            let r01 = || (0..3).flat_map(|j| [ir(0) + j, ir(1) + j]);
            nz.push((il, il + 1));
            let mut cols: Vec<usize> = r01().collect();
            if damped {
                cols.extend((0..3).flat_map(|j| [iv(0) + j, iv(1) + j]));
            }
            cols.extend([il, il + 1]);
            cols.sort_unstable();
            nz.extend(cols.into_iter().map(|c| (il + 1, c)));
            nz.extend([(il + 2, il), (il + 2, il + 1)]);
            let mut cols: Vec<usize> = r01().collect();
            cols.extend([il, il + 1]);
            cols.sort_unstable();
            nz.extend(cols.into_iter().map(|c| (il + 3, c)));
        }
        nz
    }

    /// Total mechanical energy (J): kinetic energy of the points and of the mechanism, elastic energy of
    /// the taut links, and the exact gravitational energy -K m / |r| of each point, plus its J2 term
    /// when J2 acts ([`super::environment`]).
    pub fn energy(&self, t: f64, y: &[f64]) -> f64 {
        let n = self.chain.n();
        let mut e = 0.0;
        for k in 0..n {
            let (r, v) = self.absolute(t, y, k);
            e += 0.5 * self.chain.masses[k] * dot(v, v)
                - self.params.mu * self.chain.masses[k] / norm(r);
            if self.params.env.has_j2() {
                e += self.chain.masses[k] * self.params.env.j2_potential(self.params.mu, r);
            }
        }
        let l = y[idx_l(n)];
        for k in 0..n - 1 {
            let rest = self.chain.rest(k, l);
            let d = norm(sub(v3(y, ir(k + 1)), v3(y, ir(k))));
            if d > rest {
                e += self.params.stiffness * (d - rest).powi(2) / (2.0 * rest);
            }
        }
        if matches!(self.mechanism, Mechanism::Release(_)) {
            e += 0.5 * self.params.m_i * y[idx_l(n) + 1].powi(2);
        }
        e
    }

    /// Energy plus the work integrals of the state (the brake's, the growing link's and, with drag, the
    /// drag's): invariant with the mechanism releasing (J).
    pub fn energy_with_work(&self, t: f64, y: &[f64]) -> f64 {
        let il = idx_l(self.chain.n());
        let e = self.energy(t, y) + y[il + 2] + y[il + 3];
        if self.params.env.has_drag() {
            e + y[il + 4]
        } else {
            e
        }
    }

    /// Absolute position and velocity of point k at time t (m, m/s).
    pub fn absolute(&self, t: f64, y: &[f64], k: usize) -> ([f64; 3], [f64; 3]) {
        let (rr, vr) = self.reference.at(t);
        let (q, w) = (v3(y, ir(k)), v3(y, iv(k)));
        (
            [rr[0] + q[0], rr[1] + q[1], rr[2] + q[2]],
            [vr[0] + w[0], vr[1] + w[1], vr[2] + w[2]],
        )
    }

    /// Angular momentum about the Earth's centre, sum m r x v (kg m^2/s).
    pub fn angular_momentum(&self, t: f64, y: &[f64]) -> [f64; 3] {
        let mut h = [0.0; 3];
        for k in 0..self.chain.n() {
            let (r, v) = self.absolute(t, y, k);
            let m = self.chain.masses[k];
            h[0] += m * (r[1] * v[2] - r[2] * v[1]);
            h[1] += m * (r[2] * v[0] - r[0] * v[2]);
            h[2] += m * (r[0] * v[1] - r[1] * v[0]);
        }
        h
    }
}

/// Gravitational acceleration at r = r_ref + q minus that at r_ref (m/s^2), without cancellation:
/// -mu [q / |r|^3 + r_ref (1/|r|^3 - 1/|r_ref|^3)], with |r_ref|^3 - |r|^3 written through
/// |r_ref|^2 - |r|^2 = -(2 r_ref . q + |q|^2). With r_ref = 0 it is the plain -mu r / |r|^3.
pub fn gravity_difference(mu: f64, r_ref: [f64; 3], q: [f64; 3]) -> [f64; 3] {
    gravity_difference_from(mu, r_ref, norm(r_ref), q)
}

/// As [`gravity_difference`], with |r_ref| given (`big`), computed once per right-hand side.
pub(crate) fn gravity_difference_from(mu: f64, r_ref: [f64; 3], big: f64, q: [f64; 3]) -> [f64; 3] {
    let r = [r_ref[0] + q[0], r_ref[1] + q[1], r_ref[2] + q[2]];
    let rn = norm(r);
    let rn3 = rn * rn * rn;
    if big == 0.0 {
        return [-mu * r[0] / rn3, -mu * r[1] / rn3, -mu * r[2] / rn3];
    }
    let big3 = big * big * big;
    // R^2 - |r|^2 and R - |r|, R^3 - |r|^3
    let d2 = -(2.0 * dot(r_ref, q) + dot(q, q));
    let d1 = d2 / (big + rn);
    let d3 = d1 * (big * big + big * rn + rn * rn);
    // 1/|r|^3 - 1/R^3 = (R^3 - |r|^3) / (|r|^3 R^3)
    let diff = d3 / (rn3 * big3);
    [
        -mu * (q[0] / rn3 + r_ref[0] * diff),
        -mu * (q[1] / rn3 + r_ref[1] * diff),
        -mu * (q[2] / rn3 + r_ref[2] * diff),
    ]
}
