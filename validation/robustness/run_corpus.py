#!/usr/bin/env python3
"""Run a `tether-deploy` binary on a mutation corpus (`mutate.py`) and classify every outcome.

Every corpus file goes through `run FILE --out DIR`; a seeded sample of the law (24) files through
`stability` and `tune --grid 5`, and of the relay (27) files through `relay-bvp --given f-max` and
`relay-bvp --given t-n`. Each command runs in a fresh empty working folder with a fresh `--out` folder,
no standard input, a wall-clock limit (default 20 s: the process group is killed) and an address-space
limit (default 4 GiB, so that an allocation without bound aborts instead of taking the machine).

Outcome of one run (first that applies):

- `timeout`: still running at the limit (killed);
- `abort`: killed by SIGABRT (e.g. "memory allocation of N bytes failed"); `signal`: any other signal;
- `panic`: exit 101 or "panicked" on stderr;
- `leftover`: a failing command left files in `--out` or in the working folder, or any command left a
  temporary file (a name containing `.tmp`) anywhere there;
- `ok`: exit 0;
- `clean-error`: exit 1 and the message names a key (below);
- `error-without-key`: exit 1 and it does not;
- `other-exit`: any other exit status (2 is a command-line usage error).

"Names a key" (column `key_rule`), after every occurrence of the scenario's path, file name and stem and
of the `--out` path has been removed from stderr (the corpus names contain key names):

- `A`: a dotted key path of the file (`law.F_max_N`, `paper[2].value`, `fig3.curve[0].m1_kg`, as
  `tomllib` parses the file) occurs as a whole word, or a top-level key of the file in backticks or
  followed by ` =`;
- `B`: a section of the file (`law`, `paper[2]`; quoted or as a whole word) and a key of it (quoted or
  followed by ` =`), or the same for the mutated key of the manifest (which a deletion removed from the
  file): serde's "`system`: missing field `m1_kg`", the scenario layer's "paper[0]: bound = ...";
- `C`: the message locates a syntax error by line (`line N`): the file is not valid TOML;
- `D`: a `--option` of the command line occurs in it.

Column `stderr_bytes` is the length of the message (the classification reads its first and last 32 KiB).
Column `names_mutated_key` says whether the mutated key itself (the manifest's `key`, dotted, or its
section and last name by rule B) is named. Flags on messages: `long_number` (a run of 25 or more digits),
`internal_name` (one of the core's SI names such as `omega`, `n_final`, `t_end`, `m1_0`, not as part of
a dotted key).

Writes `results_<label>.csv` (one row per run, appended as runs finish; `--resume` skips rows already
there) and `summary_<label>.md` into `--results` (default: this folder).

    python3 validation/robustness/run_corpus.py --bin target/release/tether-deploy --corpus /tmp/corpus \\
        --label after
"""

from __future__ import annotations

import argparse
import collections
import concurrent.futures as cf
import csv
import hashlib
import os
import random
import re
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import tomllib
from pathlib import Path

HERE = Path(__file__).resolve().parent
LAW24 = {"law24_fig2", "law24_limits", "chain_law24_fig5a"}
RELAY = {"relay27_fig4", "chain_relay27_fig5b"}
FIELDS = [
    "command", "file", "source", "key", "class", "value", "outcome", "exit", "signal", "wall_s",
    "key_rule", "names_mutated_key", "leftover_files", "tmp_files", "long_number", "internal_name",
    "stderr_bytes", "stderr",
]
INTERNAL = re.compile(
    r"(?<![A-Za-z0-9_.`\[])(omega|n_final|t_end|t0|m1_0|r_earth|rtol|segment|first_min|dt_out|l_end|"
    r"f_min|f_max|t_n|v_min|v_max|delta_l|delta_v|altitude|mu|rho|m2|stiffness|damping|m_i)"
    r"(?![A-Za-z0-9_])"
)
LONG_NUMBER = re.compile(r"\d{25,}")
LINE = re.compile(r"\bline \d+")


# ----------------------------------------------------------------------------------------- key names


def key_paths(doc, prefix=""):
    """(dotted leaf paths, dotted table paths) of a parsed file."""
    leaves, tables = [], []
    for k, v in doc.items():
        p = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict):
            tables.append(p)
            sub = key_paths(v, p)
            leaves += sub[0]
            tables += sub[1]
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for i, el in enumerate(v):
                tables.append(f"{p}[{i}]")
                sub = key_paths(el, f"{p}[{i}]")
                leaves += sub[0]
                tables += sub[1]
        else:
            leaves.append(p)
    return leaves, tables


