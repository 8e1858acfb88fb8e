//! The nominal deployment program: eqs. (20)-(22) integrated under a tension law from the separation to a
//! stop condition, kept as a dense, interpolable record of L, V, F_n, theta, beta versus t.
//!
//! It is the reference of the feedback law (23) in the chain model. Every switch of the law (the clamp of
//! (26), the relay instant of (27)) and the stop condition are located as events: the integration restarts
//! at each switch with the new smooth right-hand side.
//!
//! Dense output: cubic Hermite interpolation between accepted steps, from the state and its derivative at
//! both ends (error O(h^4) per step, below the integration tolerance at the step sizes taken).

use super::laws::TensionLaw;
use crate::nominal::{tolerances, NominalError, NominalModel, NominalState, STATE_LEN};
use crate::params::ParamError;
use crate::solver::{Control, Events, Settings, StopReason};

/// When the deployment is considered finished.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StopCondition {
    /// At a fixed time (s).
    Time,
    /// When |L - L_end| <= delta_l (m) and |V| <= delta_v (m/s) hold together.
    LengthAndRate {
        /// Target length, m.
        l_end: f64,
        /// Length tolerance, m.
        delta_l: f64,
        /// Rate tolerance, m/s.
        delta_v: f64,
    },
    /// When the release rate V returns to zero (falls through 0).
    RateZero,
}

/// Settings of a nominal program.
#[derive(Debug, Clone, PartialEq)]
pub struct ProgramSpec {
    /// The stop condition.
    pub stop: StopCondition,
    /// Start time, s.
    pub t0: f64,
    /// Latest end time, s (the end time for [`StopCondition::Time`]).
    pub t_max: f64,
    /// Relative tolerance of the integration (absolute ones from [`crate::nominal::tolerances`]).
    pub rtol: f64,
}

/// A switch of the tension law, located as an event.
#[derive(Debug, Clone, PartialEq)]
pub struct SwitchEvent {
    /// Time, s.
    pub t: f64,
    /// Mode left.
    pub from: &'static str,
    /// Mode entered.
    pub to: &'static str,
    /// Length at the switch, m.
    pub l: f64,
    /// Rate at the switch, m/s.
    pub v: f64,
}

/// How the program ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProgramEnd {
    /// The stop condition was met.
    Stopped,
    /// t_max was reached first.
    TimeLimit,
}

#[derive(Debug, Clone)]
struct Knot {
    t: f64,
    y: [f64; STATE_LEN],
    dy: [f64; STATE_LEN],
}

#[derive(Debug, Clone)]
struct Segment {
    mode: usize,
    knots: Vec<Knot>,
}

/// Where the last lookup of [`NominalProgram::at_from`] fell: its segment and knot interval (indices; the
/// default starts at the first). A run keeps one so that successive lookups at nearby times skip the
/// searches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ProgramCursor {
    /// Index of the segment.
    pub segment: usize,
    /// Index of the knot ending the interval (>= 1).
    pub knot: usize,
}

impl Default for ProgramCursor {
    fn default() -> Self {
        Self {
            segment: 0,
            knot: 1,
        }
    }
}

/// One interpolated point of a program (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProgramPoint {
    /// Time, s.
    pub t: f64,
    /// State `[L, L', theta, theta', beta, beta', W]`.
    pub y: [f64; STATE_LEN],
    /// Nominal tension F_n, N.
    pub f_n: f64,
    /// Mode of the law.
    pub mode: usize,
}

impl ProgramPoint {
    /// Length L, m.
    pub fn l(&self) -> f64 {
        self.y[0]
    }
    /// Rate V = L', m/s.
    pub fn v(&self) -> f64 {
        self.y[1]
    }
}

/// A nominal program: the dense record of a deployment under one law.
pub struct NominalProgram<'a> {
    model: NominalModel,
    law: &'a dyn TensionLaw,
    segments: Vec<Segment>,
    /// Switches of the law, in time order.
    pub switches: Vec<SwitchEvent>,
    /// How it ended.
    pub end: ProgramEnd,
    /// Accepted steps in all.
    pub steps: usize,
}

