"""The design-review report ``NAME.report.pdf``: Jinja2 HTML + CSS rendered by WeasyPrint.

Safety: the Jinja2 environment autoescapes everything and uses ``StrictUndefined``; the
template sees only a view model built here (strings and numbers already formatted), so
user text (project and axis names, motor names, messages) is always escaped text. The
WeasyPrint URL fetcher (``AssetFetcher``) serves only the report's own in-memory assets
(``asset:`` URLs: the CSS, the figures, the optional logo) and refuses everything else
(``file:``, ``http(s):``, ``data:``...) with ``AssetRefused``, which stops the rendering.
"""

from __future__ import annotations

import contextlib
import functools
import gc
import math
import os
import re
import threading
import time
import unicodedata
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, Literal

import jinja2
from markupsafe import Markup
from weasyprint import CSS, HTML
from weasyprint.text.fonts import FontConfiguration
from weasyprint.urls import URLFetcher, URLFetcherResponse

from servosize import __version__
from servosize import quantities as q
from servosize.atomic import atomic_path
from servosize.report import figures, sections
from servosize.report.pdf_images import png_passthrough
from servosize.results import AxisOutcome, ProjectOutcome
from servosize.units import split_header

__all__ = [
    "ASSET_SCHEME",
    "AssetFetcher",
    "AssetRefused",
    "ReportTimings",
    "build_html",
    "default_templates_dir",
    "render_report",
]

ASSET_SCHEME = "asset:"
_CONTROL = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\x7f]")
OBJECTIVE_UNITS = q.OBJECTIVE_UNIT  # objective -> unit (servosize.quantities)
OBJECTIVE_NAMES = q.OBJECTIVE_NAME  # objective -> human name
OBJECTIVE_LABELS = {
    o: f"{q.OBJECTIVE_NAME[o]} {q.SWEEP[q.OBJECTIVE_KEY[o]].label} [{q.OBJECTIVE_UNIT[o]}]" for o in q.OBJECTIVES
}
"""Axis label of an objective: name, symbol and unit (``RMS motor torque M_rms [N m]``)."""
_MIME = {"png": "image/png", "svg": "image/svg+xml", "jpg": "image/jpeg", "jpeg": "image/jpeg", "css": "text/css"}


class AssetRefused(ValueError):
    """The report tried to load something that is not one of its own assets."""


class AssetFetcher(URLFetcher):
    """A WeasyPrint URL fetcher that serves only in-memory ``asset:NAME`` resources.

    Parameters
    ----------
    assets : mapping of str to (bytes, mime type)
        Name (without the ``asset:`` prefix) to content.

    Attributes
    ----------
    served : list of str
        URLs served, in order.
    refused : list of str
        URLs refused, in order (any scheme but ``asset:``, or an unknown asset).
    """

    def __init__(self, assets: Mapping[str, tuple[bytes, str]]):
        super().__init__(timeout=1, allowed_protocols=("asset",), allow_redirects=False, fail_on_errors=True)
        self._assets = dict(assets)
        self.served: list[str] = []
        self.refused: list[str] = []

    def fetch(self, url: str, headers: Mapping[str, str] | None = None) -> URLFetcherResponse:
        """Return the asset ``url`` names, or raise ``AssetRefused``."""
        name = url[len(ASSET_SCHEME) :] if url.startswith(ASSET_SCHEME) else None
        if name is None or name not in self._assets:
            self.refused.append(url)
            raise AssetRefused(f"the report loads only its own assets; refused {url[:200]!r}")
        body, mime = self._assets[name]
        self.served.append(url)
        return URLFetcherResponse(url, body=body, headers={"Content-Type": mime})

    def open(self, url: Any, data: Any = None, timeout: Any = None) -> URLFetcherResponse:  # never urllib
        return self.fetch(url if isinstance(url, str) else getattr(url, "full_url", str(url)))


@dataclass
class ReportTimings:
    """Where rendering time went. [s]"""

    figures_s: float = 0.0
    html_s: float = 0.0
    pdf_s: float = 0.0
    per_figure_s: dict[str, float] = field(default_factory=dict)

    @property
    def total_s(self) -> float:
        return self.figures_s + self.html_s + self.pdf_s


def default_templates_dir() -> Path:
    """The repository's ``templates/`` (``engine/servosize/../../templates``)."""
    return Path(__file__).resolve().parents[3] / "templates"


# ----------------------------------------------------------------------------- formatting
def _num(value: Any) -> float | None:
    if value is None or isinstance(value, bool | str):
        return None
    try:
        f = float(value)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def fmt(value: Any, digits: int = 4) -> str:
    """A number with ``digits`` significant digits, ``–`` when missing or not finite."""
    f = _num(value)
    if f is None:
        return "\u2013"
    if f != 0 and (abs(f) >= 1e7 or abs(f) < 1e-3):
        return f"{f:.{digits - 1}e}"
    if abs(f) >= 10**digits:
        return f"{f:.0f}"
    return f"{f:.{digits}g}"


def _pct(value: Any) -> str:
    f = _num(value)
    return "\u2013" if f is None else f"{100 * f:.1f} %"


def _yes(value: Any) -> str:
    return "\u2013" if value is None else ("yes" if value else "no")


def _text(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, Mapping):
        return "; ".join(f"{k}: {v}" for k, v in value.items())
    if isinstance(value, list | tuple):
        return ", ".join(str(v) for v in value)
    return str(value)


