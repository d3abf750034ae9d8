"""The on-disk cache of parsed catalogs (issue 16, ``servosize.catalogs.cache``).

A hit gives exactly the specs and warnings the parse gives (every field of every row, type and
value: SI values, currencies, source addresses; the provenance), a changed byte of the file or
of the parsing code misses, a corrupt or foreign cache file is ignored and written again, a
folder others can write is not used, ``SERVOSIZE_NO_CATALOG_CACHE`` turns it off, and a table
with errors is never cached. Every cache here lives in a temporary ``$XDG_CACHE_HOME``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from servosize.catalogs import cache, loader
from servosize.errors import InputError

KINDS = ("motors", "gearboxes", "inverters")
LOAD = {"motors": loader.load_motors, "gearboxes": loader.load_gearboxes, "inverters": loader.load_inverters}

# the ELAU SH-10030100 row of catalogs/thesis-elau-sh100.csv (thesis Table 3.1), a price column
# (currency kept with the value), an unknown column (a warning) and, in a second row, M_0 typed
# in kN m-sized numbers under an N m header (a plausibility warning, catalogs.plausibility)
CSV = (
    "Name,n_n [rpm],M_0 [N m],M_n [N m],I_0 [A],I_n [A],k_t [N m/A],R_pp [ohm],J_m [kg cm^2],"
    "n_max [rpm],price [EUR],Colour\n"
    "SH-10030100,3000,10.0,7.9,6.2,5.3,1.62,1.81,4.22,6000,812.5,blue\n"
    "SH-typo,3000,10000,7.9,6.2,5.3,1.62,1.81,4.22,6000,,red\n"
)


@pytest.fixture
def cache_home(tmp_path, monkeypatch):
    """A private ``$XDG_CACHE_HOME`` with the catalog cache on; the folder of the cache files."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.delenv(cache.OFF_ENV, raising=False)
    loader._load_bundled.cache_clear()
    yield tmp_path / "xdg" / "servosize" / "catalogs"
    loader._load_bundled.cache_clear()


def _catalog_files(folder: Path) -> list[Path]:
    """The cached catalogs in ``folder`` (not the cached index of the bundled catalogs)."""
    return [p for p in folder.glob("*.json") if b'"class":' in p.read_bytes()]


def _no_parse(monkeypatch):
    """Make any parse fail: what loads afterwards comes from the cache."""

    def refuse(*args, **kwargs):
        raise AssertionError("parsed although the cache holds the catalog")

    monkeypatch.setattr(loader, "read_table", refuse)


def _fields_equal(a, b) -> None:
    """Every field of every row equal in type and value (``1 == 1.0`` is not enough)."""
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        assert type(x) is type(y)
        for name in x.__dataclass_fields__:
            u, v = getattr(x, name), getattr(y, name)
            assert type(u) is type(v) and u == v, (x.name, name, u, v)


@pytest.mark.timeout(300)
@pytest.mark.parametrize("kind", KINDS)
def test_every_bundled_catalog_from_the_cache_equals_the_parse(kind, cache_home, monkeypatch):
    names = loader.bundled(kind)
    monkeypatch.setenv(cache.OFF_ENV, "1")
    parsed = {n: LOAD[kind](n) for n in names}
    assert not cache_home.exists() or _catalog_files(cache_home) == []  # off: no catalog stored
    monkeypatch.delenv(cache.OFF_ENV)
    loader._load_bundled.cache_clear()
    stored = {n: LOAD[kind](n) for n in names}  # misses: parsed and stored
    assert len(_catalog_files(cache_home)) == len(names)
    loader._load_bundled.cache_clear()
    _no_parse(monkeypatch)
    for n in names:
        hit = LOAD[kind](n)
        for got in (stored[n], hit):
            _fields_equal(got[0], parsed[n][0])
            assert got[1] == parsed[n][1]  # provenance: name, file, sha256 of the file, source
        assert all(item.source for item in hit[0]), n  # source addresses (bundled: the catalog's)


