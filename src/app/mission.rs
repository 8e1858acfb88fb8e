//! Running a mission scenario (issue 16): the phases, the release of the capsule and its flight to the
//! interface, the sweep of the release angle; the outputs (CSV, JSON) and the values compared with the
//! flight facts.

use super::io::{FileSet, WriteError};
use crate::chain::measures::{tether_angles, to_orbital};
use crate::chain::mission::{fly_phase, sample_angle, MissionError, MissionRun, Phase, PhaseEnd};
use crate::chain::release::{
    gmst, julian_date, propagate, EarthFrame, Flight, FreeBody, ReleaseError, Stop, TrackPoint,
};
use crate::chain::simulate::{ChainRun, ChainSpec, Sample};
use crate::chain::tether_flight::{
    cut_piece, link_for_kept_length, propagate_piece, FreePiece, PieceFlight,
};
use crate::scenario::mission::{MissionQuantity, MissionScenario, ReleaseSpec, TetherCutSpec};
use std::collections::BTreeMap;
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

/// The release of the capsule at the end of a flown mission and its free flight.
#[derive(Debug, Clone)]
pub struct ReleaseResult {
    /// Release time, s.
    pub t: f64,
    /// In-plane angle theta at release, rad.
    pub theta: f64,
    /// Its rate theta' at release (orbital axes of the centre of mass), rad/s.
    pub theta_rate: f64,
    /// The largest |theta| of the last phase before release, its start included (the swing's amplitude), rad.
    pub swing_amplitude: f64,
    /// Released length at release, m.
    pub length: f64,
    /// The capsule's velocity relative to the centre of mass of the system at release, in the centre
    /// of mass's orbital axes (radial, along-track, normal), m/s.
    pub dv_cm: [f64; 3],
    /// The capsule's inertial speed minus the circular speed at its radius, m/s (negative: slower).
    pub dv_circular: f64,
    /// Geodetic altitude of the capsule at release, m.
    pub altitude: f64,
    /// The free flight.
    pub flight: Flight,
}

/// One point of the sweep of the release angle.
#[derive(Debug, Clone)]
pub struct SweepPoint {
    /// Release angle theta, rad.
    pub theta: f64,
    /// The release there.
    pub release: ReleaseResult,
}

/// The model frame in the Earth for the release's orbit and epoch.
fn earth_frame(rs: &ReleaseSpec) -> Result<EarthFrame, ReleaseError> {
    let (y, mo, d, h, mi, se) = rs.epoch;
    Ok(EarthFrame::new(
        rs.inclination,
        rs.node,
        rs.u0,
        gmst(julian_date(y, mo, d, h, mi, se)?),
    )?)
}

/// The tether cut at the end of a mission ([`TetherCutSpec`]): where it fell and the flight of the end
/// body with the tether beyond the cut.
#[derive(Debug, Clone)]
pub struct TetherCutResult {
    /// Time of the cut, s.
    pub t: f64,
    /// Points of the chain at the cut, and the index of the first freed one (the cut is in the link
    /// before it).
    pub points: (usize, usize),
    /// Rest length of the tether kept with the end body, m.
    pub kept: f64,
    /// Mass of that tether, kg.
    pub tether_mass: f64,
    /// Mass of the end body, kg.
    pub body_mass: f64,
    /// The flight.
    pub flight: PieceFlight,
}

/// The tether of the mission's end state `mr.end` cut as `tc` says (at the link whose kept length is
/// nearest to `tc.kept`; the end body's mass replaced by `tc.body_mass`), the piece flown with the
/// interface, time limit and epoch of `rs` in the environment of `spec` (`chain::tether_flight`).
pub fn cut_tether(
    spec: &ChainSpec,
    mr: &MissionRun,
    rs: &ReleaseSpec,
    tc: &TetherCutSpec,
) -> Result<TetherCutResult, ReleaseError> {
    let frame = earth_frame(rs)?;
    let end = &mr.end;
    let chain = &end.chain;
    let n = chain.n();
    let (j, kept) = link_for_kept_length(chain, tc.kept.unwrap_or(f64::INFINITY));
    let reference = spec.reference();
    let mut cut = cut_piece(chain, j, |k| end.absolute(&reference, k))?;
    let tether_mass = cut.masses[..cut.masses.len() - 1].iter().sum();
    if let Some(m) = cut.masses.last_mut() {
        *m = tc.body_mass;
    }
    let piece = FreePiece {
        mu: spec.params.mu,
        env: spec.params.env,
        stiffness: spec.params.stiffness,
        damping: spec.params.damping,
        masses: cut.masses,
        rest: cut.rest,
        end_cda: tc.cda,
    };
    let flight = propagate_piece(
        &piece,
        &frame,
        end.t,
        &cut.r,
        &cut.v,
        &Stop {
            interface_altitude: rs.interface_altitude,
            t_max: end.t + rs.t_max,
            at_perigee: true,
        },
        tc.rtol,
    )?;
    Ok(TetherCutResult {
        t: end.t,
        points: (n, j),
        kept,
        tether_mass,
        body_mass: tc.body_mass,
        flight,
    })
}

