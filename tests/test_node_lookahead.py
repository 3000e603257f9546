"""The node's look-ahead (ros2_node/node.py ShipMotionNode.tick; ros2_node/README.md, Timing): tick k publishes
the state at t_k prepared at the end of tick k-1, then applies the inputs received since the previous tick and
advances the model to t_(k+1). In process, faster than real time with the test as the clock (step(), tick()), in
both steering modes: every published message equals an independent native run of the documented stepping (per grid
point j: advance_to(t_j); if published: record, apply the inputs announced for j; turn the mean course), an input
received between ticks k and k+1 takes effect at tick k+1 (after its publication), skipped grid points are stepped
through, nothing is computed past `duration`, and a clock jump between ticks restamps the prepared state (the
use_sim_time timer path, driven through rclpy's time source).

The comparison is to 1e-12: the node and the reference make the same calls on the same model in one process.
"""

import json
import math
import os

import numpy as np
import pytest

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

import rclpy
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from geometry_msgs.msg import TwistStamped
from std_msgs.msg import Float64

from hydro.coupled import SteeredShipSimulation
from hydro.timedomain.frames import ned_to_enu
from hydro.timedomain.simulation import ShipSimulation
from ros2_node.mcap_log import read_log
from ros2_node.node import ShipMotionNode, init_context, spec_from_json
from tests.node_reference import turn_over_interval

DOMAIN = 78
RATE = 20.0
TOL = 1e-12


@pytest.fixture(scope="module")
def ctx():
    c = init_context(DOMAIN)
    yield c
    rclpy.shutdown(context=c)


def _node(ctx, tables, mcap, steered, duration=4.0):
    params = [Parameter("tables", value=str(tables)), Parameter("mcap_path", value=str(mcap)),
              Parameter("faster_than_real_time", value=True), Parameter("rate_hz", value=RATE),
              Parameter("duration", value=duration), Parameter("waves.kind", value="jonswap"),
              Parameter("waves.hs", value=2.0), Parameter("waves.direction_deg", value=270.0),
              Parameter("waves.n_frequencies", value=40), Parameter("waves.ramp_s", value=2.0)]
    params.append(Parameter("steering", value="rudder") if steered else Parameter("drift_deg", value=-3.0))
    node = ShipMotionNode(context=ctx, parameter_overrides=params)
    node.timer.cancel()   # the test is the clock
    return node


def _twist(u, v, r):
    m = TwistStamped()
    m.header.frame_id = "base_link"
    m.twist.linear.x, m.twist.linear.y, m.twist.angular.z = u, v, r
    return serialize_message(m)


def _step_to(node, k):
    while node._k < k:
        node.step()
        assert node.last_outputs.t == pytest.approx(node._k / RATE, abs=1e-12)   # the published state's time
        if not node.finished:   # the model is one grid point ahead of the publication
            assert node.sim.t == pytest.approx((node._k + 1) / RATE, abs=1e-12)


def _published(mcap):
    """{k: vector} of the odometry, IMU, wave elevation (and steered: actuator state) per published tick, the
    events, the start event."""
    log = read_log(mcap)
    events = [json.loads(m.decoded.data) for m in log.of("/ship_motion/events")]
    start = next(e for e in events if e["event"] == "start")

    def k_of(m):
        return round((m.publish_time - start["stamp_ns"]) * start["rate_hz"] * 1e-9)

    rows = {}
    for m in log.of("/ship_motion/odom"):
        d = m.decoded
        p, q, v, w = d.pose.pose.position, d.pose.pose.orientation, d.twist.twist.linear, d.twist.twist.angular
        assert m.publish_time == d.header.stamp.sec * 10**9 + d.header.stamp.nanosec
        rows[k_of(m)] = [p.x, p.y, p.z, q.x, q.y, q.z, q.w, v.x, v.y, v.z, w.x, w.y, w.z]
    for m in log.of("/ship_motion/imu"):
        a = m.decoded.linear_acceleration
        rows[k_of(m)] += [a.x, a.y, a.z]
    for m in log.of("/ship_motion/wave_elevation"):
        rows[k_of(m)].append(m.decoded.point.z)
    for topic in ("rudder_angle", "shaft_rpm", "speed", "drift_angle"):
        for m in log.of(f"/ship_motion/{topic}"):
            rows[k_of(m)].append(m.decoded.data)
    return {k: np.array(r) for k, r in rows.items()}, events, start


