"""ROS 2 node publishing the motions of a drifting ship in waves (hydro.timedomain.simulation.ShipSimulation; no physics here).

    ship-motion-node --ros-args -p tables:=out/s175_fn015.npz -p rate_hz:=50.0 -p waves.kind:=jonswap

Topics, frames, parameters and the MCAP log: ros2_node/README.md. In short: every tick k of the publishing grid
(model time t_k = k / rate_hz, stamp = start stamp + t_k) publishes the pose, twist, IMU (ShipSimulation.imu:
specific force incl. gravity, FLU), wave elevation and the odom -> base_link transform AT t_k (the transform to
the MCAP log only, unless tf2_msgs is importable); inputs received since the previous tick (cmd_velocity,
parameters) are applied after that tick's publication, i.e. from model time t_k on, and announced on ~/events with
their k. Latency hiding: the state published at tick k was computed (advance_to(t_k), outputs, IMU, serialised
messages) at the end of tick k-1, after that tick's inputs; the timer's call publishes first (every message,
then a sched_yield for the middleware's sending threads, then the MCAP records), then applies the inputs and
advances to t_(k+1). The model sees the same calls in the same order as stepping at the tick itself
(ShipMotionNode.tick), so the published sequence is the same; between ticks the model is one grid point ahead of
the last publication (last_outputs is the published state). Every callback is guarded: a failure is logged, the
state kept.

steering:=rudder: the model is hydro.coupled.SteeredShipSimulation (manoeuvring model + seakeeping), driven by
~/cmd_rudder [rad, + to starboard] and ~/cmd_propeller_rpm [rpm] (std_msgs/Float64), with the actuator state
published as std_msgs/Float64 (~/rudder_angle, ~/shaft_rpm, ~/speed, ~/drift_angle) and the library's clamp
warnings sent to the log and ~/events.
"""

from __future__ import annotations

import collections
import dataclasses
import difflib
import json
import math
import os
import signal
import stat
import sys
import time

import rclpy
import rclpy.exceptions
import rclpy.signals
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped, PoseStamped, TransformStamped, TwistStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.clock import Clock, ClockType
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Imu
from std_msgs.msg import Float64, String

try:  # /tf on the wire only with the real type; without it the transforms go to the MCAP log only
    from tf2_msgs.msg import TFMessage
except ImportError:
    TFMessage = None

from hydro.coupled import SteeredShipSimulation
from hydro.manoeuvring import load_coefficients
from hydro.timedomain.frames import ned_to_enu
from hydro.timedomain.simulation import (
    InputError,
    IrregularSeaSpec,
    RegularWaveSpec,
    ShipSimulation,
)

from .mcap_log import McapLog
from .msgdefs import serializer, type_name

__all__ = ["ShipMotionNode", "NodeConfigError", "main", "run_demo", "spec_to_json", "spec_from_json",
           "WAVE_KINDS", "PARAMETERS", "help_text"]

NODE_NAME = "ship_motion"
WAVE_KINDS = ("none", "regular", "jonswap", "pm")
STEERING_MODES = ("cmd_velocity", "rudder")
EVENTS_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)


TF_TYPE = "tf2_msgs/msg/TFMessage"
#: real time / use_sim_time: the most model time one timer call catches up [s]; a clock that jumps further (a
#: /clock restart or jump, a system clock step) re-anchors the grid instead (a 'clock_jump' event)
MAX_CATCH_UP_S = 10.0

# name, default, run time changeable, range (or None), meaning: the one list the node declares and --help prints
PARAMETERS = (
    ("tables", "", False, None, "table file (.npz, hydro tables) of the ship: required; a regular file"),
    ("steering", "cmd_velocity", False, None, "input: cmd_velocity (~/cmd_velocity: the body velocity of your own "
                                              "manoeuvring model) | rudder (~/cmd_rudder, ~/cmd_propeller_rpm "
                                              "drive the built-in manoeuvring model)"),
    ("coefficients", "container_son_nomoto", False, None, "steering:=rudder: manoeuvring coefficient set (built-in "
                                                          "name or TOML file)"),
    ("rpm", 0.0, False, (0.0, 10000.0), "steering:=rudder: initial shaft speed [rpm], 0 = the straight run at the "
                                        "table's (middle) speed"),
    ("rate_hz", 50.0, False, (0.1, 1000.0), "publishing rate [Hz]"),
    ("dt", 0.05, False, (1e-3, 1.0), "model time step [s]"),
    ("frame_id", "odom", False, None, "world-fixed ENU frame (REP 105)"),
    ("child_frame_id", "base_link", False, None, "ship body frame, FLU (also the IMU's frame)"),
    ("mcap_path", "", False, None, "MCAP log file ('' = runs/ship_motion_<date>_<time>.mcap); an existing file is "
                                   "refused unless mcap_overwrite; never the tables file"),
    ("mcap_overwrite", False, False, None, "replace an existing mcap_path"),
    ("faster_than_real_time", False, False, None, "step as fast as possible (or at realtime_factor) and publish "
                                                  "/clock"),
    ("duration", 0.0, False, (0.0, 1e7), "model time to run [s], 0 = until stopped"),
    ("max_turn_rate_deg_s", 3.0, False, (0.01, 30.0), "largest turn rate [deg/s]: cmd_velocity |angular.z| above it "
                                                      "is rejected; a heading_deg change turns at this rate"),
    ("realtime_factor", 0.0, True, (0.0, 1e6), "faster_than_real_time: target model/wall time ratio, 0 = maximum"),
    ("heading_deg", 0.0, True, (-360.0, 720.0), "heading of the mean course [deg, clockwise from north]: the "
                                                "initial one; a change turns to it at max_turn_rate_deg_s"),
    ("drift_deg", 0.0, True, (-90.0, 90.0), "drift angle beta0 [deg], positive = drifting to port"),
    ("speed_tolerance", 0.2, True, (0.0, 10.0), "cmd_velocity: accepted relative deviation of the speed from the "
                                                "table's"),
    ("waves.kind", "none", True, None, "sea state: none|regular|jonswap|pm"),
    ("waves.amplitude", 1.0, True, (0.0, 50.0), "regular wave amplitude [m]"),
    ("waves.period", 10.0, True, (0.1, 100.0), "regular wave period [s]"),
    ("waves.hs", 3.0, True, (0.0, 50.0), "significant wave height [m]"),
    ("waves.tp", 10.0, True, (0.1, 100.0), "peak period [s]"),
    ("waves.direction_deg", 0.0, True, (-360.0, 720.0), "compass direction the waves come from [deg]"),
    ("waves.gamma", 3.3, True, (1.0, 10.0), "JONSWAP peak enhancement"),
    ("waves.spreading_s", 0.0, True, (0.0, 100.0), "cos-2s spreading exponent, 0 = long-crested"),
    ("waves.n_frequencies", 200, True, (1, 5000), "number of wave frequencies"),
    ("waves.seed", 1, True, (0, 2**31 - 1), "random phases seed"),
    ("waves.ramp_s", 30.0, True, (0.0, 3600.0), "switch-on / cross-fade time of a sea state change [s]"),
)


