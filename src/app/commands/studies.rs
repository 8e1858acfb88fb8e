//! The study subcommands of the command line (`converge`, `sweep`, `monte-carlo`, `work-precision`):
//! read a chain scenario, run the study with a progress bar on a terminal, write CSV (units in the
//! headers), a JSON summary and a figure, and return a Markdown summary for the report.

use super::{explain_study, AnyError};
use crate::app::io::FileSet;
use crate::app::studies::convergence::{convergence, Convergence};
use crate::app::studies::monte_carlo::{monte_carlo_runs, MonteCarloSpec};
use crate::app::studies::sweep::{sweep, SweepCase, SweepParam};
use crate::app::studies::work_precision::{work_precision, work_precision_csv, WorkPoint};
use crate::app::studies::{outcomes_csv, progress_bar, Measure, Variant, OUTCOME_COLUMNS};
use crate::chain::simulate::ChainMethod;
use crate::scenario::{ChainScenario, LawSection, Scenario, ScenarioKind};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Load a chain scenario, or say why not.
/// With `method`, the scenario's integration method is replaced by it (the studies' `--method`).
pub fn load_chain(
    path: &Path,
    method: Option<ChainMethod>,
) -> Result<(Scenario, ChainScenario), AnyError> {
    let sc = Scenario::load(path)?;
    if sc.file.kind != ScenarioKind::Chain {
        return Err(format!(
            "{}: the studies need a chain scenario (kind = \"chain\"), this one is {:?}",
            path.display(),
            sc.file.kind
        )
        .into());
    }
    let mut cs = sc.chain()?;
    if let Some(m) = method {
        if matches!(m, ChainMethod::Verlet { .. }) && cs.case.spec.params.damping > 0.0 {
            return Err(format!(
                "{}: method Verlet needs undamped links (chain.damping_N_s = {})",
                path.display(),
                cs.case.spec.params.damping
            )
            .into());
        }
        cs.case.spec.method = m;
    }
    Ok((sc, cs))
}

fn write(files: &mut FileSet, path: &Path, text: &str) -> Result<(), AnyError> {
    files.add(path, text.as_bytes())?;
    Ok(())
}

/// Stage a figure drawn by `draw` at a temporary path.
pub(crate) fn figure(
    files: &mut FileSet,
    path: &Path,
    draw: impl FnOnce(&Path) -> Result<(), crate::app::plot::PlotError>,
) -> Result<(), AnyError> {
    files.add_with(path, |tmp| -> Result<(), AnyError> {
        draw(tmp)?;
        Ok(())
    })
}

/// "law (24)" or "relay law (27)": the law of a chain scenario's program.
pub fn law_label(cs: &ChainScenario) -> &'static str {
    match cs.law_section {
        LawSection::Law24 { .. } => "law (24)",
        LawSection::Relay27 { .. } => "relay law (27)",
    }
}

fn num(v: f64) -> String {
    crate::app::plot::format_number(v, 4)
}

