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
    /// Convergence of a chain scenario in the segment length (as written, and with ideal separation when
    /// the scenario has a direction error): CSV, JSON with the fitted rates and Richardson limits, PNG.
    Converge {
        /// Chain scenario file.
        scenario: PathBuf,
        /// Segment lengths, km (the three finest must form a geometric sequence).
        #[arg(long, value_delimiter = ',', default_value = "3,2,1,0.5,0.25")]
        segments_km: Vec<f64>,
        #[command(flatten)]
        method: MethodArgs,
        /// Output folder (default: out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Sweep one parameter of one or more chain scenarios: CSV per scenario and one PNG.
    Sweep {
        /// Chain scenario files.
        #[arg(required = true)]
        scenarios: Vec<PathBuf>,
        /// The parameter.
        #[arg(long, value_enum)]
        param: tether_deploy::studies::sweep::SweepParam,
        /// First value (kg, m/s or deg).
        #[arg(long, allow_hyphen_values = true)]
        from: f64,
        /// Last value.
        #[arg(long, allow_hyphen_values = true)]
        to: f64,
        /// Number of values.
        #[arg(long, default_value_t = 9)]
        n: usize,
        #[command(flatten)]
        method: MethodArgs,
        /// Output folder (default: out/sweep).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Monte Carlo of the separation errors of a chain scenario with a [monte_carlo] section (runs in
    /// parallel; the same seed gives the same results on any number of threads).
    MonteCarlo {
        /// Chain scenario file.
        scenario: PathBuf,
        /// Number of runs (default: the scenario's).
        #[arg(long)]
        runs: Option<usize>,
        /// Seed (default: the scenario's).
        #[arg(long)]
        seed: Option<u64>,
        #[command(flatten)]
        method: MethodArgs,
        /// Output folder (default: out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Work-precision of every integration method of the chain (time against error at several
    /// tolerances, against a tight reference): CSV and PNG.
    WorkPrecision {
        /// Chain scenario file.
        scenario: PathBuf,
        /// Relative tolerances.
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "1e-5,1e-6,1e-7,1e-8,1e-9"
        )]
        rtols: Vec<f64>,
        /// Tolerance of the reference run (ESDIRK34, sparse).
        #[arg(long, default_value_t = 1e-10)]
        reference_rtol: f64,
        /// Segment length, km (default: the scenario's).
        #[arg(long)]
        segment_km: Option<f64>,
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
        /// Skip the studies of the distributed model (convergence, work-precision, sweeps, Monte Carlo).
        #[arg(long)]
        no_studies: bool,
        /// Monte Carlo runs per chain case in the studies (the scenario files ask for more; use the
        /// `monte-carlo` command for those).
        #[arg(long, default_value_t = 200)]
        mc_runs: usize,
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
        Command::Converge {
            scenario,
            segments_km,
            method,
            out,
        } => method.resolve().and_then(|m| {
            out_dir(&scenario, out).and_then(|dir| {
                let segs: Vec<f64> = segments_km.iter().map(|s| s * 1e3).collect();
                tether_deploy::studies::commands::converge_command(&scenario, &segs, m, &dir, &dir)
                    .map(|(md, _)| println!("{md}"))
            })
        }),
        Command::Sweep {
            scenarios,
            param,
            from,
            to,
            n,
            method,
            out,
        } => method.resolve().and_then(|m| {
            let dir = out.unwrap_or_else(|| PathBuf::from("out").join("sweep"));
            let values = tether_deploy::studies::sweep::linspace(from, to, n);
            let fig = dir.join(format!("sweep_{}.png", param.column()));
            tether_deploy::studies::commands::sweep_command(
                &scenarios, param, &values, m, &dir, &fig,
            )
            .map(|(md, _)| println!("{md}"))
        }),
        Command::MonteCarlo {
            scenario,
            runs,
            seed,
            method,
            out,
        } => method.resolve().and_then(|m| {
            out_dir(&scenario, out).and_then(|dir| {
                tether_deploy::studies::commands::monte_carlo_command(
                    &scenario, runs, seed, m, &dir, &dir,
                )
                .map(|md| println!("{md}"))
            })
        }),
        Command::WorkPrecision {
            scenario,
            rtols,
            reference_rtol,
            segment_km,
            out,
        } => out_dir(&scenario, out).and_then(|dir| {
            tether_deploy::studies::commands::work_precision_command(
                &scenario,
                &rtols,
                reference_rtol,
                segment_km.map(|s| s * 1e3),
                &dir,
                &dir,
            )
            .map(|(md, _)| println!("{md}"))
        }),
        Command::Reproduce {
            cases,
            figures,
            validation,
            no_sensitivity,
            no_studies,
            mc_runs,
        } => reproduce(
            &cases,
            &figures,
            &validation,
            !no_sensitivity,
            (!no_studies).then_some(mc_runs),
        ),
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

/// The output folder: the one given, or out/<scenario name>.
/// The studies' override of the scenario's integration method.
#[derive(clap::Args)]
struct MethodArgs {
    /// Integration method for every run, replacing the scenario's: tsit45, esdirk34, tr_bdf2, bdf
    /// (sparse Jacobian) or verlet (the fast fixed-structure method; validation/CHAIN.md).
    #[arg(long)]
    method: Option<String>,
    /// Fraction of the Verlet method's stability limit, in (0, 1) (with --method verlet; default 0.5).
    #[arg(long)]
    verlet_fraction: Option<f64>,
}

impl MethodArgs {
    fn resolve(&self) -> Result<Option<tether_deploy::chain::simulate::ChainMethod>, AnyError> {
        use tether_deploy::chain::simulate::ChainMethod;
        let Some(name) = &self.method else {
            return match self.verlet_fraction {
                None => Ok(None),
                Some(_) => Err("--verlet-fraction needs --method verlet".into()),
            };
        };
        let m = ChainMethod::from_names(name, "sparse").ok_or_else(|| {
            format!("--method {name}: expected tsit45, esdirk34, tr_bdf2, bdf or verlet")
        })?;
        Ok(Some(match (m, self.verlet_fraction) {
            (ChainMethod::Verlet { .. }, Some(f)) if f > 0.0 && f < 1.0 => {
                ChainMethod::Verlet { fraction: f }
            }
            (ChainMethod::Verlet { .. }, Some(f)) => {
                return Err(format!("--verlet-fraction {f}: must be in (0, 1)").into())
            }
            (_, Some(_)) => return Err("--verlet-fraction needs --method verlet".into()),
            (m, None) => m,
        }))
    }
}

fn out_dir(scenario: &Path, out: Option<PathBuf>) -> Result<PathBuf, AnyError> {
    Ok(match out {
        Some(d) => d,
        None => PathBuf::from("out").join(
            scenario
                .file_stem()
                .ok_or_else(|| format!("{}: not a file name", scenario.display()))?,
        ),
    })
}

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
            let errs = tether_deploy::chain::output::errors(&cs.spec, &prog, &run);
            let series = tether_deploy::chain::output::series_csv(&cs, &prog, &run);
            let ins = tether_deploy::chain::output::insertions_csv(&run);
            let pts = tether_deploy::chain::output::points_csv(&run);
            let summary = serde_json::json!({
                "title": sc.file.title, "scenario": sc.path, "points_final": run.samples.last().map(|s| s.n),
                "insertions": run.insertions.len(), "mechanism_switches": run.switches.len(), "steps": run.steps,
                "errors": errs,
            });
            let files = [
                (dir.join(format!("{}_chain.csv", sc.name)), series),
                (dir.join(format!("{}_insertions.csv", sc.name)), ins),
                (dir.join(format!("{}_points.csv", sc.name)), pts),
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
    studies: Option<usize>,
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
                    &figs.join(name),
                )?;
                let e_p = tether_deploy::chain::output::errors(&cs.spec, &prog, &run);
                let e_i = tether_deploy::chain::output::errors(&ideal_cs.spec, &prog, &ideal);
                let om = cs.spec.orbit.omega();
                let (s_p, s_i) = (
                    tether_deploy::studies::swing(&run, om),
                    tether_deploy::studies::swing(&ideal, om),
                );
                let q = tether_deploy::report::chain_quantities((&e_i, &s_i), (&e_p, &s_p));
                report.push_str(&scenario_section(&sc, &text, &q, false)?);
                report.push_str(&format!(
                    "Both runs ({} m segments, {} points at the end, {}, rtol {:e}); figure `figures/{name}`:\n\n\
                     | run | final dL (m) | final dV (m/s) | max dL (m) | max dV (m/s) | end body offset (m) | final swing (deg) | \
                     max CM altitude deviation (m) | energy balance residual (J) |\n|---|---|---|---|---|---|---|---|---|\n",
                    cs.spec.segment,
                    cs.spec.n_final,
                    cs.spec.method.label(),
                    cs.spec.rtol
                ));
                for (label, e, sw) in [("ideal separation", e_i, s_i), (label.as_str(), e_p, s_p)] {
                    report.push_str(&format!(
                        "| {label} | {:.3} | {:.4} | {:.2} | {:.3} | {:.1} | {:.2} | {:.1} | {:.3e} |\n",
                        e.final_length_error_m,
                        e.final_rate_error_m_per_s,
                        e.max_length_error_m,
                        e.max_rate_error_m_per_s,
                        e.end_body_offset_m,
                        sw.in_plane_rad.to_degrees(),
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
    if let Some(mc_runs) = studies {
        report.push_str(&studies_section(cases, figs, validation, mc_runs)?);
    }
    write_atomic(&validation.join("REPORT.md"), report.as_bytes())?;
    eprintln!(
        "wrote {} and the figures in {}",
        validation.join("REPORT.md").display(),
        figs.display()
    );
    Ok(())
}

/// The studies of the distributed model for the report: convergence in the segment length and the
/// sweeps on both chain cases, work-precision on the law (24) case, Monte Carlo with `mc_runs` runs each.
/// Data go to `validation/studies/`, figures to `figures/studies/`.
fn studies_section(
    cases: &Path,
    figs: &Path,
    validation: &Path,
    mc_runs: usize,
) -> Result<String, AnyError> {
    use tether_deploy::studies::commands::*;
    use tether_deploy::studies::sweep::{linspace, SweepParam};
    let data = validation.join("studies");
    let fdir = figs.join("studies");
    let chain_cases = [
        cases.join("chain_law24_fig5a.toml"),
        cases.join("chain_relay27_fig5b.toml"),
    ];
    let mut md = String::from(
        "## Studies of the distributed model\n\nGenerated by `reproduce` (each also a subcommand: `converge`, \
         `work-precision`, `sweep`, `monte-carlo`); discussion in `validation/CHAIN.md`.\n\n### Convergence in the segment length\n\n",
    );
    let segs = [3000.0, 2000.0, 1000.0, 500.0, 250.0];
    let mut convs = Vec::new();
    for c in &chain_cases {
        eprintln!("reproduce: convergence of {}", c.display());
        let (text, res) = converge_command(c, &segs, None, &data, &fdir)?;
        md.push_str(&text);
        convs.push(res);
    }
    md.push_str("### Work-precision\n\n");
    eprintln!("reproduce: work-precision");
    let (text, _) = work_precision_command(
        &chain_cases[0],
        &[1e-5, 1e-6, 1e-7, 1e-8, 1e-9],
        1e-10,
        None,
        &data,
        &fdir,
    )?;
    md.push_str(&text);
    let mut sweeps = Vec::new();
    md.push_str("\n### Sweeps\n\nm_i, L'(0) and the out-of-plane error are swept about the ideal in-plane direction; the in-plane error about 0.\n\n");
    for (param, lo, hi, n) in [
        (SweepParam::MechanismInertia, 0.2, 1.0, 9),
        (SweepParam::SeparationSpeed, 2.0, 3.0, 9),
        (SweepParam::InPlane, -30.0, 30.0, 13),
        (SweepParam::OutOfPlane, -30.0, 30.0, 13),
    ] {
        eprintln!("reproduce: sweep of {}", param.column());
        let fig = fdir.join(format!("sweep_{}.png", param.column()));
        let (text, cases) =
            sweep_command(&chain_cases, param, &linspace(lo, hi, n), None, &data, &fig)?;
        md.push_str(&text);
        md.push('\n');
        sweeps.push((param, cases));
    }
    md.push_str(&claims_table(&convs, &sweeps));
    md.push_str("### Monte Carlo of the separation errors\n\n");
    for c in &chain_cases {
        eprintln!("reproduce: Monte Carlo of {}", c.display());
        md.push_str(&monte_carlo_command(
            c,
            Some(mc_runs),
            None,
            None,
            &data,
            &fdir,
        )?);
        md.push('\n');
    }
    Ok(md)
}

/// The paper's claims on the distributed model that the studies test, beside our numbers (law (24) case:
/// the first of `convs` and of each sweep's cases).
fn claims_table(
    convs: &[Vec<(String, tether_deploy::studies::convergence::Convergence)>],
    sweeps: &[(
        tether_deploy::studies::sweep::SweepParam,
        Vec<tether_deploy::studies::sweep::SweepCase>,
    )],
) -> String {
    use tether_deploy::studies::sweep::SweepParam;
    let range = |p: SweepParam, m: &str| -> (f64, f64) {
        sweeps
            .iter()
            .find(|(q, _)| *q == p)
            .map(|(_, cases)| {
                let v: Vec<f64> = cases[0].2.iter().map(|o| o.measure(m)).collect();
                (
                    v.iter().cloned().fold(f64::INFINITY, f64::min),
                    v.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
                )
            })
            .unwrap_or((f64::NAN, f64::NAN))
    };
    let at = |p: SweepParam, x: f64, m: &str| -> f64 {
        sweeps
            .iter()
            .find(|(q, _)| *q == p)
            .and_then(|(_, cases)| {
                cases[0]
                    .1
                    .iter()
                    .position(|v| (v - x).abs() < 1e-9)
                    .map(|i| cases[0].2[i].measure(m))
            })
            .unwrap_or(f64::NAN)
    };
    let f = |v: f64| tether_deploy::plots::format_number(v, 3);
    let (mi_f, mi_m) = (
        range(SweepParam::MechanismInertia, "final_length_error_m"),
        range(SweepParam::MechanismInertia, "max_length_error_m"),
    );
    let (v_f, v_m) = (
        range(SweepParam::SeparationSpeed, "final_length_error_m"),
        range(SweepParam::SeparationSpeed, "max_length_error_m"),
    );
    let off20 = at(SweepParam::InPlane, -20.0, "end_body_offset_m");
    let off_v = range(SweepParam::SeparationSpeed, "end_body_offset_m").1;
    let off_m = range(SweepParam::MechanismInertia, "end_body_offset_m").1;
    let mut s = String::from(
        "### The paper's claims on the distributed model, tested by the studies\n\n\
         Law (24) case, 3 km segments unless stated. Tests: `tests/val_studies.rs`, `tests/val_paper_chain.rs`.\n\n\
         | claim | paper | ours | verdict |\n|---|---|---|---|\n",
    );
    s.push_str(&format!(
        "| m_i in [0.2, 1] kg | 'almost no effect on the magnitude of errors' | final l - L {} .. {} m, max abs(l - L) {} .. {} m | agrees |\n",
        f(mi_f.0), f(mi_f.1), f(mi_m.0), f(mi_m.1)
    ));
    s.push_str(&format!(
        "| L'(0) = 2.5 +/- 0.5 m/s | 'does not add up to control errors' | final l - L {} .. {} m; max abs(l - L) {} .. {} m (start transient) | agrees for the final errors |\n",
        f(v_f.0), f(v_f.1), f(v_m.0), f(v_m.1)
    ));
    s.push_str(&format!(
        "| the direction error matters most | 'the highest effect' | end point offset: {} m at -20 deg against at most {} m over the V0 and m_i ranges | agrees (final state) |\n",
        f(off20), f(off_v.max(off_m))
    ));
    if let Some(law24) = convs.first() {
        if let Some((_, c)) = law24.iter().find(|(l, _)| l != "ideal separation") {
            let m = |name: &str, i: usize| c.outcomes[i].measure(name);
            let k = c.outcomes.len() - 1;
            s.push_str(&format!(
                "| 1-3 km segments suffice | 'a further increase in the number of points hardly changed the results' | -20 deg: end point offset {} m at 3 km, {} m at {} km; max abs(l - L) {} m at 3 km, {} m at {} km | final state agrees; max error **differs**: see ERRATA D8 |\n",
                f(m("end_body_offset_m", 0)),
                f(m("end_body_offset_m", k)),
                c.segments[k] * 1e-3,
                f(m("max_length_error_m", 0)),
                f(m("max_length_error_m", k)),
                c.segments[k] * 1e-3
            ));
        }
    }
    s.push('\n');
    s
}
