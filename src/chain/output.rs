//! Running a chain scenario and writing its results: the time series (end bodies, errors against the
//! nominal program, energy balance), the insertion log and a summary with the paper's error measures.
//!
//! "Orbital axes" here are those of the system's centre of mass at time t ([`cm_orbital_axes`]): x radial,
//! y along-track, z normal.

use super::simulate::{simulate, ChainError, ChainRun, ChainSpec, Sample, Separation};
use crate::control::program::NominalProgram;
use crate::nominal::lagrangian::tether_direction_orbital;
use crate::scenario::ChainScenario;

/// The orbital axes of the centre of mass at a sample: x along its radius vector, z along its orbital
/// angular momentum, y = z x x (along-track). These are the paper's orbital axes; the centre of mass does
/// not stay on the initial circular orbit (its altitude deviation is one of the reported measures), so
/// axes of the reference circular orbit would turn slowly against these (about 25 m at 30 km after four
/// orbits for a 160 m altitude offset).
pub fn cm_orbital_axes(s: &Sample) -> [[f64; 3]; 3] {
    let unit = |v: [f64; 3]| {
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        [v[0] / n, v[1] / n, v[2] / n]
    };
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let x = unit(s.cm);
    let z = unit(cross(s.cm, s.cm_v));
    let y = cross(z, x);
    [x, y, z]
}

/// Components of an inertial vector in the centre of mass's orbital axes at a sample.
pub fn to_orbital(s: &Sample, d: [f64; 3]) -> [f64; 3] {
    let [x, y, z] = cm_orbital_axes(s);
    let dot = |a: [f64; 3]| a[0] * d[0] + a[1] * d[1] + a[2] * d[2];
    [dot(x), dot(y), dot(z)]
}

/// Body 2 relative to body 1 in the centre of mass's orbital axes ([`cm_orbital_axes`]) at a sample, m.
pub fn end_body_relative(s: &Sample) -> [f64; 3] {
    to_orbital(
        s,
        [
            s.body2[0] - s.body1[0],
            s.body2[1] - s.body1[1],
            s.body2[2] - s.body1[2],
        ],
    )
}

/// Body 2 relative to body 1 in orbital axes for the nominal program at time t: -L e(theta, beta), m.
pub fn nominal_end_body_relative(p: &NominalProgram<'_>, t: f64) -> [f64; 3] {
    let q = p.at(t);
    let e = tether_direction_orbital(q.y[2], q.y[4]);
    [-e[0] * q.l(), -e[1] * q.l(), -e[2] * q.l()]
}

/// The paper's error measures of a chain run against its nominal program.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ChainErrors {
    /// Final l - L, m.
    pub final_length_error_m: f64,
    /// Final V_l - V, m/s.
    pub final_rate_error_m_per_s: f64,
    /// max over the samples of |l - L|, m.
    pub max_length_error_m: f64,
    /// max over the samples of |V_l - V|, m/s.
    pub max_rate_error_m_per_s: f64,
    /// Distance of the end body (relative to body 1) from its nominal position at the end, m.
    pub end_body_offset_m: f64,
    /// max over the samples of | |r_cm| - R_c |, m.
    pub max_cm_altitude_deviation_m: f64,
    /// Energy balance residual at the end, J.
    pub energy_balance_residual_j: f64,
}

/// Compute the error measures of a run made with `spec`.
pub fn errors(spec: &ChainSpec, p: &NominalProgram<'_>, run: &ChainRun) -> ChainErrors {
    let rc = spec.orbit.radius();
    let last = run.samples.last().expect("a run has samples");
    let q = p.at(last.t);
    let (mut ml, mut mv, mut ma) = (0.0f64, 0.0f64, 0.0f64);
    for s in &run.samples {
        let q = p.at(s.t);
        ml = ml.max((s.l - q.l()).abs());
        mv = mv.max((s.v_l - if s.t >= p.t_end() { 0.0 } else { q.v() }).abs());
        let r = (s.cm[0].powi(2) + s.cm[1].powi(2) + s.cm[2].powi(2)).sqrt();
        ma = ma.max((r - rc).abs());
    }
    let a = end_body_relative(last);
    let b = nominal_end_body_relative(p, last.t);
    let e0 = run.samples[0].energy;
    ChainErrors {
        final_length_error_m: last.l - q.l(),
        final_rate_error_m_per_s: last.v_l - if last.t >= p.t_end() { 0.0 } else { q.v() },
        max_length_error_m: ml,
        max_rate_error_m_per_s: mv,
        end_body_offset_m: ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2))
            .sqrt(),
        max_cm_altitude_deviation_m: ma,
        energy_balance_residual_j: last.energy + last.w_brake + last.w_rest - last.w_insert - e0,
    }
}

/// Build the nominal program of the scenario and simulate the chain to the program's end (plus the
/// scenario's extra time), calling `progress(t, t_end)`.
pub fn run_chain<'a>(
    cs: &'a ChainScenario,
    progress: impl FnMut(f64, f64),
) -> Result<(NominalProgram<'a>, ChainRun), Box<dyn std::error::Error>> {
    run_chain_with(cs, &cs.spec, &cs.separation, progress)
}

