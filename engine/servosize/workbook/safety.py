"""Hostile and broken files: checks made on the zip archive BEFORE openpyxl parses any XML.

An ``.xlsx`` is a zip of XML parts. Before openpyxl sees it, the reader

- refuses what is not a zip, an old binary ``.xls`` / an encrypted workbook (OLE
  compound files), a ``.xlsb``, or a zip without ``[Content_Types].xml`` and a workbook
  part, with one clear problem naming the file;
- bounds the archive (``ArchiveLimits``): the file size, the number of entries, the total
  uncompressed size declared by the central directory (Python's ``zipfile`` never inflates
  an entry past its declared size, so the declared sizes bound the memory), and the
  compression ratio of every entry above ``ratio_floor_bytes`` (a zip bomb inflates
  kilobytes into gigabytes);
- streams every XML part once, in chunks, and refuses a part that declares a DTD or an
  entity (``<!DOCTYPE``, ``<!ENTITY``: billion laughs, quadratic blow-up, external
  entities). OOXML never needs either. defusedxml, which openpyxl uses for every XML
  part when it is installed, is the second line of defence (``require_defusedxml``);
- maps sheet names to their worksheet parts and scans a worksheet part (``scan_sheet``)
  with a defused expat stream for the extent of its content and for formula cells that
  carry no cached value (openpyxl's ``data_only`` mode returns those as blanks).

Macros (``xl/vbaProject.bin``) are never loaded (openpyxl ``keep_vba=False``) and never run;
their presence is reported as a warning.
"""

from __future__ import annotations

import codecs
import posixpath
import zipfile
from dataclasses import dataclass, field
from typing import IO
from xml.parsers import expat

from defusedxml import DTDForbidden, EntitiesForbidden, ExternalReferenceForbidden
from defusedxml import ElementTree as SafeET

from servosize.errors import InputError, Problem

_MAIN = "{http://schemas.openxmlformats.org/spreadsheetml/2006/main}"
_REL = "{http://schemas.openxmlformats.org/package/2006/relationships}"
_R_ID = "{http://schemas.openxmlformats.org/officeDocument/2006/relationships}id"
_OLE_MAGIC = b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1"
_XML_SUFFIXES = (".xml", ".rels", ".vml")
_DANGER = (b"<!DOCTYPE", b"<!ENTITY")
_CHUNK = 1 << 16


@dataclass(frozen=True)
class ArchiveLimits:
    """Bounds on an intake workbook, far above any real one.

    Attributes
    ----------
    max_file_bytes : int
        Size of the file on disk. [byte]
    max_entries : int
        Number of zip entries.
    max_total_uncompressed : int
        Sum of the declared uncompressed sizes. [byte]
    max_ratio : float
        Largest uncompressed / compressed size of an entry larger than ``ratio_floor_bytes``.
    ratio_floor_bytes : int
        Entries up to this size may have any ratio (they cannot hurt). [byte]
    max_part_bytes : int
        Largest XML part parsed whole (workbook.xml, its relationships). [byte]
    max_rows, max_cols : int
        Extent of the content of one worksheet that the reader accepts.
    """

    max_file_bytes: int = 64 * 1024 * 1024
    max_entries: int = 4096
    max_total_uncompressed: int = 128 * 1024 * 1024
    max_ratio: float = 200.0
    ratio_floor_bytes: int = 1024 * 1024
    max_part_bytes: int = 16 * 1024 * 1024
    max_rows: int = 100_000
    max_cols: int = 64


@dataclass(frozen=True)
class ArchiveInfo:
    """What ``inspect_archive`` learnt about a workbook.

    Attributes
    ----------
    sheet_parts : dict of str to str
        Worksheet title -> zip entry of its XML part (chartsheets map to ``""``).
    has_macros : bool
        Whether the archive holds a VBA project (never loaded).
    warnings : tuple of str
        Messages for ``ProjectSpec.warnings``.
    """

    sheet_parts: dict[str, str]
    has_macros: bool = False
    warnings: tuple[str, ...] = ()


