"""Hostile and broken files: refused with one clear problem naming the file, never a traceback."""

from __future__ import annotations

import zipfile

import defusedxml
import openpyxl
import pytest

from corpus.build import minimal_sheets, rewrite_zip, sheet_part, with_billion_laughs, write_book, zip_bytes
from servosize.errors import InputError
from servosize.workbook import safety
from servosize.workbook.reader import read_workbook


@pytest.fixture
def good(tmp_path):
    return write_book(tmp_path / "good.xlsx", minimal_sheets())


def _problem(path, **kw):
    with pytest.raises(InputError) as exc:
        read_workbook(path, **kw)
    (problem,) = exc.value.problems
    return problem


def test_openpyxl_parses_through_defusedxml():
    assert openpyxl.DEFUSEDXML is True
    safety.require_defusedxml()  # does not raise


def test_billion_laughs_refused_before_parsing(good, tmp_path):
    bomb = with_billion_laughs(good, tmp_path / "laughs.xlsx", sheet_part(good, "Axes"))
    problem = _problem(bomb)
    assert problem.place.startswith("laughs.xlsx") and "xl/worksheets/sheet2.xml" in problem.place
    assert "DOCTYPE" in problem.found


def test_billion_laughs_stopped_by_defusedxml_too(good, tmp_path, monkeypatch):
    """Second line of defence: with the pre-scan disabled, defusedxml refuses the entity."""
    bomb = with_billion_laughs(good, tmp_path / "laughs.xlsx", sheet_part(good, "Axes"))
    with open(bomb, "rb") as fh, pytest.raises(ValueError) as raw:  # openpyxl wraps the parser's refusal
        openpyxl.load_workbook(fh, read_only=True)
    assert isinstance(raw.value.__cause__ or raw.value.__context__, defusedxml.EntitiesForbidden)
    monkeypatch.setattr(safety, "_scan_for_dtd", lambda *a, **k: None)
    problem = _problem(bomb)
    assert problem.place == "laughs.xlsx" and "EntitiesForbidden" in problem.found


def test_zip_bomb_ratio(good, tmp_path):
    bomb = rewrite_zip(good, tmp_path / "bomb.xlsx", lambda n, d: d, extra={"xl/media/zeros.bin": bytes(8 << 20)})
    problem = _problem(bomb)
    assert problem.place == "bomb.xlsx" and "zip bomb" in problem.message


def test_total_uncompressed_and_entry_count_limits(good):
    limits = safety.ArchiveLimits(max_total_uncompressed=4096)
    assert "uncompressed" in _problem(good, limits=limits).found
    limits = safety.ArchiveLimits(max_entries=3)
    assert "zip entries" in _problem(good, limits=limits).found


def test_sheet_extent_limit(good):
    with pytest.raises(InputError) as exc:
        read_workbook(good, limits=safety.ArchiveLimits(max_rows=2))
    by_place = {p.place: p for p in exc.value.problems}
    assert "too large" in by_place["Project!A3"].message and "Motion!A3" in by_place


def test_not_a_zip(tmp_path):
    path = tmp_path / "text.xlsx"
    path.write_text("Key,Value\nname,x\n")
    problem = _problem(path)
    assert problem.place == "text.xlsx" and "not a zip" in problem.found


