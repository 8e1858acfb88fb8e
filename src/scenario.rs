//! Scenario files (TOML, units in the keys) -> validated parameters, laws, initial state, stop condition.
//!
//! Every key carries its unit (`m1_kg`, `rho_kg_per_km`, `altitude_km`, `F_min_N`, `theta0_deg`, ...) and is
//! converted to SI once, here. Unknown keys are rejected; every value is validated and an error names the
//! key (as `section.key`), the value and the allowed range.
//!
//! A scenario may carry the paper's reported values (`[[paper]]`), each with its source, a tolerance and
//! the reason for that tolerance; [`crate::cases`] computes our value of each and [`crate::report`] puts
//! them side by side.

use crate::control::laws::{Law24, Relay27, TensionLaw};
use crate::control::program::{ProgramSpec, StopCondition};
use crate::nominal::{NominalModel, NominalState};
use crate::params::{Earth, Orbit, ParamError, SystemParams};
use serde::Deserialize;
use std::path::Path;
use thiserror::Error;

/// An error in a scenario file, naming the key.
#[derive(Debug, Clone, Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario `{path}`: {reason}")]
    Read {
        /// Path.
        path: String,
        /// OS error.
        reason: String,
    },
    /// TOML syntax, unknown key, missing field or wrong type (the parser's message names the key).
    #[error("scenario `{path}`: {message}")]
    Parse {
        /// Path.
        path: String,
        /// The parser's message.
        message: String,
    },
    /// A value outside its allowed range.
    #[error("scenario `{path}`: {source}")]
    Value {
        /// Path.
        path: String,
        /// Which key and why.
        #[source]
        source: ParamError,
    },
}

fn default_altitude() -> f64 {
    1000.0
}
fn default_mu() -> f64 {
    Earth::DEFAULT_MU * 1e-9
}
fn default_radius() -> f64 {
    Earth::DEFAULT_RADIUS * 1e-3
}
fn default_rtol() -> f64 {
    1e-10
}
fn default_dt() -> f64 {
    10.0
}
fn default_l0() -> f64 {
    0.01
}

/// `[system]`: the spacecraft and the tether.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct SystemSection {
    /// Initial mass of body 1 (releases the tether), kg.
    pub m1_kg: f64,
    /// Mass of body 2, kg.
    pub m2_kg: f64,
    /// Linear density of the tether, kg/km.
    pub rho_kg_per_km: f64,
}

/// `[orbit]`: the circular orbit of the centre of mass and the Earth model.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrbitSection {
    /// Altitude H above the mean radius, km (default 1000).
    #[serde(default = "default_altitude")]
    pub altitude_km: f64,
    /// Gravitational parameter K, km^3/s^2 (default 398600.4418).
    #[serde(default = "default_mu")]
    pub mu_km3_per_s2: f64,
    /// Earth radius R_E, km (default 6371).
    #[serde(default = "default_radius")]
    pub earth_radius_km: f64,
}

impl Default for OrbitSection {
    fn default() -> Self {
        Self {
            altitude_km: default_altitude(),
            mu_km3_per_s2: default_mu(),
            earth_radius_km: default_radius(),
        }
    }
}

/// `[initial]`: the state just after separation.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct InitialSection {
    /// Separation rate L'(0), m/s.
    pub V0_m_per_s: f64,
    /// Length at which the integration starts, m (default 0.01). L = 0 is singular in theta''; the program
    /// starts at t0 = L0 / V0, the time the separation takes to reach L0 (see `validation/NOMINAL.md`).
    #[serde(default = "default_l0")]
    pub L0_m: f64,
    /// In-plane angle theta(0), deg (default 0: along the local vertical).
    #[serde(default)]
    pub theta0_deg: f64,
    /// Out-of-plane angle beta(0), deg (default 0).
    #[serde(default)]
    pub beta0_deg: f64,
    /// theta'(0), deg/s (default 0).
    #[serde(default)]
    pub theta_dot0_deg_per_s: f64,
    /// beta'(0), deg/s (default 0).
    #[serde(default)]
    pub beta_dot0_deg_per_s: f64,
}

