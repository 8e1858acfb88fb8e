//! Release of a capsule and its free flight to the re-entry interface (`chain::release`, issue 16):
//! Kepler closed forms for the perigee and for the crossing of the interface radius, convergence in
//! rtol, the energy ledger with J2 and drag, the effect of drag on the time to the interface, the
//! Earth frame (pole, node, sidereal rotation), the sidereal time and the Julian date against Vallado's
//! worked examples, and the geodetic coordinates (round trip and Vallado's example).
//!
//! None of the orbits is one of the paper's cases.

use std::f64::consts::{PI, TAU};
use tether_deploy::chain::environment::{
    pole_in_orbit_frame, Atmosphere, Environment, J2_EARTH, OMEGA_EARTH, R_EQ_EARTH,
};
use tether_deploy::chain::release::{
    ecef_from_geodetic, geodetic, gmst, julian_date, propagate, EarthFrame, EndKind, Flight,
    FreeBody, Stop,
};
use tether_deploy::params::Earth;

const MU: f64 = Earth::DEFAULT_MU;

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// The state at true anomaly `nu` of the ellipse (a, e) in the model frame: the orbit in the XY plane,
/// the body on the X axis (r = p / (1 + e cos nu)), moving toward +Y.
fn state_on_ellipse(a: f64, e: f64, nu: f64) -> ([f64; 3], [f64; 3]) {
    let p = a * (1.0 - e * e);
    let r = p / (1.0 + e * nu.cos());
    let s = (MU / p).sqrt();
    (
        [r, 0.0, 0.0],
        [s * e * nu.sin(), s * (1.0 + e * nu.cos()), 0.0],
    )
}

/// Mean anomaly (rad, in [0, 2 pi)) of the true anomaly `nu` in [0, 2 pi) on an ellipse of
/// eccentricity `e`: tan(E / 2) = sqrt((1 - e) / (1 + e)) tan(nu / 2), M = E - e sin E (Kepler).
fn mean_anomaly(e: f64, nu: f64) -> f64 {
    let half = nu / 2.0;
    let ecc = 2.0 * ((1.0 - e).sqrt() * half.sin()).atan2((1.0 + e).sqrt() * half.cos());
    ecc - e * ecc.sin()
}

fn no_environment() -> FreeBody {
    FreeBody {
        mu: MU,
        env: Environment::OFF,
        cda: 0.0,
        mass: 10.0,
    }
}

/// The mean exponential atmosphere and J2; the body's C_d A and mass given.
fn low_orbit_body(cda: f64, mass: f64) -> FreeBody {
    FreeBody {
        mu: MU,
        env: Environment {
            j2: J2_EARTH,
            atmosphere: Atmosphere::Exponential { scale: 1.0 },
            ..Environment::OFF
        },
        cda,
        mass,
    }
}

