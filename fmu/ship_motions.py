"""FMI 2.0 co-simulation slave (pythonfmu) of the ship motion model, no physics here: steering_mode 0 drives
hydro.timedomain.simulation.ShipSimulation with a prescribed drift angle and heading, steering_mode 1 drives
hydro.coupled.SteeredShipSimulation (the manoeuvring model steered by rudder and shaft-speed commands, with the
wave-frequency motion riding on it). fmu/build.py copies this file into the FMU's resources/ folder together with the
table (resources/ship_tables.npz), a copy of the pure-Python `hydro` package (resources/hydro) and a record of the
build environment (resources/build_environment.json): see fmu/README.md, "Where it runs".

Conventions (Open Simulation Platform vessel models): position north/east/down in the earth frame NED [m], Euler
angles roll/pitch/yaw [rad] (yaw clockwise from north), body velocities u/v/w in FRD (x forward, y starboard, z down)
[m/s], body rates p/q/r [rad/s]. Every angle of the interface is in rad (displayed in deg by tools that read the unit
definitions). Wave directions are compass directions the waves come FROM. Rudder angle + turns to starboard, shaft
speed in rpm (>= 0). See fmu/README.md for the variable table.

Error behaviour: pythonfmu 0.7 turns any Python exception into fmi2Fatal and drops the Python object of the instance,
and only fmi2DoStep can return a non-OK status (fmi2Discard, by returning False). So nothing here raises into the C
layer. A bad input, a call out of the FMI 2.0 calling sequence or a step beyond MAX_INTERNAL_STEPS is logged with
status fmi2Error (category logStatusError) naming the call; fmi2DoStep then returns fmi2Discard and leaves the model
state, its time and the last accepted inputs unchanged (a call that cannot return a status itself - a setter, a
getter, fmi2ExitInitializationMode - makes the next fmi2DoStep return fmi2Discard once). fmi2Reset re-creates the
Python object (pythonfmu 0.7): parameters, inputs and state go back to their values after fmi2Instantiate.
Steering commands beyond the actuator limits are not refused but saturated by the library's actuator models (logged
with status fmi2Warning), as are the library's clamp warnings of the steered ship.
"""

from __future__ import annotations

import json
import math
import os
import platform
import sys
from operator import attrgetter

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Initial, Fmi2Status

TABLE_FILE = "ship_tables.npz"             # the table in the FMU's resources folder
BUILD_ENV_FILE = "build_environment.json"  # the build environment's record (fmu/build.py)
STEERING_FILE = "steering.json"            # the steered mode's record (steering_record, written at build time)
STEERING_COEFFICIENTS = "container_son_nomoto"  # the manoeuvring coefficient set of steering_mode 1 (hydro/data)
STEERING_MODES = {0: "prescribed drift angle and heading", 1: "steered by rudder and propeller"}
REQUIRED_MODULES = ("numpy", "scipy")      # what the bundled hydro package imports besides the standard library

# a change of the drift angle re-discretises the model (~2 ms); hosts that interpolate a constant input (fmpy does)
# jitter it by one ulp, so changes below this are ignored [deg]
DRIFT_DEADBAND_DEG = 1e-9

# the most internal steps of dt one fmi2DoStep may take (~3 s of computing at ~30 us per step): a longer
# communication step (e.g. doStep(0, 1e7) at dt = 0.05 s) is refused with fmi2Discard instead of hanging the host
MAX_INTERNAL_STEPS = 100_000

WAVE_MODES = {0: "calm", 1: "regular", 2: "JONSWAP", 3: "Pierson-Moskowitz"}

# limits of the inputs that do not depend on the table (fmu/README.md gives the reasons): name -> (min, max)
TWO_PI = 2.0 * math.pi
HEADING_LIMIT = 1000.0 * TWO_PI       # not wrapped; 1000 turns keep sin/cos accurate to 1e-12 rad
FIXED_INPUT_LIMITS = {
    "heading": (-HEADING_LIMIT, HEADING_LIMIT),
    "wave_mode": (0, 3),
    "wave_direction": (-TWO_PI, TWO_PI),
    "wave_spreading": (0.0, 1000.0),  # s = 1000: directional spread ~2.6 deg; 0 is the long-crested sea
    "wave_gamma": (1.0, 10.0),
}
# the parameters' limits (the model's checks; FMI min/max are inclusive, so dt > 0 is declared as min 0);
# shaft_speed0's maximum is the coefficient set's (steering_limits)
PARAMETER_LIMITS = {
    "dt": (0.0, 1.0),
    "heading0": (-HEADING_LIMIT, HEADING_LIMIT),
    "seed": (0, 2**31 - 1),
    "n_frequencies": (1, 5000),
    "n_directions": (1, 101),
    "wave_ramp_time": (0.0, None),
    "steering_mode": (0, 1),
    "shaft_speed0": (0.0, None),
}
EXCLUSIVE_MIN = {"dt", "wave_hs"}     # declared min 0, but 0 itself is refused
TABLE_LIMITED = {"drift_angle", "wave_amplitude", "wave_period", "wave_hs", "wave_tp"}  # limits from the table
# the steering commands are not refused beyond their declared limits but saturated by the actuator models of
# hydro.manoeuvring (the rudder stops at +-rudder_max, the shaft speed at shaft_max_rpm); a negative shaft-speed
# command, NaN and inf are refused
SATURATED_INPUTS = {"rudder_command": ("min", "max"), "propeller_rpm_command": ("max",)}

