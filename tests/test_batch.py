"""Dask batches (hydro.batch) on a small in-process local cluster: the same arrays as the serial path, and inputs
refused before anything is submitted."""

import math
from dataclasses import asdict

import numpy as np
import pytest

distributed = pytest.importorskip("distributed")

from hydro.batch import MonteCarloCase, build_tables_distributed, dask_client, run_batch  # noqa: E402
from hydro.timedomain.simulation import IrregularSeaSpec  # noqa: E402
from hydro.ship import load_ship  # noqa: E402
from hydro.tables.table import TableError, build_tables  # noqa: E402


@pytest.fixture(scope="module")
def client():
    with dask_client(n_workers=2, processes=False) as c:
        yield c


def test_table_on_the_cluster_equals_the_serial_table(client):
    ship = load_ship("s175")
    lam = np.array([0.6, 1.0, 1.6])
    omega = np.sort(np.sqrt(2 * math.pi * ship.g / (lam * ship.lpp)))
    args = (ship, [0.15], omega, [0.0, 60.0, 120.0, 180.0])
    kw = dict(roll_damping="critical", progress=None, omega_grid_n=24)
    serial = build_tables(*args, workers=1, **kw)
    with distributed.get_task_stream(client=client) as ts:
        dist = build_tables_distributed(*args, client=client, **kw)
    wet = sum(st.contour is not None for st in ship.hull.stations)
    assert sum("_single_blas_call" in str(t["key"]) for t in ts.data) == wet  # one task per wet section
    for k in serial:
        if k != "metadata":
            assert np.array_equal(serial[k], dist[k]), k
    assert str(serial["metadata"]) == str(dist["metadata"])


def test_monte_carlo_batch_on_the_cluster_equals_the_serial_batch(client, small_table_path):
    cases = [MonteCarloCase(IrregularSeaSpec(hs=3.0, tp=10.0, direction_deg=d, seed=s, spreading_s=sp,
                                             n_frequencies=30, n_directions=5), beta0_deg=b)
             for d, s, sp, b in ((0.0, 1, 0.0, 0.0), (90.0, 2, 10.0, -5.0), (150.0, 3, 4.0, 5.0))]
    kw = dict(duration=120.0, dt=0.1, ramp_s=10.0, keep_series=True)
    serial = run_batch(small_table_path, cases, serial=True, **kw)
    with distributed.get_task_stream(client=client) as ts:
        dist = run_batch(small_table_path, cases, client=client, **kw)
    assert sum("_run_case_task" in str(t["key"]) for t in ts.data) == len(cases)
    assert len(dist) == len(cases)
    for a, b, c in zip(serial, dist, cases):
        assert a["case"] == b["case"] == asdict(c)
        for k in ("std", "max_abs"):
            assert np.array_equal(a[k], b[k]) and np.all(a[k] > 0)
        assert a["elevation_std"] == b["elevation_std"] > 0
        for k in a["series"]:
            assert np.array_equal(a["series"][k], b["series"][k]), k
    # different seeds and directions give different runs (the batch does not repeat one case)
    assert not np.array_equal(serial[0]["std"], serial[1]["std"])


@pytest.mark.parametrize("case,match", [  # the messages of the sea state's one check (check_wave_spec)
    (MonteCarloCase(IrregularSeaSpec(hs=-1.0, tp=10.0)), "significant wave height hs = -1.0 m must be > 0"),
    (MonteCarloCase(IrregularSeaSpec(hs=2.0, tp=float("nan"))), "peak period tp must be finite"),
    (MonteCarloCase(IrregularSeaSpec(hs=2.0, tp=8.0, seed=-3)), "seed = -3 must be a non-negative integer"),
    (MonteCarloCase(IrregularSeaSpec(hs=2.0, tp=8.0, spectrum="bretschneider")), "spectrum must be"),
    (MonteCarloCase(IrregularSeaSpec(hs=2.0, tp=8.0), beta0_deg=30.0), "drift angle beta0 = 30"),
    (MonteCarloCase(IrregularSeaSpec(hs=2.0, tp=60.0)), "peak period 60 s outside the table's range"),
    (MonteCarloCase(IrregularSeaSpec(hs=14.0, tp=8.0)), "steeper than breaking"),
    (MonteCarloCase(IrregularSeaSpec(hs=2.0, tp=8.0), heading_deg=float("inf")), "heading_deg must be a finite"),
    (MonteCarloCase(sea=None), "sea must be an IrregularSeaSpec"),
])
def test_bad_cases_are_refused_before_submission(case, match, small_table_path):
    with pytest.raises(ValueError, match=f"case 1: .*{match}"):
        run_batch(small_table_path, [MonteCarloCase(IrregularSeaSpec(hs=1.0, tp=8.0)), case], duration=10.0, address="tcp://0.0.0.0:1")


def test_bad_table_and_durations_are_refused(tmp_path, small_table_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a table")
    with pytest.raises(TableError, match="bad.npz"):
        run_batch(str(bad), [MonteCarloCase(IrregularSeaSpec(hs=1.0, tp=8.0))], duration=10.0, address="tcp://0.0.0.0:1")
    with pytest.raises(ValueError, match="duration must be a positive"):
        run_batch(small_table_path, [MonteCarloCase(IrregularSeaSpec(hs=1.0, tp=8.0))], duration=-1.0, address="tcp://0.0.0.0:1")
    with pytest.raises(ValueError, match="no cases"):
        run_batch(small_table_path, [], duration=10.0)


def test_cli_batch_writes_the_batch_statistics(client, small_table_path, tmp_path):
    """hydro batch --serial writes one row per (direction, drift, seed) with the statistics run_batch gives on the
    cluster (the CLI's own cluster path is run_batch with an address or a local cluster)."""
    from hydro.cli import main

    out = tmp_path / "batch.csv"
    assert main(["batch", "--tables", small_table_path, "--hs", "2.5", "--tp", "9", "--direction", "0,120",
                 "--seeds", "1,2", "--duration", "60", "--dt", "0.1", "--ramp", "10", "--n-frequencies", "20",
                 "--serial", "--out", str(out)]) == 0
    text = out.read_text()
    assert text.splitlines()[0].startswith("direction_deg,drift_deg,seed,std_sway,")
    rows = np.loadtxt(out, delimiter=",", skiprows=1)
    cases = [MonteCarloCase(IrregularSeaSpec(hs=2.5, tp=9.0, direction_deg=d, seed=s, n_frequencies=20))
             for d in (0.0, 120.0) for s in (1, 2)]
    res = run_batch(small_table_path, cases, duration=60.0, dt=0.1, ramp_s=10.0, client=client)
    expected = np.array([[r["case"]["sea"]["direction_deg"], r["case"]["beta0_deg"], r["case"]["sea"]["seed"], *r["std"],
                          *r["max_abs"], r["elevation_std"], r["elevation_max_abs"]] for r in res])
    assert rows.shape == expected.shape == (4, 15) and np.all(expected[:, 3:] > 0)
    assert np.allclose(rows, expected, rtol=1e-7, atol=0)  # the CSV keeps 8 significant digits


def test_cli_batch_refuses_bad_input(small_table_path, capsys):
    from hydro.cli import main

    assert main(["batch", "--tables", small_table_path, "--hs", "2", "--tp", "9", "--drift", "40", "--serial"]) == 2
    assert "hydro: error: case 0: drift angle beta0 = 40" in capsys.readouterr().err
    assert main(["batch", "--tables", small_table_path, "--hs", "2", "--tp", "9", "--seeds", "1.5"]) == 2
    assert "--seeds" in capsys.readouterr().err