/// Unperturbed ellipse a = 6900 km, e = 0.01, released at nu = 100 deg on an inclined orbit, to the
/// first perigee passage: the radius there is a (1 - e) and the time is the Kepler time of flight
/// (2 pi - M(100 deg)) / n.
///
/// Tolerances (rtol = 1e-10): the radius is stationary at perigee, so an error in the event's time
/// enters only at second order and the radius carries the global position error, a few rtol |r| per
/// revolution for an error-per-step controller: 100 rtol a. The perigee time is the root of r . v,
/// whose rate there is v^2 - mu / r = e mu / r_p: a position or velocity error of relative size eps
/// moves the root by about eps r_p / (e v_p), 1/e = 100 times the along-track error: 100 rtol a /
/// (e v_p). At rtol = 1e-8 the same bounds scaled by 100 must hold too (convergence).
#[test]
fn unperturbed_ellipse_reaches_the_kepler_perigee() {
    let (a, e) = (6_900e3, 0.01);
    let nu0 = 100f64.to_radians();
    let (r0, v0) = state_on_ellipse(a, e, nu0);
    let frame = EarthFrame::new(51.6f64.to_radians(), 0.7, 0.4, 1.3).unwrap();
    let n = (MU / (a * a * a)).sqrt();
    let t_kepler = (TAU - mean_anomaly(e, nu0)) / n;
    let rp = a * (1.0 - e);
    let vp = (MU * (1.0 + e) / rp).sqrt();
    let stop = Stop {
        interface_altitude: 120e3,
        t_max: 2.0 * TAU / n,
        at_perigee: true,
    };
    for rtol in [1e-8, 1e-10] {
        let f = propagate(&no_environment(), &frame, 0.0, r0, v0, &stop, rtol).unwrap();
        assert_eq!(f.end, EndKind::Perigee);
        let dr = norm(f.r_end) - rp;
        let dt = f.t_end - t_kepler;
        let (tol_r, tol_t) = (100.0 * rtol * a, 100.0 * rtol * a / (e * vp));
        eprintln!(
            "perigee rtol {rtol:e}: t = {:.9} s (Kepler {t_kepler:.9} s, diff {dt:.3e} s, tol \
             {tol_t:.1e}), r_p diff {dr:.3e} m (tol {tol_r:.1e}), {} steps",
            f.t_end, f.steps
        );
        assert!(dr.abs() < tol_r, "radius {dr:e} m");
        assert!(dt.abs() < tol_t, "time {dt:e} s");
        // the osculating elements at release are the ellipse's (closed form, 1e-12 relative)
        assert!((f.release.a / a - 1.0).abs() < 1e-12);
        assert!((f.release.e - e).abs() < 1e-12);
        assert!((f.release.perigee_altitude() - (rp - R_EQ_EARTH)).abs() < 1e-12 * a);
        // no drag: no drag work, and the ledger is the drift of the Kepler energy, within
        // 100 rtol mu / r0 (a state error of relative size 100 rtol, as above)
        assert_eq!(f.w_drag, 0.0);
        let tol_e = 100.0 * rtol * MU / norm(r0);
        eprintln!("  ledger {:.3e} J/kg (tol {tol_e:.1e})", f.ledger_residual);
        assert!(f.ledger_residual < tol_e, "ledger {:e}", f.ledger_residual);
    }
}

