"""Atomic file output: write to a temporary name in the target folder, then rename.

An error (or an interrupt) while writing leaves no partial file behind (docs/conventions.md, "Numerics").
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def atomic_write(path: str | os.PathLike, data: bytes | str) -> Path:
    """Write ``data`` to ``path`` atomically; the parent folder must exist. Returns the path."""
    path = Path(path)
    if not path.parent.is_dir():
        raise _named(OSError(f"folder {path.parent} does not exist"), path)
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    except OSError as exc:
        raise _named(exc, path) from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data.encode() if isinstance(data, str) else data)
        os.replace(tmp, path)
    except BaseException as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise _named(exc, path) from None
        raise
    return path


def _named(exc: OSError, path: Path) -> OSError:
    """The error with the user's path in it (not the temporary file's): one line for the CLI."""
    return OSError(exc.errno, exc.strerror or str(exc), str(path))


__all__ = ["atomic_write"]
