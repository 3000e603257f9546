"""One section at many frequencies at once: the engine of ``SectionSolver.solve_frequencies``.

The equations are those of ``SectionSolver.solve`` (radiation, diffraction, far field) and of
``hydro.section.drift_problem.solve_drift`` (the O(tau) problem), term by term; what changes is how the work is laid
out (docs/theory/section_solver.md, "Many frequencies at once"):

* every frequency-dependent array carries a leading frequency axis (n_freq, ...), so E1, the influence matrices,
  the least-squares factorisations (numpy's stacked QR) and the products are one call per block of frequencies
  instead of one per frequency;
* for a mirror-symmetric section the parity split is carried through. With the reflection T: (y, z) -> (-y, z),
  panel j <-> n-1-j and a field point P <-> TP, a kernel M that is even under T (G, dG/dn, G*_1, dG*_1/dn:
  M(TP; TQ) = M(P; Q)) has mirrored rows M(TP, j) = M(P, n-1-j), one that is odd (G*_0 = 2i d(G_K)/deta and its
  normal derivative: M(TP; TQ) = -M(P; Q)) has M(TP, j) = -M(P, n-1-j). So only the starboard field rows are
  computed, and a panel vector v splits into its symmetric and antisymmetric halves
  v_s = (v + v[::-1])/2, v_a = (v - v[::-1])/2 (first h = n/2 panels); then
      (M v)_s = M+ v_s, (M v)_a = M- v_a          (M even),
      (M v)_s = M- v_a, (M v)_a = M+ v_s          (M odd),      M+- = M[:, :h] +- M[:, mirror],
  which are the parity parts (b[:m] +- b[m:])/2 that ``solve`` forms from the mirrored rows. The waterline terms of
  the O(tau) problem swap the two waterline points under T and split likewise.

Results agree with the one-frequency path to rounding (tests/test_section_stack.py).
"""

from __future__ import annotations

import numpy as np

from hydro.compiled import COMPILED
from hydro.section import kernels
from hydro.section.drift_problem import DriftSectionResult, contour_node_values
from hydro.section.green import (NodeValues, _e_minus_itheta, drift_influence_from_nodes, green_wave_at_nodes,
                                 node_offsets, node_values_from_offsets, wave_influence_from_nodes)

__all__ = ["solve_stack"]


class _Asymmetric:
    """Panel vectors and row vectors as one block (all panels, all field rows)."""

    n_parts = 1

    def pair(self, M):
        return (M,)

    def functional(self, F):
        """A functional on panel vectors, F (k, n_panels), as it acts on the parts: F v = sum_k F_k v_k."""
        return [F]

    def project(self, W, op, parts, odd: bool = False):
        """sum_k W_k (M v)_k for W_k (n_freq, k, rows) acting on the row parts of M v."""
        return (W[0] @ op[0]) @ parts[0]

    def split(self, v):
        return [v]

    def join(self, parts):
        return parts[0]

    def apply(self, op, parts, odd: bool = False):
        return [op[0] @ parts[0]]


class _Symmetric:
    """Panel vectors as (symmetric, antisymmetric) halves on the starboard panels; kernels as (M+, M-) on the
    starboard field rows (module docstring)."""

    n_parts = 2

    def __init__(self, n_panels: int):
        h = n_panels // 2
        self.h = h
        self.mirror = np.arange(2 * h - 1, h - 1, -1)  # panels n-1 ... h: mirror images of panels 0 ... h-1

    def pair(self, M):
        left, right = M[..., : self.h], M[..., self.mirror]
        return (left + right, left - right)

    def functional(self, F):
        """F v = F+ v_s + F- v_a for v = join(v_s, v_a)."""
        return list(self.pair(F))

    def project(self, W, op, parts, odd: bool = False):
        """sum_k W_k (M v)_k (see apply) with the small left factors applied to the kernels first."""
        if odd:
            return (W[0] @ op[1]) @ parts[1] + (W[1] @ op[0]) @ parts[0]
        return (W[0] @ op[0]) @ parts[0] + (W[1] @ op[1]) @ parts[1]

    def split(self, v):
        h = self.h
        top, bottom = v[:, :h], v[:, ::-1][:, :h]
        return [0.5 * (top + bottom), 0.5 * (top - bottom)]

    def join(self, parts):
        s, a = parts
        return np.concatenate([s + a, (s - a)[:, ::-1]], axis=1)

    def apply(self, op, parts, odd: bool = False):
        if odd:
            return [op[1] @ parts[1], op[0] @ parts[0]]
        return [op[0] @ parts[0], op[1] @ parts[1]]


