"""Time-domain ship motion model: the Cummins equation with a state-space fluid memory, excited by regular or
irregular waves through the frequency-domain tables, with drift angle, heading and sea state as inputs.

    (M + A_inf + V0 dA) qdd + (B_inf + B_visc + V0 dB) qd + mu + C_model q = F_exc(t),
    mu = C_r z,   zd = A_r z + B_r qd,

q = (sway, heave, roll, pitch, yaw) of the wave-induced motion about the mean course (ship axes of the tables:
x forward, y starboard, z down, origin on the waterline at the LCB). The memory (A_r, B_r, C_r) comes from
hydro.timedomain.memory fitted to the table's zero-drift A(omega), B(omega) on the encounter-frequency grid.
The excitation of every wave component k (amplitude a_k, frequency omega_k, direction relative to the ship chi_k,
phase eps_k) is Re[a_k F(omega_k, chi_k; beta0) e^{i(omega_e,k t + eps_k)}] with F = F1 + tau F_tau from the tables
and the true encounter frequency omega_e = omega + nu U cos chi + nu0 V0 (nu0 = -nu sin chi, V0 = -U beta0): the
drift acts through the tau-linear exciting force, the Doppler shift of the encounter frequency (to which the memory
responds) and the lateral-current change of the radiation impedance, dA, dB per unit V0, taken at the sea state's
mean encounter frequency. C_model = hydrostatics + the heave-pitch speed stiffness + course-keeping springs in sway
and yaw (restoring_matrix; docs/theory/timedomain.md section 1). Negative encounter frequencies (following waves
overtaken by the ship) need nothing special: the phase runs backwards.

The linear part is integrated exactly: the state s = (q, qd, z) obeys sd = Ac s + Bc F(t); with F linear between
steps (first-order hold) the step is s_{n+1} = Phi s_n + G0 F_n + G1 F_{n+1}, Phi = e^{Ac dt} (computed once per
configuration). Cost per step is independent of the run length and memory is constant.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from hydro.compiled import interpreted, kernel
from hydro.drift import Drift, DriftRangeError, encounter_frequency
from hydro.limits import check_advance_steps
from hydro.timedomain.memory import REDUCTION_RTOL, balanced_truncation, build_memory, hold_discretisation, \
    state_space_response

__all__ = ["ShipMotionModel", "ModelOutputs", "InputError", "check_finite", "check_angle", "foh_discretisation",
           "MAX_ANGLE_TURNS"]

#: the largest angle (heading, wave direction, wave phase) accepted, in turns: angles are not wrapped, and 1000
#: turns keep sin and cos accurate to ~1e-12 rad (a heading of 1e300 deg would have no significant digit left)
MAX_ANGLE_TURNS = 1000

_MIRROR = np.array([-1.0, 1.0, -1.0, 1.0, -1.0])  # y -> -y: sway, roll, yaw change sign
_MIRROR10 = np.concatenate([_MIRROR, -_MIRROR])    # (F1 | F_tau): the mirror image also reverses the drift


class InputError(ValueError):
    """An input (drift angle, heading, sea state, time step) outside what the model can represent."""


def check_finite(name: str, value) -> float:
    """value as a float if it is a finite real number (not a bool, not a string); else InputError naming it."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"{name} must be a number, got {value!r}")
    try:
        v = float(value)
    except OverflowError:  # an int beyond the float range (10**400)
        raise InputError(f"{name} must be finite, got an integer of {len(str(abs(int(value))))} digits") from None
    if not math.isfinite(v):
        raise InputError(f"{name} must be finite, got {value!r}")
    return v


def check_angle(name: str, value, unit: str = "deg") -> float:
    """check_finite, and |value| at most MAX_ANGLE_TURNS turns (unit "deg" or "rad"); else InputError naming it."""
    v = check_finite(name, value)
    limit = MAX_ANGLE_TURNS * (360.0 if unit == "deg" else 2.0 * math.pi)
    if abs(v) > limit:
        raise InputError(f"{name} = {v:g} {unit} is beyond +-{limit:g} {unit} ({MAX_ANGLE_TURNS} turns; angles are "
                         f"not wrapped, so a larger one has lost its precision)")
    return v


@kernel
def course_velocity(U, V0, psi):
    """(v_N, v_E) [m/s] of the mean course in the earth frame: the speed U along the heading psi and the lateral
    velocity V0 = -U beta0 along the body y axis (starboard)."""
    return U * math.cos(psi) - V0 * math.sin(psi), U * math.sin(psi) + V0 * math.cos(psi)


_course_velocity = interpreted(course_velocity)     # on Python floats (quicker than a compiled call from Python)


def foh_discretisation(Ac: np.ndarray, Bc: np.ndarray, dt: float):
    """Exact first-order-hold discretisation of sd = Ac s + Bc u: s_{n+1} = Phi s_n + G0 u_n + G1 u_{n+1}
    (hydro.timedomain.memory.hold_discretisation)."""
    return hold_discretisation(Ac, Bc, dt, "foh")


