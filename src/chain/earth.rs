//! The Earth under the chain's model frame (issue 16, low orbits; not in the paper): where the inertial
//! model frame lies in the Earth at a model time ([`EarthFrame`]: model frame -> ECI -> ECEF), the time
//! (Julian date, Greenwich sidereal angle), and the WGS-84 geodetic coordinates. Used by the capsule's
//! free flight ([`super::release`]) and by the NRLMSISE-00 air density ([`super::environment`]), which
//! needs the latitude, longitude and time of a point.
//!
//! # Frames
//! The chain's inertial model frame has its XY plane in the initial orbit plane of the centre of mass and
//! its X axis toward the centre of mass at t = 0 ([`super::environment`]). [`EarthFrame`] places it in
//! the Earth: with the inclination i, the right ascension of the ascending node Omega and the argument of
//! latitude u_0 at t = 0 of that orbit, the ECI (true-of-date equator, X toward the equinox) coordinates
//! of a model-frame vector x are R3(-Omega) R1(-i) R3(-u_0) x, with the passive rotations
//! R1(a) = [[1, 0, 0], [0, cos a, sin a], [0, -sin a, cos a]] and
//! R3(a) = [[cos a, sin a, 0], [-sin a, cos a, 0], [0, 0, 1]] (Vallado, Fundamentals of Astrodynamics and
//! Applications, 4th ed., sec. 3.3 and eq. 3-12 for the PQW-to-IJK rotation with the argument of
//! latitude in place of the argument of perigee). The Earth-fixed (ECEF) coordinates at the model time t
//! (s) are R3(theta_g(t)) ECI with theta_g(t) = theta_g0 + omega_E t ([`OMEGA_EARTH`]); theta_g0 is the
//! Greenwich sidereal angle at the model's t = 0, e.g. [`gmst`] of that instant. Polar motion and the
//! difference between apparent and mean sidereal time (the equation of the equinoxes, below 1.2 s of
//! time) are neglected.
//!
//! # Geodetic coordinates
//! On the WGS-84 ellipsoid (a = [`R_EQ_EARTH`], f = [`FLATTENING_EARTH`]): [`geodetic`] uses the exact
//! closed form of Vermeille (H. Vermeille, "Direct transformation from geocentric coordinates to
//! geodetic coordinates", Journal of Geodesy 76, 451-454, 2002), valid outside the evolute of the
//! ellipse (a region within 43 km of the centre; [`geodetic`] refuses points within
//! [`GEODETIC_MIN_RADIUS`]); [`ecef_from_geodetic`] is the forward map (Vallado eq. 3-7).

use crate::params::{format_value, ParamError};
use std::f64::consts::{PI, TAU};

/// Equatorial radius of the Earth (WGS-84), m: the reference radius of J2 and of the ellipsoid.
pub const R_EQ_EARTH: f64 = 6_378_137.0;
/// Flattening of the WGS-84 ellipsoid.
pub const FLATTENING_EARTH: f64 = 1.0 / 298.257_223_563;
/// Rotation rate of the Earth, rad/s (IERS, the rotation of the atmosphere).
pub const OMEGA_EARTH: f64 = 7.292_115e-5;

/// Smallest distance from the Earth's centre at which [`geodetic`] answers, m (100 km: well outside the
/// evolute of the WGS-84 ellipse, whose cusps are a e^2 = 42.7 km from the centre, where the closed form
/// is exact).
pub const GEODETIC_MIN_RADIUS: f64 = 1.0e5;

/// Where the model frame lies in the Earth (module documentation): the initial orbit of the centre of
/// mass and the Greenwich sidereal angle at the model's t = 0. Angles in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EarthFrame {
    /// Inclination i of the initial orbit, rad, in [0, pi].
    pub inclination: f64,
    /// Right ascension of the ascending node Omega, rad.
    pub node: f64,
    /// Argument of latitude u_0 of the centre of mass at t = 0 (argument of perigee + true anomaly), rad.
    pub u0: f64,
    /// Greenwich sidereal angle theta_g0 at t = 0, rad.
    pub gmst0: f64,
}

impl EarthFrame {
    /// Validate and build: every angle finite, the inclination in [0, pi].
    pub fn new(inclination: f64, node: f64, u0: f64, gmst0: f64) -> Result<Self, ParamError> {
        let frame = Self {
            inclination,
            node,
            u0,
            gmst0,
        };
        frame.validate()?;
        Ok(frame)
    }

