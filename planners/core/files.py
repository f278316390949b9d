"""Atomic file writes: a temporary file beside the target, fsync, then ``os.replace``.

A reader sees the old file or the new one, never half of one; an interrupted
long job leaves no torn file behind. Files get mode 0666 less the umask (as
``open`` would), not ``mkstemp``'s 0600.

Example:
    >>> import tempfile, pathlib
    >>> from planners.core.files import write_json_atomic
    >>> with tempfile.TemporaryDirectory() as d:
    ...     write_json_atomic(pathlib.Path(d) / "a.json", {"x": 1})
    ...     (pathlib.Path(d) / "a.json").read_text().strip()
    '{\\n "x": 1\\n}'
"""

from __future__ import annotations

import json
import os
import secrets
from pathlib import Path
from typing import Any

from planners.errors import InvalidInput


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (creating the parent folder).

    A symlink is written through (its target is replaced, the link stays); a
    folder, FIFO or device at ``path`` is refused, never replaced.

    Raises:
        InvalidInput: ``path`` is a folder or a special file.
    """
    path = Path(path)
    if path.is_symlink():
        path = Path(os.path.realpath(path))
    if path.exists() and not path.is_file():
        kind = "a folder" if path.is_dir() else "a special file"
        raise InvalidInput(str(path), "a regular file or a new path (never replaced: folders, FIFOs, devices)", kind)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp"
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if tmp.exists():
            tmp.unlink()
        raise


def write_json_atomic(path: str | os.PathLike, data: Any) -> None:
    """Write ``data`` as indented JSON to ``path`` atomically."""
    atomic_write_bytes(path, (json.dumps(data, indent=1) + "\n").encode())
