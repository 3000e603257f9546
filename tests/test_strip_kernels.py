"""Kernels of the strip theory's scattering step (hydro.strip.kernels): the stencil inversion and accumulation
against explicit loops, and the one-pass database (radiation and scattering solved together) against separate
scattering solves."""

import math

import numpy as np
import pytest

import hydro.strip.drift_strip as drift_strip
from hydro.ship import load_ship
from hydro.strip import kernels
from hydro.strip.drift_strip import lagrange_stencil
from hydro.strip.seakeeping import Seakeeping


def test_stencil_needs_inverts_the_stencil():
    grid = np.geomspace(0.1, 3.0, 30)
    x = np.random.default_rng(3).uniform(0.1, 3.0, 57)
    idx, w = lagrange_stencil(grid, x)
    needs = kernels.stencil_needs(idx, w)
    rebuilt_w = np.zeros((x.size, grid.size))
    for k, (ms, wk) in needs.items():
        assert np.all(np.diff(ms) > 0)  # each wave once per grid point, in increasing order
        rebuilt_w[ms, k] = wk
    dense = np.zeros((x.size, grid.size))
    for m in range(x.size):
        dense[m, idx[m]] = w[m]
    assert np.array_equal(rebuilt_w, dense)


def test_accumulate_stencil_equals_the_explicit_sum():
    rng = np.random.default_rng(5)
    grid = np.linspace(0.0, 1.0, 12)
    x = rng.uniform(0, 1, 20)
    idx, w = lagrange_stencil(grid, x)
    needs = kernels.stencil_needs(idx, w)
    res = {k: tuple(rng.normal(size=(ms.size, 3)) + 1j * rng.normal(size=(ms.size, 3)) for _ in range(5))
           for k, (ms, _w) in needs.items()}
    got = kernels.accumulate_stencil(needs, res, x.size)
    for q in range(5):
        ref = np.zeros((x.size, 3), complex)
        for m in range(x.size):
            for j, k in enumerate(idx[m]):
                p = list(needs[int(k)][0]).index(m)
                ref[m] += w[m, j] * res[int(k)][q][p]
        assert np.allclose(got[q], ref, rtol=1e-14, atol=1e-14 * np.abs(ref).max())


@pytest.fixture(scope="module")
def one_pass():
    """A coarse drift database of the S-175 whose scattering problems for a few waves were solved with it."""
    ship = load_ship("s175")
    grid = np.geomspace(0.15, 2.0, 14)
    omega = np.array([0.45, 0.6, 0.8])
    chi = np.radians([0.0, 60.0, 120.0, 180.0])
    W, C = np.meshgrid(omega, chi)
    U = 0.15 * math.sqrt(ship.g * ship.lpp)
    waves = kernels.table_scattering_waves(grid, [U], W.ravel(), C.ravel(), ship.g, lagrange_stencil)
    sk = Seakeeping(ship, 0.15, omegas=grid, roll_damping="none", drift=True, workers=1, scattering_waves=waves)
    return sk, W.ravel(), C.ravel()


def test_one_pass_scattering_equals_separate_solves(one_pass, monkeypatch):
    sk, w, c = one_pass
    dm = sk.drift_model()
    calls = []
    real_map = drift_strip.parallel_map
    monkeypatch.setattr(drift_strip, "parallel_map", lambda *a: calls.append(1) or real_map(*a))
    F1, Ft, we = dm.excitation(w, c)
    assert not calls, "the stored scattering results were not used"
    store = sk.database.scattering_store
    sk.database.scattering_store = None
    try:
        F1s, Fts, wes = dm.excitation(w, c)
    finally:
        sk.database.scattering_store = store
    assert calls, "the comparison did not solve the scattering problems"
    assert np.array_equal(we, wes)
    for a, b in ((F1, F1s), (Ft, Fts)):
        scale = np.abs(b).max(axis=0)  # per mode
        assert np.all(np.abs(a - b).max(axis=0) <= 1e-12 * scale)


def test_waves_not_stored_are_solved(one_pass, monkeypatch):
    sk, w, c = one_pass
    dm = sk.drift_model()
    calls = []
    real_map = drift_strip.parallel_map
    monkeypatch.setattr(drift_strip, "parallel_map", lambda *a: calls.append(1) or real_map(*a))
    F1, _, _ = dm.excitation(np.array([0.55]), np.array([math.radians(30.0)]))
    assert calls and np.all(np.isfinite(F1)) and np.abs(F1).max() > 0