@dataclass
class SheetScan:
    """Extent and formula cells of one worksheet part (``scan_sheet``).

    Attributes
    ----------
    max_row, max_col : int
        Last row and column (1-based) holding a value, an inline string or a formula;
        0 for an empty sheet.
    missing_cache : dict of (int, int) to str
        ``(row, col)`` -> formula text, for formula cells saved without a cached value.
    beyond : tuple of (int, int) or None
        First cell found beyond the limits, if any.
    """

    max_row: int = 0
    max_col: int = 0
    missing_cache: dict[tuple[int, int], str] = field(default_factory=dict)
    beyond: tuple[int, int] | None = None


def _fail(place: str, found: str, expected: str, message: str) -> InputError:
    return InputError([Problem(place=place, found=found, expected=expected, message=message)])


def require_defusedxml() -> None:
    """Refuse to read workbooks if openpyxl does not parse XML through defusedxml.

    openpyxl switches defusedxml on when it is importable and the environment variable
    ``OPENPYXL_DEFUSEDXML`` is not ``False``; servosize depends on defusedxml, so only that
    variable can switch it off.

    Raises
    ------
    RuntimeError
        If openpyxl was imported with defusedxml disabled (a configuration error, not
        a user's mistake).
    """
    import openpyxl

    if not getattr(openpyxl, "DEFUSEDXML", False):
        raise RuntimeError(
            "openpyxl is not using defusedxml (is OPENPYXL_DEFUSEDXML=False set?); "
            "servosize refuses to parse workbooks without it"
        )


def _sniff(fh: IO[bytes], place: str) -> None:
    head = fh.read(8)
    fh.seek(0)
    if head.startswith(_OLE_MAGIC):
        raise _fail(
            place,
            "an OLE compound file (legacy .xls, or a password-protected workbook)",
            "an .xlsx or .xlsm workbook (Office Open XML)",
            "save the workbook as .xlsx without a password",
        )
    if not head.startswith(b"PK"):
        raise _fail(place, "a file that is not a zip archive", "an .xlsx or .xlsm workbook", "not an xlsx workbook")


def _check_entries(zf: zipfile.ZipFile, limits: ArchiveLimits, place: str) -> None:
    infos = zf.infolist()
    if len(infos) > limits.max_entries:
        raise _fail(place, f"{len(infos)} zip entries", f"at most {limits.max_entries}", "refused: too many entries")
    total = 0
    for info in infos:
        total += info.file_size
        if info.file_size > limits.ratio_floor_bytes:
            ratio = info.file_size / max(info.compress_size, 1)
            if ratio > limits.max_ratio:
                raise _fail(
                    place,
                    f"entry {info.filename[:80]!r} inflating {info.compress_size} bytes to {info.file_size}",
                    f"a compression ratio of at most {limits.max_ratio:g}",
                    "refused: looks like a zip bomb",
                )
        if info.flag_bits & 0x1:
            raise _fail(place, f"encrypted zip entry {info.filename[:80]!r}", "an unencrypted workbook", "encrypted")
    if total > limits.max_total_uncompressed:
        raise _fail(
            place,
            f"{total} bytes uncompressed",
            f"at most {limits.max_total_uncompressed} bytes",
            "refused: the workbook inflates to more than the reader accepts",
        )


def _scan_for_dtd(zf: zipfile.ZipFile, info: zipfile.ZipInfo, place: str) -> None:
    """Stream one XML part and refuse a DTD or entity declaration."""
    with zf.open(info) as fh:
        first = fh.read(_CHUNK)
        decoder = None
        if first[:2] in (codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE) or first[:4] in (
            codecs.BOM_UTF32_LE,
            codecs.BOM_UTF32_BE,
        ):
            enc = "utf-32" if first[:4] in (codecs.BOM_UTF32_LE, codecs.BOM_UTF32_BE) else "utf-16"
            decoder = codecs.getincrementaldecoder(enc)(errors="replace")
        tail = b""
        chunk = first
        while chunk:
            data = decoder.decode(chunk).encode("utf-8") if decoder else chunk
            window = tail + data
            for marker in _DANGER:
                if marker in window:
                    raise _fail(
                        f"{place} ({info.filename[:80]})",
                        f"an XML part declaring {marker.decode()[2:]}",
                        "XML without DTDs or entity declarations (OOXML never needs them)",
                        "refused: entity expansion attack (billion laughs) or external entities",
                    )
            tail = window[-16:]
            chunk = fh.read(_CHUNK)


