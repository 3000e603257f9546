"""The Froude-Krylov part F1_fk of the tables' exciting force, checked against an independent computation.

The Froude-Krylov force is the undisturbed wave's pressure integrated over the hull (e.g. Faltinsen, Sea Loads on
Ships and Offshore Structures, 1990, ch. 3; Newman, Marine Hydrodynamics, 1977, sec. 6.15):
p = rho g zeta e^{-nu z} (z down, unit amplitude, the deep-water decay e^{-kz} that naval architects call the Smith
correction), f_j = -int_hull p n_j ds per section, n out of the hull. The section solver integrates it over the
panels (boundary Gauss points). Here the same section forces come from the divergence theorem instead, as AREA
integrals over the section closed by its waterline (n_z = -1 on the waterline, z down), with
f(y, z) = e^{-nu z + i nu0 y}:

    f_heave = -rho g [ int_waterline e^{i nu0 y} dy - nu int int_S f dA ],     f_sway = -rho g i nu0 int int_S f dA,

integrated over the panel polygon (the geometry the solver sees) by a Gauss rule on triangles. A wall-sided box
gives the closed forms f_heave = -rho g e^{-nu T} 2 sin(nu0 B/2)/nu0 (rho g B e^{-kT} upwards in head seas: the
bottom pressure) and f_sway = -rho g i nu0 (2 sin(nu0 B/2)/nu0)(1 - e^{-nu T})/nu. The 3D forces follow with the strip
theory's levers (heave 1, pitch -x, sway 1, yaw x) and the stations' trapezoidal weights, the wave phase
e^{i nu x cos chi} and nu0 = -nu sin chi (docs/theory/strip_theory.md, section 3)."""

import json
import math

import numpy as np
import pytest

from hydro.ship import load_ship
from hydro.tables.table import TableError, build_tables, load_tables, save_tables

#: long to short waves for the long-wave limit (lambda/L)
LAMBDA_OVER_L = np.array([100.0, 30.0, 10.0, 3.0, 1.0, 0.5])
HEADINGS = [0.0, 45.0, 90.0, 180.0]
SWAY, HEAVE, ROLL, PITCH, YAW = range(5)

_GX, _GW = np.polynomial.legendre.leggauss(10)


@pytest.fixture(scope="module")
def ship():
    return load_ship("s175")


@pytest.fixture(scope="module")
def long_wave_table(ship, tmp_path_factory):
    """The S-175 at Fn 0, lambda/L 100 .. 0.5, four headings (a few seconds)."""
    omega = np.sort(np.sqrt(2 * math.pi * ship.g / (LAMBDA_OVER_L * ship.lpp)))
    t = build_tables(ship, [0.0], omega, HEADINGS, beta0_deg=(0.0,), roll_damping="critical", progress=None,
                     omega_grid_n=24)
    p = tmp_path_factory.mktemp("fk") / "s175_fn0_long.npz"
    save_tables(t, str(p))
    return load_tables(str(p))


def area_integral(y, z, nu, nu0):
    """int int_S e^{-nu z + i nu0 y} dA over the polygon (y, z) (closed by its last -> first edge), for waves
    (nu, nu0) (arrays (n,)): fan triangulation from the first vertex with signed areas (exact for any simple
    polygon) and a 10 x 10 Gauss-Legendre rule on each triangle (collapsed square)."""
    u = 0.5 * (_GX + 1.0)
    U, V = np.meshgrid(u, u, indexing="ij")
    W = np.outer(0.5 * _GW, 0.5 * _GW) * (1.0 - U)
    s, t = U.ravel(), (V * (1.0 - U)).ravel()
    W = W.ravel()
    a = np.array([y[0], z[0]])
    total = np.zeros(np.size(nu), complex)
    signed_area = 0.0
    for i in range(1, len(y) - 1):
        b, c = np.array([y[i], z[i]]), np.array([y[i + 1], z[i + 1]])
        det = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        py = a[0] + s * (b[0] - a[0]) + t * (c[0] - a[0])
        pz = a[1] + s * (b[1] - a[1]) + t * (c[1] - a[1])
        f = np.exp(-np.outer(nu, pz) + 1j * np.outer(nu0, py))
        total += det * (f @ W)
        signed_area += 0.5 * det
    return np.sign(signed_area) * total


def section_forces(y, z, nu, nu0, rho, g):
    """(f_sway, f_heave) of the undisturbed pressure on one section whose wetted contour runs from the starboard
    waterline point (y[0], 0) round the keel to the port one (y[-1], 0)."""
    I = area_integral(y, z, nu, nu0)
    ys, yp = y[0], y[-1]
    with np.errstate(invalid="ignore", divide="ignore"):
        wl = np.where(nu0 == 0.0, ys - yp, (np.exp(1j * nu0 * ys) - np.exp(1j * nu0 * yp)) / (1j * nu0))
    return -rho * g * 1j * nu0 * I, -rho * g * (wl - nu * I)