def test_a_catalog_file_with_warnings_hits_and_shows_them_again(cache_home, tmp_path, monkeypatch):
    path = tmp_path / "motors.csv"
    path.write_text(CSV, encoding="utf-8")
    first: list[str] = []
    motors, prov = loader.load_motors(str(path), warnings=first)
    assert any("Colour" in w for w in first) and any("M_0" in w for w in first)  # both kinds of warning
    assert motors[0].price == 812.5 and motors[0].price_currency == "EUR"
    assert motors[0].omega_n_rad_s == 3000 * 2 * 3.141592653589793 / 60  # rpm -> rad/s, pint's factor
    assert len(_catalog_files(cache_home)) == 1
    _no_parse(monkeypatch)
    again: list[str] = []
    hit, hit_prov = loader.load_motors(str(path), warnings=again)
    assert again == first  # the same warnings, same order, same places
    _fields_equal(hit, motors)
    assert hit_prov == prov
    assert loader.load_motors(str(path))[0] == motors  # no warnings list: the same specs


def test_a_changed_byte_misses(cache_home, tmp_path):
    path = tmp_path / "motors.csv"
    path.write_text(CSV, encoding="utf-8")
    assert loader.load_motors(str(path))[0][0].M_n_nm == 7.9
    path.write_text(CSV.replace(",7.9,", ",7.8,", 1), encoding="utf-8")  # one byte
    motors, prov = loader.load_motors(str(path))
    assert motors[0].M_n_nm == 7.8
    assert prov.sha256 == loader._sha256_cached(str(path.resolve()), path.stat().st_size, path.stat().st_mtime_ns)
    assert len(_catalog_files(cache_home)) == 2


def test_a_changed_parsing_code_misses(cache_home, tmp_path, monkeypatch):
    path = tmp_path / "motors.csv"
    path.write_text(CSV, encoding="utf-8")
    key = cache.entry("motors", path, None, "", True).key
    monkeypatch.setattr(cache, "code_identity", lambda: "another version of the loader")
    assert cache.entry("motors", path, None, "", True).key != key
    # the file name and the sheet are in the warnings' places: they are in the key too
    other = tmp_path / "other.csv"
    other.write_text(CSV, encoding="utf-8")
    assert cache.entry("motors", other, None, "", True).key != cache.entry("motors", path, None, "", True).key
    assert cache.entry("motors", path, "A", "", True).key != cache.entry("motors", path, None, "", True).key


