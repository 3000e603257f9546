"""One frequency-domain result for the strip solver and for a table, the two treatments of the drift's
encounter-frequency shift, and the paper's section 5 normalisation of the RAO and coefficient tables.

FrequencyResponse holds, on named axes (beta0_deg, chi_deg, omega), the encounter frequency at which the
coefficients are evaluated, the complex motions xi per unit wave amplitude and A, B (hydrodynamic), F. It is
produced by ``solver_response`` (Seakeeping / DriftStripModel) and ``table_response`` (DriftTables) with the same
drift algebra (``drifting_motions``), and turned into the CSV rows of ``hydro rao`` and ``hydro coefficients`` by
``rao_rows`` and ``coefficient_rows`` (one normalisation for both sources).

Drift treatments (docs/theory/drift_strip.md section 7), V0 = -U beta0, omega_e = omega_e0 + nu0 V0:
    encounter="exact" (default): the encounter-frequency shift is kinematics and is taken exactly; only the
        lateral-current part of the O(tau) problem is linearised. Z(omega_e) = -omega_e^2 (M + A1(omega_e))
        + i omega_e (B1 + B_visc)(omega_e) + C + V0 Z_cur(omega_e), F = F1 + tau F_tau (tau = V0 omega_e0/g; the
        exciting force is smooth in frequency and keeps its first-order shift). This is what the time-domain model
        integrates.
    encounter="first_order": the paper's strict O(tau) result about omega_e0 (eqs. 7-8, 12-14):
        xi = xi1 + tau xi_tau, A = A1 + tau A_tau, B = B1 + tau B_tau, F = F1 + tau F_tau, all at omega_e0.
At beta0 = 0 both are the zero-drift result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hydro.constants import MODES
from hydro.drift import Drift

__all__ = ["ENCOUNTER_TREATMENTS", "FrequencyResponse", "DriftParts", "drift_parts", "first_order_coefficients",
           "drifting_motions", "solver_response", "table_response", "rao_columns", "rao_rows",
           "coefficient_columns", "coefficient_rows", "coefficient_scales", "RAO_ORDER"]

ENCOUNTER_TREATMENTS = ("exact", "first_order")
RAO_ORDER = ("heave", "pitch", "sway", "roll", "yaw")


def _check_encounter(encounter):
    if encounter not in ENCOUNTER_TREATMENTS:
        raise ValueError(f"encounter must be one of {ENCOUNTER_TREATMENTS}, got {encounter!r}")


@dataclass(frozen=True)
class FrequencyResponse:
    """Frequency-domain results on the axes (beta0_deg, chi_deg, omega).

    omega [n_omega] wave frequency [rad/s]; chi_deg [n_chi] wave direction (0 head, 90 from port);
    beta0_deg [n_beta] drift angle (the paper's sign); omega_e [n_beta, n_chi, n_omega] the (signed) encounter
    frequency at which A, B are evaluated (omega_e0 for the first-order treatment and zero drift, the true
    omega_e0 + nu0 V0 for the exact one); xi [.., 5] complex motions per unit wave amplitude (rotations in rad);
    A, B [.., 5, 5] hydrodynamic added mass and damping (no viscous roll damping); F [.., 5] exciting force per
    unit wave amplitude. Modes sway, heave, roll, pitch, yaw. drift: whether the drift terms were computed (the
    CSV rows then lead with the drift angle). lpp, g, rho, volume: the ship's, for the normalisation."""

    omega: np.ndarray
    chi_deg: np.ndarray
    beta0_deg: np.ndarray
    omega_e: np.ndarray
    xi: np.ndarray
    A: np.ndarray
    B: np.ndarray
    F: np.ndarray
    lpp: float
    g: float
    rho: float
    volume: float
    encounter: str = "exact"
    drift: bool = True

    def __post_init__(self):
        nb, nc, no = self.beta0_deg.size, self.chi_deg.size, self.omega.size
        for name, shape in (("omega_e", (nb, nc, no)), ("xi", (nb, nc, no, 5)), ("A", (nb, nc, no, 5, 5)),
                            ("B", (nb, nc, no, 5, 5)), ("F", (nb, nc, no, 5))):
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"FrequencyResponse: {name} has shape {np.shape(getattr(self, name))}, "
                                 f"expected {shape}")

    @property
    def wave_number(self) -> np.ndarray:
        return self.omega**2 / self.g

    def nondimensional_amplitudes(self) -> np.ndarray:
        """|xi2|/ha, |xi3|/ha, |xi4|/(ha nu), |xi5|/(ha nu), |xi6|/(ha nu) (the paper's section 6), like xi."""
        nu = self.wave_number
        scale = np.where(np.arange(5)[None, :] >= 2, nu[:, None], 1.0)
        return np.abs(self.xi) / scale