    /// Check the fields (as [`Self::new`]).
    pub fn validate(&self) -> Result<(), ParamError> {
        if !(self.inclination.is_finite() && (0.0..=PI).contains(&self.inclination)) {
            return Err(ParamError::new(
                "inclination",
                self.inclination,
                "must be in [0, pi] rad",
            ));
        }
        crate::params::finite("node", self.node)?;
        crate::params::finite("u0", self.u0)?;
        crate::params::finite("gmst0", self.gmst0)?;
        Ok(())
    }

    /// ECI coordinates of the model-frame vector `x`: R3(-Omega) R1(-i) R3(-u_0) x (module
    /// documentation); any unit.
    pub fn to_eci(&self, x: [f64; 3]) -> [f64; 3] {
        r3(-self.node, r1(-self.inclination, r3(-self.u0, x)))
    }

    /// Model-frame coordinates of the ECI vector `x` (the inverse of [`Self::to_eci`]).
    pub fn from_eci(&self, x: [f64; 3]) -> [f64; 3] {
        r3(self.u0, r1(self.inclination, r3(self.node, x)))
    }

    /// Greenwich sidereal angle at the model time `t` (s): theta_g0 + omega_E t, rad (not reduced).
    pub fn sidereal_angle(&self, t: f64) -> f64 {
        self.gmst0 + OMEGA_EARTH * t
    }

    /// ECEF coordinates at the model time `t` (s) of the model-frame vector `x`:
    /// R3(theta_g(t)) applied to [`Self::to_eci`] of x. A position only (a velocity would need the
    /// frame's rotation).
    pub fn to_ecef(&self, t: f64, x: [f64; 3]) -> [f64; 3] {
        r3(self.sidereal_angle(t), self.to_eci(x))
    }

    /// The Earth's rotation axis in the model frame: the model-frame coordinates of the ECI Z axis,
    /// (sin i sin u_0, sin i cos u_0, cos i), equal to
    /// [`super::environment::pole_in_orbit_frame`]`(i, u_0)`.
    pub fn pole(&self) -> [f64; 3] {
        self.from_eci([0.0, 0.0, 1.0])
    }
}

/// Passive rotation about the first axis by `a` (rad): R1(a) x.
fn r1(a: f64, x: [f64; 3]) -> [f64; 3] {
    let (s, c) = a.sin_cos();
    [x[0], c * x[1] + s * x[2], -s * x[1] + c * x[2]]
}

/// Passive rotation about the third axis by `a` (rad): R3(a) x.
fn r3(a: f64, x: [f64; 3]) -> [f64; 3] {
    let (s, c) = a.sin_cos();
    [c * x[0] + s * x[1], -s * x[0] + c * x[1], x[2]]
}

/// Julian date of a calendar date and time (Vallado, 4th ed., algorithm 14), in days:
/// JD = 367 Y - INT(7 (Y + INT((M + 9) / 12)) / 4) + INT(275 M / 9) + D + 1 721 013.5 +
/// ((s / 60 + min) / 60 + h) / 24. Valid from 1900 March 1 to 2100 February 28 (the algorithm
/// skips the Gregorian rule for centuries). The time scale is the caller's (UT1 for [`gmst`]). The
/// day is checked against 1..=31, not against the month's length.
pub fn julian_date(
    year: i32,
    month: u32,
    day: u32,
    hour: u32,
    minute: u32,
    second: f64,
) -> Result<f64, ParamError> {
    if !(1900..=2100).contains(&year) {
        return Err(ParamError::new(
            "year",
            f64::from(year),
            "must be in 1900..=2100 (Vallado's algorithm 14 holds from 1900 March 1 to 2100 February 28)",
        ));
    }
    if (year == 1900 && month < 3) || (year == 2100 && month > 2) {
        return Err(ParamError::new(
            "month",
            f64::from(month),
            format!("the date must lie between 1900 March 1 and 2100 February 28 (year {year})"),
        ));
    }
    if !(1..=12).contains(&month) {
        return Err(ParamError::new(
            "month",
            f64::from(month),
            "must be in 1..=12",
        ));
    }
    if !(1..=31).contains(&day) {
        return Err(ParamError::new("day", f64::from(day), "must be in 1..=31"));
    }
    if hour > 23 {
        return Err(ParamError::new(
            "hour",
            f64::from(hour),
            "must be in 0..=23",
        ));
    }
    if minute > 59 {
        return Err(ParamError::new(
            "minute",
            f64::from(minute),
            "must be in 0..=59",
        ));
    }
    if !(second.is_finite() && (0.0..61.0).contains(&second)) {
        return Err(ParamError::new(
            "second",
            second,
            "must be in [0, 61) s (61 for a leap second)",
        ));
    }
    let (y, m) = (i64::from(year), i64::from(month));
    let whole = 367 * y - (7 * (y + (m + 9) / 12)) / 4 + (275 * m) / 9 + i64::from(day);
    let frac = ((second / 60.0 + f64::from(minute)) / 60.0 + f64::from(hour)) / 24.0;
    Ok(whole as f64 + 1_721_013.5 + frac)
}

