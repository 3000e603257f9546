"""Drift-extended strip theory of the S-175 (the paper's section 5-6 findings) and the table file."""

import math

import numpy as np
import pytest

from hydro.ship import load_ship
from hydro.strip.seakeeping import Seakeeping
from hydro.strip.strip_theory import transverse_wave_number
from hydro.tables.table import TableError, load_tables, save_tables

DRIFTS = (5.0, 0.0, -5.0, -10.0)


@pytest.fixture(scope="module")
def sk(s175_database):
    return Seakeeping(load_ship("s175"), 0.15, roll_damping="ikeda", drift=True, database=s175_database)


@pytest.fixture(scope="module")
def dm(sk):
    return sk.drift_model()


def _omega(sk, lam):
    return np.sqrt(2 * math.pi * sk.ship.g / (np.asarray(lam, float) * sk.ship.lpp))


def _V0(sk, beta_deg):
    return -sk.U * math.radians(beta_deg)


def test_zero_drift_reproduces_the_zero_drift_strip_theory(sk, dm):
    """beta0 = 0: the drift model (direct scattering solves, interpolated) equals the Haskind-based zero-drift
    model to interpolation accuracy."""
    w = _omega(sk, [0.5, 0.8, 1.1, 1.6])
    for chi in (0.0, math.radians(45), math.pi / 2, math.radians(135)):
        r = dm.motions(w, chi)
        r0 = sk.rao(w, chi)
        assert np.abs(r.xi(0.0) - r0.xi).max() < 2e-3 * np.abs(r0.xi).max()


@pytest.mark.parametrize("chi_deg", [0.0, 180.0])
def test_head_and_following_waves_heave_pitch_unchanged(sk, dm, chi_deg):
    """Paper section 5.1 / App. B: A33, A55, B33, B55, F3, F5 do not change with drift in head and following waves,
    so heave and pitch do not change with beta0."""
    lam = [0.6, 1.0, 1.4] if chi_deg == 0 else [1.0, 1.5, 2.0]
    w = _omega(sk, lam)
    r = dm.motions(w, math.radians(chi_deg))
    hp = [1, 3]
    assert np.abs(r.F_tau[:, hp]).max() < 1e-9 * np.abs(r.F1[:, hp]).max()
    Hh = r.H_tau[:, :, :][:, hp][:, :, hp]
    assert np.abs(Hh).max() < 1e-9 * np.abs(r.A1[:, 1, 1] * r.omega_e0**2).max()
    assert np.abs(r.xi_tau[:, hp]).max() < 1e-9 * np.abs(r.xi1[:, hp]).max()


def test_head_waves_lateral_forces_and_motions_grow_with_abs_beta(sk, dm):
    """F2, F4, F6 and sway, roll, yaw appear in head waves with drift, in proportion to |beta0| (-5 vs -10 deg),
    and are the same for +-5 deg."""
    w = _omega(sk, [0.8, 1.0, 1.2])
    r = dm.motions(w, 0.0)
    lat = [0, 2, 4]
    a5 = np.abs(r.xi(_V0(sk, -5.0))[:, lat])
    a10 = np.abs(r.xi(_V0(sk, -10.0))[:, lat])
    ap5 = np.abs(r.xi(_V0(sk, 5.0))[:, lat])
    assert np.all(a5 > 0) and np.allclose(a10, 2 * a5, rtol=1e-9) and np.allclose(ap5, a5, rtol=1e-9)
    f5 = np.abs(r.F1[:, lat] + r.tau(_V0(sk, -5.0))[:, None] * r.F_tau[:, lat])
    f10 = np.abs(r.F1[:, lat] + r.tau(_V0(sk, -10.0))[:, None] * r.F_tau[:, lat])
    assert np.all(f5 > 0) and np.allclose(f10, 2 * f5, rtol=1e-9)


