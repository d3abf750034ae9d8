"""Discrete method with an ideal gearbox, per catalog motor (thesis sec. 4.3).

For every motor, with J_r = 0 and eta_hat = 1 (eq. 4.8, damping b_m of the motor model kept,
eq. 4.15), the motor torque is M(beta, t) = beta c(t) + A(t) / beta with
c = J_m omega_dot_l + b_m omega_l. The closed forms (admissible range from eq. 4.10,
beta*_Mrms of eq. 4.13, the linear-model energy quartic of eq. 4.29, the objective curves)
are ``selection.closed_forms`` (numpy only; re-exported here). This module runs the method:
per motor the feasibility (eqs. 4.11-4.12, ``M_lim = M_n / (1 + torque_margin)``;
``epsilon_w_per_s`` is reported as eq. 4.11, M_n^2/J_m), the search range, and the optima of

- RMS torque (eq. 4.9) and the linear-model motor energy (eq. 4.28): ``MomentProblem``;
- motor energy, quadratic model (sec. 4.3.2) and total energy with the matched inverter
  (eqs. 4.31-4.32): one parametrised per-sample model per load (``EnergyTemplate``);
- peak torque (sec. 4.3.5): epigraph NLP min z s.t. -z <= M(beta, t_k) <= z, on an active
  set of samples refined until exact.

Each optimisation is a Pyomo model built and solved in ``selection.pyomo_discrete`` (the
only module of the method that imports Pyomo) by Ipopt through
``selection.solver.get_solver``; closed forms are checks and starting points. Bounds:
[beta_min, beta_max] for a feasible motor (every admissible ratio respects the thermal limit);
for an infeasible one the optima are still computed, for information, over the wide range
[beta*_Mrms / 100, 100 beta*_Mrms] (RMS and peak torque; the energies of a motor that cannot
drive the load are not optimised, as in Table 4.3, which also saves the costly per-sample
solves). Energies with the quadratic model are additionally kept
where max_t |M| stays below the model's saturation torque (no current gives more, eq. 3.20).
The wide range is also used above beta_min when beta_max is unbounded (a load without
acceleration or damping torque, e.g. a constant-speed conveyor: ||c|| = 0).

Bounds of the wide range are artificial: an optimum found on one (within ``_BOUND_REL``) is
no optimum (the objective still improves beyond it, e.g. the peak torque A / beta of a
constant-speed load), so its ratio and value are reported as null, the field is listed in
``DiscreteEntry.unbounded`` and a message says so. Optima on beta_min, beta_max or a
saturation edge are genuine constrained optima and are reported.

The energies are signed cycle integrals (regenerated energy is credited, eqs. 4.6-4.7).
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, get_args

import numpy as np

from servosize.electrical import MotorModel, current_from_torque, iron_loss_w
from servosize.electrical.losses import copper_coefficient_w_a2
from servosize.mechanics.gearbox_load import GearboxLoad
from servosize.numerics import cycle_integral, cycle_rms
from servosize.quantities import OBJECTIVE_BETA_KEY, OBJECTIVE_KEY
from servosize.results import DiscreteSolve, SolverReport
from servosize.selection import discrete_fast as fast
from servosize.selection import pyomo_discrete as pd
from servosize.selection.closed_forms import (
    CURVE_OBJECTIVES,
    CurrentModel,
    CurveObjective,
    RmsMoments,
    admissible_range,
    current_model,
    cycle_energy,
    ideal_torque,
    linear_energy_coefficients,
    objective_curve,
    quartic_root,
    rms_moments,
)
from servosize.selection.solver import SolverBackend, get_solver
from servosize.selection.torque import TorqueParts, torque_parts
from servosize.spec import Settings

__all__ = [  # the closed forms are re-exported: ``from servosize.selection.discrete import ...`` keeps working
    "CURVE_OBJECTIVES",
    "DEFAULT_DISCRETE_SOLVER",
    "DISCRETE_SOLVERS",
    "DISCRETE_SOLVER_ENV",
    "WIDE_RANGE",
    "CurrentModel",
    "CurveObjective",
    "DiscreteEntry",
    "DiscreteSolver",
    "RmsMoments",
    "admissible_range",
    "current_model",
    "cycle_energy",
    "discrete_selection",
    "ideal_torque",
    "linear_energy_coefficients",
    "objective_curve",
    "quartic_root",
    "rms_moments",
]

DiscreteSolver = Literal["fast", "ipopt"]
DISCRETE_SOLVERS: tuple[DiscreteSolver, ...] = get_args(DiscreteSolver)
DEFAULT_DISCRETE_SOLVER: DiscreteSolver = "fast"
"""How the 1-D problems are solved (docs/results.md, "Discrete solver"): ``"fast"``, the numpy
route of ``selection.discrete_fast`` (the same problems, all motors at once, exact
derivatives; tested equal to Ipopt's optima to 1e-8 in beta on every example and objective),
or ``"ipopt"``, the Pyomo formulations of ``selection.pyomo_discrete`` solved by Ipopt.
``"fast"`` is the default because issue 16 asks for the cheapest route that gives the same
optimum to 1e-8 and the Ipopt route's per-load model set-up alone (NL write and CasADi
expansion of the per-sample energy model, ~0.4 s) exceeds the method's 0.3 s budget."""

