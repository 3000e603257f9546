"""The frequency and time domains give one answer under drift (docs/theory/drift_strip.md section 7,
docs/theory/timedomain.md section 5).

- the table's RAO at any drift angle (exact encounter-frequency shift) equals the strip solver's;
- the coefficients reported (A, B, F at the true encounter frequency) reproduce the RAO reported;
- the time-domain model's steady state in regular waves equals the frequency-domain solution of the same treatment,
  every DOF to 1 % of its own amplitude, beta0 = -10, -5, 5 deg, chi = 0, 45, 90, 135 deg, all table frequencies,
  with the model's own stiffness and viscous damping (course-keeping springs instead of the Munk yaw moment,
  ShipMotionModel.restoring_matrix; one viscous roll damping, the table's median);
- the paper's first-order treatment stays available and differs from the exact one where the shift is large
  against the bandwidth of a resonance.
"""

import math

import numpy as np
import pytest

from hydro.drift import Drift
from hydro.strip.response import solver_response, table_response
from hydro.tables.table import TableError, load_tables
from hydro.timedomain.model import MemoryModel, ShipMotionModel
from hydro.verification.fd_td import agreement, fd_with_model_stiffness, td_steady_state

BETAS = (-10.0, -5.0, 5.0)
CHIS = (0.0, 45.0, 90.0, 135.0)


@pytest.fixture(scope="module")
def table(small_table_path):
    return load_tables(small_table_path)


@pytest.fixture(scope="module")
def solver(table):
    """The strip solver on the table's own section grid and settings (critical roll damping)."""
    from hydro.ship import load_ship
    from hydro.strip.seakeeping import Seakeeping

    return Seakeeping(load_ship("s175"), float(table.fn[0]), omegas=table.omega_grid, roll_damping="critical",
                      drift=True)


def _per_dof_error(xi, ref, omega, g=9.81, floor=0.02):
    nu = omega[:, None] ** 2 / g
    scale = np.concatenate([np.ones((omega.size, 2)), np.repeat(nu, 3, axis=1)], axis=1)
    judged = np.abs(ref) / scale >= floor
    return np.where(judged, np.abs(xi - ref) / np.maximum(np.abs(ref), 1e-300), 0.0), judged


def test_table_and_solver_give_the_same_rao_at_any_drift_angle(table, solver):
    """The exact-shift RAO from the table (its zero-drift parts re-evaluated at the true encounter frequency by
    splines on its radiation grid, anchored at its own values) against the strip solver at the same points: every
    judged DOF to 0.1 % of its own amplitude (measured: 2e-5)."""
    hi = [list(table.chi_deg).index(c) for c in CHIS]
    rt = table_response(table, 0, hi, None, BETAS, "exact")
    rs = solver_response(solver, table.omega, CHIS, BETAS, "exact")
    worst = 0.0
    for b in range(len(BETAS)):
        for h in range(len(CHIS)):
            err, judged = _per_dof_error(rt.xi[b, h], rs.xi[b, h], table.omega)
            assert judged.sum() >= 10
            worst = max(worst, err.max())
    print(f"table vs solver, exact shift: largest error {100 * worst:.4f} % of the DOF's amplitude")
    assert worst < 1e-3
    # the true encounter frequency of the rows
    nu = table.omega**2 / 9.81
    we = Drift(-10.0).encounter_frequency(table.omega, nu, table.speed[0], math.radians(90.0))
    assert np.allclose(rt.omega_e[0, 2], we, rtol=1e-14)


def test_reported_coefficients_reproduce_the_reported_rao(table):
    """A, B (at the true encounter frequency, current included) and F of the response solve to its xi."""
    r = table_response(table, 0, None, None, BETAS, "exact")
    M, C = table.M, table.C
    from hydro.strip.response import table_parts

    for b in range(len(BETAS)):
        for h in range(table.chi_deg.size):
            p = table_parts(table, 0, h)
            w = r.omega_e[b, h][:, None, None]
            # the viscous damping re-evaluated like the impedance (critical damping: constant)
            Z = -(w**2) * (M + r.A[b, h]) + 1j * w * (r.B[b, h] + p.B_visc) + C
            xi = np.linalg.solve(Z, r.F[b, h][:, :, None])[:, :, 0]
            assert np.abs(xi - r.xi[b, h]).max() < 1e-9 * np.abs(r.xi[b, h]).max()


