//! A mission scenario (`kind = "mission"`): a chain scenario (its `[law]` and `[stop]` are the first
//! phase, flown from the separation) followed by `[[phase]]` entries and a `[release]`, converted to a
//! [`Mission`] of the core and a [`ReleaseSpec`] in SI.
//!
//! A phase is written as
//! ```toml
//! [[phase]]
//! name = "stage 2"
//! law = "relay27"        # "law24", "relay27", "hold", "constant_tension", "tension_table",
//!                        # "length_table"
//! F_min_N = 0.02         # the law's keys (below)
//! F_max_N = 0.3
//! L_end_km = 30.0
//! t_max_s = 20000.0      # the end event must come before
//! # end: the program's end (+ end_extra_s) by default for the two program laws, or one of
//! # duration_s, end_length_km, end_rate_m_per_s, end_angle_deg
//! ```
//! Keys of each law: `law24`: `a`, `b`, `L_end_km`, optional `F_min_N`, `F_max_N`, `delta_l_m`
//! (default 1 % of L_end), `delta_V_m_per_s` (default 0.01); `relay27`: `F_min_N`, `F_max_N`,
//! `L_end_km` (t_n is solved by the relay boundary-value problem); `hold`: `holding_force_N` (the
//! brake's force, above the tension to hold); `constant_tension`: `F_N`; `tension_table`: `t_s` (s
//! from the phase's start, strictly increasing, the first 0) and `tension_N` (N, >= 0), as many rows
//! each, at least 2: the nominal tension, linear between rows and held at the last value after the
//! table (a program law: its end is the program's end, where L' falls through 0, by default);
//! `length_table`: `t_s` as for the tension table and `length_m` (m; the first within 0.1 % of the
//! chain's length at the phase's start, checked when the phase starts): the nominal length by monotone
//! cubic Hermite interpolation, its tension by inverse dynamics (a program law ending with its table).
//! A key of another law is an error naming it.
//!
//! The chain is discretised for the longest length the file names (the laws' `L_end_km`, the
//! `end_length_km` ends, a tension table's optional `L_max_km`); a tension table reaches a length only
//! its flight shows, so one that deploys beyond the others should give `L_max_km` (beyond the longest
//! length the chain forms no more points and its first section grows past `segment_km`).

use super::environment::{epoch_of, parse_utc};
use super::limits::*;
use super::schema::{ScenarioFile, ScenarioKind};
use super::{value_err, ChainScenario, Scenario, ScenarioError};
use crate::chain::mission::{Mission, Phase, PhaseEnd, PhaseLaw};
use crate::params::ParamError;
use serde::Deserialize;

/// The tension law of a phase, as named in `[[phase]] law`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PhaseLawName {
    /// Law (24), designed from the phase's start.
    Law24,
    /// The relay (27) with t_n from the boundary-value problem.
    Relay27,
    /// The brake locked: a constant brake force above the tension.
    Hold,
    /// A constant brake force.
    ConstantTension,
    /// A prescribed nominal tension: a table of time and tension, tracked by the feedback (23).
    TensionTable,
    /// A prescribed nominal length: a table of time and length (monotone cubic Hermite), the tension
    /// by inverse dynamics, tracked by the feedback (23).
    LengthTable,
}

