"""Table building for the S-175, as `hydro tables --ship s175 --fn 0.15` does it: 40 wave frequencies (lambda/L
0.3-3), 13 headings 0-180 deg, 4 drift angles, Ikeda roll damping (goals on the 2-core machine: one table <= 5 s
wall, a 5-speed table <= 20 s).

Prints, with the machine load (os.getloadavg) before each measurement and the best of --repeat runs:
  * wall and CPU time (this process + worker processes) of build_tables with all cores and with one worker;
  * where the time goes: a cProfile of the single-worker build, own time summed per part (2D solves: Green
    functions with the compiled section kernels that form the influence matrices, least-squares factorisation and
    solves, drift problem, rest of the 2D solver; strip integration and motions; Ikeda roll damping; other);
  * the 5-speed table (Fn 0.05-0.25) unless --quick;
  * the CPU time of the zero-drift 13-heading work (SectionDatabase without drift + Seakeeping.rao), and its ratio
    to a PDStrip run of the same work when its CPU time is given with --pdstrip-cpu SECONDS (no PDStrip build is
    shipped here; the absolute figure is printed in any case).
Run: .venv/bin/python bench/bench_tables.py [--quick] [--repeat N] [--pdstrip-cpu S]
"""

import argparse
import cProfile
import math
import os
import pstats
import resource
import time

import numpy as np

from hydro.ship import load_ship


def _cpu():
    s = resource.getrusage(resource.RUSAGE_SELF)
    c = resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime


def _load():
    return "load %.2f %.2f %.2f" % os.getloadavg()


def wave_frequencies(ship):
    lam = np.linspace(0.3, 3.0, 40)
    return np.sort(np.sqrt(2 * math.pi * ship.g / (lam * ship.lpp)))


def build(workers, fns=(0.15,), roll_damping="ikeda"):
    from hydro.tables.table import build_tables

    ship = load_ship("s175")
    return build_tables(ship, list(fns), wave_frequencies(ship), np.arange(0.0, 180.0001, 15.0),
                        roll_damping=roll_damping, workers=workers, progress=None)


class SectionPassTimer:
    """Wall time spent in hydro.strip.strip_theory.parallel_map (the 2D section pass in the worker processes) during
    a build; the rest of the build's wall time is serial work before and after it (set-up, imports, splines, strip
    integration, motions)."""

    def __enter__(self):
        import hydro.strip.strip_theory as st

        self._st, self._orig, self.wall = st, st.parallel_map, 0.0

        def timed_map(*a, **k):
            t0 = time.perf_counter()
            try:
                return self._orig(*a, **k)
            finally:
                self.wall += time.perf_counter() - t0

        st.parallel_map = timed_map
        return self

    def __exit__(self, *exc):
        self._st.parallel_map = self._orig


def timed(fn, repeat):
    """(best wall, cpu of that run, result, load before it) over `repeat` runs."""
    best = None
    for _ in range(repeat):
        load = _load()
        c0, t0 = _cpu(), time.perf_counter()
        r = fn()
        wall, cpu = time.perf_counter() - t0, _cpu() - c0
        if best is None or wall < best[0]:
            best = (wall, cpu, r, load)
    return best


# parts of the profile: (label, predicate on (file, function name))
_PARTS = [
    ("2D: Green functions (green/special/kernels.py)", lambda f, n: f.endswith(("section/green.py",
                                                                                 "section/special.py"))
     or (f.endswith("section/kernels.py") and n not in ("least_squares_from_raw_qr", "far_field_integrals"))),
    ("2D: least squares (numpy/scipy.linalg QR, solves)", lambda f, n: "scipy/linalg" in f or "numpy/linalg" in f
     or (f.endswith("section/stacked.py") and n in ("__init__", "solve", "body_residual"))
     or (f.endswith("section/kernels.py") and n == "least_squares_from_raw_qr")),
    ("2D: drift problem (drift_problem.py, stacked._drift)", lambda f, n: f.endswith("section/drift_problem.py")
     or (f.endswith("section/stacked.py") and n in ("_drift", "project", "rhs"))),
    ("2D: rest of the section solver", lambda f, n: f.endswith(("section/solver.py", "section/geometry.py",
                                                                 "section/stacked.py", "section/kernels.py"))),
    ("strip integration, motions, tables", lambda f, n: "/hydro/strip/" in f or "/hydro/tables/" in f),
    ("Ikeda roll damping (roll_damping.py)", lambda f, n: f.endswith("ship/roll_damping.py")),
]


