"""Balanced truncation of the fitted fluid memory (hydro.timedomain.memory.reduction): a redundant realisation is cut
to its minimal order; on the S-175 fit every coupling keeps its response to REDUCTION_RTOL of its own size on a
grid the reduction did not see, the Hankel-singular-value bound holds, the reduced memory is stable, as passive as
the fit and in real modal form, and the time-domain model answers a sea state as it does with the full fit."""

import math

import numpy as np
import pytest

from hydro.tables.table import load_tables
from hydro.timedomain.memory import REDUCTION_RTOL, balanced_truncation, reduction_grid, state_space_response
from hydro.timedomain.model import MemoryModel, ShipMotionModel
from hydro.timedomain.simulation import load_model_data
from hydro.timedomain.waves import IrregularSea


@pytest.fixture(scope="module")
def fits(small_table_path):
    """The session table, its memory as fitted and as the time-domain model takes it (load_model_data: the default
    MemoryModel.from_tables, kept for the whole run), the latter checked to be the balanced truncation of the former."""
    t = load_tables(small_table_path)
    full = MemoryModel.from_tables(t, reduction_rtol=None)
    used = load_model_data(small_table_path).memory
    red = balanced_truncation(full.Ar, full.Br, full.Cr, t.omega_grid)
    assert used.fitted_order == full.n_states and used.reduction_change == red.max_relative_change
    for name in ("Ar", "Br", "Cr"):
        assert np.array_equal(getattr(used, name), getattr(red, name)), name
    for name in ("A_inf", "B_inf", "C_speed"):
        assert np.array_equal(getattr(used, name), getattr(full, name)), name
    return t, full, used


def _pair_block(sigma, beta, c):
    """A 2-state block of one pole pair sigma +- i beta as the fit realises it (b = (2, 0), output c)."""
    return np.array([[sigma, beta], [-beta, sigma]]), np.array([2.0, 0.0]), np.asarray(c, float)


def test_a_redundant_realisation_is_cut_to_its_minimal_order():
    # the structure of the fit: each coupling its own block, although the couplings of one input share their poles.
    # Input 0 drives outputs 0 and 1 through copies of the same two pole pairs (8 states, minimal 4), input 1 drives
    # output 1 through one pair: 10 states, minimal order 6
    poles = [(-0.1, 0.6), (-0.3, 1.4)]
    couplings = [(0, 0, poles, [(0.5, 0.2), (1.0, -0.4)]), (1, 0, poles, [(-0.2, 0.3), (0.4, 0.1)]),
                 (1, 1, [(-0.2, 0.9)], [(0.7, 0.1)])]
    A, B, C = np.zeros((10, 10)), np.zeros((10, 2)), np.zeros((2, 10))
    k = 0
    for i, j, ps, cs in couplings:
        for (s, b), c in zip(ps, cs):
            A[k:k + 2, k:k + 2], B[k:k + 2, j], C[i, k:k + 2] = _pair_block(s, b, c)
            k += 2
    omega = np.geomspace(0.2, 3.0, 40)
    red = balanced_truncation(A, B, C, omega)
    assert red.order_before == 10 and red.order == 6
    w = reduction_grid(omega)
    H, Hr = state_space_response(A, B, C, w), state_space_response(red.Ar, red.Br, red.Cr, w)
    assert np.abs(Hr - H).max() <= 1e-9 * np.abs(H).max()
    assert np.all(np.abs(Hr[:, 0, 1]) <= 1e-12 * np.abs(H).max())     # the absent coupling stays absent
    # the discarded Hankel singular values are zero, to the square root of the Gramians' rounding (~sqrt(eps))
    assert np.all(red.hankel_singular_values[6:] <= 1e-7 * red.hankel_singular_values[0])
    assert red.hankel_singular_values[5] >= 1e-3 * red.hankel_singular_values[0]


def test_what_cannot_be_reduced_is_returned_unchanged_and_bad_input_is_refused():
    A, B, C = np.array([[-0.5]]), np.array([[1.0]]), np.array([[2.0]])
    red = balanced_truncation(A, B, C, np.geomspace(0.2, 3.0, 10))
    assert red.order == red.order_before == 1 and red.Ar is not None and np.array_equal(red.Ar, A)
    unstable = balanced_truncation(np.array([[0.1]]), B, C, np.geomspace(0.2, 3.0, 10))
    assert unstable.order == 1 and unstable.max_relative_change == 0.0
    for bad in (0.0, 1.0, -1e-4, math.nan, "1e-4"):
        with pytest.raises(ValueError, match="rtol"):
            balanced_truncation(A, B, C, np.geomspace(0.2, 3.0, 10), rtol=bad)
    with pytest.raises(ValueError, match="as many outputs as inputs"):
        balanced_truncation(A, np.ones((1, 2)), C, np.geomspace(0.2, 3.0, 10))


