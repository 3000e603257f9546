"""An example heading autopilot: a PID on the compass-heading error that publishes the rudder command of the ship node
in its steered mode (ship-motion-node --ros-args -p steering:=rudder). Control only; the ship is the library's.

    ship-autopilot --ros-args -p course_deg:=30.0 -p kp:=1.5 -p kd:=30.0

Heading from the ship's odometry (or IMU) orientation: the REP 103 quaternion of the body FLU axes in ENU, ENU yaw
psi_enu = atan2(2 (w z + x y), 1 - 2 (y^2 + z^2)), compass heading psi = pi/2 - psi_enu (clockwise from north); its
rate from the body angular velocity, dpsi/dt = -omega_z (FLU, z up; exact for a level ship, the roll and pitch
terms are second order). The error e = wrap(psi_set - psi) lies in [-pi, pi): the shorter way round, so a course of
359 deg seen from 1 deg is an error of -2 deg. Rudder (+ turns to starboard, i.e. increases psi):

    delta_c = sat(kp e + ki I - kd dpsi/dt, +-rudder_limit),     I = integral of e dt

with the derivative on the measured rate (a course change does not kick the rudder), both measurements through
filter_order (default 2) first-order low-pass stages of time constant filter_s in cascade (the wave-frequency yaw:
less rudder activity; each stage x_f += dt/(filter_s + dt) (x - x_f), on the circle for the heading), anti-windup
by conditional integration (I is not integrated while the output is saturated and e would drive it further), and an
optional course-change rate limit (the setpoint moves towards course_deg at max_course_rate_deg_s). Parameters and
topics: ros2_node/README.md.
"""

from __future__ import annotations

import math
import os
import signal
import sys
import time

import numpy as np

__all__ = ["HeadingPID", "wrap_angle", "compass_heading_from_quaternion", "sign_changes", "AutopilotNode", "main",
           "run_autopilot_demo", "AUTOPILOT_PARAMETERS"]

NODE_NAME = "autopilot"
HEADING_SOURCES = ("odom", "imu")

# name, default, run time changeable, range (or None), meaning
AUTOPILOT_PARAMETERS = (
    ("course_deg", 0.0, True, (-360.0, 720.0), "course to hold [deg, compass: clockwise from north]"),
    ("kp", 1.5, True, (0.0, 100.0), "proportional gain [rad of rudder per rad of heading error]"),
    ("ki", 0.002, True, (0.0, 10.0), "integral gain [1/s]"),
    ("kd", 40.0, True, (0.0, 1000.0), "derivative gain [s] (on the measured heading rate)"),
    ("rudder_limit_deg", 10.0, True, (0.1, 90.0), "rudder command limit [deg] (the steering gear saturates too)"),
    ("filter_s", 4.0, True, (0.0, 60.0), "time constant of each low-pass stage on heading and rate [s], 0 = none"),
    ("filter_order", 2, False, (1, 2), "low-pass stages in cascade (1 or 2)"),
    ("max_course_rate_deg_s", 0.0, True, (0.0, 30.0), "course change: setpoint rate [deg/s], 0 = a step"),
    ("rate_hz", 5.0, False, (0.1, 100.0), "command rate [Hz] (on the stamps of the measurements)"),
    ("heading_source", "odom", False, None, "odom (nav_msgs/Odometry) | imu (sensor_msgs/Imu)"),
    ("odom_topic", "/ship_motion/odom", False, None, "odometry topic (heading_source odom)"),
    ("imu_topic", "/ship_motion/imu", False, None, "IMU topic (heading_source imu)"),
    ("rudder_topic", "/ship_motion/cmd_rudder", False, None, "rudder command topic (std_msgs/Float64, rad)"),
)


def wrap_angle(a: float) -> float:
    """a [rad] wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def compass_heading_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Compass heading [rad, clockwise from north, in [0, 2 pi)] of the body x axis from the REP 103 quaternion of
    the FLU body in ENU (the ZYX yaw: exact whatever the roll and pitch)."""
    yaw_enu = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return (math.pi / 2.0 - yaw_enu) % (2.0 * math.pi)


