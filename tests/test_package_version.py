"""``servosize.__version__`` is looked up on first use (issue 16): same value, no metadata scan at import.

Each check runs in a fresh interpreter (this test process has imported everything). What it saves
(``importlib.metadata`` in ``servosize --help``) is measured in bench/bench_process.py, not here.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _python(code: str) -> str:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "engine")}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.strip()


@pytest.mark.timeout(120)
def test_version_is_the_installed_distributions_and_looked_up_lazily():
    out = _python(
        "import sys\n"
        "import servosize\n"
        "print('importlib.metadata' in sys.modules)\n"
        "from servosize import __version__\n"
        "from importlib.metadata import PackageNotFoundError, version\n"
        "try:\n    expected = version('servosize')\n"
        "except PackageNotFoundError:\n    expected = '0.0.0+src'\n"
        "print(__version__ == expected == servosize.__version__, '__version__' in vars(servosize), bool(expected))\n"
    )
    assert out.splitlines() == ["False", "True True True"]


@pytest.mark.timeout(120)
def test_version_of_a_source_tree_that_is_not_installed():
    out = _python(
        "import importlib.metadata as md\n"
        "def missing(name):\n    raise md.PackageNotFoundError(name)\n"
        "md.version = missing\n"
        "import servosize\n"
        "print(servosize.__version__)\n"
    )
    assert out == "0.0.0+src"


@pytest.mark.timeout(120)
def test_other_missing_attributes_still_raise():
    out = _python(
        "import servosize\n"
        "try:\n    servosize.no_such_name\nexcept AttributeError as e:\n    print('AttributeError', e)\n"
    )
    assert out == "AttributeError module 'servosize' has no attribute 'no_such_name'"


@pytest.mark.timeout(120)
def test_help_does_not_import_importlib_metadata():
    out = _python(
        "import sys\nfrom servosize.cli import main\nsys.argv = ['servosize', '--help']\n"
        "try:\n    main()\nexcept SystemExit:\n    pass\n"
        "print('@@', 'importlib.metadata' in sys.modules)\n"
    )
    assert out.splitlines()[-1] == "@@ False"
