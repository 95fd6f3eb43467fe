"""Parameter sweeps of the HOSIDF on any ``concurrent.futures.Executor``.

One task per point of the parameter grid evaluates ``model(**point).hosidf(n, omega, dps)``
over all ``n`` and ``omega`` (vectorized inside the task). The executor is a process pool
by default; pass ``client.get_executor()`` of a ``dask.distributed.Client`` to run on a
cluster, or ``executor="serial"`` to stay in this process. Results do not depend on the
executor: each task is a pure function of its point.

Example
-------
>>> import numpy as np
>>> from higsym.sweeps import sweep
>>> s = sweep(alpha=[0.2, 0.5], omega_h=[1.0], k_h=[1.0], omega=np.logspace(-1, 1, 3), executor="serial")
>>> s.values.shape      # (alpha, omega_h, k_h, omega)
(2, 1, 1, 3)
"""

from __future__ import annotations

import itertools
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np


@dataclass
class Sweep:
    """``values[i_1, ..., i_k, ...]``: the HOSIDF at grid point ``(i_1, ..., i_k)``, then the ``(n, omega)`` axes."""

    names: tuple[str, ...]
    grid: dict
    n: Any
    omega: Any
    values: np.ndarray


def _task(model, point: dict, n, omega, dps):
    return model(**point).hosidf(n, omega, dps=dps)


def sweep(model=None, n: Any = 1, omega: Any = 1.0, dps: int | None = None,
          executor: Executor | str | None = None, **grid: Sequence) -> Sweep:
    """The HOSIDF ``N_n(omega)`` over the Cartesian product of the parameter sequences in ``grid``.

    Parameters
    ----------
    model : class, default :class:`higsym.FractionalHIGS`
        Called as ``model(**point)``; any picklable model class with ``hosidf``.
    n, omega : array_like
        Harmonics and frequencies, broadcast against each other inside each task.
    dps : int, optional
        mpmath digits (values are then an object array of ``mpc``).
    executor : Executor, ``"serial"`` or None
        ``None`` makes a ``ProcessPoolExecutor`` for the call; ``"serial"`` maps in-process.
    **grid : sequences
        One sequence per model parameter, e.g. ``alpha=[...], omega_h=[...], k_h=[...]``.
    """
    if model is None:
        from .model import FractionalHIGS as model
    if not grid:
        raise ValueError("sweep needs at least one parameter sequence, e.g. alpha=[0.5]")
    names = tuple(grid)
    seqs = []
    for name in names:
        seq = list(np.atleast_1d(np.asarray(grid[name], dtype=object)).ravel())
        if not seq:
            raise ValueError(f"{name} must hold at least one value")
        seqs.append(seq)
    points = [dict(zip(names, combo)) for combo in itertools.product(*seqs)]
    model(**points[0])  # validate eagerly: bad input raises here, not in a worker
    args = [(model, p, n, omega, dps) for p in points]
    if executor == "serial":
        results = [_task(*a) for a in args]
    elif executor is None:
        with ProcessPoolExecutor() as pool:
            results = list(pool.map(_task, *zip(*args)))
    elif isinstance(executor, Executor) or hasattr(executor, "map"):
        results = list(executor.map(_task, *zip(*args)))
    else:
        raise TypeError(f"executor must be a concurrent.futures.Executor, 'serial' or None; got {executor!r}")
    shape = tuple(len(s) for s in seqs)
    values = np.array(results, dtype=object if dps else complex)
    values = values.reshape(shape + values.shape[1:])
    return Sweep(names=names, grid=dict(zip(names, seqs)), n=n, omega=omega, values=values)


__all__ = ["Sweep", "sweep"]
