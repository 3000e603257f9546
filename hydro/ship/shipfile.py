"""Ship files (TOML): the hull, the loading condition and the bilge keels of a ship, checked key by key.

Conventions: see hydro.ship.hull and docs/theory/hull.md; the keys: docs/theory/hull.md.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from hydro.constants import G_STD, RHO_SEA


class ShipFileError(ValueError):
    """A ship definition (TOML) file that is missing, malformed or inconsistent; the message names the key."""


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
             "reference", "manoeuvring"}
_MANOEUVRING_KEYS = {"coefficients", "loading"}
MANOEUVRING_LOADINGS = ("ship", "source")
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
    #: the manoeuvring model: {"coefficients": a built-in coefficient set's name or a TOML path (absolute, or
    #: relative to this file), "loading": "ship" (this file's mass, GM, kxx, kzz) or "source" (the set's own)}
    manoeuvring: dict | None = None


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


#: physical ranges of ship-file keys (name -> (lo, hi, what)); a value outside is an error naming the key
RANGES = {
    "lpp": (0.5, 600.0, "m (model to the largest ships)"),
    "rho": (950.0, 1100.0, "kg/m^3 (fresh to sea water)"),
    "g": (9.7, 9.9, "m/s^2 (the gravity of the Earth)"),
    "kxx_over_beam": (0.1, 1.0, ""), "kyy_over_lpp": (0.05, 0.5, ""), "kzz_over_lpp": (0.05, 0.5, ""),
    "roll_period": (1.0, 120.0, "s"), "roll_added_inertia_fraction": (0.0, 1.0, ""),
}
#: bilge keels wider than this fraction of the beam are refused (real keels: 1 - 3 % of the beam)
BILGE_KEEL_MAX_WIDTH_OVER_BEAM = 0.1


def _in_range(v: float | None, key: str, where: str, hi: float | None = None, what: str | None = None):
    """v unchanged if None or inside RANGES[key] (hi: an upper bound of this ship instead of the table's)."""
    if v is None:
        return v
    lo, hi_tab, unit = RANGES.get(key, (0.0, math.inf, ""))
    hi = hi_tab if hi is None else hi
    if not lo <= v <= hi:
        raise ShipFileError(f"{where}: key {key!r} = {v:g} lies outside {lo:g} .. {hi:g} {what or unit}".rstrip())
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
    lpp = _in_range(_num(d, "lpp", w, positive=True), "lpp", w)
    draft = _num(d, "draft", w, positive=True)
    if not 0.005 * lpp <= draft <= 0.5 * lpp:
        raise ShipFileError(f"{w}: key 'draft' = {draft:g} m lies outside {0.005 * lpp:g} .. {0.5 * lpp:g} m "
                            "(0.005 to 0.5 x lpp)")
    beam = _in_range(_num(d, "beam", w, required=False, positive=True), "beam", w, hi=lpp, what="m (the lpp)")
    rho = _in_range(_num(d, "rho", w, required=False, positive=True, default=RHO_SEA), "rho", w)
    g = _in_range(_num(d, "g", w, required=False, positive=True, default=G_STD), "g", w)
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
    size = f"m (lpp {lpp:g} m)"
    kg = _in_range(_num(lo, "KG", wl, positive=True), "KG", wl, hi=lpp, what=size) if kk == "KG" else None
    gm = _in_range(_num(lo, "GM", wl, positive=True), "GM", wl, hi=lpp, what=size) if kk == "GM" else None
    rk = _one_of(lo, ("kxx", "kxx_over_beam", "roll_period"), wl)
    kxx = _in_range(_num(lo, "kxx", wl, positive=True), "kxx", wl, hi=lpp, what=size) if rk == "kxx" else None
    kxxb = _in_range(_num(lo, "kxx_over_beam", wl, positive=True) if rk == "kxx_over_beam" else None,
                     "kxx_over_beam", wl)
    tphi = _in_range(_num(lo, "roll_period", wl, positive=True) if rk == "roll_period" else None, "roll_period", wl)
    if "roll_added_inertia_fraction" in lo and tphi is None:
        raise ShipFileError(f"{wl}: key 'roll_added_inertia_fraction' is only used with 'roll_period'")
    a44 = _in_range(_num(lo, "roll_added_inertia_fraction", wl, required=False, nonneg=True, default=0.0),
                    "roll_added_inertia_fraction", wl)
    yk = _one_of(lo, ("kyy", "kyy_over_lpp"), wl)
    kyy = _in_range(_num(lo, "kyy", wl, positive=True), "kyy", wl, hi=lpp, what=size) if yk == "kyy" else None
    kyyl = _in_range(_num(lo, "kyy_over_lpp", wl, positive=True) if yk == "kyy_over_lpp" else None,
                     "kyy_over_lpp", wl)
    zk = _one_of(lo, ("kzz", "kzz_over_lpp"), wl)
    kzz = _in_range(_num(lo, "kzz", wl, positive=True), "kzz", wl, hi=lpp, what=size) if zk == "kzz" else None
    kzzl = _in_range(_num(lo, "kzz_over_lpp", wl, positive=True) if zk == "kzz_over_lpp" else None,
                     "kzz_over_lpp", wl)

    bk = None
    if "bilge_keels" in d:
        t = d["bilge_keels"]
        wb = f"{w}, [bilge_keels]"
        if not isinstance(t, dict):
            raise ShipFileError(f"{w}: 'bilge_keels' must be a table ([bilge_keels])")
        _check_keys(t, _BK_KEYS, wb)
        width = _num(t, "width", wb, positive=True)
        if beam is not None:
            check_bilge_keel_width(width, beam, wb)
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

    man = _manoeuvring(d.get("manoeuvring"), path, w)
    return ShipFile(path=path, name=d["name"], offsets=offsets, lpp=lpp, draft=draft, beam=beam, rho=rho, g=g,
                    mass=mass, xg=xg, kg=kg, gm=gm, kxx=kxx, kxx_over_beam=kxxb, roll_period=tphi,
                    roll_added_inertia_fraction=a44, kyy=kyy, kyy_over_lpp=kyyl, kzz=kzz, kzz_over_lpp=kzzl,
                    bilge_keels=bk, description=desc, reference=dict(ref), manoeuvring=man)


def _manoeuvring(t, path: Path, w: str) -> dict | None:
    """The [manoeuvring] table: the coefficient set (a name without a path separator or suffix is a built-in set,
    anything else a file relative to the ship file) and the loading to use."""
    if t is None:
        return None
    wm = f"{w}, [manoeuvring]"
    if not isinstance(t, dict):
        raise ShipFileError(f"{wm}: must be a table ([manoeuvring])")
    _check_keys(t, _MANOEUVRING_KEYS, wm)
    coeffs = t.get("coefficients")
    if not isinstance(coeffs, str) or not coeffs.strip():
        raise ShipFileError(f"{wm}: key 'coefficients' must be the name of a coefficient set or a TOML file")
    loading = t.get("loading", "ship")
    if loading not in MANOEUVRING_LOADINGS:
        raise ShipFileError(f"{wm}: key 'loading' must be one of {MANOEUVRING_LOADINGS}, got {loading!r}")
    if "/" in coeffs or coeffs.endswith(".toml"):
        p = Path(coeffs)
        p = p if p.is_absolute() else path.parent / p
        if not p.is_file():
            raise ShipFileError(f"{wm}: coefficient file {str(p)!r} not found")
        coeffs = str(p)
    return {"coefficients": coeffs, "loading": loading}


def check_bilge_keel_width(width: float, beam: float, where: str) -> float:
    """Refuse bilge keels wider than BILGE_KEEL_MAX_WIDTH_OVER_BEAM of the beam (ShipFileError naming the key)."""
    if width > BILGE_KEEL_MAX_WIDTH_OVER_BEAM * beam:
        raise ShipFileError(f"{where}: key 'width' = {width:g} m exceeds {BILGE_KEEL_MAX_WIDTH_OVER_BEAM:g} x the beam "
                            f"({BILGE_KEEL_MAX_WIDTH_OVER_BEAM * beam:g} m of {beam:g} m): bilge keels are 1 - 3 % of "
                            "the beam")
    return width
