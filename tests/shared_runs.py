"""Expensive fixture values computed once per pytest run, also across pytest-xdist workers (issue 17).

Each xdist worker has its own session, so a session fixture alone would still run once per worker. The
documented xdist pattern (pytest-xdist docs, "Making session-scoped fixtures execute only once") is used:
the first worker to take a file lock in the run's common temporary folder
(``tmp_path_factory.getbasetemp().parent``, one per pytest run) computes the value and stores it as JSON;
the others wait for the lock and read it. Without xdist the value is computed in the session's own folder
(the parent there is shared by all pytest runs, so it is never used as a cache). Within one process the value
is also kept in memory: a session fixture imported into a second test module (test_end_to_end_print.py
imports test_end_to_end's) is a second fixture definition, which would otherwise compute it again.

A computation that raises leaves no stored value: the next worker computes it again and reports its own
error, so a failure is never hidden behind a cache.
"""

from __future__ import annotations

import fcntl
import json
import os
import uuid
from collections.abc import Callable
from pathlib import Path

import pytest

JsonValue = dict | list | str | int | float | bool | None


def once_per_run(tmp_path_factory: pytest.TempPathFactory, name: str, build: Callable[[Path], JsonValue]) -> JsonValue:
    """``build(folder)`` once per pytest run (all xdist workers together); its JSON value for every caller.

    Parameters
    ----------
    tmp_path_factory
        pytest's factory of the calling session.
    name
        The cache's name (one folder per name).
    build
        Writes its files into the empty folder it is given and returns a JSON-serialisable value (paths as
        strings); callers must treat the files as read-only, since every worker reads the same ones.
    """
    key = (str(tmp_path_factory.getbasetemp()), name)
    if key not in _IN_PROCESS:  # a fixture imported into a second test module is a second FixtureDef
        _IN_PROCESS[key] = _once(tmp_path_factory, name, build)
    return _IN_PROCESS[key]


_IN_PROCESS: dict[tuple[str, str], JsonValue] = {}


def _once(tmp_path_factory: pytest.TempPathFactory, name: str, build: Callable[[Path], JsonValue]) -> JsonValue:
    if os.environ.get("PYTEST_XDIST_WORKER") is None:  # one process: this process's memo is the cache
        return build(tmp_path_factory.mktemp(name))
    root = tmp_path_factory.getbasetemp().parent / f"shared-{name}"
    root.mkdir(exist_ok=True)
    value_file = root / "value.json"
    with open(root / "lock", "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes, also on an error
        if value_file.is_file():
            return json.loads(value_file.read_text(encoding="utf-8"))
        folder = root / f"build-{uuid.uuid4().hex[:8]}"
        folder.mkdir()
        value = build(folder)
        tmp = root / "value.json.tmp"
        tmp.write_text(json.dumps(value), encoding="utf-8")
        os.replace(tmp, value_file)
        return value
