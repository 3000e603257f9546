"""The steered ship (hydro/coupled.py): manoeuvring model + wave-frequency seakeeping, docs/theory/coupling.md.

Checks: calm water with the rudder at zero is the straight run; the seakeeping models receive the manoeuvring
course at every step; a rudder step turns to starboard in NED and in REP 103; with the mean course held at a table
speed the coupled model IS the single-speed model; its steady state in a regular beam sea against the table's
frequency-domain motions; the speed interpolation against a table built at an intermediate speed; clamps, warnings
and bad commands."""

import math

import numpy as np
import pytest

from hydro.compiled import COMPILED
from hydro.coupled import V0_TOLERANCE, SteeredShipSimulation, speed_weights
from hydro.manoeuvring import seakeeping_inputs
from hydro.timedomain.simulation import RegularWaveSpec, ShipSimulation, load_model_data
from tests.conftest import build_small_table

FN_MID = 0.135


@pytest.fixture(scope="module")
def multi_speed_path(three_speed_table_path):
    """The session's small three-speed S-175 table (Fn 0.12, 0.15, 0.18; tests/conftest.py)."""
    return three_speed_table_path


@pytest.fixture(scope="module")
def steered(multi_speed_path):
    return SteeredShipSimulation.from_file(multi_speed_path, dt=0.1)


def _fresh(sim, heading_deg=0.0):
    sim._initial["heading_deg"] = heading_deg
    sim.reset()
    sim.set_waves(None)
    sim.warnings.clear()
    sim.course_log = None
    return sim


def test_speed_weights_interpolate_and_clamp():
    w, c = speed_weights([5.0, 6.0, 7.0], 6.25)
    assert np.allclose(w, [0.0, 0.75, 0.25]) and not c
    w, c = speed_weights([5.0, 6.0, 7.0], 6.0)
    assert np.allclose(w, [0.0, 1.0, 0.0]) and not c
    w, c = speed_weights([5.0, 6.0, 7.0], 4.0)
    assert np.allclose(w, [1.0, 0.0, 0.0]) and c
    w, c = speed_weights([6.0], 6.5)
    assert np.allclose(w, [1.0]) and c


def test_calm_water_with_the_rudder_at_zero_is_the_straight_run(steered):
    sim = _fresh(steered, heading_deg=30.0)
    u0 = sim.state[0]
    o = sim.advance_to(200.0)
    x = o.manoeuvring_state
    assert abs(x[1]) < 1e-12 and abs(x[2]) < 1e-12 and abs(x[6]) < 1e-12 and abs(x[7]) < 1e-12
    assert abs(o.yaw - math.radians(30.0)) < 1e-12 and abs(o.roll) < 1e-12 and abs(o.down) < 1e-12
    assert np.all(o.motions == 0.0) and o.wave_elevation == 0.0
    assert o.north == pytest.approx(u0 * 200.0 * math.cos(math.radians(30.0)), rel=1e-9)
    assert o.east == pytest.approx(u0 * 200.0 * math.sin(math.radians(30.0)), rel=1e-9)
    assert not sim.warnings


def test_the_seakeeping_models_receive_the_manoeuvring_course_at_every_step(steered):
    sim = _fresh(steered)
    sim.set_waves(RegularWaveSpec(1.0, 10.0, direction_deg=270.0), ramp_s=10.0)
    sim.set_rudder(math.radians(10.0))
    sim.course_log = []
    states = []
    for k in range(1, 601):
        states.append(sim.state.copy())  # the state at the start of the step k
        sim.advance_to(0.1 * k)
    log = sim.course_log
    assert len(log) == len(states) == 600
    for (t, U, b, h), x in zip(log, states):
        sk = seakeeping_inputs(x)
        assert U == sk.U and h == sk.heading_deg and b == pytest.approx(sk.beta0_deg, abs=1e-12)
    for s in sim.wave_models:  # and the models hold the last one
        assert s.model.course_speed == log[-1][1] and math.degrees(s.model.beta0) == pytest.approx(log[-1][2])
    assert max(b for _, _, b, _ in log) > 3.0  # the turn did develop a drift angle


