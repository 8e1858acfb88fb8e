//! Command line of tether-deploy: run a scenario, or regenerate every figure and the validation report.

//!
//! Only argument parsing lives here: each subcommand is one function of `tether_deploy::app`, which
//! returns the text to print (after every file has been written).

use clap::{Parser, Subcommand};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use tether_deploy::app::commands::{self, out_dir, AnyError, RelayGiven};
use tether_deploy::app::io::FileSet;
use tether_deploy::scenario::plan::SweepParam;
use tether_deploy::scenario::schema::MethodName;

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
    /// The sampled controller on a chain scenario (issue 15): the law (23) sampled at each period,
    /// beside the ideal loop and the linearised loop's predicted onset; a time history of measured
    /// against true length and rate (the scenario's [controller], or the shortest period). Writes
    /// <name>_controller_periods.csv/.png and <name>_controller_history.png.
    ControllerStudy {
        /// Chain scenario file.
        scenario: PathBuf,
        /// Sampling periods, s (comma-separated).
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "0.01,0.02,0.04,0.06,0.07,0.08,0.1,0.2,0.5,1,2,4,8"
        )]
        periods: Vec<f64>,
        /// Length of the time history, s.
        #[arg(long, default_value_t = 300.0)]
        history_s: f64,
        /// Delays of the delay sweep, s (comma-separated; empty: no delay sweep).
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "0.002,0.005,0.01,0.0125,0.015,0.02,0.03,0.05,0.1"
        )]
        delays: Vec<f64>,
        /// Sampling period of the delay sweep, s.
        #[arg(long, default_value_t = 0.05)]
        delay_period: f64,
        /// Output folder (default: out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Choose the feedback gains (p_l, p_V) of the law (23) on a chain scenario with [controller] and
    /// [monte_carlo] (issue 15): LQR on the linearised sampled loop, then Nelder-Mead on the percentile
    /// of max |l - L| over the Monte Carlo of separation errors (ideal law, common random numbers)
    /// subject to a least damping ratio of the sampled loop; the paper's and the designed gains flown
    /// on a fresh sample, ideal and under [controller]. Writes <name>_gain_design.csv,
    /// <name>_gain_distributions.csv/.png.
    DesignGains {
        /// Chain scenario file (with [controller] and [monte_carlo]).
        scenario: PathBuf,
        /// In-sample runs (the objective), from the scenario's seed.
        #[arg(long, default_value_t = 40)]
        runs: usize,
        /// Runs of the fresh sample (ideal law).
        #[arg(long, default_value_t = 200)]
        validation_runs: usize,
        /// Seed of the fresh sample (not the scenario's).
        #[arg(long, default_value_t = 1)]
        validation_seed: u64,
        /// Runs of the fresh sample flown under [controller] (0: none; about 5 s each at 20 Hz).
        #[arg(long, default_value_t = 20)]
        sampled_runs: usize,
        /// Percentile of max |l - L| minimised.
        #[arg(long, default_value_t = 95.0)]
        percentile: f64,
        /// Weight of the median in the objective (p + w p50: ties of the percentile broken by the median).
        #[arg(long, default_value_t = 0.01)]
        median_weight: f64,
        /// Least damping ratio of the sampled loop's poles, in (0, 1).
        #[arg(long, default_value_t = 0.2)]
        min_damping: f64,
        /// LQR (Bryson) length error weight, m.
        #[arg(long, default_value_t = 10.0)]
        lqr_length_m: f64,
        /// LQR (Bryson) rate error weight, m/s.
        #[arg(long, default_value_t = 0.1)]
        lqr_rate_m_per_s: f64,
        /// LQR (Bryson) brake force weight, N.
        #[arg(long, default_value_t = 1.0)]
        lqr_force_n: f64,
        /// Most Nelder-Mead iterations.
        #[arg(long, default_value_t = 40)]
        max_iters: u64,
        #[command(flatten)]
        method: MethodArgs,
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
        /// The parameter: m-i (kg), v0 (m/s), d-theta or d-beta (deg).
        #[arg(long)]
        param: SweepParam,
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
        /// Run only shard K of N (0 <= K < N, e.g. $SLURM_ARRAY_TASK_ID/4) and write its shard file for
        /// `merge`; a complete shard file of the same campaign already in the output folder is kept.
        #[arg(long)]
        shard: Option<tether_deploy::app::commands::campaign::Shard>,
        /// Output folder (default: out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Merge the shard files of a Monte Carlo campaign (`monte-carlo --shard K/N`) found in the folders
    /// given: checks that they are one campaign and cover it exactly once, and writes the same CSV, JSON
    /// and PNG as one `monte-carlo` run.
    Merge {
        /// Folders holding the shard files.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder (default: the first folder).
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
    /// scenario files in paper-cases/, the claims in paper-cases/claims/ and the study plan
    /// validation/studies.toml.
    Reproduce {
        /// Folder of the scenario files.
        #[arg(long, default_value = "paper-cases")]
        cases: PathBuf,
        /// Folder for the figures.
        #[arg(long, default_value = "figures")]
        figures: PathBuf,
        /// Folder of the mission scenarios.
        #[arg(long, default_value = "missions")]
        missions: PathBuf,
        /// Folder for the report.
        #[arg(long, default_value = "validation")]
        validation: PathBuf,
        /// Skip the sensitivity tables (faster).
        #[arg(long)]
        no_sensitivity: bool,
        /// Skip the studies of the distributed model (convergence, work-precision, sweeps, Monte Carlo).
        #[arg(long)]
        no_studies: bool,
        /// Monte Carlo runs per chain case in the studies (default: the study plan's; the scenario files
        /// ask for more, use the `monte-carlo` command for those).
        #[arg(long)]
        mc_runs: Option<usize>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match execute(cli.command) {
        Ok(text) => {
            // a closed pipe or a full disk on stdout is not worth a panic: the files are written
            let mut out = std::io::stdout().lock();
            match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
                Err(e) => {
                    let _ = writeln!(std::io::stderr(), "error: cannot write to stdout: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        Err(e) => {
            let _ = writeln!(std::io::stderr(), "error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Stage, run and publish a study command's files; its text.
fn publish(f: impl FnOnce(&mut FileSet) -> Result<String, AnyError>) -> Result<String, AnyError> {
    let mut files = FileSet::new();
    let text = f(&mut files)?;
    files.publish()?;
    Ok(text)
}

fn execute(command: Command) -> Result<String, AnyError> {
    use tether_deploy::app::commands::studies::*;
    match command {
        Command::Run { scenario, out } => commands::run(&scenario, out),
        Command::Stability { scenario, out } => commands::stability(&scenario, out),
        Command::ControllerStudy {
            scenario,
            periods,
            history_s,
            delays,
            delay_period,
            out,
        } => commands::controller::controller_study_with(
            &scenario,
            out,
            &periods,
            history_s,
            &commands::controller::DelaySweep {
                delays,
                period: delay_period,
            },
        ),
        Command::DesignGains {
            scenario,
            runs,
            validation_runs,
            validation_seed,
            sampled_runs,
            percentile,
            median_weight,
            min_damping,
            lqr_length_m,
            lqr_rate_m_per_s,
            lqr_force_n,
            max_iters,
            method,
            out,
        } => {
            use tether_deploy::app::commands::gains::{design_gains_command, GainOptions};
            let d = GainOptions::default();
            let o = GainOptions {
                runs,
                validation_runs,
                validation_seed,
                sampled_runs,
                percentile,
                median_weight,
                zeta_min: min_damping,
                lqr: tether_deploy::design::gains::LqrWeights {
                    length: lqr_length_m,
                    rate: lqr_rate_m_per_s,
                    force: lqr_force_n,
                },
                search: tether_deploy::design::gains::SearchSettings {
                    max_iters,
                    ..d.search
                },
                method: method.resolve()?,
            };
            design_gains_command(&scenario, out, &o).map(|(s, _)| s)
        }
        Command::Tune {
            scenario,
            out,
            grid,
            with_v0,
        } => {
            let dir = out_dir(&scenario, out)?;
            publish(|files| {
                commands::tune::run_tune_command(
                    files,
                    &scenario,
                    &dir,
                    commands::tune::TuneOptions {
                        grid,
                        with_v0,
                        ..Default::default()
                    },
                )
            })
        }
        Command::RelayBvp {
            scenario,
            given,
            value,
            out,
        } => commands::relay_bvp(
            &scenario,
            match given {
                Given::FMax => RelayGiven::FMax,
                Given::TN => RelayGiven::TN,
                Given::EndTime => RelayGiven::EndTime,
            },
            value,
            out,
        ),
        Command::Converge {
            scenario,
            segments_km,
            method,
            out,
        } => {
            let m = method.resolve()?;
            let dir = out_dir(&scenario, out)?;
            let segs: Vec<f64> = segments_km.iter().map(|s| s * 1e3).collect();
            publish(|files| {
                converge_command(files, &scenario, &segs, m, &dir, &dir).map(|(md, _)| md)
            })
        }
        Command::Sweep {
            scenarios,
            param,
            from,
            to,
            n,
            method,
            out,
        } => {
            let m = method.resolve()?;
            let dir = out.unwrap_or_else(|| PathBuf::from("out").join("sweep"));
            let values = tether_deploy::app::studies::sweep::linspace(from, to, n);
            let fig = dir.join(format!("sweep_{}.png", param.column()));
            publish(|files| {
                sweep_command(files, &scenarios, param, &values, m, &dir, &fig).map(|(md, _)| md)
            })
        }
        Command::MonteCarlo {
            scenario,
            runs,
            seed,
            method,
            shard,
            out,
        } => {
            let m = method.resolve()?;
            let dir = out_dir(&scenario, out)?;
            publish(|files| monte_carlo_command(files, &scenario, runs, seed, m, shard, &dir, &dir))
        }
        Command::Merge { dirs, out } => {
            let out = out.unwrap_or_else(|| dirs[0].clone());
            publish(|files| commands::campaign::merge(files, &dirs, &out))
        }
        Command::WorkPrecision {
            scenario,
            rtols,
            reference_rtol,
            segment_km,
            out,
        } => {
            let dir = out_dir(&scenario, out)?;
            publish(|files| {
                work_precision_command(
                    files,
                    &scenario,
                    &rtols,
                    reference_rtol,
                    segment_km.map(|s| s * 1e3),
                    &dir,
                    &dir,
                )
                .map(|(md, _)| md)
            })
        }
        Command::Reproduce {
            cases,
            figures,
            missions,
            validation,
            no_sensitivity,
            no_studies,
            mc_runs,
        } => tether_deploy::app::reproduce::reproduce(
            &tether_deploy::app::reproduce::ReproduceOptions {
                cases,
                figures,
                missions,
                validation,
                sensitivity: !no_sensitivity,
                studies: !no_studies,
                mc_runs,
            },
        ),
    }
}

/// The studies' override of the scenario's integration method.
#[derive(clap::Args)]
struct MethodArgs {
    /// Integration method for every run, replacing the scenario's: tsit45, esdirk34, tr_bdf2, bdf
    /// (sparse Jacobian), verlet (the fast fixed-structure method), rodas3 (linearly implicit, at its
    /// own tolerance 3e-6), ros34pw2 or rodas4 (at the scenario's rtol); validation/CHAIN.md.
    #[arg(long)]
    method: Option<MethodName>,
    /// Fraction of the Verlet method's stability limit, in (0, 1) (with --method verlet; default 0.5).
    #[arg(long)]
    verlet_fraction: Option<f64>,
}

impl MethodArgs {
    fn resolve(&self) -> Result<Option<tether_deploy::chain::simulate::ChainMethod>, AnyError> {
        use tether_deploy::scenario::chain::{chain_method, check_verlet_fraction};
        use tether_deploy::scenario::schema::LinearAlgebraName;
        match (self.method, self.verlet_fraction) {
            (None, None) => Ok(None),
            (Some(MethodName::Verlet), Some(f)) => {
                check_verlet_fraction("--verlet-fraction", f)?;
                Ok(Some(chain_method(
                    MethodName::Verlet,
                    LinearAlgebraName::Sparse,
                    Some(f),
                )))
            }
            (_, Some(_)) => Err("--verlet-fraction needs --method verlet".into()),
            (Some(m), None) => Ok(Some(chain_method(m, LinearAlgebraName::Sparse, None))),
        }
    }
}
