"""Running one workbook in its own process, with a memory limit and a kill on timeout.

The child (``child_main``) sets ``RLIMIT_AS``, asks the kernel to kill it when its parent
dies (``PR_SET_PDEATHSIG``, Linux), sends its stdout/stderr to ``child.log`` in its
staging directory, reads the external catalog references, calls the sizer with the
staging directory as ``out_dir`` and writes its ``Outcome`` to ``outcome.pickle`` there
(atomically). An exception in the sizer is a normal, deterministic outcome (status
``error``); a child that ends without ``outcome.pickle`` died (signal, abort, OOM kill).

Children are started either from a multiprocessing context (``forkserver`` on Linux:
the sizer's modules are imported once, each fork is cheap; ``spawn`` elsewhere) or, where
multiprocessing may not have children (daemonic Dask workers), as
``python -m servosize.batch.child REQUEST``. The local pool's children are warm workers
(``worker_main``): each sizes workbook after workbook, set up once, and is replaced by a
fresh one after a failure, a crash, a timeout or ``max_jobs`` workbooks.
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import faulthandler
import os
import pickle
import re
import resource
import signal
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from servosize.pipeline import RunReport

Sizer = Callable[[Path, Path], RunReport]
OutcomeKind = Literal["done", "died", "timeout"]

OUTCOME_FILE = "outcome.pickle"
LOG_FILE = "child.log"
DEFAULT_MEMORY_LIMIT = 4 * 1024**3
DEFAULT_TIMEOUT_S = 600.0
_LOG_TAIL = 600
SINGLE_THREADED = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
"""Worker environment unless the user set these: one process per core, no BLAS oversubscription."""


def worker_env() -> dict[str, str]:
    """The environment of a worker process: this one, ``sys.path`` as ``PYTHONPATH``, single-threaded BLAS."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p and os.path.isdir(p))
    for k, v in SINGLE_THREADED.items():
        env.setdefault(k, v)
    return env


@dataclass(frozen=True)
class Request:
    """One attempt at one workbook.

    Attributes
    ----------
    workbook : str
        Path of the intake workbook as the child sees it.
    staging : str
        Empty directory the sizer writes into (``out_dir`` of the sizer).
    sizer : Sizer
        Importable, picklable function ``(path, out_dir) -> RunReport``.
    memory_limit : int or None
        ``RLIMIT_AS`` of the child [B]; None for no limit.
    """

    workbook: str
    staging: str
    sizer: Sizer
    memory_limit: int | None = DEFAULT_MEMORY_LIMIT


@dataclass
class Outcome:
    """What became of one attempt.

    Attributes
    ----------
    kind : OutcomeKind
        ``done`` (the child returned a report), ``died`` (no report: killed, crashed),
        ``timeout`` (killed by the parent after the timeout).
    report : RunReport or None
        The sizer's report when ``done``.
    external : dict
        External catalog file -> sha256 (None: missing), read by the child before sizing.
    detail : str
        For ``died``: exit code or signal and the tail of the child's log.
    seconds : float
        Wall time of the attempt. [s]
    files : dict of str to bytes
        Output files returned by value (Dask), name -> bytes; empty for local runs.
    staging : str
        The staging directory of the attempt (local runs).
    input_sha256 : str
        Key of the bytes the child sized (``fingerprint.input_key``, taken by the child
        before sizing and checked after); empty when the child could not read the file.
        The driver records this, not the hash it took when planning.
    settled : bool
        False when the result must not be kept as final: an environment fault (``OSError``
        such as a full disk, ``MemoryError``) or a workbook that changed while it was sized.
    cpu_s : float
        CPU time (user + system, all threads) of the worker process during the attempt,
        from ``resource.getrusage``. [s]
    wait_s : float
        Wall time the warm worker waited for this request after answering the previous one
        (its idle time between workbooks; 0 for its first request and for one-attempt children). [s]
    worker_pid : int
        Process id of the worker that sized it (0 when unknown).
    worker_job : int
        Which of its worker's workbooks this was: 1 for the first a fresh process sized.
    """

    kind: OutcomeKind
    report: RunReport | None = None
    external: dict[str, str | None] = field(default_factory=dict)
    detail: str = ""
    seconds: float = 0.0
    files: dict[str, bytes] = field(default_factory=dict)
    staging: str = ""
    input_sha256: str = ""
    settled: bool = True
    cpu_s: float = 0.0
    wait_s: float = 0.0
    worker_pid: int = 0
    worker_job: int = 0


