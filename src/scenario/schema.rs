//! The scenario file as written: serde structures of every section, with the unit in every key.
//!
//! Choices are typed enums that deserialize from their names, so that a misspelt method, quantity or
//! distribution fails when the file is parsed, with the key and the accepted names in the message.
//! Numbers are checked afterwards, when the sections are converted to SI ([`super::nominal`],
//! [`super::chain`]).

use super::quantity::{Bound, Quantity};
use crate::params::Earth;
use serde::Deserialize;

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

/// One value the paper reports, with its source and the tolerance of the comparison (`[[paper]]`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperValue {
    /// The quantity ([`Quantity`]: its name, definition and unit).
    pub quantity: Quantity,
    /// The paper's value, in `unit`.
    pub value: f64,
    /// Unit, as text; must be the quantity's own unit ([`Quantity::unit`]).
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
    /// A value (absent), or a bound: "at_most" (ours <= value + tolerance), "at_least"
    /// (ours >= value - tolerance), "between" (value - tolerance <= ours <= upper + tolerance).
    #[serde(default)]
    pub bound: Bound,
    /// Upper end of a "between" bound, in `unit`.
    #[serde(default)]
    pub upper: Option<f64>,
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
    /// A multi-phase mission of the chain (`[[phase]]` after the file's own program) and a release
    /// (`[release]`), [`super::mission`].
    Mission,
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
    pub velocity_rule: VelocityRuleName,
    /// Integration method: the explicit "tsit45" (default, chosen on the work-precision study), the
    /// implicit "esdirk34", "tr_bdf2", "bdf", or "verlet" (velocity Verlet, `chain::verlet`).
    #[serde(default)]
    pub method: MethodName,
    /// Fraction of the Verlet method's stability limit, in (0, 1) (default 0.5; only with
    /// method = "verlet", which ignores `rtol`).
    #[serde(default)]
    pub verlet_fraction: Option<f64>,
    /// Linear algebra of the implicit method: "sparse" (default) or "dense".
    #[serde(default)]
    pub linear_algebra: LinearAlgebraName,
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
    pub distribution: Distribution,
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
    /// The paper's figure that `reproduce` draws from this scenario, if any.
    #[serde(default)]
    pub figure: Option<PaperFigure>,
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
    /// `[controller]` (chain scenarios): the sampled controller and brake actuator (absent: ideal).
    #[serde(default)]
    pub controller: Option<super::controller::ControllerSection>,
    /// `[environment]` (chain scenarios): J2, drag and the air density (absent: none).
    #[serde(default)]
    pub environment: Option<super::environment::EnvironmentSection>,
    /// `[initial_orbit]` (chain scenarios): an elliptic, inclined initial orbit (absent: `[orbit]`).
    #[serde(default)]
    pub initial_orbit: Option<super::environment::InitialOrbitSection>,
    /// `[[phase]]` (mission scenarios): the phases after the file's own program.
    #[serde(default)]
    pub phase: Vec<super::mission::PhaseSection>,
    /// `[release]` (mission scenarios): the release of a body at the end of the last phase.
    #[serde(default)]
    pub release: Option<super::mission::ReleaseSection>,
    /// `[[fact]]` (mission scenarios): flight facts to compare with (not claims the model must
    /// reproduce).
    #[serde(default)]
    pub fact: Vec<super::mission::FactSection>,
    /// The paper's values.
    #[serde(default)]
    pub paper: Vec<PaperValue>,
}

/// The integration method of the chain, as named in a scenario (`[chain] method`) or on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MethodName {
    /// The explicit Tsitouras 5(4) pair (the default; `validation/CHAIN.md`, work-precision).
    #[default]
    Tsit45,
    /// ESDIRK34 (implicit, L-stable).
    Esdirk34,
    /// TR-BDF2 (implicit).
    TrBdf2,
    /// Variable-order BDF (implicit).
    Bdf,
    /// Velocity Verlet with the brake's real mode integrated exactly (`chain::verlet`).
    Verlet,
    /// RODAS3, linearly implicit (Rosenbrock), at its own tolerance
    /// `ChainMethod::RODAS3_RTOL` (`chain::rosenbrock`; undamped links only).
    Rodas3,
    /// ROS34PW2, linearly implicit (Rosenbrock), at the scenario's `rtol` (`chain::rosenbrock`;
    /// undamped links only).
    Ros34pw2,
    /// RODAS4, linearly implicit (Rosenbrock, order 4), at the scenario's `rtol` (`chain::rosenbrock`;
    /// undamped links only).
    Rodas4,
}

/// Linear algebra of the implicit methods (`[chain] linear_algebra`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LinearAlgebraName {
    /// Sparse LU with the chain's block-tridiagonal pattern (the default).
    #[default]
    Sparse,
    /// Dense LU.
    Dense,
}

/// How a new point's velocity is set at an insertion (`[chain] velocity_rule`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VelocityRuleName {
    /// Along the link, the far point's velocity; across, interpolated (the default).
    #[default]
    Material,
    /// Interpolated between the neighbours.
    Interpolated,
}

/// Shape of the Monte Carlo distributions (`[monte_carlo] distribution`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Distribution {
    /// Normal: the spreads are standard deviations (the speed is redrawn until positive).
    Normal,
    /// Uniform: the spreads are half-widths.
    Uniform,
}

impl MethodName {
    /// The name as the files and the command line write it.
    pub fn name(self) -> &'static str {
        match self {
            MethodName::Tsit45 => "tsit45",
            MethodName::Esdirk34 => "esdirk34",
            MethodName::TrBdf2 => "tr_bdf2",
            MethodName::Bdf => "bdf",
            MethodName::Verlet => "verlet",
            MethodName::Rodas3 => "rodas3",
            MethodName::Ros34pw2 => "ros34pw2",
            MethodName::Rodas4 => "rodas4",
        }
    }
}

impl std::str::FromStr for MethodName {
    type Err = String;
    /// Parse a name as the scenario file spells it ("tsit45", "esdirk34", "tr_bdf2", "bdf", "verlet",
    /// "rodas3", "ros34pw2", "rodas4"); the
    /// error lists the accepted names.
    fn from_str(s: &str) -> Result<Self, String> {
        use serde::de::IntoDeserializer;
        let de: serde::de::value::StrDeserializer<'_, serde::de::value::Error> =
            s.into_deserializer();
        Self::deserialize(de).map_err(|e| e.to_string())
    }
}

/// The paper's figures that `reproduce` draws, each from the scenario that names it (`figure = "fig2"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PaperFigure {
    /// Fig. 2: the end bodies relative to the centre of mass, law (24), weighted and weightless tether
    /// (a nominal scenario with a comparison).
    Fig2,
    /// Fig. 3: v_e / m2 against L for the paper's four models (a ve_curves scenario).
    Fig3,
    /// Fig. 4: V(t) and the length difference of the relay law (27), weighted and weightless (a nominal
    /// scenario with a comparison).
    Fig4,
    /// Fig. 5a: the chain model under law (24), ideal separation and with the scenario's error.
    Fig5a,
    /// Fig. 5b: the same under the relay law (27).
    Fig5b,
}

impl PaperFigure {
    /// The file name `reproduce` writes in the figures folder.
    pub fn file_name(self) -> &'static str {
        match self {
            PaperFigure::Fig2 => "fig2_trajectories.png",
            PaperFigure::Fig3 => "fig3_ve.png",
            PaperFigure::Fig4 => "fig4_relay.png",
            PaperFigure::Fig5a => "fig5a_chain_law24.png",
            PaperFigure::Fig5b => "fig5b_chain_relay.png",
        }
    }
}
