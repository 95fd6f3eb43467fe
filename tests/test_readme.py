"""Every shell command of README.md and docs/index.md runs as written, from a temporary folder
outside the repository, and writes nothing into the working tree (the Python blocks are run the
same way by tests/test_docs.py).

A few commands are checked by a cheaper equivalent, each said where it is decided (``_plan``):

* ``python3 -m venv .venv``: this interpreter's environment is such a venv (made by .ci/run);
* ``.venv/bin/pip install -e '.[extra]'``: the extra exists in pyproject.toml and every one of its
  requirements (and the base dependencies) is installed in this environment. The README's test
  command installs ``.[test]``, which holds every extra a test needs (``reproduce`` among them): an
  extra outside it (``docs``) that is not installed here skips its command with that reason;
* ``.venv/bin/python -m pytest``: ``--collect-only`` from the clone's root (where the README runs it;
  the suite itself is what runs this test);
* ``.venv/bin/sphinx-build ...``: sphinx-build is installed (else skipped, as its ``docs`` extra);
  .ci/run runs the README's documentation line as written;
* ``higsym emit`` (it rewrites the checked-in generated code): ``python derivations/generate.py
  --check`` (the README's equal), by its path from the temporary folder; it compares exactly what
  the write form would write;
* ``higsym reproduce --out out``: run as written (into the temporary folder) under the ``slow``
  marker; the default run has tests/test_reproduce.py's smaller reproduce. .ci/run runs the README's
  reproduce line itself, as written, in its own fresh venv and checks its output
  (``HIGSYM_CI_RUNS_README_REPRODUCE`` set: skipped here with that reason). The
  ``emit``, ``errata`` and ``verify`` commands are ``slow`` too (``_is_slow``): their work is done
  in-process by default tests.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest

tomllib = pytest.importorskip("tomllib")  # Python >= 3.11 (CI's)

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
SOURCES = ("README.md", "docs/index.md")


def _commands() -> list[tuple[str, str]]:
    found = []
    for name in SOURCES:
        for block in re.findall(r"```bash\n(.*?)```", (ROOT / name).read_text(), re.S):
            for line in block.splitlines():
                line = re.sub(r"\s+#.*$", "", line).strip()  # a trailing comment (none of them quote a '#')
                if line:
                    found.append((name, line))
    return found


COMMANDS = _commands()


def _extras() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]


def _installed(requirement: str) -> bool:
    name = re.split(r"[\[<>=!~; ]", requirement, maxsplit=1)[0]
    if name == "higsym":
        return True
    try:
        metadata.distribution(name)
    except metadata.PackageNotFoundError:
        return False
    return True


def _closure(extras: list[str]) -> set[str]:
    """The extras named and those they include (``higsym[loops]`` inside another extra)."""
    project, seen, todo = _extras(), set(), list(extras)
    while todo:
        extra = todo.pop()
        assert extra in project["optional-dependencies"], f"no extra {extra!r} in pyproject.toml"
        if extra not in seen:
            seen.add(extra)
            for r in project["optional-dependencies"][extra]:
                own = re.fullmatch(r"higsym\[([\w,]+)\]", r)
                todo += own.group(1).split(",") if own else []
    return seen


#: the extra of the README's test command: every extra it includes must be installed wherever the tests run
TEST_EXTRA = "test"


def _check_install(extra_spec: str) -> None:
    """``pip install -e '.[a,b]'``: the extras exist and their requirements are installed here (an extra
    outside the test extra's that is not installed: skipped with that reason)."""
    project = _extras()
    match = re.fullmatch(r"\.(?:\[([\w,]+)\])?", extra_spec)
    assert match, f"install spec {extra_spec!r} is not '.' or '.[extra]'"
    missing = [r for r in project["dependencies"] if not _installed(r)]
    extras = _closure(match.group(1).split(",") if match.group(1) else [])
    for extra in sorted(extras):
        missing += [r for r in project["optional-dependencies"][extra]
                    if not re.fullmatch(r"higsym\[([\w,]+)\]", r) and not _installed(r)]
    outside = sorted(extras - _closure([TEST_EXTRA]))
    if missing and outside:
        pytest.skip(f"{extra_spec} needs {missing}, not installed here: the extras {outside} are not part of "
                    f"'.[{TEST_EXTRA}]' (the README's test command); .ci/run runs this line as written")
    assert not missing, f"{extra_spec} needs {missing}, not installed in this environment"


def _plan(command: str) -> list[tuple[list[str], Path | None]]:
    """The argument lists to run (cwd None: the temporary folder) for one README line."""
    runs = []
    for part in (p.strip() for p in command.split("&&")):
        argv = shlex.split(part)
        if argv[:3] == ["python3", "-m", "venv"]:
            continue  # cheaper equivalent: this environment
        if argv[0].startswith(".venv/bin/"):
            argv[0] = str(BIN / argv[0].removeprefix(".venv/bin/"))
        elif argv[0] in ("higsym", "python"):
            argv[0] = str(BIN / "higsym") if argv[0] == "higsym" else sys.executable
        tool = Path(argv[0]).name
        if tool == "pip":
            assert argv[1:3] == ["install", "-e"] and len(argv) == 4, part
            _check_install(argv[3])
        elif tool.startswith("python") and argv[1:3] == ["-m", "pytest"]:
            runs.append(([sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider",
                          *argv[3:]], ROOT))
        elif tool == "sphinx-build":
            # .ci/run runs the README's documentation line as written (read from README.md); here the
            # tool is checked to be there (it comes with the docs extra, checked above)
            assert "setup_line docs" in (ROOT / ".ci" / "run").read_text(), f"CI does not run {part!r}"
            runs.append(([argv[0], "--version"], None))
        elif tool == "higsym" and argv[1:2] == ["emit"] and "--check" not in argv:
            # the README's equal, python derivations/generate.py, from this folder by its path; --check
            # compares exactly what the write form would write into the source tree
            runs.append(([sys.executable, str(ROOT / "derivations" / "generate.py"), *argv[2:], "--check"], None))
        else:
            runs.append((argv, None))
    return runs


_RAN: set = set()


def _is_slow(command: str) -> bool:
    """The commands whose work a default test already does in-process (emit --check: test_generated;
    errata: test_errata; verify: the verification doctest and test_cli) or that are the whole job
    (reproduce: test_reproduce runs a smaller one): run as written under ``slow``, which CI runs."""
    return any(word in command for word in ("reproduce", "higsym verify", "higsym emit", "higsym errata"))


@pytest.mark.parametrize("source,command", [
    pytest.param(s, c, marks=[pytest.mark.slow] if _is_slow(c) else []) for s, c in COMMANDS
], ids=[f"{s}:{c[:60]}" for s, c in COMMANDS])
def test_every_shell_command_runs_as_written_from_a_temporary_folder(source, command, tmp_path):
    before = set(os.listdir(ROOT))
    env = dict(os.environ, MPLBACKEND="Agg")
    for argv, cwd in _plan(command):
        if argv[1:2] == ["reproduce"] and os.environ.get("HIGSYM_CI_RUNS_README_REPRODUCE"):
            pytest.skip("higsym reproduce: run as written by .ci/run, in its own fresh venv, which checks its output")
        if (tuple(argv), cwd) in _RAN:
            continue  # the same command in README.md and docs/index.md: run once
        _RAN.add((tuple(argv), cwd))
        proc = subprocess.run(argv, cwd=cwd or tmp_path, capture_output=True, text=True, env=env, timeout=900)
        assert proc.returncode == 0, f"{source}: {shlex.join(argv)} exited {proc.returncode}:\n{proc.stderr[-2000:]}"
    assert set(os.listdir(ROOT)) <= before, f"{command} wrote {sorted(set(os.listdir(ROOT)) - before)} into the repo"


def test_the_readme_says_where_commands_run_and_has_no_usage_brackets():
    assert len(COMMANDS) >= 10
    bracketed = [c for _, c in COMMANDS if re.search(r"\s\[-", c)]
    assert not bracketed, f"commands written with usage brackets: {bracketed}"
    relative = [c for _, c in COMMANDS if re.match(r"python3? (derivations|benchmarks)/", c)]
    assert not relative, f"commands that work only from the clone's root: {relative}"


def test_table_command_writes_where_it_says(tmp_path):
    line = next(c for _, c in COMMANDS if c.startswith("higsym table") and "-o h.csv" in c)
    for argv, _ in _plan(line):
        subprocess.run(argv, cwd=tmp_path, check=True, capture_output=True)
    assert (tmp_path / "h.csv").read_text().strip().splitlines()[-1].startswith("10001,")

