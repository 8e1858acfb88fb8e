//! `[controller]` of a chain scenario: the sampled controller and brake actuator that fly the law (23)
//! (issue 15; core model in `control::sampled`). The section absent: the ideal, continuous law (the
//! paper's "ideal control"), today's results bit for bit.
//!
//! Every key has its unit in its name and a range ([`to_spec`]); an error names the key as written, the
//! value and the allowed range.

use super::limits::{check, Range, FORCE_N};
use crate::control::sampled::{Capstan, ControllerSpec};
use crate::params::ParamError;
use serde::Deserialize;

/// The most samples of one run: a sample restarts the integration, so a period too short for the run is
/// refused (measured: 4.2e5 samples of the law (24) paper case take 5 s on one core, so 1e7 samples are
/// about two minutes).
pub const MAX_SAMPLES: f64 = 1e7;
/// The longest delay, in samples (the queue of delayed commands).
pub const MAX_DELAY_SAMPLES: f64 = 1e4;
/// Encoder resolution, m per count: up to 100 m (a coarse counter; larger is a unit mistake).
pub const ENCODER_COUNT_M: Range = Range::closed(0.0, 100.0);
/// Standard deviation of the length noise, m.
pub const LENGTH_NOISE_M: Range = Range::closed(0.0, 1e4);
/// Bias of the length measurement, m.
pub const LENGTH_BIAS_M: Range = Range::closed(-1e4, 1e4);
/// Window of the rate's backward difference, samples.
pub const RATE_WINDOW_SAMPLES: Range = Range::closed(1.0, 1e4);
/// Speed coefficient of the passive floor, N s^2/m^2 (1e4: 10 kN at 1 m/s).
pub const FLOOR_PER_SPEED2: Range = Range::closed(0.0, 1e4);
/// Lag time constant of the actuator, s.
pub const LAG_S: Range = Range::closed(0.0, 1e4);
/// Slew-rate limit of the actuator, N/s.
pub const SLEW_N_PER_S: Range = Range::above(0.0, 1e8);

/// `[controller]` as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct ControllerSection {
    /// Sampling period T_s, s.
    pub sample_period_s: f64,
    /// Delay from a sample to the application of its command, s (default 0).
    #[serde(default)]
    pub delay_s: f64,
    /// Encoder resolution, m per count (default 0: no quantiser).
    #[serde(default)]
    pub encoder_count_m: f64,
    /// Standard deviation of the additive Gaussian length noise, m (default 0).
    #[serde(default)]
    pub length_noise_m: f64,
    /// Bias of the length measurement, m (default 0).
    #[serde(default)]
    pub length_bias_m: f64,
    /// Window of the rate's backward difference, samples (default 1).
    #[serde(default = "default_window")]
    pub rate_window_samples: u64,
    /// Seed of the noise generator (default 0).
    #[serde(default)]
    pub seed: u64,
    /// Passive floor of the brake at rest F_0, N (default: `chain.F_min_N`).
    #[serde(default)]
    pub brake_floor_N: Option<f64>,
    /// Speed coefficient k of the floor F_0 + k V^2, N s^2/m^2 (default 0).
    #[serde(default)]
    pub brake_floor_per_speed2_N_s2_per_m2: f64,
    /// Largest commanded brake force, N (default: none).
    #[serde(default)]
    pub brake_max_N: Option<f64>,
    /// Time constant of the actuator's first-order lag, s (default 0: none).
    #[serde(default)]
    pub brake_lag_s: f64,
    /// Slew-rate limit of the actuator, N/s (default: none).
    #[serde(default)]
    pub brake_slew_N_per_s: Option<f64>,
    /// Capstan brake: friction coefficient mu (dimensionless; with `capstan_input_tension_N`: the
    /// command is a wrap angle).
    #[serde(default)]
    pub capstan_mu: Option<f64>,
    /// Capstan brake: input (slack-side) tension F_in, N.
    #[serde(default)]
    pub capstan_input_tension_N: Option<f64>,
    /// Capstan brake: least wrap angle, rad (default 0).
    #[serde(default)]
    pub capstan_wrap_min_rad: Option<f64>,
    /// Capstan brake: largest wrap angle, rad (default 4 pi, two turns).
    #[serde(default)]
    pub capstan_wrap_max_rad: Option<f64>,
}

/// Capstan friction coefficient mu (dimensionless).
pub const CAPSTAN_MU: Range = Range::above(0.0, 2.0);
/// Capstan input tension, N.
pub const CAPSTAN_INPUT_N: Range = Range::above(0.0, 1e4);
/// Capstan wrap angle, rad (16 turns).
pub const CAPSTAN_WRAP_RAD: Range = Range::closed(0.0, 32.0 * std::f64::consts::PI);