/// An equatorial orbit (i = 0) whose perigee (54 km) is below the interface (120 km), released at
/// nu = 150 deg (before the apogee, so the apogee's root of r . v is passed over): the crossing
/// converges under rtol and, without J2 and drag, agrees with the Kepler closed form. In the equatorial
/// plane of the ellipsoid the geodetic latitude is 0 and the geodetic altitude is exactly r - R_eq, so
/// the interface is the radius r_I = R_eq + 120 km: cos nu_I = (p / r_I - 1) / e on the descending
/// branch nu_I in (pi, 2 pi), at the time (M(nu_I) - M(nu_0)) / n.
///
/// Tolerances: the crossing time is the root of r(t) - r_I with |r'| = sqrt(mu / p) e |sin nu_I|
/// (209 m/s here); a radial error of relative size eps moves it by eps a / |r'| and an along-track one
/// by eps a / v, so with eps = 100 rtol (as above): 100 rtol a (1 / |r'| + 1 / v) seconds, applied to
/// the closed form at rtol = 1e-10 and to the difference between rtol = 1e-8 and 1e-10 at rtol = 1e-8.
/// The anomaly of the crossing point (its angle from the release in the orbit plane) then errs by at
/// most theta' times that plus 100 rtol rad.
#[test]
fn interface_crossing_converges_to_the_kepler_closed_form() {
    let (a, e) = (6_700e3, 0.04);
    let nu0 = 150f64.to_radians();
    let h_i = 120e3;
    let r_i = R_EQ_EARTH + h_i;
    let p = a * (1.0 - e * e);
    let nu_i = TAU - ((p / r_i - 1.0) / e).acos();
    let n = (MU / (a * a * a)).sqrt();
    let t_kepler = (mean_anomaly(e, nu_i) - mean_anomaly(e, nu0)) / n;
    let rdot = (MU / p).sqrt() * e * nu_i.sin().abs();
    let v_i = (MU * (2.0 / r_i - 1.0 / a)).sqrt();
    let theta_dot = (MU * p).sqrt() / (r_i * r_i);
    let (r0, v0) = state_on_ellipse(a, e, nu0);
    let frame = EarthFrame::new(0.0, 0.2, nu0 + 0.3, 2.0).unwrap();
    let stop = Stop {
        interface_altitude: h_i,
        t_max: 2.0 * TAU / n,
        at_perigee: true,
    };
    let run = |rtol: f64| -> Flight {
        propagate(&no_environment(), &frame, 0.0, r0, v0, &stop, rtol).unwrap()
    };
    let (coarse, fine) = (run(1e-8), run(1e-10));
    let tol_t = |rtol: f64| 100.0 * rtol * a * (1.0 / rdot + 1.0 / v_i);
    let anomaly = |f: &Flight| f.r_end[1].atan2(f.r_end[0]).rem_euclid(TAU);
    let d_fine = fine.t_end - t_kepler;
    let d_conv = coarse.t_end - fine.t_end;
    let a_fine = anomaly(&fine) - (nu_i - nu0);
    let a_conv = anomaly(&coarse) - anomaly(&fine);
    let tol_a = |rtol: f64| theta_dot * tol_t(rtol) + 100.0 * rtol;
    eprintln!(
        "interface: t = {:.9} s (Kepler {t_kepler:.9} s): rtol 1e-10 off by {d_fine:.3e} s (tol {:.1e}), \
         1e-8 vs 1e-10 {d_conv:.3e} s (tol {:.1e}); anomaly off by {a_fine:.3e} rad (tol {:.1e}), \
         1e-8 vs 1e-10 {a_conv:.3e} rad; steps {} / {}",
        fine.t_end,
        tol_t(1e-10),
        tol_t(1e-8),
        tol_a(1e-10),
        coarse.steps,
        fine.steps
    );
    for f in [&coarse, &fine] {
        assert_eq!(f.end, EndKind::Interface);
        // the event is located on the dense output to ~1e-12 s at 209 m/s: the altitude there is the
        // interface's to 1 mm; on the equator it is r - R_eq and the latitude is 0 (1e-12 rad: z stays
        // exactly 0 in the orbit plane, only the rotations to ECEF round)
        assert!((f.end_geodetic.altitude - h_i).abs() < 1e-3);
        assert!((f.end_geodetic.altitude - (norm(f.r_end) - R_EQ_EARTH)).abs() < 1e-6);
        assert!(f.end_geodetic.latitude.abs() < 1e-12);
        // descending through the interface
        assert!(f.flight_path_angle < 0.0);
    }
    assert!(d_fine.abs() < tol_t(1e-10), "closed form: {d_fine:e} s");
    assert!(d_conv.abs() < tol_t(1e-8), "convergence: {d_conv:e} s");
    assert!(a_fine.abs() < tol_a(1e-10), "anomaly: {a_fine:e} rad");
    assert!(
        a_conv.abs() < tol_a(1e-8),
        "anomaly convergence: {a_conv:e} rad"
    );
    // the longitude there: with i = 0 the ECI angle of the point is node + u0 + (nu_I - nu0), and
    // the ECEF longitude that minus theta_g0 + omega_E t_I (tolerance: the anomaly's plus omega_E
    // times the time's)
    let lon = (0.2 + (nu0 + 0.3) + (nu_i - nu0) - (2.0 + OMEGA_EARTH * t_kepler) + PI)
        .rem_euclid(TAU)
        - PI;
    let d_lon = (fine.end_geodetic.longitude - lon + PI).rem_euclid(TAU) - PI;
    eprintln!("interface longitude off by {d_lon:.3e} rad");
    assert!(
        d_lon.abs() < tol_a(1e-10) + OMEGA_EARTH * tol_t(1e-10),
        "longitude {d_lon:e} rad"
    );
    // the flight-path angle at the interface (inertial): tan gamma = e sin nu / (1 + e cos nu)
    let gamma = (e * nu_i.sin()).atan2(1.0 + e * nu_i.cos());
    assert!(
        (fine.flight_path_angle - gamma).abs() < tol_a(1e-10),
        "{} vs {gamma}",
        fine.flight_path_angle
    );
}

