//! A structure-exploiting integrator for the chain: velocity Verlet (Störmer-Verlet, kick-drift-kick)
//! with the mechanism's velocity-dependent brake treated implicitly, a step bounded by the chain's
//! highest frequency, events located by re-stepping, and cubic Hermite dense output.
//!
//! # Why
//! With undamped links the chain's axial modes sit on the imaginary axis and are excited far above any
//! useful tolerance (`validation/CHAIN.md`), so every method, explicit or implicit, must step at about
//! one radian of the highest mode. An error-controlled Runge-Kutta pair then spends six right-hand sides
//! per step of h·omega ~ 1; velocity Verlet is stable up to h·omega = 2 with one right-hand side per step
//! and is symplectic (its energy error stays bounded, without drift) when the mechanism is locked.
//!
//! # The step (from t to t + h, with the point accelerations a(t, q, l) of eqs. 28 and 30)
//! ```text
//! v+ = v + h/2 a(t, q, l)               V+ = V + h/2 (T_0(t, q, l) - F(t, l, V+)) / m_i
//! q' = q + h v+                         l' = l + h V+
//! v' = v+ + h/2 a(t + h, q', l')        V' = V+ + h/2 (T_0(t + h, q', l') - F(t + h, l', V')) / m_i
//! ```
//! The brake force of the feedback law (23) is affine in V (slope p_V = `Brake::gradient`), so both
//! implicit half-kicks of the mechanism are solved exactly: the brake's real mode -p_V / m_i (26 1/s in
//! the paper's cases) is integrated by the trapezoidal rule, stably at any step, instead of bounding the
//! step. The work integrals W_brake and W_rest are advanced by the trapezoidal rule. The method is of
//! second order (test `val_verlet_second_order`).
//!
//! # Step size
//! h = `fraction` · 2 / omega_max, where omega_max^2 bounds the spectral radius of the stiffness part of
//! the Jacobian (see [`omega_bound`]): Verlet is stable for h·omega < 2, so `fraction` < 1 keeps every
//! mode stable and sets the phase accuracy of the highest (spatially unresolved) modes; the slow dynamics
//! (deployment, libration, orbit) are then resolved to (h Omega)^2 ~ 1e-8. There is no error estimate:
//! the accuracy is measured against the error-controlled methods (work-precision study,
//! `validation/CHAIN.md`) and by halving `fraction`.
//!
//! # Limits
//! The link damping (`ChainParams::damping`) makes the accelerations depend on the velocities, which
//! the explicit kicks do not treat: a damped chain is refused with a clear error (use the implicit
//! methods). Atmospheric drag ([`super::environment`]) is refused for the same reason; J2 depends on the
//! positions only and is integrated like gravity.

use super::forces::{ChainModel, Mechanism};
use super::idx_l;
use crate::numerics::{clip_step, hermite, Bracket, ClippedStep, Illinois};
use crate::solver::{Control, Events, Outcome, SolverError, StepView, StopReason};

/// Settings of [`integrate_verlet`].
#[derive(Debug, Clone, PartialEq)]
pub struct VerletSettings {
    /// Fraction of the stability limit, in (0, 1): h = fraction · 2 / [`omega_bound`].
    pub fraction: f64,
    /// Largest step, s (> 0).
    pub h_max: f64,
    /// Largest number of steps before the integration fails.
    pub max_steps: usize,
    /// Times (s, ascending) at which steps must end: where the forces are not smooth in t
    /// ([`super::forces::Brake::breakpoints`]); a step across one would lose the method's order.
    pub breakpoints: Vec<f64>,
}

/// An upper bound of the chain's highest angular frequency at state `y` and time `t` (rad/s): the square
/// root of a Gershgorin bound of the spectral radius of the stiffness part of the Jacobian, symmetrized by
/// the masses (M^(-1/2) K M^(-1/2)). Link k counts with its axial stiffness c / l_k whether taut or slack
/// (it may become taut within the step; the transverse stiffness T / d is smaller); the released length l
/// counts as a coordinate of inertia m_i coupled to the first link while releasing, with the brake's
/// gradient dF/dl; the gravity gradient adds 3 K / |r|^3. For a uniform chain the bound tends to the
/// exact 2 sqrt(c / (l m)) as n grows (test `val_verlet_omega_bound_bounds_the_spectrum`).
pub fn omega_bound(model: &ChainModel, t: f64, y: &[f64]) -> f64 {
    OmegaBound::new(model).at(model, t, y)
}

