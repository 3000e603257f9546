"""The time-domain model: exact integrator, excitation and frames against the frequency-domain tables."""

import math

import numpy as np
import pytest

from hydro.ship import load_ship
from hydro.tables.table import build_tables, load_tables, save_tables
from hydro.timedomain.model import InputError, MemoryModel, ShipMotionModel, foh_discretisation
from hydro.timedomain.waves import RegularWave


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    ship = load_ship("s175")
    lam = np.array([0.6, 0.8, 1.0, 1.2, 1.5, 2.0, 2.6])
    omega = np.sort(np.sqrt(2 * math.pi * ship.g / (lam * ship.lpp)))
    t = build_tables(ship, [0.15], omega, np.arange(0.0, 180.0001, 15.0), roll_damping="critical", progress=None)
    p = tmp_path_factory.mktemp("td") / "t.npz"
    save_tables(t, str(p))
    return load_tables(str(p))


def test_first_order_hold_is_exact_for_linear_input():
    """x' = a x + b u with u = c0 + c1 t: the FOH step equals the analytic solution."""
    a, b = -0.7, 2.0
    Phi, G0, G1 = foh_discretisation(np.array([[a]]), np.array([[b]]), 0.3)
    c0, c1, x0, dt = 1.5, -0.4, 0.2, 0.3
    # analytic: x(t) = e^{at}(x0 + int_0^t e^{-as} b (c0 + c1 s) ds)
    from scipy.integrate import quad

    xt = math.exp(a * dt) * (x0 + quad(lambda s: math.exp(-a * s) * b * (c0 + c1 * s), 0, dt)[0])
    x1 = Phi[0, 0] * x0 + G0[0, 0] * c0 + G1[0, 0] * (c0 + c1 * dt)
    assert x1 == pytest.approx(xt, rel=1e-12)


def _single_frequency_memory(tables, omega_e):
    """A memory-free model whose A_inf, B_inf are the table's A, B at one encounter frequency: at that frequency
    the time-domain model must reproduce the frequency-domain response exactly (tests the integrator, the
    excitation, the phases and the drift terms, independently of the memory fit)."""
    from scipy.interpolate import CubicSpline

    A = CubicSpline(tables.omega_grid, tables.A_grid[0], axis=0)(omega_e)
    B = CubicSpline(tables.omega_grid, tables.B_grid[0], axis=0)(omega_e)
    z = np.zeros((0, 0))
    return MemoryModel(A_inf=A, B_inf=B, C_speed=np.zeros((5, 5)), Ar=z, Br=np.zeros((0, 5)), Cr=np.zeros((5, 0)))


def _steady_amplitude(model, omega_e, n_periods=12, settle_periods=40):
    Te = 2 * math.pi / omega_e
    n_settle = int(settle_periods * Te / model.dt)
    model.step(n_settle)
    n = int(n_periods * Te / model.dt)
    ts, qs = np.zeros(n), np.zeros((n, 5))
    for k in range(n):
        o = model.step()
        ts[k], qs[k] = o.t, o.motions
    # sinusoid + a constant and a slow trend (the course-keeping springs' slow transient in sway/yaw)
    X = np.c_[np.cos(omega_e * ts), np.sin(omega_e * ts), np.ones_like(ts), ts - ts.mean()]
    coef, *_ = np.linalg.lstsq(X, qs, rcond=None)
    return coef[0] - 1j * coef[1]  # q = Re[xi e^{i w t}]


@pytest.mark.parametrize("chi_deg,lam_idx", [(0.0, 3), (90.0, 2), (135.0, 4)])
def test_regular_wave_reproduces_the_table_rao_at_zero_drift(tables, chi_deg, lam_idx):
    omega = tables.omega[lam_idx]
    h = list(tables.chi_deg).index(chi_deg)
    we = tables.omega_e0[0, h, lam_idx]
    mem = _single_frequency_memory(tables, we)
    model = ShipMotionModel(tables, mem, dt=0.05, heading_deg=0.0, current_correction=False)
    model.set_sea_state_with_ramp(RegularWave(1.0, 2 * math.pi / omega, direction_deg=-chi_deg))  # mu = psi0 - chi
    xi_td = _steady_amplitude(model, we)
    # the tables' RAO uses the viscous damping at that frequency; the model its median: compare with the
    # frequency-domain solution of the same matrices
    M, C = tables.M, tables.C
    Z = -we**2 * (M + mem.A_inf) + 1j * we * (mem.B_inf + model.B_visc) + C
    xi_fd = np.linalg.solve(Z, tables.F1[0, h, lam_idx])
    scale = np.abs(xi_fd).max()
    assert np.abs(xi_td - xi_fd).max() < 2e-3 * scale, (xi_td, xi_fd)


