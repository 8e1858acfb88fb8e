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
//!
//! [`Atmosphere::Nrlmsise00`]: the empirical model NRLMSISE-00 (J. M. Picone, A. E. Hedin, D. P. Drob,
//! A. C. Aikin, "NRLMSISE-00 empirical model of the atmosphere: statistical comparisons and scientific
//! issues", J. Geophys. Res. 107(A12), 1468, 2002), evaluated by the crate `tobari` (MIT licence; its
//! `Nrlmsise00::calculate`, all variation switches on, the total mass density of GTD7 without
//! anomalous oxygen), under constant space weather ([`SpaceWeather`]: F10.7 of the previous day, its
//! 81-day mean, the daily Ap). It needs where and when a point is ([`Msis`]): the model time t and the
//! position r in the model frame go to ECEF through [`EarthFrame`] (inclination, node, argument of
//! latitude at t = 0, Greenwich sidereal angle at t = 0), then to the geodetic latitude, longitude and
//! height of WGS-84 ([`super::earth::geodetic`], Vermeille's closed form); the day of the year and the
//! UT seconds of t come from the epoch of t = 0 ([`MsisEpoch`]), and the local solar time is the
//! model's own convention lst = UT / 3600 + lon / 15 h (the documentation of NRLMSISE-00: the model
//! was fitted with this relation, and its inputs are inconsistent without it). The day of the year is
//! an integer of the model, so the density steps once a day at 0 h UT (one day's share of the annual
//! and semiannual variations: estimated at up to ~1e-2 relative, not measured). The crate's model is checked from 100 km to 1000 km ([`MSIS_MIN_ALTITUDE`]): below 72.5 km
//! its lower atmosphere is wrong (a density constant at ~8e-5 kg/m^3 from 0 to 72.5 km, against the
//! model's 1.26 kg/m^3 at sea level; `tests/val_msis.rs`), so the scenarios refuse NRLMSISE-00 where a
//! chain or a capsule could go below 100 km. Heights below 0 km are taken as 0 km.
//!
//! A chain's drag calls the density at every segment and body: [`MsisEvaluation::PerPoint`] does so
//! (the reference); [`MsisEvaluation::Profile`] evaluates the model three times per right-hand side, at
//! the lowest, middle and highest altitude of the chain's points, all at the latitude, longitude and
//! time of the centre of mass, and interpolates ln rho quadratically in the geodetic height
//! ([`DensityField`]); `validation/ENVIRONMENT.md` gives its measured error and the costs.
//!
//! # Jacobian
//! The drag terms are left out of the analytic Jacobian ([`super::forces::ChainModel::jvp`]): the Newton
//! iterations of the implicit methods converge with it, and the methods that need the exact Jacobian
//! (Rosenbrock) or velocity-independent forces (Verlet) refuse drag. A density that depends on t changes
//! nothing there (the Jacobian is with respect to the state only).

use super::earth::{
    day_of_year, days_in_year, geodetic, geodetic_altitude, gmst, julian_date, EarthFrame,
};
pub use super::earth::{FLATTENING_EARTH, OMEGA_EARTH, R_EQ_EARTH};
use crate::params::ParamError;

/// Gravitational J2 of the Earth (EGM-96 / WGS-84 value, unnormalised), dimensionless.
pub const J2_EARTH: f64 = 1.082_626_68e-3;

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

/// Why [`Msis::new`] fails in a build without the cargo feature `nrlmsise00`.
pub const NO_MSIS_IN_THIS_BUILD: &str =
    "this build has no NRLMSISE-00: it is behind the cargo feature \
    `nrlmsise00` (off by default, as its crate compiles a C TLS library): build with \
    `cargo build --release --features nrlmsise00`, or use atmosphere = \"exponential\"";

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
    /// NRLMSISE-00 under constant space weather, at the place and time of each point (module
    /// documentation).
    Nrlmsise00(Msis),
}

