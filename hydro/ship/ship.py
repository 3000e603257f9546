"""The ship: hull, hydrostatics and loading condition in one object, and the built-in ships.

Conventions: see hydro.ship.hull and docs/theory/hull.md.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hydro.section.geometry import GeometryError
from hydro.ship.hull import Hull
from hydro.ship.mass import rigid_body_mass_matrix
from hydro.ship.hydrostatics import Hydrostatics, kxx_from_roll_period, restoring_matrix
from hydro.ship.offsets import read_offsets_csv
from hydro.ship.shipfile import BilgeKeels, ShipFile, ShipFileError, check_bilge_keel_width, read_ship_file


#: built-in ship files (name -> file in hydro/data)
BUILTIN_SHIPS = {"s175": "s175.toml"}
#: the mass of a ship file may differ from the offsets' displacement by at most this factor (a linear model of a
#: ship floating far from its design waterline is no model of it)
MASS_RANGE = (0.5, 2.0)

@dataclass(frozen=True)
class EquilibriumOffset:
    """The static correction that would balance mass and buoyancy (not applied by the linear model).

    sinkage [m, + down] (parallel, about the LCF), pitch [rad, paper axes: + bow up], trim [m, + by the bow:
    draft at FP - draft at AP], volume_excess = mass/rho - volume [m^3].
    """

    volume_excess: float
    sinkage: float
    pitch: float
    trim: float


@dataclass(frozen=True)
class Ship:
    """A ship: hull at the design draft + loading condition. x from midship (+ fwd), z down from the waterline.

    mass [kg]; xg [m from midship]; kg (KG above base) and gm (GM_T = KM_T(offsets) - KG) [m]; zg = draft - KG
    (z down); kxx, kyy, kzz radii of gyration [m]; bilge_keels or None.
    The hydrostatic restoring uses the offsets' buoyancy; the inertia uses ``mass`` (see docs/theory/hull.md).
    """

    name: str
    hull: Hull
    hydrostatics: Hydrostatics
    rho: float
    g: float
    mass: float
    mass_from_displacement: bool
    xg: float
    kg: float
    gm: float
    kxx: float
    kyy: float
    kzz: float
    bilge_keels: BilgeKeels | None
    roll_period: float | None = None
    roll_added_inertia_fraction: float = 0.0
    source: Path | None = None
    reference: dict = field(default_factory=dict)
    manoeuvring: dict | None = None   # the ship file's [manoeuvring] table (ShipFile.manoeuvring)

    @classmethod
    def from_ship_file(cls, sf: ShipFile) -> "Ship":
        offsets = read_offsets_csv(sf.offsets)
        try:
            hull = Hull.from_offsets(offsets, sf.draft, sf.lpp, sf.beam, name=sf.name)
        except GeometryError as exc:
            raise ShipFileError(f"ship file {str(sf.path)!r}: the offsets {str(sf.offsets)!r} at key 'draft' = "
                                f"{sf.draft:g} m give an invalid section ({exc})") from None
        if sf.beam is not None:
            b_off = 2.0 * float(np.max(hull.half_breadths))
            if abs(sf.beam - b_off) > 0.01 * b_off:
                raise ShipFileError(f"ship file {str(sf.path)!r}: key 'beam' = {sf.beam:g} m differs by more than "
                                    f"1 % from the offsets' waterline breadth {b_off:g} m")
        if sf.bilge_keels is not None:
            check_bilge_keel_width(sf.bilge_keels.width, hull.beam, f"ship file {str(sf.path)!r}, [bilge_keels]")
        hs = hull.hydrostatics(rho=sf.rho)
        w = f"ship file {str(sf.path)!r}, [loading]"
        from_disp = isinstance(sf.mass, str)
        mass = hs.displacement if from_disp else float(sf.mass)
        if not MASS_RANGE[0] <= mass / hs.displacement <= MASS_RANGE[1]:
            raise ShipFileError(f"{w}: key 'mass' = {mass:g} kg is {mass / hs.displacement:.3g} x the displacement of "
                                f"the offsets ({hs.displacement:g} kg); a floating ship needs {MASS_RANGE[0]:g} .. "
                                f"{MASS_RANGE[1]:g} x")
        if sf.kg is not None:
            kg = sf.kg
            gm = hs.km_t - kg
            if gm <= 0:
                raise ShipFileError(f"{w}: KG = {kg:g} m gives GM = KM_T - KG = {gm:.3f} m <= 0 (KM_T = "
                                    f"{hs.km_t:.3f} m): the ship is unstable in roll")
        else:
            gm = sf.gm
            kg = hs.km_t - gm
        if sf.roll_period is not None:
            c44 = sf.rho * sf.g * hs.volume * gm
            kxx = kxx_from_roll_period(sf.roll_period, c44, mass, sf.roll_added_inertia_fraction)
        elif sf.kxx is not None:
            kxx = sf.kxx
        else:
            kxx = sf.kxx_over_beam * hull.beam
        kyy = sf.kyy if sf.kyy is not None else sf.kyy_over_lpp * sf.lpp
        kzz = sf.kzz if sf.kzz is not None else sf.kzz_over_lpp * sf.lpp
        x0, x1 = float(hull.x_mid[0]), float(hull.x_mid[-1])
        if not (x0 <= sf.xg <= x1):
            raise ShipFileError(f"{w}: key 'xg' = {sf.xg:g} m lies outside the hull ({x0:g} .. {x1:g} m from midship)")
        return cls(name=sf.name, hull=hull, hydrostatics=hs, rho=sf.rho, g=sf.g, mass=mass,
                   mass_from_displacement=from_disp, xg=sf.xg, kg=kg, gm=gm, kxx=kxx, kyy=kyy, kzz=kzz,
                   bilge_keels=sf.bilge_keels, roll_period=sf.roll_period,
                   roll_added_inertia_fraction=sf.roll_added_inertia_fraction, source=sf.path,
                   reference=sf.reference, manoeuvring=sf.manoeuvring)

    # ---------------------------------------------------------------- derived
    @property
    def lpp(self) -> float:
        return self.hull.lpp

    @property
    def beam(self) -> float:
        return self.hull.beam

    @property
    def draft(self) -> float:
        return self.hull.draft

    @property
    def zg(self) -> float:
        """Centre of gravity below the waterline [m] (z down; negative = above the waterline)."""
        return self.draft - self.kg

    @property
    def gm_l(self) -> float:
        """Longitudinal metacentric height KB + BM_L - KG [m]."""
        hs = self.hydrostatics
        return hs.kb + hs.bm_l - self.kg

    @property
    def inertia(self) -> tuple[float, float, float]:
        """(Ixx, Iyy, Izz) = mass * k^2 [kg m^2] about axes through G."""
        m = self.mass
        return m * self.kxx**2, m * self.kyy**2, m * self.kzz**2

    def mass_matrix(self, x_origin: float | None = None) -> np.ndarray:
        """6x6 rigid-body mass matrix about an origin on the waterline at x_origin (from midship; default xG).

        Paper axes (z down); G at (xg - x_origin, 0, zg). Products of inertia about G are neglected (the parallel-axis
        terms, including I_xz = -m (xg - x_origin) zg, are kept)."""
        x0 = self.xg if x_origin is None else x_origin
        return rigid_body_mass_matrix(self.mass, self.xg - x0, self.zg, self.kxx, self.kyy, self.kzz)

    def restoring_matrix(self, x_origin: float | None = None) -> np.ndarray:
        """6x6 hydrostatic restoring matrix (see ``restoring_matrix``) about x_origin (from midship; default LCB)."""
        hs = self.hydrostatics
        x0 = hs.lcb if x_origin is None else x_origin
        return restoring_matrix(hs, self.kg, x0, self.g)

    def equilibrium_offset(self) -> EquilibriumOffset:
        """Sinkage and trim that would balance the given mass and xG against the offsets' buoyancy (linearised:
        parallel sinkage about the LCF, then trim about the LCF)."""
        hs = self.hydrostatics
        dv = self.mass / self.rho - hs.volume
        sink = dv / hs.awp
        # volume moment still missing after the parallel layer (its centroid is at the LCF); trim about the LCF
        # by theta (bow down) adds theta * I_L(LCF)
        dm = (self.mass / self.rho) * self.xg - hs.volume * hs.lcb - dv * hs.lcf
        theta_bow_down = dm / hs.i_l
        return EquilibriumOffset(volume_excess=dv, sinkage=sink, pitch=-theta_bow_down,
                                 trim=theta_bow_down * self.lpp)


def _builtin_key(name: str) -> str | None:
    k = name.strip().lower().replace("-", "").replace("_", "").replace(" ", "")
    return k if k in BUILTIN_SHIPS else None


def load_ship(name_or_path: str | os.PathLike) -> Ship:
    """Load a built-in ship ("s175", also "S-175") or a ship file (TOML path)."""
    if isinstance(name_or_path, str):
        key = _builtin_key(name_or_path)
        if key is not None:
            from importlib import resources

            res = resources.files("hydro.data") / BUILTIN_SHIPS[key]
            with resources.as_file(res) as p:
                return Ship.from_ship_file(read_ship_file(p))
    p = Path(name_or_path)
    if not p.is_file():
        raise ShipFileError(f"{str(name_or_path)!r} is neither a built-in ship ({', '.join(BUILTIN_SHIPS)}) "
                            "nor an existing ship file")
    return Ship.from_ship_file(read_ship_file(p))
