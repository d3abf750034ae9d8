"""The report's figure re-use and text cache (issue 16): same pixels as fresh figures, no state leak.

``figures.reused()`` hands out one figure per kind again and again (``report/pool.py``), and every
figure draws on ``raster.ReportCanvas`` (text measured and rasterised once per process). Checked:

- the caching renderer measures text exactly as Matplotlib's Agg renderer and draws a string with
  the same pixels as Agg at the anchor rounded to whole pixels (the one documented difference);
- each kind drawn on a re-used figure after a different dataset (other tick counts, log against
  linear axes, colour bars, hidden panels, legends, a "not available" note) gives the same PNG
  bytes as a fresh figure of that dataset, both ways round, and the re-used figure holds only the
  second dataset's artists (the classic state leak of figure re-use);
- the second axis of a report gets figures equal to those of a report of that axis alone, and two
  renders of the same input give byte-identical PNGs, caches warm or emptied;
- a pool warmed by ``pool.warm_up`` (the batch's fork server) draws every kind as a fresh figure.
"""

from __future__ import annotations

import io
import threading
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties
from PIL import Image

from outcome_fixtures import make_axis, make_outcome
from servosize.report import figures, pool, raster
from servosize.report.machine import machine_figure
from servosize.report.motion_opt import motion_figure
from servosize.report.pdf_images import png_idat
from servosize.report.render import build_html
from servosize.report.tradeoffs import pareto_figure
from servosize.results import ContinuousPlot, Curve

TEXTS = ("0", "Motor torque M [N m]", "SH-20520650 + 8GA50-070hh003 (flip) (beta 0.333)", "-4000", "k_t1 [N m/A]")


def _gc(renderer):
    gc = renderer.new_gc()
    gc.set_foreground("#1f77b4")
    return gc


@pytest.mark.parametrize("angle", [0.0, 90.0])
def test_cached_text_has_agg_pixels_at_whole_pixel_anchors(angle: float) -> None:
    prop = FontProperties(size=7)
    for s in TEXTS:
        agg, cached = RendererAgg(400, 200, 110), raster.CachingRenderer(400, 200, 110)
        agg.draw_text(_gc(agg), 120.0, 150.0, s, prop, angle)
        want = np.asarray(agg.buffer_rgba()).copy()
        assert (want[..., 3] > 0).any(), s  # the string was drawn at all
        for x, y in ((120.0, 150.0), (120.3, 149.6), (119.7, 150.45)):  # first call fills the cache
            cached.clear()
            cached.draw_text(_gc(cached), x, y, s, prop, angle)
            assert np.array_equal(np.asarray(cached.buffer_rgba()), want), (s, x, y)


def test_cached_text_on_canvases_of_other_heights() -> None:
    """A cache entry made on one canvas draws at the right place on a canvas of another height."""
    prop = FontProperties(size=9)
    for height in (90, 333, 200):
        agg, cached = RendererAgg(300, height, 110), raster.CachingRenderer(300, height, 110)
        agg.draw_text(_gc(agg), 40.0, 60.0, "Power [W]", prop, 0.0)
        cached.draw_text(_gc(cached), 40.0, 60.0, "Power [W]", prop, 0.0)
        assert np.array_equal(np.asarray(cached.buffer_rgba()), np.asarray(agg.buffer_rgba())), height


def test_cached_metrics_equal_agg_metrics_and_text_layout() -> None:
    agg, cached = RendererAgg(100, 100, 110), raster.CachingRenderer(100, 100, 110)
    for size in (6, 7, 9):
        prop = FontProperties(size=size)
        for s in TEXTS:
            want = agg.get_text_width_height_descent(s, prop, False)
            assert cached.get_text_width_height_descent(s, prop, False) == want
            assert cached.get_text_width_height_descent(s, prop, False) == want  # from the cache
    boxes = []
    for canvas in (FigureCanvasAgg, raster.ReportCanvas):  # the font-height hook against Matplotlib's fallback
        fig = Figure(figsize=(3, 2), dpi=110)
        canvas(fig)
        t = fig.text(0.1, 0.5, "two lines\nof text (k_t1 [N m/A])", fontsize=7)
        boxes.append(t.get_window_extent(fig.canvas.get_renderer()).bounds)
    assert boxes[0] == boxes[1]


def _png(make):
    """PNG of a figure drawn outside any re-use (a fresh figure)."""
    fig = make()
    assert fig is not None
    return figures.figure_bytes(fig)


