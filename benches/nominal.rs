//! One nominal deployment: law (24) of the paper's Fig. 2 case over four orbits at rtol 1e-8, with the
//! clamp release located as an event (issue target: at most 2 ms).

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tether_deploy::control::laws::Law24;
use tether_deploy::control::program::{NominalProgram, ProgramSpec, StopCondition};
use tether_deploy::nominal::{NominalModel, NominalState};

fn bench_program(c: &mut Criterion) {
    let m = NominalModel::paper();
    let law = Law24::new(4.0, 4.0, 30e3, m.orbit.omega(), m.sys, Some(0.02), None).unwrap();
    let s0 = NominalState {
        l: 0.01,
        l_dot: 2.5,
        theta: 0.0,
        theta_dot: 0.0,
        beta: 0.0,
        beta_dot: 0.0,
    };
    let spec = ProgramSpec {
        stop: StopCondition::Time,
        t0: 0.004,
        t_max: 4.0 * m.orbit.period(),
        rtol: 1e-8,
    };
    c.bench_function("nominal_program_law24_4_orbits_rtol1e-8", |b| {
        b.iter(|| {
            let p = NominalProgram::build(black_box(&m), &law, &s0, &spec).unwrap();
            black_box(p.last())
        })
    });
}

criterion_group!(benches, bench_program);
criterion_main!(benches);
