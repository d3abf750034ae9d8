"""The one-workbook process freezes its objects before the interpreter exits (issue 16).

``import_policy.freeze_for_exit`` (called by the console entry point ``servosize.cli.main``)
must change nothing a user sees: the same files, the same results.json, the same exit code.
It must also apply only to a ``servosize run`` process, never to a library caller or an
in-process ``CliRunner``. Each check runs in a fresh interpreter (this test process must
not be frozen). What it saves is CPU time at exit: measured in bench/bench_process.py, never
asserted here.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "workbooks" / "thesis-case-study.xlsx"
TIMING_KEYS = {"seconds"}  # solver and stage wall times: the only fields that differ run to run
_TIMES = re.compile(r"seconds: [0-9.e+-]+|\b[0-9.]+ s\b")  # the same wall times in the sheets' solver texts


def _python(code: str, *, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "engine")}
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600, cwd=cwd)


def _run_cli(out: Path, *args: str, entry: str = "main") -> subprocess.CompletedProcess[str]:
    """``servosize run`` through ``servosize.cli.main`` (the console script) or ``app`` (no freeze)."""
    argv = ["servosize", "run", *args, "--out", str(out), "--no-report"]
    code = f"import sys\nfrom servosize.cli import {entry}\nsys.argv = {argv!r}\n{entry}()\n"
    return _python(code)


def _cells(ws) -> list[tuple]:
    """Cell values of a sheet; the Summary's time of writing and solver wall times in texts masked."""
    rows = []
    for row in ws.iter_rows(values_only=True):
        if row and row[0] == "Written (UTC)":
            continue
        rows.append(tuple(_TIMES.sub("<t>", v) if isinstance(v, str) else v for v in row))
    return rows


def _masked(doc):
    if isinstance(doc, dict):
        return {k: (None if k in TIMING_KEYS else _masked(v)) for k, v in doc.items()}
    if isinstance(doc, list):
        return [_masked(v) for v in doc]
    return doc


@pytest.mark.timeout(120)
def test_freeze_only_after_gc_for_one_run():
    proc = _python(
        "import gc\n"
        "from servosize import import_policy as ip\n"
        "assert ip.freeze_for_exit() is False and gc.get_freeze_count() == 0\n"
        "ip.gc_for_one_run()\n"
        "assert ip.freeze_for_exit() is True and gc.get_freeze_count() > 0\n"
        "import atexit\n"
        "atexit.register(print, 'atexit ran')\n"
        "print('ok')\n"
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["ok", "atexit", "ran"]  # the exit handlers still run


@pytest.mark.timeout(300)
def test_cli_runner_in_process_is_never_frozen(tmp_path):
    """A test (or any caller) that invokes the Typer app in-process keeps its collector as it was."""
    proc = _python(
        "import gc\n"
        "from typer.testing import CliRunner\n"
        "from servosize.cli import app\n"
        f"r = CliRunner().invoke(app, ['run', {str(EXAMPLE)!r}, '--out', {str(tmp_path)!r}, '--no-report'])\n"
        "assert r.exit_code == 0, r.output\n"
        "print(gc.get_freeze_count())\n"
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "0"


@pytest.mark.timeout(600)
def test_frozen_exit_writes_the_same_results_and_exit_codes(tmp_path):
    """``main`` (frozen exit) against ``app`` (plain exit): same files, results.json equal but for timings."""
    frozen, plain = tmp_path / "frozen", tmp_path / "plain"
    a = _run_cli(frozen, str(EXAMPLE))
    b = _run_cli(plain, str(EXAMPLE), entry="app")
    assert (a.returncode, b.returncode) == (0, 0), a.stderr + b.stderr
    names = sorted(p.name for p in frozen.iterdir())
    assert names == sorted(p.name for p in plain.iterdir())
    assert names == ["thesis-case-study.results.json", "thesis-case-study.results.xlsx"]  # no temp file left
    ja = json.loads((frozen / names[0]).read_text(encoding="utf-8"))
    jb = json.loads((plain / names[0]).read_text(encoding="utf-8"))
    assert _masked(ja) == _masked(jb)
    assert ja["axes"][0]["best"] == jb["axes"][0]["best"]  # a real result, not an empty document
    assert ja["axes"][0]["best"] is not None
    # the workbook is whole (a zip the reader opens) and holds the same cells
    from openpyxl import load_workbook

    wa = load_workbook(frozen / names[1], read_only=True)
    wb = load_workbook(plain / names[1], read_only=True)
    assert wa.sheetnames == wb.sheetnames
    for name in wa.sheetnames:
        va, vb = _cells(wa[name]), _cells(wb[name])
        assert va == vb, name
        assert len(va) > 1, name
    wa.close()
    wb.close()
    # exit codes: a missing workbook is 2 (cli.run_cmd), through main as through app
    missing = str(tmp_path / "missing.xlsx")
    codes = (_run_cli(tmp_path / "m1", missing).returncode, _run_cli(tmp_path / "m2", missing, entry="app").returncode)
    assert codes == (2, 2)
