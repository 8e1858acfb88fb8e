//! `run` on a mission scenario (`kind = "mission"`): fly the phases, release the capsule, write the
//! outputs and return the summary a user reads.

use super::AnyError;
use crate::app::io::FileSet;
use crate::app::mission::{
    fly_with_progress, max_balance, phases_text, release_capsule, release_json, release_sweep,
    release_text, stage_mission, sweep_csv, track_csv,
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
            track_csv(&r).as_bytes(),
        )?;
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