def _machine(n_axes: int, scale: float, given: bool) -> SimpleNamespace:
    """The parts of a ``MachineResult`` that ``machine_figure`` draws."""
    t = np.linspace(0.0, 0.8 * scale, 700)
    axes = {f"ax{k}": scale * 300 * np.sin(2 * np.pi * (k + 1) * t / t[-1]) for k in range(n_axes)}
    bus = sum(axes.values())
    return SimpleNamespace(
        t_s=t,
        p_axes_w=axes,
        p_bus_given_w=1.2 * bus if given else None,
        p_bus_w=bus,
        optimisation=object() if given else None,
        p_supply_w=np.maximum(bus, 0),
        p_brake_w=np.maximum(-bus, 0),
        u_bus_v=560 + 20 * scale * np.cos(t),
        bus={"u_nom_v": 560.0, "u_max_v": 800.0} if given else {"u_max_v": 750.0},
    )


def _motion(unit: str, scale: float) -> SimpleNamespace:
    t = np.linspace(0, 0.5 * scale, 400)
    law = {"p": scale * t**2, "v": 2 * scale * t, "a": 2 * scale + 0 * t, "M": 3 * np.sin(9 * t)}
    return SimpleNamespace(unit=unit, t_s=t, before=law, after={k: 0.9 * v for k, v in law.items()})


def _trade(n: int, seed: int) -> tuple[dict, SimpleNamespace]:
    rng = np.random.default_rng(seed)
    x, y = rng.uniform(1, 9, n), rng.uniform(10, 90, n)
    rank = np.where(np.arange(n) % 4 == 0, 0.0, 1.0)
    crit = [
        {"key": "e_tot_j", "sense": "min", "unit": "J"},
        {"key": "rms_margin", "sense": "max", "unit": "1"},
        {"key": "cost", "sense": "min", "unit": None},
    ][: 2 + seed % 2]
    sweep = [{"rank": 1 if k == 4 else k + 10} for k in range(n)]
    j = {"trade_off": {"criteria": crit}, "suggestions": [{"pair": 0}, {"pair": 8}][: 1 + seed % 2], "sweep": sweep}
    j["best"] = {"motor": "m"} if seed % 2 else None
    return j, SimpleNamespace(values={"e_tot_j": x, "rms_margin": y / 100, "cost": x * y}, pareto_rank=rank)


