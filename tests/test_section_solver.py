"""The zero-speed 2D section solver: energy, Haskind and reciprocity relations, limits, irregular frequencies."""

import numpy as np
import pytest

from hydro.section.geometry import SectionContour, lewis_form, rectangle, semicircle
from hydro.section.solver import SectionSolver


def bulb_section():
    """A bow-like section wider below the waterline than at it (cf. S-175 stations 19-19.5)."""
    y = np.array([0.0, 0.8, 1.3, 1.3, 0.8, 0.5])
    z = np.array([3.0, 2.9, 2.3, 1.6, 1.0, 0.0])
    return SectionContour(y, z, symmetric=True, name="bulb")


def asymmetric_section():
    th = np.linspace(0, np.pi, 301)
    y = np.cos(th) + 0.35 * np.sin(th) ** 3
    z = 0.8 * np.sin(th) * (1 + 0.3 * np.cos(th))
    y[0], y[-1] = 1.0, -1.0
    return SectionContour(y, z, symmetric=False, name="asymmetric")


SHAPES = {
    "semicircle": semicircle(1.0),
    "rectangle": rectangle(2.0, 1.0),
    "lewis": lewis_form(2.0, 1.0, 0.8),
    "bulb": bulb_section(),
    "asymmetric": asymmetric_section(),
}

# Constant panels converge at second order (docs/theory/section_solver.md, convergence study). The panel count
# is scaled with the girth so that every shape has the resolution of a 60-panel semicircle per wavelength
# (kb is K times the waterline half-breadth b, and the bulb's girth is 18 b). At that resolution the relations
# below close to 0.05-0.7 %; the tolerance is 1 %.
N_PANELS = 60
REL_TOL = 1e-2


def _panels_for(contour):
    return int(round(N_PANELS * max(1.0, contour.girth / (np.pi * contour.half_breadth))))


def _solver(name, **kw):
    c = SHAPES[name]
    return SectionSolver(c, n_panels=_panels_for(c), rho=1025.0, g=9.81, roll_centre_z=0.0, **kw)


def _omega(solver, kb):
    return np.sqrt(kb * 9.81 / solver.panels.half_breadth)


@pytest.mark.parametrize("name", list(SHAPES))
@pytest.mark.parametrize("kb", [0.3, 1.0, 2.2])
def test_energy_relation(name, kb):
    """b_jj from the pressure integral equals rho g^2/omega^3 (A+^2 + A-^2)/2 from the radiated waves."""
    s = _solver(name)
    r = s.solve(_omega(s, kb))
    b_pressure = np.diag(r.damping)
    amp = r.wave_amplitude_ratio()  # A/xi on each side
    b_waves = r.rho * r.g**2 / r.omega**3 * 0.5 * (amp[0] ** 2 + amp[1] ** 2)
    assert np.allclose(b_waves, r.damping_from_far_field(), rtol=1e-12)
    big = b_pressure > 1e-3 * b_pressure.max()
    assert np.all(np.abs(b_waves[big] / b_pressure[big] - 1) < REL_TOL), (b_waves, b_pressure)


@pytest.mark.parametrize("name", list(SHAPES))
@pytest.mark.parametrize("kb", [0.3, 1.0, 2.2])
def test_haskind_relation(name, kb):
    """Diffraction force from the scattering potential equals the Haskind form from the radiation potentials."""
    s = _solver(name)
    K = _omega(s, kb) ** 2 / 9.81
    waves = [(K, K), (K, -K), (K, K * np.sin(np.radians(30)))]
    r = s.solve(_omega(s, kb), waves=waves)
    scale = np.abs(r.excitation).max(axis=1, keepdims=True)
    assert np.max(np.abs(r.diffraction - r.diffraction_haskind) / scale) < REL_TOL


@pytest.mark.parametrize("name", list(SHAPES))
@pytest.mark.parametrize("kb", [0.3, 1.0, 2.2])
def test_reciprocity(name, kb):
    s = _solver(name)
    r = s.solve(_omega(s, kb))
    for M in (r.added_mass, r.damping):
        scale = np.sqrt(np.abs(np.outer(np.diag(M), np.diag(M)))) + 1e-12 * np.abs(M).max()
        assert np.max(np.abs(M - M.T) / scale) < REL_TOL
    if name != "asymmetric":  # symmetric section: sway and heave decouple exactly
        for M in (r.added_mass, r.damping):
            assert abs(M[0, 1]) + abs(M[1, 2]) < 1e-9 * abs(M).max()
    else:  # asymmetric section: they do not
        assert abs(r.added_mass[0, 1]) > 1e-3 * abs(r.added_mass).max()


