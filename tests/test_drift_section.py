"""The O(tau) lateral-drift section problem (paper eqs. 16-17, 23-34, 37): G*, the integral equation with its
waterline terms, the symmetry of Appendix B, the encounter-frequency part, and the acid test against an
independent direct solution at finite tau (tests/oracles/drift_direct.py)."""

import numpy as np
import pytest

from hydro.section.drift_problem import contour_node_values
from hydro.section.geometry import lewis_form, rectangle, semicircle
from hydro.section.green import (drift_influence_from_nodes, fc_k_derivatives, green_function, green_star,
                         green_star_appendix_A, green_wave_at_nodes, panel_influence)
from hydro.section.solver import SectionSolver

try:
    from tests.oracles import drift_direct
except ImportError:  # pragma: no cover
    from oracles import drift_direct

RNG = np.random.default_rng(7)


def _points(n=25):
    return (RNG.uniform(-2, 2, n), RNG.uniform(0.1, 2, n), RNG.uniform(-2, 2, n), RNG.uniform(0.1, 2, n))


# ---------------------------------------------------------------------------------------------- Appendix A
def _fd(f, args, k, h=1e-5):
    a = list(args)
    ap, am = list(a), list(a)
    ap[k] = ap[k] + h
    am[k] = am[k] - h
    return (f(*ap) - f(*am)) / (2 * h)


def test_appendix_A_derivatives():
    """Eqs. 30-34 against finite differences of F_C (and of each other), relative error <= 1e-6 away from the
    singularity. The transcription's (z - zeta) in eqs. 32-33 fails; (z + zeta), and {2 - K(z+zeta)} in eq. 33,
    passes."""
    y, z, eta, zeta = _points()
    keep = np.abs(y - eta) > 0.05
    y, z, eta, zeta = y[keep], z[keep], eta[keep], zeta[keep]
    for K in (0.4, 1.3, 3.0):
        F = lambda y_, z_, e_, s_, K_: fc_k_derivatives(y_, z_, e_, s_, K_)
        args = (y, z, eta, zeta, K)
        d = F(*args)
        checks = {
            "dK": _fd(lambda *a: F(*a)["F"], args, 4),
            "deta_dK": _fd(lambda *a: F(*a)["dK"], args, 2),
            "dzeta_dK": _fd(lambda *a: F(*a)["dK"], args, 3),
            "deta2_dK": _fd(lambda *a: F(*a)["deta_dK"], args, 2),
            "deta_dzeta_dK": _fd(lambda *a: F(*a)["deta_dK"], args, 3),
        }
        for name, fd in checks.items():
            rel = np.abs(d[name] - fd) / (np.abs(fd) + 1e-3)
            assert rel.max() < 1e-6, (name, K, rel.max())
        # the forms as transcribed are wrong
        X, Y = y - eta, z + zeta
        A = d["F"]
        Z = K * (Y + 1j * np.abs(X))
        B = (d["dK"] + Y * A + 1.0 / K) / np.abs(X)  # eq. 30 solved for B
        eq32_printed = -(1 - K * (z - zeta)) * A - K * np.abs(X) * B + 1
        eq33_printed = -K * (2 + K * (z - zeta)) * A - K**2 * np.abs(X) * B - K * (1 / Z).real + K
        assert np.max(np.abs(eq32_printed - checks["dzeta_dK"]) / np.abs(checks["dzeta_dK"])) > 0.1
        assert np.max(np.abs(eq33_printed - checks["deta2_dK"]) / np.abs(checks["deta2_dK"])) > 0.1


def test_g_star_two_routes_and_normal_derivative():
    """G* from the analytic form used by the solver equals eq. 27 built from eqs. 30-31; dG*/dN (eq. 29) equals
    finite differences of G*."""
    y, z, eta, zeta = _points()
    th = RNG.uniform(0, 2 * np.pi, y.size)
    ne, nz = np.cos(th), np.sin(th)
    for K, nu0 in ((0.5, 0.0), (1.7, 0.8), (3.0, -1.1)):
        g_solver = green_star(y, z, eta, zeta, K, nu0)
        g_paper, dg_paper = green_star_appendix_A(y, z, eta, zeta, K, nu0, ne, nz)
        assert np.max(np.abs(g_solver - g_paper)) < 1e-12 * np.max(np.abs(g_paper))
        h = 1e-6
        fd = (green_star(y, z, eta + h * ne, zeta + h * nz, K, nu0)
              - green_star(y, z, eta - h * ne, zeta - h * nz, K, nu0)) / (2 * h)
        assert np.max(np.abs(dg_paper - fd) / (np.abs(fd) + 1e-3)) < 1e-6


