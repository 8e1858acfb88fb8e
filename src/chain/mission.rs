//! Multi-phase missions (issue 16): the chain flown through a list of phases, each with its tension law
//! and its end event, one after the other without a restart of the model (the chain, its points and the
//! mechanism's mode carry over), and the release of a body at the end.
//!
//! # Phases
//! The first phase is the [`ChainCase`]'s own deployment: its nominal program, tracked by the feedback
//! (23), from the separation to the program's end plus `t_extra`. Each later [`Phase`] has a
//! [`PhaseLaw`]:
//! - [`PhaseLaw::Law24`], [`PhaseLaw::Relay27`]: a nominal program designed at the phase's start by the
//!   project's own tools from the state the chain is in then (length, rate, in-plane and out-of-plane
//!   angles and their rates measured on the chain, [`super::measures::tether_angles`]), on the mission's
//!   design model (the circular orbit of the first phase, as every program of the project), and tracked
//!   by the feedback (23). For the relay the switching time t_n is the root of the relay
//!   boundary-value problem ([`RelayProblem::solve_t_n`]): the program stops with L' = 0 at L_end.
//!   This is an on-board re-plan at each phase: the designed program starts where the chain is, not where
//!   the previous program ended.
//! - [`PhaseLaw::TensionTable`]: a prescribed program, the nominal tension given as a table of time
//!   ([`TabulatedTension`]); its nominal program is built and tracked as for the two laws above, from
//!   the chain's state at the phase's start.
//! - [`PhaseLaw::LengthTable`]: a prescribed program given as a table of length against time
//!   ([`PrescribedLength`]: monotone cubic Hermite L(t), the tension by inverse dynamics of (20)),
//!   built and tracked the same way.
//! - [`PhaseLaw::Constant`]: the brake at a constant force F. While the mechanism moves it brakes with F;
//!   when the rate falls to zero it holds (mode `Locked`) until the tension of the first link exceeds F.
//!   A hold with the brake locked is this law with F above every tension the phase sees (the brake's
//!   holding force); a constant-tension phase is it with F below the tension.
//!
//! Each phase ends at its [`PhaseEnd`]: the designed program's end (plus an extra time), a duration, the
//! released length reaching a value, the rate crossing a value, or the in-plane angle theta of the tether
//! (body 2 seen from body 1, [`in_plane_angle`]) crossing a value. A phase that does not reach its end
//! event within its `t_max` is an error naming the phase.
//!
//! The energy ledger carries over: the brake's work, the rest-length work, the drag work and the
//! insertions' energy are integrated through every phase, so E + W_brake + W_rest + W_drag - W_insert is
//! one invariant over the whole mission.

use super::case::ChainCase;
use super::forces::{Brake, ChainModel, ConstantBrake};
use super::idx_l;
use super::measures::{cm_orbital_axes, tether_angles};
use super::simulate::ChainSpec;
use super::simulate::{
    fly_leg, mode_for, start_state, ChainError, ChainRun, ChainState, Leg, Sample,
};
use crate::control::feedback::Feedback;
use crate::control::laws::{Law24, PrescribedLength, Relay27, TabulatedTension, TensionLaw};
use crate::control::program::{NominalProgram, ProgramSpec, StopCondition};
use crate::control::sampled::Floor;
use crate::design::relay::{RelayError, RelayProblem};
use crate::nominal::{NominalError, NominalModel, NominalState};
use crate::params::ParamError;
use thiserror::Error;

