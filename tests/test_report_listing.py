"""The report's long tables as compact listings (issue 16, ``servosize.report.sections.listing``).

Same cells as the table they replace, one monospaced line per row; the usual table when a cell
would misalign the columns. Checked on the view model, the HTML and the PDF's text (poppler's
``pdftotext``), and against the font: every character the listing accepts is one DejaVu Sans
Mono cell wide (fontTools on the installed font).
"""

from __future__ import annotations

import html as html_lib
import re
import shutil
import subprocess
import unicodedata
from pathlib import Path

import pytest

from outcome_fixtures import make_axis, make_outcome
from servosize.report import render, sections
from servosize.report.render import DISCRETE_KEYS, build_html, fmt, render_report
from servosize.report.sections import LISTING_PT, LISTING_WIDTH_PT, MONO_EM, listing


def _columns(line: str, widths: list[int]) -> list[str]:
    out, pos = [], 0
    for w in widths:
        out.append(line[pos : pos + w].strip())
        pos += w + 2
    return out


def test_listing_aligns_columns_and_keeps_every_cell() -> None:
    headers = ["Motor", "Feasible", "beta_min [-]", "M_rms [N m]"]
    rows = [
        ["SH-0558", "yes", "9.103", "1.048"],
        ["SH-20520900 *", "no", "\u2013", "39.47"],
        ["X", "yes", "0.1518", "-2"],
    ]
    lst = listing(headers, rows, numeric=[False, False, True, True])
    assert lst is not None
    widths = [13, 8, 8, 5]  # widest of name, unit and cells per column
    name, unit = lst["head"]
    assert _columns(name, widths) == ["Motor", "Feasible", "beta_min", "M_rms"]
    assert _columns(unit, widths) == ["", "", "[-]", "[N m]"]
    assert [_columns(r["text"], widths) for r in lst["rows"]] == rows
    texts = [r["text"] for r in lst["rows"]]
    assert texts[0].startswith("SH-0558      ") and texts[2].endswith("    -2")  # text left, numbers right
    assert len({len(t) for t in texts}) == 1  # equal length: the last column is right-aligned
    assert [r["css"] for r in lst["rows"]] == ["even", "odd", "even"]
    # font: the largest size (at most 7 pt) at which the widest line fits the line width
    chars = sum(widths) + 2 * 3
    assert float(lst["font_pt"]) == LISTING_PT[1]
    assert float(lst["width_pt"]) == pytest.approx(chars * 7.0 * MONO_EM + 2 / 25.4 * 72 + 1, abs=0.06)


def test_wide_listings_shrink_then_fall_back_to_the_table() -> None:
    wide = ["n [-]"] * 13
    row = ["1.234e+05"] * 13
    lst = listing(wide, [row], numeric=[True] * 13)
    chars = 13 * 9 + 2 * 12
    size = float(lst["font_pt"])
    assert LISTING_PT[0] <= size < LISTING_PT[1]
    assert chars * size * MONO_EM <= LISTING_WIDTH_PT < chars * (size + 0.1) * MONO_EM
    assert listing(["n [-]"] * 25, [["1.234e+05"] * 25], numeric=[True] * 25) is None  # below 5.5 pt
    with pytest.raises(ValueError, match="one cell per header"):
        listing(["a", "b"], [["1"]], numeric=[True, True])


@pytest.mark.parametrize(
    "name",
    ["\u0645\u062d\u0631\u0643-7", "AM\u202e8031", "\u96fb\u52d5\u6a5f-1", "Mo\u0308tor", "tab\there", "\u0394\u2248x"],
    ids=["arabic", "bidi-override", "cjk", "combining", "control", "approx-sign"],
)
def test_cells_that_would_misalign_give_the_table(name: str) -> None:
    assert listing(["Motor", "v [-]"], [[name, "1"]], numeric=[False, True]) is None
    assert listing(["Motor", "v [-]"], [["M\u00fcller \u0394\u03c9 \u00b1 \u2264", "1"]], numeric=[False, True])


def _mono_font(style: str) -> Path | None:
    """The DejaVu Sans Mono file fontconfig gives for ``style`` (the listings' rows and bold headers)."""
    fc = shutil.which("fc-match")
    if fc:
        out = subprocess.run([fc, "-f", "%{file}", f"{sections.LISTING_FONT}:{style}"], capture_output=True, text=True)
        if "DejaVuSansMono" in out.stdout and Path(out.stdout).is_file():
            return Path(out.stdout)
    suffix = "-Bold" if style == "bold" else ""
    path = Path(f"/usr/share/fonts/truetype/dejavu/DejaVuSansMono{suffix}.ttf")
    return path if path.is_file() else None


@pytest.mark.parametrize("style", ["regular", "bold"])
def test_every_accepted_character_is_one_mono_cell(style: str) -> None:
    fonttools = pytest.importorskip("fontTools.ttLib")
    path = _mono_font(style)
    if path is None:
        pytest.skip("DejaVu Sans Mono is not installed")
    font = fonttools.TTFont(str(path))
    cmap, hmtx, em = font.getBestCmap(), font["hmtx"], font["head"].unitsPerEm
    accepted = [chr(c) for c in range(0x20, 0x3000) if sections._mono_safe(chr(c))]
    assert len(accepted) > 350  # ASCII, Latin-1, Latin Extended-A, Greek, a few signs
    for ch in accepted:
        assert ord(ch) in cmap, f"U+{ord(ch):04X} {unicodedata.name(ch, '?')} is not in {path.name}"
        assert hmtx[cmap[ord(ch)]][0] / em == MONO_EM, f"U+{ord(ch):04X} is not one cell wide in {path.name}"


