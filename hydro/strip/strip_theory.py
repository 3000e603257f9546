"""Forward-speed strip theory (New Strip Method / Salvesen-Tuck-Faltinsen without end terms), zero drift.

Axes (paper Fig. 1): x forward, y starboard, z down, origin on the calm waterline at the reference point (the LCB in
the paper, with the z axis through G). 3D modes, in this order: sway (2), heave (3), roll (4), pitch (5, bow up
positive), yaw (6, bow to starboard positive). Time factor e^{i omega_e t}; waves of unit amplitude
zeta = e^{i(omega_e t + nu (x cos chi - y sin chi))}, chi = 0 head waves, 90 deg from port (beam), 180 following;
omega_e = omega + nu U cos chi (eq. 4); the transverse wave number of the 2D problems is nu0 = -nu sin chi
(``transverse_wave_number``).

Derivation (docs/theory/strip_theory.md). A section at x moves with the 2D velocities (sway, heave, roll)
    V = T(x) xi,  T = [[i w, 0, 0, 0, i w x - U], [0, i w, 0, -i w x + U, 0], [0, 0, i w, 0, 0]]   (w = omega_e)
(the relative velocity (i w - U d/dx) of the section's displacement xi2 + x xi6, xi3 - x xi5, xi4). With the 2D
coefficient c(x) = a - i b / w (force per unit velocity divided by -i w) and the pressure -rho (i w - U d/dx) Phi,
the sectional force is f_i(x) = -(i w - U d/dx) [c(x) V(x)]_i. The 3D forces F_J = int L_J f_{i(J)} dx with
(i, L) = (sway, 1), (heave, 1), (roll, 1), (heave, -x), (sway, x) for J = 2..6; integrating by parts with vanishing
end sections (the paper's assumption, App. B) gives int L f = -int (i w L + U L') c V dx, so the radiation
impedance -w^2 A + i w B = int (i w L_J + U L_J') [c T]_{i(J), j} dx. This reproduces STF's A35 = -int x a33 -
(U/w^2) B33^0, B35 = -int x b33 + U A33^0, A55 = int x^2 a33 + (U^2/w^2) A33^0, etc.

Exciting force per unit wave amplitude: Froude-Krylov with the undisturbed pressure (i w - U d/dx) phi_I = i omega
phi_I, and diffraction f_D = (i w - U d/dx) rho int phi_D n ds, so F_J^D = int (L_J + U L_J'/(i w)) F2D_D(x) dx
with the 2D diffraction force F2D_D = i w rho int phi_D n = -i w rho int phi_j dphi_I/dn ds (Haskind, 2D).
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ProcessPoolExecutor
from contextvars import ContextVar
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicSpline
from threadpoolctl import threadpool_limits

from hydro.constants import MODES  # noqa: F401  (re-exported)
from hydro.drift import encounter_frequency
from hydro.section.geometry import SectionContour
from hydro.section.solver import SectionSolver

__all__ = ["MODES", "StripSections", "SectionDatabase", "StripModel", "panels_for_section",
           "transverse_wave_number", "section_displacement_map", "section_velocity_matrix"]


def section_displacement_map(x) -> np.ndarray:
    """D(x), (n_sections, 3, 5): the section's 2D displacements (sway, heave, roll) = D xi,
    i.e. (xi2 + x xi6, xi3 - x xi5, xi4)."""
    x = np.asarray(x, float)
    D = np.zeros((x.size, 3, 5))
    D[:, 0, 0] = 1.0
    D[:, 0, 4] = x
    D[:, 1, 1] = 1.0
    D[:, 1, 3] = -x
    D[:, 2, 2] = 1.0
    return D


def section_velocity_matrix(x, omega_e, U) -> np.ndarray:
    """T = (i w - U d/dx) D = i w D(x) + U E, (n_omega, n_sections, 3, 5): the relative velocity of the section
    (E: -1 for sway from yaw, +1 for heave from pitch, the slope terms of the steady flow). dT/dw = i D."""
    w = np.atleast_1d(np.asarray(omega_e, float))
    D = section_displacement_map(x)
    E = np.zeros((3, 5))
    E[0, 4] = -1.0
    E[1, 3] = 1.0
    return 1j * w[:, None, None, None] * D[None] + U * E[None, None]


def following_sea_map(omega, chi, U, g):
    """Map waves met at a negative encounter frequency onto the positive-frequency problem.

    With zeta = e^{i(omega_e t + nu x cos chi - nu y sin chi)} and omega_e = omega + nu U cos chi < 0 (following
    waves slower than the ship), the complex conjugate of every field is a problem with the same wave number,
    encounter frequency -omega_e > 0, wave frequency -omega and direction chi + pi (docs/theory/strip_theory.md,
    "Following seas"). Returns (omega_m, chi_m, negative): the mapped frequencies and directions (equal to the input
    where omega_e >= 0) and the mask of the mapped waves. First-order results of the mapped problem are
    complex-conjugated; O(tau) results change sign as well (tau = V0 omega_e/g changes sign with omega_e)."""
    omega = np.asarray(omega, float)
    chi = np.asarray(chi, float)
    omega_e = encounter_frequency(omega, omega**2 / g, U, chi)
    neg = omega_e < 0
    return np.where(neg, -omega, omega), np.where(neg, chi + math.pi, chi), neg


def transverse_wave_number(nu, chi):
    """nu0 of the 2D problems (incident wave e^{i nu0 y}) for waves of wave number nu from direction chi.

    Convention (docs/theory/strip_theory.md): chi = 0 head waves, chi = 90 deg beam waves coming from PORT and
    travelling towards starboard (+y), i.e. zeta = e^{i(omega_e t + nu x cos chi - nu y sin chi)}, so nu0 = -nu sin chi.
    With the paper's V0 = -U beta0 (eq. 3), beta0 < 0 is then a drift towards starboard, downwave, which is the
    sense in which the paper's Section 6.3 findings (heave down, sway/roll/yaw up for beta0 from 5 to -10 deg) hold.
    """
    return -np.asarray(nu, float) * np.sin(chi)


# force mode J -> 2D mode i and lever L(x) = l0 + l1 x
_FORCE_MAP = [(0, 1.0, 0.0), (1, 1.0, 0.0), (2, 1.0, 0.0), (1, 0.0, -1.0), (0, 0.0, 1.0)]


def panels_for_section(contour: SectionContour, K_max: float, minimum: int = 30, per_wavelength: int = 12,
                       maximum: int = 160) -> int:
    """Panel count from the girth and the shortest wave: at least `per_wavelength` panels per wavelength 2 pi/K_max
    and at least `minimum` (even, for the mirror-symmetric decomposition)."""
    n = max(minimum, int(np.ceil(per_wavelength * contour.girth * K_max / (2 * np.pi))))
    n = min(n, maximum)
    return n + (n % 2)


@dataclass(frozen=True)
class StripSections:
    """Stations along the hull: x [m] (increasing, in the ship axes), the wetted contour of each (None when dry),
    and integration weights (trapezoidal rule over the stations)."""

    x: np.ndarray
    contours: tuple

    def __post_init__(self):
        x = np.asarray(self.x, float)
        object.__setattr__(self, "x", x)
        if x.ndim != 1 or x.size != len(self.contours) or x.size < 3:
            raise ValueError("StripSections: x and contours must have the same length (>= 3)")
        if not np.all(np.diff(x) > 0):
            raise ValueError("StripSections: stations must be in increasing x")

    @property
    def weights(self) -> np.ndarray:
        x = self.x
        w = np.zeros_like(x)
        dx = np.diff(x)
        w[:-1] += 0.5 * dx
        w[1:] += 0.5 * dx
        return w

    @property
    def wet(self) -> np.ndarray:
        return np.array([c is not None for c in self.contours])


def single_blas_thread():
    """Worker-process initializer: one BLAS thread (the solver's matrices are small)."""
    threadpool_limits(1)


# a map(fn, jobs) that replaces the worker processes (hydro.batch.distributed_map: a Dask cluster), or None
JOB_MAP: ContextVar = ContextVar("hydro_job_map", default=None)


def parallel_map(fn, jobs, workers):
    """map(fn, jobs) in worker processes (order preserved, so results do not depend on the worker count), with one
    BLAS thread per process; serial (still single-threaded BLAS) for workers <= 1; on the mapper of JOB_MAP when
    one is set (hydro.batch)."""
    mapper = JOB_MAP.get()
    if mapper is not None:
        return list(mapper(fn, jobs))
    if workers > 1 and len(jobs) > 1:
        with ProcessPoolExecutor(max_workers=workers, initializer=single_blas_thread) as ex:
            return list(ex.map(fn, jobs))
    with threadpool_limits(1):
        return [fn(j) for j in jobs]


DRIFT_PANEL_RATIO = 1.5


def drift_coarse_panels(n_panels: int) -> int:
    """The coarser panel count of the O(tau) parts' Richardson extrapolation: n / DRIFT_PANEL_RATIO, even, >= 12."""
    m = int(round(n_panels / DRIFT_PANEL_RATIO))
    return max(m + (m % 2), 12)


def richardson(fine, coarse, n_fine: int, n_coarse: int):
    """Extrapolation to infinitely many panels of a quantity with an error ~ n^-2 (constant panels, collocation at the
    midpoints): (r^2 fine - coarse)/(r^2 - 1), r = n_fine/n_coarse (docs/theory/drift_section.md, convergence)."""
    r2 = (n_fine / n_coarse) ** 2
    return (r2 * np.asarray(fine) - np.asarray(coarse)) / (r2 - 1.0)


def _solve_section(args):
    contour, n_panels, omegas, rho, g, roll_centre_z, drift = args[:7]
    extrapolate = drift and (args[7] if len(args) > 7 else True)
    s = SectionSolver(contour, n_panels=n_panels, rho=rho, g=g, roll_centre_z=roll_centre_z)
    sc = None
    if extrapolate:
        n_c = drift_coarse_panels(n_panels)
        sc = SectionSolver(contour, n_panels=n_c, rho=rho, g=g, roll_centre_z=roll_centre_z)
    # all grid frequencies of the section at once (SectionSolver.solve_frequencies: the same equations as solve)
    fine = s.solve_frequencies(omegas, drift=drift)
    a = np.array([r.added_mass for r in fine])
    b = np.array([r.damping for r in fine])
    phi = np.array([r.radiation_potential for r in fine])
    dr = None
    if drift:  # c_tau0 (force), c_tau0 (potential), c_tau1
        drift_parts = lambda results: np.array([[r.drift.radiation_tau0, r.drift.radiation_potential_tau0,
                                                  r.drift.radiation_tau1] for r in results])
        dr = drift_parts(fine)
        if sc is not None:  # the O(tau) parts converge like n^-2: Richardson from n and n/1.5 panels
            dr = richardson(dr, drift_parts(sc.solve_frequencies(omegas, drift=True)), s.panels.n, sc.panels.n)
    a_inf = s.infinite_frequency_added_mass()
    return a, b, phi, a_inf, s.panels, dr


@dataclass
class SectionDatabase:
    """Zero-speed 2D results of every wet station on a grid of frequencies, interpolated (cubic splines) between.

    The sectional coefficients and radiation potentials are smooth in frequency once the irregular frequencies are
    removed, so a grid of ~60-100 frequencies replaces a 2D solve at every encounter frequency of every heading
    (docs/theory/strip_theory.md, interpolation accuracy).
    """

    sections: StripSections
    omegas: np.ndarray
    rho: float = 1025.0
    g: float = 9.81
    roll_centre_z: float = 0.0
    workers: int | None = None
    drift: bool = False
    panel_counts: list = field(default_factory=list)
    scattering_waves: dict | None = None  # {grid index: (n, 2) (nu, nu0)}: scattering solved in the same pass (kernels)
    drift_extrapolation: bool = True   # O(tau) parts Richardson-extrapolated in the panel count (n and n/1.5)

    def __post_init__(self):
        self.omegas = np.asarray(self.omegas, float)
        if self.omegas.ndim != 1 or self.omegas.size < 4 or not np.all(np.diff(self.omegas) > 0) or self.omegas[0] <= 0:
            raise ValueError("SectionDatabase: omegas must be an increasing grid of >= 4 positive frequencies")
        K_max = self.omegas[-1] ** 2 / self.g
        wet = np.flatnonzero(self.sections.wet)
        self._wet = wet
        jobs = []
        for k in wet:
            c = self.sections.contours[k]
            n = panels_for_section(c, K_max)
            self.panel_counts.append(n)
            jobs.append((c, n, self.omegas, self.rho, self.g, self.roll_centre_z, self.drift,
                         self.drift_extrapolation))
        workers = self.workers if self.workers is not None else (os.cpu_count() or 1)
        self.scattering_store = None
        if self.drift and self.scattering_waves:
            from hydro.strip import kernels

            both = parallel_map(kernels.solve_section_with_scattering,
                                [j + (self.scattering_waves,) for j in jobs], workers)
            results = [r for r, _ in both]
            self.scattering_store = {int(k): {kk: (w, parts, kernels.make_lookup(w)) for kk, (w, parts) in sc.items()}
                                     for k, (_, sc) in zip(wet, both)}
        else:
            results = parallel_map(_solve_section, jobs, workers)
        ns = self.sections.x.size
        nw = self.omegas.size
        self.added_mass = np.zeros((ns, nw, 3, 3))
        self.damping = np.zeros((ns, nw, 3, 3))
        self.added_mass_inf = np.zeros((ns, 3, 3))
        self.potentials = [None] * ns
        self.panels = [None] * ns
        self.drift_coefficients = np.zeros((ns, nw, 3, 3, 3), complex) if self.drift else None
        for k, (a, b, phi, a_inf, panels, dr) in zip(wet, results):
            self.added_mass[k], self.damping[k], self.added_mass_inf[k] = a, b, a_inf
            self.potentials[k] = phi
            self.panels[k] = panels
            if self.drift:
                self.drift_coefficients[k] = dr
        # The exact sectional matrices are symmetric (2D reciprocity, tests/test_section_solver.py); the constant-panel
        # values are symmetric only to the discretisation error (~1 % for the small sway-roll coupling at 30 panels).
        # The strip theory uses their symmetric part, so that the 3D matrices keep the exact zero-speed symmetry and
        # the speed-reversal relations.
        self.added_mass = 0.5 * (self.added_mass + self.added_mass.transpose(0, 1, 3, 2))
        self.damping = 0.5 * (self.damping + self.damping.transpose(0, 1, 3, 2))
        self.added_mass_inf = 0.5 * (self.added_mass_inf + self.added_mass_inf.transpose(0, 2, 1))
        # splines in omega of a - i b/omega and of the potentials (per wet section)
        self._c_spline = CubicSpline(self.omegas, self.added_mass - 1j * self.damping / self.omegas[None, :, None, None],
                                     axis=1)
        self._phi_splines = {k: CubicSpline(self.omegas, self.potentials[k], axis=0) for k in wet}
        if self.drift:
            self._drift_spline = CubicSpline(self.omegas, self.drift_coefficients, axis=1)
        self._geom = {}
        self._mirror_half = {}  # n/2 where the Gauss points of panel n-1-p mirror those of panel p, else 0
        for k in wet:
            p = self.panels[k]
            gy, gz, gw = p.gauss_points(4)
            ny, nz = p.normals
            my, mz = p.midpoints
            n4g = gy * nz[:, None] - (gz - self.roll_centre_z) * ny[:, None]
            self._geom[k] = (gy, gz, gw, ny, nz, n4g)
            tol = 1e-12 * max(p.half_breadth, float(np.max(p.z)))
            mirrored = (p.symmetric and p.n % 2 == 0 and np.allclose(gy[::-1, ::-1], -gy, rtol=0, atol=tol)
                        and np.allclose(gz[::-1, ::-1], gz, rtol=0, atol=tol) and np.array_equal(gw[::-1, ::-1], gw)
                        and np.allclose(ny[::-1], -ny, rtol=0, atol=1e-12) and np.allclose(nz[::-1], nz, rtol=0, atol=1e-12)
                        and np.allclose(n4g[::-1, ::-1], -n4g, rtol=0, atol=tol))
            self._mirror_half[k] = p.n // 2 if mirrored else 0

    def check_range(self, omega_e):
        w = np.atleast_1d(omega_e)
        if np.any(~np.isfinite(w)) or np.any(w < self.omegas[0] * (1 - 1e-9)) or np.any(w > self.omegas[-1] * (1 + 1e-9)):
            raise ValueError(f"encounter frequency outside the section database range "
                             f"[{self.omegas[0]:.4g}, {self.omegas[-1]:.4g}] rad/s: {w[(w < self.omegas[0]) | (w > self.omegas[-1]) | ~np.isfinite(w)][:3]}")

    def coefficient(self, omega_e) -> np.ndarray:
        """c(x, omega_e) = a - i b/omega_e, shape (n_sections, n_omega, 3, 3) (zero for dry sections)."""
        self.check_range(omega_e)
        return self._c_spline(np.atleast_1d(omega_e))

    def drift_coefficient(self, omega_e) -> np.ndarray:
        """(n_sections, n_omega, 3 parts, 3, 3): the O(tau) sectional coefficients c_tau0 (force, eq. 37),
        c_tau0 (potential part) and c_tau1 (the nu0 part = 2 dc/dK), interpolated."""
        if not self.drift:
            raise ValueError("the section database was built without the drift problem (drift=False)")
        self.check_range(omega_e)
        return self._drift_spline(np.atleast_1d(omega_e))

    def potential(self, k: int, omega_e) -> np.ndarray:
        """Radiation potentials of wet section k at omega_e: (n_omega, n_panels, 3)."""
        return self._phi_splines[k](np.atleast_1d(omega_e))


def check_encounter_range(db, omega_e, U):
    """|omega_e| must lie in the section database's range; near omega_e = 0 (following waves of frequency close to
    g/U) the error says so."""
    w = np.abs(np.atleast_1d(omega_e))
    low = w < db.omegas[0] * (1 - 1e-9)
    if np.any(low) and U != 0:
        raise ValueError(f"encounter frequency |omega_e| = {w[low].min():.4g} rad/s below the section database's "
                         f"{db.omegas[0]:.4g} rad/s: following waves of frequency near g/U = {db.g / abs(U):.4g} rad/s "
                         "are met almost at rest (omega_e -> 0); leave those frequencies out")
    db.check_range(w)


class StripModel:
    """3D hydrodynamic coefficients and wave exciting forces by strip theory at ship speed U (zero drift)."""

    def __init__(self, database: SectionDatabase, U: float):
        if not np.isfinite(U):
            raise ValueError(f"ship speed U must be a finite number, got {U}")  # U < 0: sailing astern
        self.db = database
        self.U = float(U)
        self.x = database.sections.x
        self.w = database.sections.weights

    def _T(self, omega_e):
        """Section velocity matrices T (n_omega, n_sections, 3, 5)."""
        return section_velocity_matrix(self.x, omega_e, self.U)

    def _lever(self, omega_e, with_speed_term: bool):
        """alpha_J(x) = i w L_J + U L_J' (n_omega, n_sections, 5) and the 2D mode index of each force J."""
        w = np.atleast_1d(omega_e)[:, None]
        x = self.x[None, :]
        alpha = np.zeros((w.shape[0], x.shape[1], 5), complex)
        for J, (_, l0, l1) in enumerate(_FORCE_MAP):
            alpha[:, :, J] = 1j * w * (l0 + l1 * x) + (self.U * l1 if with_speed_term else 0.0)
        return alpha, [i for i, _, _ in _FORCE_MAP]

    def radiation(self, omega_e):
        """Added mass A and damping B, each (n_omega, 5, 5), modes (sway, heave, roll, pitch, yaw). A negative
        encounter frequency gives A(|omega_e|), B(|omega_e|) (Z(-w) = conj Z(w) for a real system)."""
        w = np.abs(np.atleast_1d(np.asarray(omega_e, float)))
        c = self.db.coefficient(w).transpose(1, 0, 2, 3)  # (n_omega, n_sections, 3, 3)
        cT = np.einsum("wsik,wskj->wsij", c, self._T(w))  # (n_omega, n_sections, 3, 5)
        alpha, imap = self._lever(w, True)
        rows = cT[:, :, imap, :]  # (n_omega, n_sections, 5 forces, 5 motions)
        H = np.einsum("s,wsJ,wsJj->wJj", self.w, alpha, rows)
        A = -H.real / w[:, None, None] ** 2
        B = H.imag / w[:, None, None]
        return A, B

    def excitation(self, omega, chi):
        """Wave exciting forces per unit wave amplitude (n, 5) complex, with their Froude-Krylov part, for waves of
        frequency omega [rad/s] (arrays broadcast) from direction chi [rad]. Returns (F, F_FK, omega_e)."""
        omega, chi = np.broadcast_arrays(np.atleast_1d(np.asarray(omega, float)), np.atleast_1d(np.asarray(chi, float)))
        omega = omega.ravel()
        chi = chi.ravel()
        g, rho, U = self.db.g, self.db.rho, self.U
        omega, chi, negative = following_sea_map(omega, chi, U, g)  # omega_e < 0: the conjugate problem
        nu = omega**2 / g
        omega_e = encounter_frequency(omega, nu, U, chi)
        check_encounter_range(self.db, omega_e, U)
        nu0 = transverse_wave_number(nu, chi)
        n = omega.size
        fk2d = np.zeros((n, self.x.size, 3), complex)
        dif2d = np.zeros((n, self.x.size, 3), complex)
        for k in self.db._wet:
            gy, gz, gw, ny, nz, n4g = self.db._geom[k]
            xk = self.x[k]
            # incident potential phi_I = a e^{-nu z + i nu0 y}, a = (i g/omega) e^{i nu x cos chi}: the panel
            # integrals I_p = int e^{-nu z + i nu0 y} ds and the roll moment int n_4 e^{...} ds by the Gauss points
            amp = (1j * g / omega) * np.exp(1j * nu * xk * np.cos(chi))
            h = self.db._mirror_half[k]
            m = h if h else ny.size
            e = np.exp(-nu[:, None, None] * gz[None, :m] + 1j * nu0[:, None, None] * gy[None, :m]) * gw[None, :m]
            I_panel = np.sum(e, axis=2)                                # (n, m)
            I_roll = np.einsum("wpo,po->w", e, n4g[:m])
            if h:  # mirror-symmetric panels: panel n-1-p mirrors p, where e^{i nu0 y} -> its conjugate, n_4 -> -n_4
                I_panel = np.concatenate([I_panel, np.conj(I_panel[:, ::-1])], axis=1)
                I_roll = I_roll - np.conj(I_roll)
            iwr = 1j * omega * rho * amp
            fk2d[:, k, 0] = iwr * np.einsum("wp,p->w", I_panel, ny)  # (einsum: no BLAS threads for a small product)
            fk2d[:, k, 1] = iwr * np.einsum("wp,p->w", I_panel, nz)
            fk2d[:, k, 2] = iwr * I_roll
            # int dphi_I/dn ds = a (-nu n_z + i nu0 n_y) I_p (the normal constant on a panel): (n, n_panels)
            dn_panel = amp[:, None] * (-nu[:, None] * nz[None] + 1j * nu0[:, None] * ny[None]) * I_panel
            phi_rad = self.db.potential(k, omega_e)  # (n, n_panels, 3)
            dif2d[:, k, :] = -1j * omega_e[:, None] * rho * np.einsum("wpi,wp->wi", phi_rad, dn_panel)
        F_fk = np.zeros((n, 5), complex)
        F_d = np.zeros((n, 5), complex)
        for J, (i, l0, l1) in enumerate(_FORCE_MAP):
            L = l0 + l1 * self.x[None, :]
            F_fk[:, J] = np.sum(self.w[None, :] * L * fk2d[:, :, i], axis=1)
            F_d[:, J] = np.sum(self.w[None, :] * (L + self.U * l1 / (1j * omega_e[:, None])) * dif2d[:, :, i], axis=1)
        F = F_fk + F_d
        F[negative] = np.conj(F[negative])
        F_fk[negative] = np.conj(F_fk[negative])
        return F, F_fk, np.where(negative, -omega_e, omega_e)
