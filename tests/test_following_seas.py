"""Following waves overtaken by the ship (omega_e < 0): the frequency-domain results through the conjugate problem
(hydro.strip.strip_theory.following_sea_map, docs/theory/strip_theory.md "Following seas"), checked by methods that do not use
the mapping: the Froude-Krylov force at zero speed (it does not depend on the speed), the Haskind path against the
direct-scattering path, finite differences of the signed-frequency impedance, and the time-domain model."""

import math

import numpy as np
import pytest

from hydro.ship import load_ship
from hydro.strip.seakeeping import Seakeeping
from hydro.strip.strip_theory import StripModel, following_sea_map, transverse_wave_number

FN = 0.3  # U = 12.4 m/s: g/U = 0.79 rad/s, following waves shorter than lambda/L = 2 pi Fn^2 = 0.57 are overtaken


@pytest.fixture(scope="module")
def sk(s175_database):
    return Seakeeping(load_ship("s175"), FN, roll_damping="critical", drift=True, database=s175_database)


@pytest.fixture(scope="module")
def dm(sk):
    return sk.drift_model()


def _omega(sk, lam):
    return np.sqrt(2 * math.pi * sk.ship.g / (np.asarray(lam, float) * sk.ship.lpp))


def _cases(sk):
    """(omega, chi) with omega_e well below zero (|omega_e| > 0.1 rad/s)."""
    w = _omega(sk, [0.25, 0.3, 0.35])
    chi = np.radians([180.0, 165.0])
    W, C = (a.ravel() for a in np.meshgrid(w, chi))
    we = W + W**2 / sk.ship.g * sk.U * np.cos(C)
    assert np.all(we < -0.1)
    return W, C, we


def test_mapping_is_an_involution_with_positive_encounter_frequency(sk):
    W, C, we = _cases(sk)
    wm, cm, neg = following_sea_map(W, C, sk.U, sk.ship.g)
    assert np.all(neg)
    assert np.allclose(wm + wm**2 / sk.ship.g * sk.U * np.cos(cm), -we)
    assert np.allclose(transverse_wave_number(wm**2 / sk.ship.g, cm), -transverse_wave_number(W**2 / sk.ship.g, C))


def test_froude_krylov_force_equals_the_zero_speed_value(sk):
    """The Froude-Krylov force depends on the wave alone, not on the ship's speed: with omega_e < 0 (mapped and
    conjugated) it equals the zero-speed force, computed at omega_e = omega > 0 without any mapping."""
    W, C, we = _cases(sk)
    _, fk_u, w_e = StripModel(sk.database, sk.U).excitation(W, C)
    _, fk_0, w_0 = StripModel(sk.database, 0.0).excitation(W, C)
    assert np.allclose(w_e, we) and np.all(w_0 > 0)
    assert np.abs(fk_u - fk_0).max() < 1e-10 * np.abs(fk_0).max()


def test_haskind_and_direct_scattering_agree_for_negative_encounter_frequency(sk, dm):
    """Two independent routes to the exciting force: Haskind (radiation potentials, StripModel) and direct 2D
    scattering solves (DriftStripModel, which also needs the incident-amplitude sign of the mapped problem).
    Same tolerance as the omega_e > 0 comparison in test_drift_strip.py."""
    W, C, we = _cases(sk)
    F_h, _, _ = StripModel(sk.database, sk.U).excitation(W, C)
    F_d, _, w_d = dm.excitation(W, C)
    assert np.allclose(w_d, we)
    for j in range(5):
        scale = np.abs(F_h[:, j]).max()
        assert np.abs(F_d[:, j] - F_h[:, j]).max() < 5e-3 * scale, j


def test_motions_agree_between_the_two_routes(sk, dm):
    W, C, _ = _cases(sk)
    r = dm.motions(W, C)
    r0 = sk.rao(W, C)
    assert np.all(r0.omega_e < 0) and np.allclose(r.omega_e0, r0.omega_e)
    assert np.abs(r.xi(0.0) - r0.xi).max() < 5e-3 * np.abs(r0.xi).max()


def test_o_tau_frequency_part_is_the_derivative_of_the_signed_frequency_impedance(sk, dm):
    """For omega_e0 < 0 the nu0 part of H_tau is (g/omega_e0) nu0 dZ/domega at the signed frequency, with
    Z(omega) = -omega^2 (M + A(|omega|)) + i omega B(|omega|) (a real system: Z(-w) = conj Z(w)), by central
    differences - a check of the -conj rule of the O(tau) terms."""
    from test_drift_strip import check_frequency_part_of_h_tau

    w = -np.array([0.45, 0.7, 1.0])
    H0 = check_frequency_part_of_h_tau(sk, dm, w, np.full(3, -0.02))
    # the current part follows -conj as well: (g/omega_e0) dZ/dV0 with dZ/dV0(-w) = conj dZ/dV0(w)
    _, _, Hp = dm.radiation(-w, np.zeros(3))
    assert np.allclose(H0, -np.conj(Hp))