_SIZE = re.compile(r"^\s*(?P<n>\d+(?:\.\d+)?)\s*(?P<u>[kmgt]?i?b?)?\s*$", re.IGNORECASE)
_FACTORS = {
    "": 1,
    "b": 1,
    "k": 1000,
    "m": 1000**2,
    "g": 1000**3,
    "t": 1000**4,
    "ki": 1024,
    "mi": 1024**2,
    "gi": 1024**3,
    "ti": 1024**4,
}


def parse_memory_limit(text: str) -> int | None:
    """``"4GiB"``, ``"512 MiB"``, ``"2G"``, ``"1000000"`` [B]; ``"0"`` or ``"none"`` for no limit.

    Raises
    ------
    ValueError
        For anything else, or a limit below 64 MiB (Python alone needs more).
    """
    if text.strip().lower() in ("0", "none", "unlimited"):
        return None
    m = _SIZE.match(text)
    if not m:
        raise ValueError(f"memory limit {text!r} is not a size such as 4GiB or 512MiB")
    unit = (m.group("u") or "").lower().removesuffix("b")
    value = int(float(m.group("n")) * _FACTORS[unit])
    if value < 64 * 1024**2:
        raise ValueError(f"memory limit {text!r} is below 64 MiB")
    return value


def format_bytes(n: int | None) -> str:
    """``4 GiB`` style, for messages."""
    if n is None:
        return "no limit"
    for unit, f in (("GiB", 1024**3), ("MiB", 1024**2), ("KiB", 1024)):
        if n >= f:
            return f"{n / f:g} {unit}"
    return f"{n} B"


def _die_with_parent() -> None:
    with contextlib.suppress(Exception):
        libc = ctypes.CDLL(None, use_errno=True)
        PR_SET_PDEATHSIG = 1
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)


def effective_memory_limit(limit: int | None) -> int | None:
    """``limit`` clamped to this process's hard ``RLIMIT_AS`` (a process may not raise its hard limit).

    Parameters
    ----------
    limit : int or None
        Requested address-space limit [B]; None for none.

    Returns
    -------
    int or None
        The limit a worker can set [B]; None when ``limit`` is None.
    """
    if limit is None:
        return None
    hard = resource.getrlimit(resource.RLIMIT_AS)[1]
    if hard != resource.RLIM_INFINITY and limit > hard:
        return int(hard)
    return limit


def hard_memory_limit() -> int | None:
    """This process's hard ``RLIMIT_AS`` [B], None when unlimited."""
    hard = resource.getrlimit(resource.RLIMIT_AS)[1]
    return None if hard == resource.RLIM_INFINITY else int(hard)


def _own_process_group() -> bool:
    """Make the worker the leader of its own process group, so that it can kill its descendants."""
    try:
        os.setpgid(0, 0)
    except OSError:
        return False
    return True


def _die_with_driver(watch, own_group: bool) -> None:
    """Kill this worker (and its process group) as soon as the driver is gone.

    ``watch`` is the reading end of a pipe whose only writer is the driver (``LocalPool``):
    the driver never writes, so ``recv_bytes`` returns only at end of file, which the kernel
    delivers when the driver's descriptor closes, on any death including ``kill -9``.
    ``PR_SET_PDEATHSIG`` alone does not do it: a worker's parent is the fork server, which
    stays alive as long as any worker holds its liveness pipe.
    """

    def wait_for_eof() -> None:
        with contextlib.suppress(EOFError, OSError):
            while True:
                watch.recv_bytes()
        if own_group:
            with contextlib.suppress(OSError):
                os.killpg(0, signal.SIGKILL)
        os.kill(os.getpid(), signal.SIGKILL)

    threading.Thread(target=wait_for_eof, name="servosize-driver-watch", daemon=True).start()


