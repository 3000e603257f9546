"""Panel convergence of the O(tau) section parts at the default discretisation (docs/theory/drift_section.md,
"Convergence"): the section database Richardson-extrapolates them from n and n/1.5 panels (error ~ n^-2)."""

import numpy as np
import pytest

from hydro.section.geometry import lewis_form, semicircle
from hydro.section.solver import SectionSolver
from hydro.strip.strip_theory import SectionDatabase, StripSections, panels_for_section, richardson


def _converged(contour, K):
    """O(tau) parts (c_tau0, c_tau0 potential, c_tau1) extrapolated from 80 and 160 panels: within 0.02 % of the
    independent direct finite-tau solution for the semicircle (tests/oracles/drift_direct.py; the acid test in
    tests/test_drift_section.py holds it to 1 %)."""
    out = []
    for n in (80, 160):
        d = SectionSolver(contour, n, rho=1.0, g=1.0).solve(np.sqrt(K), drift=True).drift
        out.append(np.stack([d.radiation_tau0, d.radiation_potential_tau0, d.radiation_tau1]))
    return richardson(out[1], out[0], 160, 80)


def _database(contour, omegas, extrapolate):
    sections = StripSections(np.array([-1.0, 0.0, 1.0]), (contour, contour, contour))
    return SectionDatabase(sections, omegas, rho=1.0, g=1.0, workers=1, drift=True, drift_extrapolation=extrapolate)


@pytest.mark.parametrize("contour,krs", [(semicircle(1.0), (0.25, 0.5, 0.75, 1.0, 1.5)),
                                         (lewis_form(2.0, 1.0, 0.8), (0.25, 0.75, 1.5, 2.5))],
                         ids=["semicircle", "lewis"])
def test_default_database_converges_the_o_tau_parts_to_one_percent(contour, krs):
    """Every O(tau) sectional coefficient (entries above 1e-3 of the largest; the others vanish by symmetry) of the
    default database (panels_for_section: 30 panels here) within 1 % of its converged value at every K b of the
    grid; without the extrapolation the semicircle's sway-heave coupling c_tau0[0, 1] is 4-10 % off."""
    b = contour.half_breadth
    K = np.array(krs) / b
    omegas = np.sqrt(np.r_[0.5 * K[0], K, 1.2 * K[-1]])  # database grid: the test frequencies are grid points
    db = _database(contour, omegas, True)
    n = db.panel_counts[0]
    assert n == panels_for_section(contour, omegas[-1] ** 2)
    worst = 0.0
    for k, Kk in enumerate(K):
        ref = _converged(contour, Kk)
        got = db.drift_coefficients[1, k + 1]
        big = np.abs(ref) > 1e-3 * np.abs(ref).max()
        err = np.abs(got - ref)[big] / np.abs(ref)[big]
        assert np.all(err < 0.01), (Kk * b, err.max())
        worst = max(worst, err.max())
    print(f"{contour.name}: {n} panels, largest error of the O(tau) parts {100 * worst:.2f} %")
    if contour.name.startswith("semicircle"):
        plain = _database(contour, omegas, False)
        k1 = list(krs).index(1.0) + 1
        ref = _converged(contour, 1.0)
        e = abs(plain.drift_coefficients[1, k1, 0, 0, 1] - ref[0, 0, 1]) / abs(ref[0, 0, 1])
        assert e > 0.03       # the plain default is not converged: the extrapolation is needed