DISCRETE_SOLVER_ENV = "SERVOSIZE_DISCRETE_SOLVER"
"""Environment variable choosing the route of a run (``fast`` | ``ipopt``) when the caller does not."""

WIDE_RANGE = 100.0
"""Half-width, as a factor around beta*_Mrms, of the search range of an infeasible motor."""

_BOUND_REL = 1e-6  # an optimum within this relative distance of an artificial bound sits on it
# objective -> (ratio key, value key) of the optima in DiscreteEntry
_OPTIMA: dict[str, tuple[str, str]] = {
    **{o: (OBJECTIVE_BETA_KEY[o], OBJECTIVE_KEY[o]) for o in OBJECTIVE_KEY},
    "motor_energy_linear": ("beta_e_mot_linear", "e_mot_linear_j"),
}

_GRID = 96  # coarse log grid of beta: starting points and the saturation interval
_PEAK_WINDOW = 3  # grid ratios either side of the best one whose largest-|M| samples start the epigraph
_PEAK_NEIGHBOURS = 1  # and their neighbours in time, either side
_SAT_MARGIN = 1e-6  # relative distance kept from the saturation torque
_DELTA_REL = 1e-9  # |M| ~ sqrt(M^2 + delta^2), delta relative to the torque scale
# Per-sample energy models: a quasi-Newton Hessian halves CasADi's set-up time (the exact
# Hessian of a 2000-term sum is expensive to generate) and costs nothing in 1-D.
# Every start is a good one (the best of a grid, a closed form): a small initial barrier
# parameter and a small push off the bounds keep Ipopt there instead of re-centring first
# (3x fewer iterations on the peak epigraph, the same optimum to 1e-12; bench/RESULTS.md).
_WARM: dict[str, Any] = {"mu_init": 1e-6, "bound_push": 1e-8, "bound_frac": 1e-8}
_ENERGY_OPTIONS: dict[str, Any] = {"hessian_approximation": "limited-memory", **_WARM}
# Moment and peak models are tiny: a tight tolerance costs nothing and puts Ipopt's optimum
# on the closed forms (eq. 4.13, eq. 4.29) to ~1e-10.
_SMALL_OPTIONS: dict[str, Any] = {"tol": 1e-12, **_WARM}


# --------------------------------------------------------------------------- entries
@dataclass(frozen=True)
class DiscreteEntry:
    """One motor of the discrete method (results.json ``discrete`` entry).

    Gear ratios are dimensionless; ``None`` where not applicable or not computable
    (``messages`` says why). Torques [N m], energies [J], factors [W/s].

    Attributes
    ----------
    motor : str
    epsilon_w_per_s : float or None
        Accelerating factor M_n^2 / J_m (eq. 4.11). [W/s]
    feasible : bool
        eps_lim > nu (eq. 4.12) with M_lim = M_n / (1 + torque_margin).
    beta_min, beta_max : float or None
        Admissible range (derived from eq. 4.10); None when infeasible.
    beta_rms, m_rms_nm : float or None
        beta*_Mrms and M_rms there (eq. 4.13).
    beta_e_mot, e_mot_j : float or None
        Minimum motor energy, quadratic torque-current model (sec. 4.3.2).
    beta_e_tot, e_tot_j : float or None
        Minimum total energy with the matched inverter (sec. 4.3.3).
    beta_peak, m_peak_nm : float or None
        Minimum peak torque (sec. 4.3.5).
    beta_e_mot_linear, e_mot_linear_j : float or None
        Minimum motor energy, linear model (eq. 4.29). Extension.
    epsilon_limit_w_per_s : float or None
        M_lim^2 / J_m with the torque margin; equal to epsilon without margin. Extension.
    solver : tuple of DiscreteSolve
        The solves that determined this motor's optima (``results.DiscreteSolve``: the
        ``SolverReport``, the objective, how many motors shared the Pyomo model).
    messages : tuple of str
        Why a value is missing, solver failures, notes.
    unbounded : tuple of str
        Fields that are null because they are unbounded rather than not computable:
        ``beta_max`` (no acceleration or damping torque, M_rms falls for ever with beta) and
        the ratio keys (``beta_peak``, ``beta_e_mot``, ...) of optima that sat on an
        artificial bound of the search range (their values are null too). Extension.
    """

    motor: str
    epsilon_w_per_s: float | None
    feasible: bool
    beta_min: float | None
    beta_max: float | None
    beta_rms: float | None
    m_rms_nm: float | None
    beta_e_mot: float | None
    e_mot_j: float | None
    beta_e_tot: float | None
    e_tot_j: float | None
    beta_peak: float | None
    m_peak_nm: float | None
    beta_e_mot_linear: float | None = None
    e_mot_linear_j: float | None = None
    epsilon_limit_w_per_s: float | None = None
    solver: tuple[DiscreteSolve, ...] = ()
    messages: tuple[str, ...] = ()
    unbounded: tuple[str, ...] = ()


