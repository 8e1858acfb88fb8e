//! The free flight of the end body with the tether beyond a cut (`chain::tether_flight`, issue 16):
//! the exact relative equilibrium of the discrete chain held for a revolution, the energy ledger with J2,
//! drag and damping, the axial angular momentum without drag, the lone end body against the capsule's
//! flight of `chain::release`, the choice of the cut link, and bad input.
//!
//! None of the orbits or pieces is one of the paper's cases.

use std::f64::consts::TAU;
use tether_deploy::chain::environment::{Atmosphere, Environment, TetherDrag, J2_EARTH};
use tether_deploy::chain::equilibrium::radial_equilibrium;
use tether_deploy::chain::release::{propagate, EarthFrame, EndKind, FreeBody, Stop};
use tether_deploy::chain::tether_flight::{
    cut_piece, link_for_kept_length, propagate_piece, FreePiece,
};
use tether_deploy::chain::Chain;
use tether_deploy::params::Earth;

const MU: f64 = Earth::DEFAULT_MU;

fn frame(inc_deg: f64) -> EarthFrame {
    EarthFrame::new(inc_deg.to_radians(), 0.3, 0.2, 1.1).expect("a valid frame")
}

/// A piece of `n` points: 0.5 kg tether points 1 km apart and a 12 kg end body.
fn piece(n: usize, env: Environment, damping: f64, end_cda: f64) -> FreePiece {
    let mut masses = vec![0.5; n - 1];
    masses.push(12.0);
    FreePiece {
        mu: MU,
        env,
        stiffness: 1.0e4,
        damping,
        masses,
        rest: vec![1000.0; n - 1],
        end_cda,
    }
}

/// The piece on the X axis, the cut end at radius `top` (m) and the points `spacing` (m) apart
/// downward, every point moving at `speed` along Y plus a transverse `kick` (m/s) along Z that
/// alternates in sign from point to point (so the links go slack and taut again).
fn hanging(
    n: usize,
    top: f64,
    spacing: f64,
    speed: f64,
    kick: f64,
) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    (0..n)
        .map(|k| {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            (
                [top - spacing * k as f64, 0.0, 0.0],
                [0.0, speed, sign * kick],
            )
        })
        .unzip()
}

/// The exact relative equilibrium of the discrete chain (`chain::equilibrium`, derived there from
/// eqs. (28), (30)) for the piece's masses along the local vertical, cut end on top: flown freely for
/// one revolution it must stay a rigid rotation at Omega. The end body's position is compared with
/// the exact motion (r_b cos Omega t, r_b sin Omega t, 0) and the largest tension with the largest
/// equilibrium tension.
///
/// Tolerances, at rtol = 1e-10 and 1e-11: the end body's absolute position carries the global error of
/// an error-per-step controller, a few rtol |r| per revolution: 100 rtol r_b (7 cm at 7000 km at
/// 1e-10). The tensions come from relative coordinates kept to rtol of their size, up to the piece's
/// length L (10 km), so a link's stretch delta (7 mm at the largest tension, T / c of 1 km) is known to
/// rtol L: the relative tension error is of order rtol L / delta (1.4e-4 at 1e-10); bound 10 times
/// that.
#[test]
fn equilibrium_piece_stays_in_rigid_rotation() {
    let n = 11;
    let p = piece(n, Environment::OFF, 0.0, 0.0);
    let radii: Vec<f64> = (0..n).map(|k| 7.0e6 - 1.0e3 * k as f64).collect();
    let eq = radial_equilibrium(MU, p.stiffness, &p.masses, &radii).expect("an equilibrium");
    let mut rest = vec![eq.first_rest];
    rest.extend(&eq.chain.fixed_rest);
    let p = FreePiece { rest, ..p };
    let r0: Vec<[f64; 3]> = radii.iter().map(|r| [*r, 0.0, 0.0]).collect();
    let v0: Vec<[f64; 3]> = radii.iter().map(|r| [0.0, eq.omega * r, 0.0]).collect();
    let period = TAU / eq.omega;
    let stop = Stop {
        interface_altitude: 120e3,
        t_max: period,
        at_perigee: false,
    };
    let rb = radii[n - 1];
    let t_eq = eq.tensions.iter().cloned().fold(0.0, f64::max);
    let stretch = t_eq / p.stiffness * 1000.0;
    let length = radii[0] - rb;
    for rtol in [1e-10, 1e-11] {
        let f = propagate_piece(&p, &frame(0.0), 0.0, &r0, &v0, &stop, rtol).expect("the flight");
        assert_eq!(f.end, EndKind::TimeLimit);
        let (s, c) = (eq.omega * f.t_end).sin_cos();
        let exact = [rb * c, rb * s, 0.0];
        let err = (0..3)
            .map(|j| (f.body_end.0[j] - exact[j]).powi(2))
            .sum::<f64>()
            .sqrt();
        let t_err = (f.max_tension - t_eq).abs() / t_eq;
        println!(
            "rtol {rtol:e}: position error {err:.3e} m after {:.0} s, {} steps; max tension {:.6e} N vs {:.6e} N (rel {t_err:.2e}); ledger {:.2e} J",
            f.t_end, f.steps, f.max_tension, t_eq, f.ledger_residual
        );
        assert!(err < 100.0 * rtol * rb, "position error {err} m");
        assert!(
            t_err < 10.0 * rtol * length / stretch,
            "tension relative error {t_err}"
        );
        assert!(
            f.ledger_residual < 1e-6 * f.energy0.abs(),
            "{}",
            f.ledger_residual
        );
    }
}