def test_a_starboard_rudder_turns_to_starboard_in_ned_and_enu(steered):
    sim = _fresh(steered)
    sim.set_rudder(math.radians(10.0))
    o = sim.advance_to(120.0)
    assert o.yaw > math.radians(10.0) and o.r > 0 and o.east > 0  # NED: clockwise from north = to starboard
    assert o.drift_angle > 0  # the paper's sign: moving to port at G in a starboard turn (v < 0)
    assert o.roll < 0  # outward heel (to port) of this ship in a steady starboard turn
    enu = sim.enu()
    assert enu.yaw < math.radians(90.0) - math.radians(10.0)  # REP 103: counter-clockwise from east
    assert enu.position[0] == pytest.approx(o.east) and enu.position[1] == pytest.approx(o.north)  # ENU x = east
    assert enu.angular_velocity[2] < 0  # FLU: a starboard turn is a negative yaw rate about z up


def test_rudder_and_shaft_limits_and_bad_commands(steered):
    sim = _fresh(steered)
    sim.set_rudder(math.radians(40.0))  # saturated by the steering gear
    rud = []
    for k in range(1, 101):
        rud.append(sim.advance_to(0.1 * k).rudder_angle)
    rud = np.array(rud)
    lim = sim.manoeuvring.actuators.rudder_max
    assert rud.max() <= lim + 1e-12 and rud.max() == pytest.approx(lim, rel=1e-3)  # the servo approaches it
    assert np.max(np.diff(rud)) / 0.1 <= sim.manoeuvring.actuators.rudder_rate_max * (1 + 1e-9)
    for bad in (float("nan"), float("inf")):
        with pytest.raises(ValueError, match="rudder"):
            sim.set_rudder(bad)
    with pytest.raises(ValueError, match="shaft"):
        sim.set_rpm(-10.0)
    before = sim.command.copy()
    with pytest.raises(ValueError):
        sim.set_rpm(float("nan"))
    assert np.array_equal(sim.command, before)  # a refused command leaves the last good one


def _held_state(sim, U, beta0_deg, heading_deg=0.0):
    x = sim.manoeuvring.straight_run_state(60.0, math.radians(heading_deg))
    x[0] = U
    x[1] = -U * math.radians(beta0_deg)  # beta0 = -v/u
    return x


def _steady_amplitudes(t, series, omega_e, t_from):
    m = t >= t_from
    X = np.column_stack([np.cos(omega_e * t[m]), np.sin(omega_e * t[m]), np.ones(m.sum())])
    coef, *_ = np.linalg.lstsq(X, series[m], rcond=None)
    return float(np.hypot(coef[0], coef[1]))


#: a 200-s switch-on keeps the 300-s course-keeping mode of sway and yaw unexcited (as in the every-DOF test of
#: tests/test_timedomain.py); the steady state is fitted after FIT_FROM seconds
RAMP, DURATION, FIT_FROM = 200.0, 900.0, 500.0


def _held_run(sim, U, beta0_deg, period, duration=DURATION, chi_deg=90.0, ramp=RAMP, hold_after_waves=False):
    x = _held_state(sim, U, beta0_deg)
    if not hold_after_waves:
        sim.hold_mean_course(x)
    sim.set_waves(RegularWaveSpec(1.0, period, direction_deg=(0.0 - chi_deg) % 360.0), ramp_s=ramp)
    if hold_after_waves:            # (a new sea state re-discretises every model at its V0 itself)
        sim.hold_mean_course(x)
    n = int(duration / 0.1)
    t = np.empty(n)
    q = np.empty((n, 5))
    for k in range(n):
        o = sim.advance_to(0.1 * (k + 1))
        t[k], q[k] = o.t, o.motions
    return t, q


