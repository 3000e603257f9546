"""The ship node steered by rudder and propeller (ship-motion-node -p steering:=rudder) and the example heading
autopilot (ros2_node/autopilot.py).

ROS domains 81-82, localhost-only discovery; each test waits for a matched subscription before it judges. The steered
node's pose is compared with a native hydro.coupled.SteeredShipSimulation fed the commands announced on ~/events at
their ticks (to 1e-9: the same deterministic computation, float64 through CDR)."""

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

from hydro.timedomain.frames import ned_to_enu
from ros2_node.autopilot import HeadingPID, compass_heading_from_quaternion, sign_changes, wrap_angle
from tests.ros_peer import RosPeer, kill_and_close

NODE = os.path.join(os.path.dirname(sys.executable), "ship-motion-node")
STARTUP_S = 180.0  # table load and memory fit (one table speed): ~15 s, several times that on a loaded machine


# ------------------------------------------------------------------------------------------- the controller alone
def test_heading_from_the_quaternion_and_the_error_the_shorter_way_round():
    # the quaternion of the project's own NED -> ENU conversion (hydro.timedomain.frames), heeled and trimmed
    for heading_deg in (0.0, 30.0, 90.0, 179.0, 181.0, 270.0, 359.5):
        e = ned_to_enu(0, 0, 0, math.radians(8.0), math.radians(-3.0), math.radians(heading_deg), 0, 0, 0, 0, 0, 0)
        h = math.degrees(compass_heading_from_quaternion(*e.orientation))
        assert abs(wrap_angle(math.radians(h - heading_deg))) < 1e-12, heading_deg
    assert math.degrees(compass_heading_from_quaternion(0, 0, 0, 1)) == pytest.approx(90.0)  # ENU yaw 0 = east
    pid = HeadingPID(kp=1.0, ki=0.0, kd=0.0, filter_s=0.0, course=math.radians(359.0))
    assert math.degrees(pid.update(math.radians(1.0), 0.0, 0.0)) == pytest.approx(-2.0)  # to port, not +358
    pid = HeadingPID(kp=1.0, ki=0.0, kd=0.0, filter_s=0.0, course=math.radians(1.0))
    assert math.degrees(pid.update(math.radians(359.0), 0.0, 0.0)) == pytest.approx(2.0)  # to starboard
    # the filter works on the circle: a heading crossing north does not swing the filtered value through 180
    pid = HeadingPID(kp=1.0, ki=0.0, kd=0.0, filter_s=5.0, course=0.0)
    for k, h in enumerate((359.0, 359.5, 0.5, 1.0)):
        pid.update(math.radians(h), 0.0, float(k))
    assert abs(math.degrees(wrap_angle(pid.heading_f))) < 1.0


@pytest.mark.parametrize("order", [1, 2])
def test_the_wave_filter_attenuates_as_its_transfer_function(order):
    """A heading-rate sinusoid at a wave encounter frequency (0.8 rad/s) through the filter: amplitude ratio against
    the transfer function of its documented law, per stage x_f[n] = (1 - a) x_f[n-1] + a x[n], a = dt/(tau + dt):
    H = a / (1 - (1 - a) exp(-i w dt)), to the power of the number of stages (the continuous lag
    1/sqrt(1 + (w tau)^2) per stage is within 1.1 % of it per stage at this w dt)."""
    tau, w, dt = 4.0, 0.8, 0.1
    pid = HeadingPID(kp=1.0, ki=0.0, kd=0.0, filter_s=tau, filter_order=order)
    t = np.arange(0.0, 200.0, dt)
    out = []
    for tk in t:
        pid.update(0.0, math.sin(w * tk), float(tk))
        out.append(pid.rate_f)
    out = np.array(out)[t > 100.0]
    a = dt / (tau + dt)
    expected = abs(a / (1.0 - (1.0 - a) * np.exp(-1j * w * dt))) ** order
    assert expected == pytest.approx((1.0 + (w * tau) ** 2) ** (-order / 2), rel=0.011 * order)
    assert np.ptp(out) / 2 == pytest.approx(expected, rel=0.002)   # (peak sampling at w dt = 0.08: 0.1 %)


