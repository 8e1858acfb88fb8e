//! The layers of the crate point one way (ARCHITECTURE.md): the core numerics know nothing of the
//! scenario layer or the application layer, the scenario layer nothing of the application layer, and
//! inside the application layer each room uses only the rooms below it. Read from the sources: every
//! `crate::a::b` path outside comments is an edge from the file's module to `a` (and, inside `app`, to
//! `app::b`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The layer of a top-level module: 0 core, 1 scenario, 2 application.
fn layer(module: &str) -> Option<usize> {
    match module {
        "params" | "numerics" | "solver" | "nominal" | "control" | "design" | "chain" => Some(0),
        "scenario" => Some(1),
        "app" => Some(2),
        _ => None,
    }
}

/// The rank of a room of the application layer: a room may use rooms of lower or equal rank only, and a
/// room of equal rank only if it is itself (rank ties are independent rooms).
fn app_rank(room: &str) -> Option<usize> {
    match room {
        "io" | "plot" => Some(0),
        "nominal" | "chain" | "studies" | "mission" => Some(1),
        "figures" => Some(2),
        "report" => Some(3),
        "commands" => Some(4),
        "reproduce" => Some(5),
        _ => None,
    }
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The `crate::` paths of a source text outside comments, as (first segment, second segment).
fn crate_paths(text: &str) -> Vec<(String, String)> {
    let code: String = text
        .lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n");
    let mut out = Vec::new();
    let ident = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect()
    };
    let mut rest = code.as_str();
    while let Some(i) = rest.find("crate::") {
        rest = &rest[i + 7..];
        if let Some(block) = rest.strip_prefix('{') {
            // use crate::{a::x, b::y}
            let end = block.find('}').unwrap_or(block.len());
            for part in block[..end].split(',') {
                let p = part.trim();
                let a = ident(p);
                let b = p[a.len()..]
                    .strip_prefix("::")
                    .map(ident)
                    .unwrap_or_default();
                out.push((a, b));
            }
        } else {
            let first = ident(rest);
            let second = rest[first.len()..]
                .strip_prefix("::")
                .map(ident)
                .unwrap_or_default();
            out.push((first, second));
        }
    }
    out
}

#[test]
fn arch_layers_point_one_way() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut violations = Vec::new();
    let mut counted: BTreeMap<String, usize> = BTreeMap::new();
    for f in &files {
        let rel = f.strip_prefix(&src).unwrap();
        let parts: Vec<String> = rel
            .iter()
            .map(|c| c.to_string_lossy().trim_end_matches(".rs").to_string())
            .collect();
        let top = parts[0].clone();
        if top == "lib" || top == "bin" {
            continue;
        }
        let text = std::fs::read_to_string(f).unwrap();
        for (a, b) in crate_paths(&text) {
            *counted.entry(top.clone()).or_default() += 1;
            let (Some(from), Some(to)) = (layer(&top), layer(&a)) else {
                continue;
            };
            if to > from {
                violations.push(format!(
                    "{}: uses crate::{a} (a higher layer)",
                    rel.display()
                ));
            }
            if top == "app" && a == "app" {
                let room = parts.get(1).cloned().unwrap_or_default();
                if let (Some(rf), Some(rt)) = (app_rank(&room), app_rank(&b)) {
                    if rt > rf || (rt == rf && room != b) {
                        violations.push(format!(
                            "{}: app::{room} uses app::{b} (not below it)",
                            rel.display()
                        ));
                    }
                }
            }
        }
    }
    assert!(
        violations.is_empty(),
        "layer violations:\n{}",
        violations.join("\n")
    );
    // the check saw the crate: every layer has modules with crate:: paths
    for m in ["chain", "scenario", "app"] {
        assert!(counted.get(m).copied().unwrap_or(0) > 5, "{m}: {counted:?}");
    }
}

#[test]
fn arch_layers_check_finds_a_violation() {
    // negative control of the parser: a core file mentioning the application layer is found
    let paths = crate_paths("use crate::{app::io, params::ParamError};\nlet x = crate::scenario::Scenario; // crate::app::x");
    assert!(paths.contains(&("app".into(), "io".into())));
    assert!(paths.contains(&("scenario".into(), "Scenario".into())));
    assert!(!paths.iter().any(|(_, b)| b == "x"), "comments are skipped");
}
