"""Fluid-memory models (hydro.timedomain.memory): a synthetic system with a known rational memory, the S-175 strip
theory at Fn 0.15, and the exact discretisation. docs/theory/radiation_memory.md."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from hydro.timedomain import memory as rm
from hydro.timedomain.memory import (MODES, TAPER_FRACTION, convolution_memory, discretise,
                                    estimate_infinite_frequency, fit_state_space, ogilvie_added_mass,
                                    retardation_functions)

# ----------------------------------------------------------------------------------------------- synthetic system
# K^_ij(s) = (b1 s + b0)/(s^2 + a1 s + a0): second order, K(0) = b1; A = A_inf + Im K^/w, B = B_inf + Re K^.
SYN = {(1, 1): (1.5e7, 0.0, 0.9, 0.64),        # heave: zero at the origin (B(0) = 0)
       (3, 3): (4.0e10, 2.0e9, 1.1, 0.81),      # pitch: B(0) != 0
       (1, 3): (2.0e8, -4.0e7, 0.8, 0.5),       # heave-pitch, with an antisymmetric B_inf (a speed term)
       (3, 1): (-1.0e8, 6.0e7, 0.8, 0.5),
       (0, 0): (2.0e7, 0.0, 0.7, 0.49),
       (2, 2): (8.0e7, 0.0, 0.7, 0.49),
       (4, 4): (6.0e10, 0.0, 0.8, 0.6)}
SYN_A_INF = np.diag([1.1e7, 2.9e7, 2.3e8, 2.9e10, 2.7e10])
SYN_A_INF[1, 3] = SYN_A_INF[3, 1] = 1.0e8
SYN_B_INF = np.zeros((5, 5))
SYN_B_INF[1, 3], SYN_B_INF[3, 1] = 1.5e8, -1.5e8


def _tf(c, s):
    b1, b0, a1, a0 = c
    return (b1 * s + b0) / (s * s + a1 * s + a0)


def _impulse(c, t):
    b1, b0, a1, a0 = c
    p1, p2 = np.roots([1.0, a1, a0])
    r1, r2 = (b1 * p1 + b0) / (p1 - p2), (b1 * p2 + b0) / (p2 - p1)
    return (r1 * np.exp(p1 * t) + r2 * np.exp(p2 * t)).real


@pytest.fixture(scope="module")
def syn():
    w = np.geomspace(0.05, 3.0, 96)
    A = np.repeat(SYN_A_INF[None], w.size, 0)
    B = np.repeat(SYN_B_INF[None], w.size, 0)
    for (i, j), c in SYN.items():
        K = _tf(c, 1j * w)
        A[:, i, j] += K.imag / w
        B[:, i, j] += K.real
    est = estimate_infinite_frequency(w, A, B)
    ss = fit_state_space(w, A, B, est.A_inf, est.B_inf, D=est.D, t_max=est.t_max, tail=est.tail)
    return dict(w=w, A=A, B=B, est=est, ss=ss)


def test_tail_integral_and_filon_are_exact():
    for p in (1.2, 2.0, 3.5):
        assert rm._tail_integral(p, 0.0)[0] == pytest.approx(1 / (p - 1), rel=1e-12)
        for tau in (1e-3, 0.7, 12.0, 900.0):
            ref = quad(lambda u: u**-p, 1, np.inf, weight="cos", wvar=tau, limlst=200)[0]
            assert rm._tail_integral(p, tau)[0] == pytest.approx(ref, abs=1e-8)
    x = np.linspace(0.1, 3.0, 40)
    f = np.sin(x)
    for s in (0.0, 0.3, 17.0):
        for kind, fun in (("cos", np.cos), ("sin", np.sin)):
            ref = quad(lambda y: np.interp(y, x, f) * fun(s * y), x[0], x[-1], points=x[1:-1], limit=200)[0]
            assert rm._filon(x, f[:, None], s, kind)[0, 0] == pytest.approx(ref, abs=1e-12)


def test_synthetic_infinite_frequency(syn):
    est = syn["est"]
    A_inf, B_inf = est                                   # unpacks as a pair
    for (i, j) in [(k, k) for k in range(5)] + [(1, 3), (3, 1)]:
        assert A_inf[i, j] == pytest.approx(SYN_A_INF[i, j], rel=1e-3), MODES[i] + "-" + MODES[j]
    assert np.count_nonzero(est.B_inf_kept) == 2 and est.B_inf_kept[1, 3] and est.B_inf_kept[3, 1]
    assert B_inf[1, 3] == pytest.approx(1.5e8, rel=5e-3) and B_inf[3, 1] == -B_inf[1, 3]
    assert not est.D_kept.any()                          # Kramers-Kronig consistent data: no 1/w^2 term
    assert np.all(est.A_scatter[1, 1] < 1e-3 * SYN_A_INF[1, 1])


def test_synthetic_retardation_functions(syn):
    est, w, B = syn["est"], syn["w"], syn["B"]
    t = np.linspace(0.0, (1 - TAPER_FRACTION) * est.t_max, 3001)
    K = retardation_functions(w, B, est.B_inf, t, tail=est.tail, t_max=est.t_max)
    for (i, j), c in SYN.items():
        Ke = _impulse(c, t)
        err = np.abs(K[:, i, j] - Ke) / np.abs(Ke).max()
        if est.B_inf_kept[i, j]:
            # the estimated B_inf (0.1 %) enters K near t = 0 through the band edge; resolved times are exact
            assert err[t >= 2 * math.pi / w[-1]].max() < 1e-3 and err.max() < 1e-2
        else:
            assert err.max() < 1e-3, (MODES[i], MODES[j], err.max())
    # with the default tail fit and the true B_inf
    K2 = retardation_functions(w, B, SYN_B_INF, t, t_max=est.t_max)
    Ke = _impulse(SYN[(1, 1)], t)
    assert np.abs(K2[:, 1, 1] - Ke).max() < 1e-3 * np.abs(Ke).max()


def test_synthetic_ogilvie_consistency(syn):
    est, w, A, B = syn["est"], syn["w"], syn["A"], syn["B"]
    t = np.linspace(0.0, est.t_max, int(est.t_max / 0.02) + 1)
    K = retardation_functions(w, B, est.B_inf, t, tail=est.tail, t_max=est.t_max)
    A_rec = ogilvie_added_mass(w, K, t, est.A_inf, est.D)
    for (i, j) in SYN:
        assert np.abs(A_rec[:, i, j] - A[:, i, j]).max() < 0.01 * np.abs(A[:, i, j]).max()
        assert np.abs(A_rec[:, i, j] - A[:, i, j]).max() < 1e-3 * np.abs(A[:, i, j]).max()


def test_synthetic_state_space(syn):
    ss = syn["ss"]
    assert set(ss.fits) == set(SYN)                      # the zero couplings are skipped
    for (i, j), f in ss.fits.items():
        assert f.order == 2, f.name
        assert min(f.r2_real, f.r2_imag, f.r2_K) > 0.999
        b1, b0, a1, a0 = SYN[(i, j)]
        true = np.sort_complex(np.roots([1.0, a1, a0]))
        got = np.sort_complex(np.concatenate([f.poles_real, f.poles_complex, np.conj(f.poles_complex)]))
        assert np.allclose(got, true, rtol=1e-3, atol=1e-4)
        if i == j:
            assert f.passive
    assert ss.n_states == 14 and np.all(ss.poles().real < 0)
    assert ss.Ar.shape == (14, 14) and ss.Br.shape == (14, 5) and ss.Cr.shape == (5, 14)
    # the realisation reproduces the rational functions
    w = np.array([0.1, 0.7, 2.0])
    H = ss.frequency_response(w)
    Hs = np.einsum("ik,wkl,lj->wij", ss.Cr, np.linalg.inv(1j * w[:, None, None] * np.eye(14) - ss.Ar), ss.Br)
    assert np.allclose(H, Hs, rtol=1e-9, atol=1e-9 * np.abs(H).max())
    print("\n" + ss.report())


def _chirp(t, w0=0.15, w1=2.0):
    T = t[-1]
    env = np.clip(np.minimum(t, T - t) / (0.1 * T), 0.0, 1.0) ** 2
    phase = w0 * t + 0.5 * (w1 - w0) * t**2 / T
    xd = np.empty((t.size, 5))
    for k in range(5):
        xd[:, k] = env * np.sin(phase + 1.3 * k) * (1.0, 0.8, 0.05, 0.02, 0.03)[k]
    return xd


def _memory_comparison(ss, omega, B, B_inf, tail, t_max, dt=0.05, T=600.0):
    t = np.arange(0.0, T, dt)
    xd = _chirp(t)
    tk = np.arange(0.0, t_max + dt / 2, dt)
    K = retardation_functions(omega, B, B_inf, tk, tail=tail, t_max=t_max)
    Kc = np.zeros_like(K)
    for (i, j) in ss.fits:                               # the same couplings as the state space
        Kc[:, i, j] = K[:, i, j]
    mu_conv = convolution_memory(Kc, dt, xd)
    mu_ss = discretise(ss, dt, "foh").simulate(xd)
    return mu_conv, mu_ss


def test_synthetic_state_space_matches_convolution(syn):
    est = syn["est"]
    mu_c, mu_s = _memory_comparison(syn["ss"], syn["w"], syn["B"], est.B_inf, est.tail, est.t_max)
    for i in range(5):
        rms = np.sqrt(np.mean(mu_c[:, i] ** 2))
        assert np.sqrt(np.mean((mu_s[:, i] - mu_c[:, i]) ** 2)) < 0.005 * rms, MODES[i]


# ------------------------------------------------------------------------------------------- S-175 at Fn 0.15
MATTER = [("heave", "heave"), ("pitch", "pitch"), ("heave", "pitch"), ("pitch", "heave"), ("sway", "sway"),
          ("roll", "roll"), ("yaw", "yaw"), ("sway", "roll"), ("roll", "sway"), ("sway", "yaw"), ("yaw", "sway"),
          ("roll", "yaw"), ("yaw", "roll")]


@pytest.fixture(scope="module")
def s175(small_table_path):
    # the radiation grid of the S-175 at Fn 0.15 (omega_grid, A_grid, B_grid, A_inf depend on the speed and the
    # grid only, not on the table's wave frequencies or headings): those of the small_table_path fixture
    from hydro.tables.table import load_tables

    d = load_tables(small_table_path).arrays
    w, A, B = d["omega_grid"], d["A_grid"][0], d["B_grid"][0]
    est = estimate_infinite_frequency(w, A, B, A_inf_hint=d["A_inf"][0])
    ss = fit_state_space(w, A, B, est.A_inf, est.B_inf, D=est.D, t_max=est.t_max, tail=est.tail)
    ss_fine = fit_state_space(w, A, B, est.A_inf, est.B_inf, D=est.D, t_max=est.t_max, tail=est.tail,
                              r2_target=0.999)
    return dict(w=w, A=A, B=B, est=est, ss=ss, ss_fine=ss_fine, A_inf_table=d["A_inf"][0], U=float(d["speed"][0]))


def test_s175_fit_quality(s175):
    ss = s175["ss"]
    print("\nS-175, Fn 0.15\n" + ss.report())
    for a, b in MATTER:
        f = ss.fits[(MODES.index(a), MODES.index(b))]
        assert f.r2_real >= 0.99 and f.r2_imag >= 0.99, f.name
        assert f.order <= 12
        if a == b:
            assert f.passive, f.name
    # symmetric-hull zeros (sway-heave, roll-pitch, ...) are skipped as negligible
    assert (0, 1) not in ss.fits and (2, 3) not in ss.fits and (3, 4) not in ss.fits
    assert np.all(ss.poles().real < 0)


def test_s175_infinite_frequency(s175):
    est, Ah, U = s175["est"], s175["A_inf_table"], s175["U"]
    print("\n" + est.report())
    for k in range(5):                                   # Ogilvie fit against the independent 2D a(inf) integral
        assert est.A_inf[k, k] == pytest.approx(Ah[k, k], rel=5e-3), MODES[k]
    assert np.allclose(est.B_inf, -est.B_inf.T) and np.all(np.diag(est.B_inf) == 0)
    # strip theory: B35(inf) = U A33(inf), B26(inf) = -U A22(inf) (no end terms)
    assert est.B_inf[1, 3] == pytest.approx(U * Ah[1, 1], rel=0.03)
    assert est.B_inf[0, 4] == pytest.approx(-U * Ah[0, 0], rel=0.05)
    assert est.B_inf[0, 2] == 0.0                        # zero-speed coupling: no B_inf
    # the forward-speed 1/w^2 terms of A: yaw (U^2 A22 / w^2) and pitch (U^2 A33 / w^2) need D > 0
    assert est.D_kept[4, 4] and est.D[4, 4] > 0 and est.D_kept[3, 3] and est.D[3, 3] > 0


def test_s175_ogilvie_consistency(s175):
    est = s175["est"]
    sel = [(MODES.index(a), MODES.index(b)) for a, b in MATTER]
    worst_above = max(est.ogilvie_error_above[i, j] for i, j in sel)
    worst_all = max(est.ogilvie_error[i, j] for i, j in sel)
    print(f"\nOgilvie reconstruction error: {worst_above:.4f} (w >= 2 w_min), {worst_all:.4f} (whole grid)")
    # whole grid for the Kramers-Kronig consistent couplings; above the lowest octave for the forward-speed ones
    # whose 2D strip-theory low-frequency behaviour (log and 1/w singularities) no finite model follows
    assert worst_above < 0.01
    for a, b in [("sway", "sway"), ("roll", "roll"), ("sway", "roll"), ("sway", "yaw"), ("roll", "yaw"),
                 ("yaw", "yaw"), ("heave", "heave")]:
        assert est.ogilvie_error[MODES.index(a), MODES.index(b)] < 0.025
    # and directly from ogilvie_added_mass on a user grid
    w, A, B = s175["w"], s175["A"], s175["B"]
    t = np.linspace(0.0, est.t_max, int(est.t_max / 0.05) + 1)
    K = retardation_functions(w, B, est.B_inf, t, tail=est.tail, t_max=est.t_max)
    A_rec = ogilvie_added_mass(w, K, t, est.A_inf, est.D)
    m = w >= 2 * w[0]
    for i, j in sel:
        scale = np.abs(A[:, i, j] - est.D[i, j] / w**2).max()
        assert np.abs(A_rec[m, i, j] - A[m, i, j]).max() < 0.01 * scale, (MODES[i], MODES[j])


def test_s175_state_space_matches_convolution(s175):
    """Chirp 0.15-2 rad/s in all five modes; reference: trapezoidal convolution with K(t) sampled at dt = 0.01 s (the
    tail of B makes K(t) cusped at t = 0, so the trapezoidal reference needs a fine step). R2 >= 0.999 fits: every
    output within 2 % RMS (found: <= 1.3 %); the default R2 >= 0.99 fits: within 2.5 % (found: <= 1.9 %)."""
    est = s175["est"]
    for key, tol in (("ss_fine", 0.02), ("ss", 0.025)):
        mu_c, mu_s = _memory_comparison(s175[key], s175["w"], s175["B"], est.B_inf, est.tail, est.t_max, dt=0.01,
                                        T=300.0)
        for i in range(5):
            rms = np.sqrt(np.mean(mu_c[:, i] ** 2))
            err = np.sqrt(np.mean((mu_s[:, i] - mu_c[:, i]) ** 2)) / rms
            print(f"{key} {MODES[i]}: RMS error {err:.4f}")
            assert err < tol, (key, MODES[i], err)


def test_s175_total_impedance(s175):
    """The time-domain model's radiation impedance -w^2 A_inf + i w B_inf + i w K^_fit + C_speed reproduces the
    strip theory's -w^2 A + i w B (the D/w^2 part enters as the stiffness C_speed = -D)."""
    w, A, B, ss = s175["w"], s175["A"], s175["B"], s175["ss_fine"]
    W = w[:, None, None]
    H = -W**2 * A + 1j * W * B
    Hm = -W**2 * ss.A_inf + 1j * W * ss.B_inf + 1j * W * ss.frequency_response(w) + ss.C_speed[None]
    m = w >= 2 * w[0]
    for (i, j), f in ss.fits.items():
        assert np.abs(Hm[m, i, j] - H[m, i, j]).max() < 0.025 * np.abs(H[m, i, j]).max(), f.name
    assert ss.C_speed[4, 4] < 0          # the yaw Munk moment: -U^2 A22(0) of the strip theory
    assert ss.C_speed[4, 4] == pytest.approx(-s175["U"] ** 2 * A[0, 0, 0], rel=0.01)