/// The tether cut as JSON text.
pub fn tether_cut_json(c: &TetherCutResult) -> String {
    let f = &c.flight;
    let (lat, lon) = f.body_geodetic.degrees();
    let v = serde_json::json!({
        "cut_time_s": c.t,
        "points_at_cut": c.points.0,
        "first_freed_point": c.points.1,
        "tether_kept_m": c.kept,
        "tether_mass_kg": c.tether_mass,
        "end_body_mass_kg": c.body_mass,
        "end_body_osculating_at_cut": {
            "perigee_altitude_m": f.body_release.perigee_altitude(),
            "apogee_altitude_m": f.body_release.apogee_altitude(),
        },
        "centre_of_mass_osculating_at_cut": {
            "perigee_altitude_m": f.cm_release.perigee_altitude(),
            "apogee_altitude_m": f.cm_release.apogee_altitude(),
        },
        "flight_end": format!("{:?}", f.end),
        "flight_duration_s": f.t_end - c.t,
        "end_latitude_deg": lat, "end_longitude_deg": lon, "end_altitude_m": f.body_geodetic.altitude,
        "end_relative_flight_path_angle_deg": f.relative_flight_path_angle.to_degrees(),
        "end_relative_speed_m_per_s": f.relative_speed,
        "end_tether_altitudes_m": [f.altitude_span_end.0, f.altitude_span_end.1],
        "end_span_m": f.span_end,
        "max_tension_N": f.max_tension,
        "drag_work_J": f.w_drag,
        "damping_work_J": f.w_damp,
        "ledger_residual_J": f.ledger_residual,
        "steps": f.steps,
    });
    serde_json::to_string_pretty(&v).unwrap_or_else(|_| "{}".into()) + "\n"
}

/// A summary of the tether cut (terminal and report).
pub fn tether_cut_text(c: &TetherCutResult) -> String {
    let f = &c.flight;
    let (lat, lon) = f.body_geodetic.degrees();
    format!(
        "  tether cut instead, at t = {:.0} s: the link before point {} of {} cut, {:.1} km of tether ({:.2} kg) kept with \
         the {:.1} kg end body; osculating perigee at the cut {:.1} km (end body), {:.1} km (centre of mass of the piece)\n  \
         end body with the tether: {:?} after {:.0} s at latitude {:.3} deg, longitude {:.3} deg, flight-path angle {:.3} deg \
         and {:.0} m/s relative to the air; the tether between {:.1} and {:.1} km altitude, its ends {:.1} km apart; \
         largest tension {:.3} N; drag work {:.3e} J; its energy ledger closes to {:.2e} J\n",
        c.t,
        c.points.1,
        c.points.0,
        c.kept * 1e-3,
        c.tether_mass,
        c.body_mass,
        f.body_release.perigee_altitude() * 1e-3,
        f.cm_release.perigee_altitude() * 1e-3,
        f.end,
        f.t_end - c.t,
        lat,
        lon,
        f.relative_flight_path_angle.to_degrees(),
        f.relative_speed,
        f.altitude_span_end.0 * 1e-3,
        f.altitude_span_end.1 * 1e-3,
        f.span_end * 1e-3,
        f.max_tension,
        f.w_drag,
        f.ledger_residual
    )
}

