"""Imported once by the fork server: the engine's modules, so each forked worker starts ready.

The engine imports its heavy dependencies (numpy, SciPy, Pyomo, CasADi, openpyxl, pint,
matplotlib, WeasyPrint) lazily or per module; sizing one workbook in a fresh process
spends seconds importing them. Importing every engine module here, in the fork server, and
then the libraries the engine imports inside functions (``LIBRARIES``) and pint's unit
registry (``servosize.units.registry``), makes that a one-off cost per batch: every worker
is forked with them in memory (copy-on-write). A module that fails to import is skipped
(the sizing then reports the failure itself): a broken module must never take the fork
server down with it. Nothing here starts a thread (a fork server must stay single-threaded).

Then what the first workbook of every process would otherwise build (``warm_caches``): the
pydantic models of the catalog rows (``catalogs.schema.row_model``, derived from the code
only; the catalogs themselves are still read by each worker, so a catalog edited between two
batches of ``watch`` is read afresh) and the report's templates, fonts and first WeasyPrint
layout (``servosize.report.render.warm_up``). With ``SERVOSIZE_WARM_REPORT_FIGURES=1`` in the
environment of the batch (the fork server inherits it) also one figure of every kind a one-axis
report draws, in the report's figure pool and text cache (``servosize.report.pool.warm_up``). It
is off by default, as measured (bench/RESULTS.md, issue 16, w16g): it adds 1.0-1.3 s CPU to the
fork server's start, which comes before any worker can start, and saves 0.3-0.35 s CPU on the
first workbook of each fresh worker; a ``servosize batch`` of 50 on 2 workers has 2-4 fresh
workers (25 workbooks each): at best even in CPU, and later in wall time, as the server's start
is serial and the workers' savings are spread over the cores. It pays where one fork server serves many fresh workers: a
``watch`` service over many rounds, or many workers. Last, ``gc.freeze()``: everything the server
holds moves to the collector's permanent generation, so a worker's full collections neither
walk those ~2 x 10^5 objects (CPU per workbook) nor write to their pages (which would copy
every page shared with the server, copy-on-write): the remedy the ``gc`` documentation gives
for processes forked without exec.
"""

from __future__ import annotations

import gc
import importlib
import os
import pkgutil

SKIPPED = ("servosize.batch", "servosize.cli")

ENV_WARM_FIGURES = "SERVOSIZE_WARM_REPORT_FIGURES"
"""Set to anything but "" or "0": the fork server also warms the report's figure pool (module doc)."""

LIBRARIES = (
    "pint",
    "openpyxl",
    "openpyxl.styles",
    "openpyxl.utils",
    "xlsxwriter",
    "xlsxwriter.worksheet",
    "scipy.interpolate",
    "scipy.integrate",
    "scipy.optimize",
    "scipy.spatial",
    "pyomo.environ",
    "pyomo.opt",
    "pyomo.repn.plugins.nl_writer",
    "casadi",
    "moocore",
    "defusedxml",
    "jinja2",
    "matplotlib.figure",
    "matplotlib.backends.backend_agg",
    "contourpy",
    "weasyprint",
    "encodings.ascii",
    "encodings.cp437",
    "encodings.utf_8_sig",
)
"""Third-party modules the engine imports inside functions (on first use), imported here when installed.

Checked by sizing the examples with their reports after this module: contourpy (Matplotlib's
contours, the efficiency maps) and three codecs (zip names, CSV catalogs) were the only
modules a first workbook still imported.

pandas is left out: a sizing no longer loads it (the sweep table builds its DataFrame only on access)."""


def engine_modules() -> list[str]:
    """Names of the engine's modules, batch machinery and CLI left out."""
    import servosize

    names = []
    for info in pkgutil.walk_packages(servosize.__path__, prefix="servosize."):
        if not info.name.startswith(SKIPPED) and not info.name.rsplit(".", 1)[-1].startswith("_"):
            names.append(info.name)
    return names


def warm_up() -> list[str]:
    """Import what can be imported and build pint's registry; return the names that failed."""
    failed = []
    try:  # as the pipeline does before its first SciPy import: no scipy.stats for nothing
        from servosize.import_policy import quiet_pyomo_scipy_hook

        quiet_pyomo_scipy_hook()
    except Exception:
        failed.append("servosize.import_policy")
    for name in [*engine_modules(), *LIBRARIES]:
        try:
            importlib.import_module(name)
        except Exception:  # any failure is the sizing's to report, not the fork server's
            failed.append(name)
    try:
        from servosize.units import registry

        registry()
    except Exception:
        failed.append("servosize.units.registry")
    return failed


def warm_caches() -> list[str]:
    """Build the per-process caches every workbook's sizing and report use; return the names that failed."""
    failed = []
    try:
        from servosize.catalogs.schema import COLUMNS, row_model

        for kind in COLUMNS:
            row_model(kind)
    except Exception:
        failed.append("servosize.catalogs.schema.row_model")
    try:
        from servosize.report.render import warm_up as warm_report

        warm_report()
    except Exception:
        failed.append("servosize.report.render.warm_up")
    if os.environ.get(ENV_WARM_FIGURES, "") not in ("", "0"):
        try:
            from servosize.report.pool import warm_up as warm_figures

            failed += [f"servosize.report.pool.warm_up:{kind}" for kind in warm_figures()]
        except Exception:
            failed.append("servosize.report.pool.warm_up")
    return failed


def freeze_heap() -> int:
    """Collect once, then move every object left to the permanent generation (``gc.freeze``); their number."""
    gc.collect()
    gc.freeze()
    return gc.get_freeze_count()


FAILED = warm_up() + warm_caches()
FROZEN = freeze_heap()
