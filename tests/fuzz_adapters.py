"""Generated bad inputs for the simulation API (ShipSimulation, SteeredShipSimulation after their memory fit), the
FMU (fmu/ship_motions.py through fmpy's FMU2Slave) and the ROS 2 node (ros2_node/node.py, driven in process), with
the runners that throw them under a time bound. The outcome classes are those of tests/fuzz_cases.py, read for a
stateful surface:

    clear      refused through the surface's channel with a message naming the input (API: a ValueError subclass;
               FMU: fmi2Discard/fmi2Error with an fmi2Error log line; node: a logged rejection or an unsuccessful
               SetParametersResult; node start-up: NodeConfigError or rclpy's parameter exception)
    accepted   valid after all (or saturated, where that is documented) and the next step is finite
    unclear    refused, but the message does not name the input (or a call the FMI state machine allows refused)
    traceback  any other exception escaped (FMU: fmi2Fatal or an fmpy error other than a refused status)
    hang       the time bound was exceeded
    silent_nan accepted, and the outputs after the next step hold NaN or inf
    loss       refused, but the state changed (model time, state vector, applied inputs), or the next valid step
               failed: the last good state was not kept

Shared by tests/test_fuzz_adapters.py (asserts) and bench/fuzz_report.py (prints the rows of docs/robustness.md).
Every case is drawn from a seeded numpy generator.
"""

from __future__ import annotations

import math
import time
import traceback

import numpy as np

from fuzz_cases import _Timeout, time_bound

#: values thrown at every numeric input (Python objects: the API receives them as they are)
API_BAD = [math.nan, math.inf, -math.inf, 1e300, -1e300, 1e-300, -3.0, 0.0, "abc", None, True, 10**400,
           np.float64(np.nan), [1.0, 2.0], complex(1.0, 1.0)]


