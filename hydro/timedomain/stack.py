"""Several time-domain models on one mean course, stepped as one (the seakeeping models of the table speeds of a
steered ship, hydro.coupled).

The models (hydro.timedomain.model.ShipMotionModel, one per table speed) share the ship, the time step, the mean
course (heading psi, drift beta0, speed U) and the sea state; they differ in the tables' coefficients of their speed:
the exciting forces F1, F_tau and the discrete system (Phi, G0, G1) with its memory states. One step of dt of all K
models is the step of each model (ShipMotionModel._advance, first-order hold), computed together:

- the kinematics once: the course velocity (vn, ve), the phases theta_k += dt (omega_k + vn nu_k cos mu_k +
  ve nu_k sin mu_k) and the phasors b_k = a_k g_k e^{i theta_k} (a_k amplitude, g_k the constant gain of a finished
  ramp), and tau_k = V0 omega_e0,k / g of every wave component k;
- the exciting force of every model from one real matrix product. The relative directions chi_k = psi - mu_k fall
  in cells of the table's chi grid, where each model's F1 and F_tau are linear in |chi| (the interpolation of
  model._Excitation, mirrored for chi < 0): F = LO + w D with LO the cell's lower node, D the difference to its upper
  node and w the position in the cell. So

      F(model) = Re[ b @ LO1 + (b w) @ D1 + (b tau) @ LOt + (b tau w) @ Dt ],

  with LO, D (n_components, 5 K) gathered once per set of cells (again only when a component changes cell);
- the linear step of every model from one batched product with [Phi | G0 | G1] (K, n, n + 10), the models' state
  vectors padded to the largest memory order n with zeros (padded states stay zero).

The result equals each model's own step to rounding (tests/test_coupled.py). Each step writes back every model's
state, previous force, phases, time and position, so the models can go on by themselves at any time (ramps and
cross-fades of the sea state, block runs): `step` (of dt, or of any length h: the models' step_matrices(h)) returns
False, doing nothing, when the models are not in step (different times, or a sea state on some only); `run(m)`
takes m steps of dt with the course held, the forces of the block from one matrix product. A ramp of the sea state
is stepped together (the gains of model 0 at the new time); the caller keeps cross-fades, whose end replaces the
components, to the models themselves (hydro.coupled).

A caller with its own compiled step (hydro.coupled._steered_step: the manoeuvring step and this one in one call)
takes the stacked arrays from `kernel_inputs`, hands each step back with `keep_step` and re-discretises through
`rediscretise`; the stack then keeps the models' states, phases, time, position and course itself and writes them
to the models at `sync()`, which every other method calls first (so do the callers before they touch a model).
"""

from __future__ import annotations

import math

import numpy as np

from hydro.compiled import COMPILED, kernel
from hydro.drift import Drift
from hydro.timedomain.model import _MIRROR10, ShipMotionModel

__all__ = ["ModelStack"]

#: kernel_inputs' wave in calm water: (phases, phasors, omega, nu cos mu, nu sin mu, rotations, amplitudes, cell slope,
#: cell offset, RT, coefficient buffer), all empty
_CALM = (np.empty(0), np.empty((2, 0)), np.empty(0), np.empty(0), np.empty(0), np.empty((2, 0)), np.empty(0),
         np.empty(0), np.empty(0), np.empty((0, 0)), np.empty(0))


@kernel
def _linear_step(W, X, S):
    """The first-order-hold step of every model k: S[k, :n] = W[k] @ X[k] = [Phi | G0 | G1] [s; F_prev; F] and
    S[k, n:] = F (the next step's F_prev); W (K, n, n + 10), X (K, n + 10), S (K, n + 5)."""
    n = W.shape[1]
    for k in range(W.shape[0]):
        S[k, :n] = np.dot(W[k], X[k])
        S[k, n:] = X[k, n + 5:]


