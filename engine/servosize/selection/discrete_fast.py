"""The discrete method's 1-D gear-ratio problems solved for all motors at once in numpy (issue 16).

The route ``"fast"`` of ``selection.discrete`` (``discrete_solver``; docs/results.md, "Discrete
solver"). It solves THE SAME problems as the Pyomo formulations of ``selection.pyomo_discrete``
(same objective, same bounds, same start), with the exact objective and its exact first and
second derivatives in beta, one numpy pass over every motor of the catalog per iteration:

- moment problems (RMS torque, eq. 4.9; linear-model motor energy, eq. 4.28):
  f = w b^2 + q b + s + u / b^2 with w > 0, u > 0 is strictly convex on b > 0
  (f'' = 2 w + 6 u / b^4 > 0), so the bounded minimum is the root of
  f' = 2 w b + q - 2 u / b^3 in [lo, hi] or the bound where f' does not change sign;
  Newton from the closed form (eq. 4.13, eq. 4.29), safeguarded by the bracket;
- the quadratic-model energies (secs. 4.3.2-4.3.3): the per-sample objective of
  ``pyomo_discrete.energy_template`` (grouped samples, |M| smoothed by the same delta) and its
  derivatives, with dI/d|M| = 1 / sqrt(k_t1^2 + 4 k_t2 |M|) for the current of eq. 3.20;
  bracketed from the grid start the Ipopt route uses, then safeguarded Newton on f';
- peak torque (sec. 4.3.5): F(b) = max_k |b c_k + a_k / b|. Each |b c_k + a_k / b| is
  quasi-convex on b > 0 (non-increasing, then non-decreasing: convex for c_k a_k >= 0, |.| of
  a monotone function with one zero otherwise), so F is quasi-convex and the sign of its
  one-sided slope at b (the slope of the largest sample there) says on which side the minimum
  lies: bisection in log b over [lo, hi] to machine precision, every sample, no active set.

Why a hand-written solver: no library does a vectorised, bracketed 1-D minimisation of many
independent problems with exact derivatives in one numpy pass. ``scipy.optimize.minimize_scalar``
(what issue 16 compares against) and ``brentq`` solve one problem per call with Python-level
iterations; Ipopt (the formulation's solver, kept as the route ``"ipopt"``) pays a model set-up
per load (NL write, CasADi expansion) that costs 10-50 times the solves. Agreement with the
Ipopt route (beta to 1e-8 relative, objective to 1e-10) is tested on every example workbook and
every objective (tests/test_discrete_fast.py).

Numpy only; physics free of I/O. Gear ratios dimensionless, torques [N m], energies [J].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "EnergyData",
    "FastResult",
    "energy_objective",
    "minimise_energy",
    "minimise_moments",
    "minimise_peak",
]

_RTOL = 4e-16  # stop when the Newton step or the bracket is below this, relative to beta
_MAX_ITER = 200  # Newton + bisection iterations (a pure bisection of [lo, hi] needs < 110)
_PEAK_ITER = 200  # bisections in log beta: stops earlier once the bracket is at rounding level
_SUBDIVIDE = 64  # sub-grid of a grid cell where f' does not change sign at its ends
_PEAK_PRUNE_AFTER = 16  # bisections before the samples that cannot be the largest are dropped
_PEAK_PRUNE_MIN = 64  # ... when there are more samples than this
_CHUNK = 1 << 20  # largest (problems x samples) block of the energy terms (8 MB per temporary)


@dataclass(frozen=True)
class FastResult:
    """Optima of a batch of 1-D problems.

    Attributes
    ----------
    beta : ndarray
        Optimal gear ratio per problem (nan where ``ok`` is False).
    ok : ndarray of bool
        False where the problem is outside what the route certifies (the caller then uses
        the Ipopt route for it).
    objective : ndarray
        The formulation's objective at ``beta``.
    iterations : int
        Iterations of the batch (the largest over its problems).
    termination : str
        ``"converged"``; how many optima sit on a bound is in ``on_bound``.
    on_bound : int
        Problems whose optimum is a bound of their range.
    """

    beta: np.ndarray
    ok: np.ndarray
    objective: np.ndarray
    iterations: int
    termination: str
    on_bound: int


def _newton(deriv, x, a, b) -> tuple[np.ndarray, int, np.ndarray]:
    """Safeguarded Newton on f' = 0 per problem, f'(a) < 0 < f'(b) (Numerical Recipes' rtsafe).

    Returns the roots, the iterations and which problems converged (False where f' or f'' was
    not finite or the iteration limit was reached: the caller hands those to Ipopt).

    ``deriv(x) -> (f', f'')`` for all problems at once. A Newton step that leaves the bracket or
    does not halve the step before last is replaced by bisection, so the bracket always holds a
    sign change of f' (a root, or a jump of f' where f has a kink) and the iteration converges.
    """
    x, a, b = (np.array(v, dtype=float) for v in (x, a, b))
    dx_old = b - a
    dx = dx_old.copy()
    done = ~(b > a)
    bad = np.zeros(x.shape, dtype=bool)
    it = 0
    for it in range(1, _MAX_ITER + 1):  # noqa: B007 (it is the count reported)
        g, h = deriv(x)
        bad |= ~done & ~(np.isfinite(g) & np.isfinite(h))
        done |= bad
        a = np.where(g < 0.0, x, a)
        b = np.where(g > 0.0, x, b)
        done |= g == 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            step = g / h
        done |= (h > 0.0) & (np.abs(step) <= _RTOL * x)  # the Newton step is below rounding: converged
        newton = x - step
        use = (h > 0.0) & (newton > a) & (newton < b) & (np.abs(2.0 * step) <= np.abs(dx_old))
        dx_old = np.where(done, dx_old, dx)
        mid = 0.5 * (a + b)
        x_new = np.where(use, newton, mid)
        dx = np.where(done, 0.0, np.abs(x_new - x))
        x = np.where(done, x, x_new)
        done |= (dx <= _RTOL * x) | (b - a <= 2.0 * _RTOL * x)
        if done.all():
            break
    return x, it, done & ~bad & np.isfinite(x)


# --------------------------------------------------------------------------- moment problems
def minimise_moments(
    w: np.ndarray, q: np.ndarray, s: np.ndarray, u: np.ndarray, lo: np.ndarray, hi: np.ndarray, start: np.ndarray
) -> FastResult:
    """Minimise w b^2 + q b + s + u / b^2 over [lo, hi] per problem (eqs. 4.9, 4.28).

    Parameters
    ----------
    w, q, s, u : ndarray
        Coefficients per problem (``pyomo_discrete.MomentProblem``).
    lo, hi : ndarray
        Bounds, 0 < lo <= hi.
    start : ndarray
        Newton start (the closed form: eq. 4.13, eq. 4.29), clipped into [lo, hi].

    Returns
    -------
    FastResult
        ``ok`` False where w <= 0 or u <= 0 (not certified convex).
    """
    w, q, s, u, lo, hi = (np.asarray(v, dtype=float) for v in (w, q, s, u, lo, hi))
    ok = (w > 0.0) & (u > 0.0) & np.isfinite(w + q + s + u) & (lo > 0.0) & (hi >= lo)
    w_, q_, u_ = np.where(ok, w, 1.0), np.where(ok, q, 0.0), np.where(ok, u, 1.0)
    lo_, hi_ = np.where(ok, lo, 1.0), np.where(ok, hi, 1.0)

    def deriv(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return 2.0 * w_ * x + q_ - 2.0 * u_ / x**3, 2.0 * w_ + 6.0 * u_ / x**4

    g_lo, _ = deriv(lo_)
    g_hi, _ = deriv(hi_)
    at_lo, at_hi = g_lo >= 0.0, g_hi <= 0.0
    x0 = np.where(np.isfinite(start), start, np.sqrt(lo_ * hi_))
    x0 = np.clip(x0, lo_, hi_)
    inner = ~(at_lo | at_hi)
    x, it, converged = _newton(deriv, x0, np.where(inner, lo_, x0), np.where(inner, hi_, x0))
    ok &= converged | ~inner
    beta = np.where(at_lo, lo_, np.where(at_hi, hi_, x))
    beta = np.where(ok, beta, np.nan)
    f = w * beta**2 + q * beta + s + u / beta**2
    return FastResult(beta, ok, f, it, "converged", int(np.sum(ok & ~inner)))


# --------------------------------------------------------------------------- energies
@dataclass(frozen=True)
class EnergyData:
    """The per-sample energy problems of one load for P motors (``pyomo_discrete.EnergyTemplate``).

    Samples are the grouped ones (``closed_forms.group_samples``) with their weights; motor
    data are per problem, as the template's parameters (``pyomo_discrete.ENERGY_PARAMETERS``).

    Attributes
    ----------
    omega_dot, omega, A, weight : ndarray
        Grouped samples (S,) and their weights. [rad/s^2], [rad/s], [N m], [s]
    J_m, b_m, k_t1, k_t2, alpha, i1, w2, q1, s0, delta : ndarray
        Per problem (P,), the template's parameters.
    """

    omega_dot: np.ndarray
    omega: np.ndarray
    A: np.ndarray
    weight: np.ndarray
    J_m: np.ndarray
    b_m: np.ndarray
    k_t1: np.ndarray
    k_t2: np.ndarray
    alpha: np.ndarray
    i1: np.ndarray
    w2: np.ndarray
    q1: np.ndarray
    s0: np.ndarray
    delta: np.ndarray

    def take(self, index: np.ndarray) -> EnergyData:
        """The problems ``index`` only (samples shared)."""
        per = {k: getattr(self, k)[index] for k in ("J_m", "b_m", "k_t1", "k_t2", "alpha", "i1", "w2", "q1", "s0")}
        return EnergyData(self.omega_dot, self.omega, self.A, self.weight, **per, delta=self.delta[index])


def _energy_terms(d: EnergyData, x: np.ndarray, order: int) -> tuple[np.ndarray, ...]:
    """E, E', E'' of the template objective at x (P,), as far as ``order``.

    E(b) = w2 b^2 + q1 b + s0 + sum_j wt_j I_j (alpha I_j + i1), M_j = b c_j + A_j / b with
    c_j = J_m omega_dot_j + b_m omega_j, m_j = sqrt(M_j^2 + delta^2),
    I_j = 2 m_j / (k_t1 + r_j), r_j = sqrt(k_t1^2 + 4 k_t2 m_j) (eq. 3.20), dI/dm = 1 / r_j,
    d^2I/dm^2 = -2 k_t2 / r_j^3.
    """
    P, S = x.size, d.weight.size
    if P > 1 and P * S > _CHUNK:  # bounded temporaries: (problems x samples) blocks of <= _CHUNK values
        rows = max(1, _CHUNK // max(S, 1))
        blocks = [np.arange(i, min(i + rows, P)) for i in range(0, P, rows)]
        parts = [_energy_terms(d.take(b), x[b], order) for b in blocks]
        return tuple(np.concatenate([part[k] for part in parts]) for k in range(len(parts[0])))
    xb = x[:, None]
    c = d.J_m[:, None] * d.omega_dot + d.b_m[:, None] * d.omega
    M = xb * c + d.A / xb
    delta = d.delta[:, None]
    m = np.sqrt(M * M + delta * delta)
    k1, k2 = d.k_t1[:, None], d.k_t2[:, None]
    r = np.sqrt(k1 * k1 + 4.0 * k2 * m)
    current = 2.0 * m / (k1 + r)
    alpha, i1 = d.alpha[:, None], d.i1[:, None]
    wt = d.weight
    if order == 0:
        losses = (wt * current * (alpha * current + i1)).sum(axis=1)
        return (d.w2 * x**2 + d.q1 * x + d.s0 + losses,)
    Mb = c - d.A / (xb * xb)
    mb = M / m * Mb
    dE_dI = 2.0 * alpha * current + i1
    g = 2.0 * d.w2 * x + d.q1 + (wt * dE_dI * mb / r).sum(axis=1)
    Mbb = 2.0 * d.A / (xb * xb * xb)
    mbb = Mb * Mb * (delta * delta) / (m * m * m) + M * Mbb / m
    h_terms = 2.0 * alpha * (mb / r) ** 2 + dE_dI * (-2.0 * k2 / (r * r * r) * mb * mb + mbb / r)
    h = 2.0 * d.w2 + (wt * h_terms).sum(axis=1)
    return g, h


def energy_objective(d: EnergyData, x: np.ndarray) -> np.ndarray:
    """The template objective at x per problem (for the report and the tests). [J]"""
    return _energy_terms(d, np.asarray(x, dtype=float), 0)[0]


def minimise_energy(
    d: EnergyData, lo: np.ndarray, hi: np.ndarray, start: np.ndarray, grid: list[np.ndarray]
) -> FastResult:
    """Local minimum of the template energy from ``start`` per problem, as Ipopt's descent finds it.

    ``start`` is the best of ``grid`` (and the closed-form guesses) on the exact objective; the
    minimum Ipopt's descent reaches from it lies between ``start`` and the next grid point (or
    bound) downhill: that cell is the bracket. If f' has the same sign at both ends of the
    cell (f rises and falls again in it), the first sign change on a sub-grid of the cell is
    taken; ``ok`` is False where none is found (the caller then solves that problem by Ipopt).

    Parameters
    ----------
    d : EnergyData
        The problems.
    lo, hi : ndarray
        Bounds per problem (the saturation interval).
    start : ndarray
        The Ipopt route's start per problem.
    grid : list of ndarray
        The grid per problem the start was chosen on.

    Returns
    -------
    FastResult
    """
    lo, hi, start = (np.asarray(v, dtype=float) for v in (lo, hi, start))
    P = lo.size

    def deriv(x: np.ndarray, data: EnergyData = d) -> tuple[np.ndarray, np.ndarray]:
        return _energy_terms(data, x, 1)

    g0, _ = deriv(start)
    left = np.empty(P)
    right = np.empty(P)
    for i in range(P):
        pts = np.unique(np.concatenate([grid[i], [lo[i], hi[i]]]))
        pts = pts[(pts >= lo[i]) & (pts <= hi[i])]
        below, above = pts[pts < start[i]], pts[pts > start[i]]
        left[i] = below[-1] if below.size else start[i]
        right[i] = above[0] if above.size else start[i]
    # downhill cell: [start, right] when f'(start) < 0, [left, start] when f'(start) > 0
    a = np.where(g0 < 0.0, start, np.where(g0 > 0.0, left, start))
    b = np.where(g0 < 0.0, right, np.where(g0 > 0.0, start, start))
    ga, _ = deriv(a)
    gb, _ = deriv(b)
    ok = np.ones(P, dtype=bool)
    at_bound = np.zeros(P, dtype=bool)
    beta = np.where(g0 == 0.0, start, np.nan)
    # optimum on a bound: descent to lo or hi without a sign change
    on_hi = (g0 < 0.0) & (b >= hi) & (gb <= 0.0)
    on_lo = (g0 > 0.0) & (a <= lo) & (ga >= 0.0)
    beta = np.where(on_hi, hi, np.where(on_lo, lo, beta))
    at_bound |= on_hi | on_lo
    # a cell without a sign change at its ends: the first sign change of f' on a sub-grid
    odd = np.flatnonzero(np.isnan(beta) & ~((ga < 0.0) & (gb > 0.0)))
    for i in odd:
        sub = np.geomspace(a[i], b[i], _SUBDIVIDE)
        gs = _energy_terms(d.take(np.full(sub.size, i)), sub, 1)[0]
        order = sub if g0[i] < 0.0 else sub[::-1]
        gv = gs if g0[i] < 0.0 else gs[::-1]
        change = np.flatnonzero((gv[:-1] < 0.0) & (gv[1:] > 0.0) if g0[i] < 0.0 else (gv[:-1] > 0.0) & (gv[1:] < 0.0))
        if change.size == 0:
            ok[i] = False
            continue
        j = int(change[0])
        lo_j, hi_j = sorted((order[j], order[j + 1]))
        a[i], b[i] = lo_j, hi_j
    inner = np.isnan(beta) & ok
    x0 = np.where(inner, np.clip(start, a, b), 1.0)
    aa, bb = np.where(inner, a, 1.0), np.where(inner, b, 1.0)
    x, it, converged = _newton(deriv, x0, aa, bb)
    ok &= converged | ~inner
    beta = np.where(inner, x, beta)
    beta = np.where(ok, beta, np.nan)
    f = energy_objective(d, np.where(ok, beta, 1.0))
    return FastResult(beta, ok, np.where(ok, f, np.nan), it, "converged", int(np.sum(at_bound)))


# --------------------------------------------------------------------------- peak torque
def minimise_peak(c: np.ndarray, a: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> FastResult:
    """Minimise over [lo, hi] max_k |b c_k + a_k / b| per problem (sec. 4.3.5), every sample.

    Parameters
    ----------
    c : ndarray
        (P, N): c_k of each motor (``selection.torque.TorqueParts.c``). [N m]
    a : ndarray
        (N,) or (P, N): a_k = A_k (ideal gearbox). [N m]
    lo, hi : ndarray
        Bounds per problem.

    Returns
    -------
    FastResult
        ``objective`` is the peak torque at ``beta``. [N m]
    """
    c = np.asarray(c, dtype=float)
    a = np.broadcast_to(np.asarray(a, dtype=float), c.shape)
    lo, hi = np.array(lo, dtype=float), np.array(hi, dtype=float)
    rows = np.arange(c.shape[0])
    c_all, a_all = c, a

    def slope(x: np.ndarray) -> np.ndarray:
        # one-sided slope of F at x: that of the largest |M_k| (quasi-convex F, see the module)
        M = x[:, None] * c + a / x[:, None]
        k = np.argmax(np.abs(M), axis=1)
        return np.sign(M[rows, k]) * (c[rows, k] - a[rows, k] / x**2)

    at_lo = slope(lo) >= 0.0
    at_hi = slope(hi) <= 0.0
    a_, b_ = lo.copy(), hi.copy()
    done = at_lo | at_hi | ~(hi > lo)
    it = 0
    for it in range(1, _PEAK_ITER + 1):
        if it == _PEAK_PRUNE_AFTER and c.shape[1] > _PEAK_PRUNE_MIN:
            c, a = _peak_candidates(c, a, a_, b_)
        mid = np.sqrt(a_ * b_)
        done |= ~((mid > a_) & (mid < b_))  # the bracket is at rounding level
        s = slope(mid)
        b_ = np.where(~done & (s > 0.0), mid, b_)
        a_ = np.where(~done & (s < 0.0), mid, a_)
        flat = ~done & (s == 0.0)
        a_ = np.where(flat, mid, a_)
        b_ = np.where(flat, mid, b_)
        done |= (b_ - a_ <= 2.0 * _RTOL * b_) | flat
        if done.all():
            break
    beta = np.where(at_lo, lo, np.where(at_hi & ~at_lo, hi, np.sqrt(a_ * b_)))
    peak = np.max(np.abs(beta[:, None] * c_all + a_all / beta[:, None]), axis=1)
    return FastResult(beta, np.ones(beta.size, dtype=bool), peak, it, "converged", int(np.sum(at_lo | at_hi)))


def _peak_candidates(c: np.ndarray, a: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The samples that can be the largest |M_k| somewhere in [lo, hi], per problem, in sample order.

    |M_k| is quasi-convex, so its largest value on [lo, hi] is at an end; a sample whose |M_k|
    is monotone on [lo, hi] (the same slope sign at both ends) is nowhere below its smaller end
    value, so F >= L = the largest such value on the whole bracket. A sample whose end values
    are both below L (by more than rounding) is never the largest: dropping it leaves every
    argmax, every slope and so the bisection unchanged, bit for bit. Rows are padded with a
    repeat of their first kept sample (a repeat never wins ``argmax``, which takes the first).
    """
    Ml = lo[:, None] * c + a / lo[:, None]
    Mh = hi[:, None] * c + a / hi[:, None]
    sl = np.sign(Ml) * (c - a / (lo**2)[:, None])
    sh = np.sign(Mh) * (c - a / (hi**2)[:, None])
    Ml, Mh = np.abs(Ml), np.abs(Mh)
    monotone = ((sl > 0.0) & (sh > 0.0)) | ((sl < 0.0) & (sh < 0.0))
    L = np.max(np.where(monotone, np.minimum(Ml, Mh), 0.0), axis=1)
    keep = np.maximum(Ml, Mh) >= L[:, None] * (1.0 - 1e-12)
    count = keep.sum(axis=1)
    K = int(count.max())
    if K >= c.shape[1] // 2:
        return c, a
    index = np.empty((c.shape[0], K), dtype=np.intp)
    for p in range(c.shape[0]):
        kept = np.flatnonzero(keep[p])
        index[p, : kept.size] = kept
        index[p, kept.size :] = kept[0]
    return np.take_along_axis(c, index, axis=1), np.take_along_axis(a, index, axis=1)
