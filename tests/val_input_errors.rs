//! Bad input is rejected with an error that names the field, the value and the allowed range; no panic.

use tether_deploy::nominal::{tolerances, NominalModel, NominalState};
use tether_deploy::params::{Earth, Orbit, ParamError, SystemParams};
use tether_deploy::solver::{Control, Events, Settings, Tolerances};

fn assert_names(err: ParamError, field: &str, value_text: &str) {
    let msg = err.to_string();
    assert_eq!(err.field, field);
    assert!(msg.contains(field), "message lacks field name: {msg}");
    assert!(
        msg.contains(value_text),
        "message lacks value {value_text}: {msg}"
    );
    assert!(
        msg.contains('>') || msg.contains('<') || msg.contains("finite"),
        "message lacks range: {msg}"
    );
}

#[test]
fn val_input_system_parameters() {
    assert_names(
        SystemParams::new(0.0, 10.0, 0.2e-3).unwrap_err(),
        "m1_0",
        "0",
    );
    assert_names(
        SystemParams::new(-5.0, 10.0, 0.2e-3).unwrap_err(),
        "m1_0",
        "-5",
    );
    assert_names(
        SystemParams::new(20.0, -1.0, 0.2e-3).unwrap_err(),
        "m2",
        "-1",
    );
    assert_names(
        SystemParams::new(20.0, 10.0, -0.1).unwrap_err(),
        "rho",
        "-0.1",
    );
    assert_names(
        SystemParams::new(f64::NAN, 10.0, 0.2e-3).unwrap_err(),
        "m1_0",
        "nan",
    );
    assert_names(
        SystemParams::new(20.0, f64::INFINITY, 0.2e-3).unwrap_err(),
        "m2",
        "inf",
    );
}

#[test]
fn val_input_tether_heavier_than_mass_on_board() {
    let sys = SystemParams::new(20.0, 10.0, 0.2e-3).unwrap();
    // 100 km of 0.2 kg/km weighs 20 kg: all of body 1.
    let err = sys.check_length("L_end", 100e3).unwrap_err();
    assert_names(err.clone(), "L_end", "100000");
    assert!(err.to_string().contains("mass on board"));
    assert!(sys.check_length("L_end", 99e3).is_ok());
}

#[test]
fn val_input_earth_and_orbit() {
    assert_names(
        Orbit::circular(Earth::default(), 0.0).unwrap_err(),
        "altitude",
        "0",
    );
    assert_names(
        Orbit::circular(Earth::default(), -300e3).unwrap_err(),
        "altitude",
        "-300000",
    );
    assert_names(Earth::new(0.0, 6371e3).unwrap_err(), "mu", "0");
    assert_names(
        Earth::new(3.986e14, f64::NAN).unwrap_err(),
        "r_earth",
        "nan",
    );
}

#[test]
fn val_input_initial_state_and_solver_settings() {
    let model = NominalModel::paper();
    let ok = NominalState {
        l: 1.0,
        l_dot: 2.5,
        theta: 0.0,
        theta_dot: 0.0,
        beta: 0.0,
        beta_dot: 0.0,
    };
    let run = |s: NominalState, settings: Settings| {
        model.integrate(
            &s,
            (0.0, 100.0),
            &settings,
            |_, _| 0.0,
            Events::none(),
            |_| Control::Continue,
        )
    };
    let e = run(
        NominalState { l: 0.0, ..ok },
        Settings::new(tolerances(1e-8)),
    )
    .unwrap_err();
    assert!(e.to_string().contains("`L` = 0"), "{e}");
    let e = run(
        NominalState {
            theta_dot: f64::NAN,
            ..ok
        },
        Settings::new(tolerances(1e-8)),
    )
    .unwrap_err();
    assert!(e.to_string().contains("theta_dot"), "{e}");
    let e = run(
        NominalState { l: 2e5, ..ok },
        Settings::new(tolerances(1e-8)),
    )
    .unwrap_err();
    assert!(e.to_string().contains("mass on board"), "{e}");
    let e = run(ok, Settings::new(Tolerances::new(2.0, 1e-6))).unwrap_err();
    assert!(e.to_string().contains("rtol"), "{e}");
    let e = run(ok, Settings::new(Tolerances::new(1e-8, -1.0))).unwrap_err();
    assert!(e.to_string().contains("atol"), "{e}");
}

#[test]
fn val_input_domain_exit_is_an_error_with_context() {
    // No tension at all: the tidal force deploys the whole tether on board; the integration must end
    // with an error that gives the time and the state, not a panic or a silent NaN.
    let model = NominalModel::new(SystemParams::new(2.0, 10.0, 1e-3).unwrap(), Orbit::paper());
    let s = NominalState {
        l: 10.0,
        l_dot: 5.0,
        theta: 0.0,
        theta_dot: 0.0,
        beta: 0.0,
        beta_dot: 0.0,
    };
    let e = model
        .integrate(
            &s,
            (0.0, 1e6),
            &Settings::new(tolerances(1e-8)),
            |_, _| 0.0,
            Events::none(),
            |_| Control::Continue,
        )
        .unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("t = "), "{msg}");
    // the state at the failure, by name and unit
    for part in ["L = ", "L' = ", "theta = ", "beta = "] {
        assert!(msg.contains(part), "lacks {part:?}: {msg}");
    }
}

#[test]
fn val_input_non_numeric_values_are_named_as_written() {
    // a key whose value is a name (a kind) is shown as written, never as "= nan"
    let e = ParamError::choice(
        "stop.kind",
        "time",
        "tuning needs kind = \"length_and_rate\"",
    );
    assert_eq!(
        e.to_string(),
        "invalid parameter `stop.kind` = \"time\": tuning needs kind = \"length_and_rate\""
    );
    assert!(e.value.is_nan() && e.written.as_deref() == Some("time"));
    // a number is still shown as a number, nan included (as TOML writes it)
    assert!(ParamError::new("m2", f64::NAN, "must be finite")
        .to_string()
        .contains("= nan"));
}
