"""Read and validate an intake workbook into a ``spec.ProjectSpec`` (frozen, SI).

The contract is ``shared/spec/intake-workbook.md``; what this reader accepts beyond it is
listed in ``docs/intake.md``. Every problem of a workbook is collected with its place and
raised at once as ``errors.InputError``; a user's mistake is never a traceback.

Hostile files are refused before openpyxl parses any XML (``safety.inspect_archive``);
openpyxl then reads in read-only, data-only mode (formulas give their cached values),
with macros and external links not loaded, one sheet at a time and only the sheets the
format uses.
"""

from __future__ import annotations

import math
import os
import warnings
import zipfile
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np

from servosize import spec
from servosize.errors import InputError, Problem
from servosize.workbook import catalog_refs, safety, schema
from servosize.workbook.sheets import BadValue, Grid, Table, column_key, describe, is_blank
from servosize.workbook.transmission import Chain, read_transmission
from servosize.workbook.validate import Collector

__all__ = ["ACCEPTED_SUFFIXES", "KNOWN_SHEETS", "read_workbook"]

ACCEPTED_SUFFIXES = (".xlsx", ".xlsm", ".xltx", ".xltm")
KNOWN_SHEETS = schema.KNOWN_SHEETS
IGNORED_SHEETS = ("README", "Instructions")  # the template's own sheets: silently ignored
DURATION_RTOL = 1e-6  # durations must add up to the cycle time within this relative tolerance


def read_workbook(path: str | os.PathLike[str], *, limits: safety.ArchiveLimits | None = None) -> spec.ProjectSpec:
    """Read an intake workbook.

    Parameters
    ----------
    path : str or path-like
        An ``.xlsx`` (or ``.xlsm``: macros are ignored, never loaded or run).
    limits : safety.ArchiveLimits, optional
        Bounds on the archive and on the sheets; the defaults suit any real workbook.

    Returns
    -------
    spec.ProjectSpec
        The validated project in SI; ``warnings`` lists unknown sheets and columns,
        ignored macros and ignored catalog sheets.

    Raises
    ------
    InputError
        With every problem of the workbook, each with its place (``"Motion!C4"``, a
        sheet, or the file's name for a file that is not a readable workbook).
    """
    safety.require_defusedxml()
    p = Path(path)
    place = p.name or str(p)
    if not p.is_file():
        raise InputError([Problem(place, "no such file", "an existing .xlsx workbook", str(p))])
    if p.suffix.lower() not in ACCEPTED_SUFFIXES:
        raise InputError(
            [
                Problem(
                    place, f"a {p.suffix or 'suffix-less'} file", "an .xlsx or .xlsm workbook", "not an xlsx workbook"
                )
            ]
        )
    limits = limits or safety.ArchiveLimits()
    size = p.stat().st_size
    if size > limits.max_file_bytes:
        raise InputError([Problem(place, f"{size} bytes", f"at most {limits.max_file_bytes} bytes", "file too large")])
    with open(p, "rb") as fh, open(p, "rb") as scan_fh:
        info = safety.inspect_archive(fh, place, limits)
        book = _Book(fh, scan_fh, info, place, limits)
        try:
            return _Reader(book, p).read()
        finally:
            book.close()


