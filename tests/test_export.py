"""Table exports (hydro.tables.export, hydro export) read back with readers that do not use the exporter: xarray for
the NetCDF file, h5py by the published dataset paths of WEC-Sim's writeBEMIOH5.m / readBEMIOH5.m for the BEMIO file,
and a parser of WAMIT's .1/.3 columns written here from the WAMIT manual's description (PER I J Abar Bbar; PER BETA I
Mod Pha Re Im; Abar = A/(rho L^k), k = 3, 4, 5; Fbar = F/(rho g A L^m), m = 2, 3; PER = 0: infinite frequency).

The expected values are built here from the table's arrays with the frame change spelled out independently: the
exported frame has y to port and z up (sway, heave, pitch, yaw change sign), beta = chi + 180 deg, and Capytaine's
phasors are the complex conjugates of the table's (e^{-i omega t} against e^{+i omega t})."""

import math
import os

import numpy as np
import pytest

from hydro.cli import main
from hydro.tables.export import ExportError, export_tables, to_bemio_h5, to_netcdf, to_wamit
from hydro.tables import load_tables
from hydro.tables.table import TableError

xr = pytest.importorskip("xarray")
h5py = pytest.importorskip("h5py")

DOFS = ["Surge", "Sway", "Heave", "Roll", "Pitch", "Yaw"]
# table mode index (sway, heave, roll, pitch, yaw) of each exported DOF and the sign from (y stbd, z down) to
# (y port, z up)
TABLE_MODE = {"Sway": 0, "Heave": 1, "Roll": 2, "Pitch": 3, "Yaw": 4}
SIGN = {"Surge": 1, "Sway": -1, "Heave": -1, "Roll": 1, "Pitch": -1, "Yaw": -1}


def expected_matrix(X, dof_i, dof_j):
    """(..., 5, 5) table matrix -> entry (dof_i, dof_j) in the exported frame (zero for surge)."""
    if dof_i == "Surge" or dof_j == "Surge":
        return np.zeros(X.shape[:-2])
    return SIGN[dof_i] * SIGN[dof_j] * X[..., TABLE_MODE[dof_i], TABLE_MODE[dof_j]]


def expected_vector(X, dof):
    if dof == "Surge":
        return np.zeros(X.shape[:-1], X.dtype)
    return SIGN[dof] * X[..., TABLE_MODE[dof]]


def chi_of_beta_deg(beta_deg):
    """The table's chi [deg] (0 head, 90 from port) of a direction of travel beta (0 along +x, 90 towards port)."""
    return float(np.mod(beta_deg - 180.0, 360.0))


def chi_index(chi_deg, beta_deg):
    """Index of the table heading of an exported direction (to rounding of the degree conversion)."""
    c = int(np.argmin(np.abs(np.asarray(chi_deg) - chi_of_beta_deg(beta_deg))))
    assert abs(chi_deg[c] - chi_of_beta_deg(beta_deg)) < 1e-9
    return c


def close(a, b, rel=1e-9):
    """Entry-wise comparison against each quantity's own size (not the largest of the array)."""
    a, b = np.asarray(a), np.asarray(b)
    return np.all(np.abs(a - b) <= rel * np.maximum(np.abs(b), 1e-300) + 1e-12 * np.max(np.abs(b), initial=0.0))


@pytest.fixture(scope="module")
def table(small_table_path):
    return load_tables(small_table_path)


@pytest.fixture(scope="module")
def zero_speed_table(tmp_path_factory):
    """A tiny S-175 table at Fn = 0 (4 frequencies, 3 headings)."""
    from hydro.ship import load_ship
    from hydro.tables import build_tables, save_tables

    ship = load_ship("s175")
    omega = np.sqrt(2 * math.pi * ship.g / (np.array([2.0, 1.5, 1.0, 0.7]) * ship.lpp))
    t = build_tables(ship, [0.0], omega, [0.0, 90.0, 180.0], beta0_deg=(0.0,), roll_damping="critical",
                     progress=None, omega_grid_n=48)
    p = tmp_path_factory.mktemp("zero_speed") / "s175_fn0.npz"
    save_tables(t, str(p))
    return load_tables(str(p))


def _complex(da):
    return da.sel(complex="re").values + 1j * da.sel(complex="im").values


# --------------------------------------------------------------------------------------------------- NetCDF


@pytest.fixture(scope="module")
def nc_path(table, tmp_path_factory):
    p = str(tmp_path_factory.mktemp("nc") / "s175.nc")
    to_netcdf(table, p)
    return p


def test_netcdf_names_and_dimensions_follow_capytaine(nc_path, table):
    with xr.open_dataset(nc_path) as ds:
        for name in ("added_mass", "radiation_damping", "excitation_force", "inertia_matrix",
                     "hydrostatic_stiffness", "rao"):
            assert name in ds
        # at forward speed Capytaine's radiation results depend on the wave direction (encounter frequency)
        assert ds["added_mass"].dims == ("wave_direction", "omega", "influenced_dof", "radiating_dof")
        assert ds["excitation_force"].dims == ("complex", "omega", "wave_direction", "influenced_dof")
        assert list(ds["complex"].values) == ["re", "im"]
        assert list(ds["influenced_dof"].values) == DOFS and list(ds["radiating_dof"].values) == DOFS
        assert np.allclose(ds["omega"].values, table.omega)
        assert ds["wave_direction"].attrs["units"] == "rad"
        assert float(ds["forward_speed"]) == pytest.approx(table.speed[0])
        assert float(ds["rho"]) == table.metadata["ship"]["rho"] and float(ds["g"]) == table.metadata["ship"]["g"]
        assert np.isinf(float(ds["water_depth"]))
        assert np.all(np.diff(ds["wave_direction"].values) > 0)  # sorted, as Capytaine's datasets are