# ---------------------------------------------------------------------------------------------------------- drift

@dataclass(frozen=True)
class DriftParts:
    """The beta0-independent pieces of the drift problem at (chi, omega) points, (n, ...) arrays: the encounter
    frequency omega_e0 (signed), nu0, the zero-drift A1, B1 (hydrodynamic), viscous B_visc at omega_e0, F1, the
    O(tau) F_tau, A_tau, B_tau (hydrodynamic, first_order_coefficients), the motions xi1, xi_tau."""

    omega_e0: np.ndarray
    nu0: np.ndarray
    A1: np.ndarray
    B1: np.ndarray
    B_visc: np.ndarray
    F1: np.ndarray
    F_tau: np.ndarray
    A_tau: np.ndarray
    B_tau: np.ndarray
    xi1: np.ndarray
    xi_tau: np.ndarray


def drift_parts(dm, omega, chi) -> DriftParts:
    """DriftParts of a DriftStripModel for waves (omega [rad/s], chi [rad]) (broadcast, flattened)."""
    from hydro.strip.strip_theory import transverse_wave_number

    r = dm.motions(omega, chi)
    nu0 = transverse_wave_number(r.omega**2 / dm.db.g, r.chi)
    A_tau, B_tau = first_order_coefficients(r.H_tau, nu0, r.omega_e0, dm.M, dm.db.g)
    return DriftParts(omega_e0=r.omega_e0, nu0=nu0, A1=r.A1, B1=r.B1, B_visc=r.B_visc, F1=r.F1, F_tau=r.F_tau,
                      A_tau=A_tau, B_tau=B_tau, xi1=r.xi1, xi_tau=r.xi_tau)


def first_order_coefficients(H_tau, nu0, omega_e0, M, g):
    """(A_tau, B_tau): the hydrodynamic O(tau) impedance H_hyd,tau = H_tau + 2 g nu0 M = -omega_e0^2 A_tau +
    i omega_e0 B_tau (H_tau holds the inertia's share -2 omega_e0 M (g/omega_e0) nu0 of the frequency shift)."""
    H_hyd = H_tau + 2 * g * np.asarray(nu0)[:, None, None] * M[None]
    w = np.asarray(omega_e0)[:, None, None]
    return -H_hyd.real / w**2, H_hyd.imag / w


def drifting_motions(p: DriftParts, M, C, V0: float, g: float, encounter: str, impedance_at=None,
                     reuse_zero_drift: bool = True):
    """(omega_e, xi, A, B, F) at the lateral velocity V0 for every point of DriftParts p.

    encounter="first_order": the paper's O(tau) result at omega_e0. encounter="exact": the zero-drift impedance
    at the true encounter frequency omega_e = omega_e0 + nu0 V0 plus V0 times the lateral-current impedance,
    F = F1 + tau F_tau; impedance_at(w, p) -> (A1, B1, B_visc, Z_cur) at |omega_e| = w (arrays (n, 5, 5)) supplies
    the frequency dependence. For a negative encounter frequency the physical system at -w is the conjugate one
    (Z(-w) = conj Z(w)), so Z_cur is conjugated there. V0 = 0 returns the zero-drift pieces unchanged unless
    reuse_zero_drift is False (M, C or impedance_at differ from those the pieces were solved with)."""
    _check_encounter(encounter)
    w0 = p.omega_e0
    tau = V0 * w0 / g
    F = p.F1 + tau[:, None] * p.F_tau
    if V0 == 0.0 and reuse_zero_drift:
        return w0.copy(), p.xi1.copy(), p.A1.copy(), p.B1.copy(), p.F1.copy()
    if encounter == "first_order":
        t = tau[:, None, None]
        return w0.copy(), p.xi1 + tau[:, None] * p.xi_tau, p.A1 + t * p.A_tau, p.B1 + t * p.B_tau, F
    we = w0 + p.nu0 * V0
    w = np.abs(we)
    A1, B1, Bv, Zc = impedance_at(w, p)
    Zc_signed = np.where((we < 0)[:, None, None], np.conj(Zc), Zc)
    ww = we[:, None, None]
    Z = -(ww**2) * (M[None] + A1) + 1j * ww * (B1 + Bv) + C[None] + V0 * Zc_signed
    xi = np.linalg.solve(Z, F[:, :, None])[:, :, 0]
    wa = w[:, None, None]
    return we, xi, A1 - V0 * Zc.real / wa**2, B1 + V0 * Zc.imag / wa, F


