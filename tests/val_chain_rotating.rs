//! The chain's implicit integration in axes turning with the orbit (`chain::rotating`): the change of
//! variables is exact (round trip, the chain rule for z = R^T y, the Jacobian-vector product against
//! finite differences and inside the pattern), the radial equilibrium is a fixed point there (negative
//! control: a librating chain is not), and an integration in turning axes agrees with the inertial one
//! and with the explicit method. 3-D states and chains that are not the paper's.

mod common;

use tether_deploy::chain::equilibrium::{
    evenly_spaced_radii, radial_equilibrium, Orientation, RadialEquilibrium,
};
use tether_deploy::chain::forces::{ChainModel, ConstantBrake, Mechanism};
use tether_deploy::chain::rotating::{integrate_implicit_turning, Rotating};
use tether_deploy::chain::{idx_l, tolerances, ChainParams};
use tether_deploy::params::Earth;
use tether_deploy::solver::{
    integrate, integrate_implicit_with_pattern, Control, Events, ImplicitMethod, LinearAlgebra,
    Settings,
};

const MU: f64 = Earth::DEFAULT_MU;

/// A 12 km chain of 7 points (15 kg and 6 kg bodies, 0.4 kg/km) at its radial equilibrium, centre of
/// mass on a 700 km orbit, body 1 at the bottom.
fn equilibrium() -> RadialEquilibrium {
    let n = 7;
    let seg = 12e3 / (n - 1) as f64;
    let mut m = vec![0.4e-3 * seg; n];
    m[0] = 15.0;
    m[n - 1] = 6.0;
    let radii = evenly_spaced_radii(
        &m,
        Earth::DEFAULT_RADIUS + 700e3,
        12e3,
        Orientation::Body1Down,
    )
    .unwrap();
    radial_equilibrium(MU, 5000.0, &m, &radii).unwrap()
}

/// A 3-D state near the equilibrium: turned 8 deg in plane, inner points pushed out of plane (3 m per
/// point) and moving out of plane, and moved by `radial` m along the local X axis (0.5 m slackens links,
/// whose stretch is ~0.1 m), the mechanism releasing at 1.2 m/s.
fn perturbed(eq: &RadialEquilibrium, radial: f64) -> Vec<f64> {
    let mut y = eq.librating_state(8f64.to_radians(), eq.reference());
    for k in 1..eq.n() - 1 {
        y[6 * k + 2] += 3.0 * k as f64;
        y[6 * k + 5] += 0.02 * (k as f64 - 3.0);
        y[6 * k] += radial;
    }
    y[idx_l(eq.n()) + 1] = 1.2;
    y
}

/// The model of the equilibrium's chain relative to the equilibrium's own (co-rotating Kepler) reference.
fn on_reference<'a>(
    p: &'a ChainParams,
    eq: &'a RadialEquilibrium,
    mechanism: Mechanism<'a>,
) -> ChainModel<'a> {
    ChainModel {
        params: p,
        chain: &eq.chain,
        mechanism,
        reference: eq.reference(),
    }
}

fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |a, b| a.max(b.abs()))
}

