"""The ROS 2 node (ros2_node/node.py) as a separate process, its MCAP log and the replay.

Each test uses its own ROS domain (61-65) with localhost-only discovery, and waits for a matched publisher or
subscription before it judges anything. The pose comparison against a native ShipSimulation is to 1e-9 (m, rad,
m/s): the node and the test run the same deterministic computation (same table, same fit, the same sequence of
advance_to calls on the publishing grid and the same inputs applied at the same ticks, announced on ~/events), and
CDR carries float64 losslessly, so the two agree to rounding - in practice bit for bit.
"""

import json
import math
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"  # before rclpy initialises its middleware

import rclpy
from geometry_msgs.msg import PointStamped, PoseStamped, TwistStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.srv import SetParameters, SetParametersAtomically
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from std_msgs.msg import String

from hydro.timedomain.frames import ned_to_enu
from hydro.timedomain.simulation import ShipSimulation
from ros2_node.mcap_log import read_log
from ros2_node.node import EVENTS_QOS, run_demo, spec_from_json

BIN = os.path.dirname(sys.executable)
NODE = os.path.join(BIN, "ship-motion-node")
REPLAY = os.path.join(BIN, "ship-motion-replay")
TOL = 1e-9
RATE = 50.0


@pytest.fixture(scope="session")
def tables_path(small_table_path):
    return small_table_path


def _env(domain):
    return dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
                OPENBLAS_NUM_THREADS="1", PYTHONUNBUFFERED="1")


def _start_node(domain, tables, mcap, *params, tmp_path):
    args = [NODE, "--ros-args", "-p", f"tables:={tables}", "-p", f"rate_hz:={RATE}", "-p", f"mcap_path:={mcap}"]
    for p in params:
        args += ["-p", p]
    err = open(tmp_path / f"node_{domain}.stderr", "w+")
    proc = subprocess.Popen(args, env=_env(domain), stdout=subprocess.DEVNULL, stderr=err, cwd=str(tmp_path))
    return proc, err


class Listener:
    """A test-side node in its own context and domain, spun in a background thread; records (receive time, msg)."""

    def __init__(self, domain, topics=("odom", "events")):
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node("test_listener", context=self.ctx)
        self.lock = threading.Lock()
        self.odom, self.events = [], []
        if "odom" in topics:
            self.node.create_subscription(Odometry, "/ship_motion/odom", self._on_odom, 1000)
            self.node.create_subscription(PoseStamped, "/ship_motion/pose", lambda m: None, 200)
            self.node.create_subscription(PointStamped, "/ship_motion/wave_elevation", lambda m: None, 200)
        if "events" in topics:
            self.node.create_subscription(String, "/ship_motion/events", self._on_event, EVENTS_QOS)
        self.cmd_pub = self.node.create_publisher(TwistStamped, "/ship_motion/cmd_velocity", 10)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def _on_odom(self, m):
        t = time.monotonic()
        with self.lock:
            self.odom.append((t, m))

    def _on_event(self, m):
        with self.lock:
            self.events.append(json.loads(m.data))

    def wait_for(self, cond, timeout, what):
        t_end = time.monotonic() + timeout
        while time.monotonic() < t_end:
            with self.lock:
                if cond():
                    return
            time.sleep(0.02)
        raise AssertionError(f"timed out after {timeout} s waiting for {what() if callable(what) else what}")

    def call(self, srv_type, name, params, timeout=10.0):
        cli = self.node.create_client(srv_type, name)
        assert cli.wait_for_service(timeout_sec=timeout), f"service {name} not available"
        req = srv_type.Request(parameters=[p.to_parameter_msg() for p in params])
        fut = cli.call_async(req)
        t_end = time.monotonic() + timeout
        while not fut.done() and time.monotonic() < t_end:
            time.sleep(0.01)
        assert fut.done(), f"no answer from {name}"
        return fut.result()

    def send_cmd(self, u, v, r=0.0, frame="base_link"):
        m = TwistStamped()
        m.header.frame_id = frame
        m.twist.linear.x, m.twist.linear.y, m.twist.angular.z = float(u), float(v), float(r)
        self.cmd_pub.publish(m)

    def close(self):
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)
        self.thread.join(timeout=2.0)


