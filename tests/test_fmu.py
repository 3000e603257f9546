"""The ShipMotions FMU (fmu/): FMI validity, equality with the native ShipSimulation through fmpy, communication
step sizes, independent instances, fmi2Reset, refused inputs, the FMI 2.0 calling sequence, the declared limits, the
Open Simulation Platform (libcosim from a clean environment, OspModelDescription), the builder and `hydro fmu build`;
steering_mode 1 (steered by rudder and propeller: hydro.coupled.SteeredShipSimulation) at the end.

The FMU is built once per session from a small S-175 table; all FMU instances of the session load it from one
extracted folder and share one fluid-memory fit (fmu/ship_motions.py caches it per table content). The steered
tests add a second FMU from a small three-speed table (Fn 0.12, 0.15, 0.18), also built once per session."""

import json
import math
import os
import shutil
import subprocess
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
pytest.importorskip("pythonfmu")

from fmpy import extract, read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,  # noqa: E402
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Discard, fmi2Error, fmi2Warning)

from hydro.coupled import SteeredShipSimulation  # noqa: E402
from hydro.timedomain.simulation import IrregularSeaSpec, RegularWaveSpec, ShipSimulation  # noqa: E402
from hydro.tables.table import TableError  # noqa: E402

OUTPUTS = ["north", "east", "down", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r", "wave_elevation"]
STEERED_OUTPUTS = ["rudder_angle", "shaft_speed", "speed", "drift_angle_actual"]   # steering_mode 1 (and 0)
REAL_INPUTS = ["drift_angle", "heading", "wave_amplitude", "wave_period", "wave_direction", "wave_hs", "wave_tp",
               "wave_spreading", "wave_gamma"]
RAMP = 30.0  # the FMU's default wave_ramp_time


@pytest.fixture(scope="session")
def table_path(small_table_path):
    return small_table_path


@pytest.fixture(scope="session")
def fmu_dir(fmu_path, tmp_path_factory):
    return extract(fmu_path, unzipdir=str(tmp_path_factory.mktemp("fmu_x")))


@pytest.fixture(scope="session")
def md(fmu_path):
    return read_model_description(fmu_path)


# ---------------------------------------------------------------------------------------------------- helpers
class Host:
    """One FMU instance driven through fmpy's FMU2Slave, with a logger that records (status, category, message)."""

    def __init__(self, md, fmu_dir, name):
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.type = {v.name: v.type for v in md.modelVariables}
        self.messages = []
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(self._log)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
        self._callbacks = cb  # keep the C callbacks alive
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=fmu_dir, modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate(callbacks=cb, loggingOn=True)
        self.t = 0.0

    def _log(self, env, instance, status, category, message):
        self.messages.append((status, (category or b"").decode(), (message or b"").decode()))

    def set(self, **values):
        for k, v in values.items():
            if self.type[k] == "Integer":
                self.fmu.setInteger([self.vr[k]], [int(v)])
            else:
                self.fmu.setReal([self.vr[k]], [float(v)])

    def init(self, parameters=None, inputs=None):
        self.fmu.setupExperiment(startTime=0.0)
        self.set(**(parameters or {}))
        self.fmu.enterInitializationMode()
        self.set(**(inputs or {}))
        self.fmu.exitInitializationMode()
        self.t = 0.0

    def step(self, h):
        self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
        self.t += h

    def outputs(self, names=OUTPUTS):
        return np.array(self.fmu.getReal([self.vr[n] for n in names]))

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def native(table_path, heading0=0.0, north0=0.0, east0=0.0, dt=0.05):
    return ShipSimulation.from_file(table_path, dt=dt, heading_deg=math.degrees(heading0), north=north0, east=east0)


def spec_of(mode, amp=1.0, period=10.0, direction=0.0, hs=3.0, tp=10.0, s=0.0, gamma=3.3, n=200, seed=1):
    """The wave spec the FMU's inputs describe (written out here independently of fmu/ship_motions.py)."""
    mode = int(mode)
    if mode == 0:
        return None
    if mode == 1:
        return RegularWaveSpec(amplitude=amp, period=period, direction_deg=math.degrees(direction))
    return IrregularSeaSpec(hs=hs, tp=tp, direction_deg=math.degrees(direction),
                            spectrum="jonswap" if mode == 2 else "pm", gamma=gamma, spreading_s=s,
                            n_frequencies=n, n_directions=15, seed=seed)


def out_row(sim):
    o = sim.outputs()
    return np.array([getattr(o, n) for n in OUTPUTS])


def rel_diff(a, b):
    """max |a - b| / max |b| per output column (the norm of the equality checks), and its largest value."""
    scale = np.maximum(np.abs(b).max(axis=0), 1e-12)
    per = np.abs(a - b).max(axis=0) / scale
    return per, float(per.max())


def input_signal(rows):
    """An fmpy input signal: rows of (t, drift_angle, heading, wave_mode, wave_hs, wave_tp, wave_direction);
    a repeated time stamp makes a step (fmpy interpolates Real inputs linearly between rows, and holds the
    discrete ones - the wave inputs are declared discrete)."""
    dtype = [("time", np.float64), ("drift_angle", np.float64), ("heading", np.float64), ("wave_mode", np.int32),
             ("wave_hs", np.float64), ("wave_tp", np.float64), ("wave_direction", np.float64)]
    return np.array([tuple(r) for r in rows], dtype=dtype)


D = math.radians
# 600 s: drift step -5 -> -2 deg at 150 s, heading step 0 -> 30 deg at 250 s, JONSWAP (Hs 3, Tp 10, from 270 deg)
# -> Pierson-Moskowitz (Hs 1.5, Tp 9, from 300 deg) at 350 s (cross-fade), heading ramp 30 -> 45 deg over 450-500 s
SCENARIO = input_signal([
    (0.0, D(-5), 0.0, 2, 3.0, 10.0, D(270)),
    (150.0, D(-5), 0.0, 2, 3.0, 10.0, D(270)),
    (150.0, D(-2), 0.0, 2, 3.0, 10.0, D(270)),
    (250.0, D(-2), 0.0, 2, 3.0, 10.0, D(270)),
    (250.0, D(-2), D(30), 2, 3.0, 10.0, D(270)),
    (350.0, D(-2), D(30), 2, 3.0, 10.0, D(270)),
    (350.0, D(-2), D(30), 3, 1.5, 9.0, D(300)),
    (450.0, D(-2), D(30), 3, 1.5, 9.0, D(300)),
    (500.0, D(-2), D(45), 3, 1.5, 9.0, D(300)),
    (600.0, D(-2), D(45), 3, 1.5, 9.0, D(300)),
])
RECORDED = OUTPUTS + ["drift_angle", "heading", "wave_mode", "wave_hs", "wave_tp", "wave_direction"]


def replay_native(table_path, res):
    """The native model fed the inputs the FMU received: row k of an fmpy result holds the outputs at t_k and the
    inputs that were set for the step (t_(k-1), t_k] (fmpy samples after the step; row 0: the inputs at
    initialisation). Returns the native outputs at the same time stamps."""
    sim = native(table_path)
    rows = np.zeros((len(res), len(OUTPUTS)))
    applied = []  # the wave spec in force (empty: none applied yet - calm, no ramp started)

    def apply(r):
        sim.set_heading(math.degrees(r["heading"]))
        drift = math.degrees(r["drift_angle"])
        if abs(drift - sim.model.beta0 * 180 / math.pi) > 1e-9:  # fmpy's interpolation jitters a constant by 1 ulp:
            sim.set_drift(drift)                                  # the FMU's dead band (each change re-discretises)
        spec = spec_of(r["wave_mode"], direction=r["wave_direction"], hs=r["wave_hs"], tp=r["wave_tp"])
        if (applied[0] if applied else None) != spec:
            sim.set_waves(spec, ramp_s=RAMP)
        applied[:] = [spec]

    apply(res[0])
    rows[0] = out_row(sim)
    for k in range(1, len(res)):
        apply(res[k])
        sim.advance_to(float(res["time"][k]))
        rows[k] = out_row(sim)
    return rows


def result_matrix(res):
    return np.column_stack([res[n] for n in OUTPUTS])


# ---------------------------------------------------------------------------------------------------- tests
def test_fmu_validates_and_declares_units(fmu_path, md):
    from fmpy.validation import validate_fmu

    assert validate_fmu(fmu_path) == []
    units = {v.name: v.unit for v in md.modelVariables}
    assert units["roll"] == units["yaw"] == units["drift_angle"] == units["heading"] == "rad"
    assert units["north"] == units["down"] == units["wave_hs"] == "m"
    assert units["u"] == "m/s" and units["p"] == "rad/s" and units["dt"] == "s"
    causality = {v.name: v.causality for v in md.modelVariables}
    assert [n for n in causality if causality[n] == "output"] == OUTPUTS + STEERED_OUTPUTS
    assert md.coSimulation.canHandleVariableCommunicationStepSize
    xml = ET.fromstring(zipfile.ZipFile(fmu_path).read("modelDescription.xml"))
    rad = [u for u in xml.iter("Unit") if u.get("name") == "rad"][0]
    assert float(rad.find("DisplayUnit").get("factor")) == pytest.approx(180 / math.pi)
    with zipfile.ZipFile(fmu_path) as z:
        assert {"resources/ship_motions.py", "resources/ship_tables.npz"} <= set(z.namelist())


def test_simulate_fmu_equals_native_model_with_changing_inputs(table_path, fmu_dir):
    """600 s through fmpy.simulate_fmu (steps in drift and heading, a heading ramp, a sea-state change) against the
    native ShipSimulation fed the same inputs at the same communication points."""
    res = simulate_fmu(fmu_dir, stop_time=600.0, output_interval=0.05, input=SCENARIO, output=RECORDED)
    t = res["time"]
    assert len(t) == 12001 and np.allclose(np.diff(t), 0.05, atol=1e-9)
    fmu_out = result_matrix(res)
    ref = replay_native(table_path, res)
    per, worst = rel_diff(fmu_out, ref)
    assert worst <= 1e-9, dict(zip(OUTPUTS, per))
    # the inputs did reach the model: drift (v), heading (yaw), sea state (wave elevation)
    i = lambda tt: int(round(tt / 0.05))  # noqa: E731
    U = res["u"][0]
    assert res["v"][i(100):i(150)].mean() == pytest.approx(U * D(5), rel=0.05)
    assert res["v"][i(200):i(250)].mean() == pytest.approx(U * D(2), rel=0.05)
    assert res["yaw"][i(300):i(350)].mean() == pytest.approx(D(30), abs=D(3))  # + mean wave-induced yaw
    assert res["yaw"][i(550):].mean() == pytest.approx(D(45), abs=D(3))
    assert res["wave_elevation"][i(100):i(350)].std() > 1.4 * res["wave_elevation"][i(450):].std()


@pytest.fixture(scope="session")
def comm_step_runs(fmu_dir):
    sig = input_signal([(0.0, D(-5), 0.0, 2, 3.0, 10.0, D(270)), (100.0, D(-5), 0.0, 2, 3.0, 10.0, D(270)),
                        (100.0, D(-3), D(10), 2, 3.0, 10.0, D(270)), (200.0, D(-3), D(10), 2, 3.0, 10.0, D(270))])
    return {h: simulate_fmu(fmu_dir, stop_time=200.0, output_interval=h, input=sig, output=OUTPUTS)
            for h in (0.01, 0.05, 0.2)}


def test_communication_step_sizes_agree(comm_step_runs):
    """Communication steps 0.2, 0.05 and 0.01 s with the internal dt = 0.05 s, compared every 0.2 s.

    0.2 s = 4 whole internal steps: the same arithmetic as 0.05 s (measured 1e-14). 0.01 s: every communication
    step is one exact first-order-hold step of 0.01 s, i.e. the excitation is interpolated linearly over 0.01 s
    instead of 0.05 s - the integrator's only approximation, O((omega_e h)^2 / 12) relative: measured 1.3e-4 over
    the first 100 s (constant inputs). The drift/heading step at 100 s changes the excitation discontinuously; a
    step of the inputs acts over the first communication step (the force is linear over each step), so 0.01 and
    0.05 s differ by O(h) there, mostly in the slow yaw/sway modes (course-keeping period 300 s): 4.2e-3 of the
    largest |r|, 2.6e-3 of |yaw| over the whole run."""
    at = {}
    for h, res in comm_step_runs.items():
        k = np.round(res["time"] / 0.2).astype(int)
        on_grid = np.abs(res["time"] - 0.2 * k) < 1e-9
        at[h] = result_matrix(res)[on_grid]
        assert len(at[h]) == 1001
    _, d_02 = rel_diff(at[0.2], at[0.05])
    _, d_smooth = rel_diff(at[0.01][:500], at[0.05][:500])   # t < 100 s: constant inputs
    per, d_all = rel_diff(at[0.01], at[0.05])
    print(f"comm step 0.2 vs 0.05: {d_02:.2e}; 0.01 vs 0.05: {d_smooth:.2e} (t < 100 s), {d_all:.2e} (whole run, "
          f"{dict(zip(OUTPUTS, per.round(6)))})")
    assert d_02 <= 1e-9
    assert d_smooth <= 5e-4
    assert d_all <= 1e-2
    # the position (1.2 km of track in 200 s) agrees to 2 cm (measured 1.8 cm: the slow sway after the step)
    assert np.abs(at[0.01][:, :2] - at[0.05][:, :2]).max() < 0.05


def test_two_instances_are_independent_and_reset_restores_the_initial_state(table_path, md, fmu_dir):
    pa = dict(heading0=D(20), north0=10.0, east0=-5.0)
    ia = dict(heading=D(20), drift_angle=D(-5), wave_mode=1, wave_amplitude=1.5, wave_period=11.0,
              wave_direction=D(290))
    pb = dict(dt=0.1, seed=7, n_frequencies=80, wave_ramp_time=10.0)
    ib = dict(drift_angle=D(3), wave_mode=2, wave_hs=2.0, wave_tp=9.0, wave_direction=D(45), wave_spreading=4.0)
    a, b = Host(md, fmu_dir, "a"), Host(md, fmu_dir, "b")
    try:
        a.init(pa, ia)
        b.init(pb, ib)
        ra, rb = [a.outputs()], [b.outputs()]
        for k in range(600):  # interleaved, different communication steps: a 0.05 s, b 0.1 s every other step
            a.step(0.05)
            ra.append(a.outputs())
            if k % 2 == 1:
                b.step(0.1)
                rb.append(b.outputs())
        ra, rb = np.array(ra), np.array(rb)

        sa = native(table_path, heading0=D(20), north0=10.0, east0=-5.0)
        sa.set_heading(20.0)
        sa.set_drift(-5.0)
        sa.set_waves(RegularWaveSpec(1.5, 11.0, 290.0), ramp_s=RAMP)
        na = [out_row(sa)]
        for k in range(1, 601):
            sa.advance_to(0.05 * k)
            na.append(out_row(sa))
        sb = native(table_path, dt=0.1)
        sb.set_drift(3.0)
        sb.set_waves(IrregularSeaSpec(hs=2.0, tp=9.0, direction_deg=45.0, spreading_s=4.0, n_frequencies=80, seed=7),
                     ramp_s=10.0)
        nb = [out_row(sb)]
        for k in range(1, 301):
            sb.advance_to(0.1 * k)
            nb.append(out_row(sb))
        assert rel_diff(ra, np.array(na))[1] <= 1e-9
        assert rel_diff(rb, np.array(nb))[1] <= 1e-9
        assert np.abs(ra[-1] - rb[-1]).max() > 1.0  # they really are different runs

        # fmi2Reset: back to the state after fmi2Instantiate (pythonfmu re-creates the slave), then the same run
        a.fmu.reset()
        assert np.allclose(a.outputs()[:2], 0.0)  # default parameters again: north0 = east0 = 0
        a.init(pa, ia)
        rerun = [a.outputs()]
        for _ in range(600):
            a.step(0.05)
            rerun.append(a.outputs())
        assert np.array_equal(np.array(rerun), ra)
        # b was not disturbed by a's reset
        b.step(0.1)
        sb.advance_to(30.1)
        assert rel_diff(b.outputs()[None], out_row(sb)[None])[1] <= 1e-9
    finally:
        a.close()
        b.close()


@pytest.mark.parametrize("bad,words", [
    (dict(drift_angle=float("nan")), ["drift_angle", "finite"]),
    (dict(drift_angle=D(25)), ["drift_angle", "outside -10 .. 10 deg"]),
    (dict(heading=float("inf")), ["heading", "finite"]),
    (dict(wave_mode=1, wave_period=30.0), ["wave_period", "outside the table's range"]),
    (dict(wave_tp=2.0), ["wave_tp", "outside the table's range"]),
    (dict(wave_spreading=-1.0), ["wave_spreading", "outside its range"]),
    (dict(wave_hs=float("nan")), ["wave_hs", "finite"]),
    (dict(wave_mode=7), ["wave_mode", "must be one of"]),
    (dict(wave_gamma=0.5), ["gamma"]),
])
def test_bad_inputs_are_refused_with_a_logged_error_and_the_state_is_kept(table_path, md, fmu_dir, bad, words):
    good = dict(drift_angle=D(-5), heading=0.0, wave_mode=2, wave_hs=3.0, wave_tp=10.0, wave_direction=D(270))
    h = Host(md, fmu_dir, "bad")
    try:
        h.init({}, good)
        for _ in range(20):
            h.step(0.05)
        before = h.outputs()
        h.set(**bad)
        with pytest.raises(FMICallException) as exc:
            h.step(0.05)
        assert exc.value.status == fmi2Discard
        errors = [m for s, c, m in h.messages if s == fmi2Error]
        assert errors and all(w in errors[-1] for w in words), h.messages
        assert "state unchanged" in errors[-1]
        assert np.array_equal(h.outputs(), before)  # Host.step did not advance h.t: the step was refused
        # the host survives and the instance goes on from the last good state once the input is corrected
        restore = dict(good, wave_period=10.0, wave_gamma=3.3, wave_spreading=0.0)
        h.set(**{k: restore[k] for k in bad})
        for _ in range(20):
            h.step(0.05)
        sim = native(table_path)
        sim.set_heading(0.0)
        sim.set_drift(-5.0)
        sim.set_waves(spec_of(2, direction=D(270)), ramp_s=RAMP)
        sim.advance_to(h.t)
        assert rel_diff(h.outputs()[None], out_row(sim)[None])[1] <= 1e-9
    finally:
        h.close()


def test_simulate_fmu_ends_at_the_last_good_step_on_a_bad_input(fmu_dir):
    """fmpy.simulate_fmu treats the refused step as the end of the run (pythonfmu reports fmi2Terminated after a
    discarded step); the reason reaches the host's logger when logging is on (pythonfmu 0.7 forwards messages only
    then: loggingOn at fmi2Instantiate, fmpy's debug_logging)."""
    messages = []
    sig = np.array([(0.0, 0.0), (10.0, 0.0), (10.0, float("nan")), (20.0, float("nan"))],
                   dtype=[("time", np.float64), ("drift_angle", np.float64)])
    res = simulate_fmu(fmu_dir, stop_time=20.0, output_interval=0.05, input=sig, debug_logging=True,
                       logger=lambda env, name, status, cat, msg: messages.append((status, msg.decode())))
    assert res["time"][-1] == pytest.approx(10.0) and np.isfinite(result_matrix(res)).all()
    assert any(s == fmi2Error and "drift_angle = nan must be finite" in m for s, m in messages), messages


def test_wrong_communication_point_bad_call_and_bad_parameter_are_refused(md, fmu_dir):
    h = Host(md, fmu_dir, "badtime")
    try:
        h.init()
        h.step(0.05)
        # a host error: setReal on an Integer variable and getReal of an unknown value reference (pythonfmu alone
        # would answer fmi2Fatal and drop the instance): logged, the next step refused once, the instance lives on
        h.fmu.setReal([h.vr["wave_mode"]], [2.0])
        assert np.isnan(h.fmu.getReal([10_000])[0])
        with pytest.raises(FMICallException) as exc:
            h.step(0.05)
        assert exc.value.status == fmi2Discard and "failed call" in h.messages[-1][2]
        assert "fmi2GetReal" in h.messages[-1][2]
        h.step(0.05)
        with pytest.raises(FMICallException) as exc:
            h.fmu.doStep(currentCommunicationPoint=1.0, communicationStepSize=0.05)
        assert exc.value.status == fmi2Discard
        assert "does not match the model time" in h.messages[-1][2]
        h.step(0.05)  # the right point still works
    finally:
        h.close()
    h = Host(md, fmu_dir, "baddt")
    try:
        h.init(dict(dt=0.0))
        assert any(s == fmi2Error and "time step dt" in m for s, c, m in h.messages), h.messages
        with pytest.raises(FMICallException) as exc:
            h.step(0.05)
        assert exc.value.status == fmi2Discard
    finally:
        h.close()


def test_heading_input_follows_heading0_until_set(table_path, md, fmu_dir):
    h = Host(md, fmu_dir, "heading0")
    try:
        h.init(dict(heading0=D(90), north0=5.0), dict(drift_angle=D(-5)))
        o0 = h.outputs()
        assert o0[OUTPUTS.index("yaw")] == pytest.approx(D(90)) and o0[0] == pytest.approx(5.0)
        for _ in range(100):
            h.step(0.05)
        o = h.outputs()
        U = o[OUTPUTS.index("u")]
        # heading east, drifting to starboard (south) at V0 = U sin 5 deg
        assert o[OUTPUTS.index("east")] == pytest.approx(5.0 * U, rel=1e-6)
        assert o[0] == pytest.approx(5.0 - 5.0 * U * D(5), rel=1e-6)
        h.set(heading=0.0)  # now the input rules
        h.step(0.05)
        assert h.outputs()[OUTPUTS.index("yaw")] == pytest.approx(0.0, abs=1e-9)
    finally:
        h.close()


def test_build_refuses_bad_tables_without_leaving_a_file(tmp_path):
    from fmu.build import build_fmu

    with pytest.raises(TableError, match="does not exist"):
        build_fmu(str(tmp_path / "missing.npz"), str(tmp_path / "x.fmu"))
    bad = tmp_path / "bad.npz"
    bad.write_text("not a table")
    with pytest.raises(TableError):
        build_fmu(str(bad), str(tmp_path / "x.fmu"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.npz"]


def test_cli_fmu_build(table_path, tmp_path, capsys):
    from hydro.cli import main

    assert main(["fmu", "build", "--tables", str(tmp_path / "missing.npz"), "--out", str(tmp_path / "S.fmu")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hydro: error:") and "missing.npz" in err
    assert main(["fmu", "build", "--tables", table_path, "--out", str(tmp_path / "nodir" / "S.fmu")]) == 2
    assert "hydro: error:" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
    assert main(["fmu", "build", "--tables", table_path, "--out", str(tmp_path / "S.fmu")]) == 0
    assert "S.fmu" in capsys.readouterr().out
    assert read_model_description(str(tmp_path / "S.fmu")).coSimulation.modelIdentifier == "ShipMotions"


def test_readme_lists_every_variable():
    from pathlib import Path

    from fmu import ship_motions

    text = (Path(ship_motions.__file__).parent / "README.md").read_text()
    for name in list(ship_motions.PARAMETERS) + list(ship_motions.INPUTS) + list(ship_motions.OUTPUTS):
        assert f"| `{name}` |" in text, name


def test_run_demo_writes_csv_and_plot_and_matches_the_native_model(table_path, tmp_path):
    from fmu.demo import run_demo

    stats = run_demo(table_path, str(tmp_path))
    for k in ("fmu", "csv", "png"):
        assert (tmp_path / stats[k].split("/")[-1]).is_file()
    assert stats["steps"] == 12000 and stats["max_rel_diff_vs_native"] <= 1e-9
    assert stats["heave_std_m"] > 0.1 and stats["roll_std_deg"] > 0.05
    assert stats["mean_v_m_s"] == pytest.approx(6.215 * math.radians(5), rel=0.05)  # V0 = -U beta0
    header = (tmp_path / "s175_fmu_simulation.csv").read_text().splitlines()[0]
    assert header == ",".join(["time"] + OUTPUTS)
    assert not [p for p in tmp_path.iterdir() if ".tmp" in p.name or p.name.startswith(".ShipMotions")]


# ------------------------------------------------------------------------------------------ FMI calling sequence
def _errors(h):
    return [m for s, c, m in h.messages if s == fmi2Error]


def _good_step_after(h, n=2):
    """The instance survived: n more steps are accepted (fmpy raises FMICallException otherwise)."""
    for _ in range(n):
        h.step(0.05)


@pytest.mark.parametrize("case", ["step_in_init_mode", "step_before_init", "second_exit", "fixed_parameter",
                                  "set_output", "step_after_terminate"])
def test_calls_out_of_the_fmi_sequence_are_refused_logged_and_survived(md, fmu_dir, case):
    """Each call the FMI 2.0 co-simulation state machine forbids is logged with fmi2Error naming the call; fmi2DoStep
    returns fmi2Discard (directly, or - after a call that cannot return a status in pythonfmu 0.7 - once at the next
    step); the instance then goes on (state unchanged)."""
    h = Host(md, fmu_dir, case)
    try:
        if case in ("step_in_init_mode", "step_before_init"):
            h.fmu.setupExperiment(startTime=0.0)
            if case == "step_in_init_mode":
                h.fmu.enterInitializationMode()
            with pytest.raises(FMICallException) as exc:
                h.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.05)
            assert exc.value.status == fmi2Discard
            assert "fmi2DoStep" in _errors(h)[-1] and "state" in _errors(h)[-1]
            if case == "step_before_init":
                h.fmu.enterInitializationMode()
            h.fmu.exitInitializationMode()
            _good_step_after(h)
            return
        h.init(dict(heading0=D(10)), dict(drift_angle=D(-3)))
        h.step(0.05)
        before = h.outputs()
        if case == "second_exit":
            h.fmu.exitInitializationMode()   # pythonfmu: fmi2OK, the call is ignored (the model is not rebuilt)
            assert "fmi2ExitInitializationMode" in _errors(h)[-1]
        elif case == "fixed_parameter":
            h.set(heading0=D(50))
            assert "'heading0' is a fixed parameter" in _errors(h)[-1]
        elif case == "set_output":
            h.fmu.setReal([h.vr["north"]], [123.0])
            assert "'north'" in _errors(h)[-1] and "is an output" in _errors(h)[-1]
        elif case == "step_after_terminate":
            h.fmu.terminate()
            with pytest.raises(FMICallException) as exc:
                h.fmu.doStep(currentCommunicationPoint=h.t, communicationStepSize=0.05)
            assert exc.value.status == fmi2Discard and "terminated" in _errors(h)[-1]
            h.set(drift_angle=0.0)
            assert "after fmi2Terminate" in _errors(h)[-1]
            h.fmu.terminate()
            assert "fmi2Terminate" in _errors(h)[-1]
            assert np.array_equal(h.outputs(), before)   # getters still answer after terminate
            h.fmu.reset()                                 # and the instance can be used again
            h.init()
            _good_step_after(h)
            return
        # the refused call did not change anything, the next step reports it once, then stepping goes on
        assert np.array_equal(h.outputs(), before)
        with pytest.raises(FMICallException) as exc:
            h.step(0.05)
        assert exc.value.status == fmi2Discard and "refused after a failed call" in _errors(h)[-1]
        _good_step_after(h, 1)
        o = h.outputs()
        assert o[OUTPUTS.index("yaw")] == pytest.approx(D(10), abs=D(1))   # heading0 was not changed to 50 deg
        assert abs(o[0]) < 10.0                                            # north is the model's, not 123
    finally:
        h.close() if case != "step_after_terminate" else h.fmu.freeInstance()


def test_set_debug_logging_with_an_unknown_category_is_fmi2ok_and_silences_the_instance(md, fmu_dir):
    """fmi2SetDebugLogging is answered by pythonfmu 0.7's C layer alone (fmi2OK, the slave's Python code never
    sees it): an unknown category is not an error there, it filters every message out. What the host sees is pinned
    here (fmu/README.md documents it): a known category (logStatusError) keeps the error messages."""
    h = Host(md, fmu_dir, "logging")
    try:
        h.init()
        h.fmu.setDebugLogging(True, ["logStatusError"])
        h.fmu.setReal([h.vr["north"]], [1.0])
        assert "is an output" in _errors(h)[-1]
        n = len(h.messages)
        h.fmu.setDebugLogging(True, ["noSuchCategory"])    # fmpy raises on a non-OK status: it is fmi2OK
        h.fmu.setReal([h.vr["east"]], [1.0])
        assert len(h.messages) == n                         # filtered out by the C layer
        with pytest.raises(FMICallException):               # the refusal still reaches the host as a status
            h.step(0.05)
        h.fmu.setDebugLogging(True, [])
        _good_step_after(h, 1)
    finally:
        h.close()


@pytest.mark.parametrize("dt,h_comm,steps", [(0.05, 1e7, 200_000_000), (1e-6, 1.0, 1_000_000)])
def test_a_step_beyond_the_internal_step_bound_is_discarded_at_once(md, fmu_dir, dt, h_comm, steps):
    from fmu.ship_motions import MAX_INTERNAL_STEPS

    h = Host(md, fmu_dir, "bound")
    try:
        h.init(dict(dt=dt))
        with pytest.raises(FMICallException) as exc:
            h.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=h_comm)
        assert exc.value.status == fmi2Discard
        msg = _errors(h)[-1]
        assert f"{steps} internal steps" in msg and str(MAX_INTERNAL_STEPS) in msg, msg
        # the bound itself is accepted (at dt = 0.05 s: 100000 steps would take seconds; a short step shows the
        # instance lives on)
        h.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=min(0.05, 100 * dt))
    finally:
        h.close()


# ------------------------------------------------------------------------------------------ declared limits
def test_every_input_declares_min_and_max_and_the_bounds_are_exactly_what_the_slave_accepts(md, fmu_dir):
    """min/max on every input (from the table: drift range, periods, steepness at the longest period; fixed: modes,
    gamma, spreading, angles). Each declared bound value itself is accepted by fmi2DoStep; a value just beyond it
    (relative 1e-6) is refused with fmi2Discard and a message naming the variable - except the ends at which the
    steering commands are saturated (SATURATED_INPUTS: tested with the steered FMU below)."""
    from fmu.ship_motions import EXCLUSIVE_MIN, INPUTS, SATURATED_INPUTS

    var = {v.name: v for v in md.modelVariables}
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    assert inputs == list(INPUTS)
    for name in inputs:
        assert var[name].min is not None and var[name].max is not None, name
    assert float(var["drift_angle"].max) == pytest.approx(D(10), rel=1e-12)          # the S-175 table: +-10 deg
    assert float(var["wave_period"].min) == pytest.approx(6.6958, rel=1e-4)          # lambda/L = 0.4 of 175 m
    # H/lambda = 1/7 at the longest wave of the table (conftest: lambda/L = 3.0 of the 175 m ship): a = 525 / 14 m,
    # and 4 Hs / lambda_p = 1/7 there: Hs = 525 / 28 m
    assert float(var["wave_amplitude"].max) == pytest.approx(3.0 * 175.0 / 14.0, rel=1e-9)
    assert float(var["wave_hs"].max) == pytest.approx(3.0 * 175.0 / 28.0, rel=1e-9)
    for name in ("dt", "n_frequencies", "n_directions", "seed", "heading0"):
        assert var[name].min is not None

    base = dict(drift_angle=0.0, heading=0.0, wave_mode=2, wave_hs=2.0, wave_tp=10.0, wave_direction=0.0)

    def probe(name, value):
        p = dict(base)
        if name in ("wave_amplitude", "wave_period"):   # a regular wave: its inputs are the ones in use
            p.update(wave_mode=1, wave_amplitude=0.1, wave_period=float(var["wave_period"].max))
        if name == "wave_hs":                            # the largest Hs is admitted at the longest Tp
            p["wave_tp"] = float(var["wave_tp"].max)
        p[name] = value
        return p

    h = Host(md, fmu_dir, "limits")
    try:
        h.init({}, base)
        h.step(0.05)
        for name in inputs:
            for end in ("min", "max"):
                bound = float(getattr(var[name], end))
                if not (end == "min" and name in EXCLUSIVE_MIN):
                    h.set(**probe(name, bound))
                    h.step(0.05)                         # the declared bound itself is accepted
                if end in SATURATED_INPUTS.get(name, ()):
                    continue
                step = 1 if var[name].type == "Integer" else max(abs(bound) * 1e-6, 1e-9)
                h.set(**probe(name, bound - step if end == "min" else bound + step))
                with pytest.raises(FMICallException) as exc:
                    h.step(0.05)
                assert exc.value.status == fmi2Discard and f"{name} = " in _errors(h)[-1], (name, end, h.messages[-1])
                h.set(**probe(name, float(var[name].start)))
                h.step(0.05)
    finally:
        h.close()


# ------------------------------------------------------------------------------------------ Open Simulation Platform
ROOT = Path(__file__).resolve().parents[1]
OSP_HOST = Path(__file__).resolve().parent / "hosts" / "osp_host.py"
OSP_PYTHON = Path(os.environ.get("HYDRO_OSP_PYTHON", ROOT / ".venv-osp" / "bin" / "python"))


@pytest.fixture(scope="session")
def osp_python():
    """The clean environment of scripts/setup.sh: libcosimpy only. Missing: skipped locally, a failure under CI."""
    if not OSP_PYTHON.is_file():
        msg = f"no clean libcosimpy environment at {OSP_PYTHON} (scripts/setup.sh creates .venv-osp)"
        if os.environ.get("CI"):
            pytest.fail(msg)
        pytest.skip(msg)
    return str(OSP_PYTHON)


def _clean_env():
    return {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}


def run_osp_host(osp_python, cfg, tmp_path):
    cfg_path = tmp_path / f"host_{len(list(tmp_path.glob('host_*')))}.json"
    cfg_path.write_text(json.dumps(cfg))
    proc = subprocess.run([osp_python, str(OSP_HOST), str(cfg_path)], capture_output=True, text=True,
                          env=_clean_env(), cwd=str(tmp_path), timeout=600)
    assert proc.returncode == 0, (proc.returncode, proc.stderr[-3000:])   # -11: a segmentation fault
    *log, result = proc.stdout.strip().splitlines()
    return json.loads(result), "\n".join(log) + proc.stderr   # libcosim logs to stdout when it is not a terminal


def test_the_osp_environment_is_clean(osp_python):
    """The premise of the libcosim tests: that Python has libcosimpy and neither numpy nor the project."""
    code = "import importlib.util as u; print([m for m in ('numpy', 'scipy', 'hydro', 'fmu') if u.find_spec(m)])"
    out = subprocess.run([osp_python, "-c", code], capture_output=True, text=True, env=_clean_env(), cwd="/")
    assert out.returncode == 0 and out.stdout.strip() == "[]", out
    assert subprocess.run([osp_python, "-c", "import libcosimpy"], env=_clean_env(), cwd="/").returncode == 0


def test_libcosim_from_a_clean_environment_equals_fmpy(md, fmu_path, fmu_dir, osp_python, tmp_path):
    """A libcosim co-simulation (libcosimpy in .venv-osp) of an irregular beam sea with drift, 20 s at 0.05 s, against
    fmpy's run of the same FMU with the same start values: the same numbers (<= 1e-9 of each output's largest value)."""
    vr = {v.name: v.valueReference for v in md.modelVariables}
    reals = dict(drift_angle=D(-5), wave_hs=3.0, wave_tp=10.0, wave_direction=D(270), wave_ramp_time=5.0)
    ints = dict(wave_mode=2, n_frequencies=60)
    n = 400
    res, _ = run_osp_host(osp_python, dict(mode="slave", fmu=fmu_path, step=0.05, steps=n,
                                           reals={vr[k]: v for k, v in reals.items()},
                                           integers={vr[k]: v for k, v in ints.items()},
                                           outputs=[vr[k] for k in OUTPUTS]), tmp_path)
    assert res["instantiated"] and all(res["ok"]) and len(res["rows"]) == n, res.get("error")
    assert res["time_ns"] == n * 50_000_000
    osp = np.array(res["rows"])
    ref = simulate_fmu(fmu_dir, stop_time=n * 0.05, output_interval=0.05, start_values=dict(reals, **ints),
                       output=OUTPUTS)
    fm = result_matrix(ref)[1:]
    assert fm.shape == osp.shape
    per, worst = rel_diff(osp, fm)
    print(f"libcosim vs fmpy, 400 steps: largest difference {worst:.1e} of each output's largest value")
    assert worst <= 1e-9, dict(zip(OUTPUTS, per))
    assert osp[:, OUTPUTS.index("wave_elevation")].std() > 0.3          # the sea reached the model
    assert osp[:, OUTPUTS.index("v")].mean() == pytest.approx(osp[0, OUTPUTS.index("u")] * D(5), rel=0.1)


def _fmu_with_build_record(fmu_path, dest, **changes):
    with zipfile.ZipFile(fmu_path) as src, zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "resources/build_environment.json":
                rec = json.loads(data)
                rec.update(changes)
                data = json.dumps(rec).encode()
            dst.writestr(item, data)
    return str(dest)


@pytest.mark.parametrize("changes,words", [
    (dict(site_packages=["/nonexistent/site-packages"]), ["do not exist on this machine", "/nonexistent"]),
    (dict(platform_tag="cpython-39 linux x86_64", python_version="3.9.0"), ["built with cpython-39", "3.9.0"]),
])
def test_a_host_that_cannot_import_the_model_gets_a_logged_error_and_refused_steps(fmu_path, osp_python, tmp_path,
                                                                                   changes, words):
    """The FMU in a host whose Python has no numpy, with a build record that does not fit: fmi2Instantiate succeeds
    (libcosimpy would dereference a NULL instance: segmentation fault), the reason is logged with fmi2Error, and
    fmi2DoStep returns fmi2Discard, which libcosim reports as a failed step; the host process ends normally."""
    broken = _fmu_with_build_record(fmu_path, tmp_path / "ShipMotions.fmu", **changes)
    res, err = run_osp_host(osp_python, dict(mode="slave", fmu=broken, step=0.05, steps=3, outputs=[18]), tmp_path)
    assert res["instantiated"] and res["ok"] == [False], res
    lines = [ln for ln in err.splitlines() if "status=error" in ln and "not available in this host" in ln]
    assert lines and all(w in lines[0] for w in words), err[-2000:]


def test_osp_system_structure_with_the_osp_model_description(fmu_path, osp_python, tmp_path):
    """Two ships from an OspSystemStructure.xml (the follower's heading input connected to the leader's yaw), with
    ShipMotions_OspModelDescription.xml next to the FMU where libcosim reads it. A VariableGroupConnection of
    position_6dof with position_3dof is refused by libcosim with the sizes of our nested groups: it did read them."""
    from fmu.build import MODEL_NAME, OSP_FILE_SUFFIX

    shutil.copy2(fmu_path, tmp_path / "ShipMotions.fmu")
    side = Path(fmu_path).with_name(MODEL_NAME + OSP_FILE_SUFFIX)
    assert side.is_file()
    shutil.copy2(side, tmp_path / side.name)
    (tmp_path / "OspSystemStructure.xml").write_text(f"""<?xml version="1.0" encoding="utf-8"?>
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <BaseStepSize>0.05</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="leader" source="ShipMotions.fmu">
      <InitialValues>
        <InitialValue variable="heading0"><Real value="{D(30)!r}"/></InitialValue>
      </InitialValues>
    </Simulator>
    <Simulator name="follower" source="ShipMotions.fmu"/>
  </Simulators>
  <Connections>
    <VariableConnection>
      <Variable simulator="leader" name="yaw"/>
      <Variable simulator="follower" name="heading"/>
    </VariableConnection>
  </Connections>
</OspSystemStructure>
""")
    yaw = [OUTPUTS.index("yaw") + 18]
    cfg = dict(mode="osp", config=str(tmp_path / "OspSystemStructure.xml"), steps=40,
               outputs=dict(leader=yaw, follower=yaw))
    res, err = run_osp_host(osp_python, cfg, tmp_path)
    assert res["created"] and res["ok"], (res, err[-2000:])
    assert res["outputs"]["leader"][0] == pytest.approx(D(30), abs=1e-9)      # calm water: yaw = heading
    assert res["outputs"]["follower"][0] == pytest.approx(D(30), abs=1e-9)    # it took the leader's heading
    structure = (tmp_path / "OspSystemStructure.xml").read_text()
    group_link = """    <VariableGroupConnection>
      <VariableGroup simulator="leader" name="position_6dof"/>
      <VariableGroup simulator="follower" name="position_3dof"/>
    </VariableGroupConnection>
  </Connections>"""
    (tmp_path / "OspSystemStructure.xml").write_text(structure.replace("  </Connections>", group_link))
    res, err = run_osp_host(osp_python, cfg, tmp_path)
    assert not res["created"], res
    assert "linear_position" in res["error"] and "[3]" in res["error"] and "[2]" in res["error"], res["error"]


def test_osp_model_description_lists_present_variables_in_schema_order(fmu_path, md):
    """The OSP-IS groups: every Variable names a variable of modelDescription.xml with its unit, the typed groups
    (LinearDisplacement, AngularVelocity, ...) hold 1-3 variables of one causality, and the elements follow the
    order of the OSP-IS 1.0.1 schema's sequences (fmu.build.OSP_ELEMENT_ORDER)."""
    from fmu.build import OSP_ELEMENT_ORDER, OSP_NAMESPACE

    var = {v.name: v for v in md.modelVariables}
    inside = ET.fromstring(zipfile.ZipFile(fmu_path).read("resources/OspModelDescription.xml"))
    side = ET.parse(Path(fmu_path).with_name("ShipMotions_OspModelDescription.xml")).getroot()
    assert ET.tostring(inside) == ET.tostring(side)
    ns = "{" + OSP_NAMESPACE + "}"
    assert side.tag == ns + "OspModelDescription" and side.get("version") == "1.0"
    groups = side.find(ns + "VariableGroups")
    names = {g.get("name") for g in groups}
    assert {"position_6dof", "position_3dof", "velocity_6dof", "velocity_3dof"} <= names
    seen = set()

    def check(el):
        kids = list(el)
        order = [OSP_ELEMENT_ORDER.index(k.tag[len(ns):]) for k in kids]
        assert order == sorted(order), el.get("name")
        refs = [k for k in kids if k.tag == ns + "Variable"]
        for r in refs:
            v = var[r.get("ref")]
            assert r.get("unit") == v.unit
            seen.add(v.name)
        if el.tag not in (ns + "Generic", ns + "VariableGroups"):
            assert 1 <= len(refs) <= 3 and len({var[r.get("ref")].causality for r in refs}) == 1
        for k in kids:
            if k.tag != ns + "Variable":
                check(k)

    check(groups)
    lin = groups.find(f"{ns}Generic[@name='position_6dof']/{ns}LinearDisplacement")
    assert [r.get("ref") for r in lin] == ["north", "east", "down"]
    ang = groups.find(f"{ns}Generic[@name='velocity_6dof']/{ns}AngularVelocity")
    assert [r.get("ref") for r in ang] == ["p", "q", "r"]
    assert seen == {v.name for v in md.modelVariables if v.causality in ("input", "output")}


# ------------------------------------------------------------------------------------------ steering_mode 1
# the attributes of hydro.coupled.SteeredOutputs the FMU's outputs are (written out here, independently of
# fmu/ship_motions.py)
STEERED_ATTRIBUTES = OUTPUTS + ["rudder_angle", "shaft_rpm", "speed", "drift_angle"]
ALL_OUTPUTS = OUTPUTS + STEERED_OUTPUTS
# the actuator limits of the coefficient set (hydro/data/container_son_nomoto.toml, Son & Nomoto 1982 as given
# there): rudder_max_deg = 10, shaft_max_rpm = 160
RUDDER_MAX = D(10.0)
SHAFT_MAX_RPM = 160.0


@pytest.fixture(scope="session")
def steered_fmu_path(three_speed_table_path, tmp_path_factory):
    from fmu.build import build_fmu

    return build_fmu(three_speed_table_path, str(tmp_path_factory.mktemp("fmu3") / "ShipMotions.fmu"))


@pytest.fixture(scope="session")
def steered_fmu_dir(steered_fmu_path, tmp_path_factory):
    return extract(steered_fmu_path, unzipdir=str(tmp_path_factory.mktemp("fmu3_x")))


@pytest.fixture(scope="session")
def steered_md(steered_fmu_path):
    return read_model_description(steered_fmu_path)


def native_steered(path, heading0=0.0, north0=0.0, east0=0.0, dt=0.05, rpm=None, on_warning=None):
    """The library's steered ship as a host would build it: rpm None = its default initial shaft speed."""
    return SteeredShipSimulation.from_file(path, dt=dt, heading_deg=math.degrees(heading0), rpm=rpm, north=north0,
                                           east=east0, on_warning=on_warning)


def steered_row(sim):
    o = sim.outputs()
    return np.array([getattr(o, n) for n in STEERED_ATTRIBUTES])


def _warnings(h):
    return [m for s, c, m in h.messages if s == fmi2Warning]


def test_steered_fmu_declares_the_steering_variables(steered_fmu_path, steered_md, three_speed_table_path):
    """Units, min/max (the coefficient set's actuator limits), the steering_mode parameter, the default initial
    shaft speed (the library's: the straight run at the table's middle speed) and the OSP groups of the new
    variables; the value references of the steering_mode 0 variables come first and are unchanged."""
    from fmpy.validation import validate_fmu

    from fmu.build import OSP_NAMESPACE

    assert validate_fmu(steered_fmu_path) == []
    var = {v.name: v for v in steered_md.modelVariables}
    for name, unit in (("rudder_command", "rad"), ("propeller_rpm_command", "rpm"), ("rudder_angle", "rad"),
                       ("shaft_speed", "rpm"), ("speed", "m/s"), ("drift_angle_actual", "rad"),
                       ("shaft_speed0", "rpm")):
        assert var[name].unit == unit, name
    assert var["steering_mode"].type == "Integer" and var["steering_mode"].causality == "parameter"
    assert var["steering_mode"].variability == "fixed" and int(var["steering_mode"].start) == 0
    assert (int(var["steering_mode"].min), int(var["steering_mode"].max)) == (0, 1)
    assert float(var["rudder_command"].min) == -RUDDER_MAX and float(var["rudder_command"].max) == RUDDER_MAX
    assert float(var["propeller_rpm_command"].min) == 0.0
    assert float(var["propeller_rpm_command"].max) == SHAFT_MAX_RPM == float(var["shaft_speed0"].max)
    rpm = native_steered(three_speed_table_path).outputs().shaft_rpm
    assert float(var["shaft_speed0"].start) == pytest.approx(rpm, rel=1e-15)
    assert float(var["propeller_rpm_command"].start) == pytest.approx(rpm, rel=1e-15)
    sim = native_steered(three_speed_table_path)
    assert sim.manoeuvring.straight_run_speed(rpm) == pytest.approx(sim.speeds[1], rel=1e-9)  # the middle speed
    # value references: the 31 variables of steering_mode 0 keep 0-30 (hosts and system structures address them)
    steering = {"steering_mode", "shaft_speed0", "rudder_command", "propeller_rpm_command"} | set(STEERED_OUTPUTS)
    assert {v.name for v in steered_md.modelVariables if v.valueReference < 31} == set(var) - steering
    assert var["north"].valueReference == 18 and var["wave_elevation"].valueReference == 30
    rpm_unit = [u for u in ET.fromstring(zipfile.ZipFile(steered_fmu_path).read("modelDescription.xml")).iter("Unit")
                if u.get("name") == "rpm"][0].find("BaseUnit")
    assert float(rpm_unit.get("factor")) == pytest.approx(2 * math.pi / 60, rel=1e-15)
    assert (rpm_unit.get("s"), rpm_unit.get("rad")) == ("-1", "1")
    ns = "{" + OSP_NAMESPACE + "}"
    osp = ET.fromstring(zipfile.ZipFile(steered_fmu_path).read("resources/OspModelDescription.xml"))
    groups = osp.find(ns + "VariableGroups")

    def refs(name):
        g = groups.find(f"{ns}Generic[@name='{name}']")
        return sorted(r.get("ref") for r in g.iter(ns + "Variable"))

    assert refs("steering") == ["propeller_rpm_command", "rudder_command"]
    assert refs("actuators") == ["rudder_angle", "shaft_speed"]
    assert refs("mean_course") == ["drift_angle_actual", "speed"]


def _turn(md, fmu_dir, name, rudder, heading0=0.0, straight=10.0, turn=120.0):
    h = Host(md, fmu_dir, name)
    try:
        h.init(dict(steering_mode=1, heading0=heading0))
        rows = [h.outputs(ALL_OUTPUTS)]
        for k in range(int(round((straight + turn) / 0.05))):
            if k == int(round(straight / 0.05)):
                h.set(rudder_command=rudder)
            h.step(0.05)
            rows.append(h.outputs(ALL_OUTPUTS))
        return np.array(rows), h.messages
    finally:
        h.close()


def test_a_rudder_step_turns_the_ship_the_right_way_in_ned(steered_md, steered_fmu_dir):
    """Calm water, 10 s straight ahead, then the rudder command +10 deg (+ = to starboard): in NED the heading
    (yaw, clockwise from north) increases, a ship heading north moves east, one heading east moves south; the
    rudder command -10 deg is the mirror image (the model is port-starboard symmetric: exact to round-off)."""
    col = {n: i for i, n in enumerate(ALL_OUTPUTS)}
    k10 = int(round(10.0 / 0.05))
    plus, _ = _turn(steered_md, steered_fmu_dir, "plus", RUDDER_MAX)
    minus, _ = _turn(steered_md, steered_fmu_dir, "minus", -RUDDER_MAX)
    east, _ = _turn(steered_md, steered_fmu_dir, "east", RUDDER_MAX, heading0=D(90))
    # the straight run: heading north, yaw 0, along north at the straight-run speed
    assert np.all(plus[:k10 + 1, col["yaw"]] == 0.0) and np.all(plus[:k10 + 1, col["east"]] == 0.0)
    assert plus[k10, col["north"]] == pytest.approx(10.0 * plus[0, col["speed"]], rel=1e-9)
    yaw = plus[:, col["yaw"]]
    assert np.all(np.diff(yaw[k10 + 20:]) > 0)                  # heading increases throughout the turn
    assert yaw[-1] > D(30) and plus[-1, col["r"]] > 0 and plus[-1, col["east"]] > 100.0
    assert plus[-1, col["rudder_angle"]] == pytest.approx(RUDDER_MAX, rel=1e-12)   # the servo reached the command
    assert plus[-1, col["drift_angle_actual"]] > 0   # the paper's beta0 (= -v/u): moving to port at G in the turn
    assert plus[-1, col["speed"]] < 0.95 * plus[0, col["speed"]]  # speed loss in the turn
    # heading east: the starboard turn goes south
    assert east[-1, col["yaw"]] > D(120) and east[-1, col["north"]] < -100.0 and east[-1, col["east"]] > 0
    # the mirror image
    mirror = {"north": 1, "east": -1, "yaw": -1, "r": -1, "v": -1, "roll": -1, "p": -1, "rudder_angle": -1,
              "drift_angle_actual": -1, "speed": 1, "u": 1, "shaft_speed": 1}
    for n, sign in mirror.items():
        a, b = plus[:, col[n]], sign * minus[:, col[n]]
        assert np.abs(a - b).max() <= 1e-12 * max(np.abs(a).max(), 1e-300), n


def _steered_signal(rpm0):
    """rudder_command, propeller_rpm_command, heading (ignored in steering_mode 1) and the sea state over 200 s:
    JONSWAP Hs 3 m, Tp 10 s from 270 deg; rudder +10 deg at 30 s, ramp to -5 deg over 90-100 s; shaft speed
    rpm0 -> 80 rpm at 120 s (the ship speeds up across the table's middle speed); the heading input 1 rad from 50 s;
    Pierson-Moskowitz Hs 2 m, Tp 9 s from 300 deg at 150 s (cross-fade)."""
    dtype = [("time", np.float64), ("rudder_command", np.float64), ("propeller_rpm_command", np.float64),
             ("heading", np.float64), ("wave_mode", np.int32), ("wave_hs", np.float64), ("wave_tp", np.float64),
             ("wave_direction", np.float64)]
    a, b = (2, 3.0, 10.0, D(270)), (3, 2.0, 9.0, D(300))
    rows = [(0.0, 0.0, rpm0, 0.0, *a), (30.0, 0.0, rpm0, 0.0, *a), (30.0, D(10), rpm0, 0.0, *a),
            (50.0, D(10), rpm0, 0.0, *a), (50.0, D(10), rpm0, 1.0, *a), (90.0, D(10), rpm0, 1.0, *a),
            (100.0, D(-5), rpm0, 1.0, *a), (120.0, D(-5), rpm0, 1.0, *a), (120.0, D(-5), 80.0, 1.0, *a),
            (150.0, D(-5), 80.0, 1.0, *a), (150.0, D(-5), 80.0, 1.0, *b), (200.0, D(-5), 80.0, 1.0, *b)]
    return np.array(rows, dtype=dtype)


def test_steered_fmu_equals_the_native_steered_ship(steered_md, steered_fmu_dir, three_speed_table_path):
    """200 s of steering_mode 1 through fmpy.simulate_fmu on the three-speed table (rudder steps and a ramp, a
    shaft-speed step that takes the ship across table speeds, a sea-state change, a heading input that mode 1
    ignores) against the native SteeredShipSimulation fed the same commands at the same communication points:
    every output within 1e-9 of its own largest value."""
    rpm0 = float({v.name: v for v in steered_md.modelVariables}["shaft_speed0"].start)
    sig = _steered_signal(rpm0)
    res = simulate_fmu(steered_fmu_dir, stop_time=200.0, output_interval=0.05, input=sig,
                       start_values=dict(steering_mode=1), output=ALL_OUTPUTS + list(sig.dtype.names[1:]))
    assert len(res) == 4001
    sim = native_steered(three_speed_table_path)
    ref = np.zeros((len(res), len(ALL_OUTPUTS)))
    applied = []

    def apply(r):   # row k: the outputs at t_k and the inputs set for the step (t_(k-1), t_k] (replay_native)
        sim.set_rudder(float(r["rudder_command"]))
        sim.set_rpm(float(r["propeller_rpm_command"]))
        spec = spec_of(r["wave_mode"], direction=r["wave_direction"], hs=r["wave_hs"], tp=r["wave_tp"])
        if (applied[0] if applied else None) != spec:
            sim.set_waves(spec, ramp_s=RAMP)
        applied[:] = [spec]

    apply(res[0])
    ref[0] = steered_row(sim)
    for k in range(1, len(res)):
        apply(res[k])
        sim.advance_to(float(res["time"][k]))
        ref[k] = steered_row(sim)
    fmu_out = np.column_stack([res[n] for n in ALL_OUTPUTS])
    per, worst = rel_diff(fmu_out, ref)
    print(f"steered FMU vs native, 4000 steps: largest difference {worst:.1e} of each output's largest value")
    assert worst <= 1e-9, dict(zip(ALL_OUTPUTS, per))
    # the commands reached the model: the turn, the rudder, the shaft speed across the table's middle speed, the sea
    i = lambda tt: int(round(tt / 0.05))  # noqa: E731
    assert res["rudder_angle"][i(80)] == pytest.approx(D(10), rel=1e-9)
    assert res["rudder_angle"][-1] == pytest.approx(D(-5), rel=1e-9)
    assert res["r"][i(40):i(90)].mean() > 0 and res["yaw"][i(90)] > D(10)
    assert res["shaft_speed"][-1] > 0.95 * 80.0 and res["shaft_speed"][i(119)] == pytest.approx(rpm0, rel=1e-6)
    speeds = sim.speeds
    assert res["speed"].min() < speeds[1] < res["speed"][-1] < speeds[2]
    assert res["wave_elevation"][i(60):i(150)].std() > 0.5 and res["down"][i(60):].std() > 0.05


@pytest.mark.parametrize("bad,words", [
    (dict(rudder_command=float("nan")), ["rudder_command", "finite"]),
    (dict(rudder_command=float("-inf")), ["rudder_command", "finite"]),
    (dict(propeller_rpm_command=float("nan")), ["propeller_rpm_command", "finite"]),
    (dict(propeller_rpm_command=float("inf")), ["propeller_rpm_command", "finite"]),
    (dict(propeller_rpm_command=-10.0), ["propeller_rpm_command = -10.0 rpm", "must be >= 0"]),
])
def test_bad_steering_commands_are_refused_and_the_state_is_kept(steered_md, steered_fmu_dir, three_speed_table_path,
                                                                 bad, words):
    """A NaN, an infinite or a negative command: fmi2Discard at the next step with a logged fmi2Error naming it,
    the state unchanged; corrected, the run goes on as if the bad command had never been set."""
    good = dict(rudder_command=D(5), propeller_rpm_command=70.0, wave_mode=1, wave_amplitude=1.0, wave_period=10.0,
                wave_direction=D(270))
    h = Host(steered_md, steered_fmu_dir, "bad_command")
    try:
        h.init(dict(steering_mode=1), good)
        for _ in range(20):
            h.step(0.05)
        before = h.outputs(ALL_OUTPUTS)
        h.set(**bad)
        with pytest.raises(FMICallException) as exc:
            h.step(0.05)
        assert exc.value.status == fmi2Discard
        msg = _errors(h)[-1]
        assert all(w in msg for w in words) and "state unchanged" in msg, msg
        assert np.array_equal(h.outputs(ALL_OUTPUTS), before)
        h.set(**{k: good[k] for k in bad})
        for _ in range(20):
            h.step(0.05)
        sim = native_steered(three_speed_table_path)
        sim.set_rudder(D(5))
        sim.set_rpm(70.0)
        sim.set_waves(RegularWaveSpec(1.0, 10.0, 270.0), ramp_s=RAMP)
        for k in range(1, 41):
            sim.advance_to(0.05 * k)
        assert h.t == pytest.approx(2.0)
        assert rel_diff(h.outputs(ALL_OUTPUTS)[None], steered_row(sim)[None])[1] <= 1e-9
    finally:
        h.close()


def test_commands_beyond_the_actuator_limits_are_saturated_with_a_warning(steered_md, steered_fmu_dir,
                                                                          three_speed_table_path):
    """A rudder command of 0.5 rad (> 10 deg) and 400 rpm (> 160 rpm) are accepted: the steering gear stops the
    rudder at 10 deg, the engine the shaft at 160 rpm (the library's run with such commands is exactly the one with
    the commands at the limits, and the FMU's equals it). Each excursion beyond a limit is logged once with status
    fmi2Warning."""
    def run(rudder, rpm, host=True):
        if host:
            h = Host(steered_md, steered_fmu_dir, "saturated")
            try:
                h.init(dict(steering_mode=1), dict(rudder_command=rudder, propeller_rpm_command=rpm))
                rows = []
                for _ in range(600):
                    h.step(0.05)
                    rows.append(h.outputs(ALL_OUTPUTS))
                # back inside the limits and beyond again: a second warning each
                h.set(rudder_command=0.0, propeller_rpm_command=60.0)
                h.step(0.05)
                h.set(rudder_command=-rudder, propeller_rpm_command=rpm)
                h.step(0.05)
                return np.array(rows), _warnings(h)
            finally:
                h.close()
        sim = native_steered(three_speed_table_path)
        sim.set_rudder(rudder)
        sim.set_rpm(rpm)
        rows = []
        for k in range(1, 601):
            sim.advance_to(0.05 * k)
            rows.append(steered_row(sim))
        return np.array(rows), None

    rows, warnings = run(0.5, 400.0)
    native_beyond, _ = run(0.5, 400.0, host=False)
    at_limits, _ = run(RUDDER_MAX, SHAFT_MAX_RPM, host=False)
    col = {n: i for i, n in enumerate(ALL_OUTPUTS)}
    assert rows[:, col["rudder_angle"]].max() == pytest.approx(RUDDER_MAX, rel=1e-12)
    assert rows[:, col["rudder_angle"]].max() <= RUDDER_MAX
    assert rows[:, col["shaft_speed"]].max() <= SHAFT_MAX_RPM and rows[-1, col["shaft_speed"]] > 150.0
    assert np.array_equal(native_beyond, at_limits)    # saturation = the command at the limit, exactly
    per, worst = rel_diff(rows, native_beyond)
    assert worst <= 1e-9, dict(zip(ALL_OUTPUTS, per))  # the host's time grid: the sums of 0.05 s steps
    rudder_w = [m for m in warnings if "rudder_command" in m]
    rpm_w = [m for m in warnings if "propeller_rpm_command" in m]
    assert len(rudder_w) == 2 and len(rpm_w) == 2, warnings
    assert "rudder_command = 0.5 rad is beyond the rudder limit" in rudder_w[0] and "saturated" in rudder_w[0]
    assert "rudder_command = -0.5 rad" in rudder_w[1]
    assert "propeller_rpm_command = 400.0 rpm is beyond the shaft-speed limit 160.0 rpm" in rpm_w[0]


def test_a_single_speed_table_steers_with_one_clamp_warning(md, fmu_dir, table_path):
    """steering_mode 1 with the one-speed table: the wave-frequency coefficients are those of its only speed; the
    library's clamp warning (the speed leaves the table's speed) reaches the host once, as fmi2Warning, and the
    run equals the native steered ship."""
    h = Host(md, fmu_dir, "one_speed")
    got = []
    sim = native_steered(table_path, on_warning=got.append)
    try:
        h.init(dict(steering_mode=1), dict(wave_mode=1, wave_amplitude=1.0, wave_period=10.0, wave_direction=D(270)))
        sim.set_waves(RegularWaveSpec(1.0, 10.0, 270.0), ramp_s=RAMP)
        rows, ref = [], []
        for k in range(1, 1201):
            if k == 101:
                h.set(rudder_command=RUDDER_MAX)
                sim.set_rudder(RUDDER_MAX)
            h.step(0.05)
            sim.advance_to(0.05 * k)
            rows.append(h.outputs(ALL_OUTPUTS))
            ref.append(steered_row(sim))
        assert rel_diff(np.array(rows), np.array(ref))[1] <= 1e-9
        clamp = [m for m in _warnings(h) if "outside the table's speeds" in m]
        assert len(clamp) == 1 and len(got) == 1 and got[0] in clamp[0], h.messages
        assert rows[-1][ALL_OUTPUTS.index("speed")] < 0.99 * rows[0][ALL_OUTPUTS.index("speed")]   # turned: slower
    finally:
        h.close()


def test_propeller_command_follows_the_initial_shaft_speed_until_set(steered_md, steered_fmu_dir,
                                                                     three_speed_table_path):
    """shaft_speed0 = 80 rpm without a propeller_rpm_command: the straight run at 80 rpm (the native steered ship
    built with rpm = 80 and no command); once the host sets the command, it rules."""
    h = Host(steered_md, steered_fmu_dir, "rpm0")
    try:
        h.init(dict(steering_mode=1, shaft_speed0=80.0))
        for _ in range(200):
            h.step(0.05)
        sim = native_steered(three_speed_table_path, rpm=80.0)
        sim.advance_to(10.0)
        assert rel_diff(h.outputs(ALL_OUTPUTS)[None], steered_row(sim)[None])[1] <= 1e-12
        o = dict(zip(ALL_OUTPUTS, h.outputs(ALL_OUTPUTS)))
        assert o["shaft_speed"] == pytest.approx(80.0, rel=1e-12)
        assert o["speed"] == pytest.approx(sim.manoeuvring.straight_run_speed(80.0), rel=1e-12)
        h.set(propeller_rpm_command=50.0)
        for _ in range(100):
            h.step(0.05)
        assert h.outputs(["shaft_speed"])[0] < 79.0
    finally:
        h.close()


def test_mode_0_reports_its_prescribed_course_and_ignores_the_steering_commands(md, fmu_dir, table_path):
    """steering_mode 0 (the default): speed = u = the table's speed, drift_angle_actual = the drift_angle input,
    rudder_angle = shaft_speed = 0; rudder and shaft-speed commands change nothing (the run equals the native
    ShipSimulation) but a NaN command is refused as in mode 1."""
    h = Host(md, fmu_dir, "mode0")
    try:
        h.init({}, dict(drift_angle=D(-5), rudder_command=RUDDER_MAX, propeller_rpm_command=100.0))
        for _ in range(100):
            h.step(0.05)
        sim = native(table_path)
        sim.set_heading(0.0)
        sim.set_drift(-5.0)
        sim.advance_to(5.0)
        assert rel_diff(h.outputs()[None], out_row(sim)[None])[1] <= 1e-12
        o = dict(zip(ALL_OUTPUTS, h.outputs(ALL_OUTPUTS)))
        assert o["speed"] == o["u"] == pytest.approx(float(sim.tables.speed[0]), rel=1e-12)
        assert o["drift_angle_actual"] == pytest.approx(D(-5), rel=1e-12)
        assert o["rudder_angle"] == 0.0 and o["shaft_speed"] == 0.0 and o["yaw"] == 0.0
        h.set(rudder_command=float("nan"))
        with pytest.raises(FMICallException) as exc:
            h.step(0.05)
        assert exc.value.status == fmi2Discard and "rudder_command = nan must be finite" in _errors(h)[-1]
    finally:
        h.close()


@pytest.mark.parametrize("parameters,words", [
    (dict(steering_mode=2), ["steering_mode = 2 must be one of [0, 1]"]),
    (dict(steering_mode=1, shaft_speed0=0.0), ["shaft_speed0 = 0.0 rpm is outside (0, 160.0]"]),
    (dict(steering_mode=1, shaft_speed0=200.0), ["shaft_speed0 = 200.0 rpm is outside (0, 160.0]"]),
    (dict(steering_mode=1, shaft_speed0=float("nan")), ["shaft_speed0 = nan must be finite"]),
    (dict(steering_mode=1, dt=2.0), ["time step dt"]),
])
def test_bad_steering_parameters_are_refused(steered_md, steered_fmu_dir, parameters, words):
    h = Host(steered_md, steered_fmu_dir, "bad_parameter")
    try:
        h.init(parameters)
        assert any(s == fmi2Error and all(w in m for w in words) for s, c, m in h.messages), h.messages
        with pytest.raises(FMICallException) as exc:
            h.step(0.05)
        assert exc.value.status == fmi2Discard
    finally:
        h.close()


def test_steering_mode_1_unavailable_without_the_steering_record(fmu_path, tmp_path):
    """An FMU whose resources/steering.json is missing (built before the steered mode): steering_mode 0 runs,
    steering_mode 1 is refused at initialisation with the reason."""
    broken = tmp_path / "NoSteering.fmu"
    with zipfile.ZipFile(fmu_path) as src, zipfile.ZipFile(broken, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            if item.filename != "resources/steering.json":
                dst.writestr(item, src.read(item.filename))
    unzipped = extract(str(broken), unzipdir=str(tmp_path / "x"))
    md_b = read_model_description(str(broken))
    h = Host(md_b, unzipped, "no_record")
    try:
        h.init()
        h.step(0.05)
        h.fmu.reset()
        h.init(dict(steering_mode=1))
        assert "steering_mode = 1 is not available in this FMU" in _errors(h)[-1] and "steering.json" in _errors(h)[-1]
        with pytest.raises(FMICallException):
            h.step(0.05)
    finally:
        h.close()


def test_libcosim_from_a_clean_environment_runs_the_steered_mode(md, fmu_path, fmu_dir, osp_python, tmp_path):
    """steering_mode 1 in libcosim (.venv-osp: the bundled hydro with its coefficient file) with a rudder command,
    20 s at 0.05 s, against fmpy's run of the same FMU with the same start values (<= 1e-9 of each output's largest
    value); the ship turns to starboard (after 20 s: the heading increases; the position has only begun to follow,
    its first lateral motion is to port under the rudder's side force)."""
    vr = {v.name: v.valueReference for v in md.modelVariables}
    reals = dict(rudder_command=RUDDER_MAX)
    ints = dict(steering_mode=1)
    n = 400
    res, log = run_osp_host(osp_python, dict(mode="slave", fmu=fmu_path, step=0.05, steps=n,
                                             reals={vr[k]: v for k, v in reals.items()},
                                             integers={vr[k]: v for k, v in ints.items()},
                                             outputs=[vr[k] for k in ALL_OUTPUTS]), tmp_path)
    assert res["instantiated"] and all(res["ok"]) and len(res["rows"]) == n, (res.get("error"), log[-2000:])
    osp = np.array(res["rows"])
    ref = simulate_fmu(fmu_dir, stop_time=n * 0.05, output_interval=0.05, start_values=dict(reals, **ints),
                       output=ALL_OUTPUTS)
    per, worst = rel_diff(osp, np.column_stack([ref[k] for k in ALL_OUTPUTS])[1:])
    print(f"libcosim vs fmpy, steered, 400 steps: largest difference {worst:.1e} of each output's largest value")
    assert worst <= 1e-9, dict(zip(ALL_OUTPUTS, per))
    col = {k: i for i, k in enumerate(ALL_OUTPUTS)}
    assert osp[-1, col["yaw"]] > D(1) and osp[-1, col["r"]] > 0
    assert osp[-1, col["rudder_angle"]] == pytest.approx(RUDDER_MAX, rel=1e-6)
