"""End to end, the long runs apart from test_end_to_end.py (so that pytest-xdist's ``--dist loadfile``
puts them on the other worker): every results workbook printed through LibreOffice headless (issue 11) and
``servosize demo`` (issue 6). Helpers and the example fixture are test_end_to_end's (the examples run once per
pytest run: the first worker to need them runs them, the other reads the same outputs, tests/shared_runs.py).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from openpyxl import load_workbook

from servosize.workbook.print_setup import FIT_PAGES_TALL
from test_end_to_end import (  # noqa: F401  (example, example_runs: fixtures used by name)
    EXAMPLE_NAMES,
    SUFFIXES,
    _by_example,
    _cli,
    _no_traceback,
    _tool,
    example,
    example_runs,
)


@pytest.mark.slow
def test_demo_writes_every_example(tmp_path):
    """``servosize demo --out DIR``: the template and the three files of every bundled example, exit 0."""
    out = tmp_path / "demo"
    run = _cli("demo", "--out", out, out_dir=out, tmp_dir=tmp_path / "tmp")
    assert run.returncode == 0, run.stderr[-3000:]
    _no_traceback(run)
    expected = {"intake-template.xlsx"} | {f"{n}{s}" for n in EXAMPLE_NAMES for s in SUFFIXES}
    assert {p.name for p in out.iterdir()} == expected
    for name in EXAMPLE_NAMES:
        doc = json.loads((out / f"{name}.results.json").read_text(encoding="utf-8"))
        assert all(a["status"] == "ok" for a in doc["axes"]), name


# --------------------------------------------------------------------------- printing (issue 11)
@pytest.fixture(scope="module")
def printed_pdfs(example_runs, tmp_path_factory) -> dict[str, Path]:  # noqa: F811 (the fixture)
    """Every example's results workbook printed to PDF by ONE headless LibreOffice process (fresh profile):
    each file is opened, printed and closed on its own, as a process per file would; the start-up is paid
    once. Keyed by the workbook's file name."""
    from corpus.libreoffice import convert_many_with_libreoffice

    sources = [r.paths["xlsx"] for r in example_runs.values() if r.paths["xlsx"].is_file()]
    return convert_many_with_libreoffice(sources, tmp_path_factory.mktemp("lo-pdf"), fmt="pdf", timeout=1200)


@pytest.mark.realclient
@pytest.mark.timeout(1500)  # the first test's set-up prints all six workbooks (a hang guard, not a duration check)
@_by_example
def test_results_workbook_prints_through_libreoffice(example, printed_pdfs):  # noqa: F811 (the fixture)
    """Every results workbook opens in LibreOffice headless and converts to PDF; each sheet prints
    one page wide with its header row repeated; the Summary fits its page(s), nothing clipped."""
    xlsx = example.paths["xlsx"]
    wb = load_workbook(xlsx)
    for ws in wb.worksheets:  # page setup read back with openpyxl
        # fitToWidth absent (None) is the schema default 1 (ECMA-376 Part 1, 18.3.1.63), as XlsxWriter writes it
        assert ws.page_setup.fitToWidth in (None, 1) and ws.sheet_properties.pageSetUpPr.fitToPage, ws.title
        assert ws.page_setup.fitToHeight == FIT_PAGES_TALL, ws.title  # as many pages tall as the rows need
        assert ws.page_setup.paperSize == 9, ws.title  # A4
        assert ws.print_title_rows, ws.title
    summary = wb["Summary"]
    assert summary.print_title_rows == "$6:$6" and summary.page_setup.orientation == "landscape"
    assert summary.freeze_panes == "B7"
    header = [c.value for c in summary[6]]
    for col, text in enumerate(header, start=1):  # headers not clipped: wrapped into a taller row
        width = summary.column_dimensions[chr(64 + col)].width
        if len(text) > width:
            assert summary.cell(row=6, column=col).alignment.wrap_text, text
            assert summary.row_dimensions[6].height >= 2 * 13, text
    # number formats fit the units; margins in percent show their unit
    sweep = wb["Sweep"]
    heads = [c.value for c in sweep[1]]
    second = list(sweep[2])
    assert second[heads.index("M_rms [N m]")].number_format == "0.000"
    assert second[heads.index("omega_m_max [rpm]")].number_format == "0"
    for k, h in enumerate(heads):
        if h.endswith("margin [%]") and second[k].value is not None:
            assert second[k].number_format == '0.0" %"', h

    pdf = printed_pdfs[xlsx.name]
    pages = _tool("pdftotext", "-layout", "-enc", "UTF-8", str(pdf), "-").stdout.split("\f")
    pages = [p for p in pages if p.strip()]
    assert pages, "LibreOffice wrote an empty PDF"

    def sheet_of(page: str) -> str:  # the footer: sheet name ... Page n of N
        footer = [ln for ln in page.splitlines() if re.search(r"Page \d+ of \d+\s*$", ln)]
        assert footer, page[-300:]
        return footer[-1].split()[0]

    by_sheet: dict[str, list[str]] = {}
    for page in pages:
        by_sheet.setdefault(sheet_of(page), []).append(page)
    assert set(by_sheet) == set(wb.sheetnames)
    first = " ".join(by_sheet["Summary"][0].split())
    assert "Axis" in first and "Warnings" in first  # the whole table width on the first page
    assert len(by_sheet["Summary"]) <= 3
    for axis in example.doc["axes"]:
        assert axis["best"]["motor"] in first
    for name, sheet_pages in by_sheet.items():  # long sheets: the header row on every page
        if name.startswith("Profiles_") and len(sheet_pages) > 1:
            for page in sheet_pages:
                assert "t [s]" in page, name
