"""Replay an MCAP log of the node (or any ROS 2 MCAP with ros2msg schemas and CDR messages): republish its
topics with the original timing (log_time differences divided by the rate factor), as raw CDR bytes through
publishers of the logged types.

    ship-motion-replay run.mcap [--rate 2.0] [--topics /ship_motion/odom /clock] [--wait-subscribers 3.0]

The messages are published unchanged (header stamps are the original ones: consumers that need the time to advance
with the replay use the replayed /clock of a faster-than-real-time log with use_sim_time, or the rate 1.0).
Function API: `read_log(path)` (ros2_node.mcap_log) and `replay(path, rate, topics, ...)`.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from .mcap_log import LogContents, LogError, read_log
from .msgdefs import message_class

__all__ = ["read_log", "replay", "main", "LogError", "LogContents"]


def _events_qos():
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


MIN_RATE, MAX_RATE = 1e-3, 1e3   # playback speed factors accepted (1e-3: a 1 s log takes 17 min)
MAX_WAIT_S = 3600.0


def _check_rate(rate, error):
    if not (isinstance(rate, (int, float)) and MIN_RATE <= rate <= MAX_RATE):   # also NaN, inf
        raise error(f"rate {rate!r} must lie in [{MIN_RATE:g}, {MAX_RATE:g}] (a playback speed factor)")


def replay(path: str, rate: float = 1.0, topics=None, wait_subscribers: float = 0.0, node=None,
           log: LogContents | None = None, localhost_only: bool = True) -> dict:
    """Republish the messages of an MCAP log with their original spacing divided by rate.

    topics: only these (default: all). wait_subscribers: wait up to that many seconds for a subscriber on any of
    the replayed topics before the first message (discovery takes up to ~3 s), then 0.5 s more for the match to
    complete. node: an rclpy node to publish from (default: a node 'ship_motion_replay' in the default context,
    rclpy initialised if needed, then with discovery on this machine only unless localhost_only is False or
    ROS_AUTOMATIC_DISCOVERY_RANGE is set). log: the read_log of path, if already read. Returns counts, the logged
    and the replayed span [s] and the largest lateness of a publication [s]."""
    import rclpy

    _check_rate(rate, ValueError)
    contents = log if log is not None else read_log(path, topics=topics, decode=False)
    msgs = contents.messages if topics is None else [m for m in contents.messages if m.topic in set(topics)]
    missing = [] if topics is None else sorted(set(topics) - set(contents.topics))
    if missing:
        raise LogError(f"MCAP log {path!r} has no topic(s) {', '.join(missing)}; it has "
                       f"{', '.join(sorted(contents.topics))}")
    own_init = own_node = False
    if node is None:
        if not rclpy.ok():
            key = "ROS_AUTOMATIC_DISCOVERY_RANGE"  # read by the middleware at init
            saved = os.environ.get(key)
            if localhost_only and saved is None:
                os.environ[key] = "LOCALHOST"
            try:
                rclpy.init()
            finally:
                if saved is None:
                    os.environ.pop(key, None)
            own_init = True
        node = rclpy.create_node("ship_motion_replay")
        own_node = True
    try:
        pubs, skipped = {}, []
        for topic, tname in contents.topics.items():
            if topics is not None and topic not in topics:
                continue
            try:
                cls = message_class(tname)
            except ImportError as exc:
                if topics is not None:      # asked for by name: an error
                    raise LogError(f"topic {topic}: {exc}") from None
                skipped.append(topic)       # all topics: replay the others (/tf without tf2_msgs)
                continue
            # events as the node (transient local); deep histories: a slow subscriber must not lose replayed data
            qos = _events_qos() if topic.endswith("/events") else 1000
            pubs[topic] = node.create_publisher(cls, topic, qos)
        if wait_subscribers > 0:
            t_end = time.monotonic() + wait_subscribers
            while time.monotonic() < t_end and not any(p.get_subscription_count() for p in pubs.values()):
                time.sleep(0.02)
            if any(p.get_subscription_count() for p in pubs.values()):
                time.sleep(0.5)  # the subscriber's side of the match completes a little later
        counts = {t: 0 for t in pubs}
        msgs = [m for m in msgs if m.topic in pubs]
        late = 0.0
        if msgs:
            t_log0 = msgs[0].log_time
            wall0 = time.perf_counter()
            for m in msgs:
                target = wall0 + (m.log_time - t_log0) * 1e-9 / rate
                while True:
                    dt = target - time.perf_counter()
                    if dt <= 0:
                        break
                    time.sleep(dt if dt < 0.002 else dt - 0.001)
                late = max(late, time.perf_counter() - target)
                pubs[m.topic].publish(m.data)
                counts[m.topic] += 1
            replayed = time.perf_counter() - wall0
            # reliable delivery of the last messages before the publishers go away (a replay process that exits
            # at once lost its last message now and then)
            from rclpy.duration import Duration

            for pub in pubs.values():
                pub.wait_for_all_acked(Duration(seconds=5.0))
        else:
            replayed = 0.0
        span = (msgs[-1].log_time - msgs[0].log_time) * 1e-9 if msgs else 0.0
        return {"counts": counts, "messages": sum(counts.values()), "log_span_s": span, "replay_span_s": replayed,
                "rate": rate, "max_late_s": late, "truncated_log": contents.truncated, "skipped_topics": skipped}
    finally:
        if own_node:
            node.destroy_node()
        if own_init and rclpy.ok():
            rclpy.shutdown()


def main(argv=None) -> int:
    """ship-motion-replay LOG.mcap [--rate R] [--topics T ...] [--wait-subscribers S] [--list]"""
    import rclpy
    from rclpy.utilities import remove_ros_args

    raw = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(prog="ship-motion-replay", description=__doc__.split("\n\n")[0])
    ap.add_argument("log", help="MCAP file written by ship-motion-node (or any ROS 2 MCAP)")
    ap.add_argument("--rate", type=float, default=1.0,
                    help=f"playback speed factor in [{MIN_RATE:g}, {MAX_RATE:g}] (default 1.0 = original timing)")
    ap.add_argument("--topics", nargs="+", default=None, help="replay only these topics")
    ap.add_argument("--wait-subscribers", type=float, default=3.0, metavar="S",
                    help="wait up to S seconds for a subscriber before starting (default 3)")
    ap.add_argument("--list", action="store_true", help="print the topics, types and counts and exit")
    args = ap.parse_args(remove_ros_args(["ship-motion-replay", *raw])[1:])
    if not MIN_RATE <= args.rate <= MAX_RATE:   # NaN and inf too
        ap.error(f"--rate {args.rate!r} must lie in [{MIN_RATE:g}, {MAX_RATE:g}]")
    if not 0.0 <= args.wait_subscribers <= MAX_WAIT_S:
        ap.error(f"--wait-subscribers {args.wait_subscribers!r} must lie in [0, {MAX_WAIT_S:g}] s")
    try:
        contents = read_log(args.log, topics=args.topics, decode=False)
    except LogError as exc:
        print(f"ship-motion-replay: error: {exc}", file=sys.stderr)
        return 2
    if contents.truncated:
        print(f"ship-motion-replay: warning: {args.log} ends without a footer (writer killed?): replaying the "
              f"{len(contents.messages)} messages read", file=sys.stderr)
    if args.list:
        for t, tn in sorted(contents.topics.items()):
            print(f"{t}\t{tn}\t{contents.counts.get(t, 0)}")
        return 0
    rclpy.init(args=["ship-motion-replay", *raw])
    try:
        stats = replay(args.log, rate=args.rate, topics=args.topics, wait_subscribers=args.wait_subscribers,
                       log=contents)
    except LogError as exc:
        print(f"ship-motion-replay: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    finally:
        if rclpy.ok():
            rclpy.shutdown()
    for topic in stats["skipped_topics"]:
        print(f"ship-motion-replay: warning: {topic} not replayed: its type {contents.topics[topic]} is not "
              f"installed", file=sys.stderr)
    print(f"replayed {stats['messages']} messages, {stats['log_span_s']:.3f} s of log in "
          f"{stats['replay_span_s']:.3f} s (rate {args.rate:g})", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
