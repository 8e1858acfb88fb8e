"""tether_deploy: orbital tether deployment dynamics (Zabolotnov) from Python.

Type stubs and documentation of the whole API. Every function that takes a scenario accepts a
:class:`Scenario` or a path (str or os.PathLike) to a scenario file. Every computation runs in the
Rust library without the GIL, so Python threads run in parallel; the studies also use all cores
(rayon). Tables hold the numbers exactly as the command line's CSV files print them.
"""

import os
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from .errors import DesignError as DesignError
from .errors import InputError as InputError
from .errors import RunError as RunError
from .errors import ScenarioError as ScenarioError
from .errors import TetherError as TetherError

__version__: str

PathLike = Union[str, "os.PathLike[str]"]
ScenarioLike = Union["Scenario", PathLike]
#: progress(t, t_end) of a chain run (simulated time, s), or progress(runs_done, runs) of a study;
#: called at most every 0.1 s and once at the end. An exception it raises is raised when the run
#: returns (the run itself goes on to its end); it is not called again after raising.
TimeProgress = Callable[[float, float], Any]
RunProgress = Callable[[int, int], Any]
FloatArray = npt.NDArray[np.float64]
ComplexArray = npt.NDArray[np.complex128]

class Scenario:
    """A scenario (TOML, units in the keys), parsed and validated as the command line does: a bad key
    or value raises :class:`ScenarioError` with the command line's message and the key, value and
    allowed range as attributes."""

    @staticmethod
    def load(path: PathLike) -> "Scenario":
        """Read, parse and validate a scenario file."""
    @staticmethod
    def from_toml(text: str, name: str = "scenario") -> "Scenario":
        """Parse and validate TOML text; ``name`` is used in messages and output file names."""
    @staticmethod
    def from_dict(sections: Dict[str, Any], name: str = "scenario") -> "Scenario":
        """Build a scenario from a dict of its sections as the file writes them, e.g.
        ``{"kind": "nominal", "system": {"m1_kg": 20.0, "m2_kg": 10.0, "rho_kg_per_km": 0.2}, ...}``;
        the same validation and errors as a file."""
    def with_values(self, changes: Dict[str, Any]) -> "Scenario":
        """A copy with values changed by dotted key, validated again:
        ``sc.with_values({"chain.segment_km": 10.0, "monte_carlo.runs": 20})``."""
    def to_dict(self) -> Dict[str, Any]:
        """The sections as written (defaults not filled in)."""
    @property
    def name(self) -> str:
        """The name (file stem); output files are named after it."""
    @property
    def path(self) -> str:
        """The path as given (or the name of a scenario from a string or a dict)."""
    @property
    def kind(self) -> str:
        """``"nominal"``, ``"chain"`` or ``"ve_curves"``."""
    @property
    def title(self) -> str:
        """The title."""
    @property
    def toml(self) -> str:
        """The TOML text (the file's text when read from a file: the campaign hash of the shards)."""

def load(path: PathLike) -> Scenario:
    """Read, parse and validate a scenario file (the same as ``Scenario.load``)."""

class Table:
    """A table of results: the command line's CSV, with its columns as numpy arrays.

    ``columns`` are the CSV header's names, units in the names (``t_s``, ``L_m``, ``V_m_per_s``, ...);
    ``data`` is a read-only float64 array of shape (rows, columns), NaN in the text columns and in empty
    cells; ``table["L_m"]`` is one column (a read-only view; a list of str for a text column such as
    ``mode``). The numbers are parsed from the CSV text itself: they are exactly what the command line
    prints (``{:.12e}``, 13 significant digits, in the runs; ``{:.9e}`` in the studies), and
    ``numpy.loadtxt`` of its file gives the same array bit for bit (they are the printed numbers, not
    the unrounded doubles of the computation). ``to_csv()`` is that text, byte for byte."""

    @property
    def columns(self) -> List[str]:
        """The column names with units, exactly the CSV header."""
    @property
    def data(self) -> FloatArray:
        """All values, shape (rows, columns), read-only; NaN in the text columns."""
    @property
    def text_columns(self) -> List[str]:
        """The names of the text columns (``mode``, ``error``, ...)."""
    @property
    def comment(self) -> Optional[str]:
        """The CSV's comment line(s) before the header (e.g. the axes of the positions)."""
    @property
    def shape(self) -> Tuple[int, int]:
        """(rows, columns)."""
    def to_csv(self) -> str:
        """The CSV text, byte for byte what the command line writes."""
    def keys(self) -> List[str]:
        """The column names."""
    def to_dict(self) -> Dict[str, Union[FloatArray, List[str]]]:
        """name -> column (float64 array, or list of str for a text column)."""
    def to_pandas(self) -> Any:
        """A pandas DataFrame of the columns (needs pandas)."""
    def __getitem__(self, name: str) -> Union[FloatArray, List[str]]:
        """One column by its CSV name; KeyError (listing the columns) for an unknown name."""
    def __contains__(self, name: str) -> bool: ...
    def __len__(self) -> int:
        """The number of rows."""

