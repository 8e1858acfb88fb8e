//! `run` on a mission scenario (`kind = "mission"`): fly the phases, release the capsule, write the
//! outputs and return the summary a user reads.

use super::studies::figure;
use super::AnyError;
use crate::app::io::FileSet;
use crate::app::mission::{
    cut_tether, fly_with_progress, max_balance, phases_text, release_capsule, release_json,
    release_sweep, release_text, stage_mission, sweep_csv, tether_cut_json, tether_cut_text,
    track_csv,
};
use crate::chain::environment::R_EQ_EARTH;
use crate::scenario::Scenario;
use std::fmt::Write as _;
use std::path::Path;

/// Fly the mission of `sc`, stage its files in `dir` and return the summary text.
pub fn run_command(sc: &Scenario, dir: &Path, files: &mut FileSet) -> Result<String, AnyError> {
    let ms = sc.mission()?;
    let mr = fly_with_progress(&ms).map_err(|e| format!("{}: {e}", sc.path))?;
    stage_mission(files, dir, &sc.name, &mr, R_EQ_EARTH)?;
    files.add(
        &dir.join(format!("{}_insertions.csv", sc.name)),
        crate::app::chain::insertions_csv(&mr.run).as_bytes(),
    )?;
    let mut text = phases_text(&mr);
    let _ = writeln!(
        text,
        "  {} steps, {} insertions, {} mechanism switches; energy balance residual at most {:.3e} J",
        mr.run.steps,
        mr.run.insertions.len(),
        mr.run.switches.len(),
        max_balance(&mr.run)
    );
    if let Some(rs) = &ms.release {
        let from = mr.phases.last().map_or(0, |p| p.samples.0);
        let r = release_capsule(&ms.mission.first.spec, &mr.run, from, rs)
            .map_err(|e| format!("{}: release: {e}", sc.path))?;
        text.push_str(&release_text(&r));
        files.add(
            &dir.join(format!("{}_release.json", sc.name)),
            release_json(&r).as_bytes(),
        )?;
        files.add(
            &dir.join(format!("{}_capsule_track.csv", sc.name)),
            track_csv(&r.flight.track, r.t).as_bytes(),
        )?;
        if let Some(tc) = &rs.tether_cut {
            let c = cut_tether(&ms.mission.first.spec, &mr, rs, tc)
                .map_err(|e| format!("{}: tether cut: {e}", sc.path))?;
            text.push_str(&tether_cut_text(&c));
            files.add(
                &dir.join(format!("{}_tether_cut.json", sc.name)),
                tether_cut_json(&c).as_bytes(),
            )?;
            files.add(
                &dir.join(format!("{}_tether_cut_track.csv", sc.name)),
                track_csv(&c.flight.track, c.t).as_bytes(),
            )?;
        }
        if !rs.sweep.is_empty() {
            let sweep = release_sweep(&ms, &mr, rs)
                .map_err(|e| format!("{}: release sweep: {e}", sc.path))?;
            files.add(
                &dir.join(format!("{}_release_sweep.csv", sc.name)),
                sweep_csv(&sweep).as_bytes(),
            )?;
        }
    }
    Ok(text)
}