# --------------------------------------------------------------------------- the method
@dataclass
class _Case:
    motor: MotorModel
    index: int
    c: np.ndarray | None = None
    parts: TorqueParts | None = None  # M(beta) = parts.at(beta), the ideal_torque of this motor
    mom: RmsMoments | None = None
    epsilon: float | None = None
    epsilon_lim: float | None = None
    feasible: bool = False
    rng: tuple[float, float] | None = None
    lo: float = np.nan
    hi: float = np.nan
    lo_artificial: bool = False  # lo, hi come from WIDE_RANGE, not from beta_min, beta_max
    hi_artificial: bool = False
    values: dict[str, float | None] = field(default_factory=dict)
    sat_interval: tuple[tuple[float, float] | None] | None = None
    grid_energy: dict[tuple, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)  # _energy_start
    reports: list[DiscreteSolve] = field(default_factory=list)
    messages: list[str] = field(default_factory=list)
    unbounded: list[str] = field(default_factory=list)


def _log_grid(lo: float, hi: float, n: int = _GRID) -> np.ndarray:
    return np.geomspace(lo, hi, n) if hi > lo else np.array([lo])


def _attach(cases: Sequence[_Case], report: SolverReport, objective: str, setup_seconds: float | None = None) -> None:
    # setup_seconds: a prepared (parametrised) model, one set-up for the catalog
    entry = DiscreteSolve(report, objective, len(cases), setup_seconds)
    for case in cases:
        case.reports.append(entry)
        if not report.ok:
            case.messages.append(f"{objective}: Ipopt did not converge ({report.termination}); value not reported")


def _batched(
    cases: Sequence[_Case],
    build: Any,
    problems: Sequence[Any],
    objective: str,
    backend: SolverBackend,
    options: dict[str, Any] | None,
    joint: bool,
) -> list[float | None]:
    """``pyomo_discrete.solve_batched`` with each solve's report attached to its motors."""

    def attach(group: list[int], report: SolverReport) -> None:
        _attach([cases[i] for i in group], report, objective)

    return pd.solve_batched(build, problems, backend, options, joint, attach)


def _start(f: Any, lo: float, hi: float, guesses: Sequence[float]) -> float:
    """Best of the closed-form guesses and a coarse log grid (robust starting point)."""
    grid = _log_grid(lo, hi)
    cand = np.concatenate([grid, np.clip([g for g in guesses if np.isfinite(g)], lo, hi)])
    vals = f(cand)
    vals = np.where(np.isfinite(vals), vals, np.inf)
    return float(cand[int(np.argmin(vals))])


def _saturation_interval(case: _Case, load: GearboxLoad, m_sat: float, start: float) -> tuple[float, float] | None:
    """Largest interval around ``start`` in [lo, hi] where max_t |M| <= M_sat (1 - margin)."""
    lo, hi = case.lo, case.hi
    if not np.isfinite(m_sat):
        return lo, hi
    limit = m_sat * (1.0 - _SAT_MARGIN)

    def peak(b: np.ndarray) -> np.ndarray:
        b = np.asarray(b, dtype=float).reshape(-1, 1)
        return np.max(np.abs(case.parts.at(b)), axis=-1)  # = ideal_torque, parts computed once

    grid = _log_grid(lo, hi, 2 * _GRID)
    # every |M_k(beta)| = |beta c_k + a_k / beta| is quasi-convex in beta > 0 (discrete_fast), so
    # max_t |M| over [lo, hi] is attained at an end: both ends below the limit = every grid point
    if np.all(peak(grid[[0, -1]]) <= limit):
        return lo, hi
    ok = peak(grid) <= limit
    if ok.all():
        return lo, hi
    if not ok.any():
        return None
    i0 = int(np.argmin(np.abs(np.log(grid) - np.log(start))))
    if not ok[i0]:
        i0 = int(np.flatnonzero(ok)[np.argmin(np.abs(np.flatnonzero(ok) - i0))])
    i_lo = i0
    while i_lo > 0 and ok[i_lo - 1]:
        i_lo -= 1
    i_hi = i0
    while i_hi < grid.size - 1 and ok[i_hi + 1]:
        i_hi += 1

    def edge(inside: float, outside: float) -> float:
        for _ in range(60):  # bisection in log beta; keeps the inside point feasible
            mid = float(np.sqrt(inside * outside))
            if peak(mid)[0] <= limit:
                inside = mid
            else:
                outside = mid
        return inside

    a = grid[i_lo] if i_lo == 0 else edge(grid[i_lo], grid[i_lo - 1])
    b = grid[i_hi] if i_hi == grid.size - 1 else edge(grid[i_hi], grid[i_hi + 1])
    return float(a), float(b)


