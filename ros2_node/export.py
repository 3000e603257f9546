"""Export an MCAP log of the node to CSV (one file per topic) and a PNG of the pose and the wave elevation.

    ship-motion-export run.mcap --out DIR [--no-plot]

CSV: one row per message, columns `log_time_ns`, `publish_time_ns`, then the message's fields flattened with dots
(`pose.pose.position.x`), fixed-size arrays and sequences by index (`pose.covariance.0`,
`transforms.0.header.frame_id`); floats as Python's shortest round-trip repr (full double precision: reading the
CSV back with float() gives the logged values bit for bit). File names: the topic with '/' -> '_' (`/ship_motion/odom`
-> `ship_motion_odom.csv`). PNG `pose_and_waves.png`: ENU position, roll/pitch/yaw and the wave elevation over the
log's time (from ~/odom and ~/wave_elevation).
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys

from .mcap_log import LogError, read_log

__all__ = ["export_log", "flatten", "csv_name", "main"]


def flatten(obj, prefix: str = "") -> dict:
    """The fields of a decoded message (mcap_ros2 classes with __slots__, lists, primitives) as {dotted name:
    value}."""
    out = {}
    slots = getattr(type(obj), "__slots__", None)
    if slots:
        for name in slots:
            out.update(flatten(getattr(obj, name), f"{prefix}{name}."))
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            out.update(flatten(v, f"{prefix}{i}."))
    elif isinstance(obj, (bytes, bytearray)):
        for i, v in enumerate(obj):
            out[f"{prefix}{i}"] = v
    else:
        out[prefix[:-1]] = obj
    return out


def _cell(v):
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, bool):
        return int(v)
    return v


def csv_name(topic: str) -> str:
    return (topic.strip("/").replace("/", "_") or "root") + ".csv"


def export_log(path: str, out_dir: str, plot: bool = True) -> dict:
    """Write DIR/<topic>.csv for every topic and (plot) DIR/pose_and_waves.png. Returns {csv: {topic: path},
    png: path or None, counts, truncated}. Raises LogError for an unreadable log."""
    log = read_log(path)
    os.makedirs(out_dir, exist_ok=True)
    files = {}
    for topic in sorted(log.topics):
        msgs = log.of(topic)
        rows = [flatten(m.decoded) if m.decoded is not None else {"decode_error": m.decode_error} for m in msgs]
        columns = []
        seen = set()
        for r in rows:                 # sequences of varying length: the union of the columns, in order
            for k in r:
                if k not in seen:
                    seen.add(k)
                    columns.append(k)
        p = os.path.join(out_dir, csv_name(topic))
        with open(p, "w", newline="", encoding="utf-8") as f:
            w = csv.writer(f)
            w.writerow(["log_time_ns", "publish_time_ns", *columns])
            for m, r in zip(msgs, rows):
                w.writerow([m.log_time, m.publish_time, *(_cell(r.get(c, "")) for c in columns)])
        files[topic] = p
    png = _plot(log, os.path.join(out_dir, "pose_and_waves.png")) if plot else None
    return {"csv": files, "png": png, "counts": dict(log.counts), "truncated": log.truncated}


def _plot(log, path: str):
    odom_topic = next((t for t, n in log.topics.items() if n == "nav_msgs/msg/Odometry"), None)
    wave_topic = next((t for t in log.topics if t.endswith("/wave_elevation")), None)
    if odom_topic is None:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    odom = [m for m in log.of(odom_topic) if m.decoded is not None]
    if not odom:
        return None
    t0 = odom[0].log_time
    t = [(m.log_time - t0) * 1e-9 for m in odom]
    pos = [m.decoded.pose.pose.position for m in odom]
    ori = [m.decoded.pose.pose.orientation for m in odom]

    def euler(q):
        roll = math.atan2(2 * (q.w * q.x + q.y * q.z), 1 - 2 * (q.x * q.x + q.y * q.y))
        pitch = math.asin(max(-1.0, min(1.0, 2 * (q.w * q.y - q.z * q.x))))
        yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
        return roll, pitch, yaw

    ang = [euler(q) for q in ori]
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    ax[0].plot(t, [p.x for p in pos], label="x (east)")
    ax[0].plot(t, [p.y for p in pos], label="y (north)")
    ax[0].set_ylabel("position [m]")
    ax[1].plot(t, [p.z for p in pos], label="z (up, heave)")
    ax[1].set_ylabel("heave [m]")
    for i, name in enumerate(("roll", "pitch")):
        ax[2].plot(t, [math.degrees(a[i]) for a in ang], label=name)
    ax[2].set_ylabel("roll, pitch [deg] (FLU)")
    yaw_ax = ax[2].twinx()
    yaw_ax.plot(t, [math.degrees(a[2]) for a in ang], color="tab:green", lw=0.8)
    yaw_ax.set_ylabel("ENU yaw [deg] (green)")
    if wave_topic and log.of(wave_topic):
        wv = [m for m in log.of(wave_topic) if m.decoded is not None]
        ax[3].plot([(m.log_time - t0) * 1e-9 for m in wv], [m.decoded.point.z for m in wv], label="wave elevation")
    ax[3].set_ylabel("wave elevation [m]")
    ax[3].set_xlabel(f"time since the first odometry [s] ({os.path.basename(log.path)})")
    for a in ax:
        a.grid(True, alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="ship-motion-export",
                                 description="One CSV per topic (flattened fields, full double precision) and a "
                                             "PNG of pose and wave elevation from an MCAP log.")
    ap.add_argument("log", help="MCAP log of ship-motion-node (complete or truncated)")
    ap.add_argument("--out", required=True, help="output folder (created if missing)")
    ap.add_argument("--no-plot", action="store_true", help="CSV only")
    args = ap.parse_args(argv)
    if os.path.exists(args.out) and not os.path.isdir(args.out):
        print(f"ship-motion-export: error: --out {args.out!r} exists and is not a folder", file=sys.stderr)
        return 2
    try:
        r = export_log(args.log, args.out, plot=not args.no_plot)
    except LogError as exc:
        print(f"ship-motion-export: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"ship-motion-export: error: {args.out!r}: {exc.strerror}", file=sys.stderr)
        return 2
    for topic, p in r["csv"].items():
        print(f"{p}\t{topic}\t{r['counts'].get(topic, 0)}")
    if r["png"]:
        print(r["png"])
    if r["truncated"]:
        print(f"ship-motion-export: warning: {args.log} ends without a footer (writer killed?): exported what was "
              f"read", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
