//! NRLMSISE-00 as the chain's air density (`chain::environment::Msis`, issue 16): the crate's model
//! against the published reference output of the NRLMSISE-00 C release, our wrapper (geodetic place,
//! local solar time, day of the year from the epoch) against a direct call of the crate at a place and
//! time set up by hand, the three-node profile of a chain against per-point evaluation, the energy
//! ledger of a deploying chain under NRLMSISE-00 drag, the scenario keys' errors, and a plausibility
//! comparison with the exponential table. `validation/ENVIRONMENT.md` records the measured numbers.
//!
//! Built only with the cargo feature `nrlmsise00` (`cargo test --release --features nrlmsise00 --test
//! val_msis`; `.ci/run` does); without it `val_environment` checks that the key is refused.
#![cfg(feature = "nrlmsise00")]

mod common;

use tether_deploy::chain::earth::{ecef_from_geodetic, gmst, julian_date, EarthFrame};
use tether_deploy::chain::environment::{
    Atmosphere, Environment, Msis, MsisEpoch, MsisEvaluation, SpaceWeather, OMEGA_EARTH,
};
use tobari::nrlmsise00::{Nrlmsise00, Nrlmsise00Input};
use tobari::space_weather::ConstantWeather;

/// One case's inputs: (day of the year, UT s, altitude km, latitude deg, longitude deg, lst h,
/// F10.7a, F10.7, Ap).
type Case = (u32, f64, f64, f64, f64, f64, f64, f64, f64);

/// The inputs of the first 15 of the 17 test cases of the NRLMSISE-00 C release (Dominik Brodowski's port of the NRL
/// Fortran, release 20041227, its test program `nrlmsise-00_test.c`): day of the year, UT seconds,
/// altitude km, geodetic latitude and longitude deg, local solar time h, F10.7a, F10.7, daily Ap. Every
/// case is case 1 (172, 29000, 400, 60, -70, 16, 150, 150, 4) with one input changed.
const CASES: [Case; 15] = [
    (172, 29000.0, 400.0, 60.0, -70.0, 16.0, 150.0, 150.0, 4.0),
    (81, 29000.0, 400.0, 60.0, -70.0, 16.0, 150.0, 150.0, 4.0),
    (172, 75000.0, 1000.0, 60.0, -70.0, 16.0, 150.0, 150.0, 4.0),
    (172, 29000.0, 100.0, 60.0, -70.0, 16.0, 150.0, 150.0, 4.0),
    (172, 29000.0, 400.0, 0.0, -70.0, 16.0, 150.0, 150.0, 4.0),
    (172, 29000.0, 400.0, 60.0, 0.0, 16.0, 150.0, 150.0, 4.0),
    (172, 29000.0, 400.0, 60.0, -70.0, 4.0, 150.0, 150.0, 4.0),
    (172, 29000.0, 400.0, 60.0, -70.0, 16.0, 70.0, 150.0, 4.0),
    (172, 29000.0, 400.0, 60.0, -70.0, 16.0, 150.0, 180.0, 4.0),
    (172, 29000.0, 400.0, 60.0, -70.0, 16.0, 150.0, 150.0, 40.0),
    (172, 29000.0, 0.0, 60.0, -70.0, 16.0, 150.0, 150.0, 4.0),
    (172, 29000.0, 10.0, 60.0, -70.0, 16.0, 150.0, 150.0, 4.0),
    (172, 29000.0, 30.0, 60.0, -70.0, 16.0, 150.0, 150.0, 4.0),
    (172, 29000.0, 50.0, 60.0, -70.0, 16.0, 150.0, 150.0, 4.0),
    (172, 29000.0, 70.0, 60.0, -70.0, 16.0, 150.0, 150.0, 4.0),
];