# name -> (type, unit, default, description); the order is the value-reference order.
# unit None: dimensionless. Units and min/max are added to modelDescription.xml by fmu/build.py (pythonfmu 0.7
# declares neither).
PARAMETERS = {
    "dt": ("Real", "s", 0.05, "internal time step of the model (any communication step is sub-stepped exactly)"),
    "heading0": ("Real", "rad", 0.0, "initial heading, clockwise from north; the input 'heading' follows it "
                                     "until the host sets that input"),
    "north0": ("Real", "m", 0.0, "initial north position of the ship's origin (LCB on the waterline)"),
    "east0": ("Real", "m", 0.0, "initial east position"),
    "seed": ("Integer", None, 1, "random seed of the irregular sea's phases"),
    "n_frequencies": ("Integer", None, 200, "wave components (frequencies) of an irregular sea"),
    "n_directions": ("Integer", None, 15, "directions per frequency of a short-crested sea (wave_spreading > 0)"),
    "wave_ramp_time": ("Real", "s", 30.0, "ramp-up of the first sea state and cross-fade time of a change [s]"),
}
# the steered mode's variables: registered after all the others, so that the value references of the variables
# above stay what they were before the steered mode existed. The defaults 0.0 of shaft_speed0 and
# propeller_rpm_command are replaced at instantiation by the record's initial shaft speed (resources/steering.json)
STEERING_PARAMETERS = {
    "steering_mode": ("Integer", None, 0, "0: prescribed drift angle and heading (inputs drift_angle, heading); "
                                          "1: steered by rudder and propeller (inputs rudder_command, "
                                          "propeller_rpm_command)"),
    "shaft_speed0": ("Real", "rpm", 0.0, "initial shaft speed of steering_mode 1 (default: the straight run at the "
                                         "table's middle speed); the input propeller_rpm_command follows it until "
                                         "the host sets that input"),
}
INPUTS = {
    "drift_angle": ("Real", "rad", 0.0, "drift angle beta0 (V0 = -U beta0; negative: drifting to starboard)", True),
    "heading": ("Real", "rad", 0.0, "heading of the mean course, clockwise from north", True),
    "wave_mode": ("Integer", None, 0, "0 calm, 1 regular wave, 2 JONSWAP, 3 Pierson-Moskowitz", False),
    "wave_amplitude": ("Real", "m", 1.0, "regular wave amplitude", False),
    "wave_period": ("Real", "s", 10.0, "regular wave period", False),
    "wave_direction": ("Real", "rad", 0.0, "compass direction the waves come from (regular and irregular)", False),
    "wave_hs": ("Real", "m", 3.0, "significant wave height Hs (modes 2, 3)", False),
    "wave_tp": ("Real", "s", 10.0, "peak period Tp (modes 2, 3)", False),
    "wave_spreading": ("Real", None, 0.0, "cos-2s spreading exponent s; 0: long-crested", False),
    "wave_gamma": ("Real", None, 3.3, "JONSWAP peak enhancement gamma (mode 2)", False),
}
STEERING_INPUTS = {
    "rudder_command": ("Real", "rad", 0.0, "rudder angle command delta_c (+ turns to starboard), steering_mode 1; "
                                           "saturated at the rudder limit", True),
    "propeller_rpm_command": ("Real", "rpm", 0.0, "shaft speed command n_c (>= 0), steering_mode 1; saturated at "
                                                  "the shaft-speed limit", True),
}
OUTPUTS = {
    "north": ("m", "north position (NED) of the ship's origin"),
    "east": ("m", "east position (NED)"),
    "down": ("m", "down position (NED): heave"),
    "roll": ("rad", "roll angle"),
    "pitch": ("rad", "pitch angle"),
    "yaw": ("rad", "yaw angle: heading + wave-induced yaw, clockwise from north (not wrapped)"),
    "u": ("m/s", "surge velocity (body FRD)"),
    "v": ("m/s", "sway velocity (body FRD): drift V0 + wave-induced sway rate"),
    "w": ("m/s", "heave velocity (body FRD)"),
    "p": ("rad/s", "roll rate"),
    "q": ("rad/s", "pitch rate"),
    "r": ("rad/s", "yaw rate"),
    "wave_elevation": ("m", "wave elevation at the ship's origin (up positive)"),
}
# name -> (unit, description, attribute of hydro.coupled.SteeredOutputs)
STEERING_OUTPUTS = {
    "rudder_angle": ("rad", "rudder angle delta (+ turns to starboard); steering_mode 0: 0", "rudder_angle"),
    "shaft_speed": ("rpm", "shaft speed n; steering_mode 0: 0", "shaft_rpm"),
    "speed": ("m/s", "speed U = u of the mean course (steering_mode 0: the table's)", "speed"),
    "drift_angle_actual": ("rad", "drift angle beta0 of the mean course (V0 = -U beta0; steering_mode 1: of the "
                                  "manoeuvring model, steering_mode 0: the drift_angle input applied)",
                           "drift_angle"),
}
BASE_OUTPUTS = tuple(OUTPUTS)
WAVE_INPUTS = tuple(k for k in INPUTS if k.startswith("wave_"))
_output_values = attrgetter(*BASE_OUTPUTS)
_steered_values = attrgetter(*BASE_OUTPUTS, *(v[2] for v in STEERING_OUTPUTS.values()))
# every variable, in value-reference order within each causality
PARAMETERS.update(STEERING_PARAMETERS)
INPUTS.update(STEERING_INPUTS)
OUTPUTS.update({k: v[:2] for k, v in STEERING_OUTPUTS.items()})


