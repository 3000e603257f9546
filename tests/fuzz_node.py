"""Generated bad inputs for the ROS 2 node (ros2_node/node.py) driven in process, with the runners that throw
them under a time bound. The outcome classes are those of tests/fuzz_adapters.py, read for the node:

    clear      refused through the node's channel with a message naming the input: a message on a subscribed
               topic -> a 'rejected_input' event whose source is that topic and whose reason names the field; a
               run-time parameter -> an unsuccessful SetParametersResult (or rclpy's ParameterNotDeclaredException,
               which the parameter services turn into one) and a 'parameters' event with accepted false naming
               the parameter; a start-up parameter -> NodeConfigError or rclpy's parameter exception naming it
    accepted   valid after all (or saturated, for the actuator commands beyond their limits, as documented) and
               the next ticks publish finite outputs
    unclear    refused, but the message does not name the input, or an input the node's rules refuse accepted
    traceback  an exception escaped a callback, or a callback's guard caught one (an 'error' event)
    hang       the time bound was exceeded
    silent_nan accepted, and the outputs of the next ticks hold NaN or inf
    loss       refused, but the node's state changed (pending inputs, model state, course), a next tick failed, or
               a refused start-up wrote or changed a file

The node is built with a small table, faster than real time and never spun: the cases call the subscription
callbacks with serialised messages (as rclpy delivers them: raw=True) and then the node's step() a few times;
its ~/events records are read as the node sends them. Every case is drawn from a seeded numpy generator.
Shared by tests/test_fuzz_node.py (asserts) and bench/fuzz_report.py --node (prints the rows of
docs/robustness.md).
"""

from __future__ import annotations

import math
import os
import time
import traceback

import numpy as np

import fuzz_adapters as fa
from fuzz_cases import _Timeout, _digest, time_bound

#: values thrown at every float field of a message
MSG_BAD = [math.nan, math.inf, -math.inf, 1e308, -1e308, 1e300, -1e300, 5e-324, -5e-324, 0.0, -0.0, -3.0, 1e6]


def _finite_outputs(node) -> bool:
    o = node.last_outputs
    return o is not None and fa._finite_outputs(o) and (not node.steered or all(
        math.isfinite(float(getattr(o, n))) for n in ("rudder_angle", "shaft_rpm", "speed", "drift_angle")))


class NodeHost:
    """One ShipMotionNode in its own rclpy context (faster than real time, the caller as its clock: step()),
    with every ~/events record it sends kept in `events`."""

    def __init__(self, ctx, tables, mcap, steered=False, extra=()):
        from rclpy.parameter import Parameter

        from ros2_node.node import ShipMotionNode

        overrides = [Parameter("tables", value=str(tables)), Parameter("mcap_path", value=str(mcap)),
                     Parameter("mcap_overwrite", value=True), Parameter("faster_than_real_time", value=True),
                     Parameter("rate_hz", value=20.0), Parameter("waves.kind", value="jonswap"),
                     Parameter("waves.hs", value=2.0), Parameter("waves.direction_deg", value=270.0),
                     Parameter("waves.n_frequencies", value=40), Parameter("waves.ramp_s", value=2.0)]
        if steered:
            overrides.append(Parameter("steering", value="rudder"))
        else:
            overrides.append(Parameter("drift_deg", value=-3.0))
        self.node = node = ShipMotionNode(context=ctx, parameter_overrides=overrides + list(extra))
        self._record_events()
        for _ in range(5):
            node.step()

    def _record_events(self):
        """Keep every event the node sends (self.events), as it sends them."""
        self.events = []
        send = self.node._event

        def record(d):
            send(d)
            self.events.append(d)

        self.node._event = record

    def snapshot(self):
        """What a refusal must leave as it was: the pending inputs, the model, the course and the commands."""
        n = self.node
        return (dict(n._pending), fa._snapshot(n.sim), n.drift_deg, n.yaw_rate, n.heading_target, n.heading_deg,
                n.waves, n._k)

    def ticks(self, n=3):
        """n more ticks; whether each published finite outputs."""
        ok = True
        for _ in range(n):
            self.node.step()
            ok = ok and _finite_outputs(self.node)
        return ok

    def close(self):
        self.node.stop("fuzz done")
        self.node.destroy_node()


