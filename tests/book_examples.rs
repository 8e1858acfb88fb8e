//! The book's examples (`examples/book_*.rs`, walked through in `docs/src/`): each example's `report` is
//! the text its binary prints; these tests call the same function and check the numbers in it against
//! something independent of the path the example takes.

#[path = "../examples/book_custom_law.rs"]
mod book_custom_law;
#[path = "../examples/book_lagrange.rs"]
mod book_lagrange;
#[path = "../examples/book_librations.rs"]
mod book_librations;
#[path = "../examples/book_stability.rs"]
mod book_stability;

use tether_deploy::control::laws::Relay27;
use tether_deploy::control::program::{NominalProgram, ProgramSpec, StopCondition};
use tether_deploy::design::stability::{
    inplane_polynomial, polynomial_roots, EndStateLaw, VeInLaw,
};
use tether_deploy::nominal::{NominalModel, NominalState};

fn args(s: &[&str]) -> Vec<String> {
    s.iter().map(|a| a.to_string()).collect()
}

/// The number that follows `key` in `text` (up to the next space, comma or parenthesis).
fn number_after(text: &str, key: &str) -> f64 {
    let i = text
        .find(key)
        .unwrap_or_else(|| panic!("`{key}` not in:\n{text}"))
        + key.len();
    let rest = text[i..].trim_start();
    let end = rest.find([' ', ',', ')', '\n']).unwrap_or(rest.len());
    rest[..end]
        .parse()
        .unwrap_or_else(|e| panic!("`{key}` followed by `{}`: {e}", &rest[..end]))
}

/// All numbers that follow `key`, in order.
fn numbers_after(text: &str, key: &str) -> Vec<f64> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find(key) {
        out.push(number_after(rest, key));
        rest = &rest[i + key.len()..];
    }
    out
}

#[test]
fn book_lagrange_closed_form_equals_the_ad_lagrange_equations() {
    let text = book_lagrange::report(&[]).unwrap();
    let worst = number_after(&text, "max relative difference");
    // the two routes share only T and Pi; round-off amplified by the cancellations of the AD route (the
    // full positions) measures 9e-11; a wrong term (any printed erratum) gives more than 1e-3
    assert!(worst < 1e-9, "{text}");
    assert!(text.contains("36 states"), "{text}");
    // the coefficients at 30 km from their closed forms (19): v_e = (20 - 6)(10 + 3)/30, M_e = 14 * 16 / 30,
    // J_e / L^2 = (12*20*10 - 8*6*10 + 4*6*20 - 3*36)/(12*30)
    let (m_e, v_e, j_e) = (
        14.0 * 16.0 / 30.0,
        14.0 * 13.0 / 30.0,
        (2400.0 - 480.0 + 480.0 - 108.0) / 360.0,
    );
    // printed to 6 decimals
    assert!((number_after(&text, "M_e =") - m_e).abs() < 1e-6, "{text}");
    assert!((number_after(&text, "v_e =") - v_e).abs() < 1e-6, "{text}");
    assert!(
        (number_after(&text, "J_e / L^2 =") - j_e).abs() < 1e-6,
        "{text}"
    );
}

#[test]
fn book_lagrange_weightless_tether_is_the_dumbbell() {
    let text = book_lagrange::report(&args(&["--rho", "0"])).unwrap();
    for key in ["M_e =", "v_e =", "J_e / L^2 ="] {
        // m1^0 m2 / M = 200 / 30, printed to 6 decimals
        assert!(
            (number_after(&text, key) - 200.0 / 30.0).abs() < 1e-6,
            "{key}: {text}"
        );
    }
    assert_eq!(number_after(&text, "R_e ="), 0.0, "{text}");
    // the model's accelerations against the dumbbell formulas, both printed to 10 significant digits:
    // equal up to the rounding of the print (the formulas are the same algebra rearranged)
    for key in ["L'' =", "theta'' ="] {
        let v = number_after(&text, key);
        let line = text.lines().find(|l| l.contains(key)).unwrap();
        let dumbbell = number_after(line, "dumbbell formula");
        assert!((v - dumbbell).abs() <= 1e-9 * dumbbell.abs(), "{line}");
    }
    // and with the weighted tether they differ (the book's point): more than 10 % in L''
    let weighted = book_lagrange::report(&[]).unwrap();
    let line = weighted.lines().find(|l| l.contains("L'' =")).unwrap();
    let (v, d) = (
        number_after(line, "L'' ="),
        number_after(line, "dumbbell formula"),
    );
    assert!((v - d).abs() > 0.1 * d.abs(), "{line}");
}

