//! The distributed model's core: the analytic Jacobian-vector product against finite differences, and the
//! invariants with the mechanism locked (energy, angular momentum) and releasing (energy balance with the
//! work of the brake and of the growing first link), each with a negative control.

mod common;

use tether_deploy::chain::forces::{ChainModel, ConstantBrake, Mechanism, Reference};
use tether_deploy::chain::{idx_l, tolerances, Chain, ChainParams};
use tether_deploy::params::Earth;
use tether_deploy::solver::{
    integrate, integrate_implicit, Control, Events, ImplicitMethod, Settings,
};

const MU: f64 = Earth::DEFAULT_MU;

/// A chain hanging along the local vertical of a circular orbit of radius `r0`, rotating rigidly with the
/// orbit, each link stretched by `strain`; points at distances `pos` (m) above r0 along x; a small
/// out-of-plane and along-track offset makes it 3-D. Returns (chain, state).
fn hanging(masses: &[f64], pos: &[f64], strain: f64, r0: f64, l_extra: f64) -> (Chain, Vec<f64>) {
    let n = masses.len();
    let om = (MU / r0.powi(3)).sqrt();
    let mut y = vec![0.0; 6 * n + 4];
    for k in 0..n {
        let x = r0 + pos[k];
        let (yy, z) = (3.0 * pos[k] * 1e-2, -2.0 * pos[k] * 1e-2);
        y[6 * k..6 * k + 3].copy_from_slice(&[x, yy, z]);
        y[6 * k + 3..6 * k + 6].copy_from_slice(&[-om * yy, om * x, 0.0]);
    }
    let d = |k: usize| {
        let a = &y[6 * k..6 * k + 3];
        let b = &y[6 * (k + 1)..6 * (k + 1) + 3];
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    let rests: Vec<f64> = (0..n - 1).map(|k| d(k) / (1.0 + strain)).collect();
    let chain = Chain::new(masses.to_vec(), rests[1..].to_vec()).unwrap();
    y[idx_l(n)] = rests.iter().sum::<f64>() + l_extra;
    (chain, y)
}

#[test]
fn val_chain_jvp_matches_finite_differences() {
    // Central differences with steps of 1 cm in position (1e-5 m/s in velocity): the link vectors are
    // differences of ~7e6 m coordinates, known to ~1e-9 m, so the round-off is ~1e-7 of the step; the
    // truncation error (third derivatives of gravity and of the links) is smaller still. 1e-6 relative
    // to the product's norm leaves room and catches any missing term (each is >= 1e-4 of the norm
    // somewhere in these states).
    let masses = [20.0, 0.2, 0.3, 10.0];
    let pos = [0.0, -700.0, -1500.0, -2400.0];
    let brake = ConstantBrake(0.05);
    for (damping, strain, release) in [
        (0.0, 1e-4, false),
        (0.0, 1e-4, true),
        (3.0, 2e-4, true),
        (0.0, -1e-4, true),
    ] {
        let params = ChainParams::new(MU, 7070.0, damping, 0.3).unwrap();
        let (chain, mut y) = hanging(&masses, &pos, strain, 7.371e6, 0.0);
        // stretch rates and a release rate, so damping and mechanism terms are active
        y[6 + 3] += 0.01;
        y[18 + 4] -= 0.02;
        y[idx_l(4) + 1] = 1.7;
        let mech = if release {
            Mechanism::Release(&brake)
        } else {
            Mechanism::Locked
        };
        let model = ChainModel {
            params: &params,
            chain: &chain,
            reference: Reference::Absolute,
            mechanism: mech,
        };
        let nn = y.len();
        for dir in 0..6 {
            let u = common::chain_direction(nn, dir);
            let mut jv = vec![0.0; nn];
            model.jvp(0.0, &y, &u, &mut jv);
            let h = 1e-2;
            let (mut yp, mut ym) = (y.clone(), y.clone());
            for i in 0..nn {
                yp[i] += h * u[i];
                ym[i] -= h * u[i];
            }
            let (mut fp, mut fm) = (vec![0.0; nn], vec![0.0; nn]);
            model.rhs(0.0, &yp, &mut fp);
            model.rhs(0.0, &ym, &mut fm);
            let fd: Vec<f64> = (0..nn).map(|i| (fp[i] - fm[i]) / (2.0 * h)).collect();
            let scale = fd.iter().map(|x| x * x).sum::<f64>().sqrt();
            let err = (0..nn).map(|i| (jv[i] - fd[i]).powi(2)).sum::<f64>().sqrt();
            assert!(err <= 1e-6 * scale, "damping {damping} strain {strain} release {release} dir {dir}: {err:e} vs {scale:e}");
        }
    }
}

fn drift(
    model: &ChainModel,
    y0: &[f64],
    t_end: f64,
    rtol: f64,
    implicit: bool,
    energy: &dyn Fn(&[f64]) -> f64,
) -> (f64, f64) {
    let e0 = energy(y0);
    let h0 = model.angular_momentum(0.0, y0);
    let hn = (h0[0].powi(2) + h0[1].powi(2) + h0[2].powi(2)).sqrt();
    let (mut de, mut dh) = (0.0f64, 0.0f64);
    let settings = Settings {
        tol: tolerances(rtol, 7.4e6, 7.5e3, model.chain.n(), e0.abs()),
        h0: 1e-3,
        max_steps: 5_000_000,
        linear: tether_deploy::solver::LinearAlgebra::Sparse,
    };
    let obs = |v: &tether_deploy::solver::StepView<'_>| {
        de = de.max(((energy(v.y) - e0) / e0).abs());
        let h = model.angular_momentum(v.t, v.y);
        dh = dh.max(
            ((h[0] - h0[0]).powi(2) + (h[1] - h0[1]).powi(2) + (h[2] - h0[2]).powi(2)).sqrt() / hn,
        );
        Control::Continue
    };
    if implicit {
        integrate_implicit(
            |t, y, dy| model.rhs(t, y, dy),
            |t, y, u, jv| model.jvp(t, y, u, jv),
            Events::none(),
            y0,
            (0.0, t_end),
            &settings,
            ImplicitMethod::Bdf,
            obs,
        )
        .unwrap();
    } else {
        integrate(
            |t, y, dy| model.rhs(t, y, dy),
            Events::none(),
            y0,
            (0.0, t_end),
            &settings,
            obs,
        )
        .unwrap();
    }
    (de, dh)
}

