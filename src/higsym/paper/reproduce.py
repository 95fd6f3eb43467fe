"""``higsym reproduce``: regenerate the paper's results into a folder (the main job).

Writes into ``out`` (default ``./out``), fast results first: the tables of the element, every
figure, the errata and verification reports and ``index.md``; then the executed notebooks and
the slow tables (the PID metrics and the closed-loop HOSIDFs), after which ``index.md`` links
everything. Every slow piece (the errata search, each grid point of the verification gate, each
notebook, each PID row, each block of closed-loop orbits) is a task for two worker processes,
started at once and taken by priority, so that both cores stay busy to the end while this
process writes the fast tables and the figures. Every step that can take more than a few seconds
shows a progress bar with a count and an estimate (tqdm; plain lines without it), and the run
ends with one line of times per step:

* every figure of :mod:`higsym.paper.plots` as PNG and PDF;
* tables as CSV and LaTeX: the describing functions of the fractional-order HIGS, the
  harmonics at the paper's design point, the harmonics to n = 10001, the cut-off tuning
  list of Section IV, the design point of both architectures, the PID step-response metrics,
  the PID loop's closed-loop sensitivity (exact orbits beside the describing-function
  prediction) and its figure ``fig_closed_loop_sensitivity``;
* the errata report (Markdown, JSON) and the verification report of the generated code
  (the gate re-run on the installed package);
* the notebooks of ``notebooks/`` executed, with their outputs, as ``.ipynb`` (when run from
  a source checkout with jupytext and nbclient installed; otherwise the step says why not);
* ``index.md``: one page that shows the figures and links everything.

Every file is written to a temporary name and renamed, so an error leaves no partial file.
``manifest.json`` is written before the first file and updated around each: it lists every file
the run writes (before it is written) and the steps finished. A re-run into the same folder
replaces that output (and nothing else there), or with ``resume`` keeps the finished steps and
does the rest. Expensive pure results (the PID rows, the closed-loop HOSIDFs, every figure's
data, the errata, each grid point of the gate, each executed notebook, keyed by its text) are
cached on disk by the source of the installed package and their arguments (:mod:`higsym._cache`:
``$HIGSYM_CACHE_DIR``, default ``~/.cache/higsym``), so a re-run recomputes only what changed;
``cache=False`` (``--no-cache``) neither reads nor writes it, in the workers and the notebooks'
kernels too. Every file gets the mode of an ordinary new file under the umask (:mod:`higsym._io`).

An interrupt (Ctrl-C, or SIGINT or SIGTERM to this process alone, as ``timeout``, a job scheduler
or an IDE's stop button send them; SIGTERM through the command line, :class:`higsym.cli.Terminated`)
or an error stops every process the run started, whatever it is doing (a notebook's kernel, numba
compiling, a long task): the workers and the kernels they started, found through ``/proc`` (the
kernels run in sessions of their own), are stopped within a second or two, further signals are held
back until that is done, and the interrupt is raised; ``manifest.json`` then lists every file there,
and ``resume`` finishes the run. The workers ignore SIGINT, so that a terminal's Ctrl-C, which
reaches the whole process group, is handled here alone.
"""

from __future__ import annotations

import hashlib
import heapq
import io
import itertools
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .. import architectures as arch
from .. import cglp
from .. import verification as gate
from .._cache import DiskCache
from .._io import TEMP_MARK, atomic_write
from .._params import check_integer, refuse_work
from .._version import __version__
from ..model import ALPHAS, FractionalHIGS
from ..orbits.blas import blas_libraries, blas_threads
from ..tables import harmonic_table, simple_table
from ..verification import combine, verify_point
from . import closedloop, plots
from .closedloop import PIDParameters, proper_pd_step

NOTEBOOKS = Path(__file__).resolve().parents[3] / "notebooks"
#: harmonics of each closed-loop orbit (the table's and figure's n <= 101)
CLOSED_LOOP_HARMONICS = 101
#: closed-loop frequencies per alpha accepted without ``force`` (each an exact periodic orbit with
#: :data:`CLOSED_LOOP_HARMONICS` harmonics: at most about 0.5 s each on 2 cores, several below 75 rad/s)
MAX_CLOSED_LOOP_FREQUENCIES = 200
#: the smallest simulation step accepted without ``force`` (a proper PD's pole sets the step,
#: :func:`higsym.paper.closedloop.proper_pd_step`): 5e5 steps per 0.05 s step response, twice that when halved
STEP_FLOOR = 1e-7


def parse_pd_poles(text: str) -> tuple:
    """``--pd-poles``: a comma-separated list of ``ideal`` and positive numbers (factors of ``omega_t``).

    Examples
    --------
    >>> parse_pd_poles("ideal, 10,100")
    (None, 10.0, 100.0)
    >>> parse_pd_poles("ideal,-3")
    Traceback (most recent call last):
    ...
    ValueError: --pd-poles must list 'ideal' or positive numbers; got '-3'
    """
    poles = []
    for item in str(text).split(","):
        item = item.strip()
        try:
            value = None if item == "ideal" else float(item)
        except ValueError:
            value = float("nan")
        if value is not None and not (math.isfinite(value) and value > 0):
            raise ValueError(f"--pd-poles must list 'ideal' or positive numbers; got {item!r}")
        poles.append(value)
    return tuple(poles)


def check_request(pd_poles: tuple, closed_loop_frequencies: int, force: bool = False, flags: bool = False) -> None:
    """Refuse, before any work, a request that cannot finish in reasonable time (unless ``force``).

    A PD pole whose step (:func:`higsym.paper.closedloop.proper_pd_step`) is below :data:`STEP_FLOOR`,
    or more than :data:`MAX_CLOSED_LOOP_FREQUENCIES` closed-loop frequencies: a ``ValueError``
    (:func:`higsym._params.refuse_work`) that names the parameter, its value and the limit, and says
    that ``force=True`` lifts it (``flags``: the options' spelling, ``--force``, as ``higsym
    reproduce`` reports it).

    Examples
    --------
    >>> check_request((None, 10.0), 40)
    >>> check_request((1e300,), 40)
    Traceback (most recent call last):
    ...
    ValueError: pd_poles 1e+300 is a PD pole that needs a step of ... s, below the floor 1e-07 s; ask for poles ...
    >>> check_request((1e300,), 40, force=True)
    """
    name = {True: ("--pd-poles", "--closed-loop-frequencies"), False: ("pd_poles", "closed_loop_frequencies")}[flags]
    check_integer(name[1], closed_loop_frequencies, 2)
    if not pd_poles:
        raise ValueError(f"{name[0]} must list at least one PD ('ideal' or a factor of omega_t)")
    if force:
        return
    omega_t = PIDParameters().omega_t
    largest = 0.25 / (STEP_FLOOR * omega_t)
    for f in pd_poles:
        if f is not None and proper_pd_step(f * omega_t) < STEP_FLOOR:
            refuse_work(f"{name[0]} {f:g}", f"a PD pole that needs a step of {proper_pd_step(f * omega_t):.3g} s, "
                        f"below the floor {STEP_FLOOR:g} s", f"ask for poles up to {largest:.0f} omega_t", flags)
    if closed_loop_frequencies > MAX_CLOSED_LOOP_FREQUENCIES:
        refuse_work(f"{name[1]} {closed_loop_frequencies}",
                    f"{closed_loop_frequencies} orbits with {CLOSED_LOOP_HARMONICS} harmonics for each of "
                    f"{len(plots.CLOSED_LOOP_ALPHAS)} alphas, beyond the budget of {MAX_CLOSED_LOOP_FREQUENCIES} "
                    "frequencies", f"ask for at most {MAX_CLOSED_LOOP_FREQUENCIES}", flags)


