"""Batches beyond one machine on Dask distributed: table building (the 2D section solves, one task per section)
and Monte-Carlo batches of time-domain runs (one task per sea-state case).

A local cluster is started by default; `address` (e.g. "tcp://scheduler:8786") or an existing
`distributed.Client` uses a running one. The tasks are the same pure functions as the serial path, each with one
BLAS thread, and results are gathered in submission order, so a batch gives the same arrays as the serial path
(tests/test_batch.py checks equality, not closeness). Inputs are checked before anything is submitted.

    from hydro.batch import build_tables_distributed, MonteCarloCase, run_batch
    from hydro.timedomain import IrregularSeaSpec
    tables = build_tables_distributed(ship, [0.15], omega, chi_deg)              # local cluster
    results = run_batch("s175.npz", [MonteCarloCase(IrregularSeaSpec(hs=3, tp=10, seed=s)) for s in range(100)],
                        duration=3600.0, address="tcp://scheduler:8786")

Remote workers receive the table file's bytes (not its path), so no shared file system is needed.
"""

from __future__ import annotations

import contextlib
import hashlib
import math
import os
import tempfile
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from hydro.timedomain.simulation import IrregularSeaSpec

__all__ = ["MonteCarloCase", "run_case", "run_batch", "build_tables_distributed", "distributed_map", "dask_client"]


# ------------------------------------------------------------------ cluster
@contextlib.contextmanager
def dask_client(client=None, address: str | None = None, n_workers: int | None = None,
                processes: bool = True):
    """A distributed.Client: the one given, one connected to `address`, or a new local cluster of n_workers
    single-threaded workers (default: the cores); what is created here is closed on exit."""
    if client is not None:
        yield client
        return
    try:
        from distributed import Client, LocalCluster
    except ImportError as exc:  # pragma: no cover - dask is a dependency
        raise RuntimeError("hydro.batch needs dask[distributed] (pip install 'dask[distributed]')") from exc
    if address is not None:
        if not isinstance(address, str) or not address.strip():
            raise ValueError(f"scheduler address must be a non-empty string, got {address!r}")
        c = Client(address)
        try:
            yield c
        finally:
            c.close()
        return
    n = n_workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=processes,
                           dashboard_address=":0")  # any free port: several clusters may run
    c = Client(cluster)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


def _single_blas_call(fn, job):
    """fn(job) with one BLAS thread (as the serial path and the worker processes of strip_theory.parallel_map)."""
    from hydro.timedomain.model import _blas_controller

    with _blas_controller().limit(limits=1, user_api="blas"):
        return fn(job)


@contextlib.contextmanager
def distributed_map(client):
    """Within the block, hydro.strip.strip_theory.parallel_map (the per-section 2D solves of the section database
    and of the scattering problems) runs its jobs as tasks on the client's cluster, results in job order."""
    from hydro.strip.strip_theory import JOB_MAP
    from hydro.timedomain.model import _blas_controller

    def mapper(fn, jobs):
        futures = client.map(_single_blas_call, [fn] * len(jobs), jobs, pure=False)
        return client.gather(futures)

    token = JOB_MAP.set(mapper)
    try:
        with _blas_controller().limit(limits=1, user_api="blas"):  # in-process workers share this process
            yield
    finally:
        JOB_MAP.reset(token)


def build_tables_distributed(ship, fns, omega, chi_deg, *, client=None, address: str | None = None,
                             n_workers: int | None = None, processes: bool = True, **kwargs):
    """hydro.tables.table.build_tables with its 2D section solves on a Dask cluster (arguments as build_tables;
    client / address / n_workers / processes as dask_client). Same arrays as the serial build."""
    from hydro.tables.table import build_tables

    _check_table_inputs(fns, omega, chi_deg)
    with dask_client(client, address, n_workers, processes) as c, distributed_map(c):
        return build_tables(ship, fns, omega, chi_deg, workers=1, **kwargs)


def _check_table_inputs(fns, omega, chi_deg):
    for name, v in (("fns", fns), ("omega", omega), ("chi_deg", chi_deg)):
        a = np.atleast_1d(np.asarray(v, float))
        if a.size == 0 or not np.all(np.isfinite(a)):
            raise ValueError(f"tables: {name} must be a non-empty list of finite numbers")


