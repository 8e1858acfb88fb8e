//! One full (a, b) tuning of law (24) for the paper's case (m1 = 20 kg, m2 = 10 kg, rho = 0.2 kg/km,
//! H = 1000 km, L_end = 30 km, V0 = 2.5 m/s, F_min = 0.02 N) at rtol 1e-8, with V_max = 5 m/s (binding),
//! V_min = 0.02 m/s and F_max = 0.6 N: coarse 10 x 10 grid, 6 Nelder-Mead starts and the polish
//! (about 1200 nominal programs; issue target: at most 2 s).

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::time::Duration;
use tether_deploy::design::tuning::{tune, TuningProblem};
use tether_deploy::nominal::NominalModel;

fn bench_tuning(c: &mut Criterion) {
    let mut p = TuningProblem::new(NominalModel::paper(), 30e3, 2.5, 0.02);
    p.rtol = 1e-8;
    p.v_min = Some(0.02);
    p.v_max = Some(5.0);
    p.f_max = Some(0.6);
    let r = tune(&p).unwrap();
    println!(
        "tuned: a = {:.4}, b = {:.4}, deployment time {:.1} s, {} programs",
        r.optimum.a, r.optimum.b, r.optimum.criterion, r.evaluations
    );
    let mut g = c.benchmark_group("tuning");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    g.bench_function("tune_law24_paper_case_vmax5_rtol1e-8", |b| {
        b.iter(|| black_box(tune(black_box(&p)).unwrap().optimum.criterion))
    });
    g.finish();
}

criterion_group!(benches, bench_tuning);
criterion_main!(benches);