def word(s: str) -> re.Pattern:
    return re.compile(r"(?<![A-Za-z0-9_.])" + re.escape(s) + r"(?![A-Za-z0-9_])")


def split_key(k: str):
    """`law.F_max_N` -> (`law`, `F_max_N`); `paper[2].value` -> (`paper[2]`, `value`)."""
    if "." not in k:
        return None, k
    i = k.rfind(".")
    return k[:i], k[i + 1 :]


def quoted(msg: str, name: str) -> bool:
    return f"`{name}`" in msg or f"[{name}]" in msg or f"'{name}'" in msg or f'"{name}"' in msg


def names_key_b(msg: str, key: str) -> bool:
    sec, last = split_key(key)
    if sec is None:
        return False
    secs = {sec, re.sub(r"\[\d+\]", "", sec)}
    section = any(quoted(msg, s) or word(s).search(msg) for s in secs)
    return bool(section) and (quoted(msg, last) or bool(word(last + " =").search(msg)))


def classify_message(msg: str, leaves, tables, mutated: str, argv) -> tuple[str, bool]:
    """(rule that matched or "", whether the mutated key is named)."""
    rule = ""
    mutated_named = False
    if mutated:
        mutated_named = bool(word(mutated).search(msg)) or names_key_b(msg, mutated)
        if "." not in mutated and "[" not in mutated:
            mutated_named = mutated_named or quoted(msg, mutated) or bool(word(mutated + " =").search(msg))
    for k in leaves:
        if "." in k and word(k).search(msg):
            return "A", mutated_named
        if "." not in k and (quoted(msg, k) or re.search(r"(?<![A-Za-z0-9_.])" + re.escape(k) + " =", msg)):
            return "A", mutated_named
    for k in leaves + ([mutated] if mutated else []):
        if names_key_b(msg, k):
            return "B", mutated_named
    if mutated_named:
        return "B", True
    if LINE.search(msg):
        return "C", mutated_named
    for a in argv:
        if a.startswith("--") and a != "--out" and a in msg:
            return "D", mutated_named
    return rule, mutated_named


# ------------------------------------------------------------------------------------------- running


def limit_memory(mb: int):
    def f():
        if mb > 0:
            b = mb * 1024 * 1024
            resource.setrlimit(resource.RLIMIT_AS, (b, b))
    return f


def files_under(d: Path):
    if not d.exists():
        return []
    return [p for p in d.rglob("*") if p.is_file() or p.is_symlink()]


def run_one(job, args, workroot: Path) -> dict:
    command, row = job
    file = (args.corpus / row["file"]).resolve()
    scratch = Path(tempfile.mkdtemp(dir=workroot))
    out, cwd = scratch / "out", scratch / "cwd"
    cwd.mkdir()
    sub = command.split()
    argv = [str(args.bin), sub[0], str(file)] + sub[1:] + ["--out", str(out)]
    so, se = open(scratch / "stdout", "wb"), open(scratch / "stderr", "wb")
    t0 = time.monotonic()
    p = subprocess.Popen(argv, cwd=cwd, stdin=subprocess.DEVNULL, stdout=so, stderr=se,
                         start_new_session=True, preexec_fn=limit_memory(args.mem_mb))
    timed_out = False
    try:
        p.wait(timeout=args.timeout)
    except subprocess.TimeoutExpired:
        timed_out = True
        try:
            os.killpg(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        p.wait()
    wall = time.monotonic() - t0
    so.close()
    se.close()
    with open(scratch / "stderr", "rb") as f:
        # the first and the last 32 KiB (a message may echo a 100,000-character line)
        f.seek(0, 2)
        size = f.tell()
        f.seek(0)
        head = f.read(32768)
        if size > 65536:
            f.seek(size - 32768)
            head += b"\n[...]\n" + f.read()
        else:
            head += f.read()
        err = head.decode("utf-8", "replace")
    rc = p.returncode
    left = files_under(out) + files_under(cwd)
    tmps = [x for x in left if ".tmp" in x.name]
    # the message without the names of the file and the output folder (which contain key names)
    msg = err
    for s in sorted({str(file), str(args.corpus / row["file"]), row["file"], file.stem, str(out)}, key=len, reverse=True):
        msg = msg.replace(s, "<FILE>")
    leaves, tables = [], []
    try:
        leaves, tables = key_paths(tomllib.loads(file.read_bytes().decode("utf-8")))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError, RecursionError, ValueError):
        pass
    rule, mutated_named = ("", False)
    if rc == 1 and not timed_out:
        rule, mutated_named = classify_message(msg, leaves, tables, row["key"], sub)
    sig = -rc if rc is not None and rc < 0 else 0
    if timed_out:
        outcome = "timeout"
    elif sig == signal.SIGABRT:
        outcome = "abort"
    elif sig:
        outcome = "signal"
    elif rc == 101 or "panicked" in err:
        outcome = "panic"
    elif tmps or (rc != 0 and left):
        outcome = "leftover"
    elif rc == 0:
        outcome = "ok"
    elif rc == 1:
        outcome = "clean-error" if rule else "error-without-key"
    else:
        outcome = "other-exit"
    shutil.rmtree(scratch, ignore_errors=True)
    first = " | ".join(x.strip() for x in msg.strip().splitlines() if x.strip())
    return {
        "command": command, "file": row["file"], "source": row["source"], "key": row["key"],
        "class": row["class"], "value": row["value"], "outcome": outcome, "exit": "" if rc is None else rc,
        "signal": signal.Signals(sig).name if sig else "", "wall_s": f"{wall:.3f}", "key_rule": rule,
        "names_mutated_key": int(mutated_named), "leftover_files": len(left), "tmp_files": len(tmps),
        "long_number": int(bool(LONG_NUMBER.search(msg))), "internal_name": int(bool(INTERNAL.search(msg))),
        "stderr_bytes": size, "stderr": first[:400],
    }


