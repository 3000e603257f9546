"""The rigid-body mass matrix (hydro.ship.mass) against a cloud of point masses, and the 5x5 matrix of the motion
equations as its sway..yaw block."""

import numpy as np

from hydro.ship.mass import rigid_body_mass_matrix
from hydro.strip.motions import RigidBody, mass_matrix


def _skew(r):
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def _point_cloud_matrix(masses, points):
    """Sum over point masses of [[m I, -m S(r)], [m S(r), -m S(r)^2]] (the kinetic energy of a rigid body)."""
    M = np.zeros((6, 6))
    for m, r in zip(masses, points):
        S = _skew(r)
        M[:3, :3] += m * np.eye(3)
        M[:3, 3:] += -m * S
        M[3:, :3] += m * S
        M[3:, 3:] += -m * S @ S
    return M


def test_mass_matrix_equals_point_cloud_with_offset_centre_of_gravity():
    # six equal masses at +-a, +-b, +-c about G: principal radii of gyration about G known in closed form
    a, b, c, m = 30.0, 4.0, 3.0, 1000.0
    g = np.array([-7.0, 0.0, 2.5])  # G aft of and below the origin (z down)
    offsets = [np.array(v) for v in ([a, 0, 0], [-a, 0, 0], [0, b, 0], [0, -b, 0], [0, 0, c], [0, 0, -c])]
    pts = [g + o for o in offsets]
    total = 6 * m
    kxx = np.sqrt((2 * m * (b**2 + c**2)) / total)
    kyy = np.sqrt((2 * m * (a**2 + c**2)) / total)
    kzz = np.sqrt((2 * m * (a**2 + b**2)) / total)
    M = rigid_body_mass_matrix(total, g[0], g[2], kxx, kyy, kzz)
    ref = _point_cloud_matrix([m] * 6, pts)
    assert np.allclose(M, ref, rtol=1e-12, atol=1e-9 * np.abs(ref).max())
    # the motion equations use its sway..yaw block, including m x_g^2 in pitch and yaw and -m x_g z_g in roll-yaw
    M5 = mass_matrix(RigidBody(total, g[0], g[2], kxx, kyy, kzz))
    assert np.allclose(M5, ref[1:, 1:], rtol=1e-12, atol=1e-9 * np.abs(ref).max())
    assert M5[3, 3] > total * kyy**2 * 1.01 and M5[2, 4] != 0.0
