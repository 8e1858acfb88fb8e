"""The Python results are the command line's: the same files byte for byte, and numpy arrays holding
exactly the numbers its CSV files print.

How: the command line (target/release/tether-deploy, built from this checkout) and the module run the
same scenario file; the texts are compared byte for byte, the arrays against `numpy.loadtxt` of the
command line's CSV bit for bit, and every array value, formatted as Rust formats it (`{:.12e}` for the
runs, `{:.9e}` for the Monte Carlo: the precision is read from the cell), against the CSV cell it came
from."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest

import tether_deploy as td
from conftest import CASES, REPO

NOMINAL_CASES = ["law24_fig2", "relay27_fig4"]
CHAIN_CASES = ["chain_law24_fig5a", "chain_relay27_fig5b"]


def rust_e(v: float, digits: int) -> str:
    """`v` as Rust's `{:.<digits>e}` prints it (no `+`, no leading zeros in the exponent)."""
    if np.isnan(v):
        return "NaN"
    m, e = (f"%.{digits}e" % v).split("e")
    return f"{m}e{int(e)}"


def check_table(table: td.Table, path: Path) -> None:
    """`table` is the command line's CSV file `path`: its text, its header, its numbers bit for bit."""
    text = path.read_text()
    assert table.to_csv() == text
    lines = [l for l in text.splitlines() if not l.startswith("#")]
    header = lines[0].split(",")
    assert table.columns == header
    numeric = [j for j, c in enumerate(header) if c not in table.text_columns]
    skip = len(text.splitlines()) - len(lines) + 1
    ref = np.loadtxt(path, delimiter=",", skiprows=skip, usecols=numeric, ndmin=2)
    ours = table.data[:, numeric]
    assert ours.shape == ref.shape
    assert np.array_equal(ours.view(np.uint64), ref.view(np.uint64)), "arrays differ in some bit"
    # and each number, printed as the command line prints it, is the cell it came from
    rows = list(csv.reader(lines[1:]))
    assert len(rows) == len(ours)
    for row, cells in zip(ours, rows):
        for j, v in zip(numeric, row):
            cell = cells[j]
            if cell == "":
                assert np.isnan(v)
            elif "e" in cell:
                mantissa = cell.split("e")[0]
                digits = len(mantissa.split(".")[1]) if "." in mantissa else 0
                assert rust_e(v, digits) == cell
            else:
                assert float(cell) == v or (np.isnan(v) and cell.lower() == "nan")


def same_files(ours, cli_dir: Path) -> None:
    """Every file the command line wrote is in `ours` (paths written by Python) with the same bytes."""
    theirs = sorted(p.name for p in cli_dir.iterdir() if not p.name.startswith("."))
    mine = {Path(p).name: Path(p) for p in ours}
    assert sorted(mine) == theirs
    for name in theirs:
        assert mine[name].read_bytes() == (cli_dir / name).read_bytes(), name


@pytest.mark.parametrize("case", NOMINAL_CASES)
def test_nominal_paper_case_is_the_cli(case, cli, tmp_path, monkeypatch):
    rel = f"paper-cases/{case}.toml"
    cli("run", rel, "--out", tmp_path / "cli")
    # the same path as the command line was given (the summary names it), from the same folder
    monkeypatch.chdir(REPO)
    r = td.run(rel)
    assert isinstance(r, td.NominalResult)
    same_files(r.write(tmp_path / "py"), tmp_path / "cli")
    check_table(r.series, tmp_path / "cli" / f"{case}.csv")
    check_table(r.events, tmp_path / "cli" / f"{case}_events.csv")
    check_table(r.comparison, tmp_path / "cli" / f"{case}_comparison.csv")
    summary = json.loads((tmp_path / "cli" / f"{case}_summary.json").read_text())
    assert r.summary == summary
    assert r.quantities == summary["quantities"]