def _datasets():
    """Two axes differing in everything the figures draw (names, counts, scales, optional parts)."""
    a = make_axis("feed")
    b = make_axis("lift", motors=[f"SH-{k:08d}" for k in range(5)], samples=1500, with_map=True)
    prof_b = {k: v * (37.0 if "[s]" not in k else 3.0) for k, v in b.profiles.items() if k not in ("I [A]", "P_Fe [W]")}
    prof_a = dict(a.profiles)
    prof_a["T_w [C]"] = 40 + 30 * np.sin(prof_a["t [s]"] * 9) ** 2
    prof_b["T_w [C]"] = 90 + 2e-6 * prof_b["t [s]"]  # a y range with an offset text
    prof_b["T_h [C]"] = 60 + 5 * prof_b["t [s]"]
    env_b = replace(b.envelope, eta_map=np.asarray(b.envelope.eta_map) ** 3, motor="SH-00000001")
    env_b_no_s1 = replace(env_b, continuous_torque_nm=None, peak_torque_nm=None)
    curves_b = [
        Curve("SH-1 + G", np.linspace(-3, 9, 40), 1e4 * np.linspace(1, 2, 40) ** 2, "x [mm]", "E [J]"),
    ]
    pa = a.continuous_plot
    pb = ContinuousPlot(
        objective="rms_torque",
        alpha=pa.alpha * 2,
        beta=np.linspace(0, 10, len(pa.beta)),  # a zero ratio: linear axis
        value=np.asarray(pa.value) ** 1.5,
        feasible=np.ones_like(np.asarray(pa.feasible), dtype=bool),
        minima=[],
        optimum=None,
        catalog_points=[(0.5, 2.0), (1.5, 8.0)],
        fits=pa.fits
        + [Curve(f"fit {k} (polynomial {k})", pa.alpha, pa.alpha**k, "alpha [-]", "y [-]") for k in range(5)],
        fit_points=pa.fit_points,
    )
    nine = [
        *pa.fits,
        *(Curve(f"c{k} (model {k})", pa.alpha, np.cos(k * pa.alpha), "alpha [-]", "c [-]") for k in range(7)),
    ]
    thermal_a = {"model": {"T_max_c": 155.0}, "ambient_temperature_c": 40.0}
    ratings_a = {"M_n_nm": 6.0, "omega_n_rad_s": 300.0, "M_max_nm": 20.0, "omega_max_rad_s": 600.0}
    sweep_b = [dict(e, feasible=e["feasible"] and k % 3 == 0) for k, e in enumerate(b.json["sweep"])]
    trade_a, trade_b = _trade(40, 1), _trade(17, 2)
    return {
        "machine_bus": (
            lambda: machine_figure(_machine(2, 1.0, True)),
            lambda: machine_figure(_machine(3, 40.0, False)),
        ),
        "motion": (lambda: motion_figure(_motion("rad", 1.0), "feed"), lambda: motion_figure(_motion("m", 30.0), "z")),
        "pareto": (lambda: pareto_figure(*trade_a), lambda: pareto_figure(*trade_b)),
        "profiles": (lambda: figures.profiles_figure(prof_a), lambda: figures.profiles_figure(prof_b)),
        "envelope": (
            lambda: figures.envelope_figure(a.envelope, ratings_a),
            lambda: figures.envelope_figure(env_b_no_s1, None),
        ),
        "thermal": (
            lambda: figures.thermal_figure(prof_a, thermal_a),
            lambda: figures.thermal_figure(prof_b, None),
        ),
        "candidates": (
            lambda: figures.candidates_figure(a.json["sweep"], "objective [J]", a.json["best"]),
            lambda: figures.candidates_figure(sweep_b, "M_rms [N m]", None, top=4),
        ),
        "efficiency": (lambda: figures.efficiency_figure(a.envelope), lambda: figures.efficiency_figure(env_b)),
        "discrete": (
            lambda: figures.discrete_figure(a.json["discrete"]),
            lambda: figures.discrete_figure(b.json["discrete"]),
        ),
        "objective": (
            lambda: figures.objective_figure(a.objective_curves),
            lambda: figures.objective_figure(curves_b, "E [J]"),
        ),
        "continuous": (lambda: figures.continuous_figure(pa), lambda: figures.continuous_figure(pb, "M_rms [N m]")),
        "fits": (  # 7 of 9 panels shown, then all 9 (hidden panels shown again), other points
            lambda: figures.fits_figure(pb.fits, pb.fit_points),
            lambda: figures.fits_figure(nine, pa.fit_points[::-1]),
        ),
    }


DATASETS = _datasets()


def _artists(fig) -> list[tuple]:
    """What a figure holds, artist by artist (type, text or data), for the leak check."""
    out = []
    for ax in fig.axes:
        out.append(("axes", ax.get_visible(), ax.get_title(), ax.get_xlabel(), ax.get_ylabel(), ax.get_xscale()))
        for line in ax.get_lines():
            out.append(("line", line.get_label(), np.asarray(line.get_xdata(), float).tobytes()))
        out += [("collection", type(c).__name__) for c in ax.collections]
        out += [("text", t.get_text()) for t in ax.texts]
        out += [("patch", type(p).__name__) for p in ax.patches]
        legend = ax.get_legend()
        out.append(("legend", tuple(t.get_text() for t in legend.get_texts()) if legend else None))
    out += [("figure text", t.get_text()) for t in fig.texts]
    out += [("figure legend", tuple(t.get_text() for t in leg.get_texts())) for leg in fig.legends]
    return out


@pytest.mark.timeout(120)
@pytest.mark.parametrize("kind", sorted(DATASETS))
def test_reused_figure_draws_as_a_fresh_one(kind: str) -> None:
    make_a, make_b = DATASETS[kind]
    fresh_a, fresh_b = _png(make_a), _png(make_b)
    assert fresh_a != fresh_b  # the datasets differ visibly
    fresh_b_artists = _artists(make_b())
    with figures.reused():
        fig_a = make_a()
        first = figures.figure_bytes(fig_a)
        fig_b = make_b()
        assert fig_b is fig_a  # the same figure, re-used
        assert _artists(fig_b) == fresh_b_artists  # nothing of the first dataset left in it
        second = figures.figure_bytes(fig_b)
        again = figures.figure_bytes(make_a())
    assert first == fresh_a
    assert second == fresh_b
    assert again == fresh_a


