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

from hydro.io_utils import atomic_savefig

from hydro.strip.response import (RAO_ORDER, coefficient_columns, coefficient_rows,  # noqa: F401  (re-exported)
                                  coefficient_scales, rao_columns, rao_rows, solver_response)


def _omega_of_wavelength(sk, lambda_over_l):
    L, g = sk.ship.lpp, sk.ship.g
    return np.sqrt(2 * math.pi * g / (np.asarray(lambda_over_l, float) * L))


def rao_table(sk, headings_deg, lambda_over_l, drifts_deg=None, encounter: str = "exact"):
    """Rows of rao_columns() (leading drift angle with drifts_deg): one per (drift, heading, lambda/L)."""
    r = solver_response(sk, _omega_of_wavelength(sk, lambda_over_l), headings_deg, drifts_deg, encounter)
    return rao_rows(r, order="beta0")


def coefficient_table(sk, headings_deg, nu_l, drifts_deg=None, encounter: str = "exact"):
    """Diagonal added mass and damping and exciting forces against nu L, the paper's section 5 normalisation;
    with drifts_deg rows (heading, drift, nu L) with a leading drift angle column."""
    nu_l = np.asarray(nu_l, float)
    omega = np.sqrt(sk.ship.g * (nu_l / sk.ship.lpp))
    r = solver_response(sk, omega, headings_deg, drifts_deg, encounter)
    return coefficient_rows(r, order="chi", nu_l=nu_l)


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