def test_netcdf_direction_conversion(nc_path, table):
    """beta = chi + 180 deg, wrapped to (-pi, pi]; and the encounter frequency obeys Capytaine's own formula
    omega - k U cos(beta) (problems_and_results.py) for a body advancing along +x."""
    with xr.open_dataset(nc_path) as ds:
        beta = ds["wave_direction"].values
        chi = ds["chi_deg"].values
        for b, c in zip(beta, chi):
            assert chi_of_beta_deg(math.degrees(b)) == pytest.approx(c % 360.0, abs=1e-9)
            assert -math.pi < b <= math.pi + 1e-12
        assert beta[list(chi).index(0.0)] == pytest.approx(math.pi)        # head seas travel to -x
        assert beta[list(chi).index(90.0)] == pytest.approx(-math.pi / 2)  # from port: travel to starboard (-y)
        assert beta[list(chi).index(180.0)] == pytest.approx(0.0)
        k = ds["omega"].values ** 2 / float(ds["g"])
        U = float(ds["forward_speed"])
        we = ds["omega"].values[None, :] - k[None, :] * U * np.cos(beta)[:, None]
        assert close(ds["encounter_omega"].values, we, 1e-12)


def test_netcdf_values_and_complex_round_trip(nc_path, table):
    a = table.arrays
    with xr.open_dataset(nc_path) as ds:
        F = _complex(ds["excitation_force"])  # (omega, wave_direction, dof)
        xi = _complex(ds["rao"])
        for w_i, b in enumerate(ds["wave_direction"].values):
            c = chi_index(a["chi_deg"], math.degrees(b))
            for i, di in enumerate(DOFS):
                assert close(F[:, w_i, i], np.conj(expected_vector(a["F1"][0, c], di)))
                assert close(xi[:, w_i, i], np.conj(expected_vector(a["xi1"][0, c], di)))
                for j, dj in enumerate(DOFS):
                    assert close(ds["added_mass"].values[w_i, :, i, j], expected_matrix(a["A1"][0, c], di, dj))
                    assert close(ds["radiation_damping"].values[w_i, :, i, j],
                                 expected_matrix(a["B1"][0, c], di, dj))
        for i, di in enumerate(DOFS):
            for j, dj in enumerate(DOFS):
                if "Surge" not in (di, dj):
                    assert ds["hydrostatic_stiffness"].values[i, j] == pytest.approx(
                        expected_matrix(a["C"], di, dj), rel=1e-12, abs=1e-3)
        M = ds["inertia_matrix"].values
        assert M[0, 0] == pytest.approx(table.metadata["ship"]["mass"])
        assert np.allclose(M, M.T)
        # surge-pitch m z_G: z_G (up) = KG - T of the ship
        ship = table.metadata["ship"]
        assert M[0, 4] == pytest.approx(ship["mass"] * (ship["kg"] - ship["draft"]), rel=1e-9)


def test_netcdf_phases_are_those_of_capytaine(nc_path):
    """Long waves (lambda/L = 3), in Capytaine's convention (e^{-i omega t}, z up, elevation e^{ik(x cos b + y sin
    b)} at the origin): the heave force follows the crest (phase ~0, = rho g Awp); in head seas the pitch moment
    (about +y, bow down positive) is ~ +i k C55, the pitch motion ~ +i k (the ship follows the slope); in waves
    travelling to -y the sway force is ~ (rho V + A22) times the fluid acceleration i omega^2 (phase +90 deg)."""
    with xr.open_dataset(nc_path) as ds:
        F = ds["excitation_force"].sel(complex="re") + 1j * ds["excitation_force"].sel(complex="im")
        xi = ds["rao"].sel(complex="re") + 1j * ds["rao"].sel(complex="im")
        w0 = float(ds["omega"].min())
        k = w0**2 / float(ds["g"])
        head = float(ds["wave_direction"].values[np.argmin(np.abs(ds["chi_deg"].values - 0.0))])
        beam = float(ds["wave_direction"].values[np.argmin(np.abs(ds["chi_deg"].values - 90.0))])
        f3 = F.sel(omega=w0, wave_direction=head, influenced_dof="Heave").item()
        assert abs(math.degrees(np.angle(f3))) < 15
        C33 = float(ds["hydrostatic_stiffness"].sel(influenced_dof="Heave", radiating_dof="Heave"))
        assert 0.6 < abs(f3) / C33 < 1.0  # Smith effect and diffraction reduce it a little
        f5 = F.sel(omega=w0, wave_direction=head, influenced_dof="Pitch").item()
        assert abs(math.degrees(np.angle(f5)) - 90) < 15
        x5 = xi.sel(omega=w0, wave_direction=head, radiating_dof="Pitch").item()
        assert abs(x5.imag / k - 1) < 0.25 and abs(x5.real) < 0.3 * abs(x5.imag)
        x3 = xi.sel(omega=w0, wave_direction=head, radiating_dof="Heave").item()
        assert abs(x3 - 1) < 0.1
        f2 = F.sel(omega=w0, wave_direction=beam, influenced_dof="Sway").item()
        assert abs(math.degrees(np.angle(f2)) - 90) < 15


