//! Hostile and mistaken scenario files through the real binary (issue 13): whatever is done to a paper
//! case, `tether-deploy run FILE --out DIR` must end by itself, without a panic or a signal, and either
//! succeed or fail with a message that names a key of the file (or locates a syntax error by line),
//! leaving nothing behind.
//!
//! The mutations are generated from the paper cases (and `validation/tuning/law24_limits.toml`) made
//! cheap first (10 km chain segments; the law (24) chain case with the Verlet method), edited as a
//! `toml::Table`: a key deleted, duplicated, renamed, given another type, set to nan, inf, 0, -1, 1e-300,
//! 1e-6, 1e6, 1e12, 1e300, ..., scaled by 1e-3 or 1e3 (km against m), two keys swapped or set at once;
//! a section deleted or duplicated, an unknown key or section, an empty `[[paper]]` or `[[fig3.curve]]`,
//! a kind exchanged; physically inconsistent combinations (F_min >= F_max, t_n >= t_max, L0 >= L_end,
//! V_min > V_max, altitude < L_end, segment < L0, ...); and on the bytes: truncation, a flipped bit,
//! invalid UTF-8, a NUL, a very long line, deep nesting.
//!
//! What each case asserts, and why (the file's own words are the user's only way to find the mistake):
//!
//! 1. the run ends within [`CHILD_TIMEOUT`] (a hang is killed and fails the case);
//! 2. no signal (an abort from an allocation without bound hits the address-space limit
//!    [`MEMORY_LIMIT_KIB`] and is a signal);
//! 3. no panic (exit 101 or "panicked" on stderr), and the exit status is 0 or 1;
//! 4. after a failure: the message names a key present in the file (`law.F_max_N`, `paper[2].value`, or
//!    a section and its key in backticks, or the mutated key that a deletion removed), or says where the
//!    text is not valid TOML/UTF-8 (`line N`, `byte N`);
//! 5. after a failure: no file in `--out` (an empty folder is allowed) nor in the working folder;
//! 6. after any run: no temporary file (a name containing `.tmp`).
//!
//! `prop_mutated_scenarios_fail_cleanly` runs 256 cases from the fixed seed of
//! [`common::proptest_config`] (`PROPTEST_CASES` sets the number, `PROPTEST_RNG_SEED` explores others);
//! `prop_mutated_scenarios_fail_cleanly_5000` is its slow companion; `survey_mutated_scenarios` runs many
//! cases without stopping at the first failure and prints every failure grouped by cause.
#![cfg(unix)]

mod common;

use proptest::prelude::*;
use proptest::sample::Index;
use proptest::strategy::ValueTree;
use std::collections::BTreeMap;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};
use toml::{Table, Value};

/// The sources of the mutations: every paper case and the tuning case with all four limits.
const BASES: &[(&str, &str)] = &[
    ("law24_fig2", include_str!("../paper-cases/law24_fig2.toml")),
    (
        "relay27_fig4",
        include_str!("../paper-cases/relay27_fig4.toml"),
    ),
    ("ve_fig3", include_str!("../paper-cases/ve_fig3.toml")),
    (
        "chain_law24_fig5a",
        include_str!("../paper-cases/chain_law24_fig5a.toml"),
    ),
    (
        "chain_relay27_fig5b",
        include_str!("../paper-cases/chain_relay27_fig5b.toml"),
    ),
    (
        "law24_limits",
        include_str!("../validation/tuning/law24_limits.toml"),
    ),
];

/// A run still going after this is a hang: it is killed and the case fails. The unmutated cheap bases
/// take 0.05-0.3 s; a valid mutation may take a few seconds.
const CHILD_TIMEOUT: Duration = Duration::from_secs(30);

/// Address-space limit of the child (`ulimit -v`, KiB): an allocation without bound aborts instead of
/// taking the machine.
const MEMORY_LIMIT_KIB: u64 = 4 << 20;

/// Special values a number is set to (the list and a few more).
const SPECIALS: [f64; 17] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -1.0,
    1e-300,
    1e-6,
    1e6,
    1e12,
    1e300,
    -1e300,
    -0.0,
    5e-324,
    1e-12,
    1e-3,
    -1e-6,
    f64::MAX,
];

/// Factors a number is multiplied by (km against m, and smaller mistakes).
const SCALES: [f64; 5] = [1e-3, 1e3, 0.5, 2.0, 10.0];

// ------------------------------------------------------------------------------------- key paths

/// One step of a key path: a key of a table or an element of an array of tables.
#[derive(Clone, Debug, PartialEq)]
enum Seg {
    K(String),
    I(usize),
}

type KeyPath = Vec<Seg>;