def _stop(proc, sig=signal.SIGTERM, timeout=10.0):
    proc.send_signal(sig)
    return proc.wait(timeout=timeout)


def _stamp_ns(header):
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def _enu_of(msg):
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    lv, av = msg.twist.twist.linear, msg.twist.twist.angular
    return np.array([p.x, p.y, p.z, q.x, q.y, q.z, q.w, lv.x, lv.y, lv.z, av.x, av.y, av.z])


def _enu_vec(e):
    return np.array([*e.position, *e.orientation, *e.linear_velocity, *e.angular_velocity])


def native_run(tables, events, k_last, skip_apply=()):
    """The node's stepping (ros2_node.node.ShipMotionNode.tick) with a native ShipSimulation: every grid point up
    to k_last, the inputs announced on ~/events applied at their tick. Returns {k: ENU state vector (13,)} and the
    wave elevations. skip_apply: input names to ignore (counterfactual runs)."""
    start = next(e for e in events if e["event"] == "start")
    rate = start["rate_hz"]
    sim = ShipSimulation.from_file(tables, dt=start["dt"], heading_deg=start["heading_deg"],
                                   beta0_deg=start["drift_deg"])
    sim.set_waves(spec_from_json(start["waves"]), ramp_s=start["ramp_s"])
    applies = {e["k"]: e for e in events if e["event"] == "apply"}
    heading, yaw_rate = start["heading_deg"], 0.0
    states, zeta = {}, {}
    for j in range(k_last + 1):
        o = sim.advance_to(j / rate)
        states[j] = _enu_vec(ned_to_enu(o.north, o.east, o.down, o.roll, o.pitch, o.yaw, o.u, o.v, o.w, o.p, o.q,
                                        o.r))
        zeta[j] = o.wave_elevation
        ev = applies.get(j)
        if ev is not None:
            if "waves" in ev and "waves" not in skip_apply:
                sim.set_waves(spec_from_json(ev["waves"]), ramp_s=ev["ramp_s"])
            if "drift_deg" in ev and "drift" not in skip_apply:
                sim.set_drift(ev["drift_deg"])
            if "yaw_rate" in ev and "yaw_rate" not in skip_apply:
                yaw_rate = ev["yaw_rate"]
            if "heading_deg" in ev:
                heading = ev["heading_deg"]
                sim.set_heading(heading)
        if yaw_rate != 0.0:
            heading = (heading - math.degrees(yaw_rate) / rate) % 360.0
            sim.set_heading(heading)
    return states, zeta


