"""View models of the report's review sections: selection case, checks, assumptions, machine summary.

Plain functions from result data (``AxisOutcome.review``, ``results.json``) to rows of
already formatted text, every number with its unit. One display convention for the whole
report (``UNITS_NOTE``): SI, except speeds in rpm; margins in percent of the limit.
"""

from __future__ import annotations

import math
import unicodedata
from collections.abc import Mapping, Sequence
from typing import Any

from servosize.quantities import RAD_S_TO_RPM

__all__ = [
    "CHECK_LABELS",
    "UNITS_NOTE",
    "assumptions_view",
    "checks_rows",
    "listing",
    "machine_summary",
    "quantity",
    "selection_view",
    "verdict_line",
]

UNITS_NOTE = (
    "Units: SI throughout (N m, kg m^2, A, W, J, s), except speeds, which are in rpm (n) wherever they are "
    "shown, and angular accelerations in rad/s^2. Every number carries its unit; [-] marks a pure number. "
    "A margin is the fraction of a limit left unused, 1 - value / limit, in percent: negative means violated."
)

# check name -> (label, symbol of value, symbol of limit, source)
CHECK_LABELS: dict[str, tuple[str, str, str, str]] = {
    "rms_torque": ("RMS torque", "M_rms", "M_n", "Tab. 4.1"),
    "peak_torque": ("peak torque", "M_peak", "M_max", "eq. 4.5"),
    "speed": ("maximum speed", "n_m,max", "n_max", "Tab. 4.1"),
    "saturation": ("torque-current saturation", "M_peak", "M_sat", "eq. 3.20"),
    "gearbox_speed": ("gearbox input speed", "n_in", "n_in,max", "catalog"),
    "gearbox_torque": ("gearbox output torque", "M_out", "M_out,max", "catalog"),
    "inverter_current": ("inverter current", "I_peak", "I_max", "sec. 5.6.1"),
    "thermal": ("winding temperature rise", "dT_w,max", "dT_max", "thermal model"),
    "rms_torque_at_speed": ("continuous-duty (S1) curve", "M_rms", "M_S1(n_rms)", "eq. 3.37"),
    "inertia_ratio": ("inertia ratio", "J_load/J_m", "limit", "settings"),
    "rms_speed": ("RMS speed vs rated", "n_rms", "n_n", "rated"),
}
_UNITS = {
    "torque": "N m",
    "speed": "rpm",
    "current": "A",
    "ratio": "-",
    "power": "W",
    "energy": "J",
    "temperature_rise": "K",
}
_STATUS_TEXT = {
    "pass": "pass",
    "fail": "FAIL",
    "warning": "warning",
    "not checked": "not checked",
    "not requested": "not requested",
}


def _num(value: Any) -> float | None:
    if value is None or isinstance(value, bool | str):
        return None
    try:
        f = float(value)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def _fmt(f: float, digits: int = 4) -> str:
    if f != 0 and (abs(f) >= 1e7 or abs(f) < 1e-3):
        return f"{f:.{digits - 1}e}"
    if abs(f) >= 10**digits:
        return f"{f:.0f}"
    return f"{f:.{digits}g}"


def quantity(value: Any, unit: str, *, factor: float = 1.0, digits: int = 4) -> str:
    """``value x factor`` with ``digits`` significant digits and its unit: ``2.261 N m``; ``–`` if missing."""
    f = _num(value)
    if f is None:
        return "\u2013"
    text = _fmt(f * factor, digits)
    return f"{text} {unit}" if unit and unit != "-" else text


def _speed(value_rad_s: Any) -> str:
    return quantity(value_rad_s, "rpm", factor=RAD_S_TO_RPM)


def pct(value: Any) -> str:
    """A fraction as percent: ``0.017`` -> ``1.7 %``."""
    f = _num(value)
    return "\u2013" if f is None else f"{100 * f:.1f} %"


def display(q: str, value: Any) -> str:
    unit = _UNITS.get(q, "")
    return quantity(value, unit, factor=RAD_S_TO_RPM if q == "speed" else 1.0)


