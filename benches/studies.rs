//! The studies (issue 6 targets): the full convergence study of the law (24) paper case (segments 3, 2,
//! 1, 0.5, 0.25 km, ideal and -20 deg, in parallel on this machine's cores), and Monte Carlo runs with 3 km
//! segments (the target is 1000 runs in 2 minutes; 50 runs are timed here and the cost is linear in the
//! number of runs, each run being independent). Each with the default method (Tsit45), with the Verlet
//! method at fraction 0.25 (`--method verlet --verlet-fraction 0.25` of the commands) and with the
//! linearly implicit RODAS3 (`--method rodas3`; validation/CHAIN.md).

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::Path;
use tether_deploy::app::studies::convergence::convergence;
use tether_deploy::app::studies::monte_carlo::monte_carlo;
use tether_deploy::chain::simulate::ChainMethod;
use tether_deploy::scenario::{ChainScenario, Scenario};

fn law24() -> ChainScenario {
    Scenario::load(Path::new("paper-cases/chain_law24_fig5a.toml"))
        .unwrap()
        .chain()
        .unwrap()
}

fn bench_convergence(c: &mut Criterion) {
    let mut g = c.benchmark_group("studies");
    g.sample_size(10);
    for (label, method) in [
        ("tsit45", None),
        ("verlet_0.25", Some(ChainMethod::Verlet { fraction: 0.25 })),
        (
            "rodas3",
            Some(ChainMethod::Rosenbrock {
                method: tether_deploy::chain::rosenbrock::RosenbrockMethod::Rodas3,
                rtol: Some(ChainMethod::RODAS3_RTOL),
            }),
        ),
    ] {
        let mut base = law24();
        if let Some(m) = method {
            base.case.spec.method = m;
        }
        g.bench_function(
            format!("convergence_law24_minus20deg_5_segment_lengths_{label}"),
            |b| {
                b.iter(|| {
                    black_box(
                        convergence(&base.case, &[3000.0, 2000.0, 1000.0, 500.0, 250.0], &|| {})
                            .unwrap()
                            .fits
                            .len(),
                    )
                })
            },
        );
        let mut mc = base
            .monte_carlo
            .expect("the scenario has a [monte_carlo] section");
        mc.runs = 50;
        g.bench_function(format!("monte_carlo_law24_3km_50_runs_{label}"), |b| {
            b.iter(|| black_box(monte_carlo(&base.case, &mc, &|| {}).unwrap().runs.len()))
        });
    }
    g.finish();
}

criterion_group!(benches, bench_convergence);
criterion_main!(benches);
