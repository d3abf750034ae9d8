"""The user's private cache folders (issue 16): ``$XDG_CACHE_HOME/servosize/NAME``.

One rule for every on-disk cache of servosize (pint's parsed definitions, ``servosize.units``;
the parsed catalogs, ``servosize.catalogs.cache``): the folder is created private (0700) and
used only when it belongs to this user and nobody else can write to it, since the caches
hold data this process trusts (pint's pickles, parsed catalog values). Anything else (no
home, a read-only disk, a folder of another user or one that is group- or world-writable):
no cache, never an error.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["private_folder"]


def private_folder(name: str, off_env: str) -> Path | None:
    """The private cache folder ``NAME`` under the user cache folder, or None.

    Parameters
    ----------
    name : str
        Sub-folder of ``$XDG_CACHE_HOME/servosize`` (default ``~/.cache/servosize``).
    off_env : str
        An environment variable that, set to anything non-empty, turns the cache off.

    Returns
    -------
    Path or None
        The folder (created with mode 0700 if missing), or None when switched off, when it
        cannot be created, when it is not this user's, or when others can write to it.
    """
    if os.environ.get(off_env):
        return None
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    folder = os.path.join(base, "servosize", name)
    try:
        os.makedirs(folder, mode=0o700, exist_ok=True)
        st = os.stat(folder)
    except OSError:
        return None
    if st.st_uid != os.getuid() or st.st_mode & 0o022 or not os.access(folder, os.W_OK):
        return None
    return Path(folder)
