"""tests/shared_runs.py: a value built once per pytest run, across xdist workers and test modules (issue 17)."""

from __future__ import annotations

from pathlib import Path

import pytest

import shared_runs
from shared_runs import once_per_run


class _Factory:
    """The two methods of pytest's TempPathFactory that once_per_run uses, rooted where a test says."""

    def __init__(self, basetemp: Path) -> None:
        self.basetemp = basetemp
        basetemp.mkdir(parents=True, exist_ok=True)

    def getbasetemp(self) -> Path:
        return self.basetemp

    def mktemp(self, name: str) -> Path:
        path = self.basetemp / f"{name}0"
        path.mkdir()
        return path


@pytest.fixture(autouse=True)
def _fresh_memo(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(shared_runs, "_IN_PROCESS", {})


def test_two_workers_of_one_run_build_once(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    built: list[Path] = []

    def build(folder: Path) -> dict:
        built.append(folder)
        (folder / "out.txt").write_text("x")
        return {"file": str(folder / "out.txt")}

    values = []
    for worker in ("gw0", "gw1"):  # each worker its own process memo, one run folder above both
        monkeypatch.setenv("PYTEST_XDIST_WORKER", worker)
        monkeypatch.setattr(shared_runs, "_IN_PROCESS", {})
        values.append(once_per_run(_Factory(tmp_path / f"popen-{worker}"), "thing", build))
    assert len(built) == 1 and built[0].parent == tmp_path / "shared-thing"
    assert values[0] == values[1] and Path(values[1]["file"]).read_text() == "x"


def test_a_failed_build_stores_nothing_and_the_next_caller_builds(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("PYTEST_XDIST_WORKER", "gw0")
    calls = []

    def build(folder: Path) -> int:
        calls.append(folder)
        if len(calls) == 1:
            raise RuntimeError("first build fails")
        return 7

    with pytest.raises(RuntimeError, match="first build fails"):
        once_per_run(_Factory(tmp_path / "popen-gw0"), "thing", build)
    assert not (tmp_path / "shared-thing" / "value.json").exists()
    monkeypatch.setenv("PYTEST_XDIST_WORKER", "gw1")
    assert once_per_run(_Factory(tmp_path / "popen-gw1"), "thing", build) == 7
    assert len(calls) == 2


def test_without_xdist_one_build_per_session_and_none_shared_between_runs(tmp_path: Path, monkeypatch) -> None:
    """Without xdist: built in the session's own folder, once even when two modules' fixtures ask (the
    in-process memo); a second session (another basetemp under the same parent) builds its own."""
    monkeypatch.delenv("PYTEST_XDIST_WORKER", raising=False)
    calls = []

    def build(folder: Path) -> str:
        calls.append(folder)
        return str(folder)

    run1 = _Factory(tmp_path / "pytest-1")
    assert once_per_run(run1, "thing", build) == once_per_run(run1, "thing", build) == str(tmp_path / "pytest-1/thing0")
    assert once_per_run(_Factory(tmp_path / "pytest-2"), "thing", build) == str(tmp_path / "pytest-2/thing0")
    assert len(calls) == 2
    assert not (tmp_path / "shared-thing").exists()
