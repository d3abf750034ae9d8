"""End to end (issue 6): intake workbooks through the real ``servosize`` CLI and ``run_workbook``.

Every example of ``workbooks/`` runs once per pytest run (session fixture, two at a time, shared with
test_end_to_end_print.py across xdist workers by tests/shared_runs.py) and its outputs are shared by the
tests below:

- the files of shared/spec/results.md appear, nothing else (no errors.json, no temp files);
- real clients: LibreOffice re-saves each results workbook (fresh profile), openpyxl re-reads
  it; poppler reads each report (pdfinfo, pdftotext, pdftoppm);
- physics consistency of results.json with the Profiles/Nodes sheets, each check citing its
  equation of the thesis (shared/seed/thesis-meoni-2017.txt) and its tolerance;
- the broken / hostile corpus (tests/corpus) through the CLI: exit 2, only NAME.errors.json;
- formulas and HTML typed as user text stay literal in every output;
- ``servosize template`` + ``run``; ``servosize demo`` and the LibreOffice prints are in test_end_to_end_print.py.
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import sys
import uuid
import zipfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from openpyxl import load_workbook

from corpus.build import (
    ErrorValue,
    Formula,
    minimal_sheets,
    rewrite_zip,
    sheet_part,
    with_billion_laughs,
    write_book,
)
from shared_runs import once_per_run

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "workbooks").glob("*.xlsx"))
EXAMPLE_NAMES = [p.stem for p in EXAMPLES]
SERVOSIZE = Path(sys.executable).with_name("servosize")  # the console script of the venv running pytest
RPM_TO_RAD_S = 2 * math.pi / 60  # sheets show speeds in rpm (docs/results.md, "Units")
SUFFIXES = (".results.xlsx", ".report.pdf", ".results.json")
CLI_TIMEOUT_S = 600

assert EXAMPLES, "no example workbooks in workbooks/"


# --------------------------------------------------------------------------- helpers
@dataclass(frozen=True)
class CliRun:
    """One ``servosize`` process: what it printed and where it wrote."""

    args: tuple[str, ...]
    returncode: int
    stdout: str
    stderr: str
    out_dir: Path
    tmp_dir: Path

    def flat_stderr(self) -> str:
        return " ".join(self.stderr.split())


def _cli(*args: str | Path, out_dir: Path, tmp_dir: Path) -> CliRun:
    """Run the console script with a private TMPDIR and a wide terminal (no wrapped messages)."""
    assert SERVOSIZE.is_file(), f"console script {SERVOSIZE} missing (pip install -e .)"
    tmp_dir.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, "TMPDIR": str(tmp_dir), "COLUMNS": "250", "NO_COLOR": "1"}
    proc = subprocess.run(
        [str(SERVOSIZE), *map(str, args)], capture_output=True, text=True, timeout=CLI_TIMEOUT_S, env=env, check=False
    )
    return CliRun(tuple(map(str, args)), proc.returncode, proc.stdout, proc.stderr, out_dir, tmp_dir)


def _run(path: Path, out_dir: Path, tmp_dir: Path, *extra: str) -> CliRun:
    return _cli("run", path, "--out", out_dir, *extra, out_dir=out_dir, tmp_dir=tmp_dir)


def _no_traceback(run: CliRun) -> None:
    assert "Traceback" not in run.stderr and "Traceback" not in run.stdout, run.stderr[-3000:]


def _tool(name: str, *args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    exe = shutil.which(name)
    assert exe, f"{name} is required for realclient tests (make test installs it)"
    return subprocess.run([exe, *args], capture_output=True, text=True, timeout=timeout, check=False)


def _libreoffice_convert(sources: list[Path], out_dir: Path) -> dict[str, Path]:
    """Re-save ``sources`` as xlsx in ONE headless LibreOffice run with a fresh user profile."""
    soffice = shutil.which("soffice") or shutil.which("libreoffice")
    assert soffice, "LibreOffice (soffice) is required for realclient tests"
    profile = out_dir.parent / f"lo-profile-{uuid.uuid4().hex}"
    out_dir.mkdir(parents=True, exist_ok=True)
    cmd = [
        soffice,
        "--headless",
        "--norestore",
        f"-env:UserInstallation={profile.as_uri()}",
        "--convert-to",
        "xlsx",
        "--outdir",
        str(out_dir),
        *map(str, sources),
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    converted = {src.name: out_dir / src.name for src in sources}
    for name, path in converted.items():
        assert path.is_file(), f"LibreOffice wrote no {name}: {proc.stdout} {proc.stderr}"
    return converted


def _pdfinfo(path: Path) -> dict[str, str]:
    proc = _tool("pdfinfo", str(path))
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.strip() == "", proc.stderr  # no syntax errors or warnings
    return dict(re.findall(r"^([^:]+):\s*(.*)$", proc.stdout, flags=re.M))


def _pdftext(path: Path) -> str:
    proc = _tool("pdftotext", "-enc", "UTF-8", str(path), "-")
    assert proc.returncode == 0 and proc.stderr.strip() == "", proc.stderr
    return " ".join(proc.stdout.split())


@cache
def _book(path: Path) -> dict[str, list[tuple]]:
    """Every sheet of a results workbook as rows of values, read once per session (read-only mode)."""
    wb = load_workbook(path, read_only=True, data_only=True)
    try:
        return {name: [tuple(r) for r in wb[name].iter_rows(values_only=True)] for name in wb.sheetnames}
    finally:
        wb.close()


def _sheet_rows(path: Path, sheet: str) -> list[tuple]:
    return _book(path)[sheet]


def _columns(rows: list[tuple]) -> dict[str, np.ndarray]:
    """A header + numbers sheet (Profiles_*, Nodes_*) as header -> float array."""
    assert rows and rows[0], "sheet is empty"
    header = [h for h in rows[0] if h is not None]
    data = np.array([r[: len(header)] for r in rows[1:] if r and r[0] is not None], dtype=float)
    assert data.ndim == 2 and data.shape[0] >= 2, "no samples below the header"
    return {h: data[:, i] for i, h in enumerate(header)}


def _table_below(rows: list[tuple], first: str, must_have: str) -> tuple[list[str], list[tuple]]:
    """The table whose header row starts with ``first`` and holds ``must_have``; rows until a blank first cell."""
    for i, row in enumerate(rows):
        if row and row[0] == first and must_have in row:
            header = [str(h) if h is not None else "" for h in row]
            body = []
            for r in rows[i + 1 :]:
                if not r or r[0] is None:
                    break
                body.append(r)
            return header, body
    raise AssertionError(f"no table with header {first!r} ... {must_have!r}")


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def _best_entry(axis: dict) -> dict:
    best = axis["best"]
    assert best is not None, f"axis {axis['axis']}: no best pair ({axis['status']}, {axis['messages']})"
    matches = [s for s in axis["sweep"] if s["motor"] == best["motor"] and s["gearbox"] == best["gearbox"]]
    assert len(matches) == 1, (best, len(matches))
    return matches[0]


def _profile_entry(axis: dict) -> dict:
    """The sweep entry of the pair whose Profiles sheet is written: the best pair, or in verify mode
    (issue 10, Axes Motor / Gearbox) the verified pair (docs/results.md, ``verify``)."""
    if axis.get("verify"):
        return axis["verify"]["entry"]
    return _best_entry(axis)


# --------------------------------------------------------------------------- the examples, once per session
@dataclass(frozen=True)
class ExampleRun:
    name: str
    cli: CliRun
    paths: dict[str, Path]

    @property
    def doc(self) -> dict:
        return _json(self.paths["json"])


@cache
def _json(path: Path) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


@cache
def _sheet_columns(path: Path, sheet: str) -> dict[str, np.ndarray]:
    return _columns(_sheet_rows(path, sheet))


def _run_examples(folder: Path) -> list[dict]:
    """``servosize run`` on every example into ``folder/out``, two processes at a time (2 cores)."""
    out, tmp = folder / "out", folder / "tmp"

    def one(path: Path) -> dict:
        run = _run(path, out, tmp / path.stem)
        return {
            "name": path.stem,
            "args": list(run.args),
            "returncode": run.returncode,
            "stdout": run.stdout,
            "stderr": run.stderr,
            "out_dir": str(run.out_dir),
            "tmp_dir": str(run.tmp_dir),
        }

    with ThreadPoolExecutor(max_workers=2) as pool:
        return list(pool.map(one, EXAMPLES))


@pytest.fixture(scope="session")
def example_runs(tmp_path_factory) -> dict[str, ExampleRun]:
    """Every example through ``servosize run`` once per pytest run: this file and test_end_to_end_print.py
    (the other xdist worker) read the same outputs (tests/shared_runs.py); no test writes into them."""
    runs = {}
    for r in once_per_run(tmp_path_factory, "example-runs", _run_examples):
        out, stem = Path(r["out_dir"]), r["name"]
        cli = CliRun(tuple(r["args"]), r["returncode"], r["stdout"], r["stderr"], out, Path(r["tmp_dir"]))
        paths = {
            "xlsx": out / f"{stem}.results.xlsx",
            "pdf": out / f"{stem}.report.pdf",
            "json": out / f"{stem}.results.json",
        }
        runs[stem] = ExampleRun(stem, cli, paths)
    return runs


@pytest.fixture(scope="module")
def example(request, example_runs) -> ExampleRun:
    run = example_runs[request.param]
    assert run.cli.returncode == 0, f"exit {run.cli.returncode}: {run.cli.stderr[-3000:]}"
    return run


def _by_example(test):
    return pytest.mark.parametrize("example", EXAMPLE_NAMES, indirect=True)(test)


@_by_example
def test_cli_run_writes_exactly_the_three_result_files(example):
    """shared/spec/results.md: exit 0, NAME.results.xlsx / .report.pdf / .results.json, whole files only."""
    run = example.cli
    _no_traceback(run)
    assert "problem(s); no results written" not in run.stderr
    for path in example.paths.values():
        assert path.is_file() and path.stat().st_size > 0, path
        assert f"wrote {path}" in " ".join(run.stdout.split()), path
    stem = example.name
    mine = {p.name for p in run.out_dir.iterdir() if p.name.startswith((f"{stem}.", f".{stem}."))}
    assert mine == {f"{stem}{suffix}" for suffix in SUFFIXES}  # no NAME.errors.json, no .NAME.XXXX.tmp
    assert list(run.tmp_dir.iterdir()) == []  # no /tmp/openpyxl.* or other leftovers
    doc = example.doc
    assert doc["format"] == "servosize-results/1"
    assert [a["status"] for a in doc["axes"]] == ["ok"] * len(doc["axes"]), [a["messages"] for a in doc["axes"]]
    with zipfile.ZipFile(example.paths["xlsx"]) as z:
        assert z.testzip() is None
    assert example.paths["pdf"].read_bytes().startswith(b"%PDF-")


def test_run_workbook_in_process_agrees_with_cli(example_runs, tmp_path):
    """``pipeline.run_workbook`` (what batch and demo call) gives the CLI's numbers and RunReport fields."""
    from servosize.pipeline import run_workbook

    name = "thesis-case-study"
    report = run_workbook(ROOT / "workbooks" / f"{name}.xlsx", tmp_path)
    assert (report.status, report.exit_code) == ("ok", 0), report.messages
    assert sorted(Path(p).name for p in report.outputs) == sorted(f"{name}{s}" for s in SUFFIXES)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(f"{name}{s}" for s in SUFFIXES)
    assert set(report.timings_s) == {"read", "model", "select", "machine", "write", "report"}
    assert 0 < sum(report.timings_s.values()) <= report.seconds
    mine = json.loads((tmp_path / f"{name}.results.json").read_text(encoding="utf-8"))
    cli = example_runs[name].doc
    assert report.best == {a["axis"]: a["best"] for a in cli["axes"]}
    for a, b in zip(mine["axes"], cli["axes"], strict=True):
        assert a["best"] == b["best"] and a["load"] == b["load"]  # same process-independent numerics
        assert [s["objective"] for s in a["sweep"]] == [s["objective"] for s in b["sweep"]]