/// The published output of those cases (GTD7, CGS units): the total mass density (g/cm^3, without
/// anomalous oxygen), the anomalous oxygen (cm^-3), the exospheric temperature and the temperature at
/// the altitude (K), as printed with C's `%E` (7 significant digits). Source: section 7, "Testing
/// Output", of the DOCUMENTATION file of the C release; the same numbers are the reference of Orekit's
/// `NRLMSISE00Test.java` (CS-SI/Orekit, src/test/java/org/orekit/forces/drag/atmosphere/,
/// `checkLegacy`). Cases 16 and 17 of the release use the 3-hour Ap history (switch 9 = -1), which the
/// crate does not offer (all its switches are 1, as here), so they are not compared.
const REFERENCE: [(f64, f64, f64, f64); 15] = [
    (4.074714E-15, 2.667273E+04, 1.250540E+03, 1.241416E+03),
    (5.001846E-15, 6.956682E+03, 1.166754E+03, 1.161710E+03),
    (2.756772E-18, 2.374394E+04, 1.239892E+03, 1.239891E+03),
    (3.584426E-10, 2.819879E-42, 1.027318E+03, 2.068878E+02),
    (4.809630E-15, 1.264446E+03, 1.212396E+03, 1.208135E+03),
    (4.355866E-15, 2.667273E+04, 1.220146E+03, 1.212712E+03),
    (2.470651E-15, 2.667273E+04, 1.116385E+03, 1.112999E+03),
    (1.571889E-15, 9.121815E+03, 1.031247E+03, 1.024848E+03),
    (4.564420E-15, 2.667273E+04, 1.306052E+03, 1.293374E+03),
    (4.974543E-15, 2.805445E+04, 1.361868E+03, 1.347389E+03),
    (1.261066E-03, 0.0, 1.027318E+03, 2.814648E+02),
    (4.059139E-04, 0.0, 1.027318E+03, 2.274180E+02),
    (1.950822E-05, 0.0, 1.027318E+03, 2.374389E+02),
    (1.294709E-06, 0.0, 1.027318E+03, 2.795551E+02),
    (1.147668E-07, 0.0, 1.027318E+03, 2.190732E+02),
];

/// Atomic mass unit as NRLMSISE-00 takes it, g (1.66e-24; the model's constant).
const AMU_G: f64 = 1.66e-24;

fn direct(input: &Nrlmsise00Input) -> tobari::nrlmsise00::Nrlmsise00Output {
    Nrlmsise00::new(ConstantWeather::new(input.f107_daily, input.ap_daily)).calculate(input)
}

#[test]
fn val_msis_crate_against_the_published_reference_cases() {
    // What is compared: the crate's total mass density is GTD7D's (anomalous oxygen included: the
    // "effective mass density for drag" of the model's documentation), the published one GTD7's (without
    // it); so the crate's total minus the anomalous oxygen's mass (16 amu per atom) is compared with the
    // published d(6), and the crate's total is reported beside it.
    //
    // Bound 5e-3 relative on the density, from 100 km to 1000 km (cases 1-10), and 5e-4 on the
    // temperatures: fit for purpose, not the implementations' precision. The model's own uncertainty
    // is ~15 % (Picone et al. 2002), and the crate (a clean-room implementation its author checked
    // against the NRL Fortran through pymsis) differs from the C release's printed output by up to
    // 3.2e-3 (measured; at 100 km) in the species: 5e-3 is 30 times below the model's error, the level
    // at which a difference would matter for drag here. Measured: see ENVIRONMENT.md.
    //
    // Below 72.5 km (cases 11-15) the crate's lower atmosphere is wrong (a density constant at
    // ~8e-5 kg/m^3 from 0 to 72.5 km against the published 1.26 kg/m^3 at 0 km): printed, not asserted,
    // and the scenario refuses NRLMSISE-00 below 100 km (the lowest case that agrees).
    let mut worst_rho: f64 = 0.0;
    let mut worst_t: f64 = 0.0;
    for (k, (c, r)) in CASES.iter().zip(REFERENCE).enumerate() {
        let (doy, sec, alt, lat, lon, lst, f107a, f107, ap) = *c;
        let out = direct(&Nrlmsise00Input {
            day_of_year: doy,
            ut_seconds: sec,
            altitude_km: alt,
            latitude_deg: lat,
            longitude_deg: lon,
            local_solar_time_hours: lst,
            f107_daily: f107,
            f107_avg: f107a,
            ap_daily: ap,
            ap_array: [ap; 7],
        });
        // kg/m^3 -> g/cm^3
        let total = out.total_mass_density * 1e-3;
        let gtd7 = total - 16.0 * AMU_G * out.density_anomalous_o;
        let e_rho = gtd7 / r.0 - 1.0;
        let e_t = [out.temp_exo / r.2 - 1.0, out.temp_alt / r.3 - 1.0];
        let e_anom = if r.1 > 1e-30 {
            format!("{:+.2e}", out.density_anomalous_o / r.1 - 1.0)
        } else {
            "-".to_string()
        };
        eprintln!(
            "case {:2} ({alt} km): GTD7 rho {gtd7:.6e} g/cm^3 (ref {:.6e}, {e_rho:+.2e}); total {:+.2e}; \
             anomalous O {e_anom}; T_exo {:+.2e}, T_alt {:+.2e}",
            k + 1,
            r.0,
            total / r.0 - 1.0,
            e_t[0],
            e_t[1]
        );
        if alt >= 100.0 {
            worst_rho = worst_rho.max(e_rho.abs());
            worst_t = worst_t.max(e_t[0].abs()).max(e_t[1].abs());
        }
    }
    eprintln!(
        "100-1000 km: largest relative difference {worst_rho:.2e} (density), {worst_t:.2e} (temperatures)"
    );
    assert!(worst_rho < 5e-3, "{worst_rho:e}");
    assert!(worst_t < 5e-4, "{worst_t:e}");
}