def variable_units() -> dict:
    """name -> unit of every variable (None: dimensionless); used by fmu/build.py and fmu/README.md."""
    units = {k: v[1] for k, v in PARAMETERS.items()}
    units.update({k: v[1] for k, v in INPUTS.items()})
    units.update({k: v[0] for k, v in OUTPUTS.items()})
    return units


def platform_tag() -> str:
    """The interpreter's ABI and platform, e.g. 'cpython-311 linux x86_64': compiled packages (numpy, scipy) of
    one environment import only into an interpreter with the same tag."""
    return f"{sys.implementation.cache_tag} {sys.platform} {platform.machine()}"


def _import_model():
    """Import hydro.timedomain.simulation: from the host's environment if it has numpy and scipy, else from the build
    environment recorded next to this file (its site-packages appended to sys.path). Returns (module, None) or
    (None, the reason it cannot be imported); never raises (a failure here must not kill the host).

    The per-step kernels (hydro.compiled) run interpreted here unless the host's environment sets HYDRO_JIT=1: the
    host extracts the FMU's copy of the package afresh, numba's on-disk cache (keyed by the source files' time
    stamps) never hits there, and compiling would cost seconds at the first step of every instance."""
    if "hydro" not in sys.modules:
        os.environ.setdefault("HYDRO_JIT", "0")
    try:
        from hydro.timedomain import simulation
        return simulation, None
    except ImportError as exc:
        first = f"{type(exc).__name__}: {exc}"
    here = os.path.dirname(os.path.abspath(__file__))
    record = os.path.join(here, BUILD_ENV_FILE)
    try:
        with open(record, encoding="utf-8") as fh:
            env = json.load(fh)
        paths = [str(p) for p in env["site_packages"]]
        tag = str(env["platform_tag"])
    except (OSError, ValueError, KeyError, TypeError) as exc:
        return None, f"cannot import the model ({first}); no usable build-environment record {record!r} ({exc})"
    host = f"this host runs Python {platform.python_version()} ({sys.executable}, {platform_tag()})"
    if tag != platform_tag():
        return None, (f"cannot import the model ({first}); the FMU was built with {tag} "
                      f"(Python {env.get('python_version', '?')}), {host}: run it with the same Python minor version "
                      f"and platform, or install {', '.join(REQUIRED_MODULES)} into the host's environment")
    missing = [p for p in paths if not os.path.isdir(p)]
    if missing:
        return None, (f"cannot import the model ({first}); the build environment's site-packages {missing} do not "
                      f"exist on this machine ({host}): rebuild the FMU here or install "
                      f"{', '.join(REQUIRED_MODULES)} into the host's environment")
    for p in paths:
        if p not in sys.path:
            sys.path.append(p)            # after the host's own paths: the host's packages keep precedence
    import importlib
    importlib.invalidate_caches()
    try:
        from hydro.timedomain import simulation
        return simulation, None
    except ImportError as exc:
        return None, (f"cannot import the model ({first}), nor with the build environment's site-packages {paths} "
                      f"({type(exc).__name__}: {exc}); {host}")


_MODEL, IMPORT_ERROR = _import_model()
_COUPLED = None
if IMPORT_ERROR is None:   # the same paths as hydro.timedomain.simulation: the steered ship and its coefficients
    try:
        from hydro import coupled as _COUPLED
        from hydro.manoeuvring import load_coefficients as _load_coefficients
    except ImportError as exc:  # pragma: no cover - the bundled package is complete
        _MODEL, IMPORT_ERROR = None, f"cannot import hydro.coupled ({type(exc).__name__}: {exc})"


def steering_record(tables_path) -> dict:
    """The steered mode's record for a table file (fmu/build.py writes it to resources/steering.json): the
    coefficient set, its actuator limits and the default initial shaft speed, i.e. the one SteeredShipSimulation
    takes when given rpm=None (the straight run at the table's middle speed). That needs the fluid-memory fit of
    every table speed, so it is computed once, at build time. If the table cannot be steered (e.g. a table without
    the ship's loading in its metadata), available is false and reason says why; the FMU's steering_mode 0 is not
    affected."""
    actuators = _load_coefficients(STEERING_COEFFICIENTS).actuators
    record = {"coefficients": STEERING_COEFFICIENTS, "rudder_max_rad": float(actuators.rudder_max),
              "shaft_max_rpm": float(actuators.shaft_max_rpm), "available": False, "reason": None,
              "initial_shaft_speed_rpm": None, "table_speeds_m_s": None}
    try:
        sim = _COUPLED.SteeredShipSimulation.from_file(os.fspath(tables_path), coefficients=STEERING_COEFFICIENTS)
    except (ValueError, KeyError, TypeError) as exc:  # InputError, CoefficientError, a table without the ship's loading
        record["reason"] = f"the table cannot be steered: {type(exc).__name__}: {exc}"
        return record
    a = sim.manoeuvring.actuators
    record.update(rudder_max_rad=float(a.rudder_max), shaft_max_rpm=float(a.shaft_max_rpm), available=True,
                  initial_shaft_speed_rpm=float(sim.outputs().shaft_rpm),
                  table_speeds_m_s=[float(u) for u in sim.speeds])
    return record