# --------------------------------------------------------------------------- physics consistency
@_by_example
def test_best_pair_is_feasible_and_minimal(example):
    """results.md ``best``: the feasible sweep pair of least objective, rank 1."""
    doc = example.doc
    for axis in doc["axes"]:
        entry = _best_entry(axis)
        best = axis["best"]
        assert entry["feasible"] is True and entry["violations"] == []
        assert best["objective"] == doc["settings"]["objective"]
        assert entry["objective"] == best["value"] and entry["rank"] == 1
        assert entry["beta"] == best["beta"]
        feasible = [s["objective"] for s in axis["sweep"] if s["feasible"] and s["objective"] is not None]
        assert best["value"] == min(feasible)
        # every feasible pair with a value is ranked, 1..n in objective order
        ranked = sorted((s for s in axis["sweep"] if s["rank"] is not None), key=lambda s: s["rank"])
        assert [s["rank"] for s in ranked] == list(range(1, len(feasible) + 1))
        assert [s["objective"] for s in ranked] == sorted(feasible)


@_by_example
def test_load_moments_eq_4_11(example):
    """nu = 2 (omega_dot_rms A_rms + (A omega_dot)_mean) (thesis eq. 4.11), and the moments are those of
    node 0 of the Nodes sheet, which is the gearbox output carrying A(t) (eq. 4.3; mechanics/chain.py)."""
    for axis in example.doc["axes"]:
        load = axis["load"]
        nu = 2 * (load["omega_dot_rms_rad_s2"] * load["a_rms_nm"] + load["a_omega_dot_mean_w_s"])
        assert load["nu_w_s"] == pytest.approx(nu, rel=1e-12)  # same formula, rounding only
        nodes = _sheet_columns(example.paths["xlsx"], axis["nodes_sheet"])
        omega_dot, A = nodes["omega_dot_0 [rad/s^2]"], nodes["C_0 [N m]"]
        # periodic rectangle rule over the same samples (numerics.cycle_rms): rounding only
        assert _rms(omega_dot) == pytest.approx(load["omega_dot_rms_rad_s2"], rel=1e-9)
        assert _rms(A) == pytest.approx(load["a_rms_nm"], rel=1e-9)
        assert float(np.mean(A * omega_dot)) == pytest.approx(load["a_omega_dot_mean_w_s"], rel=1e-9)
        assert float(np.max(np.abs(nodes["omega_0 [rpm]"]))) * RPM_TO_RAD_S == pytest.approx(
            load["omega_max_rad_s"], rel=1e-9
        )
        t = nodes["t [s]"]
        assert (t[1] - t[0]) * len(t) == pytest.approx(load["cycle_time_s"], rel=1e-9)  # end point excluded


