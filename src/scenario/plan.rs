//! The study plan of `reproduce` (`validation/studies.toml`): which chain cases the studies run, the
//! segment lengths of the convergence study, the tolerances of the work-precision study, the sweeps and
//! the size of the Monte Carlo runs. Settings of ours, not the paper's; kept in a file so that the report
//! is made from data, not from numbers typed into the program.

use super::ScenarioError;
use serde::Deserialize;
use std::path::Path;

/// A parameter of a chain scenario that a sweep varies (`param` in the plan, `--param` of `sweep`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum SweepParam {
    /// Mechanism inertia m_i, kg.
    #[serde(rename = "m-i")]
    MechanismInertia,
    /// Separation speed L'(0), m/s (the program keeps the scenario's V0).
    #[serde(rename = "v0")]
    SeparationSpeed,
    /// In-plane separation direction error, deg.
    #[serde(rename = "d-theta")]
    InPlane,
    /// Out-of-plane separation direction error, deg.
    #[serde(rename = "d-beta")]
    OutOfPlane,
}

impl SweepParam {
    /// Column name with unit.
    pub fn column(&self) -> &'static str {
        match self {
            SweepParam::MechanismInertia => "m_i_kg",
            SweepParam::SeparationSpeed => "V0_m_per_s",
            SweepParam::InPlane => "d_theta_deg",
            SweepParam::OutOfPlane => "d_beta_deg",
        }
    }

    /// Axis label.
    pub fn axis(&self) -> &'static str {
        match self {
            SweepParam::MechanismInertia => "mechanism inertia m_i, kg",
            SweepParam::SeparationSpeed => "separation speed L'(0), m/s",
            SweepParam::InPlane => "in-plane separation error, deg",
            SweepParam::OutOfPlane => "out-of-plane separation error, deg",
        }
    }
}

impl std::str::FromStr for SweepParam {
    type Err = String;
    /// Parse a name as the plan and the command line spell it ("m-i", "v0", "d-theta", "d-beta").
    fn from_str(s: &str) -> Result<Self, String> {
        use serde::de::IntoDeserializer;
        let de: serde::de::value::StrDeserializer<'_, serde::de::value::Error> =
            s.into_deserializer();
        Self::deserialize(de).map_err(|e| e.to_string())
    }
}

/// The study plan as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyPlan {
    /// The chain scenarios the convergence study, the sweeps and the Monte Carlo runs use (file names in
    /// the cases folder); the first is the law (24) case that the study claims are about.
    pub cases: Vec<String>,
    /// `[convergence]`.
    pub convergence: ConvergencePlan,
    /// `[work_precision]`.
    pub work_precision: WorkPrecisionPlan,
    /// `[[sweep]]`.
    #[serde(default)]
    pub sweep: Vec<SweepPlan>,
    /// `[monte_carlo]`.
    pub monte_carlo: MonteCarloPlan,
}

/// `[convergence]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConvergencePlan {
    /// Segment lengths, km (the three finest must form a geometric sequence).
    pub segments_km: Vec<f64>,
}

/// `[work_precision]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorkPrecisionPlan {
    /// The chain scenario (a file name in the cases folder).
    pub case: String,
    /// Relative tolerances of the runs.
    pub rtols: Vec<f64>,
    /// Relative tolerance of the reference run.
    pub reference_rtol: f64,
}

/// One `[[sweep]]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepPlan {
    /// The parameter.
    pub param: SweepParam,
    /// First value (kg, m/s or deg).
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// Number of values (>= 2).
    pub n: usize,
}

/// `[monte_carlo]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonteCarloPlan {
    /// Runs per case (the scenarios' own `[monte_carlo] runs` are for the `monte-carlo` command).
    pub runs: usize,
}

impl StudyPlan {
    /// Read, parse and check a plan: at least one case, three or more positive segment lengths, positive
    /// tolerances in [1e-14, 1e-3], sweeps with finite ends and n >= 2, runs >= 1.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let p = path.display().to_string();
        let text = super::read_text(path)?;
        let perr = |message: String| ScenarioError::Parse {
            path: p.clone(),
            message,
        };
        let plan: StudyPlan = super::parse_toml(&p, &text)?;
        if plan.cases.is_empty() {
            return Err(perr("cases: at least one chain scenario is needed".into()));
        }
        if plan.convergence.segments_km.len() < 3
            || plan
                .convergence
                .segments_km
                .iter()
                .any(|s| !(s.is_finite() && *s > 0.0))
        {
            return Err(perr(format!(
                "convergence.segments_km = {:?}: three or more finite lengths > 0 (km) are needed",
                plan.convergence.segments_km
            )));
        }
        let wp = &plan.work_precision;
        for (k, r) in wp
            .rtols
            .iter()
            .map(|r| ("work_precision.rtols", *r))
            .chain([("work_precision.reference_rtol", wp.reference_rtol)])
        {
            if !(1e-14..=1e-3).contains(&r) {
                return Err(perr(format!("{k}: {r} must be in [1e-14, 1e-3]")));
            }
        }
        for (i, s) in plan.sweep.iter().enumerate() {
            if !(s.from.is_finite() && s.to.is_finite() && s.n >= 2) {
                return Err(perr(format!(
                    "sweep[{i}]: from = {}, to = {}, n = {}: finite ends and n >= 2 are needed",
                    s.from, s.to, s.n
                )));
            }
        }
        if plan.monte_carlo.runs == 0 {
            return Err(perr("monte_carlo.runs = 0: must be >= 1".into()));
        }
        Ok(plan)
    }
}
