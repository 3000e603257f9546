"""The 4-DOF (surge, sway, roll, yaw) manoeuvring model of Son & Nomoto (1982) for the S-175-type container ship,
with its rudder servo and shaft dynamics (docs/theory/manoeuvring.md).

State x = (u, v, r, x_north, y_east, psi, p, phi, delta, n):
    u, v [m/s] surge and sway velocity (body axes x forward, y starboard, z down), r [rad/s] yaw rate,
    x_north, y_east [m] position of the origin (the centre of gravity) in the earth frame (NED),
    psi [rad] heading (clockwise from north), p [rad/s] roll rate, phi [rad] heel (starboard down > 0),
    delta [rad] actual rudder angle (> 0 turns the ship to starboard), n [rpm] actual shaft speed.
Command c = (delta_c [rad], n_c [rpm]): rudder-angle command (saturated at +-rudder_max) and shaft-speed command
(saturated at shaft_max_rpm; must be >= 0: the model covers ahead running only).

Non-dimensional forces (over rho L^2 U^2/2, moments over rho L^3 U^2/2) with u' = u/U, v' = v/U, r' = rL/U,
p' = pL/U, U = sqrt(u^2 + v^2):
    X = Xuu u'^2 + (1 - t) T' + Xvr v'r' + Xvv v'^2 + Xrr r'^2 + Xphiphi phi^2 + cRX F_N sin delta + (m + my) v'r'
    Y = P_Y(v', r', p', phi) + (1 + aH) F_N cos delta - (m + mx) u'r'
    K = P_K(v', r', p', phi) - (1 + aH) zR F_N cos delta + mx lx u'r' - W (GM/L) phi,   W = rho g nabla/(rho L^2 U^2/2)
    N = P_N(v', r', p', phi) + (xR + aH xH) F_N cos delta
with the cubic hull polynomials P_Y, P_K, P_N, and
    (m + mx) du/dt = X U^2/L,   M [dv/dt, L dp/dt, L dr/dt]^T = [Y, K, N]^T U^2/L,
    M = [[m + my, -my ly, my alphay], [-my ly, Ix + Jx, 0], [my alphay, 0, Iz + Jz]].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from hydro.compiled import COMPILED, interpreted, kernel

from .coefficients import ManoeuvringCoefficients, load_coefficients

STATE_NAMES = ("u", "v", "r", "x_north", "y_east", "psi", "p", "phi", "delta", "n")
STATE_UNITS = ("m/s", "m/s", "rad/s", "m", "m", "rad", "rad/s", "rad", "rad", "rpm")
COMMAND_NAMES = ("rudder_command", "shaft_rpm_command")
COMMAND_UNITS = ("rad", "rpm")
(U_, V_, R_, XN, YE, PSI, P_, PHI, DELTA, N_) = range(10)
#: the largest yaw and roll rate of a state, in units of sqrt(g/L) (the Froude scaling of a ship's natural
#: frequencies): 10 sqrt(g/L) = 2.4 rad/s for a 175 m ship, several times any turn or roll rate
STATE_RATE_LIMIT = 10.0


def _check_finite(name: str, arr: np.ndarray) -> None:
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains a non-finite value (NaN or inf): {arr!r}")


# ---------------------------------------------------------------------------------------------------- kernels
# The equations and the RK4 step on floats and tuples, compiled by hydro.compiled.kernel (numba) when available:
# one source for the compiled and the interpreted model.

@kernel
def _poly(c, v, r, p, phi, t4, t5, t6, t7, t8, t9, t10, t11):
    """A hull polynomial: coefficients c of (v, r, p, phi, v^3, r^3, v^2 r, v r^2, v^2 phi, v phi^2, r^2 phi,
    r phi^2) times those terms."""
    return (c[0] * v + c[1] * r + c[2] * p + c[3] * phi + c[4] * t4 + c[5] * t5 + c[6] * t6 + c[7] * t7
            + c[8] * t8 + c[9] * t9 + c[10] * t10 + c[11] * t11)


@kernel
def son_nomoto_rates(s, c0, c1, k):
    """dx/dt (a 10-tuple, SI units, n-dot in rpm/s) of the state s (10 floats, STATE_NAMES) under the command
    (c0 = rudder command [rad], c1 = shaft-speed command [rpm]); k: ManoeuvringModel.kernel_constants."""
    (L, rudder_max, T_delta, rudder_rate_max, n_max, n_low, Tm_coef, Tm_low, ga, cRr, cRrrr, cRrrv, xp, wp, tau,
     cpv, cpr, D, KT0, KT1, epsilon, race, fn_coef, thrust_coef, Xuu, t_ded, Xvr, Xvv, Xrr, Xphiphi, cRX, mmy,
     mmx, ah1, zR, mx_lx, w_gm, n_arm,
     a11, a12, a13, a21, a22, a23, a31, a32, a33,               # the inverse mass matrix of (v', p', r')
     m11) = k[0:48]
    pY, pK, pN = k[48:60], k[60:72], k[72:84]
    u_d, v_d, r_d, _, _, psi, p_d, phi, delta, n_rpm = s
    U2 = u_d * u_d + v_d * v_d
    U = math.sqrt(U2)
    u = u_d / U
    v = v_d / U
    r = r_d * L / U
    p = p_d * L / U
    n = n_rpm / 60.0                                  # rps
    # actuators
    delta_c = min(max(c0, -rudder_max), rudder_max)
    delta_dot = min(max((delta_c - delta) / T_delta, -rudder_rate_max), rudder_rate_max)
    n_c = min(max(c1 / 60.0, 0.0), n_max)
    Tm = Tm_coef / n if n > n_low else Tm_low
    n_dot = 60.0 * (n_c - n) / Tm                     # rpm/s
    # propeller and rudder
    vR = ga * v + cRr * r + cRrrr * r * r * r + cRrrv * r * r * v
    vp = v + xp * r
    uP = u * ((1.0 - wp) + tau * (vp * vp + cpv * v + cpr * r))
    J = uP * U / (n * D)
    KT = KT0 + KT1 * J
    uR = uP * epsilon * math.sqrt(1.0 + race * KT / (J * J))
    alphaR = delta + math.atan(vR / uR)
    FN = fn_coef * (uR * uR + vR * vR) * math.sin(alphaR)
    T = thrust_coef * KT * n * abs(n) / U2
    FNc = FN * math.cos(delta)
    # hull polynomials: coefficients of (v, r, p, phi, v^3, r^3, v^2 r, v r^2, v^2 phi, v phi^2, r^2 phi, r phi^2)
    vv, rr, ff = v * v, r * r, phi * phi
    t4, t5, t6, t7, t8, t9, t10, t11 = vv * v, rr * r, vv * r, v * rr, vv * phi, v * ff, rr * phi, r * ff

    ur = u * r
    X = (Xuu * u * u + (1.0 - t_ded) * T + Xvr * v * r + Xvv * vv + Xrr * rr + Xphiphi * ff
         + cRX * FN * math.sin(delta) + mmy * v * r)
    Y = _poly(pY, v, r, p, phi, t4, t5, t6, t7, t8, t9, t10, t11) + ah1 * FNc - mmx * ur
    K = _poly(pK, v, r, p, phi, t4, t5, t6, t7, t8, t9, t10, t11) - ah1 * zR * FNc + mx_lx * ur - w_gm / U2 * phi
    N = _poly(pN, v, r, p, phi, t4, t5, t6, t7, t8, t9, t10, t11) + n_arm * FNc
    acc = U2 / L
    u_dot = X * acc / m11
    v_dot = (a11 * Y + a12 * K + a13 * N) * acc
    p_dot = (a21 * Y + a22 * K + a23 * N) * acc / L
    r_dot = (a31 * Y + a32 * K + a33 * N) * acc / L
    cpsi, spsi, cphi = math.cos(psi), math.sin(psi), math.cos(phi)
    return (u_dot, v_dot, r_dot, u_d * cpsi - v_d * spsi * cphi, u_d * spsi + v_d * cpsi * cphi,
            r_d * cphi, p_dot, p_d, delta_dot, n_dot)


@kernel
def _axpy(x, a, y):
    """x + a y of two 10-tuples."""
    return (x[0] + a * y[0], x[1] + a * y[1], x[2] + a * y[2], x[3] + a * y[3], x[4] + a * y[4],
            x[5] + a * y[5], x[6] + a * y[6], x[7] + a * y[7], x[8] + a * y[8], x[9] + a * y[9])


@kernel
def son_nomoto_rk4(x, c0, c1, dt, k):
    """One classical RK4 step of dt of son_nomoto_rates with the command held; the rudder angle clipped to
    +-rudder_max and the shaft speed to <= shaft_max_rpm (the servos converge monotonically on their limited
    commands: the clip only removes round-off). x: 10 floats; returns a 10-tuple."""
    h2 = 0.5 * dt
    k1 = son_nomoto_rates(x, c0, c1, k)
    k2 = son_nomoto_rates(_axpy(x, h2, k1), c0, c1, k)
    k3 = son_nomoto_rates(_axpy(x, h2, k2), c0, c1, k)
    k4 = son_nomoto_rates(_axpy(x, dt, k3), c0, c1, k)
    h6 = dt / 6.0
    rudder_max, shaft_max_rpm = k[1], k[-1]
    y = _axpy(_axpy(_axpy(_axpy(x, h6, k1), 2.0 * h6, k2), 2.0 * h6, k3), h6, k4)
    return (y[0], y[1], y[2], y[3], y[4], y[5], y[6], y[7], min(max(y[8], -rudder_max), rudder_max),
            min(y[9], shaft_max_rpm))


@kernel
def son_nomoto_run(x, c0, c1, dt, k, out):
    """len(out) steps of son_nomoto_rk4 from x with the command held; out (m, 10) receives the state after each
    step. Returns the last state (a 10-tuple)."""
    for j in range(out.shape[0]):
        x = son_nomoto_rk4(x, c0, c1, dt, k)
        for i in range(10):
            out[j, i] = x[i]
    return x


class ManoeuvringModel:
    """Son & Nomoto (1982) 4-DOF manoeuvring model of one coefficient set (``ManoeuvringCoefficients``)."""

    def __init__(self, coeffs: ManoeuvringCoefficients | None = None):
        if coeffs is None:
            coeffs = load_coefficients()
        if coeffs.model != "son_nomoto_1982":
            raise ValueError(f"coefficient set {coeffs.name!r} is of model {coeffs.model!r}; ManoeuvringModel "
                             "implements 'son_nomoto_1982'")
        self.coeffs = coeffs
        self.actuators = coeffs.actuators
        p, i, h, pr, ru = (coeffs.tables[k] for k in ("particulars", "inertia", "hull", "propeller", "rudder"))
        self.L = p["L"]
        self._p = dict(p)
        # mass matrix of (v', p', r') and its inverse (constant)
        m22 = i["m"] + i["my"]
        m32 = -i["my"] * i["ly"]
        m42 = i["my"] * i["alphay"]
        m33 = i["Ix"] + i["Jx"]
        m44 = i["Iz"] + i["Jz"]
        self.mass_matrix = np.array([[m22, m32, m42], [m32, m33, 0.0], [m42, 0.0, m44]])
        self._Minv = tuple(tuple(float(x) for x in row) for row in np.linalg.inv(self.mass_matrix))
        self._m11 = i["m"] + i["mx"]
        self._c = SimpleNamespace(**h, **pr, **ru, m=i["m"], mx=i["mx"], my=i["my"], lx=i["lx"])
        c = self._c
        self._fn_coef = -(ru["lift_a"] * p["rudder_aspect_ratio"] / (p["rudder_aspect_ratio"] + ru["lift_b"])) \
            * p["AR"] / self.L ** 2
        self._thrust_coef = 2.0 * p["D"] ** 4 / self.L ** 2          # T' = this * K_T n^2 / U^2  (n in rps)
        self._w_coef = 2.0 * p["g"] * p["nabla"] / self.L ** 2       # W = this / U^2
        self._gm_over_L = p["GM"] / self.L
        self._race = 8.0 * ru["kk"] / math.pi
        self._ah1 = 1.0 + ru["aH"]
        self._n_arm = ru["xR"] + ru["aH"] * ru["xH"]
        self._D = p["D"]
        self._poly = {f: tuple(h[f + s] for s in ("v", "r", "p", "phi", "vvv", "rrr", "vvr", "vrr", "vvphi",
                                                  "vphiphi", "rrphi", "rphiphi")) for f in "YKN"}
        self._c.mmy = c.m + c.my
        self._c.mmx = c.m + c.mx
        a = self.actuators
        # the constants of son_nomoto_rates, 85 floats in the order it reads them (k[0:38] the scalars, k[38:47]
        # the inverse mass matrix by rows, k[47] m11, k[48:84] the Y, K, N hull polynomials, k[84] the shaft
        # limit): a tuple for the interpreter, an array for the compiled kernels (quicker to pass than a tuple)
        flat = [self.L, a.rudder_max, a.rudder_time_constant, a.rudder_rate_max, a.shaft_max_rpm / 60.0,
                a.shaft_low_speed_rps, a.shaft_time_constant_coefficient, a.shaft_time_constant_low,
                c.ga, c.cRr, c.cRrrr, c.cRrrv, c.xp, c.wp, c.tau, c.cpv, c.cpr, self._D, c.KT0, c.KT1, c.epsilon,
                self._race, self._fn_coef, self._thrust_coef, c.Xuu, c.t, c.Xvr, c.Xvv, c.Xrr, c.Xphiphi, c.cRX,
                c.mmy, c.mmx, self._ah1, c.zR, c.mx * c.lx, self._w_coef * self._gm_over_L, self._n_arm,
                *(x for row in self._Minv for x in row), self._m11, *self._poly["Y"], *self._poly["K"],
                *self._poly["N"], a.shaft_max_rpm]
        flat = tuple(float(x) for x in flat)
        self.kernel_constants = np.array(flat) if COMPILED else flat

    def warm_up(self):
        """Call the kernels once (son_nomoto_rk4, son_nomoto_run) so that their compilation, or loading from numba's
        cache, happens now and not in the first steps of a real-time run."""
        if not COMPILED:
            return
        x = (5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 60.0)   # any floats: only the types matter here
        son_nomoto_rk4(x, 0.0, 60.0, 0.01, self.kernel_constants)
        son_nomoto_run(x, 0.0, 60.0, 0.01, self.kernel_constants, np.empty((1, 10)))

    # ---------------------------------------------------------------- checks
    def check_state(self, state) -> np.ndarray:
        """The state as a float array (..., 10), or ValueError naming what is wrong."""
        try:
            x = np.asarray(state, dtype=float)
        except (TypeError, ValueError, OverflowError) as exc:   # strings, None, integers beyond the float range
            raise ValueError(f"state must be 10 real numbers {STATE_NAMES}: {exc}") from None
        if x.shape[-1:] != (10,):
            raise ValueError(f"state must have 10 components {STATE_NAMES}, got shape {x.shape}")
        _check_finite("state", x)
        if np.any(x[..., U_] <= 0.0):
            raise ValueError("state surge velocity u must be > 0 m/s (the model covers ahead motion; U = |(u, v)| "
                             "scales every non-dimensional quantity)")
        if np.any(x[..., N_] <= 0.0):
            raise ValueError("state shaft speed n must be > 0 rpm (the advance ratio J = u_P/(n D) needs n > 0)")
        # the domain of the model (docs/theory/manoeuvring.md, "State domain"): beyond it the polynomials give
        # forces that overflow within a step
        root_gL = math.sqrt(self._p["g"] * self.L)
        rate_max = STATE_RATE_LIMIT * math.sqrt(self._p["g"] / self.L)
        a = self.actuators   # the actuator states may lie beyond their limits (derivatives are evaluated there)
        for name, k, bad, rule in (
                ("speed U = |(u, v)|", None, np.hypot(x[..., U_], x[..., V_]) > root_gL,
                 f"<= sqrt(g L) = {root_gL:.4g} m/s (Froude number 1)"),
                ("yaw rate r", R_, np.abs(x[..., R_]) > rate_max, f"within +-{rate_max:.4g} rad/s"),
                ("roll rate p", P_, np.abs(x[..., P_]) > rate_max, f"within +-{rate_max:.4g} rad/s"),
                ("heading psi", PSI, np.abs(x[..., PSI]) > 2000.0 * math.pi, "within +-2000 pi rad (1000 turns)"),
                ("heel phi", PHI, np.abs(x[..., PHI]) >= 0.5 * math.pi, "within +-pi/2 rad"),
                ("rudder angle delta", DELTA, np.abs(x[..., DELTA]) >= 0.5 * math.pi, "within +-pi/2 rad"),
                ("shaft speed n", N_, x[..., N_] > 10.0 * a.shaft_max_rpm,
                 f"<= 10 x the shaft-speed limit {a.shaft_max_rpm:g} rpm")):
            if np.any(bad):
                raise ValueError(f"state {name} must be {rule}")
        return x

    def check_command(self, command) -> np.ndarray:
        """The command as a float array (..., 2) = (rudder_command [rad], shaft_rpm_command [rpm]); ValueError
        naming the input if non-finite or a negative shaft-speed command. Values beyond the limits are accepted
        here and saturated by the actuator models."""
        c = np.asarray(command, dtype=float)
        if c.shape[-1:] != (2,):
            raise ValueError(f"command must have 2 components {COMMAND_NAMES}, got shape {c.shape}")
        if not np.all(np.isfinite(c[..., 0])):
            raise ValueError(f"rudder_command [rad] must be finite, got {c[..., 0]!r}")
        if not np.all(np.isfinite(c[..., 1])):
            raise ValueError(f"shaft_rpm_command [rpm] must be finite, got {c[..., 1]!r}")
        if np.any(c[..., 1] < 0.0):
            raise ValueError(f"shaft_rpm_command [rpm] must be >= 0 (ahead running only), got {c[..., 1]!r}")
        return c

    @property
    def max_step(self) -> float:
        """The largest accepted RK4 step [s]: the rudder servo's time constant T_delta. The servo is the fastest
        mode (eigenvalue -1/T_delta); RK4 is unstable on it above 2.785 T_delta and loses accuracy well before."""
        return self.actuators.rudder_time_constant

    def check_dt(self, dt) -> float:
        if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not math.isfinite(dt) or dt <= 0.0:
            raise ValueError(f"time step dt = {dt!r} s must be a finite number > 0")
        if dt > self.max_step * (1 + 1e-12):
            raise ValueError(f"time step dt = {dt!r} s exceeds the largest step {self.max_step:g} s (the rudder "
                             "servo's time constant; RK4 loses it beyond)")
        return float(dt)

    def derivatives(self, state, command) -> np.ndarray:
        """dx/dt (SI units, n-dot in rpm/s) at state(s) (..., 10) under command(s) (..., 2); broadcast over the
        leading axes. ValueError for a non-finite or out-of-domain state or command."""
        k = self.kernel_constants
        try:
            one = np.ndim(state) == 1 and np.ndim(command) == 1
        except ValueError:                                     # ragged: check_state names it
            one = False
        if one:                                                # one state: the checks of step() on Python floats
            xs, cs = self._step_inputs(state, command)
            return np.array(son_nomoto_rates(xs, cs[0], cs[1], k))
        x = self.check_state(state)
        c = self.check_command(command)
        shape = np.broadcast_shapes(x.shape[:-1], c.shape[:-1])
        xs = np.broadcast_to(x, shape + (10,)).reshape(-1, 10).tolist()
        cs = np.broadcast_to(c, shape + (2,)).reshape(-1, 2).tolist()
        out = [son_nomoto_rates(tuple(a), b[0], b[1], k) for a, b in zip(xs, cs)]
        return np.array(out, dtype=float).reshape(shape + (10,))

    # ---------------------------------------------------------------- integration
    def _step_scalar(self, x: tuple, cmd: tuple, dt: float) -> tuple:
        """son_nomoto_rk4 on a 10-tuple of floats and a command pair."""
        return son_nomoto_rk4(x, cmd[0], cmd[1], dt, self.kernel_constants)

    def step(self, state, command, dt: float) -> np.ndarray:
        """One classical RK4 step of length dt [s] with the command held (zero-order hold); returns the new state.

        The rudder angle is kept within +-rudder_max and the shaft speed below shaft_max_rpm."""
        self.check_dt(dt)
        xs, cs = self._step_inputs(state, command)
        return np.array(son_nomoto_rk4(xs, cs[0], cs[1], float(dt), self.kernel_constants))

    def steps(self, state, command, dt: float, out: np.ndarray) -> np.ndarray:
        """len(out) RK4 steps of dt from state with the command held (one kernel call, son_nomoto_run), the state
        after each step into out (n, 10); returns the last state. A step from a state that is not finite or not
        ahead is refused as by step() (the steps are then redone one by one, so the error names that state)."""
        self.check_dt(dt)
        xs, cs = self._step_inputs(state, command)
        if len(out) == 0:
            return np.array(xs)
        son_nomoto_run(xs, cs[0], cs[1], float(dt), self.kernel_constants, out)
        if not (np.all(np.isfinite(out)) and np.all(out[:, U_] > 0.0) and np.all(out[:, N_] > 0.0)):
            x = state
            for j in range(len(out)):
                x = out[j] = self.step(x, command, dt)
        return out[-1].copy()

    def _step_inputs(self, state, command) -> tuple[tuple, tuple]:
        """The state and command of a step as tuples of floats, checked (finite, u > 0, n > 0, n_c >= 0): on Python
        floats for one state and command, else through check_state / check_command (their errors name the input)."""
        try:                                   # fast path: one state, one command, all finite and in the domain
            xs = tuple(map(float, state.tolist() if isinstance(state, np.ndarray) else state))
            cs = tuple(map(float, command.tolist() if isinstance(command, np.ndarray) else command))
            ok = (len(xs) == 10 and len(cs) == 2 and all(map(math.isfinite, xs)) and all(map(math.isfinite, cs))
                  and xs[U_] > 0.0 and xs[N_] > 0.0 and cs[1] >= 0.0)
        except TypeError:
            ok = False
        if not ok:
            x = self.check_state(state)
            c = self.check_command(command)
            if x.ndim != 1 or c.ndim != 1:
                raise ValueError("step takes one state (10,) and one command (2,)")
            xs, cs = tuple(float(q) for q in x), (float(c[0]), float(c[1]))
        return xs, cs

    def simulate(self, state0, command, dt: float, duration: float) -> tuple[np.ndarray, np.ndarray]:
        """Fixed-step RK4 run from state0 for `duration` s (rounded to whole steps of dt). command: a (2,) command
        held throughout, or a function (t, state) -> command called at the start of every step (held over it).
        Returns (t [s], states (n_steps + 1, 10))."""
        if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not math.isfinite(duration) \
                or duration <= 0.0:
            raise ValueError(f"duration = {duration!r} s must be a finite number > 0")
        n_steps = int(round(duration / dt))
        self.step(state0, command(0.0, np.asarray(state0, float)) if callable(command) else command, dt)  # checks
        x = tuple(float(q) for q in self.check_state(state0))
        states = np.empty((n_steps + 1, 10))
        states[0] = x
        for k in range(n_steps):
            t = k * dt
            cmd = self.check_command(command(t, states[k]) if callable(command) else command)
            x = self._step_scalar(x, (float(cmd[0]), float(cmd[1])), dt)
            states[k + 1] = x
        return np.arange(n_steps + 1) * dt, states

    # ---------------------------------------------------------------- steady states
    def straight_run_speed(self, rpm: float) -> float:
        """Steady surge speed u [m/s] on a straight course (v = r = p = phi = delta = 0) at shaft speed rpm.

        X = 0 with u' = 1, U = u: Xuu u^2 + (1 - t)(2 D^4 n^2/L^2)(KT0 + KT1 (1 - wp) u/(n D)) = 0, the positive
        root of this quadratic in u (n in rps)."""
        if isinstance(rpm, bool) or not isinstance(rpm, (int, float)) or not math.isfinite(rpm) or rpm <= 0.0:
            raise ValueError(f"shaft speed rpm = {rpm!r} must be a finite number > 0")
        if rpm > self.actuators.shaft_max_rpm:
            raise ValueError(f"shaft speed rpm = {rpm!r} exceeds the limit {self.actuators.shaft_max_rpm:g} rpm")
        c = self._c
        n = rpm / 60.0
        a = (1.0 - c.t) * self._thrust_coef * n * n
        A = c.Xuu
        B = a * c.KT1 * (1.0 - c.wp) / (n * self._D)
        C = a * c.KT0
        if not A < 0.0:
            raise ValueError("straight_run_speed needs Xuu < 0 (resistance)")
        u = (-B - math.sqrt(B * B - 4.0 * A * C)) / (2.0 * A)
        if not u > 0.0:   # n^2 underflows for rpm ~ 1e-160
            raise ValueError(f"shaft speed rpm = {rpm!r} gives no headway (straight-run speed {u!r} m/s)")
        return u

    def straight_run_state(self, rpm: float, psi: float = 0.0) -> np.ndarray:
        """The steady straight-run state at shaft speed rpm, heading psi [rad], at the origin."""
        x = np.zeros(10)
        x[U_] = self.straight_run_speed(rpm)
        x[PSI] = psi
        x[N_] = rpm
        return x


@dataclass(frozen=True)
class SeakeepingInputs:
    """What the wave-frequency seakeeping model takes from the manoeuvring state.

    U [m/s]: forward (surge) speed u; beta0 [rad]: drift angle in the paper's sign, V0 = -U beta0 with V0 the
    lateral (starboard, body y) velocity, so beta0 < 0 is drifting to starboard; psi [rad]: heading clockwise from
    north."""

    U: float
    beta0: float
    psi: float

    @property
    def beta0_deg(self) -> float:
        return math.degrees(self.beta0)

    @property
    def heading_deg(self) -> float:
        return math.degrees(self.psi)


@kernel
def drift_angle_of(u, v, r, x_from_origin):
    """beta0 = -(v + x_from_origin r) / u [rad] (drift_angle_beta0 of the velocities u > 0, v, r)."""
    return -(v + x_from_origin * r) / u


def drift_angle_beta0(state, x_from_origin: float = 0.0):
    """The paper's drift angle beta0 [rad] of a state (or states (..., 10)): beta0 = -v_x/u, with v_x = v + x r the
    lateral velocity at x_from_origin [m, + forward of the model's origin, the centre of gravity].

    Convention (Yasukawa et al., eq. 3, as in hydro.timedomain): V0 = -U beta0 with U the forward speed and V0 the
    body-y (starboard) velocity; so a ship moving to starboard (v > 0) has beta0 < 0, and V0 = -u beta0 = v_x
    holds exactly. The geometric drift angle atan2(-v, u) differs from it by O(beta0^3)."""
    x = np.asarray(state, dtype=float)
    if x.shape[-1:] != (10,):
        raise ValueError(f"state must have 10 components {STATE_NAMES}, got shape {x.shape}")
    if x.ndim == 1:                                   # one state: the checks on Python floats (no array calls)
        return _drift_angle_of_values(x.tolist(), x_from_origin)
    _check_finite("state", x)
    u, v, r = x[..., U_], x[..., V_], x[..., R_]
    if np.any(u <= 0.0):
        raise ValueError("state surge velocity u must be > 0 m/s for a drift angle")
    return interpreted(drift_angle_of)(u, v, r, x_from_origin)


def _drift_angle_of_values(values: list, x_from_origin: float) -> float:
    """drift_angle_beta0 of one state given as 10 Python floats."""
    if not all(map(math.isfinite, values)):
        _check_finite("state", np.array(values))
    u, v, r = values[U_], values[V_], values[R_]
    if not u > 0.0:
        raise ValueError("state surge velocity u must be > 0 m/s for a drift angle")
    return interpreted(drift_angle_of)(u, v, r, x_from_origin)


def seakeeping_inputs(state, x_from_origin: float = 0.0) -> SeakeepingInputs:
    """U, beta0 and heading for the seakeeping model from one manoeuvring state (see drift_angle_beta0)."""
    x = np.asarray(state, dtype=float)
    if x.shape == (10,):                              # one state: on Python floats (a steered ship's every step)
        values = x.tolist()
        return SeakeepingInputs(U=values[U_], beta0=_drift_angle_of_values(values, x_from_origin), psi=values[PSI])
    return SeakeepingInputs(U=float(x[U_]), beta0=drift_angle_beta0(x, x_from_origin), psi=float(x[PSI]))
