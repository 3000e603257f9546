"""Standard manoeuvres with the manoeuvring model: turning circle, zig-zag and the straight-run speed, with their
standard figures (docs/theory/manoeuvring.md, "Manoeuvres"), and a plot of track and time histories.

Every manoeuvre starts from the steady straight run at the given shaft speed, heading psi0, at the origin; the
rudder command is given at t = 0 (the "execute"). Positive rudder angles turn the ship to starboard.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .coefficients import ManoeuvringCoefficients, load_coefficients
from .model import DELTA, N_, P_, PHI, PSI, R_, STATE_NAMES, STATE_UNITS, U_, V_, XN, YE, ManoeuvringModel

COLUMNS = ("t_s",) + tuple(f"{n}_{u.replace('/', '_per_')}" for n, u in zip(STATE_NAMES, STATE_UNITS)) \
    + ("rudder_command_rad",)


def _model(coeffs) -> ManoeuvringModel:
    if isinstance(coeffs, ManoeuvringModel):
        return coeffs
    return ManoeuvringModel(load_coefficients() if coeffs is None else coeffs)


def _check_positive(name: str, value, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} = {value!r} {unit} must be a finite number > 0")
    return float(value)


def _check_run(model: ManoeuvringModel, rudder_deg, rpm, dt, duration, heading_deg) -> tuple[float, float]:
    if isinstance(rudder_deg, bool) or not isinstance(rudder_deg, (int, float)) or not math.isfinite(rudder_deg):
        raise ValueError(f"rudder_deg = {rudder_deg!r} must be a finite number")
    lim = math.degrees(model.actuators.rudder_max)
    if rudder_deg == 0.0 or abs(rudder_deg) > lim + 1e-12:
        raise ValueError(f"rudder_deg = {rudder_deg!r} must be non-zero and within +-{lim:g} deg, the rudder limit "
                         f"of {model.coeffs.name!r} (the model saturates larger commands, so the manoeuvre would be "
                         f"a {lim:g} deg one)")
    _check_positive("rpm", rpm, "rpm")
    if rpm > model.actuators.shaft_max_rpm:
        raise ValueError(f"rpm = {rpm!r} exceeds the shaft speed limit {model.actuators.shaft_max_rpm:g} rpm")
    model.check_dt(dt)
    _check_positive("duration", duration, "s")
    if duration < 10.0 * dt:
        raise ValueError(f"duration = {duration!r} s must be at least 10 time steps (dt = {dt!r} s)")
    if isinstance(heading_deg, bool) or not isinstance(heading_deg, (int, float)) or not math.isfinite(heading_deg):
        raise ValueError(f"heading_deg = {heading_deg!r} must be a finite number")
    return math.radians(rudder_deg), math.radians(heading_deg)


@dataclass
class ManoeuvreResult:
    """Time histories of a manoeuvre: t [s], states (n, 10) in the model's SI units (STATE_NAMES), rudder_command
    [rad] per sample (the command in force from that sample on), and the run's parameters."""

    kind: str
    t: np.ndarray
    states: np.ndarray
    rudder_command: np.ndarray
    rudder_deg: float
    rpm: float
    dt: float
    heading0: float
    coefficients_name: str
    params: dict = field(default_factory=dict)

    @property
    def heading_change_deg(self) -> np.ndarray:
        """psi - psi0 [deg] (> 0 to starboard), unwrapped."""
        return np.degrees(self.states[:, PSI] - self.heading0)

    def track(self) -> tuple[np.ndarray, np.ndarray]:
        """Position along the initial course and to its starboard side [m], from the execute point."""
        dn = self.states[:, XN] - self.states[0, XN]
        de = self.states[:, YE] - self.states[0, YE]
        c, s = math.cos(self.heading0), math.sin(self.heading0)
        return c * dn + s * de, -s * dn + c * de

    columns = COLUMNS

    def to_rows(self) -> list[tuple]:
        """One row per sample: COLUMNS (t, the state in SI units, the rudder command)."""
        return [(float(t), *map(float, x), float(c)) for t, x, c in zip(self.t, self.states, self.rudder_command)]


