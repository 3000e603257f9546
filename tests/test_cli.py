"""The command-line contract of README.md: `hydro section` (columns, inputs, errors) and `hydro demo`."""

import subprocess
import sys

import numpy as np
import pytest

from hydro.cli import SECTION_COLUMNS, build_parser, main, parse_float_list


def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_section_csv_header_and_rows(capsys):
    code, out, err = run(["section", "--shape", "semicircle", "--radius", "1", "--kr", "0.1,0.5,1.0", "--csv"], capsys)
    assert code == 0, err
    lines = out.strip().splitlines()
    assert lines[0].split(",")[:10] == SECTION_COLUMNS
    rows = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    assert rows.shape == (3, len(SECTION_COLUMNS))
    assert np.allclose(rows[:, 0], [0.1, 0.5, 1.0])
    assert np.allclose(rows[:, 1], np.sqrt(rows[:, 0]))  # omega' = sqrt(K b)
    # semicircle about its centre: no roll moment, no sway-roll coupling (up to the 400-gon's deviation from the
    # circle, 8e-6 R, which tilts the panel normals)
    assert np.all(np.abs(rows[:, 6:]) < 1e-5)
    assert np.all(rows[:, [2, 3, 4, 5]] > 0)


def test_section_radius_scaling_is_invisible_in_the_normalised_output(capsys):
    _, out1, _ = run(["section", "--radius", "1", "--kr", "0.7", "--csv"], capsys)
    _, out2, _ = run(["section", "--radius", "3.5", "--kr", "0.7", "--csv"], capsys)
    r1 = np.array(out1.strip().splitlines()[1].split(","), float)
    r2 = np.array(out2.strip().splitlines()[1].split(","), float)
    assert np.allclose(r1, r2, rtol=1e-6, atol=1e-10)


def test_kr_range_syntax():
    assert np.allclose(parse_float_list("0.1:0.5:0.1", "--kr"), [0.1, 0.2, 0.3, 0.4, 0.5])
    assert np.allclose(parse_float_list("1,2.5", "--kr"), [1, 2.5])


