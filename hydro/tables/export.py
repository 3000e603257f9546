"""Exports of a table file (hydro.tables) in the formats other tools read: NetCDF in Capytaine's xarray layout, the
WEC-Sim BEMIO HDF5 layout and WAMIT's `.1`/`.3` numeric output files. Conventions, names and normalisations:
docs/formats.md.

The project's frame is x forward, y starboard, z down, with complex amplitudes Re[X e^{+i omega t}] and the wave
direction chi (0 head seas, 90 from port). All three formats use x forward, y to port, z up (the project's frame
turned by pi about x), so translations and rotations along y and z change sign (`AXIS_SIGN`), and their wave
direction beta is the direction the waves travel to, measured from +x towards +y: beta = chi + 180 deg.
Capytaine's phasors are Re[X e^{-i omega t}] (the complex conjugate); WAMIT and BEMIO use e^{+i omega t} like the
project.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from datetime import datetime, timezone

import numpy as np

from hydro import __version__
from hydro.tables.table import DriftTables, TableError

FORMATS = ("netcdf", "bemio", "wamit")

DOF_NAMES = ("Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw")
"""The six rigid-body DOFs, in Capytaine's names and WAMIT's order (I = 1..6)."""

AXIS_SIGN = np.array([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])
"""Sign of each DOF from the project's axes (x fwd, y stbd, z down) to x fwd, y port, z up (rotation by pi about x:
translations and rotations about y and z flip)."""

WAMIT_LENGTH_EXPONENT_1 = np.array([[3 if i < 3 and j < 3 else 5 if i >= 3 and j >= 3 else 4 for j in range(6)]
                                    for i in range(6)])
"""k of WAMIT's .1 normalisation A/(rho L^k), B/(rho omega L^k): 3 translation-translation, 4 mixed, 5 rotation."""

WAMIT_LENGTH_EXPONENT_3 = np.array([2, 2, 2, 3, 3, 3])
"""m of WAMIT's .3 normalisation F/(rho g A L^m): 2 for forces, 3 for moments."""


class ExportError(ValueError):
    """An export that cannot be written as asked; the message names the input."""


def wave_direction_from_chi(chi_deg):
    """beta [rad] in (-pi, pi] (direction of travel from +x towards +y, y to port) of the project's chi [deg]."""
    b = np.radians(np.asarray(chi_deg, float) + 180.0)
    return np.pi - np.mod(np.pi - b, 2 * np.pi)


def _embed_matrix(x5):
    """(..., 5, 5) in the project's modes (sway, heave, roll, pitch, yaw) -> (..., 6, 6) rigid-body DOFs in the z-up
    frame (surge zero)."""
    out = np.zeros(x5.shape[:-2] + (6, 6), dtype=x5.dtype)
    out[..., 1:, 1:] = x5
    return out * (AXIS_SIGN[:, None] * AXIS_SIGN[None, :])


def _embed_vector(x5):
    """(..., 5) in the project's modes -> (..., 6) rigid-body DOFs in the z-up frame (surge zero)."""
    out = np.zeros(x5.shape[:-1] + (6,), dtype=x5.dtype)
    out[..., 1:] = x5
    return out * AXIS_SIGN


@dataclass
class ExportData:
    """The table at one Froude number and one drift angle in the exported frame (x fwd, y port, z up; 6 DOFs;
    complex amplitudes e^{+i omega t}, as WAMIT and BEMIO; the NetCDF writer conjugates). Heading-indexed arrays are
    in the table's chi order."""

    omega: np.ndarray          # wave frequency [rad/s] (n_omega)
    chi_deg: np.ndarray        # project wave direction [deg] (n_chi)
    beta: np.ndarray           # exported wave direction [rad] (n_chi)
    omega_e0: np.ndarray       # zero-drift encounter frequency (n_chi, n_omega)
    tau: np.ndarray            # tau = V0 omega_e0 / g at the drift angle (n_chi, n_omega)
    A: np.ndarray; B: np.ndarray; A_tau: np.ndarray; B_tau: np.ndarray; B_visc: np.ndarray  # (n_chi, n_omega, 6, 6)
    F: np.ndarray; F_tau: np.ndarray; xi: np.ndarray; xi_tau: np.ndarray                    # (n_chi, n_omega, 6)
    F_fk: np.ndarray | None    # Froude-Krylov part of F (None: the table stores only the total), (n_chi, n_omega, 6)
    F_d: np.ndarray | None     # diffraction (scattering) part F - F_fk at the drift angle, (n_chi, n_omega, 6)
    M: np.ndarray; C: np.ndarray; A_inf: np.ndarray                                          # (6, 6)
    omega_grid: np.ndarray                                                                   # radiation grid
    speed: float; fn: float; drift_deg: float; rho: float; g: float; lpp: float
    metadata: dict
    source: str


