import atexit
import os
import shutil
import tempfile
from pathlib import Path

# one BLAS thread in every process of the session (the xdist workers, one per core, and the subprocesses and
# notebook kernels they start): the suite is parallel across processes, and OpenBLAS's own threads beside them
# only spin (as in `higsym reproduce`, higsym.reproduce.BLAS_THREADS). Set before numpy is first imported here;
# OPENBLAS_NUM_THREADS=... in the environment still wins
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import pytest  # noqa: E402
from hypothesis import HealthCheck, settings  # noqa: E402
from hypothesis.configuration import set_hypothesis_home_dir  # noqa: E402

# hypothesis's caches (its unicode tables) in the temporary folder, not .hypothesis/ in the working tree
set_hypothesis_home_dir(Path(tempfile.gettempdir()) / "higsym-hypothesis")
# the cache of pure results (higsym._cache: reproduce's results, the slow SymPy derivations): a fresh one
# per test session, never the user's, shared by the xdist workers and the notebooks' kernels (they inherit
# HIGSYM_TEST_CACHE_DIR from the controller, whose conftest runs first), so that the derivations several
# test files use are computed once per session; .ci/run sets it to share one with the docs build
if not os.environ.get("HIGSYM_TEST_CACHE_DIR"):
    os.environ["HIGSYM_TEST_CACHE_DIR"] = tempfile.mkdtemp(prefix="higsym-cache-")
    atexit.register(shutil.rmtree, os.environ["HIGSYM_TEST_CACHE_DIR"], ignore_errors=True)  # the creator's
os.environ["HIGSYM_CACHE_DIR"] = os.environ["HIGSYM_TEST_CACHE_DIR"]
os.environ.pop("HIGSYM_NO_CACHE", None)

# Hypothesis draws the same examples on every run, CI's or a user's (derandomize: the examples follow from each
# test's name, so a user's pytest does not depend on the dice); database=None: no .hypothesis folder in the
# working tree (tests write only into temporary folders). Drawing new examples is opt-in for developers:
# HIGSYM_HYPOTHESIS=explore (or pytest's --hypothesis-profile=explore, which wins); docs/developing.md says how
# a failure found that way becomes a fixed @example
HYPOTHESIS_PROFILES = ("deterministic", "explore")
settings.register_profile("deterministic", max_examples=25, deadline=None, derandomize=True, database=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("explore", max_examples=25, deadline=None, derandomize=False, database=None,
                          print_blob=True, suppress_health_check=[HealthCheck.too_slow])
_profile = os.environ.get("HIGSYM_HYPOTHESIS", "deterministic")
if _profile not in HYPOTHESIS_PROFILES:
    raise ValueError(f"HIGSYM_HYPOTHESIS must be one of {', '.join(HYPOTHESIS_PROFILES)}; got {_profile!r}")
settings.load_profile(_profile)


def pytest_addoption(parser):
    parser.addoption("--update-generated", action="store_true",
                     help="rewrite src/higsym/_generated and derivations/latex when they differ")


@pytest.fixture(autouse=True)
def _close_figures():
    """Every test leaves no open matplotlib figure behind (a worker runs many modules in a row)."""
    yield
    import sys

    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")
