//! The low-orbit environment of the chain: the Earth's oblateness (J2) on every point, atmospheric drag
//! on every tether segment and on the end bodies, and the air density. All off by default
//! ([`Environment::OFF`]), so the paper's cases (a central field, no atmosphere) are unchanged bit for
//! bit: with the environment off no term below is evaluated.
//!
//! # Frame
//! The model's inertial frame ([`super::forces::ChainModel`]) has its XY plane in the initial orbit
//! plane of the centre of mass and its X axis toward the centre of mass at t = 0. The Earth enters
//! only through the direction of its rotation axis in that frame, [`Environment::pole`] (unit vector):
//! for an orbit of inclination i whose argument of latitude at t = 0 is u_0 (argument of perigee plus
//! true anomaly), pole = (sin i sin u_0, sin i cos u_0, cos i) ([`pole_in_orbit_frame`]). The zonal field
//! and a density that depends on the altitude only are symmetric about that axis, so the node and the
//! epoch do not enter.
//!
//! # J2
//! Potential (per unit mass) V = -mu / r + mu J2 R^2 P2(s) / r^3, s = (r . p) / r, P2 = (3 s^2 - 1) / 2;
//! acceleration a_J2 = (3 mu J2 R^2 / (2 r^5)) [(5 s^2 - 1) r - 2 (r . p) p] (Vallado, Fundamentals of
//! Astrodynamics and Applications, 4th ed., eq. 8-30 with the pole along z). Its potential energy is
//! booked in [`super::forces::ChainModel::energy`]; the field is static in the inertial frame (symmetric
//! about the rotation axis), so the energy stays an invariant.
//!
//! # Drag
//! The atmosphere co-rotates with the Earth: its velocity at r is omega_E p x r. A tether segment (a
//! link of geometric length d between points k and k+1, direction e) sees the relative velocity
//! v_rel = (v_k + v_{k+1}) / 2 - omega_E p x r_m at its midpoint r_m; only the cross-flow component
//! v_perp = v_rel - (v_rel . e) e acts (the cross-flow principle for a slender cylinder), with
//! F = -1/2 rho(h(r_m)) C_d D d |v_perp| v_perp, shared equally by the two points. An end body feels
//! F = -1/2 rho C_d A |v_rel| v_rel at its own position. The work of every drag force on the inertial
//! velocities, W_drag = -int sum F . v dt, is an extra state component (after W_rest, only when drag
//! is on), so E + W_brake + W_rest + W_drag stays an invariant.
//!
//! # Air density
//! [`Atmosphere::Exponential`]: the piecewise-exponential table of Vallado (4th ed., Table 8-4, from
//! CIRA-72 and the U.S. Standard Atmosphere 1976), rho = rho_0 exp(-(h - h_0) / H) in the band
//! h_0 <= h < next h_0, scaled by a constant factor (solar activity changes the density at 280 km by a
//! factor of about ten; the table is a mean). The altitude is taken above the WGS-84 ellipsoid,
//! h = |r| - R_eq (1 - f sin^2 phi) with phi the geocentric latitude (within 50 m of the geodetic
//! altitude below 1000 km). Above 1000 km the last band is extended; below 0 km the first.
//! `validation/ENVIRONMENT.md` records why NRLMSISE-00 from a crate is not used yet.

/// Gravitational J2 of the Earth (EGM-96 / WGS-84 value, unnormalised), dimensionless.
pub const J2_EARTH: f64 = 1.082_626_68e-3;
/// Equatorial radius of the Earth (WGS-84), m: the reference radius of J2 and of the ellipsoid.
pub const R_EQ_EARTH: f64 = 6_378_137.0;
/// Flattening of the WGS-84 ellipsoid.
pub const FLATTENING_EARTH: f64 = 1.0 / 298.257_223_563;
/// Rotation rate of the Earth, rad/s (IERS, the rotation of the atmosphere).
pub const OMEGA_EARTH: f64 = 7.292_115e-5;

