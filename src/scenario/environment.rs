//! `[environment]` (J2, drag, the air density) and `[initial_orbit]` (an elliptic, inclined initial
//! orbit of the centre of mass) of a chain scenario: the sections as written and their conversion to
//! the core's [`Environment`] and [`KeplerOrbit`], in SI. Both sections are optional; without them a
//! chain flies the paper's central field without atmosphere on the circular `[orbit]`, unchanged bit for
//! bit. The nominal program is always the one designed for `[orbit]`.

use super::limits::{check, Range, RADIUS_KM};
use crate::chain::environment::{
    pole_in_orbit_frame, Atmosphere, Environment, Msis, MsisEvaluation, SpaceWeather, TetherDrag,
    AP_RANGE, F107_RANGE_SFU, MSIS_MIN_ALTITUDE, OMEGA_EARTH, R_EQ_EARTH,
};
use crate::chain::forces::KeplerOrbit;
use crate::params::{Orbit, ParamError, SystemParams};
use serde::Deserialize;

fn default_r_eq() -> f64 {
    R_EQ_EARTH * 1e-3
}
fn default_earth_rate() -> f64 {
    OMEGA_EARTH
}
fn default_one() -> f64 {
    1.0
}
fn default_cd() -> f64 {
    2.2
}

/// The density model, as named in `[environment] atmosphere`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AtmosphereName {
    /// No atmosphere (the default).
    #[default]
    None,
    /// Vallado's piecewise-exponential table (`chain::environment`).
    Exponential,
    /// NRLMSISE-00 under constant space weather (`chain::environment::Msis`): needs `f107_sfu`,
    /// `f107a_sfu`, `ap` and `epoch_utc`.
    Nrlmsise00,
}

/// How a chain's drag evaluates NRLMSISE-00, as named in `[environment] msis_evaluation`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MsisEvaluationName {
    /// At every segment and body (the reference).
    PerPoint,
    /// Three evaluations per right-hand side, ln rho interpolated in the height (the default).
    #[default]
    Profile,
}

/// `[environment]`: forces beyond the central field (all off by default).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct EnvironmentSection {
    /// J2 of the Earth, dimensionless (default 0: off; the Earth's is 1.08262668e-3).
    #[serde(default)]
    pub J2: f64,
    /// Reference (equatorial) radius of J2 and of the ellipsoid of the altitude (WGS-84's flattening),
    /// km (default 6378.137, WGS-84).
    #[serde(default = "default_r_eq")]
    pub J2_radius_km: f64,
    /// The air density: "none" (default), "exponential" or "nrlmsise00".
    #[serde(default)]
    pub atmosphere: AtmosphereName,
    /// Factor on the exponential table's density (default 1: its mean).
    #[serde(default = "default_one")]
    pub density_scale: f64,
    /// NRLMSISE-00: F10.7 of the previous day, solar flux units (1e-22 W m^-2 Hz^-1), in [60, 400].
    pub f107_sfu: Option<f64>,
    /// NRLMSISE-00: the 81-day centred mean of F10.7, sfu, in [60, 400].
    pub f107a_sfu: Option<f64>,
    /// NRLMSISE-00: the daily Ap index (dimensionless), in [0, 400].
    pub ap: Option<f64>,
    /// NRLMSISE-00: the epoch of t = 0 as UTC "YYYY-MM-DDTHH:MM:SS" (UT1 - UTC neglected, < 0.9 s): the
    /// day of the year, the UT and with `[initial_orbit]` the place under the chain.
    pub epoch_utc: Option<String>,
    /// NRLMSISE-00 in a chain's drag: "profile" (default) or "per_point".
    #[serde(default)]
    pub msis_evaluation: MsisEvaluationName,
    /// Rotation rate of the Earth and its atmosphere, rad/s (default 7.292115e-5).
    #[serde(default = "default_earth_rate")]
    pub earth_rate_rad_per_s: f64,
    /// Cross-flow drag coefficient of the tether (default 2.2, a cylinder in free-molecular flow).
    #[serde(default = "default_cd")]
    pub tether_Cd: f64,
    /// Diameter of the tether, mm (default 0: no drag on the tether).
    #[serde(default)]
    pub tether_diameter_mm: f64,
    /// Ballistic coefficient C_d A / m of body 1, m^2/kg, with its mass at separation (default 0).
    #[serde(default)]
    pub body1_CdA_per_m_m2_per_kg: f64,
    /// Ballistic coefficient C_d A / m of body 2, m^2/kg (default 0).
    #[serde(default)]
    pub body2_CdA_per_m_m2_per_kg: f64,
}