/// The missions section of `validation/REPORT.md` (`reproduce`): every mission scenario of the folder
/// `missions` flown, its capsule released and its release angle swept; the figures into
/// `figures/missions/`; the phases, the release and the flight facts beside our values (facts to
/// compare with: the difference is given, no verdict). No section when the folder does not exist.
pub fn reproduce_section(
    files: &mut FileSet,
    missions: &Path,
    figures: &Path,
) -> Result<String, AnyError> {
    use crate::app::figures::mission::{
        capsule_flight, mission_history, mission_swing, release_sweep as sweep_fig,
    };
    use crate::app::mission::mission_quantities;
    if !missions.is_dir() {
        return Ok(String::new());
    }
    let mut paths: Vec<std::path::PathBuf> = match std::fs::read_dir(missions) {
        Ok(d) => d
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect(),
        Err(e) => return Err(format!("cannot read {}: {e}", missions.display()).into()),
    };
    paths.sort();
    let mut md = String::from(
        "## Missions (issue 16): multi-phase flights and release\n\n\
         Each scenario of `missions/` flown by `tether-deploy run` (its phases one after the other on the chain \
         model, the stage programs designed at each phase's start by the project's own tools), the capsule \
         released at the end of the last phase and flown to the interface with J2 and drag \
         (`chain::release`), and the release angle swept (the last phase flown again to each angle).\n\n",
    );
    let dir = figures.join("missions");
    for path in &paths {
        let sc = Scenario::load(path)?;
        let ms = sc.mission()?;
        let t0 = std::time::Instant::now();
        let mr = fly_with_progress(&ms).map_err(|e| format!("{}: {e}", sc.path))?;
        let cpu = t0.elapsed().as_secs_f64();
        let from = mr.phases.last().map_or(0, |p| p.samples.0);
        let release = match &ms.release {
            None => None,
            Some(rs) => Some(
                release_capsule(&ms.mission.first.spec, &mr.run, from, rs)
                    .map_err(|e| format!("{}: release: {e}", sc.path))?,
            ),
        };
        let sweep = match &ms.release {
            Some(rs) if !rs.sweep.is_empty() => {
                release_sweep(&ms, &mr, rs).map_err(|e| format!("{}: sweep: {e}", sc.path))?
            }
            _ => Vec::new(),
        };
        let name = &sc.name;
        let title = &sc.file.title;
        let short = "YES2-class";
        let f_hist = dir.join(format!("{name}_history.png"));
        figure(files, &f_hist, |p| {
            mission_history(short, &mr, R_EQ_EARTH, release.as_ref(), p)
        })?;
        let f_swing = dir.join(format!("{name}_swing.png"));
        figure(files, &f_swing, |p| mission_swing(short, &mr, 1, p))?;
        let _ = writeln!(
            md,
            "### {title}\n\n`{}`: {}\n",
            sc.path, sc.file.description
        );
        let _ = writeln!(
            md,
            "| phase | name | start (s) | end (s) | duration (s) | ended by | design | max dL vs its program (m) |\n|---|---|---|---|---|---|---|---|"
        );
        for (k, p) in mr.phases.iter().enumerate() {
            let design: Vec<String> = p
                .design
                .iter()
                .map(|(n, v)| format!("{n} = {v:.4}"))
                .collect();
            let _ = writeln!(
                md,
                "| {k} | {} | {:.0} | {:.0} | {:.0} | {} | {} | {:.3} |",
                p.name,
                p.t_start,
                p.t_end,
                p.t_end - p.t_start,
                if p.by_event {
                    "its end event"
                } else if p.program_end.is_some() {
                    "its program's end"
                } else {
                    "its duration"
                },
                design.join(", "),
                p.max_errors.0
            );
        }
        let _ = writeln!(
            md,
            "\n{} steps, {} insertions, {} mechanism switches; energy balance residual at most {:.3e} J over the mission; \
             {:.1} s to fly (one core, as measured by this run).\n",
            mr.run.steps,
            mr.run.insertions.len(),
            mr.run.switches.len(),
            max_balance(&mr.run),
            cpu
        );
        if let Some(r) = &release {
            let _ = writeln!(md, "{}\n", release_text(r).trim_end());
            let cut = match ms.release.as_ref().and_then(|rs| rs.tether_cut.as_ref()) {
                None => None,
                Some(tc) => {
                    let rs = ms.release.as_ref().expect("a tether cut has a release");
                    Some(
                        cut_tether(&ms.mission.first.spec, &mr, rs, tc)
                            .map_err(|e| format!("{}: tether cut: {e}", sc.path))?,
                    )
                }
            };
            if let Some(c) = &cut {
                let _ = writeln!(
                    md,
                    "The alternative: the tether cut at the same instant (`[release.tether_cut]`, `chain::tether_flight`), \
                     the end body flying on with the tether beyond the cut, its links, J2 and the drag of every link:\n\n{}\n",
                    tether_cut_text(c).trim_end()
                );
            }
            let f_cap = dir.join(format!("{name}_capsule.png"));
            figure(files, &f_cap, |p| capsule_flight(short, r, cut.as_ref(), p))?;
            let _ = writeln!(md, "Figures: `figures/missions/{name}_history.png`, `{name}_swing.png`, `{name}_capsule.png`{}.\n",
                if sweep.is_empty() { "" } else { ", `{name}_release_sweep.png`" }.replace("{name}", name));
            if !sweep.is_empty() {
                let f_sw = dir.join(format!("{name}_release_sweep.png"));
                let rs = ms.release.as_ref().expect("a sweep has a release");
                figure(files, &f_sw, |p| {
                    sweep_fig(short, &sweep, r, rs.interface_altitude, p)
                })?;
                let _ = writeln!(
                    md,
                    "Sensitivity of the capsule's perigee to the release angle:\n\n| release theta (deg) | dv along-track (m/s) | dv radial (m/s) | osculating perigee (km) | end | latitude (deg) | longitude (deg) |\n|---|---|---|---|---|---|---|"
                );
                for p in &sweep {
                    let (la, lo, _) = p.release.flight.end_degrees();
                    let _ = writeln!(
                        md,
                        "| {:.1} | {:.2} | {:.2} | {:.1} | {:?} | {:.3} | {:.3} |",
                        p.theta.to_degrees(),
                        p.release.dv_cm[1],
                        p.release.dv_cm[0],
                        p.release.flight.release.perigee_altitude() * 1e-3,
                        p.release.flight.end,
                        la,
                        lo
                    );
                }
                md.push('\n');
            }
        }
        if !ms.facts.is_empty() {
            let q = mission_quantities(&mr, release.as_ref());
            let _ = writeln!(
                md,
                "Flight facts beside our values. These are facts to compare with, not claims the model must reproduce: \
                 the stage programs are our designs aimed at them, and no verdict is computed.\n\n\
                 | fact | flight | ours | ours - flight | unit | source |\n|---|---|---|---|---|---|"
            );
            for f in &ms.facts {
                let ours = q.get(&f.ours).copied().unwrap_or(f64::NAN);
                let _ = writeln!(
                    md,
                    "| {} | {} | {:.3} | {:+.3} | {} | {} |",
                    f.name,
                    f.value,
                    ours,
                    ours - f.value,
                    f.unit,
                    f.source
                );
            }
            md.push('\n');
        }
    }
    Ok(md)
}

