"""The fluid memory's order reduction (hydro/timedomain/memory/reduction.py, docs/theory/radiation_memory.md 4a) on
every table speed of a table: the fit's states and the reduced ones, the largest change of a coupling's response
(of its own size), the Hankel bound, the time of the reduction, and the condition number of the eigenvectors of the
time-domain model's step matrix Phi with the fitted and with the reduced memory (what the modal block run needs).

    .venv/bin/python bench/bench_memory_reduction.py --tables out/s175_five_speeds.npz [--dt 0.05]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time

import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tables", required=True)
    ap.add_argument("--dt", type=float, default=0.05)
    args = ap.parse_args()
    from hydro.tables.table import load_tables
    from hydro.timedomain.memory import balanced_truncation
    from hydro.timedomain.model import MemoryModel, ShipMotionModel

    t = load_tables(args.tables)
    print(f"load average {os.getloadavg()[0]:.2f}; {args.tables}: {t.fn.size} table speed(s)")
    print(f"{'Fn':>6s} {'fitted':>7s} {'reduced':>8s} {'largest change':>15s} {'Hankel bound':>13s} {'time':>7s} "
          f"{'cond V(Phi) fit':>16s} {'reduced':>9s}")
    for k, fn in enumerate(t.fn):
        full = MemoryModel.from_tables(t, fn_index=k, reduction_rtol=None)
        t0 = time.perf_counter()
        red = balanced_truncation(full.Ar, full.Br, full.Cr, t.omega_grid)
        took = time.perf_counter() - t0
        reduced = dataclasses.replace(full, Ar=red.Ar, Br=red.Br, Cr=red.Cr)
        conds = [np.linalg.cond(np.linalg.eig(ShipMotionModel(t, m, dt=args.dt, fn_index=k).Phi)[1])
                 for m in (full, reduced)]
        print(f"{fn:6.3f} {red.order_before:7d} {red.order:8d} {red.max_relative_change:15.2e} {red.bound:13.2e} "
              f"{took:6.2f}s {conds[0]:16.2e} {conds[1]:9.2e}")


if __name__ == "__main__":
    main()
