"""Order reduction of the fitted fluid memory by balanced truncation (docs/theory/radiation_memory.md, section 4a).

The fit (state_space.fit_state_space) gives every coupling K^_ij(s) its own block of states, although the couplings
of one input (sway-sway, roll-sway, yaw-sway, ...) share most of their dynamics. Balanced truncation of the whole
5 x 5 memory removes that redundancy: the system is balanced with its inputs and outputs scaled by
s_i = sqrt(max_w |K^_ii(i w)|) (so that coupling ij counts against sqrt(|K^_ii| |K^_jj|)), and the smallest order is
kept whose response differs from the fit's, on 0 and 2000 frequencies from omega_min/100 to 100 omega_max, by at
most rtol of each coupling's own largest magnitude, with stable poles and the diagonal terms no less passive than the
fit's. The bound ||K^ - K^_r||_inf <= 2 sum(discarded Hankel singular values) of the scaled system is reported. The
reduced system is returned in a real modal realisation (2 x 2 blocks of its complex pole pairs, each state scaled to
a unit input row, like the fit's), which keeps the eigenvectors of the time-domain model's step matrix as well
conditioned as the fit's (a balanced realisation is dense and makes them ~1000 times worse).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from hydro.timedomain.memory.defaults import REDUCTION_RTOL

__all__ = ["ReducedMemory", "balanced_truncation", "state_space_response", "reduction_grid"]


@dataclass
class ReducedMemory:
    """A memory zd = Ar z + Br xd, mu = Cr z after balanced_truncation: the orders before and after, the Hankel
    singular values of the scaled system, the bound 2 sum(discarded) (scaled units) and the largest change of a
    coupling's response over its own largest magnitude on reduction_grid (`max_relative_change`)."""

    Ar: np.ndarray
    Br: np.ndarray
    Cr: np.ndarray
    order_before: int
    order: int
    hankel_singular_values: np.ndarray
    bound: float
    max_relative_change: float


def reduction_grid(omega) -> np.ndarray:
    """The frequencies a reduction is checked on: 0 and 2000 from omega_min/100 to 100 omega_max (log-spaced)."""
    w = np.asarray(omega, float)
    return np.concatenate([[0.0], np.geomspace(w[0] / 100.0, w[-1] * 100.0, 2000)])


def state_space_response(Ar, Br, Cr, omega) -> np.ndarray:
    """K^(i w) = Cr (i w I - Ar)^-1 Br, (n_omega, n_out, n_in) complex: through the eigenvectors of Ar when they are
    well conditioned, else one solve per frequency."""
    w = np.asarray(omega, float)
    Ar, Br, Cr = (np.asarray(x, float) for x in (Ar, Br, Cr))
    n = Ar.shape[0]
    if n == 0:
        return np.zeros((w.size, Cr.shape[0], Br.shape[1]), complex)
    lam, V = np.linalg.eig(Ar)
    if np.linalg.cond(V) < 1e8:
        return np.einsum("ik,wk,kj->wij", Cr @ V, 1.0 / (1j * w[:, None] - lam[None, :]), np.linalg.solve(V, Br))
    eye = np.eye(n)
    return np.stack([Cr @ np.linalg.solve(1j * wk * eye - Ar, Br) for wk in w])


def _factor(G):
    """L with L L^T = G for a symmetric positive semi-definite G (eigen-decomposition, negative round-off clipped)."""
    lam, V = np.linalg.eigh(0.5 * (G + G.T))
    return V * np.sqrt(np.clip(lam, 0.0, None))


def _real_modal_form(Ar, Br, Cr):
    """The same system in real modal form: a real pole a -> [a], a pair a +- i b -> [[a, b], [-b, a]] (the basis
    Re v, Im v of its eigenvector), modes ordered by |pole|, each state scaled so that its block's rows of Br have unit
    norm. None when the eigenvectors are too ill-conditioned for the transformation (cond > 1e8)."""
    lam, V = np.linalg.eig(Ar)
    n = lam.size
    tol = 1e-10 * max(1.0, float(np.abs(lam).max()))
    cols, sizes = [], []
    for k in np.argsort(np.abs(lam), kind="stable"):
        if abs(lam[k].imag) <= tol:
            cols.append(V[:, k].real)
            sizes.append(1)
        elif lam[k].imag > 0:
            cols += [V[:, k].real, V[:, k].imag]
            sizes.append(2)
    if len(cols) != n:
        return None
    T = np.column_stack(cols)
    if not np.all(np.isfinite(T)) or np.linalg.cond(T) > 1e8:
        return None
    A = np.linalg.solve(T, Ar @ T)
    B = np.linalg.solve(T, Br)
    C = Cr @ T
    scale = np.ones(n)
    k = 0
    for m in sizes:
        norm = float(np.linalg.norm(B[k:k + m]))
        scale[k:k + m] = norm if norm > 0 else 1.0
        k += m
    A = A * (scale[None, :] / scale[:, None])
    k = 0
    for m in sizes:                     # the exact block structure (round-off outside the blocks removed)
        block = A[k:k + m, k:k + m].copy()
        A[k:k + m, :] = 0.0
        A[k:k + m, k:k + m] = block
        k += m
    return A, B / scale[:, None], C * scale[None, :]