def test_the_reduced_s175_memory_keeps_every_coupling_to_its_own_size(fits):
    t, full, red = fits
    assert red.fitted_order == full.n_states and red.n_states < 0.75 * full.n_states
    assert 0.0 < red.reduction_change <= REDUCTION_RTOL
    # an independent grid (the table's own frequencies and their midpoints, not the reduction's) and an independent
    # evaluation (one solve per frequency)
    w = np.sort(np.concatenate([t.omega_grid, 0.5 * (t.omega_grid[1:] + t.omega_grid[:-1])]))
    eye_f, eye_r = np.eye(full.n_states), np.eye(red.n_states)
    H = np.stack([full.Cr @ np.linalg.solve(1j * x * eye_f - full.Ar, full.Br) for x in w])
    Hr = np.stack([red.Cr @ np.linalg.solve(1j * x * eye_r - red.Ar, red.Br) for x in w])
    size = np.abs(H).max(axis=0)
    present = size > 1e-9 * size.max()
    assert present.sum() >= 13                                  # the 13 couplings of the S-175 fit
    assert np.all(np.abs(Hr - H).max(axis=0)[present] <= REDUCTION_RTOL * size[present])
    assert np.all(np.abs(Hr[:, ~present]) <= 1e-9 * size.max())  # no coupling the fit does not have


def test_the_hankel_bound_holds_and_the_reduced_memory_is_stable_passive_and_modal(fits):
    t, full, red = fits
    w = reduction_grid(t.omega_grid)
    H = state_space_response(full.Ar, full.Br, full.Cr, w)
    Hr = state_space_response(red.Ar, red.Br, red.Cr, w)
    size = np.abs(H).max(axis=0)
    s = np.sqrt(np.diag(size))
    scaled_error = (Hr - H) / np.outer(s, s)[None]
    r = balanced_truncation(full.Ar, full.Br, full.Cr, t.omega_grid)
    assert r.order == red.n_states
    # ||K^ - K^_r||_inf <= 2 sum of the discarded Hankel singular values (of the scaled system)
    assert np.linalg.norm(scaled_error, ord=2, axis=(1, 2)).max() <= r.bound * (1 + 1e-6)
    assert np.all(np.linalg.eigvals(red.Ar).real < 0)
    for i in range(5):
        if size[i, i] > 0:
            assert Hr[:, i, i].real.min() >= min(H[:, i, i].real.min(), 0.0) - REDUCTION_RTOL * size[i, i]
    # real modal form: nothing outside the 1 x 1 and 2 x 2 blocks on the diagonal
    n = red.n_states
    band = np.abs(np.subtract.outer(np.arange(n), np.arange(n))) <= 1
    assert np.all(red.Ar[~band] == 0.0)
    # the step matrix's eigenvectors as well conditioned as with the fit (the modal block run relies on them)
    conds = []
    for mem in (full, red):
        lam, V = np.linalg.eig(ShipMotionModel(t, mem, dt=0.05).Phi)
        conds.append(np.linalg.cond(V))
    assert conds[1] <= 10 * conds[0]


def test_the_time_domain_model_answers_a_sea_as_with_the_full_fit(fits):
    t, full, red = fits
    sea = IrregularSea("jonswap", hs=3.0, tp=10.0, direction_deg=-60.0, spreading_s=10.0, n_frequencies=20,
                       n_directions=5, seed=3, omega_range=(t.omega[0] * 1.001, t.omega[-1] * 0.999))
    runs = []
    for mem in (full, red):
        m = ShipMotionModel(t, mem, dt=0.05, heading_deg=0.0, beta0_deg=-5.0)
        m.set_sea_state_with_ramp(sea)
        runs.append(m.run(6000)["motions"][2000:])      # 100 .. 300 s
    a, b = runs
    size = np.abs(a).max(axis=0)
    # each DOF against its own size: the reduction's 1e-4 of the impedance, amplified at the resonances
    assert np.all(np.abs(a - b).max(axis=0) <= 2e-3 * size), np.abs(a - b).max(axis=0) / size
