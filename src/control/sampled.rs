//! The real control loop of the braking mechanism as a discrete-time system (issue 15): the feedback law
//! (23) evaluated at sample instants on measured values, a zero-order hold with a delay, and the brake as
//! an actuator with limits and dynamics. Pure discrete-time logic: no chain, no integrator; the chain
//! drives it in `chain::controller`.
//!
//! # The loop (`validation/CONTROL.md`)
//! - Samples at t_k = t_0 + k T_s (k = 0, 1, ...), t_0 the start of the run.
//! - Encoder: the measured length is l_m,k = Q(l(t_k) + b + sigma xi_k), with Q(x) = q round(x / q)
//!   (q = 0: no quantiser), bias b, standard normal xi_k from a ChaCha8 generator with the given seed
//!   and stream (drawn only when sigma > 0). The quantiser's error is uniform on [-q/2, q/2] (mean 0, standard
//!   deviation q / sqrt(12)) when the length moves over many counts.
//! - Rate: the backward difference over a window of N samples, V_m,k = (l_m,k - l_m,k-N') / (N' T_s),
//!   N' = min(N, k); at k = 0 (no difference yet) the program's rate V(t_0).
//! - Command: u_k = law (23) at t_k with (l_m,k, V_m,k), limited to [0, F_max]; applied (the target of
//!   the actuator) at t_k + tau. The delay may exceed T_s: the commands wait in a queue. Before the first
//!   command is applied the actuator holds the law's zero-error (feed-forward) force at t_0.
//! - Actuator: output a(t) tends to the target u with a first-order lag T_l (a' = (u - a) / T_l) whose
//!   rate is limited to S (|a'| <= S); T_l = 0 and S = inf give a = u at once. The closed form between
//!   target changes is [`Actuator::output`].
//! - The brake's passive floor F_floor(V_l) = F_0 + k V_l^2 is not part of this module's output: the
//!   brake force is max(a(t), F_floor(V_l)), enforced by the chain's mechanism modes (see
//!   `chain::simulate`), never by clipping inside a right-hand side.

use crate::params::ParamError;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use std::collections::VecDeque;

/// The settings of a sampled controller and its brake actuator, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerSpec {
    /// Sampling period T_s, s (> 0).
    pub sample_period: f64,
    /// Delay tau between a sample and the application of its command, s (>= 0; may exceed T_s).
    pub delay: f64,
    /// Encoder resolution q, m per count (>= 0; 0: no quantiser).
    pub encoder_count: f64,
    /// Standard deviation sigma of the additive Gaussian length noise, m (>= 0).
    pub length_noise: f64,
    /// Bias b of the length measurement, m.
    pub length_bias: f64,
    /// Window N of the rate's backward difference, samples (>= 1).
    pub rate_window: usize,
    /// Seed of the noise generator (ChaCha8).
    pub seed: u64,
    /// Stream of the noise generator (a Monte Carlo sets it to the run's index, so run i draws the same
    /// noise on any number of threads).
    pub stream: u64,
    /// Passive floor of the brake at rest F_0, N (>= 0).
    pub brake_floor: f64,
    /// Speed coefficient k of the passive floor F_0 + k V_l^2, N s^2/m^2 (>= 0).
    pub brake_floor_per_speed2: f64,
    /// Largest brake force the actuator can command F_max, N (> 0; infinity: no limit).
    pub brake_max: f64,
    /// Time constant T_l of the actuator's first-order lag, s (>= 0; 0: no lag).
    pub brake_lag: f64,
    /// Slew-rate limit S of the actuator, N/s (> 0; infinity: no limit).
    pub brake_slew: f64,
    /// A capstan ("barberpole") brake whose command is a wrap angle (`None`: the command is the force).
    pub capstan: Option<Capstan>,
}

/// A capstan ("barberpole") brake: the tether wraps a post by the angle theta, and the
/// Euler-Eytelwein (capstan) equation gives the tension it holds back, F = F_in e^(mu theta), F_in the
/// tension on the slack side (a pre-tensioner), mu the friction coefficient. The controller commands the
/// wrap angle theta_k = ln(u_k / F_in) / mu of the law's force u_k, limited to [theta_min, theta_max];
/// the brake force is F_in e^(mu theta_k). The actuator's lag and slew act on that force (the wrap
/// mechanism's own dynamics in angle are not modelled).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capstan {
    /// Friction coefficient mu (> 0).
    pub mu: f64,
    /// Input (slack-side) tension F_in, N (> 0).
    pub f_in: f64,
    /// Least wrap angle theta_min, rad (>= 0).
    pub theta_min: f64,
    /// Largest wrap angle theta_max, rad (>= theta_min).
    pub theta_max: f64,
}

