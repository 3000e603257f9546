"""The O(tau) lateral-drift problem of a 2D section (paper eqs. 16-17, 23-26, 37, Appendix A).

A section drifting laterally with velocity V0 (the body frame sees a current -V0 along y) in waves of encounter
frequency omega_e0 and transverse wave number nu0 = nu sin(chi - psi0). With tau = V0 omega_e0 / g and
phi = phi1 + tau phi_tau, the O(tau) potentials of the radiation modes (sway, heave, roll) and of the scattering
problem satisfy

    d phi_tau / dn = 0 on the hull,                                                         (eq. 16)
    K phi_tau + d phi_tau / dz = -2 (i d/dy + nu0) phi1 on z = 0,      K = omega_e0^2/g,      (eq. 17)

and the radiation condition. Green's identity gives (eq. 23) 1/2 phi_tau + int phi_tau dG/dn = I(P) with the
free-surface integral I = -2 int_SF (nu0 phi1 + i d phi1/d eta) G d eta, which is turned into a hull integral with
G* = 2 (i d/d eta - nu0) dG/dK (eq. 24). Integrating the i d/d eta term by parts leaves waterline terms that the
paper's eq. 26 does not show:

    I(P) = int_SH [phi1 dG*/dn - G* d phi1/dn] ds - 2i [ phi1(Q_p) G(P; Q_p) - phi1(Q_s) G(P; Q_s) ],

Q_s, Q_p the starboard and port waterline points (the oscillating far-field terms vanish in the Abel sense, i.e.
with the radiation condition obtained from omega -> omega - i eps). The derivation, and the tests that decide
between the two forms, are in docs/theory/drift_section.md.

Forces. The body-frame pressure is p = -rho (i omega_e - V0 d/dy) Phi with the true encounter frequency
omega_e = omega_e0 + nu0 V0. Per unit velocity of mode j the force in mode i is F_i = -i omega_e c_ij with

    c_ij = -rho int (phi_j + i V0/omega_e d phi_j/dy) n_i ds,     V0/omega_e = tau g/omega_e0^2 + O(tau^2),

so c = c1 + tau c_tau with (eq. 37, extended to all couplings)

    c_tau_ij = M_tau_ij - i N_tau_ij / omega_e0 = -rho int (phi_tau_j + i g/omega_e0^2 d phi1_j/dy) n_i ds.

The exciting force per unit wave amplitude, F_j = rho int [i omega_e0 phi_I + (i omega_e - V0 d/dy) phi_S] n_j ds
(the incident-wave pressure is that of the undisturbed wave, (i omega_e - V0 d/dy) phi_I = i omega_e0 phi_I), gives

    F_tau_j = rho int [ i omega_e0 phi_S_tau + (g/omega_e0) (i nu0 - d/dy) phi_S1 ] n_j ds.

G* and the forcing are linear in nu0: G* = G*_0 + nu0 G*_1, so phi_tau = phi_tau0 + nu0 phi_tau1 is solved once for
both parts and any heading costs two matrix-vector products. The nu0 part is the encounter-frequency shift:
phi_tau1 = 2 d phi1/dK (K(omega_e) = K + 2 nu0 tau + O(tau^2)), and c_tau1 = 2 d c1/dK.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hydro.compiled import COMPILED
from hydro.section import kernels
from hydro.section.green import _e_minus_itheta, drift_influence_from_nodes, green_wave_at_nodes

__all__ = ["DriftSectionResult", "solve_drift", "contour_node_values", "tangential_y_derivative"]


@dataclass(frozen=True)
class DriftSectionResult:
    """O(tau) results of one section at one frequency (per unit length, SI).

    radiation_tau0, radiation_tau1: (3, 3) complex, c_tau = radiation_tau0 + nu0 * radiation_tau1 with
        c_tau_ij = M_tau_ij - i N_tau_ij / omega_e0 (eq. 37); i = force mode, j = motion mode (sway, heave, roll).
    radiation_potential_tau0: the potential part alone, -rho int phi_tau0_j n_i ds (the strip theory's U d/dx term
        acts on the potential, not on the pressure; radiation_tau1 has no pressure term, so it serves both).
    scattering_integral_tau: rho int phi_S_tau n_j ds per wave (likewise for the exciting force).
    excitation_tau: (n_waves, 3) complex F_tau_j per unit wave amplitude, at each wave's own nu0.
    potential_tau0, potential_tau1: (n_panels, 3 + n_waves) complex parts of phi_tau (radiation modes, then
        scattering potentials), phi_tau = potential_tau0 + nu0 potential_tau1.
    """

    omega: float
    radiation_tau0: np.ndarray
    radiation_tau1: np.ndarray
    excitation_tau: np.ndarray
    potential_tau0: np.ndarray
    potential_tau1: np.ndarray
    waterline_terms: bool = True
    radiation_potential_tau0: np.ndarray | None = None   # (3, 3): -rho int phi_tau0_j n_i ds (no d/dy pressure term)
    scattering_integral_tau: np.ndarray | None = None    # (n_waves, 3): rho int phi_S_tau n_j ds at each wave's nu0

    def radiation_coefficient(self, nu0: float = 0.0) -> np.ndarray:
        """c_tau(nu0) = M_tau - i N_tau / omega_e0, (3, 3) complex."""
        return self.radiation_tau0 + nu0 * self.radiation_tau1

    def added_mass(self, nu0: float = 0.0) -> np.ndarray:
        """M_tau_ij (eq. 37), (3, 3)."""
        return self.radiation_coefficient(nu0).real

    def damping(self, nu0: float = 0.0) -> np.ndarray:
        """N_tau_ij (eq. 37), (3, 3)."""
        return -self.omega * self.radiation_coefficient(nu0).imag


def contour_node_values(panels, phi: np.ndarray) -> np.ndarray:
    """Values at the panel nodes from panel-midpoint values (n_panels, ...), linear in arc length.

    Interior nodes interpolate between the two adjacent midpoints; the end (waterline) nodes are extrapolated
    linearly from the two panels next to them. Second-order accurate on smooth contours.
    """
    L = panels.length
    phi = np.asarray(phi)
    w = (L[1:] / (L[:-1] + L[1:])).reshape((-1,) + (1,) * (phi.ndim - 1))
    inner = w * phi[:-1] + (1 - w) * phi[1:]
    e0 = (L[0] / (L[0] + L[1]))
    e1 = (L[-1] / (L[-1] + L[-2]))
    first = phi[0] - e0 * (phi[1] - phi[0])
    last = phi[-1] - e1 * (phi[-2] - phi[-1])
    return np.concatenate([first[None], inner, last[None]], axis=0)


def tangential_y_derivative(panels, phi: np.ndarray, dphi_dn: np.ndarray) -> np.ndarray:
    """d phi/dy on each panel from the normal derivative and the tangential derivative of the panel values.

    With t = (t_y, t_z) along the node order and n = (t_z, -t_y): d/dy = n_y d/dn + t_y d/ds = n_y d/dn - n_z d/ds.
    """
    nodes = contour_node_values(panels, phi)
    ds = (nodes[1:] - nodes[:-1]) / panels.length.reshape((-1,) + (1,) * (phi.ndim - 1))
    ny, nz = panels.normals
    shape = (-1,) + (1,) * (phi.ndim - 1)
    return ny.reshape(shape) * dphi_dn - nz.reshape(shape) * ds


def solve_drift(solver, K, omega, nv, Gm, lsq, phi1, vn1, waves, waterline_terms: bool = True) -> DriftSectionResult:
    """The O(tau) problem at one frequency, reusing the zero-drift factorisation (called by SectionSolver.solve).

    phi1, vn1: zero-drift potentials and their normal derivatives (n_panels, 3 + n_waves); waves: (n_waves, 2).
    ``waterline_terms=False`` reproduces the paper's eq. 26 as printed (for the comparison in the tests).
    """
    panels = solver.panels
    rho, g = solver.rho, solver.g
    n = panels.n
    if COMPILED:  # the arithmetic of solve_frequencies (hydro.section.stacked._drift)
        e_mith = np.ascontiguousarray(_e_minus_itheta(panels))
        Gs0, Ds0, Gs1, Ds1 = (M[0, 0] for M in kernels.drift_influence_matrices(nv, e_mith, paired=False))
    else:
        Gs0, Ds0, Gs1, Ds1 = drift_influence_from_nodes(nv, panels)
    b0 = Ds0 @ phi1 - Gs0 @ vn1
    b1 = Ds1 @ phi1 - Gs1 @ vn1
    phi_nodes = contour_node_values(panels, phi1)
    if waterline_terms:
        G_wl = green_wave_at_nodes(nv, [0, n])  # (n_rows, 2): starboard (node 0), port (node n) waterline points
        b0 = b0 - 2j * (np.outer(G_wl[:, 1], phi_nodes[n]) - np.outer(G_wl[:, 0], phi_nodes[0]))
    phi_tau = lsq.solve(np.hstack([b0, b1]))
    ncol = phi1.shape[1]
    phi_tau0, phi_tau1 = phi_tau[:, :ncol], phi_tau[:, ncol:]

    dphi_dy = tangential_y_derivative(panels, phi1, vn1)
    NL = (solver.normals * panels.length[:, None]).T  # (3, n_panels): int n_i ds on each panel
    c0 = -rho * NL @ (phi_tau0[:, :3] + 1j * g / omega**2 * dphi_dy[:, :3])
    c1 = -rho * NL @ phi_tau1[:, :3]

    c0_pot = -rho * NL @ phi_tau0[:, :3]

    nu0 = waves[:, 1][None, :]
    cols = slice(3, None)
    phi_s_tau = phi_tau0[:, cols] + nu0 * phi_tau1[:, cols]  # (n_panels, n_waves), each wave at its own nu0
    integrand = 1j * omega * phi_s_tau + (g / omega) * (1j * nu0 * phi1[:, cols] - dphi_dy[:, cols])
    f_tau = (rho * NL @ integrand).T
    d_tau = (rho * NL @ phi_s_tau).T
    return DriftSectionResult(omega=float(omega), radiation_tau0=c0, radiation_tau1=c1, excitation_tau=f_tau,
                              potential_tau0=phi_tau0, potential_tau1=phi_tau1, waterline_terms=waterline_terms,
                              radiation_potential_tau0=c0_pot, scattering_integral_tau=d_tau)
