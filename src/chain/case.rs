//! A chain case: everything one simulation of the distributed model needs, as typed values (no files):
//! the nominal deployment whose program the mechanism follows, the chain settings, the separation and the
//! time simulated after the program's end. [`ChainCase::run`] builds the program and simulates the chain.

use super::controller::simulate_sampled;
use super::simulate::{simulate, ChainError, ChainRun, ChainSpec, Separation};
use crate::control::feedback::Feedback;
use crate::control::program::{Deployment, NominalProgram};
use crate::control::sampled::{ControllerSpec, Record};
use crate::nominal::NominalError;
use thiserror::Error;

/// A chain case (module documentation).
#[derive(Clone)]
pub struct ChainCase {
    /// The nominal deployment: its program drives the feedback law (23).
    pub deployment: Deployment,
    /// Chain settings (`t_end` is replaced by the program's end plus [`Self::t_extra`] when run).
    pub spec: ChainSpec,
    /// The separation.
    pub separation: Separation,
    /// Time simulated after the nominal program's end, s.
    pub t_extra: f64,
    /// The sampled controller that flies the law (23), or `None` for the ideal, continuous law (the
    /// paper's "ideal control").
    pub controller: Option<ControllerSpec>,
}

/// Failure of a chain case: its nominal program or its chain simulation.
#[derive(Debug, Clone, Error)]
pub enum CaseError {
    /// The nominal program could not be built.
    #[error("nominal program: {0}")]
    Nominal(#[from] NominalError),
    /// The chain simulation failed.
    #[error(transparent)]
    Chain(#[from] ChainError),
}

impl ChainCase {
    /// The separation without direction errors: along the nominal program's initial direction
    /// (theta(0), beta(0)), at the case's speed and initial length.
    pub fn ideal_separation(&self) -> Separation {
        Separation {
            d_theta: self.deployment.initial.theta,
            d_beta: self.deployment.initial.beta,
            ..self.separation
        }
    }

    /// The in-plane and out-of-plane direction errors of the separation against the program's initial
    /// direction, rad.
    pub fn direction_errors(&self) -> (f64, f64) {
        (
            self.separation.d_theta - self.deployment.initial.theta,
            self.separation.d_beta - self.deployment.initial.beta,
        )
    }

    /// Build the nominal program and simulate the chain to the program's end plus `t_extra`, calling
    /// `progress(t, t_end)` after each step.
    pub fn run(
        &self,
        progress: impl FnMut(f64, f64),
    ) -> Result<(NominalProgram<'_>, ChainRun), CaseError> {
        self.run_with(&self.spec, &self.separation, progress)
    }

    /// As [`Self::run`], with other chain settings and separation (the nominal program stays the case's):
    /// the studies' variants.
    pub fn run_with(
        &self,
        spec: &ChainSpec,
        separation: &Separation,
        progress: impl FnMut(f64, f64),
    ) -> Result<(NominalProgram<'_>, ChainRun), CaseError> {
        let (prog, run, _) =
            self.run_controlled(spec, separation, self.controller.as_ref(), progress)?;
        Ok((prog, run))
    }

    /// As [`Self::run_with`], with the controller `controller` (`None`: the continuous law) instead of
    /// the case's; also returns the controller's record of every sample (empty without one).
    pub fn run_controlled(
        &self,
        spec: &ChainSpec,
        separation: &Separation,
        controller: Option<&ControllerSpec>,
        mut progress: impl FnMut(f64, f64),
    ) -> Result<(NominalProgram<'_>, ChainRun, Vec<Record>), CaseError> {
        let prog = self.deployment.program()?;
        let mut spec = spec.clone();
        spec.t_end = prog.t_end() + self.t_extra;
        let fb = Feedback::new(&prog, spec.gains.0, spec.gains.1, spec.sys.rho());
        let t_end = spec.t_end;
        let l_end = self.deployment.l_end;
        let (run, log) = match controller {
            None => (
                simulate(&spec, &fb, separation, l_end, |t| progress(t, t_end))?,
                Vec::new(),
            ),
            Some(c) => simulate_sampled(&spec, &fb, c, separation, l_end, |t| progress(t, t_end))?,
        };
        Ok((prog, run, log))
    }
}
