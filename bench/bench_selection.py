"""Benchmark of the selection routes: exact sweep, discrete method (Pyomo/Ipopt), scipy side by side.

Run: ``.venv/bin/python bench/bench_selection.py [--no-append] [--discrete-only]``. Prints the figures
and adds them to ``bench/RESULTS.md`` (section "Selection", above the ``make bench`` generated section).

- sweep: 200 motors x 100 gearboxes x 2000 samples (target <= 2 s), without and with the
  flipped variants (sec. 5.2.1, then 200 x 200 mounted gearboxes);
- discrete: the 17 motors of thesis Table 4.2 (with a made-up winding resistance and an
  inverter so that every objective runs), all objectives, solver time included (issue 16 target <= 0.3 s),
  both routes (``fast``, the default, and ``ipopt``), median of 5, wall and CPU; ``--discrete-only``
  runs this part alone;
- the same discrete problems with ``scipy.optimize.minimize_scalar`` (bounded Brent from the same
  coarse-grid bracket), time ratio and agreement.
"""

from __future__ import annotations

import argparse
import csv
import datetime as dt
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import minimize_scalar

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from conftest import inertia_cycloidal_load  # noqa: E402
from servosize.electrical import RPM, InverterModel, MotorModel  # noqa: E402
from servosize.mechanics.gearbox_load import GearboxLoad  # noqa: E402
from servosize.selection import discrete as dm  # noqa: E402
from servosize.selection.discrete import discrete_selection, objective_curve  # noqa: E402
from servosize.selection.solver import get_solver  # noqa: E402
from servosize.selection.sweep import sweep_pairs  # noqa: E402
from servosize.spec import GearboxSpec, Settings  # noqa: E402
from servosize.workbook.json_writer import best_json, sweep_json  # noqa: E402

THESIS = Path("/work/shared/data/thesis/elau-sh-motors.csv")
INV = InverterModel("inv", I_max_a=40.0, f_s_hz=10e3, k_i0_w=5.0, k_i1_w_a=1.2, k_i2_w_a2=0.3)


def case_load(samples: int = 2000) -> GearboxLoad:
    """Sec. 4.3.4's moments (nu = 8.2e4 W/s, J_L = 1.247e-3 kg m^2) plus friction and a sine torque."""
    unit = inertia_cycloidal_load(1.247e-3, 1.0, 0.06, 0.12, samples)
    base = inertia_cycloidal_load(1.247e-3, float(np.sqrt(8.2e4 / unit.moments().nu_w_per_s)), 0.06, 0.12, samples)
    A = base.A + 0.02 * base.omega_l + 0.8 * np.sin(2 * np.pi * base.t_s / 0.12) + 0.3
    return GearboxLoad(base.t_s, base.cycle_time_s, base.theta_l, base.omega_l, base.omega_dot_l, A)


def thesis_motors() -> list[MotorModel]:
    out = []
    with THESIS.open() as fh:
        for r in csv.DictReader(fh):
            M_n = float(r["M_n [N m]"])
            k1, kf1 = float(r["k_t1 [N m/A]"]), float(r["k_f1 [W/rpm]"]) / RPM
            out.append(
                MotorModel(
                    name=r["Index"],
                    J_m_kg_m2=float(r["J_m [kg cm^2]"]) * 1e-4,
                    M_n_nm=M_n,
                    k_t_nm_a=k1,
                    k_t1=k1,
                    k_t2=float(r["k_t2 [N m/A^2]"]),
                    R_pp_ohm=8.0 / M_n,
                    k_f1=kf1,
                    k_f2=0.0,
                    k_f1_linear=kf1,
                    k_f2_linear=0.0,
                    inverter=INV,
                )
            )
    return out


