"""The exceptions of tether_deploy.

    TetherError                      every error of the package
    +-- InputError (ValueError)      a value outside its allowed range: .key, .value, .allowed
    |   +-- ScenarioError            a scenario that cannot be read, parsed or validated: + .path, .kind
    +-- RunError (RuntimeError)      a run (or one run of a study) failed: the solver, the program
    +-- DesignError (RuntimeError)   a design tool found no answer (no critical gain bracketed, no relay
                                     solution, no feasible tuning)

The message (``str(e)``) is the command line's, without its ``error: `` prefix.
"""

from typing import Optional


class TetherError(Exception):
    """Every error raised by tether_deploy."""


class InputError(TetherError, ValueError):
    """A value outside its allowed range (a scenario key, a study setting or an argument).

    Attributes:
        key: the key or setting as the user wrote it (``"system.m1_kg"``, ``"segment"``), or None.
        value: the rejected value (float) when it is a number, else None.
        allowed: the allowed range in words, or None.
    """

    def __init__(
        self,
        message: str,
        key: Optional[str] = None,
        value: Optional[float] = None,
        allowed: Optional[str] = None,
    ) -> None:
        super().__init__(message)
        self.key = key
        self.value = value
        self.allowed = allowed


class ScenarioError(InputError):
    """A scenario that cannot be read, parsed or validated; the message is the command line's.

    Attributes (besides those of InputError):
        path: the scenario's path (or the name given to a scenario from a string or a dict).
        kind: ``"read"`` (the file cannot be read or is not UTF-8), ``"parse"`` (TOML syntax, an unknown
            key, a missing key or section, a wrong type or name: ``key`` is the key path as written, e.g.
            ``"chain.method"`` or ``"system.m3_kg"``, when the message names one; in a section chosen by
            its ``kind``, such as ``[law]``, the parser names the section only: ``"law"``) or ``"value"`` (a value
            out of range: ``key``, ``value`` (in the key's unit as written) and ``allowed`` are set).
    """

    def __init__(
        self,
        message: str,
        key: Optional[str] = None,
        value: Optional[float] = None,
        allowed: Optional[str] = None,
        path: Optional[str] = None,
        kind: Optional[str] = None,
    ) -> None:
        super().__init__(message, key, value, allowed)
        self.path = path
        self.kind = kind


class RunError(TetherError, RuntimeError):
    """A run failed (its nominal program or its chain simulation); the message names the keys of the
    scenario most likely at fault, as the command line does.

    Attributes:
        variant: for a run of a study, the variant that failed (e.g. ``"segment = 1000 m"``), else None.
    """

    def __init__(self, message: str, variant: Optional[str] = None) -> None:
        super().__init__(message)
        self.variant = variant


class DesignError(TetherError, RuntimeError):
    """A design tool found no answer: no critical gain in its search interval, no relay law reaching
    L_end, no feasible point of the tuning."""


__all__ = ["TetherError", "InputError", "ScenarioError", "RunError", "DesignError"]
