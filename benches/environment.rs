//! The cost of the low-orbit environment (`chain::environment`) in one right-hand side of the chain:
//! an 11-point chain (a 30 km tether in 3 km segments) hanging below a reference point at 280 km, in the
//! central field, with J2, with J2 and drag on every segment and both bodies, and on an elliptic (Kepler)
//! reference. `validation/ENVIRONMENT.md` quotes the numbers.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tether_deploy::chain::environment::{
    pole_in_orbit_frame, Atmosphere, Environment, TetherDrag, J2_EARTH,
};
use tether_deploy::chain::forces::{ChainModel, KeplerOrbit, Mechanism, Reference};
use tether_deploy::chain::{idx_l, Chain, ChainParams};
use tether_deploy::params::Earth;

fn bench_environment(c: &mut Criterion) {
    let mu = Earth::DEFAULT_MU;
    let n = 11;
    let r0 = Earth::DEFAULT_RADIUS + 280e3;
    let om = (mu / r0.powi(3)).sqrt();
    let masses: Vec<f64> = (0..n)
        .map(|k| {
            if k == 0 {
                20.0
            } else if k == n - 1 {
                10.0
            } else {
                0.6
            }
        })
        .collect();
    let chain = Chain::new(masses, vec![3000.0; n - 2]).unwrap();
    let j2 = Environment {
        j2: J2_EARTH,
        pole: pole_in_orbit_frame(62.9f64.to_radians(), 0.3),
        ..Environment::OFF
    };
    let drag = Environment {
        atmosphere: Atmosphere::Exponential { scale: 1.0 },
        tether: Some(TetherDrag {
            cd: 2.2,
            diameter: 5e-4,
        }),
        body_cda: [0.2, 0.09],
        ..j2
    };
    let circular = Reference::Circular {
        radius: r0,
        omega: om,
    };
    let kepler = Reference::Kepler(KeplerOrbit::new(mu, r0 + 10e3, 0.0015, 0.4));
    for (name, env, reference) in [
        ("chain_rhs_central", Environment::OFF, circular),
        ("chain_rhs_j2", j2, circular),
        ("chain_rhs_j2_drag", drag, circular),
        ("chain_rhs_j2_drag_kepler", drag, kepler),
    ] {
        let params = ChainParams::new(mu, 7070.0, 0.0, 0.3)
            .unwrap()
            .with_environment(env);
        let model = ChainModel {
            params: &params,
            chain: &chain,
            mechanism: Mechanism::Locked,
            reference,
        };
        let mut y = vec![0.0; model.state_len()];
        for k in 0..n {
            let x = -3000.0 * k as f64 * 1.0001;
            y[6 * k] = x;
            y[6 * k + 1] = 0.01 * x;
            y[6 * k + 4] = om * x;
        }
        y[idx_l(n)] = 3000.0 * (n - 1) as f64;
        let mut dy = vec![0.0; y.len()];
        c.bench_function(name, |b| {
            b.iter(|| {
                model.rhs(black_box(100.0), black_box(&y), &mut dy);
                black_box(dy[6])
            })
        });
    }
}

criterion_group!(benches, bench_environment);
criterion_main!(benches);
