//! Accuracy and time of the chain methods on the paper cases against a tight reference (issue 14), the
//! source of the tables of `validation/CHAIN.md`, "Speed: the linearly implicit method":
//! `cargo run --release --example chain_fast_accuracy -- CASE SEGMENT_KM DTHETA_DEG METHOD:SETTING...`
//! with CASE `law24`, `relay` or a scenario file, the in-plane separation error DTHETA_DEG, and
//! METHOD:SETTING a method name of a scenario (`[chain] method`) with its relative tolerance (`tsit45:1e-10`,
//! `rodas3:3e-6`) or, for Verlet, its fraction (`verlet:0.25`). Prints one CSV line per method: wall
//! time, steps, the paper's measures and the energy balance residual.
//!
//! With `TRACK_VS=METHOD:SETTING` it prints instead, for each method, the distance of its end body (relative
//! to body 1, orbital axes) from that of the given reference method every `TRACK_DT` s (default 1000)
//! from `TRACK_T0` s (default 250), with the difference of the released lengths: where in time an error is
//! made (both sample series are interpolated by cubics: the samples after an event are not at the same
//! times in two runs). With `TRACK_MAX=1` as well, one line per method: its wall time and the largest
//! such distance over the run (every output interval) and at the end, for work-precision. With
//! `DAMP=ETA` the links get the damping ETA N s (a diagnostic: a damped tether is another model). With
//! `VEL_SCALE=V` (m/s) and `POS_SCALE=P` (m) the error weights' absolute scales of the velocities and
//! positions replace the scenario's (1 m/s and 1 km; `chain::tolerances`): how many steps the velocity
//! weights cost, for `validation/CHAIN.md`. With `BAR=1` each line after the first two gets the
//! measures outside issue 14's accuracy bar (`outside_bar`): the first method is the reference (Tsit45
//! at 1e-10), the second the default whose energy residual the others must not exceed (Tsit45 at
//! 1e-7); the second line itself is checked against the reference's measures only.
use std::path::Path;
use tether_deploy::app::studies::{run_case, Variant};
use tether_deploy::chain::simulate::ChainMethod;
use tether_deploy::scenario::Scenario;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let file = match args[1].as_str() {
        "law24" => "paper-cases/chain_law24_fig5a.toml",
        "relay" => "paper-cases/chain_relay27_fig5b.toml",
        o => o,
    };
    let seg_km: f64 = args[2].parse().unwrap();
    let dth: f64 = args[3].parse().unwrap();
    let mut cs = Scenario::load(Path::new(file))
        .unwrap()
        .chain()
        .unwrap()
        .case;
    cs.separation.d_theta = cs.deployment.initial.theta + dth.to_radians();
    let (spec, _) = Variant::Segment(seg_km * 1e3).apply(&cs).unwrap();
    cs.spec = spec;
    if let Ok(d) = std::env::var("DAMP") {
        let p = cs.spec.params;
        cs.spec.params =
            tether_deploy::chain::ChainParams::new(p.mu, p.stiffness, d.parse().unwrap(), p.m_i)
                .unwrap();
    }
    if let Ok(v) = std::env::var("VEL_SCALE") {
        cs.spec.vel_scale = v.parse().unwrap();
    }
    if let Ok(v) = std::env::var("POS_SCALE") {
        cs.spec.pos_scale = v.parse().unwrap();
    }
    if let Ok(r) = std::env::var("TRACK_VS") {
        // time history of the end-body difference against a reference method (cubic interpolation of
        // both sample series at every 500 s)
        let (rn, rs) = r.split_once(':').unwrap();
        let run = |name: &str, x: f64| {
            let mut method = method_named(name);
            let mut rtol = x;
            if let ChainMethod::Verlet { fraction } = &mut method {
                *fraction = x;
                rtol = cs.spec.rtol;
            }
            if let ChainMethod::Rosenbrock { rtol: r, .. } = &mut method {
                *r = None;
            }
            let (spec, sep) = Variant::Method(method, rtol).apply(&cs).unwrap();
            let (_, run) = cs.run_with(&spec, &sep, |_, _| {}).unwrap();
            run.samples
                .iter()
                .map(|s| {
                    (
                        s.t,
                        tether_deploy::chain::measures::end_body_relative(s),
                        s.l,
                    )
                })
                .collect::<Vec<_>>()
        };
        let interp = |tr: &[(f64, [f64; 3], f64)], t: f64| -> [f64; 4] {
            let i = tr.partition_point(|p| p.0 <= t).clamp(2, tr.len() - 2);
            let pts = &tr[i - 2..i + 2];
            let mut out = [0.0; 4];
            for (a, pa) in pts.iter().enumerate() {
                let mut w = 1.0;
                for (b, pb) in pts.iter().enumerate() {
                    if a != b {
                        w *= (t - pb.0) / (pa.0 - pb.0);
                    }
                }
                for (o, v) in out.iter_mut().zip(pa.1.iter().chain([pa.2].iter())) {
                    *o += w * v;
                }
            }
            out
        };
        let reference = run(rn, rs.parse().unwrap());
        let summary = std::env::var_os("TRACK_MAX").is_some();
        if summary {
            println!("method,setting,wall_s,max_end_body_distance_m,final_end_body_distance_m");
        }
        for m in &args[4..] {
            let (name, set) = m.split_once(':').unwrap();
            let t0 = std::time::Instant::now();
            let tr = run(name, set.parse().unwrap());
            let wall = t0.elapsed().as_secs_f64();
            if summary {
                // the largest distance over the run, every output interval, and at the end
                let t_end = tr.last().unwrap().0.min(reference.last().unwrap().0);
                let dist = |t: f64| {
                    let (a, b) = (interp(&tr, t), interp(&reference, t));
                    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
                };
                let mut t = cs.spec.dt_out;
                let mut worst = 0.0f64;
                while t < t_end {
                    worst = worst.max(dist(t));
                    t += cs.spec.dt_out;
                }
                println!("{name},{set},{wall:.4},{worst:.4e},{:.4e}", dist(t_end));
                continue;
            }
            let t_end = tr.last().unwrap().0.min(reference.last().unwrap().0);
            let mut t = std::env::var("TRACK_T0").map_or(250.0, |v| v.parse().unwrap());
            println!("{m}");
            while t < t_end {
                let a = interp(&tr, t);
                let b = interp(&reference, t);
                let d =
                    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
                println!("  t={t:6.0} |d end body|={d:.4e} dl={:+.3e}", a[3] - b[3]);
                t += std::env::var("TRACK_DT").map_or(1000.0, |v| v.parse().unwrap());
            }
        }
        return;
    }
    let bar = std::env::var_os("BAR").is_some();
    println!(
        "method,setting,wall_s,steps,final_dL_m,max_dL_m,end_offset_m,swing_in_deg,swing_out_deg,max_dV,energy_res_J{}",
        if bar { ",outside_bar" } else { "" }
    );
    // with BAR: the first method is the reference, the second the default (whose energy residual the
    // others must not exceed)
    let mut firsts: Vec<tether_deploy::app::studies::Outcome> = Vec::new();
    for m in &args[4..] {
        let (name, set) = m.split_once(':').unwrap();
        let x: f64 = set.parse().unwrap();
        let mut method = method_named(name);
        let mut rtol = x;
        if let ChainMethod::Verlet { fraction } = &mut method {
            *fraction = x;
            rtol = cs.spec.rtol;
        }
        if let ChainMethod::Rosenbrock { rtol: r, .. } = &mut method {
            *r = None;
        }
        let o = run_case(&cs, &Variant::Method(method, rtol), false).unwrap();
        let e = &o.errors;
        let verdict = if bar && !firsts.is_empty() {
            format!(",{}", outside_bar(&o, &firsts))
        } else {
            String::new()
        };
        println!(
            "{name},{set},{:.4},{},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.3e}{verdict}",
            o.wall_s,
            o.steps,
            e.final_length_error_m,
            e.max_length_error_m,
            e.end_body_offset_m,
            o.swing.in_plane_rad.to_degrees(),
            o.swing.out_of_plane_rad.to_degrees(),
            e.max_rate_error_m_per_s,
            e.energy_balance_residual_j
        );
        if firsts.len() < 2 {
            firsts.push(o);
        }
    }
}