def help_text() -> str:
    """The parameter table ship-motion-node --help prints."""
    kinds = {str: "string", float: "double", int: "integer", bool: "bool"}
    lines = ["usage: ship-motion-node --ros-args -p tables:=FILE.npz [-p NAME:=VALUE ...]",
             "",
             "ROS 2 node publishing the motions of a drifting ship in waves (~/odom, ~/pose, ~/imu, "
             "~/wave_elevation, ~/events, /tf; without tf2_msgs /tf to the MCAP log only), subscribing "
             "~/cmd_velocity, or with "
             "steering:=rudder ~/cmd_rudder and ~/cmd_propeller_rpm (and publishing ~/rudder_angle, ~/shaft_rpm, "
             "~/speed, ~/drift_angle); logs to MCAP.",
             "Float parameters need a float literal (rate_hz:=50.0). Unknown parameter names are refused.",
             "",
             "parameters (name, type, default, run time changeable, meaning):"]
    for name, default, runtime, rng, meaning in PARAMETERS:
        d = repr(default) if isinstance(default, str) else str(default).lower() if isinstance(default, bool) \
            else f"{default}"
        r = (f" [{rng[0]}, {rng[1]}]" if isinstance(default, int) else f" [{rng[0]:g}, {rng[1]:g}]") if rng else ""
        lines.append(f"  {name:<24} {kinds[type(default)]:<8} {d:<12} {'yes' if runtime else 'no ':<4} "
                     f"{meaning}{r}")
    lines.append(f"  {'use_sim_time':<24} {'bool':<8} {'false':<12} {'no ':<4} tick on /clock (rclpy's own)")
    lines += ["", "ship-motion-node -h | --help: this text (no ROS, no table). Topics and frames: ros2_node/README.md."]
    return "\n".join(lines)


class NodeConfigError(RuntimeError):
    """A missing or invalid start-up parameter (the node cannot run)."""


def spec_to_json(spec) -> dict | None:
    """A wave spec as a JSON-able dict with its kind ('regular', 'jonswap', 'pm'); None for calm water."""
    if spec is None:
        return None
    kind = "regular" if isinstance(spec, RegularWaveSpec) else spec.spectrum
    return {"kind": kind, **dataclasses.asdict(spec)}


def spec_from_json(d: dict | None):
    """Inverse of spec_to_json."""
    if d is None:
        return None
    d = dict(d)
    kind = d.pop("kind")
    return RegularWaveSpec(**d) if kind == "regular" else IrregularSeaSpec(**d)


def _float(desc, lo=None, hi=None, read_only=False):
    d = ParameterDescriptor(description=desc, type=ParameterType.PARAMETER_DOUBLE, read_only=read_only)
    if lo is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]
    return d


def _int(desc, lo, hi):
    return ParameterDescriptor(description=desc, type=ParameterType.PARAMETER_INTEGER,
                               integer_range=[IntegerRange(from_value=lo, to_value=hi, step=1)])


def _str(desc, read_only=False, additional=""):
    return ParameterDescriptor(description=desc, type=ParameterType.PARAMETER_STRING, read_only=read_only,
                               additional_constraints=additional)


def _bool(desc, read_only=False):
    return ParameterDescriptor(description=desc, type=ParameterType.PARAMETER_BOOL, read_only=read_only)


_PARAMETER_TYPE = {bool: Parameter.Type.BOOL, int: Parameter.Type.INTEGER, float: Parameter.Type.DOUBLE,
                   str: Parameter.Type.STRING}


def _short(value, n=80):
    """A parameter value for a message or a JSON event: numbers, bools and short strings as they are, anything
    else (arrays, long strings) as a shortened repr."""
    if isinstance(value, (bool, int, float)) and not (isinstance(value, int) and abs(value) > 2**53):
        return value
    r = value if isinstance(value, str) else repr(value)
    return r if len(r) <= n else r[:n] + "..."


def _check_log_path(path: str, tables: str, overwrite: bool):
    """mcap_path before anything is read or written (stat only, nothing opened: opening a FIFO blocks): never
    the tables file, a regular file or a new name in a folder; an existing file only with mcap_overwrite."""
    def refuse(why):
        raise NodeConfigError(f"mcap_path {path!r} {why}")

    if os.path.abspath(path) == os.path.abspath(tables) or (
            os.path.exists(path) and os.path.exists(tables) and os.path.samefile(path, tables)):
        refuse("is the tables file: refusing to overwrite it")
    try:
        st = os.stat(path)
    except (FileNotFoundError, NotADirectoryError):   # (the folder path: below)
        st = None
    except OSError as exc:
        refuse(f"cannot be used: {exc.strerror}")
    if st is not None and stat.S_ISDIR(st.st_mode):
        refuse("is a folder, not a file")
    if st is not None and not stat.S_ISREG(st.st_mode):
        refuse("is not a regular file (a FIFO, a device or a socket): give a file name")
    if os.path.lexists(path) and not overwrite:
        refuse("exists: choose another file or set mcap_overwrite:=true")
    parent = os.path.dirname(os.path.abspath(path))
    while not os.path.exists(parent):
        parent = os.path.dirname(parent)
    if not os.path.isdir(parent):
        refuse(f"is inside {parent!r}, which is not a folder")


def _stamp(ns: int) -> Time:
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


#: give up the CPU for the other runnable threads (Linux, macOS: sched_yield; elsewhere nothing)
_yield_cpu = getattr(os, "sched_yield", lambda: None)


@dataclasses.dataclass
class _Frame:
    """The publication of grid point k: the model's outputs there, their ENU form, the IMU outputs, and the
    serialised messages stamped stamp_ns (ShipMotionNode._serialize)."""
    k: int
    outputs: object
    enu: object
    imu: object
    stamp_ns: int | None = None
    messages: list = dataclasses.field(default_factory=list)


