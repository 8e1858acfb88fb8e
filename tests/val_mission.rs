//! Multi-phase missions (`chain::mission`, `scenario::mission`) and the release (`app::mission`): the first
//! phase is the chain scenario's own run bit for bit; a hold holds; end events land on their values; the
//! energy ledger closes over all phases with J2 and drag; the relay designed from rest stops at its
//! length; the lead-angle design hits its angle; the sweep reproduces the mission's own release bit for
//! bit; bad phases are refused naming the key. None of the parameter sets is a paper case or the
//! YES2-class case.

mod common;

use tether_deploy::app::mission::{cut_tether, release_capsule, release_sweep};
use tether_deploy::chain::mission::sample_angle;
use tether_deploy::chain::simulate::MechanismMode;
use tether_deploy::design::relay::RelayProblem;
use tether_deploy::nominal::NominalState;
use tether_deploy::scenario::Scenario;

use common::small_mission as mission_text;

const PHASES: &str = r#"
[[phase]]
name = "hold"
law = "hold"
holding_force_N = 5.0
duration_s = 600.0
t_max_s = 600.0
[[phase]]
name = "relay"
law = "relay27"
F_min_N = 0.01
F_max_N = 1.0
L_end_km = 5.0
t_max_s = 30000.0
[[phase]]
name = "swing"
law = "hold"
holding_force_N = 10.0
end_angle_deg = 0.0
t_max_s = 8000.0
"#;

fn load(text: &str) -> Scenario {
    Scenario::parse("test_mission.toml", text).unwrap()
}

/// The first phase of a mission is the chain scenario's own run, sample for sample: the mission flies
/// it through the same leg function with the same settings (the same n_final when the later phases do
/// not go longer).
#[test]
fn first_phase_is_the_chain_run_bit_for_bit() {
    let hold = r#"
[[phase]]
name = "hold"
law = "hold"
holding_force_N = 5.0
duration_s = 300.0
t_max_s = 300.0
"#;
    let m = load(&mission_text("mission", hold, "")).mission().unwrap();
    let mr = m.mission.fly(|_| {}).unwrap();
    let c = load(&mission_text("chain", "", "")).chain().unwrap();
    let (_, run) = c.case.run(|_, _| {}).unwrap();
    let (a, b) = mr.phases[0].samples;
    assert_eq!(a, 0);
    assert_eq!(b, run.samples.len());
    assert!(mr.run.samples[..b] == run.samples[..], "samples differ");
    assert_eq!(mr.phases[0].max_errors, run.step_extremes);
}

/// A hold with the brake's force above the tension: once locked, the length does not move and the rate
/// is exactly zero at every sample (the mechanism's Locked mode integrates V_l' = 0); the energy ledger
/// still closes.
#[test]
fn hold_keeps_length_and_rate_and_events_land_on_their_values() {
    let m = load(&mission_text("mission", PHASES, ""))
        .mission()
        .unwrap();
    let mr = m.mission.fly(|_| {}).unwrap();
    assert_eq!(mr.phases.len(), 4);
    let (a, b) = mr.phases[1].samples;
    let locked: Vec<_> = mr.run.samples[a..b]
        .iter()
        .skip_while(|s| s.mode != MechanismMode::Locked)
        .collect();
    assert!(
        locked.len() > 50,
        "the hold locks early: {} samples",
        locked.len()
    );
    for s in &locked {
        assert_eq!(s.v_l, 0.0);
        assert_eq!(s.l, locked[0].l);
    }
    // the swing ends where theta crosses 0: the event is located on the dense output to the solver's
    // root tolerance; |theta'| ~ 1e-3 rad/s and a located time within 1e-6 s give < 1e-8 rad
    let last = mr.run.samples.last().unwrap();
    let theta = sample_angle(last);
    assert!(theta.abs() < 1e-6, "theta at the swing's end {theta:e} rad");
    assert!(mr.phases[3].by_event);
    // the relay phase's program: designed from rest, stops at 5 km (BVP to 1e-6 m); the chain ends
    // within 1 % of it
    let relay = &mr.phases[2];
    let l_relay = mr.run.samples[relay.samples.1 - 1].l;
    assert!(
        (l_relay - 5000.0).abs() < 50.0,
        "relay phase ends at l = {l_relay} m"
    );
    // the ledger over all phases: E + W_brake + W_rest - W_insert constant to the chain's tolerance
    // (rtol 1e-8 on energies of ~1e9 J scale: 10 J would be the tolerance's own size; measured far below)
    let first = &mr.run.samples[0];
    let worst = mr
        .run
        .samples
        .iter()
        .map(|s| (s.energy + s.w_brake + s.w_rest + s.w_drag - s.w_insert - first.energy).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-2, "energy balance residual {worst} J");
    eprintln!(
        "hold/events: theta_end = {theta:e} rad, relay end l = {l_relay} m, residual {worst:e} J"
    );
}