def _reference(tables, events, k_last, steered, skip_k=()):
    """The documented stepping with a native model: {k: vector as _published} for every grid point to k_last; the
    inputs announced on ~/events applied at their k (except the ticks in skip_k: counterfactual)."""
    start = next(e for e in events if e["event"] == "start")
    if steered:
        sim = SteeredShipSimulation.from_file(tables, dt=start["dt"], heading_deg=start["heading_deg"])
    else:
        sim = ShipSimulation.from_file(tables, dt=start["dt"], heading_deg=start["heading_deg"],
                                       beta0_deg=start["drift_deg"])
    sim.set_waves(spec_from_json(start["waves"]), ramp_s=start["ramp_s"])
    applies = {e["k"]: e for e in events if e["event"] == "apply"}
    rate = start["rate_hz"]
    heading, yaw_rate, target, turn = start["heading_deg"], 0.0, None, 0.0
    max_step = start["max_turn_rate_deg_s"] / rate
    rows = {}
    for j in range(k_last + 1):
        o = sim.advance_to(j / rate)
        imu = sim.imu(outputs=o) if steered else sim.imu(turn_rate=-turn, outputs=o)
        e = ned_to_enu(o.north, o.east, o.down, o.roll, o.pitch, o.yaw, o.u, o.v, o.w, o.p, o.q, o.r)
        row = [*e.position, *e.orientation, *e.linear_velocity, *imu.angular_velocity, *imu.linear_acceleration,
               o.wave_elevation]
        if steered:
            row += [o.rudder_angle, o.shaft_rpm, o.speed, o.drift_angle]
        rows[j] = np.array(row)
        ev = applies.get(j) if j not in skip_k else None
        if ev is not None:
            if "waves" in ev:
                sim.set_waves(spec_from_json(ev["waves"]), ramp_s=ev["ramp_s"])
            if "drift_deg" in ev:
                sim.set_drift(ev["drift_deg"])
            if "yaw_rate" in ev:
                yaw_rate, target = ev["yaw_rate"], None
            if "heading_target_deg" in ev:
                target, yaw_rate = ev["heading_target_deg"], 0.0
            if "rudder_command" in ev:
                sim.set_rudder(ev["rudder_command"])
            if "rpm_command" in ev:
                sim.set_rpm(ev["rpm_command"])
        if not steered:
            heading, target, step, turn = turn_over_interval(heading, target, yaw_rate, max_step, rate)
            if step:
                sim.set_heading(heading)
    return rows


def _worst(published, reference):
    return max(float(np.max(np.abs(v - reference[k]))) for k, v in published.items())


@pytest.mark.parametrize("steered", [False, True], ids=["cmd_velocity", "rudder"])
def test_published_states_are_the_model_at_their_stamps_and_inputs_act_from_the_next_tick(ctx, small_table_path,
                                                                                          tmp_path, steered):
    mcap = str(tmp_path / "lookahead.mcap")
    node = _node(ctx, small_table_path, mcap, steered)
    try:
        _step_to(node, 10)
        if steered:
            before = float(node.sim.command[0])
            node.cmd_subs["cmd_rudder"].callback(serialize_message(Float64(data=0.2)))
            # queued, not applied: what the command checks read between ticks is the command of the last tick
            assert node._pending == {"rudder": 0.2} and float(node.sim.command[0]) == before
        else:
            b = math.radians(2.0)
            node.cmd_sub.callback(_twist(node.speed * math.cos(b), node.speed * math.sin(b), 0.01))
            assert set(node._pending) == {"drift", "yaw_rate"}
        _step_to(node, 11)
        assert not node._pending
        if steered:
            assert float(node.sim.command[0]) == 0.2
        _step_to(node, 20)
        node.set_parameters([Parameter("waves.hs", value=3.0), Parameter("waves.tp", value=9.0)])
        _step_to(node, 25)
        node.tick(29)            # a late tick: grid points 26-28 stepped through, not published
        _step_to(node, 30)
        if steered:
            node.cmd_subs["cmd_propeller_rpm"].callback(serialize_message(Float64(data=float(node.sim.command[1]) * 1.1)))
        else:
            node.set_parameters([Parameter("heading_deg", value=15.0)])
        while not node.finished:
            node.step()
        k_end = node._k
        assert k_end == round(4.0 * RATE) and node.sim.t == pytest.approx(k_end / RATE, abs=1e-12)   # not past the end
    finally:
        node.stop("test done")
        node.destroy_node()

    published, events, _ = _published(mcap)
    assert sorted(published) == [k for k in range(k_end + 1) if k not in (26, 27, 28)]
    applies = [e for e in events if e["event"] == "apply"]
    assert [e["k"] for e in applies] == [11, 21, 31]   # the tick after the one the input arrived behind
    reference = _reference(small_table_path, events, k_end, steered)
    worst = _worst(published, reference)
    assert worst <= TOL, worst
    # the input acted from t_11 on: the state published at 11 is that without it, the one at 12 is not
    without = _reference(small_table_path, events, 12, steered, skip_k=(11,))
    assert np.max(np.abs(published[11] - without[11])) <= TOL
    assert np.max(np.abs(published[12] - without[12])) > 1e-6
    print(f"{'rudder' if steered else 'cmd_velocity'}: {len(published)} ticks, largest difference to the native "
          f"stepping {worst:.3g}")