/// `[initial_orbit]`: the initial orbit of the centre of mass, by its perigee and apogee altitudes
/// (above `[orbit] earth_radius_km`) or its semi-major axis and eccentricity, with its orientation.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialOrbitSection {
    /// Perigee altitude, km (with `apogee_altitude_km`; or give `a_km` and `e`).
    pub perigee_altitude_km: Option<f64>,
    /// Apogee altitude, km.
    pub apogee_altitude_km: Option<f64>,
    /// Semi-major axis, km (with `e`).
    pub a_km: Option<f64>,
    /// Eccentricity (with `a_km`).
    pub e: Option<f64>,
    /// Inclination to the equator, deg (default 0).
    #[serde(default)]
    pub inclination_deg: f64,
    /// Right ascension of the ascending node, deg (default 0). It enters neither the zonal field nor
    /// the altitude-only table (both symmetric about the Earth's axis); with `atmosphere =
    /// "nrlmsise00"` it places the orbit in longitude and local time, and in a mission the capsule's
    /// longitude.
    #[serde(default)]
    pub node_deg: f64,
    /// Argument of perigee, deg (default 0).
    #[serde(default)]
    pub perigee_argument_deg: f64,
    /// True anomaly at separation (t = 0), deg (default 0).
    #[serde(default)]
    pub true_anomaly_deg: f64,
}

/// A UTC time "YYYY-MM-DDTHH:MM:SS" (seconds may have a fraction; a trailing "Z" is allowed) as
/// (year, month, day, hour, minute, second), with the year in 1900..=2100, the month in 1..=12, the day
/// in 1..=31, the hour below 24, the minute below 60 and the second in [0, 61); None otherwise. The one
/// parser of `[environment] epoch_utc` and `[release] epoch_utc`.
pub fn parse_utc(s: &str) -> Option<(i32, u32, u32, u32, u32, f64)> {
    let s = s.strip_suffix('Z').unwrap_or(s);
    let (date, time) = s.split_once('T')?;
    let d: Vec<&str> = date.split('-').collect();
    let t: Vec<&str> = time.split(':').collect();
    if d.len() != 3 || t.len() != 3 {
        return None;
    }
    let (y, mo, da) = (d[0].parse().ok()?, d[1].parse().ok()?, d[2].parse().ok()?);
    let (h, mi, se): (u32, u32, f64) = (t[0].parse().ok()?, t[1].parse().ok()?, t[2].parse().ok()?);
    let ok = (1900..=2100).contains(&y)
        && (1..=12).contains(&mo)
        && (1..=31).contains(&da)
        && h < 24
        && mi < 60
        && (0.0..61.0).contains(&se);
    ok.then_some((y, mo, da, h, mi, se))
}

/// The epoch of `key` (as written) parsed by [`parse_utc`], or the error naming the key and the form.
pub fn epoch_of(key: &str, written: &str) -> Result<(i32, u32, u32, u32, u32, f64), ParamError> {
    parse_utc(written).ok_or_else(|| {
        ParamError::choice(
            key,
            written.to_string(),
            "must be a UTC time \"YYYY-MM-DDTHH:MM:SS\" between 1900 and 2100",
        )
    })
}