_ISOLATE_CONTROLS = re.compile("[\u2066-\u2069]")
"""LRI, RLI, FSI, PDI in user text: replaced, since a stray PDI would end the isolation below."""
FSI, PDI = "\u2068", "\u2069"
_BIDI_CLASSES = frozenset({"R", "AL", "LRE", "RLE", "LRO", "RLO", "PDF"})


def isolate_bidi(text: str) -> str:
    """``text`` as one bidi-isolated run when it holds right-to-left letters or bidi controls.

    A name holding U+202E (RIGHT-TO-LEFT OVERRIDE) would otherwise render reversed, and
    reverse the text after it on the line ("Trojan Source"). Wrapped in FSI ... PDI
    (U+2068 / U+2069, Unicode Bidirectional Algorithm, UAX #9 sec. 2.7) every embedding or
    override it opens ends at the PDI, and it cannot reorder its neighbours. Isolate
    controls inside the text are replaced by U+FFFD first (a PDI there would close the
    isolation early). Plain left-to-right text is returned unchanged.
    """
    text = _ISOLATE_CONTROLS.sub("\ufffd", text)
    if any(unicodedata.bidirectional(ch) in _BIDI_CLASSES for ch in text):
        return f"{FSI}{text}{PDI}"
    return text


def _finalize(value: Any) -> Any:
    """Jinja2 finalize: no control characters reach the HTML, and right-to-left or bidi-control
    text is isolated (``isolate_bidi``); escaping happens after."""
    if isinstance(value, Markup):  # already-escaped output of a macro or filter
        return value
    return isolate_bidi(_CONTROL.sub("\ufffd", value)) if isinstance(value, str) else value


# ----------------------------------------------------------------------------- view model
class _Figures:
    """Renders figures into the asset table, timing each."""

    def __init__(self, fmt: Literal["png", "svg"], dpi: int, timings: ReportTimings):
        self.fmt, self.dpi, self.timings = fmt, dpi, timings
        self.assets: dict[str, tuple[bytes, str]] = {}

    def add(self, name: str, make: Callable[[], Any], caption: str, memo: tuple | None = None) -> dict[str, str] | None:
        """Draw ``make()`` (None: no figure); ``memo``: a content key to take the encoded figure from."""
        t0 = time.perf_counter()
        memo = None if memo is None else (*memo, self.fmt, self.dpi)
        data = None if memo is None else figures.memo_get(memo)
        if data is None:
            with figures.fixed_titles(), figures.reused():
                fig = make()
            if fig is None:
                return None
            data = figures.figure_bytes(fig, self.fmt, self.dpi)
            if memo is not None:
                figures.memo_put(memo, data)
        key = f"{name}.{self.fmt}"
        self.assets[key] = (data, _MIME[self.fmt])
        dt = time.perf_counter() - t0
        self.timings.per_figure_s[key] = dt
        self.timings.figures_s += dt
        return {"src": ASSET_SCHEME + key, "caption": caption}


def _margins_rows(margins: Any) -> list[dict[str, str]]:
    labels = {"rms_torque": "RMS torque", "peak_torque": "peak torque", "speed": "speed"}
    if not isinstance(margins, Mapping):
        return []
    return [{"name": labels.get(str(k), str(k)), "value": _pct(v)} for k, v in margins.items()]


# Ranking columns: sweep keys (unit and rpm display from ``servosize.quantities``), with the report's
# label where the registry's symbol would mislead (the cycle's top speed is not the datasheet n_max).
# The objective's own column is marked, never repeated.
_RANK_COLUMNS: tuple[tuple[str, str | None], ...] = (
    ("m_rms_nm", None),
    ("m_peak_nm", None),
    ("omega_m_max_rad_s", "n_m,max in cycle"),
    ("e_mot_j", None),
    ("e_tot_j", None),
    ("inertia_ratio", "J_load/J_m"),
)
_MARGIN_COLUMNS = (("rms_torque", "RMS torque"), ("peak_torque", "peak torque"), ("speed", "speed"))


def _ranking(sweep: Sequence[Mapping[str, Any]], limit: int, objective: str = "") -> dict[str, Any]:
    """The leading feasible pairs (and, when fewer than ``limit``, up to 3 closest infeasible ones).

    Columns: the quantities of ``_RANK_COLUMNS`` that some listed entry has (energies only
    when evaluated), the objective's column marked, margins of the RMS, peak and speed checks.
    """
    feas = sorted(
        (e for e in sweep if e.get("feasible") and _num(e.get("objective")) is not None),
        key=lambda e: float(e["objective"]),
    )
    chosen = feas[:limit]
    if len(chosen) < limit:  # too few feasible pairs: show the closest infeasible ones too
        infeas = [e for e in sweep if not e.get("feasible")]
        infeas.sort(key=lambda e: (len(e.get("violations") or []), _num(e.get("objective")) or math.inf))
        chosen += infeas[: min(3, limit - len(chosen))]
    obj_key = q.OBJECTIVE_KEY.get(objective)
    cols = [
        (q.SWEEP[key], label)
        for key, label in _RANK_COLUMNS
        if key == obj_key or any(_num(e.get(key)) is not None for e in chosen)
    ]
    header = [{"name": f"{label or x.label} [{x.sheet_unit}]", "objective": x.key == obj_key} for x, label in cols] + [
        {"name": f"margin, {label} [%]", "objective": False} for _, label in _MARGIN_COLUMNS
    ]
    rows = []
    for rank, e in enumerate(chosen, start=1):
        m = e.get("margins") if isinstance(e.get("margins"), Mapping) else {}
        values = [fmt(_num(e.get(x.key)) and e[x.key] * x.sheet_factor) for x, _ in cols]
        values += [_pct(m.get(k)).replace(" %", "") for k, _ in _MARGIN_COLUMNS]
        rows.append(
            {
                "rank": str(rank) if e.get("feasible") else "\u2013",
                "motor": _text(e.get("motor")),
                "gearbox": _text(e.get("gearbox"))
                + (" (flipped)" if e.get("flipped") and "flip" not in _text(e.get("gearbox")).casefold() else ""),
                "beta": fmt(e.get("beta")),
                "cells": values,
                "feasible": _yes(e.get("feasible")),
                "violations": _text(e.get("violations")) or "\u2013",
            }
        )
    return {"header": header, "rows": rows, "objective_column": next((h["name"] for h in header if h["objective"]), "")}


