"""Generated bad inputs at the ROS 2 node's surfaces - messages on every subscribed topic in both steering modes,
run-time and start-up parameters, /clock under use_sim_time - driven in process under a time bound, one real-DDS
case, and the reproducers of what they found as regression tests.

Each surface asserts: no exception escaping or caught by a callback's guard, no hang, no NaN after an accepted
input, a refusal through the node's channel naming the input (tests/fuzz_node.py defines the outcomes), the last
good state kept. bench/fuzz_report.py --node prints the same tally for docs/robustness.md. ROS domain of this
file: 91, and 92 for the real-DDS test (localhost-only discovery).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"  # before rclpy initialises its middleware

import rclpy  # noqa: E402
import rclpy.exceptions  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

import fuzz_cases as fc  # noqa: E402
import fuzz_node as fn  # noqa: E402
from ros2_node.node import NodeConfigError, ShipMotionNode, init_context  # noqa: E402

DOMAIN = 91
DDS_DOMAIN = 92  # the real-DDS test: apart from the in-process fuzz nodes of DOMAIN, whose events are on the wire
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _assert_clean(tally):
    assert not tally.failures, "\n".join(f"{s} | {lab} | {o} | {d}" for s, lab, o, d in tally.failures[:10])


@pytest.fixture(scope="module")
def ctx():
    c = init_context(DOMAIN)
    yield c
    rclpy.shutdown(context=c)


@pytest.fixture(scope="module")
def hosts(ctx, small_table_path, tmp_path_factory):
    """The node in both steering modes (one memory fit of the small table, shared), a few ticks into the run."""
    tmp = tmp_path_factory.mktemp("fuzz_node")
    made = {False: fn.NodeHost(ctx, small_table_path, tmp / "velocity.mcap"),
            True: fn.NodeHost(ctx, small_table_path, tmp / "rudder.mcap", steered=True)}
    yield made
    for h in made.values():
        h.close()


def test_fuzz_the_cmd_velocity_messages(hosts):
    h = hosts[False]
    tally = fc.Tally()
    for label, data, expected in fn.cmd_velocity_cases(np.random.default_rng(91), 120, h.node):
        tally.add("node ~/cmd_velocity", label, *fn.run_message(h, "cmd_velocity", data, expected))
    _assert_clean(tally)
    c = tally.counts["node ~/cmd_velocity"]
    assert c["clear"] >= 60 and c["accepted"] >= 20, c


def test_fuzz_the_actuator_commands(hosts):
    h = hosts[True]
    tally = fc.Tally()
    for label, topic, data, expected in fn.actuator_cases(np.random.default_rng(92), 80, h.node):
        tally.add("node ~/cmd_rudder, ~/cmd_propeller_rpm", label, *fn.run_message(h, topic, data, expected))
    _assert_clean(tally)
    c = tally.counts["node ~/cmd_rudder, ~/cmd_propeller_rpm"]
    assert c["clear"] >= 20 and c["accepted"] >= 20, c   # accepted: saturated beyond the limits, or within them


@pytest.mark.parametrize("steered", [False, True], ids=["cmd_velocity", "rudder"])
def test_fuzz_the_runtime_parameters(hosts, steered):
    h = hosts[steered]
    tally = fc.Tally()
    for label, params, needles in fn.runtime_parameter_cases(np.random.default_rng(93 + steered), 60, steered):
        tally.add("node parameters", label, *fn.run_runtime_parameters(h, params, needles))
    _assert_clean(tally)
    assert tally.counts["node parameters"]["clear"] >= 40


def test_fuzz_the_startup_parameters(ctx, small_table_path, tmp_path, hosts):
    tally = fc.Tally()
    for label, over, needles, protected in fn.startup_cases(np.random.default_rng(95), 50, str(tmp_path),
                                                             small_table_path):
        tally.add("node start-up", label, *fn.run_startup(ctx, small_table_path, str(tmp_path), over, needles,
                                                         protected))
    _assert_clean(tally)
    assert tally.counts["node start-up"]["clear"] >= 35


def test_fuzz_the_clock(ctx, small_table_path, tmp_path, hosts):
    h = fn.ClockHost(ctx, small_table_path, tmp_path / "clock.mcap")
    tally = fc.Tally()
    try:
        for label, seq in fn.clock_cases(np.random.default_rng(96), 20):
            tally.add("node /clock", label, *fn.run_clock(h, seq))
    finally:
        h.close()
    _assert_clean(tally)
    assert tally.counts["node /clock"]["clear"] >= 10


# ------------------------------------------------------------------------------------------ reproducers
def _start(ctx, table, **over):
    return ShipMotionNode(context=ctx, parameter_overrides=[
        Parameter("tables", value=table), Parameter("faster_than_real_time", value=True),
        *[Parameter(k, value=v) for k, v in over.items()]])


def test_a_fifo_as_mcap_path_with_overwrite_is_refused_at_once(ctx, small_table_path, tmp_path):
    """Reproducer: mcap_path a FIFO with mcap_overwrite:=true blocked the start for ever in open()."""
    fifo = tmp_path / "log.mcap"
    os.mkfifo(fifo)
    with fc.time_bound(10), pytest.raises(NodeConfigError, match="mcap_path .* is not a regular file"):
        _start(ctx, small_table_path, mcap_path=str(fifo), mcap_overwrite=True)


def test_the_console_script_refuses_a_fifo_mcap_path_with_exit_status_2(small_table_path, tmp_path):
    fifo = tmp_path / "log.mcap"
    os.mkfifo(fifo)
    env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONPATH=ROOT)
    p = subprocess.run([sys.executable, "-m", "ros2_node.node", "--ros-args", "-p", f"tables:={small_table_path}",
                        "-p", f"mcap_path:={fifo}", "-p", "mcap_overwrite:=true"], env=env, capture_output=True,
                       text=True, timeout=60, cwd=str(tmp_path))
    assert p.returncode == 2 and "mcap_path" in p.stderr and "not a regular file" in p.stderr, p.stderr
    assert "Traceback" not in p.stderr


@pytest.mark.parametrize("over, needle", [
    ({"mcap_path": "/dev/null", "mcap_overwrite": True}, "mcap_path '/dev/null' is not a regular file"),
    ({"mcap_path": "FILE/x.mcap"}, "which is not a folder"),
    ({"frame_id": ""}, "frame_id must be a frame name"),
    ({"child_frame_id": "odom"}, "frame_id and child_frame_id are both 'odom'"),
    ({"steering": "rudder", "coefficients": "FIFO"}, "coefficient file .* is not a regular file"),
    ({"waves.kind": "regular", "waves.period": 60.0}, "the sea state \\(waves\\.\\*\\): .*wave period"),
])
def test_startup_reproducers(ctx, small_table_path, tmp_path, over, needle):
    """Reproducers: /dev/null (or /dev/zero) as mcap_path with mcap_overwrite and empty or equal frame ids were
    accepted; a path through a file was reported as 'exists'; a FIFO as coefficient file was 'neither a built-in
    set nor an existing file'."""
    (tmp_path / "file").write_bytes(b"x")
    os.mkfifo(tmp_path / "fifo")
    subs = {"FILE": str(tmp_path / "file"), "FIFO": str(tmp_path / "fifo")}
    over = {k: (subs.get(v.split("/")[0], "") + v[len(v.split("/")[0]):] if isinstance(v, str) and
                v.split("/")[0] in subs else v) for k, v in over.items()}
    over.setdefault("mcap_path", str(tmp_path / "run.mcap"))
    with fc.time_bound(20), pytest.raises(NodeConfigError, match=needle):
        _start(ctx, small_table_path, **over)
    assert not (tmp_path / "run.mcap").exists()