#[test]
fn val_invariant_chain_locked_energy_and_angular_momentum() {
    let params = ChainParams::new(MU, 7070.0, 0.0, 0.3).unwrap();
    let (chain, y0) = hanging(
        &[20.0, 0.4, 10.0],
        &[0.0, -1000.0, -2000.0],
        1e-5,
        7.371e6,
        0.0,
    );
    let model = ChainModel {
        params: &params,
        chain: &chain,
        reference: Reference::Absolute,
        mechanism: Mechanism::Locked,
    };
    let period = 2.0 * std::f64::consts::PI * (7.371e6f64.powi(3) / MU).sqrt();
    let energy = |y: &[f64]| model.energy(0.0, y);
    let (de, dh) = drift(&model, &y0, period, 1e-12, false, &energy);
    eprintln!("locked, explicit: energy drift {de:e}, angular momentum drift {dh:e}");
    assert!(de <= 1e-8 && dh <= 1e-8);
    // the implicit default method (BDF) keeps both to the same bound at the same tolerance
    let (de_i, dh_i) = drift(&model, &y0, period, 1e-12, true, &energy);
    eprintln!("locked, BDF: energy drift {de_i:e}, angular momentum drift {dh_i:e}");
    assert!(de_i <= 1e-8 && dh_i <= 1e-8);
}

