"""On-disk cache of parsed, validated catalogs (issue 16): a cold ``servosize run`` skips the parse.

Parsing a catalog costs a new process ~0.1-0.15 s of CPU, mostly importing pydantic and building
its row models (``catalogs.schema``), for the three small thesis catalogs; the specs reload from
this cache in well under a millisecond and pydantic is then not imported at all.

Key (``entry``): the SHA-256 of the exact bytes of the catalog file, its file name and sheet
(they are in the warnings' places), the catalog kind, the source address given to rows without
one (bundled catalogs), whether warnings were collected, servosize's version, ``FORMAT`` and the
SHA-256 of the sources of the modules that compute a catalog (``CODE_MODULES``: the loader, the
pydantic schema, the plausibility checks, the spec classes, the units), so a changed byte of the
file or of that code misses and is parsed and validated in full, with the same errors as
without the cache. Only a successful parse is stored, with its warnings, which a hit shows
again in the same order; a table with errors raises and is never stored.

Format: not executable. A text file ``<key>.json``: line 1 a JSON header (format, key, the
SHA-256 of line 2), line 2 the JSON body (the spec class, its field names, one list of
values per row, the warnings). Values are float, str, bool or None: JSON writes a float
with ``repr``, which reads back bit for bit; before storing, the body is decoded and compared
field by field, type and value, with the parsed specs (``_same``), and stored only if equal.
A file whose header, checksum, class, fields or values do not fit is ignored (a miss) and
written again.

Where: ``$XDG_CACHE_HOME/servosize/catalogs`` under the ownership rule of
``servosize.user_cache`` (this user's folder, not group- or world-writable). Writes are a
temporary file in that folder and ``os.replace`` (no fsync: a cache lost on power failure is
rebuilt, a torn file fails its checksum). At most ``MAX_ENTRIES`` files are kept, oldest
removed first. ``SERVOSIZE_NO_CATALOG_CACHE`` set to anything turns the cache off.

The index of the bundled catalogs (``catalogs/index.toml``, 40 kB of TOML: ~5 ms of tomllib per
process) is kept the same way (``parsed_toml``), keyed by its bytes, ``FORMAT`` and the Python
version (tomllib is the standard library's), stored only when JSON gives it back exactly.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import os
from collections.abc import Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any

from servosize.spec import GearboxSpec, InverterSpec, MotorSpec
from servosize.user_cache import private_folder

__all__ = ["FORMAT", "OFF_ENV", "Entry", "entry", "parsed_toml"]

FORMAT = 1
"""Version of the cache's layout and of what a cached catalog holds; raise it when either changes."""
OFF_ENV = "SERVOSIZE_NO_CATALOG_CACHE"
MAX_ENTRIES = 256
"""Most cached catalogs kept (each edit of a catalog file adds one)."""
CODE_MODULES = ("catalogs/loader.py", "catalogs/schema.py", "catalogs/plausibility.py", "spec.py", "units.py")
"""Engine sources (relative to the ``servosize`` package) whose code decides a parsed catalog."""

_CLASSES: dict[str, type] = {"motors": MotorSpec, "gearboxes": GearboxSpec, "inverters": InverterSpec}
_SCALARS = (float, str, bool, type(None))


@lru_cache(maxsize=8)
def _fields(cls: type) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(cls))


@lru_cache(maxsize=1)
def code_identity() -> str:
    """SHA-256 over servosize's version, ``FORMAT`` and the bytes of ``CODE_MODULES``.

    A source tree whose version did not change (a colleague's work tree, a patched install)
    still misses after an edit of the code that parses catalogs. Read once per process
    (five files, ~0.2 ms).
    """
    from servosize import __version__

    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256(f"servosize {__version__}\0format {FORMAT}\0".encode())
    for rel in CODE_MODULES:
        try:
            h.update(rel.encode() + b"\0" + (root / rel).read_bytes() + b"\0")
        except OSError:  # a sourceless install: the version alone must then tell
            h.update(rel.encode() + b"\0missing\0")
    return h.hexdigest()


