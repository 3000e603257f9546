"""Precomputed frequency-domain tables over (Fn, chi, omega) with the drift dependence stored exactly (linear in tau).

One self-describing `.npz` file (numpy only, allow_pickle=False): coordinates, units, conventions, the ship and its
loading condition, the solver version and settings (JSON in `metadata`), and

    omega [n_omega]            wave frequency [rad/s];   lambda_over_l [n_omega]
    chi_deg [n_chi]            wave direction [deg] (0 head, 90 beam from port, 180 following)
    fn [n_fn], speed [n_fn]    Froude numbers and ship speeds U [m/s]
    beta0_deg [n_beta]         drift angles at which `xi` is evaluated (any other follows from xi1, xi_tau)
    omega_e0 [n_fn, n_chi, n_omega]   encounter frequency without drift
    A1, B1 [.., 5, 5]          zero-drift added mass, damping at omega_e0 (modes sway, heave, roll, pitch, yaw)
    A_tau, B_tau [.., 5, 5]    O(tau) hydrodynamic changes: H_hyd,tau = -omega_e0^2 A_tau + i omega_e0 B_tau
    F1, F_tau [.., 5] complex  exciting force per unit wave amplitude and its O(tau) change
    F1_fk [.., 5] complex      the Froude-Krylov part of F1 (format version 2; version-1 tables have none); the
                               diffraction part is F1 - F1_fk, and F_tau is all diffraction (the undisturbed wave's
                               pressure does not change with drift at fixed omega_e0, docs/theory/drift_strip.md)
    xi1, xi_tau [.., 5]        motions per unit wave amplitude; xi = xi1 + tau xi_tau, tau = V0 omega_e0/g,
                               V0 = -U beta0 (eq. 3)
    xi [n_fn, n_beta, n_chi, n_omega, 5]  evaluated at beta0_deg (for convenience)
    M, C [5, 5]; B_visc [n_fn, n_chi, n_omega, 5, 5] (viscous roll damping used)
    radiation grid for the time-domain model: omega_grid [n_grid], A_grid, B_grid [n_fn, n_grid, 5, 5],
    A_inf [n_fn, 5, 5], Z_current_grid [n_fn, n_grid, 5, 5] complex (dZ/dV0 at fixed frequency: the current part)
    B_visc_grid [n_fn, n_grid, 5, 5] (optional; tables written before it have none): viscous damping on omega_grid,
    for the drift's exact encounter-frequency shift (hydro.strip.response)

The O(tau) motion equation is Z1 xi_tau = F_tau - (H_hyd,tau - 2 g nu0 M) xi1 (docs/theory/drift_strip.md).
"""

from __future__ import annotations

import json
import math
import os
import sys
from dataclasses import dataclass

import numpy as np

from hydro import __version__, limits
from hydro.drift import Drift, DriftRangeError, table_drift_range_deg
from hydro.tables.validate import TableError, check_tables, parse_table, read_table_file  # noqa: F401

FORMAT = "hydro-drift-tables"
FORMAT_VERSION = 2
#: the format versions this hydro reads: 1 (no F1_fk) and 2 (F1_fk required); it writes FORMAT_VERSION
READABLE_FORMAT_VERSIONS = (1, 2)

_REQUIRED = {
    "omega": 1, "lambda_over_l": 1, "chi_deg": 1, "fn": 1, "speed": 1, "beta0_deg": 1,
    "omega_e0": 3, "A1": 5, "B1": 5, "A_tau": 5, "B_tau": 5, "F1": 4, "F_tau": 4, "xi1": 4, "xi_tau": 4,
    "xi": 5, "M": 2, "C": 2, "B_visc": 5, "omega_grid": 1, "A_grid": 4, "B_grid": 4, "A_inf": 3,
    "Z_current_grid": 4,
}





class TableDriftError(TableError, DriftRangeError):
    """A drift angle outside the table's drift range (or not a finite number)."""


def _progress(done, total, what, stream="stderr"):
    if stream is None:
        return
    if stream == "stderr":  # resolved at call time (sys.stderr may be replaced, e.g. by a test runner)
        stream = sys.stderr
    n = 30
    k = int(n * done / max(total, 1))
    stream.write(f"\r{what} [{'#' * k}{'.' * (n - k)}] {done}/{total}")
    if done >= total:
        stream.write("\n")
    stream.flush()