def test_inputs_are_validated(tables):
    mem = _single_frequency_memory(tables, 0.8)
    with pytest.raises(InputError, match="drift"):
        ShipMotionModel(tables, mem, beta0_deg=float("nan"))
    with pytest.raises(InputError, match="dt"):
        ShipMotionModel(tables, mem, dt=0.0)
    m = ShipMotionModel(tables, mem)
    with pytest.raises(InputError, match="drift"):
        m.set_drift(35.0)
    with pytest.raises(InputError, match="range"):
        m.set_sea_state_with_ramp(RegularWave(1.0, 60.0))


@pytest.mark.parametrize("chi_deg", [0.0, 90.0, 135.0])
@pytest.mark.parametrize("lam_idx", [2, 3, 4])
def test_regular_wave_with_drift_matches_the_frequency_domain(tables, chi_deg, lam_idx):
    """beta0 = -10 deg: the time-domain model (true encounter frequency, tau-linear excitation, lateral-current
    impedance) against the frequency-domain solution of the same equations at the true encounter frequency
    (0.5 %); and against the tables' RAO with the same (exact) treatment of the encounter-frequency shift (1 %),
    which at 135 deg, where the drift shifts the encounter frequency onto the roll resonance, differs from the
    paper's first-order xi1 + tau xi_tau by 5-12 % (docs/theory/drift_strip.md section 7)."""
    beta = -10.0
    h = list(tables.chi_deg).index(chi_deg)
    w = tables.omega[lam_idx]
    U = tables.speed[0]
    V0 = -U * math.radians(beta)
    nu = w**2 / 9.81
    nu0 = -nu * math.sin(math.radians(chi_deg))
    we0 = tables.omega_e0[0, h, lam_idx]
    we = we0 + nu0 * V0
    mem = _single_frequency_memory(tables, we)
    model = ShipMotionModel(tables, mem, dt=0.05, beta0_deg=beta)
    model.set_sea_state_with_ramp(RegularWave(1.0, 2 * math.pi / w, direction_deg=-chi_deg))
    xi_td = _steady_amplitude(model, we)
    dA, dB = model._current_matrices()
    Z = (-we**2 * (tables.M + mem.A_inf + V0 * dA) + 1j * we * (mem.B_inf + model.B_visc + V0 * dB) + tables.C)
    tau = V0 * we0 / 9.81
    xi_fd = np.linalg.solve(Z, tables.F1[0, h, lam_idx] + tau * tables.F_tau[0, h, lam_idx])
    scale = np.abs(xi_fd).max()
    assert np.abs(xi_td - xi_fd).max() < 5e-3 * scale
    from hydro.strip.response import table_response

    ref = table_response(tables, 0, [h], [lam_idx], [beta], "exact").xi[0, 0, 0]
    assert np.abs(np.abs(xi_td) - np.abs(ref)).max() < 1e-2 * np.abs(ref).max()


@pytest.fixture(scope="module")
def fitted_memory(tables):
    return MemoryModel.from_tables(tables)


@pytest.mark.parametrize("chi_deg,modes", [(0.0, (1, 3)), (90.0, (1, 2))])
def test_fitted_memory_reproduces_the_rao(tables, fitted_memory, chi_deg, modes):
    """With the state-space memory fitted to the table (R2 >= 0.9995 per coupling), the steady-state response to
    regular waves matches the tables' RAO: head seas heave and pitch, beam seas heave and roll, within 1 % of each
    motion's amplitude at lambda/L 1.0-2.6 (the wave-frequency range where these motions matter)."""
    h = list(tables.chi_deg).index(chi_deg)
    for li in range(tables.omega.size):
        if tables.lambda_over_l[li] < 0.95:
            continue
        w = tables.omega[li]
        we = tables.omega_e0[0, h, li]
        m = ShipMotionModel(tables, fitted_memory, dt=0.05)
        m.set_sea_state_with_ramp(RegularWave(1.0, 2 * math.pi / w, direction_deg=-chi_deg, t_ramp=20.0))
        xi = _steady_amplitude(m, we, settle_periods=60)
        ref = tables.xi1[0, h, li]
        for j in modes:
            assert abs(abs(xi[j]) / abs(ref[j]) - 1) < 0.01, (chi_deg, tables.lambda_over_l[li], j, xi[j], ref[j])


