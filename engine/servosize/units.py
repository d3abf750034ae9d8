"""Units at the edges: headers such as ``J_m [kg cm^2]`` parsed with pint, values to SI.

One pint application registry for the whole process (``pint.set_application_registry``),
so that quantities pickle across processes and Dask workers. It is built on first use,
not at import (``servosize --help`` and modules that only split headers never pay for it),
from pint's own on-disk cache of its parsed definition file (``cache_folder``; about
0.3 s less per process, bench/RESULTS.md), falling back to an uncached registry when the
user cache folder cannot be written.
"""

from __future__ import annotations

import re
import sys
from functools import lru_cache
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pint


@lru_cache(maxsize=1)
def registry() -> pint.UnitRegistry:
    """The process-wide pint registry, built once on first use.

    Returns
    -------
    pint.UnitRegistry
        With ``autoconvert_offset_to_baseunit``; also pint's application registry.
    """
    pint = _import_pint()
    cache = _cache_folder()
    try:
        ureg = pint.UnitRegistry(autoconvert_offset_to_baseunit=True, cache_folder=cache)
    except Exception:  # an unwritable or damaged cache must never stop a run: parse the definitions
        ureg = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
    pint.set_application_registry(ureg)
    return ureg


def _cache_folder() -> str | None:
    """pint's definition cache under the user cache folder (``$XDG_CACHE_HOME``), or None.

    ``SERVOSIZE_NO_UNIT_CACHE`` set to anything turns the cache off.
    """
    from servosize.user_cache import private_folder  # pint's cache holds pickles: a private folder only

    folder = private_folder("pint", "SERVOSIZE_NO_UNIT_CACHE")
    return None if folder is None else str(folder)


def _import_pint() -> Any:
    """Import pint without its optional Dask hook.

    ``pint.compat`` imports ``dask.base`` whenever Dask is installed (it is, for the batch
    service), about 0.1 s for a ``servosize run`` that never uses Dask. A ``None`` entry in
    ``sys.modules`` makes ``importlib.util.find_spec("dask")`` answer None (documented import
    system behaviour), so pint sees no Dask; the entry is removed at once, and servosize never
    hands pint a Dask array. When Dask is already imported (batch on a cluster) nothing changes.
    """
    if "pint" in sys.modules or "dask" in sys.modules:
        import pint

        return pint
    sys.modules["dask"] = None  # type: ignore[assignment]
    try:
        import pint
    finally:
        if sys.modules.get("dask", 0) is None:
            del sys.modules["dask"]
    return pint


def __getattr__(name: str) -> Any:
    """``servosize.units.ureg``: the registry, built on first access (see ``registry``)."""
    if name == "ureg":
        return registry()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


_HEADER = re.compile(r"^\s*(?P<name>[^\[\]]*?)\s*(?:\[(?P<unit>[^\[\]]*)\])?\s*$")

# Dimensions by name, as pint writes them.
DIMENSIONLESS = "dimensionless"

MAGNITUDE_MAX = 1e12
"""Largest magnitude of an input number (in its unit, or SI for catalogs) that is taken as meant.

Beyond it a value is an input error, not a number to compute with: no servo axis has a
torque, speed, ratio, inertia or length of 1e12 in any unit, and values such as 1e300
overflow to inf in the squares and products of the sizing (eq. 4.1, 4.3)."""
MAGNITUDE_MIN = 1e-15
"""Smallest magnitude of a quantity that must be positive (inertia, ratio, efficiency, ...).

Only applied to positive quantities: a position or time computed by a formula may be 1e-17
instead of 0, but a rotor inertia of 1e-300 kg m^2 is a typing error (and overflows eq. 4.13)."""


def absurd_magnitude(x: float, positive: bool = False) -> bool:
    """Whether ``x`` is outside the magnitudes an input may have (``MAGNITUDE_MAX``, ``MAGNITUDE_MIN``).

    Parameters
    ----------
    x : float
        A finite input value.
    positive : bool
        The quantity must be positive: a non-zero magnitude below ``MAGNITUDE_MIN`` is absurd too.

    Returns
    -------
    bool
    """
    return abs(x) > MAGNITUDE_MAX or (positive and 0 < abs(x) < MAGNITUDE_MIN)