/// As [`run_chain`], with the chain settings and the separation given instead of the scenario's (the
/// nominal program is still the scenario's): the studies' variants.
pub fn run_chain_with<'a>(
    cs: &'a ChainScenario,
    spec: &ChainSpec,
    separation: &Separation,
    mut progress: impl FnMut(f64, f64),
) -> Result<(NominalProgram<'a>, ChainRun), Box<dyn std::error::Error>> {
    let ns = &cs.nominal;
    let prog = NominalProgram::build(&ns.model, ns.law.as_ref(), &ns.initial, &ns.spec)?;
    let mut spec = spec.clone();
    spec.t_end = prog.t_end() + cs.t_extra;
    let fb = super::simulate::Feedback {
        program: &prog,
        p_l: spec.gains.0,
        p_v: spec.gains.1,
        rho: spec.sys.rho(),
    };
    let t_end = spec.t_end;
    let run = simulate(&spec, &fb, separation, ns.l_end, |t| progress(t, t_end))
        .map_err(|e: ChainError| Box::new(e))?;
    Ok((prog, run))
}

/// The time series as CSV text (fixed format, units in the header).
pub fn series_csv(cs: &ChainScenario, p: &NominalProgram<'_>, run: &ChainRun) -> String {
    let rc = cs.spec.orbit.radius();
    let e0 = run.samples[0].energy;
    let mut s = String::from(
        "# chain model: body 2 relative to body 1 in the orbital axes of the centre of mass (x radial, y along-track, z normal)\n\
         t_s,n_points,l_m,V_l_m_per_s,L_nominal_m,V_nominal_m_per_s,dL_m,dV_m_per_s,T0_N,mode,\
         x21_m,y21_m,z21_m,x21_nominal_m,y21_nominal_m,z21_nominal_m,cm_altitude_deviation_m,\
         energy_J,work_brake_J,work_rest_J,insertions_energy_J,balance_residual_J\n",
    );
    for smp in &run.samples {
        let q = p.at(smp.t);
        let vn = if smp.t >= p.t_end() { 0.0 } else { q.v() };
        let a = end_body_relative(smp);
        let b = nominal_end_body_relative(p, smp.t);
        let r = (smp.cm[0].powi(2) + smp.cm[1].powi(2) + smp.cm[2].powi(2)).sqrt();
        let vals = [
            smp.t,
            smp.n as f64,
            smp.l,
            smp.v_l,
            q.l(),
            vn,
            smp.l - q.l(),
            smp.v_l - vn,
            smp.t0,
        ];
        for v in vals {
            s.push_str(&format!("{:.12e},", v + 0.0));
        }
        s.push_str(&format!("{:?}", smp.mode));
        let rest = [
            a[0],
            a[1],
            a[2],
            b[0],
            b[1],
            b[2],
            r - rc,
            smp.energy,
            smp.w_brake,
            smp.w_rest,
            smp.w_insert,
            smp.energy + smp.w_brake + smp.w_rest - smp.w_insert - e0,
        ];
        for v in rest {
            s.push_str(&format!(",{:.12e}", v + 0.0));
        }
        s.push('\n');
    }
    s
}

/// The insertion log as CSV text.
pub fn insertions_csv(run: &ChainRun) -> String {
    let mut s = String::from(
        "t_s,n_after,tension_before_N,tension_inner_after_N,tension_outer_after_N,kinetic_energy_change_J,elastic_energy_change_J,momentum_change_kg_m_per_s,mass_change_kg\n",
    );
    for r in &run.insertions {
        s.push_str(&format!(
            "{:.12e},{},{:.12e},{:.12e},{:.12e},{:.12e},{:.12e},{:.12e},{:.12e}\n",
            r.t,
            r.n_after,
            r.tension_before,
            r.tension_after.0,
            r.tension_after.1,
            r.kinetic_energy_change,
            r.elastic_energy_change,
            r.momentum_change,
            r.mass_change
        ));
    }
    s
}

/// Positions of all points at the decimated output times (every `points_every`-th sample), relative to
/// body 1 in the centre of mass's orbital axes, as CSV text: one row per point and time.
pub fn points_csv(run: &ChainRun) -> String {
    let mut s = String::from(
        "# all points relative to body 1 (point 0), orbital axes of the centre of mass (x radial, y along-track, z normal)\n\
         t_s,point,x_m,y_m,z_m\n",
    );
    for smp in run.samples.iter().filter(|s| !s.points.is_empty()) {
        let b1 = smp.points[0];
        for (k, p) in smp.points.iter().enumerate() {
            let d = to_orbital(smp, [p[0] - b1[0], p[1] - b1[1], p[2] - b1[2]]);
            s.push_str(&format!(
                "{:.12e},{k},{:.12e},{:.12e},{:.12e}\n",
                smp.t,
                d[0] + 0.0,
                d[1] + 0.0,
                d[2] + 0.0
            ));
        }
    }
    s
}
