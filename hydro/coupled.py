"""A ship that is steered: the manoeuvring model (rudder and propeller, hydro.manoeuvring) gives the low-frequency
motion, and the wave-frequency seakeeping model (hydro.timedomain) rides on it (docs/theory/coupling.md).

    sim = SteeredShipSimulation.from_file("s175_multispeed.npz", dt=0.05, heading_deg=0.0, rpm=70.0)
    sim.set_waves(IrregularSeaSpec(hs=3.0, tp=10.0, direction_deg=270.0), ramp_s=30.0)
    sim.set_rudder(math.radians(10.0))
    sim.advance_to(600.0)
    sim.outputs()          # SteeredOutputs: the pose = low-frequency + wave-frequency motion, actuators, U, beta0

Two time scales. At the start of every step of dt the manoeuvring state gives the seakeeping model its mean course:
the speed U = u, the drift angle beta0 = -v/u (the paper's sign, V0 = -U beta0 = v) and the heading psi
(hydro.manoeuvring.seakeeping_inputs); the manoeuvring model is stepped by RK4 with the commands held, the
seakeeping model by its exact first-order hold. The published pose is the sum: position and heading of the
manoeuvring model plus the wave-frequency sway and yaw, the manoeuvring heel plus the wave-frequency roll, heave and
pitch from the seakeeping model alone. The wave-frequency motion does not feed back into the manoeuvring model (no
mean wave drift forces, no added resistance). With the kernels compiled, a whole step of dt is one call of
`_steered_step` (the hand-over, the RK4 step and the step of all table speeds; docs/theory/coupling.md section 4).

Speed as a state: the table holds several Froude numbers; one seakeeping model per table speed runs on the common
mean course (each with the kinematics of the true speed: encounter frequencies, V0, tau) and the wave-frequency
motion is their linear interpolation in U (weights w_k(U), exact at a table speed). U or beta0 outside the table's
range is clamped for the hydrodynamic coefficients and reported once per excursion through `warnings` (a list of
messages, and the `on_warning` callback); the kinematics keep the true speed, and a clamped beta0 also sets the V0
of the encounter frequencies.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hydro.compiled import COMPILED, interpreted, kernel
from hydro.limits import check_advance_steps
from hydro.manoeuvring import ManoeuvringModel, load_coefficients, loading_from_ship, seakeeping_inputs
from hydro.manoeuvring.model import drift_angle_of, son_nomoto_rk4
from hydro.drift import Drift
from hydro.manoeuvring.coefficients import ManoeuvringCoefficients
from hydro.timedomain.frames import EnuPose, ned_to_enu, specific_force_flu
from hydro.timedomain.model import InputError, check_angle, check_finite, course_velocity
from hydro.timedomain.simulation import ShipSimulation, load_model_data_all
from hydro.timedomain.stack import _CALM, ModelStack, _linear_step, _rotated_wave_forces

__all__ = ["SteeredShipSimulation", "SteeredOutputs", "speed_weights", "V0_TOLERANCE"]

#: the lateral-current correction of the radiation impedance is re-discretised when V0 has moved by more than this
#: [m/s] (0.05 m/s: 0.4 deg of drift at 7 m/s) from the V0 of its discretisation, which is then taken this far ahead
#: of V0 in the direction it moves (ShipMotionModel._discretisation_v0); the excitation and the kinematics follow
#: every step exactly
V0_TOLERANCE = 0.05


@kernel
def _speed_interval(speeds, U):
    """The table-speed interval of U: (k, f, clamped) with U clamped to [speeds[0], speeds[-1]] (speeds increasing)
    lying at the fraction f of speeds[k] .. speeds[k + 1], and whether it had to be clamped (1e-12 relative slack);
    one table speed: (0, 0.0, U not within 1e-9 of it)."""
    K = len(speeds)
    if K == 1:
        return 0, 0.0, not abs(U - speeds[0]) <= 1e-9 * max(abs(U), abs(speeds[0]))
    clamped = U < speeds[0] * (1 - 1e-12) or U > speeds[K - 1] * (1 + 1e-12)
    u = min(max(U, speeds[0]), speeds[K - 1])
    i = 0
    while i < K and speeds[i] < u:      # i = bisect_left(speeds, u)
        i += 1
    k = min(max(i - 1, 0), K - 2)
    return k, (u - speeds[k]) / (speeds[k + 1] - speeds[k]), clamped


def _weights(K: int, k: int, f: float) -> np.ndarray:
    w = np.zeros(K)
    if K == 1:
        w[0] = 1.0
    else:
        w[k], w[k + 1] = 1.0 - f, f
    return w


def speed_weights(speeds, U: float) -> tuple[np.ndarray, bool]:
    """Linear-interpolation weights of the table speeds (increasing) at U, and whether U had to be clamped to
    [speeds[0], speeds[-1]]. One table speed: weight 1 (clamped unless U equals it)."""
    s = np.asarray(speeds, dtype=float).ravel()
    k, f, clamped = _speed_interval(_values(s), float(U))
    return _weights(s.size, k, f), bool(clamped)


@kernel
def _course(U, beta0, psi, speeds, lim_deg):
    """The mean course the seakeeping models get from a manoeuvring state's speed U = u, drift angle beta0 [rad]
    (the paper's sign, hydro.manoeuvring.drift_angle_beta0) and heading psi: beta0 [deg], the drift b [deg] the
    coefficients use (beta0 clamped to +-lim_deg), the speed interval (k, f) of _speed_interval and the two clamp
    flags. Returns (U, beta0_deg, b, psi, k, f, speed_clamped, drift_clamped)."""
    beta0_deg = beta0 * (180.0 / math.pi)      # math.degrees
    k, f, speed_clamped = _speed_interval(speeds, U)
    b = max(-lim_deg, min(lim_deg, beta0_deg))
    return U, beta0_deg, b, psi, k, f, speed_clamped, abs(beta0_deg) > lim_deg


@kernel
def _pose(x, s):
    """The published pose and body velocities (north, east, down, roll, pitch, yaw, u, v, w, p, q, r) of the
    manoeuvring state x (STATE_NAMES) plus the wave-frequency motion s = (q, qd) (sway, heave, roll, pitch, yaw and
    their rates): the wave-frequency sway moves the origin along the body y axis of the heading psi."""
    psi = x[5]
    return (x[3] - s[0] * math.sin(psi), x[4] + s[0] * math.cos(psi), s[1], x[7] + s[2], s[3], psi + s[4],
            x[0], x[1] + s[5], s[6], x[6] + s[7], s[8], x[2] + s[9])


#: what the kernels called from Python get for an array of floats: the array (compiled), its Python floats
#: (interpreted: quicker than numpy scalars)
_values = (lambda a: a) if COMPILED else (lambda a: a.tolist())

_POSE_NAMES = ("north", "east", "down", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r")
_pose_of_values = interpreted(_pose)       # outputs(): on Python floats (quicker than a compiled call from Python)

#: the layout of _steered_step's output vector
_X, _S, _POSE, _ETA, _CRS, _BETA = slice(0, 10), slice(10, 20), slice(20, 32), 32, slice(33, 43), 43


@kernel
def _steered_step(x, c0, c1, kman, h, speeds, lim_deg, v0_discretised, v0_tolerance, g, W, X,
                  phase0, z0, omega, k_cos, k_sin, rot, amp, slope, offset, RT, coef, out, Xn, phase, z):
    """One step of h of the steered ship (SteeredShipSimulation._apply_course, _step_manoeuvring and ModelStack.step in
    one call): the course of the state x (_course), the manoeuvring model's RK4 step (son_nomoto_rk4, command (c0, c1)
    held), the exciting forces of every table speed (_rotated_wave_forces: the phasors z0 carried along; calm water when
    phase0 is empty) and their linear steps (_linear_step on W and X, ModelStack._system and _load_states), the
    speed-weighted wave-frequency motion and the pose (_pose) of the new state.

    Returns (code, j): code 0 done, Xn (K, n + 10) holding the next step's X (the new states and forces in [:, :n + 5]),
    `phase` and `z` the new phases and phasors (in waves), out the new state [_X], the blended (q, qd) [_S], the pose
    [_POSE], the wave elevation [_ETA], the step's course [_CRS] (U, beta0_deg, b, psi, k, f, the clamp flags, vn, ve)
    and the new state's drift angle beta0 [rad] [_BETA]; nothing but out[_CRS] is changed (X's force columns and Xn are
    scratch) when code is 1: the first model j whose V0 has moved by more than v0_tolerance from v0_discretised[j] (to
    re-discretise first), 2: a wave component has left its chi cell (to gather again), 3: x is not finite or not ahead
    (u > 0, n > 0). Xn, `phase` and `z` are buffers of their own (not X, phase0, z0)."""
    for i in range(10):
        if not math.isfinite(x[i]):
            return 3, -1
    if not (x[0] > 0.0 and x[9] > 0.0):
        return 3, -1
    U, beta0_deg, b, psi, k, f, speed_clamped, drift_clamped = _course(x[0], drift_angle_of(x[0], x[1], x[2], 0.0),
                                                                       x[5], speeds, lim_deg)
    V0 = -U * (b * (math.pi / 180.0))                          # Drift(b).lateral_velocity(U)
    vn, ve = course_velocity(U, V0, psi)
    out[33], out[34], out[35], out[36], out[37], out[38] = U, beta0_deg, b, psi, k, f
    out[39], out[40], out[41], out[42] = 1.0 if speed_clamped else 0.0, 1.0 if drift_clamped else 0.0, vn, ve
    for j in range(v0_discretised.shape[0]):
        if abs(V0 - v0_discretised[j]) > v0_tolerance:
            return 1, j
    K, n = W.shape[0], W.shape[1]
    eta = 0.0
    if phase0.shape[0] > 0:
        F = np.empty(5 * K + 1)
        if not _rotated_wave_forces(phase0, z0, omega, k_cos, k_sin, rot, vn, ve, h, amp, slope, offset, psi, U,
                                    V0 / g, RT, coef, phase, z, F):
            return 2, -1
        eta = F[5 * K]
        for m in range(K):
            X[m, n + 5:] = F[5 * m:5 * m + 5]
    else:
        X[:, n + 5:] = 0.0
    y = son_nomoto_rk4((x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], x[8], x[9]), c0, c1, h, kman)
    S = Xn[:, :n + 5]                    # the next step's X: the new states and forces in [:, :n + 5]
    _linear_step(W, X, S)
    for i in range(10):
        out[i] = y[i]
        out[10 + i] = S[0, i] if K == 1 else (1.0 - f) * S[k, i] + f * S[k + 1, i]
    p = _pose(out[0:10], out[10:20])
    for i in range(12):
        out[20 + i] = p[i]
    out[32] = eta
    out[43] = drift_angle_of(y[0], y[1], y[2], 0.0)
    return 0, -1


@dataclass(frozen=True)
class SteeredOutputs:
    """Outputs of the steered ship (NED earth frame, FRD body axes, SI units, angles in rad): the pose and body
    velocities (low-frequency + wave-frequency), the wave elevation at the origin, and the manoeuvring quantities."""

    t: float
    north: float
    east: float
    down: float
    roll: float
    pitch: float
    yaw: float
    u: float
    v: float
    w: float
    p: float
    q: float
    r: float
    wave_elevation: float
    rudder_angle: float        # delta [rad], + turns to starboard
    shaft_rpm: float           # n [rpm]
    speed: float               # U = u [m/s] of the manoeuvring model
    drift_angle: float         # beta0 [rad], the paper's sign (V0 = -U beta0; < 0 drifting to starboard)
    motions: np.ndarray        # wave-frequency (sway, heave, roll, pitch, yaw)
    manoeuvring_state: np.ndarray  # (u, v, r, x_north, y_east, psi, p, phi, delta, n)


def _warm_up(kernel_constants):
    """Call the steered step's kernels once on tiny inputs of the types a run uses (calm water; waves with
    writable and read-only amplitudes), so that their compilation (or loading from numba's cache) happens at
    set-up and not in the first steps of a real-time run."""
    if not COMPILED:
        return
    x = np.array([7.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 60.0])
    speeds, v0, out = np.array([6.0, 8.0]), np.zeros(2), np.empty(44)
    W, X, Xn = np.zeros((2, 12, 22)), np.zeros((2, 22)), np.zeros((2, 22))
    _steered_step(x, 0.0, 60.0, kernel_constants, 0.05, speeds, 10.0, v0, 0.05, 9.81, W, X, *_CALM, out, Xn,
                  np.empty(0), np.empty((2, 0)))
    one, fixed = np.zeros(1), np.zeros(1)
    fixed.flags.writeable = False     # a sea state's arrays (omega; the amplitudes without a ramp) are read-only
    for amp in (one, fixed):
        _steered_step(x, 0.0, 60.0, kernel_constants, 0.05, speeds, 10.0, v0, 0.05, 9.81, W, X, one,
                      np.ones((2, 1)), fixed, one, one, np.ones((2, 1)), amp, one, np.full(1, 0.5),
                      np.zeros((10, 8)), np.empty(8), out, Xn, np.empty(1), np.empty((2, 1)))
    _course(7.0, 0.01, 0.0, speeds, 10.0)
    _speed_interval(speeds, 7.0)


class SteeredShipSimulation:
    """The steered ship (see the module docstring). Inputs: rudder command [rad], shaft-speed command [rpm], waves.
    `hold_mean_course(state)` freezes the manoeuvring model at a given state (a steady drift at a fixed heading):
    for verification against the frequency domain."""

    def __init__(self, tables, memories, coefficients: ManoeuvringCoefficients, dt: float = 0.05,
                 heading_deg: float = 0.0, rpm: float | None = None, north: float = 0.0, east: float = 0.0,
                 on_warning=None):
        self.dt = check_finite("dt", dt)
        if not 0 < self.dt <= 1.0:
            raise InputError(f"time step dt = {self.dt} s must lie in (0, 1] s")
        self.tables = tables
        self.speeds = np.asarray(tables.speed, float)
        if self.speeds.size > 1 and np.any(np.diff(self.speeds) <= 0):
            raise InputError("the table's speeds must increase with the Froude number index")
        if len(memories) != self.speeds.size:
            raise InputError(f"{len(memories)} memory fits for {self.speeds.size} table speeds")
        self.manoeuvring = ManoeuvringModel(coefficients)
        self.manoeuvring.check_dt(self.dt)
        heading = check_angle("heading_deg", heading_deg)
        if rpm is None:  # the shaft speed whose straight run has the table's (middle) speed
            rpm = self._rpm_for_speed(float(self.speeds[self.speeds.size // 2]))
        rpm = check_finite("rpm", rpm)
        self._initial = dict(heading_deg=heading, rpm=rpm, north=check_finite("north", north),
                             east=check_finite("east", east))
        # one ShipSimulation per table speed: its model, sea-state handling and checks
        self._wave_models = [ShipSimulation(tables, m, dt=self.dt, fn_index=k, heading_deg=heading)
                             for k, m in enumerate(memories)]
        self._stack = ModelStack([s.model for s in self._wave_models])  # all speeds stepped as one
        self.manoeuvring.warm_up()   # the per-step kernels compiled (or loaded from numba's cache) now
        self._stack.warm_up()
        _warm_up(self.manoeuvring.kernel_constants)
        self._max_drift_deg = self._wave_models[0].max_drift_deg
        self.on_warning = on_warning
        self.warnings: list[str] = []
        self._excursion = {"speed": False, "drift": False}
        self.course_log = None  # a list to record the mean course given to the seakeeping models (tests)
        self._course_cache = self._last_drift = None
        self._kman = self.manoeuvring.kernel_constants
        self._speed_values = _values(self.speeds)
        self._fade_free = None      # no cross-fade of the sea state running (None: to be found out)
        self._fuse = COMPILED       # whole steps by _steered_step (False: the parts one by one, as interpreted)
        self._out = np.empty(44)
        self.reset()

    @classmethod
    def from_file(cls, path: str, coefficients=None, loading: str | None = None, r2_target=0.99999,
                  fit_workers: int | None = None, **kwargs) -> "SteeredShipSimulation":
        """From a table file (one memory fit per table speed, cached per file content) and a manoeuvring
        coefficient set: by default the one the table's ship file names ([manoeuvring]; without one the built-in
        container_son_nomoto with the ship's loading). coefficients: a built-in name, a TOML path or a
        ManoeuvringCoefficients; loading: "ship" (mass, GM, kxx, kzz of the table's ship, the hydrodynamic
        derivatives as given) or "source" (the set's own loading); fit_workers: threads for the speeds' memory
        fits (hydro.timedomain.simulation.load_model_data_all; default the cores, 1: one after the other)."""
        data = load_model_data_all(path, r2_target=r2_target, workers=fit_workers)  # fits in parallel threads
        meta = data[0].tables.metadata["ship"]
        named = meta.get("manoeuvring") or {}
        coefficients = coefficients if coefficients is not None else named.get("coefficients", "container_son_nomoto")
        loading = loading if loading is not None else named.get("loading", "ship")
        coeffs = coefficients if isinstance(coefficients, ManoeuvringCoefficients) else load_coefficients(coefficients)
        if loading == "ship":
            coeffs = loading_from_ship(coeffs, _TableShip(meta))
        elif loading != "source":
            raise InputError(f"loading must be 'ship' or 'source', got {loading!r}")
        return cls(data[0].tables, [d.memory for d in data], coeffs, **kwargs)

    def _rpm_for_speed(self, U: float) -> float:
        """The shaft speed [rpm] of a straight run at speed U (bisection on straight_run_speed)."""
        m = self.manoeuvring
        lo, hi = 1.0, float(m.actuators.shaft_max_rpm)
        if U >= m.straight_run_speed(hi):
            return hi
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if m.straight_run_speed(mid) < U:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)

    # ------------------------------------------------------------------ state
    def reset(self):
        """Back to the initial straight run (the constructor's heading, shaft speed and position), calm water."""
        init = self._initial
        x = self.manoeuvring.straight_run_state(init["rpm"], math.radians(init["heading_deg"]))
        x[3], x[4] = init["north"], init["east"]
        self.state = x
        self._cmd = (0.0, float(init["rpm"]))
        self._held = None
        self.t = 0.0
        for s in self.wave_models:
            s.reset()
        self._fade_free = None
        self._apply_course()

    @property
    def wave_models(self) -> list[ShipSimulation]:
        """The seakeeping model of every table speed (hydro.timedomain.simulation.ShipSimulation), up to date when
        taken (the state of the steps taken together is written to them first: ModelStack.sync); after further
        steps, take them again (between its own steps the stack, not the models, holds their state)."""
        self._stack.sync()
        self._fade_free = None        # whoever takes them may change their sea state
        return self._wave_models

    @property
    def command(self) -> np.ndarray:
        """The commands in force: (rudder [rad], shaft speed [rpm]), as checked by set_rudder and set_rpm."""
        return np.array(self._cmd)

    @property
    def weights(self) -> np.ndarray:
        """The speed-interpolation weights of the table speeds for the present step's course (speed_weights)."""
        k, f = self._interval
        return _weights(self.speeds.size, k, f)

    @property
    def max_drift_deg(self) -> float:
        return self._max_drift_deg

    def check_drift(self, beta0_deg: float) -> float:
        """The table's drift-range rule (ShipSimulation.check_drift): InputError beyond it; no change."""
        return self._wave_models[0].check_drift(beta0_deg)

    # ------------------------------------------------------------------ inputs
    def set_rudder(self, rudder_command_rad: float):
        """Rudder command [rad] (+ to starboard); saturated at the rudder limit by the steering gear model."""
        c = self.manoeuvring.check_command([check_finite("rudder command", rudder_command_rad), self._cmd[1]])
        self._cmd = (float(c[0]), float(c[1]))

    def set_rpm(self, rpm_command: float):
        """Shaft-speed command [rpm] (>= 0); saturated at the shaft-speed limit by the engine model."""
        c = self.manoeuvring.check_command([self._cmd[0], check_finite("shaft-speed command", rpm_command)])
        self._cmd = (float(c[0]), float(c[1]))

    def set_waves(self, spec, ramp_s: float = 30.0):
        """The sea state (hydro.timedomain.simulation.RegularWaveSpec / IrregularSeaSpec / None), as
        ShipSimulation.set_waves, for every speed's seakeeping model."""
        self.wave_models[0].check_waves(spec)
        self._fade_free = None
        for s in self.wave_models:
            s.set_waves(spec, ramp_s=ramp_s)

    def hold_mean_course(self, state=None):
        """Freeze the manoeuvring model at `state` (10 values, see hydro.manoeuvring.STATE_NAMES; default the
        present one): u, v, r, p, phi, delta, n stay, the position moves with the held velocity, the heading with
        the held r. None releases it (call release_mean_course)."""
        x = self.manoeuvring.check_state(self.state if state is None else state).astype(float)
        sk = seakeeping_inputs(x)
        check_angle("heading psi of the state", sk.heading_deg)   # the seakeeping models' check, before any change
        self._held = x.copy()
        self.state = x.copy()
        self._apply_course()

    def release_mean_course(self):
        self._held = None

    # ------------------------------------------------------------------ stepping
    def _warn(self, key: str, active: bool, message):
        """Report `message()` once per excursion (message: a callable, formatted only when it is reported)."""
        if active and not self._excursion[key]:
            message = message()
            self.warnings.append(message)
            if self.on_warning is not None:
                self.on_warning(message)
        self._excursion[key] = active

    def _course_warnings(self, U: float, beta0_deg: float, speed_clamped, drift_clamped):
        """The clamp warnings of a course (once per excursion)."""
        if speed_clamped != self._excursion["speed"]:
            self._warn("speed", bool(speed_clamped),
                       lambda: f"t = {self.t:.2f} s: speed {U:.3f} m/s outside the table's speeds "
                               f"{self.speeds[0]:.3f}-{self.speeds[-1]:.3f} m/s: the wave-frequency coefficients "
                               "are those of the nearest table speed")
        if drift_clamped != self._excursion["drift"]:
            lim = self._max_drift_deg
            self._warn("drift", bool(drift_clamped),
                       lambda: f"t = {self.t:.2f} s: drift angle {beta0_deg:.2f} deg beyond the table's +-{lim:g} "
                               f"deg: the wave-frequency model uses {math.copysign(lim, beta0_deg):g} deg")

    def _apply_course(self):
        """The mean course of the manoeuvring state (_course) to every seakeeping model (clamped for the
        coefficients)."""
        sk = self._course_inputs()                     # a state that has no course is refused here, naming it
        U, beta0_deg, b, psi, k, f, speed_clamped, drift_clamped = _course(sk.U, sk.beta0, sk.psi,
                                                                           self._speed_values, self._max_drift_deg)
        self._course_warnings(U, beta0_deg, speed_clamped, drift_clamped)
        if not U > 0:
            raise InputError(f"t = {self.t:.2f} s: speed {U!r} m/s: the seakeeping model needs a forward speed > 0")
        # b lies in the table's drift range (-lim .. lim) by the clamp: Drift(b) is the table's checked drift; a held
        # course is discretised at its own V0 (it does not move on: no tolerance, no lead)
        tol = 0.0 if self._held is not None else V0_TOLERANCE
        self._stack.set_course(float(psi), self._drift(b), float(U), v0_tolerance=tol)
        self._interval = (k, f)
        if self.course_log is not None:
            self.course_log.append((self.t, float(U), float(b), math.degrees(psi)))

    def _drift(self, b: float) -> Drift:
        """Drift(b), the last one again for the same b."""
        d = self._last_drift
        if d is None or d.beta0_deg != b:
            d = self._last_drift = Drift(float(b))
        return d

    def _course_inputs(self):
        """seakeeping_inputs of the present manoeuvring state (kept for the state object it was computed for: the
        outputs after a step and the course of the next step read the same)."""
        cache = self._course_cache
        if cache is None or cache[0] is not self.state:
            cache = self._course_cache = (self.state, seakeeping_inputs(self.state))
        return cache[1]

    def _step_manoeuvring(self, h: float):
        if self._held is None:
            self.state = self.manoeuvring.step(self.state, self.command, h)
            return
        x = self._held
        u, v, r = x[0], x[1], x[2]
        psi = self.state[5]
        self.state = x.copy()
        self.state[3] += h * (u * math.cos(psi) - v * math.sin(psi))
        self.state[4] += h * (u * math.sin(psi) + v * math.cos(psi))
        self.state[5] = psi + h * r
        self._held = self.state.copy()

    def _run_manoeuvring(self, states: np.ndarray):
        """len(states) steps of dt of the manoeuvring model (commands held), each step's state into `states`."""
        if self._held is None:
            self.state = self.manoeuvring.steps(self.state, self.command, self.dt, states)
            return
        for k in range(len(states)):   # the held course
            self._step_manoeuvring(self.dt)
            states[k] = self.state

    def advance_to(self, t_end: float) -> SteeredOutputs:
        """Advance to t_end (>= t) in steps of dt (a shorter last step if needed)."""
        if type(t_end) is not float or not math.isfinite(t_end):      # (a finite float needs no conversion)
            t_end = check_finite("time", t_end)
        if t_end < self.t - 1e-9:
            raise InputError(f"target time {t_end} lies before the model time {self.t}")
        if t_end - self.t > self.dt:                                   # (one step is always within the budget)
            check_advance_steps(self.t, t_end, self.dt)
        outputs = None
        while t_end - self.t > 1e-9:
            h = min(self.dt, t_end - self.t)
            t_next = self.t + h if t_end - (self.t + h) > 1e-9 else t_end
            if abs(h - self.dt) <= 1e-9:
                outputs = self._fused_step(t_next)
                if outputs is not None:
                    continue
            self._apply_course()
            self._step_manoeuvring(h)
            if abs(h - self.dt) <= 1e-9:
                h = self.dt
            self._step_seakeeping(t_next, h)
            outputs = None
        return self.outputs() if outputs is None else outputs

    def _fused_step(self, t_next: float) -> SteeredOutputs | None:
        """A whole step of dt to t_next in one kernel call (_steered_step), the same as _apply_course,
        _step_manoeuvring and _step_seakeeping one after the other; returns the outputs after it, or None (nothing
        done) when the step must take the parts one by one (a held course, a cross-fade, models out of step, a state
        the parts refuse with an error)."""
        if not self._fuse or self._held is not None:
            return None
        if self._fade_free is None:         # unknown since the sea state changed or the models stepped by themselves
            self._fade_free = self._no_fade()
        if not self._fade_free:
            return None
        st = self._stack
        inputs = st.kernel_inputs(t_next)
        if inputs is None:
            return None
        W, X, v0, g, wave, Xn, phase, z = inputs
        out = self._out
        tol = V0_TOLERANCE
        cmd = self._cmd
        for _ in range(3):
            code, j = _steered_step(self.state, cmd[0], cmd[1], self._kman, self.dt, self.speeds,
                                    self._max_drift_deg, v0, tol, g, W, X, *wave, out, Xn, phase, z)
            if code == 0:
                break
            if code == 3:
                return None
            U, b, psi = float(out[33]), float(out[35]), float(out[36])
            if code == 1:                                 # re-discretise model j (one per step: ModelStack.set_course)
                st.rediscretise(j, psi, self._drift(b), U, V0_TOLERANCE)
                W, v0 = st._W, st._v0
                tol = math.inf
            else:                                         # a wave component has left its chi cell
                wave = st.gather_cells(psi, t_next, wave[0], wave[1])
        else:                                             # pragma: no cover
            raise RuntimeError("the steered step could not be taken")
        values = out.tolist()
        U, beta0_deg, b, psi, k, f, speed_clamped, drift_clamped, vn, ve = values[_CRS]
        self._course_warnings(U, beta0_deg, speed_clamped, drift_clamped)
        if self.course_log is not None:
            self.course_log.append((self.t, U, b, math.degrees(psi)))
        eta = values[_ETA]
        st.keep_step(Xn, t_next, psi, b, U, vn * self.dt, ve * self.dt, phase, z, eta)
        self._interval = (int(k), f)
        self.state = out[_X].copy()
        self.t = t_next
        o = object.__new__(SteeredOutputs)       # a frozen dataclass made without its per-field __setattr__ calls
        o.__dict__.update(zip(_POSE_NAMES, values[_POSE]), t=t_next, wave_elevation=eta, rudder_angle=values[8],
                          shaft_rpm=values[9], speed=values[0], drift_angle=values[_BETA], motions=out[10:15].copy(),
                          manoeuvring_state=out[_X].copy())
        return o

    def _no_fade(self) -> bool:
        for s in self._wave_models:
            if s.fading:
                return False
        return True

    def _step_seakeeping(self, t_next: float, h: float):
        """Every table speed's seakeeping model one step of h to t_next: together (ModelStack.step), or each by
        itself while a cross-fade of the sea state runs."""
        if not (self._no_fade() and self._stack.step(t_next, h)):
            self._fade_free = None
            for s in self.wave_models:
                s.advance_to(t_next, outputs=False)
        self.t = t_next

    def run(self, duration: float, block_s: float = 1.0) -> dict:
        """Advance `duration` s in whole steps of dt, recording every step: the mean course is handed to the
        seakeeping models once per block of block_s seconds (held over the block) while the manoeuvring model and
        the seakeeping models step every dt with the commands held: the manoeuvring model's steps of a block in one
        kernel call (ManoeuvringModel.steps), all table speeds' steps of a block together (ModelStack.run: the exciting
        forces of the block from one product). The same as advance_to step by step when block_s = dt; with longer
        blocks the course the waves see lags by up to a block (a heading change of r block_s: 0.5 deg in a 10-deg
        turn of the S-175 at 1 s).
        Returns arrays per step: t, manoeuvring_state (n, 10), motions (n, 5) and velocities (n, 5) of the
        wave-frequency motion, and wave_elevation (n,)."""
        duration = check_finite("duration", duration)
        block_s = check_finite("block_s", block_s)
        if duration <= 0 or block_s <= 0:
            raise InputError(f"duration {duration} s and block_s {block_s} s must be > 0")
        check_advance_steps(0.0, duration, self.dt, name="duration")
        n = int(round(duration / self.dt))
        per_block = max(1, int(round(block_s / self.dt)))
        out = {"t": np.empty(n), "manoeuvring_state": np.empty((n, 10)), "motions": np.empty((n, 5)),
               "velocities": np.empty((n, 5)), "wave_elevation": np.empty(n)}
        wf = np.empty((n, 10))
        dt = self.dt
        done = 0
        while done < n:
            m = min(per_block, n - done)
            self._apply_course()
            rows = slice(done, done + m)
            self._run_manoeuvring(out["manoeuvring_state"][rows])
            res = self._stack.run(m) if self._no_fade() else None
            if res is None:            # a cross-fade running (or models out of step): each step by itself
                for k in range(done, done + m):
                    self._step_seakeeping(self.t + dt, dt)
                    out["t"][k] = self.t
                    wf[k] = self._stack.blend(self.weights)
                    out["wave_elevation"][k] = self._stack.wave_elevation()
            else:
                t, qs, eta = res
                self.t = float(t[-1])
                out["t"][rows] = t
                wf[rows] = np.einsum("k,jkc->jc", self.weights, qs)
                out["wave_elevation"][rows] = eta
            done += m
        out["motions"][:] = wf[:, 0:5]
        out["velocities"][:] = wf[:, 5:10]
        return out

    # ------------------------------------------------------------------ outputs
    def wave_frequency(self):
        """Speed-interpolated wave-frequency (sway, heave, roll, pitch, yaw) and their rates, and the wave
        elevation at the origin."""
        s = self._stack.blend(self.weights)
        return s[0:5], s[5:10], self._stack.wave_elevation()

    def outputs(self) -> SteeredOutputs:
        x = self.state
        s = self._stack.blend(self.weights)       # wave-frequency (q, qd)
        eta = self._stack.wave_elevation()
        sk = self._course_inputs()
        xs = x.tolist()
        north, east, down, roll, pitch, yaw, u, v, w, p, q, r = _pose_of_values(xs, s.tolist())
        return SteeredOutputs(
            t=self.t, north=north, east=east, down=down, roll=roll, pitch=pitch, yaw=yaw, u=u, v=v, w=w, p=p, q=q, r=r,
            wave_elevation=float(eta), rudder_angle=xs[8], shaft_rpm=xs[9], speed=sk.U, drift_angle=sk.beta0,
            motions=s[0:5], manoeuvring_state=x.copy())

    def imu(self, outputs: SteeredOutputs | None = None):
        """The inertial sensor's outputs now (hydro.timedomain.simulation.ImuOutputs; REP 103 frames): orientation
        and angular velocity of the published pose, and the specific force f = R^T (a - g) in FLU of the reference
        point's acceleration a (NED): the manoeuvring origin's, d/dt R(psi) (u, v) with the model's own u_dot, v_dot
        and psi_dot = r cos(phi), plus the wave-frequency sway and heave in the turning course frame,
        R(psi) (-2 psi_dot eta2_dot, eta2_ddot - psi_dot^2 eta2) + (0, 0, eta3_ddot) (docs/theory/imu.md)."""
        from hydro.timedomain.simulation import ImuOutputs

        o = self.outputs() if outputs is None else outputs
        x = self.state
        d = self.manoeuvring.derivatives(x, self._cmd)
        u, v, psi = x[0], x[1], x[5]
        psi_dot = d[5]
        c, s_ = math.cos(psi), math.sin(psi)
        a_n = d[0] * c - d[1] * s_ - psi_dot * (u * s_ + v * c)
        a_e = d[0] * s_ + d[1] * c + psi_dot * (u * c - v * s_)
        q, qd, _ = self.wave_frequency()
        qdd = self.weights @ self._stack.accelerations()     # (the stack's kept state: no sync)
        ax, ay = -2.0 * psi_dot * qd[0], qdd[0] - psi_dot**2 * q[0]
        a_ned = (a_n + c * ax - s_ * ay, a_e + s_ * ax + c * ay, qdd[1])
        f = specific_force_flu(o.roll, o.pitch, o.yaw, a_ned, self._wave_models[0].model.g)
        e = ned_to_enu(o.north, o.east, o.down, o.roll, o.pitch, o.yaw, o.u, o.v, o.w, o.p, o.q, o.r)
        return ImuOutputs(orientation=e.orientation, angular_velocity=e.angular_velocity,
                          linear_acceleration=(float(f[0]), float(f[1]), float(f[2])))

    def enu(self) -> EnuPose:
        o = self.outputs()
        return ned_to_enu(o.north, o.east, o.down, o.roll, o.pitch, o.yaw, o.u, o.v, o.w, o.p, o.q, o.r)


class _TableShip:
    """The loading of a table's ship (its metadata) in the shape loading_from_ship reads."""

    def __init__(self, meta: dict):
        self.name = meta.get("name", "?")
        self.mass, self.gm, self.kxx, self.kzz = (float(meta[k]) for k in ("mass", "gm", "kxx_used", "kzz"))
        self.hull = type("Hull", (), {"draft": float(meta["draft"])})()


# ------------------------------------------------------------------------------------------------------ manoeuvres
#: the wave-frequency columns a steered manoeuvre adds to the manoeuvring model's (hydro.manoeuvring COLUMNS)
WAVE_COLUMNS = ("north_m", "east_m", "heave_m", "roll_rad", "pitch_rad", "yaw_rad", "wave_elevation_m")


def steered_manoeuvre(sim: SteeredShipSimulation, kind: str, rudder_deg: float, heading_change_deg: float = 10.0,
                      duration: float = 1200.0):
    """A turning circle (kind "turning_circle") or a zig-zag ("zigzag") of the steered ship from its present straight
    run, in whatever sea it is in. The zig-zag reverses the rudder command at the end of the step in which the
    measured heading (low-frequency + wave-frequency yaw) passes +-heading_change_deg. Returns the
    hydro.manoeuvring result (TurningCircleResult / ZigZagResult: the figures come from the low-frequency track) with
    the wave-frequency time histories in result.params["wave_rows"] (WAVE_COLUMNS)."""
    from hydro.manoeuvring.manoeuvres import TurningCircleResult, ZigZagResult, _check_run

    m = sim.manoeuvring
    rpm = float(sim.command[1])
    delta_c, _ = _check_run(m, rudder_deg, rpm, sim.dt, duration, 0.0)
    if kind not in ("turning_circle", "zigzag"):
        raise InputError(f"kind must be 'turning_circle' or 'zigzag', got {kind!r}")
    if kind == "zigzag" and not (math.isfinite(heading_change_deg) and 0.0 < heading_change_deg < 90.0):
        raise InputError(f"heading_change_deg = {heading_change_deg!r} must lie in (0, 90) deg")
    psi0 = float(sim.state[5])
    t0 = sim.t
    n = int(round(duration / sim.dt))
    t = np.empty(n + 1)
    states = np.empty((n + 1, 10))
    cmds = np.empty(n + 1)
    waves = np.empty((n + 1, len(WAVE_COLUMNS)))
    cmd = delta_c
    sim.set_rudder(cmd)
    switches = []
    psi_sw = math.radians(heading_change_deg)

    def record(k, o):
        t[k], states[k], cmds[k] = o.t - t0, o.manoeuvring_state, cmd
        waves[k] = (o.north, o.east, o.down, o.roll, o.pitch, o.yaw, o.wave_elevation)

    record(0, sim.outputs())
    for k in range(1, n + 1):
        o = sim.advance_to(t0 + k * sim.dt)
        record(k, o)
        if kind == "zigzag" and math.copysign(1.0, cmd) * (o.yaw - psi0) >= psi_sw:
            cmd = -cmd
            sim.set_rudder(cmd)
            switches.append(o.t - t0)
    common = dict(t=t, states=states, rudder_command=cmds, rudder_deg=float(rudder_deg), rpm=rpm, dt=sim.dt,
                  heading0=psi0, coefficients_name=m.coeffs.name)
    if kind == "turning_circle":
        res = TurningCircleResult(kind=kind, **common)
    else:
        res = ZigZagResult(kind=kind, params={"heading_change_deg": float(heading_change_deg)},
                           switch_times=switches, **common)
    res.params["wave_rows"] = waves
    return res
