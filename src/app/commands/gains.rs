//! `design-gains`: the choice of the feedback gains (p_l, p_V) of the law (23) on a chain scenario with
//! `[controller]` and `[monte_carlo]` (issue 15): LQR on the linearised loop, Nelder-Mead on the Monte
//! Carlo percentile of max |l - L| under the damping constraint of the sampled loop
//! (`design::gains`, `app::studies::gains`), and the designed and the paper's gains flown on a fresh
//! sample, ideal and under the scenario's controller.
//!
//! A command of its own, not a section of `tune`: `tune` chooses the program's (a, b) on the nominal
//! model under the limits (25)-(26); this chooses the feedback's gains on the chain under separation
//! errors and a sampled controller (another model, another scenario kind, another objective).

use super::studies::load_chain;
use super::AnyError;
use crate::app::io::FileSet;
use crate::app::studies::gains::{constraint, evaluate, plant, GainStats};
use crate::app::studies::progress_bar;
use crate::chain::simulate::ChainMethod;
use crate::design::gains::{design_gains, lqr, GainDesign, Lqr, LqrWeights, SearchSettings};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The paper's gains (p_l N/m, p_V N s/m), section on the discrete model.
pub const PAPER_GAINS: (f64, f64) = (0.243, 7.824);

/// The settings of `design-gains`.
#[derive(Debug, Clone, PartialEq)]
pub struct GainOptions {
    /// Runs of the in-sample Monte Carlo (the objective), from the scenario's seed.
    pub runs: usize,
    /// Runs of the fresh (out-of-sample) Monte Carlo, ideal law.
    pub validation_runs: usize,
    /// Seed of the fresh sample (must differ from the scenario's).
    pub validation_seed: u64,
    /// Runs of the fresh sample flown under the scenario's `[controller]` (0: none).
    pub sampled_runs: usize,
    /// The percentile of the objective (0..=100).
    pub percentile: f64,
    /// Weight w of the median in the objective J = P_q + w P_50 (ties of the percentile broken by the
    /// median: the tail percentile is often flat in the gains, set by runs where the brake saturates).
    pub median_weight: f64,
    /// The least damping ratio of the sampled loop.
    pub zeta_min: f64,
    /// Bryson's weights of the LQR design.
    pub lqr: LqrWeights,
    /// The search.
    pub search: SearchSettings,
    /// The integration method (None: RODAS3 at its own tolerance).
    pub method: Option<ChainMethod>,
}

impl Default for GainOptions {
    fn default() -> Self {
        Self {
            runs: 40,
            validation_runs: 200,
            validation_seed: 1,
            sampled_runs: 20,
            percentile: 95.0,
            median_weight: 0.01,
            zeta_min: 0.2,
            lqr: LqrWeights {
                length: 10.0,
                rate: 0.1,
                force: 1.0,
            },
            search: SearchSettings::default(),
            method: None,
        }
    }
}

/// What `design-gains` computed.
#[derive(Debug, Clone)]
pub struct GainReport {
    /// The LQR design.
    pub lqr: Lqr,
    /// The search (start, best, every point).
    pub design: GainDesign,
    /// The least damping ratio and the spectral radius of the sampled loop at the paper's, the LQR's and
    /// the designed gains.
    pub margins: [(f64, f64); 3],
    /// In-sample statistics at the paper's and the LQR's gains (evaluated whether they satisfy the
    /// constraint or not).
    pub in_sample: [GainStats; 2],
    /// Fresh sample, ideal law: paper's, designed.
    pub fresh: [GainStats; 2],
    /// Fresh sample under the scenario's controller: paper's, designed (empty if `sampled_runs` = 0).
    pub sampled: Vec<GainStats>,
    /// The options.
    pub options: GainOptions,
}

