//! A chain scenario (`kind = "chain"`): the nominal part of the file (the program the mechanism follows)
//! and `[chain]`, `[monte_carlo]` -> a [`ChainCase`] of the core and the Monte Carlo settings, in SI.

use super::limits::*;
use super::schema::{
    ChainSection, Distribution, LawSection, LinearAlgebraName, MethodName, VelocityRuleName,
};
use super::{value_err, Scenario, ScenarioError};
use crate::chain::case::ChainCase;
use crate::chain::insertion::VelocityRule;
use crate::chain::rosenbrock::RosenbrockMethod;
use crate::chain::simulate::{ChainMethod, ChainSpec, Separation};
use crate::params::ParamError;
use crate::solver::{ImplicitMethod, LinearAlgebra};

/// A validated chain scenario.
#[derive(Clone)]
pub struct ChainScenario {
    /// The case: the nominal deployment, the chain settings (t_end is filled in from the program when it
    /// is run), the separation and the extra time after the program.
    pub case: ChainCase,
    /// The law section as written (for reports).
    pub law_section: LawSection,
    /// The Monte Carlo settings, if the file has a `[monte_carlo]` section.
    pub monte_carlo: Option<MonteCarloSpec>,
}

/// The Monte Carlo settings of a scenario (`[monte_carlo]`), validated; SI except the angles (deg).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonteCarloSpec {
    /// Number of runs.
    pub runs: usize,
    /// Seed of the generator.
    pub seed: u64,
    /// Distribution shape.
    pub spread: Distribution,
    /// Spread of the separation speed about the scenario's, m/s.
    pub v0_spread: f64,
    /// Spread of the in-plane direction error about the scenario's, deg.
    pub d_theta_spread_deg: f64,
    /// Spread of the out-of-plane direction error about the scenario's, deg.
    pub d_beta_spread_deg: f64,
}

impl MonteCarloSpec {
    /// Check the ranges (runs >= 1, spreads >= 0 and finite).
    pub fn validate(&self) -> Result<(), ParamError> {
        if self.runs == 0 {
            return Err(ParamError::new("monte_carlo.runs", 0.0, "must be >= 1"));
        }
        crate::params::non_negative("monte_carlo.V0_spread_m_per_s", self.v0_spread)?;
        crate::params::non_negative("monte_carlo.d_theta_spread_deg", self.d_theta_spread_deg)?;
        crate::params::non_negative("monte_carlo.d_beta_spread_deg", self.d_beta_spread_deg)?;
        Ok(())
    }
}

/// The core's integration method for a method name, with the Verlet method at `fraction` (or its
/// default) and the implicit methods with `linear` algebra.
pub fn chain_method(
    name: MethodName,
    linear: LinearAlgebraName,
    fraction: Option<f64>,
) -> ChainMethod {
    let la = match linear {
        LinearAlgebraName::Sparse => LinearAlgebra::Sparse,
        LinearAlgebraName::Dense => LinearAlgebra::Dense,
    };
    match name {
        MethodName::Tsit45 => ChainMethod::Explicit,
        MethodName::Esdirk34 => ChainMethod::Implicit(ImplicitMethod::Esdirk34, la),
        MethodName::TrBdf2 => ChainMethod::Implicit(ImplicitMethod::TrBdf2, la),
        MethodName::Bdf => ChainMethod::Implicit(ImplicitMethod::Bdf, la),
        MethodName::Verlet => ChainMethod::Verlet {
            fraction: fraction.unwrap_or(ChainMethod::VERLET_FRACTION),
        },
        MethodName::Rodas3 => ChainMethod::Rosenbrock {
            method: RosenbrockMethod::Rodas3,
            rtol: Some(ChainMethod::RODAS3_RTOL),
        },
        MethodName::Ros34pw2 => ChainMethod::Rosenbrock {
            method: RosenbrockMethod::Ros34Pw2,
            rtol: None,
        },
        MethodName::Rodas4 => ChainMethod::Rosenbrock {
            method: RosenbrockMethod::Rodas4,
            rtol: None,
        },
    }
}

/// Check a Verlet fraction (`key` as the user wrote it): in (0, 1).
pub fn check_verlet_fraction(key: &str, f: f64) -> Result<f64, ParamError> {
    if f > 0.0 && f < 1.0 {
        Ok(f)
    } else {
        Err(ParamError::new(
            key,
            f,
            "must be in (0, 1) (fraction of the stability limit h omega = 2)",
        ))
    }
}

