//! The book's chapter "How to extend it": a new tension law in twenty lines. `ConstantTension` implements
//! `TensionLaw` (one mode, no switches); the nominal program integrates (20)-(22) under it, and the
//! Jacobi-type integral checks it: with a constant F the balance dh/dt = -F_n L' integrates in closed form
//! to h(t) + F (L(t) - L(t0)) = h(t0).
//!
//! ```sh
//! cargo run --release --example book_custom_law                 # F = 0.02 N, the programs' F_min
//! cargo run --release --example book_custom_law -- --force 0.022
//! ```

use std::error::Error;
use tether_deploy::control::laws::TensionLaw;
use tether_deploy::control::program::{NominalProgram, ProgramSpec, StopCondition};
use tether_deploy::nominal::invariants::{jacobi_integral, jacobi_parts};
use tether_deploy::nominal::{NominalModel, NominalState};

/// A constant nominal tension F (N): the simplest law, one mode and no switching function.
struct ConstantTension {
    f: f64,
}

impl TensionLaw for ConstantTension {
    fn name(&self) -> String {
        format!("constant tension {} N", self.f)
    }
    fn mode_name(&self, _mode: usize) -> &'static str {
        "constant"
    }
    fn initial_mode(&self, _t: f64, _y: &[f64]) -> usize {
        0
    }
    fn tension(&self, _mode: usize, _t: f64, _y: &[f64]) -> f64 {
        self.f
    }
    fn switch_count(&self) -> usize {
        0
    }
    fn switches(&self, _mode: usize, _t: f64, _y: &[f64], _g: &mut [f64]) {}
    fn next_mode(&self, mode: usize, _k: usize, _t: f64, _y: &[f64]) -> usize {
        mode
    }
}

/// The report the example prints (the test in `tests/book_examples.rs` reads the same text).
pub fn report(args: &[String]) -> Result<String, Box<dyn Error>> {
    let f = match args.iter().position(|a| a == "--force") {
        None => 0.02,
        Some(i) => args
            .get(i + 1)
            .ok_or("--force needs a value (N)")?
            .parse::<f64>()?,
    };
    if !(f.is_finite() && f >= 0.0) {
        return Err(format!("--force {f}: must be finite and >= 0 N").into());
    }
    let model = NominalModel::paper();
    // the separation: L0 = 1 cm at t0 = L0 / V0, along the local vertical (validation/NOMINAL.md, 3)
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
        t0: s0.l / s0.l_dot,
        t_max: 6000.0,
        rtol: 1e-10,
    };
    let law = ConstantTension { f };
    let program = NominalProgram::build(&model, &law, &s0, &spec)?;
    let (v_min, _, _, _) = program.extremes();
    let first = program.at(spec.t0);
    let last = program.last();
    let (sys, orbit) = (&model.sys, &model.orbit);
    let h0 = jacobi_integral(sys, orbit, &first.y[..6].try_into()?);
    let h1 = jacobi_integral(sys, orbit, &last.y[..6].try_into()?);
    let scale = jacobi_parts(sys, orbit, &last.y[..6].try_into()?).scale();
    let residual = (h1 + f * (last.l() - first.l()) - h0) / scale;
    let t_min = program
        .knots()
        .iter()
        .min_by(|p, q| p.v().total_cmp(&q.v()))
        .map_or(f64::NAN, |p| p.t);
    Ok(format!(
        "{}: {} steps\n  slowest release V = {:.4} m/s at t = {:.0} s\n  at t = {:.0} s: L = {:.1} m, V = {:.4} m/s, theta = {:.2} deg\n  energy balance h(t) + F (L - L0) - h(t0) = {:.1e} of the energy scale\n",
        law.name(),
        program.steps,
        v_min,
        t_min,
        last.t,
        last.l(),
        last.v(),
        last.y[2].to_degrees(),
        residual
    ))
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
