//! Design tools: a* for one parameter set (target <= 1 ms) and one relay boundary-value solve (target
//! <= 50 ms), on the paper's system.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tether_deploy::design::relay::RelayProblem;
use tether_deploy::design::stability::{a_star, b_star, Equilibrium, VeInLaw};
use tether_deploy::nominal::{NominalModel, NominalState};

fn bench_design(c: &mut Criterion) {
    let m = NominalModel::paper();
    c.bench_function("a_star_paper_system", |b| {
        b.iter(|| {
            a_star(
                black_box(&m),
                30e3,
                VeInLaw::Variable,
                Equilibrium::ThetaZero,
            )
            .unwrap()
        })
    });
    c.bench_function("b_star_paper_system_a4", |b| {
        b.iter(|| {
            b_star(
                black_box(&m),
                4.0,
                30e3,
                VeInLaw::Variable,
                Equilibrium::ThetaZero,
            )
            .unwrap()
        })
    });
    let s0 = NominalState {
        l: 0.01,
        l_dot: 2.5,
        theta: 0.0,
        theta_dot: 0.0,
        beta: 0.0,
        beta_dot: 0.0,
    };
    let p = RelayProblem::new(m, s0, 0.02, 30e3, 20000.0, 1e-8).unwrap();
    c.bench_function("relay_bvp_given_f_max_rtol1e-8", |b| {
        b.iter(|| p.solve_t_n(black_box(0.434)).unwrap())
    });
}

criterion_group!(benches, bench_design);
criterion_main!(benches);
