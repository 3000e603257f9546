"""The compiled kernels of the 2D section solver (hydro/section/kernels.py, docs/theory/compiled_kernels.md):

* each kernel equals its own interpreted source on the same inputs;
* the scaled exponential integral one point at a time equals the vectorised ``special.exp1_scaled`` (same method,
  the polynomials evaluated in another order);
* the influence matrices of ``wave_influence_stack`` equal the numpy route of hydro.section.green
  (node_values_from_offsets + wave_influence_from_nodes), those of ``influence_matrices`` and
  ``drift_influence_matrices`` (the O(tau) problem's) the numpy functions on the same node values, the parity
  pairs equal stacked._Symmetric.pair;
* the least-squares solve from the compact QR equals numpy.linalg.lstsq (an independent method, SVD);
* the far-field panel integrals equal a direct Gauss sum of the complex exponentials;
* SectionSolver.solve_frequencies without the drift problem (the path that uses them) equals the one-frequency
  solve, and a run with HYDRO_JIT=0 (numpy route throughout) equals the compiled run.
"""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from hydro import compiled
from hydro.compiled import interpreted
from hydro.section import green, kernels, special, stacked
from hydro.section.geometry import SectionContour, lewis_form
from hydro.section.solver import SectionSolver

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _rel(a, b):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def _solver(symmetric: bool, n_panels: int = 24):
    if symmetric:
        contour = lewis_form(2.4, 1.0, 0.85)
    else:
        th = np.linspace(0, np.pi, 201)
        y = np.cos(th) + 0.25 * np.sin(th) ** 3
        z = 0.8 * np.sin(th) * (1 + 0.2 * np.cos(th))
        y[0], y[-1] = 1.0, -1.0
        contour = SectionContour(y, z, symmetric=False, name="asymmetric")
    s = SectionSolver(contour, n_panels=n_panels, roll_centre_z=0.2)
    assert s.symmetric == symmetric
    return s


def _kernel_inputs(s, K):
    geo = stacked._geometry(s)
    if "kernel_geometry" not in geo:  # HYDRO_JIT=0 run: the same arrays as the compiled set-up makes them
        rows = s._n_half_rows if s.symmetric else s._field_y.size
        geo = dict(geo, kernel_geometry=(*kernels.offsets_geometry(geo["offsets"]), s._field_y[:rows].copy(),
                                         s._field_z[:rows].copy(), s.panels.y.copy(), s.panels.z.copy()),
                   e_minus_itheta=np.ascontiguousarray(green._e_minus_itheta(s.panels)))
    return geo, np.ascontiguousarray(K, dtype=float)