def _profiles(example: ExampleRun, axis: dict) -> dict[str, np.ndarray]:
    """The Profiles sheet of the axis' selected pair (docs/results.md); it must not be empty."""
    rows = _sheet_rows(example.paths["xlsx"], axis["profiles_sheet"])
    assert rows and any(v is not None for v in rows[0]), (
        f"{example.name}: sheet {axis['profiles_sheet']} is empty although axis {axis['axis']} has a best pair "
        f"{axis['best']['motor']} + {axis['best']['gearbox']}"
    )
    return _sheet_columns(example.paths["xlsx"], axis["profiles_sheet"])


@_by_example
def test_profile_rms_torque_eq_4_4(example):
    """The best pair's sweep M_rms is the RMS of the Profiles torque column (thesis eq. 4.4), rel 1e-9."""
    for axis in example.doc["axes"]:
        prof = _profiles(example, axis)
        entry = _profile_entry(axis)
        assert _rms(prof["M [N m]"]) == pytest.approx(entry["m_rms_nm"], rel=1e-9)
        assert float(np.max(np.abs(prof["M [N m]"]))) == pytest.approx(entry["m_peak_nm"], rel=1e-9)
        assert len(prof["t [s]"]) == example.doc["settings"]["samples"]


@_by_example
def test_profile_kinematics_follow_the_load(example):
    """omega_m = beta omega_l (eq. 4.1 with omega_m = beta omega_l, eq. 4.16): the profile's speeds and
    accelerations are the JSON load's scaled by the best beta, rel 1e-9 (same samples)."""
    for axis in example.doc["axes"]:
        prof, load, beta = _profiles(example, axis), axis["load"], _profile_entry(axis)["beta"]
        omega_m = prof["omega_m [rpm]"] * RPM_TO_RAD_S
        assert float(np.max(np.abs(omega_m))) == pytest.approx(beta * load["omega_max_rad_s"], rel=1e-9)
        assert float(np.max(np.abs(omega_m))) == pytest.approx(_profile_entry(axis)["omega_m_max_rad_s"], rel=1e-9)
        assert _rms(prof["omega_dot_m [rad/s^2]"]) == pytest.approx(beta * load["omega_dot_rms_rad_s2"], rel=1e-9)
        assert prof["t [s]"][-1] < load["cycle_time_s"]


@_by_example
def test_profile_power_balance_eq_3_32(example):
    """Sample by sample: P_m = M omega_m (eq. 4.16); P_el = P_m + P_Cu + P_Fe [+ P_inv] (eq. 3.45 for the
    motor, eq. 3.32 with the inverter), where the columns exist; rel 1e-9 of the largest term."""
    doc = example.doc
    for axis in doc["axes"]:
        prof = _profiles(example, axis)
        M, omega_m = prof["M [N m]"], prof["omega_m [rpm]"] * RPM_TO_RAD_S
        scale = float(np.max(np.abs(M * omega_m))) or 1.0
        np.testing.assert_allclose(prof["P_m [W]"], M * omega_m, rtol=0, atol=1e-9 * scale)
        losses = [k for k in ("P_Cu [W]", "P_Fe [W]") if k in prof]
        if doc["settings"]["objective"] in ("motor_energy", "total_energy"):
            # an energy objective was ranked, so the selected pair has the loss model
            assert losses == ["P_Cu [W]", "P_Fe [W]"] and "P_el [W]" in prof, sorted(prof)
        if "P_el [W]" in prof:
            terms = [prof["P_m [W]"], *(prof[k] for k in losses)]
            if "P_inv [W]" in prof:
                terms.append(prof["P_inv [W]"])
            scale = max(float(np.max(np.abs(x))) for x in terms)
            np.testing.assert_allclose(prof["P_el [W]"], np.sum(terms, axis=0), rtol=0, atol=1e-9 * scale)
            for k in (*losses, "P_inv [W]"):
                if k in prof:
                    assert float(np.min(prof[k])) >= 0, k  # losses are never negative (eqs. 3.27-3.30)