/// A tumbling, slackening piece of 11 points at 250-260 km under J2, the exponential atmosphere's drag
/// on every link (cross-flow, C_d 2.2, 0.5 mm) and on the end body (C_d A 0.1 m^2) and link damping
/// (20 N s), flown to the interface: E + W_drag + W_damp must stay at E_0.
///
/// Tolerance: the ledger must resolve what it books, 1e-3 of the dissipated work W_drag + W_damp, at
/// rtol = 1e-8 and 1e-10. Measured: 4.4e-5 J at both, which is the round-off of E itself (|E_0| = 4e8 J
/// summed over 11 points: 1e-13 relative), so the bound 1e-11 |E_0| also holds and no convergence can be
/// seen above it.
#[test]
fn ledger_closes_with_j2_drag_and_damping() {
    let n = 11;
    let env = Environment {
        j2: J2_EARTH,
        atmosphere: Atmosphere::Exponential { scale: 1.0 },
        tether: Some(TetherDrag {
            cd: 2.2,
            diameter: 5e-4,
        }),
        ..Environment::OFF
    };
    let p = piece(n, env, 20.0, 0.1);
    // 40 m/s below the circular speed at 262 km: a perigee near 125 km, reached in half a revolution
    let top = 6.378e6 + 262e3;
    let speed = (MU / (top - 5e3)).sqrt() - 40.0;
    let (r0, v0) = hanging(n, top, 999.0, speed, 0.5);
    let stop = Stop {
        interface_altitude: 120e3,
        t_max: 2.0e4,
        at_perigee: false,
    };
    let fr = frame(51.6);
    let mut residuals = Vec::new();
    for rtol in [1e-8, 1e-10] {
        let f = propagate_piece(&p, &fr, 0.0, &r0, &v0, &stop, rtol).expect("the flight");
        println!(
            "rtol {rtol:e}: {:?} after {:.0} s, {} steps, W_drag {:.4e} J, W_damp {:.4e} J, residual {:.3e} J",
            f.end, f.t_end, f.steps, f.w_drag, f.w_damp, f.ledger_residual
        );
        assert_eq!(f.end, EndKind::Interface);
        assert!(f.w_drag > 0.0 && f.w_damp > 0.0);
        residuals.push((f.ledger_residual, f.w_drag + f.w_damp, f.energy0.abs()));
    }
    for (res, work, e0) in residuals {
        assert!(res < 1e-3 * work, "residual {res} J of {work} J dissipated");
        assert!(res < 1e-11 * e0, "residual {res} J against |E_0| {e0} J");
    }
}

