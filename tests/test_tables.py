"""Harmonic tables: formats, metadata, digits, atomic writing; sweeps on executors."""

import json

import mpmath
import numpy as np
import pytest

from higsym import FractionalHIGS, coefficients
from higsym.cli import main
from higsym.harmonics import harmonic_range
from higsym.sweeps import sweep
from higsym.tables import COLUMNS, MAX_N, harmonic_table

M = FractionalHIGS("0.68", 1, 1)


def _data_rows(csv_text):
    lines = [ln for ln in csv_text.splitlines() if not ln.startswith("#")]
    return lines[0], [ln.split(",") for ln in lines[1:]]


def test_csv_has_metadata_then_the_column_row():
    text = harmonic_table(M, 100.0, 9).to_csv()
    comments = [ln for ln in text.splitlines() if ln.startswith("#")]
    assert any("FractionalHIGS" in c for c in comments) and any("convention" in c for c in comments)
    assert any("higsym" in c for c in comments) and any('"alpha": "0.68"' in c for c in comments)
    head, rows = _data_rows(text)
    assert head == ",".join(COLUMNS)
    assert [int(r[0]) for r in rows] == [1, 3, 5, 7, 9]
    a, b = harmonic_range("0.68", 1, 1, [1, 3, 5, 7, 9], [100.0])  # the table's route: the recurrence
    np.testing.assert_array_equal([float(r[1]) for r in rows], a[:, 0])  # all 17 digits kept
    np.testing.assert_array_equal([float(r[2]) for r in rows], b[:, 0])
    a, b = coefficients("0.68", 1, 1, [1, 3, 5, 7, 9], 100.0)  # and the direct kernel, to rounding
    np.testing.assert_allclose([float(r[1]) for r in rows], a, rtol=1e-14)


def test_table_to_n_10001_float64_and_mpmath_agree():
    t64 = harmonic_table(M, 100.0, MAX_N)
    assert len(t64.rows) == 5001 and t64.rows[-1][1] == 10001
    tmp = harmonic_table(M, 100.0, MAX_N, dps=25)
    n1 = abs(t64.rows[0][4])
    for r64, rmp in zip(t64.rows[::250], tmp.rows[::250]):
        assert abs(r64[2] - float(rmp[2])) <= 1e-12 * n1 and abs(r64[3] - float(rmp[3])) <= 1e-12 * n1


def test_many_frequencies_add_an_omega_column_and_even_rows():
    t = harmonic_table(M, [10.0, 100.0], 4, even=True)
    head, rows = _data_rows(t.to_csv())
    assert head == "omega," + ",".join(COLUMNS)
    expected = [(10.0, n) for n in (1, 2, 3, 4)] + [(100.0, n) for n in (1, 2, 3, 4)]
    assert [(float(r[0]), int(r[1])) for r in rows] == expected
    assert all(float(r[2]) == 0 and float(r[3]) == 0 for r in rows if int(r[1]) % 2 == 0)


def test_json_latex_and_dataframe():
    t = harmonic_table(M, 100.0, 5, dps=30)
    data = json.loads(t.to_json())
    assert data["columns"] == list(COLUMNS) and data["metadata"]["arithmetic"] == "mpmath, 30 digits"
    with mpmath.workdps(30):
        a1, _ = coefficients("0.68", 1, 1, 1, 100, dps=30)
        assert abs(mpmath.mpf(data["rows"][0][1]) - a1) <= mpmath.mpf("1e-29") * abs(a1)
    tex = t.to_latex()
    assert r"\toprule" in tex and r"\midrule" in tex and r"\bottomrule" in tex and tex.count(r"\\") == 4
    pd = pytest.importorskip("pandas")
    df = harmonic_table(M, 100.0, 5).to_dataframe()
    assert isinstance(df, pd.DataFrame) and list(df.columns) == list(COLUMNS) and df.attrs["model"] == "FractionalHIGS"


def test_cli_table_writes_atomically(tmp_path, capsys):
    out = tmp_path / "t.json"
    assert main(["table", "--alpha", "0.68", "--omega-h", "1", "--k-h", "1", "--omega", "100", "200",
                 "--n-max", "11", "--format", "json", "-o", str(out)]) == 0
    data = json.loads(out.read_text())
    assert len(data["rows"]) == 12 and data["columns"][0] == "omega"
    assert [p.name for p in tmp_path.iterdir()] == ["t.json"]


