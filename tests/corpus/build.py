"""Build intake workbooks cell by cell (openpyxl) and tamper with their zip parts.

``write_book(path, sheets)`` writes ``{sheet: [row, ...]}`` (row 1 = header). A cell value
``Formula("=A1*2")`` is a formula saved WITHOUT a cached value (as openpyxl writes it);
``ErrorValue("#DIV/0!")`` is a cell holding an Excel error value; any other string is
written as text, even when it starts with ``=``.
"""

from __future__ import annotations

import io
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from openpyxl import Workbook


@dataclass(frozen=True)
class Formula:
    text: str


@dataclass(frozen=True)
class ErrorValue:
    text: str


Sheets = dict[str, list[list[object]]]


def minimal_sheets() -> Sheets:
    """A valid one-axis workbook: 90 deg cycloidal index + dwell driving a pure inertia."""
    return {
        "Project": [
            ["Key", "Value", "Unit"],
            ["name", "Minimal", None],
            ["objective", "rms_torque", None],
            ["motor_catalog", "thesis-elau-sh", None],
            ["gearbox_catalog", "thesis-bnr-8g", None],
            ["inverter_catalog", "thesis-bnr-8bvi", None],
        ],
        "Axes": [["Axis", "Cycle time [s]", "Motion of", "Notes"], ["a1", 0.2, "end_effector", "note"]],
        "Motion": [
            ["Axis", "Law", "Duration [ms]", "Stroke", "Unit"],
            ["a1", "cycloidal", 100, 90, "deg"],
            ["a1", "dwell", 100, 0, "deg"],
        ],
        "Transmission": [
            ["Axis", "Block", "Type", "Parameter", "Value", "Unit"],
            ["a1", 1, "inertia", "J", 200, "kg cm^2"],
        ],
    }


def write_book(path: Path, sheets: Sheets) -> Path:
    """Write ``sheets`` with openpyxl (see module docstring for cell markers)."""
    wb = Workbook()
    wb.remove(wb.active)
    for name, rows in sheets.items():
        ws = wb.create_sheet(name)
        for r, row in enumerate(rows, start=1):
            for c, value in enumerate(row, start=1):
                if value is None:
                    continue
                cell = ws.cell(row=r, column=c)
                if isinstance(value, Formula):
                    cell.value = value.text
                elif isinstance(value, ErrorValue):
                    cell.value = value.text
                    cell.data_type = "e"
                else:
                    cell.value = value
                    if isinstance(value, str) and value.startswith("="):
                        cell.data_type = "s"
    wb.save(path)
    return path


def rewrite_zip(
    src: Path,
    dst: Path,
    edit: Callable[[str, bytes], bytes | None],
    extra: dict[str, bytes] | None = None,
    compression: int = zipfile.ZIP_DEFLATED,
) -> Path:
    """Copy an xlsx, passing each part through ``edit(name, data)`` (None drops it), adding ``extra``."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", compression=compression) as zout:
        for info in zin.infolist():
            data = edit(info.filename, zin.read(info))
            if data is not None:
                zout.writestr(info.filename, data)
        for name, data in (extra or {}).items():
            zout.writestr(name, data)
    return dst


def sheet_part(path: Path, title: str) -> str:
    """The zip entry of sheet ``title`` (openpyxl writes sheets in order as sheetN.xml)."""
    from openpyxl import load_workbook

    wb = load_workbook(path, read_only=True)
    try:
        return f"xl/worksheets/sheet{wb.sheetnames.index(title) + 1}.xml"
    finally:
        wb.close()


BILLION_LAUGHS = (
    b'<?xml version="1.0" encoding="UTF-8" standalone="yes"?>\n'
    b'<!DOCTYPE lolz [\n <!ENTITY lol "lol">\n'
    + b"".join(
        f' <!ENTITY lol{i} "{("&lol" + (str(i - 1) if i > 1 else "") + ";") * 10}">\n'.encode() for i in range(1, 10)
    )
    + b"]>\n"
)


def with_billion_laughs(src: Path, dst: Path, part: str) -> Path:
    """Prefix a sheet part with a billion-laughs DTD and use the entity in a cell."""

    def edit(name: str, data: bytes) -> bytes:
        if name != part:
            return data
        body = data.split(b"?>", 1)[1] if data.startswith(b"<?xml") else data
        body = body.replace(
            b"<sheetData>", b'<sheetData><row r="99"><c r="A99" t="inlineStr"><is><t>&lol9;</t></is></c></row>', 1
        )
        return BILLION_LAUGHS + body.lstrip()

    return rewrite_zip(src, dst, edit)


def zip_bytes(entries: dict[str, bytes]) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, data in entries.items():
            zf.writestr(name, data)
    return buf.getvalue()