/// Without drag the central field and J2 are symmetric about the Earth's axis and the links' forces are
/// central pair forces: the angular momentum along the axis is an invariant. The piece tumbles and its
/// links go slack and taut (kicks of 1 m/s), on an inclined orbit.
///
/// Tolerance: 1e-9 relative at rtol = 1e-11 over 3000 s (the drift of an invariant at a few rtol per
/// thousand steps: h changes through the velocity errors, relative rtol each).
#[test]
fn axial_angular_momentum_is_kept_without_drag() {
    let n = 6;
    let env = Environment {
        j2: J2_EARTH,
        ..Environment::OFF
    };
    let p = piece(n, env, 0.0, 0.0);
    let top = 6.378e6 + 700e3;
    let (r0, v0) = hanging(n, top, 990.0, (MU / top).sqrt(), 1.0);
    let stop = Stop {
        interface_altitude: 120e3,
        t_max: 3000.0,
        at_perigee: false,
    };
    let f = propagate_piece(&p, &frame(63.0), 0.0, &r0, &v0, &stop, 1e-11).expect("the flight");
    println!(
        "axial momentum drift {:.3e}, ledger {:.3e} J of |E| {:.3e} J, {} steps",
        f.axial_momentum_drift,
        f.ledger_residual,
        f.energy0.abs(),
        f.steps
    );
    assert!(f.axial_momentum_drift < 1e-9, "{}", f.axial_momentum_drift);
    assert!(f.max_tension > 0.0);
}

/// A piece of the end body alone (the cut in the last link) flies as the capsule's free body of
/// `chain::release` with the same mass and C_d A: the same equations in other coordinates and another
/// code. The interface time and point must agree.
///
/// Tolerance (rtol = 1e-11 both): the two integrations each carry a global error of a few rtol of the
/// along-track position per revolution; the interface crossing converts a position error dx into a
/// time error dx / (v sin gamma) with a flight-path angle gamma of about 1 deg at the interface: 1e-3 s,
/// and 1e-8 rad in latitude and longitude (6 cm). The drag work is a quadrature over a density whose
/// slope jumps at every band edge of the exponential table, which the steps (of ~30 s) cross inside a
/// step: the two codes converge to it only to about 1e-5 (measured: 2.2e-5 at 1e-11, 1.2e-5 at 1e-12;
/// the sequence is not monotone), so 1e-4 relative.
#[test]
fn lone_end_body_flies_as_the_capsule() {
    let env = Environment {
        j2: J2_EARTH,
        atmosphere: Atmosphere::Exponential { scale: 1.0 },
        ..Environment::OFF
    };
    let p = FreePiece {
        masses: vec![12.0],
        rest: Vec::new(),
        ..piece(2, env, 0.0, 0.08)
    };
    let fr = frame(62.9);
    let r = 6.378e6 + 230e3;
    let r0 = [r, 1.0e3, -2.0e3];
    let v0 = [-20.0, (MU / r).sqrt() - 60.0, 3.0];
    let stop = Stop {
        interface_altitude: 120e3,
        t_max: 1.0e4,
        at_perigee: false,
    };
    let rtol = 1e-11;
    let f = propagate_piece(&p, &fr, 50.0, &[r0], &[v0], &stop, rtol).expect("the piece");
    let body = FreeBody {
        mu: MU,
        env,
        cda: 0.08,
        mass: 12.0,
    };
    let g = propagate(&body, &fr, 50.0, r0, v0, &stop, rtol).expect("the capsule");
    let dt = (f.t_end - g.t_end).abs();
    let dlat = (f.body_geodetic.latitude - g.end_geodetic.latitude).abs();
    let dlon = (f.body_geodetic.longitude - g.end_geodetic.longitude).abs();
    println!(
        "lone body: interface at {:.6} s vs {:.6} s (d {dt:.2e}); dlat {dlat:.2e}, dlon {dlon:.2e} rad; W_drag {:.6e} J vs {:.6e} J",
        f.t_end,
        g.t_end,
        f.w_drag,
        g.w_drag * 12.0
    );
    assert_eq!((f.end, g.end), (EndKind::Interface, EndKind::Interface));
    assert!(dt < 1e-3, "{dt}");
    assert!(dlat < 1e-8 && dlon < 1e-8, "{dlat} {dlon}");
    assert!((f.w_drag - 12.0 * g.w_drag).abs() < 1e-4 * f.w_drag);
}