def test_g_star_is_harmonic_and_regular_at_P_equals_Q():
    y, z, eta, zeta = _points()
    h = 1e-3
    for K, nu0 in ((0.6, 0.3), (2.0, 0.0)):
        g = lambda e, s: green_star(y, z, e, s, K, nu0)
        lap = (g(eta + h, zeta) + g(eta - h, zeta) + g(eta, zeta + h) + g(eta, zeta - h) - 4 * g(eta, zeta)) / h**2
        assert np.max(np.abs(lap)) < 1e-5 * (1 + K**3) * np.max(np.abs(g(eta, zeta)))
    # no singularity at P = Q (the paper's remark below eq. 24)
    v = green_star(0.3, 0.7, 0.3, 0.7, 1.1, 0.4)
    assert np.isfinite(v)
    near = green_star(0.3, 0.7, 0.3 + 1e-7, 0.7, 1.1, 0.4)
    assert abs(near - v) < 1e-5


def test_drift_panel_integrals_match_quadrature():
    p = semicircle(1.0).panels(16)
    my, mz = p.midpoints
    py = np.array([my[3], 0.3, 0.2, my[12]])
    pz = np.array([mz[3], 1.5, 0.0, mz[12]])
    x, w = np.polynomial.legendre.leggauss(300)
    t = 0.5 * (x + 1)
    ny, nz = p.normals
    from hydro.section.green import node_values

    for K in (0.3, 1.3, 5.0):
        Gs0, Ds0, Gs1, Ds1 = drift_influence_from_nodes(node_values(py, pz, p, K), p)
        for j in range(p.n):
            qy = p.ya[j] + t * (p.yb[j] - p.ya[j])
            qz = p.za[j] + t * (p.zb[j] - p.za[j])
            ww = 0.5 * w * p.length[j]
            for i in range(len(py)):
                g0 = green_star(py[i], pz[i], qy, qz, K, 0.0)
                g1 = green_star(py[i], pz[i], qy, qz, K, 1.0) - g0
                _, d0 = green_star_appendix_A(py[i], pz[i], qy, qz, K, 0.0, ny[j], nz[j])
                _, d1 = green_star_appendix_A(py[i], pz[i], qy, qz, K, 1.0, ny[j], nz[j])
                d1 = d1 - d0
                assert abs(np.sum(g0 * ww) - Gs0[i, j]) < 1e-9
                assert abs(np.sum(g1 * ww) - Gs1[i, j]) < 1e-9
                assert abs(np.sum(d0 * ww) - Ds0[i, j]) < 1e-8
                assert abs(np.sum(d1 * ww) - Ds1[i, j]) < 1e-8