/// The program's spelling of a path: `law.F_max_N`, `paper[2].value`, `fig3.curve[0].m1_kg`.
fn dotted(p: &[Seg]) -> String {
    let mut s = String::new();
    for seg in p {
        match seg {
            Seg::K(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::I(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

fn is_table_array(v: &Value) -> bool {
    matches!(v, Value::Array(a) if !a.is_empty() && a.iter().all(Value::is_table))
}

/// (leaves, tables) of a document: every non-table value, and every section, sub-table and element of
/// an array of tables, in the table's order.
fn walk(v: &Value) -> (Vec<KeyPath>, Vec<KeyPath>) {
    fn rec(v: &Value, prefix: &mut KeyPath, leaves: &mut Vec<KeyPath>, tables: &mut Vec<KeyPath>) {
        let Value::Table(t) = v else { return };
        for (k, x) in t {
            prefix.push(Seg::K(k.clone()));
            if x.is_table() {
                tables.push(prefix.clone());
                rec(x, prefix, leaves, tables);
            } else if is_table_array(x) {
                for (i, el) in x.as_array().unwrap().iter().enumerate() {
                    prefix.push(Seg::I(i));
                    tables.push(prefix.clone());
                    rec(el, prefix, leaves, tables);
                    prefix.pop();
                }
            } else {
                leaves.push(prefix.clone());
            }
            prefix.pop();
        }
    }
    let (mut leaves, mut tables) = (Vec::new(), Vec::new());
    rec(v, &mut Vec::new(), &mut leaves, &mut tables);
    (leaves, tables)
}

fn nav<'a>(v: &'a Value, p: &[Seg]) -> Option<&'a Value> {
    let mut cur = v;
    for s in p {
        cur = match (s, cur) {
            (Seg::K(k), Value::Table(t)) => t.get(k)?,
            (Seg::I(i), Value::Array(a)) => a.get(*i)?,
            _ => return None,
        };
    }
    Some(cur)
}

fn nav_mut<'a>(v: &'a mut Value, p: &[Seg]) -> Option<&'a mut Value> {
    let mut cur = v;
    for s in p {
        cur = match (s, cur) {
            (Seg::K(k), Value::Table(t)) => t.get_mut(k)?,
            (Seg::I(i), Value::Array(a)) => a.get_mut(*i)?,
            _ => return None,
        };
    }
    Some(cur)
}

fn remove(v: &mut Value, p: &[Seg]) -> Option<Value> {
    let (last, parent) = p.split_last()?;
    match (last, nav_mut(v, parent)?) {
        (Seg::K(k), Value::Table(t)) => t.remove(k),
        (Seg::I(i), Value::Array(a)) if *i < a.len() => Some(a.remove(*i)),
        _ => None,
    }
}

/// Set the value at `p` (creating the last key, not the sections); false if its parent is missing.
fn set(v: &mut Value, p: &[Seg], new: Value) -> bool {
    let Some((last, parent)) = p.split_last() else {
        return false;
    };
    match (last, nav_mut(v, parent)) {
        (Seg::K(k), Some(Value::Table(t))) => {
            t.insert(k.clone(), new);
            true
        }
        (Seg::I(i), Some(Value::Array(a))) if *i < a.len() => {
            a[*i] = new;
            true
        }
        _ => false,
    }
}

fn path(s: &str) -> KeyPath {
    s.split('.').map(|k| Seg::K(k.to_string())).collect()
}

fn num(v: &Value, p: &str) -> Option<f64> {
    match nav(v, &path(p))? {
        Value::Float(f) => Some(*f),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

// ------------------------------------------------------------------------------------- mutations

/// A new value for a key.
#[derive(Clone, Debug)]
enum NewValue {
    /// One of [`SPECIALS`] (an integer key gets an integer where the value is one).
    Special(usize),
    /// The old number times one of [`SCALES`].
    Scale(usize),
    /// A string (the old value's text; an empty string for a string).
    Str,
    /// `true`.
    Bool,
    /// `[old]`.
    Array,
    /// `{ value = old }`.
    Table,
    /// A name: empty, misspelt (`old + "x"`), upper case; a number for a string key.
    Name(usize),
}

/// One mutation of a base (indices are resolved against the base's keys when applied).
#[derive(Clone, Debug)]
enum Op {
    Delete(Index),
    Duplicate(Index),
    Rename(Index),
    Set(Index, NewValue),
    Pair(Index, NewValue, Index, NewValue),
    Swap(Index, Index),
    DeleteTable(Index),
    DupTable(Index),
    UnknownKey(Index),
    UnknownSection,
    EmptyArray,
    KindSwitch(usize, usize),
    Cross(usize),
    Truncate(Index),
    BitFlip(Index, u8),
    Insert(Index, usize),
    LongLine(usize),
}

/// A test case: a base and a mutation.
#[derive(Clone, Debug)]
struct Case {
    base: usize,
    op: Op,
}

fn new_value_strategy() -> impl Strategy<Value = NewValue> {
    prop_oneof![
        6 => (0..SPECIALS.len()).prop_map(NewValue::Special),
        2 => (0..SCALES.len()).prop_map(NewValue::Scale),
        1 => Just(NewValue::Str),
        1 => Just(NewValue::Bool),
        1 => Just(NewValue::Array),
        1 => Just(NewValue::Table),
        1 => (0..3usize).prop_map(NewValue::Name),
    ]
}

fn op_strategy() -> impl Strategy<Value = Op> {
    let i = any::<Index>;
    prop_oneof![
        2 => i().prop_map(Op::Delete),
        1 => i().prop_map(Op::Duplicate),
        1 => i().prop_map(Op::Rename),
        8 => (i(), new_value_strategy()).prop_map(|(a, v)| Op::Set(a, v)),
        3 => (i(), new_value_strategy(), i(), new_value_strategy())
            .prop_map(|(a, v, b, w)| Op::Pair(a, v, b, w)),
        2 => (i(), i()).prop_map(|(a, b)| Op::Swap(a, b)),
        1 => i().prop_map(Op::DeleteTable),
        1 => i().prop_map(Op::DupTable),
        1 => i().prop_map(Op::UnknownKey),
        1 => Just(Op::UnknownSection),
        1 => Just(Op::EmptyArray),
        1 => (0..3usize, 0..3usize).prop_map(|(a, b)| Op::KindSwitch(a, b)),
        4 => (0..CROSS_CASES).prop_map(Op::Cross),
        2 => i().prop_map(Op::Truncate),
        2 => (i(), 0..8u8).prop_map(|(a, b)| Op::BitFlip(a, b)),
        2 => (i(), 0..JUNK.len()).prop_map(|(a, b)| Op::Insert(a, b)),
        1 => (0..4usize).prop_map(Op::LongLine),
    ]
}

fn case_strategy() -> impl Strategy<Value = Case> {
    (0..BASES.len(), op_strategy()).prop_map(|(base, op)| Case { base, op })
}

/// Byte sequences inserted: invalid UTF-8 of several kinds and a NUL.
const JUNK: [&[u8]; 6] = [
    b"\xff",
    b"\xc3\x28",
    b"\xed\xa0\x80",
    b"\xf0\x28\x8c\x28",
    b"\x80",
    b"\x00",
];

/// A base made cheap to run: 10 km chain segments, and the Verlet method for the law (24) chain case
/// (whose Tsit45 run takes seconds); the nominal cases run in about 0.1 s as they are.
fn cheap_base(i: usize) -> Value {
    let (name, text) = BASES[i];
    let mut v = Value::Table(text.parse::<Table>().expect("a paper case parses"));
    if name.starts_with("chain") {
        set(&mut v, &path("chain.segment_km"), Value::Float(10.0));
    }
    if name == "chain_law24_fig5a" {
        set(
            &mut v,
            &path("chain.method"),
            Value::String("verlet".into()),
        );
    }
    v
}

fn as_f64(v: &Value) -> Option<f64> {
    match v {
        Value::Float(f) => Some(*f),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

fn make_value(old: &Value, nv: &NewValue) -> Value {
    let int = matches!(old, Value::Integer(_));
    let number = |x: f64| {
        if int
            && x.is_finite()
            && x == x.trunc()
            && x.abs() < 9e18
            && !(x == 0.0 && x.is_sign_negative())
        {
            Value::Integer(x as i64)
        } else {
            Value::Float(x)
        }
    };
    match nv {
        NewValue::Special(k) => number(SPECIALS[*k]),
        NewValue::Scale(k) => number(as_f64(old).unwrap_or(1.0) * SCALES[*k]),
        NewValue::Str => match old {
            Value::String(_) => Value::String(String::new()),
            other => Value::String(other.to_string()),
        },
        NewValue::Bool => Value::Boolean(true),
        NewValue::Array => Value::Array(vec![old.clone()]),
        NewValue::Table => {
            let mut t = Table::new();
            t.insert("value".into(), old.clone());
            Value::Table(t)
        }
        NewValue::Name(k) => match old {
            Value::String(s) => Value::String(match k {
                0 => String::new(),
                1 => format!("{s}x"),
                _ => s.to_uppercase(),
            }),
            _ => Value::String("x".into()),
        },
    }
}

/// Number of cross-key combinations in [`cross`].
const CROSS_CASES: usize = 24;

/// Cross-key combination `k` (the next applicable one from `k` on): the description and the key it
/// names.
fn cross(v: &mut Value, k: usize) -> Option<(String, String)> {
    for j in 0..CROSS_CASES {
        let c = (k + j) % CROSS_CASES;
        let mut w = v.clone();
        if let Some(r) = cross_one(&mut w, c) {
            *v = w;
            return Some(r);
        }
    }
    None
}

/// Set an existing key; None if it is absent.
fn put(v: &mut Value, key: &str, x: Value) -> Option<()> {
    nav(v, &path(key))?;
    set(v, &path(key), x).then_some(())
}

fn cross_one(v: &mut Value, c: usize) -> Option<(String, String)> {
    let f = |x: f64| Value::Float(x);
    let fmin = num(v, "law.F_min_N");
    let fmax = num(v, "law.F_max_N");
    let tn = num(v, "law.t_n_s");
    let tmax = num(v, "stop.t_max_s");
    let l0 = num(v, "initial.L0_m");
    let v0 = num(v, "initial.V0_m_per_s");
    let lend = num(v, "law.L_end_km");
    let m1 = num(v, "system.m1_kg");
    let rho = num(v, "system.rho_kg_per_km");
    let (a, b) = (num(v, "law.V_min_m_per_s"), num(v, "law.V_max_m_per_s"));
    let desc = |s: &str, key: &str| Some((s.to_string(), key.to_string()));
    match c {
        0 => {
            put(v, "law.F_min_N", f(fmax?))?;
            desc("F_min = F_max", "law.F_min_N")
        }
        1 => {
            put(v, "law.F_min_N", f(2.0 * fmax?))?;
            desc("F_min = 2 F_max", "law.F_min_N")
        }
        2 => {
            put(v, "law.t_n_s", f(tmax?))?;
            desc("t_n = t_max", "law.t_n_s")
        }
        3 => {
            put(v, "law.t_n_s", f(2.0 * tmax?))?;
            desc("t_n = 2 t_max", "law.t_n_s")
        }
        4 => {
            put(v, "initial.L0_m", f(lend? * 1e3))?;
            desc("L0 = L_end", "initial.L0_m")
        }
        5 => {
            put(v, "law.L_end_km", f(l0? * 1e-3 / 2.0))?;
            desc("L_end = L0 / 2", "law.L_end_km")
        }
        6 => {
            let (a, b) = (a?, b?);
            put(v, "law.V_min_m_per_s", f(b))?;
            put(v, "law.V_max_m_per_s", f(a))?;
            desc("V_min > V_max (swapped)", "law.V_min_m_per_s")
        }
        7 => {
            lend?;
            put(v, "orbit.altitude_km", f(10.0))?;
            desc("altitude 10 km under the tether", "orbit.altitude_km")
        }
        8 => {
            put(v, "orbit.altitude_km", f(lend? / 2.0))?;
            desc("altitude = L_end / 2", "orbit.altitude_km")
        }
        9 => {
            put(v, "chain.segment_km", f(l0? * 1e-3 / 2.0))?;
            desc("segment = L0 / 2", "chain.segment_km")
        }
        10 => {
            put(v, "chain.segment_km", f(1e-3))?;
            desc("segment = 1 m", "chain.segment_km")
        }
        11 => {
            let _ = rho?;
            put(v, "system.rho_kg_per_km", f(2.0 * m1? / lend?))?;
            desc("tether twice as heavy as body 1", "system.rho_kg_per_km")
        }
        12 => {
            put(v, "chain.dt_out_s", f(2.0 * tmax?))?;
            desc("chain output interval 2 t_max", "chain.dt_out_s")
        }
        13 => {
            put(v, "output.dt_s", f(2.0 * tmax?))?;
            desc("output interval 2 t_max", "output.dt_s")
        }
        14 => {
            nav(v, &path("chain"))?;
            put(v, "chain.F_min_N", f(2.0 * fmax?))?;
            desc("brake F_min = 2 law F_max", "chain.F_min_N")
        }
        15 => {
            put(v, "initial.theta0_deg", f(88.99))?;
            desc("theta0 = 88.99 deg", "initial.theta0_deg")
        }
        16 => {
            let p = vec![
                Seg::K("fig3".into()),
                Seg::K("curve".into()),
                Seg::I(3),
                Seg::K("m1_kg".into()),
            ];
            nav(v, &p)?;
            set(v, &p, f(1e-3)).then_some(())?;
            desc("curve m1 = 1 g", "fig3.curve[3].m1_kg")
        }
        17 => {
            put(v, "fig3.L_max_km", f(2.0 * m1? / rho?))?;
            desc("L_max twice m1 / rho", "fig3.L_max_km")
        }
        18 => {
            let p = vec![Seg::K("paper".into()), Seg::I(0), Seg::K("bound".into())];
            nav(v, &p[..2])?;
            set(v, &p, Value::String("between".into())).then_some(())?;
            desc("paper[0] between without upper", "paper[0].bound")
        }
        19 => {
            let value = as_f64(nav(
                v,
                &[Seg::K("paper".into()), Seg::I(0), Seg::K("value".into())],
            )?)?;
            let p0 = [Seg::K("paper".into()), Seg::I(0)];
            set(
                v,
                &[p0[0].clone(), p0[1].clone(), Seg::K("bound".into())],
                Value::String("between".into()),
            );
            set(
                v,
                &[p0[0].clone(), p0[1].clone(), Seg::K("upper".into())],
                f(value - 1.0),
            );
            desc("paper[0] upper < value", "paper[0].upper")
        }
        20 => {
            put(v, "stop.t_max_s", f(l0? / v0?))?;
            desc("t_max = t0 = L0 / V0", "stop.t_max_s")
        }
        21 => {
            put(v, "stop.delta_l_m", f(2.0 * lend? * 1e3))?;
            desc("delta_l = 2 L_end", "stop.delta_l_m")
        }
        22 => {
            put(v, "law.F_max_N", f(fmin? / 2.0))?;
            desc("F_max = F_min / 2", "law.F_max_N")
        }
        23 => {
            put(v, "stop.t_max_s", f(tn? / 2.0))?;
            desc("t_max = t_n / 2", "stop.t_max_s")
        }
        _ => None,
    }
}

/// The header line of the table at `p` in `toml::to_string`'s output, and which occurrence of it.
fn header_of(p: &[Seg]) -> Option<(String, usize)> {
    if p.is_empty() {
        return None;
    }
    let names: Vec<&str> = p
        .iter()
        .filter_map(|s| match s {
            Seg::K(k) => Some(k.as_str()),
            Seg::I(_) => None,
        })
        .collect();
    match p.last() {
        Some(Seg::I(i)) => Some((format!("[[{}]]", names.join(".")), *i)),
        _ => Some((format!("[{}]", names.join(".")), 0)),
    }
}

/// The range of lines of the table at `p` (header excluded), or the top level for an empty `p`.
fn table_lines(lines: &[&str], p: &[Seg]) -> Option<(usize, usize)> {
    let start = match header_of(p) {
        None => 0,
        Some((h, n)) => {
            lines
                .iter()
                .enumerate()
                .filter(|(_, l)| l.trim() == h)
                .nth(n)?
                .0
                + 1
        }
    };
    let end = (start..lines.len())
        .find(|&i| lines[i].trim_start().starts_with('['))
        .unwrap_or(lines.len());
    Some((start, end))
}

/// What a mutation made: the bytes of the file, a description, the key it concerns (if any).
struct Mutant {
    bytes: Vec<u8>,
    what: String,
    key: Option<String>,
}

fn to_text(v: &Value) -> Option<String> {
    toml::to_string(v.as_table()?).ok()
}

/// Apply a mutation; None when the serializer cannot write the result or a textual edit finds no place.
fn apply(case: &Case) -> Option<Mutant> {
    let (name, _) = BASES[case.base];
    let mut v = cheap_base(case.base);
    let (leaves, tables) = walk(&v);
    let text = to_text(&v)?;
    let leaf = |i: &Index| leaves[i.index(leaves.len())].clone();
    let numeric: Vec<KeyPath> = leaves
        .iter()
        .filter(|p| nav(&v, p).and_then(as_f64).is_some())
        .cloned()
        .collect();
    let done = |v: &Value, what: String, key: Option<String>| {
        Some(Mutant {
            bytes: to_text(v)?.into_bytes(),
            what: format!("{name}: {what}"),
            key,
        })
    };
    match &case.op {
        Op::Delete(i) => {
            let p = leaf(i);
            remove(&mut v, &p)?;
            done(&v, format!("delete {}", dotted(&p)), Some(dotted(&p)))
        }
        Op::Rename(i) => {
            let p = leaf(i);
            let old = remove(&mut v, &p)?;
            let mut q = p.clone();
            if let Some(Seg::K(k)) = q.last_mut() {
                k.push_str("_x");
            }
            set(&mut v, &q, old);
            done(
                &v,
                format!("rename {} to {}", dotted(&p), dotted(&q)),
                Some(dotted(&q)),
            )
        }
        Op::Duplicate(i) => {
            let p = leaf(i);
            let lines: Vec<&str> = text.lines().collect();
            let (a, b) = table_lines(&lines, &p[..p.len() - 1])?;
            let Some(Seg::K(k)) = p.last() else {
                return None;
            };
            let at = (a..b).find(|&j| {
                lines[j]
                    .strip_prefix(k.as_str())
                    .is_some_and(|r| r.trim_start().starts_with('='))
            })?;
            let mut out: Vec<&str> = lines.clone();
            out.insert(at + 1, lines[at]);
            Some(Mutant {
                bytes: (out.join("\n") + "\n").into_bytes(),
                what: format!("{name}: duplicate {}", dotted(&p)),
                key: Some(dotted(&p)),
            })
        }
        Op::Set(i, nv) => {
            let p = leaf(i);
            let new = make_value(nav(&v, &p)?, nv);
            let what = format!("{} = {new}", dotted(&p));
            set(&mut v, &p, new);
            done(&v, what, Some(dotted(&p)))
        }
        Op::Pair(i, nv, j, nw) => {
            if numeric.len() < 2 {
                return None;
            }
            let p = numeric[i.index(numeric.len())].clone();
            let mut q = numeric[j.index(numeric.len())].clone();
            if q == p {
                q = numeric[(j.index(numeric.len()) + 1) % numeric.len()].clone();
            }
            let a = make_value(nav(&v, &p)?, nv);
            let b = make_value(nav(&v, &q)?, nw);
            let what = format!("{} = {a}, {} = {b}", dotted(&p), dotted(&q));
            set(&mut v, &p, a);
            set(&mut v, &q, b);
            done(&v, what, Some(dotted(&p)))
        }
        Op::Swap(i, j) => {
            if numeric.len() < 2 {
                return None;
            }
            let p = numeric[i.index(numeric.len())].clone();
            let mut q = numeric[j.index(numeric.len())].clone();
            if q == p {
                q = numeric[(j.index(numeric.len()) + 1) % numeric.len()].clone();
            }
            let (a, b) = (nav(&v, &p)?.clone(), nav(&v, &q)?.clone());
            set(&mut v, &p, b);
            set(&mut v, &q, a);
            done(
                &v,
                format!("swap {} and {}", dotted(&p), dotted(&q)),
                Some(dotted(&p)),
            )
        }
        Op::DeleteTable(i) => {
            let p = tables[i.index(tables.len())].clone();
            remove(&mut v, &p)?;
            done(&v, format!("delete table {}", dotted(&p)), Some(dotted(&p)))
        }
        Op::DupTable(i) => {
            let p = tables[i.index(tables.len())].clone();
            let (h, _) = header_of(&p)?;
            if h.starts_with("[[") {
                // a repeated [[x]] header is a valid new element: duplicate its first key instead
                return None;
            }
            Some(Mutant {
                bytes: format!("{text}\n{h}\n").into_bytes(),
                what: format!("{name}: table {} defined twice", dotted(&p)),
                key: Some(dotted(&p)),
            })
        }
        Op::UnknownKey(i) => {
            let p = tables[i.index(tables.len())].clone();
            let mut q = p.clone();
            q.push(Seg::K("bogus_key_m".into()));
            set(&mut v, &q, Value::Float(1.0));
            done(&v, format!("unknown key {}", dotted(&q)), Some(dotted(&q)))
        }
        Op::UnknownSection => {
            let mut t = Table::new();
            t.insert("x".into(), Value::Float(1.0));
            set(&mut v, &path("bogus_section"), Value::Table(t));
            done(
                &v,
                "unknown section [bogus_section]".into(),
                Some("bogus_section.x".into()),
            )
        }
        Op::EmptyArray => {
            let p = if nav(&v, &path("paper")).is_some() {
                path("paper")
            } else {
                path("fig3.curve")
            };
            set(&mut v, &p, Value::Array(vec![]));
            done(&v, format!("{} = []", dotted(&p)), Some(dotted(&p)))
        }
        Op::KindSwitch(a, b) => {
            let (key, names): (&str, &[&str]) = match a {
                0 => ("kind", &["nominal", "chain", "ve_curves"]),
                1 => ("law.kind", &["law24", "relay27"]),
                _ => ("stop.kind", &["time", "length_and_rate", "rate_zero"]),
            };
            nav(&v, &path(key))?;
            let new = names[b % names.len()];
            set(&mut v, &path(key), Value::String(new.into()));
            done(&v, format!("{key} = \"{new}\""), Some(key.into()))
        }
        Op::Cross(k) => {
            let (what, key) = cross(&mut v, *k)?;
            done(&v, what, Some(key))
        }
        Op::Truncate(i) => {
            let n = text.len();
            let at = 1 + i.index(n - 1);
            Some(Mutant {
                bytes: text.as_bytes()[..at].to_vec(),
                what: format!("{name}: truncated at byte {at} of {n}"),
                key: None,
            })
        }
        Op::BitFlip(i, bit) => {
            let mut b = text.clone().into_bytes();
            let at = i.index(b.len());
            b[at] ^= 1 << bit;
            Some(Mutant {
                bytes: b,
                what: format!("{name}: bit {bit} of byte {at} flipped"),
                key: None,
            })
        }
        Op::Insert(i, j) => {
            let mut b = text.clone().into_bytes();
            let at = i.index(b.len());
            b.splice(at..at, JUNK[*j].iter().copied());
            Some(Mutant {
                bytes: b,
                what: format!("{name}: bytes {:02x?} inserted at {at}", JUNK[*j]),
                key: None,
            })
        }
        Op::LongLine(k) => {
            let (bytes, what) = match k {
                0 => (
                    format!("{text}# {}\n", "x".repeat(1 << 20)),
                    "a 1 MB comment line",
                ),
                1 => {
                    set(&mut v, &path("title"), Value::String("t".repeat(1 << 20)));
                    (to_text(&v)?, "a 1 MB title")
                }
                2 => (
                    text.replacen(
                        "m1_kg = 20.0",
                        &format!("m1_kg = {}.0", "1".repeat(100_000)),
                        1,
                    ),
                    "system.m1_kg with 100,000 digits",
                ),
                _ => (
                    format!("x = {}\n{text}", "[".repeat(100_000)),
                    "arrays nested 100,000 deep",
                ),
            };
            Some(Mutant {
                bytes: bytes.into_bytes(),
                what: format!("{name}: {what}"),
                key: if *k == 2 {
                    Some("system.m1_kg".into())
                } else {
                    None
                },
            })
        }
    }
}

// ------------------------------------------------------------------------------ running and checking

/// What one run of the binary did.
struct Outcome {
    /// Exit status, None if it was killed at [`CHILD_TIMEOUT`].
    status: Option<std::process::ExitStatus>,
    stderr: String,
    wall: Duration,
    /// Files (not folders) in `--out` and in the working folder afterwards.
    left: Vec<PathBuf>,
}

fn files_under(d: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(d) else { return };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            files_under(&p, out);
        } else {
            out.push(p);
        }
    }
}

/// Run `tether-deploy run FILE --out DIR` in an empty working folder, no stdin, under the memory limit,
/// killed at the timeout.
fn run_binary(dir: &Path, bytes: &[u8]) -> Outcome {
    let _ = std::fs::remove_dir_all(dir);
    let cwd = dir.join("cwd");
    std::fs::create_dir_all(&cwd).unwrap();
    let file = dir.join("case.toml");
    let out = dir.join("out");
    std::fs::write(&file, bytes).unwrap();
    let err_path = dir.join("stderr");
    let t0 = Instant::now();
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v {MEMORY_LIMIT_KIB} 2>/dev/null; exec \"$0\" \"$@\""
        ))
        .arg(common::bin())
        .arg("run")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .current_dir(&cwd)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&err_path).unwrap())
        .spawn()
        .expect("spawn the binary");
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if t0.elapsed() > CHILD_TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let wall = t0.elapsed();
    let raw = std::fs::read(&err_path).unwrap_or_default();
    let stderr = String::from_utf8_lossy(&raw)
        .replace(&file.display().to_string(), "<FILE>")
        .replace(&out.display().to_string(), "<OUT>");
    let mut left = Vec::new();
    files_under(&out, &mut left);
    files_under(&cwd, &mut left);
    Outcome {
        status,
        stderr,
        wall,
        left,
    }
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// `w` occurs in `hay` as a whole key (not inside a longer name or dotted path).
fn has_word(hay: &str, w: &str) -> bool {
    hay.match_indices(w).any(|(i, _)| {
        let before = hay[..i].chars().next_back();
        let after = hay[i + w.len()..].chars().next();
        !before.is_some_and(|c| is_ident(c) || c == '.') && !after.is_some_and(is_ident)
    })
}