class HeadingPID:
    """The heading controller (module docstring): update(heading, heading_rate, t) -> rudder command [rad].
    Gains in SI: kp [-], ki [1/s], kd [s]; rudder_limit [rad]; filter_s [s] per stage, filter_order stages (1, 2);
    max_course_rate [rad/s] (0 = step)."""

    def __init__(self, kp=1.5, ki=0.002, kd=40.0, rudder_limit=math.radians(10.0), filter_s=4.0, course=0.0,
                 max_course_rate=0.0, filter_order=2):
        self.kp, self.ki, self.kd = float(kp), float(ki), float(kd)
        self.rudder_limit, self.filter_s, self.max_course_rate = float(rudder_limit), float(filter_s), \
            float(max_course_rate)
        self.course = float(course)        # the commanded course [rad]
        self.filter_order = int(filter_order)
        if self.filter_order not in (1, 2):
            raise ValueError(f"filter_order must be 1 or 2, got {filter_order!r}")
        self.reset()

    def reset(self):
        self.integral = 0.0                # I [rad s]
        self.t = None                      # time of the last update [s]
        self.heading_f = self.rate_f = None
        self._stage = None                 # the first stage (heading, rate) of a second-order filter
        self.setpoint = None               # the (rate-limited) setpoint [rad]
        self.error = 0.0
        self.saturated = False
        self.rudder = 0.0

    def update(self, heading: float, heading_rate: float, t: float) -> float:
        """heading [rad, compass], heading_rate [rad/s, d heading/dt], t [s]: the rudder command [rad]."""
        if not (math.isfinite(heading) and math.isfinite(heading_rate) and math.isfinite(t)):
            raise ValueError(f"non-finite measurement heading {heading}, rate {heading_rate}, t {t}")
        dt = 0.0 if self.t is None else t - self.t
        if dt < 0.0:
            raise ValueError(f"time went back from {self.t} s to {t} s")
        self.t = t
        if self.heading_f is None:
            self.heading_f, self.rate_f = heading, heading_rate
            self._stage = [heading, heading_rate]
            self.setpoint = self.course if self.max_course_rate <= 0.0 else heading
        else:
            a = 1.0 if self.filter_s <= 0.0 else dt / (self.filter_s + dt)
            if self.filter_order == 2:   # two equal first-order stages in cascade
                self._stage[0] += a * wrap_angle(heading - self._stage[0])
                self._stage[1] += a * (heading_rate - self._stage[1])
                heading, heading_rate = self._stage
            self.heading_f += a * wrap_angle(heading - self.heading_f)   # on the circle: no jump at 0/360
            self.rate_f += a * (heading_rate - self.rate_f)
        rest = wrap_angle(self.course - self.setpoint)
        if self.max_course_rate > 0.0:
            step = self.max_course_rate * dt
            self.setpoint += max(-step, min(step, rest))
        else:
            self.setpoint = self.course
        e = wrap_angle(self.setpoint - self.heading_f)
        self.error = e
        integral = self.integral + e * dt
        u = self.kp * e + self.ki * integral - self.kd * self.rate_f
        self.saturated = abs(u) > self.rudder_limit
        if not (self.saturated and e * u > 0.0):   # conditional integration (anti-windup)
            self.integral = integral
        u = self.kp * e + self.ki * self.integral - self.kd * self.rate_f
        self.rudder = max(-self.rudder_limit, min(self.rudder_limit, u))
        return self.rudder


