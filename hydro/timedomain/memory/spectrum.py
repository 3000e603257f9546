"""The spectrum of B(omega) - B_inf for the cosine transform: the Filon and exp-sinh quadratures, the low-frequency
extension, the refined spectrum and the power-law tail beyond the last frequency.

docs/theory/radiation_memory.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from hydro.timedomain.memory.defaults import (N_TAIL, PREFERRED_EXPONENT, SIGNIFICANT_IMPROVEMENT, TAIL_EXPONENTS,
                                             UPSAMPLE)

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