/// The tension law of a phase after the first (module documentation). SI units.
#[derive(Debug, Clone, PartialEq)]
pub enum PhaseLaw {
    /// Law (24) with parameters a, b toward `l_end` (m), its limits `f_min`, `f_max` (N), the program
    /// ending when |L - l_end| <= `delta_l` (m) and |L'| <= `delta_v` (m/s).
    Law24 {
        /// Parameter a of (24).
        a: f64,
        /// Parameter b of (24).
        b: f64,
        /// Target length, m.
        l_end: f64,
        /// Lower limit of the nominal tension, N (None: none).
        f_min: Option<f64>,
        /// Upper limit of the nominal tension, N (None: none).
        f_max: Option<f64>,
        /// Length tolerance of the program's end, m.
        delta_l: f64,
        /// Rate tolerance of the program's end, m/s.
        delta_v: f64,
    },
    /// The relay (27): F_min until t_n, then F_max, t_n solved so that the program stops (L' = 0) at
    /// `l_end` (m).
    Relay27 {
        /// Tension before the switch, N (with `angle`: the lower end of its search).
        f_min: f64,
        /// Tension after the switch, N.
        f_max: f64,
        /// Target length, m.
        l_end: f64,
        /// When given, (theta_end, upper end of F_min): F_min is solved in [`f_min`, upper end] so that
        /// the program stops at the in-plane angle theta_end (rad)
        /// ([`RelayProblem::solve_f_min_for_angle`]).
        angle: Option<(f64, f64)>,
    },
    /// A prescribed nominal tension: the table (`t`, `tension`) of a [`TabulatedTension`] (times in s
    /// from the phase's start, strictly increasing, the first 0; tensions in N, >= 0; piecewise linear,
    /// held at the last value after the table). The nominal program integrates (20)-(22) under it from
    /// the chain's state at the phase's start and stops when L' falls through 0 (as the relay's), and
    /// the chain tracks it with the feedback (23).
    TensionTable {
        /// The rows' times from the phase's start, s.
        t: Vec<f64>,
        /// The rows' tensions, N.
        tension: Vec<f64>,
    },
    /// A prescribed nominal length: the table (`t`, `length`) of a [`PrescribedLength`] (times in s from
    /// the phase's start as for [`PhaseLaw::TensionTable`]; lengths in m, the first within
    /// [`LENGTH_TABLE_START_TOLERANCE`] of the chain's released length at the phase's start). Its
    /// nominal program starts at the table's first length with the chain's measured rate (the first
    /// row's slope) and angles,
    /// integrates (20)-(22) under the inverse-dynamics tension to the table's end, and must need no
    /// negative tension; the chain tracks it with the feedback (23).
    LengthTable {
        /// The rows' times from the phase's start, s.
        t: Vec<f64>,
        /// The rows' lengths, m.
        length: Vec<f64>,
        /// The lengths' key as the user wrote it, for messages (e.g. `phase[1].length_m`).
        key: String,
    },
    /// The brake at a constant force, N (a hold when it exceeds the tension).
    Constant {
        /// Brake force, N.
        force: f64,
    },
}

/// How far the first length of a [`PhaseLaw::LengthTable`] may lie from the chain's released length at
/// the phase's start, as a fraction of that length (0.1 %): the program starts at the table's length,
/// and the feedback (23) meets the difference as a force step p_l Delta l at the phase's start (0.24 N
/// per m with the paper's gains), so a larger one is a mistake in the table, not a program.
pub const LENGTH_TABLE_START_TOLERANCE: f64 = 1e-3;

/// The end event of a phase (module documentation). SI units; angles in rad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PhaseEnd {
    /// The designed program's end plus `extra` seconds (program laws only).
    Program {
        /// Time after the program's end, s (>= 0).
        extra: f64,
    },
    /// A fixed duration, s.
    Duration(f64),
    /// The released length l reaches this value, m.
    Length(f64),
    /// The release rate V_l crosses this value, m/s.
    Rate(f64),
    /// The in-plane angle theta crosses this value, rad ([`in_plane_angle`]).
    Angle(f64),
}

/// A phase after the first.
#[derive(Debug, Clone, PartialEq)]
pub struct Phase {
    /// Name for reports.
    pub name: String,
    /// Its tension law.
    pub law: PhaseLaw,
    /// Its end event.
    pub end: PhaseEnd,
    /// Longest duration, s: the end event must come before.
    pub t_max: f64,
}

