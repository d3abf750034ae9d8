"""Catalogs of motors, gearboxes and inverters: bundled by name, or a CSV / xlsx file by path.

A catalog is a table with the columns of the intake workbook's catalog sheets
(``shared/spec/intake-workbook.md``, "Catalog sheets"): row 1 the header, units in square
brackets, one component per row; blank rows and rows whose first cell starts with ``#``
are skipped. Values are converted to SI through ``servosize.units`` (pint): rpm -> rad/s,
kg cm^2 -> kg m^2, kHz -> Hz. Every problem of a table is reported at once with its cell.

Bundled catalogs live in the top-level ``catalogs/`` folder, listed with their provenance
in ``catalogs/index.toml`` (override the folder with the environment variable
``SERVOSIZE_CATALOGS``). ``docs/catalogs.md`` documents the format and every catalog.
"""

from __future__ import annotations

import csv
import difflib
import os
import re
import tomllib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path
from typing import Any, Literal, get_args

from servosize.catalogs import plausibility
from servosize.errors import InputError, Problem
from servosize.spec import Catalogs, GearboxSpec, InverterSpec, MotorSpec, Provenance
from servosize.units import UnitProblem, factor_to_si, split_header

Kind = Literal["motors", "gearboxes", "inverters"]
KINDS: tuple[Kind, ...] = get_args(Kind)
SHEETS: dict[str, str] = {"motors": "Motors", "gearboxes": "Gearboxes", "inverters": "Inverters"}
PROJECT_KEYS: dict[str, str] = {
    "motors": "Project!motor_catalog",
    "gearboxes": "Project!gearbox_catalog",
    "inverters": "Project!inverter_catalog",
}
TABLE_SUFFIXES = (".csv", ".xlsx", ".xlsm")

_TORQUE = "torque"
_TORQUE_PER_A = "[mass] * [length] ** 2 / [time] ** 2 / [current]"
_TORQUE_PER_A2 = "[mass] * [length] ** 2 / [time] ** 2 / [current] ** 2"
_ENERGY = "[mass] * [length] ** 2 / [time] ** 2"  # W s/rad = W/rpm x const = J
_POWER_S2 = "[mass] * [length] ** 2 / [time]"  # W s^2/rad^2
_POWER_PER_A = "[mass] * [length] ** 2 / [time] ** 3 / [current]"
_POWER_PER_A2 = "[mass] * [length] ** 2 / [time] ** 3 / [current] ** 2"
_DIMENSIONLESS = "dimensionless"
_VOLTAGE = "[mass] * [length] ** 2 / [time] ** 3 / [current]"
_K_PER_W = "[temperature] * [time] ** 3 / [mass] / [length] ** 2"
_J_PER_K = "[mass] * [length] ** 2 / [time] ** 2 / [temperature]"
_CELSIUS = "celsius"  # a temperature on the Celsius scale: C, degC (no offset conversion)
_CELSIUS_UNITS = frozenset({"c", "degc", "°c", "celsius", "degree_celsius"})
# a price: the bracket holds an ISO 4217 currency code (``price [EUR]``), kept with the value
_CURRENCY = "currency"
_CURRENCY_CODE = re.compile(r"^[A-Z]{3}$")

Rule = Literal["positive", "nonnegative", "any", "fraction"]


def bundled_dir() -> Path:
    """The folder of the bundled catalogs (``$SERVOSIZE_CATALOGS`` or ``<repo>/catalogs``)."""
    env = os.environ.get("SERVOSIZE_CATALOGS")
    return Path(env) if env else Path(__file__).resolve().parents[3] / "catalogs"


# --------------------------------------------------------------------------- columns
@dataclass(frozen=True)
class Column:
    """How one catalog column maps onto a spec field.

    ``dimension`` None marks a text column; ``scale`` multiplies the SI value (R_ph -> R_pp).
    """

    field: str
    dimension: str | None
    rule: Rule = "any"
    required: bool = False
    scale: float = 1.0
    example: str = ""


def _num(field: str, dimension: str, rule: Rule = "positive", example: str = "", **kw: Any) -> Column:
    return Column(field, dimension, rule, example=example, **kw)


def _text(field: str, required: bool = False) -> Column:
    return Column(field, None, required=required)