# ---------------------------------------------------------------------------------------------- messages
def _twist(u, v, r, frame="base_link", z=0.0, ax=0.0, ay=0.0):
    from geometry_msgs.msg import TwistStamped

    m = TwistStamped()
    m.header.frame_id = frame
    m.twist.linear.x, m.twist.linear.y, m.twist.linear.z = u, v, z
    m.twist.angular.x, m.twist.angular.y, m.twist.angular.z = ax, ay, r
    return m


def twist_rules(node, comps, frame):
    """The node's documented rules for ~/cmd_velocity (ros2_node/README.md), written out independently: None if
    the command is valid, else the words one of which the refusal must contain."""
    u, v, z, ax, ay, r = comps
    names = ("linear.x", "linear.y", "linear.z", "angular.x", "angular.y", "angular.z")
    if frame != node.child_frame_id:
        return ["frame_id"]
    bad = [n for n, c in zip(names, comps) if not math.isfinite(c)]
    if bad:
        return bad
    if abs(r) > node.max_turn_rate:
        return ["angular.z", "turn rate"]
    tol = node.get_parameter("speed_tolerance").value
    speed = math.hypot(u, v)
    if u <= 0 or not abs(speed - node.speed) <= tol * node.speed:
        return ["speed"]
    if abs(math.degrees(math.atan2(v, u))) > node.sim.max_drift_deg:
        return ["drift"]
    return None


def cmd_velocity_cases(rng, n, node):
    """n (label, data bytes, expected): a valid command with one field made bad, a bad frame_id, or bytes that
    are no TwistStamped. expected: None (valid) or the words the refusal must contain."""
    from rclpy.serialization import serialize_message

    U = node.speed
    cases = []
    for _ in range(n):
        b = math.radians(float(rng.uniform(-3.0, 3.0)))
        comps = [U * math.cos(b), U * math.sin(b), 0.0, 0.0, 0.0, float(rng.uniform(-0.02, 0.02))]
        frame = "base_link"
        how = str(rng.choice(["field", "field", "field", "two", "speed", "frame", "bytes"]))
        if how in ("field", "two"):
            for _ in range(1 if how == "field" else 2):
                i = int(rng.integers(6))
                comps[i] = MSG_BAD[int(rng.integers(len(MSG_BAD)))]
            label = "twist(" + ", ".join(f"{c!r}" for c in comps) + ")"
        elif how == "speed":   # near the tolerance, the drift range and the turn-rate bounds, both sides
            which = str(rng.choice(["tol", "drift", "turn"]))
            s = float(rng.choice([0.999, 1.001]))
            if which == "tol":
                f = 1 + s * node.get_parameter("speed_tolerance").value * float(rng.choice([-1, 1]))
                comps[0], comps[1] = U * f * math.cos(b), U * f * math.sin(b)
            elif which == "drift":
                a = math.radians(node.sim.max_drift_deg * s) * float(rng.choice([-1, 1]))
                comps[0], comps[1] = U * math.cos(a), U * math.sin(a)
            else:
                comps[5] = node.max_turn_rate * s * float(rng.choice([-1, 1]))
            label = f"{which} bound x {s}: twist({', '.join(f'{c:.6g}' for c in comps)})"
        elif how == "frame":
            frame = str(rng.choice(["", "odom", "BASE_LINK", "base_link ", "/base_link", "x" * 100_000,
                                    "bäse_link"]))
            label = f"frame_id {frame[:20]!r}{'...' if len(frame) > 20 else ''}"
        if how == "bytes":
            good = serialize_message(_twist(*[comps[i] for i in (0, 1, 5)]))
            kind = str(rng.choice(["random", "truncated", "empty", "appended", "flipped"]))
            if kind == "random":
                data = rng.bytes(int(rng.integers(1, 200)))
            elif kind == "truncated":
                data = good[:int(rng.integers(1, len(good)))]
            elif kind == "empty":
                data = b""
            elif kind == "appended":
                data = good + rng.bytes(int(rng.integers(1, 64)))
            else:
                arr = bytearray(good)
                arr[int(rng.integers(4, len(arr)))] ^= 1 << int(rng.integers(8))
                data = bytes(arr)
            cases.append((f"bytes: {kind} ({len(data)})", data, "bytes"))
            continue
        msg = _twist(comps[0], comps[1], comps[5], frame, comps[2], comps[3], comps[4])
        cases.append((label, serialize_message(msg), twist_rules(node, comps, frame)))
    return cases


