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
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from ros2_node.mcap_log import read_log
from ros2_node.node import EVENTS_QOS, run_demo, spec_from_json
from tests.node_reference import turn_over_interval
from tests.ros_peer import RosPeer, kill_and_close

BIN = os.path.dirname(sys.executable)
NODE = os.path.join(BIN, "ship-motion-node")
REPLAY = os.path.join(BIN, "ship-motion-replay")
TOL = 1e-9
RATE = 50.0
STARTUP_S = 120.0  # a node process loading its table and fitting the memory: ~10 s quiet, 30-40 s on a busy machine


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


class Listener(RosPeer):
    """A test-side node in its own context and domain, spun in a background thread; records (receive time, msg)."""

    def __init__(self, domain, topics=("odom", "events")):
        super().__init__(domain, "test_listener")
        self.odom, self.events = [], []
        if "odom" in topics:
            self.node.create_subscription(Odometry, "/ship_motion/odom", self._on_odom, 1000)
            self.node.create_subscription(PoseStamped, "/ship_motion/pose", lambda m: None, 200)
            self.node.create_subscription(PointStamped, "/ship_motion/wave_elevation", lambda m: None, 200)
        if "events" in topics:
            self.node.create_subscription(String, "/ship_motion/events", self._on_event, EVENTS_QOS)
        self.cmd_pub = self.node.create_publisher(TwistStamped, "/ship_motion/cmd_velocity", 10)
        self.spin()

    def _on_odom(self, m):
        t = time.monotonic()
        with self.lock:
            self.odom.append((t, m))

    def _on_event(self, m):
        with self.lock:
            self.events.append(json.loads(m.data))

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


