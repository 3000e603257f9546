"""ROS 2 message definitions for MCAP schemas, and message classes from type names (no ROS runtime needed for the
schema text: it is read from the installed packages' share/<pkg>/msg/*.msg files).

`schema_text("nav_msgs/msg/Odometry")` is the `ros2msg` schema rosbag2 writes: the type's own .msg text, then every
type it depends on (recursively, each once, in first-use order) after a separator line of 80 '=' and a line
`MSG: pkg/Type`. `message_class("nav_msgs/msg/Odometry")` imports the rclpy message class. Definitions of types
not installed here (tf2_msgs/msg/TFMessage) are read from this package's msg/ folder, after the installed ones;
`serializer(name)` gives the CDR encoder of a type: rclpy's where the type is importable, else mcap_ros2's
encoder built from the schema text; either takes a message or a dict of its (top-level) fields.
"""

from __future__ import annotations

import functools
import importlib
import os
import re
import sys

__all__ = ["schema_text", "message_class", "type_name", "msg_file", "serializer", "SEPARATOR", "OWN_MSG_DIR"]

SEPARATOR = "=" * 80
OWN_MSG_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "msg")  # <pkg>/msg/<Type>.msg

PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32",
              "int64", "uint64", "string", "wstring"}


def _share_dirs() -> list[str]:
    """Where the packages' share/ trees are: the virtual environment first, then AMENT_PREFIX_PATH entries."""
    dirs = [os.path.join(sys.prefix, "share")]
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            dirs.append(os.path.join(prefix, "share"))
    dirs.append(OWN_MSG_DIR)
    return dirs


def _split(name: str) -> tuple[str, str]:
    """'pkg/msg/Type' or 'pkg/Type' -> (pkg, Type)."""
    parts = name.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise ValueError(f"not a ROS 2 message type name: {name!r} (expected pkg/msg/Type)")


def msg_file(name: str) -> str:
    pkg, typ = _split(name)
    for d in _share_dirs():
        p = os.path.join(d, pkg, "msg", typ + ".msg")
        if os.path.isfile(p):
            return p
    raise FileNotFoundError(f"message definition {pkg}/msg/{typ}.msg not found under {', '.join(_share_dirs())}")


_FIELD = re.compile(r"^\s*([A-Za-z_][\w/]*)(?:<=\d+)?(?:\[[^\]]*\])?\s+[A-Za-z_]\w*")


def _dependencies(pkg: str, text: str) -> list[str]:
    """The non-primitive field types of a .msg text, as 'pkg/Type', in order of appearance."""
    deps = []
    for line in text.splitlines():
        line = line.split("#", 1)[0]
        m = _FIELD.match(line)
        if not m:
            continue
        base = m.group(1)
        if base in PRIMITIVES:
            continue
        if "/" in base:
            p, t = _split(base)
        elif base == "Header":  # the ROS 1 shorthand, still accepted by the ROS 2 parser
            p, t = "std_msgs", "Header"
        else:
            p, t = pkg, base
        dep = f"{p}/{t}"
        if dep not in deps:
            deps.append(dep)
    return deps


@functools.lru_cache(maxsize=None)
def schema_text(name: str) -> str:
    """The concatenated ros2msg definition of a type and all its dependencies (module docstring)."""
    pkg, typ = _split(name)
    with open(msg_file(name), encoding="utf-8") as f:
        main = f.read()
    parts = [main.rstrip("\n") + "\n"]
    seen = {f"{pkg}/{typ}"}
    queue = _dependencies(pkg, main)
    while queue:
        dep = queue.pop(0)
        if dep in seen:
            continue
        seen.add(dep)
        dpkg, _ = _split(dep)
        with open(msg_file(dep), encoding="utf-8") as f:
            text = f.read()
        parts.append(f"{SEPARATOR}\nMSG: {dep}\n{text.rstrip(chr(10))}\n")
        queue.extend(d for d in _dependencies(dpkg, text) if d not in seen)
    return "".join(parts)


def type_name(msg_or_class) -> str:
    """'pkg/msg/Type' of an rclpy message class or instance."""
    cls = msg_or_class if isinstance(msg_or_class, type) else type(msg_or_class)
    pkg = cls.__module__.split(".")[0]
    return f"{pkg}/msg/{cls.__name__}"


def message_class(name: str):
    """The rclpy message class of 'pkg/msg/Type' (or 'pkg/Type'); ImportError/AttributeError if not installed."""
    pkg, typ = _split(name)
    module = importlib.import_module(f"{pkg}.msg")
    try:
        return getattr(module, typ)
    except AttributeError:
        raise ImportError(f"message type {pkg}/msg/{typ} is not available in {module.__name__}") from None


@functools.lru_cache(maxsize=None)
def serializer(name: str):
    """msg -> CDR bytes for type 'pkg/msg/Type': rclpy.serialization.serialize_message if the type is importable,
    else the encoder mcap_ros2 builds from schema_text(name) (it takes rclpy messages or dicts for the fields). Both
    take a message or a dict of the type's top-level fields, whether or not the type is installed."""
    try:
        cls = message_class(name)
    except ImportError:
        from mcap_ros2._dynamic import serialize_dynamic

        pkg, typ = _split(name)
        return serialize_dynamic(f"{pkg}/msg/{typ}", schema_text(name))[f"{pkg}/msg/{typ}"]
    from rclpy.serialization import serialize_message

    def encode(msg):
        return serialize_message(cls(**msg) if isinstance(msg, dict) else msg)

    return encode
