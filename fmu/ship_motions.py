"""FMI 2.0 co-simulation slave (pythonfmu) of the ship motion model: hydro.timedomain.simulation.ShipSimulation driven by the
FMU's inputs, no physics here. This file is copied into the FMU's resources/ folder by fmu/build.py together with
the table file (resources/ship_tables.npz); it must stay self-contained (it imports numpy, hydro and pythonfmu only,
all installed with the project into the Python the host runs the FMU in).

Conventions (Open Simulation Platform vessel models): position north/east/down in the earth frame NED [m], Euler
angles roll/pitch/yaw [rad] (yaw clockwise from north), body velocities u/v/w in FRD (x forward, y starboard, z down)
[m/s], body rates p/q/r [rad/s]. Every angle of the interface is in rad (displayed in deg by tools that read the unit
definitions). Wave directions are compass directions the waves come FROM. See fmu/README.md for the variable table.

Error behaviour: pythonfmu 0.7 turns any Python exception into fmi2Fatal and drops the Python object of the instance,
so nothing here raises into the C layer. A bad input (NaN, drift angle beyond the table's range, a wave period outside
the table, an unknown wave mode, ...) is refused by fmi2DoStep: it logs the reason with status fmi2Error (category
logStatusError), returns fmi2Discard (the only non-OK status a pythonfmu slave can return without dying) and leaves
the model state, its time and the last accepted inputs unchanged; the host may correct the input and redo the step
from the same communication point. fmi2Reset re-creates the Python object (pythonfmu 0.7): parameters, inputs and
state go back to their values after fmi2Instantiate.
"""

from __future__ import annotations

import math
import os

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Initial, Fmi2Status

from hydro.timedomain.simulation import IrregularSeaSpec, RegularWaveSpec, ShipSimulation, load_model_data

TABLE_FILE = "ship_tables.npz"   # name of the table in the FMU's resources folder

# a change of the drift angle re-discretises the model (~2 ms); hosts that interpolate a constant input (fmpy does)
# jitter it by one ulp, so changes below this are ignored [deg]
DRIFT_DEADBAND_DEG = 1e-9

WAVE_MODES = {0: "calm", 1: "regular", 2: "JONSWAP", 3: "Pierson-Moskowitz"}

# name -> (causality, variability, unit, default, description); the order is the value-reference order.
# unit None: dimensionless. Units are added to modelDescription.xml by fmu/build.py (pythonfmu 0.7 has none).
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
WAVE_INPUTS = tuple(k for k in INPUTS if k.startswith("wave_"))


def variable_units() -> dict:
    """name -> unit of every variable (None: dimensionless); used by fmu/build.py and fmu/README.md."""
    units = {k: v[1] for k, v in PARAMETERS.items()}
    units.update({k: v[1] for k, v in INPUTS.items()})
    units.update({k: v[0] for k, v in OUTPUTS.items()})
    return units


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