MOTOR_COLUMNS: dict[str, Column] = {
    "name": _text("name", required=True),
    "m_0": _num("M_0_nm", _TORQUE, example="N m"),
    "i_0": _num("I_0_a", "current", example="A"),
    "m_n": _num("M_n_nm", _TORQUE, example="N m"),
    "n_n": _num("omega_n_rad_s", "speed", example="rpm"),
    "i_n": _num("I_n_a", "current", example="A"),
    "m_max": _num("M_max_nm", _TORQUE, example="N m"),
    "i_max": _num("I_max_a", "current", example="A"),
    "n_max": _num("omega_max_rad_s", "speed", example="rpm"),
    "k_t": _num("k_t_nm_a", _TORQUE_PER_A, example="N m/A"),
    "r_pp": _num("R_pp_ohm", "resistance", example="ohm"),
    "r_ph": _num("R_pp_ohm", "resistance", example="ohm", scale=2.0),  # star: R_pp = 2 R_ph
    "j_m": _num("J_m_kg_m2", "inertia", example="kg cm^2"),  # > 0: eq. 4.13 divides by it
    "m_2": _num("M_2_nm", _TORQUE, example="N m"),
    "n_2": _num("omega_2_rad_s", "speed", example="rpm"),
    "k_t1": _num("k_t1", _TORQUE_PER_A, example="N m/A"),
    "k_t2": _num("k_t2", _TORQUE_PER_A2, "any", example="N m/A^2"),
    "k_f1": _num("k_f1", _ENERGY, "nonnegative", example="W/rpm"),
    "k_f2": _num("k_f2", _POWER_S2, "nonnegative", example="W/rpm^2"),
    "price": _num("price", _CURRENCY, "nonnegative", example="EUR"),
    "price_date": _text("price_date"),
    "mass": _num("mass_kg", "mass", example="kg"),
    "length": _num("length_m", "length", example="mm"),
    # thermal data (issue 13, docs/catalogs.md)
    "r_th": _num("R_th_k_w", _K_PER_W, example="K/W"),
    "tau_th": _num("tau_th_s", "[time]", example="min"),
    "c_th": _num("C_th_j_k", _J_PER_K, example="J/K"),
    "t_max": _num("T_max_c", _CELSIUS, "any", example="C"),
    "r_wh": _num("R_wh_k_w", _K_PER_W, example="K/W"),
    "r_ha": _num("R_ha_k_w", _K_PER_W, example="K/W"),
    "c_w": _num("C_w_j_k", _J_PER_K, example="J/K"),
    "c_h": _num("C_h_j_k", _J_PER_K, example="J/K"),
    "dt_n": _num("dT_n_k", "[temperature]", example="K"),
    "t_r": _num("T_R_c", _CELSIUS, "any", example="C"),
    "alpha_kt": _num("alpha_kt_per_k", "1 / [temperature]", "any", example="1/K"),
    "inverter": _text("inverter"),
    "source": _text("source"),
}
GEARBOX_COLUMNS: dict[str, Column] = {
    "name": _text("name", required=True),
    "ratio": _num("ratio", _DIMENSIONLESS, required=True),
    "beta": _num("ratio", _DIMENSIONLESS, required=True),
    "j_in": _num("J_in_kg_m2", "inertia", "nonnegative", example="kg cm^2"),
    "j_r": _num("J_in_kg_m2", "inertia", "nonnegative", example="kg m^2"),
    "eta": _num("eta", _DIMENSIONLESS, "fraction"),
    "n_in_max": _num("n_in_max_rad_s", "speed", example="rpm"),
    "m_out_max": _num("M_out_max_nm", _TORQUE, example="N m"),
    "m_out_n": _num("M_out_n_nm", _TORQUE, example="N m"),
    "price": _num("price", _CURRENCY, "nonnegative", example="EUR"),
    "price_date": _text("price_date"),
    "mass": _num("mass_kg", "mass", example="kg"),
    "length": _num("length_m", "length", example="mm"),
    "source": _text("source"),
}
INVERTER_COLUMNS: dict[str, Column] = {
    "name": _text("name", required=True),
    "module": _text("name", required=True),
    "i_max": _num("I_max_a", "current", example="A"),
    # issue 18: f_s and the loss coefficients are optional (all three or none: ``_build_inverter``)
    "f_s": _num("f_s_hz", "frequency", example="kHz"),
    "k_i0": _num("k_i0_w", "power", "any", example="W"),
    "k_i1": _num("k_i1_w_a", _POWER_PER_A, "any", example="W/A"),
    "k_i2": _num("k_i2_w_a2", _POWER_PER_A2, "any", example="W/A^2"),
    "i_cont": _num("I_cont_a", "current", example="A"),  # overload rating (issue 13)
    "i_peak": _num("I_peak_a", "current", example="A"),
    "t_peak": _num("t_peak_s", "[time]", example="s"),
    "c_dc": _num("C_dc_f", "[current] ** 2 * [time] ** 4 / [mass] / [length] ** 2", "nonnegative", example="uF"),
    "price": _num("price", _CURRENCY, "nonnegative", example="EUR"),
    "price_date": _text("price_date"),
    "mass": _num("mass_kg", "mass", example="kg"),
    # drive ratings as printed (issue 18, docs/catalogs.md "Inverters: drive ratings")
    "p_n": _num("P_n_w", "power", example="kW"),
    "u_dc_min": _num("U_dc_min_v", _VOLTAGE, example="V"),
    "u_dc_max": _num("U_dc_max_v", _VOLTAGE, example="V"),
    "r_br": _num("R_brake_ohm", "resistance", example="ohm"),
    "p_br_cont": _num("P_brake_cont_w", "power", example="W"),
    "p_br_peak": _num("P_brake_peak_w", "power", example="W"),
    "r_br_ext_min": _num("R_brake_ext_min_ohm", "resistance", example="ohm"),
    "p_loss_n": _num("P_loss_n_w", "power", example="W"),
    "overload": _num("overload_ratio", _DIMENSIONLESS, example="%"),  # I_peak = overload x I_cont
    "source": _text("source"),
}
# Columns vendors' files carry that the model does not use: accepted silently.
IGNORED_COLUMNS: dict[str, frozenset[str]] = {
    "motors": frozenset(
        {
            "index",
            "alpha",
            "p_n",
            "k_e",
            "l_pp",
            "l_d",
            "l_q",
            "pole_pairs",
            "poles",
            "u_dc",
            "note",
            "notes",
            "j_m_brake",
            "p_loss_n",  # rated losses and efficiency: read by the linter (catalogs.lint)
            "eta_n",
        }
    ),
    "gearboxes": frozenset({"index", "note", "notes", "n_in_n", "backlash", "stages", "m_out_em"}),  # m_out_em: T2Not
    "inverters": frozenset({"index", "note", "notes", "u_in", "i_in"}),
}
# provenance columns per row (``servosize catalog import``, issue 18): accepted silently in every kind
IGNORED_COLUMNS = {kind: names | {"document", "page", "date"} for kind, names in IGNORED_COLUMNS.items()}
COLUMNS: dict[str, dict[str, Column]] = {
    "motors": MOTOR_COLUMNS,
    "gearboxes": GEARBOX_COLUMNS,
    "inverters": INVERTER_COLUMNS,
}

