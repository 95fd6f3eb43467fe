"""The BLAS threads of the orbit solver's process: its dense algebra runs on one thread (:data:`BLAS_THREADS`).
"""

from __future__ import annotations

import contextlib
import ctypes
import functools

#: the BLAS threads of the orbit solver's own process (``None``: as configured). Its dense algebra is of size
#: 1000 at most, where the OpenBLAS threads' spinning costs more CPU time than they save (measured 5x on a loaded
#: 2-core machine), and sweeps run one process per core anyway
BLAS_THREADS: int | None = 1


def blas_libraries() -> list:
    """The OpenBLAS libraries loaded into this process (numpy's and scipy's) that set their threads per calling
    thread (``openblas_set_num_threads_local``); none where that cannot be found out (not Linux)."""
    global _BLAS
    if _BLAS is None:
        _BLAS = []
        try:
            with open("/proc/self/maps") as maps:
                paths = sorted({line.split()[-1] for line in maps if "openblas" in line.lower() and "/" in line})
            for path in paths:
                lib = ctypes.CDLL(path)
                setter = getattr(lib, "openblas_set_num_threads_local", None)
                if setter is not None:
                    setter.restype, setter.argtypes = ctypes.c_int, [ctypes.c_int]
                    _BLAS.append(setter)
        except OSError:
            _BLAS = []
    return _BLAS


_BLAS = None


def with_blas_threads(function):
    """``function`` run within :func:`blas_threads`."""
    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        with blas_threads():
            return function(*args, **kwargs)
    return wrapper


@contextlib.contextmanager
def blas_threads(threads: int | None = None):
    """Within the block, the calling thread's BLAS calls use ``threads`` threads (default :data:`BLAS_THREADS`;
    ``None``: unchanged); the results are the same to rounding."""
    threads = BLAS_THREADS if threads is None else threads
    setters = blas_libraries() if threads else []
    before = [setter(int(threads)) for setter in setters]
    try:
        yield
    finally:
        for setter, value in zip(setters, before):
            setter(value)


__all__ = ["BLAS_THREADS"]