MANIFEST = "manifest.json"


class _Cache(DiskCache):
    """Pickled results of pure computations, keyed by the package's source and the arguments
    (:class:`higsym._cache.DiskCache` under ``reproduce``)."""

    def __init__(self, enabled: bool):
        super().__init__("reproduce", enabled=enabled)


def _bar(total: int | None, desc: str, initial: int = 0):
    """A tqdm bar on stderr (count, rate, estimate), or plain lines when tqdm is not installed."""
    try:
        from tqdm import tqdm
    except ImportError:
        return _Lines(total, desc, initial)
    return tqdm(total=total, desc=f"    {desc}", initial=initial, unit="", file=sys.stderr, leave=False,
                dynamic_ncols=True, mininterval=1.0)


class _Lines:
    def __init__(self, total, desc, initial):
        self.total, self.desc, self.n, self.t0 = total, desc, initial, time.perf_counter()

    def update(self, k: int = 1) -> None:
        self.n += k
        dt = time.perf_counter() - self.t0
        eta = f", about {dt / self.n * (self.total - self.n):.0f} s left" if self.total and self.n else ""
        print(f"    {self.desc}: {self.n} of {self.total or '?'}{eta}", file=sys.stderr, flush=True)

    def set_description(self, desc: str) -> None:
        self.desc = desc

    def close(self) -> None:
        pass


class _Folder:
    """The output folder and its manifest: every file is listed before it is written."""

    def __init__(self, outdir: Path, options: dict, resume: bool):
        self.outdir = outdir
        self.options = options
        self.manifest = {"higsym": _version(), "options": options, "complete": False, "steps": {}}
        _prepare(outdir, options, resume, self)

    def save(self) -> None:
        atomic_write(self.outdir / MANIFEST, json.dumps(self.manifest, indent=1) + "\n")

    def path(self, step: str, name: str) -> Path:
        """``outdir/name``, listed under ``step`` in the manifest before the caller writes it."""
        files = self.manifest["steps"].setdefault(step, {"files": [], "done": False})["files"]
        if name not in files:
            files.append(name)
            self.save()
        return self.outdir / name

    def finished(self, step: str) -> bool:
        entry = self.manifest["steps"].get(step)
        return bool(entry and entry["done"] and all((self.outdir / n).is_file() for n in entry["files"]))

    def done(self, step: str, seconds: float) -> None:
        entry = self.manifest["steps"].setdefault(step, {"files": [], "done": False})
        entry.update(done=True, seconds=round(seconds, 2))
        self.save()

    def files(self, step: str) -> list[str]:
        return list(self.manifest["steps"].get(step, {}).get("files", []))


def _version() -> str:
    return __version__


def _listed(manifest: dict) -> list[str]:
    """Every file name a manifest lists (today's layout, or the earlier ``{step: [names]}``)."""
    steps = manifest.get("steps") if isinstance(manifest.get("steps"), dict) else manifest
    names = []
    for entry in steps.values():
        names += entry.get("files", []) if isinstance(entry, dict) else list(entry) if isinstance(entry, list) else []
    return [Path(str(n)).name for n in names]


def _prepare(outdir: Path, options: dict | None = None, resume: bool = False, folder: _Folder | None = None) -> None:
    """Create ``outdir``, or clear (or, with ``resume``, keep) what an earlier run wrote there.

    A file in the way, or a non-empty folder without the ``manifest.json`` of a run, is refused;
    only the files a manifest lists (and this package's temporary files) are ever removed, the
    manifest last, so that an interrupted clearing is still recognised.
    """
    if outdir.exists() and not outdir.is_dir():
        raise ValueError(f"--out must be a folder; {outdir} is a file")
    manifest_path = outdir / MANIFEST
    old = None
    if outdir.is_dir() and any(outdir.iterdir()):
        if not manifest_path.is_file():
            raise ValueError(f"--out folder {outdir} is not empty and was not written by higsym reproduce "
                             "(no manifest.json); choose an empty or new folder")
        try:
            old = json.loads(manifest_path.read_text())
        except (OSError, ValueError):
            raise ValueError(f"--out folder {outdir}: its manifest.json is unreadable; choose an empty or new "
                             "folder") from None
        if not isinstance(old, dict):
            raise ValueError(f"--out folder {outdir}: its manifest.json is not a reproduce manifest; choose an "
                             "empty or new folder")
    if resume and old is not None and "steps" in old:
        if old.get("options") != options:
            raise ValueError(f"--resume: {outdir} was written with other options ({old.get('options')}); run "
                             "without --resume to replace it, or repeat those options")
        keep = {step: entry for step, entry in old["steps"].items() if entry.get("done")}
    else:
        keep = {}
    if old is not None:
        kept = {n for entry in keep.values() for n in entry.get("files", [])}
        for name in _listed(old):
            if name not in kept and name != MANIFEST and (outdir / name).is_file():
                (outdir / name).unlink()
        for stray in outdir.glob(f".*{TEMP_MARK}*"):  # a write killed before its rename
            stray.unlink()
    outdir.mkdir(parents=True, exist_ok=True)
    if folder is not None:
        folder.manifest["steps"] = {step: dict(entry) for step, entry in keep.items()}
        folder.save()  # before the first artefact (and the proof that the folder is writable)
    elif old is not None:
        manifest_path.unlink()


def _save_figure(fig, folder: _Folder, step: str, stem: str) -> list[str]:
    import matplotlib.pyplot as plt

    names = []
    try:
        for ext in ("png", "pdf"):
            buf = io.BytesIO()
            fig.savefig(buf, format=ext, dpi=120, bbox_inches="tight")
            atomic_write(folder.path(step, f"{stem}.{ext}"), buf.getvalue())
            names.append(f"{stem}.{ext}")
    finally:
        plt.close(fig)  # also when interrupted
    return names