DISCRETE_KEYS = (
    "motor",
    "feasible",
    "beta_min",
    "beta_max",
    "beta_rms",
    "m_rms_nm",
    "beta_e_mot",
    "e_mot_j",
    "beta_e_tot",
    "e_tot_j",
    "beta_peak",
    "m_peak_nm",
)
"""Columns of the report's discrete table (headers from ``servosize.quantities``)."""

_LOAD_ROWS = tuple((x.key, x.description, x.unit or "") for x in q.LOAD.current)
"""(key, name, unit) of the load table, from the registry."""
_LOAD_SPEED_NAMES = {"omega_max_rad_s": "max. load speed n_l,max", "omega_rms_rad_s": "RMS load speed n_l,rms"}
"""Load speeds are shown in rpm (the report's one convention), named n as rpm speeds are."""


def _load_rows(load: Mapping[str, Any]) -> list[dict[str, str]]:
    """The load table: registry rows (speeds in rpm), then any unregistered key by its suffix."""
    rows = []
    for k, n, u in _LOAD_ROWS:
        value = q.lookup(load, k)  # an outcome written before a key was renamed carries the old one
        if value is None and k not in load:
            continue
        if u == "rad/s":
            n, u, f = _LOAD_SPEED_NAMES.get(k, n), "rpm", q.RAD_S_TO_RPM
        else:
            f = 1.0
        rows.append({"name": n, "value": fmt(_num(value) and value * f), "unit": u})
    known = {r[0] for r in _LOAD_ROWS} | set(q.DEPRECATED_ALIASES)
    for k, v in load.items():
        if k not in known:
            name, unit = q.split_key(str(k))
            rows.append({"name": name.replace("_", " "), "value": _cell_text(v), "unit": unit or ""})
    return rows


_INPUT_TITLES = {
    "motion": "Motion law",
    "chain": "Transmission chain",
    "load": "External load",
    "loads": "External load",
}


def _label(key: str) -> str:
    """``duration_s`` -> ``duration [s]`` (results.json unit suffixes)."""
    name, unit = q.split_key(str(key))
    return f"{name.replace('_', ' ')} [{unit}]" if unit else name.replace("_", " ")


def _cell_text(value: Any) -> str:
    if isinstance(value, bool) or value is None:
        return _yes(value) if isinstance(value, bool) else "\u2013"
    if isinstance(value, int | float):
        return fmt(value)
    if isinstance(value, Mapping):
        return ", ".join(_key_value(k, v) for k, v in value.items()) or "\u2013"
    if isinstance(value, list | tuple):
        return ", ".join(_cell_text(v) for v in value) or "\u2013"
    return str(value)


_PURE_NUMBER_COLUMNS = {"eta_dir": "eta_dir [-]", "eta_inv": "eta_inv [-]"}
"""Input columns that are pure numbers: labelled [-] like every dimensionless column of the report."""


def _key_value(key: Any, value: Any) -> str:
    """``"J [kg m^2]", 0.0012`` -> ``J = 0.0012 kg m^2`` (a key may carry its unit as a header does)."""
    name, unit = split_header(str(key))
    text = _cell_text(value)
    return f"{name} = {text} {unit}" if unit and unit != "-" and text != "\u2013" else f"{name} = {text}"


def _with_units(record: Mapping[str, Any]) -> dict[str, Any]:
    """A describe_inputs record with its unit companions folded in: stroke + unit, phase + phase_unit, value + unit."""
    r = dict(record)
    unit = r.pop("unit", None)
    phase_unit = r.pop("phase_unit", None)
    for key in ("stroke", "value"):
        if key in r and unit and isinstance(r[key], int | float) and not isinstance(r[key], bool):
            r[key] = f"{_cell_text(r[key])} {unit}"
    if "phase" in r and phase_unit and isinstance(r["phase"], int | float):
        r["phase"] = f"{_cell_text(r['phase'])} {phase_unit}"
    if unit and not any(k in r for k in ("stroke", "value")):
        r["unit"] = unit
    return r


def _inputs_view(inputs: Mapping[str, Any]) -> dict[str, Any]:
    """Axis inputs as key/value facts, tables (lists of records) and text lists."""
    facts: list[dict[str, str]] = []
    blocks: list[dict[str, Any]] = []
    for key, value in inputs.items():
        if key in ("assumptions", "axis"):
            continue
        title = _INPUT_TITLES.get(str(key), _label(key).capitalize())
        if isinstance(value, list | tuple) and value and all(isinstance(v, Mapping) for v in value):
            records = [_with_units(v) for v in value]
            columns: dict[str, None] = {}
            for v in records:
                columns.update((str(k), None) for k in v)
            cols = list(columns)
            rows = [[_cell_text(v.get(c)) for c in cols] for v in records]
            labels = [_PURE_NUMBER_COLUMNS.get(c) or _label(c) for c in cols]
            blocks.append({"title": title, "columns": labels, "rows": rows, "lines": []})
        elif isinstance(value, list | tuple):
            blocks.append({"title": title, "columns": [], "rows": [], "lines": [_cell_text(v) for v in value]})
        elif isinstance(value, Mapping):
            blocks.append(
                {
                    "title": title,
                    "columns": [],
                    "rows": [],
                    "lines": [f"{_label(k)}: {_cell_text(v)}" for k, v in value.items()],
                }
            )
        elif value is not None and value != "":
            if isinstance(value, str) and len(value) > 60:
                blocks.append({"title": title, "columns": [], "rows": [], "lines": [value]})
            else:
                facts.append({"name": _label(key), "value": _cell_text(value)})
    return {"facts": facts, "blocks": blocks}