def _discrete_axis():
    return make_axis("feed", motors=[f"AM80{k:02d}-W{k}" for k in range(1, 9)])


def _cells(d: dict) -> list[str]:
    cells = [d["motor"] + (" *" if d.get("skipped") else ""), "yes" if d["feasible"] else "no"]
    return cells + [fmt(d.get(k)) for k in DISCRETE_KEYS[2:]]


def test_discrete_table_is_a_listing_with_the_same_cells() -> None:
    outcome = make_outcome(axes=[_discrete_axis()])
    html, _ = build_html(outcome)
    start = html.index("Discrete selection (ideal gearbox")
    block = html[start : html.index("Ranking of candidates", start)]
    assert '<table class="listing"' in block and '<table class="data small">' not in block
    rows = [html_lib.unescape(r) for r in re.findall(r'<tr class="(?:even|odd)[^"]*"><td>(.*?)</td></tr>', block)]
    assert [r.split() for r in rows] == [" ".join(_cells(d)).split() for d in outcome.axes[0].json["discrete"]]
    # the motors whose analyses were skipped keep their footnote
    assert "* Analyses skipped for lack of datasheet data:" in block


def test_a_name_the_listing_cannot_align_keeps_the_table() -> None:
    axis = make_axis("feed", motors=["\u0414\u0432\u0438\u0433-1", *(f"AM80{k:02d}-W{k}" for k in range(2, 9))])
    html, _ = build_html(make_outcome(axes=[axis]))
    start = html.index("Discrete selection (ideal gearbox")
    block = html[start : html.index("Ranking of candidates", start)]
    assert '<table class="listing"' not in block and '<table class="data small">' in block
    assert "\u0414\u0432\u0438\u0433-1" in block


@pytest.mark.realclient
@pytest.mark.timeout(300)
def test_listing_text_in_the_pdf(tmp_path: Path) -> None:
    exe = shutil.which("pdftotext")
    assert exe, "pdftotext (poppler-utils) is required for realclient tests"
    outcome = make_outcome(axes=[_discrete_axis()])
    pdf = tmp_path / "l.report.pdf"
    render_report(outcome, pdf)
    text = subprocess.run([exe, "-layout", str(pdf), "-"], capture_output=True, text=True, check=True).stdout
    lines = [" ".join(ln.split()) for ln in text.splitlines()]
    for d in outcome.axes[0].json["discrete"]:
        assert " ".join(_cells(d)) in lines, d["motor"]  # one line per motor, every cell, in column order


_PARAMS = [
    ("J_m_kg_m2", "exp_polynomial"),
    ("M_n_nm", "exp_polynomial"),
    ("omega_max_rad_s", "exp_polynomial"),
    ("k_t1", "exp_polynomial"),
    ("k_t2", "polynomial"),
    ("k_f1", "exp_polynomial"),
    ("k_f2", "polynomial"),
]


def _residuals(motors: int = 17) -> list[dict]:
    rows = []
    for k in range(motors):
        for j, (par, fam) in enumerate(_PARAMS):
            rel = None if par == "k_f2" else ((-1) ** (k + j)) * (0.0123 * (k + 1) * (j + 1))
            rows.append({"parameter": par, "family": fam, "name": f"SH-{k:02d}0530", "relative_residual": rel})
    for k in range(10):  # gearboxes over beta
        rows.append(
            {
                "parameter": "J_r_kg_m2",
                "family": "exp_polynomial",
                "name": f"8GA50-{k} (flip)",
                "relative_residual": -0.01 * k,
            }
        )
        rows.append({"parameter": "eta", "family": "polynomial", "name": f"8GA50-{k} (flip)", "relative_residual": 0.0})
    return rows


def test_the_thesis_residual_table_fits_the_page_as_a_listing() -> None:
    # The seven fitted motor parameters of the thesis catalog with their families: as a bordered table this
    # overflowed the page and the last columns (k_f1, k_f2) were cut off; the listing fits.
    tables = render._residual_tables(_residuals())
    motors = tables[0]
    lst = motors["listing"]
    assert lst is not None and float(lst["font_pt"]) >= LISTING_PT[0]
    assert float(lst["width_pt"]) <= LISTING_WIDTH_PT + 2 / 25.4 * 72 + 0.06 < 178 / 25.4 * 72  # A4 less margins
    assert lst["head"][0].split() == ["Entry", *(p for p, _ in _PARAMS)]
    assert lst["head"][1].split() == [f"[{f}]" for _, f in _PARAMS]
    assert [r["text"].split() for r in lst["rows"]] == [[r["name"], *r["cells"]] for r in motors["rows"]]


@pytest.mark.realclient
@pytest.mark.timeout(300)
def test_every_residual_is_in_the_pdf(tmp_path: Path) -> None:
    exe = shutil.which("pdftotext")
    assert exe, "pdftotext (poppler-utils) is required for realclient tests"
    axis = _discrete_axis()
    axis.json["continuous"]["fit_residuals"] = _residuals()
    axis.json["continuous"]["continuous_fit"] = "least_squares"
    pdf = tmp_path / "r.report.pdf"
    render_report(make_outcome(axes=[axis]), pdf)
    text = subprocess.run([exe, "-layout", str(pdf), "-"], capture_output=True, text=True, check=True).stdout
    lines = {" ".join(ln.split()) for ln in text.splitlines()}
    for t in render._residual_tables(_residuals()):
        for r in t["rows"]:
            assert " ".join([r["name"], *r["cells"]]) in lines, r["name"]  # every column, none cut off
