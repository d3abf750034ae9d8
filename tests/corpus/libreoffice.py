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
    (out,) = convert_many_with_libreoffice([src], out_dir, fmt).values()
    return out


def convert_many_with_libreoffice(
    sources: list[Path], out_dir: Path, fmt: str = "xlsx", timeout: float = 180
) -> dict[str, Path]:
    """Open each of ``sources`` in ONE headless LibreOffice process (one fresh profile) and save it as ``fmt``.

    LibreOffice converts the files one after the other, each opened and closed on its own, as a process per
    file would; only its start-up (~1.2 s CPU, ~3 s wall) is paid once. Returns source name -> converted
    file; the names (stems) must differ, since all land in ``out_dir``.
    """
    stems = [src.stem for src in sources]
    assert len(set(stems)) == len(stems), f"two sources of one name: {stems}"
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
            *map(str, sources),
        ],
        check=True,
        capture_output=True,
        timeout=timeout,
    )
    converted = {src.name: out_dir / (src.stem + "." + fmt) for src in sources}
    for out in converted.values():
        assert out.is_file(), f"LibreOffice wrote no {out.name}"
    return converted
