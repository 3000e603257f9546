"""Hull: station offsets, wetted section contours, hydrostatics, restoring coefficients and the ship file.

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
  the keel (y = 0) to the waterline (``hydro.geometry.SectionContour`` with ``symmetric=True``).
* Units: SI (m, kg, s, N).
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hydro.geometry import GeometryError, SectionContour

__all__ = [
    "GeometryError",
    "ShipFileError",
    "OffsetStation",
    "Offsets",
    "read_offsets_csv",
    "HullStation",
    "Hull",
    "Hydrostatics",
    "restoring_matrix",
    "kxx_from_roll_period",
    "BilgeKeels",
    "ShipFile",
    "Ship",
    "EquilibriumOffset",
    "read_ship_file",
    "load_ship",
    "BUILTIN_SHIPS",
]

RHO_SEA = 1025.0
G_STD = 9.81

#: built-in ship files (name -> file in hydro/data)
BUILTIN_SHIPS = {"s175": "s175.toml"}


class ShipFileError(ValueError):
    """A ship definition (TOML) file that is missing, malformed or inconsistent; the message names the key."""


def _find_station(stations, number: float, owner: str):
    """The station of a list with this station number (to 1e-9); KeyError naming the owner otherwise."""
    for st in stations:
        if abs(st.number - number) < 1e-9:
            return st
    raise KeyError(f"{owner}: no station {_fmt_station(number)}")


def _fmt_station(number: float) -> str:
    """Station label used in messages: 19.5, -0.38, 3 (as in the offsets file, without trailing zeros)."""
    s = f"{number:.4f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


# ============================================================================================ offsets
@dataclass(frozen=True)
class OffsetStation:
    """One station of an offsets table.

    number: station number (0 = AP, 20 = FP for a 20-station ship); x_ap: position from the AP [m, + fwd];
    z: heights above the base line [m], non-decreasing (keel first); y: half-breadths [m], >= 0;
    x_mid_file: the file's x-from-midship column if present (checked against Lpp by Hull.from_offsets).
    """

    number: float
    x_ap: float
    z: np.ndarray
    y: np.ndarray
    x_mid_file: float | None = None

    @property
    def label(self) -> str:
        return _fmt_station(self.number)


@dataclass(frozen=True)
class Offsets:
    """A validated offsets table: stations in increasing x (from the AP)."""

    stations: tuple[OffsetStation, ...]
    source: str = "offsets"

    def __len__(self) -> int:
        return len(self.stations)

    @property
    def x_ap(self) -> np.ndarray:
        return np.array([s.x_ap for s in self.stations])

    @property
    def numbers(self) -> np.ndarray:
        return np.array([s.number for s in self.stations])

    def station(self, number: float) -> OffsetStation:
        return _find_station(self.stations, number, self.source)


# column aliases (header names are normalised: lower case, text from '(' on dropped, spaces -> '_')
_COLS = {
    "station": ("station_no", "station", "station_number"),
    "x": ("x_from_ap_m", "x_from_ap", "x"),
    "x_mid": ("x_from_midship_m", "x_from_midship"),
    "point": ("point_index", "point"),
    "z": ("z_above_base_m", "z_above_base", "z"),
    "y": ("half_breadth_m", "half_breadth", "y"),
}


def _norm_header(h: str) -> str:
    h = h.strip().lower()
    if "(" in h:
        h = h[: h.index("(")]
    return h.strip().replace(" ", "_")


def read_offsets_csv(path: str | os.PathLike) -> Offsets:
    """Read and validate an offsets table (CSV).

    Accepted headers: the S-175 file's ``station_no(0=AP,20=FP), x_from_AP_m(+fwd), x_from_midship_m(+fwd),
    point_index, z_above_base_m, half_breadth_m`` or the simple ``station, x, z, half_breadth`` (x from the AP).
    Lines starting with '#' and blank lines are ignored. Rows of a station are contiguous, keel first.

    Raises GeometryError naming the station (and the line) for: unparsable numbers, NaN/inf, a negative
    half-breadth, a section that returns to / crosses the centre line, points not ordered keel -> up,
    duplicate stations, stations out of order (x not increasing), fewer than 2 points; and naming the file
    for a missing/unreadable file or a bad header.
    """
    path = os.fspath(path)
    src = f"offsets file {path!r}"
    if not os.path.isfile(path):
        raise GeometryError(f"{src} does not exist")
    try:
        with open(path, encoding="utf-8", newline="") as fh:
            lines = [(k + 1, ln) for k, ln in enumerate(fh) if ln.strip() and not ln.lstrip().startswith("#")]
    except (OSError, UnicodeDecodeError) as exc:
        raise GeometryError(f"{src} cannot be read: {exc}") from exc
    if not lines:
        raise GeometryError(f"{src} is empty")
    rows = list(csv.reader([ln for _, ln in lines]))
    header = [_norm_header(h) for h in rows[0]]
    col: dict[str, int] = {}
    for key, names in _COLS.items():
        for nm in names:
            if nm in header:
                col[key] = header.index(nm)
                break
    missing = [k for k in ("station", "x", "z", "y") if k not in col]
    if missing:
        raise GeometryError(f"{src}: header {rows[0]!r} lacks the column(s) {missing}; expected "
                            "'station_no, x_from_AP_m, [x_from_midship_m, point_index,] z_above_base_m, "
                            "half_breadth_m' or 'station, x, z, half_breadth'")

    # ---- parse rows
    parsed = []  # (line, station, x, x_mid, point, z, y)
    for (lineno, _), row in zip(lines[1:], rows[1:]):
        raw_st = row[col["station"]].strip() if col["station"] < len(row) else ""
        try:
            st = float(raw_st)
        except ValueError:
            raise GeometryError(f"{src}, line {lineno}: station number {raw_st!r} is not a number") from None
        where = f"{src}, station {_fmt_station(st)} (line {lineno})"
        if not math.isfinite(st):
            raise GeometryError(f"{where}: the station number is not finite")
        vals = {}
        for key in ("x", "x_mid", "point", "z", "y"):
            if key not in col:
                continue
            if col[key] >= len(row):
                raise GeometryError(f"{where}: the row has no {key!r} column ({len(row)} fields)")
            txt = row[col[key]].strip()
            try:
                v = float(txt)
            except ValueError:
                raise GeometryError(f"{where}: {rows[0][col[key]].strip()!r} = {txt!r} is not a number") from None
            if not math.isfinite(v):
                raise GeometryError(f"{where}: {rows[0][col[key]].strip()!r} is {txt} (NaN or inf)")
            vals[key] = v
        if vals["y"] < 0.0:
            raise GeometryError(f"{where}: negative half-breadth {vals['y']:g} m at z = {vals['z']:g} m "
                                "(half-breadths must be >= 0; the section would cross the centre line)")
        parsed.append((lineno, st, vals["x"], vals.get("x_mid"), vals.get("point"), vals["z"], vals["y"]))
    if not parsed:
        raise GeometryError(f"{src} has a header but no offset points")

    # ---- group into stations (a new block starts when the station number changes or point_index restarts)
    blocks: list[list[tuple]] = []
    for r in parsed:
        if blocks:
            prev = blocks[-1][-1]
            same = r[1] == prev[1]
            restart = r[4] is not None and prev[4] is not None and r[4] <= prev[4]
            if same and not restart:
                blocks[-1].append(r)
                continue
        blocks.append([r])
    seen: dict[float, int] = {}
    stations: list[OffsetStation] = []
    for blk in blocks:
        st = blk[0][1]
        lab = _fmt_station(st)
        where = f"{src}, station {lab}"
        if st in seen:
            raise GeometryError(f"{where}: duplicate station (lines {seen[st]} and {blk[0][0]} both start "
                                f"station {lab})")
        seen[st] = blk[0][0]
        xs = np.array([r[2] for r in blk])
        if np.ptp(xs) > 1e-6 * (1.0 + np.max(np.abs(xs))):
            raise GeometryError(f"{where}: x varies within the station ({xs.min():g} .. {xs.max():g} m)")
        pts = [r[4] for r in blk]
        if pts[0] is not None:
            expect = np.arange(len(pts))
            if not np.allclose(pts, expect):
                raise GeometryError(f"{where}: point_index runs {[int(p) for p in pts]}, expected 0..{len(pts) - 1}")
        z = np.array([r[5] for r in blk])
        y = np.array([r[6] for r in blk])
        if z.size < 2:
            raise GeometryError(f"{where}: needs at least 2 points, got {z.size}")
        dz = np.diff(z)
        if np.any(dz < 0):
            k = int(np.flatnonzero(dz < 0)[0]) + 1
            raise GeometryError(f"{where}: points are not ordered keel -> up: point {k} (line {blk[k][0]}) has "
                                f"z = {z[k]:g} m below the previous point's {z[k - 1]:g} m")
        # touching / crossing the centre line between points off the centre line
        scale = max(np.max(y), 1e-300)
        on_cl = y <= 1e-9 * scale
        off = np.flatnonzero(~on_cl)
        if off.size:
            inner = np.flatnonzero(on_cl[off[0]:off[-1] + 1]) + off[0]
            if inner.size:
                k = int(inner[0])
                raise GeometryError(f"{where}: the section returns to the centre line at point {k} (line "
                                    f"{blk[k][0]}, z = {z[k]:g} m) between points off it: a half-breadth "
                                    "polyline must not touch or cross the centre line (y = 0) except at its ends")
        xm = blk[0][3]
        stations.append(OffsetStation(number=st, x_ap=float(xs[0]), z=z, y=y, x_mid_file=xm))
    for a, b in zip(stations[:-1], stations[1:]):
        if abs(b.x_ap - a.x_ap) <= 1e-9 * (1.0 + abs(a.x_ap)):
            raise GeometryError(f"{src}, station {b.label}: duplicate station position x = {b.x_ap:g} m "
                                f"(same as station {a.label})")
        if b.x_ap < a.x_ap:
            raise GeometryError(f"{src}, station {b.label}: stations out of order: x = {b.x_ap:g} m from the AP "
                                f"is aft of the previous station {a.label} (x = {a.x_ap:g} m); x must increase")
        if b.number < a.number:
            raise GeometryError(f"{src}, station {b.label}: stations out of order: station number decreases "
                                f"after station {a.label}")
    return Offsets(stations=tuple(stations), source=src)


# ============================================================================================ hull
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


# ============================================================================================ ship file
@dataclass(frozen=True)
class BilgeKeels:
    """A pair of bilge keels (one each side). width: radial height of the keel [m]; x_start < x_end from midship
    [m, + fwd]."""

    width: float
    x_start: float
    x_end: float

    @property
    def length(self) -> float:
        return self.x_end - self.x_start

    @property
    def x_centre(self) -> float:
        return 0.5 * (self.x_start + self.x_end)


_TOP_KEYS = {"name", "description", "offsets", "lpp", "beam", "draft", "rho", "g", "loading", "bilge_keels",
             "reference"}
_LOADING_KEYS = {"mass", "xg", "KG", "GM", "kxx", "kxx_over_beam", "roll_period", "roll_added_inertia_fraction",
                 "kyy", "kyy_over_lpp", "kzz", "kzz_over_lpp"}
_BK_KEYS = {"width", "x_start", "x_end", "x_centre", "length"}


@dataclass(frozen=True)
class ShipFile:
    """The validated contents of a ship file (see docs/theory/hull.md for the schema). Optional values are None.

    Exactly one of kg/gm, one of kxx/kxx_over_beam/roll_period, one of kyy/kyy_over_lpp, one of kzz/kzz_over_lpp
    is set; mass is a number [kg] or the string "from displacement".
    """

    path: Path
    name: str
    offsets: Path
    lpp: float
    draft: float
    beam: float | None
    rho: float
    g: float
    mass: float | str
    xg: float
    kg: float | None
    gm: float | None
    kxx: float | None
    kxx_over_beam: float | None
    roll_period: float | None
    roll_added_inertia_fraction: float
    kyy: float | None
    kyy_over_lpp: float | None
    kzz: float | None
    kzz_over_lpp: float | None
    bilge_keels: BilgeKeels | None
    description: str = ""
    reference: dict = field(default_factory=dict)


def _num(tab: dict, key: str, where: str, *, required: bool = True, positive: bool = False,
         nonneg: bool = False, default: float | None = None) -> float | None:
    if key not in tab:
        if required:
            raise ShipFileError(f"{where}: missing key {key!r}")
        return default
    v = tab[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ShipFileError(f"{where}: key {key!r} must be a number, got {type(v).__name__} {v!r}")
    v = float(v)
    if not math.isfinite(v):
        raise ShipFileError(f"{where}: key {key!r} is {v} (must be a finite number)")
    if positive and v <= 0:
        raise ShipFileError(f"{where}: key {key!r} must be positive, got {v:g}")
    if nonneg and v < 0:
        raise ShipFileError(f"{where}: key {key!r} must not be negative, got {v:g}")
    return v


def _one_of(tab: dict, keys: tuple[str, ...], where: str) -> str:
    given = [k for k in keys if k in tab]
    if len(given) != 1:
        what = "both" if len(keys) == 2 else "more than one of"
        if not given:
            raise ShipFileError(f"{where}: missing key: give exactly one of {', '.join(map(repr, keys))}")
        raise ShipFileError(f"{where}: {what} {', '.join(map(repr, given))} given; give exactly one of "
                            f"{', '.join(map(repr, keys))}")
    return given[0]


def _check_keys(tab: dict, allowed: set[str], where: str):
    unknown = sorted(set(tab) - allowed)
    if unknown:
        raise ShipFileError(f"{where}: unknown key(s) {unknown}; allowed: {sorted(allowed)}")


def _load_toml(path: Path) -> dict:
    try:
        import tomllib
    except ImportError:  # Python 3.10
        try:
            import tomli as tomllib  # type: ignore[no-redef]
        except ImportError as exc:
            raise ShipFileError("reading ship files needs Python >= 3.11 (tomllib) or the 'tomli' package") from exc
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ShipFileError(f"ship file {str(path)!r} is not valid TOML: {exc}") from exc
    except OSError as exc:
        raise ShipFileError(f"ship file {str(path)!r} cannot be read: {exc}") from exc


def read_ship_file(path: str | os.PathLike) -> ShipFile:
    """Read and validate a ship file (TOML). Errors (ShipFileError) name the file and the key."""
    path = Path(path)
    if not path.is_file():
        raise ShipFileError(f"ship file {str(path)!r} does not exist")
    d = _load_toml(path)
    w = f"ship file {str(path)!r}"
    _check_keys(d, _TOP_KEYS, w)
    for key in ("name", "offsets"):
        if key not in d:
            raise ShipFileError(f"{w}: missing key {key!r}")
        if not isinstance(d[key], str) or not d[key].strip():
            raise ShipFileError(f"{w}: key {key!r} must be a non-empty string, got {d[key]!r}")
    desc = d.get("description", "")
    if not isinstance(desc, str):
        raise ShipFileError(f"{w}: key 'description' must be a string")
    offsets = Path(d["offsets"])
    if not offsets.is_absolute():
        offsets = path.parent / offsets
    if not offsets.is_file():
        raise ShipFileError(f"{w}: key 'offsets': file {str(offsets)!r} does not exist "
                            "(relative paths are relative to the ship file)")
    lpp = _num(d, "lpp", w, positive=True)
    draft = _num(d, "draft", w, positive=True)
    beam = _num(d, "beam", w, required=False, positive=True)
    rho = _num(d, "rho", w, required=False, positive=True, default=RHO_SEA)
    g = _num(d, "g", w, required=False, positive=True, default=G_STD)
    ref = d.get("reference", {})
    if not isinstance(ref, dict):
        raise ShipFileError(f"{w}: 'reference' must be a table")

    if "loading" not in d:
        raise ShipFileError(f"{w}: missing table [loading]")
    lo = d["loading"]
    wl = f"{w}, [loading]"
    if not isinstance(lo, dict):
        raise ShipFileError(f"{w}: 'loading' must be a table ([loading])")
    _check_keys(lo, _LOADING_KEYS, wl)
    if "mass" not in lo:
        raise ShipFileError(f"{wl}: missing key 'mass' (a number in kg or \"from displacement\")")
    if isinstance(lo["mass"], str):
        if lo["mass"].strip().lower() != "from displacement":
            raise ShipFileError(f"{wl}: key 'mass' must be a number [kg] or \"from displacement\", got {lo['mass']!r}")
        mass: float | str = "from displacement"
    else:
        mass = _num(lo, "mass", wl, positive=True)
    xg = _num(lo, "xg", wl)
    kk = _one_of(lo, ("KG", "GM"), wl)
    kg = _num(lo, "KG", wl) if kk == "KG" else None
    gm = _num(lo, "GM", wl, positive=True) if kk == "GM" else None
    rk = _one_of(lo, ("kxx", "kxx_over_beam", "roll_period"), wl)
    kxx = _num(lo, "kxx", wl, positive=True) if rk == "kxx" else None
    kxxb = _num(lo, "kxx_over_beam", wl, positive=True) if rk == "kxx_over_beam" else None
    tphi = _num(lo, "roll_period", wl, positive=True) if rk == "roll_period" else None
    if "roll_added_inertia_fraction" in lo and tphi is None:
        raise ShipFileError(f"{wl}: key 'roll_added_inertia_fraction' is only used with 'roll_period'")
    a44 = _num(lo, "roll_added_inertia_fraction", wl, required=False, nonneg=True, default=0.0)
    yk = _one_of(lo, ("kyy", "kyy_over_lpp"), wl)
    kyy = _num(lo, "kyy", wl, positive=True) if yk == "kyy" else None
    kyyl = _num(lo, "kyy_over_lpp", wl, positive=True) if yk == "kyy_over_lpp" else None
    zk = _one_of(lo, ("kzz", "kzz_over_lpp"), wl)
    kzz = _num(lo, "kzz", wl, positive=True) if zk == "kzz" else None
    kzzl = _num(lo, "kzz_over_lpp", wl, positive=True) if zk == "kzz_over_lpp" else None

    bk = None
    if "bilge_keels" in d:
        t = d["bilge_keels"]
        wb = f"{w}, [bilge_keels]"
        if not isinstance(t, dict):
            raise ShipFileError(f"{w}: 'bilge_keels' must be a table ([bilge_keels])")
        _check_keys(t, _BK_KEYS, wb)
        width = _num(t, "width", wb, positive=True)
        has_se = "x_start" in t or "x_end" in t
        has_cl = "x_centre" in t or "length" in t
        if has_se and has_cl:
            raise ShipFileError(f"{wb}: give either 'x_start' and 'x_end' or 'x_centre' and 'length', not both")
        if has_cl:
            xc = _num(t, "x_centre", wb)
            ln = _num(t, "length", wb, positive=True)
            xs, xe = xc - 0.5 * ln, xc + 0.5 * ln
        else:
            xs = _num(t, "x_start", wb)
            xe = _num(t, "x_end", wb)
            if xe <= xs:
                raise ShipFileError(f"{wb}: 'x_end' ({xe:g}) must be forward of 'x_start' ({xs:g})")
        if xs < -0.5 * lpp or xe > 0.5 * lpp:
            raise ShipFileError(f"{wb}: the bilge keels ({xs:g} .. {xe:g} m from midship) extend beyond the "
                                f"perpendiculars (+-{0.5 * lpp:g} m)")
        bk = BilgeKeels(width=width, x_start=xs, x_end=xe)

    return ShipFile(path=path, name=d["name"], offsets=offsets, lpp=lpp, draft=draft, beam=beam, rho=rho, g=g,
                    mass=mass, xg=xg, kg=kg, gm=gm, kxx=kxx, kxx_over_beam=kxxb, roll_period=tphi,
                    roll_added_inertia_fraction=a44, kyy=kyy, kyy_over_lpp=kyyl, kzz=kzz, kzz_over_lpp=kzzl,
                    bilge_keels=bk, description=desc, reference=dict(ref))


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

    @classmethod
    def from_ship_file(cls, sf: ShipFile) -> "Ship":
        offsets = read_offsets_csv(sf.offsets)
        hull = Hull.from_offsets(offsets, sf.draft, sf.lpp, sf.beam, name=sf.name)
        if sf.beam is not None:
            b_off = 2.0 * float(np.max(hull.half_breadths))
            if abs(sf.beam - b_off) > 0.01 * b_off:
                raise ShipFileError(f"ship file {str(sf.path)!r}: key 'beam' = {sf.beam:g} m differs by more than "
                                    f"1 % from the offsets' waterline breadth {b_off:g} m")
        hs = hull.hydrostatics(rho=sf.rho)
        w = f"ship file {str(sf.path)!r}, [loading]"
        from_disp = isinstance(sf.mass, str)
        mass = hs.displacement if from_disp else float(sf.mass)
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
                   reference=sf.reference)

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
        xr, zr = self.xg - x0, self.zg
        m = self.mass
        ixx, iyy, izz = self.inertia
        M = np.zeros((6, 6))
        M[0, 0] = M[1, 1] = M[2, 2] = m
        # coupling terms m * [r_G x]: M[0:3, 3:6] = -m S(r_G), S(r)v = r x v
        S = np.array([[0.0, -zr, 0.0], [zr, 0.0, -xr], [0.0, xr, 0.0]])
        M[0:3, 3:6] = -m * S
        M[3:6, 0:3] = m * S
        M[3, 3] = ixx + m * zr**2
        M[4, 4] = iyy + m * (xr**2 + zr**2)
        M[5, 5] = izz + m * xr**2
        M[3, 5] = M[5, 3] = -m * xr * zr
        return M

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