/// With J2 and drag on an elliptic inclined orbit the ledger E + W_brake + W_rest + W_drag - W_insert
/// closes over all four phases to 1e-4 of the drag work (the bound of `val_environment`'s chain test:
/// the drag work is booked, not lost); without W_drag it would miss by the drag work itself.
#[test]
fn energy_ledger_closes_over_the_mission_with_j2_and_drag() {
    let env = r#"
[environment]
J2 = 1.08262668e-3
atmosphere = "exponential"
density_scale = 50.0
tether_diameter_mm = 0.5
body1_CdA_per_m_m2_per_kg = 0.01
body2_CdA_per_m_m2_per_kg = 0.02
[initial_orbit]
perigee_altitude_km = 700.0
apogee_altitude_km = 900.0
inclination_deg = 51.6
true_anomaly_deg = 30.0
"#;
    let m = load(&mission_text("mission", PHASES, env))
        .mission()
        .unwrap();
    let mr = m.mission.fly(|_| {}).unwrap();
    let first = &mr.run.samples[0];
    let last = mr.run.samples.last().unwrap();
    let worst = mr
        .run
        .samples
        .iter()
        .map(|s| (s.energy + s.w_brake + s.w_rest + s.w_drag - s.w_insert - first.energy).abs())
        .fold(0.0, f64::max);
    assert!(last.w_drag > 0.0);
    assert!(
        worst < 1e-4 * last.w_drag,
        "residual {worst} J against W_drag {} J",
        last.w_drag
    );
    eprintln!(
        "ledger with J2 and drag: residual {worst:e} J, W_drag {:e} J",
        last.w_drag
    );
}

/// The relay boundary-value problem from rest (a hold, L' = 0) at any start time: the program stops with
/// L' = 0 at L_end (to the problem's 1e-6 m); the lead-angle design then solves F_min so that it stops at
/// a chosen angle between those at the two ends of the F_min range (to 1e-6 rad).
#[test]
fn relay_from_rest_and_the_lead_angle_design() {
    let sc = load(&mission_text("mission", PHASES, ""))
        .nominal()
        .unwrap();
    let model = sc.deployment.model;
    let start = NominalState {
        l: 2000.0,
        l_dot: 0.0,
        theta: 0.02,
        theta_dot: 0.0,
        beta: 0.0,
        beta_dot: 0.0,
    };
    let p =
        RelayProblem::from_state(model, start, 12_345.0, 0.01, 5000.0, 60_000.0, 1e-10).unwrap();
    let sol = p.solve_t_n(1.0).unwrap();
    assert!((sol.end.l_end - 5000.0).abs() < 1e-6, "{:?}", sol.end);
    assert!(sol.end.stopped && sol.end.t_n > 12_345.0);
    let lo = p.solve_t_n(1.0).unwrap().end.theta_end;
    let hi = RelayProblem {
        f_min: 0.03,
        ..p.clone()
    }
    .solve_t_n(1.0)
    .unwrap()
    .end
    .theta_end;
    // the angle at the stop moves with F_min (not monotone in general: no direction is asserted)
    assert!(
        (hi - lo).abs() > 1e-3,
        "theta at the stop {lo} (F_min 0.01 N) vs {hi} (0.03 N)"
    );
    let target = 0.5 * (lo + hi);
    let (p2, sol2) = p.solve_f_min_for_angle(1.0, target, 0.01, 0.03).unwrap();
    assert!((sol2.end.theta_end - target).abs() <= 1e-6);
    assert!((sol2.end.l_end - 5000.0).abs() < 1e-6);
    assert!(p2.f_min > 0.01 && p2.f_min < 0.03);
    eprintln!(
        "relay from rest: t_n = {} s; theta at stop {:.3} deg (F_min 0.01) .. {:.3} deg (0.03); F_min for {:.3} deg: {} N",
        sol.end.t_n,
        lo.to_degrees(),
        hi.to_degrees(),
        target.to_degrees(),
        p2.f_min
    );
}