@pytest.mark.parametrize(
    "damage",
    [
        lambda b: b[: len(b) // 2],  # torn write
        lambda b: b.replace(b"7.9", b"7.8", 1),  # a changed value: the checksum no longer fits
        lambda b: b"not json at all\n",
        lambda b: b"",
        lambda b: b"\x80\x81\n\xff",
    ],
    ids=["truncated", "changed-value", "not-json", "empty", "binary"],
)
def test_a_corrupt_cache_file_is_ignored_and_written_again(damage, cache_home, tmp_path):
    path = tmp_path / "motors.csv"
    path.write_text(CSV, encoding="utf-8")
    motors, _ = loader.load_motors(str(path))
    (entry,) = _catalog_files(cache_home)
    good = entry.read_bytes()
    entry.write_bytes(damage(good))
    again, _ = loader.load_motors(str(path))
    _fields_equal(again, motors)
    assert entry.read_bytes() == good  # rewritten by the miss


def test_a_foreign_cache_file_is_ignored(cache_home, tmp_path):
    """A well-formed file under the name of another key (copied, renamed) is not this catalog."""
    path = tmp_path / "motors.csv"
    path.write_text(CSV, encoding="utf-8")
    other = tmp_path / "gear.csv"
    other.write_text("Name,ratio\nG1,5\n", encoding="utf-8")
    loader.load_gearboxes(str(other))
    (foreign,) = _catalog_files(cache_home)
    target = cache.entry("motors", path, None, "", True)
    target.file.write_bytes(foreign.read_bytes())
    assert target.load() is None
    motors, _ = loader.load_motors(str(path))
    assert motors[0].name == "SH-10030100" and target.load() is not None


def test_a_folder_others_can_write_is_not_used(cache_home, tmp_path):
    path = tmp_path / "motors.csv"
    path.write_text(CSV, encoding="utf-8")
    loader.load_motors(str(path))
    assert cache_home.stat().st_mode & 0o077 == 0  # created private
    os.chmod(cache_home, 0o770)
    try:
        assert cache.entry("motors", path, None, "", True) is None
        for p in cache_home.glob("*.json"):
            p.unlink()
        loader.load_motors(str(path))
        assert _catalog_files(cache_home) == []
    finally:
        os.chmod(cache_home, 0o700)


def test_the_off_switch(cache_home, tmp_path, monkeypatch):
    path = tmp_path / "motors.csv"
    path.write_text(CSV, encoding="utf-8")
    monkeypatch.setenv(cache.OFF_ENV, "1")
    assert cache.entry("motors", path, None, "", True) is None
    loader.load_motors(str(path))
    cache.parsed_toml(loader.bundled_dir() / "index.toml")
    assert not cache_home.exists()


def test_a_table_with_errors_is_never_cached_and_reports_the_same(cache_home, tmp_path, monkeypatch):
    path = tmp_path / "motors.csv"
    path.write_text(CSV.replace("4.22", "-4.22", 1).replace(",7.9,", ",abc,", 1), encoding="utf-8")
    found = []
    for off in ("1", ""):
        monkeypatch.setenv(cache.OFF_ENV, off)
        warnings: list[str] = []
        with pytest.raises(InputError) as exc:
            loader.load_motors(str(path), warnings=warnings)
        found.append(([(p.place, p.found, p.expected, p.message) for p in exc.value.problems], warnings))
    assert found[0] == found[1] and len(found[0][0]) == 2
    assert any("Colour" in w for w in found[1][1])  # the warnings found before the error still reach the caller
    assert not cache_home.exists() or _catalog_files(cache_home) == []


def test_an_xlsx_catalog_and_its_sheet(cache_home, tmp_path, monkeypatch):
    openpyxl = pytest.importorskip("openpyxl")
    wb = openpyxl.Workbook()
    ws = wb.active
    ws.title = "Drives"
    for line in CSV.splitlines():
        ws.append([float(c) if c.replace(".", "", 1).isdigit() else (c or None) for c in line.split(",")])
    path = tmp_path / "cat.xlsx"
    wb.save(path)
    first: list[str] = []
    motors, prov = loader.load_motors(f"{path}#Drives", warnings=first)
    _no_parse(monkeypatch)
    again: list[str] = []
    hit, hit_prov = loader.load_motors(f"{path}#Drives", warnings=again)
    _fields_equal(hit, motors)
    assert again == first and hit_prov == prov and "Drives!" in first[0]


def test_cache_files_are_json_and_private(cache_home, tmp_path):
    """The stored format is data only (no pickle): a JSON header line with the checksum, a JSON body."""
    path = tmp_path / "motors.csv"
    path.write_text(CSV, encoding="utf-8")
    loader.load_motors(str(path))
    (entry,) = _catalog_files(cache_home)
    head, body = entry.read_bytes().split(b"\n", 1)
    header = json.loads(head)
    assert header["format"] == cache.FORMAT and header["key"] == entry.stem
    assert json.loads(body)["class"] == "MotorSpec"
    assert entry.stat().st_mode & 0o077 == 0
    assert [p.name for p in cache_home.iterdir() if p.suffix == ".tmp"] == []  # no temporary left


def test_a_value_json_cannot_give_back_exactly_is_not_stored(cache_home, tmp_path):
    """NaN (JSON has none) or a non-scalar value is never cached: the cache holds only exact round trips."""
    from dataclasses import replace

    path = tmp_path / "gear.csv"
    path.write_text("Name,ratio\nG1,5\n", encoding="utf-8")
    entry = cache.entry("gearboxes", path, None, "", True)
    (item,) = loader.load_gearboxes(str(path))[0]
    for p in cache_home.glob("*.json"):
        p.unlink()
    assert entry.store([replace(item, eta=float("nan"))], []) is False
    assert entry.store([replace(item, eta=(0.9,))], []) is False  # would come back a list
    assert _catalog_files(cache_home) == []
    assert entry.store([item], []) is True


def test_old_entries_are_pruned(cache_home, tmp_path, monkeypatch):
    monkeypatch.setattr(cache, "MAX_ENTRIES", 3)
    for k in range(5):
        path = tmp_path / f"g{k}.csv"
        path.write_text(f"Name,ratio\nG{k},5\n", encoding="utf-8")
        loader.load_gearboxes(str(path))
    assert len(_catalog_files(cache_home)) == 3


def test_a_temporary_file_of_a_killed_writer_is_removed_after_an_hour(cache_home, tmp_path):
    path = tmp_path / "g.csv"
    path.write_text("Name,ratio\nG1,5\n", encoding="utf-8")
    loader.load_gearboxes(str(path))
    old, new = cache_home / ".abc.old.tmp", cache_home / ".abc.new.tmp"
    old.write_bytes(b"half")
    new.write_bytes(b"half")
    os.utime(old, (old.stat().st_atime - 7200, old.stat().st_mtime - 7200))
    path.write_text("Name,ratio\nG1,6\n", encoding="utf-8")
    loader.load_gearboxes(str(path))  # a miss stores, and tidies up
    assert not old.exists() and new.exists()


def test_loading_from_a_warm_cache_imports_no_pydantic(cache_home, tmp_path):
    """On a hit the pydantic row models (``catalogs.schema``) are neither built nor imported."""
    import subprocess
    import sys

    code = (
        "import sys\nfrom servosize.catalogs import loader\nloader.load_catalogs()\n"
        "print('@@', 'pydantic' in sys.modules, 'servosize.catalogs.schema' in sys.modules, 'pint' in sys.modules)"
    )
    root = Path(__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": str(root / "engine")}
    out = []
    for _ in range(2):
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
        assert proc.returncode == 0, proc.stderr
        out.append(next(x for x in proc.stdout.splitlines() if x.startswith("@@")))
    assert out == ["@@ True True False", "@@ False False False"]


def test_the_bundled_index_from_the_cache_equals_tomllib(cache_home, tmp_path, monkeypatch):
    import tomllib

    index = loader.bundled_dir() / "index.toml"
    with open(index, "rb") as fh:
        expected = tomllib.load(fh)
    assert cache.parsed_toml(index) == expected  # miss: parsed and stored
    assert len(list(cache_home.glob("*.json"))) == 1

    def refuse(*args, **kwargs):
        raise AssertionError("parsed although the cache holds the index")

    monkeypatch.setattr(tomllib, "loads", refuse)
    hit = cache.parsed_toml(index)
    assert cache._same_tree(hit, expected)  # every key and value, type and value
    monkeypatch.undo()
    # a changed byte misses; TOML errors are tomllib's, as without the cache
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    copy = tmp_path / "index.toml"
    copy.write_bytes(index.read_bytes().replace(b'motors = "thesis-elau-sh"', b'motors = "thesis-elau-sh100"', 1))
    assert cache.parsed_toml(copy)["defaults"]["motors"] == "thesis-elau-sh100"
    copy.write_text("a = = 1\n", encoding="utf-8")
    with pytest.raises(tomllib.TOMLDecodeError):
        cache.parsed_toml(copy)
    # a TOML date has no JSON form: parsed every time, never stored
    n = len(list(cache_home.glob("*.json")))
    copy.write_text("[d]\nwhen = 2017-05-01\n", encoding="utf-8")
    assert str(cache.parsed_toml(copy)["d"]["when"]) == "2017-05-01"
    assert len(list(cache_home.glob("*.json"))) == n
