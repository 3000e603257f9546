r"""Scaled complex exponential integral for the 2D free-surface Green function.

The only public function is :func:`exp1_scaled`,

.. math::

    E(u) = e^{u} E_1(u), \qquad E_1(u) = \int_u^\infty \frac{e^{-t}}{t}\,dt ,

for complex ``u`` on the principal branch (cut along the negative real axis).
It is a vectorised numpy replacement for ``np.exp(u) * scipy.special.exp1(u)``
which is several times faster, does not overflow for large ``|u|`` and keeps
full accuracy where that product loses it.  See the docstring of
:func:`exp1_scaled` for the method, branch convention and accuracy.
"""

from __future__ import annotations

import decimal
import math

import numpy as np

__all__ = ["exp1_scaled"]

EULER_GAMMA = 0.57721566490153286061

# ---------------------------------------------------------------------------
# Region boundaries and method parameters (chosen from measured errors, see
# the docstring of exp1_scaled).
# ---------------------------------------------------------------------------
#: |u| below this: power series (region S).
R_SMALL = 0.5
#: |u| at or above this: 11-point Gauss-Laguerre rule = continued fraction
#: (region C).  Its poles -x_j lie at |u| <= 33.5; at |u| in [40, 41] it is
#: accurate to <= 6e-16 in every direction (9 points: 1.8e-15; 12: no better).
R_CF = 40.0
#: Taylor table (region T, R_SMALL <= |u| < R_CF): log-polar cells.
N_RING = 44          # rings in log|u|   (d log|u| = ln(80)/44 = 0.0996)
N_SECT = 32          # sectors per half plane (d arg u = pi/32 = 0.0982)
K_TAYLOR = 14        # Taylor terms per cell (|u - u0| <= 0.071 |u0|); >= len(_C_SMALL)
#: Region S gets its own Horner pass only when it has more elements than this;
#: otherwise it rides along in the table's pass (measured break-even; the two
#: ways agree to 1 ulp).
_SEPARATE_S = 400

_GAMMA_DEC = "0.57721566490153286060651209008240243104215933593992"
_PI_DEC = "3.14159265358979323846264338327950288419716939937510"


# ---------------------------------------------------------------------------
# Region S: E(u) = e^u (F(u) - log u),  F(u) = -gamma - sum_{k>=1} (-u)^k/(k k!)
# ---------------------------------------------------------------------------
def _small_coefficients(rmax: float, tol: float = 2.0 ** -54) -> list:
    """Taylor coefficients of F, truncated once the tail is < tol for |u| <= rmax
    (|E1(u)| >= 0.55 there, so this is a relative truncation error < 1.1e-16)."""
    coef, fact, k = [-EULER_GAMMA], 1.0, 0
    while True:
        k += 1
        fact *= k
        coef.append(-((-1.0) ** k) / (k * fact))
        if rmax ** (k + 1) / ((k + 1) * fact * (k + 1)) < tol:
            return coef


_C_SMALL = _small_coefficients(R_SMALL)

# 11-point Gauss-Laguerre rule (nodes = zeros of L_11, weights x/((n+1) L_12(x))^2),
# computed with mpmath at 50 digits and rounded; tests/test_special.py checks them.
# E(u) = int_0^inf e^-t/(u+t) dt ~= sum_j w_j/(u + x_j) is the 11-level even
# contraction of the Stieltjes continued fraction of E (its [10/11] Pade approximant).
_GL_X = np.array([
    0.1257964421879675, 0.6654182558392279, 1.6471505458721694, 3.091138143035255,
    5.029284401579833, 7.509887863806616, 10.605950999546968, 14.431613758064186,
    19.17885740321468, 25.217709339677562, 33.49719284717554])
_GL_W = np.array([
    0.2849332128942006, 0.3897208895278494, 0.23278183184899134, 0.07656445354619669,
    0.014393282767350695, 0.001518880846484873, 8.513122435471923e-05,
    2.292403879574504e-06, 2.4863537027677958e-08, 7.71262693369132e-11,
    2.883775868323624e-14])
# columns for broadcasting, largest node first so the sum adds the smallest terms first
_GL_XC = _GL_X[::-1, None].astype(complex)
_GL_WC = _GL_W[::-1, None].astype(complex)