# --------------------------------------------------------------------------------------------- the main scenario
@pytest.fixture(scope="module")
def scenario(tables_path, tmp_path_factory):
    """One node run at 50 Hz, 10 s observed: a drift change and invalid commands on the topic, a sea-state change
    and invalid ones through the parameter services, then SIGTERM. Returns everything the tests judge."""
    tmp = tmp_path_factory.mktemp("scenario")
    mcap = str(tmp / "run.mcap")
    proc, err = _start_node(61, tables_path, mcap, "waves.kind:=regular", "waves.amplitude:=1.0",
                            "waves.period:=10.0", "waves.direction_deg:=270.0", "waves.ramp_s:=5.0", tmp_path=tmp)
    lis = Listener(61)
    out = {"mcap": mcap, "tables": tables_path}
    try:
        lis.wait_for(lambda: len(lis.odom) > 0 and any(e["event"] == "start" for e in lis.events), 30.0,
                     "the first odometry and the start event")
        lis.wait_for(lambda: lis.cmd_pub.get_subscription_count() > 0, 10.0, "the node's cmd_velocity subscription")
        t0 = time.monotonic()
        U = next(e for e in lis.events if e["event"] == "start")["speed"]
        b = math.radians(4.0)

        def at(t):
            time.sleep(max(0.0, t0 + t - time.monotonic()))

        at(2.0)
        lis.send_cmd(U * math.cos(b), U * math.sin(b))                     # beta0 = +4 deg: to port
        at(2.5)
        lis.send_cmd(U * math.cos(b), -U * math.sin(b), frame="odom")      # wrong frame
        lis.send_cmd(float("nan"), 0.0)                                    # NaN
        lis.send_cmd(U * math.cos(0.3), U * math.sin(0.3))                 # 17 deg > the table's drift range
        lis.send_cmd(2.0 * U, 0.0)                                         # twice the table's speed
        at(3.5)
        out["atomic"] = lis.call(SetParametersAtomically, "/ship_motion/set_parameters_atomically",
                                 [Parameter("waves.kind", value="jonswap"), Parameter("waves.hs", value=2.0),
                                  Parameter("waves.tp", value=9.0), Parameter("waves.direction_deg", value=300.0)]
                                 ).result
        at(4.0)
        out["bad_tp"] = lis.call(SetParameters, "/ship_motion/set_parameters",
                                 [Parameter("waves.tp", value=30.0)]).results[0]
        out["bad_kind"] = lis.call(SetParameters, "/ship_motion/set_parameters",
                                   [Parameter("waves.kind", value="tsunami")]).results[0]
        out["bad_drift"] = lis.call(SetParameters, "/ship_motion/set_parameters",
                                    [Parameter("drift_deg", value=45.0)]).results[0]
        at(5.0)
        lis.send_cmd(U * math.cos(b), U * math.sin(b), r=0.02)             # turning to port at 0.02 rad/s
        out["n_cmd_sent"] = 6
        at(10.5)
        out["window"] = (t0 + 0.5, t0 + 10.5)
        out["rc"] = _stop(proc)
        lis.wait_for(lambda: any(e["event"] == "stop" for e in lis.events), 5.0, "the stop event")
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        lis.close()
    err.seek(0)
    out["stderr"] = err.read()
    out["odom"], out["events"] = list(lis.odom), list(lis.events)
    out["log"] = read_log(mcap)
    return out


def test_node_publishes_at_the_configured_rate(scenario):
    lo, hi = scenario["window"]
    rx = [(t, m) for t, m in scenario["odom"] if lo <= t < hi]
    n = len(rx)
    assert abs(n / (hi - lo) - RATE) <= 0.05 * RATE, f"{n} messages in {hi - lo} s"
    stamps = np.array([_stamp_ns(m.header) for _, m in rx]) * 1e-9
    recv = np.array([t for t, _ in rx])
    assert abs((n - 1) / (stamps[-1] - stamps[0]) - RATE) <= 0.05 * RATE
    assert abs((n - 1) / (recv[-1] - recv[0]) - RATE) <= 0.05 * RATE
    assert np.all(np.diff(stamps) > 0)
    print(f"rate: {n / (hi - lo):.2f} Hz by count, {(n - 1) / (stamps[-1] - stamps[0]):.3f} Hz by stamps, "
          f"{(n - 1) / (recv[-1] - recv[0]):.3f} Hz by receive times")
    for m in (m for _, m in rx[:5]):
        assert m.header.frame_id == "odom" and m.child_frame_id == "base_link"


