"""``higsym reproduce`` (the old path): its names, re-exported from their home, :mod:`higsym.paper.reproduce`.

The private names that lived here (the tests and benchmarks reach a few) are read from their
homes on attribute access (:data:`MOVED`), so that each stays one object there: setting one on
this module changes nothing; set it in its home.
"""

from __future__ import annotations

import importlib

from .paper.reproduce import check_request, execute_notebooks, main, parse_pd_poles

#: private names that lived here -> (their module, their name there)
MOVED = {
    **{name: ("higsym.paper._folder", name.lstrip("_")) for name in (
        "_Cache", "_Lines", "_Folder", "_listed", "_prepare", "_save_figure", "_write_table")},
    "_bar": ("higsym.paper._folder", "progress_bar"),
    "_version": ("higsym.paper._folder", "package_version"),
    **{name: ("higsym.paper._notebooks", name.lstrip("_")) for name in (
        "_RESET_CELL", "_KEPT_KERNEL", "_kept_kernel_manager", "_SignalsKept", "_execute_notebook",
        "_execute_in_kept_kernel", "_notebook_paths")},
    **{name: ("higsym.paper._workers", name.lstrip("_")) for name in (
        "_Scheduler", "_warm", "_one_blas_thread", "_worker_signals", "_process_stat", "_descendants",
        "_connection_file", "_alive", "_wait_gone", "_stop_processes", "_SignalsDeferred", "_shut_down")},
    "_signal": ("higsym.paper._workers", "signal_if_alive"),
}


def __getattr__(name: str):
    if name in MOVED:
        module, new = MOVED[name]
        return getattr(importlib.import_module(module), new)
    home = importlib.import_module("higsym.paper.reproduce")
    if name.startswith("_") and not name.startswith("__") and hasattr(home, name):
        return getattr(home, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["main", "execute_notebooks", "parse_pd_poles", "check_request"]
