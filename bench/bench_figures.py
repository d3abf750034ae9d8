"""The design report's figures of one workbook, drawn and encoded as in ``render_report``. Prints, never asserts.

Usage: ``python bench/bench_figures.py [WORKBOOK] [REPEATS]`` (default the thesis case study, 5 repeats;
``bench_figures.py 2`` for 2 repeats of the default).
The project is sized once and the report's view model is built 1 + REPEATS times with the PDF step left
out (``render.build_html``: the figures drawn and encoded to PNG plus the Jinja2 template); the figure part
is timed apart in CPU seconds (``time.process_time`` around each figure, summed), so a loaded machine
shows in the wall figures only. The first build (per-process set-up: fonts, Matplotlib's caches, the
figures created once per kind) is shown apart; the median and minimum are of the REPEATS warm builds,
first with every figure drawn (the content-keyed memo of the catalog's fits figure emptied before each
build, as for a workbook with another catalog), then with the memo kept (a batch on one catalog).
"""

from __future__ import annotations

import os
import platform
import statistics
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

from servosize.pipeline import size_project
from servosize.workbook.reader import read_workbook

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    """Size, build the report's HTML and figures 1 + REPEATS times, print the figures' CPU seconds."""
    args = sys.argv[1:]
    repeats = int(args.pop()) if args and args[-1].isdigit() else 5
    book = Path(args[0]) if args else ROOT / "workbooks" / "thesis-case-study.xlsx"
    print(
        f"{datetime.now(UTC):%Y-%m-%d %H:%M} UTC, {platform.node()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, load average before {os.getloadavg()[0]:.2f}"
    )
    outcome = size_project(read_workbook(book))
    from servosize.report import figures, render

    cpu_of: dict[str, float] = {}
    add = render._Figures.add

    def timed_add(self, name, make, caption, **kw):  # the figure's CPU seconds, drawing and encoding
        c0 = time.process_time()
        try:
            return add(self, name, make, caption, **kw)
        finally:
            cpu_of[name] = cpu_of.get(name, 0.0) + time.process_time() - c0

    render._Figures.add = timed_add
    memo = getattr(figures, "_MEMO", None)  # the content-keyed figures (fits: one per catalog), if any

    def builds(n: int, forget: bool) -> list[tuple[float, float, dict[str, float], int]]:
        out = []
        for _ in range(n):
            if forget and memo is not None:
                memo.clear()
            cpu_of.clear()
            w0 = time.perf_counter()
            _, assets = render.build_html(outcome)
            wall = time.perf_counter() - w0
            n_png = sum(1 for k in assets if k.endswith(".png"))
            out.append((sum(cpu_of.values()), wall, dict(cpu_of), n_png))
        return out

    first = builds(1, True)[0]
    print(f"workbook {book.name}: {len(outcome.axes)} axis(es), {first[3]} figures (PNG), from {figures.__file__}")
    print(f"first build: figures {first[0]:.3f} s CPU")
    for forget, what in ((True, "every figure drawn (memo emptied before each build)"), (False, "memo kept")):
        if not forget and memo is None:
            continue
        warm = builds(repeats, forget)
        cpus = [r[0] for r in warm]
        best = min(warm, key=lambda r: r[0])
        print(
            f"figures over {repeats} warm builds, {what}: median {statistics.median(cpus):.3f} s CPU, "
            f"min {min(cpus):.3f} s CPU; build_html median {statistics.median(r[1] for r in warm):.3f} s wall"
        )
        print("  per figure of the min-CPU build (CPU s): " + ", ".join(f"{k} {v:.3f}" for k, v in best[2].items()))
    render._Figures.add = add
    print(f"load average after {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