def test_near_zero_encounter_frequency_is_refused_with_a_clear_message(sk):
    w = np.array([sk.ship.g / sk.U * 1.01])  # omega_e = omega (1 - omega U/g) ~ -0.008 rad/s
    with pytest.raises(ValueError, match="g/U"):
        StripModel(sk.database, sk.U).excitation(w, math.pi)


def test_time_domain_follows_a_wave_overtaken_by_the_ship(tmp_path):
    """Regular following waves with omega_e0 < 0 (the ship overtakes them): after transients the time-domain
    amplitude of every significant DOF equals the tables' RAO within 1 % (single-frequency memory, so the check is
    on the signed encounter frequency of the excitation, the phases and the conjugate table entries)."""
    from hydro.tables.table import build_tables, load_tables, save_tables
    from hydro.timedomain.model import ShipMotionModel
    from hydro.timedomain.waves import RegularWave

    from test_timedomain import _single_frequency_memory, _steady_amplitude

    ship = load_ship("s175")
    lam = np.array([0.25, 0.35])  # on the 15-deg heading grid no entry falls in |omega_e0| < 0.05 rad/s
    omega = np.sort(np.sqrt(2 * math.pi * ship.g / (lam * ship.lpp)))
    chis = np.arange(0.0, 180.0001, 15.0)
    p = tmp_path / "t.npz"
    save_tables(build_tables(ship, [FN], omega, chis, roll_damping="critical", progress=None), str(p))
    tab = load_tables(str(p))
    checked = 0
    # lambda/L = 0.25 (omega_e0 = -0.54, -0.60 rad/s at 165, 180 deg); at 0.35, and at 150 deg, the memory-free
    # single-frequency model (A, B frozen at one frequency: not a causal system) has an unstable pole at Fn 0.3 and
    # cannot be stepped to a steady state
    li = int(np.argmin(np.abs(tab.lambda_over_l - 0.25)))
    w = tab.omega[li]
    for chi_deg in (165.0, 180.0):
        h = list(tab.chi_deg).index(chi_deg)
        if True:
            we = tab.omega_e0[0, h, li]
            assert we < 0
            mem = _single_frequency_memory(tab, abs(we))
            model = ShipMotionModel(tab, mem, dt=0.05)
            model.set_sea_state_with_ramp(RegularWave(1.0, 2 * math.pi / w, direction_deg=-chi_deg))
            xi_td = _steady_amplitude(model, abs(we))
            xi_fd = tab.xi1[0, h, li]
            big = np.abs(xi_fd) > 0.05 * np.abs(xi_fd).max()
            # q = Re[xi e^{i omega_e t}] with omega_e < 0 is Re[conj(xi) e^{i |omega_e| t}]: the fit at |omega_e|
            # returns conj(xi) - amplitude and phase checked together
            assert np.all(np.abs(xi_td[big] - np.conj(xi_fd[big])) < 0.01 * np.abs(xi_fd[big])), \
                (chi_deg, xi_td, np.conj(xi_fd))
            checked += int(big.sum())
    assert checked >= 6


def test_drift_terms_of_an_overtaken_wave_give_the_same_real_response_in_both_descriptions(sk, dm):
    """A wave overtaken by the ship, (omega, chi) with omega_e0 < 0, is the same physical wave as (-omega, chi + pi)
    with encounter frequency -omega_e0 > 0 (its complex amplitudes conjugated). The drift enters through
    tau = V0 omega_e0 / g, which has opposite signs in the two descriptions, so the real force and motion at a
    lateral velocity V0, Re[(X1 + tau X_tau) e^{i omega_e0 t}], must agree only if X_tau maps with -conj (not
    +conj): checked for F1 + tau F_tau and xi1 + tau xi_tau at Fn 0.3, beta0 = -10 deg (V0 = 2.2 m/s), every DOF,
    to 1e-9 of the largest."""
    g, U = dm.db.g, dm.U
    V0 = -U * math.radians(-10.0)
    w = _omega(sk, [0.25, 0.3])
    for chi in np.radians([180.0, 165.0, 150.0]):
        a = dm.motions(w, chi)
        b = dm.motions(-w, chi + math.pi)
        assert np.all(a.omega_e0 < 0) and np.allclose(b.omega_e0, -a.omega_e0, rtol=1e-12)
        ta, tb = V0 * a.omega_e0 / g, V0 * b.omega_e0 / g
        t = np.linspace(0.0, 30.0, 7)
        for Xa, Xb in (((a.F1, a.F_tau), (b.F1, b.F_tau)), ((a.xi1, a.xi_tau), (b.xi1, b.xi_tau))):
            za = Xa[0] + ta[:, None] * Xa[1]
            zb = Xb[0] + tb[:, None] * Xb[1]
            ra = np.real(za[:, None, :] * np.exp(1j * a.omega_e0[:, None, None] * t[None, :, None]))
            rb = np.real(zb[:, None, :] * np.exp(1j * b.omega_e0[:, None, None] * t[None, :, None]))
            drift_part = np.abs(ta[:, None] * Xa[1]).max()
            assert drift_part > 1e-3 * np.abs(za).max()      # the drift terms are not negligible here
            assert np.abs(ra - rb).max() < 1e-9 * np.abs(za).max()
