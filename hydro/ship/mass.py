"""The rigid-body mass matrix of a ship: one home for the 6x6 matrix and the 5x5 one of the motion equations."""

from __future__ import annotations

import numpy as np


def rigid_body_mass_matrix(mass: float, x_g: float, z_g: float, kxx: float, kyy: float, kzz: float) -> np.ndarray:
    """6x6 rigid-body mass matrix (surge, sway, heave, roll, pitch, yaw) about an origin on the waterline.

    Paper axes (x fwd, y stbd, z down); G at (x_g, 0, z_g) from the origin; kxx, kyy, kzz the radii of gyration about
    axes through G (products of inertia about G neglected). M[0:3, 3:6] = -m S(r_G) with S(r) v = r x v, and the
    parallel-axis terms: M44 = m (kxx^2 + z_g^2), M55 = m (kyy^2 + x_g^2 + z_g^2), M66 = m (kzz^2 + x_g^2),
    M46 = -m x_g z_g (docs/theory/hull.md)."""
    m = float(mass)
    S = np.array([[0.0, -z_g, 0.0], [z_g, 0.0, -x_g], [0.0, x_g, 0.0]])
    M = np.zeros((6, 6))
    M[0, 0] = M[1, 1] = M[2, 2] = m
    M[0:3, 3:6] = -m * S
    M[3:6, 0:3] = m * S
    M[3, 3] = m * (kxx**2 + z_g**2)
    M[4, 4] = m * (kyy**2 + x_g**2 + z_g**2)
    M[5, 5] = m * (kzz**2 + x_g**2)
    M[3, 5] = M[5, 3] = -m * x_g * z_g
    return M
