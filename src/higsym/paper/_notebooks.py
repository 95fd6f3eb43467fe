"""``higsym reproduce``'s notebooks: each executed in a fresh kernel or in one kept by the worker process.
"""

from __future__ import annotations

import signal
import subprocess
import threading
from pathlib import Path
from typing import Callable

from .._io import atomic_write

NOTEBOOKS = Path(__file__).resolve().parents[3] / "notebooks"

#: run in a kept kernel before each notebook after its first: what a fresh kernel would not have (the last
#: notebook's names, its open figures, the once-only warning registries) removed; the imports stay
RESET_CELL = """%reset -f
import sys as _sys
import matplotlib.pyplot as _plt
_plt.close("all")
for _module in list(_sys.modules.values()):
    getattr(_module, "__warningregistry__", {}).clear()
del _sys, _plt, _module
"""

#: this process's kept kernel (:func:`execute_notebook` with ``keep_kernel``): its manager, or empty
KEPT_KERNEL: list = []


def kept_kernel_manager():
    """The kernel manager kept by this (worker) process, started on the first call; shut down at its exit."""
    from multiprocessing import util

    from jupyter_client.manager import AsyncKernelManager
    from jupyter_core.utils import run_sync

    if KEPT_KERNEL and KEPT_KERNEL[0].has_kernel:
        return KEPT_KERNEL[0], False
    km = AsyncKernelManager(kernel_name="python3")
    KEPT_KERNEL[:] = [km]
    # a pool's worker leaves through multiprocessing's exit handlers, not atexit (the kernel also stops
    # by itself when this process dies: ipykernel watches its parent)
    util.Finalize(km, run_sync(km.shutdown_kernel), kwargs={"now": True}, exitpriority=10)
    return km, True


class SignalsKept:
    """SIGINT's and SIGTERM's handlers as they were before the block (main thread; elsewhere a no-op).

    nbclient adds its own handlers to its event loop while a notebook runs and, on removing them,
    leaves SIGINT at Python's default handler (raise KeyboardInterrupt), whatever it was before: a
    worker's ``SIG_IGN`` (:func:`higsym.paper._workers.worker_signals`) would be lost after its first notebook.
    """

    def __enter__(self):
        main = threading.current_thread() is threading.main_thread()
        self.old = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)} if main else {}
        return self

    def __exit__(self, *exc) -> None:
        for sig, handler in self.old.items():
            if handler is not None:  # None: set outside Python, not restorable from here
                signal.signal(sig, handler)


def execute_notebook(path: str, timeout: int = 600, keep_kernel: bool = False) -> str:
    """The notebook ``path`` (jupytext percent format) executed, as ``.ipynb`` text.

    In a fresh kernel; with ``keep_kernel`` in this process's kept kernel (started by the first
    call), whose namespace is reset before each notebook after the first (:data:`RESET_CELL`:
    names, figures and warning registries cleared, imported modules kept): the kernel's start-up
    and the imports of numpy, matplotlib and higsym are paid once per process instead of once per
    notebook. Each notebook's execution counts still start at 1. Runs in a worker process of
    :func:`higsym.paper.reproduce.main` (which keeps a kernel in each worker; CI's documentation build executes every
    notebook in a fresh kernel of its own), or in this one for :func:`execute_notebooks`.
    """
    import jupytext
    import nbformat
    from nbclient import NotebookClient

    path = Path(path)
    nb = jupytext.read(path)
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    resources = {"metadata": {"path": str(path.parent)}}
    # the kernel's own start-up chatter (ipykernel's transport warning) would break the progress lines;
    # a failing cell is still an error output in the notebook and an exception here
    with SignalsKept():
        if keep_kernel:
            return execute_in_kept_kernel(nb, path, timeout, resources)
        NotebookClient(nb, timeout=timeout, kernel_name="python3", resources=resources).execute(
            stderr=subprocess.DEVNULL)
    return nbformat.writes(nb)


def execute_in_kept_kernel(nb, path: Path, timeout: int, resources: dict) -> str:
    import nbformat
    from nbclient import NotebookClient

    km, new = kept_kernel_manager()
    if not new:
        reset = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(RESET_CELL + f"__import__('os').chdir("
                                                                          f"{str(path.parent)!r})\n")])
        client = NotebookClient(reset, km=km, timeout=60)
        try:
            client.execute()
        finally:
            client.kc.stop_channels()
    client = NotebookClient(nb, km=km, timeout=timeout, kernel_name="python3", resources=resources)
    try:
        client.execute(stderr=subprocess.DEVNULL, cwd=str(path.parent))
    finally:
        if client.kc is not None:
            client.kc.stop_channels()
    return nbformat.writes(nb)


def notebook_paths(source: Path = NOTEBOOKS) -> list[Path]:
    return sorted(source.glob("[0-9][0-9]_*.py"))


def execute_notebooks(outdir: Path, source: Path = NOTEBOOKS, timeout: int = 600,
                      progress: Callable[[str], None] | None = None,
                      target: Callable[[str], Path] | None = None) -> list[str]:
    """Execute every ``notebooks/*.py`` (jupytext percent format) and write ``outdir/<name>.ipynb``.

    Only numbered scripts (``01_*.py`` and so on) are notebooks; ``progress`` gets a line per
    notebook; ``target(name)``, when given, returns the path to write ``name`` to. Returns the names
    written. (:func:`higsym.paper.reproduce.main` runs the notebooks the same way, two at a time in its
    worker processes.)

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     source, out = Path(tmp) / "src", Path(tmp) / "out"
    ...     source.mkdir(); out.mkdir()
    ...     _ = (source / "01_tiny.py").write_text("# %%\\nprint(6 * 7)\\n")
    ...     execute_notebooks(out, source=source)
    ['01_tiny.ipynb']
    """
    written = []
    for path in notebook_paths(source):
        name = f"{path.stem}.ipynb"
        text = execute_notebook(str(path), timeout)
        atomic_write(target(name) if target else outdir / name, text)
        written.append(name)
        if progress:
            progress(f"  notebook {path.stem} executed")
    return written