class _StackedLeastSquares:
    """QR factorisations of the collocation systems of every frequency of a block (one per parity for a
    symmetric section), A = D + 1/2 on the body rows; solve returns R^-1 Q^H b (least squares).

    with_pinv: keep R^-1 Q^H itself (``pinv``, the drift problem's left factors need it). Without it, and with the
    compiled kernels, only LAPACK's compact factorisation is kept (numpy's qr mode 'raw': no explicit Q) and each
    solve applies the reflectors and the back substitution to its right-hand sides
    (``kernels.least_squares_from_raw_qr``), a third of the work for a few right-hand sides."""

    def __init__(self, D_op: tuple, n_body: int, with_pinv: bool = True, stacked: np.ndarray | None = None):
        """stacked: the parts of D_op one after the other in one (n_parts * n_freq, rows, cols) array, when the
        caller has them so (it becomes A, modified in place)."""
        diag = np.arange(n_body)
        self.n_body = n_body
        nf = D_op[0].shape[0]
        self.n_freq = nf
        # the parities one after the other: one factorisation call for all
        A = np.concatenate(D_op, axis=0) if stacked is None else stacked
        A[:, diag, diag] += 0.5
        self.A = [A[k * nf:(k + 1) * nf] for k in range(len(D_op))]
        self.pinv = None
        if not with_pinv and COMPILED:
            self._raw = np.linalg.qr(A, mode="raw")
            return
        Q, R = np.linalg.qr(A, mode="reduced")
        # R is upper triangular: LU with partial pivoting leaves it as it is (no row exchanges, unit L), so this is
        # the back substitution R X = Q^H, done once for every right-hand side to come
        pinv = np.linalg.solve(R, np.swapaxes(Q.conj(), 1, 2))
        self.pinv = [pinv[k * nf:(k + 1) * nf] for k in range(len(D_op))]

    def solve(self, rhs: list) -> list:
        if self.pinv is not None:
            return [P @ b for P, b in zip(self.pinv, rhs)]
        h, tau = self._raw
        b = np.ascontiguousarray(np.concatenate(rhs, axis=0))
        x = np.empty((b.shape[0], h.shape[1], b.shape[2]), complex)
        kernels.least_squares_from_raw_qr(h, tau, b, x)
        nf = self.n_freq
        return [x[k * nf:(k + 1) * nf] for k in range(len(rhs))]

    def body_residual(self, phi: list, rhs: list) -> np.ndarray:
        """Per frequency: the relative residual of the body equations (the largest over the parities), as
        ``_LeastSquares.body_residual``."""
        nb = self.n_body
        norm = lambda a: np.sqrt(np.sum(a.real**2 + a.imag**2, axis=(1, 2)))
        res = np.zeros(phi[0].shape[0])
        for A, x, b in zip(self.A, phi, rhs):
            size = norm(b[:, :nb])
            r = norm(A[:, :nb] @ x - b[:, :nb])
            if len(self.A) == 1:
                res = r / np.maximum(size, 1e-300)
            else:  # a parity without forcing does not count
                res = np.maximum(res, np.where(size > 0, r / np.where(size > 0, size, 1.0), 0.0))
        return res


