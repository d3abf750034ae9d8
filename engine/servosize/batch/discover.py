"""Which files of an intake directory are workbooks to size."""

from __future__ import annotations

from pathlib import Path

WORKBOOK_SUFFIXES = (".xlsx", ".xlsm")


def is_workbook(path: Path) -> bool:
    """True for a regular ``*.xlsx`` / ``*.xlsm`` file that is neither hidden nor an Office lock file."""
    name = path.name
    if name.startswith((".", "~$")):
        return False
    return path.suffix.lower() in WORKBOOK_SUFFIXES and path.is_file()


def find_workbooks(intake_dir: Path) -> list[Path]:
    """Intake workbooks directly inside ``intake_dir`` (not recursive), sorted by file name.

    Parameters
    ----------
    intake_dir : Path
        The intake directory.

    Returns
    -------
    list of Path
        ``*.xlsx`` and ``*.xlsm`` files (any case), without hidden files and ``~$`` lock files.
    """
    return sorted((p for p in Path(intake_dir).iterdir() if is_workbook(p)), key=lambda p: p.name)


def output_stem(path: Path) -> str:
    """The ``NAME`` of ``NAME.results.json``: the file name without its suffix."""
    return Path(path).stem
