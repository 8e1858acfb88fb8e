"""Bad input raises the documented exception, with the command line's message and the key, value and
allowed range as attributes."""

import re

import pytest

import tether_deploy as td
from conftest import CASES


def cli_error(cli, path) -> str:
    """The command line's error message for `run path`, without its `error: ` prefix and the newlines
    after it (the messages of the TOML parser end with one)."""
    r = cli("run", path, "--out", path.parent / "out", check=False)
    assert r.returncode != 0
    assert r.stderr.startswith("error: ")
    return r.stderr[len("error: "):].rstrip("\n")


def bad_file(tmp_path, old, new, case="law24_fig2"):
    text = (CASES / f"{case}.toml").read_text()
    assert old in text
    p = tmp_path / f"{case}.toml"
    p.write_text(text.replace(old, new, 1))
    return p


def test_value_out_of_range(cli, tmp_path):
    p = bad_file(tmp_path, "m1_kg = 20.0", "m1_kg = -1.0")
    with pytest.raises(td.ScenarioError) as e:
        td.load(p)
    err = e.value
    assert str(err) == cli_error(cli, p)
    assert (err.kind, err.key, err.value, err.path) == ("value", "system.m1_kg", -1.0, str(p))
    assert err.allowed and "1 g to 10,000 t" in err.allowed
    assert isinstance(err, ValueError) and isinstance(err, td.InputError) and isinstance(err, td.TetherError)


def test_cross_checked_value(cli, tmp_path):
    p = bad_file(tmp_path, "delta_l_m = 60.0", "delta_l_m = 1e6")
    with pytest.raises(td.ScenarioError) as e:
        td.load(p)
    assert str(e.value) == cli_error(cli, p)
    assert (e.value.kind, e.value.key, e.value.value) == ("value", "stop.delta_l_m", 1e6)


def test_unknown_key(cli, tmp_path):
    p = bad_file(tmp_path, "m2_kg = 10.0", "m2_kg = 10.0\nm3_kg = 1.0")
    with pytest.raises(td.ScenarioError) as e:
        td.load(p)
    assert str(e.value) == cli_error(cli, p)
    assert (e.value.kind, e.value.key) == ("parse", "system.m3_kg")
    assert e.value.value is None


def test_missing_key(cli, tmp_path):
    p = bad_file(tmp_path, "m2_kg = 10.0\n", "")
    with pytest.raises(td.ScenarioError) as e:
        td.load(p)
    assert str(e.value) == cli_error(cli, p)
    assert (e.value.kind, e.value.key) == ("parse", "system.m2_kg")


def test_misspelt_choice(cli, tmp_path):
    p = bad_file(tmp_path, 'method = "tsit45"', 'method = "rk4"', case="chain_law24_fig5a")
    with pytest.raises(td.ScenarioError) as e:
        td.load(p)
    assert str(e.value) == cli_error(cli, p)
    assert (e.value.kind, e.value.key) == ("parse", "chain.method")
    assert "tsit45" in str(e.value)


def test_wrong_type(cli, tmp_path):
    p = bad_file(tmp_path, "a = 4.0", 'a = "four"')
    with pytest.raises(td.ScenarioError) as e:
        td.load(p)
    assert str(e.value) == cli_error(cli, p)
    # [law] is chosen by its `kind`: the parser names the section, not the key inside it
    assert (e.value.kind, e.value.key) == ("parse", "law")
    assert 'invalid type: string "four", expected f64' in str(e.value)


def test_missing_section(cli, tmp_path):
    text = (CASES / "law24_fig2.toml").read_text()
    p = tmp_path / "no_law.toml"
    p.write_text(re.sub(r"\[law\]\n(.*\n)*?\n", "", text, count=1))
    with pytest.raises(td.ScenarioError) as e:
        td.load(p)
    assert str(e.value) == cli_error(cli, p)
    assert (e.value.kind, e.value.key) == ("parse", "law")


def test_toml_syntax_error(cli, tmp_path):
    p = bad_file(tmp_path, "m1_kg = 20.0", "m1_kg = = 20.0")
    with pytest.raises(td.ScenarioError) as e:
        td.load(p)
    assert str(e.value) == cli_error(cli, p)
    assert e.value.kind == "parse" and e.value.key is None
    assert "line" in str(e.value)


def test_missing_file(cli, tmp_path):
    p = tmp_path / "absent.toml"
    with pytest.raises(td.ScenarioError) as e:
        td.load(p)
    assert str(e.value) == cli_error(cli, p)
    assert e.value.kind == "read"


