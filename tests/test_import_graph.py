"""The import graph stays honest (issue 16): each command imports only what it uses.

Each check runs in a fresh interpreter, since this test process has imported everything.
What is measured is which modules are loaded, never how long it takes (bench/bench_process.py).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "workbooks" / "thesis-case-study.xlsx"
HEAVY = (
    "numpy",
    "scipy",
    "pyomo",
    "casadi",
    "pint",
    "matplotlib",
    "weasyprint",
    "dask",
    "distributed",
    "pandas",
    "openpyxl",
    "jinja2",
)
# SciPy parts a one-axis run of the thesis example does not use (issue 16): scipy.stats & co. came
# with Pyomo's import hook, scipy.interpolate/optimize/integrate with module-level imports
SCIPY_UNUSED = (
    "scipy.stats",
    "scipy.interpolate",
    "scipy.optimize",
    "scipy.integrate",
    "scipy.sparse",
    "scipy.spatial",
)


def _loaded_after(code: str, names: tuple[str, ...] = HEAVY, env: dict[str, str] | None = None) -> set[str]:
    """Which of ``names`` (modules) are in ``sys.modules`` after running ``code`` in a fresh interpreter."""
    probe = f"{code}\nimport json, sys\nprint('@@' + json.dumps(sorted(m for m in {names!r} if m in sys.modules)))"
    env = {**os.environ, "PYTHONPATH": str(ROOT / "engine"), **(env or {})}
    proc = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    line = next(x for x in proc.stdout.splitlines() if x.startswith("@@"))
    return set(json.loads(line[2:]))


def _cli(*args: str) -> str:
    return (
        "import sys\nfrom servosize.cli import main\n"
        f"sys.argv = ['servosize', *{list(args)!r}]\n"
        "try:\n    main()\nexcept SystemExit:\n    pass\n"
    )


def test_importing_the_cli_loads_no_heavy_package():
    assert _loaded_after("import servosize.cli") == set()


def test_help_loads_no_heavy_package():
    assert _loaded_after(_cli("--help")) == set()


@pytest.mark.timeout(300)
def test_run_without_report_loads_only_what_it_uses(tmp_path):
    names = (*HEAVY, *SCIPY_UNUSED, "pyomo.environ")
    loaded = _loaded_after(_cli("run", str(EXAMPLE), "--out", str(tmp_path), "--no-report"), names)
    assert (tmp_path / "thesis-case-study.results.json").exists()
    assert loaded.isdisjoint({"matplotlib", "weasyprint", "dask", "distributed", "jinja2"}), loaded
    assert loaded.isdisjoint(SCIPY_UNUSED), loaded
    assert "scipy" not in loaded, loaded  # its one SciPy call was ndimage.label (selection/regions.py)
    assert "pint" not in loaded, loaded  # its units are all common ones (units._COMMON_UNITS)
    assert "pandas" not in loaded, loaded  # catalog rows and the sweep table as dicts and arrays
    assert "pyomo.environ" not in loaded, loaded  # pyomo.core and the NL writer only
    assert {"numpy", "openpyxl", "pyomo"} <= loaded  # the probe does see what a run needs


@pytest.mark.timeout(300)
def test_run_with_report_loads_no_dask(tmp_path):
    loaded = _loaded_after(_cli("run", str(EXAMPLE), "--out", str(tmp_path)))
    assert (tmp_path / "thesis-case-study.report.pdf").exists()
    assert loaded.isdisjoint({"dask", "distributed"}), loaded
    assert {"matplotlib", "weasyprint"} <= loaded


def _hook_probe(applied: bool = True) -> str:
    return (
        "from servosize.import_policy import quiet_pyomo_scipy_hook\n"
        f"assert quiet_pyomo_scipy_hook() is {applied}\n"
        "import pyomo.environ\n"
        "import scipy.ndimage\n"
    )


def test_pyomo_import_hook_no_longer_pulls_scipy_stats():
    """After the measure, ``import scipy`` loads no scipy.stats & co. for Pyomo (issue 16)."""
    assert _loaded_after(_hook_probe(), SCIPY_UNUSED).isdisjoint({"scipy.stats", "scipy.sparse", "scipy.integrate"})


def test_pyomo_import_hook_measure_off_gives_pyomos_default():
    """``SERVOSIZE_PYOMO_SCIPY_HOOK`` set: Pyomo's hook imports scipy.stats & co. with SciPy, as before."""
    loaded = _loaded_after(_hook_probe(False), SCIPY_UNUSED, env={"SERVOSIZE_PYOMO_SCIPY_HOOK": "1"})
    assert {"scipy.stats", "scipy.sparse", "scipy.integrate", "scipy.spatial"} <= loaded