@pytest.mark.parametrize("beta0_deg,hold_after_waves", [(-5.0, False), (-0.5, True)])
def test_held_course_at_a_table_speed_is_the_single_speed_model(steered, multi_speed_path, beta0_deg,
                                                                hold_after_waves):
    """A held course at a table speed is that speed's model alone, to rounding: also when the course is held in a
    sea already set at a drift whose V0 differs by less than twice V0_TOLERANCE from the discretisation's (a held
    course is discretised at its own V0, not ahead of it)."""
    sim = _fresh(steered)
    U = float(sim.speeds[1])
    assert 2 * V0_TOLERANCE > U * math.radians(0.5) > V0_TOLERANCE
    t, q = _held_run(sim, U, beta0_deg, 11.6, duration=120.0, ramp=20.0, hold_after_waves=hold_after_waves)
    assert np.allclose(sim.weights, [0.0, 1.0, 0.0])
    for s in sim.wave_models:
        assert s.model._v0_discretised == s.model.V0
    data = load_model_data(multi_speed_path, fn_index=1)
    ref = ShipSimulation(data.tables, data.memory, dt=0.1, fn_index=1, heading_deg=0.0, beta0_deg=beta0_deg)
    ref.set_waves(RegularWaveSpec(1.0, 11.6, direction_deg=270.0), ramp_s=20.0)
    qr = np.array([ref.advance_to(0.1 * (k + 1)).motions for k in range(t.size)])
    assert np.max(np.abs(q - qr)) <= 1e-9 * np.max(np.abs(qr))


@pytest.mark.parametrize("lam", [1.2])
def test_held_course_steady_state_equals_the_frequency_domain_motions(steered, lam):
    """Heave, roll and pitch of the coupled model with the course held (a steady drift beta0 = -5 deg at the table's
    Fn 0.15, regular beam waves from port) against the table's RAO xi1 + tau xi_tau: within 3 % of each DOF's own
    amplitude (sway and yaw differ from the free-ship RAO by the course-keeping springs, docs/theory/timedomain.md)."""
    sim = _fresh(steered)
    U = float(sim.speeds[1])
    tab = sim.tables
    period = 2 * math.pi / tab.omega[int(np.argmin(np.abs(tab.lambda_over_l - lam)))]
    t, q = _held_run(sim, U, -5.0, period)
    g = tab.metadata["ship"]["g"]
    w = 2 * math.pi / period
    k = w**2 / g
    chi = math.radians(90.0)
    V0 = -U * math.radians(-5.0)
    omega_e = w + k * U * math.cos(chi) - k * math.sin(chi) * V0  # the true encounter frequency
    j = int(np.argmin(np.abs(tab.omega - w)))
    assert abs(tab.omega[j] - w) < 1e-3 * w, "the period must lie on the table grid"
    i = int(np.argmin(np.abs(tab.chi_deg - 90.0)))
    xi = tab.motions(-5.0, fn_index=1)[i, j]
    for m, name in ((1, "heave"), (2, "roll"), (3, "pitch")):
        amp = _steady_amplitudes(t, q[:, m], omega_e, FIT_FROM)
        ref = abs(xi[m])
        print(f"T {period} s {name}: coupled {amp:.5g}, frequency domain {ref:.5g}, {100 * (amp / ref - 1):+.2f} %")
        assert amp == pytest.approx(ref, rel=0.03), name


def test_speed_interpolation_error_at_an_intermediate_speed(steered, tmp_path_factory):
    """Between table speeds (Fn 0.12 and 0.15) the coupled model's steady state against a single-speed model whose
    table was built at Fn 0.135: the interpolation error per DOF (printed; bound documented in coupling.md)."""
    mid = build_small_table(tmp_path_factory.mktemp("fn0135") / "s175_fn0135.npz", (FN_MID,))
    data = load_model_data(mid)
    U = float(data.tables.speed[0])
    sim = _fresh(steered)
    t, q = _held_run(sim, U, -5.0, 11.6)
    assert 0.0 < sim.weights[0] < 1.0 and 0.0 < sim.weights[1] < 1.0
    ref = ShipSimulation(data.tables, data.memory, dt=0.1, heading_deg=0.0, beta0_deg=-5.0)
    ref.set_waves(RegularWaveSpec(1.0, 11.6, direction_deg=270.0), ramp_s=RAMP)
    qr = np.array([ref.advance_to(0.1 * (k + 1)).motions for k in range(t.size)])
    g = data.tables.metadata["ship"]["g"]
    w = 2 * math.pi / 11.6
    omega_e = w + (w**2 / g) * (-1.0) * (-U * math.radians(-5.0))
    slope = w**2 / g  # wave slope per metre of amplitude: the scale of the rotations
    judged = 0
    for m, name in enumerate(("sway", "heave", "roll", "pitch", "yaw")):
        a = _steady_amplitudes(t, q[:, m], omega_e, FIT_FROM)
        r = _steady_amplitudes(t, qr[:, m], omega_e, FIT_FROM)
        size = r / (1.0 if m < 2 else slope)
        print(f"Fn {FN_MID} {name}: interpolated {a:.5g}, own table {r:.5g}, {100 * (a / r - 1):+.3f} % "
              f"(size {size:.3f} of the wave amplitude/slope)")
        if size >= 0.02:  # the project's floor for judging a DOF (tests/test_timedomain.py every-DOF test)
            judged += 1
            assert a == pytest.approx(r, rel=0.01), name
    assert judged >= 3