def test_paper_value_check(tmp_path):
    p = bad_file(tmp_path, 'unit = "orbits"', 'unit = "km"')
    with pytest.raises(td.ScenarioError) as e:
        td.load(p)
    assert (e.value.kind, e.value.key) == ("parse", "paper[0].unit")


def test_the_same_errors_from_a_string_and_a_dict(tmp_path):
    bad = (CASES / "law24_fig2.toml").read_text().replace("m1_kg = 20.0", "m1_kg = -1.0")
    with pytest.raises(td.ScenarioError) as e1:
        td.Scenario.from_toml(bad, name="mine")
    d = td.load(CASES / "law24_fig2.toml").to_dict()
    d["system"]["m1_kg"] = -1.0
    with pytest.raises(td.ScenarioError) as e2:
        td.Scenario.from_dict(d, name="mine")
    assert str(e1.value) == str(e2.value)
    assert str(e1.value).startswith("scenario `mine`: invalid parameter `system.m1_kg` = -1")
    assert (e2.value.key, e2.value.value, e2.value.path) == ("system.m1_kg", -1.0, "mine")
    with pytest.raises(td.ScenarioError) as e3:
        td.load(CASES / "law24_fig2.toml").with_values({"system.m1_kg": -1.0})
    assert e3.value.key == "system.m1_kg"
    with pytest.raises(TypeError, match="None has no TOML form"):
        td.Scenario.from_dict({"system": {"m1_kg": None}})


def test_bad_arguments_are_input_errors(small_chain):
    sc = td.load(CASES / "law24_fig2.toml")
    with pytest.raises(td.InputError) as e:
        td.a_star(sc, ve="sometimes")
    assert e.value.key == "ve" and "frozen_at_end" in str(e.value)
    with pytest.raises(td.InputError) as e:
        td.sweep(small_chain, "length", values=[1.0])
    assert e.value.key == "param"
    with pytest.raises(td.InputError) as e:
        td.monte_carlo(small_chain, method="rk4")
    assert e.value.key == "method" and "verlet" in str(e.value)
    with pytest.raises(td.InputError) as e:
        td.monte_carlo(small_chain, runs=0)
    assert (e.value.key, e.value.value) == ("monte_carlo.runs", 0.0)
    with pytest.raises(td.InputError) as e:
        td.convergence(small_chain, segments_km=[10, 5])
    assert e.value.key == "segments"
    with pytest.raises(td.InputError) as e:
        td.convergence(small_chain, segments_km=[20, 10, 5])
    assert e.value.key == "segment" and "whole number" in str(e.value)
    with pytest.raises(td.InputError):
        td.monte_carlo_shard(small_chain, 3, 3)
    # a command that needs another kind of scenario
    with pytest.raises(td.TetherError, match="needs law.kind = \"relay27\""):
        td.relay_bvp(sc)
    with pytest.raises(td.TetherError, match="chain scenario"):
        td.monte_carlo(sc)


def test_design_errors():
    relay = CASES / "relay27_fig4.toml"
    with pytest.raises(td.DesignError, match="no relay law"):
        td.relay_bvp(relay, given="f_max", value=0.0201, family=False)


def test_bad_changes_and_arguments_name_the_key(small_chain):
    sc = td.load(CASES / "law24_fig2.toml")
    with pytest.raises(ValueError, match=r"^`law.a.b`: `a` is a value, not a section$"):
        sc.with_values({"law.a.b": 1.0})
    with pytest.raises(ValueError, match="^`law..a`: an empty section or key name"):
        sc.with_values({"law..a": 1.0})
    with pytest.raises(OverflowError, match="^`law.a`: an int beyond the 64 bits"):
        sc.with_values({"law.a": 10**30})
    with pytest.raises(TypeError, match="not callable"):
        td.run_chain(small_chain, progress=5)
    # numbers out of range in the arguments of the design tools and studies are InputErrors
    with pytest.raises(td.InputError) as e:
        td.eigenvalues(sc, a=float("nan"))
    assert e.value.key == "a"
    with pytest.raises(td.InputError) as e:
        td.tune(sc, grid=1)
    assert (e.value.key, e.value.value) == ("grid.na", 1.0)
    with pytest.raises(td.InputError) as e:
        td.relay_end_state(CASES / "relay27_fig4.toml", -1.0, 1.0)
    assert e.value.key == "law.F_max"
    with pytest.raises(td.InputError) as e:
        td.sweep(small_chain, "v0", values=[-1.0])
    assert e.value.value == -1.0
