//! The book's chapter "Energies and the Lagrange equations": the hand-written closed form (20)-(22)
//! against the Lagrange equations (1) formed by automatic differentiation of T and Pi, on a grid of
//! states, and the mass coefficients M_e, v_e, J_e, R_e beside the weightless dumbbell.
//!
//! ```sh
//! cargo run --release --example book_lagrange                 # the paper's system, rho = 0.2 kg/km
//! cargo run --release --example book_lagrange -- --rho 0      # the weightless tether (exercise 1)
//! ```
//!
//! Options: `--m1 KG`, `--m2 KG`, `--rho KG_PER_KM`, `--altitude-km KM`.

use std::error::Error;
use tether_deploy::nominal::coefficients::{j_e, m_e, r_e, v_e};
use tether_deploy::nominal::lagrangian::{accelerations_lagrange, Gravity};
use tether_deploy::nominal::NominalModel;
use tether_deploy::params::{Earth, Orbit, SystemParams};

/// The value after `--name` in `args`, or `default`.
fn option(args: &[String], name: &str, default: f64) -> Result<f64, Box<dyn Error>> {
    match args.iter().position(|a| a == name) {
        None => Ok(default),
        Some(i) => {
            let v = args.get(i + 1).ok_or(format!("{name} needs a value"))?;
            Ok(v.parse::<f64>().map_err(|e| format!("{name} {v}: {e}"))?)
        }
    }
}

/// The report the example prints (the test in `tests/book_examples.rs` reads the same text).
pub fn report(args: &[String]) -> Result<String, Box<dyn Error>> {
    let sys = SystemParams::new(
        option(args, "--m1", 20.0)?,
        option(args, "--m2", 10.0)?,
        option(args, "--rho", 0.2)? * 1e-3,
    )?;
    let orbit = Orbit::circular(
        Earth::new(Earth::DEFAULT_MU, Earth::DEFAULT_RADIUS)?,
        option(args, "--altitude-km", 1000.0)? * 1e3,
    )?;
    let model = NominalModel::new(sys, orbit);
    let mut out = String::new();
    let om = orbit.omega();
    out += &format!(
        "system: m1^0 = {} kg, m2 = {} kg, rho = {} kg/km; Omega = {:.6e} rad/s\n",
        sys.m1_0(),
        sys.m2(),
        sys.rho() * 1e3,
        om
    );
    // 1. closed form (20)-(22) against the Lagrange equations by automatic differentiation, on a grid
    // of 3-D deploying states (every term of (20)-(22) is active: theta, beta, their rates and L' != 0)
    let mut worst: f64 = 0.0;
    let mut n = 0;
    for &l in &[100.0, 3e3, 15e3, 29e3] {
        for &ld in &[-1.0, 0.5, 4.0] {
            for &(th, be) in &[(0.0, 0.0), (0.4, -0.2), (-1.0, 0.6)] {
                let y = [l, ld, th, 0.7 * om, be, -1.3 * om];
                let f_n = 0.05;
                let closed = model.accelerations(&y, f_n);
                let ad = accelerations_lagrange(&sys, &orbit, &y, 0.0, f_n, Gravity::SecondOrder)
                    .ok_or("singular mass matrix")?;
                for k in 0..3 {
                    // relative to the size of the largest term of that equation at the state
                    let scale = ad[k].abs().max(if k == 0 { l * om * om } else { om * om });
                    worst = worst.max((closed[k] - ad[k]).abs() / scale);
                }
                n += 1;
            }
        }
    }
    out += &format!(
        "closed form (20)-(22) vs automatic differentiation of T and Pi: {n} states, max relative difference {worst:.1e}\n"
    );
    // 2. the mass coefficients at L = 30 km beside the dumbbell's (rho = 0) values
    let l = 30e3;
    let mass = sys.total_mass();
    let reduced = sys.m1_0() * sys.m2() / mass;
    out += &format!("at L = {} km, L' = 2.5 m/s:\n", l / 1e3);
    out += &format!(
        "  M_e = {:.6} kg, v_e = {:.6} kg, J_e / L^2 = {:.6} kg, R_e = {:.3e} N\n",
        m_e(&sys, l),
        v_e(&sys, l),
        j_e(&sys, l) / (l * l),
        r_e(&sys, l, 2.5)
    );
    out += &format!("  dumbbell (rho = 0): m1^0 m2 / M = {reduced:.6} kg for all three, R_e = 0\n");
    // 3. the dumbbell's equations, in closed form: L'' = L (theta' + Omega)^2 + 3 Omega^2 L - Omega^2 L
    // ... checked at one planar state
    let y = [l, 2.5, 0.3, 0.2 * om, 0.0, 0.0];
    let [l_dd, th_dd, _] = model.accelerations(&y, 0.0);
    let th = y[2];
    let dumbbell_l_dd = l * ((y[3] + om).powi(2) - om * om + 3.0 * om * om * th.cos().powi(2));
    let dumbbell_th_dd = -2.0 * y[1] / l * (y[3] + om) - 1.5 * om * om * (2.0 * th).sin();
    out += &format!(
        "planar state L = 30 km, L' = 2.5 m/s, theta = 0.3, theta' = 0.2 Omega, F_n = 0:\n  L'' = {:.9e} m/s^2 (dumbbell formula {:.9e})\n  theta'' = {:.9e} rad/s^2 (dumbbell formula {:.9e})\n",
        l_dd, dumbbell_l_dd, th_dd, dumbbell_th_dd
    );
    Ok(out)
}

#[allow(dead_code)] // the test includes this file as a module and calls `report`
fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match report(&args) {
        Ok(text) => print!("{text}"),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    }
}