#[test]
fn val_invariant_chain_negative_control() {
    // Break Newton's third law in one place (link 0 pulls body 1 but its reaction on point 1 is dropped):
    // energy and angular momentum then drift by far more than the 1e-8 the test above demands, so that
    // test can fail.
    let params = ChainParams::new(MU, 7070.0, 0.0, 0.3).unwrap();
    let (chain, y0) = hanging(
        &[20.0, 0.4, 10.0],
        &[0.0, -1000.0, -2000.0],
        1e-5,
        7.371e6,
        0.0,
    );
    let model = ChainModel {
        params: &params,
        chain: &chain,
        reference: Reference::Absolute,
        mechanism: Mechanism::Locked,
    };
    let e0 = model.energy(0.0, &y0);
    let h0 = model.angular_momentum(0.0, &y0);
    let settings = Settings {
        tol: tolerances(1e-12, 7.4e6, 7.5e3, 3, e0.abs()),
        h0: 1e-3,
        max_steps: 1_000_000,
        linear: tether_deploy::solver::LinearAlgebra::Sparse,
    };
    let out = integrate(
        |t, y, dy| {
            model.rhs(t, y, dy);
            let t0 = model.tension(y, 0);
            let dr: Vec<f64> = (0..3).map(|j| y[6 + j] - y[j]).collect();
            let d = (dr[0] * dr[0] + dr[1] * dr[1] + dr[2] * dr[2]).sqrt();
            for j in 0..3 {
                dy[9 + j] += t0 * dr[j] / d / chain.masses[1];
            }
        },
        Events::none(),
        &y0,
        (0.0, 600.0),
        &settings,
        |_| Control::Continue,
    )
    .unwrap();
    let de = ((model.energy(0.0, &out.y) - e0) / e0).abs();
    let h = model.angular_momentum(0.0, &out.y);
    let dh = ((h[0] - h0[0]).powi(2) + (h[1] - h0[1]).powi(2) + (h[2] - h0[2]).powi(2)).sqrt()
        / (h0[0].powi(2) + h0[1].powi(2) + h0[2].powi(2)).sqrt();
    eprintln!("negative control: energy drift {de:e}, angular momentum drift {dh:e}");
    assert!(
        de > 1e-6 || dh > 1e-6,
        "negative control too small: {de:e}, {dh:e}"
    );
}

#[test]
fn val_invariant_chain_release_energy_balance() {
    // Releasing under a constant brake with no insertion: E + W_brake + W_rest is constant. E is ~1.6e9 J
    // (orbital), and the integration at rtol 1e-12 leaves an error of that relative size in it, so the
    // residual is bounded by 1e-11 |E|; the work of the brake must stand well above it (>= 1000 times),
    // and leaving it out (negative control) must break the balance by its size.
    let params = ChainParams::new(MU, 7070.0, 0.0, 0.3).unwrap();
    let (chain, mut y0) = hanging(
        &[20.0, 0.4, 10.0],
        &[0.0, -1000.0, -2000.0],
        1e-4,
        7.371e6,
        0.0,
    );
    let n = 3;
    y0[idx_l(n) + 1] = 2.0; // release rate, m/s
    let brake = ConstantBrake(0.01);
    let model = ChainModel {
        params: &params,
        chain: &chain,
        reference: Reference::Absolute,
        mechanism: Mechanism::Release(&brake),
    };
    let e0 = model.energy_with_work(0.0, &y0);
    let settings = Settings {
        tol: tolerances(1e-12, 7.4e6, 7.5e3, n, e0.abs()),
        h0: 1e-3,
        max_steps: 2_000_000,
        linear: tether_deploy::solver::LinearAlgebra::Sparse,
    };
    let out = integrate_implicit(
        |t, y, dy| model.rhs(t, y, dy),
        |t, y, u, jv| model.jvp(t, y, u, jv),
        Events::none(),
        &y0,
        (0.0, 60.0),
        &settings,
        ImplicitMethod::Bdf,
        |_| Control::Continue,
    )
    .unwrap();
    let il = idx_l(n);
    let (w_brake, w_rest) = (out.y[il + 2], out.y[il + 3]);
    let residual = (model.energy_with_work(0.0, &out.y) - e0).abs();
    eprintln!("release: W_brake {w_brake:e} J, W_rest {w_rest:e} J, residual {residual:e} J, released {} m", out.y[il] - y0[il]);
    assert!(
        w_brake > 0.1 && out.y[il] > y0[il] + 10.0 && out.y[il + 1] > 0.0,
        "the mechanism did release"
    );
    assert!(
        residual <= 1e-11 * e0.abs(),
        "residual {residual:e} vs |E| {:e}",
        e0.abs()
    );
    assert!(
        w_brake >= 1000.0 * residual,
        "brake work {w_brake:e} not resolved above the residual {residual:e}"
    );
    let without_brake = (model.energy(0.0, &out.y) + w_rest - model.energy(0.0, &y0)).abs();
    assert!(
        without_brake > 0.5 * w_brake,
        "negative control {without_brake:e}"
    );
}

