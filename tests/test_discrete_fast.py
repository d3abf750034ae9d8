"""The fast route of the discrete method (selection.discrete_fast) against the Pyomo + Ipopt route.

Issue 16: the 1-D problems may be solved by the cheapest route that gives the same optimum as
Ipopt to 1e-8. Checked here on every example workbook, every axis and every objective (beta to
1e-8 relative, objective to 1e-10 relative, and never a worse objective), plus the pieces: the
closed forms (eq. 4.13, eq. 4.29), the derivatives of the energy against finite differences,
the energy objective against the Pyomo template's own value, the quasi-convex peak bisection
against a brute-force scan, and the fallback to Ipopt for problems the route does not certify.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from servosize.electrical.motor_model import characterise
from servosize.errors import ModelError
from servosize.mechanics.chain import solve_axis
from servosize.selection import discrete as dm
from servosize.selection import discrete_fast as fast
from servosize.selection import pyomo_discrete as pd
from servosize.selection.discrete import discrete_selection, objective_curve
from servosize.spec import Settings
from servosize.workbook.reader import read_workbook

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "workbooks").glob("*.xlsx"))
OPTIMA = [
    ("rms_torque", "beta_rms", "m_rms_nm"),
    ("motor_energy_linear", "beta_e_mot_linear", "e_mot_linear_j"),
    ("motor_energy", "beta_e_mot", "e_mot_j"),
    ("total_energy", "beta_e_tot", "e_tot_j"),
    ("peak_torque", "beta_peak", "m_peak_nm"),
]
BETA_REL = 1e-8  # issue 16: "the same optimum to 1e-8"
VALUE_REL = 1e-10  # the optimum's objective; smooth at the optimum, so second order in beta
# peak torque: the optimum is often a kink (two samples cross), where the value is first order in
# beta (d ln F / d ln beta of the crossing samples, up to a few units); Ipopt's epigraph stops up
# to ~5e-9 from the exact crossing (crank-slider press: beta 5e-9, value 1.1e-8 higher than the
# fast route's), so the value is allowed 5x the beta tolerance and the fast route must never be
# higher (checked below)
PEAK_VALUE_REL = 5 * BETA_REL


def _example_axes(path: Path, complete: bool = False):
    """(axis, load, motors, settings) of every axis of an example workbook.

    ``complete``: the example's loads with the thesis motors given a winding resistance and an
    inverter (tests/test_discrete.py ``energy_motors``), so that every objective, the total
    energy included, runs on every example's load (the bundled catalogs lack R or inverter losses).
    """
    from test_discrete import energy_motors

    spec = read_workbook(path)
    s = spec.settings
    if complete:
        motors = energy_motors()
    else:
        motors = [characterise(m, spec.catalogs.inverters, s.switching_frequency_hz) for m in spec.catalogs.motors]
    for axis in spec.axes:
        try:
            mech = solve_axis(axis, s.samples, s.efficiency_model)
        except ModelError:
            continue
        yield axis.name, mech.load, motors, s


# Ipopt's tightest solve of the same formulation: the reference for "the same optimum to 1e-8"
TIGHT = {"tol": 1e-12, "hessian_approximation": "exact"}
# The Ipopt route as shipped solves the per-sample energy models with a limited-memory Hessian at
# Ipopt's default tol 1e-8 and stops 1e-10..7e-7 (relative) short of the optimum in beta, the
# energy being flat there (equal to 1e-15): against that route beta is compared to its own
# precision, the value to 1e-10.
SHIPPED_ENERGY_BETA_REL = 1e-6
ENERGIES = ("motor_energy", "total_energy")


def assert_same_optima(fast_entries, ipopt_entries, where: str, energy_beta_rel: float = BETA_REL) -> int:
    """Every optimum of the fast route equals Ipopt's (beta 1e-8, value 1e-10; never worse). Returns the count."""
    checked = 0
    for f, i in zip(fast_entries, ipopt_entries, strict=True):
        assert f.motor == i.motor
        assert (f.feasible, f.beta_min, f.beta_max, f.unbounded) == (i.feasible, i.beta_min, i.beta_max, i.unbounded)
        # a reference solve that did not converge (the tight options, now and then) has no optimum to compare
        failed = {m.split(":")[0] for m in i.messages if "did not converge" in m}
        assert f.messages == tuple(m for m in i.messages if "did not converge" not in m), f"{where} {f.motor}"
        for objective, kb, kv in OPTIMA:
            bf, bi = getattr(f, kb), getattr(i, kb)
            if bi is None and objective in failed:
                continue
            assert (bf is None) == (bi is None), f"{where} {f.motor} {kb}: {bf} vs {bi}"
            if bf is None:
                continue
            vf, vi = getattr(f, kv), getattr(i, kv)
            beta_rel = energy_beta_rel if objective in ENERGIES else BETA_REL
            assert abs(bf - bi) <= beta_rel * abs(bi), f"{where} {f.motor} {kb}: {bf!r} vs {bi!r}"
            rel = PEAK_VALUE_REL if objective == "peak_torque" else VALUE_REL
            assert abs(vf - vi) <= rel * abs(vi), f"{where} {f.motor} {kv}: {vf!r} vs {vi!r}"
            assert vf <= vi + 1e-12 * abs(vi), f"{where} {f.motor} {kv}: fast {vf!r} worse than Ipopt {vi!r}"
            checked += 1
        assert all(s.report.ok for s in f.solver)
        assert {s.report.route for s in f.solver} <= {"fast"}  # nothing fell back to Ipopt here
    return checked


