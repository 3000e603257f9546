"""Build the ShipMotions FMU (FMI 2.0 co-simulation, pythonfmu) from a table file.

    from fmu.build import build_fmu
    build_fmu("s175_fn015.npz", "ShipMotions.fmu")       # or: hydro fmu build --tables T.npz --out ShipMotions.fmu

The table is checked first (a missing or malformed file raises hydro.tables.table.TableError, a ValueError, before anything
is written); the FMU is written to a temporary file next to out_path and renamed, so a failure never leaves a partial
FMU. pythonfmu 0.7 cannot declare units: the built modelDescription.xml gets <UnitDefinitions> and unit= /
displayUnit= attributes here (angles in rad, displayed in deg).
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

__all__ = ["build_fmu", "FmuBuildError"]

HERE = Path(__file__).resolve().parent
SCRIPT = HERE / "ship_motions.py"

DEG = 57.29577951308232
# unit -> (base-unit exponents, display unit (name, factor) or None)
UNIT_DEFINITIONS = {
    "m": ({"m": "1"}, None),
    "s": ({"s": "1"}, None),
    "m/s": ({"m": "1", "s": "-1"}, None),
    "rad": ({"rad": "1"}, ("deg", DEG)),
    "rad/s": ({"s": "-1", "rad": "1"}, ("deg/s", DEG)),
}


class FmuBuildError(ValueError):
    """The FMU could not be built (the message says why)."""


def _add_units(xml_bytes: bytes, units: dict) -> bytes:
    """modelDescription.xml with <UnitDefinitions> (after <CoSimulation>, as the FMI 2.0 schema orders it) and
    unit/displayUnit attributes on the Real variables of `units` (name -> unit or None)."""
    root = ET.fromstring(xml_bytes)
    used = sorted({u for u in units.values() if u is not None})
    defs = ET.Element("UnitDefinitions")
    for u in used:
        base, display = UNIT_DEFINITIONS[u]
        el = ET.SubElement(defs, "Unit", name=u)
        ET.SubElement(el, "BaseUnit", base)
        if display is not None:
            ET.SubElement(el, "DisplayUnit", name=display[0], factor=repr(display[1]))
    pos = [i for i, c in enumerate(root) if c.tag in ("ModelExchange", "CoSimulation")]
    root.insert(pos[-1] + 1 if pos else 0, defs)
    for sv in root.iter("ScalarVariable"):
        u = units.get(sv.get("name"))
        real = sv.find("Real")
        if u is not None and real is not None:
            real.set("unit", u)
            display = UNIT_DEFINITIONS[u][1]
            if display is not None:
                real.set("displayUnit", display[0])
    ET.indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8")


def _rewrite_model_description(fmu_path: Path, units: dict) -> None:
    tmp = fmu_path.with_name(fmu_path.name + ".units")
    with zipfile.ZipFile(fmu_path) as src, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = _add_units(data, units)
            dst.writestr(item, data)
    os.replace(tmp, fmu_path)


def build_fmu(tables_path, out_path) -> str:
    """Build the ShipMotions FMU from a table file (hydro tables / hydro demo); returns the FMU's path."""
    from hydro.tables.table import load_tables

    tables_path = os.fspath(tables_path)
    out_path = os.fspath(out_path)
    load_tables(tables_path)                      # TableError (a ValueError) for a missing or malformed file
    if not out_path.endswith(".fmu"):
        raise FmuBuildError(f"FMU file name {out_path!r} must end in .fmu")
    out_dir = os.path.dirname(os.path.abspath(out_path))
    if not os.path.isdir(out_dir):
        raise FmuBuildError(f"output folder {out_dir!r} does not exist")

    from pythonfmu.builder import FmuBuilder

    from . import ship_motions

    saved_path = list(sys.path)
    with tempfile.TemporaryDirectory(prefix="shipfmu_") as tmp:
        stage = Path(tmp) / "src"
        stage.mkdir()
        shutil.copy2(SCRIPT, stage / SCRIPT.name)
        shutil.copy2(tables_path, stage / ship_motions.TABLE_FILE)
        # the builder imports the script as the top-level module 'ship_motions' (and instantiates the slave once,
        # which fits the fluid memory of the table); drop a stale one so that the staged copy is the one imported
        sys.modules.pop(SCRIPT.stem, None)
        fd, tmp_fmu = tempfile.mkstemp(prefix=".ShipMotions.", suffix=".fmu", dir=out_dir)
        os.close(fd)
        try:
            FmuBuilder.build_FMU(stage / SCRIPT.name, dest=tmp_fmu,
                                 project_files=[stage / ship_motions.TABLE_FILE])
            _rewrite_model_description(Path(tmp_fmu), ship_motions.variable_units())
            os.replace(tmp_fmu, out_path)
        except BaseException:
            if os.path.exists(tmp_fmu):
                os.unlink(tmp_fmu)
            raise
        finally:
            sys.path[:] = saved_path              # the builder inserts the script's folder into sys.path
            for p in Path(out_dir).glob(".ShipMotions.*.fmu.units"):
                p.unlink()
    return out_path


def cli_build(args, out=None) -> int:
    """`hydro fmu build --tables T.npz --out ShipMotions.fmu` (hydro/cli.py delegates here). Errors are ValueErrors
    (TableError, FmuBuildError): the CLI prints them as 'hydro: error: ...' and exits with status 2."""
    out = out if out is not None else sys.stdout
    try:
        import pythonfmu  # noqa: F401
    except ImportError as exc:  # pragma: no cover - a dependency of the project
        raise FmuBuildError(f"pythonfmu is not installed ({exc})") from None
    path = build_fmu(args.tables, args.out)
    out.write(f"wrote {path} (FMI 2.0 co-simulation, model ShipMotions, table {os.path.basename(args.tables)})\n")
    return 0