def build_tables(ship, fns, omega, chi_deg, beta0_deg=(5.0, 0.0, -5.0, -10.0), roll_damping="ikeda",
                 workers=None, progress="stderr", omega_grid_n: int = 96):
    """Compute the tables for a ship (hydro.ship.Ship). Returns a dict of arrays (see the module docstring)."""
    from hydro.strip.response import first_order_coefficients
    from hydro.strip.seakeeping import Seakeeping
    from hydro.strip.strip_theory import StripModel, transverse_wave_number

    fns = np.atleast_1d(np.asarray(fns, float))
    omega = np.atleast_1d(np.asarray(omega, float))
    chi_deg = np.atleast_1d(np.asarray(chi_deg, float))
    beta0_deg = np.atleast_1d(np.asarray(beta0_deg, float))
    for name, arr in (("fn", fns), ("omega", omega), ("chi_deg", chi_deg), ("beta0_deg", beta0_deg)):
        if arr.size == 0 or not np.all(np.isfinite(arr)):
            raise ValueError(f"tables: {name} must be a non-empty list of finite numbers")
    if np.any(omega <= 0):
        raise ValueError("tables: wave frequencies must be > 0")
    limits.check_table_build(fns.size, chi_deg.size, omega.size, beta0_deg.size, omega_grid_n)
    g = ship.g
    fn_max = float(np.max(np.abs(fns)))
    nu_max = omega.max() ** 2 / g
    w_max = omega.max() + nu_max * fn_max * math.sqrt(g * ship.lpp)
    grid = np.geomspace(0.05, max(3.0, 1.1 * w_max), omega_grid_n)
    nf, nc, no = fns.size, chi_deg.size, omega.size
    out = {k: None for k in _REQUIRED}
    shape = (nf, nc, no)
    omega_e0 = np.zeros(shape)
    A1 = np.zeros(shape + (5, 5)); B1 = np.zeros_like(A1); A_tau = np.zeros_like(A1); B_tau = np.zeros_like(A1)
    Bv = np.zeros_like(A1)
    F1 = np.zeros(shape + (5,), complex); F_tau = np.zeros_like(F1); xi1 = np.zeros_like(F1); xi_tau = np.zeros_like(F1)
    F1_fk = np.zeros_like(F1)
    A_grid = np.zeros((nf, grid.size, 5, 5)); B_grid = np.zeros_like(A_grid)
    Z_cur = np.zeros((nf, grid.size, 5, 5), complex)
    Bv_grid = np.zeros((nf, grid.size, 5, 5))
    A_inf = np.zeros((nf, 5, 5))
    # one section database (radiation + O(tau) radiation) on the wide grid serves all speeds
    W, CH = np.meshgrid(omega, np.radians(chi_deg))
    # the scattering problems of every speed are solved in the same 2D pass as the radiation (hydro.strip.kernels)
    from hydro.strip.drift_strip import lagrange_stencil
    from hydro.strip.kernels import table_scattering_waves

    waves = table_scattering_waves(grid, [float(fn) * math.sqrt(g * ship.lpp) for fn in fns], W.ravel(), CH.ravel(),
                                   g, lagrange_stencil)
    _progress(0, 1, "2D sections (radiation, scattering, drift)", progress)
    sk0 = Seakeeping(ship, float(fns[0]), omegas=grid, roll_damping=roll_damping, workers=workers, drift=True,
                     scattering_waves=waves)
    db = sk0.database
    _progress(1, 1, "2D sections (radiation, scattering, drift)", progress)
    for f, fn in enumerate(fns):
        sk = sk0 if f == 0 else Seakeeping(ship, float(fn), roll_damping=roll_damping, workers=workers, drift=True,
                                           database=db)
        dm = sk.drift_model()
        _progress(0, 1, f"Fn {fn:g}: scattering + motions", progress)
        r = dm.motions(W.ravel(), CH.ravel())
        _progress(1, 1, f"Fn {fn:g}: scattering + motions", progress)
        nu0 = transverse_wave_number(r.omega**2 / g, r.chi)
        omega_e0[f] = r.omega_e0.reshape(nc, no)
        A1[f] = r.A1.reshape(nc, no, 5, 5)
        B1[f] = r.B1.reshape(nc, no, 5, 5)   # hydrodynamic damping; the viscous part separately
        Bv[f] = r.B_visc.reshape(nc, no, 5, 5)
        At, Bt = first_order_coefficients(r.H_tau, nu0, r.omega_e0, dm.M, g)
        A_tau[f] = At.reshape(nc, no, 5, 5)
        B_tau[f] = Bt.reshape(nc, no, 5, 5)
        F1[f] = r.F1.reshape(nc, no, 5)
        F1_fk[f] = r.F1_fk.reshape(nc, no, 5)
        F_tau[f] = r.F_tau.reshape(nc, no, 5)
        xi1[f] = r.xi1.reshape(nc, no, 5)
        xi_tau[f] = r.xi_tau.reshape(nc, no, 5)
        Ag, Bg = StripModel(db, sk.U).radiation(grid)
        A_grid[f], B_grid[f] = Ag, Bg
        A_inf[f] = _infinite_frequency_added_mass(db, sk.U)
        Z_cur[f] = _current_impedance(dm, grid)
        Bv_grid[f] = sk.viscous_roll_damping(grid)
        M, C = dm.M, dm.C
    speeds = fns * math.sqrt(g * ship.lpp)
    tau_per_beta = np.stack([np.stack([Drift(b).tau(omega_e0[f], speeds[f], g) for b in beta0_deg])
                             for f in range(nf)])  # (nf, nb, nc, no)
    xi = xi1[:, None] + tau_per_beta[..., None] * xi_tau[:, None]
    meta = _metadata(ship, sk0, roll_damping, grid)
    out = dict(omega=omega, lambda_over_l=2 * math.pi * g / omega**2 / ship.lpp, chi_deg=chi_deg, fn=fns,
               speed=speeds, beta0_deg=beta0_deg, omega_e0=omega_e0, A1=A1, B1=B1,
               A_tau=A_tau, B_tau=B_tau, F1=F1, F1_fk=F1_fk, F_tau=F_tau, xi1=xi1, xi_tau=xi_tau, xi=xi, M=M, C=C,
               B_visc=Bv,
               omega_grid=grid, A_grid=A_grid, B_grid=B_grid, A_inf=A_inf, Z_current_grid=Z_cur, B_visc_grid=Bv_grid,
               metadata=np.array(json.dumps(meta, sort_keys=True)))
    return out


