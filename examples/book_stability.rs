//! The book's chapter "Librations and stability": the end state of law (24) linearised, its critical
//! gains a* and b*, and the closed-form characteristic polynomial against the eigenvalues of the
//! automatic-differentiation Jacobian.
//!
//! ```sh
//! cargo run --release --example book_stability                 # a = b = 4, the paper's case
//! cargo run --release --example book_stability -- --a 5        # b* for a = 5 (exercise 3)
//! ```
//!
//! Options: `--a A`, `--b B`, `--l-end-km KM`, `--m1 KG`, `--m2 KG`, `--rho KG_PER_KM`.

use std::error::Error;
use tether_deploy::design::stability::{
    a_star, b_star, eigenvalues, inplane_polynomial, polynomial_coefficients, polynomial_roots,
    EndStateLaw, Equilibrium, VeInLaw,
};
use tether_deploy::nominal::NominalModel;
use tether_deploy::params::{Orbit, SystemParams};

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
    let (a, b) = (option(args, "--a", 4.0)?, option(args, "--b", 4.0)?);
    let l_end = option(args, "--l-end-km", 30.0)? * 1e3;
    let sys = SystemParams::new(
        option(args, "--m1", 20.0)?,
        option(args, "--m2", 10.0)?,
        option(args, "--rho", 0.2)? * 1e-3,
    )?;
    let model = NominalModel::new(sys, Orbit::paper());
    let mut out = format!(
        "law (24) at L_end = {} km, m1^0 = {} kg, m2 = {} kg, rho = {} kg/km, H = 1000 km\n",
        l_end / 1e3,
        sys.m1_0(),
        sys.m2(),
        sys.rho() * 1e3
    );
    for ve in [VeInLaw::Variable, VeInLaw::FrozenAtEnd] {
        let name = match ve {
            VeInLaw::Variable => "v_e(L) as printed",
            VeInLaw::FrozenAtEnd => "v_e frozen at L_end",
        };
        let law = EndStateLaw::new(&model, a, b, l_end, ve)?;
        let (mu, kappa, sigma) = polynomial_coefficients(&model, &law);
        let p = inplane_polynomial(&model, &law);
        out += &format!("{name}:\n");
        out += &format!(
            "  mu = v_e/M_e = {mu:.9}, kappa = v_e L_end^2/J_e = {kappa:.9}, sigma = {sigma:.9}\n"
        );
        out += &format!(
            "  p(s) = s^4 + {:.6} s^3 + {:.6} s^2 + {:.6} s + {:.6}   (s = lambda / Omega, a = {a}, b = {b})\n",
            p[1], p[2], p[3], p[4]
        );
        out += &format!(
            "  a* = {:.9} (closed form: a* = sigma)\n",
            a_star(&model, l_end, ve, Equilibrium::ThetaZero)?
        );
        match b_star(&model, a, l_end, ve, Equilibrium::ThetaZero) {
            Ok(bs) => out += &format!("  b*(a = {a}) = {bs:.9}\n"),
            Err(e) => out += &format!("  b*(a = {a}): {e}\n"),
        }
        // the quartic's roots against the in-plane eigenvalues of the 6x6 AD Jacobian (the other pair
        // is the out-of-plane +-2i)
        let roots = polynomial_roots(&p);
        let ev = eigenvalues(&model, &law, Equilibrium::ThetaZero);
        let mut inplane: Vec<_> = ev
            .iter()
            .filter(|z| (z.im.abs() - 2.0).abs() > 1e-9 || z.re.abs() > 1e-9)
            .collect();
        if inplane.len() != 4 {
            inplane = ev.iter().take(4).collect();
        }
        let worst = roots
            .iter()
            .map(|r| {
                inplane
                    .iter()
                    .map(|z| (*r - **z).norm())
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max);
        let fmt: Vec<String> = ev
            .iter()
            .map(|z| format!("{:.6}{:+.6}i", z.re, z.im))
            .collect();
        out += &format!("  eigenvalues / Omega: {}\n", fmt.join(", "));
        out += &format!("  quartic roots vs AD eigenvalues: max distance {worst:.1e}\n");
    }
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
