"""servosize: vendor-neutral sizing of servo-axes after Meoni (2017)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("servosize")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+src"

__all__ = ["__version__"]
