"""One Matplotlib figure per kind, re-used from figure to figure while a report is drawn (issue 16).

Creating a figure's Axes and, at its first draw, every tick (two lines, a grid line and two
labels each, a few hundred per report) is a third of a figure's cost. Inside ``reused()`` the
figure functions of ``servosize.report.figures`` take their figure from a per-thread pool: one
per kind and subplot grid, kept for the process. Handing one out again (``figure_axes``)

- removes what the previous use added at figure level: colour-bar and other extra Axes, figure
  legends, texts (``suptitle``), lines, patches and images;
- clears each of its Axes with ``Axes.clear`` (scales, limits, locators, formatters, labels,
  titles, legends and every data artist back to a fresh Axes') but keeps the Axes' existing tick
  objects instead of building new ones (``Axis.clear`` and the spines' default position would
  drop them: ``reset_ticks`` is a no-op meanwhile) and its background patch, to which the kept
  ticks stay clipped (``Axis.set_clip_path`` is a no-op meanwhile; the patch ``clear`` makes is
  its equal and is dropped);
- restores each Axes' grid cell, anchor and visibility, and the figure's resolution (``figure_bytes``
  sets the PNG's; contour labels are placed in pixels before the draw), and sets size and margins.

Ticks carry the tick parameters their last use set; every figure function sets the same ones on
every call (``tick_params``, ``grid``, tick-label sizes), so a re-used figure draws the same
pixels as a fresh one: tests/test_report_figure_reuse.py draws each kind after a different
dataset on the re-used figure and compares it with a fresh figure byte for byte.

Outside ``reused()`` (the default: the functions' own callers, ``servosize motor --plot``) every
call builds a new figure as before. A figure handed out is the pool's until ``release`` (called by
``figures.figure_bytes`` once the image is encoded); a kind asked for again before that gets a new
figure, which then takes the pool's place.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Iterator, Mapping
from contextvars import ContextVar
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from servosize.report.raster import ReportCanvas

__all__ = ["clear", "figure_axes", "release", "reused", "warm_up"]

_ACTIVE: ContextVar[bool] = ContextVar("servosize_report_reuse_figures", default=False)
_LOCAL = threading.local()


@dataclass
class _Entry:
    fig: Figure
    axes: Any  # what Figure.subplots returned (an Axes or an array of them)
    main: list[Any]
    cells: list[tuple[Any, Any]] = field(default_factory=list)  # (subplotspec, anchor) per main Axes
    dpi: float = 100.0  # at creation: layout done before drawing (contour labels) is in pixels
    busy: bool = True


def _pool() -> dict[tuple, _Entry]:
    pool = getattr(_LOCAL, "pool", None)
    if pool is None:
        pool = _LOCAL.pool = {}
    return pool


@contextlib.contextmanager
def reused() -> Iterator[None]:
    """Figure functions called inside take their figures from this thread's pool."""
    token = _ACTIVE.set(True)
    try:
        yield
    finally:
        _ACTIVE.reset(token)


def _new(width_in: float, height_in: float, adjust: Mapping[str, float], grid: tuple) -> _Entry:
    nrows, ncols, sharex, squeeze = grid
    fig = Figure(figsize=(width_in, height_in))
    ReportCanvas(fig)
    fig.subplots_adjust(**adjust)
    axes = fig.subplots(nrows, ncols, sharex=sharex, squeeze=squeeze)
    main = list(np.ravel(axes)) if isinstance(axes, np.ndarray) else [axes]
    return _Entry(fig, axes, main, [(a.get_subplotspec(), a.get_anchor()) for a in main], fig.get_dpi())


def _keep_ticks() -> None:
    """Stands in for ``Axis.reset_ticks`` while a pooled Axes is cleared."""


def _keep_clip(path: Any, transform: Any = None) -> None:
    """Stands in for ``Axis.set_clip_path`` while a pooled Axes is cleared (its patch is kept)."""


def _recycle(e: _Entry, width_in: float, height_in: float, adjust: Mapping[str, float]) -> None:
    fig = e.fig
    for a in list(fig.axes):
        if not any(a is m for m in e.main):
            a.remove()  # colour bars
    for group in (fig.legends, fig.texts, fig.lines, fig.patches, fig.images, fig.artists):
        for artist in list(group):
            artist.remove()
    for ax, (cell, anchor) in zip(e.main, e.cells, strict=True):
        axes = list(ax._axis_map.values())
        patch = ax.patch
        for axis in axes:  # Axis.clear and a spine's default position would drop the ticks: keep them
            axis.reset_ticks = _keep_ticks
            axis.set_clip_path = _keep_clip  # and they stay clipped to the background patch kept below
        try:
            ax.clear()
            for spine in ax.spines.values():
                spine.get_spine_transform()  # sets the default position now (resetting no ticks)
        finally:
            for axis in axes:
                del axis.reset_ticks
                del axis.set_clip_path
        ax.patch = patch  # the new one is its equal (Axes._gen_axes_patch, the Axes' face colour)
        if getattr(ax, "_colorbars", None):
            ax._colorbars.clear()
        ax.set_subplotspec(cell)
        ax.set_anchor(anchor)
        ax.set_visible(True)
    fig.set_dpi(e.dpi)
    fig.set_size_inches(width_in, height_in)
    fig.subplots_adjust(**adjust)


