//! A chain scenario (`kind = "chain"`): the nominal part of the file (the program the mechanism follows)
//! and `[chain]`, `[monte_carlo]` -> a [`ChainCase`] of the core and the Monte Carlo settings, in SI.

use super::schema::{Distribution, LawSection, LinearAlgebraName, MethodName, VelocityRuleName};
use super::{pos, value_err, Scenario, ScenarioError};
use crate::chain::case::ChainCase;
use crate::chain::insertion::VelocityRule;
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
        let ve = value_err(&self.path);
        let nominal = self.nominal()?;
        let l_end = nominal.deployment.l_end;
        let c = self
            .file
            .chain
            .as_ref()
            .ok_or_else(|| self.missing("chain", "chain"))?;
        let segment = pos("chain.segment_km", c.segment_km).map_err(&ve)? * 1e3;
        if segment > l_end {
            return Err(ve(ParamError::new(
                "chain.segment_km",
                c.segment_km,
                format!("must be <= L_end = {} km", l_end * 1e-3),
            )));
        }
        let n_segments = (l_end / segment).round().max(1.0);
        let frac = pos("chain.first_min_fraction", c.first_min_fraction).map_err(&ve)?;
        if frac >= 1.0 {
            return Err(ve(ParamError::new(
                "chain.first_min_fraction",
                frac,
                "must be in (0, 1)",
            )));
        }
        let model = &nominal.deployment.model;
        let params = crate::chain::ChainParams::new(
            model.orbit.mu(),
            pos("chain.stiffness_N", c.stiffness_N).map_err(&ve)?,
            crate::params::non_negative("chain.damping_N_s", c.damping_N_s).map_err(&ve)?,
            pos("chain.m_i_kg", c.m_i_kg).map_err(&ve)?,
        )
        .map_err(&ve)?;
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
        for (k, v) in [
            ("chain.d_theta_deg", c.d_theta_deg),
            ("chain.d_beta_deg", c.d_beta_deg),
        ] {
            crate::params::finite(k, v).map_err(&ve)?;
        }
        let spec = ChainSpec {
            sys: model.sys,
            orbit: model.orbit,
            params,
            segment: l_end / n_segments,
            first_min: frac * l_end / n_segments,
            n_final: n_segments as usize + 1,
            rule,
            gains: (
                crate::params::non_negative("chain.p_l_N_per_m", c.p_l_N_per_m).map_err(&ve)?,
                crate::params::non_negative("chain.p_V_N_s_per_m", c.p_V_N_s_per_m).map_err(&ve)?,
            ),
            f_min: crate::params::non_negative("chain.F_min_N", c.F_min_N).map_err(&ve)?,
            method,
            rtol: c.rtol,
            t_end: nominal.deployment.spec.t_max,
            dt_out: pos("chain.dt_out_s", c.dt_out_s).map_err(&ve)?,
            points_every: c.points_every,
            pos_scale: 1e3,
            vel_scale: 1.0,
        };
        spec.validate(l_end).map_err(&ve)?;
        let initial = &nominal.deployment.initial;
        let separation = Separation {
            v0: initial.l_dot,
            l0: initial.l,
            d_theta: c.d_theta_deg.to_radians() + initial.theta,
            d_beta: c.d_beta_deg.to_radians() + initial.beta,
        };
        let t_extra = crate::params::non_negative("chain.t_extra_s", c.t_extra_s).map_err(&ve)?;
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
            },
            law_section: nominal.law_section,
            monte_carlo,
        })
    }
}