# ------------------------------------------------------------------------ eq. 26 against eq. 23 directly
def _free_surface_integral(solver, K, phi1, vn1, rows, cols, nu0, X=80.0, step=0.1):
    """I(P) = -2 int_SF [nu0 phi1 + i d phi1/d eta] G(P; (eta, 0)) d eta (eq. 23), evaluated numerically:
    phi1 on the free surface from the representation formula, Gauss quadrature (graded towards the waterline)
    to |eta| = X, and the Abel-summed tail of the far-field terms beyond (int_X^inf e^{-2iK eta} = e^{-2iKX}/2iK)."""
    p = solver.panels
    far = solver._far_field(K, phi1, vn1)
    xg, wg = np.polynomial.legendre.leggauss(10)
    py = solver._field_y[rows]
    pz = solver._field_z[rows]
    out = np.zeros((len(rows), len(cols)), complex)

    def phi_fs(e):
        Gm, Dm = panel_influence(e, np.zeros_like(e), p, K)
        return (Gm @ vn1 - Dm @ phi1)[:, cols]

    for side, start in ((+1, p.y[0]), (-1, p.y[-1])):
        edges = np.r_[np.geomspace(1e-6, 1.0, 50) - 1e-6, np.arange(1.0 + step, X, step), X]
        a, b = edges[:-1], edges[1:]
        t = (0.5 * (a + b)[:, None] + 0.5 * (b - a)[:, None] * xg).ravel()
        w = (0.5 * (b - a)[:, None] * wg).ravel()
        eta = start + side * t
        h = np.minimum(1e-6, 0.25 * t)  # the difference stencil must not reach the body
        ph = phi_fs(eta)
        dph = (phi_fs(eta + h) - phi_fs(eta - h)) / (2 * h)[:, None]
        G = green_function(py[:, None], pz[:, None], eta[None, :], 0 * eta[None, :], K)
        out += -2 * (G * w) @ (nu0 * ph + 1j * dph)
        H = far[0 if side > 0 else 1, cols]
        e_end = abs(start) + X
        phase = np.exp(-K * pz[:, None] + 1j * side * K * py[:, None])
        # far field: phi ~ H e^{-iK|eta|}, dphi/deta ~ -i side K phi, G ~ i e^{-Kz} e^{-iK|eta - y|}
        coef = -2 * (nu0 - side * 1j * 1j * K) * 1j * H[None, :] * phase
        out += coef * np.exp(-2j * K * e_end) / (2j * K)
    return out


@pytest.mark.parametrize("shape,kb,nu0s", [("semicircle", 0.5, (0.0, 0.6)), ("semicircle", 1.0, (0.0,)),
                                          ("rectangle", 0.7, (0.0,))])
def test_eq26_with_waterline_terms_equals_eq23(shape, kb, nu0s):
    """The G* substitution (eq. 26) against a direct evaluation of the free-surface integral of eq. 23, to 1 %.
    The paper's eq. 26 as printed (no waterline terms) is far off: the terms -2i[phi1 G]_{Q_s}^{Q_p} are needed.
    The direct evaluation converges at first order (the panel representation of phi1 on the free surface near the
    waterline): 0.65/0.33/0.17 % (semicircle, Kb = 0.5) and 1.7/0.74/0.35 % (Kb = 1.0) at 60/120/240 panels;
    120 panels are used here."""
    c = semicircle(1.0) if shape == "semicircle" else rectangle(2.0, 1.0)
    s = SectionSolver(c, 120, rho=1.0, g=1.0, n_lid=0)
    K = kb / c.half_breadth
    nv, Gm, lsq = s._factorize(K)
    vn = s.normals
    phi = lsq.solve(Gm @ vn)
    rows = [10, 30, 59]
    cols = [0, 1]
    n = s.panels.n
    Gs0, Ds0, Gs1, Ds1 = drift_influence_from_nodes(nv, s.panels)
    pn = contour_node_values(s.panels, phi)
    G_wl = green_wave_at_nodes(nv, [0, n])
    wl = -2j * (np.outer(G_wl[:, 1], pn[n]) - np.outer(G_wl[:, 0], pn[0]))
    for nu0 in nu0s:
        direct = _free_surface_integral(s, K, phi, vn, rows, cols, nu0)
        printed = ((Ds0 + nu0 * Ds1) @ phi - (Gs0 + nu0 * Gs1) @ vn)[np.ix_(rows, cols)]
        corrected = printed + wl[np.ix_(rows, cols)]
        scale = np.abs(direct).max()
        assert np.abs(corrected - direct).max() / scale < 0.01
        if nu0 == 0.0:
            assert np.abs(printed - direct).max() / scale > 0.2


# ------------------------------------------------------------------------------- symmetry, structure
@pytest.mark.parametrize("contour", [semicircle(1.0), rectangle(2.0, 1.0), lewis_form(2.0, 1.0, 0.8)],
                         ids=["semicircle", "rectangle", "lewis"])