# ---------------------------------------------------------------------------
# Table construction helpers (run once, lazily)
# ---------------------------------------------------------------------------
def _scaled_ei_decimal(x: float) -> tuple:
    """(e^-x Ei(x), pi e^-x) for x > 0 to ~40 digits, using the positive-term series."""
    with decimal.localcontext() as ctx:
        ctx.prec = 45
        X = decimal.Decimal(x)
        term = decimal.Decimal(1)
        total = decimal.Decimal(0)
        tiny = decimal.Decimal(10) ** -44
        k = 0
        while True:
            k += 1
            term = term * X / k
            total += term / k
            if term < tiny * total * k:
                break
        ex = (-X).exp()
        ei = decimal.Decimal(_GAMMA_DEC) + X.ln() + total
        return float(ei * ex), float(decimal.Decimal(_PI_DEC) * ex)


def _cf_per_node(z: np.ndarray, nlev: np.ndarray) -> np.ndarray:
    """E(z) by the continued fraction, backward, with nlev[i] levels for z[i]."""
    order = np.argsort(-nlev, kind="stable")
    zs, ns = z[order], nlev[order]
    t = zs + (2 * ns + 1)
    desc = -ns  # ascending
    for k in range(int(ns[0]), 0, -1):
        m = int(np.searchsorted(desc, -k, side="right"))  # nodes with ns >= k
        t[:m] = zs[:m] + (2 * k - 1) - (k * k) / t[:m]
    out = np.empty_like(z)
    out[order] = 1.0 / t
    return out


def _taylor_coefficients(u0: np.ndarray, e0: np.ndarray, nterms: int) -> np.ndarray:
    """a_k = E^(k)(u0)/k! from E' = E - 1/u:  a_k = (a_{k-1} + (-1/u0)^k)/k."""
    a = np.empty((nterms,) + u0.shape, dtype=complex)
    a[0] = e0
    p = np.ones_like(u0)
    m1u = -1.0 / u0
    for k in range(1, nterms):
        p = p * m1u
        a[k] = (a[k - 1] + p) / k
    return a


def _horner(a: np.ndarray, h: np.ndarray) -> np.ndarray:
    acc = a[-1].copy()
    for k in range(a.shape[0] - 2, -1, -1):
        acc *= h
        acc += a[k]
    return acc


class _Table:
    """Taylor coefficients of E at the centres of log-polar cells covering
    R_SMALL <= |u| < R_CF over the whole cut plane (arg in [-pi, pi])."""

    def __init__(self):
        nr, nt, K = N_RING, N_SECT, K_TAYLOR
        self.drho = (math.log(R_CF) - math.log(R_SMALL)) / nr
        self.dth = math.pi / nt
        # ring radii, plus one guard ring for rounding at |u| -> R_CF
        rad = np.exp(math.log(R_SMALL) + (np.arange(nr + 1) + 0.5) * self.drho)
        theta = np.arange(nt + 1) * self.dth            # upper half, 0 .. pi
        U = rad[:, None] * np.exp(1j * theta)[None, :]
        U[:, 0] = rad + 0j                                # exactly on the axes
        U[:, nt] = -rad + 0j                              # upper side of the cut
        E = np.empty_like(U)

        # (a) nodes on the upper side of the cut: E(-x+i0) = -e^-x Ei(x) - i pi e^-x
        for i, x in enumerate(rad):
            re, im = _scaled_ei_decimal(float(x))
            E[i, nt] = complex(-re, -im)

        # (b) off-cut nodes: continued fraction, levels from the convergence
        #     model N ~ 100/(|u| sin^2(d/2)), d = pi - arg u (measured, +margin)
        dpi = math.pi - theta
        s2 = rad[:, None] * np.sin(dpi / 2)[None, :] ** 2
        nlev = np.ceil(120.0 / np.maximum(s2, 1e-300)) + 20
        use_cf = nlev <= 2000
        use_cf[:, nt] = False
        E[use_cf] = _cf_per_node(U[use_cf], nlev[use_cf].astype(np.int64))

        # (c) remaining nodes hug the cut (|u|(1-cos d) < 0.12, so the error
        #     growth factor e^{Re h} of the steps is < 1.13): Taylor steps
        #     along the ring, starting from the node on the cut.
        for j in range(nt - 1, -1, -1):
            m = ~use_cf[:, j]
            if not m.any():
                break
            u_prev, u_new = U[m, j + 1], U[m, j]
            a = _taylor_coefficients(u_prev, E[m, j + 1], 30)
            E[m, j] = _horner(a, u_new - u_prev)

        # full circle: J = 0 .. 2 nt  <->  arg = -pi + J dth ; lower half = conj
        Uf = np.concatenate([np.conj(U[:, nt:0:-1]), U], axis=1)
        Ef = np.concatenate([np.conj(E[:, nt:0:-1]), E], axis=1)
        self.ncol = 2 * nt + 1
        u0 = Uf.ravel()
        coef = _taylor_coefficients(u0, Ef.ravel(), K)
        # one extra pseudo-node for region S: u0 = 0 with the coefficients of F
        assert len(_C_SMALL) <= K
        cs = np.zeros((K, 1), dtype=complex)
        cs[:len(_C_SMALL), 0] = _C_SMALL
        self.series_node = u0.size
        self.u0 = np.ascontiguousarray(np.concatenate([u0, [0j]]))
        self.coef = np.ascontiguousarray(np.concatenate([coef, cs], axis=1))
        # index arithmetic: ring = trunc(log|u| * a1 + a0), col = trunc(arg * b1 + b0)
        self.a1 = 1.0 / self.drho
        self.a0 = -math.log(R_SMALL) / self.drho
        self.b1 = 1.0 / self.dth
        self.b0 = math.pi / self.dth + 0.5


