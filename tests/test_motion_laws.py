"""Normalised motion laws (engine/servosize/motion/laws.py)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from servosize.motion.laws import normalised_law, peak_coefficients
from servosize.spec import LAWS

MOVING = [law for law in LAWS if law != "dwell"]
# Laws whose acceleration is zero at both ends (harmonic and trapezoidal start with a jump).
ZERO_END_ACCEL = ["cycloidal", "poly345", "poly4567", "modified_trapezoid", "modified_sine"]
# Breakpoints where a piecewise law changes formula (quad integrates piece by piece).
BREAKS = [k / 8 for k in range(1, 8)] + [1 / 3, 2 / 3]


def _value(law, u, order):
    return float(normalised_law(law, np.array([u]))[order][0])


@pytest.mark.parametrize("law", MOVING)
def test_end_conditions(law):
    # Rest-to-rest normalisation s(0) = 0, s(1) = 1, v(0) = v(1) = 0 (intake spec, sheet Motion); tol 1e-12.
    s, ds, _, _ = normalised_law(law, np.array([0.0, 1.0]))
    assert s == pytest.approx([0.0, 1.0], abs=1e-12)
    assert ds == pytest.approx([0.0, 0.0], abs=1e-12)


@pytest.mark.parametrize("law", ZERO_END_ACCEL)
def test_zero_end_acceleration(law):
    # These laws also start and end with zero acceleration (Norton 2009, ch. 3); tol 1e-12.
    _, _, d2s, _ = normalised_law(law, np.array([0.0, 1.0]))
    assert d2s == pytest.approx([0.0, 0.0], abs=1e-12)


def test_dwell_has_no_motion():
    s, ds, d2s, d3s = normalised_law("dwell", np.linspace(0, 1, 11))
    assert not np.any(s) and not np.any(ds) and not np.any(d2s) and not np.any(d3s)


CASES = [(law, order) for law in MOVING for order in (0, 1, 2) if not (law == "trapezoidal" and order == 2)]


@pytest.mark.parametrize(("law", "order"), CASES)
def test_derivatives_consistent_with_integrals(law, order):
    # Fundamental theorem of calculus: d^k s(u) - d^k s(0) = int_0^u d^{k+1} s; adaptive quadrature split at
    # the law's breakpoints, tol 1e-9 of the integrand's scale. (The trapezoidal law's jerk is a train of
    # Dirac impulses, returned as zero, so its order-2 case is not listed.)
    scale = max(1.0, float(np.max(np.abs(normalised_law(law, np.linspace(0, 1, 801))[order + 1]))))
    for u in (0.3, 0.55, 1.0):
        pts = [b for b in BREAKS if b < u]
        integral, _ = quad(
            lambda x: _value(law, x, order + 1),
            0.0,
            u,
            points=pts or None,
            epsabs=1e-11 * scale,
            epsrel=1e-11,
            limit=200,
        )
        assert _value(law, u, order) - _value(law, 0.0, order) == pytest.approx(integral, abs=1e-9 * scale)


@pytest.mark.parametrize(
    ("law", "c_v", "c_a"),
    [
        # Norton, Cam Design and Manufacturing Handbook (2009), table of peak factors; exact values:
        ("cycloidal", 2.0, 2 * np.pi),  # C_v = 2, C_a = 2 pi
        ("harmonic", np.pi / 2, np.pi**2 / 2),  # C_v = pi/2, C_a = pi^2/2 = 4.935
        ("poly345", 1.875, 10 / np.sqrt(3)),  # C_v = 15/8, C_a = 10/sqrt(3) = 5.7735
        ("poly4567", 2.1875, 84 * np.sqrt(5) / 25),  # C_v = 35/16, C_a = 7.5132 (Biagiotti & Melchiorri 2008, ch. 3)
        ("modified_trapezoid", 2.0, 2 / (0.25 + 1 / (2 * np.pi))),  # C_v = 2.000, C_a = 4.888 (Norton)
        ("modified_sine", 1.7596, 5.5280),  # Norton: C_v = 1.760, C_a = 5.528
        ("trapezoidal", 1.5, 4.5),  # trapezoidal velocity in thirds: C_v = 3/2, C_a = 9/2
    ],
)
def test_peak_coefficients(law, c_v, c_a):
    # Sampled on 20001 points; tol 1e-4 relative (published coefficients have 4 digits).
    v_peak, a_peak = peak_coefficients(law)
    assert v_peak == pytest.approx(c_v, rel=1e-4)
    assert a_peak == pytest.approx(c_a, rel=1e-4)


def test_published_rounded_values():
    # Rounded values quoted in the literature (Norton 2009): mod. trapezoid 4.888, mod. sine 5.528; tol 5e-4.
    assert peak_coefficients("modified_trapezoid")[1] == pytest.approx(4.888, abs=5e-4)
    assert peak_coefficients("modified_sine")[1] == pytest.approx(5.528, abs=5e-4)
    assert peak_coefficients("harmonic")[1] == pytest.approx(4.935, abs=5e-4)


def test_unknown_law_is_rejected():
    with pytest.raises(ValueError, match="unknown motion law"):
        normalised_law("parabolic", 0.5)
