//! The Verlet integrator of the chain (`chain::verlet`): its step bound bounds the spectrum, it is of
//! second order, its energy error stays bounded with the mechanism locked, and its error estimate by
//! halving the step fraction bounds its actual error on the paper's case against the error-controlled
//! Tsit45. All set-ups are 3-D and none is a paper case except the last test.

mod common;

use tether_deploy::app::studies::{run_case, Variant};
use tether_deploy::chain::forces::{Brake, ChainModel, Mechanism, Reference};
use tether_deploy::chain::simulate::ChainMethod;
use tether_deploy::chain::verlet::{integrate_verlet, omega_bound, VerletSettings};
use tether_deploy::chain::{idx_l, tolerances, Chain, ChainParams};
use tether_deploy::solver::{integrate, Control, Events, Settings, SolverError};

const MU: f64 = 398600.4418e9;
const R0: f64 = 6371e3 + 850e3;

/// An affine brake F = f0 + p_l (l - l_ref) + p_V V, as the feedback law (23) is.
struct Affine {
    f0: f64,
    l_ref: f64,
    p_l: f64,
    p_v: f64,
}
impl Brake for Affine {
    fn force(&self, _t: f64, l: f64, v: f64) -> f64 {
        self.f0 + self.p_l * (l - self.l_ref) + self.p_v * v
    }
    fn gradient(&self, _t: f64, _l: f64, _v: f64) -> (f64, f64) {
        (self.p_l, self.p_v)
    }
}

/// [`common::tilted_chain`] about the Kepler circle of radius R0, with its orbital rate.
fn tilted(masses: &[f64], spacing: f64, first: f64, spin: f64) -> (Chain, Vec<f64>, f64) {
    let om = (MU / R0.powi(3)).sqrt();
    let (chain, y) = common::tilted_chain(masses, spacing, first, spin, om);
    (chain, y, om)
}

/// The stiffness part of the Jacobian (accelerations and V_l' against positions and l), from the
/// analytic Jacobian-vector product, and the square root of its largest |eigenvalue|.
fn highest_frequency(model: &ChainModel, y: &[f64]) -> f64 {
    let n = model.chain.n();
    let il = idx_l(n);
    let cols: Vec<usize> = (0..n)
        .flat_map(|k| (0..3).map(move |j| 6 * k + j))
        .chain(std::iter::once(il))
        .collect();
    let rows: Vec<usize> = (0..n)
        .flat_map(|k| (0..3).map(move |j| 6 * k + 3 + j))
        .chain(std::iter::once(il + 1))
        .collect();
    let m = cols.len();
    let mut a = nalgebra::DMatrix::<f64>::zeros(m, m);
    for (c, &col) in cols.iter().enumerate() {
        let mut u = vec![0.0; y.len()];
        u[col] = 1.0;
        let mut jv = vec![0.0; y.len()];
        model.jvp(0.0, y, &u, &mut jv);
        for (r, &row) in rows.iter().enumerate() {
            a[(r, c)] = jv[row];
        }
    }
    a.complex_eigenvalues()
        .iter()
        .map(|e| e.norm())
        .fold(0.0, f64::max)
        .sqrt()
}

#[test]
fn val_verlet_omega_bound_bounds_the_spectrum() {
    // The step is set from omega_bound; Verlet is stable only if it bounds the true highest frequency.
    // (a) A uniform 41-point chain, locked: Gershgorin's bound 2 sqrt(k/m) exceeds the top mode
    // 2 sqrt(k/m) sin(N pi / (2 (N + 1))) by 1 - sin(...) ~ 4e-4 plus the end masses' small share; so the
    // bound must also be tight, within 1 %. (b)-(c) Just after an insertion: a first link of 5 m and of
    // 0.5 m (rest) on a releasing mechanism of 0.3 kg and 0.05 kg, whose coupling the bound
    // over-estimates (Gershgorin on a non-symmetric coupling): it must bound, within a factor 3.
    let params = ChainParams::new(MU, 7070.0, 0.0, 0.3).unwrap();
    let mut masses = vec![0.15; 41];
    masses[0] = 16.0;
    masses[40] = 10.0;
    let (chain, y, _) = tilted(&masses, 750.0, 750.0, 0.0);
    let locked = ChainModel {
        params: &params,
        chain: &chain,
        mechanism: Mechanism::Locked,
        reference: Reference::Circular {
            radius: R0,
            omega: (MU / R0.powi(3)).sqrt(),
        },
    };
    let (bound, top) = (
        omega_bound(&locked, 0.0, &y),
        highest_frequency(&locked, &y),
    );
    assert!(
        bound >= top && bound <= 1.01 * top,
        "uniform chain: bound {bound} vs top {top}"
    );
    let brake = Affine {
        f0: 0.1,
        l_ref: 0.0,
        p_l: 0.243,
        p_v: 7.824,
    };
    for (first, m_i) in [(5.0, 0.3), (0.5, 0.05)] {
        let params = ChainParams::new(MU, 7070.0, 0.0, m_i).unwrap();
        let (chain, y, _) = tilted(&[16.0, 0.2, 0.2, 0.2, 10.0], 1000.0, first, 0.0);
        let model = ChainModel {
            params: &params,
            chain: &chain,
            mechanism: Mechanism::Release(&brake),
            reference: Reference::Circular {
                radius: R0,
                omega: (MU / R0.powi(3)).sqrt(),
            },
        };
        let (bound, top) = (omega_bound(&model, 0.0, &y), highest_frequency(&model, &y));
        eprintln!(
            "first link {first} m, m_i {m_i} kg: bound {bound} rad/s, highest mode {top} rad/s"
        );
        assert!(
            bound >= top && bound <= 3.0 * top,
            "first link {first} m, m_i {m_i} kg: bound {bound} vs top {top}"
        );
    }
}