@_by_example
def test_profile_energies_eq_4_6_4_7(example):
    """E_mot = int (P_m + P_Cu + P_Fe) dt (eq. 4.7), E_tot = int P_el,tot dt (eq. 4.6) over one cycle
    (periodic rectangle rule, t_c * mean), rel 1e-6; present exactly when the profile has the columns."""
    for axis in example.doc["axes"]:
        prof, entry = _profiles(example, axis), _profile_entry(axis)
        t_c = axis["load"]["cycle_time_s"]
        has_motor_losses = "P_Cu [W]" in prof and "P_Fe [W]" in prof
        assert (entry["e_mot_j"] is not None) == has_motor_losses, (entry["e_mot_j"], sorted(prof))
        assert (entry["e_tot_j"] is not None) == (has_motor_losses and "P_inv [W]" in prof), entry["e_tot_j"]
        if has_motor_losses:
            e_mot = t_c * float(np.mean(prof["P_m [W]"] + prof["P_Cu [W]"] + prof["P_Fe [W]"]))
            assert entry["e_mot_j"] == pytest.approx(e_mot, rel=1e-6)
        if entry["e_tot_j"] is not None:
            assert entry["e_tot_j"] == pytest.approx(t_c * float(np.mean(prof["P_el [W]"])), rel=1e-6)


def test_thesis_case_study_reference_values(example_runs):
    """Thesis sec. 4.3.4: t_c = 0.12 s, nu = 8.2e4 W/s (rel 1e-6: the example's stroke is scaled to it,
    workbooks/make_examples.py), and with eps = M_n^2 / J_m (eq. 4.11) motors M1, M2, M4, M7 and M15 of
    Tab. 4.2 are discarded (eps <= nu, Fig. 4.4), every other one is feasible."""
    run = example_runs["thesis-case-study"]
    assert run.cli.returncode == 0, run.cli.stderr[-3000:]
    (axis,) = run.doc["axes"]
    assert axis["load"]["cycle_time_s"] == pytest.approx(0.12, rel=1e-12)
    assert axis["load"]["nu_w_s"] == pytest.approx(8.2e4, rel=1e-6)
    discarded = {"SH-05580005", "SH-05580009", "SH-07060010", "SH-10050030", "SH-20530360"}  # M1 M2 M4 M7 M15
    assert len(axis["discrete"]) == 17  # Tab. 4.2
    assert {d["motor"] for d in axis["discrete"] if not d["feasible"]} == discarded
    for d in axis["discrete"]:
        assert (d["epsilon_w_s"] > axis["load"]["nu_w_s"]) == d["feasible"], d["motor"]


# --------------------------------------------------------------------------- real clients
@pytest.fixture(scope="module")
def libreoffice_copies(example_runs, injection_run, tmp_path_factory) -> dict[str, Path]:
    """Every results workbook of this module re-saved by LibreOffice in one headless run (fresh profile)."""
    sources = [r.paths["xlsx"] for r in example_runs.values() if r.paths["xlsx"].is_file()]
    if injection_run.returncode == 0:
        sources.append(injection_run.out_dir / f"{INJECTION_STEM}.results.xlsx")
    return _libreoffice_convert(sources, tmp_path_factory.mktemp("lo-out"))


@pytest.mark.realclient
@_by_example
def test_results_workbook_through_libreoffice(example, libreoffice_copies):
    """After LibreOffice: every sheet of docs/results.md is there, the Summary and the Sweep's rank-1 row carry
    the JSON's best objective value (LibreOffice keeps doubles to rel 1e-14, test_results_writer_libreoffice),
    the Profiles sheet holds the cycle of the selected pair."""
    doc = example.doc
    converted = libreoffice_copies[example.paths["xlsx"].name]
    book = _book(converted)
    expected = ["Summary", "Discrete", "Sweep", "Continuous"]
    if any(axis.get("verify") for axis in doc["axes"]):
        expected.append("Verify")  # issue 10: verify mode
    for axis in doc["axes"]:
        curves = axis["profiles_sheet"].replace("Profiles_", "Curves_", 1)
        expected += [axis["profiles_sheet"], axis["nodes_sheet"], curves]
    if any(axis.get("suggestions") for axis in doc["axes"]):
        expected.append("Suggestions")  # issue 14
    if doc.get("bom"):
        expected.append("BOM")  # issue 14
    if any(axis.get("motion_optimisation") for axis in doc["axes"]):
        expected.append("Motion")  # issue 15: both motion laws
    if doc.get("machine") is not None:
        expected.append("Machine")  # issue 12: the common DC bus
    assert list(book) == expected
    summary = book["Summary"]
    assert summary[0][:2] == ("Project", doc["project"])
    header, rows = _table_below(summary, "Axis", "Objective value")
    by_axis = {r[0]: dict(zip(header, r, strict=False)) for r in rows}
    s_header, s_rows = _table_below(book["Sweep"], "Axis", "Rank")
    objective = doc["settings"]["objective"]
    (obj_col,) = [i for i, h in enumerate(s_header) if h.startswith(f"{objective} [")]
    rank_col, motor_col = s_header.index("Rank"), s_header.index("Motor")
    for axis in doc["axes"]:
        best, row = axis["best"], by_axis[axis["axis"]]
        assert (row["Status"], row["Motor"], row["Gearbox"]) == ("ok", best["motor"], best["gearbox"])
        assert row["Objective"] == best["objective"]
        assert row["Objective value"] == pytest.approx(best["value"], rel=1e-14)
        assert row["beta [-]"] == pytest.approx(best["beta"], rel=1e-14)
        first = [r for r in s_rows if r[0] == axis["axis"] and r[rank_col] == 1]
        assert len(first) == 1
        assert first[0][motor_col] == best["motor"]
        assert first[0][obj_col] == pytest.approx(best["value"], rel=1e-14)
        assert len([r for r in s_rows if r[0] == axis["axis"]]) == len(axis["sweep"])
        profiles = book[axis["profiles_sheet"]]
        assert profiles and profiles[0] and profiles[0][0] == "t [s]", f"{axis['profiles_sheet']} is empty"
        prof = _columns(profiles)
        assert _rms(prof["M [N m]"]) == pytest.approx(_profile_entry(axis)["m_rms_nm"], rel=1e-9)  # eq. 4.4
        nodes = _columns(book[axis["nodes_sheet"]])
        assert _rms(nodes["C_0 [N m]"]) == pytest.approx(axis["load"]["a_rms_nm"], rel=1e-9)