def _influence(fn, s, geo, K, paired: bool):
    rows, n = geo["G_rank"].shape
    shape = (2, K.size, rows, n // 2) if paired else (1, K.size, rows, n)
    G, D = np.empty(shape, complex), np.empty(shape, complex)
    fn(K, *geo["kernel_geometry"], geo["e_minus_itheta"], geo["G_rank"], geo["D_rank"], *kernels.table_arrays(), G, D)
    return G, D


def _points(rng, n):
    """u over every region of exp1_scaled (|u| 1e-6 .. 1e3, all directions), straddling |u| = R_SMALL and R_CF,
    and on the upper side of the cut (Im u = +0)."""
    r = np.r_[np.exp(rng.uniform(np.log(1e-6), np.log(1e3), n)), special.R_SMALL * (1 + rng.uniform(-1e-3, 1e-3, 50)),
              special.R_CF * (1 + rng.uniform(-1e-3, 1e-3, 50)), np.exp(rng.uniform(np.log(1e-3), np.log(60.0), 60))]
    th = np.r_[rng.uniform(-np.pi, np.pi, n + 100), np.full(60, np.pi)]
    u = r * np.exp(1j * th)
    u[-60:] = complex(0.0, 0.0) - r[-60:]  # -x + 0j exactly
    return u


def _points_args(u):
    with np.errstate(over="ignore"):  # e^u overflows for Re u > 709; only the series (|u| < 0.5) uses it
        eu = np.exp(u)
    return (u.real.copy(), u.imag.copy(), np.abs(u), np.log(np.abs(u)), np.angle(u), eu)


def test_exp1_scaled_point_equals_the_vectorised_function():
    """Same method, same table: the point evaluation agrees with special.exp1_scaled to its own accuracy (3.3e-15
    against mpmath, docstring of exp1_scaled), compiled and interpreted; on the cut Im E = -pi e^{-x} exactly."""
    u = _points(np.random.default_rng(11), 20000)
    ref = special.exp1_scaled(u)
    tab = kernels.table_arrays()
    for fn in {kernels.exp1_scaled_point, interpreted(kernels.exp1_scaled_point)}:
        got = np.array([fn(*a, *tab) for a in zip(*_points_args(u))])
        rel = np.abs(got - ref) / np.abs(ref)
        assert rel.max() <= 4e-15, (fn, rel.max(), u[np.argmax(rel)])
        cut = slice(-60, None)
        assert np.array_equal(got[cut].imag, -np.pi * np.exp(u[cut].real))


def test_exp1_scaled_point_series_cut_is_below_rounding():
    """The series drops its top pairs of terms below the radii of kernels._series_cut_radii: against the full
    14-term series evaluated in extended precision the result is as accurate as the uncut series."""
    c = np.asarray(special._C_SMALL, dtype=np.longdouble)
    rng = np.random.default_rng(5)
    u = np.exp(rng.uniform(np.log(1e-7), np.log(special.R_SMALL * 0.999), 4000)) * np.exp(1j * rng.uniform(-3, 3, 4000))
    tab = kernels.table_arrays()
    got = np.array([kernels.exp1_scaled_point(*a, *tab) for a in zip(*_points_args(u))])
    ul = u.astype(np.clongdouble)
    F = np.zeros_like(ul)
    for ck in c[::-1]:
        F = F * ul + ck
    ref = np.exp(ul) * (F - np.log(ul))
    assert np.max(np.abs(got - ref) / np.abs(ref)) <= 2e-15


@pytest.mark.parametrize("symmetric", [True, False])
def test_wave_influence_kernel_equals_the_numpy_route(symmetric):
    """G and D of the kernel against G_rank + wave_influence_from_nodes(node_values_from_offsets(...)), frequency by
    frequency against each matrix's own size. D is rounding-close everywhere; G's wave part is a difference of node
    values along the panel divided by K, so last-digit differences of ln Z, S and e^{-Z} (evaluated as ln K + ln q and
    a row factor x a node factor) grow like 1/(K b) at long waves: allowed 1e-14 + 1e-14/(K b)."""
    s = _solver(symmetric)
    b = s.panels.half_breadth
    K = np.geomspace(3e-4, 4.0, 25) / b
    geo, K = _kernel_inputs(s, K)
    G, D = _influence(kernels.wave_influence_stack, s, geo, K, paired=False)
    nv = green.node_values_from_offsets(geo["offsets"], K[:, None, None])
    Gw, Dw = green.wave_influence_from_nodes(nv, s.panels)
    G_ref, D_ref = geo["G_rank"] + Gw, geo["D_rank"] + Dw
    for f in range(K.size):
        assert _rel(G[0, f], G_ref[f]) <= 1e-14 + 1e-14 / (K[f] * b), (f, K[f] * b, _rel(G[0, f], G_ref[f]))
        assert _rel(D[0, f], D_ref[f]) <= 1e-14, (f, _rel(D[0, f], D_ref[f]))
    if symmetric:  # the parity pairs written by the kernel are stacked._Symmetric.pair of its full matrices
        Gp, Dp = _influence(kernels.wave_influence_stack, s, geo, K, paired=True)
        for M, P in ((G[0], Gp), (D[0], Dp)):
            plus, minus = geo["ops"].pair(M) if compiled.COMPILED else stacked._Symmetric(s.panels.n).pair(M)
            assert np.array_equal(P[0], plus) and np.array_equal(P[1], minus)


@pytest.mark.parametrize("symmetric", [True, False])
def test_matrices_from_node_values_equal_the_numpy_functions(symmetric):
    """influence_matrices and drift_influence_matrices (the O(tau) problem's matrices, compiled) against
    green.wave_influence_from_nodes and green.drift_influence_from_nodes on the same node values, per frequency
    against each matrix's size. The same formulas in other machine operations (numpy's vector loops fuse
    multiply-adds): last-digit differences of the terms, differenced along the panel and divided by K in G and G*_0
    and by K^2 in G*_1 (where the wave part is ~1/K, the differences grow like 1/(K b) relative), so
    G <= 1e-14 + 1e-16/(K b), G*_0 <= 1e-14 + 3e-15/(K b), G*_1 <= 1e-13 + 3e-14/(K b), the normal-derivative
    kernels (no division by K) <= 1e-14. The parity pairs are stacked._Symmetric.pair of the full matrices."""
    s = _solver(symmetric)
    b = s.panels.half_breadth
    geo, K = _kernel_inputs(s, np.geomspace(3e-4, 4.0, 25) / b)
    nv = green.node_values_from_offsets(geo["offsets"], K[:, None, None])
    em = geo["e_minus_itheta"]
    G, D = kernels.influence_matrices(nv, em, geo["G_rank"], geo["D_rank"], paired=False)
    Gw, Dw = green.wave_influence_from_nodes(nv, s.panels)
    drift = kernels.drift_influence_matrices(nv, em, paired=False)
    drift_ref = green.drift_influence_from_nodes(nv, s.panels)
    for f in range(K.size):
        kb = K[f] * b
        assert _rel(G[0, f], geo["G_rank"] + Gw[f]) <= 1e-14 + 1e-16 / kb, (f, kb)
        assert _rel(D[0, f], geo["D_rank"] + Dw[f]) <= 1e-14, (f, kb)
        for M, ref, tol in zip(drift, drift_ref, (1e-14 + 3e-15 / kb, 1e-14, 1e-13 + 3e-14 / kb, 1e-14)):
            assert _rel(M[0, f], ref[f]) <= tol, (f, kb, _rel(M[0, f], ref[f]), tol)
    if symmetric:
        pair = stacked._Symmetric(s.panels.n).pair
        for full, paired in zip((G, D) + drift, kernels.influence_matrices(nv, em, geo["G_rank"], geo["D_rank"], True)
                                + kernels.drift_influence_matrices(nv, em, True)):
            plus, minus = pair(full[0])
            assert np.array_equal(paired[0], plus) and np.array_equal(paired[1], minus)


def test_node_values_kernel_equals_the_numpy_route():
    """S, ln Z and e^{-Z} of node_values_stack against node_values_from_offsets, against each frequency's largest
    value: ln Z to rounding; e^{-Z} (and S, which contains pi e^{-Z}) from a row factor times a node factor, whose
    phases K y and K eta carry rounding errors ~1e-16 K |y| each (|y|, |eta| <= b): 2e-15 (1 + K b)."""
    s = _solver(True)
    b = s.panels.half_breadth
    geo, K = _kernel_inputs(s, np.geomspace(3e-4, 30.0, 20) / b)
    shape = (K.size,) + geo["offsets"].shape
    S, logZ, emZ = (np.empty(shape, complex) for _ in range(3))
    kernels.node_values_stack(K, *geo["kernel_geometry"], *kernels.table_arrays(), S, logZ, emZ)
    nv = green.node_values_from_offsets(geo["offsets"], K[:, None, None])
    for f in range(K.size):
        tol = 2e-15 * (1.0 + K[f] * b)
        assert _rel(S[f], nv.S[f]) <= tol, (f, K[f] * b, _rel(S[f], nv.S[f]))
        assert _rel(logZ[f], nv.logZ[f]) <= 2e-15
        assert _rel(emZ[f], nv.emZ[f]) <= tol, (f, K[f] * b, _rel(emZ[f], nv.emZ[f]))


def test_the_section_kernels_equal_their_interpreted_source():
    """A small section at a few frequencies (every region of E1 occurs): compiled = interpreted to rounding."""
    if not compiled.COMPILED:
        pytest.skip("HYDRO_JIT=0: the kernels are their interpreted source")
    s = _solver(True, n_panels=12)
    b = s.panels.half_breadth
    geo, K = _kernel_inputs(s, np.array([3e-4, 0.05, 1.0, 4.0, 60.0]) / b)
    for paired in (False, True):
        Gc, Dc = _influence(kernels.wave_influence_stack, s, geo, K, paired)
        Gi, Di = _influence(interpreted(kernels.wave_influence_stack), s, geo, K, paired)
        assert _rel(Gc, Gi) <= 1e-15 and _rel(Dc, Di) <= 1e-15
    shape = (K.size,) + geo["offsets"].shape
    out_c, out_i = [np.empty(shape, complex) for _ in range(3)], [np.empty(shape, complex) for _ in range(3)]
    kernels.node_values_stack(K, *geo["kernel_geometry"], *kernels.table_arrays(), *out_c)
    interpreted(kernels.node_values_stack)(K, *geo["kernel_geometry"], *kernels.table_arrays(), *out_i)
    for a, c in zip(out_c, out_i):
        assert _rel(a, c) <= 1e-15
    nv = green.node_values_from_offsets(geo["offsets"], K[:, None, None])
    args = kernels._node_arrays(nv)
    em = geo["e_minus_itheta"]
    for paired in (False, True):
        sh = (2, K.size, args[1].shape[1], s.panels.n // 2) if paired else (1, K.size, args[1].shape[1], s.panels.n)
        out_c, out_i = [np.empty(sh, complex) for _ in range(2)], [np.empty(sh, complex) for _ in range(2)]
        kernels.influence_from_node_values(args[0], *args[2:], em, geo["G_rank"], geo["D_rank"], *out_c)
        interpreted(kernels.influence_from_node_values)(args[0], *args[2:], em, geo["G_rank"], geo["D_rank"], *out_i)
        for a, c in zip(out_c, out_i):
            assert _rel(a, c) <= 1e-15
        out_c, out_i = [np.empty(sh, complex) for _ in range(4)], [np.empty(sh, complex) for _ in range(4)]
        kernels.drift_influence_from_node_values(*args, em, *out_c)
        interpreted(kernels.drift_influence_from_node_values)(*args, em, *out_i)
        for a, c in zip(out_c, out_i):
            assert _rel(a, c) <= 1e-15
    ff_c, ff_i = [np.empty((K.size, 2, s.panels.n), complex) for _ in range(2)], \
        [np.empty((K.size, 2, s.panels.n), complex) for _ in range(2)]
    kernels.far_field_integrals(K, s._gy, s._gz, s._gw, s._ny, s._nz, *ff_c)
    interpreted(kernels.far_field_integrals)(K, s._gy, s._gz, s._gw, s._ny, s._nz, *ff_i)
    for a, c in zip(ff_c, ff_i):
        assert _rel(a, c) <= 1e-15
    rng = np.random.default_rng(2)
    A = rng.standard_normal((3, 9, 6)) + 1j * rng.standard_normal((3, 9, 6))
    rhs = rng.standard_normal((3, 9, 2)) + 1j * rng.standard_normal((3, 9, 2))
    h, tau = np.linalg.qr(A, mode="raw")
    xc, xi = np.empty((3, 6, 2), complex), np.empty((3, 6, 2), complex)
    kernels.least_squares_from_raw_qr(h, tau, rhs, xc)
    interpreted(kernels.least_squares_from_raw_qr)(h, tau, rhs, xi)
    assert _rel(xc, xi) <= 1e-14


def test_least_squares_from_raw_qr_equals_lstsq():
    """Overdetermined complex systems of the solver's shapes (and a nearly rank-deficient one, condition ~1e6):
    the Householder solve from numpy's compact QR against numpy.linalg.lstsq (SVD)."""
    rng = np.random.default_rng(4)
    for m, n, k in ((44, 37, 3), (18, 15, 5), (7, 7, 1)):
        A = rng.standard_normal((4, m, n)) + 1j * rng.standard_normal((4, m, n))
        A[3, :, -1] = A[3, :, 0] + 1e-6 * A[3, :, -1]
        b = rng.standard_normal((4, m, k)) + 1j * rng.standard_normal((4, m, k))
        h, tau = np.linalg.qr(A, mode="raw")
        x = np.empty((4, n, k), complex)
        kernels.least_squares_from_raw_qr(h, tau, b, x)
        for a in range(4):
            ref = np.linalg.lstsq(A[a], b[a], rcond=None)[0]
            tol = 1e-13 if a < 3 else 1e-8   # condition ~1e6: the solution itself is known to ~1e-10
            assert _rel(x[a], ref) <= tol, (m, n, a, _rel(x[a], ref))


def test_far_field_integrals_equal_a_direct_gauss_sum():
    s = _solver(False)
    K = np.array([0.01, 0.3, 2.0, 9.0])
    E, dE = (np.empty((K.size, 2, s.panels.n), complex) for _ in range(2))
    kernels.far_field_integrals(K, s._gy, s._gz, s._gw, s._ny, s._nz, E, dE)
    for f, k in enumerate(K):
        for side, sign in enumerate((1.0, -1.0)):
            e = np.exp(-k * (s._gz - 1j * sign * s._gy))
            assert _rel(E[f, side], np.sum(e * s._gw, axis=1)) <= 1e-15
            de = e * (-k * s._nz[:, None] + 1j * sign * k * s._ny[:, None])
            assert _rel(dE[f, side], np.sum(de * s._gw, axis=1)) <= 1e-15


@pytest.mark.parametrize("symmetric", [True, False])
def test_radiation_only_stack_equals_one_frequency_solves(symmetric):
    """solve_frequencies without the drift problem (the compiled kernels' path) against solve, frequency by
    frequency, with wave sets: the same 1/(K b) allowance as the influence matrices (the least squares carry it
    through), 1e-13 + 5e-16/(K b)."""
    rng = np.random.default_rng(21 + symmetric)
    s = _solver(symmetric, n_panels=30)
    b = s.panels.half_breadth
    omegas = np.sqrt(np.geomspace(3e-4, 4.0, 12) * 9.81 / b)
    waves = [np.c_[nu, nu * rng.uniform(-1, 1, 3)] for nu in (omegas**2 / 9.81)[:, None] * rng.uniform(0.3, 3, (12, 3))]
    s.STACK_ELEMENTS = s.STACK_ELEMENTS_COMPILED = 4 * s.panels.n * (s.panels.n + 1)  # several blocks
    stacked_results = s.solve_frequencies(omegas, waves=waves)
    for w, wv, a in zip(omegas, waves, stacked_results):
        ref = s.solve(w, waves=wv)
        tol = 1e-13 + 5e-16 / (ref.K * b)
        for f in ("added_mass", "damping", "radiation_potential", "radiation_far_field", "froude_krylov",
                  "diffraction", "diffraction_haskind", "diffraction_potential"):
            assert _rel(getattr(a, f), getattr(ref, f)) <= tol, (f, ref.K * b, _rel(getattr(a, f), getattr(ref, f)))
        assert abs(a.residual - ref.residual) <= 1e-6 * ref.residual


_RUN = r"""
import json, sys
import numpy as np
from hydro import compiled
from hydro.section.geometry import lewis_form
from hydro.section.solver import SectionSolver
s = SectionSolver(lewis_form(2.4, 1.0, 0.85), n_panels=30)
omegas = np.sqrt(np.geomspace(1e-3, 4.0, 10) * 9.81 / s.panels.half_breadth)
res = s.solve_frequencies(omegas, waves=["beam"] * omegas.size)
out = {f: [np.asarray(getattr(r, f)).ravel().view(float).tolist() for r in res]
       for f in ("added_mass", "damping", "radiation_potential", "diffraction")}
res = s.solve_frequencies(omegas, waves=["beam"] * omegas.size, drift=True)
out.update({"drift." + f: [np.asarray(getattr(r.drift, f)).ravel().view(float).tolist() for r in res]
            for f in ("radiation_tau0", "radiation_tau1", "excitation_tau", "scattering_integral_tau")})
print(json.dumps({"compiled": compiled.COMPILED, "results": out}))
"""


def test_solve_frequencies_interpreted_equals_compiled():
    """HYDRO_JIT=0 (numpy route: green.node_values_from_offsets, the explicit pseudo-inverse) against the compiled
    kernels, in separate processes, K b from 1e-3 to 4: the radiation-only and scattering arrays to 1e-11 of their
    own size; the O(tau) parts (with the drift problem: the node values of node_values_stack, whose last-digit
    differences the O(tau) kernels divide by K^2; measured 1e-12 at K b = 1e-3) to 1e-10."""
    out = {}
    for mode in ("1", "0"):
        env = dict(os.environ, HYDRO_JIT=mode, PYTHONPATH=ROOT)
        p = subprocess.run([sys.executable, "-c", _RUN], capture_output=True, text=True, env=env, timeout=300,
                           cwd=ROOT)
        assert p.returncode == 0, p.stderr[-2000:]
        out[mode] = json.loads(p.stdout.strip().splitlines()[-1])
    assert out["1"]["compiled"] and not out["0"]["compiled"]
    for f, rows in out["1"]["results"].items():
        for a, b in zip(rows, out["0"]["results"][f]):
            assert _rel(a, b) <= (1e-10 if f.startswith("drift.") else 1e-11), f