/// `[law]`: the tension law.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", deny_unknown_fields)]
#[allow(non_snake_case)]
pub enum LawSection {
    /// Law (24) with the limits (26) and the rate limits (25) checked.
    #[serde(rename = "law24")]
    Law24 {
        /// Gain a.
        a: f64,
        /// Gain b.
        b: f64,
        /// End length, km.
        L_end_km: f64,
        /// Lower limit F_min of (26), N (optional).
        F_min_N: Option<f64>,
        /// Upper limit F_max of (26), N (optional).
        F_max_N: Option<f64>,
        /// Lower rate limit V_min of (25), m/s (optional; checked and reported, not enforced).
        V_min_m_per_s: Option<f64>,
        /// Upper rate limit V_max of (25), m/s (optional; checked and reported).
        V_max_m_per_s: Option<f64>,
    },
    /// Relay law (27).
    #[serde(rename = "relay27")]
    Relay27 {
        /// Tension before t_n, N.
        F_min_N: f64,
        /// Tension from t_n on, N.
        F_max_N: f64,
        /// Switching time t_n, s after separation.
        t_n_s: f64,
        /// Target end length, km (for the report; the relay law itself does not use it).
        L_end_km: f64,
    },
}

/// `[stop]`: when the deployment ends.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", deny_unknown_fields)]
#[allow(non_snake_case)]
pub enum StopSection {
    /// At `t_max_s`.
    #[serde(rename = "time")]
    Time {
        /// End time, s.
        t_max_s: f64,
    },
    /// When |L - L_end| <= delta_l and |V| <= delta_V.
    #[serde(rename = "length_and_rate")]
    LengthAndRate {
        /// Length tolerance, m.
        delta_l_m: f64,
        /// Rate tolerance, m/s.
        delta_V_m_per_s: f64,
        /// Latest end time, s.
        t_max_s: f64,
    },
    /// When V returns to zero.
    #[serde(rename = "rate_zero")]
    RateZero {
        /// Latest end time, s.
        t_max_s: f64,
    },
}

/// `[solver]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSection {
    /// Relative tolerance (default 1e-10).
    #[serde(default = "default_rtol")]
    pub rtol: f64,
}

impl Default for SolverSection {
    fn default() -> Self {
        Self {
            rtol: default_rtol(),
        }
    }
}

/// `[output]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSection {
    /// Interval of the CSV time series, s (default 10); switch instants are added.
    #[serde(default = "default_dt")]
    pub dt_s: f64,
}

impl Default for OutputSection {
    fn default() -> Self {
        Self { dt_s: default_dt() }
    }
}

/// Which v_e the comparison's law (24) uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ComparisonLaw {
    /// Its own v_e (the designer of the comparison model uses that model consistently).
    OwnVe,
    /// The main system's v_e: the same F_n(L, V) as the main run.
    SameForce,
}

/// `[comparison]`: a second run of the same law on a modified system (the paper's weightless tether).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComparisonSection {
    /// Linear density of the comparison's tether, kg/km (the paper: 0).
    pub rho_kg_per_km: f64,
    /// For law (24): whose v_e the law uses (default `own_ve`). The relay law is a time program and is
    /// the same in both runs.
    #[serde(default = "default_cmp_law")]
    pub law: ComparisonLaw,
}

fn default_cmp_law() -> ComparisonLaw {
    ComparisonLaw::OwnVe
}

/// One value the paper reports, with its source and the tolerance of the comparison.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperValue {
    /// Name of the quantity, one of [`crate::cases::QUANTITIES`].
    pub quantity: String,
    /// The paper's value, in `unit`.
    pub value: f64,
    /// Unit, as text.
    pub unit: String,
    /// Where the paper says it (figure, section, quotation).
    pub source: String,
    /// Tolerance of the comparison, in `unit`.
    pub tolerance: f64,
    /// Why that tolerance.
    pub reason: String,
    /// ERRATA or discrepancy entry that explains a difference, if any.
    #[serde(default)]
    pub discrepancy: Option<String>,
    /// For a bound rather than a value: "at_most" (ours <= value + tolerance) or "at_least"
    /// (ours >= value - tolerance); absent: |ours - value| <= tolerance.
    #[serde(default)]
    pub bound: Option<String>,
}