fn quoted(msg: &str, name: &str) -> bool {
    ["`", "'", "\""]
        .iter()
        .any(|q| msg.contains(&format!("{q}{name}{q}")))
        || msg.contains(&format!("[{name}]"))
}

/// A section of the file and its key, as serde writes "`system`: missing field `m1_kg`" or the scenario
/// layer "paper[0]: bound = ...": the section quoted or as a whole word, the key quoted or followed by
/// ` =`.
fn names_section_and_key(msg: &str, key: &str) -> bool {
    let Some((sec, last)) = key.rsplit_once('.') else {
        return false;
    };
    let bare: String = {
        let mut s = String::new();
        let mut skip = false;
        for c in sec.chars() {
            match c {
                '[' => skip = true,
                ']' => skip = false,
                c if !skip => s.push(c),
                _ => {}
            }
        }
        s
    };
    let section = quoted(msg, sec) || quoted(msg, &bare) || has_word(msg, sec);
    section && (quoted(msg, last) || has_word(msg, &format!("{last} =")))
}

/// "line N" or "byte N" in the message: a syntax or encoding error located in the file.
fn locates_by_line(msg: &str) -> bool {
    ["line ", "byte "].iter().any(|w| {
        msg.match_indices(w).any(|(i, _)| {
            msg[i + w.len()..]
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_digit())
        })
    })
}

