//! The low-orbit environment (`chain::environment`): J2 against the secular rates of the node and the
//! perigee of a single point (closed forms), drag decay of a single body against the averaged decay
//! equation, the energy ledger with J2 and drag (single bodies and a deploying chain), the model's
//! Jacobian with J2 against finite differences, and the off-by-default limit bit for bit.
//! `validation/ENVIRONMENT.md` records the measured numbers.

mod common;

use tether_deploy::chain::environment::{
    pole_in_orbit_frame, Atmosphere, Environment, J2_EARTH, OMEGA_EARTH, R_EQ_EARTH,
};
use tether_deploy::chain::forces::{ChainModel, KeplerOrbit, Mechanism, Reference};
use tether_deploy::chain::{idx_l, tolerances, Chain, ChainParams};
use tether_deploy::params::Earth;
use tether_deploy::solver::{integrate, Control, Events, LinearAlgebra, Settings};

const MU: f64 = Earth::DEFAULT_MU;

/// Where the validation figures go: the directory named by `ENVIRONMENT_FIGURES` (they are drawn for
/// `validation/ENVIRONMENT.md` with `ENVIRONMENT_FIGURES=validation/environment`), none when unset.
fn figure(name: &str, fig: &tether_deploy::app::plot::Figure) {
    if let Ok(dir) = std::env::var("ENVIRONMENT_FIGURES") {
        let path = std::path::Path::new(&dir).join(name);
        tether_deploy::app::plot::render(fig, &path).unwrap();
        eprintln!("figure {}", path.display());
    }
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// Osculating (a, e, i, node, argument of perigee) of (r, v) about the axis `pole`, with the node
/// measured from an arbitrary fixed axis of the equator of `pole` (rates do not depend on it).
fn elements(r: [f64; 3], v: [f64; 3], pole: [f64; 3]) -> (f64, f64, f64, f64, f64) {
    // equatorial basis of the pole
    let x0 = if pole[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let xe = {
        let c = cross(pole, x0);
        let n = norm(c);
        [c[0] / n, c[1] / n, c[2] / n]
    };
    let ye = cross(pole, xe);
    let to = |a: [f64; 3]| [dot(a, xe), dot(a, ye), dot(a, pole)];
    let (r, v) = (to(r), to(v));
    let h = cross(r, v);
    let rn = norm(r);
    let a = 1.0 / (2.0 / rn - dot(v, v) / MU);
    let ev = {
        let vh = cross(v, h);
        [
            vh[0] / MU - r[0] / rn,
            vh[1] / MU - r[1] / rn,
            vh[2] / MU - r[2] / rn,
        ]
    };
    let e = norm(ev);
    let inc = (h[2] / norm(h)).acos();
    let nv = [-h[1], h[0], 0.0];
    let node = nv[1].atan2(nv[0]);
    let nn = norm(nv);
    let cw = dot(nv, ev) / (nn * e);
    let w = if ev[2] >= 0.0 {
        cw.clamp(-1.0, 1.0).acos()
    } else {
        -cw.clamp(-1.0, 1.0).acos()
    };
    (a, e, inc, node, w)
}

/// Two independent points (a slack link that never tightens: its rest length is 1e9 m) with the
/// mechanism locked, in absolute coordinates: two single bodies flown by the chain's right-hand side.
fn two_bodies(
    env: Environment,
    s0: ([f64; 3], [f64; 3]),
    s1: ([f64; 3], [f64; 3]),
) -> (ChainParams, Chain, Vec<f64>) {
    let params = ChainParams::new(MU, 7070.0, 0.0, 0.3)
        .unwrap()
        .with_environment(env);
    let chain = Chain::new(vec![10.0, 10.0], vec![]).unwrap();
    let mut y = vec![0.0; 12 + 4 + usize::from(env.has_drag())];
    y[0..3].copy_from_slice(&s0.0);
    y[3..6].copy_from_slice(&s0.1);
    y[6..9].copy_from_slice(&s1.0);
    y[9..12].copy_from_slice(&s1.1);
    y[idx_l(2)] = 1e9;
    (params, chain, y)
}

/// Integrate the model with Tsit45 to `t_end`, calling `each(t, y)` at every step end.
fn fly(
    model: &ChainModel,
    y0: &[f64],
    t_end: f64,
    rtol: f64,
    mut each: impl FnMut(f64, &[f64]),
) -> Vec<f64> {
    let mut tol = tolerances(rtol, 1e7, 1e4, 2, 1e9);
    tol.atol.resize(y0.len(), rtol * 1e3);
    let settings = Settings {
        tol,
        h0: 1.0,
        max_steps: 10_000_000,
        linear: LinearAlgebra::Dense,
    };
    let out = integrate(
        |t, y, dy| model.rhs(t, y, dy),
        Events::none(),
        y0,
        (0.0, t_end),
        &settings,
        |v| {
            each(v.t, v.y);
            Control::Continue
        },
    )
    .unwrap();
    out.y
}

/// Least-squares slope of (t, x).
fn slope(ts: &[f64], xs: &[f64]) -> f64 {
    let n = ts.len() as f64;
    let (mt, mx) = (ts.iter().sum::<f64>() / n, xs.iter().sum::<f64>() / n);
    let num: f64 = ts.iter().zip(xs).map(|(t, x)| (t - mt) * (x - mx)).sum();
    let den: f64 = ts.iter().map(|t| (t - mt).powi(2)).sum();
    num / den
}

fn unwrap(xs: &mut [f64]) {
    for k in 1..xs.len() {
        while xs[k] - xs[k - 1] > std::f64::consts::PI {
            xs[k] -= 2.0 * std::f64::consts::PI;
        }
        while xs[k] - xs[k - 1] < -std::f64::consts::PI {
            xs[k] += 2.0 * std::f64::consts::PI;
        }
    }
}

#[test]
fn val_environment_j2_secular_node_and_perigee_rates() {
    // An orbit none of the cases uses: a = 8000 km, e = 0.1, i = 40 deg, argument of perigee 30 deg,
    // true anomaly 10 deg at t = 0, flown in the model's frame (orbit plane = XY) with the Earth's axis
    // given by `pole_in_orbit_frame`, so the test covers that mapping too. Both points fly the same
    // orbit, half a period apart.
    let (a, e, inc, w0, nu0) = (
        8.0e6,
        0.1,
        40f64.to_radians(),
        30f64.to_radians(),
        10f64.to_radians(),
    );
    let pole = pole_in_orbit_frame(inc, w0 + nu0);
    let env = Environment {
        j2: J2_EARTH,
        pole,
        ..Environment::OFF
    };
    let k = KeplerOrbit::new(MU, a, e, nu0);
    let period = 2.0 * std::f64::consts::PI / k.mean_motion;
    let (params, chain, y0) = two_bodies(env, k.at(0.0), k.at(0.5 * period));
    let model = ChainModel {
        params: &params,
        chain: &chain,
        mechanism: Mechanism::Locked,
        reference: Reference::Absolute,
    };
    // the initial elements about the pole are the ones asked for (1e-12 rad: round-off of the rotation)
    let (_, e_0, i_0, _, w_0) = elements(k.at(0.0).0, k.at(0.0).1, pole);
    assert!((i_0 - inc).abs() < 1e-12, "inclination {i_0} vs {inc}");
    assert!((w_0 - w0).abs() < 1e-9, "perigee argument {w_0} vs {w0}");
    assert!((e_0 - e).abs() < 1e-12);
    let e_start = model.energy(0.0, &y0);
    let orbits = 30.0;
    let mut rec = [(vec![], vec![], vec![]), (vec![], vec![], vec![])];
    let y_end = fly(&model, &y0, orbits * period, 1e-11, |t, y| {
        for (p, r) in rec.iter_mut().enumerate() {
            let (_, _, _, node, w) = elements(
                [y[6 * p], y[6 * p + 1], y[6 * p + 2]],
                [y[6 * p + 3], y[6 * p + 4], y[6 * p + 5]],
                pole,
            );
            r.0.push(t);
            r.1.push(node);
            r.2.push(w);
        }
    });
    // closed forms (Vallado, 4th ed., eqs. 9-41 and 9-42), first order in J2, with the initial
    // osculating elements: the neglected terms are of relative order J2 (R/p)^2 = 7.0e-4 here (the
    // mean-minus-osculating elements and the second-order secular terms), with coefficients of a few;
    // 5 J2 (R/p)^2 = 3.5e-3 is the tolerance. The fit over 30 orbits averages the short-period terms
    // (amplitude ~J2 / e in the perigee) to well below it.
    let p = a * (1.0 - e * e);
    let eps = J2_EARTH * (R_EQ_EARTH / p).powi(2);
    let n = k.mean_motion;
    let node_rate = -1.5 * n * eps * inc.cos();
    let perigee_rate = 0.75 * n * eps * (5.0 * inc.cos().powi(2) - 1.0);
    let tol = 5.0 * eps;
    for r in rec.iter_mut() {
        unwrap(&mut r.1);
        unwrap(&mut r.2);
    }
    {
        use tether_deploy::app::plot::{Dash, Figure, Series};
        let r = &rec[0];
        let deg = |x: f64| x.to_degrees();
        let orb = |t: f64| t / period;
        let (n0, w_0) = (r.1[0], r.2[0]);
        let fig = Figure::new(
            "J2: node and perigee of one point (a = 8000 km, e = 0.1, i = 40 deg)",
            "time (orbits)",
            "change since t = 0 (deg)",
        )
        .series(Series::new(
            "node, simulated (osculating)",
            r.0.iter().zip(&r.1).map(|(t, x)| (orb(*t), deg(x - n0))),
        ))
        .series(
            Series::new(
                "node, closed form (secular)",
                [(0.0, 0.0), (orbits, deg(node_rate * orbits * period))],
            )
            .dash(Dash::Dashed),
        )
        .series(Series::new(
            "argument of perigee, simulated (osculating)",
            r.0.iter().zip(&r.2).map(|(t, x)| (orb(*t), deg(x - w_0))),
        ))
        .series(
            Series::new(
                "argument of perigee, closed form (secular)",
                [(0.0, 0.0), (orbits, deg(perigee_rate * orbits * period))],
            )
            .dash(Dash::Dashed),
        )
        .legend(tether_deploy::app::plot::LegendPos::UpperLeft);
        figure("j2_node_perigee.png", &fig);
    }
    for (pt, r) in rec.iter().enumerate() {
        let (sn, sw) = (slope(&r.0, &r.1), slope(&r.0, &r.2));
        eprintln!(
            "point {pt}: node rate {sn:.6e} rad/s (closed form {node_rate:.6e}, rel. diff {:.2e}); \
             perigee rate {sw:.6e} (closed form {perigee_rate:.6e}, rel. diff {:.2e})",
            sn / node_rate - 1.0,
            sw / perigee_rate - 1.0
        );
        assert!(
            (sn / node_rate - 1.0).abs() < tol,
            "node rate {sn:e} vs {node_rate:e}"
        );
        assert!(
            (sw / perigee_rate - 1.0).abs() < tol,
            "perigee rate {sw:e} vs {perigee_rate:e}"
        );
    }
    // J2's potential is booked in the energy: a static field, so the energy is an invariant up to the
    // integration's own drift, measured on the same orbit in the central field (same tolerance, 30
    // orbits). Bound: 1e-8 of the orbital energy, while the energy without the J2 term changes by more
    // than 1e-7 (the control below).
    let e_end = model.energy(orbits * period, &y_end);
    let drift = (e_end - e_start) / e_start;
    let central = {
        let (p0, c0, y0c) = two_bodies(Environment::OFF, k.at(0.0), k.at(0.5 * period));
        let m0 = ChainModel {
            params: &p0,
            chain: &c0,
            ..model
        };
        let yc = fly(&m0, &y0c, orbits * period, 1e-11, |_, _| {});
        (m0.energy(orbits * period, &yc) - m0.energy(0.0, &y0c)) / m0.energy(0.0, &y0c)
    };
    eprintln!("energy drift over 30 orbits: {drift:.3e} relative with J2, {central:.3e} in the central field");
    assert!(drift.abs() < 1e-8);
    // negative control: without the J2 potential the energy would change by much more (its
    // short-period part alone is ~J2 of the energy)
    let no_j2_pot = |y: &[f64]| -> f64 {
        let m = ChainModel {
            params: &ChainParams::new(MU, 7070.0, 0.0, 0.3).unwrap(),
            ..model
        };
        m.energy(0.0, y)
    };
    assert!(((no_j2_pot(&y_end) - no_j2_pot(&y0)) / e_start).abs() > 1e-7);
}

/// The averaged decay of a circular equatorial orbit in a co-rotating exponential atmosphere:
/// da/dt = -rho(a - R_eq) B sqrt(mu a) (1 - omega_E a / v)^2, v = sqrt(mu / a) (the drag power
/// -1/2 rho B |v_rel| v_rel . v with v_rel = (1 - omega_E a / v) v, and da/dt = 2 a^2 / mu dE/dt),
/// integrated by RK4 in 1000 steps.
fn decay_estimate(atm: &Atmosphere, b: f64, a0: f64, t_end: f64) -> f64 {
    let f = |a: f64| {
        let v = (MU / a).sqrt();
        let k = 1.0 - OMEGA_EARTH * a / v;
        -atm.density(a - R_EQ_EARTH) * b * (MU * a).sqrt() * k * k
    };
    let h = t_end / 1000.0;
    let mut a = a0;
    for _ in 0..1000 {
        let k1 = f(a);
        let k2 = f(a + 0.5 * h * k1);
        let k3 = f(a + 0.5 * h * k2);
        let k4 = f(a + h * k3);
        a += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    a
}

#[test]
fn val_environment_drag_decay_of_a_single_body() {
    // Two bodies of 10 kg with C_d A = 0.22 m^2 (B = 0.022 m^2/kg) on a circular equatorial orbit at
    // 320 km above the equator (inside the table's 300-350 km band: one scale height, no band edge),
    // opposite each other, 5 orbits.
    let atm = Atmosphere::Exponential { scale: 1.0 };
    let env = Environment {
        atmosphere: atm,
        body_cda: [0.22, 0.22],
        ..Environment::OFF
    };
    let a0 = R_EQ_EARTH + 320e3;
    let v0 = (MU / a0).sqrt();
    let (params, chain, y0) = two_bodies(
        env,
        ([a0, 0.0, 0.0], [0.0, v0, 0.0]),
        ([-a0, 0.0, 0.0], [0.0, -v0, 0.0]),
    );
    let model = ChainModel {
        params: &params,
        chain: &chain,
        mechanism: Mechanism::Locked,
        reference: Reference::Absolute,
    };
    let period = 2.0 * std::f64::consts::PI * (a0.powi(3) / MU).sqrt();
    let t_end = 5.0 * period;
    let e0 = model.energy_with_work(0.0, &y0);
    let mut hist = vec![];
    let y = fly(&model, &y0, t_end, 1e-11, |t, y| {
        let (a, ..) = elements([y[0], y[1], y[2]], [y[3], y[4], y[5]], [0.0, 0.0, 1.0]);
        hist.push((t / period, a - a0));
    });
    {
        use tether_deploy::app::plot::{Dash, Figure, Series};
        let est: Vec<(f64, f64)> = (0..=50)
            .map(|k| {
                let t = t_end * k as f64 / 50.0;
                (t / period, decay_estimate(&atm, 0.022, a0, t) - a0)
            })
            .collect();
        let fig = Figure::new(
            "Drag decay of one body (320 km, equatorial, B = 0.022 m^2/kg, exponential table)",
            "time (orbits)",
            "semi-major axis change (m)",
        )
        .series(Series::new(
            "simulated (osculating a)",
            hist.iter().copied(),
        ))
        .series(Series::new("averaged estimate (RK4)", est).dash(Dash::Dashed))
        .legend(tether_deploy::app::plot::LegendPos::UpperRight);
        figure("drag_decay.png", &fig);
    }
    let est = decay_estimate(&atm, 0.022, a0, t_end);
    for p in 0..2 {
        let (a, e, ..) = elements(
            [y[6 * p], y[6 * p + 1], y[6 * p + 2]],
            [y[6 * p + 3], y[6 * p + 4], y[6 * p + 5]],
            [0.0, 0.0, 1.0],
        );
        let rel = (a - a0) / (est - a0) - 1.0;
        eprintln!(
            "body {p}: decay {:.3} m in 5 orbits, estimate {:.3} m, rel. diff {rel:.2e}, e {e:.2e}",
            a0 - a,
            a0 - est
        );
        // first-order averaging: the neglected terms are of the order of the decay over the scale
        // height (a few 1e-2 km / 53.6 km ~ 1e-5) and of the eccentricity drag induces (~1e-6); the
        // osculating a at the end differs from the mean by the drag's periodic part (zero on a
        // circle at constant density). 1e-3 of the decay is the tolerance.
        assert!(
            rel.abs() < 1e-3,
            "decay {} vs estimate {}",
            a0 - a,
            a0 - est
        );
    }
    // the energy ledger: E + W_drag is invariant (the drag work is a state integral). The residual is
    // the integration's error of the energy E (-5.9e8 J here; 1e-10 of it is 1.5e-6 of the drag work);
    // the bound is 1e-4 of the drag work, as for the deploying chain below, where omitting W_drag from
    // the ledger would leave a residual of the whole drag work.
    let il = idx_l(2);
    let w = y[il + 4];
    let res = model.energy_with_work(t_end, &y) - e0;
    eprintln!("drag work {w:.6e} J, balance residual {res:.3e} J");
    assert!(w > 0.0);
    assert!(
        res.abs() < 1e-4 * w,
        "residual {res:e} J vs drag work {w:e} J"
    );
}

#[test]
fn val_environment_jvp_with_j2_matches_finite_differences() {
    // The model's Jacobian-vector product with J2 on (relative to a circular reference, a chain of
    // three points with taut links) against central differences of the right-hand side, as
    // `val_chain_jvp_matches_finite_differences` does for the central field (same steps and the same
    // 1e-6 bound with its reasons); J2 changes the gravity gradient by ~1e-3, so a missing J2 term
    // would show at 1e-3 > 1e-6.
    let env = Environment {
        j2: J2_EARTH,
        pole: pole_in_orbit_frame(1.0, 0.3),
        ..Environment::OFF
    };
    let params = ChainParams::new(MU, 7070.0, 0.0, 0.3)
        .unwrap()
        .with_environment(env);
    let chain = Chain::new(vec![20.0, 0.5, 10.0], vec![1000.0]).unwrap();
    let r0: f64 = 6.65e6;
    let om = (MU / r0.powi(3)).sqrt();
    let mut y = vec![0.0; 22];
    let pos = [0.0, -1000.3, -2000.7];
    for k in 0..3 {
        y[6 * k] = pos[k];
        y[6 * k + 1] = 0.01 * pos[k];
        y[6 * k + 2] = -0.02 * pos[k];
        y[6 * k + 4] = om * pos[k];
    }
    y[idx_l(3)] = 2000.0;
    let model = ChainModel {
        params: &params,
        chain: &chain,
        mechanism: Mechanism::Locked,
        reference: Reference::Circular {
            radius: r0,
            omega: om,
        },
    };
    let nn = y.len();
    let t = 123.0;
    for dir in 0..6 {
        let u = common::chain_direction(nn, dir);
        let mut jv = vec![0.0; nn];
        model.jvp(t, &y, &u, &mut jv);
        let h = 1e-2;
        let (mut yp, mut ym) = (y.clone(), y.clone());
        for i in 0..nn {
            yp[i] += h * u[i];
            ym[i] -= h * u[i];
        }
        let (mut fp, mut fm) = (vec![0.0; nn], vec![0.0; nn]);
        model.rhs(t, &yp, &mut fp);
        model.rhs(t, &ym, &mut fm);
        let scale = jv.iter().map(|x| x * x).sum::<f64>().sqrt();
        for i in 0..nn {
            let fd = (fp[i] - fm[i]) / (2.0 * h);
            assert!(
                (fd - jv[i]).abs() < 1e-6 * scale,
                "dir {dir} comp {i}: {fd:e} vs {:e}",
                jv[i]
            );
        }
    }
}

/// The law (24) paper case (Fig. 5a's program, ideal separation) shortened to 6 km in 1 km
/// segments, with extra sections appended to its text.
fn short_case(
    method: &str,
    altitude_km: &str,
    extra: &str,
) -> tether_deploy::scenario::ChainScenario {
    let base = std::fs::read_to_string(common::case_path("chain_law24_fig5a.toml")).unwrap();
    let cut = base.find("[monte_carlo]").unwrap();
    let text = base[..cut]
        .replace("L_end_km = 30.0", "L_end_km = 6.0")
        .replace("segment_km = 3.0", "segment_km = 1.0")
        .replace("d_theta_deg = -20.0", "d_theta_deg = 0.0")
        .replace(
            "altitude_km = 1000.0",
            &format!("altitude_km = {altitude_km}"),
        )
        .replace("method = \"tsit45\"", &format!("method = \"{method}\""))
        + extra;
    tether_deploy::scenario::Scenario::parse("short.toml", &text)
        .unwrap()
        .chain()
        .unwrap()
}

#[test]
fn val_environment_off_is_bit_for_bit() {
    // Sections that switch nothing on (J2 = 0, no atmosphere, a circular initial orbit at the [orbit]
    // altitude, inclined: the axis then only enters J2 and the density) give the same run bit for bit.
    let plain = short_case("tsit45", "1000.0", "");
    let off = short_case(
        "tsit45",
        "1000.0",
        "\n[environment]\nJ2 = 0.0\natmosphere = \"none\"\n\n[initial_orbit]\nperigee_altitude_km = \
         1000.0\napogee_altitude_km = 1000.0\ninclination_deg = 63.0\nnode_deg = 120.0\n",
    );
    let (_, a) = plain.case.run(|_, _| {}).unwrap();
    let (_, b) = off.case.run(|_, _| {}).unwrap();
    assert_eq!(a.samples.len(), b.samples.len());
    assert_eq!(a.steps, b.steps);
    for (x, y) in a.samples.iter().zip(&b.samples) {
        assert_eq!(x, y);
    }
}

#[test]
fn val_environment_energy_balance_of_a_deploying_chain_with_j2_and_drag() {
    // The short case at 280 km on an inclined elliptic orbit (260 x 300 km, 51.6 deg) with J2, the
    // exponential table, a 0.5 mm tether (C_d 2.2) and ballistic bodies: through insertions and
    // mechanism switches, E + W_brake + W_rest + W_drag - W_insert stays at its start. Bound: the work
    // integrals' absolute tolerance is rtol * 1e9 J = 100 J per step in the error norm (simulate.rs), so
    // a residual of a few 1e-6 of the drag work over the run is the integration's error; 1e-4 of the
    // drag work is the bound, while leaving W_drag out of the balance fails it by 1e4 times.
    for method in ["tsit45", "esdirk34"] {
        let sc = short_case(
        method,
        "280.0",
        "\n[environment]\nJ2 = 1.08262668e-3\natmosphere = \"exponential\"\ntether_diameter_mm = \
         0.5\nbody1_CdA_per_m_m2_per_kg = 0.005\nbody2_CdA_per_m_m2_per_kg = 0.01\n\n[initial_orbit]\n\
         perigee_altitude_km = 260.0\napogee_altitude_km = 300.0\ninclination_deg = 51.6\n\
         perigee_argument_deg = 40.0\ntrue_anomaly_deg = 15.0\n",
    );
        let (_, run) = sc.case.run(|_, _| {}).unwrap();
        let first = &run.samples[0];
        let last = run.samples.last().unwrap();
        let e0 = first.energy + first.w_brake + first.w_rest + first.w_drag - first.w_insert;
        let res = last.energy + last.w_brake + last.w_rest + last.w_drag - last.w_insert - e0;
        eprintln!(
        "{method}: {} insertions, {} switches, t = {:.0} s: W_drag {:.6e} J, W_brake {:.6e} J, residual {res:.3e} J",
        run.insertions.len(),
        run.switches.len(),
        last.t,
        last.w_drag,
        last.w_brake
    );
        assert!(last.w_drag > 0.0);
        assert!(
            res.abs() < 1e-4 * last.w_drag,
            "residual {res:e} J vs W_drag {:e} J",
            last.w_drag
        );
        assert!((res - last.w_drag).abs() > 1e-4 * last.w_drag);
    }
}

#[test]
fn val_environment_refusals_name_the_key() {
    // The methods that cannot fly a force refuse it, naming the key; a drag key without an atmosphere
    // and an incomplete orbit are errors too.
    let try_case = |method: &str, extra: &str| -> String {
        let base = std::fs::read_to_string(common::case_path("chain_law24_fig5a.toml")).unwrap();
        let cut = base.find("[monte_carlo]").unwrap();
        let text =
            base[..cut].replace("method = \"tsit45\"", &format!("method = \"{method}\"")) + extra;
        match tether_deploy::scenario::Scenario::parse("x.toml", &text)
            .unwrap()
            .chain()
        {
            Ok(_) => String::new(),
            Err(e) => e.to_string(),
        }
    };
    let j2 = "\n[environment]\nJ2 = 1e-3\n";
    let drag = "\n[environment]\natmosphere = \"exponential\"\ntether_diameter_mm = 0.5\n";
    for (method, extra, key) in [
        ("rodas3", j2, "environment.J2"),
        ("ros34pw2", drag, "environment.atmosphere"),
        ("rodas4", j2, "environment.J2"),
        ("verlet", drag, "environment.atmosphere"),
        (
            "tsit45",
            "\n[environment]\ntether_diameter_mm = 0.5\n",
            "environment.tether_diameter_mm",
        ),
        (
            "tsit45",
            "\n[initial_orbit]\nperigee_altitude_km = 300.0\n",
            "initial_orbit",
        ),
        (
            "tsit45",
            "\n[initial_orbit]\nperigee_altitude_km = 300.0\napogee_altitude_km = 200.0\n",
            "initial_orbit.apogee_altitude_km",
        ),
        ("tsit45", "\n[environment]\nJ2 = 1.0\n", "environment.J2"),
    ] {
        let msg = try_case(method, extra);
        assert!(
            msg.contains(key),
            "{method} with {extra:?}: {msg:?} does not name {key}"
        );
    }
    // J2 with Verlet and both forces with the implicit methods are accepted
    assert_eq!(try_case("verlet", j2), "");
    assert_eq!(try_case("esdirk34", drag), "");
}

/// In a build without the cargo feature `nrlmsise00` (the default), `atmosphere = "nrlmsise00"` with
/// every key it needs is refused naming the key and saying how to get the model, not ignored.
#[cfg(not(feature = "nrlmsise00"))]
#[test]
fn val_environment_nrlmsise00_needs_its_cargo_feature() {
    let base = std::fs::read_to_string(common::case_path("chain_law24_fig5a.toml")).unwrap();
    let cut = base.find("[monte_carlo]").unwrap();
    let text = base[..cut].to_string()
        + "\n[environment]\natmosphere = \"nrlmsise00\"\nf107_sfu = 120.0\nf107a_sfu = 130.0\nap = 8.0\n\
           epoch_utc = \"2030-03-20T12:00:00\"\ntether_diameter_mm = 0.5\n";
    let msg = match tether_deploy::scenario::Scenario::parse("x.toml", &text)
        .unwrap()
        .chain()
    {
        Ok(_) => String::new(),
        Err(e) => e.to_string(),
    };
    assert!(
        msg.contains("environment.atmosphere") && msg.contains("--features nrlmsise00"),
        "{msg:?}"
    );
}

#[test]
fn val_environment_sections_outside_a_chain_scenario_are_errors() {
    // A nominal or ve_curves scenario with [chain], [environment] or [initial_orbit] would ignore the section:
    // loading it is an error that names the section and the kind it applies to. The same sections in
    // the chain case are accepted (the control).
    let sections = [
        ("environment", "\n[environment]\nJ2 = 1.08262668e-3\n"),
        (
            "initial_orbit",
            "\n[initial_orbit]\nperigee_altitude_km = 900.0\napogee_altitude_km = 1100.0\n",
        ),
    ];
    // [chain] too, as the chain case writes it (its whole table, so that only the kind is wrong)
    let chain_case = std::fs::read_to_string(common::case_path("chain_law24_fig5a.toml")).unwrap();
    let start = chain_case
        .find("\n[chain]\n")
        .expect("the chain case has a [chain] table");
    let end = chain_case[start + 1..]
        .find("\n[")
        .map_or(chain_case.len(), |i| start + 1 + i);
    let chain_table = chain_case[start..end].to_string() + "\n";
    let all = [sections[0], sections[1], ("chain", chain_table.as_str())];
    for (file, kind) in [
        ("law24_fig2.toml", "nominal"),
        ("ve_fig3.toml", "ve_curves"),
    ] {
        let base = std::fs::read_to_string(common::case_path(file)).unwrap();
        assert!(base.contains(&format!("kind = \"{kind}\"")), "{file}");
        for (section, extra) in all {
            let text = base.clone() + extra;
            let msg = match tether_deploy::scenario::Scenario::parse(file, &text) {
                Ok(_) => panic!("{file} with [{section}] was accepted"),
                Err(e) => e.to_string(),
            };
            for want in [
                format!("[{section}]"),
                "kind = \"chain\"".to_string(),
                format!("kind = \"{kind}\""),
            ] {
                assert!(msg.contains(&want), "{file}: {msg:?} does not say {want}");
            }
        }
    }
    let base = std::fs::read_to_string(common::case_path("chain_law24_fig5a.toml")).unwrap();
    for (section, extra) in sections {
        assert!(
            tether_deploy::scenario::Scenario::parse("c.toml", &(base.clone() + extra)).is_ok(),
            "the chain case refuses [{section}]"
        );
    }
}

#[test]
fn val_environment_law24_case_at_280_km() {
    // The paper's law (24) case designed and flown at 280 km (validation/environment/, the table in
    // validation/ENVIRONMENT.md): in every environment the feedback still tracks the program's length
    // (to 10 m: the paper's own bar for the ideal separation, Delta L < 10 m) and the ledger closes (to
    // 1e-4 of the drag work, as above; to 1e-3 J without drag, where the residuals of the paper cases
    // are ~1e-5 J); with drag the lower body trails the vertical (a negative in-plane angle).
    use tether_deploy::app::plot::{Dash, Figure, LegendPos, Series};
    use tether_deploy::chain::measures::{end_body_relative, errors};
    let mut angle_fig = Figure::new(
        "Law (24) case at 280 km: tether angle from the local vertical",
        "time (h)",
        "in-plane angle of body 2 from body 1 (deg, negative: trailing)",
    )
    .legend(LegendPos::LowerLeft);
    let mut alt_fig = Figure::new(
        "Law (24) case at 280 km: altitude of the centre of mass",
        "time (h)",
        "|r_cm| - R_c of the design orbit (km)",
    )
    .legend(LegendPos::LowerLeft);
    for (v, dash) in [
        ("central", Dash::Solid),
        ("j2", Dash::Dashed),
        ("j2_drag", Dash::DashDot),
    ] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join(format!("validation/environment/law24_280km_{v}.toml"));
        let sc = tether_deploy::scenario::Scenario::load(&path)
            .unwrap()
            .chain()
            .unwrap();
        let (prog, run) = sc.case.run(|_, _| {}).unwrap();
        let err = errors(&sc.case.spec, &prog, &run);
        let last = run.samples.last().unwrap();
        let a = end_body_relative(last);
        let theta = a[1].atan2(-a[0]).to_degrees();
        eprintln!(
            "{v}: final l - L {:.3} m, max |l - L| {:.3} m, final angle {theta:.2} deg, max cm altitude \
             deviation {:.1} km, W_drag {:.4e} J, residual {:.3e} J",
            err.final_length_error_m,
            err.max_length_error_m,
            err.max_cm_altitude_deviation_m * 1e-3,
            last.w_drag,
            err.energy_balance_residual_j
        );
        assert!(err.max_length_error_m < 10.0);
        let bound = if last.w_drag > 0.0 {
            1e-4 * last.w_drag
        } else {
            1e-3
        };
        assert!(err.energy_balance_residual_j.abs() < bound);
        if v == "j2_drag" {
            assert!(theta < 0.0);
        }
        let rc = sc.case.spec.orbit.radius();
        let label = match v {
            "central" => "central field",
            "j2" => "J2",
            _ => "J2 and drag",
        };
        angle_fig = angle_fig.series(
            Series::new(
                label,
                run.samples.iter().filter(|s| s.l > 100.0).map(|s| {
                    let a = end_body_relative(s);
                    (s.t / 3600.0, a[1].atan2(-a[0]).to_degrees())
                }),
            )
            .dash(dash),
        );
        alt_fig = alt_fig.series(
            Series::new(
                label,
                run.samples.iter().map(|s| {
                    let r = (s.cm[0].powi(2) + s.cm[1].powi(2) + s.cm[2].powi(2)).sqrt();
                    (s.t / 3600.0, (r - rc) * 1e-3)
                }),
            )
            .dash(dash),
        );
    }
    figure("law24_280km_angle.png", &angle_fig);
    figure("law24_280km_altitude.png", &alt_fig);
}