def _solver_impedance(dm):
    def at(w, p):
        H1, Zc, _ = dm._impedance_parts(w, frequency_derivative=False)
        wa = w[:, None, None]
        Bv = dm.B_visc(w) if dm.B_visc is not None else np.zeros((w.size, 5, 5))
        return -H1.real / wa**2, H1.imag / wa, Bv, Zc
    return at


def solver_response(sk, omega, chi_deg, beta0_deg=None, encounter: str = "exact") -> FrequencyResponse:
    """FrequencyResponse of a Seakeeping model (hydro.strip.seakeeping) for wave frequencies omega [rad/s] and
    directions chi_deg; with beta0_deg (a list of drift angles) the drift-extended strip theory (sk must have been
    built with drift=True), without it the zero-drift strip theory."""
    _check_encounter(encounter)
    omega = np.atleast_1d(np.asarray(omega, float))
    chi_deg = np.atleast_1d(np.asarray(chi_deg, float))
    ship = sk.ship
    common = dict(lpp=ship.lpp, g=ship.g, rho=ship.rho, volume=ship.hydrostatics.volume, encounter=encounter)
    nc, no = chi_deg.size, omega.size
    if beta0_deg is None:
        from hydro.strip.motions import solve_motions

        we = np.zeros((1, nc, no)); xi = np.zeros((1, nc, no, 5), complex)
        A = np.zeros((1, nc, no, 5, 5)); B = np.zeros_like(A); F = np.zeros((1, nc, no, 5), complex)
        for h, c in enumerate(chi_deg):
            r = solve_motions(sk.model, sk.body, sk.C, omega, math.radians(c), B_visc=sk.viscous_roll_damping)
            we[0, h], xi[0, h], F[0, h] = r.omega_e, r.xi, r.F
            A[0, h], B[0, h] = sk.model.radiation(r.omega_e)
        return FrequencyResponse(omega=omega, chi_deg=chi_deg, beta0_deg=np.zeros(1), omega_e=we, xi=xi, A=A, B=B,
                                 F=F, drift=False, **common)
    dm = sk.drift_model()
    parts = [drift_parts(dm, omega, math.radians(c)) for c in chi_deg]
    return _drift_response(parts, omega, chi_deg, beta0_deg, dm.M, dm.C, sk.U, ship.g, encounter,
                           _solver_impedance(dm), common)


def _drift_response(parts, omega, chi_deg, beta0_deg, M, C, U, g, encounter, impedance_at, common):
    beta0_deg = np.atleast_1d(np.asarray(beta0_deg, float))
    nb, nc, no = beta0_deg.size, chi_deg.size, omega.size
    we = np.zeros((nb, nc, no)); xi = np.zeros((nb, nc, no, 5), complex)
    A = np.zeros((nb, nc, no, 5, 5)); B = np.zeros_like(A); F = np.zeros((nb, nc, no, 5), complex)
    for b, beta in enumerate(beta0_deg):
        V0 = Drift(beta).lateral_velocity(U)
        for h, p in enumerate(parts):
            we[b, h], xi[b, h], A[b, h], B[b, h], F[b, h] = drifting_motions(p, M, C, V0, g, encounter, impedance_at)
    return FrequencyResponse(omega=omega, chi_deg=chi_deg, beta0_deg=beta0_deg, omega_e=we, xi=xi, A=A, B=B, F=F,
                             drift=True, **common)