#[test]
fn val_chain_rotating_round_trip_and_chain_rule() {
    let eq = equilibrium();
    let p = ChainParams::new(MU, eq.stiffness, 0.0, 0.3).unwrap();
    let model = on_reference(&p, &eq, Mechanism::Locked);
    let rot = Rotating::new(model.reference, eq.n());
    let y = perturbed(&eq, 0.5);
    for t in [0.0, 777.7, 5432.1] {
        // a rotation rounds each component a few times: 4 eps of the 3-vector's size
        let back = rot.to_inertial(t, &rot.to_turning(t, &y));
        for (a, b) in back.iter().zip(&y) {
            assert!(
                (a - b).abs() <= 4.0 * f64::EPSILON * max_abs(&y),
                "{a} vs {b}"
            );
        }
        // z' = d/dt (R^T y) = R^T f + (R^T)' y, with (R^T)' by central differences in t alone. Step
        // 0.01 s: truncation (Omega h)^2 / 6 ~ 2e-11 and round-off eps / (Omega h) ~ 2e-11 of the
        // Omega term (Omega |y|, |y| the largest component): 1e-9 of Omega |y| + |f| leaves room.
        let h = 1e-2;
        let mut f = vec![0.0; y.len()];
        model.rhs(t, &y, &mut f);
        let rtf = rot.to_turning(t, &f);
        let (zp, zm) = (rot.to_turning(t + h, &y), rot.to_turning(t - h, &y));
        let expected: Vec<f64> = (0..y.len())
            .map(|i| rtf[i] + (zp[i] - zm[i]) / (2.0 * h))
            .collect();
        let mut dz = vec![0.0; y.len()];
        rot.rhs(&model, t, &rot.to_turning(t, &y), &mut dz);
        let scale = rot.omega * max_abs(&y) + max_abs(&f);
        for (i, (a, b)) in dz.iter().zip(&expected).enumerate() {
            assert!(
                (a - b).abs() <= 1e-9 * scale,
                "t = {t}, component {i}: {a} vs {b}"
            );
        }
    }
}

#[test]
fn val_chain_rotating_jvp_matches_finite_differences_and_the_pattern() {
    // Central differences as in val_chain_core (1 cm in position, 1e-5 m/s in velocity; 1e-6 of the
    // product's norm), here of the turning-axes right-hand side, at t != 0 (R is not the identity), with
    // and without damping, locked and releasing.
    let eq = equilibrium();
    let brake = ConstantBrake(0.04);
    for (damping, release) in [(0.0, false), (0.0, true), (4.0, true)] {
        let p = ChainParams::new(MU, eq.stiffness, damping, 0.3).unwrap();
        let mechanism = if release {
            Mechanism::Release(&brake)
        } else {
            Mechanism::Locked
        };
        let model = on_reference(&p, &eq, mechanism);
        let rot = Rotating::new(model.reference, eq.n());
        let t = 1234.5;
        let z = rot.to_turning(t, &perturbed(&eq, 0.5));
        let nn = z.len();
        let pattern = rot.jacobian_pattern(&model);
        for dir in 0..6 {
            let u = common::chain_direction(nn, dir);
            let mut jv = vec![0.0; nn];
            rot.jvp(&model, t, &z, &u, &mut jv);
            let h = 1e-2;
            let zp: Vec<f64> = (0..nn).map(|i| z[i] + h * u[i]).collect();
            let zm: Vec<f64> = (0..nn).map(|i| z[i] - h * u[i]).collect();
            let (mut fp, mut fm) = (vec![0.0; nn], vec![0.0; nn]);
            rot.rhs(&model, t, &zp, &mut fp);
            rot.rhs(&model, t, &zm, &mut fm);
            let fd: Vec<f64> = (0..nn).map(|i| (fp[i] - fm[i]) / (2.0 * h)).collect();
            let scale = fd.iter().map(|x| x * x).sum::<f64>().sqrt();
            let err = (0..nn).map(|i| (jv[i] - fd[i]).powi(2)).sum::<f64>().sqrt();
            assert!(
                err <= 1e-6 * scale,
                "damping {damping} release {release} dir {dir}: {err:e} vs {scale:e}"
            );
        }
        // every structural non-zero of the turning Jacobian is in its pattern: unit columns
        for col in 0..nn {
            let mut e = vec![0.0; nn];
            e[col] = 1.0;
            let mut jv = vec![0.0; nn];
            rot.jvp(&model, t, &z, &e, &mut jv);
            for (row, v) in jv.iter().enumerate() {
                if *v != 0.0 {
                    assert!(
                        pattern.binary_search(&(row, col)).is_ok(),
                        "({row}, {col}) = {v} is not in the pattern"
                    );
                }
            }
        }
    }
}

