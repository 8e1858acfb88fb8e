//! The sampled controller of `control::sampled` on the chain: the held (zero-order hold, delayed,
//! actuator-shaped) brake force as the mechanism's [`Brake`], the passive floor as the brake of the `Free`
//! mode, and [`simulate_sampled`], which integrates between the controller's instants (samples,
//! applications of delayed commands, ends of the actuator's slew phase) and never steps across one.
//!
//! Between two instants the brake force is a known smooth function of time (the actuator's closed form),
//! so every integrator of the chain integrates it as it integrates the continuous law; the integration is
//! restarted at every instant with the new held force. The brake's work W_brake is integrated in the
//! right-hand side as for the continuous law, so the energy ledger is unchanged.

use super::forces::Brake;
use super::simulate::{simulate_inner, ChainError, ChainRun, ChainSpec, Separation};
use crate::control::sampled::{Actuator, ControllerSpec, Floor, Record, SampledController};

/// The held brake force between two instants: the actuator's output a(t) (N), independent of the
/// mechanism's state; the program (nominal length and rate, breakpoints) is the law's.
pub struct HeldBrake<'f> {
    /// The actuator over the current interval.
    pub actuator: Actuator,
    /// The continuous law the controller samples (for its program).
    pub law: &'f dyn Brake,
}

impl Brake for HeldBrake<'_> {
    fn force(&self, t: f64, _l: f64, _v: f64) -> f64 {
        self.actuator.output(t)
    }
    fn gradient(&self, _t: f64, _l: f64, _v: f64) -> (f64, f64) {
        (0.0, 0.0)
    }
    fn breakpoints(&self) -> Vec<f64> {
        self.law.breakpoints()
    }
    fn nominal(&self, t: f64) -> Option<(f64, f64)> {
        self.law.nominal(t)
    }
}

/// The passive floor F_0 + k V_l^2 (N) as a brake: the force of the `Free` mode under a sampled
/// controller.
pub struct FloorBrake(pub Floor);

impl Brake for FloorBrake {
    fn force(&self, _t: f64, _l: f64, v: f64) -> f64 {
        self.0.at(v)
    }
    fn gradient(&self, _t: f64, _l: f64, v: f64) -> (f64, f64) {
        (0.0, self.0.slope(v))
    }
}

/// A sampled controller driving a continuous law (23) (`law`, evaluated at the samples on the measured
/// values): what the simulation loop asks of it.
pub struct SampledLoop<'f> {
    /// The discrete controller.
    pub controller: SampledController,
    /// The law it samples.
    pub law: &'f dyn Brake,
    v_start: f64,
}

impl<'f> SampledLoop<'f> {
    /// The loop at the start time `t0` (s) of a run whose mechanism starts at (l0, v0) (m, m/s): the
    /// actuator at rest at the law's zero-error force (on the program's length and rate at `t0`, or on
    /// (l0, v0) for a law without a program); the first sample is taken by [`Self::advance`] at `t0`.
    pub fn new(spec: ControllerSpec, law: &'f dyn Brake, t0: f64, l0: f64, v0: f64) -> Self {
        let (ln, vn) = law.nominal(t0).unwrap_or((l0, v0));
        let f_start = law.force(t0, ln, vn);
        Self {
            controller: SampledController::new(spec, t0, f_start),
            law,
            v_start: vn,
        }
    }

    /// Act at the instant `t` with the true mechanism state (l, V_l).
    pub fn advance(&mut self, t: f64, l: f64, v: f64) {
        let law = self.law;
        self.controller
            .advance(t, l, v, self.v_start, &|tk, lm, vm| law.force(tk, lm, vm));
    }

    /// The next instant, s.
    pub fn next_instant(&self) -> f64 {
        self.controller.next_instant()
    }

    /// The brake force held until the next instant.
    pub fn held(&self) -> HeldBrake<'f> {
        HeldBrake {
            actuator: self.controller.actuator,
            law: self.law,
        }
    }

    /// The brake's passive floor.
    pub fn floor(&self) -> Floor {
        self.controller.spec.floor()
    }
}

/// Simulate the chain as [`super::simulate::simulate`] does, with the law `law` (23) sampled by the
/// controller `ctl` instead of applied continuously (module documentation); returns the run and the
/// controller's record of every sample. `spec.f_min` is replaced by the controller's passive floor.
pub fn simulate_sampled(
    spec: &ChainSpec,
    law: &dyn Brake,
    ctl: &ControllerSpec,
    sep: &Separation,
    l_end: f64,
    progress: impl FnMut(f64),
) -> Result<(ChainRun, Vec<Record>), ChainError> {
    ctl.validate()?;
    let t0 = super::simulate::start_time(sep);
    let mut sampled = SampledLoop::new(*ctl, law, t0, sep.l0, sep.v0);
    let run = simulate_inner(spec, law, Some(&mut sampled), sep, l_end, progress)?;
    Ok((run, sampled.controller.log))
}
