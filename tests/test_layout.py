"""The layering of the package: the core (hydro/) never imports an adapter (fmu/, ros2_node/) or the demo, and the
CLI finds the commands of the layers above it through entry points."""

import ast
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
UPPER = ("fmu", "ros2_node", "hydro_demo", "rclpy", "pythonfmu", "fmpy")


def _imports(path):
    tree = ast.parse(path.read_text(), str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module


def test_no_core_module_imports_an_adapter_or_the_demo():
    bad = [(str(p.relative_to(ROOT)), m) for p in (ROOT / "hydro").rglob("*.py") for m in _imports(p)
           if m.split(".")[0] in UPPER]
    assert not bad, bad


def test_the_cli_offers_the_upper_layers_commands_without_importing_them():
    code = ("import sys, hydro.cli as c; p = c.build_parser(); "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in %r and m not in ('fmu', 'fmu.cli', "
            "'hydro_demo', 'hydro_demo.cli', 'hydro_demo.main_job')))" % (UPPER,))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]", r.stdout  # registering `demo` and `fmu build` loads no adapter
    r = subprocess.run([sys.executable, "-m", "hydro.cli", "--help"], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0 and "demo" in r.stdout and "fmu" in r.stdout, r.stdout + r.stderr