class ShipMotions(Fmi2Slave):
    """Wave-induced motions of a laterally drifting ship (hydro time-domain model) as an FMI 2.0 co-simulation slave."""

    author = "hydro project"
    description = ("Ship motions in waves with lateral drift (Yasukawa, Adnan & Nishi strip method, Cummins "
                   "time-domain model): NED position, Euler angles, FRD body velocities and rates")
    version = "0.1.0"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=600.0, step_size=0.05)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name, (typ, _unit, default, _doc) in PARAMETERS.items():
            setattr(self, name, default)
        for name, (typ, _unit, default, _doc, _cont) in INPUTS.items():
            setattr(self, name, default)
        self._heading_set = False          # 'heading' follows heading0 until the host sets it
        self._error = None                 # a configuration error found at fmi2ExitInitializationMode
        self._call_error = None            # a failed get/set call (wrong type or value reference) to report
        self._t_start = 0.0                # host time of the model's t = 0 (fmi2SetupExperiment)
        self._applied = None               # the last accepted (drift, heading, wave-input tuple)
        self._applied_spec = None
        self._sim = None

        for name, (typ, unit, default, doc) in PARAMETERS.items():
            cls = Real if typ == "Real" else Integer
            self.register_variable(cls(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                                       initial=Fmi2Initial.exact, description=doc))
        for name, (typ, unit, default, doc, continuous) in INPUTS.items():
            cls = Real if typ == "Real" else Integer
            var = cls(name, causality=Fmi2Causality.input, description=doc,
                      variability=Fmi2Variability.continuous if continuous else Fmi2Variability.discrete)
            if name == "heading":
                var.setter = self._set_heading_input
            self.register_variable(var)
        for name, (unit, doc) in OUTPUTS.items():
            self.register_variable(Real(name, causality=Fmi2Causality.output, initial=Fmi2Initial.exact,
                                        description=doc, getter=(lambda n=name: self._out[n])))

        self._table = os.path.join(str(self.resources), TABLE_FILE)
        # shared per table content (hydro.timedomain.simulation); a missing/corrupt table is a broken FMU: fmi2Instantiate fails
        self._data = load_model_data(self._table)
        self._out = {}
        self._make_simulation()                  # the start values of the outputs: the default initial state

    # ------------------------------------------------------------------ helpers
    def _set_heading_input(self, value):
        self.heading = value
        self._heading_set = True

    def _refuse(self, msg: str) -> bool:
        self.log(f"{self.instance_name}: {msg}", status=Fmi2Status.error)
        return False

    def _make_simulation(self):
        dt = _finite("dt", self.dt)
        heading0 = math.degrees(_finite("heading0", self.heading0))
        for name in ("seed", "n_frequencies", "n_directions"):
            v = getattr(self, name)
            if isinstance(v, float) and not v.is_integer():
                raise _Refused(f"{name} = {v!r} must be an integer")
        if int(self.seed) < 0:
            raise _Refused(f"seed = {self.seed} must be >= 0")
        ramp = _finite("wave_ramp_time", self.wave_ramp_time)
        if ramp < 0:
            raise _Refused(f"wave_ramp_time = {ramp} s must be >= 0")
        try:
            self._sim = ShipSimulation(self._data.tables, self._data.memory, dt=dt, heading_deg=heading0,
                                       north=_finite("north0", self.north0), east=_finite("east0", self.east0))
        except ValueError as exc:  # hydro.timedomain.model.InputError
            raise _Refused(str(exc)) from None
        self._applied = None
        self._applied_spec = None
        self._update_outputs()

    def _update_outputs(self, o=None):
        o = self._sim.outputs() if o is None else o
        self._out = {n: float(getattr(o, n)) for n in OUTPUTS}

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
            spec = RegularWaveSpec(amplitude=_finite("wave_amplitude", self.wave_amplitude),
                                   period=_finite("wave_period", self.wave_period), direction_deg=direction)
        else:
            spec = IrregularSeaSpec(hs=_finite("wave_hs", self.wave_hs), tp=_finite("wave_tp", self.wave_tp),
                                    direction_deg=direction, spectrum="jonswap" if mode == 2 else "pm",
                                    gamma=_finite("wave_gamma", self.wave_gamma),
                                    spreading_s=_finite("wave_spreading", self.wave_spreading),
                                    n_frequencies=int(self.n_frequencies), n_directions=int(self.n_directions),
                                    seed=int(self.seed))
        try:
            sim.check_waves(spec)
        except ValueError as exc:  # InputError: outside the table, too steep, bad spectrum parameters
            raise _Refused(f"wave inputs (mode {mode}, {WAVE_MODES[mode]}): {exc}") from None
        return spec

    def _apply_inputs(self):
        """Check all inputs, then apply the changed ones (nothing is applied if any is refused)."""
        sim = self._sim
        heading = self.heading if self._heading_set else self.heading0
        drift_deg = math.degrees(_finite("drift_angle", self.drift_angle))
        heading_deg = math.degrees(_finite("heading", heading))
        lim = sim.max_drift_deg
        if abs(drift_deg) > lim * (1 + 1e-12):
            raise _Refused(f"drift_angle = {self.drift_angle:g} rad ({drift_deg:g} deg) is outside the table's "
                           f"range of +-{lim:g} deg ({math.radians(lim):.6g} rad)")
        drift_deg = max(-lim, min(lim, drift_deg))
        waves = tuple(getattr(self, k) for k in WAVE_INPUTS)
        prev = self._applied
        wave_changed = prev is None or waves != prev[2]
        spec = self._wave_spec(sim) if wave_changed else self._applied_spec
        if prev is None or heading_deg != prev[1]:
            sim.set_heading(heading_deg)
        if prev is None or abs(drift_deg - prev[0]) > DRIFT_DEADBAND_DEG:
            sim.set_drift(drift_deg)
        else:
            drift_deg = prev[0]
        if wave_changed and (prev is None and spec is not None or prev is not None and spec != self._applied_spec):
            sim.set_waves(spec, ramp_s=float(self.wave_ramp_time))
        self._applied = (drift_deg, heading_deg, waves)
        self._applied_spec = spec

    # ------------------------------------------------------------------ FMI
    # pythonfmu raises for a value reference of another type or an unknown one (-> fmi2Fatal, the slave's Python
    # object dropped); here such a host error is logged and the next fmi2DoStep is refused once instead.
    def _host_error(self, call, exc):
        self._call_error = f"{call}: {type(exc).__name__}: {exc}"
        self.log(f"{self.instance_name}: {self._call_error}", status=Fmi2Status.error)

    def set_real(self, vrs, values):
        try:
            super().set_real(vrs, values)
        except Exception as exc:
            self._host_error("fmi2SetReal", exc)

    def set_integer(self, vrs, values):
        try:
            super().set_integer(vrs, values)
        except Exception as exc:
            self._host_error("fmi2SetInteger", exc)

    def set_boolean(self, vrs, values):
        try:
            super().set_boolean(vrs, values)
        except Exception as exc:
            self._host_error("fmi2SetBoolean", exc)

    def set_string(self, vrs, values):
        try:
            super().set_string(vrs, values)
        except Exception as exc:
            self._host_error("fmi2SetString", exc)

    def get_real(self, vrs):
        try:
            return super().get_real(vrs)
        except Exception as exc:
            self._host_error("fmi2GetReal", exc)
            return [math.nan] * len(vrs)

    def get_integer(self, vrs):
        try:
            return super().get_integer(vrs)
        except Exception as exc:
            self._host_error("fmi2GetInteger", exc)
            return [0] * len(vrs)

    def get_boolean(self, vrs):
        try:
            return super().get_boolean(vrs)
        except Exception as exc:
            self._host_error("fmi2GetBoolean", exc)
            return [False] * len(vrs)

    def get_string(self, vrs):
        try:
            return super().get_string(vrs)
        except Exception as exc:
            self._host_error("fmi2GetString", exc)
            return [""] * len(vrs)

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        try:
            self._t_start = float(start_time)
        except Exception:  # never raise into pythonfmu (fmi2Fatal)
            self._t_start = 0.0

    def exit_initialization_mode(self):
        """Build the model with the parameters, then apply the inputs at t = 0 (a refused input is logged here
        and refused again by the first fmi2DoStep)."""
        try:
            self._error = None
            self._make_simulation()
        except _Refused as exc:
            self._error = f"parameters: {exc}"
            self._refuse(self._error)
            return
        except Exception as exc:  # pragma: no cover - an internal error must not kill the host
            self._error = f"initialisation failed: {type(exc).__name__}: {exc}"
            self._refuse(self._error)
            return
        try:
            self._apply_inputs()
            self._update_outputs()
        except _Refused as exc:
            self._refuse(f"input refused at initialisation: {exc}")
        except Exception as exc:  # pragma: no cover
            self._refuse(f"input refused at initialisation: {type(exc).__name__}: {exc}")

    def do_step(self, current_time, step_size):
        try:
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
            self._apply_inputs()
            self._update_outputs(sim.advance_to(t + h) if h > 0 else None)
            return True
        except _Refused as exc:
            return self._refuse(f"step at t = {current_time} refused, state unchanged: {exc}")
        except Exception as exc:  # an internal error: report it, never raise into pythonfmu (fmi2Fatal)
            return self._refuse(f"step at t = {current_time} failed: {type(exc).__name__}: {exc}")