def _prepare(case: _Case, load: GearboxLoad, settings: Settings) -> None:
    motor = case.motor
    if motor.J_m_kg_m2 is None:
        case.messages.append("rotor inertia J_m missing: no discrete analysis (eq. 4.8 needs it)")
        return
    J_m = float(motor.J_m_kg_m2)
    case.parts = torque_parts(load, J_m, 0.0, 1.0, motor.b_m)  # M = beta c + A / beta (eq. 4.15)
    case.c = case.parts.c
    case.mom = rms_moments(load, J_m, motor.b_m)
    beta_ref = case.mom.beta_star
    if motor.M_n_nm is not None:
        case.epsilon = motor.M_n_nm**2 / J_m  # eq. 4.11
        M_lim = motor.M_n_nm / (1.0 + settings.torque_margin)
        case.epsilon_lim = M_lim**2 / J_m
        case.rng = admissible_range(case.mom, M_lim)
        case.feasible = case.rng is not None
        if not case.feasible:
            nu_eff = (2.0 * case.mom.ca + 2.0 * np.sqrt(case.mom.c2 * case.mom.a2)) / J_m
            case.messages.append(
                f"infeasible: epsilon = {case.epsilon_lim:.6g} W/s <= nu = {nu_eff:.6g} W/s (eq. 4.12); optima over "
                f"the wide range beta*_Mrms x 1/{WIDE_RANGE:g}..{WIDE_RANGE:g}, for information"
            )
    else:
        reason = motor.skipped.get("rms_torque", "rated torque M_n missing")
        case.messages.append(f"feasibility not assessed: {reason}")
    if case.feasible and np.isfinite(case.rng[1]):
        case.lo, case.hi = case.rng
    else:
        ref = beta_ref if np.isfinite(beta_ref) else 1.0
        if not np.isfinite(beta_ref):
            case.messages.append(
                f"beta*_Mrms undefined (load without torque or without acceleration): wide range around beta = 1, "
                f"{1.0 / WIDE_RANGE:g}..{WIDE_RANGE:g}"
            )
        case.lo, case.hi = ref / WIDE_RANGE, ref * WIDE_RANGE
        case.lo_artificial = case.hi_artificial = True
        if case.feasible:
            case.lo = max(case.lo, case.rng[0])
            case.lo_artificial = case.lo != case.rng[0]
            case.hi = max(case.hi, 10.0 * case.lo)
            case.messages.append(
                f"beta_max unbounded (no acceleration and no damping torque: M_rms = A_rms / beta falls for ever "
                f"with beta): optima searched over beta = {case.lo:.6g}..{case.hi:.6g}, the upper bound artificial"
            )


def _drop_bound_optima(case: _Case) -> None:
    """Optima on an artificial bound of the search range are no optima: null, listed, explained."""
    for objective, (key_b, key_v) in _OPTIMA.items():
        beta = case.values.get(key_b)
        if beta is None:
            continue
        if case.hi_artificial and beta >= case.hi * (1.0 - _BOUND_REL):
            side, bound = "upper", case.hi
        elif case.lo_artificial and beta <= case.lo * (1.0 + _BOUND_REL):
            side, bound = "lower", case.lo
        else:
            continue
        case.values[key_b] = case.values[key_v] = None
        case.unbounded.append(key_b)
        case.messages.append(
            f"{objective}: unbounded, the optimum sits on the artificial {side} search bound beta = {bound:.6g} "
            f"(the objective still improves beyond it, no finite optimum in the admissible range); "
            f"{key_b} and {key_v} not reported"
        )


def discrete_selection(
    load: GearboxLoad,
    motors: Sequence[MotorModel],
    settings: Settings,
    solver: SolverBackend | None = None,
    solver_options: dict[str, Any] | None = None,
    joint: bool = True,
    method: str | None = None,
) -> list[DiscreteEntry]:
    """The discrete method of sec. 4.3 for every catalog motor (ideal gearbox).

    Parameters
    ----------
    load : GearboxLoad
        Gearbox-output load of the axis.
    motors : sequence of MotorModel
        Characterised catalog motors.
    settings : Settings
        ``torque_margin`` applies to the RMS limit (feasibility and range).
    solver : SolverBackend, optional
        Defaults to ``get_solver()``.
    solver_options : dict, optional
        Ipopt options for every solve (tests use ``{"max_iter": 1}`` to force a failure).
    joint : bool
        Solve the motors' problems of one objective in one Pyomo model (they are separable):
        RMS, linear energy and peak torque. The per-sample energy models (quadratic
        torque-current model) are one parametrised model per load, built once and re-solved
        per motor with the motor data pinned (``SolverBackend.prepare``), because on the
        NL-file route the set-up (write, import, CasADi expansion) of a 2000-sample model
        costs 10-50 times its solve (bench/RESULTS.md).
    method : {"fast", "ipopt"}, optional
        How the 1-D problems are solved (``DISCRETE_SOLVERS``); default the settings'
        ``discrete_solver`` when it has one, else the environment variable
        ``SERVOSIZE_DISCRETE_SOLVER`` when set and not empty, else ``DEFAULT_DISCRETE_SOLVER``. ``"fast"``
        solves the same problems as the Pyomo formulations with ``selection.discrete_fast``
        and falls back to Ipopt for any problem it does not certify (``solver_options`` and
        ``joint`` apply to the Ipopt solves only).

    Returns
    -------
    list of DiscreteEntry
        One per motor, in catalog order.

    Raises
    ------
    ValueError
        An unknown ``method``.
    """
    route, source = method, "method"
    if route is None:
        route, source = getattr(settings, "discrete_solver", None), "settings.discrete_solver"
    if route is None:
        route, source = os.environ.get(DISCRETE_SOLVER_ENV) or None, DISCRETE_SOLVER_ENV
    if route is None:
        route = DEFAULT_DISCRETE_SOLVER
    if route not in DISCRETE_SOLVERS:
        raise ValueError(f"unknown discrete solver {route!r} ({source}); expected one of {', '.join(DISCRETE_SOLVERS)}")
    use_fast = route == "fast"
    backend = solver or (_LazyBackend() if use_fast else get_solver())
    cases = [_Case(motor=m, index=i) for i, m in enumerate(motors)]
    for case in cases:
        _prepare(case, load, settings)
    active = [c for c in cases if c.mom is not None]
    _solve_rms(active, load, backend, solver_options, joint, use_fast)
    _solve_linear_energy(active, load, backend, solver_options, joint, use_fast)
    cache: dict[str, Any] = {}
    _solve_current_energy(active, load, backend, solver_options, False, cache, use_fast)
    _solve_current_energy(active, load, backend, solver_options, True, cache, use_fast)
    _solve_peak(active, load, backend, solver_options, joint, use_fast)
    for c in active:
        _drop_bound_optima(c)
    return [_entry(c) for c in cases]


