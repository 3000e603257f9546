"""Retardation functions K(t) (the cosine transform of B - B_inf), their truncation time and the Ogilvie
relations back to A(omega); the memory's frequency response K^(i omega) and the significant couplings.

docs/theory/radiation_memory.md.
"""

from __future__ import annotations

import math

import numpy as np

from hydro.timedomain.memory.defaults import COUPLING_THRESHOLD, ENVELOPE_EPS, N_TAIL, TAPER_FRACTION, UPSAMPLE
from hydro.timedomain.memory.spectrum import TailModel, _check_grid, _filon, _spectrum, fit_tail

# ======================================================================================= kernels (cosine transform)
def _band_kernel(omega, dB2, t):
    """(2/pi) int_0^w_max (B - B_inf) cos(w t) dw: low-frequency model + spline-refined data, exact Filon rule.
    dB2 (n_omega, m) -> (n_t, m)."""
    W, F = _spectrum(omega, dB2)
    return (2.0 / math.pi) * _filon(W, F, t)


def _kernel(omega, dB, tail, t):
    """Full K(t) (untapered) for B - B_inf = dB (n_omega, 5, 5): band part + tail part, (n_t, 5, 5)."""
    t = np.asarray(t, float).ravel()
    Kb = _band_kernel(omega, np.asarray(dB, float).reshape(omega.size, 25), t).reshape(t.size, 5, 5)
    return Kb + tail.kernel(t)


def _taper(t, t_max, fraction=TAPER_FRACTION):
    """Tukey window: 1 on [0, (1 - fraction) t_max], a half cosine to 0 at t_max, 0 beyond."""
    t = np.asarray(t, float)
    w = np.ones_like(t)
    t1 = (1.0 - fraction) * t_max
    m = t > t1
    if fraction > 0:
        w[m] = 0.5 * (1.0 + np.cos(np.pi * np.clip((t[m] - t1) / (t_max - t1), 0.0, 1.0)))
    w[t > t_max] = 0.0
    return w


def _internal_time(omega, t_max):
    """Uniform t grid for the Ogilvie transforms: 40 samples per period of the highest grid frequency."""
    dt = math.pi / (20.0 * omega[-1])
    n = int(math.ceil(t_max / dt))
    return np.linspace(0.0, n * dt, n + 1)


def truncation_time(omega, B, B_inf, tail=None, eps=ENVELOPE_EPS, couplings=None):
    """t_max chosen from the data: the last time at which |K_ij(t)| > eps max_t |K_ij| for any selected coupling
    (default: every coupling with max|K_ij| > COUPLING_THRESHOLD of the largest), divided by (1 - TAPER_FRACTION)
    so that the taper starts after the decay; at least 10 periods of omega_max and at most T_cap = 2 pi/omega_min
    (memory slower than the longest period of the grid is not resolved by the data)."""
    w = _check_grid(omega, B)
    dB = np.asarray(B, float) - np.asarray(B_inf, float)[None]
    tail = fit_tail(w, dB) if tail is None else tail
    T_cap = 2 * math.pi / w[0]
    t = _internal_time(w, T_cap)
    K = np.abs(_kernel(w, dB, tail, t)).reshape(t.size, 25)
    scale = K.max(axis=0)
    sel = np.zeros(25, bool)
    if couplings is None:
        sel[:] = scale > COUPLING_THRESHOLD * scale.max()
    else:
        for i, j in couplings:
            sel[5 * i + j] = True
    t_last = 0.0
    for c in np.flatnonzero(sel):
        above = np.flatnonzero(K[:, c] > eps * scale[c])
        if above.size:
            t_last = max(t_last, t[above[-1]])
    return float(min(T_cap, max(t_last / (1.0 - TAPER_FRACTION), 10.0 * 2 * math.pi / w[-1])))


def retardation_functions(omega, B, B_inf, t, tail=None, t_max=None, taper=True, return_info=False):
    """Retardation functions K(t) = (2/pi) int_0^inf (B(w) - B_inf) cos(w t) dw, (n_t, 5, 5).

    B - B_inf is represented (docs/theory/radiation_memory.md, 2) by
      (i) the data, refined by a cubic spline (factor UPSAMPLE) and integrated exactly as a piecewise-linear function
          (Filon), on [omega_0, omega_max];
      (ii) below omega_0 a power law matched in value and log-slope (data tending to zero like a power) or else an
          even quadratic matched in value and slope;
      (iii) above omega_max the TailModel c1 (w_max/w)^p + c2 (w_max/w)^(p+2) (`tail`, default fit_tail on the last
          N_TAIL points), integrated exactly.
    Truncation: t_max from truncation_time unless given; with `taper`, a cosine taper over the last TAPER_FRACTION
    of [0, t_max] and zero beyond. return_info adds a dict (t_max, taper_start, tail, T_cap)."""
    w = _check_grid(omega, B)
    dB = np.asarray(B, float) - np.asarray(B_inf, float)[None]
    t = np.asarray(t, float)
    tail = fit_tail(w, dB) if tail is None else tail
    if t_max is None:
        t_max = truncation_time(w, B, B_inf, tail)
    K = _kernel(w, dB, tail, t.ravel()).reshape(t.shape + (5, 5))
    if taper:
        K = K * _taper(t, t_max)[..., None, None]
    if return_info:
        return K, {"t_max": t_max, "taper_start": (1 - TAPER_FRACTION) * t_max, "tail": tail,
                   "T_cap": 2 * math.pi / w[0]}
    return K


def ogilvie_added_mass(omega, K, t, A_inf, D=None):
    """Ogilvie: A(w) = A_inf + D/w^2 - (1/w) int_0^t_end K(t) sin(w t) dt, K sampled on t (piecewise linear,
    integrated exactly). K (n_t, ...) -> (n_omega, ...)."""
    w = np.atleast_1d(np.asarray(omega, float))
    S = _filon(np.asarray(t, float), np.asarray(K, float), w, "sin")
    S = S / w.reshape((-1,) + (1,) * (S.ndim - 1))
    out = np.asarray(A_inf, float)[None] - S
    if D is not None:
        out = out + np.asarray(D, float)[None] / (w**2).reshape((-1,) + (1,) * (S.ndim - 1))
    return out


def memory_frequency_response(omega, A, B, A_inf, B_inf, D=None):
    """K^(i w) = (B - B_inf) + i w (A - A_inf - D/w^2) on the grid, (n_omega, 5, 5) complex."""
    w = np.asarray(omega, float)[:, None, None]
    A = np.asarray(A, float)
    dA = A - np.asarray(A_inf, float)[None]
    if D is not None:
        dA = dA - np.asarray(D, float)[None] / w**2
    return (np.asarray(B, float) - np.asarray(B_inf, float)[None]) + 1j * w * dA


def significant_couplings(Khat, threshold=COUPLING_THRESHOLD):
    """Couplings (i, j) with max|K^_ij| >= threshold sqrt(max|K^_ii| max|K^_jj|) (a dimensionless ratio: F_i v_j
    over the geometric mean of the two diagonal powers); diagonal terms with a non-zero memory always count."""
    m = np.abs(Khat).max(axis=0)
    d = np.diag(m)
    out = []
    for i in range(5):
        for j in range(5):
            if i == j:
                ok = d[i] > 1e-12 * max(d.max(), 1e-300)
            else:
                ok = d[i] > 0 and d[j] > 0 and m[i, j] >= threshold * math.sqrt(d[i] * d[j])
            if ok:
                out.append((i, j))
    return out