def figure_axes(
    kind: str,
    width_in: float,
    height_in: float,
    adjust: Mapping[str, float],
    *,
    nrows: int = 1,
    ncols: int = 1,
    sharex: bool = False,
    squeeze: bool = True,
) -> tuple[Figure, Any]:
    """A figure on a ``ReportCanvas`` with ``Figure.subplots(nrows, ncols, ...)``'s Axes.

    Parameters
    ----------
    kind : str
        The figure's kind (one pool entry per kind and subplot grid).
    width_in, height_in : float
        Figure size. [in]
    adjust : mapping
        ``Figure.subplots_adjust`` keywords (figure fractions).
    nrows, ncols, sharex, squeeze
        As ``Figure.subplots``.

    Returns
    -------
    fig : Figure
    axes : Axes or ndarray of Axes
        As ``Figure.subplots`` returns them.
    """
    grid = (nrows, ncols, bool(sharex), bool(squeeze))
    if not _ACTIVE.get():
        e = _new(width_in, height_in, adjust, grid)
        return e.fig, e.axes
    pool, key = _pool(), (kind, *grid)
    e = pool.get(key)
    if e is None or e.busy:
        e = pool[key] = _new(width_in, height_in, adjust, grid)
        return e.fig, e.axes
    e.busy = True
    _recycle(e, width_in, height_in, adjust)
    return e.fig, e.axes


def release(fig: Figure) -> None:
    """Give ``fig`` back to its pool (no-op for a figure that is not a pooled one)."""
    for e in _pool().values():
        if e.fig is fig:
            e.busy = False
            return


def clear() -> None:
    """Forget this thread's pooled figures (the next use of each kind builds a new one)."""
    _pool().clear()


WARM_UP_FIT_PANELS = 9
"""Panels of the fits figure ``warm_up`` draws: the 3 x 3 grid of the bundled catalogs' 9 fits."""