def test_free_decay_energy_never_grows(tables, fitted_memory):
    """Waves off, an initial roll and heave: the mechanical energy of the linear system (kinetic with M + A_inf,
    potential with C) decays (checked at every roll period within a 1 % numerical tolerance of the peak)."""
    m = ShipMotionModel(tables, fitted_memory, dt=0.05)
    m.state[1] = 0.5    # heave [m]
    m.state[2] = 0.1    # roll [rad]
    Minf = tables.M + fitted_memory.A_inf
    E = []
    for k in range(6000):
        m.step()
        q, qd = m.state[0:5], m.state[5:10]
        E.append(0.5 * qd @ Minf @ qd + 0.5 * q[1:4] @ tables.C[1:4, 1:4] @ q[1:4])
    E = np.array(E)
    period = int(17.2 / 0.05)
    peaks = np.array([E[i:i + period].max() for i in range(0, E.size - period, period)])
    assert np.all(np.diff(peaks) < 0.01 * peaks[0])
    assert peaks[-1] < 0.5 * peaks[0]


@pytest.fixture(scope="module")
def dense_tables(tmp_path_factory):
    ship = load_ship("s175")
    lam = np.linspace(0.4, 3.0, 27)
    omega = np.sort(np.sqrt(2 * math.pi * ship.g / (lam * ship.lpp)))
    t = build_tables(ship, [0.15], omega, np.arange(0.0, 180.0001, 15.0), roll_damping="critical", progress=None)
    p = tmp_path_factory.mktemp("td_dense") / "t.npz"
    save_tables(t, str(p))
    return load_tables(str(p))


@pytest.mark.slow
def test_irregular_sea_statistics_match_the_spectral_prediction(dense_tables):
    """A 3-hour long-crested beam sea (JONSWAP Hs 3 m, Tp 12 s, 120 components within the table's frequencies):
    the standard deviations of heave and roll equal sqrt(sum a_k^2 |xi(omega_k)|^2 / 2) with the tables' RAO
    (the discrete form of int |RAO|^2 S d omega) within 5 %."""
    from scipy.interpolate import CubicSpline

    from hydro.timedomain.waves import IrregularSea

    t = dense_tables
    mem = MemoryModel.from_tables(t)
    model = ShipMotionModel(t, mem, dt=0.1)
    sea = IrregularSea("jonswap", hs=3.0, tp=12.0, direction_deg=-90.0, n_frequencies=120, seed=7,
                       omega_range=(t.omega[0] * 1.001, t.omega[-1] * 0.999))
    model.set_sea_state_with_ramp(sea)
    model.step(600)  # 60 s of transient
    n = int(3 * 3600 / model.dt)
    q = np.zeros((n, 5))
    for k in range(n):
        model.step()
        q[k] = model.state[0:5]
    h = list(t.chi_deg).index(90.0)
    c = sea.components
    xi = CubicSpline(t.omega, t.xi1[0, h], axis=0)(c.omega)  # (n_components, 5)
    pred = np.sqrt(np.sum(0.5 * c.amplitude[:, None] ** 2 * np.abs(xi) ** 2, axis=0))
    for j in (1, 2):  # heave, roll
        assert abs(q[:, j].std() / pred[j] - 1) < 0.05, (j, q[:, j].std(), pred[j])


