//! Validated physical parameters: the system (m1^0, m2, rho), the Earth (K, R_E) and the circular orbit of
//! the centre of mass (H -> R_c, Omega).
//!
//! Every constructor checks its inputs and returns [`ParamError`] naming the field, the value and the
//! allowed range; nothing here panics on bad input. Units are SI throughout (kg, m, s); the scenario layer
//! converts km and degrees once, at the boundary.

use thiserror::Error;

/// A parameter outside its allowed range.
///
/// The message names the field (as the user wrote it, e.g. `m1_0`), the offending value and the range.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("invalid parameter `{field}` = {}: {allowed}", self.value_text())]
pub struct ParamError {
    /// Name of the field, in the crate's SI naming (`m1_0`, `m2`, `rho`, `mu`, `r_earth`, `altitude`, ...).
    pub field: String,
    /// The value that was rejected (SI units); NaN for a key whose value is not a number ([`Self::written`]).
    pub value: f64,
    /// The allowed range, in words.
    pub allowed: String,
    /// The value as written, for a key whose value is not a number (a kind, a name); None for numbers.
    pub written: Option<String>,
}

impl ParamError {
    /// Build an error for `field` with `value` and a description of the allowed range.
    pub fn new(field: impl Into<String>, value: f64, allowed: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            value,
            allowed: allowed.into(),
            written: None,
        }
    }

    /// Build an error for a key whose value is not a number (`written` as the file writes it, e.g. a
    /// `kind`), with what is allowed.
    pub fn choice(
        field: impl Into<String>,
        written: impl Into<String>,
        allowed: impl Into<String>,
    ) -> Self {
        Self {
            field: field.into(),
            value: f64::NAN,
            allowed: allowed.into(),
            written: Some(written.into()),
        }
    }

    /// The rejected value for messages: the text as written, or the number ([`format_value`]).
    pub fn value_text(&self) -> String {
        match &self.written {
            Some(w) => format!("\"{w}\""),
            None => format_value(self.value),
        }
    }
}

/// A number for messages: as Rust prints it when it is 0 or between 1e-4 and 1e7 in magnitude (`0.3`,
/// `30000`), in scientific notation otherwise (`1e300`, `1.5e-9`), so that a message never carries a
/// 300-digit number; non-finite values as `nan`, `inf`, `-inf`.
pub fn format_value(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}").to_lowercase();
    }
    let a = v.abs();
    if a == 0.0 || (1e-4..1e7).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Check that `value` is finite and strictly positive.
pub(crate) fn positive(field: &str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ParamError::new(field, value, "must be finite and > 0"))
    }
}

/// Check that `value` is finite and non-negative.
pub(crate) fn non_negative(field: &str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ParamError::new(field, value, "must be finite and >= 0"))
    }
}

/// Check that `value` is finite.
pub(crate) fn finite(field: &str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ParamError::new(field, value, "must be finite"))
    }
}

/// The two spacecraft and the tether.
///
/// Body 1 (initial mass `m1_0`, kg) carries the tether on board and releases it; body 2 (mass `m2`, kg) is
/// attached to the far end. The tether has linear density `rho` (kg/m). After a length `L` has been released,
/// body 1 has mass `m1 = m1_0 - rho L` and the total mass `M = m1_0 + m2` is constant (paper, text before
/// eq. 1 and eq. 2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SystemParams {
    m1_0: f64,
    m2: f64,
    rho: f64,
}

impl SystemParams {
    /// Validate and build: `m1_0 > 0` kg, `m2 > 0` kg, `rho >= 0` kg/m, all finite.
    pub fn new(m1_0: f64, m2: f64, rho: f64) -> Result<Self, ParamError> {
        Ok(Self {
            m1_0: positive("m1_0", m1_0)?,
            m2: positive("m2", m2)?,
            rho: non_negative("rho", rho)?,
        })
    }

    /// The paper's system: m1^0 = 20 kg, m2 = 10 kg, rho = 0.2 kg/km (paper, text of Fig. 2).
    pub fn paper() -> Self {
        Self {
            m1_0: 20.0,
            m2: 10.0,
            rho: 0.2e-3,
        }
    }

    /// Initial mass of body 1, kg.
    pub fn m1_0(&self) -> f64 {
        self.m1_0
    }
    /// Mass of body 2, kg.
    pub fn m2(&self) -> f64 {
        self.m2
    }
    /// Linear density of the tether, kg/m.
    pub fn rho(&self) -> f64 {
        self.rho
    }
    /// Total mass M = m1^0 + m2, kg (constant during deployment; eq. 2).
    pub fn total_mass(&self) -> f64 {
        self.m1_0 + self.m2
    }
    /// The same system with another linear density (for the weightless comparison `rho = 0`).
    pub fn with_rho(&self, rho: f64) -> Result<Self, ParamError> {
        Self::new(self.m1_0, self.m2, rho)
    }

