"""The example workbooks of workbooks/: committed as generated, and they read cleanly."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from servosize.workbook.reader import read_workbook

REPO = Path(__file__).resolve().parents[1]
WORKBOOKS = REPO / "workbooks"


def _script():
    spec = importlib.util.spec_from_file_location("make_examples", WORKBOOKS / "make_examples.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_committed_examples_are_the_script_output(tmp_path):
    paths = _script().main(tmp_path)
    assert len(paths) == 6
    for path in paths:
        assert path.read_bytes() == (WORKBOOKS / path.name).read_bytes(), f"regenerate {path.name}"


@pytest.mark.parametrize("name", sorted(_script().EXAMPLES))
def test_example_reads_cleanly(name):
    ps = read_workbook(WORKBOOKS / name)
    assert ps.warnings == ()
    assert ps.axes and ps.catalogs.motors and ps.catalogs.gearboxes
    for axis in ps.axes:
        if axis.segments:
            assert math.fsum(s.duration_s for s in axis.segments) == pytest.approx(axis.cycle_time_s, rel=1e-12)


def test_thesis_case_study_load_factor():
    """nu = 8.2e4 W/s (thesis sec. 4.3.4) for the pure inertia behind the cycloidal rise and return.

    Sampled independently of the script's closed form: omega_dot of each cycloid on a fine
    grid, nu = 4 J omega_dot_rms^2 (eq. 4.11 with A = J omega_dot), tolerance 1e-6.
    """
    ps = read_workbook(WORKBOOKS / "thesis-case-study.xlsx")
    (axis,) = ps.axes
    assert axis.cycle_time_s == pytest.approx(0.12)
    (block,) = axis.blocks
    J = block.params["J"]
    assert J == pytest.approx(1.247e-3)
    t = (np.arange(240_000) + 0.5) / 240_000 * axis.cycle_time_s
    acc = np.zeros_like(t)
    start = 0.0
    for seg in axis.segments:
        inside = (t >= start) & (t < start + seg.duration_s)
        if seg.law == "cycloidal":
            u = (t[inside] - start) / seg.duration_s
            acc[inside] = 2 * np.pi * seg.stroke / seg.duration_s**2 * np.sin(2 * np.pi * u)
        start += seg.duration_s
    nu = 4 * J * np.mean(acc**2)
    assert nu == pytest.approx(8.2e4, rel=1e-6)


def test_ball_screw_verify_names_a_catalog_pair():
    """The verify-mode example (issue 10): Motor and Gearbox in Axes, continuous duty, an inertia limit."""
    ps = read_workbook(WORKBOOKS / "ball-screw-verify.xlsx")
    (axis,) = ps.axes
    assert (axis.verify_motor, axis.verify_gearbox) == ("SGM7A-20A", "8GA50-070hh003 (flip)")
    assert ps.settings.speed_limit == "rated" and ps.settings.inertia_ratio_limit == 10.0
    plain = read_workbook(WORKBOOKS / "ball-screw-axis.xlsx")
    assert plain.axes[0].verify_motor is None and plain.axes[0].blocks == axis.blocks


def test_press_uses_its_sheet_catalog():
    ps = read_workbook(WORKBOOKS / "crank-slider-press.xlsx")
    assert [m.name for m in ps.catalogs.motors] == ["SH-10030100", "1FT7044-AK7"]
    assert all(m.R_pp_ohm and m.M_max_nm for m in ps.catalogs.motors)  # complete rows: energy objectives run
    (axis,) = ps.axes
    assert axis.motion_of == "input" and axis.blocks[0].type == "crank_slider"
    press = next(term for term in axis.loads if term.kind == "constant")
    assert press.value == pytest.approx(-1500.0) and (press.t_from_s, press.t_to_s) == pytest.approx((0.34, 0.40))


def test_multi_axis_machine():
    ps = read_workbook(WORKBOOKS / "multi-axis-machine.xlsx")
    assert [a.name for a in ps.axes] == ["infeed", "table", "knife"]
    knife = ps.axes[2]
    assert knife.motion_points.net_stroke == pytest.approx(2 * math.pi)
    assert knife.load_points.c_p.min() == pytest.approx(-12.0)


@pytest.mark.realclient
def test_examples_survive_a_libreoffice_round_trip(tmp_path):
    from corpus.libreoffice import convert_many_with_libreoffice

    names = ("multi-axis-machine.xlsx", "crank-slider-press.xlsx")
    converted = convert_many_with_libreoffice([WORKBOOKS / n for n in names], tmp_path / "lo")  # one process
    for name in names:
        original = read_workbook(WORKBOOKS / name)
        saved = read_workbook(converted[name])
        assert [a.name for a in saved.axes] == [a.name for a in original.axes]
        for a, b in zip(saved.axes, original.axes, strict=True):
            assert a.segments == b.segments and a.blocks == b.blocks and a.loads == b.loads
        assert saved.catalogs.motors == original.catalogs.motors