def test_netcdf_drift_parts_reproduce_the_table_at_any_drift(table, tmp_path):
    """At a drift angle the Capytaine-named variables are the table's A1 + tau A_tau etc.; the *_tau variables and
    the tau coordinate carry the drift to any other angle."""
    p = str(tmp_path / "drift.nc")
    to_netcdf(table, p, drift_deg=-5.0)
    A5, B5, F5 = table.coefficients(-5.0, 0)
    A10, B10, F10 = table.coefficients(-10.0, 0)
    xi10 = table.motions(-10.0, 0)
    with xr.open_dataset(p) as ds:
        assert float(ds["drift_angle"]) == -5.0
        tau5 = ds["tau"].values
        U, g = float(ds["forward_speed"]), float(ds["g"])
        tau10 = -U * math.radians(-10.0) * ds["encounter_omega"].values / g
        assert close(tau5, tau10 / 2, 1e-12)
        F = _complex(ds["excitation_force"])
        Ft = _complex(ds["excitation_force_tau"])
        xi = _complex(ds["rao"])
        xit = _complex(ds["rao_tau"])
        A = ds["added_mass"].values + (tau10 - tau5)[..., None, None] * ds["added_mass_tau"].values
        for w_i, b in enumerate(ds["wave_direction"].values):
            c = chi_index(table.chi_deg, math.degrees(b))
            assert close(ds["added_mass"].values[w_i, :, 2, 4], expected_matrix(A5[c], "Heave", "Pitch"))
            assert close(ds["radiation_damping"].values[w_i, :, 1, 3], expected_matrix(B5[c], "Sway", "Roll"))
            assert close(A[w_i, :, 3, 1], expected_matrix(A10[c], "Roll", "Sway"), 1e-9)
            for i, di in enumerate(DOFS):
                assert close(F[:, w_i, i], np.conj(expected_vector(F5[c], di)))
                assert close(F[:, w_i, i] + (tau10 - tau5)[w_i] * Ft[:, w_i, i],
                             np.conj(expected_vector(F10[c], di)), 1e-9)
                assert close(xi[:, w_i, i] + (tau10 - tau5)[w_i] * xit[:, w_i, i],
                             np.conj(expected_vector(xi10[c], di)), 1e-9)


def test_netcdf_zero_speed_has_capytaine_zero_speed_layout(zero_speed_table, tmp_path):
    p = str(tmp_path / "fn0.nc")
    to_netcdf(zero_speed_table, p)
    a = zero_speed_table.arrays
    with xr.open_dataset(p) as ds:
        assert ds["added_mass"].dims == ("omega", "influenced_dof", "radiating_dof")
        assert float(ds["forward_speed"]) == 0.0
        assert close(ds["added_mass"].values[:, 2, 2], expected_matrix(a["A1"][0, 0], "Heave", "Heave"))
        assert close(ds["encounter_omega"].values, np.broadcast_to(ds["omega"].values, ds["encounter_omega"].shape))


# ---------------------------------------------------------------------------------------------------- BEMIO


@pytest.fixture(scope="module")
def h5_path(table, tmp_path_factory):
    p = str(tmp_path_factory.mktemp("h5") / "s175.h5")
    to_bemio_h5(table, p)
    return p


def matlab_read(ds):
    """What readBEMIOH5.m sees: MATLAB's h5read returns the dataset with its dimensions reversed (column-major), and
    reverseDimensionOrder reverses them back (only for arrays with more than one dimension)."""
    v = np.asarray(ds[()])
    m = v.T  # h5read
    return m.transpose(tuple(range(m.ndim))[::-1]) if m.ndim > 1 else m


