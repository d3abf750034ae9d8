"""External action on the end-effector (engine/servosize/mechanics/loads.py; intake spec, sheet Load)."""

from __future__ import annotations

import numpy as np
import pytest

from servosize.mechanics.loads import external_load
from servosize.spec import AxisSpec, LoadPoints, LoadTerm, Segment

T_C = 1.0
SEG = (Segment("cycloidal", 1.0, 1.0),)


def _axis(loads=(), points=None):
    return AxisSpec(name="A", cycle_time_s=T_C, segments=SEG, loads=tuple(loads), load_points=points)


def test_kinds_follow_the_table():
    # Intake spec, sheet Load: constant = Value, viscous = -Value v, coulomb = -Value sign v,
    # quadratic = -Value v |v|; exact arithmetic, tol 1e-15.
    t = np.array([0.1, 0.2, 0.3])
    v = np.array([-2.0, 0.0, 3.0])
    p = np.zeros(3)
    assert external_load(_axis([LoadTerm("constant", -5.0)]), t, p, v) == pytest.approx([-5, -5, -5])
    assert external_load(_axis([LoadTerm("viscous", 2.0)]), t, p, v) == pytest.approx([4, 0, -6])
    assert external_load(_axis([LoadTerm("coulomb", 7.0)]), t, p, v) == pytest.approx([7, 0, -7])
    assert external_load(_axis([LoadTerm("quadratic", 0.5)]), t, p, v) == pytest.approx([2, 0, -4.5])


def test_windows_and_rows_add():
    # From/To limit a row to [From, To); a window with From > To wraps round the cycle end; rows add.
    t = np.array([0.05, 0.25, 0.5, 0.75, 0.95])
    rows = [LoadTerm("constant", 1.0, 0.2, 0.6), LoadTerm("constant", 10.0, 0.9, 0.1), LoadTerm("constant", 100.0)]
    c = external_load(_axis(rows), t, np.zeros(5), np.zeros(5))
    assert c == pytest.approx([110, 101, 101, 100, 110])


def test_load_points_interpolated_periodically():
    # Linear interpolation over one periodic cycle: between t = 0.75 (C = 4) and t = 1 + 0 (C = 0) the value at
    # t = 0.875 is 2; at t = 1.25 (next cycle) it repeats t = 0.25.
    pts = LoadPoints(t_s=np.array([0.0, 0.25, 0.5, 0.75]), c_p=np.array([0.0, 8.0, 0.0, 4.0]))
    c = external_load(_axis(points=pts), np.array([0.125, 0.875, 1.25]), np.zeros(3), np.zeros(3))
    assert c == pytest.approx([4.0, 2.0, 8.0])