/// Vallado's exponential atmosphere (Table 8-4): base altitude h_0 (km), density at the base rho_0
/// (kg/m^3) and scale height H (km).
pub const VALLADO_TABLE: [(f64, f64, f64); 28] = [
    (0.0, 1.225, 7.249),
    (25.0, 3.899e-2, 6.349),
    (30.0, 1.774e-2, 6.682),
    (40.0, 3.972e-3, 7.554),
    (50.0, 1.057e-3, 8.382),
    (60.0, 3.206e-4, 7.714),
    (70.0, 8.770e-5, 6.549),
    (80.0, 1.905e-5, 5.799),
    (90.0, 3.396e-6, 5.382),
    (100.0, 5.297e-7, 5.877),
    (110.0, 9.661e-8, 7.263),
    (120.0, 2.438e-8, 9.473),
    (130.0, 8.484e-9, 12.636),
    (140.0, 3.845e-9, 16.149),
    (150.0, 2.070e-9, 22.523),
    (180.0, 5.464e-10, 29.740),
    (200.0, 2.789e-10, 37.105),
    (250.0, 7.248e-11, 45.546),
    (300.0, 2.418e-11, 53.628),
    (350.0, 9.518e-12, 53.298),
    (400.0, 3.725e-12, 58.515),
    (450.0, 1.585e-12, 60.828),
    (500.0, 6.967e-13, 63.822),
    (600.0, 1.454e-13, 71.835),
    (700.0, 3.614e-14, 88.667),
    (800.0, 1.170e-14, 124.64),
    (900.0, 5.245e-15, 181.05),
    (1000.0, 3.019e-15, 268.00),
];

/// The air density model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Atmosphere {
    /// No atmosphere (no drag).
    None,
    /// [`VALLADO_TABLE`] times `scale` (> 0; 1 for the table's mean).
    Exponential {
        /// Factor on the table's density.
        scale: f64,
    },
}

impl Atmosphere {
    /// Density (kg/m^3) at the altitude `h` (m) above the ellipsoid.
    pub fn density(&self, h: f64) -> f64 {
        match *self {
            Atmosphere::None => 0.0,
            Atmosphere::Exponential { scale } => {
                let hk = h * 1e-3;
                let i = VALLADO_TABLE
                    .iter()
                    .rposition(|(h0, _, _)| hk >= *h0)
                    .unwrap_or(0);
                let (h0, rho0, big_h) = VALLADO_TABLE[i];
                scale * rho0 * (-(hk - h0) / big_h).exp()
            }
        }
    }
}

/// Drag of the tether: cross-flow drag coefficient and diameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TetherDrag {
    /// Cross-flow drag coefficient C_d of the cylinder (dimensionless).
    pub cd: f64,
    /// Diameter D, m.
    pub diameter: f64,
}

/// The environment of the chain (module documentation). SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Environment {
    /// J2 (dimensionless; 0: a central field).
    pub j2: f64,
    /// Reference radius of J2 and equatorial radius of the ellipsoid, m.
    pub r_eq: f64,
    /// Flattening of the ellipsoid (for the altitude of the density).
    pub flattening: f64,
    /// Unit vector of the Earth's rotation axis in the model's frame.
    pub pole: [f64; 3],
    /// Rotation rate of the atmosphere about `pole`, rad/s.
    pub earth_rate: f64,
    /// The air density.
    pub atmosphere: Atmosphere,
    /// Drag of the tether segments (None: none).
    pub tether: Option<TetherDrag>,
    /// C_d A of body 1 and body 2, m^2 (0: no drag on that body).
    pub body_cda: [f64; 2],
}

impl Environment {
    /// No J2, no atmosphere: the paper's central field.
    pub const OFF: Environment = Environment {
        j2: 0.0,
        r_eq: R_EQ_EARTH,
        flattening: FLATTENING_EARTH,
        pole: [0.0, 0.0, 1.0],
        earth_rate: OMEGA_EARTH,
        atmosphere: Atmosphere::None,
        tether: None,
        body_cda: [0.0, 0.0],
    };

    /// Whether any drag force acts (an atmosphere and a tether or a body with an area): then the state
    /// carries the drag work W_drag.
    pub fn has_drag(&self) -> bool {
        self.atmosphere != Atmosphere::None
            && (self.tether.is_some_and(|t| t.cd * t.diameter > 0.0)
                || self.body_cda.iter().any(|a| *a > 0.0))
    }

    /// Whether J2 acts.
    pub fn has_j2(&self) -> bool {
        self.j2 != 0.0
    }

    /// Whether anything beyond the central field acts.
    pub fn is_on(&self) -> bool {
        self.has_j2() || self.has_drag()
    }

