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
# # 06 Harmonic tables to high order
#
# `higsym.tables` exports `a_n, b_n, |N_n|` and the phase of `N_n` for odd `n` up to 10001, in
# float64 or at any precision, as CSV (with a metadata header), JSON, LaTeX or a DataFrame.

# %%
import tempfile
from pathlib import Path

from higsym import FractionalHIGS, GeneralizedHIGS
from higsym.paper import plots
from higsym.tables import harmonic_table

# %%
t = harmonic_table(FractionalHIGS("0.68", 1, 1), 100.0, 10001)
with tempfile.TemporaryDirectory() as tmp:
    for ext in ("csv", "json", "tex"):
        t.write(Path(tmp) / f"harmonics.{ext}")
        print(ext, (Path(tmp) / f"harmonics.{ext}").stat().st_size, "bytes")
print(t.to_csv()[:900])

# %% [markdown]
# At 40 digits, and for the generalized HIGS:

# %%
print(harmonic_table(FractionalHIGS("0.68", 1, 1), "100", 7, dps=40).to_csv().split("n,a_n")[1])
print(harmonic_table(GeneralizedHIGS(0.68), 100.0, 7).to_latex())

# %%
try:
    df = t.to_dataframe()
    print(df.tail())
except ImportError as exc:
    print(exc)

# %%
plots.fig_harmonic_decay();