@kernel
def _linear_run(W, X, F, Q):
    """m steps of _linear_step with the forces F (m, K, 5) of the steps' ends; X (K, n + 10) holds the start
    [s; F_prev; -]; Q (m, K, 10) receives (q, qd) of every model after every step. Returns the final S (K, n + 5)."""
    K, n = W.shape[0], W.shape[1]
    S = np.empty((K, n + 5))
    for j in range(F.shape[0]):
        for k in range(K):
            X[k, n + 5:] = F[j, k]
            S[k, :n] = np.dot(W[k], X[k])
            S[k, n:] = F[j, k]
            Q[j, k] = S[k, :10]
        X[:, :n + 5] = S
    return S


@kernel(inline=True)
def _force_sum(br, bi, w, tau, RT, coef, F):
    """F[:-1] = RT [Re, Im of b, b w, b tau, b tau w] (the coefficient vector, 8 n, built in `coef`) and F[-1] =
    sum Re b (the wave elevation at the ship's origin), for the phasors b = br + i bi of the n components."""
    n = br.size
    coef[0:n] = br
    coef[n:2 * n] = bi
    coef[2 * n:3 * n] = br * w
    coef[3 * n:4 * n] = bi * w
    coef[4 * n:5 * n] = br * tau
    coef[5 * n:6 * n] = bi * tau
    coef[6 * n:7 * n] = br * tau * w
    coef[7 * n:8 * n] = bi * tau * w
    F[:-1] = np.dot(RT, coef)
    F[-1] = np.sum(br)


@kernel
def _wave_forces(phase0, omega, k_cos, k_sin, vn, ve, h, amp, slope, offset, psi, U, V0_over_g, RT, coef, phase, F):
    """The phases after a step of h into `phase` and the exciting forces Re sum_k b_k (F1 + tau_k F_tau)(chi_k) of
    every model (ModelStack._forces) into F[:-1]: theta_k += h (omega_k + vn nu_k cos mu_k + ve nu_k sin mu_k),
    b_k = amp_k e^{i theta_k}, w_k = slope_k psi + offset_k the position in the component's chi cell,
    tau_k = (V0/g) omega_e0,k with omega_e0,k = omega_k + U (cos psi nu_k cos mu_k + sin psi nu_k sin mu_k); the
    coefficient vector [Re, Im of b, b w, b tau, b tau w] (8 n) in `coef` times the real matrix RT (5 K, 8 n)
    (_force_sum). The wave elevation at the ship's origin, sum_k Re b_k, into F's last element. Returns False,
    writing nothing, when a component has left its cell (0 <= w <= 1). `phase` must not be phase0."""
    w = slope * psi + offset
    if not (w.min() >= 0.0 and w.max() <= 1.0):
        return False
    phase[:] = phase0 + h * (omega + vn * k_cos + ve * k_sin)
    tau = V0_over_g * (omega + U * (math.cos(psi) * k_cos + math.sin(psi) * k_sin))
    _force_sum(amp * np.cos(phase), amp * np.sin(phase), w, tau, RT, coef, F)
    return True


#: |eps| up to which _rotated_wave_forces turns a phasor by e^{i eps} from its series (the terms to eps^13 / 13!: the
#: first one left out, eps^14 / 14!, is below 5e-20 there)
SERIES_ROTATION_MAX = 0.25


