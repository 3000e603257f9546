"""The fluid-memory fits that load_model_data keeps on disk for other processes ($HYDRO_MEMORY_CACHE): a kept fit
is the fitted one bit for bit, a second process uses it without fitting, a damaged file is refitted, and the key
holds the table content, the table speed, the accuracy target and the fitting code."""

import glob
import os
import subprocess
import sys

import numpy as np
import pytest

import hydro.timedomain.simulation as simulation
from hydro.timedomain.model import MemoryModel
from hydro.timedomain.simulation import MEMORY_CACHE_ENV, load_model_data

ARRAYS = ("A_inf", "B_inf", "C_speed", "Ar", "Br", "Cr")


def _same_fit(a, b):
    for name in ARRAYS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert [tuple(r) for r in a.report] == [tuple(r) for r in b.report]
    assert (a.fitted_order, a.reduction_change) == (b.fitted_order, b.reduction_change)


def test_a_kept_fit_is_the_fitted_one_and_a_damaged_file_is_refitted(small_table_path, tmp_path, monkeypatch):
    fitted = load_model_data(small_table_path).memory  # the fit of the session's table (fitted once per run)
    assert fitted.n_states > 0
    fits = []

    def fit(cls, tables, **kw):  # stands for the fitting code (its result: the real fit of this table)
        fits.append(kw)
        return fitted

    folder = tmp_path / "fits"
    monkeypatch.setenv(MEMORY_CACHE_ENV, str(folder))
    monkeypatch.setattr(MemoryModel, "from_tables", classmethod(fit))
    monkeypatch.setattr(simulation, "_CACHE", {})
    assert load_model_data(small_table_path).memory is fitted and len(fits) == 1
    files = glob.glob(str(folder / "memory-*.npz"))
    assert len(files) == 1 and os.listdir(folder) == [os.path.basename(files[0])]  # no temporary file left

    monkeypatch.setattr(simulation, "_CACHE", {})
    kept = load_model_data(small_table_path).memory
    assert len(fits) == 1 and kept is not fitted
    _same_fit(kept, fitted)

    # another process finds the fit and does not fit again
    code = ("import sys; from hydro.timedomain.model import MemoryModel\n"
            "def no_fit(*a, **k): raise SystemExit('fitted again')\n"
            "MemoryModel.from_tables = no_fit\n"
            "from hydro.timedomain.simulation import load_model_data\n"
            "m = load_model_data(sys.argv[1]).memory\n"
            "print(m.n_states, repr(float(m.Ar.sum())), repr(float(m.Cr[2].sum())))")
    r = subprocess.run([sys.executable, "-c", code, small_table_path], capture_output=True, text=True,
                       env=dict(os.environ), timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == [str(fitted.n_states), repr(float(fitted.Ar.sum())), repr(float(fitted.Cr[2].sum()))]

    # a damaged file (truncated, or not a zip at all) is refitted and written anew
    for damage in (open(files[0], "rb").read()[:100], b"not a fit"):
        with open(files[0], "wb") as f:
            f.write(damage)
        n = len(fits)
        monkeypatch.setattr(simulation, "_CACHE", {})
        assert load_model_data(small_table_path).memory is fitted and len(fits) == n + 1
        monkeypatch.setattr(simulation, "_CACHE", {})
        _same_fit(load_model_data(small_table_path).memory, fitted)
        assert len(fits) == n + 1


def test_the_key_holds_content_speed_target_and_fitting_code(tmp_path, monkeypatch):
    monkeypatch.setenv(MEMORY_CACHE_ENV, str(tmp_path))
    base = ("ab" * 32, 0, 0.99999)
    name = simulation._disk_cache_file(base)
    assert os.path.dirname(name) == str(tmp_path)
    others = {simulation._disk_cache_file(("cd" * 32, 0, 0.99999)), simulation._disk_cache_file(("ab" * 32, 1, 0.99999)),
              simulation._disk_cache_file(("ab" * 32, 0, 0.9999))}
    assert name not in others and len(others) == 3
    monkeypatch.setattr(simulation, "_FIT_CODE", "another version of the fitting code")
    assert simulation._disk_cache_file(base) != name
    monkeypatch.setenv(MEMORY_CACHE_ENV, "")
    assert simulation._disk_cache_file(base) is None
    monkeypatch.delenv(MEMORY_CACHE_ENV)
    assert simulation._disk_cache_file(base) is None


def test_an_unwritable_folder_only_keeps_the_fit_in_the_process(small_table_path, tmp_path, monkeypatch):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    monkeypatch.setenv(MEMORY_CACHE_ENV, str(blocker / "fits"))  # below a regular file: cannot be created
    monkeypatch.setattr(simulation, "_CACHE", {})
    kept = {}
    monkeypatch.setattr(MemoryModel, "from_tables",
                        classmethod(lambda cls, tables, **k: kept.setdefault("m", MemoryModel(
                            *(np.eye(5) for _ in range(3)), np.zeros((0, 0)), np.zeros((0, 5)), np.zeros((5, 0))))))
    data = load_model_data(small_table_path)
    assert data.memory is kept["m"] and not os.path.exists(blocker / "fits")
    assert load_model_data(small_table_path) is data