/// Whether `year` is a leap year of the Gregorian calendar (divisible by 4, not by 100 unless by 400).
pub fn is_leap_year(year: i32) -> bool {
    (year % 4 == 0 && year % 100 != 0) || year % 400 == 0
}

/// Days in the Gregorian `year`: 365 or 366.
pub fn days_in_year(year: i32) -> i64 {
    if is_leap_year(year) {
        366
    } else {
        365
    }
}

/// Day of the year (1 for January 1) of a date whose month is in 1..=12 and day in 1..=31: the days of
/// the months before `month` (February 29 in a leap year) plus `day`. A day past the month's end counts
/// on into the next month, as [`julian_date`] does (April 31 is May 1), so the two agree.
pub fn day_of_year(year: i32, month: u32, day: u32) -> u32 {
    const DAYS: [u32; 12] = [31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31];
    let before: u32 = DAYS[..(month.clamp(1, 12) - 1) as usize].iter().sum();
    let leap = u32::from(month > 2 && is_leap_year(year));
    before + leap + day
}

/// Greenwich mean sidereal angle (rad, in [0, 2 pi)) at the Julian date `jd_ut1` (UT1), by the IAU-1982
/// expression (Vallado, 4th ed., eq. 3-45, 3-47): with T = (JD - 2 451 545.0) / 36 525,
/// theta_GMST = 67 310.548 41 s + (876 600 h + 8 640 184.812 866 s) T + 0.093 104 s T^2 - 6.2e-6 s T^3,
/// reduced modulo 86 400 s and turned into an angle (360 deg per 86 400 s). A Julian date as one f64
/// resolves about 5e-10 day (4e-5 s), 2e-7 deg of the angle.
pub fn gmst(jd_ut1: f64) -> f64 {
    let t = (jd_ut1 - 2_451_545.0) / 36_525.0;
    let sec = 67_310.548_41 + (876_600.0 * 3600.0 + 8_640_184.812_866) * t + 0.093_104 * t * t
        - 6.2e-6 * t * t * t;
    (sec.rem_euclid(86_400.0) / 86_400.0 * TAU).rem_euclid(TAU)
}

/// Geodetic coordinates on the WGS-84 ellipsoid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geodetic {
    /// Geodetic latitude, rad, in [-pi/2, pi/2].
    pub latitude: f64,
    /// Longitude east of Greenwich, rad, in (-pi, pi].
    pub longitude: f64,
    /// Height above the ellipsoid along its normal, m.
    pub altitude: f64,
}

impl Geodetic {
    /// Latitude and longitude in degrees.
    pub fn degrees(&self) -> (f64, f64) {
        (self.latitude.to_degrees(), self.longitude.to_degrees())
    }
}

/// First eccentricity squared of WGS-84, e^2 = f (2 - f).
fn e2() -> f64 {
    FLATTENING_EARTH * (2.0 - FLATTENING_EARTH)
}

/// Geodetic latitude (rad) and height (m) of a point at distance `rho` (m, >= 0) from the polar axis
/// and `z` (m) along it: Vermeille's closed form (module documentation). The caller keeps the point
/// outside [`GEODETIC_MIN_RADIUS`].
fn latitude_height(rho: f64, z: f64) -> (f64, f64) {
    let a = R_EQ_EARTH;
    let e2 = e2();
    let e4 = e2 * e2;
    let p = (rho / a).powi(2);
    let q = (1.0 - e2) * (z / a).powi(2);
    let r = (p + q - e4) / 6.0;
    let s = e4 * p * q / (4.0 * r * r * r);
    let t = (1.0 + s + (s * (2.0 + s)).sqrt()).cbrt();
    let u = r * (1.0 + t + 1.0 / t);
    let v = (u * u + e4 * q).sqrt();
    let w = e2 * (u + v - q) / (2.0 * v);
    let k = (u + v + w * w).sqrt() - w;
    let d = k * rho / (k + e2);
    let dz = d.hypot(z);
    let lat = 2.0 * z.atan2(d + dz);
    let h = (k + e2 - 1.0) / k * dz;
    (lat, h)
}

