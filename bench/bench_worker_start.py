"""A warm worker's first workbook and its garbage collections (issue 16): fork server stand-in, forked workers.

This process does what the batch's fork server does (imports ``servosize.batch.warm``: modules,
caches, ``gc.freeze``), with the report's figure-pool warm-up on or off
(``--figures on|off``, i.e. ``SERVOSIZE_WARM_REPORT_FIGURES``), and prints its CPU time; then it
forks ``--workers`` processes one after the other, as the fork server forks warm workers, each
sizing ``--count`` copies of one example with its PDF (``pipeline.run_workbook``), and prints per
workbook its CPU time (``getrusage``), the CPU time spent in the cyclic garbage collector
(``gc.callbacks``) with the collections per generation and the objects they freed, and the
resident set after it. ``--gc one-run`` gives the workers the thresholds of ``servosize run``
(``import_policy.ONE_RUN_GC_THRESHOLD``) instead of CPython's defaults.

The machine is shared: run the two settings at the same time (two processes) to compare them
under the same load, and read CPU, not wall, figures. Run:
``PYTHONPATH=engine .venv/bin/python bench/bench_worker_start.py --figures on``.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _worker(source: Path, count: int, one_run_gc: bool) -> list[dict]:
    """In a forked process: size ``count`` copies with the PDF; per workbook CPU, GC and RSS figures."""
    from servosize.batch.isolation import process_cpu_s, resident_bytes
    from servosize.pipeline import run_workbook

    if one_run_gc:
        from servosize.import_policy import ONE_RUN_GC_THRESHOLD

        gc.set_threshold(*ONE_RUN_GC_THRESHOLD)
    state: dict = {}

    def timer(phase: str, info: dict) -> None:
        if phase == "start":
            state["t"] = time.process_time()
            return
        dt = time.process_time() - state["t"]
        state["gc_s"] += dt
        state["largest_s"] = max(state["largest_s"], dt)
        state["collections"][info["generation"]] += 1
        state["freed"] += info["collected"]

    gc.callbacks.append(timer)
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench-worker-") as d:
        for i in range(count):
            state.update(gc_s=0.0, largest_s=0.0, collections=[0, 0, 0], freed=0)
            c = process_cpu_s()
            run_workbook(source, Path(d) / f"o{i}")
            rows.append(
                {
                    "workbook": i + 1,
                    "cpu_s": round(process_cpu_s() - c, 3),
                    "gc_s": round(state["gc_s"], 3),
                    "largest_collection_s": round(state["largest_s"], 3),
                    "collections": state["collections"],
                    "freed": state["freed"],
                    "rss_mb": round(resident_bytes() / 2**20, 1),
                }
            )
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--figures", choices=("on", "off"), default="off", help="the fork server's figure-pool warm-up")
    ap.add_argument("--workers", type=int, default=4, help="workers forked one after the other")
    ap.add_argument("--count", type=int, default=2, help="workbooks per worker (the first is the one of interest)")
    ap.add_argument("--gc", choices=("default", "one-run"), default="default", help="the workers' GC thresholds")
    ap.add_argument("--source", type=Path, default=ROOT / "workbooks" / "thesis-case-study.xlsx")
    args = ap.parse_args()
    os.environ["SERVOSIZE_WARM_REPORT_FIGURES"] = "1" if args.figures == "on" else ""
    for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(k, "1")  # as worker_env; numpy is imported below
    c0 = time.process_time()
    import servosize.batch.warm as warm
    from servosize.batch.isolation import resident_bytes

    server = time.process_time() - c0
    tag = f"figures {args.figures}, gc {args.gc}"
    print(
        f"{tag}: fork server stand-in {server:.2f} s CPU, {warm.FROZEN} objects frozen, "
        f"RSS {resident_bytes() / 2**20:.0f} MB, failed {warm.FAILED}, load {os.getloadavg()[0]:.1f}",
        flush=True,
    )
    firsts, laters = [], []
    for w in range(args.workers):
        read, write = os.pipe()
        pid = os.fork()
        if pid == 0:  # pragma: no cover - the forked worker
            os.close(read)
            code = 0
            try:
                data = json.dumps(_worker(args.source, args.count, args.gc == "one-run")).encode()
            except BaseException as exc:  # reported by the parent
                data, code = json.dumps({"error": repr(exc)}).encode(), 1
            with os.fdopen(write, "wb") as fh:
                fh.write(data)
            os._exit(code)
        os.close(write)
        with os.fdopen(read, "rb") as fh:
            rows = json.loads(fh.read() or b"{}")
        os.waitpid(pid, 0)
        if isinstance(rows, dict):
            sys.exit(f"worker {w + 1} failed: {rows}")
        for r in rows:
            print(f"{tag}: worker {w + 1} {json.dumps(r)}", flush=True)
        firsts.append(rows[0]["cpu_s"])
        laters += [r["cpu_s"] for r in rows[1:]]
    med = statistics.median
    print(
        f"{tag}: first workbook of a worker median {med(firsts):.3f} s CPU (x{len(firsts)})"
        + (
            f", later median {med(laters):.3f} s (x{len(laters)}), extra {med(firsts) - med(laters):.3f} s"
            if laters
            else ""
        )
        + f"; load {os.getloadavg()[0]:.1f}"
    )


if __name__ == "__main__":
    main()