def _geometry(solver) -> dict:
    """Everything the stacked solve uses that does not depend on the frequency, computed once per solver."""
    if solver._stack_geometry is None:
        rows = solver._n_half_rows if solver.symmetric else solver._field_y.size
        n4g = solver._gy * solver._nz[:, None] - (solver._gz - solver.roll_centre_z) * solver._ny[:, None]
        ngauss = np.stack([np.broadcast_to(solver._ny[:, None], n4g.shape),
                           np.broadcast_to(solver._nz[:, None], n4g.shape), n4g])  # (3, n_panels, order)
        n_panels = solver.panels.n
        offsets = node_offsets(solver._field_y[:rows], solver._field_z[:rows], solver.panels)
        L = solver._L
        NL = (solver.normals * L[:, None]).T
        ny, nz = solver.panels.normals
        # d/ds of the node values of a panel vector (drift_problem.tangential_y_derivative) as a matrix
        nodes = contour_node_values(solver.panels, np.eye(n_panels))
        ds_matrix = (nodes[1:] - nodes[:-1]) / L[:, None]
        solver._stack_geometry = dict(
            ops=_Symmetric(n_panels) if solver.symmetric else _Asymmetric(),
            n_body=solver._n_body_rows,
            offsets=offsets,
            G_rank=solver._G_rank[:rows], D_rank=solver._D_rank[:rows],
            n_panel=np.sum(ngauss * solver._gw[None], axis=2),  # (3, n_panels): int n_j ds
            fk_weights=ngauss * solver._gw[None],                # (3, n_panels, order)
            normal_moments=NL,                                       # (3, n_panels): int n_i ds
            waterline_extrapolation=(L[0] / (L[0] + L[1]), L[-1] / (L[-1] + L[-2])),
            dy_functionals=(-(NL * nz) @ ds_matrix, NL * ny),
        )
        if COMPILED:  # the node offsets' frequency-independent factors and the panel data of the compiled kernels
            solver._stack_geometry["kernel_geometry"] = (
                *kernels.offsets_geometry(offsets), np.ascontiguousarray(solver._field_y[:rows]),
                np.ascontiguousarray(solver._field_z[:rows]), np.ascontiguousarray(solver.panels.y),
                np.ascontiguousarray(solver.panels.z))
            solver._stack_geometry["e_minus_itheta"] = np.ascontiguousarray(_e_minus_itheta(solver.panels))
    return solver._stack_geometry


def incident_integrals(solver, wave_sets: list):
    """``_incident`` of the waves of wave_sets (checked (n_waves, 2) arrays of (nu, nu0)), all of them one after
    the other: (int phi_I ds (n_all, n_panels), int phi_I n_j ds (n_all, 3)), or None without waves. The incident
    wave's integrals depend on (nu, nu0) only, not on the frequency the wave is solved at; a table asks for the same
    wave at the four grid frequencies of its interpolation stencil, so each distinct wave is integrated once."""
    if not any(w.shape[0] for w in wave_sets):
        return None
    distinct, where = np.unique(np.concatenate(wave_sets), axis=0, return_inverse=True)
    phi_panel, fk = _incident(solver, _geometry(solver), distinct)
    where = where.reshape(-1)
    return phi_panel[where], fk[where]


