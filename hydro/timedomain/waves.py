"""Sea states for the time-domain ship model: spectra, spreading, regular and irregular (random-phase) seas.

Theory, conventions and measured checks: docs/theory/waves.md. Deep water throughout (k = omega^2 / g).

Frames and directions
---------------------
Ship frame: x forward, y starboard, z down (strip.py). Earth frame: horizontal axes (X, Y) in which all angles
(the ship heading psi0, the wave direction mu, the propagation direction theta) are measured from +X
COUNTER-CLOCKWISE seen from above (Y is 90 deg counter-clockwise from X; Z is up). The ship's axes in the earth
frame are

    x_hat = (cos psi0, sin psi0),   y_hat (starboard) = (sin psi0, -cos psi0),

see ``body_to_earth``. The waves COME FROM mu and travel towards theta = mu + pi, so a component is

    zeta(X, Y, t) = a cos(omega t - k (X cos theta + Y sin theta) + eps)
                  = a cos(omega t + k (X cos mu + Y sin mu) + eps).

With the ship reference point at (X0, Y0) and chi = mu - psi0 this becomes, in the ship frame,

    zeta = a cos(omega t + k (X0 cos mu + Y0 sin mu) + k x cos chi - k y sin chi + eps),

the real part of a e^{i eps} e^{i(omega t + k x cos chi - k y sin chi)}: exactly the strip theory's incident wave
(chi = 0 head waves travelling towards -x, chi = 90 deg from PORT travelling towards +y, 180 deg following). For a
ship sailing at speed U along its heading, X0 cos mu + Y0 sin mu = U t cos chi and the reference point sees the
encounter frequency omega_e = omega + k U cos chi (``encounter_frequency``). Because the angles are
counter-clockwise, a positive yaw of the ship (bow to starboard, about z down) DEcreases psi: psi = psi0 - xi6. With
compass (clockwise) angles psi_c, mu_c instead: psi0 = -psi_c, mu = -mu_c, so chi = psi_c - mu_c.

The elevation formula in earth coordinates is the same in a north-east-down frame with compass angles
((X, Y) = (north, east), psi0 and mu clockwise from north): there y_hat = (-sin psi0, cos psi0) and chi = psi0 - mu
(hydro/timedomain.py's convention). ``body_to_earth``, ``earth_to_body``, ``relative_direction`` and
``elevation_at_ship`` take frame="ned" for it; ``elevation``, ``straight_course``, ``encounter_frequency`` and the
components themselves do not depend on the choice.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from scipy import integrate, special

from hydro.constants import G_STD
from hydro.drift import encounter_frequency  # noqa: F401  (re-exported: the one eq. 4)

__all__ = ["G", "jonswap", "jonswap_dnv_factor", "pierson_moskowitz", "spreading_cos2s", "spreading_cdf",
           "spreading_ppf", "WaveComponents", "SeaState", "RegularWave", "IrregularSea", "CrossFade", "elevation",
           "elevation_at_ship", "encounter_frequency", "relative_direction", "body_to_earth", "earth_to_body",
           "straight_course", "ramp", "ramp_derivative"]

G = G_STD  # [m/s^2]

# --------------------------------------------------------------------------------------------------------------
# input checks


def _real(name, value):
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def _positive(name, value):
    v = _real(name, value)
    if v <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return v


def _count(name, value, minimum=1):
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {value!r}")
    if int(value) < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value!r}")
    return int(value)


def _gamma(value):
    v = _real("gamma", value)
    if v < 1.0:
        raise ValueError(f"gamma must be >= 1 (gamma = 1 is Pierson-Moskowitz), got {value!r}")
    return v


def _spreading_s(value):
    v = _real("spreading exponent s", value)
    if v < 0.0:
        raise ValueError(f"spreading exponent s must be >= 0, got {value!r}")
    return v


def _frequencies(omega):
    w = np.asarray(omega, dtype=float)
    if np.any(~np.isfinite(w)) or np.any(w < 0.0):
        raise ValueError("omega must be finite and >= 0 [rad/s]")
    return w


def _array(name, value):
    a = np.asarray(value, dtype=float)
    if np.any(~np.isfinite(a)):
        raise ValueError(f"{name} must be finite (NaN or inf found)")
    return a


# --------------------------------------------------------------------------------------------------------------
# spectra (one-sided, S(omega) in m^2 s/rad, int_0^inf S d omega = m0 = hs^2 / 16)


def _pm_shape(u):
    """f(u) with u = omega/omega_p and S_PM = hs^2/omega_p f(u); int_0^inf f du = 1/16 exactly."""
    u = np.asarray(u, dtype=float)
    out = np.zeros_like(u)
    m = u > 0.0
    um = u[m]
    with np.errstate(over="ignore", under="ignore"):
        out[m] = 5.0 / 16.0 * um**-5 * np.exp(-1.25 * um**-4)
    return out


def _peak_exponent(u):
    sigma = np.where(u <= 1.0, 0.07, 0.09)
    return np.exp(-0.5 * ((u - 1.0) / sigma) ** 2)


def _jonswap_shape(u, gamma):
    return _pm_shape(u) * gamma ** _peak_exponent(np.asarray(u, dtype=float))


@lru_cache(maxsize=256)
def _jonswap_norm(gamma: float) -> float:
    """C(gamma) such that C int_0^inf f(u) gamma^r(u) du = 1/16 (C(1) = 1)."""
    if gamma == 1.0:
        return 1.0
    f = lambda u: float(_jonswap_shape(np.array([u]), gamma)[0])  # noqa: E731
    opts = dict(epsabs=0.0, epsrel=1e-12, limit=200)
    total = (integrate.quad(f, 0.0, 1.0, **opts)[0] + integrate.quad(f, 1.0, 2.0, **opts)[0]
             + integrate.quad(f, 2.0, np.inf, **opts)[0])
    return (1.0 / 16.0) / total


def jonswap_dnv_factor(gamma):
    """DNV-RP-C205's approximate normalising factor A_gamma = 1 - 0.287 ln(gamma) (about 1 % off for gamma <= 7)."""
    return 1.0 - 0.287 * math.log(_gamma(gamma))