/// A mission: the first phase (a chain case) and the phases after it.
#[derive(Clone)]
pub struct Mission {
    /// The first phase: deployment from the separation, tracked program, chain settings. Its
    /// `spec.n_final` and `spec.pos_scale` must suit the whole mission's longest length.
    pub first: ChainCase,
    /// The phases after the first.
    pub phases: Vec<Phase>,
    /// Name of the first phase.
    pub first_name: String,
    /// Longest length any phase aims at, m (for the validation of the chain settings).
    pub l_max: f64,
}

/// What one phase did.
#[derive(Debug, Clone, PartialEq)]
pub struct PhaseRecord {
    /// Name.
    pub name: String,
    /// Start and end time, s.
    pub t_start: f64,
    /// End time, s.
    pub t_end: f64,
    /// The state the phase started from, as the nominal model sees it (measured on the chain).
    pub start: NominalState,
    /// The designed program's parameters ([`TensionLaw::parameters`]: law (24): a, b, L_end; relay:
    /// F_min, F_max, t_n; tension table: its rows, end and tensions), the force for a constant brake.
    pub design: Vec<(&'static str, f64)>,
    /// End time of the designed program, s.
    pub program_end: Option<f64>,
    /// Whether the end event (rather than the duration) ended the phase.
    pub by_event: bool,
    /// Index of the phase's first and one past its last sample in the mission's run.
    pub samples: (usize, usize),
    /// The largest |l - L| and |V_l - V| against the phase's program, m and m/s (0 without one).
    pub max_errors: (f64, f64),
}

/// A flown mission.
#[derive(Debug, Clone)]
pub struct MissionRun {
    /// Every sample, insertion and switch of every phase, in time order.
    pub run: ChainRun,
    /// One record per phase, the first one first.
    pub phases: Vec<PhaseRecord>,
    /// The chain at the end of the last phase.
    pub end: ChainState,
    /// The chain at the start of the last phase (to fly the last phase again with another end, e.g. for
    /// a sweep of the release angle).
    pub last_start: ChainState,
}

/// Failure of a mission.
#[derive(Debug, Clone, Error)]
pub enum MissionError {
    /// A phase's program could not be designed or built.
    #[error("phase {index} ({name}): program: {source}")]
    Program {
        /// Index of the phase (0: the first).
        index: usize,
        /// Its name.
        name: String,
        /// Why.
        #[source]
        source: Box<NominalError>,
    },
    /// The relay boundary-value problem of a phase has no solution.
    #[error("phase {index} ({name}): relay design: {source}")]
    Relay {
        /// Index of the phase.
        index: usize,
        /// Its name.
        name: String,
        /// Why.
        #[source]
        source: Box<RelayError>,
    },
    /// A phase's parameters are out of range.
    #[error("phase {index} ({name}): {source}")]
    Value {
        /// Index of the phase.
        index: usize,
        /// Its name.
        name: String,
        /// Which value and why.
        #[source]
        source: ParamError,
    },
    /// The chain simulation of a phase failed.
    #[error("phase {index} ({name}): {source}")]
    Chain {
        /// Index of the phase.
        index: usize,
        /// Its name.
        name: String,
        /// Why.
        #[source]
        source: Box<ChainError>,
    },
    /// A phase's end event did not come within its longest duration.
    #[error(
        "phase {index} ({name}): its end ({end}) did not come within t_max = {t_max} s (from t = {t_start} s to {t_reached} s; {seen})"
    )]
    NotReached {
        /// Index of the phase.
        index: usize,
        /// Its name.
        name: String,
        /// The end event, as text.
        end: String,
        /// Longest duration, s.
        t_max: f64,
        /// Start time, s.
        t_start: f64,
        /// Time reached, s.
        t_reached: f64,
        /// What the watched quantity did.
        seen: String,
    },
}

/// The in-plane angle theta of the tether at a sample, rad: the direction from body 2 toward body 1 in
/// the centre of mass's orbital axes, theta = asin(e_y) (the nominal model's theta: positive with body 2
/// behind the local vertical, negative with it ahead).
pub fn sample_angle(s: &Sample) -> f64 {
    tether_angles(s).0 .0
}

