"""Shared test fixtures, and the order in which pytest-xdist hands the test files to its workers."""

from __future__ import annotations

import os
from collections import Counter

import numpy as np
import pytest

from servosize.mechanics.gearbox_load import GearboxLoad
from servosize.numerics import cycle_times


def inertia_cycloidal_load(J_L: float, stroke_rad: float, t_rise: float, t_c: float, samples: int) -> GearboxLoad:
    """A pure inertia J_L behind a cycloidal rise of ``stroke_rad`` in ``t_rise`` then a dwell.

    Analytic cycloidal law: s(u) = u - sin(2 pi u)/(2 pi), u = t/t_rise (a standard cam law,
    e.g. Norton, Cam Design and Manufacturing Handbook, ch. 3). Rises and returns are
    not needed for the moments, but the cycle must be periodic in speed and acceleration,
    which the cycloid is (zero velocity and acceleration at both ends).
    """
    t = cycle_times(t_c, samples)
    u = np.clip(t / t_rise, 0.0, 1.0)
    inside = t < t_rise
    h = stroke_rad
    theta = h * (u - np.sin(2 * np.pi * u) / (2 * np.pi))
    omega = np.where(inside, h / t_rise * (1 - np.cos(2 * np.pi * u)), 0.0)
    omega_dot = np.where(inside, h / t_rise**2 * 2 * np.pi * np.sin(2 * np.pi * u), 0.0)
    return GearboxLoad(t_s=t, cycle_time_s=t_c, theta_l=theta, omega_l=omega, omega_dot_l=omega_dot, A=J_L * omega_dot)


@pytest.fixture
def make_inertia_load():
    """Factory fixture for ``inertia_cycloidal_load``."""
    return inertia_cycloidal_load


# --------------------------------------------------------------------------- xdist: longest files first (issue 17)
LONGEST_FIRST = (  # measured with --durations (bench/RESULTS.md, issue 17), longest first
    "test_end_to_end_print.py",  # the LibreOffice prints of every example, servosize demo
    "test_end_to_end.py",  # every example through the CLI (shared with the file above), corpus, LibreOffice
    "test_discrete_fast.py",  # every example and objective against Ipopt
    "test_batch_kill9.py",  # 20 kills of a batch driver: mostly waiting, so it overlaps the other worker
    "test_batch_e2e.py",
    "test_results_writer.py",
    "test_motion_opt.py",
    "test_import_graph.py",
    "test_batch.py",
    "test_forward_inverse_examples.py",
    "test_selection_checks.py",
    "test_batch_faults.py",
    "test_report.py",
    "test_machine_outputs.py",
    "test_report_pdf.py",
    "test_report_figure_reuse.py",
    "test_batch_dask.py",
)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Under pytest-xdist (``--dist loadfile --no-loadscope-reorder``, pyproject.toml): the files of
    ``LONGEST_FIRST`` first, in that order, then the others by number of tests as xdist orders them by
    default. A worker takes the next file when it is nearly done, so the long files no longer come last
    (longest-processing-time-first scheduling); each file's tests keep their order. Every worker sorts
    the same collection the same way (xdist checks that the collections agree). Without xdist: unchanged."""
    if os.environ.get("PYTEST_XDIST_WORKER") is None:
        return
    files = [item.path.name for item in items]
    count = Counter(files)
    first = {name: i for i, name in enumerate(LONGEST_FIRST)}
    order = {name: i for i, name in enumerate(dict.fromkeys(files))}

    def key(pair: tuple[int, pytest.Item]) -> tuple[int, int, int, int]:
        i, item = pair
        name = item.path.name
        return (first.get(name, len(first)), -count[name], order[name], i)

    items[:] = [item for _, item in sorted(enumerate(items), key=key)]
