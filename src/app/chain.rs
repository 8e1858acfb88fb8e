//! Running a chain scenario from the command line and writing its results: the time series (end bodies,
//! errors against the nominal program, energy balance), the insertion log, the positions of all points,
//! and a summary with the paper's error measures; our values of the chain quantities the paper reports.

use super::io::{FileSet, WriteError};
use crate::chain::case::{CaseError, ChainCase};
use crate::chain::measures::{end_body_relative, errors, nominal_end_body_relative, swing};
use crate::chain::measures::{to_orbital, ChainErrors, Swing};
use crate::chain::simulate::{ChainRun, ChainSpec};
use crate::control::program::NominalProgram;
use crate::scenario::{ChainScenario, Quantity};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Run a chain case with a progress bar on a terminal (indicatif draws nothing when stderr is not one).
pub fn run_with_progress(case: &ChainCase) -> Result<(NominalProgram<'_>, ChainRun), CaseError> {
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "chain {bar:40} {percent:>3}% simulated, {elapsed} elapsed, eta {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    // the bar moves in permille: set it only when that changes (the callback runs after every step, and
    // `set_position` was 1.5-3 % of a Verlet run)
    let mut shown = u64::MAX;
    let res = case.run(|t, t_end| {
        let pos = (1000.0 * t / t_end) as u64;
        if pos != shown {
            shown = pos;
            bar.set_position(pos);
        }
    });
    bar.finish_and_clear();
    res
}

/// Our values of the chain quantities ([`Quantity`] of kind `Chain`) from the two runs of a chain
/// scenario: with ideal separation and as written (with its separation error).
pub fn chain_quantities(
    ideal: (&ChainErrors, &Swing),
    perturbed: (&ChainErrors, &Swing),
) -> BTreeMap<Quantity, f64> {
    let (ei, _) = ideal;
    let (ep, sp) = perturbed;
    BTreeMap::from([
        (
            Quantity::IdealFinalLengthErrorAbsM,
            ei.final_length_error_m.abs(),
        ),
        (
            Quantity::IdealFinalRateErrorAbsMPerS,
            ei.final_rate_error_m_per_s.abs(),
        ),
        (Quantity::IdealMaxLengthErrorM, ei.max_length_error_m),
        (Quantity::IdealMaxRateErrorMPerS, ei.max_rate_error_m_per_s),
        (Quantity::IdealEndBodyOffsetKm, ei.end_body_offset_m * 1e-3),
        (
            Quantity::FinalLengthErrorAbsM,
            ep.final_length_error_m.abs(),
        ),
        (Quantity::MaxLengthErrorM, ep.max_length_error_m),
        (Quantity::MaxRateErrorMPerS, ep.max_rate_error_m_per_s),
        (Quantity::EndBodyOffsetKm, ep.end_body_offset_m * 1e-3),
        (Quantity::FinalSwingInPlaneDeg, sp.in_plane_rad.to_degrees()),
        (
            Quantity::MaxCmAltitudeDeviationKm,
            ei.max_cm_altitude_deviation_m
                .max(ep.max_cm_altitude_deviation_m)
                * 1e-3,
        ),
    ])
}

/// The measures of one run: errors and swing.
pub fn measures(spec: &ChainSpec, p: &NominalProgram<'_>, run: &ChainRun) -> (ChainErrors, Swing) {
    (errors(spec, p, run), swing(run, spec.orbit.omega()))
}

/// Stage the outputs of a chain run in `dir`: `<name>_chain.csv` ([`series_csv`]), `<name>_insertions.csv`,
/// `<name>_points.csv`, `<name>_chain_summary.json`. Returns the errors (for the caller's summary line).
pub fn stage_chain(
    files: &mut FileSet,
    dir: &Path,
    sc: &crate::scenario::Scenario,
    cs: &ChainScenario,
    prog: &NominalProgram<'_>,
    run: &ChainRun,
) -> Result<ChainErrors, WriteError> {
    let errs = errors(&cs.case.spec, prog, run);
    let summary = serde_json::json!({
        "title": sc.file.title, "scenario": sc.path, "points_final": run.samples.last().map(|s| s.n),
        "insertions": run.insertions.len(), "mechanism_switches": run.switches.len(), "steps": run.steps,
        "errors": errs,
    });
    let name = &sc.name;
    let texts = [
        (
            dir.join(format!("{name}_chain.csv")),
            series_csv(&cs.case.spec, prog, run),
        ),
        (
            dir.join(format!("{name}_insertions.csv")),
            insertions_csv(run),
        ),
        (dir.join(format!("{name}_points.csv")), points_csv(run)),
        (
            dir.join(format!("{name}_chain_summary.json")),
            serde_json::to_string_pretty(&summary).unwrap_or_else(|_| "{}".into()) + "\n",
        ),
    ];
    for (f, text) in &texts {
        files.add(f, text.as_bytes())?;
    }
    Ok(errs)
}

/// The time series as CSV text (fixed format, units in the header).
pub fn series_csv(spec: &ChainSpec, p: &NominalProgram<'_>, run: &ChainRun) -> String {
    let rc = spec.orbit.radius();
    let e0 = run.samples[0].energy;
    let mut s = String::from(
        "# chain model: body 2 relative to body 1 in the orbital axes of the centre of mass (x radial, y along-track, z normal)\n\
         t_s,n_points,l_m,V_l_m_per_s,L_nominal_m,V_nominal_m_per_s,dL_m,dV_m_per_s,T0_N,mode,\
         x21_m,y21_m,z21_m,x21_nominal_m,y21_nominal_m,z21_nominal_m,cm_altitude_deviation_m,\
         energy_J,work_brake_J,work_rest_J,insertions_energy_J,balance_residual_J\n",
    );
    // 21 numbers of 18-19 characters and the mode per line
    s.reserve(run.samples.len() * 420);
    for smp in &run.samples {
        let q = p.at(smp.t);
        let vn = if smp.t > p.t_end() { 0.0 } else { q.v() };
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
        // written into the one buffer (`write!` to a String cannot fail): no string per value
        for v in vals {
            let _ = write!(s, "{:.12e},", v + 0.0);
        }
        let _ = write!(s, "{:?}", smp.mode);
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
            smp.energy + smp.w_brake + smp.w_rest + smp.w_drag - smp.w_insert - e0,
        ];
        for v in rest {
            let _ = write!(s, ",{:.12e}", v + 0.0);
        }
        s.push('\n');
    }
    s
}

/// The insertion log as CSV text.
pub fn insertions_csv(run: &ChainRun) -> String {
    let mut s = String::from(
        "t_s,n_after,tension_before_N,tension_inner_after_N,tension_outer_after_N,kinetic_energy_change_J,elastic_energy_change_J,momentum_change_kg_m_per_s,mass_change_kg,cm_translation_m\n",
    );
    for r in &run.insertions {
        s.push_str(&format!(
            "{:.12e},{},{:.12e},{:.12e},{:.12e},{:.12e},{:.12e},{:.12e},{:.12e},{:.12e}\n",
            r.t,
            r.n_after,
            r.tension_before,
            r.tension_after.0,
            r.tension_after.1,
            r.kinetic_energy_change,
            r.elastic_energy_change,
            r.momentum_change,
            r.mass_change,
            r.translation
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
            let _ = writeln!(
                s,
                "{:.12e},{k},{:.12e},{:.12e},{:.12e}",
                smp.t,
                d[0] + 0.0,
                d[1] + 0.0,
                d[2] + 0.0
            );
        }
    }
    s
}