_RULE_TEXT = {"positive": "> 0", "nonnegative": ">= 0", "any": "", "fraction": "in (0, 1]"}

MAX_CATALOG_ROWS = 1000
"""Most data rows a catalog table (file or workbook sheet) may have.

The sizing checks every motor x gearbox pair: 1e3 motors took 79 s, 1e4 ran past 300 s and
1e5 reached 3.9 GB. A larger table is an input error naming it (split it, or keep the
candidates of the axis); the largest bundled catalog has 611 rows."""
MAX_CATALOG_PAIRS = 100_000
"""Most motor rows x gearbox rows of one project (flipped variants may double the pairs)."""
MAX_CATALOG_FILE_BYTES = 64 * 1024 * 1024
"""Largest catalog file read (the intake workbook limit, ``workbook.safety.Limits``). [B]"""


def column_letter(index: int) -> str:
    """Spreadsheet column letter of a 0-based index (0 -> A, 26 -> AA)."""
    letters = ""
    n = index + 1
    while n:
        n, r = divmod(n - 1, 26)
        letters = chr(65 + r) + letters
    return letters


def _blank(value: Any) -> bool:
    return value is None or (isinstance(value, str) and not value.strip())


def _skipped_row(row: Sequence[Any]) -> bool:
    """Blank rows and rows whose first cell starts with ``#`` are skipped (intake rule)."""
    if all(_blank(v) for v in row):
        return True
    return isinstance(row[0], str) and row[0].lstrip().startswith("#")


@dataclass(frozen=True)
class _Mapped:
    """A registry column found in a table's header: 0-based index, header cell, column, factor to SI."""

    index: int
    header: str
    column: Column
    factor: float


def _map_header(
    header: Sequence[Any], kind: str, sheet: str, header_row: int, problems: list[Problem], warnings: list[str] | None
) -> list[_Mapped]:
    columns = COLUMNS[kind]
    mapped: list[_Mapped] = []
    seen: dict[str, str] = {}
    for j, raw in enumerate(header):
        if _blank(raw):
            continue
        place = f"{sheet}!{column_letter(j)}{header_row}"
        name, unit = split_header(str(raw))
        key = name.strip().lower()
        col = columns.get(key)
        if col is None:
            if key not in IGNORED_COLUMNS[kind] and warnings is not None:
                close = difflib.get_close_matches(key, list(columns), n=1, cutoff=0.6)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                warnings.append(f"{place}: column {str(raw)!r} is not a {kind} catalog column; ignored{hint}")
            continue
        if col.field in seen:
            problems.append(
                Problem(place, str(raw), f"one column for {col.field}", f"duplicate of column {seen[col.field]!r}")
            )
            continue
        seen[col.field] = str(raw)
        factor = 1.0
        if col.dimension == _CURRENCY:
            if unit is not None and not _CURRENCY_CODE.match(unit.strip()):
                problems.append(
                    Problem(place, str(raw), f"a currency code in brackets, e.g. '{name} [EUR]'", "not a currency")
                )
                continue
        elif col.dimension is not None:
            if unit is None and col.dimension != _DIMENSIONLESS:
                problems.append(
                    Problem(
                        place,
                        str(raw),
                        f"a unit in brackets, e.g. '{name} [{col.example}]'",
                        f"column {name} is dimensional and has no unit",
                    )
                )
                continue
            if col.dimension == _CELSIUS:
                if unit is None or unit.strip().lower() not in _CELSIUS_UNITS:
                    problems.append(Problem(place, str(raw), f"'{name} [C]' (degrees Celsius)", "not a Celsius unit"))
                    continue
            elif unit is not None:
                try:
                    factor = factor_to_si(unit, col.dimension)
                except UnitProblem as exc:
                    expected = f"a unit of the dimension of {col.example}" if col.example else "a dimensionless unit"
                    problems.append(Problem(place, str(raw), expected, str(exc)))
                    continue
        mapped.append(_Mapped(j, str(raw), col, factor * col.scale))
    for field in dict.fromkeys(c.field for c in columns.values() if c.required):
        if field not in seen:
            aliases = " or ".join(k for k, c in columns.items() if c.field == field)
            problems.append(Problem(sheet, "no such column", f"a column {aliases}", f"{kind} need {field}"))
    return mapped


