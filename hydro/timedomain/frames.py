"""Frame conversions, in one place: the model's NED/FRD outputs to ROS REP 103 (ENU earth, FLU body).

The model (hydro.timedomain.model) reports, as the Open Simulation Platform's vessel models do:
  - position in the earth frame NED: north, east, down [m];
  - attitude as Euler angles (roll phi, pitch theta, yaw psi) [rad] of the body frame FRD (x forward, y starboard,
    z down) relative to NED, in the z-y-x order: R_ned_frd = Rz(psi) Ry(theta) Rx(phi);
  - body-frame velocities (u, v, w) [m/s] and rates (p, q, r) [rad/s] in FRD.

REP 103 / REP 105: earth frame ENU (x east, y north, z up), body frame FLU (x forward, y left, z up). With
T = [[0, 1, 0], [1, 0, 0], [0, 0, -1]] (NED -> ENU, its own inverse) and D = diag(1, -1, -1) (FRD -> FLU):
  position_enu = T position_ned = (east, north, -down);
  R_enu_flu = T R_ned_frd D, which in Euler angles is roll' = roll, pitch' = -pitch, yaw' = pi/2 - yaw;
  linear/angular velocity in FLU = D (u, v, w), D (p, q, r) = (u, -v, -w), (p, -q, -r).
(docs/theory/timedomain.md section 2.)

An accelerometer fixed to the body measures the specific force f = a - g (a the acceleration of its point relative
to the earth, g = (0, 0, +g) in NED), in its own axes: f_frd = R_ned_frd^T (a_ned - g_ned), reported in FLU
(`specific_force_flu`): at rest and level f_flu = (0, 0, +g) (docs/theory/imu.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["EnuPose", "ned_to_enu", "quaternion_from_euler", "euler_from_quaternion", "rotation_ned_frd",
           "specific_force_flu", "NED_TO_ENU", "FRD_TO_FLU"]

NED_TO_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
FRD_TO_FLU = np.diag([1.0, -1.0, -1.0])


def rotation_ned_frd(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll): body (FRD) vectors to earth (NED)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def specific_force_flu(roll: float, pitch: float, yaw: float, accel_ned, g: float) -> np.ndarray:
    """Specific force f = a - g of a body-fixed accelerometer in FLU axes [m/s^2]: accel_ned the acceleration of
    its point relative to the earth (NED), the attitude (roll, pitch, yaw) of FRD in NED, g > 0 the gravity.
    f_flu = D R^T (a - (0, 0, g)), D = FRD_TO_FLU; level and at rest: (0, 0, +g)."""
    a = np.asarray(accel_ned, dtype=float)
    f_frd = rotation_ned_frd(roll, pitch, yaw).T @ (a - np.array([0.0, 0.0, float(g)]))
    return FRD_TO_FLU @ f_frd


def quaternion_from_euler(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w) of Rz(yaw) Ry(pitch) Rx(roll), w >= 0."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    q = (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
         cr * cp * cy + sr * sp * sy)
    return q if q[3] >= 0 else tuple(-c for c in q)


def euler_from_quaternion(x: float, y: float, z: float, w: float) -> tuple[float, float, float]:
    """(roll, pitch, yaw) of a unit quaternion, z-y-x order (inverse of quaternion_from_euler)."""
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


@dataclass(frozen=True)
class EnuPose:
    """A pose and twist in REP 103 frames: position in ENU [m], orientation quaternion (x, y, z, w) of FLU in ENU,
    body-frame (FLU) linear [m/s] and angular [rad/s] velocity."""

    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]
    linear_velocity: tuple[float, float, float]
    angular_velocity: tuple[float, float, float]
    roll: float
    pitch: float
    yaw: float


def ned_to_enu(north, east, down, roll, pitch, yaw, u, v, w, p, q, r) -> EnuPose:
    """The model's NED position, FRD Euler angles and FRD body velocities as REP 103 ENU/FLU (module docstring)."""
    roll_e, pitch_e, yaw_e = roll, -pitch, _wrap(math.pi / 2 - yaw)
    return EnuPose(position=(float(east), float(north), -float(down)),
                   orientation=quaternion_from_euler(roll_e, pitch_e, yaw_e),
                   linear_velocity=(float(u), -float(v), -float(w)),
                   angular_velocity=(float(p), -float(q), -float(r)),
                   roll=float(roll_e), pitch=float(pitch_e), yaw=float(yaw_e))