    /// The largest length the tether on board could ever reach, `m1_0 / rho` (m); infinite for `rho = 0`.
    /// At this length body 1 would have no mass left.
    pub fn max_length(&self) -> f64 {
        if self.rho > 0.0 {
            self.m1_0 / self.rho
        } else {
            f64::INFINITY
        }
    }

    /// Check that a tether of length `length` (m, finite, >= 0) can be released: its mass `rho L` must be
    /// less than the mass on board, `m1_0`. `field` names the input in the error (e.g. `L_end`).
    pub fn check_length(&self, field: &str, length: f64) -> Result<f64, ParamError> {
        let length = non_negative(field, length)?;
        if self.rho * length >= self.m1_0 {
            return Err(ParamError::new(
                field,
                length,
                format!(
                    "a tether of this length weighs rho*L = {:.6} kg, not less than the mass on board m1_0 = {} kg; \
                     the length must be < m1_0/rho = {:.6} m",
                    self.rho * length,
                    self.m1_0,
                    self.max_length()
                ),
            ));
        }
        Ok(length)
    }
}

/// Earth's central gravity field: gravitational parameter `mu` (m^3/s^2, the paper's K) and the mean radius
/// `radius` (m) from which the altitude H is measured.
///
/// The paper states neither constant. The defaults are K = 398600.4418 km^3/s^2 (WGS-84 / EGM-96 value)
/// and R_E = 6371 km (IUGG mean radius); both can be overridden.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Earth {
    mu: f64,
    radius: f64,
}

impl Earth {
    /// Default gravitational parameter, m^3/s^2 (398600.4418 km^3/s^2).
    pub const DEFAULT_MU: f64 = 398_600.441_8e9;
    /// Default mean radius, m (6371 km).
    pub const DEFAULT_RADIUS: f64 = 6_371.0e3;

    /// Validate and build: `mu > 0` m^3/s^2, `radius > 0` m, both finite.
    pub fn new(mu: f64, radius: f64) -> Result<Self, ParamError> {
        Ok(Self {
            mu: positive("mu", mu)?,
            radius: positive("r_earth", radius)?,
        })
    }
    /// Gravitational parameter K, m^3/s^2.
    pub fn mu(&self) -> f64 {
        self.mu
    }
    /// Mean radius R_E, m.
    pub fn radius(&self) -> f64 {
        self.radius
    }
}

impl Default for Earth {
    fn default() -> Self {
        Self {
            mu: Self::DEFAULT_MU,
            radius: Self::DEFAULT_RADIUS,
        }
    }
}

/// The circular orbit of the system's centre of mass C: radius R_c = R_E + H (m) and angular rate
/// Omega = sqrt(K / R_c^3) (rad/s). The nominal model assumes R_c and Omega constant (text after eq. 6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    earth: Earth,
    altitude: f64,
    radius: f64,
    omega: f64,
}

impl Orbit {
    /// Validate and build from the altitude H (m, finite, > 0) above `earth`'s mean radius.
    pub fn circular(earth: Earth, altitude: f64) -> Result<Self, ParamError> {
        let altitude = positive("altitude", altitude)?;
        let radius = earth.radius + altitude;
        Ok(Self {
            earth,
            altitude,
            radius,
            omega: (earth.mu / radius.powi(3)).sqrt(),
        })
    }
    /// The paper's orbit: H = 1000 km with the default Earth.
    pub fn paper() -> Self {
        Self::circular(Earth::default(), 1.0e6).expect("constant paper orbit is valid")
    }
    /// The Earth model.
    pub fn earth(&self) -> Earth {
        self.earth
    }
    /// Gravitational parameter K, m^3/s^2.
    pub fn mu(&self) -> f64 {
        self.earth.mu
    }
    /// Altitude H, m.
    pub fn altitude(&self) -> f64 {
        self.altitude
    }
    /// Orbit radius R_c, m.
    pub fn radius(&self) -> f64 {
        self.radius
    }
    /// Orbital angular rate Omega, rad/s.
    pub fn omega(&self) -> f64 {
        self.omega
    }
    /// Orbital period 2 pi / Omega, s.
    pub fn period(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.omega
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orbit_radius_and_rate() {
        let o = Orbit::paper();
        assert_eq!(o.radius(), 7_371.0e3);
        // Omega = sqrt(mu / R^3); period of a 1000 km orbit is about 105 minutes.
        assert!((o.period() / 60.0 - 105.0).abs() < 1.0);
    }
}
