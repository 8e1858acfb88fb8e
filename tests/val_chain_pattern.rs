//! The chain's known Jacobian pattern (`ChainModel::jacobian_pattern`) and the solver path that uses it
//! (`solver::integrate_implicit_with_pattern`): the pattern holds every entry that probing finds (NaN
//! through the analytic product, unit columns of the product, finite differences of the right-hand side)
//! at random 3-D states, taut and slack, locked and releasing, with and without damping, and is no larger
//! than the probe; an integration with it is bitwise the one with diffsol's probed pattern; a pattern
//! with an index out of range is an error naming `pattern`, not a panic.

use rand::{Rng, SeedableRng};
use std::collections::BTreeSet;
use tether_deploy::chain::forces::{Brake, ChainModel, Mechanism, Reference};
use tether_deploy::chain::{idx_l, tolerances, Chain, ChainParams};
use tether_deploy::params::Earth;
use tether_deploy::solver::{
    integrate_implicit, integrate_implicit_with_pattern, Control, Events, ImplicitMethod,
    LinearAlgebra, Settings, SolverError, StopReason,
};

const MU: f64 = Earth::DEFAULT_MU;
/// Radius of the reference circular orbit (1000 km altitude), m.
const R_C: f64 = Earth::DEFAULT_RADIUS + 1000e3;

/// A brake with both partial derivatives non-zero: F = f0 + a (l - l0) + b V_l (N), so that the
/// mechanism's rows depend on l and V_l through the brake as well as through the first link.
struct LinearBrake {
    f0: f64,
    a: f64,
    b: f64,
    l0: f64,
}

impl Brake for LinearBrake {
    fn force(&self, _t: f64, l: f64, v: f64) -> f64 {
        self.f0 + self.a * (l - self.l0) + self.b * v
    }
    fn gradient(&self, _t: f64, _l: f64, _v: f64) -> (f64, f64) {
        (self.a, self.b)
    }
}