@pytest.mark.parametrize("lam", [0.7, 1.2])
def test_beam_waves_trends_with_drift_angle(sk, dm, lam):
    """Paper section 6.3 / Fig. 15: as beta0 goes from 5 to -10 deg (the drift turns downwave), heave decreases and
    sway and roll increase (lambda/L = 0.7 and 1.2). Yaw increases at lambda/L = 1.2; at 0.7 our yaw is nearly
    independent of the drift (within 10 %), unlike the paper's."""
    r = dm.motions(_omega(sk, [lam]), math.pi / 2)
    amps = np.array([r.nondimensional_amplitudes(_V0(sk, b))[0] for b in DRIFTS])  # rows: beta0 = 5, 0, -5, -10
    assert np.all(np.diff(amps[:, 1]) < 0)  # heave decreases
    assert np.all(np.diff(amps[:, 0]) > 0)  # sway increases
    assert np.all(np.diff(amps[:, 2]) > 0)  # roll increases
    if lam == 1.2:
        assert np.all(np.diff(amps[:, 4]) > 0)
    else:
        assert np.ptp(amps[:, 4]) < 0.1 * amps[:, 4].mean()


def check_frequency_part_of_h_tau(sk, dm, w, nu0, rtol=2e-3):
    """The nu0 part of H_tau, H(nu0) - H(0), against (g/omega_e0) nu0 dZ/domega by central differences of the
    zero-drift impedance Z(omega) = -omega^2 (M + A) + i omega B of the strip model (signed omega: A, B at |omega|).
    Returns H(0) (the current part)."""
    from hydro.strip.motions import mass_matrix
    from hydro.strip.strip_theory import StripModel

    _, _, H = dm.radiation(w, nu0)
    _, _, H0 = dm.radiation(w, np.zeros(w.size))
    m = StripModel(sk.database, sk.U)
    M = mass_matrix(sk.body)
    h = 1e-4

    def Z(ww):
        A, B = m.radiation(ww)
        return -(ww[:, None, None] ** 2) * (M[None] + A) + 1j * ww[:, None, None] * B

    dZ = (Z(w + h) - Z(w - h)) / (2 * h)
    expected = (sk.ship.g / w)[:, None, None] * nu0[:, None, None] * dZ
    assert np.abs((H - H0) - expected).max() < rtol * np.abs(expected).max()
    return H0


def test_o_tau_equals_derivative_of_the_exact_frequency_shift(sk, dm):
    """The nu0 (encounter-frequency) part of H_tau equals the derivative of the zero-drift impedance along
    omega_e = omega_e0 + nu0 V0, by central differences of the zero-drift strip model (checks the derivative
    algebra dZ/domega, including the body-mass term)."""
    check_frequency_part_of_h_tau(sk, dm, np.array([0.55, 0.8, 1.05]), np.full(3, -0.02))


def test_tables_round_trip_and_refuse_corrupt_files(small_table_arrays, tmp_path):
    """The session's small S-175 table, straight from build_tables, saved and read back."""
    t = small_table_arrays
    p = tmp_path / "t.npz"
    save_tables(t, str(p))
    d = load_tables(str(p))
    for k, v in t.items():
        assert np.array_equal(np.asarray(d.arrays[k]), np.asarray(v)), k  # bit for bit
    # beta0 = 0 is the zero-drift result exactly; other drift angles follow from the tau-linear parts
    assert np.array_equal(d.motions(0.0), d.xi1[0])
    k = list(d.beta0_deg).index(-10.0)
    assert np.allclose(d.motions(-10.0), d.xi[0, k])
    with pytest.raises(TableError, match="outside"):
        d.motions(35.0)
    # corrupt and foreign files
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip file")
    with pytest.raises(TableError, match="bad.npz"):
        load_tables(str(bad))
    t2 = dict(t)
    del t2["xi_tau"]
    other = tmp_path / "other.npz"
    np.savez(other, **t2)
    with pytest.raises(TableError, match="missing"):
        load_tables(str(other))
    with pytest.raises(TableError, match="does not exist"):
        load_tables(str(tmp_path / "nope.npz"))


def test_transverse_wave_number_convention():
    """chi = 90 deg: waves from port, travelling to +y (nu0 < 0); head waves: nu0 = 0."""
    assert transverse_wave_number(0.1, math.pi / 2) == pytest.approx(-0.1)
    assert transverse_wave_number(0.1, 0.0) == 0.0