/// ECI -> model frame of the ECEF position `x` at the model time `t`: R3(-theta_g(t)) x, then
/// [`EarthFrame::from_eci`] (independent of the crate's own `to_ecef`, written out here).
fn model_of_ecef(frame: &EarthFrame, t: f64, x: [f64; 3]) -> [f64; 3] {
    let th = frame.gmst0 + OMEGA_EARTH * t;
    let (s, c) = th.sin_cos();
    frame.from_eci([c * x[0] - s * x[1], s * x[0] + c * x[1], x[2]])
}

#[test]
fn val_msis_wrapper_matches_a_direct_call_at_a_place_set_by_hand() {
    // The epoch 2024-06-19 23:00:00 UTC and t = 32 600 s: 2024-06-20 (day 172 of a leap year) at
    // 29 000 s UT. The place: geodetic 60 deg N, 70 deg W, 400 km (the reference case 1) and two others.
    // The direct call gets lst = UT / 3600 + lon / 15 by hand. Bound 1e-10 relative: the round trip
    // geodetic -> ECEF -> model frame -> ECEF -> geodetic (Vermeille) recovers the height to ~1e-8 m and
    // the angles to ~1e-15 rad; with a scale height of ~50 km that is ~1e-12 of the density.
    let weather = SpaceWeather {
        f107: 150.0,
        f107a: 150.0,
        ap: 4.0,
    };
    let msis = Msis::new(
        weather,
        (2024, 6, 19, 23, 0, 0.0),
        51.6f64.to_radians(),
        1.1,
        0.4,
        MsisEvaluation::PerPoint,
    )
    .unwrap();
    assert_eq!(msis.epoch.day_of_year, 171);
    let t = 32_600.0;
    assert_eq!(msis.epoch.at(t), (172, 29_000.0));
    let env = Environment {
        atmosphere: Atmosphere::Nrlmsise00(msis),
        ..Environment::OFF
    };
    let mut worst: f64 = 0.0;
    for (lat, lon, h) in [
        (60.0, -70.0, 400e3),
        (-23.0, 140.0, 280e3),
        (5.0, 179.0, 150e3),
    ] {
        let x = ecef_from_geodetic(f64::to_radians(lat), f64::to_radians(lon), h);
        let r = model_of_ecef(&msis.frame, t, x);
        let ours = env.density_at(t, r);
        let lst = (29_000.0 / 3600.0 + lon / 15.0_f64).rem_euclid(24.0);
        let theirs = direct(&Nrlmsise00Input {
            day_of_year: 172,
            ut_seconds: 29_000.0,
            altitude_km: h * 1e-3,
            latitude_deg: lat,
            longitude_deg: lon,
            local_solar_time_hours: lst,
            f107_daily: 150.0,
            f107_avg: 150.0,
            ap_daily: 4.0,
            ap_array: [4.0; 7],
        })
        .total_mass_density;
        let e = ours / theirs - 1.0;
        eprintln!(
            "lat {lat}, lon {lon}, {} km: {ours:.9e} kg/m^3 vs {theirs:.9e} ({e:+.1e})",
            h * 1e-3
        );
        worst = worst.max(e.abs());
    }
    assert!(worst < 1e-10, "{worst:e}");
    // case 1 at this place and time is the reference's 4.074714e-15 g/cm^3 = 4.074714e-12 kg/m^3 up
    // to lst: the published case uses lst = 16 h, not the consistent 3.39 h, so it is not equal
    let x = ecef_from_geodetic(60f64.to_radians(), (-70f64).to_radians(), 400e3);
    let rho = env.density_at(t, model_of_ecef(&msis.frame, t, x));
    assert!(rho > 0.0 && (rho / 4.074714e-12 - 1.0).abs() > 1e-3);
}