@pytest.mark.parametrize("case", CHAIN_CASES)
def test_chain_paper_case_is_the_cli(case, cli, tmp_path):
    rel = f"paper-cases/{case}.toml"
    cli("run", rel, "--out", tmp_path / "cli")
    r = td.run(td.Scenario.from_toml((REPO / rel).read_text(), name=rel))
    assert isinstance(r, td.ChainResult)
    same_files(r.write(tmp_path / "py"), tmp_path / "cli")
    check_table(r.series, tmp_path / "cli" / f"{case}_chain.csv")
    check_table(r.insertions, tmp_path / "cli" / f"{case}_insertions.csv")
    check_table(r.points, tmp_path / "cli" / f"{case}_points.csv")
    summary = json.loads((tmp_path / "cli" / f"{case}_chain_summary.json").read_text())
    assert r.summary == summary
    assert r.errors == summary["errors"]


def test_monte_carlo_is_the_cli(cli, small_chain, tmp_path):
    cli("monte-carlo", small_chain, "--runs", 6, "--out", tmp_path / "cli")
    mc = td.monte_carlo(small_chain, runs=6)
    same_files(mc.write(tmp_path / "py"), tmp_path / "cli")
    check_table(mc.runs, tmp_path / "cli" / "chain_small_monte_carlo.csv")
    assert mc.summary == json.loads((tmp_path / "cli" / "chain_small_monte_carlo.json").read_text())
    assert mc.failures == 0 and len(mc.runs) == 6
    # another seed gives other samples; the same seed the same
    other = td.monte_carlo(small_chain, runs=6, seed=7)
    assert not np.array_equal(other.runs["V0_m_per_s"], mc.runs["V0_m_per_s"])
    assert td.monte_carlo(small_chain, runs=6, seed=7).runs.to_csv() == other.runs.to_csv()


def test_shards_and_merge_are_the_cli(cli, small_chain, tmp_path):
    # the command line's shard 0/3 and Python's are the same file; Python's shards merge into the
    # single-run outputs of the command line
    cli("monte-carlo", small_chain, "--shard", "0/3", "--out", tmp_path / "cli_shards")
    cli("monte-carlo", small_chain, "--out", tmp_path / "cli_single")
    sc = td.load(small_chain)
    for k in range(3):
        msg = td.monte_carlo_shard(sc, k, 3, out=tmp_path / "py_shards")
        assert f"shard {k}/3 of `chain_small`" in msg
    name = "chain_small_monte_carlo.shard-0-of-3.jsonl"
    assert (tmp_path / "py_shards" / name).read_bytes() == (tmp_path / "cli_shards" / name).read_bytes()
    # a complete shard is not run again
    assert "already complete" in td.monte_carlo_shard(sc, 1, 3, out=tmp_path / "py_shards")
    msg = td.merge([tmp_path / "py_shards"], out=tmp_path / "merged")
    assert msg.startswith("merged 8 runs of `chain_small`")
    for f in ["chain_small_monte_carlo.csv", "chain_small_monte_carlo.json", "chain_small_monte_carlo.png"]:
        assert (tmp_path / "merged" / f).read_bytes() == (tmp_path / "cli_single" / f).read_bytes(), f
    # a shard missing: refused, with the command line's message
    (tmp_path / "py_shards" / "chain_small_monte_carlo.shard-2-of-3.jsonl").unlink()
    with pytest.raises(td.TetherError, match="are in no shard"):
        td.merge([tmp_path / "py_shards"], out=tmp_path / "merged2")


def test_sweep_is_the_cli(cli, small_chain, tmp_path):
    cli("sweep", small_chain, "--param", "d-theta", "--from", "-10", "--to", "10", "--n", "3",
        "--out", tmp_path)
    t = td.sweep(small_chain, "d-theta", start=-10.0, stop=10.0, n=3)
    check_table(t, tmp_path / "chain_small_sweep_d_theta_deg.csv")
    t2 = td.sweep(small_chain, "d-theta", values=[-10.0, 0.0, 10.0])
    assert t2.to_csv() == t.to_csv()