def read_csv(path: PathLike) -> Table:
    """Read a CSV file written by the command line (or by a result's ``write``) as a Table."""

class NominalResult:
    """A nominal run: the law's program and its comparison run (``tether-deploy run``)."""

    @property
    def series(self) -> Table:
        """The time series (``<name>.csv``): t_s, L_m, V_m_per_s, theta_deg, theta_dot_deg_per_s,
        beta_deg, beta_dot_deg_per_s, F_n_N, mode, x1_m, y1_m, z1_m, x2_m, y2_m, z2_m (the end bodies
        relative to the centre of mass in orbital axes: x radial up, y along-track, z orbit normal),
        work_J."""
    @property
    def events(self) -> Table:
        """The law's switch events (``<name>_events.csv``): t_s, from, to, L_m, V_m_per_s."""
    @property
    def comparison(self) -> Optional[Table]:
        """The comparison run's series (``<name>_comparison.csv``, e.g. the weightless tether), or None."""
    @property
    def summary(self) -> Dict[str, Any]:
        """The summary (``<name>_summary.json``): end state, switches, extremes, rate limits (25), steps,
        quantities."""
    @property
    def quantities(self) -> Dict[str, float]:
        """Our value of each quantity the paper reports (the summary's ``quantities``)."""
    def write(self, out: Optional[PathLike] = None) -> List[str]:
        """Write the files of ``tether-deploy run`` (byte for byte) into ``out`` (default
        ``out/<name>``), all or none; the paths written."""

class ChainResult:
    """A chain run: the distributed model following the nominal program with the feedback (23)."""

    @property
    def series(self) -> Table:
        """The time series (``<name>_chain.csv``): t_s, n_points, l_m, V_l_m_per_s, L_nominal_m,
        V_nominal_m_per_s, dL_m, dV_m_per_s, T0_N, mode, x21_m, y21_m, z21_m (body 2 relative to body 1,
        orbital axes of the centre of mass), x21_nominal_m, y21_nominal_m, z21_nominal_m,
        cm_altitude_deviation_m, energy_J, work_brake_J, work_rest_J, insertions_energy_J,
        balance_residual_J."""
    @property
    def insertions(self) -> Table:
        """The insertion log (``<name>_insertions.csv``)."""
    @property
    def points(self) -> Table:
        """All points relative to body 1 at the decimated output times (``<name>_points.csv``): t_s,
        point, x_m, y_m, z_m."""
    @property
    def summary(self) -> Dict[str, Any]:
        """The summary (``<name>_chain_summary.json``): points_final, insertions, mechanism_switches,
        steps, errors."""
    @property
    def errors(self) -> Dict[str, float]:
        """The paper's error measures against the nominal program: final_length_error_m,
        final_rate_error_m_per_s, max_length_error_m, max_rate_error_m_per_s, end_body_offset_m,
        max_cm_altitude_deviation_m, energy_balance_residual_j."""
    @property
    def swing(self) -> Dict[str, float]:
        """The libration amplitudes at the end: in_plane_deg, out_of_plane_deg."""
    def write(self, out: Optional[PathLike] = None) -> List[str]:
        """Write the files of ``tether-deploy run`` (byte for byte) into ``out`` (default
        ``out/<name>``); the paths written."""

def run(
    scenario: ScenarioLike, progress: Optional[TimeProgress] = None
) -> Union[NominalResult, ChainResult, Dict[str, Tuple[FloatArray, FloatArray]]]:
    """Run a scenario of any kind, as ``tether-deploy run``: a NominalResult, a ChainResult, or for a
    ``ve_curves`` scenario the curves (see :func:`ve_curves`). ``progress`` is used by chain runs."""

def run_nominal(scenario: ScenarioLike) -> NominalResult:
    """Run the nominal program of a scenario (nominal or chain) and its comparison run."""

def run_chain(
    scenario: ScenarioLike,
    progress: Optional[TimeProgress] = None,
    ideal_separation: bool = False,
) -> ChainResult:
    """Run a chain scenario; with ``ideal_separation`` the separation has no direction error (the
    paper's 'ideal separation' run). ``progress(t, t_end)`` in simulated seconds."""