/// Rule 4 of the module documentation: the message names a key of the file (or the mutated key), or
/// locates the error by line.
fn names_a_key(msg: &str, bytes: &[u8], mutated: Option<&str>) -> bool {
    let keys: Vec<String> = std::str::from_utf8(bytes)
        .ok()
        .and_then(|t| t.parse::<Table>().ok())
        .map(|t| walk(&Value::Table(t)).0.iter().map(|p| dotted(p)).collect())
        .unwrap_or_default();
    let top_level = |k: &str| quoted(msg, k) || has_word(msg, &format!("{k} ="));
    keys.iter().any(|k| {
        if k.contains('.') || k.contains('[') {
            has_word(msg, k) || names_section_and_key(msg, k)
        } else {
            top_level(k)
        }
    }) || mutated.is_some_and(|k| {
        has_word(msg, k) || names_section_and_key(msg, k) || (!k.contains('.') && top_level(k))
    }) || locates_by_line(msg)
}

/// Checks 1-6 of the module documentation on one case; Err says which failed.
fn check(case: &Case, dir: &Path) -> Result<Option<Outcome>, String> {
    let Some(m) = apply(case) else {
        return Ok(None);
    };
    let o = run_binary(dir, &m.bytes);
    let fail = |why: String| {
        let text = String::from_utf8_lossy(&m.bytes);
        let excerpt: String = text.chars().take(1500).collect();
        Err(format!(
            "{}: {why} ({:.2} s)\nstderr: {}\n--- file ({} bytes) ---\n{excerpt}",
            m.what,
            o.wall.as_secs_f64(),
            o.stderr.chars().take(600).collect::<String>(),
            m.bytes.len()
        ))
    };
    let Some(status) = o.status else {
        return fail(format!("HANG: still running after {CHILD_TIMEOUT:?}"));
    };
    if let Some(sig) = status.signal() {
        return fail(format!("SIGNAL {sig}"));
    }
    let code = status.code().unwrap_or(-1);
    if code == 101 || o.stderr.contains("panicked") {
        return fail(format!("PANIC (exit {code})"));
    }
    if code != 0 && code != 1 {
        return fail(format!("EXIT {code}"));
    }
    let tmps: Vec<_> = o
        .left
        .iter()
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().contains(".tmp"))
        })
        .collect();
    if !tmps.is_empty() {
        return fail(format!("TEMPORARY FILES LEFT: {tmps:?}"));
    }
    if code == 1 {
        if !o.left.is_empty() {
            return fail(format!("FILES LEFT AFTER A FAILURE: {:?}", o.left));
        }
        if !names_a_key(&o.stderr, &m.bytes, m.key.as_deref()) {
            return fail("MESSAGE NAMES NO KEY OF THE FILE".into());
        }
    }
    Ok(Some(o))
}