def jonswap(omega, hs, tp, gamma=3.3, normalisation="exact"):
    """JONSWAP spectrum S(omega) [m^2 s/rad], one-sided, peak at omega_p = 2 pi / tp.

    S = C(gamma) S_PM(omega) gamma^exp(-(omega - omega_p)^2 / (2 sigma^2 omega_p^2)), sigma = 0.07 (omega <= omega_p)
    and 0.09 (omega > omega_p). normalisation="exact" (default): C(gamma) by quadrature so that int S d omega =
    hs^2/16 exactly for any gamma; "dnv": C = 1 - 0.287 ln gamma (DNV-RP-C205), m0 then off by up to ~1 %.
    """
    w = _frequencies(omega)
    hs, tp, gamma = _positive("hs", hs), _positive("tp", tp), _gamma(gamma)
    if normalisation == "exact":
        c = _jonswap_norm(gamma)
    elif normalisation == "dnv":
        c = jonswap_dnv_factor(gamma)
    else:
        raise ValueError(f"normalisation must be 'exact' or 'dnv', got {normalisation!r}")
    wp = 2.0 * math.pi / tp
    return c * hs**2 / wp * _jonswap_shape(w / wp, gamma)


def pierson_moskowitz(omega, hs, tp):
    """Pierson-Moskowitz spectrum in (hs, tp) form = ITTC / Bretschneider two-parameter spectrum [m^2 s/rad].

    S = 5/16 hs^2 omega_p^4 omega^-5 exp(-5/4 (omega_p/omega)^4), omega_p = 2 pi / tp; int S d omega = hs^2/16
    exactly. The ITTC form 173 hs^2 T1^-4 omega^-5 exp(-691 T1^-4 omega^-4) is the same spectrum with the mean period
    T1 = m0/m1 * 2 pi = 0.7718 tp (zero-crossing period Tz = 0.7104 tp). Equals jonswap(..., gamma=1).
    """
    w = _frequencies(omega)
    hs, tp = _positive("hs", hs), _positive("tp", tp)
    wp = 2.0 * math.pi / tp
    return hs**2 / wp * _pm_shape(w / wp)


# --------------------------------------------------------------------------------------------------------------
# directional spreading (Longuet-Higgins cos-2s), theta relative to the mean direction, over (-pi, pi]


def _wrap(angle):
    """Angle(s) wrapped to (-pi, pi]."""
    a = np.asarray(angle, dtype=float)
    w = np.pi - np.mod(np.pi - a, 2.0 * np.pi)
    return np.where(w <= -np.pi, w + 2.0 * np.pi, w)  # np.mod may return 2 pi itself after rounding


def spreading_cos2s(theta, s):
    """D(theta) = C(s) cos^{2s}(theta/2), C(s) = Gamma(s+1) / (2 sqrt(pi) Gamma(s+1/2)); int_{-pi}^{pi} D = 1.

    theta [rad] is the deviation from the mean direction (wrapped to (-pi, pi]); s >= 0 (s = 0: uniform 1/(2 pi)).
    Mean of cos(theta) under D: s/(s+1).
    """
    s = _spreading_s(s)
    th = _wrap(_array("theta", theta))
    c = math.exp(special.gammaln(s + 1.0) - special.gammaln(s + 0.5)) / (2.0 * math.sqrt(math.pi))
    return c * np.abs(np.cos(0.5 * th)) ** (2.0 * s)