fn max_diff(a: &[f64], b: &[f64], n: usize) -> f64 {
    // positions (relative, m) and the released length; velocities scaled by 100 s
    let mut e = 0.0f64;
    for k in 0..n {
        for j in 0..3 {
            e = e.max((a[6 * k + j] - b[6 * k + j]).abs());
            e = e.max(100.0 * (a[6 * k + 3 + j] - b[6 * k + 3 + j]).abs());
        }
    }
    let il = idx_l(n);
    e.max((a[il] - b[il]).abs())
        .max(100.0 * (a[il + 1] - b[il + 1]).abs())
}

#[test]
fn val_verlet_second_order() {
    // A spinning (taut, smooth) releasing 6-point chain in 3-D under an affine brake (its p_V / m_i = 26 1/s is the stiff real
    // mode the exponential half-kicks integrate), 300 s, no events. Reference: Tsit45 at rtol 1e-12
    // (its error ~1e-9 m, far below the Verlet errors of ~1e-4 to 1e-6 m). Halving the step fraction
    // must divide the error by 4: the observed order over 0.2 -> 0.1 -> 0.05 in [1.8, 2.2] (the
    // step sequence is variable, which costs second-order methods nothing when it varies smoothly).
    let params = ChainParams::new(MU, 7070.0, 0.0, 0.3).unwrap();
    let (chain, y0, _) = tilted(&[16.0, 0.2, 0.2, 0.2, 0.2, 10.0], 800.0, 300.0, 0.01);
    let n = chain.n();
    let l0 = y0[idx_l(n)];
    // the brake holds about the centrifugal tension, so the release stays slow and smooth
    let brake = Affine {
        f0: 10.0 * 0.01f64.powi(2) * l0,
        l_ref: l0,
        p_l: 0.243,
        p_v: 7.824,
    };
    let model = ChainModel {
        params: &params,
        chain: &chain,
        mechanism: Mechanism::Release(&brake),
        reference: Reference::Circular {
            radius: R0,
            omega: (MU / R0.powi(3)).sqrt(),
        },
    };
    let span = (0.0, 300.0);
    let reference = integrate(
        |t, y, dy| model.rhs(t, y, dy),
        Events::none(),
        &y0,
        span,
        &Settings {
            tol: tolerances(1e-12, 1.0, 1.0, n, 1e3),
            h0: 1e-5,
            max_steps: 50_000_000,
            linear: tether_deploy::solver::LinearAlgebra::Dense,
        },
        |_| Control::Continue,
    )
    .unwrap();
    let errs: Vec<f64> = [0.2, 0.1, 0.05]
        .iter()
        .map(|&fraction| {
            let out = integrate_verlet(
                &model,
                Events::none(),
                &y0,
                span,
                &VerletSettings {
                    fraction,
                    h_max: 1.0,
                    max_steps: 10_000_000,
                    breakpoints: vec![],
                },
                |_| Control::Continue,
            )
            .unwrap();
            max_diff(&out.y, &reference.y, n)
        })
        .collect();
    eprintln!("Verlet errors at fractions 0.2, 0.1, 0.05: {errs:?}");
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(
            (1.8..=2.2).contains(&order),
            "observed order {order} (errors {errs:?})"
        );
    }
}

