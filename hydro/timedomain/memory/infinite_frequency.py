"""The infinite-frequency added mass A_inf, the damping B_inf and the speed stiffness D from a least-squares fit of the
Ogilvie relation to the table's A(omega), B(omega).

docs/theory/radiation_memory.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hydro.constants import MODES
from hydro.timedomain.memory.defaults import N_TAIL, PREFERRED_EXPONENT, SIGNIFICANT_IMPROVEMENT, TAIL_EXPONENTS
from hydro.timedomain.memory.kernels import (_band_kernel, _internal_time, _taper, ogilvie_added_mass,
                                            retardation_functions, significant_couplings, truncation_time)
from hydro.timedomain.memory.spectrum import (TailModel, _check_grid, _end_slope, _filon, _tail_coefficients,
                                             _tail_integral, _tail_rows)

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