def _write_table(folder: _Folder, step: str, stem: str, columns, rows, caption: str) -> list[str]:
    for fmt, ext in (("csv", "csv"), ("latex", "tex")):
        atomic_write(folder.path(step, f"{stem}.{ext}"), simple_table(tuple(columns), rows, fmt, caption))
    return [f"{stem}.csv", f"{stem}.tex"]


#: run in a kept kernel before each notebook after its first: what a fresh kernel would not have (the last
#: notebook's names, its open figures, the once-only warning registries) removed; the imports stay
_RESET_CELL = """%reset -f
import sys as _sys
import matplotlib.pyplot as _plt
_plt.close("all")
for _module in list(_sys.modules.values()):
    getattr(_module, "__warningregistry__", {}).clear()
del _sys, _plt, _module
"""

#: this process's kept kernel (:func:`_execute_notebook` with ``keep_kernel``): its manager, or empty
_KEPT_KERNEL: list = []


def _kept_kernel_manager():
    """The kernel manager kept by this (worker) process, started on the first call; shut down at its exit."""
    from multiprocessing import util

    from jupyter_client.manager import AsyncKernelManager
    from jupyter_core.utils import run_sync

    if _KEPT_KERNEL and _KEPT_KERNEL[0].has_kernel:
        return _KEPT_KERNEL[0], False
    km = AsyncKernelManager(kernel_name="python3")
    _KEPT_KERNEL[:] = [km]
    # a pool's worker leaves through multiprocessing's exit handlers, not atexit (the kernel also stops
    # by itself when this process dies: ipykernel watches its parent)
    util.Finalize(km, run_sync(km.shutdown_kernel), kwargs={"now": True}, exitpriority=10)
    return km, True


class _SignalsKept:
    """SIGINT's and SIGTERM's handlers as they were before the block (main thread; elsewhere a no-op).

    nbclient adds its own handlers to its event loop while a notebook runs and, on removing them,
    leaves SIGINT at Python's default handler (raise KeyboardInterrupt), whatever it was before: a
    worker's ``SIG_IGN`` (:func:`_worker_signals`) would be lost after its first notebook.
    """

    def __enter__(self):
        main = threading.current_thread() is threading.main_thread()
        self.old = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)} if main else {}
        return self

    def __exit__(self, *exc) -> None:
        for sig, handler in self.old.items():
            if handler is not None:  # None: set outside Python, not restorable from here
                signal.signal(sig, handler)