/// With J2 and drag (mean exponential atmosphere, C_d A / m = 0.02 m^2/kg) on an inclined orbit of
/// perigee 130 km and apogee 300 km, propagated over many revolutions until the decay brings it
/// through the interface (120 km): the ledger E + W_drag stays at its release value.
///
/// Tolerance: the energy error of a state with relative error eps is about eps mu / r; with eps =
/// 100 rtol per revolution (as above), 100 rtol (mu / r0) times the number of revolutions flown. The
/// drag work must be far above that bound (else the test would not test the drag term).
#[test]
fn ledger_holds_with_j2_and_drag_over_the_decay() {
    let (rp, ra) = (R_EQ_EARTH + 130e3, R_EQ_EARTH + 300e3);
    let (a, e) = ((rp + ra) / 2.0, (ra - rp) / (ra + rp));
    let (r0, v0) = state_on_ellipse(a, e, 170f64.to_radians());
    let frame = EarthFrame::new(51.6f64.to_radians(), 1.0, 0.5, 0.3).unwrap();
    let period = TAU * (a * a * a / MU).sqrt();
    let stop = Stop {
        interface_altitude: 120e3,
        t_max: 200.0 * period,
        at_perigee: false,
    };
    let rtol = 1e-10;
    let f = propagate(&low_orbit_body(0.2, 10.0), &frame, 0.0, r0, v0, &stop, rtol).unwrap();
    let revs = f.t_end / period;
    let tol = 100.0 * rtol * MU / norm(r0) * revs.max(1.0);
    eprintln!(
        "decay: interface after {:.1} s ({revs:.2} revolutions, {} steps), W_drag = {:.4e} J/kg, \
         ledger residual {:.3e} J/kg (tol {tol:.2e}), end at lat {:.4} deg lon {:.4} deg, \
         gamma_rel {:.4} deg, v_rel {:.2} m/s",
        f.t_end,
        f.steps,
        f.w_drag,
        f.ledger_residual,
        f.end_degrees().0,
        f.end_degrees().1,
        f.relative_flight_path_angle.to_degrees(),
        f.relative_speed
    );
    assert_eq!(f.end, EndKind::Interface);
    assert!(f.ledger_residual < tol, "ledger {:e}", f.ledger_residual);
    assert!(f.w_drag > 1e3 * tol, "drag work {:e}", f.w_drag);
    // the track: release, every 60 s, end; altitudes above the interface until the end
    assert_eq!(f.track.first().map(|p| p.t), Some(0.0));
    assert_eq!(f.track.last().map(|p| p.t), Some(f.t_end));
    assert!(f
        .track
        .windows(2)
        .all(|w| w[1].t > w[0].t && w[1].t - w[0].t <= 60.0 + 1e-9));
    assert!(f.track[..f.track.len() - 1]
        .iter()
        .all(|p| p.altitude > 120e3));
    // the inclination bounds the geodetic latitude, plus at most 0.2 deg between geodetic and
    // geocentric latitude and the short-period J2 oscillation of the inclination (~0.01 deg)
    assert!(f
        .track
        .iter()
        .all(|p| p.latitude.abs() < 52.6f64.to_radians()));
}