/// `[[phase]]`: one phase after the file's own program.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct PhaseSection {
    /// Name for reports.
    pub name: String,
    /// The tension law.
    pub law: PhaseLawName,
    /// Law (24): a.
    pub a: Option<f64>,
    /// Law (24): b.
    pub b: Option<f64>,
    /// Law (24), relay (27): target length, km.
    pub L_end_km: Option<f64>,
    /// Law (24): lower limit of the nominal tension; relay (27): tension before the switch, N.
    pub F_min_N: Option<f64>,
    /// Law (24): upper limit; relay (27): tension after the switch, N.
    pub F_max_N: Option<f64>,
    /// Relay (27): the in-plane angle at the program's stop, deg (negative: body 2 ahead of the local
    /// vertical); F_min is then solved in `F_min_range_N` instead of given.
    pub design_end_angle_deg: Option<f64>,
    /// Relay (27) with `design_end_angle_deg`: the range searched for F_min, N.
    pub F_min_range_N: Option<[f64; 2]>,
    /// Law (24): length tolerance of the program's end, m (default 1 % of L_end).
    pub delta_l_m: Option<f64>,
    /// Law (24): rate tolerance of the program's end, m/s (default 0.01).
    pub delta_V_m_per_s: Option<f64>,
    /// Hold: the brake's holding force, N.
    pub holding_force_N: Option<f64>,
    /// Constant tension: the brake force, N.
    pub F_N: Option<f64>,
    /// Tension table: the rows' times from the phase's start, s (strictly increasing, the first 0).
    pub t_s: Option<Vec<f64>>,
    /// Tension table: the rows' nominal tensions, N (>= 0; linear between rows, the last one held
    /// after the table).
    pub tension_N: Option<Vec<f64>>,
    /// Length table: the rows' nominal lengths, m (the first within 0.1 % of the chain's length at the
    /// phase's start).
    pub length_m: Option<Vec<f64>>,
    /// Tension table: the longest length the phase is expected to reach, km (the chain is discretised
    /// for the longest length of the mission; a table names none of its own).
    pub L_max_km: Option<f64>,
    /// End: time after the designed program's end, s (program laws; default 0).
    pub end_extra_s: Option<f64>,
    /// End: a duration, s.
    pub duration_s: Option<f64>,
    /// End: the released length reaches this, km.
    pub end_length_km: Option<f64>,
    /// End: the release rate crosses this, m/s.
    pub end_rate_m_per_s: Option<f64>,
    /// End: the in-plane angle theta of the tether crosses this, deg (positive: body 2 behind the local
    /// vertical; negative: ahead of it).
    pub end_angle_deg: Option<f64>,
    /// Longest duration of the phase, s.
    pub t_max_s: f64,
}

fn default_interface_km() -> f64 {
    120.0
}
fn default_release_rtol() -> f64 {
    1e-10
}

/// `[release]`: at the end of the last phase a part of body 2 (a capsule) is cut free and propagated
/// on its own, with the file's J2 and air density, to an interface altitude (or its first perigee).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct ReleaseSection {
    /// Mass of the released body, kg (at most `system.m2_kg`).
    pub mass_kg: f64,
    /// Its C_d A, m^2.
    pub CdA_m2: f64,
    /// Interface altitude above the WGS-84 ellipsoid, km (default 120).
    #[serde(default = "default_interface_km")]
    pub interface_altitude_km: f64,
    /// Longest propagation, s.
    pub t_max_s: f64,
    /// Relative tolerance of the propagation (default 1e-10).
    #[serde(default = "default_release_rtol")]
    pub rtol: f64,
    /// The epoch of t = 0 as UTC "YYYY-MM-DDTHH:MM:SS" (for the Greenwich angle and so the longitude;
    /// UT1 - UTC neglected, < 0.9 s).
    pub epoch_utc: String,
    /// The sweep of the release angle for the sensitivity of the perigee: the last phase flown again to
    /// the last of these angles, deg, and the capsule released at each.
    #[serde(default)]
    pub sweep_angles_deg: Vec<f64>,
    /// `[release.tether_cut]`: also fly the alternative in which the tether is cut at the same instant
    /// and the end body flies on with the tether beyond the cut (`chain::tether_flight`).
    #[serde(default)]
    pub tether_cut: Option<TetherCutSection>,
}

/// `[release.tether_cut]`: the tether cut at one of its links at the instant of release, the end body
/// (what is left of body 2 after the capsule, unless given) flown with the tether beyond the cut, with
/// the file's J2, air density and tether drag, to the interface or its first perigee.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
pub struct TetherCutSection {
    /// Tether kept with the end body, km (the cut falls at the link whose kept length is nearest;
    /// default: all of the formed tether, a cut at the deployer).
    pub kept_km: Option<f64>,
    /// Mass of the end body flying with the tether, kg (default: system.m2_kg - release.mass_kg, the
    /// carrier left when the capsule is released at the same instant).
    pub body_mass_kg: Option<f64>,
    /// C_d A of that end body, m^2.
    pub CdA_m2: f64,
    /// Relative tolerance of the flight (default: release.rtol).
    pub rtol: Option<f64>,
}