/// The in-plane angle theta of the tether ([`sample_angle`]) of the model's state `y` at time `t`, rad:
/// from body 1, body 2 and the centre of mass of all points.
pub fn in_plane_angle(model: &ChainModel<'_>, t: f64, y: &[f64]) -> f64 {
    let n = model.chain.n();
    let (r1, _) = model.absolute(t, y, 0);
    let (r2, _) = model.absolute(t, y, n - 1);
    let mt: f64 = model.chain.masses.iter().sum();
    let mut cm = [0.0; 3];
    let mut cm_v = [0.0; 3];
    for k in 0..n {
        let (r, v) = model.absolute(t, y, k);
        for j in 0..3 {
            cm[j] += model.chain.masses[k] * r[j] / mt;
            cm_v[j] += model.chain.masses[k] * v[j] / mt;
        }
    }
    let probe = Sample {
        t,
        n,
        l: 0.0,
        v_l: 0.0,
        t0: 0.0,
        body1: [r1[0], r1[1], r1[2], 0.0, 0.0, 0.0],
        body2: [r2[0], r2[1], r2[2], 0.0, 0.0, 0.0],
        cm,
        cm_v,
        energy: 0.0,
        w_brake: 0.0,
        w_rest: 0.0,
        w_drag: 0.0,
        w_insert: 0.0,
        mode: super::simulate::MechanismMode::Release,
        points: Vec::new(),
    };
    let [_, yax, _] = cm_orbital_axes(&probe);
    let d: [f64; 3] = std::array::from_fn(|j| r1[j] - r2[j]);
    let dn = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    ((d[0] * yax[0] + d[1] * yax[1] + d[2] * yax[2]) / dn)
        .clamp(-1.0, 1.0)
        .asin()
}

/// The nominal model's state of the chain at a sample: the released length and rate and the tether's
/// angles and their rates ([`tether_angles`]).
pub fn nominal_state(s: &Sample) -> NominalState {
    let ((theta, beta), (theta_dot, beta_dot)) = tether_angles(s);
    NominalState {
        l: s.l,
        l_dot: s.v_l,
        theta,
        theta_dot,
        beta,
        beta_dot,
    }
}

impl PhaseEnd {
    fn describe(&self) -> String {
        match self {
            PhaseEnd::Program { extra } => format!("the program's end + {extra} s"),
            PhaseEnd::Duration(d) => format!("a duration of {d} s"),
            PhaseEnd::Length(l) => format!("l = {} km", l * 1e-3),
            PhaseEnd::Rate(v) => format!("V_l = {v} m/s"),
            PhaseEnd::Angle(a) => format!("theta = {:.3} deg", a.to_degrees()),
        }
    }
}