def _fast_report(result: fast.FastResult, seconds: float) -> SolverReport:
    """The report of one batched solve of the ``"fast"`` route (``selection.discrete_fast``)."""
    from servosize import __version__

    return SolverReport(
        name="servosize-1d",
        version=__version__,
        route="fast",
        termination=f"{result.termination} ({result.iterations} iterations, {result.on_bound} on a bound)",
        seconds=seconds,
        ok=True,
        objective=float(np.sum(result.objective[result.ok])) if result.ok.any() else None,
    )


def _moment_optima(
    cases: Sequence[_Case],
    problems: Sequence[pd.MomentProblem],
    closed: Sequence[float],
    objective: str,
    backend: SolverBackend,
    options: dict[str, Any],
    joint: bool,
    use_fast: bool,
) -> list[float | None]:
    """Optima of moment problems: ``discrete_fast.minimise_moments`` started at the closed forms, or Ipopt.

    Problems the fast route does not certify (not strictly convex) go to Ipopt.
    """
    if not use_fast or not problems:
        return _batched(cases, pd.moment_model, problems, objective, backend, options, joint)
    begin = time.perf_counter()
    arr = {k: np.array([getattr(p, k) for p in problems], dtype=float) for k in ("w", "q", "s", "u", "lo", "hi")}
    res = fast.minimise_moments(**arr, start=np.asarray(closed, dtype=float))
    ok = [i for i in range(len(problems)) if res.ok[i]]
    if ok:
        _attach([cases[i] for i in ok], _fast_report(res, time.perf_counter() - begin), objective)
    out: list[float | None] = [float(res.beta[i]) if res.ok[i] else None for i in range(len(problems))]
    rest = [i for i in range(len(problems)) if not res.ok[i]]
    if rest:
        betas = _batched([cases[i] for i in rest], pd.moment_model, [problems[i] for i in rest], objective, backend,
                         options, joint)  # fmt: skip
        for i, beta in zip(rest, betas, strict=True):
            out[i] = beta
    return out


class _LazyBackend:
    """``get_solver()`` on first use.

    The fast route needs Ipopt only for a problem it hands over, so a run that never does
    imports neither CasADi nor Pyomo's solver plug-ins for it.
    """

    def __init__(self) -> None:
        self._backend: SolverBackend | None = None

    def __getattr__(self, name: str) -> Any:
        if self._backend is None:
            self._backend = get_solver()
        return getattr(self._backend, name)


def _solve_rms(
    cases: Sequence[_Case], load: GearboxLoad, backend: SolverBackend, options: Any, joint: bool, use_fast: bool
) -> None:
    todo = [c for c in cases if np.isfinite(c.mom.beta_star)]
    for c in cases:
        if np.isfinite(c.mom.beta_star):
            continue
        if c.mom.c2 == 0.0 and c.mom.a2 > 0.0:  # M_rms^2 = ||A||^2 / beta^2 (eq. 4.9)
            c.unbounded.append("beta_rms")
            c.messages.append(
                "rms_torque: unbounded, M_rms = A_rms / beta falls for ever with beta (no acceleration or damping "
                "torque); beta_rms and m_rms_nm not reported"
            )
        elif c.mom.a2 == 0.0 and c.mom.c2 > 0.0:  # M_rms^2 = beta^2 ||c||^2
            c.unbounded.append("beta_rms")
            c.messages.append(
                "rms_torque: unbounded, M_rms = beta ||c|| falls for ever as beta decreases (no load torque); "
                "beta_rms and m_rms_nm not reported"
            )
        else:
            c.messages.append("rms_torque: beta*_Mrms undefined (degenerate load)")
    # start at the arithmetic midpoint: the closed form (the log-midpoint) stays an independent check
    problems = [
        pd.MomentProblem(c.mom.c2, 0.0, 2.0 * c.mom.ca, c.mom.a2, c.lo, c.hi, 0.5 * (c.lo + c.hi)) for c in todo
    ]
    small = {**_SMALL_OPTIONS, **(options or {})}
    closed = [c.mom.beta_star for c in todo]  # eq. 4.13: the exact start of the fast route
    betas = _moment_optima(todo, problems, closed, "rms_torque", backend, small, joint, use_fast)
    for c, beta in zip(todo, betas, strict=True):
        if beta is None:
            continue
        closed = float(np.clip(c.mom.beta_star, c.lo, c.hi))
        if abs(beta - closed) > 1e-6 * closed:
            c.messages.append(f"rms_torque: Ipopt beta {beta:.8g} differs from eq. 4.13 {closed:.8g}")
        c.values["beta_rms"] = beta
        c.values["m_rms_nm"] = float(cycle_rms(ideal_torque(load, c.motor, beta)))