def _rows(
    header: Sequence[Any],
    rows: Sequence[Sequence[Any]],
    kind: str,
    sheet: str,
    first_row: int,
    warnings: list[str] | None,
    build: Callable[[dict[str, Any], str, int, list[Problem]], Any],
) -> tuple[Any, ...]:
    """The specs of a table: header mapped, cells validated by ``schema.row_model`` into a
    DataFrame, then per row the table rule (unique names) and the spec (``build``)."""
    from servosize.catalogs.schema import validated_rows

    problems: list[Problem] = []
    data_rows = sum(1 for row in rows if not _skipped_row(list(row)))
    if data_rows > MAX_CATALOG_ROWS:  # before any cell is parsed: bounded work
        raise InputError(
            [
                Problem(
                    sheet,
                    f"{data_rows} {kind} rows",
                    f"at most {MAX_CATALOG_ROWS} rows",
                    "catalog too large: every pair is checked; keep the candidates for this machine or split it",
                )
            ]
        )
    mapped = _map_header(header, kind, sheet, first_row - 1, problems, warnings)
    header_ok = not problems  # cells are still checked, rows are built only under a valid header
    # rows as dicts, no DataFrame: a run need not import pandas (issue 16)
    row_numbers, records, cell_problems = validated_rows(kind, mapped, rows, sheet, first_row, _skipped_row)
    name_col = next((m.index for m in mapped if m.column.field == "name"), None)
    out = []
    names: dict[str, str] = {}
    checked = {  # numeric columns with a plausibility rule (catalogs.plausibility)
        m.column.field: (
            m,
            plausibility.ColumnValues(
                m.column.field,
                m.header,
                f"{sheet}!{column_letter(m.index)}{first_row - 1}",
                str(m.column.dimension),
                m.factor,
                m.column.scale,
            ),
        )
        for m in mapped
        if m.column.field in plausibility.RANGES.get(kind, {}) and m.factor != 0
    }
    read_rows: list[dict[str, float]] = []
    for row_no, row in zip(row_numbers, records, strict=True):
        problems.extend(cell_problems[row_no])
        row_ok = row.pop("ok")
        values = {f: v for f, v in row.items() if v is not None}
        for m in mapped:  # a price keeps the currency of its header (``price [EUR]``)
            if m.column.dimension == _CURRENCY and m.column.field in values:
                values[f"{m.column.field}_currency"] = (split_header(m.header)[1] or "").strip() or None
        for fld, (m, col) in checked.items():  # the value as typed: SI / factor of the header's unit
            if isinstance(values.get(fld), float):
                place = f"{sheet}!{column_letter(m.index)}{row_no}"
                col.cells.append((place, values[fld] / m.factor, len(read_rows)))
        read_rows.append({k: v for k, v in values.items() if isinstance(v, float)})
        if "name" in values:
            key = values["name"] if kind != "inverters" else f"{values['name']}@{values.get('f_s_hz')}"
            name_place = f"{sheet}!{column_letter(name_col)}{row_no}"  # type: ignore[arg-type]
            if key in names:
                what = "name" if kind != "inverters" else "module and switching frequency"
                problems.append(Problem(name_place, values["name"], f"a unique {what}", f"already in {names[key]}"))
                continue
            names[key] = name_place
        if not row_ok or not header_ok or "name" not in values:
            continue
        n_problems = len(problems)
        item = build(values, sheet, row_no, problems)
        if len(problems) == n_problems:
            out.append(item)
    if problems:
        raise InputError(problems)
    if warnings is not None:
        warnings.extend(plausibility.check_columns(kind, [col for _, col in checked.values()], read_rows, sheet))
    return tuple(out)


def catalog_frame(
    kind: Kind, header: Sequence[Any], rows: Sequence[Sequence[Any]], sheet: str, first_row: int = 2
) -> Any:
    """A catalog table as a validated pandas DataFrame (``catalogs.schema.validate_rows``).

    Index: the sheet row number; columns: the spec fields of the header's columns (SI,
    unit-suffixed names of ``spec``) and ``ok``. Raises ``InputError`` with every problem of
    the header and cells (the table and row rules of ``*_from_table`` are not applied).
    """
    from servosize.catalogs.schema import validate_rows

    problems: list[Problem] = []
    mapped = _map_header(header, kind, sheet, first_row - 1, problems, None)
    frame, cell_problems = validate_rows(kind, mapped, rows, sheet, first_row, _skipped_row)
    for row_problems in cell_problems.values():
        problems.extend(row_problems)
    if problems:
        raise InputError(problems)
    return frame.drop(columns="ok")


def _build_motor(values: dict[str, Any], sheet: str, row_no: int, problems: list[Problem]) -> MotorSpec:
    if ("M_2_nm" in values) != ("omega_2_rad_s" in values):
        problems.append(
            Problem(f"{sheet}!{row_no}:{row_no}", "only one of M_2, n_2", "both M_2 and n_2, or neither", "sec. 3.4.3")
        )
    values.setdefault("source", "")
    return MotorSpec(**values)


def _build_gearbox(values: dict[str, Any], sheet: str, row_no: int, problems: list[Problem]) -> GearboxSpec:
    name = values["name"]
    flipped = name.lower().replace(" ", "").endswith("(flip)")
    values.setdefault("source", "")
    return GearboxSpec(flipped=flipped, **values)


