"""Embedding the report's PNG figures in the PDF without decoding and re-compressing them (issue 16).

A PDF image with ``/FlateDecode`` and ``/DecodeParms << /Predictor 15 /Colors 3 /Columns W >>``
holds exactly the zlib stream of a PNG's ``IDAT`` chunks (PDF 32000-1:2008, sec. 7.4.4.4, the
PNG predictors): each row starts with its PNG filter byte. WeasyPrint 70 writes every PNG that
way, but gets the stream by decoding the image with Pillow and saving it again as PNG
(``weasyprint.images.RasterImage._get_png_data``): for the report's 8 figures ~0.25 s of CPU,
most of the PDF write.

``png_passthrough`` makes that step return the ``IDAT`` data of the original file when the file
is one the stream may be taken from unchanged: 8 bits per channel, colour type 2 (RGB, no
alpha), no interlacing, no transparency chunk, compression and filter method 0 (the figures of
``report.figures.figure_bytes`` are such files). The pixels in the PDF are the same; only the
zlib compression is the file's own (its compression level) instead of Pillow's. Any other image
(alpha, palette, grey, 16-bit, interlaced, a transposed or resampled image, which WeasyPrint
hands over as a decoded Pillow image) goes through WeasyPrint's own code. If WeasyPrint's
internals differ from what this expects, nothing is patched.
"""

from __future__ import annotations

import contextlib
import io
import struct
import threading
import zlib
from collections.abc import Callable, Iterator
from typing import Any

__all__ = ["png_idat", "png_passthrough"]

_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_LOCK = threading.RLock()
_STATE: dict[str, Any] = {"depth": 0, "original": None}


def png_idat(data: bytes) -> bytes | None:
    """The concatenated ``IDAT`` data of an 8-bit RGB, non-interlaced PNG, else None.

    Parameters
    ----------
    data : bytes
        A whole PNG file.

    Returns
    -------
    bytes or None
        The zlib stream of the filtered scanlines, usable as a PDF image stream with
        ``/Predictor 15 /Colors 3 /BitsPerComponent 8``; None when the file is anything else
        (another colour type or depth, interlaced, with ``tRNS``, truncated, or a CRC error).
    """
    if not data.startswith(_SIGNATURE):
        return None
    pos, n = len(_SIGNATURE), len(data)
    parts: list[bytes] = []
    first = True
    while pos + 12 <= n:
        (length,) = struct.unpack_from(">I", data, pos)
        kind = data[pos + 4 : pos + 8]
        end = pos + 12 + length
        if end > n:
            return None
        body = data[pos + 8 : pos + 8 + length]
        (crc,) = struct.unpack_from(">I", data, pos + 8 + length)
        if zlib.crc32(kind + body) != crc:
            return None
        if first:
            if kind != b"IHDR" or length != 13:
                return None
            _w, _h, depth, colour, compression, filtering, interlace = struct.unpack(">IIBBBBB", body)
            if (depth, colour, compression, filtering, interlace) != (8, 2, 0, 0, 0):
                return None
            first = False
        elif kind == b"tRNS":  # a transparent colour: WeasyPrint makes an alpha mask of it
            return None
        elif kind == b"IDAT":
            parts.append(body)
        elif kind == b"IEND":
            return b"".join(parts) if parts else None
        pos = end
    return None


def _source_bytes(pillow_image: Any) -> bytes | None:
    """The file a not-yet-decoded Pillow PNG was opened from (``Image.open(BytesIO(...))``), or None."""
    if getattr(pillow_image, "format", None) != "PNG" or getattr(pillow_image, "mode", None) != "RGB":
        return None
    fp = getattr(pillow_image, "fp", None)
    return fp.getvalue() if isinstance(fp, io.BytesIO) else None


def _passthrough(original: Callable[[Any], bytes]) -> Callable[[Any], bytes]:
    def get_png_data(pillow_image: Any) -> bytes:
        data = _source_bytes(pillow_image)
        idat = png_idat(data) if data is not None else None
        return idat if idat is not None else original(pillow_image)

    get_png_data.__wrapped__ = original  # type: ignore[attr-defined]
    return get_png_data


@contextlib.contextmanager
def png_passthrough() -> Iterator[bool]:
    """Within the block, WeasyPrint embeds eligible PNGs from their own ``IDAT`` data.

    Yields True when the step is in place, False when WeasyPrint's internals were not the
    expected ones (then nothing is changed). Re-entrant and thread-safe: the original is put
    back when the outermost block ends.
    """
    try:
        from weasyprint.images import RasterImage
    except ImportError:  # pragma: no cover - WeasyPrint is a dependency
        yield False
        return
    with _LOCK:
        if _STATE["depth"] == 0:
            raw = RasterImage.__dict__.get("_get_png_data")
            if isinstance(raw, staticmethod):
                _STATE["original"] = raw
                RasterImage._get_png_data = staticmethod(_passthrough(raw.__func__))
        active = _STATE["depth"] > 0 or _STATE["original"] is not None
        if active:
            _STATE["depth"] += 1
    if not active:
        yield False
        return
    try:
        yield True
    finally:
        with _LOCK:
            _STATE["depth"] -= 1
            if _STATE["depth"] == 0:
                RasterImage._get_png_data = _STATE["original"]
                _STATE["original"] = None
