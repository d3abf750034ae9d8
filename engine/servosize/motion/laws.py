"""Normalised motion laws of one rest-to-rest segment.

Every law maps the normalised time u in [0, 1] to the normalised displacement s(u) with
s(0) = 0, s(1) = 1 (``dwell``: s = 0, it carries no stroke), and returns the analytic
derivatives ds/du, d2s/du2, d3s/du3. A segment of duration T and stroke h then moves as
p = h s(t/T), v = h s'/T, a = h s''/T^2, j = h s'''/T^3.

Laws and their dimensionless peak coefficients (Norton, *Cam Design and Manufacturing
Handbook*, 2nd ed., Industrial Press 2009, ch. 3 and 4, table 4-1; Biagiotti & Melchiorri,
*Trajectory Planning for Automatic Machines and Robots*, Springer 2008, ch. 3):

- ``cycloidal``: s = u - sin(2 pi u)/(2 pi); C_v = 2, C_a = 2 pi.
- ``harmonic`` (simple harmonic): s = (1 - cos(pi u))/2; C_v = pi/2, C_a = pi^2/2.
- ``poly345``: s = 10u^3 - 15u^4 + 6u^5; C_v = 1.875, C_a = 5.7735.
- ``poly4567``: s = 35u^4 - 84u^5 + 70u^6 - 20u^7; C_v = 2.1875, C_a = 7.5132.
- ``modified_trapezoid`` (Norton's): sine ramps on 1/8, constant on 1/4; C_a = 4.8881.
- ``modified_sine``: quarter sines of period 1/2 and 3/2; C_a = 5.5279.
- ``trapezoidal``: trapezoidal velocity in thirds (constant acceleration); C_v = 1.5, C_a = 4.5.
  Its jerk is a train of Dirac impulses at u = 0, 1/3, 2/3, 1, returned as zero.

The sine/constant laws are built from acceleration pieces a(x) = A [c0 + c1 sin(w x) +
c2 cos(w x)], x = u - u_start, integrated in closed form; A follows from s(1) = 1.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

from servosize.spec import LAWS, Law

__all__ = ["LAWS", "normalised_law", "peak_coefficients"]


@dataclass(frozen=True)
class _Piece:
    """a(x) = c0 + c1 sin(w x) + c2 cos(w x) on [u0, u1], x = u - u0, before scaling."""

    u0: float
    u1: float
    c0: float = 0.0
    c1: float = 0.0
    c2: float = 0.0
    w: float = 1.0

    def state(self, x, v0: float, s0: float):
        """(s, v, a, j) at x from the start state (v0, s0) of the piece (closed-form integrals)."""
        w, c0, c1, c2 = self.w, self.c0, self.c1, self.c2
        sn, cs = np.sin(w * x), np.cos(w * x)
        j = c1 * w * cs - c2 * w * sn
        a = c0 + c1 * sn + c2 * cs
        v = v0 + c0 * x + c1 * (1.0 - cs) / w + c2 * sn / w
        s = s0 + v0 * x + 0.5 * c0 * x**2 + c1 * (x / w - sn / w**2) + c2 * (1.0 - cs) / w**2
        return s, v, a, j


_TWO_PI = 2.0 * np.pi
_PIECES: dict[str, tuple[_Piece, ...]] = {
    "cycloidal": (_Piece(0.0, 1.0, c1=1.0, w=_TWO_PI),),
    "harmonic": (_Piece(0.0, 1.0, c2=1.0, w=np.pi),),
    "modified_trapezoid": (
        _Piece(0.0, 0.125, c1=1.0, w=4 * np.pi),
        _Piece(0.125, 0.375, c0=1.0),
        _Piece(0.375, 0.625, c2=1.0, w=4 * np.pi),
        _Piece(0.625, 0.875, c0=-1.0),
        _Piece(0.875, 1.0, c2=-1.0, w=4 * np.pi),
    ),
    "modified_sine": (
        _Piece(0.0, 0.125, c1=1.0, w=4 * np.pi),
        _Piece(0.125, 0.875, c2=1.0, w=4 * np.pi / 3),
        _Piece(0.875, 1.0, c2=-1.0, w=4 * np.pi),
    ),
    "trapezoidal": (
        _Piece(0.0, 1 / 3, c0=1.0),
        _Piece(1 / 3, 2 / 3),
        _Piece(2 / 3, 1.0, c0=-1.0),
    ),
}
_POLYNOMIALS: dict[str, np.polynomial.Polynomial] = {
    "poly345": np.polynomial.Polynomial([0, 0, 0, 10, -15, 6]),
    "poly4567": np.polynomial.Polynomial([0, 0, 0, 0, 35, -84, 70, -20]),
}


@cache
def _piece_starts(law: str) -> tuple[tuple[float, float], ...]:
    """Start states (v0, s0) of every piece for A = 1, and the scale A giving s(1) = 1."""
    starts = []
    v0 = s0 = 0.0
    for piece in _PIECES[law]:
        starts.append((v0, s0))
        s1, v1, _, _ = piece.state(piece.u1 - piece.u0, v0, s0)
        v0, s0 = float(v1), float(s1)
    return (*starts, (1.0 / s0, 0.0))


def normalised_law(law: Law | str, u: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Normalised displacement and its analytic derivatives.

    Parameters
    ----------
    law : Law
        One of ``spec.LAWS``.
    u : float or ndarray
        Normalised time, clipped to [0, 1].

    Returns
    -------
    s, ds, d2s, d3s : ndarray
        s(u) and its first three derivatives with respect to u.
    """
    u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    if law == "dwell":
        z = np.zeros_like(u)
        return z, z.copy(), z.copy(), z.copy()
    if law in _POLYNOMIALS:
        poly = _POLYNOMIALS[law]
        return poly(u), poly.deriv(1)(u), poly.deriv(2)(u), poly.deriv(3)(u)
    if law not in _PIECES:
        raise ValueError(f"unknown motion law {law!r}; expected one of {', '.join(LAWS)}")
    pieces = _PIECES[law]
    starts = _piece_starts(law)
    scale = starts[-1][0]
    out = [np.zeros_like(u) for _ in range(4)]
    for k, piece in enumerate(pieces):
        last = k == len(pieces) - 1
        mask = (u >= piece.u0) & ((u <= piece.u1) if last else (u < piece.u1))
        if not np.any(mask):
            continue
        v0, s0 = starts[k]
        values = piece.state(u[mask] - piece.u0, v0, s0)
        for arr, val in zip(out, values, strict=True):
            arr[mask] = scale * val
    return out[0], out[1], out[2], out[3]


def peak_coefficients(law: Law | str, points: int = 20001) -> tuple[float, float]:
    """Peak |ds/du| and |d2s/du2| of a law, sampled on ``points`` uniform u (for reports)."""
    u = np.linspace(0.0, 1.0, points)
    _, ds, d2s, _ = normalised_law(law, u)
    return float(np.max(np.abs(ds))), float(np.max(np.abs(d2s)))