def test_bemio_published_paths_and_shapes(h5_path, table):
    nf, nh = table.omega.size, table.chi_deg.size
    with h5py.File(h5_path, "r") as h:
        for path in ("simulation_parameters/scaled", "simulation_parameters/wave_dir", "simulation_parameters/w",
                     "simulation_parameters/T", "simulation_parameters/rho", "simulation_parameters/g",
                     "simulation_parameters/water_depth", "body1/properties/name",
                     "body1/properties/body_number", "body1/properties/cg", "body1/properties/cb",
                     "body1/properties/disp_vol", "body1/properties/dof", "body1/properties/dof_start",
                     "body1/properties/dof_end", "body1/hydro_coeffs/linear_restoring_stiffness",
                     "body1/hydro_coeffs/excitation/re", "body1/hydro_coeffs/excitation/im",
                     "body1/hydro_coeffs/excitation/mag", "body1/hydro_coeffs/excitation/phase",
                     "body1/hydro_coeffs/added_mass/all", "body1/hydro_coeffs/added_mass/inf_freq",
                     "body1/hydro_coeffs/radiation_damping/all",
                     "body1/hydro_coeffs/radiation_damping/impulse_response_fun/K",
                     "body1/hydro_coeffs/radiation_damping/impulse_response_fun/t", "bem_data/code"):
            assert path in h, path
        # hydro.A (6, 6, Nf) written permuted [3 2 1] by MATLAB: HDF5 (C order) shape (6, 6, Nf)
        assert h["body1/hydro_coeffs/added_mass/all"].shape == (6, 6, nf)
        assert h["body1/hydro_coeffs/excitation/re"].shape == (6, nh, nf)
        assert matlab_read(h["body1/hydro_coeffs/added_mass/all"]).shape == (6, 6, nf)
        assert h["simulation_parameters/w"].shape == (nf, 1)  # MATLAB row vector 1 x Nf
        assert h["simulation_parameters/water_depth"][()] == b"infinite"
        assert float(h["simulation_parameters/scaled"][0, 0]) == 0.0
        assert int(h["body1/properties/dof"][0, 0]) == 6
        assert np.allclose(h["simulation_parameters/w"][:, 0], table.omega)
        assert np.allclose(h["simulation_parameters/T"][:, 0], 2 * np.pi / table.omega)


def test_bemio_values_un_normalised(h5_path, table):
    """BEMIO stores A/rho, B/(rho omega), F/(rho g), C/(rho g) (bodyClass.m multiplies them back). The radiation at
    speed is the one at the wave frequency as the frequency of oscillation: the table's beam-sea entry (omega_e0 =
    omega there)."""
    a = table.arrays
    rho, g = table.metadata["ship"]["rho"], table.metadata["ship"]["g"]
    cb = list(a["chi_deg"]).index(90.0)
    w = a["omega"]
    with h5py.File(h5_path, "r") as h:
        A = matlab_read(h["body1/hydro_coeffs/added_mass/all"]) * rho
        B = matlab_read(h["body1/hydro_coeffs/radiation_damping/all"]) * rho * w[None, None, :]
        re = matlab_read(h["body1/hydro_coeffs/excitation/re"])
        im = matlab_read(h["body1/hydro_coeffs/excitation/im"])
        mag = matlab_read(h["body1/hydro_coeffs/excitation/mag"])
        ph = matlab_read(h["body1/hydro_coeffs/excitation/phase"])
        C = matlab_read(h["body1/hydro_coeffs/linear_restoring_stiffness"]) * rho * g
        wave_dir = h["simulation_parameters/wave_dir"][:, 0]
        for i, di in enumerate(DOFS):
            for j, dj in enumerate(DOFS):
                assert close(A[i, j], expected_matrix(a["A1"][0, cb], di, dj)), (di, dj)
                assert close(B[i, j], expected_matrix(a["B1"][0, cb], di, dj)), (di, dj)
                if "Surge" not in (di, dj):
                    assert C[i, j] == pytest.approx(expected_matrix(a["C"], di, dj), rel=1e-12, abs=1e-3)
        # forward speed makes A(heave, pitch) != A(pitch, heave): the (force, motion) order matters
        assert abs(A[2, 4] - A[4, 2]).max() > 1e-3 * abs(A[2, 4]).max()
        for h_i, bdeg in enumerate(wave_dir):
            c = chi_index(a["chi_deg"], bdeg)
            for i, di in enumerate(DOFS):
                F = (re[i, h_i] + 1j * im[i, h_i]) * rho * g  # WEC-Sim's e^{+i omega t}: no conjugate
                assert close(F, expected_vector(a["F1"][0, c], di)), (di, bdeg)
                assert close(mag[i, h_i] * np.exp(1j * ph[i, h_i]), re[i, h_i] + 1j * im[i, h_i])


def test_bemio_radiation_impulse_response_is_consistent_with_the_coefficients(h5_path, table):
    """Cummins/Ogilvie: with K(t) = (2/pi) int (B - B_inf) cos(w t) dw,
        B(w) = B_inf + int_0^inf K cos(w t) dt,    A(w) = A_inf + D/w^2 - (1/w) int_0^inf K sin(w t) dt
    (D: the speed term of the added mass);
    the transforms of the stored K/rho (trapezoidal rule over its time vector) with the stored A_inf, B_inf give
    back the heave and pitch A, B written at the table frequencies (i.e. the table's own)."""
    rho = table.metadata["ship"]["rho"]
    with h5py.File(h5_path, "r") as h:
        c = "body1/hydro_coeffs/"
        K = matlab_read(h[c + "radiation_damping/impulse_response_fun/K"]) * rho  # (6, 6, n_t)
        t = h[c + "radiation_damping/impulse_response_fun/t"][:, 0]
        A_inf = matlab_read(h[c + "added_mass/inf_freq"]) * rho
        B_inf = matlab_read(h[c + "radiation_damping/inf_freq"]) * rho
        D = matlab_read(h[c + "added_mass/speed_term"]) * rho
        w = h["simulation_parameters/w"][:, 0]
        A = matlab_read(h[c + "added_mass/all"]) * rho
        B = matlab_read(h[c + "radiation_damping/all"]) * rho * w[None, None, :]
    assert t[0] == 0.0 and t[-1] >= 60.0
    for i in (2, 4):  # heave, pitch
        sel = (w > 0.4) & (w < 1.0)
        Bk = B_inf[i, i] + np.trapezoid(K[i, i][None, :] * np.cos(np.outer(w, t)), t, axis=1)
        Ak = A_inf[i, i] + D[i, i] / w**2 - np.trapezoid(K[i, i][None, :] * np.sin(np.outer(w, t)), t, axis=1) / w
        assert np.all(np.abs(Bk[sel] / B[i, i, sel] - 1) < 0.05), (i, Bk[sel] / B[i, i, sel])
        assert np.all(np.abs(Ak[sel] / A[i, i, sel] - 1) < 0.05), (i, Ak[sel] / A[i, i, sel])