def actuator_cases(rng, n, node):
    """n (label, topic, data, expected) for ~/cmd_rudder and ~/cmd_propeller_rpm (std_msgs/Float64): NaN, inf,
    beyond the actuator limits (saturated: valid), negative, tiny; or bytes that are no Float64."""
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Float64

    act = node.sim.manoeuvring.actuators
    cases = []
    for _ in range(n):
        topic = str(rng.choice(["cmd_rudder", "cmd_propeller_rpm"]))
        limit = act.rudder_max if topic == "cmd_rudder" else act.shaft_max_rpm
        vals = MSG_BAD + [limit * 1.0001, -limit * 1.0001, limit * 10, 0.5 * limit, -0.5 * limit]
        how = str(rng.choice(["value"] * 5 + ["bytes"]))
        if how == "bytes":
            kind = str(rng.choice(["random", "truncated", "empty"]))
            good = serialize_message(Float64(data=0.1))
            data = {"random": rng.bytes(int(rng.integers(1, 40))), "truncated": good[:int(rng.integers(1, len(good)))],
                    "empty": b""}[kind]
            cases.append((f"{topic} bytes: {kind} ({len(data)})", topic, data, "bytes"))
            continue
        v = vals[int(rng.integers(len(vals)))]
        if not math.isfinite(v):
            expected = ["rudder_command"] if topic == "cmd_rudder" else ["shaft_rpm_command"]
        elif topic == "cmd_propeller_rpm" and v < 0:
            expected = ["shaft_rpm_command", ">= 0"]
        else:
            expected = None
        cases.append((f"{topic} {v!r}", topic, serialize_message(Float64(data=v)), expected))
    return cases


def _decoded_rules(node, topic, data):
    """The expected refusal of bytes: 'bytes' (undecodable) unless they decode, then the rules of what they
    decode to."""
    from geometry_msgs.msg import TwistStamped
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import Float64

    try:
        msg = deserialize_message(data, TwistStamped if topic == "cmd_velocity" else Float64)
    except Exception:  # noqa: BLE001 - undecodable: the refusal must say so
        return "bytes"
    if topic == "cmd_velocity":
        lin, ang = msg.twist.linear, msg.twist.angular
        return twist_rules(node, (lin.x, lin.y, lin.z, ang.x, ang.y, ang.z), msg.header.frame_id)
    v = msg.data
    if not math.isfinite(v):
        return ["rudder_command" if topic == "cmd_rudder" else "shaft_rpm_command"]
    return ["shaft_rpm_command"] if topic == "cmd_propeller_rpm" and v < 0 else None


def _next_ticks(host, seconds, detail):
    """The three ticks after an input, bounded by `seconds`: (None, whether their outputs are finite), or the verdict
    (hang, loss) of ticks that ran over the bound or failed, and False."""
    try:
        with time_bound(seconds):
            return None, host.ticks(3)
    except _Timeout:
        return ("hang", "the next ticks ran over the time bound"), False
    except Exception as exc:  # noqa: BLE001
        return ("loss", f"{detail}; the next ticks failed: {exc!r}"), False