# ------------------------------------------------------------------ Monte-Carlo time-domain runs
@dataclass(frozen=True)
class MonteCarloCase:
    """One irregular-sea run: the sea state (hydro.timedomain.simulation.IrregularSeaSpec: spectrum, hs, tp, the
    direction the waves come from, spreading, components, seed), the ship's heading_deg and drift angle beta0_deg.
    The sea state is checked against the table by the simulation's own check (check_wave_spec) before submission."""

    sea: "IrregularSeaSpec"
    heading_deg: float = 0.0
    beta0_deg: float = 0.0

    def check(self, index: int | None = None):
        from hydro.timedomain.simulation import IrregularSeaSpec

        where = "" if index is None else f"case {index}: "
        if not isinstance(self.sea, IrregularSeaSpec):
            raise ValueError(f"{where}sea must be an IrregularSeaSpec, got {type(self.sea).__name__}")
        for name in ("heading_deg", "beta0_deg"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(v):
                raise ValueError(f"{where}{name} must be a finite number, got {v!r}")


def _series_statistics(res: dict, skip: int) -> dict:
    q = res["motions"][skip:]
    e = res["wave_elevation"][skip:]
    return {"std": q.std(axis=0), "max_abs": np.abs(q).max(axis=0), "elevation_std": float(e.std()),
            "elevation_max_abs": float(np.abs(e).max())}


def run_case(table, case: MonteCarloCase, duration: float, dt: float = 0.05, ramp_s: float = 30.0,
             fn_index: int = 0, keep_series: bool = False) -> dict:
    """One run: the table (a file path, or the file's bytes), the sea state of `case` ramped up over ramp_s
    seconds, `duration` seconds after the ramp (ShipMotionModel.run). Returns the motions' standard deviation and
    largest |value| per mode (hydro.constants.MODES) and of the wave elevation after the ramp, and the
    time series when keep_series."""
    from hydro.timedomain.simulation import ShipSimulation

    path = _table_path(table)
    sim = ShipSimulation.from_file(path, dt=dt, fn_index=fn_index, heading_deg=case.heading_deg,
                                   beta0_deg=case.beta0_deg)
    sim.set_waves(case.sea, ramp_s=ramp_s)
    skip = int(round(ramp_s / dt))
    n = skip + int(round(duration / dt))
    res = sim.model.run(n)
    out = {"case": asdict(case), **_series_statistics(res, skip)}
    if keep_series:
        out["series"] = res
    return out


_TABLE_FILES: dict = {}


def _table_path(table) -> str:
    """A path to the table: the path given, or the bytes written once per process to a file named by their hash."""
    if isinstance(table, (str, os.PathLike)):
        return os.fspath(table)
    data = bytes(table)
    key = hashlib.sha256(data).hexdigest()
    path = _TABLE_FILES.get(key)
    if path is None or not os.path.isfile(path):
        fd, path = tempfile.mkstemp(prefix=f"hydro-table-{key[:12]}-", suffix=".npz")
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        _TABLE_FILES[key] = path
    return path


def _run_case_task(case, table=None, **kwargs):
    """run_case with one BLAS thread (the task of run_batch, on a worker or in this process)."""
    return _single_blas_call(lambda c: run_case(table, c, **kwargs), case)


def run_batch(table_path: str, cases, duration: float, dt: float = 0.05, ramp_s: float = 30.0, fn_index: int = 0,
              keep_series: bool = False, *, client=None, address: str | None = None, n_workers: int | None = None,
              processes: bool = True, serial: bool = False) -> list[dict]:
    """run_case for every case, in case order: on a Dask cluster (client / address / a local cluster of n_workers),
    or in this process when serial=True. The table file is read and checked first (hydro.tables.table.TableError
    for a bad file), the cases, duration, dt and ramp are checked before anything runs."""
    from hydro.tables.table import load_tables

    cases = list(cases)
    if not cases:
        raise ValueError("run_batch: no cases given")
    for i, c in enumerate(cases):
        if not isinstance(c, MonteCarloCase):
            raise ValueError(f"case {i}: expected a MonteCarloCase, got {type(c).__name__}")
        c.check(i)
    for name, v in (("duration", duration), ("dt", dt)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"run_batch: {name} must be a positive number of seconds, got {v!r}")
    if not (isinstance(ramp_s, (int, float)) and math.isfinite(ramp_s) and ramp_s >= 0):
        raise ValueError(f"run_batch: ramp_s must be a non-negative number of seconds, got {ramp_s!r}")
    from hydro.timedomain.simulation import InputError, ShipSimulation

    t = load_tables(table_path)  # TableError names the file
    if not 0 <= int(fn_index) < t.fn.size:
        raise ValueError(f"run_batch: fn_index {fn_index} outside the table's {t.fn.size} Froude number(s)")
    sim = ShipSimulation.from_file(table_path, dt=dt, fn_index=int(fn_index))  # memory fit cached per table
    for i, c in enumerate(cases):  # the table's drift and period ranges, the steepness limit
        try:
            sim.check_drift(c.beta0_deg)
            sim.check_waves(c.sea)
        except InputError as exc:
            raise ValueError(f"case {i}: {exc}") from None
    kw = dict(duration=float(duration), dt=float(dt), ramp_s=float(ramp_s), fn_index=int(fn_index),
              keep_series=bool(keep_series))
    if serial:
        return [_run_case_task(c, table=table_path, **kw) for c in cases]
    with open(table_path, "rb") as fh:
        data = fh.read()
    with dask_client(client, address, n_workers, processes) as cl:
        table = cl.scatter(data, broadcast=True)
        futures = cl.map(_run_case_task, cases, table=table, pure=False, **kw)
        return cl.gather(futures)