/// A curve of Fig. 3 (v_e / m2 versus L).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VeCurve {
    /// Legend label.
    pub label: String,
    /// `full`: v_e of eq. (19) for the given masses; `massive_base`: m2 + rho L / 2 (refs. [2, 5]);
    /// `weightless_massive_base`: m2.
    pub model: VeModel,
    /// Initial mass of body 1, kg (for `full`).
    pub m1_kg: Option<f64>,
}

/// Models of v_e compared in Fig. 3.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VeModel {
    /// Eq. (19).
    Full,
    /// m1^0 >> m2: v_e = m2 + rho L / 2 (refs. [2, 5]).
    MassiveBase,
    /// rho -> 0 and m2/m1^0 -> 0: v_e = m2 (refs. [1, 4]).
    WeightlessMassiveBase,
}

/// `[fig3]`: the v_e comparison (a scenario with `kind = "ve_curves"`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct VeCurvesSection {
    /// Largest length, km.
    pub L_max_km: f64,
    /// The curves.
    pub curve: Vec<VeCurve>,
}

/// What a scenario computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ScenarioKind {
    /// A nominal program (3-DOF model under a law).
    Nominal,
    /// The v_e curves of Fig. 3.
    VeCurves,
    /// The distributed (chain) model driven by the nominal program of the same file.
    Chain,
}

fn default_first_min() -> f64 {
    0.01
}
fn default_points_every() -> usize {
    10
}

fn default_chain_rtol() -> f64 {
    1e-7
}
fn default_chain_dt() -> f64 {
    20.0
}

/// `[chain]`: the distributed model (eqs. 28-30) and the mechanism (29) with feedback (23).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct ChainSection {
    /// Rest length of a formed section, km (L_end / (n - 1)).
    pub segment_km: f64,
    /// Stiffness c = EA, N.
    pub stiffness_N: f64,
    /// Inertia of the mechanism m_i, kg.
    pub m_i_kg: f64,
    /// Feedback gain p_l, N/m.
    pub p_l_N_per_m: f64,
    /// Feedback gain p_V, N s/m.
    pub p_V_N_s_per_m: f64,
    /// The brake's minimum force, N (default 0; the paper's "minimum control force" is 0.02 N).
    #[serde(default)]
    pub F_min_N: f64,
    /// Internal damping of the links, N s (default 0: the paper has none).
    #[serde(default)]
    pub damping_N_s: f64,
    /// First link's rest length after an insertion, as a fraction of the segment (default 0.01).
    #[serde(default = "default_first_min")]
    pub first_min_fraction: f64,
    /// Velocity rule of new points: "material" (default) or "interpolated".
    #[serde(default)]
    pub velocity_rule: Option<String>,
    /// Integration method: the explicit "tsit45" (default, chosen on the work-precision study), the
    /// implicit "esdirk34", "tr_bdf2", "bdf", or "verlet" (velocity Verlet, `chain::verlet`).
    #[serde(default)]
    pub method: Option<String>,
    /// Fraction of the Verlet method's stability limit, in (0, 1) (default 0.5; only with
    /// method = "verlet", which ignores `rtol`).
    #[serde(default)]
    pub verlet_fraction: Option<f64>,
    /// Linear algebra of the implicit method: "sparse" (default) or "dense".
    #[serde(default)]
    pub linear_algebra: Option<String>,
    /// Relative tolerance (default 1e-7).
    #[serde(default = "default_chain_rtol")]
    pub rtol: f64,
    /// Output interval, s (default 20).
    #[serde(default = "default_chain_dt")]
    pub dt_out_s: f64,
    /// Every how many output intervals the positions of all points are written (default 10; 0: never).
    #[serde(default = "default_points_every")]
    pub points_every: usize,
    /// Separation direction error in the orbital plane, deg (default 0).
    #[serde(default)]
    pub d_theta_deg: f64,
    /// Separation direction error out of the plane, deg (default 0).
    #[serde(default)]
    pub d_beta_deg: f64,
    /// Extra time after the nominal program's end, s (default 0).
    #[serde(default)]
    pub t_extra_s: f64,
}