@pytest.mark.slow
def test_short_crested_sea_statistics_match_the_spectral_prediction(dense_tables):
    """A 3-hour short-crested beam sea (JONSWAP Hs 3 m, Tp 12 s, cos-2s spreading s = 8 about 90 deg from port,
    40 frequencies x 9 directions): the standard deviations of heave and roll equal
    sqrt(sum a_k^2 |xi(omega_k, chi_k)|^2 / 2), the discrete form of the double integral of |RAO|^2 S(omega) D(mu),
    with the tables' RAO (cubic in omega, linear in chi over the 15-deg grid) within 5 %. With forward speed the
    oblique components meet the ship at other encounter frequencies, closer to the roll resonance: the predicted roll
    is nearly twice the long-crested one, so the check sees the directions."""
    from scipy.interpolate import CubicSpline

    from hydro.timedomain.waves import IrregularSea

    t = dense_tables
    model = ShipMotionModel(t, MemoryModel.from_tables(t), dt=0.1)
    sea = IrregularSea("jonswap", hs=3.0, tp=12.0, direction_deg=-90.0, spreading_s=8.0, n_frequencies=40,
                       n_directions=9, seed=11, omega_range=(t.omega[0] * 1.001, t.omega[-1] * 0.999))
    model.set_sea_state_with_ramp(sea)
    model.run(600)  # 60 s of transient
    q = model.run(int(3 * 3600 / model.dt))["motions"]
    c = sea.components
    chi = np.degrees(-c.direction)  # chi = psi0 - mu with psi0 = 0
    chi = (chi + 180.0) % 360.0 - 180.0
    assert np.all((chi > 0) & (chi < 180))  # s = 8 about 90 deg: no mirrored directions needed
    xi_w = CubicSpline(t.omega, t.xi1[0], axis=1)(c.omega)  # (n_chi, n_components, 5)
    g = t.chi_deg
    j = np.clip(np.searchsorted(g, chi) - 1, 0, g.size - 2)
    f = ((chi - g[j]) / (g[j + 1] - g[j]))[:, None]
    k = np.arange(c.omega.size)
    xi = (1 - f) * xi_w[j, k] + f * xi_w[j + 1, k]
    pred = np.sqrt(np.sum(0.5 * c.amplitude[:, None] ** 2 * np.abs(xi) ** 2, axis=0))
    h90 = list(g).index(90.0)
    xi_long = CubicSpline(t.omega, t.xi1[0, h90], axis=0)(c.omega)
    pred_long = np.sqrt(np.sum(0.5 * c.amplitude[:, None] ** 2 * np.abs(xi_long) ** 2, axis=0))
    assert pred[2] > 1.2 * pred_long[2]  # the spreading matters for roll
    print("short-crested std/pred heave %.4f roll %.4f; roll pred/long-crested %.2f"
          % (q[:, 1].std() / pred[1], q[:, 2].std() / pred[2], pred[2] / pred_long[2]))
    for m in (1, 2):  # heave, roll
        assert abs(q[:, m].std() / pred[m] - 1) < 0.05, (m, q[:, m].std(), pred[m])


def test_block_run_equals_stepping(tables):
    """run(n) (vectorised excitation, modal recursion) gives the same trajectory as n calls of step()."""
    from hydro.timedomain.waves import IrregularSea

    mem = _single_frequency_memory(tables, 0.6)

    def make():
        m = ShipMotionModel(tables, mem, dt=0.05, beta0_deg=-5.0, heading_deg=30.0)
        m.set_sea_state_with_ramp(IrregularSea("jonswap", hs=2.0, tp=11.0, direction_deg=-60.0, spreading_s=8.0,
                                               n_frequencies=10, n_directions=5, seed=3, t_ramp=10.0,
                                               omega_range=(tables.omega[0] * 1.001, tables.omega[-1] * 0.999)))
        return m

    a, b = make(), make()
    qa = np.array([a.step().motions for _ in range(2500)])
    r = b.run(2500, chunk=700)
    assert np.abs(qa - r["motions"]).max() < 1e-9 * np.abs(qa).max()
    assert abs(a.north - b.north) < 1e-9 and np.abs(a.state - b.state).max() < 1e-9 * np.abs(a.state).max()