_LOSS_FIELDS = ("k_i0_w", "k_i1_w_a", "k_i2_w_a2")
_RATING_FIELDS = ("I_max_a", "I_cont_a", "I_peak_a")


def _build_inverter(values: dict[str, Any], sheet: str, row_no: int, problems: list[Problem]) -> InverterSpec:
    """One inverter row, with the row rules of issue 18 (docs/catalogs.md "Inverters").

    The loss coefficients k_i0, k_i1, k_i2 (eq. 3.27) come all three or not at all, and with
    them the switching frequency ``f_s`` they hold at; a row without them needs a current
    rating (``I_max``, ``I_cont`` or ``I_peak``), else it says nothing the engine can use.
    ``overload`` (a percentage as printed, "200 % for 30 s") gives I_peak = overload x I_cont
    where ``I_peak`` is blank.
    """
    place = f"{sheet}!{row_no}:{row_no}"
    given = [f for f in _LOSS_FIELDS if f in values]
    if given and len(given) < len(_LOSS_FIELDS):
        found = "only " + ", ".join(f.split("_w")[0] for f in given)
        problems.append(Problem(place, found, "all of k_i0, k_i1, k_i2 or none", "the loss model of eq. 3.27"))
    if given and "f_s_hz" not in values:
        problems.append(
            Problem(place, "loss coefficients without f_s", "the switching frequency f_s of the coefficients")
        )
    if not given and not any(f in values for f in _RATING_FIELDS):
        problems.append(
            Problem(
                place,
                "neither loss coefficients nor a current rating",
                "k_i0..k_i2 (eq. 3.27) or at least one of I_max, I_cont, I_peak",
                "a drive row needs a loss model or a rating",
            )
        )
    ratio = values.get("overload_ratio")
    if ratio is not None and "I_peak_a" not in values and "I_cont_a" in values:
        # the peak current printed as a percentage of the rated one ("200 % for 30 s")
        values["I_peak_a"] = ratio * values["I_cont_a"]
    elif ratio is not None and "I_cont_a" not in values:
        problems.append(Problem(place, "overload without I_cont", "I_cont, the current the overload refers to"))
    values.setdefault("source", "")
    values.setdefault("I_max_a", None)
    return InverterSpec(**values)


def _module_rules(items: Sequence[InverterSpec], sheet: str) -> list[Problem]:
    """Table rules of an inverter catalog: a module of several rows gives ``f_s`` on each and
    has loss coefficients on every row or on none (interpolation over f_s, ``electrical.inverter``)."""
    groups: dict[str, list[InverterSpec]] = {}
    for item in items:
        groups.setdefault(item.name, []).append(item)
    problems: list[Problem] = []
    for name, rows in groups.items():
        if len(rows) < 2:
            continue
        if any(r.f_s_hz is None for r in rows):
            problems.append(
                Problem(sheet, f"module {name!r}: {len(rows)} rows, one without f_s", "f_s on every row of a module")
            )
        if len({r.has_losses for r in rows}) > 1:
            problems.append(
                Problem(
                    sheet,
                    f"module {name!r}: loss coefficients on some rows only",
                    "k_i0..k_i2 on every row of a module or on none",
                )
            )
    return problems


def motors_from_table(
    header: list[str],
    rows: list[list],
    sheet: str,
    first_row: int = 2,
    warnings: list[str] | None = None,
) -> tuple[MotorSpec, ...]:
    """Motors from a table with the intake ``Motors`` columns (units in the header).

    Parameters
    ----------
    header : list of str
        Header cells, e.g. ``["Name", "M_0 [N m]", ..., "J_m [kg cm^2]"]``. ``R_ph`` (per
        phase, star) is accepted instead of ``R_pp`` and doubled; pre-fitted ``k_t1, k_t2,
        k_f1, k_f2`` are used as given.
    rows : list of list
        Data rows (cells: numbers, numeric strings, text, None).
    sheet : str
        Sheet (or file) name used in problem places, ``"Motors"`` -> ``"Motors!D5"``.
    first_row : int
        Spreadsheet row number of ``rows[0]`` (the header is ``first_row - 1``).
    warnings : list of str, optional
        Receives a message for each unknown column (ignored).

    Returns
    -------
    tuple of MotorSpec
        SI values; None where a cell is blank.

    Raises
    ------
    InputError
        With every problem of the table (missing unit, wrong dimension, text in a number
        cell, negative inertia, non-positive ratings, duplicate names, ...).
    """
    return _rows(header, rows, "motors", sheet, first_row, warnings, _build_motor)


def gearboxes_from_table(
    header: list[str],
    rows: list[list],
    sheet: str,
    first_row: int = 2,
    warnings: list[str] | None = None,
) -> tuple[GearboxSpec, ...]:
    """Gearboxes from a table with the intake ``Gearboxes`` columns (see ``motors_from_table``).

    ``beta`` is accepted for ``ratio`` and ``J_r`` for ``J_in`` (thesis Table 5.2); a name
    ending in ``(flip)`` marks a mirrored entry, loaded with ``flipped=True`` and the ratio
    and input inertia as printed (as mounted).
    """
    return _rows(header, rows, "gearboxes", sheet, first_row, warnings, _build_gearbox)