@pytest.mark.timeout(900)
@pytest.mark.parametrize("complete", [False, True], ids=["catalog", "completed-motors"])
@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_every_example_every_objective_matches_ipopt(path, complete):
    """Fast route = Ipopt's tight solve (beta 1e-8, value 1e-10) and = the shipped Ipopt route
    (value 1e-10, beta to that route's own precision), never worse, on every axis of every example."""
    checked, axes = 0, 0
    for name, load, motors, settings in _example_axes(path, complete):
        f = discrete_selection(load, motors, settings, method="fast")
        tight = discrete_selection(load, motors, settings, method="ipopt", solver_options=TIGHT)
        shipped = discrete_selection(load, motors, settings, method="ipopt")
        checked += assert_same_optima(f, tight, f"{path.stem}/{name} (tight Ipopt)")
        assert_same_optima(f, shipped, f"{path.stem}/{name} (shipped Ipopt)", SHIPPED_ENERGY_BETA_REL)
        axes += 1
    assert axes >= 1 and checked >= axes  # every example has an axis with optima


def test_examples_cover_every_objective():
    """The comparison above is not vacuous: on every example's loads every objective has optima."""
    for path in EXAMPLES:
        seen: set[str] = set()
        for _name, load, motors, settings in _example_axes(path, complete=True):
            for e in discrete_selection(load, motors, settings, method="fast"):
                seen |= {o for o, kb, _ in OPTIMA if getattr(e, kb) is not None}
        assert seen == {o for o, _, _ in OPTIMA}, path.stem


