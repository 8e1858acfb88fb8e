//! The relative equilibrium of the chain along the local vertical (`chain::equilibrium`): the model's
//! right-hand side vanishes there, in the frame rotating at Omega, to a derived round-off bound (the bench
//! chains and random chains); a 1000 s integration from it holds every link length and the centre of mass
//! radius (negative controls: the old uniform 1e-5 stretch launches axial waves, and a reference circle
//! that is not a Kepler orbit moves the centre of mass); bad input gives a clear error, never a panic.

use rand::{Rng, SeedableRng};
use tether_deploy::chain::equilibrium::{
    evenly_spaced_radii, radial_equilibrium, Orientation, RadialEquilibrium,
};
use tether_deploy::chain::forces::{ChainModel, Mechanism, Reference};
use tether_deploy::chain::{idx_l, tolerances, Chain, ChainParams};
use tether_deploy::params::{Earth, ParamError};
use tether_deploy::solver::{integrate, Control, Events, LinearAlgebra, Settings};

const MU: f64 = Earth::DEFAULT_MU;
const C: f64 = 7070.0;
const EPS: f64 = f64::EPSILON;
/// Radius of the 1000 km circular orbit, m.
const R_C: f64 = Earth::DEFAULT_RADIUS + 1000e3;

/// The deployed 30 km chain of the benches: body 1 = 20 kg minus the 6 kg of tether, body 2 = 10 kg,
/// n - 2 inner points of rho seg (rho = 0.2 kg/km).
fn masses(n: usize) -> Vec<f64> {
    let seg = 30e3 / (n - 1) as f64;
    let mut m = vec![0.2e-3 * seg; n];
    m[0] = 20.0 - 0.2e-3 * 30e3;
    m[n - 1] = 10.0;
    m
}

/// That chain, evenly spaced over 30 km with its centre of mass on the 1000 km orbit.
fn deployed(n: usize, orientation: Orientation) -> RadialEquilibrium {
    let m = masses(n);
    let radii = evenly_spaced_radii(&m, R_C, 30e3, orientation).unwrap();
    radial_equilibrium(MU, C, &m, &radii).unwrap()
}

fn params(stiffness: f64) -> ChainParams {
    ChainParams::new(MU, stiffness, 0.0, 0.3).unwrap()
}