def test_other_shapes_and_contour_file(tmp_path, capsys):
    code, out, _ = run(["section", "--shape", "rectangle", "--beam", "2", "--draft", "1", "--kr", "0.5", "--csv"], capsys)
    assert code == 0
    rect = np.array(out.strip().splitlines()[1].split(","), float)
    assert abs(rect[8]) > 1e-4  # sway-roll coupling of a rectangle about the waterline centre
    code, out, _ = run(["section", "--shape", "lewis", "--beam", "2", "--draft", "1", "--area-coefficient", "0.8",
                        "--kr", "0.5", "--csv"], capsys)
    assert code == 0
    f = tmp_path / "rect.csv"
    f.write_text("y,z\n0,1\n1,1\n1,0\n")
    code, out, _ = run(["section", "--contour", str(f), "--kr", "0.5", "--csv"], capsys)
    assert code == 0
    from_file = np.array(out.strip().splitlines()[1].split(","), float)
    assert np.allclose(from_file, rect, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize(
    "argv,needle",
    [
        (["section", "--kr", "0"], "--kr"),
        (["section", "--kr=-1,0.5"], "--kr"),
        (["section", "--kr", "-1,0.5"], "--kr"),
        (["section", "--kr", "nan"], "--kr"),
        (["section", "--kr", "abc"], "--kr"),
        (["section", "--shape", "rectangle", "--beam", "2"], "--draft"),
        (["section", "--contour", "/nonexistent/file.csv"], "does not exist"),
        (["section", "--panels", "2"], "--panels"),
    ],
)
def test_bad_input_exits_nonzero_with_a_message(argv, needle, capsys):
    code, out, err = run(argv, capsys)
    assert code == 2
    assert needle in err and "error" in err


@pytest.mark.parametrize(
    "content,needle",
    [
        ("y,z\n0,1\n1,0\n", "at least 3"),
        ("y,z\n0,1\n0.5,-0.5\n1,0\n", "above the waterline"),
        ("y,z\n0,1\n1,0.2\n0.2,0.6\n1.2,0.6\n1,0\n", "intersects itself"),
        ("y,z\n0,1\nnan,0.5\n1,0\n", "finite"),
    ],
)
def test_bad_contour_files(tmp_path, capsys, content, needle):
    f = tmp_path / "bad.csv"
    f.write_text(content)
    code, _, err = run(["section", "--contour", str(f), "--kr", "0.5"], capsys)
    assert code == 2 and needle in err


def test_radius_must_be_positive():
    r = subprocess.run([sys.executable, "-m", "hydro.cli", "section", "--radius", "-1"], capture_output=True, text=True)
    assert r.returncode == 2 and "--radius" in r.stderr


def test_plot_writes_a_png(tmp_path, capsys):
    png = tmp_path / "s.png"
    code, _, _ = run(["section", "--kr", "0.2:1.0:0.2", "--plot", str(png)], capsys)
    assert code == 0 and png.stat().st_size > 1000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_help_lists_subcommands():
    r = subprocess.run([sys.executable, "-m", "hydro.cli", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "section" in r.stdout and "demo" in r.stdout


def test_section_with_drift_columns(capsys):
    code, out, err = run(["section", "--kr", "0.5,1.0", "--tau0", "0.1", "--csv"], capsys)
    assert code == 0, err
    lines = out.strip().splitlines()
    header = lines[0].split(",")
    assert len(header) == len(set(header))  # no duplicated column names
    for name in ("a_sway_heave_tau", "b_heave_sway_tau", "a_sway_heave", "tau0", "nu0"):
        assert name in header
    rows = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    col = {c: k for k, c in enumerate(header)}
    # semicircle, nu0 = 0: diagonal O(tau) parts vanish, drift adds tau0 * part to the coupling
    assert np.all(np.abs(rows[:, col["a_sway_sway_tau"]]) < 1e-9)
    assert np.all(np.abs(rows[:, col["a_sway_heave_tau"]]) > 1e-3)
    assert np.allclose(rows[:, col["a_sway_heave"]], 0.1 * rows[:, col["a_sway_heave_tau"]], atol=1e-9)
    _, out0, _ = run(["section", "--kr", "0.5,1.0", "--csv"], capsys)
    base = np.array([[float(v) for v in ln.split(",")] for ln in out0.strip().splitlines()[1:]])
    assert np.allclose(rows[:, :10], base, rtol=1e-9, atol=1e-12)  # diagonals unchanged by drift (nu0 = 0)
    code, out2, _ = run(["section", "--kr", "1.0", "--tau0", "0.1", "--nu0", "0.5", "--csv"], capsys)
    r2 = np.array(out2.strip().splitlines()[1].split(","), float)
    assert abs(r2[col["a_heave_heave_tau"]]) > 1e-4  # nu0 != 0: the encounter-frequency part appears


@pytest.mark.parametrize("argv", [["section", "--tau0", "nan"], ["section", "--tau0", "0.3"],
                                  ["section", "--tau0", "0.1", "--nu0", "inf"]])
def test_bad_drift_input(argv, capsys):
    code, _, err = run(argv, capsys)
    assert code == 2 and ("--tau0" in err or "--nu0" in err)


def test_figures_2_and_3(tmp_path, capsys):
    code, out, err = run(["figures", "--out", str(tmp_path), "--only", "2,3"], capsys)
    assert code == 0, err
    for stem in ("fig02_semicircle_drift", "fig03_semicircle_vs_fn"):
        assert (tmp_path / f"{stem}.png").read_bytes()[:4] == b"\x89PNG"
        lines = (tmp_path / f"{stem}.csv").read_text().strip().splitlines()
        assert len(lines) > 5
    code, _, err = run(["figures", "--out", str(tmp_path), "--only", "4"], capsys)
    assert code == 2 and "not available" in err


def _csv_rows(text):
    lines = text.strip().splitlines()
    return lines[0].split(","), np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])


def test_rao_columns_and_drift(capsys):
    code, out, err = run(["rao", "--ship", "s175", "--fn", "0.15", "--heading", "0,90", "--wavelength-ratio",
                          "0.8:1.2:0.2", "--csv", "--roll-damping", "critical"], capsys)
    assert code == 0, err
    header, rows = _csv_rows(out)
    assert header[:6] == ["heading_deg", "lambda_over_l", "omega", "omega_e", "heave_amp", "heave_phase_deg"]
    assert rows.shape == (6, len(header))
    code, out, err = run(["rao", "--heading", "90", "--wavelength-ratio", "0.7,1.2", "--drift", "5,0,-10",
                          "--roll-damping", "critical"], capsys)
    assert code == 0, err
    header, rows = _csv_rows(out)
    assert header[0] == "drift_deg" and rows.shape[0] == 6
    roll = rows[:, header.index("roll_amp")]
    assert roll[4] > roll[2] > roll[0]  # lambda/L 0.7: beta0 5 -> 0 -> -10 increases roll


def test_tables_command_and_reading_tables(tmp_path, capsys):
    out_file = tmp_path / "s175.npz"
    code, out, err = run(["tables", "--ship", "s175", "--fn", "0.15", "--heading", "0,90", "--wavelength-ratio",
                          "0.7,1.2", "--out", str(out_file), "--roll-damping", "critical"], capsys)
    assert code == 0, err and out_file.exists()
    code, out, err = run(["rao", "--tables", str(out_file), "--heading", "90", "--drift", "5,-10"], capsys)
    assert code == 0, err
    header, rows = _csv_rows(out)
    code, out2, _ = run(["rao", "--heading", "90", "--wavelength-ratio", "0.7,1.2", "--drift", "5,-10",
                         "--roll-damping", "critical"], capsys)
    h2, rows2 = _csv_rows(out2)
    order = np.lexsort((rows[:, 2], rows[:, 0]))
    order2 = np.lexsort((rows2[:, 2], rows2[:, 0]))
    amp = [header.index(c) for c in header if c.endswith("_amp")]
    assert np.allclose(rows[order][:, amp], rows2[order2][:, amp], rtol=2e-3, atol=1e-6)
    code, _, err = run(["rao", "--tables", str(out_file), "--heading", "45"], capsys)
    assert code == 2 and "not on the table grid" in err
    code, _, err = run(["rao", "--tables", str(tmp_path / "missing.npz")], capsys)
    assert code == 2 and "does not exist" in err


@pytest.mark.parametrize("argv,needle", [
    (["rao", "--fn", "nan"], "--fn"),
    (["rao", "--drift", "30"], "--drift"),
    (["rao", "--ship", "/no/such/ship.toml"], "ship"),
    (["rao", "--wavelength-ratio", "0,1"], "--wavelength-ratio"),
])
def test_rao_bad_input(argv, needle, capsys):
    code, _, err = run(argv, capsys)
    assert code == 2 and needle in err


def test_figures_s175_drift(tmp_path, capsys):
    code, out, err = run(["figures", "--out", str(tmp_path), "--only", "12,15", "--roll-damping", "critical"], capsys)
    assert code == 0, err
    header, rows = _csv_rows((tmp_path / "fig15_s175_motions_vs_drift.csv").read_text())
    assert header[0] == "beta0_deg" and rows.shape[0] > 10
    assert (tmp_path / "fig12_s175_motions.png").read_bytes()[:4] == b"\x89PNG"


def test_simulate_command(small_table_path, tmp_path, capsys):
    tab = small_table_path  # the session's S-175 table (Fn 0.15, critical roll damping, 13 headings)
    out = tmp_path / "run.csv"
    code, _, err = run(["simulate", "--tables", str(tab), "--duration", "60", "--dt", "0.1", "--waves",
                        "regular:amp=1,period=14,dir=90", "--drift", "-5", "--out", str(out)], capsys)
    assert code == 0, err
    header, rows = _csv_rows(out.read_text())
    assert header[:4] == ["t", "north", "east", "down"] and rows.shape[0] == 601
    assert np.all(np.isfinite(rows))
    # drifting at beta0 = -5 deg (V0 = +U sin): the mean course moves to starboard (east when heading north)
    assert rows[-1, header.index("east")] > 0 and rows[-1, header.index("north")] > 0
    for argv, needle in ((["simulate", "--tables", str(tab), "--waves", "regular:amp=1"], "period"),
                         (["simulate", "--tables", str(tab), "--dt", "0"], "--dt"),
                         (["simulate", "--tables", str(tab), "--waves", "storm:hs=1"], "unknown kind"),
                         (["simulate", "--tables", str(tab), "--drift", "40"], "drift")):
        code, _, err = run(argv, capsys)
        assert code == 2 and needle in err, (argv, err)


def test_coefficients_from_tables_equal_the_direct_solution(tmp_path, capsys):
    tab = tmp_path / "t.npz"
    code, _, err = run(["tables", "--heading", "0,90", "--wavelength-ratio", "0.8,1.2", "--out", str(tab),
                        "--roll-damping", "critical"], capsys)
    assert code == 0, err
    code, out1, err = run(["coefficients", "--tables", str(tab), "--heading", "90", "--drift", "0,-10"], capsys)
    assert code == 0, err
    h1, r1 = _csv_rows(out1)
    nul = ",".join(f"{v:.10g}" for v in np.unique(r1[:, h1.index("nu_l")]))
    code, out2, err = run(["coefficients", "--heading", "90", "--drift", "0,-10", "--nu-l", nul,
                           "--roll-damping", "critical"], capsys)
    assert code == 0, err
    h2, r2 = _csv_rows(out2)
    o1 = np.lexsort((r1[:, 2], r1[:, 0]))
    o2 = np.lexsort((r2[:, 2], r2[:, 0]))
    cols = [c for c in h1 if c.startswith(("a_", "b_", "f_")) and not c.endswith("phase_deg")]
    for c in cols:
        a, b = r1[o1, h1.index(c)], r2[o2, h2.index(c)]
        assert np.allclose(a, b, rtol=3e-3, atol=1e-6 * np.abs(b).max()), c


def test_memory_command_reports_every_coupling(small_table_path, capsys):
    code, out, err = run(["memory", "--tables", small_table_path], capsys)
    assert code == 0, err
    fit = out.split("state-space memory", 1)[1]
    rows = [line.split() for line in fit.splitlines() if len(line.split()) == 6 and line.split()[1].isdigit()]
    names = {r[0] for r in rows}
    assert {"sway-sway", "heave-heave", "roll-roll", "pitch-pitch", "yaw-yaw", "heave-pitch", "sway-yaw"} <= names
    assert all(r[5] == "yes" for r in rows if r[0].split("-")[0] == r[0].split("-")[1])  # diagonal: passive
    lines = out.strip().splitlines()
    lowest = float(next(x for x in lines if x.startswith("lowest R2")).split()[-1])
    assert lowest == pytest.approx(min(min(float(r[2]), float(r[3])) for r in rows), abs=2e-6)
    assert lowest >= 0.99  # the fit's documented floor for every coupling
    below = next(x for x in lines if x.startswith("couplings below")).split(": ", 1)[1]
    # the balanced truncation the time-domain model steps: from the fit's total to fewer states
    total = int(next(x for x in lines if x.startswith("total states")).split()[-1])
    reduced = next(x for x in lines if x.startswith("balanced truncation"))
    before, after = (int(v) for v in reduced.split(": ", 1)[1].split(" states")[0].split(" -> "))
    assert before == total == sum(int(r[1]) for r in rows) and 0 < after < before
    short = {r[0] for r in rows if min(float(r[2]), float(r[3])) < 0.99999}
    assert (set(below.split(", ")) if below != "none" else set()) == short
    code, _, err = run(["memory", "--tables", small_table_path, "--r2", "1.5"], capsys)
    assert code == 2 and "--r2" in err
    code, _, err = run(["memory", "--tables", small_table_path + ".missing"], capsys)
    assert code == 2 and "missing" in err


def test_simulate_checks_drift_and_sea_against_the_table_before_the_memory_fit(small_table_path, monkeypatch, capsys):
    import hydro.timedomain.simulation as simulation

    def no_fit(*a, **k):
        raise AssertionError("the memory was fitted before the inputs were checked")

    monkeypatch.setattr(simulation, "load_model_data", no_fit)
    for argv, needle in ((["--drift=-12"], "is outside -10 .. 10 deg"),
                         (["--waves", "jonswap:hs=3,tp=40,dir=90"], "peak period 40 s outside"),
                         (["--waves", "regular:amp=30,period=10,dir=90"], "steeper than")):
        code, _, err = run(["simulate", "--tables", small_table_path, "--out", "/dev/null"] + argv, capsys)
        assert code == 2 and needle in err, (argv, err)


def test_negative_lists_need_no_equals_sign(small_table_path, capsys):
    a = run(["rao", "--tables", small_table_path, "--heading", "90", "--drift", "-10,0"], capsys)
    b = run(["rao", "--tables", small_table_path, "--heading", "90", "--drift=-10,0"], capsys)
    assert a[0] == 0 and a == b


def test_tables_help_lists_only_what_tables_uses(capsys):
    with pytest.raises(SystemExit):
        build_parser().parse_args(["tables", "--help"])
    out = capsys.readouterr().out
    assert "--csv" not in out and "--tables " not in out and "--wavelength-ratio" in out