def _interp_at(t: np.ndarray, y: np.ndarray, level: float, values: np.ndarray) -> tuple[float, np.ndarray] | None:
    """First upward crossing of y = level (y increasing on average): (time, values interpolated linearly)."""
    idx = np.nonzero((y[:-1] < level) & (y[1:] >= level))[0]
    if idx.size == 0:
        return None
    k = int(idx[0])
    w = (level - y[k]) / (y[k + 1] - y[k])
    return float(t[k] + w * (t[k + 1] - t[k])), values[k] + w * (values[k + 1] - values[k])


@dataclass
class TurningCircleResult(ManoeuvreResult):
    def figures(self) -> dict[str, float]:
        """Standard turning-circle figures (NaN where the run is too short to reach them).

        advance_m, transfer_m: along / across the initial course at 90 deg heading change; tactical_diameter_m:
        across at 180 deg; time_to_90_s, time_to_180_s; steady values at the end of the run: steady_speed_m_s
        (U = |(u, v)|), steady_surge_m_s (u), steady_yaw_rate_deg_s, steady_turning_diameter_m (2 U_h/|psi-dot|,
        U_h = |(dx/dt, dy/dt)| the horizontal speed of the track), steady_beta0_deg (the paper's drift angle -v/u,
        < 0 = drifting to starboard), steady_drift_angle_deg (atan2(-v, u)), steady_heel_deg (phi, > 0 starboard
        down); steady_change: largest relative change of u, v, r, phi over the last 10 % of the run (a measure of how
        steady the end state is). Distances and diameters are magnitudes; the turn's side is the sign of rudder_deg."""
        side = 1.0 if self.rudder_deg > 0 else -1.0
        ahead, right = self.track()
        dpsi = side * self.heading_change_deg
        xy = np.stack([ahead, side * right], axis=1)
        out: dict[str, float] = {"rudder_deg": self.rudder_deg, "rpm": self.rpm,
                                 "approach_speed_m_s": float(self.states[0, U_])}
        for ang, names in ((90.0, ("advance_m", "transfer_m", "time_to_90_s")),
                           (180.0, (None, "tactical_diameter_m", "time_to_180_s"))):
            hit = _interp_at(self.t, dpsi, ang, xy)
            if names[0]:
                out[names[0]] = float(hit[1][0]) if hit else math.nan
            out[names[1]] = float(hit[1][1]) if hit else math.nan
            out[names[2]] = hit[0] if hit else math.nan
        x = self.states[-1]
        u, v, r, phi = x[U_], x[V_], x[R_], x[PHI]
        psi_dot = r * math.cos(phi)
        u_h = math.hypot(u, v * math.cos(phi))
        out.update(steady_speed_m_s=math.hypot(u, v), steady_surge_m_s=float(u),
                   steady_yaw_rate_deg_s=math.degrees(r),
                   steady_turning_diameter_m=float(2.0 * u_h / abs(psi_dot)) if psi_dot != 0 else math.inf,
                   steady_beta0_deg=math.degrees(-v / u), steady_drift_angle_deg=math.degrees(math.atan2(-v, u)),
                   steady_heel_deg=math.degrees(phi))
        tail = self.states[int(0.9 * len(self.t)):]
        change = 0.0
        for k in (U_, V_, R_, PHI):
            ref = abs(tail[-1, k])
            if ref > 0:
                change = max(change, float(np.ptp(tail[:, k]) / ref))
        out["steady_change"] = change
        return out


