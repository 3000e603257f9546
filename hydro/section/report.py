"""Tabulated 2D section coefficients (the `hydro section` table) and the semicircle Figs. 2-3 of the paper.

Normalisation (paper Fig. 2): a_ij / (rho (2b)^p), b_ij / (rho omega (2b)^p), p = 2 for sway/heave couplings,
3 for couplings with roll, 4 for roll-roll; b = waterline half-breadth; omega' = omega sqrt(b/g), kr = K b.
With drift, the coefficients are a = a1 + tau0 a_tau, b = b1 + tau0 b_tau (a_tau = M_tau, b_tau = N_tau of eq. 37,
evaluated at the given nu0), tau0 = V0 omega / g.
"""

from __future__ import annotations

import math

import numpy as np

from hydro import limits
from hydro.section.solver import MODES, SectionSolver

BASE_COLUMNS = ["kr", "omega_nd", "a_sway", "b_sway", "a_heave", "b_heave", "a_roll", "b_roll",
                "a_sway_roll", "b_sway_roll"]
_PAIRS = [(i, j) for i in range(3) for j in range(3)]
_EXTRA_PAIRS = [p for p in _PAIRS if p not in ((0, 0), (1, 1), (2, 2), (0, 2))]  # not already in BASE_COLUMNS
_P = np.array([[2, 2, 3], [2, 2, 3], [3, 3, 4]])


def drift_columns() -> list[str]:
    """Columns appended with --tau0: all couplings not in BASE_COLUMNS (a_i_j = force i, motion j, drift
    included), then the O(tau) parts of all nine couplings (a_i_j_tau, b_i_j_tau)."""
    cols = ["tau0", "nu0"]
    cols += [f"{ab}_{MODES[i]}_{MODES[j]}" for i, j in _EXTRA_PAIRS for ab in "ab"]
    cols += [f"{ab}_{MODES[i]}_{MODES[j]}_tau" for i, j in _PAIRS for ab in "ab"]
    return cols


def section_table(contour, kr_values, n_panels=40, rho=1025.0, g=9.81, roll_centre_z=0.0, n_lid=None,
                  tau0=None, nu0=0.0):
    """Rows for a contour at the given K b values; columns BASE_COLUMNS (+ drift_columns() when tau0 is given).

    nu0 is the transverse wave number [1/m] of eq. 17 (0 for the pure 2D problem of Fig. 2).
    """
    kr_values = np.atleast_1d(np.asarray(kr_values, float))
    limits.check_list_size(kr_values.size, "--kr")
    limits.check_section_work(limits.check_panels(n_panels), kr_values.size)
    solver = SectionSolver(contour, n_panels=n_panels, rho=rho, g=g, roll_centre_z=roll_centre_z, n_lid=n_lid)
    b = contour.half_breadth
    B2 = 2.0 * b
    rows = []
    for kr in kr_values:
        omega = math.sqrt(kr * g / b)
        r = solver.solve(omega, drift=tau0 is not None)
        a = r.added_mass / (rho * B2**_P)
        bb = r.damping / (rho * omega * B2**_P)
        row = [kr, omega * math.sqrt(b / g)]
        if tau0 is not None:
            a_tau = r.drift.added_mass(nu0) / (rho * B2**_P)
            b_tau = r.drift.damping(nu0) / (rho * omega * B2**_P)
            a = a + tau0 * a_tau
            bb = bb + tau0 * b_tau
        row += [a[0, 0], bb[0, 0], a[1, 1], bb[1, 1], a[2, 2], bb[2, 2], a[0, 2], bb[0, 2]]
        if tau0 is not None:
            row += [tau0, nu0]
            row += [v for i, j in _EXTRA_PAIRS for v in (a[i, j], bb[i, j])]
            row += [v for i, j in _PAIRS for v in (a_tau[i, j], b_tau[i, j])]
        rows.append(row)
    return np.array(rows)


def paper_figures_2d(n_panels=50, rho=1025.0, g=9.81):
    """Data of the paper's Figs. 2 and 3 for the half-immersed circular cylinder (radius b = 1).

    Fig. 2: coefficients against omega' in [0.05, 2] for tau0 = -0.1, 0, 0.1 (nu0 = 0).
    Fig. 3: coefficients against Fn = V0/sqrt(g b) in [-0.05, 0.15] at omega' = 1.125, tau0 = Fn omega'.
    Returns dict of arrays: omega_nd, the (n_omega, 3, 3) a1, b1, a_tau, b_tau, and fn.
    (The paper's 2D indices 1, 2 are sway, heave: A11 = a_sway_sway, A22 = a_heave_heave.)
    """
    from hydro.section.geometry import semicircle

    solver = SectionSolver(semicircle(1.0), n_panels=n_panels, rho=rho, g=g)
    omega_nd = np.round(np.arange(0.05, 2.0001, 0.025), 10)
    a1, b1, at, bt = [], [], [], []
    for w in omega_nd:
        omega = w * math.sqrt(g / 1.0)
        r = solver.solve(omega, drift=True)
        a1.append(r.added_mass / (rho * 4.0))
        b1.append(r.damping / (rho * omega * 4.0))
        at.append(r.drift.added_mass(0.0) / (rho * 4.0))
        bt.append(r.drift.damping(0.0) / (rho * omega * 4.0))
    return {"omega_nd": omega_nd, "a1": np.array(a1), "b1": np.array(b1), "a_tau": np.array(at),
            "b_tau": np.array(bt), "fn": np.round(np.arange(-0.05, 0.15001, 0.01), 10), "omega_fig3": 1.125}


def ursell_reference(kr):
    """Ursell's multipole solution for the half-immersed circle at K R = kr in this table's normalisation (columns
    omega_nd, a_sway, b_sway, a_heave, b_heave), or None without the oracle."""
    try:
        from hydro.verification import ursell
    except ImportError:  # pragma: no cover
        return None
    kr = np.asarray(kr, float)
    a33, b33 = ursell.semicircle_heave(kr)
    a22, b22 = ursell.semicircle_sway(kr)
    # oracle normalisation a/(rho R^2), b/(rho omega R^2) -> Fig. 2 normalisation /(2R)^2
    return {"omega_nd": np.sqrt(kr), "a_heave": a33 / 4, "b_heave": b33 / 4, "a_sway": a22 / 4, "b_sway": b22 / 4}


def plot_section(rows, path, title, reference=None):
    """a and b of sway and heave against omega' (rows of section_table), with a reference (ursell_reference) as
    markers; written atomically to a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(2, 2, figsize=(9, 7), constrained_layout=True)
    spec = [("a_sway", 2, r"$A_{22}/\rho(2b)^2$ (sway)"), ("b_sway", 3, r"$B_{22}/\rho\omega(2b)^2$ (sway)"),
            ("a_heave", 4, r"$A_{33}/\rho(2b)^2$ (heave)"), ("b_heave", 5, r"$B_{33}/\rho\omega(2b)^2$ (heave)")]
    for ax, (name, col, label) in zip(axs.ravel(), spec):
        ax.plot(rows[:, 1], rows[:, col], "-", lw=1.5, label="BEM (this solver)")
        if reference is not None and name in reference:
            ax.plot(reference["omega_nd"], reference[name], "o", ms=3.5, mfc="none", label="Ursell multipoles")
        ax.set_xlabel(r"$\omega' = \omega\sqrt{b/g}$")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(title)
    from hydro.io_utils import atomic_savefig

    atomic_savefig(fig, path)