/// Geodetic latitude, longitude and height on WGS-84 of the ECEF position `r_ecef` (m), by Vermeille's
/// exact closed form (module documentation). A point within [`GEODETIC_MIN_RADIUS`] of the centre is
/// an error (the closed form holds outside the evolute; no such point is a flight's).
pub fn geodetic(r_ecef: [f64; 3]) -> Result<Geodetic, ParamError> {
    let [x, y, z] = r_ecef;
    let rn = norm(r_ecef);
    if !(rn.is_finite() && rn >= GEODETIC_MIN_RADIUS) {
        return Err(ParamError::new(
            "|r_ecef|",
            rn,
            format!(
                "must be finite and at least {} m from the Earth's centre",
                format_value(GEODETIC_MIN_RADIUS)
            ),
        ));
    }
    let (latitude, altitude) = latitude_height(x.hypot(y), z);
    Ok(Geodetic {
        latitude,
        longitude: y.atan2(x),
        altitude,
    })
}

/// ECEF position (m) of the geodetic latitude `lat` (rad), longitude `lon` (rad) and height `h` (m)
/// on WGS-84: with N = a / sqrt(1 - e^2 sin^2 lat), r = ((N + h) cos lat cos lon, (N + h) cos lat
/// sin lon, (N (1 - e^2) + h) sin lat) (Vallado, 4th ed., eq. 3-7).
pub fn ecef_from_geodetic(lat: f64, lon: f64, h: f64) -> [f64; 3] {
    let e2 = e2();
    let (sl, cl) = lat.sin_cos();
    let n = R_EQ_EARTH / (1.0 - e2 * sl * sl).sqrt();
    let (so, co) = lon.sin_cos();
    [
        (n + h) * cl * co,
        (n + h) * cl * so,
        (n * (1.0 - e2) + h) * sl,
    ]
}

/// Geodetic height (m) on WGS-84 of the position `r` (m) of any frame in which the Earth's rotation
/// axis is the unit vector `pole` (the height does not depend on the longitude). Within
/// [`GEODETIC_MIN_RADIUS`] of the centre it is |r| - a (negative there), so that an event function
/// built on it stays finite.
pub fn geodetic_altitude(pole: [f64; 3], r: [f64; 3]) -> f64 {
    let rn = norm(r);
    if rn.is_nan() || rn < GEODETIC_MIN_RADIUS {
        return rn - R_EQ_EARTH;
    }
    let z = dot(r, pole);
    let rho = (rn * rn - z * z).max(0.0).sqrt();
    latitude_height(rho, z).1
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Calendar inputs outside their ranges are errors naming the field.
    #[test]
    fn julian_date_rejects_bad_calendar_inputs() {
        for (field, res) in [
            ("year", julian_date(1850, 1, 1, 0, 0, 0.0)),
            ("month", julian_date(2000, 13, 1, 0, 0, 0.0)),
            ("month", julian_date(1900, 2, 1, 0, 0, 0.0)),
            ("day", julian_date(2000, 1, 0, 0, 0, 0.0)),
            ("hour", julian_date(2000, 1, 1, 24, 0, 0.0)),
            ("minute", julian_date(2000, 1, 1, 0, 60, 0.0)),
            ("second", julian_date(2000, 1, 1, 0, 0, f64::NAN)),
        ] {
            assert_eq!(res.unwrap_err().field, field);
        }
        // J2000.0 = 2000 January 1 12:00 = JD 2 451 545.0 exactly (the definition of the epoch)
        assert_eq!(julian_date(2000, 1, 1, 12, 0, 0.0).unwrap(), 2_451_545.0);
    }

    /// The day of the year agrees with the Julian dates: day_of_year(y, m, d) - 1 is JD(y, m, d) -
    /// JD(y, 1, 1) exactly (whole days), over leap and common years and past the month's end.
    #[test]
    fn day_of_year_agrees_with_julian_dates() {
        for year in [1999, 2000, 2023, 2024, 2100] {
            let jan1 = julian_date(year, 1, 1, 0, 0, 0.0).unwrap();
            let months = if year == 2100 { 1..=2 } else { 1..=12 };
            for month in months {
                for day in [1, 15, 28, 29, 30, 31] {
                    let jd = julian_date(year, month, day, 0, 0, 0.0).unwrap();
                    assert_eq!(
                        f64::from(day_of_year(year, month, day) - 1),
                        jd - jan1,
                        "{year}-{month}-{day}"
                    );
                }
            }
        }
        assert_eq!(day_of_year(2024, 12, 31), 366);
        assert_eq!(day_of_year(2023, 12, 31), 365);
        assert_eq!(day_of_year(2024, 6, 21), 173);
    }

    /// A point near the centre is refused by `geodetic`, and the altitude function stays finite there.
    #[test]
    fn geodetic_refuses_the_centre() {
        assert!(geodetic([10.0, 0.0, 0.0]).is_err());
        assert!(geodetic([f64::NAN, 0.0, 0.0]).is_err());
        assert!(geodetic_altitude([0.0, 0.0, 1.0], [10.0, 0.0, 0.0]).is_finite());
    }
}