def _infinite_frequency_added_mass(db, U):
    """A(inf) of the strip theory: the sectional a(inf) integrated with the zero-speed pattern (the speed terms of
    A vanish like 1/omega^2)."""
    from hydro.strip.strip_theory import _FORCE_MAP, section_displacement_map

    x, wts = db.sections.x, db.sections.weights
    aT = np.einsum("sik,skj->sij", db.added_mass_inf, section_displacement_map(x))
    A = np.zeros((5, 5))
    for J, (i, l0, l1) in enumerate(_FORCE_MAP):
        A[J] = np.einsum("s,s,sj->j", wts, l0 + l1 * x, aT[:, i, :])
    return A


def _current_impedance(dm, grid):
    """dZ/dV0 at fixed frequency on the grid (the lateral-current part of the O(tau) impedance, no frequency shift)."""
    return dm.current_impedance(grid)


def _metadata(ship, sk, roll_damping, grid):
    hs = ship.hydrostatics
    return {
        "format": FORMAT, "format_version": FORMAT_VERSION, "hydro_version": __version__,
        "conventions": {
            "axes": "x forward, y starboard, z down; origin on the waterline at the LCB (the paper's o)",
            "modes": ["sway", "heave", "roll", "pitch", "yaw"],
            "rotations": "roll about +x (starboard down), pitch about +y (bow up), yaw about +z (bow to starboard)",
            "time": "complex amplitudes, physical value Re[x exp(i omega_e t)]",
            "waves": "unit amplitude, zeta = exp(i(omega_e t + nu x cos chi - nu y sin chi)); chi = 0 head, 90 from port",
            "drift": "V0 = -U beta0 (eq. 3), tau = V0 omega_e0/g, xi = xi1 + tau xi_tau; beta0 < 0 drifts to starboard",
            "units": "SI; angles of chi_deg and beta0_deg in degrees, rotations in rad per metre of wave amplitude",
            "phase_reference": "wave elevation at the origin",
        },
        "ship": {"name": ship.name, "lpp": ship.lpp, "beam": ship.beam, "draft": ship.draft, "mass": ship.mass,
                 "xg": ship.xg, "kg": ship.kg, "gm": ship.gm, "kxx_used": sk.body.kxx, "kyy": ship.kyy,
                 "kzz": ship.kzz, "rho": ship.rho, "g": ship.g, "volume": hs.volume, "lcb": hs.lcb, "kb": hs.kb,
                 "origin_from_midship": sk.origin, "manoeuvring": ship.manoeuvring},
        "settings": {"roll_damping": roll_damping, "roll_amplitude_rad": sk.roll_amplitude,
                     "panels": list(map(int, sk.database.panel_counts)), "section_grid_n": int(grid.size),
                     "section_grid_range": [float(grid[0]), float(grid[-1])], "irregular_frequencies": "extended BC",
                     "strip_theory": "STF/NSM without end terms", "drift": "first order in tau",
                     "drift_panel_extrapolation": ("Richardson from n and n/1.5 panels (O(tau) parts)"
                                                   if sk.database.drift_extrapolation else "none")},
    }


