"""One batch (or watch) per OUT_DIR: an exclusive ``flock`` on ``OUT_DIR/.servosize-batch.lock``.

The kernel drops the lock when its holder dies (even by ``kill -9``), so a stale lock file
never blocks the next run. The file holds the holder's PID and host for the message.
"""

from __future__ import annotations

import fcntl
import os
import socket
from pathlib import Path

LOCK_NAME = ".servosize-batch.lock"


class BatchLocked(RuntimeError):
    """Another batch holds the lock of this OUT_DIR."""

    def __init__(self, out_dir: Path, holder: str):
        self.out_dir = out_dir
        self.holder = holder
        super().__init__(
            f"another servosize batch ({holder}) is running on {out_dir}; "
            f"wait for it to finish or stop it (lock file {Path(out_dir) / LOCK_NAME})"
        )


class BatchLock:
    """Context manager holding the exclusive lock of ``out_dir``.

    Raises
    ------
    BatchLocked
        When another process holds it (does not wait).
    """

    def __init__(self, out_dir: Path):
        self.path = Path(out_dir) / LOCK_NAME
        self._fd: int | None = None

    def acquire(self) -> None:
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 200, 0).decode(errors="replace").strip() or "PID unknown"
            os.close(fd)
            raise BatchLocked(self.path.parent, holder) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"PID {os.getpid()} on {socket.gethostname()}\n".encode(), 0)
        self._fd = fd

    def release(self) -> None:
        if self._fd is not None:
            os.ftruncate(self._fd, 0)
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> BatchLock:
        self.acquire()
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()
