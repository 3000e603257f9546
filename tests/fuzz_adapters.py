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


# ---------------------------------------------------------------------------------------------- FMU (fmpy)
class FmuHost:
    """One FMU instance through fmpy's FMU2Slave with a logger recording (status, message)."""

    def __init__(self, md, unzipdir, name="fuzz"):
        import fmpy
        from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

        self.md = md
        self.var = {v.name: v for v in md.modelVariables}
        self.outputs_vr = [v.valueReference for v in md.modelVariables if v.causality == "output"]
        self.messages = []
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(lambda env, inst, status, cat, msg: self.messages.append(
            (status, (msg or b"").decode())))
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
        self._cb = cb
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate(callbacks=cb, loggingOn=True)
        self.t = 0.0

    def set(self, name, value):
        v = self.var[name]
        if v.type == "Integer":
            self.fmu.setInteger([v.valueReference], [int(value)])
        else:
            self.fmu.setReal([v.valueReference], [float(value)])

    def get(self, name):
        v = self.var[name]
        return (self.fmu.getInteger if v.type == "Integer" else self.fmu.getReal)([v.valueReference])[0]

    def outputs(self):
        return np.array(self.fmu.getReal(self.outputs_vr))

    def start(self, parameters=None, inputs=None):
        self.fmu.reset()
        self.fmu.setupExperiment(startTime=0.0)
        for k, v in (parameters or {}).items():
            self.set(k, v)
        self.fmu.enterInitializationMode()
        for k, v in (inputs or {}).items():
            self.set(k, v)
        self.fmu.exitInitializationMode()
        self.t = 0.0

    def step(self, h=0.05):
        """doStep(t, h): (status, new error messages); t advances only on fmi2OK."""
        from fmpy.fmi1 import FMICallException

        n = len(self.messages)
        try:
            self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
            status = 0
            self.t += h
        except FMICallException as exc:
            status = exc.status
        return status, [m for s, m in self.messages[n:] if s >= 3]   # fmi2Error, fmi2Fatal

    def close(self):
        try:
            self.fmu.terminate()
        except Exception:  # noqa: BLE001 - already terminated or dead
            pass
        self.fmu.freeInstance()


FMI_OK, FMI_WARNING, FMI_DISCARD, FMI_ERROR, FMI_FATAL = range(5)
GOOD_INPUTS = dict(drift_angle=math.radians(-3.0), heading=math.radians(10.0), wave_mode=2, wave_hs=2.0,
                   wave_tp=10.0, wave_direction=math.radians(270.0))


def _beyond(var, rng):
    """Values beyond a variable's declared range, its sign flipped, and the non-finite ones."""
    lo = float(var.min) if var.min is not None else None
    hi = float(var.max) if var.max is not None else None
    vals = [math.nan, math.inf, -math.inf, 1e300, -1e300, 1e-300, -3.0, 0.0]
    if hi is not None:
        vals += [hi * (1 + 1e-6) + 1e-9, hi * 10 + 1]
    if lo is not None:
        vals += [lo - abs(lo) * 1e-6 - 1e-9]
    return vals[int(rng.integers(len(vals)))]


def fmu_input_cases(rng, n, md):
    """n (label, name, value): one input set to a bad value for one doStep."""
    inputs = [v for v in md.modelVariables if v.causality == "input"]
    out = []
    for _ in range(n):
        var = inputs[int(rng.integers(len(inputs)))]
        if var.type == "Integer":
            value = [-1, 4, 7, 2**31 - 1, -2**31][int(rng.integers(5))]
        else:
            value = _beyond(var, rng)
        out.append((f"{var.name}={value!r}", var.name, value))
    return out


def run_fmu_input(host, name, value, saturated=()):
    """Set one input, doStep: a refusal (fmi2Discard, a logged fmi2Error naming the input, outputs unchanged), or
    for the saturated inputs an accepted step with finite outputs; then the good value back and a good step."""
    good = host.get(name)
    before = host.outputs()
    t0 = time.perf_counter()
    try:
        host.set(name, value)
        status, errors = host.step()
    except Exception as exc:  # noqa: BLE001 - fmpy raises FMICallException only for a status: anything else
        return "traceback", repr(exc)
    if time.perf_counter() - t0 > 20.0:
        return "hang", "doStep over 20 s"
    if status == FMI_FATAL:
        return "traceback", f"fmi2Fatal: {errors}"
    if status == FMI_OK:
        outcome = "accepted" if np.all(np.isfinite(host.outputs())) else "silent_nan"
        detail = "saturated" if name in saturated else "accepted"
    else:
        if not np.array_equal(host.outputs(), before, equal_nan=True):
            return "loss", f"refused (status {status}) but the outputs changed"
        named = bool(errors) and name in errors[-1]
        outcome, detail = ("clear" if named else "unclear"), (errors[-1] if errors else "no fmi2Error logged")
    host.set(name, good)
    status, errors = host.step()
    if status != FMI_OK or not np.all(np.isfinite(host.outputs())):
        return "loss", f"{detail}; the next good step: status {status} {errors}"
    return outcome, detail


