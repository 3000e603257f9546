"""Generated bad inputs at the library's input surfaces (contour files, ship files, table files, command-line sizes
and values) under a time bound, and the reproducers of the robustness audit as regression tests.

Each surface asserts: no traceback, no hang, no NaN with a zero exit, no input overwritten, and a refusal whose
message names the input. The cases come from tests/fuzz_cases.py (seeded); bench/fuzz_report.py prints the same
tally as the table of docs/robustness.md.
"""

from __future__ import annotations

import json
import math
import os
import zipfile

import numpy as np
import pytest

import fuzz_cases as fc
from hydro import limits
from hydro.cli import main
from hydro.section.geometry import GeometryError, SectionContour
from hydro.ship.shipfile import ShipFileError
from hydro.tables.table import TableError, load_tables

S175_OFFSETS = os.path.join(os.path.dirname(__file__), os.pardir, "hydro", "data", "s175_offsets.csv")


def _assert_clean(tally):
    bad = [f for f in tally.failures]
    assert not bad, "\n".join(f"{s} | {lab} | {o} | {d}" for s, lab, o, d in bad[:10])


@pytest.fixture(scope="module")
def synthetic_table_path(tmp_path_factory):
    p = tmp_path_factory.mktemp("fuzz") / "synthetic.npz"
    np.savez(p, **fc.synthetic_table())
    return str(p)


# ------------------------------------------------------------------------------------------------ table files
def test_the_synthetic_table_is_valid(synthetic_table_path):
    t = load_tables(synthetic_table_path)
    assert t.A1.shape == (1, 3, 6, 5, 5) and t.metadata["ship"]["name"] == "synthetic"
    small = fc.synthetic_table(n_grid=20)
    p = synthetic_table_path.replace(".npz", "_short_grid.npz")
    np.savez(p, **small)
    with pytest.raises(TableError, match="'omega_grid' must be a list of 24 to"):
        load_tables(p)


def test_fuzz_table_files(tmp_path):
    rng = np.random.default_rng(20261216)
    tally = fc.Tally()
    for label, path, needles in fc.table_cases(rng, 120, str(tmp_path)):
        outcome, detail = fc.run_library(lambda: load_tables(path), needles, (TableError,), seconds=20,
                                         check=lambda t: all(np.all(np.isfinite(v)) for k, v in t.arrays.items()
                                                             if k != "metadata"))
        tally.add("table files (load_tables)", label, outcome, detail)
    counts = tally.counts["table files (load_tables)"]
    assert counts["clear"] >= 100  # nearly every corruption is refused ("negate" of a zero member is no change)
    _assert_clean(tally)


def test_fuzz_table_files_through_the_cli(tmp_path):
    rng = np.random.default_rng(7)
    tally = fc.Tally()
    cmds = [["simulate", "--duration", "1"], ["memory"], ["rao", "--fn", "0.1"], ["coefficients", "--fn", "0.1"]]
    # a mutation the schema accepts (e.g. F_tau negated) would start a memory fit of the synthetic table in
    # simulate/memory (~30 s, valid work, not a hang): those go through rao/coefficients, which read the table only
    for k, (label, path, needles) in enumerate(fc.table_cases(rng, 24, str(tmp_path))):
        argv = cmds[k % len(cmds)] + ["--tables", path]
        if k % 4 < 2 and fc.run_library(lambda: load_tables(path), [], (TableError,))[0] == "accepted":
            argv = cmds[2 + k % 2] + ["--tables", path]
        outcome, detail = fc.run_cli(argv, needles, inputs=[path], seconds=20)
        tally.add("table files (CLI)", label, outcome, detail)
    _assert_clean(tally)


def test_a_fifo_as_table_is_refused_by_the_cli_without_blocking(tmp_path):
    """Reproducer: a FIFO as a table hung `hydro simulate` (the file was hashed before it was checked); in a child
    process with a timeout, as a user would run it."""
    path = str(tmp_path / "fifo.npz")
    os.mkfifo(path)
    outcome, detail = fc.run_subprocess(["simulate", "--tables", path, "--duration", "1"],
                                        ["not a regular file"], seconds=60)
    assert outcome == "clear", detail