def test_a_speed_outside_the_table_is_clamped_with_one_warning(steered):
    sim = _fresh(steered)
    got = []
    sim.on_warning = got.append
    sim.set_rpm(120.0)  # accelerates beyond the table's highest speed
    for k in range(1, 3001):
        sim.advance_to(0.1 * k)
    sim.on_warning = None
    assert sim.state[0] > sim.speeds[-1]
    assert len(got) == 1 and "outside the table's speeds" in got[0] and sim.warnings == got
    assert np.allclose(sim.weights, [0.0, 0.0, 1.0])


def test_manoeuvre_command_in_calm_water_and_in_waves(multi_speed_path, tmp_path, capsys):
    from hydro.cli import main

    code = main(["manoeuvre", "--turning-circle", "10", "--duration", "400", "--out", str(tmp_path / "tc.csv")])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "tactical_diameter_m" in out and "steady_heel_deg" in out and "advance_m" in out
    code = main(["manoeuvre", "--zigzag", "10/10", "--tables", multi_speed_path, "--waves",
                 "jonswap:hs=3,tp=10,dir=90,n=40", "--duration", "300", "--out", str(tmp_path / "zz.csv"),
                 "--plot", str(tmp_path / "zz.png")])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "first_overshoot_deg" in out and (tmp_path / "zz.png").read_bytes()[:4] == b"\x89PNG"
    header = (tmp_path / "zz.csv").read_text().splitlines()[0].split(",")
    assert "roll_rad" in header and "wave_elevation_m" in header
    rows = np.loadtxt(tmp_path / "zz.csv", delimiter=",", skiprows=1)
    assert np.std(rows[:, header.index("wave_elevation_m")]) > 0.3  # the sea is there
    for argv, needle in ((["manoeuvre", "--zigzag", "20/20", "--out", str(tmp_path / "x.csv")], "rudder limit"),
                         (["manoeuvre", "--out", str(tmp_path / "x.csv")], "--turning-circle"),
                         (["manoeuvre", "--zigzag", "ten", "--out", str(tmp_path / "x.csv")], "--zigzag"),
                         (["manoeuvre", "--turning-circle", "10", "--waves", "jonswap:hs=3,tp=10,dir=90",
                           "--out", str(tmp_path / "x.csv")], "--tables")):
        code = main(argv)
        _, err = capsys.readouterr()
        assert code == 2 and needle in err, (argv, err)


def test_block_run_equals_step_by_step_when_the_block_is_one_step(steered):
    """run() hands the course over once per block; with one-step blocks it is advance_to step by step."""
    def go(block):
        sim = _fresh(steered)
        sim.set_waves(RegularWaveSpec(1.0, 10.0, direction_deg=270.0), ramp_s=10.0)
        sim.set_rudder(math.radians(10.0))
        if block:
            r = sim.run(60.0, block_s=sim.dt)
            return r["manoeuvring_state"], r["motions"]
        outs = [sim.advance_to(sim.dt * (k + 1)) for k in range(600)]
        return np.array([o.manoeuvring_state for o in outs]), np.array([o.motions for o in outs])
    (xa, qa), (xb, qb) = go(False), go(True)
    assert np.allclose(xa, xb, rtol=0, atol=1e-9 * np.abs(xa).max())
    assert np.max(np.abs(qa - qb)) <= 1e-6 * np.abs(qa).max()