impl Atmosphere {
    /// Density (kg/m^3) at the altitude `h` (m) above the ellipsoid. The altitude-only models: none and
    /// the table. For [`Atmosphere::Nrlmsise00`], which needs a place and a time, this is its profile at
    /// t = 0 above the point under the model frame's X axis (the centre of mass at t = 0)
    /// ([`Msis::density_geodetic`]); the drag forces use [`Environment::density_at`].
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
            Atmosphere::Nrlmsise00(m) => {
                let r = m.frame.to_ecef(0.0, [super::earth::R_EQ_EARTH, 0.0, 0.0]);
                match geodetic(r) {
                    Ok(g) => m.density_geodetic(0.0, g.latitude, g.longitude, h),
                    Err(_) => f64::NAN,
                }
            }
        }
    }

    /// Check the model's parameters: the table's scale positive and finite, NRLMSISE-00's space weather
    /// in its ranges and its frame finite ([`Msis::validate`]).
    pub fn validate(&self) -> Result<(), ParamError> {
        match self {
            Atmosphere::None => Ok(()),
            Atmosphere::Exponential { scale } => {
                crate::params::positive("env.atmosphere.scale", *scale).map(|_| ())
            }
            Atmosphere::Nrlmsise00(m) => m.validate(),
        }
    }
}

/// Lowest geodetic height at which the NRLMSISE-00 of the crate is used, m (100 km: its lowest checked
/// reference case; below 72.5 km it is wrong, module documentation).
pub const MSIS_MIN_ALTITUDE: f64 = 100e3;

/// Allowed F10.7 (daily and 81-day mean), solar flux units (1 sfu = 1e-22 W m^-2 Hz^-1): [60, 400].
/// The recorded daily values of the space age lie in about [63, 370] (the 81-day mean in [65, 250]);
/// NRLMSISE-00 was fitted over that span and extrapolates smoothly a little beyond it.
pub const F107_RANGE_SFU: (f64, f64) = (60.0, 400.0);
/// Allowed daily Ap: [0, 400], the whole range of the index (its scale ends at 400).
pub const AP_RANGE: (f64, f64) = (0.0, 400.0);

/// Constant space weather of NRLMSISE-00.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpaceWeather {
    /// F10.7 of the previous day, sfu ([`F107_RANGE_SFU`]).
    pub f107: f64,
    /// 81-day centred mean of F10.7, sfu ([`F107_RANGE_SFU`]).
    pub f107a: f64,
    /// Daily Ap index ([`AP_RANGE`]); the 3-hour history is not used (switch 9 = 1 of the model).
    pub ap: f64,
}

impl SpaceWeather {
    /// Moderate activity: F10.7 = F10.7a = 150 sfu, Ap = 15 (`tobari`'s `ConstantWeather::solar_moderate`).
    pub const MODERATE: SpaceWeather = SpaceWeather {
        f107: 150.0,
        f107a: 150.0,
        ap: 15.0,
    };

    /// Check the three indices against [`F107_RANGE_SFU`] and [`AP_RANGE`].
    pub fn validate(&self) -> Result<(), ParamError> {
        let (lo, hi) = F107_RANGE_SFU;
        for (field, v) in [("f107", self.f107), ("f107a", self.f107a)] {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err(ParamError::new(field, v, "must be in [60, 400] sfu"));
            }
        }
        let (lo, hi) = AP_RANGE;
        if !(self.ap.is_finite() && (lo..=hi).contains(&self.ap)) {
            return Err(ParamError::new("ap", self.ap, "must be in [0, 400]"));
        }
        Ok(())
    }
}

/// The epoch of the model's t = 0 as NRLMSISE-00 reads time: the year, the day of the year and the UT
/// seconds of the day (UTC taken as UT1, as for [`gmst`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MsisEpoch {
    /// Year (Gregorian).
    pub year: i32,
    /// Day of the year at t = 0, 1 for January 1.
    pub day_of_year: u32,
    /// Seconds since 0 h UT at t = 0, in [0, 86 401).
    pub ut_seconds: f64,
}

impl MsisEpoch {
    /// The epoch of a calendar date and time (the ranges of [`julian_date`]).
    pub fn from_calendar(
        year: i32,
        month: u32,
        day: u32,
        hour: u32,
        minute: u32,
        second: f64,
    ) -> Result<Self, ParamError> {
        julian_date(year, month, day, hour, minute, second)?;
        Ok(Self {
            year,
            day_of_year: day_of_year(year, month, day),
            ut_seconds: f64::from(hour) * 3600.0 + f64::from(minute) * 60.0 + second,
        })
    }

