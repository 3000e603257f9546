"""Hydrostatics of the hull at its waterline, the restoring matrix and the roll radius of gyration from a roll period.

Conventions: see hydro.ship.hull and docs/theory/hull.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hydro.constants import G_STD


@dataclass(frozen=True)
class Hydrostatics:
    """Even-keel hydrostatics. x from midship (+ fwd); heights above the base line (KB, KM); zb below the WL.

    volume [m^3], displacement = rho*volume [kg], awp [m^2], i_t / i_l: waterplane second moments about the centre
    line / about the LCF [m^4], i_l_mid about midship; cb, cw, cm, cp on Lpp, beam, draft.
    """

    rule: str
    rho: float
    lpp: float
    beam: float
    draft: float
    volume: float
    displacement: float
    lcb: float
    kb: float
    zb: float
    awp: float
    lcf: float
    i_t: float
    i_l: float
    i_l_mid: float
    bm_t: float
    bm_l: float
    km_t: float
    km_l: float
    midship_area: float
    cb: float
    cw: float
    cm: float
    cp: float

    @property
    def lcb_ap(self) -> float:
        return self.lcb + 0.5 * self.lpp

    @property
    def lcf_ap(self) -> float:
        return self.lcf + 0.5 * self.lpp

    def as_dict(self) -> dict[str, float]:
        from dataclasses import asdict
        return asdict(self)


def restoring_matrix(hs: Hydrostatics, kg: float, x_origin: float = 0.0, g: float = G_STD) -> np.ndarray:
    """6x6 hydrostatic restoring matrix C (F_hydrostatic = -C eta) in the paper's axes (z down, pitch bow up).

    Index 0..5 = surge, sway, heave, roll, pitch, yaw; the origin is on the waterline at x_origin (given from
    midship, e.g. hs.lcb). Buoyancy-based (mass g = rho g volume assumed, see docs/theory/hull.md):

        C33 = rho g Awp
        C35 = C53 = -rho g Int x' b dx = -rho g Awp (LCF - x_origin)          (b = full breadth, x' = x - x_origin)
        C44 = rho g vol GM_T,  GM_T = KB + BM_T - KG
        C55 = rho g [Int x'^2 b dx + vol (zG - zB)]   (z down: zG - zB = KB - KG)
            = rho g vol GM_L + rho g Awp (LCF - x_origin)^2,  GM_L = KB + BM_L - KG
    """
    rg = hs.rho * g
    dx = hs.lcf - x_origin
    C = np.zeros((6, 6))
    C[2, 2] = rg * hs.awp
    C[2, 4] = C[4, 2] = -rg * hs.awp * dx
    C[3, 3] = rg * hs.volume * (hs.km_t - kg)
    C[4, 4] = rg * (hs.i_l + hs.awp * dx**2 + hs.volume * (hs.kb - kg))
    return C


def kxx_from_roll_period(roll_period: float, c44: float, mass: float, added_inertia_fraction: float = 0.0) -> float:
    """Roll radius of gyration from the natural roll period T = 2 pi sqrt((Ixx + A44) / C44), A44 = a Ixx:
    kxx = T/(2 pi) sqrt(C44 / (mass (1 + a)))."""
    if not (roll_period > 0 and c44 > 0 and mass > 0 and added_inertia_fraction >= 0):
        raise ValueError("kxx_from_roll_period needs roll_period > 0, C44 > 0, mass > 0, added_inertia_fraction >= 0")
    return roll_period / (2 * math.pi) * math.sqrt(c44 / (mass * (1.0 + added_inertia_fraction)))