def test_default_route_is_fast_and_settings_choose(monkeypatch):
    from conftest import inertia_cycloidal_load

    load = inertia_cycloidal_load(1.247e-3, 2.0, 0.06, 0.12, 400)
    from test_discrete import energy_motors

    motors = energy_motors()[8:10]
    default = discrete_selection(load, motors, Settings())
    assert dm.DEFAULT_DISCRETE_SOLVER == "fast"
    assert {s.report.route for e in default for s in e.solver} == {"fast"}
    ipopt = discrete_selection(load, motors, Settings(), method="ipopt", solver_options=TIGHT)
    assert "fast" not in {s.report.route for e in ipopt for s in e.solver}
    with pytest.raises(ValueError, match="unknown discrete solver 'newton'"):
        discrete_selection(load, motors, Settings(), method="newton")
    # a run without a method: SERVOSIZE_DISCRETE_SOLVER, then the default
    monkeypatch.setenv(dm.DISCRETE_SOLVER_ENV, "ipopt")
    by_env = discrete_selection(load, motors, Settings())
    assert "fast" not in {s.report.route for e in by_env for s in e.solver}
    assert {s.report.route for e in discrete_selection(load, motors, Settings(), method="fast") for s in e.solver} == {
        "fast"
    }
    monkeypatch.setenv(dm.DISCRETE_SOLVER_ENV, "brent")
    with pytest.raises(ValueError, match=r"unknown discrete solver 'brent' \(SERVOSIZE_DISCRETE_SOLVER\)"):
        discrete_selection(load, motors, Settings())
    monkeypatch.setenv(dm.DISCRETE_SOLVER_ENV, "")
    assert {s.report.route for e in discrete_selection(load, motors, Settings()) for s in e.solver} == {"fast"}
    assert assert_same_optima(default, ipopt, "inertia") >= 10


# --------------------------------------------------------------------------- moment problems
def test_moments_newton_from_the_closed_form_is_eq_4_13():
    """RMS (q = 0): the minimum of w b^2 + s + u / b^2 is (u / w)^(1/4) (eq. 4.13), clipped to the range."""
    rng = np.random.default_rng(3)
    w, u = rng.uniform(0.1, 10, 50), rng.uniform(0.1, 10, 50)
    star = (u / w) ** 0.25
    lo, hi = star * rng.uniform(0.3, 1.2, 50), star * rng.uniform(1.5, 3.0, 50)
    res = fast.minimise_moments(w, np.zeros(50), np.ones(50), u, lo, hi, star)
    assert res.ok.all()
    np.testing.assert_allclose(res.beta, np.clip(star, lo, hi), rtol=4e-16)
    assert res.on_bound == int(np.sum(star < lo))
    # started elsewhere, Newton lands on the same root
    far = fast.minimise_moments(w, np.zeros(50), np.ones(50), u, lo, hi, hi)
    np.testing.assert_allclose(far.beta, res.beta, rtol=1e-15)


def test_moments_linear_energy_is_the_quartic_root():
    """q > 0 (iron losses): the root of 2 W b^4 + Q b^3 - 2 U (eq. 4.29), from any start."""
    W, Q, U = np.array([2.0, 0.5]), np.array([0.3, 4.0]), np.array([5.0, 0.2])
    roots = np.array([dm.quartic_root(*x) for x in zip(W, Q, U, strict=True)])
    res = fast.minimise_moments(W, Q, np.zeros(2), U, np.full(2, 1e-3), np.full(2, 1e3), np.ones(2))
    np.testing.assert_allclose(res.beta, roots, rtol=1e-14)
    assert np.all(np.abs(2 * W * res.beta**4 + Q * res.beta**3 - 2 * U) <= 1e-12 * 2 * U)


def test_moments_not_convex_are_not_certified():
    res = fast.minimise_moments(
        np.array([-1.0, 1.0]), np.zeros(2), np.zeros(2), np.array([1.0, 0.0]), np.ones(2), np.full(2, 2.0), np.ones(2)
    )
    assert not res.ok.any() and np.isnan(res.beta).all()


def test_uncertified_problems_fall_back_to_ipopt(monkeypatch):
    """A problem the fast route does not certify is solved by Ipopt, with its own report."""
    from conftest import inertia_cycloidal_load
    from test_discrete import energy_load, energy_motors

    load, motors = energy_load(inertia_cycloidal_load), energy_motors()[7:10]
    reference = discrete_selection(load, motors, Settings(), method="ipopt")
    real_energy, real_moments = fast.minimise_energy, fast.minimise_moments

    def refuse_first(result):
        ok = result.ok.copy()
        ok[0] = False
        return fast.FastResult(result.beta, ok, result.objective, result.iterations, result.termination, 0)

    monkeypatch.setattr(fast, "minimise_energy", lambda *a, **k: refuse_first(real_energy(*a, **k)))
    monkeypatch.setattr(fast, "minimise_moments", lambda *a, **k: refuse_first(real_moments(*a, **k)))
    mixed = discrete_selection(load, motors, Settings(), method="fast")
    routes = {s.objective: s.report.route for s in mixed[0].solver}
    assert routes["rms_torque"] != "fast" and routes["motor_energy"] != "fast" and routes["peak_torque"] == "fast"
    assert {s.report.route for s in mixed[1].solver} == {"fast"}
    for f, i in zip(mixed, reference, strict=True):
        for _o, kb, _kv in OPTIMA:
            assert getattr(f, kb) == pytest.approx(getattr(i, kb), rel=BETA_REL)