def test_symmetric_section_diagonal_changes_vanish_couplings_do_not(contour):
    """Appendix B: for a symmetric section and nu0 = 0 the O(tau) changes of sway-sway, heave-heave and roll-roll
    vanish; drift couples sway and heave, and heave and roll."""
    s = SectionSolver(contour, 60)
    for kb in (0.4, 1.1):
        r = s.solve(np.sqrt(kb * 9.81 / contour.half_breadth), drift=True, waves="beam")
        c = r.drift.radiation_coefficient(0.0)
        scale = np.abs(c).max()
        assert max(abs(c[0, 0]), abs(c[1, 1]), abs(c[2, 2]), abs(c[0, 2]), abs(c[2, 0])) < 1e-10 * scale
        assert abs(c[0, 1]) > 1e-2 * scale and abs(c[1, 0]) > 1e-2 * scale
        if not contour.name.startswith("semicircle"):  # (no roll moment on a semicircle about its centre)
            assert abs(c[1, 2]) > 1e-3 * scale and abs(c[2, 1]) > 1e-3 * scale
        # with nu0 != 0 the diagonal changes appear (the encounter-frequency shift)
        c1 = r.drift.radiation_coefficient(0.5 * r.K)
        assert abs(c1[1, 1]) > 1e-2 * scale


@pytest.mark.parametrize("n_lid,tol", [(0, 1e-6), (None, 2e-3)])
def test_nu0_part_is_twice_the_frequency_derivative(n_lid, tol):
    """phi_tau1 = 2 dphi1/dK: the nu0 part of the O(tau) radiation coefficients equals 2 dc1/dK, c1 = a - i b/omega
    (central differences in K of the zero-drift solution). Exact for the square system (n_lid = 0); with the
    irregular-frequency equations the least-squares solution's K-derivative differs from the least-squares solution
    of the differentiated problem by the order of the least-squares residual (1e-4-1e-3)."""
    s = SectionSolver(lewis_form(2.0, 1.0, 0.8), 60, rho=1.0, g=1.0, n_lid=n_lid)
    for K in (0.4, 1.0, 1.6):
        d = s.solve(np.sqrt(K), drift=True).drift
        h = 1e-4 * K
        c = lambda k: (lambda r: r.added_mass - 1j * r.damping / r.omega)(s.solve(np.sqrt(k)))
        dc_dK = (c(K + h) - c(K - h)) / (2 * h)
        assert np.abs(d.radiation_tau1 - 2 * dc_dK).max() < tol * np.abs(d.radiation_tau1).max()


@pytest.mark.parametrize("contour", [semicircle(1.0), rectangle(2.0, 1.0), lewis_form(2.0, 1.0, 0.8)],
                         ids=["semicircle", "rectangle", "lewis"])
def test_green_identity_expresses_the_tau_force_by_zero_drift_potentials(contour):
    """Green's second identity for phi1_i and phi_tau_j gives int phi_tau_j n_i ds = -2 int_SF phi1_i (i d/dy + nu0)
    phi1_j dy; symmetrised in (i, j), for nu0 = 0 the free-surface integral reduces to waterline values:
        int phi_tau_j n_i + int phi_tau_i n_j = -2i [ phi1_i phi1_j ](Q_p) + 2i [ phi1_i phi1_j ](Q_s).
    Holds to the discretisation error (second order); fails without the waterline terms."""
    errs = []
    for N in (60, 120):
        s = SectionSolver(contour, N, rho=1.0, g=1.0)
        r = s.solve(np.sqrt(0.8 / contour.half_breadth), drift=True)
        NL = (s.normals * s.panels.length[:, None]).T
        T = NL @ r.drift.potential_tau0[:, :3]
        pn = contour_node_values(s.panels, r.radiation_potential)
        n = s.panels.n
        rhs = -2j * (np.outer(pn[n], pn[n]) - np.outer(pn[0], pn[0]))
        errs.append(np.abs(T + T.T - rhs).max() / np.abs(rhs).max())
    assert errs[1] < 2e-3 and errs[1] < errs[0] / 2.5
    # without the waterline terms the identity is violated at O(1)
    from hydro.section.drift_problem import solve_drift

    s = SectionSolver(contour, 60, rho=1.0, g=1.0)
    K = 0.8 / contour.half_breadth
    nv, Gm, lsq = s._factorize(K)
    phi = lsq.solve(Gm @ s.normals)
    d = solve_drift(s, K, np.sqrt(K), nv, Gm, lsq, phi, s.normals, np.zeros((0, 2)), waterline_terms=False)
    T = (s.normals * s.panels.length[:, None]).T @ d.potential_tau0[:, :3]
    pn = contour_node_values(s.panels, phi)
    rhs = -2j * (np.outer(pn[s.panels.n], pn[s.panels.n]) - np.outer(pn[0], pn[0]))
    assert np.abs(T + T.T - rhs).max() / np.abs(rhs).max() > 0.1