/// A fresh folder for case number n of a test.
fn case_dir(test: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("prop_scenario_mutations")
        .join(format!("{test}-{}", N.fetch_add(1, Ordering::Relaxed) % 4))
}

/// The configuration: the project's fixed seed, `cases` cases unless PROPTEST_CASES says otherwise, no
/// persistence file (the seed is fixed), shrinking bounded (a hang costs 30 s per try).
fn config(cases: u32) -> proptest::test_runner::Config {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(cases);
    proptest::test_runner::Config {
        failure_persistence: None,
        max_shrink_iters: 200,
        max_shrink_time: 120_000,
        ..common::proptest_config(cases)
    }
}

fn run_case(case: &Case, test: &str) -> Result<(), TestCaseError> {
    let dir = case_dir(test);
    let r = check(case, &dir);
    let _ = std::fs::remove_dir_all(&dir);
    match r {
        Ok(_) => Ok(()),
        Err(e) => Err(TestCaseError::fail(e)),
    }
}

proptest! {
    #![proptest_config(config(256))]

    /// Checks 1-6 on 256 mutated scenarios (about 30 s on one core when they all fail or run fast).
    #[test]
    fn prop_mutated_scenarios_fail_cleanly(case in case_strategy()) {
        run_case(&case, "ci")?;
    }
}