def save_tables(tables: dict, path: str) -> None:
    """Write atomically (temporary file + rename): a failure never leaves a corrupt file."""
    _validate(tables, path)
    tmp = f"{path}.tmp{os.getpid()}.npz"
    try:
        np.savez(tmp, **tables)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _validate(d: dict, path: str) -> dict:
    """The schema check of hydro.tables.validate (also run before a table is written)."""
    return check_tables(d, path)


@dataclass
class DriftTables:
    """A loaded, validated table file."""

    arrays: dict
    metadata: dict
    path: str

    def __getattr__(self, name):
        arrays = self.__dict__.get("arrays", {})
        if name in arrays:
            return arrays[name]
        raise AttributeError(name)

    @property
    def drift_range_deg(self) -> tuple[float, float]:
        """(lo, hi) [deg]: the drift angles this table serves (hydro.drift.table_drift_range_deg: its largest |beta0|
        mirrored, 5 .. 20 deg). One rule for every reader of a table (hydro rao/coefficients --tables, the
        time-domain model)."""
        return table_drift_range_deg(self.arrays["beta0_deg"])

    def drift(self, beta0_deg) -> Drift:
        """A checked Drift within drift_range_deg; TableDriftError (a TableError and a DriftRangeError) otherwise."""
        try:
            return Drift.checked(beta0_deg, self.drift_range_deg, source=f"the drift range of the table {self.path!r}")
        except DriftRangeError as exc:
            raise TableDriftError(str(exc)) from None

    def tau(self, beta0_deg, fn_index: int = 0):
        """tau = V0 omega_e0 / g for a drift angle (deg): (n_chi, n_omega)."""
        return Drift(beta0_deg).tau(self.arrays["omega_e0"][fn_index], self.arrays["speed"][fn_index],
                                    self.metadata["ship"]["g"])

    def check_beta(self, beta0_deg):
        self.drift(beta0_deg)

    @property
    def has_excitation_parts(self) -> bool:
        """Whether the table carries the Froude-Krylov part F1_fk of F1 (format version 2 and later)."""
        return "F1_fk" in self.arrays

    def excitation_parts(self, beta0_deg: float, fn_index: int = 0):
        """(F_FK, F_D) at a drift angle, each (n_chi, n_omega, 5): the Froude-Krylov part F1_fk, which does not
        change with drift, and the diffraction part F1 - F1_fk + tau F_tau (their sum is `coefficients`' F).
        TableError for a table without F1_fk (format version 1)."""
        if not self.has_excitation_parts:
            raise TableError(f"table file {self.path!r} (format version {self.metadata.get('format_version')!r}) "
                             "stores only the total exciting force F1, not its Froude-Krylov part F1_fk: rebuild it "
                             "with hydro tables for the split")
        self.check_beta(beta0_deg)
        t = self.tau(beta0_deg, fn_index)[..., None]
        a = self.arrays
        fk = a["F1_fk"][fn_index]
        return fk, a["F1"][fn_index] - fk + t * a["F_tau"][fn_index]

    def motions(self, beta0_deg: float, fn_index: int = 0) -> np.ndarray:
        """xi = xi1 + tau xi_tau at any drift angle, (n_chi, n_omega, 5) complex."""
        self.check_beta(beta0_deg)
        t = self.tau(beta0_deg, fn_index)
        return self.arrays["xi1"][fn_index] + t[..., None] * self.arrays["xi_tau"][fn_index]

    def coefficients(self, beta0_deg: float, fn_index: int = 0):
        """(A, B, F) at a drift angle: A1 + tau A_tau, B1 + tau B_tau, F1 + tau F_tau."""
        self.check_beta(beta0_deg)
        t = self.tau(beta0_deg, fn_index)[..., None, None]
        a = self.arrays
        return (a["A1"][fn_index] + t * a["A_tau"][fn_index], a["B1"][fn_index] + t * a["B_tau"][fn_index],
                a["F1"][fn_index] + t[..., 0] * a["F_tau"][fn_index])


def load_tables(path: str, data: bytes | None = None) -> DriftTables:
    """Read and validate a table file (hydro.tables.validate: a regular file of bounded size, member sizes and
    dtypes checked before loading, then the schema and physical sanity); raises TableError naming the file, the
    member and the rule. data: the file's bytes when the caller has read them already (read_table_file)."""
    blob = read_table_file(path) if data is None else data
    d, meta = parse_table(blob, os.fspath(path))
    return DriftTables(arrays=d, metadata=meta, path=os.fspath(path))

