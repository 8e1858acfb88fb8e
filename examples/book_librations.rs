//! The book's chapter "Librations and stability": the small-oscillation frequencies of a tether of fixed
//! length about the local vertical, from the closed form (20)-(22) itself (central differences of the
//! accelerations at the equilibrium), for the paper's system and for systems that are not the paper's.
//!
//! ```sh
//! cargo run --release --example book_librations
//! ```
//!
//! At the equilibrium theta = beta = 0 with all rates zero and the equilibrium tension
//! F_n = 3 v_e Omega^2 L, the linearised angle equations are theta'' = -3 Omega^2 theta and
//! beta'' = -4 Omega^2 beta: the in-plane libration sqrt(3) Omega and the out-of-plane 2 Omega, whatever the
//! masses, the tether's density, its length and the altitude.

use std::error::Error;
use tether_deploy::nominal::coefficients::v_e;
use tether_deploy::nominal::NominalModel;
use tether_deploy::params::{Earth, Orbit, SystemParams};

/// The frequencies (in units of Omega) of the in-plane and out-of-plane librations at length `l` (m):
/// sqrt(-d theta''/d theta) and sqrt(-d beta''/d beta) at the equilibrium, by central differences with
/// step `h` rad (truncation O(h^2)).
pub fn libration_frequencies(model: &NominalModel, l: f64, h: f64) -> (f64, f64) {
    let om = model.orbit.omega();
    let f_eq = 3.0 * v_e(&model.sys, l) * om * om * l;
    let acc = |th: f64, be: f64| model.accelerations(&[l, 0.0, th, 0.0, be, 0.0], f_eq);
    let d_th = (acc(h, 0.0)[1] - acc(-h, 0.0)[1]) / (2.0 * h);
    let d_be = (acc(0.0, h)[2] - acc(0.0, -h)[2]) / (2.0 * h);
    ((-d_th).sqrt() / om, (-d_be).sqrt() / om)
}

/// The report the example prints (the test in `tests/book_examples.rs` reads the same text).
pub fn report() -> Result<String, Box<dyn Error>> {
    let earth = Earth::new(Earth::DEFAULT_MU, Earth::DEFAULT_RADIUS)?;
    // (m1^0 kg, m2 kg, rho kg/km, H km, L km): the paper's system, a heavy tether, a massive base, low orbit
    let cases = [
        (20.0, 10.0, 0.2, 1000.0, 30.0),
        (20.0, 10.0, 0.5, 1000.0, 20.0),
        (500.0, 5.0, 0.1, 400.0, 10.0),
        (12.0, 3.0, 0.05, 2000.0, 1.0),
    ];
    let mut out = String::from(
        "m1^0 kg   m2 kg  rho kg/km  H km    L km   in-plane / Omega  out-of-plane / Omega\n",
    );
    for (m1, m2, rho, h_km, l_km) in cases {
        let model = NominalModel::new(
            SystemParams::new(m1, m2, rho * 1e-3)?,
            Orbit::circular(earth, h_km * 1e3)?,
        );
        let (w_th, w_be) = libration_frequencies(&model, l_km * 1e3, 1e-5);
        out += &format!(
            "{m1:7.1} {m2:7.1} {rho:9.2} {h_km:6.0} {l_km:7.1}   {w_th:16.9} {w_be:20.9}\n"
        );
    }
    out += &format!(
        "sqrt(3) = {:.9}; the out-of-plane value is 2 (beta'' = -4 Omega^2 beta)\n",
        3f64.sqrt()
    );
    Ok(out)
}

#[allow(dead_code)] // the test includes this file as a module and calls `report`
fn main() {
    match report() {
        Ok(text) => print!("{text}"),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    }
}
