"""The report's Motion-law optimisation section (issue 15).

``motion_view(outcome, add_figure, fmt)`` builds the view model of template
``templates/report/motion_opt.html.j2`` (strings already formatted; user text never markup: the
template autoescapes); ``motion_figure`` draws both laws: position, speed, acceleration and the
selected pair's motor torque over one cycle.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from matplotlib.figure import Figure

from servosize import quantities as q
from servosize.report.figures import thin
from servosize.report.pool import figure_axes

__all__ = ["motion_figure", "motion_view"]


def motion_figure(curves: Any, axis: str) -> Figure:
    """p, v, a of the law and the motor torque M, as given (dashed) and optimised (solid)."""
    adjust = {"left": 0.12, "right": 0.97, "bottom": 0.07, "top": 0.97, "hspace": 0.28}
    fig, ax = figure_axes("motion", 6.7, 6.8, adjust, nrows=4, sharex=True)
    u = curves.unit
    t = curves.t_s
    for k, (key, label) in enumerate((("p", f"p [{u}]"), ("v", f"v [{u}/s]"), ("a", f"a [{u}/s^2]"), ("M", "M [N m]"))):
        ax[k].plot(*thin(t, curves.before[key]), lw=1.0, ls="--", color="#7f7f7f", label="as given")
        ax[k].plot(*thin(t, curves.after[key]), lw=1.3, color="#1f77b4", label="optimised")
        ax[k].set_ylabel(label, fontsize=8)
        ax[k].grid(True, lw=0.3)
        ax[k].tick_params(labelsize=7)
    ax[0].legend(fontsize=7, loc="best")
    ax[3].set_xlabel(f"t [s] (axis {axis}; M: motor torque of the pair, eq. 4.1)", fontsize=8)
    return fig


def motion_view(
    outcome: Any, add_figure: Callable[[str, Callable[[], Any], str], Any], fmt: Callable[[Any], str]
) -> list[dict[str, Any]]:
    """One entry per axis whose law was optimised (empty list: the section is left out)."""
    out = []
    for k, a in enumerate(outcome.axes, start=1):
        mo = a.json.get("motion_optimisation")
        curves = getattr(a, "motion_opt", None)
        if not mo or curves is None:
            continue
        name = str(a.json.get("axis"))
        solver = mo.get("solver") or {}
        segments = [
            {
                "index": str(i + 1),
                "law": str(law),
                "before": fmt(t0),
                "after": fmt(t1),
                "shape": ", ".join(fmt(c) for c in params) or "-",
            }
            for i, (law, t0, t1, params) in enumerate(
                zip(mo["laws"], mo["durations_before_s"], mo["durations_s"], mo["law_params"], strict=True)
            )
        ]
        pair = mo.get("pair_after") or {}
        out.append(
            {
                "axis": name,
                "pair": f"{mo.get('motor')} + {mo.get('gearbox')}",
                "objective": str(mo.get("objective", "")).replace("_", " "),
                "unit": q.OBJECTIVE_UNIT.get(mo.get("objective")) or "",
                "before": fmt(mo.get("objective_before")),
                "after": fmt(mo.get("objective_after")),
                "saving": fmt(mo.get("saving_pct")),
                "segments": segments,
                "solver": (
                    f"{solver.get('name')} {solver.get('method')}, {solver.get('starts')} start(s), "
                    f"{solver.get('evaluations')} evaluations, {fmt(solver.get('seconds'))} s "
                    f"(limit {fmt(solver.get('time_limit_s'))} s): {solver.get('termination')}"
                ),
                "feasible": "yes" if pair.get("feasible") else "no",
                "violations": ", ".join(pair.get("violations") or []) or "none",
                "reselected": bool(mo.get("reselected")),
                "best_after": mo.get("best_after") or {},
                "figure": add_figure(
                    f"motion_opt_{k}",
                    lambda curves=curves, name=name: motion_figure(curves, name),
                    f"Axis {name}: the motion law as given and optimised, and the motor torque of the pair.",
                ),
            }
        )
    return out