#[test]
fn val_msis_epoch_crosses_days_and_years() {
    // Exact integers and sums of exactly representable seconds: equality.
    let e = MsisEpoch::from_calendar(2023, 12, 31, 23, 0, 0.0).unwrap();
    assert_eq!((e.day_of_year, e.ut_seconds), (365, 82_800.0));
    assert_eq!(e.at(7200.0), (1, 3600.0));
    assert_eq!(e.at(-86_400.0), (364, 82_800.0));
    let leap = MsisEpoch::from_calendar(2024, 12, 31, 0, 0, 30.0).unwrap();
    assert_eq!(leap.day_of_year, 366);
    assert_eq!(leap.at(86_400.0), (1, 30.0));
    // the frame's sidereal angle is that of the epoch
    let m = Msis::new(
        SpaceWeather::MODERATE,
        (2024, 3, 20, 3, 6, 0.0),
        0.9,
        0.2,
        0.1,
        MsisEvaluation::PerPoint,
    )
    .unwrap();
    assert_eq!(
        m.frame.gmst0,
        gmst(julian_date(2024, 3, 20, 3, 6, 0.0).unwrap())
    );
}

/// A 30-point chain of 30 km centred at 280 km (masses: 20 kg and 10 kg at the ends, 0.3 kg between),
/// straight at the angle `theta` from the local vertical in the orbit plane, its centre on the
/// reference circle at the model time `t`: absolute positions and masses.
fn chain_points(t: f64, theta: f64) -> Vec<([f64; 3], f64)> {
    let n = 30;
    let r0: f64 = 6_378_137.0 + 280e3;
    let om = (3.986_004_418e14 / r0.powi(3)).sqrt();
    let (s, c) = (om * t).sin_cos();
    let er = [c, s, 0.0];
    let et = [-s, c, 0.0];
    (0..n)
        .map(|k| {
            let d = 30e3 * (k as f64 / (n - 1) as f64 - 0.5);
            let (a, b) = (d * theta.cos(), d * theta.sin());
            let m = if k == 0 {
                20.0
            } else if k == n - 1 {
                10.0
            } else {
                0.3
            };
            (
                [
                    r0 * er[0] + a * er[0] + b * et[0],
                    r0 * er[1] + a * er[1] + b * et[1],
                    a * er[2] + b * et[2],
                ],
                m,
            )
        })
        .collect()
}

