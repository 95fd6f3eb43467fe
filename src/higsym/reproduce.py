"""``higsym reproduce``: regenerate the paper's frequency-domain results into a folder.

Writes, with one progress line per step: the describing-function tables of the HIGS and
of the fractional-order HIGS (CSV), a harmonic table at the paper's design point, the
Bode plot of the describing function for the paper's alphas (PNG and PDF), the errata
report (Markdown and JSON) and an
``index.md`` linking them. Files are written to a temporary name and renamed, so an error
leaves no partial file.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from ._io import atomic_write as _atomic_write
from .model import FractionalHIGS
from .tables import harmonic_table

ALPHAS = (0.0, 0.1, 0.2, 0.4, 0.7, 0.9, 1.0)


def _csv(rows, header) -> bytes:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue().encode()


def main(out: str = "out") -> int:
    outdir = Path(out)
    outdir.mkdir(parents=True, exist_ok=True)
    w = np.logspace(-3, 3, 241)
    step = 0

    def progress(msg: str) -> None:
        nonlocal step
        step += 1
        print(f"[{step}] {msg}", flush=True)

    rows = []
    for a in ALPHAS:
        N = FractionalHIGS(a, 1.0, 1.0).describing_function(w)
        rows += [(a, f"{x:.17g}", f"{abs(v):.17g}", f"{np.degrees(np.angle(v)):.17g}") for x, v in zip(w, N)]
    _atomic_write(outdir / "describing_function.csv", _csv(rows, ["alpha", "omega", "abs_N1", "phase_deg"]))
    progress("describing_function.csv: N_1 for alpha in %s, omega_h = k_h = 1" % (ALPHAS,))

    harmonic_table(FractionalHIGS("0.68", 1, 1), 100, 101).write(outdir / "harmonics_alpha0.68_omega100.csv")
    progress("harmonics_alpha0.68_omega100.csv: odd n up to 101")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(6.4, 5.6))
    for a in ALPHAS:
        N = FractionalHIGS(a, 1.0, 1.0).describing_function(w)
        ax1.loglog(w, np.abs(N), label=f"alpha = {a:g}")
        ax2.semilogx(w, np.degrees(np.angle(N)))
    ax2.axhline(-38.15, color="k", lw=0.6, ls=":")
    ax1.set_ylabel("|N_1|")
    ax2.set_ylabel("phase of N_1 [deg]")
    ax2.set_xlabel("omega [rad/s]")
    ax1.legend(fontsize=7)
    ax1.set_title("Describing function of the fractional-order HIGS (omega_h = k_h = 1)")
    for ext in ("png", "pdf"):
        buf = io.BytesIO()
        fig.savefig(buf, format=ext, dpi=120)
        _atomic_write(outdir / f"fig_Fr_HIGS_freq.{ext}", buf.getvalue())
    plt.close(fig)
    progress("fig_Fr_HIGS_freq.png/.pdf: Fig. fig.Fr HIGS freq")

    from . import errata

    _atomic_write(outdir / "errata.md", errata.report("markdown").encode())
    _atomic_write(outdir / "errata.json", errata.report("json").encode())
    progress("errata.md, errata.json: the paper's misprints with witnesses")

    index = "\n".join([
        "# higsym: regenerated results", "",
        "![describing function](fig_Fr_HIGS_freq.png)", "",
        "- [describing_function.csv](describing_function.csv)",
        "- [harmonics_alpha0.68_omega100.csv](harmonics_alpha0.68_omega100.csv)",
        "- [fig_Fr_HIGS_freq.pdf](fig_Fr_HIGS_freq.pdf)",
        "- [errata.md](errata.md) ([json](errata.json))", "",
    ])
    _atomic_write(outdir / "index.md", index.encode())
    progress(f"index.md in {outdir}")
    return 0
