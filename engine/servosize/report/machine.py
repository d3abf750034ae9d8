"""The report's Machine section (issue 12): bus figures, sizing table, phase optimisation.

``machine_view(outcome, add_figure, fmt)`` builds the view model of template
``templates/report/machine.html.j2`` (strings already formatted, user text never markup:
the template autoescapes); ``machine_figure`` draws the bus over the master cycle.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from matplotlib.figure import Figure

from servosize import quantities as q
from servosize.machine.result import MachineResult
from servosize.report.figures import thin
from servosize.report.pool import figure_axes

__all__ = ["machine_figure", "machine_view"]

_C = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#17becf", "#7f7f7f")

DESIGN_NOTE = (
    "Which figure to design with: the periodic state (column 'As used') holds when the motion controller "
    "keeps the axes on their phases (electronic cams on one master, as in a packaging machine); the aligned "
    "bound (column 'Worst case') is what commercial sizers report and holds whatever the phases, e.g. axes "
    "started, jogged or stopped independently. Size the braking resistor's peak power and pulse energy and the "
    "supply's peak for the worst case whenever the phases are not enforced; the mean powers for the periodic state."
)


def machine_figure(m: MachineResult) -> Figure:
    """Axes' DC-side powers and the bus (top), supply and braking resistor (middle), capacitor voltage (bottom)."""
    adjust = {"left": 0.11, "right": 0.97, "bottom": 0.08, "top": 0.97, "hspace": 0.3}
    fig, ax = figure_axes("machine_bus", 6.7, 6.2, adjust, nrows=3, sharex=True)
    t = m.t_s
    for k, (name, p) in enumerate(m.p_axes_w.items()):
        ax[0].plot(*thin(t, p), lw=0.9, color=_C[(k + 2) % len(_C)], label=f"p_dc {name}")
    if m.p_bus_given_w is not None:
        ax[0].plot(*thin(t, m.p_bus_given_w), lw=1.0, ls="--", color="#7f7f7f", label="p_bus, phases as given")
    ax[0].plot(*thin(t, m.p_bus_w), lw=1.4, color="k", label="p_bus" + (", phases optimised" if m.optimisation else ""))
    ax[0].set_ylabel("P [W]", fontsize=8)
    ax[1].plot(*thin(t, m.p_supply_w), lw=1.2, color=_C[0], label="supply")
    ax[1].plot(*thin(t, m.p_brake_w), lw=1.2, color=_C[1], label="braking resistor")
    ax[1].set_ylabel("P [W]", fontsize=8)
    ax[2].plot(*thin(t, m.u_bus_v), lw=1.2, color=_C[0], label="U_bus")
    for u, label in ((m.bus.get("u_nom_v"), "U_nom"), (m.bus.get("u_max_v"), "U_max")):
        if u is not None:
            ax[2].axhline(u, lw=0.8, ls="--", color="#7f7f7f")
            ax[2].annotate(label, (t[0] if len(t) else 0.0, u), fontsize=6, va="bottom")
    ax[2].set_ylabel("U [V]", fontsize=8)
    ax[2].set_xlabel("t [s] (master cycle)", fontsize=8)
    for a in ax:
        a.grid(True, lw=0.3)
        a.tick_params(labelsize=7)
        a.legend(fontsize=6, loc="best", ncols=2)
    return fig


def _row(label: str, unit: str, used: Any, worst: Any, fmt: Callable[[Any], str]) -> dict[str, str]:
    return {"name": label, "unit": unit, "used": fmt(used), "worst": fmt(worst)}


def _selection(title: str, sel: Any, fmt: Callable[[Any], str]) -> dict[str, Any]:
    row = sel.selected or {}
    facts = []
    for key, label, unit in (
        ("resistance_ohm", "R", "ohm"),
        ("continuous_w", "continuous power", "W"),
        ("peak_w", "peak power", "W"),
        ("pulse_energy_j", "pulse energy", "J"),
        ("capacitance_f", "DC-link capacitance", "F"),
    ):
        if key in row:
            facts.append(f"{label} {fmt(row.get(key))} {unit}")
    return {
        "title": title,
        "name": str(row.get("name") or "none"),
        "facts": "; ".join(facts),
        "reason": str(sel.reason),
        "source": str(row.get("source") or ""),
        "catalog": str(sel.catalog),
    }


def machine_view(
    m: MachineResult | None, add_figure: Callable[[str, Callable[[], Any], str], Any], fmt: Callable[[Any], str]
) -> dict[str, Any] | None:
    """The template's ``machine`` (None without a machine result)."""
    if m is None:
        return None
    rows = [_row(x.label, x.unit or "", m.figures.get(x.key), m.worst_case.get(x.key), fmt) for x in q.MACHINE_FIGURES]
    rows.append(_row("energy balance", "J", m.energy_balance_j, m.worst_case.get("energy_balance_j"), fmt))
    rows.append(_row("largest braking pulse", "J", m.duty.pulse_energy_j, None, fmt))
    opt = m.optimisation
    phases = []
    names = list(m.phases_s)
    for i, name in enumerate(names):
        given = opt.phases_before_s[i] if opt is not None else m.phases_s[name]
        free = opt is not None and i in opt.free
        phases.append(
            {"axis": str(name), "given": fmt(given), "used": fmt(m.phases_s[name]), "free": "yes" if free else "no"}
        )
    optimisation = None
    if opt is not None:
        optimisation = {
            "objective": opt.objective.replace("_", " "),
            "braking_before": fmt(opt.braking_before_j),
            "braking_after": fmt(opt.braking_after_j),
            "peak_before": fmt(opt.supply_peak_before_w),
            "peak_after": fmt(opt.supply_peak_after_w),
            "evaluations": str(opt.evaluations),
        }
    bus = m.bus
    return {
        "figure": add_figure("machine_bus", lambda: machine_figure(m), "The common DC bus over one master cycle."),
        "rows": rows,
        "resistor": _selection("Braking resistor", m.resistor, fmt),
        "supply": _selection("Supply", m.supply, fmt),
        "bus": (
            f"U_nom {fmt(bus.get('u_nom_v'))} V, U_max {fmt(bus.get('u_max_v'))} V, "
            f"C {fmt(bus.get('capacitance_f'))} F "
            f"({bus.get('capacitance_origin', '')}), E_cap = C (U_max^2 - U_nom^2) / 2 = {fmt(bus.get('e_cap_j'))} J; "
            f"supply {'regenerative' if bus.get('regenerative') else 'not regenerative'}; "
            f"{bus.get('samples')} samples over the master cycle of {fmt(m.figures.get('cycle_time_s'))} s."
        ),
        "phases": phases,
        "optimisation": optimisation,
        "notes": [str(n) for n in m.notes],
        "design_note": DESIGN_NOTE,
    }