def ve_curves(scenario: ScenarioLike) -> Dict[str, Tuple[FloatArray, FloatArray]]:
    """The v_e curves of Fig. 3 (a ``ve_curves`` scenario): label -> (L_km, v_e / m2), the unrounded
    doubles (the command line's ``ve_fig3.csv`` prints them with ``{:.12e}``)."""

# --- design tools --------------------------------------------------------------------------------

def a_star(
    scenario: ScenarioLike, ve: str = "variable", equilibrium: str = "theta_zero"
) -> float:
    """The critical gain a* of law (24) (with b = 0 all eigenvalues are imaginary for a > a*).
    ``ve``: ``"variable"`` (v_e(L) as (24) is printed) or ``"frozen_at_end"`` (v_e(L_end));
    ``equilibrium``: ``"theta_zero"`` or ``"theta_pi"``. DesignError if not bracketed."""

def b_star(
    scenario: ScenarioLike,
    a: Optional[float] = None,
    ve: str = "variable",
    equilibrium: str = "theta_zero",
) -> float:
    """The critical gain b*(a) of law (24) (for b > b* two eigenvalues are real and negative); ``a``
    defaults to the scenario's."""

def eigenvalues(
    scenario: ScenarioLike,
    a: Optional[float] = None,
    b: Optional[float] = None,
    ve: str = "variable",
    equilibrium: str = "theta_zero",
) -> ComplexArray:
    """The six eigenvalues / Omega of the closed loop (20)-(22) + (24) linearised at the end state,
    sorted by real then imaginary part; (a, b) default to the scenario's."""

def stability_map(
    scenario: ScenarioLike, ve: str = "variable", a_max: Optional[float] = None, n: int = 60
) -> Dict[str, Any]:
    """The stability map at theta = 0: ``{"a_star": float, "a": array, "b_star": array}`` with b*(a)
    on ``n`` points of (a*, a_max] (default a_max = max(3 a, 12), as ``tether-deploy stability``)."""

def stability(scenario: ScenarioLike) -> Dict[str, Any]:
    """Everything ``tether-deploy stability`` prints for a law (24) scenario: ``{"a", "b",
    "variable": {...}, "frozen_at_end": {...}}`` where each reading of v_e has ``a_star``, ``b_star``
    (None with ``b_star_error`` when not bracketed), ``eigenvalues`` and
    ``planar_asymptotically_stable`` per equilibrium (``theta_zero``, ``theta_pi``), and ``map``."""

def relay_bvp(
    scenario: ScenarioLike,
    given: str = "f_max",
    value: Optional[float] = None,
    family: bool = True,
) -> Dict[str, Any]:
    """The relay boundary-value problem of a relay27 scenario (``tether-deploy relay-bvp``): given
    F_min and one of F_max (``given="f_max"``), t_n (``"t_n"``) or the end time (``"end_time"``,
    ``value`` required) -- ``value`` defaults to the scenario's F_max_N or t_n_s -- find the others so
    that V = 0 exactly at L_end. Returns F_min_N, F_max_N, t_n_s, t_end_s, L_end_m, V_end_m_per_s,
    stopped, stalled, evaluations, min_feasible_F_max_N (or None) and, with ``family``, the family of
    solutions as a Table (``relay_family.csv``: F_max_N, t_n_s, t_end_s). DesignError when no relay law
    reaches L_end (the message gives the nearest reachable end state)."""

def relay_end_state(scenario: ScenarioLike, f_max: float, t_n: float) -> Dict[str, Any]:
    """The end state of one relay program (V = 0 or t_max) with ``f_max`` (N) and ``t_n`` (s)."""

def tune(
    scenario: ScenarioLike,
    grid: int = 25,
    with_v0: bool = False,
    v0_bounds: Optional[Tuple[float, float]] = None,
) -> Dict[str, Any]:
    """The constrained choice of (a, b) (and V0 with ``with_v0``) of law (24) under the scenario's
    limits (25)-(26), by the search of ``tether-deploy tune`` (the ``grid`` x ``grid`` brute-force grid
    and the scenario's point start a multistart Nelder-Mead). Returns ``optimum``, ``scenario_point``
    and ``grid_best`` (each as ``tune.json`` writes a point: a, b, V0_m_per_s, criterion, end_time_s,
    end, feasible, margins), ``criterion``, ``variables``, ``bounds``, ``evaluations``, ``period_s``
    and ``grid`` (a Table, ``tune.csv``). DesignError when no point is feasible."""