impl Capstan {
    /// F_in e^(mu theta), N.
    pub fn force(&self, theta: f64) -> f64 {
        self.f_in * (self.mu * theta).exp()
    }

    /// The wrap angle commanded for the force `u` (N): ln(u / F_in) / mu limited to [theta_min,
    /// theta_max] (theta_min for u <= 0), rad.
    pub fn angle(&self, u: f64) -> f64 {
        if u.is_nan() || u <= 0.0 {
            return self.theta_min;
        }
        ((u / self.f_in).ln() / self.mu).clamp(self.theta_min, self.theta_max)
    }

    /// Check the values.
    pub fn validate(&self) -> Result<(), ParamError> {
        crate::params::positive("capstan mu", self.mu)?;
        crate::params::positive("capstan F_in", self.f_in)?;
        crate::params::non_negative("capstan theta_min", self.theta_min)?;
        crate::params::finite("capstan theta_max", self.theta_max)?;
        if self.theta_max < self.theta_min {
            return Err(ParamError::new(
                "capstan theta_max",
                self.theta_max,
                "must be >= theta_min",
            ));
        }
        Ok(())
    }
}

impl ControllerSpec {
    /// A controller that samples every `sample_period` seconds with no delay, exact measurements (rate
    /// over one sample), an ideal actuator and the passive floor `f_min` (N): the discrete counterpart
    /// of the continuous law with the brake minimum of `ChainSpec::f_min`.
    pub fn sampled_only(sample_period: f64, f_min: f64) -> Self {
        Self {
            sample_period,
            delay: 0.0,
            encoder_count: 0.0,
            length_noise: 0.0,
            length_bias: 0.0,
            rate_window: 1,
            seed: 0,
            stream: 0,
            brake_floor: f_min,
            brake_floor_per_speed2: 0.0,
            brake_max: f64::INFINITY,
            brake_lag: 0.0,
            brake_slew: f64::INFINITY,
            capstan: None,
        }
    }

    /// Check every value (the core's own check; the scenario layer checks ranges with the keys as
    /// written).
    pub fn validate(&self) -> Result<(), ParamError> {
        crate::params::positive("sample_period", self.sample_period)?;
        crate::params::non_negative("delay", self.delay)?;
        crate::params::non_negative("encoder_count", self.encoder_count)?;
        crate::params::non_negative("length_noise", self.length_noise)?;
        if !self.length_bias.is_finite() {
            return Err(ParamError::new(
                "length_bias",
                self.length_bias,
                "must be finite",
            ));
        }
        if self.rate_window == 0 {
            return Err(ParamError::new("rate_window", 0.0, "must be >= 1"));
        }
        crate::params::non_negative("brake_floor", self.brake_floor)?;
        crate::params::non_negative("brake_floor_per_speed2", self.brake_floor_per_speed2)?;
        crate::params::non_negative("brake_lag", self.brake_lag)?;
        for (name, v) in [
            ("brake_max", self.brake_max),
            ("brake_slew", self.brake_slew),
        ] {
            if v.is_nan() || v <= 0.0 {
                return Err(ParamError::new(name, v, "must be > 0 (infinity: no limit)"));
            }
        }
        if let Some(c) = &self.capstan {
            c.validate()?;
        }
        Ok(())
    }

    /// The passive floor of the brake.
    pub fn floor(&self) -> Floor {
        Floor {
            f0: self.brake_floor,
            k: self.brake_floor_per_speed2,
        }
    }
}

/// The passive floor of the brake F_floor(V) = F_0 + k V^2 (N), V the release rate (m/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Floor {
    /// F_0, N.
    pub f0: f64,
    /// k, N s^2/m^2.
    pub k: f64,
}

impl Floor {
    /// A constant floor F_0 (k = 0).
    pub fn constant(f0: f64) -> Self {
        Self { f0, k: 0.0 }
    }