/// Refuse `[chain]`, `[environment]` and `[initial_orbit]` in a scenario that is not a chain scenario: the nominal
/// model flies the circular `[orbit]` in a central field and the v_e curves have no orbit, so either
/// section would be silently ignored (as would `[chain]`). The message names the section and the kind it applies to.
pub fn check_kind(file: &super::schema::ScenarioFile) -> Result<(), String> {
    use super::schema::ScenarioKind;
    let kind = match file.kind {
        ScenarioKind::Chain | ScenarioKind::Mission => return Ok(()),
        ScenarioKind::Nominal => "nominal",
        ScenarioKind::VeCurves => "ve_curves",
    };
    for (section, present) in [
        ("chain", file.chain.is_some()),
        ("environment", file.environment.is_some()),
        ("initial_orbit", file.initial_orbit.is_some()),
    ] {
        if present {
            return Err(format!(
                "[{section}] applies to kind = \"chain\" only (the chain model, its forces and initial \
                 orbit): this scenario is kind = \"{kind}\", which would ignore it; remove [{section}] or \
                 use kind = \"chain\" with a [chain] section"
            ));
        }
    }
    Ok(())
}

/// J2, dimensionless: up to ten times the Earth's.
pub const J2_RANGE: Range = Range::closed(0.0, 1e-2);
/// Factor on the table density: a hundredth to a hundred times the mean.
pub const DENSITY_SCALE: Range = Range::closed(1e-2, 1e2);
/// Rotation rate of the atmosphere, rad/s.
pub const EARTH_RATE: Range = Range::closed(-1e-3, 1e-3);
/// Drag coefficient.
pub const CD: Range = Range::closed(0.0, 10.0);
/// Tether diameter, mm.
pub const DIAMETER_MM: Range = Range::closed(0.0, 100.0);
/// F10.7 daily and 81-day mean, sfu ([`F107_RANGE_SFU`]: the space age's record with a margin).
pub const F107_SFU: Range = Range::closed(F107_RANGE_SFU.0, F107_RANGE_SFU.1);
/// Daily Ap ([`AP_RANGE`]: the index's whole scale).
pub const AP: Range = Range::closed(AP_RANGE.0, AP_RANGE.1);
/// Ballistic coefficient, m^2/kg (a sheet of paper is about 10).
pub const CDA_PER_M: Range = Range::closed(0.0, 100.0);
/// Eccentricity: bound orbits.
pub const ECCENTRICITY: Range = Range::closed(0.0, 0.99);
/// Inclination, deg.
pub const INCLINATION_DEG: Range = Range::closed(0.0, 180.0);
/// Orbit angles, deg.
pub const ANGLE_DEG: Range = Range::closed(-360.0, 360.0);
/// Altitudes of the initial orbit, km (the perigee is checked against the tether's length).
pub const ORBIT_ALTITUDE_KM: Range = Range::above(0.0, 1e6);