def test_rudder_limit_and_anti_windup():
    lim = math.radians(10.0)
    pid = HeadingPID(kp=1.5, ki=0.05, kd=0.0, rudder_limit=lim, filter_s=0.0, course=math.radians(30.0))
    for k in range(600):   # 60 s at a 30 deg error: saturated all along, to starboard
        d = pid.update(0.0, 0.0, 0.1 * k)
        assert d == pytest.approx(lim)
    assert pid.integral == 0.0   # nothing integrated while saturated the same way
    # back inside the linear range the integral acts at once, and without windup the command leaves the limit
    # as soon as the proportional part does: error 5 deg -> 1.5 * 5 = 7.5 deg < 10
    d = pid.update(math.radians(25.0), 0.0, 60.0)
    assert math.degrees(d) == pytest.approx(1.5 * 5.0 + 0.05 * (0.1 * 5.0), rel=1e-9)   # kp e + ki e dt
    assert sign_changes(np.array([0.5, 0.05, -0.05, 0.5, -0.5, -0.2, 0.3]), 0.1) == 2


# ------------------------------------------------------------------------------------------------ the node
class _Peer(RosPeer):
    """A test-side node (own context, domain) spun in a thread: odometry, rudder angle and events received,
    rudder and rpm commands sent."""

    def __init__(self, domain):
        from nav_msgs.msg import Odometry
        from std_msgs.msg import Float64, String

        from ros2_node.node import EVENTS_QOS

        super().__init__(domain, "test_peer", lock=threading.RLock())
        self.Float64 = Float64
        self.odom, self.events = [], []
        self.node.create_subscription(Odometry, "/ship_motion/odom", self._keep(self.odom), 1000)
        self.node.create_subscription(String, "/ship_motion/events", self._keep(self.events), EVENTS_QOS)
        self.rudder = self.node.create_publisher(Float64, "/ship_motion/cmd_rudder", 10)
        self.rpm = self.node.create_publisher(Float64, "/ship_motion/cmd_propeller_rpm", 10)
        self.spin()

    def _keep(self, store):
        def cb(m):
            with self.lock:
                store.append(m)
        return cb

    def model_time(self):
        with self.lock:
            if not self.odom:
                return -1.0
            s0, s = self.odom[0].header.stamp, self.odom[-1].header.stamp
        return (s.sec - s0.sec) + 1e-9 * (s.nanosec - s0.nanosec)