# --------------------------------------------------------------------------- energies
@pytest.fixture(scope="module")
def energy_data():
    """The fast route's EnergyData of the energy test case, as discrete_selection builds it."""
    from conftest import inertia_cycloidal_load
    from test_discrete import energy_load, energy_motors

    load, motors = energy_load(inertia_cycloidal_load), energy_motors()
    captured = {}
    real = fast.minimise_energy

    def capture(d, lo, hi, start, grid):
        captured.setdefault("calls", []).append((d, lo, hi, start, grid))
        return real(d, lo, hi, start, grid)

    fast.minimise_energy = capture
    try:
        entries = discrete_selection(load, motors, Settings(), method="fast")
    finally:
        fast.minimise_energy = real
    return load, motors, entries, captured["calls"]


def test_energy_objective_is_the_pyomo_templates(energy_data):
    """The fast route minimises the template's objective: equal to Pyomo's own value to 1e-13."""
    import pyomo.core as pyo

    load, _, _, calls = energy_data
    template = pd.energy_template(load.omega_dot_l, load.omega_l, load.A, load.cycle_time_s)
    for d, lo, hi, _start, _grid in calls:
        for p in range(lo.size):
            for name in pd.ENERGY_PARAMETERS:
                template.params[name].set_value(float(getattr(d, name)[p]))
            for b in np.geomspace(lo[p], hi[p], 5):
                template.beta.set_value(float(b))
                ours = float(fast.energy_objective(d.take(np.array([p])), np.array([b]))[0])
                assert ours == pytest.approx(pyo.value(template.model.obj), rel=1e-13)


def test_energy_derivatives_against_finite_differences(energy_data):
    _, _, _, calls = energy_data
    d, lo, hi, _start, _grid = calls[1]  # total energy: the inverter's linear current term too
    x = np.sqrt(lo * hi)
    g, h = fast._energy_terms(d, x, 1)
    for k in (1e-5, 2e-5):
        step = k * x
        fp, fm = fast.energy_objective(d, x + step), fast.energy_objective(d, x - step)
        np.testing.assert_allclose(g, (fp - fm) / (2 * step), rtol=1e-6)
        gp, gm = fast._energy_terms(d, x + step, 1)[0], fast._energy_terms(d, x - step, 1)[0]
        np.testing.assert_allclose(h, (gp - gm) / (2 * step), rtol=1e-5)


def test_energy_optimum_is_a_stationary_point_or_a_bound(energy_data):
    """At every energy optimum f' = 0 to rounding, or the optimum is a bound and f' points outwards."""
    _, _, entries, calls = energy_data
    for d, lo, hi, start, _grid in calls:
        res = fast.minimise_energy(d, lo, hi, start, _grid)
        g, h = fast._energy_terms(d, res.beta, 1)
        scale = np.abs(fast.energy_objective(d, res.beta)) / res.beta
        inner = (res.beta > lo) & (res.beta < hi)
        assert np.all(np.abs(g[inner]) <= 1e-9 * scale[inner])
        assert np.all(h[inner] > 0.0)  # a minimum
        assert np.all(g[res.beta == hi] <= 0.0) and np.all(g[res.beta == lo] >= 0.0)
    assert sum(e.beta_e_tot is not None for e in entries) >= 10


