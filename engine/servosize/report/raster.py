"""The report's Agg canvas: every text string laid out and rasterised once per process (issue 16).

Matplotlib's Agg renderer shapes each string with FreeType/libraqm and renders it glyph by glyph at
its sub-pixel position on every draw, and measures it again for each new renderer (its metrics cache
is per renderer, i.e. per figure). In the report's figures the same strings come back all the time
(tick labels, axis labels, legend entries, across panels, figures and axes), and text is ~40 % of
the drawing time. ``ReportCanvas`` draws with ``CachingRenderer``, which

- measures a string once per process (``get_text_width_height_descent``: a pure function of the
  string, the font properties and the resolution, cached on those);
- takes the font's ascent, descent and line gap from a cache (``_get_font_height_metrics``: the
  hook Matplotlib's text layout asks the renderer first; same numbers as its own fallback);
- rasterises a plain (non-math) string once, with Matplotlib's own glyph code, at the origin, and
  places the recorded glyph bitmaps at the text's anchor rounded to a whole device pixel.

The one visible difference from plain Agg: a string's anchor is snapped to the pixel grid (glyphs
keep their sub-pixel offsets inside the string), as Matplotlib itself drew text before 3.11; a text
moves by at most half a pixel (0.12 mm at 110 dpi). The caches are keyed on the font-related
``rcParams`` too, so a changed font setting never reuses a stale entry. Output is deterministic:
the same figure gives the same pixels whether its strings were cached or not.
"""

from __future__ import annotations

import struct
import threading
import zlib
from typing import Any

import matplotlib as mpl
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg
from matplotlib.font_manager import fontManager, get_font
from PIL import Image

__all__ = ["CachingRenderer", "ReportCanvas", "clear_caches", "png_rgb"]

_MAX_ENTRIES = 50_000
"""Entries per cache before it is emptied (a long-lived worker drawing ever new strings stays bounded)."""

_LOCK = threading.Lock()
_CACHES: dict[tuple, dict[str, dict]] = {}


def clear_caches() -> None:
    """Forget every cached measurement and glyph bitmap (tests; a changed font installation)."""
    with _LOCK:
        _CACHES.clear()


def _freeze(v: Any) -> Any:
    return tuple(v) if isinstance(v, list) else v


def _rc_key() -> tuple:
    """The font- and text-related ``rcParams`` (they decide which font file a property resolves to)."""
    rc = mpl.rcParams
    return tuple((k, _freeze(rc[k])) for k in sorted(rc) if k.startswith(("font.", "text.", "mathtext.")))


def _prop_key(prop: Any) -> tuple:
    """An exact, hashable key of a ``FontProperties`` (the fields its own ``__hash__`` uses)."""
    return tuple(prop.__dict__.values())


class _Recorder:
    """Stands in for the C++ Agg renderer while a string is rasterised: keeps the glyph bitmaps."""

    def __init__(self) -> None:
        self.glyphs: list[tuple[np.ndarray, int, int]] = []

    def draw_text_image(self, image: Any, x: int, y: int, angle: float, gc: Any) -> None:
        if angle:  # Matplotlib passes 0 for glyph bitmaps; anything else is not a glyph
            raise ValueError("unexpected rotated text image")
        self.glyphs.append((np.array(image, dtype=np.uint8, copy=True), int(x), int(y)))