/// Drag shortens the descent to the interface: an inclined orbit of perigee 60 km and apogee 350 km,
/// released before the apogee, with J2 in both runs, crosses 120 km earlier with drag (C_d A / m =
/// 0.1 m^2/kg) than without. The difference must exceed ten times the integration error of each
/// crossing time, estimated by |t(rtol = 1e-8) - t(rtol = 1e-10)| (a bound on the error at 1e-10 when
/// the method converges). The ledger holds in the drag run (tolerance as in the decay test, one
/// revolution).
#[test]
fn drag_shortens_the_time_to_the_interface() {
    let (rp, ra) = (R_EQ_EARTH + 60e3, R_EQ_EARTH + 350e3);
    let (a, e) = ((rp + ra) / 2.0, (ra - rp) / (ra + rp));
    let (r0, v0) = state_on_ellipse(a, e, 170f64.to_radians());
    let frame = EarthFrame::new(97.0f64.to_radians(), 2.0, 0.1, 4.0).unwrap();
    let period = TAU * (a * a * a / MU).sqrt();
    let stop = Stop {
        interface_altitude: 120e3,
        t_max: 3.0 * period,
        at_perigee: true,
    };
    let crossing = |cda: f64| -> (Flight, f64) {
        let body = low_orbit_body(cda, 10.0);
        let c = propagate(&body, &frame, 0.0, r0, v0, &stop, 1e-8).unwrap();
        let f = propagate(&body, &frame, 0.0, r0, v0, &stop, 1e-10).unwrap();
        let err = (c.t_end - f.t_end).abs();
        (f, err)
    };
    let (vac, err_vac) = crossing(0.0);
    let (air, err_air) = crossing(1.0);
    let shortening = vac.t_end - air.t_end;
    let tol = 100.0 * 1e-10 * MU / norm(r0);
    eprintln!(
        "drag: interface at {:.6} s without, {:.6} s with drag (shorter by {shortening:.4e} s; \
         errors {err_vac:.1e}, {err_air:.1e} s); W_drag = {:.4e} J/kg, ledger {:.3e} J/kg (tol \
         {tol:.1e}); gamma_rel {:.4} deg, v_rel {:.2} m/s with drag",
        vac.t_end,
        air.t_end,
        air.w_drag,
        air.ledger_residual,
        air.relative_flight_path_angle.to_degrees(),
        air.relative_speed
    );
    assert_eq!(vac.end, EndKind::Interface);
    assert_eq!(air.end, EndKind::Interface);
    assert!(shortening > 10.0 * (err_vac + err_air), "{shortening:e} s");
    assert!(
        air.ledger_residual < tol,
        "ledger {:e}",
        air.ledger_residual
    );
    assert!(air.w_drag > 0.0 && vac.w_drag == 0.0);
    // without drag the ledger is E alone (J2 included)
    assert!(
        vac.ledger_residual < tol,
        "ledger {:e}",
        vac.ledger_residual
    );
}

/// A release whose perigee is above the interface ends at the first perigee, above the interface.
#[test]
fn a_miss_ends_at_the_perigee() {
    let (rp, ra) = (R_EQ_EARTH + 200e3, R_EQ_EARTH + 400e3);
    let (a, e) = ((rp + ra) / 2.0, (ra - rp) / (ra + rp));
    let (r0, v0) = state_on_ellipse(a, e, 30f64.to_radians());
    let frame = EarthFrame::new(0.5, 0.0, 0.0, 0.0).unwrap();
    let period = TAU * (a * a * a / MU).sqrt();
    let stop = Stop {
        interface_altitude: 120e3,
        t_max: 3.0 * period,
        at_perigee: true,
    };
    let f = propagate(&no_environment(), &frame, 0.0, r0, v0, &stop, 1e-10).unwrap();
    assert_eq!(f.end, EndKind::Perigee);
    // released at nu = 30 deg, the first perigee is after the apogee: (2 pi - M(30 deg)) / n; the
    // tolerance as in the first test (1e-10 relative, 1/e conditioning)
    let n = TAU / period;
    let t = (TAU - mean_anomaly(e, 30f64.to_radians())) / n;
    let vp = (MU * (1.0 + e) / rp).sqrt();
    assert!((f.t_end - t).abs() < 100.0 * 1e-10 * a / (e * vp));
    assert!(f.end_geodetic.altitude > 120e3);
    // without the perigee stop it runs to the time limit (no drag: it never descends)
    let f = propagate(
        &no_environment(),
        &frame,
        0.0,
        r0,
        v0,
        &Stop {
            at_perigee: false,
            ..stop
        },
        1e-9,
    )
    .unwrap();
    assert_eq!(f.end, EndKind::TimeLimit);
    assert_eq!(f.t_end, stop.t_max);
}

