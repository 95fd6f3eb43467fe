"""The documentation contract: every public module declares ``__all__``, and every public function
and class it lists has a numpydoc docstring with an ``Examples`` section (run by the doctests)."""

from __future__ import annotations

import doctest
import importlib
import inspect
import pkgutil
import re
from pathlib import Path

import pytest

import higsym

ROOT = Path(__file__).resolve().parents[1]


def public_modules() -> list[str]:
    names = ["higsym"]
    for info in pkgutil.walk_packages(higsym.__path__, "higsym."):
        if not any(part.startswith("_") for part in info.name.split(".")[1:]):
            names.append(info.name)
    return names


def public_objects():
    for name in public_modules():
        module = importlib.import_module(name)
        for attr in getattr(module, "__all__", ()):
            obj = getattr(module, attr)
            if (inspect.isfunction(obj) or inspect.isclass(obj)) and obj.__module__ == name:
                yield f"{name}.{attr}", obj


EXAMPLES = re.compile(r"^Examples\n-{8,}\n(.*\n)*?>>> ", re.M)


@pytest.mark.parametrize("name", public_modules())
def test_every_public_module_declares_all(name):
    assert isinstance(getattr(importlib.import_module(name), "__all__", None), list), name


def test_every_public_function_and_class_has_a_numpydoc_example():
    objects = dict(public_objects())
    assert len(objects) > 50  # the walk found the API
    missing = sorted(name for name, obj in objects.items() if not EXAMPLES.search(inspect.getdoc(obj) or ""))
    assert not missing, f"{len(missing)} of {len(objects)} lack an Examples section with a doctest: {missing}"


def test_the_documentation_landing_page_runs():
    result = doctest.testfile(str(ROOT / "docs" / "index.md"), module_relative=False,
                              optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0


README_BLOCKS = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)


def test_the_readme_shows_python_examples():
    assert len(README_BLOCKS) >= 1


# blocks that take a minute (a closed-loop sweep of 50 orbits) run under the slow marker, which CI runs
SLOW_BLOCKS = ("closed_loop_hosidf(",)


@pytest.mark.parametrize("index", [
    pytest.param(i, marks=[pytest.mark.slow] if any(w in b for w in SLOW_BLOCKS) else [])
    for i, b in enumerate(README_BLOCKS)])
def test_every_python_block_of_the_readme_runs_as_written(index, monkeypatch, tmp_path):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.chdir(tmp_path)  # a block that writes files writes them here
    try:
        exec(compile(README_BLOCKS[index], f"README.md python block {index}", "exec"), {"__name__": "__main__"})
    finally:
        import matplotlib.pyplot as plt

        plt.close("all")  # the blocks' figures must not pile up for the tests after them


# the user guide's pages: their Python blocks run too, those the README already runs once (the same text) skipped
GUIDE_PAGES = ("harmonics", "elements", "loops", "orbits", "timedomain", "paper")
GUIDE_BLOCKS = [(page, i, b) for page in GUIDE_PAGES
                for i, b in enumerate(re.findall(r"```python\n(.*?)```", (ROOT / "docs" / f"{page}.md").read_text(),
                                                 re.S))
                if b not in README_BLOCKS]


def test_the_guide_pages_show_python_examples():
    pages = {page for page, _, b in GUIDE_BLOCKS} | {p for p in GUIDE_PAGES for b in README_BLOCKS
                                                       if b in (ROOT / "docs" / f"{p}.md").read_text()}
    assert pages == set(GUIDE_PAGES), f"guide pages without a Python example: {set(GUIDE_PAGES) - pages}"


@pytest.mark.parametrize("page,index,block", [
    pytest.param(p, i, b, marks=[pytest.mark.slow] if any(w in b for w in SLOW_BLOCKS) else [], id=f"{p}:{i}")
    for p, i, b in GUIDE_BLOCKS])
def test_every_python_block_of_the_guide_runs_as_written(page, index, block, monkeypatch, tmp_path):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.chdir(tmp_path)
    try:
        exec(compile(block, f"docs/{page}.md python block {index}", "exec"), {"__name__": "__main__"})
    finally:
        import matplotlib.pyplot as plt

        plt.close("all")


def test_the_top_level_namespace_offers_the_loop_api_on_first_use():
    import subprocess
    import sys

    code = ("import sys, higsym; before = {m for m in sys.modules if m.startswith('higsym.')}; "
            "names = [n for n in higsym.__all__ if getattr(higsym, n) is None]; "
            "print(names, 'higsym.loop' in before, 'higsym.certificates' in before, higsym.Loop.__module__, "
            "higsym.certify.__module__, 'Loop' in dir(higsym))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["[]", "False", "False", "higsym.loop", "higsym.certificates", "True"]
    with pytest.raises(AttributeError, match="no attribute 'Lop'"):
        higsym.Lop  # noqa: B018
