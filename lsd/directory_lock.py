"""One writer per output folder: the lock ``lsd generate``, ``lsd train`` and ``lsd evaluate`` take.

Example:
    >>> import tempfile
    >>> from pathlib import Path
    >>> from lsd.directory_lock import DirectoryLock
    >>> with tempfile.TemporaryDirectory() as d, DirectoryLock(Path(d), "lsd generate"):
    ...     pass
"""

from __future__ import annotations

from pathlib import Path

from planners.errors import LsdError

__all__ = ["DirectoryBusy", "DirectoryLock"]


class DirectoryBusy(LsdError, RuntimeError):
    """Another process holds the folder's lock."""


class DirectoryLock:
    """An exclusive, non-blocking ``flock`` on ``DIR/.lock``, released when the process dies; no-op without fcntl.

    Args:
        directory: the output folder (it must exist).
        command: what takes the lock, for the message (``lsd generate``).
    """

    def __init__(self, directory: Path, command: str = "lsd"):
        self.path = Path(directory) / ".lock"
        self.command = command
        self.fh = None

    def __enter__(self) -> DirectoryLock:
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not POSIX
            return self
        self.fh = open(self.path, "a")
        try:
            fcntl.flock(self.fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self.fh.close()
            self.fh = None
            raise DirectoryBusy(f"{self.path.parent}: expected no other process writing there, got one holding "
                                f"{self.path} (another `{self.command}` still running?)") from None
        return self

    def __exit__(self, *exc) -> None:
        if self.fh is not None:
            self.fh.close()  # closing releases the lock
            self.fh = None