/// Run the gain design on the chain scenario `path` (module documentation).
pub fn gain_design(path: &Path, o: &GainOptions) -> Result<GainReport, AnyError> {
    let method = o.method.unwrap_or(ChainMethod::Rosenbrock {
        method: crate::chain::rosenbrock::RosenbrockMethod::Rodas3,
        rtol: Some(ChainMethod::RODAS3_RTOL),
    });
    let (_, cs) = load_chain(path, Some(method))?;
    let p = path.display();
    let mut mc = cs.monte_carlo.ok_or_else(|| {
        format!("{p}: design-gains needs a [monte_carlo] section (the separation errors)")
    })?;
    let base = cs.case;
    let con = constraint(&base, o.zeta_min).ok_or_else(|| {
        format!("{p}: design-gains needs a [controller] section (its sample_period_s, delay_s and rate_window_samples set the damping constraint)")
    })?;
    if !(o.percentile > 0.0 && o.percentile < 100.0) {
        return Err(format!("--percentile: {} is outside (0, 100)", o.percentile).into());
    }
    for (name, n) in [("--runs", o.runs), ("--validation-runs", o.validation_runs)] {
        if !(2..=100_000).contains(&n) {
            return Err(format!("{name}: {n} is outside [2, 100000]").into());
        }
    }
    if !(0.0..=1.0).contains(&o.median_weight) {
        return Err(format!("--median-weight: {} is outside [0, 1]", o.median_weight).into());
    }
    if o.sampled_runs > 100_000 {
        return Err(format!("--sampled-runs: {} is above 100000", o.sampled_runs).into());
    }
    if o.validation_seed == mc.seed {
        return Err(format!(
            "--validation-seed: {} is the scenario's own seed (monte_carlo.seed); the fresh sample needs another",
            o.validation_seed
        )
        .into());
    }
    let ts = con.period;
    let l = lqr(&plant(&base, base.spec.segment), ts, &o.lqr)?;
    mc.runs = o.runs;
    let q = o.percentile;
    let cache: Mutex<HashMap<(u64, u64), GainStats>> = Mutex::new(HashMap::new());
    let run_err: Mutex<Option<String>> = Mutex::new(None);
    let stats = |g: (f64, f64)| -> Option<GainStats> {
        let key = (g.0.to_bits(), g.1.to_bits());
        if let Some(s) = cache.lock().ok()?.get(&key) {
            return Some(s.clone());
        }
        match evaluate(&base, &mc, g, false, &|| {}) {
            Ok(s) => {
                cache.lock().ok()?.insert(key, s.clone());
                Some(s)
            }
            Err(e) => {
                if let Ok(mut r) = run_err.lock() {
                    r.get_or_insert(e.to_string());
                }
                None
            }
        }
    };
    let objective = |pl: f64, pv: f64| -> f64 {
        stats((pl, pv)).map_or(f64::INFINITY, |s| objective_of(&s, q, o.median_weight))
    };
    let paper_in = stats(PAPER_GAINS).ok_or_else(|| run_failure(&run_err))?;
    let lqr_in = stats(l.gains).ok_or_else(|| run_failure(&run_err))?;
    // start: the feasible one of the LQR's and the paper's gains with the lower objective (the LQR's
    // when neither is feasible)
    let cand = [(l.gains, &lqr_in), (PAPER_GAINS, &paper_in)];
    let feasible = |g: (f64, f64)| con.violation(g.0, g.1) == 0.0;
    let start = match cand.iter().filter(|(g, _)| feasible(*g)).min_by(|a, b| {
        objective_of(a.1, q, o.median_weight).total_cmp(&objective_of(b.1, q, o.median_weight))
    }) {
        Some(c) => c.0,
        // neither feasible: the LQR's gains scaled down by 0.9^k until the constraint holds
        None => (0..100)
            .map(|k| 0.9f64.powi(k))
            .map(|c| (c * l.gains.0, c * l.gains.1))
            .find(|g| feasible(*g))
            .unwrap_or(l.gains),
    };
    let design = design_gains(&objective, &con, start, &o.search)?;
    let best = (design.best.p_l, design.best.p_v);
    let margin = |g: (f64, f64)| (con.damping(g.0, g.1), con.radius(g.0, g.1));
    let margins = [margin(PAPER_GAINS), margin(l.gains), margin(best)];
    let mut fresh_spec = mc;
    fresh_spec.seed = o.validation_seed;
    fresh_spec.runs = o.validation_runs;
    let bar = progress_bar(2 * o.validation_runs, "fresh sample");
    let fresh = [
        evaluate(&base, &fresh_spec, PAPER_GAINS, false, &|| bar.inc(1))?,
        evaluate(&base, &fresh_spec, best, false, &|| bar.inc(1))?,
    ];
    bar.finish_and_clear();
    let mut sampled = Vec::new();
    if o.sampled_runs > 0 {
        let mut s_spec = fresh_spec;
        s_spec.runs = o.sampled_runs;
        let bar = progress_bar(2 * o.sampled_runs, "sampled controller");
        sampled.push(evaluate(&base, &s_spec, PAPER_GAINS, true, &|| bar.inc(1))?);
        sampled.push(evaluate(&base, &s_spec, best, true, &|| bar.inc(1))?);
        bar.finish_and_clear();
    }
    Ok(GainReport {
        lqr: l,
        design,
        margins,
        in_sample: [paper_in, lqr_in],
        fresh,
        sampled,
        options: o.clone(),
    })
}