def _redirect_output(log_path: Path) -> None:
    with contextlib.suppress(Exception):
        sys.stdout.flush()
        sys.stderr.flush()
    fd = os.open(log_path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    os.dup2(fd, 1)
    os.dup2(fd, 2)
    os.close(fd)


def _internal_error(workbook: Path, message: str, t0: float) -> RunReport:
    return RunReport(
        workbook=workbook.name, status="error", exit_code=1, messages=[message], seconds=time.perf_counter() - t0
    )


def _input_key(workbook: Path) -> str:
    from servosize.batch.fingerprint import input_key

    try:
        return input_key(workbook)
    except OSError:
        return ""


def _prepare_worker(watch) -> None:
    """Process set-up of a worker: die with the parent and the driver, lead a process group."""
    _die_with_parent()
    own_group = _own_process_group()
    if watch is not None:
        _die_with_driver(watch, own_group)


def _apply_memory_limit(requested: int | None) -> int | None:
    """Set ``RLIMIT_AS`` (clamped to the hard limit); returns the limit set [B], None for none."""
    limit = effective_memory_limit(requested)
    if limit is not None:
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    return limit


def child_main(request: Request, watch=None) -> None:
    """Entry point of a one-attempt worker process: size one workbook, leave ``outcome.pickle``.

    Parameters
    ----------
    request : Request
        The attempt.
    watch : multiprocessing.connection.Connection, optional
        Reading end of the driver's liveness pipe: the worker kills itself and its process
        group when it reaches end of file (the driver died).
    """
    t0 = time.perf_counter()
    _prepare_worker(watch)
    _redirect_output(Path(request.staging) / LOG_FILE)
    faulthandler.enable(file=sys.stderr, all_threads=True)
    limit = _apply_memory_limit(request.memory_limit)
    size_request(request, limit, t0)


RECYCLE_RSS = 1024**3
"""A warm worker whose resident set grew above this after a workbook [B] is replaced by a fresh one."""


def resident_bytes() -> int:
    """Current resident set size of this process [B] (0 where ``/proc`` is unavailable)."""
    try:
        with open("/proc/self/statm") as fh:
            return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return 0


def must_recycle(outcome: Outcome, jobs_done: int, max_jobs: int, rss: int) -> bool:
    """Whether a warm worker should end after this outcome instead of taking the next workbook.

    A fresh worker replaces one whose last sizing failed (an exception may leave module state
    half-changed; a ``MemoryError`` or ``OSError`` was an environment fault), that sized
    ``max_jobs`` workbooks, or whose resident set grew above ``RECYCLE_RSS`` [B]: so a leak or
    fragmentation never accumulates over a whole batch.
    """
    report = outcome.report
    failed = report is None or report.status == "error" or not outcome.settled
    return failed or jobs_done >= max_jobs or rss > RECYCLE_RSS


def worker_main(conn, watch, memory_limit: int | None, max_jobs: int) -> None:
    """Entry point of a warm worker (``LocalPool``): size the workbooks it is sent, one at a time.

    The process is set up once (parent and driver watch, process group, ``RLIMIT_AS``), then
    for each ``Request`` received on ``conn`` it sends its output to that attempt's
    ``child.log``, sizes the workbook exactly as ``child_main`` does (``outcome.pickle`` in
    the staging directory) and answers on ``conn`` with one bool: True when it ends now
    (``must_recycle``). It ends at end of file or on ``None``. A crash or a kill costs only
    the attempt that was running: the driver sees end of file, collects no outcome and
    starts a fresh worker.

    Parameters
    ----------
    conn : multiprocessing.connection.Connection
        Duplex pipe to the driver.
    watch : multiprocessing.connection.Connection or None
        Reading end of the driver's liveness pipe (see ``child_main``).
    memory_limit : int or None
        ``RLIMIT_AS`` of the worker [B]; None for no limit.
    max_jobs : int
        Workbooks after which the worker ends (a fresh one takes over).
    """
    _prepare_worker(watch)
    limit = _apply_memory_limit(memory_limit)
    enabled = False
    done = 0
    answered = None  # perf_counter when the previous answer was sent: the wait for work starts there
    while True:
        try:
            request = conn.recv()
        except (EOFError, OSError):
            return
        if request is None:
            return
        t0 = time.perf_counter()
        waited = t0 - answered if answered is not None else 0.0
        _redirect_output(Path(request.staging) / LOG_FILE)
        if not enabled:  # faulthandler writes to fd 2, which each attempt points at its own log
            faulthandler.enable(file=sys.stderr, all_threads=True)
            enabled = True
        outcome = size_request(request, limit, t0, wait_s=waited, job=done + 1)
        done += 1
        recycle = must_recycle(outcome, done, max_jobs, resident_bytes())
        with contextlib.suppress(Exception):
            sys.stdout.flush()
            sys.stderr.flush()
        try:
            conn.send(recycle)
        except OSError:
            return
        answered = time.perf_counter()
        if recycle:
            return


def process_cpu_s() -> float:
    """User + system CPU time of this process so far, all threads (``getrusage``). [s]"""
    ru = resource.getrusage(resource.RUSAGE_SELF)
    return ru.ru_utime + ru.ru_stime


def size_request(request: Request, limit: int | None, t0: float, *, wait_s: float = 0.0, job: int = 1) -> Outcome:
    """Size ``request.workbook`` into ``request.staging`` and leave ``outcome.pickle`` there.

    Parameters
    ----------
    request : Request
        The attempt.
    limit : int or None
        The ``RLIMIT_AS`` in force [B] (for the message of a ``MemoryError``).
    t0 : float
        ``time.perf_counter()`` at the start of the attempt. [s]
    wait_s : float
        The worker's wait for this request (``Outcome.wait_s``). [s]
    job : int
        Which of the worker's workbooks this is (``Outcome.worker_job``).

    Returns
    -------
    Outcome
        What was written (``done``).
    """
    cpu0 = process_cpu_s()
    staging = Path(request.staging)
    workbook = Path(request.workbook)
    from servosize.batch.fingerprint import external_catalog_paths, hash_external

    before = _input_key(workbook)  # the bytes about to be sized (the driver records this key)
    settled = True
    try:
        external = hash_external(external_catalog_paths(workbook))
    except MemoryError:
        external = {}
    try:
        report = request.sizer(workbook, staging)
        if not isinstance(report, RunReport):
            report = _internal_error(workbook, f"internal error: the sizer returned {type(report).__name__}", t0)
    except MemoryError:  # the environment (limit, other processes), not the workbook: tried again next batch
        settled = False
        report = _internal_error(workbook, f"memory limit of {format_bytes(limit)} exceeded (MemoryError)", t0)
    except OSError as exc:  # disk full, read-only or vanished output: an environment fault, tried again
        settled = False
        report = _internal_error(workbook, f"environment error, tried again next batch: {exc}", t0)
    except Exception as exc:  # a deterministic failure of the sizing is a result, not a crash
        report = _internal_error(workbook, f"internal error: {type(exc).__name__}: {exc}", t0)
    after = _input_key(workbook)
    if not before or after != before:  # replaced or rewritten while it was read: not these bytes' result
        settled = False
        note = "the workbook changed while it was sized; it is sized again next batch"
        report = dataclasses.replace(report, messages=[*report.messages, note])
    accounting = {"cpu_s": process_cpu_s() - cpu0, "wait_s": wait_s, "worker_pid": os.getpid(), "worker_job": job}
    outcome = Outcome(
        kind="done",
        report=report,
        external=external,
        seconds=time.perf_counter() - t0,
        input_sha256=before,
        settled=settled,
        **accounting,
    )
    try:
        data = pickle.dumps(outcome)
    except Exception as exc:
        data = pickle.dumps(
            Outcome(
                kind="done",
                external=external,
                seconds=outcome.seconds,
                report=_internal_error(workbook, f"internal error: the report cannot be pickled: {exc}", t0),
                input_sha256=before,
                settled=settled,
                **accounting,
            )
        )
    tmp = staging / (OUTCOME_FILE + ".tmp")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, staging / OUTCOME_FILE)
    return outcome


