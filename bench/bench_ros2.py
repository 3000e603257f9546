"""ROS 2 node benchmark (figures printed, never asserted): S-175 table, irregular JONSWAP beam sea
(Hs 3 m, Tp 10 s, 200 components), drift -5 deg.

1. Real time at 100 Hz (wall clock), the node as a separate process, for --seconds: the interval jitter
   |receive interval - 10 ms| measured in a subscriber in this process, at three places: its Python callback
   (time.time_ns()), its DDS layer (the message info's received_timestamp, before this process's executor runs)
   and the node's DDS writer (source_timestamp: the node's publication times); the latency receive time - header
   stamp (same machine, same system clock; includes the timer's lateness, serialisation, DDS and the subscriber's
   executor), and the node's own timer lateness |callback time - nominal tick time| (its stop event).
   Goal: p99 jitter <= 2 ms.
2. --publish-delay N: in process, N ticks with the caller as the clock (ShipMotionNode.step, real-time mode, no
   timer): the time from entering tick() to the ~/odom publication, wall (perf_counter) and this thread's CPU time
   (thread_time: less sensitive to a loaded machine), drift -5 deg and, with --steered-tables, steering:=rudder on a
   10 deg rudder. The part of the subscriber's latency that the node's own computation adds.
3. Faster than real time (in-process, run_demo): the achieved real-time factor at 20 Hz and 100 Hz output, and the
   model's own factor (ShipSimulation.advance_to on the same grid, no ROS) for comparison.

Run: .venv/bin/python bench/bench_ros2.py [--tables out/s175_fn015.npz] [--seconds 20] [--ftrt-duration 600]
     [--steered-tables out/s175_five_speeds.npz] (also the real-time case with steering:=rudder, turning)
     [--publish-delay 3000] (only the in-process publish delay)
     [--fifo 10] (also the real-time case with the node under SCHED_FIFO: what the timer can do when the other
     processes of a loaded machine cannot preempt it)
"""

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np
import rclpy
from nav_msgs.msg import Odometry
from std_msgs.msg import Float64
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from ros2_node.mcap_log import read_log
from ros2_node.node import run_demo

DOMAIN = 69


def _pct(a):
    a = np.asarray(a)
    return f"p50 {np.percentile(a, 50):.3f}  p99 {np.percentile(a, 99):.3f}  max {a.max():.3f} ms (n = {a.size})"