def _read_part(zf: zipfile.ZipFile, name: str, limits: ArchiveLimits, place: str) -> bytes | None:
    try:
        info = zf.getinfo(name)
    except KeyError:
        return None
    if info.file_size > limits.max_part_bytes:
        raise _fail(place, f"{name} of {info.file_size} bytes", f"at most {limits.max_part_bytes}", "part too large")
    return zf.read(info)


def _resolve(base_dir: str, target: str) -> str:
    if target.startswith("/"):
        return target.lstrip("/")
    return posixpath.normpath(posixpath.join(base_dir, target))


def _sheet_map(zf: zipfile.ZipFile, limits: ArchiveLimits, place: str) -> dict[str, str]:
    root_rels = _read_part(zf, "_rels/.rels", limits, place)
    workbook_part = "xl/workbook.xml"
    if root_rels is not None:
        for rel in SafeET.fromstring(root_rels).iter(f"{_REL}Relationship"):
            if rel.get("Type", "").endswith("/officeDocument"):
                workbook_part = _resolve("", rel.get("Target", workbook_part))
    if workbook_part.lower().endswith(".bin"):
        raise _fail(place, "a binary workbook (.xlsb)", "an .xlsx or .xlsm workbook", "save the workbook as .xlsx")
    wb_xml = _read_part(zf, workbook_part, limits, place)
    if wb_xml is None or "[Content_Types].xml" not in zf.namelist():
        raise _fail(
            place, "a zip archive without a workbook part", "an .xlsx or .xlsm workbook", "not an xlsx workbook"
        )
    base = posixpath.dirname(workbook_part)
    rels_xml = _read_part(zf, posixpath.join(base, "_rels", posixpath.basename(workbook_part) + ".rels"), limits, place)
    targets: dict[str, tuple[str, str]] = {}
    if rels_xml is not None:
        for rel in SafeET.fromstring(rels_xml).iter(f"{_REL}Relationship"):
            targets[rel.get("Id", "")] = (rel.get("Type", ""), _resolve(base, rel.get("Target", "")))
    sheets: dict[str, str] = {}
    for sheet in SafeET.fromstring(wb_xml).iter(f"{_MAIN}sheet"):
        kind, part = targets.get(sheet.get(_R_ID, ""), ("", ""))
        sheets[sheet.get("name", "")] = part if kind.endswith("/worksheet") else ""
    return sheets


def inspect_archive(fh: IO[bytes], place: str, limits: ArchiveLimits | None = None) -> ArchiveInfo:
    """Check a workbook archive before any XML reaches openpyxl.

    Parameters
    ----------
    fh : binary file object
        The workbook, opened for reading (seekable).
    place : str
        The file's name, the place of every problem found here.
    limits : ArchiveLimits, optional
        Bounds; the defaults suit any real intake workbook.

    Returns
    -------
    ArchiveInfo

    Raises
    ------
    InputError
        Not an xlsx, over a limit, or an XML part declaring a DTD or entities.
    """
    limits = limits or ArchiveLimits()
    _sniff(fh, place)
    try:
        zf = zipfile.ZipFile(fh)
    except (zipfile.BadZipFile, OSError, ValueError) as exc:
        raise _fail(
            place, f"a damaged zip archive ({exc})", "an .xlsx or .xlsm workbook", "not an xlsx workbook"
        ) from None
    with zf:
        _check_entries(zf, limits, place)
        has_macros = False
        try:
            for info in zf.infolist():
                name = info.filename.lower()
                if name.endswith("vbaproject.bin"):
                    has_macros = True
                if name.endswith(_XML_SUFFIXES):
                    _scan_for_dtd(zf, info, place)
            sheets = _sheet_map(zf, limits, place)
        except InputError:
            raise
        except Exception as exc:  # damaged deflate stream, bad CRC, malformed XML, defusedxml refusal
            raise _fail(
                place,
                f"a damaged archive ({type(exc).__name__}: {str(exc)[:120]})",
                "a readable xlsx workbook",
                "not a readable xlsx workbook",
            ) from None
    warnings = ("the workbook contains macros (xl/vbaProject.bin): ignored, never loaded or run",) if has_macros else ()
    return ArchiveInfo(sheet_parts=sheets, has_macros=has_macros, warnings=warnings)


