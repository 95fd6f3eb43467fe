"""The paper's own material: its PID example, its figures and ``higsym reproduce``, which regenerates its results.

The library (every module of :mod:`higsym` but the command line, :mod:`higsym.cli`, and the old paths
of these modules) never imports this package (an import-linter contract, docs/architecture.md); it
imports the library.

* :mod:`higsym.paper.closedloop`: the PID example of Section IV (the paper's parameters, the step-response
  metrics, the reference checks), on the library's :func:`higsym.loop.pid_loop`;
* :mod:`higsym.paper.plots`: the paper's figures, one function each;
* :mod:`higsym.paper.reproduce`: ``higsym reproduce``, the paper's results regenerated into a folder.

The paper's equations and its errata are SymPy and stay in :mod:`higsym.symbolic` (``symbolic.paper``,
``symbolic.errata``), imported on request only; the verification gate of the emitted kernels is the
library's (:mod:`higsym.verification`: the emitter refuses to write a kernel that fails it).

Examples
--------
>>> from higsym.paper import closedloop
>>> closedloop.OMEGA_C == 200 * 3.141592653589793
True
"""

from __future__ import annotations

__all__: list[str] = []
