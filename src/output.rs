//! Output files: CSV time series with units in the header, event logs, summary JSON; every file written to
//! a temporary name in the same folder and renamed, so a reader never sees a half-written file.
//!
//! Numbers are printed with a fixed format (`{:.12e}`), so the same run gives the same bytes.

use crate::cases::{body_positions, output_times, NominalResult};
use crate::control::program::{NominalProgram, ProgramEnd};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Write `bytes` to `path` atomically: to `.<name>.tmp` in the same folder, then rename. Creates the folder.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{name}.tmp"));
    let res = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if res.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    res
}

/// Header of the nominal time series.
pub const SERIES_HEADER: &str =
    "t_s,L_m,V_m_per_s,theta_deg,theta_dot_deg_per_s,beta_deg,beta_dot_deg_per_s,F_n_N,mode,\
x1_m,y1_m,z1_m,x2_m,y2_m,z2_m,work_J";

/// The time series of a program at `times` as CSV text: state, tension, mode and the end bodies' positions
/// relative to C in orbital axes (x radial up, y along-track, z orbit normal).
pub fn series_csv(p: &NominalProgram<'_>, times: &[f64]) -> String {
    let mut s = String::from("# positions relative to the centre of mass in orbital axes: x radial (up), y along-track, z orbit normal\n");
    s.push_str(SERIES_HEADER);
    s.push('\n');
    for &t in times {
        let pt = p.at(t);
        let (b1, b2) = body_positions(p.model(), &pt.y);
        let y = pt.y;
        let vals = [
            pt.t,
            y[0],
            y[1],
            y[2].to_degrees(),
            y[3].to_degrees(),
            y[4].to_degrees(),
            y[5].to_degrees(),
            pt.f_n,
        ];
        for v in vals {
            s.push_str(&format!("{:.12e},", v + 0.0));
        }
        s.push_str(p.law().mode_name(pt.mode));
        for v in b1.iter().chain(b2.iter()).chain(std::iter::once(&y[6])) {
            s.push_str(&format!(",{:.12e}", v + 0.0));
        }
        s.push('\n');
    }
    s
}

/// The switch events as CSV text.
pub fn events_csv(p: &NominalProgram<'_>) -> String {
    let mut s = String::from("t_s,from,to,L_m,V_m_per_s\n");
    for e in &p.switches {
        s.push_str(&format!(
            "{:.12e},{},{},{:.12e},{:.12e}\n",
            e.t, e.from, e.to, e.l, e.v
        ));
    }
    s
}

/// Summary of a nominal result as JSON (keys sorted).
pub fn summary_json(r: &NominalResult<'_>, title: &str, path: &str) -> String {
    let p = &r.program;
    let last = p.last();
    let (vmin, vmax, fmin, fmax) = p.extremes();
    let (lo, hi) = r.scenario.rate_limits;
    let below: f64 = if let Some(lo) = lo {
        p.knots()
            .windows(2)
            .filter(|w| w[0].v() < lo)
            .map(|w| w[1].t - w[0].t)
            .sum()
    } else {
        0.0
    };
    let above: f64 = if let Some(hi) = hi {
        p.knots()
            .windows(2)
            .filter(|w| w[0].v() > hi)
            .map(|w| w[1].t - w[0].t)
            .sum()
    } else {
        0.0
    };
    let v = serde_json::json!({
        "title": title,
        "scenario": path,
        "law": p.law().name(),
        "end": match p.end { ProgramEnd::Stopped => "stop condition met", ProgramEnd::TimeLimit => "t_max reached" },
        "end_state": {
            "t_s": last.t, "L_m": last.l(), "V_m_per_s": last.v(),
            "theta_deg": last.y[2].to_degrees(), "beta_deg": last.y[4].to_degrees(), "F_n_N": last.f_n,
        },
        "switches": p.switches.iter().map(|e| serde_json::json!({"t_s": e.t, "from": e.from, "to": e.to, "L_m": e.l, "V_m_per_s": e.v})).collect::<Vec<_>>(),
        "extremes": {"V_min_m_per_s": vmin, "V_max_m_per_s": vmax, "F_n_min_N": fmin, "F_n_max_N": fmax},
        "rate_limits_25": {"V_min_m_per_s": lo, "V_max_m_per_s": hi, "time_below_V_min_s": below, "time_above_V_max_s": above},
        "steps": p.steps,
        "quantities": r.quantities,
    });
    let mut s = serde_json::to_string_pretty(&v).unwrap_or_else(|_| "{}".into());
    s.push('\n');
    s
}

/// Write every output of a nominal run into `dir`: `<name>.csv`, `<name>_comparison.csv` (if any),
/// `<name>_events.csv`, `<name>_summary.json`. Everything is computed before the first file is written.
pub fn write_nominal(
    dir: &Path,
    name: &str,
    r: &NominalResult<'_>,
    title: &str,
    path: &str,
) -> std::io::Result<Vec<PathBuf>> {
    let times = output_times(&r.program, r.scenario.dt_out);
    let mut files: Vec<(PathBuf, String)> = vec![
        (
            dir.join(format!("{name}.csv")),
            series_csv(&r.program, &times),
        ),
        (
            dir.join(format!("{name}_events.csv")),
            events_csv(&r.program),
        ),
        (
            dir.join(format!("{name}_summary.json")),
            summary_json(r, title, path),
        ),
    ];
    if let Some(c) = &r.comparison {
        files.push((
            dir.join(format!("{name}_comparison.csv")),
            series_csv(c, &output_times(c, r.scenario.dt_out)),
        ));
    }
    for (p, text) in &files {
        write_atomic(p, text.as_bytes())?;
    }
    Ok(files.into_iter().map(|(p, _)| p).collect())
}