#[test]
fn val_chain_relative_coordinates_agree_with_absolute() {
    // The Encke-type gravity difference equals g(r) - g(r_ref) computed directly (to the latter's
    // round-off, 1e-16 of g = 7 m/s^2, i.e. ~1e-15 m/s^2, checked at 1e-13), and the locked chain in
    // relative coordinates conserves energy and angular momentum as in absolute ones.
    use tether_deploy::chain::forces::gravity_difference;
    let rr = [7.371e6, 0.0, 0.0];
    for q in [[100.0, -30.0, 5.0], [-2.5e4, 1.3e4, -7e3], [0.01, 0.0, 0.0]] {
        let r = [rr[0] + q[0], rr[1] + q[1], rr[2] + q[2]];
        let g = |p: [f64; 3]| {
            let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            [
                -MU * p[0] / n.powi(3),
                -MU * p[1] / n.powi(3),
                -MU * p[2] / n.powi(3),
            ]
        };
        let (a, b) = (g(r), g(rr));
        let d = gravity_difference(MU, rr, q);
        for j in 0..3 {
            assert!(
                (d[j] - (a[j] - b[j])).abs() < 1e-13,
                "{q:?} {j}: {} vs {}",
                d[j],
                a[j] - b[j]
            );
        }
    }
    let params = ChainParams::new(MU, 7070.0, 0.0, 0.3).unwrap();
    let (chain, y_abs) = hanging(
        &[20.0, 0.4, 10.0],
        &[0.0, -1000.0, -2000.0],
        1e-5,
        7.371e6,
        0.0,
    );
    let om = (MU / 7.371e6f64.powi(3)).sqrt();
    let mut y = y_abs.clone();
    for k in 0..3 {
        y[6 * k] -= 7.371e6;
        y[6 * k + 4] -= om * 7.371e6;
    }
    let model = ChainModel {
        params: &params,
        chain: &chain,
        mechanism: Mechanism::Locked,
        reference: Reference::Circular {
            radius: 7.371e6,
            omega: om,
        },
    };
    let abs_model = ChainModel {
        reference: Reference::Absolute,
        ..model
    };
    assert!((model.energy(0.0, &y) - abs_model.energy(0.0, &y_abs)).abs() < 1e-6);
    let period = 2.0 * std::f64::consts::PI / om;
    let e0 = model.energy(0.0, &y);
    let settings = Settings {
        tol: tolerances(1e-9, 1e3, 1.0, 3, e0.abs()),
        h0: 1e-3,
        max_steps: 5_000_000,
        linear: tether_deploy::solver::LinearAlgebra::Sparse,
    };
    let out = integrate_implicit(
        |t, y, dy| model.rhs(t, y, dy),
        |t, y, u, jv| model.jvp(t, y, u, jv),
        Events::none(),
        &y,
        (0.0, period),
        &settings,
        ImplicitMethod::Bdf,
        |_| Control::Continue,
    )
    .unwrap();
    let de = ((model.energy(period, &out.y) - e0) / e0).abs();
    let (h0, h1) = (
        model.angular_momentum(0.0, &y),
        model.angular_momentum(period, &out.y),
    );
    let dh = ((h1[0] - h0[0]).powi(2) + (h1[1] - h0[1]).powi(2) + (h1[2] - h0[2]).powi(2)).sqrt()
        / (h0[0].powi(2) + h0[1].powi(2) + h0[2].powi(2)).sqrt();
    eprintln!("relative coordinates, BDF rtol 1e-9: energy drift {de:e}, angular momentum drift {dh:e}, steps {}", out.steps);
    assert!(de <= 1e-8 && dh <= 1e-8);
}

