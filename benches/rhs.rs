//! One right-hand-side evaluation of the nominal model: the closed form (20)-(22) (the fast path) and the
//! Lagrange equations formed by automatic differentiation (the check).

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tether_deploy::nominal::lagrangian::{accelerations_lagrange, Gravity};
use tether_deploy::nominal::NominalModel;

fn bench_rhs(c: &mut Criterion) {
    let model = NominalModel::paper();
    let y = [1.2e4, 2.1, 0.3, -2e-4, 0.1, 1e-4, 0.0];
    c.bench_function("nominal_rhs_closed_form", |b| {
        let mut dy = [0.0; 7];
        b.iter(|| {
            model.rhs(black_box(&y), black_box(0.05), &mut dy);
            black_box(dy)
        })
    });
    let y6 = [y[0], y[1], y[2], y[3], y[4], y[5]];
    c.bench_function("nominal_accelerations_lagrange_ad", |b| {
        b.iter(|| {
            accelerations_lagrange(
                &model.sys,
                &model.orbit,
                black_box(&y6),
                0.0,
                0.05,
                Gravity::SecondOrder,
            )
        })
    });
}

criterion_group!(benches, bench_rhs);
criterion_main!(benches);