/// The sweep flies the last phase again from its saved start: released at the mission's own release
/// angle it reproduces the mission's release bit for bit (the same leg from the same state).
#[test]
fn sweep_at_the_release_angle_reproduces_the_release() {
    let rel = r#"
[release]
mass_kg = 3.0
CdA_m2 = 0.1
interface_altitude_km = 120.0
t_max_s = 20000.0
epoch_utc = "2030-03-20T12:00:00"
sweep_angles_deg = [0.0]
"#;
    let text = mission_text("mission", PHASES, "") + rel;
    let ms = load(&text).mission().unwrap();
    let mr = ms.mission.fly(|_| {}).unwrap();
    let rs = ms.release.as_ref().unwrap();
    let from = mr.phases.last().unwrap().samples.0;
    let r = release_capsule(&ms.mission.first.spec, &mr.run, from, rs).unwrap();
    let sweep = release_sweep(&ms, &mr, rs).unwrap();
    assert_eq!(sweep.len(), 1);
    let s = &sweep[0].release;
    assert_eq!(s.t, r.t);
    assert_eq!(s.dv_cm, r.dv_cm);
    assert_eq!(s.flight.r_end, r.flight.r_end);
    // the capsule hanging below the centre of mass moves slower than it: dv along-track < 0
    assert!(r.dv_cm[1] < 0.0);
}

