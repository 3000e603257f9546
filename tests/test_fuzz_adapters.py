"""Generated bad inputs at the adapters' surfaces - the simulation API after its memory fit (ShipSimulation,
SteeredShipSimulation), the FMU through fmpy and the ROS 2 node in process - under a time bound, and the
reproducers of what they found as regression tests.

Each surface asserts: no traceback, no hang, no NaN after an accepted input, a refusal through the surface's
channel whose message names the input, and the last good state kept (tests/fuzz_adapters.py defines the outcomes).
bench/fuzz_report.py prints the same tally for docs/robustness.md. ROS domain of this file: 87.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import fuzz_adapters as fa
import fuzz_cases as fc


def _assert_clean(tally):
    assert not tally.failures, "\n".join(f"{s} | {lab} | {o} | {d}" for s, lab, o, d in tally.failures[:10])


# ------------------------------------------------------------------------------------------ simulation API
@pytest.fixture(scope="module")
def api_sims(small_table_path):
    """A drifting ship in an irregular sea and the steered ship (single-speed table: one memory fit shared by
    both), each a few seconds into its run."""
    from hydro.coupled import SteeredShipSimulation
    from hydro.timedomain.simulation import IrregularSeaSpec, ShipSimulation

    sea = IrregularSeaSpec(2.0, 10.0, 270.0, n_frequencies=50)
    sim = ShipSimulation.from_file(small_table_path, heading_deg=10.0, beta0_deg=-3.0)
    steered = SteeredShipSimulation.from_file(small_table_path)
    for s in (sim, steered):
        s.set_waves(sea, ramp_s=5.0)
        s.advance_to(2.0)
    return sim, steered


@pytest.mark.parametrize("steered", [False, True], ids=["ShipSimulation", "SteeredShipSimulation"])
def test_fuzz_the_simulation_api(api_sims, steered):
    sim = api_sims[steered]
    surface = f"simulation API ({type(sim).__name__})"
    tally = fc.Tally()
    for label, call, needles in fa.api_cases(np.random.default_rng(2027 + steered), 150, steered):
        outcome, detail = fa.run_api(sim, call, needles)
        tally.add(surface, label, outcome, detail)
    _assert_clean(tally)
    assert tally.counts[surface]["clear"] >= 100 and tally.counts[surface]["accepted"] >= 20
    assert math.isfinite(sim.outputs().north)


@pytest.mark.parametrize("call, needle", [
    (lambda s: s.advance_to(1e300), "target time 1e\\+300 s is 2e\\+301 time steps"),
    (lambda s: s.set_heading(1e300), "heading = 1e\\+300 deg is beyond"),
    (lambda s: s.set_waves(__import__("hydro.timedomain.simulation", fromlist=["x"]).RegularWaveSpec(
        1.0, 10.0, 1e300)), "wave direction = 1e\\+300 deg"),
    (lambda s: s.set_drift(10**400), "drift angle beta0 must be finite, got an integer of 401 digits"),
    (lambda s: s.imu(turn_rate=1e300), "turn rate 1e\\+300 rad/s is beyond"),
    (lambda s: type(s)(s.tables, s.memory, fn_index=math.inf), "fn_index = inf must be an integer"),
    (lambda s: type(s)(s.tables, s.memory, fn_index=-3), "fn_index = -3 must be an integer in \\[0, 0\\]"),
])
def test_simulation_api_reproducers(api_sims, call, needle):
    """Reproducers: advance_to(1e300) looped for ever; a heading or wave direction of 1e300 deg was accepted
    (no significant digit left in sin/cos); an integer beyond the float range and a non-integer or negative
    fn_index raised OverflowError/IndexError; imu(turn_rate=1e300) returned NaN."""
    from hydro.timedomain.simulation import InputError

    sim = api_sims[0]
    before = fa._snapshot(sim)
    with fc.time_bound(10), pytest.raises(InputError if "fn_index" in needle else ValueError, match=needle):
        call(sim)
    assert fa._same(before, fa._snapshot(sim))


def test_a_refused_advance_during_a_cross_fade_leaves_the_time_unchanged(small_table_path):
    """Reproducer: advance_to beyond the step budget during a sea-state cross-fade first advanced to the fade's
    end, then refused: the model time had moved."""
    from hydro.timedomain.simulation import RegularWaveSpec, ShipSimulation

    sim = ShipSimulation.from_file(small_table_path)
    sim.set_waves(RegularWaveSpec(1.0, 10.0, 90.0), ramp_s=0.0)
    sim.set_waves(RegularWaveSpec(0.5, 9.0, 90.0), ramp_s=20.0)   # a cross-fade until t = 20 s
    with pytest.raises(ValueError, match="target time 1e\\+09 s"):
        sim.advance_to(1e9)
    assert sim.t == 0.0 and sim._fade_end == 20.0


@pytest.mark.parametrize("change, needle", [
    (lambda x: x.__setitem__(6, 1e300), "roll rate p must be within"),      # p = 1e300 stepped to NaN
    (lambda x: x.__setitem__(2, 10**400), "state must be 10 real numbers"),  # OverflowError
    (lambda x: x.__setitem__(3, "abc"), "state must be 10 real numbers"),    # numpy's own message
    (lambda x: x.__setitem__(5, 1e300), "heading psi must be within"),       # accepted, then every step failed
    (lambda x: x.__setitem__(8, 2.0), "rudder angle delta must be within"),
])
def test_steered_hold_state_reproducers(api_sims, change, needle):
    """Reproducers: hold_mean_course took a roll rate of 1e300 (NaN at the next step), a heading of 1e300 rad
    (accepted, then every step failed), and raised OverflowError or an unnamed ValueError for other values."""
    steered = api_sims[1]
    x = [float(c) for c in steered.state]
    change(x)
    before = fa._snapshot(steered)
    with pytest.raises(ValueError, match=needle):
        steered.hold_mean_course(x)
    assert fa._same(before, fa._snapshot(steered))


def test_a_shaft_speed_without_headway_is_refused_by_name(api_sims):
    """Reproducer: rpm = 1e-300 (n^2 underflows) built a ship at rest that failed with 'surge velocity u must be
    > 0' naming no input."""
    steered = api_sims[1]
    with pytest.raises(ValueError, match="shaft speed rpm = 1e-300 gives no headway"):
        fa._construct(steered, rpm=1e-300)