def test_first_order_treatment_is_the_tables_first_order_result(table):
    r = table_response(table, 0, None, None, BETAS, "first_order")
    for b, beta in enumerate(BETAS):
        assert np.array_equal(r.xi[b], table.motions(beta))
        A, B, F = table.coefficients(beta)
        assert np.array_equal(r.A[b], A) and np.array_equal(r.B[b], B) and np.array_equal(r.F[b], F)
        assert np.array_equal(r.omega_e[b], table.omega_e0[0])


def test_drift_outside_the_table_range_is_refused(table):
    lo, hi = table.drift_range_deg
    with pytest.raises(TableError, match=r"outside -10 \.\. 10 deg \(the drift range of the table"):
        table_response(table, 0, None, None, [hi + 0.5])


def _single_frequency_memory(table, omega_e):
    """A memory-free model whose A_inf, B_inf are the table's A, B at one encounter frequency: at that frequency the
    time-domain model must reproduce the frequency-domain solution exactly, independently of the memory fit."""
    from scipy.interpolate import CubicSpline

    A = CubicSpline(table.omega_grid, table.A_grid[0], axis=0)(omega_e)
    B = CubicSpline(table.omega_grid, table.B_grid[0], axis=0)(omega_e)
    z = np.zeros((0, 0))
    return MemoryModel(A_inf=A, B_inf=B, C_speed=np.zeros((5, 5)), Ar=z, Br=np.zeros((0, 5)), Cr=np.zeros((5, 0)))


@pytest.mark.parametrize("beta", BETAS)
def test_time_domain_drift_treatment_equals_the_frequency_domain(table, beta):
    """The time-domain model's drift treatment (true encounter frequency of the excitation, F1 + tau F_tau, the
    lateral-current impedance at the true encounter frequency) against the exact-shift frequency-domain solution:
    memory-free model with the table's A, B at the true encounter frequency (isolates the drift terms from the
    memory fit), chi = 0, 45, 90, 135 deg, lambda/L 0.6, 1.2, 2.0, 2.6 (beam-sea roll resonance with drift near
    2.0-2.6): every judged DOF within 1 % of its own amplitude. A memory-free model is not causal; at points where
    it has an unstable pole it cannot be stepped to a steady state and is skipped (counted)."""
    g = 9.81
    worst, judged_total, skipped = np.zeros(5), 0, 0
    for chi in CHIS:
        h = list(table.chi_deg).index(chi)
        for k in (1, 4, 6, 7):
            w = table.omega[k]
            we = float(Drift(beta).encounter_frequency(w, w**2 / g, table.speed[0], math.radians(chi)))
            mem = _single_frequency_memory(table, abs(we))
            model = ShipMotionModel(table, mem, dt=0.05, beta0_deg=beta)
            if np.linalg.eigvals(model._Ac).real.max() > 0:
                skipped += 1
                continue
            xi_td, we_td = td_steady_state(table, mem, beta, chi, w, settle_s=100.0)
            xi_fd, we_fd = fd_with_model_stiffness(table, mem, model, beta, h, k)
            assert we_td == pytest.approx(we, rel=1e-12) and we_fd == pytest.approx(we, rel=1e-12)
            err, judged = agreement(xi_td, xi_fd, w, g)
            assert np.all(err[judged] < 0.01), (beta, chi, k, err, judged)
            worst = np.maximum(worst, np.where(judged, err, 0.0))
            judged_total += int(judged.sum())
    print(f"beta0 {beta:g}: worst error per DOF (sway, heave, roll, pitch, yaw) {np.round(100 * worst, 3)} %, "
          f"{skipped} unstable memory-free points skipped")
    assert skipped <= 2 and judged_total >= 50


@pytest.fixture(scope="module")
def memory(table):
    return MemoryModel.from_tables(table)