def fmu_step_cases(rng, n):
    """n (label, dt_parameter, communication point offset, step size) of bad doStep arguments."""
    out = []
    for _ in range(n):
        how = str(rng.choice(["h", "h", "point", "bound"]))
        if how == "h":
            h = [math.nan, math.inf, -math.inf, -1.0, -1e-300, 1e300, 1e7, 0.0, 1e-300][int(rng.integers(9))]
            out.append((f"doStep(h={h!r})", 0.05, 0.0, h))
        elif how == "point":
            off = [math.nan, math.inf, 1.0, -0.05, 1e300][int(rng.integers(5))]
            out.append((f"doStep(t + {off!r})", 0.05, off, 0.05))
        else:  # beyond the internal step bound at a tiny dt
            dt = [1e-6, 1e-9, 1e-300][int(rng.integers(3))]
            out.append((f"dt={dt:g}, doStep(h=1)", dt, 0.0, 1.0))
    return out


def run_fmu_step(host, dt, offset, h, steering_mode):
    """A doStep with bad arguments on a fresh initialisation: fmi2Discard with a logged error (clear), or fmi2OK
    with finite outputs for what is valid (h = 0, tiny h); then a good step from the model's time."""
    host.start({"dt": dt, "steering_mode": steering_mode}, GOOD_INPUTS)
    if host.step()[0] != FMI_OK and dt == 0.05:
        return "loss", "the first good step failed"
    before = host.outputs()
    n = len(host.messages)
    from fmpy.fmi1 import FMICallException

    t0 = time.perf_counter()
    try:
        host.fmu.doStep(currentCommunicationPoint=host.t + offset, communicationStepSize=h)
        status = FMI_OK
    except FMICallException as exc:
        status = exc.status
    except Exception as exc:  # noqa: BLE001
        return "traceback", repr(exc)
    if time.perf_counter() - t0 > 20.0:
        return "hang", "doStep over 20 s"
    errors = [m for s, m in host.messages[n:] if s >= 3]
    if status == FMI_FATAL:
        return "traceback", f"fmi2Fatal: {errors}"
    if status == FMI_OK:
        if not np.all(np.isfinite(host.outputs())):
            return "silent_nan", "fmi2OK with non-finite outputs"
        return "accepted", f"h = {h!r} accepted"
    if not np.array_equal(host.outputs(), before, equal_nan=True):
        return "loss", "refused but the outputs changed"
    text = errors[-1] if errors else ""
    named = any(k in text for k in ("h =", "communication", "internal steps", "t ="))
    if dt < 1e-3:   # the step bound: the message names dt
        named = named and "dt =" in text
    return ("clear" if named else "unclear"), text or "no fmi2Error logged"


def fmu_parameter_cases(rng, n, md):
    """n (label, parameters): one parameter set to a bad value before initialisation."""
    params = [v for v in md.modelVariables if v.causality == "parameter"]
    out = []
    for _ in range(n):
        var = params[int(rng.integers(len(params)))]
        mode = int(rng.integers(2))
        if var.type == "Integer":
            value = [-1, 2, 2**31 - 1, -2**31, 0, 5001, 102][int(rng.integers(7))]
        else:
            value = _beyond(var, rng)
        p = {"steering_mode": mode, var.name: value} if var.name != "steering_mode" else {var.name: value}
        out.append((f"steering_mode={p.get('steering_mode')}, {var.name}={value!r}", var.name, p))
    return out


def run_fmu_parameters(host, name, parameters):
    """Initialise with the parameters and step: a logged fmi2Error naming the parameter and fmi2Discard at the
    step (clear), or an accepted value whose steps give finite outputs."""
    n = len(host.messages)
    t0 = time.perf_counter()
    try:
        host.start(parameters, GOOD_INPUTS)
        status, errors = host.step()
        if status == FMI_OK:
            status, errors = host.step(1.0)
    except Exception as exc:  # noqa: BLE001
        return "traceback", repr(exc)
    if time.perf_counter() - t0 > 20.0:
        return "hang", "over 20 s"
    errors = [m for s, m in host.messages[n:] if s >= 3]
    if status == FMI_FATAL:
        return "traceback", f"fmi2Fatal: {errors}"
    if status == FMI_OK:
        return ("accepted" if np.all(np.isfinite(host.outputs())) else "silent_nan"), "accepted"
    named = any(name in e for e in errors)
    return ("clear" if named else "unclear"), (errors[0] if errors else "no fmi2Error logged")


