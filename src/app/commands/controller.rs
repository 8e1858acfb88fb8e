//! `controller-study`: a chain scenario flown with the law (23) sampled at a list of periods, beside the
//! ideal loop and the linearised loop's predicted onset (issue 15, `validation/CONTROL.md`); and a time
//! history of measured against true length and rate under the scenario's `[controller]` (or, without
//! one, at the shortest period of the list).

use super::AnyError;
use crate::app::io::FileSet;
use crate::app::studies::controller::{
    delay_sweep, history, period_sweep, predicted_delay, predicted_period, PeriodPoint,
};
use crate::control::sampled::ControllerSpec;
use crate::scenario::Scenario;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The most periods of one sweep.
pub const MAX_PERIODS: usize = 100;

/// The delay sweep of the study: the delays (s, each in (0, 10]) at the sampling period `period` (s,
/// in [1e-3, 100]); no delays: no sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct DelaySweep {
    /// The delays tau, s.
    pub delays: Vec<f64>,
    /// The sampling period T_s of the sweep, s.
    pub period: f64,
}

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
    controller_study_with(
        path,
        out,
        periods,
        history_s,
        &DelaySweep {
            delays: Vec::new(),
            period: 0.05,
        },
    )
}

/// [`controller_study`] with a delay sweep: also `<name>_controller_delays.csv` and
/// `<name>_controller_delays.png` (the errors against tau at `sweep.period`, with the predicted critical
/// delays of the linearised loop) when `sweep.delays` is not empty.
pub fn controller_study_with(
    path: &Path,
    out: Option<PathBuf>,
    periods: &[f64],
    history_s: f64,
    sweep: &DelaySweep,
) -> Result<String, AnyError> {
    let mut files = FileSet::new();
    let text = controller_study_into(&mut files, path, out, periods, history_s, sweep)?;
    let written = files.publish()?;
    let mut s: String = written
        .iter()
        .map(|f| format!("wrote {}\n", f.display()))
        .collect();
    s.push_str(&text);
    Ok(s)
}