def test_energy_cell_without_a_sign_change_is_not_certified(energy_data):
    """A start whose downhill cell holds no minimum (not the best of its grid) is left to Ipopt."""
    _, _, _, calls = energy_data
    d, lo, hi, start, grid = calls[0]
    p = np.array([0])
    sub = d.take(p)
    res = fast.minimise_energy(sub, lo[p], hi[p], start[p], [grid[0]])
    b_opt = res.beta[0]
    # a start far left of the optimum with a cell that ends before it: f' < 0 at both ends
    s0, s1 = lo[0], 0.5 * (lo[0] + b_opt)
    assert lo[0] < b_opt < hi[0]
    assert fast._energy_terms(sub, np.array([s1]), 1)[0][0] < 0.0  # f' < 0 at both ends of [s0, s1]
    bad = fast.minimise_energy(sub, lo[p], hi[p], np.array([s0]), [np.array([s0, s1])])
    assert not bad.ok[0] and np.isnan(bad.beta[0])
    # a cell whose ends do not show the sign change of f' inside it (f' < 0 < f' < 0 ...) is searched
    # on a sub-grid: here the cell [s0, hi] with f'(hi) forced negative by a tighter upper bound
    good = fast.minimise_energy(sub, lo[p], hi[p], np.array([s0]), [np.array([s0, hi[0]])])
    assert good.ok[0] and good.beta[0] == pytest.approx(b_opt, rel=1e-14)


# --------------------------------------------------------------------------- peak torque
def test_peak_bisection_against_a_brute_force_scan():
    """Random loads with samples of both signs (kinks and stationary minima): the bisection's peak is
    never above a dense scan's and its ratio agrees with the scan's to the scan's resolution."""
    rng = np.random.default_rng(11)
    P, N = 12, 300
    c = rng.normal(size=(P, N)) * rng.uniform(0.1, 3.0, (P, 1))
    a = rng.normal(size=N) + 0.3
    lo, hi = np.full(P, 0.05), np.full(P, 20.0)
    res = fast.minimise_peak(c, a, lo, hi)
    grid = np.geomspace(0.05, 20.0, 20001)
    for p in range(P):
        F = np.max(np.abs(grid[:, None] * c[p] + a / grid[:, None]), axis=1)
        j = int(np.argmin(F))
        assert res.objective[p] <= F[j] * (1 + 1e-15)
        assert res.beta[p] == pytest.approx(grid[j], rel=2e-3)
        fine = np.geomspace(grid[max(j - 1, 0)], grid[min(j + 1, grid.size - 1)], 2001)
        Ff = np.max(np.abs(fine[:, None] * c[p] + a / fine[:, None]), axis=1)
        assert res.objective[p] <= Ff.min() * (1 + 1e-15)


def test_peak_on_the_bounds_and_the_stationary_point():
    """Pure inertia (c, a of one sign): max |M| = |c| b + |a| / b, minimum sqrt(a / c) (sec. 4.3.5)."""
    c = np.array([[2.0, 1.0], [2.0, 1.0], [2.0, 1.0]])
    a = np.array([8.0, 1.0])
    res = fast.minimise_peak(c, a, np.array([0.5, 3.0, 0.1]), np.array([10.0, 10.0, 1.0]))
    np.testing.assert_allclose(res.beta, [2.0, 3.0, 1.0], rtol=1e-15)
    np.testing.assert_allclose(res.objective, [8.0, 6.0 + 8.0 / 3.0, 10.0], rtol=1e-15)
    assert res.on_bound == 2


def test_objective_curve_agrees_with_the_fast_peak():
    """The chart's peak curve (objective_curve) at the fast optimum is the reported m_peak_nm."""
    from conftest import inertia_cycloidal_load
    from test_discrete import energy_load, energy_motors

    load, motors = energy_load(inertia_cycloidal_load), energy_motors()
    for m, e in zip(motors, discrete_selection(load, motors, Settings()), strict=True):
        assert float(objective_curve(load, m, "peak_torque", np.array([e.beta_peak]))[0]) == e.m_peak_nm


