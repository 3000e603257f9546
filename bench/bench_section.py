"""Cost of the 2D section solver per section per frequency.

Zero drift: 3 radiation modes + 1 diffraction problem (goal: <= 1 ms at 40 panels).
O(tau) drift problem: extra cost on top of the zero-drift solve, for 1 and for 13 headings (goal: the O(tau)
part for 13 headings together <= 2x the zero-drift solve).

Run: .venv/bin/python bench/bench_section.py
BLAS runs single-threaded here (as in the table builder's worker processes): for these small matrices OpenBLAS's
threads cost more than they save (80 panels, 13 headings: 11.5 ms multi-threaded against 2.8 ms single-threaded).
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import time  # noqa: E402

import numpy as np  # noqa: E402

from hydro.section.geometry import semicircle  # noqa: E402
from hydro.section.solver import SectionSolver  # noqa: E402


def per_call(fn, min_time=1.0):
    fn()
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < min_time:
        fn()
        n += 1
    return (time.perf_counter() - t0) / n


def main():
    contour = semicircle(1.0)
    omegas = np.sqrt(np.linspace(0.2, 3.0, 8) * 9.81)
    headings = np.radians(np.linspace(0, 180, 13))
    print("symmetric semicircle, times per section per frequency [ms]")
    print(f"{'panels':>6s} {'zero drift':>11s} {'1 hdg: +O(tau)':>15s} {'ratio':>6s} "
          f"{'13 hdg: zero drift':>19s} {'+O(tau)':>9s} {'ratio':>6s}")
    for n in (20, 40, 80):
        s = SectionSolver(contour, n_panels=n)
        k = [0]

        def run(nw, drift):
            def f():
                k[0] = (k[0] + 1) % len(omegas)
                om = omegas[k[0]]
                K = om**2 / 9.81
                waves = np.c_[np.full(nw, K), K * np.sin(headings[:nw] if nw > 1 else [np.pi / 2])]
                s.solve(om, waves=waves, drift=drift)
            return f

        t1 = per_call(run(1, False))
        t1d = per_call(run(1, True))
        t13 = per_call(run(13, False))
        t13d = per_call(run(13, True))
        print(f"{n:6d} {1e3 * t1:11.3f} {1e3 * (t1d - t1):15.3f} {(t1d - t1) / t1:6.2f} "
              f"{1e3 * t13:19.3f} {1e3 * (t13d - t13):9.3f} {(t13d - t13) / t1:6.2f}")
    print("ratio = extra O(tau) cost / zero-drift solve with 1 diffraction problem; goals: zero drift <= 1 ms at 40 panels,"
          " 13-heading O(tau) ratio <= 2")
    # the section database's Richardson extrapolation of the O(tau) parts: one more drift solve at n/1.5 panels
    from hydro.strip.strip_theory import drift_coarse_panels

    print("\nO(tau) parts converged by Richardson extrapolation (n and n/1.5 panels), 13 headings, per section per "
          "frequency [ms]")
    print(f"{'panels':>6s} {'n/1.5':>6s} {'drift at n':>11s} {'+ drift at n/1.5':>17s} {'extra':>6s}")
    for n in (30, 40, 80):
        nc = drift_coarse_panels(n)
        sf, sc = SectionSolver(contour, n_panels=n), SectionSolver(contour, n_panels=nc)
        om = omegas[3]
        K = om**2 / 9.81
        waves = np.c_[np.full(13, K), K * np.sin(headings)]
        tf = per_call(lambda: sf.solve(om, waves=waves, drift=True))
        tc = per_call(lambda: sc.solve(om, waves=waves, drift=True))
        print(f"{n:6d} {nc:6d} {1e3 * tf:11.3f} {1e3 * tc:17.3f} {tc / tf:6.2f}")


if __name__ == "__main__":
    main()