@pytest.mark.realclient
@_by_example
def test_report_pdf_through_poppler(example, tmp_path):
    """pdfinfo without complaints, a cover plus a page per axis, the project, axes and chosen motors as text,
    and a rendered page that is neither blank nor black."""
    from PIL import Image

    doc, pdf = example.doc, example.paths["pdf"]
    info = _pdfinfo(pdf)
    assert int(info["Pages"]) >= max(2, 1 + len(doc["axes"]))
    text = _pdftext(pdf)
    assert " ".join(doc["project"].split()) in text
    for axis in doc["axes"]:
        assert axis["axis"] in text
        assert axis["best"]["motor"] in text and axis["best"]["gearbox"] in text
    proc = _tool("pdftoppm", "-r", "40", "-png", "-f", "2", "-l", "2", str(pdf), str(tmp_path / "page"))
    assert proc.returncode == 0 and proc.stderr.strip() == "", proc.stderr
    (png,) = list(tmp_path.glob("page*.png"))
    img = np.asarray(Image.open(png).convert("L"), dtype=float)
    assert img.shape[0] > img.shape[1] > 250  # portrait A4 at 40 dpi: 331 x 468
    dark = img < 128
    assert 0.005 < dark.mean() < 0.5  # text, tables, figures; not blank, not black
    rows = np.flatnonzero(dark.any(axis=1))
    assert rows.max() - rows.min() > 0.5 * img.shape[0]


# --------------------------------------------------------------------------- broken and hostile workbooks
def _sheets(edit) -> dict:
    sheets = minimal_sheets()
    edit(sheets)
    return sheets


def _negative_mass(s: dict) -> None:
    """A 20 mm stroke of a screw driving a carriage of -12 kg."""
    s["Motion"][1][3:5] = [20, "mm"]
    s["Motion"][2][4] = "mm"
    s["Transmission"][1:] = [["a1", 1, "screw", "lead", 10, "mm"], ["a1", 2, "inertia", "J", -12, "kg"]]


def _set(sheet: str, row: int, col: int, value) -> object:
    def edit(s: dict) -> None:
        s[sheet][row][col] = value

    return edit


def _xlsm(good: Path, dst: Path) -> Path:
    """The workbook as a macro-enabled .xlsm with a (fake) VBA project part."""

    def edit(name: str, data: bytes) -> bytes:
        if name == "[Content_Types].xml":
            return data.replace(
                b"application/vnd.openxmlformats-officedocument.spreadsheetml.sheet.main+xml",
                b"application/vnd.ms-excel.sheet.macroEnabled.main+xml",
            ).replace(
                b"</Types>", b'<Default Extension="bin" ContentType="application/vnd.ms-office.vbaProject"/></Types>'
            )
        return data

    return rewrite_zip(good, dst, edit, extra={"xl/vbaProject.bin": b"\xd0\xcf\x11\xe0 not vba"})


# name -> (sheets edit or file builder, expected error places (exact list) ); places from docs/intake.md
BROKEN_SHEETS: dict[str, tuple] = {
    "missing-sheet": (lambda s: s.pop("Project"), ["Project"]),
    "missing-unit": (_set("Motion", 0, 2, "Duration"), ["Motion!C1"]),
    "wrong-unit": (_set("Axes", 0, 1, "Cycle time [kg]"), ["Axes!B1"]),
    "text-in-number": (_set("Axes", 1, 1, "0.2 s"), ["Axes!B2"]),
    "negative-mass": (_negative_mass, ["Transmission!E3"]),
    "durations-do-not-add-up": (_set("Motion", 2, 2, 90), ["Motion!C2:C3"]),
    "unknown-block-type": (
        lambda s: s["Transmission"].append(["a1", 2, "flux_capacitor", "x", 1, None]),
        ["Transmission!C3"],
    ),
    "unknown-objective": (_set("Project", 2, 1, "cheapest"), ["Project!B3"]),
    "formula-without-cache": (_set("Axes", 1, 1, Formula("=0.1*2")), ["Axes!B2"]),
    "div0": (_set("Motion", 1, 2, ErrorValue("#DIV/0!")), ["Motion!C2"]),
}
FOUND_CONTAINS = {  # what the problem quotes (docs/intake.md: found is plain text, never evaluated)
    "text-in-number": "0.2 s",
    "formula-without-cache": "0.1*2",
    "div0": "#DIV/0!",
    "unknown-objective": "cheapest",
    "unknown-block-type": "flux_capacitor",
}
HOSTILE_FILES = ("zip-bomb", "billion-laughs", "not-a-zip")


@dataclass(frozen=True)
class CorpusCase:
    name: str
    path: Path
    places: list[str]
    run: CliRun