def test_build_memory_and_named_couplings(syn):
    w, A, B = syn["w"], syn["A"], syn["B"]
    ss = rm.build_memory(w, A, B, couplings=[("heave", "heave"), ("heave", "pitch")])
    assert set(ss.fits) == {(1, 1), (1, 3)} and ss.estimate is not None
    assert ss.estimate.A_hint is None
    # an unreachable target is reported, not hidden
    ss2 = fit_state_space(w, A, B, ss.A_inf, ss.B_inf, couplings=[(1, 1)], r2_target=0.999, max_order=1)
    assert ss2.fits[(1, 1)].order == 1 and not ss2.fits[(1, 1)].target_met


# -------------------------------------------------------------------------------------------- discretisation
def _rk4(Ar, Br, u_of_t, t_end, n, z0=None):
    z = np.zeros(Ar.shape[0]) if z0 is None else np.array(z0, float)
    h = t_end / n
    t = 0.0
    f = lambda t, z: Ar @ z + Br @ u_of_t(t)
    for _ in range(n):
        k1 = f(t, z)
        k2 = f(t + h / 2, z + h / 2 * k1)
        k3 = f(t + h / 2, z + h / 2 * k2)
        k4 = f(t + h, z + h * k3)
        z = z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += h
    return z


@pytest.mark.parametrize("method", ["zoh", "foh"])
def test_discretisation_is_exact(syn, method):
    ss = syn["ss"]
    dt, n = 0.2, 60
    rng = np.random.default_rng(3)
    u = rng.normal(size=(n + 1, 5))
    d = discretise(ss, dt, method)
    mu = d.simulate(u)
    # fine-step RK4 with the same hold of the input (piecewise constant / piecewise linear)
    z = np.zeros(ss.n_states)
    for k in range(n):
        if method == "zoh":
            uk = lambda t, k=k: u[k]
        else:
            uk = lambda t, k=k: u[k] + (u[k + 1] - u[k]) * t / dt
        z = _rk4(ss.Ar, ss.Br, uk, dt, 40, z0=z)  # one step from the current state, 40 RK4 sub-steps
        assert np.allclose(ss.Cr @ z, mu[k + 1], rtol=1e-7, atol=1e-9 * np.abs(mu).max())