/// A quantity of a flown mission that a flight fact is compared with ([`FactSection::ours`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MissionQuantity {
    /// Released length at the end of the first phase, km.
    FirstStageLengthKm,
    /// Released length at release, km.
    DeployedLengthKm,
    /// How far body 2 leads the local vertical when the brake locks (the end of the phase before the
    /// last; -theta), deg.
    LeadAngleAtLockDeg,
    /// In-plane angle theta at release, deg.
    ReleaseAngleDeg,
    /// The largest |theta| of the last phase (the swing's amplitude), deg.
    SwingAmplitudeDeg,
    /// The capsule's along-track velocity relative to the centre of mass at release, m/s.
    ReleaseDvAlongTrackMPerS,
    /// The capsule's osculating perigee altitude after release, km.
    CapsulePerigeeKm,
    /// Time from the separation to the release, h.
    MissionDurationH,
}

impl MissionQuantity {
    /// Every quantity.
    pub const ALL: [MissionQuantity; 8] = [
        MissionQuantity::FirstStageLengthKm,
        MissionQuantity::DeployedLengthKm,
        MissionQuantity::LeadAngleAtLockDeg,
        MissionQuantity::ReleaseAngleDeg,
        MissionQuantity::SwingAmplitudeDeg,
        MissionQuantity::ReleaseDvAlongTrackMPerS,
        MissionQuantity::CapsulePerigeeKm,
        MissionQuantity::MissionDurationH,
    ];

    /// Its name in a scenario file.
    pub fn name(&self) -> &'static str {
        match self {
            MissionQuantity::FirstStageLengthKm => "first_stage_length_km",
            MissionQuantity::DeployedLengthKm => "deployed_length_km",
            MissionQuantity::LeadAngleAtLockDeg => "lead_angle_at_lock_deg",
            MissionQuantity::ReleaseAngleDeg => "release_angle_deg",
            MissionQuantity::SwingAmplitudeDeg => "swing_amplitude_deg",
            MissionQuantity::ReleaseDvAlongTrackMPerS => "release_dv_along_track_m_per_s",
            MissionQuantity::CapsulePerigeeKm => "capsule_perigee_km",
            MissionQuantity::MissionDurationH => "mission_duration_h",
        }
    }

    /// Its unit.
    pub fn unit(&self) -> &'static str {
        match self {
            MissionQuantity::FirstStageLengthKm
            | MissionQuantity::DeployedLengthKm
            | MissionQuantity::CapsulePerigeeKm => "km",
            MissionQuantity::LeadAngleAtLockDeg
            | MissionQuantity::ReleaseAngleDeg
            | MissionQuantity::SwingAmplitudeDeg => "deg",
            MissionQuantity::ReleaseDvAlongTrackMPerS => "m/s",
            MissionQuantity::MissionDurationH => "h",
        }
    }

    /// Whether it needs a `[release]`.
    pub fn needs_release(&self) -> bool {
        matches!(
            self,
            MissionQuantity::ReleaseDvAlongTrackMPerS | MissionQuantity::CapsulePerigeeKm
        )
    }
}

/// `[[fact]]`: a flight fact to compare with (not a claim the model must reproduce: no verdict is
/// computed, only the difference).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FactSection {
    /// What it is.
    pub name: String,
    /// The value.
    pub value: f64,
    /// Its unit: the quantity's.
    pub unit: String,
    /// Which of our values it is compared with.
    pub ours: MissionQuantity,
    /// Where the fact comes from.
    pub source: String,
}

/// The release, validated, SI.
#[derive(Debug, Clone, PartialEq)]
pub struct ReleaseSpec {
    /// Mass of the released body, kg.
    pub mass: f64,
    /// Its C_d A, m^2.
    pub cda: f64,
    /// Interface altitude, m.
    pub interface_altitude: f64,
    /// Longest propagation, s.
    pub t_max: f64,
    /// Relative tolerance.
    pub rtol: f64,
    /// The epoch of t = 0 (UTC, taken as UT1): year, month, day, hour, minute, second.
    pub epoch: (i32, u32, u32, u32, u32, f64),
    /// Inclination, node and argument of latitude at t = 0 of the initial orbit, rad.
    pub inclination: f64,
    /// Right ascension of the ascending node, rad.
    pub node: f64,
    /// Argument of latitude at t = 0 (argument of perigee + true anomaly), rad.
    pub u0: f64,
    /// The sweep of the release angle, rad (empty: none).
    pub sweep: Vec<f64>,
    /// The tether cut flown as an alternative, if any.
    pub tether_cut: Option<TetherCutSpec>,
}

