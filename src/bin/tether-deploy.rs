//! Command line of tether-deploy: run a scenario, or regenerate every figure and the validation report.

use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use tether_deploy::cases::{ve_curves, NominalResult};
use tether_deploy::figures;
use tether_deploy::output::{write_atomic, write_nominal};
use tether_deploy::report::scenario_section;
use tether_deploy::scenario::{Scenario, ScenarioKind};

/// Dynamics and control of deploying a two-spacecraft orbital tether system (Zabolotnov).
#[derive(Parser)]
#[command(name = "tether-deploy", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The parameter given to the relay boundary-value problem.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum Given {
    /// F_max (N): find t_n.
    FMax,
    /// t_n (s): find F_max.
    #[value(name = "t-n")]
    TN,
    /// The end time (s): find F_max and t_n.
    EndTime,
}

#[derive(Subcommand)]
enum Command {
    /// Run one scenario file: writes a CSV time series (units in the header), the switch events and a
    /// summary JSON into the output folder.
    Run {
        /// Scenario file (TOML), e.g. paper-cases/law24_fig2.toml.
        scenario: PathBuf,
        /// Output folder (default: out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Linear stability of the end state of law (24) for a scenario (kind = nominal, law = law24): a*, b*
    /// for the scenario's a, the eigenvalues at its (a, b), for both readings of v_e in (24); writes the
    /// stability map of the (a, b) plane (PNG) into the output folder.
    Stability {
        /// Scenario file with a law24 law.
        scenario: PathBuf,
        /// Output folder (default: out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Constrained choice of (a, b) of law (24) under the limits (25)-(26) of a law24 scenario.
    Tune {
        /// Scenario file with a law24 law.
        scenario: PathBuf,
        /// Output folder (default: out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Points per axis of the brute-force grid.
        #[arg(long, default_value_t = 25)]
        grid: usize,
        /// Also tune the separation rate V0.
        #[arg(long)]
        with_v0: bool,
    },
    /// The relay boundary-value problem for a relay27 scenario: given F_min and one of F_max, t_n or the end
    /// time, find the others so that V = 0 exactly at L_end. Writes the family of solutions (CSV, PNG).
    RelayBvp {
        /// Scenario file with a relay27 law (its F_min_N, F_max_N, t_n_s, L_end_km are used).
        scenario: PathBuf,
        /// Which parameter is given besides F_min.
        #[arg(long, value_enum, default_value_t = Given::FMax)]
        given: Given,
        /// Its value (N, s or s); default: the scenario's F_max_N or t_n_s.
        #[arg(long)]
        value: Option<f64>,
        /// Output folder (default: out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Regenerate every figure (figures/) and the validation report (validation/REPORT.md) from the
    /// scenario files in paper-cases/.
    Reproduce {
        /// Folder of the scenario files.
        #[arg(long, default_value = "paper-cases")]
        cases: PathBuf,
        /// Folder for the figures.
        #[arg(long, default_value = "figures")]
        figures: PathBuf,
        /// Folder for the report.
        #[arg(long, default_value = "validation")]
        validation: PathBuf,
        /// Skip the sensitivity tables (faster).
        #[arg(long)]
        no_sensitivity: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let res = match cli.command {
        Command::Run { scenario, out } => run(&scenario, out),
        Command::Stability { scenario, out } => stability(&scenario, out),
        Command::Tune {
            scenario,
            out,
            grid,
            with_v0,
        } => {
            let sc = Scenario::load(&scenario);
            match sc {
                Err(e) => Err(e.into()),
                Ok(sc) => {
                    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&sc.name));
                    tether_deploy::design::tuning::run_tune_command(
                        &scenario,
                        &dir,
                        tether_deploy::design::tuning::TuneOptions {
                            grid,
                            with_v0,
                            ..Default::default()
                        },
                    )
                    .map(|s| println!("{s}"))
                }
            }
        }
        Command::RelayBvp {
            scenario,
            given,
            value,
            out,
        } => relay_bvp(&scenario, given, value, out),
        Command::Reproduce {
            cases,
            figures,
            validation,
            no_sensitivity,
        } => reproduce(&cases, &figures, &validation, !no_sensitivity),
    };
    match res {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

type AnyError = Box<dyn std::error::Error>;

fn run(path: &Path, out: Option<PathBuf>) -> Result<(), AnyError> {
    let sc = Scenario::load(path)?;
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&sc.name));
    match sc.file.kind {
        ScenarioKind::Nominal => {
            let ns = sc.nominal()?;
            let r = NominalResult::run(&ns)?;
            let files = write_nominal(&dir, &sc.name, &r, &sc.file.title, &sc.path)?;
            for f in files {
                println!("wrote {}", f.display());
            }
            for (k, v) in &r.quantities {
                println!("  {k} = {v:.6}");
            }
        }
        ScenarioKind::Chain => {
            let cs = sc.chain()?;
            let (prog, run) = run_chain_with_progress(&cs)?;
            let errs = tether_deploy::chain::output::errors(&cs, &prog, &run);
            let series = tether_deploy::chain::output::series_csv(&cs, &prog, &run);
            let ins = tether_deploy::chain::output::insertions_csv(&run);
            let summary = serde_json::json!({
                "title": sc.file.title, "scenario": sc.path, "points_final": run.samples.last().map(|s| s.n),
                "insertions": run.insertions.len(), "mechanism_switches": run.switches.len(), "steps": run.steps,
                "errors": errs,
            });
            let files = [
                (dir.join(format!("{}_chain.csv", sc.name)), series),
                (dir.join(format!("{}_insertions.csv", sc.name)), ins),
                (
                    dir.join(format!("{}_chain_summary.json", sc.name)),
                    serde_json::to_string_pretty(&summary)? + "\n",
                ),
            ];
            for (f, text) in &files {
                write_atomic(f, text.as_bytes())?;
                println!("wrote {}", f.display());
            }
            println!("  {errs:?}");
        }
        ScenarioKind::VeCurves => {
            let curves = ve_curves(&sc)?;
            let mut s = String::from("L_km");
            for (label, _) in &curves {
                s.push_str(&format!(",\"v_e/m2: {}\"", label.replace('"', "'")));
            }
            s.push('\n');
            for i in 0..curves[0].1.len() {
                s.push_str(&format!("{:.12e}", curves[0].1[i].0));
                for (_, pts) in &curves {
                    s.push_str(&format!(",{:.12e}", pts[i].1));
                }
                s.push('\n');
            }
            let f = dir.join(format!("{}.csv", sc.name));
            write_atomic(&f, s.as_bytes())?;
            println!("wrote {}", f.display());
        }
    }
    Ok(())
}

fn stability(path: &Path, out: Option<PathBuf>) -> Result<(), AnyError> {
    use tether_deploy::design::stability::*;
    let sc = Scenario::load(path)?;
    let ns = sc.nominal()?;
    let (a, b) = match ns.law_section {
        tether_deploy::scenario::LawSection::Law24 { a, b, .. } => (a, b),
        _ => return Err(format!("{}: `stability` needs law.kind = \"law24\"", sc.path).into()),
    };
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&sc.name));
    let mut maps = Vec::new();
    for ve in [VeInLaw::Variable, VeInLaw::FrozenAtEnd] {
        let m = stability_map(&ns.model, ns.l_end, ve, (3.0 * a).max(12.0), 60)?;
        println!("{ve:?}: a* = {:.9}", m.a_star);
        match b_star(&ns.model, a, ns.l_end, ve, Equilibrium::ThetaZero) {
            Ok(bs) => println!("  b*(a = {a}) = {bs:.9}"),
            Err(e) => println!("  b*(a = {a}): {e}"),
        }
        let law = EndStateLaw::new(&ns.model, a, b, ns.l_end, ve)?;
        for eq in [Equilibrium::ThetaZero, Equilibrium::ThetaPi] {
            let ev = eigenvalues(&ns.model, &law, eq);
            let txt: Vec<String> = ev
                .iter()
                .map(|l| format!("{:.6}{:+.6}i", l.re, l.im))
                .collect();
            println!(
                "  eigenvalues / Omega at a = {a}, b = {b}, {eq:?}: {}",
                txt.join(", ")
            );
            println!(
                "  planar motion asymptotically stable: {}",
                planar_asymptotically_stable(&ns.model, &law, eq)
            );
        }
        maps.push(m);
    }
    let f = dir.join("stability_map.png");
    figures::stability_map(
        &maps,
        (a, b),
        &format!("Stability of the end state of law (24): {}", sc.file.title),
        &f,
    )?;
    println!("wrote {}", f.display());
    Ok(())
}