@pytest.mark.parametrize("extra,word", [
    (["--format", "xlsx"], "format"),
    (["--n-max", "10002"], "n_max"),
    (["-o", "/nonexistent-dir/t.csv"], "nonexistent-dir"),
    (["--dps", "0"], "dps"),
])
def test_cli_table_bad_input(tmp_path, capsys, extra, word):
    argv = ["table", "--alpha", "0.5", "--omega-h", "1", "--k-h", "1", "--omega", "2"] + extra
    if "--n-max" not in extra:
        argv += ["--n-max", "5"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and word in err[0] and "Traceback" not in err[0]


def test_write_refuses_unknown_suffix_and_leaves_nothing(tmp_path):
    t = harmonic_table(M, 100.0, 3)
    with pytest.raises(ValueError, match="format"):
        t.write(tmp_path / "t.xlsx")
    assert list(tmp_path.iterdir()) == []


GRID = dict(alpha=[0.2, 0.68, 1.0], omega_h=[1.0, 3.0], k_h=[1.0])
OMEGA = np.logspace(-2, 3, 7)
N = np.arange(1, 12, 2)[:, None]


def test_sweep_serial_equals_direct_evaluation_and_process_pool():
    s = sweep(n=N, omega=OMEGA, executor="serial", **GRID)
    assert s.values.shape == (3, 2, 1, 6, 7)
    np.testing.assert_array_equal(s.values[1, 1, 0], FractionalHIGS(0.68, 3.0, 1.0).hosidf(N, OMEGA))
    p = sweep(n=N, omega=OMEGA, **GRID)
    np.testing.assert_array_equal(p.values, s.values)


def test_sweep_on_a_local_dask_cluster_is_identical_to_serial():
    distributed = pytest.importorskip("distributed")
    serial = sweep(n=N, omega=OMEGA, executor="serial", **GRID)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        remote = sweep(n=N, omega=OMEGA, executor=client.get_executor(), **GRID)
    np.testing.assert_array_equal(remote.values, serial.values)


def test_sweep_bad_input():
    with pytest.raises(ValueError, match="alpha"):
        sweep(alpha=[1.5], omega=1.0, executor="serial")
    with pytest.raises(TypeError, match="executor"):
        sweep(alpha=[0.5], omega=1.0, executor=42)


def test_empty_frequency_lists_are_refused_by_name():
    from higsym import FractionalHIGS
    from higsym.sweeps import sweep

    with pytest.raises(ValueError, match="omega must hold at least one"):
        harmonic_table(FractionalHIGS(0.5, 1, 1), [], 5)
    with pytest.raises(ValueError, match="omega must hold at least one"):
        sweep(alpha=[0.5], omega=[], executor="serial")
    with pytest.raises(ValueError, match="n must hold at least one"):
        sweep(alpha=[0.5], n=[], omega=[1.0], executor="serial")


# --- the work budget: harmonic_table has the command line's, force=True lifts it -----------------------------

class _Recording:
    """An element that records each ``hosidf_grid`` call and answers zeros: the work itself is not the point."""

    def __init__(self):
        self.calls = 0

    def hosidf_grid(self, ns, omegas, dps):
        self.calls += 1
        return np.zeros((len(ns), len(omegas)), dtype=complex)


@pytest.mark.parametrize("omega, n_max, dps, words", [
    ([10.0], 10001, 10000, ("n_max = 10001", "1 frequency", "dps = 10000")),   # the request: hours
    (list(range(1, 401)), 10001, None, ("n_max = 10001", "400 frequencies", "float64")),
])
def test_harmonic_table_refuses_the_cli_budget_before_any_work_and_force_lifts_it(omega, n_max, dps, words, capsys):
    from higsym._params import WORK_BUDGET_S
    from higsym.tables import check_table_work, estimated_seconds

    element = _Recording()
    seconds = estimated_seconds((n_max + 1) // 2, len(omega), dps)
    assert seconds > WORK_BUDGET_S
    with pytest.raises(ValueError) as info:
        harmonic_table(element, omega, n_max, dps)
    message = str(info.value)
    assert all(w in message for w in words) and f"budget {WORK_BUDGET_S:g} s" in message and "force=True" in message
    assert f"about {seconds:.3g} s" in message
    assert element.calls == 0  # refused before any harmonic was computed
    # the command line's twin refuses the same request with the same estimate, in its options' words
    argv = ["table", "--alpha", "0.68", "--omega-h", "1", "--k-h", "1", "--omega", *map(str, omega),
            "--n-max", str(n_max)] + ([] if dps is None else ["--dps", str(dps)])
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert f"about {seconds:.3g} s" in err and "--force" in err and f"--n-max {n_max}" in err
    with pytest.raises(ValueError, match="force=True"):
        check_table_work(n_max, len(omega), dps)  # the one definition both use
    if dps is None or dps <= 50:  # rows of zeros, cheap: the guard is lifted, the table built
        t = harmonic_table(element, omega, n_max, dps, force=True)
        assert element.calls == 1 and len(t.rows) == len(omega) * ((n_max + 1) // 2)


def test_a_table_under_the_budget_needs_no_force():
    from higsym.tables import check_table_work

    element = _Recording()
    assert check_table_work(11, 1, 3000) < 120
    assert len(harmonic_table(element, 100.0, 11, 3000).rows) == 6 and element.calls == 1