def read_steering_record(resources) -> dict:
    """The record of steering_record in an FMU's resources folder; a missing or unreadable one makes steering_mode
    1 unavailable (with the reason), never an error of the instance."""
    path = os.path.join(str(resources), STEERING_FILE)
    try:
        with open(path, encoding="utf-8") as fh:
            record = json.load(fh)
        rudder_max, shaft_max = float(record["rudder_max_rad"]), float(record["shaft_max_rpm"])
        rpm = record.get("initial_shaft_speed_rpm")
        available = bool(record["available"]) and rpm is not None
        return {"available": available, "reason": record.get("reason"), "rudder_max_rad": rudder_max,
                "shaft_max_rpm": shaft_max, "initial_shaft_speed_rpm": float(rpm) if available else 0.0,
                "coefficients": str(record.get("coefficients", STEERING_COEFFICIENTS))}
    except (OSError, ValueError, KeyError, TypeError) as exc:
        return {"available": False, "reason": f"no usable steering record {path!r} ({exc}): rebuild the FMU",
                "rudder_max_rad": math.inf, "shaft_max_rpm": math.inf, "initial_shaft_speed_rpm": 0.0,
                "coefficients": STEERING_COEFFICIENTS}


def steering_limits(record) -> dict:
    """name -> (min, max) of the steering inputs and of shaft_speed0, from a steering record: the rudder
    command +-rudder_max and the shaft speeds 0..shaft_max_rpm of the coefficient set (declared in
    modelDescription.xml; the commands beyond them are saturated, SATURATED_INPUTS)."""
    rmax, nmax = record["rudder_max_rad"], record["shaft_max_rpm"]
    return {"rudder_command": (-rmax, rmax), "propeller_rpm_command": (0.0, nmax), "shaft_speed0": (0.0, nmax)}


def input_limits(sim, steering=None) -> dict:
    """name -> (min, max) of every input for a ShipSimulation: the table's drift range and periods, the steepness
    limit at the longest period (the largest amplitude / Hs any period admits), FIXED_INPUT_LIMITS and the
    steering commands' limits of a steering record (steering_limits; none given: unbounded). The table bounds are
    moved inward by 1e-12 (relative) so that the declared values themselves are accepted."""
    shrink = 1.0 - 1e-12
    tlo, thi = sim.period_range
    tlo, thi = tlo / shrink, thi * shrink
    g = float(sim.tables.metadata["ship"]["g"])
    lam_max = g * thi**2 / TWO_PI                                  # the longest wave of the declared periods
    steep = _MODEL.MAX_STEEPNESS
    drift = math.radians(sim.max_drift_deg)
    limits = {
        "drift_angle": (-drift, drift),
        "wave_amplitude": (0.0, steep * lam_max / 2.0 * shrink),   # H/lambda <= 1/7 at the longest period
        "wave_period": (tlo, thi),
        "wave_hs": (0.0, steep * lam_max / 4.0 * shrink),          # 4 Hs / lambda_p <= 1/7 at the longest Tp
        "wave_tp": (tlo, thi),
    }
    limits.update(FIXED_INPUT_LIMITS)
    limits.update({k: (-math.inf, math.inf) for k in STEERING_INPUTS})
    if steering is not None:
        limits.update(steering_limits(steering))
    return {k: limits[k] for k in INPUTS}


class _Refused(Exception):
    """An input or call the slave refuses (logged with fmi2Error, fmi2DoStep returns fmi2Discard)."""


def _finite(name, value):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise _Refused(f"{name} = {value!r} is not a number") from None
    if not math.isfinite(v):
        raise _Refused(f"{name} = {v} must be finite")
    return v


# FMI 2.0 co-simulation states (the standard's state machine, as far as this slave tracks it)
INSTANTIATED, INITIALISATION, STEPPING, TERMINATED = ("instantiated", "initialization mode",
                                                      "initialized (stepping)", "terminated")


