"""Real-time factor of the time-domain model: 1 hour of a short-crested irregular sea (JONSWAP Hs 3 m, Tp 10 s,
cos-2s spreading, 200 x 15 components... by default 20 frequencies x 15 directions = 300 components), dt = 0.05 s,
one core (goals: run() >= 5000x real time, per-step advance_to >= 2000x, memory flat in run length). Prints the
factors and the per-step costs (best of 3) and the machine load.
Run: .venv/bin/python bench/bench_timedomain.py [--tables T.npz] [--duration 3600]
"""

import argparse
import math
import os
import resource
import tempfile
import time

import numpy as np

from hydro.timedomain.model import MemoryModel, ShipMotionModel
from hydro.timedomain.waves import IrregularSea


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--tables", default=None)
    ap.add_argument("--duration", type=float, default=3600.0)
    ap.add_argument("--dt", type=float, default=0.05)
    args = ap.parse_args()
    from hydro.tables.table import build_tables, load_tables, save_tables

    path = args.tables
    if path is None:
        from hydro.ship import load_ship

        ship = load_ship("s175")
        lam = np.linspace(0.3, 3.0, 40)
        om = np.sort(np.sqrt(2 * math.pi * ship.g / (lam * ship.lpp)))
        t = build_tables(ship, [0.15], om, np.arange(0.0, 180.0001, 15.0), roll_damping="critical", progress=None)
        path = os.path.join(tempfile.mkdtemp(), "s175.npz")
        save_tables(t, path)
    tab = load_tables(path)
    mem = MemoryModel.from_tables(tab)
    model = ShipMotionModel(tab, mem, dt=args.dt, beta0_deg=-5.0)
    w0, w1 = tab.omega[0], tab.omega[-1]
    sea = IrregularSea("jonswap", hs=3.0, tp=10.0, direction_deg=-90.0, spreading_s=10.0, n_frequencies=20,
                       n_directions=15, seed=1, omega_range=(w0 * 1.001, w1 * 0.999))
    model.set_sea_state_with_ramp(sea)
    n = int(args.duration / args.dt)
    print(f"{len(sea.components)} wave components, {mem.n_states} memory states, {n} steps of {args.dt} s")
    # block runs (inputs constant over the block): ShipMotionModel.run
    print("  machine load %.2f %.2f %.2f" % os.getloadavg())
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    wall = cpu = math.inf
    for _ in range(3):  # best of 3 hours
        t0, c0 = time.perf_counter(), time.process_time()
        half = n // 2
        model.run(half)
        rss_mid = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        model.run(n - half)
        wall = min(wall, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
        rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(f"  run(): wall time {wall:.2f} s for {args.duration:.0f} s simulated: real-time factor "
          f"{args.duration / wall:.0f}x (goal >= 5000x); {1e6 * wall / n:.2f} us per step; CPU time {cpu:.2f} s: "
          f"{args.duration / cpu:.0f}x")
    print(f"  max RSS before/half-way/end: {rss0 / 1024:.1f} / {rss_mid / 1024:.1f} / {rss1 / 1024:.1f} MB")
    # per-step API (what an FMU / ROS node calls every communication step): best of 3 blocks of steps
    m = min(n, 12000)
    for name, call in (("step()", lambda: model.step()),
                       ("advance_to(t + dt)", lambda: model.advance_to(model.t + args.dt))):
        best = best_cpu = math.inf
        for _ in range(3):
            t0, c0 = time.perf_counter(), time.process_time()
            for _ in range(m):
                call()
            best = min(best, time.perf_counter() - t0)
            best_cpu = min(best_cpu, time.process_time() - c0)
        goal = " (goal >= 2000x)" if name.startswith("advance_to") else ""
        print(f"  {name:18s}: {1e6 * best / m:.1f} us per step, real-time factor {m * args.dt / best:.0f}x{goal}; "
              f"CPU {1e6 * best_cpu / m:.1f} us: {m * args.dt / best_cpu:.0f}x")
    print("  machine load %.2f %.2f %.2f" % os.getloadavg())


if __name__ == "__main__":
    main()