# ------------------------------------------------------------------ the acid test: direct finite-tau solution
@pytest.mark.parametrize("kr", [0.5, 1.0, 1.5])
def test_central_difference_of_direct_solution_converges_to_the_tau_result(kr):
    """Independent discretisation (tests/oracles/drift_direct.py: Green function of K phi + phi_z + 2i tau phi_y = 0
    with Doppler-shifted wave numbers K/(1 +- 2 tau), solved at tau = +-0.005, +-0.01, Richardson-extrapolated in
    tau and in the panel number): its central difference in tau matches the O(tau) coefficients of the sway-heave
    and heave-sway couplings to 1 %; the diagonal ones vanish in both."""
    ref = drift_direct.drift_derivative_richardson(kr, n_panels=160)
    s = SectionSolver(semicircle(1.0), 160, rho=1.0, g=1.0)
    c = s.solve(np.sqrt(kr), drift=True).drift.radiation_tau0
    for i, j in ((0, 1), (1, 0)):
        assert abs(c[i, j] - ref[i, j]) / abs(ref[i, j]) < 0.01, (i, j, c[i, j], ref[i, j])
    assert abs(ref[0, 0]) + abs(ref[1, 1]) < 1e-8 * abs(ref).max()


def test_tau_sign_reversal_mirrors_the_direct_solution():
    """Reversing the drift reverses the change: c(-tau) - c(0) = -(c(tau) - c(0)) to O(tau^2), in the direct
    solution, and the O(tau) prediction c(0) + tau c_tau matches both."""
    kr, tau = 1.0, 0.01
    cp = drift_direct.direct_drift_coefficients(kr, tau, n_panels=160)
    cm = drift_direct.direct_drift_coefficients(kr, -tau, n_panels=160)
    c0 = drift_direct.direct_drift_coefficients(kr, 0.0, n_panels=160)
    off = [(0, 1), (1, 0)]
    for i, j in off:
        assert abs((cp - c0)[i, j] + (cm - c0)[i, j]) < 0.02 * abs((cp - c0)[i, j])
    s = SectionSolver(semicircle(1.0), 160, rho=1.0, g=1.0)
    c_tau = s.solve(np.sqrt(kr), drift=True).drift.radiation_tau0
    for i, j in off:
        assert abs(c0[i, j] + tau * c_tau[i, j] - cp[i, j]) < 0.02 * abs(cp[i, j] - c0[i, j])


def test_drift_exciting_force_structure():
    """Scattering O(tau): head-sea-like incidence (nu0 = 0) on a symmetric section gives no heave change but a
    sway (and roll) force; the result is linear in nu0 where only the scattering potential depends on it."""
    s = SectionSolver(semicircle(1.0), 60, rho=1.0, g=1.0)
    omega = 1.0
    K = omega**2
    r = s.solve(omega, waves=[(K, 0.0), (K, K), (K, -K)], drift=True)
    f = r.drift.excitation_tau
    scale = np.abs(f).max()
    assert abs(f[0, 1]) < 1e-9 * scale           # nu0 = 0: heave unchanged (App. B pattern for F3)
    assert abs(f[0, 0]) > 1e-3 * scale           # but a sway force appears
    # mirror symmetry: waves from the other side flip sway and roll, keep heave -> with drift the same holds
    # for the O(tau) force with the drift direction reversed, i.e. F_tau(-nu0) = -mirror(F_tau(nu0))
    sign = np.array([-1, 1, -1])
    assert np.allclose(f[2], -sign * f[1], rtol=1e-6, atol=1e-9 * scale)
