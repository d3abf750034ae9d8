"""``python -m servosize.batch.child REQUEST_PICKLE``: one isolated sizing (see ``isolation``)."""

from __future__ import annotations

import pickle
import sys


def main(argv: list[str]) -> int:
    """Load the pickled ``Request`` at ``argv[0]`` and run it."""
    from servosize.batch.isolation import child_main

    with open(argv[0], "rb") as fh:
        request = pickle.load(fh)
    child_main(request)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