def solve_stack(solver, omegas: np.ndarray, wave_sets: list, drift: bool, wave_potentials: bool = True,
                incident=None) -> list:
    """SectionResults of ``solver`` at the frequencies ``omegas`` (checked), wave_sets: one checked (n_waves, 2)
    array of (nu, nu0) per frequency. wave_potentials=False leaves the O(tau) potentials of the scattering problems
    out of the drift results (their potential_tau0/1 then have the 3 radiation columns only). incident: the rows of
    ``incident_integrals`` for these wave sets, if the caller has them (else they are computed here)."""
    from hydro.section.solver import SectionResult

    geo = _geometry(solver)
    ops = geo["ops"]
    panels = solver.panels
    nf = omegas.size
    n = panels.n
    g, rho = solver.g, solver.rho
    K = omegas**2 / g
    Kc = K[:, None, None]
    counts = [w.shape[0] for w in wave_sets]
    n_waves = max(counts)
    # the waves padded to a common count (nu = K, nu0 = 0, no forcing: dropped at the end) for the linear algebra;
    # the incident wave itself only for the true waves, flat: wave t of frequency freq[t] in slot slot[t]
    waves = np.empty((nf, n_waves, 2))
    waves[..., 0] = K[:, None]
    waves[..., 1] = 0.0
    for f, w in enumerate(wave_sets):
        waves[f, : counts[f]] = w
    freq = np.repeat(np.arange(nf), counts)
    slot = np.concatenate([np.arange(c) for c in counts]) if counts else np.zeros(0, int)
    flat = waves[freq, slot]                                          # (n_total, 2)
    nu = flat[:, 0][:, None, None]
    nu0 = flat[:, 1][:, None, None]
    # the incident wave's panel integrals int phi_I ds (n_total, n_panels) and Froude-Krylov integrals
    # int phi_I n_j ds (n_total, 3)
    phi_i_panel, fk_flat = _incident(solver, geo, flat) if incident is None else incident
    # dphi_I/dn = (-nu n_z + i nu0 n_y) phi_I, n constant on a panel: int dphi_I/dn ds = (...) int phi_I ds
    dn_flat = phi_i_panel * (-flat[:, 0][:, None] * solver._nz + 1j * flat[:, 1][:, None] * solver._ny)
    dn_panel = np.zeros((nf, n_waves, n), complex)
    dn_panel[freq, slot] = dn_flat                                    # (n_freq, n_waves, n_panels)
    # normal velocities: radiation modes, then -dphi_I/dn (panel averages), (n_freq, n_panels, 3 + n_waves)
    vn = np.concatenate([np.broadcast_to(solver.normals, (nf, n, 3)), -np.swapaxes(dn_panel / solver._L, 1, 2)],
                        axis=2)

    G_op, D_op, D_stacked, nv = _influence(geo, panels, K, drift)
    lsq = _StackedLeastSquares(D_op, geo["n_body"], with_pinv=drift, stacked=D_stacked)
    vn_p = ops.split(vn)
    rhs = ops.apply(G_op, vn_p)
    phi_p = lsq.solve(rhs)
    body_res = lsq.body_residual(phi_p, rhs)
    phi = ops.join(phi_p)                                           # (n_freq, n_panels, 3 + n_waves)

    phi_rad = phi[:, :, :3]
    coef = -rho * (geo["normal_moments"] @ phi_rad)                 # (n_freq, 3 force, 3 motion)
    added_mass = coef.real
    damping = -omegas[:, None, None] * coef.imag
    far = _far_field(solver, Kc, phi_rad)
    phi_d = phi[:, :, 3:]
    iwr = (1j * rho * omegas)[:, None, None]
    fk = np.zeros((nf, n_waves, 3), complex)
    fk[freq, slot] = iwr[freq, 0] * fk_flat
    dif = iwr * (np.swapaxes(phi_d, 1, 2) @ geo["n_panel"].T)       # phi_D constant on each panel
    hask = -iwr * (dn_panel @ phi_rad)
    drift_results = [None] * nf
    if drift:
        drift_results = _drift(solver, geo, nv, lsq, omegas, phi, phi_p, vn, vn_p, waves, counts, wave_potentials)
    out = []
    for f in range(nf):
        m = counts[f]
        out.append(SectionResult(
            drift=drift_results[f], omega=float(omegas[f]), K=float(K[f]), rho=rho, g=g,
            added_mass=added_mass[f], damping=damping[f], radiation_potential=phi_rad[f].copy(),
            radiation_far_field=far[f], waves=wave_sets[f], froude_krylov=fk[f, :m], diffraction=dif[f, :m],
            diffraction_haskind=hask[f, :m], diffraction_potential=phi_d[f, :, :m].copy(),
            residual=float(body_res[f]),
        ))
    return out


def kernel_node_values(geo, K: np.ndarray) -> NodeValues:
    """NodeValues of the stack at the wave numbers K (n_freq,) by ``kernels.node_values_stack`` (compiled kernels;
    ``SectionSolver._node_values`` uses it too, so that the one-frequency solver sees the same node values)."""
    K = np.ascontiguousarray(K, dtype=float)
    Kc = K[:, None, None]
    shape = (K.size,) + geo["offsets"].shape
    S, logZ, emZ = (np.empty(shape, complex) for _ in range(3))
    kernels.node_values_stack(K, *geo["kernel_geometry"], *kernels.table_arrays(), S, logZ, emZ)
    return NodeValues(Kc, Kc * geo["offsets"], S, logZ, emZ)


