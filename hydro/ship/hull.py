"""Hull: wetted section contours at a waterline and the integrals over them.

Conventions (the seed paper's; see docs/theory/hull.md)
-------------------------------------------------------
* Ship axes: x forward, y to starboard, z **downward**, origin on the calm waterline (right-handed).
  Rotations follow the right-hand rule about these axes: roll eta4 > 0 = starboard down, pitch eta5 > 0 =
  **bow up** (a point at x moves by -x * eta5 along z, i.e. upward for x > 0), yaw eta6 > 0 = bow to starboard.
* Offsets: station positions x are measured from the aft perpendicular (AP), positive forward; heights z_base
  above the base line (keel line), half-breadths y >= 0. Each station is a polyline ordered keel -> up.
* Longitudinal positions of the hull object are given **from the AP** (``x_ap``) and **from midship**
  (``x_mid = x_ap - Lpp/2``); every result quantity (LCB, LCF, xG, restoring coefficients) is given from
  midship unless its name says otherwise. The strip-theory code chooses its own origin (e.g. the LCB) by
  subtracting it: ``hull.x_from(origin)`` and ``restoring_matrix(..., x_origin=...)``.
* Section contours for the 2D solver: (y, z) with z downward from the waterline, the starboard half contour from
  the keel (y = 0) to the waterline (``hydro.section.geometry.SectionContour`` with ``symmetric=True``).
* Units: SI (m, kg, s, N).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hydro.constants import RHO_SEA
from hydro.section.geometry import GeometryError, SectionContour
from hydro.ship.hydrostatics import Hydrostatics, restoring_matrix  # noqa: F401  (restoring_matrix: re-exported)
from hydro.ship.offsets import Offsets, _find_station, _fmt_station


@dataclass(frozen=True)
class HullStation:
    """One station of the hull at the given draft.

    number/label: station number; x_ap, x_mid: position from the AP and from midship [m, + fwd];
    immersion: draft at the station = draft - lowest offset point [m] (0 if the keel point is above the waterline);
    area: submerged section area (both sides) [m^2]; half_breadth: waterline half-breadth [m];
    centroid_z: depth of the area centroid below the waterline [m] (0 when area = 0);
    status: "wet", "barely_wet" (immersion below the threshold: no contour, exact area kept in the
    hydrostatics), "dry" (keel at or above the waterline), "zero_breadth" (immersed but no breadth);
    contour: the SectionContour (z down, half contour keel -> waterline) or None;
    waterline_widened: True if the contour's waterline point was moved out to the minimum waterline half-breadth
    (the hydrostatics keep the true value).
    """

    number: float
    x_ap: float
    x_mid: float
    immersion: float
    area: float
    half_breadth: float
    centroid_z: float
    status: str
    contour: SectionContour | None
    waterline_widened: bool = False

    @property
    def label(self) -> str:
        return _fmt_station(self.number)

    @property
    def wet(self) -> bool:
        return self.contour is not None

    def x_from(self, origin: float) -> float:
        """x of the station from an origin given from midship [m, + fwd]."""
        return self.x_mid - origin


def _half_polygon_area_centroid(y: np.ndarray, zd: np.ndarray) -> tuple[float, float]:
    """Area of the half section (keel->waterline polyline closed along the waterline and the centre line) and
    the depth of its centroid (z down)."""
    py = np.r_[0.0, y, 0.0]
    pz = np.r_[zd[0], zd, 0.0]
    cr = py[:-1] * pz[1:] - py[1:] * pz[:-1]
    cr = np.r_[cr, py[-1] * pz[0] - py[0] * pz[-1]]
    a = 0.5 * np.sum(cr)
    if abs(a) <= 1e-300:
        return 0.0, 0.0
    pzc = np.r_[pz, pz[0]]
    cz = np.sum((pzc[:-1] + pzc[1:]) * cr) / (6.0 * a)
    return abs(float(a)), float(cz)


@dataclass(frozen=True)
class Hull:
    """The wetted hull at an even-keel draft: one HullStation per offsets station (aft -> fwd).

    Build with ``Hull.from_offsets``. Positions: ``x_ap`` from the AP, ``x_mid`` from midship (+ fwd).
    """

    name: str
    lpp: float
    beam: float
    draft: float
    stations: tuple[HullStation, ...]
    offsets: Offsets
    barely_wet_depth: float
    min_waterline_half_breadth: float

    # ---------------------------------------------------------------- construction
    @classmethod
    def from_offsets(cls, offsets: Offsets, draft: float, lpp: float, beam: float | None = None, *,
                     name: str = "hull", barely_wet_fraction: float = 1e-3,
                     min_waterline_half_breadth_fraction: float = 1e-3) -> "Hull":
        """Clip every station at z_base = draft and build its wetted half contour (z_down = draft - z_base).

        barely_wet_fraction: stations immersed less than this fraction of the draft get no contour (status
        "barely_wet"); their (tiny) area and waterline breadth stay in the hydrostatics.
        min_waterline_half_breadth_fraction: a wet contour whose waterline half-breadth is below this fraction of
        B/2 gets its waterline point moved out to that value (SectionContour needs a positive waterline
        breadth); a wet station with no breadth anywhere gets no contour (status "zero_breadth").
        beam: moulded beam for the form coefficients; default 2 x the largest waterline half-breadth.

        Raises GeometryError naming the station for a draft above a station's highest offset point, or a
        contour that SectionContour rejects; and for an x_from_midship column inconsistent with lpp.
        """
        for nm, v in (("draft", draft), ("lpp", lpp)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise GeometryError(f"{name}: {nm} must be a positive number, got {v!r}")
        if beam is not None and not (math.isfinite(beam) and beam > 0):
            raise GeometryError(f"{name}: beam must be a positive number, got {beam!r}")
        draft = float(draft)
        lpp = float(lpp)
        thr = barely_wet_fraction * draft
        raw = []
        for st in offsets.stations:
            where = f"{offsets.source}, station {st.label}"
            x_mid = st.x_ap - 0.5 * lpp
            if st.x_mid_file is not None and abs(st.x_mid_file - x_mid) > 1e-4 * lpp:
                raise GeometryError(f"{where}: x_from_midship = {st.x_mid_file:g} m in the file but "
                                    f"x_from_AP - Lpp/2 = {x_mid:g} m with Lpp = {lpp:g} m (wrong Lpp?)")
            z, y = st.z, st.y
            if z[-1] < draft - 1e-9 * draft:
                raise GeometryError(f"{where}: the draft {draft:g} m is above the station's highest offset point "
                                    f"(z = {z[-1]:g} m above base); extend the offsets above the waterline")
            immersion = max(0.0, draft - float(z[0]))
            if immersion <= 0.0:
                raw.append((st, x_mid, 0.0, None, None))
                continue
            k = int(np.searchsorted(z, draft, side="left"))  # first point with z >= draft
            if abs(z[k] - draft) <= 1e-12 * draft:
                y_wl = float(y[k])
            else:
                t = (draft - z[k - 1]) / (z[k] - z[k - 1])
                y_wl = float(y[k - 1] + t * (y[k] - y[k - 1]))
            yy = np.r_[y[:k], y_wl]
            zd = draft - np.r_[z[:k], draft]
            zd[-1] = 0.0
            if yy[0] > 0.0:  # lowest point off the centre line: close the section at the same depth
                yy = np.r_[0.0, yy]
                zd = np.r_[zd[0], zd]
            raw.append((st, x_mid, immersion, yy, zd))
        b_max = max((float(r[3][-1]) for r in raw if r[3] is not None), default=0.0)
        if beam is None:
            if b_max <= 0:
                raise GeometryError(f"{name}: no station has a waterline breadth at draft {draft:g} m")
            beam = 2.0 * b_max
        b_min = min_waterline_half_breadth_fraction * 0.5 * beam
        stations = []
        for st, x_mid, immersion, yy, zd in raw:
            if yy is None:
                stations.append(HullStation(st.number, st.x_ap, x_mid, 0.0, 0.0, 0.0, 0.0, "dry", None))
                continue
            area_half, cz = _half_polygon_area_centroid(yy, zd)
            area = 2.0 * area_half
            y_wl = float(yy[-1])
            contour = None
            widened = False
            if immersion < thr:
                status = "barely_wet"
            elif np.max(yy) < b_min:
                status = "zero_breadth"
            else:
                status = "wet"
                cy, cz_c = yy.copy(), zd.copy()
                # drop a zero-thickness centre-line fin (several leading points on y = 0): keep the upper one
                lead = np.flatnonzero(cy > 0.0)
                first_off = int(lead[0]) if lead.size else len(cy)
                if first_off > 1:
                    cy, cz_c = cy[first_off - 1:], cz_c[first_off - 1:]
                if cy[-1] < b_min:
                    cy[-1] = b_min
                    widened = True
                if cy.size == 2:  # a V section (keel -> waterline point): SectionContour needs 3 points
                    cy = np.r_[cy[0], 0.5 * (cy[0] + cy[1]), cy[1]]
                    cz_c = np.r_[cz_c[0], 0.5 * (cz_c[0] + cz_c[1]), cz_c[1]]
                contour = SectionContour(cy, cz_c, symmetric=True, name=f"station {st.label}")
            stations.append(HullStation(st.number, st.x_ap, x_mid, immersion, area, y_wl, cz, status, contour,
                                        widened))
        return cls(name=name, lpp=lpp, beam=float(beam), draft=draft, stations=tuple(stations), offsets=offsets,
                   barely_wet_depth=thr, min_waterline_half_breadth=b_min)

    # ---------------------------------------------------------------- access
    @property
    def x_ap(self) -> np.ndarray:
        """Station positions from the AP [m, + fwd]."""
        return np.array([s.x_ap for s in self.stations])

    @property
    def x_mid(self) -> np.ndarray:
        """Station positions from midship (Lpp/2) [m, + fwd]."""
        return np.array([s.x_mid for s in self.stations])

    def x_from(self, origin: float) -> np.ndarray:
        """Station positions from an origin given from midship (e.g. the LCB) [m, + fwd]."""
        return self.x_mid - origin

    @property
    def areas(self) -> np.ndarray:
        return np.array([s.area for s in self.stations])

    @property
    def half_breadths(self) -> np.ndarray:
        """Waterline half-breadths [m] (true values, also for barely-wet and widened stations)."""
        return np.array([s.half_breadth for s in self.stations])

    @property
    def immersions(self) -> np.ndarray:
        return np.array([s.immersion for s in self.stations])

    def station(self, number: float) -> HullStation:
        return _find_station(self.stations, number, self.name)

    def wet_stations(self) -> list[HullStation]:
        """Stations with a contour for the 2D solver (aft -> fwd)."""
        return [s for s in self.stations if s.contour is not None]

    # ---------------------------------------------------------------- hydrostatics
    def hydrostatics(self, rho: float = RHO_SEA, rule: str = "trapezoid") -> "Hydrostatics":
        """Even-keel hydrostatics by integration over the stations of the polygon section areas.

        rule: "trapezoid" (as the reference codes) or "simpson" (scipy's composite Simpson for uneven spacing).
        All x from midship.
        """
        if rule == "trapezoid":
            integ = getattr(np, "trapezoid", None) or np.trapz  # numpy < 2 has only trapz
        elif rule == "simpson":
            from scipy.integrate import simpson as integ
        else:
            raise ValueError(f"rule must be 'trapezoid' or 'simpson', got {rule!r}")
        x = self.x_mid
        A = self.areas
        b = self.half_breadths
        zc = np.array([s.centroid_z for s in self.stations])

        def I(f):
            return float(integ(f, x=x))

        vol = I(A)
        if vol <= 0:
            raise GeometryError(f"{self.name}: no submerged volume at draft {self.draft:g} m")
        lcb = I(A * x) / vol
        zb = I(A * zc) / vol
        awp = I(2 * b)
        lcf = I(2 * b * x) / awp
        i_t = I(2.0 / 3.0 * b**3)
        i_l_mid = I(2 * b * x**2)
        i_l = i_l_mid - awp * lcf**2
        kb = self.draft - zb
        bm_t = i_t / vol
        bm_l = i_l / vol
        am = float(np.interp(0.0, x, A))
        L, B, T = self.lpp, self.beam, self.draft
        return Hydrostatics(
            rule=rule, rho=rho, lpp=L, beam=B, draft=T, volume=vol, displacement=rho * vol, lcb=lcb, kb=kb,
            zb=zb, awp=awp, lcf=lcf, i_t=i_t, i_l=i_l, i_l_mid=i_l_mid, bm_t=bm_t, bm_l=bm_l,
            km_t=kb + bm_t, km_l=kb + bm_l, midship_area=am, cb=vol / (L * B * T), cw=awp / (L * B),
            cm=am / (B * T), cp=vol / (am * L))