def inverters_from_table(
    header: list[str],
    rows: list[list],
    sheet: str,
    first_row: int = 2,
    warnings: list[str] | None = None,
) -> tuple[InverterSpec, ...]:
    """Inverter rows (one per module and switching frequency) from an ``Inverters`` table.

    ``Module`` is accepted for ``Name``; ``I_max`` may be absent (then ``I_peak`` is the
    rating matched, else no matching, sec. 5.6.1); ``f_s`` and the loss coefficients may be
    absent (issue 18: a drive row with its ratings only). See ``motors_from_table`` for the
    parameters.
    """
    items = _rows(header, rows, "inverters", sheet, first_row, warnings, _build_inverter)
    problems = _module_rules(items, sheet)
    if problems:
        raise InputError(problems)
    return items


FROM_TABLE = {"motors": motors_from_table, "gearboxes": gearboxes_from_table, "inverters": inverters_from_table}


# --------------------------------------------------------------------------- files
def read_table(path: Path, kind: Kind, sheet: str | None = None) -> tuple[list[Any], list[list[Any]], str]:
    """Header, data rows and the place prefix of a CSV file or of one sheet of an xlsx file.

    For xlsx the sheet is ``sheet``, else the one named after the kind (``Motors``, ...,
    case-insensitive), else the only sheet. Read with openpyxl in read-only mode.
    """
    suffix = path.suffix.lower()
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise InputError([Problem(str(path), "a file that cannot be read", "a catalog file", str(exc))]) from None
    if size > MAX_CATALOG_FILE_BYTES:
        raise InputError(
            [Problem(str(path), f"{size} bytes", f"at most {MAX_CATALOG_FILE_BYTES} bytes", "catalog file too large")]
        )
    if suffix == ".csv":
        try:
            with path.open(newline="", encoding="utf-8-sig") as fh:
                table = list(csv.reader(fh))
        except (UnicodeDecodeError, csv.Error) as exc:
            problem = Problem(str(path), "a file that is not UTF-8 CSV", "a UTF-8 CSV file", str(exc)[:200])
            raise InputError([problem]) from None
        label = path.name
    elif suffix in (".xlsx", ".xlsm"):
        import openpyxl

        try:
            wb = openpyxl.load_workbook(path, read_only=True, data_only=True)
        except Exception as exc:  # openpyxl raises zipfile, KeyError and XML errors for a bad file
            found = f"a file openpyxl cannot read ({type(exc).__name__})"
            raise InputError([Problem(str(path), found, "an .xlsx workbook", str(exc)[:200])]) from None
        try:
            titles = {ws.title.lower(): ws.title for ws in wb.worksheets}
            want = (sheet or SHEETS[kind]).lower()
            if want in titles:
                title = titles[want]
            elif sheet is None and len(titles) == 1:
                title = next(iter(titles.values()))
            else:
                raise InputError(
                    [Problem(str(path), f"sheets {sorted(titles.values())}", f"a sheet {sheet or SHEETS[kind]!r}")]
                )
            table = [list(r) for r in wb[title].iter_rows(values_only=True)]
        finally:
            wb.close()
        label = title
    else:
        raise InputError([Problem(str(path), path.suffix or "no suffix", "a .csv or .xlsx catalog file")])
    if not table:
        raise InputError([Problem(label, "an empty table", "a header row and one row per component")])
    return list(table[0]), table[1:], label


@lru_cache(maxsize=1)
def _index_cached(folder: str) -> dict[str, Any]:
    from servosize.catalogs import cache  # the parsed index kept on disk (~5 ms of tomllib per process)

    return cache.parsed_toml(Path(folder) / "index.toml")


def _index() -> dict[str, Any]:
    return _index_cached(str(bundled_dir()))


