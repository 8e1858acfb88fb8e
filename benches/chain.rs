//! The distributed model (issue 5 targets): the law (24) paper case with 1 km segments (31 points, about
//! four orbits, the default method and Verlet), and the cost per simulated second of a deployed,
//! librating chain against the number of points (n = 11 to 241) for each method. Issue 14: the paper
//! cases of the peers' table (law 24 with 1 km and 3 km segments, the relay law 27 with 3 km, ideal
//! separation) with the linearly implicit RODAS3 (`chain::rosenbrock`) beside Verlet and Tsit45, and the
//! cost of the deploying law (24) case against the number of points (segments 3 km to 125 m, n = 11 to
//! 241) with RODAS3.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::hint::black_box;
use std::path::Path;
use tether_deploy::app::studies::{run_case, Variant};
use tether_deploy::chain::case::ChainCase;
use tether_deploy::chain::equilibrium::{evenly_spaced_radii, radial_equilibrium, Orientation};
use tether_deploy::chain::forces::{ChainModel, Mechanism, Reference};
use tether_deploy::chain::rosenbrock::RosenbrockMethod;
use tether_deploy::chain::rotating::integrate_implicit_turning;
use tether_deploy::chain::simulate::ChainMethod;
use tether_deploy::chain::simulate::VERLET_H_MAX;
use tether_deploy::chain::verlet::{integrate_verlet, VerletSettings};
use tether_deploy::chain::{tolerances, Chain, ChainParams};
use tether_deploy::scenario::Scenario;
use tether_deploy::solver::{
    integrate, integrate_implicit, integrate_implicit_with_pattern, Control, Events,
    ImplicitMethod, LinearAlgebra, Settings,
};

/// A paper scenario with ideal separation.
fn ideal(file: &str) -> ChainCase {
    let mut cs = Scenario::load(Path::new(file))
        .unwrap()
        .chain()
        .unwrap()
        .case;
    cs.separation = cs.ideal_separation();
    cs
}

/// RODAS3 at its default tolerance, as `method = "rodas3"` of a scenario.
fn rodas3() -> ChainMethod {
    ChainMethod::Rosenbrock {
        method: RosenbrockMethod::Rodas3,
        rtol: Some(ChainMethod::RODAS3_RTOL),
    }
}

/// The peers' table of issue 14: each paper case with RODAS3 at its default tolerance, Verlet at
/// fraction 0.25 and Tsit45 at the scenario's rtol 1e-7 (the relay law and the 3 km law (24) case; the
/// 1 km case's Verlet and Tsit45 are in `chain_paper_case`).
fn bench_issue14_cases(c: &mut Criterion) {
    let mut g = c.benchmark_group("chain_issue14");
    g.sample_size(10);
    let rodas3 = rodas3();
    let verlet = ChainMethod::Verlet { fraction: 0.25 };
    for (name, file, seg, methods) in [
        (
            "law24_ideal_1km",
            "paper-cases/chain_law24_fig5a.toml",
            1000.0,
            vec![("rodas3", rodas3)],
        ),
        (
            "law24_ideal_3km",
            "paper-cases/chain_law24_fig5a.toml",
            3000.0,
            vec![
                ("rodas3", rodas3),
                ("verlet_0.25", verlet),
                ("tsit45", ChainMethod::Explicit),
            ],
        ),
        (
            "relay27_ideal_3km",
            "paper-cases/chain_relay27_fig5b.toml",
            3000.0,
            vec![
                ("rodas3", rodas3),
                ("verlet_0.25", verlet),
                ("tsit45", ChainMethod::Explicit),
            ],
        ),
    ] {
        for (label, method) in methods {
            let mut case = ideal(file);
            case.spec = Variant::Segment(seg).apply(&case).unwrap().0;
            case.spec.method = method;
            g.bench_function(format!("{name}_{label}"), |b| {
                b.iter(|| black_box(run_case(&case, &Variant::Base, false).unwrap().steps))
            });
        }
    }
    g.finish();
}

/// Cost of the deploying law (24) paper case (ideal separation, to the program's end, with its
/// insertions) against the number of points, with RODAS3 at its default tolerance: segments 3 km, 1 km,
/// 500 m, 250 m, 125 m (n = 11, 31, 61, 121, 241).
fn bench_deploying_scaling(c: &mut Criterion) {
    let mut g = c.benchmark_group("chain_deploying_law24_rodas3");
    g.sample_size(10);
    g.warm_up_time(std::time::Duration::from_secs(1));
    let mut cs = ideal("paper-cases/chain_law24_fig5a.toml");
    cs.spec.method = rodas3();
    for seg in [3000.0, 1000.0, 500.0, 250.0, 125.0] {
        let n = (30e3 / seg) as usize + 1;
        g.bench_with_input(BenchmarkId::from_parameter(n), &seg, |b, &seg| {
            b.iter(|| black_box(run_case(&cs, &Variant::Segment(seg), false).unwrap().steps))
        });
    }
    g.finish();
}

