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
import math
import os
import threading
import time
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .. import architectures as arch
from .. import cglp
from .. import verification as gate
from .._io import atomic_write
from .._params import check_integer, refuse_work
from ..model import ALPHAS, FractionalHIGS
from ..orbits.blas import blas_threads
from ..tables import harmonic_table
from ..verification import combine, verify_point
from . import closedloop, plots
from ._folder import Cache, Folder, progress_bar, save_figure, write_table
from ._notebooks import NOTEBOOKS, execute_notebook, execute_notebooks, notebook_paths
from ._workers import BLAS_THREADS, Scheduler, one_blas_thread, shut_down, warm
from .closedloop import PIDParameters, proper_pd_step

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
    pd_poles = tuple(pd_poles)
    options, workers = _checked_options(out, notebooks, verification, pd_poles, closed_loop_frequencies, force,
                                        workers)
    return _Run(Path(out), options, pd_poles, closed_loop_frequencies, resume, cache, workers).go()


def _checked_options(out, notebooks, verification, pd_poles: tuple, closed_loop_frequencies, force, workers):
    """The run's options as the manifest records them and the number of workers, or ``ValueError``."""
    if out is None or not str(out).strip():
        raise ValueError("--out must name a folder; got an empty path")
    check_request(pd_poles, closed_loop_frequencies, force)
    workers = check_integer("workers", workers, 1)
    options = {"notebooks": bool(notebooks), "verification": bool(verification),
               "pd_poles": ["ideal" if f is None else float(f) for f in pd_poles],
               "closed_loop_frequencies": int(closed_loop_frequencies)}
    return options, workers


def _notebooks_found(notebooks: bool) -> tuple[list[Path], str | None]:
    """The notebooks to execute and, when they cannot be, why not."""
    nb_paths = notebook_paths() if notebooks and NOTEBOOKS.is_dir() else []
    nb_missing = None
    if notebooks:
        try:
            import jupytext  # noqa: F401
            import nbclient  # noqa: F401
        except ImportError:
            nb_missing, nb_paths = "install higsym[notebooks] (jupytext, nbclient, ipykernel)", []
        if not NOTEBOOKS.is_dir():
            nb_missing = f"no notebooks/ folder next to the package ({NOTEBOOKS})"
    return nb_paths, nb_missing


def _done(value) -> Future:
    """A future that holds ``value`` already (a result read from the cache)."""
    fut = Future()
    fut.set_result(value)
    return fut