/// `[monte_carlo]`: separation errors drawn about the scenario's separation (speed `[initial]`, angles
/// `[chain]`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct MonteCarloSection {
    /// Number of runs.
    pub runs: usize,
    /// Seed of the generator.
    pub seed: u64,
    /// "normal" (spreads are standard deviations) or "uniform" (spreads are half-widths).
    pub distribution: String,
    /// Spread of the separation speed, m/s.
    pub V0_spread_m_per_s: f64,
    /// Spread of the in-plane direction error, deg.
    pub d_theta_spread_deg: f64,
    /// Spread of the out-of-plane direction error, deg.
    pub d_beta_spread_deg: f64,
}

/// A scenario file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Title for reports and figures.
    pub title: String,
    /// What the scenario computes.
    pub kind: ScenarioKind,
    /// Longer description.
    #[serde(default)]
    pub description: String,
    /// `[system]`.
    pub system: SystemSection,
    /// `[orbit]`.
    #[serde(default)]
    pub orbit: OrbitSection,
    /// `[initial]` (nominal scenarios).
    pub initial: Option<InitialSection>,
    /// `[law]` (nominal scenarios).
    pub law: Option<LawSection>,
    /// `[stop]` (nominal scenarios).
    pub stop: Option<StopSection>,
    /// `[solver]`.
    #[serde(default)]
    pub solver: SolverSection,
    /// `[output]`.
    #[serde(default)]
    pub output: OutputSection,
    /// `[comparison]`.
    pub comparison: Option<ComparisonSection>,
    /// `[fig3]` (ve_curves scenarios).
    pub fig3: Option<VeCurvesSection>,
    /// `[chain]` (chain scenarios).
    pub chain: Option<ChainSection>,
    /// `[monte_carlo]` (chain scenarios): distributions of the separation errors.
    pub monte_carlo: Option<MonteCarloSection>,
    /// The paper's values.
    #[serde(default)]
    pub paper: Vec<PaperValue>,
}

/// A validated nominal scenario, in SI.
pub struct NominalScenario {
    /// The model.
    pub model: NominalModel,
    /// The law.
    pub law: Box<dyn TensionLaw>,
    /// The law section as written (for reports).
    pub law_section: LawSection,
    /// Initial state at `spec.t0`.
    pub initial: NominalState,
    /// Program settings.
    pub spec: ProgramSpec,
    /// End length the deployment aims at, m.
    pub l_end: f64,
    /// Rate limits (25), m/s, if given.
    pub rate_limits: (Option<f64>, Option<f64>),
    /// Output interval, s.
    pub dt_out: f64,
    /// The comparison run, if any: model and law.
    pub comparison: Option<(NominalModel, Box<dyn TensionLaw>, ComparisonSection)>,
}

/// A loaded scenario.
pub struct Scenario {
    /// File stem (used for output names).
    pub name: String,
    /// Path as given.
    pub path: String,
    /// The file's contents, parsed.
    pub file: ScenarioFile,
}

fn value_err(path: &str) -> impl Fn(ParamError) -> ScenarioError + '_ {
    move |source| ScenarioError::Value {
        path: path.to_string(),
        source,
    }
}

fn pos(key: &str, v: f64) -> Result<f64, ParamError> {
    crate::params::positive(key, v)
}