/// The tether cut of `[release.tether_cut]` from a flown mission. Cut at the deployer (the default)
/// the piece keeps every formed section: (n - 2) segments of 500 m, with their masses. Cut in the last
/// link with nothing kept and the capsule's mass and C_d A, the piece is the capsule alone and flies
/// as `release_capsule`'s free body from the same state (`chain::tether_flight` against
/// `chain::release`: other coordinates, another code): the flight ends at the first perigee (the
/// release at 800 km misses the interface), where the radius is stationary, so the end radii agree to
/// the global error, 100 rtol r at rtol 1e-10 (0.7 m), and the end times to that error over the
/// radial speed's rate there (measured 3e-6 s; bound 1 s, as the perigee time is a root of
/// r . v whose rate e mu / r_p is small for the nearly circular orbit).
#[test]
fn tether_cut_keeps_the_formed_tether_and_of_nothing_flies_as_the_capsule() {
    let rel = |cut: &str| {
        format!(
            r#"
[release]
mass_kg = 3.0
CdA_m2 = 0.1
interface_altitude_km = 120.0
t_max_s = 20000.0
epoch_utc = "2030-03-20T12:00:00"
[release.tether_cut]
{cut}
"#
        )
    };
    let text = mission_text("mission", PHASES, "") + &rel("CdA_m2 = 0.2");
    let ms = load(&text).mission().unwrap();
    let mr = ms.mission.fly(|_| {}).unwrap();
    let rs = ms.release.as_ref().unwrap();
    let spec = &ms.mission.first.spec;
    let whole = cut_tether(spec, &mr, rs, rs.tether_cut.as_ref().unwrap()).unwrap();
    let n = mr.end.chain.n();
    assert_eq!(whole.points, (n, 1));
    assert_eq!(whole.kept, 500.0 * (n - 2) as f64);
    assert_eq!(whole.body_mass, 8.0 - 3.0);
    let m_formed: f64 = mr.end.chain.masses[1..n - 1].iter().sum();
    assert_eq!(whole.tether_mass, m_formed);
    assert!(whole.flight.ledger_residual < 1e-6 * whole.flight.energy0.abs());
    let text = mission_text("mission", PHASES, "")
        + &rel("kept_km = 0.0\nbody_mass_kg = 3.0\nCdA_m2 = 0.1\nrtol = 1e-10");
    let ms = load(&text).mission().unwrap();
    let rs = ms.release.as_ref().unwrap();
    let alone = cut_tether(spec, &mr, rs, rs.tether_cut.as_ref().unwrap()).unwrap();
    assert_eq!(alone.points, (n, n - 1));
    let from = mr.phases.last().unwrap().samples.0;
    let cap = release_capsule(spec, &mr.run, from, rs).unwrap();
    let radius = |r: [f64; 3]| (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
    let dr = (radius(alone.flight.body_end.0) - radius(cap.flight.r_end)).abs();
    let dt = (alone.flight.t_end - cap.flight.t_end).abs();
    println!("of nothing: end radius differs by {dr:.3e} m, end time by {dt:.3e} s");
    assert_eq!(alone.flight.end, cap.flight.end);
    assert!(dr < 100.0 * 1e-10 * radius(cap.flight.r_end), "{dr}");
    assert!(dt < 1.0, "{dt}");
}

/// Bad `[release.tether_cut]` keys are refused naming the key as written, with its unit and range: a
/// negative kept length, an end body heavier than body 2, a default end body of no mass (the capsule
/// is all of body 2), a misspelt key.
#[test]
fn bad_tether_cut_keys_are_refused() {
    let case = |mass: f64, cut: &str| -> String {
        let rel = format!(
            "[release]\nmass_kg = {mass}\nCdA_m2 = 0.1\nt_max_s = 1000.0\nepoch_utc = \"2030-03-20T12:00:00\"\n[release.tether_cut]\n{cut}\n"
        );
        match load(&(mission_text("mission", PHASES, "") + &rel)).mission() {
            Err(e) => e.to_string(),
            Ok(_) => "accepted".to_string(),
        }
    };
    let neg = case(3.0, "kept_km = -1.0\nCdA_m2 = 0.1");
    assert!(neg.contains("release.tether_cut.kept_km"), "{neg}");
    let heavy = case(3.0, "body_mass_kg = 9.0\nCdA_m2 = 0.1");
    assert!(heavy.contains("release.tether_cut.body_mass_kg"), "{heavy}");
    let none = case(8.0, "CdA_m2 = 0.1");
    assert!(
        none.contains("body_mass_kg") && none.contains("give body_mass_kg"),
        "{none}"
    );
    let typo = match Scenario::parse(
        "m.toml",
        &(mission_text("mission", PHASES, "")
            + "[release]\nmass_kg = 3.0\nCdA_m2 = 0.1\nt_max_s = 1000.0\nepoch_utc = \"2030-03-20T12:00:00\"\n[release.tether_cut]\nCdA = 0.1\n"),
    ) {
        Err(e) => e.to_string(),
        Ok(_) => "accepted".to_string(),
    };
    assert!(typo.contains("CdA"), "{typo}");
}

/// Bad phases: a key of another law, two ends, a missing end, a missing key, a relay without F_min,
/// [[phase]] outside a mission, an end never reached — each an error naming the key or the phase.
#[test]
fn bad_phases_are_refused_naming_the_key() {
    let case = |phases: &str| -> String {
        match Scenario::parse("m.toml", &mission_text("mission", phases, "")) {
            Err(e) => e.to_string(),
            Ok(sc) => match sc.mission() {
                Err(e) => e.to_string(),
                Ok(ms) => match ms.mission.fly(|_| {}) {
                    Err(e) => e.to_string(),
                    Ok(_) => "accepted".to_string(),
                },
            },
        }
    };
    let m = case("[[phase]]\nname = \"h\"\nlaw = \"hold\"\nholding_force_N = 5.0\nF_N = 1.0\nduration_s = 10.0\nt_max_s = 10.0\n");
    assert!(
        m.contains("phase[0].F_N") && m.contains("does not apply"),
        "{m}"
    );
    let m = case("[[phase]]\nname = \"h\"\nlaw = \"hold\"\nholding_force_N = 5.0\nduration_s = 10.0\nend_angle_deg = 3.0\nt_max_s = 10.0\n");
    assert!(
        m.contains("phase[0].end_angle_deg") && m.contains("one end"),
        "{m}"
    );
    let m =
        case("[[phase]]\nname = \"h\"\nlaw = \"hold\"\nholding_force_N = 5.0\nt_max_s = 10.0\n");
    assert!(
        m.contains("phase[0].duration_s") && m.contains("needs its end"),
        "{m}"
    );
    let m = case("[[phase]]\nname = \"r\"\nlaw = \"relay27\"\nF_max_N = 1.0\nL_end_km = 4.0\nt_max_s = 100.0\n");
    assert!(
        m.contains("phase[0].F_min_N") && m.contains("required"),
        "{m}"
    );
    let m = case("[[phase]]\nname = \"h\"\nlaw = \"holdd\"\nt_max_s = 10.0\n");
    assert!(m.contains("phase") && m.contains("holdd"), "{m}");
    // an angle the hold never reaches within t_max: the error names the phase and what theta did
    let m = case("[[phase]]\nname = \"short swing\"\nlaw = \"hold\"\nholding_force_N = 5.0\nend_angle_deg = 60.0\nt_max_s = 200.0\n");
    assert!(
        m.contains("phase 1 (short swing)") && m.contains("theta went from"),
        "{m}"
    );
    let chain_with_phase = mission_text("chain", "[[phase]]\nname = \"h\"\nlaw = \"hold\"\nholding_force_N = 5.0\nduration_s = 10.0\nt_max_s = 10.0\n", "");
    let m = Scenario::parse("c.toml", &chain_with_phase)
        .err()
        .unwrap()
        .to_string();
    assert!(m.contains("[[phase]]") && m.contains("\"mission\""), "{m}");
    let ms = load(&mission_text("mission", "", ""));
    let m = ms.mission().err().unwrap().to_string();
    assert!(m.contains("at least one [[phase]]"), "{m}");
}

/// NRLMSISE-00 in a mission: `[environment] epoch_utc` and `[release] epoch_utc` are both the epoch of
/// t = 0, so a mission whose two differ is refused naming the release's key; with the same instant the
/// chain's environment (which the capsule's flight takes, `release_capsule`) is NRLMSISE-00; an
/// interface below 100 km is refused (the crate's model is checked from 100 km up).
#[cfg(feature = "nrlmsise00")]
#[test]
fn nrlmsise00_mission_epochs_agree_and_the_capsule_takes_the_air() {
    use tether_deploy::chain::environment::Atmosphere;
    let env = "[environment]\natmosphere = \"nrlmsise00\"\nf107_sfu = 120.0\nf107a_sfu = 130.0\nap = 8.0\n\
               epoch_utc = \"2030-03-20T12:00:00\"\ntether_diameter_mm = 0.5\n";
    let rel = |epoch: &str, interface: f64| {
        format!(
            "\n[release]\nmass_kg = 3.0\nCdA_m2 = 0.1\ninterface_altitude_km = {interface}\nt_max_s = \
             20000.0\nepoch_utc = \"{epoch}\"\n"
        )
    };
    let err = |text: String| match load(&text).mission() {
        Ok(_) => "accepted".to_string(),
        Err(e) => e.to_string(),
    };
    let m = err(mission_text("mission", PHASES, env) + &rel("2030-03-20T12:00:01", 120.0));
    assert!(
        m.contains("release.epoch_utc") && m.contains("environment.epoch_utc"),
        "{m}"
    );
    let m = err(mission_text("mission", PHASES, env) + &rel("2030-03-20T12:00:00", 80.0));
    assert!(
        m.contains("release.interface_altitude_km") && m.contains("100"),
        "{m}"
    );
    let ms = load(&(mission_text("mission", PHASES, env) + &rel("2030-03-20T12:00:00", 120.0)))
        .mission()
        .unwrap();
    match ms.mission.first.spec.params.env.atmosphere {
        Atmosphere::Nrlmsise00(m) => {
            assert_eq!(
                (m.weather.f107, m.weather.f107a, m.weather.ap),
                (120.0, 130.0, 8.0)
            );
            assert_eq!(
                (m.epoch.year, m.epoch.day_of_year, m.epoch.ut_seconds),
                (2030, 79, 43_200.0)
            );
        }
        other => panic!("{other:?}"),
    }
}
