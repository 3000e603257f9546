"""One drift-range rule for every surface: for the same table, `hydro rao --tables`, `hydro simulate`, the FMU and
the ROS node accept and refuse the same drift angles, with the one message of hydro.drift (the table's range
DriftTables.drift_range_deg: its largest |beta0| mirrored)."""

import math
import os
import subprocess
import sys

import pytest

from hydro.cli import main
from hydro.tables import load_tables

INSIDE, OUTSIDE = 9.5, 10.5
NEEDLE = "is outside -10 .. 10 deg"


def test_the_small_table_serves_plus_minus_ten_degrees(small_table_path):
    assert load_tables(small_table_path).drift_range_deg == (-10.0, 10.0)


@pytest.mark.parametrize("beta", [INSIDE, -INSIDE, OUTSIDE, -OUTSIDE])
def test_rao_from_the_table(small_table_path, beta, capsys):
    code = main(["rao", "--tables", small_table_path, "--heading", "90", f"--drift={beta}"])
    _, err = capsys.readouterr()
    assert (code == 0) == (abs(beta) < 10), err
    assert (NEEDLE in err) == (abs(beta) > 10), err


@pytest.mark.parametrize("beta", [INSIDE, OUTSIDE])
def test_simulate(small_table_path, beta, tmp_path, capsys):
    code = main(["simulate", "--tables", small_table_path, "--duration", "1", "--waves", "none", f"--drift={beta}",
                 "--out", str(tmp_path / "run.csv")])
    _, err = capsys.readouterr()
    assert (code == 0) == (beta < 10), err
    assert (NEEDLE in err) == (beta > 10), err


@pytest.mark.parametrize("beta", [INSIDE, OUTSIDE])
def test_the_fmu(fmu_path, beta):
    from fmpy import simulate_fmu

    logs = []
    res = simulate_fmu(fmu_path, stop_time=1.0, output_interval=0.05, debug_logging=True,
                       start_values={"drift_angle": math.radians(beta)},
                       logger=lambda *a: logs.append(a[-1].decode() if isinstance(a[-1], bytes) else str(a[-1])))
    text = "\n".join(logs)
    done = float(res["time"][-1])
    assert (done == pytest.approx(1.0)) == (beta < 10), text[-2000:]
    assert (NEEDLE in text) == (beta > 10), text[-2000:]


@pytest.mark.parametrize("beta", [OUTSIDE])
def test_the_node_refuses_the_same_angle(small_table_path, beta, tmp_path):
    node = os.path.join(os.path.dirname(sys.executable), "ship-motion-node")
    env = dict(os.environ, ROS_DOMAIN_ID="88", ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    r = subprocess.run([node, "--ros-args", "-p", f"tables:={small_table_path}", "-p", f"drift_deg:={beta}",
                        "-p", f"mcap_path:={tmp_path / 'run.mcap'}", "-p", "duration:=1.0",
                        "-p", "faster_than_real_time:=true"], env=env, capture_output=True, text=True, timeout=600)
    out = r.stdout + r.stderr
    assert r.returncode != 0 and NEEDLE in out, out[-2000:]
    assert "Traceback" not in out