def bundled(kind: Kind) -> list[str]:
    """Names of the bundled catalogs of one kind, in index order."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    return [name for name, entry in _index()["catalog"].items() if entry["kind"] == kind]


def default_catalog(kind: Kind) -> str:
    """The bundled catalog used when a project names none (``[defaults]`` of the index)."""
    return _index()["defaults"][kind]


DEFAULT_CATALOGS: dict[str, str] = {
    "motors": "thesis-elau-sh",
    "gearboxes": "thesis-bnr-8g",
    "inverters": "thesis-bnr-8bvi",
}
"""The project defaults, as in ``catalogs/index.toml`` (a test keeps the two equal)."""


def bundled_provenance(name: str) -> Provenance:
    """Provenance of a bundled catalog; unverified units are flagged in ``notes``."""
    entry = _index()["catalog"][name]
    notes = entry.get("notes", "").strip()
    if entry.get("units_verified") is False and "UNITS UNKNOWN" not in notes:
        notes = "UNITS UNKNOWN. " + notes
    return Provenance(
        vendor=entry.get("vendor", ""),
        document=entry.get("document", ""),
        date=str(entry.get("date", "")),
        source=entry.get("source", ""),
        notes=notes,
    )


PROVENANCE_KEYS = ("vendor", "document", "date", "source", "notes")


def _file_provenance(path: Path) -> Provenance:
    """Provenance of a catalog file from ``<stem>.toml`` beside it (table ``[provenance]`` or top level).

    Raises
    ------
    InputError
        At the ``.toml`` file: not valid TOML, or ``provenance`` (or a key of it) not of the
        expected kind (``provenance = 1``).
    """
    side = path.with_suffix(".toml")
    if not side.is_file():
        return Provenance(source=str(path), notes=f"no provenance file ({side.name}) beside the catalog")
    expected = "a TOML table [provenance] with text keys vendor, document, date, source, notes"
    try:
        with side.open("rb") as fh:
            data = tomllib.load(fh)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError([Problem(str(side), "a file that is not valid TOML", expected, str(exc)[:200])]) from None
    except OSError as exc:
        raise InputError([Problem(str(side), "a file that cannot be read", expected, str(exc)[:200])]) from None
    table = data.get("provenance", data)
    if not isinstance(table, dict):
        found = f"provenance = {table!r}"[:80]
        raise InputError([Problem(f"{side}: provenance", found, expected, "the provenance must be a table")])
    problems = [
        Problem(f"{side}: provenance.{k}", f"{type(table[k]).__name__} {table[k]!r}"[:80], "text, a number or a date")
        for k in PROVENANCE_KEYS
        if isinstance(table.get(k), dict | list)
    ]
    if problems:
        raise InputError(problems)
    return Provenance(**{k: str(table.get(k, "")) for k in PROVENANCE_KEYS})


def check_catalog_size(n_motors: int, n_gearboxes: int) -> None:
    """Refuse a project whose catalogs give more than ``MAX_CATALOG_PAIRS`` motor x gearbox pairs.

    Raises
    ------
    InputError
        Naming both catalog keys of the ``Project`` sheet.
    """
    pairs = n_motors * n_gearboxes
    if pairs > MAX_CATALOG_PAIRS:
        raise InputError(
            [
                Problem(
                    f"{PROJECT_KEYS['motors']}, {PROJECT_KEYS['gearboxes']}",
                    f"{n_motors} motors x {n_gearboxes} gearboxes = {pairs} pairs",
                    f"at most {MAX_CATALOG_PAIRS} pairs",
                    "catalogs too large: every pair is checked; keep the candidates for this machine",
                )
            ]
        )


def _unknown(ref: str, kind: Kind, found: str, why: str) -> InputError:
    names = bundled(kind)
    close = difflib.get_close_matches(ref, names, n=3, cutoff=0.5)
    hint = f"; did you mean {', '.join(close)}?" if close else ""
    return InputError(
        [
            Problem(
                PROJECT_KEYS[kind],
                found,
                f"a bundled {kind} catalog ({', '.join(names)}), a .csv/.xlsx path, or 'sheet'",
                why + hint,
            )
        ]
    )


def _resolve(ref: str, kind: Kind, base_dir: Path | None) -> tuple[Path, str | None, Provenance, bool]:
    """(file, sheet, provenance, is_bundled) for a catalog reference."""
    ref = str(ref).strip()
    catalogs = _index()["catalog"]
    if ref in catalogs:
        entry = catalogs[ref]
        if entry["kind"] != kind:
            raise _unknown(ref, kind, repr(ref), f"{ref!r} is a bundled {entry['kind']} catalog, not {kind}")
        return bundled_dir() / entry["file"], None, bundled_provenance(ref), True
    if ref.lower() == "sheet":
        raise _unknown(ref, kind, "'sheet'", "'sheet' means the workbook's own sheet; the workbook reader handles it")
    file_part, _, sheet = ref.partition("#")
    path = Path(file_part)
    looks_like_path = path.suffix.lower() in TABLE_SUFFIXES or "/" in ref or "\\" in ref
    if not looks_like_path:
        raise _unknown(ref, kind, repr(ref), f"no bundled {kind} catalog is called {ref!r}")
    if not path.is_absolute() and base_dir is not None:
        path = Path(base_dir) / path
    if not path.is_file():
        raise InputError([Problem(PROJECT_KEYS[kind], str(path), "an existing .csv or .xlsx file", "no such file")])
    return path, sheet or None, _file_provenance(path), False


@lru_cache(maxsize=32)
def _load_bundled(kind: Kind, path: str, source: str) -> tuple[Any, ...]:
    # curated, so no warnings collected; rows without their own source address carry the catalog's
    return _parsed(kind, Path(path), None, source, None, collect=False)


def _parsed(
    kind: Kind, path: Path, sheet: str | None, source: str, warnings: list[str] | None, collect: bool
) -> tuple[Any, ...]:
    """The specs of a catalog file, from the on-disk cache of parsed catalogs or parsed and validated.

    ``catalogs.cache``: keyed by the file's bytes and the parsing code; a hit returns the specs
    and the warnings of the parse that stored them (added to ``warnings`` in the same order), and
    imports neither pydantic nor pint. A miss parses as without the cache (same specs, same
    errors, the warnings found so far added to ``warnings`` also when the table has errors) and
    stores a successful parse. ``collect`` False (bundled catalogs) parses without warnings.
    """
    from servosize.catalogs import cache

    entry = cache.entry(kind, path, sheet, source, collect)
    if entry is not None:
        hit = entry.load()
        if hit is not None:
            if warnings is not None:
                warnings.extend(hit[1])
            return hit[0]
    found: list[str] | None = [] if collect else None
    try:
        header, rows, label = read_table(path, kind, sheet)
        items = FROM_TABLE[kind](header, rows, label, warnings=found)
    finally:
        if warnings is not None and found:
            warnings.extend(found)
    if source:
        items = tuple(item if item.source else replace(item, source=source) for item in items)
    if entry is not None:
        entry.store(items, found or [])
    return items


@lru_cache(maxsize=64)
def _sha256_cached(path: str, size: int, mtime_ns: int) -> str:
    import hashlib

    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def file_sha256(path: Path) -> str:
    """SHA-256 (hex) of a file's bytes, cached by path, size and modification time."""
    st = Path(path).stat()
    return _sha256_cached(str(Path(path).resolve()), st.st_size, st.st_mtime_ns)