def synthetic_catalogs(n_motors: int, n_gearboxes: int) -> tuple[list[MotorModel], list[GearboxSpec]]:
    rng = np.random.default_rng(7)
    M_n = np.geomspace(0.3, 60.0, n_motors)
    motors = [
        MotorModel(
            name=f"m{i}",
            J_m_kg_m2=float(1.3e-5 * m**1.45 * rng.uniform(0.8, 1.2)),
            M_n_nm=float(m),
            M_max_nm=float(3.2 * m),
            omega_max_rad_s=float(6000 * RPM if m < 10 else 3000 * RPM),
            k_t1=float(0.6 + 0.05 * m),
            k_t2=float(-0.002 * rng.uniform(0.5, 1.5)),
            R_pp_ohm=float(8.0 / m),
            k_f1=float(1e-3 * m),
            k_f2=float(1e-7 * m),
            inverter=INV,
        )
        for i, m in enumerate(M_n)
    ]
    ratios = np.geomspace(1.0, 30.0, n_gearboxes)
    gearboxes = [
        GearboxSpec(
            f"g{k}",
            float(r),
            J_in_kg_m2=float(2e-5 / np.sqrt(r)),
            eta=0.97 if r < 10 else 0.94,
            n_in_max_rad_s=float(6000 * RPM),
            M_out_max_nm=200.0,
        )
        for k, r in enumerate(ratios)
    ]
    return motors, gearboxes


def best_of(fn, repeat: int = 3) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def bench_sweep() -> list[str]:
    load = case_load(2000)
    motors, gearboxes = synthetic_catalogs(200, 100)
    lines = []
    for flipped in (False, True):
        settings = Settings(objective="total_energy", allow_flipped_gearboxes=flipped)
        t, res = best_of(lambda settings=settings: sweep_pairs(load, motors, gearboxes, settings), 3)
        t_json, _ = best_of(lambda res=res: sweep_json(res.table()), 1)
        lines.append(
            f"- sweep 200 motors x 100 gearboxes{' (+100 flipped)' if flipped else ''} x 2000 samples "
            f"= {res.pairs} pairs: {t:.3f} s (target <= 2 s); feasible {int(res.feasible.sum())}, "
            f"best {best_json(res.table())['motor']}/{best_json(res.table())['gearbox']}; as_json {t_json:.2f} s"
        )
    return lines


def scipy_discrete(load: GearboxLoad, motors: list[MotorModel], entries) -> tuple[float, dict]:
    """The same 1-D problems with bounded Brent, bracketed by the same coarse grid as Ipopt's start."""
    keys = {"rms_torque": "beta_rms", "motor_energy": "beta_e_mot", "motor_energy_linear": "beta_e_mot_linear",
            "total_energy": "beta_e_tot", "peak_torque": "beta_peak"}  # fmt: skip
    out: dict[str, list[tuple[float, float]]] = {k: [] for k in keys}
    t0 = time.perf_counter()
    for m, e in zip(motors, entries, strict=True):
        lo, hi = (e.beta_min, e.beta_max) if e.feasible else (e.beta_rms / 100, e.beta_rms * 100)
        for objective in keys:
            if objective in ("motor_energy", "total_energy") and not e.feasible:
                continue

            def f(b, m=m, objective=objective):
                v = objective_curve(load, m, objective, np.atleast_1d(b))
                return np.where(np.isfinite(v), v, np.inf)

            grid = np.geomspace(lo, hi, 96)
            i = int(np.argmin(f(grid)))
            a, b = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
            r = minimize_scalar(lambda x, f=f: float(f(x)[0]), bounds=(a, b), method="bounded",
                                options={"xatol": 1e-10 * b})  # fmt: skip
            out[objective].append((float(r.x), float(r.fun)))
    return time.perf_counter() - t0, out


def _median_runs(fn, runs: int = 5) -> tuple[float, float, object]:
    """Median wall and CPU time (``time.process_time``) of ``runs`` calls, and the last result."""
    wall, cpu, out = [], [], None
    for _ in range(runs):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return float(np.median(wall)), float(np.median(cpu)), out


DISCRETE_KEYS = {
    "rms_torque": ("beta_rms", "m_rms_nm"),
    "motor_energy": ("beta_e_mot", "e_mot_j"),
    "motor_energy_linear": ("beta_e_mot_linear", "e_mot_linear_j"),
    "total_energy": ("beta_e_tot", "e_tot_j"),
    "peak_torque": ("beta_peak", "m_peak_nm"),
}


def _agreement(ours, theirs) -> list[str]:
    """max |d beta| / beta and the signed objective difference of two lists of entries, per objective."""
    out = []
    for objective, (kb, kv) in DISCRETE_KEYS.items():
        pairs = [(a, b) for a, b in zip(ours, theirs, strict=True) if getattr(a, kb) is not None]
        if not pairs:
            continue
        db = max(abs(getattr(a, kb) - getattr(b, kb)) / getattr(b, kb) for a, b in pairs)
        dv = [(getattr(a, kv) - getattr(b, kv)) / abs(getattr(b, kv)) for a, b in pairs]
        out.append(f"{objective} {len(pairs)}: |d beta|/beta <= {db:.1e}, d f/|f| {min(dv):+.1e}..{max(dv):+.1e}")
    return out


