"""Station offsets of a hull: the offsets table (CSV) and its checks.

Conventions: see hydro.ship.hull and docs/theory/hull.md.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass

import numpy as np

from hydro.section.geometry import GeometryError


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