def test_a_speed_change_at_constant_heading_moves_the_wave_phases(steered):
    """The course speed is part of every cached step configuration: a straight acceleration (heading and drift
    constant) changes the encounter frequency the seakeeping model sees exactly as a fresh model at that speed."""
    from hydro.timedomain.model import ShipMotionModel

    sim = _fresh(steered)
    base = sim.wave_models[1]
    m = base.model
    ref = ShipMotionModel(m.tables, m.memory, dt=m.dt, fn_index=1)
    wave = base.check_waves(RegularWaveSpec(1.0, 10.0, direction_deg=270.0))
    m.set_sea_state_with_ramp(wave)
    ref.set_sea_state_with_ramp(wave)
    for k in range(200):  # steady steps at the table speed, then at 1.2 times it
        m.advance_to(0.1 * (k + 1), outputs=False)
        ref.advance_to(0.1 * (k + 1), outputs=False)
    m.set_course(0.0, 0.0, 1.2 * m.U)
    ref.set_course(0.0, 0.0, 1.2 * m.U)
    ref._steady = None  # the reference starts its cache afresh
    for k in range(200, 400):
        m.advance_to(0.1 * (k + 1), outputs=False)
        ref.advance_to(0.1 * (k + 1), outputs=False)
    assert np.allclose(m._phase, ref._phase, rtol=0, atol=1e-9)
    assert m.north == pytest.approx(ref.north, rel=1e-12)


def test_imu_specific_force_equals_the_second_difference_of_the_pose_plus_gravity(steered):
    """In a turn in waves: the IMU's specific force (hydro.coupled.SteeredShipSimulation.imu) against the central
    second difference of the published NED position minus gravity, rotated into FLU by the published attitude."""
    from hydro.timedomain.frames import specific_force_flu

    sim = _fresh(steered)
    sim.set_waves(RegularWaveSpec(1.0, 10.0, direction_deg=270.0), ramp_s=10.0)
    sim.set_rudder(math.radians(10.0))
    sim.advance_to(200.0)
    h = 0.01
    sim2 = sim  # steps of h: the difference is taken on a finer grid than dt
    pos, imus, outs = [], [], []
    for k in range(3):
        o = sim2.advance_to(200.0 + (k + 1) * h)
        pos.append((o.north, o.east, o.down))
        outs.append(o)
        imus.append(sim2.imu(o))
    pos = np.array(pos)
    a_fd = (pos[2] - 2 * pos[1] + pos[0]) / h**2
    o = outs[1]
    f_fd = specific_force_flu(o.roll, o.pitch, o.yaw, a_fd, 9.81)
    f = np.array(imus[1].linear_acceleration)
    g_free = f - specific_force_flu(o.roll, o.pitch, o.yaw, (0.0, 0.0, 0.0), 9.81)  # the acceleration part
    size = np.linalg.norm(g_free)
    print(f"specific force {f}, from the pose {f_fd}, acceleration part {size:.4f} m/s^2")
    assert size > 0.05  # a turn in waves: the accelerations are there
    # 3 %: the terms left out (psi_ddot eta2, the cos(phi) of the manoeuvring kinematics) measured 1.5 %
    assert np.max(np.abs(f - f_fd)) <= 0.03 * size


def test_the_speeds_stepped_together_equal_each_model_stepping_by_itself(multi_speed_path):
    """hydro.timedomain.stack: one step of all table speeds at once is each model's own step (to rounding), through
    a hard turn in a short-crested sea (heading through several cells of the table's chi grid, the drift and the
    speed changing, the lateral-current correction re-discretised), the sea's ramp, a cross-fade to another sea
    (each model by itself until it ends), a rudder reversal and communication steps that are not whole steps."""
    from hydro.timedomain.simulation import IrregularSeaSpec

    sims = [SteeredShipSimulation.from_file(multi_speed_path, dt=0.1) for _ in range(2)]
    sims[1]._stack.step = lambda t_new=None, h=None: False    # the reference: every model by itself
    sims[1]._fuse = False
    for sim in sims:
        sim.set_waves(IrregularSeaSpec(hs=3.0, tp=10.0, direction_deg=250.0, n_frequencies=24, n_directions=5,
                                       spreading_s=2.0, seed=3), ramp_s=5.0)
        sim.set_rudder(math.radians(35.0))
    rows = [[], []]
    # steps of dt = 0.1 s, then 0.03-s targets (partial steps of 0.03 and 0.01 s: their own step matrices)
    times = np.concatenate([0.1 * np.arange(1, 1001), 100.0 + 0.03 * np.arange(1, 401)])
    for k, t in enumerate(times, start=1):
        for sim, r in zip(sims, rows):
            if k == 700:
                sim.set_rudder(math.radians(-35.0))
            if k == 400:                                          # a cross-fade to another sea (models by themselves)
                sim.set_waves(IrregularSeaSpec(hs=2.0, tp=8.0, direction_deg=200.0, n_frequencies=20, seed=4),
                              ramp_s=5.0)
            o = sim.advance_to(float(t))
            r.append([o.north, o.east, o.down, o.roll, o.pitch, o.yaw, o.v, o.w, o.p, o.q, o.r, o.wave_elevation,
                      *sim.imu().linear_acceleration])
    a, b = np.array(rows[0]), np.array(rows[1])
    turned = np.degrees(np.abs(b[:, 5] - b[0, 5]).max())
    assert turned > 20.0, turned          # more than a 15-deg cell of the chi grid: every component changed cell
    wave = b[:, [2, 3, 4, 7, 8, 9, 11, 14]]                         # heave, roll, pitch, w, p, q, elevation, f_z
    assert np.abs(wave).max(axis=0).min() > 0.0
    scale = np.abs(b).max(axis=0)
    assert np.all(np.abs(a - b).max(axis=0) <= 1e-9 * scale), np.abs(a - b).max(axis=0) / scale