@pytest.mark.parametrize("beta", [0.0, -10.0])
@pytest.mark.parametrize("chi_deg", [0.0, 90.0, 135.0])
def test_fitted_memory_reproduces_every_dof_of_the_frequency_domain_solution(tables, fitted_memory, beta, chi_deg):
    """Every DOF that the wave excites (amplitude >= 0.02 of the wave amplitude for sway and heave, of the wave slope
    nu a for roll, pitch and yaw) at all 7 table frequencies (lambda/L 0.6-2.6), beta0 = 0 and -10 deg, chi = 0, 90,
    135 deg: the steady-state time-domain response with the fitted memory (default R2 >= 0.99999) equals, within 1 %
    of its amplitude, the frequency-domain solution with the table's A(omega_e), B(omega_e) at the true encounter
    frequency, the drift's current correction and exciting force F1 + tau F_tau, and the model's own stiffness
    (course-keeping springs in place of the Munk yaw moment, ShipMotionModel.restoring_matrix). A 200-s ramp keeps
    the slow course-keeping mode (300 s) from being excited, which a 12-period fit window cannot separate.
    Measured (printed with -s): at most 0.81 % (beta0 = -10 deg, head seas), 0.42 % without drift."""
    from scipy.interpolate import CubicSpline

    t = tables
    h = list(t.chi_deg).index(chi_deg)
    Aspl = CubicSpline(t.omega_grid, t.A_grid[0], axis=0)
    Bspl = CubicSpline(t.omega_grid, t.B_grid[0], axis=0)
    U = t.speed[0]
    V0 = -U * math.radians(beta)
    xi_td, xi_fd = [], []
    for li, w in enumerate(t.omega):
        nu = w**2 / 9.81
        we0 = t.omega_e0[0, h, li]
        we = we0 + (-nu * math.sin(math.radians(chi_deg))) * V0
        m = ShipMotionModel(t, fitted_memory, dt=0.05, beta0_deg=beta)
        m.set_sea_state_with_ramp(RegularWave(1.0, 2 * math.pi / w, direction_deg=-chi_deg, t_ramp=200.0))
        xi_td.append(_steady_amplitude(m, we, settle_periods=60))
        dA, dB = m._current_matrices() if beta else (0.0, 0.0)
        Z = (-we**2 * (t.M + Aspl(we) + V0 * dA) + 1j * we * (Bspl(we) + m.B_visc + V0 * dB)
             + m.restoring_matrix() - fitted_memory.C_speed)  # the table's A(omega) holds the speed stiffness
        xi_fd.append(np.linalg.solve(Z, t.F1[0, h, li] + V0 * we0 / 9.81 * t.F_tau[0, h, li]))
    xi_td, xi_fd = np.array(xi_td), np.array(xi_fd)
    nu = t.omega**2 / 9.81
    scale = np.c_[np.ones_like(nu), np.ones_like(nu), nu, nu, nu]  # per unit wave amplitude / wave slope
    checked, worst = 0, 0.0
    for j in range(5):
        amp = np.abs(xi_fd[:, j])
        sig = amp / scale[:, j] >= 0.02
        err = np.abs(xi_td[sig, j] - xi_fd[sig, j]) / amp[sig]
        assert np.all(err < 0.01), (j, err)
        checked += int(sig.sum())
        worst = max([worst, *err])
    print(f"beta0 {beta:g} chi {chi_deg:g}: largest error {100 * worst:.2f} % of the amplitude")
    assert checked >= (12 if chi_deg == 0 and beta == 0 else 20)


def test_a_gradual_v0_change_is_discretised_ahead_and_a_jump_at_v0(tables, fitted_memory):
    """set_checked_course with a V0 tolerance: a gradual drift change keeps |V0 - V0_d| within the tolerance at
    every call with one re-discretisation per band width 2 tol (V0_d taken tol ahead of V0, never beyond the
    table's drift range); a jump, or no tolerance, discretises at V0 itself; a discretisation at a given V0 is the
    model's at the drift of that V0."""
    from hydro.drift import Drift

    tol = 0.05
    m = ShipMotionModel(tables, fitted_memory, dt=0.05)
    U, lim = m.course_speed, m.max_drift_deg
    span = U * math.radians(lim)
    count, Phi = 0, m.Phi
    for b in np.linspace(0.0, lim, 400):           # V0 from 0 to -span in steps of span/400 (<< tol)
        m.set_checked_course(0.0, Drift(float(b)), U, tol)
        count += m.Phi is not Phi
        Phi = m.Phi
        assert abs(m.V0 - m._v0_discretised) <= tol * (1 + 1e-12)
        assert abs(m._v0_discretised) <= span * (1 + 1e-12)
    # re-discretised near V0 = -tol, -3 tol, -5 tol, ...: half of span / tol
    assert abs(count - (span + tol) / (2 * tol)) <= 1.0 and count < 0.6 * span / tol
    # the last one is within tol of the range's end (and not beyond it)
    assert -span * (1 + 1e-12) <= m._v0_discretised <= -span + tol
    # discretised at V0_d = the model discretised at the drift whose V0 is V0_d (no tolerance: at V0 itself)
    other = ShipMotionModel(tables, fitted_memory, dt=0.05)
    other.set_checked_course(0.0, Drift(math.degrees(-m._v0_discretised / U)), U, 0.0)
    assert other._v0_discretised == other.V0
    assert np.allclose(other.Phi, m.Phi, rtol=0, atol=1e-12 * np.abs(m.Phi).max())
    # a jump of more than twice the tolerance: at V0
    m.set_checked_course(0.0, Drift(-2.0), U, tol)
    assert m._v0_discretised == m.V0