/// The low-orbit section of `validation/REPORT.md` (`reproduce`): the paper's law (24) case flown at
/// 280 km (the scenarios `*.toml` of `folder`, `validation/environment/`: central field, J2, J2 and
/// drag), with the paper's error measures of each and the time each run took. No section when the
/// folder does not exist.
pub fn low_orbit_section(folder: &Path) -> Result<String, AnyError> {
    use crate::app::chain::{measures, run_with_progress};
    if !folder.is_dir() {
        // a report written elsewhere (a copy of the cases) without the low-orbit scenarios
        return Ok(String::new());
    }
    let mut paths: Vec<std::path::PathBuf> = std::fs::read_dir(folder)
        .map_err(|e| format!("cannot read {}: {e}", folder.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    paths.sort();
    let mut md = String::from(
        "## Low orbits (issue 16): the paper's law (24) case at 280 km\n\n\
         The program of Figs. 2 and 5a (designed for a circular 280 km orbit in a central field) flown by the chain \
         with its feedback (23), ideal separation, at 280 km on YES2's inclination, in a central field, with J2, and \
         with J2 and drag (`validation/ENVIRONMENT.md`):\n\n\
         | scenario | final l - L (m) | max abs(l - L) (m) | end body offset (m) | final swing (deg) | max centre of mass altitude deviation (km) | drag work (J) | energy balance residual (J) | steps | time (s) |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    for path in &paths {
        let sc = Scenario::load(path)?;
        let cs = sc.chain()?;
        let t0 = std::time::Instant::now();
        let (prog, run) = run_with_progress(&cs.case).map_err(|e| super::explain_chain(&sc, &e))?;
        let cpu = t0.elapsed().as_secs_f64();
        let (e, s) = measures(&cs.case.spec, &prog, &run);
        let w = run.samples.last().map_or(0.0, |s| s.w_drag);
        let _ = writeln!(
            md,
            "| `{}` | {:.3} | {:.3} | {:.1} | {:.3} | {:.3} | {:.4e} | {:.3e} | {} | {:.2} |",
            sc.name,
            e.final_length_error_m,
            e.max_length_error_m,
            e.end_body_offset_m,
            s.in_plane_rad.to_degrees(),
            e.max_cm_altitude_deviation_m * 1e-3,
            w,
            e.energy_balance_residual_j,
            run.steps,
            cpu
        );
    }
    md.push_str(
        "\nThe times are of this run of `reproduce` (one core; they vary with the machine's load); the same step \
         counts at each tolerance make them comparable.\n\n",
    );
    Ok(md)
}