def test_a_figure_not_yet_encoded_is_not_handed_out_again() -> None:
    make_a, make_b = DATASETS["objective"]
    with figures.reused():
        fig_a = make_a()
        fig_b = make_b()  # fig_a not yet passed to figure_bytes: still the caller's
        assert fig_b is not fig_a
        assert fig_a.axes[0].get_lines()[0].get_label() == make_axis().objective_curves[0].name
        figures.figure_bytes(fig_b)
        assert make_a() is fig_b  # the newer figure took the pool's place
    assert make_a() is not fig_b  # outside reused(): always a new figure


def _figure_assets(outcome) -> dict[str, bytes]:
    _, assets = build_html(outcome)
    return {k: v[0] for k, v in assets.items() if k.endswith(".png")}


@pytest.mark.timeout(300)
def test_second_axis_figures_equal_those_of_its_own_report_and_renders_repeat_bytewise() -> None:
    first = make_axis("feed")
    second = make_axis("lift", motors=[f"SH-{k:08d}" for k in range(4)], samples=900, with_map=False)
    both = _figure_assets(make_outcome(axes=[first, second]))
    alone = _figure_assets(make_outcome(axes=[second]))
    kinds = [k.split("-", 1)[1].removesuffix(".png") for k in alone if k.startswith("axis1-")]
    assert {"profiles", "candidates", "discrete", "objective", "continuous", "fits"} <= set(kinds)
    for kind in kinds:
        assert both[f"axis2-{kind}.png"] == alone[f"axis1-{kind}.png"], kind
    again = _figure_assets(make_outcome(axes=[first, second]))
    raster.clear_caches()
    cold = _figure_assets(make_outcome(axes=[first, second]))
    assert again == both
    assert cold == both


def test_png_rgb_holds_the_canvas_pixels_and_resolution() -> None:
    rng = np.random.default_rng(7)
    rgba = np.full((37, 53, 4), 255, dtype=np.uint8)
    rgba[..., :3] = rng.integers(0, 256, size=(37, 53, 3), dtype=np.uint8)
    data = raster.png_rgb(rgba, 110)
    with Image.open(io.BytesIO(data)) as im:
        assert im.mode == "RGB" and im.size == (53, 37)
        assert np.array_equal(np.asarray(im), rgba[..., :3])
        assert im.info["dpi"] == pytest.approx((110, 110), abs=0.01)
    assert png_idat(data) is not None  # embeddable in the PDF as it is
    fig = DATASETS["objective"][0]()
    png = figures.figure_bytes(fig)
    with Image.open(io.BytesIO(png)) as im:  # a figure: opaque, the canvas' own size at 110 dpi
        assert im.mode == "RGB" and im.size == (round(fig.get_figwidth() * 110), round(fig.get_figheight() * 110))


def test_fits_figure_is_drawn_once_per_catalog() -> None:
    """The fits figure (catalog-only data) is kept by content: equal data, equal bytes, no redraw."""
    plot = make_axis().continuous_plot
    key = figures.fits_key(plot.fits, plot.fit_points)
    assert key == figures.fits_key(list(plot.fits), list(plot.fit_points))  # by content, not identity
    moved = replace(plot.fits[0], y=np.asarray(plot.fits[0].y) * (1 + 1e-15))
    assert figures.fits_key([moved, *plot.fits[1:]], plot.fit_points) != key  # one ulp of one value
    assert figures.fits_key(plot.fits, plot.fit_points[:1]) != key
    fresh = _png(lambda: figures.fits_figure(plot.fits, plot.fit_points))
    figures._MEMO.clear()
    first = make_axis("feed")
    second = make_axis("lift", motors=[f"SH-{k:08d}" for k in range(4)], samples=900)
    both = _figure_assets(make_outcome(axes=[first, second]))  # the same catalog fits on both axes
    assert both["axis1-fits.png"] == both["axis2-fits.png"] == fresh
    assert len(figures._MEMO) == 1
    calls = []
    original = figures.fits_figure
    try:
        figures.fits_figure = lambda *a: calls.append(a) or original(*a)
        assert _figure_assets(make_outcome(axes=[second]))["axis1-fits.png"] == fresh
    finally:
        figures.fits_figure = original
    assert calls == []  # taken from the memo, not drawn


