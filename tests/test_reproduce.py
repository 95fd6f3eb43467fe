"""The main job writes its files, non-empty, and the figure data hold the expected curve."""

import csv

import numpy as np

from higsym.cli import main


def test_reproduce_writes_results(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["reproduce", "--out", str(out)]) == 0
    names = {"describing_function.csv", "harmonics_alpha0.68_omega100.csv", "fig_Fr_HIGS_freq.png",
             "fig_Fr_HIGS_freq.pdf", "errata.md", "errata.json", "index.md"}
    assert names <= {p.name for p in out.iterdir()}
    assert all((out / n).stat().st_size > 0 for n in names)
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporary leftovers
    rows = [r for r in csv.DictReader(open(out / "describing_function.csv")) if float(r["alpha"]) == 1.0]
    phase_hi = float(rows[-1]["phase_deg"])  # omega = 1e3: within 0.1 degree of -38.15
    assert abs(phase_hi + 38.15) < 0.1
    assert len(capsys.readouterr().out.strip().splitlines()) == 5  # one progress line per step
    assert np.isfinite(float(rows[0]["abs_N1"]))
