"""The main job writes its files, non-empty, and the figures hold the expected curves."""

import csv
import json
import os

import numpy as np
import pytest

from higsym.cli import main
from higsym.paper import plots


@pytest.fixture(autouse=True)
def _no_open_figures():
    """Figures other modules' tests left open on this worker would trip matplotlib's 20-figure warning."""
    import matplotlib.pyplot as plt

    plt.close("all")
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    import matplotlib.pyplot as plt

    from higsym import verification

    plt.close("all")  # a module fixture runs before the function-scoped fixtures that close figures
    out = tmp_path_factory.mktemp("reproduce") / "out"
    # the proper-PD rows of the PID table (minutes) are checked in tests/test_loop.py; the gate runs on
    # three of its grid points and one of the reset elements' here (the whole grid: the verification
    # doctest, tests/test_generated.py and the README's `higsym verify`, slow; its pieces merged as
    # reproduce merges them: test_the_gate_point_by_point_merges_into_the_whole_report)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(verification, "GRID", verification.GRID[:3])
        mp.setattr(verification, "RESET_GRID", verification.RESET_GRID[:1])
        assert main(["reproduce", "--out", str(out), "--skip-notebooks", "--pd-poles", "ideal",
                     "--closed-loop-frequencies", "3"]) == 0
    return out


def test_reproduce_writes_every_figure_table_and_report(out, capsys):
    names = {p.name for p in out.iterdir()}
    for stem in plots.FIGURES:
        assert {f"{stem}.png", f"{stem}.pdf"} <= names
    for stem in ("describing_function", "cutoff_tuning", "design_point", "pid_metrics", "harmonics_alpha0.68_omega100",
                 "pid_closed_loop_sensitivity"):
        assert {f"{stem}.csv", f"{stem}.tex"} <= names
    assert {"fig_closed_loop_sensitivity.png", "fig_closed_loop_sensitivity.pdf"} <= names
    assert {"errata.md", "errata.json", "verification.md", "verification.json", "index.md",
            "harmonics_to_10001.csv"} <= names
    assert all(p.stat().st_size > 0 for p in out.iterdir())
    assert not [n for n in names if n.startswith(".")]  # no temporary leftovers
    index = (out / "index.md").read_text()
    assert all(f"({stem}.png)" in index for stem in plots.FIGURES)
    assert json.loads((out / "verification.json").read_text())["passed"] is True


def test_tables_hold_the_expected_values(out):
    rows = [r for r in csv.DictReader(ln for ln in open(out / "describing_function.csv") if not ln.startswith("#"))
            if float(r["alpha"]) == 1.0]
    assert abs(float(rows[-1]["phase_deg"]) + 38.15) < 0.1  # omega = 1e3
    lines = (ln for ln in open(out / "cutoff_tuning.csv") if not ln.startswith("#"))
    tuning = {r["alpha"]: r for r in csv.DictReader(lines)}
    assert f"{float(tuning['0.4']['omega_h']):.3f}" == tuning["0.4"]["paper"] == "0.716"
    last = open(out / "harmonics_to_10001.csv").read().strip().splitlines()[-1]
    assert last.startswith("10001,")
    from higsym.loop import pid_loop

    rows = list(csv.DictReader(ln for ln in open(out / "pid_closed_loop_sensitivity.csv") if not ln.startswith("#")))
    assert len(rows) == 3 * 3
    for r in rows:
        S_df = np.squeeze(pid_loop(float(r["alpha"])).sensitivity_df(float(r["omega"])).frdata)
        assert abs(float(r["abs_S_DF"]) - abs(S_df)) < 1e-12 * abs(S_df)
        assert np.isfinite(float(r["df_error"])) and float(r["sigma_2"]) >= 0
        if float(r["omega"]) == 1e4:  # far above the crossover the loop barely feeds the harmonics back
            assert float(r["df_error"]) < 1e-3


