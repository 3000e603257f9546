"""Forward-speed strip theory and the zero-drift motions on an analytic (Wigley-like) hull: symmetry, speed
reversal, the STF closed forms, long-wave limits, head-sea lateral motions, interpolation and convergence."""

import numpy as np
import pytest

from hydro.section.geometry import SectionContour
from hydro.strip.motions import RigidBody, solve_motions
from hydro.section.solver import SectionSolver
from hydro.strip.strip_theory import SectionDatabase, StripModel, StripSections

RHO, G = 1025.0, 9.81
L, BEAM, T = 100.0, 12.0, 5.0


def wigley_sections(n_stations=21, n_points=31):
    """Sections y = b(x) (1 - (z/T)^2) with b(x) = B/2 (1 - (2x/L)^2); the end stations are dry (zero beam)."""
    xs = np.linspace(-L / 2, L / 2, n_stations)
    cons = []
    for x in xs:
        b = 0.5 * BEAM * (1 - (2 * x / L) ** 2)
        if b < 1e-6:
            cons.append(None)
            continue
        z = np.linspace(T, 0, n_points)
        cons.append(SectionContour(b * (1 - (z / T) ** 2), z, symmetric=True, name=f"x={x:.2f}"))
    return StripSections(xs, tuple(cons))


@pytest.fixture(scope="module")
def database():
    return SectionDatabase(wigley_sections(), np.geomspace(0.03, 2.2, 50), rho=RHO, g=G, workers=1)


def hydrostatics(secs):
    w = secs.weights
    area = np.array([c.area if c else 0 for c in secs.contours])
    b = np.array([c.half_breadth if c else 0 for c in secs.contours])
    zc = np.array([c.centroid[1] if c else 0 for c in secs.contours])
    vol = np.sum(w * area)
    z_b = np.sum(w * area * zc) / vol
    return vol, z_b, b, w


def restoring_and_body(secs, z_g=0.0):
    vol, z_b, b, w = hydrostatics(secs)
    x = secs.x
    C = np.zeros((5, 5))
    C[1, 1] = RHO * G * np.sum(w * 2 * b)
    C[1, 3] = C[3, 1] = -RHO * G * np.sum(w * 2 * b * x)
    C[3, 3] = RHO * G * (np.sum(w * 2 * b * x**2) + vol * (z_g - z_b))
    C[2, 2] = RHO * G * (np.sum(w * (2 / 3) * b**3) + vol * (z_g - z_b))  # rho g nabla GM_T, consistent geometry
    body = RigidBody(RHO * vol, 0.0, z_g, 0.35 * BEAM, 0.25 * L, 0.25 * L)
    return C, body


def test_zero_speed_matrices_are_symmetric(database):
    A, B = StripModel(database, 0.0).radiation(np.array([0.4, 0.9, 1.5]))
    for M in (A, B):
        scale = np.abs(M).max(axis=(1, 2))[:, None, None]
        assert np.max(np.abs(M - M.transpose(0, 2, 1)) / scale) < 1e-12


def test_speed_reversal_relations(database):
    """Timman-Newman for strip theory: A_jk(U) = A_kj(-U), B_jk(U) = B_kj(-U)."""
    w = np.array([0.5, 1.1])
    Ap, Bp = StripModel(database, 6.0).radiation(w)
    Am, Bm = StripModel(database, -6.0).radiation(w)
    for P, Mm in ((Ap, Am), (Bp, Bm)):
        scale = np.abs(P).max()
        assert np.max(np.abs(P - Mm.transpose(0, 2, 1))) < 1e-10 * scale
    assert abs(Ap[0, 1, 3] - Ap[0, 3, 1]) > 1e-3 * abs(Ap[0, 3, 3]) / L  # and speed does break the symmetry


def test_matrix_form_reproduces_stf_closed_forms(database):
    """Heave-pitch from the matrix formulation against STF's closed forms (no end terms), from the section
    coefficients integrated separately."""
    U = 5.0
    w = 0.8
    m = StripModel(database, U)
    A, B = m.radiation(np.array([w]))
    c = database.coefficient(np.array([w]))[:, 0]  # (n_sections, 3, 3)
    a33, b33 = c[:, 1, 1].real, -w * c[:, 1, 1].imag
    x, wt = database.sections.x, database.sections.weights
    A0, B0 = np.sum(wt * a33), np.sum(wt * b33)
    A1, B1 = np.sum(wt * x * a33), np.sum(wt * x * b33)
    A2, B2 = np.sum(wt * x**2 * a33), np.sum(wt * x**2 * b33)
    stf = {
        (1, 1): (A0, B0),
        (1, 3): (-A1 - U / w**2 * B0, -B1 + U * A0),
        (3, 1): (-A1 + U / w**2 * B0, -B1 - U * A0),
        (3, 3): (A2 + U**2 / w**2 * A0, B2 + U**2 / w**2 * B0),
    }
    for (i, j), (a_ref, b_ref) in stf.items():
        assert A[0, i, j] == pytest.approx(a_ref, rel=1e-10)
        assert B[0, i, j] == pytest.approx(b_ref, rel=1e-10)