/// The capsule released from body 2 of the last sample of `run` (its samples from `from` on are the
/// last phase's, whose largest |theta| is the swing amplitude), flown with `rs` in the environment of
/// `spec`.
pub fn release_capsule(
    spec: &ChainSpec,
    run: &ChainRun,
    from: usize,
    rs: &ReleaseSpec,
) -> Result<ReleaseResult, ReleaseError> {
    let s = run.samples.last().expect("a mission ends with a sample");
    let frame = earth_frame(rs)?;
    let body = FreeBody {
        mu: spec.params.mu,
        env: spec.params.env,
        cda: rs.cda,
        mass: rs.mass,
    };
    let r0 = [s.body2[0], s.body2[1], s.body2[2]];
    let v0 = [s.body2[3], s.body2[4], s.body2[5]];
    let flight = propagate(
        &body,
        &frame,
        s.t,
        r0,
        v0,
        &Stop {
            interface_altitude: rs.interface_altitude,
            t_max: s.t + rs.t_max,
            at_perigee: true,
        },
        rs.rtol,
    )?;
    let ((theta, _), (theta_rate, _)) = tether_angles(s);
    let swing_amplitude = run.samples[from.saturating_sub(1)..]
        .iter()
        .map(|x| sample_angle(x).abs())
        .fold(0.0, f64::max);
    let rel: [f64; 3] = std::array::from_fn(|j| s.body2[j + 3] - s.cm_v[j]);
    let dv_cm = to_orbital(s, rel);
    let rn = (r0[0] * r0[0] + r0[1] * r0[1] + r0[2] * r0[2]).sqrt();
    let vn = (v0[0] * v0[0] + v0[1] * v0[1] + v0[2] * v0[2]).sqrt();
    Ok(ReleaseResult {
        t: s.t,
        theta,
        theta_rate,
        swing_amplitude,
        length: s.l,
        dv_cm,
        dv_circular: vn - (spec.params.mu / rn).sqrt(),
        altitude: flight.release_altitude,
        flight,
    })
}

/// The sweep of the release angle: the last phase flown again from its start to each angle of
/// `rs.sweep` (its end event replaced), the capsule released there.
pub fn release_sweep(
    ms: &MissionScenario,
    mr: &MissionRun,
    rs: &ReleaseSpec,
) -> Result<Vec<SweepPoint>, crate::app::AnyError> {
    let Some(last) = ms.mission.phases.last() else {
        return Ok(Vec::new());
    };
    let index = ms.mission.phases.len();
    let spec = &ms.mission.first.spec;
    let dep = &ms.mission.first.deployment;
    let from = mr.phases.last().map_or(0, |p| p.samples.0);
    let mut out = Vec::new();
    for &theta in &rs.sweep {
        let mut state = mr.last_start.clone();
        // the run up to the last phase's start, then the phase to this angle
        let mut run = ChainRun {
            samples: mr.run.samples[..from].to_vec(),
            insertions: Vec::new(),
            switches: Vec::new(),
            steps: 0,
            step_extremes: (0.0, 0.0),
        };
        let phase = Phase {
            end: PhaseEnd::Angle(theta),
            ..last.clone()
        };
        fly_phase(
            spec,
            &dep.model,
            dep.spec.rtol,
            &phase,
            index,
            &mut state,
            &mut run,
            |_| {},
        )?;
        let release = release_capsule(spec, &run, from, rs)?;
        out.push(SweepPoint { theta, release });
    }
    Ok(out)
}

/// The release as JSON text.
pub fn release_json(r: &ReleaseResult) -> String {
    let f = &r.flight;
    let (lat, lon, alt) = f.end_degrees();
    let v = serde_json::json!({
        "release_time_s": r.t,
        "release_theta_deg": r.theta.to_degrees(),
        "release_theta_rate_deg_per_s": r.theta_rate.to_degrees(),
        "swing_amplitude_deg": r.swing_amplitude.to_degrees(),
        "released_length_m": r.length,
        "release_altitude_m": r.altitude,
        "dv_relative_to_cm_m_per_s": {"radial": r.dv_cm[0], "along_track": r.dv_cm[1], "normal": r.dv_cm[2]},
        "speed_minus_circular_m_per_s": r.dv_circular,
        "osculating_at_release": {
            "perigee_altitude_m": f.release.perigee_altitude(),
            "apogee_altitude_m": f.release.apogee_altitude(),
            "a_m": f.release.a, "e": f.release.e,
        },
        "flight_end": format!("{:?}", f.end),
        "flight_end_time_s": f.t_end,
        "flight_duration_s": f.t_end - r.t,
        "end_latitude_deg": lat, "end_longitude_deg": lon, "end_altitude_m": alt,
        "end_flight_path_angle_deg": f.flight_path_angle.to_degrees(),
        "end_relative_flight_path_angle_deg": f.relative_flight_path_angle.to_degrees(),
        "end_relative_speed_m_per_s": f.relative_speed,
        "drag_work_J_per_kg": f.w_drag,
        "ledger_residual_J_per_kg": f.ledger_residual,
        "steps": f.steps,
    });
    serde_json::to_string_pretty(&v).unwrap_or_else(|_| "{}".into()) + "\n"
}

