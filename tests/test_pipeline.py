"""The orchestration: work balance through the whole chain, and failures reported per axis.

The work balance is reconstructed here independently of the selection code: over one periodic
cycle the inertial terms of eq. 4.1 integrate to zero (d/dt of kinetic energy), so the motor's
mechanical work equals the gearbox-output work corrected by the gearbox efficiency of eq. 4.2,
and the chain between gearbox output and end-effector can only lose work (eqs. 2.12-2.26).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import openpyxl
import pytest

from servosize import pipeline
from servosize.catalogs.loader import load_catalogs
from servosize.pipeline import run_workbook, size_project
from servosize.spec import AxisSpec, BlockSpec, LoadTerm, MotionPoints, ProjectSpec, Settings
from servosize.workbook.reader import read_workbook

EXAMPLES = Path(__file__).resolve().parents[1] / "workbooks"
SINGLE_AXIS = ["ball-screw-axis", "crank-slider-press", "packaging-four-bar", "thesis-case-study"]


@pytest.fixture(scope="module")
def sized() -> dict[str, tuple[ProjectSpec, object]]:
    out = {}
    for name in SINGLE_AXIS:
        spec = read_workbook(EXAMPLES / f"{name}.xlsx")
        out[name] = (spec, size_project(spec))
    return out


@pytest.mark.parametrize("name", SINGLE_AXIS)
def test_motor_work_equals_gearbox_work_over_eta_hat(sized, name):
    spec, outcome = sized[name]
    axis = outcome.axes[0]
    best = axis.json["best"]
    assert best is not None, axis.json["messages"]
    t_c = axis.json["load"]["cycle_time_s"]
    # motor side, from the Profiles columns
    P_m = axis.profiles["P_m [W]"]
    W_motor = float(np.mean(P_m) * t_c)
    # gearbox output, from the Nodes columns (node 0 = gearbox output, C_0 = A of eq. 4.3)
    A = axis.nodes["C_0 [N m]"]
    omega_l = axis.nodes["omega_0 [rad/s]"]
    gearboxes = {g.name: g for g in spec.catalogs.gearboxes}
    name_gb = best["gearbox"].removesuffix(" (flipped)")
    eta = gearboxes[name_gb].eta
    p_l = A * omega_l
    motors = {m.name: m for m in spec.catalogs.motors}
    J = motors[best["motor"]].J_m_kg_m2 + gearboxes[name_gb].J_in_kg_m2
    if best["gearbox"].endswith(" (flipped)"):
        J = motors[best["motor"]].J_m_kg_m2 + gearboxes[name_gb].J_in_kg_m2 / best["beta"] ** 2  # J_in beta_cat^2
    # eq. 4.1 times omega_m = beta omega_l, integrated: the inertial part beta^2 J omega_dot omega is
    # d/dt of kinetic energy (zero over a cycle in exact arithmetic); eq. 4.2 for the transmitted part.
    kinetic = float(np.mean(best["beta"] ** 2 * J * axis.nodes["omega_dot_0 [rad/s^2]"] * omega_l) * t_c)
    W_expected = float(np.mean(np.where(p_l >= 0, p_l / eta, p_l * eta)) * t_c) + kinetic
    scale = float(np.mean(np.abs(P_m)) * t_c)
    assert W_motor == pytest.approx(W_expected, abs=1e-9 * scale)  # rounding only
    # The sampled kinetic term is the periodic rule's error: spectrally small for smooth laws, O(1/N)
    # for laws with acceleration jumps (trapezoidal velocity); at N = 2000 it stays below 0.2 %.
    assert abs(kinetic) <= 2e-3 * scale
    # the gearbox can only lose work: motor work >= gearbox-output work (eta <= 1)
    assert W_motor >= float(np.mean(p_l) * t_c) - 1e-9 * scale


@pytest.mark.parametrize("name", SINGLE_AXIS)
def test_chain_only_loses_work(sized, name):
    spec, outcome = sized[name]
    axis = outcome.axes[0]
    nodes = axis.nodes
    t_c = axis.json["load"]["cycle_time_s"]
    last = max(int(k.split(" ")[0].split("_")[1]) for k in nodes if k.startswith("P_"))
    W_in = float(np.mean(nodes["P_0 [W]"]) * t_c)  # work delivered by the gearbox output
    W_out = float(np.mean(nodes[f"P_{last} [W]"]) * t_c)  # work delivered to the end-effector
    scale = float(np.mean(np.abs(nodes["P_0 [W]"])) * t_c) + 1e-12
    etas = [(b.eta_dir, b.eta_inv) for b in spec.axes[0].blocks]
    if all(e == (1.0, 1.0) for e in etas):
        # eta = 1: the chain stores no energy over a cycle (eq. 2.12 with Delta T = Delta V = 0)
        assert W_in == pytest.approx(W_out, abs=1e-8 * scale)
    else:
        assert W_in >= W_out - 1e-9 * scale


def _with_project_value(src: Path, dst: Path, key: str, value, unit=None) -> Path:
    wb = openpyxl.load_workbook(src)
    ws = wb["Project"]
    row = next((r for r in range(2, ws.max_row + 2) if ws.cell(r, 1).value in (key, None)), ws.max_row + 1)
    ws.cell(row, 1).value, ws.cell(row, 2).value, ws.cell(row, 3).value = key, value, unit
    wb.save(dst)
    return dst


def test_switching_frequency_outside_the_inverter_table_is_an_input_error(tmp_path):
    # thesis Table 3.2 tabulates 5, 10 and 20 kHz: 50 kHz is outside, an input error (exit 2),
    # never a traceback; stale results of the same workbook are removed.
    src = EXAMPLES / "ball-screw-axis.xlsx"
    wb = _with_project_value(src, tmp_path / "axis.xlsx", "switching_frequency", 50, "kHz")
    out = tmp_path / "out"
    out.mkdir()
    (out / "axis.results.json").write_text("{}")
    report = run_workbook(wb, out, report=False)
    assert report.status == "invalid" and report.exit_code == 2
    errors = json.loads((out / "axis.errors.json").read_text())
    assert any("switching_frequency" in e["place"] for e in errors["errors"])
    assert not (out / "axis.results.json").exists()


def test_failure_in_an_optional_stage_marks_the_axis_error_and_keeps_the_sweep(monkeypatch):
    spec = read_workbook(EXAMPLES / "thesis-case-study.xlsx")

    def boom(*args, **kwargs):
        raise RuntimeError("injected")

    monkeypatch.setattr("servosize.selection.continuous.continuous_selection", boom)
    outcome = size_project(spec)
    axis = outcome.axes[0].json
    assert axis["status"] == "error"
    assert axis["best"] is not None and axis["sweep"]
    assert any("internal error in continuous selection: RuntimeError: injected" in m for m in axis["messages"])


def test_constant_speed_conveyor_sizes_without_crashing():
    # omega_dot_l = 0: no acceleration, eq. 4.13 has no finite optimum; the run must still size the
    # axis (a pure friction load) and report, not raise.
    t_c, omega = 0.5, 20.0
    t = np.arange(200) * (t_c / 200)
    axis = AxisSpec(
        name="conveyor",
        cycle_time_s=t_c,
        motion_of="input",
        motion_points=MotionPoints(t_s=t, p=omega * t, net_stroke=omega * t_c),
        loads=(LoadTerm("coulomb", 0.5),),
        blocks=(BlockSpec(index=1, type="inertia", params={"J": 2e-3}),),
    )
    settings = Settings(objective="peak_torque", samples=400, continuous=False)
    spec = ProjectSpec(name="conveyor", settings=settings, axes=(axis,), catalogs=load_catalogs())
    outcome = size_project(spec)
    entry = outcome.axes[0].json
    assert entry["status"] in ("ok", "infeasible"), entry["messages"]
    assert entry["load"]["omega_dot_rms_rad_s2"] == pytest.approx(0.0, abs=1e-9)


def test_no_report_removes_a_stale_report(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    stale = out / "thesis-case-study.report.pdf"
    stale.write_bytes(b"%PDF-1.4 stale")
    report = run_workbook(EXAMPLES / "thesis-case-study.xlsx", out, report=False)
    assert report.exit_code == 0
    assert not stale.exists()
    assert (out / "thesis-case-study.results.json").exists()


def test_objective_fallback_is_said_when_no_motor_serves_it():
    # thesis Table 4.2 motors have no winding resistance: energy objectives cannot be evaluated.
    spec = read_workbook(EXAMPLES / "thesis-case-study.xlsx")
    motors = [pipeline_motor for pipeline_motor in _characterised(spec)]
    objective, note = pipeline.effective_objective("total_energy", motors)
    assert objective == "rms_torque"
    assert "total_energy cannot be evaluated" in note and "rms_torque" in note


def _characterised(spec):
    from servosize.electrical.motor_model import characterise

    f_s = spec.settings.switching_frequency_hz
    return [characterise(m, spec.catalogs.inverters, f_s) for m in spec.catalogs.motors]
