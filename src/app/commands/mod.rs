//! One library function per subcommand of the command line. Each validates its input, computes
//! everything, writes its files all together ([`crate::app::io::FileSet`]: all or none) and returns the
//! text the user reads; the binary prints it. Nothing is printed before the files are written.

pub mod campaign;
pub mod controller;
pub mod gains;
pub mod mission;
pub mod studies;
pub mod tune;

use crate::app::chain::{run_with_progress, stage_chain};
use crate::app::io::FileSet;
use crate::app::nominal::{stage_nominal, ve_curves, NominalResult};
use crate::scenario::{LawSection, Scenario, ScenarioKind};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub use crate::app::AnyError;

/// The output folder: the one given, or `out/<scenario file stem>`.
pub fn out_dir(scenario: &Path, out: Option<PathBuf>) -> Result<PathBuf, AnyError> {
    Ok(match out {
        Some(d) => d,
        None => PathBuf::from("out").join(
            scenario
                .file_stem()
                .ok_or_else(|| format!("{}: not a file name", scenario.display()))?,
        ),
    })
}

/// A failed nominal run of `sc`, with the keys of the file most likely at fault.
pub fn explain_nominal(sc: &Scenario, e: crate::app::nominal::CaseError) -> AnyError {
    match &e {
        crate::app::nominal::CaseError::Nominal(n) => {
            format!("{e}\n  check: {}", sc.nominal_failure_hint(n)).into()
        }
        _ => e.into(),
    }
}

/// A failed chain run of `sc`, with the keys of the file most likely at fault.
pub fn explain_chain(sc: &Scenario, e: &crate::chain::case::CaseError) -> String {
    use crate::chain::case::CaseError;
    match e {
        CaseError::Nominal(n) => format!("{e}\n  check: {}", sc.nominal_failure_hint(n)),
        CaseError::Chain(c) => format!("{e}\n  check: {}", sc.chain_failure_hint(c)),
    }
}

/// A failed study of `sc`, with the keys most likely at fault when one of its runs failed.
pub fn explain_study(sc: &Scenario, e: crate::app::studies::StudyError) -> AnyError {
    match &e {
        crate::app::studies::StudyError::Run { variant, source } => {
            format!("run `{variant}` failed: {}", explain_chain(sc, source)).into()
        }
        _ => e.into(),
    }
}

fn wrote(files: &[PathBuf]) -> String {
    files
        .iter()
        .map(|f| format!("wrote {}\n", f.display()))
        .collect()
}

/// `run`: one scenario of any kind; writes its CSV time series, events and summary into `out` (default
/// `out/<name>`) and returns the list of files and the main results.
pub fn run(path: &Path, out: Option<PathBuf>) -> Result<String, AnyError> {
    let sc = Scenario::load(path)?;
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&sc.name));
    let mut files = FileSet::new();
    let mut text = String::new();
    match sc.file.kind {
        ScenarioKind::Nominal => {
            let ns = sc.nominal()?;
            let r = NominalResult::run(&ns).map_err(|e| explain_nominal(&sc, e))?;
            stage_nominal(&mut files, &dir, &sc.name, &r, &sc.file.title, &sc.path)?;
            let mut q: Vec<_> = r.quantities.iter().collect();
            q.sort_by_key(|(k, _)| k.name());
            for (k, v) in q {
                let _ = writeln!(text, "  {} = {v:.6}", k.name());
            }
        }
        ScenarioKind::Chain => {
            let cs = sc.chain()?;
            let (prog, run) = run_with_progress(&cs.case).map_err(|e| explain_chain(&sc, &e))?;
            let errs = stage_chain(&mut files, &dir, &sc, &cs, &prog, &run)?;
            let _ = writeln!(
                text,
                "  final l - L = {:.6} m, final V_l - V = {:.6} m/s, max |l - L| = {:.6} m, max |V_l - V| = {:.6} m/s\n  \
                 end body offset = {:.3} m, max centre of mass altitude deviation = {:.3} m, energy balance residual = {:.3e} J",
                errs.final_length_error_m,
                errs.final_rate_error_m_per_s,
                errs.max_length_error_m,
                errs.max_rate_error_m_per_s,
                errs.end_body_offset_m,
                errs.max_cm_altitude_deviation_m,
                errs.energy_balance_residual_j
            );
        }
        ScenarioKind::Mission => {
            text.push_str(&mission::run_command(&sc, &dir, &mut files)?);
        }
        ScenarioKind::VeCurves => {
            let curves = ve_curves(&sc)?;
            let mut s = String::from("L_km");
            for (label, _) in &curves {
                s.push_str(&format!(",\"v_e/m2: {}\"", label.replace('"', "'")));
            }
            s.push('\n');
            if let Some((_, first)) = curves.first() {
                for i in 0..first.len() {
                    s.push_str(&format!("{:.12e}", first[i].0));
                    for (_, pts) in &curves {
                        s.push_str(&format!(",{:.12e}", pts[i].1));
                    }
                    s.push('\n');
                }
            }
            files.add(&dir.join(format!("{}.csv", sc.name)), s.as_bytes())?;
        }
    }
    let written = files.publish()?;
    Ok(wrote(&written) + &text)
}

