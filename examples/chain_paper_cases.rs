//! Exploratory driver of the chain model on the paper's cases until the command line runs chain scenarios
//! (issue 5): `cargo run --release --example chain_paper_cases -- CASE SEGMENT_M DTHETA_DEG [interp|material] [M_I_KG]`.
//! It is the source of the numbers in `validation/CHAIN.md`.
use tether_deploy::chain::insertion::VelocityRule;
use tether_deploy::chain::simulate::*;
use tether_deploy::chain::ChainParams;
use tether_deploy::control::program::NominalProgram;
use tether_deploy::scenario::Scenario;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let case = &args[1];
    let seg: f64 = args[2].parse().unwrap();
    let dth: f64 = args[3].parse().unwrap();
    let rule = if args.get(4).map(|s| s.as_str()) == Some("material") {
        VelocityRule::Material
    } else {
        VelocityRule::Interpolated
    };
    let mi: f64 = args.get(5).map(|s| s.parse().unwrap()).unwrap_or(0.3);
    let gs: f64 = std::env::var("GAINS_SCALE")
        .map(|s| s.parse().unwrap())
        .unwrap_or(1.0);
    let sc = Scenario::load(std::path::Path::new(case)).unwrap();
    let ns = sc.nominal().unwrap();
    let prog = NominalProgram::build(&ns.model, ns.law.as_ref(), &ns.initial, &ns.spec).unwrap();
    let n_final = (30e3 / seg).round() as usize + 1;
    let spec = ChainSpec {
        sys: ns.model.sys,
        orbit: ns.model.orbit,
        params: ChainParams::new(
            ns.model.orbit.mu(),
            7070.0,
            std::env::var("DAMP")
                .map(|s| s.parse().unwrap())
                .unwrap_or(0.0),
            mi,
        )
        .unwrap(),
        segment: seg,
        first_min: args
            .get(6)
            .map(|s| s.parse::<f64>().unwrap())
            .unwrap_or(0.01)
            * seg,
        n_final,
        rule,
        gains: (0.243 * gs, 7.824 * gs),
        f_min: std::env::var("FMIN")
            .map(|s| s.parse().unwrap())
            .unwrap_or(0.0),
        method: ChainMethod::from_names(
            &std::env::var("METHOD").unwrap_or("esdirk34".into()),
            if std::env::var("DENSE").is_ok() {
                "dense"
            } else {
                "sparse"
            },
        )
        .expect("METHOD: esdirk34, tr_bdf2, bdf or tsit45"),
        rtol: std::env::var("RTOL")
            .map(|s| s.parse().unwrap())
            .unwrap_or(1e-8),
        t_end: prog.t_end(),
        dt_out: 20.0,
        points_every: 0,
        pos_scale: std::env::var("POS")
            .map(|s| s.parse().unwrap())
            .unwrap_or(1e3),
        vel_scale: 1.0,
    };
    let fb = Feedback {
        program: &prog,
        p_l: 0.243 * gs,
        p_v: 7.824 * gs,
        rho: ns.model.sys.rho(),
    };
    let sep = Separation {
        v0: 2.5,
        l0: 0.01,
        d_theta: dth.to_radians(),
        d_beta: 0.0,
    };
    let t0 = std::time::Instant::now();
    let mut ts: Vec<f64> = Vec::new();
    let r = simulate(&spec, &fb, &sep, 30e3, |t| ts.push(t)).unwrap();
    if std::env::var("STEPS").is_ok() {
        let mut w = 0.0;
        let mut cnt = 0;
        for t in &ts {
            while *t >= w + 500.0 {
                println!("t {w:6.0}-{:6.0}: {cnt} steps", w + 500.0);
                w += 500.0;
                cnt = 0;
            }
            cnt += 1;
        }
    }
    let s = r.samples.last().unwrap();
    let p = prog.at(s.t);
    let (mut maxdl, mut maxdv, mut maxalt): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for s in &r.samples {
        let q = prog.at(s.t);
        maxdl = maxdl.max((s.l - q.l()).abs());
        maxdv = maxdv.max((s.v_l - q.v()).abs());
        let rc = (s.cm[0].powi(2) + s.cm[1].powi(2) + s.cm[2].powi(2)).sqrt();
        maxalt = maxalt.max((rc - ns.model.orbit.radius()).abs());
    }
    // end body relative to body 1 vs nominal (orbital axes)
    let rel = |s: &Sample| {
        let d: Vec<f64> = (0..3).map(|j| s.body2[j] - s.body1[j]).collect();
        d
    };
    let d = rel(s);
    // rotate the relative vector into orbital axes of the CM direction
    let rc = (s.cm[0].powi(2) + s.cm[1].powi(2)).sqrt();
    let (cx, cy) = (s.cm[0] / rc, s.cm[1] / rc);
    let xr = d[0] * cx + d[1] * cy;
    let yt = -d[0] * cy + d[1] * cx;
    let e = tether_deploy::nominal::lagrangian::tether_direction_orbital(p.y[2], p.y[4]);
    let nom = [-e[0] * p.l(), -e[1] * p.l(), -e[2] * p.l()];
    let off = ((xr - nom[0]).powi(2) + (yt - nom[1]).powi(2) + (d[2] - nom[2]).powi(2)).sqrt();
    println!("{case} seg {seg} dtheta {dth} {rule:?} m_i {mi}: {:?}; final dL {:.2} m dV {:.4} m/s; max dL {:.1} m max dV {:.3} m/s; end body offset from nominal {:.1} m; max CM altitude dev {:.1} m; insertions {} switches {} steps {}",
      t0.elapsed(), s.l - p.l(), s.v_l - p.v(), maxdl, maxdv, off, maxalt, r.insertions.len(), r.switches.len(), r.steps);
}