# ------------------------------------------------------------------------------------------ FMU
@pytest.fixture(scope="module")
def fmu_host(fmu_path, tmp_path_factory):
    """One instance of the session's FMU (small table) for every FMU case of this file (fmi2Reset between)."""
    pytest.importorskip("fmpy")
    from fmpy import extract, read_model_description

    md = read_model_description(fmu_path)
    host = fa.FmuHost(md, extract(fmu_path, unzipdir=str(tmp_path_factory.mktemp("fuzz_fmu"))))
    yield host
    host.close()


@pytest.mark.parametrize("steering_mode", [0, 1])
def test_fuzz_the_fmu_inputs_and_step_sizes(fmu_host, steering_mode):
    rng = np.random.default_rng(31 + steering_mode)
    tally = fc.Tally()
    fmu_host.start({"steering_mode": steering_mode}, fa.GOOD_INPUTS)
    assert fmu_host.step()[0] == fa.FMI_OK
    for label, name, value in fa.fmu_input_cases(rng, 40, fmu_host.md):
        outcome, detail = fa.run_fmu_input(fmu_host, name, value,
                                           saturated=("rudder_command", "propeller_rpm_command"))
        tally.add(f"FMU inputs (steering_mode {steering_mode})", label, outcome, detail)
    for label, dt, offset, h in fa.fmu_step_cases(rng, 8):
        tally.add("FMU step sizes", label, *fa.run_fmu_step(fmu_host, dt, offset, h, steering_mode))
    _assert_clean(tally)
    assert tally.counts[f"FMU inputs (steering_mode {steering_mode})"]["clear"] >= 25


def test_fuzz_the_fmu_parameters_and_calling_sequences(fmu_host):
    rng = np.random.default_rng(37)
    tally = fc.Tally()
    for label, name, parameters in fa.fmu_parameter_cases(rng, 16, fmu_host.md):
        tally.add("FMU parameters", label, *fa.run_fmu_parameters(fmu_host, name, parameters))
    for calls in fa.fmu_sequence_cases(rng, 16):
        tally.add("FMU calling sequences", " ".join(calls), *fa.run_fmu_sequence(fmu_host, calls, int(rng.integers(2))))
    _assert_clean(tally)


def test_an_hs_that_underflows_the_spectrum_is_refused_naming_wave_hs(fmu_host):
    """Reproducer: wave_hs = 1e-300 was refused with 'the spectrum has no energy', naming no input."""
    fmu_host.start({}, dict(fa.GOOD_INPUTS, wave_hs=1e-300))
    status, errors = fmu_host.step()
    assert status == fa.FMI_DISCARD and "wave_hs = 1e-300" in errors[-1] and "hs = 1e-300 m" in errors[-1]


@pytest.mark.parametrize("mode, value, words", [(0, -1e-9, "following shaft_speed0"),
                                                (1, 1e-300, "shaft_speed0 = 1e-300 rpm: shaft speed rpm")])
def test_bad_initial_shaft_speeds_are_refused_naming_shaft_speed0(fmu_host, mode, value, words):
    """Reproducers: shaft_speed0 = -1e-9 (steering_mode 0) was refused as 'propeller_rpm_command', and 1e-300
    (steering_mode 1) as 'shaft speed rpm ... no headway', neither naming shaft_speed0."""
    n = len(fmu_host.messages)
    fmu_host.start({"steering_mode": mode, "shaft_speed0": value}, fa.GOOD_INPUTS)
    status, _ = fmu_host.step()
    errors = [m for s, m in fmu_host.messages[n:] if s >= 3]
    assert status == fa.FMI_DISCARD and any(words in e for e in errors), errors