def run_message(host, topic, data, expected, seconds=20.0):
    """Deliver one serialised message to the node's subscription callback, then tick. A refusal must be a
    'rejected_input' event from that topic naming the field, with the node's state unchanged; an accepted
    command must be queued and the next ticks finite. Returns (outcome, detail)."""
    node = host.node
    if expected == "bytes":   # bytes that happen to decode (a flipped bit in a float or the frame_id): judged
        expected = _decoded_rules(node, topic, data)   # by the message they decode to
    before = host.snapshot()
    n_ev = len(host.events)
    failures = node._failures
    try:
        with time_bound(seconds):
            node.cmd_subs[topic].callback(data)
    except _Timeout:
        return "hang", f"over {seconds:g} s"
    except BaseException as exc:  # noqa: BLE001 - that is what is being counted
        return "traceback", "".join(traceback.format_exception(exc))
    new = host.events[n_ev:]
    errors = [e for e in new if e["event"] == "error"]
    if errors or node._failures != failures:
        return "traceback", f"the callback's guard caught: {errors}"
    rejected = [e for e in new if e["event"] == "rejected_input"]
    if rejected:
        reason = rejected[-1]["reason"]
        if not fa._same(host.snapshot(), before):
            return "loss", f"refused ({reason}) but the state changed"
        words = ["undecodable"] if expected == "bytes" else (expected or [])
        if expected is None:
            outcome, detail = "unclear", f"a valid command refused: {reason}"
        elif rejected[-1]["source"] != topic or not any(w.lower() in reason.lower() for w in words):
            outcome, detail = "unclear", f"source {rejected[-1]['source']}: {reason} (expected one of {words})"
        else:
            outcome, detail = "clear", reason
    else:
        if expected is not None and expected != "bytes":
            return "unclear", f"accepted, but the rules refuse it ({expected})"
        outcome, detail = "accepted", "queued"
        if not node._pending:
            return "loss", "accepted but not queued"
    failed, finite = _next_ticks(host, seconds, detail)
    if failed:
        return failed
    if any(e["event"] == "error" for e in host.events[n_ev:]):
        return "traceback", f"{detail}; a tick's guard caught: {[e for e in host.events[n_ev:] if e['event'] == 'error']}"
    if not finite:
        return ("silent_nan" if outcome == "accepted" else "loss"), f"{detail}; non-finite outputs after it"
    if node.steered and outcome == "accepted":   # saturated, as documented: within the actuators' limits
        o, act = node.last_outputs, node.sim.manoeuvring.actuators
        if abs(o.rudder_angle) > act.rudder_max * (1 + 1e-9) or not 0 <= o.shaft_rpm <= act.shaft_max_rpm * (1 + 1e-9):
            return "silent_nan", f"{detail}; actuator state beyond its limits: {o.rudder_angle}, {o.shaft_rpm}"
    return outcome, detail


# ---------------------------------------------------------------------------------------------- run-time parameters
def runtime_parameter_cases(rng, n, steered):
    """n (label, [Parameter], needles): one set request with one bad parameter (wrong type, NaN, inf, beyond its
    range, a read-only one, a misspelt name; steered: the course parameters the manoeuvring model owns)."""
    from rclpy.parameter import Parameter

    from ros2_node.node import PARAMETERS

    names = [p[0] for p in PARAMETERS]
    bad_values = [math.nan, math.inf, -math.inf, 1e308, -1e308, -3.0, 0.0, 1e-300, "abc", "", True, 7, -7,
                  2**62, [1.0, 2.0], [1, 2], ["a"], [True]]
    cases = []
    for _ in range(n):
        how = str(rng.choice(["value"] * 6 + ["misspelt", "valid"]))
        if how == "misspelt":
            name = str(rng.choice(names))
            i = int(rng.integers(len(name)))
            wrong = name[:i] + name[i + 1:] if rng.integers(2) else name + "s"
            if wrong in names:
                wrong += "_x"
            cases.append((f"{wrong} (misspelt)", [Parameter(wrong, value=1.0)], [wrong]))
            continue
        if how == "valid":
            choice = [("waves.hs", 1.5), ("waves.tp", 9.0), ("realtime_factor", 5.0), ("speed_tolerance", 0.3)]
            if not steered:
                choice += [("drift_deg", 2.0), ("heading_deg", 30.0)]
            name, v = choice[int(rng.integers(len(choice)))]
            cases.append((f"{name}={v!r} (valid)", [Parameter(name, value=v)], None))
            continue
        name = str(rng.choice(names))
        v = bad_values[int(rng.integers(len(bad_values)))]
        needles = [name]
        if name == "waves.kind" and isinstance(v, str):
            needles += ["waves.kind"]
        cases.append((f"{name}={v!r}", [Parameter(name, value=v)], needles))
    return cases