impl Scenario {
    /// Validate a chain scenario (kind = "chain") and convert it to SI.
    pub fn chain(&self) -> Result<ChainScenario, ScenarioError> {
        self.chain_to(None)
    }

    /// [`Self::chain`], with the chain discretised for the length `l_chain` (m) instead of the law's
    /// L_end when given: a mission's longest length ([`super::mission`]).
    pub(crate) fn chain_to(&self, l_chain: Option<f64>) -> Result<ChainScenario, ScenarioError> {
        let ve = value_err(&self.path);
        let nominal = self.nominal()?;
        let l_end = l_chain.unwrap_or(nominal.deployment.l_end);
        let l_end_km = l_end * 1e-3;
        let c = self
            .file
            .chain
            .as_ref()
            .ok_or_else(|| self.missing("chain", "chain"))?;
        let min_seg_km = l_end_km / (MAX_POINTS - 1) as f64;
        check(
            "chain.segment_km",
            c.segment_km,
            Range::closed(min_seg_km, l_end_km),
            &format!("at most law.L_end_km and at most {} points", MAX_POINTS),
        )
        .map_err(&ve)?;
        let segment_in = c.segment_km * 1e3;
        let l0 = nominal.deployment.initial.l;
        if segment_in <= l0 {
            return Err(ve(ParamError::new(
                "chain.segment_km",
                c.segment_km,
                format!("must be longer than initial.L0_m = {l0} m (the first link starts at L0)"),
            )));
        }
        let n_segments = (l_end / segment_in).round().max(1.0);
        let frac = check(
            "chain.first_min_fraction",
            c.first_min_fraction,
            FIRST_MIN_FRACTION,
            "a fraction of the segment",
        )
        .map_err(&ve)?;
        let model = &nominal.deployment.model;
        let stiffness = check(
            "chain.stiffness_N",
            c.stiffness_N,
            STIFFNESS_N,
            "EA up to a 10 cm steel rod",
        )
        .map_err(&ve)?;
        let damping = check(
            "chain.damping_N_s",
            c.damping_N_s,
            DAMPING_N_S,
            "internal damping",
        )
        .map_err(&ve)?;
        let m_i = check("chain.m_i_kg", c.m_i_kg, M_I_KG, "up to 10 t").map_err(&ve)?;
        let (env, initial_orbit) = super::environment::convert(
            self.file.environment.as_ref(),
            self.file.initial_orbit.as_ref(),
            &model.orbit,
            &model.sys,
            l_end,
        )
        .map_err(&ve)?;
        let params = crate::chain::ChainParams::new(model.orbit.mu(), stiffness, damping, m_i)
            .map_err(&ve)?
            .with_environment(env);
        let rule = match c.velocity_rule {
            VelocityRuleName::Material => VelocityRule::Material,
            VelocityRuleName::Interpolated => VelocityRule::Interpolated,
        };
        if let Some(f) = c.verlet_fraction {
            if c.method != MethodName::Verlet {
                return Err(ve(ParamError::new(
                    "chain.verlet_fraction",
                    f,
                    "applies only to method = \"verlet\"",
                )));
            }
            check_verlet_fraction("chain.verlet_fraction", f).map_err(&ve)?;
        }
        let method = chain_method(c.method, c.linear_algebra, c.verlet_fraction);
        if matches!(method, ChainMethod::Verlet { .. }) && params.damping > 0.0 {
            return Err(ve(ParamError::new(
                "chain.damping_N_s",
                params.damping,
                "must be 0 with method = \"verlet\" (damped links: use an implicit method)",
            )));
        }
        if matches!(method, ChainMethod::Rosenbrock { .. }) && params.damping > 0.0 {
            return Err(ve(ParamError::new(
                "chain.damping_N_s",
                params.damping,
                "must be 0 with method = \"rodas3\", \"ros34pw2\" or \"rodas4\" (damped links: use \
                 esdirk34, tr_bdf2, bdf or tsit45)",
            )));
        }
        check_environment_method(&method, &env).map_err(&ve)?;
        for (k, v) in [
            ("chain.d_theta_deg", c.d_theta_deg),
            ("chain.d_beta_deg", c.d_beta_deg),
        ] {
            check(k, v, DIRECTION_ERROR_DEG, "a direction error").map_err(&ve)?;
        }
        let p_l = check(
            "chain.p_l_N_per_m",
            c.p_l_N_per_m,
            P_L_N_PER_M,
            "a feedback gain",
        )
        .map_err(&ve)?;
        let p_v = check(
            "chain.p_V_N_s_per_m",
            c.p_V_N_s_per_m,
            P_V_N_S_PER_M,
            "a feedback gain",
        )
        .map_err(&ve)?;
        let f_min = check("chain.F_min_N", c.F_min_N, FORCE_N, "up to 10 kN").map_err(&ve)?;
        let rtol = check("chain.rtol", c.rtol, RTOL, "relative tolerance").map_err(&ve)?;
        let t_extra = check(
            "chain.t_extra_s",
            c.t_extra_s,
            TIME_S,
            "at most 1e7 s after the program",
        )
        .map_err(&ve)?;
        let t_run = nominal.deployment.spec.t_max + t_extra;
        if t_run > MAX_RUN_S {
            return Err(ve(ParamError::new(
                "chain.t_extra_s",
                t_extra,
                format!(
                    "stop.t_max_s + chain.t_extra_s must be at most 1e7 s (the longest run), is {}",
                    crate::params::format_value(t_run)
                ),
            )));
        }
        let dt_out = check(
            "chain.dt_out_s",
            c.dt_out_s,
            Range::closed(t_run / MAX_ROWS, t_run),
            "at most 1e6 samples up to stop.t_max_s + chain.t_extra_s",
        )
        .map_err(&ve)?;
        let n_final = n_segments as usize + 1;
        if c.points_every > 0 {
            let rows = t_run / dt_out / c.points_every as f64 * n_final as f64;
            if rows > MAX_POINT_ROWS {
                return Err(ve(ParamError::new(
                    "chain.points_every",
                    c.points_every as f64,
                    format!(
                        "too small: the points table would have about {} rows (at most 1e7; 0 writes none)",
                        crate::params::format_value(rows.round())
                    ),
                )));
            }
        }
        let segment = l_end / n_segments;
        let spec = ChainSpec {
            sys: model.sys,
            orbit: model.orbit,
            params,
            segment,
            first_min: frac * segment,
            n_final,
            rule,
            gains: (p_l, p_v),
            f_min,
            method,
            rtol,
            t_end: nominal.deployment.spec.t_max,
            dt_out,
            points_every: c.points_every,
            pos_scale: 1e3,
            vel_scale: 1.0,
            initial_orbit,
        };
        spec.validate(l_end).map_err(&ve)?;
        check_step_budget(c, &spec, t_run).map_err(&ve)?;
        let controller = match &self.file.controller {
            None => None,
            Some(cs) => Some(super::controller::to_spec(cs, t_run, f_min).map_err(&ve)?),
        };
        let initial = &nominal.deployment.initial;
        let separation = Separation {
            v0: initial.l_dot,
            l0: initial.l,
            d_theta: c.d_theta_deg.to_radians() + initial.theta,
            d_beta: c.d_beta_deg.to_radians() + initial.beta,
        };
        let monte_carlo = match &self.file.monte_carlo {
            None => None,
            Some(m) => {
                let spec = MonteCarloSpec {
                    runs: m.runs,
                    seed: m.seed,
                    spread: m.distribution,
                    v0_spread: m.V0_spread_m_per_s,
                    d_theta_spread_deg: m.d_theta_spread_deg,
                    d_beta_spread_deg: m.d_beta_spread_deg,
                };
                spec.validate().map_err(&ve)?;
                Some(spec)
            }
        };
        Ok(ChainScenario {
            case: ChainCase {
                deployment: nominal.deployment,
                spec,
                separation,
                t_extra,
                controller,
            },
            law_section: nominal.law_section,
            monte_carlo,
        })
    }
}