proptest! {
    #![proptest_config(config(5000))]

    /// The same on 5000 cases.
    #[test]
    #[ignore = "slow: 5000 runs of the binary (10-20 minutes on one core)"]
    fn prop_mutated_scenarios_fail_cleanly_5000(case in case_strategy()) {
        run_case(&case, "slow")?;
    }
}

/// Every failure among SURVEY_CASES (default 2000) cases from the fixed seed, without stopping at the
/// first: printed grouped by the failed check and the mutation, with the smallest file of each group.
/// Fails if any case failed.
#[test]
#[ignore = "slow: a survey of many mutations for the report (minutes)"]
fn survey_mutated_scenarios() {
    let n: usize = std::env::var("SURVEY_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2000);
    let mut runner = proptest::test_runner::TestRunner::new(config(n as u32));
    let strategy = case_strategy();
    let mut groups: BTreeMap<String, (usize, String)> = BTreeMap::new();
    let (mut ran, mut skipped) = (0, 0);
    let t0 = Instant::now();
    for _ in 0..n {
        let case = strategy.new_tree(&mut runner).unwrap().current();
        let dir = case_dir("survey");
        match check(&case, &dir) {
            Ok(None) => skipped += 1,
            Ok(Some(_)) => ran += 1,
            Err(e) => {
                ran += 1;
                let what = e.lines().next().unwrap_or("").to_string();
                let check = what
                    .split(": ")
                    .nth(2)
                    .map(|s| s.split(" (").next().unwrap_or(s).to_string())
                    .unwrap_or_default();
                let key = match &case.op {
                    Op::Truncate(_) => "truncate".into(),
                    Op::BitFlip(..) => "bit flip".into(),
                    Op::Insert(_, j) if *j == JUNK.len() - 1 => "NUL inserted".into(),
                    Op::Insert(..) => "invalid UTF-8 inserted".into(),
                    Op::LongLine(_) => "long line".into(),
                    _ => apply(&case).and_then(|m| m.key).unwrap_or_default(),
                };
                let g = groups
                    .entry(format!("{check} | {key}"))
                    .or_insert((0, e.clone()));
                g.0 += 1;
                if e.len() < g.1.len() {
                    g.1 = e;
                }
            }
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
    let failed: usize = groups.values().map(|g| g.0).sum();
    println!(
        "survey: {ran} cases run, {skipped} not applicable, {failed} failed in {} groups, {:.0} s",
        groups.len(),
        t0.elapsed().as_secs_f64()
    );
    for (k, (count, example)) in &groups {
        println!("\n=== {count} x {k}\n{example}");
    }
    assert_eq!(
        failed, 0,
        "{failed} of {ran} mutated scenarios failed a check"
    );
}

/// The harness itself: every base as made cheap runs and succeeds, so that a failure of a mutation is
/// the mutation's.
#[test]
fn cheap_bases_run() {
    for (i, (name, _)) in BASES.iter().enumerate() {
        let bytes = to_text(&cheap_base(i)).unwrap().into_bytes();
        let dir = case_dir("bases");
        let o = run_binary(&dir, &bytes);
        let _ = std::fs::remove_dir_all(&dir);
        assert!(
            o.status.is_some_and(|s| s.success()),
            "{name}: {}",
            o.stderr
        );
        assert!(o.wall < Duration::from_secs(5), "{name}: {:?}", o.wall);
    }
}

/// The key-naming rule accepts the binary's own forms and rejects internal names.
#[test]
fn key_naming_rule() {
    let file = b"[law]\nkind = \"relay27\"\nF_min_N = 1.0\n[system]\nm2_kg = 1.0\n";
    assert!(names_a_key("`law.F_min_N` = -inf", file, None));
    assert!(names_a_key(
        "`system`: missing field `m1_kg`",
        file,
        Some("system.m1_kg")
    ));
    assert!(names_a_key(
        "TOML parse error at line 3, column 1",
        file,
        None
    ));
    assert!(!names_a_key(
        "invalid parameter `law.F_min` = -inf",
        file,
        None
    ));
    assert!(!names_a_key("invalid parameter `rtol` = -1", file, None));
    assert!(!names_a_key(
        "stream did not contain valid UTF-8",
        file,
        None
    ));
}