/// A 3-D chain of `n` points relative to the reference circle (positions in km, velocities in m/s):
/// point 0 at the reference point, the others along a direction tilted `tilt_in` (rad) in the orbit
/// plane and `tilt_out` out of it from the local vertical, downwards, spacing `seg` (m), each point
/// displaced by `jitter(k)` (m, 3-D) from the line; velocities of rigid rotation with the orbit plus
/// `dv(k)` (m/s, 3-D). Link k gets the strain `strain(k)` (negative: slack). Returns (chain, state).
#[allow(clippy::too_many_arguments)]
fn chain_3d(
    masses: &[f64],
    seg: f64,
    tilt_in: f64,
    tilt_out: f64,
    jitter: &dyn Fn(usize) -> [f64; 3],
    dv: &dyn Fn(usize) -> [f64; 3],
    strain: &dyn Fn(usize) -> f64,
    release_rate: f64,
) -> (Chain, Vec<f64>) {
    let n = masses.len();
    let om = (MU / R_C.powi(3)).sqrt();
    // downwards along the tilted vertical (x radial, y along-track, z out of plane at t = 0)
    let dir = [
        -tilt_in.cos() * tilt_out.cos(),
        tilt_in.sin() * tilt_out.cos(),
        tilt_out.sin(),
    ];
    let mut y = vec![0.0; 6 * n + 4];
    for k in 0..n {
        let j = if k == 0 { [0.0; 3] } else { jitter(k) };
        let q = [
            dir[0] * seg * k as f64 + j[0],
            dir[1] * seg * k as f64 + j[1],
            dir[2] * seg * k as f64 + j[2],
        ];
        let w = dv(k);
        y[6 * k..6 * k + 3].copy_from_slice(&q);
        y[6 * k + 3..6 * k + 6].copy_from_slice(&[-om * q[1] + w[0], om * q[0] + w[1], w[2]]);
    }
    let d = |k: usize| {
        let (a, b) = (&y[6 * k..6 * k + 3], &y[6 * (k + 1)..6 * (k + 1) + 3]);
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    let rests: Vec<f64> = (0..n - 1).map(|k| d(k) / (1.0 + strain(k))).collect();
    let chain = Chain::new(masses.to_vec(), rests[1..].to_vec()).unwrap();
    y[idx_l(n)] = rests.iter().sum::<f64>();
    y[idx_l(n) + 1] = release_rate;
    y[idx_l(n) + 2] = 0.0;
    y[idx_l(n) + 3] = 0.0;
    (chain, y)
}

/// The entries diffsol's probe finds: column j by a NaN in u_j, every other u_i zero.
fn nan_probe(model: &ChainModel, t: f64, y: &[f64]) -> BTreeSet<(usize, usize)> {
    let nn = y.len();
    let mut pat = BTreeSet::new();
    for j in 0..nn {
        let mut u = vec![0.0; nn];
        u[j] = f64::NAN;
        let mut jv = vec![0.0; nn];
        model.jvp(t, y, &u, &mut jv);
        pat.extend((0..nn).filter(|&i| jv[i].is_nan()).map(|i| (i, j)));
    }
    pat
}

/// The non-zeros of the analytic Jacobian at this state: J e_j for every unit vector.
fn unit_columns(model: &ChainModel, t: f64, y: &[f64]) -> BTreeSet<(usize, usize)> {
    let nn = y.len();
    let mut pat = BTreeSet::new();
    for j in 0..nn {
        let mut u = vec![0.0; nn];
        u[j] = 1.0;
        let mut jv = vec![0.0; nn];
        model.jvp(t, y, &u, &mut jv);
        pat.extend((0..nn).filter(|&i| jv[i] != 0.0).map(|i| (i, j)));
    }
    pat
}

/// The entries where a one-sided difference of the right-hand side is non-zero: independent of the
/// analytic product. A row that does not depend on y_j is computed from bitwise the same numbers, so
/// its difference is exactly 0; steps 1 cm in position and l, 1e-5 m/s in velocity (relative
/// coordinates of metres to kilometres, so no step is lost to round-off).
fn finite_differences(model: &ChainModel, t: f64, y: &[f64]) -> BTreeSet<(usize, usize)> {
    let nn = y.len();
    let mut f0 = vec![0.0; nn];
    model.rhs(t, y, &mut f0);
    let mut pat = BTreeSet::new();
    for j in 0..nn {
        let mut yj = y.to_vec();
        let h = if j % 6 < 3 || j == idx_l(model.chain.n()) {
            1e-2
        } else {
            1e-5
        };
        yj[j] += h;
        let mut f1 = vec![0.0; nn];
        model.rhs(t, &yj, &mut f1);
        pat.extend((0..nn).filter(|&i| f1[i] != f0[i]).map(|i| (i, j)));
    }
    pat
}

#[test]
fn val_chain_pattern_contains_every_probed_entry() {
    // Random 3-D states (seeded): 2..12 points, masses 0.01..20 kg, spacings 10 m..2 km, tilts up to
    // 60 deg in and out of the orbit plane, lateral jitter up to 5 % of the spacing, random relative
    // velocities up to 0.5 m/s, link strains in [-1e-3, 1e-3] (about half the links slack), release
    // rate up to 3 m/s. Each state with the mechanism locked and releasing, damping 0 and 2.5 N s.
    //
    // Asserted, exactly (patterns are structural: NaN or not, zero or not):
    // - the NaN probe (what diffsol's builder computes) equals the pattern: the pattern contains every
    //   probed entry, and has no more, since the product keeps every structural entry (a slack link's
    //   multiplied by 0, and 0 * NaN is NaN), so the probe finds the whole structure at any state and
    //   the pattern is meant to be exactly that structure;
    // - the non-zeros of J e_j and of finite differences of the right-hand side are inside the pattern
    //   (the pattern holds the true dependence, not just what the product says);
    // - the counts of the documented formula, block tridiagonal.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut slack_seen = 0usize;
    let mut taut_seen = 0usize;
    for case in 0..40 {
        let n = rng.random_range(2..=12);
        let masses: Vec<f64> = (0..n)
            .map(|_| 10f64.powf(rng.random_range(-2.0..1.3)))
            .collect();
        let seg = 10f64.powf(rng.random_range(1.0..3.3));
        let (ti, to) = (rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        let jit: Vec<[f64; 3]> = (0..n)
            .map(|_| [0; 3].map(|_| rng.random_range(-0.05..0.05) * seg))
            .collect();
        let dvs: Vec<[f64; 3]> = (0..n)
            .map(|_| [0; 3].map(|_| rng.random_range(-0.5..0.5)))
            .collect();
        let strains: Vec<f64> = (0..n).map(|_| rng.random_range(-1e-3..1e-3)).collect();
        let vl = rng.random_range(0.0..3.0);
        let (chain, y) = chain_3d(
            &masses,
            seg,
            ti,
            to,
            &|k| jit[k],
            &|k| dvs[k],
            &|k| strains[k],
            vl,
        );
        slack_seen += strains[..n - 1].iter().filter(|s| **s < 0.0).count();
        taut_seen += strains[..n - 1].iter().filter(|s| **s >= 0.0).count();
        let brake = LinearBrake {
            f0: 0.05,
            a: 1e-4,
            b: 0.02,
            l0: y[idx_l(n)],
        };
        let t = rng.random_range(0.0..5000.0);
        for damping in [0.0, 2.5] {
            let params = ChainParams::new(MU, 7070.0, damping, 0.3).unwrap();
            for releasing in [false, true] {
                let model = ChainModel {
                    params: &params,
                    chain: &chain,
                    mechanism: if releasing {
                        Mechanism::Release(&brake)
                    } else {
                        Mechanism::Locked
                    },
                    reference: Reference::Circular {
                        radius: R_C,
                        omega: (MU / R_C.powi(3)).sqrt(),
                    },
                };
                let list = model.jacobian_pattern();
                let pattern: BTreeSet<(usize, usize)> = list.iter().copied().collect();
                let what =
                    format!("case {case}: n = {n}, damping {damping}, releasing {releasing}");
                assert_eq!(pattern.len(), list.len(), "{what}: duplicates");
                let nn = 6 * n + 4;
                assert!(list.iter().all(|&(i, j)| i < nn && j < nn), "{what}");
                let probed = nan_probe(&model, t, &y);
                let missing: Vec<_> = probed.difference(&pattern).collect();
                assert!(
                    missing.is_empty(),
                    "{what}: probe entries missing {missing:?}"
                );
                assert_eq!(pattern, probed, "{what}: the pattern must equal the probe");
                for (name, found) in [
                    ("J e_j", unit_columns(&model, t, &y)),
                    ("finite differences", finite_differences(&model, t, &y)),
                ] {
                    let missing: Vec<_> = found.difference(&pattern).collect();
                    assert!(
                        missing.is_empty(),
                        "{what}: {name} entries missing {missing:?}"
                    );
                }
                let expected = match (damping > 0.0, releasing) {
                    (false, false) => 30 * n - 12,
                    (true, false) => 57 * n - 30,
                    (false, true) => 30 * n + 7,
                    (true, true) => 57 * n + 1,
                };
                assert_eq!(list.len(), expected, "{what}: documented count");
                // block tridiagonal in the points
                for &(i, j) in &list {
                    if i < 6 * n && j < 6 * n {
                        assert!((i / 6).abs_diff(j / 6) <= 1, "{what}: ({i}, {j})");
                    }
                }
                // row-major as documented
                assert!(list.windows(2).all(|w| w[0] < w[1]), "{what}: order");
            }
        }
    }
    assert!(
        slack_seen > 20 && taut_seen > 20,
        "both kinds of link: {slack_seen} slack, {taut_seen} taut"
    );
}

/// Every accepted step (t, y) of an implicit integration of the 3-D test chain, its outcome (final t
/// and y, stop reason, steps) and how many times a link went slack or taut between steps.
type Trace = (
    Vec<(f64, Vec<f64>)>,
    f64,
    Vec<f64>,
    StopReason,
    usize,
    usize,
);

/// Up to 300 s of a 7-point, 3-D chain (2.4 km, tilted 25 deg in and 15 deg out of the orbit plane,
/// lateral jitter, relative velocities of cm/s, links alternately slack and taut) with damping and the
/// mechanism releasing under a brake; root: V_l falling through 0.1 m/s (at about 18 s, after some 2000
/// to 4000 steps). With `pattern` the chain's known pattern (`shuffle`: reversed with every entry twice,
/// to show that order and duplicates do not matter).
fn run(method: ImplicitMethod, linear: LinearAlgebra, pattern: bool, shuffle: bool) -> Trace {
    let masses = [14.0, 0.08, 0.08, 0.08, 0.08, 0.08, 10.0];
    let n = masses.len();
    let (chain, y0) = chain_3d(
        &masses,
        400.0,
        0.44,
        0.26,
        &|k| {
            let s = k as f64;
            [3.0 * (1.3 * s).sin(), 4.0 * (0.7 * s).cos(), -2.0 * s.sin()]
        },
        &|k| {
            let s = k as f64;
            [0.02 * s.cos(), -0.03 * (2.0 * s).sin(), 0.01 * s]
        },
        &|k| if k % 2 == 0 { 3e-4 } else { -2e-4 },
        1.5,
    );
    let brake = LinearBrake {
        f0: 0.02,
        a: 1e-5,
        b: 0.05,
        l0: y0[idx_l(n)],
    };
    let params = ChainParams::new(MU, 7070.0, 2.0, 0.3).unwrap();
    let model = ChainModel {
        params: &params,
        chain: &chain,
        mechanism: Mechanism::Release(&brake),
        reference: Reference::Circular {
            radius: R_C,
            omega: (MU / R_C.powi(3)).sqrt(),
        },
    };
    let il = idx_l(n);
    let settings = Settings {
        tol: tolerances(1e-7, 1e3, 1.0, n, 1e3),
        h0: 1e-3,
        max_steps: 1_000_000,
        linear,
    };
    let roots = |_t: f64, y: &[f64], g: &mut [f64]| g[0] = y[il + 1] - 0.1;
    let mut trace = Vec::new();
    let slack = |y: &[f64]| -> Vec<bool> {
        (0..n - 1)
            .map(|k| model.elastic_tension(y, k) == 0.0)
            .collect()
    };
    let mut last = slack(&y0);
    let mut switches = 0usize;
    let observer = |v: &tether_deploy::solver::StepView<'_>| {
        let now = slack(v.y);
        switches += now.iter().zip(&last).filter(|(a, b)| a != b).count();
        last = now;
        trace.push((v.t, v.y.to_vec()));
        Control::Continue
    };
    let mut list = model.jacobian_pattern();
    if shuffle {
        list.reverse();
        list.extend(list.clone());
    }
    let rhs = |t: f64, y: &[f64], dy: &mut [f64]| model.rhs(t, y, dy);
    let jvp = |t: f64, y: &[f64], u: &[f64], jv: &mut [f64]| model.jvp(t, y, u, jv);
    let events = Events { roots, count: 1 };
    let out = if pattern {
        integrate_implicit_with_pattern(
            rhs,
            jvp,
            &list,
            events,
            &y0,
            (0.0, 300.0),
            &settings,
            method,
            observer,
        )
    } else {
        integrate_implicit(
            rhs,
            jvp,
            events,
            &y0,
            (0.0, 300.0),
            &settings,
            method,
            observer,
        )
    }
    .unwrap();
    (trace, out.t, out.y, out.reason, out.steps, switches)
}

#[test]
fn val_chain_pattern_integration_is_bitwise_the_probed_one() {
    // The solver puts the given pattern in the probe's column-major order, so with the pattern equal to
    // the probe (previous test) diffsol gets the same sparsity, the same colouring, bitwise the same
    // Jacobians and factorizations: every accepted step must be bitwise identical (t and every state
    // component), for each method, with the pattern as given or reversed with duplicates. Any
    // difference would mean the known-pattern path is not the probed one (the check is sharp: one extra
    // structural zero in the pattern already changes ESDIRK34's step count). The dense path ignores the
    // pattern: identical too. The run must be non-trivial: links switching between slack and taut
    // (alternate links start slack), many steps.
    for method in [
        ImplicitMethod::Esdirk34,
        ImplicitMethod::TrBdf2,
        ImplicitMethod::Bdf,
    ] {
        let probed = run(method, LinearAlgebra::Sparse, false, false);
        for shuffle in [false, true] {
            let known = run(method, LinearAlgebra::Sparse, true, shuffle);
            assert_eq!(probed.4, known.4, "{method:?}: steps");
            assert_eq!(probed.3, known.3, "{method:?}: stop reason");
            assert_eq!(probed.0.len(), known.0.len(), "{method:?}: steps seen");
            for ((ta, ya), (tb, yb)) in probed.0.iter().zip(&known.0) {
                assert_eq!(ta.to_bits(), tb.to_bits(), "{method:?}: t {ta} vs {tb}");
                assert!(
                    ya.iter().zip(yb).all(|(a, b)| a.to_bits() == b.to_bits()),
                    "{method:?}: state at t = {ta} differs"
                );
            }
            assert_eq!(probed.1.to_bits(), known.1.to_bits());
        }
        eprintln!(
            "{method:?}: {} steps to t = {:.3} s ({:?}), {} slack/taut switches",
            probed.4, probed.1, probed.3, probed.5
        );
        assert!(probed.4 > 20, "{method:?}: too short a run to compare");
        assert!(probed.5 > 2, "{method:?}: the links must switch");
    }
    let dense = run(ImplicitMethod::Esdirk34, LinearAlgebra::Dense, false, false);
    let dense_p = run(ImplicitMethod::Esdirk34, LinearAlgebra::Dense, true, false);
    assert_eq!(dense.4, dense_p.4);
    assert!(dense
        .2
        .iter()
        .zip(&dense_p.2)
        .all(|(a, b)| a.to_bits() == b.to_bits()));
}

#[test]
fn val_input_chain_pattern_out_of_range_is_an_error() {
    // A 2-component ODE with patterns naming component 2 (row or column) or usize::MAX: an error naming
    // `pattern` with the bad index, for sparse and dense linear algebra, never a panic; the valid pattern
    // of the same ODE integrates.
    let rhs = |_t: f64, y: &[f64], dy: &mut [f64]| {
        dy[0] = y[1];
        dy[1] = -y[0];
    };
    let jvp = |_t: f64, _y: &[f64], u: &[f64], jv: &mut [f64]| {
        jv[0] = u[1];
        jv[1] = -u[0];
    };
    let good = [(0, 1), (1, 0)];
    for linear in [LinearAlgebra::Sparse, LinearAlgebra::Dense] {
        let settings = Settings {
            linear,
            ..Settings::new(tether_deploy::solver::Tolerances::new(1e-8, 1e-10))
        };
        for bad in [
            vec![(0, 1), (2, 0)],
            vec![(0, 2)],
            vec![(1, 0), (usize::MAX, 1)],
        ] {
            let res = std::panic::catch_unwind(|| {
                integrate_implicit_with_pattern(
                    rhs,
                    jvp,
                    &bad,
                    Events::none(),
                    &[1.0, 0.0],
                    (0.0, 1.0),
                    &settings,
                    ImplicitMethod::Esdirk34,
                    |_| Control::Continue,
                )
            });
            let res = res.unwrap_or_else(|_| panic!("{linear:?} {bad:?}: panicked"));
            match &res {
                Err(e @ SolverError::Setting { field, value, .. }) => {
                    assert_eq!(*field, "pattern");
                    // the larger index of the first bad entry
                    let (i, j) = *bad.iter().find(|&&(i, j)| i >= 2 || j >= 2).unwrap();
                    assert_eq!(*value, i.max(j) as f64);
                    let msg = e.to_string();
                    assert!(msg.contains("pattern"), "{msg}");
                }
                other => panic!("{linear:?} {bad:?}: expected a setting error, got {other:?}"),
            }
        }
        let out = integrate_implicit_with_pattern(
            rhs,
            jvp,
            &good,
            Events::none(),
            &[1.0, 0.0],
            (0.0, 1.0),
            &settings,
            ImplicitMethod::Esdirk34,
            |_| Control::Continue,
        )
        .unwrap();
        assert!(
            (out.y[0] - 1f64.cos()).abs() < 1e-6,
            "{linear:?}: {:?}",
            out.y
        );
    }
}
