"""Drift-extended strip theory (the paper's eqs. 7-8, 12-14): O(tau) changes of the 3D radiation impedance and of
the wave exciting forces, and the motion changes xi_tau, for a ship moving with speed U and drift angle beta0.

Derivation (docs/theory/drift_strip.md). The ship moves with (U, V0), V0 = -U beta0 (eq. 3); the incident wave
(omega, nu, chi) is met at the true encounter frequency omega_e = omega_e0 + nu0 V0 (omega_e0 = omega + nu U cos chi,
nu0 = -nu sin chi, see strip.transverse_wave_number), and every section sees the lateral current -V0. To first order in V0 the motion equation
Z(omega_e, V0) xi = F(V0) with Z = -omega^2 M + H_rad + C is expanded about (omega_e0, 0):

    Z1 xi_tau = F_tau - H_tau xi1,      xi = xi1 + tau xi_tau,  tau = V0 omega_e0 / g,

    H_tau = (g/omega_e0) [ dZ/dV0 |_omega + nu0 dZ/domega ]          (the current, then the frequency shift)
    dZ/dV0|_w = int [ i w L (w/g) c_cur + U L' (w/g) c_cur,pot ] T0 + [ i w L + U L' ] c1 T_V  dx
    dZ/dw     = -2 w M + int [ i L c1 + (i w L + U L') c1' ] T0 + (i w L + U L') c1 dT0/dw  dx,  c1' = (w/g) c_tau1

with the sectional O(tau) coefficients of hydro/section/drift_problem.py (c_cur = c_tau0 of eq. 37 including the
(g/w^2) d phi/dy pressure term, c_cur,pot its potential part, c_tau1 = 2 dc1/dK), T0 the section-velocity matrix of
the zero-drift strip theory and T_V the lateral-current term of the relative velocity: (d/dt - V0 d/dy) acting on
the vertical displacement xi3 + y xi4 - x xi5 gives -V0 xi4 in heave (the lateral analogue of STF's U xi5).

The exciting force F_J = int [L_J (F_FK + F_D) + U L_J' D] dx (F_D = 2D diffraction force with the current's
pressure, D = rho int phi_D n ds its potential integral) has F_tau = int [L_J F_D,tau + U L_J' D_tau] dx, with
F_D,tau (incl. the frequency shift of the scattering problem) and D_tau from the 2D drift problem; the incident wave
and its Froude-Krylov force do not change with the drift at fixed omega_e0.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from hydro.strip import kernels
from hydro.drift import encounter_frequency
from hydro.strip.motions import RigidBody, mass_matrix
from hydro.section.solver import SectionSolver
from hydro.strip.strip_theory import (_FORCE_MAP, SectionDatabase, check_encounter_range, drift_coarse_panels,
                                     following_sea_map, parallel_map, richardson, section_displacement_map,
                                     section_velocity_matrix, transverse_wave_number)

__all__ = ["DriftStripModel", "DriftMotions", "lagrange_stencil", "drift_credibility"]

BETA_CREDIBLE_DEG = 10.0
TAU_CREDIBLE = 0.1


def drift_credibility(beta0_deg, tau) -> list[str]:
    """Warnings where a first-order drift expansion is not credible (docs/theory/drift_strip.md, section 5)."""
    out = []
    b = np.abs(np.atleast_1d(beta0_deg))
    t = np.abs(np.atleast_1d(tau))
    if np.any(b > BETA_CREDIBLE_DEG):
        out.append(f"|beta0| = {b.max():g} deg exceeds {BETA_CREDIBLE_DEG:g} deg: the O(tau) expansion (and the "
                   "neglect of the hull's lift) is not credible there")
    if np.any(t > TAU_CREDIBLE):
        out.append(f"|tau| = {t.max():.3g} exceeds {TAU_CREDIBLE:g}: second-order current terms (V0^2/g phi_yy, "
                   "Doppler shifts K/(1 +- 2 tau)) are no longer small")
    return out


def lagrange_stencil(grid: np.ndarray, x: np.ndarray, order: int = 4):
    """Indices (n, order) and weights (n, order) of local Lagrange interpolation of order `order` (cubic: 4)."""
    x = np.atleast_1d(x)
    i = np.clip(np.searchsorted(grid, x) - order // 2, 0, grid.size - order)
    idx = i[:, None] + np.arange(order)[None, :]
    g = grid[idx]
    w = np.ones_like(g)
    for m in range(order):
        for n in range(order):
            if n != m:
                w[:, m] *= (x - g[:, n]) / (g[:, m] - g[:, n])
    return idx, w


def _scatter_section(args):
    contour, n_panels, omegas, rho, g, roll_centre_z, jobs = args[:7]
    extrapolate = args[7] if len(args) > 7 else True
    s = SectionSolver(contour, n_panels=n_panels, rho=rho, g=g, roll_centre_z=roll_centre_z)
    sc = SectionSolver(contour, n_panels=drift_coarse_panels(n_panels), rho=rho, g=g,
                       roll_centre_z=roll_centre_z) if extrapolate else None
    out = {}
    ks = list(jobs)
    # the grid frequencies of the section at once (SectionSolver.solve_frequencies: the same equations as solve)
    fine = s.solve_frequencies([omegas[k] for k in ks], waves=[jobs[k] for k in ks], drift=True,
                               wave_potentials=False)
    coarse = (sc.solve_frequencies([omegas[k] for k in ks], waves=[jobs[k] for k in ks], drift=True,
                                   wave_potentials=False)
              if sc is not None else [None] * len(ks))
    for k, r, rc in zip(ks, fine, coarse):
        f_tau, d_tau = r.drift.excitation_tau, r.drift.scattering_integral_tau
        if rc is not None:  # the O(tau) parts: Richardson from n and n/1.5 panels (strip_theory.richardson)
            f_tau = richardson(f_tau, rc.drift.excitation_tau, s.panels.n, sc.panels.n)
            d_tau = richardson(d_tau, rc.drift.scattering_integral_tau, s.panels.n, sc.panels.n)
        out[k] = (r.froude_krylov, r.diffraction, r.diffraction / (1j * omegas[k]), f_tau, d_tau)
    return out


@dataclass
class DriftMotions:
    """Motions with drift: xi = xi1 + tau xi_tau, per unit wave amplitude, (n, 5) complex."""

    omega: np.ndarray
    chi: np.ndarray
    omega_e0: np.ndarray
    tau_per_v0: np.ndarray      # tau = V0 * tau_per_v0 = V0 omega_e0 / g
    xi1: np.ndarray
    xi_tau: np.ndarray
    F1: np.ndarray
    F_tau: np.ndarray
    H_tau: np.ndarray           # (n, 5, 5)
    A1: np.ndarray
    B1: np.ndarray              # hydrodynamic damping (the motions used B1 + B_visc)
    B_visc: np.ndarray          # viscous (roll) damping at omega_e0, (n, 5, 5)
    F1_fk: np.ndarray | None = None  # the Froude-Krylov part of F1 (F1 - F1_fk: diffraction); F_tau has none

    def tau(self, V0: float) -> np.ndarray:
        return V0 * self.tau_per_v0

    def xi(self, V0: float) -> np.ndarray:
        return self.xi1 + self.tau(V0)[:, None] * self.xi_tau

    def nondimensional_amplitudes(self, V0: float, g: float = 9.81) -> np.ndarray:
        nu = self.omega**2 / g
        scale = np.where(np.arange(5)[None, :] >= 2, nu[:, None], 1.0)
        return np.abs(self.xi(V0)) / scale


class DriftStripModel:
    """Strip theory with the O(tau) drift terms for one speed U, on a section database built with drift=True."""

    def __init__(self, database: SectionDatabase, U: float, body: RigidBody, C: np.ndarray,
                 B_visc=None, workers: int | None = None):
        if not database.drift:
            raise ValueError("DriftStripModel needs a SectionDatabase built with drift=True")
        if not math.isfinite(U):
            raise ValueError(f"ship speed U must be finite, got {U}")
        self.db = database
        self.U = float(U)
        self.body = body
        self.M = mass_matrix(body)
        self.C = np.asarray(C, float)
        self.B_visc = B_visc
        self.workers = workers if workers is not None else (os.cpu_count() or 1)
        self.x = database.sections.x
        self.w = database.sections.weights

    # ------------------------------------------------------------------ section-velocity matrices
    def _T0(self, w):
        return section_velocity_matrix(self.x, w, self.U)

    def _dT0(self, w):
        return np.broadcast_to(1j * section_displacement_map(self.x), (w.size, self.x.size, 3, 5))

    def _TV(self, n):
        T = np.zeros((n, self.x.size, 3, 5), complex)
        T[:, :, 1, 2] = -1.0
        return T

    def _integrate(self, w, c_force, c_pot, T, lever_force=None):
        """int [i w L c_force + U L' c_pot]_{i(J), :} T dx for every force J: (n, 5, 5).

        lever_force: the multiplier of c_force (default i w L); c arrays (n, n_sections, 3, 3)."""
        n = w.size
        H = np.zeros((n, 5, 5), complex)
        cf = np.einsum("wsik,wskj->wsij", c_force, T)
        cp = np.einsum("wsik,wskj->wsij", c_pot, T)
        for J, (i, l0, l1) in enumerate(_FORCE_MAP):
            L = l0 + l1 * self.x[None, :]
            mult = (1j * w[:, None] * L) if lever_force is None else lever_force(L)
            H[:, J, :] = np.einsum("s,ws,wsj->wj", self.w, mult, cf[:, :, i, :]) \
                + np.einsum("s,wsj->wj", self.w * self.U * l1, cp[:, :, i, :])
        return H

    def radiation(self, omega_e0, nu0):
        """Zero-drift impedance pieces and the O(tau) impedance H_tau: returns (A1, B1, H_tau), (n, 5, 5).
        A negative omega_e0 (following waves overtaken by the ship) is the conjugate problem at -omega_e0 with
        -nu0 (strip.following_sea_map): A1, B1 unchanged, H_tau -> -conj(H_tau)."""
        w_signed = np.atleast_1d(np.asarray(omega_e0, float))
        negative = w_signed < 0
        nu0 = np.where(negative, -1.0, 1.0) * np.broadcast_to(np.asarray(nu0, float), w_signed.shape)
        w = np.abs(w_signed)
        g = self.db.g
        H1, dZ_dV, dZ_dw = self._impedance_parts(w, frequency_derivative=True)
        A1 = -H1.real / w[:, None, None] ** 2
        B1 = H1.imag / w[:, None, None]
        H_tau = (g / w)[:, None, None] * (dZ_dV + nu0[:, None, None] * dZ_dw)
        H_tau[negative] = -np.conj(H_tau[negative])
        return A1, B1, H_tau

    def current_impedance(self, omega_e):
        """dZ/dV0 at fixed encounter frequency omega_e > 0, (n, 5, 5) complex: the lateral-current part of the O(tau)
        radiation impedance alone (no frequency shift; per unit V0 [m/s])."""
        w = np.abs(np.atleast_1d(np.asarray(omega_e, float)))
        return self._impedance_parts(w, frequency_derivative=False)[1]

    def _impedance_parts(self, w, frequency_derivative: bool):
        """(H1, dZ/dV0|_w, dZ/dw|_V0) at encounter frequencies w > 0: the zero-drift radiation impedance
        -w^2 A1 + i w B1, the current part, and (if asked, else None) the frequency derivative of the whole Z."""
        g = self.db.g
        c1 = self.db.coefficient(w).transpose(1, 0, 2, 3)
        dc = self.db.drift_coefficient(w).transpose(1, 0, 2, 3, 4)  # (n, n_sections, 3 parts, 3, 3)
        c_cur, c_cur_pot, c_tau1 = dc[:, :, 0], dc[:, :, 1], dc[:, :, 2]
        T0 = self._T0(w)
        H1 = self._integrate(w, c1, c1, T0)
        wg = (w / g)[:, None, None, None]
        dZ_dV = self._integrate(w, wg * c_cur, wg * c_cur_pot, T0) + self._integrate(w, c1, c1, self._TV(w.size))
        if not frequency_derivative:
            return H1, dZ_dV, None
        c1p = wg * c_tau1
        dZ_dw = (-2 * w[:, None, None] * self.M[None]
                 + self._integrate(w, c1, np.zeros_like(c1), T0, lever_force=lambda L: 1j * L)
                 + self._integrate(w, c1p, c1p, T0) + self._integrate(w, c1, c1, self._dT0(w)))
        return H1, dZ_dV, dZ_dw

    # ------------------------------------------------------------------ exciting forces
    def _scattering(self, omega_e0, nu, nu0):
        """2D scattering quantities at every wet section, interpolated to omega_e0 (cubic Lagrange in omega):
        (FK, F_D1, D1, F_Dtau, D_tau), each (n, n_sections, 3)."""
        db = self.db
        idx, wts = lagrange_stencil(db.omegas, omega_e0)
        n = omega_e0.size
        wet = db._wet
        # which waves each grid frequency must solve: wave m needs grid points idx[m] (kernels.stencil_needs)
        needs = kernels.stencil_needs(idx, wts)
        results = kernels.stored_scattering(db, needs, nu, nu0)  # solved with the database (tables), if stored
        if results is None:
            waves_k = {k: np.c_[nu[ms], nu0[ms]] for k, (ms, _w) in needs.items()}
            jobs_per_section = [(db.sections.contours[sec], db.panel_counts[si], db.omegas, db.rho, db.g,
                                 db.roll_centre_z, waves_k, db.drift_extrapolation)
                                for si, sec in enumerate(wet)]
            results = parallel_map(_scatter_section, jobs_per_section, self.workers)
        out = [np.zeros((n, self.x.size, 3), complex) for _ in range(5)]
        for sec, res in zip(wet, results):
            for q, acc in enumerate(kernels.accumulate_stencil(needs, res, n)):
                out[q][:, sec] = acc
        # the Froude-Krylov force uses the wave frequency: the solver's i w rho int phi_I n used the grid w_k
        return out

    def excitation(self, omega, chi):
        """(F1, F_tau, omega_e0) per unit wave amplitude, (n, 5)."""
        F1, _F1_fk, Ft, w = self.excitation_parts(omega, chi)
        return F1, Ft, w

    def excitation_parts(self, omega, chi):
        """(F1, F1_fk, F_tau, omega_e0) per unit wave amplitude, (n, 5): the exciting force, its Froude-Krylov part
        F1_fk = int L_J F_FK dx (the undisturbed-wave pressure; the diffraction part is F1 - F1_fk) and the O(tau)
        change, which is all diffraction (the Froude-Krylov force does not change with drift at fixed omega_e0)."""
        omega, chi = np.broadcast_arrays(np.atleast_1d(np.asarray(omega, float)), np.atleast_1d(np.asarray(chi, float)))
        omega, chi = omega.ravel(), chi.ravel()
        g = self.db.g
        omega, chi, negative = following_sea_map(omega, chi, self.U, g)  # omega_e0 < 0: the conjugate problem
        nu = omega**2 / g
        w_e0 = encounter_frequency(omega, nu, self.U, chi)
        check_encounter_range(self.db, w_e0, self.U)
        nu0 = transverse_wave_number(nu, chi)
        fk_grid, fd1, d1, fdt, dt = self._scattering(w_e0, nu, nu0)
        # the 2D solver's incident wave has amplitude i g/|omega| (omega = sqrt(g nu)); the mapped problem's wave
        # frequency is -omega, so its incident potential i g/omega changes sign
        sgn = np.sign(omega)[:, None, None]
        fk_grid, fd1, d1, fdt, dt = (sgn * a for a in (fk_grid, fd1, d1, fdt, dt))
        # FK from the solver is i w_k rho int phi_I n with phi_I amplitude i g/omega: the interpolation in w_k of
        # w_k-proportional values gives i w_e0 ...; the physical Froude-Krylov pressure uses the wave frequency omega
        fk = fk_grid * (omega / w_e0)[:, None, None]
        phase = np.exp(1j * nu[:, None] * self.x[None, :] * np.cos(chi)[:, None])[:, :, None]
        fk, fd1, d1, fdt, dt = (a * phase for a in (fk, fd1, d1, fdt, dt))
        F1 = np.zeros((omega.size, 5), complex)
        Ffk = np.zeros_like(F1)
        Ft = np.zeros_like(F1)
        for J, (i, l0, l1) in enumerate(_FORCE_MAP):
            L = l0 + l1 * self.x[None, :]
            Ffk[:, J] = np.sum(self.w[None] * L * fk[:, :, i], axis=1)
            F1[:, J] = np.sum(self.w[None] * (L * (fk[:, :, i] + fd1[:, :, i]) + self.U * l1 * d1[:, :, i]), axis=1)
            Ft[:, J] = np.sum(self.w[None] * (L * fdt[:, :, i] + self.U * l1 * dt[:, :, i]), axis=1)
        F1[negative] = np.conj(F1[negative])
        Ffk[negative] = np.conj(Ffk[negative])
        Ft[negative] = -np.conj(Ft[negative])
        return F1, Ffk, Ft, np.where(negative, -w_e0, w_e0)

    # ------------------------------------------------------------------ motions
    def motions(self, omega, chi) -> DriftMotions:
        F1, F1_fk, Ft, w = self.excitation_parts(omega, chi)
        omega_b, chi_b = np.broadcast_arrays(np.atleast_1d(omega), np.atleast_1d(chi))
        omega_b, chi_b = omega_b.ravel().astype(float), chi_b.ravel().astype(float)
        nu0 = transverse_wave_number(omega_b**2 / self.db.g, chi_b)
        A1, B1, H_tau = self.radiation(w, nu0)
        Bv = self.B_visc(np.abs(w)) if self.B_visc is not None else np.zeros_like(B1)
        ww = w[:, None, None]
        Z1 = -(ww**2) * (self.M[None] + A1) + 1j * ww * (B1 + Bv) + self.C[None]
        xi1 = np.linalg.solve(Z1, F1[:, :, None])[:, :, 0]
        rhs = Ft - np.einsum("nij,nj->ni", H_tau, xi1)
        xi_tau = np.linalg.solve(Z1, rhs[:, :, None])[:, :, 0]
        return DriftMotions(omega=omega_b, chi=chi_b, omega_e0=w, tau_per_v0=w / self.db.g, xi1=xi1, xi_tau=xi_tau,
                            F1=F1, F_tau=Ft, H_tau=H_tau, A1=A1, B1=B1, B_visc=Bv, F1_fk=F1_fk)