#[test]
fn val_msis_profile_against_per_point_evaluation() {
    // The profile (three evaluations at the centre of mass's place and time, ln rho quadratic in the
    // height) against per-point evaluation at every segment midpoint and both bodies of a 30 km chain at
    // 280 km, straight, at 0, 30 and 60 deg from the vertical, over one orbit (inclination 51.6 deg) at
    // moderate and high activity. Bound 1e-2 relative, from the horizontal gradient: the farthest point
    // is 15 km sin(theta) <= 13 km from the centre of mass's vertical, 2e-3 rad of arc; the diurnal and
    // latitudinal variation of ln rho at 280 km is at most ~3 per rad (a factor of ~2-3 between day and
    // night over ~1 rad), so ~6e-3; the quadratic in the height adds ~3e-4 over 30 km (a scale height of
    // ~40 km changing by ~0.2 km/km).
    let mut worst: f64 = 0.0;
    for weather in [
        SpaceWeather::MODERATE,
        SpaceWeather {
            f107: 250.0,
            f107a: 250.0,
            ap: 50.0,
        },
    ] {
        for (evaluation, label) in [(MsisEvaluation::Profile, "profile")] {
            let msis = Msis::new(
                weather,
                (2025, 3, 1, 10, 0, 0.0),
                51.6f64.to_radians(),
                0.7,
                0.3,
                evaluation,
            )
            .unwrap();
            let exact = Msis {
                evaluation: MsisEvaluation::PerPoint,
                ..msis
            };
            let env = Environment {
                atmosphere: Atmosphere::Nrlmsise00(msis),
                pole: msis.frame.pole(),
                ..Environment::OFF
            };
            let env_exact = Environment {
                atmosphere: Atmosphere::Nrlmsise00(exact),
                ..env
            };
            let mut here: f64 = 0.0;
            for theta_deg in [0.0, 30.0, 60.0] {
                for i in 0..12 {
                    let t = 450.0 * i as f64;
                    let pts = chain_points(t, f64::to_radians(theta_deg));
                    let field = env.density_field(t, pts.iter().copied());
                    let mut probes: Vec<[f64; 3]> = pts
                        .windows(2)
                        .map(|w| {
                            [
                                0.5 * (w[0].0[0] + w[1].0[0]),
                                0.5 * (w[0].0[1] + w[1].0[1]),
                                0.5 * (w[0].0[2] + w[1].0[2]),
                            ]
                        })
                        .collect();
                    probes.push(pts[0].0);
                    probes.push(pts[pts.len() - 1].0);
                    for r in probes {
                        let a = env.density_in(&field, r);
                        let b = env_exact.density_at(t, r);
                        here = here.max((a / b - 1.0).abs());
                    }
                }
            }
            eprintln!(
                "{label}, F10.7 {} Ap {}: largest relative error {here:.2e}",
                weather.f107, weather.ap
            );
            worst = worst.max(here);
        }
    }
    assert!(worst < 1e-2, "{worst:e}");
}

/// The law (24) paper case (Fig. 5a's program, ideal separation) shortened to 6 km in 1 km
/// segments, at `altitude_km`, with extra sections appended to its text.
fn short_case(
    method: &str,
    altitude_km: &str,
    extra: &str,
) -> Result<tether_deploy::scenario::ChainScenario, String> {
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
        .map_err(|e| e.to_string())?
        .chain()
        .map_err(|e| e.to_string())
}

const MSIS_SECTION: &str = "\n[environment]\nJ2 = 1.08262668e-3\natmosphere = \"nrlmsise00\"\n\
    f107_sfu = 150.0\nf107a_sfu = 150.0\nap = 15.0\nepoch_utc = \"2025-03-01T10:00:00\"\n\
    tether_diameter_mm = 0.5\nbody1_CdA_per_m_m2_per_kg = 0.005\nbody2_CdA_per_m_m2_per_kg = 0.01\n";
const ORBIT_SECTION: &str = "\n[initial_orbit]\nperigee_altitude_km = 260.0\napogee_altitude_km = \
    300.0\ninclination_deg = 51.6\nnode_deg = 40.0\nperigee_argument_deg = 40.0\ntrue_anomaly_deg = 15.0\n";

#[test]
fn val_msis_energy_balance_of_a_deploying_chain() {
    // The short case at 280 km on an inclined elliptic orbit (260 x 300 km, 51.6 deg) with J2 and
    // NRLMSISE-00 drag (moderate weather) on a 0.5 mm tether and ballistic bodies, the profile and
    // per-point evaluation: E + W_brake + W_rest + W_drag - W_insert stays at its start. Bound as for
    // the exponential table (val_environment): 1e-4 of the drag work (the work integrals' absolute
    // tolerance is 100 J per step), while leaving W_drag out fails it by far.
    let mut w = Vec::new();
    for evaluation in ["profile", "per_point"] {
        let extra = format!("{MSIS_SECTION}msis_evaluation = \"{evaluation}\"\n{ORBIT_SECTION}");
        let sc = short_case("tsit45", "280.0", &extra).unwrap();
        let (_, run) = sc.case.run(|_, _| {}).unwrap();
        let first = &run.samples[0];
        let last = run.samples.last().unwrap();
        let e0 = first.energy + first.w_brake + first.w_rest + first.w_drag - first.w_insert;
        let res = last.energy + last.w_brake + last.w_rest + last.w_drag - last.w_insert - e0;
        eprintln!(
            "{evaluation}: {} insertions, {} steps, t = {:.0} s: W_drag {:.6e} J, residual {res:.3e} J",
            run.insertions.len(),
            run.steps,
            last.t,
            last.w_drag,
        );
        assert!(last.w_drag > 0.0);
        assert!(
            res.abs() < 1e-4 * last.w_drag,
            "residual {res:e} J vs W_drag {:e} J",
            last.w_drag
        );
        assert!((res - last.w_drag).abs() > 1e-4 * last.w_drag);
        w.push((last.w_drag, last.l, last.t));
    }
    // the run's effect of the profile: its drag work against per-point's (stated; the bound is the
    // density's, 1e-2, the drag work being a sum of density times positive factors)
    let dw = w[0].0 / w[1].0 - 1.0;
    eprintln!(
        "profile vs per point: W_drag {dw:+.2e} relative, final length {:+.3e} m, end time {:+.3e} s",
        w[0].1 - w[1].1,
        w[0].2 - w[1].2
    );
    assert!(dw.abs() < 1e-2, "{dw:e}");
}