fn relay_bvp(
    path: &Path,
    given: Given,
    value: Option<f64>,
    out: Option<PathBuf>,
) -> Result<(), AnyError> {
    use tether_deploy::design::relay::RelayProblem;
    let sc = Scenario::load(path)?;
    let ns = sc.nominal()?;
    let (f_min, f_max, t_n) = match ns.law_section {
        tether_deploy::scenario::LawSection::Relay27 {
            F_min_N,
            F_max_N,
            t_n_s,
            ..
        } => (F_min_N, F_max_N, t_n_s),
        _ => return Err(format!("{}: `relay-bvp` needs law.kind = \"relay27\"", sc.path).into()),
    };
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&sc.name));
    let p = RelayProblem::new(
        ns.model,
        ns.initial,
        f_min,
        ns.l_end,
        ns.spec.t_max,
        ns.spec.rtol,
    )?;
    let f_lo = p.min_feasible_f_max(f_min * 1.5, f_min * 500.0, 1e-7);
    let sol = match given {
        Given::FMax => p.solve_t_n(value.unwrap_or(f_max)),
        Given::TN => p.solve_f_max(value.unwrap_or(t_n)),
        Given::EndTime => {
            let t = value.ok_or("--given end-time needs --value (s)")?;
            let lo = f_lo.as_ref().map_err(|e| e.to_string())?;
            p.solve_end_time(t, (*lo, f_min * 500.0))
        }
    };
    match &sol {
        Ok(s) => println!(
            "solution: F_min = {f_min} N, F_max = {:.9} N, t_n = {:.6} s; V = 0 at t = {:.6} s with L = {:.6} m ({} programs)",
            s.end.f_max, s.end.t_n, s.end.t_end, s.end.l_end, s.evaluations
        ),
        Err(e) => println!("{e}"),
    }
    if let Ok(lo) = &f_lo {
        println!("smallest F_max with a solution: {lo:.9} N");
        let fam = p.family_curve(*lo, f_min * 60.0, 40);
        let mut csv = String::from("F_max_N,t_n_s,t_end_s\n");
        for (f, tn, te) in &fam {
            csv.push_str(&format!("{f:.12e},{tn:.12e},{te:.12e}\n"));
        }
        write_atomic(&dir.join("relay_family.csv"), csv.as_bytes())?;
        figures::relay_family(&fam, (f_max, t_n, f64::NAN), &dir.join("relay_family.png"))?;
        println!(
            "wrote {} and relay_family.png",
            dir.join("relay_family.csv").display()
        );
    }
    sol.map(|_| ()).map_err(|e| e.into())
}

