"""The paper's figures (the old path): their names, re-exported from :mod:`higsym.paper.plots` (their home).
"""

from __future__ import annotations

from .paper.plots import (
    CLOSED_LOOP_ALPHAS,
    FIGURES,
    SINGLE_ALPHAS,
    bode,
    fig_closed_loop_sensitivity,
    fig_fr_higs_freq,
    fig_frhigs_imp,
    fig_harmonic_decay,
    fig_harmonics,
    fig_higs,
    fig_higs_freq,
    fig_loop_circle,
    fig_loop_step,
    fig_sector,
    fig_single,
    fig_third,
    fig_vary_alpha,
    paper_data,
)

__all__ = ["FIGURES", "SINGLE_ALPHAS", "CLOSED_LOOP_ALPHAS", "paper_data", "bode", "fig_higs", "fig_higs_freq",
           "fig_single", "fig_sector", "fig_fr_higs_freq", "fig_frhigs_imp", "fig_harmonics", "fig_third",
           "fig_vary_alpha", "fig_harmonic_decay", "fig_loop_step", "fig_loop_circle",
           "fig_closed_loop_sensitivity"]