def magnitude_text(positive: bool = False) -> str:
    """What ``absurd_magnitude`` accepts, for messages."""
    low = f"at least {MAGNITUDE_MIN:g} and " if positive else ""
    return f"a magnitude {low}at most {MAGNITUDE_MAX:g}"


DIMENSIONS: dict[str, str] = {
    "time": "[time]",
    "length": "[length]",
    "angle": DIMENSIONLESS,
    "mass": "[mass]",
    "inertia": "[mass] * [length] ** 2",
    "torque": "[mass] * [length] ** 2 / [time] ** 2",
    "force": "[mass] * [length] / [time] ** 2",
    "speed": "1 / [time]",
    "current": "[current]",
    "resistance": "[mass] * [length] ** 2 / [current] ** 2 / [time] ** 3",
    "power": "[mass] * [length] ** 2 / [time] ** 3",
    "frequency": "1 / [time]",
    "acceleration": "[length] / [time] ** 2",
}


class UnitProblem(ValueError):
    """A unit that pint cannot parse or that has the wrong dimension."""


_UNIT_CHARS = re.compile(r"^[A-Za-z0-9µΩ°%/*^·²³.,()\s_\-]*$")
_BIG_POWER = re.compile(r"(\^|\*\*)\s*[-+]?\s*\(?\s*(\d{3,}|\d+\s*(\^|\*\*))")
_NUMERIC_BASE = re.compile(r"[\d.)]\s*(\^|\*\*)")  # only unit names take exponents: no 9^99, no (..)^2
MAX_UNIT_CHARS = 40
_NM_ALIAS = re.compile(r"(?<![A-Za-z])([kmµu]?)Nm(?![A-Za-z])")
_REV_ALIAS = re.compile(r"(?<![A-Za-z])rev(?![A-Za-z])")


def expand_aliases(unit: str) -> str:
    """The unit aliases engineers write, spelled for pint (docs/intake.md); the only alias table.

    ``Nm``, ``kNm``, ``mNm``, ``µNm`` -> ``N*m`` with the prefix (pint alone reads ``Nm`` as
    nanometres); ``rev`` -> ``revolution``. Other text is returned unchanged.
    """
    return _REV_ALIAS.sub("revolution", _NM_ALIAS.sub(lambda m: f"{m.group(1)}N*m", unit))


def check_unit_text(text: str) -> None:
    """Refuse unit texts that could make pint work hard (``9^9^9`` would not terminate).

    Raises
    ------
    UnitProblem
        Longer than ``MAX_UNIT_CHARS``, characters no unit uses, an exponent with three
        digits or more, a chained exponent, or an exponent on a number or a parenthesis.
    """
    if len(text) > MAX_UNIT_CHARS:
        raise UnitProblem(f"a unit of at most {MAX_UNIT_CHARS} characters")
    if not _UNIT_CHARS.match(text) or _BIG_POWER.search(text) or _NUMERIC_BASE.search(text):
        raise UnitProblem(f"'{text[:MAX_UNIT_CHARS]}' is not a unit")


def split_header(text: str) -> tuple[str, str | None]:
    """Split ``"J_m [kg cm^2]"`` into ``("J_m", "kg cm^2")``; no brackets gives ``None``."""
    m = _HEADER.match(str(text))
    if not m:
        return str(text).strip(), None
    unit = m.group("unit")
    return m.group("name").strip(), (unit.strip() if unit is not None else None)


def _cleaned(unit: str) -> str:
    """The unit text as given to pint: aliases expanded (docs/intake.md), ², · and Ω spelled out."""
    # Aliases engineers write: Nm, kNm, mNm (pint alone reads Nm as nanometres), rev.
    return expand_aliases(unit).strip().replace("²", "^2").replace("·", " ").replace("Ω", "ohm")


@lru_cache(maxsize=512)
def _parse(unit: str) -> pint.Quantity:
    ureg = registry()
    check_unit_text(unit)  # before pint: it evaluates arithmetic, and 9^9^9 never returns
    cleaned = _cleaned(unit)
    if cleaned in ("", "-", "1"):
        return ureg.Quantity(1.0)
    try:
        q = ureg.parse_expression(cleaned)
    except Exception as exc:  # pint raises several types for bad input
        raise UnitProblem(f"'{unit}' is not a unit pint understands") from exc
    if not isinstance(q, ureg.Quantity):  # a bare number
        return ureg.Quantity(float(q))
    return q