    /// F_floor(v), N; exactly F_0 when k = 0 (so a constant floor is the brake minimum of the ideal law
    /// bit for bit).
    pub fn at(&self, v: f64) -> f64 {
        if self.k == 0.0 {
            self.f0
        } else {
            self.f0 + self.k * v * v
        }
    }

    /// dF_floor/dV at v, N s/m.
    pub fn slope(&self, v: f64) -> f64 {
        2.0 * self.k * v
    }
}

/// The quantiser Q(x) = q round(x / q), m; the identity for q = 0.
pub fn quantise(x: f64, q: f64) -> f64 {
    if q == 0.0 {
        x
    } else {
        q * (x / q).round()
    }
}

/// The length encoder: quantiser, bias and seeded Gaussian noise (module documentation).
#[derive(Debug, Clone)]
pub struct Encoder {
    /// Resolution q, m per count.
    pub count: f64,
    /// Noise standard deviation sigma, m.
    pub noise: f64,
    /// Bias b, m.
    pub bias: f64,
    rng: rand_chacha::ChaCha8Rng,
}

impl Encoder {
    /// An encoder of resolution `count` (m), noise `noise` (m) and bias `bias` (m), its generator
    /// seeded with `seed` on stream `stream`.
    pub fn new(count: f64, noise: f64, bias: f64, seed: u64, stream: u64) -> Self {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream);
        Self {
            count,
            noise,
            bias,
            rng,
        }
    }

    /// The measured length Q(l + b + sigma xi), m, for the true length `l` (m); draws xi only when
    /// sigma > 0.
    pub fn measure(&mut self, l: f64) -> f64 {
        let xi: f64 = if self.noise > 0.0 {
            StandardNormal.sample(&mut self.rng)
        } else {
            0.0
        };
        quantise(l + self.bias + self.noise * xi, self.count)
    }
}

/// The brake actuator: a first-order lag T_l with a slew-rate limit S toward a target u, from the output
/// `a0` at time `t_a` (module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuator {
    /// Lag time constant T_l, s (0: none).
    pub lag: f64,
    /// Slew-rate limit S, N/s (infinity: none).
    pub slew: f64,
    /// Time of the last target change, s.
    pub t_a: f64,
    /// Output at `t_a`, N.
    pub a0: f64,
    /// Target u, N.
    pub target: f64,
}

impl Actuator {
    /// At rest at the output `a` (N) at time `t` (s).
    pub fn at_rest(lag: f64, slew: f64, t: f64, a: f64) -> Self {
        Self {
            lag,
            slew,
            t_a: t,
            a0: a,
            target: a,
        }
    }

    /// The end of the slew-limited phase after the last target change, s: the output moves at the rate S
    /// until |u - a| = S T_l (with a lag) or a = u (without), then follows the lag (or holds). `t_a` if
    /// there is no such phase.
    pub fn slew_end(&self) -> f64 {
        let e = (self.target - self.a0).abs();
        if self.slew.is_infinite() {
            return self.t_a;
        }
        let band = self.slew * self.lag;
        if e <= band {
            self.t_a
        } else {
            self.t_a + (e - band) / self.slew
        }
    }

    /// The output a(t), N, for t >= `t_a`: the exact solution of a' = clamp((u - a) / T_l, -S, S)
    /// (a' = S sign(u - a) until a = u when T_l = 0).
    pub fn output(&self, t: f64) -> f64 {
        let e0 = self.target - self.a0;
        if e0 == 0.0 {
            return self.target;
        }
        let dt = (t - self.t_a).max(0.0);
        let ts = self.slew_end();
        let s = e0.signum();
        if self.lag == 0.0 {
            if self.slew.is_infinite() || t >= ts {
                self.target
            } else {
                self.a0 + s * self.slew * dt
            }
        } else if t < ts {
            self.a0 + s * self.slew * dt
        } else {
            // the exponential phase from ts, where the error is e0 (no slew phase) or s S T_l
            let e_s = if ts > self.t_a {
                s * self.slew * self.lag
            } else {
                e0
            };
            self.target - e_s * (-(t - ts) / self.lag).exp()
        }
    }