/// The methods that cannot fly the environment's forces refuse them, naming the key: Verlet refuses
/// drag (velocity-dependent, like the damping), the Rosenbrock methods J2 and drag (their exact
/// Jacobian is the central field's; `chain::rosenbrock`).
fn check_environment_method(
    method: &ChainMethod,
    env: &crate::chain::environment::Environment,
) -> Result<(), ParamError> {
    let drag_key = || {
        ParamError::new(
            "environment.atmosphere",
            1.0,
            "must be \"none\" with method = \"verlet\", \"rodas3\", \"ros34pw2\" or \"rodas4\" (drag \
             depends on the velocities: use tsit45, esdirk34, tr_bdf2 or bdf)",
        )
    };
    match method {
        ChainMethod::Verlet { .. } if env.has_drag() => Err(drag_key()),
        ChainMethod::Rosenbrock { .. } if env.has_j2() => Err(ParamError::new(
            "environment.J2",
            env.j2,
            "must be 0 with method = \"rodas3\", \"ros34pw2\" or \"rodas4\" (their exact Jacobian is the \
             central field's: use tsit45, esdirk34, tr_bdf2, bdf or verlet)",
        )),
        ChainMethod::Rosenbrock { .. } if env.has_drag() => Err(drag_key()),
        _ => Ok(()),
    }
}