def realtime(tables, seconds, rate=100.0, fifo=0, steered=False):
    """steered: the node with steering:=rudder (manoeuvring model + seakeeping over the table's speeds), turning
    on a 10 deg rudder command sent once it publishes."""
    tmp = tempfile.mkdtemp()
    env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN))
    prefix = ["chrt", "-f", str(fifo)] if fifo else []
    mode = ["-p", "steering:=rudder"] if steered else ["-p", "drift_deg:=-5.0"]
    args = [*prefix, os.path.join(os.path.dirname(sys.executable), "ship-motion-node"), "--ros-args",
            "-p", f"tables:={tables}", "-p", f"rate_hz:={rate}", "-p", "waves.kind:=jonswap", "-p", "waves.hs:=3.0",
            "-p", "waves.tp:=10.0", "-p", "waves.direction_deg:=270.0", *mode,
            "-p", f"mcap_path:={os.path.join(tmp, 'bench.mcap')}"]
    proc = subprocess.Popen(args, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ctx = Context()
    rclpy.init(context=ctx, domain_id=DOMAIN)
    node = rclpy.create_node("bench_listener", context=ctx)
    rx = []
    # with the message info: the writer's source timestamp (when the node's DDS writer sent it) and the reader's
    # received timestamp (when this process's DDS layer received it, before the Python executor ran the callback)
    node.create_subscription(Odometry, "/ship_motion/odom",
                             lambda m, info: rx.append((time.time_ns(), m.header.stamp.sec * 10**9
                                                        + m.header.stamp.nanosec, info["source_timestamp"],
                                                        info["received_timestamp"])),
                             100)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    th = threading.Thread(target=ex.spin, daemon=True)
    th.start()
    rudder = node.create_publisher(Float64, "/ship_motion/cmd_rudder", 10) if steered else None
    try:
        t_end = time.monotonic() + 300  # the node fits the fluid memory of every table speed first
        while not rx and time.monotonic() < t_end:
            time.sleep(0.05)
        if not rx:
            raise SystemExit("no odometry received from the node within 300 s")
        if rudder is not None:
            while rudder.get_subscription_count() == 0 and time.monotonic() < t_end:
                time.sleep(0.05)
            rudder.publish(Float64(data=math.radians(10.0)))
        time.sleep(1.0)  # settle after discovery
        n0 = len(rx)
        time.sleep(seconds)
        sample = rx[n0:]
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
        ex.shutdown(timeout_sec=1)
        node.destroy_node()
        rclpy.shutdown(context=ctx)
        th.join(timeout=2)
    recv = np.array([r[0] for r in sample], dtype=np.int64)
    stamps = np.array([r[1] for r in sample], dtype=np.int64)
    source = np.array([r[2] for r in sample], dtype=np.int64)
    received = np.array([r[3] for r in sample], dtype=np.int64)
    period_ms = 1e3 / rate
    jitter = np.abs(np.diff(recv) * 1e-6 - period_ms)
    latency = (recv - stamps) * 1e-6
    print(f"real time {rate:g} Hz, {seconds:g} s, subscriber in another process"
          f"{', steering:=rudder (10 deg rudder: turning)' if steered else ', drift -5 deg'}"
          f"{f' (node under chrt -f {fifo})' if fifo else ''}:")
    print(f"  rate by receive times {(len(recv) - 1) / ((recv[-1] - recv[0]) * 1e-9):.3f} Hz, "
          f"stamps {(len(stamps) - 1) / ((stamps[-1] - stamps[0]) * 1e-9):.3f} Hz")
    print(f"  interval jitter |dt_rx - {period_ms:g} ms|: {_pct(jitter)}   (the subscriber's Python callback)")
    if np.all(source > 0) and np.all(received > 0):
        print(f"    of the DDS received timestamps:  {_pct(np.abs(np.diff(received) * 1e-6 - period_ms))}   "
              "(this process's middleware, before its executor)")
        print(f"    of the DDS source timestamps:    {_pct(np.abs(np.diff(source) * 1e-6 - period_ms))}   "
              "(the node's writer: its publication times)")
        print(f"  latency source - stamp:          {_pct((source - stamps) * 1e-6)}   (the node's own share)")
    print(f"  latency receive - stamp:         {_pct(latency)}")
    log = read_log(os.path.join(tmp, "bench.mcap"), topics=["/ship_motion/events"])
    stop = next((e for e in (json.loads(m.decoded.data) for m in log.messages) if e["event"] == "stop"), None)
    if stop and stop.get("timer_lateness_ms"):
        tl = stop["timer_lateness_ms"]
        print(f"  node's timer lateness (own):     p50 {tl['p50']:.3f}  p99 {tl['p99']:.3f}  max {tl['max']:.3f} ms "
              f"(n = {tl['n']}), skipped ticks {stop['late_ticks']}")


def publish_delay(tables, ticks, steered=False):
    from rclpy.parameter import Parameter
    from rclpy.serialization import serialize_message

    from ros2_node.node import ShipMotionNode, init_context

    tmp = tempfile.mkdtemp()
    ctx = init_context(DOMAIN)
    params = [Parameter("tables", value=tables), Parameter("mcap_path", value=os.path.join(tmp, "delay.mcap")),
              Parameter("rate_hz", value=100.0), Parameter("waves.kind", value="jonswap"),
              Parameter("waves.hs", value=3.0), Parameter("waves.tp", value=10.0),
              Parameter("waves.direction_deg", value=270.0),
              Parameter("steering", value="rudder") if steered else Parameter("drift_deg", value=-5.0)]
    node = ShipMotionNode(context=ctx, parameter_overrides=params)
    node.timer.cancel()   # this function is the clock
    entered, delays = [], []
    tick, publish = node.tick, node.odom_pub.publish

    def timed_tick(k):
        entered.append((time.perf_counter(), time.thread_time()))
        tick(k)

    def timed_publish(msg):
        w, c = time.perf_counter(), time.thread_time()
        delays.append(((w - entered[-1][0]) * 1e3, (c - entered[-1][1]) * 1e3))
        publish(msg)

    node.tick, node.odom_pub.publish = timed_tick, timed_publish
    try:
        if steered:
            node.cmd_subs["cmd_rudder"].callback(serialize_message(Float64(data=math.radians(10.0))))
        for _ in range(ticks):
            node.step()
    finally:
        node.stop("bench done")
        node.destroy_node()
        rclpy.shutdown(context=ctx)
    d = np.array(delays[1:])   # (the first tick computes t = 0 in any case)
    print(f"publish delay, tick() entered -> ~/odom published, {ticks} ticks at 100 Hz, "
          f"{'steering:=rudder, 10 deg rudder' if steered else 'drift -5 deg'} (in process):")
    print(f"  wall:       {_pct(d[:, 0])}")
    print(f"  thread CPU: {_pct(d[:, 1])}")


def ftrt(tables, duration):
    tmp = tempfile.mkdtemp()
    for rate in (20.0, 100.0):
        s = run_demo(tables, os.path.join(tmp, f"ftrt_{rate:g}.mcap"), duration_s=duration, rate_hz=rate,
                     domain_id=DOMAIN)
        size = os.path.getsize(s["mcap_path"]) / 1e6
        print(f"faster than real time, {rate:g} Hz output, {duration:g} s: real-time factor {s['realtime_factor']:.0f} "
              f"({s['wall_s']:.2f} s wall, {1e6 * s['wall_s'] / s['ticks']:.0f} us per tick, {s['messages']} messages, "
              f"MCAP {size:.1f} MB; setup {s['setup_s']:.1f} s)")
    from hydro.timedomain.simulation import IrregularSeaSpec, ShipSimulation

    sim = ShipSimulation.from_file(tables, beta0_deg=-5.0)
    sim.set_waves(IrregularSeaSpec(3.0, 10.0, 270.0))
    for rate in (20.0, 100.0):
        sim.reset()
        sim.set_drift(-5.0)
        sim.set_waves(IrregularSeaSpec(3.0, 10.0, 270.0))
        n = int(duration * rate)
        t0 = time.perf_counter()
        for k in range(1, n + 1):
            sim.advance_to(k / rate)
        w = time.perf_counter() - t0
        print(f"model alone (advance_to on the {rate:g} Hz grid): real-time factor {duration / w:.0f} "
              f"({1e6 * w / n:.0f} us per tick)")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--tables", default=os.path.join(os.path.dirname(__file__), "..", "out", "s175_fn015.npz"))
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--ftrt-duration", type=float, default=600.0)
    ap.add_argument("--fifo", type=int, default=0, metavar="PRIO",
                    help="also run the real-time case with the node under SCHED_FIFO priority PRIO (chrt -f; needs "
                         "CAP_SYS_NICE)")
    ap.add_argument("--skip-ftrt", action="store_true")
    ap.add_argument("--publish-delay", type=int, default=0, metavar="N",
                    help="only the in-process publish delay over N ticks (drift, and steered with --steered-tables)")
    ap.add_argument("--steered-tables", metavar="T.npz",
                    help="also the real-time case with steering:=rudder on this multi-speed table "
                         "(e.g. out/s175_five_speeds.npz of the main job)")
    args = ap.parse_args()
    tables = os.path.abspath(args.tables)
    if not os.path.isfile(tables):
        raise SystemExit(f"{tables}: no such table file (run `hydro demo` or pass --tables)")
    if args.publish_delay:
        publish_delay(tables, args.publish_delay)
        if args.steered_tables:
            publish_delay(os.path.abspath(args.steered_tables), args.publish_delay, steered=True)
        return
    realtime(tables, args.seconds)
    if args.fifo:
        realtime(tables, args.seconds, fifo=args.fifo)
    if args.steered_tables:
        realtime(os.path.abspath(args.steered_tables), args.seconds, steered=True)
    if not args.skip_ftrt:
        ftrt(tables, args.ftrt_duration)


if __name__ == "__main__":
    main()