def plt_close(fig):
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_figures_hold_the_expected_curves():
    fig = plots.fig_higs_freq()
    phase = fig.axes[1].lines[1]  # omega_h = k_h = 1
    assert r"$\omega_h = 1$, $k_h = 1$" == phase.get_label()
    assert abs(phase.get_ydata()[-1] + 38.15) < 0.1  # HIGS phase at high frequency
    fig = plots.fig_frhigs_imp()
    lpf = fig.axes[1].lines[0]  # alpha = 0: a low-pass filter with omega_r = 1
    w = lpf.get_xdata()
    np.testing.assert_allclose(lpf.get_ydata(), -np.degrees(np.arctan(w)), atol=1e-9)
    fig = plots.fig_sector()
    for line in fig.axes[0].lines:
        e, u = line.get_xdata(), line.get_ydata()
        assert np.all(e * u >= -1e-12) and np.all(np.abs(u) <= np.abs(e) + 1e-9)  # inside the sector
    from higsym.loop import pid_loop

    small = {"fig_closed_loop_sensitivity": {1.0: pid_loop(1.0).closed_loop_hosidf([1e3, 1e4], n_max=5,
                                                                                  progress=False)}}
    for stem, fn in plots.FIGURES.items():  # every axis labelled, mathtext for the paper's symbols
        f = fn(small.get(stem))
        for ax in f.axes:
            assert ax.get_xlabel() or ax.get_shared_x_axes().get_siblings(ax) != [ax], (fn.__name__, "x")
            assert ax.get_ylabel() or ax.get_shared_y_axes().get_siblings(ax) != [ax], (fn.__name__, "y")
            texts = [ax.get_title(), ax.get_xlabel(), ax.get_ylabel()] + [ln.get_label() for ln in ax.lines]
            assert not [t for t in texts if ("alpha" in t or "omega" in t or "gamma" in t) and "$" not in t], \
                (fn.__name__, texts)
        plt_close(f)
    import matplotlib.pyplot as plt

    plt.close("all")


FAST = dict(notebooks=False, verification=False, pd_poles=(None,), closed_loop_frequencies=3)


def test_an_interrupted_run_is_recognised_finished_with_resume_and_user_files_are_kept(out, tmp_path, monkeypatch):
    import os

    from higsym._io import TEMP_MARK, atomic_write
    from higsym.paper import reproduce

    target = tmp_path / "run"

    def light(fig, folder, step, stem):
        # this test is about the folder: each figure's files written through the folder as reproduce writes
        # them, without rendering PNG and PDF three times over (the fixture's run renders them)
        import matplotlib.pyplot as plt

        plt.close(fig)
        for ext in ("png", "pdf"):
            atomic_write(folder.path(step, f"{stem}.{ext}"), ext.encode())
        return [f"{stem}.png", f"{stem}.pdf"]

    def interrupted(fig, folder, step, stem):
        if stem == "fig_single":
            raise KeyboardInterrupt  # as if the user pressed Ctrl-C in the figures step
        return light(fig, folder, step, stem)

    # the results come from the cache the fixture's run filled: this test is about the folder
    monkeypatch.setattr(reproduce, "save_figure", interrupted)
    with pytest.raises(KeyboardInterrupt):
        reproduce.main(target, **FAST)
    monkeypatch.setattr(reproduce, "save_figure", light)
    manifest = json.loads((target / "manifest.json").read_text())
    listed = {n for e in manifest["steps"].values() for n in e["files"]}
    present = {p.name for p in target.iterdir()} - {"manifest.json"}
    assert manifest["complete"] is False and present and present <= listed  # every file there is listed
    assert manifest["steps"]["describing-function table"]["done"] and not manifest["steps"]["figures"]["done"]
    (target / "mine.txt").write_text("keep")  # the user's files are never touched
    (target / f".fig_single.png{TEMP_MARK}x1").write_text("")  # a write killed before its rename
    kept = (target / "describing_function.csv").stat().st_mtime_ns
    with pytest.raises(ValueError, match="--resume"):  # other options: not resumed, nothing touched
        reproduce.main(target, resume=True, **{**FAST, "closed_loop_frequencies": 4})
    assert (target / "describing_function.csv").stat().st_mtime_ns == kept
    assert reproduce.main(target, resume=True, **FAST) == 0
    assert (target / "describing_function.csv").stat().st_mtime_ns == kept  # the finished step was kept
    assert (target / "mine.txt").read_text() == "keep" and not list(target.glob(f".*{TEMP_MARK}*"))
    manifest = json.loads((target / "manifest.json").read_text())
    assert manifest["complete"] is True and all(e["done"] for e in manifest["steps"].values())
    assert {p.name for p in target.iterdir()} == {n for e in manifest["steps"].values() for n in e["files"]} | {
        "manifest.json", "mine.txt"}
    # the same figures and tables as the uninterrupted run of the fixture
    assert {p.name for p in out.iterdir()} - {"verification.md", "verification.json"} == \
        {p.name for p in target.iterdir()} - {"mine.txt"}
    os.utime(target / "describing_function.csv", ns=(0, 0))
    assert reproduce.main(target, **FAST) == 0  # without --resume: replaced, the user's file kept
    assert (target / "describing_function.csv").stat().st_mtime_ns > 0 and (target / "mine.txt").exists()


