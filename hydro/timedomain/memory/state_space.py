"""Rational identification of K^(i omega) per coupling (vector fitting with passivity enforcement) and its
realisation as one state-space system zd = Ar z + Br xd, mu = Cr z.

docs/theory/radiation_memory.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hydro import limits
from hydro.constants import MODES
from hydro.timedomain.memory.defaults import COUPLING_THRESHOLD, POLE_FLOOR, TAPER_FRACTION
from hydro.timedomain.memory.infinite_frequency import InfiniteFrequencyEstimate, estimate_infinite_frequency
from hydro.timedomain.memory.kernels import (memory_frequency_response, retardation_functions, significant_couplings,
                                            truncation_time)
from hydro.timedomain.memory.spectrum import TailModel, _check_grid, fit_tail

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
    max_order = limits.check_memory_order(max_order, option="max_order")
    if not (isinstance(r2_target, (int, float)) and 0 < r2_target < 1):
        raise ValueError(f"r2_target must be in (0, 1), got {r2_target!r}")
    w = _check_grid(omega, A, B)
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    A_inf = np.asarray(A_inf, float)
    B_inf = np.asarray(B_inf, float)
    D = np.zeros((5, 5)) if D is None else np.asarray(D, float)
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


def build_memory(omega, A, B, A_inf_hint=None, B_inf=None, **fit_kwargs):
    """estimate_infinite_frequency + fit_state_space in one call; the estimate is attached as `.estimate`."""
    est = estimate_infinite_frequency(omega, A, B, A_inf_hint=A_inf_hint, B_inf=B_inf)
    ss = fit_state_space(omega, A, B, est.A_inf, est.B_inf, D=est.D, **fit_kwargs)
    ss.estimate = est
    return ss
