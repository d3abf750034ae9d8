"""The intake template: deterministic, annotated, readable by the reader and by LibreOffice."""

from __future__ import annotations

from pathlib import Path

import openpyxl
import pytest

from corpus.libreoffice import convert_with_libreoffice
from servosize import spec
from servosize.workbook.reader import read_workbook
from servosize.workbook.template import HEADERS, write_template

REPO = Path(__file__).resolve().parents[1]
COMMITTED = REPO / "templates" / "intake-template.xlsx"


def test_committed_template_is_write_template_output(tmp_path):
    out = write_template(tmp_path / "t.xlsx")
    assert out.read_bytes() == COMMITTED.read_bytes(), "regenerate: python -m servosize.workbook.template"


def test_template_round_trips_through_the_reader():
    ps = read_workbook(COMMITTED)
    assert ps.warnings == ()
    (axis,) = ps.axes
    assert axis.name == "index" and axis.cycle_time_s == 0.2
    assert [b.type for b in axis.blocks] == ["gear", "inertia"]
    assert ps.settings.objective == "rms_torque" and ps.settings.torque_margin == pytest.approx(0.1)
    assert ps.catalogs.motors and ps.catalogs.gearboxes


def _validations(ws) -> dict[str, set[str]]:
    out: dict[str, set[str]] = {}
    for dv in ws.data_validations.dataValidation:
        words = set(dv.formula1.strip('"').split(","))
        for rng in str(dv.sqref).split():
            out[rng] = words
    return out


def test_template_annotations():
    wb = openpyxl.load_workbook(COMMITTED)
    assert wb.sheetnames[0] == "README"
    for name, headers in HEADERS.items():
        ws = wb[name]
        for col, (text, _) in enumerate(headers, start=1):
            cell = ws.cell(row=1, column=col)
            assert cell.value == text
            assert cell.comment is not None and cell.comment.text.strip(), f"{name}!{cell.coordinate}"
        assert ws.cell(row=2, column=1).fill.fgColor.rgb.endswith("FFF2CC")  # styled input cells
    found = {name: _validations(wb[name]) for name in ("Axes", "Motion", "Load", "Transmission", "Project")}
    assert set(spec.LAWS) in found["Motion"].values()
    assert set(spec.BLOCK_TYPES) in found["Transmission"].values()
    assert set(spec.LOAD_KINDS) in found["Load"].values()
    assert set(spec.MOTION_OF) in found["Axes"].values()
    project = found["Project"].values()
    assert set(spec.OBJECTIVES) in project and set(spec.EFFICIENCY_MODELS) in project and {"yes", "no"} in project
    assert any("[" in h for h, _ in HEADERS["Axes"])  # units in headers


@pytest.mark.realclient
def test_template_opens_in_libreoffice(tmp_path):
    converted = convert_with_libreoffice(COMMITTED, tmp_path / "lo")
    wb = openpyxl.load_workbook(converted, data_only=True)
    assert {"Project", "Axes", "Motion", "Transmission"} <= set(wb.sheetnames)
    assert wb["Axes"]["A2"].value == "index"
    ps = read_workbook(converted)
    assert ps.axes[0].blocks == read_workbook(COMMITTED).axes[0].blocks


@pytest.mark.slow
def test_template_example_axis_sizes():
    from servosize.pipeline import size_project

    outcome = size_project(read_workbook(COMMITTED))
    (axis,) = outcome.axes
    assert axis.json["status"] == "ok" and axis.json["best"]["motor"]