impl Mission {
    /// Fly the mission, calling `progress(t)` after each step.
    pub fn fly(&self, mut progress: impl FnMut(f64)) -> Result<MissionRun, MissionError> {
        let first = &self.first;
        let name0 = self.first_name.clone();
        let chain_err = |index: usize, name: &str| {
            let name = name.to_string();
            move |source: ChainError| MissionError::Chain {
                index,
                name: name.clone(),
                source: Box::new(source),
            }
        };
        let prog = first
            .deployment
            .program()
            .map_err(|source| MissionError::Program {
                index: 0,
                name: name0.clone(),
                source: Box::new(source),
            })?;
        let mut spec = first.spec.clone();
        spec.t_end = prog.t_end() + first.t_extra;
        spec.validate(self.l_max)
            .map_err(|e| chain_err(0, &name0)(e.into()))?;
        let sep = &first.separation;
        let mut state = start_state(&spec, sep).map_err(chain_err(0, &name0))?;
        let fb = Feedback::new(&prog, spec.gains.0, spec.gains.1, spec.sys.rho());
        state.mode = mode_for(
            state.mode,
            fb.force(state.t, state.y[idx_l(2)], state.y[idx_l(2) + 1]),
            &Floor::constant(spec.f_min),
            state.y[idx_l(2) + 1],
            0.0,
        );
        let mut run = ChainRun {
            samples: Vec::new(),
            insertions: Vec::new(),
            switches: Vec::new(),
            steps: 0,
            step_extremes: (0.0, 0.0),
        };
        let t0 = state.t;
        let start0 = NominalState {
            l: sep.l0,
            l_dot: sep.v0,
            ..first.deployment.initial
        };
        fly_leg(
            &spec,
            &fb,
            None,
            &mut state,
            &Leg {
                t_end: spec.t_end,
                stop: None,
            },
            &mut run,
            &mut progress,
        )
        .map_err(chain_err(0, &name0))?;
        let mut records = vec![PhaseRecord {
            name: name0,
            t_start: t0,
            t_end: state.t,
            start: start0,
            design: first.deployment.law.parameters(),
            program_end: Some(prog.t_end()),
            by_event: false,
            samples: (0, run.samples.len()),
            max_errors: run.step_extremes,
        }];
        let model = first.deployment.model;
        let rtol = first.deployment.spec.rtol;
        let mut last_start = state.clone();
        for (i, ph) in self.phases.iter().enumerate() {
            let index = i + 1;
            last_start = state.clone();
            let rec = fly_phase(
                &spec,
                &model,
                rtol,
                ph,
                index,
                &mut state,
                &mut run,
                &mut progress,
            )?;
            records.push(rec);
        }
        run.step_extremes = records.iter().fold((0.0, 0.0), |a, r| {
            (a.0.max(r.max_errors.0), a.1.max(r.max_errors.1))
        });
        Ok(MissionRun {
            run,
            phases: records,
            end: state,
            last_start,
        })
    }
}

/// The last sample of a run as the state a new phase starts from.
fn last_sample(run: &ChainRun) -> &Sample {
    run.samples.last().expect("a flown leg ends with a sample")
}

