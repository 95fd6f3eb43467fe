"""The house: the layers of docs/architecture.md (import-linter), in-package imports at the top."""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from importlinter import configuration  # the test extra
from importlinter.application import use_cases

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "higsym"
#: (module, imported module prefix) pairs allowed inside functions (docs/architecture.md)
LAZY = (("higsym.cli", "higsym."), ("*", "higsym.symbolic"), ("higsym.harmonics", "higsym._generated"),
        ("higsym.reset", "higsym._generated"))


def _module(path: Path) -> str:
    parts = list(path.relative_to(SRC.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports_inside_functions():
    for path in sorted(SRC.rglob("*.py")):
        if "_generated" in path.parts or "symbolic" in path.parts:
            continue
        name = _module(path)
        package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
        tree = ast.parse(path.read_text())
        top = {id(node) for node in tree.body}
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level and id(node) not in top:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
                yield name, target, node.lineno


def test_in_package_imports_are_at_the_top():
    hidden = [f"{m} imports {t} at line {line}" for m, t, line in _imports_inside_functions()
              if not any(m == lm and t.startswith(lt) or lm == "*" and t.startswith(lt) for lm, lt in LAZY)]
    assert not hidden, "in-package imports inside functions: " + "; ".join(hidden)


def test_the_layers_hold(tmp_path):
    configuration.configure()  # its cache in a temporary folder: nothing is written into the working tree
    kept = use_cases.lint_imports(config_filename=str(ROOT / "pyproject.toml"), cache_dir=str(tmp_path), no_logo=True)
    assert kept, "lint-imports: a contract broke"


LIBRARY = ("architectures", "bifurcation", "certificates", "cglp", "composite", "discrete", "element", "frd",
           "harmonics", "linear", "loop", "model", "orbit", "orbits", "periodic", "quadrature", "response", "sweeps",
           "switching", "tables", "timedomain", "verification")


def test_importing_the_whole_library_loads_nothing_of_the_paper():
    """The forbidden contract read statically; here the modules are imported and ``sys.modules`` is read."""
    code = ("import importlib, pkgutil, sys, higsym\n"
            f"for name in {LIBRARY!r}:\n"
            "    module = importlib.import_module('higsym.' + name)\n"
            "    for info in pkgutil.walk_packages(getattr(module, '__path__', []), module.__name__ + '.'):\n"
            "        importlib.import_module(info.name)\n"
            "print(sorted(m for m in sys.modules if m.startswith('higsym.paper') or m in "
            "('higsym.closedloop', 'higsym.plots', 'higsym.reproduce', 'higsym.cli')))")
    env = {**os.environ, "PYTHONPATH": str(SRC.parent)}
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]", result.stdout


def test_the_contracts_break_on_an_upward_import_an_import_of_the_paper_and_a_cycle(tmp_path):
    """Each contract fails when its rule is broken in a copy of the package (the contracts are not vacuous)."""
    plants = {"tables": ("tables.py", "from .paper import closedloop as _paper\n"),  # results -> the paper
              "model": ("model.py", "from . import loop as _loop\n"),  # elements -> loop, an upward import
              "cycle": ("element.py", "from . import composite as _composite\n")}  # composite imports element
    broken = {}
    for what, (name, line) in plants.items():
        copy = tmp_path / what
        shutil.copytree(SRC, copy / "src" / "higsym", ignore=shutil.ignore_patterns("__pycache__"))
        shutil.copy(ROOT / "pyproject.toml", copy / "pyproject.toml")
        with open(copy / "src" / "higsym" / name, "a") as f:
            f.write(line)
        code = ("import sys\nfrom importlinter import configuration\nfrom importlinter.application import use_cases\n"
                                "configuration.configure()\n"
                f"sys.exit(0 if use_cases.lint_imports(config_filename={str(copy / 'pyproject.toml')!r}, "
                f"cache_dir={str(copy / 'cache')!r}, no_logo=True) else 1)")
        env = {**os.environ, "PYTHONPATH": str(copy / "src")}
        result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=copy,
                                timeout=300)
        broken[what] = [line.split(" BROKEN")[0].strip() for line in result.stdout.splitlines() if "BROKEN" in line]
        assert result.returncode == 1, (what, result.stdout[-2000:], result.stderr[-2000:])
    assert any("never imports the paper" in c for c in broken["tables"]), broken
    assert any("groups" in c for c in broken["model"]), broken
    assert any("without cycles" in c for c in broken["cycle"]), broken


def test_the_papers_modules_and_the_front_are_short():
    """No module of the paper or the front over 1000 lines, no function over 120 (issue 32)."""
    long = []
    for path in sorted((SRC / "paper").glob("*.py")) + [SRC / "cli.py"]:
        text = path.read_text()
        if text.count("\n") > 1000:
            long.append(f"{path.name}: {text.count(chr(10))} lines")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.end_lineno - node.lineno + 1 > 120:
                long.append(f"{path.name}:{node.name} ({node.end_lineno - node.lineno + 1} lines)")
    assert not long, long


def test_the_old_paths_of_the_paper_re_export_its_names_and_read_its_moved_private_names():
    import higsym.paper.closedloop
    import higsym.paper.plots
    import higsym.paper.reproduce
    from higsym import closedloop, plots, reproduce
    from higsym.paper import _notebooks, _workers

    for old, home in ((closedloop, higsym.paper.closedloop), (plots, higsym.paper.plots),
                      (reproduce, higsym.paper.reproduce)):
        assert old.__all__ == home.__all__
        for name in old.__all__:
            assert getattr(old, name) is getattr(home, name), (old.__name__, name)
    assert reproduce._KEPT_KERNEL is _notebooks.KEPT_KERNEL
    assert reproduce._execute_notebook is _notebooks.execute_notebook
    assert reproduce._Scheduler is _workers.Scheduler
    assert reproduce._pid_row_task is higsym.paper.reproduce._pid_row_task
    for name in reproduce.MOVED:
        assert getattr(reproduce, name) is not None, name
    with pytest.raises(AttributeError, match="_no_such_name"):
        reproduce._no_such_name  # noqa: B018
