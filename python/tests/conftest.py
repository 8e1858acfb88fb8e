"""Fixtures of the Python tests: the repository, the command line's binary, and cases small enough to
run in seconds."""

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
CASES = REPO / "paper-cases"


def cli_binary() -> Path:
    """The command line built from this checkout (python/ci.sh builds it; TETHER_DEPLOY_BIN overrides)."""
    p = Path(os.environ.get("TETHER_DEPLOY_BIN", REPO / "target" / "release" / "tether-deploy"))
    if not p.exists():
        pytest.fail(f"{p} not found: build it with `cargo build --release` (or set TETHER_DEPLOY_BIN)")
    return p


def run_cli(*args, check=True) -> subprocess.CompletedProcess:
    """Run the command line with `args`; its stdout and stderr as text."""
    r = subprocess.run(
        [str(cli_binary()), *map(str, args)],
        capture_output=True,
        text=True,
        cwd=REPO,
    )
    if check and r.returncode != 0:
        raise AssertionError(f"tether-deploy {' '.join(map(str, args))} failed:\n{r.stderr}")
    return r


@pytest.fixture(scope="session")
def cli():
    return run_cli


def small_chain_text(runs: int = 8) -> str:
    """The law (24) chain case of Fig. 5a with 10 km segments (4 points: a run takes a fraction of a
    second) and a small Monte Carlo."""
    text = (CASES / "chain_law24_fig5a.toml").read_text()
    assert "segment_km = 3.0" in text and "runs = 1000" in text
    return text.replace("segment_km = 3.0", "segment_km = 10.0").replace(
        "runs = 1000", f"runs = {runs}"
    )


@pytest.fixture(scope="session")
def small_chain(tmp_path_factory) -> Path:
    """A scenario file of the small chain case (the command line and Python read the same file)."""
    d = tmp_path_factory.mktemp("small")
    p = d / "chain_small.toml"
    p.write_text(small_chain_text())
    return p