def _execute_notebook(path: str, timeout: int = 600, keep_kernel: bool = False) -> str:
    """The notebook ``path`` (jupytext percent format) executed, as ``.ipynb`` text.

    In a fresh kernel; with ``keep_kernel`` in this process's kept kernel (started by the first
    call), whose namespace is reset before each notebook after the first (:data:`_RESET_CELL`:
    names, figures and warning registries cleared, imported modules kept): the kernel's start-up
    and the imports of numpy, matplotlib and higsym are paid once per process instead of once per
    notebook. Each notebook's execution counts still start at 1. Runs in a worker process of
    :func:`main` (which keeps a kernel in each worker; CI's documentation build executes every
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
    with _SignalsKept():
        if keep_kernel:
            return _execute_in_kept_kernel(nb, path, timeout, resources)
        NotebookClient(nb, timeout=timeout, kernel_name="python3", resources=resources).execute(
            stderr=subprocess.DEVNULL)
    return nbformat.writes(nb)


def _execute_in_kept_kernel(nb, path: Path, timeout: int, resources: dict) -> str:
    import nbformat
    from nbclient import NotebookClient

    km, new = _kept_kernel_manager()
    if not new:
        reset = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(_RESET_CELL + f"__import__('os').chdir("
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


def _notebook_paths(source: Path = NOTEBOOKS) -> list[Path]:
    return sorted(source.glob("[0-9][0-9]_*.py"))


def execute_notebooks(outdir: Path, source: Path = NOTEBOOKS, timeout: int = 600,
                      progress: Callable[[str], None] | None = None,
                      target: Callable[[str], Path] | None = None) -> list[str]:
    """Execute every ``notebooks/*.py`` (jupytext percent format) and write ``outdir/<name>.ipynb``.

    Only numbered scripts (``01_*.py`` and so on) are notebooks; ``progress`` gets a line per
    notebook; ``target(name)``, when given, returns the path to write ``name`` to. Returns the names
    written. (:func:`main` runs the notebooks the same way, two at a time in its worker processes.)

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
    for path in _notebook_paths(source):
        name = f"{path.stem}.ipynb"
        text = _execute_notebook(str(path), timeout)
        atomic_write(target(name) if target else outdir / name, text)
        written.append(name)
        if progress:
            progress(f"  notebook {path.stem} executed")
    return written


class _Scheduler:
    """At most ``slots`` tasks at a time on ``pool``, the pending ones by priority (lowest first).

    ``submit(priority, fn, *args)`` returns a ``concurrent.futures.Future``; :meth:`executor` an object
    with ``submit`` for :func:`higsym.sweeps.map_tasks` (the closed-loop sweep's blocks), whose tasks
    take ``priority`` and call ``on_done`` as each finishes. A dispatcher thread feeds the pool, so a
    task submitted late but with a low priority still runs before the queued ones.
    """

    def __init__(self, pool, slots: int):
        # ``pool``: an executor, or a callable that makes one on the first submit (no worker
        # processes at all when every result comes from the cache)
        self.pool, self.slots = pool, int(slots)
        self.heap: list = []
        self.running = 0
        self.closed = False
        self.order = itertools.count()
        self.cond = threading.Condition()
        self.thread = None

    def start(self) -> None:
        """Make the pool (when given a factory) and start the dispatcher; the first submit does it too."""
        with self.cond:
            if self.thread is not None:
                return
            if callable(self.pool) and not hasattr(self.pool, "submit"):
                self.pool = self.pool()
            self.thread = threading.Thread(target=self._dispatch, daemon=True)
            self.thread.start()

    def submit(self, priority: float, fn, *args):
        from concurrent.futures import Future

        self.start()
        fut = Future()
        with self.cond:
            heapq.heappush(self.heap, (priority, next(self.order), fn, args, fut))
            self.cond.notify_all()
        return fut

    def executor(self, priority: float, on_done: Callable[[], None] | None = None):
        sched = self

        class _Bound:
            def submit(self, fn, *args):
                fut = sched.submit(priority, fn, *args)
                if on_done is not None:
                    fut.add_done_callback(lambda _f: on_done())
                return fut

        return _Bound()

    def _dispatch(self) -> None:
        while True:
            with self.cond:
                while not self.closed and (self.running >= self.slots or not self.heap):
                    self.cond.wait()
                if self.closed:
                    return
                _, _, fn, args, fut = heapq.heappop(self.heap)
                if not fut.set_running_or_notify_cancel():
                    continue
                self.running += 1
            try:
                inner = self.pool.submit(fn, *args)
            except BaseException as exc:  # the pool is shutting down
                self._finished(None, fut, exc)
                continue
            inner.add_done_callback(lambda f, fut=fut: self._finished(f, fut))

    def _finished(self, inner, fut, exc: BaseException | None = None) -> None:
        with self.cond:
            self.running -= 1
            self.cond.notify_all()
        if inner is not None and inner.cancelled():
            from concurrent.futures import CancelledError

            exc = CancelledError()
        elif inner is not None:
            exc = inner.exception()
        if exc is not None:
            fut.set_exception(exc)
        else:
            fut.set_result(inner.result())

    def close(self) -> None:
        with self.cond:
            self.closed = True
            for *_, fut in self.heap:
                fut.cancel()
            self.heap.clear()
            self.cond.notify_all()


def _warm(_: int) -> int:
    return 0


#: BLAS threads in each process of a run (the workers, the notebooks' kernels they start, this process's
#: figures): the run is parallel across processes, one per core, and OpenBLAS's own threads beside them only
#: spin (measured: the PID rows 17-19 -> 14.9 CPU-s, the reset task 22 -> 15.7 on a loaded 2-core machine);
#: the results are the same to rounding
BLAS_THREADS = 1


def _one_blas_thread() -> None:
    """A worker's set-up (:data:`BLAS_THREADS`): this process's BLAS and, through the environment, that of the
    kernels it starts for the notebooks; and its signals (:func:`_worker_signals`)."""
    os.environ["OPENBLAS_NUM_THREADS"] = os.environ["OMP_NUM_THREADS"] = str(BLAS_THREADS)
    for setter in blas_libraries():
        setter(BLAS_THREADS)
    _worker_signals()


def _worker_signals() -> None:
    """A worker ignores SIGINT: the main process alone decides when the run stops (:func:`_stop_processes`).

    Ctrl-C in a terminal reaches the whole process group; a worker that raised KeyboardInterrupt would print
    a traceback of its own, and one interrupted between two tasks would die beside its kept kernel.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)


#: seconds the kernels (and the processes below them) have after SIGTERM before SIGKILL: a kernel ends at once
#: (SIGTERM's default action), only a process a notebook started with a handler of its own may take longer
STOP_GRACE_S = 1.5


def _process_stat(pid: int) -> tuple[int, str, int] | None:
    """``(parent pid, state, start time)`` of ``pid`` from ``/proc/<pid>/stat``, or None when it is gone."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            text = fh.read().decode(errors="replace")
    except OSError:
        return None
    fields = text[text.rindex(")") + 2:].split()  # after "pid (comm) ": comm may hold spaces and brackets
    return int(fields[1]), fields[0], int(fields[19])


def _descendants(roots) -> dict[int, int]:
    """Every living process below the processes ``roots`` (children, theirs, ...) as ``{pid: start time}``.

    Read from /proc: the notebooks' kernels run in sessions of their own (jupyter_client starts them so),
    so the process group does not find them.
    """
    children: dict[int, list[int]] = {}
    start: dict[int, int] = {}
    for entry in os.scandir("/proc"):
        if entry.name.isdigit():
            stat = _process_stat(int(entry.name))
            if stat is not None and stat[1] != "Z":
                children.setdefault(stat[0], []).append(int(entry.name))
                start[int(entry.name)] = stat[2]
    found: dict[int, int] = {}
    todo = list(roots)
    while todo:
        for pid in children.get(todo.pop(), []):
            if pid not in found:
                found[pid] = start[pid]
                todo.append(pid)
    return found


def _connection_file(pid: int) -> Path | None:
    """The connection file of the Jupyter kernel ``pid`` (the ``.json`` after ``-f`` on an ipykernel command line).

    A kernel's manager removes it when it shuts the kernel down; a kernel stopped with its worker leaves it
    (a temporary file, or one in Jupyter's runtime folder) unless the stopper removes it.
    """
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as fh:
            args = fh.read().decode(errors="replace").split("\0")
    except OSError:
        return None
    if not any("ipykernel" in a for a in args[:3]):
        return None
    for flag, value in zip(args, args[1:]):
        if flag == "-f" and value.endswith(".json"):
            return Path(value)
    return None


def _alive(pid: int, started: int) -> bool:
    """``pid`` is still the process that started at ``started`` and has not exited (a zombie has)."""
    stat = _process_stat(pid)
    return stat is not None and stat[2] == started and stat[1] != "Z"


def _signal(pid: int, started: int, sig: int) -> None:
    if _alive(pid, started):  # never a process that took a freed pid
        try:
            os.kill(pid, sig)
        except (ProcessLookupError, PermissionError):
            pass


def _wait_gone(processes: dict[int, int], timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and any(_alive(pid, t) for pid, t in processes.items()):
        time.sleep(0.01)


def _stop_processes(pool, grace: float = STOP_GRACE_S) -> None:
    """Stop the pool's workers and every process below them (the notebooks' kernels and what they started).

    Only those: a program that calls :func:`main` may have processes of its own. The tree is frozen
    first (SIGSTOP, read again until nothing new appears), so that no process starts another meanwhile.
    The workers then get SIGKILL: they hold nothing to save (every result goes to this process, which
    writes every file), and SIGTERM would not end one at once (nbclient handles SIGTERM while a
    notebook runs; a Python handler runs only when the main thread next runs Python, not inside a
    compiled loop). Every process below them gets SIGTERM, and SIGKILL if still there after ``grace``
    seconds; the connection files of the kernels are removed. The exited workers are reaped by the
    pool's own thread (or at this process's exit). Without /proc (not Linux) the workers are killed,
    which a kernel notices within a few seconds (ipykernel watches its parent).
    """
    processes = dict(getattr(pool, "_processes", None) or {})  # {pid: Process}: the executor's own record
    if not os.path.isdir("/proc/self"):
        for proc in processes.values():
            proc.kill()
        return
    workers = {pid: stat[2] for pid in processes if (stat := _process_stat(pid)) is not None}
    frozen: dict[int, int] = {}
    new = workers
    while new:
        for pid, t in new.items():
            _signal(pid, t, signal.SIGSTOP)
        frozen.update(new)
        new = {pid: t for pid, t in _descendants(frozen).items() if pid not in frozen}
    connection_files = [f for f in map(_connection_file, frozen) if f is not None]
    for pid, t in frozen.items():
        _signal(pid, t, signal.SIGKILL if pid in workers else signal.SIGTERM)
        _signal(pid, t, signal.SIGCONT)
    _wait_gone(frozen, grace)
    for pid, t in frozen.items():  # a process with a SIGTERM handler of its own that did not end in time
        _signal(pid, t, signal.SIGKILL)
    _wait_gone(frozen, grace)
    for path in connection_files:
        try:
            path.unlink()
        except OSError:  # removed by its kernel's manager, or never written
            pass


class _SignalsDeferred:
    """SIGINT and SIGTERM noted, not raised, in the main thread while the run shuts down (a second Ctrl-C then
    would interrupt the shutdown itself and leave the workers running); a no-op in any other thread.

    On leaving without an exception, the first signal noted is raised again under the handler it had, so
    that an interrupt during a normal shutdown still ends the run as an interrupt.
    """

    def __enter__(self):
        self.old, self.noted = {}, []
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self.old[sig] = signal.signal(sig, lambda signum, _frame: self.noted.append(signum))
        return self

    def __exit__(self, kind, *_) -> None:
        for sig, handler in self.old.items():
            signal.signal(sig, handler)
        if self.noted and kind is None:
            signal.raise_signal(self.noted[0])


def _shut_down(sched: "_Scheduler", pool, blas, stop: bool) -> None:
    """The end of :func:`main`: the scheduler closed and, with ``stop`` (an interrupt or an error), every
    process it started stopped (:func:`_stop_processes`), with further signals deferred meanwhile.

    A signal that lands before the deferral is in place interrupts this once: it starts again with ``stop``
    (each part may run twice), so that no worker outlives the run however many signals arrive. After a
    normal run that interrupt is raised when the processes are gone; after an interrupt or an error
    (``stop`` given) the caller raises its own, the first.
    """
    first, interrupt = stop, None
    while True:
        try:
            with _SignalsDeferred():
                blas.__exit__(None, None, None)
                sched.close()
                if stop:
                    _stop_processes(pool)
                if pool is not None:
                    pool.shutdown(wait=False, cancel_futures=True)
            break
        except KeyboardInterrupt as exc:
            stop, interrupt = True, exc
    if interrupt is not None and not first:
        raise interrupt


def _text_hash(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def main(out: str = "out", notebooks: bool = True, verification: bool = True,
         pd_poles: tuple = (None, 10.0, 100.0), closed_loop_frequencies: int = 40, force: bool = False,
         resume: bool = False, cache: bool = True, workers: int = 2) -> int:
    """Regenerate the paper's results into the folder ``out`` (the steps of the module docstring).

    Parameters
    ----------
    out : str or Path
        A new or empty folder, or one an earlier run wrote (its old output is replaced, or with
        ``resume`` finished; nothing else in it is touched).
    notebooks : bool
        Execute the notebooks into ``out`` (needs ``higsym[notebooks]``).
    verification : bool
        Run the verification gate of the emitted code and write its report.
    pd_poles : tuple
        The PD variants of the PID table: ``None`` (ideal) or factors of ``omega_t`` for the pole.
    closed_loop_frequencies : int
        Frequencies per alpha of the closed-loop sensitivity figure and table.
    force : bool
        Start even a request beyond the budgets of :func:`check_request`.
    resume : bool
        Keep the steps an interrupted run with the same options finished, and do the rest.
    cache : bool
        Read and write the on-disk cache of pure results (see the module docstring).
    workers : int
        Worker processes for the PID rows and the closed-loop orbits.

    Returns
    -------
    int
        0; bad input raises ``ValueError`` before anything is written (a request beyond the budgets
        of :func:`check_request` too, unless ``force``); an interrupt is raised again once every
        process the run started has stopped (see the module docstring).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     (pathlib.Path(tmp) / "notes.txt").write_text("mine")
    ...     main(out=tmp)
    Traceback (most recent call last):
    ...
    ValueError: --out folder ... is not empty and was not written by higsym reproduce ...
    """
    from concurrent.futures import Future, ProcessPoolExecutor

    if out is None or not str(out).strip():
        raise ValueError("--out must name a folder; got an empty path")
    pd_poles = tuple(pd_poles)
    check_request(pd_poles, closed_loop_frequencies, force)
    workers = check_integer("workers", workers, 1)
    options = {"notebooks": bool(notebooks), "verification": bool(verification),
               "pd_poles": ["ideal" if f is None else float(f) for f in pd_poles],
               "closed_loop_frequencies": int(closed_loop_frequencies)}
    outdir = Path(out)
    folder = _Folder(outdir, options, resume)
    store = _Cache(cache)
    t_start = time.perf_counter()
    times: dict[str, str] = {}
    results: dict = {}  # figure stem -> the results a step computed for it

    def say(msg: str) -> None:
        print(msg, flush=True)

    def run(title: str, fn: Callable[[str], list[str]], note: str = "") -> None:
        if folder.finished(title):
            times[title] = "kept"
            say(f"[{len(times)}] {title}: kept from the earlier run ({len(folder.files(title))} files)")
            return
        t0 = time.perf_counter()
        names = fn(title)
        dt = time.perf_counter() - t0
        folder.done(title, dt)
        times[title] = f"{dt:.1f} s{note}"
        shown = ", ".join(names) if len(names) <= 4 else f"{len(names)} files"
        say(f"[{len(times)}] {title}: {shown} ({dt:.1f} s)")

    def cached(key: tuple, compute: Callable[[], Any]) -> Any:
        value = store.get(key)
        return store.put(key, compute()) if value is None else value

    # Every slow piece is a task for the two worker processes, started at once and taken by priority
    # (the errata and the step responses fig_VaryAlpha draws first, then the gate's grid points, the
    # closed-loop orbit blocks, the notebooks longest first, the proper-PD rows last); this process
    # writes the fast tables and the figures meanwhile and each step's files as its tasks finish.
    pid_title = f"PID metrics, PD poles {['ideal' if f is None else f'{f:g} omega_t' for f in pd_poles]}"
    cl_title = (f"closed-loop HOSIDFs of the PID loop at {closed_loop_frequencies} frequencies, alpha in "
                f"{plots.CLOSED_LOOP_ALPHAS}")
    nb_title = "executed notebooks"
    need_pid, need_cl = not folder.finished(pid_title), not folder.finished(cl_title)
    nb_paths = _notebook_paths() if notebooks and NOTEBOOKS.is_dir() else []
    nb_missing = None
    if notebooks:
        try:
            import jupytext  # noqa: F401
            import nbclient  # noqa: F401
        except ImportError:
            nb_missing, nb_paths = "install higsym[notebooks] (jupytext, nbclient, ipykernel)", []
        if not NOTEBOOKS.is_dir():
            nb_missing = f"no notebooks/ folder next to the package ({NOTEBOOKS})"
    need_nb = bool(nb_paths) and not folder.finished(nb_title)
    need_ver = verification and not folder.finished("verification")
    reset_title = "reset control: the PID loop with each integrator and CgLp, the CgLp lead table"
    need_reset = not folder.finished(reset_title)
    no_cache_env = os.environ.get("HIGSYM_NO_CACHE")
    if not cache:  # the workers and the notebooks' kernels inherit it
        os.environ["HIGSYM_NO_CACHE"] = "1"
    pool = None

    def make_pool():
        nonlocal pool
        pool = ProcessPoolExecutor(max_workers=workers, initializer=_one_blas_thread)
        list(pool.map(_warm, range(workers)))  # every worker forked now, from the thread that asks first
        return pool

    sched = _Scheduler(make_pool, workers)
    pid_jobs: list = []
    cl_state: dict = {"done": 0, "error": None, "result": None, "seconds": None}
    ver_jobs: list = []
    nb_jobs: list = []
    reset_job = None
    blas = blas_threads(BLAS_THREADS)  # this thread's figures and tables, as in the workers
    blas.__enter__()
    try:
        errata_job = None
        if not folder.finished("errata") and store.get(("errata",)) is None:
            errata_job = sched.submit(0, _errata_texts)  # a report comes early (and the notebooks reuse it)
        if need_pid:
            pid_jobs = _submit_pid_rows(sched, pd_poles, store)
        if need_ver:
            points = [("reset", row) for row in gate.RESET_GRID] + [("higs", row) for row in gate.GRID]
            for i, (kind, row) in enumerate(points):
                key = ("verification point", kind, tuple(row))
                hit = store.get(key)
                if hit is not None:
                    fut = Future()
                    fut.set_result(hit)
                else:
                    fut = sched.submit(2 + i / 100, verify_point, kind, tuple(row))
                ver_jobs.append((kind, key, fut))
        if need_reset:
            hit = store.get(("reset control",))
            if hit is not None:
                reset_job = Future()
                reset_job.set_result(hit)
            else:
                reset_job = sched.submit(3.5, _reset_control_task)
        cl_thread = None
        if need_cl:
            key = ("closed loop", closed_loop_frequencies)
            hit = store.get(key)
            if hit is not None:
                cl_state.update(result=hit, seconds=0.0)
            else:
                counting = sched.executor(3, lambda: cl_state.__setitem__("done", cl_state["done"] + 1))

                def closed_loop_sweep():
                    t0 = time.perf_counter()
                    try:
                        cl_state["result"] = store.put(key, plots.paper_data(
                            "fig_closed_loop_sensitivity", frequencies=closed_loop_frequencies, executor=counting))
                    except BaseException as exc:  # reported in the main thread
                        cl_state["error"] = exc
                    cl_state["seconds"] = time.perf_counter() - t0

                sched.start()  # the workers forked from this thread, not the sweep's
                cl_thread = threading.Thread(target=closed_loop_sweep, daemon=True)
                cl_thread.start()
        if need_nb:
            # the longest first (08, the closed-loop sweep; 10; 04 ...); 01 and 03 last, when the errata
            # task has left the SymPy derivations they share in the cache
            last = ("01_", "03_")
            ordered = sorted(nb_paths, key=lambda p: (p.name.startswith(last), -_NOTEBOOK_COST.get(p.stem[:2], 10)))
            for rank, path in enumerate(ordered):
                key = ("notebook", path.name, _text_hash(path))
                hit = store.get(key)
                if hit is not None:
                    fut = Future()
                    fut.set_result(hit)
                else:
                    fut = sched.submit(4 + rank / 100, _execute_notebook, str(path), 600, True)
                nb_jobs.append((path, key, fut))
            nb_jobs.sort(key=lambda job: job[0].name)

        w = np.logspace(-3, 3, 241)

        def df_table(step):
            rows = []
            for a in ALPHAS:
                N = FractionalHIGS(a, 1.0, 1.0).describing_function(w)
                rows += [(a, x, abs(v), np.degrees(np.angle(v))) for x, v in zip(w, N)]
            return _write_table(folder, step, "describing_function", ("alpha", "omega", "abs_N1", "phase_deg"),
                                rows, "N_1 of the fractional-order HIGS, omega_h = k_h = 1 (eq. Df)")

        def harmonic_tables(step):
            t = harmonic_table(FractionalHIGS("0.68", 1, 1), 100, 101)
            t.write(folder.path(step, "harmonics_alpha0.68_omega100.csv"))
            t.write(folder.path(step, "harmonics_alpha0.68_omega100.tex"))
            harmonic_table(FractionalHIGS("0.68", 1, 1), 100, 10001).write(folder.path(step, "harmonics_to_10001.csv"))
            return ["harmonics_alpha0.68_omega100.csv", "harmonics_alpha0.68_omega100.tex", "harmonics_to_10001.csv"]

        def architecture_tables(step):
            paper = ("-", "0.874", "0.794", "0.716", "0.743", "0.874", "1")
            names = _write_table(folder, step, "cutoff_tuning", ("alpha", "omega_h", "paper"),
                                 [(a, arch.cutoff_omega_h(a), p) for a, p in zip(ALPHAS, paper)],
                                 "omega_h giving gamma = pi/2 at omega_cf = 1 (k_h = 1), Section IV")
            pa = np.degrees(np.angle(arch.GeneralizedHIGS(0.68).describing_function(100.0)))
            pb = np.degrees(np.angle(arch.ParallelHIGS(0.5).describing_function(100.0)))
            rows = [("a", "alpha = 0.68", pa, arch.alpha_for_phase(-57.0, 100.0)),
                    ("b", "beta = 0.5", pb, arch.beta_for_phase(-57.0, 100.0))]
            names += _write_table(folder, step, "design_point",
                                  ("architecture", "paper", "phase_deg", "parameter_for_-57"), rows,
                                  "phase of N_1 at omega = 100 rad/s, omega_r = 1")
            return names

        fast_figures = [stem for stem in plots.FIGURES if stem not in ("fig_closed_loop_sensitivity", "fig_VaryAlpha")]
        fast_figures.append("fig_VaryAlpha")  # last: its responses come from the ideal-PD rows in the workers

        def figures(step):
            names = []
            bar = _bar(len(fast_figures), "figures")
            data_of: dict = {}
            for stem in fast_figures:
                bar.set_description(f"    figures ({stem})")
                source = _SAME_DATA.get(stem, stem)  # figures drawn from the same data share one computation
                if source == "fig_VaryAlpha" and pid_jobs:
                    data_of[source] = _vary_alpha_from_rows(pid_jobs)
                if data_of.get(source) is None:
                    data_of[source] = plots.paper_data(source)  # kept in the disk cache by paper_data itself
                names += _save_figure(plots.FIGURES[stem](data_of[source]), folder, step, stem)
                bar.update(1)
            bar.close()
            return names

        def errata_report(step):
            texts = errata_job.result() if errata_job is not None else cached(("errata",), _errata_texts)
            store.put(("errata",), texts)
            atomic_write(folder.path(step, "errata.md"), texts[0])
            atomic_write(folder.path(step, "errata.json"), texts[1])
            return ["errata.md", "errata.json"]

        def verification_report(step):
            bar = _bar(len(ver_jobs), "verification (grid points, in the workers)",
                       initial=sum(f.done() for *_, f in ver_jobs))
            shown = bar.n
            parts = {}
            from concurrent.futures import as_completed

            for fut in as_completed([f for *_, f in ver_jobs]):
                fut.result()
                done = sum(f.done() for *_, f in ver_jobs)
                if done > shown:
                    bar.update(done - shown)
                    shown = done
            bar.close()
            for kind, key, fut in ver_jobs:
                parts[key] = store.put(key, fut.result())
            # the HIGS points first, then the reset elements' (the order verify() reports them in)
            ordered = [parts[k] for kind, k, _ in ver_jobs if kind == "higs"] + \
                [parts[k] for kind, k, _ in ver_jobs if kind == "reset"]
            report = combine(ordered)
            atomic_write(folder.path(step, "verification.md"),
                         "# Verification of the generated code\n\n```\n" + report.table() + "```\n")
            atomic_write(folder.path(step, "verification.json"), report.to_json())
            return ["verification.md", "verification.json"]

        def pid_table(step):
            bar = _bar(len(pid_jobs), "PID rows (alpha, variant, PD)", initial=sum(f.done() for _, f in pid_jobs))
            rows = []
            for job, fut in pid_jobs:
                was_done = fut.done()
                rows.append(fut.result()[0])
                store.put(("pid row",) + job, fut.result())
                if not was_done:
                    bar.update(1)
            bar.close()
            return _write_table(folder, step, "pid_metrics", tuple(rows[0]), [tuple(r.values()) for r in rows],
                                "PID example (Section IV): unit-step metrics, 2 % settling band, t_end = 0.05 s; "
                                "both variants; ideal PD and proper PDs (1 + s/omega_d)/(1 + s/omega_f); each "
                                "row's step halved until overshoot and settling time change by < 1e-3")

        def closed_loop(step):
            if cl_thread is not None:
                per_alpha = -(-closed_loop_frequencies // 5)  # closed_loop_hosidf's blocks of 5 frequencies
                total = per_alpha * len(plots.CLOSED_LOOP_ALPHAS)
                bar = _bar(total, "closed-loop orbits (blocks of 5 frequencies)", initial=min(cl_state["done"], total))
                shown = bar.n
                while cl_thread.is_alive():
                    cl_thread.join(0.5)
                    if cl_state["done"] > shown:
                        bar.update(min(cl_state["done"], total) - shown)
                        shown = min(cl_state["done"], total)
                bar.close()
            if cl_state["error"] is not None:
                raise cl_state["error"]
            loops = results["fig_closed_loop_sensitivity"] = cl_state["result"]
            for a, r in loops.items():
                say(f"    alpha = {a:g}: {r.omega.size - len(r.failures)} of {r.omega.size} orbits, "
                    f"largest |S_1 - S_DF|/|S_1| = {np.nanmax(r.df_error):.3g}")
            rows = []
            for a, r in loops.items():
                for j, x in enumerate(r.omega):
                    S = r.S[:, j]
                    rows.append((a, x, abs(S[0]), float(np.degrees(np.angle(S[0]))), abs(r.e_df[0, j]),
                                 r.df_error[j], abs(S[1]), abs(S[2]), r.sigma_2[j], r.rms_excess_df[j]))
            names = _write_table(folder, step, "pid_closed_loop_sensitivity",
                                 ("alpha", "omega", "abs_S1", "phase_S1_deg", "abs_S_DF", "df_error", "abs_S3",
                                  "abs_S5", "sigma_2", "rms_excess_df"), rows,
                                 "PID loop (ideal PD, paper variant), r = sin(omega*t): exact periodic orbits "
                                 "(harmonic balance, 2048 samples per period); S_DF = 1/(1 + L_DF); df_error = "
                                 "|S_1 - S_DF|/|S_1|; sigma_2 = (sqrt(sum |S_n|^2) - |S_1|)/|S_1|, n <= 101; "
                                 "rms_excess_df = sqrt(sum |S_n|^2)/|S_DF| - 1; NaN where no orbit was found")
            names += _save_figure(plots.FIGURES["fig_closed_loop_sensitivity"](loops), folder, step,
                                  "fig_closed_loop_sensitivity")
            failures = {a: sorted(r.failures) for a, r in loops.items() if r.failures}
            if failures:
                say(f"    no orbit (reported as NaN): {failures}")
            return names

        def reset_control(step):
            comparison, lead = store.put(("reset control",), reset_job.result())
            names = []
            for stem, table in (("cglp_pid_comparison", comparison), ("cglp_lead_table", lead)):
                table.to_csv(folder.path(step, f"{stem}.csv"))
                atomic_write(folder.path(step, f"{stem}.md"), table.to_markdown())
                names += [f"{stem}.csv", f"{stem}.md"]
            axes = cglp.plot_cglp_table(lead)
            names += _save_figure(axes.flat[0].figure, folder, step, "fig_cglp_lead")
            return names

        def notebooks_step(step):
            if nb_missing:
                say(f"    notebooks skipped: {nb_missing}")
                return []
            from concurrent.futures import as_completed

            job_of = {fut: (path, key) for path, key, fut in nb_jobs}
            before = {fut for fut in job_of if fut.done()}
            bar = _bar(len(nb_jobs), "notebooks (in the workers)", initial=len(before))
            names = []
            for fut in as_completed(job_of):  # each written as soon as it is done
                path, key = job_of[fut]
                was_done = fut in before
                text = store.put(key, fut.result())
                name = f"{path.stem}.ipynb"
                atomic_write(folder.path(step, name), text)
                names.append(name)
                if not was_done:
                    bar.update(1)
            bar.close()
            return sorted(names)

        run("describing-function table", df_table)
        run("harmonic tables", harmonic_tables)
        run("architecture tables", architecture_tables)
        run("figures", figures)
        run("errata", errata_report)
        if verification:
            run("verification", verification_report, " (in the workers)")
        _write_index(folder, pending=True)
        say(f"    index.md written; the notebooks and the slow tables follow ({time.perf_counter() - t_start:.0f} s "
            "so far)")
        if notebooks:
            run(nb_title, notebooks_step, " (in the workers)")
        run(pid_title, pid_table, " (in the workers from the start)")
        run(cl_title, closed_loop, " (in the workers from the start)")
        run(reset_title, reset_control, " (in the workers)")
    except BaseException:  # an interrupt (Ctrl-C, SIGTERM through the CLI) or an error: no worker outlives it
        _shut_down(sched, pool, blas, stop=True)
        raise
    else:
        _shut_down(sched, pool, blas, stop=False)
    finally:
        if not cache:
            if no_cache_env is None:
                os.environ.pop("HIGSYM_NO_CACHE", None)
            else:
                os.environ["HIGSYM_NO_CACHE"] = no_cache_env
    _write_index(folder, pending=False)
    folder.manifest["complete"] = True
    folder.save()
    total = time.perf_counter() - t_start
    steps = "; ".join(f"{k.split(',')[0]} {v}" for k, v in times.items())
    say(f"reproduce done in {total:.1f} s into {outdir}: {steps}")
    return 0


#: a notebook's relative cost (seconds on an idle machine, roughly), to start the longest first (others: 10)
_NOTEBOOK_COST = {"08": 40, "10": 20, "04": 15, "05": 10, "02": 8, "09": 7, "07": 5, "06": 3}


def _errata_texts() -> tuple[str, str]:
    """The errata report as Markdown and JSON, from one search for the errata (pure; runs in a worker)."""
    import functools

    from ..symbolic import errata

    find = errata.find_errata
    errata.find_errata = functools.lru_cache(maxsize=1)(find)  # both formats from one search
    try:
        return errata.report("markdown"), errata.report("json")
    finally:
        errata.find_errata = find


#: figures drawn from the data of another figure (one computation for both)
_SAME_DATA = {"fig_sectore": "fig_single"}


def _pid_row_task(alpha: float, variant: str, omega_f: float | None, t_end: float = 0.05):
    """One row of :func:`higsym.paper.closedloop.metrics_table` and the first step response it ran.

    :func:`~higsym.paper.closedloop.converged_response` starts with ``step_response(alpha, t_end,
    DEFAULT_STEP, variant=variant)`` for the ideal PD: exactly the response ``fig_VaryAlpha``
    shows, so the figure takes it from here instead of simulating it again. Runs in a worker.

    Examples
    --------
    >>> row, first = _pid_row_task(1.0, "paper", None, t_end=0.005)
    >>> row["pd"], first.info["variant"], round(float(first.t[1] - first.t[0]), 12), round(float(first.t[-1]), 12)
    ('ideal', 'paper', 2e-06, 0.005)
    """
    real, seen = closedloop.step_response, []

    def recording(*args, **kwargs):
        seen.append(real(*args, **kwargs))
        return seen[-1]

    closedloop.step_response = recording  # this worker's own module, restored below
    try:
        row = closedloop.converged_response(alpha, variant, omega_f, t_end)
    finally:
        closedloop.step_response = real
    return row, seen[0]


def _reset_control_task():
    """The comparison with reset control (:mod:`higsym.cglp`): the paper's PID loop with each integrator and
    CgLp in its place, and the CgLps' lead table (512 samples per period). Runs in a worker.

    Returns ``(pid_comparison(), cglp_table(samples=512))``, two :class:`higsym.cglp.Table`.
    """
    return cglp.pid_comparison(), cglp.cglp_table(samples=512)


def _submit_pid_rows(sched: _Scheduler, pd_poles: tuple, store: _Cache) -> list:
    """Every row of :func:`higsym.paper.closedloop.metrics_table` as its own task (the ideal PD's early, at
    priority 1: ``fig_VaryAlpha`` draws their first responses; the proper PDs' last, at priority 5, the
    highest pole, whose step is the smallest, first); cached rows as done futures.

    Returns ``[(job, future of (row, first response))]`` in the table's order.
    """
    from concurrent.futures import Future

    omega_t = PIDParameters().omega_t
    jobs = [(float(a), v, None if f is None else float(f)) for a in ALPHAS for v in ("paper", "projection")
            for f in pd_poles]
    order = sorted(range(len(jobs)), key=lambda i: jobs[i][2] is not None)  # ideal PDs first
    futures: dict = {}
    for i in order:
        a, v, f = jobs[i]
        hit = store.get(("pid row",) + jobs[i])
        if hit is not None:
            futures[i] = Future()
            futures[i].set_result(hit)
        else:
            priority = 1 if f is None else 5 - f / 1e6
            futures[i] = sched.submit(priority, _pid_row_task, a, v, None if f is None else f * omega_t)
    return [(jobs[i], futures[i]) for i in range(len(jobs))]


def _vary_alpha_from_rows(pid_jobs: list):
    """``fig_VaryAlpha``'s responses (paper, then projection; each over ALPHAS) from the ideal-PD rows,
    or None when the rows do not hold them (no ideal PD asked for)."""
    by_job = {job: fut for job, fut in pid_jobs}
    wanted = [(float(a), v, None) for v in ("paper", "projection") for a in ALPHAS]
    if not all(j in by_job for j in wanted):
        return None
    return [by_job[j].result()[1] for j in wanted]


#: captions of the figures that are not the paper's (plots.FIGURES gives those)
_CAPTIONS = {"fig_cglp_lead": "The CgLps against alpha at the crossover: the HIGS-based CgLp's phase lead, gain "
                              "flatness, |N_3|/|N_1| and largest output jump beside the reset CgLp of the same "
                              "lead (docs/reset.md)."}


def _write_index(folder: _Folder, pending: bool) -> None:
    steps = folder.manifest["steps"]
    figs = [n for entry in steps.values() for n in entry["files"] if n.endswith(".png")]
    lines = ["# higsym: regenerated results", "",
             "Generated by `higsym reproduce`. Figures are named after the paper's labels.", ""]
    if pending:
        lines += ["*The slow steps (PID metrics, closed-loop HOSIDFs, reset control, notebooks) are still running; "
                  "this page is rewritten when they finish.*", ""]
    for n in figs:
        fn = plots.FIGURES.get(n[:-4])
        caption = (fn.__doc__ or "").strip().splitlines()[0] if fn is not None else _CAPTIONS.get(n[:-4], "")
        lines += [f"## {n[:-4]}", "", f"![{n[:-4]}]({n})", "", f"{caption} ([pdf]({n[:-4]}.pdf))", ""]
    lines += ["## Tables and reports", ""]
    for title, entry in steps.items():
        tables = [n for n in entry["files"] if not n.endswith((".png", ".pdf"))]
        if tables and entry.get("done") and title != "index":
            lines.append(f"- {title}: " + ", ".join(f"[{n}]({n})" for n in tables))
    lines.append("")
    atomic_write(folder.path("index", "index.md"), "\n".join(lines))
    if not pending:
        folder.done("index", 0.0)


__all__ = ["main", "execute_notebooks", "parse_pd_poles", "check_request"]