/// The objective J = P_q(max |l - L|) + w P_50(max |l - L|), m.
pub fn objective_of(s: &GainStats, q: f64, w: f64) -> f64 {
    s.length_percentile(q) + w * s.length_percentile(50.0)
}

fn run_failure(e: &Mutex<Option<String>>) -> AnyError {
    e.lock()
        .ok()
        .and_then(|g| g.clone())
        .unwrap_or_else(|| "a Monte Carlo run failed".into())
        .into()
}

fn fmt_stats(s: &GainStats, q: f64) -> String {
    format!(
        "p50 = {:.3} m, p{q} = {:.3} m, max = {:.3} m; end-body offset p50 = {:.1} m, p{q} = {:.1} m{}",
        s.length_percentile(50.0),
        s.length_percentile(q),
        s.length_percentile(100.0),
        s.offset_percentile(50.0),
        s.offset_percentile(q),
        if s.failures.is_empty() {
            String::new()
        } else {
            format!(" ({} failed)", s.failures.len())
        }
    )
}

/// The text summary of a [`GainReport`] for the terminal and `REPORT.md`.
pub fn summary(r: &GainReport, scenario: &str) -> String {
    let o = &r.options;
    let q = o.percentile;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "gain design on {scenario}: objective J = p{q} + {} p50 of max |l - L| over {} runs (seed of the scenario), ideal law (23), RODAS3 unless --method; constraint: least damping ratio of the sampled loop >= {} at T_s, delay and rate window of [controller]",
        o.median_weight, o.runs, o.zeta_min
    );
    let k = &r.lqr.k;
    let _ = writeln!(
        s,
        "  LQR (Bryson: {} m, {} m/s, {} N; {} doubling steps, Riccati residual {:.1e}, closed-loop radius {:.6}): K = [{}]; law gains (K1 + K3, K2 + K4) = ({:.4}, {:.4})",
        o.lqr.length,
        o.lqr.rate,
        o.lqr.force,
        r.lqr.steps,
        r.lqr.residual,
        r.lqr.closed_loop_radius,
        k.iter().map(|v| format!("{v:.4e}")).collect::<Vec<_>>().join(", "),
        r.lqr.gains.0,
        r.lqr.gains.1
    );
    let names = ["paper's (0.243, 7.824)", "LQR", "designed"];
    let gains = [
        PAPER_GAINS,
        r.lqr.gains,
        (r.design.best.p_l, r.design.best.p_v),
    ];
    for ((n, g), (d, rho)) in names.iter().zip(gains).zip(r.margins) {
        let _ = writeln!(
            s,
            "  {n}: p_l = {:.4} N/m, p_V = {:.4} N s/m; least damping ratio {d:.4}, spectral radius {rho:.6}{}",
            g.0,
            g.1,
            if d >= o.zeta_min { "" } else { " (violates the constraint)" }
        );
    }
    let _ = writeln!(
        s,
        "  search: start ({:.4}, {:.4}), {} points evaluated ({} simulated), best ({:.4}, {:.4})",
        r.design.start.p_l,
        r.design.start.p_v,
        r.design.history.len(),
        r.design
            .history
            .iter()
            .filter(|p| p.objective.is_some())
            .count(),
        r.design.best.p_l,
        r.design.best.p_v
    );
    let best_in = r.design.best.objective.unwrap_or(f64::NAN);
    let _ = writeln!(
        s,
        "  in-sample ({} runs): paper's {} (J = {:.3} m)\n                      LQR     {} (J = {:.3} m)\n                      designed J = {best_in:.3} m",
        o.runs,
        fmt_stats(&r.in_sample[0], q),
        objective_of(&r.in_sample[0], q, o.median_weight),
        fmt_stats(&r.in_sample[1], q),
        objective_of(&r.in_sample[1], q, o.median_weight)
    );
    let _ = writeln!(
        s,
        "  fresh sample (seed {}, {} runs), ideal law: paper's  {}\n                                              designed {}",
        o.validation_seed,
        o.validation_runs,
        fmt_stats(&r.fresh[0], q),
        fmt_stats(&r.fresh[1], q)
    );
    if let [a, b] = r.sampled.as_slice() {
        let _ = writeln!(
            s,
            "  fresh sample, first {} runs, under [controller]: paper's  {}\n                                              designed {}",
            o.sampled_runs,
            fmt_stats(a, q),
            fmt_stats(b, q)
        );
    }
    s
}