def _objective_of(j: Mapping[str, Any]) -> str:
    for block in (j.get("best"), j.get("continuous")):
        if isinstance(block, Mapping) and block.get("objective"):
            return str(block["objective"])
    return ""


def _axis_view(
    a: AxisOutcome, index: int, figs: _Figures, ranking_limit: int, project_objective: str
) -> dict[str, Any]:
    j = a.json
    axis = _text(j.get("axis"))
    best = j.get("best") if isinstance(j.get("best"), Mapping) else None
    objective = _objective_of(j) or project_objective  # an infeasible axis has neither block: the project's
    unit = OBJECTIVE_UNITS.get(objective, "")
    value_label = OBJECTIVE_LABELS.get(objective, f"{objective} [{unit}]" if unit else (objective or "objective"))
    p = f"axis{index}"
    review = a.review if isinstance(a.review, Mapping) else None
    status = _text(j.get("status")) or "unknown"
    load = j.get("load") if isinstance(j.get("load"), Mapping) else {}
    discrete = [e for e in (j.get("discrete") or []) if isinstance(e, Mapping)]
    sweep = [e for e in (j.get("sweep") or []) if isinstance(e, Mapping)]
    cont = j.get("continuous") if isinstance(j.get("continuous"), Mapping) else None
    env = a.envelope
    plot = a.continuous_plot
    view: dict[str, Any] = {
        "id": axis,
        "anchor": f"axis-{index}",
        "status": status,
        "verdict": sections.verdict_line(review, best, status),
        "review_raw": review,
        "selection": sections.selection_view(review),
        "checks": sections.checks_rows(review),
        "motor_notes": [str(n) for n in ((review or {}).get("motor") or {}).get("notes") or []],
        "messages": [str(m) for m in (j.get("messages") or [])],
        "assumptions": [str(m) for m in (a.inputs.get("assumptions") or [])] if a.inputs else [],
        "inputs": _inputs_view(a.inputs or {}),
        "best": None,
        "margins": _margins_rows((best or {}).get("margins")),
        "objective_name": OBJECTIVE_NAMES.get(objective, objective or "objective"),
        "objective_key": objective or "\u2013",
        "objective_unit": unit or "\u2013",
        "load": _load_rows(load),
        "discrete_headers": [q.DISCRETE[k].header() for k in DISCRETE_KEYS],
        "discrete": [
            {
                "motor": _text(e.get("motor")),
                "feasible": _yes(e.get("feasible")),
                "cells": [fmt(e.get(k)) for k in DISCRETE_KEYS[2:]],
                "skipped": _text(e.get("skipped")),
            }
            for e in discrete
        ],
        "discrete_listing": None,
        "sweep_count": len(sweep),
        "sweep_feasible": sum(1 for e in sweep if e.get("feasible")),
        "ranking": _ranking(sweep, ranking_limit, objective),
        "continuous": None,
        "thermal": None,
        "figures": {},
    }
    if view["discrete"]:
        view["discrete_listing"] = sections.listing(
            view["discrete_headers"],
            [[d["motor"] + (" *" if d["skipped"] else ""), d["feasible"], *d["cells"]] for d in view["discrete"]],
            numeric=[False, False] + [True] * (len(DISCRETE_KEYS) - 2),
        )
    if best is not None:
        view["best"] = {
            "motor": _text(best.get("motor")),
            "gearbox": _text(best.get("gearbox")),
            "beta": fmt(best.get("beta")),
            "value": fmt(best.get("value")),
        }
    if cont is not None:
        sol = cont.get("solver") if isinstance(cont.get("solver"), Mapping) else {}
        points = []
        if isinstance(cont.get("optimum"), Mapping):
            points.append(("optimum", cont["optimum"]))
        points += [(f"local minimum {k}", m) for k, m in enumerate(cont.get("local_minima") or [], 1)]
        view["continuous"] = {
            "objective": OBJECTIVE_NAMES.get(str(cont.get("objective")), _text(cont.get("objective"))),
            "points": [
                {"entry": n, "alpha": fmt(m.get("alpha")), "beta": fmt(m.get("beta")), "value": fmt(m.get("value"))}
                for n, m in points
                if isinstance(m, Mapping)
            ],
            "nearest": [
                {
                    "motor": _text(m.get("motor")),
                    "gearbox": _text(m.get("gearbox")),
                    "feasible": _yes(m.get("feasible")),
                    "value": fmt(m.get("value")),
                }
                for m in (cont.get("nearest") or [])
                if isinstance(m, Mapping)
            ],
            "fit_method": _text(cont.get("continuous_fit")),
            "residuals": _residual_tables(cont.get("fit_residuals")),
            "point_pairs": [
                {
                    "entry": n,
                    "pairs": ", ".join(
                        f"{_text(q.get('motor'))} x {_text(q.get('gearbox'))}"
                        + (" (feasible)" if q.get("feasible") else "")
                        for q in (m.get("nearest") or [])
                        if isinstance(q, Mapping)
                    ),
                }
                for n, m in points
                if isinstance(m, Mapping) and m.get("nearest") and n != "optimum"
            ],
            "solver": (
                f"{_text(sol.get('name')) or '?'} {_text(sol.get('version'))} via {_text(sol.get('route')) or '?'}: "
                f"{_text(sol.get('termination')) or '?'}, {_text(sol.get('starts')) or '?'} start(s), "
                f"{fmt(sol.get('seconds'), 3)} s"
            )
            if sol
            else "",
        }
    f = view["figures"]
    ratings = (review or {}).get("motor") if review else None
    f["profiles"] = figs.add(
        f"{p}-profiles",
        lambda: figures.profiles_figure(a.profiles),
        "Motor torque, speed, current and powers over one cycle (selected pair, motor shaft).",
    )
    f["envelope"] = figs.add(
        f"{p}-envelope",
        lambda: figures.envelope_figure(env, ratings),
        f"Speed-torque plane of {env.motor}: continuous-duty (S1) curve where the datasheet allows (eq. 3.37), "
        "rated point (n_n, M_n), peak torque, maximum speed, the operating cycle and its RMS point."
        if env
        else "",
    )
    n_ranked = min(ranking_limit, sum(1 for e in sweep if e.get("feasible") and _num(e.get("objective")) is not None))
    th = j.get("thermal") if isinstance(j.get("thermal"), Mapping) else None
    view["thermal"] = _thermal_view(th)
    f["thermal"] = figs.add(
        f"{p}-thermal",
        lambda: figures.thermal_figure(a.profiles, th),
        "Winding (and housing) temperature of the cycle-periodic state of the selected pair, from the loss model "
        "(two-node or one-node thermal network, R(T) and k_t(T)), against the admissible winding temperature.",
    )
    f["candidates"] = figs.add(
        f"{p}-candidates",
        lambda: figures.candidates_figure(sweep, value_label, best, ranking_limit),
        f"The {n_ranked} best feasible motor-gearbox pairs by the objective; the selected pair is marked.",
    )
    f["efficiency"] = figs.add(
        f"{p}-efficiency",
        lambda: figures.efficiency_figure(env),
        "Motor efficiency map (eq. 3.46) with the operating points of the cycle.",
    )
    f["discrete"] = figs.add(
        f"{p}-discrete",
        lambda: figures.discrete_figure(discrete),
        "Feasible gear-ratio range per motor (eq. 4.14) and the optimal ratios of chapter 4 "
        "(after thesis fig. 4.5, plotted against beta rather than tau_r = 1/beta).",
    )
    f["objective"] = figs.add(
        f"{p}-objective",
        lambda: figures.objective_figure(a.objective_curves, value_label),
        "Ideal-gearbox objective against gear ratio for the leading feasible motors of the discrete method "
        "(chapter 4; dot: minimum).",
    )
    f["continuous"] = figs.add(
        f"{p}-continuous",
        lambda: figures.continuous_figure(plot, value_label),
        "Continuous selection (chapter 5): objective over motor size index alpha and gear ratio beta, "
        "feasible region, local minima and the real catalog pairs (after figs. 5.7-5.11).",
    )
    f["fits"] = figs.add(
        f"{p}-fits",
        lambda: figures.fits_figure(plot.fits, plot.fit_points) if plot else None,
        "Catalog parameter fits over the size index against the catalog values (figs. 5.1, 5.3).",
        memo=figures.fits_key(plot.fits, plot.fit_points) if plot else None,
    )
    return view