def _discrete_one_line_per_symbol(entries) -> Figure:
    """The discrete figure as it was drawn before (one plot call per motor and symbol): the reference."""
    fig = figures.discrete_figure(entries)  # same layout, titles, axes; its lines are replaced below
    ax = fig.axes[0]
    for line in list(ax.get_lines()):
        line.remove()
    ax.get_legend().remove()
    rows = [e for e in entries if any(figures._pos(e.get(k)) for k in ("beta_min", "beta_rms", "beta_peak"))][:24]
    c = figures._C
    marks = (
        ("beta_rms", "o", c[0], "beta_rms (min M_rms)"),
        ("beta_e_mot_linear", "x", c[2], "beta_e_mot, linear g (min E_mot)"),
        ("beta_e_mot", "*", "black", "beta_e_mot, quadratic g (min E_mot)"),
        ("beta_e_tot", "D", "#ff7f0e", "beta_e_tot (min E_tot)"),
        ("beta_peak", "P", "#9467bd", "beta_peak (min M_peak)"),
    )
    used: set[str] = set()
    for y, e in enumerate(rows):
        lo, hi = figures._pos(e.get("beta_min")), figures._pos(e.get("beta_max"))
        if lo and hi:
            ax.plot([lo, hi], [y, y], color="#555555", lw=2, solid_capstyle="butt")
            ax.plot([lo], [y], ">", color=c[0], ms=6, label=None if "min" in used else "beta_min")
            ax.plot([hi], [y], "<", color=c[1], ms=6, label=None if "max" in used else "beta_max")
            used |= {"min", "max"}
        for key, m, colour, label in marks:
            v = figures._pos(e.get(key))
            if v:
                face = "none" if key == "beta_e_tot" else colour
                ms = 8 if m == "*" else 6
                ax.plot([v], [y], m, ms=ms, color=colour, markerfacecolor=face, label=None if key in used else label)
                used.add(key)
    ax.legend(fontsize=6, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncols=3, frameon=False)
    return fig


def test_discrete_figure_one_line_per_symbol_has_the_pixels_of_one_line_per_motor() -> None:
    entries = [dict(e) for e in make_axis("feed").json["discrete"]]
    entries[0].pop("beta_e_tot", None)  # the first motor lacks a mark: legend order by first appearance
    entries[0].pop("beta_rms", None)
    entries[2]["beta_min"] = None  # a motor without a range
    for case in (entries, make_axis("lift", motors=[f"SH-{k:08d}" for k in range(5)]).json["discrete"]):
        new = np.asarray(Image.open(io.BytesIO(_png(lambda case=case: figures.discrete_figure(case)))))
        old = np.asarray(Image.open(io.BytesIO(_png(lambda case=case: _discrete_one_line_per_symbol(case)))))
        assert np.array_equal(new, old)


WARMED_KINDS = (
    "machine_bus",
    "candidates",
    "continuous",
    "discrete",
    "efficiency",
    "envelope",
    "fits",
    "objective",
    "profiles",
    "thermal",
)


@pytest.mark.timeout(300)
def test_pool_warmed_up_draws_every_kind_as_a_fresh_figure() -> None:
    """A pool warmed by ``pool.warm_up`` (as the batch's fork server does) hands out figures that draw
    each dataset with the bytes of a fresh figure, hold only that dataset's artists, and are the
    warmed figures themselves (the warm-up did fill the pool)."""
    fresh = {k: (_png(DATASETS[k][1]), _artists(DATASETS[k][1]())) for k in WARMED_KINDS}
    seen: dict[str, object] = {}

    def in_a_new_thread() -> None:  # a thread of its own: an empty pool, as in a new process
        assert pool._pool() == {}
        seen["failed"] = pool.warm_up()
        warmed = {key[0]: e.fig for key, e in pool._pool().items()}
        seen["warmed"] = sorted(warmed)
        assert not any(e.busy for e in pool._pool().values())  # every figure given back
        with figures.reused():
            for kind in WARMED_KINDS:
                fig = DATASETS[kind][1]()
                seen[kind] = (fig is warmed.get(kind), _artists(fig), figures.figure_bytes(fig))
        pool.clear()
        seen["cleared"] = pool._pool() == {}

    thread = threading.Thread(target=in_a_new_thread)
    thread.start()
    thread.join()
    assert seen["failed"] == []
    assert seen["warmed"] == sorted(WARMED_KINDS)
    for kind in WARMED_KINDS:
        reused, artists, png = seen[kind]
        assert reused, kind  # the warmed figure was handed out (same subplot grid as the dataset's)
        assert artists == fresh[kind][1], kind  # nothing of the synthetic warm-up data left in it
        assert png == fresh[kind][0], kind
    assert seen["cleared"]
