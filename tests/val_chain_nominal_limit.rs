//! Very stiff links, two points and a weightless tether: the chain model with its mechanism against the
//! nominal model with the same mechanism, law (24) closing the loop in both on their own state.
//!
//! What the two models do differently, and what each leaves in the comparison (relative sizes):
//! - the mechanism's inertia m_i: the chain integrates m_i dV_l/dt = T - F (29); the nominal model sees
//!   the tension T. Made consistent by [`accelerations_with_mechanism`] (T = F + m_i L'', exact in the
//!   rigid limit); without it the tension differs by m_i L'' (the negative control below);
//! - gravity: both exact, but the nominal model holds the centre of mass on its circular orbit while the
//!   chain's centre of mass is free; the tidal force scales like R^-3, so a radial excursion dR of the
//!   centre of mass changes it by 3 dR / R_c, and law (24) turns a relative force error eps into a length
//!   error 3 eps / (a - 3) = 1.5 eps (a = 5) at its equilibrium;
//! - the stretch of the link, T / c (2.5e-8 here): the law acts on the released length l, the distance is
//!   l (1 + T / c);
//! - the link's damping (1e6 N s, to damp the bodies' axial bounce on the stiff link, which the rigid model
//!   does not have): in the quasi-static limit the total tension is a constraint force fixed by the
//!   dynamics, so the damping only moves part of it from the elastic to the viscous term (checked: 3e5,
//!   1e6 and 3e6 N s give the same length difference to 4 digits);
//! - the mechanism cannot reel tether in: where law (24) asks for L' < 0 the chain's brake locks, the
//!   nominal model follows the law. The comparison ends there, and the test checks that the lock happens
//!   where the nominal rate crosses zero.
//!
//! Not the paper's system: 25 kg and 8 kg, weightless tether, H = 800 km, law (24) with a = 5, b = 4 to
//! L_end = 8 km (its lower limit F_min = 5 mN keeps F_n > 0: the chain's mechanism cannot push, the
//! nominal model could), m_i = 0.3 kg (the paper's), c = 7.07e6 N (1000 times the paper's), separation at
//! 2 m/s along the local vertical.

use tether_deploy::chain::forces::Brake;
use tether_deploy::chain::insertion::VelocityRule;
use tether_deploy::chain::simulate::{
    simulate, ChainMethod, ChainRun, ChainSpec, MechanismMode, Sample, Separation,
};
use tether_deploy::chain::ChainParams;
use tether_deploy::control::laws::Law24;
use tether_deploy::nominal::lagrangian::{
    accelerations_lagrange, accelerations_with_mechanism, Gravity,
};
use tether_deploy::nominal::tolerances;
use tether_deploy::params::{Earth, Orbit, SystemParams};
use tether_deploy::solver::{
    integrate, Control, Events, ImplicitMethod, LinearAlgebra, Settings, Tolerances,
};

/// Mechanism inertia, kg (the paper's 0.3 kg).
const M_I: f64 = 0.3;
/// Link stiffness EA, N (1000 times the paper's 7070 N).
const STIFFNESS: f64 = 7.07e6;
/// Link damping, N s: overdamps the axial bounce of the bodies on the link at every length up to L_end
/// (damping ratio eta sqrt(1/M_e + 1/m_i) / (2 sqrt(c L)) = 3.9 at 8 km).
const DAMPING: f64 = 1e6;
/// Output interval of both models, s.
const DT: f64 = 50.0;

struct Case {
    sys: SystemParams,
    orbit: Orbit,
    l_end: f64,
    law: Law24,
}

fn case() -> Case {
    let sys = SystemParams::new(25.0, 8.0, 0.0).unwrap();
    let orbit = Orbit::circular(Earth::default(), 800e3).unwrap();
    let l_end = 8e3;
    let law = Law24::new(5.0, 4.0, l_end, orbit.omega(), sys, Some(0.005), None).unwrap();
    Case {
        sys,
        orbit,
        l_end,
        law,
    }
}

/// Law (24) on the mechanism's own l and V_l. In the chain its lower limit F_min is the mechanism's
/// `Free` mode (a located event, `ChainSpec::f_min`); the nominal model applies max(F24, F_min).
struct LawBrake<'a> {
    law: &'a Law24,
}

impl LawBrake<'_> {
    fn floored(&self, l: f64, v: f64) -> f64 {
        self.force(0.0, l, v).max(self.law.f_min.unwrap())
    }
}