class ShipMotionNode(Node):
    """Publishes ~/odom (nav_msgs/Odometry), ~/pose (geometry_msgs/PoseStamped), ~/imu (sensor_msgs/Imu),
    ~/wave_elevation (geometry_msgs/PointStamped) and ~/events (std_msgs/String, JSON), /tf (tf2_msgs/TFMessage)
    where that type is importable; subscribes ~/cmd_velocity (geometry_msgs/TwistStamped), or with steering:=rudder
    ~/cmd_rudder and ~/cmd_propeller_rpm (std_msgs/Float64) and publishes the actuator state; logs all of it, /tf
    included, to an MCAP file."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        for name, default, runtime, rng, meaning in PARAMETERS:
            ro = not runtime
            if isinstance(default, bool):
                desc = _bool(meaning, read_only=ro)
            elif isinstance(default, float):
                desc = _float(meaning, *(rng or (None, None)), read_only=ro)
            elif isinstance(default, int):
                desc = _int(meaning, *rng)
            else:
                choices = {"waves.kind": WAVE_KINDS, "steering": STEERING_MODES}.get(name, ())
                desc = _str(meaning, read_only=ro, additional="|".join(choices))
            self.declare_parameter(name, default, desc)
        self._declared = [n for n in self.list_parameters([], 0).names if n != "use_sim_time"]
        p = self._params()
        self.rate_hz = p["rate_hz"]
        self.frame_id, self.child_frame_id = p["frame_id"], p["child_frame_id"]
        self.ftrt = p["faster_than_real_time"]
        self.duration = p["duration"]
        self.k_end = math.ceil(self.duration * self.rate_hz - 1e-9) if self.duration > 0 else None
        self.max_turn_rate = math.radians(p["max_turn_rate_deg_s"])   # [rad/s]

        # ---------------------------------------------------------------- cheap checks before the table is read
        unknown = sorted(set(getattr(self, "_parameter_overrides", {})) - set(self._declared) - {"use_sim_time"})
        if unknown:
            hints = []
            for name in unknown:
                close = difflib.get_close_matches(name, self._declared, n=1)
                hints.append(f"{name!r}" + (f" (did you mean {close[0]!r}?)" if close else ""))
            raise NodeConfigError(f"unknown parameter(s) {', '.join(hints)}: see ship-motion-node --help")
        if p["steering"] not in STEERING_MODES:
            raise NodeConfigError(f"steering must be one of {', '.join(STEERING_MODES)}, got {p['steering']!r}")
        self.steered = p["steering"] == "rudder"
        if self.steered and p["drift_deg"] != 0.0:
            raise NodeConfigError("drift_deg is the manoeuvring model's with steering:=rudder (it follows from the "
                                  "rudder and the propeller): leave it at 0.0")
        coefficients = None
        if self.steered:   # the coefficient set before the table (whose memory fit takes seconds)
            try:
                coefficients = load_coefficients(p["coefficients"])
            except (ValueError, OSError) as exc:
                raise NodeConfigError(f"coefficients: {exc}") from None
        if not p["tables"]:
            raise NodeConfigError("parameter 'tables' (path of a hydro table file, .npz) is required: "
                                  "--ros-args -p tables:=FILE.npz")
        for name in ("frame_id", "child_frame_id"):
            if not p[name].strip():
                raise NodeConfigError(f"{name} must be a frame name, got {p[name]!r}")
        if p["frame_id"] == p["child_frame_id"]:
            raise NodeConfigError(f"frame_id and child_frame_id are both {p['frame_id']!r}: the transform "
                                  f"between them would be a loop")
        path = p["mcap_path"] or os.path.join("runs", time.strftime("ship_motion_%Y%m%d_%H%M%S.mcap"))
        _check_log_path(path, p["tables"], p["mcap_overwrite"])

        # ---------------------------------------------------------------- the model
        self.get_logger().info(f"loading {p['tables']} and fitting the fluid memory (the first time for a table "
                               f"takes a few seconds)...")
        t_load = time.perf_counter()
        self.log = None
        self._model_warnings = []   # the library's warnings before the log is open (sent at the start)
        try:
            if self.steered:   # the manoeuvring model gives U, beta0 and heading to the seakeeping model
                self.sim = SteeredShipSimulation.from_file(p["tables"], coefficients=coefficients, dt=p["dt"],
                                                           heading_deg=p["heading_deg"], rpm=p["rpm"] or None,
                                                           on_warning=self._on_model_warning)
                n_states = sum(s.memory.n_states for s in self.sim.wave_models)
            else:
                self.sim = ShipSimulation.from_file(p["tables"], dt=p["dt"], heading_deg=p["heading_deg"],
                                                    beta0_deg=p["drift_deg"])
                n_states = self.sim.memory.n_states
        except (ValueError, OSError) as exc:   # InputError, TableError and CoefficientError are ValueErrors
            raise NodeConfigError(str(exc)) from None
        try:
            self.waves, self.ramp_s = self._wave_spec(p), p["waves.ramp_s"]
            self.sim.set_waves(self.waves, ramp_s=self.ramp_s)
        except ValueError as exc:
            raise NodeConfigError(f"the sea state (waves.*): {exc}") from None
        self.get_logger().info(f"model ready in {time.perf_counter() - t_load:.1f} s ({n_states} memory states)")
        if self.steered:
            self.speed = float(self.sim.outputs().speed)   # the initial straight run's
            self.last_outputs = self.sim.outputs()
        else:
            self.speed = float(self.sim.tables.speed[self.sim.fn_index])
            self.last_outputs = None
        self.heading_deg, self.drift_deg, self.yaw_rate = p["heading_deg"], p["drift_deg"], 0.0
        self.heading_target = None  # a heading_deg change being turned to [deg]
        self.turn_rate = 0.0        # ENU yaw rate of the mean course over the last grid interval [rad/s]
        self._failures = 0          # callbacks that raised (logged, state kept)
        self._pending: dict = {}
        self._k = -1                # last tick done
        self._ahead = None          # the publication of grid point _k + 1, prepared by tick _k (_Frame)
        self.start_ns = None        # stamp of model time 0
        self.finished = False
        self.late_ticks = 0         # real-time ticks that came so late that grid points were not published
        self._lateness = collections.deque(maxlen=100_000)  # timer callback time - nominal tick time [ns]

        # ---------------------------------------------------------------- MCAP log
        try:
            self.log = McapLog(path, metadata={"node": self.get_fully_qualified_name(),
                                               "parameters": json.dumps(p), "speed": self.speed},
                               overwrite=p["mcap_overwrite"])
        except FileExistsError:
            raise NodeConfigError(f"mcap_path {path!r} exists: choose another file or set mcap_overwrite:=true"
                                  ) from None
        except OSError as exc:
            raise NodeConfigError(f"mcap_path: cannot write the MCAP log {path!r}: {exc.strerror or exc}") from None
        self.mcap_path = path
        self.commands_received = collections.Counter()   # actuator commands received (valid or not), per topic

        # ---------------------------------------------------------------- publishers, subscription
        self.odom_pub = self.create_publisher(Odometry, "~/odom", 10)
        self.pose_pub = self.create_publisher(PoseStamped, "~/pose", 10)
        self.wave_pub = self.create_publisher(PointStamped, "~/wave_elevation", 10)
        self.events_pub = self.create_publisher(String, "~/events", EVENTS_QOS)
        self.imu_pub = self.create_publisher(Imu, "~/imu", 10)
        self.clock_pub = self.create_publisher(ClockMsg, "/clock", 10) if self.ftrt else None
        self.tf_pub = self.create_publisher(TFMessage, "/tf", 100) if TFMessage is not None else None
        if self.steered:   # the actuator commands and state: std_msgs/Float64 each (units: README)
            self.cmd_subs = {name: self.create_subscription(Float64, f"~/{name}", self._guard(callback), 10, raw=True)
                             for name, callback in (("cmd_rudder", self.on_cmd_rudder),
                                                    ("cmd_propeller_rpm", self.on_cmd_propeller_rpm))}
            self.actuator_pubs = {name: self.create_publisher(Float64, f"~/{name}", 10)
                                  for name in ("rudder_angle", "shaft_rpm", "speed", "drift_angle")}
        else:
            self.cmd_subs = {"cmd_velocity": self.create_subscription(
                TwistStamped, "~/cmd_velocity", self._guard(self.on_cmd_velocity), 10, raw=True)}
            self.actuator_pubs = {}
        self.cmd_sub = self.cmd_subs.get("cmd_velocity")   # None with steering:=rudder
        self.add_pre_set_parameters_callback(self.on_pre_set_parameters)
        self.add_on_set_parameters_callback(self._guard(self.on_set_parameters, rejected=SetParametersResult(
            successful=False, reason="internal error while validating (logged); nothing changed")))
        self._channels = {pub: self.log.channel(pub.topic_name, type_name(pub.msg_type))
                          for pub in (self.odom_pub, self.pose_pub, self.imu_pub, self.wave_pub, self.events_pub)
                          + ((self.clock_pub,) if self.clock_pub else ()) + tuple(self.actuator_pubs.values())}
        self._tf_channel = self.log.channel("/tf", TF_TYPE)
        self._tf_serialize = serializer(TF_TYPE)
        self._cmd_channels = {name: self.log.channel(sub.topic_name, type_name(sub.msg_type))
                              for name, sub in self.cmd_subs.items()}
        self._odom, self._pose, self._wave, self._imu = Odometry(), PoseStamped(), PointStamped(), Imu()
        self._tf = TransformStamped()
        self._odom.header.frame_id = self._pose.header.frame_id = self._wave.header.frame_id = self.frame_id
        self._tf.header.frame_id = self.frame_id
        self._odom.child_frame_id = self._tf.child_frame_id = self._imu.header.frame_id = self.child_frame_id

        # ---------------------------------------------------------------- timers
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        if self.ftrt:
            self.timer = self.create_timer(0.001, self._guard(self.on_ftrt_batch), clock=wall)
        else:   # the node's clock: sim time too
            self.timer = self.create_timer(1.0 / self.rate_hz, self._guard(self.on_timer))
        self.flush_timer = self.create_timer(0.5, self._guard(self.log.flush_if_due), clock=wall)
        self.get_logger().info(f"{p['tables']}: U = {self.speed:.3f} m/s, {self.rate_hz:g} Hz"
                               f"{' faster than real time' if self.ftrt else ''}, log {path}"
                               f"{'' if self.tf_pub else '; /tf: tf2_msgs not installed, transforms logged only'}")

    def _guard(self, callback, rejected=None):
        """callback wrapped so that no exception escapes into the executor: it is logged (throttled) with an
        'error' event, the node's state stays as it was, `rejected` is returned."""
        name = getattr(callback, "__name__", "callback")

        def guarded(*args):
            try:
                return callback(*args)
            except Exception as exc:  # noqa: BLE001 - the node must keep running on its last good state
                self._failures += 1
                self.get_logger().error(f"{name} failed (last good state kept): {type(exc).__name__}: {exc}",
                                        throttle_duration_sec=1.0)
                try:
                    self._event({"event": "error", "source": name, "reason": f"{type(exc).__name__}: {exc}"})
                except Exception:  # noqa: BLE001 - the log itself failed: nothing more to do
                    pass
                return rejected

        guarded.__name__ = name
        return guarded

    # ------------------------------------------------------------------ parameters
    def _params(self, overrides=()) -> dict:
        p = {name: self.get_parameter(name).value for name in self._declared}
        p.update({par.name: par.value for par in overrides})
        return p

    @staticmethod
    def _wave_spec(p: dict):
        kind = p["waves.kind"]
        if kind not in WAVE_KINDS:
            raise InputError(f"waves.kind must be one of {', '.join(WAVE_KINDS)}, got {kind!r}")
        if kind == "none":
            return None
        if kind == "regular":
            return RegularWaveSpec(p["waves.amplitude"], p["waves.period"], p["waves.direction_deg"])
        return IrregularSeaSpec(p["waves.hs"], p["waves.tp"], p["waves.direction_deg"], spectrum=kind,
                                gamma=p["waves.gamma"], spreading_s=p["waves.spreading_s"],
                                n_frequencies=p["waves.n_frequencies"], seed=p["waves.seed"])

    def _check_waves(self, spec):
        """The model's own sea-state checks (the steered ship: those of its first speed's seakeeping model, the same
        table for every speed)."""
        (self.sim.wave_models[0] if self.steered else self.sim).check_waves(spec)

    def on_pre_set_parameters(self, params):
        """Before rclpy's own checks (declared name, read-only, type, range), which refuse without calling
        on_set_parameters: the same checks here, so that such a refusal is logged and announced on ~/events naming
        the parameter; an unknown name is refused with the close declared one. Returns params unchanged."""
        unknown, reason = [], None
        try:
            spec = {name: (default, runtime, rng) for name, default, runtime, rng, _ in PARAMETERS}
            for par in params:
                if par.name == "use_sim_time":
                    continue
                if par.name not in spec:
                    close = difflib.get_close_matches(par.name, self._declared, n=1)
                    unknown.append(f"{par.name!r}" + (f" (did you mean {close[0]!r}?)" if close else ""))
                    continue
                default, runtime, rng = spec[par.name]
                want = _PARAMETER_TYPE[type(default)]
                if reason is None and not runtime:
                    reason = f"{par.name} is read-only (a start-up parameter)"
                elif reason is None and par.type_ != want:
                    reason = (f"{par.name} must be a {want.name.lower()}, got {par.type_.name.lower()} "
                              f"{_short(par.value)!r}" + (" (float parameters need a float literal, e.g. 3.0)"
                                                        if want == Parameter.Type.DOUBLE else ""))
                elif reason is None and rng is not None and not rng[0] <= par.value <= rng[1]:
                    reason = f"{par.name} = {_short(par.value)!r} is outside [{rng[0]:g}, {rng[1]:g}]"
            if unknown:
                reason = f"unknown parameter(s) {', '.join(unknown)}: see ship-motion-node --help"
            if reason is not None:
                self.get_logger().warning(f"rejected {', '.join(sorted(par.name for par in params))}: {reason}")
                self._event({"event": "parameters", "accepted": False,
                             "changes": {par.name: _short(par.value) for par in params}, "reason": reason})
        except Exception as exc:  # noqa: BLE001 - a report only: rclpy still decides
            self._failures += 1
            self.get_logger().error(f"on_pre_set_parameters failed: {type(exc).__name__}: {exc}",
                                    throttle_duration_sec=1.0)
        if unknown:   # (rclpy's own refusal of an undeclared name lists no names)
            raise rclpy.exceptions.ParameterNotDeclaredException(unknown)
        return list(params)

    def on_set_parameters(self, params) -> SetParametersResult:
        """Validate a change (through the model's checks) and queue it for the next tick; reject invalid ones."""
        names = {par.name for par in params}
        new = self._params(params)
        pending = {}
        try:
            if any(n.startswith("waves.") for n in names):
                spec = self._wave_spec(new)
                self._check_waves(spec)
                if spec != self._pending.get("waves", (self.waves,))[0]:  # (a new ramp_s alone: for the next)
                    pending["waves"] = (spec, float(new["waves.ramp_s"]))
            if self.steered and names & {"drift_deg", "heading_deg"}:
                raise InputError("with steering:=rudder the heading and the drift angle follow from the rudder and "
                                 "propeller commands (~/cmd_rudder, ~/cmd_propeller_rpm); heading_deg is the "
                                 "initial heading only")
            if "drift_deg" in names:
                self.sim.check_drift(new["drift_deg"])
                pending["drift"] = float(new["drift_deg"])
            if "heading_deg" in names:
                if not math.isfinite(new["heading_deg"]):
                    raise InputError(f"heading_deg = {new['heading_deg']} must be finite")
                pending["heading"] = float(new["heading_deg"])
                self._pending.pop("yaw_rate", None)   # the heading change replaces a command's turn
        except InputError as exc:   # the reason names the parameters of the request (the library's, the model's terms)
            reason = f"{', '.join(sorted(names))}: {exc}"
            self.get_logger().warning(f"rejected {reason}")
            self._event({"event": "parameters", "accepted": False, "changes": {par.name: par.value for par in params},
                         "reason": reason})
            return SetParametersResult(successful=False, reason=reason)
        self._pending.update(pending)
        self._event({"event": "parameters", "accepted": True, "changes": {par.name: par.value for par in params}})
        return SetParametersResult(successful=True)

    # ------------------------------------------------------------------ input
    def on_cmd_velocity(self, data: bytes):
        """The manoeuvring model's low-frequency body velocity (FLU): beta0 = atan2(v, u), yaw rate angular.z.
        linear.z, angular.x and angular.y are ignored (no commanded heave, roll or pitch), but must be finite."""
        self.log.write(self._cmd_channels["cmd_velocity"], data, self._now_ns())
        try:
            msg = deserialize_message(data, TwistStamped)
        except Exception as exc:  # noqa: BLE001 - malformed CDR
            self._reject(f"undecodable message ({type(exc).__name__})")
            return
        lin, ang = msg.twist.linear, msg.twist.angular
        u, v, r = lin.x, lin.y, ang.z
        try:
            if msg.header.frame_id != self.child_frame_id:
                raise InputError(f"frame_id {msg.header.frame_id!r} is not the body frame {self.child_frame_id!r}")
            bad = [f"{name} = {c}" for name, c in (("linear.x", lin.x), ("linear.y", lin.y), ("linear.z", lin.z),
                                                   ("angular.x", ang.x), ("angular.y", ang.y), ("angular.z", ang.z))
                   if not math.isfinite(c)]
            if bad:
                raise InputError(f"non-finite velocity component(s) {', '.join(bad)}")
            if abs(r) > self.max_turn_rate:
                raise InputError(f"turn rate angular.z = {r:.6g} rad/s beyond max_turn_rate_deg_s = "
                                 f"{math.degrees(self.max_turn_rate):g} deg/s")
            speed, tol = math.hypot(u, v), self.get_parameter("speed_tolerance").value
            if u <= 0 or not abs(speed - self.speed) <= tol * self.speed:   # (hypot may overflow to inf)
                raise InputError(f"speed {speed:.6g} m/s (u = {u:.6g}) is not within {100 * tol:g} % of the "
                                 f"table's {self.speed:.3f} m/s")
            beta = math.degrees(math.atan2(v, u))
            self.sim.check_drift(beta)
        except InputError as exc:
            self._reject(str(exc))
            return
        self._pending.update(drift=beta, yaw_rate=float(r))
        self._pending.pop("heading", None)   # the command's turn replaces a heading change not yet applied

    def on_cmd_rudder(self, data: bytes):
        """steering:=rudder: rudder-angle command [rad, + turns to starboard], std_msgs/Float64."""
        self._actuator_command(data, "cmd_rudder", "rudder", 0)

    def on_cmd_propeller_rpm(self, data: bytes):
        """steering:=rudder: shaft-speed command [rpm, >= 0], std_msgs/Float64."""
        self._actuator_command(data, "cmd_propeller_rpm", "rpm", 1)

    def _actuator_command(self, data: bytes, topic: str, key: str, index: int):
        """Log, decode and check a command with the manoeuvring model's own check (finite; rpm >= 0); queue it for
        the next tick. Values beyond the actuator limits are accepted: the library's actuator models saturate them."""
        self.log.write(self._cmd_channels[topic], data, self._now_ns())
        self.commands_received[topic] += 1
        try:
            value = deserialize_message(data, Float64).data
        except Exception as exc:  # noqa: BLE001 - malformed CDR
            self._reject(f"undecodable message ({type(exc).__name__})", topic)
            return
        command = list(self.sim.command)
        command[index] = value
        try:
            self.sim.manoeuvring.check_command(command)
        except ValueError as exc:
            self._reject(str(exc), topic)
            return
        self._pending[key] = float(value)

    def _on_model_warning(self, message: str):
        """The library's warnings (speed or drift angle outside the table: clamped coefficients) -> log and events."""
        if self.log is None:
            self._model_warnings.append(message)
            return
        self.get_logger().warning(message)
        self._event({"event": "model_warning", "message": message})

    def _reject(self, reason: str, source: str = "cmd_velocity"):
        self.get_logger().warning(f"{source} ignored (last good input kept): {reason}", throttle_duration_sec=1.0)
        self._event({"event": "rejected_input", "source": source, "reason": reason})

    # ------------------------------------------------------------------ time
    def _stamp_ns(self, k: int) -> int:
        return self.start_ns + round(k * 1e9 / self.rate_hz)

    def _now_ns(self) -> int:
        if self.ftrt:  # the node's own simulated time
            return self._stamp_ns(max(self._k, 0)) if self.start_ns is not None else time.time_ns()
        return self.get_clock().now().nanoseconds

    def _start(self, start_ns: int):
        self.start_ns = start_ns
        self._event({"event": "start", "k": 0, "t": 0.0, "stamp_ns": start_ns, "rate_hz": self.rate_hz,
                     "dt": self.sim.dt, "heading_deg": self.heading_deg, "drift_deg": self.drift_deg,
                     "waves": spec_to_json(self.waves), "ramp_s": self.ramp_s, "speed": self.speed,
                     "max_drift_deg": self.sim.max_drift_deg, "faster_than_real_time": self.ftrt,
                     "max_turn_rate_deg_s": math.degrees(self.max_turn_rate),
                     "frame_id": self.frame_id, "child_frame_id": self.child_frame_id,
                     "steering": "rudder" if self.steered else "cmd_velocity"})
        if self.steered:
            m = self.sim.manoeuvring
            self._event({"event": "steering", "k": 0, "coefficients": m.coeffs.name,
                         "rudder_command": float(self.sim.command[0]), "rpm_command": float(self.sim.command[1]),
                         "rudder_max_deg": math.degrees(m.actuators.rudder_max),
                         "rudder_rate_max_deg_s": math.degrees(m.actuators.rudder_rate_max),
                         "shaft_max_rpm": m.actuators.shaft_max_rpm, "table_speeds": self.sim.speeds.tolist()})
        for message in self._model_warnings:
            self._on_model_warning(message)
        self._model_warnings.clear()

    def on_timer(self):
        """Real time (the node's clock, sim time with use_sim_time): the grid tick nearest to now."""
        now = self.get_clock().now().nanoseconds
        until = self.timer.time_until_next_call()
        # the timer's own schedule: this call's nominal time (the latest period boundary <= now)
        nominal = now if until is None else now + until - self.timer.timer_period_ns
        if self.start_ns is None:
            if now == 0:      # use_sim_time and no /clock yet
                return
            self._start(nominal)
        k = round((nominal - self.start_ns) * self.rate_hz * 1e-9)
        if self._k >= 0 and (k - self._k > max(1, MAX_CATCH_UP_S * self.rate_hz) or k < self._k - 1):
            # the clock jumped (forward beyond the catch-up bound, or back by more than a period): the grid
            # continues from the next tick at this time (its new start announced), the model is not stepped across
            old = self.start_ns
            self.start_ns = nominal - round((self._k + 1) * 1e9 / self.rate_hz)
            self._event({"event": "clock_jump", "k": self._k + 1, "jump_s": (self.start_ns - old) * 1e-9,
                         "stamp_ns": self._stamp_ns(self._k + 1), "start_stamp_ns": self.start_ns})
            self.get_logger().warning(f"the clock jumped by {(self.start_ns - old) * 1e-9:.6g} s: the grid "
                                      f"continues from tick {self._k + 1} at the new time", throttle_duration_sec=1.0)
            k = self._k + 1
        if self.k_end is not None:
            k = min(k, self.k_end)
        if k <= self._k:
            return
        self.late_ticks += k - self._k - 1 if self._k >= 0 else 0
        self._lateness.append(now - self._stamp_ns(k))
        self.tick(k)

    def on_ftrt_batch(self):
        """Faster than real time: ticks for up to 20 ms of wall time (other callbacks run in between), paced to
        realtime_factor if it is > 0."""
        if self.start_ns is None:
            self._start(time.time_ns())
            self._wall0 = time.monotonic()
        rtf = self.get_parameter("realtime_factor").value
        wall_end = time.monotonic() + 0.02
        while not self.finished:
            k = self._k + 1
            if rtf > 0 and time.monotonic() < self._wall0 + k / (self.rate_hz * rtf):
                break
            self.tick(k)
            if time.monotonic() >= wall_end:
                break

    def tick(self, k: int):
        """Publish the state at grid point k, apply the pending inputs, then advance to k + 1 and prepare its
        publication for the next tick (latency hiding: the timer's call publishes at once, the model's step and the
        serialisation follow it). Grid points between the last tick and k (a late real-time call) are advanced
        through without publishing them. The operations on the model, per grid point j, are those of stepping
        without the look-ahead: advance_to(t_j); if j == k, publish, apply the pending inputs; _turn() (the
        cmd_velocity mode); only the advance to t_(k+1) and the outputs there are done at the end of tick k instead
        of at the start of tick k + 1 (nothing else acts on the model in between: inputs only queue)."""
        for j in range(self._k + 1, k + 1):
            frame, self._ahead = self._ahead, None
            if frame is None or frame.k != j:   # nothing prepared for j: the first tick, a late tick's later grid
                #                                   points, or the look-ahead failed
                frame = None
                out = self.sim.advance_to(j / self.rate_hz)
            if j == k:
                self._k = k
                self._publish(frame if frame is not None else self._prepare(k, out), self._stamp_ns(k))
                self._apply_pending(k)
            if not self.steered:
                self._turn()
        self._k = k
        if self.k_end is not None and k >= self.k_end:
            self.stop("duration")
        elif not self.finished:   # the next grid point, ready for the next tick
            self._ahead = self._prepare(k + 1, self.sim.advance_to((k + 1) / self.rate_hz))

    def _turn(self):
        """The mean course over the next grid interval: towards a heading_deg target at max_turn_rate, else at the
        commanded yaw rate (ENU, z up: the compass heading turns the other way). Sets turn_rate [rad/s, ENU]."""
        step_deg = 0.0
        if self.heading_target is not None:
            rest = (self.heading_target - self.heading_deg + 180.0) % 360.0 - 180.0   # shortest way, [-180, 180)
            max_step = math.degrees(self.max_turn_rate) / self.rate_hz
            step_deg = max(-max_step, min(max_step, rest))
            if abs(rest) <= max_step:
                self.heading_target = None
        elif self.yaw_rate != 0.0:
            step_deg = -math.degrees(self.yaw_rate) / self.rate_hz
        self.turn_rate = -math.radians(step_deg) * self.rate_hz
        if step_deg != 0.0:
            self.heading_deg = (self.heading_deg + step_deg) % 360.0
            self.sim.set_heading(self.heading_deg)

    def _apply_pending(self, k: int):
        if not self._pending:
            return
        pend, self._pending = self._pending, {}
        ev = {"event": "apply", "k": k, "t": k / self.rate_hz, "stamp_ns": self._stamp_ns(k)}
        try:
            if "waves" in pend:
                self.waves, self.ramp_s = pend["waves"]
                self.sim.set_waves(self.waves, ramp_s=self.ramp_s)
                ev.update(waves=spec_to_json(self.waves), ramp_s=self.ramp_s)
            if "drift" in pend:
                self.drift_deg = pend["drift"]
                self.sim.set_drift(self.drift_deg)
                ev["drift_deg"] = self.drift_deg
            if "yaw_rate" in pend:
                self.yaw_rate = ev["yaw_rate"] = pend["yaw_rate"]
                self.heading_target = None
            if "heading" in pend:   # turned to at max_turn_rate from now on; the commanded yaw rate ends
                self.heading_target = ev["heading_target_deg"] = pend["heading"] % 360.0
                self.yaw_rate = 0.0
            if "rudder" in pend:
                self.sim.set_rudder(pend["rudder"])
                ev["rudder_command"] = pend["rudder"]
            if "rpm" in pend:
                self.sim.set_rpm(pend["rpm"])
                ev["rpm_command"] = pend["rpm"]
        except ValueError as exc:  # validated before: should not happen
            self.get_logger().warning(f"input not applied: {exc}")
            ev["error"] = str(exc)
        self._event(ev)

    # ------------------------------------------------------------------ output
    def _send(self, pub, msg, stamp_ns: int | None = None):
        """Publish and log (events; a tick's outputs: _publish): log_time = the node's clock now (one clock for
        every record of the file, so log times never decrease), publish_time = stamp_ns if given, else the same
        now."""
        data = serialize_message(msg)
        pub.publish(data)
        now = self._now_ns()
        self.log.write(self._channels[pub], data, now, now if stamp_ns is None else stamp_ns)

    def _prepare(self, k: int, o) -> "_Frame":
        """The publication of grid point k from the model's outputs o there (taken right after advance_to(t_k),
        before any input or turn of tick k): ENU pose and twist, the IMU (the turn rate of the interval that led to
        t_k) and every message serialised, stamped for the present start stamp."""
        e = ned_to_enu(o.north, o.east, o.down, o.roll, o.pitch, o.yaw, o.u, o.v, o.w, o.p, o.q, o.r)
        if self.steered:   # o.r is the manoeuvring yaw rate + the wave-frequency one
            imu = self.sim.imu(outputs=o)
        else:
            imu = self.sim.imu(turn_rate=-self.turn_rate, outputs=o)   # the model's NED turn sense
        frame = _Frame(k, o, e, imu)
        self._serialize(frame, self._stamp_ns(k))
        return frame

    def _serialize(self, frame: "_Frame", stamp_ns: int):
        """frame's messages stamped stamp_ns: [(publisher or None for the log only, log channel, CDR bytes)]."""
        o, e, imu = frame.outputs, frame.enu, frame.imu
        st = _stamp(stamp_ns)
        out = []
        if self.clock_pub is not None:
            out.append((self.clock_pub, self._channels[self.clock_pub], serialize_message(ClockMsg(clock=st))))
        od, ps, wv, im, tf = self._odom, self._pose, self._wave, self._imu, self._tf
        od.header.stamp = ps.header.stamp = wv.header.stamp = im.header.stamp = tf.header.stamp = st
        pos, ori = od.pose.pose.position, od.pose.pose.orientation
        pos.x, pos.y, pos.z = e.position
        ori.x, ori.y, ori.z, ori.w = e.orientation
        lin, ang = od.twist.twist.linear, od.twist.twist.angular
        lin.x, lin.y, lin.z = e.linear_velocity
        ang.x, ang.y, ang.z = imu.angular_velocity  # incl. the turn
        ps.pose = od.pose.pose
        wv.point.x, wv.point.y, wv.point.z = e.position[0], e.position[1], float(o.wave_elevation)
        im.orientation = od.pose.pose.orientation
        im.angular_velocity = od.twist.twist.angular
        a = im.linear_acceleration
        a.x, a.y, a.z = imu.linear_acceleration
        t, r = tf.transform.translation, tf.transform.rotation
        t.x, t.y, t.z = e.position
        r.x, r.y, r.z, r.w = e.orientation
        for pub, msg in ((self.odom_pub, od), (self.pose_pub, ps), (self.imu_pub, im), (self.wave_pub, wv)):
            out.append((pub, self._channels[pub], serialize_message(msg)))
        if self.tf_pub is not None:
            out.append((self.tf_pub, self._tf_channel, serialize_message(TFMessage(transforms=[tf]))))
        else:
            out.append((None, self._tf_channel, self._tf_serialize({"transforms": [tf]})))
        if self.actuator_pubs:
            for name, value in (("rudder_angle", o.rudder_angle), ("shaft_rpm", o.shaft_rpm), ("speed", o.speed),
                                ("drift_angle", o.drift_angle)):
                pub = self.actuator_pubs[name]
                out.append((pub, self._channels[pub], serialize_message(Float64(data=float(value)))))
        frame.stamp_ns, frame.messages = stamp_ns, out

    def _publish(self, frame: "_Frame", stamp_ns: int):
        """Publish and log a prepared frame, stamped stamp_ns (re-serialised if the grid's start stamp moved since
        it was prepared: a clock jump); log_time of each record as in _send."""
        if frame.stamp_ns != stamp_ns:
            self._serialize(frame, stamp_ns)
        self.last_outputs = frame.outputs
        for pub, channel, data in frame.messages:   # every message out first: the latency-critical part
            if pub is not None:
                pub.publish(data)
        _yield_cpu()   # let the middleware's threads send them before the log writes and the next step take the CPU
        for pub, channel, data in frame.messages:
            self.log.write(channel, data, self._now_ns(), stamp_ns)

    def _event(self, d: dict):
        d.setdefault("k", self._k)
        self._send(self.events_pub, String(data=json.dumps(d)))

    def step(self) -> bool:
        """Faster than real time with the caller as the clock (its timer cancelled; run_autopilot_demo): the next
        tick. Returns whether the node is still running."""
        if self.start_ns is None:
            self._start(time.time_ns())
            self._wall0 = time.monotonic()
        if not self.finished:
            self.tick(self._k + 1)
        return not self.finished

    def timer_lateness_ms(self) -> dict:
        """Real-time mode: p50, p99 and max of |timer callback time - nominal tick time| [ms] (the node's own
        view of its jitter; empty faster than real time)."""
        if not self._lateness:
            return {}
        a = sorted(abs(x) * 1e-6 for x in self._lateness)
        return {"p50": a[len(a) // 2], "p99": a[min(len(a) - 1, int(0.99 * len(a)))], "max": a[-1], "n": len(a)}

    # ------------------------------------------------------------------ stop
    def stop(self, reason: str = "stopped"):
        """Stop the timers, announce the stop and close the MCAP log (idempotent)."""
        if self.finished:
            return
        self.finished = True
        self.timer.cancel()
        self.flush_timer.cancel()
        self._event({"event": "stop", "reason": reason, "k": self._k, "t": max(self._k, 0) / self.rate_hz,
                     "late_ticks": self.late_ticks, "timer_lateness_ms": self.timer_lateness_ms(),
                     "failed_callbacks": self._failures, "log_time_clamped": self.log.clamped,
                     "counts": dict(self.log.counts)})
        self.log.close()
        self.get_logger().info(f"stopped ({reason}) at t = {max(self._k, 0) / self.rate_hz:.2f} s; "
                               f"log {self.mcap_path}: {sum(self.log.counts.values())} messages")


# ---------------------------------------------------------------------------------------------------- entry points
def _spin_until_done(node: ShipMotionNode, executor, should_stop=lambda: False):
    while not node.finished and not should_stop():
        executor.spin_once(timeout_sec=0.1)


def main(argv=None) -> int:
    """ship-motion-node [--ros-args -p tables:=FILE.npz ...]: runs until the duration is reached or SIGINT/SIGTERM
    (exit 0; the MCAP log is closed properly); exit 2 with a message for a missing or invalid parameter."""
    args = list(sys.argv if argv is None else [sys.argv[0], *argv])
    from rclpy.utilities import remove_ros_args

    try:
        own = remove_ros_args(args)[1:]
    except Exception:  # noqa: BLE001 - malformed --ros-args: rclpy.init reports it below
        own = [a for a in args[1:] if a in ("-h", "--help")]
    if "-h" in own or "--help" in own:
        print(help_text())
        return 0
    if own:
        print(f"ship-motion-node: error: unexpected argument(s) {' '.join(own)} (parameters go after --ros-args "
              f"as -p NAME:=VALUE; see --help)", file=sys.stderr)
        return 2
    stop = {"signal": None}

    def _handler(signum, _frame):
        stop["signal"] = signal.Signals(signum).name

    rclpy.init(args=args, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    old = {s: signal.signal(s, _handler) for s in (signal.SIGINT, signal.SIGTERM)}
    node = None
    try:
        try:
            node = ShipMotionNode()
        except NodeConfigError as exc:
            print(f"ship-motion-node: error: {exc}", file=sys.stderr)
            return 2
        except rclpy.exceptions.InvalidParameterTypeException as exc:
            print(f"ship-motion-node: error: {exc} (float parameters need a float literal, e.g. rate_hz:=50.0)",
                  file=sys.stderr)
            return 2
        except rclpy.exceptions.InvalidParameterValueException as exc:
            print(f"ship-motion-node: error: {exc}", file=sys.stderr)
            return 2
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        _spin_until_done(node, executor, lambda: stop["signal"] is not None)
        node.stop(stop["signal"] or "duration")
        executor.shutdown(timeout_sec=0.1)
        return 0
    finally:
        if node is not None:
            node.stop("exception")
            node.destroy_node()
        for s, h in old.items():
            signal.signal(s, h)
        if rclpy.ok():
            rclpy.shutdown()


def init_context(domain_id: int | None = None, localhost_only: bool = True):
    """A fresh rclpy context for an in-process run (its own domain_id, default ROS_DOMAIN_ID; localhost_only:
    discovery on this machine unless ROS_AUTOMATIC_DISCOVERY_RANGE is set, which the middleware reads at init)."""
    from rclpy.context import Context

    ctx = Context()
    key = "ROS_AUTOMATIC_DISCOVERY_RANGE"
    saved = os.environ.get(key)
    if localhost_only and saved is None:
        os.environ[key] = "LOCALHOST"
    try:
        rclpy.init(context=ctx, domain_id=domain_id, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    finally:
        if saved is None:
            os.environ.pop(key, None)
    return ctx


def run_demo(tables_path: str, mcap_path: str, duration_s: float = 600.0, hs: float = 3.0, tp: float = 10.0,
             wave_from_deg: float = 270.0, drift_deg: float = -5.0, heading_deg: float = 0.0,
             spectrum: str = "jonswap", rate_hz: float = 20.0, seed: int = 1, domain_id: int | None = None,
             localhost_only: bool = True, mcap_overwrite: bool = False) -> dict:
    """Run the node in this process, faster than real time, for duration_s of model time (default: the demo's
    S-175 drifting in an irregular JONSWAP beam sea from port, Hs 3 m, Tp 10 s, beta0 = -5 deg), writing its MCAP
    log to mcap_path. Uses its own rclpy context (domain_id: default ROS_DOMAIN_ID; localhost_only: discovery on
    this machine only unless ROS_AUTOMATIC_DISCOVERY_RANGE is set). Returns statistics: steps,
    published counts per topic, wall time, real-time factor, the log path."""
    from rclpy.parameter import Parameter

    ctx = init_context(domain_id, localhost_only)
    try:
        overrides = [Parameter("tables", value=str(tables_path)), Parameter("mcap_path", value=str(mcap_path)),
                     Parameter("mcap_overwrite", value=bool(mcap_overwrite)),
                     Parameter("faster_than_real_time", value=True), Parameter("duration", value=float(duration_s)),
                     Parameter("rate_hz", value=float(rate_hz)), Parameter("heading_deg", value=float(heading_deg)),
                     Parameter("drift_deg", value=float(drift_deg)), Parameter("waves.kind", value=spectrum),
                     Parameter("waves.hs", value=float(hs)), Parameter("waves.tp", value=float(tp)),
                     Parameter("waves.direction_deg", value=float(wave_from_deg)),
                     Parameter("waves.seed", value=int(seed))]
        t0 = time.perf_counter()
        node = ShipMotionNode(context=ctx, parameter_overrides=overrides)
        t1 = time.perf_counter()
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        try:
            _spin_until_done(node, executor)
        finally:
            node.stop("duration")
            executor.shutdown(timeout_sec=0.1)
            node.destroy_node()
        wall = time.perf_counter() - t1
        return {"mcap_path": node.mcap_path, "duration_s": node._k / node.rate_hz, "ticks": node._k + 1,
                "counts": dict(node.log.counts), "messages": sum(node.log.counts.values()),
                "setup_s": t1 - t0, "wall_s": wall, "realtime_factor": (node._k / node.rate_hz) / wall}
    finally:
        rclpy.shutdown(context=ctx)


if __name__ == "__main__":
    sys.exit(main())
