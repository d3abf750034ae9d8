"""Warm workers (issue 16): what the fork server prepares, the per-workbook accounting, the scheduling order.

- ``servosize.batch.warm`` imported in a fresh interpreter (as the fork server does): nothing
  fails, no thread is started, the report's and the catalogs' per-process caches are built and
  the heap is frozen (``gc.freeze``) for the workers forked after it;
- with ``SERVOSIZE_WARM_REPORT_FIGURES=1`` the report's figure pool holds one figure per kind
  (``report.pool.warm_up``) and a process forked from the server draws with it (by default it is
  empty); the forked process has no font file of the server open;
- ``report.render.warm_up`` changes no report: the HTML and every asset (figures, CSS) are
  byte-identical before and after it;
- a warm worker's ``Outcome`` carries its CPU time, its wait for work and which of its
  workbooks it was; the driver sends a freed worker its next workbook before it moves the
  finished one's outputs into place and commits its row (so no worker waits for those fsyncs).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from test_batch_helpers import make_workbook, stable_engine_hash, tiny_sizer  # noqa: F401 (autouse fixture)


def pool_warm_up_kinds() -> list[tuple[str, object]]:
    from servosize.report.pool import _warm_up_figures

    return _warm_up_figures()


ENGINE = Path(__file__).resolve().parents[1] / "engine"

_PROBE = """
import gc, json, os, threading
import servosize.batch.warm as warm
from servosize.catalogs.schema import COLUMNS, row_model
from servosize.report import pool, raster, render


def font_files():
    out = []
    for fd in os.listdir("/proc/self/fd"):
        try:
            target = os.readlink(f"/proc/self/fd/{fd}")
        except OSError:
            continue
        if target.lower().endswith((".ttf", ".otf", ".ttc", ".pfb", ".afm")):
            out.append(target)
    return out


read, write = os.pipe()
child = os.fork()
if child == 0:  # a worker: forked from here without exec, draws a figure, sees no thread and no font file
    os.close(read)
    from servosize.report import figures
    fonts_at_fork = font_files()
    warmed = {key[0]: e.fig for key, e in pool._pool().items()}
    with figures.fixed_titles(), figures.reused():
        fig = dict(pool._warm_up_figures())["objective"]()
    reused = fig is warmed.get("objective")
    png = figures.figure_bytes(fig)
    os.write(write, json.dumps({"fonts": fonts_at_fork, "reused": reused, "png": len(png) > 1000,
                                "tasks": len(os.listdir("/proc/self/task"))}).encode())
    os._exit(0)
os.close(write)
with os.fdopen(read) as fh:
    in_child = json.loads(fh.read())
os.waitpid(child, 0)
print(json.dumps({
    "in_child": in_child,
    "pool_kinds": sorted(key[0] for key in pool._pool()),
    "pool_busy": any(e.busy for e in pool._pool().values()),
    "text_cache": sum(len(c["glyphs"]) for c in raster._CACHES.values()),
    "failed": warm.FAILED,
    "frozen": warm.FROZEN,
    "freeze_count": gc.get_freeze_count(),
    "python_threads": threading.active_count(),
    "tasks": len(os.listdir("/proc/self/task")),
    "row_models": row_model.cache_info().currsize,
    "kinds": len(COLUMNS),
    "font_config": getattr(render._FONTS, "config", None) is not None,
    "environments": render._environment.cache_info().currsize,
}))
"""


@pytest.mark.timeout(180)
@pytest.mark.parametrize("figures", ["1", ""])
def test_fork_server_warm_up_is_complete_single_threaded_and_frozen(figures: str) -> None:
    env = {**os.environ, "PYTHONPATH": str(ENGINE), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    env["MKL_NUM_THREADS"] = "1"
    env["SERVOSIZE_WARM_REPORT_FIGURES"] = figures
    out = subprocess.run(
        [sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, check=True, timeout=170
    ).stdout
    probe = json.loads(out.strip().splitlines()[-1])
    assert probe["failed"] == []
    assert probe["frozen"] > 50_000 and probe["freeze_count"] > 50_000  # the imports' objects, ~2e5
    assert probe["python_threads"] == 1
    if sys.platform == "linux":
        assert probe["tasks"] == 1  # no native thread either: fork() copies only the calling thread
    assert probe["row_models"] == probe["kinds"] == 3
    assert probe["font_config"] and probe["environments"] == 1
    child = probe["in_child"]
    if figures:  # asked for: the figure pool and text cache warmed once here (pool.warm_up), figures given back
        assert probe["pool_kinds"] == sorted(k for k, _ in pool_warm_up_kinds())
        assert not probe["pool_busy"] and probe["text_cache"] > 50
        assert child["reused"]  # a process forked from it draws on the warmed figure
    else:  # the default: only render.warm_up's one figure, drawn outside the pool
        assert probe["pool_kinds"] == [] and not child["reused"]
    # the forked process draws, holds no font file open (Matplotlib drops its FT2Font cache after a
    # fork: those faces share the server's FreeType library) and has no other thread
    assert child["png"]
    assert child["fonts"] == []
    if sys.platform == "linux":
        assert child["tasks"] == 1


@pytest.mark.timeout(300)
def test_report_warm_up_changes_no_report() -> None:
    from outcome_fixtures import make_outcome
    from servosize.report.render import build_html, warm_up

    before = build_html(make_outcome())
    warm_up()
    after = build_html(make_outcome())
    assert after[0] == before[0]
    assert sorted(after[1]) == sorted(before[1])
    for name, (data, mime) in before[1].items():
        assert after[1][name] == (data, mime), name


@pytest.mark.timeout(120)
def test_warm_worker_accounting_and_next_workbook_sent_before_the_commit(tmp_path: Path) -> None:
    from servosize.batch.isolation import Request
    from servosize.batch.local_pool import Job, LocalPool

    intake = tmp_path / "in"
    intake.mkdir()
    order = ["w1", "w2", "w3"]
    for name in order:
        make_workbook(intake / f"{name}.xlsx", inertia=1.0, action="pid")
    events: list[tuple[str, str]] = []
    outcomes: dict[str, object] = {}

    def request(job: Job) -> Request:
        d = tmp_path / "staging" / f"{job.name}.{job.attempt}"
        d.mkdir(parents=True)
        events.append(("sent", job.name))
        return Request(workbook=str(job.path), staging=str(d), sizer=tiny_sizer, memory_limit=None)

    def finished(job: Job, outcome) -> None:
        events.append(("committed", job.name))
        outcomes[job.name] = outcome

    pool = LocalPool(workers=1, timeout_s=60.0, max_jobs=10)
    pool.run(
        [Job(n, intake / f"{n}.xlsx") for n in order],
        tiny_sizer,
        request,
        finished,
        lambda j, o: None,
        threading.Event(),
    )
    assert events == [
        ("sent", "w1"),
        ("sent", "w2"),  # w1's worker has its next workbook before w1's outputs are committed
        ("committed", "w1"),
        ("sent", "w3"),
        ("committed", "w2"),
        ("committed", "w3"),
    ]
    pids = {n: outcomes[n].report.messages[0] for n in order}
    assert len(set(pids.values())) == 1 and pool.started_workers == 1  # one warm worker sized all three
    assert [outcomes[n].worker_job for n in order] == [1, 2, 3]
    assert {f"pid={outcomes[n].worker_pid}" for n in order} == set(pids.values())
    assert all(outcomes[n].cpu_s > 0.0 for n in order)
    assert outcomes["w1"].wait_s == 0.0 and all(outcomes[n].wait_s >= 0.0 for n in order)