fn locked<'a>(p: &'a ChainParams, chain: &'a Chain, reference: Reference) -> ChainModel<'a> {
    ChainModel {
        params: p,
        chain,
        mechanism: Mechanism::Locked,
        reference,
    }
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// Check that the model's right-hand side at the equilibrium (mechanism locked, the co-rotating Kepler
/// reference) is the rigid rotation's, to round-off; returns the worst residual / bound.
///
/// The rhs gives the relative acceleration g(r_k) - g(r_ref) + links / m_k, i.e. it takes the reference
/// point to be in free fall, so the inertial acceleration is rhs + g(r_ref); in the frame rotating at
/// Omega, where the points are at rest (zero velocity there: no Coriolis term, checked), the residual is
/// the inertial acceleration plus the centrifugal Omega^2 r_k.
///
/// Round-off bound per point, from the tension errors of the two links that act on it:
/// - links 1..n-2: the rest length d / (1 + T/c) and the model's c (d / l - 1) each round d / l ~ 1 a few
///   times (the division, 1 + T/c, the norm of the link vector; the link vector itself is exact: the radii
///   differences are exact by Sterbenz's lemma), so |dT| <= 4 eps c;
/// - link 0: the model recomputes its rest length as l - sum(fixed), an absolute error of up to
///   2 n eps l on a length l_0, so |dT_0| <= 4 eps c + 2 n eps c l / l_0;
/// - the construction's cumulative sums: each tension carries up to 4 n eps sum_j m_j mu / r_j^2 (the
///   rest lengths then reproduce the rounded tension, which is off the exact balance by that much);
/// - the accelerations themselves: gravity difference, g(r_ref) and Omega^2 r_k, of size mu / r_k^2, a few
///   roundings each: 8 eps mu / r_k^2.
///
/// The link terms are divided by the point's mass; the bound is the sum.
fn check_rhs_residual(eq: &RadialEquilibrium) -> f64 {
    let n = eq.n();
    let reference = eq.reference();
    let p = params(eq.stiffness);
    let model = locked(&p, &eq.chain, reference);
    let y = eq.state(reference);
    let mut dy = vec![0.0; y.len()];
    model.rhs(0.0, &y, &mut dy);
    let r_ref = eq.reference_radius();
    let om2 = eq.omega * eq.omega;
    let c = eq.stiffness;
    let weight: f64 = eq
        .chain
        .masses
        .iter()
        .zip(&eq.radii)
        .map(|(m, r)| m * MU / (r * r))
        .sum();
    let link_err = |j: usize| {
        let own = if j == 0 {
            4.0 * EPS * c + 2.0 * n as f64 * EPS * c * eq.released_length / eq.first_rest
        } else {
            4.0 * EPS * c
        };
        own + 4.0 * n as f64 * EPS * weight
    };
    let mut worst = 0.0f64;
    for k in 0..n {
        let a = &dy[6 * k + 3..6 * k + 6];
        let res = [a[0] - MU / (r_ref * r_ref) + om2 * eq.radii[k], a[1], a[2]];
        // velocity in the rotating frame: w - Omega x q (q along X at t = 0)
        let vrot = [
            y[6 * k + 3],
            y[6 * k + 4] - eq.omega * y[6 * k],
            y[6 * k + 5],
        ];
        assert_eq!(vrot, [0.0; 3], "rotating-frame velocity of point {k}");
        // and the rhs's position rates are those velocities
        assert_eq!(&dy[6 * k..6 * k + 3], &y[6 * k + 3..6 * k + 6]);
        let mut dt = 0.0;
        if k > 0 {
            dt += link_err(k - 1);
        }
        if k < n - 1 {
            dt += link_err(k);
        }
        let tol = dt / eq.chain.masses[k] + 8.0 * EPS * MU / (eq.radii[k] * eq.radii[k]);
        let e = norm(res);
        assert!(
            e <= tol,
            "n = {n}, point {k}: residual {e:e} > {tol:e} m/s^2"
        );
        worst = worst.max(e / tol);
    }
    // the mechanism is locked: its four rates are zero
    assert_eq!(&dy[idx_l(n)..], &[0.0; 4]);
    worst
}

#[test]
fn val_chain_equilibrium_rhs_vanishes_in_rotating_frame() {
    for (n, orientation) in [
        (2, Orientation::Body1Up),
        (11, Orientation::Body1Up),
        (31, Orientation::Body1Down),
        (61, Orientation::Body1Up),
        (121, Orientation::Body1Up),
    ] {
        let eq = deployed(n, orientation);
        let worst = check_rhs_residual(&eq);
        let (t_min, t_max) = eq
            .tensions
            .iter()
            .fold((f64::MAX, 0.0f64), |(a, b), t| (a.min(*t), b.max(*t)));
        eprintln!(
            "n = {n} {orientation:?}: Omega = {:.12e} rad/s (Kepler at r_cm: {:.12e}), \
             r_ref - r_cm = {:.4} m, T in [{t_min:.6}, {t_max:.6}] N, worst residual / bound = {worst:.2e}",
            eq.omega,
            (MU / eq.centre_of_mass_radius().powi(3)).sqrt(),
            eq.reference_radius() - eq.centre_of_mass_radius(),
        );
        // the released length is the sum of the rest lengths the model uses
        assert_eq!(eq.chain.first_rest(eq.released_length), {
            let l = eq.released_length;
            l - eq.chain.fixed_rest.iter().sum::<f64>()
        });
    }
}

#[test]
fn val_chain_equilibrium_random_chains_taut_and_balanced() {
    // Random chains (seeded): 2..40 points, masses 1e-3..1e2 kg (log-uniform), spacings 1 m..3 km, from
    // low orbit to beyond geostationary, either orientation, stiffness 1e2..1e5 N. Every one is taut (the
    // module's argument: a(r) decreasing and sum m a = 0) and balanced to the derived bound.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let mut worst = 0.0f64;
    for _ in 0..300 {
        let n = rng.random_range(2..=40);
        let m: Vec<f64> = (0..n)
            .map(|_| 10f64.powf(rng.random_range(-3.0..2.0)))
            .collect();
        let mut r = rng.random_range(6.6e6..5e7);
        let up = rng.random_bool(0.5);
        let mut radii = vec![r];
        for _ in 1..n {
            let step = rng.random_range(1.0..3e3);
            r += if up { step } else { -step };
            radii.push(r);
        }
        let c = 10f64.powf(rng.random_range(2.0..5.0));
        let eq = radial_equilibrium(MU, c, &m, &radii).unwrap();
        assert!(eq.tensions.iter().all(|t| *t > 0.0));
        worst = worst.max(check_rhs_residual(&eq));
    }
    eprintln!("random chains: worst residual / bound = {worst:.2e}");
}

/// Extremes over a 1000 s integration by the explicit Tsit45 (the mechanism locked).
struct Run {
    steps: usize,
    /// max over steps and links of |d_k(t) - d_k(0)|, m.
    length_dev: f64,
    /// max over steps of | |r_cm(t)| - |r_cm(0)| |, m.
    cm_dev: f64,
    /// max over steps and points of the relative position |q_k|, m.
    q_max: f64,
    /// max over steps and points of the position error against the exact rigid rotation, m.
    state_err: f64,
}

const RTOL: f64 = 1e-10;
/// Position scale of the absolute tolerance (atol = RTOL * POS_SCALE), m.
const POS_SCALE: f64 = 1e3;

fn run(eq: &RadialEquilibrium, chain: &Chain, y0: &[f64], reference: Reference) -> Run {
    let n = chain.n();
    let p = params(eq.stiffness);
    let model = locked(&p, chain, reference);
    let settings = Settings {
        tol: tolerances(RTOL, POS_SCALE, 1.0, n, 1e9),
        h0: 1e-3,
        max_steps: 10_000_000,
        linear: LinearAlgebra::Sparse,
    };
    let link = |y: &[f64], k: usize| {
        norm([
            y[6 * k + 6] - y[6 * k],
            y[6 * k + 7] - y[6 * k + 1],
            y[6 * k + 8] - y[6 * k + 2],
        ])
    };
    let d0: Vec<f64> = (0..n - 1).map(|k| link(y0, k)).collect();
    let mtot: f64 = chain.masses.iter().sum();
    let cm_radius = |t: f64, y: &[f64]| {
        let mut cm = [0.0; 3];
        for k in 0..n {
            let (r, _) = model.absolute(t, y, k);
            for j in 0..3 {
                cm[j] += chain.masses[k] * r[j] / mtot;
            }
        }
        norm(cm)
    };
    let rc0 = cm_radius(0.0, y0);
    let mut r = Run {
        steps: 0,
        length_dev: 0.0,
        cm_dev: 0.0,
        q_max: 0.0,
        state_err: 0.0,
    };
    let out = integrate(
        |t, y, dy| model.rhs(t, y, dy),
        Events::none(),
        y0,
        (0.0, 1000.0),
        &settings,
        |v| {
            let exact = eq.state_at(v.t, reference);
            for k in 0..n {
                if k < n - 1 {
                    r.length_dev = r.length_dev.max((link(v.y, k) - d0[k]).abs());
                }
                let q = [v.y[6 * k], v.y[6 * k + 1], v.y[6 * k + 2]];
                r.q_max = r.q_max.max(norm(q));
                let e = [
                    q[0] - exact[6 * k],
                    q[1] - exact[6 * k + 1],
                    q[2] - exact[6 * k + 2],
                ];
                r.state_err = r.state_err.max(norm(e));
            }
            r.cm_dev = r.cm_dev.max((cm_radius(v.t, v.y) - rc0).abs());
            Control::Continue
        },
    )
    .unwrap();
    r.steps = out.steps;
    r
}

#[test]
fn val_chain_equilibrium_integration_holds_lengths_and_orbit() {
    for n in [11, 31, 61] {
        let eq = deployed(n, Orientation::Body1Up);
        let reference = eq.reference();
        let good = run(&eq, &eq.chain, &eq.state(reference), reference);
        // Tolerances. From an equilibrium the solver has nothing to resolve: the link lengths move only by
        // the local errors it commits, which it keeps at about its per-step target on a position,
        // atol + rtol |q| (the norm is an RMS over the components, and a length is the difference of two
        // positions: a factor 4 on the target). These errors do not accumulate secularly in a length: the
        // axial modes are oscillations, and the rigid-body (phase) errors leave the lengths unchanged.
        // The centre of mass radius: the same bound, plus the round-off of forming |r_ref + q| at 7.4e6 m
        // (8 ulps).
        let target = RTOL * POS_SCALE + RTOL * good.q_max;
        let tol_len = 4.0 * target;
        let tol_cm = 4.0 * target + 8.0 * EPS * eq.centre_of_mass_radius();
        eprintln!(
            "n = {n} equilibrium: {} steps, max |d - d_eq| = {:.3e} m (tol {tol_len:.2e}), \
             max |r_cm - r_cm(0)| = {:.3e} m (tol {tol_cm:.2e}), position error vs rigid rotation {:.3e} m",
            good.steps, good.length_dev, good.cm_dev, good.state_err
        );
        assert!(good.length_dev <= tol_len, "n = {n}: lengths moved");
        assert!(
            good.cm_dev <= tol_cm,
            "n = {n}: centre of mass radius moved"
        );

        // Any Kepler reference is valid: the circle of the centre of mass radius at its own Kepler rate
        // (the relative state then drifts, as the chain turns at Omega, not at that rate).
        let r_cm = eq.centre_of_mass_radius();
        let kepler_cm = Reference::Circular {
            radius: r_cm,
            omega: (MU / r_cm.powi(3)).sqrt(),
        };
        let alt = run(&eq, &eq.chain, &eq.state(kepler_cm), kepler_cm);
        let tol_len_alt = 4.0 * (RTOL * POS_SCALE + RTOL * alt.q_max);
        let tol_cm_alt = tol_len_alt + 8.0 * EPS * r_cm;
        eprintln!(
            "n = {n} Kepler reference at r_cm: {} steps, max |d - d_eq| = {:.3e} m, max |r_cm - r_cm(0)| = \
             {:.3e} m, position error {:.3e} m",
            alt.steps, alt.length_dev, alt.cm_dev, alt.state_err
        );
        assert!(
            alt.length_dev <= tol_len_alt,
            "n = {n}: lengths moved (Kepler reference at r_cm)"
        );
        assert!(
            alt.cm_dev <= tol_cm_alt,
            "n = {n}: r_cm moved (Kepler reference at r_cm)"
        );

        // Negative control 1: the old bench's start, each link stretched uniformly by 1e-5 (same positions
        // and velocities, rest lengths d_k / (1 + 1e-5)): not an equilibrium, axial waves.
        let d = eq.link_lengths();
        let rests: Vec<f64> = d.iter().map(|d| d / (1.0 + 1e-5)).collect();
        let uniform = Chain::new(eq.chain.masses.clone(), rests[1..].to_vec()).unwrap();
        let mut y = eq.state(reference);
        y[idx_l(n)] = rests.iter().sum();
        let bad = run(&eq, &uniform, &y, reference);
        eprintln!(
            "n = {n} uniform 1e-5 stretch: {} steps, max |d - d(0)| = {:.3e} m = {:.0} x tol",
            bad.steps,
            bad.length_dev,
            bad.length_dev / tol_len
        );
        assert!(
            bad.length_dev > 100.0 * tol_len,
            "n = {n}: the negative control sees no waves"
        );

        // Negative control 2: a reference at the centre of mass radius moving at Omega is not a Kepler
        // circle; the model takes it to be in free fall, so it integrates another motion, seen in the
        // centre of mass radius.
        let wrong = Reference::Circular {
            radius: r_cm,
            omega: eq.omega,
        };
        let bad = run(&eq, &eq.chain, &eq.state(wrong), wrong);
        eprintln!(
            "n = {n} reference at r_cm moving at Omega: max |r_cm - r_cm(0)| = {:.3e} m = {:.0} x tol",
            bad.cm_dev,
            bad.cm_dev / tol_cm
        );
        assert!(
            bad.cm_dev > 100.0 * tol_cm,
            "n = {n}: the non-Kepler reference goes unseen"
        );
    }
}

fn assert_field(err: ParamError, field: &str) {
    let msg = err.to_string();
    assert_eq!(err.field, field, "{msg}");
    assert!(msg.contains(field), "message lacks the field: {msg}");
}

#[test]
fn val_input_chain_equilibrium() {
    let r = R_C;
    let m3 = [14.0, 0.1, 10.0];
    let ok = [r + 10e3, r, r - 10e3];
    assert!(radial_equilibrium(MU, C, &m3, &ok).is_ok());
    // not strictly monotonic: a turn, and a repeated radius
    assert_field(
        radial_equilibrium(MU, C, &m3, &[r + 10e3, r, r + 5e3]).unwrap_err(),
        "radii[2]",
    );
    assert_field(
        radial_equilibrium(MU, C, &m3, &[r, r, r - 1e3]).unwrap_err(),
        "radii[1]",
    );
    // fewer than 2 points
    assert_field(
        radial_equilibrium(MU, C, &[10.0], &[r]).unwrap_err(),
        "masses",
    );
    assert_field(radial_equilibrium(MU, C, &[], &[]).unwrap_err(), "masses");
    // one radius per point
    assert_field(
        radial_equilibrium(MU, C, &m3, &[r, r - 1e3]).unwrap_err(),
        "radii",
    );
    // masses not finite and > 0
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert_field(
            radial_equilibrium(MU, C, &[14.0, bad, 10.0], &ok).unwrap_err(),
            "masses[1]",
        );
    }
    // radii not finite and > 0
    assert_field(
        radial_equilibrium(MU, C, &m3, &[r, f64::NAN, r - 1e3]).unwrap_err(),
        "radii[1]",
    );
    assert_field(
        radial_equilibrium(MU, C, &[1.0, 1.0], &[1e3, -1e3]).unwrap_err(),
        "radii[1]",
    );
    // mu and stiffness
    assert_field(radial_equilibrium(0.0, C, &m3, &ok).unwrap_err(), "mu");
    assert_field(
        radial_equilibrium(MU, -1.0, &m3, &ok).unwrap_err(),
        "stiffness",
    );
    // A compressed chain: with the rate from the balance the tensions are positive in exact arithmetic
    // for every monotonic chain (module documentation), so compression can only come from round-off, when
    // the tidal tension (here ~3 Omega^2 d m1 m2 / M ~ 5e-14 N for d = 2 eps r = 3.3e-9 m) is below the
    // round-off of the gravity terms (~4 n eps sum m mu/r^2 ~ 3e-13 N). That must be an error naming the
    // link, not a chain that may be slack or compressed.
    let ulp = r * EPS;
    let err = radial_equilibrium(MU, C, &[14.0, 10.0], &[r + 2.0 * ulp, r]).unwrap_err();
    assert_field(err.clone(), "tension of link 0");
    assert!(err.to_string().contains("taut"), "{err}");
    // the same two bodies 1 m apart are resolved (tension ~7e-6 N)
    assert!(radial_equilibrium(MU, C, &[14.0, 10.0], &[r + 1.0, r]).is_ok());
    // evenly_spaced_radii: a chain through the Earth's centre, bad length or radius
    assert_field(
        evenly_spaced_radii(&m3, 10e3, 30e3, Orientation::Body1Up).unwrap_err(),
        "length",
    );
    assert_field(
        evenly_spaced_radii(&m3, R_C, 0.0, Orientation::Body1Up).unwrap_err(),
        "length",
    );
    assert_field(
        evenly_spaced_radii(&m3, -1.0, 30e3, Orientation::Body1Up).unwrap_err(),
        "cm_radius",
    );
    assert_field(
        evenly_spaced_radii(&[1.0], R_C, 30e3, Orientation::Body1Up).unwrap_err(),
        "masses",
    );
}