def _thermal_view(th: Mapping[str, Any] | None) -> dict[str, str] | None:
    """The thermal check of the selected pair as text (issue 13), or None without one."""
    if th is None:
        return None
    if th.get("skipped"):
        return {"skipped": _text(th.get("skipped")), "motor": _text(th.get("motor"))}
    model = th.get("model") if isinstance(th.get("model"), Mapping) else {}
    verdict = {True: "passes", False: "FAILS"}.get(th.get("feasible"), "not checked (no T_max)")
    if th.get("runaway"):
        verdict = "FAILS (no periodic state: thermal runaway)"
    return {
        "skipped": "",
        "motor": _text(th.get("motor")),
        "verdict": verdict,
        "t_max": fmt(th.get("t_winding_max_c")),
        "t_mean": fmt(th.get("t_winding_mean_c")),
        "ripple": fmt(th.get("t_winding_ripple_k")),
        "limit": fmt(model.get("T_max_c")),
        "margin": fmt(th.get("thermal_margin_k")),
        "warm_up": fmt(th.get("warm_up_s")),
        "warm_up_cycles": _text(th.get("warm_up_cycles")),
        "ambient": fmt(th.get("ambient_temperature_c")),
        "nodes": _text(model.get("nodes")),
        "provenance": _text(model.get("provenance")),
    }


def _settings_rows(settings: Mapping[str, Any]) -> list[dict[str, str]]:
    """The settings as ``name [unit]`` and value, units from the registry (``quantities.SETTINGS``)."""
    rows = []
    for k, v in settings.items():
        x = q.SETTINGS[k] if k in q.SETTINGS else None
        name, unit = q.split_key(str(k))
        unit = unit or (x.unit if x is not None else None)
        if unit and name.lower().endswith("_" + unit.lower()):  # a suffix the key table does not know (_c)
            name = name[: -len(unit) - 1]
        if k == "torque_margin" and _num(v) is not None:  # a fraction: shown in percent
            rows.append({"name": "torque margin [%]", "value": fmt(100 * float(v))})
            continue
        label = name.replace("_", " ")
        rows.append({"name": f"{label} [{unit}]" if unit else label, "value": _cell_text(v)})
    return rows