def native_run(tables, events, k_last, skip_apply=(), calm=False):
    """The node's stepping (ros2_node.node.ShipMotionNode.tick) with a native ShipSimulation: every grid point up
    to k_last, the inputs announced on ~/events applied at their tick. Returns {k: ENU state vector (13,)} and the
    wave elevations and the IMU outputs (hydro.simulation.ImuOutputs) per k. skip_apply: input names to ignore
    (counterfactual runs); calm: no sea state at all (the mean course alone)."""
    start = next(e for e in events if e["event"] == "start")
    rate = start["rate_hz"]
    sim = ShipSimulation.from_file(tables, dt=start["dt"], heading_deg=start["heading_deg"],
                                   beta0_deg=start["drift_deg"])
    if not calm:
        sim.set_waves(spec_from_json(start["waves"]), ramp_s=start["ramp_s"])
    applies = {e["k"]: e for e in events if e["event"] == "apply"}
    heading, yaw_rate, target = start["heading_deg"], 0.0, None
    max_step = start["max_turn_rate_deg_s"] / rate            # [deg per grid interval]
    turn = 0.0                                                  # ENU yaw rate of the mean course [rad/s]
    states, zeta, imu = {}, {}, {}
    for j in range(k_last + 1):
        o = sim.advance_to(j / rate)
        states[j] = _enu_vec(ned_to_enu(o.north, o.east, o.down, o.roll, o.pitch, o.yaw, o.u, o.v, o.w, o.p, o.q,
                                        o.r))
        states[j][12] += turn          # the published yaw rate includes the mean-course turn
        zeta[j] = o.wave_elevation
        imu[j] = sim.imu(turn_rate=-turn)
        ev = applies.get(j)
        if ev is not None:
            if "waves" in ev and "waves" not in skip_apply and not calm:
                sim.set_waves(spec_from_json(ev["waves"]), ramp_s=ev["ramp_s"])
            if "drift_deg" in ev and "drift" not in skip_apply:
                sim.set_drift(ev["drift_deg"])
            if "yaw_rate" in ev and "yaw_rate" not in skip_apply:
                yaw_rate, target = ev["yaw_rate"], None
            if "heading_target_deg" in ev and "heading" not in skip_apply:
                target, yaw_rate = ev["heading_target_deg"], 0.0
        heading, target, step, turn = turn_over_interval(heading, target, yaw_rate, max_step, rate)
        if step:
            sim.set_heading(heading)
    return states, zeta, imu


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
        lis.wait_for(lambda: len(lis.odom) > 0 and any(e["event"] == "start" for e in lis.events), STARTUP_S,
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
        lis.send_cmd(6.215, 0.0, r=1e308)     # finite, but its degrees overflow: beyond the maximum turn rate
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
        out["n_cmd_sent"] = 7
        at(8.0)
        out["heading"] = lis.call(SetParameters, "/ship_motion/set_parameters",       # turn at 3 deg/s (default)
                                  [Parameter("heading_deg", value=20.0)]).results[0]
        at(11.5)
        out["window"] = (t0 + 0.5, t0 + 11.5)
        out["rc"] = _stop(proc)
        lis.wait_for(lambda: any(e["event"] == "stop" for e in lis.events), 5.0, "the stop event")
    finally:
        kill_and_close(proc, lis)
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
    states, _, imu = native_run(scenario["tables"], events, k_last)
    err = max(np.abs(_enu_of(m) - states[k]).max() for k, m in rx.items())
    assert err <= TOL, err
    print(f"native match: max |difference| {err:.3g} over {len(rx)} messages")
    applied = [e for e in events if e["event"] == "apply"]
    assert [sorted(k for k in e if k in ("drift_deg", "waves", "yaw_rate", "heading_target_deg")) for e in applied] \
        == [["drift_deg", "yaw_rate"], ["waves"], ["drift_deg", "yaw_rate"], ["heading_target_deg"]]
    assert applied[0]["drift_deg"] == pytest.approx(4.0)

    # the IMU in the log: the native model's ImuOutputs at the same k (specific force from the model's
    # accelerations, gravity included), in the body frame
    t_of = {m.publish_time: m.decoded for m in scenario["log"].of("/ship_motion/imu")}
    ierr = 0.0
    for k, m in rx.items():
        d = t_of[_stamp_ns(m.header)]
        assert d.header.frame_id == "base_link"
        got = [d.orientation.x, d.orientation.y, d.orientation.z, d.orientation.w, d.angular_velocity.x,
               d.angular_velocity.y, d.angular_velocity.z, d.linear_acceleration.x, d.linear_acceleration.y,
               d.linear_acceleration.z]
        ref = [*imu[k].orientation, *imu[k].angular_velocity, *imu[k].linear_acceleration]
        ierr = max(ierr, np.abs(np.array(got) - ref).max())
        assert got[6] == m.twist.twist.angular.z         # one yaw rate for odometry and IMU
    assert ierr <= TOL, ierr
    g = 9.80665
    fz = [d.linear_acceleration.z for d in t_of.values()]
    assert min(fz) > 0.9 * g and abs(np.mean(fz) - g) < 0.02 * g   # specific force: +g up, on average

    # the inputs changed the motion, as the native model predicts: without them it differs far beyond TOL
    k_drift, k_waves, k_turn, k_heading = (e["k"] for e in applied)
    ks = [k for k in rx if k_drift < k <= k_waves]
    no_drift, _, _ = native_run(scenario["tables"], events, k_last, skip_apply=("drift", "yaw_rate"))
    # positive v (FLU, to port) at heading north: the ship's course drifts west (ENU -x), twist.linear.y > 0
    dx = _enu_of(rx[ks[-1]])[0] - no_drift[ks[-1]][0]
    assert dx < -0.3 * (ks[-1] - k_drift) / rate, dx
    vy = np.mean([_enu_of(rx[k])[8] - no_drift[k][8] for k in ks])
    assert vy == pytest.approx(start["speed"] * math.radians(4.0), rel=0.05)
    no_waves, _, _ = native_run(scenario["tables"], events, k_last, skip_apply=("waves",))
    dz = max(abs(_enu_of(m)[2] - no_waves[k][2]) for k, m in rx.items() if k > k_waves)
    assert dz > 1e3 * TOL
    # the turn: ENU yaw rate 0.02 rad/s turns the heading to port, i.e. the ENU yaw increases; then heading_deg 20
    # (from about 356.6 deg: to starboard, the shorter way) at the maximum turn rate, 3 deg/s
    def yaw_of(poses):
        return np.unwrap([math.atan2(2 * (q[6] * q[5] + q[3] * q[4]), 1 - 2 * (q[4] ** 2 + q[5] ** 2)) for q in poses])

    calm_run, _, _ = native_run(scenario["tables"], events, k_last, calm=True)
    for lo, hi, expected in ((k_turn + 10, k_heading, 0.02), (k_heading + 10, k_last, -math.radians(3.0))):
        ks = sorted(k for k in rx if lo < k <= hi)
        yaw, wz = yaw_of([_enu_of(rx[k]) for k in ks]), np.array([_enu_of(rx[k])[12] for k in ks])
        # the mean course: the published yaw less the wave-frequency yaw of the native model (with the sea states
        # minus calm water), which tilts a straight-line fit over these few seconds by up to ~10 %
        wave_yaw = yaw_of([states[k] for k in ks]) - yaw_of([calm_run[k] for k in ks])
        wave_wz = np.array([states[k][12] - calm_run[k][12] for k in ks])
        slope = np.polyfit(np.array(ks) / rate, yaw - wave_yaw, 1)[0]
        assert slope == pytest.approx(expected, rel=1e-3)
        # heading and yaw rate consistent: the published angular z integrates to the published yaw change
        # (trapezoid over the received messages; a lost message would widen one interval)
        integral = np.trapezoid(wz, np.array(ks) / rate)
        assert integral == pytest.approx(yaw[-1] - yaw[0], abs=2e-3), (integral, yaw[-1] - yaw[0])
        assert np.mean(wz - wave_wz) == pytest.approx(expected, rel=1e-3)
        print(f"yaw rate {expected:+.4f} rad/s: mean-course slope {slope:+.5f}, integral of angular z {integral:+.5f} rad vs "
              f"yaw change {yaw[-1] - yaw[0]:+.5f} rad")


def test_invalid_inputs_are_rejected_and_the_last_good_state_kept(scenario):
    assert scenario["atomic"].successful
    for key in ("bad_tp", "bad_kind", "bad_drift"):
        assert not scenario[key].successful and scenario[key].reason, key
    assert "peak period 30" in scenario["bad_tp"].reason
    assert "tsunami" in scenario["bad_kind"].reason
    assert scenario["heading"].successful
    rejected = [e for e in scenario["events"] if e["event"] == "rejected_input"]
    assert len(rejected) == 5
    assert any("frame_id" in e["reason"] for e in rejected) and any("non-finite" in e["reason"] for e in rejected)
    assert any("max_turn_rate_deg_s" in e["reason"] for e in rejected)    # angular.z = 1e308
    stop = next(e for e in scenario["events"] if e["event"] == "stop")
    assert stop["failed_callbacks"] == 0 and not any(e["event"] == "error" for e in scenario["events"])
    assert "Traceback" not in scenario["stderr"]
    assert any("drift angle" in e["reason"] for e in rejected) and any("speed" in e["reason"] for e in rejected)
    assert "cmd_velocity ignored" in scenario["stderr"] and "rejected waves.tp" in scenario["stderr"]
    # the model never saw them: the exact native match of test_pose_matches... applies only the announced inputs;
    # here: the waves and drift in force at the end are the good ones
    applied = [e for e in scenario["events"] if e["event"] == "apply"]
    assert applied[1]["waves"]["tp"] == 9.0 and applied[2]["drift_deg"] == pytest.approx(4.0)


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
    # publish times of the outputs are their stamps; log times the node's clock when written (not before)
    assert all(m.publish_time == _stamp_ns(m.decoded.header) <= m.log_time for m in log.of("/ship_motion/odom"))
    # one clock for every record: log_time non-decreasing over all messages in file order (it was not: events and
    # inputs carried their receipt time, outputs their earlier stamps), and nothing had to be clamped
    with open(scenario["mcap"], "rb") as f:
        times = [m.log_time for _, _, m in make_reader(f).iter_messages(log_time_order=False)]
    assert len(times) == sum(log.counts.values())
    steps = np.diff(times)
    assert np.all(steps >= 0), f"{np.sum(steps < 0)} steps back, largest {-steps.min() * 1e-6:.2f} ms"
    assert stop["log_time_clamped"] == 0
    # /tf (logged only, tf2_msgs not installed): odom -> base_link, the odometry pose
    tf = {m.publish_time: m.decoded.transforms[0] for m in log.of("/tf")}
    assert log.topics["/tf"] == "tf2_msgs/msg/TFMessage" and len(tf) == log.counts["/ship_motion/odom"]
    for s_ns, d in logged.items():
        t = tf[s_ns]
        assert (t.header.frame_id, t.child_frame_id) == ("odom", "base_link")
        assert (t.transform.translation.x, t.transform.rotation.z) == (d.pose.pose.position.x,
                                                                       d.pose.pose.orientation.z)
    # the whole real-time log reads with rosbags too
    from pathlib import Path

    from rosbags.highlevel import AnyReader

    with AnyReader([Path(scenario["mcap"])]) as r:
        n = {}
        for c, _, raw in r.messages():
            r.deserialize(raw, c.msgtype)
            n[c.topic] = n.get(c.topic, 0) + 1
    assert n == {k: v for k, v in log.counts.items() if v}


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
    assert [_stamp_ns(m.header) for _, m in lis.odom] == [m.publish_time for m in odom]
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
        lis.wait_for(lambda: len(lis.odom) > 0, STARTUP_S, "the first odometry")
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
    # ship-motion-recover: a complete file the standard indexed reader and rosbags read, the same messages
    out = str(tmp_path / "recovered.mcap")
    p = subprocess.run([sys.executable, "-m", "ros2_node.mcap_log", mcap, out], env=_env(62), capture_output=True,
                       text=True, timeout=60)
    assert p.returncode == 0 and "input truncated" in p.stderr, p.stderr
    with open(out, "rb") as f:
        r = make_reader(f, decoder_factories=[DecoderFactory()])
        assert r.get_summary().statistics.message_count == len(log.messages)
        rec = [(ch.topic, m.log_time, d) for _, ch, m, d in r.iter_decoded_messages()]
    assert [(t, lt) for t, lt, _ in rec] == [(m.topic, m.log_time) for m in log.messages]
    odom_rec = [d for t, _, d in rec if t == "/ship_motion/odom"]
    assert [d.pose.pose.position.x for d in odom_rec] == [m.decoded.pose.pose.position.x
                                                          for m in log.of("/ship_motion/odom")]
    from pathlib import Path

    from rosbags.highlevel import AnyReader

    with AnyReader([Path(out)]) as rb:
        rb_odom = [rb.deserialize(raw, c.msgtype) for c, _, raw in rb.messages() if c.topic == "/ship_motion/odom"]
    assert [d.pose.pose.position.x for d in rb_odom] == [d.pose.pose.position.x for d in odom_rec]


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
    (["-p", "tables:=/nonexistent/t.npz"], "does not exist"),
    (["-p", "tables:=TABLE", "-p", "rate_hz:=50"], "float literal"),
    (["-p", "tables:=TABLE", "-p", "waves.kind:=regular", "-p", "waves.period:=60.0"], "wave period"),
    (["-p", "tables:=TABLE", "-p", "waves.hz:=2.0"], "unknown parameter(s) 'waves.hz' (did you mean 'waves.hs'?)"),
    (["-p", "tables:=TABLE", "-p", "mcap_path:=EXISTING"], "exists"),
    (["-p", "tables:=TABLE", "-p", "mcap_path:=TABLE"], "is the tables file"),
    (["-p", "tables:=FIFO"], "not a regular file"),
    (["-p", "tables:=/dev/zero"], "not a regular file"),
    (["-p", "tables:=TABLE", "-p", "steering:=sail"], "steering must be one of cmd_velocity, rudder"),
    (["-p", "tables:=TABLE", "-p", "steering:=rudder", "-p", "drift_deg:=3.0"], "drift_deg is the manoeuvring"),
    (["-p", "tables:=TABLE", "-p", "steering:=rudder", "-p", "coefficients:=no_such_set"], "no_such_set"),
])
def test_node_start_errors_exit_nonzero_with_a_message(tables_path, tmp_path, args, message):
    existing = tmp_path / "existing.mcap"
    existing.write_bytes(b"an earlier run's log")
    os.mkfifo(tmp_path / "fifo.npz")
    table_bytes = open(tables_path, "rb").read()
    subs = {"TABLE": tables_path, "EXISTING": str(existing), "FIFO": str(tmp_path / "fifo.npz")}
    for k, v in subs.items():
        args = [a.replace(k, v) for a in args]
    mcap = [] if any(a.startswith("mcap_path:=") for a in args) else ["-p", f"mcap_path:={tmp_path / 'x.mcap'}"]
    p = subprocess.run([NODE, "--ros-args", *args, *mcap], env=_env(65), capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and message in p.stderr and "Traceback" not in p.stderr, p.stderr
    assert existing.read_bytes() == b"an earlier run's log" and open(tables_path, "rb").read() == table_bytes


def test_help_lists_every_parameter_without_starting_ros(tmp_path):
    from ros2_node.node import PARAMETERS

    for flag in ("--help", "-h"):
        t0 = time.monotonic()
        p = subprocess.run([NODE, flag], env=_env(65), capture_output=True, text=True, timeout=60, cwd=tmp_path)
        assert p.returncode == 0 and p.stderr == "", p.stderr
        lines = p.stdout.splitlines()
        for name, default, _, _, meaning in PARAMETERS:
            row = next(line for line in lines if line.split()[:1] == [name])
            assert meaning[:30] in row and {str: "string", float: "double", int: "integer",
                                            bool: "bool"}[type(default)] in row
        assert "[INFO]" not in p.stdout and not (tmp_path / "runs").exists()   # no node, no log
        print(f"{flag}: {len(lines)} lines in {time.monotonic() - t0:.1f} s")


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
        t_sim, t_end, first = 1000.0, time.monotonic() + STARTUP_S, None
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


def test_a_failing_callback_is_logged_and_the_node_keeps_its_last_good_state(tables_path, tmp_path):
    """In process (faster than real time): the tick, the parameter validation and the cmd_velocity decoding made
    to raise; nothing escapes into the executor, the failures are logged as events, the run then completes."""
    from ros2_node.node import ShipMotionNode

    ctx = Context()
    rclpy.init(context=ctx, domain_id=73)
    mcap = str(tmp_path / "guard.mcap")
    try:
        node = ShipMotionNode(context=ctx, parameter_overrides=[
            Parameter("tables", value=tables_path), Parameter("mcap_path", value=mcap),
            Parameter("faster_than_real_time", value=True), Parameter("duration", value=2.0),
            Parameter("rate_hz", value=20.0)])
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        real = node.sim.advance_to

        def broken(t):
            raise RuntimeError("injected failure")

        node.sim.advance_to = broken
        for _ in range(3):
            executor.spin_once(timeout_sec=0.5)
        assert node._failures >= 1 and node._k == -1 and not node.finished
        node.sim.advance_to = real
        real_check = node.sim.check_waves
        node.sim.check_waves = broken
        res = node.set_parameters([Parameter("waves.hs", value=2.0)])[0]
        assert not res.successful and "internal error" in res.reason
        assert node.get_parameter("waves.hs").value == 3.0 and node.waves is None    # unchanged
        node.sim.check_waves = real_check
        node.cmd_sub.callback(b"\x00\x01 not CDR")                                   # undecodable
        t_end = time.monotonic() + 60.0
        while not node.finished and time.monotonic() < t_end:
            executor.spin_once(timeout_sec=0.1)
        assert node.finished and node._k == 40
        node.destroy_node()
        executor.shutdown(timeout_sec=0.1)
    finally:
        rclpy.shutdown(context=ctx)
    log = read_log(mcap)
    events = [json.loads(m.decoded.data) for m in log.of("/ship_motion/events")]
    errors = [e for e in events if e["event"] == "error"]
    assert len(errors) >= 2 and any("injected failure" in e["reason"] for e in errors)
    assert any(e["event"] == "rejected_input" and "undecodable" in e["reason"] for e in events)
    assert events[-1]["event"] == "stop" and events[-1]["failed_callbacks"] == len(errors)
    assert log.counts["/ship_motion/odom"] == 41
