"""Compiled kernels of the 2D section solver (docs/theory/compiled_kernels.md, "Section kernels").

The wave part of the influence coefficients (``hydro.section.green.wave_influence_from_nodes`` of the node values of
``node_values_from_offsets``) is, for a stack of frequencies, a few million evaluations of the scaled exponential
integral E(u) = e^u E1(u) (``hydro.section.special.exp1_scaled``) and of the complex logarithm and exponential. As
numpy array expressions each of them is a pass over memory with temporaries; here the same formulas are one loop
per (frequency, field row) over the panel nodes (``wave_influence_stack``, ``node_values_stack``), with

* E(u) by the same method as ``exp1_scaled`` (series for |u| < R_SMALL, the same Taylor table for
  R_SMALL <= |u| < R_CF, the same Gauss-Laguerre rule beyond; the exact imaginary part on the cut), one point at a
  time (``exp1_scaled_point``);
* the frequency-independent factors taken out of the loop: with Z = K q, q = (z + zeta) + j(eta - y) (the node
  offsets), ln Z = ln K + ln q (so ln|Z| and arg Z, and the arg of u = -Z that selects the table sector, come from
  ln|q|, arg q, arg(-q) computed once per section), |u| = K |q|, and
  e^{-Z} = e^{-K(z - j y)} e^{-K(zeta + j eta)}: a field-row factor times a node factor, 2 (rows + nodes) complex
  exponentials per frequency instead of rows x nodes.

The O(tau) problem's matrices from stored node values (``influence_from_node_values``,
``drift_influence_from_node_values``), the least-squares solve from numpy's compact QR
(``least_squares_from_raw_qr``) and the far-field panel integrals (``far_field_integrals``) are the other kernels.

Numerically these agree with the numpy route to rounding (ln K + ln|q| against ln|K q| is one ulp of ln|Z|;
e^{-Z} from the two factors differs by a few ulp of the phase K |eta - y|), amplified where the formulas divide
node-value differences by K or K^2 at long waves; tests/test_section_kernels.py compares the two and the compiled
kernels with their interpreted source. The kernels are written for numba (``hydro.compiled.kernel``); interpreted,
the solver keeps the numpy route (hydro.section.stacked, solver, drift_problem), for which the kernels' Python loops
would be far slower.
"""

from __future__ import annotations

import cmath
import math

import numpy as np

from hydro.compiled import kernel
from hydro.section import special

__all__ = ["exp1_scaled_point", "wave_influence_stack", "node_values_stack", "influence_from_node_values",
           "drift_influence_from_node_values", "influence_matrices", "drift_influence_matrices", "far_field_integrals",
           "least_squares_from_raw_qr", "offsets_geometry", "table_arrays"]

_PI = math.pi
_R_SMALL = special.R_SMALL
_R_CF = special.R_CF


def offsets_geometry(offsets: np.ndarray) -> tuple:
    """The frequency-independent factors of the node values of ``offsets`` q (n_rows, n_nodes) complex: |q|, ln|q|,
    arg q and arg u for u = -K q (K > 0; the upper side of the cut when Im u = 0, as ``green._wave_function_S``)."""
    q = np.ascontiguousarray(offsets, dtype=np.complex128)
    absq = np.abs(q)
    with np.errstate(divide="ignore"):
        logabs = np.log(absq)
    arg_q = np.arctan2(q.imag, q.real)
    u_im = -q.imag
    u_im = np.where(u_im == 0.0, 0.0, u_im)   # -0.0 -> +0.0: the upper side of the cut
    arg_u = np.arctan2(u_im, -q.real)
    return q, absq, logabs, arg_q, arg_u


_TABLE_ARRAYS = None


def _even_count(c: np.ndarray) -> np.ndarray:
    """Coefficients along the last axis padded with a zero to an even count (the even/odd Horner pairs)."""
    if c.shape[-1] % 2:
        c = np.concatenate([c, np.zeros(c.shape[:-1] + (1,), c.dtype)], axis=-1)
    return np.ascontiguousarray(c)


