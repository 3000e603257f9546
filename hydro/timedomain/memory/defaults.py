"""The documented defaults of the fluid-memory fit (docs/theory/radiation_memory.md)."""

# --- documented defaults -------------------------------------------------------------------------------------------
COUPLING_THRESHOLD = 1e-3   # a coupling is negligible if max|K^_ij| < 1e-3 sqrt(max|K^_ii| max|K^_jj|)
N_TAIL = 12                 # high-frequency points used for the tail model of B (and the B_inf fit)
TAIL_EXPONENTS = (1.2, 1.4, 1.6, 1.8, 2.0, 2.25, 2.5, 3.0, 3.5, 4.0)   # candidate p of the tail model
PREFERRED_EXPONENT = 2.0    # Re K^ = -K'(0)/w^2 + K'''(0)/w^4 - ...: p = 2 unless another p halves the residual
ENVELOPE_EPS = 1e-4         # t_max: |K_ij(t)| stays below 1e-4 max|K_ij| afterwards (or the cap 2 pi/omega_min)
TAPER_FRACTION = 0.2        # cosine (Tukey) taper over the last 20 % of [0, t_max]
UPSAMPLE = 4                # B is refined by a cubic spline (factor 4) before the piecewise-linear Filon rule
SIGNIFICANT_IMPROVEMENT = 0.5   # an extra term (B_inf, D) is kept if it at least halves the Ogilvie residual
POLE_FLOOR = 0.1            # identified poles satisfy |p| >= 0.1 omega_min
REDUCTION_RTOL = 1e-4       # balanced truncation: each coupling's response may change by 1e-4 of its own largest size