def factor_to_si(unit: str, dimension: str) -> float:
    """Factor that turns a value in ``unit`` into SI, checking ``dimension``.

    Parameters
    ----------
    unit : str
        A unit pint parses (``"kg cm^2"``, ``"rpm"``, ``"deg"``, ``"%"``).
    dimension : str
        A pint dimensionality string or a key of ``DIMENSIONS``.

    Returns
    -------
    float
        Multiply a value in ``unit`` by this to get SI (radians for angles).

    Raises
    ------
    UnitProblem
        If the unit does not parse or has another dimension.
    """
    common = _common_factor(unit, dimension)
    if common is not None:
        return common
    return _pint_factor_to_si(unit, dimension)


def _pint_factor_to_si(unit: str, dimension: str) -> float:
    """``factor_to_si`` computed by pint (every unit, and the wording of every problem)."""
    dim = DIMENSIONS.get(dimension, dimension)
    q = _parse(unit)
    ureg = registry()
    if dimension == "speed" and _radian_power(q) != 1:
        # pint treats the radian as dimensionless, so "1/min" or "Hz" would pass as an angular
        # speed 2 pi too small. A datasheet's "1/min" means rev/min; make the user say so.
        raise UnitProblem(f"'{unit}' names no angle: write an angular speed such as rpm, rev/min, deg/s or rad/s")
    want = ureg.get_dimensionality(dim) if dim != DIMENSIONLESS else ureg.dimensionless.dimensionality
    if q.dimensionality != want:
        raise UnitProblem(f"'{unit}' is not a unit of {dimension}")
    return float(q.to_base_units().magnitude) if dim != DIMENSIONLESS else float(q.to(ureg.dimensionless).magnitude)


