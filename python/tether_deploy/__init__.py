"""tether_deploy: orbital tether deployment dynamics (Zabolotnov) from Python.

Scenarios (TOML files, strings or dicts, validated as the command line validates them), runs of the
nominal and chain models with numpy results, the design tools of laws (24) and (27), and the studies
of the chain model (convergence, sweeps, Monte Carlo, campaign shards and merge). The computations are
the Rust library's (``tether-deploy``), run without the GIL.

    >>> import tether_deploy as td
    >>> sc = td.load("paper-cases/law24_fig2.toml")
    >>> r = td.run(sc)
    >>> r.series["L_m"][-1]                      # numpy array of the column named in the CSV header

The full API, with its documentation, is in ``__init__.pyi`` and python/README.md.
"""

from ._core import (
    ChainResult,
    MonteCarloResult,
    NominalResult,
    Scenario,
    Table,
    __version__,
    a_star,
    b_star,
    code_version,
    convergence,
    eigenvalues,
    evaluate_gains,
    load,
    merge,
    monte_carlo,
    monte_carlo_shard,
    read_csv,
    relay_bvp,
    relay_end_state,
    run,
    run_chain,
    run_nominal,
    stability,
    stability_map,
    sweep,
    tune,
    ve_curves,
)
from .errors import DesignError, InputError, RunError, ScenarioError, TetherError

__all__ = [
    "ChainResult",
    "DesignError",
    "InputError",
    "MonteCarloResult",
    "NominalResult",
    "RunError",
    "Scenario",
    "ScenarioError",
    "Table",
    "TetherError",
    "__version__",
    "a_star",
    "b_star",
    "code_version",
    "convergence",
    "eigenvalues",
    "evaluate_gains",
    "load",
    "merge",
    "monte_carlo",
    "monte_carlo_shard",
    "read_csv",
    "relay_bvp",
    "relay_end_state",
    "run",
    "run_chain",
    "run_nominal",
    "stability",
    "stability_map",
    "sweep",
    "tune",
    "ve_curves",
]