/// The measures of `o` outside issue 14's accuracy bar, separated by spaces ("-" if none): the final
/// and maximum length errors and the end-body offset within 1 % of the reference's (`firsts[0]`) or 1 cm,
/// the final swing within 1 % or 0.01 deg, whichever is larger; and the energy balance residual no
/// larger in magnitude than the default's (`firsts[1]`; not checked for the default itself).
fn outside_bar(
    o: &tether_deploy::app::studies::Outcome,
    firsts: &[tether_deploy::app::studies::Outcome],
) -> String {
    let r = &firsts[0];
    let (a, b) = (&o.errors, &r.errors);
    let deg = |x: f64| x.to_degrees();
    let mut out: Vec<&str> = [
        (
            "final_dL",
            a.final_length_error_m,
            b.final_length_error_m,
            0.01,
        ),
        ("max_dL", a.max_length_error_m, b.max_length_error_m, 0.01),
        ("end_offset", a.end_body_offset_m, b.end_body_offset_m, 0.01),
        (
            "swing_in",
            deg(o.swing.in_plane_rad),
            deg(r.swing.in_plane_rad),
            0.01,
        ),
        (
            "swing_out",
            deg(o.swing.out_of_plane_rad),
            deg(r.swing.out_of_plane_rad),
            0.01,
        ),
    ]
    .into_iter()
    .filter(|(_, x, y, floor)| (x - y).abs() > (0.01 * y.abs()).max(*floor))
    .map(|(name, ..)| name)
    .collect();
    if let Some(d) = firsts.get(1) {
        if a.energy_balance_residual_j.abs() > d.errors.energy_balance_residual_j.abs() {
            out.push("energy");
        }
    }
    if out.is_empty() {
        "-".to_string()
    } else {
        out.join(" ")
    }
}

/// The chain method of a scenario's `[chain] method` name, with sparse linear algebra and the method's
/// default setting.
fn method_named(name: &str) -> ChainMethod {
    use tether_deploy::scenario::chain::chain_method;
    use tether_deploy::scenario::schema::{LinearAlgebraName, MethodName};
    let m: MethodName = name.parse().unwrap_or_else(|e| panic!("{name}: {e}"));
    chain_method(m, LinearAlgebraName::Sparse, None)
}
