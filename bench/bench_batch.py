"""Batch throughput (issue 16): local pool with 1 and 2 workers, with and without the PDF, unchanged re-run.

``--count`` copies (default 50) of one single-axis example workbook
(``workbooks/thesis-case-study.xlsx`` by default) are sized with the real engine
(``pipeline.run_workbook``): once without the PDF report (results workbook and JSON only:
the batch machinery and the sizing) and once with it (the report stage is its own
benchmark, ``bench_report.py``), each with 1 and then 2 workers into a fresh OUT_DIR; then
an unchanged re-run. ``--dask`` adds a 2-worker Dask LocalCluster on loopback. Prints the
figures with the load average before and after each run; ``--append`` adds them to
``bench/RESULTS.md`` (section "Batch"). Run: ``.venv/bin/python bench/bench_batch.py``.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

from servosize.batch.runner import BatchOptions, BatchResult, run_batch
from servosize.pipeline import RunReport, run_workbook

ROOT = Path(__file__).resolve().parents[1]


def size_without_report(path: Path, out_dir: Path) -> RunReport:
    """``run_workbook`` without the PDF (a picklable sizer for the workers)."""
    return run_workbook(path, out_dir, report=False)


SIZERS = {"no PDF": size_without_report, "with PDF": run_workbook}


def make_intake(d: Path, source: Path, count: int) -> None:
    """``count`` copies of ``source`` named ``bench-NN.xlsx``."""
    d.mkdir(parents=True)
    for i in range(count):
        shutil.copy(source, d / f"bench-{i:02d}.xlsx")


def fork_server_cpu() -> float:
    """CPU time [s] of the fork server and of the workers it has reaped (``/proc``; 0 without one).

    Workers are children of the fork server, not of this process, so their CPU time shows in the
    fork server's ``cutime`` + ``cstime`` once they have ended (every worker ends with its batch).
    """
    from multiprocessing import forkserver

    pid = getattr(forkserver._forkserver, "_forkserver_pid", None)
    if not pid:
        return 0.0
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return sum(int(fields[i]) for i in (11, 12, 13, 14)) / os.sysconf("SC_CLK_TCK")  # utime stime cutime cstime


def start_fork_server(sizer) -> float:
    """Start the warm fork server before the timed runs (a batch pays this once); its wall time [s]."""
    from servosize.batch.isolation import mp_context, preload

    t0 = time.perf_counter()
    ctx = mp_context()
    preload(ctx, sizer)
    proc = ctx.Process(target=os.getpid)  # the first fork waits for the server's imports
    proc.start()
    proc.join()
    return time.perf_counter() - t0


ACCOUNT: dict = {}
"""What ``timed`` gathered about the last batch: outcomes with their finish times, driver CPU."""


def _recording_finish(finish):
    """``Sizing._finish`` that also notes each outcome, when the driver got it and its CPU [s] spent there."""

    def wrapped(self, job, outcome):
        t, c = time.perf_counter(), time.process_time()
        finish(self, job, outcome)
        ACCOUNT["outcomes"].append((outcome, t))
        ACCOUNT["finish_cpu"] += time.process_time() - c
        ACCOUNT["finish_wall"] += time.perf_counter() - t

    return wrapped


def timed(intake: Path, out: Path, options: BatchOptions, sizer) -> tuple[float, BatchResult, float, float, float]:
    """Wall time [s], result, CPU time of driver and workers [s], 1-minute load average before and after.

    ``ACCOUNT`` then holds the outcomes (with the workers' CPU and wait), the driver's CPU and the
    batch's start and end (``accounting`` reads it)."""
    from servosize.batch import runner

    ACCOUNT.clear()
    ACCOUNT.update(outcomes=[], finish_cpu=0.0, finish_wall=0.0, workers=options.workers)
    original = runner.Sizing._finish
    runner.Sizing._finish = _recording_finish(original)
    try:
        before = os.getloadavg()[0]
        d0 = time.process_time()
        c0 = d0 + fork_server_cpu()
        t0 = time.perf_counter()
        result = run_batch(intake, out, options, sizer=sizer)
        wall = time.perf_counter() - t0
        ACCOUNT.update(t0=t0, t1=t0 + wall, driver_cpu=time.process_time() - d0)
        time.sleep(0.2)  # let the fork server reap the last workers
        cpu = time.process_time() + fork_server_cpu() - c0
    finally:
        runner.Sizing._finish = original
    return wall, result, cpu, before, os.getloadavg()[0]


def accounting(name: str) -> str:
    """Where the last batch's time went, from ``ACCOUNT`` (CPU figures hold under load, wall ones do not).

    - worker CPU per workbook: user + system of the worker process during the attempt
      (``Outcome.cpu_s``), the first workbook of each fresh worker apart from the later ones;
    - worker CPU / wall: below 1 when the worker was waiting for a core (other processes) or for I/O;
    - worker idle share: time the warm workers waited for the next workbook (``Outcome.wait_s``)
      over their waiting + sizing time;
    - driver CPU per workbook: this process during ``run_batch`` (planning, scheduling, moving
      outputs, hashing them, ledger commits), of it the part in ``Sizing._finish``;
    - tail: worker-seconds idle at the end, when fewer workbooks than workers were left.
    """
    done = [(o, t) for o, t in ACCOUNT["outcomes"] if o.kind == "done" and o.cpu_s]
    if not done:
        return f"{name}: no accounting (no outcome carried CPU figures)"
    n = len(ACCOUNT["outcomes"])
    first = [o.cpu_s for o, _ in done if o.worker_job == 1]
    later = [o.cpu_s for o, _ in done if o.worker_job > 1]
    busy = sum(o.seconds for o, _ in done)
    wait = sum(o.wait_s for o, _ in done)
    ends = sorted(t for _, t in ACCOUNT["outcomes"])
    w = ACCOUNT["workers"]
    tail = sum(ACCOUNT["t1"] - t for t in ends[-w:-1]) if w > 1 and len(ends) >= w else 0.0
    med = statistics.median
    parts = [
        f"{name}: worker CPU per workbook median {med([o.cpu_s for o, _ in done]):.3f} s "
        f"(first of a fresh worker {med(first):.3f} s x{len(first)}"
        + (f", later {med(later):.3f} s x{len(later)}" if later else "")
        + f"); worker CPU / wall {sum(o.cpu_s for o, _ in done) / busy:.2f}",
        f"worker idle share {wait / (wait + busy):.3f} (waits median {1000 * med([o.wait_s for o, _ in done]):.1f} ms)",
        f"driver CPU {ACCOUNT['driver_cpu'] / n * 1000:.1f} ms per workbook "
        f"(in Sizing._finish {ACCOUNT['finish_cpu'] / n * 1000:.1f} ms CPU, "
        f"{ACCOUNT['finish_wall'] / n * 1000:.1f} ms wall)",
        f"tail {tail:.2f} worker-s idle at the end",
    ]
    # shares of the W cores x batch wall time: what the workers got, and what the batch itself cost them
    span = w * (ACCOUNT["t1"] - ACCOUNT["t0"])
    got = sum(o.cpu_s for o, _ in done) / span
    lost = (wait, tail, ACCOUNT["driver_cpu"])
    parts.append(
        f"of {w} core(s) x {ACCOUNT['t1'] - ACCOUNT['t0']:.1f} s the workers used {100 * got:.1f} % as CPU; "
        f"the batch's own losses: waits {100 * lost[0] / span:.1f} %, tail {100 * lost[1] / span:.1f} %, "
        f"driver CPU {100 * lost[2] / span:.1f} % (sum {100 * sum(lost) / span:.1f} %; the rest is other processes "
        f"and I/O)"
    )
    return "; ".join(parts)


def in_process(source: Path, runs: int, report: bool) -> str:
    """CPU [s] of ``run_workbook`` in this process, after the fork server's imports and one warm-up run."""
    import importlib

    importlib.import_module("servosize.batch.warm")
    cpus = []
    with tempfile.TemporaryDirectory(prefix="bench-inproc-") as d:
        for i in range(runs + 1):
            c = time.process_time()
            run_workbook(source, Path(d) / f"o{i}", report=report)
            cpus.append(time.process_time() - c)
    tag = "with PDF" if report else "no PDF"
    return (
        f"in-process reference ({tag}, this process after servosize.batch.warm): first run {cpus[0]:.3f} s CPU, "
        f"then median {statistics.median(cpus[1:]):.3f} s CPU over {runs} (min {min(cpus[1:]):.3f})"
    )


def describe(name: str, seconds: float, result: BatchResult, cpu: float, load: tuple[float, float]) -> str:
    sized = [r for r in result.rows if r.rerun]
    statuses = {s: n for s in ("ok", "infeasible", "invalid", "error") if (n := sum(r.status == s for r in sized))}
    per = statistics.mean(r.seconds for r in sized) if sized else 0.0
    n = max(1, len(sized))
    return (
        f"{name}: {len(sized)} sized in {seconds:.1f} s = {60 * len(sized) / seconds:.1f} workbooks/min "
        f"(mean sizing {per:.2f} s wall per workbook; CPU of driver and workers {cpu:.1f} s = {cpu / n:.2f} s "
        f"per workbook; {statuses}; load average {load[0]:.1f} -> {load[1]:.1f})"
    )


def cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--count", type=int, default=50)
    ap.add_argument("--source", type=Path, default=ROOT / "workbooks" / "thesis-case-study.xlsx")
    ap.add_argument("--modes", default="no PDF,with PDF", help="comma-separated: 'no PDF', 'with PDF'")
    ap.add_argument("--dask", action="store_true", help="also a 2-worker Dask LocalCluster (with the PDF)")
    ap.add_argument(
        "--in-process", type=int, default=0, metavar="N", help="also N warm in-process runs per mode (reference CPU)"
    )
    ap.add_argument("--append", action="store_true", help="append the figures to bench/RESULTS.md")
    args = ap.parse_args()
    from servosize.batch import runner

    engine = runner.engine_code_sha256()  # pinned: colleagues editing the checkout must not re-size mid-bench
    runner.engine_code_sha256 = lambda: engine
    lines: list[str] = []
    with tempfile.TemporaryDirectory(prefix="bench-batch-") as tmp:
        tmp = Path(tmp)
        intake = tmp / "in"
        make_intake(intake, args.source, args.count)
        last_out = None
        modes = [m.strip() for m in args.modes.split(",") if m.strip()]
        if modes:
            lines.append(f"warm fork server started in {start_fork_server(SIZERS[modes[0]]):.2f} s (once per batch)")
        for mode in modes:
            sizer = SIZERS[mode]
            tag = mode.replace(" ", "")
            t1, r1, c1, *l1 = timed(intake, tmp / f"out1-{tag}", BatchOptions(workers=1), sizer)
            lines.append(describe(f"{mode}, 1 worker", t1, r1, c1, l1))
            lines.append(accounting(f"{mode}, 1 worker"))
            t2, r2, c2, *l2 = timed(intake, tmp / f"out2-{tag}", BatchOptions(workers=2), sizer)
            lines.append(describe(f"{mode}, 2 workers", t2, r2, c2, l2))
            lines.append(accounting(f"{mode}, 2 workers"))
            lines.append(f"{mode}: 2 workers / 1 worker throughput = T1 / T2 = {t1 / t2:.2f} (target >= 1.8)")
            print("\n".join(lines[-5:]), file=sys.stderr, flush=True)  # progress; the summary goes to stdout
            last_out = tmp / f"out2-{tag}"
        if last_out is not None:
            tu, ru, *_ = timed(intake, last_out, BatchOptions(workers=2), run_workbook)
            resized = [f"{r.workbook}: {r.status} {r.message[:200]}" for r in ru.rows if r.rerun]
            assert not resized, f"unchanged batch re-sized {resized}"
            lines.append(
                f"unchanged re-run of {args.count}: {tu * 1000:.0f} ms in all (lock, leftovers, hashing the "
                f"engine and catalogs, summaries) = {1000 * tu / args.count:.2f} ms per workbook; ledger check "
                f"{1000 * ru.plan_seconds / args.count:.2f} ms per unchanged workbook (target <= 20 ms)"
            )
        for mode in modes if args.in_process else ():
            lines.append(in_process(args.source, args.in_process, report=SIZERS[mode] is run_workbook))
            print(lines[-1], file=sys.stderr, flush=True)
        if args.dask:
            from distributed import LocalCluster

            with LocalCluster(
                n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
            ) as cluster:
                td, rd, cd, *ld = timed(intake, tmp / "outd", BatchOptions(scheduler=cluster.scheduler_address), None)
            lines.append(
                describe("Dask LocalCluster, 2 worker processes (daemonic: a subprocess per task)", td, rd, cd, ld)
            )
    print(f"--- {args.count} copies of {args.source.name}")
    for line in lines:
        print(line)
    if args.append:
        stamp = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
        import numpy

        head = (
            f"\n## Batch ({stamp})\nMachine: {cpu_name()}, {len(os.sched_getaffinity(0))} cores, "
            f"Python {platform.python_version()}, numpy {numpy.__version__}. `bench/bench_batch.py`: "
            f"{args.count} copies of `{args.source.name}` (one axis), real `run_workbook`, fresh OUT_DIR per run.\n"
        )
        append_results(head + "".join(f"- {line}\n" for line in lines))


def append_results(text: str) -> None:
    """Add ``text`` to bench/RESULTS.md above the section ``make bench`` regenerates (at the end without one)."""
    path = ROOT / "bench" / "RESULTS.md"
    doc = path.read_text()
    marker = "<!-- make bench: begin"
    at = doc.find(marker)
    if at < 0:
        path.write_text(doc + text)
    else:
        path.write_text(doc[:at].rstrip("\n") + "\n" + text + "\n" + doc[at:])


if __name__ == "__main__":
    main()