def test_pyomo_still_gets_its_scipy_when_it_asks():
    """Pyomo's own deferred SciPy still resolves, with Pyomo's callback (scipy.stats & co.)."""
    code = _hook_probe() + (
        "from pyomo.common.dependencies import scipy, scipy_available\n"
        "assert bool(scipy_available)\n"
        "assert scipy.sparse.csr_matrix is not None\n"
    )
    assert {"scipy.stats", "scipy.sparse", "scipy.integrate", "scipy.spatial"} <= _loaded_after(code, SCIPY_UNUSED)


def test_pyomo_import_hook_measure_is_a_no_op_once_scipy_came_first():
    """SciPy imported before Pyomo: Pyomo finalises SciPy at its import, the measure says False."""
    code = (
        "import scipy\n"
        "from servosize.import_policy import quiet_pyomo_scipy_hook\n"
        "assert quiet_pyomo_scipy_hook() is False\n"
    )
    assert "scipy.stats" not in _loaded_after(code, SCIPY_UNUSED)  # and it imported no Pyomo for nothing


def _masked(doc):
    """results.json without its timings (every key ending in ``seconds``)."""
    if isinstance(doc, dict):
        return {k: _masked(v) for k, v in doc.items() if not k.endswith("seconds")}
    if isinstance(doc, list):
        return [_masked(v) for v in doc]
    return doc


@pytest.mark.timeout(600)
def test_pyomo_core_without_environ_gives_the_same_results(tmp_path):
    """The models import pyomo.core, not pyomo.environ (its solver, GDP, DAE plugins: issue 16); the
    run gives the results.json it gave with pyomo.environ loaded first (timings masked)."""
    docs = []
    for pre in ("", "import pyomo.environ\n"):
        out = tmp_path / ("environ" if pre else "core")
        loaded = _loaded_after(pre + _cli("run", str(EXAMPLE), "--out", str(out), "--no-report"), ("pyomo.environ",))
        assert loaded == ({"pyomo.environ"} if pre else set())
        docs.append(_masked(json.loads((out / "thesis-case-study.results.json").read_text())))
    assert docs[0] == docs[1]


def test_executable_search_is_pyomos():
    """``executable_available`` answers as ``SolverFactory("ipopt").available()`` (same search)."""
    code = (
        "import pyomo.environ as pyo\n"
        "from servosize.selection.solver import executable_available\n"
        "assert executable_available() == bool(pyo.SolverFactory('ipopt').available(exception_flag=False))\n"
    )
    _loaded_after(code)


def test_gc_thresholds_only_for_the_run_process(tmp_path):
    """``servosize run`` sets the one-run thresholds; importing the engine keeps CPython's."""
    from servosize.import_policy import ONE_RUN_GC_THRESHOLD

    _loaded_after(
        "import gc\ndefault = gc.get_threshold()\nimport servosize.pipeline, servosize.cli\n"
        "assert gc.get_threshold() == default != "
        f"{ONE_RUN_GC_THRESHOLD!r}\n"
    )
    run = _cli("run", str(tmp_path / "missing.xlsx"), "--out", str(tmp_path), "--no-report")
    _loaded_after(f"{run}\nimport gc\nassert gc.get_threshold() == {ONE_RUN_GC_THRESHOLD!r}\n")


@pytest.mark.timeout(300)
def test_run_on_a_warm_catalog_cache_builds_no_pydantic_row_model(tmp_path, monkeypatch):
    """Issue 16: with the three thesis catalogs in the catalog cache (``catalogs.cache``, filled here
    in a private ``$XDG_CACHE_HOME``), a run reads them without ``catalogs.schema`` (pydantic row
    models) and without pint. pydantic itself is still loaded: typer (0.29) imports it to coerce the
    command's parameters (``typer._adapters``), so only the schema module is checked."""
    from servosize.catalogs import cache, loader

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.delenv(cache.OFF_ENV, raising=False)
    loader._load_bundled.cache_clear()
    loader._index_cached.cache_clear()
    try:
        loader.load_catalogs("thesis-elau-sh", "thesis-bnr-8g", "thesis-bnr-8bvi")  # misses: stored
    finally:
        loader._load_bundled.cache_clear()
        loader._index_cached.cache_clear()
    # the three catalogs and the parsed catalogs/index.toml
    assert len(list((tmp_path / "xdg" / "servosize" / "catalogs").glob("*.json"))) == 4
    names = (*HEAVY, "servosize.catalogs.schema", "servosize.catalogs.cache")
    loaded = _loaded_after(_cli("run", str(EXAMPLE), "--out", str(tmp_path), "--no-report"), names)
    assert (tmp_path / "thesis-case-study.results.json").exists()
    assert "servosize.catalogs.cache" in loaded  # the probe sees the cache in use
    assert "servosize.catalogs.schema" not in loaded, loaded
    assert "pint" not in loaded, loaded