def stratified(rows, n, rng):
    """`n` rows spread over the mutation classes (round robin over the shuffled classes)."""
    by = collections.defaultdict(list)
    for r in rows:
        by[r["class"]].append(r)
    for v in by.values():
        rng.shuffle(v)
    classes = sorted(by)
    rng.shuffle(classes)
    out = []
    while len(out) < n and any(by.values()):
        for c in classes:
            if by[c] and len(out) < n:
                out.append(by[c].pop())
    return out


def reclassify(rows, args):
    """Apply the key-naming rules again to the stored messages of the exit-1 runs."""
    cache = {}
    for r in rows:
        if r["outcome"] not in ("clean-error", "error-without-key"):
            continue
        f = r["file"]
        if f not in cache:
            try:
                cache[f] = key_paths(tomllib.loads((args.corpus / f).read_bytes().decode("utf-8")))
            except (tomllib.TOMLDecodeError, UnicodeDecodeError, RecursionError, ValueError, OSError):
                cache[f] = ([], [])
        leaves, tables = cache[f]
        rule, named = classify_message(r["stderr"], leaves, tables, r["key"], r["command"].split())
        r["key_rule"], r["names_mutated_key"] = rule, int(named)
        r["outcome"] = "clean-error" if rule else "error-without-key"


def jobs_of(manifest, args):
    rng = random.Random(args.seed)
    jobs = [("run", r) for r in manifest]
    law24 = [r for r in manifest if r["source"] in LAW24]
    relay = [r for r in manifest if r["source"] in RELAY]
    jobs += [("stability", r) for r in stratified(law24, args.sample_stability, rng)]
    jobs += [("tune --grid 5", r) for r in stratified(law24, args.sample_tune, rng)]
    jobs += [("relay-bvp --given f-max", r) for r in stratified(relay, args.sample_relay, rng)]
    jobs += [("relay-bvp --given t-n", r) for r in stratified(relay, args.sample_relay, rng)]
    rng.shuffle(jobs)  # a partial run is a random sample of the whole
    return jobs


# ------------------------------------------------------------------------------------------- summary


