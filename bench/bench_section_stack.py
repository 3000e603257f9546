"""Cost of one S-175 section's table work, frequency by frequency (SectionSolver.solve) against stacked
(SectionSolver.solve_frequencies), and the stacked cost for several block sizes (SectionSolver.STACK_ELEMENTS);
then the radiation-only work of the zero-drift section database (no waves, no O(tau) problem) for several block
sizes of the compiled kernels' path (SectionSolver.STACK_ELEMENTS_COMPILED; with HYDRO_JIT=0 that path is not
taken and the line says so).

The work is what the table builder's 2D worker does for one wet section (hydro.strip.kernels): the 96 grid
frequencies, radiation + scattering of the table's waves + the O(tau) problem, on the fine panel count. Prints CPU
times (time.process_time, one BLAS thread) and the machine load (os.getloadavg) before each measurement.

Run: .venv/bin/python bench/bench_section_stack.py [--station K]
"""

import argparse
import math
import os
import time

import numpy as np
from threadpoolctl import threadpool_limits

from hydro.section.solver import SectionSolver
from hydro.ship import load_ship


def _load():
    return "load %.2f %.2f %.2f" % os.getloadavg()


def section_job(station: int):
    """(contour, panel count, grid, waves per grid index) of one wet station, as build_tables sets them up."""
    from hydro.strip.drift_strip import lagrange_stencil
    from hydro.strip.kernels import table_scattering_waves
    from hydro.strip.strip_theory import panels_for_section

    ship = load_ship("s175")
    g = ship.g
    lam = np.linspace(0.3, 3.0, 40)
    omega = np.sort(np.sqrt(2 * math.pi * g / (lam * ship.lpp)))
    chi = np.radians(np.arange(0.0, 180.0001, 15.0))
    fn = 0.15
    w_max = omega.max() + omega.max() ** 2 / g * fn * math.sqrt(g * ship.lpp)
    grid = np.geomspace(0.05, max(3.0, 1.1 * w_max), 96)
    W, CH = np.meshgrid(omega, chi)
    waves = table_scattering_waves(grid, [fn * math.sqrt(g * ship.lpp)], W.ravel(), CH.ravel(), g, lagrange_stencil)
    contours = [st.contour for st in ship.hull.stations if st.contour is not None]
    contour = contours[station % len(contours)]
    n = panels_for_section(contour, grid[-1] ** 2 / g)
    return ship, contour, n, grid, [waves.get(k) for k in range(grid.size)]


def cpu_best(fn, repeat=3):
    best = math.inf
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--station", type=int, default=10, help="index of the wet station (default 10, mid-ship)")
    args = ap.parse_args()
    ship, contour, n, grid, waves = section_job(args.station)
    s = SectionSolver(contour, n_panels=n, rho=ship.rho, g=ship.g)
    total_waves = sum(0 if w is None else len(w) for w in waves)
    print(f"S-175 wet station {args.station}: {s.panels.n} panels (symmetric: {s.symmetric}), {grid.size} grid "
          f"frequencies, {total_waves} scattering problems, with the O(tau) problem; CPU s, best of 3")
    with threadpool_limits(1):
        load = _load()
        t_one = cpu_best(lambda: [s.solve(w, waves=wv, drift=True) for w, wv in zip(grid, waves)])
        print(f"  frequency by frequency (solve)           : {t_one:6.3f} s  [{load}]")
        default = SectionSolver.STACK_ELEMENTS
        for elements in (default // 4, default // 2, default, 2 * default, 8 * default):
            s.STACK_ELEMENTS = elements
            load = _load()
            t = cpu_best(lambda: s.solve_frequencies(grid, waves=waves, drift=True, wave_potentials=False))
            mark = "  (default)" if elements == default else ""
            print(f"  stacked, STACK_ELEMENTS = {elements:7d}       : {t:6.3f} s  -> {t_one / t:4.1f}x{mark}  [{load}]")
        s.STACK_ELEMENTS = default
        from hydro.compiled import COMPILED

        radiation_grid = np.geomspace(0.05, 3.0, 96)
        print(f"  radiation only, {radiation_grid.size} frequencies (the zero-drift database's work), "
              f"compiled kernels: {COMPILED}")
        if COMPILED:
            default_c = SectionSolver.STACK_ELEMENTS_COMPILED
            for elements in (default_c // 4, default_c // 2, default_c, 2 * default_c, 8 * default_c):
                s.STACK_ELEMENTS_COMPILED = elements
                load = _load()
                t = cpu_best(lambda: s.solve_frequencies(radiation_grid), repeat=5)
                mark = "  (default)" if elements == default_c else ""
                print(f"  stacked, STACK_ELEMENTS_COMPILED = {elements:7d}: {t:6.3f} s{mark}  [{load}]")


if __name__ == "__main__":
    main()