/// The entries the NaN probe finds (the sparse Jacobian's pattern, see `solver::LinearAlgebra::Sparse`):
/// column j is probed by a NaN in u_j.
fn nan_pattern(model: &ChainModel, y: &[f64]) -> Vec<(usize, usize)> {
    let nn = y.len();
    let mut pat = Vec::new();
    for j in 0..nn {
        let mut u = vec![0.0; nn];
        u[j] = f64::NAN;
        let mut jv = vec![0.0; nn];
        model.jvp(0.0, y, &u, &mut jv);
        pat.extend((0..nn).filter(|&i| jv[i].is_nan()).map(|i| (i, j)));
    }
    pat
}

#[test]
fn val_chain_sparsity_pattern_keeps_slack_links() {
    // The pattern is found once per integration; a link slack at that instant may be taut later, so
    // its entries must be in the pattern. Exact comparison: the pattern is structural (NaN or not).
    let masses = [20.0, 0.2, 0.3, 10.0];
    let pos = [0.0, -700.0, -1500.0, -2400.0];
    let brake = ConstantBrake(0.05);
    let params = ChainParams::new(MU, 7070.0, 0.0, 0.3).unwrap();
    let pattern = |strain: f64| {
        let (chain, y) = hanging(&masses, &pos, strain, 7.371e6, 0.0);
        let model = ChainModel {
            params: &params,
            chain: &chain,
            reference: Reference::Absolute,
            mechanism: Mechanism::Release(&brake),
        };
        let mut p = nan_pattern(&model, &y);
        p.sort();
        p
    };
    let taut = pattern(1e-4);
    let slack = pattern(-1e-4);
    assert_eq!(
        taut, slack,
        "a slack chain must have the taut chain's pattern"
    );
    // and the pattern is sparse: each point couples to itself and its neighbours only (block
    // tridiagonal, 6 x 6 blocks) plus the 4 mechanism/work components
    let n = masses.len();
    for &(i, j) in &taut {
        if i < 6 * n && j < 6 * n {
            assert!(
                (i / 6).abs_diff(j / 6) <= 1,
                "entry ({i}, {j}) couples non-neighbours"
            );
        }
    }
    assert!(taut.len() < (6 * n + 4) * (6 * n + 4) / 2);
}

#[test]
fn val_analytic_chain_highest_axial_mode() {
    // A deployed chain of 31 points (1 km sections of 0.2 kg, stiffness c / 1000 m) between end bodies of
    // 14 kg and 10 kg, mechanism locked. Its highest mode is the axial mode of the 29 light interior
    // points between nearly fixed ends: omega = 2 sqrt(k / m) sin(N pi / (2 (N + 1))), N = 29. The
    // Jacobian's largest |eigenvalue| (from the analytic Jacobian-vector product) must match it to 1e-3:
    // the ends are not fixed (m / M = 0.02, entering through the mode's small amplitude at the ends,
    // ~ 0.02 sin^2(pi / 30) ~ 2e-4), and the gravity gradient and the geometric stiffness T / l add
    // ~ Omega^2 / omega^2 ~ 1e-8. This is also the mode that bounds the explicit method's step
    // (validation/CHAIN.md).
    let n = 31;
    let seg = 1000.0;
    let mut masses = vec![0.2; n];
    masses[0] = 14.0;
    masses[n - 1] = 10.0;
    let pos: Vec<f64> = (0..n).map(|k| -(k as f64) * seg).collect();
    let (chain, y) = hanging(&masses, &pos, 1e-5, 7.371e6, 0.0);
    let params = ChainParams::new(MU, 7070.0, 0.0, 0.3).unwrap();
    let model = ChainModel {
        params: &params,
        chain: &chain,
        reference: Reference::Absolute,
        mechanism: Mechanism::Locked,
    };
    let nn = y.len();
    let mut j = nalgebra::DMatrix::<f64>::zeros(nn, nn);
    for c in 0..nn {
        let mut u = vec![0.0; nn];
        u[c] = 1.0;
        let mut jv = vec![0.0; nn];
        model.jvp(0.0, &y, &u, &mut jv);
        for r in 0..nn {
            j[(r, c)] = jv[r];
        }
    }
    let top = j
        .complex_eigenvalues()
        .iter()
        .map(|e| e.norm())
        .fold(0.0, f64::max);
    // the rest length is the distance / (1 + strain), so k = c / rest
    let rest = chain.fixed_rest[0];
    let nint = (n - 2) as f64;
    let expected = 2.0
        * (7070.0 / rest / 0.2f64).sqrt()
        * (nint * std::f64::consts::PI / (2.0 * (nint + 1.0))).sin();
    assert!(
        (top - expected).abs() <= 1e-3 * expected,
        "highest mode {top} vs {expected} rad/s"
    );
}