_TABLE = None


def _table() -> _Table:
    global _TABLE
    if _TABLE is None:
        _TABLE = _Table()
    return _TABLE


# ---------------------------------------------------------------------------
# Region evaluators (compact complex arrays in, compact arrays out)
# ---------------------------------------------------------------------------
def _eval_small(z: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Region S alone: E = e^u (F(u) - log u), Horner with scalar coefficients."""
    c = _C_SMALL
    acc = z * c[-1]
    acc += c[-2]
    for ck in c[-3::-1]:
        acc *= z
        acc += ck
    lg = np.empty_like(z)
    np.log(r, out=lg.real)                       # log u = log|u| + i arg u,
    np.arctan2(z.imag, z.real, out=lg.imag)      # a signed zero picks the side
    acc -= lg
    acc *= np.exp(z)
    if r.min() == 0.0:
        acc[r == 0.0] = np.inf                   # E(0) = E1(0) = +inf
    return acc


def _eval_table(z: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Region T only."""
    return _eval_near(z, r, with_series=False)


def _eval_near(z: np.ndarray, r: np.ndarray, with_series: bool = True) -> np.ndarray:
    """Region T, plus the elements of S in the same Horner pass: those use the
    pseudo-node u0 = 0 whose coefficients are those of F, then E = e^u (F - log u)."""
    tab = _TABLE if _TABLE is not None else _table()
    logr = np.log(r)
    arg = np.arctan2(z.imag, z.real)             # in [-pi, pi]; signed zero -> side
    t = logr * tab.a1
    t += tab.a0
    s = arg * tab.b1
    s += tab.b0
    idx = t.astype(np.intp)                      # ring (trunc == floor, t >= 0 in T)
    idx *= tab.ncol
    idx += s.astype(np.intp)                     # sector (nearest node in arg)
    if with_series:
        small = r < R_SMALL
        np.putmask(idx, small, tab.series_node)
    h = z - tab.u0[idx]
    a = np.take(tab.coef, idx, axis=1)
    acc = a[-1]
    for k in range(a.shape[0] - 2, -1, -1):
        acc *= h
        acc += a[k]
    j = np.flatnonzero(small) if with_series else ()
    if len(j):                                   # region S: E = e^u (F(u) - log u)
        e = acc[j]
        lg = np.empty_like(e)
        np.take(logr, j, out=lg.real)
        np.take(arg, j, out=lg.imag)
        e -= lg
        e *= np.exp(z[j])
        rj = r[j]
        if rj.min() == 0.0:
            e[rj == 0.0] = np.inf                # E(0) = E1(0) = +inf
        acc[j] = e
    _exact_imag_on_cut(z, acc)
    return acc


def _exact_imag_on_cut(z: np.ndarray, e: np.ndarray) -> None:
    """On the cut, Im E(-x +- i0) = -+ pi e^-x exactly.  (The expansions above
    are accurate relative to |E| but not to this exponentially small part.)"""
    y = z.imag
    cut = y == 0.0
    if cut.any():
        cut &= z.real < 0.0
        e.imag[cut] = -np.copysign(np.pi * np.exp(z.real[cut]), y[cut])


def _eval_large(z: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Region C: E(u) ~= sum_j w_j/(u + x_j), 11-point Gauss-Laguerre."""
    q = z + _GL_XC                               # (11, m)
    np.divide(_GL_WC, q, out=q)
    e = q.sum(axis=0)
    _exact_imag_on_cut(z, e)
    if r.max() == np.inf:                        # |u| overflows or u is infinite
        inf = np.isinf(z.real) | np.isinf(z.imag)
        e[inf] = 0.0                             # E(u) ~ 1/u -> 0
    return e


def exp1_scaled(u):
    r"""Scaled exponential integral :math:`E(u) = e^{u} E_1(u)` for complex ``u``.

    Parameters
    ----------
    u : array_like or scalar
        Complex (or real) argument(s).  Real input is treated as ``u + 0j``.

    Returns
    -------
    numpy.ndarray
        complex128 array with the shape of ``u`` (0-d for a scalar).

    Branch convention
    -----------------
    Principal branch, cut along the negative real axis; on the cut the sign
    of the zero imaginary part selects the side (as ``scipy`` does for
    ``|u| < 40``; ``scipy`` ignores ``-0.0`` beyond that, this function does
    not):

    * ``u = -x + 0j``  (and real input ``-x``) -> upper side,
      :math:`E_1(-x+i0) = -\mathrm{Ei}(x) - i\pi`;
    * ``u = complex(-x, -0.0)`` -> lower side,
      :math:`E_1(-x-i0) = -\mathrm{Ei}(x) + i\pi`.

    On the cut the imaginary part of ``E`` is :math:`\mp\pi e^{-x}` to full
    relative accuracy even where it is far below the real part, so its sign
    is always right.  :math:`E(\bar u) = \overline{E(u)}` holds to rounding.
    NaN in gives NaN out (no exception); ``E(0) = inf``; ``E(u) -> 0`` for
    ``|u| -> inf``.

    Method
    ------
    The array is split by ``|u|`` into three regions (index arrays from
    boolean masks); each region is evaluated with a fixed number of terms on
    its own elements only, with no per-element Python work.

    S, ``|u| < 0.5``: power series,
        :math:`E(u) = e^{u}\,(F(u) - \log u)`,
        :math:`F(u) = -\gamma - \sum_{k\ge1} (-u)^k/(k\,k!)`, 14 terms by
        Horner; ``log u = log|u| + i atan2(Im u, Re u)``, so a signed zero
        picks the side of the cut.  No cancellation for ``|u| < 0.5``.  If S
        has at most 400 elements they ride along in the Horner pass of T (as
        a pseudo-cell with node 0 and the coefficients of F), which saves
        numpy calls on small arrays; otherwise S gets its own pass.
    T, ``0.5 <= |u| < 40``: table of Taylor expansions,
        :math:`E(u) = \sum_{k<14} a_k (u-u_0)^k` about the centre ``u0`` of a
        log-polar cell (44 rings in ``log|u|`` x 65 sectors in ``arg u``; the
        sectors are centred on nodes lying exactly on the upper and lower side
        of the cut and on the positive axis; ``|u-u0| <= 0.071|u0|``).  From
        ``E' = E - 1/u``: :math:`a_k = (a_{k-1} + (-1/u_0)^k)/k`.  The node
        values are computed once, on first use (~15 ms): on the cut from
        :math:`-e^{-x}\mathrm{Ei}(x) \mp i\pi e^{-x}` with the positive-term
        series of Ei in 45-digit ``decimal`` arithmetic; elsewhere from the
        Stieltjes continued fraction
        :math:`E(u) = 1/(u+1-1^2/(u+3-2^2/(u+5-\dots)))` run backwards with a
        per-node number of levels (measured convergence model
        :math:`\approx 100/(|u|\sin^2(d/2))`, ``d = pi - |arg u|``, capped at
        2000); the few nodes hugging the cut where that is not enough are
        reached by 30-term Taylor steps along their ring, starting on the cut.
        Lower-half-plane nodes are the conjugates.  Node values agree with
        mpmath to ``<= 4.3e-16``.
    C, ``|u| >= 40``: 11-point Gauss-Laguerre rule,
        :math:`E(u) = \int_0^\infty e^{-t}/(u+t)\,dt \approx
        \sum_j w_j/(u+x_j)` (identical to the continued fraction above cut
        after 11 partial denominators), summed smallest term first.  Its poles
        ``-x_j`` lie at ``|u| <= 33.5``.  Near the cut it misses only the
        Stokes term ``~ 2 pi i e^u``, i.e. ``<= 2 pi |u| e^{-|u|} = 1.1e-15``
        relative; exactly on the cut the imaginary part is set exactly.

    Why these boundaries (errors measured against mpmath): the power series
    of ``E1`` cancels like :math:`e^{|u|(1+\cos\arg u)}` (a 1e3 loss at
    ``|u| ~ 7`` on the imaginary axis, worse in the right half plane) and the
    continued fraction needs ~ :math:`100/(|u|\sin^2(d/2))` levels, i.e.
    hundreds to thousands within ~0.5 rad of the cut for ``|u| <~ 30`` and
    ~50-200 even on the imaginary axis for ``|u| <~ 4``.  The table has a
    uniform cost everywhere in between.  ``R_CF = 40`` is where a short
    fraction/quadrature becomes accurate in *every* direction including the
    cut: at ``|u| in [40, 41]`` 9 points give 1.8e-15, 11 points 6e-16 (the
    Stokes limit), 12 no better; at ``|u| = 36`` the Stokes term alone is
    3e-14.  ``R_SMALL = 0.5`` is the largest radius whose series needs no
    more terms than a table cell (14), so that S can share T's Horner pass;
    the series itself would stay accurate to ``|u| ~ 2``.

    Accuracy
    --------
    Relative error ``|E - E_ref|/|E_ref|`` against mpmath (30-40 digits) on
    ~10^5 random and structured points (log-uniform
    ``1e-12 <= |u| <= 1e4`` in all directions, both sides of the cut down to
    ``|Im u| = 1e-300``, the imaginary axis, dense sets straddling
    ``|u| = 0.5`` and ``|u| = 40``, and the corners of every table cell):
    maximum ``3.3e-15``, 99th percentile ``~5e-16``, median ``~5e-17``.
    The largest errors are near the corners of the outer cells of region T
    (``|u| ~ 30-40``): the ~1e-16 error of a node value ``E(u0)`` grows there
    like ``|e^{u-u0}|`` (the homogeneous solution of ``E' = E - 1/u``).
    The same accuracy holds beyond ``1e4`` and below ``1e-12``.

    Performance
    -----------
    (``bench/bench_special.py``; 1000 points of the caller's left-half-plane
    distribution) ~90 ns/point, about 6x ``np.exp(u) * scipy.special.exp1(u)``
    on the development machine; ~50 ns/point for 10^4 points (12x).  Small
    arrays are bound by numpy call overhead (~45 us per call for 100 points,
    about the same as scipy).  The first call builds the table (~15 ms).
    """
    z = np.asarray(u, dtype=np.complex128)
    shape = z.shape
    z = z.reshape(-1)
    r = np.abs(z)
    out = np.empty(z.shape, dtype=np.complex128)
    out.fill(complex(np.nan, np.nan))            # NaN input stays NaN (in no region)
    small = r < R_SMALL                          # NaN is in no region: stays NaN
    n_small = int(np.count_nonzero(small))
    if n_small > _SEPARATE_S:
        # many elements in S: a separate series pass (scalar coefficients, no
        # gather) is cheaper than riding along in the table's Horner pass
        passes = ((np.flatnonzero(small), _eval_small),
                  (np.flatnonzero((r >= R_SMALL) & (r < R_CF)), _eval_table))
    else:
        passes = ((np.flatnonzero(r < R_CF), _eval_near if n_small else _eval_table),)
    passes += ((np.flatnonzero(r >= R_CF), _eval_large),)
    with np.errstate(all="ignore"):
        for idx, evaluate in passes:
            if idx.size:
                zi = z[idx]
                out[idx] = evaluate(zi, np.abs(zi))
    return out.reshape(shape)