def table_sha256(header: Sequence[Any], rows: Sequence[Sequence[Any]]) -> str:
    """SHA-256 (hex) of a table's cells written as UTF-8 CSV (``csv`` default dialect, ``\\n`` rows).

    The identity of a catalog read from a workbook sheet (``Project`` value ``sheet``). Cells are
    normalised so that the hash follows the values, not how a reader returns them: a number as
    ``repr(float(x))`` (5 and 5.0 alike), a blank as empty, trailing blank cells and blank rows
    dropped.
    """
    import hashlib
    import io

    def cell(v: Any) -> str:
        if _blank(v):
            return ""
        if isinstance(v, int | float) and not isinstance(v, bool):
            return repr(float(v))
        return str(v)

    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    for row in (header, *rows):
        cells = [cell(v) for v in row]
        while cells and not cells[-1]:
            cells.pop()
        if cells:
            writer.writerow(cells)
    return hashlib.sha256(buf.getvalue().encode("utf-8")).hexdigest()


def _identified(provenance: Provenance, ref: str, path: Path, sheet: str | None, is_bundled: bool) -> Provenance:
    """The provenance with the catalog's identity: reference, file and the file's SHA-256."""
    shown = f"catalogs/{path.name}" if is_bundled else str(path)
    try:
        digest = file_sha256(path)
    except OSError:  # read_table reports an unreadable file; the identity then stays unknown
        digest = ""
    return replace(
        provenance,
        name=ref,
        file=shown + (f"#{sheet}" if sheet else ""),
        sha256=digest,
        hash_of="file" if digest else "",
    )


def _load(
    ref: str, kind: Kind, base_dir: Path | None, warnings: list[str] | None = None
) -> tuple[tuple[Any, ...], Provenance]:
    path, sheet, provenance, is_bundled = _resolve(ref, kind, base_dir)
    if is_bundled:  # curated; tests hold them free of plausibility warnings
        items = _load_bundled(kind, str(path), provenance.source)
        return items, _identified(provenance, str(ref).strip(), path, None, True)
    items = _parsed(kind, path, sheet, "", warnings, collect=True)
    return items, _identified(provenance, str(ref).strip(), path, sheet, False)


def load_motors(
    ref: str, base_dir: Path | None = None, warnings: list[str] | None = None
) -> tuple[tuple[MotorSpec, ...], Provenance]:
    """Load a motor catalog by bundled name or by path.

    Parameters
    ----------
    ref : str
        A bundled name (``bundled("motors")``), or a ``.csv`` / ``.xlsx`` path (relative
        paths against ``base_dir``); ``file.xlsx#Sheet`` picks a sheet (default ``Motors``).
    base_dir : Path, optional
        Folder relative paths are resolved against (the workbook's folder).
    warnings : list of str, optional
        Receives, for a catalog file, unknown columns and implausible values
        (``catalogs.plausibility``: a column whose values do not fit its unit, with the likely unit).

    Returns
    -------
    (tuple of MotorSpec, Provenance)
        A file catalog takes its provenance from ``<file stem>.toml`` beside it, if any.

    Raises
    ------
    InputError
        Unknown name (listing the valid ones), missing file, or problems in the table.
    """
    return _load(ref, "motors", base_dir, warnings)


def load_gearboxes(
    ref: str, base_dir: Path | None = None, warnings: list[str] | None = None
) -> tuple[tuple[GearboxSpec, ...], Provenance]:
    """Load a gearbox catalog by bundled name or by path (see ``load_motors``)."""
    return _load(ref, "gearboxes", base_dir, warnings)


def load_inverters(
    ref: str, base_dir: Path | None = None, warnings: list[str] | None = None
) -> tuple[tuple[InverterSpec, ...], Provenance]:
    """Load an inverter catalog by bundled name or by path (see ``load_motors``)."""
    return _load(ref, "inverters", base_dir, warnings)


def load_catalogs(
    motors: str | None = None,
    gearboxes: str | None = None,
    inverters: str | None = None,
    base_dir: Path | None = None,
) -> Catalogs:
    """The three catalogs of a project (None: the bundled default), all problems at once."""
    problems: list[Problem] = []
    loaded: dict[str, tuple[tuple[Any, ...], Provenance]] = {}
    for kind, ref in (("motors", motors), ("gearboxes", gearboxes), ("inverters", inverters)):
        try:
            loaded[kind] = _load(ref or default_catalog(kind), kind, base_dir)  # type: ignore[arg-type]
        except InputError as exc:
            problems.extend(exc.problems)
    if problems:
        raise InputError(problems)
    return Catalogs(
        motors=loaded["motors"][0],
        gearboxes=loaded["gearboxes"][0],
        inverters=loaded["inverters"][0],
        motor_provenance=loaded["motors"][1],
        gearbox_provenance=loaded["gearboxes"][1],
        inverter_provenance=loaded["inverters"][1],
    )