@dataclass
class ZigZagResult(ManoeuvreResult):
    switch_times: list = field(default_factory=list)

    def figures(self) -> dict[str, float]:
        """Zig-zag figures: first_overshoot_deg and second_overshoot_deg (the heading beyond the switching angle
        after the first / second rudder reversal), initial_turning_time_s (execute to the first reversal),
        time_to_check_yaw_s (first reversal to the first heading extremum), period_s (first to third reversal);
        NaN where the run is too short."""
        dpsi = self.heading_change_deg * (1.0 if self.rudder_deg > 0 else -1.0)
        sw = self.switch_times
        psi_sw = self.params["heading_change_deg"]
        out = {"rudder_deg": self.rudder_deg, "heading_change_deg": psi_sw, "rpm": self.rpm,
               "approach_speed_m_s": float(self.states[0, U_])}

        def extremum(t0, t1, sign):
            sel = np.nonzero((self.t >= t0) & (self.t <= t1))[0]
            if sel.size < 3:
                return math.nan, math.nan
            y = sign * dpsi[sel]
            k = int(np.argmax(y))
            if 0 < k < sel.size - 1:          # parabola through the discrete maximum and its neighbours
                y0, y1, y2 = y[k - 1], y[k], y[k + 1]
                den = y0 - 2 * y1 + y2
                off = 0.5 * (y0 - y2) / den if den != 0 else 0.0
                return float(y1 - 0.25 * (y0 - y2) * off), float(self.t[sel[k]] + off * self.dt)
            return float(y[k]), float(self.t[sel[k]])

        t_end = float(self.t[-1])
        first = extremum(sw[0], sw[1] if len(sw) > 1 else t_end, 1.0) if sw else (math.nan, math.nan)
        second = extremum(sw[1], sw[2] if len(sw) > 2 else t_end, -1.0) if len(sw) > 1 else (math.nan, math.nan)
        # an extremum is only an overshoot if the next reversal happened (else the run may have ended before it)
        out["first_overshoot_deg"] = first[0] - psi_sw if len(sw) > 1 else math.nan
        out["second_overshoot_deg"] = second[0] - psi_sw if len(sw) > 2 else math.nan
        out["initial_turning_time_s"] = sw[0] if sw else math.nan
        out["time_to_check_yaw_s"] = first[1] - sw[0] if len(sw) > 1 else math.nan
        out["period_s"] = sw[2] - sw[0] if len(sw) > 2 else math.nan
        return out


def turning_circle(coeffs: ManoeuvringCoefficients | ManoeuvringModel | None = None, rudder_deg: float = 10.0,
                   rpm: float = 80.0, dt: float = 0.1, duration: float = 1200.0,
                   heading_deg: float = 0.0) -> TurningCircleResult:
    """Turning circle: straight run at `rpm` [rpm], rudder command `rudder_deg` [deg] (> 0 starboard) held from
    t = 0 for `duration` [s], fixed RK4 step `dt` [s]."""
    model = _model(coeffs)
    delta_c, psi0 = _check_run(model, rudder_deg, rpm, dt, duration, heading_deg)
    t, states = model.simulate(model.straight_run_state(rpm, psi0), (delta_c, rpm), dt, duration)
    return TurningCircleResult(kind="turning_circle", t=t, states=states, rudder_command=np.full(t.shape, delta_c),
                               rudder_deg=float(rudder_deg), rpm=float(rpm), dt=float(dt), heading0=psi0,
                               coefficients_name=model.coeffs.name)


def zigzag(coeffs: ManoeuvringCoefficients | ManoeuvringModel | None = None, rudder_deg: float = 10.0,
           heading_change_deg: float = 10.0, rpm: float = 80.0, dt: float = 0.1, duration: float = 600.0,
           heading_deg: float = 0.0) -> ZigZagResult:
    """Zig-zag rudder_deg/heading_change_deg [deg] (> 0: starboard first) at `rpm`, for `duration` [s], RK4 step dt.

    The rudder command is reversed when the heading change reaches +-heading_change_deg; the crossing time inside
    a step is found from the cubic Hermite interpolant of psi (values and psi-dot = r cos phi at both ends) and the
    step is split there, so the reversal is not late by up to a step."""
    model = _model(coeffs)
    delta_c, psi0 = _check_run(model, rudder_deg, rpm, dt, duration, heading_deg)
    if isinstance(heading_change_deg, bool) or not isinstance(heading_change_deg, (int, float)) \
            or not math.isfinite(heading_change_deg) or not 0.0 < heading_change_deg < 90.0:
        raise ValueError(f"heading_change_deg = {heading_change_deg!r} must be a finite number in (0, 90) deg")
    psi_sw = math.radians(heading_change_deg)
    n_steps = int(round(duration / dt))
    x = tuple(float(q) for q in model.straight_run_state(rpm, psi0))
    states = np.empty((n_steps + 1, 10))
    cmds = np.empty(n_steps + 1)
    states[0] = x
    cmd = delta_c
    switches: list[float] = []
    def psi_dot(s):
        return s[R_] * math.cos(s[PHI])

    for k in range(n_steps):
        cmds[k] = cmd
        x_new = model._step_scalar(x, (cmd, rpm), dt)
        # the next reversal: heading change reaching +psi_sw while the command is to starboard, -psi_sw to port
        sgn = 1.0 if cmd > 0 else -1.0
        target = psi0 + sgn * psi_sw
        g0, g1 = sgn * (x[PSI] - target), sgn * (x_new[PSI] - target)
        if g0 < 0.0 <= g1:
            # cubic Hermite of psi on [0, dt]; bisect for the crossing
            p0, p1 = x[PSI], x_new[PSI]
            d0, d1 = psi_dot(x) * dt, psi_dot(x_new) * dt
            lo, hi = 0.0, 1.0
            for _ in range(40):
                s = 0.5 * (lo + hi)
                h = ((2 * s ** 3 - 3 * s ** 2 + 1) * p0 + (s ** 3 - 2 * s ** 2 + s) * d0
                     + (-2 * s ** 3 + 3 * s ** 2) * p1 + (s ** 3 - s ** 2) * d1)
                if sgn * (h - target) < 0.0:
                    lo = s
                else:
                    hi = s
            tau = 0.5 * (lo + hi) * dt
            switches.append(k * dt + tau)
            x_mid = model._step_scalar(x, (cmd, rpm), tau) if tau > 0.0 else x
            cmd = -cmd
            x_new = model._step_scalar(x_mid, (cmd, rpm), dt - tau) if dt - tau > 0.0 else x_mid
        x = x_new
        states[k + 1] = x
    cmds[n_steps] = cmd
    return ZigZagResult(kind="zigzag", t=np.arange(n_steps + 1) * dt, states=states, rudder_command=cmds,
                        rudder_deg=float(rudder_deg), rpm=float(rpm), dt=float(dt), heading0=psi0,
                        coefficients_name=model.coeffs.name,
                        params={"heading_change_deg": float(heading_change_deg)}, switch_times=switches)


