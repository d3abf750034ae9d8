"""Whole-process figures as a user feels them (issue 16): cold `servosize` processes, median of N.

Each command runs as its own process under ``/usr/bin/time`` (wall, user + system CPU, peak RSS);
the 1-minute load average is printed before and after, since the figures mean little on a busy
machine. Run: ``python bench/bench_process.py [--repeat 5]``.

``--engine DIR`` (repeatable) measures the engine source trees ``DIR`` (``DIR/servosize``) side
by side: the runs of one command alternate between the trees (A B A B ...), so a colleague's load
falls on both alike; with two trees the ratio of the medians is printed. Without it the
installed ``servosize`` (or ``PYTHONPATH``) is measured.

Bytecode (``--bytecode``): ``env`` (default) leaves the environment as it is; with
``PYTHONDONTWRITEBYTECODE`` set (as in this team's sessions) and a source tree without
``__pycache__``, every process then compiles the engine's ~95 modules again (0.1-0.15 s CPU),
which an installed package does not (pip compiles the ``.pyc`` files at install, and a source
checkout writes them on its first run). ``cached`` gives the measured processes a private,
pre-filled bytecode cache (``PYTHONPYCACHEPREFIX`` in a temporary folder, filled by one
unmeasured run of each command): the figure of an installed package. The mode is printed.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
from datetime import UTC, datetime
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ["thesis-case-study.xlsx", "ball-screw-axis.xlsx"]


def _servosize() -> list[str]:
    exe = Path(sys.executable).with_name("servosize")
    return [str(exe)] if exe.exists() else [sys.executable, "-c", "from servosize.cli import main; main()"]


def _time(cmd: list[str], env: dict[str, str] | None = None) -> tuple[float, float, float]:
    """Wall [s], CPU user + system [s] and peak RSS [MB] of one process."""
    with tempfile.NamedTemporaryFile("r", suffix=".time") as out:
        fmt = "%e %U %S %M"
        proc = subprocess.run(
            ["/usr/bin/time", "-f", fmt, "-o", out.name, *cmd], capture_output=True, text=True, env=env
        )
        if proc.returncode not in (0, 3):
            raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}): {proc.stderr[-2000:]}")
        wall, user, system, rss_kb = out.read().split()[-4:]
    return float(wall), float(user) + float(system), float(rss_kb) / 1024


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--only", default="", help="run only the commands whose label contains this text")
    parser.add_argument("--engine", action="append", default=[], help="engine source tree (DIR/servosize); repeat")
    parser.add_argument("--bytecode", choices=("env", "cached"), default="env", help="see the module doc")
    args = parser.parse_args()
    if not shutil.which("/usr/bin/time"):
        sys.exit("needs /usr/bin/time (Debian package 'time')")
    print(
        f"{datetime.now(UTC):%Y-%m-%d %H:%M} UTC, {platform.node()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, load average before {os.getloadavg()[0]:.2f}"
    )
    exe = _servosize()
    cache = Path(tempfile.mkdtemp(prefix="bench-process-pyc-")) if args.bytecode == "cached" else None
    envs = [_env(Path(e).resolve(), cache) for e in args.engine] or [_env(None, cache)]
    print(
        "bytecode: "
        + ("private pre-filled cache (as installed)" if cache else "as the environment has it")
        + f" (PYTHONDONTWRITEBYTECODE={os.environ.get('PYTHONDONTWRITEBYTECODE', '')!r})"
    )
    for k, e in enumerate(args.engine):
        print(f"engine {'AB'[k] if len(args.engine) == 2 else k + 1}: {Path(e).resolve()}{_commit(Path(e))}")
    cases: list[tuple[str, list[str]]] = [("servosize --help", [*exe, "--help"])]
    out = Path(tempfile.mkdtemp(prefix="bench-process-"))
    for name in EXAMPLES:
        wb = str(ROOT / "workbooks" / name)
        cases.append((f"run {name} --no-report", [*exe, "run", wb, "--out", str(out), "--no-report"]))
        cases.append((f"run {name} (PDF included)", [*exe, "run", wb, "--out", str(out)]))
    cases = [c for c in cases if args.only in c[0]]
    for env in envs:  # warm the OS file cache and pint's definition cache once (and fill a bytecode cache)
        for _, cmd in cases if cache else cases[:1]:
            _time(cmd, env)
    print(
        f"{'command':45s} {'wall [s]':>9s} {'CPU [s]':>8s} {'RSS [MB]':>9s} {'CPU min':>8s}"
        f"   (median of {args.repeat}; the minimum CPU is the least disturbed by a colleague's load)"
    )
    for label, cmd in cases:
        runs: list[list[tuple[float, float, float]]] = [[] for _ in envs]
        for _ in range(args.repeat):
            for k, env in enumerate(envs):  # alternate: the same load on every tree
                runs[k].append(_time(cmd, env))
        cpus, mins = [], []
        for k, r in enumerate(runs):
            wall, cpu, rss = (statistics.median(x[i] for x in r) for i in range(3))
            cpus.append(cpu)
            mins.append(min(x[1] for x in r))
            tag = "" if len(envs) == 1 else f" [{'AB'[k] if len(envs) == 2 else k + 1}]"
            print(f"{label + tag:45s} {wall:9.2f} {cpu:8.2f} {rss:9.0f} {mins[-1]:8.2f}")
        if len(envs) == 2 and cpus[0] > 0 and mins[0] > 0:
            print(f"{'  CPU B / A':45s} {'':9s} {cpus[1] / cpus[0]:8.2f} {'':9s} {mins[1] / mins[0]:8.2f}")
    print(f"load average after {os.getloadavg()[0]:.2f}")
    shutil.rmtree(out, ignore_errors=True)
    if cache:
        shutil.rmtree(cache, ignore_errors=True)


def _env(engine: Path | None, cache: Path | None) -> dict[str, str]:
    """The environment of a measured process: ``engine`` first on the path, the bytecode mode."""
    env = dict(os.environ)
    if engine is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(engine), *filter(None, [os.environ.get("PYTHONPATH")])])
    if cache is not None:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = str(cache)  # mirrors each source's absolute path: one cache serves every tree
    return env


def _commit(engine: Path) -> str:
    """`` (git abc1234)`` when ``engine`` is in a git work tree, else empty."""
    proc = subprocess.run(
        ["git", "-C", str(engine), "log", "-1", "--format=%h"], capture_output=True, text=True, check=False
    )
    return f" (git {proc.stdout.strip()})" if proc.returncode == 0 and proc.stdout.strip() else ""


if __name__ == "__main__":
    main()
