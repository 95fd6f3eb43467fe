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
# # 03 Errata
#
# Each equation of the paper is read from its LaTeX source (`higsym.symbolic.paper`) and compared with
# the derivation (`higsym.symbolic.errata`); a discrepancy is shown with its correction and a witness:
# the printed value, the value derived from the model, and the simulator's value.

# %%
from IPython.display import Markdown, Math, display

from higsym.symbolic import errata

# %%
for e in errata.find_errata():
    display(Markdown(f"### Eq. ({e.label})\n\n{e.cause}"))
    display(Markdown("**printed**"))
    display(Math(e.printed))
    display(Markdown("**corrected**"))
    display(Math(e.corrected))
    display(Markdown("**witness**: " + ", ".join(f"{k} = {v}" for k, v in e.witness.items())))

# %% [markdown]
# The paper's numerical and qualitative claims, checked:

# %%
for c in errata.check_claims():
    print(("holds  " if c.holds else "FAILS  ") + c.claim, "| printed:", c.printed, "| computed:", c.computed)

# %% [markdown]
# Equations that agree with the derivation:

# %%
errata.agreements()