def describe_exit(exitcode: int | None) -> str:
    """``"killed by signal 9 (SIGKILL)"`` or ``"exit code 3"``."""
    if exitcode is None:
        return "still running"
    if exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = "?"
        return f"killed by signal {-exitcode} ({name})"
    return f"exit code {exitcode}"


def log_tail(staging: Path) -> str:
    """The gist of a dead child's log, on one line: the fatal error and the innermost frame
    (faulthandler output), else the last line."""
    try:
        text = (staging / LOG_FILE).read_text(errors="replace")
    except OSError:
        return ""
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    fatal = next((i for i, ln in enumerate(lines) if ln.startswith("Fatal Python error")), None)
    if fatal is not None:
        frame = next((ln for ln in lines[fatal + 1 :] if ln.startswith("File ")), "")
        gist = f"{lines[fatal]} ({frame})" if frame else lines[fatal]
    else:
        gist = lines[-1] if lines else ""
    return gist[:_LOG_TAIL]


def collect(staging: Path, exitcode: int | None, seconds: float) -> Outcome:
    """The outcome a finished child left in ``staging`` (``died`` when it left none)."""
    try:
        with open(staging / OUTCOME_FILE, "rb") as fh:
            outcome: Outcome = pickle.load(fh)
    except (OSError, EOFError, pickle.UnpicklingError):
        tail = log_tail(staging)
        detail = f"worker process {describe_exit(exitcode)}" + (f"; log: {tail}" if tail else "")
        return Outcome(kind="died", detail=detail, seconds=seconds, staging=str(staging))
    outcome.staging = str(staging)
    return outcome


