"""Test-session settings: single-threaded BLAS (the matrices here are small; OpenBLAS threads cost more than they
save and make timings erratic on the 2-core machine), and one folder of memory fits for the whole run
($HYDRO_MEMORY_CACHE, hydro.timedomain.simulation.load_model_data): the processes the tests start (CLI, ROS nodes,
FMU hosts, the README example) and the test workers fit each table once between them."""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import math
import shutil
import tempfile

import numpy as np
import pytest

_MEMORY_CACHE_ENV = "HYDRO_MEMORY_CACHE"  # hydro.timedomain.simulation.MEMORY_CACHE_ENV (not imported here: the
#                                           variable must be set before the test workers start)


def pytest_configure(config):
    """The first process of the run (the only one, or the controller of the test workers, which inherit its
    environment) makes a fresh folder of memory fits, removed at the end; a folder given by the caller is kept."""
    if not os.environ.get(_MEMORY_CACHE_ENV) and not hasattr(config, "workerinput"):
        folder = tempfile.mkdtemp(prefix="hydro-memory-fits-")
        os.environ[_MEMORY_CACHE_ENV] = folder
        config._hydro_memory_fits = folder


def pytest_unconfigure(config):
    folder = getattr(config, "_hydro_memory_fits", None)
    if folder:
        shutil.rmtree(folder, ignore_errors=True)
        os.environ.pop(_MEMORY_CACHE_ENV, None)


#: the wave lengths (over L) of the small test tables: 9 frequencies from 0.4 to 3.0 L
SMALL_LAMBDA_OVER_L = np.array([0.4, 0.6, 0.8, 1.0, 1.2, 1.5, 2.0, 2.6, 3.0])


def build_small_table(path, fns):
    """A small S-175 table (SMALL_LAMBDA_OVER_L, 13 headings, critical roll damping) at Froude numbers fns."""
    from hydro.ship import load_ship
    from hydro.tables.table import build_tables, save_tables

    ship = load_ship("s175")
    omega = np.sort(np.sqrt(2 * math.pi * ship.g / (SMALL_LAMBDA_OVER_L * ship.lpp)))
    t = build_tables(ship, list(fns), omega, np.arange(0.0, 180.0001, 15.0), roll_damping="critical", progress=None)
    save_tables(t, str(path))
    return str(path)


@pytest.fixture(scope="session")
def small_table_path(tmp_path_factory):
    """One small S-175 table (Fn 0.15, lambda/L 0.4-3.0 at 9 frequencies, 13 headings, critical roll damping) for
    the adapter tests (simulation API, FMU, ROS node): built once per test session (~5 s)."""
    return build_small_table(tmp_path_factory.mktemp("small_table") / "s175_small.npz", [0.15])


#: the Froude numbers of the small three-speed table (the steered ship's tests)
THREE_SPEEDS = (0.12, 0.15, 0.18)


@pytest.fixture(scope="session")
def three_speed_table_path(tmp_path_factory):
    """The small table at three Froude numbers (THREE_SPEEDS) for the steered ship, its FMU and README tests."""
    return build_small_table(tmp_path_factory.mktemp("three_speed_table") / "s175_three_speeds.npz", THREE_SPEEDS)


@pytest.fixture(scope="session")
def s175_database():
    """The S-175 section database on the default frequency grid, with the drift problem: built once per test session and
    shared by the tests that build a Seakeeping of the S-175 on that grid (a database depends on the hull and the
    grid only, not on the speed or the roll damping; a drift database serves zero-drift models as well)."""
    from hydro.ship import load_ship
    from hydro.strip.seakeeping import Seakeeping

    return Seakeeping(load_ship("s175"), 0.0, roll_damping="none", drift=True).database


@pytest.fixture(scope="session")
def fmu_path(small_table_path, tmp_path_factory):
    """The ShipMotions FMU built from the small table, once per session (FMU and drift-range tests)."""
    from fmu.build import build_fmu

    return build_fmu(small_table_path, str(tmp_path_factory.mktemp("fmu") / "ShipMotions.fmu"))