def test_legacy_xls_or_encrypted(tmp_path):
    path = tmp_path / "old.xlsx"
    path.write_bytes(b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1" + bytes(512))
    assert "OLE" in _problem(path).found


def test_zip_that_is_not_a_workbook(tmp_path):
    path = tmp_path / "other.xlsx"
    path.write_bytes(zip_bytes({"hello.txt": b"hi"}))
    assert _problem(path).message == "not an xlsx workbook"


def test_truncated_and_damaged(good, tmp_path):
    data = good.read_bytes()
    cut = tmp_path / "cut.xlsx"
    cut.write_bytes(data[: len(data) // 2])
    assert _problem(cut).place == "cut.xlsx"
    broken = rewrite_zip(
        good,
        tmp_path / "broken.xlsx",
        lambda n, d: d.replace(b"</sheetData>", b"<sheetData>") if n.endswith("sheet2.xml") else d,
    )
    problem = _problem(broken)
    assert problem.place == "Axes" and problem.message == "not a readable xlsx workbook"


def test_wrong_suffix_and_missing_file(tmp_path, good):
    csv = tmp_path / "book.csv"
    csv.write_bytes(good.read_bytes())
    assert _problem(csv).place == "book.csv"
    assert _problem(tmp_path / "absent.xlsx").found == "no such file"


def test_xlsm_macros_ignored(good, tmp_path):
    def edit(name, data):
        if name == "[Content_Types].xml":
            return data.replace(
                b"application/vnd.openxmlformats-officedocument.spreadsheetml.sheet.main+xml",
                b"application/vnd.ms-excel.sheet.macroEnabled.main+xml",
            ).replace(
                b"</Types>", b'<Default Extension="bin" ContentType="application/vnd.ms-office.vbaProject"/></Types>'
            )
        return data

    xlsm = rewrite_zip(good, tmp_path / "macro.xlsm", edit, extra={"xl/vbaProject.bin": b"\xd0\xcf\x11\xe0 not vba"})
    ps = read_workbook(xlsm)
    assert ps.name == "Minimal"
    assert any("macros" in w for w in ps.warnings)


def test_external_urls_are_text(tmp_path):
    sheets = minimal_sheets()
    sheets["Axes"][1][3] = "see https://example.com/spec.pdf and \\\\server\\share\\x.xlsx"
    ps = read_workbook(write_book(tmp_path / "links.xlsx", sheets))
    assert ps.axes[0].notes.startswith("see https://example.com")


def test_stored_zip_of_large_sheet_is_not_a_bomb(good, tmp_path):
    stored = rewrite_zip(good, tmp_path / "stored.xlsx", lambda n, d: d, compression=zipfile.ZIP_STORED)
    assert read_workbook(stored).name == "Minimal"


@pytest.mark.parametrize("unit", ["9^9^9", "m**(9**9)", "((9^99)^99)^99", "kg^99999999", "x" * 200])
def test_hostile_unit_texts_are_refused_quickly(tmp_path, unit):
    """pint evaluates arithmetic in unit strings: 9^9^9 would never return."""
    sheets = minimal_sheets()
    sheets["Transmission"][1][5] = unit
    with pytest.raises(InputError) as exc:
        read_workbook(write_book(tmp_path / "unit.xlsx", sheets))
    assert [p.place for p in exc.value.problems] == ["Transmission!F2"]


def test_hostile_unit_in_a_sheet_catalog_header(tmp_path):
    sheets = minimal_sheets()
    sheets["Project"][3] = ["motor_catalog", "sheet", None]
    sheets["Motors"] = [["Name", "M_n [9^9^9]", "n_n [rpm]", "J_m [kg cm^2]"], ["M", 1.0, 3000, 1.0]]
    with pytest.raises(InputError) as exc:
        read_workbook(write_book(tmp_path / "unit.xlsx", sheets))
    assert [p.place for p in exc.value.problems] == ["Motors!B1"]


def test_unknown_sheets_are_never_parsed(tmp_path, monkeypatch):
    sheets = minimal_sheets()
    sheets["Scratch"] = [["x"]] + [[i] for i in range(2000)]
    path = write_book(tmp_path / "scratch.xlsx", sheets)
    scanned: list[str] = []
    real = safety.scan_sheet
    monkeypatch.setattr(
        safety, "scan_sheet", lambda zf, part, limits=None: scanned.append(part) or real(zf, part, limits)
    )
    ps = read_workbook(path)
    assert sheet_part(path, "Scratch") not in scanned and len(scanned) == 4
    assert any("Scratch" in w for w in ps.warnings)


def test_sheet_scan_is_defused_on_its_own(good, tmp_path):
    bomb = with_billion_laughs(good, tmp_path / "laughs.xlsx", sheet_part(good, "Axes"))
    with zipfile.ZipFile(bomb) as zf, pytest.raises(defusedxml.DefusedXmlException):
        safety.scan_sheet(zf, sheet_part(good, "Axes"))