impl<'a> NominalProgram<'a> {
    /// Integrate `model` under `law` from `s0` as `spec` says.
    pub fn build(
        model: &NominalModel,
        law: &'a dyn TensionLaw,
        s0: &NominalState,
        spec: &ProgramSpec,
    ) -> Result<Self, NominalError> {
        if let StopCondition::LengthAndRate {
            l_end,
            delta_l,
            delta_v,
        } = spec.stop
        {
            crate::params::positive("stop.L_end", l_end)?;
            crate::params::positive("stop.delta_l", delta_l)?;
            crate::params::positive("stop.delta_V", delta_v)?;
            model.sys.check_length("stop.L_end", l_end)?;
        }
        if !(spec.t_max.is_finite() && spec.t_max > spec.t0) {
            return Err(ParamError::new(
                "stop.t_max",
                spec.t_max,
                "must be finite and after the start time",
            )
            .into());
        }
        let settings = Settings::new(tolerances(spec.rtol));
        let nsw = law.switch_count();
        let stop_index = nsw; // the stop condition is the root function after the law's switches
        let mut state = *s0;
        let mut t = spec.t0;
        let mut w = 0.0;
        let mut y_full = {
            let mut y = [0.0; STATE_LEN];
            y[..6].copy_from_slice(&s0.to_array());
            y
        };
        let mut mode = law.initial_mode(t, &y_full);
        let mut segments = Vec::new();
        let mut switches = Vec::new();
        let mut steps = 0;
        let end = loop {
            let mut knots: Vec<Knot> = Vec::new();
            let knot_at = |t: f64, y: &[f64]| {
                let mut yy = [0.0; STATE_LEN];
                yy.copy_from_slice(y);
                let mut dy = [0.0; STATE_LEN];
                model.rhs(y, law.tension(mode, t, y), &mut dy);
                Knot { t, y: yy, dy }
            };
            knots.push(knot_at(t, &y_full));
            let roots = |t: f64, y: &[f64], g: &mut [f64]| {
                law.switches(mode, t, y, &mut g[..nsw]);
                g[nsw] = match spec.stop {
                    StopCondition::Time => 1.0,
                    StopCondition::LengthAndRate {
                        l_end,
                        delta_l,
                        delta_v,
                    } => ((y[0] - l_end).abs() / delta_l).max(y[1].abs() / delta_v) - 1.0,
                    StopCondition::RateZero => y[1],
                };
            };
            let out = model.integrate_from(
                &state,
                w,
                (t, spec.t_max),
                &settings,
                |t, y| law.tension(mode, t, y),
                Events {
                    roots,
                    count: nsw + 1,
                },
                |v| {
                    knots.push(knot_at(v.t, v.y));
                    Control::Continue
                },
            )?;
            steps += out.steps;
            segments.push(Segment { mode, knots });
            t = out.t;
            y_full.copy_from_slice(&out.y);
            state = NominalState::from_slice(&out.y);
            w = out.y[6];
            match out.reason {
                StopReason::EndTime => {
                    break if spec.stop == StopCondition::Time {
                        ProgramEnd::Stopped
                    } else {
                        ProgramEnd::TimeLimit
                    }
                }
                StopReason::Root { index } if index == stop_index => break ProgramEnd::Stopped,
                StopReason::Root { index } => {
                    let next = law.next_mode(mode, index, t, &y_full);
                    switches.push(SwitchEvent {
                        t,
                        from: law.mode_name(mode),
                        to: law.mode_name(next),
                        l: y_full[0],
                        v: y_full[1],
                    });
                    mode = next;
                    // a switch at the latest end time (a table's last row there): nothing is left
                    if t >= spec.t_max {
                        break if spec.stop == StopCondition::Time {
                            ProgramEnd::Stopped
                        } else {
                            ProgramEnd::TimeLimit
                        };
                    }
                }
                StopReason::Observer => unreachable!("the program's observer never stops"),
            }
        };
        Ok(Self {
            model: *model,
            law,
            segments,
            switches,
            end,
            steps,
        })
    }

    /// The model the program was built with.
    pub fn model(&self) -> &NominalModel {
        &self.model
    }

    /// The law.
    pub fn law(&self) -> &dyn TensionLaw {
        self.law
    }

    /// Start time, s.
    pub fn t_start(&self) -> f64 {
        self.segments[0].knots[0].t
    }

    /// End time, s.
    pub fn t_end(&self) -> f64 {
        self.segments
            .last()
            .and_then(|s| s.knots.last())
            .map_or(self.t_start(), |k| k.t)
    }

    /// The program at time `t` (clamped to the recorded interval). At a switch instant the point after the
    /// switch is returned.
    pub fn at(&self, t: f64) -> ProgramPoint {
        self.at_from(t, &mut ProgramCursor::default())
    }

