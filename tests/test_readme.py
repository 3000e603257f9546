"""The README's "From Python" example runs as written, on the session's small tables in place of the demo's."""

import pathlib
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _python_block():
    text = (ROOT / "README.md").read_text()
    section = text[text.index("### From Python"):]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_the_readme_python_example_runs(small_table_path, three_speed_table_path, tmp_path):
    code = _python_block()
    assert "out/s175_fn015.npz" in code and "out/s175_five_speeds.npz" in code
    code = code.replace("out/s175_fn015.npz", small_table_path).replace("out/s175_five_speeds.npz",
                                                                        three_speed_table_path)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=900)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    assert lines[0].startswith("t 60 s: heave") and lines[1].startswith("heading ")
    heading = float(lines[1].split()[1])
    assert heading > 5.0  # the rudder to starboard turned the ship to starboard


def test_ci_runs_the_readme_test_command():
    """.ci/run runs the README's test command line as written (the line at the top of README.md that runs pytest)."""
    block = (ROOT / "README.md").read_text().split("```", 2)[1]
    lines = [ln.split("#", 1)[0].strip() for ln in block.splitlines() if "pytest" in ln]
    assert len(lines) == 1, lines
    ci = [ln.strip() for ln in (ROOT / ".ci" / "run").read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    assert lines[0] in ci, (lines[0], ci)