/// The Earth frame: pole() is `pole_in_orbit_frame`; the model X axis at u0 = 0 is the node
/// direction (cos Omega, sin Omega, 0) in ECI; the model Z axis (the orbit normal) is
/// (sin i sin Omega, -sin i cos Omega, cos i) (the direction of the angular momentum of an orbit of
/// inclination i and node Omega, the W axis of the PQW frame); the pole maps back to the ECI Z axis;
/// and the ECEF longitude of a fixed inertial point decreases at omega_E while its latitude stays.
/// Tolerance 1e-14 on unit vectors: a few roundings.
#[test]
fn earth_frame_pole_node_and_rotation() {
    for (inc, node, u0) in [
        (0.3, 1.1, 0.4),
        (1.7, -2.0, 2.9),
        (0.0, 0.5, -1.0),
        (PI, 0.1, 0.2),
    ] {
        let f = EarthFrame::new(inc, node, u0, 0.7).unwrap();
        let p = f.pole();
        let q = pole_in_orbit_frame(inc, u0);
        for k in 0..3 {
            assert!((p[k] - q[k]).abs() < 1e-14, "{p:?} vs {q:?}");
        }
        let z = f.to_eci(p);
        assert!(
            z[0].abs() < 1e-14 && z[1].abs() < 1e-14 && (z[2] - 1.0).abs() < 1e-14,
            "{z:?}"
        );
        let nrm = f.to_eci([0.0, 0.0, 1.0]);
        let want = [inc.sin() * node.sin(), -inc.sin() * node.cos(), inc.cos()];
        for k in 0..3 {
            assert!((nrm[k] - want[k]).abs() < 1e-14, "{nrm:?} vs {want:?}");
        }
        // at u0 = 0 the model X axis (toward the body) is the ascending node
        let g = EarthFrame { u0: 0.0, ..f };
        let x = g.to_eci([1.0, 0.0, 0.0]);
        let want = [node.cos(), node.sin(), 0.0];
        for k in 0..3 {
            assert!((x[k] - want[k]).abs() < 1e-14, "{x:?} vs {want:?}");
        }
        // from_eci inverts to_eci
        let v = [0.3, -1.2, 0.8];
        let back = f.from_eci(f.to_eci(v));
        for k in 0..3 {
            assert!((back[k] - v[k]).abs() < 1e-14);
        }
    }
    let f = EarthFrame::new(0.9, 0.4, 1.2, 1.0).unwrap();
    let r = [7.0e6, -1.0e6, 2.0e6];
    let g0 = geodetic(f.to_ecef(0.0, r)).unwrap();
    for t in [1.0, 100.0, 1000.0, 3600.0] {
        let g = geodetic(f.to_ecef(t, r)).unwrap();
        let dlon = (g.longitude - g0.longitude + PI).rem_euclid(TAU) - PI;
        // 1e-13 rad: angles below 2 pi through a few rotations and an atan2, each good to ~1e-16
        assert!((dlon + OMEGA_EARTH * t).abs() < 1e-13, "{t} s: {dlon:e}");
        assert!((g.latitude - g0.latitude).abs() < 1e-14);
        assert!((g.altitude - g0.altitude).abs() < 1e-6);
    }
}

