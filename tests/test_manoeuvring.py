"""Tests of the Son & Nomoto (1982) manoeuvring model (hydro.manoeuvring).

The reference implementation below is written from the published equations (docs/theory/manoeuvring.md, which
follows Son & Nomoto 1982 as tabulated in MSS CRAFT/SHIP/models/container.m): scalar, one state at a time, the
coefficients read straight from the shipped TOML with tomllib, the sway-roll-yaw accelerations by solving the mass
system with numpy.linalg.solve at every call. It shares no code with the library.
"""

from __future__ import annotations

import math
import tomllib
from importlib import resources

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hydro.manoeuvring import (
    CoefficientError,
    ManoeuvringModel,
    coefficients_from_dict,
    drift_angle_beta0,
    load_coefficients,
    loading_from_ship,
    plot_manoeuvre,
    seakeeping_inputs,
    straight_run_speed,
    turning_circle,
    zigzag,
)

DEG = math.pi / 180.0


def _raw():
    with resources.as_file(resources.files("hydro.data") / "container_son_nomoto.toml") as p, open(p, "rb") as fh:
        return tomllib.load(fh)


RAW = _raw()
C = {k: v for tab in RAW.values() if isinstance(tab, dict) for k, v in tab.items()}


def oracle_rates(x, cmd, c=C):
    """dx/dt of state x = (u, v, r, x, y, psi, p, phi, delta, n[rpm]) under cmd = (delta_c [rad], n_c [rpm])."""
    u_, v_, r_, _, _, psi, p_, phi, delta, n_rpm = (float(q) for q in x)
    L = c["L"]
    U = math.hypot(u_, v_)
    u, v, r, p = u_ / U, v_ / U, r_ * L / U, p_ * L / U
    n = n_rpm / 60.0
    # rudder servo: command saturated at the limit, first-order 1 s, rate-limited (MSS container.m)
    dmax = c["rudder_max_deg"] * DEG
    dc = max(-dmax, min(dmax, cmd[0]))
    ddot = (dc - delta) / c["rudder_time_constant_s"]
    rate = c["rudder_rate_max_deg_s"] * DEG
    if abs(ddot) > rate:
        ddot = math.copysign(rate, ddot)
    # shaft: first order, T_m = 5.65/n (n in rps) above 0.3 rps, else 18.83 s; command saturated at 160 rpm
    nc = min(cmd[1], c["shaft_max_rpm"]) / 60.0
    Tm = c["shaft_time_constant_coefficient"] / n if n > c["shaft_low_speed_rps"] else c["shaft_time_constant_low_s"]
    ndot = (nc - n) / Tm * 60.0
    # propeller
    uP = u * (1 - c["wp"]) + u * c["tau"] * ((v + c["xp"] * r) ** 2 + c["cpv"] * v + c["cpr"] * r)
    J = uP * U / (n * c["D"])
    KT = c["KT0"] + c["KT1"] * J
    T = 2 * c["rho"] * c["D"] ** 4 * KT * n * abs(n) / (c["rho"] * U ** 2 * L ** 2)
    # rudder
    uR = uP * c["epsilon"] * math.sqrt(1 + 8 * c["kk"] * KT / (math.pi * J ** 2))
    vR = c["ga"] * v + c["cRr"] * r + c["cRrrr"] * r ** 3 + c["cRrrv"] * r ** 2 * v
    aR = delta + math.atan(vR / uR)
    Lam = c["rudder_aspect_ratio"]
    FN = -(c["lift_a"] * Lam / (Lam + c["lift_b"])) * (c["AR"] / L ** 2) * (uR ** 2 + vR ** 2) * math.sin(aR)

    def hull(f):
        return (c[f + "v"] * v + c[f + "r"] * r + c[f + "p"] * p + c[f + "phi"] * phi + c[f + "vvv"] * v ** 3
                + c[f + "rrr"] * r ** 3 + c[f + "vvr"] * v ** 2 * r + c[f + "vrr"] * v * r ** 2
                + c[f + "vvphi"] * v ** 2 * phi + c[f + "vphiphi"] * v * phi ** 2 + c[f + "rrphi"] * r ** 2 * phi
                + c[f + "rphiphi"] * r * phi ** 2)

    m, mx, my = c["m"], c["mx"], c["my"]
    W = c["rho"] * c["g"] * c["nabla"] / (c["rho"] * L ** 2 * U ** 2 / 2)
    X = (c["Xuu"] * u ** 2 + (1 - c["t"]) * T + c["Xvr"] * v * r + c["Xvv"] * v ** 2 + c["Xrr"] * r ** 2
         + c["Xphiphi"] * phi ** 2 + c["cRX"] * FN * math.sin(delta) + (m + my) * v * r)
    Y = hull("Y") + (1 + c["aH"]) * FN * math.cos(delta) - (m + mx) * u * r
    K = (hull("K") - (1 + c["aH"]) * c["zR"] * FN * math.cos(delta) + mx * c["lx"] * u * r
         - W * (c["GM"] / L) * phi)
    N = hull("N") + (c["xR"] + c["aH"] * c["xH"]) * FN * math.cos(delta)
    M = np.array([[m + my, -my * c["ly"], my * c["alphay"]],
                  [-my * c["ly"], c["Ix"] + c["Jx"], 0.0],
                  [my * c["alphay"], 0.0, c["Iz"] + c["Jz"]]])
    vd, pd, rd = np.linalg.solve(M, [Y, K, N])       # non-dimensional accelerations
    return np.array([X / (m + mx) * U ** 2 / L,
                     vd * U ** 2 / L,
                     rd * U ** 2 / L ** 2,
                     U * (u * math.cos(psi) - v * math.sin(psi) * math.cos(phi)),
                     U * (u * math.sin(psi) + v * math.cos(psi) * math.cos(phi)),
                     r * U / L * math.cos(phi),
                     pd * U ** 2 / L ** 2,
                     p_,
                     ddot,
                     ndot])


