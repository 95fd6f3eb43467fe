"""``higsym reproduce`` (the old path): its names, re-exported from :mod:`higsym.paper.reproduce` (their home).

The module's private names (the tests and benchmarks reach a few) are read through from its
home on attribute access, so that they stay one object there (a test that sets one sets it there).
"""

from __future__ import annotations

from .paper import reproduce as home
from .paper.reproduce import check_request, execute_notebooks, main, parse_pd_poles


def __getattr__(name: str):
    if name.startswith("_") and not name.startswith("__") and hasattr(home, name):
        return getattr(home, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["main", "execute_notebooks", "parse_pd_poles", "check_request"]
