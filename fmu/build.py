"""Build the ShipMotions FMU (FMI 2.0 co-simulation, pythonfmu) from a table file.

    from fmu.build import build_fmu
    build_fmu("s175_fn015.npz", "ShipMotions.fmu")       # or: hydro fmu build --tables T.npz --out ShipMotions.fmu

The table is checked first (a missing or malformed file raises hydro.tables.table.TableError, a ValueError, before anything
is written); the FMU is written to a temporary file next to out_path and renamed, so a failure never leaves a partial
FMU. pythonfmu 0.7 cannot declare units nor limits: the built modelDescription.xml gets <UnitDefinitions>, unit= /
displayUnit= attributes (angles in rad, displayed in deg) and min= / max= (the limits the slave checks,
fmu.ship_motions.input_limits and PARAMETER_LIMITS) here.

Self-contained for other hosts (fmu/README.md, "Where it runs"): the FMU carries a copy of the pure-Python `hydro`
package (resources/hydro, the code the FMU was built and checked with) and a record of the build environment
(resources/build_environment.json: the site-packages holding numpy and scipy, the Python version and platform tag);
a host whose Python lacks numpy or scipy imports them from there. resources/steering.json records what
steering_mode 1 needs from the table (fmu.ship_motions.steering_record: the coefficient set's limits, the default
initial shaft speed), computed here once because it takes the fluid-memory fit of every table speed. Next to
the FMU, build_fmu writes <modelName>_OspModelDescription.xml (OSP-IS variable groups), where the Open Simulation
Platform's libcosim looks for it; a copy is in resources/OspModelDescription.xml.
"""

from __future__ import annotations

import importlib.util
import json
import os
import platform
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

__all__ = ["build_fmu", "FmuBuildError", "osp_model_description", "OSP_FILE_SUFFIX"]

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
    "rpm": ({"s": "-1", "rad": "1", "factor": repr(2.0 * 3.141592653589793 / 60.0)}, None),   # 1 rpm = 2 pi/60 rad/s
}


OSP_NAMESPACE = "https://open-simulation-platform.com/OspModelDescription/1.0.1"
OSP_FILE_SUFFIX = "_OspModelDescription.xml"    # libcosim reads <modelName>_OspModelDescription.xml next to the FMU
MODEL_NAME = "ShipMotions"

# OSP-IS variable groups: (element, name, [(variable, axis or None)]) or ("Generic", name, [children or variables]).
# The vessel groups follow the names of the OSP demo vessels (position_6dof / velocity_6dof and their 3-DOF subsets);
# position and Euler angles are in the earth frame NED, velocities and rates in the body frame FRD.
OSP_GROUPS = [
    ("Generic", "position_6dof", [("LinearDisplacement", "linear_position", [("north", "x"), ("east", "y"),
                                                                              ("down", "z")]),
                                  ("AngularDisplacement", "angular_position", [("roll", "x"), ("pitch", "y"),
                                                                                ("yaw", "z")])]),
    ("Generic", "position_3dof", [("LinearDisplacement", "linear_position_2dof", [("north", "x"), ("east", "y")]),
                                  ("AngularDisplacement", "angular_position_1dof", [("yaw", "z")])]),
    ("Generic", "velocity_6dof", [("LinearVelocity", "linear_vessel_velocity", [("u", "x"), ("v", "y"),
                                                                                 ("w", "z")]),
                                  ("AngularVelocity", "angular_vessel_velocity", [("p", "x"), ("q", "y"),
                                                                                   ("r", "z")])]),
    ("Generic", "velocity_3dof", [("LinearVelocity", "linear_vessel_velocity_2dof", [("u", "x"), ("v", "y")]),
                                  ("AngularVelocity", "angular_vessel_velocity_1dof", [("r", "z")])]),
    ("Generic", "course", [("AngularDisplacement", "heading_input", [("heading", "z")]),
                           ("AngularDisplacement", "drift_angle_input", [("drift_angle", "z")])]),
    ("Generic", "sea_state", ["wave_mode", "wave_amplitude", "wave_period", "wave_direction", "wave_hs", "wave_tp",
                              "wave_spreading", "wave_gamma"]),
    ("Generic", "wave_elevation", ["wave_elevation"]),
    # steering_mode 1: the commands (inputs) and the actuators' and mean course's state (outputs)
    ("Generic", "steering", [("AngularDisplacement", "rudder_command_input", [("rudder_command", "z")]),
                             "propeller_rpm_command"]),
    ("Generic", "actuators", [("AngularDisplacement", "rudder_angle_output", [("rudder_angle", "z")]),
                              "shaft_speed"]),
    ("Generic", "mean_course", ["speed", "drift_angle_actual"]),
]
# the order of the group elements in the OSP-IS schema's sequences (VariableGroups and Generic)
OSP_ELEMENT_ORDER = ["Variable", "Generic", "Force", "Torque", "Voltage", "Pressure", "LinearVelocity",
                     "AngularVelocity", "Current", "VolumeFlowRate", "LinearDisplacement", "AngularDisplacement"]


class FmuBuildError(ValueError):
    """The FMU could not be built (the message says why)."""