/// Convert the two sections (each may be absent) for a system `sys` on the design orbit `orbit`, with
/// the tether's final length `l_end` (m): the environment (with the Earth's axis in the model's frame)
/// and the initial orbit if it is given. Errors name the key as written.
pub fn convert(
    env: Option<&EnvironmentSection>,
    initial: Option<&InitialOrbitSection>,
    orbit: &Orbit,
    sys: &SystemParams,
    l_end: f64,
) -> Result<(Environment, Option<KeplerOrbit>), ParamError> {
    let mu = orbit.mu();
    let r_e = orbit.earth().radius();
    let mut out = Environment::OFF;
    let mut kepler = None;
    let mut u0 = 0.0;
    let mut inc = 0.0;
    let mut node = 0.0;
    if let Some(io) = initial {
        let (a, e) = match (io.perigee_altitude_km, io.apogee_altitude_km, io.a_km, io.e) {
            (Some(hp), Some(ha), None, None) => {
                let hp = check(
                    "initial_orbit.perigee_altitude_km",
                    hp,
                    ORBIT_ALTITUDE_KM,
                    "above the surface",
                )?;
                let ha = check(
                    "initial_orbit.apogee_altitude_km",
                    ha,
                    Range::closed(hp, 1e6),
                    "at least the perigee altitude",
                )?;
                let (rp, ra) = (r_e + hp * 1e3, r_e + ha * 1e3);
                (0.5 * (rp + ra), (ra - rp) / (ra + rp))
            }
            (None, None, Some(a), Some(e)) => {
                let e = check("initial_orbit.e", e, ECCENTRICITY, "a bound orbit")?;
                let a = check(
                    "initial_orbit.a_km",
                    a,
                    Range::above(r_e * 1e-3, 1e7),
                    "above the Earth's radius",
                )?;
                (a * 1e3, e)
            }
            _ => {
                return Err(ParamError::new(
                    "initial_orbit",
                    0.0,
                    "give either perigee_altitude_km and apogee_altitude_km, or a_km and e",
                ))
            }
        };
        let rp = a * (1.0 - e);
        if rp - r_e <= l_end {
            return Err(ParamError::new(
                "initial_orbit.perigee_altitude_km",
                (rp - r_e) * 1e-3,
                format!(
                    "the perigee must be higher than the tether's length {} km",
                    crate::params::format_value(l_end * 1e-3)
                ),
            ));
        }
        inc = check(
            "initial_orbit.inclination_deg",
            io.inclination_deg,
            INCLINATION_DEG,
            "an inclination",
        )?
        .to_radians();
        node = check("initial_orbit.node_deg", io.node_deg, ANGLE_DEG, "an angle")?.to_radians();
        let w = check(
            "initial_orbit.perigee_argument_deg",
            io.perigee_argument_deg,
            ANGLE_DEG,
            "an angle",
        )?
        .to_radians();
        let nu = check(
            "initial_orbit.true_anomaly_deg",
            io.true_anomaly_deg,
            ANGLE_DEG,
            "an angle",
        )?
        .to_radians();
        u0 = w + nu;
        let mut k = KeplerOrbit::new(mu, a, e, nu);
        if e == 0.0 {
            // the circle's rate exactly as the circular orbit computes it
            k.mean_motion = (mu / a.powi(3)).sqrt();
        }
        kepler = Some(k);
    }
    out.pole = pole_in_orbit_frame(inc, u0);
    if let Some(s) = env {
        out.j2 = check("environment.J2", s.J2, J2_RANGE, "the Earth's is 1.08e-3")?;
        out.r_eq = check(
            "environment.J2_radius_km",
            s.J2_radius_km,
            RADIUS_KM,
            "a planet's radius",
        )? * 1e3;
        out.earth_rate = check(
            "environment.earth_rate_rad_per_s",
            s.earth_rate_rad_per_s,
            EARTH_RATE,
            "the Earth's is 7.29e-5",
        )?;
        let scale = check(
            "environment.density_scale",
            s.density_scale,
            DENSITY_SCALE,
            "solar activity changes the density by about ten",
        )?;
        let cd = check(
            "environment.tether_Cd",
            s.tether_Cd,
            CD,
            "a drag coefficient",
        )?;
        let dia = check(
            "environment.tether_diameter_mm",
            s.tether_diameter_mm,
            DIAMETER_MM,
            "a tether",
        )? * 1e-3;
        let b1 = check(
            "environment.body1_CdA_per_m_m2_per_kg",
            s.body1_CdA_per_m_m2_per_kg,
            CDA_PER_M,
            "a ballistic coefficient",
        )?;
        let b2 = check(
            "environment.body2_CdA_per_m_m2_per_kg",
            s.body2_CdA_per_m_m2_per_kg,
            CDA_PER_M,
            "a ballistic coefficient",
        )?;
        if s.atmosphere != AtmosphereName::Nrlmsise00 {
            for (key, v) in [
                ("environment.f107_sfu", s.f107_sfu),
                ("environment.f107a_sfu", s.f107a_sfu),
                ("environment.ap", s.ap),
            ] {
                if let Some(v) = v {
                    return Err(ParamError::new(
                        key,
                        v,
                        "applies only with environment.atmosphere = \"nrlmsise00\"",
                    ));
                }
            }
            if let Some(e) = &s.epoch_utc {
                return Err(ParamError::choice(
                    "environment.epoch_utc",
                    e.clone(),
                    "applies only with environment.atmosphere = \"nrlmsise00\"",
                ));
            }
        }
        out.atmosphere = match s.atmosphere {
            AtmosphereName::None => {
                for (key, v) in [
                    ("environment.tether_diameter_mm", s.tether_diameter_mm),
                    ("environment.body1_CdA_per_m_m2_per_kg", b1),
                    ("environment.body2_CdA_per_m_m2_per_kg", b2),
                ] {
                    if v != 0.0 {
                        return Err(ParamError::new(
                            key,
                            v,
                            "applies only with environment.atmosphere = \"exponential\" or \"nrlmsise00\"",
                        ));
                    }
                }
                Atmosphere::None
            }
            AtmosphereName::Exponential => Atmosphere::Exponential { scale },
            AtmosphereName::Nrlmsise00 => {
                if scale != 1.0 {
                    return Err(ParamError::new(
                        "environment.density_scale",
                        scale,
                        "applies only with environment.atmosphere = \"exponential\" (NRLMSISE-00's \
                         activity is set by f107_sfu, f107a_sfu and ap)",
                    ));
                }
                let need = |key: &str, v: Option<f64>| {
                    v.ok_or_else(|| {
                        ParamError::choice(
                            key,
                            "(not given)",
                            "is required with environment.atmosphere = \"nrlmsise00\"",
                        )
                    })
                };
                let f107 = check(
                    "environment.f107_sfu",
                    need("environment.f107_sfu", s.f107_sfu)?,
                    F107_SFU,
                    "the daily F10.7 of the space age, with a margin",
                )?;
                let f107a = check(
                    "environment.f107a_sfu",
                    need("environment.f107a_sfu", s.f107a_sfu)?,
                    F107_SFU,
                    "the 81-day mean F10.7",
                )?;
                let ap = check(
                    "environment.ap",
                    need("environment.ap", s.ap)?,
                    AP,
                    "the daily Ap index's scale",
                )?;
                let written = s.epoch_utc.as_deref().ok_or_else(|| {
                    ParamError::choice(
                        "environment.epoch_utc",
                        "(not given)",
                        "is required with environment.atmosphere = \"nrlmsise00\": the model needs the \
                         day of the year, the UT and the place of the chain (\"YYYY-MM-DDTHH:MM:SS\", UTC)",
                    )
                })?;
                let epoch = epoch_of("environment.epoch_utc", written)?;
                let evaluation = match s.msis_evaluation {
                    MsisEvaluationName::PerPoint => MsisEvaluation::PerPoint,
                    MsisEvaluationName::Profile => MsisEvaluation::Profile,
                };
                // the lowest the chain can go: the initial perigee (or the circular orbit) less the
                // tether's final length
                let r_low = kepler.map_or(orbit.radius(), |k: KeplerOrbit| k.a * (1.0 - k.e));
                let lowest = r_low - r_e - l_end;
                if lowest < MSIS_MIN_ALTITUDE {
                    return Err(ParamError::choice(
                        "environment.atmosphere",
                        "nrlmsise00",
                        format!(
                            "needs the chain above {} km (NRLMSISE-00 of the crate is checked from \
                             100 km up): its lowest point (perigee altitude less the tether's final \
                             length) is {} km",
                            crate::params::format_value(MSIS_MIN_ALTITUDE * 1e-3),
                            crate::params::format_value(lowest * 1e-3)
                        ),
                    ));
                }
                Atmosphere::Nrlmsise00(Msis::new(
                    SpaceWeather { f107, f107a, ap },
                    epoch,
                    inc,
                    node,
                    u0,
                    evaluation,
                )?)
            }
        };
        out.tether = (dia > 0.0 && cd > 0.0).then_some(TetherDrag { cd, diameter: dia });
        out.body_cda = [b1 * sys.m1_0(), b2 * sys.m2()];
    }
    Ok((out, kepler))
}