def test_reproduce_refuses_before_any_work(tmp_path):
    from higsym.paper import reproduce

    with pytest.raises(ValueError, match="closed_loop_frequencies 100000000 .* budget of 200 .* force=True"):
        reproduce.main(tmp_path / "x", closed_loop_frequencies=10**8)
    with pytest.raises(ValueError, match="pd_poles 1e.300 .* floor 1e-07 s.* force=True"):
        reproduce.main(tmp_path / "x", pd_poles=(1e300,))
    assert not (tmp_path / "x").exists()


def test_the_pid_rows_hand_fig_vary_alpha_the_responses_it_would_simulate():
    from higsym.paper.closedloop import converged_response, step_response
    from higsym.paper.reproduce import _pid_row_task

    for variant in ("paper", "projection"):
        row, first = _pid_row_task(0.7, variant, None, t_end=0.004)
        own = step_response(0.7, t_end=0.004, variant=variant)  # what plots.paper_data("fig_VaryAlpha") runs
        np.testing.assert_array_equal(first.y, own.y)
        np.testing.assert_array_equal(first.t, own.t)
        assert first.info == own.info and first.overshoot == own.overshoot
        assert row == converged_response(0.7, variant, None, 0.004)


def test_the_gate_point_by_point_merges_into_the_whole_report():
    from higsym import verification as v

    grid = v.GRID[1:3]
    whole = v.verify(simulator=False, fail_fast=False, grid=grid, reset_grid=v.RESET_GRID[:2])
    parts = [v.verify_point("higs", row, simulator=False) for row in grid] + \
        [v.verify_point("reset", row, simulator=False) for row in v.RESET_GRID[:2]]
    merged = v.combine(parts)
    assert merged.to_json() == whole.to_json() and merged.table() == whole.table()


def test_the_scheduler_runs_by_priority_and_at_most_slots_at_once():
    from concurrent.futures import ThreadPoolExecutor

    from higsym.paper._workers import Scheduler as _Scheduler

    started = []
    gate = __import__("threading").Event()

    def task(name):
        started.append(name)
        gate.wait(5)
        return name

    with ThreadPoolExecutor(4) as pool:
        sched = _Scheduler(pool, 1)
        first = sched.submit(9, task, "first")  # runs at once: the slot is free
        while not started:
            pass
        later = [sched.submit(p, task, n) for p, n in ((5, "c"), (1, "a"), (3, "b"))]
        gate.set()
        assert [f.result(10) for f in [first, *later]] == ["first", "c", "a", "b"]
        sched.close()
    assert started == ["first", "a", "b", "c"]  # one at a time, the lowest priority first


def test_the_disk_cache_is_keyed_by_the_source_and_can_be_turned_off(tmp_path, monkeypatch):
    from higsym import _cache

    calls = []

    def compute():
        calls.append(1)
        return {"value": len(calls)}

    c = _cache.DiskCache("t", folder=tmp_path, enabled=True)
    assert c.compute(("k",), compute) == {"value": 1} and c.compute(("k",), compute) == {"value": 1}
    assert len(calls) == 1  # the second from the disk
    other = _cache.DiskCache("t", folder=tmp_path, enabled=True)
    other.stamp = "another build of the package"
    assert other.get(("k",)) is None  # a changed source is a new key
    monkeypatch.setenv("HIGSYM_NO_CACHE", "1")
    off = _cache.DiskCache("t", folder=tmp_path)
    assert off.get(("k",)) is None and off.compute(("k",), compute) == {"value": 2}  # computed, not read
    assert _cache.source_stamp("symbolic") != _cache.source_stamp()


# --- interrupts: SIGINT or SIGTERM to the main process only (timeout -s INT, a job scheduler, an IDE's stop) ---

_LIGHT_FIGURES = '''
import signal
import sys

# SIGINT raises KeyboardInterrupt, as in a terminal's foreground job (a process started in the background by a
# shell without job control inherits SIGINT ignored, and Python keeps it so)
signal.signal(signal.SIGINT, signal.default_int_handler)

import matplotlib.pyplot as plt

from higsym.paper import reproduce
from higsym._io import atomic_write


def light(fig, folder, step, stem):  # each figure's files through the folder, without rendering PNG and PDF
    plt.close(fig)
    for ext in ("png", "pdf"):
        atomic_write(folder.path(step, f"{stem}.{ext}"), ext.encode())
    return [f"{stem}.png", f"{stem}.pdf"]


reproduce.save_figure = light
from higsym.cli import main  # noqa: E402

sys.argv[0] = "higsym"
sys.exit(main())
'''


