"""Workbooks saved by a real spreadsheet client: formulas are read by their cached values."""

from __future__ import annotations

import pytest

from corpus.build import Formula, minimal_sheets, write_book
from corpus.libreoffice import convert_with_libreoffice
from servosize.errors import InputError
from servosize.workbook.reader import read_workbook


@pytest.mark.realclient
def test_formulas_saved_by_libreoffice_are_read_by_value(tmp_path):
    sheets = minimal_sheets()
    sheets["Axes"][1][1] = Formula("=0.1*2")
    sheets["Project"][1][1] = Formula('="Mini"&"mal"')
    sheets["Motion"][2][2] = Formula("=200-C2")  # the dwell fills the rest of the cycle
    src = write_book(tmp_path / "formulas.xlsx", sheets)
    with pytest.raises(InputError) as exc:  # as openpyxl saved it: no cached values
        read_workbook(src)
    assert {p.place for p in exc.value.problems} == {"Axes!B2", "Project!B2", "Motion!C3"}
    saved = convert_with_libreoffice(src, tmp_path / "lo")  # LibreOffice computes and stores the values
    ps = read_workbook(saved)
    assert ps.name == "Minimal"
    assert ps.axes[0].cycle_time_s == pytest.approx(0.2)
    assert ps.axes[0].segments[1].duration_s == pytest.approx(0.1)


@pytest.mark.realclient
def test_error_value_computed_by_libreoffice_names_the_cell(tmp_path):
    sheets = minimal_sheets()
    sheets["Transmission"][1][4] = Formula("=1/0")
    saved = convert_with_libreoffice(write_book(tmp_path / "div0.xlsx", sheets), tmp_path / "lo")
    with pytest.raises(InputError) as exc:
        read_workbook(saved)
    (problem,) = exc.value.problems
    assert problem.place == "Transmission!E2" and "#DIV/0!" in problem.found
