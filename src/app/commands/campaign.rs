//! Monte Carlo campaigns beyond one machine: deterministic shards and their merge.
//!
//! `monte-carlo FILE --shard K/N` runs the runs `[K runs / N, (K + 1) runs / N)` of the scenario's Monte
//! Carlo (run i draws from its own random stream, so any split gives the same samples) and writes one
//! shard file, `<name>_monte_carlo.shard-K-of-N.jsonl`: a header line (the campaign: the scenario's name
//! and a hash of its bytes, the Monte Carlo settings, the integration method, the code version; the shard
//! and its run range), one line per run (its index, sample and result or error, numbers in their shortest
//! exact decimal form), and a trailer with the count. A shard whose file is already complete and belongs
//! to the same campaign is skipped, so a re-submitted campaign runs only what is missing.
//!
//! `merge DIR...` finds the shard files, checks that they belong to one campaign and cover its runs exactly
//! once, and writes the same CSV, JSON and PNG as the single-machine `monte-carlo`, byte for byte
//! (both go through [`stage_outputs`]). It reads the shards run by run: the CSV is written as it goes, and
//! only the three reported numbers of each run are kept (for the percentiles and the figure).

use super::AnyError;
use crate::app::io::FileSet;
use crate::app::studies::monte_carlo::{
    mc_csv_row, percentile, McRun, MonteCarloSpec, MC_CSV_HEADER, REPORTED,
};
use std::fmt::Write as _;
use std::io::BufRead;
use std::path::{Path, PathBuf};

/// A shard of a campaign: number `k` of `n` (0 <= k < n).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// Its number, from 0.
    pub k: usize,
    /// The number of shards.
    pub n: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    /// "K/N" with 0 <= K < N (K is `$SLURM_ARRAY_TASK_ID` of an array `0-(N-1)`).
    fn from_str(s: &str) -> Result<Self, String> {
        let err = || format!("--shard {s}: expected K/N with 0 <= K < N, e.g. 0/4");
        let (k, n) = s.split_once('/').ok_or_else(err)?;
        let (k, n): (usize, usize) = (
            k.trim().parse().map_err(|_| err())?,
            n.trim().parse().map_err(|_| err())?,
        );
        if n == 0 || k >= n {
            return Err(err());
        }
        Ok(Self { k, n })
    }
}

impl Shard {
    /// The runs of this shard among `runs`: `[k runs / n, (k + 1) runs / n)`.
    pub fn range(&self, runs: usize) -> std::ops::Range<usize> {
        (self.k * runs / self.n)..((self.k + 1) * runs / self.n)
    }
}

/// What identifies a campaign: every shard of one campaign has the same.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Campaign {
    /// The scenario's name (file stem).
    pub scenario: String,
    /// FNV-1a 64-bit hash of the scenario file's bytes, hexadecimal.
    pub scenario_hash: String,
    /// Number of runs.
    pub runs: usize,
    /// Seed.
    pub seed: u64,
    /// "Normal" or "Uniform".
    pub spread: String,
    /// Spreads: separation speed (m/s), in-plane and out-of-plane direction (deg).
    pub spreads: (f64, f64, f64),
    /// The integration method (label).
    pub method: String,
    /// The code: crate version and git commit.
    pub version: String,
}

/// The header line of a shard file.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShardHeader {
    /// The campaign.
    pub campaign: Campaign,
    /// This shard's number.
    pub shard: usize,
    /// The number of shards.
    pub shards: usize,
    /// First run.
    pub first: usize,
    /// One past the last run.
    pub end: usize,
}

/// The trailer line of a complete shard file.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
struct Trailer {
    complete: usize,
}

/// The code version written into shards: the crate version and the git commit it was built from.
pub fn code_version() -> String {
    format!(
        "{} ({})",
        env!("CARGO_PKG_VERSION"),
        option_env!("TETHER_GIT_REV").unwrap_or("unknown")
    )
}

/// FNV-1a, 64 bits (Fowler, Noll, Vo): a fast, stable hash to recognise a file, not a cryptographic one.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The campaign of a scenario file's bytes, its name, Monte Carlo settings and method label.
pub fn campaign(name: &str, bytes: &[u8], spec: &MonteCarloSpec, method: &str) -> Campaign {
    Campaign {
        scenario: name.to_string(),
        scenario_hash: format!("{:016x}", fnv1a64(bytes)),
        runs: spec.runs,
        seed: spec.seed,
        spread: format!("{:?}", spec.spread),
        spreads: (
            spec.v0_spread,
            spec.d_theta_spread_deg,
            spec.d_beta_spread_deg,
        ),
        method: method.to_string(),
        version: code_version(),
    }
}

