"""What a cold process imports, and when (issue 16).

Pyomo's ``pyomo.common.dependencies`` declares SciPy a deferred dependency with a callback
(``_finalize_scipy``) that imports ``scipy.stats``, ``scipy.integrate``, ``scipy.sparse`` and
``scipy.spatial``. It also registers that callback with its import hook
(``DeferredImportCallbackFinder``, first on ``sys.meta_path``), so the callback runs as soon
as *anything* in the process imports ``scipy``, even when Pyomo never asks for it: a
``servosize run`` that needs only ``scipy.ndimage.label`` paid about 0.3-0.5 s for
``scipy.stats`` (bench/RESULTS.md, notes/16.md).

``quiet_pyomo_scipy_hook`` loads ``pyomo.common.dependencies`` and takes Pyomo's SciPy
indicator off that import hook, nothing else. Pyomo's own deferred SciPy is unchanged: when
Pyomo code asks for it (``scipy_available``, ``pyomo.common.dependencies.scipy.sparse``), the
indicator resolves through Pyomo's ``_perform_import`` with the same callback, so Pyomo still
sees scipy.stats & co. imported exactly when it uses SciPy. The measure applies only while
``scipy`` is not yet imported (Pyomo resolves the indicator at once otherwise), only to the
indicator Pyomo declared, and only when Pyomo's internals have the expected shape (else it
does nothing). ``SERVOSIZE_PYOMO_SCIPY_HOOK`` set to anything turns it off (Pyomo's default).

``gc_for_one_run``: the ``servosize run`` process (one workbook, then exit) collects cyclic
garbage less often. With CPython's default thresholds (700, 10, 10) the imports and the sizing
trigger several full collections that walk every live object (the modules, Pyomo's models,
the results): 0.1-0.15 s of CPU of a 1.5 s run, bench/RESULTS.md. With (200000, 30, 30)
cycles are still collected, in gen 0 every 200 000 net allocations; the peak RSS of the
examples changed by less than 3 MB. Library use, the batch service and the tests keep the
defaults.

``freeze_for_exit``: when that process has done its work (the files written and closed, the
console lines printed), the console-script entry point ``servosize.cli.main`` moves every
object the collector tracks into its permanent generation (``gc.freeze``) before the
interpreter shuts down. The shutdown's full collections (CPython runs one right after the
``atexit`` handlers, before it clears the modules) then skip the ~100 000 objects
of the imported libraries, Pyomo's models and the results, which they would only walk to
find nothing to free: 0.15-0.3 s of CPU at the end of every ``servosize run`` (measured with
``/usr/bin/time`` against ``time.process_time`` at the end of ``main``, bench/RESULTS.md).
Everything else of a normal exit is unchanged: the ``atexit`` handlers (Pyomo's temporary
files, logging, ``weakref.finalize``) run, the modules are cleared, every object freed by
reference counting is freed and the exit code is the command's. Only objects in reference
cycles that are still alive at the very end are left to the operating system; every output
file is closed (``with`` blocks, ``atomic``) before that point. It applies only after
``gc_for_one_run`` (the ``run`` command) in the process's entry point, never to a library
caller, an in-process ``CliRunner`` test or the batch service.
"""

from __future__ import annotations

import gc
import os
import sys

__all__ = ["ONE_RUN_GC_THRESHOLD", "freeze_for_exit", "gc_for_one_run", "quiet_pyomo_scipy_hook"]

ONE_RUN_GC_THRESHOLD = (200_000, 30, 30)

ENV_KEEP_HOOK = "SERVOSIZE_PYOMO_SCIPY_HOOK"

_one_run = False  # set by gc_for_one_run: this process sizes one workbook, then exits


def quiet_pyomo_scipy_hook() -> bool:
    """Stop Pyomo's import hook from importing scipy.stats & co. when anything imports SciPy.

    Call it before the first ``import scipy`` of the process (the pipeline calls it before
    reading a workbook). Idempotent.

    Returns
    -------
    bool
        True when Pyomo's SciPy indicator is (now or already) off the import hook; False when
        the measure is turned off, came too late (SciPy already imported before Pyomo), or
        Pyomo's internals are not as expected.
    """
    if os.environ.get(ENV_KEEP_HOOK):
        return False
    if "scipy" in sys.modules and "pyomo.common.dependencies" not in sys.modules:
        return False  # Pyomo would resolve SciPy (and run its callback) at its own import
    try:
        from pyomo.common import dependencies as deps
    except ImportError:  # pragma: no cover - Pyomo is a dependency
        return False
    finder = getattr(deps, "DeferredImportCallbackFinder", None)
    callbacks = getattr(finder, "_callbacks", None)
    indicator_type = getattr(deps, "DeferredImportIndicator", None)
    indicator = deps.__dict__.get("scipy_available")
    if not isinstance(callbacks, dict) or indicator_type is None or not isinstance(indicator, indicator_type):
        return False  # already resolved (a bool), or a Pyomo this code does not know
    waiting = callbacks.get("scipy", [])
    kept = [x for x in waiting if x is not indicator]
    if kept:
        callbacks["scipy"] = kept
    else:
        callbacks.pop("scipy", None)
    return True


def gc_for_one_run() -> None:
    """Set the garbage collector's thresholds of a one-workbook process (see the module doc)."""
    global _one_run
    gc.set_threshold(*ONE_RUN_GC_THRESHOLD)
    _one_run = True


def freeze_for_exit() -> bool:
    """Before the interpreter of a one-workbook process shuts down: ``gc.freeze()`` (module doc).

    Call it only where the process ends next (``servosize.cli.main`` after the command).

    Returns
    -------
    bool
        True when the objects were frozen; False (nothing done) unless ``gc_for_one_run``
        ran in this process.
    """
    if not _one_run:
        return False
    gc.freeze()
    return True