/// [`omega_bound`] for one chain (masses and formed links fixed): the Gershgorin rows of the points
/// k >= 2, whose links' rest lengths do not change, are summed from terms computed once, so that a step
/// costs three additions per point instead of two square roots and three divisions. The rows are added
/// in the same order as in the one-shot form, so the bound is bitwise the same.
struct OmegaBound {
    /// For each point k >= 2: ((kappa_{k-1} + kappa_k) / m_k, kappa_{k-1} / sqrt(m_{k-1} m_k),
    /// kappa_k / sqrt(m_k m_{k+1}), 0 for the last point), 1/s^2. Adding that 0 leaves the row (a
    /// positive number) bitwise unchanged, so the last point needs no branch.
    rows: Vec<[f64; 3]>,
}

impl OmegaBound {
    fn new(model: &ChainModel) -> Self {
        let chain = model.chain;
        let n = chain.n();
        let c = model.params.stiffness;
        let m = &chain.masses;
        // kappa of link k >= 1 (formed: its rest length is fixed)
        let kappa = |k: usize| c / chain.fixed_rest[k - 1];
        let rows = (2..n)
            .map(|k| {
                let prev = kappa(k - 1);
                let next = if k + 1 < n { kappa(k) } else { 0.0 };
                [
                    (prev + next) / m[k],
                    prev / (m[k - 1] * m[k]).sqrt(),
                    if k + 1 < n {
                        next / (m[k] * m[k + 1]).sqrt()
                    } else {
                        0.0
                    },
                ]
            })
            .collect();
        Self { rows }
    }

    /// The bound at state `y` and time `t` (rad/s), for the chain of [`Self::new`].
    fn at(&self, model: &ChainModel, t: f64, y: &[f64]) -> f64 {
        let chain = model.chain;
        let n = chain.n();
        let c = model.params.stiffness;
        let m = &chain.masses;
        let l = y[idx_l(n)];
        let first_rest = chain.first_rest(l);
        let kappa = |k: usize| {
            let rest = if k == 0 {
                first_rest
            } else {
                chain.fixed_rest[k - 1]
            };
            c / rest
        };
        let (rr, _) = model.reference.at(t);
        let r0 = [rr[0] + y[0], rr[1] + y[1], rr[2] + y[2]];
        let rn = (r0[0] * r0[0] + r0[1] * r0[1] + r0[2] * r0[2]).sqrt();
        let mut grav = 3.0 * model.params.mu / (rn * rn * rn);
        let env = &model.params.env;
        if env.has_j2() {
            // the J2 gradient's norm is below 33 J2 (R/r)^2 times 3 K / r^3 (each of its three terms
            // bounded with |s| <= 1, `environment::Environment::j2_jvp`)
            grav *= 1.0 + 33.0 * env.j2.abs() * (env.r_eq / rn).powi(2);
        }
        // the reel's coupling to the points 0 and 1, and its own row
        let mut reel_point = [0.0; 2];
        let mut top = 0.0_f64;
        if let Mechanism::Release(brake) = model.mechanism {
            let mi = model.params.m_i;
            let d = {
                let dr = [y[6] - y[0], y[7] - y[1], y[8] - y[2]];
                (dr[0] * dr[0] + dr[1] * dr[1] + dr[2] * dr[2]).sqrt()
            };
            let s = (d / first_rest).max(1.0);
            let k0 = kappa(0);
            let (fl, _) = brake.gradient(t, l, y[idx_l(n) + 1]);
            reel_point = [
                k0 * s.sqrt() / (mi * m[0]).sqrt(),
                k0 * s.sqrt() / (mi * m[1]).sqrt(),
            ];
            top = (k0 * s + fl.abs()) / mi + reel_point[0] + reel_point[1];
        }
        // the points 0 and 1, next to the growing first link
        let mut prev = 0.0; // kappa of link k - 1
        for k in 0..n.min(2) {
            let next = if k + 1 < n { kappa(k) } else { 0.0 };
            let mut row = grav + (prev + next) / m[k];
            if k > 0 {
                row += prev / (m[k - 1] * m[k]).sqrt();
            }
            if k + 1 < n {
                row += next / (m[k] * m[k + 1]).sqrt();
            }
            row += reel_point[k];
            top = top.max(row);
            prev = next;
        }
        for &[own, left, right] in &self.rows {
            top = top.max(grav + own + left + right);
        }
        top.sqrt()
    }
}

