"""Errors that reach the user. A user's mistake is never a traceback.

``InputError`` carries every problem of an input at once, each with its place
(``"Transmission!E7"``), what was found and what was expected. ``ModelError`` is a
physical impossibility discovered while solving (a linkage that cannot assemble, a dead
point demanded at the output), naming the block and the time.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass


@dataclass(frozen=True)
class Problem:
    """One validation problem.

    Attributes
    ----------
    place : str
        Sheet and cell (``"Motion!C4"``), or sheet alone, or file.
    found : str
        What the input holds there (plain text, never evaluated).
    expected : str
        What would be valid.
    message : str
        One readable sentence.
    """

    place: str
    found: str
    expected: str
    message: str = ""

    def as_json(self) -> dict[str, str]:
        return asdict(self)

    def __str__(self) -> str:
        text = f"{self.place}: found {self.found!s}; expected {self.expected}"
        return f"{text} ({self.message})" if self.message else text


class ServosizeError(Exception):
    """Base of the engine's own errors."""


class InputError(ServosizeError):
    """One or more problems in an input file; ``problems`` lists them all."""

    def __init__(self, problems: list[Problem] | tuple[Problem, ...]):
        self.problems = tuple(problems)
        super().__init__("\n".join(str(p) for p in self.problems) or "invalid input")


class ModelError(ServosizeError):
    """A physically impossible configuration found while solving an axis.

    Parameters
    ----------
    message : str
        What went wrong.
    place : str
        The block (``"Transmission block 2 (four_bar)"``) or other model element.
    t_s : float or None
        Cycle time at which it happens. [s]
    """

    def __init__(self, message: str, place: str = "", t_s: float | None = None):
        self.place = place
        self.t_s = t_s
        where = f"{place}: " if place else ""
        when = f" at t = {t_s:.6g} s" if t_s is not None else ""
        super().__init__(f"{where}{message}{when}")


class SolverError(ServosizeError):
    """An NLP solve that did not terminate optimally (reported per motor, never silent)."""
