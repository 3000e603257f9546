"""The 2D free-surface Green function (paper eqs. 19-22): free-surface condition, Laplace, symmetry, far field,
derivatives, the E1 form against direct quadrature of the principal-value integral, and exact panel integrals."""

import numpy as np
import pytest
from scipy import integrate
from scipy.special import exp1

from hydro.section.geometry import semicircle, rectangle
from hydro.section.green import green_function, green_gradient, panel_influence, wave_function_S

RNG = np.random.default_rng(20261213)


def _points(n=40):
    y = RNG.uniform(-3, 3, n)
    z = RNG.uniform(0.05, 3, n)
    eta = RNG.uniform(-3, 3, n)
    zeta = RNG.uniform(0.05, 3, n)
    return y, z, eta, zeta


@pytest.mark.parametrize("K", [0.05, 0.7, 2.0, 9.0])
def test_free_surface_condition_eq22(K):
    """K G + dG/dzeta = 0 for the source on zeta = 0 (analytic gradient and a one-sided finite difference)."""
    y, z, eta, _ = _points()
    zeta = np.zeros_like(y)
    g = green_function(y, z, eta, zeta, K)
    _, g_zeta = green_gradient(y, z, eta, zeta, K)
    scale = np.abs(g) + np.abs(g_zeta) / K
    assert np.max(np.abs(K * g + g_zeta) / scale) < 1e-12
    h = 1e-5
    fd = (-3 * g + 4 * green_function(y, z, eta, zeta + h, K) - green_function(y, z, eta, zeta + 2 * h, K)) / (2 * h)
    assert np.max(np.abs(K * g + fd) / scale) < 1e-6


@pytest.mark.parametrize("K", [0.3, 1.0, 4.0])
def test_laplace_equation_by_finite_differences(K):
    y, z, eta, zeta = _points()
    keep = np.hypot(y - eta, z - zeta) > 0.3
    y, z, eta, zeta = y[keep], z[keep], eta[keep], zeta[keep]
    h = 1e-3
    g0 = green_function(y, z, eta, zeta, K)
    lap = (green_function(y + h, z, eta, zeta, K) + green_function(y - h, z, eta, zeta, K)
           + green_function(y, z + h, eta, zeta, K) + green_function(y, z - h, eta, zeta, K) - 4 * g0) / h**2
    # second derivatives of G are O(1/r^2 + K^2); the five-point stencil error is O(h^2 * 4th derivatives)
    scale = 1 / np.hypot(y - eta, z - zeta) ** 2 + K**2
    assert np.max(np.abs(lap) / scale) < 1e-4


def test_symmetry_in_P_and_Q():
    y, z, eta, zeta = _points()
    for K in (0.2, 1.5, 6.0):
        a = green_function(y, z, eta, zeta, K)
        b = green_function(eta, zeta, y, z, K)
        assert np.max(np.abs(a - b)) < 1e-13 * np.max(np.abs(a))


@pytest.mark.parametrize("K", [0.5, 2.0])
def test_outgoing_far_field(K):
    """G -> i e^{-K(z+zeta)} e^{-iK|y-eta|} (outgoing for exp(i omega t)); the remainder decays like 1/(K X)^2."""
    z, zeta, eta = 0.4, 0.9, 0.3
    errs = []
    for KX in (100.0, 400.0):
        for sgn in (+1, -1):
            y = eta + sgn * KX / K
            g = green_function(y, z, eta, zeta, K)
            far = 1j * np.exp(-K * (z + zeta)) * np.exp(-1j * K * abs(y - eta))
            errs.append(abs(g - far))
    assert max(errs) < 2e-4
    assert errs[2] < errs[0] / 8  # quadratic decay of the local part