@pytest.fixture(scope="module")
def model():
    return ManoeuvringModel(load_coefficients())


def _random_states(rng, n):
    x = np.zeros((n, 10))
    x[:, 0] = rng.uniform(2.0, 11.0, n)
    x[:, 1] = rng.uniform(-1.5, 1.5, n)
    x[:, 2] = rng.uniform(-0.02, 0.02, n)
    x[:, 3:5] = rng.uniform(-3000, 3000, (n, 2))
    x[:, 5] = rng.uniform(-7, 7, n)
    x[:, 6] = rng.uniform(-0.03, 0.03, n)
    x[:, 7] = rng.uniform(-0.25, 0.25, n)
    x[:, 8] = rng.uniform(-0.18, 0.18, n)
    x[:, 9] = rng.uniform(5.0, 160.0, n)       # both sides of the 0.3 rps (18 rpm) shaft time-constant switch
    cmd = np.stack([rng.uniform(-0.4, 0.4, n), rng.uniform(0.0, 250.0, n)], axis=1)  # includes saturated ones
    return x, cmd


# ------------------------------------------------------------------ equations against the reference implementation
def test_derivatives_match_reference_at_random_states(model):
    rng = np.random.default_rng(1982)
    x, cmd = _random_states(rng, 300)
    ref = np.array([oracle_rates(a, b) for a, b in zip(x, cmd)])
    lib_batch = model.derivatives(x, cmd)
    lib_single = np.array([model.derivatives(a, b) for a, b in zip(x, cmd)])
    # the same formulas in another order: round-off only (measured <= 5e-16 of each component's size over the
    # sample). Each component against its own size; 1e-12 leaves room for cancellation among a force's terms.
    scale = np.max(np.abs(ref), axis=0)
    for name, lib in (("batch", lib_batch), ("single", lib_single)):
        err = np.abs(lib - ref)
        assert np.all(err <= 1e-12 * scale), (name, (err / scale).max(axis=0))


def _oracle_run(x0, cmd, t_eval):
    sol = solve_ivp(lambda t, y: oracle_rates(y, cmd), (0.0, t_eval[-1]), x0, method="DOP853", t_eval=t_eval,
                    rtol=1e-11, atol=1e-11)
    assert sol.success
    return sol.y.T


def test_turning_circle_matches_reference_integration(model):
    """10 deg turning circle over 400 s (past 180 deg of heading change): library RK4 at dt = 0.2 s against the
    reference equations integrated by DOP853 at rtol 1e-11. The difference is the RK4 truncation error: it must
    shrink ~16x when dt is halved (4th order; > 8x asserted), and be below 0.1 mm in position and 1e-7 rad in
    heading (measured 3e-6 m and 3e-9 rad: a 30x margin for other platforms' round-off in the reference)."""
    res = turning_circle(model, rudder_deg=10.0, rpm=80.0, dt=0.2, duration=400.0)
    ref = _oracle_run(res.states[0], (10 * DEG, 80.0), res.t)
    half = turning_circle(model, rudder_deg=10.0, rpm=80.0, dt=0.1, duration=400.0)
    e1 = np.abs(res.states - ref).max(axis=0)
    e2 = np.abs(half.states[::2] - ref).max(axis=0)
    assert e1[3:5].max() < 1e-4 and e1[5] < 1e-7, e1
    assert e1[[0, 1, 6]].max() < 1e-6 and e1[[2, 7]].max() < 1e-7, e1
    # the rudder angle leaves its rate limit inside a step at t = 1 s (a kink of the right-hand side, where RK4 is
    # locally of low order): 5e-7 rad there, decaying with the servo's 1 s time constant
    assert e1[8] < 2e-6, e1
    # order of convergence on the states that are not at round-off already
    ratio = e1[[3, 4, 5]] / e2[[3, 4, 5]]
    assert np.all(ratio > 8.0), ratio
    # and the heading did pass 180 deg: the comparison covers the tactical diameter
    assert res.heading_change_deg[-1] > 180.0


