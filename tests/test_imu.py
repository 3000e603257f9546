"""ShipSimulation.imu (hydro/simulation.py, hydro/frames.specific_force_flu): the accelerometer's specific force
against an independent derivation - the second finite difference of the model's published earth-frame positions,
gravity added through a rotation matrix built from the published ENU quaternion (not through rotation_ned_frd) -
and the gyro's yaw rate against the finite difference of the published heading (docs/theory/imu.md)."""

import math

import numpy as np
import pytest

from hydro.timedomain.frames import NED_TO_ENU
from hydro.timedomain.simulation import InputError, RegularWaveSpec, ShipSimulation

H = 0.01  # model step and finite-difference step [s]: truncation (omega_e h)^2 / 12 ~ 1e-5 relative


def _rot_from_quaternion(x, y, z, w):
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _position_enu(sim):
    o = sim.outputs()
    return NED_TO_ENU @ np.array([o.north, o.east, o.down])


def _yaw_enu(q):
    x, y, z, w = q
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def _run(sim, t_end, turn_rate=0.0, heading0=0.0):
    """Step with H to t_end, the mean-course heading turned continuously (per step) at turn_rate [rad/s, NED];
    returns the positions (ENU), the IMU outputs and the ENU yaw of the last three steps."""
    pos, imu, yaw = [], [], []
    n = round(t_end / H)
    for i in range(1, n + 1):
        sim.advance_to(i * H)
        if i >= n - 2:
            pos.append(_position_enu(sim))
            imu.append(sim.imu(turn_rate))
            yaw.append(_yaw_enu(imu[-1].orientation))
        if turn_rate:
            sim.set_heading(heading0 + math.degrees(turn_rate * i * H))
    return pos, imu, yaw


def _fd_specific_force(pos, imu_mid, g):
    a_enu = (pos[2] - 2 * pos[1] + pos[0]) / H**2
    R = _rot_from_quaternion(*imu_mid.orientation)   # FLU -> ENU
    return R.T @ (a_enu - np.array([0.0, 0.0, -g])), a_enu


@pytest.fixture(scope="module")
def table(small_table_path):
    return small_table_path


def _g(sim):
    return float(sim.tables.metadata["ship"]["g"])


def test_at_rest_and_level_the_accelerometer_reads_plus_g_up(table):
    sim = ShipSimulation.from_file(table, dt=0.05, heading_deg=30.0)
    sim.advance_to(5.0)
    m = sim.imu()
    assert m.linear_acceleration == pytest.approx((0.0, 0.0, _g(sim)), abs=1e-12)
    assert m.angular_velocity == pytest.approx((0.0, 0.0, 0.0), abs=1e-15)
    # a steady turn of the mean course: the centripetal U psi0_dot points into the turn (to starboard = FLU -y)
    sim2 = ShipSimulation.from_file(table, dt=0.05)
    rc = 0.02
    m2 = sim2.imu(turn_rate=rc)
    assert m2.linear_acceleration[1] == pytest.approx(-sim2.model.U * rc, rel=1e-12)
    assert m2.angular_velocity[2] == pytest.approx(-rc, rel=1e-12)   # FLU z up: a starboard turn is negative
    with pytest.raises(InputError, match="turn rate"):
        sim2.imu(turn_rate=float("inf"))


@pytest.mark.parametrize("drift_deg,turn_rate", [(0.0, 0.0), (-5.0, 0.0), (4.0, 0.02)])
def test_specific_force_equals_the_finite_difference_of_the_positions_plus_rotated_gravity(table, drift_deg,
                                                                                           turn_rate):
    sim = ShipSimulation.from_file(table, dt=H, heading_deg=10.0, beta0_deg=drift_deg)
    sim.set_waves(RegularWaveSpec(2.0, 9.0, direction_deg=250.0), ramp_s=5.0)   # bow-quartering from port
    pos, imu, yaw = _run(sim, 40.0, turn_rate, heading0=10.0)
    g = _g(sim)
    f_fd, a_enu = _fd_specific_force(pos, imu[1], g)
    f = np.array(imu[1].linear_acceleration)
    dynamic = np.linalg.norm(a_enu)
    assert dynamic > 0.1                      # the wave (and the turn) move the ship: a real check
    err = np.abs(f - f_fd)
    # per component against the size of the dynamic acceleration; the step-wise heading of the turning case
    # adds O(psi0_dot h) relative
    tol = (2e-4 if turn_rate == 0 else 2e-3) * dynamic
    assert np.all(err <= tol), (err, dynamic)
    # gravity is rotated by the attitude: the tilt shows in x and y, far above the tolerance
    assert abs(f[0]) + abs(f[1]) > 10 * tol
    # the gyro: ENU yaw rate by finite difference of the published orientation = angular_velocity z (small roll and
    # pitch: body r = psi_dot cos(theta) cos(phi) - theta_dot sin(phi))
    yaw_rate_fd = (yaw[2] - yaw[0]) / (2 * H)
    wz = imu[1].angular_velocity[2]
    tol_w = 0.03 * abs(yaw_rate_fd) + 2e-4
    assert wz == pytest.approx(yaw_rate_fd, abs=tol_w)
    if turn_rate:   # the wave-induced rate alone would miss the mean-course turn by far
        assert abs((wz + turn_rate) - yaw_rate_fd) > 10 * tol_w
    print(f"beta0 {drift_deg} psi0_dot {turn_rate}: |f - f_fd| max {err.max():.2e} m/s^2, |a| {dynamic:.3f}")