def evaluate_gains(
    scenario: ScenarioLike, a: float, b: float, v0: Optional[float] = None
) -> Dict[str, Any]:
    """One point of the tuning problem: the criterion and the margins of the limits (25)-(26)."""

# --- studies of the chain model --------------------------------------------------------------------

def convergence(
    scenario: ScenarioLike,
    segments_km: Sequence[float] = (3.0, 2.0, 1.0, 0.5, 0.25),
    ideal_separation: bool = False,
    method: Optional[str] = None,
    verlet_fraction: Optional[float] = None,
    progress: Optional[RunProgress] = None,
) -> Dict[str, Any]:
    """Convergence of a chain scenario in the segment length (one case of ``tether-deploy
    converge``): ``outcomes`` (a Table, one row per segment length, coarsest first: segment_m and the
    measures), ``segments_m``, ``fits`` (measure -> rate, limit, finest_error: Richardson from the three
    finest, which must form a geometric sequence) and ``wall_s``. ``method``: tsit45, esdirk34,
    tr_bdf2, bdf or verlet (with ``verlet_fraction``), replacing the scenario's."""

def sweep(
    scenario: ScenarioLike,
    param: str,
    values: Optional[Sequence[float]] = None,
    start: Optional[float] = None,
    stop: Optional[float] = None,
    n: int = 9,
    method: Optional[str] = None,
    verlet_fraction: Optional[float] = None,
    progress: Optional[RunProgress] = None,
) -> Table:
    """A sweep of one parameter of a chain scenario (``tether-deploy sweep``): ``param`` is ``"m-i"``
    (kg), ``"v0"`` (m/s), ``"d-theta"`` or ``"d-beta"`` (deg); the values are ``values`` or ``n``
    values from ``start`` to ``stop`` (--from, --to, --n). Every sweep but d-theta is made about the
    ideal in-plane direction, as on the command line. One row per value (the ``*_sweep_*.csv``)."""

class MonteCarloResult:
    """A Monte Carlo of the separation errors (``tether-deploy monte-carlo``)."""

    @property
    def runs(self) -> Table:
        """One row per run (``<name>_monte_carlo.csv``): run, V0_m_per_s, d_theta_deg, d_beta_deg,
        final_length_error_m, final_rate_error_m_per_s, max_length_error_m, swing_in_plane_deg,
        swing_out_of_plane_deg, end_body_offset_m, error (text: empty, or why the run failed)."""
    @property
    def summary(self) -> Dict[str, Any]:
        """The percentiles (p5, p50, p95, max) of the three reported quantities, runs, failed_runs
        (``<name>_monte_carlo.json``)."""
    @property
    def failures(self) -> int:
        """The number of failed runs (kept, with their error, never dropped)."""
    @property
    def seed(self) -> int:
        """The seed."""
    @property
    def wall_s(self) -> float:
        """Wall-clock time of the study, s."""
    def write(self, out: Optional[PathLike] = None) -> List[str]:
        """Write the CSV, JSON and PNG of ``tether-deploy monte-carlo`` (byte for byte) into ``out``
        (default ``out/<name>``); the paths written."""

def monte_carlo(
    scenario: ScenarioLike,
    runs: Optional[int] = None,
    seed: Optional[int] = None,
    method: Optional[str] = None,
    verlet_fraction: Optional[float] = None,
    progress: Optional[RunProgress] = None,
) -> MonteCarloResult:
    """The Monte Carlo of a chain scenario with a ``[monte_carlo]`` section; ``runs`` and ``seed``
    override the scenario's. Run i draws from stream i of the seeded generator: the same results as
    the command line, on any number of threads."""

def monte_carlo_shard(
    scenario: ScenarioLike,
    k: int,
    n: int,
    out: Optional[PathLike] = None,
    runs: Optional[int] = None,
    seed: Optional[int] = None,
    method: Optional[str] = None,
    verlet_fraction: Optional[float] = None,
    progress: Optional[RunProgress] = None,
) -> str:
    """Shard ``k`` of ``n`` of the Monte Carlo campaign (``monte-carlo --shard K/N``): writes the shard
    file for :func:`merge` into ``out`` (default ``out/<name>``), or keeps a complete one of the same
    campaign; returns the command line's message."""

def merge(dirs: Sequence[PathLike], out: Optional[PathLike] = None) -> str:
    """Merge the shard files in ``dirs`` (``tether-deploy merge``): checks one campaign covering its
    runs exactly once, writes the single-run CSV, JSON and PNG into ``out`` (default: the first
    folder); returns the command line's message. TetherError when the shards do not fit."""

def code_version() -> str:
    """The code version written into shard files: crate version and git commit."""