def strip_froude_krylov(ship, table, fn_index=0):
    """Sway, heave, pitch, yaw Froude-Krylov forces (n_chi, n_omega, 4) by the area integrals over the panel
    polygons of the table's sections (panel counts from its metadata) and the trapezoidal rule over the stations."""
    rho, g = ship.rho, ship.g
    x = ship.hull.x_from(ship.hydrostatics.lcb)
    w = np.zeros_like(x)
    w[:-1] += 0.5 * np.diff(x)
    w[1:] += 0.5 * np.diff(x)
    W, CH = np.meshgrid(table.omega, np.radians(table.chi_deg))
    nu = W.ravel() ** 2 / g
    chi = CH.ravel()
    nu0 = -nu * np.sin(chi)
    wet = [k for k, st in enumerate(ship.hull.stations) if st.contour is not None]
    counts = table.metadata["settings"]["panels"]
    assert len(counts) == len(wet)
    out = np.zeros((nu.size, 4), complex)
    for k, n_panels in zip(wet, counts):
        pan = ship.hull.stations[k].contour.panels(n_panels)
        f2, f3 = section_forces(pan.y, pan.z, nu, nu0, rho, g)
        ph = w[k] * np.exp(1j * nu * x[k] * np.cos(chi))
        out += np.c_[f2 * ph, f3 * ph, -x[k] * f3 * ph, x[k] * f2 * ph]
    return out.reshape(W.shape + (4,))


def close(a, b, rel):
    """Entry-wise against each value's own size, with a floor of 1e-12 of the largest (for the zeros)."""
    a, b = np.asarray(a), np.asarray(b)
    return np.all(np.abs(a - b) <= rel * np.abs(b) + 1e-12 * np.abs(b).max())


def test_the_quadrature_reproduces_the_wall_sided_box_closed_forms():
    """The reference itself: a box B x T (contour starboard waterline -> keel corners -> port waterline)."""
    B, T, rho, g = 20.0, 8.0, 1025.0, 9.81
    y = np.array([B / 2, B / 2, -B / 2, -B / 2])
    z = np.array([0.0, T, T, 0.0])
    nu = np.array([0.001, 0.01, 0.05, 0.2, 0.2, 0.05])
    nu0 = np.array([0.0, 0.0, 0.0, 0.0, -0.1, 0.03])
    f2, f3 = section_forces(y, z, nu, nu0, rho, g)
    width = np.where(nu0 == 0, B, 2 * np.sin(nu0 * B / 2) / np.where(nu0 == 0, 1, nu0))
    assert np.allclose(f3, -rho * g * np.exp(-nu * T) * width, rtol=1e-12, atol=0)
    assert np.allclose(f2, -rho * g * 1j * nu0 * width * (1 - np.exp(-nu * T)) / nu, rtol=1e-12, atol=1e-9)


def test_section_solver_froude_krylov_of_a_box_is_the_bottom_pressure():
    """The 2D solver's Froude-Krylov force of a box section at the wave frequency: rho g B e^{-kT} upwards in
    head seas (the heave axis points down), and the closed forms above in oblique waves."""
    from hydro.section.geometry import SectionContour
    from hydro.section.solver import SectionSolver

    B, T, rho, g = 20.0, 8.0, 1025.0, 9.81
    s = SectionSolver(SectionContour([0.0, B / 2, B / 2], [T, T, 0.0], name="box"), n_panels=40, rho=rho, g=g)
    for nu, nu0 in ((0.01, 0.0), (0.1, 0.0), (0.1, -0.07), (0.3, 0.2)):
        r = s.solve(math.sqrt(g * nu), waves=np.array([[nu, nu0]]))
        fk = r.froude_krylov[0]
        width = B if nu0 == 0 else 2 * math.sin(nu0 * B / 2) / nu0
        assert fk[1] == pytest.approx(-rho * g * math.exp(-nu * T) * width, rel=1e-10)
        assert fk[0] == pytest.approx(-rho * g * 1j * nu0 * width * (1 - math.exp(-nu * T)) / nu, rel=1e-10,
                                      abs=1e-9 * rho * g * B)


@pytest.mark.parametrize("which", ["small table (Fn 0.15)", "long waves (Fn 0)"])
def test_table_froude_krylov_equals_the_undisturbed_pressure_integral(which, ship, small_table_path,
                                                                      long_wave_table):
    """F1_fk of the tables (sway, heave, pitch, yaw; every heading and frequency) against the area integrals: the
    same polygons, different quadratures, so they agree to rounding. At Fn 0.15 the same formula holds (the
    Froude-Krylov pressure uses the wave frequency, no speed term)."""
    table = load_tables(small_table_path) if which.startswith("small") else long_wave_table
    ref = strip_froude_krylov(ship, table)
    got = table.F1_fk[0][..., [SWAY, HEAVE, PITCH, YAW]]
    for j, name in enumerate(("sway", "heave", "pitch", "yaw")):
        assert close(got[..., j], ref[..., j], 1e-9), name
    # the diffraction part is not negligible: the total F1 differs from F1_fk by more than rounding
    assert np.abs(table.F1[0, :, :, HEAVE] - table.F1_fk[0, :, :, HEAVE]).max() > 1e-2 * np.abs(ref[..., 1]).max()


