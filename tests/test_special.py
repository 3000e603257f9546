"""Tests of hydro.section.special.exp1_scaled, E(u) = exp(u) E1(u), against mpmath.

Run:  PYTHONPATH=. python3 -m pytest -q tests/test_special.py
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

mp = pytest.importorskip("mpmath")

from hydro.section import special
from hydro.section.special import exp1_scaled

#: The requirement is 1e-12.  The implementation is held to 1e-14 (its measured
#: worst case is 3.3e-15) so that accuracy regressions show up here.
RTOL = 1e-14

mp.mp.dps = 30


def _ref_scalar(u: complex) -> complex:
    """exp(u) E1(u) in 30-digit arithmetic; on the cut the signed zero picks the side."""
    if u.imag == 0.0 and u.real < 0.0:
        x = mp.mpf(-u.real)
        lower = math.copysign(1.0, u.imag) < 0.0
        e1 = -mp.ei(x) + (1j * mp.pi if lower else -1j * mp.pi)
        return complex(mp.exp(-x) * e1)
    z = mp.mpc(u.real, u.imag)
    return complex(mp.exp(z) * mp.e1(z))


def _ref(u) -> np.ndarray:
    u = np.asarray(u, dtype=complex)
    return np.array([_ref_scalar(complex(v)) for v in u.ravel()]).reshape(u.shape)


def _relerr(u) -> np.ndarray:
    u = np.asarray(u, dtype=complex)
    ref = _ref(u)
    return np.abs(exp1_scaled(u) - ref) / np.abs(ref)


def _assert_accurate(u, rtol=RTOL):
    u = np.asarray(u, dtype=complex).ravel()
    err = _relerr(u)
    i = int(np.argmax(err))
    assert err[i] <= rtol, f"max rel. error {err[i]:.3e} at u = {u[i]!r}"


def _loguniform(rng, lo, hi, n):
    return np.exp(rng.uniform(np.log(lo), np.log(hi), n))


# ---------------------------------------------------------------------------
# accuracy
# ---------------------------------------------------------------------------
@pytest.fixture(params=["separate", "merged"])
def s_path(request, monkeypatch):
    """Run a test with region S in its own pass and riding along in the table pass."""
    monkeypatch.setattr(special, "_SEPARATE_S", -1 if request.param == "separate" else 10**9)
    return request.param


def test_accuracy_random_whole_plane(s_path):
    rng = np.random.default_rng(1)
    n = 1500
    u = _loguniform(rng, 1e-12, 1e4, n) * np.exp(1j * rng.uniform(-np.pi, np.pi, n))
    _assert_accurate(u)


def test_accuracy_caller_left_half_plane(s_path):
    # u = -K(z+zeta) + i K|y-eta| and its mirror: Re u <= 0
    rng = np.random.default_rng(2)
    n = 1000
    r = _loguniform(rng, 1e-3, 50.0, n)
    th = rng.uniform(np.pi / 2, np.pi, n) * rng.choice([-1.0, 1.0], n)
    _assert_accurate(r * np.exp(1j * th))


@pytest.mark.parametrize("side", [+1.0, -1.0])
def test_accuracy_hugging_the_cut(side):
    rng = np.random.default_rng(3 if side > 0 else 4)
    n = 700
    x = _loguniform(rng, 1e-12, 1e4, n)
    d = _loguniform(rng, 1e-300, 0.5, n)           # angular distance from the cut
    u = x * (-np.cos(d) + 1j * side * np.sin(d))        # |Im u| down to 1e-300 |u|
    assert np.all(np.sign(u.imag) == side)
    _assert_accurate(u)


@pytest.mark.parametrize("side", [+1.0, -1.0])
def test_accuracy_on_the_cut(side):
    rng = np.random.default_rng(5)
    x = np.concatenate([_loguniform(rng, 1e-12, 1e4, 300),
                        [0.5, 1.0, 2.0, 10.0, 39.999999, 40.0, 40.000001, 700.0, 1e4]])
    u = np.empty(x.size, complex)
    u.real = -x
    u.imag = 0.0 * side                            # +0.0 or -0.0
    E = exp1_scaled(u)
    ref = _ref(u)
    assert np.max(np.abs(E - ref) / np.abs(ref)) <= RTOL
    # the (possibly tiny) imaginary part -+pi e^-x itself is accurate
    im = -side * np.pi * np.exp(-x)
    ok = im != 0.0
    assert np.max(np.abs(E.imag[ok] - im[ok]) / np.abs(im[ok])) <= 1e-13


def test_accuracy_imaginary_axis():
    rng = np.random.default_rng(6)
    y = _loguniform(rng, 1e-12, 1e4, 400) * rng.choice([-1.0, 1.0], 400)
    _assert_accurate(1j * y)
    _assert_accurate(np.abs(y) * np.exp(1j * (np.pi / 2 + 1e-9)))   # just left of it


@pytest.mark.parametrize("radius", [special.R_SMALL, special.R_CF])
def test_accuracy_straddling_region_boundaries(radius, s_path):
    eps = np.array([0.0, 1e-15, 1e-12, 1e-8, 1e-5, 1e-3, 3e-2])
    scale = np.concatenate([1.0 - eps[1:], 1.0 + eps])
    d = np.array([0.0, 1e-12, 1e-6, 1e-3, 0.05, 0.2])          # from the cut
    th = np.concatenate([np.pi - d, -(np.pi - d),
                         np.linspace(-np.pi, np.pi, 25)])
    u = radius * scale[:, None] * np.exp(1j * th[None, :])
    u[:, 0] = -radius * scale + 0j                             # exactly on the cut
    _assert_accurate(u)


def test_accuracy_table_cell_corners():
    """Points just inside the corners of the Taylor cells, where |u - u0| is largest."""
    tab = special._table()
    nr, ncol = special.N_RING, tab.ncol
    rng = np.random.default_rng(7)
    rings = np.concatenate([[0, 1, nr // 2], np.arange(nr - 3, nr)])
    ring = np.concatenate([np.repeat(rings, ncol), rng.integers(0, nr, 600)])
    col = np.concatenate([np.tile(np.arange(ncol), rings.size), rng.integers(0, ncol, 600)])
    pts = []
    for a in (-1, 1):
        for b in (-1, 1):
            rho = math.log(special.R_SMALL) + (ring + 0.5 + 0.4999 * a) * tab.drho
            th = -np.pi + (col + 0.4999 * b) * tab.dth
            keep = np.abs(th) <= np.pi
            pts.append(np.exp(rho[keep] + 1j * th[keep]))
    _assert_accurate(np.concatenate(pts))


def test_accuracy_tiny_and_huge(s_path):
    rng = np.random.default_rng(8)
    th = rng.uniform(-np.pi, np.pi, 300)
    _assert_accurate(_loguniform(rng, 1e-12, 1e-6, 300) * np.exp(1j * th))
    _assert_accurate(_loguniform(rng, 1e3, 1e4, 300) * np.exp(1j * th))
    # exact end points of the specified domain, several directions
    th = np.array([0.0, 0.5, np.pi / 2, 2.5, np.pi - 1e-6, -3.0])
    _assert_accurate(np.concatenate([1e-12 * np.exp(1j * th), 1e4 * np.exp(1j * th)]))


def test_beyond_domain_finite_and_asymptotic():
    th = np.linspace(-np.pi, np.pi, 9)
    for r in (1e8, 1e30, 1e300):
        u = r * np.exp(1j * th)
        E = exp1_scaled(u)
        assert np.all(np.isfinite(E))
        np.testing.assert_allclose(E * u, 1.0, rtol=2.0 / r + 1e-15)
    u = 1e-200 * np.exp(1j * th[1:-1])
    np.testing.assert_allclose(exp1_scaled(u), -np.euler_gamma - np.log(u), rtol=1e-15)


# ---------------------------------------------------------------------------
# branch
# ---------------------------------------------------------------------------
XS_CUT = [1e-12, 1e-3, 0.3, 0.5, 1.0, 2.5, 10.0, 39.9, 40.0, 55.0, 300.0, 1e4]


@pytest.mark.parametrize("x", XS_CUT)
def test_branch_side_from_signed_zero(x):
    up = exp1_scaled(complex(-x, 0.0))
    lo = exp1_scaled(complex(-x, -0.0))
    pie = np.pi * math.exp(-x)
    # E1(-x + i0) = -Ei(x) - i pi ;  E1(-x - i0) = -Ei(x) + i pi
    assert np.signbit(up.imag) and not np.signbit(lo.imag)
    if pie > 0.0:
        assert up.imag == pytest.approx(-pie, rel=1e-13)
        assert lo.imag == pytest.approx(pie, rel=1e-13)
    assert up.real == lo.real
    ei = float(mp.ei(x) * mp.exp(-x))
    assert up.real == pytest.approx(-ei, rel=1e-13)
    # jump across the cut: E(-x - i0) - E(-x + i0) = 2 pi i e^-x
    assert (lo - up) == pytest.approx(2j * pie, rel=1e-13, abs=1e-300)
    # limits from both sides
    for y, side in ((1e-300, up), (-1e-300, lo), (1e-14 * x, up), (-1e-14 * x, lo)):
        v = exp1_scaled(complex(-x, y))
        assert abs(v - side) <= 1e-13 * abs(side)


@pytest.mark.parametrize("x", [x for x in XS_CUT if x < 40.0])
def test_branch_agrees_with_scipy(x):
    sc = pytest.importorskip("scipy.special")
    for u in (complex(-x, 0.0), complex(-x, -0.0)):
        want = np.exp(u) * sc.exp1(u)
        got = exp1_scaled(u)
        assert abs(got - want) <= 1e-12 * abs(want)
        assert np.signbit(got.imag) == np.signbit(want.imag)


def test_real_input_is_upper_side():
    x = np.array([-0.2, -3.0, -20.0, -60.0])
    E = exp1_scaled(x)
    assert E.dtype == np.complex128
    np.testing.assert_array_equal(E, exp1_scaled(x + 0j))
    assert np.all(E.imag < 0)


def test_conjugate_symmetry():
    rng = np.random.default_rng(9)
    u = _loguniform(rng, 1e-6, 1e3, 3000) * np.exp(1j * rng.uniform(0, np.pi, 3000))
    a = exp1_scaled(np.conj(u))
    b = np.conj(exp1_scaled(u))
    assert np.max(np.abs(a - b) / np.abs(b)) <= 1e-15


# ---------------------------------------------------------------------------
# interface: shapes, dtypes, NaN, special values
# ---------------------------------------------------------------------------
def test_shape_scalar_and_0d():
    for u in (1.5, -2.0, 3 + 4j, np.complex128(-1 + 1e-3j), np.float32(0.25), 7):
        E = exp1_scaled(u)
        assert isinstance(E, np.ndarray) and E.shape == () and E.dtype == np.complex128
        assert complex(E) == pytest.approx(_ref_scalar(complex(u)), rel=RTOL)
    E = exp1_scaled(np.array(-5 + 0.1j))
    assert E.shape == () and E.dtype == np.complex128


def test_shape_nd_and_layouts():
    rng = np.random.default_rng(10)
    u = _loguniform(rng, 1e-3, 100, 60) * np.exp(1j * rng.uniform(-np.pi, np.pi, 60))
    flat = exp1_scaled(u)
    for shape in ((3, 20), (2, 5, 6), (60, 1)):
        E = exp1_scaled(u.reshape(shape))
        assert E.shape == shape and E.dtype == np.complex128
        np.testing.assert_array_equal(E.ravel(), flat)
    A = u.reshape(6, 10)
    np.testing.assert_array_equal(exp1_scaled(A.T), flat.reshape(6, 10).T)     # F order
    np.testing.assert_array_equal(exp1_scaled(A[:, ::3]), flat.reshape(6, 10)[:, ::3])
    np.testing.assert_array_equal(exp1_scaled(list(u[:4])), flat[:4])
    c64 = u.astype(np.complex64)
    np.testing.assert_array_equal(exp1_scaled(c64), exp1_scaled(c64.astype(complex)))
    for shape in ((0,), (2, 0)):
        E = exp1_scaled(np.zeros(shape, complex))
        assert E.shape == shape and E.dtype == np.complex128
    # input is not modified
    v = u.copy()
    exp1_scaled(v)
    np.testing.assert_array_equal(v, u)


def test_elementwise_equals_vectorised():
    rng = np.random.default_rng(11)
    u = _loguniform(rng, 1e-4, 1e3, 200) * np.exp(1j * rng.uniform(-np.pi, np.pi, 200))
    vec = exp1_scaled(u)
    one = np.array([complex(exp1_scaled(v)) for v in u])
    # (a reduction may be ordered differently for a single element: allow 1-2 ulp)
    np.testing.assert_allclose(vec, one, rtol=5e-16, atol=0)


def test_both_ways_of_evaluating_region_s_agree(monkeypatch):
    rng = np.random.default_rng(13)
    u = _loguniform(rng, 1e-8, 60, 3000) * np.exp(1j * rng.uniform(-np.pi, np.pi, 3000))
    u[::7] = -np.abs(u[::7]) + 0j
    assert np.count_nonzero(np.abs(u) < special.R_SMALL) > special._SEPARATE_S
    auto = exp1_scaled(u)                                       # separate pass for S
    chunks = np.concatenate([exp1_scaled(c) for c in np.split(u, 60)])   # merged pass
    monkeypatch.setattr(special, "_SEPARATE_S", 10**9)
    merged = exp1_scaled(u)
    np.testing.assert_array_equal(chunks, merged)
    np.testing.assert_allclose(auto, merged, rtol=5e-16, atol=0)
    np.testing.assert_array_equal(np.signbit(auto.imag), np.signbit(merged.imag))


def test_nan_in_nan_out():
    nan = float("nan")
    u = np.array([nan, complex(nan, 1.0), complex(1.0, nan), complex(nan, nan),
                  -2.0 + 0.5j, 0.1, 80j])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        E = exp1_scaled(u)
        Es = exp1_scaled(nan)
    assert np.all(np.isnan(E[:4]))
    assert np.all(np.isfinite(E[4:]))
    np.testing.assert_array_equal(E[4:], exp1_scaled(u[4:]))
    assert Es.shape == () and np.isnan(Es)


def test_special_values():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        E = exp1_scaled(np.array([0j, complex(-0.0, 0.0), np.inf, -np.inf,
                                  complex(0, np.inf), complex(np.inf, -np.inf)]))
    assert E[0] == complex(np.inf, 0.0) and E[1] == complex(np.inf, 0.0)   # E1(0) = +inf
    np.testing.assert_array_equal(E[2:], 0.0)


# ---------------------------------------------------------------------------
# ODE  dE/du = E - 1/u  by complex finite differences
# ---------------------------------------------------------------------------
DERIV_POINTS = [
    1e-3 * (1 + 1j), 0.3 - 0.2j, -0.45 + 0.1j,              # series region
    0.5 * np.exp(2.0j), 0.5 * np.exp(-0.3j),                # stencil straddles |u| = 0.5
    1.5 + 2j, -5 + 0.5j, -20 - 1j, -35 + 3j, 10j,           # table region
    40.0 * np.exp(2.9j), 40.0 * np.exp(-1.0j),              # stencil straddles |u| = 40
    60 + 10j, -100 + 5j, -300 - 40j,                        # quadrature region
]


@pytest.mark.parametrize("u", DERIV_POINTS)
def test_derivative_relation(u):
    u = complex(u)
    # step: small against |u| and, in the left half plane, against the distance to the cut
    h = 1e-3 * abs(u)
    if u.real < 0:
        h = min(h, 0.1 * abs(u.imag))
    want = complex(exp1_scaled(u)) - 1.0 / u
    for step in (h, 1j * h):                                # real and imaginary direction
        f = [complex(exp1_scaled(u + k * step)) for k in (-2, -1, 1, 2)]
        d = (f[0] - 8 * f[1] + 8 * f[2] - f[3]) / (12 * step)
        assert abs(d - want) <= 1e-8 * abs(want), (u, step, d, want)


# ---------------------------------------------------------------------------
# internal constants
# ---------------------------------------------------------------------------
def test_gauss_laguerre_constants():
    n = special._GL_X.size
    with mp.workdps(40):
        for x, w in zip(special._GL_X, special._GL_W):
            xr = mp.findroot(lambda t: mp.laguerre(n, 0, t), mp.mpf(x))
            wr = xr / ((n + 1) * mp.laguerre(n + 1, 0, xr)) ** 2
            assert abs(x - xr) <= 2.3e-16 * xr
            assert abs(w - wr) <= 2.3e-16 * wr
        assert abs(mp.fsum(special._GL_W) - 1) < 1e-15


def test_table_nodes():
    tab = special._table()
    rng = np.random.default_rng(12)
    nodes = rng.choice(tab.series_node, 300, replace=False)     # (last one: pseudo-node of S)
    # include all nodes on both sides of the cut and on the positive axis of some rings
    n = tab.series_node                                   # number of real nodes
    on_axes = np.concatenate([np.arange(0, n, tab.ncol),
                              np.arange(tab.ncol - 1, n, tab.ncol),
                              np.arange(special.N_SECT, n, tab.ncol)])[::3]
    nodes = np.concatenate([nodes, on_axes])
    u0 = tab.u0[nodes]
    e0 = tab.coef[0, nodes]
    ref = _ref(u0)
    assert np.max(np.abs(e0 - ref) / np.abs(ref)) <= 1e-15
