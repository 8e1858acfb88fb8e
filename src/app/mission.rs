//! Running a mission scenario (issue 16): the phases, the release of the capsule and its flight to the
//! interface, the sweep of the release angle; the outputs (CSV, JSON) and the values compared with the
//! flight facts.

use super::io::{FileSet, WriteError};
use crate::chain::measures::to_orbital;
use crate::chain::mission::{sample_angle, MissionError, MissionRun};
use crate::chain::simulate::{ChainRun, Sample};
use crate::scenario::mission::MissionScenario;
use std::fmt::Write as _;
use std::path::Path;

/// Fly a mission with a progress bar on a terminal (indicatif draws nothing when stderr is not one).
pub fn fly_with_progress(ms: &MissionScenario) -> Result<MissionRun, MissionError> {
    let bar = indicatif::ProgressBar::new_spinner();
    bar.set_style(
        indicatif::ProgressStyle::with_template("mission {spinner} t = {msg} s, {elapsed} elapsed")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
    );
    let mut last = 0.0;
    let res = ms.mission.fly(|t| {
        if t - last > 10.0 {
            last = t;
            bar.set_message(format!("{t:.0}"));
            bar.tick();
        }
    });
    bar.finish_and_clear();
    res
}

/// The energy balance residual of a sample against the first, J: E + W_brake + W_rest + W_drag -
/// W_insert - E(0).
pub fn balance(first: &Sample, s: &Sample) -> f64 {
    s.energy + s.w_brake + s.w_rest + s.w_drag - s.w_insert - first.energy
}

/// The largest |energy balance residual| over a run, J.
pub fn max_balance(run: &ChainRun) -> f64 {
    let first = &run.samples[0];
    run.samples
        .iter()
        .map(|s| balance(first, s).abs())
        .fold(0.0, f64::max)
}

/// Altitude of the centre of mass above a sphere of radius `r_ref`, m.
fn cm_altitude(s: &Sample, r_ref: f64) -> f64 {
    (s.cm[0].powi(2) + s.cm[1].powi(2) + s.cm[2].powi(2)).sqrt() - r_ref
}

/// The mission's time series as CSV text: phase, time, points, length, rate, tension, the in-plane and
/// out-of-plane position of body 2 seen from body 1 in the centre of mass's orbital axes, the in-plane
/// angle theta, the altitude of the centre of mass above the equatorial radius `r_eq` (m), the mode and
/// the energy balance residual.
pub fn history_csv(mr: &MissionRun, r_eq: f64) -> String {
    let mut s = String::from(
        "# mission: body 2 relative to body 1 in the orbital axes of the centre of mass (x radial, y along-track, z normal); theta > 0: body 2 behind the local vertical\n\
         phase,t_s,n_points,l_m,V_l_m_per_s,T0_N,x21_m,y21_m,z21_m,theta_deg,cm_altitude_m,mode,balance_residual_J\n",
    );
    let first = &mr.run.samples[0];
    for (k, ph) in mr.phases.iter().enumerate() {
        for smp in &mr.run.samples[ph.samples.0..ph.samples.1] {
            let d = to_orbital(smp, std::array::from_fn(|j| smp.body2[j] - smp.body1[j]));
            let _ = writeln!(
                s,
                "{k},{:.6},{},{:.6},{:.6e},{:.6e},{:.6},{:.6},{:.6},{:.6},{:.3},{:?},{:.6e}",
                smp.t,
                smp.n,
                smp.l,
                smp.v_l + 0.0,
                smp.t0,
                d[0] + 0.0,
                d[1] + 0.0,
                d[2] + 0.0,
                sample_angle(smp).to_degrees() + 0.0,
                cm_altitude(smp, r_eq),
                smp.mode,
                balance(first, smp) + 0.0
            );
        }
    }
    s
}

/// The phases as CSV text: name, start, end, duration, whether the end event ended it, the designed
/// program's end, the largest errors against the program, the design's parameters.
pub fn phases_csv(mr: &MissionRun) -> String {
    let mut s = String::from(
        "phase,name,t_start_s,t_end_s,duration_s,ended_by_event,program_end_s,max_length_error_m,max_rate_error_m_per_s,start_l_m,start_V_m_per_s,start_theta_deg,design\n",
    );
    for (k, p) in mr.phases.iter().enumerate() {
        let design: Vec<String> = p
            .design
            .iter()
            .map(|(n, v)| format!("{n}={v:.6}"))
            .collect();
        let _ = writeln!(
            s,
            "{k},\"{}\",{:.3},{:.3},{:.3},{},{},{:.6},{:.6},{:.3},{:.6},{:.4},\"{}\"",
            p.name.replace('"', "'"),
            p.t_start,
            p.t_end,
            p.t_end - p.t_start,
            p.by_event,
            p.program_end.map_or("".to_string(), |t| format!("{t:.3}")),
            p.max_errors.0,
            p.max_errors.1,
            p.start.l,
            p.start.l_dot,
            p.start.theta.to_degrees(),
            design.join(" ")
        );
    }
    s
}

/// Stage the mission's outputs in `dir`: `<name>_history.csv`, `<name>_phases.csv`.
pub fn stage_mission(
    files: &mut FileSet,
    dir: &Path,
    name: &str,
    mr: &MissionRun,
    r_eq: f64,
) -> Result<(), WriteError> {
    files.add(
        &dir.join(format!("{name}_history.csv")),
        history_csv(mr, r_eq).as_bytes(),
    )?;
    files.add(
        &dir.join(format!("{name}_phases.csv")),
        phases_csv(mr).as_bytes(),
    )?;
    Ok(())
}

/// A summary of the phases for the terminal.
pub fn phases_text(mr: &MissionRun) -> String {
    let mut s = String::new();
    for (k, p) in mr.phases.iter().enumerate() {
        let last = &mr.run.samples[p.samples.1 - 1];
        let design: Vec<String> = p
            .design
            .iter()
            .map(|(n, v)| format!("{n} = {v:.4}"))
            .collect();
        let _ = writeln!(
            s,
            "  phase {k} ({}): {:.0} s to {:.0} s ({:.0} s{}), l = {:.1} m, V_l = {:.3} m/s, theta = {:.2} deg{}",
            p.name,
            p.t_start,
            p.t_end,
            p.t_end - p.t_start,
            if p.by_event { ", by its end event" } else { "" },
            last.l,
            last.v_l,
            sample_angle(last).to_degrees(),
            if design.is_empty() {
                String::new()
            } else {
                format!("; design: {}", design.join(", "))
            }
        );
    }
    s
}