def test_steered_node_turns_to_starboard_rejects_bad_commands_and_logs_them(small_table_path, tmp_path):
    """Rudder 0.5 rad (beyond the 10 deg limit: saturated), bad commands (NaN, inf rudder; negative and NaN rpm),
    an rpm command; 90 s of model time faster than real time (x10), then SIGTERM."""
    import json

    from hydro.coupled import SteeredShipSimulation
    from ros2_node.mcap_log import read_log
    from ros2_node.node import spec_from_json

    mcap = str(tmp_path / "steered.mcap")
    args = [NODE, "--ros-args", "-p", f"tables:={small_table_path}", "-p", "steering:=rudder", "-p",
            "rate_hz:=20.0", "-p", "faster_than_real_time:=true", "-p", "realtime_factor:=10.0", "-p",
            f"mcap_path:={mcap}", "-p", "waves.kind:=regular", "-p", "waves.amplitude:=1.0", "-p",
            "waves.period:=10.0", "-p", "waves.direction_deg:=270.0", "-p", "waves.ramp_s:=10.0"]
    env = dict(os.environ, ROS_DOMAIN_ID="81", ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", OPENBLAS_NUM_THREADS="1")
    err = open(tmp_path / "node.stderr", "w+")
    proc = subprocess.Popen(args, env=env, stdout=subprocess.DEVNULL, stderr=err, cwd=str(tmp_path))
    peer = _Peer(81)
    F = peer.Float64
    sent_rudder = [0.5, float("nan"), float("inf"), -float("inf")]
    try:
        peer.wait_for(lambda: peer.odom and any('"start"' in e.data for e in peer.events), STARTUP_S,
                      "the first odometry and the start event")
        peer.wait_for(lambda: peer.rudder.get_subscription_count() > 0 and peer.rpm.get_subscription_count() > 0,
                      10.0, "the node's command subscriptions")
        with peer.lock:
            steering = next(d for d in map(json.loads, (e.data for e in peer.events)) if d["event"] == "steering")
        sent_rpm = [-10.0, float("nan"), steering["rpm_command"]]
        t0 = peer.model_time()
        peer.rudder.publish(F(data=sent_rudder[0]))
        peer.wait_for(lambda: peer.model_time() > t0 + 2.0, 30.0, "2 s of model time")
        for v in sent_rudder[1:]:
            peer.rudder.publish(F(data=v))
        for v in sent_rpm:
            peer.rpm.publish(F(data=v))
        peer.wait_for(lambda: peer.model_time() > t0 + 90.0, 120.0, "90 s of model time")
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=20.0) == 0
    finally:
        kill_and_close(proc, peer)
    err.seek(0)
    stderr = err.read()
    assert "cmd_rudder ignored (last good input kept)" in stderr   # (the warnings are throttled to one a second)

    log = read_log(mcap)
    events = [json.loads(m.decoded.data) for m in log.of("/ship_motion/events")]
    # every command received is in the log, valid or not, as sent
    got = [m.decoded.data for m in log.of("/ship_motion/cmd_rudder")]
    assert len(got) == len(sent_rudder) and all(a == b or (math.isnan(a) and math.isnan(b))
                                                for a, b in zip(got, sent_rudder))
    got = [m.decoded.data for m in log.of("/ship_motion/cmd_propeller_rpm")]
    assert len(got) == len(sent_rpm) and all(a == b or (math.isnan(a) and math.isnan(b))
                                             for a, b in zip(got, sent_rpm))
    rejected = [e for e in events if e["event"] == "rejected_input"]
    assert sorted(e["source"] for e in rejected) == ["cmd_propeller_rpm"] * 2 + ["cmd_rudder"] * 3
    applies = [e for e in events if e["event"] == "apply"]
    assert [e["rudder_command"] for e in applies if "rudder_command" in e] == [0.5]   # the last good one kept
    assert [e["rpm_command"] for e in applies if "rpm_command" in e] == [steering["rpm_command"]]
    assert any(e["event"] == "model_warning" and "outside the table's speeds" in e["message"] for e in events)

    odom = list(log.of("/ship_motion/odom"))
    rudder = np.array([m.decoded.data for m in log.of("/ship_motion/rudder_angle")])
    assert len(rudder) == len(odom) == len(list(log.of("/ship_motion/drift_angle")))
    lim = math.radians(steering["rudder_max_deg"])
    assert rudder.max() <= lim * (1 + 1e-12) and rudder.max() > 0.99 * lim   # saturated by the steering gear
    imu = list(log.of("/ship_motion/imu"))
    # the steered ship's specific force (SteeredShipSimulation.imu): provided, about +g on z up (FLU) at the start
    assert all(m.decoded.linear_acceleration_covariance[0] == 0.0 and abs(m.decoded.linear_acceleration.z - 9.81) < 0.5
               for m in imu[:5])

    # REP 103: a starboard turn is a negative yaw rate about z up; the heading goes from +y (north) toward +x
    q = odom[-1].decoded.pose.pose.orientation
    yaw_enu = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y ** 2 + q.z ** 2))
    assert yaw_enu < math.radians(90.0 - 20.0)
    rate = np.array([m.decoded.twist.twist.angular.z for m in odom[-600:]])   # the last 30 s
    assert rate.mean() < -math.radians(0.2)
    x = [m.decoded.pose.pose.position.x for m in odom]
    assert x[-1] > 50.0   # moved east

    # the node is an adapter: a native SteeredShipSimulation with the same commands at the same ticks
    start = next(e for e in events if e["event"] == "start")
    rate_hz = start["rate_hz"]
    sim = SteeredShipSimulation.from_file(small_table_path, dt=start["dt"], heading_deg=start["heading_deg"],
                                          rpm=steering["rpm_command"])
    sim.set_waves(spec_from_json(start["waves"]), ramp_s=start["ramp_s"])
    at = {e["k"]: e for e in applies}
    worst = 0.0
    for j, m in enumerate(odom):
        o = sim.advance_to(j / rate_hz)
        e = ned_to_enu(o.north, o.east, o.down, o.roll, o.pitch, o.yaw, o.u, o.v, o.w, o.p, o.q, o.r)
        d = m.decoded
        p, qq, v, w = d.pose.pose.position, d.pose.pose.orientation, d.twist.twist.linear, d.twist.twist.angular
        got = np.array([p.x, p.y, p.z, qq.x, qq.y, qq.z, qq.w, v.x, v.y, v.z, w.x, w.y, w.z])
        ref = np.array([*e.position, *e.orientation, *e.linear_velocity, *e.angular_velocity])
        worst = max(worst, float(np.max(np.abs(got - ref))))
        assert rudder[j] == o.rudder_angle
        ev = at.get(j)
        if ev is not None:
            if "rudder_command" in ev:
                sim.set_rudder(ev["rudder_command"])
            if "rpm_command" in ev:
                sim.set_rpm(ev["rpm_command"])
    print(f"steered node vs native: {len(odom)} ticks, largest difference {worst:.3g}")
    assert worst <= 1e-9


