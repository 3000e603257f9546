"""End-to-end time of the S-175 RAOs: 40 wavelengths x 13 headings at one Froude number (goal: <= 5 s).

Breakdown: ship loading (offsets, hydrostatics), the section database (2D solves of every station on the frequency
grid, in worker processes), the strip integration + motion solution for all 520 (wavelength, heading) pairs.
Run: .venv/bin/python bench/bench_rao.py [--workers N]
"""

import argparse
import math
import os
import time

import numpy as np

from hydro.ship import load_ship
from hydro.strip.seakeeping import Seakeeping


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", type=int, default=os.cpu_count())
    ap.add_argument("--roll-damping", default="critical")
    args = ap.parse_args()
    t0 = time.perf_counter()
    ship = load_ship("s175")
    t1 = time.perf_counter()
    sk = Seakeeping(ship, 0.15, roll_damping=args.roll_damping, workers=args.workers)
    t2 = time.perf_counter()
    lam = np.linspace(0.3, 3.0, 40) * ship.lpp
    omega = np.sqrt(2 * math.pi * ship.g / lam)
    headings = np.radians(np.linspace(0, 180, 13))
    W, H = np.meshgrid(omega, headings)
    r = sk.rao(W.ravel(), H.ravel())
    t3 = time.perf_counter()
    n_solves = len(sk.database.panel_counts) * sk.database.omegas.size
    print(f"S-175, Fn 0.15, 40 wavelengths x 13 headings = {r.xi.shape[0]} RAOs, workers = {args.workers}")
    print(f"  load ship + hydrostatics : {t1 - t0:7.3f} s")
    print(f"  section database         : {t2 - t1:7.3f} s  ({len(sk.database.panel_counts)} stations x "
          f"{sk.database.omegas.size} frequencies = {n_solves} 2D solves, {sum(sk.database.panel_counts)} panels)")
    print(f"  strip theory + motions   : {t3 - t2:7.3f} s")
    print(f"  total                    : {t3 - t0:7.3f} s   (goal <= 5 s)")


if __name__ == "__main__":
    main()