/// Convergence of a chain scenario (as written and with ideal separation when it has a direction
/// error) in the segment length; writes `<name>_convergence.csv/.json` into `data_dir` and
/// `<name>_convergence.png` into `fig_dir`.
pub fn converge_command(
    files: &mut FileSet,
    path: &Path,
    segments_m: &[f64],
    method: Option<ChainMethod>,
    data_dir: &Path,
    fig_dir: &Path,
) -> Result<(String, Vec<(String, Convergence)>), AnyError> {
    let (sc, cs) = load_chain(path, method)?;
    let case = &cs.case;
    let mut cases = vec![(
        format!(
            "separation error {:.0} deg",
            case.direction_errors().0.to_degrees()
        ),
        case.separation,
    )];
    if case.separation != case.ideal_separation() {
        cases.insert(0, ("ideal separation".into(), case.ideal_separation()));
    }
    let bar = progress_bar(segments_m.len() * cases.len(), "converge");
    let mut results = Vec::new();
    let mut csv = format!("case,segment_m,{OUTCOME_COLUMNS}\n");
    // both cases at once, so that the short runs of one fill the cores while the other's finest runs
    let bases: Vec<_> = cases
        .iter()
        .map(|(_, sep)| {
            let mut base = case.clone();
            base.separation = *sep;
            base
        })
        .collect();
    let studies: Vec<Result<Convergence, crate::app::studies::StudyError>> = {
        use rayon::prelude::*;
        bases
            .par_iter()
            .map(|b| convergence(b, segments_m, &|| bar.inc(1)))
            .collect()
    };
    for ((label, _), c) in cases.iter().zip(studies) {
        let c = c.map_err(|e| explain_study(&sc, e))?;
        let rows = outcomes_csv("segment_m", &c.segments, &c.outcomes);
        for line in rows.lines().skip(1) {
            let _ = writeln!(csv, "{label},{line}");
        }
        results.push((label.clone(), c));
    }
    bar.finish_and_clear();
    let json = serde_json::json!({
        "scenario": sc.path,
        "cases": results.iter().map(|(l, c)| serde_json::json!({"case": l, "segments_m": c.segments, "fits": c.fits})).collect::<Vec<_>>(),
    });
    write(
        files,
        &data_dir.join(format!("{}_convergence.csv", sc.name)),
        &csv,
    )?;
    write(
        files,
        &data_dir.join(format!("{}_convergence.json", sc.name)),
        &(serde_json::to_string_pretty(&json)? + "\n"),
    )?;
    let fig = fig_dir.join(format!("{}_convergence.png", sc.name));
    let refs: Vec<(String, &Convergence)> = results.iter().map(|(l, c)| (l.clone(), c)).collect();
    figure(files, &fig, |p| crate::app::figures::convergence(&refs, p))?;
    let mut md = String::new();
    let _ = writeln!(
        md,
        "Convergence of `{}` in the segment length (figure `{}`; data `{}_convergence.csv`). Rate p and \
         limit Q* by Richardson extrapolation from the three finest lengths; 'err' is |Q(finest) - Q*|.\n",
        sc.name,
        fig.display(),
        sc.name
    );
    for (label, c) in &results {
        let _ = writeln!(md, "**{label}**\n");
        let mut head = String::from("| measure |");
        let mut sep = String::from("|---|");
        for s in &c.segments {
            let _ = write!(head, " {} km |", s * 1e-3);
            sep.push_str("---|");
        }
        head.push_str(" rate p | limit Q* | err |");
        sep.push_str("---|---|---|");
        let _ = writeln!(md, "{head}\n{sep}");
        for (m, (_, fit)) in Measure::STUDIED.iter().zip(&c.fits) {
            let mut row = format!("| `{}` ({}) |", m.name(), m.unit());
            for o in &c.outcomes {
                let _ = write!(row, " {} |", num(o.measure(*m)));
            }
            let _ = write!(
                row,
                " {} | {} | {} |",
                fit.rate.map_or("-".into(), |p| format!("{p:.2}")),
                fit.limit.map_or("-".into(), num),
                fit.finest_error.map_or("-".into(), num)
            );
            let _ = writeln!(md, "{row}");
        }
        let cost: f64 = c.outcomes.iter().map(|o| o.wall_s).sum();
        let _ = writeln!(
            md,
            "\nSteps: {}; computing time {:.0} s in all (one core per run).\n",
            c.outcomes
                .iter()
                .map(|o| o.steps.to_string())
                .collect::<Vec<_>>()
                .join(", "),
            cost
        );
    }
    Ok((md, results))
}

/// A sweep of one parameter over `values`; writes `<name>_sweep_<param>.csv` and the figure.
pub fn sweep_command(
    files: &mut FileSet,
    paths: &[PathBuf],
    param: SweepParam,
    values: &[f64],
    method: Option<ChainMethod>,
    data_dir: &Path,
    fig_path: &Path,
) -> Result<(String, Vec<SweepCase>), AnyError> {
    let bar = progress_bar(values.len() * paths.len(), "sweep");
    let mut cases = Vec::new();
    let mut md = String::new();
    for path in paths {
        let (sc, mut cs) = load_chain(path, method)?;
        if param != SweepParam::InPlane {
            // the other sweeps are made about the ideal in-plane direction: the paper's claims on m_i and
            // V0 are about the nominal deployment, and the out-of-plane error is studied alone
            cs.case.separation.d_theta = cs.case.deployment.initial.theta;
        }
        let os =
            sweep(&cs.case, param, values, &|| bar.inc(1)).map_err(|e| explain_study(&sc, e))?;
        write(
            files,
            &data_dir.join(format!("{}_sweep_{}.csv", sc.name, param.column())),
            &outcomes_csv(param.column(), values, &os),
        )?;
        let _ = writeln!(
            md,
            "| `{}` | {} |",
            sc.name,
            [
                Measure::FinalLengthError,
                Measure::MaxLengthError,
                Measure::EndBodyOffset,
                Measure::SwingInPlane
            ]
            .iter()
            .map(|&m| {
                let v: Vec<f64> = os.iter().map(|o| o.measure(m)).collect();
                let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
                let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                format!("{} .. {}", num(lo), num(hi))
            })
            .collect::<Vec<_>>()
            .join(" | ")
        );
        cases.push((law_label(&cs).to_string(), values.to_vec(), os));
    }
    bar.finish_and_clear();
    let table = format!(
        "Sweep of {} over [{}, {}] ({} values; figure `{}`): ranges of the measures over the sweep.\n\n\
         | scenario | final l - L (m) | max abs(l - L) (m) | end point offset (m) | final swing (deg) |\n|---|---|---|---|---|\n{md}",
        param.axis(),
        num(values[0]),
        num(*values.last().unwrap_or(&values[0])),
        values.len(),
        fig_path.display()
    );
    figure(files, fig_path, |p| {
        crate::app::figures::sweep(param.axis(), &cases, p)
    })?;
    Ok((table, cases))
}