# ------------------------------------------------------------------------------------------------------ the node
def _node_classes():
    """The ROS node class (rclpy imported here: HeadingPID and the functions above need no ROS)."""
    from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType,
                                    SetParametersResult)
    from rclpy.node import Node
    from std_msgs.msg import Float64

    class AutopilotNode(Node):
        """Subscribes the ship's odometry (or IMU), publishes std_msgs/Float64 rudder commands [rad] at rate_hz
        (timed by the measurements' stamps, so it runs on simulated time as well as real time); course and gains
        can be changed at run time."""

        def __init__(self, **kwargs):
            super().__init__(NODE_NAME, **kwargs)
            for name, default, runtime, rng, meaning in AUTOPILOT_PARAMETERS:
                if isinstance(default, float):
                    d = ParameterDescriptor(description=meaning, type=ParameterType.PARAMETER_DOUBLE,
                                            read_only=not runtime)
                    d.floating_point_range = [FloatingPointRange(from_value=rng[0], to_value=rng[1], step=0.0)]
                elif isinstance(default, int):
                    d = ParameterDescriptor(description=meaning, type=ParameterType.PARAMETER_INTEGER,
                                            read_only=not runtime)
                    d.integer_range = [IntegerRange(from_value=rng[0], to_value=rng[1], step=1)]
                else:
                    d = ParameterDescriptor(description=meaning, type=ParameterType.PARAMETER_STRING,
                                            read_only=not runtime)
                self.declare_parameter(name, default, d)
            unknown = sorted(set(getattr(self, "_parameter_overrides", {}))
                             - {n for n, *_ in AUTOPILOT_PARAMETERS} - {"use_sim_time"})
            if unknown:
                raise ValueError(f"unknown parameter(s) {', '.join(unknown)}: see ship-autopilot --help")
            p = {n: self.get_parameter(n).value for n, *_ in AUTOPILOT_PARAMETERS}
            if p["heading_source"] not in HEADING_SOURCES:
                raise ValueError(f"heading_source must be one of {', '.join(HEADING_SOURCES)}, "
                                 f"got {p['heading_source']!r}")
            self.pid = HeadingPID(kp=p["kp"], ki=p["ki"], kd=p["kd"], rudder_limit=math.radians(p["rudder_limit_deg"]),
                                  filter_s=p["filter_s"], course=math.radians(p["course_deg"]),
                                  max_course_rate=math.radians(p["max_course_rate_deg_s"]),
                                  filter_order=p["filter_order"])
            self.period_ns = round(1e9 / p["rate_hz"])
            self._next_ns = None
            self.n_measurements = self.n_commands = self.n_rejected = 0
            self.rudder_pub = self.create_publisher(Float64, p["rudder_topic"], 10)
            if p["heading_source"] == "odom":
                from nav_msgs.msg import Odometry

                self.sub = self.create_subscription(Odometry, p["odom_topic"], self.on_odom, 100)
            else:
                from sensor_msgs.msg import Imu

                self.sub = self.create_subscription(Imu, p["imu_topic"], self.on_imu, 100)
            self.add_on_set_parameters_callback(self.on_set_parameters)
            self.get_logger().info(f"holding course {p['course_deg']:g} deg from {self.sub.topic_name}, rudder "
                                   f"to {self.rudder_pub.topic_name} at {p['rate_hz']:g} Hz")

        def on_set_parameters(self, params):
            new = {}
            for par in params:
                if isinstance(par.value, float) and not math.isfinite(par.value):
                    self.get_logger().warning(f"rejected {par.name} = {par.value}: not finite")
                    return SetParametersResult(successful=False, reason=f"{par.name} must be finite")
                new[par.name] = par.value
            pid = self.pid
            for name, attr, scale in (("course_deg", "course", math.radians(1.0)), ("kp", "kp", 1.0),
                                      ("ki", "ki", 1.0), ("kd", "kd", 1.0),
                                      ("rudder_limit_deg", "rudder_limit", math.radians(1.0)),
                                      ("filter_s", "filter_s", 1.0),
                                      ("max_course_rate_deg_s", "max_course_rate", math.radians(1.0))):
                if name in new:
                    setattr(pid, attr, float(new[name]) * scale)
            if "course_deg" in new:
                self.get_logger().info(f"course {new['course_deg']:g} deg")
            return SetParametersResult(successful=True)

        def on_odom(self, msg):
            self._measure(msg.header.stamp, msg.pose.pose.orientation, msg.twist.twist.angular.z)

        def on_imu(self, msg):
            self._measure(msg.header.stamp, msg.orientation, msg.angular_velocity.z)

        def _measure(self, stamp, q, omega_z_flu):
            self.n_measurements += 1
            t_ns = stamp.sec * 1_000_000_000 + stamp.nanosec
            heading = compass_heading_from_quaternion(q.x, q.y, q.z, q.w)
            try:
                rudder = self.pid.update(heading, -omega_z_flu, t_ns * 1e-9)
            except ValueError as exc:  # a bad measurement: keep the last command
                self.n_rejected += 1
                self.get_logger().warning(f"measurement ignored: {exc}", throttle_duration_sec=1.0)
                return
            if self._next_ns is None or t_ns >= self._next_ns:
                self._next_ns = t_ns + self.period_ns
                self.rudder_pub.publish(Float64(data=float(rudder)))
                self.n_commands += 1

    return AutopilotNode