def straight_run_speed(rpm: float, coeffs: ManoeuvringCoefficients | ManoeuvringModel | None = None) -> float:
    """Steady straight-run surge speed [m/s] at shaft speed rpm [rpm] (ManoeuvringModel.straight_run_speed)."""
    return _model(coeffs).straight_run_speed(rpm)


def plot_manoeuvre(result: ManoeuvreResult, path: str, dpi: int = 110) -> str:
    """Write a PNG (matplotlib, Agg backend): the track (east vs north) and the time histories of heading change,
    rudder angle and command, yaw rate, heel and speed. Written atomically; returns path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hydro.io_utils import atomic_savefig

    if not str(path).lower().endswith(".png"):
        raise ValueError(f"plot path {path!r} must end in .png")
    x = result.states
    t = result.t
    fig = plt.figure(figsize=(12, 7))
    gs = fig.add_gridspec(3, 3)
    ax = fig.add_subplot(gs[:, 0])
    ax.plot(x[:, YE], x[:, XN], "k-", lw=1.2)
    ax.plot(x[0, YE], x[0, XN], "go", label="execute")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(f"{result.kind.replace('_', ' ')}: rudder {result.rudder_deg:g} deg, {result.rpm:g} rpm", fontsize=9)
    panels = [
        ("heading change [deg]", [(result.heading_change_deg, "psi - psi0")]),
        ("rudder [deg]", [(np.degrees(x[:, DELTA]), "delta"), (np.degrees(result.rudder_command), "command")]),
        ("yaw rate [deg/s]", [(np.degrees(x[:, R_]), "r")]),
        ("heel [deg]", [(np.degrees(x[:, PHI]), "phi")]),
        ("roll rate [deg/s]", [(np.degrees(x[:, P_]), "p")]),
        ("speed [m/s]", [(x[:, U_], "u"), (x[:, V_], "v"), (np.hypot(x[:, U_], x[:, V_]), "U")]),
    ]
    for i, (label, lines) in enumerate(panels):
        a = fig.add_subplot(gs[i % 3, 1 + i // 3])
        for y, name in lines:
            a.plot(t, y, lw=1.0, label=name)
        a.set_ylabel(label, fontsize=8)
        a.set_xlabel("t [s]", fontsize=8)
        a.grid(True, alpha=0.3)
        if len(lines) > 1:
            a.legend(fontsize=7)
    fig.suptitle(f"{result.coefficients_name}  (shaft {x[-1, N_]:.0f} rpm at the end)", fontsize=9)
    fig.tight_layout()
    atomic_savefig(fig, str(path), dpi=dpi)
    return str(path)