    /// Day of the year and UT seconds (in [0, 86 400)) at the model time `t` (s), across day and year
    /// ends (leap years by the Gregorian rule).
    pub fn at(&self, t: f64) -> (u32, f64) {
        let s = self.ut_seconds + t;
        let days = (s / 86_400.0).floor();
        let ut = s - days * 86_400.0;
        let mut year = self.year;
        let mut doy = i64::from(self.day_of_year) + days as i64;
        while doy > days_in_year(year) {
            doy -= days_in_year(year);
            year += 1;
        }
        while doy < 1 {
            year -= 1;
            doy += days_in_year(year);
        }
        (doy as u32, ut)
    }
}

/// How a chain's drag evaluates NRLMSISE-00 (module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MsisEvaluation {
    /// At every segment's midpoint and every body (the reference).
    PerPoint,
    /// Three evaluations per right-hand side at the centre of mass's latitude, longitude and time,
    /// ln rho interpolated quadratically in the height ([`DensityField::Profile`]).
    Profile,
}

/// NRLMSISE-00 with what it needs to know where and when a point is (module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Msis {
    /// The constant space weather.
    pub weather: SpaceWeather,
    /// The epoch of t = 0.
    pub epoch: MsisEpoch,
    /// The model frame in the Earth at t = 0 (its `gmst0` is the sidereal angle of `epoch`).
    pub frame: EarthFrame,
    /// Per point or by the profile, for a chain.
    pub evaluation: MsisEvaluation,
}

impl Msis {
    /// Build from the weather, the epoch of t = 0 as a calendar date and time (UTC, taken as UT1), and
    /// the initial orbit's inclination, node and argument of latitude at t = 0 (rad): the frame's
    /// sidereal angle is [`gmst`] of the epoch's [`julian_date`], so epoch and frame agree.
    pub fn new(
        weather: SpaceWeather,
        epoch: (i32, u32, u32, u32, u32, f64),
        inclination: f64,
        node: f64,
        u0: f64,
        evaluation: MsisEvaluation,
    ) -> Result<Self, ParamError> {
        if !cfg!(feature = "nrlmsise00") {
            return Err(ParamError::choice(
                "environment.atmosphere",
                "nrlmsise00",
                NO_MSIS_IN_THIS_BUILD,
            ));
        }
        let (y, mo, d, h, mi, s) = epoch;
        let jd = julian_date(y, mo, d, h, mi, s)?;
        let m = Self {
            weather,
            epoch: MsisEpoch::from_calendar(y, mo, d, h, mi, s)?,
            frame: EarthFrame::new(inclination, node, u0, gmst(jd))?,
            evaluation,
        };
        m.validate()?;
        Ok(m)
    }

    /// Check the weather ([`SpaceWeather::validate`]), the frame and the epoch's fields.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.weather.validate()?;
        self.frame.validate()?;
        if !(1..=366).contains(&self.epoch.day_of_year) {
            return Err(ParamError::new(
                "day_of_year",
                f64::from(self.epoch.day_of_year),
                "must be in 1..=366",
            ));
        }
        if !(self.epoch.ut_seconds.is_finite() && (0.0..86_401.0).contains(&self.epoch.ut_seconds))
        {
            return Err(ParamError::new(
                "ut_seconds",
                self.epoch.ut_seconds,
                "must be in [0, 86401) s",
            ));
        }
        Ok(())
    }

    /// The model's inputs at the model time `t` (s) for the geodetic latitude `lat` and longitude `lon`
    /// (rad) and height `h` (m): day of the year and UT from the epoch, lst = UT / 3600 + lon / 15
    /// (hours, reduced to [0, 24)), the height in km (at least 0), the weather.
    #[cfg(feature = "nrlmsise00")]
    pub fn input(&self, t: f64, lat: f64, lon: f64, h: f64) -> tobari::nrlmsise00::Nrlmsise00Input {
        let (doy, ut) = self.epoch.at(t);
        let lon_deg = lon.to_degrees();
        let lst = (ut / 3600.0 + lon_deg / 15.0).rem_euclid(24.0);
        let w = self.weather;
        tobari::nrlmsise00::Nrlmsise00Input {
            day_of_year: doy,
            ut_seconds: ut,
            altitude_km: (h * 1e-3).max(0.0),
            latitude_deg: lat.to_degrees(),
            longitude_deg: lon_deg,
            local_solar_time_hours: lst,
            f107_daily: w.f107,
            f107_avg: w.f107a,
            ap_daily: w.ap,
            ap_array: [w.ap; 7],
        }
    }

    /// Total mass density (kg/m^3) at the model time `t` (s), geodetic latitude `lat`, longitude `lon`
    /// (rad) and height `h` (m) ([`Self::input`]; `tobari`'s `Nrlmsise00::calculate`).
    #[cfg(feature = "nrlmsise00")]
    pub fn density_geodetic(&self, t: f64, lat: f64, lon: f64, h: f64) -> f64 {
        let w = self.weather;
        let model = tobari::nrlmsise00::Nrlmsise00::new(
            tobari::space_weather::ConstantWeather::new(w.f107, w.ap),
        );
        model
            .calculate(&self.input(t, lat, lon, h))
            .total_mass_density
    }

    /// Without the cargo feature `nrlmsise00` there is no model: NaN ([`Msis::new`] refuses to build
    /// one, so no flight gets here).
    #[cfg(not(feature = "nrlmsise00"))]
    pub fn density_geodetic(&self, _t: f64, _lat: f64, _lon: f64, _h: f64) -> f64 {
        f64::NAN
    }

    /// Total mass density (kg/m^3) at the model time `t` (s) and the model-frame position `r` (m):
    /// ECEF by [`EarthFrame::to_ecef`], geodetic by [`geodetic`]. A point within
    /// [`super::earth::GEODETIC_MIN_RADIUS`] of the centre (or not finite) gives NaN (no flight goes there).
    pub fn density(&self, t: f64, r: [f64; 3]) -> f64 {
        match geodetic(self.frame.to_ecef(t, r)) {
            Ok(g) => self.density_geodetic(t, g.latitude, g.longitude, g.altitude),
            Err(_) => f64::NAN,
        }
    }
}