# --------------------------------------------------------------------------- the book
class _Book:
    """The openpyxl workbook (read-only, data-only) and the sheets read so far."""

    def __init__(
        self, fh: IO[bytes], scan_fh: IO[bytes], info: safety.ArchiveInfo, place: str, limits: safety.ArchiveLimits
    ):
        import openpyxl

        self.place = place
        self.info = info
        self.limits = limits
        self.problems: list[Problem] = []
        self.used: set[str] = set()
        self._grids: dict[str, Grid | None] = {}
        self._scan_zip: zipfile.ZipFile | None = None
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                self.wb = openpyxl.load_workbook(
                    fh, read_only=True, data_only=True, keep_vba=False, keep_links=False, rich_text=False
                )
            self._scan_zip = zipfile.ZipFile(scan_fh)
        except Exception as exc:  # any failure of openpyxl on a file that passed the archive checks
            raise _unreadable(place, exc) from None
        self.by_lower: dict[str, list[str]] = {}
        for title in self.wb.sheetnames:
            self.by_lower.setdefault(title.lower(), []).append(title)

    def close(self) -> None:
        try:
            self.wb.close()
        finally:
            if self._scan_zip is not None:
                self._scan_zip.close()

    def title(self, name: str) -> str | None:
        titles = self.by_lower.get(name.strip().lower(), [])
        return titles[0] if titles else None

    def grid(self, name: str) -> Grid | None:
        """The sheet ``name`` (case-insensitive) as a grid, or None if there is none."""
        title = self.title(name)
        if title is None:
            return None
        self.used.add(title)
        if title not in self._grids:
            self._grids[title] = self._load(title)
        return self._grids[title]

    def _load(self, title: str) -> Grid | None:
        if len(self.by_lower[title.lower()]) > 1:
            self.problems.append(Problem(title, "two sheets with this name (case ignored)", "one sheet per name"))
            return None
        part = self.info.sheet_parts.get(title, "")
        if not part:
            self.problems.append(Problem(title, "a chart sheet or a sheet without cells", "a worksheet"))
            return None
        try:
            assert self._scan_zip is not None
            scan = safety.scan_sheet(self._scan_zip, part, self.limits)
            if scan.beyond is not None:
                from openpyxl.utils import get_column_letter

                r, col = scan.beyond
                self.problems.append(
                    Problem(
                        f"{title}!{get_column_letter(min(col, 16384))}{r}",
                        f"content in row {r}, column {col}",
                        f"at most {self.limits.max_rows} rows and {self.limits.max_cols} columns",
                        "sheet too large for an intake workbook",
                    )
                )
                return None
            grid = Grid(title=title)
            if scan.max_row == 0:
                return grid
            ws = self.wb[title]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                for r, row in enumerate(ws.iter_rows(min_row=1, max_row=scan.max_row, max_col=scan.max_col), start=1):
                    values: list[object] = []
                    for col, cell in enumerate(row, start=1):
                        values.append(self._cell(cell, r, col, scan))
                    while values and values[-1] is None:
                        values.pop()
                    grid.rows.append(tuple(values))
            return grid
        except InputError as exc:
            self.problems.extend(exc.problems)
            return None
        except Exception as exc:  # a damaged sheet part
            self.problems.append(_unreadable(title, exc).problems[0])
            return None

    @staticmethod
    def _cell(cell: Any, r: int, col: int, scan: safety.SheetScan) -> object:
        value = getattr(cell, "value", None)
        if getattr(cell, "data_type", None) == "e":
            return BadValue(f"the error value {str(value)[:20]}")
        if (r, col) in scan.missing_cache:
            formula = scan.missing_cache[(r, col)]
            return BadValue(f"a formula ={formula[:60]} saved without a cached value (recalculate and save it)")
        if isinstance(value, str):
            value = value.strip()
            return value or None
        return value

    def unknown_sheets(self) -> list[str]:
        known = {s.lower() for s in (*KNOWN_SHEETS, *IGNORED_SHEETS)}
        return [t for t in self.wb.sheetnames if t not in self.used and t.lower() not in known]


def _unreadable(place: str, exc: BaseException) -> InputError:
    from defusedxml import DefusedXmlException

    seen: BaseException | None = exc
    while seen is not None:  # openpyxl wraps parser errors in ValueError
        if isinstance(seen, DefusedXmlException):
            return InputError(
                [
                    Problem(
                        place,
                        f"an XML part declaring a DTD or entities ({type(seen).__name__})",
                        "XML without DTDs or entity declarations",
                        "refused by defusedxml: entity expansion attack or external entities",
                    )
                ]
            )
        seen = seen.__cause__ or seen.__context__
    kind = type(exc).__name__
    return InputError(
        [
            Problem(
                place,
                f"{kind}: {str(exc)[:160]}" if str(exc) else kind,
                "a readable xlsx workbook",
                "not a readable xlsx workbook",
            )
        ]
    )


# --------------------------------------------------------------------------- drafts
@dataclass
class _Axis:
    name: str
    row: int
    cycle_time_s: float | None
    motion_of: str
    notes: str
    cycle_place: str = ""


@dataclass
class _Motion:
    segments: list[spec.Segment]
    coordinate: spec.Coordinate | None
    unit_place: str
    first_place: str


@dataclass
class _Points:
    points: spec.MotionPoints
    coordinate: spec.Coordinate
    place: str