def balanced_truncation(Ar, Br, Cr, omega, rtol: float = REDUCTION_RTOL) -> ReducedMemory:
    """The smallest balanced truncation of the memory (Ar, Br, Cr) that meets the module's accuracy rule (rtol of
    each coupling's own largest magnitude on reduction_grid(omega), stable, diagonal terms as passive as the fit's), in
    real modal form; the system itself (order unchanged) if no smaller order does, if it is not stable or if the
    modal form cannot be taken."""
    if not (isinstance(rtol, (int, float)) and 0 < rtol < 1):
        raise ValueError(f"rtol must lie in (0, 1), got {rtol!r}")
    Ar, Br, Cr = (np.asarray(x, float) for x in (Ar, Br, Cr))
    n = Ar.shape[0]
    if Br.shape[1] != Cr.shape[0]:
        raise ValueError(f"a memory has as many outputs as inputs, got {Cr.shape[0]} and {Br.shape[1]}")
    unchanged = ReducedMemory(Ar, Br, Cr, n, n, np.zeros(0), 0.0, 0.0)
    if n == 0 or not np.all(np.linalg.eigvals(Ar).real < 0):
        return unchanged
    w = reduction_grid(omega)
    H = state_space_response(Ar, Br, Cr, w)
    size = np.abs(H).max(axis=0)                       # each coupling's own largest magnitude
    diag = np.diag(size)
    scale = np.sqrt(np.where(diag > 0, diag, np.maximum(size.max(axis=0), size.max(axis=1))))
    scale = np.where(scale > 0, scale, 1.0)
    reference = np.where(size > 1e-12 * size.max(), size, np.outer(scale, scale))  # absent couplings: s_i s_j
    allowed = rtol * reference
    Bs, Cs = Br / scale[None, :], Cr / scale[:, None]
    P = sla.solve_continuous_lyapunov(Ar, -Bs @ Bs.T)          # controllability Gramian
    Q = sla.solve_continuous_lyapunov(Ar.T, -Cs.T @ Cs)        # observability Gramian
    Lc, Lo = _factor(P), _factor(Q)
    U, hsv, Vt = np.linalg.svd(Lo.T @ Lc)
    least_real = np.array([np.min(H[:, i, i].real) for i in range(H.shape[1])])

    def truncate(r):
        if hsv[r - 1] <= 0.0:
            return None
        S = np.diag(hsv[:r] ** -0.5)
        T, Ti = Lc @ Vt[:r].T @ S, S @ U[:, :r].T @ Lo.T
        return _real_modal_form(Ti @ Ar @ T, Ti @ Br, Cr @ T)

    def change(sys_r):
        """The largest change over the coupling's size, or None when sys_r breaks the rule."""
        if sys_r is None or not np.all(np.isfinite(sys_r[0])) or not np.all(np.linalg.eigvals(sys_r[0]).real < 0):
            return None
        Hr = state_space_response(*sys_r, w)
        err = np.abs(Hr - H).max(axis=0)
        if np.any(err > allowed):
            return None
        for i in range(H.shape[1]):                    # the diagonal terms no less passive than the fit's
            if size[i, i] > 0 and np.min(Hr[:, i, i].real) < min(least_real[i], 0.0) - allowed[i, i]:
                return None
        return float(np.max(err / reference))

    lo, hi = 1, n        # the smallest acceptable order, by bisection (acceptance grows with the order)
    best = None
    while lo < hi:
        mid = (lo + hi) // 2
        sys_r = truncate(mid)
        c = change(sys_r)
        if c is not None:
            hi, best = mid, (mid, sys_r, c)
        else:
            lo = mid + 1
    if best is None:
        return unchanged
    r, (Ar_r, Br_r, Cr_r), c = best
    return ReducedMemory(Ar_r, Br_r, Cr_r, n, r, hsv, float(2.0 * hsv[r:].sum()), c)
