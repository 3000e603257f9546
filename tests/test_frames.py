"""hydro.timedomain.frames: NED/FRD -> REP 103 ENU/FLU, checked against rotation matrices built independently."""

import math

import numpy as np
import pytest

from hydro.timedomain.frames import (FRD_TO_FLU, NED_TO_ENU, euler_from_quaternion, ned_to_enu, quaternion_from_euler,
                          rotation_ned_frd)


def _rot_from_quaternion(x, y, z, w):
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _elementary(axis, a):
    c, s = math.cos(a), math.sin(a)
    if axis == "x":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


ANGLES = np.random.default_rng(5).uniform([-1.0, -1.2, -3.1], [1.0, 1.2, 3.1], size=(25, 3))


@pytest.mark.parametrize("roll,pitch,yaw", ANGLES)
def test_rotation_is_z_y_x_and_the_quaternion_matches(roll, pitch, yaw):
    R = rotation_ned_frd(roll, pitch, yaw)
    assert np.allclose(R, _elementary("z", yaw) @ _elementary("y", pitch) @ _elementary("x", roll), atol=1e-14)
    q = quaternion_from_euler(roll, pitch, yaw)
    assert abs(np.linalg.norm(q) - 1) < 1e-14 and q[3] >= 0
    assert np.allclose(_rot_from_quaternion(*q), R, atol=1e-14)
    assert np.allclose(euler_from_quaternion(*q), (roll, pitch, yaw), atol=1e-12)


@pytest.mark.parametrize("roll,pitch,yaw", ANGLES)
def test_enu_pose_is_the_same_physical_pose(roll, pitch, yaw):
    """The ENU/FLU pose describes the same body: R_enu_flu = T R_ned_frd D, and the earth-frame velocity of a body
    point is the same vector expressed in either frame."""
    u, v, w, p, q, r = 6.0, -0.4, 0.2, 0.01, -0.02, 0.03
    e = ned_to_enu(100.0, -50.0, 1.5, roll, pitch, yaw, u, v, w, p, q, r)
    assert e.position == (-50.0, 100.0, -1.5)
    R_ned = rotation_ned_frd(roll, pitch, yaw)
    R_enu = _rot_from_quaternion(*e.orientation)
    assert np.allclose(R_enu, NED_TO_ENU @ R_ned @ FRD_TO_FLU, atol=1e-13)
    v_earth_ned = R_ned @ np.array([u, v, w])
    v_earth_enu = R_enu @ np.array(e.linear_velocity)
    assert np.allclose(NED_TO_ENU @ v_earth_ned, v_earth_enu, atol=1e-13)
    assert np.allclose(NED_TO_ENU @ (R_ned @ np.array([p, q, r])), R_enu @ np.array(e.angular_velocity), atol=1e-13)


def test_headings():
    """Heading north (NED yaw 0) is ENU yaw +90 deg; heading east is ENU yaw 0; starboard roll-down (positive NED
    roll) stays positive about the forward axis."""
    assert ned_to_enu(0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0).yaw == pytest.approx(math.pi / 2)
    assert ned_to_enu(0, 0, 0, 0, 0, math.pi / 2, 1, 0, 0, 0, 0, 0).yaw == pytest.approx(0.0, abs=1e-15)
    e = ned_to_enu(0, 0, 0, 0.1, 0.05, 0.0, 1, 0, 0, 0, 0, 0)
    assert e.roll == pytest.approx(0.1) and e.pitch == pytest.approx(-0.05)