/// The cut: the freed points' masses and rest lengths are the chain's beyond the cut link, and the kept
/// length nearest to the one asked for is chosen (ties to the longer piece).
#[test]
fn the_cut_takes_the_points_beyond_it() {
    let chain = Chain::new(
        vec![100.0, 1.0, 2.0, 3.0, 14.0],
        vec![900.0, 1000.0, 1100.0],
    )
    .expect("a chain");
    assert_eq!(link_for_kept_length(&chain, 0.0), (4, 0.0));
    assert_eq!(link_for_kept_length(&chain, 1000.0), (3, 1100.0));
    assert_eq!(link_for_kept_length(&chain, 2000.0), (2, 2100.0));
    assert_eq!(link_for_kept_length(&chain, 1e9), (1, 3000.0));
    let cut =
        cut_piece(&chain, 2, |k| ([k as f64, 0.0, 0.0], [0.0, k as f64, 0.0])).expect("a cut");
    assert_eq!(cut.masses, vec![2.0, 3.0, 14.0]);
    assert_eq!(cut.rest, vec![1000.0, 1100.0]);
    assert_eq!(cut.r[0], [2.0, 0.0, 0.0]);
    assert_eq!(cut.v[2], [0.0, 4.0, 0.0]);
    assert!(cut_piece(&chain, 0, |_| ([0.0; 3], [0.0; 3])).is_err());
    assert!(cut_piece(&chain, 5, |_| ([0.0; 3], [0.0; 3])).is_err());
}

/// Bad input is an error naming the quantity, never a panic: a release below the interface, a rest
/// length missing, a mass of zero, a state of the wrong size, rtol out of range.
#[test]
fn bad_input_is_refused() {
    let p = piece(3, Environment::OFF, 0.0, 0.0);
    let top = 6.378e6 + 400e3;
    let (r0, v0) = hanging(3, top, 990.0, (MU / top).sqrt(), 0.0);
    let stop = Stop {
        interface_altitude: 120e3,
        t_max: 100.0,
        at_perigee: false,
    };
    let fr = frame(10.0);
    let msg = |res: Result<_, tether_deploy::chain::release::ReleaseError>| {
        res.map(|_: tether_deploy::chain::tether_flight::PieceFlight| ())
            .expect_err("an error")
            .to_string()
    };
    let low = Stop {
        interface_altitude: 500e3,
        ..stop
    };
    assert!(msg(propagate_piece(&p, &fr, 0.0, &r0, &v0, &low, 1e-9)).contains("release altitude"));
    let short = FreePiece {
        rest: vec![1000.0],
        ..p.clone()
    };
    assert!(msg(propagate_piece(&short, &fr, 0.0, &r0, &v0, &stop, 1e-9)).contains("rest"));
    let massless = FreePiece {
        masses: vec![0.5, 0.0, 12.0],
        ..p.clone()
    };
    assert!(msg(propagate_piece(&massless, &fr, 0.0, &r0, &v0, &stop, 1e-9)).contains("masses[1]"));
    assert!(
        msg(propagate_piece(&p, &fr, 0.0, &r0[..2], &v0, &stop, 1e-9)).contains("release state")
    );
    assert!(msg(propagate_piece(&p, &fr, 0.0, &r0, &v0, &stop, 1e-2)).contains("rtol"));
}