def test_a_clock_jump_between_ticks_restamps_the_prepared_state(ctx, small_table_path, tmp_path):
    """use_sim_time: the timer path (on_timer) fed by rclpy's time source; /clock jumps from 1000 s to 1e6 s after
    the state of the next tick was prepared with the old start stamp: it is published with the new one."""
    from builtin_interfaces.msg import Time
    from rosgraph_msgs.msg import Clock

    mcap = str(tmp_path / "jump.mcap")
    node = ShipMotionNode(context=ctx, parameter_overrides=[
        Parameter("tables", value=str(small_table_path)), Parameter("mcap_path", value=mcap),
        Parameter("rate_hz", value=RATE), Parameter("use_sim_time", value=True)])
    on_timer = node.timer.callback
    node.timer.cancel()

    class Due:   # the timer's stand-in: its call is due now (the call's nominal time = now)
        timer_period_ns = node.timer.timer_period_ns

        def time_until_next_call(self):
            return None

        def cancel(self):
            pass

    node.timer = Due()

    def clock(t):
        ns = round(t * 1e9)
        node._time_source.clock_callback(Clock(clock=Time(sec=ns // 10**9, nanosec=ns % 10**9)))
        on_timer()

    try:
        for i in range(6):
            clock(1000.0 + i / RATE)
        assert node._k == 5 and node._ahead.k == 6
        old_stamp = node._stamp_ns(6)
        clock(1e6)
        assert node._k == 6 and node._stamp_ns(6) == round(1e6 * 1e9) != old_stamp
        clock(1e6 + 1 / RATE)
        assert node._k == 7
    finally:
        node.stop("test done")
        node.destroy_node()
    log = read_log(mcap)
    events = [json.loads(m.decoded.data) for m in log.of("/ship_motion/events")]
    assert [e["k"] for e in events if e["event"] == "clock_jump"] == [6]
    odom = list(log.of("/ship_motion/odom"))
    stamps = [m.decoded.header.stamp.sec * 10**9 + m.decoded.header.stamp.nanosec for m in odom]
    assert stamps[6] == round(1e6 * 1e9) and stamps[7] == round(1e6 * 1e9) + round(1e9 / RATE)
    assert [m.publish_time for m in odom] == stamps
    for topic in ("/ship_motion/imu", "/ship_motion/pose", "/ship_motion/wave_elevation", "/tf"):
        m = list(log.of(topic))[6]
        header = m.decoded.transforms[0].header if topic == "/tf" else m.decoded.header
        assert (header.stamp.sec, header.stamp.nanosec) == (10**6, 0) and m.publish_time == stamps[6], topic
    # the state is the model's at t_6 (calm water, the grid's time, not the clock's)
    sim = ShipSimulation.from_file(small_table_path, dt=node.sim.dt)
    o = sim.advance_to(6 / RATE)
    assert odom[6].decoded.pose.pose.position.y == pytest.approx(o.north, abs=1e-12)   # ENU y = north