#[test]
fn val_chain_rotating_equilibrium_is_a_fixed_point() {
    // At the radial equilibrium the chain turns rigidly at Omega, so its turning-axes state is constant:
    // z' = 0 up to round-off. Its size: the links' tensions c (d/l - 1) lose ~eps |q| / l of strain to the
    // rounding of the positions (|q| ~ 6 km from the reference point, l = 2 km), i.e. ~c eps |q| / (l m)
    // ~ 1e-11 m/s^2 on the 0.8 kg inner points, against accelerations Omega^2 |q| ~ 7e-3 m/s^2 in
    // inertial axes. Bound 1e-8 of the inertial rates. Negative control: the librating chain (8 deg) has
    // z' of the order of the tidal accelerations, far above the bound.
    let eq = equilibrium();
    let p = ChainParams::new(MU, eq.stiffness, 0.0, 0.3).unwrap();
    let model = on_reference(&p, &eq, Mechanism::Locked);
    let rot = Rotating::new(model.reference, eq.n());
    for t in [0.0, 2500.0] {
        let y = eq.state_at(t, eq.reference());
        let mut f = vec![0.0; y.len()];
        model.rhs(t, &y, &mut f);
        let mut dz = vec![0.0; y.len()];
        rot.rhs(&model, t, &rot.to_turning(t, &y), &mut dz);
        assert!(
            max_abs(&dz) <= 1e-8 * max_abs(&f),
            "t = {t}: |z'| = {:e} vs |f| = {:e}",
            max_abs(&dz),
            max_abs(&f)
        );
        let yl = eq.librating_state(8f64.to_radians(), eq.reference());
        let mut dzl = vec![0.0; y.len()];
        rot.rhs(&model, 0.0, &yl, &mut dzl);
        assert!(max_abs(&dzl) > 1e-4 * max_abs(&f), "{:e}", max_abs(&dzl));
    }
}

#[test]
fn val_chain_rotating_integration_agrees_with_inertial_and_explicit() {
    // The perturbed 3-D chain with every link taut (mechanism locked), 600 s at rtol 1e-9: the
    // turning-axes and inertial-axes ESDIRK34 runs and Tsit45 at 1e-11 (itself within 2.3e-9 m of Tsit45
    // at 1e-12) must agree to the accuracy the tolerance asks (atol 1e-6 m in position with pos_scale
    // 1e3): 1e-4 m leaves room for the global error accumulated over ~4e4 steps (measured: 1.9e-5 m
    // turning, 2.4e-5 m inertial), and a wrong sign of the Omega term (the state would turn the other way
    // at 1e-3 rad/s) gives kilometres. With slack links (the state of the other tests) the one-sided
    // links make the motion so sensitive that Tsit45 at 1e-11 and 1e-12 differ by 0.5 m: not a
    // comparison of methods.
    let eq = equilibrium();
    let p = ChainParams::new(MU, eq.stiffness, 0.0, 0.3).unwrap();
    let model = on_reference(&p, &eq, Mechanism::Locked);
    let y0 = perturbed(&eq, 0.0);
    let n = eq.n();
    let settings = |rtol: f64| Settings {
        tol: tolerances(rtol, 1e3, 1.0, n, 1e9),
        h0: 1e-3,
        max_steps: 10_000_000,
        linear: LinearAlgebra::Sparse,
    };
    let span = (100.0, 700.0);
    let turning = integrate_implicit_turning(
        &model,
        Events::none(),
        &y0,
        span,
        &settings(1e-9),
        ImplicitMethod::Esdirk34,
        |_| Control::Continue,
    )
    .unwrap();
    let inertial = integrate_implicit_with_pattern(
        |t, y, dy| model.rhs(t, y, dy),
        |t, y, u, jv| model.jvp(t, y, u, jv),
        &model.jacobian_pattern(),
        Events::none(),
        &y0,
        span,
        &settings(1e-9),
        ImplicitMethod::Esdirk34,
        |_| Control::Continue,
    )
    .unwrap();
    let tsit45 = |rtol: f64| {
        integrate(
            |t, y, dy| model.rhs(t, y, dy),
            Events::none(),
            &y0,
            span,
            &settings(rtol),
            |_| Control::Continue,
        )
        .unwrap()
    };
    let (explicit, reference) = (tsit45(1e-11), tsit45(1e-12));
    let worst = |y: &[f64]| {
        (0..6 * n)
            .filter(|i| i % 6 < 3)
            .map(|i| (y[i] - explicit.y[i]).abs())
            .fold(0.0f64, f64::max)
    };
    eprintln!(
        "worst position difference from Tsit45 at 1e-11: turning {:e} m, inertial {:e} m, Tsit45 at 1e-12 {:e} m",
        worst(&turning.y),
        worst(&inertial.y),
        worst(&reference.y)
    );
    for k in 0..n {
        for j in 0..3 {
            let i = 6 * k + j;
            for (name, y) in [("turning", &turning.y), ("inertial", &inertial.y)] {
                assert!(
                    (y[i] - explicit.y[i]).abs() <= 1e-4,
                    "{name}: point {k} axis {j}: {} vs {} m",
                    y[i],
                    explicit.y[i]
                );
            }
        }
    }
    eprintln!(
        "steps: turning {}, inertial {}, explicit {}",
        turning.steps, inertial.steps, explicit.steps
    );
}