@pytest.mark.skipif(not COMPILED, reason="the fused step is taken with compiled kernels only (HYDRO_JIT=0 is set)")
def test_the_fused_step_equals_the_parts_and_hands_the_models_back(multi_speed_path):
    """SteeredShipSimulation._fused_step (one kernel call per step, the models' state kept by the stack between
    steps) against the parts of a step one after the other (_apply_course, _step_manoeuvring, ModelStack.step):
    a hard turn in a short-crested sea with its ramp (the drift and the speed changing, the lateral-current
    correction re-discretised, components changing chi cells), the models taken in between (wave_models, imu: the
    kept state written back), a rudder reversal and a speed below the table's (its warning). Every output to 1e-9
    of its own size, the models' states, phases, times, positions and mean courses to rounding."""
    from hydro.timedomain.simulation import IrregularSeaSpec

    sims = [SteeredShipSimulation.from_file(multi_speed_path, dt=0.1) for _ in range(2)]
    sims[1]._fuse = False                                        # the reference
    calls = {"fused": 0}
    fused = sims[0]._fused_step

    def counted(t_next):
        o = fused(t_next)
        calls["fused"] += o is not None
        return o

    sims[0]._fused_step = counted
    for sim in sims:
        sim.course_log = []
        sim.set_waves(IrregularSeaSpec(hs=3.0, tp=10.0, direction_deg=250.0, n_frequencies=24, n_directions=5,
                                       spreading_s=2.0, seed=3), ramp_s=5.0)
        sim.set_rudder(math.radians(35.0))
    rows = [[], []]
    n_steps = 1500
    for k in range(1, n_steps + 1):
        for sim, r in zip(sims, rows):
            if k == 700:
                sim.set_rudder(math.radians(-35.0))
            if k == 200:
                sim.set_rpm(0.2 * sim.command[1])                # slows down below the table's lowest speed
            o = sim.advance_to(0.1 * k)
            r.append([o.north, o.east, o.down, o.roll, o.pitch, o.yaw, o.u, o.v, o.w, o.p, o.q, o.r,
                      o.wave_elevation, o.speed, o.drift_angle, *o.motions, *o.manoeuvring_state])
            if k in (300, 900):                                  # the models taken: their state written back
                assert np.array_equal(sim.weights, sim.weights)
        if k in (300, 900):
            a, b = (s.wave_models for s in sims)
            for ma, mb in zip((s.model for s in a), (s.model for s in b)):
                assert np.allclose(ma.state, mb.state, rtol=0, atol=1e-9 * np.abs(mb.state).max())
                assert np.allclose(ma._F_prev, mb._F_prev, rtol=0, atol=1e-9 * np.abs(mb._F_prev).max())
                assert np.allclose(ma._phase, mb._phase, rtol=0, atol=1e-9)
                assert ma.t == mb.t and ma.north == pytest.approx(mb.north, rel=1e-12)
                assert ma.east == pytest.approx(mb.east, rel=1e-12, abs=1e-9)
                assert ma.heading == pytest.approx(mb.heading, rel=1e-12)
                assert ma.drift.beta0_deg == pytest.approx(mb.drift.beta0_deg, rel=1e-9)
                assert ma.course_speed == pytest.approx(mb.course_speed, rel=1e-12)
                assert ma._v0_discretised == pytest.approx(mb._v0_discretised, rel=1e-9)
        if k in (600, 601):
            fa, fb = (np.array(s.imu().linear_acceleration) for s in sims)
            assert np.allclose(fa, fb, rtol=0, atol=1e-9 * np.abs(fb).max())
            assert sims[0]._stack._live is not None               # the IMU read the kept state, not the models
            sims[0]._stack.sync()
            assert np.array_equal(np.array(sims[0].imu().linear_acceleration), fa)   # the same after writing it back
    assert calls["fused"] == n_steps
    a, b = np.array(rows[0]), np.array(rows[1])
    assert np.degrees(np.abs(b[:, 5] - b[0, 5]).max()) > 20.0               # across cells of the chi grid
    scale = np.maximum(np.abs(b).max(axis=0), 1e-300)
    assert np.all(np.abs(a - b).max(axis=0) <= 1e-9 * scale), (np.abs(a - b).max(axis=0) / scale)
    print(f"speed {b[:, 13].min():.2f}-{b[:, 13].max():.2f} m/s, table {sims[0].speeds}; {sims[0].warnings}")
    assert sims[0].warnings == sims[1].warnings and any("outside the table's speeds" in w for w in sims[0].warnings)
    la, lb = (np.array(s.course_log) for s in sims)
    assert la.shape == lb.shape == (n_steps, 4) and np.allclose(la, lb, rtol=1e-12, atol=1e-12)