def test_asymmetric_section_waves_from_either_side_differ_and_mirror_symmetry_holds():
    """Mirror image of an asymmetric section: beam waves from the other side give the mirrored forces."""
    c = asymmetric_section()
    fy, fz = c.full_polyline()
    mirrored = SectionContour(-fy, fz, symmetric=False, name="mirrored")
    s1 = SectionSolver(c, n_panels=_panels_for(c))
    s2 = SectionSolver(mirrored, n_panels=_panels_for(c))
    omega = 2.0
    K = omega**2 / 9.81
    r1 = s1.solve(omega, waves=[(K, K)])
    r2 = s2.solve(omega, waves=[(K, -K)])
    sign = np.array([-1, 1, -1])  # sway and roll change sign under y -> -y
    assert np.allclose(r1.excitation[0], sign * r2.excitation[0], rtol=1e-6, atol=1e-9 * abs(r1.excitation).max())
    assert abs(r1.excitation[0, 0] - (-r1.excitation[0, 0])) > 0  # not trivially zero


def test_semicircle_infinite_frequency_limit():
    """a33 -> rho pi R^2 / 2 as omega -> inf (phi = 0 on the free surface), and the finite-frequency values approach it."""
    s = SectionSolver(semicircle(1.0), n_panels=80, rho=1.0, g=1.0)
    a_inf = s.infinite_frequency_added_mass()
    assert a_inf[1, 1] == pytest.approx(np.pi / 2, rel=5e-4)
    gaps = [abs(s.solve(np.sqrt(kr)).added_mass[1, 1] - a_inf[1, 1]) for kr in (10.0, 40.0, 160.0)]
    assert gaps[0] > gaps[1] > gaps[2]
    assert gaps[2] < 0.01 * a_inf[1, 1]


def test_heave_exciting_force_long_wave_limit():
    """For K b -> 0 the heave exciting force per unit amplitude tends to the hydrostatic rho g (2b)."""
    s = SectionSolver(semicircle(1.0), n_panels=40, rho=1025.0, g=9.81)
    omega = np.sqrt(0.002 * 9.81)
    r = s.solve(omega, waves="beam")
    assert abs(r.excitation[0, 1]) / (1025.0 * 9.81 * 2.0) == pytest.approx(1.0, abs=0.01)


def _coeff_curve(solver, kbs, mode, what):
    out = []
    for kb in kbs:
        r = solver.solve(_omega(solver, kb))
        out.append(r.added_mass[mode, mode] if what == "a" else r.damping[mode, mode] / r.omega)
    return np.array(out)


def _spike(values):
    """Deviation of the middle value from the mean of its neighbours (a smooth curve has a small one)."""
    return abs(values[1] - 0.5 * (values[0] + values[2])) / abs(values[1])


@pytest.mark.parametrize(
    "name,mode,kb0",
    [
        ("semicircle", 1, 1.8204),  # heave, first symmetric irregular frequency of the semicircle
        ("semicircle", 0, 3.2534),  # sway, first antisymmetric one
        ("rectangle", 1, None),     # heave, K = (pi/B) coth(pi T/B)
    ],
)
def test_irregular_frequencies_are_removed(name, mode, kb0):
    if kb0 is None:
        B, T = 2.0, 1.0
        kb0 = (np.pi / B) / np.tanh(np.pi * T / B) * (B / 2)
    # locate the irregular frequency of this discretisation: the spike of the solution without removal
    plain = SectionSolver(SHAPES[name], n_panels=40, n_lid=0)
    fine = np.linspace(kb0 * 0.99, kb0 * 1.01, 41)
    vals = _coeff_curve(plain, fine, mode, "a")
    k = int(np.argmax(np.abs(np.gradient(vals))))
    kb_irr = fine[k]
    d = 0.004 * kb0
    kbs = [kb_irr - d, kb_irr, kb_irr + d]
    without = max(_spike(_coeff_curve(plain, kbs, mode, w)) for w in "ab")
    fixed = SectionSolver(SHAPES[name], n_panels=40)
    with_removal = max(_spike(_coeff_curve(fixed, kbs, mode, w)) for w in "ab")
    assert without > 0.05  # the plain method really breaks here ...
    assert with_removal < 2e-3  # ... and the extended boundary condition keeps the curve smooth


def test_bad_frequency_and_waves_are_refused():
    s = SectionSolver(semicircle(1.0), n_panels=20)
    for bad in (0.0, -1.0, np.nan, np.inf):
        with pytest.raises(ValueError, match="omega"):
            s.solve(bad)
    with pytest.raises(ValueError, match="waves"):
        s.solve(1.0, waves=[(np.nan, 0.0)])