# --------------------------------------------------------------------------- common units without pint
# The units engineers and catalogs write most, as ``_cleaned`` spells them: (factor to SI as
# ``_pint_factor_to_si`` returns it, pint's dimensionality as (base, exponent) pairs, exponent of
# the radian in the root units). A run whose units are all here never imports pint nor builds its
# registry (about 0.3 s of a cold process, issue 16). tests/test_units.py checks every entry
# against pint bit for bit (g/cm^3 is 999.9999999999999 there, so the values are pint's, not
# hand-written) and that every dimension string of the engine parses as pint parses it; any
# other unit, and every problem, goes to pint.
_Dims = tuple[tuple[str, int], ...]
_COMMON_UNITS: dict[str, tuple[float, _Dims, int]] = {
    "s": (1.0, (("[time]", 1),), 0),
    "ms": (0.001, (("[time]", 1),), 0),
    "us": (1e-06, (("[time]", 1),), 0),
    "min": (60.0, (("[time]", 1),), 0),
    "h": (3600.0, (("[time]", 1),), 0),
    "m": (1.0, (("[length]", 1),), 0),
    "mm": (0.001, (("[length]", 1),), 0),
    "cm": (0.01, (("[length]", 1),), 0),
    "um": (1e-06, (("[length]", 1),), 0),
    "µm": (1e-06, (("[length]", 1),), 0),
    "km": (1000.0, (("[length]", 1),), 0),
    "rad": (1.0, (), 1),
    "deg": (0.017453292519943295, (), 1),
    "revolution": (6.283185307179586, (), 1),
    "arcmin": (0.00029088820866572163, (), 1),
    "kg": (1.0, (("[mass]", 1),), 0),
    "g": (0.001, (("[mass]", 1),), 0),
    "t": (1000.0, (("[mass]", 1),), 0),
    "kg m^2": (1.0, (("[length]", 2), ("[mass]", 1)), 0),
    "kg cm^2": (0.0001, (("[length]", 2), ("[mass]", 1)), 0),
    "kg mm^2": (1e-06, (("[length]", 2), ("[mass]", 1)), 0),
    "g cm^2": (1.0000000000000001e-07, (("[length]", 2), ("[mass]", 1)), 0),
    "g mm^2": (1e-09, (("[length]", 2), ("[mass]", 1)), 0),
    "N m": (1.0, (("[length]", 2), ("[mass]", 1), ("[time]", -2)), 0),
    "N*m": (1.0, (("[length]", 2), ("[mass]", 1), ("[time]", -2)), 0),
    "kN*m": (1000.0, (("[length]", 2), ("[mass]", 1), ("[time]", -2)), 0),
    "mN*m": (0.001, (("[length]", 2), ("[mass]", 1), ("[time]", -2)), 0),
    "N cm": (0.01, (("[length]", 2), ("[mass]", 1), ("[time]", -2)), 0),
    "N mm": (0.001, (("[length]", 2), ("[mass]", 1), ("[time]", -2)), 0),
    "N": (1.0, (("[length]", 1), ("[mass]", 1), ("[time]", -2)), 0),
    "kN": (1000.0, (("[length]", 1), ("[mass]", 1), ("[time]", -2)), 0),
    "mN": (0.001, (("[length]", 1), ("[mass]", 1), ("[time]", -2)), 0),
    "rpm": (0.10471975511965977, (("[time]", -1),), 1),
    "rad/s": (1.0, (("[time]", -1),), 1),
    "deg/s": (0.017453292519943295, (("[time]", -1),), 1),
    "revolution/min": (0.10471975511965977, (("[time]", -1),), 1),
    "revolution/s": (6.283185307179586, (("[time]", -1),), 1),
    "krpm": (104.71975511965977, (("[time]", -1),), 1),
    "A": (1.0, (("[current]", 1),), 0),
    "mA": (0.001, (("[current]", 1),), 0),
    "ohm": (1.0, (("[current]", -2), ("[length]", 2), ("[mass]", 1), ("[time]", -3)), 0),
    "mohm": (0.001, (("[current]", -2), ("[length]", 2), ("[mass]", 1), ("[time]", -3)), 0),
    "W": (1.0, (("[length]", 2), ("[mass]", 1), ("[time]", -3)), 0),
    "kW": (1000.0, (("[length]", 2), ("[mass]", 1), ("[time]", -3)), 0),
    "mW": (0.001, (("[length]", 2), ("[mass]", 1), ("[time]", -3)), 0),
    "Hz": (1.0, (("[time]", -1),), 0),
    "kHz": (1000.0, (("[time]", -1),), 0),
    "m/s^2": (1.0, (("[length]", 1), ("[time]", -2)), 0),
    "mm/s^2": (0.001, (("[length]", 1), ("[time]", -2)), 0),
    "m/s": (1.0, (("[length]", 1), ("[time]", -1)), 0),
    "mm/s": (0.001, (("[length]", 1), ("[time]", -1)), 0),
    "rad/s^2": (1.0, (("[time]", -2),), 1),
    "deg/s^2": (0.017453292519943295, (("[time]", -2),), 1),
    "N m/A": (1.0, (("[current]", -1), ("[length]", 2), ("[mass]", 1), ("[time]", -2)), 0),
    "N*m/A": (1.0, (("[current]", -1), ("[length]", 2), ("[mass]", 1), ("[time]", -2)), 0),
    "N m/A^2": (1.0, (("[current]", -2), ("[length]", 2), ("[mass]", 1), ("[time]", -2)), 0),
    "N*m/A^2": (1.0, (("[current]", -2), ("[length]", 2), ("[mass]", 1), ("[time]", -2)), 0),
    "N m s/rad": (1.0, (("[length]", 2), ("[mass]", 1), ("[time]", -1)), -1),
    "N*m*s/rad": (1.0, (("[length]", 2), ("[mass]", 1), ("[time]", -1)), -1),
    "N s/m": (1.0, (("[mass]", 1), ("[time]", -1)), 0),
    "V": (1.0, (("[current]", -1), ("[length]", 2), ("[mass]", 1), ("[time]", -3)), 0),
    "mV": (0.001, (("[current]", -1), ("[length]", 2), ("[mass]", 1), ("[time]", -3)), 0),
    "V/krpm": (0.00954929658551372, (("[current]", -1), ("[length]", 2), ("[mass]", 1), ("[time]", -2)), -1),
    "V s/rad": (1.0, (("[current]", -1), ("[length]", 2), ("[mass]", 1), ("[time]", -2)), -1),
    "W/A": (1.0, (("[current]", -1), ("[length]", 2), ("[mass]", 1), ("[time]", -3)), 0),
    "W/A^2": (1.0, (("[current]", -2), ("[length]", 2), ("[mass]", 1), ("[time]", -3)), 0),
    "W/rpm": (9.549296585513721, (("[length]", 2), ("[mass]", 1), ("[time]", -2)), -1),
    "kW s": (1000.0, (("[length]", 2), ("[mass]", 1), ("[time]", -2)), 0),
    "J": (1.0, (("[length]", 2), ("[mass]", 1), ("[time]", -2)), 0),
    "uF": (1e-06, (("[current]", 2), ("[length]", -2), ("[mass]", -1), ("[time]", 4)), 0),
    "µF": (1e-06, (("[current]", 2), ("[length]", -2), ("[mass]", -1), ("[time]", 4)), 0),
    "mH": (0.001, (("[current]", -2), ("[length]", 2), ("[mass]", 1), ("[time]", -2)), 0),
    "H": (1.0, (("[current]", -2), ("[length]", 2), ("[mass]", 1), ("[time]", -2)), 0),
    "F": (1.0, (("[current]", 2), ("[length]", -2), ("[mass]", -1), ("[time]", 4)), 0),
    "K/W": (1.0, (("[length]", -2), ("[mass]", -1), ("[temperature]", 1), ("[time]", 3)), 0),
    "W/K": (1.0, (("[length]", 2), ("[mass]", 1), ("[temperature]", -1), ("[time]", -3)), 0),
    "J/K": (1.0, (("[length]", 2), ("[mass]", 1), ("[temperature]", -1), ("[time]", -2)), 0),
    "kg/m": (1.0, (("[length]", -1), ("[mass]", 1)), 0),
    "g/m": (0.001, (("[length]", -1), ("[mass]", 1)), 0),
    "kg/m^3": (1.0, (("[length]", -3), ("[mass]", 1)), 0),
    "g/cm^3": (999.9999999999999, (("[length]", -3), ("[mass]", 1)), 0),
    "%": (0.01, (), 0),
    "percent": (0.01, (), 0),
    "-": (1.0, (), 0),
    "1": (1.0, (), 0),
    "": (1.0, (), 0),
}
_DIM_TERM = re.compile(r"\s*(?P<op>[*/])?\s*(?P<base>\[[a-z_]+\]|1)(?:\s*\*\*\s*(?P<exp>\d+))?\s*")