@pytest.fixture(scope="module")
def corpus_runs(tmp_path_factory) -> dict[str, CorpusCase]:
    """Each broken or hostile workbook through ``servosize run``, each into its own folder and TMPDIR."""
    src = tmp_path_factory.mktemp("corpus-in")
    good = write_book(src / "good-base.xlsx", minimal_sheets())
    jobs: list[tuple[str, Path, list[str]]] = []
    for name, (edit, places) in BROKEN_SHEETS.items():
        jobs.append((name, write_book(src / f"{name}.xlsx", _sheets(edit)), places))
    bomb = rewrite_zip(good, src / "zip-bomb.xlsx", lambda n, d: d, extra={"xl/media/zeros.bin": bytes(8 << 20)})
    jobs.append(("zip-bomb", bomb, ["zip-bomb.xlsx"]))
    part = sheet_part(good, "Axes")
    laughs = with_billion_laughs(good, src / "billion-laughs.xlsx", part)
    jobs.append(("billion-laughs", laughs, [f"billion-laughs.xlsx ({part})"]))
    text = src / "not-a-zip.xlsx"
    text.write_text("Key,Value\nname,x\n", encoding="utf-8")
    jobs.append(("not-a-zip", text, ["not-a-zip.xlsx"]))
    root = tmp_path_factory.mktemp("corpus-out")

    def one(job: tuple[str, Path, list[str]]) -> CorpusCase:
        name, path, places = job
        return CorpusCase(name, path, places, _run(path, root / name / "out", root / name / "tmp", "--no-report"))

    with ThreadPoolExecutor(max_workers=2) as pool:
        return {c.name: c for c in pool.map(one, jobs)}


@pytest.mark.parametrize("case", [*BROKEN_SHEETS, *HOSTILE_FILES])
def test_broken_and_hostile_workbooks_exit_2_with_only_errors_json(case, corpus_runs):
    """shared/spec/results.md: exit 2, only NAME.errors.json (servosize-errors/1), the problems on stderr."""
    c = corpus_runs[case]
    run = c.run
    assert run.returncode == 2, (run.returncode, run.stderr[-3000:])
    _no_traceback(run)
    stem = c.path.stem
    assert [p.name for p in run.out_dir.iterdir()] == [f"{stem}.errors.json"]  # no results, no temp files
    assert list(run.tmp_dir.iterdir()) == []
    doc = json.loads((run.out_dir / f"{stem}.errors.json").read_text(encoding="utf-8"))
    assert doc["format"] == "servosize-errors/1"
    assert doc["workbook"] == c.path.name
    assert doc["count"] == len(doc["errors"]) >= 1
    for e in doc["errors"]:
        assert all(isinstance(e[k], str) for k in ("place", "found", "expected", "message")), e
        assert e["place"] and e["found"] and e["expected"], e
    if case == "billion-laughs":  # the place names the file and the part; the DTD is quoted, never expanded
        (e,) = doc["errors"]
        assert e["place"].startswith("billion-laughs.xlsx") and "xl/worksheets/sheet" in e["place"], e
        assert "DOCTYPE" in e["found"] and len(e["found"]) <= 200, e  # quoted and cut, never expanded
    else:
        assert [e["place"] for e in doc["errors"]] == c.places
    if case in FOUND_CONTAINS:
        assert FOUND_CONTAINS[case] in doc["errors"][0]["found"]
    err = run.flat_stderr()
    assert f"{c.path.name}: {doc['count']} problem(s); no results written" in err
    for e in doc["errors"]:
        assert " ".join(f"{e['place']}: found {e['found']}".split()) in err
    assert run.stdout.strip() == ""


def test_xlsm_with_macros_is_accepted(tmp_path):
    """docs/intake.md: .xlsm is read, the VBA project ignored with a warning, never run."""
    good = write_book(tmp_path / "base.xlsx", _fast(minimal_sheets()))
    xlsm = _xlsm(good, tmp_path / "macro-book.xlsm")
    run = _run(xlsm, tmp_path / "out", tmp_path / "tmp", "--no-report")
    assert run.returncode == 0, run.stderr[-3000:]
    _no_traceback(run)
    assert sorted(p.name for p in run.out_dir.iterdir()) == ["macro-book.results.json", "macro-book.results.xlsx"]
    doc = json.loads((run.out_dir / "macro-book.results.json").read_text(encoding="utf-8"))
    assert doc["project"] == "Minimal"
    assert any("macro" in w for w in doc["warnings"]), doc["warnings"]


def _fast(sheets: dict) -> dict:
    """Fewer samples (the minimum, docs/intake.md) so that a valid corpus run costs little."""
    sheets["Project"].append(["samples", 64, None])
    return sheets


def test_invalid_input_removes_stale_results_of_the_same_name(tmp_path):
    """run_workbook: a workbook that turns invalid leaves only NAME.errors.json (results of the earlier valid
    input are removed); when it is valid again, the stale errors.json goes."""
    from servosize.pipeline import run_workbook

    book, out = tmp_path / "line-7.xlsx", tmp_path / "out"
    write_book(book, _fast(minimal_sheets()))
    first = run_workbook(book, out)
    assert (first.status, first.exit_code) == ("ok", 0), first.messages
    assert sorted(p.name for p in out.iterdir()) == sorted(f"line-7{s}" for s in SUFFIXES)
    write_book(book, _fast(_sheets(_set("Motion", 2, 2, 90))))
    second = run_workbook(book, out)
    assert (second.status, second.exit_code) == ("invalid", 2)
    assert [p.name for p in out.iterdir()] == ["line-7.errors.json"]
    assert second.outputs == [str(out / "line-7.errors.json")]
    assert any("Motion!C2:C3" in m for m in second.messages)
    write_book(book, _fast(minimal_sheets()))
    third = run_workbook(book, out, report=False)
    assert (third.status, third.exit_code) == ("ok", 0)
    assert sorted(p.name for p in out.iterdir()) == ["line-7.results.json", "line-7.results.xlsx"]


# --------------------------------------------------------------------------- formulas and HTML as user text
INJECT_PROJECT = '=HYPERLINK("http://evil")'
INJECT_AXES = ("=cmd|' /C calc'!A0", "<script>alert(1)</script>")
INJECT_NOTES = ('<img src="http://127.0.0.1:9/x.png">', '=HYPERLINK("http://evil")')
INJECTION_STEM = "injected-text"


