"""``higsym reproduce``'s worker processes: the scheduler by priority, the workers' set-up, stopping every
process a run started.
"""

from __future__ import annotations

import heapq
import itertools
import os
import signal
import threading
import time
from pathlib import Path
from typing import Callable

from ..orbits.blas import blas_libraries


class Scheduler:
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


def warm(_: int) -> int:
    return 0


#: BLAS threads in each process of a run (the workers, the notebooks' kernels they start, this process's
#: figures): the run is parallel across processes, one per core, and OpenBLAS's own threads beside them only
#: spin (measured: the PID rows 17-19 -> 14.9 CPU-s, the reset task 22 -> 15.7 on a loaded 2-core machine);
#: the results are the same to rounding
BLAS_THREADS = 1


def one_blas_thread() -> None:
    """A worker's set-up (:data:`BLAS_THREADS`): this process's BLAS and, through the environment, that of the
    kernels it starts for the notebooks; and its signals (:func:`worker_signals`)."""
    os.environ["OPENBLAS_NUM_THREADS"] = os.environ["OMP_NUM_THREADS"] = str(BLAS_THREADS)
    for setter in blas_libraries():
        setter(BLAS_THREADS)
    worker_signals()


def worker_signals() -> None:
    """A worker ignores SIGINT: the main process alone decides when the run stops (:func:`stop_processes`).

    Ctrl-C in a terminal reaches the whole process group; a worker that raised KeyboardInterrupt would print
    a traceback of its own, and one interrupted between two tasks would die beside its kept kernel.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)


#: seconds the kernels (and the processes below them) have after SIGTERM before SIGKILL: a kernel ends at once
#: (SIGTERM's default action), only a process a notebook started with a handler of its own may take longer
STOP_GRACE_S = 1.5


def process_stat(pid: int) -> tuple[int, str, int] | None:
    """``(parent pid, state, start time)`` of ``pid`` from ``/proc/<pid>/stat``, or None when it is gone."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            text = fh.read().decode(errors="replace")
    except OSError:
        return None
    fields = text[text.rindex(")") + 2:].split()  # after "pid (comm) ": comm may hold spaces and brackets
    return int(fields[1]), fields[0], int(fields[19])


def descendants(roots) -> dict[int, int]:
    """Every living process below the processes ``roots`` (children, theirs, ...) as ``{pid: start time}``.

    Read from /proc: the notebooks' kernels run in sessions of their own (jupyter_client starts them so),
    so the process group does not find them.
    """
    children: dict[int, list[int]] = {}
    start: dict[int, int] = {}
    for entry in os.scandir("/proc"):
        if entry.name.isdigit():
            stat = process_stat(int(entry.name))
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


def connection_file(pid: int) -> Path | None:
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


def alive(pid: int, started: int) -> bool:
    """``pid`` is still the process that started at ``started`` and has not exited (a zombie has)."""
    stat = process_stat(pid)
    return stat is not None and stat[2] == started and stat[1] != "Z"


def signal_if_alive(pid: int, started: int, sig: int) -> None:
    if alive(pid, started):  # never a process that took a freed pid
        try:
            os.kill(pid, sig)
        except (ProcessLookupError, PermissionError):
            pass


def wait_gone(processes: dict[int, int], timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and any(alive(pid, t) for pid, t in processes.items()):
        time.sleep(0.01)


def stop_processes(pool, grace: float = STOP_GRACE_S) -> None:
    """Stop the pool's workers and every process below them (the notebooks' kernels and what they started).

    Only those: a program that calls :func:`higsym.paper.reproduce.main` may have processes of its own. The
    tree is frozen first (SIGSTOP, read again until nothing new appears), so that no process starts another meanwhile.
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
    workers = {pid: stat[2] for pid in processes if (stat := process_stat(pid)) is not None}
    frozen: dict[int, int] = {}
    new = workers
    while new:
        for pid, t in new.items():
            signal_if_alive(pid, t, signal.SIGSTOP)
        frozen.update(new)
        new = {pid: t for pid, t in descendants(frozen).items() if pid not in frozen}
    connection_files = [f for f in map(connection_file, frozen) if f is not None]
    for pid, t in frozen.items():
        signal_if_alive(pid, t, signal.SIGKILL if pid in workers else signal.SIGTERM)
        signal_if_alive(pid, t, signal.SIGCONT)
    wait_gone(frozen, grace)
    for pid, t in frozen.items():  # a process with a SIGTERM handler of its own that did not end in time
        signal_if_alive(pid, t, signal.SIGKILL)
    wait_gone(frozen, grace)
    for path in connection_files:
        try:
            path.unlink()
        except OSError:  # removed by its kernel's manager, or never written
            pass


class SignalsDeferred:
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


def shut_down(sched: "Scheduler", pool, blas, stop: bool) -> None:
    """The end of :func:`higsym.paper.reproduce.main`: the scheduler closed and, with ``stop`` (an interrupt or
    an error), every process it started stopped (:func:`stop_processes`), with further signals deferred meanwhile.

    A signal that lands before the deferral is in place interrupts this once: it starts again with ``stop``
    (each part may run twice), so that no worker outlives the run however many signals arrive. After a
    normal run that interrupt is raised when the processes are gone; after an interrupt or an error
    (``stop`` given) the caller raises its own, the first.
    """
    first, interrupt = stop, None
    while True:
        try:
            with SignalsDeferred():
                blas.__exit__(None, None, None)
                sched.close()
                if stop:
                    stop_processes(pool)
                if pool is not None:
                    pool.shutdown(wait=False, cancel_futures=True)
            break
        except KeyboardInterrupt as exc:
            stop, interrupt = True, exc
    if interrupt is not None and not first:
        raise interrupt
