"""The full S-175 drift table: 40 wave frequencies (lambda/L 0.3-3), 13 headings 0-180 deg, 5 drift angles, one Fn
(goal: <= 10 s on the 2-core machine, linear or better in the number of headings).

Prints the total, its breakdown (2D radiation + O(tau) solves on the section grid; scattering + O(tau) scattering
solves; strip integration and motions) and the speed-up from the worker processes.
Run: .venv/bin/python bench/bench_tables.py
"""

import math
import os
import time

import numpy as np

from hydro.ship import load_ship
from hydro.strip.seakeeping import Seakeeping


def run(workers, n_headings=13, verbose=True):
    ship = load_ship("s175")
    lam = np.linspace(0.3, 3.0, 40)
    omega = np.sort(np.sqrt(2 * math.pi * ship.g / (lam * ship.lpp)))
    chi = np.radians(np.linspace(0, 180, n_headings))
    grid = np.geomspace(0.05, 3.0, 96)
    t0 = time.perf_counter()
    sk = Seakeeping(ship, 0.15, omegas=grid, roll_damping="ikeda", drift=True, workers=workers)
    t1 = time.perf_counter()
    dm = sk.drift_model()
    W, C = np.meshgrid(omega, chi)
    t_sc = time.perf_counter()
    F1, Ft, w = dm.excitation(W.ravel(), C.ravel())
    t2 = time.perf_counter()
    r = dm.motions(W.ravel(), C.ravel())  # (repeats the scattering: timed separately below)
    t3 = time.perf_counter()
    betas = np.radians([5.0, 0.0, -5.0, -10.0, -15.0])
    xi = np.stack([r.xi(-sk.U * b) for b in betas])
    t4 = time.perf_counter()
    motions_only = (t3 - t2) - (t2 - t_sc)
    total = (t1 - t0) + (t3 - t2) + (t4 - t3)
    if verbose:
        print(f"S-175 Fn 0.15: {omega.size} frequencies x {n_headings} headings x {betas.size} drift angles, "
              f"workers = {workers}")
        print(f"  2D radiation + O(tau) on the section grid : {t1 - t0:6.2f} s ({len(sk.database.panel_counts)} "
              f"stations x {grid.size} frequencies)")
        print(f"  scattering + O(tau) scattering solves     : {t2 - t_sc:6.2f} s")
        print(f"  strip integration + motions (+ drifts)    : {motions_only + (t4 - t3):6.2f} s")
        print(f"  total                                     : {total:6.2f} s   (goal <= 10 s)")
    return total, xi


def main():
    t2, xi2 = run(os.cpu_count())
    t1, xi1 = run(1, verbose=False)
    print(f"  single worker: {t1:.2f} s -> speed-up {t1 / t2:.2f}x with {os.cpu_count()} workers; "
          f"identical results: {np.array_equal(xi1, xi2)}")
    th = [run(os.cpu_count(), n, verbose=False)[0] for n in (4, 7, 13)]
    print(f"  headings 4/7/13: {th[0]:.2f} / {th[1]:.2f} / {th[2]:.2f} s")


if __name__ == "__main__":
    main()
