"""Section geometry: contours of ship cross-sections and their panelling.

Conventions (see docs/theory/section_solver.md):

* section coordinates (y, z): y horizontal (positive to starboard), z vertically **downward**, origin on the
  undisturbed free surface at the centre line; the fluid is at z > 0.
* a *half contour* (symmetric section) runs from the keel on the centre line (y = 0) to the waterline (z = 0, y > 0);
* a *full contour* (asymmetric section) runs from one waterline point, around the keel, to the other.
* panels are straight segments between consecutive nodes; the internal node order is starboard waterline ->
  keel -> port waterline, and the panel normal n = (n_y, n_z) points out of the body into the fluid.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hydro import limits

__all__ = [
    "GeometryError",
    "SectionContour",
    "Panels",
    "semicircle",
    "rectangle",
    "lewis_form",
    "read_contour_csv",
]


class GeometryError(ValueError):
    """A section contour that cannot describe a floating cross-section; the message names the problem."""


_TOL = 1e-9
#: largest |y|, |z| of a contour [m]
MAX_COORDINATE = 1e5


#: a contour part (or the whole section) narrower than this fraction of the draft is refused: a spike or slit the
#: panel method cannot resolve (its panels would face each other at a distance far below their length)
WIDTH_FLOOR = 1e-3
#: the arc length between two points of a thin part is at least this many times their distance (a smooth curve
#: sampled finely has a ratio near 1; near a wedge tip of half-angle alpha it is 1/sin(alpha): 100 is alpha < 0.57
#: deg, sharper than any hull end; a spike or slit of width w and length h has 2h/w)
_THIN_ARC_RATIO = 100.0


def _candidate_pairs(p: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (i, j), j >= i + 2, of segments of the polyline p (n x 2) that come within ~cell/2 of each other:
    every segment is sampled at spacing <= cell/2 and binned on a square grid of size `cell`; a segment meets the
    segments sampled in its own and the 8 neighbouring cells. Work and memory grow with the number of samples and
    the segments per cell, not with n^2 (hence no O(n^2) pair list for a long contour)."""
    a, b = p[:-1], p[1:]
    n = len(a)
    seg = b - a
    ns = np.maximum(1, np.ceil(np.hypot(seg[:, 0], seg[:, 1]) / (0.5 * cell)).astype(np.int64))
    owner = np.repeat(np.arange(n), ns + 1)
    start = np.r_[0, np.cumsum(ns + 1)[:-1]]
    t = (np.arange(owner.size) - start[owner]) / ns[owner]
    pts = a[owner] + t[:, None] * seg[owner]
    cells = np.floor((pts - pts.min(axis=0)) / cell).astype(np.int64) + 1
    width = int(cells[:, 1].max()) + 3
    key = cells[:, 0] * width + cells[:, 1]
    own = np.unique(key * n + owner)  # (cell key, segment) without repeats, sorted by cell
    sk, sseg = own // n, own % n
    shifts = np.array([dx * width + dz for dx in (-1, 0, 1) for dz in (-1, 0, 1)])
    nb_key = (sk[:, None] + shifts[None, :]).ravel()
    nb_seg = np.repeat(sseg, shifts.size)
    lo = np.searchsorted(sk, nb_key, "left")
    cnt = np.searchsorted(sk, nb_key, "right") - lo
    total = int(cnt.sum())
    if total == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    first = np.repeat(nb_seg, cnt)
    offs = np.arange(total) - np.repeat(np.cumsum(cnt) - cnt, cnt) + np.repeat(lo, cnt)
    second = sseg[offs]
    keep = second - first >= 2  # each unordered pair once per shared cell (repeats are harmless to the tests)
    return first[keep], second[keep]


def _orient(p1, p2, p3):
    return (p2[:, 0] - p1[:, 0]) * (p3[:, 1] - p1[:, 1]) - (p2[:, 1] - p1[:, 1]) * (p3[:, 0] - p1[:, 0])


def _point_segment_distance(q, a, b):
    ab = b - a
    t = np.clip(np.sum((q - a) * ab, axis=1) / np.maximum(np.sum(ab * ab, axis=1), 1e-300), 0.0, 1.0)
    return np.hypot(*(q - a - t[:, None] * ab).T)


