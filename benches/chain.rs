//! The distributed model (issue 5 targets): the law (24) paper case with 1 km segments (31 points, about
//! four orbits, default method) and the cost per simulated second of a deployed chain, started from its
//! exact relative equilibrium, against the number of points (n = 11 to 121), with the explicit default and
//! with ESDIRK34, BDF and TR-BDF2 (sparse Jacobian, its pattern probed by diffsol), and ESDIRK34 and
//! TR-BDF2 with the chain's known pattern (`ChainModel::jacobian_pattern`, no probing).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::hint::black_box;
use std::path::Path;
use tether_deploy::chain::equilibrium::{evenly_spaced_radii, radial_equilibrium, Orientation};
use tether_deploy::chain::forces::{ChainModel, Mechanism, Reference};
use tether_deploy::chain::{tolerances, Chain, ChainParams};
use tether_deploy::scenario::Scenario;
use tether_deploy::solver::{
    integrate, integrate_implicit, integrate_implicit_with_pattern, Control, Events,
    ImplicitMethod, LinearAlgebra, Settings,
};
use tether_deploy::studies::{run_case, Variant};

fn bench_paper_case(c: &mut Criterion) {
    let mut cs = Scenario::load(Path::new("paper-cases/chain_law24_fig5a.toml"))
        .unwrap()
        .chain()
        .unwrap();
    cs.separation.d_theta = cs.nominal.initial.theta;
    let mut g = c.benchmark_group("chain_paper_case");
    g.sample_size(10);
    g.bench_function("law24_ideal_1km_segments_31_points", |b| {
        b.iter(|| {
            black_box(
                run_case(&cs, &Variant::Segment(1000.0), false)
                    .unwrap()
                    .steps,
            )
        })
    });
    let mut verlet = cs;
    verlet.spec.method = tether_deploy::chain::simulate::ChainMethod::Verlet { fraction: 0.25 };
    g.bench_function("law24_ideal_1km_segments_31_points_verlet_0.25", |b| {
        b.iter(|| {
            black_box(
                run_case(&verlet, &Variant::Segment(1000.0), false)
                    .unwrap()
                    .steps,
            )
        })
    });
    g.finish();
}

/// A fully deployed chain of n points (30 km, evenly spaced) in its exact relative equilibrium along the
/// local vertical (`chain::equilibrium`), body 1 on top (the larger radius; the model has no preferred
/// orientation, and the other one is an equilibrium too), the centre of mass on the 1000 km orbit; masses:
/// body 1 = 20 kg minus the 6 kg of tether, body 2 = 10 kg, n - 2 inner points of rho seg
/// (rho = 0.2 kg/km); mechanism locked. Relative to the Kepler circle that turns with the chain (the
/// model's reference must be in free fall), so no axial waves are launched and the state only rotates.
/// Returns (chain, state, parameters, reference).
fn deployed(n: usize) -> (Chain, Vec<f64>, ChainParams, Reference) {
    let mu: f64 = 398600.4418e9;
    let c = 7070.0;
    let seg = 30e3 / (n - 1) as f64;
    let rho = 0.2e-3;
    let mut masses = vec![rho * seg; n];
    masses[0] = 20.0 - rho * 30e3;
    masses[n - 1] = 10.0;
    let radii = evenly_spaced_radii(&masses, 6371e3 + 1000e3, 30e3, Orientation::Body1Up).unwrap();
    let eq = radial_equilibrium(mu, c, &masses, &radii).unwrap();
    let reference = eq.reference();
    let y = eq.state(reference);
    (
        eq.chain,
        y,
        ChainParams::new(mu, c, 0.0, 0.3).unwrap(),
        reference,
    )
}

/// Cost of 100 s of the deployed chain from its equilibrium against the number of points, per method:
/// the explicit Tsit45, and ESDIRK34, BDF and TR-BDF2 with the sparse Jacobian (rtol 1e-7), its
/// pattern probed (`*_sparse`) or given (`*_sparse_pattern`, bitwise the same integration).
fn bench_scaling(c: &mut Criterion) {
    let mut g = c.benchmark_group("chain_deployed_100s");
    g.sample_size(10);
    g.warm_up_time(std::time::Duration::from_secs(1));
    g.measurement_time(std::time::Duration::from_secs(3));
    for n in [11, 31, 61, 121] {
        let (chain, y0, params, reference) = deployed(n);
        let model = ChainModel {
            params: &params,
            chain: &chain,
            mechanism: Mechanism::Locked,
            reference,
        };
        let settings = Settings {
            tol: tolerances(1e-7, 1e3, 1.0, n, 1e9),
            h0: 1e-3,
            max_steps: 10_000_000,
            linear: LinearAlgebra::Sparse,
        };
        g.bench_with_input(BenchmarkId::new("tsit45", n), &n, |b, _| {
            b.iter(|| {
                integrate(
                    |t, y, dy| model.rhs(t, y, dy),
                    Events::none(),
                    &y0,
                    (0.0, 100.0),
                    &settings,
                    |_| Control::Continue,
                )
                .unwrap()
                .steps
            })
        });
        for (name, method) in [
            ("esdirk34_sparse", ImplicitMethod::Esdirk34),
            ("bdf_sparse", ImplicitMethod::Bdf),
            ("tr_bdf2_sparse", ImplicitMethod::TrBdf2),
        ] {
            g.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| {
                    integrate_implicit(
                        |t, y, dy| model.rhs(t, y, dy),
                        |t, y, u, jv| model.jvp(t, y, u, jv),
                        Events::none(),
                        &y0,
                        (0.0, 100.0),
                        &settings,
                        method,
                        |_| Control::Continue,
                    )
                    .unwrap()
                    .steps
                })
            });
        }
        let pattern = model.jacobian_pattern();
        for (name, method) in [
            ("esdirk34_sparse_pattern", ImplicitMethod::Esdirk34),
            ("tr_bdf2_sparse_pattern", ImplicitMethod::TrBdf2),
        ] {
            g.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| {
                    integrate_implicit_with_pattern(
                        |t, y, dy| model.rhs(t, y, dy),
                        |t, y, u, jv| model.jvp(t, y, u, jv),
                        &pattern,
                        Events::none(),
                        &y0,
                        (0.0, 100.0),
                        &settings,
                        method,
                        |_| Control::Continue,
                    )
                    .unwrap()
                    .steps
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench_paper_case, bench_scaling);
criterion_main!(benches);