@pytest.mark.parametrize("K", [0.3, 2.5])
def test_gradient_matches_finite_differences(K):
    y, z, eta, zeta = _points(20)
    h = 1e-6
    ge, gz = green_gradient(y, z, eta, zeta, K, wrt="source")
    fe = (green_function(y, z, eta + h, zeta, K) - green_function(y, z, eta - h, zeta, K)) / (2 * h)
    fz = (green_function(y, z, eta, zeta + h, K) - green_function(y, z, eta, zeta - h, K)) / (2 * h)
    gy, gzz = green_gradient(y, z, eta, zeta, K, wrt="field")
    fy = (green_function(y + h, z, eta, zeta, K) - green_function(y - h, z, eta, zeta, K)) / (2 * h)
    fzz = (green_function(y, z + h, eta, zeta, K) - green_function(y, z - h, eta, zeta, K)) / (2 * h)
    for a, b in ((ge, fe), (gz, fz), (gy, fy), (gzz, fzz)):
        assert np.max(np.abs(a - b) / (np.abs(a) + 1e-3)) < 1e-6


def test_wave_term_equals_principal_value_integral():
    """Re S(Z) = PV int_0^inf e^{-kY} cos(kX)/(k-K) dk, computed independently by Cauchy-weighted quadrature."""
    for K, X, Y in [(1.0, 0.0, 0.5), (1.0, 0.7, 0.2), (2.0, -1.3, 1.1), (0.4, 2.5, 0.05), (3.0, 0.2, 0.02)]:
        Z = K * (Y + 1j * abs(X))
        f = lambda k: np.exp(-k * Y) * np.cos(k * X)
        pv, _ = integrate.quad(f, 0, 2 * K, weight="cauchy", wvar=K, limit=400)
        tail, _ = integrate.quad(lambda k: f(k) / (k - K), 2 * K, np.inf, limit=400)
        ref = pv + tail
        assert abs(wave_function_S(Z).real - ref) < 1e-7 * max(1, abs(ref)), (K, X, Y)


def test_paper_form_eq20_with_scipy_e1():
    """G equals (1/2pi)[ln(r/r1) - 2 F_C], F_C = Re[e^{-Z} E1(-Z)] - i pi e^{-Z} (eq. 20), with E1(-Z) on the
    principal branch and -Z taken just below the cut when y = eta."""
    y, z, eta, zeta = _points()
    y[:5] = eta[:5]  # on the vertical through the source: -Z on the negative real axis
    K = 1.3
    Z = K * ((z + zeta) + 1j * np.abs(y - eta))
    mz = -Z
    mz = mz.real + 1j * np.where(mz.imag == 0, -0.0, mz.imag)
    FC = (np.exp(-Z) * exp1(mz)).real - 1j * np.pi * np.exp(-Z)
    r = np.hypot(y - eta, z - zeta)
    r1 = np.hypot(y - eta, z + zeta)
    paper = (np.log(r / r1) - 2 * FC) / (2 * np.pi)
    assert np.max(np.abs(paper - green_function(y, z, eta, zeta, K))) < 1e-12


@pytest.mark.parametrize("K", [0.05, 1.3, 8.0])
@pytest.mark.parametrize("shape", ["semicircle", "rectangle"])
def test_panel_integrals_match_quadrature(K, shape):
    """The exact (complex-antiderivative) panel integrals of G and dG/dn against 400-point Gauss quadrature."""
    p = (semicircle(1.0) if shape == "semicircle" else rectangle(2.0, 1.0)).panels(16)
    my, mz = p.midpoints
    py = np.array([my[3] + 0.05, 0.3, 0.2, my[7], 0.5])
    pz = np.array([mz[3] + 0.1, 1.5, 0.0, mz[7] + 0.02, 0.0])
    Gm, Dm = panel_influence(py, pz, p, K)
    x, w = np.polynomial.legendre.leggauss(400)
    t = 0.5 * (x + 1)
    ny, nz = p.normals
    for j in range(p.n):
        qy = p.ya[j] + t * (p.yb[j] - p.ya[j])
        qz = p.za[j] + t * (p.zb[j] - p.za[j])
        ww = 0.5 * w * p.length[j]
        for i in range(len(py)):
            g = green_function(py[i], pz[i], qy, qz, K)
            ge, gz = green_gradient(py[i], pz[i], qy, qz, K)
            assert abs(np.sum(g * ww) - Gm[i, j]) < 1e-10
            assert abs(np.sum((ge * ny[j] + gz * nz[j]) * ww) - Dm[i, j]) < 1e-10