def osp_model_description(units: dict) -> bytes:
    """The OspModelDescription.xml (OSP-IS 1.0.1) of the FMU: OSP_GROUPS, units from modelDescription.xml."""
    root = ET.Element("OspModelDescription", xmlns=OSP_NAMESPACE, version="1.0")
    groups = ET.SubElement(root, "VariableGroups")

    def variable(parent, ref, axis=None):
        attrs = {"ref": ref}
        if axis:
            attrs["axis"] = axis
        if units.get(ref):
            attrs["unit"] = units[ref]
        ET.SubElement(parent, "Variable", attrs)

    def kind(member):  # the schema element of a member: a variable (name or (name, axis)) or a group
        return "Variable" if isinstance(member, str) or len(member) == 2 else member[0]

    def add(parent, group):
        element, name, members = group
        el = ET.SubElement(parent, element, name=name)
        for m in sorted(members, key=lambda m: OSP_ELEMENT_ORDER.index(kind(m))):  # stable: keeps the given order
            if kind(m) != "Variable":
                add(el, m)
            elif isinstance(m, str):
                variable(el, m)
            else:
                variable(el, *m)

    for item in OSP_GROUPS:
        add(groups, item)
    ET.indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8")


def build_environment() -> dict:
    """The record of this (the build) environment that lets a host without numpy/scipy import them from here."""
    from . import ship_motions

    paths = []
    for name in ship_motions.REQUIRED_MODULES:
        spec = importlib.util.find_spec(name)
        if spec is None or not spec.submodule_search_locations:
            raise FmuBuildError(f"the build environment has no {name}")
        site = os.path.dirname(os.path.abspath(list(spec.submodule_search_locations)[0]))
        if site not in paths:
            paths.append(site)
    import numpy
    import scipy

    return {"python_version": platform.python_version(), "platform_tag": ship_motions.platform_tag(),
            "executable": sys.executable, "site_packages": paths,
            "versions": {"numpy": numpy.__version__, "scipy": scipy.__version__}}


def _complete_model_description(xml_bytes: bytes, units: dict, limits: dict) -> bytes:
    """modelDescription.xml with <UnitDefinitions> (after <CoSimulation>, as the FMI 2.0 schema orders it),
    unit/displayUnit attributes on the Real variables of `units` (name -> unit or None) and min/max attributes
    from `limits` (name -> (min or None, max or None))."""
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
        lo, hi = limits.get(sv.get("name"), (None, None))
        typed = real if real is not None else sv.find("Integer")
        for attr, value in (("min", lo), ("max", hi)):
            if value is not None and typed is not None:
                typed.set(attr, repr(float(value)) if typed.tag == "Real" else str(int(value)))
    ET.indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8")


def _rewrite_model_description(fmu_path: Path, units: dict, limits: dict, extra: dict) -> None:
    tmp = fmu_path.with_name(fmu_path.name + ".units")
    with zipfile.ZipFile(fmu_path) as src, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = _complete_model_description(data, units, limits)
            dst.writestr(item, data)
        for name, data in extra.items():
            dst.writestr(name, data)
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

    import hydro
    from hydro.timedomain.simulation import ShipSimulation

    from . import ship_motions

    env = build_environment()
    units = ship_motions.variable_units()
    osp_name = MODEL_NAME + OSP_FILE_SUFFIX
    osp_path = os.path.join(out_dir, osp_name)
    saved_path = list(sys.path)
    with tempfile.TemporaryDirectory(prefix="shipfmu_") as tmp:
        stage = Path(tmp) / "src"
        stage.mkdir()
        shutil.copy2(SCRIPT, stage / SCRIPT.name)
        shutil.copy2(tables_path, stage / ship_motions.TABLE_FILE)
        # the model code the FMU runs in a host that does not have the project installed (pure Python)
        shutil.copytree(Path(hydro.__file__).parent, stage / "hydro",
                        ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        (stage / ship_motions.BUILD_ENV_FILE).write_text(json.dumps(env, indent=2) + "\n", encoding="utf-8")
        # steering_mode 1: the coefficient set's limits and the default initial shaft speed (the fluid-memory fit of
        # every table speed: the instances in this process share it)
        steering = ship_motions.steering_record(tables_path)
        (stage / ship_motions.STEERING_FILE).write_text(json.dumps(steering, indent=2) + "\n", encoding="utf-8")
        # the builder imports the script as the top-level module 'ship_motions' (and instantiates the slave once,
        # which fits the fluid memory of the table); drop a stale one so that the staged copy is the one imported
        sys.modules.pop(SCRIPT.stem, None)
        fd, tmp_fmu = tempfile.mkstemp(prefix=".ShipMotions.", suffix=".fmu", dir=out_dir)
        os.close(fd)
        try:
            FmuBuilder.build_FMU(stage / SCRIPT.name, dest=tmp_fmu,
                                 project_files=[stage / ship_motions.TABLE_FILE, stage / "hydro",
                                                stage / ship_motions.BUILD_ENV_FILE,
                                                stage / ship_motions.STEERING_FILE])
            limits = dict(ship_motions.PARAMETER_LIMITS)
            limits.update(ship_motions.input_limits(ShipSimulation.from_file(tables_path), steering))  # fit cached
            limits["shaft_speed0"] = ship_motions.steering_limits(steering)["shaft_speed0"]
            osp = osp_model_description(units)
            _rewrite_model_description(Path(tmp_fmu), units, limits, {"resources/OspModelDescription.xml": osp})
            tmp_osp = osp_path + ".tmp"
            with open(tmp_osp, "wb") as fh:
                fh.write(osp)
            os.replace(tmp_fmu, out_path)
            os.replace(tmp_osp, osp_path)
        except BaseException:
            if os.path.exists(tmp_fmu):
                os.unlink(tmp_fmu)
            raise
        finally:
            sys.path[:] = saved_path              # the builder inserts the script's folder into sys.path
            for p in list(Path(out_dir).glob(".ShipMotions.*.fmu.units")) + [Path(osp_path + ".tmp")]:
                if p.exists():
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