/// The shard file's name in its folder.
pub fn shard_file_name(name: &str, shard: Shard) -> String {
    format!("{name}_monte_carlo.shard-{}-of-{}.jsonl", shard.k, shard.n)
}

fn shard_text(header: &ShardHeader, runs: &[McRun]) -> Result<String, AnyError> {
    let mut s = serde_json::to_string(header)? + "\n";
    for r in runs {
        s.push_str(&serde_json::to_string(r)?);
        s.push('\n');
    }
    s.push_str(&serde_json::to_string(&Trailer {
        complete: runs.len(),
    })?);
    s.push('\n');
    Ok(s)
}

/// Stage the shard file of `runs` (the runs `header.first..header.end`) in `dir`.
pub fn stage_shard(
    files: &mut FileSet,
    dir: &Path,
    header: &ShardHeader,
    runs: &[McRun],
) -> Result<PathBuf, AnyError> {
    let path = dir.join(shard_file_name(
        &header.campaign.scenario,
        Shard {
            k: header.shard,
            n: header.shards,
        },
    ));
    files.add(&path, shard_text(header, runs)?.as_bytes())?;
    Ok(path)
}

/// Read a shard file's header (first line).
pub fn read_header(path: &Path) -> Result<ShardHeader, AnyError> {
    let f =
        std::fs::File::open(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut line = String::new();
    std::io::BufReader::new(f)
        .read_line(&mut line)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    serde_json::from_str(&line)
        .map_err(|e| format!("{}: not a shard file (its header: {e})", path.display()).into())
}

/// Read every run of a shard file, in order, calling `each` on each; checks that the runs are the
/// header's range in order and that the file ends with its trailer (a complete shard).
pub fn read_runs(
    path: &Path,
    header: &ShardHeader,
    mut each: impl FnMut(McRun) -> Result<(), AnyError>,
) -> Result<(), AnyError> {
    let f =
        std::fs::File::open(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let mut lines = std::io::BufReader::new(f).lines();
    lines.next();
    let mut expect = header.first;
    for line in lines {
        let line = line.map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        if let Ok(t) = serde_json::from_str::<Trailer>(&line) {
            if expect != header.end || t.complete != header.end - header.first {
                break;
            }
            return Ok(());
        }
        let run: McRun = serde_json::from_str(&line)
            .map_err(|e| format!("{}: run {expect}: {e}", path.display()))?;
        if run.index != expect {
            return Err(format!(
                "{}: run {} where run {expect} was expected",
                path.display(),
                run.index
            )
            .into());
        }
        expect += 1;
        each(run)?;
    }
    Err(format!(
        "{}: incomplete shard (runs {}..{} expected, the file ends after run {})",
        path.display(),
        header.first,
        header.end,
        expect as i64 - 1
    )
    .into())
}

/// Is there a complete shard file of `campaign`'s shard `shard` in `dir`?
pub fn shard_complete(dir: &Path, campaign: &Campaign, shard: Shard) -> bool {
    let path = dir.join(shard_file_name(&campaign.scenario, shard));
    match read_header(&path) {
        Ok(h) if &h.campaign == campaign && h.shard == shard.k && h.shards == shard.n => {
            read_runs(&path, &h, |_| Ok(())).is_ok()
        }
        _ => false,
    }
}

/// Stage the outputs of a Monte Carlo (the runs of `runs`, in order of their index) in `data_dir` (CSV,
/// JSON) and `fig_dir` (PNG); returns the markdown table of the percentiles. The single-machine command
/// and the merge both write through this function.
pub fn stage_outputs(
    files: &mut FileSet,
    name: &str,
    spec: &MonteCarloSpec,
    runs: impl Iterator<Item = Result<McRun, AnyError>>,
    data_dir: &Path,
    fig_dir: &Path,
) -> Result<String, AnyError> {
    let mut reported: Vec<[f64; 3]> = Vec::new();
    let mut failed = 0usize;
    let mut count = 0usize;
    files.add_stream(
        &data_dir.join(format!("{name}_monte_carlo.csv")),
        |w| -> Result<(), AnyError> {
            w.write_all(MC_CSV_HEADER.as_bytes())?;
            for r in runs {
                let r = r?;
                w.write_all(mc_csv_row(&r).as_bytes())?;
                match r.reported() {
                    Some(q) => reported.push(q),
                    None => failed += 1,
                }
                count += 1;
            }
            Ok(())
        },
    )?;
    if count != spec.runs {
        return Err(format!("{count} runs where the campaign has {}", spec.runs).into());
    }
    let mut md = String::from("| quantity | 5 % | 50 % | 95 % | max |\n|---|---|---|---|---|\n");
    let mut summary = serde_json::Map::new();
    for (j, (qname, unit)) in REPORTED.iter().enumerate() {
        let v: Vec<f64> = reported.iter().map(|r| r[j]).collect();
        let p = [5.0, 50.0, 95.0, 100.0].map(|q| percentile(&v, q));
        let num = |v: f64| crate::app::plot::format_number(v, 4);
        let _ = writeln!(
            md,
            "| {qname} ({unit}) | {} | {} | {} | {} |",
            num(p[0]),
            num(p[1]),
            num(p[2]),
            num(p[3])
        );
        summary.insert(
            qname.to_string(),
            serde_json::json!({"unit": unit, "p5": p[0], "p50": p[1], "p95": p[2], "max": p[3]}),
        );
    }
    summary.insert("runs".into(), serde_json::json!(count));
    summary.insert("failed_runs".into(), serde_json::json!(failed));
    files.add(
        &data_dir.join(format!("{name}_monte_carlo.json")),
        (serde_json::to_string_pretty(&serde_json::Value::Object(summary))? + "\n").as_bytes(),
    )?;
    files.add_with(
        &fig_dir.join(format!("{name}_monte_carlo.png")),
        |p| -> Result<(), AnyError> {
            crate::app::figures::monte_carlo(&format!("{} runs", spec.runs), &reported, p)?;
            Ok(())
        },
    )?;
    if failed > 0 {
        let _ = writeln!(
            md,
            "\n{failed} of {count} runs failed (their errors are in the CSV's last column); the percentiles are over the others."
        );
    }
    Ok(md)
}

/// `merge DIR...`: the shard files in `dirs` (all `*_monte_carlo.shard-*-of-*.jsonl`), checked to be one
/// campaign covering its runs exactly once, merged into the single-machine outputs in `out`.
pub fn merge(files: &mut FileSet, dirs: &[PathBuf], out: &Path) -> Result<String, AnyError> {
    let mut shards: Vec<(PathBuf, ShardHeader)> = Vec::new();
    for d in dirs {
        let entries =
            std::fs::read_dir(d).map_err(|e| format!("cannot read {}: {e}", d.display()))?;
        for e in entries.flatten() {
            let p = e.path();
            let n = p
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            if n.contains("_monte_carlo.shard-") && n.ends_with(".jsonl") && !n.starts_with('.') {
                let h = read_header(&p)?;
                shards.push((p, h));
            }
        }
    }
    let Some((first_path, first)) = shards.first().cloned() else {
        return Err(
            "no shard files (*_monte_carlo.shard-K-of-N.jsonl) in the folders given".into(),
        );
    };
    for (p, h) in &shards {
        if h.campaign != first.campaign {
            return Err(format!(
                "{} belongs to another campaign than {}: {:?} vs {:?}",
                p.display(),
                first_path.display(),
                h.campaign,
                first.campaign
            )
            .into());
        }
    }
    shards.sort_by_key(|(_, h)| (h.first, h.end));
    let runs = first.campaign.runs;
    let mut next = 0usize;
    for (p, h) in &shards {
        if h.first != next {
            return Err(if h.first > next {
                format!("runs {next}..{} are in no shard (missing shards?)", h.first)
            } else {
                format!(
                    "{} repeats runs {}..{} (a shard counted twice?)",
                    p.display(),
                    h.first,
                    next.min(h.end)
                )
            }
            .into());
        }
        next = h.end;
    }
    if next != runs {
        return Err(format!("runs {next}..{runs} are in no shard (missing shards?)").into());
    }
    let c = &first.campaign;
    let spec = MonteCarloSpec {
        runs,
        seed: c.seed,
        spread: match c.spread.as_str() {
            "Uniform" => crate::scenario::schema::Distribution::Uniform,
            _ => crate::scenario::schema::Distribution::Normal,
        },
        v0_spread: c.spreads.0,
        d_theta_spread_deg: c.spreads.1,
        d_beta_spread_deg: c.spreads.2,
    };
    // stream the runs shard by shard, in order
    let (tx, rx) = std::sync::mpsc::sync_channel::<Result<McRun, AnyError>>(1024);
    let reader = std::thread::spawn(move || {
        for (p, h) in &shards {
            if let Err(e) = read_runs(p, h, |r| tx.send(Ok(r)).map_err(|e| e.to_string().into())) {
                let _ = tx.send(Err(e));
                return;
            }
        }
    });
    let md = stage_outputs(files, &c.scenario, &spec, rx.into_iter(), out, out);
    let _ = reader.join();
    let md = md?;
    Ok(format!(
        "merged {} runs of `{}` (seed {}, {}, code {}) into {}\n\n{md}",
        runs,
        c.scenario,
        c.seed,
        c.method,
        c.version,
        out.display()
    ))
}