def test_convergence_is_the_cli(cli, small_chain, tmp_path):
    cli("converge", small_chain, "--segments-km", "30,15,7.5", "--out", tmp_path)
    rows = (tmp_path / "chain_small_convergence.csv").read_text().splitlines()
    ideal = td.convergence(small_chain, segments_km=[30, 15, 7.5], ideal_separation=True)
    as_written = td.convergence(small_chain, segments_km=[30, 15, 7.5])
    ours = [f"ideal separation,{l}" for l in ideal["outcomes"].to_csv().splitlines()[1:]]
    ours += [f"separation error -20 deg,{l}" for l in as_written["outcomes"].to_csv().splitlines()[1:]]
    assert rows[1:] == ours
    cj = json.loads((tmp_path / "chain_small_convergence.json").read_text())
    fits = {c["case"]: c["fits"] for c in cj["cases"]}
    for (m, f) in fits["separation error -20 deg"]:
        assert as_written["fits"][m] == f


def test_stability_is_the_cli(cli, tmp_path):
    text = cli("stability", "paper-cases/law24_fig2.toml", "--out", tmp_path).stdout
    s = td.stability(CASES / "law24_fig2.toml")
    for name, ve in [("Variable", "variable"), ("FrozenAtEnd", "frozen_at_end")]:
        r = s[ve]
        assert f"{name}: a* = {r['a_star']:.9f}" in text
        assert f"b*(a = 4) = {r['b_star']:.9f}" in text
        for eq, label in [("theta_zero", "ThetaZero"), ("theta_pi", "ThetaPi")]:
            ev = ", ".join(f"{l.real:.6f}{l.imag:+.6f}i" for l in r["eigenvalues"][eq])
            assert f"eigenvalues / Omega at a = 4, b = 4, {label}: {ev}" in text
        assert r["a_star"] == td.a_star(CASES / "law24_fig2.toml", ve=ve)
        assert r["b_star"] == td.b_star(CASES / "law24_fig2.toml", ve=ve)
    assert np.array_equal(
        s["variable"]["eigenvalues"]["theta_zero"], td.eigenvalues(CASES / "law24_fig2.toml")
    )


def test_relay_bvp_is_the_cli(cli, tmp_path):
    text = cli("relay-bvp", "paper-cases/relay27_fig4.toml", "--out", tmp_path).stdout
    r = td.relay_bvp(CASES / "relay27_fig4.toml")
    assert (
        f"solution: F_min = {r['F_min_N']} N, F_max = {r['F_max_N']:.9f} N, t_n = {r['t_n_s']:.6f} s; "
        f"V = 0 at t = {r['t_end_s']:.6f} s with L = {r['L_end_m']:.6f} m ({r['evaluations']} programs)"
    ) in text
    check_table(r["family"], tmp_path / "relay_family.csv")


def test_tune_is_the_cli(cli, tmp_path):
    # the search of `tether-deploy tune` on a 5 x 5 grid: the same optimum, grid and evaluations
    cli("tune", "paper-cases/law24_fig2.toml", "--grid", "5", "--out", tmp_path)
    j = json.loads((tmp_path / "tune.json").read_text())
    t = td.tune(CASES / "law24_fig2.toml", grid=5)
    assert t["optimum"] == j["optimum"]
    assert t["scenario_point"] == j["scenario_point"]
    assert t["grid_best"] == j["grid"]["best"]
    assert (t["evaluations"], t["criterion"], t["bounds"]) == (j["evaluations"], j["criterion"], j["bounds"])
    check_table(t["grid"], tmp_path / "tune.csv")


def test_ve_curves_are_the_cli(cli, tmp_path):
    # the curves are the unrounded doubles: printed as the command line prints them they are its cells
    cli("run", "paper-cases/ve_fig3.toml", "--out", tmp_path)
    rows = list(csv.reader((tmp_path / "ve_fig3.csv").read_text().splitlines()))
    header, body = rows[0], rows[1:]
    curves = td.ve_curves(CASES / "ve_fig3.toml")
    assert header[0] == "L_km" and len(header) == 1 + len(curves)
    for j, (label, (l_km, ratio)) in enumerate(curves.items(), start=1):
        assert label in header[j]
        assert [rust_e(v, 12) for v in l_km] == [r[0] for r in body]
        assert [rust_e(v, 12) for v in ratio] == [r[j] for r in body]