def _finite_outputs(o) -> bool:
    names = ("north", "east", "down", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r", "wave_elevation")
    return all(math.isfinite(float(getattr(o, n))) for n in names)


# ---------------------------------------------------------------------------------------------- simulation API
def _snapshot(sim):
    """What a refused call must leave as it was: time, state vectors, course, sea state, commands."""
    from hydro.coupled import SteeredShipSimulation

    def one(s):
        m = s.model
        return (m.t, m.state.copy(), m.heading, m.beta0, m.north, m.east, m.course_speed, s.spec, id(s._sea),
                s._fade_end)

    if isinstance(sim, SteeredShipSimulation):
        return (sim.t, sim.state.copy(), sim.command.copy(), [one(s) for s in sim.wave_models])
    return one(sim)


def _same(a, b) -> bool:
    if isinstance(a, (tuple, list)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        return np.array_equal(a, b)
    return a == b or (a != a and b != b)


def _wave_spec_case(rng, steered):
    """A wave spec (or a wrong object) with one field set to a bad value; (label, spec, ramp_s, needles)."""
    from hydro.timedomain.simulation import IrregularSeaSpec, RegularWaveSpec

    v = API_BAD[int(rng.integers(len(API_BAD)))]
    kind = rng.choice(["regular", "irregular", "ramp", "object"])
    if kind == "regular":
        field = str(rng.choice(["amplitude", "period", "direction_deg", "phase"]))
        base = dict(amplitude=1.0, period=10.0, direction_deg=90.0, phase=0.0)
        base[field] = v
        needle = {"direction_deg": "direction"}.get(field, field)
        return f"RegularWaveSpec({field}={v!r})", RegularWaveSpec(**base), 30.0, [needle]
    if kind == "irregular":
        field = str(rng.choice(["hs", "tp", "direction_deg", "gamma", "spreading_s", "n_frequencies",
                                "n_directions", "seed", "spectrum"]))
        base = dict(hs=2.0, tp=10.0, direction_deg=270.0, spectrum="jonswap", gamma=3.3, spreading_s=4.0,
                    n_frequencies=60, n_directions=5, seed=3)
        base[field] = v
        needle = {"direction_deg": "direction", "spreading_s": "spreading", "tp": "peak period"}.get(field, field)
        return f"IrregularSeaSpec({field}={v!r})", IrregularSeaSpec(**base), 30.0, [needle]
    if kind == "ramp":
        return f"set_waves(ramp_s={v!r})", RegularWaveSpec(1.0, 10.0, 90.0), v, ["ramp"]
    return f"set_waves({v!r})", v, 30.0, ["waves"]


def api_cases(rng, n, steered=False):
    """n (label, call, needles): call(sim) makes one call of the simulation API with one bad input."""
    cases = []
    for _ in range(n):
        v = API_BAD[int(rng.integers(len(API_BAD)))]
        ops = ["waves", "waves", "waves", "advance_to", "advance_to", "constructor"]
        ops += ["rudder", "rpm", "hold", "run"] if steered else ["heading", "drift", "imu"]
        op = str(rng.choice(ops))
        if op == "waves":
            label, spec, ramp, needles = _wave_spec_case(rng, steered)
            cases.append((label, lambda s, spec=spec, ramp=ramp: s.set_waves(spec, ramp_s=ramp), needles))
        elif op == "advance_to":
            how = str(rng.choice(["value", "before", "far", "tiny", "valid"]))
            if how == "value":
                cases.append((f"advance_to({v!r})", lambda s, v=v: s.advance_to(v), ["time"]))
            else:
                dt = {"before": -1.0, "far": 1e9, "tiny": 1e-300, "valid": 0.37}[how]
                cases.append((f"advance_to(t {dt:+g})", lambda s, dt=dt: s.advance_to(s.t + dt), ["time"]))
        elif op == "constructor":
            keys = (["dt", "heading_deg", "rpm", "north", "east"] if steered else
                    ["dt", "heading_deg", "beta0_deg", "north", "east", "fn_index"])
            key = str(rng.choice(keys))
            needles = {"dt": ["dt", "time step"], "heading_deg": ["heading"], "beta0_deg": ["beta0", "drift"],
                       "rpm": ["rpm"], "north": ["north"], "east": ["east"], "fn_index": ["fn_index"]}[key]
            if steered and key == "rpm" and v is None:
                v = math.nan  # rpm=None is the documented default (the straight run at the table's speed)
            cases.append((f"constructor({key}={v!r})", lambda s, key=key, v=v: _construct(s, **{key: v}), needles))
        elif op == "heading":
            cases.append((f"set_heading({v!r})", lambda s, v=v: s.set_heading(v), ["heading"]))
        elif op == "drift":
            cases.append((f"set_drift({v!r})", lambda s, v=v: s.set_drift(v), ["drift"]))
        elif op == "imu":
            cases.append((f"imu(turn_rate={v!r})", lambda s, v=v: s.imu(turn_rate=v), ["turn rate"]))
        elif op == "rudder":
            cases.append((f"set_rudder({v!r})", lambda s, v=v: s.set_rudder(v), ["rudder"]))
        elif op == "rpm":
            cases.append((f"set_rpm({v!r})", lambda s, v=v: s.set_rpm(v), ["shaft-speed", "rpm"]))
        elif op == "hold":
            k = int(rng.integers(10))
            cases.append((f"hold_mean_course(state[{k}]={v!r})", lambda s, k=k, v=v: _hold(s, k, v), ["state"]))
        else:
            cases.append((f"run(duration={v!r})", lambda s, v=v: s.run(v), ["duration"]))
    return cases


def _construct(sim, **kw):
    """A new simulation like sim with one constructor argument changed (the memory fit is reused)."""
    from hydro.coupled import SteeredShipSimulation
    from hydro.timedomain.simulation import ShipSimulation

    if isinstance(sim, SteeredShipSimulation):
        return SteeredShipSimulation(sim.tables, [s.memory for s in sim.wave_models], sim.manoeuvring.coeffs, **kw)
    return ShipSimulation(sim.tables, sim.memory, **kw)


def _hold(sim, k, v):
    """Hold the mean course at the present state with component k set to v, step once while held, then go back
    to the state before and release it (the following cases steer freely); returns the held step's outputs."""
    x0 = sim.state.copy()
    x = [float(c) for c in x0]
    x[k] = v
    sim.hold_mean_course(x)
    o = sim.advance_to(sim.t + sim.dt)
    sim.hold_mean_course(x0)
    sim.release_mean_course()
    return o


def run_api(sim, call, needles, seconds=20.0):
    """One API case on sim: a refusal must be a ValueError naming the input that leaves the state as it was; an
    accepted call (or a new simulation it returns) must step on to finite outputs. Either way the next step of
    sim is valid and finite. Returns (outcome, detail)."""
    from hydro.coupled import SteeredShipSimulation

    before = _snapshot(sim)
    t0 = time.perf_counter()
    result = None
    try:
        with time_bound(seconds):
            result = call(sim)
    except _Timeout:
        return "hang", f"over {seconds:g} s"
    except ValueError as exc:
        if not _same(before, _snapshot(sim)):
            return "loss", f"refused ({exc}) but the state changed"
        named = any(n.lower() in str(exc).lower() for n in needles)
        outcome, detail = ("clear" if named else "unclear"), f"{type(exc).__name__}: {exc}"
    except BaseException as exc:  # noqa: BLE001 - that is what is being counted
        return "traceback", "".join(traceback.format_exception(exc))
    else:
        outcome, detail = "accepted", f"{time.perf_counter() - t0:.2f} s"
        if isinstance(result, (SteeredShipSimulation,)) or type(result).__name__ == "ShipSimulation":
            try:
                if not _finite_outputs(result.advance_to(result.t + result.dt)):
                    return "silent_nan", "a simulation built with the value steps to non-finite outputs"
            except Exception as exc:  # noqa: BLE001
                return "traceback", f"a simulation built with the value fails its first step: {exc!r}"
        elif hasattr(result, "wave_elevation") and not _finite_outputs(result):
            return "silent_nan", f"outputs {result}"
        elif type(result).__name__ == "ImuOutputs":
            vals = [*result.orientation, *result.angular_velocity, *result.linear_acceleration]
            if not all(math.isfinite(x) for x in vals):
                return "silent_nan", f"imu outputs {vals}"
    try:  # the run goes on from here: one more step, finite
        with time_bound(seconds):
            o = sim.advance_to(sim.t + sim.dt)
    except _Timeout:
        return "hang", "the next step ran over the time bound"
    except Exception as exc:  # noqa: BLE001
        return "loss", f"{detail}; the next step failed: {exc!r}"
    if not _finite_outputs(o):
        return ("silent_nan" if outcome == "accepted" else "loss"), f"{detail}; non-finite outputs after it"
    return outcome, detail