def staged_outputs(outcome: Outcome) -> list[Path]:
    """The output files of a ``done`` outcome that lie in its staging directory, in report order."""
    staging = Path(outcome.staging)
    names: list[str] = []
    for o in outcome.report.outputs if outcome.report else []:
        name = Path(o).name
        if name not in names and (staging / name).is_file():
            names.append(name)
    return [staging / n for n in names]


def mp_context():
    """``forkserver`` where available (Linux, macOS), else ``spawn``."""
    import multiprocessing

    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


def preload(ctx, sizer: Sizer) -> None:
    """Start the fork server with the engine's and the sizer's modules imported (``servosize.batch.warm``),
    so that each worker forks ready to size.

    A no-op for ``spawn`` and when the fork server already runs. The fork server imports
    ``servosize.batch.lifeline`` first, so it dies with this process even while importing
    (when started from the main thread). Python 3.11's fork server
    ignores the parent's ``sys.path`` while preloading, so it is passed as ``PYTHONPATH``
    while the server starts (for sizers defined outside installed packages), with
    ``worker_env``'s single-threaded BLAS settings.
    """
    if ctx.get_start_method() != "forkserver":
        return
    from multiprocessing import forkserver

    from servosize.batch.lifeline import FORK_SERVER_ENV

    preload_modules = ["servosize.batch.lifeline", "__main__", "servosize.batch.isolation", "servosize.batch.warm"]
    ctx.set_forkserver_preload([*preload_modules, sizer.__module__])
    saved = dict(os.environ)
    os.environ.update(worker_env())  # the fork server is exec'd with this environment
    if threading.current_thread() is threading.main_thread():
        # it dies with this process (``lifeline``); PR_SET_PDEATHSIG follows the starting thread,
        # so a fork server started from another thread (a Dask worker's) is not armed
        os.environ[FORK_SERVER_ENV] = str(os.getpid())
    try:
        forkserver.ensure_running()
    finally:
        os.environ.clear()
        os.environ.update(saved)


def run_in_subprocess(request: Request, timeout_s: float) -> Outcome:
    """Run one attempt as ``python -m servosize.batch.child`` and wait for it (used on Dask workers).

    The child runs in its own session; on timeout the whole session is killed.
    """
    import subprocess

    staging = Path(request.staging)
    req_path = staging / "request.pickle"
    req_path.write_bytes(pickle.dumps(request))
    t0 = time.perf_counter()
    env = worker_env()  # the child imports what this process can (the sizer's module)
    with open(os.devnull, "rb") as devnull:
        proc = subprocess.Popen(
            [sys.executable, "-m", "servosize.batch.child", str(req_path)],
            stdin=devnull,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
            env=env,
        )
    try:
        proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        return Outcome(kind="timeout", seconds=time.perf_counter() - t0, staging=str(staging))
    return collect(staging, proc.returncode, time.perf_counter() - t0)


def run_in_mp_child(ctx, request: Request, timeout_s: float) -> Outcome:
    """Run one attempt in a multiprocessing child and wait for it (non-daemonic Dask workers)."""
    t0 = time.perf_counter()
    watch_r, watch_w = ctx.Pipe(duplex=False)  # the child dies when this process does (``_die_with_driver``)
    try:
        proc = ctx.Process(target=child_main, args=(request, watch_r), name=f"servosize:{Path(request.workbook).name}")
        proc.start()
        proc.join(timeout_s)
        if proc.is_alive():
            kill_worker(proc)
            proc.join()
            return Outcome(kind="timeout", seconds=time.perf_counter() - t0, staging=request.staging)
        return collect(Path(request.staging), proc.exitcode, time.perf_counter() - t0)
    finally:
        watch_r.close()
        watch_w.close()


def kill_worker(proc) -> None:
    """SIGKILL a worker and its process group (it leads one, see ``child_main``)."""
    if proc.pid is not None:
        with contextlib.suppress(OSError):
            if os.getpgid(proc.pid) == proc.pid:
                os.killpg(proc.pid, signal.SIGKILL)
    with contextlib.suppress(Exception):
        proc.kill()
