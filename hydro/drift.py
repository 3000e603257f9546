"""The drift angle beta0 and what follows from it: the lateral velocity V0, the drift parameter tau and the
encounter frequency (paper eqs. 1-4; docs/theory/drift_strip.md).

Conventions (the paper's, eq. 3): the ship sails at speed U along x and drifts with V0 = -U beta0 along y
(starboard); beta0 < 0 is a drift to starboard, which in beam waves from port (chi = 90 deg) is downwave.
tau = V0 omega_e0 / g (eq. 1) is the expansion parameter of the O(tau) problem, omega_e0 = omega + nu U cos chi the
encounter frequency without drift (eq. 4, psi0 = 0) and omega_e = omega_e0 + nu0 V0, nu0 = -nu sin chi, the true
encounter frequency of the drifting ship (the waves' phase seen from a point moving with (U, V0)).

One name per quantity across the code: ``beta0_deg`` for the angle in degrees (the CLI's ``--drift``), ``beta0``
in radians, ``V0`` for the lateral velocity, ``tau`` for the drift parameter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Drift", "DriftRangeError", "encounter_frequency", "true_encounter_frequency", "lateral_velocity",
           "FIRST_ORDER_LIMIT_DEG"]

FIRST_ORDER_LIMIT_DEG = 20.0
"""The largest |beta0| any first-order (O(tau)) drift result is offered at, whatever range a table claims."""


class DriftRangeError(ValueError):
    """A drift angle that is not a finite number or lies outside the range a result is valid for."""


def encounter_frequency(omega, nu, U, chi):
    """omega_e0 = omega + nu U cos chi (eq. 4 with psi0 = 0; chi [rad], 0 = head waves, 90 deg from port).

    Signed: in following seas a ship faster than the waves' phase velocity along its course (U |cos chi| > omega/nu)
    overtakes them and omega_e0 < 0; the elevation at the ship is then a cos(|omega_e0| t - eps): the physical
    encounter frequency is |omega_e0| and every complex amplitude is conjugated (docs/theory/strip_theory.md,
    "Following seas"). omega_e0 = 0 is a wave that moves with the ship."""
    return (np.asarray(omega, dtype=float) + np.asarray(nu, dtype=float) * float(U)
            * np.cos(np.asarray(chi, dtype=float)))


def lateral_velocity(beta0_deg, U):
    """V0 = -U beta0 (eq. 3), beta0 in degrees (array or scalar)."""
    return -float(U) * np.radians(beta0_deg)


def true_encounter_frequency(omega, nu, U, chi, V0):
    """omega_e = omega_e0 + nu0 V0 with nu0 = -nu sin chi: the encounter frequency of a ship moving with (U, V0)."""
    return encounter_frequency(omega, nu, U, chi) - np.asarray(nu, float) * np.sin(np.asarray(chi, float)) * V0


@dataclass(frozen=True)
class Drift:
    """The drift angle beta0 [deg] (the paper's sign: V0 = -U beta0, beta0 < 0 drifting to starboard, downwave in
    beam seas from port). Construct with ``Drift.checked`` where the value comes from a user or a table's range."""

    beta0_deg: float = 0.0

    def __post_init__(self):
        v = self.beta0_deg
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
            raise DriftRangeError(f"drift angle beta0 must be a number of degrees, got {v!r}")
        if not math.isfinite(float(v)):
            raise DriftRangeError(f"drift angle beta0 must be finite, got {v!r}")
        object.__setattr__(self, "beta0_deg", float(v))

    @classmethod
    def checked(cls, beta0_deg, limits_deg=(-FIRST_ORDER_LIMIT_DEG, FIRST_ORDER_LIMIT_DEG),
                source: str = "first-order drift theory") -> "Drift":
        """A Drift if beta0_deg is finite and within limits_deg = (lo, hi) [deg]; else DriftRangeError naming the
        value, the range and where the range comes from (`source`, e.g. "the table 'x.npz'")."""
        d = cls(beta0_deg)
        lo, hi = (float(v) for v in limits_deg)
        if not (lo - 1e-9 <= d.beta0_deg <= hi + 1e-9):
            raise DriftRangeError(f"drift angle beta0 = {d.beta0_deg:g} deg is outside {lo:g} .. {hi:g} deg "
                                  f"({source})")
        return d

    @property
    def beta0(self) -> float:
        """beta0 [rad]."""
        return math.radians(self.beta0_deg)

    def lateral_velocity(self, U: float) -> float:
        """V0 = -U beta0 [m/s] (eq. 3)."""
        return -float(U) * self.beta0

    def tau(self, omega_e0, U: float, g: float):
        """tau = V0 omega_e0 / g (eq. 1), element-wise for an array of omega_e0 (signed)."""
        return self.lateral_velocity(U) * np.asarray(omega_e0, float) / float(g)

    def encounter_frequency(self, omega, nu, U, chi):
        """The true encounter frequency omega_e = omega_e0 + nu0 V0 of the drifting ship."""
        return true_encounter_frequency(omega, nu, U, chi, self.lateral_velocity(U))


def table_drift_range_deg(beta0_deg_values) -> tuple[float, float]:
    """The drift range a table of the O(tau) parts serves: its largest |beta0| mirrored (the tau-linear parts serve
    both signs), at least 5 deg, at most FIRST_ORDER_LIMIT_DEG."""
    b = np.abs(np.asarray(beta0_deg_values, float))
    lim = float(min(FIRST_ORDER_LIMIT_DEG, max(5.0, b.max() if b.size else 0.0)))
    return -lim, lim