def _pairs(rows: list[dict[str, str]]) -> list[list[dict[str, str]]]:
    """Rows two by two (a compact four-column key/value table)."""
    return [rows[k : k + 2] for k in range(0, len(rows), 2)]


def _catalogs_view(catalogs: Any) -> list[dict[str, str]]:
    if not isinstance(catalogs, Mapping):
        return []
    out = []
    for kind, c in catalogs.items():
        if isinstance(c, Mapping) and isinstance(c.get("provenance"), Mapping):
            p = c["provenance"]
            out.append(
                {
                    "kind": str(kind),
                    "count": _cell_text(c.get("count")),
                    "vendor": _text(p.get("vendor")),
                    "document": _text(p.get("document")),
                    "date": _text(p.get("date")),
                    "source": _text(p.get("source")),
                    # identity (issue 18): the reference, the file read and its SHA-256
                    "name": _text(c.get("name")),
                    "file": _text(c.get("file")),
                    "sha256": _text(c.get("sha256")),
                    "hash_of": _text(c.get("hash_of")),
                }
            )
    return out


def _view(outcome: ProjectOutcome, figs: _Figures, ranking_limit: int, logo_src: str | None) -> dict[str, Any]:
    doc = outcome.json
    settings = doc.get("settings") if isinstance(doc.get("settings"), Mapping) else {}
    project_objective = str(settings.get("objective") or "") or next(
        (o for o in (_objective_of(a.json) for a in outcome.axes) if o), ""
    )
    axes = [_axis_view(a, k, figs, ranking_limit, project_objective) for k, a in enumerate(outcome.axes, start=1)]
    statuses = [a["status"] for a in axes]
    overall = (
        "ok"
        if statuses and all(s == "ok" for s in statuses)
        else ("error" if "error" in statuses else ("infeasible" if statuses else "empty"))
    )
    return {
        "project": _text(doc.get("project")) or "(unnamed project)",
        "format": _text(doc.get("format")) or "servosize-results/1",
        "engine": f"servosize {__version__}",
        "date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "status": overall,
        "messages": [str(m) for key in ("warnings", "messages") if isinstance(doc.get(key), list) for m in doc[key]],
        "settings": _settings_rows(settings),
        "settings_pairs": _pairs(_settings_rows(settings)),
        "catalogs": _catalogs_view(doc.get("catalogs")),
        "assumptions": sections.assumptions_view(doc),
        "skipped": sections.skipped_rows(doc),
        "units_note": sections.UNITS_NOTE,
        "summary": sections.machine_summary(axes),
        "axes": axes,
        "logo": logo_src,
        "timings": {k: fmt(v, 3) for k, v in outcome.timings_s.items()},
        "machine": _machine_view(outcome, figs),
        "motion_opt": _motion_opt_view(outcome, figs),
        "tradeoffs": _tradeoff_view(outcome, figs),
    }


def _tradeoff_view(outcome: ProjectOutcome, figs: _Figures) -> dict[str, Any] | None:
    """The trade-off pages (issue 14; ``report.tradeoffs``, template ``tradeoffs.html.j2``)."""
    from servosize.report.tradeoffs import tradeoff_view

    return tradeoff_view(outcome, figs.add, fmt)


def _motion_opt_view(outcome: ProjectOutcome, figs: _Figures) -> list[dict[str, Any]]:
    """The Motion-law optimisation section (issue 15; ``report.motion_opt``, template ``motion_opt.html.j2``)."""
    from servosize.report.motion_opt import motion_view

    return motion_view(outcome, figs.add, fmt)


def _machine_view(outcome: ProjectOutcome, figs: _Figures) -> dict[str, Any] | None:
    """The Machine section (issue 12; ``report.machine``, template ``machine.html.j2``)."""
    from servosize.report.machine import machine_view

    return machine_view(getattr(outcome, "machine", None), figs.add, fmt)


def _residual_tables(rows: Any) -> list[dict[str, Any]]:
    """``continuous.fit_residuals`` as one table per variable (motors over alpha, gearboxes over beta).

    Rows are the catalog entries, columns the fitted parameters, cells the relative residual
    (fit - catalog) / catalog in % (issue 19: how far the continuous catalog is from the real one).
    """
    if not isinstance(rows, list):
        return []
    tables: dict[str, dict[str, Any]] = {}
    for r in rows:
        if not isinstance(r, Mapping):
            continue
        kind = "gearbox" if r.get("parameter") in ("J_r_kg_m2", "eta") else "motor"
        t = tables.setdefault(kind, {"kind": kind, "params": [], "families": {}, "rows": {}})
        par = _text(r.get("parameter"))
        if par not in t["params"]:
            t["params"].append(par)
            t["families"][par] = _text(r.get("family"))
        rel = r.get("relative_residual")
        cell = "\u2013" if not isinstance(rel, (int, float)) else f"{100.0 * float(rel):+.2f}"
        t["rows"].setdefault(_text(r.get("name")), {})[par] = cell
    out = []
    for kind in ("motor", "gearbox"):
        if kind not in tables:
            continue
        t = tables[kind]
        table = {
            "title": "Motors over alpha" if kind == "motor" else "Gearboxes over beta",
            "headers": [f"{p} ({t['families'][p]})" for p in t["params"]],
            "rows": [
                {"name": name, "cells": [cells.get(p, "") for p in t["params"]]} for name, cells in t["rows"].items()
            ],
        }
        # as a listing, the header "k_t1 (exp_polynomial)" takes two lines: parameter over family
        table["listing"] = sections.listing(
            ["Entry", *(f"{p} [{t['families'][p]}]" for p in t["params"])],
            [[r["name"], *r["cells"]] for r in table["rows"]],
            numeric=[False] + [True] * len(t["params"]),
        )
        out.append(table)
    return out


