"""The S-175 at zero drift through the whole pipeline (offsets -> 2D solver -> strip theory -> motions)."""

import math

import numpy as np
import pytest

from hydro.ship import load_ship
from hydro.strip.seakeeping import Seakeeping


@pytest.fixture(scope="module")
def s175(s175_database):
    return Seakeeping(load_ship("s175"), 0.15, roll_damping="critical", roll_damping_fraction=0.05,
                      database=s175_database)


def _omega(sk, lam_over_l):
    return np.sqrt(2 * math.pi * sk.ship.g / (np.asarray(lam_over_l) * sk.ship.lpp))


def test_roll_period_is_reproduced(s175):
    """kxx is chosen so that the uncoupled roll period with A44(omega) from the strip theory is the paper's 17.2 s."""
    assert 2 * math.pi / s175.roll_natural_frequency() == pytest.approx(17.2, rel=1e-6)
    assert 0.30 * 25.4 < s175.body.kxx < 0.376 * 25.4  # below the A44 = 0 bound, above the usual 0.30-0.33 B


def test_long_wave_limits(s175):
    """Heave -> 1 (head and beam), sway -> 1 (beam), pitch/(nu ha) -> 1 (head) as lambda/L grows; at Fn = 0.15 the
    pitch approaches 1 slowly (1.053, 1.038, 1.026 at lambda/L = 8, 12, 20)."""
    w = _omega(s175, [12.0, 20.0])
    head = s175.rao(w, 0.0).nondimensional_amplitudes()
    beam = s175.rao(w, math.pi / 2).nondimensional_amplitudes()
    assert np.all(np.abs(head[:, 1] - 1) < 0.01) and np.all(np.abs(beam[:, 1] - 1) < 0.01)
    assert np.all(np.abs(head[:, 3] - 1) < 0.05) and abs(head[1, 3] - 1) < abs(head[0, 3] - 1)
    assert np.all(np.abs(beam[:, 0] - 1) < 0.03) and abs(beam[1, 0] - 1) < abs(beam[0, 0] - 1)


def test_head_seas_zero_drift_has_no_lateral_motion(s175):
    r = s175.rao(_omega(s175, np.arange(0.4, 2.01, 0.2)), 0.0)
    assert np.max(np.abs(r.xi[:, [0, 2, 4]])) < 1e-9 * np.max(np.abs(r.xi[:, [1, 3]]))


def test_head_sea_heave_and_pitch_peaks_are_plausible(s175):
    """Shape checks against the general behaviour of the S-175 at Fn 0.15 (heave peak ~1.0-1.3 near lambda/L
    1.0-1.3, pitch rising to ~1.1-1.4 for lambda/L > 1.2); the comparison with published data is in docs."""
    lam = np.arange(0.5, 2.01, 0.05)
    r = s175.rao(_omega(s175, lam), 0.0).nondimensional_amplitudes()
    k = np.argmax(r[:, 1])
    assert 0.95 <= lam[k] <= 1.35 and 0.95 < r[k, 1] < 1.35
    assert 1.05 < r[:, 3].max() < 1.45 and lam[np.argmax(r[:, 3])] > 1.2


def test_beam_sea_roll_peak_near_the_natural_period(s175):
    """With damping, the beam-sea roll RAO peaks at the encounter frequency of the roll natural period."""
    wn = s175.roll_natural_frequency()
    w = np.linspace(0.6 * wn, 1.4 * wn, 81)
    r = s175.rao(w, math.pi / 2)
    k = np.argmax(np.abs(r.xi[:, 2]))
    assert abs(w[k] / wn - 1) < 0.03


def test_speed_terms_matter(s175):
    """Forward speed changes the head-sea pitch response (the U terms of the strip theory are active)."""
    sk0 = Seakeeping(s175.ship, 0.0, roll_damping="none", database=s175.database)
    w = _omega(s175, [1.2])
    assert abs(abs(sk0.rao(w, 0.0).xi[0, 3]) / abs(s175.rao(w, 0.0).xi[0, 3]) - 1) > 0.05


def test_bad_froude_number():
    with pytest.raises(ValueError, match="Froude"):
        Seakeeping(load_ship("s175"), float("nan"))


def test_ikeda_default_gives_a_roll_peak_near_17_2_s(s175_database):
    """With the default viscous roll damping (Ikeda, 5 deg) the S-175 at Fn 0.15 has its beam-sea roll
    peak within 2 % of T_phi = 17.2 s and a finite peak (damping ratio 1-5 % of critical)."""
    sk = Seakeeping(load_ship("s175"), 0.15, database=s175_database)
    lam = np.linspace(1.5, 3.5, 161) * sk.ship.lpp
    om = np.sqrt(2 * math.pi * sk.ship.g / lam)
    r = sk.rao(om, math.pi / 2).nondimensional_amplitudes()
    T_peak = 2 * math.pi / om[np.argmax(r[:, 2])]
    assert abs(T_peak / 17.2 - 1) < 0.02
    from hydro.strip.motions import mass_matrix
    from hydro.strip.strip_theory import StripModel

    wn = sk.roll_natural_frequency()
    A, B = StripModel(sk.database, sk.U).radiation(np.array([wn]))
    crit = 2 * math.sqrt(sk.C[2, 2] * (mass_matrix(sk.body)[2, 2] + A[0, 2, 2]))
    zeta = (B[0, 2, 2] + sk.ikeda_roll_damping([wn])[0]) / crit
    assert 0.01 < zeta < 0.05
    assert np.isfinite(r[:, 2]).all() and r[:, 2].max() < 60
