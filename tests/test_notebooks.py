"""Every notebook runs headless, top to bottom, without an error in any cell (nbclient).

CI executes the notebooks once, in the documentation build (myst-nb, an error in any cell fails
it), and checks there what :func:`test_notebook_executes` checks here (no error output, some
output): .ci/run sets ``HIGSYM_NOTEBOOKS_IN_DOCS=1`` to skip the second execution. Executing
them takes minutes, so it is a ``slow`` test (``pytest -m slow``), outside the default run.
"""

import os
from pathlib import Path

import pytest

jupytext = pytest.importorskip("jupytext")
nbclient = pytest.importorskip("nbclient")

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("[0-9][0-9]_*.py"))


def test_there_is_one_notebook_per_section():
    # the paper's eight sections, then the guides after them (09: your own element), numbered without gaps
    assert len(NOTEBOOKS) >= 8
    assert [p.stem[:2] for p in NOTEBOOKS] == [f"{i:02d}" for i in range(1, len(NOTEBOOKS) + 1)]


@pytest.mark.slow  # minutes: `pytest -m slow`; CI executes them in the docs build
@pytest.mark.skipif(os.environ.get("HIGSYM_NOTEBOOKS_IN_DOCS") == "1",
                    reason="executed once in this CI run, by the Sphinx build; .ci/run checks their outputs")
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_executes(path, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = jupytext.read(path)
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                            resources={"metadata": {"path": str(path.parent)}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.output_type == "error"]
    assert outputs  # the notebook shows something


def test_reproduce_writes_executed_notebooks_with_outputs(tmp_path):
    import nbformat

    from higsym.reproduce import execute_notebooks

    src = tmp_path / "nb"
    src.mkdir()
    (src / "01_tiny.py").write_text("# %%\nimport higsym\nprint(higsym.cutoff_omega_h(0.4))\n")
    (src / "README.py").write_text("raise SystemExit('not a notebook')\n")  # not numbered: not executed
    out = tmp_path / "out"
    out.mkdir()
    assert execute_notebooks(out, source=src) == ["01_tiny.ipynb"]
    nb = nbformat.read(out / "01_tiny.ipynb", as_version=4)
    assert nb.cells[0].outputs[0].text.startswith("0.7159")


def test_a_kept_kernel_runs_each_notebook_in_a_fresh_namespace(tmp_path):
    # reproduce's workers keep one kernel for their notebooks: the second notebook must not see the first's
    # names or figures, its execution counts start at 1, and a failing cell is still an error
    import nbformat

    from higsym import reproduce

    first, second, third = (tmp_path / "01_a.py", tmp_path / "02_b.py", tmp_path / "03_c.py")
    first.write_text("# %%\nimport os\nsecret = 41\nimport matplotlib.pyplot as plt\nfig = plt.figure()\n"
                     "pid = os.getpid()\nprint(pid)\n")
    second.write_text("# %%\nimport os\nimport matplotlib.pyplot as plt\n"
                      "print('secret' in dir(), len(plt.get_fignums()), os.getpid(), os.getcwd())\n")
    third.write_text("# %%\nprint(undefined_name)\n")
    try:
        a = nbformat.reads(reproduce._execute_notebook(str(first), keep_kernel=True), as_version=4)
        b = nbformat.reads(reproduce._execute_notebook(str(second), keep_kernel=True), as_version=4)
        with pytest.raises(Exception, match="undefined_name"):
            reproduce._execute_notebook(str(third), keep_kernel=True)
    finally:
        for km in reproduce._KEPT_KERNEL:
            from jupyter_core.utils import run_sync

            run_sync(km.shutdown_kernel)(now=True)
        reproduce._KEPT_KERNEL.clear()
    pid = a.cells[0].outputs[0].text.strip()
    assert b.cells[0].outputs[0].text.split() == ["False", "0", pid, str(tmp_path)]  # the same kernel, reset
    assert [c.execution_count for c in b.cells] == [1]