/// Julian dates and Greenwich mean sidereal time against Vallado's worked examples (Fundamentals of
/// Astrodynamics and Applications, 4th ed.). The figures below could not be checked against the
/// book's own text here; they are the ones several independent public test suites quote for these
/// examples:
/// - Example 3-4: 1996 October 26, 14:20:00 UT -> JD 2 450 383.097 222 22 (printed to 1e-8 day:
///   tolerance half a unit of the last digit, 5e-9 day);
/// - Example 3-5: 1992 August 20, 12:14:00 UT1 -> JD 2 448 855.009 722 (printed to 1e-6 day: 5e-7
///   day) and GMST 152.578 787 810 deg. Tolerance 1e-6 deg: a Julian date as one f64 resolves
///   ~5e-10 day, which is 2e-7 deg of rotation; some sources quote 152.578 787 886 deg (the same
///   formula at the rounded JD 2 448 855.009 722), 7.6e-8 deg away, inside it.
#[test]
fn julian_date_and_gmst_match_vallado_examples() {
    let jd = julian_date(1996, 10, 26, 14, 20, 0.0).unwrap();
    eprintln!("JD(1996-10-26 14:20) = {jd:.9}");
    assert!((jd - 2_450_383.097_222_22).abs() < 5e-9, "{jd}");
    let jd = julian_date(1992, 8, 20, 12, 14, 0.0).unwrap();
    assert!((jd - 2_448_855.009_722).abs() < 5e-7, "{jd}");
    let g = gmst(jd).to_degrees();
    eprintln!("JD(1992-08-20 12:14) = {jd:.9}, GMST = {g:.9} deg");
    assert!((g - 152.578_787_810).abs() < 1e-6, "{g}");
    // one sidereal day later the angle is back (rate 1.002 737 909 35 rev/UT1 day, IAU 1982; 1e-6 deg)
    let sidereal_day = 1.0 / 1.002_737_909_35;
    let g1 = gmst(jd + sidereal_day).to_degrees();
    assert!(
        ((g1 - g + 180.0).rem_euclid(360.0) - 180.0).abs() < 1e-6,
        "{g1}"
    );
}

/// Geodetic coordinates: Vallado's Example 3-3 (4th ed.; figures as quoted by several public test
/// suites, not checked against the book's text here): r_ECEF = (6524.834, 6862.875, 6448.296) km ->
/// geodetic latitude 34.352 496 deg, longitude 46.4464 deg, height 5085.22 km. Vallado iterates
/// (algorithm 12) until the latitude changes by less than 1e-8 rad (his companion code) with
/// R = 6378.1363 km and e^2 = 0.006 694 385 (not exactly WGS-84's 6378.137 km, 0.006 694 379 99):
/// tolerances are the printed half unit plus these: latitude 5e-7 deg + 5.7e-7 deg (1e-8 rad) ->
/// 2e-6 deg; longitude (no iteration) 5e-5 deg; height 5 m + 0.7 m (the radius) -> 6 m.
#[test]
fn geodetic_matches_vallado_example_3_3() {
    let r = [6_524.834e3, 6_862.875e3, 6_448.296e3];
    let g = geodetic(r).unwrap();
    let (lat, lon) = g.degrees();
    eprintln!(
        "Example 3-3: lat {lat:.9} deg, lon {lon:.9} deg, h {:.4} m",
        g.altitude
    );
    assert!((lat - 34.352_496).abs() < 2e-6, "{lat}");
    assert!((lon - 46.4464).abs() < 5e-5, "{lon}");
    assert!((g.altitude - 5_085.22e3).abs() < 6.0, "{}", g.altitude);
}