def _solve_linear_energy(
    cases: Sequence[_Case], load: GearboxLoad, backend: SolverBackend, options: Any, joint: bool, use_fast: bool
) -> None:
    todo, problems, closed = [], [], []
    for c in cases:
        cm, reason = current_model(c.motor, "linear")
        if cm is None:
            c.messages.append(f"beta_e_mot_linear not computed: {reason}")
            continue
        W, Q, S, U = linear_energy_coefficients(load, c.motor.J_m_kg_m2, c.motor.b_m, cm)
        root = quartic_root(W, Q, U)
        start = c.values.get("beta_rms") or c.mom.beta_star
        start = float(np.clip(start if np.isfinite(start) else np.sqrt(c.lo * c.hi), c.lo, c.hi))
        todo.append((c, cm))
        problems.append(pd.MomentProblem(W, Q, S, U, c.lo, c.hi, start))
        closed.append(root)
    small = {**_SMALL_OPTIONS, **(options or {})}
    cases_lin = [t[0] for t in todo]
    starts = [r if np.isfinite(r) else p.start for r, p in zip(closed, problems, strict=True)]  # eq. 4.29
    betas = _moment_optima(cases_lin, problems, starts, "motor_energy_linear", backend, small, joint, use_fast)
    for (c, cm), beta, root in zip(todo, betas, closed, strict=True):
        if beta is None:
            continue
        ref = float(np.clip(root, c.lo, c.hi)) if np.isfinite(root) else None
        if ref is not None and abs(beta - ref) > 1e-6 * ref:
            c.messages.append(f"motor_energy_linear: Ipopt beta {beta:.8g} differs from the quartic root {ref:.8g}")
        c.values["beta_e_mot_linear"] = beta
        c.values["e_mot_linear_j"] = float(cycle_energy(load, ideal_torque(load, c.motor, beta), beta, cm))