class _Reader:
    """Validates sheet after sheet, collecting every problem."""

    def __init__(self, book: _Book, path: Path):
        self.book = book
        self.base_dir = path.parent
        self.c = Collector()
        self.warnings: list[str] = list(book.info.warnings)
        self.axes: list[_Axis] = []
        self.axes_with_motion_rows: set[str] = set()
        self.broken: set[str] = set()  # format sheets present but unreadable (problems already reported)

    # ----------------------------------------------------------- helpers
    def table(
        self, name: str, *, required: bool, columns: Iterable[tuple[str, str]], optional: Iterable[str] = ()
    ) -> Table | None:
        """Sheet ``name`` as a table, checking its required columns (name, display header)."""
        grid = self.book.grid(name)
        if grid is None:
            if self.book.title(name) is not None:
                self.broken.add(name)  # exists but could not be read: already reported
            elif required:
                self.c.add(name, f"no sheet named {name}", f"a sheet {name}", "required sheet missing")
            return None
        table = Table(grid)
        for col in table.duplicates:
            self.c.add(grid.place(1, col.index), describe(col.header), "each column once", "duplicate column")
        known = set()
        missing = False
        for key, header in columns:
            known.add(column_key(key))
            if table.column(key) is None and (grid.rows or required):
                self.c.add(table.header_place(), f"no column {key!r}", f"a header {header!r}", f"sheet {grid.title}")
                missing = True
        known.update(column_key(k) for k in optional)
        for col in table.columns.values():
            if col.key not in known:
                self.warnings.append(
                    f"{grid.place(1, col.index)}: column {col.header!r} is not part of the format; ignored"
                )
        for idx in table.unnamed:
            self.warnings.append(f"{grid.place(1, idx)}: a column without a header; its values are ignored")
        if missing:  # its rows cannot be read: the header problems say why
            self.broken.add(name)
            return None
        return table

    def col_factor(self, table: Table, key: str, dimension: str) -> float | None:
        col = table.column(key)
        if col is None:
            return None
        return self.c.factor(col.unit, dimension, table.header_place(key), what=f"column {col.name!r}")

    def no_unit(self, table: Table, key: str) -> None:
        col = table.column(key)
        if col is not None and col.unit is not None:
            self.c.add(
                table.header_place(key), describe(col.header), f"{col.name} without a unit", "this column has no unit"
            )

    def axis_of(self, table: Table, row: int) -> str | None:
        """The axis a row of ``table`` belongs to (the only axis when the Axis cell is blank)."""
        value = table.value(row, "axis")
        place = table.place(row, "axis")
        names = [a.name for a in self.axes]
        if isinstance(value, BadValue):
            self.c.bad(value, place, "an axis id")
            return None
        if is_blank(value):
            if len(names) == 1:
                return names[0]
            if names:
                self.c.add(place, "a blank cell", "one of " + ", ".join(names), "the workbook has several axes")
            return None
        name = self.c.text(value, place, what="axis id")
        if name is None:
            return None
        if names and name not in names:
            self.c.add(place, describe(value), "one of " + ", ".join(names) + " (sheet Axes)", "unknown axis")
            return None
        return name if names else None

    # ----------------------------------------------------------- sheets
    def read(self) -> spec.ProjectSpec:
        name, settings, refs = self.project()
        self.read_axes()
        motions = self.motion()
        points = self.motion_points()
        chains = self.transmission()
        loads = self.load(chains)
        load_points = self.load_points(chains)
        catalogs = self.catalogs(refs)
        axes = self.assemble(motions, points, chains, loads, load_points)
        self.c.extend(self.book.problems)
        for title in self.book.unknown_sheets():
            self.warnings.append(f"sheet {title!r} is not part of the intake format; ignored")
        self.c.raise_if_any()
        assert name is not None and settings is not None and catalogs is not None
        return spec.ProjectSpec(
            name=name,
            settings=settings,
            axes=tuple(axes),
            catalogs=catalogs,
            warnings=tuple(self.warnings),
            source=self.book.place,
        )

    def project(self) -> tuple[str | None, spec.Settings | None, dict[str, tuple[str | None, str]]]:
        c = self.c
        refs: dict[str, tuple[str | None, str]] = {}
        table = self.table("Project", required=True, columns=(("key", "Key"), ("value", "Value")), optional=("unit",))
        defaults = spec.Settings()
        if table is None:
            return None, None, refs
        seen: dict[str, int] = {}
        kw: dict[str, Any] = {}
        name: str | None = None
        ok = True
        for r in table.rows:
            key_cell = table.value(r, "key")
            kplace = table.place(r, "key")
            key = c.option(key_cell, kplace, what="Project key", choices=schema.PROJECT_KEYS)
            if key is None:
                ok = False
                continue
            if key in seen:
                c.add(kplace, describe(key_cell), f"{key} once", f"duplicate key (row {seen[key]})")
                ok = False
                continue
            seen[key] = r
            value = table.value(r, "value")
            vplace = table.place(r, "value")
            unit = table.value(r, "unit")
            uplace = table.place(r, "unit")
            before = len(c.problems)
            if key == "name":
                name = c.text(value, vplace, what="project name")
            elif key == "objective":
                kw["objective"] = c.option(
                    value, vplace, what="objective", choices=spec.OBJECTIVES, default=defaults.objective
                )
            elif key == "efficiency_model":
                kw["efficiency_model"] = c.option(
                    value,
                    vplace,
                    what="efficiency model",
                    choices=spec.EFFICIENCY_MODELS,
                    default=defaults.efficiency_model,
                )
            elif key == "samples":
                x = c.number(
                    value,
                    vplace,
                    what="number of samples",
                    required=False,
                    expected=f"an integer from {schema.SAMPLES_MIN} to {schema.SAMPLES_MAX}",
                )
                if x is not None and (not x.is_integer() or not schema.SAMPLES_MIN <= x <= schema.SAMPLES_MAX):
                    c.add(
                        vplace,
                        describe(value),
                        f"an integer from {schema.SAMPLES_MIN} to {schema.SAMPLES_MAX}",
                        "samples per cycle",
                    )
                kw["samples"] = int(x) if x is not None else defaults.samples
            elif key == "switching_frequency":
                x = c.number(value, vplace, what="switching frequency", required=False, rule="positive")
                if x is not None:
                    f = c.factor(
                        None if is_blank(unit) else unit,
                        schema.FREQUENCY,
                        uplace,  # type: ignore[arg-type]
                        what="switching_frequency",
                    )
                    kw["switching_frequency_hz"] = x * f if f is not None else None
            elif key in ("allow_flipped_gearboxes", "continuous"):
                kw[key] = c.yes_no(value, vplace, what=key, default=getattr(defaults, key))
            elif key == "torque_margin":
                x = c.number(value, vplace, what="torque margin", required=False, rule="nonnegative")
                if x is not None:
                    u = "" if is_blank(unit) else str(unit).strip()
                    if u in ("%", "percent"):
                        x /= 100.0
                    elif u not in ("-", "1"):
                        c.add(
                            uplace,
                            "no unit" if not u else f"unit {u!r}",
                            "% (or - for a fraction)",
                            "torque_margin needs its unit",
                        )
                        x = None
                    if x is not None and x > schema.TORQUE_MARGIN_MAX:
                        c.add(vplace, describe(value), "at most 100 %", "torque margin")
                    kw["torque_margin"] = x
            elif key == "inertia_ratio_limit":
                x = c.number(value, vplace, what="inertia ratio limit", required=False, rule="positive")
                if not is_blank(unit) and str(unit).strip() not in ("-", "1"):
                    c.add(uplace, describe(unit), "no unit (a ratio J_load / J_motor)", "inertia_ratio_limit")
                kw["inertia_ratio_limit"] = x if x is not None else defaults.inertia_ratio_limit
            else:  # catalogs
                kind = {v: k for k, v in catalog_refs.KEYS.items()}[key]
                ref = c.text(value, vplace, what=key, required=False)
                refs[kind] = ("sheet" if ref is not None and ref.strip().lower() == "sheet" else ref, vplace)
            if len(c.problems) > before:
                ok = False
        if name is None and "name" not in seen:
            c.add(table.grid.title, "no row with key name", "a row 'name | <project name>'", "the project needs a name")
        if not ok:
            return name, None, refs
        kw = {k: (getattr(defaults, k) if v is None else v) for k, v in kw.items()}
        return name, spec.Settings(**{**defaults.__dict__, **kw}), refs

    def read_axes(self) -> None:
        c = self.c
        table = self.table(
            "Axes",
            required=True,
            columns=(("axis", "Axis"), ("cycle time", "Cycle time [s]")),
            optional=("motion of", "notes"),
        )
        if table is None:
            return
        factor = self.col_factor(table, "cycle time", schema.TIME)
        self.no_unit(table, "axis")
        seen: dict[str, int] = {}
        for r in table.rows:
            name = c.text(table.value(r, "axis"), table.place(r, "axis"), what="axis id")
            t = c.number(table.value(r, "cycle time"), table.place(r, "cycle time"), what="cycle time", rule="positive")
            motion_of = c.option(
                table.value(r, "motion of"),
                table.place(r, "motion of"),
                what="Motion of",
                choices=spec.MOTION_OF,
                default="end_effector",
            )
            notes_cell = table.value(r, "notes")
            notes = "" if is_blank(notes_cell) or isinstance(notes_cell, BadValue) else str(notes_cell)
            c.bad(notes_cell, table.place(r, "notes"), "text")
            if name is None:
                continue
            if name in seen:
                c.add(table.place(r, "axis"), describe(name), "a unique axis id", f"also in row {seen[name]}")
                continue
            seen[name] = r
            self.axes.append(
                _Axis(
                    name,
                    r,
                    t * factor if t is not None and factor is not None else None,
                    motion_of or "end_effector",
                    notes,
                    table.place(r, "cycle time"),
                )
            )
        if not table.rows:
            c.add(table.grid.title, "no axes", "one row per axis", "the workbook describes no axis")

    def _cycle(self, axis: str) -> float | None:
        return next((a.cycle_time_s for a in self.axes if a.name == axis), None)

    def motion(self) -> dict[str, _Motion]:
        c = self.c
        table = self.table(
            "Motion",
            required=False,
            columns=(("law", "Law"), ("duration", "Duration [s]"), ("stroke", "Stroke")),
            optional=("axis", "unit"),
        )
        out: dict[str, _Motion] = {}
        if table is None:
            return out
        dur_factor = self.col_factor(table, "duration", schema.TIME)
        stroke_col = table.column("stroke")
        default_unit = stroke_col.unit if stroke_col else None
        durations: dict[str, list[tuple[int, float | None]]] = {}
        for r in table.rows:
            axis = self.axis_of(table, r)
            law = c.option(table.value(r, "law"), table.place(r, "law"), what="motion law", choices=spec.LAWS)
            d = c.number(table.value(r, "duration"), table.place(r, "duration"), what="duration", rule="positive")
            stroke_cell = table.value(r, "stroke")
            splace = table.place(r, "stroke")
            unit_cell = table.value(r, "unit")
            uplace = table.place(r, "unit") if table.column("unit") else table.header_place("stroke")
            unit = default_unit if is_blank(unit_cell) else unit_cell
            stroke: float | None = 0.0
            coord: spec.Coordinate | None = None
            if law == "dwell":
                x = c.number(stroke_cell, splace, what="stroke", required=False)
                if x not in (None, 0.0):
                    c.add(splace, describe(stroke_cell), "0 or a blank cell", "a dwell has no stroke")
                    stroke = None
            else:
                stroke = c.number(stroke_cell, splace, what="stroke")
            if isinstance(unit, BadValue):
                c.bad(unit, uplace, "a unit")
                stroke = None
            elif not is_blank(unit):
                coord = schema.coordinate_of(str(unit))
                if coord is None:
                    c.add(uplace, describe(unit), "an angle or length unit (rad, deg, m, mm)", "stroke unit")
                    stroke = None
                elif stroke is not None:
                    stroke *= schema.unit_factor(str(unit), schema.ANGLE if coord == "angle" else schema.LENGTH)
            elif law not in (None, "dwell") and stroke not in (None, 0.0):
                c.add(uplace, "no unit", "an angle or length unit (rad, deg, m, mm)", "the stroke needs its unit")
                stroke = None
            if axis is None:
                continue
            self.axes_with_motion_rows.add(axis)
            m = out.setdefault(axis, _Motion([], None, "", table.place(r, "axis" if table.column("axis") else "law")))
            if coord is not None:
                if m.coordinate is None:
                    m.coordinate, m.unit_place = coord, uplace
                elif coord != m.coordinate:
                    c.add(
                        uplace,
                        describe(unit),
                        f"a unit of {m.coordinate} like {m.unit_place}",
                        f"axis {axis!r}: every stroke of an axis measures the same coordinate",
                    )
            durations.setdefault(axis, []).append((r, d * dur_factor if d is not None and dur_factor else None))
            if law is not None and d is not None and dur_factor is not None and stroke is not None:
                m.segments.append(spec.Segment(law=law, duration_s=d * dur_factor, stroke=stroke))  # type: ignore[arg-type]
        for axis, rows in durations.items():
            t_c = self._cycle(axis)
            if t_c is None or any(d is None for _, d in rows):
                continue
            total = math.fsum(d for _, d in rows if d is not None)
            if abs(total - t_c) > DURATION_RTOL * t_c:
                col = table.column("duration")
                assert col is not None
                cells = _cells(table.grid, [r for r, _ in rows], col.index)
                cycle_place = next(a.cycle_place for a in self.axes if a.name == axis)
                c.add(
                    cells,
                    f"durations adding up to {total:.6g} s",
                    f"{t_c:.6g} s, the cycle time in {cycle_place}",
                    f"axis {axis!r}: the segments must fill the cycle",
                )
        for m in out.values():
            if m.coordinate is None and m.segments:
                m.coordinate = "angle" if all(s.stroke == 0 for s in m.segments) else None
        return out

    def motion_points(self) -> dict[str, _Points]:
        c = self.c
        table = self.table(
            "MotionPoints", required=False, columns=(("t", "t [s]"), ("p", "p [unit]")), optional=("axis", "v", "a")
        )
        out: dict[str, _Points] = {}
        if table is None or table.column("p") is None or table.column("t") is None:
            return out
        t_factor = self.col_factor(table, "t", schema.TIME)
        p_col = table.column("p")
        assert p_col is not None
        coord = schema.coordinate_of(p_col.unit)
        if coord is None:
            c.add(table.header_place("p"), describe(p_col.header), "p [rad], [deg], [m] or [mm]", "p needs its unit")
            return out
        p_factor = schema.unit_factor(p_col.unit, schema.ANGLE if coord == "angle" else schema.LENGTH)
        v_factor = self.col_factor(table, "v", schema.per_time(coord, 1))
        a_factor = self.col_factor(table, "a", schema.per_time(coord, 2))
        rows: dict[str, list[int]] = {}
        for r in table.rows:
            axis = self.axis_of(table, r)
            if axis is not None:
                rows.setdefault(axis, []).append(r)
                self.axes_with_motion_rows.add(axis)
            else:
                for key in ("t", "p", "v", "a"):
                    c.number(table.value(r, key), table.place(r, key), what=key, required=key in ("t", "p"))
        for axis, rs in rows.items():
            t_c = self._cycle(axis)
            t = [c.number(table.value(r, "t"), table.place(r, "t"), what="time", rule="nonnegative") for r in rs]
            p = [c.number(table.value(r, "p"), table.place(r, "p"), what="position") for r in rs]
            extra: dict[str, list[float | None] | None] = {}
            for key in ("v", "a"):
                if table.column(key) is None:
                    extra[key] = None
                    continue
                cells = [table.value(r, key) for r in rs]
                if all(is_blank(v) for v in cells):
                    extra[key] = None
                    continue
                extra[key] = [c.number(v, table.place(r, key), what=key) for v, r in zip(cells, rs, strict=True)]
            if t_factor is None or t_c is None or any(x is None for x in t) or any(x is None for x in p):
                continue
            ts = np.asarray(t, dtype=float) * t_factor
            ps = np.asarray(p, dtype=float) * p_factor
            bad = np.nonzero(np.diff(ts) <= 0)[0]
            if bad.size:
                r = rs[int(bad[0]) + 1]
                c.add(table.place(r, "t"), describe(table.value(r, "t")), "times strictly increasing", f"axis {axis!r}")
                continue
            net = 0.0
            if abs(ts[-1] - t_c) <= DURATION_RTOL * t_c:  # a last row at t = t_c gives the end position
                net = float(ps[-1] - ps[0])
                ts, ps = ts[:-1], ps[:-1]
                for key in ("v", "a"):
                    if extra[key] is not None:
                        extra[key] = extra[key][:-1]  # type: ignore[index]
            elif ts[-1] > t_c:
                r = rs[-1]
                c.add(
                    table.place(r, "t"),
                    describe(table.value(r, "t")),
                    f"times in [0, {t_c:g} s], the cycle time",
                    f"axis {axis!r}",
                )
                continue
            if ts.size < 4:
                c.add(
                    table.place(rs[0], "t"),
                    f"{ts.size} samples",
                    "at least 4 samples in [0, cycle time)",
                    f"axis {axis!r}",
                )
                continue
            arrays: dict[str, np.ndarray | None] = {}
            for key, factor in (("v", v_factor), ("a", a_factor)):
                vals = extra[key]
                if vals is None:
                    arrays[key] = None
                elif factor is None or any(x is None for x in vals):
                    arrays[key] = None
                    ts = np.empty(0)
                else:
                    arrays[key] = np.asarray(vals, dtype=float) * factor
            if ts.size == 0:
                continue
            out[axis] = _Points(
                spec.MotionPoints(t_s=ts, p=ps, v=arrays["v"], a=arrays["a"], net_stroke=net),
                coord,
                table.place(rs[0], "axis" if table.column("axis") else "t"),
            )
        return out

    def transmission(self) -> dict[str, Chain]:
        table = self.table(
            "Transmission",
            required=False,
            columns=(("block", "Block"), ("type", "Type"), ("parameter", "Parameter"), ("value", "Value")),
            optional=("axis", "unit"),
        )
        if table is None or any(table.column(k) is None for k in ("block", "type", "parameter", "value")):
            return {}
        return read_transmission(table, self.axis_of, self.book.grid, self.c)

    def _end(self, chains: dict[str, Chain], axis: str) -> spec.Coordinate | None:
        if "Transmission" in self.broken:
            return None
        chain = chains.get(axis)
        return "angle" if chain is None else chain.end_coordinate

    def load(self, chains: dict[str, Chain]) -> dict[str, list[spec.LoadTerm]]:
        c = self.c
        table = self.table(
            "Load",
            required=False,
            columns=(("kind", "Kind"), ("value", "Value")),
            optional=("axis", "unit", "from", "to"),
        )
        out: dict[str, list[spec.LoadTerm]] = {}
        if table is None:
            return out
        f_from = self.col_factor(table, "from", schema.TIME)
        f_to = self.col_factor(table, "to", schema.TIME)
        value_col = table.column("value")
        default_unit = value_col.unit if value_col else None
        for r in table.rows:
            axis = self.axis_of(table, r)
            kind = c.option(table.value(r, "kind"), table.place(r, "kind"), what="load kind", choices=spec.LOAD_KINDS)
            x = c.number(table.value(r, "value"), table.place(r, "value"), what="load value")
            unit_cell = table.value(r, "unit")
            unit = default_unit if is_blank(unit_cell) else unit_cell
            uplace = table.place(r, "unit")
            t0 = c.number(
                table.value(r, "from"), table.place(r, "from"), what="window start", required=False, rule="nonnegative"
            )
            t1 = c.number(
                table.value(r, "to"), table.place(r, "to"), what="window end", required=False, rule="nonnegative"
            )
            if axis is None or kind is None:
                continue
            coord = self._end(chains, axis)
            if coord is None:
                continue
            factor = c.factor(
                unit,
                schema.load_dimension(kind, coord),
                uplace,
                what=f"{kind} load on {'a rotating' if coord == 'angle' else 'a translating'} end-effector",
                expected=f"a unit like {schema.effort_unit_hint(kind, coord)}",
            )
            if x is not None and kind != "constant" and x < 0:
                c.add(
                    table.place(r, "value"),
                    describe(table.value(r, "value")),
                    "a coefficient >= 0",
                    f"a {kind} load opposes the motion; use kind constant for a driving action",
                )
                x = None
            t_c = self._cycle(axis)
            s0 = t0 * f_from if t0 is not None and f_from is not None else None
            s1 = t1 * f_to if t1 is not None and f_to is not None else None
            if t_c is not None:
                for s, key in ((s0, "from"), (s1, "to")):
                    if s is not None and s > t_c * (1 + DURATION_RTOL):
                        c.add(
                            table.place(r, key),
                            describe(table.value(r, key)),
                            f"a time in [0, {t_c:g} s]",
                            f"axis {axis!r}: the window lies inside the cycle",
                        )
                        x = None
            if s0 is not None and s1 is not None and s0 >= s1:
                c.add(table.place(r, "to"), describe(table.value(r, "to")), "To after From", "empty load window")
                x = None
            if x is None or factor is None:
                continue
            out.setdefault(axis, []).append(spec.LoadTerm(kind=kind, value=x * factor, t_from_s=s0, t_to_s=s1))  # type: ignore[arg-type]
        return out

    def load_points(self, chains: dict[str, Chain]) -> dict[str, spec.LoadPoints]:
        c = self.c
        table = self.table(
            "LoadPoints", required=False, columns=(("t", "t [s]"), ("c p", "C_p [unit]")), optional=("axis",)
        )
        out: dict[str, spec.LoadPoints] = {}
        if table is None or table.column("t") is None or table.column("c p") is None:
            return out
        t_factor = self.col_factor(table, "t", schema.TIME)
        rows: dict[str, list[int]] = {}
        for r in table.rows:
            axis = self.axis_of(table, r)
            if axis is not None:
                rows.setdefault(axis, []).append(r)
        col = table.column("c p")
        assert col is not None
        for axis, rs in rows.items():
            coord = self._end(chains, axis)
            t_c = self._cycle(axis)
            t = [c.number(table.value(r, "t"), table.place(r, "t"), what="time", rule="nonnegative") for r in rs]
            v = [c.number(table.value(r, "c p"), table.place(r, "c p"), what="C_p") for r in rs]
            if coord is None:
                continue
            factor = c.factor(
                col.unit,
                schema.load_dimension("constant", coord),
                table.header_place("c p"),
                what=f"C_p on {'a rotating' if coord == 'angle' else 'a translating'} end-effector",
                expected=f"a unit like {schema.effort_unit_hint('constant', coord)}",
            )
            if factor is None or t_factor is None or t_c is None or None in t or None in v:
                continue
            ts = np.asarray(t, dtype=float) * t_factor
            bad = np.nonzero(np.diff(ts) <= 0)[0]
            if bad.size or ts[-1] >= t_c * (1 + DURATION_RTOL) or len(ts) < 2:
                r = rs[int(bad[0]) + 1] if bad.size else rs[-1]
                c.add(
                    table.place(r, "t"),
                    describe(table.value(r, "t")),
                    f"at least 2 times strictly increasing in [0, {t_c:g} s)",
                    f"axis {axis!r}",
                )
                continue
            out[axis] = spec.LoadPoints(t_s=ts, c_p=np.asarray(v, dtype=float) * factor)
        return out

    def catalogs(self, refs: dict[str, tuple[str | None, str]]) -> spec.Catalogs | None:
        found: dict[str, tuple[tuple[Any, ...], spec.Provenance]] = {}
        project = self.book.title("Project") or "Project"
        before = len(self.c.problems)
        for kind, sheet in catalog_refs.KINDS.items():
            ref, place = refs.get(kind, (None, f"{project}"))
            if ref == "sheet":
                found[kind] = catalog_refs.from_sheet(kind, self.book.grid(sheet), place, self.c, self.warnings)
            else:
                grid = self.book.grid(sheet) if self.book.title(sheet) is not None else None
                if grid is not None and Table(grid).rows:
                    self.warnings.append(
                        f"sheet {self.book.title(sheet)!r} ignored: {catalog_refs.KEYS[kind]} is "
                        f"{ref or 'the bundled default'!r}, not 'sheet'"
                    )
                    self.book.used.add(self.book.title(sheet) or sheet)
                found[kind] = catalog_refs.from_reference(kind, ref, place, self.base_dir, self.c)
        if len(self.c.problems) > before:
            return None
        (motors, mprov), (gears, gprov), (invs, iprov) = found["motors"], found["gearboxes"], found["inverters"]
        return spec.Catalogs(
            motors=motors,
            gearboxes=gears,
            inverters=invs,
            motor_provenance=mprov,
            gearbox_provenance=gprov,
            inverter_provenance=iprov,
        )

    def assemble(
        self,
        motions: dict[str, _Motion],
        points: dict[str, _Points],
        chains: dict[str, Chain],
        loads: dict[str, list[spec.LoadTerm]],
        load_points: dict[str, spec.LoadPoints],
    ) -> list[spec.AxisSpec]:
        c = self.c
        axes_title = self.book.title("Axes") or "Axes"
        out: list[spec.AxisSpec] = []
        for a in self.axes:
            m = motions.get(a.name)
            pts = points.get(a.name)
            aplace = f"{axes_title}!A{a.row}"
            if m is not None and pts is not None:
                c.add(
                    pts.place,
                    f"MotionPoints rows for axis {a.name!r}",
                    "either Motion or MotionPoints rows",
                    f"axis {a.name!r} also has rows in Motion ({m.first_place})",
                )
                continue
            if m is None and pts is None:
                if a.name in self.axes_with_motion_rows or self.broken & {"Motion", "MotionPoints"}:
                    continue  # its motion rows were invalid: already reported
                c.add(
                    aplace,
                    f"axis {a.name!r} without a motion law",
                    "rows in sheet Motion or MotionPoints",
                    "every axis needs a motion law",
                )
                continue
            coordinate = pts.coordinate if pts is not None else (m.coordinate if m is not None else None)
            where = pts.place if pts is not None else (m.unit_place or m.first_place if m is not None else aplace)
            chain = chains.get(a.name, Chain((), "angle"))
            want = "angle" if a.motion_of == "input" else self._end(chains, a.name)
            if coordinate is not None and want is not None and coordinate != want:
                if a.motion_of == "input":
                    why = "Motion of is input: the law is the gearbox output shaft's rotation"
                else:
                    last = chain.blocks[-1].type if chain.blocks else "gearbox output"
                    why = (
                        f"the end-effector {'rotates' if want == 'angle' else 'translates'} "
                        f"(last block: {last}{', ' + chain.end_place if chain.end_place else ''})"
                    )
                c.add(
                    where,
                    f"a motion law in {'an angle' if coordinate == 'angle' else 'a length'} unit",
                    f"{'an angle' if want == 'angle' else 'a length'} unit",
                    f"axis {a.name!r}: {why}",
                )
            if a.cycle_time_s is None or coordinate is None:
                continue
            out.append(
                spec.AxisSpec(
                    name=a.name,
                    cycle_time_s=a.cycle_time_s,
                    motion_of=a.motion_of,  # type: ignore[arg-type]
                    coordinate=coordinate,
                    segments=tuple(m.segments) if m is not None else (),
                    motion_points=pts.points if pts is not None else None,
                    loads=tuple(loads.get(a.name, ())),
                    load_points=load_points.get(a.name),
                    blocks=chain.blocks,
                    notes=a.notes,
                )
            )
        return out


def _cells(grid: Grid, rows: list[int], col: int) -> str:
    """``Motion!C2:C5`` for contiguous rows, ``Motion!C2,C4,C7`` otherwise."""
    from openpyxl.utils import get_column_letter

    letter = get_column_letter(col)
    if rows == list(range(rows[0], rows[0] + len(rows))):
        return f"{grid.title}!{letter}{rows[0]}" + (f":{letter}{rows[-1]}" if len(rows) > 1 else "")
    return f"{grid.title}!" + ",".join(f"{letter}{r}" for r in rows)