def run_runtime_parameters(host, params, needles, seconds=20.0):
    """One set_parameters request: refused with a reason or event naming the parameter and the state unchanged
    (clear), or accepted and the next ticks finite. Returns (outcome, detail)."""
    import rclpy.exceptions

    node = host.node
    before = host.snapshot()
    values = {p.name: node.get_parameter(p.name).value for p in params if node.has_parameter(p.name)}
    n_ev = len(host.events)
    try:
        with time_bound(seconds):
            try:
                result = node.set_parameters_atomically(params)
                ok, reason = result.successful, result.reason
            except rclpy.exceptions.ParameterNotDeclaredException as exc:   # the services answer with its text
                ok, reason = False, str(exc)
    except _Timeout:
        return "hang", f"over {seconds:g} s"
    except BaseException as exc:  # noqa: BLE001
        return "traceback", "".join(traceback.format_exception(exc))
    new = host.events[n_ev:]
    if any(e["event"] == "error" for e in new):
        return "traceback", f"a guard caught: {new}"
    ev = [e for e in new if e["event"] == "parameters"]
    if not ok:
        after = {p.name: node.get_parameter(p.name).value for p in params if node.has_parameter(p.name)}
        if not fa._same(host.snapshot(), before) or not fa._same(list(after.values()), list(values.values())):
            return "loss", f"refused ({reason}) but the state changed"
        if needles is None:
            return "unclear", f"a valid change refused: {reason}"
        logged = [e for e in ev if not e["accepted"]]
        if not logged:
            return "unclear", f"refused ({reason}) but no 'parameters' event recorded it"
        named = [w for w in needles if w in reason or w in logged[-1]["reason"]]
        outcome, detail = ("clear" if named else "unclear"), f"{reason} | event: {logged[-1]['reason']}"
    else:
        if not ev or not ev[-1]["accepted"]:
            return "unclear", "accepted without an accepted 'parameters' event"
        outcome, detail = "accepted", "accepted"
    failed, finite = _next_ticks(host, seconds, detail)
    if failed:
        return failed
    if not finite:
        return ("silent_nan" if outcome == "accepted" else "loss"), f"{detail}; non-finite outputs after it"
    return outcome, detail