def summary(rows, args, meta) -> str:
    outcomes = ["ok", "clean-error", "error-without-key", "panic", "abort", "signal", "timeout", "leftover", "other-exit"]
    commands = sorted({r["command"] for r in rows}, key=lambda c: (c != "run", c))
    L = [f"# Robustness corpus: `{args.label}`", ""]
    L += [f"- binary: `{meta['bin']}` (sha256 {meta['sha'][:16]}, `{meta['version']}`)",
          f"- corpus: `{args.corpus}`, {meta['n_files']} files; {len(rows)} runs measured of {meta['n_jobs']} planned",
          f"- limits: {args.timeout:g} s wall per run (process group killed), {args.mem_mb} MiB address space; "
          f"{args.workers} workers",
          f"- measured {meta['start']} to {meta['end']} ({meta['elapsed'] / 60:.1f} min of wall time, this invocation); "
          f"load average at the end {meta['load']}",
          "- outcomes and the key-naming rules: the docstring of `run_corpus.py`; one row per run in "
          f"`results_{args.label}.csv`", ""]
    cnt = collections.Counter((r["command"], r["outcome"]) for r in rows)
    L += ["## Outcomes per command", "", "| outcome | " + " | ".join(f"`{c}`" for c in commands) + " | total |",
          "|---|" + "---:|" * (len(commands) + 1)]
    for o in outcomes:
        vals = [cnt[(c, o)] for c in commands]
        L.append(f"| {o} | " + " | ".join(str(v) for v in vals) + f" | {sum(vals)} |")
    L.append("| **runs** | " + " | ".join(str(sum(cnt[(c, o)] for o in outcomes)) for c in commands) + f" | {len(rows)} |")
    L.append("")
    clean = [r for r in rows if r["outcome"] == "clean-error"]
    rules = collections.Counter(r["key_rule"] for r in clean)
    L += [f"Clean errors by rule: " + ", ".join(f"{k} {v}" for k, v in sorted(rules.items())) +
          f"; naming the mutated key itself: {sum(int(r['names_mutated_key']) for r in clean)} of {len(clean)}. "
          f"Messages with a 25-digit number: {sum(int(r['long_number']) for r in rows if r['outcome'] in ('clean-error', 'error-without-key'))}; "
          f"with an internal name: {sum(int(r['internal_name']) for r in rows if r['outcome'] in ('clean-error', 'error-without-key'))}; "
          f"longer than 4 KiB: {sum(1 for r in rows if int(r.get('stderr_bytes') or 0) > 4096)}.", ""]
    L += ["## Slowest clean rejections", "", "| command | file | wall s | message |", "|---|---|---:|---|"]
    for r in sorted(clean, key=lambda r: -float(r["wall_s"]))[:10]:
        L.append(f"| `{r['command']}` | `{r['file']}` | {float(r['wall_s']):.2f} | {md(r['stderr'][:160])} |")
    L.append("")
    runs = [r for r in rows if r["command"] == "run"]
    classes = sorted({r["class"] for r in runs})
    cc = collections.Counter((r["class"], r["outcome"]) for r in runs)
    used = [o for o in outcomes if any(cc[(c, o)] for c in classes)]
    L += ["## `run`: mutation class x outcome", "", "| class | " + " | ".join(used) + " |", "|---|" + "---:|" * len(used)]
    for c in classes:
        L.append(f"| {c} | " + " | ".join(str(cc[(c, o)]) for o in used) + " |")
    L.append("")
    bad = [r for r in rows if r["outcome"] not in ("ok", "clean-error")]
    groups = collections.defaultdict(list)
    for r in bad:
        groups[(r["outcome"], r["command"], r["key"] or "(file)")].append(r)
    L += ["## Every run that is not `ok` or `clean-error`, grouped by outcome, command and key", "",
          "The example is the smallest file of the group (bytes); `values` lists the mutations.", "",
          "| outcome | command | key | n | values | example | message |", "|---|---|---|---:|---|---|---|"]
    for (o, c, k), rs in sorted(groups.items(), key=lambda kv: (outcomes.index(kv[0][0]), kv[0][1], kv[0][2])):
        rs.sort(key=lambda r: size_of(args.corpus / r["file"]))
        vals = sorted({f"{r['class']}:{r['value'][:40]}" for r in rs})
        v = ", ".join(vals[:8]) + (f", ... ({len(vals)})" if len(vals) > 8 else "")
        L.append(f"| {o} | `{c}` | `{k}` | {len(rs)} | {md(v)} | `{rs[0]['file']}` | {md(rs[0]['stderr'][:200])} |")
    L.append("")
    return "\n".join(L)


def size_of(p: Path) -> int:
    try:
        return p.stat().st_size
    except OSError:
        return 0