@kernel
def _rotated_wave_forces(phase0, z0, omega, k_cos, k_sin, rot, vn, ve, h, amp, slope, offset, psi, U, V0_over_g, RT,
                         coef, phase, z, F):
    """_wave_forces with the components' unit phasors z = e^{i theta} (2, n) (real, imaginary rows) carried along
    instead of evaluated: z = z0 rot e^{i eps_k}, rot = e^{i h omega_k} (2, n) of the sea state and eps_k = h (vn nu_k
    cos mu_k + ve nu_k sin mu_k) the course's part of the phase step, e^{i eps} from its Taylor series while
    |eps| <= SERIES_ROTATION_MAX (else cos and sin). The phases are advanced as in _wave_forces (into `phase`), the
    phasors into z; the same F. Returns False, writing nothing, when a component has left its cell. A phasor
    carried over m steps differs from e^{i theta} by ~m x 1e-16."""
    n = phase0.shape[0]
    w = np.empty(n)
    for k in range(n):
        w[k] = slope[k] * psi + offset[k]
        if not (w[k] >= 0.0 and w[k] <= 1.0):
            return False
    cp, sp = math.cos(psi), math.sin(psi)
    br = np.empty(n)
    bi = np.empty(n)
    tau = np.empty(n)
    for k in range(n):
        eps = h * (vn * k_cos[k] + ve * k_sin[k])
        phase[k] = phase0[k] + h * (omega[k] + vn * k_cos[k] + ve * k_sin[k])
        if abs(eps) <= SERIES_ROTATION_MAX:
            e2 = eps * eps
            c = 1.0 + e2 * (-1.0 / 2 + e2 * (1.0 / 24 + e2 * (-1.0 / 720 + e2 * (1.0 / 40320 + e2 * (
                -1.0 / 3628800 + e2 * (1.0 / 479001600))))))
            s = eps * (1.0 + e2 * (-1.0 / 6 + e2 * (1.0 / 120 + e2 * (-1.0 / 5040 + e2 * (1.0 / 362880 + e2 * (
                -1.0 / 39916800 + e2 * (1.0 / 6227020800)))))))
        else:
            c, s = math.cos(eps), math.sin(eps)
        ar = rot[0, k] * c - rot[1, k] * s          # rot e^{i eps}
        ai = rot[0, k] * s + rot[1, k] * c
        zr = z0[0, k] * ar - z0[1, k] * ai
        zi = z0[0, k] * ai + z0[1, k] * ar
        z[0, k], z[1, k] = zr, zi
        br[k], bi[k] = amp[k] * zr, amp[k] * zi
        tau[k] = V0_over_g * (omega[k] + U * (cp * k_cos[k] + sp * k_sin[k]))
    _force_sum(br, bi, w, tau, RT, coef, F)
    return True


class _Live:
    """The models' state while the stack keeps it (ModelStack.keep_step .. sync): X (K, n + 10), time, mean course
    (heading, beta0_deg, speed), the last step's position change d, the phases and the unit phasors e^{i theta} (None in
    calm water), the wave elevation, the common position (shared: all models at one position when it began) and the
    constant part of the wave inputs (sea)."""

    __slots__ = ("X", "t", "course", "d", "phase", "phasor", "elevation", "north", "east", "shared", "sea")

    def __init__(self, models):
        m0 = models[0]
        self.shared = all(m.north == m0.north and m.east == m0.east for m in models)
        self.north, self.east = m0.north, m0.east
        self.phase = None if m0._components is None else m0._phase
        self.phasor = None
        self.elevation = 0.0
        self.sea = None