@dataclasses.dataclass(frozen=True)
class Entry:
    """One catalog's place in the cache: the folder, the key, the kind and the file it caches."""

    folder: Path
    key: str
    kind: str
    path: Path
    digest: str

    @property
    def file(self) -> Path:
        """The cache file of this entry."""
        return self.folder / f"{self.key}.json"

    def load(self) -> tuple[tuple[Any, ...], list[str]] | None:
        """The cached specs and warnings, or None (no entry, or a corrupt or foreign file)."""
        body = _read(self.file, self.key)
        try:
            return None if body is None else _decode(self.kind, body)
        except (ValueError, TypeError, KeyError):  # not the layout: ignored, rewritten on the miss
            return None

    def store(self, items: Sequence[Any], warnings: Sequence[str]) -> bool:
        """Store a parsed catalog; True if stored.

        Not stored when the file changed since its bytes were hashed (the parse may have read
        the new bytes), when the specs do not survive the JSON round trip exactly, or when the
        folder cannot be written (the run goes on without the cache).
        """
        try:
            if _file_digest(self.path) != self.digest:
                return False
            body = _encode(self.kind, items, warnings)
            decoded = _decode(self.kind, json.loads(body))
            if decoded is None or not _same(decoded[0], items) or decoded[1] != list(warnings):
                return False
            _store(self.file, self.key, body)
        except (OSError, ValueError, TypeError):
            return False
        return True


def entry(kind: str, path: Path, sheet: str | None, source: str, collect: bool) -> Entry | None:
    """The cache entry of a catalog file, or None (cache off, no private folder, file unreadable or too large).

    Parameters
    ----------
    kind : str
        ``motors``, ``gearboxes`` or ``inverters``.
    path : Path
        The catalog file (``.csv``, ``.xlsx``).
    sheet : str or None
        The sheet asked for in an xlsx file (``file.xlsx#Sheet``).
    source : str
        The source address given to rows without one (bundled catalogs), else empty.
    collect : bool
        Whether the parse collects warnings (catalog files) or not (bundled catalogs).
    """
    if kind not in _CLASSES:
        return None
    folder = private_folder("catalogs", OFF_ENV)
    if folder is None:
        return None
    digest = _file_digest(path)
    if digest is None:
        return None
    ident = json.dumps([code_identity(), kind, digest, Path(path).name, sheet, source, collect])
    return Entry(folder, hashlib.sha256(ident.encode()).hexdigest(), kind, Path(path), digest)


def parsed_toml(path: Path) -> dict[str, Any]:
    """``tomllib.load`` of a file, through the cache when it is on (same result, same errors).

    The bytes hashed are the bytes parsed; a miss parses them with ``tomllib.loads`` (what
    ``tomllib.load`` does) and stores the result when JSON gives it back exactly (a TOML date,
    which JSON has not, is never stored).
    """
    import tomllib

    with open(path, "rb") as fh:
        data = fh.read()
    folder = private_folder("catalogs", OFF_ENV)
    if folder is None:
        return tomllib.loads(data.decode())
    import sys

    digest = hashlib.sha256(data).hexdigest()
    ident = json.dumps(["toml", FORMAT, sys.version, Path(path).name, digest])
    key = hashlib.sha256(ident.encode()).hexdigest()
    target = folder / f"{key}.json"
    body = _read(target, key)
    if isinstance(body, dict) and isinstance(body.get("toml"), dict):
        return body["toml"]
    parsed = tomllib.loads(data.decode())
    try:
        text = json.dumps({"toml": parsed}, allow_nan=False, ensure_ascii=False, separators=(",", ":")).encode()
        if _same_tree(json.loads(text)["toml"], parsed):
            _store(target, key, text)
    except (OSError, ValueError, TypeError):  # a date or an unwritable folder: parsed each time
        pass
    return parsed