def export_data(tables: DriftTables, *, drift_deg: float = 0.0, fn_index: int = 0) -> ExportData:
    """Coefficients of a table at one Froude number (index) and drift angle beta0 [deg], in the exported frame.

    X(beta0) = X1 + tau X_tau for A, B, F and the motions, tau = -U beta0 omega_e0 / g (hydro.tables); F splits into
    the Froude-Krylov part F1_fk (no drift term) and the diffraction part F1 - F1_fk + tau F_tau where the table
    carries F1_fk (format version 2; F_fk = F_d = None otherwise); the rigid-body
    surge row and column of the inertia matrix are the ship's mass and m z_G coupling (from the table's own sway-roll
    entry), the surge hydrodynamics are not computed (zero)."""
    a = tables.arrays
    nf = a["fn"].size
    if isinstance(fn_index, bool) or not isinstance(fn_index, (int, np.integer)) or not 0 <= fn_index < nf:
        raise ExportError(f"fn_index {fn_index!r} is outside the table's {nf} Froude number(s) "
                          f"(Fn = {[float(v) for v in a['fn']]})")
    try:
        drift_deg = float(drift_deg)
    except (TypeError, ValueError):
        raise ExportError(f"drift angle {drift_deg!r} is not a number") from None
    tables.check_beta(drift_deg)  # TableError (a ValueError) naming the angle
    f = int(fn_index)
    ship = tables.metadata["ship"]
    tau = tables.tau(drift_deg, f)
    A, B, F = tables.coefficients(drift_deg, f)
    xi = tables.motions(drift_deg, f)
    F_fk = F_d = None
    if tables.has_excitation_parts:
        fk, fd = tables.excitation_parts(drift_deg, f)
        F_fk, F_d = _embed_vector(fk), _embed_vector(fd)
    M5 = np.asarray(a["M"], float)
    M = _embed_matrix(M5)
    m = M5[0, 0]
    mzg = -M5[0, 2]  # sway-roll entry of the rigid-body matrix is -m z_G (z down)
    # surge: F1 = m (x1'' + z_G x5''), pitch moment m z_G x1''; in the z-up frame z_G flips and so does pitch
    M[0, 0] = m
    M[0, 4] = M[4, 0] = AXIS_SIGN[4] * mzg
    # surge-yaw (-m y_G) is zero: G on the centre plane, as the table's own matrix has it
    return ExportData(
        omega=np.asarray(a["omega"], float), chi_deg=np.asarray(a["chi_deg"], float),
        beta=wave_direction_from_chi(a["chi_deg"]), omega_e0=np.asarray(a["omega_e0"][f], float), tau=tau,
        A=_embed_matrix(A), B=_embed_matrix(B), A_tau=_embed_matrix(a["A_tau"][f]), B_tau=_embed_matrix(a["B_tau"][f]),
        B_visc=_embed_matrix(a["B_visc"][f]), F=_embed_vector(F), F_tau=_embed_vector(a["F_tau"][f]),
        xi=_embed_vector(xi), xi_tau=_embed_vector(a["xi_tau"][f]), F_fk=F_fk, F_d=F_d, M=M,
        C=_embed_matrix(np.asarray(a["C"], float)),
        A_inf=_embed_matrix(a["A_inf"][f]), omega_grid=np.asarray(a["omega_grid"], float), speed=float(a["speed"][f]),
        fn=float(a["fn"][f]), drift_deg=drift_deg,
        rho=float(ship["rho"]), g=float(ship["g"]), lpp=float(ship["lpp"]), metadata=tables.metadata,
        source=str(tables.path))