def test_newton_reports_problems_it_did_not_converge():
    """f' not finite (e.g. an energy evaluated past saturation): not converged, so not certified."""

    def deriv(x):
        g = np.where(np.arange(x.size) == 0, x - 2.0, np.nan)
        return g, np.ones_like(x)

    x, _it, converged = fast._newton(deriv, np.array([1.0, 1.0]), np.array([0.5, 0.5]), np.array([4.0, 4.0]))
    assert converged.tolist() == [True, False]
    assert x[0] == 2.0


def test_energy_terms_in_blocks_are_the_same_numbers(energy_data, monkeypatch):
    """Long cycles are evaluated in (problems x samples) blocks: the same values bit for bit."""
    _, _, _, calls = energy_data
    d, lo, hi, _start, _grid = calls[1]
    x = np.sqrt(lo * hi)
    whole = [fast._energy_terms(d, x, k) for k in (0, 1)]
    monkeypatch.setattr(fast, "_CHUNK", 2 * d.weight.size + 1)  # two problems per block
    for k, ref in zip((0, 1), whole, strict=True):
        for got, want in zip(fast._energy_terms(d, x, k), ref, strict=True):
            np.testing.assert_array_equal(got, want)


def test_fast_route_builds_the_ipopt_backend_only_when_it_hands_a_problem_over(monkeypatch):
    from conftest import inertia_cycloidal_load
    from test_discrete import energy_load, energy_motors

    load, motors = energy_load(inertia_cycloidal_load), energy_motors()[7:10]
    built = []
    real = dm.get_solver

    def counting(*a, **k):
        built.append(1)
        return real(*a, **k)

    monkeypatch.setattr(dm, "get_solver", counting)
    discrete_selection(load, motors, Settings(), method="fast")
    assert built == []
    real_moments = fast.minimise_moments

    def refuse(*a, **k):
        r = real_moments(*a, **k)
        return fast.FastResult(r.beta, np.zeros_like(r.ok), r.objective, r.iterations, r.termination, 0)

    monkeypatch.setattr(fast, "minimise_moments", refuse)
    entries = discrete_selection(load, motors, Settings(), method="fast")
    assert built == [1]  # once, for every hand-over of the call
    assert all(e.beta_rms is not None for e in entries)
    rms_routes = {s.report.route for e in entries for s in e.solver if s.objective == "rms_torque"}
    assert rms_routes <= {"executable", "casadi"}


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_peak_candidate_pruning_changes_nothing(seed, monkeypatch):
    """After some bisections only the samples that can be the largest |M_k| in the bracket are kept:
    the same optima and peaks bit for bit as the bisection over every sample."""
    rng = np.random.default_rng(seed)
    P, N = 9, 3000
    t = np.linspace(0.0, 1.0, N, endpoint=False)
    c = np.sin(2 * np.pi * t * rng.integers(1, 4, (P, 1))) * rng.uniform(0.2, 3.0, (P, 1)) + 0.05 * rng.normal(
        size=(P, N)
    )
    a = 0.8 * np.cos(2 * np.pi * t) + 0.3 + np.where(t > 0.7, 2.0, 0.0) + 0.02 * rng.normal(size=N)
    lo, hi = np.full(P, 0.02), np.full(P, 50.0)
    pruned = fast.minimise_peak(c, a, lo, hi)
    monkeypatch.setattr(fast, "_PEAK_PRUNE_AFTER", 10**9)
    every = fast.minimise_peak(c, a, lo, hi)
    np.testing.assert_array_equal(pruned.beta, every.beta)
    np.testing.assert_array_equal(pruned.objective, every.objective)
    kept_c, _ = fast._peak_candidates(c, np.broadcast_to(a, c.shape), lo * 0 + pruned.beta * 0.999, pruned.beta * 1.001)
    assert kept_c.shape[1] < N // 10  # the pruning does prune near the optimum
