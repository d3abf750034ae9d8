"""Sampled motion of an axis (engine/servosize/motion/profile.py)."""

from __future__ import annotations

import numpy as np
import pytest

from servosize.motion.profile import motion_at, sample_motion
from servosize.numerics import cycle_times
from servosize.spec import AxisSpec, MotionPoints, Segment


def _axis(**kw):
    return AxisSpec(name="A", cycle_time_s=kw.pop("t_c", 0.4), **kw)


def test_segments_sampled_on_cycle_grid():
    segs = (Segment("cycloidal", 0.1, 1.0), Segment("dwell", 0.1, 0.0), Segment("poly345", 0.2, -1.0))
    m = sample_motion(_axis(segments=segs), 400)
    assert np.array_equal(m.t_s, cycle_times(0.4, 400))  # numerics convention, end point excluded
    # cycloidal rise of 1 in 0.1 s: v = h/T (1 - cos 2 pi u), analytic; tol 1e-12
    t = m.t_s[m.t_s < 0.1]
    u = t / 0.1
    assert m.p[: t.size] == pytest.approx(u - np.sin(2 * np.pi * u) / (2 * np.pi), abs=1e-12)
    assert m.v[: t.size] == pytest.approx(10.0 * (1 - np.cos(2 * np.pi * u)), abs=1e-9)
    assert m.a[: t.size] == pytest.approx(100.0 * 2 * np.pi * np.sin(2 * np.pi * u), abs=1e-7)
    # dwell holds the end position of the rise, the return ends at 0 (closed cycle)
    dwell = (m.t_s >= 0.1) & (m.t_s < 0.2)
    assert m.p[dwell] == pytest.approx(1.0, abs=1e-12) and not np.any(m.v[dwell])
    end = motion_at(_axis(segments=segs), np.array([0.4 - 1e-9])).p[0]
    assert end == pytest.approx(0.0, abs=1e-9)


def test_net_stroke_repeats_per_cycle():
    # An index table: +pi/2 per cycle; the next cycle starts where the last ended.
    segs = (Segment("modified_sine", 0.3, np.pi / 2), Segment("dwell", 0.1, 0.0))
    ax = _axis(segments=segs)
    a = motion_at(ax, np.array([0.05, 0.45]))
    assert a.p[1] - a.p[0] == pytest.approx(np.pi / 2, abs=1e-12)
    assert a.v[1] == pytest.approx(a.v[0], abs=1e-9)


def test_motion_points_periodic_spline_with_net_stroke():
    # p = 2 pi t/t_c + 0.3 sin(2 pi t/t_c): a crank turning once with a ripple; periodic cubic spline of
    # p - stroke t/t_c; spline error O(h^4): 64 points give < 1e-5 on p, v, a relative to their scale.
    t_c = 0.5
    w = 2 * np.pi / t_c
    tp = cycle_times(t_c, 64)
    pts = MotionPoints(t_s=tp, p=w * tp + 0.3 * np.sin(w * tp), net_stroke=2 * np.pi)
    m = sample_motion(_axis(t_c=t_c, motion_points=pts), 500)
    t = m.t_s
    assert m.p == pytest.approx(w * t + 0.3 * np.sin(w * t), abs=2e-5)
    assert m.v == pytest.approx(w + 0.3 * w * np.cos(w * t), abs=1e-4 * w)
    assert m.a == pytest.approx(-0.3 * w**2 * np.sin(w * t), abs=3e-3 * 0.3 * w**2)


def test_motion_points_given_velocity_is_used():
    t_c = 1.0
    tp = cycle_times(t_c, 32)
    w = 2 * np.pi
    pts = MotionPoints(t_s=tp, p=np.sin(w * tp), v=w * np.cos(w * tp))
    m = motion_at(_axis(t_c=t_c, motion_points=pts), tp)
    assert m.v == pytest.approx(w * np.cos(w * tp), abs=1e-12)  # interpolating spline hits the samples
