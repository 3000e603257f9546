"""Tables of the ship commands (`hydro rao`, `hydro coefficients`) in the paper's normalisation.

RAO columns: amplitudes |xi2|/ha, |xi3|/ha, |xi4|/(ha nu), |xi5|/(ha nu), |xi6|/(ha nu) and phases in degrees
relative to the wave elevation at the origin (the LCB on the waterline), lead positive.
Coefficient columns (paper section 5, with L^2 for the moments, see docs/theory/strip_theory.md):
A_ii/(rho V) (i <= 3), A_ii/(rho V L^2) (i >= 4); B_ii/(rho V sqrt(2g/L)), B_ii/(rho V L^2 sqrt(2g/L));
|F_j| per unit wave amplitude over rho g V/L (j <= 3) and rho g V (j >= 4).
"""

from __future__ import annotations

import math

import numpy as np

from hydro.drift import Drift
from hydro.io_utils import atomic_savefig
from hydro.strip.strip_theory import MODES

RAO_ORDER = ("heave", "pitch", "sway", "roll", "yaw")


def rao_columns():
    cols = ["heading_deg", "lambda_over_l", "omega", "omega_e"]
    for m in RAO_ORDER:
        cols += [f"{m}_amp", f"{m}_phase_deg"]
    return cols


def rao_table(sk, headings_deg, lambda_over_l):
    """Rows (one per heading, wavelength ratio) of rao_columns()."""
    L, g = sk.ship.lpp, sk.ship.g
    lam = np.asarray(lambda_over_l, float) * L
    omega = np.sqrt(2 * math.pi * g / lam)
    rows = []
    for h in headings_deg:
        r = sk.rao(omega, math.radians(h))
        amp = r.nondimensional_amplitudes(g)
        ph = r.phases_deg()
        for k in range(lam.size):
            row = [h, lam[k] / L, omega[k], r.omega_e[k]]
            for m in RAO_ORDER:
                j = MODES.index(m)
                row += [amp[k, j], ph[k, j]]
            rows.append(row)
    return np.array(rows)


def drift_rao_table(motions_source, headings_deg, lambda_over_l, drifts_deg, lpp, g, speed):
    """Rows (drift, heading, lambda/L) with a leading drift_deg column. motions_source(omega, chi) -> DriftMotions."""
    lam = np.asarray(lambda_over_l, float) * lpp
    omega = np.sqrt(2 * math.pi * g / lam)
    rows = []
    per_heading = {h: motions_source(omega, math.radians(h)) for h in headings_deg}
    for b in drifts_deg:
        V0 = Drift(b).lateral_velocity(speed)
        for h in headings_deg:
            r = per_heading[h]
            xi = r.xi(V0)
            nu = omega**2 / g
            amp = np.abs(xi) / np.where(np.arange(5)[None, :] >= 2, nu[:, None], 1.0)
            ph = np.degrees(np.angle(xi))
            for k in range(lam.size):
                row = [b, h, lam[k] / lpp, omega[k], r.omega_e0[k] + r.tau_per_v0[k] * 0]
                for m in RAO_ORDER:
                    j = MODES.index(m)
                    row += [amp[k, j], ph[k, j]]
                rows.append(row)
    return np.array(rows)


def coefficient_columns():
    cols = ["heading_deg", "nu_l", "lambda_over_l", "omega", "omega_e"]
    for m in MODES:
        cols += [f"a_{m}", f"b_{m}"]
    for m in MODES:
        cols += [f"f_{m}_amp", f"f_{m}_phase_deg"]
    return cols


def coefficient_scales(L, g, rho, V):
    """Normalisation of A, B, F (paper section 5, L^2 for moments): (sa, sb, sf), one entry per mode."""
    sa = np.array([rho * V] * 2 + [rho * V * L**2] * 3)  # (sway, heave) forces; (roll, pitch, yaw) moments
    sb = sa * math.sqrt(2 * g / L)
    sf = np.array([rho * g * V / L] * 2 + [rho * g * V] * 3)
    return sa, sb, sf


def coefficient_table(sk, headings_deg, nu_l, drifts_deg=None):
    """Diagonal added mass and damping and exciting forces against nu L, the paper's section 5 normalisation.

    With drifts_deg, rows (drift, heading, nu L) with a leading drift_deg column: A1 + tau A_tau etc."""
    ship = sk.ship
    L, g = ship.lpp, ship.g
    nu = np.asarray(nu_l, float) / L
    omega = np.sqrt(g * nu)
    sa, sb, sf = coefficient_scales(L, g, ship.rho, ship.hydrostatics.volume)
    rows = []
    if drifts_deg is not None:
        from hydro.strip.strip_theory import transverse_wave_number

        dm = sk.drift_model()
        for h in headings_deg:
            chi = math.radians(h)
            F1, Ft, w = dm.excitation(omega, chi)
            nu0 = transverse_wave_number(nu, chi)
            A1, B1, H = dm.radiation(w, nu0)
            Hh = H + 2 * g * nu0[:, None, None] * dm.M[None]
            At = -Hh.real / w[:, None, None] ** 2
            Bt = Hh.imag / w[:, None, None]
            for b in drifts_deg:
                tau = Drift(b).tau(w, sk.U, g)
                A = A1 + tau[:, None, None] * At
                B = B1 + tau[:, None, None] * Bt
                F = F1 + tau[:, None] * Ft
                for k in range(nu.size):
                    rows.append([b] + _coefficient_row(h, nu_l[k], L, omega[k], w[k], A[k], B[k], F[k], sa, sb, sf))
        return np.array(rows)
    for h in headings_deg:
        F, _, omega_e = sk.model.excitation(omega, math.radians(h))
        A, B = sk.model.radiation(omega_e)
        for k in range(nu.size):
            rows.append(_coefficient_row(h, nu_l[k], L, omega[k], omega_e[k], A[k], B[k], F[k], sa, sb, sf))
    return np.array(rows)


def _coefficient_row(h, nul, L, omega, omega_e, A, B, F, sa, sb, sf):
    row = [h, nul, 2 * math.pi / nul, omega, omega_e]
    for j in range(5):
        row += [A[j, j] / sa[j], B[j, j] / sb[j]]
    for j in range(5):
        row += [abs(F[j]) / sf[j], math.degrees(np.angle(F[j]))]
    return row


def plot_rao(rows, path, title):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = rao_columns()
    fig, axs = plt.subplots(2, 3, figsize=(13, 7), constrained_layout=True)
    labels = {"heave": "|ξ3|/ha", "pitch": "|ξ5|/(ha ν)", "sway": "|ξ2|/ha", "roll": "|ξ4|/(ha ν)", "yaw": "|ξ6|/(ha ν)"}
    for ax, m in zip(axs.ravel(), RAO_ORDER):
        c = cols.index(f"{m}_amp")
        for h in np.unique(rows[:, 0]):
            sel = rows[:, 0] == h
            ax.plot(rows[sel, 1], rows[sel, c], "-", label=f"χ = {h:g}°")
        ax.set_xlabel("λ/L")
        ax.set_ylabel(labels[m])
        ax.set_title(m)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axs.ravel()[-1].axis("off")
    fig.suptitle(title)
    atomic_savefig(fig, path)
