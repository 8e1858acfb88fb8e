//! `controller-study`: a chain scenario flown with the law (23) sampled at a list of periods, beside the
//! ideal loop and the linearised loop's predicted onset (issue 15, `validation/CONTROL.md`); and a time
//! history of measured against true length and rate under the scenario's `[controller]` (or, without
//! one, at the shortest period of the list).

use super::AnyError;
use crate::app::io::FileSet;
use crate::app::studies::controller::{history, period_sweep, predicted_period};
use crate::control::sampled::ControllerSpec;
use crate::scenario::Scenario;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The most periods of one sweep.
pub const MAX_PERIODS: usize = 100;

/// Run the study of the chain scenario `path`: the sweep over `periods` (s, each in [1e-3, 100]), the
/// first `history_s` seconds (in (0, 1e5]) for the time history; writes
/// `<name>_controller_periods.csv`, `<name>_controller_periods.png`, `<name>_controller_history.png`
/// into `out` (default `out/<name>`) all together, and returns a table.
pub fn controller_study(
    path: &Path,
    out: Option<PathBuf>,
    periods: &[f64],
    history_s: f64,
) -> Result<String, AnyError> {
    let sc = Scenario::load(path)?;
    let cs = sc.chain()?;
    if periods.is_empty() || periods.len() > MAX_PERIODS {
        return Err(format!(
            "--periods: give 1 to {MAX_PERIODS} periods, got {}",
            periods.len()
        )
        .into());
    }
    if let Some(p) = periods.iter().find(|p| !(1e-3..=100.0).contains(*p)) {
        return Err(format!("--periods: {p} s is outside [0.001, 100] s").into());
    }
    if !(history_s > 0.0 && history_s <= 1e5) {
        return Err(format!("--history-s: {history_s} s is outside (0, 1e5] s").into());
    }
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&sc.name));
    let base = &cs.case;
    let points = period_sweep(base, periods);
    let seg = base.spec.segment;
    let predicted: Vec<(String, f64)> = [
        (0.5 * seg, "first section at segment / 2"),
        (seg, "at segment"),
    ]
    .iter()
    .filter_map(|(l, name)| predicted_period(base, *l).map(|t| (format!("{name} = {:.0} m", l), t)))
    .collect();
    let ctl = base.controller.unwrap_or_else(|| {
        ControllerSpec::sampled_only(
            periods.iter().cloned().fold(f64::INFINITY, f64::min),
            base.spec.f_min,
        )
    });
    let (log, nominal) =
        history(base, &ctl, history_s).map_err(|e| format!("time history: {e}"))?;
    let mut csv = String::from(
        "sample_period_s,max_length_error_m,max_rate_error_m_per_s,final_length_error_m,error\n",
    );
    let mut text = String::new();
    for p in &points {
        let ts = p.period.map_or("ideal".to_string(), |t| format!("{t}"));
        match &p.result {
            Ok((a, b, c)) => {
                let _ = writeln!(csv, "{ts},{a:.9e},{b:.9e},{c:.9e},");
                let _ = writeln!(text, "  T_s = {ts}: max |l - L| = {a:.3} m, max |V_l - V| = {b:.4} m/s, final l - L = {c:.4} m");
            }
            Err(e) => {
                let _ = writeln!(csv, "{ts},,,,\"{}\"", e.replace('"', "'"));
                let _ = writeln!(text, "  T_s = {ts}: failed: {}", explain_short(e));
            }
        }
    }
    for (name, t) in &predicted {
        let _ = writeln!(text, "  predicted onset ({name}): T_c = {t:.6} s");
    }
    let mut files = FileSet::new();
    files.add(
        &dir.join(format!("{}_controller_periods.csv", sc.name)),
        csv.as_bytes(),
    )?;
    let title = sc.file.title.clone();
    let fig = dir.join(format!("{}_controller_periods.png", sc.name));
    files.add_with(&fig, |tmp| -> Result<(), AnyError> {
        crate::app::figures::controller_periods(&title, &points, &predicted, tmp)?;
        Ok(())
    })?;
    let hist = dir.join(format!("{}_controller_history.png", sc.name));
    let htitle = format!(
        "T_s = {} s, tau = {} s, q = {} m, sigma = {} m, N = {}",
        ctl.sample_period, ctl.delay, ctl.encoder_count, ctl.length_noise, ctl.rate_window
    );
    files.add_with(&hist, |tmp| -> Result<(), AnyError> {
        crate::app::figures::controller_history(&htitle, &log, &nominal, tmp)?;
        Ok(())
    })?;
    let written = files.publish()?;
    let mut s: String = written
        .iter()
        .map(|f| format!("wrote {}\n", f.display()))
        .collect();
    s.push_str(&text);
    Ok(s)
}

fn explain_short(e: &str) -> &str {
    e.lines().next().unwrap_or(e)
}
