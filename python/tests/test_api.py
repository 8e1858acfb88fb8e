"""The API itself: scenarios from files, strings and dicts, tables, results, design tools."""

import numpy as np
import pytest

import tether_deploy as td
from conftest import CASES, REPO, small_chain_text


@pytest.fixture(scope="module")
def fig2():
    return td.load(CASES / "law24_fig2.toml")


@pytest.fixture(scope="module")
def fig2_run(fig2):
    return td.run_nominal(fig2)


def test_scenario_from_file_string_and_dict_run_the_same(fig2, fig2_run):
    assert (fig2.name, fig2.kind) == ("law24_fig2", "nominal")
    assert fig2.title.startswith("Law (24)")
    from_text = td.Scenario.from_toml(fig2.toml, name="law24_fig2")
    from_dict = td.Scenario.from_dict(fig2.to_dict(), name="law24_fig2")
    for sc in (from_text, from_dict):
        r = td.run_nominal(sc)
        assert r.series.to_csv() == fig2_run.series.to_csv()
        assert r.quantities == fig2_run.quantities
    assert "law24_fig2" in repr(fig2)


def test_with_values_changes_one_key(fig2, fig2_run):
    sc = fig2.with_values({"law.a": 6.0, "initial": {"V0_m_per_s": 2.0}})
    d = sc.to_dict()
    assert d["law"]["a"] == 6.0 and d["initial"]["V0_m_per_s"] == 2.0
    assert d["law"]["b"] == 4.0 and d["initial"]["L0_m"] == 0.01  # the others kept
    assert sc.name == fig2.name
    assert td.run_nominal(sc).series.to_csv() != fig2_run.series.to_csv()
    # numpy scalars and ints are numbers too
    sc2 = fig2.with_values({"law.a": np.float64(6.0), "initial.V0_m_per_s": 2})
    assert td.run_nominal(sc2).series.to_csv() == td.run_nominal(sc).series.to_csv()


def test_table(fig2_run):
    s = fig2_run.series
    assert s.columns[:3] == ["t_s", "L_m", "V_m_per_s"]
    assert "x1_m" in s and "nonsense" not in s
    assert s.text_columns == ["mode"]
    assert s.data.shape == s.shape == (len(s), len(s.columns))
    assert s.data.dtype == np.float64
    j = s.columns.index("L_m")
    assert np.array_equal(s["L_m"], s.data[:, j])
    assert np.isnan(s.data[:, s.columns.index("mode")]).all()
    assert set(s["mode"]) == {"law24", "F_min"}
    assert s.comment.startswith("positions relative to the centre of mass")
    with pytest.raises(ValueError):
        s.data[0, 0] = 1.0  # read-only
    with pytest.raises(KeyError, match="the columns are: t_s, L_m"):
        s["L"]
    d = s.to_dict()
    assert list(d) == s.columns
    # the run ends at L_end within the stop tolerance
    assert abs(s["L_m"][-1] - 30e3) <= 60.0


def test_read_csv_of_written_files(fig2_run, tmp_path):
    paths = fig2_run.write(tmp_path)
    assert sorted(p.split("/")[-1] for p in paths) == [
        "law24_fig2.csv", "law24_fig2_comparison.csv", "law24_fig2_events.csv", "law24_fig2_summary.json"
    ]
    t = td.read_csv(tmp_path / "law24_fig2.csv")
    assert t.to_csv() == fig2_run.series.to_csv()
    assert np.array_equal(t.data, fig2_run.series.data, equal_nan=True)


def test_nominal_summary(fig2_run):
    q = fig2_run.quantities
    assert q["tether_mass_end_kg"] == pytest.approx(6.0, abs=0.05)
    assert fig2_run.summary["law"].startswith("law (24)") or fig2_run.summary["law"]
    assert fig2_run.comparison is not None
    assert fig2_run.events.columns == ["t_s", "from", "to", "L_m", "V_m_per_s"]