def test_discrete_smooth_input_converges(syn):
    """For a smooth input the FOH step is second order and the ZOH step first order in dt (against fine RK4)."""
    ss = syn["ss"]
    T = 6.0
    u_of_t = lambda t: np.array([np.sin(0.9 * t), np.cos(0.5 * t), 0.0, np.sin(0.3 * t + 1), 0.2 * t])
    ref = ss.Cr @ _rk4(ss.Ar, ss.Br, u_of_t, T, 6000)
    errs = {}
    for method in ("zoh", "foh"):
        for dt in (0.1, 0.05):
            n = int(round(T / dt))
            u = np.array([u_of_t(k * dt) for k in range(n + 1)])
            errs[method, dt] = np.abs(discretise(ss, dt, method).simulate(u)[-1] - ref).max()
    assert errs["foh", 0.05] < 1e-3 * np.abs(ref).max()
    assert 3.0 < errs["foh", 0.1] / errs["foh", 0.05] < 5.0          # second order
    assert 1.6 < errs["zoh", 0.1] / errs["zoh", 0.05] < 2.5          # first order


def test_convolution_memory_trapezoid():
    dt = 0.01
    t = np.arange(0.0, 5.0, dt)
    K = np.exp(-t)
    mu = convolution_memory(K, dt, np.ones_like(t))
    assert np.abs(mu - (1 - np.exp(-t))).max() < dt**2       # trapezoid: O(dt^2)
    K5 = np.zeros((t.size, 5, 5))
    K5[:, 1, 3] = K
    xd = np.zeros((t.size, 5))
    xd[:, 3] = 1.0
    mu5 = convolution_memory(K5, dt, xd)
    assert np.allclose(mu5[:, 1], mu) and np.all(mu5[:, [0, 2, 3, 4]] == 0)


def test_input_validation():
    w = np.geomspace(0.05, 3.0, 20)
    A = np.zeros((20, 5, 5))
    with pytest.raises(ValueError):
        estimate_infinite_frequency(w[::-1], A, A)
    with pytest.raises(ValueError):
        retardation_functions(w[:5], A[:5], np.zeros((5, 5)), np.zeros(3))
    with pytest.raises(ValueError):
        discretise(type("S", (), dict(Ar=np.eye(1), Br=np.ones((1, 5)), Cr=np.ones((5, 1))))(), -0.1)