# the FMI 2.0 co-simulation state machine (the standard's figure, as far as these calls go): state -> call ->
# next state; a call not listed for a state is refused (logged; doStep returns fmi2Discard)
FMI_CALLS = ("setup", "enter", "exit", "step", "terminate", "reset", "set_input", "set_parameter", "set_output")
_FSM = {
    "instantiated": {"setup": "instantiated", "enter": "init", "reset": "instantiated", "set_input": "instantiated",
                     "set_parameter": "instantiated", "terminate": None, "step": None, "exit": None},
    "init": {"exit": "stepping", "reset": "instantiated", "set_input": "init", "set_parameter": "init"},
    "stepping": {"step": "stepping", "terminate": "terminated", "reset": "instantiated", "set_input": "stepping"},
    "terminated": {"reset": "instantiated"},
}


def fmu_sequence_cases(rng, n, length=8):
    """n random call sequences (tuples of FMI_CALLS)."""
    return [tuple(str(c) for c in rng.choice(FMI_CALLS, size=length)) for _ in range(n)]


def run_fmu_sequence(host, calls, steering_mode=0):
    """Drive the calls from a fresh fmi2Reset; each call the state machine forbids must be logged with fmi2Error
    naming the call (doStep: fmi2Discard), each allowed one must succeed (doStep: fmi2OK with finite outputs,
    unless a refused call before it is reported once, as fmu/README.md documents)."""
    from fmpy.fmi1 import FMICallException

    host.fmu.reset()
    state, t, pending = "instantiated", 0.0, False
    names = {"setup": "fmi2SetupExperiment", "enter": "fmi2EnterInitializationMode",
             "exit": "fmi2ExitInitializationMode", "step": "fmi2DoStep", "terminate": "fmi2Terminate"}
    refused = 0
    t0 = time.perf_counter()
    for call in calls:
        allowed = call in _FSM[state] and _FSM[state][call] is not None
        n = len(host.messages)
        status = FMI_OK
        try:
            if call == "step":
                try:
                    host.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=0.05)
                except FMICallException as exc:
                    status = exc.status
            elif call == "set_input":
                host.set("drift_angle", math.radians(-2.0))
            elif call == "set_parameter":
                host.set("steering_mode", steering_mode)
            elif call == "set_output":
                host.set("north", 5.0)
            elif call == "setup":
                host.fmu.setupExperiment(startTime=0.0)
            elif call == "enter":
                host.fmu.enterInitializationMode()
            elif call == "exit":
                host.fmu.exitInitializationMode()
            elif call == "terminate":
                host.fmu.terminate()
            else:
                host.fmu.reset()
        except Exception as exc:  # noqa: BLE001 - fmpy raises for a non-OK status of the other calls
            return "traceback", f"{calls}: {call}: {exc!r}"
        if time.perf_counter() - t0 > 20.0:
            return "hang", f"{calls}: over 20 s"
        errors = [m for s, m in host.messages[n:] if s >= 3]
        if status == FMI_FATAL:
            return "traceback", f"{calls}: {call}: fmi2Fatal {errors}"
        if call == "set_output":
            allowed = False
        if allowed:
            if call == "step":
                if status != FMI_OK and not pending:
                    return "unclear", f"{calls}: an allowed doStep refused: {errors}"
                if status == FMI_OK:
                    if not np.all(np.isfinite(host.outputs())):
                        return "silent_nan", f"{calls}: fmi2OK with non-finite outputs"
                    t += 0.05
                pending = False
            if call == "reset":
                t, pending = 0.0, False
            elif call in ("enter",):
                t = 0.0
            state = _FSM[state][call]
        else:
            refused += 1
            label = "'north'" if call == "set_output" else names.get(call, "")
            if call == "set_parameter":
                label = "'steering_mode'"
            if call == "set_input":
                label = "'drift_angle'"
            if not errors or label not in errors[-1]:
                return "unclear", f"{calls}: {call} in {state} not refused by name: {errors}"
            if call == "step" and status not in (FMI_DISCARD, FMI_ERROR):
                return "unclear", f"{calls}: doStep in {state} returned {status}"
            if call != "step":
                pending = True   # reported once, at the next doStep in the stepping state
    return ("clear" if refused else "accepted"), f"{calls}: {refused} refused"