#[test]
fn val_msis_keys_errors_name_the_key() {
    let base = "\n[environment]\natmosphere = \"nrlmsise00\"\ntether_diameter_mm = 0.5\n";
    let full =
        "f107_sfu = 150.0\nf107a_sfu = 150.0\nap = 15.0\nepoch_utc = \"2025-03-01T10:00:00\"\n";
    for (extra, key, words) in [
        (
            format!("{base}f107_sfu = 150.0\nf107a_sfu = 150.0\nap = 15.0\n"),
            "environment.epoch_utc",
            "is required",
        ),
        (
            format!(
                "{base}{}",
                full.replace("f107_sfu = 150.0", "f107_sfu = 1500.0")
            ),
            "environment.f107_sfu",
            "[60, 400]",
        ),
        (
            format!(
                "{base}{}",
                full.replace("f107a_sfu = 150.0", "f107a_sfu = 20.0")
            ),
            "environment.f107a_sfu",
            "[60, 400]",
        ),
        (
            format!("{base}{}", full.replace("ap = 15.0", "ap = -1.0")),
            "environment.ap",
            "[0, 400]",
        ),
        (
            format!("{base}{}", full.replace("ap = 15.0\n", "")),
            "environment.ap",
            "is required",
        ),
        (
            format!(
                "{base}{}",
                full.replace("2025-03-01T10:00:00", "2025-13-01T10:00:00")
            ),
            "environment.epoch_utc",
            "YYYY-MM-DDTHH:MM:SS",
        ),
        (
            format!("{base}{full}density_scale = 2.0\n"),
            "environment.density_scale",
            "exponential",
        ),
        (
            "\n[environment]\natmosphere = \"exponential\"\nf107_sfu = 150.0\n".to_string(),
            "environment.f107_sfu",
            "nrlmsise00",
        ),
        (
            // a 6 km tether from a 105 km circular orbit reaches 99 km
            format!(
                "{base}{full}\n[initial_orbit]\nperigee_altitude_km = 105.0\napogee_altitude_km = 105.0\n"
            ),
            "environment.atmosphere",
            "above 100 km",
        ),
        (
            format!("{base}{full}msis_evaluation = \"cheap\"\n"),
            "msis_evaluation",
            "per_point",
        ),
    ] {
        let msg = short_case("tsit45", "280.0", &extra)
            .err()
            .unwrap_or_default();
        assert!(
            msg.contains(key) && msg.contains(words),
            "{extra:?}: {msg:?} does not name {key} with {words:?}"
        );
    }
    // the whole set is accepted
    assert!(short_case("tsit45", "280.0", &format!("{base}{full}")).is_ok());
}