/// [`controller_study_with`] staging its files in `files` (published by the caller); returns the table.
pub fn controller_study_into(
    files: &mut FileSet,
    path: &Path,
    out: Option<PathBuf>,
    periods: &[f64],
    history_s: f64,
    sweep: &DelaySweep,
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
    if sweep.delays.len() > MAX_PERIODS {
        return Err(format!(
            "--delays: give at most {MAX_PERIODS} delays, got {}",
            sweep.delays.len()
        )
        .into());
    }
    if let Some(d) = sweep.delays.iter().find(|d| !(**d > 0.0 && **d <= 10.0)) {
        return Err(format!("--delays: {d} s is outside (0, 10] s").into());
    }
    if !(1e-3..=100.0).contains(&sweep.period) {
        return Err(format!(
            "--delay-period: {} s is outside [0.001, 100] s",
            sweep.period
        )
        .into());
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
    let delay_points = if sweep.delays.is_empty() {
        Vec::new()
    } else {
        delay_sweep(base, sweep.period, &sweep.delays)
    };
    let predicted_delays: Vec<(String, f64)> = [
        (0.5 * seg, "first section at segment / 2"),
        (seg, "at segment"),
    ]
    .iter()
    .filter_map(|(l, name)| {
        predicted_delay(base, *l, sweep.period).map(|t| (format!("{name} = {:.0} m", l), t))
    })
    .collect();
    let mut dcsv = String::from(
        "delay_s,max_length_error_m,max_rate_error_m_per_s,final_length_error_m,error\n",
    );
    if !delay_points.is_empty() {
        let _ = writeln!(text, "  delay sweep at T_s = {} s:", sweep.period);
        sweep_rows(&delay_points, "tau", &mut dcsv, &mut text);
        for (name, t) in &predicted_delays {
            let _ = writeln!(
                text,
                "  predicted critical delay ({name}): tau_c = {t:.6} s"
            );
        }
    }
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
    if !delay_points.is_empty() {
        files.add(
            &dir.join(format!("{}_controller_delays.csv", sc.name)),
            dcsv.as_bytes(),
        )?;
        let dfig = dir.join(format!("{}_controller_delays.png", sc.name));
        let period = sweep.period;
        files.add_with(&dfig, |tmp| -> Result<(), AnyError> {
            crate::app::figures::controller_delays(
                &title,
                period,
                &delay_points,
                &predicted_delays,
                tmp,
            )?;
            Ok(())
        })?;
    }
    let hist = dir.join(format!("{}_controller_history.png", sc.name));
    let htitle = format!(
        "T_s = {} s, tau = {} s, q = {} m, sigma = {} m, N = {}",
        ctl.sample_period, ctl.delay, ctl.encoder_count, ctl.length_noise, ctl.rate_window
    );
    files.add_with(&hist, |tmp| -> Result<(), AnyError> {
        crate::app::figures::controller_history(&htitle, &log, &nominal, tmp)?;
        Ok(())
    })?;
    Ok(text)
}

/// The sweep's rows: CSV (`name` of the swept value; "ideal" for the ideal law) and text.
fn sweep_rows(points: &[PeriodPoint], name: &str, csv: &mut String, text: &mut String) {
    for p in points {
        let x = p.period.map_or("ideal".to_string(), |t| format!("{t}"));
        match &p.result {
            Ok((a, b, c)) => {
                let _ = writeln!(csv, "{x},{a:.9e},{b:.9e},{c:.9e},");
                let _ = writeln!(text, "  {name} = {x}: max |l - L| = {a:.3} m, max |V_l - V| = {b:.4} m/s, final l - L = {c:.4} m");
            }
            Err(e) => {
                let _ = writeln!(csv, "{x},,,,\"{}\"", e.replace('"', "'"));
                let _ = writeln!(text, "  {name} = {x}: failed: {}", explain_short(e));
            }
        }
    }
}

fn explain_short(e: &str) -> &str {
    e.lines().next().unwrap_or(e)
}

/// The section of `REPORT.md` on the sampled controller and the gain design (issue 15), for
/// `reproduce`: the controller study (periods, delays, history) and the gain design of the case named
/// by `claims/controller.toml` of the cases folder, their figures in `controller/` of the figures
/// folder, and the claims with computed verdicts (the boundary predicted by the linearised loop against
/// the bisected simulation, in T_s and in tau; the designed gains' 95th percentile against the paper's).
pub fn reproduce_section(
    files: &mut FileSet,
    cases: &Path,
    figures: &Path,
) -> Result<String, AnyError> {
    use crate::app::commands::gains::{design_gains_into, GainOptions};
    use crate::app::studies::controller::{delay_boundary, period_boundary};
    use crate::scenario::claims::Claims;
    use crate::scenario::Quantity;
    let claims = Claims::load(&cases.join("claims").join("controller.toml"))?;
    let [case] = claims.file.cases.as_slice() else {
        return Err(format!("{}: cases must name one chain scenario", claims.path).into());
    };
    let path = cases.join(case);
    let dir = figures.join("controller");
    let periods = [
        0.01, 0.02, 0.04, 0.06, 0.07, 0.08, 0.1, 0.2, 0.5, 1.0, 2.0, 4.0, 8.0,
    ];
    let sweep = DelaySweep {
        delays: vec![0.002, 0.005, 0.01, 0.0125, 0.015, 0.02, 0.03, 0.05, 0.1],
        period: 0.05,
    };
    let study = controller_study_into(files, &path, Some(dir.clone()), &periods, 120.0, &sweep)?;
    let o = GainOptions {
        runs: 40,
        validation_runs: 200,
        sampled_runs: 10,
        search: crate::design::gains::SearchSettings {
            max_iters: 20,
            ..Default::default()
        },
        ..GainOptions::default()
    };
    let (gains_text, g) = design_gains_into(files, &path, Some(dir), &o)?;
    let sc = Scenario::load(&path)?;
    let base = sc.chain()?.case;
    let pb = period_boundary(&base).map_err(|e| format!("boundary in T_s: {e}"))?;
    let db =
        delay_boundary(&base, 0.05, (0.005, 0.03)).map_err(|e| format!("boundary in tau: {e}"))?;
    let mut ours = std::collections::BTreeMap::new();
    ours.insert(
        Quantity::SampledOnsetPeriodOutsidePrediction,
        pb.outside() / pb.predicted.0.min(pb.predicted.1),
    );
    ours.insert(
        Quantity::SampledCriticalDelayOutsidePrediction,
        db.outside(),
    );
    ours.insert(
        Quantity::DesignedOverPaperGainsP95,
        g.fresh[1].length_percentile(95.0) / g.fresh[0].length_percentile(95.0),
    );
    let mut s = format!(
        "## The sampled controller and the feedback gains (issue 15)\n\n\
         Generated by `reproduce` (also `controller-study` and `design-gains`); case `{case}`; discussion in \
         `validation/CONTROL.md`. Figures in `figures/controller/`. Tests: `tests/val_controller.rs`, \
         `tests/val_loop_stability.rs`, `tests/val_gains.rs`.\n\n\
         Stability boundary (two points from l = 2 km, ideal separation, 300 s, exact measurements, rate over \
         one sample): in T_s, predicted {:.6} .. {:.6} s (first section 2000 .. {:.0} m), simulated {:.6} s; in \
         tau at T_s = 0.05 s, predicted {:.6} .. {:.6} s, simulated {:.6} s.\n\n",
        pb.predicted.0, pb.predicted.1, pb.l_last, pb.simulated, db.predicted.0, db.predicted.1, db.simulated
    );
    s.push_str(&crate::app::report::paper_table(&claims.file.paper, &ours));
    s.push_str("\n```text\n");
    s.push_str(study.trim_end());
    s.push('\n');
    s.push_str(gains_text.trim_end());
    s.push_str("\n```\n\n");
    Ok(s)
}