/// The Verlet stepper for one model: the full rate vector f(t, y) at the end of every step is kept so
/// that each step costs one evaluation of the point accelerations and one of the brake.
struct Stepper<'m, 'a> {
    model: &'m ChainModel<'a>,
    il: usize,
}

impl Stepper<'_, '_> {
    /// The full rate vector (as [`ChainModel::rhs`]) at (t, y).
    fn rates(&self, t: f64, y: &[f64], f: &mut [f64]) {
        self.model.rhs(t, y, f);
    }

    /// One step of size h from (t, y) with rates f; writes the new state and its rates. With
    /// `left = Some(b)` (a step ending on the breakpoint b = t + h), the forces at the end are evaluated
    /// at the last float before b: their left limit.
    #[allow(clippy::too_many_arguments)]
    fn step(
        &self,
        t: f64,
        y: &[f64],
        f: &[f64],
        h: f64,
        left: Option<f64>,
        y1: &mut [f64],
        f1: &mut [f64],
    ) {
        let il = self.il;
        let half = 0.5 * h;
        let te = left.map_or(t + h, f64::next_down);
        // kick and drift of the points
        for ((yp, fp), y1p) in y[..il]
            .chunks_exact(6)
            .zip(f[..il].chunks_exact(6))
            .zip(y1[..il].chunks_exact_mut(6))
        {
            for j in 0..3 {
                let vh = yp[3 + j] + half * fp[3 + j];
                y1p[3 + j] = vh;
                y1p[j] = yp[j] + h * vh;
            }
        }
        match self.model.mechanism {
            Mechanism::Locked => {
                y1[il..il + 4].copy_from_slice(&y[il..il + 4]);
                let _ = self.model.point_rates(te, y1, f1);
                f1[il..il + 4].fill(0.0);
            }
            Mechanism::Release(brake) => {
                let mi = self.model.params.m_i;
                let (_, fv) = brake.gradient(t, y[il], y[il + 1]);
                // exact half-kick of V' = a - lambda V with the forcing a frozen (lambda = p_V / m_i):
                // V + (1 - exp(-lambda h/2)) / lambda * (a - lambda V)
                let x = half * fv / mi;
                let damp = if x > 1e-8 {
                    -(-x).exp_m1() / x
                } else {
                    1.0 - 0.5 * x
                };
                let v_half = y[il + 1] + half * f[il + 1] * damp;
                y1[il] = y[il] + h * v_half;
                y1[il + 1] = v_half;
                let (t0, t0e) = self.model.point_rates(te, y1, f1);
                let f_half = brake.force(te, y1[il], v_half);
                let v1 = v_half + half * (t0 - f_half) / mi * damp;
                // the brake is affine in V: its force at V' from its force at V+
                let f_end = f_half + fv * (v1 - v_half);
                y1[il + 1] = v1;
                f1[il] = v1;
                f1[il + 1] = (t0 - f_end) / mi;
                f1[il + 2] = f_end * v1;
                f1[il + 3] = t0e * t0e / (2.0 * self.model.params.stiffness) * v1;
                y1[il + 2] = y[il + 2] + half * (f[il + 2] + f1[il + 2]);
                y1[il + 3] = y[il + 3] + half * (f[il + 3] + f1[il + 3]);
            }
        }
        // second kick of the points (their accelerations do not depend on the velocities)
        for (y1p, f1p) in y1[..il]
            .chunks_exact_mut(6)
            .zip(f1[..il].chunks_exact_mut(6))
        {
            for j in 0..3 {
                y1p[3 + j] += half * f1p[3 + j];
            }
            f1p[..3].copy_from_slice(&y1p[3..6]);
        }
    }
}

