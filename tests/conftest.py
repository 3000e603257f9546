"""Test-session settings: single-threaded BLAS (the matrices here are small; OpenBLAS threads cost more than they
save and make timings erratic on the 2-core machine)."""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import math

import numpy as np
import pytest


@pytest.fixture(scope="session")
def small_table_path(tmp_path_factory):
    """One small S-175 table (Fn 0.15, lambda/L 0.4-3.0 at 9 frequencies, 13 headings, critical roll damping) for
    the adapter tests (simulation API, FMU, ROS node): built once per test session (~5 s)."""
    from hydro.ship import load_ship
    from hydro.tables.table import build_tables, save_tables

    ship = load_ship("s175")
    lam = np.array([0.4, 0.6, 0.8, 1.0, 1.2, 1.5, 2.0, 2.6, 3.0])
    omega = np.sort(np.sqrt(2 * math.pi * ship.g / (lam * ship.lpp)))
    t = build_tables(ship, [0.15], omega, np.arange(0.0, 180.0001, 15.0), roll_damping="critical", progress=None)
    p = tmp_path_factory.mktemp("small_table") / "s175_small.npz"
    save_tables(t, str(p))
    return str(p)


@pytest.fixture(scope="session")
def s175_database():
    """The S-175 section database on the default frequency grid, with the drift problem: built once per test session and
    shared by the tests that build a Seakeeping of the S-175 on that grid (a database depends on the hull and the
    grid only, not on the speed or the roll damping; a drift database serves zero-drift models as well)."""
    from hydro.ship import load_ship
    from hydro.strip.seakeeping import Seakeeping

    return Seakeeping(load_ship("s175"), 0.0, roll_damping="none", drift=True).database