def check_label(name: str) -> str:
    """``RMS torque M_rms <= M_n (Tab. 4.1)``; unknown checks by name."""
    if name not in CHECK_LABELS:
        return name.replace("_", " ")
    label, v, lim, src = CHECK_LABELS[name]
    return f"{label}: {v} \u2264 {lim} ({src})"


def checks_rows(review: Mapping[str, Any] | None) -> list[dict[str, str]]:
    """One row per check: label, value, limit (with units), margin [%], status."""
    if not isinstance(review, Mapping):
        return []
    rows = []
    for c in review.get("checks") or []:
        q = str(c.get("quantity") or "")
        status = str(c.get("status") or "")
        rows.append(
            {
                "check": check_label(str(c.get("check"))),
                "value": display(q, c.get("value")),
                "limit": display(q, c.get("limit")),
                "margin": pct(c.get("margin")),
                "status": _STATUS_TEXT.get(status, status),
                "css": status.replace(" ", "-"),
                "kind": "advisory" if c.get("advisory") else "limit",
            }
        )
    return rows


def _smallest_margin(review: Mapping[str, Any]) -> tuple[str, float] | None:
    best: tuple[str, float] | None = None
    for c in review.get("checks") or []:
        m = _num(c.get("margin"))
        if m is not None and c.get("status") in ("pass", "fail", "warning") and (best is None or m < best[1]):
            best = (str(c.get("check")), m)
    return best


def verdict_line(review: Mapping[str, Any] | None, best: Mapping[str, Any] | None, status: str) -> str:
    """One sentence a reviewer signs off on (or not)."""
    if not isinstance(best, Mapping):
        if status == "error":
            return "ERROR: the axis could not be sized; see the messages."
        return "NOT FEASIBLE: no catalog motor-gearbox pair meets every limit."
    pair = f"{best.get('motor')} + {best.get('gearbox')} (beta = {quantity(best.get('beta'), '-')})"
    if not isinstance(review, Mapping):
        return f"SELECTED: {pair}."
    failed = list(review.get("failed") or [])
    warned = list(review.get("warnings") or [])
    skipped = list(review.get("unavailable_checks") or [])
    head = "FAIL" if failed else ("PASS with warnings" if warned else "PASS")
    parts = [f"{head}: {pair}"]
    if failed:
        parts.append("fails " + ", ".join(CHECK_LABELS.get(n, (n,))[0] for n in failed))
    else:
        parts.append("meets every applied limit")
    small = _smallest_margin(review)
    if small is not None:
        parts.append(f"smallest margin {pct(small[1])} ({CHECK_LABELS.get(small[0], (small[0],))[0]})")
    if warned:
        parts.append("warning: " + ", ".join(CHECK_LABELS.get(n, (n,))[0] for n in warned))
    if skipped:
        parts.append(
            f"{len(skipped)} check(s) not applied for lack of data: "
            + ", ".join(CHECK_LABELS.get(n, (n,))[0] for n in skipped)
        )
    return "; ".join(parts) + "."