impl Scenario {
    /// Read and parse a scenario file (no validation of values yet).
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Read {
            path: p.clone(),
            reason: e.to_string(),
        })?;
        Self::parse(&p, &text)
    }

    /// Parse scenario text; `path` is used for messages and the name.
    pub fn parse(path: &str, text: &str) -> Result<Self, ScenarioError> {
        let file: ScenarioFile = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            path: path.to_string(),
            message: e.to_string(),
        })?;
        let name = Path::new(path).file_stem().map_or_else(
            || "scenario".to_string(),
            |s| s.to_string_lossy().into_owned(),
        );
        let sc = Self {
            name,
            path: path.to_string(),
            file,
        };
        sc.check_paper_values()?;
        Ok(sc)
    }

    fn check_paper_values(&self) -> Result<(), ScenarioError> {
        for (i, pv) in self.file.paper.iter().enumerate() {
            let known = if self.file.kind == ScenarioKind::Chain {
                crate::cases::CHAIN_QUANTITIES
            } else {
                crate::cases::QUANTITIES
            };
            if !known.iter().any(|(q, _)| *q == pv.quantity) {
                return Err(ScenarioError::Parse {
                    path: self.path.clone(),
                    message: format!(
                        "paper[{i}].quantity = `{}` is not a known quantity; known: {}",
                        pv.quantity,
                        known.iter().map(|(q, _)| *q).collect::<Vec<_>>().join(", ")
                    ),
                });
            }
            if let Some(b) = &pv.bound {
                if b != "at_most" && b != "at_least" {
                    return Err(ScenarioError::Parse {
                        path: self.path.clone(),
                        message: format!(
                            "paper[{i}].bound = `{b}`: expected \"at_most\" or \"at_least\""
                        ),
                    });
                }
            }
            let key = format!("paper[{i}].tolerance");
            crate::params::non_negative(&key, pv.tolerance).map_err(value_err(&self.path))?;
            crate::params::finite(&format!("paper[{i}].value"), pv.value)
                .map_err(value_err(&self.path))?;
        }
        Ok(())
    }

    /// The system of `[system]`, validated.
    pub fn system(&self) -> Result<SystemParams, ScenarioError> {
        let s = &self.file.system;
        let ve = value_err(&self.path);
        pos("system.m1_kg", s.m1_kg).map_err(&ve)?;
        pos("system.m2_kg", s.m2_kg).map_err(&ve)?;
        crate::params::non_negative("system.rho_kg_per_km", s.rho_kg_per_km).map_err(&ve)?;
        SystemParams::new(s.m1_kg, s.m2_kg, s.rho_kg_per_km * 1e-3).map_err(ve)
    }

    /// The orbit of `[orbit]`, validated.
    pub fn orbit(&self) -> Result<Orbit, ScenarioError> {
        let o = &self.file.orbit;
        let ve = value_err(&self.path);
        pos("orbit.mu_km3_per_s2", o.mu_km3_per_s2).map_err(&ve)?;
        pos("orbit.earth_radius_km", o.earth_radius_km).map_err(&ve)?;
        pos("orbit.altitude_km", o.altitude_km).map_err(&ve)?;
        let earth = Earth::new(o.mu_km3_per_s2 * 1e9, o.earth_radius_km * 1e3).map_err(&ve)?;
        Orbit::circular(earth, o.altitude_km * 1e3).map_err(ve)
    }

    fn missing(&self, section: &str) -> ScenarioError {
        ScenarioError::Parse {
            path: self.path.clone(),
            message: format!(
                "missing section `[{section}]`, required when kind = \"nominal\" or \"chain\""
            ),
        }
    }

    /// Validate a nominal scenario and convert it to SI.
    pub fn nominal(&self) -> Result<NominalScenario, ScenarioError> {
        let ve = value_err(&self.path);
        let sys = self.system()?;
        let orbit = self.orbit()?;
        let model = NominalModel::new(sys, orbit);
        let init = self
            .file
            .initial
            .as_ref()
            .ok_or_else(|| self.missing("initial"))?;
        let law_s = self.file.law.clone().ok_or_else(|| self.missing("law"))?;
        let stop_s = self
            .file
            .stop
            .as_ref()
            .ok_or_else(|| self.missing("stop"))?;
        let v0 = pos("initial.V0_m_per_s", init.V0_m_per_s).map_err(&ve)?;
        let l0 = pos("initial.L0_m", init.L0_m).map_err(&ve)?;
        for (k, v) in [
            ("initial.theta0_deg", init.theta0_deg),
            ("initial.beta0_deg", init.beta0_deg),
            ("initial.theta_dot0_deg_per_s", init.theta_dot0_deg_per_s),
            ("initial.beta_dot0_deg_per_s", init.beta_dot0_deg_per_s),
        ] {
            crate::params::finite(k, v).map_err(&ve)?;
        }
        if init.theta0_deg.abs() >= 89.0 {
            return Err(ve(ParamError::new(
                "initial.theta0_deg",
                init.theta0_deg,
                "must be within (-89, 89) deg",
            )));
        }
        let initial = NominalState {
            l: l0,
            l_dot: v0,
            theta: init.theta0_deg.to_radians(),
            theta_dot: init.theta_dot0_deg_per_s.to_radians(),
            beta: init.beta0_deg.to_radians(),
            beta_dot: init.beta_dot0_deg_per_s.to_radians(),
        };
        let rtol = self.file.solver.rtol;
        if !(1e-14..=1e-3).contains(&rtol) {
            return Err(ve(ParamError::new(
                "solver.rtol",
                rtol,
                "must be in [1e-14, 1e-3]",
            )));
        }
        let dt_out = pos("output.dt_s", self.file.output.dt_s).map_err(&ve)?;
        let (law, l_end, rate_limits): (Box<dyn TensionLaw>, f64, _) = match &law_s {
            LawSection::Law24 {
                a,
                b,
                L_end_km,
                F_min_N,
                F_max_N,
                V_min_m_per_s,
                V_max_m_per_s,
            } => {
                let l_end = pos("law.L_end_km", *L_end_km).map_err(&ve)? * 1e3;
                sys.check_length("law.L_end_km", l_end).map_err(&ve)?;
                for (k, v) in [
                    ("law.V_min_m_per_s", V_min_m_per_s),
                    ("law.V_max_m_per_s", V_max_m_per_s),
                ] {
                    if let Some(v) = v {
                        pos(k, *v).map_err(&ve)?;
                    }
                }
                let law = Law24::new(*a, *b, l_end, orbit.omega(), sys, *F_min_N, *F_max_N)
                    .map_err(&ve)?;
                (Box::new(law), l_end, (*V_min_m_per_s, *V_max_m_per_s))
            }
            LawSection::Relay27 {
                F_min_N,
                F_max_N,
                t_n_s,
                L_end_km,
            } => {
                let l_end = pos("law.L_end_km", *L_end_km).map_err(&ve)? * 1e3;
                sys.check_length("law.L_end_km", l_end).map_err(&ve)?;
                (
                    Box::new(Relay27::new(*F_min_N, *F_max_N, *t_n_s).map_err(&ve)?),
                    l_end,
                    (None, None),
                )
            }
        };
        let t0 = l0 / v0;
        let (stop, t_max) = match *stop_s {
            StopSection::Time { t_max_s } => (StopCondition::Time, t_max_s),
            StopSection::LengthAndRate {
                delta_l_m,
                delta_V_m_per_s,
                t_max_s,
            } => (
                StopCondition::LengthAndRate {
                    l_end,
                    delta_l: pos("stop.delta_l_m", delta_l_m).map_err(&ve)?,
                    delta_v: pos("stop.delta_V_m_per_s", delta_V_m_per_s).map_err(&ve)?,
                },
                t_max_s,
            ),
            StopSection::RateZero { t_max_s } => (StopCondition::RateZero, t_max_s),
        };
        pos("stop.t_max_s", t_max).map_err(&ve)?;
        if t_max <= t0 {
            return Err(ve(ParamError::new(
                "stop.t_max_s",
                t_max,
                format!("must be after the start t0 = L0/V0 = {t0} s"),
            )));
        }
        let comparison = match &self.file.comparison {
            None => None,
            Some(c) => {
                let rho = crate::params::non_negative("comparison.rho_kg_per_km", c.rho_kg_per_km)
                    .map_err(&ve)?
                    * 1e-3;
                let csys = sys.with_rho(rho).map_err(&ve)?;
                csys.check_length("law.L_end_km", l_end).map_err(&ve)?;
                let cmodel = NominalModel::new(csys, orbit);
                let claw: Box<dyn TensionLaw> = match &law_s {
                    LawSection::Law24 {
                        a,
                        b,
                        F_min_N,
                        F_max_N,
                        ..
                    } => {
                        let ve_sys = if c.law == ComparisonLaw::OwnVe {
                            csys
                        } else {
                            sys
                        };
                        Box::new(
                            Law24::new(*a, *b, l_end, orbit.omega(), ve_sys, *F_min_N, *F_max_N)
                                .map_err(&ve)?,
                        )
                    }
                    LawSection::Relay27 {
                        F_min_N,
                        F_max_N,
                        t_n_s,
                        ..
                    } => Box::new(Relay27::new(*F_min_N, *F_max_N, *t_n_s).map_err(&ve)?),
                };
                Some((cmodel, claw, c.clone()))
            }
        };
        Ok(NominalScenario {
            model,
            law,
            law_section: law_s,
            initial,
            spec: ProgramSpec {
                stop,
                t0,
                t_max,
                rtol,
            },
            l_end,
            rate_limits,
            dt_out,
            comparison,
        })
    }
}