def _processes(session: int | None = None) -> dict:
    """``{pid: (parent pid, start time)}`` of every living process (a zombie has exited), read from /proc (the
    test's own reading); only those of ``session`` when given."""
    table = {}
    for name in filter(str.isdigit, os.listdir("/proc")):
        try:
            with open(f"/proc/{name}/stat") as fh:
                text = fh.read()
        except (OSError, ValueError):
            continue
        rest = text[text.rindex(")") + 2:].split()
        if rest[0] != "Z" and (session is None or int(rest[3]) == session):
            table[int(name)] = (int(rest[1]), int(rest[19]))
    return table


def _below(root: int) -> set:
    """``(pid, start time)`` of every living process below ``root``."""
    table, found, todo = _processes(), set(), [root]
    while todo:
        parent = todo.pop()
        for pid, (ppid, start) in table.items():
            if ppid == parent and (pid, start) not in found:
                found.add((pid, start))
                todo.append(pid)
    return found


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="reads the process tree from /proc (Linux)")
@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_a_signal_to_the_main_process_stops_every_worker_in_5_s_and_resume_finishes(out, tmp_path, sig):
    """The signal to the main process alone, twice (the second during the shutdown), while the workers run their
    first tasks (the errata's SymPy search, the PID rows with numba compiling, the reset-control comparison):
    the exit within 5 s with the CLI's status and line, no process of the run left, a manifest listing every
    file there, and --resume completing the run. The first run has a cache of its own (so that the workers
    have work to do), the resume the session's, which the module's run filled (figures as placeholders: the
    test is about the processes and the folder). Modes: the first run under umask 077, the resume under 022."""
    import signal
    import subprocess
    import sys
    import time

    signum, status, line = {"SIGINT": (signal.SIGINT, 130, "higsym: interrupted"),
                            "SIGTERM": (signal.SIGTERM, 143, "higsym: terminated")}[sig]
    driver = tmp_path / "driver.py"
    driver.write_text(_LIGHT_FIGURES)
    target = tmp_path / "run"
    argv = [sys.executable, str(driver), "reproduce", "--out", str(target), "--skip-notebooks", "--skip-verification",
            "--pd-poles", "ideal", "--closed-loop-frequencies", "3"]
    env = {**os.environ, "HIGSYM_CACHE_DIR": str(tmp_path / "cache")}
    errors = open(tmp_path / "stderr.txt", "w+")  # a file: the progress bars must not fill a pipe no one reads
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=errors, text=True, env=env, umask=0o077,
                            start_new_session=True)
    try:
        seen: set = set()
        for text in proc.stdout:  # the first step is done when the workers have their first tasks
            if text.startswith("[1]"):
                break
        deadline = time.monotonic() + 60
        while len(seen) < 2 and time.monotonic() < deadline:  # both workers forked and busy
            seen |= _below(proc.pid)
            time.sleep(0.05)
        assert len(seen) >= 2, "the workers did not start"
        os.kill(proc.pid, signum)  # the main process only, not its group
        t0 = time.monotonic()
        time.sleep(0.05)
        os.kill(proc.pid, signum)  # again, during the shutdown
        proc.wait(timeout=5)
        elapsed = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        proc.stdout.close()
        errors.seek(0)
        err = errors.read()
        errors.close()
    assert proc.returncode == status and err.strip().splitlines()[-1] == line and "Traceback" not in err, err
    assert elapsed < 5, (elapsed, err)
    table = _processes()
    left = {p for p in seen if table.get(p[0], (None, None))[1] == p[1]}
    assert not left, left  # no worker (nor anything they started) outlived the run
    assert not _processes(session=proc.pid)  # nothing left in the run's session either (zombies being reaped aside)
    manifest = json.loads((target / "manifest.json").read_text())
    listed = {n for e in manifest["steps"].values() for n in e["files"]}
    present = {p.name for p in target.iterdir()} - {"manifest.json"}
    assert manifest["complete"] is False and present and present <= listed
    assert not [n for n in present if n.startswith(".")]  # no temporary file left
    assert {oct(p.stat().st_mode & 0o777) for p in target.iterdir()} == {"0o600"}  # umask 077
    kept = {n for e in manifest["steps"].values() if e["done"] for n in e["files"]}

    done = subprocess.run([*argv, "--resume"], capture_output=True, text=True, umask=0o022, timeout=600)
    assert done.returncode == 0, done.stderr
    manifest = json.loads((target / "manifest.json").read_text())
    assert manifest["complete"] is True and all(e["done"] for e in manifest["steps"].values())
    assert {p.name for p in target.iterdir()} == {n for e in manifest["steps"].values() for n in e["files"]} | {
        "manifest.json"}
    assert {p.name for p in out.iterdir()} - {"verification.md", "verification.json"} == \
        {p.name for p in target.iterdir()}  # what the module's uninterrupted run wrote
    for p in target.iterdir():  # each file has the mode of the umask it was written under
        assert p.stat().st_mode & 0o777 == (0o600 if p.name in kept else 0o644), p.name