    /// J2 acceleration at the absolute position r (m), m/s^2 (module documentation).
    pub fn j2_acceleration(&self, mu: f64, r: [f64; 3]) -> [f64; 3] {
        let p = self.pole;
        let r2 = dot(r, r);
        let rn = r2.sqrt();
        let z = dot(r, p);
        let k = 1.5 * mu * self.j2 * self.r_eq * self.r_eq / (r2 * r2 * rn);
        let a = 5.0 * z * z / r2 - 1.0;
        [
            k * (a * r[0] - 2.0 * z * p[0]),
            k * (a * r[1] - 2.0 * z * p[1]),
            k * (a * r[2] - 2.0 * z * p[2]),
        ]
    }

    /// The J2 acceleration's derivative along u at r: (d a_J2 / d r) u, 1/s^2 times u's unit.
    pub fn j2_jvp(&self, mu: f64, r: [f64; 3], u: [f64; 3]) -> [f64; 3] {
        // a = k0 [A(r) r + B(r) p], k0 = 3 mu J2 R^2 / 2, A = 5 z^2 / r^7 - 1 / r^5, B = -2 z / r^5
        let p = self.pole;
        let r2 = dot(r, r);
        let rn = r2.sqrt();
        let (r5, r7) = (r2 * r2 * rn, r2 * r2 * r2 * rn);
        let r9 = r7 * r2;
        let z = dot(r, p);
        let (zu, ru) = (dot(p, u), dot(r, u));
        let k0 = 1.5 * mu * self.j2 * self.r_eq * self.r_eq;
        let a = 5.0 * z * z / r7 - 1.0 / r5;
        // grad A . u and grad B . u
        let da = 10.0 * z * zu / r7 - 35.0 * z * z * ru / r9 + 5.0 * ru / r7;
        let db = -2.0 * zu / r5 + 10.0 * z * ru / r7;
        [
            k0 * (a * u[0] + r[0] * da + p[0] * db),
            k0 * (a * u[1] + r[1] * da + p[1] * db),
            k0 * (a * u[2] + r[2] * da + p[2] * db),
        ]
    }

    /// J2 potential energy per unit mass at r, J/kg: mu J2 R^2 P2(s) / r^3.
    pub fn j2_potential(&self, mu: f64, r: [f64; 3]) -> f64 {
        let r2 = dot(r, r);
        let rn = r2.sqrt();
        let s2 = dot(r, self.pole).powi(2) / r2;
        mu * self.j2 * self.r_eq * self.r_eq * 0.5 * (3.0 * s2 - 1.0) / (r2 * rn)
    }

    /// Altitude above the ellipsoid at r, m (module documentation).
    pub fn altitude(&self, r: [f64; 3]) -> f64 {
        let rn = dot(r, r).sqrt();
        let s = dot(r, self.pole) / rn;
        rn - self.r_eq * (1.0 - self.flattening * s * s)
    }

    /// Air density at r, kg/m^3.
    pub fn density(&self, r: [f64; 3]) -> f64 {
        self.atmosphere.density(self.altitude(r))
    }

    /// Velocity relative to the co-rotating atmosphere of a point at r moving at v (inertial), m/s.
    pub fn relative_velocity(&self, r: [f64; 3], v: [f64; 3]) -> [f64; 3] {
        let w = self.earth_rate;
        let p = self.pole;
        // omega_E p x r
        let va = [
            w * (p[1] * r[2] - p[2] * r[1]),
            w * (p[2] * r[0] - p[0] * r[2]),
            w * (p[0] * r[1] - p[1] * r[0]),
        ];
        [v[0] - va[0], v[1] - va[1], v[2] - va[2]]
    }

    /// Drag force on a body with C_d A = `cda` (m^2) at r moving at v, N.
    pub fn body_drag(&self, cda: f64, r: [f64; 3], v: [f64; 3]) -> [f64; 3] {
        let rho = self.density(r);
        let vr = self.relative_velocity(r, v);
        let s = -0.5 * rho * cda * dot(vr, vr).sqrt();
        [s * vr[0], s * vr[1], s * vr[2]]
    }