/// A fast mode of a chain: its rate (rad/s, or 1/s for a real mode), what it is, and the scenario key
/// that sets it most directly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    /// Rate, rad/s or 1/s.
    pub rate: f64,
    /// What the mode is, in words, with the other keys it depends on.
    pub what: &'static str,
    /// The key that sets it.
    pub key: &'static str,
}

/// The fastest modes of a chain: the reel's real mode p_V / m_i; the short first link after an insertion,
/// between the mechanism (m_i) and the new point (rho segment), omega^2 = c / first_min (1/m_i +
/// 1/(rho segment)); the top axial mode of the formed sections, 2 sqrt(c / rho) / segment; the damping of
/// the first link, damping / (first_min rho segment). `validation/CHAIN.md` ("what bounds Tsit45's step")
/// measured the first three.
pub fn fastest_modes(spec: &ChainSpec) -> Vec<Mode> {
    let p = &spec.params;
    let rho = spec.sys.rho();
    let m_pt = (rho * spec.segment).max(1e-300);
    let mut modes = vec![
        Mode {
            rate: spec.gains.1 / p.m_i,
            what: "the reel's mode p_V / m_i (chain.p_V_N_s_per_m, chain.m_i_kg)",
            key: "chain.p_V_N_s_per_m",
        },
        Mode {
            rate: (p.stiffness / spec.first_min * (1.0 / p.m_i + 1.0 / m_pt)).sqrt(),
            what: "the first link after an insertion (chain.stiffness_N, chain.first_min_fraction, chain.m_i_kg, chain.segment_km)",
            key: "chain.stiffness_N",
        },
        Mode {
            rate: p.damping / (spec.first_min * m_pt),
            what: "the damping of the first link (chain.damping_N_s)",
            key: "chain.damping_N_s",
        },
    ];
    if rho > 0.0 {
        modes.push(Mode {
            rate: 2.0 * (p.stiffness / rho).sqrt() / spec.segment,
            what: "the top axial mode of the sections (chain.stiffness_N, chain.segment_km)",
            key: "chain.stiffness_N",
        });
    }
    modes
}

/// Estimated steps of an explicit integration over `t_run` s, with the fastest mode: t_run omega_max / 1.7
/// for Tsit45 (it runs at h omega = 1.6-1.8 on the chain, `validation/CHAIN.md`), t_run omega_max /
/// (2 fraction) for Verlet; None for the implicit methods, which the fastest mode does not bound.
pub fn estimated_steps(spec: &ChainSpec, t_run: f64) -> Option<(f64, Mode)> {
    let fastest = fastest_modes(spec)
        .into_iter()
        .fold(None::<Mode>, |a, m| match a {
            Some(a) if m.rate.is_nan() || m.rate <= a.rate => Some(a),
            _ => Some(m),
        })?;
    let per = match spec.method {
        ChainMethod::Explicit => 1.7,
        ChainMethod::Verlet { fraction } => 2.0 * fraction,
        _ => return None,
    };
    Some((t_run * fastest.rate / per, fastest))
}

fn check_step_budget(c: &ChainSection, spec: &ChainSpec, t_run: f64) -> Result<(), ParamError> {
    if let Some((steps, m)) = estimated_steps(spec, t_run) {
        if steps.is_nan() || steps > MAX_STEPS {
            let value = match m.key {
                "chain.p_V_N_s_per_m" => c.p_V_N_s_per_m,
                "chain.damping_N_s" => c.damping_N_s,
                _ => c.stiffness_N,
            };
            return Err(ParamError::new(
                m.key,
                value,
                format!(
                    "{} is {} 1/s, so the explicit method would need about {steps:.1e} steps over {} s (the budget \
                     is {}): check the units of these keys, or use an implicit method (chain.method = \"esdirk34\")",
                    m.what,
                    crate::params::format_value(m.rate),
                    crate::params::format_value(t_run),
                    crate::params::format_value(MAX_STEPS)
                ),
            ));
        }
    }
    Ok(())
}