def test_the_steered_step_kernel_changes_nothing_when_it_cannot_step(steered):
    """_steered_step's refusals (codes 1-3: a model to re-discretise first, a component outside its chi cell, a
    state that has no course) leave the states, the phases and the manoeuvring state as they were; its step equals
    its interpreted source."""
    from hydro.compiled import interpreted
    from hydro.coupled import _steered_step
    from hydro.timedomain.simulation import RegularWaveSpec

    sim = _fresh(steered)
    sim.set_waves(RegularWaveSpec(1.0, 10.0, direction_deg=270.0), ramp_s=0.0)
    sim.set_rudder(math.radians(20.0))
    sim.advance_to(60.0)                                         # turning and drifting
    W, X, v0, g, wave, Xn0, phase0, z0 = sim._stack.kernel_inputs(sim.t + sim.dt)
    n = W.shape[1]
    assert Xn0 is not X and phase0 is not wave[0] and z0 is not wave[1]
    assert Xn0.shape == X.shape and phase0.shape == wave[0].shape and z0.shape == wave[1].shape == (2, wave[0].size)
    assert np.allclose(wave[1], [np.cos(wave[0]), np.sin(wave[0])], rtol=0, atol=1e-12)   # the phasors e^{i theta}
    cmd, km = sim._cmd, sim._kman

    def call(x=None, v0_=None, tol=math.inf, wave_=None, fn=_steered_step):
        out = np.full(44, -7.0)
        Xc, Xn, phase, z = X.copy(), np.full(X.shape, -7.0), np.full(phase0.shape, -7.0), np.full(z0.shape, -7.0)
        r = fn(sim.state if x is None else x, cmd[0], cmd[1], km, sim.dt, sim.speeds, sim._max_drift_deg,
               v0 if v0_ is None else v0_, tol, g, W, Xc, *(wave if wave_ is None else wave_), out, Xn, phase, z)
        return r, Xc, out, Xn, phase, z

    (code, j), Xc, out, Xn, phase, z = call()
    assert code == 0 and np.array_equal(Xc[:, :n + 5], X[:, :n + 5])
    assert np.allclose(z, [np.cos(phase), np.sin(phase)], rtol=0, atol=1e-12)   # the phasors turned with the phases
    (code_i, _), _, out_i, Xn_i, phase_i, z_i = call(fn=interpreted(_steered_step))
    assert code_i == 0 and np.allclose(out, out_i, rtol=1e-12, atol=1e-12 * np.abs(out_i).max())
    assert np.allclose(Xn[:, :n + 5], Xn_i[:, :n + 5], rtol=0, atol=1e-12 * np.abs(Xn_i[:, :n + 5]).max())
    assert np.allclose(phase, phase_i, rtol=1e-14, atol=0) and not np.array_equal(phase, wave[0])
    assert np.allclose(z, z_i, rtol=0, atol=1e-14)
    bad = sim.state.copy()
    bad[0] = -1.0
    refusals = [call(x=bad), call(v0_=v0 + 1.0, tol=0.5), call(wave_=wave[:8] + (wave[8] + 5.0,) + wave[9:])]
    for ((code, j), Xc, out, Xn, phase, z), expected in zip(refusals, (3, 1, 2)):
        assert code == expected and np.all(phase == -7.0) and np.all(z == -7.0)
        assert np.array_equal(Xc[:, :n + 5], X[:, :n + 5]) and np.all(out[:33] == -7.0)
    assert refusals[1][0][1] == 0                                # the first model to re-discretise