/// The CSV of the search's points: p_l, p_V, least damping ratio, objective (empty: not simulated).
pub fn history_csv(d: &GainDesign) -> String {
    let mut s = String::from("p_l_N_per_m,p_V_N_s_per_m,least_damping_ratio,objective_m\n");
    for p in &d.history {
        let _ = writeln!(
            s,
            "{:.9e},{:.9e},{:.9e},{}",
            p.p_l,
            p.p_v,
            p.damping,
            p.objective.map_or(String::new(), |j| format!("{j:.9e}"))
        );
    }
    s
}

/// The CSV of the distributions: one row per run of each evaluated set.
pub fn distributions_csv(r: &GainReport) -> String {
    let mut s = String::from(
        "set,controller,p_l_N_per_m,p_V_N_s_per_m,run,max_length_error_m,end_body_offset_m\n",
    );
    let mut add = |name: &str, ctl: &str, st: &GainStats| {
        for (i, (a, b)) in st
            .max_length_error
            .iter()
            .zip(&st.end_body_offset)
            .enumerate()
        {
            let _ = writeln!(s, "{name},{ctl},{},{},{i},{a:.9e},{b:.9e}", st.p_l, st.p_v);
        }
    };
    add("paper in-sample", "ideal", &r.in_sample[0]);
    add("LQR in-sample", "ideal", &r.in_sample[1]);
    add("paper fresh", "ideal", &r.fresh[0]);
    add("designed fresh", "ideal", &r.fresh[1]);
    if let [a, b] = r.sampled.as_slice() {
        add("paper fresh", "sampled", a);
        add("designed fresh", "sampled", b);
    }
    s
}

/// `design-gains`: run [`gain_design`] and write `<name>_gain_design.csv` (the search),
/// `<name>_gain_distributions.csv` and `<name>_gain_distributions.png` (empirical CDFs) into `out`
/// (default `out/<name>`) all together; returns the summary.
pub fn design_gains_command(
    path: &Path,
    out: Option<PathBuf>,
    o: &GainOptions,
) -> Result<(String, GainReport), AnyError> {
    let mut files = FileSet::new();
    let (text, r) = design_gains_into(&mut files, path, out, o)?;
    let written = files.publish()?;
    let mut s: String = written
        .iter()
        .map(|f| format!("wrote {}\n", f.display()))
        .collect();
    s.push_str(&text);
    Ok((s, r))
}

/// [`design_gains_command`] staging its files in `files` (published by the caller); returns the
/// summary and the report.
pub fn design_gains_into(
    files: &mut FileSet,
    path: &Path,
    out: Option<PathBuf>,
    o: &GainOptions,
) -> Result<(String, GainReport), AnyError> {
    let sc = crate::scenario::Scenario::load(path)?;
    let r = gain_design(path, o)?;
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&sc.name));
    files.add(
        &dir.join(format!("{}_gain_design.csv", sc.name)),
        history_csv(&r.design).as_bytes(),
    )?;
    files.add(
        &dir.join(format!("{}_gain_distributions.csv", sc.name)),
        distributions_csv(&r).as_bytes(),
    )?;
    let fig = dir.join(format!("{}_gain_distributions.png", sc.name));
    let ctl = crate::scenario::Scenario::load(path)?
        .chain()?
        .case
        .controller
        .map(|c| {
            format!(
                "T_s = {} s, q = {} m, sigma = {} m, N = {}",
                c.sample_period, c.encoder_count, c.length_noise, c.rate_window
            )
        })
        .unwrap_or_default();
    files.add_with(&fig, |tmp| -> Result<(), AnyError> {
        crate::app::figures::gain_distributions(&r.fresh, &r.sampled, o.percentile, &ctl, tmp)?;
        Ok(())
    })?;
    Ok((summary(&r, &path.display().to_string()), r))
}
