"""The local pool: N warm worker processes, each sizing workbook after workbook.

Not a ``ProcessPoolExecutor``: a dead worker there breaks the whole pool
(``BrokenProcessPool``) and a running task cannot be killed. Here each worker is a process
of its own (forked from the warm fork server, see ``isolation.preload``) that sizes one
workbook at a time (``isolation.worker_main``): a timeout is a ``kill`` of that process, a
crash costs only the attempt it was running, and a fresh worker takes the next workbook.
A worker is kept for the next workbook only after a sizing that went well, and for at most
``max_jobs`` workbooks (``isolation.must_recycle``); so what a process sets up once
(imports, pint's registry, catalogs read, fonts, templates) is paid once per worker, not
once per workbook.
"""

from __future__ import annotations

import contextlib
import shutil
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from multiprocessing.connection import wait
from pathlib import Path

from servosize.batch.isolation import (
    Outcome,
    Request,
    Sizer,
    collect,
    kill_worker,
    mp_context,
    preload,
    worker_main,
)

MAX_ATTEMPTS = 2
"""A dead worker's task is run once more; a second death is final."""

MAX_JOBS_PER_WORKER = 25
"""Workbooks a warm worker sizes before a fresh one replaces it (bounds any slow leak)."""

_JOIN_S = 5.0
"""How long an idle worker told to stop may take before it is killed. [s]"""


@dataclass
class Job:
    """One workbook to size (the scheduler's unit), with the attempt counter."""

    name: str
    path: Path
    attempt: int = 0


@dataclass
class _Worker:
    process: object
    conn: object
    memory_limit: int | None


@dataclass
class _Running:
    job: Job
    request: Request
    worker: _Worker
    started: float


def should_retry(outcome: Outcome, attempt: int) -> bool:
    """Retry only a worker that died without a report, and only once."""
    return outcome.kind == "died" and attempt < MAX_ATTEMPTS


def _stop_worker(worker: _Worker) -> None:
    """End an idle worker: end of file on its pipe, then a kill if it does not exit."""
    with contextlib.suppress(Exception):
        worker.conn.close()
    proc = worker.process
    proc.join(_JOIN_S)
    if proc.exitcode is None:
        kill_worker(proc)
        proc.join()
    proc.close()