def test_chain_result(small_chain):
    r = td.run(small_chain)
    assert isinstance(r, td.ChainResult)
    assert r.series.columns[:4] == ["t_s", "n_points", "l_m", "V_l_m_per_s"]
    assert r.series["n_points"][-1] == 4
    assert set(r.errors) >= {"final_length_error_m", "max_length_error_m", "end_body_offset_m"}
    assert set(r.swing) == {"in_plane_deg", "out_of_plane_deg"}
    ideal = td.run_chain(small_chain, ideal_separation=True)
    assert abs(ideal.errors["max_length_error_m"]) < abs(r.errors["max_length_error_m"])
    assert r.points.columns == ["t_s", "point", "x_m", "y_m", "z_m"]


def test_ve_curves():
    c = td.run(CASES / "ve_fig3.toml")
    assert isinstance(c, dict) and len(c) == 4
    for l_km, ratio in c.values():
        assert l_km.shape == ratio.shape == (301,)
        assert np.isfinite(ratio).all() and (ratio > 0).all()
        assert l_km[0] == 0.0


def test_design_tools(fig2):
    a_st = td.a_star(fig2)
    assert a_st == pytest.approx(3.0, abs=1e-8)  # proposition 2 with v_e(L): a* = 3
    assert td.a_star(fig2, ve="frozen_at_end") != pytest.approx(3.0, abs=1e-3)
    ev = td.eigenvalues(fig2)
    assert ev.dtype == np.complex128 and ev.shape == (6,)
    assert (ev.real < 1e-9).all()  # a = b = 4 is stable in the plane (two imaginary out-of-plane)
    assert td.b_star(fig2, a=6.0) > 0
    m = td.stability_map(fig2, n=10)
    assert m["a"].shape == m["b_star"].shape == (10,)
    assert m["a_star"] == a_st
    e = td.evaluate_gains(fig2, 4.0, 4.0)
    assert e["a"] == 4.0 and e["end"] == "stopped" and e["criterion"] > 0


def test_relay_tools():
    relay = CASES / "relay27_fig4.toml"
    r = td.relay_bvp(relay, family=False)
    assert r["family"] is None
    assert r["V_end_m_per_s"] == pytest.approx(0.0, abs=1e-9) and r["stopped"]
    end = td.relay_end_state(relay, r["F_max_N"], r["t_n_s"])
    assert end["L_end_m"] == pytest.approx(r["L_end_m"], rel=1e-9)
    r2 = td.relay_bvp(relay, given="t_n", value=r["t_n_s"], family=False)
    assert r2["F_max_N"] == pytest.approx(r["F_max_N"], rel=1e-6)


def test_code_version():
    assert td.code_version().startswith(td.__version__)


def test_mission_matches_the_command_line(tmp_path, cli):
    """A mission (kind = "mission", issue 16): the YES2-class file with 10 km segments; the phases and
    the release and the alternative tether cut as the command line writes them (`<name>_release.json`,
    `<name>_tether_cut.json`), number for number."""
    import json

    text = (REPO / "missions" / "yes2_class.toml").read_text()
    assert "segment_km = 1.0" in text
    p = tmp_path / "yes2_small.toml"
    p.write_text(text.replace("segment_km = 1.0", "segment_km = 10.0"))
    r = td.run(p)
    assert [ph["name"] for ph in r["phases"]][1:] == [
        "hold at 3.5 km",
        "stage 2 (relay to 30 km)",
        "brake lock and swing to the vertical",
    ]
    assert r["phases"][3]["ended_by_event"]
    cli("run", p, "--out", tmp_path / "out")
    assert json.loads((tmp_path / "out" / "yes2_small_release.json").read_text()) == r["release"]
    assert r["release"]["flight_end"] == "Interface"
    assert json.loads((tmp_path / "out" / "yes2_small_tether_cut.json").read_text()) == r["tether_cut"]
    assert r["tether_cut"]["first_freed_point"] == 1