def _solve_current_energy(
    cases: Sequence[_Case],
    load: GearboxLoad,
    backend: SolverBackend,
    options: Any,
    with_inverter: bool,
    cache: dict,
    use_fast: bool = False,
) -> None:
    """Quadratic-model energies (secs. 4.3.2-4.3.3): one parametrised model for all motors.

    The route ``"fast"`` solves the same per-sample problems (``EnergyTemplate``'s objective,
    bounds and start) for all motors at once (``discrete_fast.minimise_energy``); a problem
    it does not certify goes to the prepared Ipopt model.
    """
    objective = "total_energy" if with_inverter else "motor_energy"
    key_b, key_e = ("beta_e_tot", "e_tot_j") if with_inverter else ("beta_e_mot", "e_mot_j")
    t_c = load.cycle_time_s
    w, A = load.omega_l, load.A
    todo: list[tuple[_Case, Any, dict[str, float], float, tuple[float, float]]] = []
    for c in cases:
        cm, reason = current_model(c.motor, "quadratic", with_inverter)
        if cm is None:
            c.messages.append(f"{key_b} not computed: {reason}")
            continue
        if c.epsilon is not None and not c.feasible:
            c.messages.append(f"{key_b} not computed: the motor cannot drive the load (Table 4.3 convention)")
            continue
        b_rms = c.values.get("beta_rms") or c.mom.beta_star
        guesses = [c.values.get("beta_e_mot") or np.nan, c.values.get("beta_e_mot_linear") or np.nan, b_rms]
        start0 = float(np.clip(b_rms if np.isfinite(b_rms) else np.sqrt(c.lo * c.hi), c.lo, c.hi))
        if c.sat_interval is None:  # the same for the motor and the total energy: once per motor
            c.sat_interval = (_saturation_interval(c, load, cm.m_sat_nm, start0),)
        interval = c.sat_interval[0]
        if interval is None:
            c.messages.append(f"{objective}: every gear ratio in range needs more than the saturation torque")
            continue
        lo, hi = interval
        if (lo, hi) != (c.lo, c.hi):
            c.messages.append(f"{objective}: range limited to {lo:.6g}..{hi:.6g} by the saturation torque")
        start = _energy_start(load, c, cm, lo, hi, guesses)
        scale = float(np.sqrt(c.mom.c2 * c.mom.a2) ** 0.5) or 1.0
        values = {
            "J_m": float(c.motor.J_m_kg_m2),
            "b_m": float(c.motor.b_m),
            "k_t1": cm.k_t1,
            "k_t2": cm.k_t2,
            "alpha": copper_coefficient_w_a2(cm.R_pp) + cm.k_i2,  # I^2 terms: P_Cu (eq. 3.28) + P_inv
            "i1": cm.k_i1,
            # moments: mechanical power (eq. 4.16) and iron losses (eq. 4.17), beta > 0
            "w2": float(cycle_integral(c.c * w + iron_loss_w(w, 0.0, cm.k_f2), t_c)),
            "q1": float(cycle_integral(iron_loss_w(w, cm.k_f1, 0.0), t_c)),
            "s0": float(cycle_integral(A * w, t_c)) + cm.k_i0 * t_c,
            "delta": _DELTA_REL * scale,
        }
        todo.append((c, cm, values, start, (lo, hi)))
    if not todo:
        return
    betas: list[float | None] = [None] * len(todo)
    rest = list(range(len(todo)))
    if use_fast:
        begin = time.perf_counter()
        if "groups" not in cache:  # the template's samples (pyomo_discrete.energy_template)
            cache["groups"] = pd.group_samples((load.omega_dot_l, load.omega_l, load.A), t_c / load.omega_l.shape[0])
        (wd_u, w_u, a_u), weight = cache["groups"]
        per = {k: np.array([t[2][k] for t in todo], dtype=float) for k in pd.ENERGY_PARAMETERS}
        data = fast.EnergyData(wd_u, w_u, a_u, weight, **per)
        lo_hi = np.array([t[4] for t in todo], dtype=float)
        res = fast.minimise_energy(
            data, lo_hi[:, 0], lo_hi[:, 1], np.array([t[3] for t in todo]), [_log_grid(*t[4]) for t in todo]
        )
        served = [i for i in range(len(todo)) if res.ok[i]]
        if served:
            _attach([todo[i][0] for i in served], _fast_report(res, time.perf_counter() - begin), objective)
        for i in served:
            betas[i] = float(res.beta[i])
        rest = [i for i in range(len(todo)) if not res.ok[i]]
    for i in rest:
        c, _cm, values, start, (lo, hi) = todo[i]
        if "template" not in cache:
            template = pd.energy_template(load.omega_dot_l, load.omega_l, load.A, t_c)
            opts = {**_ENERGY_OPTIONS, **(options or {})}
            prepared = backend.prepare(template.model, list(template.params.values()), opts)
            cache["template"] = (template, prepared)
        template, prepared = cache["template"]
        report, betas[i] = pd.solve_energy(template, prepared, values, start, (lo, hi))
        _attach([c], report, objective, setup_seconds=prepared.setup_seconds)
    for (c, cm, *_), beta in zip(todo, betas, strict=True):
        if beta is None:
            continue
        c.values[key_b] = beta
        c.values[key_e] = float(_energy_function(load, c, cm)(np.array([beta]))[0])


def _energy_start(
    load: GearboxLoad, case: _Case, cm: CurrentModel, lo: float, hi: float, guesses: Sequence[float]
) -> float:
    """``_start`` of the exact cycle energy, the grid's energies computed once per motor.

    The motor and the total energy of one motor share the interval, the grid and k_t1, k_t2:
    the (grid x samples) torque and current (eq. 3.20) are computed once, the grid energies of
    both objectives from them, and only those 96-value vectors are kept (not the arrays: a
    200 000-sample load would hold 150 MB per array and motor). The guesses' energies are
    evaluated apart. Per-row reductions do not depend on the row count, so the candidates'
    energies are the numbers ``_start(_energy_function(...))`` computes, bit for bit on this
    machine (tests/test_discrete.py; a BLAS blocking rows differently could move one by an ulp).
    """
    key = (lo, hi, cm.k_t1, cm.k_t2, cm.with_inverter)
    if key not in case.grid_energy:
        grid = _log_grid(lo, hi)
        M = case.parts.at(grid.reshape(-1, 1))
        current = current_from_torque(M, cm.k_t1, cm.k_t2)
        other, _ = current_model(case.motor, "quadratic", not cm.with_inverter)
        for model in (cm, other):
            if model is not None and (model.k_t1, model.k_t2) == (cm.k_t1, cm.k_t2):
                energy = cycle_energy(load, M, grid.reshape(-1, 1), model, current)
                case.grid_energy[(lo, hi, model.k_t1, model.k_t2, model.with_inverter)] = (grid, energy)
        del M, current
    grid, grid_energy = case.grid_energy[key]
    extra = np.clip([g for g in guesses if np.isfinite(g)], lo, hi)
    cand = np.concatenate([grid, extra])
    M_extra = case.parts.at(extra.reshape(-1, 1))
    extra_energy = cycle_energy(load, M_extra, extra.reshape(-1, 1), cm, current_from_torque(M_extra, cm.k_t1, cm.k_t2))
    vals = np.concatenate([grid_energy, extra_energy])
    vals = np.where(np.isfinite(vals), vals, np.inf)
    return float(cand[int(np.argmin(vals))])


