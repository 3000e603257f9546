"""Test-session settings: single-threaded BLAS (the matrices here are small; OpenBLAS threads cost more than they
save and make timings erratic on the 2-core machine), and one folder for the whole run, shared by the test processes
(pytest-xdist workers) and the processes the tests start:

- memory-fits/ ($HYDRO_MEMORY_CACHE, hydro.timedomain.simulation.load_model_data): the CLI, ROS node, FMU host and
  README processes and the workers fit each table once between them;
- builds/: the session fixtures' S-175 tables, section database and FMU, built by the first process that needs one
  (under a file lock) and read by the others."""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import contextlib
import fcntl
import math
import pickle
import shutil
import tempfile

import numpy as np
import pytest

_MEMORY_CACHE_ENV = "HYDRO_MEMORY_CACHE"  # hydro.timedomain.simulation.MEMORY_CACHE_ENV (not imported here: the
#                                           variable must be set before the test workers start)
_RUN_FOLDER_ENV = "HYDRO_TEST_RUN_FOLDER"


def pytest_configure(config):
    """The first process of the run (the only one, or the controller of the test workers, which inherit its
    environment) makes the run's folder, removed at the end; a memory-fit folder given by the caller is kept."""
    if hasattr(config, "workerinput") or os.environ.get(_RUN_FOLDER_ENV):
        return
    folder = tempfile.mkdtemp(prefix="hydro-test-run-")
    config._hydro_run_folder = folder
    os.environ[_RUN_FOLDER_ENV] = folder
    if not os.environ.get(_MEMORY_CACHE_ENV):
        os.environ[_MEMORY_CACHE_ENV] = os.path.join(folder, "memory-fits")
        config._hydro_memory_fits = True


def pytest_unconfigure(config):
    folder = getattr(config, "_hydro_run_folder", None)
    if folder:
        shutil.rmtree(folder, ignore_errors=True)
        os.environ.pop(_RUN_FOLDER_ENV, None)
        if getattr(config, "_hydro_memory_fits", False):
            os.environ.pop(_MEMORY_CACHE_ENV, None)