@pytest.mark.slow
@pytest.mark.parametrize("beta", BETAS)
def test_time_domain_steady_state_equals_the_frequency_domain_every_dof(table, memory, beta):
    """Full sweep (slow, ~2-6 min per drift angle): the time-domain model with its fitted memory (default R2 >=
    0.99999) against the exact-shift frequency-domain solution with the model's own stiffness and damping,
    chi = 0, 45, 90, 135 deg, all 9 table frequencies: every DOF with at least 0.05 of the wave amplitude (slope)
    within 1 % of its own amplitude. The floor is 0.05 here, not the 0.02 of the memory-free test above: the
    memory fit's error is a fraction of the coupling impedances, so responses that exist only through weak
    couplings (beam-sea pitch, 0.02-0.04 of the wave slope) see it magnified; they are 1.2 % off at R2 0.99999
    (0.2 % at R2 0.999999, which in turn puts the small head-sea drift roll 1.4 % off) - bench/verify_fd_td.py
    prints every DOF down to 0.02 (docs/theory/timedomain.md section 5)."""
    g = 9.81
    worst, judged_total = np.zeros(5), 0
    for chi in CHIS:
        h = list(table.chi_deg).index(chi)
        model = ShipMotionModel(table, memory, dt=0.05, beta0_deg=beta)
        for k, w in enumerate(table.omega):
            xi_td, we = td_steady_state(table, memory, beta, chi, w)
            xi_fd, we_fd = fd_with_model_stiffness(table, memory, model, beta, h, k)
            assert we == pytest.approx(we_fd, rel=1e-12)
            err, judged = agreement(xi_td, xi_fd, w, g, floor=0.05)
            assert np.all(err[judged] < 0.01), (beta, chi, k, err, judged)
            worst = np.maximum(worst, np.where(judged, err, 0.0))
            judged_total += int(judged.sum())
    print(f"beta0 {beta:g}: worst error per DOF (sway, heave, roll, pitch, yaw) {np.round(100 * worst, 3)} %")
    assert judged_total >= 60


def test_cli_rao_and_coefficients_use_the_one_response(table, small_table_path, capsys):
    """hydro rao/coefficients --tables: the exact shift by default (rows at the true encounter frequency), the
    table's first-order xi1 + tau xi_tau with --paper-first-order; a drift outside the table's range is refused
    (exit 2, message naming the range and the table)."""
    from hydro.cli import main

    def rows(argv):
        assert main(argv) == 0
        lines = capsys.readouterr().out.strip().splitlines()
        return lines[0].split(","), np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])

    base = ["rao", "--tables", small_table_path, "--fn", "0.15", "--heading", "90", "--drift=-10"]
    cols, ex = rows(base)
    _, fo = rows(base + ["--paper-first-order"])
    h = list(table.chi_deg).index(90.0)
    nu = table.omega**2 / 9.81
    r_ex = table_response(table, 0, [h], None, [-10.0], "exact")
    assert np.allclose(ex[:, cols.index("omega_e")], r_ex.omega_e[0, 0], rtol=1e-7)
    assert np.allclose(fo[:, cols.index("omega_e")], table.omega_e0[0, h], rtol=1e-7)
    assert np.allclose(ex[:, cols.index("roll_amp")], np.abs(r_ex.xi[0, 0, :, 2]) / nu, rtol=1e-7)
    assert np.allclose(fo[:, cols.index("roll_amp")], np.abs(table.motions(-10.0)[h, :, 2]) / nu, rtol=1e-7)
    assert np.abs(ex[:, cols.index("roll_amp")] / fo[:, cols.index("roll_amp")] - 1).max() > 0.03  # they differ
    ccols, cx = rows(["coefficients", "--tables", small_table_path, "--fn", "0.15", "--heading", "90", "--drift=-10"])
    assert np.allclose(cx[:, ccols.index("omega_e")], r_ex.omega_e[0, 0], rtol=1e-7)
    assert main(base[:-1] + ["--drift=12"]) == 2
    err = capsys.readouterr().err
    assert "hydro: error: --drift: drift angle beta0 = 12 deg is outside -10 .. 10 deg" in err and "s175_small" in err