def _energy_function(load: GearboxLoad, case: _Case, cm: CurrentModel) -> Any:
    """The exact cycle energy of ``case``'s motor against gear ratios (``cycle_energy``, every sample). [J]"""

    def f(b: np.ndarray) -> np.ndarray:
        b = np.asarray(b, dtype=float).reshape(-1, 1)
        return cycle_energy(load, case.parts.at(b), b, cm)

    return f


def _solve_peak(
    cases: Sequence[_Case], load: GearboxLoad, backend: SolverBackend, options: Any, joint: bool, use_fast: bool
) -> None:
    if use_fast and cases:  # every sample, quasi-convex bisection (discrete_fast.minimise_peak)
        begin = time.perf_counter()
        res = fast.minimise_peak(
            np.stack([c.parts.c for c in cases]),
            np.stack([c.parts.a for c in cases]),
            np.array([c.lo for c in cases]),
            np.array([c.hi for c in cases]),
        )
        _attach(cases, _fast_report(res, time.perf_counter() - begin), "peak_torque")
        for c, beta in zip(cases, res.beta, strict=True):
            c.values["beta_peak"] = float(beta)
            c.values["m_peak_nm"] = float(np.max(np.abs(ideal_torque(load, c.motor, float(beta)))))
        return
    A = load.A
    todo = list(cases)
    active: dict[int, np.ndarray] = {}
    starts: dict[int, tuple[float, float]] = {}
    for c in todo:
        grid = _log_grid(c.lo, c.hi, 2 * _GRID)
        absM = np.abs(c.parts.at(grid[:, None]))
        peaks = absM.max(axis=1)
        g = int(np.argmin(peaks))
        # the sample of largest |M| at the grid ratios around the best one (and its neighbours in
        # time): the patterns t_i(beta) of sec. 4.3.5 that can be active at the optimum, which lies
        # between the grid neighbours of the best ratio; the refinement below adds any that were missed
        top = np.argmax(absM[max(g - _PEAK_WINDOW, 0) : g + _PEAK_WINDOW + 1], axis=1)
        near = range(-_PEAK_NEIGHBOURS, _PEAK_NEIGHBOURS + 1)
        active[c.index] = np.unique(np.concatenate([(top + k) % A.size for k in near]))
        starts[c.index] = (float(grid[g]), float(peaks[g]))
    pending = todo
    small = {**_SMALL_OPTIONS, **(options or {})}
    for _ in range(8):  # active-set refinement: the epigraph over the samples that matter
        problems = [
            pd.PeakProblem(c.c[active[c.index]], A[active[c.index]], c.lo, c.hi, *starts[c.index]) for c in pending
        ]
        betas = _batched(pending, pd.peak_model, problems, "peak_torque", backend, small, joint)
        again = []
        for c, beta in zip(pending, betas, strict=True):
            if beta is None:
                continue
            absM = np.abs(c.parts.at(beta))
            z_active = float(absM[active[c.index]].max())
            if absM.max() > z_active * (1.0 + 1e-9):
                worst = np.flatnonzero(absM > z_active)
                worst = worst[np.argsort(-absM[worst])][:5]
                active[c.index] = np.unique(np.concatenate([active[c.index], worst, (worst + 1) % A.size]))
                again.append(c)  # re-solved from the grid start: the missed samples now bound it
                continue
            c.values["beta_peak"] = beta
            c.values["m_peak_nm"] = float(np.max(np.abs(ideal_torque(load, c.motor, beta))))
        if not again:
            break
        pending = again
    else:
        for c in pending:
            c.messages.append("peak_torque: active-set refinement did not settle in 8 rounds; value not reported")


def _entry(c: _Case) -> DiscreteEntry:
    v = c.values
    rng = c.rng if c.feasible else None
    beta_max = None if rng is None or not np.isfinite(rng[1]) else rng[1]
    unbounded = (["beta_max"] if rng is not None and not np.isfinite(rng[1]) else []) + c.unbounded
    return DiscreteEntry(
        motor=c.motor.name,
        epsilon_w_per_s=c.epsilon,
        feasible=c.feasible,
        beta_min=None if rng is None else rng[0],
        beta_max=beta_max,
        beta_rms=v.get("beta_rms"),
        m_rms_nm=v.get("m_rms_nm"),
        beta_e_mot=v.get("beta_e_mot"),
        e_mot_j=v.get("e_mot_j"),
        beta_e_tot=v.get("beta_e_tot"),
        e_tot_j=v.get("e_tot_j"),
        beta_peak=v.get("beta_peak"),
        m_peak_nm=v.get("m_peak_nm"),
        beta_e_mot_linear=v.get("beta_e_mot_linear"),
        e_mot_linear_j=v.get("e_mot_linear_j"),
        epsilon_limit_w_per_s=c.epsilon_lim,
        solver=tuple(c.reports),
        messages=tuple(c.messages),
        unbounded=tuple(unbounded),
    )