def _injection_sheets() -> dict:
    base = _fast(minimal_sheets())
    base["Project"][1][1] = INJECT_PROJECT
    a, b = INJECT_AXES
    base["Axes"][1:] = [[a, 0.2, "end_effector", INJECT_NOTES[0]], [b, 0.2, "end_effector", INJECT_NOTES[1]]]
    for sheet in ("Motion", "Transmission"):
        rows = base[sheet][1:]
        base[sheet][1:] = [[a, *r[1:]] for r in rows] + [[b, *r[1:]] for r in rows]
    return base


@pytest.fixture(scope="module")
def injection_run(tmp_path_factory) -> CliRun:
    d = tmp_path_factory.mktemp("injection")
    book = write_book(d / f"{INJECTION_STEM}.xlsx", _injection_sheets())
    return _run(book, d / "out", d / "tmp")


def _injected_texts() -> list[str]:
    return [INJECT_PROJECT, *INJECT_AXES]


def _assert_literal_text(path: Path) -> None:
    """No formula anywhere in the sheet XML; the injected texts are string cells, verbatim."""
    with zipfile.ZipFile(path) as z:
        for n in z.namelist():
            if n.startswith("xl/worksheets/") and n.endswith(".xml"):
                xml = z.read(n).decode("utf-8")
                assert "<f>" not in xml and "<f " not in xml, n
            if n.endswith(".rels"):
                assert "evil" not in z.read(n).decode("utf-8"), n  # no hyperlink relationship was made
    wb = load_workbook(path)
    try:
        cells: dict[str, set[str]] = {}
        for ws in wb.worksheets:
            for row in ws.iter_rows():
                for c in row:
                    if isinstance(c.value, str):
                        cells.setdefault(c.value, set()).add(c.data_type)
        for text in _injected_texts():
            assert cells.get(text) == {"s"}, (text, cells.get(text))
        assert wb["Summary"]["B1"].value == INJECT_PROJECT
    finally:
        wb.close()


def test_injected_text_run_succeeds_and_json_is_exact(injection_run):
    run = injection_run
    assert run.returncode == 0, run.stderr[-3000:]
    _no_traceback(run)
    assert sorted(p.name for p in run.out_dir.iterdir()) == sorted(f"{INJECTION_STEM}{s}" for s in SUFFIXES)
    doc = json.loads((run.out_dir / f"{INJECTION_STEM}.results.json").read_text(encoding="utf-8"))
    assert doc["project"] == INJECT_PROJECT
    assert [a["axis"] for a in doc["axes"]] == list(INJECT_AXES)
    assert [a["status"] for a in doc["axes"]] == ["ok", "ok"]


def test_injected_text_is_literal_in_the_results_workbook(injection_run):
    assert injection_run.returncode == 0, injection_run.stderr[-3000:]
    _assert_literal_text(injection_run.out_dir / f"{INJECTION_STEM}.results.xlsx")


@pytest.mark.realclient
def test_injected_text_is_literal_after_libreoffice(injection_run, libreoffice_copies):
    assert injection_run.returncode == 0, injection_run.stderr[-3000:]
    _assert_literal_text(libreoffice_copies[f"{INJECTION_STEM}.results.xlsx"])


@pytest.mark.realclient
def test_injected_text_is_literal_in_the_report(injection_run):
    """The report shows the typed text (escaped, not interpreted); the <img> URL was never fetched (the
    renderer refuses every URL and fails on a refusal, docs/results.md), so the run would have failed."""
    assert injection_run.returncode == 0, injection_run.stderr[-3000:]
    pdf = injection_run.out_dir / f"{INJECTION_STEM}.report.pdf"
    assert int(_pdfinfo(pdf)["Pages"]) >= 3
    text = _pdftext(pdf)
    for needle in (INJECT_PROJECT, *INJECT_AXES, *INJECT_NOTES):
        assert needle in text, needle


# --------------------------------------------------------------------------- template and demo
def test_template_then_run(tmp_path):
    """``servosize template OUT.xlsx`` writes a workbook that ``servosize run`` sizes (exit 0)."""
    book = tmp_path / "my-intake.xlsx"
    made = _cli("template", book, out_dir=tmp_path, tmp_dir=tmp_path / "tmp-t")
    assert made.returncode == 0 and book.is_file(), made.stderr
    assert f"wrote {book}" in made.stdout
    run = _run(book, tmp_path / "out", tmp_path / "tmp")
    assert run.returncode == 0, run.stderr[-3000:]
    _no_traceback(run)
    assert sorted(p.name for p in run.out_dir.iterdir()) == sorted(f"my-intake{s}" for s in SUFFIXES)
    doc = json.loads((run.out_dir / "my-intake.results.json").read_text(encoding="utf-8"))
    assert doc["axes"] and all(a["status"] == "ok" for a in doc["axes"]), [a["messages"] for a in doc["axes"]]


# --------------------------------------------------------------------------- one shape, one value (issue 17)
SCHEMA = ROOT / "docs" / "results.schema.json"


@cache
def _results_validator():
    from jsonschema import Draft202012Validator

    schema = json.loads(SCHEMA.read_text(encoding="utf-8"))
    Draft202012Validator.check_schema(schema)
    return Draft202012Validator(schema)


def _schema_errors(doc: dict) -> list[str]:
    errors = sorted(_results_validator().iter_errors(doc), key=lambda e: [str(p) for p in e.absolute_path])
    return ["/".join(str(p) for p in e.absolute_path) + f": {e.message[:300]}" for e in errors]


@_by_example
def test_machine_energy_balance_of_every_example(example):
    """Issue 12: every example's results.json has the machine block with its energy balance ~0 (1e-9 relative)."""
    m = example.doc["machine"]
    assert m is not None
    scale = m["supply_mean_w"] * m["cycle_time_s"] + m["regen_energy_j"] + m["braking_energy_j"]
    assert abs(m["energy_balance_j"]) <= 1e-9 * scale