def test_runtime_parameter_refusals_by_rclpy_are_announced_naming_the_parameter(hosts):
    """Reproducers: a wrong type, a value beyond the declared range or a read-only parameter were refused by
    rclpy before the node's callback (no log line, no ~/events record, contrary to ros2_node/README.md), and an
    undeclared name was refused as 'undeclared parameter(s): []'."""
    h = hosts[False]
    n = len(h.events)
    r = h.node.set_parameters_atomically([Parameter("waves.hs", value="abc")])
    assert not r.successful
    assert h.events[n:][-1]["reason"].startswith("waves.hs must be a double, got string 'abc' (float")
    r = h.node.set_parameters_atomically([Parameter("waves.hs", value=math.nan)])
    assert not r.successful and h.events[-1]["reason"] == "waves.hs = nan is outside [0, 50]"
    r = h.node.set_parameters_atomically([Parameter("rate_hz", value=5.0)])
    assert not r.successful and h.events[-1]["reason"] == "rate_hz is read-only (a start-up parameter)"
    with pytest.raises(rclpy.exceptions.ParameterNotDeclaredException, match="'waves.hz' \\(did you mean 'waves.hs'"):
        h.node.set_parameters_atomically([Parameter("waves.hz", value=2.0)])
    assert "waves.hz" in h.events[-1]["reason"] and not h.events[-1]["accepted"]
    r = h.node.set_parameters_atomically([Parameter("waves.hs", value=0.0)])   # the library's check: named
    assert not r.successful and r.reason.startswith("waves.hs: ") and h.events[-1]["reason"] == r.reason


def test_a_non_finite_velocity_component_is_named(hosts):
    """Reproducer: the refusal listed the six components without saying which one was not finite."""
    from rclpy.serialization import serialize_message

    h = hosts[False]
    U = h.node.speed
    h.node.cmd_sub.callback(serialize_message(fn._twist(U, 0.0, 0.0, ax=math.inf)))
    assert h.events[-1]["reason"] == "non-finite velocity component(s) angular.x = inf"


