"""Regeneration of the paper's figures (calculated parts) as PNG files with the CSV behind each.

Available: Figs. 2-3 (half-immersed circular cylinder with slow lateral drift) and Figs. 6-15 (the S-175 at
Fn = 0.15 with drift angles 5, 0, -5, -10 deg).
"""

from __future__ import annotations

import os

import numpy as np

from hydro.drift import Drift
from hydro.io_utils import atomic_savefig, atomic_write_csv
from hydro.section.report import paper_figures_2d

AVAILABLE = (2, 3) + tuple(range(6, 16))


def figures_2d(out_dir: str, which=(2, 3), n_panels: int = 50) -> list[str]:
    """Figs. 2 and 3: sway/heave added mass and damping of the semicircle with drift (nu0 = 0).

    Normalisation A/(rho (2b)^2), B/(rho omega (2b)^2); A11 = sway, A22 = heave (the paper's 2D indices), and the
    sway-heave couplings A12 (sway force from heave motion) and A21, which the drift creates.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(out_dir, exist_ok=True)
    d = paper_figures_2d(n_panels=n_panels)
    w = d["omega_nd"]
    written = []
    entries = [("A11", "a", 0, 0), ("A22", "a", 1, 1), ("B11", "b", 0, 0), ("B22", "b", 1, 1),
               ("A12", "a", 0, 1), ("A21", "a", 1, 0), ("B12", "b", 0, 1), ("B21", "b", 1, 0)]
    taus = (-0.1, 0.0, 0.1)
    if 2 in which:
        fig, axs = plt.subplots(2, 4, figsize=(15, 7), constrained_layout=True)
        header = ["omega_nd"]
        cols = [w]
        for ax, (name, ab, i, j) in zip(axs.ravel(), entries):
            base = d["a1" if ab == "a" else "b1"][:, i, j]
            tau = d["a_tau" if ab == "a" else "b_tau"][:, i, j]
            for t0, style in zip(taus, ("--", "-", ":")):
                v = base + t0 * tau
                ax.plot(w, v, style, label=f"τ0 = {t0:+.1f}")
                header.append(f"{name}_tau0_{t0:+.1f}")
                cols.append(v)
            if i != j:  # tau0 fixed means V0 = tau0 g / omega -> inf as omega -> 0: show omega' >= 0.3 in range
                sel = w >= 0.3
                vals = np.concatenate([(base + t0 * tau)[sel] for t0 in taus])
                pad = 0.1 * (vals.max() - vals.min() + 1e-12)
                ax.set_ylim(vals.min() - pad, vals.max() + pad)
            ax.set_xlabel("ω' = ω√(b/g)")
            ax.set_ylabel(f"{name} (2D)")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
        fig.suptitle("Fig. 2: half-immersed circular cylinder with lateral drift (first order in τ; ν0 = 0). "
                     "Top: the paper's A11, A22, B11, B22 — their O(τ) change vanishes by mirror symmetry. "
                     "Bottom: sway–heave couplings created by the drift.", fontsize=9)
        png = os.path.join(out_dir, "fig02_semicircle_drift.png")
        atomic_savefig(fig, png)
        atomic_write_csv(os.path.join(out_dir, "fig02_semicircle_drift.csv"), header, np.array(cols).T)
        written += [png, os.path.join(out_dir, "fig02_semicircle_drift.csv")]
    if 3 in which:
        fn = d["fn"]
        k = int(np.argmin(np.abs(w - d["omega_fig3"])))
        fig, axs = plt.subplots(1, 2, figsize=(11, 4.5), constrained_layout=True)
        header = ["fn", "tau0"]
        cols = [fn, fn * w[k]]
        for ax, group in zip(axs, (("A11", "B11", "A12", "B12"), ("A22", "B22", "A21", "B21"))):
            for name in group:
                _, ab, i, j = next(e for e in entries if e[0] == name)
                base = d["a1" if ab == "a" else "b1"][k, i, j]
                tau = d["a_tau" if ab == "a" else "b_tau"][k, i, j]
                v = base + fn * w[k] * tau
                ax.plot(fn, v, "-" if name[1] == name[2] else "--", label=name)
                header.append(name)
                cols.append(v)
            ax.set_xlabel("Fn = V0/√(g b)")
            ax.set_ylabel("coefficient (2D)")
            ax.set_title(f"ω' = {w[k]:.3f}")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
        fig.suptitle("Fig. 3: coefficients against the drift Froude number (τ0 = Fn ω'), first order in τ", fontsize=9)
        png = os.path.join(out_dir, "fig03_semicircle_vs_fn.png")
        atomic_savefig(fig, png)
        atomic_write_csv(os.path.join(out_dir, "fig03_semicircle_vs_fn.csv"), header, np.array(cols).T)
        written += [png, os.path.join(out_dir, "fig03_semicircle_vs_fn.csv")]
    return written


SHIP_FIGURES = tuple(range(6, 16))
DRIFTS = (5.0, 0.0, -5.0, -10.0)


def figures_ship(out_dir: str, which=SHIP_FIGURES, roll_damping: str = "ikeda", workers=None,
                 encounter: str = "exact") -> list[str]:
    """Figs. 6-15 of the paper for the S-175 at Fn = 0.15 (chi = 0 and 90 deg, beta0 = 5, 0, -5, -10 deg).

    6/8: A22, A33, A55, A66, B22, B33, B55, B66 vs nu L (head/beam); 7/9: |F2|..|F6| vs lambda/L (head/beam);
    10: motions at beta0 = 0; 11/12: head-sea heave, pitch / sway, roll, yaw; 13/14: the same in beam waves;
    15: beam-sea motions against the drift angle at lambda/L = 0.7 and 1.2. Normalisation: docs/theory/drift_strip.md.
    encounter: the drift treatment (hydro.strip.response); "first_order" is the paper's, as its figures were made.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hydro.ship import load_ship
    from hydro.strip.seakeeping import Seakeeping
    from hydro.strip.report import coefficient_columns, coefficient_table
    from hydro.strip.response import _solver_impedance, drift_parts, drifting_motions

    os.makedirs(out_dir, exist_ok=True)
    sk = Seakeeping(load_ship("s175"), 0.15, roll_damping=roll_damping, drift=True, workers=workers)
    dm = sk.drift_model()
    L, g, U = sk.ship.lpp, sk.ship.g, sk.U
    written = []
    lam = np.round(np.arange(0.2, 2.0001, 0.025), 10)
    omega = np.sqrt(2 * np.pi * g / (lam * L))
    parts = {h: drift_parts(dm, omega, np.radians(h)) for h in (0.0, 90.0)}
    impedance_at = _solver_impedance(dm)

    def motion_amplitudes(p, w, beta):
        """|xi| per unit wave amplitude (rotations per unit wave slope) at drift angle beta, (n, 5)."""
        xi = drifting_motions(p, dm.M, dm.C, Drift(beta).lateral_velocity(U), g, encounter, impedance_at)[1]
        nu = w**2 / g
        return np.abs(xi) / np.where(np.arange(5)[None, :] >= 2, nu[:, None], 1.0)

    modes = ["sway", "heave", "roll", "pitch", "yaw"]
    ylab = {"sway": "|ξ2|/ha", "heave": "|ξ3|/ha", "roll": "|ξ4|/(ha ν)", "pitch": "|ξ5|/(ha ν)", "yaw": "|ξ6|/(ha ν)"}

    def amp(h, beta):
        return motion_amplitudes(parts[h], omega, beta)

    def save(fig, stem, header, rows):
        png = os.path.join(out_dir, f"{stem}.png")
        fig.tight_layout()
        atomic_savefig(fig, png)
        csv = os.path.join(out_dir, f"{stem}.csv")
        atomic_write_csv(csv, header, rows)
        written.extend([png, csv])

    # ---- Figs. 6 and 8: added mass and damping vs nu L
    nul = np.round(np.arange(1.0, 20.0001, 0.5), 10)
    cols = ["drift_deg"] + coefficient_columns()
    for fig_no, h in ((6, 0.0), (8, 90.0)):
        if fig_no not in which:
            continue
        rows = coefficient_table(sk, [h], nul, DRIFTS, encounter=encounter)
        fig, axs = plt.subplots(2, 4, figsize=(15, 7))
        for ax, (ab, m) in zip(axs.ravel(), [(x, y) for x in "ab" for y in ("sway", "heave", "pitch", "yaw")]):
            c = cols.index(f"{ab}_{m}")
            for b in DRIFTS:
                sel = rows[:, 0] == b
                ax.plot(rows[sel, 2], rows[sel, c], label=f"β0 = {b:g}°")
            idx = {"sway": 22, "heave": 33, "pitch": 55, "yaw": 66}[m]
            ax.set_title(f"{ab.upper()}{idx}, χ = {h:g}°, Fn = 0.15")
            ax.set_xlabel("νL")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        save(fig, f"fig{fig_no:02d}_s175_coefficients_chi{int(h)}", cols, rows)
    # ---- Figs. 7 and 9: exciting forces vs lambda/L
    for fig_no, h in ((7, 0.0), (9, 90.0)):
        if fig_no not in which:
            continue
        nu_l = 2 * np.pi / lam
        rows = coefficient_table(sk, [h], nu_l, DRIFTS, encounter=encounter)
        fig, axs = plt.subplots(1, 5, figsize=(18, 3.8))
        for ax, m in zip(axs, modes):
            c = cols.index(f"f_{m}_amp")
            for b in DRIFTS:
                sel = rows[:, 0] == b
                ax.plot(rows[sel, 3], rows[sel, c], label=f"β0 = {b:g}°")
            j = modes.index(m) + 2
            ax.set_title(f"|F{j}|/(ρg∇{'/L' if j <= 3 else ''}), χ = {h:g}°")
            ax.set_xlabel("λ/L")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        save(fig, f"fig{fig_no:02d}_s175_exciting_chi{int(h)}", cols, rows)
    # ---- motion figures: one panel per mode, one curve per (label, CSV column, values)
    def panel_fig(stem, x, x_name, x_label, panels, suptitle=None, width=4.2):
        fig, axs = plt.subplots(1, len(panels), figsize=(width * len(panels), 3.8))
        header, data = [x_name], [x]
        for ax, (m, title, curves) in zip(np.atleast_1d(axs), panels):
            for label, column, y in curves:
                ax.plot(x, y, label=label)
                header.append(column)
                data.append(y)
            ax.set_title(title)
            ax.set_xlabel(x_label)
            ax.set_ylabel(ylab[m])
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        if suptitle:
            fig.suptitle(suptitle, fontsize=9)
        save(fig, stem, header, np.array(data).T)

    def motion_fig(fig_no, h, show_modes, drifts, title):
        panels = [(m, f"{m}, χ = {h:g}°, Fn = 0.15",
                   [(f"β0 = {b:g}°", f"{m}_beta{b:+g}", amp(h, b)[:, modes.index(m)]) for b in drifts])
                  for m in show_modes]
        panel_fig(f"fig{fig_no:02d}_s175_motions", lam, "lambda_over_l", "λ/L", panels, title)

    if 10 in which:
        panels = [(m, f"{m}, β0 = 0, Fn = 0.15",
                   [(f"χ = {h:g}°", f"{m}_chi{int(h)}", amp(h, 0.0)[:, modes.index(m)]) for h in (0.0, 90.0)])
                  for m in modes]
        panel_fig("fig10_s175_motions", lam, "lambda_over_l", "λ/L", panels, width=4.0)
    if 11 in which:
        motion_fig(11, 0.0, ["heave", "pitch"], (0.0, -5.0, -10.0), "Fig. 11: head waves, heave and pitch")
    if 12 in which:
        motion_fig(12, 0.0, ["sway", "roll", "yaw"], (0.0, -5.0, -10.0), "Fig. 12: head waves, lateral motions")
    if 13 in which:
        motion_fig(13, 90.0, ["heave", "pitch"], DRIFTS, "Fig. 13: beam waves, heave and pitch")
    if 14 in which:
        motion_fig(14, 90.0, ["sway", "roll", "yaw"], DRIFTS, "Fig. 14: beam waves, lateral motions")
    if 15 in which:
        betas = np.arange(-10.0, 5.0001, 0.5)
        lams = (0.7, 1.2)
        w15 = np.sqrt(2 * np.pi * g / (np.array(lams) * L))
        p15 = drift_parts(dm, w15, np.radians(90.0))
        amps = np.array([motion_amplitudes(p15, w15, b) for b in betas])  # (beta, lam, mode)
        panels = [(m, f"{m}, χ = 90°, Fn = 0.15",
                   [(f"λ/L = {lv:g}", f"{m}_lam{lv:g}", amps[:, k, modes.index(m)]) for k, lv in enumerate(lams)])
                  for m in modes]
        panel_fig("fig15_s175_motions_vs_drift", betas, "beta0_deg", "β0 (deg)", panels, width=4.0)
    return written