class ShipMotions(Fmi2Slave):
    """Wave-induced motions of a laterally drifting ship (hydro time-domain model) as an FMI 2.0 co-simulation slave."""

    author = "hydro project"
    description = ("Ship motions in waves with lateral drift (Yasukawa, Adnan & Nishi strip method, Cummins "
                   "time-domain model), with a prescribed course or steered by rudder and propeller (Son & Nomoto "
                   "manoeuvring model): NED position, Euler angles, FRD body velocities and rates")
    version = "0.1.0"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=600.0, step_size=0.05)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._state = INSTANTIATED
        self._heading_set = False          # 'heading' follows heading0 until the host sets it
        self._error = None                 # why the instance cannot step (configuration, model not importable)
        self._call_error = None            # a refused call (wrong type, state or variable) to report at fmi2DoStep
        self._dirty = True                 # an input changed since the last accepted fmi2DoStep
        self._t_start = 0.0                # host time of the model's t = 0 (fmi2SetupExperiment)
        self._applied = None               # the last accepted (drift, heading, wave-input tuple, commands)
        self._applied_spec = None
        self._rpm_set = False              # 'propeller_rpm_command' follows shaft_speed0 until the host sets it
        self._saturated = {}               # steering input -> beyond its limit at the last accepted step
        self._sim = None
        self._steered = False              # the simulation is a SteeredShipSimulation (steering_mode 1)
        self._limits = dict(PARAMETER_LIMITS)
        self._steering = read_steering_record(self.resources)

        # value reference -> (name, causality) per type; the values the getters return, per value reference.
        # Registration order: the variables of steering_mode 0 first (their value references are unchanged), then
        # the steering ones
        self._real_vars, self._int_vars = {}, {}
        self._reals, self._ints = {}, {}
        rpm0 = self._steering["initial_shaft_speed_rpm"]    # the straight run at the table's middle speed
        steering_defaults = {"shaft_speed0": rpm0, "propeller_rpm_command": rpm0}
        groups = ((PARAMETERS, INPUTS, OUTPUTS), (STEERING_PARAMETERS, STEERING_INPUTS, STEERING_OUTPUTS))
        for steering, (parameters, inputs, outputs) in enumerate(groups):
            for name, (typ, _unit, default, doc) in parameters.items():
                if steering or name not in STEERING_PARAMETERS:
                    setattr(self, name, steering_defaults.get(name, default))
                    self._register(name, typ, Fmi2Causality.parameter, doc, variability=Fmi2Variability.fixed,
                                   initial=Fmi2Initial.exact)
            for name, (typ, _unit, default, doc, continuous) in inputs.items():
                if steering or name not in STEERING_INPUTS:
                    setattr(self, name, steering_defaults.get(name, default))
                    self._register(name, typ, Fmi2Causality.input, doc,
                                   variability=Fmi2Variability.continuous if continuous
                                   else Fmi2Variability.discrete)
            for name, (_unit, doc, *_attr) in outputs.items():
                if steering or name not in STEERING_OUTPUTS:
                    self._register(name, "Real", Fmi2Causality.output, doc, initial=Fmi2Initial.exact)
        self._vr = {v.name: vr for vr, v in self.vars.items()}
        self._out_vrs = tuple(self._vr[n] for n in OUTPUTS)

        if IMPORT_ERROR is not None:
            # the host's Python cannot import the model: the instance exists (hosts that do not check for a NULL
            # instance would crash), refuses every step and says why
            self._error = f"the model is not available in this host: {IMPORT_ERROR}"
            self._set_outputs([math.nan] * len(OUTPUTS))
            self._refuse(self._error)
            return
        self._table = os.path.join(str(self.resources), TABLE_FILE)
        # shared per table content (hydro.timedomain.simulation); a missing/corrupt table is a broken FMU: fmi2Instantiate fails
        self._data = _MODEL.load_model_data(self._table)
        self._make_simulation()                  # the start values of the outputs: the default initial state
        self._limits.update(input_limits(self._sim, self._steering))
        self._limits["shaft_speed0"] = steering_limits(self._steering)["shaft_speed0"]
        for name in ("wave_amplitude", "wave_period", "wave_hs", "wave_tp"):  # defaults inside this table's range
            lo, hi = self._limits[name]
            self._store(name, min(max(getattr(self, name), lo), hi))

    def _register(self, name, typ, causality, doc, **kw):
        cls = Real if typ == "Real" else Integer
        var = cls(name, causality=causality, description=doc, getter=(lambda n=name: self._value(n)),
                  setter=(lambda v, n=name: self._store(n, v)), **kw)
        self.register_variable(var)
        table = self._real_vars if typ == "Real" else self._int_vars
        table[var.value_reference] = (name, causality)
        values = self._reals if typ == "Real" else self._ints
        values[var.value_reference] = getattr(self, name) if causality != Fmi2Causality.output else math.nan

    def _value(self, name):
        vr = self._vr[name]
        return self._reals[vr] if vr in self._reals else self._ints[vr]

    def _store(self, name, value):
        setattr(self, name, value)
        vr = self._vr[name]
        (self._reals if vr in self._reals else self._ints)[vr] = value

    def _set_outputs(self, values):
        self._reals.update(zip(self._out_vrs, values))

    # ------------------------------------------------------------------ helpers
    def _refuse(self, msg: str) -> bool:
        self.log(f"{self.instance_name}: {msg}", status=Fmi2Status.error)
        return False

    def _host_error(self, msg: str):
        """A refused call that cannot return a status itself: logged now, the next fmi2DoStep is refused once (its
        message repeats the last such call)."""
        self._call_error = msg
        self._refuse(msg)

    def _make_simulation(self):
        dt = _finite("dt", self.dt)
        heading0 = math.degrees(_finite("heading0", self.heading0))
        if abs(self.heading0) > HEADING_LIMIT:
            raise _Refused(f"heading0 = {self.heading0:g} rad is outside [{-HEADING_LIMIT:g}, {HEADING_LIMIT:g}] rad")
        for name in ("seed", "n_frequencies", "n_directions"):
            v = getattr(self, name)
            if isinstance(v, float) and not v.is_integer():
                raise _Refused(f"{name} = {v!r} must be an integer")
        if int(self.seed) < 0:
            raise _Refused(f"seed = {self.seed} must be >= 0")
        ramp = _finite("wave_ramp_time", self.wave_ramp_time)
        if ramp < 0:
            raise _Refused(f"wave_ramp_time = {ramp} s must be >= 0")
        mode = self.steering_mode
        if isinstance(mode, bool) or not isinstance(mode, (int, float)) or mode not in STEERING_MODES:
            raise _Refused(f"steering_mode = {mode!r} must be one of {sorted(STEERING_MODES)} "
                           f"({', '.join(f'{k}: {v}' for k, v in STEERING_MODES.items())})")
        north0, east0 = _finite("north0", self.north0), _finite("east0", self.east0)
        rpm0 = _finite("shaft_speed0", self.shaft_speed0)
        try:
            if int(mode) == 0:
                self._sim = _MODEL.ShipSimulation(self._data.tables, self._data.memory, dt=dt, heading_deg=heading0,
                                                  north=north0, east=east0)
            else:
                if not self._steering["available"]:
                    raise _Refused(f"steering_mode = 1 is not available in this FMU: {self._steering['reason']}")
                nmax = self._steering["shaft_max_rpm"]
                if not 0.0 < rpm0 <= nmax:
                    raise _Refused(f"shaft_speed0 = {rpm0!r} rpm is outside (0, {nmax!r}] rpm (the initial shaft "
                                   f"speed of a straight run ahead; modelDescription.xml min/max, min exclusive)")
                # every table speed's fluid-memory fit (cached per table content, shared by the instances)
                self._sim = _COUPLED.SteeredShipSimulation.from_file(
                    self._table, coefficients=self._steering["coefficients"], dt=dt, heading_deg=heading0,
                    rpm=rpm0, north=north0, east=east0, on_warning=self._library_warning)
        except ValueError as exc:  # hydro.timedomain.InputError, hydro.manoeuvring.CoefficientError
            text = str(exc)
            if int(mode) == 1 and "rpm" in text:   # the library's name of the initial shaft speed
                text = f"shaft_speed0 = {rpm0!r} rpm: {text}"
            raise _Refused(text) from None
        self._steered = int(mode) == 1
        self._applied = None
        self._applied_spec = None
        self._saturated = {}
        self._dirty = True
        self._set_outputs(self._output_row(self._sim.outputs()))

    def _output_row(self, o):
        """The output values (OUTPUTS order) of the simulation's outputs o. steering_mode 0 reports its prescribed
        course: rudder angle and shaft speed 0 (not modelled), the table's speed and the applied drift angle."""
        if self._steered:
            return _steered_values(o)
        m = self._sim.model
        return _output_values(o) + (0.0, 0.0, float(m.course_speed), float(m.beta0))

    def _library_warning(self, message: str):
        """hydro.coupled's warnings (speed or drift angle beyond the table: clamped for the wave-frequency
        coefficients, once per excursion) as FMI log messages with status fmi2Warning."""
        self.log(f"{self.instance_name}: {message}", status=Fmi2Status.warning)

    def _wave_spec(self, sim):
        mode = self.wave_mode
        if isinstance(mode, bool) or not isinstance(mode, (int, float)) or mode not in WAVE_MODES:
            raise _Refused(f"wave_mode = {mode!r} must be one of {sorted(WAVE_MODES)} "
                           f"({', '.join(f'{k} {v}' for k, v in WAVE_MODES.items())})")
        mode = int(mode)
        if mode == 0:
            return None
        direction = math.degrees(_finite("wave_direction", self.wave_direction))
        if mode == 1:
            spec = _MODEL.RegularWaveSpec(amplitude=_finite("wave_amplitude", self.wave_amplitude),
                                          period=_finite("wave_period", self.wave_period), direction_deg=direction)
        else:
            spec = _MODEL.IrregularSeaSpec(hs=_finite("wave_hs", self.wave_hs), tp=_finite("wave_tp", self.wave_tp),
                                           direction_deg=direction, spectrum="jonswap" if mode == 2 else "pm",
                                           gamma=_finite("wave_gamma", self.wave_gamma),
                                           spreading_s=_finite("wave_spreading", self.wave_spreading),
                                           n_frequencies=int(self.n_frequencies),
                                           n_directions=int(self.n_directions), seed=int(self.seed))
        try:
            sim.check_waves(spec)
        except ValueError as exc:  # InputError: outside the table, too steep, bad spectrum parameters
            used = ("wave_amplitude", "wave_period") if mode == 1 else ("wave_hs", "wave_tp", "wave_gamma",
                                                                         "wave_spreading")
            values = ", ".join(f"{k} = {getattr(self, k)!r}" for k in used + ("wave_direction",))
            raise _Refused(f"wave inputs (mode {mode}, {WAVE_MODES[mode]}: {values}): {exc}") from None
        return spec

    def _check_limits(self):
        """The declared min/max of modelDescription.xml (wave_mode: the model's own check, which lists the modes)."""
        for name in INPUTS:
            if name == "wave_mode" or name in SATURATED_INPUTS:   # the model's own check; _steering_commands
                continue
            lo, hi = self._limits[name]
            v = getattr(self, name)
            if not (lo <= v <= hi) or (name in EXCLUSIVE_MIN and v <= lo):
                unit = INPUTS[name][1] or ""
                where = "the table's range" if name in TABLE_LIMITED else "its range"
                raise _Refused(f"{name} = {v!r} {unit} is outside {where} [{lo!r}, {hi!r}] {unit} (modelDescription.xml "
                               f"min/max{'; min exclusive' if name in EXCLUSIVE_MIN else ''})")

    def _steering_commands(self):
        """The rudder and shaft-speed commands, checked: finite, shaft speed >= 0 (beyond the limits: saturated)."""
        rudder = _finite("rudder_command", self.rudder_command)
        rpm = _finite("propeller_rpm_command", self.propeller_rpm_command if self._rpm_set else self.shaft_speed0)
        if rpm < 0.0:
            source = "propeller_rpm_command" if self._rpm_set else "propeller_rpm_command (following shaft_speed0)"
            raise _Refused(f"{source} = {rpm!r} rpm must be >= 0 (the manoeuvring model covers ahead "
                           f"running only; commands above the shaft-speed limit {self._steering['shaft_max_rpm']!r} "
                           f"rpm are saturated)")
        return rudder, rpm

    def _warn_saturation(self, rudder, rpm):
        """A command beyond the actuator's limit is saturated by the library's actuator model: logged with status
        fmi2Warning when it goes beyond (once per excursion)."""
        a = self._sim.manoeuvring.actuators
        for name, beyond, msg in (
                ("rudder_command", abs(rudder) > a.rudder_max,
                 f"rudder_command = {rudder!r} rad is beyond the rudder limit +-{a.rudder_max!r} rad "
                 f"({math.degrees(a.rudder_max):g} deg): saturated, the rudder stops at "
                 f"{math.copysign(a.rudder_max, rudder)!r} rad"),
                ("propeller_rpm_command", rpm > a.shaft_max_rpm,
                 f"propeller_rpm_command = {rpm!r} rpm is beyond the shaft-speed limit {a.shaft_max_rpm!r} rpm: "
                 f"saturated, the shaft speed stops at {a.shaft_max_rpm!r} rpm")):
            if beyond and not self._saturated.get(name):
                self.log(f"{self.instance_name}: {msg}", status=Fmi2Status.warning)
            self._saturated[name] = beyond

    def _apply_inputs(self):
        """Check all inputs (those of both steering modes), then apply the changed ones of the simulation's mode
        (nothing is applied if any is refused)."""
        sim = self._sim
        heading = self.heading if self._heading_set else self.heading0
        drift_deg = math.degrees(_finite("drift_angle", self.drift_angle))
        heading_deg = math.degrees(_finite("heading", heading))
        try:  # the table's one drift-range rule (hydro.drift, DriftTables.drift_range_deg)
            drift_deg = sim.check_drift(drift_deg)
        except ValueError as exc:
            raise _Refused(f"drift_angle = {self.drift_angle:g} rad: {exc}") from None
        commands = self._steering_commands()
        for name in WAVE_INPUTS:
            _finite(name, getattr(self, name))
        self._check_limits()
        waves = tuple(getattr(self, k) for k in WAVE_INPUTS)
        prev = self._applied
        wave_changed = prev is None or waves != prev[2]
        wave_sim = sim.wave_models[0] if self._steered else sim     # the checks of the sea state against the table
        spec = self._wave_spec(wave_sim) if wave_changed else self._applied_spec
        if self._steered:
            if prev is None or commands != prev[3]:
                sim.set_rudder(commands[0])
                sim.set_rpm(commands[1])
                self._warn_saturation(*commands)
        else:
            if prev is None or heading_deg != prev[1]:
                sim.set_heading(heading_deg)
            if prev is None or abs(drift_deg - prev[0]) > DRIFT_DEADBAND_DEG:
                sim.set_drift(drift_deg)
            else:
                drift_deg = prev[0]
        if wave_changed and (prev is None and spec is not None or prev is not None and spec != self._applied_spec):
            sim.set_waves(spec, ramp_s=float(self.wave_ramp_time))
        self._applied = (drift_deg, heading_deg, waves, commands)
        self._applied_spec = spec

    # ------------------------------------------------------------------ FMI: get/set
    # pythonfmu raises for a value reference of another type or an unknown one (-> fmi2Fatal, the slave's Python
    # object dropped); here such a host error, and a set that the FMI 2.0 state machine forbids, is logged and the
    # next fmi2DoStep is refused once. Dispatch: one dict lookup per value reference.
    def _set(self, call, variables, vrs, values):
        state = self._state
        for vr, value in zip(vrs, values):
            entry = variables.get(vr)
            if entry is None:
                self._host_error(f"{call}: value reference {vr} is not a variable of this type; value ignored")
                continue
            name, causality = entry
            if causality == Fmi2Causality.output:
                self._host_error(f"{call}: '{name}' (value reference {vr}) is an output and cannot be set; "
                                 f"value {value!r} ignored")
            elif state == TERMINATED:
                self._host_error(f"{call}: '{name}' set after fmi2Terminate (only fmi2Reset or fmi2FreeInstance "
                                 f"may follow); value {value!r} ignored")
            elif causality == Fmi2Causality.parameter and state == STEPPING:
                self._host_error(f"{call}: '{name}' is a fixed parameter: it can be set only before "
                                 f"fmi2ExitInitializationMode (fmi2Reset, set it, initialise again); value {value!r} "
                                 f"ignored, {name} stays {getattr(self, name)!r}")
            else:
                if causality == Fmi2Causality.input:
                    if name == "heading":
                        self._heading_set = True
                        self._dirty = True
                    elif name == "propeller_rpm_command":
                        self._rpm_set = True
                        self._dirty = True
                    elif value != getattr(self, name):
                        self._dirty = True
                self._store(name, value)

    def _get(self, call, values, vrs, bad):
        try:
            return [values[vr] for vr in vrs]
        except (KeyError, TypeError):
            unknown = [vr for vr in vrs if vr not in values]
            self._host_error(f"{call}: value reference(s) {unknown} are not variables of this type; "
                             f"{bad!r} returned for them")
            return [values.get(vr, bad) for vr in vrs]

    def set_real(self, vrs, values):
        self._set("fmi2SetReal", self._real_vars, vrs, values)

    def set_integer(self, vrs, values):
        self._set("fmi2SetInteger", self._int_vars, vrs, values)

    def set_boolean(self, vrs, values):
        self._set("fmi2SetBoolean", {}, vrs, values)

    def set_string(self, vrs, values):
        self._set("fmi2SetString", {}, vrs, values)

    def get_real(self, vrs):
        return self._get("fmi2GetReal", self._reals, vrs, math.nan)

    def get_integer(self, vrs):
        return self._get("fmi2GetInteger", self._ints, vrs, 0)

    def get_boolean(self, vrs):
        return self._get("fmi2GetBoolean", {}, vrs, False)

    def get_string(self, vrs):
        return self._get("fmi2GetString", {}, vrs, "")

    # ------------------------------------------------------------------ FMI: state machine
    def _sequence_error(self, call, allowed):
        self._host_error(f"{call} called in the state '{self._state}' (allowed only {allowed}); call ignored")

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        if self._state != INSTANTIATED:
            return self._sequence_error("fmi2SetupExperiment", "after fmi2Instantiate or fmi2Reset")
        try:
            self._t_start = float(start_time)
        except Exception:  # never raise into pythonfmu (fmi2Fatal)
            self._t_start = 0.0

    def enter_initialization_mode(self):
        if self._state != INSTANTIATED:
            return self._sequence_error("fmi2EnterInitializationMode", "after fmi2Instantiate or fmi2Reset")
        self._state = INITIALISATION

    def exit_initialization_mode(self):
        """Build the model with the parameters, then apply the inputs at t = 0 (a refused input is logged here
        and refused again by the first fmi2DoStep)."""
        if self._state != INITIALISATION:
            return self._sequence_error("fmi2ExitInitializationMode", "once, after fmi2EnterInitializationMode")
        self._state = STEPPING
        if self._error is not None and IMPORT_ERROR is not None:
            return self._refuse(self._error)
        try:
            self._error = None
            self._make_simulation()
        except _Refused as exc:
            self._error = f"parameters: {exc}"
            return self._refuse(self._error)
        except Exception as exc:  # pragma: no cover - an internal error must not kill the host
            self._error = f"initialisation failed: {type(exc).__name__}: {exc}"
            return self._refuse(self._error)
        try:
            self._apply_inputs()
            self._dirty = False
            self._set_outputs(self._output_row(self._sim.outputs()))
        except _Refused as exc:
            self._refuse(f"input refused at initialisation: {exc}")
        except Exception as exc:  # pragma: no cover
            self._refuse(f"input refused at initialisation: {type(exc).__name__}: {exc}")

    def terminate(self):
        if self._state != STEPPING:
            return self._sequence_error("fmi2Terminate", "after fmi2ExitInitializationMode, once")
        self._state = TERMINATED

    def do_step(self, current_time, step_size):
        try:
            if self._state != STEPPING:
                return self._refuse(f"fmi2DoStep(t = {current_time}, h = {step_size}) called in the state "
                                    f"'{self._state}' (allowed only after fmi2ExitInitializationMode and before "
                                    f"fmi2Terminate): refused, state unchanged")
            if self._error is not None:
                return self._refuse(f"cannot step: {self._error}")
            if self._call_error is not None:
                msg, self._call_error = self._call_error, None
                return self._refuse(f"step at t = {current_time} refused after a failed call, state unchanged: {msg}")
            sim = self._sim
            t = float(current_time) - self._t_start
            h = float(step_size)
            if not (math.isfinite(t) and math.isfinite(h)) or h < 0:
                return self._refuse(f"bad communication step: t = {current_time}, h = {step_size}")
            if abs(t - sim.t) > 1e-9 * max(1.0, abs(t)):
                return self._refuse(f"communication point t = {current_time} does not match the model time "
                                    f"{sim.t + self._t_start} (no rollback: canGetAndSetFMUstate is false)")
            n_steps = math.ceil(h / sim.dt - 1e-9)
            if n_steps > MAX_INTERNAL_STEPS:
                return self._refuse(f"fmi2DoStep(t = {current_time}, h = {h:g} s) refused, state unchanged: it needs "
                                    f"{n_steps} internal steps of dt = {sim.dt:g} s, more than the "
                                    f"{MAX_INTERNAL_STEPS} one fmi2DoStep may take (split it into communication "
                                    f"steps of at most {MAX_INTERNAL_STEPS * sim.dt:g} s)")
            if self._dirty:
                self._apply_inputs()
                self._dirty = False
            if h > 0:
                self._set_outputs(self._output_row(sim.advance_to(t + h)))
            return True
        except _Refused as exc:
            return self._refuse(f"step at t = {current_time} refused, state unchanged: {exc}")
        except Exception as exc:  # an internal error: report it, never raise into pythonfmu (fmi2Fatal)
            return self._refuse(f"step at t = {current_time} failed: {type(exc).__name__}: {exc}")
