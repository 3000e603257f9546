"""A ship in waves at zero drift: hull -> section database -> strip theory -> motions (the issue-4 pipeline).

The origin of the ship axes is the LCB on the waterline (the paper's o; x forward, y starboard, z down); the
station positions, G and the restoring matrix are taken relative to it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hydro.ship import Ship
from hydro.strip.motions import MotionResult, RigidBody, solve_motions
from hydro.strip.strip_theory import SectionDatabase, StripModel, StripSections

__all__ = ["Seakeeping", "default_frequency_grid", "ROLL_DAMPING_MODELS"]

ROLL_DAMPING_MODELS = ("ikeda", "critical", "none")


def default_frequency_grid(ship: Ship, n: int = 64, lambda_over_l_min: float = 0.25, fn_max: float = 0.3):
    """Encounter-frequency grid covering head waves down to lambda/L = lambda_over_l_min at Fn = fn_max and the
    slow encounter of long following waves; geometric spacing (the coefficients vary fastest at low frequency)."""
    g, L = ship.g, ship.lpp
    nu = 2 * math.pi / (lambda_over_l_min * L)
    w_max = math.sqrt(g * nu) + nu * fn_max * math.sqrt(g * L)
    return np.geomspace(0.08, 1.05 * w_max, n)


@dataclass
class Seakeeping:
    """Strip-theory seakeeping model of a ship at Froude number fn (zero drift).

    roll_damping: "ikeda" (Ikeda's component method, equivalent-linear at roll amplitude `roll_amplitude`),
    "critical" (a fraction `roll_damping_fraction` of critical damping at the roll natural frequency), or "none".
    """

    ship: Ship
    fn: float
    omegas: np.ndarray | None = None
    roll_damping: str = "ikeda"
    roll_amplitude: float = math.radians(5.0)
    roll_damping_fraction: float = 0.05
    workers: int | None = None
    refine_kxx: bool = True
    drift: bool = False
    database: SectionDatabase | None = None
    scattering_waves: dict | None = None  # scattering problems solved with the database (hydro.strip.kernels)

    def __post_init__(self):
        if not (math.isfinite(self.fn) and -0.5 <= self.fn <= 0.6):
            raise ValueError(f"Froude number fn = {self.fn} is outside -0.5 .. 0.6 (strip theory)")
        if self.roll_damping not in ROLL_DAMPING_MODELS:
            raise ValueError(f"roll_damping must be one of {ROLL_DAMPING_MODELS}, got {self.roll_damping!r}")
        ship = self.ship
        hs = ship.hydrostatics
        self.origin = float(hs.lcb)  # from midship
        x = ship.hull.x_from(self.origin)
        contours = tuple(st.contour for st in ship.hull.stations)
        self.sections = StripSections(x, contours)
        if self.database is not None:  # reuse a database of the same ship (e.g. one per table, for every speed)
            self.omegas = self.database.omegas
            if self.drift and not self.database.drift:
                raise ValueError("Seakeeping(drift=True) needs a database built with drift=True")
        else:
            if self.omegas is None:
                self.omegas = default_frequency_grid(ship)
            self.database = SectionDatabase(self.sections, self.omegas, rho=ship.rho, g=ship.g,
                                            workers=self.workers, drift=self.drift,
                                            scattering_waves=self.scattering_waves)
        self.U = self.fn * math.sqrt(ship.g * ship.lpp)
        self.model = StripModel(self.database, self.U)
        self.C = ship.restoring_matrix(self.origin)[1:, 1:]
        kxx = ship.kxx
        if self.refine_kxx and ship.roll_period is not None:
            kxx = self._kxx_for_roll_period(ship.roll_period)
        self.body = RigidBody(ship.mass, ship.xg - self.origin, ship.zg, kxx, ship.kyy, ship.kzz)

    def _kxx_for_roll_period(self, period: float) -> float:
        """kxx such that the uncoupled roll natural period 2 pi sqrt((Ixx' + A44(w_n))/C44) equals `period`, with
        A44 from the zero-speed strip theory at w_n = 2 pi/period and Ixx' = m (kxx^2 + z_G^2) about the origin."""
        wn = 2 * math.pi / period
        A, _ = StripModel(self.database, 0.0).radiation(np.array([wn]))
        m = self.ship.mass
        ixx_origin = self.C[2, 2] / wn**2 - A[0, 2, 2]
        k2 = ixx_origin / m - self.ship.zg**2
        if k2 <= 0:
            raise ValueError(f"roll period {period} s is too short for this ship: the added inertia A44 alone exceeds "
                             "C44/w_n^2")
        return math.sqrt(k2)

    def roll_natural_frequency(self) -> float:
        """Uncoupled undamped roll natural frequency (fixed point of w^2 = C44/(M44 + A44(w)), zero speed)."""
        from hydro.strip.motions import mass_matrix

        M44 = mass_matrix(self.body)[2, 2]
        w = math.sqrt(self.C[2, 2] / M44)
        m0 = StripModel(self.database, 0.0)
        for _ in range(50):
            A, _ = m0.radiation(np.array([min(max(w, self.omegas[0]), self.omegas[-1])]))
            w_new = math.sqrt(self.C[2, 2] / (M44 + A[0, 2, 2]))
            if abs(w_new - w) < 1e-10:
                break
            w = w_new
        return w

    def viscous_roll_damping(self, omega_e: np.ndarray) -> np.ndarray:
        """Extra (viscous) damping matrices (n, 5, 5) at encounter frequencies omega_e (their magnitude); only B44
        is non-zero."""
        omega_e = np.abs(np.atleast_1d(np.asarray(omega_e, float)))
        n = omega_e.size
        Bv = np.zeros((n, 5, 5))
        if self.roll_damping == "none":
            return Bv
        if self.roll_damping == "critical":
            from hydro.strip.motions import mass_matrix

            wn = self.roll_natural_frequency()
            A, _ = StripModel(self.database, 0.0).radiation(np.array([wn]))
            Bv[:, 2, 2] = 2 * self.roll_damping_fraction * math.sqrt(self.C[2, 2] * (mass_matrix(self.body)[2, 2] + A[0, 2, 2]))
            return Bv
        Bv[:, 2, 2] = self.ikeda_roll_damping(np.atleast_1d(omega_e))
        return Bv

    def _ikeda_inputs(self):
        if getattr(self, "_ikeda_cache", None) is None:
            from hydro.ship.roll_damping import BilgeKeel, RollDampingShip, section_from_contour

            ship, hs = self.ship, self.ship.hydrostatics
            x, w = self.sections.x, self.sections.weights
            secs = [section_from_contour(c, xi, wi) for c, xi, wi in zip(self.sections.contours, x, w)
                    if c is not None and wi > 0]
            bks = ()
            if ship.bilge_keels is not None:
                bk = ship.bilge_keels
                bks = (BilgeKeel(bk.x_start - self.origin, bk.x_end - self.origin, bk.width),)
            rds = RollDampingShip(lpp=ship.lpp, beam=ship.beam, draft=ship.draft, cb=hs.cb, cm=hs.cm, kg=ship.kg,
                                  rho=ship.rho, g=ship.g, volume=hs.volume, bilge_keels=bks)
            self._ikeda_cache = (rds, secs)
        return self._ikeda_cache

    def ikeda_roll_damping(self, omega_e) -> np.ndarray:
        """Viscous roll damping B44 [N m s/rad] by Ikeda's method (friction + eddy + lift + bilge keels; the wave
        part comes from the strip theory), equivalent-linear at the roll amplitude `roll_amplitude`, per omega_e."""
        from hydro.ship.roll_damping import equivalent_linear_damping

        rds, secs = self._ikeda_inputs()
        w = np.atleast_1d(np.asarray(omega_e, float))
        out = np.zeros(w.size)
        cache = {}
        for k, wk in enumerate(w):
            key = round(float(wk), 12)
            if key not in cache:
                cache[key] = equivalent_linear_damping(rds, secs, float(wk), self.roll_amplitude,
                                                       speed=abs(self.U), b44_wave=0.0).total
            out[k] = cache[key]
        return out

    def drift_model(self):
        """The drift-extended strip theory on this model's database (needs drift=True)."""
        from hydro.strip.drift_strip import DriftStripModel

        return DriftStripModel(self.database, self.U, self.body, self.C, B_visc=self.viscous_roll_damping,
                               workers=self.workers)

    def rao(self, omega, chi) -> MotionResult:
        """Motions per unit wave amplitude for wave frequencies omega [rad/s] and directions chi [rad]."""
        return solve_motions(self.model, self.body, self.C, omega, chi, B_visc=self.viscous_roll_damping)
