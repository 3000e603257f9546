"""Fluid memory of the radiation forces for a Cummins-equation time-domain model (docs/theory/radiation_memory.md).

Conventions: complex amplitudes with e^{i omega t}; modes (sway, heave, roll, pitch, yaw); A(omega), B(omega) are
(n_omega, 5, 5) real arrays on an increasing frequency grid (rad/s), possibly non-symmetric and with B(omega) not
tending to zero (forward-speed strip theory). The time-domain radiation force is

    -F_rad = A_inf xdd + B_inf xd + C_speed x + mu(t),      mu(t) = int_0^t K(t - s) xd(s) ds,

    K(t) = (2/pi) int_0^inf (B(w) - B_inf) cos(w t) dw,
    K^(i w) = int_0^inf K(t) e^{-i w t} dt = (B(w) - B_inf) + i w (A(w) - A_inf - D/w^2),      C_speed = -D.

D/w^2 is the part of A(omega) that is not the Kramers-Kronig (Ogilvie) partner of B(omega): the forward-speed terms of
a strip theory (U/w^2 B33-type terms in A35, U^2/w^2 A22 in A66, ...) that behave like a frequency-independent
stiffness. It is estimated from the data (zero when the data are Kramers-Kronig consistent, e.g. at zero speed).

API
    estimate_infinite_frequency(omega, A, B, A_inf_hint=None, ...) -> InfiniteFrequencyEstimate (unpacks to A_inf, B_inf)
    retardation_functions(omega, B, B_inf, t, ...) -> K (n_t, 5, 5)
    ogilvie_added_mass(omega, K, t, A_inf, D=None) -> A(omega) from K(t)
    fit_state_space(omega, A, B, A_inf, B_inf, ...) -> RadiationStateSpace (Ar, Br, Cr; report())
    convolution_memory(K, dt, xd) -> mu (direct trapezoidal convolution, the reference)
    discretise(ss, dt, method="zoh") -> DiscreteRadiationStateSpace (exact ZOH / FOH stepping)
    build_memory(omega, A, B, A_inf_hint=None) -> RadiationStateSpace with .estimate (the two steps in one)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
from scipy.interpolate import CubicSpline

__all__ = ["MODES", "TailModel", "fit_tail", "InfiniteFrequencyEstimate", "estimate_infinite_frequency",
           "truncation_time",
           "retardation_functions", "ogilvie_added_mass", "memory_frequency_response", "CouplingFit",
           "RadiationStateSpace", "fit_state_space", "convolution_memory", "DiscreteRadiationStateSpace",
           "discretise", "significant_couplings", "build_memory"]

MODES = ("sway", "heave", "roll", "pitch", "yaw")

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


# =================================================================================================== quadrature
def _g(u):
    """(sin u - u cos u)/u^2, with its series for small u."""
    u = np.asarray(u, float)
    out = np.empty_like(u)
    small = np.abs(u) < 0.05
    us = u[small]
    out[small] = us / 3 - us**3 / 30 + us**5 / 840
    ub = u[~small]
    out[~small] = (np.sin(ub) - ub * np.cos(ub)) / ub**2
    return out


def _filon(x, f, s, kind="cos", chunk=1024):
    """int_{x0}^{xN} f(x) cos(s x) dx (or sin) for f piecewise linear on the nodes x: exact for the interpolant at any
    s (Filon's idea with linear pieces). f (n_x, ...), s (n_s,) -> (n_s, ...)."""
    x = np.asarray(x, float)
    f = np.asarray(f, float)
    shape = f.shape[1:]
    f2 = f.reshape(x.size, -1)
    h = np.diff(x)
    c = 0.5 * (x[1:] + x[:-1])
    fb = 0.5 * (f2[1:] + f2[:-1])
    df = 0.5 * (f2[1:] - f2[:-1])
    s = np.atleast_1d(np.asarray(s, float))
    out = np.empty((s.size, f2.shape[1]))
    for k0 in range(0, s.size, chunk):
        sk = s[k0:k0 + chunk]
        u = 0.5 * np.outer(sk, h)
        sc = np.sinc(u / np.pi) * h
        gg = _g(u) * h
        arg = np.outer(sk, c)
        if kind == "cos":
            out[k0:k0 + chunk] = (np.cos(arg) * sc) @ fb - (np.sin(arg) * gg) @ df
        else:
            out[k0:k0 + chunk] = (np.sin(arg) * sc) @ fb + (np.cos(arg) * gg) @ df
    return out.reshape((s.size,) + shape)


_ES_X = np.linspace(-4.5, 4.5, 181)
_ES_Y = np.exp(0.5 * np.pi * np.sinh(_ES_X))
_ES_W = (_ES_X[1] - _ES_X[0]) * 0.5 * np.pi * np.cosh(_ES_X) * _ES_Y


def _tail_integral(p: float, tau):
    """R_p(tau) = int_1^inf u^-p cos(tau u) du (p > 1, tau >= 0). The contour u = 1 + i y turns it into
    Re[i e^{i tau} int_0^inf (1 + i y)^-p e^{-tau y} dy], a smooth integral done by exp-sinh quadrature."""
    tau = np.atleast_1d(np.asarray(tau, float))
    out = np.empty(tau.size)
    zero = tau == 0.0
    out[zero] = 1.0 / (p - 1.0)
    tz = tau[~zero]
    base = (1.0 + 1j * _ES_Y) ** (-p) * _ES_W
    for k0 in range(0, tz.size, 2048):
        tk = tz[k0:k0 + 2048]
        I = np.exp(-np.outer(tk, _ES_Y)) @ base
        out[np.flatnonzero(~zero)[k0:k0 + 2048]] = (1j * np.exp(1j * tk) * I).real
    return out


# ================================================================================== spectrum model of B - B_inf
def _check_grid(omega, *arrays):
    w = np.asarray(omega, float)
    if w.ndim != 1 or w.size < 8 or not np.all(np.isfinite(w)) or np.any(w <= 0) or np.any(np.diff(w) <= 0):
        raise ValueError("omega must be an increasing 1D grid of at least 8 positive frequencies")
    for a in arrays:
        if a is not None and (np.shape(a)[0] != w.size or not np.all(np.isfinite(a))):
            raise ValueError("A, B must be finite arrays (n_omega, ...) on the frequency grid")
    return w


def _low_extension(omega, f):
    """Model of B - B_inf on [0, omega_0] per column: a power law c (w/omega_0)^q matched in value and log-slope at
    omega_0 when the first three values have one sign and q >= 0.5 (B tending to zero like a power, e.g. B33 ~ w of
    2D strip theory; q clipped to <= 6), else the even quadratic b0 + b2 w^2 matched in value and slope (Re K^ of a
    fast-decaying K is even in w; this also bounds the forward-speed growth U^2 B33/w^2 of B55 below omega_0).
    Returns (power? (m,) bool, a (m,), b (m,))."""
    x = omega[:3]
    h1, h2 = x[1] - x[0], x[2] - x[0]
    d1 = (f[1] - f[0]) / h1
    d2 = (f[2] - f[0]) / h2
    slope = (d1 * h2 - d2 * h1) / (h2 - h1)          # derivative at omega_0 of the parabola through 3 points
    one_sign = (np.sign(f[0]) == np.sign(f[1])) & (np.sign(f[1]) == np.sign(f[2])) & (f[0] != 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.where(one_sign, slope * omega[0] / np.where(f[0] != 0, f[0], 1.0), 0.0)
    power = one_sign & (q >= 0.5)
    b2 = slope / (2 * omega[0])
    b0 = f[0] - b2 * omega[0] ** 2
    return power, np.where(power, f[0], b0), np.where(power, np.clip(q, 0.5, 6.0), b2)


def _spectrum(omega, dB, upsample=UPSAMPLE, n_low=24):
    """Piecewise-linear nodes (W, F) of B - B_inf on [0, omega_max]: the low-frequency model below omega_0
    (_low_extension; geometric nodes for a power law), cubic spline refinement of the data (factor `upsample`)."""
    m = dB.shape[1]
    power, a, b = _low_extension(omega, dB)
    wl = omega[0] * np.concatenate([[0.0], np.geomspace(1e-4, 1.0, n_low)[:-1]])
    r = wl[:, None] / omega[0]
    pw = r ** np.where(power, b, 1.0)[None]
    Fl = np.where(power[None], a[None] * pw, a[None] + b[None] * wl[:, None] ** 2)
    if upsample > 1:
        wf = np.concatenate([np.linspace(omega[k], omega[k + 1], upsample + 1)[:-1] for k in range(omega.size - 1)]
                            + [omega[-1:]])
        Ff = CubicSpline(omega, dB, axis=0)(wf)
    else:
        wf, Ff = omega, dB
    return np.concatenate([wl, wf]), np.concatenate([Fl, Ff.reshape(wf.size, m)], axis=0)


# ======================================================================================= tail beyond omega_max
@dataclass
class TailModel:
    """B(w) - B_inf = c1 (w_max/w)^p + c2 (w_max/w)^(p+2) for w > w_max (per coupling, arrays (5, 5)): the leading
    terms of an asymptotic expansion (p = 2 for a kernel with a finite slope at t = 0+: Re K^ = -K'(0)/w^2 +
    K'''(0)/w^4 - ...; slower for 2D strip-theory data)."""

    omega_max: float
    p: np.ndarray
    c1: np.ndarray
    c2: np.ndarray

    def evaluate(self, omega):
        r = self.omega_max / np.asarray(omega, float)[:, None, None]
        return self.c1[None] * r ** self.p[None] + self.c2[None] * r ** (self.p[None] + 2)

    def kernel(self, t):
        """Tail part of K(t) = (2/pi) int_w_max^inf (B - B_inf) cos(w t) dw, exact (R_p), (n_t, 5, 5)."""
        t = np.asarray(t, float).ravel()
        K = np.zeros((t.size, 5, 5))
        wm = self.omega_max
        for pv in np.unique(self.p):
            m = self.p == pv
            T1 = (2 / math.pi) * wm * _tail_integral(float(pv), wm * t)
            T2 = (2 / math.pi) * wm * _tail_integral(float(pv) + 2, wm * t)
            K[:, m] = T1[:, None] * self.c1[m][None] + T2[:, None] * self.c2[m][None]
        return K

    def share_of_K0(self, K0):
        """Share of K(0) contributed by the tail."""
        T0 = (2 / math.pi) * self.omega_max * (self.c1 / (self.p - 1) + self.c2 / (self.p + 1))
        return np.divide(T0, K0, out=np.zeros((5, 5)), where=np.asarray(K0) != 0)


def _tail_rows(omega, n_tail, p):
    wt = omega[-n_tail:]
    r = omega[-1] / wt
    return r ** p, r ** (p + 2)


def _end_slope(omega, f):
    """dB/dw at omega_max of the cubic spline through the data (the one used for the band integral)."""
    return CubicSpline(omega, f, axis=0)(omega[-1], 1)


def _tail_coefficients(p, dB_end, slope_end, omega_max):
    """c1, c2 of the C1 continuation: c1 + c2 = dB(w_max), -(p c1 + (p + 2) c2)/w_max = dB'(w_max)."""
    c2 = (-omega_max * slope_end - p * dB_end) / 2.0
    return dB_end - c2, c2


def fit_tail(omega, dB, n_tail=N_TAIL, exponents=TAIL_EXPONENTS):
    """TailModel from B - B_inf (n_omega, 5, 5): for each candidate p the C1 continuation of the data at omega_max
    (value and slope of the cubic spline) fixes c1, c2; the p whose tail best matches the last n_tail points (least
    squares) is kept, per coupling."""
    w = np.asarray(omega, float)
    dB2 = np.asarray(dB, float).reshape(w.size, 25)
    y = dB2[-n_tail:]
    sl = _end_slope(w, dB2)
    best = np.full(25, np.inf)
    P, C1, C2 = np.full(25, 2.0), np.zeros(25), np.zeros(25)
    res_pref = None
    for p in exponents:
        f1, f2 = _tail_rows(w, n_tail, p)
        c1, c2 = _tail_coefficients(p, dB2[-1], sl, w[-1])
        res = np.sum((f1[:, None] * c1[None] + f2[:, None] * c2[None] - y) ** 2, axis=0)
        if p == PREFERRED_EXPONENT:
            res_pref = (res, c1, c2)
        better = res < best * (1 - 1e-12)
        best[better] = res[better]
        P[better], C1[better], C2[better] = p, c1[better], c2[better]
    if res_pref is not None:    # keep p = 2 unless another exponent at least halves the residual
        keep = ~(best < SIGNIFICANT_IMPROVEMENT * res_pref[0])
        P[keep], C1[keep], C2[keep] = PREFERRED_EXPONENT, res_pref[1][keep], res_pref[2][keep]
    return TailModel(float(w[-1]), P.reshape(5, 5), C1.reshape(5, 5), C2.reshape(5, 5))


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


# ========================================================================== infinite-frequency values (A, B)
@dataclass
class InfiniteFrequencyEstimate:
    """Result of estimate_infinite_frequency; unpacks as (A_inf, B_inf).

    A_inf, B_inf, D (5x5); significant: the couplings that are not negligible; A_scatter: weighted standard deviation over the grid of the individual Ogilvie
    estimates A(w) + (1/w) int K sin - D/w^2; tail (TailModel); B_inf_kept, D_kept (bool 5x5); t_max of the kernels
    used; ogilvie_error: max over the grid of |A - A_Ogilvie| / max_w |A_ij - D_ij/w^2| per coupling, and the same
    over w >= 2 omega_min (ogilvie_error_above); A_hint, A_hint_difference (A_inf - A_inf_hint) and its ratio to
    |A_inf_hint| (diagonal) / to max_w |A_ij(w)| (A_hint_relative)."""

    A_inf: np.ndarray
    B_inf: np.ndarray
    D: np.ndarray
    A_scatter: np.ndarray
    tail: TailModel
    B_inf_kept: np.ndarray
    D_kept: np.ndarray
    t_max: float
    ogilvie_error: np.ndarray
    ogilvie_error_above: np.ndarray
    A_hint: np.ndarray | None = None
    A_hint_difference: np.ndarray | None = None
    A_hint_relative: np.ndarray | None = None
    significant: tuple = ()

    def __iter__(self):
        return iter((self.A_inf, self.B_inf))

    @property
    def C_speed(self):
        """The frequency-independent stiffness -D that the D/w^2 part of A(w) represents."""
        return -self.D

    def report(self) -> str:
        lines = [f"{'coupling':14s} {'A_inf':>11s} {'scatter':>9s} {'hint':>11s} {'diff/hint':>9s} {'B_inf':>10s} "
                 f"{'D':>10s} {'p':>4s}"]
        for i in range(5):
            for j in range(5):
                if (i, j) not in self.significant:
                    continue
                h = self.A_hint[i, j] if self.A_hint is not None else float("nan")
                rel = (self.A_inf[i, j] - h) / h if self.A_hint is not None and h != 0 else float("nan")
                lines.append(f"{MODES[i] + '-' + MODES[j]:14s} {self.A_inf[i, j]:11.4e} {self.A_scatter[i, j]:9.2e} "
                             f"{h:11.4e} {rel:9.4f} {self.B_inf[i, j]:10.3e} {self.D[i, j]:10.3e} "
                             f"{self.tail.p[i, j]:4.1f}")
        return "\n".join(lines)


def _ogilvie_columns(w, B, p, t, t_max, n_tail):
    """Ogilvie transforms (1/w) int_0^t_max K(t) taper(t) sin(w t) dt of the band kernel of B (n, 25), of the band
    kernel of a unit constant (the B_inf column) and of the two unit tail terms (w_max/w)^p, (w_max/w)^(p+2)."""
    n = w.size
    tap = _taper(t, t_max)[:, None]
    Kb = _band_kernel(w, np.concatenate([B.reshape(n, 25), np.ones((n, 1))], axis=1), t)
    wm = w[-1]
    T1 = (2 / math.pi) * wm * _tail_integral(p, wm * t)
    T2 = (2 / math.pi) * wm * _tail_integral(p + 2, wm * t)
    S = _filon(t, np.concatenate([Kb, T1[:, None], T2[:, None]], axis=1) * tap, w, "sin") / w[:, None]
    return dict(SB=S[:, :25], S1=S[:, 25], ST1=S[:, 26], ST2=S[:, 27], tail=_tail_rows(w, n_tail, p))


def _fit_group(w, A2, B2, cols, members, with_b, with_d, b_given, n_tail, exponents):
    """Weighted least squares of one coupling (members = [(c, +1)]) or one pair sharing B_inf = +-b
    (members = [(c_ij, +1), (c_ji, -1)]). The tail is the C1 continuation of the data at w_max (c1, c2 linear in b,
    _tail_coefficients). Unknowns per member: A_inf and D if with_d[k]; shared: b if with_b. Residuals in K^ units
    with weights sqrt(d omega):
        w [A + S_B - A_inf - D/w^2 - B_inf S_1 + c1 S_T1 + c2 S_T2]     on the grid,
        B - B_inf - c1 (w_max/w)^p - c2 (w_max/w)^(p+2)                 on the last n_tail points.
    All tail-exponent combinations are tried; returns (residual, [(A_inf, D, c1, c2)], b, (p, ...))."""
    n = w.size
    sq = np.sqrt(np.gradient(w))
    sqt = sq[-n_tail:]
    wm = w[-1]
    slope = _end_slope(w, B2)
    best = None
    combos = [(p,) for p in exponents] if len(members) == 1 else [(p, q) for p in exponents for q in exponents]
    per = [1 + int(d) for d in with_d]
    nunk = sum(per) + int(with_b)
    pref = None
    for pc in combos:
        X = np.zeros(((n + n_tail) * len(members), nunk))
        y = np.zeros((n + n_tail) * len(members))
        col = 0
        for k, ((c, sgn), p, wd) in enumerate(zip(members, pc, with_d)):
            cl = cols[p]
            f1, f2 = cl["tail"]
            al1, al2 = _tail_coefficients(p, B2[-1, c], slope[c], wm)     # c = al + be * B_inf
            be1, be2 = -(p + 2) / 2.0, p / 2.0
            r1 = slice(k * (n + n_tail), k * (n + n_tail) + n)
            r2 = slice(k * (n + n_tail) + n, (k + 1) * (n + n_tail))
            wsq = w * sq
            gA = cl["S1"] - be1 * cl["ST1"] - be2 * cl["ST2"]               # B_inf column, A rows
            gB = 1.0 + be1 * f1 + be2 * f2                                    # B_inf column, B rows
            y[r1] = (A2[:, c] + cl["SB"][:, c] + al1 * cl["ST1"] + al2 * cl["ST2"]) * wsq
            y[r2] = (B2[-n_tail:, c] - al1 * f1 - al2 * f2) * sqt
            if b_given is not None:              # B_inf prescribed: to the right-hand side
                y[r1] -= sgn * b_given * gA * wsq
                y[r2] -= sgn * b_given * gB * sqt
            X[r1, col] = wsq                                      # A_inf
            if wd:
                X[r1, col + 1] = sq / w                           # D
            col += per[k]
            if with_b:
                X[r1, -1] = sgn * gA * wsq
                X[r2, -1] = sgn * gB * sqt
        coef = np.linalg.lstsq(X, y, rcond=None)[0]
        res = float(np.sum((X @ coef - y) ** 2))
        b = coef[-1] if with_b else (0.0 if b_given is None else b_given)
        params, col = [], 0
        for k, ((c, sgn), p, wd) in enumerate(zip(members, pc, with_d)):
            c1, c2 = _tail_coefficients(p, B2[-1, c] - sgn * b, slope[c], wm)
            params.append((coef[col], coef[col + 1] if wd else 0.0, c1, c2))
            col += per[k]
        cand = (res, params, b, pc)
        if all(p == PREFERRED_EXPONENT for p in pc):
            pref = cand
        if best is None or res < best[0]:
            best = cand
    # p = 2 (the leading asymptotic exponent of a kernel with a finite slope at 0+) unless another choice at least
    # halves the residual
    if pref is not None and not best[0] < SIGNIFICANT_IMPROVEMENT * pref[0]:
        best = pref
    return best


def _select(variants, factor=SIGNIFICANT_IMPROVEMENT):
    """variants: [(n_extra_terms, result)]; the simplest is kept unless a richer one reduces the residual by the
    factor (applied in order of increasing complexity)."""
    variants = sorted(variants, key=lambda v: (v[0], v[1][0]))
    chosen = variants[0]
    for v in variants[1:]:
        if v[0] > chosen[0] and v[1][0] < factor * chosen[1][0]:
            chosen = v
    return chosen


def estimate_infinite_frequency(omega, A, B, A_inf_hint=None, B_inf=None, t_max=None, n_tail=N_TAIL,
                                tail_exponents=TAIL_EXPONENTS, speed_terms=True):
    """A_inf and B_inf from the data by Ogilvie's relation over the whole grid (docs/theory/radiation_memory.md, 3).

    Model, per coupling ij and candidate tail exponent p (K = band kernel of B - B_inf + tail kernel):
        A(w) + (1/w) int_0^t_max K(t) taper(t) sin(w t) dt = A_inf + D/w^2         (every w of the grid)
        B(w_k) = B_inf + c1 (w_max/w_k)^p + c2 (w_max/w_k)^(p+2)                  (the last n_tail points)
    K is linear in B_inf (through the band limits), c1 and c2 (the tail), so one weighted linear least-squares
    problem per p gives A_inf, D, B_inf, c1, c2 (residuals in K^ units: w dA and dB, weights d omega); the p with
    the smallest residual is kept. With D = B_inf = 0 and the tail fixed, A_inf is the d omega-weighted mean of the
    individual estimates A(w) + (1/w) int K sin.

    Rule for B_inf (unless `B_inf` is given): the symmetric part of B(w) (radiation damping of the zero-speed kind)
    tends to zero, so B_inf is antisymmetric, B_inf,ji = -B_inf,ij (speed terms of the U A_inf kind), B_inf,ii = 0;
    the pair (ij, ji) is fitted jointly, and b is kept only if it at least halves the pair's residual
    (SIGNIFICANT_IMPROVEMENT) and exceeds 1 % of max_w |B_ij|. Rule for D (speed_terms=True): kept if it at least
    halves the residual; else D = 0.
    A_inf_hint (e.g. an infinite-frequency panel solution): differences are reported (not used)."""
    w = _check_grid(omega, A, B)
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    n = w.size
    if n_tail < 4 or n_tail > n // 2:
        raise ValueError("n_tail must be between 4 and half the grid")
    A2, B2 = A.reshape(n, 25), B.reshape(n, 25)
    fixed_B = B_inf is not None
    B_fix = np.asarray(B_inf, float) if fixed_B else None
    exps = tuple(float(p) for p in tail_exponents)

    # negligible couplings (e.g. sway-heave of a symmetric hull): A_inf = the weighted mean, no B_inf, no D
    proxy = (B - B[-1][None]) + 1j * w[:, None, None] * (A - A[-1][None])
    sig = set(significant_couplings(proxy))

    def solve(tmax):
        t = _internal_time(w, tmax)
        cols = {p: _ogilvie_columns(w, B, p, t, tmax, n_tail) for p in exps}
        out = dict(A=np.zeros((5, 5)), B=np.zeros((5, 5)), D=np.zeros((5, 5)), p=np.full((5, 5), 2.0),
                   c1=np.zeros((5, 5)), c2=np.zeros((5, 5)), keepB=np.zeros((5, 5), bool),
                   keepD=np.zeros((5, 5), bool))
        for i in range(5):
            for j in range(i, 5):
                pair = [(i, j)] if i == j else [(i, j), (j, i)]
                members = [(5 * a + b, sgn) for (a, b), sgn in zip(pair, (1.0, -1.0))]
                d_opts = [(False,) * len(pair)]
                significant = any(pc in sig for pc in pair)
                if speed_terms and significant:
                    d_opts = [(False,), (True,)] if i == j else [(False, False), (True, False), (False, True),
                                                                 (True, True)]
                b_given = B_fix[i, j] if fixed_B else None

                def fit(wb, dd):
                    return _fit_group(w, A2, B2, cols, members, wb, dd, b_given, n_tail, exps) + (wb, dd)

                chosen = _select([(sum(dd), fit(False, dd)) for dd in d_opts])
                if i != j and not fixed_B and significant:
                    chosen_B = _select([(sum(dd), fit(True, dd)) for dd in d_opts])
                    bscale = max(np.abs(B[:, i, j]).max(), np.abs(B[:, j, i]).max())
                    if (chosen_B[1][0] < SIGNIFICANT_IMPROVEMENT * chosen[1][0]
                            and abs(chosen_B[1][2]) > 0.01 * bscale):
                        chosen = chosen_B
                res, params, b, pc, with_b, dd = chosen[1]
                for (a, c), sgn, (a_inf, d, c1, c2), pv, wd in zip(pair, (1.0, -1.0), params, pc, dd):
                    out["A"][a, c], out["D"][a, c], out["keepD"][a, c] = a_inf, d, wd
                    out["p"][a, c], out["c1"][a, c], out["c2"][a, c] = pv, c1, c2
                    out["B"][a, c], out["keepB"][a, c] = sgn * b, with_b
        out["tail"] = TailModel(float(w[-1]), out["p"], out["c1"], out["c2"])
        return out

    T_cap = 2 * math.pi / w[0]
    sol = solve(T_cap if t_max is None else t_max)
    if t_max is None:
        t_max = truncation_time(w, B, sol["B"], sol["tail"])
        sol = solve(t_max)
    B_est = B_fix.copy() if fixed_B else sol["B"]
    # individual Ogilvie estimates, their scatter, and the reconstruction error
    t = _internal_time(w, t_max)
    K = retardation_functions(w, B, B_est, t, tail=sol["tail"], t_max=t_max)
    A_rec = ogilvie_added_mass(w, K, t, sol["A"], sol["D"])
    est = A - (A_rec - sol["A"][None])          # A(w) + (1/w) int K sin - D/w^2: one A_inf per frequency
    dw = np.gradient(w)
    wq = dw / dw.sum()
    scatter = np.sqrt(np.einsum("k,kij->ij", wq, (est - sol["A"][None]) ** 2))
    scale = np.abs(A - sol["D"][None] / w[:, None, None] ** 2).max(axis=0)
    scale = np.where(scale > 0, scale, 1.0)
    err = np.abs(A - A_rec)
    above = w >= 2 * w[0]
    out = InfiniteFrequencyEstimate(A_inf=sol["A"], B_inf=B_est, D=sol["D"], A_scatter=scatter, tail=sol["tail"],
                                    B_inf_kept=sol["keepB"], D_kept=sol["keepD"], t_max=float(t_max),
                                    ogilvie_error=err.max(axis=0) / scale,
                                    ogilvie_error_above=err[above].max(axis=0) / scale,
                                    significant=tuple(sorted(sig)))
    if A_inf_hint is not None:
        h = np.asarray(A_inf_hint, float)
        out.A_hint = h
        out.A_hint_difference = sol["A"] - h
        ref = np.abs(A).max(axis=0)
        ref[np.diag_indices(5)] = np.abs(np.diag(h))
        out.A_hint_relative = np.divide(out.A_hint_difference, ref, out=np.zeros((5, 5)), where=ref > 0)
    return out


# ======================================================================================= rational identification
def _basis(s, real_poles, cplx_poles):
    """Real-coefficient partial-fraction basis: 1/(s - a) for real poles; 1/(s-p) + 1/(s-p*), i/(s-p) - i/(s-p*)
    for each complex pair (p with Im p > 0). (N, n) complex."""
    cols = [1.0 / (s - a) for a in real_poles]
    for p in cplx_poles:
        u, v = 1.0 / (s - p), 1.0 / (s - np.conj(p))
        cols += [u + v, 1j * u - 1j * v]
    return np.array(cols).T if cols else np.zeros((s.size, 0), complex)


def _pole_matrix(real_poles, cplx_poles):
    """Real block-diagonal A and input vector b of the basis (the zeros of d + c.(sI - A)^-1 b = eig(A - b c / d))."""
    n = len(real_poles) + 2 * len(cplx_poles)
    A = np.zeros((n, n))
    b = np.zeros(n)
    k = 0
    for a in real_poles:
        A[k, k] = a
        b[k] = 1.0
        k += 1
    for p in cplx_poles:
        A[k:k + 2, k:k + 2] = [[p.real, p.imag], [-p.imag, p.real]]
        b[k] = 2.0
        k += 2
    return A, b


def _split_poles(ev, scale, floor=0.0):
    """Stable real poles and complex poles with Im > 0 from a set of eigenvalues: unstable ones are reflected into
    the left half plane, and poles slower than `floor` (|p| < floor: not identifiable from the grid) are moved out
    radially to |p| = floor."""
    ev = np.where(ev.real > 0, -ev.real + 1j * ev.imag, ev)
    ev = np.where(np.abs(ev.real) < 1e-9 * scale, -1e-9 * scale + 1j * ev.imag, ev)
    small = np.abs(ev) < floor
    ev = np.where(small, ev / np.where(small, np.abs(ev), 1.0) * floor, ev)
    tol = 1e-8 * scale
    real = sorted(float(e.real) for e in ev if abs(e.imag) <= tol)
    cplx = sorted((complex(e) for e in ev if e.imag > tol), key=lambda z: z.imag)
    return real, cplx


def _stack(M):
    return np.concatenate([M.real, M.imag], axis=0)


def _initial_poles(n, w_lo, w_hi):
    npair = n // 2
    beta = np.geomspace(w_lo, w_hi, npair) if npair else np.array([])
    cplx = [complex(-b / 10.0, b) for b in beta]
    real = [-math.sqrt(w_lo * w_hi)] if n % 2 else []
    return real, cplx


def _vector_fit(omega, f, n, n_iter=40, weight=None):
    """Relaxed vector fitting (Gustavsen & Semlyen 1999; Gustavsen 2006) of a strictly proper rational function of
    order n (real impulse response); at every iteration unstable poles are reflected and poles slower than
    POLE_FLOOR omega_min moved out to that radius. Returns (real poles,
    complex poles (Im > 0), residues of the real poles, residues of the complex poles)."""
    s = 1j * omega
    N = omega.size
    fs = np.abs(f).max()
    fs = fs if fs > 0 else 1.0
    g = f / fs
    wgt = np.ones(N) if weight is None else np.asarray(weight, float)
    real, cplx = _initial_poles(n, omega[0], omega[-1])
    scale = omega[-1]
    for _ in range(n_iter):
        Phi = _basis(s, real, cplx)
        m = Phi.shape[1]
        # unknowns: c (m), d~ (1), c~ (m):  Phi c - g (d~ + Phi c~) = 0, with sum Re(d~ + Phi c~) = N
        M = np.concatenate([Phi, -g[:, None], -g[:, None] * Phi], axis=1) * wgt[:, None]
        X = _stack(M)
        rhs = np.zeros(X.shape[0])
        relax = np.concatenate([np.zeros(m), [N], np.sum(Phi.real, axis=0)]) * (np.linalg.norm(g * wgt) / N)
        X = np.vstack([X, relax])
        rhs = np.concatenate([rhs, [N * np.linalg.norm(g * wgt) / N]])
        sol = np.linalg.lstsq(X, rhs, rcond=None)[0]
        dt_, ct = sol[m], sol[m + 1:]
        if abs(dt_) < 1e-8:
            dt_ = 1e-8
        Apm, b = _pole_matrix(real, cplx)
        ev = np.linalg.eigvals(Apm - np.outer(b, ct) / dt_)
        new_real, new_cplx = _split_poles(ev, scale, POLE_FLOOR * omega[0])
        moved = np.max(np.abs(np.sort_complex(np.array(new_real + new_cplx + [np.conj(p) for p in new_cplx]))
                              - np.sort_complex(np.array(real + cplx + [np.conj(p) for p in cplx])))) \
            if len(new_real) == len(real) and len(new_cplx) == len(cplx) else np.inf
        real, cplx = new_real, new_cplx
        if moved < 1e-10 * scale:
            break
    rr, rc = _residues(omega, f, real, cplx, weight=wgt)
    return np.array(real), np.array(cplx, complex), rr, rc


def _residues(omega, f, real, cplx, weight=None, w_pos=None):
    """Least-squares residues for fixed poles; with w_pos (frequencies), the constraint Re K^(i w) = 0 at those
    frequencies (KKT system), used to remove passivity violations. Returns (residues real, residues complex)."""
    s = 1j * np.asarray(omega, float)
    fs = np.abs(f).max() or 1.0
    wgt = np.ones(s.size) if weight is None else weight
    M = _stack(_basis(s, real, cplx) * wgt[:, None])
    y = _stack(((f / fs) * wgt)[:, None])[:, 0]
    if w_pos is None or len(w_pos) == 0:
        c = np.linalg.lstsq(M, y, rcond=None)[0]
    else:
        G = _basis(1j * np.asarray(w_pos, float), real, cplx).real
        m, k = M.shape[1], G.shape[0]
        KKT = np.block([[2 * M.T @ M, G.T], [G, np.zeros((k, k))]])
        rhs = np.concatenate([2 * M.T @ y, np.zeros(k)])
        c = np.linalg.lstsq(KKT, rhs, rcond=None)[0][:m]
    c = c * fs
    r_real = c[:len(real)]
    cc = c[len(real):].reshape(-1, 2)
    return r_real, cc[:, 0] + 1j * cc[:, 1]


def _passivity_grid(omega):
    return np.concatenate([[0.0], np.geomspace(omega[0] / 100, omega[-1] * 100, 4000)])


def _enforce_passivity(omega, f, real, cplx, rr, rc, max_iter=20, weight=None):
    """Residue perturbation: while Re K^_fit(i w) < 0 somewhere on the dense grid, add the local minima of Re K^_fit
    to a set of frequencies where Re K^_fit = 0 is imposed, and re-solve the residues (poles unchanged)."""
    wd = _passivity_grid(omega)
    scale = np.abs(f).max()
    w_pos = []
    for _ in range(max_iter):
        v = _rational_eval(1j * wd, real, cplx, rr, rc).real
        if v.min() >= -1e-9 * scale:
            return rr, rc, True
        # local minima below zero
        idx = [k for k in range(wd.size) if v[k] < -1e-9 * scale
               and (k == 0 or v[k] <= v[k - 1]) and (k == wd.size - 1 or v[k] <= v[k + 1])]
        w_pos = sorted(set(w_pos) | {float(wd[k]) for k in idx})
        rr, rc = _residues(omega, f, real, cplx, weight=weight, w_pos=np.array(w_pos))
    v = _rational_eval(1j * wd, real, cplx, rr, rc).real
    return rr, rc, bool(v.min() >= -1e-9 * scale)


def _rational_eval(s, real, cplx, r_real, r_cplx):
    s = np.asarray(s, complex)
    out = np.zeros(s.shape, complex)
    for a, r in zip(real, r_real):
        out += r / (s - a)
    for p, r in zip(cplx, r_cplx):
        out += r / (s - p) + np.conj(r) / (s - np.conj(p))
    return out


def _impulse(t, real, cplx, r_real, r_cplx):
    t = np.asarray(t, float)
    out = np.zeros(t.shape)
    for a, r in zip(real, r_real):
        out += r * np.exp(a * t)
    for p, r in zip(cplx, r_cplx):
        out += 2.0 * (r * np.exp(p * t)).real
    return out


def _r2(y, yfit, wt=None):
    """Coefficient of determination, optionally with quadrature weights wt (sum over samples otherwise)."""
    y = np.asarray(y, float)
    wt = np.ones(y.size) if wt is None else np.asarray(wt, float)
    mean = np.sum(wt * y) / np.sum(wt)
    ss = np.sum(wt * (y - mean) ** 2)
    return 1.0 - np.sum(wt * (yfit - y) ** 2) / ss if ss > 0 else (1.0 if np.allclose(yfit, y) else -np.inf)


@dataclass
class CouplingFit:
    """One coupling's rational model K^_ij(s) = sum_k r_k/(s - p_k) (+ conjugates) and its realisation."""

    i: int
    j: int
    order: int
    poles_real: np.ndarray
    poles_complex: np.ndarray
    residues_real: np.ndarray
    residues_complex: np.ndarray
    r2_real: float
    r2_imag: float
    r2_K: float
    passive: bool | None          # diagonal terms: Re K^(i w) >= 0 for all w; None for off-diagonal terms
    min_real_part: float          # min_w Re K^_fit(i w) / max|K^| (diagonal terms)
    target_met: bool
    tail_share: float = float("nan")   # share of K(0) from the tail model beyond omega_max
    passivity_enforced: bool = False   # residues perturbed to remove small negative Re K^ (diagonal terms)
    Ar: np.ndarray = field(repr=False, default=None)
    Br: np.ndarray = field(repr=False, default=None)
    Cr: np.ndarray = field(repr=False, default=None)

    @property
    def name(self):
        return f"{MODES[self.i]}-{MODES[self.j]}"

    def frequency_response(self, omega):
        return _rational_eval(1j * np.asarray(omega, float), self.poles_real, self.poles_complex,
                              self.residues_real, self.residues_complex)

    def impulse_response(self, t):
        return _impulse(t, self.poles_real, self.poles_complex, self.residues_real, self.residues_complex)


def _realise(real, cplx, r_real, r_cplx):
    """Real modal realisation: a real pole a -> [a], b = 1, c = r; a pair p = s + i b, r = x + i y ->
    [[s, b], [-b, s]], b = (2, 0), c = (x, y)."""
    Apm, b = _pole_matrix(list(real), list(cplx))
    c = np.concatenate([np.asarray(r_real, float), np.column_stack([np.real(r_cplx), np.imag(r_cplx)]).ravel()])
    return Apm, b[:, None], c[None, :]


class RadiationStateSpace:
    """The fluid memory as one block-diagonal state space: zd = Ar z + Br xd, mu = Cr z (mu ~ int K(t-s) xd(s) ds),
    with Ar (n, n), Br (n, 5), Cr (5, n) (also as A, B, C, D = 0 like scipy.signal.StateSpace). With it: A_inf,
    B_inf, D_low (the 1/w^2 part of A) and C_speed = -D_low, the stiffness it represents; the Cummins equation is
        (M + A_inf) xdd + B_inf xd + mu + (C + C_speed) x = F.
    `fits`: dict (i, j) -> CouplingFit; `blocks`: the state slice of each coupling; `omega`: the fit grid;
    `estimate`: the InfiniteFrequencyEstimate when built by build_memory."""

    def __init__(self, fits, A_inf, B_inf, D_low, omega, t_max=None):
        self.fits = dict(fits)
        self.A_inf = np.asarray(A_inf, float)
        self.B_inf = np.asarray(B_inf, float)
        self.D_low = np.asarray(D_low, float)
        self.C_speed = -self.D_low
        self.estimate = None
        self.omega = np.asarray(omega, float)
        self.t_max = t_max
        n = sum(f.order for f in self.fits.values())
        self.Ar = np.zeros((n, n))
        self.Br = np.zeros((n, 5))
        self.Cr = np.zeros((5, n))
        self.blocks = {}
        k = 0
        for (i, j), f in sorted(self.fits.items()):
            m = f.order
            self.Ar[k:k + m, k:k + m] = f.Ar
            self.Br[k:k + m, j] = f.Br[:, 0]
            self.Cr[i, k:k + m] = f.Cr[0]
            self.blocks[(i, j)] = slice(k, k + m)
            k += m

    @property
    def n_states(self):
        return self.Ar.shape[0]

    # scipy.signal.StateSpace-like names
    @property
    def A(self):
        return self.Ar

    @property
    def B(self):
        return self.Br

    @property
    def C(self):
        return self.Cr

    @property
    def D(self):
        """Feedthrough (zero: the memory is strictly proper)."""
        return np.zeros((5, 5))

    def poles(self):
        return np.linalg.eigvals(self.Ar) if self.n_states else np.zeros(0)

    def frequency_response(self, omega):
        """K^_fit(i w), (n_omega, 5, 5) complex, from the per-coupling rational functions."""
        w = np.asarray(omega, float)
        H = np.zeros((w.size, 5, 5), complex)
        for (i, j), f in self.fits.items():
            H[:, i, j] = f.frequency_response(w)
        return H

    def impulse_response(self, t):
        """K_fit(t) = Cr e^{Ar t} Br, (n_t, 5, 5)."""
        t = np.asarray(t, float)
        K = np.zeros((t.size, 5, 5))
        for (i, j), f in self.fits.items():
            K[:, i, j] = f.impulse_response(t)
        return K

    def derivative(self, z, xd):
        return self.Ar @ z + self.Br @ xd

    def output(self, z):
        return self.Cr @ z

    def table(self):
        """Per-coupling rows (name, order, R2 real, R2 imag, R2 K(t), passive)."""
        return [(f.name, f.order, f.r2_real, f.r2_imag, f.r2_K, f.passive) for _, f in sorted(self.fits.items())]

    def report(self) -> str:
        lines = [f"{'coupling':14s} {'order':>5s} {'R2 Re':>9s} {'R2 Im':>9s} {'R2 K(t)':>9s}  passive",
                 "-" * 59]
        for name, order, r2r, r2i, r2k, passive in self.table():
            ps = "-" if passive is None else ("yes" if passive else "NO")
            lines.append(f"{name:14s} {order:5d} {r2r:9.6f} {r2i:9.6f} {r2k:9.6f}  {ps}")
        lines.append(f"total states: {self.n_states}")
        return "\n".join(lines)


def _passivity(fit_eval, omega, scale):
    """min over w of Re K^(i w) / scale on {0} and a dense grid from omega_min/100 to 100 omega_max."""
    return float(np.min(fit_eval(_passivity_grid(omega)).real) / scale)


def fit_state_space(omega, A, B, A_inf, B_inf, couplings=None, r2_target=0.99, max_order=12, D=None,
                    K_check=True, t_max=None, tail=None, coupling_threshold=COUPLING_THRESHOLD,
                    require_passive=True, weighting="mixed"):
    """Identify the memory in the frequency domain (docs/theory/radiation_memory.md, 4).

    The target K^(i w) = (B - B_inf) + i w (A - A_inf - D/w^2) on the grid is fitted, per coupling, by a strictly
    proper rational function of order n = 1, 2, ..., max_order (relaxed vector fitting; poles reflected into the left
    half plane and kept at |p| >= POLE_FLOOR omega_min at every iteration); the first n with R2 >= r2_target on both
    the real and the imaginary part is kept. weighting="uniform": the fit and R2 use quadrature weights d omega (the
    whole band counts evenly on a geometric grid); "samples": every grid point once. With require_passive, a diagonal fit with
    min Re K^(i w) < 0 (w in [0, inf)) has its residues perturbed (Re K^ = 0 imposed at the violating minima); if
    that fails, the next order is tried. If no (passive) order meets the target, the best passive one (largest
    min(R2 Re, R2 Im)) is kept and target_met is False.

    couplings: list of (i, j) (indices or mode names) or None for all that are not negligible (significant_couplings:
    max|K^_ij| >= coupling_threshold sqrt(max|K^_ii| max|K^_jj|)). D: the low-frequency 1/w^2 part of A
    (estimate_infinite_frequency(...).D), taken out of the memory: the model's C_speed = -D is a stiffness to add to
    the hydrostatic C (a pole at s = 0 cannot be identified from the grid). tail: the TailModel of B beyond omega_max
    (estimate_infinite_frequency(...).tail; default fit_tail). K_check: R2 of K(t) against retardation_functions on
    [2 pi/omega_max, taper start] (the grid does not resolve K on shorter time scales; the part of K(0) from beyond
    omega_max, the tail share, is reported per coupling)."""
    w = _check_grid(omega, A, B)
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    A_inf = np.asarray(A_inf, float)
    B_inf = np.asarray(B_inf, float)
    D = np.zeros((5, 5)) if D is None else np.asarray(D, float)
    if not (0 < r2_target < 1) or int(max_order) < 1:
        raise ValueError("r2_target must be in (0, 1) and max_order >= 1")
    Kh = memory_frequency_response(w, A, B, A_inf, B_inf, D)
    if weighting == "uniform":       # quadrature weights d omega: R2 and the fit measure the whole band evenly
        wq = np.gradient(w)
        wq = wq / wq.mean()
    elif weighting == "samples":     # every grid point counts once (R2 as usually computed on a grid)
        wq = np.ones(w.size)
    elif weighting == "mixed":       # geometric mean of the two
        wq = np.sqrt(np.gradient(w) / np.gradient(w).mean())
    else:
        raise ValueError("weighting must be 'samples', 'uniform' or 'mixed'")
    sw = np.sqrt(wq)
    if couplings is None:
        couplings = significant_couplings(Kh, coupling_threshold)
    else:
        couplings = [(_mode_index(i), _mode_index(j)) for i, j in couplings]
    tail = fit_tail(w, B - B_inf[None]) if tail is None else tail
    if t_max is None:
        t_max = truncation_time(w, B, B_inf, tail, couplings=couplings)
    if K_check:
        t_res = 2 * math.pi / w[-1]
        tK = np.linspace(t_res, max((1 - TAPER_FRACTION) * t_max, 2 * t_res), 1201)
        K_ref = retardation_functions(w, B, B_inf, np.concatenate([[0.0], tK]), tail=tail, t_max=t_max)
        tail_share = tail.share_of_K0(K_ref[0])
        K_ref = K_ref[1:]
    fits = {}
    for (i, j) in couplings:
        f = Kh[:, i, j]
        scale = np.abs(f).max()
        if scale == 0:
            continue
        cands = []
        for n in range(1, int(max_order) + 1):
            real, cplx, rr, rc = _vector_fit(w, f, n, weight=sw)
            ff = _rational_eval(1j * w, real, cplx, rr, rc)
            r2r, r2i = float(_r2(f.real, ff.real, wq)), float(_r2(f.imag, ff.imag, wq))
            ok = r2r >= r2_target and r2i >= r2_target
            mrp = float("nan")
            enforced = False
            if i == j:
                mrp = _passivity(lambda ww: _rational_eval(1j * ww, real, cplx, rr, rc), w, scale)
                if mrp < -1e-9 and require_passive:
                    rr2, rc2, okp = _enforce_passivity(w, f, real, cplx, rr, rc, weight=sw)
                    ff2 = _rational_eval(1j * w, real, cplx, rr2, rc2)
                    r2r2, r2i2 = float(_r2(f.real, ff2.real, wq)), float(_r2(f.imag, ff2.imag, wq))
                    if okp:
                        rr, rc, r2r, r2i, enforced = rr2, rc2, r2r2, r2i2, True
                        ok = r2r >= r2_target and r2i >= r2_target
                        mrp = _passivity(lambda ww: _rational_eval(1j * ww, real, cplx, rr, rc), w, scale)
            cands.append(dict(n=n, real=real, cplx=cplx, rr=rr, rc=rc, r2r=r2r, r2i=r2i, ok=ok, mrp=mrp,
                              enforced=enforced))
            if ok and (i != j or not require_passive or mrp >= -1e-9):
                break
        def passive_ok(c):
            return i != j or not require_passive or c["mrp"] >= -1e-9

        met = [c for c in cands if c["ok"] and passive_ok(c)]
        if met:
            c = met[0]
        else:   # the best that is passive (diagonal terms), else the best
            pool = [c for c in cands if passive_ok(c)] or cands
            c = max(pool, key=lambda c: min(c["r2r"], c["r2i"]))
        real, cplx, rr, rc = c["real"], c["cplx"], c["rr"], c["rc"]
        passive = bool(c["mrp"] >= -1e-9) if i == j else None
        r2K = float(_r2(K_ref[:, i, j], _impulse(tK, real, cplx, rr, rc))) if K_check else float("nan")
        Ar, Br, Cr = _realise(real, cplx, rr, rc)
        fits[(i, j)] = CouplingFit(i=i, j=j, order=len(real) + 2 * len(cplx), poles_real=real, poles_complex=cplx,
                                   residues_real=rr, residues_complex=rc, r2_real=c["r2r"], r2_imag=c["r2i"],
                                   r2_K=r2K, passive=passive, min_real_part=c["mrp"], target_met=c["ok"],
                                   passivity_enforced=c["enforced"],
                                   tail_share=float(tail_share[i, j]) if K_check else float("nan"),
                                   Ar=Ar, Br=Br, Cr=Cr)
    return RadiationStateSpace(fits, A_inf, B_inf, D, w, t_max)


def _mode_index(m):
    if isinstance(m, str):
        return MODES.index(m)
    return int(m)


# ============================================================================ reference convolution, stepping
def convolution_memory(K, dt, xd):
    """Reference memory by direct convolution (trapezoidal rule): mu_n = dt [sum_{k=0}^{n} K_k xd_{n-k}
    - (K_0 xd_n + K_n xd_0)/2], K sampled at t_k = k dt (k < n_K; zero beyond). K (n_K, 5, 5) or (n_K,), xd (n, 5)
    or (n,) -> mu with the shape of xd. Done by FFT convolution per coupling (exact to rounding)."""
    from scipy.signal import fftconvolve

    K = np.asarray(K, float)
    xd = np.asarray(xd, float)
    scalar = K.ndim == 1
    if scalar:
        K = K[:, None, None]
        xd = xd[:, None]
    n = xd.shape[0]
    nK = K.shape[0]
    mu = np.zeros((n, K.shape[1]))
    Kn = np.zeros((n,) + K.shape[1:])
    Kn[:min(n, nK)] = K[:min(n, nK)]
    for i in range(K.shape[1]):
        for j in range(K.shape[2]):
            if not np.any(K[:, i, j]):
                continue
            full = fftconvolve(Kn[:, i, j], xd[:, j])[:n]
            mu[:, i] += full - 0.5 * (Kn[0, i, j] * xd[:, j] + Kn[:, i, j] * xd[0, j])
    mu *= dt
    return mu[:, 0] if scalar else mu


@dataclass
class DiscreteRadiationStateSpace:
    """Exact discretisation for a fixed step dt: z_{n+1} = Ad z_n + Bd0 xd_n + Bd1 xd_{n+1}, mu_n = Cd z_n.
    ZOH (xd constant over the step): Bd1 = 0. FOH (xd linear over the step): both terms."""

    Ad: np.ndarray
    Bd0: np.ndarray
    Bd1: np.ndarray
    Cd: np.ndarray
    dt: float
    method: str

    @property
    def n_states(self):
        return self.Ad.shape[0]

    def step(self, z, xd, xd_next=None):
        """One step: z_{n+1} from z_n, xd_n (and xd_{n+1} for FOH; defaults to xd_n)."""
        zn = self.Ad @ z + self.Bd0 @ xd
        if self.method == "foh":
            zn = zn + self.Bd1 @ (xd if xd_next is None else xd_next)
        return zn

    def simulate(self, xd, z0=None):
        """mu_n for an input sequence xd (n, 5) sampled at t_n = n dt; returns (n, 5)."""
        xd = np.asarray(xd, float)
        z = np.zeros(self.n_states) if z0 is None else np.asarray(z0, float)
        mu = np.zeros((xd.shape[0], self.Cd.shape[0]))
        for k in range(xd.shape[0]):
            mu[k] = self.Cd @ z
            if k + 1 < xd.shape[0]:
                z = self.step(z, xd[k], xd[k + 1])
        return mu


def discretise(ss, dt, method="zoh"):
    """Exact discretisation of zd = Ar z + Br xd by the matrix exponential of an augmented matrix (Van Loan):
    ZOH  expm([[Ar, Br], [0, 0]] dt) = [[Ad, Bd0], [0, I]];
    FOH  expm([[Ar dt, Br dt, 0], [0, 0, I], [0, 0, 0]]) = [[Ad, P1, P2], ...], Bd0 = P1 - P2, Bd1 = P2.
    `ss` is a RadiationStateSpace (or anything with Ar, Br, Cr)."""
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"time step must be positive, got {dt}")
    Ar, Br, Cr = np.asarray(ss.Ar, float), np.asarray(ss.Br, float), np.asarray(ss.Cr, float)
    n, m = Br.shape
    if method == "zoh":
        E = np.zeros((n + m, n + m))
        E[:n, :n] = Ar * dt
        E[:n, n:] = Br * dt
        X = sla.expm(E)
        return DiscreteRadiationStateSpace(X[:n, :n], X[:n, n:], np.zeros((n, m)), Cr.copy(), float(dt), "zoh")
    if method == "foh":
        E = np.zeros((n + 2 * m, n + 2 * m))
        E[:n, :n] = Ar * dt
        E[:n, n:n + m] = Br * dt
        E[n:n + m, n + m:] = np.eye(m)
        X = sla.expm(E)
        P1, P2 = X[:n, n:n + m], X[:n, n + m:]
        return DiscreteRadiationStateSpace(X[:n, :n], P1 - P2, P2, Cr.copy(), float(dt), "foh")
    raise ValueError("method must be 'zoh' or 'foh'")


def build_memory(omega, A, B, A_inf_hint=None, B_inf=None, **fit_kwargs):
    """estimate_infinite_frequency + fit_state_space in one call; the estimate is attached as `.estimate`."""
    est = estimate_infinite_frequency(omega, A, B, A_inf_hint=A_inf_hint, B_inf=B_inf)
    ss = fit_state_space(omega, A, B, est.A_inf, est.B_inf, D=est.D, t_max=est.t_max, tail=est.tail, **fit_kwargs)
    ss.estimate = est
    return ss
