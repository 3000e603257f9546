"""The run API (hydro.timedomain.simulation.iter_run / run / plot_run) and the streamed CSV of `hydro simulate`:
rows equal to stepping the simulation by hand, full double precision, a valid partial file on interruption."""

import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from hydro.io_utils import StreamingCsv, format_row
from hydro.timedomain.simulation import (RUN_COLUMNS, IrregularSeaSpec, ShipSimulation, iter_run, load_model_data,
                                         plot_run, run)


@pytest.fixture(scope="module")
def data(small_table_path):
    return load_model_data(small_table_path)


def _sim(data):
    sim = ShipSimulation(data.tables, data.memory, dt=0.05, heading_deg=30.0, beta0_deg=-5.0)
    sim.set_waves(IrregularSeaSpec(hs=2.0, tp=10.0, direction_deg=300.0, n_frequencies=40), ramp_s=10.0)
    return sim


def test_run_equals_stepping_by_hand(data):
    rows = run(_sim(data), 20.0, 0.1)
    sim = _sim(data)
    ref = [sim.outputs()] + [sim.advance_to(0.1 * k) for k in range(1, 201)]
    assert rows.shape == (201, len(RUN_COLUMNS))
    for name in ("t", "north", "east", "roll", "yaw", "v", "wave_elevation"):
        assert np.array_equal(rows[:, RUN_COLUMNS.index(name)], [getattr(o, name) for o in ref]), name
    assert np.array_equal(rows[:, RUN_COLUMNS.index("heave")], [o.motions[1] for o in ref])
    assert np.array_equal(rows[:, RUN_COLUMNS.index("sway")], [o.motions[0] for o in ref])


def test_run_rejects_bad_durations_and_steps(data):
    for duration, step in ((0.0, 0.1), (float("nan"), 0.1), (10.0, -1.0), (10.0, float("inf"))):
        with pytest.raises(ValueError):
            next(iter_run(_sim(data), duration, step))


def test_full_precision_rows_read_back_exactly(tmp_path):
    values = [1234567.891234567, -1e-300, math.pi, 0.1, 2.0**60 + 1.0]
    assert [float(v) for v in format_row(values, full_precision=True).strip().split(",")] == values
    assert format_row([1234567.891234567], full_precision=False).strip() == "1234567.9"


def test_streaming_csv_keeps_whole_rows_when_interrupted(tmp_path):
    path = tmp_path / "run.csv"
    path.write_text("old\n")
    with pytest.raises(KeyboardInterrupt):
        with StreamingCsv(str(path), ["a", "b"]) as w:
            for k in range(5):
                w.write([k, 2.0 * k])
            raise KeyboardInterrupt
    lines = path.read_text().splitlines()
    assert lines[0] == "a,b" and len(lines) == 6 and lines[-1] == "4.0,8.0"
    assert not [p for p in os.listdir(tmp_path) if ".tmp" in p]


def test_plot_run_writes_a_png(data, tmp_path):
    rows = run(_sim(data), 5.0, 0.1)
    p = plot_run(rows, str(tmp_path / "r.png"), "test")
    assert open(p, "rb").read(4) == b"\x89PNG"


def test_simulate_ctrl_c_leaves_a_valid_partial_csv_and_exits_130(small_table_path, tmp_path):
    out = tmp_path / "long.csv"
    cmd = [sys.executable, "-m", "hydro.cli", "simulate", "--tables", small_table_path, "--duration", "2e5",
           "--dt", "0.05", "--waves", "jonswap:hs=2,tp=10,dir=90,n=40", "--out", str(out)]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + 120
        tmp = None
        while time.time() < deadline:  # wait until rows are being streamed
            tmp = [f for f in os.listdir(tmp_path) if f.startswith("long.csv.tmp")]
            if tmp and os.path.getsize(tmp_path / tmp[0]) > 20000:
                break
            time.sleep(0.2)
        assert tmp, "no rows streamed within 120 s"
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130, err
    assert "Traceback" not in err and err.strip().splitlines()[-1].startswith("hydro: interrupted"), err
    text = out.read_text().splitlines()
    assert text[0] == ",".join(RUN_COLUMNS)
    rows = np.array([[float(v) for v in line.split(",")] for line in text[1:]])
    assert rows.shape[1] == len(RUN_COLUMNS) and rows.shape[0] > 10 and np.all(np.isfinite(rows))
    assert np.allclose(np.diff(rows[:, 0]), 0.05)
