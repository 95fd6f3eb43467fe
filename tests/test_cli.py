"""The command line: output, exit status 2 with one line on bad input, no traceback."""

import subprocess
import sys

import mpmath
import pytest

from higsym import switching_angle
from higsym.cli import main


def test_gamma_prints_all_requested_digits(capsys):
    assert main(["gamma", "--alpha", "0.68", "--omega-h", "1", "--k-h", "1", "--omega", "100", "--dps", "60"]) == 0
    out = capsys.readouterr().out.strip()
    with mpmath.workdps(60):
        ref = switching_angle("0.68", 1, 1, 100, dps=60)
        assert abs(mpmath.mpf(out) - ref) <= mpmath.mpf("1e-59") * ref
    assert len(out.replace(".", "")) >= 60


def test_harmonics_csv(capsys):
    assert main(["harmonics", "--alpha", "0.5", "--omega-h", "1", "--k-h", "1", "--omega", "2", "--n-max", "9"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0] == "n,a_n,b_n,abs_N_n,phase_deg"
    assert [int(r.split(",")[0]) for r in lines[1:]] == [1, 3, 5, 7, 9]


@pytest.mark.parametrize("argv,word", [
    (["gamma", "--alpha", "2", "--omega-h", "1", "--k-h", "1", "--omega", "1"], "alpha"),
    (["gamma", "--alpha", "0.5", "--omega-h", "-1", "--k-h", "1", "--omega", "1"], "omega_h"),
    (["gamma", "--alpha", "0.5", "--omega-h", "1", "--k-h", "1", "--omega", "nan"], "omega"),
    (["gamma", "--alpha", "0.5", "--omega-h", "1", "--k-h", "1", "--omega", "1", "--dps", "0"], "dps"),
    (["gamma", "--alpha", "0.5", "--omega-h", "1", "--k-h", "1", "--omega", "1", "--dps", "1000000"], "10000"),
    (["harmonics", "--alpha", "0.5", "--omega-h", "1", "--k-h", "1", "--omega", "1", "--n-max", "0"], "n_max"),
    (["gamma", "--alpha", "0.5"], "required"),
    # work beyond the budget: refused at once, with the way forward
    (["harmonics", "--alpha", "0.68", "--omega-h", "1", "--k-h", "1", "--omega", "100", "--n-max", "10001",
      "--dps", "10000"], "--force"),
    (["table", "--alpha", "0.68", "--omega-h", "1", "--k-h", "1", "--omega", *map(str, range(1, 400)),
      "--n-max", "10001", "--dps", "50"], "fewer harmonics"),
    (["table", "--alpha", "0.68", "--omega-h", "1", "--k-h", "1", "--omega", "1", "--n-max", "5", "-o", ""],
     "-o/--output"),
    (["table", "--alpha", "0.68", "--omega-h", "1", "--k-h", "1", "--omega", "1", "--n-max", "5", "-o", "/"],
     "is a folder"),
    (["table", "--alpha", "0.68", "--omega-h", "1", "--k-h", "1", "--omega", "1", "--n-max", "5", "--format", "xml"],
     "format"),
    (["reproduce", "--out", ""], "--out"),
    (["reproduce", "--closed-loop-frequencies", "100000000"], "--force"),
    (["reproduce", "--closed-loop-frequencies", "1"], "--closed-loop-frequencies"),
    (["reproduce", "--pd-poles", "1e300"], "floor"),
    (["reproduce", "--pd-poles", "ideal,abc"], "--pd-poles"),
    (["reproduce", "--pd-poles", ""], "--pd-poles"),
])
def test_bad_input_exits_2_with_one_line(argv, word, tmp_path):
    proc = subprocess.run([sys.executable, "-m", "higsym.cli", *argv], capture_output=True, text=True, cwd=tmp_path,
                          timeout=120)
    assert proc.returncode == 2
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and word in lines[0] and "Traceback" not in proc.stderr
    assert list(tmp_path.iterdir()) == []  # nothing written (reproduce's default --out is ./out)


def test_a_bad_output_path_is_refused_before_any_work(tmp_path):
    # with --force the request is hours of work: the path must be refused first, at once
    heavy = ["table", "--alpha", "0.68", "--omega-h", "1", "--k-h", "1", "--omega", "100", "--n-max", "10001",
             "--dps", "10000", "--force"]
    for target, word in ((str(tmp_path / "none" / "h.csv"), "does not exist"), ("", "empty path"),
                         (str(tmp_path), "is a folder"), (str(tmp_path / "h.txt"), "format")):
        proc = _cli(*heavy, "-o", target, timeout=60)
        assert proc.returncode == 2 and word in proc.stderr, (target, proc.stderr)
    assert list(tmp_path.iterdir()) == []


def test_the_work_estimate_grows_with_every_factor_and_force_lifts_the_budget(capsys):
    from higsym.tables import WORK_BUDGET_S, estimated_seconds

    base = estimated_seconds(501, 1, 50)
    assert estimated_seconds(1001, 1, 50) > base and estimated_seconds(501, 2, 50) > base
    assert estimated_seconds(501, 1, 500) > base > estimated_seconds(501, 1, None)
    argv = ["harmonics", "--alpha", "0.68", "--omega-h", "1", "--k-h", "1", "--omega", "100", "--n-max", "21",
            "--dps", "3000"]
    assert estimated_seconds(11, 1, 3000) < WORK_BUDGET_S  # a small high-precision table runs without --force
    assert main(argv) == 0 and len(capsys.readouterr().out.splitlines()) == 12


def test_import_does_not_import_sympy_or_scipy():
    """``import higsym`` stays light: no SymPy, and none of scipy's subpackages (numba, when installed,
    imports the scipy package root itself, 13 ms; scipy.special, .linalg, .optimize, .signal, ... load on first use)."""
    code = ("import sys, higsym; print('sympy' in sys.modules, "
            "[m for m in sys.modules if m.startswith('scipy.') and not m.startswith(('scipy._', 'scipy.version', "
            "'scipy.__config__'))])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "[]"]


def test_verify_quick_prints_the_table(capsys):
    assert main(["verify", "--quick"]) == 0
    out = capsys.readouterr().out
    assert "float64 vs quadrature" in out and "FAILED" not in out
    sim = next(line for line in out.splitlines() if line.startswith("float64 vs simulator"))
    assert sim.rstrip().endswith("skipped") and "0.000e+00" not in sim


TABLE = ["table", "--alpha", "0.68", "--omega-h", "1", "--k-h", "1", "--omega", "100", "--n-max", "5"]


def _cli(*argv, cwd=None, timeout=None):
    return subprocess.run([sys.executable, "-m", "higsym.cli", *argv], capture_output=True, text=True, cwd=cwd,
                          timeout=timeout)


def test_table_format_follows_the_output_extension(tmp_path):
    assert main([*TABLE, "-o", str(tmp_path / "h.tex")]) == 0
    assert "\\begin{tabular}" in (tmp_path / "h.tex").read_text()
    assert main([*TABLE, "-o", str(tmp_path / "h.json")]) == 0
    assert (tmp_path / "h.json").read_text().lstrip().startswith("{")
    proc = _cli(*TABLE, "-o", str(tmp_path / "g.tex"), "--format", "csv")
    assert proc.returncode == 2 and "does not match" in proc.stderr and not (tmp_path / "g.tex").exists()


@pytest.mark.parametrize("target,word", [("/proc/h.csv", "/proc/h.csv"), ("/no/such/folder/h.csv", "/no/such/folder")])
def test_os_errors_are_one_line_naming_the_users_path(target, word):
    proc = _cli(*TABLE, "-o", target)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and word in lines[0]
    assert ".h.csv." not in lines[0] and "Traceback" not in proc.stderr  # no temporary name


def test_reproduce_refuses_a_file_or_a_foreign_folder(tmp_path):
    (tmp_path / "f").write_text("x")
    proc = _cli("reproduce", "--out", str(tmp_path / "f"))
    assert proc.returncode == 2 and "is a file" in proc.stderr
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "mine.txt").write_text("keep")
    proc = _cli("reproduce", "--out", str(tmp_path / "d"))
    assert proc.returncode == 2 and "not empty" in proc.stderr and (tmp_path / "d" / "mine.txt").exists()


def test_reproduce_clears_what_an_earlier_run_wrote(tmp_path):
    import json

    from higsym.paper._folder import prepare as _prepare

    out = tmp_path / "out"
    out.mkdir()
    (out / "01_higs.ipynb").write_text("{}")
    (out / "manifest.json").write_text(json.dumps({"executed notebooks": ["01_higs.ipynb"]}))
    _prepare(out)
    assert list(out.iterdir()) == []


def test_messages_show_plain_numbers():
    import numpy as np

    from higsym import FractionalHIGS

    with pytest.raises(ValueError) as info:
        FractionalHIGS(0.5, np.float64(-1.0), 1.0)
    assert "np.float64" not in str(info.value) and "-1.0" in str(info.value)



# --- the reset elements and the CgLps in harmonics/table (issue 21) ---------------------------------

def test_harmonics_of_the_clegg_integrator_and_the_cglps(capsys):
    import numpy as np

    assert main(["harmonics", "--element", "clegg", "--omega-i", "2", "--omega", "4", "--n-max", "3"]) == 0
    rows = [line.split(",") for line in capsys.readouterr().out.splitlines()[1:]]
    N1 = complex(float(rows[0][2]), float(rows[0][1]))
    assert abs(N1 - 2 * (1 + 4j / np.pi) / 4j) < 1e-15   # (1 + 4j/pi)*omega_i/(j*omega)
    assert main(["harmonics", "--element", "reset-cglp", "--gamma-r", "0.2", "--omega-c", "50", "--omega", "50",
                 "--n-max", "1"]) == 0
    assert abs(float(capsys.readouterr().out.splitlines()[1].split(",")[3]) - 1) < 1e-12   # unit gain at omega_c
    assert main(["harmonics", "--element", "higs-cglp", "--alpha", "1", "--omega-c", "50", "--omega", "50",
                 "--n-max", "1"]) == 0
    assert abs(float(capsys.readouterr().out.splitlines()[1].split(",")[3]) - 1) < 1e-12


@pytest.mark.parametrize("argv, word", [
    (["harmonics", "--element", "gfore", "--omega-r", "1", "--gamma-r", "-1", "--omega", "1", "--n-max", "3"],
     "gamma_r"),
    (["harmonics", "--element", "clegg", "--omega-i", "1", "--alpha", "1", "--omega", "1", "--n-max", "3"],
     "does not apply"),
    (["harmonics", "--element", "fore", "--omega", "1", "--n-max", "3"], "--omega-r is required"),
    (["harmonics", "--element", "cglp", "--omega", "1", "--n-max", "3"], "element must be one of"),
    (["table", "--element", "reset-cglp", "--gamma-r", "0", "--omega-c", "1", "--ratio-r", "0.5", "--omega", "1",
      "--n-max", "3"], "ratio_r"),
    (["table", "--element", "higs-cglp", "--alpha", "1", "--omega-c", "1", "--omega", "1", "--n-max", "3",
      "--dps", "30"], "--dps"),
])
def test_element_refusals_are_one_line_exit_2(argv, word, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert word in err and err.count("\n") == 1 and "Traceback" not in err


def test_table_of_a_reset_element_to_a_file(tmp_path):
    out = tmp_path / "fore.csv"
    assert main(["table", "--element", "fore", "--omega-r", "2", "--omega", "1", "3", "--n-max", "5", "-o",
                 str(out)]) == 0
    assert "FORE" in out.read_text()


def test_an_interrupt_is_one_line_and_status_130(monkeypatch, capsys):
    """Ctrl-C during a command (here: gamma's solve) prints one line, no traceback, and exits 130."""
    import higsym.cli as cli

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    parser = cli.build_parser()
    ns = parser.parse_args(["gamma", "--alpha", "1", "--omega-h", "1", "--k-h", "1", "--omega", "1"])
    monkeypatch.setattr(cli, "build_parser", lambda: type("P", (), {"parse_args": lambda self, a: ns})())
    monkeypatch.setattr(ns, "func", interrupted)
    assert cli.main(["gamma"]) == 130
    err = capsys.readouterr().err
    assert err == "higsym: interrupted\n"
