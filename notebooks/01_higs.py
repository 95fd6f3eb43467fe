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
# # 01 The HIGS (Section II)
#
# The hybrid integrator-gain system of eq. `eq.HIGSSS`: integrator mode `du/dt = omega_h*e`
# inside the sector `F = {e*u >= u^2/k_h}`, gain mode `u = k_h*e` on its boundary. In higsym it
# is `FractionalHIGS` with `alpha = 1` (`higsym.HIGS`). Its describing function, eq. `HDF`, is
# derived here from the model rather than copied.

# %%
import numpy as np
import sympy as sp

from higsym import HIGS
from higsym.paper import plots
from higsym.symbolic import harmonics as sh
from higsym.symbolic.symbols import gamma, k_h, omega, omega_h

# %% [markdown]
# The describing function at `alpha = 1`, from the integral of the four-interval output
# (eqs. `eq:anbn`, `a1b1`, normalized as docs/conventions.md says), with `gamma` kept as a symbol:

# %%
N1 = sh.describing_function_alpha1()
N1

# %% [markdown]
# Eq. `HDF` with its misprint corrected (a `j` is missing before `(e^{-2j gamma} - 1)` in the
# gain term; see notebook 03) is the same function:

# %%
w = sp.Symbol("omega", positive=True)
gap = (N1 - sh.hdf_corrected().subs(w, omega)).subs({omega_h: 1, k_h: 1, omega: 2, gamma: sp.Rational(7, 5)})
assert abs(complex(sp.N(gap, 30))) < 1e-25
sp.N(gap, 30)

# %% [markdown]
# Far above the cut-off, `gamma -> pi` and `N_1 -> (omega_h/(j*omega))*(1 + 4j/pi)`: the
# famous phase of `-38.15` degrees.

# %%
m = HIGS(1.0, 1.0)
print("phase at omega = 1e6:", np.degrees(np.angle(m.describing_function(1e6))), "deg")
print("-90 + atan(4/pi)   :", -90 + np.degrees(np.arctan(4 / np.pi)), "deg")

# %% [markdown]
# Fig. `fig.HIGS`: the response to `sin t + 0.7 sin 3t` from the time-domain simulator (the
# region logic of the model, route 3), with the gain modes shaded.

# %%
plots.fig_higs();

# %% [markdown]
# Fig. `fig.HIGS freq`: the describing function for varied `omega_h` and `k_h`.

# %%
plots.fig_higs_freq();
