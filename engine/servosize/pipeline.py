"""Orchestration: one validated project in, one ProjectOutcome out; one workbook to files.

Picks models and passes data, nothing more (pvlib ``ModelChain``). Work in progress:
the functions below are being written; their signatures are the contract for ``batch``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

RunStatus = Literal["ok", "infeasible", "invalid", "error"]


@dataclass(frozen=True)
class RunReport:
    """What ``run_workbook`` did.

    Attributes
    ----------
    workbook : str
        File name of the intake workbook.
    status : RunStatus
        ``ok`` (every axis sized), ``infeasible`` (some axis has no feasible pair),
        ``invalid`` (validation errors; only NAME.errors.json written), ``error``
        (internal or solver failure).
    exit_code : int
        0 for ok and infeasible, 2 for invalid, 1 for error (shared/spec/results.md).
    outputs : list of str
        Paths of the files written.
    messages : list of str
        Human-readable messages (problems, warnings).
    seconds : float
        Wall time. [s]
    best : dict
        Per axis, the best pair and objective value (for batch summaries).
    """

    workbook: str
    status: RunStatus
    exit_code: int
    outputs: list[str] = field(default_factory=list)
    messages: list[str] = field(default_factory=list)
    seconds: float = 0.0
    best: dict[str, dict] = field(default_factory=dict)


def run_workbook(path: str | Path, out_dir: str | Path) -> RunReport:
    """Size one intake workbook and write its result files into ``out_dir``."""
    raise NotImplementedError("pipeline.run_workbook is being written")