# ---------------------------------------------------------------------------------------------- start-up parameters
def startup_cases(rng, n, tmp, tables):
    """n (label, {name: value}, needles, protected paths): a start-up with one bad parameter. The special paths
    (a FIFO, a folder, /dev/zero, a missing file, the table as mcap_path, an existing log) are made in tmp."""
    from ros2_node.node import PARAMETERS

    fifo = os.path.join(tmp, "fifo.npz")
    if not os.path.exists(fifo):
        os.mkfifo(fifo)
    existing = os.path.join(tmp, "existing.mcap")
    with open(existing, "wb") as fh:
        fh.write(b"an earlier run's log")
    afile = os.path.join(tmp, "a_file")
    with open(afile, "wb") as fh:
        fh.write(b"x")
    specials = {"tables": [fifo, "/dev/zero", tmp, os.path.join(tmp, "missing.npz"), existing, ""],
                "coefficients": [fifo, "/dev/zero", tmp, os.path.join(tmp, "missing.toml"), existing, "no_such_set"],
                "mcap_path": [fifo, "/dev/zero", "/dev/null", tmp, tables, existing, os.path.join(afile, "x.mcap")],
                "frame_id": ["", " ", "base_link"], "child_frame_id": ["", "odom"],
                "steering": ["sail", "", "RUDDER"], "waves.kind": ["tsunami", "", "JONSWAP"]}
    bad_values = [math.nan, math.inf, -math.inf, 1e308, -3.0, 0.0, 1e-300, "abc", True, 7, -7, 2**62, [1.0]]
    cases = []
    for _ in range(n):
        how = str(rng.choice(["special", "special", "value", "value", "misspelt"]))
        over = {}
        if how == "misspelt":
            name = str(rng.choice([p[0] for p in PARAMETERS]))
            wrong = name.replace(".", "_") if "." in name else name[:-1]
            over[wrong] = 1.0
            needles = [wrong]
        elif how == "special":
            name = str(rng.choice(list(specials)))
            v = specials[name][int(rng.integers(len(specials[name])))]
            over[name] = v
            if name == "coefficients":
                over["steering"] = "rudder"
            if name == "mcap_path" and rng.integers(2):
                over["mcap_overwrite"] = True
            needles = {"tables": ["tables", "not a regular file", "does not exist", "not a valid", "table"],
                       "coefficients": ["coefficient"], "mcap_path": ["mcap_path"]}.get(name, [name])
        else:
            name = str(rng.choice([p[0] for p in PARAMETERS]))
            v = bad_values[int(rng.integers(len(bad_values)))]
            over[name] = v
            needles = [name, name.split(".")[-1]]
        label = ", ".join(f"{k}={_label(v)}" for k, v in over.items())
        # an existing log given with mcap_overwrite is replaced, as documented: only the table is protected then
        overwritten = over.get("mcap_path") == existing and over.get("mcap_overwrite")
        cases.append((label, over, needles, [tables] if overwritten else [tables, existing]))
    return cases


def _label(v):
    r = repr(v)
    return r if len(r) < 60 else r[:57] + "..."


def run_startup(ctx, tables, tmp, over, needles, protected, seconds=30.0):
    """Construct the node with the overrides (the good ones: tables, a fresh mcap_path, faster than real time):
    refused with NodeConfigError or rclpy's parameter exception naming the parameter, no file changed or left
    behind (clear); or valid after all and its first ticks finite (accepted). Returns (outcome, detail)."""
    import rclpy.exceptions
    from rclpy.parameter import Parameter

    from ros2_node.node import NodeConfigError, ShipMotionNode

    fresh = os.path.join(tmp, f"run_{time.monotonic_ns()}.mcap")
    base = {"tables": tables, "mcap_path": fresh, "faster_than_real_time": True, "rate_hz": 20.0}
    base.update(over)
    before = {p: _digest(p) for p in protected}
    listing = set(os.listdir(tmp))
    node = None
    try:
        with time_bound(seconds):
            try:
                params = [Parameter(k, value=v) for k, v in base.items()]
            except Exception as exc:  # noqa: BLE001 - rclpy itself cannot represent the value (e.g. 2**62 is fine,
                return "accepted", f"not a ROS parameter value: {type(exc).__name__}"   # 2**64 is not)
            try:
                node = ShipMotionNode(context=ctx, parameter_overrides=params)
            except (NodeConfigError, rclpy.exceptions.InvalidParameterTypeException,
                    rclpy.exceptions.InvalidParameterValueException) as exc:
                after = {p: _digest(p) for p in protected}
                left = set(os.listdir(tmp)) - listing
                if after != before or left:
                    return "loss", f"refused ({exc}) but files changed or were left: {sorted(left)}"
                named = any(w.lower() in str(exc).lower() for w in needles)
                return ("clear" if named else "unclear"), f"{type(exc).__name__}: {exc}"
            for _ in range(3):
                node.step()
            if not _finite_outputs(node):
                return "silent_nan", "started, non-finite outputs"
            if {p: _digest(p) for p in protected} != before:
                return "loss", "started and overwrote a protected file"
            return "accepted", f"started: {node.mcap_path}"
    except _Timeout:
        return "hang", f"over {seconds:g} s"
    except BaseException as exc:  # noqa: BLE001
        return "traceback", "".join(traceback.format_exception(exc))
    finally:
        if node is not None:
            node.stop("fuzz done")
            node.destroy_node()