def spreading_cdf(theta, s):
    """int_{-pi}^{theta} D, theta in [-pi, pi]: (1/2) I_{cos^2(theta/2)}(s+1/2, 1/2) for theta <= 0 and
    1 - the same at -theta (regularised incomplete beta; exact, and accurate in the far lower tail)."""
    s = _spreading_s(s)
    th = np.clip(_array("theta", theta), -np.pi, np.pi)
    lower = 0.5 * special.betainc(s + 0.5, 0.5, np.cos(0.5 * th) ** 2)
    return np.where(th <= 0.0, lower, 1.0 - lower)


def spreading_ppf(q, s):
    """Inverse of spreading_cdf: the deviation theta in [-pi, pi] with int_{-pi}^{theta} D = q, q in [0, 1]."""
    s = _spreading_s(s)
    q = _array("q", q)
    if np.any((q < 0.0) | (q > 1.0)):
        raise ValueError("q must be in [0, 1]")
    tail = np.minimum(q, 1.0 - q)  # the lower-tail probability of |theta|
    c2 = special.betaincinv(s + 0.5, 0.5, np.clip(2.0 * tail, 0.0, 1.0))
    half = np.arccos(np.sqrt(np.clip(c2, 0.0, 1.0)))  # |theta| / 2
    return np.where(q < 0.5, -2.0 * half, 2.0 * half)


# --------------------------------------------------------------------------------------------------------------
# ramps


def ramp(t, t_ramp, t_start=0.0):
    """Smooth switch-on r(t): 0 for t <= t_start, 1 for t >= t_start + t_ramp, quintic smoothstep in between.

    r = 10 s^3 - 15 s^4 + 6 s^5, s = (t - t_start)/t_ramp: C^2 (r' = r'' = 0 at both ends), monotonic, r(1/2) = 1/2.
    t_ramp = 0 gives a step (1 for t >= t_start).
    """
    t_ramp = _real("t_ramp", t_ramp)
    if t_ramp < 0.0:
        raise ValueError(f"t_ramp must be >= 0, got {t_ramp!r}")
    t_start = _real("t_start", t_start)
    t = np.asarray(t, dtype=float)
    if t_ramp == 0.0:
        return np.where(t >= t_start, 1.0, 0.0)
    s = np.clip((t - t_start) / t_ramp, 0.0, 1.0)
    return s**3 * (10.0 + s * (-15.0 + 6.0 * s))


def ramp_derivative(t, t_ramp, t_start=0.0):
    """dr/dt of ``ramp`` (0 outside the ramp; t_ramp must be > 0)."""
    t_ramp, t_start = _positive("t_ramp", t_ramp), _real("t_start", t_start)
    s = np.clip((np.asarray(t, dtype=float) - t_start) / t_ramp, 0.0, 1.0)
    return 30.0 * s**2 * (1.0 - s) ** 2 / t_ramp


# --------------------------------------------------------------------------------------------------------------
# frames, courses, encounter frequency


_FRAMES = ("ccw", "ned")


def _frame(frame):
    if frame not in _FRAMES:
        raise ValueError(f"frame must be one of {_FRAMES}, got {frame!r}")
    return frame


def body_to_earth(x, y, X0, Y0, heading_deg, frame="ccw"):
    """Earth coordinates (X, Y) of ship-frame points (x forward, y starboard); the ship reference point at (X0, Y0)
    with heading psi0 [deg]. Arrays broadcast (e.g. time histories of X0, Y0, psi0).

    frame="ccw" (default): angles counter-clockwise from +X seen from above, starboard y_hat = (sin psi0, -cos psi0);
    frame="ned": (X, Y) = (north, east), compass angles clockwise from north, y_hat = (-sin psi0, cos psi0)."""
    p = np.radians(_array("heading_deg", heading_deg))
    x, y = _array("x", x), _array("y", y)
    c, s = np.cos(p), np.sin(p)
    sy = 1.0 if _frame(frame) == "ccw" else -1.0
    return _array("X0", X0) + x * c + sy * y * s, _array("Y0", Y0) + x * s - sy * y * c


def earth_to_body(X, Y, X0, Y0, heading_deg, frame="ccw"):
    """Inverse of ``body_to_earth``: ship-frame (x, y) of earth points."""
    p = np.radians(_array("heading_deg", heading_deg))
    dX, dY = _array("X", X) - _array("X0", X0), _array("Y", Y) - _array("Y0", Y0)
    c, s = np.cos(p), np.sin(p)
    sy = 1.0 if _frame(frame) == "ccw" else -1.0
    return dX * c + dY * s, sy * (dX * s - dY * c)