    /// Cross-flow drag force on a tether segment between (r_a, v_a) and (r_b, v_b), N (the whole
    /// segment's; each end takes half). Zero without tether drag or for a segment of zero length.
    pub fn segment_drag(&self, ra: [f64; 3], va: [f64; 3], rb: [f64; 3], vb: [f64; 3]) -> [f64; 3] {
        let Some(td) = self.tether else {
            return [0.0; 3];
        };
        let dr = [rb[0] - ra[0], rb[1] - ra[1], rb[2] - ra[2]];
        let d = dot(dr, dr).sqrt();
        if d == 0.0 {
            return [0.0; 3];
        }
        let e = [dr[0] / d, dr[1] / d, dr[2] / d];
        let rm = [
            0.5 * (ra[0] + rb[0]),
            0.5 * (ra[1] + rb[1]),
            0.5 * (ra[2] + rb[2]),
        ];
        let vm = [
            0.5 * (va[0] + vb[0]),
            0.5 * (va[1] + vb[1]),
            0.5 * (va[2] + vb[2]),
        ];
        let vr = self.relative_velocity(rm, vm);
        let along = dot(vr, e);
        let vp = [
            vr[0] - along * e[0],
            vr[1] - along * e[1],
            vr[2] - along * e[2],
        ];
        let rho = self.density(rm);
        let s = -0.5 * rho * td.cd * td.diameter * d * dot(vp, vp).sqrt();
        [s * vp[0], s * vp[1], s * vp[2]]
    }
}

/// The Earth's rotation axis in the model's frame for an orbit of inclination `inc` (rad) whose
/// argument of latitude at t = 0 is `u0` (rad): (sin i sin u_0, sin i cos u_0, cos i) (module
/// documentation).
pub fn pole_in_orbit_frame(inc: f64, u0: f64) -> [f64; 3] {
    let (si, ci) = inc.sin_cos();
    let (su, cu) = u0.sin_cos();
    [si * su, si * cu, ci]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table is continuous within 6 % at its band edges (it is a fit, not exactly continuous),
    /// which checks the transcription of the 28 rows.
    #[test]
    fn table_is_nearly_continuous() {
        let atm = Atmosphere::Exponential { scale: 1.0 };
        for w in VALLADO_TABLE.windows(2) {
            let (h1, rho1, _) = w[1];
            let below = atm.density(h1 * 1e3 - 1e-6);
            assert!(
                (below / rho1 - 1.0).abs() < 0.06,
                "{h1} km: {below:e} vs {rho1:e}"
            );
        }
    }

    /// The J2 Jacobian-vector product against central differences of the acceleration (relative
    /// 1e-6: the difference's truncation error at a step of 1 m on a 7e6 m radius is ~1e-13 relative,
    /// round-off ~1e-16 / 1e-7; 1e-6 leaves margin).
    #[test]
    fn j2_jvp_matches_differences() {
        let env = Environment {
            j2: J2_EARTH,
            pole: pole_in_orbit_frame(0.9, 0.4),
            ..Environment::OFF
        };
        let mu = 3.986_004_418e14;
        let r = [5.1e6, -3.3e6, 2.9e6];
        for u in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.3, -0.2, 0.9]] {
            let h = 1.0;
            let ap = env.j2_acceleration(mu, [r[0] + h * u[0], r[1] + h * u[1], r[2] + h * u[2]]);
            let am = env.j2_acceleration(mu, [r[0] - h * u[0], r[1] - h * u[1], r[2] - h * u[2]]);
            let jv = env.j2_jvp(mu, r, u);
            let scale = dot(jv, jv).sqrt();
            for j in 0..3 {
                let fd = (ap[j] - am[j]) / (2.0 * h);
                assert!((fd - jv[j]).abs() < 1e-6 * scale, "{fd:e} vs {:e}", jv[j]);
            }
        }
    }

    /// The acceleration is minus the gradient of the potential (central differences, relative 1e-6).
    #[test]
    fn j2_acceleration_is_the_gradient_of_the_potential() {
        let env = Environment {
            j2: J2_EARTH,
            pole: pole_in_orbit_frame(1.1, 2.0),
            ..Environment::OFF
        };
        let mu = 3.986_004_418e14;
        let r = [-4.0e6, 4.4e6, 3.1e6];
        let a = env.j2_acceleration(mu, r);
        let an = dot(a, a).sqrt();
        for j in 0..3 {
            let h = 10.0;
            let mut rp = r;
            let mut rm = r;
            rp[j] += h;
            rm[j] -= h;
            let g = -(env.j2_potential(mu, rp) - env.j2_potential(mu, rm)) / (2.0 * h);
            assert!((g - a[j]).abs() < 1e-6 * an, "{g:e} vs {:e}", a[j]);
        }
    }
}