# ---------------------------------------------------------------------------------------------- /clock (use_sim_time)
def clock_cases(rng, n):
    """n (label, [seconds]): sequences of /clock times after a regular start at 1000 s (jumps forward and back,
    to the ends of the builtin_interfaces/Time range, repeats)."""
    targets = [1000.0 + 0.05, 1000.0, 999.0, 0.0, 1e-9, 1005.0, 1010.0, 1030.0, 4600.0, 2.0**31 - 1, 1e9,
               1000.0 + 1e-9, 1000.05]
    return [(f"/clock {seq}", seq) for seq in
            ([float(targets[int(rng.integers(len(targets)))]) for _ in range(int(rng.integers(1, 4)))]
             for _ in range(n))]


class ClockHost(NodeHost):
    """A node on /clock (use_sim_time, real-time mode): its timer callback called by the case after each /clock
    message given to rclpy's time source."""

    def __init__(self, ctx, tables, mcap):
        from rclpy.parameter import Parameter

        from ros2_node.node import ShipMotionNode

        self.node = node = ShipMotionNode(context=ctx, parameter_overrides=[
            Parameter("tables", value=str(tables)), Parameter("mcap_path", value=str(mcap)),
            Parameter("mcap_overwrite", value=True), Parameter("rate_hz", value=20.0),
            Parameter("use_sim_time", value=True)])
        self._record_events()
        self.on_timer = node.timer.callback   # the guarded on_timer; the timer itself is never spun: a stand-in
        node.timer.cancel()                   # whose next call is due now (the call's nominal time = now)
        node.timer = _DueTimer(node.timer.timer_period_ns)
        self.t = 1000.0
        for _ in range(5):
            self.clock(self.t + 0.05)

    def clock(self, t):
        from builtin_interfaces.msg import Time
        from rosgraph_msgs.msg import Clock

        ns = round(t * 1e9)
        self.node._time_source.clock_callback(Clock(clock=Time(sec=ns // 10**9, nanosec=ns % 10**9)))
        self.t = t
        self.on_timer()


class _DueTimer:
    def __init__(self, period_ns):
        self.timer_period_ns = period_ns

    def time_until_next_call(self):
        return None

    def cancel(self):
        pass


def run_clock(host, seq, seconds=20.0):
    """The /clock times one after the other, each followed by the node's timer callback: no hang, no error, the
    ticks finite; a jump beyond MAX_CATCH_UP_S or back by more than a period re-anchors the grid with a
    'clock_jump' event (clear), a smaller one is caught up or waited for (accepted). Returns (outcome, detail)."""
    from ros2_node.node import MAX_CATCH_UP_S

    node = host.node
    n_ev = len(host.events)
    jumps = 0
    try:
        with time_bound(seconds):
            for t in seq:
                model_t = node._k / node.rate_hz
                stamp = node._stamp_ns(node._k) * 1e-9
                if t - stamp > MAX_CATCH_UP_S + 1.0 / node.rate_hz or t < stamp - 2.0 / node.rate_hz:
                    jumps += 1
                host.clock(t)
                if node._k / node.rate_hz < model_t:
                    return "loss", f"the model time went back from {model_t} to {node._k / node.rate_hz}"
            host.clock(host.t + 0.05)   # and on from there
    except _Timeout:
        return "hang", f"over {seconds:g} s (model time {node._k / node.rate_hz} s)"
    except BaseException as exc:  # noqa: BLE001
        return "traceback", "".join(traceback.format_exception(exc))
    new = host.events[n_ev:]
    if any(e["event"] == "error" for e in new):
        return "traceback", f"a guard caught: {[e for e in new if e['event'] == 'error']}"
    if not _finite_outputs(node):
        return "silent_nan", "non-finite outputs"
    announced = sum(e["event"] == "clock_jump" for e in new)
    if announced < jumps:
        return "unclear", f"{jumps} jumps, {announced} 'clock_jump' events"
    return ("clear" if jumps else "accepted"), f"{announced} clock_jump events, model time {node._k / node.rate_hz} s"