def _contour_cell(p: np.ndarray, floor: float) -> float:
    """Grid cell of _candidate_pairs: about a segment length, and 2.5 floor (the thin-part search radius) as long as
    that holds at most ~8 segments a cell; a contour sampled far more finely than the floor is searched for thin
    parts up to ~3 segment lengths wide (the work stays ~linear in its points)."""
    lengths = np.hypot(*np.diff(p, axis=0).T)
    med = float(np.median(lengths))
    return float(max(med, lengths.sum() / (4.0 * len(lengths)), min(2.5 * floor, 8.0 * med), 1e-300))


def _segments_intersect(p: np.ndarray, pairs=None) -> bool:
    """True if any two non-adjacent segments of the polyline p (n x 2) cross (candidate pairs from a spatial grid,
    _candidate_pairs, then the orientation test, vectorised)."""
    if len(p) < 4:
        return False
    i, j = _candidate_pairs(p, _contour_cell(p, 0.0)) if pairs is None else pairs
    if i.size == 0:
        return False
    a, b = p[:-1], p[1:]
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    overlap = np.all((lo[i] <= hi[j]) & (lo[j] <= hi[i]), axis=1)  # bounding boxes meet
    i, j = i[overlap], j[overlap]
    scale = np.max(np.abs(p)) + 1.0
    eps = 1e-12 * scale * scale
    o1 = _orient(a[i], b[i], a[j])
    o2 = _orient(a[i], b[i], b[j])
    o3 = _orient(a[j], b[j], a[i])
    o4 = _orient(a[j], b[j], b[i])
    return bool(np.any((o1 * o2 < -eps) & (o3 * o4 < -eps)))


def _thin_part(p: np.ndarray, floor: float, pairs):
    """(distance, point) of the narrowest thin part of the polyline p: two non-adjacent segments closer than
    `floor` whose arc distance along the contour exceeds _THIN_ARC_RATIO times that distance; None if there is
    none. pairs: _candidate_pairs of p on a cell of at least 2.5 floor."""
    i, j = pairs
    a, b = p[:-1], p[1:]
    s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(p, axis=0).T))]
    # a lower bound of the distance (midpoints less the half lengths) screens the pairs cheaply
    mid, half = 0.5 * (a + b), 0.5 * np.diff(s)
    lower = np.maximum(np.hypot(*(mid[i] - mid[j]).T) - half[i] - half[j], 0.0)
    near = (lower < floor) & (s[j] - s[i + 1] > _THIN_ARC_RATIO * lower)
    i, j = i[near], j[near]
    if i.size == 0:
        return None
    d = np.min(np.c_[_point_segment_distance(a[i], a[j], b[j]), _point_segment_distance(b[i], a[j], b[j]),
                     _point_segment_distance(a[j], a[i], b[i]), _point_segment_distance(b[j], a[i], b[i])], axis=1)
    arc = s[j] - s[i + 1]
    thin = (d < floor) & (arc > _THIN_ARC_RATIO * d)
    if not np.any(thin):
        return None
    k = int(np.flatnonzero(thin)[np.argmin(d[thin])])
    return float(d[k]), p[i[k] + 1]


