"""Design-report rendering of one workbook: pages and seconds (figures, HTML, PDF). Prints, never asserts.

Usage: ``python bench/bench_report.py [WORKBOOK] [REPEATS]`` (default the thesis case study, 5 repeats).
The project is sized once; the import of ``servosize.report`` is timed (CPU and wall, in this warm
process: the modules it pulls in are the ones a cold ``servosize run`` imports for the PDF); the report
is rendered once more than REPEATS times into a temporary folder, the first render (per-process set-up:
fonts, templates, Matplotlib's font cache) shown apart; the page and image counts are read with
poppler's ``pdfinfo`` and ``pdfimages``. Figures are wall and CPU seconds of ``render_report``; per axis
is the whole report divided by the number of axes (the report also has its project pages). The last
line is the HTML -> PDF part alone (WeasyPrint's layout and write, CPU), on the same HTML each time.
"""

from __future__ import annotations

import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from datetime import UTC, datetime
from pathlib import Path

from servosize.pipeline import size_project
from servosize.workbook.reader import read_workbook

ROOT = Path(__file__).resolve().parents[1]


def _poppler(path: Path) -> tuple[str, str]:
    """Pages (``pdfinfo``) and embedded images (``pdfimages -list``) of the PDF, ``?`` without poppler."""
    pages = images = "?"
    if shutil.which("pdfinfo"):
        info = subprocess.run(["pdfinfo", str(path)], capture_output=True, text=True, check=False).stdout
        m = re.search(r"Pages:\s+(\d+)", info)
        pages = m.group(1) if m else "?"
    if shutil.which("pdfimages"):
        out = subprocess.run(["pdfimages", "-list", str(path)], capture_output=True, text=True, check=False).stdout
        images = str(sum(1 for line in out.splitlines()[2:] if line.split()[2:3] == ["image"]))
    return pages, images


def main() -> None:
    """Size, import the report, render 1 + REPEATS times, print pages and the median / min timings."""
    book = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "workbooks" / "thesis-case-study.xlsx"
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    print(
        f"{datetime.now(UTC):%Y-%m-%d %H:%M} UTC, {platform.node()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, load average before {os.getloadavg()[0]:.2f}"
    )
    outcome = size_project(read_workbook(book))
    c0, w0 = time.process_time(), time.perf_counter()
    from servosize.report.render import render_report

    print(f"import servosize.report: {time.perf_counter() - w0:.2f} s wall, {time.process_time() - c0:.2f} s CPU")
    walls, cpus, parts = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "r.report.pdf"
        for _ in range(repeats + 1):
            c0, w0 = time.process_time(), time.perf_counter()
            timings = render_report(outcome, path)
            walls.append(time.perf_counter() - w0)
            cpus.append(time.process_time() - c0)
            parts.append(timings)
        pages, images = _poppler(path)
    n_axes = max(1, len(outcome.axes))
    n_figs = len(parts[-1].per_figure_s)
    print(f"workbook {book.name}: {n_axes} axis(es), {pages} pages, {n_figs} figures, {images} images")
    print(f"first render: {walls[0]:.2f} s wall, {cpus[0]:.2f} s CPU")
    walls, cpus, parts = walls[1:], cpus[1:], parts[1:]
    best = min(range(repeats), key=cpus.__getitem__)
    t = parts[best]
    print(
        f"render_report over {repeats}: median {statistics.median(walls):.2f} s wall / "
        f"{statistics.median(cpus):.2f} s CPU, min {min(walls):.2f} s wall / {min(cpus):.2f} s CPU; "
        f"per axis (median CPU) {statistics.median(cpus) / n_axes:.2f} s"
    )
    print(
        f"  stages of the min-CPU render (wall): figures {t.figures_s:.2f} s, HTML {t.html_s:.2f} s, "
        f"PDF {t.pdf_s:.2f} s"
    )
    print("  figures (wall): " + ", ".join(f"{k} {v:.3f}" for k, v in t.per_figure_s.items()))
    _html_to_pdf_split(outcome, repeats)
    print(f"load average after {os.getloadavg()[0]:.2f}")


def _html_to_pdf_split(outcome: object, repeats: int) -> None:
    """CPU of the HTML -> PDF part alone, split as WeasyPrint does: ``render()`` and ``write_pdf()``.

    The HTML and figures are built once; each repeat lays the same HTML out (parse, cascade,
    boxes, layout: ``HTML.render``) and writes it (paint, fonts, images, PDF objects:
    ``Document.write_pdf``) the way ``render_report`` does (GC paused, the PNG pass-through of
    ``report.pdf_images`` and the stylesheet parsed once, where the tree has them). Median and min
    of ``repeats`` after one warm-up.
    """
    import contextlib
    import io

    from weasyprint import HTML

    from servosize.report import render

    try:
        from servosize.report.pdf_images import png_passthrough
    except ImportError:  # a tree from before the pass-through (bench of a "before" tree)
        png_passthrough = contextlib.nullcontext
    try:  # as render_report: the stylesheet parsed once per process, not linked
        html, assets = render.build_html(outcome, link_stylesheet=False)
        sheets = [render._stylesheet(assets["report.css"][0])]
    except TypeError:  # a tree from before render._stylesheet: the <link> parsed per PDF
        html, assets = render.build_html(outcome)
        sheets = None
    lay, write = [], []
    for _ in range(repeats + 1):
        with render._no_gc(), png_passthrough():
            c0 = time.process_time()
            doc = HTML(string=html, base_url=render.ASSET_SCHEME, url_fetcher=render.AssetFetcher(assets)).render(
                font_config=render._font_config(), stylesheets=sheets
            )
            c1 = time.process_time()
            doc.write_pdf(io.BytesIO())
            c2 = time.process_time()
        lay.append(c1 - c0)
        write.append(c2 - c1)
    lay, write = lay[1:], write[1:]
    total = [a + b for a, b in zip(lay, write, strict=True)]
    print(
        f"HTML -> PDF over {repeats} (CPU, {len(doc.pages)} pages): median {statistics.median(total):.3f} s "
        f"(layout {statistics.median(lay):.3f} + write {statistics.median(write):.3f}), min {min(total):.3f} s"
    )


if __name__ == "__main__":
    main()
