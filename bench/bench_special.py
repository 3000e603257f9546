"""Benchmark hydro.section.special.exp1_scaled against np.exp(u) * scipy.special.exp1(u).

Run:  PYTHONPATH=. python3 bench/bench_special.py [--repeat N]

Times (best of N repeats) for 100, 1000 and 10000 points of
  * the caller's distribution: left half plane, |u| log-uniform in [1e-3, 50],
    arg u uniform in [pi/2, pi] and its mirror (the required >= 3x case),
  * the whole plane, |u| log-uniform in [1e-3, 1e3], arg u uniform.
"""

from __future__ import annotations

import argparse
import sys
import time
import timeit
from pathlib import Path

import numpy as np
import scipy.special

try:
    from hydro.section.special import exp1_scaled, _table
except ImportError:                                   # run from a checkout without PYTHONPATH
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from hydro.section.special import exp1_scaled, _table


def left_half_plane(rng, n):
    r = np.exp(rng.uniform(np.log(1e-3), np.log(50.0), n))
    th = rng.uniform(np.pi / 2, np.pi, n) * rng.choice([-1.0, 1.0], n)
    return r * np.exp(1j * th)


def whole_plane(rng, n):
    r = np.exp(rng.uniform(np.log(1e-3), np.log(1e3), n))
    return r * np.exp(1j * rng.uniform(-np.pi, np.pi, n))


def scipy_scaled(u):
    return np.exp(u) * scipy.special.exp1(u)


def best_time(f, u, repeat):
    number = max(1, 20000 // u.size)
    return min(timeit.repeat(lambda: f(u), number=number, repeat=repeat)) / number


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=15)
    args = ap.parse_args()

    t0 = time.perf_counter()
    _table()                                          # one-time lazy set-up
    print(f"one-time table set-up: {1e3 * (time.perf_counter() - t0):.1f} ms")

    rng = np.random.default_rng(0)
    for name, gen in (("left half plane (caller)", left_half_plane),
                      ("whole plane", whole_plane)):
        print(f"\n{name}")
        print(f"{'points':>8} {'scipy [us]':>12} {'exp1_scaled [us]':>17} "
              f"{'ns/point':>9} {'speed-up':>9} {'max rel diff':>13}")
        for n in (100, 1000, 10000):
            u = gen(rng, n)
            with np.errstate(all="ignore"):
                ts = best_time(scipy_scaled, u, args.repeat)
                tf = best_time(exp1_scaled, u, args.repeat)
                a, b = exp1_scaled(u), scipy_scaled(u)
            ok = np.isfinite(b)
            diff = np.max(np.abs(a[ok] - b[ok]) / np.abs(a[ok]))
            print(f"{n:8d} {1e6 * ts:12.1f} {1e6 * tf:17.1f} {1e9 * tf / n:9.0f} "
                  f"{ts / tf:8.2f}x {diff:13.1e}")


if __name__ == "__main__":
    main()