def test_bemio_refuses_drift_at_speed_and_takes_any_heading_at_zero_speed(table, zero_speed_table, tmp_path):
    with pytest.raises(ExportError, match="--format netcdf"):
        to_bemio_h5(table, str(tmp_path / "x.h5"), drift_deg=-5.0)
    assert not os.path.exists(tmp_path / "x.h5")
    p = str(tmp_path / "fn0.h5")
    to_bemio_h5(zero_speed_table, p)
    rho = zero_speed_table.metadata["ship"]["rho"]
    with h5py.File(p, "r") as h:
        A = matlab_read(h["body1/hydro_coeffs/added_mass/all"]) * rho
    assert close(A[2, 2], expected_matrix(zero_speed_table.A1[0, 0], "Heave", "Heave"))


# ---------------------------------------------------------------------------------------------------- WAMIT


def read_wamit_1(path):
    """{period: (A (6, 6), B (6, 6))} and A_inf (PER = 0) of a .1 file, non-dimensional."""
    out, ainf = {}, np.full((6, 6), np.nan)
    with open(path) as fh:
        for line in fh:
            p = line.split()
            if not p:
                continue
            per, i, j = float(p[0]), int(p[1]) - 1, int(p[2]) - 1
            if per == 0.0:
                ainf[i, j] = float(p[3])
            elif per > 0:
                A, B = out.setdefault(per, (np.full((6, 6), np.nan), np.full((6, 6), np.nan)))
                A[i, j], B[i, j] = float(p[3]), float(p[4])
    return out, ainf


def read_wamit_3(path, rel=1e-6):
    """{(period, beta_deg): Fbar (6,) complex}, with the modulus/phase columns checked against Re/Im (to `rel`,
    the precision the writer prints the phase with)."""
    out = {}
    with open(path) as fh:
        for line in fh:
            p = line.split()
            if not p:
                continue
            per, beta, i = float(p[0]), float(p[1]), int(p[2]) - 1
            mod, pha, re, im = map(float, p[3:7])
            z = complex(re, im)
            assert abs(mod * np.exp(1j * math.radians(pha)) - z) <= rel * max(abs(z), 1e-30) + 1e-12
            out.setdefault((per, beta), np.full(6, np.nan, complex))[i] = z
    return out


def test_wamit_files_read_back_with_the_manual_normalisation(table, tmp_path):
    L = 7.5  # ULEN: a length other than 1 exercises the k, m exponents
    paths = to_wamit(table, str(tmp_path / "s175"), ulen=L)
    assert paths == [str(tmp_path / f"s175.{x}") for x in ("1", "3", "3fk", "3sc")]
    a = table.arrays
    rho, g = table.metadata["ship"]["rho"], table.metadata["ship"]["g"]
    cb = list(a["chi_deg"]).index(90.0)
    rad, ainf = read_wamit_1(paths[0])
    exc = read_wamit_3(paths[1])
    per = 2 * np.pi / a["omega"]
    assert sorted(rad) == pytest.approx(sorted(per), rel=1e-6)
    assert sorted({p for p, _ in exc}) == pytest.approx(sorted(per), rel=1e-6)  # same periods in .1 and .3
    for i, di in enumerate(DOFS):
        for j, dj in enumerate(DOFS):
            k = 3 + (i >= 3) + (j >= 3)
            assert ainf[i, j] * rho * L**k == pytest.approx(expected_matrix(a["A_inf"][0], di, dj),
                                                           rel=1e-6, abs=1e-6 * abs(a["A_inf"][0]).max())
            for o, w in enumerate(a["omega"]):
                A, B = rad[min(rad, key=lambda p: abs(p - per[o]))]
                refA = expected_matrix(a["A1"][0, cb, o], di, dj)
                refB = expected_matrix(a["B1"][0, cb, o], di, dj)
                assert A[i, j] * rho * L**k == pytest.approx(refA, rel=1e-6, abs=1e-9 * abs(a["A1"][0, cb, o]).max())
                assert B[i, j] * rho * w * L**k == pytest.approx(refB, rel=1e-6,
                                                                 abs=1e-9 * abs(a["B1"][0, cb, o]).max())
    betas = sorted({b for _, b in exc})
    assert len(betas) == a["chi_deg"].size
    for (p, b), Fbar in exc.items():
        o = int(np.argmin(np.abs(per - p)))
        c = chi_index(a["chi_deg"], b)
        for i, di in enumerate(DOFS):
            m = 2 + (i >= 3)
            ref = expected_vector(a["F1"][0, c, o], di)
            assert abs(Fbar[i] * rho * g * L**m - ref) <= 1e-6 * abs(ref) + 1e-9 * abs(a["F1"][0, c, o]).max()