def selection_view(review: Mapping[str, Any] | None) -> dict[str, list[dict[str, str]]] | None:
    """Ratings of the motor, the gearbox as mounted, the inverter and the load, as labelled rows."""
    if not isinstance(review, Mapping):
        return None
    m = review.get("motor") or {}
    g = review.get("gearbox") or {}
    inv = review.get("inverter")

    def row(name: str, value: str) -> dict[str, str]:
        return {"name": name, "value": value}

    motor = [
        row("Motor", str(m.get("name", ""))),
        row("Stall torque M_0", quantity(m.get("M_0_nm"), "N m")),
        row("Rated torque M_n", quantity(m.get("M_n_nm"), "N m")),
        row("Rated speed n_n", _speed(m.get("omega_n_rad_s"))),
        row("Peak torque M_max", quantity(m.get("M_max_nm"), "N m")),
        row("Maximum speed n_max", _speed(m.get("omega_max_rad_s"))),
        row("Rotor inertia J_m", quantity(m.get("J_m_kg_m2"), "kg m^2")),
        row("Torque constant k_t", quantity(m.get("k_t_nm_a"), "N m/A")),
        row(
            "Torque-current model k_t1, k_t2 (eq. 3.18)",
            f"{quantity(m.get('k_t1'), 'N m/A')}, {quantity(m.get('k_t2'), 'N m/A^2')}",
        ),
        row("Winding resistance R_pp (phase to phase)", quantity(m.get("R_pp_ohm"), "ohm")),
    ]
    flipped = bool(g.get("flipped"))
    gear = [
        row("Gearbox", str(g.get("name", ""))),
        row("Mounted ratio beta = n_motor / n_load [-]", quantity(g.get("beta"), "-")),
        row(
            "Catalog ratio i = n_in / n_out [-]",
            quantity(g.get("ratio"), "-") + (" (mounted backwards, sec. 5.2.1)" if flipped else ""),
        ),
        row("Inertia J_r at the motor shaft", quantity(g.get("J_r_kg_m2"), "kg m^2")),
        row("Efficiency eta (eq. 4.2) [-]", quantity(g.get("eta"), "-")),
        row("Max. input speed n_in,max", _speed(g.get("n_in_max_rad_s"))),
        row("Max. output torque M_out,max", quantity(g.get("M_out_max_nm"), "N m")),
    ]
    inverter = (
        [
            row("Inverter", str(inv.get("name", ""))),
            row("Max. current I_max (RMS)", quantity(inv.get("I_max_a"), "A")),
            row("Switching frequency f_s", quantity(_num(inv.get("f_s_hz")) and inv["f_s_hz"] / 1e3, "kHz")),
        ]
        if isinstance(inv, Mapping)
        else [row("Inverter", "none matched (inverter losses and current limit not evaluated)")]
    )
    load = [
        row("Load inertia at the motor shaft J_load", quantity(review.get("J_load_motor_kg_m2"), "kg m^2")),
        row("Inertia ratio J_load / J_m [-]", quantity(review.get("inertia_ratio"), "-")),
    ]
    return {"motor": motor, "gearbox": gear, "inverter": inverter, "load": load}


_EFFICIENCY_TEXT = {
    "output_only": (
        "output_only (eq. 2.26): each block's efficiency is taken as direct (eta_dir) or inverse (eta_inv) "
        "by the sign of the power at the block's output; the loss is applied to the output power"
    ),
    "whole_block": (
        "whole_block (eq. 2.22/2.23): direct or inverse efficiency chosen by the sign of the power the "
        "block requires, W_req (eq. 2.13); the whole bracket is divided by the efficiency"
    ),
}


def assumptions_view(doc: Mapping[str, Any]) -> list[dict[str, str]]:
    """The project's modelling assumptions, each as a topic and a sentence."""
    s = doc.get("settings") if isinstance(doc.get("settings"), Mapping) else {}
    out: list[dict[str, str]] = []

    def add(topic: str, text: str) -> None:
        out.append({"topic": topic, "text": text})

    model = str(s.get("efficiency_model") or "")
    add("Efficiency model", _EFFICIENCY_TEXT.get(model, model or "not stated"))
    add(
        "Friction and losses",
        "mechanical losses of the chain enter only through the block efficiencies (eq. 2.23) and the external "
        "loads of the Load sheet (coulomb, viscous, quadratic terms); the gearbox efficiency acts both ways "
        "(eta_dir = eta_inv, eq. 4.2); motor viscous damping b_m = 0 (catalogs do not give it); motor losses "
        "copper (eq. 3.28), iron (eqs. 3.29-3.30) and inverter (eq. 3.27) where the datasheet allows",
    )
    samples = s.get("samples")
    add(
        "Samples",
        f"{samples} uniform samples per cycle, end point excluded; RMS values and means by the periodic rectangle rule",
    )
    rated = s.get("speed_limit") == "rated"
    add(
        "Speed rule",
        "the cycle's maximum motor speed is checked against the datasheet n_max; a motor without n_max is "
        "checked against its rated speed n_n (conservative)"
        + (
            "; continuous duty (speed_limit rated): the RMS motor speed against n_n and the RMS torque against "
            "the continuous-duty torque at the RMS speed (eq. 3.37)"
            if rated
            else ""
        )
        + "; speeds shown in rpm",
    )
    margin = _num(s.get("torque_margin"))
    limit = s.get("inertia_ratio_limit")
    ratio_rule = (
        f"inertia ratio limit {quantity(limit, '-')} (enforced: a pair above it is infeasible)"
        if limit is not None
        else "no inertia ratio limit set (a warning above 10, not a feasibility condition)"
    )
    add(
        "Margins applied",
        f"torque margin {pct(margin)}: the limits are M_n / (1 + margin) and M_max / (1 + margin); {ratio_rule}; "
        "inertia ratio = (J_load / beta^2 + J_gearbox) / J_m, the gearbox on the load side",
    )
    req, used = s.get("objective_requested"), s.get("objective")
    if req and used and req != used:
        add("Objective", f"{req} requested; ranked by {used}, which the catalog can evaluate")
    else:
        add("Objective", f"{used or 'not stated'}")
    add(
        "Switching frequency",
        quantity(_num(s.get("switching_frequency_hz")) and s["switching_frequency_hz"] / 1e3, "kHz"),
    )
    return out


