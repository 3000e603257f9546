"""Where the drift-induced lateral motions come from (docs/theory/drift_strip.md section 8).

S-175, Fn 0.15, Ikeda roll damping. The O(tau) motion change xi_tau = Z1^-1 (F_tau - H_tau xi1) splits into
    direct:   Z1^-1 F_tau           (the current's and the shift's change of the wave exciting force)
    coupling: -Z1^-1 H_tau xi1      (the zero-drift motions acting through the O(tau) impedance)
and H_tau into its current part (g/omega_e0) Z_cur and its encounter-frequency part (g/omega_e0) nu0 dZ/domega.
Printed against lambda/L: head waves, beta0 = -10 deg: sway, roll, yaw (|tau xi_tau|, per unit wave amplitude /
slope) and the direct and coupling shares; beam waves, lambda/L 0.7 and 1.2: heave, sway, roll, yaw for
beta0 = 5, 0, -5, -10 deg (exact shift and first order) and the yaw split into its zero-drift part and the drift
part by source.

    PYTHONPATH=$PWD python bench/drift_lateral_decomposition.py
"""

import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from hydro.drift import Drift  # noqa: E402
from hydro.ship import load_ship  # noqa: E402
from hydro.strip.response import solver_response  # noqa: E402
from hydro.strip.seakeeping import Seakeeping  # noqa: E402

MODES = ("sway", "heave", "roll", "pitch", "yaw")


def main():
    ship = load_ship("s175")
    g, L = ship.g, ship.lpp
    sk = Seakeeping(ship, 0.15, drift=True)
    dm = sk.drift_model()
    U = sk.U
    lam = np.round(np.arange(0.6, 2.0001, 0.1), 10)
    w = np.sqrt(2 * math.pi * g / (lam * L))
    nu = w**2 / g
    scale = np.c_[np.ones_like(nu), np.ones_like(nu), nu, nu, nu]

    r = dm.motions(w, 0.0)
    V0 = Drift(-10.0).lateral_velocity(U)
    tau = V0 * r.omega_e0 / g
    ww = r.omega_e0[:, None, None]
    Z1 = -(ww**2) * (dm.M[None] + r.A1) + 1j * ww * (r.B1 + r.B_visc) + dm.C[None]
    direct = np.linalg.solve(Z1, r.F_tau[:, :, None])[:, :, 0]
    coupling = -np.linalg.solve(Z1, np.einsum("nij,nj->ni", r.H_tau, r.xi1)[:, :, None])[:, :, 0]
    print("head waves (chi = 0), beta0 = -10 deg: |tau xi_tau| (= the motion: xi1 = 0 for sway, roll, yaw) and "
          "its parts |tau direct|, |tau coupling|")
    print("lambda/L  " + "  ".join(f"{m + ' total/direct/coupling':>30s}" for m in ("sway", "roll", "yaw"))
          + "   heave1  pitch1")
    for k in range(lam.size):
        cells = []
        for m in ("sway", "roll", "yaw"):
            j = MODES.index(m)
            t, d, c = (abs(tau[k] * x[k, j]) / scale[k, j] for x in (r.xi_tau, direct, coupling))
            cells.append(f"{t:8.4f} / {d:8.4f} / {c:8.4f}")
        print(f"{lam[k]:6.2f}    " + "  ".join(f"{c:>30s}" for c in cells)
              + f"   {abs(r.xi1[k, 1]):6.3f}  {abs(r.xi1[k, 3]) / nu[k]:6.3f}")

    print("\nbeam waves (chi = 90 deg): amplitudes (exact shift | first order)")
    lam_b = np.array([0.7, 1.2])
    wb = np.sqrt(2 * math.pi * g / (lam_b * L))
    nub = wb**2 / g
    betas = [5.0, 0.0, -5.0, -10.0]
    rx = solver_response(sk, wb, [90.0], betas, "exact")
    rf = solver_response(sk, wb, [90.0], betas, "first_order")
    for k in range(lam_b.size):
        sc = np.array([1, 1, nub[k], nub[k], nub[k]])
        print(f"lambda/L {lam_b[k]:.1f}: " + "; ".join(
            f"{m} " + ", ".join(f"{abs(rx.xi[b, 0, k, j]) / sc[j]:.4f}|{abs(rf.xi[b, 0, k, j]) / sc[j]:.4f}"
                                for b in range(len(betas)))
            for m, j in (("heave", 1), ("sway", 0), ("roll", 2), ("yaw", 4))) + f"   (beta0 = {betas})")
    rb = dm.motions(wb, math.radians(90.0))
    wwb = rb.omega_e0[:, None, None]
    Z1b = -(wwb**2) * (dm.M[None] + rb.A1) + 1j * wwb * (rb.B1 + rb.B_visc) + dm.C[None]
    d_b = np.linalg.solve(Z1b, rb.F_tau[:, :, None])[:, :, 0]
    c_b = -np.linalg.solve(Z1b, np.einsum("nij,nj->ni", rb.H_tau, rb.xi1)[:, :, None])[:, :, 0]
    # the coupling split by the mode of xi1 it comes from
    print("\nbeam waves, yaw: zero-drift yaw |xi1_6|/nu, and per unit tau the drift part of yaw: direct (F_tau), "
          "coupling from sway, heave, roll, pitch, yaw of xi1")
    for k in range(lam_b.size):
        parts = []
        for jj in range(5):
            Hx = rb.H_tau[k][:, jj] * rb.xi1[k, jj]
            parts.append(-np.linalg.solve(Z1b[k], Hx)[4])
        tau_m10 = Drift(-10.0).tau(rb.omega_e0[k], U, g)
        print(f"  lambda/L {lam_b[k]:.1f}: yaw1 {abs(rb.xi1[k, 4]) / nub[k]:.4f} (phase "
              f"{math.degrees(np.angle(rb.xi1[k, 4])):.0f}); tau(-10) = {tau_m10:.4f}; tau*xi_tau,6/nu: direct "
              f"{tau_m10 * d_b[k, 4] / nub[k]:.4f}, coupling " + ", ".join(
                  f"{m} {tau_m10 * p / nub[k]:.4f}" for m, p in zip(MODES, parts))
              + f"; total drift part {abs(tau_m10 * (d_b[k, 4] + c_b[k, 4])) / nub[k]:.4f}")


if __name__ == "__main__":
    main()