def _bytecode_cache() -> jinja2.BytecodeCache | None:
    """Jinja2's on-disk cache of compiled templates under the user cache folder, or None.

    Compiling the report's templates costs ~0.1 s of CPU in every new process (issue 16); the
    cache keeps the compiled code keyed by template name and a checksum of the template's
    source, so an edited or overriding template is compiled afresh. It holds marshalled code:
    used only in a folder of this user's that nobody else can write (``servosize.user_cache``,
    as pint's cache). ``SERVOSIZE_NO_TEMPLATE_CACHE`` set to anything turns it off.
    """
    from servosize.user_cache import private_folder

    folder = private_folder("jinja", "SERVOSIZE_NO_TEMPLATE_CACHE")
    return None if folder is None else jinja2.FileSystemBytecodeCache(str(folder))


@functools.lru_cache(maxsize=8)
def _environment(templates_dir: Path) -> jinja2.Environment:
    """One Jinja2 environment per templates folder and process: the compiled template is kept.

    ``auto_reload`` (the default) still picks up an edited template (it checks the file's mtime);
    a new process loads the compiled templates from ``_bytecode_cache`` when it can.
    """
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(templates_dir / "report")),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        finalize=_finalize,
        trim_blocks=True,
        lstrip_blocks=True,
        bytecode_cache=_bytecode_cache(),
    )


_FONTS = threading.local()


def _font_config() -> FontConfiguration:
    """A Fontconfig/Pango font configuration per thread, reused by every report it renders.

    WeasyPrint otherwise loads the system's font configuration and fonts afresh for each PDF.
    The report declares no ``@font-face``, so nothing document-specific is ever added to it.
    """
    config = getattr(_FONTS, "config", None)
    if config is None:
        config = _FONTS.config = FontConfiguration()
    return config


def _stylesheet(css: bytes) -> CSS:
    """The report's stylesheet parsed once per process and thread (``weasyprint.CSS``), by content.

    Parsing ``report.css`` (tinycss2, selectors compiled by cssselect2) costs 10-20 ms of CPU
    per PDF when the document links it (issue 16); a ``CSS`` object is read-only once built and
    is reused for every report whose stylesheet has the same bytes (an edited or overriding
    ``report.css`` is parsed afresh). It may fetch nothing: ``@import`` is refused like any
    other URL the report did not bring (``AssetFetcher`` with no assets); ``url()`` values are
    fetched later by the document's own ``AssetFetcher``. Kept per thread, as the font
    configuration it is built with (``_font_config``).
    """
    cache = getattr(_FONTS, "stylesheets", None)
    if cache is None:
        cache = _FONTS.stylesheets = {}
    sheet = cache.get(css)
    if sheet is None:
        if len(cache) >= 4:  # a few template folders at most
            cache.clear()
        sheet = cache[css] = CSS(
            string=css.decode("utf-8"), base_url=ASSET_SCHEME, url_fetcher=AssetFetcher({}), font_config=_font_config()
        )
    return sheet


@contextlib.contextmanager
def _no_gc() -> Iterator[None]:
    """Pause the cyclic garbage collector while rendering.

    Matplotlib and WeasyPrint allocate hundreds of thousands of short-lived objects; each
    automatic full collection also walks everything else alive in the process (the project's
    results), ~15 % of the rendering time. Collection resumes afterwards as before.
    """
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def _logo_asset(logo: str | os.PathLike[str] | bytes | None) -> tuple[str, tuple[bytes, str]] | None:
    if logo is None:
        return None
    if isinstance(logo, bytes):
        data = logo
        kind = "svg" if data.lstrip()[:5] in (b"<?xml", b"<svg ") else ("png" if data[:4] == b"\x89PNG" else "jpg")
    else:
        path = Path(logo)
        kind = path.suffix.lower().lstrip(".")
        if kind not in ("png", "svg", "jpg", "jpeg"):
            raise ValueError(f"logo must be a PNG, SVG or JPEG file, not {path.name!r}")
        data = path.read_bytes()
    return f"logo.{kind}", (data, _MIME[kind])


def build_html(
    outcome: ProjectOutcome,
    *,
    logo: str | os.PathLike[str] | bytes | None = None,
    templates_dir: str | os.PathLike[str] | None = None,
    figure_format: Literal["png", "svg"] = "png",
    dpi: int = 110,
    ranking_limit: int = 10,
    timings: ReportTimings | None = None,
    link_stylesheet: bool = True,
) -> tuple[str, dict[str, tuple[bytes, str]]]:
    """The report's HTML and its assets (figures, CSS, logo), without making the PDF.

    ``link_stylesheet=False`` leaves the ``<link>`` to ``asset:report.css`` out of the default
    template (``render_report`` then hands WeasyPrint the stylesheet parsed once, ``_stylesheet``).

    Returns
    -------
    html : str
        The rendered template; it references assets only as ``asset:NAME``.
    assets : dict of str to (bytes, mime type)
        What ``AssetFetcher`` serves.
    """
    timings = timings or ReportTimings()
    tdir = Path(templates_dir) if templates_dir is not None else default_templates_dir()
    figs = _Figures(figure_format, dpi, timings)
    logo_asset = _logo_asset(logo)
    if logo_asset is not None:
        figs.assets[logo_asset[0]] = logo_asset[1]
    with _no_gc():
        view = _view(outcome, figs, ranking_limit, ASSET_SCHEME + logo_asset[0] if logo_asset else None)
        t0 = time.perf_counter()
        env = _environment(tdir.resolve())
        html = env.get_template("report.html.j2").render(**view, link_stylesheet=link_stylesheet)
    figs.assets["report.css"] = ((tdir / "report" / "report.css").read_bytes(), _MIME["css"])
    timings.html_s += time.perf_counter() - t0
    return html, figs.assets