def test_zigzag_matches_reference_integration(model):
    """10/10 zig-zag, 360 s: the reference integrates between reversals with DOP853 and locates each reversal with
    a terminal event (exactly where psi - psi0 = +-10 deg); the library switches inside the RK4 step at the Hermite
    crossing. At dt = 0.2 s: switch times within 1e-3 s, heading within 1e-3 deg over the run, overshoots within
    1e-3 deg (figures quoted to 0.01 deg). RK4 is locally of low order where the rudder leaves its rate limit inside
    a step, so the error falls ~10x (not 16x) per halving of dt: the dt = 0.1 s run must be at least 4x closer."""
    dt, T = 0.2, 360.0
    res = zigzag(model, rudder_deg=10.0, heading_change_deg=10.0, rpm=80.0, dt=dt, duration=T)
    half = zigzag(model, rudder_deg=10.0, heading_change_deg=10.0, rpm=80.0, dt=dt / 2, duration=T)
    x = res.states[0].copy()
    t0, sign, switches = 0.0, 1.0, []
    ts, ys = [], []
    while t0 < T - 1e-9:
        target = sign * 10 * DEG

        def ev(t, y, target=target, sign=sign):
            return sign * (y[5] - target)
        ev.terminal, ev.direction = True, 1.0
        grid = res.t[(res.t > t0 + 1e-12) & (res.t <= T + 1e-12)]
        sol = solve_ivp(lambda t, y, s=sign: oracle_rates(y, (s * 10 * DEG, 80.0)), (t0, T), x, method="DOP853",
                        rtol=1e-11, atol=1e-11, events=ev, dense_output=True)
        t_end = sol.t[-1]
        keep = grid[grid <= t_end]
        ts.append(keep)
        ys.append(sol.sol(keep).T)
        x, t0 = sol.y[:, -1], t_end
        if sol.status == 1:
            switches.append(t_end)
            sign = -sign
    t_ref = np.concatenate(ts)
    y_ref = np.concatenate(ys)
    assert np.allclose(t_ref, res.t[1:])
    assert len(switches) == len(res.switch_times) >= 3
    assert np.abs(np.array(switches) - res.switch_times).max() < 1e-3
    err = np.abs(res.states[1:, 5] - y_ref[:, 5]).max()
    assert err < 1e-3 * DEG, err
    assert np.abs(half.states[2::2, 5] - y_ref[:, 5]).max() < err / 4
    # overshoots of the reference from its dense heading history
    fig = res.figures()
    tt = np.linspace(0, T, 360001)
    psi = np.interp(tt, t_ref, y_ref[:, 5])
    first = np.degrees(psi[(tt > switches[0]) & (tt < switches[1])].max()) - 10.0
    second = -np.degrees(psi[(tt > switches[1]) & (tt < switches[2])].min()) - 10.0
    assert abs(fig["first_overshoot_deg"] - first) < 1e-3, (fig, first)
    assert abs(fig["second_overshoot_deg"] - second) < 1e-3, (fig, second)