def test_pose_matches_the_native_model_with_the_same_inputs(scenario):
    events = [json.loads(m.decoded.data) for m in scenario["log"].of("/ship_motion/events")]
    assert events == scenario["events"]  # the topic and the log agree
    start = events[0]
    assert start["event"] == "start"
    rate = start["rate_hz"]
    rx = {round((_stamp_ns(m.header) - start["stamp_ns"]) * rate * 1e-9): m for _, m in scenario["odom"]}
    k_last = max(rx)
    states, _ = native_run(scenario["tables"], events, k_last)
    err = max(np.abs(_enu_of(m) - states[k]).max() for k, m in rx.items())
    assert err <= TOL, err
    print(f"native match: max |difference| {err:.3g} over {len(rx)} messages")
    applied = [e for e in events if e["event"] == "apply"]
    assert [sorted(k for k in e if k in ("drift_deg", "waves", "yaw_rate")) for e in applied] == \
        [["drift_deg", "yaw_rate"], ["waves"], ["drift_deg", "yaw_rate"]]
    assert applied[0]["drift_deg"] == pytest.approx(4.0)

    # the inputs changed the motion, as the native model predicts: without them it differs far beyond TOL
    k_drift, k_waves, k_turn = (e["k"] for e in applied)
    ks = [k for k in rx if k_drift < k <= k_waves]
    no_drift, _ = native_run(scenario["tables"], events, k_last, skip_apply=("drift", "yaw_rate"))
    # positive v (FLU, to port) at heading north: the ship's course drifts west (ENU -x), twist.linear.y > 0
    dx = _enu_of(rx[ks[-1]])[0] - no_drift[ks[-1]][0]
    assert dx < -0.3 * (ks[-1] - k_drift) / rate, dx
    vy = np.mean([_enu_of(rx[k])[8] - no_drift[k][8] for k in ks])
    assert vy == pytest.approx(start["speed"] * math.radians(4.0), rel=0.05)
    no_waves, _ = native_run(scenario["tables"], events, k_last, skip_apply=("waves",))
    dz = max(abs(_enu_of(m)[2] - no_waves[k][2]) for k, m in rx.items() if k > k_waves)
    assert dz > 1e3 * TOL
    # the turn: ENU yaw rate 0.02 rad/s turns the heading to port, i.e. the ENU yaw increases
    ks = sorted(k for k in rx if k > k_turn + 10)
    yaw = [math.atan2(2 * (q[6] * q[5] + q[3] * q[4]), 1 - 2 * (q[4] ** 2 + q[5] ** 2))
           for q in (_enu_of(rx[k]) for k in ks)]
    slope = np.polyfit(np.array(ks) / rate, np.unwrap(yaw), 1)[0]
    assert slope == pytest.approx(0.02, abs=0.005)


def test_invalid_inputs_are_rejected_and_the_last_good_state_kept(scenario):
    assert scenario["atomic"].successful
    for key in ("bad_tp", "bad_kind", "bad_drift"):
        assert not scenario[key].successful and scenario[key].reason, key
    assert "peak period 30" in scenario["bad_tp"].reason
    assert "tsunami" in scenario["bad_kind"].reason
    rejected = [e for e in scenario["events"] if e["event"] == "rejected_input"]
    assert len(rejected) == 4
    assert any("frame_id" in e["reason"] for e in rejected) and any("non-finite" in e["reason"] for e in rejected)
    assert any("drift angle" in e["reason"] for e in rejected) and any("speed" in e["reason"] for e in rejected)
    assert "cmd_velocity ignored" in scenario["stderr"] and "rejected waves.tp" in scenario["stderr"]
    # the model never saw them: the exact native match of test_pose_matches... applies only the announced inputs;
    # here: the waves and drift in force at the end are the good ones
    applied = [e for e in scenario["events"] if e["event"] == "apply"]
    assert applied[1]["waves"]["tp"] == 9.0 and applied[-1]["drift_deg"] == pytest.approx(4.0)


def test_mcap_after_sigterm_holds_what_was_published(scenario):
    assert scenario["rc"] == 0, scenario["stderr"]
    log = scenario["log"]
    assert not log.truncated
    stop = next(e for e in scenario["events"] if e["event"] == "stop")
    assert stop["reason"] == "SIGTERM"
    assert log.counts["/ship_motion/odom"] == stop["counts"]["/ship_motion/odom"]
    assert log.counts["/ship_motion/pose"] == log.counts["/ship_motion/wave_elevation"] == \
        log.counts["/ship_motion/odom"]
    assert log.counts["/ship_motion/cmd_velocity"] == scenario["n_cmd_sent"]
    assert log.topics["/ship_motion/odom"] == "nav_msgs/msg/Odometry"
    logged = {_stamp_ns(m.decoded.header): m.decoded for m in log.of("/ship_motion/odom")}
    assert len(logged) == log.counts["/ship_motion/odom"]
    for _, m in scenario["odom"]:
        d = logged[_stamp_ns(m.header)]
        p, q = d.pose.pose.position, d.pose.pose.orientation
        v = d.twist.twist
        got = np.array([p.x, p.y, p.z, q.x, q.y, q.z, q.w, v.linear.x, v.linear.y, v.linear.z, v.angular.x,
                        v.angular.y, v.angular.z])
        assert np.array_equal(got, _enu_of(m))
        assert d.child_frame_id == m.child_frame_id and d.header.frame_id == m.header.frame_id
    # log times of the outputs are their stamps
    assert all(m.log_time == _stamp_ns(m.decoded.header) for m in log.of("/ship_motion/odom"))