@pytest.mark.parametrize("special", ["fifo", "dev_zero", "directory"])
def test_table_path_that_is_not_a_regular_file_is_refused_without_blocking(tmp_path, special):
    """Reproducer: a FIFO or /dev/zero as a table hung load_model_data and load_tables."""
    from hydro.timedomain.simulation import load_model_data

    if special == "fifo":
        path = str(tmp_path / "fifo.npz")
        os.mkfifo(path)
    else:
        path = "/dev/zero" if special == "dev_zero" else str(tmp_path)
    for load in (load_model_data, load_tables):
        with fc.time_bound(10), pytest.raises(TableError, match="not a regular file"):
            load(path)


def _mutated(tmp_path, base, **changes):
    d = dict(base)
    d.update(changes)
    p = tmp_path / "t.npz"
    np.savez(p, **d)
    return str(p)


@pytest.mark.parametrize("change, needle", [
    (lambda d: {"M": -d["M"]}, "'M'.*positive definite"),
    (lambda d: {"M": 0 * d["M"]}, "'M'.*non-zero"),
    (lambda d: {"C": d["C"] != 0}, "'C' has dtype bool"),
    (lambda d: {"speed": d["speed"] * 1e6}, "'speed' does not equal"),
    (lambda d: {"omega": d["omega"][::-1].copy()}, "'omega'.*increase strictly"),
    (lambda d: {"A1": d["A1"].astype(str)}, "'A1' has dtype"),
    (lambda d: {"A1": d["A1"][:, :, :-1]}, r"'A1' has shape \(1, 3, 5, 5, 5\); expected \(1, 3, 6, 5, 5\)"),
    (lambda d: {"B1": -d["B1"]}, "'B1'.*diagonal damping"),
    (lambda d: {"metadata": np.array("[1, 2]")}, "JSON object, got a JSON list"),
    (lambda d: {"metadata": np.array(json.dumps({k: v for k, v in json.loads(str(d['metadata'])).items()
                                                   if k != "ship"}))}, "metadata 'ship' is missing"),
    (lambda d: {"A1": d["A1"].astype(object)}, "object or structured arrays are not allowed"),
])
def test_weak_table_validation_reproducers(tmp_path, change, needle):
    """Reproducers: M = -M, M = 0, a bool C, a speed x 1e6 were accepted; metadata of the wrong JSON type and a
    metadata without 'ship' failed late with AttributeError/KeyError; reversed omega and wrong shapes gave cryptic
    messages; string-typed arrays a TypeError."""
    base = fc.synthetic_table()
    with pytest.raises(TableError, match=needle):
        load_tables(_mutated(tmp_path, base, **change(base)))


def test_random_bytes_do_not_suggest_loading_unsafely(tmp_path):
    p = tmp_path / "r.npz"
    p.write_bytes(np.random.default_rng(1).integers(0, 256, 3000, dtype=np.uint8).tobytes())
    with pytest.raises(TableError) as e:
        load_tables(str(p))
    assert "pickle" not in str(e.value).lower() and "unsafe" not in str(e.value).lower()
    assert "is not a table file" in str(e.value)


