"""Hypothesis strategies over the whole valid parameter range and every regime."""

from hypothesis import strategies as st

alphas = st.one_of(st.sampled_from([0.0, 1e-9, 0.05, 0.5, 1 - 1e-9, 1.0]),
                   st.floats(0.0, 1.0, allow_nan=False))
log_pos = lambda lo, hi: st.floats(lo, hi, allow_nan=False).map(lambda x: 10.0 ** x)  # noqa: E731
omega_hs = log_pos(-3, 3)
k_hs = log_pos(-3, 3)
omegas = log_pos(-6, 6)
params = st.tuples(alphas, omega_hs, k_hs, omegas)