class _Run:
    """One run of :func:`main`: its folder and cache, the tasks in the workers and the steps that write the files.

    Every slow piece is a task for the worker processes, started at once and taken by priority (the
    errata and the step responses fig_VaryAlpha draws first, then the gate's grid points, the
    closed-loop orbit blocks, the notebooks longest first, the proper-PD rows last); this process
    writes the fast tables and the figures meanwhile and each step's files as its tasks finish.
    """

    def __init__(self, outdir: Path, options: dict, pd_poles: tuple, closed_loop_frequencies: int, resume: bool,
                 cache: bool, workers: int):
        self.outdir, self.options, self.pd_poles = outdir, options, pd_poles
        self.frequencies, self.cache, self.workers = closed_loop_frequencies, cache, workers
        self.folder = Folder(outdir, options, resume)
        self.store = Cache(cache)
        self.t_start = time.perf_counter()
        self.times: dict[str, str] = {}
        self.results: dict = {}  # figure stem -> the results a step computed for it
        self.pid_title = f"PID metrics, PD poles {['ideal' if f is None else f'{f:g} omega_t' for f in pd_poles]}"
        self.cl_title = (f"closed-loop HOSIDFs of the PID loop at {closed_loop_frequencies} frequencies, alpha in "
                         f"{plots.CLOSED_LOOP_ALPHAS}")
        self.nb_title = "executed notebooks"
        self.reset_title = "reset control: the PID loop with each integrator and CgLp, the CgLp lead table"
        self.nb_paths, self.nb_missing = _notebooks_found(options["notebooks"])
        self.pool = None
        self.pid_jobs: list = []
        self.cl_state: dict = {"done": 0, "error": None, "result": None, "seconds": None}
        self.cl_thread = None
        self.ver_jobs: list = []
        self.nb_jobs: list = []
        self.reset_job = None
        self.errata_job = None

    # -- the run ------------------------------------------------------------------------------------------

    def go(self) -> int:
        """Submit the tasks, write the fast results, then the slow ones; stop every worker; the summary."""
        no_cache_env = os.environ.get("HIGSYM_NO_CACHE")
        if not self.cache:  # the workers and the notebooks' kernels inherit it
            os.environ["HIGSYM_NO_CACHE"] = "1"
        self.sched = Scheduler(self._make_pool, self.workers)
        blas = blas_threads(BLAS_THREADS)  # this thread's figures and tables, as in the workers
        blas.__enter__()
        try:
            self.submit_tasks()
            self.fast_results()
            self.slow_results()
        except BaseException:  # an interrupt (Ctrl-C, SIGTERM through the CLI) or an error: no worker outlives it
            shut_down(self.sched, self.pool, blas, stop=True)
            raise
        else:
            shut_down(self.sched, self.pool, blas, stop=False)
        finally:
            if not self.cache:
                if no_cache_env is None:
                    os.environ.pop("HIGSYM_NO_CACHE", None)
                else:
                    os.environ["HIGSYM_NO_CACHE"] = no_cache_env
        return self.summary()

    def _make_pool(self):
        self.pool = ProcessPoolExecutor(max_workers=self.workers, initializer=one_blas_thread)
        list(self.pool.map(warm, range(self.workers)))  # every worker forked now, from the thread that asks first
        return self.pool

    def say(self, msg: str) -> None:
        print(msg, flush=True)

    def step(self, title: str, fn: Callable[[str], list[str]], note: str = "") -> None:
        """Run the step ``title`` (kept when an earlier run finished it) and record its files and time."""
        folder, times = self.folder, self.times
        if folder.finished(title):
            times[title] = "kept"
            self.say(f"[{len(times)}] {title}: kept from the earlier run ({len(folder.files(title))} files)")
            return
        t0 = time.perf_counter()
        names = fn(title)
        dt = time.perf_counter() - t0
        folder.done(title, dt)
        times[title] = f"{dt:.1f} s{note}"
        shown = ", ".join(names) if len(names) <= 4 else f"{len(names)} files"
        self.say(f"[{len(times)}] {title}: {shown} ({dt:.1f} s)")

    def cached(self, key: tuple, compute: Callable[[], Any]) -> Any:
        value = self.store.get(key)
        return self.store.put(key, compute()) if value is None else value

    def fast_results(self) -> None:
        """The tables of the element, the figures, the errata and the gate's report; ``index.md`` pending."""
        self.step("describing-function table", self.df_table)
        self.step("harmonic tables", self.harmonic_tables)
        self.step("architecture tables", self.architecture_tables)
        self.step("figures", self.figures)
        self.step("errata", self.errata_report)
        if self.options["verification"]:
            self.step("verification", self.verification_report, " (in the workers)")
        _write_index(self.folder, pending=True)
        self.say(f"    index.md written; the notebooks and the slow tables follow "
                 f"({time.perf_counter() - self.t_start:.0f} s so far)")

    def slow_results(self) -> None:
        """The executed notebooks and the slow tables, as their tasks finish."""
        if self.options["notebooks"]:
            self.step(self.nb_title, self.notebooks_step, " (in the workers)")
        self.step(self.pid_title, self.pid_table, " (in the workers from the start)")
        self.step(self.cl_title, self.closed_loop, " (in the workers from the start)")
        self.step(self.reset_title, self.reset_control, " (in the workers)")

    def summary(self) -> int:
        """``index.md`` with every link, the manifest complete, one line of times per step."""
        _write_index(self.folder, pending=False)
        self.folder.manifest["complete"] = True
        self.folder.save()
        total = time.perf_counter() - self.t_start
        steps = "; ".join(f"{k.split(',')[0]} {v}" for k, v in self.times.items())
        self.say(f"reproduce done in {total:.1f} s into {self.outdir}: {steps}")
        return 0

    # -- the task graph -----------------------------------------------------------------------------------

    def submit_tasks(self) -> None:
        """Every slow piece a step needs, not finished by an earlier run nor in the cache, to the workers."""
        folder, store, sched = self.folder, self.store, self.sched
        if not folder.finished("errata") and store.get(("errata",)) is None:
            self.errata_job = sched.submit(0, _errata_texts)  # a report comes early (and the notebooks reuse it)
        if not folder.finished(self.pid_title):
            self.pid_jobs = _submit_pid_rows(sched, self.pd_poles, store)
        if self.options["verification"] and not folder.finished("verification"):
            self._submit_verification()
        if not folder.finished(self.reset_title):
            hit = store.get(("reset control",))
            self.reset_job = _done(hit) if hit is not None else sched.submit(3.5, _reset_control_task)
        if not folder.finished(self.cl_title):
            self._start_closed_loop()
        if self.nb_paths and not folder.finished(self.nb_title):
            self._submit_notebooks()

    def _submit_verification(self) -> None:
        points = [("reset", row) for row in gate.RESET_GRID] + [("higs", row) for row in gate.GRID]
        for i, (kind, row) in enumerate(points):
            key = ("verification point", kind, tuple(row))
            hit = self.store.get(key)
            fut = _done(hit) if hit is not None else self.sched.submit(2 + i / 100, verify_point, kind, tuple(row))
            self.ver_jobs.append((kind, key, fut))

    def _start_closed_loop(self) -> None:
        """The closed-loop sweep in a thread of this process, its orbit blocks in the workers."""
        key = ("closed loop", self.frequencies)
        hit = self.store.get(key)
        if hit is not None:
            self.cl_state.update(result=hit, seconds=0.0)
            return
        cl_state, store, frequencies = self.cl_state, self.store, self.frequencies
        counting = self.sched.executor(3, lambda: cl_state.__setitem__("done", cl_state["done"] + 1))

        def closed_loop_sweep():
            t0 = time.perf_counter()
            try:
                cl_state["result"] = store.put(key, plots.paper_data(
                    "fig_closed_loop_sensitivity", frequencies=frequencies, executor=counting))
            except BaseException as exc:  # reported in the main thread
                cl_state["error"] = exc
            cl_state["seconds"] = time.perf_counter() - t0

        self.sched.start()  # the workers forked from this thread, not the sweep's
        self.cl_thread = threading.Thread(target=closed_loop_sweep, daemon=True)
        self.cl_thread.start()

    def _submit_notebooks(self) -> None:
        # the longest first (08, the closed-loop sweep; 10; 04 ...); 01 and 03 last, when the errata
        # task has left the SymPy derivations they share in the cache
        last = ("01_", "03_")
        ordered = sorted(self.nb_paths, key=lambda p: (p.name.startswith(last), -_NOTEBOOK_COST.get(p.stem[:2], 10)))
        for rank, path in enumerate(ordered):
            key = ("notebook", path.name, _text_hash(path))
            hit = self.store.get(key)
            fut = _done(hit) if hit is not None else self.sched.submit(4 + rank / 100, execute_notebook, str(path),
                                                                       600, True)
            self.nb_jobs.append((path, key, fut))
        self.nb_jobs.sort(key=lambda job: job[0].name)

    # -- the fast results ---------------------------------------------------------------------------------

    def df_table(self, step):
        w = np.logspace(-3, 3, 241)
        rows = []
        for a in ALPHAS:
            N = FractionalHIGS(a, 1.0, 1.0).describing_function(w)
            rows += [(a, x, abs(v), np.degrees(np.angle(v))) for x, v in zip(w, N)]
        return write_table(self.folder, step, "describing_function", ("alpha", "omega", "abs_N1", "phase_deg"),
                           rows, "N_1 of the fractional-order HIGS, omega_h = k_h = 1 (eq. Df)")

    def harmonic_tables(self, step):
        folder = self.folder
        t = harmonic_table(FractionalHIGS("0.68", 1, 1), 100, 101)
        t.write(folder.path(step, "harmonics_alpha0.68_omega100.csv"))
        t.write(folder.path(step, "harmonics_alpha0.68_omega100.tex"))
        harmonic_table(FractionalHIGS("0.68", 1, 1), 100, 10001).write(folder.path(step, "harmonics_to_10001.csv"))
        return ["harmonics_alpha0.68_omega100.csv", "harmonics_alpha0.68_omega100.tex", "harmonics_to_10001.csv"]

    def architecture_tables(self, step):
        paper = ("-", "0.874", "0.794", "0.716", "0.743", "0.874", "1")
        names = write_table(self.folder, step, "cutoff_tuning", ("alpha", "omega_h", "paper"),
                            [(a, arch.cutoff_omega_h(a), p) for a, p in zip(ALPHAS, paper)],
                            "omega_h giving gamma = pi/2 at omega_cf = 1 (k_h = 1), Section IV")
        pa = np.degrees(np.angle(arch.GeneralizedHIGS(0.68).describing_function(100.0)))
        pb = np.degrees(np.angle(arch.ParallelHIGS(0.5).describing_function(100.0)))
        rows = [("a", "alpha = 0.68", pa, arch.alpha_for_phase(-57.0, 100.0)),
                ("b", "beta = 0.5", pb, arch.beta_for_phase(-57.0, 100.0))]
        names += write_table(self.folder, step, "design_point",
                             ("architecture", "paper", "phase_deg", "parameter_for_-57"), rows,
                             "phase of N_1 at omega = 100 rad/s, omega_r = 1")
        return names

    def figures(self, step):
        fast_figures = [stem for stem in plots.FIGURES if stem not in ("fig_closed_loop_sensitivity", "fig_VaryAlpha")]
        fast_figures.append("fig_VaryAlpha")  # last: its responses come from the ideal-PD rows in the workers
        names = []
        bar = progress_bar(len(fast_figures), "figures")
        data_of: dict = {}
        for stem in fast_figures:
            bar.set_description(f"    figures ({stem})")
            source = _SAME_DATA.get(stem, stem)  # figures drawn from the same data share one computation
            if source == "fig_VaryAlpha" and self.pid_jobs:
                data_of[source] = _vary_alpha_from_rows(self.pid_jobs)
            if data_of.get(source) is None:
                data_of[source] = plots.paper_data(source)  # kept in the disk cache by paper_data itself
            names += save_figure(plots.FIGURES[stem](data_of[source]), self.folder, step, stem)
            bar.update(1)
        bar.close()
        return names

    def errata_report(self, step):
        texts = self.errata_job.result() if self.errata_job is not None else self.cached(("errata",), _errata_texts)
        self.store.put(("errata",), texts)
        atomic_write(self.folder.path(step, "errata.md"), texts[0])
        atomic_write(self.folder.path(step, "errata.json"), texts[1])
        return ["errata.md", "errata.json"]

    def verification_report(self, step):
        ver_jobs = self.ver_jobs
        bar = progress_bar(len(ver_jobs), "verification (grid points, in the workers)",
                           initial=sum(f.done() for *_, f in ver_jobs))
        shown = bar.n
        parts = {}
        for fut in as_completed([f for *_, f in ver_jobs]):
            fut.result()
            done = sum(f.done() for *_, f in ver_jobs)
            if done > shown:
                bar.update(done - shown)
                shown = done
        bar.close()
        for kind, key, fut in ver_jobs:
            parts[key] = self.store.put(key, fut.result())
        # the HIGS points first, then the reset elements' (the order verify() reports them in)
        ordered = [parts[k] for kind, k, _ in ver_jobs if kind == "higs"] + \
            [parts[k] for kind, k, _ in ver_jobs if kind == "reset"]
        report = combine(ordered)
        atomic_write(self.folder.path(step, "verification.md"),
                     "# Verification of the generated code\n\n```\n" + report.table() + "```\n")
        atomic_write(self.folder.path(step, "verification.json"), report.to_json())
        return ["verification.md", "verification.json"]

    # -- the slow results ---------------------------------------------------------------------------------

    def pid_table(self, step):
        pid_jobs = self.pid_jobs
        bar = progress_bar(len(pid_jobs), "PID rows (alpha, variant, PD)",
                           initial=sum(f.done() for _, f in pid_jobs))
        rows = []
        for job, fut in pid_jobs:
            was_done = fut.done()
            rows.append(fut.result()[0])
            self.store.put(("pid row",) + job, fut.result())
            if not was_done:
                bar.update(1)
        bar.close()
        return write_table(self.folder, step, "pid_metrics", tuple(rows[0]), [tuple(r.values()) for r in rows],
                           "PID example (Section IV): unit-step metrics, 2 % settling band, t_end = 0.05 s; "
                           "both variants; ideal PD and proper PDs (1 + s/omega_d)/(1 + s/omega_f); each "
                           "row's step halved until overshoot and settling time change by < 1e-3")

    def _wait_for_closed_loop(self) -> None:
        cl_state, cl_thread = self.cl_state, self.cl_thread
        if cl_thread is not None:
            per_alpha = -(-self.frequencies // 5)  # closed_loop_hosidf's blocks of 5 frequencies
            total = per_alpha * len(plots.CLOSED_LOOP_ALPHAS)
            bar = progress_bar(total, "closed-loop orbits (blocks of 5 frequencies)",
                               initial=min(cl_state["done"], total))
            shown = bar.n
            while cl_thread.is_alive():
                cl_thread.join(0.5)
                if cl_state["done"] > shown:
                    bar.update(min(cl_state["done"], total) - shown)
                    shown = min(cl_state["done"], total)
            bar.close()
        if cl_state["error"] is not None:
            raise cl_state["error"]

    def closed_loop(self, step):
        self._wait_for_closed_loop()
        loops = self.results["fig_closed_loop_sensitivity"] = self.cl_state["result"]
        for a, r in loops.items():
            self.say(f"    alpha = {a:g}: {r.omega.size - len(r.failures)} of {r.omega.size} orbits, "
                     f"largest |S_1 - S_DF|/|S_1| = {np.nanmax(r.df_error):.3g}")
        rows = []
        for a, r in loops.items():
            for j, x in enumerate(r.omega):
                S = r.S[:, j]
                rows.append((a, x, abs(S[0]), float(np.degrees(np.angle(S[0]))), abs(r.e_df[0, j]),
                             r.df_error[j], abs(S[1]), abs(S[2]), r.sigma_2[j], r.rms_excess_df[j]))
        names = write_table(self.folder, step, "pid_closed_loop_sensitivity",
                            ("alpha", "omega", "abs_S1", "phase_S1_deg", "abs_S_DF", "df_error", "abs_S3",
                             "abs_S5", "sigma_2", "rms_excess_df"), rows,
                            "PID loop (ideal PD, paper variant), r = sin(omega*t): exact periodic orbits "
                            "(harmonic balance, 2048 samples per period); S_DF = 1/(1 + L_DF); df_error = "
                            "|S_1 - S_DF|/|S_1|; sigma_2 = (sqrt(sum |S_n|^2) - |S_1|)/|S_1|, n <= 101; "
                            "rms_excess_df = sqrt(sum |S_n|^2)/|S_DF| - 1; NaN where no orbit was found")
        names += save_figure(plots.FIGURES["fig_closed_loop_sensitivity"](loops), self.folder, step,
                             "fig_closed_loop_sensitivity")
        failures = {a: sorted(r.failures) for a, r in loops.items() if r.failures}
        if failures:
            self.say(f"    no orbit (reported as NaN): {failures}")
        return names

    def reset_control(self, step):
        comparison, lead = self.store.put(("reset control",), self.reset_job.result())
        names = []
        for stem, table in (("cglp_pid_comparison", comparison), ("cglp_lead_table", lead)):
            table.to_csv(self.folder.path(step, f"{stem}.csv"))
            atomic_write(self.folder.path(step, f"{stem}.md"), table.to_markdown())
            names += [f"{stem}.csv", f"{stem}.md"]
        axes = cglp.plot_cglp_table(lead)
        names += save_figure(axes.flat[0].figure, self.folder, step, "fig_cglp_lead")
        return names

    def notebooks_step(self, step):
        if self.nb_missing:
            self.say(f"    notebooks skipped: {self.nb_missing}")
            return []
        job_of = {fut: (path, key) for path, key, fut in self.nb_jobs}
        before = {fut for fut in job_of if fut.done()}
        bar = progress_bar(len(self.nb_jobs), "notebooks (in the workers)", initial=len(before))
        names = []
        for fut in as_completed(job_of):  # each written as soon as it is done
            path, key = job_of[fut]
            was_done = fut in before
            text = self.store.put(key, fut.result())
            name = f"{path.stem}.ipynb"
            atomic_write(self.folder.path(step, name), text)
            names.append(name)
            if not was_done:
                bar.update(1)
        bar.close()
        return sorted(names)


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


def _submit_pid_rows(sched: Scheduler, pd_poles: tuple, store: Cache) -> list:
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


def _write_index(folder: Folder, pending: bool) -> None:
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
