"""The drift value object (hydro.drift): the paper's eqs. 1-4 and the one range rule."""

import math

import numpy as np
import pytest

from hydro.drift import Drift, DriftRangeError, encounter_frequency, table_drift_range_deg, true_encounter_frequency


def test_lateral_velocity_and_tau_follow_eqs_1_and_3():
    # eq. 3: V0 = -U beta0; eq. 1: tau = V0 omega_e0 / g. beta0 = -10 deg at U = 6.16 m/s: V0 = +1.0752 m/s
    d = Drift(-10.0)
    U, g = 6.16, 9.81
    assert d.beta0 == pytest.approx(-math.pi / 18, rel=1e-15)
    assert d.lateral_velocity(U) == pytest.approx(U * math.pi / 18, rel=1e-15)
    assert d.lateral_velocity(U) > 0            # beta0 < 0 drifts to starboard (+y)
    assert np.allclose(d.tau(np.array([0.5, -0.5]), U, g), np.array([0.5, -0.5]) * U * math.pi / 18 / g)


def test_true_encounter_frequency_is_the_phase_rate_seen_from_the_moving_ship():
    # a point moving with (U, V0) sees zeta = cos(omega t - nu (X cos chi_w ...)): d/dt of the phase at the ship.
    # Waves from chi (0 head, 90 deg from port) travel along (-cos chi, +sin chi) in the ship axes (x fwd, y stbd).
    g, U, V0 = 9.81, 6.0, 1.2
    for chi in np.radians([0.0, 45.0, 90.0, 135.0, 180.0]):
        omega = 0.7
        nu = omega**2 / g
        k = nu * np.array([-math.cos(chi), math.sin(chi)])    # wave vector (propagation direction)
        # phase omega t - k . x(t) with x(t) = (U, V0) t: rate omega - k . (U, V0)
        rate = omega - k @ np.array([U, V0])
        assert true_encounter_frequency(omega, nu, U, chi, V0) == pytest.approx(rate, rel=1e-14)
        assert encounter_frequency(omega, nu, U, chi) == pytest.approx(omega + nu * U * math.cos(chi), rel=1e-14)


def test_checked_names_the_value_the_range_and_its_source():
    with pytest.raises(DriftRangeError, match=r"beta0 = 12 deg is outside -10 \.\. 10 deg \(the table 'x.npz'\)"):
        Drift.checked(12.0, (-10.0, 10.0), source="the table 'x.npz'")
    for bad in (float("nan"), float("inf"), "5", True, None):
        with pytest.raises(DriftRangeError):
            Drift.checked(bad)
    assert Drift.checked(-10.0, (-10.0, 10.0)).beta0_deg == -10.0
    assert isinstance(DriftRangeError("x"), ValueError)


def test_table_range_rule():
    assert table_drift_range_deg([5.0, 0.0, -5.0, -10.0]) == (-10.0, 10.0)
    assert table_drift_range_deg([0.0]) == (-5.0, 5.0)           # at least 5 deg
    assert table_drift_range_deg([30.0]) == (-20.0, 20.0)        # at most the first-order limit