def bench_discrete(runs: int = 5) -> list[str]:
    load = case_load(2000)
    motors = thesis_motors()
    backend = get_solver()
    timings = {}
    for route in ("fast", "ipopt"):
        discrete_selection(load, motors[:1], Settings(), solver=backend, method=route)  # import/JIT warm-up
        timings[route] = _median_runs(
            lambda route=route: discrete_selection(load, motors, Settings(), solver=backend, method=route), runs
        )
    t_sep, _ = best_of(
        lambda: discrete_selection(load, motors, Settings(), solver=backend, joint=False, method="ipopt"), 1
    )
    lines = []
    for route, (wall, cpu, entries) in timings.items():
        solves: dict[str, float] = {}
        setup = 0.0
        for e in entries:
            for s in e.solver:
                # a joint solve is recorded on each of its motors: count its time once
                solves[s.objective] = solves.get(s.objective, 0.0) + s.report.seconds / s.motors
                setup = max(setup, s.setup_seconds or 0.0)
        per = ", ".join(f"{k} {v:.4f} s" for k, v in solves.items())
        extra = f"; energy template set-up (once per load) {setup:.3f} s" if route == "ipopt" else ""
        lines.append(
            f"- discrete, route {route}, 17 motors x (rms, linear energy, motor energy, total energy, peak), 2000 "
            f"samples: median of {runs} {wall:.3f} s wall, {cpu:.3f} s CPU (target <= 0.3 s)"
            + (f"; Ipopt per motor solved separately {t_sep:.3f} s" if route == "ipopt" else "")
        )
        lines.append(f"  - solver seconds by objective ({per}){extra}")
    fast_entries, ipopt_entries = timings["fast"][2], timings["ipopt"][2]
    lines.append("  - fast against ipopt (as shipped): " + "; ".join(_agreement(fast_entries, ipopt_entries)))
    t_scipy, sp = scipy_discrete(load, motors, fast_entries)
    agree = []
    for objective, (kb, kv) in DISCRETE_KEYS.items():
        ours = [(getattr(e, kb), getattr(e, kv)) for e in fast_entries if getattr(e, kb) is not None]
        theirs = sp[objective]
        db = max(abs(a[0] - b[0]) / b[0] for a, b in zip(ours, theirs, strict=True))
        dv = max((a[1] - b[1]) / abs(b[1]) for a, b in zip(ours, theirs, strict=True))
        agree.append(
            f"{objective} {len(ours)} motors: max |d beta|/beta {db:.1e}, max (f_fast - f_scipy)/|f| {dv:+.1e}"
        )
    lines += [
        f"- same problems with scipy minimize_scalar (bounded, same bracket): {t_scipy:.3f} s; "
        f"time ratio scipy/fast {t_scipy / timings['fast'][0]:.1f}, ipopt/scipy {timings['ipopt'][0] / t_scipy:.1f}",
        *(f"  - {a}" for a in agree),
    ]
    return lines