def skipped_rows(doc: Mapping[str, Any]) -> list[dict[str, str]]:
    """Every skipped analysis and why: ``catalogs.skipped_analyses`` grouped by (analysis, reason)."""
    cat = doc.get("catalogs") if isinstance(doc.get("catalogs"), Mapping) else {}
    skipped = cat.get("skipped_analyses") if isinstance(cat.get("skipped_analyses"), Mapping) else {}
    groups: dict[tuple[str, str], list[str]] = {}
    for motor, analyses in skipped.items():
        if isinstance(analyses, Mapping):
            for analysis, why in analyses.items():
                groups.setdefault((str(analysis), str(why)), []).append(str(motor))
    rows = []
    for (analysis, why), motors in groups.items():
        shown = ", ".join(motors[:8]) + (f" and {len(motors) - 8} more" if len(motors) > 8 else "")
        rows.append({"analysis": analysis.replace("_", " "), "why": why, "motors": f"{len(motors)}: {shown}"})
    return rows


def machine_summary(axes: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Every axis' pair, verdict and margins on one page (for multi-axis workbooks).

    ``axes`` are the axis views of ``render._axis_view`` (keys ``id``, ``status``, ``best``,
    ``verdict``, ``review_raw``). Returns ``columns`` (check labels, in order of first
    appearance) and ``rows`` (``axis``, ``margins`` aligned with ``columns``).
    """
    names: dict[str, None] = {}
    per_axis = []
    for a in axes:
        review = a.get("review_raw") if isinstance(a.get("review_raw"), Mapping) else None
        margins: dict[str, str] = {}
        for c in (review or {}).get("checks") or []:
            if c.get("status") in ("pass", "fail", "warning"):
                name = str(c.get("check"))
                names.setdefault(name, None)
                margins[name] = pct(c.get("margin")) + (" !" if c.get("status") != "pass" else "")
        per_axis.append((a, margins))
    columns = list(names)
    return {
        "columns": [CHECK_LABELS.get(n, (n.replace("_", " "),))[0] for n in columns],
        "rows": [{"axis": a, "margins": [m.get(n, "\u2013") for n in columns]} for a, m in per_axis],
    }


# ----------------------------------------------------------------------------- compact listings
LISTING_FONT = "DejaVu Sans Mono"
"""The listings' font: every glyph it has is 1233/2048 em wide (checked in tests/test_report_listing.py)."""
MONO_EM = 1233 / 2048
"""Advance of one DejaVu Sans Mono character, in em."""
LISTING_WIDTH_PT = 174 / 25.4 * 72
"""Line width a listing may fill: A4 (210 mm) less the page margins (2 x 16 mm) and the cell padding [pt]."""
LISTING_PT = (5.5, 7.0)
"""Smallest and largest font size of a listing [pt] (7 pt as the report's small tables)."""
_GAP = "  "
_EXTRA_SAFE = frozenset("\u2013\u2264\u2265\u00b7\u00d7\u00b1\u00b0\u2212")


def _mono_safe(text: str) -> bool:
    """Every character of ``text`` is one DejaVu Sans Mono cell wide and left to right.

    Printable ASCII, Latin-1, Latin Extended-A, the Greek letters and a few signs (en dash, <=, >=,
    middle dot, times, plus-minus, degree, minus) are in DejaVu Sans Mono and one column wide.
    Anything else (another script that falls back to a proportional font, wide East Asian
    characters, combining marks, format characters such as the soft hyphen, right-to-left letters,
    controls) would misalign the columns.
    """
    for ch in text:
        o = ord(ch)
        if 0x20 <= o < 0x7F or 0xA0 <= o < 0x180 or 0x391 <= o <= 0x3C9 or ch in _EXTRA_SAFE:
            if unicodedata.category(ch) in ("Mn", "Me", "Cf", "Cn") or unicodedata.bidirectional(ch) in ("R", "AL"):
                return False
            continue
        return False
    return True


def listing(
    headers: Sequence[str],
    rows: Sequence[Sequence[str]],
    *,
    numeric: Sequence[bool],
    row_css: Sequence[str] | None = None,
) -> dict[str, Any] | None:
    """A long table as a compact listing: one line of aligned monospaced columns per row.

    The report's exhaustive lists (one row per catalog entry) cost WeasyPrint about 0.7 ms of
    CPU per table cell (a box each, its style, min/max widths, line breaking, borders); as one
    text line per row they cost about a tenth (issue 16). Columns are padded with spaces to
    their widest entry (numbers right-aligned, text left-aligned), two spaces apart. A header
    ``name [unit]`` takes two lines, name above unit. The font size is the largest in
    ``LISTING_PT`` at which the widest line fits ``LISTING_WIDTH_PT``.

    Parameters
    ----------
    headers : sequence of str
        Column headers, ``name [unit]`` or ``name``.
    rows : sequence of sequence of str
        Cell texts, formatted, one sequence per row (as long as ``headers``).
    numeric : sequence of bool
        Per column: right-aligned (True) or left-aligned.
    row_css : sequence of str, optional
        Extra CSS class of each row (``infeasible``...).

    Returns
    -------
    dict or None
        ``font_pt`` and ``width_pt`` (str), ``head`` (two header lines), ``rows`` (``text``,
        ``css``); None when
        a cell holds a character that would misalign the columns (see ``_mono_safe``) or a line
        does not fit at the smallest size: the caller then shows the usual table.
    """
    names, units = [], []
    for h in headers:
        name, sep, unit = h.partition(" [")
        names.append(name)
        units.append(f"[{unit}" if sep else "")
    cells = [[str(c) for c in r] for r in rows]
    if any(len(r) != len(headers) for r in cells):
        raise ValueError("every listing row needs one cell per header")
    if not all(_mono_safe(t) for t in (*names, *units, *(c for r in cells for c in r))):
        return None
    widths = [max([len(names[j]), len(units[j]), *(len(r[j]) for r in cells)]) for j in range(len(headers))]
    chars = sum(widths) + len(_GAP) * (len(widths) - 1)
    size = min(LISTING_PT[1], LISTING_WIDTH_PT / (max(chars, 1) * MONO_EM))
    if size < LISTING_PT[0]:
        return None

    def line(texts: Sequence[str]) -> str:
        parts = [t.rjust(w) if num else t.ljust(w) for t, w, num in zip(texts, widths, numeric, strict=True)]
        return _GAP.join(parts).rstrip()

    css = list(row_css) if row_css is not None else [""] * len(cells)
    size = math.floor(size * 10) / 10
    return {
        "font_pt": f"{size:.1f}",
        # as wide as its lines and the cell padding (2 x 1 mm), and 1 pt to spare
        "width_pt": f"{min(LISTING_WIDTH_PT + 2 / 25.4 * 72, chars * size * MONO_EM + 2 / 25.4 * 72 + 1):.1f}",
        "head": [line(names), line(units)],
        "rows": [
            {"text": line(r), "css": (("odd" if k % 2 else "even") + (f" {c}" if c else ""))}
            for k, (r, c) in enumerate(zip(cells, css, strict=True))
        ],
    }