def test_wamit_froude_krylov_and_scattering_files_add_up_to_the_exciting_force(table, tmp_path):
    """.3fk: the table's Froude-Krylov part F1_fk; .3sc: the scattering part F1 - F1_fk (the WAMIT layout takes no
    drift at forward speed); both in the .3 format and normalisation (WAMIT manual, "Numeric output files": .3fk
    and .3sc as .3), and .3fk + .3sc = .3 to the printed precision."""
    L, drift = 7.5, 0.0
    p1, p3, pfk, psc = to_wamit(table, str(tmp_path / "s"), ulen=L)
    a = table.arrays
    rho, g = table.metadata["ship"]["rho"], table.metadata["ship"]["g"]
    tot, fk, sc = read_wamit_3(p3), read_wamit_3(pfk), read_wamit_3(psc)
    assert sorted(tot) == sorted(fk) == sorted(sc)
    per = 2 * np.pi / a["omega"]
    tau = table.tau(drift, 0)
    assert np.all(tau == 0.0)
    for key, F in tot.items():
        assert np.all(np.abs(fk[key] + sc[key] - F) <= 2e-6 * np.abs(F) + 1e-9 * max(np.abs(F).max(), 1e-30))
        p, b = key
        o = int(np.argmin(np.abs(per - p)))
        c = chi_index(a["chi_deg"], b)
        for i, di in enumerate(DOFS):
            m = 2 + (i >= 3)
            ref = expected_vector(a["F1_fk"][0, c, o], di)
            assert abs(fk[key][i] * rho * g * L**m - ref) <= 1e-6 * abs(ref) + 1e-9 * abs(a["F1"][0, c, o]).max()
            ref = expected_vector(a["F1"][0, c, o] - a["F1_fk"][0, c, o] + tau[c, o] * a["F_tau"][0, c, o], di)
            assert abs(sc[key][i] * rho * g * L**m - ref) <= 1e-6 * abs(ref) + 1e-9 * abs(a["F1"][0, c, o]).max()


# ------------------------------------------------------------------------------------------------------ CLI


def run(argv, capsys):
    rc = main(argv)
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def test_cli_exports_each_format(small_table_path, tmp_path, capsys):
    for fmt, out, files in (("netcdf", "t.nc", ["t.nc"]), ("bemio", "t.h5", ["t.h5"]),
                            ("wamit", "t", ["t.1", "t.3", "t.3fk", "t.3sc"])):
        rc, so, se = run(["export", "--tables", small_table_path, "--format", fmt, "--out", str(tmp_path / out)],
                         capsys)
        assert rc == 0, se
        for f in files:
            assert os.path.getsize(tmp_path / f) > 0 and f"wrote {tmp_path / f}" in so
    assert sorted(os.listdir(tmp_path)) == ["t.1", "t.3", "t.3fk", "t.3sc", "t.h5", "t.nc"]  # no temporary files


@pytest.mark.parametrize("extra, message", [
    (["--format", "xls", "--out", "{d}/x"], "--format 'xls' is not one of"),
    (["--format", "netcdf", "--out", "{d}/x.nc", "--drift", "25"], "is outside -10 .. 10 deg"),
    (["--format", "netcdf", "--out", "{d}/x.nc", "--drift", "nan"], "drift angle beta0 must be finite"),
    (["--format", "netcdf", "--out", "{d}/x.nc", "--fn-index", "2"], "fn_index 2 is outside"),
    (["--format", "bemio", "--out", "{d}/x.h5", "--drift", "-5"], "--format netcdf"),
    (["--format", "netcdf", "--out", "{d}/missing/x.nc"], "does not exist"),
    (["--format", "netcdf", "--out", "{d}"], "is a directory"),
    (["--format", "netcdf", "--out", "{d}/x.nc", "--ulen", "2"], "--ulen applies to --format wamit only"),
    (["--format", "wamit", "--out", "{d}/x", "--ulen", "-1"], "ulen must be a positive length"),
])
def test_cli_errors(small_table_path, tmp_path, capsys, extra, message):
    argv = ["export", "--tables", small_table_path] + [e.format(d=tmp_path) for e in extra]
    rc, so, se = run(argv, capsys)
    assert rc == 2 and se.startswith("hydro: error: ") and message in se, se
    assert "Traceback" not in se
    assert os.listdir(tmp_path) == []  # nothing written, no temporary file