#[test]
fn val_chain_insertion_keeps_mass_momentum_centre_of_mass_and_tensions() {
    // A 3-D, non-paper chain (4 points, unequal masses, 2 % strain) whose first link has just reached
    // segment + first_min: the insertion keeps the total mass, the linear momentum and the centre of mass
    // (the whole chain is translated back after the new point takes its mass from body 1), and both new
    // links carry the tension of the old one. Round-off bounds: 1e-12 relative for sums of O(1-10)
    // numbers, 1e-9 m on positions of O(1e7) m (a few ulps of 7e6 m is 1e-9 m).
    use tether_deploy::chain::insertion::{insert, VelocityRule};
    let (segment, first_min, rho, c) = (800.0, 8.0, 3e-4, 5000.0);
    let pos = [0.0, -(segment + first_min) * 1.02, -1800.0, -2600.0];
    let (chain, mut y) = hanging(&[40.0, 0.24, 0.24, 7.0], &pos, 0.02, 7.0e6, 0.0);
    // the released length gives the first link exactly segment + first_min of rest length
    let l = chain.fixed_rest.iter().sum::<f64>() + segment + first_min;
    y[idx_l(4)] = l;
    let n = chain.n();
    let total = |ch: &Chain| ch.masses.iter().sum::<f64>();
    let sum = |ch: &Chain, y: &[f64], off: usize| -> [f64; 3] {
        let mut s = [0.0; 3];
        for (k, m) in ch.masses.iter().enumerate() {
            for (j, sj) in s.iter_mut().enumerate() {
                *sj += m * y[6 * k + off + j];
            }
        }
        s
    };
    for rule in [VelocityRule::Material, VelocityRule::Interpolated] {
        let (c2, y2, rec) = insert(&chain, &y, 0.0, segment, rho, c, rule);
        assert_eq!(c2.n(), n + 1);
        assert!((total(&c2) - total(&chain)).abs() < 1e-12 * total(&chain));
        let (cm0, cm1) = (sum(&chain, &y, 0), sum(&c2, &y2, 0));
        let (p0, p1) = (sum(&chain, &y, 3), sum(&c2, &y2, 3));
        for j in 0..3 {
            assert!(
                (cm1[j] / total(&c2) - cm0[j] / total(&chain)).abs() < 1e-9,
                "{rule:?}: centre of mass moved by {} m",
                cm1[j] / total(&c2) - cm0[j] / total(&chain)
            );
            assert!((p1[j] - p0[j]).abs() < 1e-12 * p0[j].abs().max(1.0));
        }
        let tol = 1e-9 * rec.tension_before;
        assert!((rec.tension_after.0 - rec.tension_before).abs() < tol);
        assert!((rec.tension_after.1 - rec.tension_before).abs() < tol);
        // the translation is what the moved mass would have shifted the centre of mass by: rho segment
        // times the inner part's length, first_min / (segment + first_min) of the link's distance
        let d = ((y[6] - y[0]).powi(2) + (y[7] - y[1]).powi(2) + (y[8] - y[2]).powi(2)).sqrt();
        let expect = rho * segment * d * first_min / (segment + first_min) / total(&chain);
        assert!(
            (rec.translation - expect).abs() < 1e-6 * expect,
            "{} vs {expect}",
            rec.translation
        );
    }
}
