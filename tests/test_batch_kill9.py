"""Issue 20, fault injection: ``kill -9`` of the batch driver at random points over 20 runs.

After every kill: no process of the batch is alive (driver, fork server, workers, resource
tracker: found by an environment marker, not by process group, since workers lead their own);
every output in OUT_DIR is whole; no workbook's outputs are mixed (its results.json and
results.xlsx come from one sizing); every ledger row the next batch would keep as unchanged
holds the result of the bytes the workbook has now. Workbooks are rewritten between runs and
during runs, so "the bytes it had" is tested, not assumed. A last, uninterrupted batch then
leaves every workbook sized with its current bytes. One workbook takes 25 s, so that most
kills find a worker busy: it must die within ``GONE_WITHIN_S`` of the driver, not when it is done;
before the last batch it is edited into a quick one (new bytes, so that batch sizes it with them
and does not wait 25 s for a sleep that only the kills need).

The sizer is ``test_batch_helpers.tiny_sizer`` (results.json holds the inertia it read,
results.xlsx twice that value). Kill times are random but seeded (reproducible).
"""

from __future__ import annotations

import json
import os
import random
import time
import uuid
from pathlib import Path

import openpyxl
import pytest

from servosize.batch.files import STAGING_DIR
from servosize.batch.fingerprint import input_key
from servosize.batch.ledger import LEDGER_NAME, Ledger
from servosize.batch.runner import BatchOptions, Environment, is_current, run_batch
from test_batch_faults import marked_processes, start_driver, wait_until_gone
from test_batch_helpers import make_workbook, stable_engine_hash, tiny_sizer  # noqa: F401 (autouse fixture)

RUNS = 20
BOOKS = 6
SLOW = "a-slow.xlsx"  # sized first, takes 25 s: most kills find its worker running
GONE_WITHIN_S = 10.0


def write_book(intake: Path, name: str, inertia: float, seconds: float | None = None) -> None:
    """Replace a workbook atomically (as a save from Excel or a copy by rename does); ``SLOW`` takes 25 s
    to size unless ``seconds`` says otherwise, the others 0.15 s."""
    tmp_dir = intake.parent / "drafts"
    tmp_dir.mkdir(exist_ok=True)
    if seconds is None:
        seconds = 25.0 if name == SLOW else 0.15
    tmp = make_workbook(tmp_dir / name, inertia=inertia, action="sleep", seconds=seconds)
    os.replace(tmp, intake / name)


def outputs_of(out: Path, stem: str) -> tuple[float | None, float | None]:
    """(inertia in results.json, half the value in results.xlsx); None where absent. Fails on a partial file."""
    j = x = None
    pj, px = out / f"{stem}.results.json", out / f"{stem}.results.xlsx"
    if pj.exists():
        j = json.loads(pj.read_text())["axes"][0]["load"]["inertia"]
    if px.exists():
        wb = openpyxl.load_workbook(px, read_only=True)
        try:
            x = list(wb["Summary"].iter_rows(values_only=True))[1][1] / 2.0
        finally:
            wb.close()
    return j, x


def check_after_kill(intake: Path, out: Path, inertia: dict[str, float]) -> int:
    """The invariants that must hold whatever moment the driver died; returns how many rows are current."""
    for name in inertia:
        j, x = outputs_of(out, Path(name).stem)
        if j is not None and x is not None:
            assert j == x, f"{name}: mixed outputs (results.json of {j}, results.xlsx of {x})"
    if not (out / LEDGER_NAME).exists():
        return 0
    env = Environment()
    current = 0
    with Ledger(out) as ledger:
        for name, value in inertia.items():
            entry = ledger.get(name)
            if is_current(entry, input_key(intake / name), env, out):  # kept as unchanged next time ...
                j, x = outputs_of(out, Path(name).stem)
                assert (j, x) == (value, value), f"{name}: stale result {j, x} kept for bytes of {value}"
                current += 1  # ... so it must be the result of the bytes it has now
    return current


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/environ").exists(), reason="needs Linux /proc")
@pytest.mark.timeout(1200)
def test_kill_9_of_the_driver_at_random_points(tmp_path: Path) -> None:
    rng = random.Random(20)
    intake, out = tmp_path / "in", tmp_path / "out"
    intake.mkdir()
    inertia = {f"w{i}.xlsx": 1.0 + i for i in range(BOOKS)} | {SLOW: 0.5}
    for name, value in inertia.items():
        write_book(intake, name, value)
    markers: list[str] = []
    try:
        for run in range(RUNS):
            if run and rng.random() < 0.5:  # edited between runs
                name = rng.choice(sorted(set(inertia) - {SLOW}))
                inertia[name] = round(inertia[name] + 0.5, 1)
                write_book(intake, name, inertia[name])
            marker = uuid.uuid4().hex
            markers.append(marker)
            proc = start_driver(intake, out, marker)
            kill_at = rng.uniform(0.0, 7.0)
            edit_at = rng.uniform(0.0, kill_at) if rng.random() < 0.5 else None
            if edit_at is not None:  # edited while the batch runs
                time.sleep(edit_at)
                name = rng.choice(sorted(set(inertia) - {SLOW}))
                inertia[name] = round(inertia[name] + 0.25, 2)
                write_book(intake, name, inertia[name])
            time.sleep(kill_at - (edit_at or 0.0))
            proc.kill()  # kill -9, the driver only
            proc.wait()
            alive = wait_until_gone(marker, GONE_WITHIN_S)  # the slow worker would live on for 25 s
            assert alive == [], f"run {run} (killed after {kill_at:.2f} s): processes of the batch alive: {alive}"
            check_after_kill(intake, out, inertia)
        # the slow workbook, never sized whole (every kill came before its 25 s), is edited into a quick one
        # before the last batch: new bytes that batch must size (its 25 s sleep served the kills only)
        inertia[SLOW] = round(inertia[SLOW] + 0.5, 1)
        write_book(intake, SLOW, inertia[SLOW], seconds=0.15)
        final = run_batch(intake, out, BatchOptions(workers=2, timeout_s=60.0), sizer=tiny_sizer)
    finally:
        for m in markers:
            for pid in marked_processes(m):
                try:
                    os.kill(pid, 9)
                except ProcessLookupError:
                    pass
    assert final.exit_code == 0 and {r.workbook for r in final.rows} == set(inertia)
    for name, value in inertia.items():  # every workbook sized with the bytes it has
        assert outputs_of(out, Path(name).stem) == (value, value), name
    assert check_after_kill(intake, out, inertia) == BOOKS + 1
    assert not (out / STAGING_DIR).exists()
    assert not [p.name for p in out.iterdir() if p.name.endswith(".tmp")]
    unchanged = run_batch(intake, out, BatchOptions(workers=2, timeout_s=60.0), sizer=tiny_sizer)
    assert not any(r.rerun for r in unchanged.rows)