def test_a_block_of_steps_together_equals_the_steps_one_by_one(multi_speed_path):
    """ModelStack.run(m): m steps of every table speed with the course held, the forces of the whole block from one
    product, equal (to rounding) to m calls of ModelStack.step: inside the sea's ramp (gains changing over the
    block), across its end, and later in a turn (drift, heading and speed off the table's nodes), in a
    short-crested sea."""
    from hydro.timedomain.simulation import IrregularSeaSpec

    sims = [SteeredShipSimulation.from_file(multi_speed_path, dt=0.1) for _ in range(2)]
    for sim in sims:
        sim.set_waves(IrregularSeaSpec(hs=3.0, tp=10.0, direction_deg=250.0, n_frequencies=24, n_directions=5,
                                       spreading_s=2.0, seed=3), ramp_s=5.0)
        sim.set_rudder(math.radians(20.0))
    a, b = (s._stack for s in sims)
    for phase, blocks in (("ramp", (30, 1, 45)), ("turn", (20, 37))):
        if phase == "turn":
            for sim in sims:
                sim.advance_to(60.0)        # turning, drifting, slowing down: a new course
        for sim in sims:
            sim._apply_course()
        assert abs(sims[0].wave_models[0].model.drift.beta0_deg) > 0.5 or phase == "ramp"
        for block in blocks:
            t, qs, eta = a.run(block)
            ref = []
            for _ in range(block):
                assert b.step()
                ref.append((b.models[0].t, np.stack([m.state[:10] for m in b.models]), b.wave_elevation()))
            assert np.allclose(t, [r[0] for r in ref], rtol=0, atol=1e-9)
            q_ref = np.array([r[1] for r in ref])
            assert np.all(np.abs(qs - q_ref) <= 1e-9 * np.abs(q_ref).max(axis=(0, 1))), phase
            e_ref = np.array([r[2] for r in ref])
            assert np.abs(e_ref).max() > 0.0 and np.allclose(eta, e_ref, rtol=0, atol=1e-9 * np.abs(e_ref).max())
        for ma, mb in zip(a.models, b.models):
            assert np.allclose(ma.state, mb.state, rtol=0, atol=1e-9 * np.abs(mb.state).max())
            assert np.allclose(ma._phase, mb._phase, rtol=0, atol=1e-9)
            assert ma.north == pytest.approx(mb.north, rel=1e-12) and ma.east == pytest.approx(mb.east, abs=1e-6)
            assert ma.t == pytest.approx(mb.t, abs=1e-9)


def test_the_speeds_memory_fits_in_threads_equal_the_fits_one_by_one(multi_speed_path):
    """load_model_data_all: the fits of the table's speeds computed in two threads (one BLAS thread) are the fits
    of load_model_data one by one (the same code on the same table: equal to rounding)."""
    from hydro.timedomain import simulation as S

    here = [S.load_model_data(multi_speed_path, fn_index=k).memory for k in range(3)]
    saved = dict(S._CACHE)
    try:
        S._CACHE.clear()
        there = [d.memory for d in S.load_model_data_all(multi_speed_path, workers=2)]
    finally:
        S._CACHE.clear()
        S._CACHE.update(saved)
    for a, b in zip(here, there):
        assert a is not b and a.n_states == b.n_states > 0
        for name in ("A_inf", "B_inf", "C_speed", "Ar", "Br", "Cr"):
            x, y = getattr(a, name), getattr(b, name)
            assert np.allclose(x, y, rtol=1e-12, atol=1e-12 * np.abs(x).max()), name