fn capstan(c: &ControllerSection) -> Result<Option<Capstan>, ParamError> {
    let any = c.capstan_mu.is_some()
        || c.capstan_input_tension_N.is_some()
        || c.capstan_wrap_min_rad.is_some()
        || c.capstan_wrap_max_rad.is_some();
    if !any {
        return Ok(None);
    }
    let (Some(mu), Some(f_in)) = (c.capstan_mu, c.capstan_input_tension_N) else {
        let missing = if c.capstan_mu.is_none() {
            "controller.capstan_mu"
        } else {
            "controller.capstan_input_tension_N"
        };
        return Err(ParamError::choice(
            missing,
            "missing",
            "a capstan brake needs both controller.capstan_mu and controller.capstan_input_tension_N",
        ));
    };
    let mu = check(
        "controller.capstan_mu",
        mu,
        CAPSTAN_MU,
        "a friction coefficient",
    )?;
    let f_in = check(
        "controller.capstan_input_tension_N",
        f_in,
        CAPSTAN_INPUT_N,
        "the slack-side tension",
    )?;
    let lo = check(
        "controller.capstan_wrap_min_rad",
        c.capstan_wrap_min_rad.unwrap_or(0.0),
        CAPSTAN_WRAP_RAD,
        "a wrap angle (16 turns at most)",
    )?;
    let hi = check(
        "controller.capstan_wrap_max_rad",
        c.capstan_wrap_max_rad.unwrap_or(4.0 * std::f64::consts::PI),
        CAPSTAN_WRAP_RAD,
        "a wrap angle (16 turns at most)",
    )?;
    if hi < lo {
        return Err(ParamError::new(
            "controller.capstan_wrap_max_rad",
            hi,
            format!(
                "must be >= controller.capstan_wrap_min_rad = {}",
                crate::params::format_value(lo)
            ),
        ));
    }
    Ok(Some(Capstan {
        mu,
        f_in,
        theta_min: lo,
        theta_max: hi,
    }))
}

/// Refuse `[controller]` in a scenario that is not a chain scenario: only the chain model has the
/// mechanism a controller flies (the nominal model follows its program ideally), so the section would be
/// silently ignored.
pub fn check_kind(file: &super::schema::ScenarioFile) -> Result<(), String> {
    use super::schema::ScenarioKind;
    let kind = match file.kind {
        ScenarioKind::Chain => return Ok(()),
        ScenarioKind::Mission => "mission",
        ScenarioKind::Nominal => "nominal",
        ScenarioKind::VeCurves => "ve_curves",
    };
    if file.controller.is_some() && kind == "mission" {
        return Err(
            "[controller] is not available in a mission (kind = \"mission\"): its phases fly the \
             continuous law (23) (the sampled controller is not carried through phases yet); remove \
             [controller], or fly one phase as kind = \"chain\" with it"
                .to_string(),
        );
    }
    if file.controller.is_some() {
        return Err(format!(
            "[controller] is only for chain scenarios (kind = \"chain\"): this one is kind = \"{kind}\", \
             whose model follows its program ideally; remove [controller] or use kind = \"chain\" with a [chain] section"
        ));
    }
    Ok(())
}

fn default_window() -> u64 {
    1
}

/// Validate `[controller]` for a run of `t_run` seconds whose brake minimum is `f_min` (N,
/// `chain.F_min_N`, the default floor) and convert it to the core's [`ControllerSpec`] (SI).
pub fn to_spec(
    c: &ControllerSection,
    t_run: f64,
    f_min: f64,
) -> Result<ControllerSpec, ParamError> {
    let ts = check(
        "controller.sample_period_s",
        c.sample_period_s,
        Range::closed(t_run / MAX_SAMPLES, t_run),
        &format!(
            "at most {} samples over the run of stop.t_max_s + chain.t_extra_s = {} s, and at most the run",
            crate::params::format_value(MAX_SAMPLES),
            crate::params::format_value(t_run)
        ),
    )?;
    let delay = check(
        "controller.delay_s",
        c.delay_s,
        Range::closed(0.0, (MAX_DELAY_SAMPLES * ts).min(t_run)),
        "at most 1e4 sampling periods and at most the run",
    )?;
    let q = check(
        "controller.encoder_count_m",
        c.encoder_count_m,
        ENCODER_COUNT_M,
        "an encoder resolution; 0: no quantiser",
    )?;
    let noise = check(
        "controller.length_noise_m",
        c.length_noise_m,
        LENGTH_NOISE_M,
        "a standard deviation",
    )?;
    let bias = check(
        "controller.length_bias_m",
        c.length_bias_m,
        LENGTH_BIAS_M,
        "a length bias",
    )?;
    let window = check(
        "controller.rate_window_samples",
        c.rate_window_samples as f64,
        RATE_WINDOW_SAMPLES,
        "samples of the rate's difference",
    )? as usize;
    let floor = match c.brake_floor_N {
        Some(f) => check("controller.brake_floor_N", f, FORCE_N, "up to 10 kN")?,
        None => f_min,
    };
    let k = check(
        "controller.brake_floor_per_speed2_N_s2_per_m2",
        c.brake_floor_per_speed2_N_s2_per_m2,
        FLOOR_PER_SPEED2,
        "passive friction F_0 + k V^2",
    )?;
    let f_max = match c.brake_max_N {
        Some(f) => {
            let f = check(
                "controller.brake_max_N",
                f,
                Range::above(0.0, 1e4),
                "up to 10 kN",
            )?;
            if f < floor {
                return Err(ParamError::new(
                    "controller.brake_max_N",
                    f,
                    format!(
                        "must be >= the passive floor {} N (controller.brake_floor_N or chain.F_min_N)",
                        crate::params::format_value(floor)
                    ),
                ));
            }
            f
        }
        None => f64::INFINITY,
    };
    let lag = check(
        "controller.brake_lag_s",
        c.brake_lag_s,
        LAG_S,
        "an actuator time constant",
    )?;
    let slew = match c.brake_slew_N_per_s {
        Some(s) => check(
            "controller.brake_slew_N_per_s",
            s,
            SLEW_N_PER_S,
            "an actuator slew rate",
        )?,
        None => f64::INFINITY,
    };
    let spec = ControllerSpec {
        sample_period: ts,
        delay,
        encoder_count: q,
        length_noise: noise,
        length_bias: bias,
        rate_window: window,
        seed: c.seed,
        stream: 0,
        brake_floor: floor,
        brake_floor_per_speed2: k,
        brake_max: f_max,
        brake_lag: lag,
        brake_slew: slew,
        capstan: capstan(c)?,
    };
    spec.validate()?;
    Ok(spec)
}