/// `stability`: a*, b* for the scenario's a, the eigenvalues at its (a, b) for both readings of v_e in
/// (24), and the stability map of the (a, b) plane (`stability_map.png` in `out`).
pub fn stability(path: &Path, out: Option<PathBuf>) -> Result<String, AnyError> {
    use crate::design::stability::*;
    let sc = Scenario::load(path)?;
    let ns = sc.nominal()?;
    let (a, b) = match ns.law_section {
        LawSection::Law24 { a, b, .. } => (a, b),
        _ => return Err(format!("{}: `stability` needs law.kind = \"law24\"", sc.path).into()),
    };
    let (model, l_end) = (&ns.deployment.model, ns.deployment.l_end);
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&sc.name));
    let mut maps = Vec::new();
    let mut text = String::new();
    for ve in [VeInLaw::Variable, VeInLaw::FrozenAtEnd] {
        let m = stability_map(model, l_end, ve, (3.0 * a).max(12.0), 60)?;
        let _ = writeln!(text, "{ve:?}: a* = {:.9}", m.a_star);
        match b_star(model, a, l_end, ve, Equilibrium::ThetaZero) {
            Ok(bs) => {
                let _ = writeln!(text, "  b*(a = {a}) = {bs:.9}");
            }
            Err(e) => {
                let _ = writeln!(text, "  b*(a = {a}): {e}");
            }
        }
        let law = EndStateLaw::new(model, a, b, l_end, ve)?;
        for eq in [Equilibrium::ThetaZero, Equilibrium::ThetaPi] {
            let ev = eigenvalues(model, &law, eq);
            let txt: Vec<String> = ev
                .iter()
                .map(|l| format!("{:.6}{:+.6}i", l.re, l.im))
                .collect();
            let _ = writeln!(
                text,
                "  eigenvalues / Omega at a = {a}, b = {b}, {eq:?}: {}",
                txt.join(", ")
            );
            let _ = writeln!(
                text,
                "  planar motion asymptotically stable: {}",
                planar_asymptotically_stable(model, &law, eq)
            );
        }
        maps.push(m);
    }
    let f = dir.join("stability_map.png");
    let mut files = FileSet::new();
    files.add_with(&f, |tmp| -> Result<(), AnyError> {
        crate::app::figures::stability_map(
            &maps,
            (a, b),
            &format!("Stability of the end state of law (24): {}", sc.file.title),
            tmp,
        )?;
        Ok(())
    })?;
    let written = files.publish()?;
    Ok(text + &wrote(&written))
}

/// The parameter given to the relay boundary-value problem besides F_min.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RelayGiven {
    /// F_max (N): find t_n.
    FMax,
    /// t_n (s): find F_max.
    TN,
    /// The end time (s): find F_max and t_n.
    EndTime,
}

/// `relay-bvp`: for a relay27 scenario, given F_min and one of F_max, t_n or the end time (`value`, or the
/// scenario's F_max_N / t_n_s), find the others so that V = 0 exactly at L_end; writes the family of
/// solutions (`relay_family.csv`, `.png`) into `out`. A problem without a solution is an error, and then
/// nothing is written.
pub fn relay_bvp(
    path: &Path,
    given: RelayGiven,
    value: Option<f64>,
    out: Option<PathBuf>,
) -> Result<String, AnyError> {
    let sc = Scenario::load(path)?;
    let ns = sc.nominal()?;
    let Some(case) = ns.relay_case() else {
        return Err(format!("{}: `relay-bvp` needs law.kind = \"relay27\"", sc.path).into());
    };
    let crate::scenario::RelayCase {
        problem: p,
        f_min,
        f_max,
        t_n,
    } = case?;
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&sc.name));
    let f_lo = p.min_feasible_f_max(f_min * 1.5, f_min * 500.0, 1e-7);
    let sol = match given {
        RelayGiven::FMax => p.solve_t_n(value.unwrap_or(f_max)),
        RelayGiven::TN => p.solve_f_max(value.unwrap_or(t_n)),
        RelayGiven::EndTime => {
            let t = value.ok_or("--given end-time needs --value (s)")?;
            let lo = f_lo.as_ref().map_err(|e| e.to_string())?;
            p.solve_end_time(t, (*lo, f_min * 500.0))
        }
    }
    .map_err(|e| -> AnyError {
        match e {
            crate::design::relay::RelayError::NoSolution { .. } => format!(
                "{e}\n  check: {} (or --value), law.F_min_N, law.L_end_km, initial.V0_m_per_s and \
                 [system] of {}",
                match given {
                    RelayGiven::FMax => "law.F_max_N",
                    RelayGiven::TN => "law.t_n_s",
                    RelayGiven::EndTime => "the end time",
                },
                sc.path
            )
            .into(),
            e => e.into(),
        }
    })?;
    let mut text = format!(
        "solution: F_min = {f_min} N, F_max = {:.9} N, t_n = {:.6} s; V = 0 at t = {:.6} s with L = {:.6} m ({} programs)\n",
        sol.end.f_max, sol.end.t_n, sol.end.t_end, sol.end.l_end, sol.evaluations
    );
    let mut files = FileSet::new();
    if let Ok(lo) = &f_lo {
        let _ = writeln!(text, "smallest F_max with a solution: {lo:.9} N");
        let fam = crate::app::nominal::relay_family(&p, *lo, f_min);
        let csv = crate::app::nominal::relay_family_csv(&fam);
        files.add(&dir.join("relay_family.csv"), csv.as_bytes())?;
        files.add_with(
            &dir.join("relay_family.png"),
            |tmp| -> Result<(), AnyError> {
                crate::app::figures::relay_family(&fam, (f_max, t_n, f64::NAN), tmp)?;
                Ok(())
            },
        )?;
    }
    let written = files.publish()?;
    Ok(text + &wrote(&written))
}