def _series_cut_radii(c: np.ndarray, tol: float = 2.0 ** -54 * 0.55) -> np.ndarray:
    """rho_p (p = 0 .. len(c)/2 - 1): below |u| = rho_p the terms c_k u^k, k >= 2p, of the series sum to less than
    tol (0.55 <= |E1(u)| for |u| <= R_SMALL: a relative error < 2^-54), by bisection; rho_0 = 0 (never cut)."""
    k = np.arange(c.size)
    out = np.zeros(c.size // 2)
    for p in range(1, c.size // 2):
        tail = lambda r: np.sum(np.abs(c[2 * p:]) * r ** k[2 * p:])
        lo, hi = 0.0, special.R_SMALL
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if tail(mid) < tol else (lo, mid)
        out[p] = lo
    return out


def table_arrays() -> tuple:
    """(u0, coef (n_cells, n_terms), small-series coefficients, Gauss-Laguerre nodes and weights (largest node
    first), index = (a1, a0, b1, b0, ncol, 0, the series' cut radii)) of ``special.exp1_scaled``'s table and
    series, laid out for ``exp1_scaled_point`` (coefficient counts padded with zeros to even counts)."""
    global _TABLE_ARRAYS
    if _TABLE_ARRAYS is None:
        tab = special._table()
        c_small = _even_count(np.asarray(special._C_SMALL, dtype=np.float64))
        _TABLE_ARRAYS = (np.ascontiguousarray(tab.u0), _even_count(tab.coef.T), c_small,
                         np.ascontiguousarray(special._GL_X[::-1]), np.ascontiguousarray(special._GL_W[::-1]),
                         np.r_[tab.a1, tab.a0, tab.b1, tab.b0, float(tab.ncol), 0.0, _series_cut_radii(c_small)])
    return _TABLE_ARRAYS


@kernel(inline=True)
def exp1_scaled_point(ur, ui, r, log_r, arg, eu, u0, coef, c_small, gl_x, gl_w, index):
    """E(u) = e^u E1(u) of ``special.exp1_scaled`` at one point u = ur + i ui (ui = +0 on the cut's upper side),
    given r = |u|, log_r = ln|u|, arg = arg u and eu = e^u; the table arrays as ``table_arrays``.

    The polynomials (the series' F(u), a cell's Taylor expansion in h = u - u0) are evaluated as
    p(h) = p_even(h^2) + h p_odd(h^2), two Horner recurrences side by side (half the dependent steps of one).
    The series is cut after the last term that can matter at |u| (``index[6:]``: the radii below which the
    top pairs of terms are below 2^-54 of the sum)."""
    if r < _R_SMALL:                                          # series: E = e^u (F(u) - ln u)
        if r == 0.0:
            return complex(np.inf, 0.0)
        hr, hi = ur, ui
        h2r = hr * hr - hi * hi
        h2i = 2.0 * hr * hi
        m = c_small.shape[0] - 2
        while m > 0 and r < index[6 + m // 2]:                # drop the pairs too small to matter
            m -= 2
        er, ei = c_small[m], 0.0
        odr, odi = c_small[m + 1], 0.0
        for k in range(m - 2, -1, -2):
            t = er * h2r - ei * h2i + c_small[k]
            ei = er * h2i + ei * h2r
            er = t
            t = odr * h2r - odi * h2i + c_small[k + 1]
            odi = odr * h2i + odi * h2r
            odr = t
        fr = er + (odr * hr - odi * hi) - log_r
        fi = ei + (odr * hi + odi * hr) - arg
        return complex(fr * eu.real - fi * eu.imag, fr * eu.imag + fi * eu.real)
    if r < _R_CF:                                             # Taylor table about the cell's node u0
        ring = int(log_r * index[0] + index[1])
        cell = ring * int(index[4]) + int(arg * index[2] + index[3])
        c0 = u0[cell]
        hr = ur - c0.real
        hi = ui - c0.imag
        h2r = hr * hr - hi * hi
        h2i = 2.0 * hr * hi
        m = coef.shape[1] - 2
        c = coef[cell, m]
        er, ei = c.real, c.imag
        c = coef[cell, m + 1]
        odr, odi = c.real, c.imag
        for k in range(m - 2, -1, -2):
            c = coef[cell, k]
            t = er * h2r - ei * h2i + c.real
            ei = er * h2i + ei * h2r + c.imag
            er = t
            c = coef[cell, k + 1]
            t = odr * h2r - odi * h2i + c.real
            odi = odr * h2i + odi * h2r + c.imag
            odr = t
        acc = complex(er + (odr * hr - odi * hi), ei + (odr * hi + odi * hr))
    else:                                                     # Gauss-Laguerre, smallest term first
        if math.isinf(r):
            return complex(0.0, 0.0)
        u = complex(ur, ui)
        acc = complex(0.0, 0.0)
        for k in range(gl_x.shape[0]):
            acc += gl_w[k] / (u + gl_x[k])
    if ui == 0.0 and ur < 0.0:                                # on the cut: Im E = -+ pi e^{-x} exactly
        acc = complex(acc.real, -math.copysign(_PI * math.exp(ur), ui))
    return acc


@kernel(inline=True)
def _node_S(k, log_k, q, absq, logabs, arg_u, eu, u0, coef, c_small, gl_x, gl_w, index):
    """S of one (field row, panel node) pair at the wave number k (``green.node_values_from_offsets``): Z = k q,
    E(u) at u = -Z (``exp1_scaled_point``, given |u| = k |q|, ln|u| = ln k + ln|q|, arg u and e^{-Z} = eu) plus
    the residue term -+ i pi e^{-Z} of the side of the cut (upper: Im u >= 0, a signed zero counted as +0)."""
    ui = -(k * q.imag)
    upper = ui >= 0.0
    if ui == 0.0:
        ui = 0.0
    E = exp1_scaled_point(-(k * q.real), ui, k * absq, log_k + logabs, arg_u, eu, u0, coef, c_small, gl_x, gl_w,
                          index)
    if upper:
        return E + complex(-_PI * eu.imag, _PI * eu.real)
    return E + complex(_PI * eu.imag, -_PI * eu.real)


@kernel(inline=True)
def _node_factors(k, node_z, node_y, col):
    """The panel nodes' factor of e^{-Z} = e^{-k(z - jy)} e^{-k(zeta + j eta)} at the wave number k into col (the
    field row's factor is the other one); returns ln k."""
    for j in range(col.shape[0]):
        col[j] = cmath.exp(complex(-k * node_z[j], -k * node_y[j]))
    return math.log(k)


@kernel
def node_values_stack(K, q, absq, logabs, arg_q, arg_u, row_y, row_z, node_y, node_z,
                      u0, coef, c_small, gl_x, gl_w, index, S, logZ, emZ):
    """``green.node_values_from_offsets`` of the offsets q = (z + zeta) + j(eta - y) (n_rows, n_nodes) at the wave
    numbers K (n_freq,): fills S, ln Z and e^{-Z} (n_freq, n_rows, n_nodes). row_y/row_z: the field points,
    node_y/node_z: the panel nodes; absq ... arg_u from ``offsets_geometry``."""
    nf = K.shape[0]
    n_rows, n_nodes = q.shape
    col = np.empty(n_nodes, dtype=np.complex128)
    for f in range(nf):
        k = K[f]
        log_k = _node_factors(k, node_z, node_y, col)
        for i in range(n_rows):
            row = cmath.exp(complex(-k * row_z[i], k * row_y[i]))
            for j in range(n_nodes):
                eu = row * col[j]
                S[f, i, j] = _node_S(k, log_k, q[i, j], absq[i, j], logabs[i, j], arg_u[i, j], eu,
                                     u0, coef, c_small, gl_x, gl_w, index)
                logZ[f, i, j] = complex(log_k + logabs[i, j], arg_q[i, j])
                emZ[f, i, j] = eu


@kernel
def wave_influence_stack(K, q, absq, logabs, arg_q, arg_u, row_y, row_z, node_y, node_z, e_mith, G_rank, D_rank,
                         u0, coef, c_small, gl_x, gl_w, index, G, D):
    """G = G_rank + G_wave, D = D_rank + D_wave of ``green.wave_influence_from_nodes`` for the node values of
    ``node_values_stack`` (same arguments), computed node by node without storing them:
        G_wave = [Re(e^{-j theta} dH1) + i Re(-e^{-j theta} d e^{-Z})] / K,   H1 = (S + ln Z)/pi,
        D_wave = Im(dS)/pi - i Im(d e^{-Z}),
    d = value at the panel's second node minus the value at its first, e_mith = e^{-j theta} per panel.

    G, D: (1, n_freq, n_rows, n_panels) receive the matrices; or, for a mirror-symmetric panel set (panel p and
    n_panels-1-p mirror images), (2, n_freq, n_rows, n_panels/2) receive their parity pairs
    M+- = M[:, :h] +- M[:, mirror] (``stacked._Symmetric.pair``)."""
    nf = K.shape[0]
    n_rows, n_nodes = q.shape
    n = n_nodes - 1
    paired = G.shape[0] == 2
    h = G.shape[3]
    col = np.empty(n_nodes, dtype=np.complex128)
    g_row = np.empty(n, dtype=np.complex128)
    d_row = np.empty(n, dtype=np.complex128)
    for f in range(nf):
        k = K[f]
        log_k = _node_factors(k, node_z, node_y, col)
        for i in range(n_rows):
            row = cmath.exp(complex(-k * row_z[i], k * row_y[i]))
            s_prev_im = 0.0
            h_prev_re = 0.0
            h_prev_im = 0.0
            e_prev = complex(0.0, 0.0)
            for j in range(n_nodes):
                eu = row * col[j]
                Sv = _node_S(k, log_k, q[i, j], absq[i, j], logabs[i, j], arg_u[i, j], eu,
                             u0, coef, c_small, gl_x, gl_w, index)
                s_re = Sv.real
                s_im = Sv.imag
                h_re = (s_re + (log_k + logabs[i, j])) / _PI
                h_im = (s_im + arg_q[i, j]) / _PI
                if j > 0:
                    p = j - 1
                    em = e_mith[p]
                    dh_re = h_re - h_prev_re
                    dh_im = h_im - h_prev_im
                    de = eu - e_prev
                    g_re = (em.real * dh_re - em.imag * dh_im) / k
                    g_im = -(em.real * de.real - em.imag * de.imag) / k
                    g_row[p] = complex(G_rank[i, p] + g_re, g_im)
                    d_row[p] = complex(D_rank[i, p] + (s_im - s_prev_im) / _PI, -de.imag)
                s_prev_im = s_im
                h_prev_re = h_re
                h_prev_im = h_im
                e_prev = eu
            if paired:
                for p in range(h):
                    G[0, f, i, p] = g_row[p] + g_row[n - 1 - p]
                    G[1, f, i, p] = g_row[p] - g_row[n - 1 - p]
                    D[0, f, i, p] = d_row[p] + d_row[n - 1 - p]
                    D[1, f, i, p] = d_row[p] - d_row[n - 1 - p]
            else:
                for p in range(n):
                    G[0, f, i, p] = g_row[p]
                    D[0, f, i, p] = d_row[p]


@kernel
def far_field_integrals(K, gy, gz, gw, ny, nz, E_int, dE_int):
    """Panel integrals of E+- = e^{-K(zeta -+ i eta)} and of dE+-/dn = E+- (-K n_z +- i K n_y) (the normal constant
    on a panel) for ``SectionSolver._far_field``, by the Gauss points (gy, gz, weights gw: (n_panels, order)), for
    every K (n_freq,): E_int, dE_int (n_freq, 2, n_panels), index 0 for the + side (y -> +inf), 1 for the - side."""
    nf = K.shape[0]
    n, order = gy.shape
    for f in range(nf):
        k = K[f]
        for p in range(n):
            c_sum = 0.0
            s_sum = 0.0
            for o in range(order):
                a = math.exp(-k * gz[p, o]) * gw[p, o]
                c_sum += a * math.cos(k * gy[p, o])
                s_sum += a * math.sin(k * gy[p, o])
            e_plus = complex(c_sum, s_sum)
            e_minus = complex(c_sum, -s_sum)
            E_int[f, 0, p] = e_plus
            E_int[f, 1, p] = e_minus
            dE_int[f, 0, p] = e_plus * complex(-k * nz[p], k * ny[p])
            dE_int[f, 1, p] = e_minus * complex(-k * nz[p], -k * ny[p])


@kernel
def least_squares_from_raw_qr(h, tau, b, x):
    """x = R^-1 (Q^H b)[:n] for each matrix of a stack factorised by ``numpy.linalg.qr(A, mode='raw')``: the
    least-squares solutions of A x = b. h (n_mat, n, m) holds LAPACK's geqrf result transposed (row k: column k of
    R above the diagonal, the Householder vector v_k below it, v_k[k] = 1), tau (n_mat, n) the reflector factors
    (Q = H_0 ... H_{n-1}, H_k = I - tau_k v_k v_k^H); b (n_mat, m, n_rhs), x (n_mat, n, n_rhs) filled."""
    n_mat, n, m = h.shape
    n_rhs = b.shape[2]
    w = np.empty(m, dtype=np.complex128)
    for a in range(n_mat):
        for c in range(n_rhs):
            for r in range(m):
                w[r] = b[a, r, c]
            for k in range(n):                      # w <- H_k^H w = w - conj(tau_k) v_k (v_k^H w)
                s = w[k]
                for r in range(k + 1, m):
                    v = h[a, k, r]
                    s += complex(v.real * w[r].real + v.imag * w[r].imag, v.real * w[r].imag - v.imag * w[r].real)
                t = tau[a, k]
                s = complex(t.real * s.real + t.imag * s.imag, t.real * s.imag - t.imag * s.real)
                w[k] -= s
                for r in range(k + 1, m):
                    w[r] -= s * h[a, k, r]
            for i in range(n - 1, -1, -1):          # back substitution, R[i, j] = h[j, i]
                s = w[i]
                for j in range(i + 1, n):
                    s -= h[a, j, i] * x[a, j, c]
                x[a, i, c] = s / h[a, i, i]



@kernel(inline=True)
def _store_row(M, f, i, row, n):
    """Row `row` (n_panels,) into M[:, f, i]: as it is (M (1, ...)) or as its parity pair (M (2, n_freq, n_rows,
    n_panels/2): M+- = row[:h] +- row[mirror], ``stacked._Symmetric.pair``)."""
    if M.shape[0] == 2:
        for p in range(M.shape[3]):
            M[0, f, i, p] = row[p] + row[n - 1 - p]
            M[1, f, i, p] = row[p] - row[n - 1 - p]
    else:
        for p in range(n):
            M[0, f, i, p] = row[p]


@kernel
def influence_from_node_values(K, S, logZ, emZ, e_mith, G_rank, D_rank, G, D):
    """G = G_rank + G_wave, D = D_rank + D_wave of ``green.wave_influence_from_nodes`` from stored node values
    (S, ln Z, e^{-Z}: (n_freq, n_rows, n_nodes)); G, D (1, n_freq, n_rows, n_panels) or parity pairs (2, n_freq,
    n_rows, n_panels/2). The arithmetic of ``wave_influence_stack`` per element."""
    nf, n_rows, n_nodes = S.shape
    n = n_nodes - 1
    g_row = np.empty(n, dtype=np.complex128)
    d_row = np.empty(n, dtype=np.complex128)
    for f in range(nf):
        k = K[f]
        for i in range(n_rows):
            for p in range(n):
                em = e_mith[p]
                h_a = S[f, i, p] + logZ[f, i, p]
                h_b = S[f, i, p + 1] + logZ[f, i, p + 1]
                dh = complex(h_b.real / _PI - h_a.real / _PI, h_b.imag / _PI - h_a.imag / _PI)
                de = emZ[f, i, p + 1] - emZ[f, i, p]
                g_row[p] = complex(G_rank[i, p] + (em.real * dh.real - em.imag * dh.imag) / k,
                                   -(em.real * de.real - em.imag * de.imag) / k)
                d_row[p] = complex(D_rank[i, p] + (S[f, i, p + 1].imag - S[f, i, p].imag) / _PI, -de.imag)
            _store_row(G, f, i, g_row, n)
            _store_row(D, f, i, d_row, n)


@kernel
def drift_influence_from_node_values(K, Z, S, logZ, emZ, e_mith, Gs0, Ds0, Gs1, Ds1):
    """G*_0, dG*_0/dn, G*_1, dG*_1/dn of ``green.drift_influence_from_nodes`` from stored node values (Z, S, ln Z,
    e^{-Z}: (n_freq, n_rows, n_nodes)); outputs as ``influence_from_node_values``'s. With k1 = (Z S + 1)/pi,
    k2 = -Z e^{-Z}, k1' = (S - Z S - 1)/pi, k2' = (Z - 1) e^{-Z}, K1 = -((Z + 1) S + ln Z)/pi, K2 = (Z + 1) e^{-Z}
    and d = second node minus first, e = e^{-j theta}:
        G*_0 = [-2 Re(e j dk2) + 2i Re(e j dk1)] / K,    dG*_0/dn = 2 Re dk2' - 2i Re dk1',
        G*_1 = -2 [Re(e dK1) + i Re(e dK2)] / K^2,        dG*_1/dn = 2 [Im dk1 + i Im dk2] / K."""
    nf, n_rows, n_nodes = Z.shape
    n = n_nodes - 1
    rows = np.empty((4, n), dtype=np.complex128)
    prev = np.empty(6, dtype=np.complex128)
    for f in range(nf):
        k = K[f]
        k2 = k * k
        for i in range(n_rows):
            for j in range(n_nodes):
                z = Z[f, i, j]
                s = S[f, i, j]
                em = emZ[f, i, j]
                zs = z * s
                k1 = complex((zs.real + 1.0) / _PI, zs.imag / _PI)
                k2n = -(z * em)
                k1p = complex((s.real - zs.real - 1.0) / _PI, (s.imag - zs.imag) / _PI)
                k2p = complex(z.real - 1.0, z.imag) * em
                z1 = complex(z.real + 1.0, z.imag)
                big1 = -(z1 * s + logZ[f, i, j])
                big1 = complex(big1.real / _PI, big1.imag / _PI)
                big2 = z1 * em
                if j > 0:
                    p = j - 1
                    e = e_mith[p]
                    dk1 = k1 - prev[0]
                    dk2 = k2n - prev[1]
                    dk1p = k1p - prev[2]
                    dk2p = k2p - prev[3]
                    dK1 = big1 - prev[4]
                    dK2 = big2 - prev[5]
                    # e j dk = (-e.imag + j e.real) dk
                    rows[0, p] = complex(-2.0 * (-e.imag * dk2.real - e.real * dk2.imag) / k,
                                         2.0 * (-e.imag * dk1.real - e.real * dk1.imag) / k)
                    rows[1, p] = complex(2.0 * dk2p.real, -2.0 * dk1p.real)
                    rows[2, p] = complex(-2.0 * (e.real * dK1.real - e.imag * dK1.imag) / k2,
                                         -2.0 * (e.real * dK2.real - e.imag * dK2.imag) / k2)
                    rows[3, p] = complex(2.0 * dk1.imag / k, 2.0 * dk2.imag / k)
                prev[0] = k1
                prev[1] = k2n
                prev[2] = k1p
                prev[3] = k2p
                prev[4] = big1
                prev[5] = big2
            _store_row(Gs0, f, i, rows[0], n)
            _store_row(Ds0, f, i, rows[1], n)
            _store_row(Gs1, f, i, rows[2], n)
            _store_row(Ds1, f, i, rows[3], n)


def _node_arrays(nv):
    """(K (n_freq,), Z, S, ln Z, e^{-Z} (n_freq, n_rows, n_nodes)) of NodeValues of one frequency or a stack."""
    K = np.atleast_1d(np.asarray(nv.K, dtype=float)).reshape(-1)
    arrays = [np.ascontiguousarray(a if a.ndim == 3 else a[None]) for a in (nv.Z, nv.S, nv.logZ, nv.emZ)]
    return (np.ascontiguousarray(K), *arrays)


def influence_matrices(nv, e_mith, G_rank, D_rank, paired: bool) -> tuple:
    """(G, D) by ``influence_from_node_values`` from NodeValues nv (one frequency: K a float, arrays (n_rows,
    n_nodes); or a stack), each (1 or 2, n_freq, n_rows, cols) (2: parity pairs)."""
    K, _Z, S, logZ, emZ = _node_arrays(nv)
    n = S.shape[2] - 1
    shape = (2, K.size, S.shape[1], n // 2) if paired else (1, K.size, S.shape[1], n)
    G, D = np.empty(shape, complex), np.empty(shape, complex)
    influence_from_node_values(K, S, logZ, emZ, e_mith, G_rank, D_rank, G, D)
    return G, D


def drift_influence_matrices(nv, e_mith, paired: bool) -> tuple:
    """(G*_0, dG*_0/dn, G*_1, dG*_1/dn) by ``drift_influence_from_node_values`` from NodeValues nv, shapes as
    ``influence_matrices``."""
    K, Z, S, logZ, emZ = _node_arrays(nv)
    n = S.shape[2] - 1
    shape = (2, K.size, S.shape[1], n // 2) if paired else (1, K.size, S.shape[1], n)
    out = tuple(np.empty(shape, complex) for _ in range(4))
    drift_influence_from_node_values(K, Z, S, logZ, emZ, e_mith, *out)
    return out