class CachingRenderer(RendererAgg):
    """``RendererAgg`` with process-wide text measurement and rasterisation caches (see module)."""

    def __init__(self, width: int, height: int, dpi: float) -> None:
        super().__init__(width, height, dpi)
        with _LOCK:
            caches = _CACHES.setdefault(_rc_key(), {"metrics": {}, "heights": {}, "glyphs": {}})
        self._metrics, self._heights, self._glyphs = caches["metrics"], caches["heights"], caches["glyphs"]

    @staticmethod
    def _store(cache: dict, key: Any, value: Any) -> Any:
        if len(cache) >= _MAX_ENTRIES:
            cache.clear()
        cache[key] = value
        return value

    def get_text_width_height_descent(self, s: str, prop: Any, ismath: Any) -> tuple[float, float, float]:
        key = (s, _prop_key(prop), ismath, self.dpi)
        hit = self._metrics.get(key)
        if hit is None:
            hit = self._store(self._metrics, key, super().get_text_width_height_descent(s, prop, ismath))
        return hit

    def _get_font_height_metrics(self, prop: Any) -> tuple[float | None, float | None, float | None]:
        """Ascent, descent and line gap of ``prop``'s font [px], as ``Text._get_layout`` computes them."""
        key = (_prop_key(prop), self.dpi)
        hit = self._heights.get(key)
        if hit is None:
            hit = self._store(self._heights, key, self._font_height_metrics(prop))
        return hit

    def _font_height_metrics(self, prop: Any) -> tuple[float | None, float | None, float | None]:
        # The same tables, keys and scaling as matplotlib.text.Text._get_layout's own fallback.
        font = get_font(fontManager._find_fonts_by_props(prop))
        for table_name, gap_key, ascent_key, descent_key in (
            ("OS/2", "sTypoLineGap", "sTypoAscender", "sTypoDescender"),
            ("hhea", "lineGap", "ascent", "descent"),
        ):
            table = font.get_sfnt_table(table_name)
            if table is None:
                continue
            scale = 1 / font.get_sfnt_table("head")["unitsPerEm"] * prop.get_size_in_points() * self.dpi / 72
            return table[ascent_key] * scale, -table[descent_key] * scale, table[gap_key] * scale
        return None, None, None

    def draw_text(
        self, gc: Any, x: float, y: float, s: str, prop: Any, angle: float, ismath: Any = False, mtext: Any = None
    ) -> None:
        if ismath or (mtext is not None and (mtext.get_fontfeatures() or mtext.get_language())):
            return super().draw_text(gc, x, y, s, prop, angle, ismath, mtext)
        key = (s, _prop_key(prop), float(angle), bool(gc.get_antialiased()), self.dpi)
        glyphs = self._glyphs.get(key)
        if glyphs is None:
            glyphs = self._store(self._glyphs, key, self._rasterise(gc, s, prop, angle))
        # The anchor on the pixel grid; y of draw_text_image is downwards, from the canvas top.
        dx, dy = round(x), int(self.height) - round(self.height - y)
        draw = self._renderer.draw_text_image
        for image, gx, gy in glyphs:
            draw(image, gx + dx, gy + dy, 0, gc)
        return None

    def _rasterise(self, gc: Any, s: str, prop: Any, angle: float) -> tuple[tuple[np.ndarray, int, int], ...]:
        """The glyph bitmaps of ``s`` drawn by Matplotlib at the origin (x = 0, y upwards = 0).

        Each bitmap's position is kept relative to the origin (x right, y down from the baseline's
        anchor), so the entry holds for a canvas of any height.
        """
        agg, recorder = self._renderer, _Recorder()
        self._renderer = recorder  # type: ignore[assignment]
        try:
            super().draw_text(gc, 0.0, self.height, s, prop, angle, False, None)
        finally:
            self._renderer = agg
        top = int(self.height)
        return tuple((image, gx, gy - top) for image, gx, gy in recorder.glyphs)


class ReportCanvas(FigureCanvasAgg):
    """``FigureCanvasAgg`` drawing with ``CachingRenderer``."""

    def get_renderer(self) -> CachingRenderer:
        w, h = self.get_width_height(physical=True)
        key = w, h, self.figure.dpi
        if self._lastKey != key or not isinstance(getattr(self, "renderer", None), CachingRenderer):
            self.renderer = CachingRenderer(w, h, self.figure.dpi)
            self._lastKey = key
        return self.renderer


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def png_rgb(rgba: Any, dpi: float, level: int = 1) -> bytes:
    """An opaque RGB PNG (8 bits, no interlacing) of an RGBA buffer's colour channels.

    Every scanline has PNG filter type 0 (none) and the whole image one zlib stream at
    ``level``: for the report's plots (large flat areas) the file is ~7 % larger than with
    Pillow's per-row adaptive filters at the same level, and encoding takes about half the
    time. The alpha channel is dropped (the figures are opaque); the ``pHYs`` chunk holds
    ``dpi`` as Pillow writes it (pixels per metre, rounded).

    Parameters
    ----------
    rgba : array_like, shape (h, w, 4), uint8
        The canvas (``FigureCanvasAgg.buffer_rgba``).
    dpi : float
        Resolution recorded in the file. [1/in]
    level : int
        zlib compression level (0-9).

    Returns
    -------
    bytes
        The PNG file.
    """
    a = np.ascontiguousarray(rgba, dtype=np.uint8)
    h, w = a.shape[:2]
    rgb = Image.frombuffer("RGBA", (w, h), a, "raw", "RGBA", 0, 1).convert("RGB").tobytes()  # 2x numpy's
    rows = np.empty((h, 3 * w + 1), dtype=np.uint8)
    rows[:, 0] = 0  # filter type: none
    rows[:, 1:] = np.frombuffer(rgb, dtype=np.uint8).reshape(h, 3 * w)
    ppm = int(dpi / 0.0254 + 0.5)
    return b"".join(
        (
            b"\x89PNG\r\n\x1a\n",
            _chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)),
            _chunk(b"pHYs", struct.pack(">IIB", ppm, ppm, 1)),
            _chunk(b"IDAT", zlib.compress(rows.tobytes(), level)),
            _chunk(b"IEND", b""),
        )
    )