def straight_course(t, U, heading_deg, X0=0.0, Y0=0.0):
    """(X(t), Y(t)) of a ship sailing at speed U [m/s] along heading psi0 [deg] from (X0, Y0) at t = 0."""
    U, p = _real("U", U), math.radians(_real("heading_deg", heading_deg))
    t = _array("t", t)
    return X0 + U * t * math.cos(p), Y0 + U * t * math.sin(p)


# encounter_frequency(omega, k, U, chi): hydro.drift.encounter_frequency (eq. 4), re-exported here


# --------------------------------------------------------------------------------------------------------------
# components


@dataclass(frozen=True, eq=False)
class WaveComponents:
    """Long-crested regular components: zeta = sum_k a_k cos(omega_k t + k_k (X cos mu_k + Y sin mu_k) + eps_k).

    amplitude [m], omega [rad/s], direction mu_k [rad] (earth frame, waves come FROM mu_k, counter-clockwise from +X),
    phase eps_k [rad]; wavenumber = omega^2 / g (deep water).
    """

    amplitude: np.ndarray
    omega: np.ndarray
    direction: np.ndarray
    phase: np.ndarray
    g: float = G

    def __post_init__(self):
        arrays = {}
        for name in ("amplitude", "omega", "direction", "phase"):
            a = np.atleast_1d(np.asarray(getattr(self, name), dtype=float))
            if a.ndim != 1:
                raise ValueError(f"{name} must be one-dimensional")
            if np.any(~np.isfinite(a)):
                raise ValueError(f"{name} must be finite (NaN or inf found)")
            arrays[name] = a
        n = arrays["amplitude"].size
        for name, a in arrays.items():
            if a.size != n:
                raise ValueError(f"{name} has {a.size} entries, amplitude has {n}")
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        if np.any(arrays["amplitude"] < 0.0):
            raise ValueError("amplitude must be >= 0")
        if np.any(arrays["omega"] <= 0.0):
            raise ValueError("omega must be > 0")
        object.__setattr__(self, "g", _positive("g", self.g))

    def __len__(self):
        return self.amplitude.size

    @property
    def wavenumber(self) -> np.ndarray:
        return self.omega**2 / self.g

    @property
    def energy(self) -> float:
        """sum a_k^2 / 2 = the variance of the elevation (m0) [m^2]."""
        return float(np.sum(0.5 * self.amplitude**2))

    @property
    def hs(self) -> float:
        """4 sqrt(m0) of the components."""
        return 4.0 * math.sqrt(self.energy)

    def relative_direction(self, heading_deg, degrees=False, frame="ccw"):
        """chi_k wrapped to (-pi, pi] (or (-180, 180] deg): 0 head waves, 90 deg from port. chi_k = mu_k - psi0 with
        frame="ccw" (default), chi_k = psi0 - mu_k with frame="ned" (compass angles).

        heading_deg may be an array (a heading history): the result then has shape heading.shape + (n,)."""
        psi = np.radians(_array("heading_deg", heading_deg))
        d = self.direction - (psi[..., None] if psi.ndim else psi)
        chi = _wrap(d if _frame(frame) == "ccw" else -d)
        return np.degrees(chi) if degrees else chi

    def autocorrelation(self, tau):
        """The realisation's (infinite-time-average) normalised autocorrelation at a fixed point,
        sum p_k cos(omega_k tau) / sum p_k with p_k = a_k^2/2."""
        p = 0.5 * self.amplitude**2
        tau = np.asarray(tau, dtype=float)
        return (np.cos(tau[..., None] * self.omega) @ p) / p.sum()

    def autocorrelation_noise_rms(self) -> float:
        """rms of the autocorrelation at lags where the component phases omega_k tau are effectively random:
        sqrt(sum p_k^2 / 2) / sum p_k (= 1/sqrt(2 n) for equal-energy components)."""
        p = 0.5 * self.amplitude**2
        return float(math.sqrt(0.5 * np.sum(p**2)) / np.sum(p))

    def concatenate(self, other: "WaveComponents") -> "WaveComponents":
        if other.g != self.g:
            raise ValueError("cannot concatenate components with different g")
        return WaveComponents(*(np.concatenate([getattr(self, n), getattr(other, n)])
                                for n in ("amplitude", "omega", "direction", "phase")), g=self.g)

    def elevation(self, X, Y, t):
        return elevation(self, X, Y, t)


_CHUNK = 1 << 21  # phase-matrix entries per block in elevation()


