# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 04 The generalized HIGS (Section III.C)
#
# Architecture a: the fractional-order HIGS followed by `(1 + s/omega_r)^-(1-alpha)`;
# architecture b: `beta*HIGS + (1-beta)/(1 + s/omega_r)`.

# %%
import numpy as np
import sympy as sp
from IPython.display import Math, display

from higsym import GeneralizedHIGS, ParallelHIGS, cutoff_omega_h, simulated_harmonics
from higsym.architectures import alpha_for_phase, beta_for_phase, third_harmonic_curves
from higsym.paper import plots
from higsym.symbolic import architectures as sa

# %% [markdown]
# ## Cut-off tuning
# Section IV lists `omega_h = -, 0.874, 0.794, 0.716, 0.743, 0.874, 1` for
# `alpha = 0, 0.1, 0.2, 0.4, 0.7, 0.9, 1`. The definition that reproduces it: the cut-off
# frequency is where `gamma = pi/2` (the integrator branch meets `k_h e` at the input's peak).

# %%
display(Math(sp.latex(sa.cutoff_condition())))
display(Math(r"\omega_h = " + sp.latex(sa.cutoff_omega_h())))
for a, printed in zip((0, 0.1, 0.2, 0.4, 0.7, 0.9, 1), ("-", "0.874", "0.794", "0.716", "0.743", "0.874", "1")):
    print(f"alpha = {a:<4} omega_h = {cutoff_omega_h(a):.6f}   paper: {printed}")

# %% [markdown]
# At `alpha = 0` the element is the linear gain `min(omega_h, k_h)` at every frequency: it
# has no cut-off frequency, hence the paper's "-".
#
# ## Fig. `fig.FrHIGS Imp`

# %%
plots.fig_frhigs_imp();

# %% [markdown]
# ## The design point (-57 degrees at 100 rad/s)

# %%
pa = np.degrees(np.angle(GeneralizedHIGS(0.68).describing_function(100.0)))
pb = np.degrees(np.angle(ParallelHIGS(0.5).describing_function(100.0)))
print(f"architecture a, alpha = 0.68: {pa:.3f} deg;  alpha for -57 deg: {alpha_for_phase(-57, 100):.5f}")
print(f"architecture b, beta  = 0.5 : {pb:.3f} deg;  beta  for -57 deg: {beta_for_phase(-57, 100):.5f}")

# %% [markdown]
# ## Harmonics (Figs. `fig:harmonics`, `fig:3rd`) and the time-domain check

# %%
plots.fig_harmonics();

# %%
for model in (GeneralizedHIGS(0.68), ParallelHIGS(0.5)):
    sim = simulated_harmonics(model, 100.0, 7)
    ref = model.hosidf(np.arange(1, 8), 100.0)
    print(type(model).__name__, "simulated vs HOSIDF, n <= 7:", np.max(np.abs(sim.N - ref)) / abs(ref[0]), "* |N_1|")

# %%
plots.fig_third();

# %% [markdown]
# The paper says architecture a's third harmonic "is always less" than b's. At equal
# fundamental phase it is, except near the low-pass end at frequencies far above `omega_r`:

# %%
for w in (10.0, 100.0, 1000.0):
    c = third_harmonic_curves(w)
    ph, n3a, n3b = c.at_equal_phase()
    bad = ph[(n3a > n3b) & (ph > ph[0])]
    print(f"omega = {w:6g}: a > b for phases in", (round(bad.min(), 2), round(bad.max(), 2)) if bad.size else "none")