def __getattr__(name):  # AutopilotNode without importing rclpy at module import
    if name == "AutopilotNode":
        return _node_classes()
    raise AttributeError(name)


def help_text() -> str:
    lines = ["usage: ship-autopilot [--ros-args -p NAME:=VALUE ...]", "",
             "Example heading autopilot (PID) for ship-motion-node --ros-args -p steering:=rudder: subscribes the "
             "odometry (or IMU), publishes the rudder command (std_msgs/Float64, rad, + to starboard).",
             "Float parameters need a float literal (kp:=2.0).", "",
             "parameters (name, type, default, run time changeable, meaning):"]
    for name, default, runtime, rng, meaning in AUTOPILOT_PARAMETERS:
        kind = {float: "double", int: "integer", str: "string"}[type(default)]
        r = f" [{rng[0]:g}, {rng[1]:g}]" if rng else ""
        lines.append(f"  {name:<22} {kind:<7} {default!r:<20} {'yes' if runtime else 'no ':<4} {meaning}{r}")
    return "\n".join(lines)


def main(argv=None) -> int:
    """ship-autopilot [--ros-args ...]: runs until SIGINT/SIGTERM (exit 0); bad parameters: message, exit 2."""
    args = list(sys.argv if argv is None else [sys.argv[0], *argv])
    import rclpy
    import rclpy.exceptions
    import rclpy.signals
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.utilities import remove_ros_args

    try:
        own = remove_ros_args(args)[1:]
    except Exception:  # noqa: BLE001 - malformed --ros-args: rclpy.init reports it
        own = [a for a in args[1:] if a in ("-h", "--help")]
    if "-h" in own or "--help" in own:
        print(help_text())
        return 0
    if own:
        print(f"ship-autopilot: error: unexpected argument(s) {' '.join(own)} (see --help)", file=sys.stderr)
        return 2
    stop = {"signal": None}

    def _handler(signum, _frame):
        stop["signal"] = signum

    rclpy.init(args=args, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    old = {s: signal.signal(s, _handler) for s in (signal.SIGINT, signal.SIGTERM)}
    node = None
    try:
        try:
            node = _node_classes()()
        except (ValueError, rclpy.exceptions.InvalidParameterTypeException,
                rclpy.exceptions.InvalidParameterValueException) as exc:
            print(f"ship-autopilot: error: {exc}", file=sys.stderr)
            return 2
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while stop["signal"] is None:
            executor.spin_once(timeout_sec=0.1)
        executor.shutdown(timeout_sec=0.1)
        return 0
    finally:
        if node is not None:
            node.destroy_node()
        for s, h in old.items():
            signal.signal(s, h)
        if rclpy.ok():
            rclpy.shutdown()


# ------------------------------------------------------------------------------------------------------- the demo
def sign_changes(x: np.ndarray, deadband: float) -> int:
    """Sign changes of the series x, counting a change only when x crosses from beyond -deadband to beyond
    +deadband or back (chatter inside the deadband is not a change)."""
    s = np.where(x > deadband, 1, np.where(x < -deadband, -1, 0))
    s = s[s != 0]
    return int(np.count_nonzero(np.diff(s)))


def run_autopilot_demo(tables_path: str, mcap_path: str, duration_s: float = 900.0, change_at_s: float = 300.0,
                       course_deg: float = 0.0, new_course_deg: float = 30.0, settle_s: float = 200.0,
                       hs: float = 3.0, tp: float = 10.0, wave_from_deg: float = 270.0, rate_hz: float = 20.0,
                       seed: int = 1, autopilot: dict | None = None, domain_id: int | None = None,
                       localhost_only: bool = True, mcap_overwrite: bool = False) -> dict:
    """The ship node (steering:=rudder) and the autopilot in this process, faster than real time, in lock step:
    each tick of the ship is published, the autopilot's reply (if it is due) is received before the next tick and
    acts from it on (one tick of latency). A JONSWAP beam sea from port (Hs 3 m, Tp 10 s, from 270 deg at heading
    0), course course_deg, changed to new_course_deg at change_at_s. autopilot: parameter overrides of the autopilot
    node (gains etc.). Returns the heading-error statistics of the held course before the change (from settle_s...
    change_at_s: heading ramp-up of the waves and the start excluded) and after it (from change_at_s + settle_s),
    the course change (time to come within 1 deg, overshoot), the rudder activity over both held windows (std of
    the rudder angle, sign changes per minute beyond a 0.1 deg deadband), the real-time factor and the MCAP path.
    Heading = the published compass heading (manoeuvring + wave-frequency yaw), rudder = the actual rudder angle."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from .node import ShipMotionNode, init_context

    if not (0.0 < change_at_s < duration_s) or settle_s <= 0 or change_at_s - settle_s <= 0 \
            or duration_s - change_at_s - settle_s <= 0:
        raise ValueError(f"need 0 < settle_s < change_at_s and change_at_s + settle_s < duration_s, got settle_s "
                         f"{settle_s}, change_at_s {change_at_s}, duration_s {duration_s}")
    ctx = init_context(domain_id, localhost_only)
    ship = pilot = executor = None
    try:
        ship_params = [Parameter("tables", value=str(tables_path)), Parameter("mcap_path", value=str(mcap_path)),
                       Parameter("mcap_overwrite", value=bool(mcap_overwrite)),
                       Parameter("steering", value="rudder"), Parameter("faster_than_real_time", value=True),
                       Parameter("duration", value=float(duration_s)), Parameter("rate_hz", value=float(rate_hz)),
                       Parameter("heading_deg", value=float(course_deg)), Parameter("waves.kind", value="jonswap"),
                       Parameter("waves.hs", value=float(hs)), Parameter("waves.tp", value=float(tp)),
                       Parameter("waves.direction_deg", value=float(wave_from_deg)),
                       Parameter("waves.seed", value=int(seed))]
        t0 = time.perf_counter()
        ship = ShipMotionNode(context=ctx, parameter_overrides=ship_params)
        ship.timer.cancel()   # this function is the clock: ship.step()
        pilot_params = [Parameter("course_deg", value=float(course_deg))]
        pilot_params += [Parameter(k, value=v) for k, v in (autopilot or {}).items()]
        pilot = _node_classes()(context=ctx, parameter_overrides=pilot_params)
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(ship)
        executor.add_node(pilot)
        t_match = time.monotonic() + 10.0
        while (pilot.sub.get_publisher_count() == 0 or pilot.rudder_pub.get_subscription_count() == 0) \
                and time.monotonic() < t_match:
            executor.spin_once(timeout_sec=0.05)
        if pilot.rudder_pub.get_subscription_count() == 0:
            raise RuntimeError("the autopilot and the ship node did not discover each other within 10 s")
        t1 = time.perf_counter()
        rows = []
        changed = False
        while True:
            if not changed and ship._k + 1 >= round(change_at_s * ship.rate_hz):
                pilot.set_parameters([Parameter("course_deg", value=float(new_course_deg))])
                changed = True
            running = ship.step()
            o = ship.last_outputs
            rows.append((o.t, o.yaw, o.rudder_angle, pilot.pid.setpoint if pilot.pid.setpoint is not None
                         else math.nan))
            if not running:
                break
            n_meas = ship._k + 1   # every tick's odometry, then the command it triggers
            t_wait = time.monotonic() + 10.0
            def behind():
                return pilot.n_measurements < n_meas or ship.commands_received["cmd_rudder"] < pilot.n_commands

            while behind() and time.monotonic() < t_wait:
                executor.spin_once(timeout_sec=0.01)
            if behind():
                raise RuntimeError(f"lock step lost at tick {ship._k}: odometry {pilot.n_measurements}/{n_meas}, "
                                   f"commands {ship.commands_received['cmd_rudder']}/{pilot.n_commands}")
        wall = time.perf_counter() - t1
        setup = t1 - t0
    finally:
        if ship is not None:
            ship.stop("duration")
        if executor is not None:
            executor.shutdown(timeout_sec=0.1)
        for n in (pilot, ship):
            if n is not None:
                n.destroy_node()
        rclpy.shutdown(context=ctx)

    a = np.array(rows)
    t, heading, rudder = a[:, 0], a[:, 1], a[:, 2]

    def held(course, t_from, t_to):
        m = (t >= t_from) & (t <= t_to)
        err = np.degrees([wrap_angle(math.radians(course) - h) for h in heading[m]])
        return {"t_from": float(t_from), "t_to": float(t_to), "mean_deg": float(np.mean(err)),
                "std_deg": float(np.std(err)), "max_abs_deg": float(np.max(np.abs(err)))}, m

    before, m1 = held(course_deg, settle_s, change_at_s)
    after, m2 = held(new_course_deg, change_at_s + settle_s, duration_s)
    m = (t > change_at_s)
    err = np.degrees([wrap_angle(math.radians(new_course_deg) - h) for h in heading[m]])
    inside = np.nonzero(np.abs(err) <= 1.0)[0]
    sense = math.copysign(1.0, wrap_angle(math.radians(new_course_deg - course_deg)))
    change = {"from_deg": course_deg, "to_deg": new_course_deg, "at_s": change_at_s,
              "time_to_1deg_s": float(t[m][inside[0]] - change_at_s) if inside.size else math.inf,
              "overshoot_deg": float(max(0.0, np.max(-sense * err)))}
    rud = np.degrees(rudder[m1 | m2])
    minutes = ((t[m1][-1] - t[m1][0]) + (t[m2][-1] - t[m2][0])) / 60.0
    changes = sign_changes(np.degrees(rudder[m1]), 0.1) + sign_changes(np.degrees(rudder[m2]), 0.1)
    activity = {"std_deg": float(np.std(rud)), "max_abs_deg": float(np.max(np.abs(rud))),
                "mean_deg": float(np.mean(rud)), "sign_changes": changes,
                "sign_changes_per_min": float(changes / minutes)}
    model_time = float(t[-1])
    return {"mcap_path": ship.mcap_path, "duration_s": model_time, "ticks": len(rows),
            "heading_error_before": before, "heading_error_after": after, "course_change": change,
            "rudder": activity, "commands": pilot.n_commands, "setup_s": setup, "wall_s": wall,
            "realtime_factor": model_time / wall, "time": t, "heading": heading, "rudder_angle": rudder}


if __name__ == "__main__":
    sys.exit(main())