#[test]
fn val_chain_librating_state_is_the_equilibrium_turned_rigidly() {
    // RadialEquilibrium::librating_state: angle 0 gives the equilibrium state; any angle keeps every link
    // length and the centre of mass's position and velocity, and turns the chain about it at Omega.
    // Tolerance 1e-8 m (and 1e-11 m/s): the positions are differences of ~7e6 m absolute coordinates,
    // rounded to ~1e-9 m.
    let eq = equilibrium();
    let reference = eq.reference();
    let n = eq.n();
    let y_eq = eq.state(reference);
    let y0 = eq.librating_state(0.0, reference);
    for i in 0..6 * n {
        let tol = if i % 6 < 3 { 1e-8 } else { 1e-11 };
        assert!(
            (y0[i] - y_eq[i]).abs() <= tol,
            "{i}: {} vs {}",
            y0[i],
            y_eq[i]
        );
    }
    let m = &eq.chain.masses;
    let mt: f64 = m.iter().sum();
    let cm = |y: &[f64], off: usize| -> [f64; 3] {
        let mut c = [0.0; 3];
        for k in 0..n {
            for (j, cj) in c.iter_mut().enumerate() {
                *cj += m[k] * y[6 * k + off + j] / mt;
            }
        }
        c
    };
    let lengths = |y: &[f64]| -> Vec<f64> {
        (0..n - 1)
            .map(|k| {
                (0..3)
                    .map(|j| (y[6 * (k + 1) + j] - y[6 * k + j]).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .collect()
    };
    let phi = -12f64.to_radians();
    let y = eq.librating_state(phi, reference);
    for (a, b) in lengths(&y).iter().zip(lengths(&y_eq)) {
        assert!((a - b).abs() <= 1e-8, "link length {a} vs {b}");
    }
    let (c, c_eq) = (cm(&y, 0), cm(&y_eq, 0));
    let (v, v_eq) = (cm(&y, 3), cm(&y_eq, 3));
    for j in 0..3 {
        assert!((c[j] - c_eq[j]).abs() <= 1e-8);
        assert!((v[j] - v_eq[j]).abs() <= 1e-11);
    }
    // the direction from body 1 to body 2 is the equilibrium's turned by phi about Z
    let dir = |y: &[f64]| (y[6 * (n - 1) + 1] - y[1]).atan2(y[6 * (n - 1)] - y[0]);
    let turned = dir(&y) - dir(&y_eq);
    assert!((turned - phi).abs() <= 1e-12, "{turned} vs {phi}");
    // relative velocities are Omega e_z x relative positions (rigid rotation at Omega)
    for k in 0..n {
        let (dx, dy) = (y[6 * k] - c[0], y[6 * k + 1] - c[1]);
        let (dvx, dvy) = (y[6 * k + 3] - v[0], y[6 * k + 4] - v[1]);
        assert!((dvx + eq.omega * dy).abs() <= 1e-11 && (dvy - eq.omega * dx).abs() <= 1e-11);
    }
}