def _html_to_pdf(
    html: str, fetcher: AssetFetcher, target: str | os.PathLike[str], stylesheet: CSS | None = None
) -> None:
    with _no_gc(), png_passthrough():
        HTML(string=html, base_url=ASSET_SCHEME, url_fetcher=fetcher).write_pdf(
            target, font_config=_font_config(), stylesheets=[stylesheet] if stylesheet is not None else None
        )


def render_report(
    outcome: ProjectOutcome,
    path: str | os.PathLike[str],
    *,
    logo: str | os.PathLike[str] | bytes | None = None,
    templates_dir: str | os.PathLike[str] | None = None,
    figure_format: Literal["png", "svg"] = "png",
    dpi: int = 110,
    ranking_limit: int = 10,
) -> ReportTimings:
    """Render the design-review PDF of ``outcome`` to ``path`` atomically.

    Parameters
    ----------
    outcome : ProjectOutcome
        The sized project.
    path : str or PathLike
        Destination ``NAME.report.pdf``.
    logo : path or bytes, optional
        A PNG, SVG or JPEG shown on the cover (read here, served from memory).
    templates_dir : path, optional
        Folder holding ``report/report.html.j2`` and ``report/report.css``; default the
        repository's ``templates/`` (``default_templates_dir``).
    figure_format : {"png", "svg"}
        How figures are embedded; PNG at ``dpi`` renders faster.
    dpi : int
        Resolution of PNG figures.
    ranking_limit : int
        Number of feasible candidates listed per axis.

    Returns
    -------
    ReportTimings
        Seconds spent on figures, HTML and PDF.

    Raises
    ------
    weasyprint.urls.FatalURLFetchingError
        If the document asks for anything but its own assets (caused by ``AssetRefused``).
    """
    timings = ReportTimings()
    html, assets = build_html(
        outcome,
        logo=logo,
        templates_dir=templates_dir,
        figure_format=figure_format,
        dpi=dpi,
        ranking_limit=ranking_limit,
        timings=timings,
        link_stylesheet=False,
    )
    fetcher = AssetFetcher(assets)
    t0 = time.perf_counter()
    with atomic_path(path) as tmp:
        _html_to_pdf(html, fetcher, tmp, stylesheet=_stylesheet(assets["report.css"][0]))
    timings.pdf_s = time.perf_counter() - t0
    return timings


_WARM_UP_HTML = (
    '<!DOCTYPE html><html><head><meta charset="utf-8"><link rel="stylesheet" href="asset:report.css"></head>'
    "<body><h1>servosize</h1><h2>Axis</h2><p>RMS motor torque M_rms = 1.234 N m, <b>ok</b>, <i>note</i></p>"
    "<table><thead><tr><th>motor</th><th>value</th></tr></thead><tbody><tr><td>M-1</td><td>0.5</td></tr>"
    "</tbody></table></body></html>"
)


def warm_up(templates_dir: str | os.PathLike[str] | None = None) -> None:
    """Load, once per process, what every report needs, for a process that renders many (issue 16).

    Used by the batch's fork server (``servosize.batch.warm``), so that every worker forked
    from it starts with: the Jinja2 environment of ``templates_dir`` with every template of
    the report compiled (``_environment``), this thread's ``FontConfiguration``
    (``_font_config``), WeasyPrint's first layout done (a small page in the report's own
    stylesheet through ``AssetFetcher``: Pango's fonts and WeasyPrint's caches are loaded on
    the first document, ~0.15 s) and one small figure drawn on Agg (FreeType faces and
    Matplotlib's text caches). Writes no file and starts no thread; a report rendered after it
    is the same as one rendered without it.

    Parameters
    ----------
    templates_dir : path, optional
        As for ``render_report``; default the repository's ``templates/``.
    """
    import io

    tdir = Path(templates_dir) if templates_dir is not None else default_templates_dir()
    env = _environment(tdir.resolve())
    for name in env.list_templates(extensions=["j2"]):
        env.get_template(name)
    css = (tdir / "report" / "report.css").read_bytes()
    _stylesheet(css)  # parsed once for the reports to come
    fetcher = AssetFetcher({"report.css": (css, _MIME["css"])})
    with _no_gc():
        HTML(string=_WARM_UP_HTML, base_url=ASSET_SCHEME, url_fetcher=fetcher).write_pdf(
            io.BytesIO(), font_config=_font_config()
        )
        fig = figures._figure(1.2)
        ax = fig.add_subplot(1, 1, 1)
        ax.plot([0.0, 1.0, 2.0], [0.0, 1.5, 1.0], label="warm-up")
        ax.set_title("warm-up")
        ax.set_xlabel("t [s]")
        ax.legend()
        figures.figure_bytes(fig)
