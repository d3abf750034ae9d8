"""PNG figures embedded from their own IDAT data (issue 16, ``servosize.report.pdf_images``).

The pixels in the PDF (read back with poppler's ``pdfimages``) must equal the source image
with and without the pass-through, for the files it takes (8-bit RGB) and for the ones it must
leave to WeasyPrint (alpha, palette, grey, 16-bit, transparency colour, interlaced).
"""

from __future__ import annotations

import io
import shutil
import struct
import subprocess
import zlib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from weasyprint import HTML
from weasyprint.images import RasterImage

from servosize.report import pdf_images
from servosize.report.pdf_images import png_idat, png_passthrough
from servosize.report.render import AssetFetcher


def _png(array: np.ndarray, mode: str | None, **save: object) -> bytes:
    buf = io.BytesIO()
    (Image.fromarray(array, mode) if mode else Image.fromarray(array)).save(buf, format="PNG", **save)
    return buf.getvalue()


def _rgb(h: int = 37, w: int = 53) -> np.ndarray:
    rng = np.random.default_rng(7)
    a = rng.integers(0, 256, size=(h, w, 3), dtype=np.uint8)
    a[: h // 2] = np.linspace(0, 255, w, dtype=np.uint8)[None, :, None]  # smooth part: all PNG filters
    return a


def _chunks(data: bytes) -> list[tuple[bytes, bytes]]:
    out, pos = [], 8
    while pos < len(data):
        (n,) = struct.unpack_from(">I", data, pos)
        out.append((data[pos + 4 : pos + 8], data[pos + 8 : pos + 8 + n]))
        pos += 12 + n
    return out


def _assemble(chunks: list[tuple[bytes, bytes]]) -> bytes:
    return b"\x89PNG\r\n\x1a\n" + b"".join(
        struct.pack(">I", len(b)) + k + b + struct.pack(">I", zlib.crc32(k + b)) for k, b in chunks
    )


def test_idat_of_an_rgb_png_is_its_filtered_scanlines() -> None:
    a = _rgb()
    data = _png(a, "RGB", compress_level=1)
    idat = png_idat(data)
    assert idat is not None
    raw = zlib.decompress(idat)
    h, w, _ = a.shape
    assert len(raw) == h * (1 + 3 * w)  # one filter byte per row, 3 bytes per pixel (PDF /Predictor 15)
    # split over several IDAT chunks: the same stream
    (ihdr,), body = [c for c in _chunks(data) if c[0] == b"IHDR"], idat
    split = _assemble([ihdr, (b"IDAT", body[:10]), (b"IDAT", body[10:]), (b"IEND", b"")])
    assert png_idat(split) == idat


def _palette_png() -> bytes:
    buf = io.BytesIO()
    Image.fromarray(_rgb()).quantize(16).save(buf, format="PNG")
    return buf.getvalue()


@pytest.mark.parametrize(
    "make",
    [
        lambda: _png(np.dstack([_rgb(), np.full(_rgb().shape[:2], 200, np.uint8)]), "RGBA"),
        lambda: _png(_rgb()[..., 0], "L"),
        _palette_png,
        lambda: _png(_rgb(), "RGB", transparency=(0, 0, 0)),
        lambda: _png(_rgb()[..., 0].astype(np.uint16) * 257, None),
    ],
    ids=["rgba", "grey", "palette", "trns", "16-bit"],
)
def test_idat_refuses_what_pdf_cannot_take_unchanged(make) -> None:
    data = make()
    assert data.startswith(b"\x89PNG") and png_idat(data) is None


def test_idat_refuses_interlaced_corrupt_and_truncated_files() -> None:
    data = _png(_rgb(), "RGB")
    chunks = _chunks(data)
    ihdr = chunks[0][1]
    interlaced = _assemble([(b"IHDR", ihdr[:12] + b"\x01"), *chunks[1:]])
    assert png_idat(interlaced) is None
    bad_crc = bytearray(data)
    bad_crc[-20] ^= 0xFF  # inside the last IDAT
    assert png_idat(bytes(bad_crc)) is None
    assert png_idat(data[: len(data) // 2]) is None
    assert png_idat(b"GIF89a") is None
    assert png_idat(_assemble(chunks[:1] + chunks[-1:])) is None  # no IDAT at all


def _pdf_images(pdf: Path, out: Path) -> list[np.ndarray]:
    exe = shutil.which("pdfimages")
    assert exe, "pdfimages (poppler-utils) is required for realclient tests"
    subprocess.run([exe, "-png", str(pdf), str(out / "img")], check=True, timeout=60)
    return [np.asarray(Image.open(p)) for p in sorted(out.glob("img-*.png"))]


@pytest.mark.realclient
@pytest.mark.timeout(120)
def test_pdf_pixels_equal_the_source_with_and_without_passthrough(tmp_path: Path) -> None:
    rgb = _rgb(61, 89)
    rgba = np.dstack([rgb, np.linspace(0, 255, 89, dtype=np.uint8)[None, :].repeat(61, 0)])
    assets = {
        "a.png": (_png(rgb, "RGB", compress_level=1), "image/png"),
        "b.png": (_png(rgba, "RGBA"), "image/png"),
        "c.png": (_png(rgb[..., 1], "L"), "image/png"),
    }
    body = "".join(f'<p><img src="asset:{n}" style="width:60mm"></p>' for n in assets)
    html = f"<html><body>{body}</body></html>"
    got = {}
    for label, patched in (("weasyprint", False), ("passthrough", True)):
        pdf, folder = tmp_path / f"{label}.pdf", tmp_path / label
        folder.mkdir()
        with png_passthrough() if patched else _nothing() as active:
            assert active in (True, None)
            HTML(string=html, base_url="asset:", url_fetcher=AssetFetcher(assets)).write_pdf(pdf)
        got[label] = _pdf_images(pdf, folder)
    # pdfimages lists the RGB, RGB + soft mask, grey images in page order
    for images in got.values():
        assert np.array_equal(images[0], rgb)
        assert np.array_equal(images[1], rgb) and np.array_equal(images[2], rgba[..., 3])
        assert np.array_equal(images[3], rgb[..., 1])
    assert all(np.array_equal(x, y) for x, y in zip(got["weasyprint"], got["passthrough"], strict=True))


class _nothing:
    def __enter__(self) -> None:
        return None

    def __exit__(self, *exc: object) -> None:
        return None


def test_passthrough_is_scoped_nested_and_restored() -> None:
    original = RasterImage.__dict__["_get_png_data"]
    with png_passthrough() as outer:
        assert outer is True
        patched = RasterImage.__dict__["_get_png_data"]
        assert patched is not original and patched.__func__.__wrapped__ is original.__func__
        with png_passthrough() as inner:
            assert inner is True and RasterImage.__dict__["_get_png_data"] is patched
        assert RasterImage.__dict__["_get_png_data"] is patched  # the outer block still holds it
    assert RasterImage.__dict__["_get_png_data"] is original
    with pytest.raises(RuntimeError), png_passthrough():
        raise RuntimeError("restored on errors too")
    assert RasterImage.__dict__["_get_png_data"] is original
    assert pdf_images._STATE == {"depth": 0, "original": None}


def test_passthrough_is_inert_when_weasyprint_differs(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(RasterImage, "_get_png_data", lambda self, image: b"")  # not a staticmethod
    changed = RasterImage.__dict__["_get_png_data"]
    with png_passthrough() as active:
        assert active is False
        assert RasterImage.__dict__["_get_png_data"] is changed
    assert RasterImage.__dict__["_get_png_data"] is changed


def test_decoded_images_go_to_weasyprint() -> None:
    a = _rgb()
    decoded = Image.open(io.BytesIO(_png(a, "RGB")))
    decoded.load()  # a transposed or converted image: no source file to take the stream from
    calls = []
    wrapped = pdf_images._passthrough(lambda image: calls.append(image) or b"weasyprint")
    assert wrapped(decoded.convert("RGB")) == b"weasyprint" and len(calls) == 1
    fresh = Image.open(io.BytesIO(_png(a, "RGB")))
    assert wrapped(fresh) == png_idat(_png(a, "RGB")) and len(calls) == 1


@pytest.mark.realclient
@pytest.mark.timeout(300)
def test_stylesheet_parsed_once_gives_the_same_pdf(tmp_path: Path) -> None:
    """``render_report`` hands WeasyPrint ``report.css`` parsed once per process (``render._stylesheet``)
    instead of the ``<link>``: the same pages and the same text in the same places."""
    import re

    from outcome_fixtures import make_axis, make_outcome
    from servosize.report import render

    outcome = make_outcome(axes=[make_axis("feed")])
    linked, assets = render.build_html(outcome)
    bare, _ = render.build_html(outcome, link_stylesheet=False)
    assert 'href="asset:report.css"' in linked and "asset:report.css" not in bare
    css = assets["report.css"][0]
    sheet = render._stylesheet(css)
    assert render._stylesheet(css) is sheet and render._stylesheet(css + b"\n") is not sheet
    render._html_to_pdf(linked, AssetFetcher(assets), tmp_path / "linked.pdf")
    render._html_to_pdf(bare, AssetFetcher(assets), tmp_path / "parsed.pdf", stylesheet=sheet)
    render.render_report(outcome, tmp_path / "report.pdf")
    exe = shutil.which("pdftotext")
    assert exe, "pdftotext (poppler-utils) is required for realclient tests"

    def text(name: str) -> str:
        out = subprocess.run([exe, "-layout", str(tmp_path / name), "-"], capture_output=True, text=True, check=True)
        return re.sub(r"\d{4}-\d\d-\d\d \d\d:\d\d UTC", "DATE", out.stdout)

    assert text("linked.pdf") == text("parsed.pdf") == text("report.pdf")
    assert "Page 1 of" in text("report.pdf") and "Servo-axis sizing report" in text("report.pdf")