def _col_index(ref: str) -> tuple[int, int]:
    letters = 0
    col = 0
    for ch in ref:
        if "A" <= ch <= "Z":
            col = col * 26 + (ord(ch) - 64)
            letters += 1
        elif "a" <= ch <= "z":
            col = col * 26 + (ord(ch) - 96)
            letters += 1
        else:
            break
    row = int(ref[letters:]) if ref[letters:].isdigit() else 0
    return row, col


def scan_sheet(zf: zipfile.ZipFile, part: str, limits: ArchiveLimits | None = None) -> SheetScan:
    """Stream one worksheet part: the extent of its content and its formulas without cache.

    Parameters
    ----------
    zf : zipfile.ZipFile
        The workbook (already checked by ``inspect_archive``).
    part : str
        The worksheet's zip entry (``xl/worksheets/sheet1.xml``).
    limits : ArchiveLimits, optional
        ``max_rows`` and ``max_cols`` stop the scan at the first cell beyond them.

    Returns
    -------
    SheetScan

    Notes
    -----
    An expat stream with constant memory (no tree is built), about three times faster
    than ``iterparse``. It is defused as defusedxml defuses expat: a DOCTYPE, an entity
    declaration or an external entity reference raises ``defusedxml.DTDForbidden`` /
    ``EntitiesForbidden`` / ``ExternalReferenceForbidden`` (``inspect_archive`` has already
    refused such parts; this is the second line). A cell without a cached value is a
    ``<c>`` with an ``<f>`` child and no (or an empty) ``<v>``, unless its type is a string.
    """
    limits = limits or ArchiveLimits()
    out = SheetScan()
    parser = expat.ParserCreate()
    parser.buffer_text = True
    row_idx = 0
    col_idx = 0
    cell = (0, 0)
    cell_type = "n"
    has_f = has_value = in_v = in_f = False
    formula: list[str] = []

    def doctype(name: str, *args: object) -> None:
        raise DTDForbidden(name, None, None)

    def entity(name: str, *args: object) -> None:
        raise EntitiesForbidden(name, None, None, None, None, None)

    def external(context: str, base: str | None, sysid: str | None, pubid: str | None) -> None:
        raise ExternalReferenceForbidden(context, base, sysid, pubid)

    def start(name: str, attrs: dict[str, str]) -> None:
        nonlocal row_idx, col_idx, cell, cell_type, has_f, has_value, in_v, in_f
        local = name.rpartition(":")[2]
        if local == "c":
            ref = attrs.get("r")
            if ref:
                row, col = _col_index(ref)
                row = row or row_idx
            else:
                row, col = row_idx, col_idx + 1
            col_idx = col
            cell = (row, col)
            cell_type = attrs.get("t", "n")
            has_f = has_value = False
            formula.clear()
        elif local == "row":
            r = attrs.get("r")
            row_idx = int(r) if r and r.isdigit() else row_idx + 1
            col_idx = 0
        elif local == "v":
            in_v = True
        elif local == "f":
            has_f = in_f = True
            if attrs.get("t") == "shared":
                formula.append("shared formula ")
        elif local == "is":
            has_value = True

    def end(name: str) -> None:
        nonlocal in_v, in_f
        local = name.rpartition(":")[2]
        if local == "c":
            if has_f or has_value:
                row, col = cell
                if row > limits.max_rows or col > limits.max_cols:
                    out.beyond = cell
                    raise _Stop
                if row > out.max_row:
                    out.max_row = row
                if col > out.max_col:
                    out.max_col = col
                if has_f and not has_value and cell_type not in ("str", "inlineStr", "s"):
                    out.missing_cache[cell] = "".join(formula)[:120]
        elif local == "v":
            in_v = False
        elif local == "f":
            in_f = False

    def text(data: str) -> None:
        nonlocal has_value
        if in_v:
            has_value = has_value or bool(data)
        elif in_f and sum(map(len, formula)) < 120:
            formula.append(data)

    parser.StartDoctypeDeclHandler = doctype
    parser.EntityDeclHandler = entity
    parser.UnparsedEntityDeclHandler = entity
    parser.ExternalEntityRefHandler = external
    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.CharacterDataHandler = text
    with zf.open(part) as src:
        try:
            parser.ParseFile(src)
        except _Stop:
            pass
    return out


class _Stop(Exception):
    """Ends a scan at the first cell beyond the limits."""