/// The Monte Carlo study of the scenario's `[monte_carlo]` section (or `runs`, `seed` overriding it):
/// the CSV (one row per run, failed runs with their error), the JSON of the percentiles and the figure;
/// with `shard`, only that shard's runs, written as a shard file for `merge`
/// ([`super::campaign`]), and nothing at all if a complete shard file of the same campaign is already there.
#[allow(clippy::too_many_arguments)]
pub fn monte_carlo_command(
    files: &mut FileSet,
    path: &Path,
    runs: Option<usize>,
    seed: Option<u64>,
    method: Option<ChainMethod>,
    shard: Option<super::campaign::Shard>,
    data_dir: &Path,
    fig_dir: &Path,
) -> Result<String, AnyError> {
    use super::campaign::{campaign, shard_complete, stage_outputs, stage_shard, ShardHeader};
    let (sc, cs) = load_chain(path, method)?;
    let mut spec: MonteCarloSpec = cs.monte_carlo.ok_or_else(|| {
        format!(
            "{}: no [monte_carlo] section (runs, seed, distribution, V0_spread_m_per_s, d_theta_spread_deg, d_beta_spread_deg)",
            path.display()
        )
    })?;
    if let Some(r) = runs {
        spec.runs = r;
    }
    if let Some(s) = seed {
        spec.seed = s;
    }
    spec.validate()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let camp = campaign(&sc.name, &bytes, &spec, &cs.case.spec.method.label());
    let range = shard.map_or(0..spec.runs, |s| s.range(spec.runs));
    if let Some(s) = shard {
        if shard_complete(data_dir, &camp, s) {
            return Ok(format!(
                "shard {}/{} of `{}` (runs {}..{}) is already complete in {}\n",
                s.k,
                s.n,
                sc.name,
                range.start,
                range.end,
                data_dir.display()
            ));
        }
    }
    let bar = progress_bar(range.len(), "monte-carlo");
    let t0 = std::time::Instant::now();
    let mc = monte_carlo_runs(&cs.case, &spec, range.clone(), &|| bar.inc(1))
        .map_err(|e| explain_study(&sc, e))?;
    let wall = t0.elapsed().as_secs_f64();
    bar.finish_and_clear();
    if let Some(s) = shard {
        let header = ShardHeader {
            campaign: camp,
            shard: s.k,
            shards: s.n,
            first: range.start,
            end: range.end,
        };
        let f = stage_shard(files, data_dir, &header, &mc.runs)?;
        return Ok(format!(
            "shard {}/{} of `{}`: runs {}..{} ({} failed) in {:.1} s on {} threads; {}\n",
            s.k,
            s.n,
            sc.name,
            range.start,
            range.end,
            mc.failures(),
            wall,
            rayon::current_num_threads(),
            f.display()
        ));
    }
    let table = stage_outputs(
        files,
        &sc.name,
        &spec,
        mc.runs.into_iter().map(Ok),
        data_dir,
        fig_dir,
    )?;
    Ok(format!(
        "Monte Carlo of `{}`: {} runs, seed {}, {:?} spreads V0 {} m/s, in-plane {} deg, out-of-plane {} deg \
         about the nominal separation (figure `{}_monte_carlo.png`, data `{}_monte_carlo.csv`; {:.1} s on \
         {} threads).\n\n{table}",
        sc.name,
        spec.runs,
        spec.seed,
        spec.spread,
        spec.v0_spread,
        spec.d_theta_spread_deg,
        spec.d_beta_spread_deg,
        sc.name,
        sc.name,
        wall,
        rayon::current_num_threads()
    ))
}

/// The fractions of the stability limit at which the Verlet method enters the work-precision comparison.
pub const VERLET_FRACTIONS: [f64; 4] = [0.5, 0.25, 0.125, 0.0625];

/// The error-controlled methods of the work-precision comparison (each at every tolerance; the Verlet
/// method enters at [`VERLET_FRACTIONS`]).
pub fn all_methods() -> Vec<ChainMethod> {
    use crate::solver::{ImplicitMethod, LinearAlgebra};
    vec![
        ChainMethod::Implicit(ImplicitMethod::Esdirk34, LinearAlgebra::Sparse),
        ChainMethod::Implicit(ImplicitMethod::TrBdf2, LinearAlgebra::Sparse),
        ChainMethod::Implicit(ImplicitMethod::Bdf, LinearAlgebra::Sparse),
        ChainMethod::Implicit(ImplicitMethod::Esdirk34, LinearAlgebra::Dense),
        ChainMethod::Explicit,
        // at the study's tolerances (not its own default 3e-6)
        ChainMethod::Rosenbrock {
            method: crate::chain::rosenbrock::RosenbrockMethod::Rodas3,
            rtol: None,
        },
    ]
}