@dataclass
class ModelOutputs:
    """One time step's outputs in the model frame (docs/theory/timedomain.md; ROS/NED conversions in frames.py)."""

    t: float
    north: float            # position of the ship (mean course + wave-induced sway, heave) in the earth frame
    east: float
    down: float
    roll: float
    pitch: float
    yaw: float              # heading + wave-induced yaw [rad]
    u: float                # body velocities (x forward, y starboard, z down) [m/s]
    v: float
    w: float
    p: float                # body angular rates [rad/s]
    q: float
    r: float
    wave_elevation: float   # at the origin of the ship axes [m], upward positive
    motions: np.ndarray = field(default_factory=lambda: np.zeros(5))


def _phasor_powers(z: np.ndarray, m: int) -> np.ndarray:
    """z^n for n = 1..m, shape (m, z.size): with K = ceil(sqrt(m)), z^(Kq + r) = (z^K)^q z^r from two cumulative
    products of ~sqrt(m) rows each and one broadcast product (rounding ~2 sqrt(m) eps; a cumulative product along
    all m rows costs m strided passes)."""
    K = max(1, math.isqrt(m - 1) + 1) if m > 1 else 1
    B = np.empty((K, z.size), complex)
    B[0] = 1.0
    if K > 1:
        B[1:] = z
        np.cumprod(B[1:], axis=0, out=B[1:])          # z^r, r = 0..K-1
    nq = -(-(m + 1) // K)
    A = np.empty((nq, z.size), complex)
    A[0] = 1.0
    if nq > 1:
        A[1:] = B[-1] * z                              # z^K
        np.cumprod(A[1:], axis=0, out=A[1:])          # z^(K q)
    P = (A[:, None, :] * B[None, :, :]).reshape(nq * K, z.size)
    return P[1:m + 1]


@functools.lru_cache(maxsize=1)
def _blas_controller():
    """One threadpoolctl controller per process (creating one scans the loaded libraries, ~2 ms)."""
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


def _diagonal_recursion(lam: np.ndarray, y0: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Y[n] = lam Y[n-1] + w[n] (elementwise in the modes), Y[-1] = y0, for n = 0..m-1: (m, n_modes); one vector
    operation over all modes per step (a first-order filter per mode costs a call per mode and chunk)."""
    Y = np.empty(w.shape, complex)
    prev = np.asarray(y0, complex)
    for n, wn in enumerate(w):
        prev = lam * prev + wn
        Y[n] = prev
    return Y


class _Excitation:
    """Exciting-force coefficients of a set of wave components, interpolated from the tables.

    For each component (frequency omega_k on or inside the table's frequency range) the table's F1 and F_tau are
    interpolated in omega once (cubic spline), then in the relative direction chi at run time (linear on the
    table's chi grid, mirrored for chi < 0: F1(-chi) = S F1(chi), F_tau(-chi) = -S F_tau(chi), S = diag(-1, 1, -1,
    1, -1), because the mirror image y -> -y also reverses the drift)."""

    def __init__(self, tables, fn_index, omega):
        from scipy.interpolate import CubicSpline

        w_tab = tables.omega
        if np.any(omega < w_tab[0] * (1 - 1e-9)) or np.any(omega > w_tab[-1] * (1 + 1e-9)):
            raise InputError(f"wave frequencies {omega.min():.3f}-{omega.max():.3f} rad/s leave the table's range "
                             f"{w_tab[0]:.3f}-{w_tab[-1]:.3f} rad/s")
        self.chi_grid = np.radians(tables.chi_deg)
        if self.chi_grid[0] > 1e-9 or self.chi_grid[-1] < math.pi - 1e-9:
            raise InputError("the table must cover headings 0-180 deg for the time-domain model")
        F1 = tables.F1[fn_index]      # (n_chi, n_omega, 5)
        Ft = tables.F_tau[fn_index]
        exact = np.isin(omega, w_tab)
        if np.all(exact):  # components on the table grid: no interpolation in omega
            idx = np.searchsorted(w_tab, omega)
            self.F1 = F1[:, idx]
            self.Ft = Ft[:, idx]
        else:
            self.F1 = CubicSpline(w_tab, F1, axis=1)(omega)
            self.Ft = CubicSpline(w_tab, Ft, axis=1)(omega)

    @functools.cached_property
    def FF(self) -> np.ndarray:
        """F1 and F_tau side by side, (n_chi, n_components, 10): interpolated in one pass."""
        return np.concatenate([self.F1, self.Ft], axis=2)

    def cells(self, chi):
        """The relative directions chi (rad, any range) wrapped to [-pi, pi) and the index j of the chi-grid cell of
        |chi| (chi_grid[j] <= |chi| <= chi_grid[j + 1]); the interpolation is linear in |chi| within a cell and
        mirrored (_MIRROR10) for chi < 0."""
        chi = (np.asarray(chi, float) + math.pi) % (2 * math.pi) - math.pi
        g = self.chi_grid
        return chi, np.clip(np.searchsorted(g, np.abs(chi)) - 1, 0, g.size - 2)

    def at(self, chi):
        """(F1, F_tau) for components at relative directions chi (rad, any range): (n, 5) each."""
        if getattr(self, "_dg", None) is None:
            self._dg = np.diff(self.chi_grid)
            self._n = np.arange(self.F1.shape[1])
        chi, j = self.cells(chi)
        c = np.abs(chi)
        g = self.chi_grid
        w = ((c - g[j]) / self._dg[j])[:, None]
        n = self._n[:c.size] if c.size == self._n.size else np.arange(c.size)
        FF = self.FF
        lo = FF[j, n]
        F = lo + w * (FF[j + 1, n] - lo)
        F = np.where((chi < 0)[:, None], _MIRROR10 * F, F)
        return F[:, :5], F[:, 5:]


class ShipMotionModel:
    """The time-domain model: one object per ship, table and time step; inputs may change between steps.

    Frames (docs/theory/timedomain.md): earth NED (north, east, down); heading psi0 clockwise from north; body axes
    x forward, y starboard, z down (the tables' axes); waves come FROM compass direction mu (deg) and meet the ship
    at chi = psi0 - mu (0 head waves, 90 deg from port, the tables' convention); drift angle beta0 (the paper's sign,
    V0 = -U beta0: negative = drifting to starboard).
    """

    def __init__(self, tables, memory, dt: float = 0.05, fn_index: int = 0, heading_deg: float = 0.0,
                 beta0_deg: float = 0.0, north: float = 0.0, east: float = 0.0, current_correction: bool = True,
                 course_keeping_period: float = 300.0):
        if not (math.isfinite(dt) and dt > 0):
            raise InputError(f"time step dt must be a positive number, got {dt}")
        self.tables = tables
        self.memory = memory
        self.dt = float(dt)
        n_fn = int(np.asarray(tables.speed).size)
        if isinstance(fn_index, bool) or not isinstance(fn_index, (int, np.integer)) or not 0 <= fn_index < n_fn:
            raise InputError(f"fn_index = {fn_index!r} must be an integer in [0, {n_fn - 1}] (the table's "
                             f"{n_fn} Froude number(s))")
        self.fn_index = int(fn_index)
        self.g = float(tables.metadata["ship"]["g"])
        self.U = float(tables.speed[self.fn_index])
        # the speed of the mean course [m/s]: the table's U unless a manoeuvring model sets it (set_course); it moves
        # the ship and sets the encounter frequencies and V0, while A, B, F stay those of the table speed U
        self.course_speed = self.U
        self._v0_discretised = 0.0
        self.M = np.asarray(tables.M, float)
        self.C = np.asarray(tables.C, float)
        self.current_correction = current_correction
        if not (math.isfinite(course_keeping_period) and course_keeping_period > 0):
            raise InputError(f"course_keeping_period must be a positive number of seconds, got {course_keeping_period}")
        self.course_keeping_period = float(course_keeping_period)
        # constant viscous damping: the table's value at the roll natural frequency
        bv = tables.B_visc[self.fn_index]
        self.B_visc = np.median(bv.reshape(-1, 5, 5), axis=0)
        self._components = None
        self._sea = None
        self._force_cache = self._gain_cache = None
        self._steady = self._elevation = None
        self._initial = dict(heading_deg=heading_deg, beta0_deg=beta0_deg, north=north, east=east)
        self.reset()

    # ------------------------------------------------------------------ configuration
    def reset(self):
        init = self._initial
        self.t = 0.0
        self.heading = math.radians(self._check_heading(init["heading_deg"]))
        self._set_drift_value(self._check_beta(init["beta0_deg"]))
        self.north, self.east = float(init["north"]), float(init["east"])
        self.course_speed = self.U
        nm = self.memory.n_states
        self.state = np.zeros(10 + nm)
        self._discretise()
        if self._components is not None:
            self._phase = self._components.phase.copy()
        self._F_prev = self._excitation_force()

    @property
    def max_drift_deg(self) -> float:
        """The largest |beta0| accepted: the table's drift range (DriftTables.drift_range_deg)."""
        return float(self.tables.drift_range_deg[1])

    def _check_beta(self, b):
        """beta0_deg if it is a finite number within the table's drift range, else InputError naming both."""
        b = check_finite("drift angle beta0", b)
        try:
            return self.tables.drift(b).beta0_deg
        except DriftRangeError as exc:
            raise InputError(str(exc)) from None

    def _set_drift_value(self, beta0_deg: float):
        self.drift = Drift(beta0_deg)
        self.beta0 = self.drift.beta0        # [rad]

    @property
    def V0(self) -> float:
        """Lateral velocity V0 = -U beta0 [m/s] (eq. 3) of the mean course (U: the course speed)."""
        return self.drift.lateral_velocity(self.course_speed)

    def _check_heading(self, h):
        return check_angle("heading", h)

    def restoring_matrix(self) -> np.ndarray:
        """The model's total stiffness: hydrostatics C + the speed stiffness C_speed = -D of the heave-pitch block +
        the course-keeping springs in sway and yaw. Sway and yaw have no restoring; D of yaw (U^2 A22-type terms)
        is the destabilising Munk moment of a ship without rudder (divergence time ~9 s for the S-175 at Fn 0.15).
        The model describes the wave-induced motion about a mean course held by the inputs (autopilot), so sway and
        yaw get weak course-keeping springs of period `course_keeping_period` instead (docs/theory/timedomain.md
        section 1): at wave frequencies the yaw response therefore differs from the free-ship RAO of the tables by
        the Munk term, D66/(omega_e^2 (M + A)66) (~5 % at omega_e = 0.5 rad/s)."""
        Minf = self.M + self.memory.A_inf
        Cs = np.array(self.memory.C_speed, float)
        Cs[[0, 2, 4], :] = 0.0
        Cs[:, [0, 2, 4]] = 0.0
        wc = 2 * math.pi / self.course_keeping_period
        Cs[0, 0] += Minf[0, 0] * wc**2
        Cs[4, 4] += Minf[4, 4] * wc**2
        return self.C + Cs

    def _system_matrices(self, V0: float | None = None):
        """(Ac, Bc) of the continuous system, with the lateral-current correction at V0 (default the course's)."""
        mem = self.memory
        Minf = self.M + mem.A_inf
        Bd = mem.B_inf + self.B_visc
        V0 = self.V0 if V0 is None else V0
        self._v0_discretised = V0
        if self.current_correction and V0 != 0.0:
            dA, dB = self._current_matrices()
            Minf = Minf + V0 * dA
            Bd = Bd + V0 * dB
        Ctot = self.restoring_matrix()
        Minv = np.linalg.inv(Minf)
        nm = mem.n_states
        n = 10 + nm
        Ac = np.zeros((n, n))
        Ac[0:5, 5:10] = np.eye(5)
        Ac[5:10, 0:5] = -Minv @ Ctot
        Ac[5:10, 5:10] = -Minv @ Bd
        if nm:
            Ac[5:10, 10:] = -Minv @ mem.Cr
            Ac[10:, 5:10] = mem.Br
            Ac[10:, 10:] = mem.Ar
        Bc = np.zeros((n, 5))
        Bc[5:10] = Minv
        return Ac, Bc

    def _current_matrices(self):
        """The lateral-current change of the radiation impedance per unit V0, -w^2 dA + i w dB = Z_current(w), taken
        at the reference frequency: the mean true encounter frequency |omega_e0 + nu0 V0| of the sea state, weighted
        by energy (for a regular wave its encounter frequency, where the frequency domain evaluates it as well:
        hydro.strip.response, encounter="exact")."""
        t = self.tables
        grid = t.omega_grid
        Z = t.Z_current_grid[self.fn_index]
        w_ref = self._reference_frequency()
        k = int(np.clip(np.searchsorted(grid, w_ref), 1, grid.size - 1))
        f = (w_ref - grid[k - 1]) / (grid[k] - grid[k - 1])
        Zr = (1 - f) * Z[k - 1] + f * Z[k]
        return -Zr.real / w_ref**2, Zr.imag / w_ref

    def _reference_frequency(self):
        if self._components is None or len(self._components) == 0:
            return float(self.tables.omega_grid[self.tables.omega_grid.size // 2])
        c = self._components
        chi = self.heading - c.direction
        we = self.drift.encounter_frequency(c.omega, c.wavenumber, self.course_speed, chi)  # the true omega_e0 + nu0 V0
        p = c.amplitude**2
        return float(max(np.sum(p * np.abs(we)) / np.sum(p), self.tables.omega_grid[0]))

    def _discretise(self, V0: float | None = None):
        """Phi, G0, G1 of a step of dt (first-order hold), the lateral-current correction at V0 (default the
        course's)."""
        Ac, Bc = self._system_matrices(V0)
        self._Ac, self._Bc = Ac, Bc
        self._partial = {}  # step length -> (Phi, G0, G1) for steps other than dt (advance_to)
        # one BLAS thread: for matrices of ~100 rows a second thread costs more than it saves (twice the time when
        # the other core is busy), and a manoeuvring ship re-discretises while it runs
        with _blas_controller().limit(limits=1, user_api="blas"):
            self.Phi, self.G0, self.G1 = foh_discretisation(Ac, Bc, self.dt)
        self._modal_cache = None  # the modal form of run(), computed when a block run needs it

    @property
    def _modal(self):
        """Modal form of the step for block runs (run()): Phi = V diag(lam) V^-1, or None if V is ill-conditioned."""
        if self._modal_cache is None:
            lam, V = np.linalg.eig(self.Phi)
            cond = np.linalg.cond(V)
            self._modal_cache = ((lam, V, np.linalg.inv(V)) if cond < 1e8 else None,)
        return self._modal_cache[0]

    # ------------------------------------------------------------------ inputs
    def set_sea_state(self, components):
        """Wave components (hydro.timedomain.waves.WaveComponents, earth frame, 'comes from' compass directions) or None."""
        self._force_cache = None
        self._gain_cache = None
        self._steady = self._elevation = None
        if components is not None and len(components) > 0:
            self._exc = _Excitation(self.tables, self.fn_index, np.asarray(components.omega, float))
            self._components = components
            k = components.wavenumber
            self._k_cos = k * np.cos(components.direction)
            self._k_sin = k * np.sin(components.direction)
            self._phase = components.phase.copy()
            # advance the phases to the current position/time
            self._phase = self._phase + components.omega * self.t + components.wavenumber * (
                self.north * np.cos(components.direction) + self.east * np.sin(components.direction))
        else:
            self._components = None
        if self.current_correction and self.beta0 != 0.0:
            self._discretise()
        self._F_prev = self._excitation_force()

    def set_sea_state_with_ramp(self, sea):
        """A hydro.timedomain.waves sea state (RegularWave, IrregularSea, CrossFade) or None; its ramp gain is applied at run
        time through the component gains."""
        self._sea = sea
        self.set_sea_state(None if sea is None else sea.components)

    def set_drift(self, beta0_deg: float):
        b = self._check_beta(beta0_deg)
        if b != self.drift.beta0_deg:
            self._set_drift_value(b)
            if self.current_correction:
                self._discretise()

    def set_heading(self, heading_deg: float):
        self.heading = math.radians(self._check_heading(heading_deg))

    def set_course(self, heading_deg: float, beta0_deg: float, speed: float, v0_tolerance: float = 0.0):
        """The mean course of a manoeuvring ship: heading [deg], drift angle beta0 [deg] and speed U [m/s] (> 0).
        The lateral-current correction of the radiation impedance (V0 dA, V0 dB) is re-discretised when V0 has
        moved by more than v0_tolerance [m/s] since the last discretisation (0: at every change); the excitation
        (tau, encounter frequencies) and the kinematics follow every call exactly."""
        b = self._check_beta(beta0_deg)
        U = check_finite("course speed", speed)
        if U <= 0:
            raise InputError(f"course speed {U} m/s must be > 0")
        self.set_checked_course(math.radians(self._check_heading(heading_deg)), Drift(b), U, v0_tolerance)

    def set_checked_course(self, heading_rad: float, drift: Drift, speed: float, v0_tolerance: float = 0.0):
        """set_course with inputs already checked (a finite heading [rad], a Drift within the table's range, a
        finite speed > 0): for callers that give the same course to several models (hydro.timedomain.stack)."""
        self.heading = heading_rad
        self.drift = drift
        self.beta0 = drift.beta0
        self.course_speed = speed
        if self.current_correction and abs(self.V0 - self._v0_discretised) > v0_tolerance:
            self._discretise(self._discretisation_v0(v0_tolerance))

    def _discretisation_v0(self, v0_tolerance: float) -> float:
        """The V0 [m/s] a re-discretisation takes once V0 has left the band |V0 - V0_d| <= v0_tolerance around the
        last discretisation's V0_d: V0 itself after a jump (a change of more than twice the tolerance) or without a
        tolerance (0 or inf); after a gradual change, V0 + v0_tolerance in the direction V0 has moved (within the
        table's drift range at the course speed), so that a change that goes on crosses the whole band before the
        next re-discretisation: half as many of them for the same bound |V0 - V0_d| <= v0_tolerance."""
        V0 = self.V0
        change = V0 - self._v0_discretised
        if not 0.0 < v0_tolerance < math.inf or abs(change) > 2.0 * v0_tolerance:
            return V0
        limit = self.course_speed * math.radians(self.max_drift_deg)
        return min(limit, max(-limit, V0 + math.copysign(v0_tolerance, change)))

    # ------------------------------------------------------------------ stepping
    def _course_velocity(self):
        return _course_velocity(self.course_speed, self.V0, self.heading)

    def _excitation_force(self) -> np.ndarray:
        if self._components is None:
            return np.zeros(5)
        return np.real((self._amplitudes(self.t) * np.exp(1j * self._phase)) @ self._component_forces())

    def _component_forces(self) -> np.ndarray:
        """F1 + tau F_tau of every component at the present heading and drift, (n_components, 5) complex;
        recomputed only when the heading, the drift or the sea state change."""
        key = (self.heading, self.beta0, self.course_speed)
        if self._force_cache is None or self._force_cache[0] != key:
            self._force_cache = (key, self._compute_component_forces())
        return self._force_cache[1]

    def _compute_component_forces(self) -> np.ndarray:
        c = self._components
        chi = self.heading - c.direction
        F1, Ft = self._exc.at(chi)
        we0 = encounter_frequency(c.omega, c.wavenumber, self.course_speed, chi)
        tau = self.drift.tau(we0, self.course_speed, self.g)
        return F1 + tau[:, None] * Ft

    def _amplitudes(self, t):
        """Component amplitudes times the sea state's ramp gains at time(s) t."""
        c = self._components
        if self._sea is None:
            return c.amplitude
        if np.ndim(t) == 0 and t >= self._sea.steady_after:  # ramps over: constant gains, computed once
            if self._gain_cache is None:
                self._gain_cache = c.amplitude * self._sea.component_gain(float(t))
            return self._gain_cache
        return c.amplitude * self._sea.component_gain(t)

    def step(self, n: int = 1):
        """Advance n steps of dt."""
        for _ in range(n):
            self._advance(self.dt, self.Phi, self.G0, self.G1)
        return self.outputs()

    def advance_to(self, t_end: float, tol: float = 1e-9, outputs: bool = True):
        """Advance to time t_end (>= t) in steps of dt and, if t_end - t is not a whole number of steps, one shorter
        final step, discretised exactly like dt (first-order hold) and cached per step length. Any communication
        step of a co-simulation is therefore honoured exactly; steps shorter than dt only change the excitation's
        piecewise-linear interpolation (error O((omega_e h)^2 / 12), below 1e-4 at dt = 0.05 s)."""
        t_end = check_finite("target time", t_end)
        remaining = t_end - self.t
        if remaining < -tol:
            raise InputError(f"target time {t_end} lies before the model time {self.t}")
        check_advance_steps(self.t, t_end, self.dt)
        n = int(math.floor(remaining / self.dt + tol))
        for _ in range(n):
            self._advance(self.dt, self.Phi, self.G0, self.G1)
        h = t_end - self.t
        if h > tol * max(1.0, abs(t_end)):
            self._advance(h, *self.step_matrices(h))
        if abs(self.t - t_end) <= tol * max(1.0, abs(t_end)):
            self.t = float(t_end)  # no drift of the clock by rounding of the step sums
        return self.outputs() if outputs else None

    def step_matrices(self, h: float):
        """(Phi, G0, G1) of a step of h seconds: dt's, or the exact first-order hold of h cached per step length
        (at most 65 lengths: variable step sizes of an adaptive master)."""
        if h == self.dt:
            return self.Phi, self.G0, self.G1
        key = round(h, 12)
        mats = self._partial.get(key)
        if mats is None:
            if len(self._partial) > 64:
                self._partial.clear()
            mats = self._partial[key] = foh_discretisation(self._Ac, self._Bc, h)
        return mats

    def _advance(self, h, Phi, G0, G1):
        if Phi is self.Phi and self._advance_steady():
            return
        vn, ve = self._course_velocity()
        if self._components is not None:
            self._phase = self._phase + h * (self._components.omega + vn * self._k_cos + ve * self._k_sin)
        self.north += vn * h
        self.east += ve * h
        self.t += h
        F = self._excitation_force()
        self.state = Phi @ self.state + G0 @ self._F_prev + G1 @ F
        self._F_prev = F

    _RESYNC_STEPS = 256  # steps between exact re-evaluations of the phasors e^{i theta_k} of the steady step

    def _advance_steady(self) -> bool:
        """One step of dt when the sea state's gains are constant (no ramp or fade running at the new time): the
        same step as the general path, with the per-configuration constants (heading, drift, sea state, Phi) kept
        in `_steady`: the phasor rotations e^{i dt dtheta_k}, the gain-weighted forces [a_k F_k | a_k] (force and
        wave elevation from one product) and [Phi | G0 | G1]. The phasors z_k = e^{i theta_k} are advanced by
        multiplication and recomputed from the phases every _RESYNC_STEPS steps and whenever the phases were
        changed elsewhere (rounding of the products stays ~_RESYNC_STEPS eps). Returns False (nothing done) when
        the general path must take the step."""
        c = self._components
        t_new = self.t + self.dt
        if c is not None and self._sea is not None and not t_new >= self._sea.steady_after:
            return False
        key = (self.heading, self.beta0, self.course_speed, id(c), id(self.Phi), id(self._sea))
        st = self._steady
        if st is None or st["key"] != key:
            vn, ve = self._course_velocity()
            st = {"key": key, "refs": (c, self.Phi, self._sea),  # held: the ids in the key stay unique
                  "vn": vn, "ve": ve, "W": np.hstack([self.Phi, self.G0, self.G1]),
                  "x": np.zeros(self.Phi.shape[0] + 10)}
            if c is not None:
                st["dtheta"] = self.dt * (c.omega + vn * self._k_cos + ve * self._k_sin)
                st["rot"] = np.exp(1j * st["dtheta"])
                amp = self._amplitudes(t_new)
                st["CF"] = np.concatenate([amp[:, None] * self._component_forces(), amp[:, None]], axis=1)
                st["phase_ref"] = None
            self._steady = st
        h = self.dt
        vn, ve = st["vn"], st["ve"]
        if c is not None:
            if self._phase is not st["phase_ref"] or st["n"] >= self._RESYNC_STEPS:
                self._phase = self._phase + st["dtheta"]
                st["z"] = np.exp(1j * self._phase)
                st["n"] = 0
            else:
                self._phase += st["dtheta"]
                st["z"] *= st["rot"]
                st["n"] += 1
            st["phase_ref"] = self._phase
            y = (st["z"] @ st["CF"]).real
            F = y[:5]
            self._elevation = (t_new, float(y[5]))
        else:
            F = np.zeros(5)
        self.north += vn * h
        self.east += ve * h
        self.t = t_new
        x = st["x"]
        n = self.state.size
        x[:n] = self.state
        x[n:n + 5] = self._F_prev
        x[n + 5:] = F
        self.state = st["W"] @ x
        self._F_prev = F
        return True

    def run(self, n: int, chunk: int = 1024) -> dict:
        """Advance n steps with the inputs held constant, vectorised over time (same result as n calls of step(),
        to rounding): the excitation of all steps of a chunk at once, and the linear recursion in modal form
        (a diagonal recursion over the eigenvalues of Phi, one vector operation per step). Returns arrays t (n,), motions (n, 5),
        velocities (n, 5), north, east (n,) of the mean course and wave_elevation (n,)."""
        if self._modal is None:  # ill-conditioned modal basis: plain stepping
            out = {k: [] for k in ("t", "motions", "velocities", "north", "east", "wave_elevation")}
            for _ in range(n):
                self.step()
                out["t"].append(self.t)
                out["motions"].append(self.state[0:5].copy())
                out["velocities"].append(self.state[5:10].copy())
                out["north"].append(self.north)
                out["east"].append(self.east)
                out["wave_elevation"].append(self.wave_elevation())
            return {k: np.array(v) for k, v in out.items()}
        with _blas_controller().limit(limits=1, user_api="blas"):  # small matrices: threads cost more than they save
            return self._run_modal(n, chunk)

    def _run_modal(self, n: int, chunk: int) -> dict:
        lam, V, Vinv = self._modal
        vn, ve = self._course_velocity()
        c = self._components
        res = {k: np.zeros(n) for k in ("t", "north", "east", "wave_elevation")}
        res["motions"] = np.zeros((n, 5))
        res["velocities"] = np.zeros((n, 5))
        if c is not None:
            Fk = self._component_forces()
            dth = self.dt * (c.omega + c.wavenumber * (vn * np.cos(c.direction) + ve * np.sin(c.direction)))
        y = Vinv @ self.state
        G0m, G1m = Vinv @ self.G0, Vinv @ self.G1
        done = 0
        while done < n:
            m = min(chunk, n - done)
            k = np.arange(1, m + 1)
            t = self.t + k * self.dt
            if c is not None:
                # e^{i theta_k(n)} = e^{i theta_k(0)} (e^{i dtheta_k})^n, the powers n = 1..m from two short
                # tables (_phasor_powers), restarted exactly from the phase at every chunk
                R = _phasor_powers(np.exp(1j * dth), m)
                z0 = np.exp(1j * self._phase)
                if self._sea is None or t[0] >= self._sea.steady_after:
                    # constant gains: amplitudes and start phasors folded into the (n_components, 6) right factor
                    a = z0 * self._amplitudes(t[-1])
                    y6 = np.real(R @ np.concatenate([a[:, None] * Fk, a[:, None]], axis=1))
                    F, elev = y6[:, :5], y6[:, 5]
                else:
                    R *= z0[None, :] * self._amplitudes(t)
                    F = np.real(R @ Fk)
                    elev = R.real.sum(axis=1)
                self._phase = self._phase + m * dth
            else:
                F = np.zeros((m, 5))
                elev = np.zeros(m)
            Fprev = np.vstack([self._F_prev[None, :], F[:-1]])
            w = Fprev @ G0m.T + F @ G1m.T  # (m, n_states) modal inputs
            Y = _diagonal_recursion(lam, y, w)
            y = Y[-1].copy()
            S = np.real(Y @ V[:10].T)  # positions and velocities only
            sl = slice(done, done + m)
            res["t"][sl] = t
            res["motions"][sl] = S[:, 0:5]
            res["velocities"][sl] = S[:, 5:10]
            res["north"][sl] = self.north + k * self.dt * vn
            res["east"][sl] = self.east + k * self.dt * ve
            res["wave_elevation"][sl] = elev
            self.t = float(t[-1])
            self.north += m * self.dt * vn
            self.east += m * self.dt * ve
            self._F_prev = F[-1].copy() if c is not None else np.zeros(5)
            done += m
        self.state = np.real(V @ y)
        return res

    def wave_elevation(self) -> float:
        if self._components is None:
            return 0.0
        if self._elevation is not None and self._elevation[0] == self.t and self._phase is self._steady["phase_ref"]:
            return self._elevation[1]  # computed with the force of the last steady step
        return float(np.sum(self._amplitudes(self.t) * np.cos(self._phase)))

    def accelerations(self, state: np.ndarray | None = None, force: np.ndarray | None = None) -> np.ndarray:
        """q_dd (sway, heave, roll, pitch, yaw accelerations) at the present time: the equation of motion's right-hand
        side, (Ac s + Bc F(t))[5:10] with the exciting force F(t) of this instant (section 3); of a given state s and
        force F instead of the model's own (a caller that keeps them, hydro.timedomain.stack)."""
        s = self.state if state is None else state
        F = self._F_prev if force is None else force
        return (self._Ac[5:10] @ s + self._Bc[5:10] @ F).copy()

    def outputs(self) -> ModelOutputs:
        q = self.state[0:5]
        qd = self.state[5:10]
        ps = self.heading
        vn, ve = self._course_velocity()
        # wave-induced sway adds to the position along the ship's y axis (starboard)
        north = self.north - q[0] * math.sin(ps)
        east = self.east + q[0] * math.cos(ps)
        V0 = self.V0
        return ModelOutputs(t=self.t, north=north, east=east, down=float(q[1]), roll=float(q[2]),
                            pitch=float(q[3]), yaw=float(ps + q[4]), u=self.course_speed, v=float(V0 + qd[0]),
                            w=float(qd[1]), p=float(qd[2]), q=float(qd[3]), r=float(qd[4]),
                            wave_elevation=self.wave_elevation(), motions=q.copy())


@dataclass
class MemoryModel:
    """Infinite-frequency matrices and the state-space fluid memory used by ShipMotionModel.

    A_inf, B_inf, C_speed (5x5): the Cummins coefficients (C_speed: the speed-dependent restoring that the
    1/omega^2 part of A(omega) of a forward-speed strip theory represents); Ar, Br, Cr: zd = Ar z + Br qd, mu = Cr z.
    """

    A_inf: np.ndarray
    B_inf: np.ndarray
    C_speed: np.ndarray
    Ar: np.ndarray
    Br: np.ndarray
    Cr: np.ndarray
    report: list = field(default_factory=list)
    fitted_order: int = 0           # the fit's states before the balanced truncation (0: not reduced / not known)
    reduction_change: float = 0.0   # the truncation's largest change of a coupling's response, of its own size

    @property
    def n_states(self) -> int:
        return self.Ar.shape[0]

    @classmethod
    def from_tables(cls, tables, fn_index: int = 0, r2_target: float = 0.99999, max_order: int = 20,
                    reduction_rtol: float | None = REDUCTION_RTOL):
        """Fit the memory to the table's zero-drift A(omega), B(omega) on its encounter-frequency grid, and reduce
        its order by balanced truncation (hydro.timedomain.memory.balanced_truncation: every coupling's response
        kept to reduction_rtol of its own size; None: the fit as it is).

        Default accuracy R2 >= 0.99999 per coupling (order <= 20): the RAO of sway and yaw, whose impedance is small
        at low encounter frequency (no restoring), needs the couplings to ~0.1 %; at R2 0.9995 the sway-yaw
        coupling's 0.6 % error put the beam-sea yaw 18 % off at lambda/L 2.6 (docs/theory/timedomain.md section 4).
        The truncation's 1e-4 is ~30 times below that fit's own error (docs/theory/radiation_memory.md, 4a)."""
        w = tables.omega_grid
        ss = build_memory(w, tables.A_grid[fn_index], tables.B_grid[fn_index], A_inf_hint=tables.A_inf[fn_index],
                          r2_target=r2_target, max_order=max_order)
        Ar, Br, Cr, change = ss.Ar, ss.Br, ss.Cr, 0.0
        if reduction_rtol is not None:
            red = balanced_truncation(ss.Ar, ss.Br, ss.Cr, w, rtol=reduction_rtol)
            Ar, Br, Cr, change = red.Ar, red.Br, red.Cr, red.max_relative_change
        return cls(A_inf=ss.A_inf, B_inf=ss.B_inf, C_speed=ss.C_speed, Ar=Ar, Br=Br, Cr=Cr, report=ss.table(),
                   fitted_order=ss.n_states, reduction_change=change)

    def impedance(self, omega):
        """-w^2 (A_inf + memory added mass) + i w (B_inf + memory damping) + C_speed of the model, (n, 5, 5): the
        radiation impedance the time-domain model actually uses (for consistency checks against the tables)."""
        w = np.atleast_1d(np.asarray(omega, float))
        Kh = state_space_response(self.Ar, self.Br, self.Cr, w)
        return (-w[:, None, None]**2 * self.A_inf + 1j * w[:, None, None] * (self.B_inf + Kh)) + self.C_speed