class _TableImpedance:
    """The table's zero-drift A(omega), B(omega), current impedance and viscous damping at any encounter frequency
    of its grid: cubic splines on omega_grid, anchored at the table's own values at omega_e0
    (X(w) = X_table(omega_e0) + spline(w) - spline(omega_e0)), so that the grid interpolation error cancels to first
    order in the shift and beta0 = 0 is the stored zero-drift result."""

    def __init__(self, tables, fn_index):
        from scipy.interpolate import CubicSpline

        grid = tables.omega_grid
        self.tables = tables
        self.range = (float(grid[0]), float(grid[-1]))
        self.A = CubicSpline(grid, tables.A_grid[fn_index], axis=0)
        self.B = CubicSpline(grid, tables.B_grid[fn_index], axis=0)
        self.Zc = CubicSpline(grid, tables.Z_current_grid[fn_index], axis=0)
        bv = tables.arrays.get("B_visc_grid")
        self.Bv = CubicSpline(grid, bv[fn_index], axis=0) if bv is not None else None

    def __call__(self, w, p):
        from hydro.tables.table import TableError

        lo, hi = self.range
        if np.any(w < lo) or np.any(w > hi):
            raise TableError(f"encounter frequency {w.min():.4g}-{w.max():.4g} rad/s with drift leaves the table "
                             f"{self.tables.path!r} radiation grid {lo:.4g}-{hi:.4g} rad/s")
        w0 = np.abs(p.omega_e0)
        A1 = p.A1 + (self.A(w) - self.A(w0))
        B1 = p.B1 + (self.B(w) - self.B(w0))
        Bv = p.B_visc if self.Bv is None else p.B_visc + (self.Bv(w) - self.Bv(w0))
        return A1, B1, Bv, self.Zc(w)


def table_parts(tables, fn_index, chi_index) -> DriftParts:
    """DriftParts of one heading of a table (all its frequencies)."""
    from hydro.strip.strip_theory import transverse_wave_number

    a, f, h = tables.arrays, fn_index, chi_index
    g = tables.metadata["ship"]["g"]
    nu0 = transverse_wave_number(a["omega"] ** 2 / g, math.radians(float(a["chi_deg"][h])))
    return DriftParts(omega_e0=a["omega_e0"][f, h], nu0=nu0, A1=a["A1"][f, h], B1=a["B1"][f, h],
                      B_visc=a["B_visc"][f, h], F1=a["F1"][f, h], F_tau=a["F_tau"][f, h], A_tau=a["A_tau"][f, h],
                      B_tau=a["B_tau"][f, h], xi1=a["xi1"][f, h], xi_tau=a["xi_tau"][f, h])


def _select(p: DriftParts, k) -> DriftParts:
    return DriftParts(**{name: getattr(p, name)[k] for name in DriftParts.__dataclass_fields__})


def table_response(tables, fn_index=0, chi_index=None, omega_index=None, beta0_deg=None,
                   encounter: str = "exact") -> FrequencyResponse:
    """FrequencyResponse of a table (hydro.tables.DriftTables) at its own headings and frequencies (indices, default
    all), for drift angles beta0_deg (checked against the table's drift range; None: zero drift, no drift column).
    The first-order treatment is the table's xi1 + tau xi_tau, A1 + tau A_tau ... exactly."""
    _check_encounter(encounter)
    a = tables.arrays
    chi_index = list(range(a["chi_deg"].size)) if chi_index is None else list(chi_index)
    omega_index = list(range(a["omega"].size)) if omega_index is None else list(omega_index)
    meta = tables.metadata["ship"]
    g = meta["g"]
    common = dict(lpp=meta["lpp"], g=g, rho=meta["rho"], volume=meta["volume"], encounter=encounter)
    drift = beta0_deg is not None
    betas = [0.0] if beta0_deg is None else [tables.drift(float(b)).beta0_deg for b in np.atleast_1d(beta0_deg)]
    parts = [_select(table_parts(tables, fn_index, h), omega_index) for h in chi_index]
    r = _drift_response(parts, a["omega"][omega_index], a["chi_deg"][chi_index], betas, np.asarray(a["M"]),
                        np.asarray(a["C"]), float(a["speed"][fn_index]), g, encounter,
                        _TableImpedance(tables, fn_index), common)
    if not drift:
        r = FrequencyResponse(**{**r.__dict__, "drift": False})
    return r