# ------------------------------------------------------------------ linear course stability
def _linear_system(c, u0, n_rpm):
    """Linear sway-roll-yaw system about the straight run at surge speed u0 [m/s], shaft n_rpm, derived by hand
    from the published equations: states (v, r, p, phi) dimensional, input delta. Returns A (4x4), b (4,), and the
    non-dimensional sway-yaw derivatives (Yv, Yr - (m+mx), Nv, Nr) including the rudder-inflow terms."""
    L, U = c["L"], u0
    n = n_rpm / 60.0
    uP = 1 - c["wp"]                                  # u' = 1 at first order
    J = uP * U / (n * c["D"])
    KT = c["KT0"] + c["KT1"] * J
    uR = uP * c["epsilon"] * math.sqrt(1 + 8 * c["kk"] * KT / (math.pi * J ** 2))
    Lam = c["rudder_aspect_ratio"]
    f = -(c["lift_a"] * Lam / (Lam + c["lift_b"])) * (c["AR"] / L ** 2)
    # F_N ~ f uR^2 (delta + vR/uR) = f uR^2 delta + f uR (ga v' + cRr r')
    FN_d, FN_v, FN_r = f * uR ** 2, f * uR * c["ga"], f * uR * c["cRr"]
    aY, aK, aN = 1 + c["aH"], -(1 + c["aH"]) * c["zR"], c["xR"] + c["aH"] * c["xH"]
    m, mx, my = c["m"], c["mx"], c["my"]
    W = c["g"] * c["nabla"] / (L ** 2 * U ** 2 / 2)
    # rows Y, K, N; columns v', r', p', phi, delta
    F = np.array([
        [c["Yv"] + aY * FN_v, c["Yr"] + aY * FN_r - (m + mx), c["Yp"], c["Yphi"], aY * FN_d],
        [c["Kv"] + aK * FN_v, c["Kr"] + aK * FN_r + mx * c["lx"], c["Kp"], c["Kphi"] - W * c["GM"] / L, aK * FN_d],
        [c["Nv"] + aN * FN_v, c["Nr"] + aN * FN_r, c["Np"], c["Nphi"], aN * FN_d]])
    M = np.array([[m + my, -my * c["ly"], my * c["alphay"]], [-my * c["ly"], c["Ix"] + c["Jx"], 0.0],
                  [my * c["alphay"], 0.0, c["Iz"] + c["Jz"]]])
    G = np.linalg.solve(M, F)                          # rows v'dot, p'dot, r'dot (non-dimensional)
    # dimensional: v = U v', r = U r'/L, p = U p'/L; d/dt = (U/L) d/dt'
    to_nd = np.array([1 / U, L / U, L / U, 1.0])       # (v, r, p, phi) -> (v', r', p', phi)
    A = np.zeros((4, 4))
    b = np.zeros(4)
    scale = {0: U ** 2 / L, 1: U ** 2 / L ** 2, 2: U ** 2 / L ** 2}   # v, r, p rows
    row_of = {0: 0, 1: 2, 2: 1}                        # state index -> row of G (v, r, p)
    for i in range(3):
        A[i] = G[row_of[i], :4] * to_nd * scale[i]
        b[i] = G[row_of[i], 4] * scale[i]
    A[3, 2] = 1.0                                      # phi-dot = p
    # reorder columns of A from (v', r', p', phi) -> states (v, r, p, phi): already in that order
    nd = (F[0, 0], F[0, 1], F[2, 0], F[2, 1])
    return A, b, nd


def test_linear_course_stability_and_yaw_gain(model):
    """Independently derived linear indices: the course-stability criterion C = Yv (Nr - m xG) - Nv (Yr - m') > 0
    (stable; m' = m + mx) from the hand-linearised derivatives, the linear system's eigenvalues, its steady yaw-rate
    gain and its slowest time constant, against (a) the library's numerical Jacobian and (b) the nonlinear model's
    response to a 0.2 deg rudder step (nonlinear terms are O(r'^2) ~ 1e-5 relative there; the surge speed drop in
    the turn and the rudder drag are second order too: 0.5 % tolerance)."""
    rpm = 80.0
    u0 = model.straight_run_speed(rpm)
    A, b, (Yv, Yr_m, Nv, Nr) = _linear_system(C, u0, rpm)
    Cstab = Yv * Nr - Nv * Yr_m
    assert Cstab > 0.0                                  # straight-line stable, as Son & Nomoto's ship
    eig = np.linalg.eigvals(A)
    assert np.all(eig.real < 0.0), eig
    # (a) numerical Jacobian of the library at the straight run
    x0 = model.straight_run_state(rpm)
    idx = [1, 2, 6, 7]
    Jn = np.zeros((4, 4))
    for j, k in enumerate(idx):
        h = 1e-6 * (1.0 if k in (1, 7) else 0.01)
        xp, xm = x0.copy(), x0.copy()
        xp[k] += h
        xm[k] -= h
        Jn[:, j] = (model.derivatives(xp, (0.0, rpm))[idx] - model.derivatives(xm, (0.0, rpm))[idx]) / (2 * h)
    assert np.allclose(Jn, A, rtol=1e-5, atol=1e-9 * np.abs(A).max()), (Jn, A)
    # (b) steady yaw rate and heel for a small rudder angle
    gain = -np.linalg.solve(A, b)                      # steady (v, r, p, phi) per rad of rudder
    d = 0.2 * DEG
    t, xs = model.simulate(x0, (d, rpm), 0.5, 1500.0)
    r_ss, phi_ss = xs[-1, 2], xs[-1, 7]
    assert r_ss > 0 and abs(r_ss / (gain[1] * d) - 1) < 5e-3, (r_ss, gain[1] * d)
    assert abs(phi_ss / (gain[3] * d) - 1) < 5e-3, (phi_ss, gain[3] * d)
    # slowest time constant of the linear system against the yaw-rate rise: after 3 slow time constants the
    # remaining fraction follows exp(-t/T) of the slowest real mode (the rudder moves in 0.04 s)
    slow = -1.0 / max(e.real for e in eig if abs(e.imag) < 1e-12)
    k3 = int(round(3 * slow / 0.5))
    frac = (r_ss - xs[k3, 2]) / r_ss
    frac6 = (r_ss - xs[2 * k3, 2]) / r_ss
    assert abs(math.log(frac / frac6) / (3 * slow) * slow - 1.0) < 0.05, (frac, frac6, slow)


