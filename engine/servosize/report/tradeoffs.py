"""The report's trade-off pages (issue 14): Pareto plot and suggestions per axis, the machine BOM.

``tradeoff_view(outcome, add_figure, fmt)`` builds the view model of template
``templates/report/tradeoffs.html.j2`` (strings already formatted; the template autoescapes
user text); ``pareto_figure`` draws the feasible pairs over the two leading criteria with the
front highlighted, the suggestions numbered and the selected pair marked.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from servosize.report.pool import figure_axes
from servosize.results import ProjectOutcome

__all__ = ["pareto_figure", "tradeoff_view"]

_UNIT_SUFFIX = {"1": "", None: ""}
_SCALE = {"rms_margin": (100.0, "%"), "peak_margin": (100.0, "%")}


def _axis_label(c: dict[str, Any]) -> str:
    _, unit = _SCALE.get(c["key"], (1.0, c.get("unit")))
    unit = _UNIT_SUFFIX.get(unit, unit)
    sense = "higher is better" if c["sense"] == "max" else "lower is better"
    return f"{c['key'].replace('_', ' ')}{f' [{unit}]' if unit else ''} ({sense})"


def pareto_figure(axis_json: dict[str, Any], trade: Any) -> Figure | None:
    """Feasible pairs over the two leading criteria: front, suggestions, selected pair.

    Parameters
    ----------
    axis_json : dict
        The axis' results.json entry (``best``, ``suggestions``, ``trade_off``).
    trade : selection.trade_offs.AxisTradeOff
        The axis' trade-offs (criteria values of every pair, Pareto layers).

    Returns
    -------
    matplotlib.figure.Figure or None
        None with fewer than two criteria or no feasible pair with both values.
    """
    crit = (axis_json.get("trade_off") or {}).get("criteria") or []
    if trade is None or len(crit) < 2:
        return None
    cx, cy = crit[0], crit[1]
    x, y = trade.values[cx["key"]], trade.values[cy["key"]]
    rank = trade.pareto_rank
    ok = np.isfinite(rank) & np.isfinite(x) & np.isfinite(y)
    if not ok.any():
        return None
    sx, sy = _SCALE.get(cx["key"], (1.0, None))[0], _SCALE.get(cy["key"], (1.0, None))[0]
    fig, ax = figure_axes("pareto", 6.7, 3.8, {"left": 0.12, "right": 0.97, "bottom": 0.17, "top": 0.9})
    front = ok & (rank == 0)
    ax.scatter(x[ok & ~front] * sx, y[ok & ~front] * sy, s=10, color="#b0b0b0", label="feasible pairs", zorder=2)
    order = np.argsort(x[front])
    ax.plot(
        x[front][order] * sx,
        y[front][order] * sy,
        "o-",
        ms=4,
        lw=0.8,
        color="#1f77b4",
        label="Pareto front (all criteria)",
        zorder=3,
    )
    for k, s in enumerate(axis_json.get("suggestions") or [], start=1):
        p = s["pair"]
        if np.isfinite(x[p]) and np.isfinite(y[p]):
            ax.annotate(str(k), (x[p] * sx, y[p] * sy), xytext=(4, 4), textcoords="offset points", fontsize=7)
    best = axis_json.get("best")
    if best:
        sweep = axis_json.get("sweep") or []
        i = next((p for p, e in enumerate(sweep) if e.get("rank") == 1), None)
        if i is not None and np.isfinite(x[i]) and np.isfinite(y[i]):
            ax.scatter([x[i] * sx], [y[i] * sy], s=90, marker="*", color="#d62728", label="selected pair", zorder=4)
    ax.set_xlabel(_axis_label(cx), fontsize=8)
    ax.set_ylabel(_axis_label(cy), fontsize=8)
    ax.set_title("Trade-off of the feasible pairs (numbers: suggestions)", fontsize=9)
    ax.grid(True, lw=0.3)
    ax.tick_params(labelsize=7)
    ax.legend(fontsize=7, loc="best")
    if len(crit) > 2:
        fig.text(0.12, 0.01, "front over all criteria: " + ", ".join(c["key"] for c in crit), fontsize=6)
    return fig


def _value(c: dict[str, Any], v: Any, fmt: Callable[..., str]) -> str:
    if v is None:
        return "n/a"
    scale, _ = _SCALE.get(c["key"], (1.0, None))
    return fmt(v * scale)


def tradeoff_view(
    outcome: ProjectOutcome, add_figure: Callable[[str, Callable[[], Any], str], Any], fmt: Callable[..., str]
) -> dict[str, Any] | None:
    """The view model of the trade-off pages, or None when no axis has suggestions and there is no BOM."""
    axes = []
    for k, a in enumerate(outcome.axes, start=1):
        j = a.json
        sug = j.get("suggestions") or []
        if not sug:
            continue
        crit = (j.get("trade_off") or {}).get("criteria") or []
        heads = [_axis_label(c).split(" (")[0] for c in crit]
        rows = [
            {
                "rank": str(r),
                "motor": str(s["motor"]),
                "gearbox": str(s["gearbox"]),
                "beta": fmt(s["beta"]),
                "score": fmt(s["score"], 3),
                "layer": str(s["pareto_rank"]),
                "cells": [_value(c, s["criteria"].get(c["key"]), fmt) for c in crit],
                "why": "; ".join(s["reasons"]),
            }
            for r, s in enumerate(sug, start=1)
        ]
        weights = ", ".join(f"{c['key']} {c['weight']:g}" for c in crit)
        figure = add_figure(
            f"axis{k}-pareto",
            lambda j=j, t=a.trade_off: pareto_figure(j, t),
            "Feasible pairs over the two leading criteria; the front is non-dominated over all criteria.",
        )
        axes.append(
            {"axis": str(j.get("axis", "")), "heads": heads, "rows": rows, "weights": weights, "figure": figure}
        )
    bom = outcome.json.get("bom") or {}
    lines = [
        {
            "kind": str(x["kind"]),
            "part": str(x["part"]),
            "qty": str(x["quantity"]),
            "axes": ", ".join(str(a) for a in x["axes"]),
            "unit_price": "n/a" if x["unit_price"] is None else f"{fmt(x['unit_price'])} {x['currency'] or ''}".strip(),
            "line_price": "n/a" if x["line_price"] is None else f"{fmt(x['line_price'])} {x['currency'] or ''}".strip(),
            "mass": "n/a" if x["line_mass_kg"] is None else fmt(x["line_mass_kg"]),
        }
        for x in bom.get("lines", [])
    ]
    totals = bom.get("totals") or {}
    price_total = ", ".join(f"{fmt(v)} {cur}" for cur, v in sorted((totals.get("price") or {}).items())) or "n/a"
    mass_total = fmt(totals["mass_kg"]) if totals.get("mass_kg") is not None else "n/a (a part has no mass)"
    if not axes and not lines:
        return None
    return {
        "axes": axes,
        "bom": lines,
        "price_total": price_total,
        "mass_total": mass_total,
        "unselected": ", ".join(str(a) for a in bom.get("unselected", [])),
    }