/// A track as CSV text (time after release at `t0` (s), geodetic altitude, latitude, longitude).
pub fn track_csv(track: &[TrackPoint], t0: f64) -> String {
    let mut s = String::from("t_after_release_s,altitude_m,latitude_deg,longitude_deg\n");
    for p in track {
        let _ = writeln!(
            s,
            "{:.3},{:.3},{:.6},{:.6}",
            p.t - t0,
            p.altitude,
            p.latitude.to_degrees(),
            p.longitude.to_degrees()
        );
    }
    s
}

/// The sweep as CSV text.
pub fn sweep_csv(points: &[SweepPoint]) -> String {
    let mut s = String::from(
        "release_theta_deg,release_time_s,dv_along_track_m_per_s,dv_radial_m_per_s,osculating_perigee_altitude_m,flight_end,end_time_after_release_s,end_latitude_deg,end_longitude_deg\n",
    );
    for p in points {
        let r = &p.release;
        let (lat, lon, _) = r.flight.end_degrees();
        let _ = writeln!(
            s,
            "{:.4},{:.3},{:.4},{:.4},{:.1},{:?},{:.1},{:.4},{:.4}",
            p.theta.to_degrees(),
            r.t,
            r.dv_cm[1],
            r.dv_cm[0],
            r.flight.release.perigee_altitude(),
            r.flight.end,
            r.flight.t_end - r.t,
            lat,
            lon
        );
    }
    s
}

/// A summary of the release (for the terminal and the report): the release state, the capsule's velocity
/// relative to the centre of mass, its osculating perigee and apogee, the end of its flight (time,
/// latitude, longitude, flight-path angle and speed relative to the air) and its energy ledger.
pub fn release_text(r: &ReleaseResult) -> String {
    let f = &r.flight;
    let (lat, lon, _) = f.end_degrees();
    format!(
        "  release at t = {:.0} s: theta = {:.3} deg (swing amplitude {:.2} deg), l = {:.1} m, altitude {:.1} km; \
         capsule velocity relative to the centre of mass {:.2} m/s along-track, {:.2} m/s radial\n  \
         capsule: osculating perigee {:.1} km, apogee {:.1} km; {:?} after {:.0} s at latitude {:.3} deg, \
         longitude {:.3} deg (for the file's epoch), flight-path angle {:.3} deg and {:.0} m/s relative to the air; \
         its energy ledger closes to {:.2e} J/kg of {:.3e} J/kg drag work\n",
        r.t,
        r.theta.to_degrees(),
        r.swing_amplitude.to_degrees(),
        r.length,
        r.altitude * 1e-3,
        r.dv_cm[1],
        r.dv_cm[0],
        f.release.perigee_altitude() * 1e-3,
        f.release.apogee_altitude() * 1e-3,
        f.end,
        f.t_end - r.t,
        lat,
        lon,
        f.relative_flight_path_angle.to_degrees(),
        f.relative_speed,
        f.ledger_residual,
        f.w_drag
    )
}

/// Our value of each [`MissionQuantity`] of a flown mission (with its release, for the two that need
/// one), in the quantity's unit.
pub fn mission_quantities(
    mr: &MissionRun,
    release: Option<&ReleaseResult>,
) -> BTreeMap<MissionQuantity, f64> {
    let mut q = BTreeMap::new();
    let last = mr.run.samples.last().expect("a mission has samples");
    let end_of = |k: usize| &mr.run.samples[mr.phases[k].samples.1 - 1];
    q.insert(MissionQuantity::FirstStageLengthKm, end_of(0).l * 1e-3);
    q.insert(MissionQuantity::DeployedLengthKm, last.l * 1e-3);
    if mr.phases.len() >= 2 {
        let lock = end_of(mr.phases.len() - 2);
        q.insert(
            MissionQuantity::LeadAngleAtLockDeg,
            -sample_angle(lock).to_degrees(),
        );
    }
    q.insert(
        MissionQuantity::ReleaseAngleDeg,
        sample_angle(last).to_degrees(),
    );
    let from = mr.phases.last().map_or(0, |p| p.samples.0);
    q.insert(
        MissionQuantity::SwingAmplitudeDeg,
        mr.run.samples[from.saturating_sub(1)..]
            .iter()
            .map(|s| sample_angle(s).abs())
            .fold(0.0, f64::max)
            .to_degrees(),
    );
    q.insert(MissionQuantity::MissionDurationH, last.t / 3600.0);
    if let Some(r) = release {
        q.insert(MissionQuantity::ReleaseDvAlongTrackMPerS, r.dv_cm[1]);
        q.insert(
            MissionQuantity::CapsulePerigeeKm,
            r.flight.release.perigee_altitude() * 1e-3,
        );
    }
    q
}