def test_a_huge_extra_member_is_refused_from_the_zip_directory_before_loading(tmp_path):
    """Reproducer: a 2.8 MB file with an extra 2 GiB member was loaded in full (2.2 GB RSS). The member sizes are
    bounded from the zip directory and the .npy headers: the refusal is immediate and allocates nothing large."""
    import time
    import tracemalloc

    base = fc.synthetic_table()
    p = tmp_path / "big.npz"
    np.savez(p, **base)
    with zipfile.ZipFile(p, "a", compression=zipfile.ZIP_DEFLATED, compresslevel=1) as zf:  # 2 GiB of zeros
        with zf.open("junk.npy", "w", force_zip64=True) as fh:
            n = 2 * 1024**3 // 8
            header = io_header(n)
            fh.write(header)
            block = bytes(1 << 24)
            for _ in range(2 * 1024**3 // len(block)):
                fh.write(block)
    assert os.path.getsize(p) < 10 * 1024**2
    tracemalloc.start()
    t0 = time.perf_counter()
    try:
        with pytest.raises(TableError, match="junk.*not part of the format"):
            load_tables(str(p))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert time.perf_counter() - t0 < 5.0
    assert peak < 50 * 1024**2  # the file's bytes and the headers, not the member


def io_header(n):
    import io

    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": "<f8", "fortran_order": False, "shape": (n,)})
    return buf.getvalue()


def test_a_member_bigger_than_its_header_is_refused(tmp_path):
    base = fc.synthetic_table()
    p = tmp_path / "lie.npz"
    np.savez(p, **base)
    with zipfile.ZipFile(p, "a") as zf:  # a header for 1 value followed by 1 MB of data
        zf.writestr("liar.npy", io_header(1) + bytes(1 << 20))
    with pytest.raises(TableError, match="'liar' holds .* bytes, more than its header"):
        load_tables(str(p))


def test_save_tables_refuses_what_load_tables_would_refuse(tmp_path):
    from hydro.tables.table import save_tables

    base = fc.synthetic_table()
    base["M"] = -base["M"]
    with pytest.raises(TableError, match="positive definite"):
        save_tables(base, str(tmp_path / "x.npz"))
    assert not os.listdir(tmp_path)


def test_a_negative_mass_table_no_longer_gives_nan_rows_with_exit_0(tmp_path, capsys):
    """Reproducer: `hydro simulate` on a table with a negative mass matrix wrote NaN rows and exited 0."""
    base = fc.synthetic_table()
    p = _mutated(tmp_path, base, M=-base["M"])
    assert main(["simulate", "--tables", p, "--duration", "2", "--out", str(tmp_path / "o.csv")]) == 2
    assert "positive definite" in capsys.readouterr().err
    assert not (tmp_path / "o.csv").exists()


# ------------------------------------------------------------------------------------------------ contours
def test_fuzz_contour_files(tmp_path):
    rng = np.random.default_rng(11)
    tally = fc.Tally()
    for k, (label, text, expect_error) in enumerate(fc.contour_cases(rng, 60)):
        p = str(tmp_path / f"c{k}.csv")
        with open(p, "w") as fh:
            fh.write(text)
        outcome, detail = fc.run_cli(["section", "--contour", p, "--kr", "0.5,1.0"], [p, "contour"], inputs=[p],
                                     seconds=20)
        if expect_error and outcome == "accepted":
            outcome, detail = "unclear", "a bad contour was accepted: " + detail
        if not expect_error and outcome == "clear":
            outcome, detail = "unclear", "a valid contour was refused: " + detail
        tally.add("contour files (hydro section)", label, outcome, detail)
    _assert_clean(tally)
    assert tally.counts["contour files (hydro section)"]["accepted"] >= 5  # the valid draws went through


def test_spike_contour_is_refused():
    """Reproducer: a 1e-12 m wide spike gave a negative added mass of -1.5e6 instead of an error."""
    with pytest.raises(GeometryError, match=r"only 2e-12 m wide.*spike"):
        SectionContour([0.0, 1e-12, 1.0, 1.0], [1.5, 1.0, 1.0, 0.0], name="spike")
    with pytest.raises(GeometryError, match="too thin"):
        SectionContour([0.0, 1e-5, 1e-5], [1.0, 1.0, 0.0], name="sliver")


def test_a_thin_wedge_of_a_fine_hull_end_is_accepted():
    """A wedge of 1 deg half-angle (the end stations of a fine hull) is not a spike."""
    alpha = math.radians(1.0)
    z = np.linspace(1.0, 0.0, 30)
    c = SectionContour((1.0 - z) * math.tan(alpha), z, name="wedge")
    assert c.area > 0


def test_self_intersection_check_agrees_with_all_pairs_on_random_polylines():
    """The grid-based check against the brute-force test of every pair of non-adjacent segments."""
    from hydro.section import geometry as G

    def brute(p):
        a, b = p[:-1], p[1:]
        i, j = np.triu_indices(len(a), k=2)
        scale = np.max(np.abs(p)) + 1.0
        eps = 1e-12 * scale * scale
        o1, o2 = G._orient(a[i], b[i], a[j]), G._orient(a[i], b[i], b[j])
        o3, o4 = G._orient(a[j], b[j], a[i]), G._orient(a[j], b[j], b[i])
        return bool(np.any((o1 * o2 < -eps) & (o3 * o4 < -eps)))

    rng = np.random.default_rng(3)
    positives = 0
    for k in range(400):
        n = int(rng.integers(4, 40))
        p = np.cumsum(rng.normal(size=(n, 2)), axis=0) if k % 2 else rng.random((n, 2)) * 10.0 ** rng.uniform(-3, 3)
        want = brute(p)
        positives += want
        assert G._segments_intersect(p) == want, p
    assert 50 < positives < 390


def test_long_contours_are_checked_in_bounded_time_and_memory():
    """Reproducer: a 10 000-point contour ran out of memory in an O(n^2) self-intersection check."""
    import time

    th = np.linspace(0, np.pi / 2, 10_000)
    t0 = time.perf_counter()
    SectionContour(np.sin(th), np.cos(th))
    assert time.perf_counter() - t0 < 5.0
    th = np.linspace(0, np.pi / 2, limits.MAX_CONTOUR_POINTS + 1)
    with pytest.raises(ValueError, match="more than the limit"):
        SectionContour(np.sin(th), np.cos(th))


# ------------------------------------------------------------------------------------------------ ship files
def test_fuzz_ship_files(tmp_path):
    from hydro.ship import load_ship

    offsets = os.path.abspath(S175_OFFSETS)
    good = tmp_path / "good.toml"
    good.write_text(fc.ship_text(offsets))
    assert load_ship(str(good)).bilge_keels.width == 0.45
    rng = np.random.default_rng(5)
    tally = fc.Tally()

    def sane(ship):
        return (all(math.isfinite(v) and v > 0 for v in (ship.lpp, ship.beam, ship.draft, ship.mass, ship.kg,
                                                         ship.gm, ship.kxx, ship.kyy, ship.kzz))
                and 950 <= ship.rho <= 1100 and (ship.bilge_keels is None or ship.bilge_keels.width < 0.1 * ship.beam))

    for k, (label, text, key) in enumerate(fc.ship_cases(rng, 70, offsets)):
        p = tmp_path / f"s{k}.toml"
        p.write_text(text)
        outcome, detail = fc.run_library(lambda: load_ship(str(p)), [key, "toml", "[loading]"], (ShipFileError,),
                                         seconds=20, check=sane)
        tally.add("ship files (load_ship)", label, outcome, detail)
    _assert_clean(tally)


def test_bilge_keel_width_is_checked_against_the_beam(tmp_path):
    """Reproducer: [bilge_keels] width = 1e6 was accepted."""
    from hydro.ship import load_ship

    text = fc.ship_text(os.path.abspath(S175_OFFSETS)).replace("width = 0.45", "width = 1e6")
    p = tmp_path / "bk.toml"
    p.write_text(text)
    with pytest.raises(ShipFileError, match=r"key 'width' = 1e\+06 m exceeds 0.1 x the beam"):
        load_ship(str(p))
    p.write_text(text.replace("beam = 25.4\n", ""))  # beam from the offsets
    with pytest.raises(ShipFileError, match="key 'width'"):
        load_ship(str(p))


# ------------------------------------------------------------------------------------------------ CLI values
def _cli_cases(rng, table):
    """(argv, needles) with one option set to a bad value; the other options valid and cheap."""
    B = fc.BAD_NUMBERS
    pick = lambda: B[int(rng.integers(len(B)))]  # noqa: E731
    cases = []
    section_opts = ["--panels", "--lid", "--roll-centre-z", "--tau0", "--nu0", "--radius", "--kr"]
    for _ in range(40):
        opt = section_opts[int(rng.integers(len(section_opts)))]
        cases.append((["section", "--kr", "0.5", opt, pick()], [opt]))
    # simulate: the values refused before the table's memory fit (the others are the simulation API's inputs)
    not_finite = ["nan", "inf", "-inf", "abc", "", "1e999", "0x10", "--", "+nan"]
    for _ in range(20):
        opt = ["--duration", "--dt"][int(rng.integers(2))]
        argv = ["simulate", "--tables", table, "--waves", "none", "--duration", "1", opt, pick()]
        cases.append((argv, [opt]))
    for _ in range(15):
        key = ["hs", "tp", "dir", "n", "gamma", "s", "ramp"][int(rng.integers(7))]
        v = not_finite[int(rng.integers(len(not_finite)))]
        cases.append((["simulate", "--tables", table, "--duration", "1", "--waves",
                       f"jonswap:hs=2,tp=8,dir=90,{key}={v}"], ["--waves", key]))
    for _ in range(25):
        opt = ["--kg", "--gm", "--kxx", "--kyy", "--roll-damping-fraction", "--roll-amplitude", "--workers"][
            int(rng.integers(7))]
        v = pick()
        if v in ("1e-300",) or (v in ("0", "-0") and opt == "--roll-damping-fraction"):
            v = "nan"  # valid values would start a 13 s strip-theory run; this surface fuzzes the refusals
        cases.append((["rao", "--wavelength-ratio", "1.0", "--heading", "0", opt, v], [opt, "GM", "KG"]))
    for _ in range(20):
        opt = ["--heading", "--wavelength-ratio", "--drift", "--fn"][int(rng.integers(4))]
        v = pick() if rng.random() < 0.7 else ["0:1e6:1e-3", ",".join(["1"] * 6000), "5:1:1", "1:2:0"][
            int(rng.integers(4))]
        cmd = ["rao", "coefficients"][int(rng.integers(2))]
        cases.append(([cmd, "--tables", table, "--fn", "0.1", opt, v], [opt, "--fn"]))
    for _ in range(10):
        opt = ["--max-order", "--r2"][int(rng.integers(2))]
        v = pick()
        if opt == "--r2" and v == "1e-300":
            v = "1"  # 1e-300 is a valid (if useless) target: it would start the fit
        cases.append((["memory", "--tables", table, opt, v], [opt]))
    return cases


def test_fuzz_cli_values(synthetic_table_path):
    rng = np.random.default_rng(99)
    tally = fc.Tally()
    for argv, needles in _cli_cases(rng, synthetic_table_path):
        outcome, detail = fc.run_cli(argv, needles, inputs=[synthetic_table_path], seconds=20)
        tally.add("CLI values and sizes", " ".join(argv[-2:]), outcome, detail)
    _assert_clean(tally)


@pytest.mark.parametrize("argv, needle", [
    (["section", "--lid", "1000000"], "--lid"),
    (["section", "--lid", "-3"], "--lid"),
    (["section", "--panels", "20000"], "--panels"),
    (["section", "--panels", "1000000"], "--panels"),
    (["section", "--panels", "1000", "--kr", "0.1:3:0.01"], "work limit"),
    (["section", "--roll-centre-z", "1e300"], "roll-centre-z"),
    (["rao", "--roll-damping-fraction", "nan"], "--roll-damping-fraction"),
    (["rao", "--roll-damping-fraction", "1e300"], "--roll-damping-fraction"),
    (["rao", "--roll-damping-fraction", "-0.1"], "--roll-damping-fraction"),
    (["rao", "--kg", "nan"], "--kg must be a finite number"),
    (["rao", "--wavelength-ratio", "0.3:3:0.00003"], "--wavelength-ratio"),
    (["rao", "--heading", "0:180:0.1", "--wavelength-ratio", "0.3:3:0.01"], "wave points"),
    (["coefficients", "--heading", "0:180:0.1", "--nu-l", "1:20:0.01"], "wave points"),
    (["tables", "--fn", "0:0.5:0.001", "--heading", "0:180:0.1", "--wavelength-ratio", "0.3:3:0.001",
      "--out", "x.npz"], "wave points"),
])
def test_cli_size_and_value_reproducers(argv, needle, capsys):
    """Reproducers of hangs, memory errors and accepted nonsense: each is refused before any solve."""
    with fc.time_bound(20):
        assert main(argv) == 2
    assert needle in capsys.readouterr().err


def test_a_large_table_grid_is_refused_before_any_section_is_solved():
    """Reproducer: a 60 GiB `hydro tables` grid whose lists are each under the cap ran out of memory."""
    from hydro.ship import load_ship
    from hydro.tables.table import build_tables

    ship = load_ship("s175")
    with fc.time_bound(10), pytest.raises(limits.BudgetError, match="wave points"):
        build_tables(ship, np.linspace(0, 0.3, 40), np.linspace(0.3, 1.5, 250), np.arange(0, 181, 1.0),
                     beta0_deg=np.linspace(-10, 10, 40), progress=None)
    # xi alone: 1 x 5000 x 10 x 1000 x 5 complex128 = 4.0e9 bytes = 3.7 GiB
    with fc.time_bound(10), pytest.raises(limits.BudgetError, match=r"needs 3\.7 GiB of arrays"):
        build_tables(ship, [0.15], np.linspace(0.3, 1.5, 1000), np.arange(0, 180, 18.0),
                     beta0_deg=np.linspace(-10, 10, 5000), progress=None)


@pytest.mark.parametrize("extra, needle", [(["--duration", "1e7"], "--duration"), (["--dt", "1e-9"], "--dt")])
def test_simulation_run_length_is_bounded(synthetic_table_path, extra, needle, capsys):
    with fc.time_bound(10):
        assert main(["simulate", "--tables", synthetic_table_path, *extra]) == 2
    err = capsys.readouterr().err
    assert needle in err and "steps" in err


def test_memory_order_is_bounded_in_the_library():
    from hydro.timedomain.memory import fit_state_space

    w = np.linspace(0.1, 3, 20)
    A = np.ones((20, 5, 5))
    with pytest.raises(limits.BudgetError, match="max_order"):
        fit_state_space(w, A, A, A[0], A[0], max_order=1000)


def test_waves_n_nan_names_the_key(synthetic_table_path, capsys):
    """Reproducer: n=nan in --waves reported 'cannot convert float NaN to integer'."""
    assert main(["simulate", "--tables", synthetic_table_path, "--waves", "jonswap:hs=3,tp=10,dir=90,n=nan"]) == 2
    assert "--waves: n must be a finite number" in capsys.readouterr().err


# ------------------------------------------------------------------------------------------------ outputs
@pytest.mark.parametrize("cmd", ["simulate", "fmu", "section", "tables", "rao"])
def test_an_output_that_is_an_input_is_refused(tmp_path, synthetic_table_path, cmd, capsys):
    """Reproducer: `hydro simulate --tables T --out T` replaced the table. One guard for every sub-command."""
    t = tmp_path / "t.npz"
    t.write_bytes(open(synthetic_table_path, "rb").read())
    c = tmp_path / "c.csv"
    c.write_text("y,z\n0,1\n1,0\n")
    argv = {"simulate": ["simulate", "--tables", str(t), "--out", str(t)],
            "fmu": ["fmu", "build", "--tables", str(t), "--out", str(t)],
            "section": ["section", "--contour", str(c), "--plot", str(c)],
            "tables": ["tables", "--ship", S175_OFFSETS.replace("s175_offsets.csv", "s175.toml"),
                       "--out", S175_OFFSETS],
            "rao": ["rao", "--tables", str(t), "--plot", str(t)]}[cmd]
    before = {p: open(p, "rb").read() for p in (t, c, S175_OFFSETS)}
    assert main(argv) == 2
    assert "refusing to overwrite an input" in capsys.readouterr().err
    assert all(open(p, "rb").read() == b for p, b in before.items())


def test_two_outputs_on_one_path_are_refused(synthetic_table_path, tmp_path, capsys):
    o = str(tmp_path / "o")
    assert main(["simulate", "--tables", synthetic_table_path, "--out", o, "--plot", o]) == 2
    assert "two different output files" in capsys.readouterr().err