def test_cli_refuses_missing_table_and_overwriting_the_input(small_table_path, tmp_path, capsys):
    rc, _, se = run(["export", "--tables", str(tmp_path / "none.npz"), "--format", "netcdf", "--out",
                     str(tmp_path / "x.nc")], capsys)
    assert rc == 2 and "hydro: error: table file" in se and "does not exist" in se
    before = os.path.getmtime(small_table_path), os.path.getsize(small_table_path)
    rc, _, se = run(["export", "--tables", small_table_path, "--format", "netcdf", "--out", small_table_path],
                    capsys)
    assert rc == 2 and "refusing to overwrite an input" in se
    os.symlink(small_table_path, str(tmp_path / "link.1"))  # wamit writes <stem>.1: a link to the input
    rc, _, se = run(["export", "--tables", str(tmp_path / "link.1"), "--format", "wamit", "--out",
                     str(tmp_path / "link")], capsys)
    assert rc == 2 and "refusing to overwrite an input" in se
    assert (os.path.getmtime(small_table_path), os.path.getsize(small_table_path)) == before


def test_export_tables_dispatch_and_wamit_stem(table, tmp_path):
    assert export_tables(table, str(tmp_path / "a.3"), "wamit") == [str(tmp_path / f"a.{x}")
                                                                    for x in ("1", "3", "3fk", "3sc")]
    with pytest.raises(ExportError, match="format 'csv'"):
        export_tables(table, str(tmp_path / "a.csv"), "csv")


def test_bemio_refuses_a_table_without_kb(table, tmp_path):
    """Tables written before KB was recorded: a clear error before any work, no file."""
    import copy
    import dataclasses

    meta = copy.deepcopy(table.metadata)
    del meta["ship"]["kb"]
    old = dataclasses.replace(table, metadata=meta)
    with pytest.raises(ExportError, match="does not record KB"):
        to_bemio_h5(old, str(tmp_path / "old.h5"))
    assert os.listdir(tmp_path) == []


def test_capytaine_writes_the_same_wamit_files_from_the_netcdf_export(zero_speed_table, tmp_path):
    """Capytaine's own reader and WAMIT writer (capytaine.io.xarray.merge_complex_values, capytaine.io.wamit) applied
    to the NetCDF export reproduce the WAMIT export: the conjugation (Capytaine's e^{-i omega t} back to WAMIT's), DOF
    names, dimension layout and normalisations of the NetCDF file are read by Capytaine as the WAMIT writer means
    them. Capytaine writes zero speed only and no infinite-frequency rows from this file. Runs where
    capytaine is installed (it pins pandas < 3, so it is not a test dependency)."""
    pytest.importorskip("capytaine")
    from capytaine.io import wamit as capytaine_wamit
    from capytaine.io.xarray import merge_complex_values

    to_netcdf(zero_speed_table, str(tmp_path / "t.nc"))
    ours = to_wamit(zero_speed_table, str(tmp_path / "ours"), ulen=7.5)
    ours3 = to_wamit(zero_speed_table, str(tmp_path / "ours_l1"), ulen=1.0)[1]  # Capytaine's .3 uses L = 1
    with xr.open_dataset(str(tmp_path / "t.nc")) as f:
        ds = merge_complex_values(f.load())
    capytaine_wamit.export_wamit_1(ds, str(tmp_path / "c.1"), length_scale=7.5)
    capytaine_wamit.export_wamit_3(ds, str(tmp_path / "c.3"))
    rad, _ = read_wamit_1(ours[0])
    rad_c, _ = read_wamit_1(str(tmp_path / "c.1"))
    assert sorted(rad) == pytest.approx(sorted(rad_c), rel=1e-6)
    for p in rad:
        pc = min(rad_c, key=lambda q: abs(q - p))
        for X, Xc in zip(rad[p], rad_c[pc]):
            assert np.allclose(X, Xc, rtol=1e-5, atol=1e-6 * np.abs(Xc).max())
    exc, exc_c = read_wamit_3(ours3), read_wamit_3(str(tmp_path / "c.3"), rel=1e-4)  # phase to 0.001 deg
    assert len(exc) == len(exc_c)
    for (p, b), F in exc.items():
        key = min(exc_c, key=lambda k: abs(k[0] - p) + abs(k[1] - b))
        assert abs(key[0] - p) < 1e-5 * p and abs(key[1] - b) < 1e-4
        assert np.allclose(F, exc_c[key], rtol=1e-5, atol=1e-6 * np.abs(exc_c[key]).max())


# ------------------------------------------------------------------------- Froude-Krylov / diffraction parts


def version_1_table(table, tmp_path):
    """The table as a format-version-1 file (written before the Froude-Krylov part was stored): no F1_fk."""
    import json

    d = {k: v for k, v in table.arrays.items() if k != "F1_fk"}
    meta = dict(table.metadata, format_version=1)
    d["metadata"] = np.array(json.dumps(meta))
    p = str(tmp_path / "v1.npz")
    np.savez(p, **d)
    return load_tables(p)


