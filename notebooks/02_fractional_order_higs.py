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
# # 02 The fractional-order HIGS (Section III.A-B)
#
# Integrator mode `du/dt = omega_h*D^{1-alpha}(e)` (eq. `eq.FrHIGSSS`). Each step of the
# derivation below is a function of `higsym.symbolic`; the notebook only displays them.

# %%
import mpmath
import sympy as sp
from IPython.display import Math, display

from higsym import FractionalHIGS
from higsym.paper import plots
from higsym.symbolic import harmonics as sh
from higsym.symbolic import model, switching

# %% [markdown]
# Eq. `Frsin`: the fractional derivative of the sine input, and the integrator-mode output
# obtained by integrating the rate from the zero crossing (first line of eq. `eq.Fr HIGS TD`):

# %%
display(Math(r"D^{q}[\hat e \sin\omega t] = " + sp.latex(model.fractional_derivative_of_sine())))
display(Math(r"u_I(\tau) = " + sp.latex(model.integrator_output())))
display(Math(r"u_G(\tau) = " + sp.latex(model.gain_output())))

# %% [markdown]
# The switching equation, eq. `eq:gamma calc`, and its solution by the half-angle substitution
# (eq. `eq:gamma`), with `K = P sin(phi)` and `Q = k_h e_hat - P cos(phi)`:

# %%
eq = switching.switching_equation()
display(Math(sp.latex(eq.lhs) + " = " + sp.latex(eq.rhs)))
display(Math(r"\tan(\gamma/2) \in " + sp.latex(switching.solve_half_angle())))
display(Math(r"\gamma = " + sp.latex(switching.gamma_closed_form())))

# %% [markdown]
# The regimes. At the rising zero crossing the third condition of `F_2` reads (simplified):

# %%
display(Math(sp.latex(switching.gain_regime_condition())))
display(Math(r"\omega_b = " + sp.latex(switching.regime_boundary_frequency())))

# %% [markdown]
# Below `omega_b` the model stays in the gain mode, `u = k_h e` (eq. `eq:gamma` as printed
# then gives a negative angle); above it the output is eq. `eq.Fr HIGS TD`. Half-wave symmetry,
# so even harmonics vanish:

# %%
print(model.half_wave_symmetry(), sh.harmonics_vanish_for_even_n().T)

# %% [markdown]
# The harmonic coefficients for `n = 1` (eq. `a1b1`, normalized by docs/conventions.md: twice the printed
# `1/T` form) and for odd `n >= 3` (eq. `eq:anbn`):

# %%
a1, b1 = sh.coefficients_direct(1)
display(Math("a_1 = " + sp.latex(a1)))
display(Math("b_1 = " + sp.latex(b1)))
an, bn = sh.coefficients_reduced()
display(Math("a_n = " + sp.latex(an)))

# %% [markdown]
# The numbers: the float64 path against the mpmath path at the paper's design point (mpmath
# numbers print at mpmath's global precision, so `mpmath.nstr` shows all the digits computed).

# %%
m = FractionalHIGS("0.68", 1, 1)
print("gamma(100) =", mpmath.nstr(m.switching_angle(100, dps=40), 40), "(40 digits)")
print("N_1(100)   =", m.describing_function(100.0), "(float64)")
print("N_1(100)   =", mpmath.nstr(m.describing_function(100, dps=30), 30), "(30 digits)")

# %% [markdown]
# Figs. `fig:single` and `fig:sectore` (from the simulator), and `fig.Fr HIGS freq` (closed
# form; dots mark the regime boundary `omega_b`).

# %%
plots.fig_single();

# %%
plots.fig_sector();

# %%
plots.fig_fr_higs_freq();