def _same_tree(a: Any, b: Any) -> bool:
    """Equal in type and value at every level (JSON would turn a tuple into a list, 1.0 stays 1.0)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same_tree(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_same_tree(x, y) for x, y in zip(a, b, strict=True))
    return bool(a == b)


def _read(target: Path, key: str) -> Any:
    """The JSON body of a cache file whose header names ``key`` and whose checksum fits, or None."""
    try:
        data = target.read_bytes()
    except OSError:
        return None
    try:
        head, _, body = data.partition(b"\n")
        header = json.loads(head)
        if (
            not isinstance(header, dict)
            or header.get("format") != FORMAT
            or header.get("key") != key
            or header.get("sha256") != hashlib.sha256(body).hexdigest()
        ):
            return None
        return json.loads(body)
    except (ValueError, TypeError):  # not JSON (torn, overwritten): ignored, rewritten on the miss
        return None


def _store(target: Path, key: str, body: bytes) -> None:
    header = json.dumps({"format": FORMAT, "key": key, "sha256": hashlib.sha256(body).hexdigest()})
    _write(target, header.encode() + b"\n" + body)
    _prune(target.parent)


def _file_digest(path: Path) -> str | None:
    """SHA-256 of the file's bytes, or None if it cannot be read or is larger than the loader reads."""
    from servosize.catalogs.loader import MAX_CATALOG_FILE_BYTES

    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_CATALOG_FILE_BYTES + 1)
    except OSError:
        return None
    if len(data) > MAX_CATALOG_FILE_BYTES:  # the loader refuses it: its error, never a cached answer
        return None
    return hashlib.sha256(data).hexdigest()


def _encode(kind: str, items: Sequence[Any], warnings: Sequence[str]) -> bytes:
    cls = _CLASSES[kind]
    names = _fields(cls)
    rows = []
    for item in items:
        if type(item) is not cls:
            raise TypeError(f"{type(item).__name__} in a {kind} catalog")
        rows.append([getattr(item, n) for n in names])
    body = {"class": cls.__name__, "fields": list(names), "rows": rows, "warnings": list(warnings)}
    return json.dumps(body, allow_nan=False, ensure_ascii=False, separators=(",", ":")).encode()


def _decode(kind: str, body: Any) -> tuple[tuple[Any, ...], list[str]] | None:
    cls = _CLASSES[kind]
    names = _fields(cls)
    if (
        not isinstance(body, dict)
        or body.get("class") != cls.__name__
        or tuple(body.get("fields", ())) != names
        or not isinstance(body.get("rows"), list)
        or not isinstance(body.get("warnings"), list)
        or not all(isinstance(w, str) for w in body["warnings"])
    ):
        return None
    n = len(names)
    items = []
    for row in body["rows"]:
        if not isinstance(row, list) or len(row) != n or not all(type(v) in _SCALARS for v in row):
            return None
        items.append(cls(*row))
    return tuple(items), list(body["warnings"])


def _same(a: Sequence[Any], b: Sequence[Any]) -> bool:
    """Specs equal field by field in type and value (``1 == 1.0`` is not enough)."""
    if len(a) != len(b):
        return False
    for x, y in zip(a, b, strict=True):
        if type(x) is not type(y):
            return False
        for name in _fields(type(x)):
            u, v = getattr(x, name), getattr(y, name)
            if type(u) is not type(v) or u != v:
                return False
    return True


def _write(target: Path, data: bytes) -> None:
    import tempfile  # on a miss only (~3 ms to import)

    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.stem[:16]}.", suffix=".tmp")  # mode 0600
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _prune(folder: Path) -> None:
    """Keep the newest ``MAX_ENTRIES`` cache files; remove temporary files left for an hour (a killed writer)."""
    import time

    files = []
    for p in folder.iterdir():
        if p.suffix == ".json":
            files.append(p)
        elif p.suffix == ".tmp":
            with contextlib.suppress(OSError):
                if time.time() - p.stat().st_mtime > 3600:
                    p.unlink()
    if len(files) <= MAX_ENTRIES:
        return
    files.sort(key=lambda p: p.stat().st_mtime_ns)
    for p in files[: len(files) - MAX_ENTRIES]:
        with contextlib.suppress(OSError):
            p.unlink()
