"""Verification: the frequency and time domains agree under drift (docs/theory/timedomain.md section 5).

Builds an S-175 table (Fn 0.15, lambda/L 0.4-3.0 at 9 frequencies, headings 0-180 deg every 15 deg, drift angles
5, 0, -5, -10 deg, roll damping as chosen), and prints, per DOF x beta0 x chi x lambda/L:
  1. the table's exact-shift RAO against the strip solver's (hydro rao --tables --drift vs hydro rao --drift);
  2. the time-domain steady state (regular wave, amplitude 1 m, fitted at the true encounter frequency) against the
     exact-shift frequency-domain solution with the model's own stiffness and viscous damping, for the fitted
     memory at the default R2 and at a tighter R2, each as the time-domain model uses it (reduced by balanced
     truncation, hydro.timedomain.memory.reduction) and, with --reduction both, also as fitted;
  3. the paper's first-order treatment against the exact one;
and the worst case per DOF (DOFs below 0.02 of the wave amplitude / slope are shown in brackets, not judged).

    PYTHONPATH=$PWD python bench/verify_fd_td.py [--roll-damping critical|ikeda] [--r2 0.99999,0.999999]
        [--reduction on|both]
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from hydro.drift import Drift  # noqa: E402
from hydro.ship import load_ship  # noqa: E402
from hydro.strip.response import solver_response, table_response  # noqa: E402
from hydro.strip.seakeeping import Seakeeping  # noqa: E402
from hydro.tables.table import build_tables, load_tables, save_tables  # noqa: E402
from hydro.timedomain.memory import REDUCTION_RTOL  # noqa: E402
from hydro.timedomain.model import MemoryModel, ShipMotionModel  # noqa: E402
from hydro.verification.fd_td import FLOOR, agreement, fd_with_model_stiffness, td_steady_state  # noqa: E402

DOFS = ("sway", "heave", "roll", "pitch", "yaw")
BETAS = (-10.0, -5.0, 5.0)
CHIS = (0.0, 45.0, 90.0, 135.0)
LAM = np.array([0.4, 0.6, 0.8, 1.0, 1.2, 1.5, 2.0, 2.6, 3.0])


def _print_block(title, errs, judged, lam_of):
    """errs, judged: dict (beta, chi) -> (n_omega, 5)."""
    print(f"\n{title}\n(error in % of the DOF's own amplitude; [x]: below the floor {FLOOR} of wave amplitude/slope)")
    worst = {d: (0.0, None) for d in DOFS}
    for (b, c), e in errs.items():
        j = judged[(b, c)]
        print(f"beta0 {b:+5.0f}  chi {c:5.0f}   " + "  ".join(f"{d:>5s}" for d in DOFS))
        for k in range(e.shape[0]):
            cells = []
            for m, d in enumerate(DOFS):
                v = 100 * e[k, m]
                cells.append(f"{v:5.2f}" if j[k, m] else f"[{v:4.1f}]" if v < 100 else "[ >> ]")
                if j[k, m] and e[k, m] > worst[d][0]:
                    worst[d] = (e[k, m], (b, c, lam_of[k]))
            print(f"      lambda/L {lam_of[k]:4.2f}   " + "  ".join(cells))
    print("worst per DOF: " + "; ".join(f"{d} {100 * w:.3f} % (beta0 {at[0]:g}, chi {at[1]:g}, lambda/L {at[2]:.2f})"
                                        if at else f"{d} -" for d, (w, at) in worst.items()))
    return worst


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--roll-damping", default="critical", choices=["critical", "ikeda"])
    ap.add_argument("--r2", default="0.99999,0.999999", help="memory fit targets R2 (comma-separated)")
    ap.add_argument("--table", default=None, help="reuse a table file built with these settings")
    ap.add_argument("--reduction", default="on", choices=["on", "both"],
                    help="the memory as the time-domain model uses it (balanced truncation), or that and the fit")
    args = ap.parse_args(argv)
    ship = load_ship("s175")
    g = ship.g
    t0 = time.perf_counter()
    path = args.table
    if path is None:
        omega = np.sort(np.sqrt(2 * math.pi * g / (LAM * ship.lpp)))
        t = build_tables(ship, [0.15], omega, np.arange(0.0, 180.0001, 15.0), roll_damping=args.roll_damping,
                         progress=None)
        path = os.path.join(tempfile.mkdtemp(), "s175_verify.npz")
        save_tables(t, path)
    tab = load_tables(path)
    lam_of = tab.lambda_over_l
    print(f"table {path}: {time.perf_counter() - t0:.1f} s (roll damping {args.roll_damping})")
    hi = [list(tab.chi_deg).index(c) for c in CHIS]

    # 1. table vs solver, exact shift
    t0 = time.perf_counter()
    sk = Seakeeping(ship, 0.15, omegas=tab.omega_grid, roll_damping=args.roll_damping, drift=True)
    rs = solver_response(sk, tab.omega, CHIS, BETAS, "exact")
    rt = table_response(tab, 0, hi, None, BETAS, "exact")
    rf = table_response(tab, 0, hi, None, BETAS, "first_order")
    print(f"solver: {time.perf_counter() - t0:.1f} s")
    errs, judged, errs_fo = {}, {}, {}
    for b, beta in enumerate(BETAS):
        for h, chi in enumerate(CHIS):
            e, j = zip(*(agreement(rt.xi[b, h, k], rs.xi[b, h, k], w, g) for k, w in enumerate(tab.omega)))
            errs[(beta, chi)], judged[(beta, chi)] = np.array(e), np.array(j)
            errs_fo[(beta, chi)] = np.array([agreement(rf.xi[b, h, k], rt.xi[b, h, k], w, g)[0]
                                             for k, w in enumerate(tab.omega)])
    _print_block("1. hydro rao --tables --drift (exact shift) vs the strip solver", errs, judged, lam_of)
    _print_block("3. the paper's first-order treatment vs the exact shift (table)", errs_fo, judged, lam_of)

    # 2. time domain vs frequency domain with the model's own stiffness and damping
    reductions = (REDUCTION_RTOL,) if args.reduction == "on" else (None, REDUCTION_RTOL)
    for r2, rtol in ((float(v), r) for v in args.r2.split(",") for r in reductions):
        t0 = time.perf_counter()
        mem = MemoryModel.from_tables(tab, r2_target=r2, reduction_rtol=rtol)
        t_fit = time.perf_counter() - t0
        form = "as fitted" if rtol is None else f"reduced from {mem.fitted_order}"
        t0 = time.perf_counter()
        errs, judged = {}, {}
        for beta in BETAS:
            for chi in CHIS:
                h = list(tab.chi_deg).index(chi)
                model = ShipMotionModel(tab, mem, dt=0.05, beta0_deg=beta)
                rows = []
                for k, w in enumerate(tab.omega):
                    xi_td, we = td_steady_state(tab, mem, beta, chi, w)
                    xi_fd, _ = fd_with_model_stiffness(tab, mem, model, beta, h, k)
                    rows.append(agreement(xi_td, xi_fd, w, g))
                errs[(beta, chi)] = np.array([r[0] for r in rows])
                judged[(beta, chi)] = np.array([r[1] for r in rows])
        _print_block(f"2. time-domain steady state vs frequency domain (model's stiffness and damping), memory "
                     f"R2 >= {r2:g} ({mem.n_states} states {form}, fit {t_fit:.1f} s, runs "
                     f"{time.perf_counter() - t0:.1f} s)",
                     errs, judged, lam_of)

    # the case of a measurement: S-175, Fn 0.15, beta0 -10 deg, beam waves, periods 8.04, 11.59, 15.0 s (default
    # Ikeda roll damping as in hydro rao): the paper's first-order RAO against the exact shift
    periods = np.array([8.04, 11.59, 15.0])
    w = 2 * math.pi / periods
    sk_i = Seakeeping(ship, 0.15, roll_damping="ikeda", drift=True)
    r_ex = solver_response(sk_i, w, [90.0], [-10.0], "exact")
    r_fo = solver_response(sk_i, w, [90.0], [-10.0], "first_order")
    print("\nbeam waves, beta0 = -10 deg, Ikeda roll damping: hydro rao --drift=-10 (exact shift, = the time domain) "
          "against --paper-first-order: (exact - first order)/first order")
    for k, T in enumerate(periods):
        a_ex, a_fo = np.abs(r_ex.xi[0, 0, k]), np.abs(r_fo.xi[0, 0, k])
        print(f"  T {T:5.2f} s (lambda/L {2 * math.pi * g / w[k]**2 / ship.lpp:.3f}): omega_e0 "
              f"{r_fo.omega_e[0, 0, k]:.3f}, true omega_e {r_ex.omega_e[0, 0, k]:.3f} rad/s; "
              + ", ".join(f"{d} {100 * (a_ex[m] - a_fo[m]) / a_fo[m]:+.1f} %" for m, d in enumerate(DOFS)))

if __name__ == "__main__":
    main()