#[test]
fn book_librations_are_sqrt3_and_2_omega_for_every_system() {
    let text = book_librations::report().unwrap();
    let rows: Vec<&str> = text
        .lines()
        .skip(1)
        .filter(|l| !l.starts_with("sqrt"))
        .collect();
    assert_eq!(rows.len(), 4, "{text}");
    for row in rows {
        let v: Vec<f64> = row.split_whitespace().map(|x| x.parse().unwrap()).collect();
        // central differences with h = 1e-5: truncation O(h^2) ~ 1e-10 relative, round-off ~ 1e-11;
        // printed to 9 decimals
        assert!((v[5] - 3f64.sqrt()).abs() < 1e-8, "{row}");
        assert!((v[6] - 2.0).abs() < 1e-8, "{row}");
    }
}

#[test]
fn book_stability_a_star_is_sigma_and_b_star_is_a_double_root() {
    let text = book_stability::report(&args(&["--a", "5"])).unwrap();
    let a_stars = numbers_after(&text, "\n  a* =");
    let b_stars = numbers_after(&text, "b*(a = 5) =");
    assert_eq!((a_stars.len(), b_stars.len()), (2, 2), "{text}");
    // as printed a* = 3 exactly (ERRATA E11); frozen a* = 3 (1 + L v_e'/v_e) with
    // v_e' = rho (m1^0/2 - m2 - rho L)/M = 2e-4 (10 - 10 - 6)/30 and v_e = 14 * 13 / 30 at 30 km;
    // bisection to 1e-10 relative, printed to 9 decimals
    let sigma = 3.0 * (1.0 + 30e3 * (2e-4 * -6.0 / 30.0) / (14.0 * 13.0 / 30.0));
    assert!((a_stars[0] - 3.0).abs() < 1e-8, "{text}");
    assert!((a_stars[1] - sigma).abs() < 1e-8, "{text}");
    // b* from the AD Jacobian's eigenvalues; independently, the closed-form quartic must have no real
    // root just below b* and two just above (a double real root at b*): 1e-6 is 1000 times the bisection
    // tolerance and far below the distance to any other transition
    let model = NominalModel::paper();
    for (ve, b_star) in [
        (VeInLaw::Variable, b_stars[0]),
        (VeInLaw::FrozenAtEnd, b_stars[1]),
    ] {
        let real_roots = |b: f64| {
            let law = EndStateLaw::new(&model, 5.0, b, 30e3, ve).unwrap();
            polynomial_roots(&inplane_polynomial(&model, &law))
                .iter()
                .filter(|z| z.im.abs() <= 1e-9 && z.re < 0.0)
                .count()
        };
        assert_eq!(real_roots(b_star * (1.0 - 1e-6)), 0, "{ve:?}: {text}");
        assert_eq!(real_roots(b_star * (1.0 + 1e-6)), 2, "{ve:?}: {text}");
    }
    // the quartic against the 6x6 eigenvalues: both well-conditioned, round-off ~1e-15
    for d in numbers_after(&text, "max distance") {
        assert!(d < 1e-10, "{text}");
    }
}

#[test]
fn book_custom_law_first_phase_is_the_relay_programs_and_its_energy_balance_closes() {
    let text = book_custom_law::report(&[]).unwrap();
    // for constant F the balance dh/dt = -F L' is exact; what is left is the integration error at
    // rtol 1e-10 (measured 3e-12 of the energy scale)
    assert!(number_after(&text, "- h(t0) =").abs() < 1e-9, "{text}");
    // independent path: the relay law (27) of the paper is the same constant F_min = 0.02 N until
    // t_n = 4730 s, so its slowest release in the first phase must be the constant law's
    let model = NominalModel::paper();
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
        t_max: 4000.0,
        rtol: 1e-10,
    };
    let relay = Relay27::new(0.02, 0.434, 4730.0).unwrap();
    let program = NominalProgram::build(&model, &relay, &s0, &spec).unwrap();
    let (v_min, _, _, _) = program.extremes();
    let printed = number_after(&text, "slowest release V =");
    // printed to 4 decimals; the minima are over the knots of two differently stepped runs, which sit
    // within a step of the true minimum where V' = 0 (the difference is second order in the step)
    assert!((printed - v_min).abs() < 1e-4, "relay {v_min}: {text}");
    // +10 % reverses the release (validation/NOMINAL.md, section 4: F_min + 10 % stalls the relay)
    let text = book_custom_law::report(&args(&["--force", "0.022"])).unwrap();
    assert!(number_after(&text, "slowest release V =") < 0.0, "{text}");
    // bad input is an error, not a panic
    assert!(book_custom_law::report(&args(&["--force", "-1"])).is_err());
}
