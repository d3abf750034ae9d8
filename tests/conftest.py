"""Shared test fixtures."""

from __future__ import annotations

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