@dataclass(frozen=True)
class SectionContour:
    """A cross-section contour below the waterline.

    Parameters
    ----------
    y, z:
        Contour points [m]; z positive downward (z = 0 is the waterline).
    symmetric:
        True: (y, z) is the starboard half from the keel (y = 0) to the waterline; the port half is its mirror.
        False: (y, z) is the whole wetted contour from one waterline point around the keel to the other.
    corners:
        Indices (into y, z) of points where the contour has a corner (panels are refined there). Detected from the
        turning angle when not given.
    name:
        Used in error messages ("station 19.5", "contour file x.csv").
    """

    y: np.ndarray
    z: np.ndarray
    symmetric: bool = True
    corners: tuple[int, ...] | None = None
    name: str = "section"

    def __post_init__(self):
        try:
            y = np.asarray(self.y, dtype=float).ravel()
            z = np.asarray(self.z, dtype=float).ravel()
        except (TypeError, ValueError) as exc:
            raise GeometryError(f"{self.name}: the points must be numbers ({exc})") from None
        limits.check_contour_points(max(y.size, z.size), self.name)
        object.__setattr__(self, "y", y)
        object.__setattr__(self, "z", z)
        self._validate()

    # ------------------------------------------------------------------ validation
    def _fail(self, msg: str):
        raise GeometryError(f"{self.name}: {msg}")

    def _validate(self):
        y, z = self.y, self.z
        if y.shape != z.shape:
            self._fail(f"y and z have different lengths ({y.size} and {z.size})")
        if not (np.all(np.isfinite(y)) and np.all(np.isfinite(z))):
            bad = int(np.flatnonzero(~(np.isfinite(y) & np.isfinite(z)))[0])
            self._fail(f"point {bad} is not a finite number (NaN or inf)")
        # drop consecutive duplicates
        keep = np.ones(y.size, dtype=bool)
        keep[1:] = np.hypot(np.diff(y), np.diff(z)) > _TOL * (1.0 + np.max(np.abs(np.r_[y, z]), initial=0.0))
        if not np.all(keep):
            y, z = y[keep], z[keep]
            object.__setattr__(self, "y", y)
            object.__setattr__(self, "z", z)
            if self.corners is not None:
                object.__setattr__(self, "corners", None)
        if y.size < 3:
            self._fail(f"needs at least 3 distinct points, got {y.size}")
        if np.max(np.abs(np.r_[y, z])) > MAX_COORDINATE:
            self._fail(f"a coordinate exceeds {MAX_COORDINATE:g} m (coordinates are in metres)")
        if np.any(z < -_TOL):
            k = int(np.flatnonzero(z < -_TOL)[0])
            self._fail(f"point {k} (y={y[k]:g}, z={z[k]:g}) lies above the waterline (z must be >= 0, z downward)")
        scale = max(np.ptp(y), np.ptp(z), 1e-300)
        if self.symmetric:
            if np.any(y < -_TOL * scale):
                k = int(np.flatnonzero(y < -_TOL * scale)[0])
                self._fail(f"point {k} has a negative half-breadth y={y[k]:g} (the half contour crosses the centre line)")
            if abs(y[0]) > 1e-6 * scale:
                self._fail(f"the first point must lie on the centre line (y=0, the keel), got y={y[0]:g}")
            if abs(z[-1]) > 1e-6 * scale:
                self._fail(f"the last point must lie on the waterline (z=0), got z={z[-1]:g}")
            if y[-1] <= 1e-6 * scale:
                self._fail("the waterline half-breadth (last point) must be positive")
            if z[0] <= 1e-6 * scale:
                self._fail("the keel point (first point) must lie below the waterline")
            if np.any(np.abs(z[:-1]) <= 1e-9 * scale):
                k = int(np.flatnonzero(np.abs(z[:-1]) <= 1e-9 * scale)[0])
                self._fail(f"point {k} touches the waterline before the last point (points must run keel -> waterline)")
            y = np.clip(y, 0.0, None)
            y[0] = 0.0
            z = z.copy()
            z[-1] = 0.0
        else:
            if abs(z[0]) > 1e-6 * scale or abs(z[-1]) > 1e-6 * scale:
                self._fail("a full contour must start and end on the waterline (z=0)")
            if abs(y[0] - y[-1]) <= 1e-6 * scale:
                self._fail("the two waterline points of a full contour coincide")
            if np.any(np.abs(z[1:-1]) <= 1e-9 * scale):
                k = 1 + int(np.flatnonzero(np.abs(z[1:-1]) <= 1e-9 * scale)[0])
                self._fail(f"point {k} touches the waterline between the two waterline points")
            z = z.copy()
            z[0] = z[-1] = 0.0
        object.__setattr__(self, "y", y)
        object.__setattr__(self, "z", z)
        full_y, full_z = _full_polyline(y, z, self.symmetric)
        poly = np.c_[full_y, full_z]
        draft = float(np.max(full_z))
        floor = WIDTH_FLOOR * draft
        cell = _contour_cell(poly, floor)
        pairs = _candidate_pairs(poly, cell)
        if _segments_intersect(poly, pairs):
            self._fail("the contour intersects itself")
        # the body must lie on the inner side of the oriented contour (area > 0 with our orientation)
        # node order starboard-waterline -> keel -> port-waterline, closed by the lid from port to starboard.
        area = 0.5 * np.sum(full_y[:-1] * full_z[1:] - full_y[1:] * full_z[:-1]) + 0.5 * (full_y[-1] * full_z[0] - full_y[0] * full_z[-1])
        if area <= 0:
            self._fail("the contour has no submerged area or is wound the wrong way")
        if area < WIDTH_FLOOR * draft**2:
            self._fail(f"the submerged area {area:.3g} m^2 is below {WIDTH_FLOOR:g} x draft^2 ({WIDTH_FLOOR * draft**2:.3g} "
                       f"m^2, draft {draft:g} m): the section is too thin for the panel method")
        thin = _thin_part(poly, min(floor, cell / 2.5), pairs)
        if thin is not None:
            d, (py, pz) = thin
            self._fail(f"a part of the contour near y={py:g}, z={pz:g} is only {d:.3g} m wide, below {WIDTH_FLOOR:g} x "
                       f"the draft ({floor:.3g} m): a spike or slit the panel method cannot resolve")

    # ------------------------------------------------------------------ properties
    def full_polyline(self) -> tuple[np.ndarray, np.ndarray]:
        """The whole wetted contour, starboard waterline -> keel -> port waterline."""
        return _full_polyline(self.y, self.z, self.symmetric)

    @property
    def draft(self) -> float:
        return float(np.max(self.z))

    @property
    def half_breadth(self) -> float:
        """Half-breadth at the waterline (half the distance between the waterline points) [m]."""
        fy, _ = self.full_polyline()
        return 0.5 * float(fy[0] - fy[-1])

    @property
    def girth(self) -> float:
        """Length of the wetted contour (both sides) [m]."""
        fy, fz = self.full_polyline()
        return float(np.sum(np.hypot(np.diff(fy), np.diff(fz))))

    @property
    def waterline_centre(self) -> float:
        fy, _ = self.full_polyline()
        return 0.5 * float(fy[0] + fy[-1])

    @property
    def area(self) -> float:
        """Submerged cross-section area [m^2]."""
        fy, fz = self.full_polyline()
        return float(0.5 * (np.sum(fy[:-1] * fz[1:] - fy[1:] * fz[:-1]) + (fy[-1] * fz[0] - fy[0] * fz[-1])))

    @property
    def centroid(self) -> tuple[float, float]:
        """(y, z) of the centre of the submerged area."""
        fy, fz = self.full_polyline()
        py = np.r_[fy, fy[0]]
        pz = np.r_[fz, fz[0]]
        cross = py[:-1] * pz[1:] - py[1:] * pz[:-1]
        a = 0.5 * np.sum(cross)
        cy = np.sum((py[:-1] + py[1:]) * cross) / (6 * a)
        cz = np.sum((pz[:-1] + pz[1:]) * cross) / (6 * a)
        return float(cy), float(cz)

    # ------------------------------------------------------------------ panelling
    def corner_indices_full(self, angle_deg: float = 25.0) -> np.ndarray:
        """Indices of corner nodes of the full polyline (turning angle above angle_deg), ends included."""
        fy, fz = self.full_polyline()
        t = np.c_[np.diff(fy), np.diff(fz)]
        t /= np.linalg.norm(t, axis=1)[:, None]
        cosang = np.clip(np.sum(t[:-1] * t[1:], axis=1), -1, 1)
        turn = np.degrees(np.arccos(cosang))
        idx = 1 + np.flatnonzero(turn > angle_deg)
        return np.unique(np.r_[0, idx, len(fy) - 1])

    def panels(self, n_panels: int = 40, waterline_refinement: float = 0.6, corner_refinement: float = 0.6) -> "Panels":
        """Distribute ``n_panels`` straight panels on the whole contour (nodes on the given polyline).

        The contour is split at corners (and at the keel for symmetric sections, so that panelling is mirror
        symmetric); each piece receives panels in proportion to its length (at least 2), spaced by a blend of
        uniform and cosine spacing: ``waterline_refinement`` and ``corner_refinement`` in [0, 1] are the cosine
        fractions at waterline and corner ends (0: uniform).
        """
        if n_panels < 4:
            raise GeometryError(f"{self.name}: need at least 4 panels, got {n_panels}")
        fy, fz = self.full_polyline()
        s = np.r_[0.0, np.cumsum(np.hypot(np.diff(fy), np.diff(fz)))]
        corners = set(self.corner_indices_full().tolist())
        breaks = set(corners)
        if self.symmetric:
            breaks.add(len(self.y) - 1)  # keel point on the centre line
            if n_panels % 2:
                n_panels += 1
        breaks = np.array(sorted(breaks))
        seg_len = np.diff(s[breaks])
        n_seg = len(seg_len)
        if self.symmetric:
            half = n_seg // 2
            counts_half = _allocate(seg_len[:half], n_panels // 2)
            counts = np.r_[counts_half, counts_half[::-1]]
        else:
            counts = _allocate(seg_len, n_panels)
        nodes_s = [0.0]
        last = len(fy) - 1
        for k in range(n_seg):
            i0, i1 = breaks[k], breaks[k + 1]
            a0 = waterline_refinement if i0 in (0, last) else (corner_refinement if i0 in corners else 0.0)
            a1 = waterline_refinement if i1 in (0, last) else (corner_refinement if i1 in corners else 0.0)
            t = _blend_spacing(counts[k], a0, a1)
            nodes_s.extend((s[i0] + t[1:] * (s[i1] - s[i0])).tolist())
        nodes_s = np.array(nodes_s)
        ny = np.interp(nodes_s, s, fy)
        nz = np.interp(nodes_s, s, fz)
        # snap the breaks exactly onto their polyline points
        nz[0] = nz[-1] = 0.0
        if self.symmetric:
            m = len(ny) // 2
            # enforce exact mirror symmetry of the nodes
            ny = 0.5 * (ny - ny[::-1])
            nz = 0.5 * (nz + nz[::-1])
            ny[m] = 0.0
        return Panels(ny, nz, symmetric=self.symmetric, name=self.name)


def _full_polyline(y: np.ndarray, z: np.ndarray, symmetric: bool) -> tuple[np.ndarray, np.ndarray]:
    """Whole contour in internal order (starboard waterline -> keel -> port waterline)."""
    if symmetric:
        return np.r_[y[::-1], -y[1:]], np.r_[z[::-1], z[1:]]
    if y[0] < y[-1]:  # given port -> starboard: reverse
        return y[::-1].copy(), z[::-1].copy()
    return y.copy(), z.copy()


def _allocate(lengths: np.ndarray, n: int) -> np.ndarray:
    """Integer panel counts proportional to lengths, at least 2 each, summing to n (largest remainder)."""
    k = len(lengths)
    if n < 2 * k:
        raise GeometryError(f"too few panels ({n}) for {k} contour pieces between corners; use at least {2 * k}")
    raw = lengths / lengths.sum() * n
    counts = np.maximum(2, np.floor(raw).astype(int))
    while counts.sum() > n:
        j = np.argmax(counts - raw + (counts <= 2) * -1e9)
        counts[j] -= 1
    while counts.sum() < n:
        j = np.argmax(raw - counts)
        counts[j] += 1
    return counts


def _blend_spacing(n: int, a0: float, a1: float) -> np.ndarray:
    """n+1 points on [0, 1]: uniform spacing blended with cosine clustering at the ends (fractions a0, a1)."""
    u = np.linspace(0.0, 1.0, n + 1)
    full = 0.5 * (1 - np.cos(np.pi * u))      # clustered at both ends
    left = 1 - np.cos(0.5 * np.pi * u)        # clustered at 0
    right = np.sin(0.5 * np.pi * u)           # clustered at 1
    if a0 > 0 and a1 > 0:
        a = 0.5 * (a0 + a1)
        base = full
    elif a0 > 0:
        a, base = a0, left
    elif a1 > 0:
        a, base = a1, right
    else:
        return u
    return (1 - a) * u + a * base


@dataclass(frozen=True)
class Panels:
    """Straight constant-strength panels between nodes (y, z), node order starboard waterline -> keel -> port."""

    y: np.ndarray
    z: np.ndarray
    symmetric: bool = False
    name: str = "section"

    def __post_init__(self):
        object.__setattr__(self, "y", np.asarray(self.y, float))
        object.__setattr__(self, "z", np.asarray(self.z, float))

    @property
    def n(self) -> int:
        return len(self.y) - 1

    @property
    def ya(self):
        return self.y[:-1]

    @property
    def yb(self):
        return self.y[1:]

    @property
    def za(self):
        return self.z[:-1]

    @property
    def zb(self):
        return self.z[1:]

    @property
    def length(self) -> np.ndarray:
        return np.hypot(np.diff(self.y), np.diff(self.z))

    @property
    def midpoints(self) -> tuple[np.ndarray, np.ndarray]:
        return 0.5 * (self.ya + self.yb), 0.5 * (self.za + self.zb)

    @property
    def normals(self) -> tuple[np.ndarray, np.ndarray]:
        """Unit normal (n_y, n_z) out of the body into the fluid: n = (t_z, -t_y) for tangent t along node order."""
        L = self.length
        ty = np.diff(self.y) / L
        tz = np.diff(self.z) / L
        return tz, -ty

    @property
    def half_breadth(self) -> float:
        return 0.5 * float(self.y[0] - self.y[-1])

    def gauss_points(self, order: int = 4):
        """Gauss-Legendre points and weights on every panel: (y, z, w) arrays of shape (n_panels, order)."""
        x, w = np.polynomial.legendre.leggauss(order)
        t = 0.5 * (x + 1.0)
        gy = self.ya[:, None] + t[None, :] * (self.yb - self.ya)[:, None]
        gz = self.za[:, None] + t[None, :] * (self.zb - self.za)[:, None]
        gw = 0.5 * w[None, :] * self.length[:, None]
        return gy, gz, gw

    def lid_points(self, count: int) -> np.ndarray:
        """``count`` points on the interior free surface (z = 0 between the waterline points), ends excluded.

        Chebyshev-distributed (denser towards the waterline ends), symmetric about the waterline centre.
        """
        y0, y1 = self.y[0], self.y[-1]
        k = np.arange(1, count + 1)
        u = np.cos(np.pi * (k - 0.5) / count)  # in (-1, 1)
        return 0.5 * (y0 + y1) + 0.5 * (y0 - y1) * u * 0.98


# ---------------------------------------------------------------------- built-in shapes
def semicircle(radius: float = 1.0, n_points: int = 401) -> SectionContour:
    """Half-immersed circular cylinder of radius R (half contour, keel -> waterline)."""
    if not (np.isfinite(radius) and radius > 0):
        raise GeometryError(f"semicircle: radius must be a positive number, got {radius}")
    th = np.linspace(0.0, 0.5 * np.pi, n_points)
    return SectionContour(radius * np.sin(th), radius * np.cos(th), symmetric=True, name=f"semicircle R={radius:g}")


def rectangle(beam: float, draft: float) -> SectionContour:
    """Rectangular section of beam B and draft T (half contour with a corner at the bilge)."""
    for nm, v in (("beam", beam), ("draft", draft)):
        if not (np.isfinite(v) and v > 0):
            raise GeometryError(f"rectangle: {nm} must be a positive number, got {v}")
    b = 0.5 * beam
    return SectionContour(np.array([0.0, b, b]), np.array([draft, draft, 0.0]), symmetric=True,
                          name=f"rectangle B={beam:g} T={draft:g}")


def lewis_form(beam: float, draft: float, area_coefficient: float, n_points: int = 401) -> SectionContour:
    """Lewis form with waterline beam B, draft T and sectional area coefficient sigma = area / (B T).

    Conformal map y + i z = a[(zeta) + a1/zeta + a3/zeta^3] of the unit circle (the classical Lewis form).
    Raises GeometryError for (H = B/2T, sigma) combinations with no valid (non-re-entrant) Lewis form.
    """
    for nm, v in (("beam", beam), ("draft", draft), ("area coefficient", area_coefficient)):
        if not (np.isfinite(v) and v > 0):
            raise GeometryError(f"lewis: {nm} must be a positive number, got {v}")
    H = 0.5 * beam / draft
    sigma = area_coefficient
    # standard Lewis coefficients (e.g. Journee & Adegeest, "Theoretical manual of SEAWAY"), with
    # b/2 = a(1 + a1 + a3), T = a(1 - a1 + a3), area = pi/2 a^2 (1 - a1^2 - 3 a3^2)
    c1 = (3 + 4 * sigma / np.pi) + (1 - 4 * sigma / np.pi) * ((H - 1) / (H + 1)) ** 2
    a3 = (-c1 + 3 + np.sqrt(9 - 2 * c1)) / c1
    a1 = (H - 1) / (H + 1) * (a3 + 1)
    if not (np.isfinite(a3) and np.isfinite(a1)):
        raise GeometryError(f"lewis: no Lewis form exists for B/T={beam / draft:g}, sigma={sigma:g}")
    a = 0.5 * beam / (1 + a1 + a3)
    th = np.linspace(0.0, 0.5 * np.pi, n_points)  # theta=0 keel, pi/2 waterline
    y = a * ((1 + a1) * np.sin(th) - a3 * np.sin(3 * th))
    z = a * ((1 - a1) * np.cos(th) + a3 * np.cos(3 * th))
    if (np.any(y < -1e-12 * beam) or np.any(z < -1e-12 * draft) or np.max(z) > draft * (1 + 1e-9)
            or np.max(y) > 0.5 * beam * (1 + 1e-9)):
        raise GeometryError(f"lewis: B/T={beam / draft:g}, sigma={sigma:g} gives no conventional Lewis form "
                            "(the mapped contour extends beyond the given beam or draft)")
    z = np.clip(z, 0.0, None)
    z[-1] = 0.0
    y[0] = 0.0
    return SectionContour(y, z, symmetric=True, name=f"lewis B={beam:g} T={draft:g} sigma={sigma:g}")


def read_contour_csv(path: str, symmetric: bool | None = None) -> SectionContour:
    """Read a contour from a CSV file with columns y,z (a header line is allowed).

    If ``symmetric`` is None, the contour is taken as a half contour when its first point lies on the centre line
    (y = 0) below the waterline, and as a full contour otherwise.
    """
    import os
    import stat

    try:
        st = os.stat(path)
    except OSError:
        raise GeometryError(f"contour file {path!r} does not exist") from None
    if not stat.S_ISREG(st.st_mode):
        raise GeometryError(f"contour file {path!r} is not a regular file")
    max_bytes = 64 * limits.MAX_CONTOUR_POINTS  # ~64 characters a line
    if st.st_size > max_bytes:
        raise GeometryError(f"contour file {path!r} has {st.st_size} bytes, more than the {max_bytes} of "
                            f"{limits.MAX_CONTOUR_POINTS} points (hydro.limits.MAX_CONTOUR_POINTS)")
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read(max_bytes + 1)
    except (OSError, UnicodeDecodeError) as exc:
        raise GeometryError(f"contour file {path!r} cannot be read: {exc}") from None
    lines = [ln.strip() for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    rows = []
    for k, ln in enumerate(lines):
        parts = [p.strip() for p in ln.replace(";", ",").split(",")]
        if len(parts) < 2:
            raise GeometryError(f"contour file {path!r}, line {k + 1}: expected 'y,z', got {ln!r}")
        try:
            rows.append((float(parts[0]), float(parts[1])))
        except ValueError:
            if k == 0:
                continue  # header
            raise GeometryError(f"contour file {path!r}, line {k + 1}: not numbers: {ln!r}") from None
    if not rows:
        raise GeometryError(f"contour file {path!r} has no points")
    arr = np.array(rows)
    if symmetric is None:
        symmetric = bool(abs(arr[0, 0]) < 1e-12 and arr[0, 1] > 0)
    return SectionContour(arr[:, 0], arr[:, 1], symmetric=symmetric, name=f"contour file {path!r}")