/// Locate the sign change of root function `idx` within the step `(t, y, f, h)`: the fraction of the
/// step, in (0, `b`], at which it first has the sign `gb` it has at fraction `b` (`ga` its value at the
/// start), by the Illinois variant of regula falsi, to 1e-13 max(1, |t|) s.
fn locate<G: Fn(f64, &[f64], &mut [f64])>(
    stepper: &Stepper,
    roots: &G,
    (idx, nr): (usize, usize),
    (t, y, f, h): (f64, &[f64], &[f64], f64),
    ga: f64,
    (b, gb): (f64, f64),
) -> f64 {
    let len = y.len();
    let (mut y1, mut f1) = (vec![0.0; len], vec![0.0; len]);
    let mut g = vec![0.0; nr];
    let tol = 1e-13 * t.abs().max(1.0) / h;
    let mut it = Illinois::new(Bracket { a: 0.0, ga, b, gb });
    for _ in 0..200 {
        let br = it.bracket();
        if br.b - br.a <= tol {
            break;
        }
        let s = it.next_point();
        stepper.step(t, y, f, s * h, None, &mut y1, &mut f1);
        roots(t + s * h, &y1, &mut g);
        it.update(s, g[idx]);
    }
    it.bracket().b
}

fn changed(g0: f64, g1: f64) -> bool {
    g0 != 0.0 && g1 != 0.0 && (g0 < 0.0) != (g1 < 0.0)
}