#: what the exports say where the table has no Froude-Krylov part (format version 1)
SPLIT_UNAVAILABLE = ("not written: the table (format version 1) stores only the total exciting force; rebuild it "
                     "with hydro tables (format version 2) for the Froude-Krylov and diffraction parts")


def split_note(d: ExportData) -> str:
    """The exports' statement about the Froude-Krylov / diffraction split of the exciting force."""
    if d.F_fk is None:
        return SPLIT_UNAVAILABLE
    return ("Froude-Krylov part (undisturbed-wave pressure at the wave frequency, no drift term) + diffraction part "
            "(F1 - F1_fk + tau F_tau of the table) = the total exciting force")


def _conventions(d: ExportData) -> dict:
    return {
        "source": f"hydro-drift {__version__} (strip method for a laterally drifting ship in waves, Yasukawa, Adnan "
                  f"& Nishi); table {os.path.basename(d.source)}",
        "ship": str(d.metadata["ship"].get("name", "")),
        "axes": "x forward, y to port, z up; origin on the calm waterline above the centre of buoyancy "
                f"({d.metadata['ship'].get('origin_from_midship', 0.0):g} m from midship, + forward); the table's "
                "axes (y starboard, z down) turned by pi about x",
        "dofs": "Surge, Sway, Heave along x, y, z; Roll, Pitch, Yaw about x, y, z (right-handed), about the origin",
        "wave_direction": "beta = direction of travel, from +x towards +y (0: following seas, pi: head seas, "
                          "-pi/2: waves from port travelling to starboard); beta = chi + 180 deg of the table",
        "surge": "surge hydrodynamics are not computed by the strip theory: surge rows and columns of added mass, "
                 "damping, stiffness and the surge exciting force are zero; the inertia matrix has the ship's mass",
        "froude_number": d.fn, "forward_speed_m_s": d.speed, "drift_angle_deg": d.drift_deg,
        "drift": "V0 = -U beta0 (lateral velocity to starboard, the paper's sign), tau = V0 omega_e0/g; the "
                 "coefficients are X1 + tau X_tau, the paper's first-order drift expansion",
        "water_depth": "infinite",
        "excitation_force_parts": split_note(d),
    }