/// A validated chain scenario: the nominal scenario of the same file (the program the mechanism follows)
/// and the chain settings, in SI.
pub struct ChainScenario {
    /// The nominal part.
    pub nominal: NominalScenario,
    /// Chain settings (t_end is filled in from the program when it is run).
    pub spec: crate::chain::simulate::ChainSpec,
    /// The separation.
    pub separation: crate::chain::simulate::Separation,
    /// Extra time after the program's end, s.
    pub t_extra: f64,
    /// The Monte Carlo settings, if the file has a `[monte_carlo]` section.
    pub monte_carlo: Option<crate::studies::monte_carlo::MonteCarloSpec>,
}

impl Scenario {
    /// Validate a chain scenario (kind = "chain") and convert it to SI.
    pub fn chain(&self) -> Result<ChainScenario, ScenarioError> {
        use crate::chain::insertion::VelocityRule;
        use crate::chain::simulate::{ChainMethod, ChainSpec, Separation};

        let ve = value_err(&self.path);
        let nominal = self.nominal()?;
        let c = self
            .file
            .chain
            .as_ref()
            .ok_or_else(|| ScenarioError::Parse {
                path: self.path.clone(),
                message: "missing section `[chain]`, required when kind = \"chain\"".into(),
            })?;
        let segment = pos("chain.segment_km", c.segment_km).map_err(&ve)? * 1e3;
        if segment > nominal.l_end {
            return Err(ve(ParamError::new(
                "chain.segment_km",
                c.segment_km,
                format!("must be <= L_end = {} km", nominal.l_end * 1e-3),
            )));
        }
        let n_segments = (nominal.l_end / segment).round().max(1.0);
        let frac = pos("chain.first_min_fraction", c.first_min_fraction).map_err(&ve)?;
        if frac >= 1.0 {
            return Err(ve(ParamError::new(
                "chain.first_min_fraction",
                frac,
                "must be in (0, 1)",
            )));
        }
        let params = crate::chain::ChainParams::new(
            nominal.model.orbit.mu(),
            pos("chain.stiffness_N", c.stiffness_N).map_err(&ve)?,
            crate::params::non_negative("chain.damping_N_s", c.damping_N_s).map_err(&ve)?,
            pos("chain.m_i_kg", c.m_i_kg).map_err(&ve)?,
        )
        .map_err(&ve)?;
        let rule = match c.velocity_rule.as_deref() {
            None | Some("material") => VelocityRule::Material,
            Some("interpolated") => VelocityRule::Interpolated,
            Some(o) => {
                return Err(ScenarioError::Parse {
                    path: self.path.clone(),
                    message: format!(
                        "chain.velocity_rule = `{o}`: expected \"material\" or \"interpolated\""
                    ),
                })
            }
        };
        let (mname, lname) = (
            c.method.as_deref().unwrap_or("tsit45"),
            c.linear_algebra.as_deref().unwrap_or("sparse"),
        );
        let method = ChainMethod::from_names(mname, lname).ok_or_else(|| ScenarioError::Parse {
            path: self.path.clone(),
            message: format!(
                "chain.method = `{mname}`, chain.linear_algebra = `{lname}`: expected method \"esdirk34\", \"tr_bdf2\", \"bdf\", \"tsit45\" or \"verlet\" and linear_algebra \"sparse\" or \"dense\""
            ),
        })?;
        let method = match (method, c.verlet_fraction) {
            (_, None) => method,
            (ChainMethod::Verlet { .. }, Some(f)) => {
                if !(f > 0.0 && f < 1.0) {
                    return Err(ve(ParamError::new(
                        "chain.verlet_fraction",
                        f,
                        "must be in (0, 1) (fraction of the stability limit h omega = 2)",
                    )));
                }
                ChainMethod::Verlet { fraction: f }
            }
            (_, Some(f)) => {
                return Err(ve(ParamError::new(
                    "chain.verlet_fraction",
                    f,
                    "applies only to method = \"verlet\"",
                )))
            }
        };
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
            sys: nominal.model.sys,
            orbit: nominal.model.orbit,
            params,
            segment: nominal.l_end / n_segments,
            first_min: frac * nominal.l_end / n_segments,
            n_final: n_segments as usize + 1,
            rule,
            gains: (
                crate::params::non_negative("chain.p_l_N_per_m", c.p_l_N_per_m).map_err(&ve)?,
                crate::params::non_negative("chain.p_V_N_s_per_m", c.p_V_N_s_per_m).map_err(&ve)?,
            ),
            f_min: crate::params::non_negative("chain.F_min_N", c.F_min_N).map_err(&ve)?,
            method,
            rtol: c.rtol,
            t_end: nominal.spec.t_max,
            dt_out: pos("chain.dt_out_s", c.dt_out_s).map_err(&ve)?,
            points_every: c.points_every,
            pos_scale: 1e3,
            vel_scale: 1.0,
        };
        spec.validate(nominal.l_end).map_err(&ve)?;
        let separation = Separation {
            v0: nominal.initial.l_dot,
            l0: nominal.initial.l,
            d_theta: c.d_theta_deg.to_radians() + nominal.initial.theta,
            d_beta: c.d_beta_deg.to_radians() + nominal.initial.beta,
        };
        let t_extra = crate::params::non_negative("chain.t_extra_s", c.t_extra_s).map_err(&ve)?;
        let monte_carlo = match &self.file.monte_carlo {
            None => None,
            Some(m) => {
                use crate::studies::monte_carlo::{MonteCarloSpec, Spread};
                let spread = match m.distribution.as_str() {
                    "normal" => Spread::Normal,
                    "uniform" => Spread::Uniform,
                    o => {
                        return Err(ScenarioError::Parse {
                            path: self.path.clone(),
                            message: format!(
                            "monte_carlo.distribution = `{o}`: expected \"normal\" or \"uniform\""
                        ),
                        })
                    }
                };
                let spec = MonteCarloSpec {
                    runs: m.runs,
                    seed: m.seed,
                    spread,
                    v0_spread: m.V0_spread_m_per_s,
                    d_theta_spread_deg: m.d_theta_spread_deg,
                    d_beta_spread_deg: m.d_beta_spread_deg,
                };
                spec.validate().map_err(&ve)?;
                Some(spec)
            }
        };
        Ok(ChainScenario {
            nominal,
            spec,
            separation,
            t_extra,
            monte_carlo,
        })
    }
}