/// `[release.tether_cut]`, validated, SI.
#[derive(Debug, Clone, PartialEq)]
pub struct TetherCutSpec {
    /// Tether kept with the end body, m (None: all of the formed tether).
    pub kept: Option<f64>,
    /// Mass of the end body, kg.
    pub body_mass: f64,
    /// Its C_d A, m^2.
    pub cda: f64,
    /// Relative tolerance.
    pub rtol: f64,
}

/// A validated mission scenario.
#[derive(Clone)]
pub struct MissionScenario {
    /// The chain scenario of the first phase (discretised for the whole mission's longest length).
    pub chain: ChainScenario,
    /// The mission of the core.
    pub mission: Mission,
    /// The release, if any.
    pub release: Option<ReleaseSpec>,
    /// The flight facts.
    pub facts: Vec<FactSection>,
}

/// Refuse `[[phase]]`, `[release]` and `[[fact]]` outside kind = "mission" (they would be ignored).
pub fn check_kind(file: &ScenarioFile) -> Result<(), String> {
    if file.kind == ScenarioKind::Mission {
        return Ok(());
    }
    for (section, present) in [
        ("[[phase]]", !file.phase.is_empty()),
        ("[release]", file.release.is_some()),
        ("[[fact]]", !file.fact.is_empty()),
    ] {
        if present {
            return Err(format!(
                "{section} applies to kind = \"mission\" only: this scenario is kind = \"{:?}\", which \
                 would ignore it",
                file.kind
            )
            .replace("\"Chain\"", "\"chain\"")
            .replace("\"Nominal\"", "\"nominal\"")
            .replace("\"VeCurves\"", "\"ve_curves\""));
        }
    }
    Ok(())
}

impl Scenario {
    /// Validate a mission scenario (kind = "mission") and convert it to SI.
    pub fn mission(&self) -> Result<MissionScenario, ScenarioError> {
        let ve = value_err(&self.path);
        if self.file.kind != ScenarioKind::Mission {
            return Err(self.parse_err(format!(
                "kind = \"{:?}\": a mission needs kind = \"mission\"",
                self.file.kind
            )));
        }
        if self.file.phase.is_empty() {
            return Err(self.parse_err(
                "a mission needs at least one [[phase]] after its [law] (the first phase)"
                    .to_string(),
            ));
        }
        let law_l_end = self.nominal()?.deployment.l_end;
        let mut phases = Vec::new();
        let mut l_max = law_l_end;
        for (i, p) in self.file.phase.iter().enumerate() {
            let phase = self.phase(i, p).map_err(&ve)?;
            match &phase.law {
                PhaseLaw::Law24 { l_end, .. } | PhaseLaw::Relay27 { l_end, .. } => {
                    l_max = l_max.max(*l_end)
                }
                PhaseLaw::LengthTable { length, .. } => {
                    l_max = length.iter().fold(l_max, |a, b| a.max(*b))
                }
                PhaseLaw::Constant { .. } | PhaseLaw::TensionTable { .. } => {}
            }
            if let PhaseEnd::Length(l) = phase.end {
                l_max = l_max.max(l);
            }
            // checked by `phase` (a tension table's only)
            if let Some(l) = p.L_max_km {
                l_max = l_max.max(l * 1e3);
            }
            phases.push(phase);
        }
        let chain = self.chain_to(Some(l_max))?;
        let release = match &self.file.release {
            None => None,
            Some(r) => Some(self.release(r).map_err(&ve)?),
        };
        for (i, f) in self.file.fact.iter().enumerate() {
            if f.unit != f.ours.unit() {
                return Err(self.parse_err(format!(
                    "fact[{i}].unit = `{}`: the unit of `{}` is `{}`",
                    f.unit,
                    f.ours.name(),
                    f.ours.unit()
                )));
            }
            if !f.value.is_finite() {
                return Err(
                    self.parse_err(format!("fact[{i}].value = {}: must be finite", f.value))
                );
            }
            if f.ours.needs_release() && release.is_none() {
                return Err(self.parse_err(format!(
                    "fact[{i}].ours = `{}` needs a [release] section",
                    f.ours.name()
                )));
            }
        }
        let first_name = "stage 1 (the file's [law], from the separation)".to_string();
        Ok(MissionScenario {
            mission: Mission {
                first: chain.case.clone(),
                phases,
                first_name,
                l_max,
            },
            chain,
            release,
            facts: self.file.fact.clone(),
        })
    }