def bench_joint() -> list[str]:
    """RMS, linear energy and peak of all motors in ONE Pyomo model against one model per objective.

    The problems are separable, so one NLP holds them all (one NL write, one CasADi set-up, one
    Ipopt run); each sub-objective is scaled by its value at the start so that Ipopt's tolerance
    is relative per problem. Agreement with ``discrete_selection``'s optima is printed.
    """
    import pyomo.environ as pyo

    from servosize.selection import pyomo_discrete as pd

    load, motors, backend = case_load(2000), thesis_motors(), get_solver()
    captured: dict[str, list] = {}
    original = pd.solve_batched

    def capture(build, problems, *args):
        captured.setdefault(build.__name__, []).append(list(problems))
        return original(build, problems, *args)

    pd.solve_batched = capture
    try:
        entries = discrete_selection(load, motors, Settings(), solver=backend, method="ipopt")
    finally:
        pd.solve_batched = original
    rms, lin = captured["moment_model"][:2]
    peak = captured["peak_model"][0]
    options = dm._SMALL_OPTIONS

    def one_model():
        m = pyo.ConcreteModel()
        m.mom = pd.moment_model(rms + lin)
        m.pk = pd.peak_model(peak)
        m.mom.obj.deactivate()
        m.pk.obj.deactivate()
        f0 = [p.w * p.start**2 + p.q * p.start + p.s + p.u / p.start**2 for p in rms + lin]
        m.obj = pyo.Objective(
            expr=sum(m.mom.f[i] / abs(f0[i]) for i in m.mom.I) + sum(m.pk.z[i] / peak[i].z_start for i in m.pk.I)
        )
        report = backend.solve(m, options=options)
        n = len(rms)
        return report, {
            "beta_rms": [pyo.value(m.mom.beta[i]) for i in range(n)],
            "beta_e_mot_linear": [pyo.value(m.mom.beta[n + i]) for i in range(len(lin))],
            "beta_peak": [pyo.value(m.pk.beta[i]) for i in range(len(peak))],
        }

    def three_models():
        for build, problems in ((pd.moment_model, rms), (pd.moment_model, lin), (pd.peak_model, peak)):
            backend.solve(build(problems), options=options)

    t_three, _ = best_of(three_models, 3)
    t_one, (report, betas) = best_of(one_model, 3)
    agree = ", ".join(
        f"{k} {max(abs(b - getattr(e, k)) / getattr(e, k) for b, e in zip(v, entries, strict=True)):.1e}"
        for k, v in betas.items()
    )
    return [
        f"- rms + linear energy + peak of the 17 motors in ONE Pyomo model: {t_one:.3f} s against {t_three:.3f} s for "
        f"one model per objective (best of 3; {report.termination}); max |d beta|/beta against discrete_selection: "
        f"{agree}"
    ]


def bench_overhead() -> list[str]:
    """Per-solve overhead of the CasADi route for a 1-variable model of 2000 samples."""
    import pyomo.environ as pyo

    rng = np.random.default_rng(1)
    c, a = rng.normal(size=2000).tolist(), rng.normal(size=2000).tolist()
    backend = get_solver("casadi")
    times = []
    for _ in range(3):
        m = pyo.ConcreteModel()
        m.b = pyo.Var(bounds=(0.1, 10), initialize=1.0)
        m.obj = pyo.Objective(expr=sum((m.b * ci + ai / m.b) ** 2 for ci, ai in zip(c, a, strict=True)))
        backend.solve(m)
        times.append(backend.last_timing)
    t = min(times, key=lambda x: x.total_s)
    return [
        f"- CasADi route, 1 variable x 2000 squared terms: write {t.write_s:.3f} s, import {t.import_s:.3f} s, "
        f"nlpsol build {t.build_s:.3f} s, solve {t.solve_s:.3f} s (total {t.total_s:.3f} s)"
    ]


def append_above_generated(text: str) -> None:
    """Add a section to bench/RESULTS.md above the ``make bench`` generated one (or at the end)."""
    path = ROOT / "bench" / "RESULTS.md"
    marker = "<!-- make bench: begin"
    current = path.read_text(encoding="utf-8")
    at = current.find(marker)
    if at < 0:
        path.write_text(current.rstrip("\n") + "\n\n" + text + "\n", encoding="utf-8")
    else:
        path.write_text(current[:at].rstrip("\n") + "\n\n" + text + "\n\n" + current[at:], encoding="utf-8")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--no-append", action="store_true")
    parser.add_argument("--discrete-only", action="store_true", help="the discrete method only (both routes)")
    args = parser.parse_args()
    if args.discrete_only:
        lines = bench_discrete()
    else:
        lines = [*bench_sweep(), *bench_overhead(), *bench_discrete(), *bench_joint()]
    stamp = dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    load_avg = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    head = (
        f"## Selection ({stamp}, load average {load_avg:.1f} at the end)\n"
        f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python "
        f"{platform.python_version()}, numpy {np.__version__}, Ipopt {get_solver().version}. "
        "`bench/bench_selection.py`, best of 3 where stated; the 2 cores were shared with other work."
    )
    text = "\n".join([head, *lines])
    print(text)
    if not args.no_append:
        append_above_generated(text)


if __name__ == "__main__":
    _ = dm  # the discrete module is exercised through discrete_selection
    main()