@_by_example
def test_results_json_validates_against_the_shipped_schema(example):
    """The real results.json of every example meets docs/results.schema.json (generated from the registry)."""
    errors = _schema_errors(example.doc)
    assert not errors, "\n".join(errors[:20])


def test_schema_rejects_a_damaged_real_document(example_runs):
    """The schema can fail: each damage to a real document is reported at its place."""
    import copy

    doc = copy.deepcopy(example_runs["thesis-case-study"].doc)
    axis = doc["axes"][0]
    del axis["best"]  # a contract key
    axis["sweep"][0]["m_rms_nm"] = "2.26"  # a number as text
    axis["discrete"][0]["feasible"] = None  # a flag that may not be null
    axis["status"] = "fine"  # outside the vocabulary
    doc["settings"]["objective"] = "cost"
    errors = _schema_errors(doc)
    places = {e.split(":")[0] for e in errors}
    assert places == {
        "axes/0",
        "axes/0/sweep/0/m_rms_nm",
        "axes/0/discrete/0/feasible",
        "axes/0/status",
        "settings/objective",
    }, errors
    assert not _schema_errors(example_runs["thesis-case-study"].doc)


def _layout_lines(path: Path) -> list[str]:
    """pdftotext -layout, whitespace runs collapsed to one space."""
    proc = _tool("pdftotext", "-layout", "-enc", "UTF-8", str(path), "-")
    assert proc.returncode == 0, proc.stderr
    return [" ".join(line.split()) for line in proc.stdout.splitlines()]


def _pdf_row(lines: list[str], start: int, prefix: str, width: int) -> tuple[int, list[str]]:
    """The first line at or after ``start`` beginning with ``prefix``: its index and next ``width`` tokens."""
    for i in range(start, len(lines)):
        if lines[i].startswith(prefix + " "):
            return i, lines[i][len(prefix) :].split()[:width]
    raise AssertionError(f"no report line starts with {prefix!r} after line {start}")


def _same(key: str, json_value, cell, token: str, factor: float = 1.0) -> None:
    """One value as JSON, workbook cell (full double) and report text (4 significant digits)."""
    from servosize.report.render import fmt

    if json_value is None:
        assert cell is None and token == "\u2013", (key, cell, token)
        return
    assert cell == pytest.approx(json_value * factor, rel=1e-14), (key, cell, json_value)
    assert token == fmt(json_value * factor), (key, token, json_value)
    assert float(token) == pytest.approx(json_value * factor, rel=5e-4, abs=5e-4), (key, token)  # 4 digits shown


@pytest.mark.realclient
@_by_example
def test_json_workbook_and_report_show_the_same_value_for_the_same_key(example):
    """Read back from each file: every key of the report's discrete table and of its rank-1 row, in results.json,
    in the workbook (sheets Discrete and Sweep) and in the PDF (pdftotext); the load block in JSON and PDF.

    Columns are found through the registry (servosize.quantities), the way the writers place them."""
    from servosize import quantities as q
    from servosize.report.render import _LOAD_SPEED_NAMES, _RANK_COLUMNS, DISCRETE_KEYS, _ranking, fmt
    from servosize.workbook.results_writer import SWEEP_COLUMNS, _extra_column

    doc = example.doc
    book = _book(example.paths["xlsx"])
    lines = _layout_lines(example.paths["pdf"])
    d_head, d_rows = _table_below(book["Discrete"], "Axis", "Motor")
    s_head, s_rows = _table_below(book["Sweep"], "Axis", "Rank")
    at = 0
    checked = 0
    for axis in doc["axes"]:
        name = axis["axis"]
        for x in q.LOAD.current:  # JSON and PDF (the workbook has no load table); the report shows speeds in rpm
            value = axis["load"].get(x.key)
            if value is not None:
                label, factor = (_LOAD_SPEED_NAMES[x.key], q.RAD_S_TO_RPM) if x.unit == "rad/s" else (x.description, 1)
                at, (token, *_) = _pdf_row(lines, at, label, 1)
                assert token == fmt(value * factor), (name, x.key, token)
                assert float(token) == pytest.approx(value * factor, rel=5e-4), (name, x.key, token)
                checked += 1
            if x.key in axis["load"] and x.key in q.DEPRECATED_ALIASES.values():  # the old key, same value
                old = next(k for k, v in q.DEPRECATED_ALIASES.items() if v == x.key)
                assert axis["load"][old] == value, (name, old)
        xl = {r[d_head.index("Motor")]: r for r in d_rows if r[0] == name}
        for entry in axis["discrete"]:
            at, tokens = _pdf_row(lines, at, entry["motor"], len(DISCRETE_KEYS) - 1)
            row = xl[entry["motor"]]
            assert tokens[0] == row[d_head.index("Feasible")] == ("yes" if entry["feasible"] else "no")
            for key, token in zip(DISCRETE_KEYS[2:], tokens[1:], strict=True):
                cell = row[d_head.index(q.DISCRETE[key].header(sheet=True))]
                _same(key, entry[key], cell, token)
                checked += 1
        best = _best_entry(axis)
        # the report's ranking columns after beta (render._ranking: the registry's keys it lists), margins last
        view = _ranking(axis["sweep"], 10, doc["settings"]["objective"])
        by_name = {f"{label or q.SWEEP[k].label} [{q.SWEEP[k].sheet_unit}]": k for k, label in _RANK_COLUMNS}
        keys = ["beta"] + [by_name[h["name"]] for h in view["header"] if h["name"] in by_name]
        at, tokens = _pdf_row(lines, at, f"1 {best['motor']} {best['gearbox']}", len(keys))
        (row,) = [r for r in s_rows if r[0] == name and r[s_head.index("Rank")] == 1]
        fixed = {k: h for k, h, _, _ in SWEEP_COLUMNS}
        for key, token in zip(keys, tokens, strict=True):
            x = q.SWEEP[key]
            col = s_head.index(fixed.get(key) or _extra_column(key)[0])  # the writer's header for the key
            _same(key, best[key], row[col], token, x.sheet_factor)
            checked += 1
    assert checked >= 20