# ------------------------------------------------------------------------------------------------ the demo
def test_autopilot_demo_holds_its_course_and_performs_the_course_change(small_table_path, tmp_path):
    """The 900-s demo (JONSWAP Hs 3 m, Tp 10 s from the port beam; course 0, 30 deg from t = 300 s). Bounds:
    - held course (settled windows 200-300 s and 500-900 s): |mean error| <= 0.5 deg and max |error| <= 3 deg,
      a common course-keeping specification for autopilots in a moderate sea;
    - the course change reaches 30 +- 1 deg within 180 s (at the 10-deg rudder limit this ship turns at ~0.4 deg/s:
      30 deg take ~75 s plus the acceleration and the approach) and overshoots by at most 5 deg;
    - rudder activity: std <= 3 deg (less than a third of the limit) and fewer sign changes per minute than the
      wave encounter (Tp 10 s: 12 per minute if the rudder followed each wave)."""
    from ros2_node.autopilot import run_autopilot_demo
    from ros2_node.mcap_log import read_log

    mcap = str(tmp_path / "autopilot.mcap")
    r = run_autopilot_demo(small_table_path, mcap, domain_id=82)
    for key in ("heading_error_before", "heading_error_after", "course_change", "rudder"):
        print(key, {k: round(v, 3) if isinstance(v, float) else v for k, v in r[key].items()})
    print(f"real-time factor {r['realtime_factor']:.1f} ({r['ticks']} ticks, {r['wall_s']:.1f} s wall)")
    for key in ("heading_error_before", "heading_error_after"):
        assert abs(r[key]["mean_deg"]) <= 0.5 and r[key]["max_abs_deg"] <= 3.0, key
    assert r["course_change"]["time_to_1deg_s"] <= 180.0 and r["course_change"]["overshoot_deg"] <= 5.0
    assert r["rudder"]["std_deg"] <= 3.0 and r["rudder"]["sign_changes_per_min"] < 12.0
    log = read_log(mcap)
    assert log.counts["/ship_motion/cmd_rudder"] == r["commands"]   # every autopilot command in the log
    assert log.counts["/ship_motion/odom"] == r["ticks"]