def _warm_up_figures() -> list[tuple[str, Any]]:
    """(kind, figure maker) for every kind a one-axis report can draw, on tiny synthetic data.

    Every report draws profiles, envelope, candidates, discrete, objective, continuous, fits and the
    machine's bus (a one-axis machine); efficiency and thermal come with a motor's efficiency map and
    a thermal model.

    The labels and units are the report's own (profile headers as the pipeline names them, the
    fits' axis labels), so the strings the text cache rasterises here are those of real reports.
    Motion-law optimisation and the Pareto front are left out: a report draws them only for a
    motion-law optimisation or a trade-off study.
    """
    from servosize.report import figures
    from servosize.report.machine import machine_figure
    from servosize.results import ContinuousPlot, Curve, Envelope

    t = np.linspace(0.0, 1.0, 40)
    s = np.sin(2 * np.pi * t)
    profiles = {
        "t [s]": t,
        "omega_m [rad/s]": 200.0 * s,
        "M [N m]": 3.0 * np.cos(2 * np.pi * t),
        "I [A]": 2.0 * s,
        "P_m [W]": 600.0 * s * np.cos(2 * np.pi * t),
        "P_Cu [W]": 10.0 * s**2,
        "P_el [W]": 600.0 * s + 10.0,
        "T_w [C]": 40.0 + 20.0 * t,
        "T_h [C]": 40.0 + 5.0 * t,
    }
    w = np.linspace(0.0, 600.0, 12)
    m = np.linspace(-9.0, 9.0, 10)
    eta = 0.5 + 0.45 * np.outer(1.0 - np.abs(m) / 10.0, w / 600.0)
    env = Envelope(
        motor="M-1",
        speed_rad_s=w,
        continuous_torque_nm=6.0 - 2.0 * (w / 600.0) ** 2,
        peak_torque_nm=np.full_like(w, 9.0),
        cycle_speed_rad_s=profiles["omega_m [rad/s]"],
        cycle_torque_nm=profiles["M [N m]"],
        rms_speed_rad_s=141.0,
        rms_torque_nm=2.1,
        map_speed_rad_s=w,
        map_torque_nm=m,
        eta_map=eta,
    )
    ratings = {"M_n_nm": 5.0, "omega_n_rad_s": 300.0, "M_max_nm": 9.0, "omega_max_rad_s": 600.0}
    sweep = [
        {"motor": f"M-{k}", "gearbox": "G-1", "beta": 2.0 + k, "feasible": True, "objective": 10.0 + k}
        for k in range(10)  # as many as the figure shows (its y ticks are created once)
    ]
    discrete = [
        {"motor": f"M-{k}", "feasible": True, "beta_min": 0.05 * 1.3**k, "beta_max": 20.0 * 1.3**k,
         "beta_rms": 1.0 * 1.3**k, "beta_e_mot": 1.1 * 1.3**k, "beta_e_mot_linear": 1.2 * 1.3**k,
         "beta_e_tot": 1.3 * 1.3**k, "beta_peak": 1.4 * 1.3**k}
        for k in range(24)  # as many motors as the figure shows, ratios over 4 decades (log ticks)
    ]  # fmt: skip
    beta = np.linspace(1.0, 10.0, 9)
    curves = [
        Curve(f"M-{k} + ideal gearbox", beta, (beta - 4.0 - k) ** 2 + 5.0, "beta [-]", "E_tot [J]") for k in (0, 1)
    ]
    alpha = np.linspace(0.0, 1.0, 8)
    value = np.add.outer((beta - 4.0) ** 2, 10.0 * alpha)
    fits = [
        Curve(f"p{k} (polynomial 2)", alpha, 1.0 + alpha**2 * k, "alpha [-]", "J_m [kg m^2]")
        for k in range(WARM_UP_FIT_PANELS)
    ]
    plot = ContinuousPlot(
        objective="total_energy",
        alpha=alpha,
        beta=beta,
        value=value,
        feasible=value < 30.0,
        minima=[(0.1, 4.0, 5.0)],
        optimum=(0.1, 4.0, 5.0),
        catalog_points=[(0.2, 3.0), (0.6, 5.0)],
        fits=fits,
        fit_points=fits,
    )
    thermal = {"model": {"T_max_c": 155.0}, "ambient_temperature_c": 40.0}
    p_dc = profiles["P_el [W]"]
    bus = SimpleNamespace(  # the parts of a MachineResult that machine_figure draws (one axis' machine)
        t_s=t,
        p_axes_w={"X": p_dc},
        p_bus_given_w=None,
        p_bus_w=p_dc,
        optimisation=None,
        p_supply_w=np.maximum(p_dc, 0.0),
        p_brake_w=np.maximum(-p_dc, 0.0),
        u_bus_v=560.0 + 5.0 * s,
        bus={"u_nom_v": 560.0, "u_max_v": 800.0},
    )
    return [
        ("machine_bus", lambda: machine_figure(bus)),
        ("profiles", lambda: figures.profiles_figure(profiles)),
        ("envelope", lambda: figures.envelope_figure(env, ratings)),
        ("thermal", lambda: figures.thermal_figure(profiles, thermal)),
        ("candidates", lambda: figures.candidates_figure(sweep, "objective [J]", sweep[0])),
        ("efficiency", lambda: figures.efficiency_figure(env)),
        ("discrete", lambda: figures.discrete_figure(discrete)),
        ("objective", lambda: figures.objective_figure(curves, "E_tot [J]")),
        ("continuous", lambda: figures.continuous_figure(plot, "E_tot [J]")),
        ("fits", lambda: figures.fits_figure(plot.fits, plot.fit_points)),
    ]


def warm_up() -> list[str]:
    """Draw every kind of a one-axis report once into this thread's pool; return the kinds that failed.

    For a process that renders many reports (the batch's fork server, ``servosize.batch.warm``):
    each kind's pooled figure, its Axes and tick objects, and the text cache's (``report.raster``)
    entries for the report's fixed strings are built here instead of on the first report of every
    worker. Each figure is drawn exactly as a report draws it (``figures.fixed_titles`` and
    ``reused`` around the figure function, then ``figures.figure_bytes``, which encodes the PNG at
    the report's resolution and gives the figure back to the pool), and the encoded bytes are
    dropped (the fits memo is not touched). A report drawn after it has the same bytes as without
    it (tests/test_report_figure_reuse.py). Starts no thread and leaves no file open.
    """
    from servosize.report import figures

    failed = []
    for kind, make in _warm_up_figures():
        try:
            with figures.fixed_titles(), reused():
                fig = make()
            if fig is None:
                failed.append(kind)
                continue
            figures.figure_bytes(fig)
        except Exception:  # a warm-up is an optimisation: the report itself reports a failing figure
            failed.append(kind)
    return failed
