"""servosize: vendor-neutral sizing of servo-axes after Meoni (2017)."""

from __future__ import annotations

__all__ = ["__version__"]


def __getattr__(name: str) -> str:
    """``servosize.__version__``, looked up on first use (PEP 562).

    The installed distribution's version (``importlib.metadata``), or ``"0.0.0+src"`` when
    running from a source tree that is not installed. Looked up lazily so that ``import
    servosize`` (every command, ``servosize --help`` too) does not import
    ``importlib.metadata`` and scan the installed distributions: 18-29 ms of a 0.2-0.3 s
    ``--help`` (issue 16, bench/RESULTS.md). ``from servosize import __version__`` works as before.
    """
    if name == "__version__":
        from importlib.metadata import PackageNotFoundError, version

        try:
            value = version("servosize")
        except PackageNotFoundError:  # running from a source tree that is not installed
            value = "0.0.0+src"
        globals()["__version__"] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