fn bench_paper_case(c: &mut Criterion) {
    let mut cs = Scenario::load(Path::new("paper-cases/chain_law24_fig5a.toml"))
        .unwrap()
        .chain()
        .unwrap()
        .case;
    cs.separation = cs.ideal_separation();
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
/// local vertical (`chain::equilibrium`), body 1 on top, the centre of mass on the 1000 km orbit; masses:
/// body 1 = 20 kg minus the 6 kg of tether, body 2 = 10 kg, n - 2 inner points of rho seg
/// (rho = 0.2 kg/km); mechanism locked; started turned by 5 deg from the vertical
/// (`RadialEquilibrium::librating_state`), so that it librates and carries small axial waves: a dynamic
/// case whose slow motion does not depend on n. Relative to the Kepler circle that turns with the chain.
/// Returns (chain, state, parameters, reference).
fn librating(n: usize) -> (Chain, Vec<f64>, ChainParams, Reference) {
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
    let y = eq.librating_state(5f64.to_radians(), reference);
    (
        eq.chain,
        y,
        ChainParams::new(mu, c, 0.0, 0.3).unwrap(),
        reference,
    )
}

/// Cost of 1000 s of the librating chain against the number of points (rtol 1e-7), per method: the
/// explicit Tsit45 and the Verlet method (fraction 0.5), bound by the chain's top frequency (~n); ESDIRK34
/// and TR-BDF2 in axes turning with the orbit (`chain::rotating`, as `simulate` runs them), and ESDIRK34
/// in inertial axes, both with the known Jacobian pattern; ESDIRK34 with diffsol's probed pattern.
fn bench_scaling(c: &mut Criterion) {
    let mut g = c.benchmark_group("chain_librating_1000s");
    g.sample_size(10);
    g.warm_up_time(std::time::Duration::from_secs(1));
    g.measurement_time(std::time::Duration::from_secs(3));
    let span = (0.0, 1000.0);
    for n in [11, 31, 61, 121, 241] {
        let (chain, y0, params, reference) = librating(n);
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
        // the explicit methods cost ~n^2 (their step falls like 1/n): measured up to 121 points
        if n <= 121 {
            g.bench_with_input(BenchmarkId::new("tsit45", n), &n, |b, _| {
                b.iter(|| {
                    integrate(
                        |t, y, dy| model.rhs(t, y, dy),
                        Events::none(),
                        &y0,
                        span,
                        &settings,
                        |_| Control::Continue,
                    )
                    .unwrap()
                    .steps
                })
            });
            let vs = VerletSettings {
                fraction: 0.5,
                h_max: VERLET_H_MAX,
                max_steps: 10_000_000,
                breakpoints: Vec::new(),
            };
            g.bench_with_input(BenchmarkId::new("verlet_0.5", n), &n, |b, _| {
                b.iter(|| {
                    integrate_verlet(&model, Events::none(), &y0, span, &vs, |_| {
                        Control::Continue
                    })
                    .unwrap()
                    .steps
                })
            });
            g.bench_with_input(
                BenchmarkId::new("esdirk34_inertial_probed", n),
                &n,
                |b, _| {
                    b.iter(|| {
                        integrate_implicit(
                            |t, y, dy| model.rhs(t, y, dy),
                            |t, y, u, jv| model.jvp(t, y, u, jv),
                            Events::none(),
                            &y0,
                            span,
                            &settings,
                            ImplicitMethod::Esdirk34,
                            |_| Control::Continue,
                        )
                        .unwrap()
                        .steps
                    })
                },
            );
        }
        let pattern = model.jacobian_pattern();
        g.bench_with_input(BenchmarkId::new("esdirk34_inertial", n), &n, |b, _| {
            b.iter(|| {
                integrate_implicit_with_pattern(
                    |t, y, dy| model.rhs(t, y, dy),
                    |t, y, u, jv| model.jvp(t, y, u, jv),
                    &pattern,
                    Events::none(),
                    &y0,
                    span,
                    &settings,
                    ImplicitMethod::Esdirk34,
                    |_| Control::Continue,
                )
                .unwrap()
                .steps
            })
        });
        for (name, method) in [
            ("esdirk34_turning", ImplicitMethod::Esdirk34),
            ("tr_bdf2_turning", ImplicitMethod::TrBdf2),
        ] {
            g.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| {
                    integrate_implicit_turning(
                        &model,
                        Events::none(),
                        &y0,
                        span,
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

criterion_group!(
    benches,
    bench_paper_case,
    bench_scaling,
    bench_issue14_cases,
    bench_deploying_scaling
);
criterion_main!(benches);