# ---------------------------------------------------------------------------------------------------------- rows

def rao_columns():
    cols = ["heading_deg", "lambda_over_l", "omega", "omega_e"]
    for m in RAO_ORDER:
        cols += [f"{m}_amp", f"{m}_phase_deg"]
    return cols


def _index_order(r: FrequencyResponse, order: str):
    nb, nc, no = r.omega_e.shape
    if order == "beta0":
        return [(b, h, k) for b in range(nb) for h in range(nc) for k in range(no)]
    if order == "chi":
        return [(b, h, k) for h in range(nc) for b in range(nb) for k in range(no)]
    raise ValueError(f"row order must be 'beta0' or 'chi', got {order!r}")


def rao_rows(r: FrequencyResponse, order: str = "beta0") -> np.ndarray:
    """Rows of rao_columns() (with a leading drift angle if r.drift): amplitudes |xi2|/ha, |xi3|/ha, |xi4|/(ha nu),
    |xi5|/(ha nu), |xi6|/(ha nu) and phases [deg] relative to the wave elevation at the origin, lead positive.
    order: "beta0" (drift angle outermost) or "chi" (heading outermost)."""
    L, g = r.lpp, r.g
    lam = 2 * math.pi * g / r.omega**2 / L
    rows = []
    for b, h, k in _index_order(r, order):
        nu = r.omega[k] ** 2 / g
        row = ([r.beta0_deg[b]] if r.drift else []) + [r.chi_deg[h], lam[k], r.omega[k], r.omega_e[b, h, k]]
        for m in RAO_ORDER:
            j = MODES.index(m)
            v = r.xi[b, h, k, j]
            row += [abs(v) / (nu if j >= 2 else 1.0), math.degrees(np.angle(v))]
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
    """Normalisation of A, B, F (paper section 5, with L^2 for the moments; docs/theory/drift_strip.md section 6):
    (sa, sb, sf), one entry per mode: A_ii/(rho V) (i <= 3), A_ii/(rho V L^2) (i >= 4); B over sa sqrt(2g/L);
    |F_j| per unit wave amplitude over rho g V/L (j <= 3), rho g V (j >= 4)."""
    sa = np.array([rho * V] * 2 + [rho * V * L**2] * 3)  # (sway, heave) forces; (roll, pitch, yaw) moments
    sb = sa * math.sqrt(2 * g / L)
    sf = np.array([rho * g * V / L] * 2 + [rho * g * V] * 3)
    return sa, sb, sf


def coefficient_rows(r: FrequencyResponse, order: str = "beta0", nu_l=None) -> np.ndarray:
    """Rows of coefficient_columns() (leading drift angle if r.drift): diagonal A, B and |F|, phase of F in the
    section 5 normalisation. nu_l: the nu L values of the frequencies (default omega^2 L / g)."""
    L, g = r.lpp, r.g
    sa, sb, sf = coefficient_scales(L, g, r.rho, r.volume)
    nul = r.omega**2 / g * L if nu_l is None else np.asarray(nu_l, float)
    rows = []
    for b, h, k in _index_order(r, order):
        row = ([r.beta0_deg[b]] if r.drift else []) + [r.chi_deg[h], nul[k], 2 * math.pi / nul[k], r.omega[k],
                                                       r.omega_e[b, h, k]]
        A, B, F = r.A[b, h, k], r.B[b, h, k], r.F[b, h, k]
        for j in range(5):
            row += [A[j, j] / sa[j], B[j, j] / sb[j]]
        for j in range(5):
            row += [abs(F[j]) / sf[j], math.degrees(np.angle(F[j]))]
        rows.append(row)
    return np.array(rows)