    fn phase(&self, i: usize, p: &PhaseSection) -> Result<Phase, ParamError> {
        let k = |name: &str| format!("phase[{i}].{name}");
        let need = |name: &str, v: Option<f64>| {
            v.ok_or_else(|| {
                ParamError::choice(
                    k(name),
                    "(missing)",
                    format!("is required with law = \"{}\"", law_name(p.law)),
                )
            })
        };
        // keys of the other laws are refused
        let allowed: &[&str] = match p.law {
            PhaseLawName::Law24 => &[
                "a",
                "b",
                "L_end_km",
                "F_min_N",
                "F_max_N",
                "delta_l_m",
                "delta_V_m_per_s",
            ],
            PhaseLawName::Relay27 => &[
                "L_end_km",
                "F_min_N",
                "F_max_N",
                "design_end_angle_deg",
                "F_min_range_N",
            ],
            PhaseLawName::Hold => &["holding_force_N"],
            PhaseLawName::ConstantTension => &["F_N"],
            PhaseLawName::TensionTable => &["t_s", "tension_N", "L_max_km"],
            PhaseLawName::LengthTable => &["t_s", "length_m"],
        };
        for (name, v) in [
            ("t_s", &p.t_s),
            ("tension_N", &p.tension_N),
            ("length_m", &p.length_m),
        ] {
            if let Some(v) = v {
                if !allowed.contains(&name) {
                    return Err(ParamError::choice(
                        k(name),
                        format!("a table of {} rows", v.len()),
                        format!(
                            "does not apply to law = \"{}\" (its keys: {})",
                            law_name(p.law),
                            allowed.join(", ")
                        ),
                    ));
                }
            }
        }
        for (name, v) in [
            ("a", p.a),
            ("b", p.b),
            ("L_end_km", p.L_end_km),
            ("F_min_N", p.F_min_N),
            ("F_max_N", p.F_max_N),
            ("delta_l_m", p.delta_l_m),
            ("delta_V_m_per_s", p.delta_V_m_per_s),
            ("holding_force_N", p.holding_force_N),
            ("F_N", p.F_N),
            ("design_end_angle_deg", p.design_end_angle_deg),
            ("F_min_range_N", p.F_min_range_N.map(|r| r[0])),
            ("L_max_km", p.L_max_km),
        ] {
            if let Some(v) = v {
                if !allowed.contains(&name) {
                    return Err(ParamError::new(
                        k(name),
                        v,
                        format!(
                            "does not apply to law = \"{}\" (its keys: {})",
                            law_name(p.law),
                            allowed.join(", ")
                        )
                        .as_str(),
                    ));
                }
            }
        }
        let length =
            |name: &str, v: f64| check(&k(name), v, LENGTH_KM, "a tether length").map(|x| x * 1e3);
        let force = |name: &str, v: f64| check(&k(name), v, TENSION_N, "a tension");
        let law = match p.law {
            PhaseLawName::Law24 => {
                let l_end = length("L_end_km", need("L_end_km", p.L_end_km)?)?;
                PhaseLaw::Law24 {
                    a: check(&k("a"), need("a", p.a)?, GAIN_AB, "a gain of (24)")?,
                    b: check(&k("b"), need("b", p.b)?, GAIN_AB, "a gain of (24)")?,
                    l_end,
                    f_min: p.F_min_N.map(|f| force("F_min_N", f)).transpose()?,
                    f_max: p.F_max_N.map(|f| force("F_max_N", f)).transpose()?,
                    delta_l: check(
                        &k("delta_l_m"),
                        p.delta_l_m.unwrap_or(0.01 * l_end),
                        Range::above(0.0, 1e7),
                        "a length tolerance",
                    )?,
                    delta_v: check(
                        &k("delta_V_m_per_s"),
                        p.delta_V_m_per_s.unwrap_or(0.01),
                        DELTA_V_M_PER_S,
                        "a rate tolerance",
                    )?,
                }
            }
            PhaseLawName::Relay27 => {
                let f_max = force("F_max_N", need("F_max_N", p.F_max_N)?)?;
                let (f_min, angle) =
                    match (p.F_min_N, p.design_end_angle_deg, p.F_min_range_N) {
                        (Some(f), None, None) => (force("F_min_N", f)?, None),
                        (None, Some(a), Some([lo, hi])) => {
                            let a = check(
                                &k("design_end_angle_deg"),
                                a,
                                THETA_DEG,
                                "an in-plane angle",
                            )?;
                            let lo = force("F_min_range_N[0]", lo)?;
                            let hi = force("F_min_range_N[1]", hi)?;
                            if hi <= lo {
                                return Err(ParamError::new(
                                    k("F_min_range_N[1]"),
                                    hi,
                                    format!("must be > F_min_range_N[0] = {lo} N"),
                                ));
                            }
                            (lo, Some((a.to_radians(), hi)))
                        }
                        (Some(f), Some(_), _) | (Some(f), _, Some(_)) => {
                            return Err(ParamError::new(
                                k("F_min_N"),
                                f,
                                "give either F_min_N or design_end_angle_deg with F_min_range_N \
                             (F_min is then solved), not both",
                            ))
                        }
                        (None, Some(_), None) => return Err(ParamError::choice(
                            k("F_min_range_N"),
                            "(missing)",
                            "is required with design_end_angle_deg (the range searched for F_min)",
                        )),
                        (None, None, _) => {
                            return Err(ParamError::choice(
                                k("F_min_N"),
                                "(missing)",
                                "is required with law = \"relay27\" (or design_end_angle_deg with \
                             F_min_range_N)",
                            ))
                        }
                    };
                let f_top = angle.map_or(f_min, |(_, hi)| hi);
                if f_max <= f_top {
                    return Err(ParamError::new(
                        k("F_max_N"),
                        f_max,
                        format!("must be > the largest F_min = {f_top} N"),
                    ));
                }
                PhaseLaw::Relay27 {
                    f_min,
                    f_max,
                    l_end: length("L_end_km", need("L_end_km", p.L_end_km)?)?,
                    angle,
                }
            }
            PhaseLawName::Hold => PhaseLaw::Constant {
                force: force(
                    "holding_force_N",
                    need("holding_force_N", p.holding_force_N)?,
                )?,
            },
            PhaseLawName::ConstantTension => PhaseLaw::Constant {
                force: check(&k("F_N"), need("F_N", p.F_N)?, FORCE_N, "a brake force")?,
            },
            PhaseLawName::TensionTable => {
                let (t, tension) = table(
                    &k,
                    ("t_s", p.t_s.as_deref()),
                    ("tension_N", p.tension_N.as_deref()),
                    law_name(p.law),
                )?;
                for (j, f) in tension.iter().enumerate() {
                    check(
                        &k(&format!("tension_N[{j}]")),
                        *f,
                        FORCE_N,
                        "a nominal tension, N: a tether only pulls",
                    )?;
                }
                if let Some(l) = p.L_max_km {
                    length("L_max_km", l)?;
                }
                PhaseLaw::TensionTable { t, tension }
            }
            PhaseLawName::LengthTable => {
                let (t, length) = table(
                    &k,
                    ("t_s", p.t_s.as_deref()),
                    ("length_m", p.length_m.as_deref()),
                    law_name(p.law),
                )?;
                for (j, l) in length.iter().enumerate() {
                    check(
                        &k(&format!("length_m[{j}]")),
                        *l,
                        Range::closed(1.0, 1e7),
                        "a tether length, m",
                    )?;
                }
                PhaseLaw::LengthTable {
                    t,
                    length,
                    key: k("length_m"),
                }
            }
        };
        let t_max = check(
            &k("t_max_s"),
            p.t_max_s,
            Range::above(0.0, MAX_RUN_S),
            "the longest duration of the phase",
        )?;
        let ends: Vec<(&str, f64)> = [
            ("end_extra_s", p.end_extra_s),
            ("duration_s", p.duration_s),
            ("end_length_km", p.end_length_km),
            ("end_rate_m_per_s", p.end_rate_m_per_s),
            ("end_angle_deg", p.end_angle_deg),
        ]
        .into_iter()
        .filter_map(|(n, v)| v.map(|v| (n, v)))
        .collect();
        let program_law = matches!(
            p.law,
            PhaseLawName::Law24
                | PhaseLawName::Relay27
                | PhaseLawName::TensionTable
                | PhaseLawName::LengthTable
        );
        let end = match ends.as_slice() {
            [] if program_law => PhaseEnd::Program { extra: 0.0 },
            [] => {
                return Err(ParamError::choice(
                    k("duration_s"),
                    "(missing)",
                    "a hold or constant-tension phase needs its end: one of duration_s, \
                     end_length_km, end_rate_m_per_s, end_angle_deg",
                ))
            }
            [(n, v)] => match *n {
                "end_extra_s" if program_law => PhaseEnd::Program {
                    extra: check(&k(n), *v, TIME_S, "a time after the program")?,
                },
                "end_extra_s" => {
                    return Err(ParamError::new(
                        k(n),
                        *v,
                        "applies to the program laws (law24, relay27, tension_table, length_table) only",
                    ))
                }
                "duration_s" => PhaseEnd::Duration(check(
                    &k(n),
                    *v,
                    Range::above(0.0, MAX_RUN_S),
                    "a duration",
                )?),
                "end_length_km" => PhaseEnd::Length(length(n, *v)?),
                "end_rate_m_per_s" => PhaseEnd::Rate(check(
                    &k(n),
                    *v,
                    Range::closed(-100.0, 100.0),
                    "a release rate",
                )?),
                _ => {
                    PhaseEnd::Angle(check(&k(n), *v, THETA_DEG, "an in-plane angle")?.to_radians())
                }
            },
            [(a, _), (b, vb), ..] => {
                return Err(ParamError::new(
                    k(b),
                    *vb,
                    format!("a phase has one end: {} and {} are both given", k(a), k(b)).as_str(),
                ))
            }
        };
        Ok(Phase {
            name: p.name.clone(),
            law,
            end,
            t_max,
        })
    }