/// Round trip geodetic -> ECEF -> geodetic over a grid of latitudes (including +-90 deg, +-89.999 deg,
/// 0 and +-1e-7 deg), longitudes and heights from -10 km to 40 000 km: back to 1e-9 rad and 1 mm (the
/// closed form is exact; 1 mm is 1e-10 of the radius, far above round-off), and the reverse map
/// checked the same way from ECEF points. The points on the axis give latitude +-90 deg exactly.
#[test]
fn geodetic_round_trip() {
    let lats = [
        -90.0, -89.999, -75.0, -45.0, -10.0, -1e-7, 0.0, 1e-7, 0.5, 30.0, 60.0, 89.999_99, 90.0,
    ];
    let lons = [-179.9, -90.0, 0.0, 33.3, 120.0, 180.0];
    let hs = [-10e3, 0.0, 1.0, 120e3, 400e3, 5_000e3, 40_000e3];
    let mut worst = (0.0_f64, 0.0_f64);
    for lat in lats {
        for lon in lons {
            for h in hs {
                let (la, lo) = (f64::to_radians(lat), f64::to_radians(lon));
                let r = ecef_from_geodetic(la, lo, h);
                let g = geodetic(r).unwrap();
                let dlat = (g.latitude - la).abs();
                let dh = (g.altitude - h).abs();
                worst = (worst.0.max(dlat), worst.1.max(dh));
                assert!(dlat < 1e-9, "lat {lat} lon {lon} h {h}: {dlat:e} rad");
                assert!(dh < 1e-3, "lat {lat} lon {lon} h {h}: {dh:e} m");
                if lat.abs() < 90.0 {
                    let dlon = ((g.longitude - lo + PI).rem_euclid(TAU) - PI).abs();
                    assert!(dlon < 1e-9, "lon {lon}: {dlon:e}");
                }
                // and back to the same ECEF point
                let r2 = ecef_from_geodetic(g.latitude, g.longitude, g.altitude);
                let d = norm([r2[0] - r[0], r2[1] - r[1], r2[2] - r[2]]);
                assert!(d < 1e-3, "ECEF round trip {d:e} m");
            }
        }
    }
    eprintln!(
        "geodetic round trip: worst {:.2e} rad, {:.2e} m",
        worst.0, worst.1
    );
    for z in [6.4e6, -7.0e6] {
        let g = geodetic([0.0, 0.0, z]).unwrap();
        assert_eq!(g.latitude, z.signum() * PI / 2.0);
    }
}

/// Released exactly at an apsis (r . v = 0 at t0, as for a capsule released from a tether hanging
/// along the local vertical): from the apogee the flight ends at the perigee half a period later; from
/// the perigee, at the next perigee one period later (the passage at release is not "after" it).
/// Tolerance as in the first test: 100 rtol a / (e v_p).
#[test]
fn release_at_an_apsis() {
    let (rp, ra) = (R_EQ_EARTH + 200e3, R_EQ_EARTH + 400e3);
    let (a, e) = ((rp + ra) / 2.0, (ra - rp) / (ra + rp));
    let period = TAU * (a * a * a / MU).sqrt();
    let frame = EarthFrame::new(0.5, 0.0, 0.0, 0.0).unwrap();
    let stop = Stop {
        interface_altitude: 120e3,
        t_max: 3.0 * period,
        at_perigee: true,
    };
    let vp = (MU * (1.0 + e) / rp).sqrt();
    let tol = 100.0 * 1e-10 * a / (e * vp);
    for (nu0, t_expected) in [(PI, 0.5 * period), (0.0, period)] {
        let (r0, v0) = state_on_ellipse(a, e, nu0);
        let f = propagate(&no_environment(), &frame, 0.0, r0, v0, &stop, 1e-10).unwrap();
        eprintln!(
            "apsis release nu0 = {nu0}: end {:?} at {:.6} s (expected {t_expected:.6} s, tol {tol:.1e})",
            f.end, f.t_end
        );
        assert_eq!(f.end, EndKind::Perigee);
        assert!((f.t_end - t_expected).abs() < tol, "{} s", f.t_end);
    }
}