def test_replay_reproduces_the_timing(scenario, tmp_path):
    log = scenario["log"]
    odom = log.of("/ship_motion/odom")
    lis = Listener(63, topics=("odom",))
    try:
        proc = subprocess.run([REPLAY, scenario["mcap"], "--rate", "2.0", "--topics", "/ship_motion/odom",
                               "--wait-subscribers", "10"], env=_env(63), capture_output=True, text=True, timeout=60)
        assert proc.returncode == 0, proc.stderr
        def missing():
            got = {_stamp_ns(m.header) for _, m in lis.odom}
            lost = [k for k, m in enumerate(odom) if m.log_time not in got]
            return f"all {len(odom)} replayed messages (got {len(lis.odom)}; missing indices {lost[:5]})"

        lis.wait_for(lambda: len(lis.odom) >= len(odom), 10.0, missing)
    finally:
        lis.close()
    assert len(lis.odom) == len(odom)
    assert [_stamp_ns(m.header) for _, m in lis.odom] == [m.log_time for m in odom]
    recv = np.array([t for t, _ in lis.odom])
    logt = np.array([m.log_time for m in odom]) * 1e-9
    span_ratio = (recv[-1] - recv[0]) / ((logt[-1] - logt[0]) / 2.0)
    assert span_ratio == pytest.approx(1.0, abs=0.05)
    med = np.median(np.diff(recv)) / np.median(np.diff(logt) / 2.0)
    assert med == pytest.approx(1.0, abs=0.05)
    print(f"replay at rate 2: span ratio {span_ratio:.4f}, median interval ratio {med:.4f}")


# --------------------------------------------------------------------------------------------- crash, demo, errors
def test_sigkilled_log_keeps_all_but_the_last_second(tables_path, tmp_path):
    mcap = str(tmp_path / "killed.mcap")
    proc, err = _start_node(62, tables_path, mcap, "waves.kind:=jonswap", "waves.direction_deg:=270.0",
                            tmp_path=tmp_path)
    lis = Listener(62, topics=("odom",))
    try:
        lis.wait_for(lambda: len(lis.odom) > 0, 30.0, "the first odometry")
        lis.wait_for(lambda: len(lis.odom) > 3 * RATE, 10.0, "3 s of odometry")
        proc.kill()
        proc.wait(timeout=5)
        with lis.lock:
            received = list(lis.odom)
    finally:
        if proc.poll() is None:
            proc.kill()
        lis.close()
    log = read_log(mcap)
    assert log.truncated
    logged = {_stamp_ns(m.decoded.header): m.decoded for m in log.of("/ship_motion/odom")}
    last_rx = _stamp_ns(received[-1][1].header)
    lost = (last_rx - max(logged)) * 1e-9
    assert lost <= 1.0, f"{lost:.2f} s lost"
    common = [m for _, m in received if _stamp_ns(m.header) in logged]
    assert len(common) >= len(received) - RATE
    for m in common:
        d = logged[_stamp_ns(m.header)]
        assert d.pose.pose.position.x == m.pose.pose.position.x and d.pose.pose.position.z == m.pose.pose.position.z
    print(f"SIGKILL: {len(logged)} odometry messages in the log, last {lost:.3f} s before the last received one")


