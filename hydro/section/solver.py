"""2D close-fit boundary element solver for a ship cross-section at zero speed (paper section 3).

Potential formulation (Green's second identity, paper eq. 18 with C_P = 1/2 on the contour):

    1/2 phi(P) + int_S phi(Q) dG/dn_Q ds = int_S dphi/dn(Q) G(P; Q) ds,       P on the contour S,

constant-strength straight panels, collocation at panel midpoints, n out of the body into the fluid.

Irregular frequencies are removed by the extended boundary condition (Ohmatsu 1975; the family of
methods of Haraguchi & Ohmatsu 1983): for points P on the interior free surface (z = 0 between the waterline
points) Green's identity gives 0 = int_S [dphi/dn G - phi dG/dn] ds; these equations are appended and the
over-determined system is solved in the least-squares sense. At an irregular frequency the homogeneous
body equation has a solution whose interior field is a sloshing mode; the interior equations exclude it.

Radiation: dphi_j/dn = n_j (unit velocity), modes j = sway (n_y), heave (n_z), roll (about (0, z_r):
n_4 = y n_z - (z - z_r) n_y). Forces on the body F_i = i omega rho int phi n_i ds (p = -rho i omega phi), so

    a_ij - i b_ij / omega = -rho int_S phi_j n_i ds.

Diffraction of the incident wave phi_I = (i g / omega_w) exp(-nu z + i nu0 y) (unit amplitude, omega_w^2 = g nu;
nu0 = nu sin(chi) in strip theory): dphi_D/dn = -dphi_I/dn; exciting force F_j = i omega rho int (phi_I + phi_D) n_j
ds, split into Froude-Krylov (phi_I) and diffraction (phi_D) parts; the Haskind form of the diffraction part,
-i omega rho int phi_j dphi_I/dn ds, is returned as a check.

All quantities are per unit length, SI units; see docs/theory/section_solver.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from hydro import limits
from hydro.compiled import COMPILED
from hydro.section.geometry import Panels, SectionContour
from hydro.section.drift_problem import DriftSectionResult, solve_drift
from hydro.section.green import (NodeValues, node_values, panel_influence, rankine_influence, wave_influence_from_nodes)

__all__ = ["SectionSolver", "SectionResult", "MODES"]

MODES = ("sway", "heave", "roll")
#: the roll axis may lie at most this many section sizes (max(draft, half-breadth)) above or below the waterline
ROLL_CENTRE_RANGE = 100.0


@dataclass(frozen=True)
class SectionResult:
    """Result of one 2D section problem at one frequency (per unit length, SI)."""

    omega: float
    K: float
    rho: float
    g: float
    added_mass: np.ndarray          # (3, 3) a_ij, i = force mode, j = motion mode (sway, heave, roll)
    damping: np.ndarray             # (3, 3) b_ij
    radiation_potential: np.ndarray  # (n_panels, 3) complex, per unit velocity
    radiation_far_field: np.ndarray  # (2, 3) complex: H_j^+ (y -> +inf), H_j^- (y -> -inf), phi ~ H e^{-Kz - iK|y|}
    waves: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # (n_waves, 2): (nu, nu0)
    froude_krylov: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), complex))
    diffraction: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), complex))
    diffraction_haskind: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), complex))
    diffraction_potential: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), complex))
    residual: float = 0.0           # relative least-squares residual of the body equations
    drift: "DriftSectionResult | None" = None  # the O(tau) lateral-drift problem, when solved

    @property
    def excitation(self) -> np.ndarray:
        """Wave exciting force per unit wave amplitude, Froude-Krylov + diffraction, (n_waves, 3)."""
        return self.froude_krylov + self.diffraction

    def damping_from_far_field(self) -> np.ndarray:
        """Diagonal damping from the radiated wave energy: b_jj = rho omega (|H+|^2 + |H-|^2) / 2."""
        H = self.radiation_far_field
        return 0.5 * self.rho * self.omega * (np.abs(H[0]) ** 2 + np.abs(H[1]) ** 2)

    def wave_amplitude_ratio(self) -> np.ndarray:
        """Far-field radiated wave amplitude per unit motion amplitude, A/xi = omega^2 |H| / g, shape (2, 3)."""
        return self.omega**2 * np.abs(self.radiation_far_field) / self.g


class SectionSolver:
    """Close-fit BEM for one section; build once, solve at many frequencies.

    Parameters
    ----------
    section: SectionContour or Panels
    n_panels: panels on the whole contour when a contour is given.
    rho, g: density [kg/m^3], gravity [m/s^2].
    roll_centre_z: z of the roll axis below the waterline [m] (default 0: the waterline centre).
    n_lid: number of interior free-surface points for the irregular-frequency removal (0 disables it);
        default max(6, n_panels // 5).
    """

    def __init__(self, section, n_panels: int = 40, rho: float = 1025.0, g: float = 9.81,
                 roll_centre_z: float = 0.0, n_lid: int | None = None, gauss_order: int = 4):
        if isinstance(section, SectionContour):
            n_panels = limits.check_panels(n_panels, option="--panels")
        if n_lid is not None:
            n_lid = limits.check_lid(n_lid, option="--lid")
        if isinstance(section, SectionContour):
            panels = section.panels(n_panels)
        elif isinstance(section, Panels):
            panels = section
            limits.check_panels(panels.n, option="panels")
        else:
            raise TypeError(f"section must be a SectionContour or Panels, got {type(section).__name__}")
        for nm, v in (("rho", rho), ("g", g)):
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{nm} must be a positive number, got {v}")
        if not np.isfinite(roll_centre_z):
            raise ValueError(f"roll_centre_z must be finite, got {roll_centre_z}")
        size = max(float(np.max(panels.z)), panels.half_breadth)
        if abs(roll_centre_z) > ROLL_CENTRE_RANGE * size:
            raise ValueError(f"roll_centre_z (--roll-centre-z) = {roll_centre_z:g} m lies more than "
                             f"{ROLL_CENTRE_RANGE:g} section sizes ({ROLL_CENTRE_RANGE * size:g} m; size = max(draft, "
                             "half-breadth)) from the waterline")
        self.panels = panels
        self.rho = float(rho)
        self.g = float(g)
        self.roll_centre_z = float(roll_centre_z)
        n = panels.n
        # mirror symmetry is exploited when the panels are symmetric: panel j <-> n-1-j
        self.symmetric = bool(panels.symmetric and n % 2 == 0
                              and np.allclose(panels.y, -panels.y[::-1], atol=1e-12 * panels.half_breadth)
                              and np.allclose(panels.z, panels.z[::-1], atol=1e-12 * panels.half_breadth))
        if n_lid is None:
            n_lid = max(6, n // 5)
        if self.symmetric and n_lid % 2:
            n_lid += 1
        self.n_lid = int(n_lid)
        self.lid_y = panels.lid_points(self.n_lid) if self.n_lid > 0 else np.zeros(0)

        my, mz = panels.midpoints
        ny, nz = panels.normals
        self._my, self._mz, self._ny, self._nz = my, mz, ny, nz
        self._L = panels.length
        # generalised normals (n_panels, 3) at midpoints (exact panel averages: n2, n3 constant, n4 linear)
        self.normals = np.c_[ny, nz, my * nz - (mz - self.roll_centre_z) * ny]
        self._gy, self._gz, self._gw = panels.gauss_points(gauss_order)
        # field rows: body midpoints then lid points. For a symmetric section the rows are the starboard half
        # followed by their mirror images in the same order; only the first half is collocated (least squares),
        # the mirrored rows give the parity split of right-hand sides that are not of the form G @ vn.
        if self.symmetric:
            h = n // 2
            lid = np.sort(self.lid_y[self.lid_y > 0])
            half_y = np.r_[my[:h], lid]
            half_z = np.r_[mz[:h], np.zeros(lid.size)]
            self._field_y = np.r_[half_y, -half_y]
            self._field_z = np.r_[half_z, half_z]
            self._on_panel = np.r_[np.arange(h), -np.ones(lid.size, int), n - 1 - np.arange(h), -np.ones(lid.size, int)]
            self._n_half_rows = half_y.size
            self._n_body_rows = h
        else:
            lid = self.lid_y
            self._field_y = np.r_[my, lid]
            self._field_z = np.r_[mz, np.zeros(lid.size)]
            self._on_panel = np.r_[np.arange(n), -np.ones(lid.size, int)]
            self._n_body_rows = n
        # the Rankine part does not depend on frequency: computed once
        self._G_rank, self._D_rank = rankine_influence(self._field_y, self._field_z, panels, self._on_panel)
        self._stack_geometry = None  # frequency-independent arrays of solve_frequencies (hydro.section.stacked)

    # ------------------------------------------------------------------ linear system
    def _node_values(self, K: float) -> NodeValues:
        """Node values of all field rows at K: with the compiled kernels those of solve_frequencies
        (``stacked.kernel_node_values``, the same operations per element), else ``green.node_values``."""
        if COMPILED:
            from hydro.section import stacked

            nv = stacked.kernel_node_values(stacked._geometry(self), np.array([K]))
            nv = NodeValues(float(K), nv.Z[0], nv.S[0], nv.logZ[0], nv.emZ[0])
            return nv.stack(nv.mirrored()) if self.symmetric else nv
        if self.symmetric:
            m = self._n_half_rows
            nv = node_values(self._field_y[:m], self._field_z[:m], self.panels, K)
            return nv.stack(nv.mirrored())
        return node_values(self._field_y, self._field_z, self.panels, K)

    def _factorize(self, K: float):
        """Node values, influence matrices (all field rows) and the least-squares factorisation at K."""
        nv = self._node_values(K)
        if COMPILED:  # the arithmetic of solve_frequencies (hydro.section.stacked._influence)
            from hydro.section import kernels, stacked

            G, D = kernels.influence_matrices(nv, stacked._geometry(self)["e_minus_itheta"], self._G_rank,
                                              self._D_rank, paired=False)
            Gm, Dm = G[0, 0], D[0, 0]
        else:
            Gw, Dw = wave_influence_from_nodes(nv, self.panels)
            Gm = self._G_rank + Gw
            Dm = self._D_rank + Dw
        return nv, Gm, _LeastSquares(Dm, self._n_body_rows, self.symmetric, getattr(self, "_n_half_rows", None))

    def _incident(self, waves: np.ndarray):
        """phi_I and dphi_I/dn at the Gauss points of every panel for all waves: (n_waves, n_panels, order)."""
        nu = waves[:, 0][:, None, None]
        nu0 = waves[:, 1][:, None, None]
        amp = 1j * self.g / np.sqrt(self.g * nu)
        phi = amp * np.exp(-nu * self._gz[None] + 1j * nu0 * self._gy[None])
        dn = phi * (-nu * self._nz[None, :, None] + 1j * nu0 * self._ny[None, :, None])
        return phi, dn

    def solve(self, omega: float, waves=None, drift: bool = False) -> SectionResult:
        """Solve the radiation problems (and diffraction for each (nu, nu0) in ``waves``) at frequency omega.

        waves: None (no diffraction), "beam" (one wave with nu = nu0 = K), or an array-like (n_waves, 2) of
        (nu, nu0) pairs: wave number of the incident wave [1/m] and its transverse wave number [1/m].
        drift: also solve the O(tau) lateral-drift problem (paper eqs. 16-17, 26; ``SectionResult.drift``).
        """
        _check_omega(omega)
        K = omega**2 / self.g
        waves_arr = _waves_array(waves, K)
        # right-hand sides: radiation (normal velocity n_j) and diffraction (-dphi_I/dn, panel averages)
        phi_i, dn_i = self._incident(waves_arr)
        dn_panel = np.sum(dn_i * self._gw[None], axis=2)  # (n_waves, n_panels): int dphi_I/dn ds per panel
        vn = np.hstack([self.normals, -(dn_panel / self._L[None]).T])
        nv, Gm, lsq = self._factorize(K)
        phi = lsq.solve(Gm @ vn)
        body_res = lsq.body_residual(phi, Gm @ vn)

        phi_rad = phi[:, :3]
        L = self._L
        coef = -self.rho * (self.normals * L[:, None]).T @ phi_rad  # (3 force, 3 motion)
        added_mass = coef.real
        damping = -omega * coef.imag

        far = self._far_field(K, phi_rad, self.normals)

        n4g = self._gy * self._nz[:, None] - (self._gz - self.roll_centre_z) * self._ny[:, None]
        ngauss = np.stack([np.broadcast_to(self._ny[:, None], n4g.shape),
                           np.broadcast_to(self._nz[:, None], n4g.shape), n4g])  # (3, n_panels, order)
        n_panel = np.sum(ngauss * self._gw[None], axis=2)  # (3, n_panels): int n_j ds (exact for linear n_j)
        phi_d = phi[:, 3:]
        iwr = 1j * omega * self.rho
        fk = iwr * np.einsum("wpq,jpq,pq->wj", phi_i, ngauss, self._gw)
        dif = iwr * (phi_d.T @ n_panel.T)                   # phi_D constant on each panel
        hask = -iwr * (dn_panel @ phi_rad)
        drift_result = None
        if drift:
            drift_result = solve_drift(self, K, omega, nv, Gm, lsq, phi, vn, waves_arr)
        return SectionResult(
            drift=drift_result,
            omega=float(omega), K=float(K), rho=self.rho, g=self.g,
            added_mass=added_mass, damping=damping, radiation_potential=phi_rad, radiation_far_field=far,
            waves=waves_arr, froude_krylov=fk, diffraction=dif, diffraction_haskind=hask,
            diffraction_potential=phi_d, residual=float(body_res),
        )

    # ------------------------------------------------------------------ many frequencies at once
    #: (starboard) field rows x nodes x frequencies per block of solve_frequencies: blocks of this size keep the
    #: stacked arrays in the cache (bench/bench_section_stack.py measures the choice)
    STACK_ELEMENTS = 20_000
    #: the same for the radiation-only solve by the compiled kernels (hydro.section.kernels), which keep no node
    #: values: larger blocks save Python work per block (bench/bench_section_stack.py)
    STACK_ELEMENTS_COMPILED = 50_000

    def solve_frequencies(self, omegas, waves=None, drift: bool = False,
                          wave_potentials: bool = True) -> list[SectionResult]:
        """``solve`` at every frequency of ``omegas``: the same equations, with the frequencies stacked into arrays
        (n_freq, ...) instead of a loop (hydro.section.stacked). The results agree with ``solve`` to rounding
        (tests/test_section_stack.py compares the two on random sections and frequencies).

        waves: None (no diffraction), or a sequence of one entry per frequency, each as ``solve``'s ``waves``
        (None, "beam" or (n_waves, 2) pairs (nu, nu0)); the number of waves may differ between frequencies.
        wave_potentials=False: the drift results keep the O(tau) potentials of the radiation modes only
        (potential_tau0/1 of shape (n_panels, 3)); their forces and integrals are the same, and cheaper.
        """
        from hydro.section.stacked import incident_integrals, solve_stack

        omegas = np.atleast_1d(np.asarray(omegas, float))
        if omegas.ndim != 1:
            raise ValueError("omegas must be a 1-D sequence of frequencies [rad/s]")
        for w in omegas:
            _check_omega(w)
        if waves is None:
            waves = [None] * omegas.size
        elif isinstance(waves, str) or len(waves) != omegas.size:
            raise ValueError(f"waves must be a sequence of one entry per frequency ({omegas.size} frequencies)")
        wave_sets = [_waves_array(wv, w**2 / self.g) for wv, w in zip(waves, omegas)]
        rows = self._n_half_rows if self.symmetric else self._field_y.size
        elements = self.STACK_ELEMENTS_COMPILED if (COMPILED and not drift) else self.STACK_ELEMENTS
        block = max(1, elements // (rows * (self.panels.n + 1)))
        incident = incident_integrals(self, wave_sets)     # each distinct wave integrated once for all blocks
        first = np.concatenate([[0], np.cumsum([w.shape[0] for w in wave_sets])])
        out: list[SectionResult] = []
        for start in range(0, omegas.size, block):
            sl = slice(start, start + block)
            rows = slice(first[start], first[min(start + block, omegas.size)])
            block_incident = None if incident is None else (incident[0][rows], incident[1][rows])
            out.extend(solve_stack(self, omegas[sl], wave_sets[sl], drift, wave_potentials, block_incident))
        return out

    def infinite_frequency_added_mass(self) -> np.ndarray:
        """(3, 3) added mass at omega -> inf, where the free-surface condition becomes phi = 0 on z = 0.

        Solved with G = ln(r/r1)/(2 pi); no irregular frequencies arise (the interior Dirichlet problem with
        phi = 0 on the lid has no eigenvalue), so no interior equations are needed.
        """
        n = self.panels.n
        Gm, Dm = panel_influence(self._my, self._mz, self.panels, np.inf, on_panel=np.arange(n))
        Gm, Dm = Gm.real, Dm.real
        A = Dm.copy()
        A[np.arange(n), np.arange(n)] += 0.5
        phi = np.linalg.solve(A, Gm @ self.normals)
        return -self.rho * (self.normals * self._L[:, None]).T @ phi

    def _far_field(self, K, phi, vn):
        """Far-field amplitudes H^+-, phi ~ H^+- exp(-K z - i K |y|) for y -> +-inf, from Green's representation.

        G -> i exp(-K(z+zeta)) exp(-iK|y-eta|): H^+ = i int [dphi/dn E+ - phi dE+/dn] ds with E+ = e^{-K(zeta - i eta)},
        H^- likewise with E- = e^{-K(zeta + i eta)}. Integrals by Gauss quadrature on each panel.
        """
        out = np.zeros((2, phi.shape[1]), complex)
        gw = self._gw
        for s, sign in enumerate((+1.0, -1.0)):
            E = np.exp(-K * (self._gz - 1j * sign * self._gy))
            dE = E * (-K * self._nz[:, None] + 1j * sign * K * self._ny[:, None])
            Ei = np.sum(E * gw, axis=1)
            dEi = np.sum(dE * gw, axis=1)
            out[s] = 1j * (vn.T @ Ei - phi.T @ dEi)
        return out


def _check_omega(omega) -> None:
    if not (np.isfinite(omega) and omega > 0):
        raise ValueError(f"omega must be a positive finite frequency [rad/s], got {omega}")


def _waves_array(waves, K: float) -> np.ndarray:
    """The (n_waves, 2) array of (nu, nu0) pairs of ``SectionSolver.solve``'s ``waves`` argument, checked."""
    if waves is None:
        return np.zeros((0, 2))
    if isinstance(waves, str):
        if waves != "beam":
            raise ValueError(f"waves must be None, 'beam' or (n, 2) pairs (nu, nu0), got {waves!r}")
        return np.array([[K, K]])
    waves_arr = np.atleast_2d(np.asarray(waves, float))
    if (waves_arr.ndim != 2 or waves_arr.shape[1] != 2 or not np.all(np.isfinite(waves_arr))
            or np.any(waves_arr[:, 0] <= 0)):
        raise ValueError("waves must be (n, 2) pairs (nu, nu0) of finite numbers with nu > 0")
    return waves_arr


class _LeastSquares:
    """QR factorisation of the (over-determined) collocation system, reused for every right-hand side.

    Rows: body collocation points then interior free-surface (lid) points. For a mirror-symmetric section the
    rows given are the starboard half followed by its mirror images; the symmetric and antisymmetric parts are
    factorised separately on the starboard half (panel j <-> n-1-j), and a right-hand side b given on all rows
    splits into (b_half +- b_mirror)/2.
    """

    def __init__(self, D: np.ndarray, n_body: int, symmetric: bool, n_half_rows: int | None):
        self.symmetric = symmetric
        self.n_body = n_body
        if not symmetric:
            A = D.copy()
            A[np.arange(n_body), np.arange(n_body)] += 0.5
            self.A = (A,)
        else:
            h = n_body
            m = n_half_rows
            Dh = D[:m]
            mirror = np.arange(2 * h - 1, h - 1, -1)  # panels n-1 ... h: mirror images of panels 0 ... h-1
            mats = []
            for sign in (+1.0, -1.0):
                A = Dh[:, :h] + sign * Dh[:, mirror]
                A[np.arange(h), np.arange(h)] += 0.5
                mats.append(A)
            self.A = tuple(mats)
            self.m = m
        self.qr = [sla.qr(A, mode="economic", check_finite=False) for A in self.A]

    def _lsq(self, k, b):
        Q, R = self.qr[k]
        return sla.solve_triangular(R, Q.conj().T @ b, check_finite=False)

    def solve(self, b: np.ndarray) -> np.ndarray:
        """Potentials on all panels for right-hand sides b given on all field rows, (n_rows, n_rhs)."""
        if not self.symmetric:
            return self._lsq(0, b)
        m = self.m
        b_s = 0.5 * (b[:m] + b[m:])
        b_a = 0.5 * (b[:m] - b[m:])
        phi_s = self._lsq(0, b_s)
        phi_a = self._lsq(1, b_a)
        return np.concatenate([phi_s + phi_a, (phi_s - phi_a)[::-1]], axis=0)

    def body_residual(self, phi: np.ndarray, b: np.ndarray) -> float:
        """Relative residual of the body collocation equations (the lid equations are satisfied in the mean)."""
        if not self.symmetric:
            r = self.A[0][: self.n_body] @ phi - b[: self.n_body]
            return float(np.linalg.norm(r) / max(np.linalg.norm(b[: self.n_body]), 1e-300))
        h, m = self.n_body, self.m
        res = 0.0
        for k, sign in enumerate((+1.0, -1.0)):
            part = 0.5 * (phi[:h] + sign * phi[::-1][:h])
            bb = 0.5 * (b[:m] + sign * b[m:])
            nb = np.linalg.norm(bb[:h])
            if nb > 0:
                res = max(res, float(np.linalg.norm(self.A[k][:h] @ part - bb[:h]) / nb))
        return res
