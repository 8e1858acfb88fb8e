//! The distributed model (issue 5 targets): the law (24) paper case with 1 km segments (31 points, about
//! four orbits, default method) and the cost per simulated second of a deployed chain against the number
//! of points (n = 11 to 121), with the explicit default and with ESDIRK34 (sparse Jacobian).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::hint::black_box;
use std::path::Path;
use tether_deploy::chain::forces::{ChainModel, Mechanism, Reference};
use tether_deploy::chain::{idx_l, tolerances, Chain, ChainParams};
use tether_deploy::scenario::Scenario;
use tether_deploy::solver::{
    integrate, integrate_implicit, Control, Events, ImplicitMethod, LinearAlgebra, Settings,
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
    g.finish();
}

/// A fully deployed chain of n points (30 km) along the local vertical of the 1000 km orbit, rotating
/// with the orbit, each link stretched by 1e-5 (about the tidal tension), mechanism locked; 100 s.
fn deployed(n: usize) -> (Chain, Vec<f64>, ChainParams) {
    let mu: f64 = 398600.4418e9;
    let r0: f64 = 6371e3 + 1000e3;
    let om = (mu / r0.powi(3)).sqrt();
    let seg = 30e3 / (n - 1) as f64;
    let rho = 0.2e-3;
    let mut masses = vec![rho * seg; n];
    masses[0] = 20.0 - rho * 30e3;
    masses[n - 1] = 10.0;
    let mut y = vec![0.0; 6 * n + 4];
    for k in 0..n {
        let x = -(k as f64) * seg; // relative to the reference point, body 1 at the top... hanging down
        y[6 * k] = x;
        y[6 * k + 4] = om * x;
    }
    let rest = seg / (1.0 + 1e-5);
    let chain = Chain::new(masses, vec![rest; n - 2]).unwrap();
    y[idx_l(n)] = rest * (n - 1) as f64;
    (chain, y, ChainParams::new(mu, 7070.0, 0.0, 0.3).unwrap())
}

fn bench_scaling(c: &mut Criterion) {
    let mut g = c.benchmark_group("chain_deployed_100s");
    g.sample_size(10);
    for n in [11, 31, 61, 121] {
        let (chain, y0, params) = deployed(n);
        let r0: f64 = 6371e3 + 1000e3;
        let model = ChainModel {
            params: &params,
            chain: &chain,
            mechanism: Mechanism::Locked,
            reference: Reference::Circular {
                radius: r0,
                omega: (params.mu / r0.powi(3)).sqrt(),
            },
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
        g.bench_with_input(BenchmarkId::new("esdirk34_sparse", n), &n, |b, _| {
            b.iter(|| {
                integrate_implicit(
                    |t, y, dy| model.rhs(t, y, dy),
                    |t, y, u, jv| model.jvp(t, y, u, jv),
                    Events::none(),
                    &y0,
                    (0.0, 100.0),
                    &settings,
                    ImplicitMethod::Esdirk34,
                    |_| Control::Continue,
                )
                .unwrap()
                .steps
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_paper_case, bench_scaling);
criterion_main!(benches);