def test_a_clock_jump_is_announced_instead_of_stepped_across(ctx, small_table_path, tmp_path):
    """Reproducer: /clock jumping from 1000 s to 1e9 s made the timer callback step the model through every grid
    point in between (2e10 ticks: the node hung); a jump back stalled it silently until the clock came back."""
    h = fn.ClockHost(ctx, small_table_path, tmp_path / "jump.mcap")
    try:
        k = h.node._k
        with fc.time_bound(10):
            h.clock(1e9)
        jump = h.events[-1]
        assert jump["event"] == "clock_jump" and jump["k"] == k + 1 and jump["jump_s"] == pytest.approx(1e9 - 1000.3)
        assert h.node._k == k + 1 and h.node._stamp_ns(h.node._k) == round(1e9 * 1e9)
        h.clock(500.0)   # back: re-anchored as well, the model time goes on
        assert h.events[-1]["event"] == "clock_jump" and h.node._k == k + 2
        jumps = sum(e["event"] == "clock_jump" for e in h.events)
        h.clock(505.0)   # 5 s on: within MAX_CATCH_UP_S, caught up on the grid
        assert h.node._k == k + 2 + 100 and sum(e["event"] == "clock_jump" for e in h.events) == jumps
        assert fn._finite_outputs(h.node)
    finally:
        h.close()


# ------------------------------------------------------------------------------------------ real DDS
def test_bad_messages_from_another_node_leave_the_poses_finite(small_table_path, tmp_path):
    """Over DDS: a second node (own context) publishes a NaN command, a wrong frame and a valid one to the node
    running faster than real time (realtime_factor 1) in its executor; the node announces two rejections and one
    applied drift, and every odometry message received is finite."""
    from geometry_msgs.msg import TwistStamped
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import String

    from ros2_node.node import EVENTS_QOS

    node_ctx, test_ctx = init_context(DDS_DOMAIN), init_context(DDS_DOMAIN)
    node = ShipMotionNode(context=node_ctx, parameter_overrides=[
        Parameter("tables", value=small_table_path), Parameter("mcap_path", value=str(tmp_path / "dds.mcap")),
        Parameter("faster_than_real_time", value=True), Parameter("realtime_factor", value=1.0),
        Parameter("duration", value=60.0), Parameter("rate_hz", value=20.0)])
    ex = SingleThreadedExecutor(context=node_ctx)
    ex.add_node(node)
    stop = threading.Event()

    def spin_node():
        while not (node.finished or stop.is_set()):
            ex.spin_once(timeout_sec=0.05)

    spin = threading.Thread(target=spin_node, daemon=True)
    peer = rclpy.create_node("fuzz_peer", context=test_ctx)
    odom, events, lock = [], [], threading.Lock()
    peer.create_subscription(Odometry, "/ship_motion/odom", lambda m: (lock.acquire(), odom.append(m),
                                                                       lock.release()), 100)
    peer.create_subscription(String, "/ship_motion/events", lambda m: (lock.acquire(), events.append(
        json.loads(m.data)), lock.release()), EVENTS_QOS)
    pub = peer.create_publisher(TwistStamped, "/ship_motion/cmd_velocity", 10)
    pex = SingleThreadedExecutor(context=test_ctx)
    pex.add_node(peer)
    try:
        spin.start()

        def wait(cond, what, timeout=30.0):
            t_end = time.monotonic() + timeout
            while time.monotonic() < t_end:
                pex.spin_once(timeout_sec=0.05)
                with lock:
                    if cond():
                        return
            raise AssertionError(f"timed out waiting for {what}")

        wait(lambda: pub.get_subscription_count() > 0 and len(odom) > 5, "the node's subscription and odometry")
        U = node.speed
        b = math.radians(2.0)
        for m in (fn._twist(math.nan, 0.0, 0.0), fn._twist(U, 0.0, 0.0, frame="odom"),
                  fn._twist(U * math.cos(b), U * math.sin(b), 0.0)):
            pub.publish(m)
        wait(lambda: sum(e["event"] == "rejected_input" for e in events) >= 2
             and any(e["event"] == "apply" for e in events), "two rejections and the applied command")
        n = len(odom)
        wait(lambda: len(odom) > n + 10, "odometry after the commands")
    finally:
        stop.set()
        spin.join(timeout=5.0)
        node.stop("test done")
        node.destroy_node()
        peer.destroy_node()
        ex.shutdown(timeout_sec=0.1)
        pex.shutdown(timeout_sec=0.1)
        rclpy.shutdown(context=node_ctx)
        rclpy.shutdown(context=test_ctx)
    rejected = [e for e in events if e["event"] == "rejected_input"]
    assert "linear.x = nan" in rejected[0]["reason"] and "frame_id 'odom'" in rejected[1]["reason"]
    assert next(e for e in events if e["event"] == "apply")["drift_deg"] == pytest.approx(2.0)
    pos = np.array([[m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z,
                     m.pose.pose.orientation.w, m.twist.twist.linear.x, m.twist.twist.angular.z] for m in odom])
    assert np.all(np.isfinite(pos)) and len(pos) > 10
    print(f"DDS: {len(odom)} odometry messages, all finite; {len(rejected)} rejections")