@lru_cache(maxsize=128)
def _dimension_exponents(dimension: str) -> _Dims | None:
    """A pint dimensionality string (``"[mass] * [length] ** 2 / [time] ** 2"``) as sorted
    (base, exponent) pairs, read left to right as pint does; None for any other form."""
    if dimension == DIMENSIONLESS:
        return ()
    exps: dict[str, int] = {}
    pos = 0
    while pos < len(dimension):
        m = _DIM_TERM.match(dimension, pos)
        if m is None or m.end() == pos or (m.group("op") is None) != (pos == 0):
            return None
        if m.group("base") != "1":
            sign = -1 if m.group("op") == "/" else 1
            exps[m.group("base")] = exps.get(m.group("base"), 0) + sign * int(m.group("exp") or 1)
        elif m.group("exp") is not None:
            return None
        pos = m.end()
    return tuple(sorted((k, v) for k, v in exps.items() if v))


def _common_factor(unit: str, dimension: str) -> float | None:
    """``factor_to_si`` from ``_COMMON_UNITS``, or None when pint must decide."""
    check_unit_text(unit)  # the same refusals as the pint path, first
    entry = _COMMON_UNITS.get(_cleaned(unit))
    if entry is None:
        return None
    factor, dims, radian_power = entry
    if dims != _dimension_exponents(DIMENSIONS.get(dimension, dimension)):
        return None  # a wrong dimension: pint words the problem
    if dimension == "speed" and radian_power != 1:
        return None  # "1/min", "Hz" as an angular speed: refused by the pint path
    return factor


def angle_only(unit: str) -> bool | None:
    """Whether ``unit`` is built from angle units only (rad, deg, rev, arcmin), from
    ``_COMMON_UNITS``; None when only pint can tell."""
    entry = _COMMON_UNITS.get(_cleaned(unit))
    if entry is None or _cleaned(unit) in ("", "-", "1", "%", "percent"):
        return None
    return entry[1] == () and entry[2] == 1


def _radian_power(q: pint.Quantity) -> int:
    """Exponent of the radian in ``q``'s root units (rpm, deg/s, rad/s -> 1; 1/min, Hz -> 0)."""
    return int(dict(q.to_root_units()._units).get("radian", 0))


def to_si(value: float, unit: str, dimension: str) -> float:
    """Convert ``value`` in ``unit`` to SI (see ``factor_to_si``)."""
    return float(value) * factor_to_si(unit, dimension)