/// Run a chain scenario with a progress bar on a terminal (indicatif hides it otherwise).
fn run_chain_with_progress(
    cs: &tether_deploy::scenario::ChainScenario,
) -> Result<
    (
        tether_deploy::control::program::NominalProgram<'_>,
        tether_deploy::chain::simulate::ChainRun,
    ),
    AnyError,
> {
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "chain {bar:40} {percent:>3}% simulated, {elapsed} elapsed, eta {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let res = tether_deploy::chain::output::run_chain(cs, |t, t_end| {
        bar.set_position((1000.0 * t / t_end) as u64)
    });
    bar.finish_and_clear();
    res
}

fn reproduce(
    cases: &Path,
    figs: &Path,
    validation: &Path,
    sensitivity: bool,
) -> Result<(), AnyError> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(cases)
        .map_err(|e| format!("cannot read {}: {e}", cases.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    paths.sort();
    let mut report = String::from(
        "# Validation report: the paper's numbers beside ours\n\n\
         Generated by `cargo run --release -- reproduce`; do not edit by hand. Each table lists every number the\n\
         paper reports for a case, ours, the difference, the tolerance and the reason for it. Differences are\n\
         explained in `validation/ERRATA.md` (entries D1, D2, ...), the modelling choices in `validation/NOMINAL.md`.\n\n",
    );
    for path in &paths {
        let text = std::fs::read_to_string(path)?;
        let sc = Scenario::parse(&path.display().to_string(), &text)?;
        eprintln!("reproduce: {}", sc.path);
        match sc.file.kind {
            ScenarioKind::Nominal => {
                let ns = sc.nominal()?;
                let r = NominalResult::run(&ns)?;
                match ns.law_section {
                    tether_deploy::scenario::LawSection::Law24 { .. } => {
                        figures::fig2(&r, &figs.join("fig2_trajectories.png"))?
                    }
                    tether_deploy::scenario::LawSection::Relay27 { .. } => {
                        figures::fig4(&r, &figs.join("fig4_relay.png"))?
                    }
                }
                report.push_str(&scenario_section(&sc, &text, &r.quantities, sensitivity)?);
            }
            ScenarioKind::Chain => {
                let cs = sc.chain()?;
                let (prog, run) = run_chain_with_progress(&cs)?;
                let mut ideal_cs = sc.chain()?;
                ideal_cs.separation.d_theta = ideal_cs.nominal.initial.theta;
                ideal_cs.separation.d_beta = ideal_cs.nominal.initial.beta;
                let (_, ideal) = run_chain_with_progress(&ideal_cs)?;
                let name = if matches!(
                    cs.nominal.law_section,
                    tether_deploy::scenario::LawSection::Law24 { .. }
                ) {
                    "fig5a_chain_law24.png"
                } else {
                    "fig5b_chain_relay.png"
                };
                let label = format!(
                    "chain model, separation error {:.0} deg",
                    (cs.separation.d_theta - cs.nominal.initial.theta).to_degrees()
                );
                figures::fig5(
                    &sc.file.title,
                    &prog,
                    &ideal,
                    &run,
                    &label,
                    cs.spec.orbit.omega(),
                    &figs.join(name),
                )?;
                let e_p = tether_deploy::chain::output::errors(&cs, &prog, &run);
                let e_i = tether_deploy::chain::output::errors(&ideal_cs, &prog, &ideal);
                report.push_str(&format!(
                    "## {}\n\nScenario `paper-cases/{}.toml` ({} m segments, {} points at the end); first results, compared with \
                     the paper in `validation/CHAIN.md`. Figure `figures/{name}`.\n\n| run | final dL (m) | final dV (m/s) | max dL (m) | \
                     max dV (m/s) | end body offset (m) | max CM altitude deviation (m) | energy balance residual (J) |\n|---|---|---|---|---|---|---|---|\n",
                    sc.file.title, sc.name, cs.spec.segment, cs.spec.n_final
                ));
                for (label, e) in [("ideal separation", e_i), (label.as_str(), e_p)] {
                    report.push_str(&format!(
                        "| {label} | {:.3} | {:.4} | {:.1} | {:.3} | {:.1} | {:.1} | {:.3e} |\n",
                        e.final_length_error_m,
                        e.final_rate_error_m_per_s,
                        e.max_length_error_m,
                        e.max_rate_error_m_per_s,
                        e.end_body_offset_m,
                        e.max_cm_altitude_deviation_m,
                        e.energy_balance_residual_j
                    ));
                }
                report.push('\n');
            }
            ScenarioKind::VeCurves => {
                let curves = ve_curves(&sc)?;
                figures::fig3(&curves, &figs.join("fig3_ve.png"))?;
                report.push_str(&scenario_section(&sc, &text, &Default::default(), false)?);
                let at_end: Vec<String> = curves
                    .iter()
                    .map(|(l, pts)| format!("{l}: {:.4}", pts.last().map_or(f64::NAN, |p| p.1)))
                    .collect();
                report.push_str(&format!(
                    "v_e / m2 at the largest length: {}.\n\n",
                    at_end.join("; ")
                ));
            }
        }
    }
    // design tools on the paper's system (law 24 case for the system, relay case for F_min and the paper's values)
    let law24 = Scenario::load(&cases.join("law24_fig2.toml"))?.nominal()?;
    let (section, maps, family) = tether_deploy::report::design_section(
        &law24.model,
        &law24.initial,
        law24.l_end,
        0.02,
        (0.434, 4730.0, 5400.0),
    )?;
    figures::stability_map(
        &maps,
        (4.0, 4.0),
        "Stability of the end state of law (24), paper's system, L_end = 30 km",
        &figs.join("stability_map.png"),
    )?;
    figures::relay_family(
        &family,
        (0.434, 4730.0, 5400.0),
        &figs.join("relay_family.png"),
    )?;
    report.push_str(&section);
    // constrained choice of (a, b) under limits of ours (the paper states none)
    let tuning = validation.join("tuning").join("law24_limits.toml");
    if tuning.exists() {
        let summary = tether_deploy::design::tuning::run_tune_command(
            &tuning,
            &figs.join("tuning"),
            tether_deploy::design::tuning::TuneOptions::default(),
        )?;
        report.push_str("### Constrained choice of (a, b) (law 24)\n\n");
        report.push_str(
            "Scenario `validation/tuning/law24_limits.toml`: the paper's system with limits of ours that bind \
             (the paper states none): V_min = 0.02 m/s (until 0.95 L_end), V_max = 5 m/s, F_max = 0.6 N, no \
             retraction; criterion: the deployment time to |L - L_end| <= 60 m and |V| <= 0.01 m/s. Figures: \
             `figures/tuning/tune_contour.png`, `figures/tuning/tune_contour_zoom.png`; data `figures/tuning/tune.csv`, \
             `tune.json`. Tests: `tests/val_tuning.rs` (constraints at every step of the tuned program, optimiser \
             against a 25 x 25 grid).\n\n```text\n",
        );
        report.push_str(summary.trim_end());
        report.push_str("\n```\n");
    }
    write_atomic(&validation.join("REPORT.md"), report.as_bytes())?;
    eprintln!(
        "wrote {} and the figures in {}",
        validation.join("REPORT.md").display(),
        figs.display()
    );
    Ok(())
}
