"""Semicircle heave and sway added mass and damping against Ursell's multipole solution
(hydro/verification/ursell.py, an independent method: wave source/dipole + wave-free multipoles + corner functions,
converged to ~1e-10; tested in tests/test_ursell_oracle.py)."""

import numpy as np

from hydro.section.geometry import semicircle
from hydro.section.solver import SectionSolver
from hydro.verification import ursell


def _errors(n_panels, kr, n_lid=None):
    s = SectionSolver(semicircle(1.0), n_panels=n_panels, rho=1.0, g=1.0, n_lid=n_lid)
    res = [s.solve(np.sqrt(k)) for k in kr]
    bem = {
        "a33": np.array([r.added_mass[1, 1] for r in res]),
        "b33": np.array([r.damping[1, 1] / r.omega for r in res]),
        "a22": np.array([r.added_mass[0, 0] for r in res]),
        "b22": np.array([r.damping[0, 0] / r.omega for r in res]),
    }
    a33, b33 = ursell.semicircle_heave(kr)
    a22, b22 = ursell.semicircle_sway(kr)
    ref = {"a33": a33, "b33": b33, "a22": a22, "b22": b22}
    return {k: np.abs(bem[k] / ref[k] - 1) for k in bem}


KR_LOW = np.round(np.arange(0.05, 3.0001, 0.05), 10)
KR_HIGH = np.round(np.arange(3.05, 5.0001, 0.05), 10)


def test_default_discretisation_within_half_a_percent_up_to_kr3():
    """At the default 40 panels within 0.5 % for K R = 0.05-3.0 (through the irregular frequency 1.82)."""
    err = _errors(40, KR_LOW)
    for k, e in err.items():
        assert e.max() < 5e-3, (k, KR_LOW[np.argmax(e)], e.max())


def test_smooth_and_accurate_up_to_kr5():
    """Through the sway irregular frequency (3.25) to K R = 5: within 0.5 % at 80 panels."""
    err = _errors(80, KR_HIGH)
    for k, e in err.items():
        assert e.max() < 5e-3, (k, KR_HIGH[np.argmax(e)], e.max())


def test_second_order_convergence():
    kr = np.array([0.25, 0.75, 1.25, 2.25])
    e40 = _errors(40, kr)
    e80 = _errors(80, kr)
    for k in e40:
        ratio = e40[k].max() / e80[k].max()
        assert 3.0 < ratio < 5.5, (k, ratio)


def test_without_irregular_frequency_removal_the_heave_result_is_wrong_near_kr_1_82():
    err_plain = _errors(40, np.array([1.82]), n_lid=0)
    err_fixed = _errors(40, np.array([1.82]))
    assert max(err_plain["a33"].max(), err_plain["b33"].max()) > 0.05
    assert max(err_fixed["a33"].max(), err_fixed["b33"].max()) < 5e-3