    /// Change the target to `u` (N) at time `t` (s), the output continuous.
    pub fn set_target(&mut self, t: f64, u: f64) {
        let a = self.output(t);
        self.t_a = t;
        self.a0 = if self.is_ideal() { u } else { a };
        self.target = u;
    }

    /// Whether the actuator follows its target at once (no lag, no slew limit).
    pub fn is_ideal(&self) -> bool {
        self.lag == 0.0 && self.slew.is_infinite()
    }
}

/// One sample of the controller: what it saw and what it commanded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Record {
    /// Sample time t_k, s.
    pub t: f64,
    /// True released length l(t_k), m.
    pub l_true: f64,
    /// True release rate V_l(t_k), m/s.
    pub v_true: f64,
    /// Measured length l_m,k, m.
    pub l_meas: f64,
    /// Measured rate V_m,k, m/s.
    pub v_meas: f64,
    /// Command u_k (law (23) on the measurements, limited to [0, F_max]; with a capstan, the force
    /// F_in e^(mu theta_k) of the commanded wrap angle), N.
    pub command: f64,
}

/// The sampled controller: encoder, rate estimate, law, hold, delay queue and actuator (module
/// documentation). Drive it with [`Self::advance`] at every instant [`Self::next_instant`] returns.
#[derive(Debug, Clone)]
pub struct SampledController {
    /// The settings.
    pub spec: ControllerSpec,
    /// Time of sample 0, s.
    pub t0: f64,
    /// Number of samples taken.
    pub k: u64,
    /// The encoder.
    pub encoder: Encoder,
    /// The actuator.
    pub actuator: Actuator,
    /// Every sample taken.
    pub log: Vec<Record>,
    history: VecDeque<f64>,
    pending: VecDeque<(f64, f64)>,
    now: f64,
}

/// Instants closer than this (s) are the same instant (floating-point landing of an integrator).
pub const INSTANT_EPS: f64 = 1e-9;

impl SampledController {
    /// A controller whose first sample is at `t0` (s), its actuator at rest at `f_start` (N, the law's
    /// zero-error force at `t0`). Call [`Self::advance`] at `t0` to take the first sample.
    pub fn new(spec: ControllerSpec, t0: f64, f_start: f64) -> Self {
        let f = f_start.clamp(0.0, spec.brake_max);
        Self {
            spec,
            t0,
            k: 0,
            encoder: Encoder::new(
                spec.encoder_count,
                spec.length_noise,
                spec.length_bias,
                spec.seed,
                spec.stream,
            ),
            actuator: Actuator::at_rest(spec.brake_lag, spec.brake_slew, t0, f),
            log: Vec::new(),
            history: VecDeque::with_capacity(spec.rate_window + 1),
            pending: VecDeque::new(),
            now: f64::NEG_INFINITY,
        }
    }

    /// Time of sample k, s: t_0 + k T_s (no accumulated round-off).
    pub fn sample_time(&self, k: u64) -> f64 {
        self.t0 + k as f64 * self.spec.sample_period
    }

    /// The next instant after the last [`Self::advance`] at which the brake force changes its form, s: the
    /// next sample, the next application of a queued command, or the end of the actuator's slew phase.
    pub fn next_instant(&self) -> f64 {
        let mut t = self.sample_time(self.k);
        if let Some((ta, _)) = self.pending.front() {
            t = t.min(*ta);
        }
        let ts = self.actuator.slew_end();
        if ts > self.now + INSTANT_EPS {
            t = t.min(ts);
        }
        t
    }