#[test]
fn val_msis_against_the_table_at_280_and_400_km() {
    // Plausibility, no verdict: the mean of NRLMSISE-00 over 24 local times on the equator and at
    // 50 deg N (moderate weather, F10.7 = F10.7a = 150, Ap = 15, 2025 March 1) against Vallado's table
    // (a mean over activity). The table is no reference for the model; the ratio is stated. A bound of
    // a factor of 4 either way only catches a unit or wiring mistake (a kg/m^3 against g/cm^3 is 1000).
    let msis = Msis::new(
        SpaceWeather::MODERATE,
        (2025, 3, 1, 0, 0, 0.0),
        0.0,
        0.0,
        0.0,
        MsisEvaluation::PerPoint,
    )
    .unwrap();
    let table = Atmosphere::Exponential { scale: 1.0 };
    for h in [280e3, 400e3] {
        for lat in [0.0, 50.0] {
            let mut sum = 0.0;
            for k in 0..24 {
                // local time k h at 0 h UT: the longitude 15 k deg
                let lon = f64::to_radians(15.0 * k as f64);
                sum += msis.density_geodetic(0.0, f64::to_radians(lat), lon, h);
            }
            let mean = sum / 24.0;
            let ratio = mean / table.density(h);
            eprintln!(
                "{} km, lat {lat}: NRLMSISE-00 mean {mean:.3e} kg/m^3, table {:.3e}: ratio {ratio:.2}",
                h * 1e-3,
                table.density(h)
            );
            assert!((0.25..4.0).contains(&ratio), "{ratio}");
        }
    }
}

#[test]
fn val_msis_capsule_decay_ledger_and_frame() {
    // A capsule (C_d A / m = 0.02 m^2/kg) on a 130 x 300 km orbit at 51.6 deg under J2 and NRLMSISE-00
    // (moderate weather, epoch 2025-03-01T10:00:00) decays to the 120 km interface; E + W_drag stays at
    // its release value. Bound as in val_release (ledger_holds_with_j2_and_drag_over_the_decay): an
    // energy error of 100 rtol mu / r0 per revolution; the drag work must be far above it.
    use std::f64::consts::TAU;
    use tether_deploy::chain::environment::{J2_EARTH, R_EQ_EARTH};
    use tether_deploy::chain::release::{propagate, EndKind, FreeBody, Stop};
    let mu = 3.986_004_418e14;
    let (rp, ra) = (R_EQ_EARTH + 130e3, R_EQ_EARTH + 300e3);
    let (a, e) = ((rp + ra) / 2.0, (ra - rp) / (ra + rp));
    let nu: f64 = 170f64.to_radians();
    let p = a * (1.0 - e * e);
    let r = p / (1.0 + e * nu.cos());
    let s = (mu / p).sqrt();
    let r0 = [r * nu.cos(), r * nu.sin(), 0.0];
    let v0 = [-s * nu.sin(), s * (e + nu.cos()), 0.0];
    let msis = Msis::new(
        SpaceWeather::MODERATE,
        (2025, 3, 1, 10, 0, 0.0),
        51.6f64.to_radians(),
        1.0,
        0.5,
        MsisEvaluation::PerPoint,
    )
    .unwrap();
    let body = |m: Msis| FreeBody {
        mu,
        env: Environment {
            j2: J2_EARTH,
            atmosphere: Atmosphere::Nrlmsise00(m),
            ..Environment::OFF
        },
        cda: 0.2,
        mass: 10.0,
    };
    let period = TAU * (a * a * a / mu).sqrt();
    let stop = Stop {
        interface_altitude: 120e3,
        t_max: 200.0 * period,
        at_perigee: false,
    };
    let rtol = 1e-10;
    let f = propagate(&body(msis), &msis.frame, 0.0, r0, v0, &stop, rtol).unwrap();
    let revs = f.t_end / period;
    let tol = 100.0 * rtol * mu / (r0[0].hypot(r0[1])) * revs.max(1.0);
    eprintln!(
        "capsule: interface after {:.1} s ({revs:.2} revolutions, {} steps), W_drag {:.4e} J/kg, \
         ledger {:.3e} J/kg (tol {tol:.2e})",
        f.t_end, f.steps, f.w_drag, f.ledger_residual
    );
    assert_eq!(f.end, EndKind::Interface);
    assert!(f.ledger_residual < tol, "ledger {:e}", f.ledger_residual);
    assert!(f.w_drag > 1e3 * tol, "drag work {:e}", f.w_drag);
    // the flight's frame is put into the atmosphere (Environment::with_frame): an atmosphere built
    // with another frame flies the same flight, bit for bit
    let other = Msis {
        frame: EarthFrame {
            gmst0: msis.frame.gmst0 + 1.0,
            ..msis.frame
        },
        ..msis
    };
    let g = propagate(&body(other), &msis.frame, 0.0, r0, v0, &stop, rtol).unwrap();
    assert_eq!(f, g);
}