/// Fly one phase after the first from `state` (its design from the chain's state there), appending to
/// `run`; `index` and the phase's name label its errors. On return `state` is the chain at the phase's
/// end. Public so that a study can fly the last phase again from [`MissionRun::last_start`] with another
/// end event.
#[allow(clippy::too_many_arguments)]
pub fn fly_phase(
    spec: &ChainSpec,
    model: &NominalModel,
    rtol: f64,
    ph: &Phase,
    index: usize,
    state: &mut ChainState,
    run: &mut ChainRun,
    progress: impl FnMut(f64),
) -> Result<PhaseRecord, MissionError> {
    let name = ph.name.clone();
    let verr = |source: ParamError| MissionError::Value {
        index,
        name: name.clone(),
        source,
    };
    crate::params::positive("t_max", ph.t_max).map_err(verr)?;
    let t_start = state.t;
    let first_sample = run.samples.len();
    let start = nominal_state(last_sample(run));
    // the relay's problem and program start at rest at worst (a hold leaves V_l = 0, never below)
    let mut s0 = start;
    if matches!(ph.law, PhaseLaw::Relay27 { .. }) {
        s0.l_dot = s0.l_dot.max(0.0);
    }
    let t_limit = t_start + ph.t_max;
    // the designed program, if the law has one
    let law_box: Option<Box<dyn TensionLaw>> = match &ph.law {
        PhaseLaw::Law24 {
            a,
            b,
            l_end,
            f_min,
            f_max,
            ..
        } => Some(Box::new(
            Law24::new(
                *a,
                *b,
                *l_end,
                model.orbit.omega(),
                model.sys,
                *f_min,
                *f_max,
            )
            .map_err(verr)?,
        )),
        PhaseLaw::Relay27 {
            f_min,
            f_max,
            l_end,
            angle,
        } => {
            let problem =
                RelayProblem::from_state(*model, s0, t_start, *f_min, *l_end, t_limit, rtol)
                    .map_err(verr)?;
            let relay_err = |source| MissionError::Relay {
                index,
                name: name.clone(),
                source: Box::new(source),
            };
            let (f_min, sol) = match angle {
                None => (*f_min, problem.solve_t_n(*f_max).map_err(relay_err)?),
                Some((theta, hi)) => {
                    let (p, sol) = problem
                        .solve_f_min_for_angle(*f_max, *theta, *f_min, *hi)
                        .map_err(relay_err)?;
                    (p.f_min, sol)
                }
            };
            Some(Box::new(
                Relay27::new(f_min, *f_max, sol.end.t_n).map_err(verr)?,
            ))
        }
        PhaseLaw::TensionTable { t, tension } => Some(Box::new(
            TabulatedTension::new(t_start, t.clone(), tension.clone()).map_err(verr)?,
        )),
        PhaseLaw::LengthTable { t, length, key } => {
            let tol = LENGTH_TABLE_START_TOLERANCE * start.l;
            let off = (length[0] - start.l).abs();
            if off > tol || off.is_nan() {
                return Err(verr(ParamError::new(
                    format!("{key}[0]"),
                    length[0],
                    format!(
                        "must be within {tol:.3} m (0.1 %) of the chain's released length at the \
                         phase's start, {:.3} m",
                        start.l
                    ),
                )));
            }
            // the first slope is the chain's rate: the program starts on the chain's state
            let law = PrescribedLength::new(
                *model,
                t_start,
                t.clone(),
                length.clone(),
                Some(start.l_dot),
            )
            .map_err(verr)?;
            if law.t_end() > t_limit {
                return Err(verr(ParamError::new(
                    "t_max_s",
                    ph.t_max,
                    format!("must cover the length table, {} s", law.t_end() - t_start),
                )));
            }
            // the program starts on the table: its first length and rate
            let (l, v, _) = law.length(t_start);
            s0.l = l;
            s0.l_dot = v;
            Some(Box::new(law))
        }
        PhaseLaw::Constant { force } => {
            crate::params::non_negative("F", *force).map_err(verr)?;
            None
        }
    };
    let stop_cond = match &ph.law {
        PhaseLaw::Law24 {
            l_end,
            delta_l,
            delta_v,
            ..
        } => StopCondition::LengthAndRate {
            l_end: *l_end,
            delta_l: *delta_l,
            delta_v: *delta_v,
        },
        PhaseLaw::LengthTable { .. } => StopCondition::Time,
        _ => StopCondition::RateZero,
    };
    // a length table's program ends with the table
    let program_t_max = match &ph.law {
        PhaseLaw::LengthTable { t, .. } => t_start + t[t.len() - 1],
        _ => t_limit,
    };
    let program = match &law_box {
        Some(law) => Some(
            NominalProgram::build(
                model,
                law.as_ref(),
                &s0,
                &ProgramSpec {
                    stop: stop_cond,
                    t0: t_start,
                    t_max: program_t_max,
                    rtol,
                },
            )
            .map_err(|source| MissionError::Program {
                index,
                name: name.clone(),
                source: Box::new(source),
            })?,
        ),
        None => None,
    };
    if let (PhaseLaw::LengthTable { key, .. }, Some(p)) = (&ph.law, &program) {
        // a tether only pulls: the inverse dynamics must not ask for a push
        if let Some(k) = p.knots().iter().find(|k| k.f_n < 0.0) {
            return Err(verr(ParamError::new(
                key.clone(),
                k.f_n,
                format!(
                    "the length program needs this tension (N) at t = {:.1} s from the phase's \
                     start (L = {:.1} m), < 0: a tether only pulls; slow the table's acceleration",
                    k.t - t_start,
                    k.l()
                ),
            )));
        }
    }
    let fb = program
        .as_ref()
        .map(|p| Feedback::new(p, spec.gains.0, spec.gains.1, spec.sys.rho()));
    let constant = match ph.law {
        PhaseLaw::Constant { force } => ConstantBrake(force),
        _ => ConstantBrake(0.0),
    };
    let brake: &dyn Brake = match &fb {
        Some(f) => f,
        None => &constant,
    };
    let (t_end, stop_value) = match ph.end {
        PhaseEnd::Program { extra } => {
            let p = program.as_ref().ok_or_else(|| {
                verr(ParamError::new(
                    "end",
                    extra,
                    "a constant brake has no program to end with: give a duration, a length, a rate or an angle",
                ))
            })?;
            crate::params::non_negative("extra", extra).map_err(verr)?;
            ((p.t_end() + extra).min(t_limit), None)
        }
        PhaseEnd::Duration(d) => {
            crate::params::positive("duration", d).map_err(verr)?;
            ((t_start + d).min(t_limit), None)
        }
        PhaseEnd::Length(v) | PhaseEnd::Rate(v) | PhaseEnd::Angle(v) => {
            crate::params::finite("end value", v).map_err(verr)?;
            (t_limit, Some(v))
        }
    };
    let end = ph.end;
    let stop_fn = move |m: &ChainModel<'_>, t: f64, y: &[f64]| -> f64 {
        let il = idx_l(m.chain.n());
        match (end, stop_value) {
            (PhaseEnd::Length(v), Some(_)) => y[il] - v,
            (PhaseEnd::Rate(v), Some(_)) => y[il + 1] - v,
            (PhaseEnd::Angle(v), Some(_)) => in_plane_angle(m, t, y) - v,
            _ => 1.0,
        }
    };
    // the mechanism's mode for this phase's brake at its start (a jump of the brake force is no crossing
    // the events could see)
    let floor = Floor::constant(spec.f_min);
    {
        let il = idx_l(state.chain.n());
        let model_l = ChainModel {
            params: &spec.params,
            chain: &state.chain,
            mechanism: super::forces::Mechanism::Locked,
            reference: spec.reference(),
        };
        let f = brake.force(state.t, state.y[il], state.y[il + 1]);
        state.mode = mode_for(
            state.mode,
            f,
            &floor,
            state.y[il + 1],
            model_l.tension(&state.y, 0),
        );
    }
    let mut leg_spec = spec.clone();
    leg_spec.t_end = t_end;
    run.step_extremes = (0.0, 0.0);
    let seen_start = last_sample(run).clone();
    let by_event = fly_leg(
        &leg_spec,
        brake,
        None,
        state,
        &Leg {
            t_end,
            stop: if stop_value.is_some() {
                Some(&stop_fn)
            } else {
                None
            },
        },
        run,
        progress,
    )
    .map_err(|source| MissionError::Chain {
        index,
        name: name.clone(),
        source: Box::new(source),
    })?;
    if stop_value.is_some() && !by_event {
        let s1 = last_sample(run);
        let seen = match end {
            PhaseEnd::Length(_) => format!("l went from {:.1} m to {:.1} m", seen_start.l, s1.l),
            PhaseEnd::Rate(_) => format!(
                "V_l went from {:.4} m/s to {:.4} m/s",
                seen_start.v_l, s1.v_l
            ),
            _ => format!(
                "theta went from {:.2} deg to {:.2} deg",
                sample_angle(&seen_start).to_degrees(),
                sample_angle(s1).to_degrees()
            ),
        };
        return Err(MissionError::NotReached {
            index,
            name,
            end: end.describe(),
            t_max: ph.t_max,
            t_start,
            t_reached: state.t,
            seen,
        });
    }
    Ok(PhaseRecord {
        name,
        t_start,
        t_end: state.t,
        start: s0,
        design: law_box.as_ref().map_or_else(
            || match ph.law {
                PhaseLaw::Constant { force } => vec![("F_N", force)],
                _ => Vec::new(),
            },
            |l| l.parameters(),
        ),
        program_end: program.as_ref().map(|p| p.t_end()),
        by_event,
        samples: (first_sample, run.samples.len()),
        max_errors: run.step_extremes,
    })
}