def elevation(components: WaveComponents, X, Y, t):
    """zeta(X, Y, t) [m] (earth frame); X, Y, t broadcast together (e.g. scalar X, Y and a time array, or X(t), Y(t)
    histories and t). Evaluated in blocks so that memory stays bounded for long records and many components."""
    X, Y, t = np.broadcast_arrays(_array("X", X), _array("Y", Y), _array("t", t))
    shape = X.shape
    X, Y, t = X.ravel(), Y.ravel(), t.ravel()
    c = components
    kx, ky = c.wavenumber * np.cos(c.direction), c.wavenumber * np.sin(c.direction)
    out = np.empty(X.size)
    step = max(1, _CHUNK // max(1, len(c)))
    for i in range(0, X.size, step):
        j = min(X.size, i + step)
        ph = np.multiply.outer(t[i:j], c.omega)
        ph += np.multiply.outer(X[i:j], kx)
        ph += np.multiply.outer(Y[i:j], ky)
        ph += c.phase
        out[i:j] = np.cos(ph, out=ph) @ c.amplitude
    return out.reshape(shape)


def elevation_at_ship(components: WaveComponents, t, X, Y, heading_deg=None, x=0.0, y=0.0, frame="ccw"):
    """Elevation history at a point moving with the ship: the reference point follows (X(t), Y(t)) (arrays like t,
    or scalars) and (x, y) is a ship-frame point (forward, starboard), which needs the heading (deg, scalar or
    history) and the frame (see ``body_to_earth``). Scalar x, y: result shaped like t; arrays of points: shape
    (len(t), n_points)."""
    t = np.atleast_1d(_array("t", t))
    if t.ndim != 1:
        raise ValueError("t must be one-dimensional")
    X = np.broadcast_to(_array("X", X), t.shape)
    Y = np.broadcast_to(_array("Y", Y), t.shape)
    x, y = np.broadcast_arrays(_array("x", x), _array("y", y))
    if x.ndim == 0 and x == 0.0 and y == 0.0:
        return elevation(components, X, Y, t)
    if heading_deg is None:
        raise ValueError("heading_deg is needed for a point off the reference point (x, y != 0)")
    psi = np.broadcast_to(_array("heading_deg", heading_deg), t.shape)
    if x.ndim == 0:
        Xp, Yp = body_to_earth(x, y, X, Y, psi, frame)
        return elevation(components, Xp, Yp, t)
    x, y = x.ravel(), y.ravel()
    Xp, Yp = body_to_earth(x[None, :], y[None, :], X[:, None], Y[:, None], psi[:, None], frame)
    return elevation(components, Xp, Yp, t[:, None])


def relative_direction(components: WaveComponents, heading_deg, degrees=True, frame="ccw"):
    """chi_k of every component relative to a ship heading, in (-180, 180] deg (or rad): mu_k - psi0 (frame "ccw",
    default) or psi0 - mu_k (frame "ned", compass angles)."""
    return components.relative_direction(heading_deg, degrees=degrees, frame=frame)


# --------------------------------------------------------------------------------------------------------------
# sea states


class SeaState:
    """Common interface: ``components`` (all components), ``component_gain(t)`` (per-component factor on the
    amplitude at time t, shape t.shape + (n,)), ``elevation(X, Y, t)``, ``elevation_at_ship(...)``.

    Subclasses provide ``_groups()``: a list of (WaveComponents, gain(t)) pairs."""

    def _groups(self):
        raise NotImplementedError

    @property
    def components(self) -> WaveComponents:
        groups = self._groups()
        out = groups[0][0]
        for c, _ in groups[1:]:
            out = out.concatenate(c)
        return out

    def component_gain(self, t):
        t = np.asarray(t, dtype=float)
        return np.concatenate([np.multiply.outer(np.asarray(gain(t), dtype=float), np.ones(len(c)))
                               for c, gain in self._groups()], axis=-1)

    def gain(self, t):
        """The overall gain (ramp) of a single-group sea state."""
        groups = self._groups()
        if len(groups) != 1:
            raise ValueError("gain() is defined for a single sea state; use component_gain() for a cross-fade")
        return groups[0][1](np.asarray(t, dtype=float))

    def elevation(self, X, Y, t):
        X, Y, t = np.broadcast_arrays(_array("X", X), _array("Y", Y), _array("t", t))
        out = np.zeros(X.shape)
        for c, gain in self._groups():
            gt = gain(t)
            m = gt != 0.0
            if np.all(m):
                out += gt * elevation(c, X, Y, t)
            elif np.any(m):
                out[m] += gt[m] * elevation(c, X[m], Y[m], t[m])
        return out

    def elevation_at_ship(self, t, X, Y, heading_deg=None, x=0.0, y=0.0, frame="ccw"):
        t1 = np.atleast_1d(_array("t", t))
        out = None
        for c, gain in self._groups():
            z = elevation_at_ship(c, t1, X, Y, heading_deg, x, y, frame)
            gt = gain(t1)
            z = z * (gt if z.ndim == 1 else gt[:, None])
            out = z if out is None else out + z
        return out

    def relative_direction(self, heading_deg, degrees=True, frame="ccw"):
        return self.components.relative_direction(heading_deg, degrees=degrees, frame=frame)

    @property
    def steady_after(self) -> float:
        """A time after which every component gain is constant (ramps and fades finished)."""
        return -math.inf


class _Ramped(SeaState):
    def _init_ramp(self, t_ramp, t_start):
        self.t_ramp = _real("t_ramp", t_ramp)
        if self.t_ramp < 0.0:
            raise ValueError(f"t_ramp must be >= 0, got {t_ramp!r}")
        self.t_start = _real("t_start", t_start)

    def _ramp(self, t):
        """Switch-on gain: 1 at all times if t_ramp = 0, else ramp(t, t_ramp, t_start)."""
        if self.t_ramp == 0.0:
            return np.ones_like(np.asarray(t, dtype=float))
        return ramp(t, self.t_ramp, self.t_start)

    def _groups(self):
        return [(self._components, self._ramp)]

    @property
    def steady_after(self) -> float:
        return self.t_start + self.t_ramp if self.t_ramp > 0 else -math.inf


class RegularWave(_Ramped):
    """One long-crested regular wave: amplitude [m], period [s], direction_deg (comes from, earth frame,
    counter-clockwise from +X), phase [rad]. Optional switch-on ramp of t_ramp seconds from t_start."""

    def __init__(self, amplitude, period, direction_deg=0.0, phase=0.0, *, g=G, t_ramp=0.0, t_start=0.0):
        a = _real("amplitude", amplitude)
        if a < 0.0:
            raise ValueError(f"amplitude must be >= 0, got {amplitude!r}")
        self.amplitude, self.period = a, _positive("period", period)
        self.direction_deg, self.phase = _real("direction_deg", direction_deg), _real("phase", phase)
        self.omega = 2.0 * math.pi / self.period
        self._components = WaveComponents([a], [self.omega], [math.radians(self.direction_deg)], [self.phase], g=g)
        self._init_ramp(t_ramp, t_start)

    @property
    def wavenumber(self):
        return self.omega**2 / self._components.g

    @property
    def wavelength(self):
        return 2.0 * math.pi / self.wavenumber


_SPECTRA = ("jonswap", "pm")
_DISCRETISATIONS = ("equal_energy", "equal_width")


class IrregularSea(_Ramped):
    """A random-phase realisation of a JONSWAP or Pierson-Moskowitz sea, long- or short-crested.

    spectrum "jonswap" (gamma, default 3.3) or "pm"; hs [m], tp [s]; direction_deg: mean direction the waves come
    from (earth frame). spreading_s=None: long-crested (n_directions must be 1); else cos-2s spreading with
    exponent s and n_directions (default 15) directions per frequency bin.

    Frequency discretisation (docs/theory/waves.md section 4): omega_range (default (0.5, 5) omega_p) is cut into
    N = n_frequencies * n_directions bins, one per component, of equal energy (``discretisation="equal_energy"``,
    default) or equal width ("equal_width"). Every component gets the exact energy of its bin, so
    sum a_k^2/2 = int_range S d omega, and a frequency drawn at random WITHIN its bin with density proportional
    to S (stratified sampling). The frequencies are therefore distinct and incommensurate: the record has no
    repetition period, and the expected autocorrelation equals the target one at every lag; what remains at long
    lags is a random floor of rms ``components.autocorrelation_noise_rms()`` (= 1/sqrt(2 N) for equal energy).
    Short-crested (n_directions > 1): the bins form n_frequencies groups of n_directions consecutive bins; the
    bins of a group take the n_directions equal-probability strata of D in random order, with a direction drawn
    within its stratum, so every group represents the whole spreading function and no two components share a
    frequency.
    Phases uniform on [0, 2 pi); random_amplitudes=True draws Rayleigh amplitudes with E[a^2/2] = bin energy.

    seed: int, SeedSequence or None (fresh entropy); ``self.seed`` holds the entropy, so
    IrregularSea(..., seed=sea.seed) reproduces the same components bit for bit.
    """

    def __init__(self, spectrum="jonswap", *, hs, tp, gamma=None, direction_deg=0.0, spreading_s=None,
                 n_frequencies=200, n_directions=None, seed=None, omega_range=None,
                 discretisation="equal_energy", random_amplitudes=False, g=G, t_ramp=0.0, t_start=0.0):
        if spectrum not in _SPECTRA:
            raise ValueError(f"spectrum must be one of {_SPECTRA}, got {spectrum!r}")
        if discretisation not in _DISCRETISATIONS:
            raise ValueError(f"discretisation must be one of {_DISCRETISATIONS}, got {discretisation!r}")
        self.spectrum, self.discretisation = spectrum, discretisation
        self.hs, self.tp = _positive("hs", hs), _positive("tp", tp)
        if spectrum == "jonswap":
            self.gamma = 3.3 if gamma is None else _gamma(gamma)
        else:
            if gamma is not None and _gamma(gamma) != 1.0:
                raise ValueError(f"gamma is only used with spectrum='jonswap' (pm has gamma = 1), got {gamma!r}")
            self.gamma = 1.0
        self.direction_deg = _real("direction_deg", direction_deg)
        self.n_frequencies = _count("n_frequencies", n_frequencies)
        if spreading_s is None:
            self.spreading_s = None
            self.n_directions = 1 if n_directions is None else _count("n_directions", n_directions)
            if self.n_directions != 1:
                raise ValueError("n_directions > 1 needs spreading_s (a long-crested sea has one direction)")
        else:
            self.spreading_s = _spreading_s(spreading_s)
            self.n_directions = 15 if n_directions is None else _count("n_directions", n_directions)
            if self.n_directions < 2:
                raise ValueError("a short-crested sea (spreading_s given) needs n_directions >= 2")
        self.g = _positive("g", g)
        self.random_amplitudes = bool(random_amplitudes)
        wp = self.omega_peak
        if omega_range is None:
            lo, hi = 0.5 * wp, 5.0 * wp
        else:
            try:
                lo, hi = omega_range
            except (TypeError, ValueError):
                raise ValueError(f"omega_range must be a pair (omega_min, omega_max), got {omega_range!r}") from None
            lo, hi = _positive("omega_range[0]", lo), _positive("omega_range[1]", hi)
            if hi <= lo:
                raise ValueError(f"omega_range must have omega_min < omega_max, got {omega_range!r}")
        self.omega_range = (lo, hi)
        if seed is None:
            ss = np.random.SeedSequence()
        elif isinstance(seed, np.random.SeedSequence):
            ss = seed
        else:
            ss = np.random.SeedSequence(_count("seed", seed, minimum=0))
        self.seed = ss.entropy
        self._init_ramp(t_ramp, t_start)
        self._build(np.random.default_rng(ss))

    # spectrum ----------------------------------------------------------------------------------------------
    @property
    def omega_peak(self):
        return 2.0 * math.pi / self.tp

    def spectral_density(self, omega):
        """S(omega) [m^2 s/rad] of the target (non-directional) spectrum."""
        if self.spectrum == "pm":
            return pierson_moskowitz(omega, self.hs, self.tp)
        return jonswap(omega, self.hs, self.tp, self.gamma)

    def directional_spectrum(self, omega, direction_deg):
        """S(omega) D(mu - mu_mean) [m^2 s/rad^2]; long-crested seas have no density in direction (error)."""
        if self.spreading_s is None:
            raise ValueError("a long-crested sea has no directional density")
        d = np.radians(_array("direction_deg", direction_deg) - self.direction_deg)
        return self.spectral_density(omega) * spreading_cos2s(d, self.spreading_s)

    # discretisation --------------------------------------------------------------------------------------
    def _build(self, rng):
        lo, hi = self.omega_range
        nf, nd = self.n_frequencies, self.n_directions
        nb = nf * nd  # one frequency bin per component
        S = lambda w: float(self.spectral_density(np.array([w]))[0])  # noqa: E731
        pts = [p for p in (self.omega_peak,) if lo < p < hi]
        self.energy_in_range = float(integrate.quad(S, lo, hi, points=pts or None, epsabs=0.0, epsrel=1e-11,
                                                    limit=400)[0])
        self.energy_target = self.hs**2 / 16.0
        # CDF of S on [lo, hi] on a fine grid (trapezoid), for the bin edges and the in-bin sampling
        n_grid = max(20001, 20 * nb + 1)
        w = np.linspace(lo, hi, n_grid)
        s = self.spectral_density(w)
        F = np.concatenate([[0.0], np.cumsum(0.5 * (s[1:] + s[:-1]) * np.diff(w))])
        if F[-1] <= 0.0:
            raise ValueError(f"the spectrum has no energy in omega_range {self.omega_range}")
        F /= F[-1]
        F, idx = np.unique(F, return_index=True)
        w = w[idx]
        if self.discretisation == "equal_energy":
            q_edges = np.linspace(0.0, 1.0, nb + 1)
            self.bin_edges = np.interp(q_edges, F, w)
            self.bin_edges[0], self.bin_edges[-1] = lo, hi
        else:
            self.bin_edges = np.linspace(lo, hi, nb + 1)
            q_edges = np.interp(self.bin_edges, w, F)
            q_edges[0], q_edges[-1] = 0.0, 1.0
        self.bin_energy = self.energy_in_range * np.diff(q_edges)
        # random numbers in a fixed order: frequency jitter, direction jitter, direction order, phases, (amplitudes)
        u_f = rng.random(nb)
        u_d = rng.random(nb)
        order = np.argsort(rng.random((nf, nd)), axis=1).ravel()
        eps = rng.uniform(0.0, 2.0 * math.pi, nb)
        omega = np.interp(q_edges[:-1] + u_f * np.diff(q_edges), F, w)
        omega = np.clip(omega, self.bin_edges[:-1], self.bin_edges[1:])
        e = self.bin_energy.copy()
        if self.random_amplitudes:
            e = e * -np.log1p(-rng.random(nb))  # exponential(1) energy -> Rayleigh amplitude
        amp = np.sqrt(2.0 * e)
        mu0 = math.radians(self.direction_deg)
        if nd == 1:
            mu = np.full(nb, mu0)
        else:
            # the nd consecutive bins of each group take the nd equal-probability strata of D in random order
            mu = mu0 + spreading_ppf((order + u_d) / nd, self.spreading_s)
        self._components = WaveComponents(amp, omega, _wrap(mu), eps, g=self.g)

    # diagnostics -------------------------------------------------------------------------------------------
    @property
    def energy_error(self) -> float:
        """(sum a_k^2/2 - hs^2/16) / (hs^2/16): the energy outside omega_range (and, with random amplitudes, the
        sampling error)."""
        return self._components.energy / self.energy_target - 1.0

    @property
    def equidistant_repetition_time(self) -> float:
        """2 pi / mean bin width: the period with which an equidistant grid of as many frequencies on omega_range
        would repeat (the in-bin random frequencies remove it)."""
        lo, hi = self.omega_range
        return 2.0 * math.pi * self.n_frequencies * self.n_directions / (hi - lo)

    @property
    def coherence_time(self) -> float:
        """2 pi / (widest bin among those holding 90 % of the energy around the peak): up to this lag every
        energetic component's in-bin frequency offset has rotated its phase by less than one cycle."""
        widths = np.diff(self.bin_edges)
        order = np.argsort(-self.bin_energy / widths)
        keep = order[: max(1, int(np.searchsorted(np.cumsum(self.bin_energy[order]), 0.9 * self.bin_energy.sum())) + 1)]
        return 2.0 * math.pi / float(widths[keep].max())


class CrossFade(SeaState):
    """Sea state ``before`` fading into ``after`` over [t_start, t_start + duration] (smooth C^2 ``ramp`` r(t)).

    mode="power" (default): gains cos(pi r/2), sin(pi r/2) - the variance of two independent seas
    w_a^2 m0_a + w_b^2 m0_b passes monotonically from m0_a to m0_b (constant if equal) with no dip;
    mode="linear": gains 1 - r, r (the elevation is an exact blend, but two independent seas of equal hs dip to
    half their variance at mid-fade). Either argument may itself be a CrossFade (chains of sea-state changes);
    the ramps of the two sea states still apply.
    """

    def __init__(self, before: SeaState, after: SeaState, t_start, duration, mode="power"):
        if not isinstance(before, SeaState) or not isinstance(after, SeaState):
            raise TypeError("before and after must be sea states (RegularWave, IrregularSea, CrossFade)")
        if mode not in ("power", "linear"):
            raise ValueError(f"mode must be 'power' or 'linear', got {mode!r}")
        self.before, self.after, self.mode = before, after, mode
        self.t_start, self.duration = _real("t_start", t_start), _positive("duration", duration)

    def weights(self, t):
        """(w_before(t), w_after(t))."""
        r = ramp(t, self.duration, self.t_start)
        if self.mode == "linear":
            return 1.0 - r, r
        return np.cos(0.5 * np.pi * r), np.sin(0.5 * np.pi * r)

    @property
    def steady_after(self) -> float:
        return max(self.before.steady_after, self.after.steady_after, self.t_start + self.duration)

    def _groups(self):
        out = []
        for k, sea in enumerate((self.before, self.after)):
            for c, gain in sea._groups():
                out.append((c, lambda t, g=gain, k=k: g(t) * self.weights(t)[k]))
        return out