def test_long_wave_limit(ship, long_wave_table):
    """lambda/L -> infinity: F_FK,heave -> -rho g A_wp (the hydrostatic force of the raised waterline, heave axis
    down) with a first-order error nu * volume / A_wp (e^{-nu z} ~ 1 - nu z over the hull; beam seas, where the
    wave is uniform along the ship), and the diffraction part vanishes relative to it."""
    t = long_wave_table
    rho, g = ship.rho, ship.g
    hs = ship.hydrostatics
    nu = t.omega**2 / g
    lam = 2 * math.pi / nu / ship.lpp
    order = np.argsort(-lam)  # longest first
    for c, chi in enumerate(t.chi_deg):
        fk = t.F1_fk[0, c, order, HEAVE]
        fd = t.F1[0, c, order, HEAVE] - fk
        err = np.abs(fk / (-rho * g * hs.awp) - 1.0)
        ratio = np.abs(fd / fk)
        assert lam[order][0] == pytest.approx(100.0)
        assert err[0] < 4e-3 and np.all(np.diff(err[:4]) > 0), (chi, err)        # -> 0 like nu
        assert err[1] / err[0] > 2.5, (chi, err)                                  # lambda 30 -> 100: ~ 3.3
        assert ratio[0] < 0.02 and np.all(np.diff(ratio[:4]) > 0), (chi, ratio)  # diffraction / FK -> 0
        assert ratio[1] / ratio[0] > 2.0, (chi, ratio)
        if chi == 90.0:
            first_order = nu[order][0] * hs.volume / hs.awp
            assert err[0] == pytest.approx(first_order, rel=0.05)


def test_head_and_following_seas_lateral_froude_krylov_vanishes(long_wave_table, small_table_path, ship):
    """A hull symmetric about its centre plane in head (chi 0) and following (180) seas: no Froude-Krylov sway
    force, roll or yaw moment (compared with the heave force and the heave force times the length)."""
    for t in (long_wave_table, load_tables(small_table_path)):
        for chi in (0.0, 180.0):
            c = list(t.chi_deg).index(chi)
            fk = t.F1_fk[0, c]
            scale = np.abs(fk[:, HEAVE]).max()
            assert np.abs(fk[:, SWAY]).max() <= 1e-12 * scale
            assert np.abs(fk[:, [ROLL, YAW]]).max() <= 1e-12 * scale * ship.lpp
            assert np.abs(fk[:, HEAVE]).min() > 1e-3 * scale  # and the vertical one does not


def test_format_version_2_and_the_froude_krylov_member_is_checked(long_wave_table, tmp_path):
    """Version 2 is written; F1_fk is validated like F1 (shape, finiteness); a version-2 file without it and an
    unknown version are refused naming the member or the version; a version-1 file without it loads."""
    t = long_wave_table
    assert t.metadata["format_version"] == 2 and t.has_excitation_parts
    fk, fd = t.excitation_parts(0.0)
    assert np.array_equal(fk, t.F1_fk[0]) and np.allclose(fk + fd, t.F1[0], rtol=1e-14, atol=0)

    def write(name, **change):
        d = dict(t.arrays)
        meta = dict(t.metadata)
        if "version" in change:
            meta["format_version"] = change.pop("version")
        for k, v in change.items():
            if v is None:
                d.pop(k)
            else:
                d[k] = v
        d["metadata"] = np.array(json.dumps(meta))
        p = tmp_path / name
        np.savez(p, **d)
        return str(p)

    bad = t.F1_fk.copy()
    bad[0, 1, 2, 3] = np.nan
    with pytest.raises(TableError, match="'F1_fk' contains NaN"):
        load_tables(write("nan.npz", F1_fk=bad))
    with pytest.raises(TableError, match="member 'F1_fk' has shape"):
        load_tables(write("shape.npz", F1_fk=t.F1_fk[..., :4]))
    with pytest.raises(TableError, match=r"missing arrays \['F1_fk'\].*format version 2"):
        load_tables(write("missing.npz", F1_fk=None))
    with pytest.raises(TableError, match="format version 3 is not supported"):
        load_tables(write("v3.npz", version=3))
    old = load_tables(write("v1.npz", version=1, F1_fk=None))
    assert not old.has_excitation_parts and np.array_equal(old.F1, t.F1)
