//! The cost of the low-orbit environment (`chain::environment`) in one right-hand side of the chain:
//! an 11-point chain (a 30 km tether in 3 km segments) hanging below a reference point at 280 km, in the
//! central field, with J2, with J2 and drag on every segment and both bodies, and on an elliptic (Kepler)
//! reference; and NRLMSISE-00 (`Atmosphere::Nrlmsise00`): one density call, and the right-hand side of
//! the 11-point chain and of a 30-point one (1 km segments) with the table, NRLMSISE-00 per point and
//! NRLMSISE-00's three-node profile. `validation/ENVIRONMENT.md` quotes the numbers.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tether_deploy::chain::environment::{
    pole_in_orbit_frame, Atmosphere, Environment, Msis, MsisEvaluation, SpaceWeather, TetherDrag,
    J2_EARTH,
};
use tether_deploy::chain::forces::{ChainModel, KeplerOrbit, Mechanism, Reference};
use tether_deploy::chain::{idx_l, Chain, ChainParams};
use tether_deploy::params::Earth;

fn bench_environment(c: &mut Criterion) {
    // NRLMSISE-00 only in a build with the cargo feature `nrlmsise00` (Msis::new refuses otherwise)
    let msis = |evaluation| {
        Msis::new(
            SpaceWeather::MODERATE,
            (2025, 3, 1, 10, 0, 0.0),
            62.9f64.to_radians(),
            0.5,
            0.3,
            evaluation,
        )
        .ok()
        .map(Atmosphere::Nrlmsise00)
    };
    let per_point = msis(MsisEvaluation::PerPoint);
    let profile = msis(MsisEvaluation::Profile);
    if let Some(Atmosphere::Nrlmsise00(m)) = per_point {
        let env = Environment {
            atmosphere: Atmosphere::Nrlmsise00(m),
            pole: m.frame.pole(),
            ..Environment::OFF
        };
        let r = [Earth::DEFAULT_RADIUS + 280e3, 1e3, 2e3];
        c.bench_function("msis_density_at_280km", |b| {
            b.iter(|| black_box(env.density_at(black_box(100.0), black_box(r))))
        });
        let table = Environment {
            atmosphere: Atmosphere::Exponential { scale: 1.0 },
            ..env
        };
        c.bench_function("table_density_at_280km", |b| {
            b.iter(|| black_box(table.density_at(black_box(100.0), black_box(r))))
        });
    }
    for (n, seg) in [(11usize, 3000.0), (30, 1000.0)] {
        chains(c, n, seg, per_point, profile);
    }
}

fn chains(
    c: &mut Criterion,
    n: usize,
    seg: f64,
    per_point: Option<Atmosphere>,
    profile: Option<Atmosphere>,
) {
    let mu = Earth::DEFAULT_MU;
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
    let chain = Chain::new(masses, vec![seg; n - 2]).unwrap();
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
    let mut cases = vec![("chain_rhs_j2_drag", drag, circular)];
    for (name, atmosphere) in [
        ("chain_rhs_j2_msis_per_point", per_point),
        ("chain_rhs_j2_msis_profile", profile),
    ] {
        if let Some(atmosphere) = atmosphere {
            cases.push((name, Environment { atmosphere, ..drag }, circular));
        }
    }
    if n == 11 {
        cases.splice(
            0..0,
            [
                ("chain_rhs_central", Environment::OFF, circular),
                ("chain_rhs_j2", j2, circular),
            ],
        );
        cases.push(("chain_rhs_j2_drag_kepler", drag, kepler));
    }
    for (name, env, reference) in cases {
        let name = if n == 11 {
            name.to_string()
        } else {
            format!("{name}_{n}pt")
        };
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
            let x = -seg * k as f64 * 1.0001;
            y[6 * k] = x;
            y[6 * k + 1] = 0.01 * x;
            y[6 * k + 4] = om * x;
        }
        y[idx_l(n)] = seg * (n - 1) as f64;
        let mut dy = vec![0.0; y.len()];
        c.bench_function(&name, |b| {
            b.iter(|| {
                model.rhs(black_box(100.0), black_box(&y), &mut dy);
                black_box(dy[6])
            })
        });
    }
}

criterion_group!(benches, bench_environment);
criterion_main!(benches);