class ModelStack:
    """K ShipMotionModels of one ship and time step (the same sea state set on each), stepped together (see the
    module docstring)."""

    def __init__(self, models: list[ShipMotionModel]):
        if not models:
            raise ValueError("a model stack needs at least one model")
        dt = models[0].dt
        if any(m.dt != dt for m in models):
            raise ValueError("the models of a stack must have the same time step")
        self.models = list(models)
        self.dt = dt
        self._system_key = self._cells = self._S = self._elevation = self._phase = None
        self._dt_phis = self._sea_refs = self._live = self._buffers = self._rotation = None

    @staticmethod
    def warm_up():
        """Call each kernel once on tiny inputs of the types a step uses, so that their compilation (or loading from
        numba's cache, ~0.1-0.3 s) happens at set-up and not in the first steps of a real-time run."""
        if not COMPILED:
            return
        W, X, S = np.zeros((1, 12, 22)), np.zeros((1, 22)), np.empty((1, 17))   # 10 + 2 states
        _linear_step(W, X, S)
        _linear_run(W, X, np.zeros((1, 1, 5)), np.empty((1, 1, 10)))
        one, fixed = np.zeros(1), np.zeros(1)
        fixed.flags.writeable = False     # a sea state's arrays (omega; the amplitudes without a ramp) are read-only
        for amp in (one, fixed):
            _wave_forces(one, fixed, one, one, 0.0, 0.0, 0.05, amp, one, np.full(1, 0.5), 0.0, 1.0, 0.0,
                         np.zeros((5, 8)), np.empty(8), np.empty(1), np.empty(6))
            _rotated_wave_forces(one, np.ones((2, 1)), fixed, one, one, np.ones((2, 1)), 0.0, 0.0, 0.05, amp, one,
                                 np.full(1, 0.5), 0.0, 1.0, 0.0, np.zeros((5, 8)), np.empty(8), np.empty(1),
                                 np.empty((2, 1)), np.empty(6))

    # ------------------------------------------------------------------ course
    def set_course(self, heading_rad: float, drift: Drift, speed: float, v0_tolerance: float = 0.0):
        """The same checked mean course for every model (ShipMotionModel.set_checked_course), re-discretising at most
        one model per call (the first whose V0 has moved by more than v0_tolerance; the others at the next calls):
        one matrix exponential per step instead of K at once, so a step's cost has no K-fold spike. A model's V0
        correction therefore lags by at most K - 1 steps beyond the tolerance."""
        self.sync()
        done = False
        for m in self.models:
            before = m.Phi
            m.set_checked_course(heading_rad, drift, speed, math.inf if done else v0_tolerance)
            done = done or m.Phi is not before

    # ------------------------------------------------------------------ cached matrices
    def _system(self, h: float):
        """[Phi | G0 | G1] of a step of h of every model (ShipMotionModel.step_matrices), padded to the largest
        order: (K, n, n + 10); rebuilt when a model was re-discretised or h changed."""
        phis = self._dt_phis
        if h == self.dt and phis is not None and all(m.Phi is P for m, P in zip(self.models, phis)):
            return self._W                     # the steps of dt of the same discretisations as before
        mats = [m.step_matrices(h) for m in self.models]
        key = tuple(id(M[0]) for M in mats)
        if self._system_key != key:
            n = max(M[0].shape[0] for M in mats)
            old = self._system_key
            if old is not None and n == self._n:       # the same order: only the changed models' blocks
                W, changed = self._W, [k for k, (a, b) in enumerate(zip(old, key)) if a != b]
            else:
                W, changed = np.zeros((len(self.models), n, n + 10)), range(len(self.models))
                self._X = np.zeros((len(self.models), n + 10))
                self._F0 = np.zeros((len(self.models), 5))
            for k in changed:
                Phi, G0, G1 = mats[k]
                nk = Phi.shape[0]
                W[k, :nk, :nk] = Phi
                W[k, :nk, n:n + 5] = G0
                W[k, :nk, n + 5:] = G1
            self._W, self._n = W, n
            self._system_key = key
            self._system_refs = mats  # keeps the ids in the key unique
        self._dt_phis = [m.Phi for m in self.models] if h == self.dt else None
        self._v0 = np.array([m._v0_discretised if m.current_correction else math.nan for m in self.models])
        return self._W

    def _sea(self):
        """The stacked exciting-force coefficients of the models' wave components, (n_chi, n_comp, K, 10) complex
        (F1 | F_tau of each model), or None in calm water; rebuilt when the sea state changed."""
        ms = self.models
        refs = self._sea_refs
        if refs is not None and all(m._components is c and getattr(m, "_exc", None) is e
                                    for m, (c, e) in zip(ms, refs)):
            return self._FF                    # the same sea state as before
        if any(m._components is None for m in ms):
            self._FF = None
        else:
            self._FF = np.stack([m._exc.FF for m in ms], axis=2)
            omega = ms[0]._components.omega
            self._rotation = np.array([np.cos(omega * self.dt), np.sin(omega * self.dt)])   # e^{i omega dt}
            self._exc = ms[0]._exc                  # its chi cells (the grid is the table's, the same for all)
            self._dg = np.diff(self._exc.chi_grid)
            self._k_cos, self._k_sin = ms[0]._k_cos, ms[0]._k_sin
        self._sea_refs = [(m._components, getattr(m, "_exc", None)) for m in ms]   # (held: a new sea is new objects)
        self._cells = None
        return self._FF

    # ------------------------------------------------------------------ stepping
    def steppable(self) -> bool:
        """True when the next step can be taken together: every model at the same time, all in calm water or
        all with wave components (the same sea state set on each: their gains, ramps included, are model 0's)."""
        self.sync()
        m0 = self.models[0]
        calm = m0._components is None
        return all(m.t == m0.t and (m._components is None) == calm for m in self.models)

    def step(self, t_new: float | None = None, h: float | None = None) -> bool:
        """One step of h (default dt) of every model, to t_new (default t + h); False (nothing done) when they must
        step by themselves (see steppable)."""
        if not self.steppable():
            return False
        ms = self.models
        m0 = ms[0]
        h = self.dt if h is None else h
        t_new = m0.t + h if t_new is None else t_new
        W = self._system(h)
        FF = self._sea()
        vn, ve = m0._course_velocity()
        K = len(ms)
        if FF is None:
            F = self._F0
            phase = None
        else:
            phase, F = self._forces(h, vn, ve, m0._amplitudes(t_new), m0)
            self._elevation = (t_new, F[-1])
            F = F[:-1].reshape(K, 5)
        X = self._load_states()
        X[:, self._n + 5:] = F
        S = np.empty((K, self._n + 5))
        _linear_step(W, X, S)
        self._store(S, t_new, vn * h, ve * h, phase)
        return True

    # ------------------------------------------------------------------ fused steps (hydro.coupled)
    def kernel_inputs(self, t_new: float):
        """What a caller's own kernel needs for a step of dt of every model to t_new (hydro.coupled._steered_step):
        (W, X, v0, g, wave, Xn, phase_out, phasor_out) with W = [Phi | G0 | G1] (_system), X (K, n + 10) the models'
        states and previous forces in [:, :n + 5] (_load_states), v0 the V0 of each model's discretisation (NaN: no
        lateral-current correction), g, wave = (phases, unit phasors e^{i theta} (2, n), omega, nu cos mu,
        nu sin mu, the rotations e^{i omega dt} (2, n), amplitudes at t_new, cell slope, cell offset, RT, buffer) of
        _rotated_wave_forces (empty arrays in calm water), and three buffers for the step's results, the new X,
        phases and phasors (none of them an input: the stack alternates between two of each); None when the models
        must step by themselves (steppable). The caller hands the step back with keep_step."""
        live = self._live
        if live is None:
            if not self.steppable():
                return None
            self._system(self.dt)
            FF = self._sea()
            X = self._load_states()
            phase = None if FF is None else self.models[0]._phase
            phasor = None if FF is None else np.array([np.cos(phase), np.sin(phase)])
        else:                             # the models untouched since the last fused step: its state goes on
            X, phase, phasor = live.X, live.phase, live.phasor
            sea = live.sea
            if sea is not None and (sea[0] is self._cells) and t_new >= sea[1]:   # constant gains: the same arrays
                return (self._W, X, self._v0, self.models[0].g, (phase, phasor) + sea[2]) + \
                    self._out_buffers(X, phase, phasor)
        m0 = self.models[0]
        wave = self._wave(t_new, phase, phasor, m0.heading)
        if live is not None and phase is not None:
            steady = -math.inf if m0._sea is None else m0._sea.steady_after
            live.sea = (self._cells, steady, wave[2:]) if t_new >= steady else None
        return (self._W, X, self._v0, m0.g, wave) + self._out_buffers(X, wave[0], wave[1])

    def _out_buffers(self, X: np.ndarray, phase: np.ndarray, phasor: np.ndarray):
        """(Xn, phase_out, phasor_out): buffers of the shapes of X, the phases and the phasors that are none of
        them (of two kept of each)."""
        b = self._buffers
        if b is None or b[0].shape != X.shape or b[2].shape != phase.shape:
            b = self._buffers = (np.empty_like(X), np.empty_like(X), np.empty(phase.shape), np.empty(phase.shape),
                                 np.empty(phasor.shape), np.empty(phasor.shape))
        return (b[1] if X is b[0] else b[0]), (b[3] if phase is b[2] else b[2]), (b[5] if phasor is b[4] else b[4])

    def _wave(self, t_new: float, phase, phasor, heading: float):
        """kernel_inputs' wave: _CALM when phase is None, else the components' arrays, their amplitudes at t_new
        and the chi cells (gathered at `heading` if there are none)."""
        if phase is None:
            return _CALM
        m0 = self.models[0]
        c = m0._components
        if self._cells is None:
            self._cells = self._gather_cells(heading, c)
        slope, offset, RT, coef = self._cells
        return (phase, phasor, c.omega, self._k_cos, self._k_sin, self._rotation, m0._amplitudes(t_new), slope,
                offset, RT, coef)

    def rediscretise(self, k: int, heading_rad: float, drift: Drift, speed: float, v0_tolerance: float = 0.0):
        """Model k's mean course set (ShipMotionModel.set_checked_course with v0_tolerance: re-discretised, as
        set_course would, when its V0 has left the band) during fused steps; the stacked matrices with it. The
        model's dynamic state is not touched (it may be kept by the stack)."""
        self.models[k].set_checked_course(heading_rad, drift, speed, v0_tolerance)
        self._system(self.dt)

    def gather_cells(self, psi: float, t_new: float, phase, phasor):
        """The chi cells at heading psi gathered again: the `wave` of kernel_inputs (of the phases and phasors given)
        with them."""
        self._cells = None
        return self._wave(t_new, phase, phasor, psi)

    def keep_step(self, X: np.ndarray, t_new: float, heading_rad: float, beta0_deg: float, speed: float,
                  d_north: float, d_east: float, phase, phasor, elevation: float):
        """A step a caller computed from kernel_inputs: X (K, n + 10) with the new states and forces in [:, :n + 5],
        the mean course it was taken on (heading [rad], a drift angle in the table's range [deg], speed; the
        re-discretisations done), the time, the position moved, the phases, phasors and the wave elevation at t_new
        (the last three ignored in calm water). The stack keeps it (the models are written at the next sync): the
        models must not be used directly before sync()."""
        live = self._live
        if live is None:
            live = self._live = _Live(self.models)
        live.X, live.t, live.course, live.d = X, t_new, (heading_rad, beta0_deg, speed), (d_north, d_east)
        if live.phase is not None:
            live.phase, live.phasor, live.elevation = phase, phasor, elevation
        live.north += d_north
        live.east += d_east
        if not live.shared:                     # each model its own position: written at once
            self.sync()

    def sync(self):
        """Write the state kept from fused steps (keep_step) to the models: their states, previous forces, time,
        position, phases and mean course. Every other method of the stack calls it first."""
        live = self._live
        if live is None:
            return
        self._live = None
        heading, beta0_deg, speed = live.course
        drift = Drift(beta0_deg)
        for m in self.models:
            m.heading = heading
            m.drift = drift
            m.beta0 = drift.beta0
            m.course_speed = speed
        S = live.X[:, :self._n + 5].copy()                        # (the stack's buffers stay its own)
        phase = None if live.phase is None else live.phase.copy()
        if live.shared:
            self._store(S, live.t, 0.0, 0.0, phase)
            for m in self.models:
                m.north, m.east = live.north, live.east
        else:
            self._store(S, live.t, *live.d, phase)
        if live.phase is not None:
            self._elevation = (live.t, float(live.elevation))

    def _load_states(self) -> np.ndarray:
        """The kernels' input X (K, n + 10) with every model's state and previous force in [:, :n + 5]."""
        ms, n, X, S = self.models, self._n, self._X, self._S
        if S is None or not all(m.state.base is S and m._F_prev.base is S for m in ms) or S.shape[1] != n + 5:
            for k, m in enumerate(ms):       # a model stepped by itself (or the first step): its own state
                X[k, :m.state.size] = m.state
                X[k, n:n + 5] = m._F_prev
        else:                                # the states and forces of the last step together, still in S
            X[:, :n + 5] = S
        return X

    def _store(self, S: np.ndarray, t_end: float, d_north: float, d_east: float, phase):
        """Every model after the step(s): its state and previous force as views of S (K, n + 5), the time, the
        position moved by (d_north, d_east), the phases (None in calm water)."""
        self._S = S
        n = self._n
        for k, m in enumerate(self.models):
            m.state = S[k, :m.state.size]
            m._F_prev = S[k, n:]
            m.t = t_end
            m.north += d_north
            m.east += d_east
            if phase is not None:
                m._phase = phase
        self._phase = phase

    def run(self, m: int):
        """m steps of dt of every model together with the mean course held (the models' heading, drift and speed
        as set): the phases advance by the same increment every step, so the exciting forces of all m steps come from
        one matrix product, and the linear steps from one kernel call (_linear_run). The same as m calls of step()
        (to rounding). Returns (t (m,), qs (m, K, 10): each model's (q, qd) after each step, eta (m,): the wave
        elevation at the ship's origin), or None (nothing done) when the models must step by themselves."""
        if not self.steppable() or m < 1:
            return None
        ms = self.models
        m0 = ms[0]
        h = self.dt
        K = len(ms)
        W = self._system(h)
        FF = self._sea()
        vn, ve = m0._course_velocity()
        j = np.arange(1, m + 1)
        t = m0.t + h * j
        if FF is None:
            F = np.zeros((m, K, 5))
            eta = np.zeros(m)
            phase = None
        else:
            c = m0._components
            psi = m0.heading
            if self._cells is None or not self._in_cells(psi):
                self._cells = self._gather_cells(psi, c)
            slope, offset, RT, _ = self._cells
            w = slope * psi + offset
            U = m0.course_speed
            tau = m0.drift.lateral_velocity(U) / m0.g * (c.omega + U * (math.cos(psi) * self._k_cos
                                                                           + math.sin(psi) * self._k_sin))
            phases = m0._phase + np.multiply.outer(j * h, c.omega + vn * self._k_cos + ve * self._k_sin)
            amp = m0._amplitudes(t) if m0._sea is not None and t[0] < m0._sea.steady_after else m0._amplitudes(t[-1])
            br, bi = amp * np.cos(phases), amp * np.sin(phases)
            coef = np.concatenate([br, bi, br * w, bi * w, br * tau, bi * tau, br * tau * w, bi * tau * w], axis=1)
            F = (coef @ RT.T).reshape(m, K, 5)
            eta = br.sum(axis=1)
            phase = phases[-1].copy()
        X = self._load_states()
        qs = np.empty((m, K, 10))
        self._store(_linear_run(W, X, F, qs), float(t[-1]), vn * h * m, ve * h * m, phase)
        if phase is not None:
            self._elevation = (float(t[-1]), float(eta[-1]))
        return t, qs, eta

    def _in_cells(self, psi: float) -> bool:
        slope, offset = self._cells[0], self._cells[1]
        w = slope * psi + offset
        return bool(w.min() >= 0.0 and w.max() <= 1.0)

    def _forces(self, h: float, vn: float, ve: float, amp: np.ndarray, m0):
        """The phases after a step of h and Re sum_k b_k (F1 + tau_k F_tau)(chi_k) of every model, (5 K,)
        (_wave_forces; the chi cells gathered again when a component has left its cell)."""
        psi = m0.heading
        c = m0._components
        # omega_e0 = omega + nu U cos chi (hydro.drift.encounter_frequency) with nu cos chi = cos(psi) nu cos(mu) +
        # sin(psi) nu sin(mu), no trigonometry per component; tau = V0 omega_e0 / g (hydro.drift.Drift.tau)
        U = m0.course_speed
        V0_over_g = m0.drift.lateral_velocity(U) / m0.g
        phase, F = np.empty(c.omega.size), np.empty(5 * len(self.models) + 1)
        for _ in range(2):
            if self._cells is not None:
                slope, offset, RT, coef = self._cells
                if _wave_forces(m0._phase, c.omega, self._k_cos, self._k_sin, vn, ve, h, amp, slope, offset,
                                psi, U, V0_over_g, RT, coef, phase, F):
                    return phase, F
            self._cells = self._gather_cells(psi, c)
        raise RuntimeError("the chi cells of the wave components could not be gathered")   # pragma: no cover

    def _gather_cells(self, psi: float, c):
        """The chi cells of the components at heading psi: (slope, offset) of the cell position w = slope psi + offset,
        the real matrix RT (5 K, 8 n_comp) of [LO1, D1, LOt, Dt] (real and -imaginary columns; stored this way round,
        the product with the coefficient vector reads it row by row) and a coefficient buffer; model._Excitation.at's
        interpolation: chi wrapped to [-pi, pi), linear in |chi| on the chi grid, mirrored for chi < 0."""
        chi, j = self._exc.cells(psi - c.direction)
        g = self._exc.chi_grid
        s = np.where(chi < 0, -1.0, 1.0)             # |chi| = s (psi + (chi - psi)) within the cell
        slope = s / self._dg[j]
        offset = (s * (chi - psi) - g[j]) / self._dg[j]
        FF = self._FF
        i = np.arange(j.size)
        sign = np.where((chi < 0)[:, None], _MIRROR10, 1.0)[:, None, :]       # (n_comp, 1, 10)
        LO = FF[j, i] * sign                                                   # (n_comp, K, 10)
        D = FF[j + 1, i] * sign - LO
        n = j.size
        RT = np.empty((LO.shape[1] * 5, 8 * n))
        for q, B in enumerate((LO[..., :5], D[..., :5], LO[..., 5:], D[..., 5:])):  # times b, b w, b tau, b tau w
            B = B.reshape(n, -1).T
            RT[:, 2 * q * n:(2 * q + 1) * n] = B.real
            RT[:, (2 * q + 1) * n:(2 * q + 2) * n] = -B.imag
        return slope, offset, RT, np.empty(8 * n)

    def wave_elevation(self) -> float:
        """The wave elevation at the ship's origin now (the models share it): from the last step together, or
        model 0's own."""
        live = self._live
        if live is not None:
            return float(live.elevation) if live.phase is not None else self.models[0].wave_elevation()
        m0 = self.models[0]
        e = self._elevation
        if e is not None and e[0] == m0.t and m0._phase is self._phase:
            return float(e[1])
        return m0.wave_elevation()

    def accelerations(self) -> np.ndarray:
        """Every model's q_dd (K, 5) now (ShipMotionModel.accelerations: (Ac s + Bc F)[5:10]), from the state the stack
        keeps after fused steps without writing it to the models (sync), or from the models."""
        live = self._live
        if live is None:
            return np.stack([m.accelerations() for m in self.models])
        n = self._n
        return np.stack([m.accelerations(live.X[k, :m.state.size], live.X[k, n:n + 5])
                         for k, m in enumerate(self.models)])

    def blend(self, weights: np.ndarray) -> np.ndarray:
        """sum_k weights_k (q, qd)_k over the models, (10,): the speed interpolation of a steered ship's
        wave-frequency motion (of any other per-model quantity: weights @ that quantity stacked, e.g. accelerations)."""
        if self._live is not None:
            return weights @ self._live.X[:, :10]
        S = self._S
        if S is None or not all(m.state.base is S for m in self.models):   # a model stepped by itself since
            S = np.stack([m.state[:10] for m in self.models])
        return weights @ S[:, :10]