def test_run_demo_in_process_and_read_back(tables_path, tmp_path):
    mcap = str(tmp_path / "demo.mcap")
    stats = run_demo(tables_path, mcap, duration_s=60.0, domain_id=64)
    assert stats["duration_s"] == 60.0 and stats["ticks"] == 1201
    log = read_log(mcap)
    assert not log.truncated
    assert log.counts == stats["counts"] and log.counts["/ship_motion/events"] == 2
    assert log.counts["/ship_motion/odom"] == log.counts["/clock"] == 1201
    stamps = np.array([_stamp_ns(m.decoded.header) for m in log.of("/ship_motion/odom")])
    assert np.all(np.abs(np.diff(stamps) - 50_000_000) <= 1)
    start = json.loads(log.of("/ship_motion/events")[0].decoded.data)
    assert start["waves"]["kind"] == "jonswap" and start["waves"]["direction_deg"] == 270.0
    assert start["drift_deg"] == -5.0
    # drifting downwave (beta0 < 0: to starboard = east at heading north): ENU x grows by about U*0.087*60 m
    x_end = log.of("/ship_motion/odom")[-1].decoded.pose.pose.position.x
    assert x_end == pytest.approx(start["speed"] * math.radians(5.0) * 60.0, rel=0.1)
    print(f"demo: {stats['messages']} messages, real-time factor {stats['realtime_factor']:.0f}")


@pytest.mark.parametrize("args,message", [
    ([], "parameter 'tables'"),
    (["-p", "tables:=/nonexistent/t.npz"], "No such file"),
    (["-p", "tables:=TABLE", "-p", "rate_hz:=50"], "float literal"),
    (["-p", "tables:=TABLE", "-p", "waves.kind:=regular", "-p", "waves.period:=60.0"], "wave period"),
])
def test_node_start_errors_exit_nonzero_with_a_message(tables_path, tmp_path, args, message):
    args = [a.replace("TABLE", tables_path) for a in args]
    p = subprocess.run([NODE, "--ros-args", *args, "-p", f"mcap_path:={tmp_path / 'x.mcap'}"], env=_env(65),
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and message in p.stderr and "Traceback" not in p.stderr, p.stderr


def test_replay_errors_exit_nonzero_with_a_message(tmp_path):
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not an mcap file at all")
    for path, message in ((tmp_path / "missing.mcap", "no such file"), (bad, "not a readable MCAP")):
        p = subprocess.run([REPLAY, str(path)], env=_env(65), capture_output=True, text=True, timeout=60)
        assert p.returncode == 2 and message in p.stderr and "Traceback" not in p.stderr, p.stderr


def test_use_sim_time_stamps_follow_the_clock_topic(tables_path, tmp_path):
    """With use_sim_time the node ticks on /clock (here 2x faster than the wall clock, from 1000 s): the stamps
    are sim times on the node's grid, and SIGINT stops it cleanly."""
    from rosgraph_msgs.msg import Clock as ClockMsg

    proc, err = _start_node(66, tables_path, str(tmp_path / "sim.mcap"), "use_sim_time:=true", tmp_path=tmp_path)
    lis = Listener(66, topics=("odom",))
    clock = lis.node.create_publisher(ClockMsg, "/clock", 10)
    try:
        t_sim, t_end, first = 1000.0, time.monotonic() + 40.0, None
        while time.monotonic() < t_end:
            t_sim += 0.02
            clock.publish(ClockMsg(clock=rclpy.time.Time(nanoseconds=round(t_sim * 1e9)).to_msg()))
            time.sleep(0.01)
            with lis.lock:
                if lis.odom and first is None:
                    first = time.monotonic()
            if first is not None and time.monotonic() - first > 3.0:
                break
        rc = _stop(proc, signal.SIGINT)
    finally:
        if proc.poll() is None:
            proc.kill()
        lis.close()
    err.seek(0)
    assert rc == 0, err.read()
    stamps = np.array([_stamp_ns(m.header) for _, m in lis.odom]) * 1e-9
    assert len(stamps) > 1.5 * 3.0 * RATE * 0.8          # ~2x the wall-clock rate
    assert stamps[0] > 1000.0 and stamps[-1] <= t_sim + 1e-6
    steps = np.diff(stamps) * RATE  # on the grid: whole periods (a period is skipped if /clock jumps past it)
    assert np.allclose(steps, np.round(steps), atol=1e-4) and np.all(steps >= 1 - 1e-4)
    assert np.mean(np.round(steps) == 1) > 0.9
