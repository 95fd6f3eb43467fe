"""Atomic file output: write to a temporary name in the target folder, then rename.

An error (or an interrupt) while writing leaves no partial file behind (docs/conventions.md, "Numerics");
a process killed outright can leave only a temporary file, named ``.<name>.higsym-tmp-<random>``
(:data:`TEMP_MARK`), which ``higsym reproduce`` removes from its own folders on the next run.

A written file has the mode a plain ``open(path, "w")`` would give it: ``0o666`` less the process's
umask (``0o644`` under umask ``022``, ``0o600`` under ``077``), or the folder's default ACL. The
temporary file is created with that mode by the kernel itself (``os.open`` with ``0o666``), so the
umask is never read or changed (reading it with ``os.umask`` means setting it, a race with every
other thread that creates a file).
"""

from __future__ import annotations

import errno
import os
import secrets
from pathlib import Path

#: the part of every temporary file's name that marks it as higsym's
TEMP_MARK = ".higsym-tmp-"


#: the mode asked of the kernel for a new file; it applies the umask (or the folder's default ACL)
_NEW_FILE_MODE = 0o666
_ATTEMPTS = 100


def _temporary_beside(path: Path) -> tuple[int, str]:
    """A new higsym-marked temporary file in ``path``'s folder, ``(fd, name)``; the folder's errors name ``path``.

    Created exclusively (``O_EXCL``: never an existing file or a planted link), like ``tempfile.mkstemp``,
    but with the mode of an ordinary new file instead of ``mkstemp``'s fixed ``0o600``.
    """
    if not path.parent.is_dir():
        raise _named(OSError(errno.ENOENT, f"folder {path.parent} does not exist"), path)
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_BINARY", 0)
    for _ in range(_ATTEMPTS):
        name = str(path.parent / f".{path.name}{TEMP_MARK}{secrets.token_hex(6)}")
        try:
            return os.open(name, flags, _NEW_FILE_MODE), name
        except FileExistsError:
            continue
        except OSError as exc:
            raise _named(exc, path) from None
    raise _named(OSError(errno.EEXIST, f"no free temporary name after {_ATTEMPTS} attempts"), path)


def atomic_write(path: str | os.PathLike, data: bytes | str) -> Path:
    """Write ``data`` to ``path`` atomically; the parent folder must exist. Returns the path.

    The file gets the mode of an ordinary new file (``0o666`` less the umask, see the module docstring).

    Examples
    --------
    >>> import os, tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     p = atomic_write(os.path.join(tmp, "h.csv"), "n,a_n\\n")
    ...     with open(os.path.join(tmp, "plain.txt"), "w"):   # an ordinary new file, for its mode
    ...         pass
    ...     p.stat().st_mode == os.stat(os.path.join(tmp, "plain.txt")).st_mode, sorted(os.listdir(tmp))
    (True, ['h.csv', 'plain.txt'])
    """
    path = Path(path)
    fd, tmp = _temporary_beside(path)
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


def check_writable_file(path, option: str) -> Path:
    """``path`` as a file that :func:`atomic_write` can write, checked before any work (nothing is left).

    An empty path or a folder is a ``ValueError`` naming ``option``; a missing or read-only folder
    the ``OSError`` the write would raise (a temporary file is created there and removed).
    """
    if path is None or not str(path).strip():
        raise ValueError(f"{option} must name a file; got an empty path")
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{option} must name a file; {path} is a folder")
    fd, tmp = _temporary_beside(path)
    os.close(fd)
    os.unlink(tmp)
    return path


def _named(exc: OSError, path: Path) -> OSError:
    """The error with the user's path in it (not the temporary file's): one line for the CLI."""
    return OSError(exc.errno, exc.strerror or str(exc), str(path))


__all__ = ["atomic_write", "check_writable_file", "TEMP_MARK"]