@contextlib.contextmanager
def built_once(name):
    """The path of the run's build `name` (in builds/), held under an exclusive lock across the run's processes:
    the caller builds it there if it does not exist yet; the other processes wait, then find it."""
    folder = os.path.join(os.environ[_RUN_FOLDER_ENV], "builds")
    os.makedirs(folder, exist_ok=True)
    with open(os.path.join(folder, name + ".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield os.path.join(folder, name)
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


@contextlib.contextmanager
def _into(path):
    """A path of the same file name in a fresh folder beside path; when the build succeeded, the files it wrote
    there (the build and any files beside it, e.g. the FMU's OSP model description) are moved beside path, the
    build itself last (another process never finds a half-written build, nor one without its side files)."""
    folder = os.path.dirname(path)
    partial = tempfile.mkdtemp(dir=folder)
    target = os.path.join(partial, os.path.basename(path))
    try:
        yield target
        for name in sorted(os.listdir(partial), key=lambda n: n == os.path.basename(path)):
            os.replace(os.path.join(partial, name), os.path.join(folder, name))
    finally:
        shutil.rmtree(partial, ignore_errors=True)


def _pickled_once(name, build):
    """build() once per run (the run's own folder, written by these fixtures only), unpickled by the others."""
    with built_once(name + ".pickle") as path:
        if not os.path.exists(path):
            obj = build()
            with open(path + ".tmp", "wb") as f:
                pickle.dump(obj, f, protocol=pickle.HIGHEST_PROTOCOL)
            os.replace(path + ".tmp", path)
            return obj
    with open(path, "rb") as f:
        return pickle.load(f)


#: the wave lengths (over L) of the small test tables: 9 frequencies from 0.4 to 3.0 L
SMALL_LAMBDA_OVER_L = np.array([0.4, 0.6, 0.8, 1.0, 1.2, 1.5, 2.0, 2.6, 3.0])


def build_small_table_arrays(fns):
    """The arrays (hydro.tables.table.build_tables) of a small S-175 table (SMALL_LAMBDA_OVER_L, 13 headings,
    critical roll damping) at Froude numbers fns."""
    from hydro.ship import load_ship
    from hydro.tables.table import build_tables

    ship = load_ship("s175")
    omega = np.sort(np.sqrt(2 * math.pi * ship.g / (SMALL_LAMBDA_OVER_L * ship.lpp)))
    return build_tables(ship, list(fns), omega, np.arange(0.0, 180.0001, 15.0), roll_damping="critical",
                        progress=None)


def build_small_table(path, fns):
    """The small S-175 table (build_small_table_arrays) at Froude numbers fns, saved to path."""
    from hydro.tables.table import save_tables

    save_tables(build_small_table_arrays(fns), str(path))
    return str(path)


@pytest.fixture(scope="session")
def small_table_arrays():
    """The arrays of the small S-175 table (Fn 0.15, lambda/L 0.4-3.0 at 9 frequencies, 13 headings, critical roll
    damping) as build_tables returns them, before any file: built once per test run (~5 s)."""
    return _pickled_once("s175_small_arrays", lambda: build_small_table_arrays([0.15]))


@pytest.fixture(scope="session")
def small_table_path(small_table_arrays):
    """The small S-175 table (small_table_arrays) as a file, for the adapter tests (simulation API, FMU, ROS node)
    and every test that needs an S-175 table at one speed."""
    from hydro.tables.table import save_tables

    with built_once("s175_small.npz") as path:
        if not os.path.exists(path):
            with _into(path) as partial:
                save_tables(small_table_arrays, partial)
    return path


#: the Froude numbers of the small three-speed table (the steered ship's tests)
THREE_SPEEDS = (0.12, 0.15, 0.18)


@pytest.fixture(scope="session")
def three_speed_table_path():
    """The small table at three Froude numbers (THREE_SPEEDS) for the steered ship, its FMU and README tests."""
    with built_once("s175_three_speeds.npz") as path:
        if not os.path.exists(path):
            with _into(path) as partial:
                build_small_table(partial, THREE_SPEEDS)
    return path


@pytest.fixture(scope="session")
def s175_database():
    """The S-175 section database on the default frequency grid, with the drift problem: built once per test run and
    shared by the tests that build a Seakeeping of the S-175 on that grid (a database depends on the hull and the
    grid only, not on the speed or the roll damping; a drift database serves zero-drift models as well)."""
    def build():
        from hydro.ship import load_ship
        from hydro.strip.seakeeping import Seakeeping

        return Seakeeping(load_ship("s175"), 0.0, roll_damping="none", drift=True).database

    return _pickled_once("s175_database", build)


@pytest.fixture(scope="session")
def fmu_path(small_table_path):
    """The ShipMotions FMU built from the small table, once per run (FMU and drift-range tests)."""
    from fmu.build import build_fmu

    with built_once("ShipMotions.fmu") as path:
        if not os.path.exists(path):
            with _into(path) as partial:
                build_fmu(small_table_path, partial)
    return path


#: the test files that take longest (pytest --durations, in that order), run first: the test workers (each file
#: whole in one of them, --dist loadfile) then end together instead of one waiting for a long file begun last
LONGEST_FILES = ("test_cli.py", "test_fmu.py", "test_autopilot.py", "test_coupled.py", "test_timedomain.py",
                 "test_drift_section.py", "test_following_seas.py", "test_fd_td_drift.py", "test_drift_strip.py",
                 "test_run.py", "test_ros2_node.py", "test_export.py", "test_veres_comparison.py")


def pytest_collection_modifyitems(config, items):
    """The longest files first (LONGEST_FILES), the others after them in their usual order; within a file the
    order is kept."""
    rank = {name: k for k, name in enumerate(LONGEST_FILES)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))