impl Brake for LawBrake<'_> {
    fn force(&self, _t: f64, l: f64, v: f64) -> f64 {
        self.law.formula(&[l, v, 0.0, 0.0, 0.0, 0.0, 0.0])
    }
    fn gradient(&self, t: f64, l: f64, v: f64) -> (f64, f64) {
        // law (24) is smooth in (l, V_l); central differences at these steps are exact to ~1e-9 relative
        let (hl, hv) = (1e-3, 1e-6);
        let fl = (self.force(t, l + hl, v) - self.force(t, l - hl, v)) / (2.0 * hl);
        let fv = (self.force(t, l, v + hv) - self.force(t, l, v - hv)) / (2.0 * hv);
        (fl, fv)
    }
}

/// A sample of the nominal model: time (s), L (m), L' (m/s), tension (N).
#[derive(Clone, Copy)]
struct NominalSample {
    t: f64,
    l: f64,
    l_dot: f64,
    tension: f64,
}

/// The nominal model with the exact potential, law (24) with its floor, the mechanism's inertia `m_i`
/// (0: T = F), sampled every `DT`; also returns the first time after 100 s at which L' falls through 0.
fn nominal(c: &Case, m_i: f64, t_end: f64) -> (Vec<NominalSample>, Option<f64>) {
    let (sys, orbit) = (c.sys, c.orbit);
    let brake = LawBrake { law: &c.law };
    let accel = |y: &[f64]| {
        let yy = [y[0], y[1], y[2], y[3], y[4], y[5]];
        accelerations_with_mechanism(
            &sys,
            &orbit,
            &yy,
            0.0,
            brake.floored(y[0], y[1]),
            m_i,
            Gravity::Exact,
        )
        .unwrap()
    };
    let mut out = Vec::new();
    let mut next = DT;
    let mut crossing = None;
    let y0 = [0.01, 2.0, 0.0, 0.0, 0.0, 0.0];
    integrate(
        |_t, y, dy| {
            let (_, a) = accel(y);
            dy[0] = y[1];
            dy[1] = a[0];
            dy[2] = y[3];
            dy[3] = a[1];
            dy[4] = y[5];
            dy[5] = a[2];
        },
        Events::none(),
        &y0,
        // from L0 = 1 cm at t0 = L0 / V0, as the chain (and every program) starts
        (y0[0] / y0[1], t_end),
        &Settings::new(Tolerances {
            rtol: 1e-12,
            atol: tolerances(1e-12).atol[..6].to_vec(),
        }),
        |v| {
            if crossing.is_none() && v.t_prev > 100.0 && v.y[1] < 0.0 {
                // L' fell through 0 in this step: bisect the dense output to 1e-6 s
                let (mut lo, mut hi) = (v.t_prev, v.t);
                while hi - lo > 1e-6 {
                    let mid = 0.5 * (lo + hi);
                    if v.interpolate(mid).unwrap()[1] < 0.0 {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                crossing = Some(0.5 * (lo + hi));
            }
            while next <= v.t {
                let y = v.interpolate(next).unwrap();
                out.push(NominalSample {
                    t: next,
                    l: y[0],
                    l_dot: y[1],
                    tension: accel(&y).0,
                });
                next += DT;
            }
            Control::Continue
        },
    )
    .unwrap();
    (out, crossing)
}

/// The two-point chain at relative tolerance `rtol`, absolute rtol m and rtol m/s (the link's stretch,
/// T L / c, is 2e-7 m to 2e-4 m here: it must be resolved far below that) to `t_end`, with the
/// mechanism's inertia `m_i` (kg), integrated with `method` (sparse).
fn chain(c: &Case, m_i: f64, method: ImplicitMethod, rtol: f64, t_end: f64) -> ChainRun {
    let spec = ChainSpec {
        sys: c.sys,
        orbit: c.orbit,
        params: ChainParams::new(c.orbit.mu(), STIFFNESS, DAMPING, m_i).unwrap(),
        segment: c.l_end,
        first_min: 0.5 * c.l_end,
        n_final: 2,
        rule: VelocityRule::Material,
        gains: (0.0, 0.0),
        f_min: c.law.f_min.unwrap(),
        method: ChainMethod::Implicit(method, LinearAlgebra::Sparse),
        rtol,
        t_end,
        dt_out: DT,
        points_every: 0,
        pos_scale: 1.0,
        vel_scale: 1.0,
        initial_orbit: None,
    };
    let sep = Separation {
        v0: 2.0,
        l0: 0.01,
        d_theta: 0.0,
        d_beta: 0.0,
    };
    simulate(&spec, &LawBrake { law: &c.law }, &sep, c.l_end, |_| {}).unwrap()
}

/// Distance between the two bodies of a sample, m.
fn body_distance(s: &Sample) -> f64 {
    ((s.body2[0] - s.body1[0]).powi(2)
        + (s.body2[1] - s.body1[1]).powi(2)
        + (s.body2[2] - s.body1[2]).powi(2))
    .sqrt()
}

/// The chain's samples on the common grid of every `DT` (the run also samples its start and its end).
fn grid(run: &ChainRun) -> Vec<&Sample> {
    run.samples
        .iter()
        .filter(|s| (s.t / DT - (s.t / DT).round()).abs() < 1e-9 && s.t > 0.5 * DT)
        .collect()
}

/// The nominal sample at the chain sample's time.
fn at(nom: &[NominalSample], t: f64) -> NominalSample {
    *nom.iter()
        .find(|n| (n.t - t).abs() < 1e-6)
        .expect("both models sample every DT")
}

/// Time of the chain's first switch to `Locked`, s.
fn first_lock(run: &ChainRun) -> Option<f64> {
    run.switches
        .iter()
        .find(|s| s.2 == MechanismMode::Locked)
        .map(|s| s.0)
}

/// The a-priori bound on the relative length difference while both release: 1.5 x 3 dR / R_c for the
/// free centre of mass (dR its largest radial excursion in the chain run) plus the largest stretch T / c.
fn length_bound(c: &Case, run: &ChainRun) -> f64 {
    let (mut dr, mut t_max) = (0.0f64, 0.0f64);
    for s in &run.samples {
        let r = (s.cm[0].powi(2) + s.cm[1].powi(2) + s.cm[2].powi(2)).sqrt();
        dr = dr.max((r - c.orbit.radius()).abs());
        t_max = t_max.max(s.t0);
    }
    1.5 * 3.0 * dr / c.orbit.radius() + t_max / STIFFNESS
}

#[test]
fn val_chain_stiff_two_points_reproduce_the_nominal_model_with_its_mechanism() {
    check_against_nominal(M_I, ImplicitMethod::Bdf);
}

#[test]
fn val_chain_stiff_two_points_with_a_light_mechanism() {
    // m_i = 1 g: the reel on the 1 cm first link at the start is far stiffer (eigenvalues of the damped
    // strain ~eta / (l m_i) ~ 1e11 1/s). BDF fails there (error-test failures at 5317 s) and ESDIRK34 at
    // the start (2.4e-7 s), each with an error naming the time and state; TR-BDF2 runs, and the same
    // bounds hold.
    check_against_nominal(1e-3, ImplicitMethod::TrBdf2);
}

/// The comparison of the module documentation for a mechanism of inertia `m_i` (kg) in both models,
/// the chain integrated with `method`.
fn check_against_nominal(m_i: f64, method: ImplicitMethod) {
    let c = case();
    let t_end = c.orbit.period();
    let (nom, crossing) = nominal(&c, m_i, t_end);
    let crossing =
        crossing.expect("law (24) overshoots L_end and asks for L' < 0 within one orbit");
    let run = chain(&c, m_i, method, 1e-12, t_end);
    let coarse = chain(&c, m_i, method, 1e-11, t_end);
    assert!(run.insertions.is_empty());

    // The mechanism locks where the nominal model's rate crosses zero. Tolerance 1 s: the rates differ by
    // about the length bound times L_end times the closed-loop rate (~1e-5 x 8e3 m x 2.5e-3 1/s = 2e-4 m/s),
    // and L'' at the crossing is ~5e-4 m/s^2, so the crossings differ by ~0.4 s at most.
    let lock = first_lock(&run).expect("the chain's brake locks when V_l reaches 0");
    assert!(
        (lock - crossing).abs() <= 1.0,
        "chain locks at {lock} s, nominal L' = 0 at {crossing} s"
    );

    let bound_l = length_bound(&c, &run);
    let (mut worst_l, mut worst_t) = (0.0f64, 0.0f64);
    for (s, sc) in grid(&run).into_iter().zip(grid(&coarse)) {
        if s.t <= 100.0 || s.t >= crossing {
            continue;
        }
        assert_eq!(s.t, sc.t, "both chain runs sample every DT");
        let n = at(&nom, s.t);
        let rel_l = (body_distance(s) - n.l).abs() / n.l;
        // the tension of the stiff link is c times the stretch, resolved only to the solver's absolute
        // tolerance: its numerical error is estimated by the difference from the run at 10 x the tolerance
        let numerical = (s.t0 - sc.t0).abs() / n.tension;
        let rel_t = (s.t0 - n.tension).abs() / n.tension;
        worst_l = worst_l.max(rel_l / bound_l);
        worst_t = worst_t.max(rel_t / (bound_l + numerical));
        assert!(
            rel_l <= bound_l,
            "t = {}: chain {} m vs nominal {} m (rel {rel_l:e}, bound {bound_l:e})",
            s.t,
            body_distance(s),
            n.l
        );
        // the tension follows the length through law (24) (L dF/dL ~ F here), hence the same model bound
        assert!(
            rel_t <= bound_l + numerical,
            "t = {}: chain tension {} N vs nominal {} N (rel {rel_t:e}, bound {bound_l:e} + numerical {numerical:e})",
            s.t,
            s.t0,
            n.tension
        );
    }
    eprintln!(
        "lock {lock:.3} s vs crossing {crossing:.3} s; length bound {bound_l:.3e}; worst length / bound = \
         {worst_l:.3}, worst tension / bound = {worst_t:.3}"
    );

    // After the crossing the models differ in kind: law (24) reels tether in, the mechanism cannot.
    let last = *grid(&run).last().unwrap();
    let n_last = at(&nom, last.t);
    let n_cross = nom.iter().rev().find(|n| n.t < crossing).unwrap();
    assert_eq!(last.mode, MechanismMode::Locked);
    assert!(
        n_last.l_dot < 0.0 && n_last.l < n_cross.l - 10.0,
        "the nominal law reels in: L {} m at {} s, {} m at {} s",
        n_last.l,
        n_last.t,
        n_cross.l,
        n_cross.t
    );
    assert!(
        (last.l - n_cross.l).abs() < 1.0,
        "the chain's released length stays near its value at the lock: {} m",
        last.l
    );
}

#[test]
fn val_chain_stiff_two_points_negative_control_nominal_model_without_the_mechanism() {
    // The same comparison against the nominal model with T = F (no mechanism inertia) must fail by far:
    // m_i L'' is up to a few percent of F here.
    let c = case();
    let t_end = 5300.0;
    let (nom, _) = nominal(&c, 0.0, t_end);
    let run = chain(&c, M_I, ImplicitMethod::Bdf, 1e-11, t_end);
    let bound_l = length_bound(&c, &run);
    let (mut worst_l, mut worst_t) = (0.0f64, 0.0f64);
    for s in grid(&run).into_iter().filter(|s| s.t > 100.0) {
        let n = at(&nom, s.t);
        worst_l = worst_l.max((body_distance(s) - n.l).abs() / n.l);
        worst_t = worst_t.max((s.t0 - n.tension).abs() / n.tension);
    }
    eprintln!("without the mechanism: worst length {worst_l:.3e}, tension {worst_t:.3e}, bound {bound_l:.3e}");
    assert!(
        worst_l > 10.0 * bound_l && worst_t > 10.0 * bound_l,
        "{worst_l:e}, {worst_t:e} vs {bound_l:e}"
    );
}

#[test]
fn val_nominal_mechanism_inertia_adds_m_i_l_ddot_to_the_tension() {
    // accelerations_with_mechanism against its definition, at a 3-D state with a massive tether (not the
    // paper's): the tension it returns equals F + m_i L'' of the accelerations it returns, and those are
    // the plain model's accelerations at that tension; m_i = 0 gives T = F. Tolerance: the affine solve is
    // exact, so only round-off of a 3x3 solve, ~1e-13 relative.
    let sys = SystemParams::new(40.0, 12.0, 3e-4).unwrap();
    let orbit = Orbit::circular(Earth::default(), 650e3).unwrap();
    let y = [2500.0, 1.3, 0.4, 2e-4, -0.2, 3e-4];
    for gravity in [Gravity::SecondOrder, Gravity::Exact] {
        for m_i in [0.0, 0.3, 2.0] {
            let f = 0.07;
            let (t, a) =
                accelerations_with_mechanism(&sys, &orbit, &y, 10.0, f, m_i, gravity).unwrap();
            let plain = accelerations_lagrange(&sys, &orbit, &y, 10.0, t, gravity).unwrap();
            assert!((t - (f + m_i * a[0])).abs() <= 1e-13 * f.abs().max(t.abs()));
            for i in 0..3 {
                assert!((a[i] - plain[i]).abs() <= 1e-12 * plain[i].abs().max(1e-12));
            }
            if m_i == 0.0 {
                assert_eq!(t, f);
            }
        }
    }
    assert!(
        accelerations_with_mechanism(&sys, &orbit, &y, 0.0, 0.1, -1.0, Gravity::Exact).is_none()
    );
}
