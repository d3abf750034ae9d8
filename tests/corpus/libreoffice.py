"""Round trips through headless LibreOffice, a fresh user profile per call."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest


def soffice() -> str:
    """The LibreOffice executable (the real-client tests need it; ``make test`` installs it)."""
    exe = shutil.which("soffice") or shutil.which("libreoffice")
    if exe is None:
        pytest.skip("LibreOffice is not installed (make test installs it)")
    return exe


def convert_with_libreoffice(src: Path, out_dir: Path, fmt: str = "xlsx") -> Path:
    """Open ``src`` in headless LibreOffice with a fresh profile and save it as ``fmt``."""
    profile = out_dir / "lo-profile"
    out_dir.mkdir(parents=True, exist_ok=True)
    subprocess.run(
        [
            soffice(),
            "--headless",
            "--norestore",
            f"-env:UserInstallation=file://{profile}",
            "--convert-to",
            fmt,
            "--outdir",
            str(out_dir),
            str(src),
        ],
        check=True,
        capture_output=True,
        timeout=180,
    )
    out = out_dir / (src.stem + "." + fmt)
    assert out.is_file(), f"LibreOffice wrote no {out.name}"
    return out
