"""Manoeuvring coefficient sets: the non-dimensional derivatives, the ship particulars and the actuator limits, read
from a TOML data file that names its model type (docs/theory/manoeuvring.md, "Coefficient files").

A file holds ``model = "<model type>"`` and tables of ``name = value``; the names each table must hold are the model
type's schema (``MODEL_SCHEMAS``). Unknown, missing or non-finite entries raise ``CoefficientError`` naming them.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import os
import tomllib
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Mapping

BUILTIN_COEFFICIENTS = {"container_son_nomoto": "container_son_nomoto.toml"}


class CoefficientError(ValueError):
    """A coefficient file or a loading override is not usable (the message names the entry)."""


_POLY = ("v", "r", "p", "phi", "vvv", "rrr", "vvr", "vrr", "vvphi", "vphiphi", "rrphi", "rphiphi")

# Model type -> table -> the names it must hold. Tables not listed here are refused.
MODEL_SCHEMAS: dict[str, dict[str, tuple[str, ...]]] = {
    "son_nomoto_1982": {
        "particulars": ("L", "B", "dF", "dA", "d", "nabla", "KM", "KB", "GM", "rho", "g", "AR",
                        "rudder_aspect_ratio", "D"),
        "inertia": ("m", "mx", "my", "Ix", "Iz", "Jx", "Jz", "alphay", "lx", "ly", "xG"),
        "hull": ("Xuu", "Xvr", "Xvv", "Xrr", "Xphiphi") + tuple(f"{f}{s}" for f in "YKN" for s in _POLY),
        "propeller": ("t", "wp", "tau", "xp", "cpv", "cpr", "KT0", "KT1"),
        "rudder": ("kk", "epsilon", "ga", "cRr", "cRrrr", "cRrrv", "cRX", "aH", "xR", "xH", "zR", "lift_a", "lift_b"),
        "actuators": ("rudder_max_deg", "rudder_rate_max_deg_s", "rudder_time_constant_s", "shaft_max_rpm",
                      "shaft_time_constant_coefficient", "shaft_time_constant_low_s", "shaft_low_speed_rps"),
    },
}

# Entries that must be > 0 (the others may have either sign or be zero).
_POSITIVE = {"L", "B", "dF", "dA", "d", "nabla", "rho", "g", "AR", "rudder_aspect_ratio", "D", "m", "Ix", "Iz",
             "rudder_max_deg", "rudder_rate_max_deg_s", "rudder_time_constant_s", "shaft_max_rpm",
             "shaft_time_constant_coefficient", "shaft_time_constant_low_s", "shaft_low_speed_rps", "lift_a"}
_NON_NEGATIVE = {"mx", "my", "Jx", "Jz", "KM", "KB", "lift_b"}


@dataclass(frozen=True)
class ActuatorLimits:
    """Rudder and shaft actuator model (SI units except where named).

    rudder_max [rad]: commands beyond +-rudder_max are saturated; rudder_rate_max [rad/s]; rudder_time_constant [s]
    of the servo d(delta)/dt = sat((delta_c - delta)/T_delta, +-rate); shaft_max_rpm: commands above are saturated;
    shaft time constant T_m = shaft_time_constant_coefficient / n [s] (n in rps) for n > shaft_low_speed_rps,
    else shaft_time_constant_low [s].
    """

    rudder_max: float
    rudder_rate_max: float
    rudder_time_constant: float
    shaft_max_rpm: float
    shaft_time_constant_coefficient: float
    shaft_time_constant_low: float
    shaft_low_speed_rps: float


@dataclass(frozen=True)
class ManoeuvringCoefficients:
    """One coefficient set of a manoeuvring model.

    model: the model type (a key of MODEL_SCHEMAS); name, source: description and provenance (the file's own);
    tables: read-only {table: {name: value}} exactly as in the file (non-dimensional as the file states, particulars
    in SI units); actuators: ActuatorLimits in SI units; loading: a note of any loading override (None = the file's).
    ``coeffs["Yv"]`` looks a name up in any table.
    """

    model: str
    name: str
    source: str
    tables: Mapping[str, Mapping[str, float]]
    actuators: ActuatorLimits
    path: str | None = None
    loading: str | None = None

    def __getitem__(self, key: str) -> float:
        for tab in self.tables.values():
            if key in tab:
                return tab[key]
        raise KeyError(f"no coefficient {key!r} in {self.name!r}")

    @property
    def L(self) -> float:
        """Length between perpendiculars [m]."""
        return self.tables["particulars"]["L"]

    @property
    def mass_kg(self) -> float:
        """Ship mass [kg] from the non-dimensional m = mass / (rho L^3 / 2)."""
        p = self.tables["particulars"]
        return self.tables["inertia"]["m"] * 0.5 * p["rho"] * p["L"] ** 3

    @property
    def radii_of_gyration(self) -> tuple[float, float]:
        """Dry radii of gyration (kxx, kzz) [m]: L sqrt(Ix/m), L sqrt(Iz/m)."""
        i = self.tables["inertia"]
        return self.L * math.sqrt(i["Ix"] / i["m"]), self.L * math.sqrt(i["Iz"] / i["m"])

    def with_loading(self, *, mass_kg: float | None = None, gm: float | None = None, kxx: float | None = None,
                     kzz: float | None = None, draught: float | None = None, note: str = "") -> "ManoeuvringCoefficients":
        """The same hydrodynamic derivatives with another loading (docs/theory/manoeuvring.md, "Loading").

        mass_kg [kg]: ship mass; sets m = mass/(rho L^3/2) and the displacement nabla = mass/rho (weight = buoyancy).
        gm [m]: transverse metacentric height (roll restoring W GM/L). kxx, kzz [m]: dry radii of gyration; when not
        given, the current radii are kept (Ix, Iz scale with the mass). draught [m]: recorded mean draught (the
        derivatives are NOT rescaled with it). Added masses, added inertias and every hydrodynamic derivative stay
        as given.
        """
        p = dict(self.tables["particulars"])
        i = dict(self.tables["inertia"])
        kxx0, kzz0 = self.radii_of_gyration
        vals = {"mass_kg": mass_kg, "gm": gm, "kxx": kxx, "kzz": kzz, "draught": draught}
        for key, val in vals.items():
            if val is None:
                continue
            if isinstance(val, bool) or not isinstance(val, numbers.Real) or not math.isfinite(val):
                raise CoefficientError(f"loading {key} = {val!r} must be a finite number")
            if key != "gm" and val <= 0.0:
                raise CoefficientError(f"loading {key} = {val!r} must be > 0")
            vals[key] = float(val)
        mass_kg, gm, kxx, kzz, draught = (vals[k] for k in ("mass_kg", "gm", "kxx", "kzz", "draught"))
        scale = 0.5 * p["rho"] * p["L"] ** 3
        if mass_kg is not None:
            i["m"] = mass_kg / scale
            p["nabla"] = mass_kg / p["rho"]
        kxx = kxx0 if kxx is None else kxx
        kzz = kzz0 if kzz is None else kzz
        i["Ix"] = i["m"] * (kxx / p["L"]) ** 2
        i["Iz"] = i["m"] * (kzz / p["L"]) ** 2
        if gm is not None:
            p["GM"] = float(gm)
        if draught is not None:
            p["d"] = float(draught)
        tables = dict(self.tables)
        tables["particulars"] = MappingProxyType(p)
        tables["inertia"] = MappingProxyType(i)
        desc = (f"mass {self.tables['inertia']['m'] * scale / 1e3:.0f} t -> {i['m'] * scale / 1e3:.0f} t, "
                f"GM {self.tables['particulars']['GM']:g} m -> {p['GM']:g} m, kxx {kxx:.3g} m, kzz {kzz:.3g} m, "
                f"d {p['d']:g} m")
        return dataclasses.replace(self, tables=MappingProxyType(tables),
                                   loading=desc + (f" ({note})" if note else ""))


def loading_from_ship(coeffs: ManoeuvringCoefficients, ship) -> ManoeuvringCoefficients:
    """The coefficients with a seakeeping ship's loading: mass, GM, kxx, kzz and draught from a ``Ship`` (its
    ``mass`` [kg], ``gm``, ``kxx``, ``kzz`` [m] and ``hull.draft`` [m]); the hydrodynamic derivatives as given.

    The ship's kxx is used as the dry roll radius; a ship file that derives kxx from a roll period with no added
    inertia (roll_added_inertia_fraction = 0) gives an upper bound, and the model adds Jx on top of it."""
    try:
        mass, gm, kxx, kzz = float(ship.mass), float(ship.gm), float(ship.kxx), float(ship.kzz)
        draught = float(ship.hull.draft)
    except AttributeError as exc:
        raise CoefficientError(f"ship {ship!r} lacks {exc.name!r}: loading_from_ship needs mass, gm, kxx, kzz "
                               "and hull.draft") from None
    return coeffs.with_loading(mass_kg=mass, gm=gm, kxx=kxx, kzz=kzz, draught=draught,
                               note=f"loading of ship {getattr(ship, 'name', '?')}")


def _check_table(model: str, table: str, entries, where: str) -> dict[str, float]:
    schema = MODEL_SCHEMAS[model][table]
    if not isinstance(entries, dict):
        raise CoefficientError(f"{where}: [{table}] must be a table of name = value")
    unknown = [k for k in entries if k not in schema]
    if unknown:
        raise CoefficientError(f"{where}: unknown coefficient(s) {', '.join(repr(k) for k in unknown)} in "
                               f"[{table}] (model {model!r} has {', '.join(schema)})")
    missing = [k for k in schema if k not in entries]
    if missing:
        raise CoefficientError(f"{where}: missing coefficient(s) {', '.join(repr(k) for k in missing)} in [{table}]")
    out = {}
    for k in schema:
        v = entries[k]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise CoefficientError(f"{where}: coefficient {k!r} in [{table}] = {v!r} is not a finite number")
        v = float(v)
        if k in _POSITIVE and not v > 0.0:
            raise CoefficientError(f"{where}: coefficient {k!r} in [{table}] = {v!r} must be > 0")
        if k in _NON_NEGATIVE and v < 0.0:
            raise CoefficientError(f"{where}: coefficient {k!r} in [{table}] = {v!r} must be >= 0")
        out[k] = v
    return out


def coefficients_from_dict(data: dict, where: str = "coefficients") -> ManoeuvringCoefficients:
    """Validate a parsed coefficient file (the TOML's dict) and build the coefficient set."""
    model = data.get("model")
    if model not in MODEL_SCHEMAS:
        raise CoefficientError(f"{where}: model = {model!r} is not a known manoeuvring model type "
                               f"({', '.join(MODEL_SCHEMAS)})")
    schema = MODEL_SCHEMAS[model]
    top = {"model", "name", "source"}
    unknown = [k for k in data if k not in top and k not in schema]
    if unknown:
        raise CoefficientError(f"{where}: unknown entr(y/ies) {', '.join(repr(k) for k in unknown)} "
                               f"(tables of model {model!r}: {', '.join(schema)})")
    for key in ("name", "source"):
        if not isinstance(data.get(key), str) or not data[key].strip():
            raise CoefficientError(f"{where}: {key!r} (a non-empty string: description and provenance) is missing")
    tables = {t: MappingProxyType(_check_table(model, t, data.get(t, {}), where)) for t in schema}
    if tables["inertia"]["xG"] != 0.0:
        raise CoefficientError(f"{where}: coefficient 'xG' in [inertia] = {tables['inertia']['xG']!r}: the "
                               f"{model} equations are written about the centre of gravity (xG must be 0)")
    a = tables["actuators"]
    act = ActuatorLimits(rudder_max=math.radians(a["rudder_max_deg"]),
                         rudder_rate_max=math.radians(a["rudder_rate_max_deg_s"]),
                         rudder_time_constant=a["rudder_time_constant_s"], shaft_max_rpm=a["shaft_max_rpm"],
                         shaft_time_constant_coefficient=a["shaft_time_constant_coefficient"],
                         shaft_time_constant_low=a["shaft_time_constant_low_s"],
                         shaft_low_speed_rps=a["shaft_low_speed_rps"])
    return ManoeuvringCoefficients(model=model, name=data["name"], source=data["source"],
                                   tables=MappingProxyType(tables), actuators=act,
                                   path=where if where != "coefficients" else None)


def load_coefficients(name_or_path: str | os.PathLike = "container_son_nomoto") -> ManoeuvringCoefficients:
    """Load a built-in coefficient set (``"container_son_nomoto"``) or a coefficient file (TOML path)."""
    if isinstance(name_or_path, str) and name_or_path in BUILTIN_COEFFICIENTS:
        from importlib import resources

        res = resources.files("hydro.data") / BUILTIN_COEFFICIENTS[name_or_path]
        with resources.as_file(res) as p:
            return _load_file(Path(p), label=name_or_path)
    p = Path(name_or_path)
    if p.exists() and not p.is_file():   # stat only: a FIFO is never opened (that would block), nor a device
        raise CoefficientError(f"coefficient file {str(name_or_path)!r} is not a regular file (a folder, a FIFO or "
                               f"a device)")
    if not p.is_file():
        raise CoefficientError(f"{str(name_or_path)!r} is neither a built-in coefficient set "
                               f"({', '.join(BUILTIN_COEFFICIENTS)}) nor an existing coefficient file")
    return _load_file(p, label=str(p))


def _load_file(path: Path, label: str) -> ManoeuvringCoefficients:
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise CoefficientError(f"{label}: not a valid TOML file ({exc})") from None
    return coefficients_from_dict(data, where=label)