    /// [`Self::at`] with a cursor: the segment and knot interval of the last lookup are tried first (then
    /// the next interval), and searched for only when `t` lies in neither; the cursor is left at the
    /// interval used. The point returned is bitwise that of [`Self::at`] whatever the cursor holds: the
    /// interval is accepted only where the searches of [`Self::at`] would find it.
    pub fn at_from(&self, t: f64, cursor: &mut ProgramCursor) -> ProgramPoint {
        let t = t.clamp(self.t_start(), self.t_end());
        let starts_by = |si: usize| self.segments[si].knots[0].t <= t;
        let nseg = self.segments.len();
        // the last segment starting at or before t (the first if none does)
        let seg_holds = |si: usize| {
            si < nseg && (si == 0 || starts_by(si)) && (si + 1 == nseg || !starts_by(si + 1))
        };
        if !seg_holds(cursor.segment) {
            cursor.segment = self
                .segments
                .partition_point(|s| s.knots[0].t <= t)
                .saturating_sub(1);
            cursor.knot = 1;
        }
        let seg = &self.segments[cursor.segment];
        let k = &seg.knots;
        let last = k.len().max(2) - 1;
        // the interval (i - 1, i) that the clamped count of knots at or before t gives
        let knot_holds = |i: usize| {
            (1..=last).contains(&i) && (i == 1 || k[i - 1].t <= t) && (i == last || k[i].t > t)
        };
        if !knot_holds(cursor.knot) {
            cursor.knot = if knot_holds(cursor.knot + 1) {
                cursor.knot + 1
            } else {
                k.partition_point(|kn| kn.t <= t).clamp(1, last)
            };
        }
        let i = cursor.knot;
        let y = if k.len() == 1 {
            k[0].y
        } else {
            hermite(&k[i - 1], &k[i], t)
        };
        ProgramPoint {
            t,
            y,
            f_n: self.law.tension(seg.mode, t, &y),
            mode: seg.mode,
        }
    }

    /// The accepted-step points (with the switch instants), in time order: the program's own knots.
    pub fn knots(&self) -> Vec<ProgramPoint> {
        self.segments
            .iter()
            .flat_map(|s| {
                s.knots.iter().map(move |k| ProgramPoint {
                    t: k.t,
                    y: k.y,
                    f_n: self.law.tension(s.mode, k.t, &k.y),
                    mode: s.mode,
                })
            })
            .collect()
    }

    /// The final point.
    pub fn last(&self) -> ProgramPoint {
        let s = self.segments.last().expect("a program has a segment");
        let k = s.knots.last().expect("a segment has a knot");
        ProgramPoint {
            t: k.t,
            y: k.y,
            f_n: self.law.tension(s.mode, k.t, &k.y),
            mode: s.mode,
        }
    }

    /// Extremes along the knots: (min V, max V, min F_n, max F_n) in m/s and N.
    pub fn extremes(&self) -> (f64, f64, f64, f64) {
        let mut e = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for p in self.knots() {
            e.0 = e.0.min(p.v());
            e.1 = e.1.max(p.v());
            e.2 = e.2.min(p.f_n);
            e.3 = e.3.max(p.f_n);
        }
        e
    }
}

fn hermite(a: &Knot, b: &Knot, t: f64) -> [f64; STATE_LEN] {
    let mut out = [0.0; STATE_LEN];
    crate::numerics::hermite(a.t, &a.y, &a.dy, b.t, &b.y, &b.dy, t, &mut out);
    out
}

/// Integrate a program without keeping it: convenience for callers that need only the end point.
pub fn end_point(
    model: &NominalModel,
    law: &dyn TensionLaw,
    s0: &NominalState,
    spec: &ProgramSpec,
) -> Result<(ProgramPoint, ProgramEnd), NominalError> {
    let p = NominalProgram::build(model, law, s0, spec)?;
    Ok((p.last(), p.end))
}

/// A nominal deployment as typed values: the model, the tension law, the separation state, the program
/// settings and the end length the deployment aims at. It is what a nominal scenario describes and what
/// the chain model follows ([`crate::chain::case::ChainCase`]); [`Deployment::program`] builds its program.
#[derive(Clone)]
pub struct Deployment {
    /// The model (20)-(22).
    pub model: NominalModel,
    /// The tension law.
    pub law: std::sync::Arc<dyn TensionLaw>,
    /// The state at the start `spec.t0`.
    pub initial: NominalState,
    /// Program settings (stop condition, start, latest end, tolerance).
    pub spec: ProgramSpec,
    /// End length the deployment aims at, m.
    pub l_end: f64,
}

impl Deployment {
    /// Build the nominal program ([`NominalProgram::build`]).
    pub fn program(&self) -> Result<NominalProgram<'_>, NominalError> {
        NominalProgram::build(&self.model, self.law.as_ref(), &self.initial, &self.spec)
    }
}