def _long_task_with_a_process_of_its_own(ready: str) -> None:
    """A worker's task: a child in a session of its own (as jupyter_client starts a kernel), then a long wait."""
    import subprocess
    import sys
    import time

    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"], start_new_session=True)
    with open(ready, "w") as fh:
        fh.write(str(child.pid))
    time.sleep(120)


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="reads the process tree from /proc (Linux)")
def test_stopping_a_run_ends_its_workers_and_their_processes_and_nothing_else(tmp_path):
    import subprocess
    import sys
    import time
    from concurrent.futures import ProcessPoolExecutor

    from higsym.paper._workers import one_blas_thread as _one_blas_thread
    from higsym.paper._workers import stop_processes as _stop_processes

    mine = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"])  # the caller's own process
    pool = ProcessPoolExecutor(1, initializer=_one_blas_thread)
    try:
        ready = tmp_path / "ready"
        pool.submit(_long_task_with_a_process_of_its_own, str(ready))
        deadline = time.monotonic() + 60
        while not (ready.exists() and ready.read_text()) and time.monotonic() < deadline:
            time.sleep(0.02)
        grandchild = int(ready.read_text())
        (worker,) = pool._processes
        tree = {p for p in _below(os.getpid()) if p[0] in (worker, grandchild)}
        assert {pid for pid, _ in tree} == {worker, grandchild}
        _stop_processes(pool)
        table = _processes()
        assert not [p for p in tree if table.get(p[0], (None, None))[1] == p[1]]  # both gone
        assert mine.poll() is None  # the caller's process untouched
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
        mine.kill()
        mine.wait()


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="reads the process tree from /proc (Linux)")
def test_stopping_a_run_during_a_notebook_ends_its_kernel_and_removes_the_connection_file(tmp_path):
    """A worker running a notebook in its kept kernel (as reproduce runs them): the kernel, in a session of its
    own, is stopped with the worker, and its connection file (named on its command line) removed."""
    pytest.importorskip("nbclient")
    pytest.importorskip("jupytext")
    pytest.importorskip("ipykernel")
    import time
    from concurrent.futures import ProcessPoolExecutor

    from higsym.paper._notebooks import execute_notebook as _execute_notebook
    from higsym.paper._workers import one_blas_thread as _one_blas_thread
    from higsym.paper._workers import stop_processes as _stop_processes

    notebook = tmp_path / "01_slow.py"
    notebook.write_text(f"# %%\nopen({str(tmp_path / 'running')!r}, 'w').close()\nimport time\ntime.sleep(120)\n")
    pool = ProcessPoolExecutor(1, initializer=_one_blas_thread)
    try:
        pool.submit(_execute_notebook, str(notebook), 600, True)
        deadline = time.monotonic() + 120
        while not (tmp_path / "running").exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        assert (tmp_path / "running").exists(), "the notebook did not start"
        (worker,) = pool._processes
        tree = _below(worker) | {(worker, _processes()[worker][1])}
        kernels = []
        for pid, _ in tree:
            with open(f"/proc/{pid}/cmdline") as fh:
                args = fh.read().split("\0")
            if "ipykernel_launcher" in args:
                kernels.append(args[args.index("-f") + 1])
        assert len(kernels) == 1 and os.path.isfile(kernels[0]) and os.getsid(worker) != os.getsid(
            next(pid for pid, _ in tree if pid != worker))  # the kernel runs in a session of its own
        _stop_processes(pool)
        table = _processes()
        assert not [p for p in tree if table.get(p[0], (None, None))[1] == p[1]]  # worker and kernel gone
        assert not os.path.exists(kernels[0])
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