/// Integrate the chain `model` from `y0` over `span` with velocity Verlet (module documentation),
/// watching the root functions of `events` and calling `observer` after every step, with the same
/// semantics as [`crate::solver::integrate`]: the integration stops at the end time, at the first sign
/// change of a root function (located by re-stepping from the step's start with a shorter step, Illinois
/// iteration, to 1e-13 max(1, |t|) s, and reported at the first instant where the function has its new
/// sign), or when the observer asks.
///
/// Errors: invalid settings or a damped chain ([`SolverError::Setting`]), a non-finite state
/// ([`SolverError::NonFinite`]), more than `max_steps` steps ([`SolverError::Failed`]), each with the
/// time and state.
pub fn integrate_verlet<G, O>(
    model: &ChainModel,
    events: Events<G>,
    y0: &[f64],
    span: (f64, f64),
    settings: &VerletSettings,
    mut observer: O,
) -> Result<Outcome, SolverError>
where
    G: Fn(f64, &[f64], &mut [f64]),
    O: FnMut(&StepView<'_>) -> Control,
{
    let (t0, t_end) = span;
    if !(settings.fraction > 0.0 && settings.fraction < 1.0) {
        return Err(SolverError::Setting {
            field: "fraction",
            value: settings.fraction,
            allowed: "must be in (0, 1) (fraction of Verlet's stability limit h omega = 2)",
        });
    }
    if !(settings.h_max.is_finite() && settings.h_max > 0.0) {
        return Err(SolverError::Setting {
            field: "h_max",
            value: settings.h_max,
            allowed: "must be finite and > 0",
        });
    }
    if model.params.damping != 0.0 {
        return Err(SolverError::Setting {
            field: "damping",
            value: model.params.damping,
            allowed: "must be 0 for the Verlet method (damped links: use an implicit method)",
        });
    }
    if model.params.env.has_drag() {
        return Err(SolverError::Setting {
            field: "drag",
            value: 1.0,
            allowed:
                "must be off for the Verlet method (drag depends on the velocities, which its \
                      explicit kicks do not treat: use tsit45 or an implicit method)",
        });
    }
    let len = model.chain.state_len();
    if y0.len() != len {
        return Err(SolverError::Setting {
            field: "y0",
            value: y0.len() as f64,
            allowed: "must have the chain's state length 6 n + 4",
        });
    }
    crate::solver::check_span_and_state(t0, t_end, y0)?;
    let stepper = Stepper {
        model,
        il: idx_l(model.chain.n()),
    };
    let bound = OmegaBound::new(model);
    let Events { roots, count: nr } = events;
    let mut t = t0;
    let mut y = y0.to_vec();
    let mut f = vec![0.0; len];
    stepper.rates(t, &y, &mut f);
    let mut y1 = vec![0.0; len];
    let mut f1 = vec![0.0; len];
    let mut g0 = vec![0.0; nr];
    let mut g1 = vec![0.0; nr];
    if nr > 0 {
        roots(t, &y, &mut g0);
    }
    let mut steps = 0usize;
    loop {
        if steps >= settings.max_steps {
            return Err(SolverError::Failed {
                t,
                y,
                reason: format!("more than {} Verlet steps", settings.max_steps),
            });
        }
        let h_stab = settings.fraction * 2.0 / bound.at(model, t, &y);
        // land on the next breakpoint and on the end time, without leaving a sliver of a step
        let ClippedStep {
            h,
            t1,
            mut at_break,
            last,
            ..
        } = clip_step(t, h_stab.min(settings.h_max), t_end, &settings.breakpoints);
        stepper.step(t, &y, &f, h, at_break, &mut y1, &mut f1);
        let mut t1 = t1;
        let mut root = None;
        if nr > 0 {
            roots(t1, &y1, &mut g1);
            // the earliest sign change: locate one; if others changed sign before the located instant,
            // locate the earliest of those within the shorter step, and so on
            let earliest = |g0: &[f64], g1: &[f64], skip: Option<usize>| {
                (0..nr)
                    .filter(|&i| Some(i) != skip && changed(g0[i], g1[i]))
                    .min_by(|&i, &j| {
                        let ci = g0[i] / (g0[i] - g1[i]);
                        let cj = g0[j] / (g0[j] - g1[j]);
                        ci.total_cmp(&cj)
                    })
            };
            let mut hi = 1.0;
            let mut cand = earliest(&g0, &g1, None);
            while let Some(idx) = cand {
                let b = locate(
                    &stepper,
                    &roots,
                    (idx, nr),
                    (t, &y, &f, h),
                    g0[idx],
                    (hi, g1[idx]),
                );
                hi = b;
                stepper.step(t, &y, &f, b * h, None, &mut y1, &mut f1);
                t1 = t + b * h;
                at_break = None;
                roots(t1, &y1, &mut g1);
                root = Some(idx);
                cand = earliest(&g0, &g1, Some(idx));
            }
        }
        steps += 1;
        if !crate::solver::all_finite(&y1) {
            return Err(SolverError::NonFinite { t: t1, y: y1 });
        }
        let ctl = {
            let (yp, fp, yn, fn_) = (&y, &f, &y1, &f1);
            let interp = |tq: f64| -> Result<Vec<f64>, SolverError> {
                let slack = 1e-12 * t1.abs().max(1.0);
                if tq < t - slack || tq > t1 + slack {
                    return Err(SolverError::Failed {
                        t: tq,
                        y: yn.to_vec(),
                        reason: format!("interpolation outside the step [{t}, {t1}]"),
                    });
                }
                {
                    let mut out = vec![0.0; yp.len()];
                    hermite(t, yp, fp, t1, yn, fn_, tq, &mut out);
                    Ok(out)
                }
            };
            let view = StepView::new(t, t1, yn, root, &interp);
            observer(&view)
        };
        std::mem::swap(&mut y, &mut y1);
        std::mem::swap(&mut f, &mut f1);
        std::mem::swap(&mut g0, &mut g1);
        t = t1;
        if at_break.is_some() {
            // the rates after the breakpoint (the step ended on the left limit)
            stepper.rates(t, &y, &mut f);
        }
        let reason = match root {
            Some(index) => Some(StopReason::Root { index }),
            None if last => Some(StopReason::EndTime),
            None if ctl == Control::Stop => Some(StopReason::Observer),
            None => None,
        };
        if let Some(reason) = reason {
            return Ok(Outcome {
                t,
                y,
                reason,
                steps,
            });
        }
    }
}