    fn release(&self, r: &ReleaseSection) -> Result<ReleaseSpec, ParamError> {
        let m2 = self.file.system.m2_kg;
        let mass = check(
            "release.mass_kg",
            r.mass_kg,
            Range::above(0.0, m2),
            "a part of body 2 (at most system.m2_kg)",
        )?;
        let cda = check(
            "release.CdA_m2",
            r.CdA_m2,
            Range::closed(0.0, 1e3),
            "a drag area",
        )?;
        let h = check(
            "release.interface_altitude_km",
            r.interface_altitude_km,
            Range::above(0.0, 1e4),
            "above the ellipsoid",
        )?;
        let msis = self
            .file
            .environment
            .as_ref()
            .is_some_and(|e| e.atmosphere == super::environment::AtmosphereName::Nrlmsise00);
        let msis_min_km = crate::chain::environment::MSIS_MIN_ALTITUDE * 1e-3;
        if msis && h < msis_min_km {
            return Err(ParamError::new(
                "release.interface_altitude_km",
                h,
                format!(
                    "must be at least {msis_min_km} km with environment.atmosphere = \"nrlmsise00\" \
                     (NRLMSISE-00 of the crate is checked from 100 km up; below 72.5 km it is wrong)"
                ),
            ));
        }
        let t_max = check(
            "release.t_max_s",
            r.t_max_s,
            Range::above(0.0, MAX_RUN_S),
            "the longest propagation",
        )?;
        let rtol = check("release.rtol", r.rtol, RTOL, "relative tolerance")?;
        let (y, mo, d, hh, mi, se) = epoch_of("release.epoch_utc", &r.epoch_utc)?;
        // NRLMSISE-00's epoch (the chain's air) and the release's (the capsule's frame) are one t = 0
        if let Some(env_epoch) = self
            .file
            .environment
            .as_ref()
            .and_then(|e| e.epoch_utc.as_deref())
            .and_then(parse_utc)
        {
            if env_epoch != (y, mo, d, hh, mi, se) {
                return Err(ParamError::choice(
                    "release.epoch_utc",
                    r.epoch_utc.clone(),
                    "must be the same instant as environment.epoch_utc (both are the epoch of t = 0)",
                ));
            }
        }
        let io = self.file.initial_orbit.as_ref();
        let inclination = io.map_or(0.0, |o| o.inclination_deg).to_radians();
        let node = io.map_or(0.0, |o| o.node_deg).to_radians();
        let u0 = io
            .map_or(0.0, |o| o.perigee_argument_deg + o.true_anomaly_deg)
            .to_radians();
        let mut sweep = Vec::new();
        for (j, a) in r.sweep_angles_deg.iter().enumerate() {
            sweep.push(
                check(
                    &format!("release.sweep_angles_deg[{j}]"),
                    *a,
                    THETA_DEG,
                    "an in-plane angle",
                )?
                .to_radians(),
            );
        }
        let tether_cut = match &r.tether_cut {
            None => None,
            Some(tc) => Some(TetherCutSpec {
                kept: match tc.kept_km {
                    None => None,
                    Some(k) => Some(
                        check(
                            "release.tether_cut.kept_km",
                            k,
                            Range::closed(0.0, 1e4),
                            "a tether length",
                        )? * 1e3,
                    ),
                },
                body_mass: check(
                    "release.tether_cut.body_mass_kg",
                    tc.body_mass_kg.unwrap_or(m2 - mass),
                    Range::above(0.0, m2),
                    if tc.body_mass_kg.is_some() {
                        "a part of body 2 (at most system.m2_kg)"
                    } else {
                        "by default system.m2_kg - release.mass_kg, which must be > 0: give body_mass_kg"
                    },
                )?,
                cda: check(
                    "release.tether_cut.CdA_m2",
                    tc.CdA_m2,
                    Range::closed(0.0, 1e3),
                    "a drag area",
                )?,
                rtol: check(
                    "release.tether_cut.rtol",
                    tc.rtol.unwrap_or(rtol),
                    RTOL,
                    "relative tolerance",
                )?,
            }),
        };
        Ok(ReleaseSpec {
            mass,
            cda,
            interface_altitude: h * 1e3,
            t_max,
            rtol,
            epoch: (y, mo, d, hh, mi, se),
            inclination,
            node,
            u0,
            sweep,
            tether_cut,
        })
    }
}