#[test]
fn val_verlet_locked_energy_bounded() {
    // A spinning (taut) chain, locked mechanism, absolute coordinates (an autonomous Hamiltonian system): Verlet is symplectic,
    // so its energy error oscillates at O(h^2) without drift. Over one orbit (6 000 s): (i) the largest
    // error over the second half is within 1.5 times that over the first half (a drift linear in time
    // would double it); (ii) halving the fraction divides the largest error by 4 within [3, 5.3]
    // (second order with the oscillation's sampling).
    let params = ChainParams::new(MU, 7070.0, 0.0, 0.3).unwrap();
    let (chain, yr, om) = tilted(&[16.0, 0.2, 0.2, 0.2, 10.0], 1500.0, 1500.0, 0.01);
    let n = chain.n();
    // to absolute coordinates
    let mut y0 = yr.clone();
    for k in 0..n {
        y0[6 * k] += R0;
        y0[6 * k + 4] += R0 * om;
    }
    let model = ChainModel {
        params: &params,
        chain: &chain,
        mechanism: Mechanism::Locked,
        reference: Reference::Absolute,
    };
    let e0 = model.energy(0.0, &y0);
    let scale = model.energy(0.0, &y0).abs();
    let halves = |fraction: f64| {
        let mut worst = [0.0f64; 2];
        integrate_verlet(
            &model,
            Events::none(),
            &y0,
            (0.0, 6000.0),
            &VerletSettings {
                fraction,
                h_max: 1.0,
                max_steps: 10_000_000,
                breakpoints: vec![],
            },
            |v| {
                let e = ((model.energy(v.t, v.y) - e0) / scale).abs();
                let i = usize::from(v.t > 3000.0);
                worst[i] = worst[i].max(e);
                Control::Continue
            },
        )
        .unwrap();
        worst
    };
    let a = halves(0.4);
    let b = halves(0.2);
    for w in [a, b] {
        assert!(w[1] <= 1.5 * w[0], "energy error grows: halves {w:?}");
    }
    let ratio = a[0].max(a[1]) / b[0].max(b[1]);
    eprintln!("relative energy error by half orbit: fraction 0.4 {a:?}, 0.2 {b:?}");
    assert!((3.0..=5.3).contains(&ratio), "ratio {ratio}: {a:?} {b:?}");
}

#[test]
fn val_verlet_refuses_damped_links_and_bad_fractions() {
    let (chain, y0, om) = tilted(&[16.0, 0.2, 10.0], 1000.0, 1000.0, 0.0);
    for (damping, fraction, field) in [
        (2.0, 0.5, "damping"),
        (0.0, 1.0, "fraction"),
        (0.0, 0.0, "fraction"),
    ] {
        let params = ChainParams::new(MU, 7070.0, damping, 0.3).unwrap();
        let model = ChainModel {
            params: &params,
            chain: &chain,
            mechanism: Mechanism::Locked,
            reference: Reference::Circular {
                radius: R0,
                omega: om,
            },
        };
        let r = integrate_verlet(
            &model,
            Events::none(),
            &y0,
            (0.0, 10.0),
            &VerletSettings {
                fraction,
                h_max: 1.0,
                max_steps: 1000,
                breakpoints: vec![],
            },
            |_| Control::Continue,
        );
        match r {
            Err(SolverError::Setting { field: f, .. }) => assert_eq!(f, field),
            other => panic!("expected a setting error on {field}, got {other:?}"),
        }
    }
}

#[test]
fn val_verlet_error_estimate_bounds_its_error_on_the_paper_case() {
    // Law (24), ideal separation, 3 km segments: the smooth measures of the Verlet runs at fractions
    // 0.25 and 0.125 against Tsit45 at rtol 1e-9 (whose own error is below 1e-5 m: work-precision in
    // validation/CHAIN.md). For a second-order method the error at 0.25 is estimated as 4/3 of the
    // difference between the two runs; the actual difference from Tsit45 must lie within 3 times that
    // estimate plus 1e-4 m (Tsit45's error and the round-off of the measures). The maximum rate error is
    // left out: it is a peak sampled at the output and event times, which differ between methods.
    let mut cs = tether_deploy::scenario::Scenario::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("paper-cases/chain_law24_fig5a.toml"),
    )
    .unwrap()
    .chain()
    .unwrap()
    .case;
    cs.separation = cs.ideal_separation();
    let run = |m: ChainMethod, rtol: f64| {
        run_case(&cs, &Variant::Method(m, rtol), false)
            .unwrap()
            .errors
    };
    let t = run(ChainMethod::Explicit, 1e-9);
    let a = run(ChainMethod::Verlet { fraction: 0.25 }, 1e-7);
    let b = run(ChainMethod::Verlet { fraction: 0.125 }, 1e-7);
    for (name, vt, va, vb) in [
        (
            "final length error",
            t.final_length_error_m,
            a.final_length_error_m,
            b.final_length_error_m,
        ),
        (
            "max length error",
            t.max_length_error_m,
            a.max_length_error_m,
            b.max_length_error_m,
        ),
        (
            "end body offset",
            t.end_body_offset_m,
            a.end_body_offset_m,
            b.end_body_offset_m,
        ),
        (
            "final rate error x 100 s",
            100.0 * t.final_rate_error_m_per_s,
            100.0 * a.final_rate_error_m_per_s,
            100.0 * b.final_rate_error_m_per_s,
        ),
    ] {
        let estimate = 4.0 / 3.0 * (va - vb).abs();
        eprintln!("{name}: Tsit45 {vt}, Verlet 0.25 {va} (estimate {estimate:.2e}), 0.125 {vb}");
        assert!(
            (va - vt).abs() <= 3.0 * estimate + 1e-4,
            "{name}: Verlet 0.25 {va}, 0.125 {vb}, Tsit45 {vt}"
        );
    }
}
