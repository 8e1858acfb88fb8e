#!/usr/bin/env python3
"""Mutation corpus of scenario files (issue 13): hostile and mistaken input for `tether-deploy`.

From each of `paper-cases/*.toml` and `validation/tuning/law24_limits.toml` this writes mutated scenario
files into `--out` and a manifest `manifest.csv` there (file, source, key, class, value). Python 3.11
standard library only; the same `--seed` gives the same files, byte for byte.

Mutation classes (column `class` of the manifest):

- per key (every leaf of the parsed file, including `paper[i].*` and `fig3.curve[i].*`): `delete`,
  `duplicate` (the same line twice), `rename` (an unknown spelling of the key), `type-string`,
  `type-bool`, `type-array`, `type-table`, `type-number` (for strings), `value` (nan, inf, -inf, 0, -1,
  1e-300, 1e-6, 1e6, 1e12, 1e300, -1e300, -0, 5e-324, 1e-12, 1e-3, -1e-6, 1.8e308, and the literal
  1e309; ints as ints where they can be), `scale` (x1e-3, x1e3: km/m mistakes; x0.5, x2, x10), `int-overflow`, `name` (a misspelt or empty choice), `long-number` (a 300-digit number);
- per section: `delete-section`, `dup-section`, `unknown-key`; per file: `unknown-section`,
  `unknown-top-key`, `empty-array` (`paper = []`, `curve = []`), `delete-element` (one `[[paper]]`),
  `kind-switch` (scenario, law and stop kinds exchanged);
- `swap`: two numeric keys exchange their values (all pairs in a section, some across sections);
- `pair`: two numeric keys set at once to values of the numeric list (300 per source, seeded);
- `cross`: physically impossible or inconsistent combinations (F_min >= F_max, t_n >= t_max,
  L0 >= L_end, V_min > V_max, altitude < L_end, segment < L0, a tether heavier than body 1, output
  intervals longer than the run, ...);
- byte level, on the original text (comments kept): `truncate`, `bitflip`, `invalid-utf8`, `nul`,
  `long-line` (1 MB comment, 1 MB string, 100,000-digit number), `deep-nesting`, `bom`, `crlf`,
  `trailing-garbage`, `empty-file`;
- `original`: the source file unchanged (the control).

A file is named `<source>__<key>__<what>.toml` (e.g. `relay27_fig4__law.F_max_N__1e300.toml`).

    python3 validation/robustness/mutate.py --out /tmp/corpus [--seed 13] [--root .]
"""

from __future__ import annotations

import argparse
import copy
import csv
import json
import math
import random
import re
import sys
import tomllib
from pathlib import Path

SOURCES = [
    "paper-cases/chain_law24_fig5a.toml",
    "paper-cases/chain_relay27_fig5b.toml",
    "paper-cases/law24_fig2.toml",
    "paper-cases/relay27_fig4.toml",
    "paper-cases/ve_fig3.toml",
    "validation/tuning/law24_limits.toml",
]

# (name in the file name, value); None = keep the key's int-ness where the value is integral
NUM_VALUES = [
    ("nan", math.nan),
    ("inf", math.inf),
    ("-inf", -math.inf),
    ("0", 0.0),
    ("-1", -1.0),
    ("1e-300", 1e-300),
    ("1e-6", 1e-6),
    ("1e6", 1e6),
    ("1e12", 1e12),
    ("1e300", 1e300),
    ("-1e300", -1e300),
    ("-0", -0.0),
    ("5e-324", 5e-324),
    ("1e-12", 1e-12),
    ("1e-3", 1e-3),
    ("-1e-6", -1e-6),
    ("1.8e308", 1.7976931348623157e308),
]


class Raw:
    """A value written verbatim (for numbers TOML cannot hold in a float or int of Python's writer)."""

    def __init__(self, text: str):
        self.text = text

    def __repr__(self) -> str:
        return self.text if len(self.text) < 40 else self.text[:20] + "..."


# --------------------------------------------------------------------------------------------- writer

BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def fmt_key(k: str) -> str:
    return k if BARE.match(k) else json.dumps(k)