@pytest.mark.parametrize("U", [0.0, 4.0])
def test_long_wave_limits(database, U):
    """Head seas: heave/ha -> 1, pitch/(nu ha) -> 1; beam seas: heave -> 1, sway -> 1, roll/(nu ha) -> 1 (with the
    roll restoring consistent with the hull geometry). Pitch tends to 1 only within 1.5 %: strip theory has no
    longitudinal (n1) pressure force, whose lever z_B balances the rho g nabla (z_G - z_B) part of C55."""
    secs = database.sections
    C, body = restoring_and_body(secs)
    model = StripModel(database, U)
    lam = np.array([40.0, 80.0]) * L
    om = np.sqrt(2 * np.pi * G / lam)
    head = solve_motions(model, body, C, om, 0.0).nondimensional_amplitudes()
    beam = solve_motions(model, body, C, om, np.pi / 2).nondimensional_amplitudes()
    for r in (head, beam):
        assert np.all(np.abs(r[:, 1] - 1) < 0.01)
    assert np.all(np.abs(head[:, 3] - 1) < 0.02)
    assert np.all(np.abs(beam[:, 0] - 1) < 0.02)
    # roll approaches the wave slope as (omega/omega_roll)^2 -> 0: closer at the longer wave
    assert abs(beam[1, 2] - 1) < abs(beam[0, 2] - 1) < 0.1


def test_head_seas_no_lateral_motion_at_zero_drift(database):
    C, body = restoring_and_body(database.sections)
    om = np.sqrt(2 * np.pi * G / (np.array([0.5, 1.0, 1.5]) * L))
    r = solve_motions(StripModel(database, 5.0), body, C, om, 0.0)
    assert np.max(np.abs(r.xi[:, [0, 2, 4]])) < 1e-10 * np.max(np.abs(r.xi[:, [1, 3]]))


def test_excitation_from_the_starboard_panels_equals_all_panels(database):
    """Mirror-symmetric sections: StripModel.excitation integrates the incident wave over the starboard panels and
    takes the port ones as their conjugates (n_4 odd); against the integration over every panel (the database's
    mirror flags cleared), every force to 1e-14 of its own size, in oblique waves at speed."""
    model = StripModel(database, 5.0)
    assert all(database._mirror_half[k] for k in database._wet)
    om = np.repeat(np.sqrt(2 * np.pi * G / (np.array([0.4, 1.0, 2.5]) * L)), 4)
    chi = np.tile(np.radians([30.0, 90.0, 135.0, 180.0]), 3)
    F, F_fk, _ = model.excitation(om, chi)
    half = dict(database._mirror_half)
    try:
        database._mirror_half = {k: 0 for k in half}
        F_all, F_fk_all, _ = model.excitation(om, chi)
    finally:
        database._mirror_half = half
    for a, b in ((F, F_all), (F_fk, F_fk_all)):
        assert np.all(np.abs(a - b) <= 1e-14 * np.abs(b).max(axis=0))


def test_interpolated_coefficients_match_a_direct_solve(database):
    """The database splines against a 2D solve at an off-grid frequency: <= 0.1 % on the main coefficients."""
    k = 10
    contour = database.sections.contours[k]
    s = SectionSolver(contour, n_panels=database.panel_counts[k - int(np.flatnonzero(database.sections.wet)[0])],
                      rho=RHO, g=G)
    for w in (0.333, 0.777, 1.555):
        r = s.solve(w)
        c = database.coefficient(np.array([w]))[k, 0]
        assert abs(c[1, 1].real / r.added_mass[1, 1] - 1) < 1e-3
        assert abs(-w * c[1, 1].imag / r.damping[1, 1] - 1) < 1e-3
        assert abs(c[0, 0].real / r.added_mass[0, 0] - 1) < 1e-3


def test_convergence_with_stations():
    """Heave and pitch RAOs with 11, 21 and 41 stations: the differences fall with the station spacing."""
    om = np.sqrt(2 * np.pi * G / (np.array([0.8, 1.2]) * L))
    res = []
    for n in (11, 21, 41):
        secs = wigley_sections(n)
        db = SectionDatabase(secs, np.linspace(0.8, 1.3, 10), rho=RHO, g=G, workers=1)
        C, body = restoring_and_body(secs)
        res.append(solve_motions(StripModel(db, 4.0), body, C, om, 0.0).nondimensional_amplitudes()[:, [1, 3]])
    d1 = np.abs(res[1] - res[0]).max()
    d2 = np.abs(res[2] - res[1]).max()
    assert d2 < d1 / 2.5 and d2 < 0.01


def test_bad_input():
    with pytest.raises(ValueError):
        StripModel.__init__(StripModel.__new__(StripModel), None, float("nan"))
    secs = wigley_sections(7)
    db = SectionDatabase(secs, np.geomspace(0.3, 1.0, 8), workers=1)
    with pytest.raises(ValueError, match="range"):
        db.coefficient(np.array([2.0]))
