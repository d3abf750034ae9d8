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
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from servosize.report.raster import ReportCanvas

__all__ = ["figure_axes", "release", "reused"]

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
