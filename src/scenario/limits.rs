//! The allowed range of every scenario value, with the reason for it, checked when a file is converted:
//! the physics bounds some values (a positive mass, a tether lighter than the spacecraft that carries it,
//! an orbit above the tether's length), what the machine can hold bounds the others (an output interval
//! that gives at most [`MAX_ROWS`] rows, a run of at most [`MAX_RUN_S`] simulated seconds, a chain of at
//! most [`MAX_POINTS`] points, an explicit integration of at most [`MAX_STEPS`] estimated steps). The
//! ranges are wide: they reject unit mistakes and typing errors (1e300, 1e-300, nan), not unusual designs.
//!
//! Every check takes the key as the user wrote it (`section.key_unit`) and the value as written (in the
//! key's unit), so a message names both.

use crate::params::ParamError;

/// A closed or half-open range of allowed values, in the key's unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
    /// Whether `lo` itself is allowed.
    pub lo_incl: bool,
    /// Whether `hi` itself is allowed.
    pub hi_incl: bool,
}

impl Range {
    /// [lo, hi].
    pub const fn closed(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            hi,
            lo_incl: true,
            hi_incl: true,
        }
    }

    /// (lo, hi].
    pub const fn above(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            hi,
            lo_incl: false,
            hi_incl: true,
        }
    }

    /// (lo, hi).
    pub const fn open(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            hi,
            lo_incl: false,
            hi_incl: false,
        }
    }

    /// Does the range hold `v` (finite)?
    pub fn contains(&self, v: f64) -> bool {
        v.is_finite()
            && (if self.lo_incl {
                v >= self.lo
            } else {
                v > self.lo
            })
            && (if self.hi_incl {
                v <= self.hi
            } else {
                v < self.hi
            })
    }

    /// "[a, b]", "(a, b]", ...
    pub fn describe(&self) -> String {
        format!(
            "{}{}, {}{}",
            if self.lo_incl { "[" } else { "(" },
            crate::params::format_value(self.lo),
            crate::params::format_value(self.hi),
            if self.hi_incl { "]" } else { ")" }
        )
    }
}

/// Check `v` against `r`; the error names `key` and says why the range is what it is (`why`).
pub fn check(key: &str, v: f64, r: Range, why: &str) -> Result<f64, ParamError> {
    if r.contains(v) {
        Ok(v)
    } else if !v.is_finite() {
        Err(ParamError::new(
            key,
            v,
            format!("must be a finite number in {}", r.describe()),
        ))
    } else {
        Err(ParamError::new(
            key,
            v,
            format!("must be in {} ({why})", r.describe()),
        ))
    }
}

/// Masses of the spacecraft, kg: 1 g to 10,000 t.
pub const MASS_KG: Range = Range::closed(1e-3, 1e7);
/// Linear density of the tether, kg/km: 0 (weightless) to 10 kg/m (a steel cable).
pub const RHO_KG_PER_KM: Range = Range::closed(0.0, 1e4);
/// Altitude of the circular orbit, km (the tether's length is checked against it separately).
pub const ALTITUDE_KM: Range = Range::above(0.0, 1e6);
/// Gravitational parameter, km^3/s^2: from a small moon to beyond Jupiter (1.27e8).
pub const MU_KM3_PER_S2: Range = Range::closed(1.0, 1e9);
/// Radius of the central body, km.
pub const RADIUS_KM: Range = Range::closed(1.0, 1e6);
/// Separation speed, m/s: 1 mm/s to 100 m/s.
pub const SPEED_M_PER_S: Range = Range::closed(1e-3, 100.0);
/// Initial length, m (also below the end length).
pub const L0_M: Range = Range::closed(1e-6, 1e6);
/// In-plane angle, deg: the model is singular at +-90 deg (cos theta = 0).
pub const THETA_DEG: Range = Range::open(-89.0, 89.0);
/// Out-of-plane angle, deg.
pub const BETA_DEG: Range = Range::closed(-180.0, 180.0);
/// Angular rates at separation, deg/s: 10 deg/s is 170 times the orbital rate at 1000 km.
pub const ANGLE_RATE_DEG_PER_S: Range = Range::closed(-10.0, 10.0);
/// Gains a, b of law (24) (dimensionless).
pub const GAIN_AB: Range = Range::closed(-1e3, 1e3);
/// Tensions and brake forces, N.
pub const FORCE_N: Range = Range::closed(0.0, 1e4);
/// Tensions of a law's program (F_min, F_max of (24)-(27)), N: positive, up to 10 kN.
pub const TENSION_N: Range = Range::above(0.0, 1e4);
/// Tether lengths, km: 1 m to 10,000 km.
pub const LENGTH_KM: Range = Range::closed(1e-3, 1e4);
/// Rate limits of (25), m/s.
pub const RATE_LIMIT_M_PER_S: Range = Range::above(0.0, 100.0);
/// Times of a program (t_max, t_n), s: up to [`MAX_RUN_S`].
pub const TIME_S: Range = Range::closed(0.0, MAX_RUN_S);
/// Stop tolerance on the rate, m/s.
pub const DELTA_V_M_PER_S: Range = Range::above(0.0, 100.0);
/// Relative tolerance of an integration.
pub const RTOL: Range = Range::closed(1e-14, 1e-3);
/// Stiffness c = EA of the tether, N: up to a 10 cm steel rod.
pub const STIFFNESS_N: Range = Range::above(0.0, 1e10);
/// Internal damping of the links, N s.
pub const DAMPING_N_S: Range = Range::closed(0.0, 1e6);
/// Inertia of the braking mechanism, kg.
pub const M_I_KG: Range = Range::above(0.0, 1e4);
/// Feedback gain p_l, N/m.
pub const P_L_N_PER_M: Range = Range::closed(0.0, 1e4);
/// Feedback gain p_V, N s/m.
pub const P_V_N_S_PER_M: Range = Range::closed(0.0, 1e4);
/// Separation direction errors, deg.
pub const DIRECTION_ERROR_DEG: Range = Range::closed(-90.0, 90.0);
/// Fraction of a segment for the first link after an insertion.
pub const FIRST_MIN_FRACTION: Range = Range::open(0.0, 1.0);

/// The longest run, s (116 days, some 1600 orbits at 1000 km).
pub const MAX_RUN_S: f64 = 1e7;
/// The most rows of one output table (a CSV time series): 1e6 rows is about 200 MB of CSV.
pub const MAX_ROWS: f64 = 1e6;
/// The most points of a chain (the scaling benchmarks go to 241).
pub const MAX_POINTS: usize = 2001;
/// The most steps an explicit integration of the chain may need, by the estimate of
/// `scenario::chain`: about an hour on one core at 31 points.
pub const MAX_STEPS: f64 = 5e8;
/// The most rows of the points table (points times samples).
pub const MAX_POINT_ROWS: f64 = 1e7;