def test_linear_derivatives_agree_with_mss_linear_model():
    """The hand-linearised sway-yaw derivatives against MSS CRAFT/SHIP/models/Lcontainer.m, the linear tabulation
    of the same ship (Son & Nomoto's linear model at U0 = 7 m/s): -N' there = [Yv, Yr - m'; Nv, Nr] here =
    [-0.012035, -0.00522; -0.0038436, -0.00243], b' = [-0.002578, 0.00126] (Y_delta, N_delta). Lcontainer does not
    state the propeller loading behind its rudder terms; the straight run at 7 m/s (66.85 rpm) is taken. Agreement
    within 4 % (the rudder-inflow speed u_R enters every rudder term and varies by a few % with the loading; the
    largest difference, -3.5 % on Nv, is the rudder's own share of Nv, which Lcontainer's value does not seem to
    hold: the hull's Nv alone is within 0.3 % of it)."""
    from scipy.optimize import brentq

    m = ManoeuvringModel(load_coefficients())
    rpm = brentq(lambda n: m.straight_run_speed(n) - 7.0, 30.0, 120.0, xtol=1e-10)
    assert 60.0 < rpm < 70.0
    A, b, nd = _linear_system(C, 7.0, rpm)
    mss = (-0.012035, -0.00522, -0.0038436, -0.00243)
    for ours, theirs in zip(nd, mss):
        assert abs(ours / theirs - 1) < 0.04, (nd, mss)
    # rudder derivatives: F' per delta, rows Y and N
    n = rpm / 60
    uP = 1 - C["wp"]
    J = uP * 7.0 / (n * C["D"])
    KT = C["KT0"] + C["KT1"] * J
    uR = uP * C["epsilon"] * math.sqrt(1 + 8 * C["kk"] * KT / (math.pi * J ** 2))
    Lam = C["rudder_aspect_ratio"]
    FN_d = -(C["lift_a"] * Lam / (Lam + C["lift_b"])) * (C["AR"] / C["L"] ** 2) * uR ** 2
    Yd, Nd = (1 + C["aH"]) * FN_d, (C["xR"] + C["aH"] * C["xH"]) * FN_d
    # both: a positive rudder angle pushes the stern to port and turns the ship to starboard; the lever
    # N_delta/Y_delta = (xR + aH xH)/(1 + aH) is geometry and agrees within 2 % (-0.496 here, -0.489 there). The
    # magnitudes do not: Lcontainer's Y_delta is 14 % smaller, as if u_R^2 were 0.70 instead of the 0.82 that the
    # nonlinear model's propeller race gives at 7 m/s (docs/theory/manoeuvring.md, "Checks against the source").
    assert Yd < 0 and Nd > 0
    assert abs((Nd / Yd) / (0.00126 / -0.002578) - 1) < 0.02, (Nd / Yd)
    assert 1.10 < Yd / -0.002578 < 1.20, Yd


# ------------------------------------------------------------------ straight run and shaft dynamics
def test_straight_run_settles_and_stays_straight(model):
    """Rudder 0 from u = 6 m/s at 80 rpm: v, r, p, phi stay exactly zero; u settles on straight_run_speed(80),
    which is 8.4 m/s per the source (container_manoeuvring.md: 'settles near u = 8.4 m/s (Fn = 0.20)', quoted to
    2 digits: +-0.05 m/s)."""
    x0 = np.zeros(10)
    x0[0], x0[9] = 6.0, 80.0
    t, xs = model.simulate(x0, (0.0, 80.0), 1.0, 1500.0)
    assert np.all(xs[:, [1, 2, 4, 5, 6, 7, 8]] == 0.0)
    u_ss = straight_run_speed(80.0, model)
    assert abs(xs[-1, 0] / u_ss - 1) < 1e-6, (xs[-1, 0], u_ss)
    assert abs(u_ss - 8.4) < 0.05, u_ss
    assert abs(u_ss / math.sqrt(9.81 * 175.0) - 0.20) < 0.005
    assert np.all(np.diff(xs[:, 0]) > 0)                # monotone approach from below


def test_shaft_speed_follows_first_order_law(model):
    """Above 0.3 rps, dn/dt = (n_c - n)/T_m with T_m = 5.65/n [s, rps] is a logistic equation: n(t) =
    n_c / (1 + (n_c/n0 - 1) exp(-n_c t / 5.65)). 80 -> 120 rpm over 20 s against that closed form."""
    x = model.straight_run_state(80.0)
    t, xs = model.simulate(x, (0.0, 120.0), 0.1, 20.0)
    nc, n0 = 2.0, 80.0 / 60.0
    exact = 60.0 * nc / (1 + (nc / n0 - 1) * np.exp(-nc * t / 5.65))
    assert np.abs(xs[:, 9] - exact).max() < 1e-6 * 120.0