def _influence(geo, panels, K: np.ndarray, node_values: bool):
    """The influence matrices G = G_rank + G_wave, D = D_rank + D_wave at the wave numbers K as the operator pairs
    of ``geo["ops"]`` (tuples of (n_freq, rows, cols) arrays), D's parts also one after the other in one array
    (n_parts * n_freq, rows, cols) or None, and the node values (NodeValues of the stack) when node_values is true
    (the drift problem), else None.

    Compiled: without the node values ``kernels.wave_influence_stack`` (node by node, nothing stored but the paired
    matrices); with them ``kernels.node_values_stack`` and ``kernels.influence_from_node_values``. Interpreted: the
    numpy functions of hydro.section.green. The O(tau) kernels divide differences of node values by K^2
    (``drift_influence_from_nodes``), where last-digit differences between two ways of evaluating them grow to
    ~1e-11 of G*_1 at the lowest frequencies: the one-frequency solver (``SectionSolver._node_values``,
    ``_factorize``, ``drift_problem.solve_drift``) evaluates node values and matrices the same way as this
    function, compiled or interpreted."""
    ops = geo["ops"]
    if not COMPILED:
        nv = node_values_from_offsets(geo["offsets"], K[:, None, None])
        Gw, Dw = wave_influence_from_nodes(nv, panels)
        return ops.pair(geo["G_rank"] + Gw), ops.pair(geo["D_rank"] + Dw), None, (nv if node_values else None)
    if node_values:
        nv = kernel_node_values(geo, K)
        G, D = kernels.influence_matrices(nv, geo["e_minus_itheta"], geo["G_rank"], geo["D_rank"], ops.n_parts == 2)
        return tuple(G), tuple(D), D.reshape((-1,) + D.shape[2:]), nv
    rows, n = geo["G_rank"].shape
    shape = (2, K.size, rows, n // 2) if ops.n_parts == 2 else (1, K.size, rows, n)
    G, D = np.empty(shape, complex), np.empty(shape, complex)
    kernels.wave_influence_stack(K, *geo["kernel_geometry"], geo["e_minus_itheta"], geo["G_rank"], geo["D_rank"],
                                 *kernels.table_arrays(), G, D)
    return tuple(G), tuple(D), D.reshape((-1,) + shape[2:]), None


def _incident(solver, geo, waves: np.ndarray):
    """Panel integrals of the incident wave phi_I = (i g/omega_w) e^{-nu z + i nu0 y} (Gauss points of each panel)
    for waves (n_total, 2) of (nu, nu0): int phi_I ds (n_total, n_panels) and int phi_I n_j ds (n_total, 3), in
    real arithmetic. For a mirror-symmetric section only the starboard panels are evaluated: at the mirror image of
    a point e^{i nu0 y} becomes its conjugate, and n_2, n_4 change sign while n_3 does not, so the sway and roll
    integrals are -2 sum a e^{-nu z} sin(nu0 y) n_j ds and the heave integral 2i sum a e^{-nu z} cos(nu0 y) n_3 ds
    over the starboard half (a = g/omega_w)."""
    nu = waves[:, 0][:, None, None]
    nu0 = waves[:, 1][:, None, None]
    n = solver.panels.n
    h = n // 2 if solver.symmetric else n
    gy, gz, gw = solver._gy[:h], solver._gz[:h], solver._gw[:h]
    decay = np.exp(-nu * gz) * (solver.g / np.sqrt(solver.g * nu))  # (n_total, h, order)
    phase = nu0 * gy
    sin_part = decay * np.sin(phase)
    cos_part = decay * np.cos(phase)
    fkw = geo["fk_weights"][:, :h].reshape(3, -1).T                  # (h * order, 3)
    sin_flat = sin_part.reshape(sin_part.shape[0], fkw.shape[0])
    cos_flat = cos_part.reshape(cos_part.shape[0], fkw.shape[0])
    s_int = np.sum(sin_part * gw, axis=-1)                             # (n_total, h)
    c_int = np.sum(cos_part * gw, axis=-1)
    phi_panel = np.empty((waves.shape[0], n), complex)
    fk = np.empty((waves.shape[0], 3), complex)
    if not solver.symmetric:                                           # phi_I = a e^{-nu z} (-sin + i cos)
        phi_panel.real, phi_panel.imag = -s_int, c_int
        fk.real = -(sin_flat @ fkw)
        fk.imag = cos_flat @ fkw
        return phi_panel, fk
    mirror = np.arange(n - 1, h - 1, -1)                               # panel n-1-j mirrors panel j
    phi_panel.real[:, :h], phi_panel.imag[:, :h] = -s_int, c_int
    phi_panel.real[:, mirror], phi_panel.imag[:, mirror] = s_int, c_int
    odd = -2.0 * (sin_flat @ fkw[:, [0, 2]])                           # sway, roll
    fk.real[:, [0, 2]], fk.imag[:, [0, 2]] = odd, 0.0
    fk.real[:, 1], fk.imag[:, 1] = 0.0, 2.0 * (cos_flat @ fkw[:, 1])   # heave
    return phi_panel, fk


def _far_field(solver, Kc: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """``SectionSolver._far_field`` of the radiation potentials phi (n_freq, n_panels, 3) (normal velocities: the
    generalised normals): (n_freq, 2, 3)."""
    out = np.zeros((phi.shape[0], 2, phi.shape[2]), complex)
    if COMPILED:
        K = np.ascontiguousarray(Kc[:, 0, 0])
        Ei, dEi = (np.empty((K.size, 2, solver.panels.n), complex) for _ in range(2))
        kernels.far_field_integrals(K, solver._gy, solver._gz, solver._gw, solver._ny, solver._nz, Ei, dEi)
        for s in range(2):
            out[:, s] = 1j * (Ei[:, s] @ solver.normals - np.einsum("fpj,fp->fj", phi, dEi[:, s]))
        return out
    for s, sign in enumerate((+1.0, -1.0)):
        E = np.exp(-Kc * (solver._gz - 1j * sign * solver._gy))
        dE = E * (-Kc * solver._nz[:, None] + 1j * sign * Kc * solver._ny[:, None])
        Ei = np.sum(E * solver._gw, axis=-1)                         # (n_freq, n_panels)
        dEi = np.sum(dE * solver._gw, axis=-1)
        out[:, s] = 1j * (Ei @ solver.normals - np.einsum("fpj,fp->fj", phi, dEi))
    return out


def _drift(solver, geo, nv, lsq, omegas, phi1, phi1_p, vn1, vn1_p, waves, counts, wave_potentials: bool) -> list:
    """``solve_drift`` (waterline terms included) for the block: one DriftSectionResult per frequency.

    The O(tau) potentials of the radiation modes are solved for; of the scattering problems only the integrals
    N phi_tau (N = int n_i ds over each panel) enter the results, so they are formed as (N R^-1 Q^H) b without the
    potentials (the left factor has 3 rows where the potentials have n_panels), unless ``wave_potentials`` asks
    for the potentials too."""
    ops = geo["ops"]
    panels = solver.panels
    rho, g = solver.rho, solver.g
    n = panels.n
    if COMPILED:
        Gs0, Ds0, Gs1, Ds1 = (tuple(M) for M in kernels.drift_influence_matrices(nv, geo["e_minus_itheta"],
                                                                                 ops.n_parts == 2))
    else:
        Gs0, Ds0, Gs1, Ds1 = (ops.pair(M) for M in drift_influence_from_nodes(nv, panels))
    # waterline terms -2i [phi1(Q_p) G(P; Q_p) - phi1(Q_s) G(P; Q_s)], per parity a sum of outer products
    # (row vector) x (column values); phi1 at the waterline nodes extrapolated as contour_node_values does
    e0, e1 = geo["waterline_extrapolation"]
    p_s = (phi1[:, 0] - e0 * (phi1[:, 1] - phi1[:, 0]))[:, None, :]     # (n_freq, 1, cols)
    p_p = (phi1[:, -1] - e1 * (phi1[:, -2] - phi1[:, -1]))[:, None, :]
    G_wl = green_wave_at_nodes(nv, [0, n])                            # (n_freq, rows, 2): starboard, port
    G_s, G_p = G_wl[:, :, 0, None], G_wl[:, :, 1, None]
    if ops.n_parts == 1:
        wl = [[(-2j * G_p, p_p), (2j * G_s, p_s)]]
    else:  # the mirror image of P sees the two waterline points exchanged
        wl = [[(-1j * (G_p + G_s), p_p - p_s)], [(-1j * (G_p - G_s), p_p + p_s)]]

    def rhs(cols):
        """The right-hand sides of phi_tau0 (G*_0: odd) and phi_tau1 (G*_1: even) for the columns cols."""
        ph, vn = [v[:, :, cols] for v in phi1_p], [v[:, :, cols] for v in vn1_p]
        b0 = [a - b + sum(gv * pv[:, :, cols] for gv, pv in w)
              for a, b, w in zip(ops.apply(Ds0, ph, odd=True), ops.apply(Gs0, vn, odd=True), wl)]
        b1 = [a - b for a, b in zip(ops.apply(Ds1, ph), ops.apply(Gs1, vn))]
        return b0, b1

    solved = slice(None) if wave_potentials else slice(0, 3)
    b0, b1 = rhs(solved)
    phi_tau = ops.join(lsq.solve([np.concatenate([a, b], axis=2) for a, b in zip(b0, b1)]))
    ncol = b0[0].shape[2]
    phi_tau0, phi_tau1 = phi_tau[:, :, :ncol], phi_tau[:, :, ncol:]

    # N dphi1/dy (tangential_y_derivative, a linear map of phi1 and dphi1/dn: two (3, n_panels) functionals)
    Fy_phi, Fy_vn = geo["dy_functionals"]
    N_dphi_dy = Fy_phi @ phi1 + Fy_vn @ vn1                          # (n_freq, 3, cols)
    NL = geo["normal_moments"]
    w2 = (omegas**2)[:, None, None]
    c0 = -rho * (NL @ phi_tau0[:, :, :3] + 1j * g / w2 * N_dphi_dy[:, :, :3])
    c1 = -rho * NL @ phi_tau1[:, :, :3]
    c0_pot = -rho * NL @ phi_tau0[:, :, :3]

    # scattering: N phi_tau = sum over parities of W_k b_k, W_k = N_k R_k^-1 Q_k^H (n_freq, 3, rows)
    W = [F @ P for F, P in zip(ops.functional(NL), lsq.pinv)]
    waves_only = slice(3, None)
    ph, vn = [v[:, :, waves_only] for v in phi1_p], [v[:, :, waves_only] for v in vn1_p]
    N_tau0 = (ops.project(W, Ds0, ph, odd=True) - ops.project(W, Gs0, vn, odd=True)
              + sum((Wk @ gv) * pv[:, :, waves_only] for Wk, w in zip(W, wl) for gv, pv in w))
    N_tau1 = ops.project(W, Ds1, ph) - ops.project(W, Gs1, vn)
    nu0 = waves[:, :, 1][:, None, :]                                  # (n_freq, 1, n_waves)
    om = omegas[:, None, None]
    N_s_tau = N_tau0 + nu0 * N_tau1                                   # each wave at its own nu0
    f_tau = np.swapaxes(rho * (1j * om * N_s_tau + (g / om) * (1j * nu0 * (NL @ phi1[:, :, 3:]) - N_dphi_dy[:, :, 3:])),
                        1, 2)
    d_tau = np.swapaxes(rho * N_s_tau, 1, 2)
    out = []
    for f, m in enumerate(counts):
        cols = 3 + m if wave_potentials else 3
        out.append(DriftSectionResult(
            omega=float(omegas[f]), radiation_tau0=c0[f], radiation_tau1=c1[f], excitation_tau=f_tau[f, :m],
            potential_tau0=phi_tau0[f, :, :cols].copy(), potential_tau1=phi_tau1[f, :, :cols].copy(),
            waterline_terms=True, radiation_potential_tau0=c0_pot[f], scattering_integral_tau=d_tau[f, :m]))
    return out