@pytest.mark.parametrize("drift", [0.0, -10.0])
def test_netcdf_froude_krylov_and_diffraction_forces(table, tmp_path, drift):
    """Capytaine's Froude_Krylov_force and diffraction_force: same dims and conjugate phasors as excitation_force,
    their sum is excitation_force (to rounding); the Froude-Krylov part is the table's F1_fk at any drift angle, the
    diffraction part F1 - F1_fk + tau F_tau."""
    a = table.arrays
    p = str(tmp_path / "parts.nc")
    to_netcdf(table, p, drift_deg=drift)
    F_drift = table.coefficients(drift, 0)[2]
    tau = table.tau(drift, 0)
    with xr.open_dataset(p) as ds:
        for name in ("Froude_Krylov_force", "diffraction_force"):
            assert ds[name].dims == ds["excitation_force"].dims
        fk, fd, F = (_complex(ds[n]) for n in ("Froude_Krylov_force", "diffraction_force", "excitation_force"))
        assert close(fk + fd, F, 1e-12)
        assert np.abs(fd).max() > 1e-2 * np.abs(fk).max()  # two genuinely different parts
        for w_i, b in enumerate(ds["wave_direction"].values):
            c = chi_index(a["chi_deg"], math.degrees(b))
            for i, di in enumerate(DOFS):
                assert close(fk[:, w_i, i], np.conj(expected_vector(a["F1_fk"][0, c], di)))
                want = a["F1"][0, c] - a["F1_fk"][0, c] + tau[c][:, None] * a["F_tau"][0, c]
                assert close(fd[:, w_i, i], np.conj(expected_vector(want, di)), 1e-9)
                assert close(F[:, w_i, i], np.conj(expected_vector(F_drift[c], di)))
        assert "Froude-Krylov part" in ds.attrs["excitation_force_parts"]


def test_bemio_froude_krylov_and_scattering_groups(h5_path, table):
    """writeBEMIOH5.m's excitation/froude-krylov and excitation/scattering groups: the layout and the F/(rho g)
    normalisation of excitation/{re, im, mag, phase}; froude-krylov + scattering = the total to rounding."""
    a = table.arrays
    rho, g = table.metadata["ship"]["rho"], table.metadata["ship"]["g"]
    base = "body1/hydro_coeffs/excitation/"
    with h5py.File(h5_path, "r") as h:
        parts = {}
        for group in ("", "froude-krylov/", "scattering/"):
            for comp in ("re", "im", "mag", "phase"):
                assert h[base + group + comp].shape == h[base + "re"].shape, group + comp
            assert b"normalized by rho*g" in h[base + group + "re"].attrs["description"]
            re, im = matlab_read(h[base + group + "re"]), matlab_read(h[base + group + "im"])
            mag, ph = matlab_read(h[base + group + "mag"]), matlab_read(h[base + group + "phase"])
            assert close(mag * np.exp(1j * ph), re + 1j * im, 1e-12)
            parts[group] = re + 1j * im
        assert close(parts["froude-krylov/"] + parts["scattering/"], parts[""], 1e-12)
        wave_dir = h["simulation_parameters/wave_dir"][:, 0]
        for h_i, bdeg in enumerate(wave_dir):
            c = chi_index(a["chi_deg"], bdeg)
            for i, di in enumerate(DOFS):
                assert close(parts["froude-krylov/"][i, h_i] * rho * g, expected_vector(a["F1_fk"][0, c], di))
                assert close(parts["scattering/"][i, h_i] * rho * g,
                             expected_vector(a["F1"][0, c] - a["F1_fk"][0, c], di), 1e-9)


def test_version_1_table_exports_the_total_and_says_the_split_is_unavailable(table, tmp_path, capsys):
    old = version_1_table(table, tmp_path)
    assert not old.has_excitation_parts and table.has_excitation_parts
    with pytest.raises(TableError, match="format version 1.*F1_fk"):
        old.excitation_parts(0.0)
    nc, h5 = str(tmp_path / "old.nc"), str(tmp_path / "old.h5")
    to_netcdf(old, nc)
    to_bemio_h5(old, h5)
    with xr.open_dataset(nc) as ds:
        assert "Froude_Krylov_force" not in ds and "diffraction_force" not in ds
        w_i = int(np.argmin(np.abs(ds["wave_direction"].values)))  # beta = 0: following seas, chi = 180 deg
        c = chi_index(old.chi_deg, 0.0)
        assert close(_complex(ds["excitation_force"])[:, w_i, 2], np.conj(-old.F1[0, c, :, 1]))  # heave: z up
        assert "format version 1" in ds.attrs["excitation_force_parts"]
    with h5py.File(h5, "r") as h:
        assert "body1/hydro_coeffs/excitation/re" in h
        assert "body1/hydro_coeffs/excitation/froude-krylov" not in h
        assert "body1/hydro_coeffs/excitation/scattering" not in h
        assert b"format version 1" in h.attrs["excitation_force_parts"]
    rc, so, se = run(["export", "--tables", old.path, "--format", "netcdf", "--out", str(tmp_path / "c.nc")],
                     capsys)
    assert rc == 0 and "hydro: warning:" in se and "format version 1" in se and "wrote" in so
    rc, so, se = run(["export", "--tables", table.path, "--format", "netcdf", "--out", str(tmp_path / "d.nc")],
                     capsys)
    assert rc == 0 and se == ""
    # WAMIT: .1 and .3 only, and the warning names the files not written
    rc, so, se = run(["export", "--tables", old.path, "--format", "wamit", "--out", str(tmp_path / "w")], capsys)
    assert rc == 0 and ".3fk, .3sc" in se and "format version 1" in se
    assert sorted(f for f in os.listdir(tmp_path) if f.startswith("w.")) == ["w.1", "w.3"]
