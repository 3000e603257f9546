"""Motion equations (paper eqs. 5-6 and 9-11, zero drift) solved as one 5x5 system per frequency.

[-omega_e^2 (M + A) + i omega_e (B + B_visc) + C] xi = F, modes (sway, heave, roll, pitch, yaw), per unit wave
amplitude. For a port-starboard symmetric ship the system splits exactly into heave-pitch (eqs. 5-6) and
sway-roll-yaw (eqs. 9-11); solving it whole is the same thing and keeps the drift couplings in one place.

Mass matrix about the origin (on the waterline, the z axis through G at z_G below the waterline):
M22 = M33 = m, M44 = Ixx + m z_G^2 (Ixx about G), M55 = Iyy + m (x_G^2 + z_G^2), M66 = Izz + m x_G^2,
M24 = M42 = -m z_G, M26 = M62 = m x_G, M35 = M53 = -m x_G, M46 = M64 = -m x_G z_G (hydro.ship.mass); surge left out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hydro.ship.mass import rigid_body_mass_matrix
from hydro.strip.strip_theory import MODES, StripModel

__all__ = ["RigidBody", "mass_matrix", "MotionResult", "solve_motions"]


@dataclass(frozen=True)
class RigidBody:
    """Mass properties in the ship axes (x fwd, y stbd, z down, origin on the waterline)."""

    mass: float
    x_g: float
    z_g: float          # G below the waterline (z down): z_G = T - KG
    kxx: float          # radii of gyration about G
    kyy: float
    kzz: float

    def __post_init__(self):
        for name in ("mass", "kxx", "kyy", "kzz"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"RigidBody: {name} must be a positive number, got {v}")
        for name in ("x_g", "z_g"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"RigidBody: {name} must be finite")


def mass_matrix(body: RigidBody) -> np.ndarray:
    """5x5 mass matrix of the motion equations (sway, heave, roll, pitch, yaw): the 6x6 rigid-body matrix without
    surge (hydro.ship.mass.rigid_body_mass_matrix)."""
    return rigid_body_mass_matrix(body.mass, body.x_g, body.z_g, body.kxx, body.kyy, body.kzz)[1:, 1:]


@dataclass(frozen=True)
class MotionResult:
    omega: np.ndarray       # wave frequency [rad/s]
    chi: np.ndarray         # wave direction [rad]
    omega_e: np.ndarray     # encounter frequency
    xi: np.ndarray          # (n, 5) complex motion per unit wave amplitude (rotations in rad)
    A: np.ndarray
    B: np.ndarray
    F: np.ndarray

    @property
    def wave_number(self):
        return self.omega**2 / 9.81

    def nondimensional_amplitudes(self, g: float = 9.81) -> np.ndarray:
        """|xi2|/ha, |xi3|/ha, |xi4|/(ha nu), |xi5|/(ha nu), |xi6|/(ha nu) (the paper's normalisation)."""
        nu = self.omega**2 / g
        scale = np.array([1.0, 1.0, 0.0, 0.0, 0.0])[None, :] + np.array([0, 0, 1.0, 1.0, 1.0])[None, :] * nu[:, None]
        return np.abs(self.xi) / scale

    def phases_deg(self) -> np.ndarray:
        """Phase of each motion relative to the wave elevation at the origin, degrees (lead positive)."""
        return np.degrees(np.angle(self.xi))


def solve_motions(model: StripModel, body: RigidBody, C: np.ndarray, omega, chi, B_visc=None) -> MotionResult:
    """Motions per unit wave amplitude for waves (omega, chi) (broadcast arrays; chi in rad).

    C: (5, 5) restoring matrix. B_visc: extra (viscous) damping, a (5, 5) matrix or a callable
    B_visc(omega_e) -> (n, 5, 5) (e.g. equivalent-linear roll damping).
    """
    F, _, omega_e = model.excitation(omega, chi)
    A, B = model.radiation(omega_e)
    if B_visc is not None:
        Bv = B_visc(np.abs(omega_e)) if callable(B_visc) else np.broadcast_to(np.asarray(B_visc, float), B.shape)
        B = B + Bv
    M = mass_matrix(body)
    w = omega_e[:, None, None]
    H = -(w**2) * (M[None] + A) + 1j * w * B + np.asarray(C, float)[None]
    xi = np.linalg.solve(H, F[:, :, None])[:, :, 0]
    omega_b, chi_b = np.broadcast_arrays(np.atleast_1d(omega), np.atleast_1d(chi))
    return MotionResult(omega=omega_b.ravel().astype(float), chi=chi_b.ravel().astype(float), omega_e=omega_e,
                        xi=xi, A=A, B=B, F=F)