def profile_breakdown(workers=1):
    pr = cProfile.Profile(time.process_time)  # CPU time: wall time on a loaded machine counts the others
    pr.enable()
    build(workers)
    pr.disable()
    st = pstats.Stats(pr)
    total = sum(v[2] for v in st.stats.values())
    parts = {label: 0.0 for label, _ in _PARTS}
    parts["numpy/scipy/python called from the above (other)"] = 0.0
    for (file, _line, name), (_cc, _nc, tt, _ct, callers) in st.stats.items():
        for label, pred in _PARTS:
            if pred(file, name):
                parts[label] += tt
                break
        else:
            parts["numpy/scipy/python called from the above (other)"] += tt
    return total, parts, st


def zero_drift_work(workers):
    from hydro.strip.seakeeping import Seakeeping

    ship = load_ship("s175")
    omega = wave_frequencies(ship)
    chi = np.radians(np.arange(0.0, 180.0001, 15.0))
    W, C = np.meshgrid(omega, chi)
    grid = np.geomspace(0.05, 3.0, 96)
    sk = Seakeeping(ship, 0.15, omegas=grid, roll_damping="ikeda", workers=workers)
    return sk.rao(W.ravel(), C.ravel())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="skip the 5-speed table")
    ap.add_argument("--repeat", type=int, default=2, help="runs per measurement; the best is printed (default 2)")
    ap.add_argument("--pdstrip-cpu", type=float, default=None,
                    help="CPU seconds of PDStrip on the zero-drift work (S-175, Fn 0.15, 40 frequencies x 13 "
                         "headings): prints the CPU ratio")
    args = ap.parse_args()
    nc = os.cpu_count()
    print(f"S-175 table as `hydro tables --fn 0.15`: 40 frequencies x 13 headings x 4 drift angles, Ikeda roll "
          f"damping; {nc} cores; best of {args.repeat}")
    with SectionPassTimer() as timer:
        def build_n():
            timer.wall = 0.0
            return build(nc), timer.wall

        wall_n, cpu_n, (t_n, pass_n), load_n = timed(build_n, args.repeat)
    print(f"  build_tables, {nc} workers : {wall_n:6.2f} s wall, {cpu_n:6.2f} s CPU   (goal <= 5 s wall)  [{load_n}]")
    print(f"    of which the 2D section pass in {nc} worker processes {pass_n:5.2f} s wall, serial work before and after "
          f"it {wall_n - pass_n:5.2f} s (the first build also imports scipy.interpolate & co.)")
    wall_1, cpu_1, t_1, load_1 = timed(lambda: build(1), args.repeat)
    same = all(np.array_equal(t_n[k], t_1[k]) for k in t_1 if k != "metadata")
    print(f"  build_tables, 1 worker  : {wall_1:6.2f} s wall, {cpu_1:6.2f} s CPU   -> {wall_1 / wall_n:.2f}x with "
          f"{nc} workers; identical arrays: {same}  [{load_1}]")
    total, parts, st = profile_breakdown(1)
    print(f"  where the time goes (cProfile of the 1-worker build, own CPU time per part; profiled total {total:.2f} s;"
          f" the profiler inflates Python-level work):")
    for label, v in sorted(parts.items(), key=lambda kv: -kv[1]):
        print(f"    {label:52s} {v:6.2f} s  {100 * v / total:5.1f} %")
    print("    top 8 functions by own time:")
    rows = sorted(st.stats.items(), key=lambda kv: -kv[1][2])[:8]
    for (file, line, name), (_cc, nc_, tt, ct, _c) in rows:
        short = "/".join(file.split("/")[-2:])
        print(f"      {tt:6.2f} s own, {ct:6.2f} s cum, {nc_:7d} calls  {short}:{line} {name}")
    if not args.quick:
        fns = (0.0, 0.05, 0.10, 0.15, 0.20)
        wall5, cpu5, _, load5 = timed(lambda: build(nc, fns), 1)
        print(f"  5 speeds (Fn 0-0.20), {nc} workers: {wall5:6.2f} s wall, {cpu5:6.2f} s CPU   (goal <= 20 s)  "
              f"[{load5}]")
    wz, cz, _, loadz = timed(lambda: zero_drift_work(1), args.repeat)
    print(f"  zero-drift 13-heading work (radiation database + scattering + motions), 1 worker: {wz:.2f} s wall, "
          f"{cz:.2f} s CPU  [{loadz}]")
    if args.pdstrip_cpu:
        print(f"    PDStrip {args.pdstrip_cpu:.2f} s CPU -> {args.pdstrip_cpu / cz:.1f}x less CPU here (goal >= 10x)")
    else:
        print("    PDStrip CPU ratio: no PDStrip figure given (--pdstrip-cpu SECONDS)")


if __name__ == "__main__":
    main()
