use tether_deploy::control::laws::{Law24, Relay27};
use tether_deploy::control::program::{NominalProgram, ProgramSpec, StopCondition};
use tether_deploy::nominal::{NominalModel, NominalState};
fn main() {
    let m = NominalModel::paper();
    let om = m.orbit.omega();
    let per = m.orbit.period();
    for l0 in [0.01, 0.1, 1.0, 10.0] {
        let s0 = NominalState {
            l: l0,
            l_dot: 2.5,
            theta: 0.0,
            theta_dot: 0.0,
            beta: 0.0,
            beta_dot: 0.0,
        };
        let t0 = l0 / 2.5;
        let law = Law24::new(4.0, 4.0, 30e3, om, m.sys, Some(0.02), None).unwrap();
        let spec = ProgramSpec {
            stop: StopCondition::Time,
            t0,
            t_max: 5.0 * per,
            rtol: 1e-10,
        };
        let p = NominalProgram::build(&m, &law, &s0, &spec).unwrap();
        let mut first = None;
        for k in p.knots() {
            if first.is_none() && (k.l() - 30e3).abs() <= 60.0 {
                first = Some(k.t)
            }
        }
        let a3 = p.at(3.0 * per);
        println!("L0 {l0}: law24 rel L err at 3 orbits {:.4}%, V {:.4}; first within 0.2% at {:.3} orbits; at 4 orbits {:.4}%", (a3.l() - 30e3) / 300.0, a3.v(), first.unwrap()/per, (p.at(4.0*per).l()-30e3)/300.0);
        let relay = Relay27::new(0.02, 0.434, 4730.0).unwrap();
        let spec = ProgramSpec {
            stop: StopCondition::RateZero,
            t0,
            t_max: 20000.0,
            rtol: 1e-10,
        };
        let e = NominalProgram::build(&m, &relay, &s0, &spec)
            .unwrap()
            .last();
        println!("  relay end t = {:.1} s, L = {:.2}", e.t, e.l());
        for tn in [4700.0, 4730.0, 4760.0] {
            let relay = Relay27::new(0.02, 0.434, tn).unwrap();
            let e = NominalProgram::build(&m, &relay, &s0, &spec)
                .unwrap()
                .last();
            print!("  t_n {tn}: L_end {:.1} t {:.1};", e.l(), e.t);
        }
        println!();
    }
}