class LocalPool:
    """Run jobs in at most ``workers`` warm worker processes at a time.

    Parameters
    ----------
    workers : int
        Number of slots (processes at a time).
    timeout_s : float
        Wall time allowed per attempt; the worker is killed after it. [s]
    max_jobs : int
        Workbooks per worker process before a fresh one replaces it.
    """

    def __init__(self, workers: int, timeout_s: float, max_jobs: int = MAX_JOBS_PER_WORKER):
        self.workers = workers
        self.timeout_s = timeout_s
        self.max_jobs = max(1, max_jobs)
        self.started_workers = 0
        self._retiring: list[_Worker] = []  # told to end (recycled): reaped once they have exited

    def _start(self, ctx, memory_limit: int | None, watch_r) -> _Worker:
        ours, theirs = ctx.Pipe(duplex=True)
        self.started_workers += 1
        proc = ctx.Process(
            target=worker_main,
            args=(theirs, watch_r, memory_limit, self.max_jobs),
            name=f"servosize-worker-{self.started_workers}",
        )
        proc.start()
        theirs.close()
        return _Worker(proc, ours, memory_limit)

    def _assign(self, ctx, request: Request, idle: list[_Worker], watch_r) -> _Worker:
        """An idle worker with the request's memory limit (else a fresh one), sent the request."""
        while idle:
            worker = idle.pop()
            if worker.memory_limit != request.memory_limit or worker.process.exitcode is not None:
                _stop_worker(worker)
                continue
            try:
                worker.conn.send(request)
            except OSError:  # it died while idle: take another
                _stop_worker(worker)
                continue
            return worker
        worker = self._start(ctx, request.memory_limit, watch_r)
        worker.conn.send(request)
        return worker

    def run(
        self,
        jobs: list[Job],
        sizer: Sizer,
        make_request: Callable[[Job], Request],
        on_outcome: Callable[[Job, Outcome], None],
        on_retry: Callable[[Job, Outcome], None],
        stop: threading.Event,
    ) -> None:
        """Run every job; call ``on_outcome`` in this (the driver's) process as each ends.

        Returns early, killing the running workers, once ``stop`` is set.
        """
        ctx = mp_context()
        preload(ctx, sizer)
        pending: deque[Job] = deque(jobs)
        running: list[_Running] = []
        idle: list[_Worker] = []
        # the liveness pipe: this process holds the only writer; each worker watches its
        # reading end and kills itself at end of file, i.e. when the driver dies (even by kill -9)
        watch_r, watch_w = ctx.Pipe(duplex=False)

        def fill() -> None:
            while pending and len(running) < self.workers:
                job = pending.popleft()
                job.attempt += 1
                request = make_request(job)
                worker = self._assign(ctx, request, idle, watch_r)
                running.append(_Running(job, request, worker, time.monotonic()))

        try:
            while (pending or running) and not stop.is_set():
                fill()
                self._reap()
                now = time.monotonic()
                next_deadline = min(r.started + self.timeout_s for r in running)
                handles = [h for r in running for h in (r.worker.conn, r.worker.process.sentinel)]
                wait(handles, timeout=max(0.0, min(next_deadline - now, 0.5)))
                now = time.monotonic()
                finished = []
                for r in list(running):
                    outcome = self._poll(r, now, idle)
                    if outcome is None:
                        continue
                    running.remove(r)
                    if should_retry(outcome, r.job.attempt):
                        on_retry(r.job, outcome)
                        pending.appendleft(r.job)
                    else:
                        finished.append((r.job, outcome))
                # the freed workers get their next workbook first, then this process moves the finished
                # ones' outputs into place and commits their rows (fsyncs, ~30 ms each): no worker waits for that
                if not stop.is_set():
                    fill()
                for job, outcome in finished:
                    on_outcome(job, outcome)
        finally:  # stopped or failed: kill what runs, forget its staging (it is re-sized next time)
            for r in running:
                if r.worker.process.exitcode is None:
                    kill_worker(r.worker.process)
                r.worker.process.join()
                with contextlib.suppress(Exception):
                    r.worker.conn.close()
                shutil.rmtree(r.request.staging, ignore_errors=True)
            for worker in idle + self._retiring:
                _stop_worker(worker)
            self._retiring = []
            watch_w.close()
            watch_r.close()

    def _reap(self) -> None:
        """Close the recycled workers that have exited."""
        for worker in list(self._retiring):
            if worker.process.exitcode is not None:
                worker.process.join()
                worker.process.close()
                self._retiring.remove(worker)

    def _poll(self, r: _Running, now: float, idle: list[_Worker]) -> Outcome | None:
        """The outcome of a running attempt once it has one (the worker then idle or gone), else None."""
        worker, proc = r.worker, r.worker.process
        ended = False
        if worker.conn.poll():
            try:
                recycle = bool(worker.conn.recv())
            except (EOFError, OSError):  # died: no answer
                ended = True
            else:
                outcome = collect(Path(r.request.staging), None, now - r.started)
                if recycle:  # it exits by itself; reaped later, so the driver never waits for it here
                    with contextlib.suppress(Exception):
                        worker.conn.close()
                    self._retiring.append(worker)
                else:
                    idle.append(worker)
                return outcome
        if not ended and proc.exitcode is None:
            if now - r.started < self.timeout_s:
                return None
            kill_worker(proc)
            proc.join()
            with contextlib.suppress(Exception):
                worker.conn.close()
            proc.close()
            return Outcome(kind="timeout", seconds=now - r.started, staging=r.request.staging)
        proc.join()
        outcome = collect(Path(r.request.staging), proc.exitcode, now - r.started)
        with contextlib.suppress(Exception):
            worker.conn.close()
        proc.close()
        return outcome