/// The air density of the drag forces of one right-hand side ([`Environment::density_field`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DensityField {
    /// [`Environment::density_at`] at the time `t` at every point.
    Exact {
        /// Model time, s.
        t: f64,
    },
    /// ln rho interpolated quadratically in the geodetic height through three nodes (module
    /// documentation): rho(h) = exp(sum_i ln rho_i L_i(h)) with the Lagrange basis L_i of the heights
    /// `h` (m); one node (a constant) when the chain's heights span less than 1 m.
    Profile {
        /// Heights of the nodes, m (lowest, middle, highest).
        h: [f64; 3],
        /// ln of the density (kg/m^3) at the nodes.
        ln_rho: [f64; 3],
        /// Number of nodes used (1 or 3).
        nodes: usize,
        /// The Earth's axis in the model frame (for the height of a point).
        pole: [f64; 3],
    },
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

    /// Air density (kg/m^3) at the model time `t` (s) and the absolute model-frame position `r` (m):
    /// the table at [`Self::altitude`] (independent of t), or NRLMSISE-00 at the geodetic place and
    /// time of (t, r) ([`Msis::density`]).
    pub fn density_at(&self, t: f64, r: [f64; 3]) -> f64 {
        match self.atmosphere {
            Atmosphere::None => 0.0,
            Atmosphere::Exponential { .. } => self.atmosphere.density(self.altitude(r)),
            Atmosphere::Nrlmsise00(m) => m.density(t, r),
        }
    }

    /// The density field of one right-hand side of a chain at the time `t` (s) whose points have the
    /// absolute positions (m) and masses (kg) of `points`: [`DensityField::Profile`] for NRLMSISE-00
    /// with [`MsisEvaluation::Profile`] (three evaluations at the centre of mass's latitude, longitude
    /// and time, at the lowest, middle and highest geodetic height of the points), else
    /// [`DensityField::Exact`].
    pub fn density_field(
        &self,
        t: f64,
        points: impl Iterator<Item = ([f64; 3], f64)>,
    ) -> DensityField {
        let Atmosphere::Nrlmsise00(m) = self.atmosphere else {
            return DensityField::Exact { t };
        };
        if m.evaluation == MsisEvaluation::PerPoint {
            return DensityField::Exact { t };
        }
        let pole = m.frame.pole();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let (mut cm, mut mass) = ([0.0; 3], 0.0);
        for (r, mk) in points {
            let h = geodetic_altitude(pole, r);
            lo = lo.min(h);
            hi = hi.max(h);
            for j in 0..3 {
                cm[j] += mk * r[j];
            }
            mass += mk;
        }
        let cm = [cm[0] / mass, cm[1] / mass, cm[2] / mass];
        let (lat, lon) = match geodetic(m.frame.to_ecef(t, cm)) {
            Ok(g) => (g.latitude, g.longitude),
            Err(_) => (f64::NAN, f64::NAN),
        };
        let nodes = if hi - lo >= 1.0 { 3 } else { 1 };
        let h = if nodes == 3 {
            [lo, 0.5 * (lo + hi), hi]
        } else {
            [lo; 3]
        };
        let mut ln_rho = [0.0; 3];
        for i in 0..nodes {
            ln_rho[i] = m.density_geodetic(t, lat, lon, h[i]).ln();
        }
        DensityField::Profile {
            h,
            ln_rho,
            nodes,
            pole,
        }
    }

    /// Air density (kg/m^3) at the absolute position `r` (m) in the field `field`
    /// ([`Self::density_field`]).
    pub fn density_in(&self, field: &DensityField, r: [f64; 3]) -> f64 {
        match *field {
            DensityField::Exact { t } => self.density_at(t, r),
            DensityField::Profile {
                h,
                ln_rho,
                nodes,
                pole,
            } => {
                if nodes == 1 {
                    return ln_rho[0].exp();
                }
                let x = geodetic_altitude(pole, r);
                let l0 = (x - h[1]) * (x - h[2]) / ((h[0] - h[1]) * (h[0] - h[2]));
                let l1 = (x - h[0]) * (x - h[2]) / ((h[1] - h[0]) * (h[1] - h[2]));
                let l2 = (x - h[0]) * (x - h[1]) / ((h[2] - h[0]) * (h[2] - h[1]));
                (l0 * ln_rho[0] + l1 * ln_rho[1] + l2 * ln_rho[2]).exp()
            }
        }
    }

    /// This environment in the Earth frame `frame`: the pole from the frame ([`EarthFrame::pole`]) and,
    /// for NRLMSISE-00, the frame of its density (so that a free flight in `frame` and its air cannot
    /// disagree).
    pub fn with_frame(&self, frame: &EarthFrame) -> Environment {
        let atmosphere = match self.atmosphere {
            Atmosphere::Nrlmsise00(m) => Atmosphere::Nrlmsise00(Msis { frame: *frame, ..m }),
            other => other,
        };
        Environment {
            pole: frame.pole(),
            atmosphere,
            ..*self
        }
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

    /// Drag force (N) on a body with C_d A = `cda` (m^2) at the model time `t` (s) at r moving at v
    /// (absolute, inertial), the density by [`Self::density_at`].
    pub fn body_drag(&self, t: f64, cda: f64, r: [f64; 3], v: [f64; 3]) -> [f64; 3] {
        self.body_drag_in(&DensityField::Exact { t }, cda, r, v)
    }

    /// [`Self::body_drag`] with the density of `field` ([`Self::density_in`]).
    pub fn body_drag_in(
        &self,
        field: &DensityField,
        cda: f64,
        r: [f64; 3],
        v: [f64; 3],
    ) -> [f64; 3] {
        let rho = self.density_in(field, r);
        let vr = self.relative_velocity(r, v);
        let s = -0.5 * rho * cda * dot(vr, vr).sqrt();
        [s * vr[0], s * vr[1], s * vr[2]]
    }

    /// Cross-flow drag force on a tether segment between (r_a, v_a) and (r_b, v_b) at the model time
    /// `t` (s), N (the whole segment's; each end takes half), the density at the midpoint by
    /// [`Self::density_at`]. Zero without tether drag or for a segment of zero length.
    pub fn segment_drag(
        &self,
        t: f64,
        ra: [f64; 3],
        va: [f64; 3],
        rb: [f64; 3],
        vb: [f64; 3],
    ) -> [f64; 3] {
        self.segment_drag_in(&DensityField::Exact { t }, ra, va, rb, vb)
    }

    /// [`Self::segment_drag`] with the density of `field` ([`Self::density_in`]).
    pub fn segment_drag_in(
        &self,
        field: &DensityField,
        ra: [f64; 3],
        va: [f64; 3],
        rb: [f64; 3],
        vb: [f64; 3],
    ) -> [f64; 3] {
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
        let rho = self.density_in(field, rm);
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