/// A table of a phase: the times `t_s` (s from the phase's start: at least 2 rows, the first 0, finite,
/// strictly increasing, at most [`MAX_RUN_S`]) and the values of the key `values` (as many rows, each
/// finite; their range is the caller's). Errors name the keys through `k` (`phase[i].t_s[j]`).
fn table<'a>(
    k: &dyn Fn(&str) -> String,
    times: (&str, Option<&'a [f64]>),
    values: (&str, Option<&'a [f64]>),
    law: &str,
) -> Result<(Vec<f64>, Vec<f64>), ParamError> {
    let need = |(name, v): (&str, Option<&'a [f64]>)| -> Result<&'a [f64], ParamError> {
        v.ok_or_else(|| {
            ParamError::choice(
                k(name),
                "(missing)",
                format!("is required with law = \"{law}\" (a table, one value a row)"),
            )
        })
    };
    let t = need(times)?;
    let v = need(values)?;
    if t.len() < 2 {
        return Err(ParamError::choice(
            k(times.0),
            format!("{} row(s)", t.len()),
            "a table needs at least 2 rows",
        ));
    }
    if v.len() != t.len() {
        return Err(ParamError::choice(
            k(values.0),
            format!("{} rows", v.len()),
            format!(
                "must have as many rows as {} ({} rows)",
                k(times.0),
                t.len()
            ),
        ));
    }
    if t[0] != 0.0 {
        return Err(ParamError::new(
            k(&format!("{}[0]", times.0)),
            t[0],
            "must be 0 s (the table's times count from the phase's start)",
        ));
    }
    for j in 1..t.len() {
        let key = k(&format!("{}[{j}]", times.0));
        check(&key, t[j], Range::above(0.0, MAX_RUN_S), "a time, s")?;
        if t[j] <= t[j - 1] {
            return Err(ParamError::new(
                key,
                t[j],
                format!(
                    "must be > {}[{}] = {} s (the times strictly increase)",
                    times.0,
                    j - 1,
                    t[j - 1]
                ),
            ));
        }
    }
    for (j, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(ParamError::new(
                k(&format!("{}[{j}]", values.0)),
                *x,
                "must be a finite number",
            ));
        }
    }
    Ok((t.to_vec(), v.to_vec()))
}

fn law_name(l: PhaseLawName) -> &'static str {
    match l {
        PhaseLawName::Law24 => "law24",
        PhaseLawName::Relay27 => "relay27",
        PhaseLawName::Hold => "hold",
        PhaseLawName::ConstantTension => "constant_tension",
        PhaseLawName::TensionTable => "tension_table",
        PhaseLawName::LengthTable => "length_table",
    }
}