def fmt_value(v) -> str:
    if isinstance(v, Raw):
        return v.text
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list):
        return "[" + ", ".join(fmt_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{fmt_key(k)} = {fmt_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(type(v))


def is_table_array(v) -> bool:
    return isinstance(v, list) and len(v) > 0 and all(isinstance(x, dict) for x in v)


def dump(doc: dict, dup_key=None, dup_section=None) -> str:
    """TOML text of `doc`: scalars, then sub-tables, then arrays of tables, recursively. `dup_key` (a path
    tuple) writes that key's line twice; `dup_section` (a path tuple) writes that table's header twice."""
    lines: list[str] = []

    def emit(prefix: tuple, table: dict):
        for k, v in table.items():
            if isinstance(v, dict) or is_table_array(v):
                continue
            line = f"{fmt_key(k)} = {fmt_value(v)}"
            lines.append(line)
            if dup_key == prefix + (k,):
                lines.append(line)
        for k, v in table.items():
            if isinstance(v, dict):
                name = ".".join(fmt_key(str(p)) for p in strip_idx(prefix + (k,)))
                lines.append("")
                lines.append(f"[{name}]")
                emit(prefix + (k,), v)
                if dup_section == prefix + (k,):
                    lines.append("")
                    lines.append(f"[{name}]")
        for k, v in table.items():
            if is_table_array(v):
                name = ".".join(fmt_key(str(p)) for p in strip_idx(prefix + (k,)))
                for i, el in enumerate(v):
                    lines.append("")
                    lines.append(f"[[{name}]]")
                    emit(prefix + (k, i), el)

    emit((), doc)
    return "\n".join(lines).lstrip("\n") + "\n"


def strip_idx(path: tuple) -> tuple:
    return tuple(p for p in path if not isinstance(p, int))


def dotted(path: tuple) -> str:
    """`law.F_max_N`, `paper[2].value`, `fig3.curve[0].m1_kg` (the program's spelling)."""
    out = ""
    for p in path:
        if isinstance(p, int):
            out += f"[{p}]"
        else:
            out += ("." if out else "") + p
    return out


# ------------------------------------------------------------------------------------------ navigation


def get(doc, path):
    for p in path:
        doc = doc[p]
    return doc


def set_(doc, path, value):
    get(doc, path[:-1])[path[-1]] = value


def delete(doc, path):
    del get(doc, path[:-1])[path[-1]]


def leaves(doc, prefix=()):
    """Paths of every scalar (non-table) value, in file order."""
    for k, v in doc.items():
        p = prefix + (k,)
        if isinstance(v, dict):
            yield from leaves(v, p)
        elif is_table_array(v):
            for i, el in enumerate(v):
                yield from leaves(el, p + (i,))
        else:
            yield p


def tables(doc, prefix=()):
    """Paths of every table (sections, sub-tables, elements of arrays of tables)."""
    for k, v in doc.items():
        p = prefix + (k,)
        if isinstance(v, dict):
            yield p
            yield from tables(v, p)
        elif is_table_array(v):
            for i, el in enumerate(v):
                yield p + (i,)
                yield from tables(el, p + (i,))


def is_num(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def has(doc, path) -> bool:
    try:
        get(doc, path)
        return True
    except (KeyError, IndexError, TypeError):
        return False


# ---------------------------------------------------------------------------------------- generation


class Corpus:
    def __init__(self, out: Path):
        self.out = out
        self.rows: list[dict] = []
        self.names: set[str] = set()

    def add(self, stem: str, key: str, cls: str, what: str, content: bytes | str, value: str):
        safe = re.sub(r"[^A-Za-z0-9_.\[\]+=-]", "_", what)[:60]
        base = f"{stem}__{key or 'file'}__{safe}"
        name, n = base + ".toml", 1
        while name in self.names:
            n += 1
            name = f"{base}_{n}.toml"
        self.names.add(name)
        data = content.encode("utf-8") if isinstance(content, str) else content
        (self.out / name).write_bytes(data)
        v = value if len(value) <= 80 else value[:60] + f"...({len(value)} chars)"
        self.rows.append({"file": name, "source": stem, "key": key, "class": cls, "value": v})


def num_variants(orig):
    """(label, value) of the numeric mutations of a number `orig`."""
    out = []
    for name, val in NUM_VALUES:
        if isinstance(orig, int) and math.isfinite(val) and val == int(val) and abs(val) < 2**62:
            out.append((name, int(val)))
        else:
            out.append((name, val))
    out.append(("x1e-3", orig * 1e-3))
    out.append(("x1e3", orig * 1e3 if isinstance(orig, float) else orig * 1000))
    out.append(("x0.5", orig * 0.5))
    out.append(("x2", orig * 2.0 if isinstance(orig, float) else orig * 2))
    out.append(("x10", orig * 10.0 if isinstance(orig, float) else orig * 10))
    out.append(("1e309", Raw("1e309")))
    return out


def per_key(c: Corpus, stem: str, doc: dict):
    for path in list(leaves(doc)):
        key = dotted(path)
        v = get(doc, path)

        d = copy.deepcopy(doc)
        delete(d, path)
        c.add(stem, key, "delete", "delete", dump(d), "")

        c.add(stem, key, "duplicate", "duplicate", dump(doc, dup_key=path), fmt_value(v))

        d = copy.deepcopy(doc)
        parent = get(d, path[:-1])
        items = [(k + "_x" if k == path[-1] else k, x) for k, x in parent.items()]
        parent.clear()
        parent.update(items)
        c.add(stem, key, "rename", "rename_" + path[-1] + "_x", dump(d), path[-1] + "_x")

        variants: list[tuple[str, str, object]] = []
        if is_num(v):
            for name, val in num_variants(v):
                variants.append(("scale" if name.startswith("x") else "value", name, val))
            variants.append(("type-string", "string", fmt_value(v)))
            if isinstance(v, int):
                variants.append(("type-number", "float", float(v) + 0.5))
                variants.append(("int-overflow", "2pow64", Raw(str(2**64))))
            variants.append(("long-number", "300digits", Raw("9" * 300 + ".0")))
        elif isinstance(v, str):
            variants.append(("type-number", "number", 1.0))
            variants.append(("name", "empty", ""))
            variants.append(("name", "misspelt", v + "x"))
            if v != v.upper():
                variants.append(("name", "upper", v.upper()))
        if isinstance(v, bool):
            variants.append(("type-number", "number", 1))
        else:
            variants.append(("type-bool", "bool", True))
        variants.append(("type-array", "array", [v]))
        variants.append(("type-table", "table", {"value": v}))
        for cls, name, val in variants:
            d = copy.deepcopy(doc)
            set_(d, path, val)
            c.add(stem, key, cls, name, dump(d), fmt_value(val))


def per_section(c: Corpus, stem: str, doc: dict):
    for path in list(tables(doc)):
        key = dotted(path)
        d = copy.deepcopy(doc)
        if isinstance(path[-1], int):
            get(d, path[:-1]).pop(path[-1])
            c.add(stem, key, "delete-element", "delete_element", dump(d), "")
        else:
            delete(d, path)
            c.add(stem, key, "delete-section", "delete_section", dump(d), "")
            c.add(stem, key, "dup-section", "dup_section", dump(doc, dup_section=path), "")
        d = copy.deepcopy(doc)
        get(d, path)["bogus_key_m"] = 1.0
        c.add(stem, key + ".bogus_key_m", "unknown-key", "unknown_key", dump(d), "1.0")
    d = copy.deepcopy(doc)
    d["bogus_section"] = {"x": 1.0}
    c.add(stem, "bogus_section", "unknown-section", "unknown_section", dump(d), "")
    d = copy.deepcopy(doc)
    d = {"bogus_top_key": 1.0, **d}
    c.add(stem, "bogus_top_key", "unknown-top-key", "unknown_top_key", dump(d), "1.0")
    for arr in [("paper",), ("fig3", "curve")]:
        d = copy.deepcopy(doc)
        if has(d, arr[:-1]) or len(arr) == 1:
            try:
                set_(d, arr, [])
            except (KeyError, TypeError):
                continue
            c.add(stem, dotted(arr), "empty-array", "empty", dump(d), "[]")
    kinds = {
        ("kind",): ["nominal", "chain", "ve_curves"],
        ("law", "kind"): ["law24", "relay27"],
        ("stop", "kind"): ["time", "length_and_rate", "rate_zero"],
    }
    for path, names in kinds.items():
        if not has(doc, path):
            continue
        for n in names:
            if n == get(doc, path):
                continue
            d = copy.deepcopy(doc)
            set_(d, path, n)
            c.add(stem, dotted(path), "kind-switch", n, dump(d), n)
            if path == ("stop", "kind"):
                # the same with only the keys the new kind takes (may make a valid scenario)
                t_max = get(doc, ("stop",)).get("t_max_s", 20000.0)
                d = copy.deepcopy(doc)
                d["stop"] = {"kind": n, "t_max_s": t_max}
                if n == "length_and_rate":
                    d["stop"].update({"delta_l_m": 60.0, "delta_V_m_per_s": 0.01})
                c.add(stem, dotted(path), "kind-switch", n + "_clean", dump(d), n)


def swaps(c: Corpus, stem: str, doc: dict, rng: random.Random):
    nums = [p for p in leaves(doc) if is_num(get(doc, p)) and p[0] != "paper"]
    pairs = []
    for i, a in enumerate(nums):
        for b in nums[i + 1 :]:
            if a[:-1] == b[:-1] and get(doc, a) != get(doc, b):
                pairs.append((a, b))
    cross = [(a, b) for i, a in enumerate(nums) for b in nums[i + 1 :] if a[:-1] != b[:-1]]
    rng.shuffle(cross)
    pairs += [(a, b) for a, b in cross if get(doc, a) != get(doc, b)][:12]
    for a, b in pairs:
        d = copy.deepcopy(doc)
        va, vb = get(doc, a), get(doc, b)
        set_(d, a, vb)
        set_(d, b, va)
        c.add(stem, dotted(a), "swap", "swap_" + dotted(b), dump(d), f"{dotted(a)}<->{dotted(b)}")


def cross_keys(c: Corpus, stem: str, doc: dict):
    """Inconsistent combinations of keys each valid alone."""

    def put(label, key, changes):
        d = copy.deepcopy(doc)
        for path, val in changes:
            if not has(d, path[:-1]):
                return
            set_(d, path, val)
        desc = ", ".join(f"{dotted(p)}={fmt_value(v)}" for p, v in changes)
        c.add(stem, key, "cross", label, dump(d), desc)

    law = doc.get("law", {})
    stop = doc.get("stop", {})
    init = doc.get("initial", {})
    system = doc.get("system", {})
    if "F_min_N" in law and "F_max_N" in law:
        fmin, fmax = law["F_min_N"], law["F_max_N"]
        put("Fmin_eq_Fmax", "law.F_min_N", [(("law", "F_min_N"), fmax)])
        put("Fmin_2Fmax", "law.F_min_N", [(("law", "F_min_N"), 2 * fmax)])
        put("Fmax_half_Fmin", "law.F_max_N", [(("law", "F_max_N"), fmin / 2)])
        put("Fmax_0", "law.F_max_N", [(("law", "F_max_N"), 0.0)])
    if "t_n_s" in law and "t_max_s" in stop:
        tn, tmax = law["t_n_s"], stop["t_max_s"]
        put("tn_eq_tmax", "law.t_n_s", [(("law", "t_n_s"), float(tmax))])
        put("tn_2tmax", "law.t_n_s", [(("law", "t_n_s"), 2.0 * tmax)])
        put("tmax_half_tn", "stop.t_max_s", [(("stop", "t_max_s"), tn / 2)])
        put("tn_0", "law.t_n_s", [(("law", "t_n_s"), 0.0)])
    if "L0_m" in init and "L_end_km" in law:
        lend = law["L_end_km"]
        put("L0_eq_Lend", "initial.L0_m", [(("initial", "L0_m"), lend * 1e3)])
        put("L0_2Lend", "initial.L0_m", [(("initial", "L0_m"), 2 * lend * 1e3)])
        put("Lend_half_L0", "law.L_end_km", [(("law", "L_end_km"), init["L0_m"] * 1e-3 / 2)])
        put("L0_huge_t0_late", "initial.L0_m", [(("initial", "L0_m"), lend * 1e3 * 0.99)])
    if "V_min_m_per_s" in law and "V_max_m_per_s" in law:
        vmin, vmax = law["V_min_m_per_s"], law["V_max_m_per_s"]
        put("Vmin_gt_Vmax", "law.V_min_m_per_s", [(("law", "V_min_m_per_s"), vmax), (("law", "V_max_m_per_s"), vmin)])
        put("Vmin_eq_Vmax", "law.V_min_m_per_s", [(("law", "V_min_m_per_s"), vmax)])
        put("Vmin_2Vmax", "law.V_min_m_per_s", [(("law", "V_min_m_per_s"), 2 * vmax)])
        put("V0_gt_Vmax", "initial.V0_m_per_s", [(("initial", "V0_m_per_s"), 2 * vmax)])
    if "L_end_km" in law:
        lend = law["L_end_km"]
        put("alt_10km", "orbit.altitude_km", [(("orbit", "altitude_km"), 10.0)])
        put("alt_half_Lend", "orbit.altitude_km", [(("orbit", "altitude_km"), lend / 2)])
        put("alt_1m", "orbit.altitude_km", [(("orbit", "altitude_km"), 1e-3)])
        put("alt_eq_Lend", "orbit.altitude_km", [(("orbit", "altitude_km"), float(lend))])
        if "m1_kg" in system and system.get("rho_kg_per_km", 0) > 0:
            m1, rho = system["m1_kg"], system["rho_kg_per_km"]
            put("rho_tether_eq_m1", "system.rho_kg_per_km", [(("system", "rho_kg_per_km"), m1 / lend)])
            put("rho_tether_2m1", "system.rho_kg_per_km", [(("system", "rho_kg_per_km"), 2 * m1 / lend)])
            put("m1_lt_tether", "system.m1_kg", [(("system", "m1_kg"), rho * lend / 2)])
            put("Lend_gt_m1_over_rho", "law.L_end_km", [(("law", "L_end_km"), 2 * m1 / rho)])
        if "comparison" in doc and "m1_kg" in system:
            put("cmp_rho_heavy", "comparison.rho_kg_per_km", [(("comparison", "rho_kg_per_km"), 2 * system["m1_kg"] / lend)])
        if "delta_l_m" in stop:
            put("delta_l_gt_Lend", "stop.delta_l_m", [(("stop", "delta_l_m"), 2 * lend * 1e3)])
        if "t_max_s" in stop and "L0_m" in init and "V0_m_per_s" in init:
            put("tmax_eq_t0", "stop.t_max_s", [(("stop", "t_max_s"), init["L0_m"] / init["V0_m_per_s"])])
            put("tmax_tiny", "stop.t_max_s", [(("stop", "t_max_s"), 1e-3)])
    if "chain" in doc:
        ch = doc["chain"]
        l0 = init.get("L0_m", 0.01)
        put("segment_half_L0", "chain.segment_km", [(("chain", "segment_km"), l0 * 1e-3 / 2)])
        put("segment_eq_L0", "chain.segment_km", [(("chain", "segment_km"), l0 * 1e-3)])
        put("segment_1m", "chain.segment_km", [(("chain", "segment_km"), 1e-3)])
        put("segment_10m", "chain.segment_km", [(("chain", "segment_km"), 1e-2)])
        if "L_end_km" in law:
            put("segment_gt_Lend", "chain.segment_km", [(("chain", "segment_km"), 2.0 * law["L_end_km"])])
            put("segment_eq_Lend", "chain.segment_km", [(("chain", "segment_km"), float(law["L_end_km"]))])
        if "t_max_s" in stop:
            put("dt_out_gt_tmax", "chain.dt_out_s", [(("chain", "dt_out_s"), 2.0 * stop["t_max_s"])])
        if "F_max_N" in law:
            put("brake_Fmin_gt_Fmax", "chain.F_min_N", [(("chain", "F_min_N"), 2 * law["F_max_N"])])
        put("verlet_with_damping", "chain.damping_N_s", [(("chain", "method"), "verlet"), (("chain", "damping_N_s"), 1.0)])
        put("fraction_without_verlet", "chain.verlet_fraction", [(("chain", "verlet_fraction"), 0.5)])
        put("verlet_fraction_1", "chain.verlet_fraction", [(("chain", "method"), "verlet"), (("chain", "verlet_fraction"), 1.0)])
        put("first_min_1", "chain.first_min_fraction", [(("chain", "first_min_fraction"), 1.0)])
        put("points_every_0", "chain.points_every", [(("chain", "points_every"), 0)])
        put("theta_89", "chain.d_theta_deg", [(("chain", "d_theta_deg"), 89.5)])
        put("t_extra_1e12", "chain.t_extra_s", [(("chain", "t_extra_s"), 1e12)])
        del ch
    if "output" in doc and "t_max_s" in stop:
        put("dt_gt_tmax", "output.dt_s", [(("output", "dt_s"), 2.0 * stop["t_max_s"])])
    if "initial" in doc:
        put("theta0_89", "initial.theta0_deg", [(("initial", "theta0_deg"), 89.0)])
        put("theta0_88.9", "initial.theta0_deg", [(("initial", "theta0_deg"), 88.9)])
        put("beta0_90", "initial.beta0_deg", [(("initial", "beta0_deg"), 90.0)])
        put("theta_dot0_1e3", "initial.theta_dot0_deg_per_s", [(("initial", "theta_dot0_deg_per_s"), 1e3)])
    if "fig3" in doc:
        f3 = doc["fig3"]
        if "m1_kg" in system and system.get("rho_kg_per_km", 0) > 0:
            put("Lmax_gt_m1_over_rho", "fig3.L_max_km", [(("fig3", "L_max_km"), 2 * system["m1_kg"] / system["rho_kg_per_km"])])
        for i, cv in enumerate(f3.get("curve", [])):
            if "m1_kg" in cv:
                put(f"curve{i}_m1_light", f"fig3.curve[{i}].m1_kg", [(("fig3", "curve", i, "m1_kg"), 1e-3)])
            elif cv.get("model") != "full":
                put(f"curve{i}_full_without_m1", f"fig3.curve[{i}].model", [(("fig3", "curve", i, "model"), "full")])
                put(f"curve{i}_m1_unused", f"fig3.curve[{i}].m1_kg", [(("fig3", "curve", i, "m1_kg"), 20.0)])
    for i, pv in enumerate(doc.get("paper", [])):
        put(f"paper{i}_between_no_upper", f"paper[{i}].bound", [(("paper", i, "bound"), "between")])
        put(f"paper{i}_upper_lt_value", f"paper[{i}].upper", [(("paper", i, "bound"), "between"), (("paper", i, "upper"), pv["value"] - 1.0)])
        put(f"paper{i}_upper_without_between", f"paper[{i}].upper", [(("paper", i, "upper"), pv["value"] + 1.0)])
        put(f"paper{i}_unit_wrong", f"paper[{i}].unit", [(("paper", i, "unit"), "furlong")])
        put(f"paper{i}_quantity_unknown", f"paper[{i}].quantity", [(("paper", i, "quantity"), "no_such_quantity")])


def pairs(c: Corpus, stem: str, doc: dict, rng: random.Random, n: int):
    """`n` files with two numeric keys (not of `[[paper]]`) set at once to values of the numeric list or
    scaled: combinations that are each plausible alone."""
    nums = [p for p in leaves(doc) if is_num(get(doc, p)) and p[0] != "paper"]
    if len(nums) < 2:
        return
    for _ in range(n):
        a, b = rng.sample(nums, 2)
        d = copy.deepcopy(doc)
        labels = []
        for p in (a, b):
            name, val = rng.choice(num_variants(get(doc, p)))
            set_(d, p, val)
            labels.append(f"{dotted(p)}={name}")
        c.add(stem, dotted(a), "pair", "pair_" + "_".join(labels[1:]) + "_" + labels[0].split("=")[1], dump(d), " ".join(labels))


def byte_level(c: Corpus, stem: str, raw: bytes, doc: dict, rng: random.Random):
    n = len(raw)
    positions = sorted(rng.sample(range(1, n), 100))
    for p in positions:
        c.add(stem, "", "truncate", f"truncate_{p}", raw[:p], str(p))
    for _ in range(100):
        p, bit = rng.randrange(n), rng.randrange(8)
        b = bytearray(raw)
        b[p] ^= 1 << bit
        c.add(stem, "", "bitflip", f"bitflip_{p}_{bit}", bytes(b), f"byte {p} bit {bit}")
    bad = [b"\xff", b"\xc3\x28", b"\xed\xa0\x80", b"\xf0\x28\x8c\x28", b"\x80", b"\xfe\xfe"]
    for i in range(18):
        p = rng.randrange(n)
        seq = bad[i % len(bad)]
        c.add(stem, "", "invalid-utf8", f"utf8_{p}_{seq.hex()}", raw[:p] + seq + raw[p:], f"{seq.hex()} at {p}")
    for _ in range(6):
        p = rng.randrange(n)
        c.add(stem, "", "nul", f"nul_{p}", raw[:p] + b"\x00" + raw[p:], f"NUL at {p}")
    c.add(stem, "", "long-line", "comment_1MB", raw + b"# " + b"x" * (1 << 20) + b"\n", "1 MB comment")
    d = copy.deepcopy(doc)
    d["title"] = "t" * (1 << 20)
    c.add(stem, "title", "long-line", "string_1MB", dump(d), "1 MB string")
    nums = [p for p in leaves(doc) if is_num(get(doc, p))]
    if nums:
        p = nums[0]
        d = copy.deepcopy(doc)
        set_(d, p, Raw("1" * 100000 + ".0"))
        c.add(stem, dotted(p), "long-line", "digits_100000", dump(d), "100000 digits")
        d = copy.deepcopy(doc)
        set_(d, p, Raw("0." + "0" * 400 + "1"))
        c.add(stem, dotted(p), "long-line", "subnormal_400_zeros", dump(d), "0.(400 zeros)1")
    c.add(stem, "title", "deep-nesting", "array_depth_100000", b"x = " + b"[" * 100000 + b"\n" + raw, "depth 100000")
    c.add(stem, "title", "deep-nesting", "table_depth_10000", b"x = " + b"{a = " * 10000 + b"1" + b"}" * 10000 + b"\n" + raw, "depth 10000")
    c.add(stem, "", "bom", "bom", b"\xef\xbb\xbf" + raw, "BOM")
    c.add(stem, "", "crlf", "crlf", raw.replace(b"\n", b"\r\n"), "CRLF")
    c.add(stem, "", "trailing-garbage", "garbage", raw + b"\n}{ ]] = ==\n", "garbage")
    c.add(stem, "", "trailing-garbage", "binary_tail", raw + bytes(rng.randrange(256) for _ in range(64)), "64 random bytes")
    c.add(stem, "", "empty-file", "empty", b"", "")
    c.add(stem, "", "empty-file", "whitespace", b"\n \n\t\n", "")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True, type=Path, help="folder for the corpus (created; emptied of *.toml)")
    ap.add_argument("--seed", type=int, default=13, help="seed of the byte-level mutations (default 13)")
    ap.add_argument("--root", type=Path, default=Path(__file__).resolve().parents[2], help="repository root")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for old in args.out.glob("*.toml"):
        old.unlink()
    c = Corpus(args.out)
    for src in SOURCES:
        path = args.root / src
        raw = path.read_bytes()
        doc = tomllib.loads(raw.decode("utf-8"))
        stem = path.stem
        rng = random.Random(f"{args.seed}:{stem}")
        c.add(stem, "", "original", "original", raw, "")
        per_key(c, stem, doc)
        per_section(c, stem, doc)
        swaps(c, stem, doc, rng)
        cross_keys(c, stem, doc)
        pairs(c, stem, doc, rng, 300)
        byte_level(c, stem, raw, doc, rng)
    with open(args.out / "manifest.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["file", "source", "key", "class", "value"])
        w.writeheader()
        w.writerows(c.rows)
    counts: dict[str, int] = {}
    for r in c.rows:
        counts[r["class"]] = counts.get(r["class"], 0) + 1
    print(f"{len(c.rows)} files in {args.out} (seed {args.seed})")
    for k in sorted(counts):
        print(f"  {k:18} {counts[k]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