def md(s: str) -> str:
    return s.replace("|", "\\|").replace("\n", " ").replace("`", "'")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", required=True, type=Path, help="the tether-deploy binary")
    ap.add_argument("--corpus", required=True, type=Path, help="folder written by mutate.py")
    ap.add_argument("--label", required=True, help="name of this measurement (before, mid, after)")
    ap.add_argument("--timeout", type=float, default=20.0, help="wall-clock limit per run, s (default 20)")
    ap.add_argument("--workers", type=int, default=2, help="parallel runs (default 2)")
    ap.add_argument("--mem-mb", type=int, default=4096, help="address-space limit per run, MiB (0: none)")
    ap.add_argument("--sample-stability", type=int, default=300)
    ap.add_argument("--sample-tune", type=int, default=60)
    ap.add_argument("--sample-relay", type=int, default=80, help="files per relay-bvp --given (f-max, t-n)")
    ap.add_argument("--seed", type=int, default=13, help="seed of the samples and of the order")
    ap.add_argument("--limit", type=int, default=0, help="run only the first N jobs of the (shuffled) order")
    ap.add_argument("--resume", action="store_true", help="keep the rows of results_<label>.csv, run the rest")
    ap.add_argument("--results", type=Path, default=HERE, help="folder of results_<label>.csv and summary_<label>.md")
    ap.add_argument("--summary-only", action="store_true", help="rewrite summary_<label>.md from results_<label>.csv")
    ap.add_argument("--reclassify", action="store_true",
                    help="with --summary-only: apply the key-naming rules again to the messages stored in the CSV "
                         "(their first 400 characters) and rewrite it")
    args = ap.parse_args(argv)
    args.bin = args.bin.resolve()
    args.corpus = args.corpus.resolve()
    with open(args.corpus / "manifest.csv", newline="") as f:
        manifest = list(csv.DictReader(f))
    jobs = jobs_of(manifest, args)
    if args.limit:
        jobs = jobs[: args.limit]
    args.results.mkdir(parents=True, exist_ok=True)
    res_path = args.results / f"results_{args.label}.csv"
    done_rows = []
    if args.summary_only:
        with open(res_path, newline="") as f:
            rows = list(csv.DictReader(f))
        if args.reclassify:
            reclassify(rows, args)
            with open(res_path, "w", newline="") as f:
                w = csv.DictWriter(f, fieldnames=FIELDS, restval="")
                w.writeheader()
                w.writerows(rows)
        meta = {"bin": args.bin, "sha": hashlib.sha256(args.bin.read_bytes()).hexdigest(),
                "version": subprocess.run([str(args.bin), "--version"], capture_output=True, text=True).stdout.strip(),
                "n_files": len(manifest), "n_jobs": len(jobs), "start": "(see the run)", "end": "(see the run)",
                "elapsed": float("nan"), "load": " ".join(f"{x:.2f}" for x in os.getloadavg())}
        (args.results / f"summary_{args.label}.md").write_text(summary(rows, args, meta))
        return 0
    if args.resume and res_path.exists():
        with open(res_path, newline="") as f:
            done_rows = list(csv.DictReader(f))
    done = {(r["command"], r["file"]) for r in done_rows}
    todo = [j for j in jobs if (j[0], j[1]["file"]) not in done]
    version = subprocess.run([str(args.bin), "--version"], capture_output=True, text=True).stdout.strip()
    sha = hashlib.sha256(args.bin.read_bytes()).hexdigest()
    start, t_start = time.strftime("%Y-%m-%d %H:%M:%S"), time.monotonic()
    workroot = Path(tempfile.mkdtemp(prefix=f"td-corpus-{args.label}-"))
    lock = threading.Lock()
    rows = list(done_rows)
    with open(res_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS, restval="")
        w.writeheader()
        w.writerows(done_rows)
        with cf.ThreadPoolExecutor(args.workers) as ex:
            futs = [ex.submit(run_one, j, args, workroot) for j in todo]
            for i, fut in enumerate(cf.as_completed(futs), 1):
                r = fut.result()
                with lock:
                    w.writerow(r)
                    f.flush()
                    rows.append(r)
                if i % 250 == 0 or i == len(futs):
                    c = collections.Counter(x["outcome"] for x in rows)
                    print(f"[{args.label}] {len(rows)}/{len(jobs)} {dict(c)} {time.monotonic() - t_start:.0f} s", flush=True)
    shutil.rmtree(workroot, ignore_errors=True)
    meta = {"bin": args.bin, "sha": sha, "version": version, "n_files": len(manifest), "n_jobs": len(jobs),
            "start": start, "end": time.strftime("%Y-%m-%d %H:%M:%S"), "elapsed": time.monotonic() - t_start,
            "load": " ".join(f"{x:.2f}" for x in os.getloadavg())}
    (args.results / f"summary_{args.label}.md").write_text(summary(rows, args, meta))
    print(f"wrote {res_path} and {args.results / f'summary_{args.label}.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