# ------------------------------------------------------------------ symmetry
def test_port_and_starboard_turns_mirror(model):
    s = turning_circle(model, rudder_deg=10.0, rpm=80.0, dt=0.5, duration=300.0)
    p = turning_circle(model, rudder_deg=-10.0, rpm=80.0, dt=0.5, duration=300.0)
    flip = np.array([1, -1, -1, 1, -1, -1, -1, -1, -1, 1], float)
    assert np.allclose(p.states, s.states * flip, rtol=1e-12, atol=1e-12 * np.abs(s.states).max(axis=0))
    # the starboard turn: r > 0, heel outward (to port, phi < 0), moving to port at G (v < 0, beta0 > 0)
    assert s.states[-1, 2] > 0 and s.states[-1, 7] < 0 and s.states[-1, 1] < 0
    fs, fp = s.figures(), p.figures()
    for k in ("advance_m", "transfer_m", "steady_turning_diameter_m", "steady_speed_m_s"):
        assert fs[k] == pytest.approx(fp[k], rel=1e-12)
    assert fs["steady_heel_deg"] == pytest.approx(-fp["steady_heel_deg"], rel=1e-12)


# ------------------------------------------------------------------ actuators and bad input
def test_rudder_and_shaft_limits(model):
    lim = model.actuators.rudder_max
    rate = model.actuators.rudder_rate_max
    assert lim == pytest.approx(10 * DEG) and rate == pytest.approx(5 * DEG)
    x = model.straight_run_state(80.0)
    dt = 0.25

    def cmd(t, s):                                      # bang-bang far beyond the limits
        return (0.6 if (t // 40) % 2 == 0 else -0.6, 400.0)
    t, xs = model.simulate(x, cmd, dt, 400.0)
    assert np.abs(xs[:, 8]).max() <= lim
    assert np.abs(xs[:, 8]).max() > lim * (1 - 1e-6)   # the saturated command is reached
    assert np.abs(np.diff(xs[:, 8])).max() <= rate * dt * (1 + 1e-12)
    assert np.abs(np.diff(xs[:, 8])).max() > 0.99 * rate * dt
    assert xs[:, 9].max() <= 160.0 and xs[-1, 9] > 159.9
    # a command beyond the limit is the limit
    x[8] = 0.05
    assert np.array_equal(model.derivatives(x, (0.6, 400.0)), model.derivatives(x, (lim, 160.0)))
    assert np.array_equal(model.derivatives(x, (-0.6, 80.0)), model.derivatives(x, (-lim, 80.0)))


@pytest.mark.parametrize("command,word", [((math.nan, 80.0), "rudder_command"), ((math.inf, 80.0), "rudder_command"),
                                          ((0.0, math.nan), "shaft_rpm_command"),
                                          ((0.0, -math.inf), "shaft_rpm_command"),
                                          ((0.0, -5.0), "shaft_rpm_command")])
def test_bad_commands_raise(model, command, word):
    x = model.straight_run_state(80.0)
    with pytest.raises(ValueError, match=word):
        model.step(x, command, 0.1)
    with pytest.raises(ValueError, match=word):
        model.derivatives(x, command)


def test_bad_state_and_step(model):
    x = model.straight_run_state(80.0)
    bad = x.copy()
    bad[3] = math.nan
    with pytest.raises(ValueError, match="state"):
        model.step(bad, (0.0, 80.0), 0.1)
    bad = x.copy()
    bad[0] = 0.0
    with pytest.raises(ValueError, match="surge velocity u"):
        model.derivatives(bad, (0.0, 80.0))
    bad = x.copy()
    bad[9] = 0.0
    with pytest.raises(ValueError, match="shaft speed n"):
        model.derivatives(bad, (0.0, 80.0))
    for dt in (0.0, -1.0, math.nan, math.inf, 1.5):
        with pytest.raises(ValueError, match="dt"):
            model.step(x, (0.0, 80.0), dt)
    with pytest.raises(ValueError, match="10 components"):
        model.step(x[:9], (0.0, 80.0), 0.1)
    with pytest.raises(ValueError, match="rudder_deg"):
        turning_circle(model, rudder_deg=35.0)
    with pytest.raises(ValueError, match="rudder_deg"):
        zigzag(model, rudder_deg=math.nan)
    with pytest.raises(ValueError, match="rpm"):
        turning_circle(model, rpm=200.0)
    with pytest.raises(ValueError, match="heading_change_deg"):
        zigzag(model, heading_change_deg=0.0)


# ------------------------------------------------------------------ manoeuvre figures
def test_turning_circle_figures_are_geometrically_consistent(model):
    """Steady turning diameter 2 U_h/|psi-dot| against the track's own extent over the last full circle (0.05 %),
    and against the simple 2U/r (within the cos(phi) and the v cos(phi) of the kinematics: 0.5 %); the tactical
    diameter is the transfer at 180 deg, larger than the steady diameter for this ship (the ship drifts outward
    while it enters the turn); the advance is the forward reach at 90 deg."""
    res = turning_circle(model, rudder_deg=10.0, rpm=80.0, dt=0.5, duration=1500.0)
    f = res.figures()
    assert f["steady_change"] < 1e-4
    D = f["steady_turning_diameter_m"]
    turn_time = 2 * math.pi / abs(res.states[-1, 2] * math.cos(res.states[-1, 7]))
    last = res.t >= res.t[-1] - turn_time
    ahead, right = res.track()
    assert np.ptp(ahead[last]) == pytest.approx(D, rel=5e-4)
    assert np.ptp(right[last]) == pytest.approx(D, rel=5e-4)
    assert 2 * f["steady_speed_m_s"] / math.radians(f["steady_yaw_rate_deg_s"]) == pytest.approx(D, rel=5e-3)
    # tactical diameter: lateral reach at 180 deg, read off the track independently
    dpsi = res.heading_change_deg
    k = np.nonzero(dpsi >= 180.0)[0][0]
    assert right[k - 1] <= f["tactical_diameter_m"] <= right[k] or right[k] <= f["tactical_diameter_m"] <= right[k - 1]
    assert f["tactical_diameter_m"] > D
    k90 = np.nonzero(dpsi >= 90.0)[0][0]
    assert min(ahead[k90 - 1], ahead[k90]) <= f["advance_m"] <= max(ahead[k90 - 1], ahead[k90])
    # the steady drift angle and heel: beta0 = -v/u > 0 in a starboard turn (moving to port at G), heel outward
    assert f["steady_beta0_deg"] > 0 and f["steady_heel_deg"] < 0
    assert f["steady_beta0_deg"] == pytest.approx(math.degrees(-res.states[-1, 1] / res.states[-1, 0]))
    # speed loss in the turn
    assert f["steady_speed_m_s"] < f["approach_speed_m_s"]


def test_zigzag_figures_and_switching(model):
    res = zigzag(model, rudder_deg=10.0, heading_change_deg=10.0, rpm=80.0, dt=0.25, duration=400.0)
    f = res.figures()
    sw = res.switch_times
    assert len(sw) >= 4
    psi = res.heading_change_deg
    for k, s in enumerate(sw):                          # at each reversal the heading change is +-10 deg
        assert np.interp(s, res.t, psi) == pytest.approx(10.0 * (-1) ** k, abs=0.02)
        j = np.searchsorted(res.t, s)
        assert res.rudder_command[j] == pytest.approx(-10 * DEG * (-1) ** k)
    assert 0 < f["first_overshoot_deg"] < 10 and 0 < f["second_overshoot_deg"] < 10
    assert f["first_overshoot_deg"] == pytest.approx(psi[(res.t > sw[0]) & (res.t < sw[1])].max() - 10, abs=0.01)
    # the 10/10 zig-zag does not depend on the step: dt 0.25 against 0.125
    fine = zigzag(model, rudder_deg=10.0, heading_change_deg=10.0, rpm=80.0, dt=0.125, duration=400.0).figures()
    for key in ("first_overshoot_deg", "second_overshoot_deg", "initial_turning_time_s", "period_s"):
        assert f[key] == pytest.approx(fine[key], rel=2e-3, abs=2e-3)


# ------------------------------------------------------------------ drift angle convention
def test_drift_angle_convention_matches_seakeeping_model(model):
    """hydro.timedomain's mean course (docs/theory/timedomain.md): N0' = U cos psi0 - V0 sin psi0,
    E0' = U sin psi0 + V0 cos psi0, V0 = -U beta0 (beta0 < 0 drifting to starboard). The manoeuvring state's
    (u, beta0, psi) put into it must give the manoeuvring kinematics' velocity at phi = 0."""
    rng = np.random.default_rng(7)
    x, _ = _random_states(rng, 50)
    x[:, 7] = 0.0
    for s in x:
        inp = seakeeping_inputs(s)
        V0 = -inp.U * inp.beta0
        north = inp.U * math.cos(inp.psi) - V0 * math.sin(inp.psi)
        east = inp.U * math.sin(inp.psi) + V0 * math.cos(inp.psi)
        d = model.derivatives(s, (0.0, 80.0))
        assert north == pytest.approx(d[3], rel=1e-12, abs=1e-12) and east == pytest.approx(d[4], rel=1e-12, abs=1e-12)
    s = model.straight_run_state(80.0)
    s[1] = 0.5                                           # moving to starboard
    assert drift_angle_beta0(s) < 0
    assert drift_angle_beta0(s) == pytest.approx(-0.5 / s[0])
    s[2] = 0.01                                          # at 10 m forward the lateral velocity is v + 10 r
    assert drift_angle_beta0(s, x_from_origin=10.0) == pytest.approx(-0.6 / s[0])
    assert drift_angle_beta0(np.stack([s, s])).shape == (2,)


# ------------------------------------------------------------------ coefficients, loading
def test_coefficient_file_checks():
    c = load_coefficients()
    assert c.model == "son_nomoto_1982" and "Son" in c.source
    # the source's own mass and displacement agree: m = 2 nabla / L^3 (0.00792 vs 0.0079196)
    assert c["m"] == pytest.approx(2 * c["nabla"] / c["L"] ** 3, rel=1e-3)

    def with_change(table, key, value, drop=False):
        d = {k: (dict(v) if isinstance(v, dict) else v) for k, v in RAW.items()}
        if drop:
            del d[table][key]
        else:
            d[table][key] = value
        return d
    with pytest.raises(CoefficientError, match="'Yfoo'"):
        coefficients_from_dict(with_change("hull", "Yfoo", 1.0))
    with pytest.raises(CoefficientError, match="'Nrrr'"):
        coefficients_from_dict(with_change("hull", "Nrrr", None, drop=True))
    with pytest.raises(CoefficientError, match="'Kv'"):
        coefficients_from_dict(with_change("hull", "Kv", math.nan))
    with pytest.raises(CoefficientError, match="'D'"):
        coefficients_from_dict(with_change("particulars", "D", -1.0))
    with pytest.raises(CoefficientError, match="'xG'"):
        coefficients_from_dict(with_change("inertia", "xG", 0.01))
    with pytest.raises(CoefficientError, match="model"):
        coefficients_from_dict({**RAW, "model": "mmg_standard"})
    with pytest.raises(CoefficientError, match="not_here"):
        load_coefficients("not_here.toml")
    # a second coefficient set of the same model is just a file
    assert coefficients_from_dict(with_change("hull", "Yv", -0.0120))["Yv"] == -0.0120


class _Hull:
    draft = 9.5


class _Ship:
    """The seakeeping S-175's loading (hydro/data/s175.toml: mass 24 801 t, GM 1.25 m, kzz = 0.272 L; kxx from
    its 17.2 s roll period: T/(2 pi) sqrt(g GM) = 9.59 m)."""
    name = "S-175"
    mass = 24801e3
    gm = 1.25
    kxx = 17.2 / (2 * math.pi) * math.sqrt(9.81 * 1.25)
    kzz = 0.272 * 175.0
    hull = _Hull()


def test_loading_override_keeps_derivatives():
    c0 = load_coefficients()
    c1 = loading_from_ship(c0, _Ship())
    rho, L = 1025.0, 175.0
    assert c1["m"] == pytest.approx(24801e3 / (0.5 * rho * L ** 3))
    assert c1["nabla"] == pytest.approx(24801e3 / rho)
    assert c1["Ix"] == pytest.approx(c1["m"] * (_Ship.kxx / L) ** 2)
    assert c1["Iz"] == pytest.approx(c1["m"] * 0.272 ** 2)
    assert c1["GM"] == 1.25 and c1["d"] == 9.5
    for tab in ("hull", "propeller", "rudder", "actuators"):
        assert dict(c1.tables[tab]) == dict(c0.tables[tab])
    for k in ("mx", "my", "Jx", "Jz", "alphay", "lx", "ly"):
        assert c1[k] == c0[k]
    # radii kept when only the mass changes
    c2 = c0.with_loading(mass_kg=2.0 * c0.mass_kg)
    assert c2.radii_of_gyration == pytest.approx(c0.radii_of_gyration)
    with pytest.raises(CoefficientError, match="gm"):
        c0.with_loading(gm=math.nan)
    with pytest.raises(CoefficientError, match="mass_kg"):
        c0.with_loading(mass_kg=-1.0)
    # the stiffer, heavier loading heels much less in the same turn (heel ~ 1/(nabla GM) for the same moment)
    h0 = turning_circle(c0, 10.0, 80.0, dt=0.5, duration=800.0).figures()["steady_heel_deg"]
    h1 = turning_circle(c1, 10.0, 80.0, dt=0.5, duration=800.0).figures()["steady_heel_deg"]
    assert h0 < 0 and h1 < 0 and abs(h1) < 0.35 * abs(h0)


def test_loading_from_the_project_ship():
    try:
        from hydro.ship import load_ship
    except ImportError:
        from hydro.hull import load_ship
    ship = load_ship("s175")
    c = loading_from_ship(load_coefficients(), ship)
    assert c.mass_kg == pytest.approx(ship.mass) and c["GM"] == pytest.approx(ship.gm)
    assert c.radii_of_gyration == pytest.approx((ship.kxx, ship.kzz))


def test_plot_writes_png(model, tmp_path):
    res = zigzag(model, dt=0.5, duration=120.0)
    out = plot_manoeuvre(res, str(tmp_path / "zz.png"))
    with open(out, "rb") as fh:
        assert fh.read(8) == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="png"):
        plot_manoeuvre(res, str(tmp_path / "zz.pdf"))
    rows = res.to_rows()
    assert len(rows) == len(res.t) and len(rows[0]) == len(res.columns)