def _atomic(path: str, write) -> None:
    """write(tmp_path) then rename onto path: a failure never leaves a partial file."""
    directory = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(directory):
        raise ExportError(f"output {path!r}: directory {directory!r} does not exist")
    if os.path.isdir(path):
        raise ExportError(f"output {path!r} is a directory")
    tmp = os.path.join(directory, f".{os.path.basename(path)}.tmp{os.getpid()}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


# ----------------------------------------------------------------------------------------------------- NetCDF


def to_dataset(d: ExportData):
    """xarray Dataset in Capytaine's layout (complex values kept complex; `to_netcdf` separates them)."""
    import xarray as xr

    order = np.argsort(d.beta, kind="stable")  # Capytaine's datasets are sorted by their coordinates
    beta = d.beta[order]
    dofs = list(DOF_NAMES)
    conj = np.conj  # e^{+i omega t} -> Capytaine's e^{-i omega t}
    zero_speed = d.speed == 0.0
    rad_dims = ("omega", "influenced_dof", "radiating_dof") if zero_speed else \
        ("wave_direction", "omega", "influenced_dof", "radiating_dof")

    def rad(x):  # (n_chi, n_omega, 6, 6) -> Capytaine's radiation layout
        x = x[order]
        return x[0] if zero_speed else x

    def exc(x):  # (n_chi, n_omega, 6) -> (omega, wave_direction, dof)
        return np.swapaxes(x[order], 0, 1)

    k = d.omega**2 / d.g
    coords = {
        "omega": ("omega", d.omega, {"long_name": "Angular frequency", "units": "rad/s"}),
        "period": ("omega", 2 * np.pi / d.omega, {"long_name": "Period", "units": "s"}),
        "wavenumber": ("omega", k, {"long_name": "Angular wavenumber", "units": "rad/m"}),
        "wavelength": ("omega", 2 * np.pi / k, {"long_name": "Wave length", "units": "m"}),
        "wave_direction": ("wave_direction", beta, {"long_name": "Wave direction", "units": "rad"}),
        "chi_deg": ("wave_direction", d.chi_deg[order],
                    {"long_name": "Wave direction of the table (0 head seas, 90 from port)", "units": "deg"}),
        "influenced_dof": ("influenced_dof", dofs, {"long_name": "Influenced DOF"}),
        "radiating_dof": ("radiating_dof", dofs, {"long_name": "Radiating DOF"}),
        "encounter_omega": (("wave_direction", "omega"), d.omega_e0[order],
                            {"long_name": "Encounter angular frequency (zero drift)", "units": "rad/s"}),
        "tau": (("wave_direction", "omega"), d.tau[order],
                {"long_name": "Drift parameter tau = V0 omega_e0 / g at drift_angle", "units": "1"}),
        "forward_speed": ((), d.speed, {"long_name": "Forward speed", "units": "m/s"}),
        "froude_number": ((), d.fn, {"long_name": "Froude number U/sqrt(g Lpp)", "units": "1"}),
        "drift_angle": ((), d.drift_deg, {"long_name": "Drift angle beta0 (V0 = -U beta0)", "units": "deg"}),
        "rho": ((), d.rho, {"long_name": "Water density", "units": "kg/m^3"}),
        "g": ((), d.g, {"long_name": "Gravitational acceleration", "units": "m/s^2"}),
        "water_depth": ((), np.inf, {"long_name": "Water depth", "units": "m"}),
        "rotation_center": (("space_coordinate",), np.zeros(3), {"long_name": "Rotation centre", "units": "m"}),
        "space_coordinate": ("space_coordinate", ["x", "y", "z"]),
    }
    tau_note = "first-order drift part: value at drift angle b = value at zero drift + tau(b) * this"
    data = {
        "added_mass": (rad_dims, rad(d.A), {"long_name": "Added mass", "units": "kg, kg m, kg m^2"}),
        "radiation_damping": (rad_dims, rad(d.B), {"long_name": "Radiation damping",
                                                   "units": "kg/s, kg m/s, kg m^2/s"}),
        "excitation_force": (("omega", "wave_direction", "influenced_dof"), conj(exc(d.F)),
                             {"long_name": "Excitation force per unit wave amplitude", "units": "N/m, N"}),
        "rao": (("omega", "wave_direction", "radiating_dof"), conj(exc(d.xi)),
                {"long_name": "Motion per unit wave amplitude", "units": "m/m, rad/m"}),
        "added_mass_tau": (rad_dims, rad(d.A_tau), {"long_name": "Added mass, O(tau) part", "note": tau_note}),
        "radiation_damping_tau": (rad_dims, rad(d.B_tau), {"long_name": "Radiation damping, O(tau) part",
                                                           "note": tau_note}),
        "excitation_force_tau": (("omega", "wave_direction", "influenced_dof"), conj(exc(d.F_tau)),
                                 {"long_name": "Excitation force, O(tau) part", "note": tau_note}),
        "rao_tau": (("omega", "wave_direction", "radiating_dof"), conj(exc(d.xi_tau)),
                    {"long_name": "Motion, O(tau) part", "note": tau_note}),
        "viscous_damping": (rad_dims, rad(d.B_visc), {"long_name": "Viscous roll damping used for the motions",
                                                      "units": "kg m^2/s"}),
        "added_mass_infinite_frequency": (("influenced_dof", "radiating_dof"), d.A_inf,
                                          {"long_name": "Infinite-frequency added mass (strip theory)"}),
        "inertia_matrix": (("influenced_dof", "radiating_dof"), d.M, {"long_name": "Rigid-body inertia matrix"}),
        "hydrostatic_stiffness": (("influenced_dof", "radiating_dof"), d.C,
                                  {"long_name": "Hydrostatic and gravitational stiffness"}),
    }
    if d.F_fk is not None:  # Capytaine's names: excitation_force = Froude_Krylov_force + diffraction_force
        data["Froude_Krylov_force"] = (("omega", "wave_direction", "influenced_dof"), conj(exc(d.F_fk)),
                                       {"long_name": "Froude Krylov force per unit wave amplitude", "units": "N/m, N",
                                        "note": "no drift term: the undisturbed wave does not change with drift"})
        data["diffraction_force"] = (("omega", "wave_direction", "influenced_dof"), conj(exc(d.F_d)),
                                     {"long_name": "Diffraction force per unit wave amplitude", "units": "N/m, N",
                                      "note": "excitation_force - Froude_Krylov_force, at drift_angle"})
    if zero_speed:  # at zero speed Capytaine's radiation results carry no wave direction; the table's are all equal
        for name in ("added_mass_tau", "radiation_damping_tau"):
            data.pop(name)  # tau = 0 at zero speed: nothing to carry
    ds = xr.Dataset({k: xr.Variable(*v) for k, v in data.items()},
                    coords={k: xr.Variable(*v) for k, v in coords.items()})
    attrs = _conventions(d)
    attrs.update(time_convention="complex amplitudes X with x(t) = Re[X exp(-i omega t)] (Capytaine's)",
                 phase_reference="incident wave elevation at the origin",
                 creation_of_dataset=datetime.now(timezone.utc).isoformat(timespec="seconds"),
                 table_metadata=json.dumps(d.metadata, sort_keys=True))
    ds.attrs.update({k: (json.dumps(v) if isinstance(v, (dict, list)) else v) for k, v in attrs.items()})
    return ds


def separate_complex_values(ds):
    """Complex variables of shape (...) -> real (2, ...) along a leading 'complex' dimension ['re', 'im'] (the
    layout of Capytaine's NetCDF files)."""
    import xarray as xr

    ds = ds.copy()
    for name in list(ds.data_vars):
        da = ds[name]
        if np.iscomplexobj(da.values):
            ds[name] = xr.DataArray(np.stack([da.values.real, da.values.imag]), dims=("complex",) + da.dims,
                                    attrs=da.attrs)
            ds.coords["complex"] = ["re", "im"]
    return ds


def to_netcdf(tables: DriftTables, path: str, *, drift_deg: float = 0.0, fn_index: int = 0) -> None:
    """NetCDF-4 file (h5netcdf engine) in Capytaine's xarray convention (with Froude_Krylov_force and
    diffraction_force where the table carries F1_fk)."""
    d = export_data(tables, drift_deg=drift_deg, fn_index=fn_index)
    ds = separate_complex_values(to_dataset(d))
    _atomic(path, lambda tmp: ds.to_netcdf(tmp, engine="h5netcdf"))


# ------------------------------------------------------------------------------------------------------ BEMIO


def _zero_speed_radiation(d: ExportData, fmt: str):
    """A, B (n_omega, 6, 6) as functions of the frequency of oscillation = the wave frequency: the zero-speed formats
    have one radiation matrix per frequency for all headings. At zero speed every heading has omega_e0 = omega; at
    speed only beam seas have, and the table's beam-sea coefficients are used."""
    if d.speed != 0.0 and d.drift_deg != 0.0:
        raise ExportError(f"--drift {d.drift_deg:g}: the {fmt} layout has one radiation matrix per frequency for all "
                          "headings, but with drift the coefficients depend on the heading (encounter-frequency "
                          "shift); export the drift with --format netcdf")
    err = np.max(np.abs(d.omega_e0 - d.omega[None, :]) / d.omega[None, :], axis=1)
    c = int(np.argmin(err))
    if err[c] > 1e-12:
        raise ExportError(f"the {fmt} layout needs the radiation coefficients at the wave frequencies; at Fn "
                          f"{d.fn:g} only a beam-sea heading (chi = 90 deg) of the table has them, and the table has "
                          f"none (headings {[float(v) for v in d.chi_deg]})")
    return d.A[c], d.B[c]


def radiation_memory(tables: DriftTables, fn_index: int = 0, dt: float = 0.1, t_min: float = 60.0):
    """The radiation memory of the table's wide radiation grid by the project's method (hydro.timedomain.memory, the
    time-domain model's): A_inf, B_inf fitted by Ogilvie's relation and the retardation function
    K(t) = (2/pi) int (B - B_inf) cos(w t) dw on t = 0, dt, ... up to max(t_min, the data's truncation time).
    Ogilvie's relation at speed has one more term: A(w) = A_inf + D/w^2 - (1/w) int K sin(w t) dt.
    Returns (t, K (n_t, 5, 5), A_inf, B_inf, D (5, 5)) in the table's modes and frame."""
    from hydro.timedomain import memory as rm

    a = tables.arrays
    w, A, B = a["omega_grid"], a["A_grid"][fn_index], a["B_grid"][fn_index]
    est = rm.estimate_infinite_frequency(w, A, B, A_inf_hint=a["A_inf"][fn_index])
    t_max = rm.truncation_time(w, B, est.B_inf)
    t = np.arange(0.0, max(t_min, t_max) + 0.5 * dt, dt)
    K = rm.retardation_functions(w, B, est.B_inf, t, t_max=t_max)
    return t, K, est.A_inf, est.B_inf, est.D


def to_bemio_h5(tables: DriftTables, path: str, *, drift_deg: float = 0.0, fn_index: int = 0) -> None:
    """HDF5 file in the layout of WEC-Sim's writeBEMIOH5.m (read by readBEMIOH5.m): one body, 6 DOFs,
    coefficients normalised (A/rho, B/(rho omega), F/(rho g), C/(rho g), K/rho), arrays in MATLAB's dimension order
    as stored by MATLAB (an array of MATLAB size (a, b) is an HDF5 dataset of shape (b, a)). The infinite-frequency
    added mass and the radiation impulse response are those of the project's memory model (`radiation_memory`),
    so that WEC-Sim's convolution integral is consistent with them; the speed terms WEC-Sim has no place for are
    stored in extra datasets: B_inf as radiation_damping/inf_freq, D as added_mass/speed_term. The exciting force's
    Froude-Krylov and scattering parts go to excitation/froude-krylov and excitation/scattering (writeBEMIOH5.m's
    groups, normalised like the total) where the table carries F1_fk."""
    import h5py

    d = export_data(tables, drift_deg=drift_deg, fn_index=fn_index)
    A, B = _zero_speed_radiation(d, "BEMIO")
    ship = d.metadata["ship"]
    if "kb" not in ship:
        raise ExportError(f"table {d.source!r} does not record KB (written by an older hydro): rebuild it with "
                          "hydro tables for a BEMIO export")
    rho, g, w = d.rho, d.g, d.omega
    F = np.swapaxes(d.F, 0, 1).transpose(2, 1, 0)  # (6, n_chi, n_omega): MATLAB hydro.ex_re layout
    t, K5, A_inf5, B_inf5, D5 = radiation_memory(tables, int(fn_index))
    K, A_inf, B_inf, D = _embed_matrix(K5), _embed_matrix(A_inf5), _embed_matrix(B_inf5), _embed_matrix(D5)
    T = d.metadata["ship"]["draft"]
    zg_up = -(T - ship["kg"])
    zb_up = -(T - ship["kb"])
    xg = ship["xg"] - ship.get("origin_from_midship", ship.get("lcb", 0.0))
    xb = ship["lcb"] - ship.get("origin_from_midship", ship.get("lcb", 0.0))
    conv = _conventions(d)

    def write(tmp):
        with h5py.File(tmp, "w") as h:
            def text(name, s):
                h.create_dataset(name, data=np.bytes_(s))

            def par(name, values, description, units):
                v = np.asarray(values, float)
                # MATLAB stores row vectors 1 x N as (N, 1) and scalars as (1, 1)
                if v.ndim == 0:
                    v = v.reshape(1, 1)
                elif v.ndim == 1:
                    v = v.reshape(-1, 1)
                ds = h.create_dataset(name, data=v)
                ds.attrs["description"] = np.bytes_(description)
                ds.attrs["units"] = np.bytes_(units)

            text("bem_data/code", "hydro-drift")
            text("body1/properties/name", str(ship.get("name", "ship")))
            text("simulation_parameters/water_depth", "infinite")
            par("simulation_parameters/scaled", 0, "", "")
            par("simulation_parameters/g", g, "Gravitational acceleration", "m/s^2")
            par("simulation_parameters/rho", rho, "Water density", "kg/m^3")
            par("simulation_parameters/T", 2 * np.pi / w, "Wave periods", "s")
            par("simulation_parameters/w", w, "Wave frequencies", "rad/s")
            par("simulation_parameters/wave_dir", np.degrees(d.beta), "Wave direction", "deg")
            b = "body1/properties/"
            par(b + "body_number", 1, "Number of rigid body from the BEM simulation", "")
            par(b + "cb", [xb, 0.0, zb_up], "Center of buoyancy", "m")
            par(b + "cg", [xg, 0.0, zg_up], "Center of gravity", "m")
            par(b + "disp_vol", ship["volume"], "Displaced volume", "m^3")
            par(b + "dof", 6, "Degrees of freedom", "")
            par(b + "dof_start", 1, "Degrees of freedom", "")
            par(b + "dof_end", 6, "Degrees of freedom", "")
            c = "body1/hydro_coeffs/"
            par(c + "linear_restoring_stiffness", d.C / (rho * g),
                "Hydrostatic stiffness matrix (normalized by rho*g)", "N/m")
            par(c + "added_mass/inf_freq", A_inf / rho, "Infinite frequency added mass (normalized by rho)", "kg")
            # MATLAB hydro.A is (6, 6, Nf) and written permuted [3 2 1]: the HDF5 dataset reads [i, j, k] in C order
            par(c + "added_mass/all", np.moveaxis(A, 0, -1) / rho, "Added mass (normalized by rho)", "kg")
            par(c + "radiation_damping/all", np.moveaxis(B, 0, -1) / (rho * w),
                "Radiation damping (normalized by rho*w)", "N-s/m")
            Fn = F / (rho * g)
            par(c + "excitation/re", Fn.real, "Real component of excitation force (normalized by rho*g)", "N")
            par(c + "excitation/im", Fn.imag, "Imaginary component of excitation force (normalized by rho*g)", "N")
            par(c + "excitation/mag", np.abs(Fn), "Magnitude of excitation force (normalized by rho*g)", "N")
            par(c + "excitation/phase", np.angle(Fn), "Phase angle of excitation force", "rad")
            if d.F_fk is not None:  # the same layout and normalisation as the total (writeBEMIOH5.m's groups)
                for group, what, part in (("froude-krylov", "Froude-Krylov", d.F_fk), ("scattering", "scattering",
                                                                                        d.F_d)):
                    Pn = np.swapaxes(part, 0, 1).transpose(2, 1, 0) / (rho * g)
                    e = c + f"excitation/{group}/"
                    par(e + "re", Pn.real, f"Real component of {what} force (normalized by rho*g)", "N")
                    par(e + "im", Pn.imag, f"Imaginary component of {what} force (normalized by rho*g)", "N")
                    par(e + "mag", np.abs(Pn), f"Magnitude of {what} force (normalized by rho*g)", "N")
                    par(e + "phase", np.angle(Pn), f"Phase angle of {what} force", "rad")
            par(c + "radiation_damping/impulse_response_fun/K", np.moveaxis(K, 0, -1) / rho,
                "Impulse response function", "")
            par(c + "radiation_damping/impulse_response_fun/t", t, "Time vector for the impulse resonse function",
                "s")
            par(c + "radiation_damping/impulse_response_fun/w", d.omega_grid,
                "Frequencies of the radiation damping the impulse response function is computed from", "rad/s")
            par(c + "radiation_damping/inf_freq", B_inf / rho,
                "Infinite frequency radiation damping (normalized by rho; not in the impulse response function)",
                "kg/s")
            par(c + "added_mass/speed_term", D / rho,
                "D of the added mass A_inf + D/w^2 at speed (normalized by rho; equivalent to a stiffness -D)",
                "kg/s^2")
            for k, v in conv.items():
                h.attrs[k] = v if isinstance(v, float) else np.bytes_(str(v))
            h.attrs["time_convention"] = np.bytes_("x(t) = Re[X exp(+i omega t)] (WAMIT's, as BEMIO)")

    _atomic(path, write)


# ------------------------------------------------------------------------------------------------------ WAMIT


def to_wamit(tables: DriftTables, stem: str, *, drift_deg: float = 0.0, fn_index: int = 0,
             ulen: float = 1.0) -> list[str]:
    """WAMIT numeric output `<stem>.1` (PER I J Abar Bbar; PER = 0 rows: infinite frequency) and `<stem>.3`
    (PER BETA I Mod Pha Re Im), normalised with WAMIT's ULEN = ulen [m]; where the table carries the Froude-Krylov
    part (format version 2) also `<stem>.3fk` and `<stem>.3sc`, its Froude-Krylov and scattering (diffraction) parts
    in the `.3` format (the two add up to `.3`). Returns the paths written."""
    try:
        L = float(ulen)
    except (TypeError, ValueError):
        raise ExportError(f"ulen {ulen!r} is not a number") from None
    if not (math.isfinite(L) and L > 0):
        raise ExportError(f"ulen must be a positive length [m], got {ulen!r}")
    d = export_data(tables, drift_deg=drift_deg, fn_index=fn_index)
    A, B = _zero_speed_radiation(d, "WAMIT")
    rho, g = d.rho, d.g
    per = 2 * np.pi / d.omega
    order = np.argsort(per)  # increasing period
    Lk = L ** WAMIT_LENGTH_EXPONENT_1
    Lm = L ** WAMIT_LENGTH_EXPONENT_3
    lines1 = []
    for i in range(6):
        for j in range(6):
            lines1.append(f"{0.0:14.6E}{i + 1:6d}{j + 1:6d}{d.A_inf[i, j] / (rho * Lk[i, j]) + 0.0:16.7E}\n")
    for o in order:
        for i in range(6):
            for j in range(6):
                lines1.append(f"{per[o]:14.6E}{i + 1:6d}{j + 1:6d}{A[o, i, j] / (rho * Lk[i, j]) + 0.0:16.7E}"
                              f"{B[o, i, j] / (rho * d.omega[o] * Lk[i, j]) + 0.0:16.7E}\n")
    beta_deg = np.degrees(d.beta)

    def excitation_lines(F):
        lines = []
        for o in order:
            for c in range(d.chi_deg.size):
                for i in range(6):
                    x = F[c, o, i] / (rho * g * Lm[i])  # "+ 0.0" below: no negative zeros in the file
                    lines.append(f"{per[o]:14.6E}{beta_deg[c]:14.6E}{i + 1:6d}{abs(x):16.7E}"
                                 f"{math.degrees(np.angle(x)) + 0.0:14.6E}{x.real + 0.0:16.7E}{x.imag + 0.0:16.7E}\n")
        return lines

    files = {f"{stem}.1": lines1, f"{stem}.3": excitation_lines(d.F)}
    if d.F_fk is not None:
        files[f"{stem}.3fk"] = excitation_lines(d.F_fk)
        files[f"{stem}.3sc"] = excitation_lines(d.F_d)
    paths = list(files)
    for p, lines in files.items():
        def write(tmp, lines=lines):
            with open(tmp, "w", encoding="ascii") as fh:
                fh.writelines(lines)
        _atomic(p, write)
    return paths


# --------------------------------------------------------------------------------------------------- dispatch


def export_tables(tables: DriftTables, path: str, format: str, *, drift_deg: float = 0.0, fn_index: int = 0,
                  **options) -> list[str]:
    """Write `tables` as `format` ('netcdf', 'bemio', 'wamit'); for 'wamit' path is the stem of `<stem>.1`,
    `<stem>.3` (and `.3fk`, `.3sc` where the table has the Froude-Krylov part; a trailing .1 or .3 is dropped).
    Returns the files written."""
    if format not in FORMATS:
        raise ExportError(f"format {format!r} is not one of {', '.join(FORMATS)}")
    if format == "netcdf":
        to_netcdf(tables, path, drift_deg=drift_deg, fn_index=fn_index, **options)
        return [path]
    if format == "bemio":
        to_bemio_h5(tables, path, drift_deg=drift_deg, fn_index=fn_index, **options)
        return [path]
    stem = path[:-2] if path.endswith((".1", ".3")) else path
    return to_wamit(tables, stem, drift_deg=drift_deg, fn_index=fn_index, **options)


def output_paths(path: str, format: str) -> list[str]:
    """The files an export to `path` may write (WAMIT: .3fk and .3sc only where the table has the Froude-Krylov
    part)."""
    if format == "wamit":
        stem = path[:-2] if path.endswith((".1", ".3")) else path
        return [f"{stem}.{ext}" for ext in ("1", "3", "3fk", "3sc")]
    return [path]


__all__ = ["FORMATS", "DOF_NAMES", "AXIS_SIGN", "ExportError", "ExportData", "export_data", "export_tables",
           "to_dataset", "to_netcdf", "to_bemio_h5", "to_wamit", "wave_direction_from_chi", "radiation_memory",
           "separate_complex_values", "output_paths", "TableError"]