    /// Act at time `t` (s) with the true length `l` (m) and rate `v` (m/s): apply the queued commands
    /// due, take the sample due (measure, rate, `law(t_k, l_m, V_m)` in N, queue its command) and apply
    /// it at once if the delay is zero. `v_start` (m/s) is the rate used at the first sample.
    pub fn advance(
        &mut self,
        t: f64,
        l: f64,
        v: f64,
        v_start: f64,
        law: &dyn Fn(f64, f64, f64) -> f64,
    ) {
        self.now = t;
        loop {
            while let Some(&(ta, u)) = self.pending.front() {
                if ta > t + INSTANT_EPS {
                    break;
                }
                self.pending.pop_front();
                self.actuator.set_target(ta, u);
            }
            let tk = self.sample_time(self.k);
            if tk > t + INSTANT_EPS {
                break;
            }
            let lm = self.encoder.measure(l);
            let vm = if self.history.is_empty() {
                v_start
            } else {
                let w = self.history.len().min(self.spec.rate_window);
                let old = self.history[self.history.len() - w];
                (lm - old) / (w as f64 * self.spec.sample_period)
            };
            self.history.push_back(lm);
            if self.history.len() > self.spec.rate_window {
                self.history.pop_front();
            }
            let mut u = law(tk, lm, vm).clamp(0.0, self.spec.brake_max);
            if let Some(c) = &self.spec.capstan {
                u = c.force(c.angle(u));
            }
            self.log.push(Record {
                t: tk,
                l_true: l,
                v_true: v,
                l_meas: lm,
                v_meas: vm,
                command: u,
            });
            self.pending.push_back((tk + self.spec.delay, u));
            self.k += 1;
        }
    }

    /// The actuator's output a(t), N.
    pub fn output(&self, t: f64) -> f64 {
        self.actuator.output(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn capstan_angle_inverts_the_capstan_equation() {
        // inside the range: F_in e^(mu theta(u)) = u to round-off (1e-14 relative: one exp of one log);
        // outside: the force at the limit, exactly
        let c = Capstan {
            mu: 0.3,
            f_in: 0.01,
            theta_min: 0.5,
            theta_max: 4.0 * std::f64::consts::PI,
        };
        // the range of forces is F_in e^(mu theta_min) = 0.01162 N .. F_in e^(mu theta_max) = 0.4338 N; points
        // spread over it (the ends excluded)
        let (f_lo, f_hi) = (c.force(c.theta_min), c.force(c.theta_max));
        for k in 1..10 {
            let u = f_lo * (f_hi / f_lo).powf(k as f64 / 10.0);
            let f = c.force(c.angle(u));
            assert!((f / u - 1.0).abs() < 1e-14, "{u}: {f}");
        }
        assert_eq!(c.angle(1e-6), 0.5);
        assert_eq!(c.angle(0.0), 0.5);
        assert_eq!(c.force(c.angle(1e6)), c.force(4.0 * std::f64::consts::PI));
        assert_eq!(
            c.force(c.angle(1e6)),
            0.01 * (0.3 * 4.0 * std::f64::consts::PI).exp()
        );
    }

    #[test]
    fn actuator_closed_form_matches_a_fine_integration() {
        // a' = clamp((u - a)/T, -S, S) by RK4 at h = 1e-4 s against the closed form, 4 s after the target
        // change: 1e-7 N (RK4's error is ~h^4 on the smooth parts; the kink of the clamp inside one step
        // costs O(h^2 |a''|) <= 1e-8 N)
        for (lag, slew) in [(0.5, 2.0), (0.5, f64::INFINITY), (0.0, 2.0), (2.0, 0.3)] {
            let mut act = Actuator::at_rest(lag, slew, 1.0, 3.0);
            act.set_target(1.0, 0.5);
            let rate = |a: f64| {
                let r = if lag == 0.0 {
                    (0.5 - a) * 1e6
                } else {
                    (0.5 - a) / lag
                };
                r.clamp(-slew, slew)
            };
            if lag == 0.0 {
                // no lag: a ramp at S to the target
                assert!((act.output(1.5) - (3.0 - 2.0 * 0.5)).abs() < 1e-12);
                assert_eq!(act.output(3.0), 0.5);
                continue;
            }
            let (mut a, h) = (3.0f64, 1e-4);
            for _ in 0..40_000 {
                let k1 = rate(a);
                let k2 = rate(a + 0.5 * h * k1);
                let k3 = rate(a + 0.5 * h * k2);
                let k4 = rate(a + h * k3);
                a += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            }
            let exact = act.output(1.0 + 4.0);
            assert!(
                (a - exact).abs() < 1e-7,
                "lag {lag} slew {slew}: {a} vs {exact}"
            );
        }
    }

    #[test]
    fn quantiser_rounds_to_counts() {
        assert_eq!(quantise(0.26, 0.1), 0.30000000000000004);
        assert_eq!(quantise(-0.04, 0.1), -0.0);
        assert_eq!(quantise(1.234, 0.0), 1.234);
    }
}