/// The reference method of the work-precision study: ESDIRK34 with the sparse Jacobian, a method
/// independent of the default explicit one (their agreement to 4e-8 m at 1 km segments checks both).
pub const REFERENCE: ChainMethod = ChainMethod::Implicit(
    crate::solver::ImplicitMethod::Esdirk34,
    crate::solver::LinearAlgebra::Sparse,
);

/// A work-precision point's setting: its rtol, or the Verlet method's fraction of its stability limit.
fn setting(p: &WorkPoint) -> String {
    if p.rtol.is_nan() {
        format!("fraction {}", p.fraction)
    } else {
        format!("{:e}", p.rtol)
    }
}

/// Work-precision of every method at `rtols` against [`REFERENCE`] at `reference_rtol`.
pub fn work_precision_command(
    files: &mut FileSet,
    path: &Path,
    rtols: &[f64],
    reference_rtol: f64,
    segment_m: Option<f64>,
    data_dir: &Path,
    fig_dir: &Path,
) -> Result<(String, Vec<WorkPoint>), AnyError> {
    let (sc, mut cs) = load_chain(path, None)?;
    if let Some(seg) = segment_m {
        let (spec, sep) = Variant::Segment(seg).apply(&cs.case)?;
        cs.case.spec = spec;
        cs.case.separation = sep;
    }
    let mut runs: Vec<(ChainMethod, f64)> = all_methods()
        .into_iter()
        .flat_map(|m| rtols.iter().map(move |&r| (m, r)))
        .collect();
    runs.extend(
        VERLET_FRACTIONS
            .iter()
            .map(|&fraction| (ChainMethod::Verlet { fraction }, f64::NAN)),
    );
    let bar = progress_bar(1 + runs.len(), "work-precision");
    let (reference, points) =
        work_precision(&cs.case, &runs, (REFERENCE, reference_rtol), &|| bar.inc(1))
            .map_err(|e| explain_study(&sc, e))?;
    bar.finish_and_clear();
    let tag = format!("{}_{}m", sc.name, cs.case.spec.segment);
    write(
        files,
        &data_dir.join(format!("{tag}_work_precision.csv")),
        &work_precision_csv(&points),
    )?;
    let fig = fig_dir.join(format!("{tag}_work_precision.png"));
    let title = format!(
        "Work-precision, chain model, {}, separation error {:.0} deg, {} km segments",
        law_label(&cs),
        cs.case.direction_errors().0.to_degrees(),
        cs.case.spec.segment * 1e-3
    );
    // the scenario's own method, if the study ran it at the tolerance (or Verlet fraction) it runs at:
    // the energy residual the others are compared with
    let own = &cs.case.spec;
    let default = points
        .iter()
        .find(|p| {
            p.method == own.method.family()
                && match own.method {
                    ChainMethod::Verlet { fraction } => p.fraction == fraction,
                    m => p.rtol == m.rtol(own.rtol),
                }
        })
        .map(|p| (format!("{} {}", p.method, setting(p)), p.energy_residual_j));
    figure(files, &fig, |p| {
        crate::app::figures::work_precision(
            &title,
            &points,
            default.as_ref().map(|(w, e)| (w.as_str(), *e)),
            p,
        )
    })?;
    let mut md = format!(
        "Work-precision on `{}` with {} m segments (figure `{}`; data `{tag}_work_precision.csv`). Reference: {} at \
         rtol {reference_rtol:e} ({:.1} s, max abs(l - L) = {} m). Error: the largest distance of the end point from the \
         reference's over the output times. Times are single runs on one core and vary by some 10 % between runs.\n\n\
         The energy balance residual (J) is the ledger's at the end (issue 14's accuracy bar: no worse than the scenario's \
         own method's).\n\n\
         | method | rtol or Verlet fraction | time (s) | steps | error (m) | max abs(l - L) (m) | energy residual (J) |\n|---|---|---|---|---|---|---|\n",
        sc.name,
        cs.case.spec.segment,
        fig.display(),
        REFERENCE.label(),
        reference.wall_s,
        num(reference.errors.max_length_error_m)
    );
    for p in &points {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} |",
            p.method,
            setting(p),
            if p.wall_s.is_finite() {
                format!("{:.2}", p.wall_s)
            } else {
                "failed".into()
            },
            p.steps,
            if p.error_m.is_finite() {
                num(p.error_m)
            } else {
                p.failure.clone().unwrap_or_default()
            },
            num(p.max_length_error_m),
            num(p.energy_residual_j)
        );
    }
    Ok((md, points))
}
