"""Figures of the design report, drawn with Matplotlib's object API (no pyplot state).

Every function takes plain result objects (``servosize.results``) and returns a
``matplotlib.figure.Figure`` on an Agg canvas (``raster.ReportCanvas``: text measured and
rasterised once per process), or ``None`` when the data for it is missing. ``figure_bytes``
turns one into PNG or SVG bytes for the report's asset fetcher. Inside ``reused()`` (the
report's renderer) a function re-uses its kind's figure from the last call instead of
building a new one (``pool``); the figure is then valid until it is encoded by
``figure_bytes``. Speeds are shown in rpm, everything else SI, as in the results workbook.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import math
import threading
from collections import OrderedDict
from collections.abc import Iterator, Mapping, Sequence
from typing import Any, Literal

import matplotlib as mpl
import numpy as np
from matplotlib import rc_context, ticker
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from servosize.quantities import RAD_S_TO_RPM
from servosize.report import pool
from servosize.report.pool import reused
from servosize.report.raster import ReportCanvas, png_rgb
from servosize.results import ContinuousPlot, Curve, Envelope
from servosize.units import split_header

__all__ = [
    "candidates_figure",
    "continuous_figure",
    "discrete_figure",
    "efficiency_figure",
    "envelope_figure",
    "figure_bytes",
    "fits_figure",
    "fits_key",
    "fixed_titles",
    "memo_get",
    "memo_put",
    "objective_figure",
    "profiles_figure",
    "reused",
    "thin",
]

WIDTH_IN = 6.7  # fits an A4 page with 18 mm margins
_C = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#17becf", "#7f7f7f")


def _adjust(
    height_in: float, width_in: float, left: float, right: float, bottom: float, top: float, ws: float, hs: float
) -> dict[str, float]:
    """``subplots_adjust`` keywords for margins given in inches."""
    return {
        "left": left / width_in,
        "right": 1 - right / width_in,
        "bottom": bottom / height_in,
        "top": 1 - top / height_in,
        "wspace": ws,
        "hspace": hs,
    }


def _figure(
    height_in: float,
    width_in: float = WIDTH_IN,
    *,
    left: float = 0.6,
    right: float = 0.2,
    bottom: float = 0.45,
    top: float = 0.15,
    wspace: float = 0.25,
    hspace: float = 0.3,
) -> Figure:
    """A figure on a ``ReportCanvas`` with fixed margins in inches (constrained layout doubles the time)."""
    fig = Figure(figsize=(width_in, height_in))
    ReportCanvas(fig)
    fig.subplots_adjust(**_adjust(height_in, width_in, left, right, bottom, top, wspace, hspace))
    return fig


def _figure_axes(
    kind: str,
    height_in: float,
    width_in: float = WIDTH_IN,
    *,
    nrows: int = 1,
    ncols: int = 1,
    sharex: bool = False,
    squeeze: bool = True,
    left: float = 0.6,
    right: float = 0.2,
    bottom: float = 0.45,
    top: float = 0.15,
    wspace: float = 0.25,
    hspace: float = 0.3,
) -> tuple[Figure, Any]:
    """``_figure`` and its ``subplots``; inside ``pool.reused()`` the figure of ``kind`` is re-used."""
    adjust = _adjust(height_in, width_in, left, right, bottom, top, wspace, hspace)
    return pool.figure_axes(kind, width_in, height_in, adjust, nrows=nrows, ncols=ncols, sharex=sharex, squeeze=squeeze)


MAX_POINTS = 2000
"""Most points drawn per plotted series: a figure is ~740 px wide at 110 dpi, so more adds no detail."""


def thin(x: Any, y: Any, max_points: int = MAX_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """``x, y`` reduced to at most ``max_points`` points by min/max decimation, peaks kept.

    The samples are cut into ``max_points // 2`` consecutive buckets; of each bucket the samples
    holding the smallest and the largest ``y`` are kept, in their original order, so every peak
    and trough (and the first and last sample) survives and the drawn line looks the same at the
    figure's pixel resolution. Series no longer than ``max_points`` are returned unchanged.
    NaN samples (gaps) are kept as the bucket's extreme when a bucket is all NaN.

    Parameters
    ----------
    x, y : array_like, shape (n,)
        The series (e.g. time [s] and a profile in its unit).
    max_points : int
        Upper bound of the returned length (at least 4).

    Returns
    -------
    x, y : ndarray
        The kept samples.
    """
    xa, ya = _finite(x), _finite(y)
    n = len(ya)
    if n <= max_points or xa.shape != ya.shape:
        return xa, ya
    keep = _extremes(ya, max(2, max_points // 2))
    keep[0] = keep[-1] = True
    return xa[keep], ya[keep]


def _extremes(y: np.ndarray, buckets: int) -> np.ndarray:
    """A mask of the samples holding each bucket's minimum and maximum of ``y``.

    NaN never wins a bucket unless the bucket is all NaN (then its first sample is kept, so a gap
    in the data stays a gap in the drawn line).
    """
    n = len(y)
    size = -(-n // buckets)
    pad = size * buckets - n
    nan = np.isnan(y)
    low = np.concatenate([np.where(nan, np.inf, y), np.full(pad, np.inf)]).reshape(-1, size)
    high = np.concatenate([np.where(nan, -np.inf, y), np.full(pad, -np.inf)]).reshape(-1, size)
    base = np.arange(low.shape[0]) * size
    mask = np.zeros(n, dtype=bool)
    for idx in (base + low.argmin(axis=1), base + high.argmax(axis=1)):
        mask[idx[idx < n]] = True
    return mask


def thin_indices(n: int, *series: Any, max_points: int = MAX_POINTS) -> np.ndarray | slice:
    """Sample indices keeping each bucket's extremes of every one of ``series`` (for scatter plots).

    Used for the operating cycle drawn in the speed-torque plane: the points of the smallest and
    largest speed and torque of each bucket are kept, so the cycle's extent (peak torque, top
    speed) is exactly that of the full series. ``slice(None)`` when ``n <= max_points``.
    """
    if n <= max_points:
        return slice(None)
    buckets = max(2, max_points // (2 * max(1, len(series))))
    mask = np.zeros(n, dtype=bool)
    for s in series:
        a = _finite(s)
        if a.shape == (n,):
            mask |= _extremes(a, buckets)
    mask[0] = mask[-1] = True
    return np.flatnonzero(mask)


@contextlib.contextmanager
def fixed_titles() -> Iterator[None]:
    """Axes created inside get their title at the top edge (``axes.titley`` = 1), not placed per draw.

    Matplotlib otherwise measures every Axes' y tick labels once more at each draw to move the title
    above a y-axis offset text (~10 % of the report's figure time). ``figure_bytes`` lifts a title
    that would overlap such an offset text (``_lift_titles``), the one case that placement was for.
    """
    with rc_context({"axes.titley": 1.0}):
        yield


def _lift_titles(fig: Figure, renderer: Any) -> bool:
    """Move each Axes title above its y-axis offset text where the two overlap; True if one moved."""
    moved = False
    for ax in fig.axes:
        title, off = ax.title, ax.yaxis.offsetText
        if not (title.get_text() and off.get_visible() and off.get_text()):
            continue
        t_box, o_box = title.get_window_extent(renderer), off.get_window_extent(renderer)
        if t_box.overlaps(o_box):
            lift = o_box.ymax - t_box.ymin + 2.0  # display pixels -> axes fraction below
            title.set_y(title.get_position()[1] + lift / max(ax.bbox.height, 1.0))
            moved = True
    return moved


def figure_bytes(fig: Figure, fmt: Literal["png", "svg"] = "png", dpi: int = 110) -> bytes:
    """Render ``fig`` to PNG (``dpi``) or SVG bytes.

    PNG: drawn once on the Agg canvas (twice if a title had to be lifted above an offset text,
    see ``fixed_titles``) and saved as an opaque RGB image (the figures have a white
    background, so dropping the alpha channel changes no pixel) with fast zlib compression
    (``raster.png_rgb``: unfiltered rows, zlib level 1). An alpha channel would become a second,
    separately compressed soft-mask image in the PDF; the RGB file's zlib stream goes into the PDF
    as it is (``pdf_images``).
    """
    buf = io.BytesIO()
    if fmt == "png":
        fig.set_dpi(dpi)
        canvas = fig.canvas if isinstance(fig.canvas, ReportCanvas) else ReportCanvas(fig)
        canvas.draw()
        if _lift_titles(fig, canvas.get_renderer()):
            canvas.draw()
        buf.write(png_rgb(canvas.buffer_rgba(), dpi))
    else:
        canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
        fig.set_dpi(dpi)
        canvas.draw()
        _lift_titles(fig, canvas.get_renderer())
        fig.savefig(buf, format=fmt, dpi=dpi, metadata={"Date": None})
    # No ``fig.clear()``: it re-creates every Axes' ticks before dropping them (~70 ms for the
    # 9-panel fits figure). The figure is garbage once returned; only its pixel buffer is freed now.
    fig.canvas.renderer = None
    fig.canvas._lastKey = None
    pool.release(fig)
    return buf.getvalue()


def _log_ratio_axis(axis: Any) -> None:
    """Log scale for a gear-ratio axis with plain labels at 1, 2, 5, 10, ..."""
    axis.set_major_locator(ticker.LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(ticker.FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(ticker.NullFormatter())


def _finite(a: Any) -> np.ndarray:
    return np.asarray(a, dtype=float)


def _column(profiles: Mapping[str, np.ndarray], unit: str, names: Sequence[str] = ()) -> tuple[str, np.ndarray] | None:
    parsed = [(h, *split_header(h)) for h in profiles]
    for want in names:
        for h, n, u in parsed:
            if n == want and u == unit:
                return n, _finite(profiles[h])
    for h, n, u in parsed:
        if u == unit:
            return n, _finite(profiles[h])
    return None


_POWER_NAMES = {
    "P_m": "P_m mechanical",
    "P_Cu": "P_Cu copper loss",
    "P_Fe": "P_Fe iron loss",
    "P_inv": "P_inv inverter loss",
    "P_el": "P_el electric",
}


def profiles_figure(profiles: Mapping[str, np.ndarray]) -> Figure | None:
    """Motor torque, speed, current and powers over one cycle (2 x 2 panels)."""
    t = _column(profiles, "s", ("t",))
    if t is None or len(t[1]) == 0:
        return None
    t_s = t[1]
    fig, ax = _figure_axes("profiles", 4.8, nrows=2, ncols=2, sharex=True, top=0.45, left=0.65, wspace=0.3, hspace=0.45)
    panels = [
        (ax[0, 0], _column(profiles, "N m", ("M",)), 1.0, "Motor torque M [N m]", "M [N m]"),
        (ax[0, 1], _column(profiles, "rad/s", ("omega_m",)), RAD_S_TO_RPM, "Motor speed n [rpm]", "n [rpm]"),
        (ax[1, 0], _column(profiles, "A", ("I",)), 1.0, "Current I [A] (RMS)", "I [A]"),
    ]
    for a, col, factor, label, ylabel in panels:
        if col is not None:
            a.plot(*thin(t_s, col[1] * factor), color=_C[0], lw=1.2)
        else:
            a.text(0.5, 0.5, "not available\n(datasheet lacks the data)", ha="center", va="center", fontsize=7,
                   transform=a.transAxes, color="#777777")  # fmt: skip
        a.set_title(label, fontsize=9)
        a.set_ylabel(ylabel, fontsize=8)
    pa = ax[1, 1]
    k = 0
    for h, values in profiles.items():
        name, unit = split_header(h)
        if unit == "W":
            pa.plot(*thin(t_s, values), lw=1.0, color=_C[k % len(_C)], label=_POWER_NAMES.get(name, name))
            k += 1
    pa.set_ylabel("P [W]", fontsize=8)
    pa.set_title("Power [W]", fontsize=9)
    if k:
        pa.legend(fontsize=6, ncols=2, loc="best")
    for a in ax.flat:
        a.grid(True, lw=0.3)
        a.tick_params(labelsize=7)
    for a in ax[1]:
        a.set_xlabel("Time t [s]", fontsize=8)
    fig.suptitle("Motor-shaft profiles over one cycle", fontsize=9, y=0.995)
    return fig


def _rating(ratings: Mapping[str, Any] | None, key: str) -> float | None:
    if not ratings:
        return None
    v = ratings.get(key)
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def _cycle(env: Envelope) -> tuple[np.ndarray, np.ndarray]:
    """The operating cycle's (speed [rpm], torque [N m]) points, thinned keeping their extremes."""
    ws = _finite(env.cycle_speed_rad_s) * RAD_S_TO_RPM
    wm = _finite(env.cycle_torque_nm)
    if ws.shape != wm.shape:
        return ws, wm
    keep = thin_indices(len(ws), ws, wm)
    return ws[keep], wm[keep]


def envelope_figure(env: Envelope | None, ratings: Mapping[str, Any] | None = None) -> Figure | None:
    """The speed-torque plane: S1 and peak curves, rated point, n_max, the cycle and its RMS point.

    ``ratings`` are the motor's datasheet values (``selection.review`` ``motor`` block, SI):
    ``M_n_nm`` at ``omega_n_rad_s`` gives the rated point, ``M_max_nm`` the peak line when the
    envelope has no peak curve, ``omega_max_rad_s`` the speed limit. Speeds in rpm.
    """
    if env is None:
        return None
    fig, ax = _figure_axes("envelope", 3.6, top=0.3, right=0.2)
    w = _finite(env.speed_rad_s) * RAD_S_TO_RPM
    ws, wm = _cycle(env)
    ax.plot(ws, wm, ".", ms=2, color=_C[2], label="operating cycle M(n)", rasterized=True)
    if env.continuous_torque_nm is not None:
        c = _finite(env.continuous_torque_nm)
        ax.plot(w, c, color=_C[0], lw=1.4, label="continuous duty S1 (eq. 3.37)")
        ax.plot(w, -c, color=_C[0], lw=1.4)
    else:
        ax.plot([], [], " ", label="S1 curve: not available\n(datasheet lacks R_pp / losses)")
    M_n, w_n = _rating(ratings, "M_n_nm"), _rating(ratings, "omega_n_rad_s")
    M_max, w_max = _rating(ratings, "M_max_nm"), _rating(ratings, "omega_max_rad_s")
    if env.peak_torque_nm is not None:
        p = _finite(env.peak_torque_nm)
        ax.plot(w, p, color=_C[1], lw=1.4, label="peak torque")
        ax.plot(w, -p, color=_C[1], lw=1.4)
    elif M_max is not None:
        ax.axhline(M_max, color=_C[1], lw=1.2, ls="--", label="peak torque M_max")
        ax.axhline(-M_max, color=_C[1], lw=1.2, ls="--")
    if M_n is not None:
        ax.axhline(M_n, color=_C[0], lw=0.9, ls=":", label="rated torque M_n (RMS limit)")
        ax.axhline(-M_n, color=_C[0], lw=0.9, ls=":")
        if w_n is not None:
            ax.plot([w_n * RAD_S_TO_RPM], [M_n], "s", ms=6, color=_C[0], markeredgecolor="black",
                    label="rated point (n_n, M_n)")  # fmt: skip
    if w_max is not None:
        ax.axvline(w_max * RAD_S_TO_RPM, color="#555555", lw=0.9, ls="-.", label="maximum speed n_max")
        ax.axvline(-w_max * RAD_S_TO_RPM, color="#555555", lw=0.9, ls="-.")
    ax.plot(
        [env.rms_speed_rad_s * RAD_S_TO_RPM],
        [env.rms_torque_nm],
        "D",
        ms=7,
        color=_C[3],
        markeredgecolor="black",
        label="RMS point (n_rms, M_rms)",
    )
    ax.axhline(0, color="black", lw=0.5)
    ax.set_title(f"Speed-torque plane of {env.motor}", fontsize=9)
    ax.set_xlabel("Motor speed n [rpm]", fontsize=8)
    ax.set_ylabel("Motor torque M [N m]", fontsize=8)
    ax.grid(True, lw=0.3)
    ax.tick_params(labelsize=7)
    ax.legend(fontsize=6, loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False)
    fig.subplots_adjust(right=1 - 2.1 / WIDTH_IN)
    return fig


def candidates_figure(
    sweep: Sequence[Mapping[str, Any]],
    value_label: str = "objective",
    best: Mapping[str, Any] | None = None,
    top: int = 10,
) -> Figure | None:
    """The ``top`` ranked feasible pairs of the sweep as bars of the objective; the selected one marked.

    Only feasible pairs with an objective value appear (infeasible ones are in the ranking table).
    """
    ranked = sorted(
        (e for e in sweep if e.get("feasible") and _pos(e.get("objective")) is not None),
        key=lambda e: float(e["objective"]),
    )[:top]
    if not ranked:
        return None
    labels = [f"{e.get('motor', '?')} + {e.get('gearbox', '?')} (beta {float(e.get('beta') or 0):.3g})" for e in ranked]
    longest = max(len(t) for t in labels)
    fig, ax = _figure_axes(
        "candidates", 0.9 + 0.26 * len(ranked), left=min(3.6, 0.3 + 0.058 * longest), top=0.3, bottom=0.45
    )
    values = [float(e["objective"]) for e in ranked]

    def chosen(e: Mapping[str, Any]) -> bool:
        return bool(best) and e.get("motor") == best.get("motor") and e.get("gearbox") == best.get("gearbox")

    colours = ["#d62728" if chosen(e) else _C[0] for e in ranked]
    ax.barh(range(len(ranked)), values, color=colours, height=0.6)
    for y, (v, e) in enumerate(zip(values, ranked, strict=True)):
        ax.text(v, y, f" {v:.4g}" + ("  selected" if chosen(e) else ""), va="center", fontsize=6.5)
    ax.set_yticks(range(len(ranked)))
    ax.set_yticklabels(labels, fontsize=7)
    ax.invert_yaxis()
    ax.set_xlim(0, max(values) * 1.3)
    ax.set_xlabel(value_label, fontsize=8)
    ax.set_title(f"Ranked feasible motor-gearbox pairs (best {len(ranked)})", fontsize=9)
    ax.grid(True, axis="x", lw=0.3)
    ax.tick_params(axis="x", labelsize=7)
    return fig


ETA_LEVELS = (0.0, 0.5, 0.6, 0.7, 0.8, 0.85, 0.88, 0.9, 0.92, 0.94, 0.95, 0.96, 0.97, 0.98, 1.0)
"""Contour levels of every efficiency map (report and ``servosize motor --plot``)."""


def efficiency_map_axes(fig: Figure, ax: Any, speed_rad_s: Any, torque_nm: Any, eta: Any, *, fontsize: int = 8) -> Any:
    """The one efficiency-map drawing: motor efficiency (eq. 3.46) over speed [rpm] and torque [N m].

    Filled contours at ``ETA_LEVELS``, thin labelled contour lines, a colour bar; NaN (outside
    the envelope) left blank. Used by ``efficiency_figure`` (report) and the motor command's
    ``--plot`` (figs. 3.7, 3.11), which add their own points and curves.

    Parameters
    ----------
    speed_rad_s : array, shape (n,)
        Grid speeds. [rad/s]
    torque_nm : array, shape (m,)
        Grid torques. [N m]
    eta : array, shape (m, n)
        Efficiency on the grid (torque x speed). [-]

    Returns
    -------
    matplotlib.contour.QuadContourSet
        The filled contours.
    """
    W = _finite(speed_rad_s) * RAD_S_TO_RPM
    T = _finite(torque_nm)
    masked = np.ma.masked_invalid(_finite(eta))
    cs = ax.contourf(W, T, masked, levels=ETA_LEVELS, cmap="viridis")
    lines = ax.contour(W, T, masked, levels=ETA_LEVELS[1:-1], colors="white", linewidths=0.4)
    ax.clabel(lines, fmt="%.2f", fontsize=max(fontsize - 2, 5))
    cb = fig.colorbar(cs, ax=ax)
    cb.set_label("Motor efficiency eta_m (eq. 3.46) [-]", fontsize=fontsize)
    cb.ax.tick_params(labelsize=fontsize - 1)
    ax.set_xlabel("Motor speed n [rpm]", fontsize=fontsize)
    ax.set_ylabel("Motor torque M [N m]", fontsize=fontsize)
    ax.tick_params(labelsize=fontsize - 1)
    return cs


def efficiency_figure(env: Envelope | None) -> Figure | None:
    """Motor efficiency map (eq. 3.46) as filled contours with the operating points."""
    if env is None or env.eta_map is None or env.map_speed_rad_s is None or env.map_torque_nm is None:
        return None
    eta = _finite(env.eta_map)
    if not np.isfinite(eta).any():
        return None
    fig, ax = _figure_axes("efficiency", 3.6, top=0.3)
    efficiency_map_axes(fig, ax, env.map_speed_rad_s, env.map_torque_nm, eta)
    ax.plot(
        *_cycle(env),
        ".",
        ms=2,
        color="#ff4040",
        label="operating cycle",
        rasterized=True,
    )
    ax.set_title(f"Efficiency map of {env.motor} (eq. 3.46)", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    return fig


def _pos(v: Any) -> float | None:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) and f > 0 else None


def discrete_figure(entries: Sequence[Mapping[str, Any]], max_motors: int = 24) -> Figure | None:
    """Gear-ratio ranges per motor on a log axis, with the optimal ratios (after thesis fig. 4.5).

    A horizontal segment from ``beta_min`` to ``beta_max`` (eq. 4.14) per feasible motor;
    markers at ``beta_rms`` (eq. 4.13), ``beta_e_mot``, ``beta_e_tot`` and ``beta_peak``.
    The thesis plots tau_r = 1/beta; this figure plots beta itself.
    """
    rows = [e for e in entries if any(_pos(e.get(k)) for k in ("beta_min", "beta_rms", "beta_peak"))][:max_motors]
    if not rows:
        return None
    longest = max(len(str(e.get("motor", "?"))) + (0 if e.get("feasible") else 13) for e in rows)
    height = 1.3 + 0.24 * len(rows)
    fig, ax = _figure_axes("discrete", height + 0.25, left=min(3.0, 0.25 + 0.062 * longest), top=0.8, bottom=0.45)
    marks = (  # thesis fig. 4.5: blue dot M_rms, green cross linear, black asterisk quadratic E_mot
        ("beta_rms", "o", _C[0], "beta_rms (min M_rms)"),
        ("beta_e_mot_linear", "x", _C[2], "beta_e_mot, linear g (min E_mot)"),
        ("beta_e_mot", "*", "black", "beta_e_mot, quadratic g (min E_mot)"),
        ("beta_e_tot", "D", "#ff7f0e", "beta_e_tot (min E_tot)"),
        ("beta_peak", "P", "#9467bd", "beta_peak (min M_peak)"),
    )
    # One line per kind (the ranges, each marker) over all motors, drawn in the per-motor order
    # (range, beta_min, beta_max, the marks): rows are 0.24 in apart, so no two motors' symbols
    # overlap and the pixels are those of one line per symbol; the legend lists the kinds in the
    # order they first appear from the top.
    styles = {
        "min": (">", _C[0], _C[0], 6, "beta_min"),
        "max": ("<", _C[1], _C[1], 6, "beta_max"),
        **{k: (m, c, "none" if k == "beta_e_tot" else c, 8 if m == "*" else 6, label) for k, m, c, label in marks},
    }
    points: dict[str, tuple[list[float], list[float]]] = {k: ([], []) for k in styles}
    ranges: tuple[list[float], list[float]] = ([], [])
    first_seen: list[str] = []

    def add(key: str, v: float, y: int) -> None:
        points[key][0].append(v)
        points[key][1].append(y)
        if key not in first_seen:
            first_seen.append(key)

    for y, e in enumerate(rows):
        lo, hi = _pos(e.get("beta_min")), _pos(e.get("beta_max"))
        if lo and hi:
            ranges[0].extend((lo, hi, np.nan))
            ranges[1].extend((y, y, np.nan))
            add("min", lo, y)
            add("max", hi, y)
        for key, *_ in marks:
            v = _pos(e.get(key))
            if v:
                add(key, v, y)
    if ranges[0]:
        ax.plot(*ranges, color="#555555", lw=2, solid_capstyle="butt")
    handles: dict[str, Any] = {}
    for key, (m, colour, face, ms, label) in styles.items():
        if points[key][0]:
            (handles[key],) = ax.plot(*points[key], m, ms=ms, color=colour, markerfacecolor=face, label=label)
    ax.set_xscale("log")
    _log_ratio_axis(ax.xaxis)
    ax.set_yticks(range(len(rows)))
    ax.set_yticklabels(
        [f"{e.get('motor', '?')}{'' if e.get('feasible') else ' (infeasible)'}" for e in rows], fontsize=7
    )
    ax.invert_yaxis()
    ax.set_xlabel("Gear ratio beta = n_motor / n_load [-] (log scale)", fontsize=8)
    fig.suptitle("Discrete method: admissible gear ratios per motor (ideal gearbox, eq. 4.14)", fontsize=9, y=0.995)
    ax.grid(True, which="both", axis="x", lw=0.3)
    ax.tick_params(axis="x", labelsize=7)
    ax.legend(
        [handles[k] for k in first_seen],
        [styles[k][4] for k in first_seen],
        fontsize=6,
        loc="lower center",
        bbox_to_anchor=(0.5, 1.0),
        ncols=3,
        frameon=False,
    )
    return fig


def continuous_figure(plot: ContinuousPlot | None, value_label: str = "objective") -> Figure | None:
    """Objective contours over (alpha, beta) with the feasible region, minima and catalog pairs (figs. 5.7-5.11)."""
    if plot is None:
        return None
    value = _finite(plot.value)
    alpha, beta = _finite(plot.alpha), _finite(plot.beta)
    if value.shape != (len(beta), len(alpha)) or not np.isfinite(value).any():
        return None
    fig, ax = _figure_axes("continuous", 3.8, top=0.3, left=0.75)
    masked = np.ma.masked_invalid(value)
    cs = ax.contourf(alpha, beta, masked, levels=18, cmap="viridis")
    ax.contour(alpha, beta, masked, levels=cs.levels, colors="white", linewidths=0.3)
    cb = fig.colorbar(cs, ax=ax)
    cb.set_label(value_label, fontsize=8)
    cb.ax.tick_params(labelsize=7)
    feasible = np.asarray(plot.feasible, dtype=bool)
    if feasible.shape == value.shape and not feasible.all():
        ax.contourf(alpha, beta, (~feasible).astype(float), levels=[0.5, 1.5], colors="none", hatches=["////"])
        ax.contourf(alpha, beta, (~feasible).astype(float), levels=[0.5, 1.5], colors=["#ffffff"], alpha=0.45)
        if feasible.any():
            ax.contour(alpha, beta, feasible.astype(float), levels=[0.5], colors="#d62728", linewidths=1.2)
    if plot.catalog_points:
        pts = np.asarray(plot.catalog_points, dtype=float)
        ax.plot(pts[:, 0], pts[:, 1], "o", ms=2.5, color="black", label="catalog pairs")
    if plot.minima:
        mins = np.asarray([m[:2] for m in plot.minima], dtype=float)
        ax.plot(mins[:, 0], mins[:, 1], "x", ms=8, mew=2, color="#ff7f0e", label="local minima")
    if plot.optimum is not None:
        ax.plot(
            [plot.optimum[0]], [plot.optimum[1]], "*", ms=14, color="#ff2020", markeredgecolor="black", label="optimum"
        )
    if (beta > 0).all():
        ax.set_yscale("log")
        _log_ratio_axis(ax.yaxis)
    ax.set_xlabel("Motor size index alpha [-]", fontsize=8)
    ax.set_ylabel("Gear ratio beta = n_motor / n_load [-]", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.legend(fontsize=7, loc="upper right", framealpha=0.9)
    ax.set_title("Continuous selection (ch. 5); hatched: infeasible, red line: feasible boundary", fontsize=8)
    return fig


def fits_figure(fits: Sequence[Curve], points: Sequence[Curve]) -> Figure | None:
    """Catalog parameter fits against the catalog points (figs. 5.1, 5.3), one panel per fit.

    Kept light, as it has the most panels of the report: the fit's name (parameter and model)
    is the panel title and a single figure legend explains line and dots, instead of a legend
    per panel; at most 5 ticks per axis.
    """
    if not fits and not points:
        return None
    n = max(len(fits), len(points))
    cols = min(n, 3)
    rows = -(-n // cols)
    fig, grid = _figure_axes(
        "fits", 2.3 * rows + 0.25, nrows=rows, ncols=cols, squeeze=False, left=0.7, top=0.5, wspace=0.45, hspace=0.6
    )
    axes = np.atleast_1d(grid).ravel()
    handles: dict[str, Any] = {}
    for k in range(n):
        ax = axes[k]
        title = ""
        if k < len(fits):
            f = fits[k]
            (line,) = ax.plot(_finite(f.x), _finite(f.y), color=_C[0], lw=1.2)
            handles.setdefault("fit (model in the panel title)", line)
            ax.set_xlabel(f.x_label, fontsize=7)
            ax.set_ylabel(f.y_label, fontsize=7)
            title = f.name
        if k < len(points):
            p = points[k]
            (dots,) = ax.plot(_finite(p.x), _finite(p.y), "o", ms=3.5, color=_C[1])
            handles.setdefault("catalog values", dots)
            if not ax.get_xlabel():
                ax.set_xlabel(p.x_label, fontsize=7)
                ax.set_ylabel(p.y_label, fontsize=7)
            title = title or p.name
        ax.set_title(title.replace(" (", "\n(", 1) if len(title) > 30 else title, fontsize=7)
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_locator(ticker.MaxNLocator(nbins=5, steps=(1, 2, 2.5, 5, 10)))
        ax.grid(True, lw=0.3)
        ax.tick_params(labelsize=6)
    for ax in axes[n:]:
        ax.set_visible(False)
    if handles:
        fig.legend(
            list(handles.values()),
            list(handles),
            loc="upper center",
            ncols=len(handles),
            fontsize=7,
            frameon=False,
            bbox_to_anchor=(0.5, 1.0),
        )
    return fig


MEMO_SIZE = 8
"""Encoded figures kept by ``memo_put`` (least recently used dropped first)."""

_MEMO: OrderedDict[tuple, bytes] = OrderedDict()
_MEMO_LOCK = threading.Lock()


def fits_key(fits: Sequence[Curve], points: Sequence[Curve]) -> tuple:
    """A key of everything ``fits_figure`` draws: the curves' names, labels and data, bit for bit.

    The fits figure shows the catalog's parameter fits (chapter 5), the same for every axis and
    workbook sized against the same catalog, so the report keeps its PNG (``memo_get`` /
    ``memo_put``) under this key (with a digest of every ``rcParams`` value, then format and
    resolution).
    """
    h = hashlib.blake2b(digest_size=20)
    for group in (fits, points):
        h.update(b"|group|%d" % len(group))
        for c in group:
            for text in (c.name, c.x_label, c.y_label):
                h.update(b"|s|" + str(text).encode("utf-8", "surrogatepass"))
            for a in (c.x, c.y):
                arr = np.ascontiguousarray(_finite(a))
                h.update(b"|a|" + str(arr.shape).encode() + arr.tobytes())
    rc = sorted(dict.items(mpl.rcParams), key=lambda kv: kv[0])  # raw values: reading "backend" would resolve it
    h.update(b"|rc|" + repr(rc).encode("utf-8", "backslashreplace"))
    return ("fits", h.hexdigest())


def memo_get(key: tuple) -> bytes | None:
    """The encoded figure kept under ``key``, or None."""
    with _MEMO_LOCK:
        data = _MEMO.get(key)
        if data is not None:
            _MEMO.move_to_end(key)
        return data


def memo_put(key: tuple, data: bytes) -> None:
    """Keep ``data`` under ``key`` (at most ``MEMO_SIZE`` figures)."""
    with _MEMO_LOCK:
        _MEMO[key] = data
        _MEMO.move_to_end(key)
        while len(_MEMO) > MEMO_SIZE:
            _MEMO.popitem(last=False)


def objective_figure(curves: Sequence[Curve], y_label: str = "objective") -> Figure | None:
    """Objective against gear ratio for the leading candidates (log beta)."""
    if not curves:
        return None
    fig, ax = _figure_axes("objective", 3.2, top=0.3)
    log_ok = True
    for k, c in enumerate(curves):
        x, y = _finite(c.x), _finite(c.y)
        log_ok &= bool(x.size and (x[np.isfinite(x)] > 0).all())
        ax.plot(x, y, color=_C[k % len(_C)], lw=1.3, label=c.name)
        i = int(np.nanargmin(y)) if np.isfinite(y).any() else None
        if i is not None:
            ax.plot([x[i]], [y[i]], "o", ms=4, color=_C[k % len(_C)])
    if log_ok:
        ax.set_xscale("log")
        _log_ratio_axis(ax.xaxis)
    own_x = curves[0].x_label
    ax.set_xlabel("Gear ratio beta = n_motor / n_load [-]" if not own_x or own_x == "beta [-]" else own_x, fontsize=8)
    own = curves[0].y_label
    ax.set_ylabel(own if own and split_header(own)[1] else y_label, fontsize=8)
    ax.set_title("Discrete method: objective against gear ratio (ideal gearbox, ch. 4)", fontsize=9)
    ax.grid(True, which="both", lw=0.3)
    ax.tick_params(labelsize=7)
    ax.legend(fontsize=7, loc="upper center")
    return fig


def thermal_figure(profiles: Mapping[str, np.ndarray], thermal: Mapping[str, Any] | None) -> Figure | None:
    """Winding (and housing) temperature of the cycle-periodic state with T_max (issue 13)."""
    t = _column(profiles, "s", ("t",))
    if t is None or "T_w [C]" not in profiles:
        return None
    t_s = t[1]
    fig, ax = _figure_axes("thermal", 2.6, top=0.3)
    ax.plot(*thin(t_s, profiles["T_w [C]"]), color=_C[0], lw=1.2, label="winding T_w")
    if "T_h [C]" in profiles:
        ax.plot(*thin(t_s, profiles["T_h [C]"]), color=_C[1 % len(_C)], lw=1.0, label="housing T_h")
    t_max = (thermal or {}).get("model", {}).get("T_max_c") if isinstance(thermal, Mapping) else None
    if isinstance(t_max, int | float) and math.isfinite(t_max):
        ax.axhline(t_max, color="#D62728", lw=1.0, ls="--", label=f"T_max = {t_max:g} C")
    amb = (thermal or {}).get("ambient_temperature_c") if isinstance(thermal, Mapping) else None
    if isinstance(amb, int | float) and math.isfinite(amb):
        ax.axhline(amb, color="#777777", lw=0.8, ls=":", label=f"ambient {amb:g} C")
    ax.set_xlabel("Time t [s]", fontsize=8)
    ax.set_ylabel("T [C]", fontsize=8)
    ax.grid(True, lw=0.3)
    ax.tick_params(labelsize=7)
    ax.legend(fontsize=6, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncols=4, frameon=False)
    return fig
