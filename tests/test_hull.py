"""Hull: offsets reading/validation, wetted contours, hydrostatics, restoring, ship files (docs/theory/hull.md)."""

import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from hydro.section.geometry import GeometryError, SectionContour
from hydro.ship import ShipFileError, load_ship
from hydro.ship.hull import Hull
from hydro.ship.hydrostatics import kxx_from_roll_period, restoring_matrix
from hydro.ship.offsets import read_offsets_csv
from hydro.ship.shipfile import read_ship_file

DATA = Path(__file__).resolve().parents[1] / "hydro" / "data"
S175_CSV = DATA / "s175_offsets.csv"
RHO, G = 1025.0, 9.81


@pytest.fixture(scope="module")
def s175_offsets():
    return read_offsets_csv(S175_CSV)


@pytest.fixture(scope="module")
def s175_hull(s175_offsets):
    return Hull.from_offsets(s175_offsets, draft=9.5, lpp=175.0, name="S-175")


# ------------------------------------------------------------------------------------------ S-175 hydrostatics
# README table of /work/shared/data (two independent codes, trapezoidal rule over the stations)
README = {
    "volume": 24016.0, "cb": 0.569, "lcb": -2.55, "kb": 5.207, "awp": 3152.0, "cw": 0.709, "lcf": -6.94,
    "bm_t": 5.337, "km_t": 10.544, "bm_l": 206.6, "cm": 0.966,
}


@pytest.mark.parametrize("key", sorted(README))
def test_s175_hydrostatics_match_reference_table(s175_hull, key):
    hs = s175_hull.hydrostatics(rho=RHO)
    assert getattr(hs, key) == pytest.approx(README[key], rel=3e-3)


def test_s175_displacement_and_positions(s175_hull):
    hs = s175_hull.hydrostatics(rho=RHO)
    assert hs.displacement / 1e3 == pytest.approx(24616.0, rel=3e-4)
    assert hs.lcb_ap == pytest.approx(87.5 - 2.55, abs=0.01)
    assert hs.km_t == pytest.approx(hs.kb + hs.bm_t)
    # Simpson's rule on the uneven stations differs from the trapezoidal reference by < 0.5 %
    hsim = s175_hull.hydrostatics(rho=RHO, rule="simpson")
    assert hsim.volume == pytest.approx(hs.volume, rel=5e-3)
    assert hsim.volume != hs.volume


def test_s175_station_positions_from_ap_and_midship(s175_hull):
    assert s175_hull.x_ap[0] == pytest.approx(-3.25)
    assert s175_hull.x_mid[0] == pytest.approx(-90.75)
    st = s175_hull.station(10)
    assert st.x_ap == pytest.approx(87.5) and st.x_mid == pytest.approx(0.0)
    assert np.allclose(s175_hull.x_from(-2.55), s175_hull.x_mid + 2.55)


def test_s175_contours_are_consistent_with_section_areas(s175_hull):
    for st in s175_hull.wet_stations():
        c = st.contour
        assert isinstance(c, SectionContour) and c.symmetric
        assert c.area == pytest.approx(st.area, rel=1e-12)
        assert c.half_breadth == pytest.approx(st.half_breadth, rel=1e-12)
        assert c.draft == pytest.approx(st.immersion, rel=1e-12)
        assert c.y[0] == 0.0 and c.z[-1] == 0.0
        assert str(st.label) in c.name


# ------------------------------------------------------------------------------------------ dry / barely wet / bulb
def test_s175_dry_and_shallow_stern_stations(s175_hull):
    dry = s175_hull.station(-0.38)
    assert dry.status == "dry" and dry.contour is None and dry.area == 0.0 and dry.half_breadth == 0.0
    s = s175_hull.station(-0.19)
    assert s.status == "wet" and s.immersion == pytest.approx(0.48) and s.contour.draft == pytest.approx(0.48)
    s = s175_hull.station(0.0)
    assert s.status == "wet" and s.immersion == pytest.approx(0.78) and s.contour.draft == pytest.approx(0.78)
    assert s.half_breadth == pytest.approx(1.55)
    assert len(s175_hull.wet_stations()) == len(s175_hull.stations) - 1


def test_barely_wet_station_has_no_contour_but_keeps_its_area(s175_offsets):
    # at T = 9.505 m the -0.38 station is immersed 5 mm < 1e-3 T
    h = Hull.from_offsets(s175_offsets, draft=9.505, lpp=175.0)
    st = h.station(-0.38)
    assert st.immersion == pytest.approx(0.005)
    assert st.status == "barely_wet" and st.contour is None
    assert 0.0 < st.area < 1e-3 and st.half_breadth > 0.0
    # a lower threshold makes it wet
    h2 = Hull.from_offsets(s175_offsets, draft=9.505, lpp=175.0, barely_wet_fraction=1e-4,
                        min_waterline_half_breadth_fraction=1e-4)
    assert h2.station(-0.38).status == "wet" and h2.station(-0.38).contour is not None


@pytest.mark.parametrize("number", [19.0, 19.5, 20.0])
def test_bulb_stations_give_valid_contours_wider_below_the_waterline(s175_hull, number):
    st = s175_hull.station(number)
    assert st.status == "wet" and not st.waterline_widened
    c = st.contour
    assert np.max(c.y) > 1.1 * c.half_breadth
    c.panels(40)  # the 2D solver can panel it


def test_fp_waterline_half_breadth(s175_hull):
    st = s175_hull.station(20)
    assert st.half_breadth == pytest.approx(0.105)  # interpolated between z = 9 (0.10) and z = 10 (0.11)
    assert st.immersion == pytest.approx(9.37)


def test_tiny_waterline_breadth_is_widened_for_the_contour_only(tmp_path):
    f = tmp_path / "o.csv"
    # station 2: a bulb-like section closing to y = 0 at the waterline (z = 2)
    rows = ["station,x,z,half_breadth"]
    for st, x in ((0, 0.0), (1, 5.0)):
        rows += [f"{st},{x},0,0", f"{st},{x},0,1", f"{st},{x},2,1", f"{st},{x},3,1"]
    rows += ["2,10.0,0,0", "2,10.0,1,0.5", "2,10.0,2,0.0", "2,10.0,3,0.0"]
    f.write_text("\n".join(rows) + "\n")
    h = Hull.from_offsets(read_offsets_csv(f), draft=2.0, lpp=10.0)
    st = h.station(2)
    assert st.half_breadth == 0.0 and st.waterline_widened
    assert st.contour.half_breadth == pytest.approx(h.min_waterline_half_breadth)
    assert st.area == pytest.approx(2 * 0.5 * 2 * 0.5)  # true geometry: a diamond of half-width 0.5, height 2


def test_draft_above_the_offsets_names_the_station(s175_offsets):
    with pytest.raises(GeometryError, match=r"station -0\.38.*above the station's highest"):
        Hull.from_offsets(s175_offsets, draft=11.5, lpp=175.0)


def test_wrong_lpp_is_detected_from_the_midship_column(s175_offsets):
    with pytest.raises(GeometryError, match=r"station -0\.38.*wrong Lpp"):
        Hull.from_offsets(s175_offsets, draft=9.5, lpp=170.0)


# ------------------------------------------------------------------------------------------ offsets validation
def _box_rows(n=3, dx=10.0, b=2.0, d=3.0):
    rows = []
    for k in range(n):
        rows += [(k, k * dx, 0.0, 0.0), (k, k * dx, 0.0, b), (k, k * dx, d, b)]
    return rows


def _write(tmp_path, rows, header="station,x,z,half_breadth"):
    f = tmp_path / "bad.csv"
    f.write_text(header + "\n" + "\n".join(",".join(str(v) for v in r) for r in rows) + "\n")
    return f


def test_good_simple_csv(tmp_path):
    off = read_offsets_csv(_write(tmp_path, _box_rows()))
    assert len(off) == 3 and np.allclose(off.x_ap, [0, 10, 20])


def test_missing_file_is_reported(tmp_path):
    with pytest.raises(GeometryError, match="does not exist"):
        read_offsets_csv(tmp_path / "nope.csv")


def _bad(rows, k, col, value):
    rows = [list(r) for r in rows]
    rows[k][col] = value
    return rows


@pytest.mark.parametrize(
    "make,station,match",
    [
        (lambda r: _bad(r, 4, 2, "abc"), "1", "not a number"),
        (lambda r: _bad(r, 5, 3, "nan"), "1", "NaN"),
        (lambda r: _bad(r, 7, 3, -0.5), "2", "negative half-breadth"),
        (lambda r: _bad(r, 5, 2, -1.0), "1", "not ordered keel -> up"),
        (lambda r: r[:6] + [(2, 10.0, *x[2:]) for x in r[6:]], "2", "duplicate station position"),
        (lambda r: r[:3] + r[6:] + r[3:6], "1", "out of order"),
        (lambda r: r + r[3:6], "1", "duplicate station"),
        (lambda r: r[:6] + [(2, 20.0, 0.0, 0.0), (2, 20.0, 1.0, 1.0), (2, 20.0, 2.0, 0.0), (2, 20.0, 3.0, 1.0)],
         "2", "returns to the centre line"),
        (lambda r: r[:6] + [(2, 20.0, 0.0, 1.0)], "2", "at least 2 points"),
        (lambda r: _bad(r, 4, 1, 10.5), "1", "x varies"),
    ],
    ids=["unparsable", "nan", "negative", "z-order", "same-x", "x-order", "duplicate", "crossing", "one-point",
         "x-varies"],
)
def test_offsets_validation_errors_name_the_station(tmp_path, make, station, match):
    f = _write(tmp_path, make(_box_rows()))
    with pytest.raises(GeometryError) as exc:
        read_offsets_csv(f)
    msg = str(exc.value)
    assert f"station {station}" in msg and match in msg


def test_duplicate_station_detected_through_point_index(tmp_path):
    hdr = "station_no(0=AP,20=FP),x_from_AP_m(+fwd),x_from_midship_m(+fwd),point_index,z_above_base_m,half_breadth_m"
    rows = []
    for st, x in ((0, 0.0), (1, 10.0), (1, 10.0), (2, 20.0)):
        rows += [(st, x, x - 10, 0, 0.0, 0.0), (st, x, x - 10, 1, 1.0, 2.0), (st, x, x - 10, 2, 3.0, 2.0)]
    f = tmp_path / "dup.csv"
    f.write_text(f'"{hdr.split(",", 2)[0]},{hdr.split(",", 2)[1]}",{hdr.split(",", 2)[2]}\n'
                 + "\n".join(",".join(str(v) for v in r) for r in rows) + "\n")
    with pytest.raises(GeometryError, match=r"station 1: duplicate station"):
        read_offsets_csv(f)


# ------------------------------------------------------------------------------------------ analytic hulls
def test_box_barge_hydrostatics_are_exact(tmp_path):
    L, B, T, D = 60.0, 12.0, 3.0, 5.0
    rows = []
    for k, x in enumerate(np.linspace(0.0, L, 7)):
        # lowest point off the centre line: the centre-line point is added at the same depth
        rows += [(k, x, 0.0, B / 2), (k, x, D, B / 2)]
    off = read_offsets_csv(_write(tmp_path, rows))
    h = Hull.from_offsets(off, draft=T, lpp=L)
    hs = h.hydrostatics(rho=RHO)
    assert hs.volume == pytest.approx(L * B * T, rel=1e-12)
    assert hs.kb == pytest.approx(T / 2, rel=1e-12)
    assert hs.awp == pytest.approx(L * B, rel=1e-12)
    assert hs.lcb == pytest.approx(0.0, abs=1e-9) and hs.lcf == pytest.approx(0.0, abs=1e-9)
    assert hs.bm_t == pytest.approx(B**2 / (12 * T), rel=1e-12)
    # trapezoidal rule on 7 stations: the x^2 integral carries the rule's error (dx^2/6 relative to L^2/12 ...)
    dx = L / 6
    assert hs.bm_l == pytest.approx((L**2 / 12 + dx**2 / 6) / T, rel=1e-12)
    assert hs.cb == pytest.approx(1.0) and hs.cm == pytest.approx(1.0) and hs.cw == pytest.approx(1.0)
    c = h.stations[0].contour
    assert c.y[0] == 0.0 and c.z[0] == pytest.approx(T) and c.area == pytest.approx(B * T)
    # restoring about midship, KG = 4 m
    C = restoring_matrix(hs, kg=4.0, x_origin=0.0, g=G)
    assert C[2, 2] == pytest.approx(RHO * G * L * B)
    assert C[2, 4] == pytest.approx(0.0, abs=1e-6)
    assert C[3, 3] == pytest.approx(RHO * G * L * B * T * (T / 2 + B**2 / (12 * T) - 4.0))


def _wigley_csv(tmp_path, L, B, T, nx=201, nz=161, top=1.5):
    rows = []
    for k, x in enumerate(np.linspace(-L / 2, L / 2, nx)):
        xi = 2 * x / L
        zd = np.linspace(T, T - top * T, nz)  # z down from the waterline, keel first, up to 0.5 T above WL
        zeta = zd / T
        y = 0.5 * B * (1 - xi**2) * (1 - zeta**2)
        y[zeta < 0] = 0.5 * B * (1 - xi**2)  # wall-sided above the waterline
        y = np.clip(y, 0.0, None)
        for zz, yy in zip(T - zd, y):
            rows.append((k, x + L / 2, zz, yy))
    f = tmp_path / "wigley.csv"
    f.write_text("station,x,z,half_breadth\n" + "\n".join(f"{a},{float(b)!r},{float(c)!r},{float(d)!r}" for a, b, c, d in rows) + "\n")
    return f


def test_wigley_hull_hydrostatics_against_exact_formulas(tmp_path):
    L, B, T = 100.0, 10.0, 6.25
    h = Hull.from_offsets(read_offsets_csv(_wigley_csv(tmp_path, L, B, T)), draft=T, lpp=L, beam=B)
    hs = h.hydrostatics(rho=RHO)
    # y = B/2 (1 - (2x/L)^2) (1 - (z/T)^2):
    assert hs.volume == pytest.approx(4 / 9 * L * B * T, rel=2e-4)
    assert hs.kb == pytest.approx(5 / 8 * T, rel=2e-4)
    assert hs.awp == pytest.approx(2 / 3 * L * B, rel=2e-4)
    assert hs.bm_t == pytest.approx(3 / 35 * B**2 / T, rel=5e-4)
    assert hs.bm_l == pytest.approx(3 / 40 * L**2 / T, rel=5e-4)
    assert hs.cm == pytest.approx(2 / 3, rel=2e-4)
    assert hs.lcb == pytest.approx(0.0, abs=1e-9) and hs.lcf == pytest.approx(0.0, abs=1e-9)
    # the end stations have no breadth: no contour
    assert h.stations[0].status == "zero_breadth" and h.stations[-1].status == "zero_breadth"
    assert all(s.contour is not None for s in h.stations[1:-1])


# ------------------------------------------------------------------------------------------ restoring
def test_restoring_signs_in_the_paper_axes(s175_hull):
    hs = s175_hull.hydrostatics(rho=RHO)
    kg = 9.294
    C = restoring_matrix(hs, kg=kg, x_origin=hs.lcb, g=G)
    # the LCF is aft of the LCB: heaving down (+z) immerses more area aft -> the buoyancy moment lifts the stern,
    # i.e. a bow-down (negative pitch) moment: C53 > 0 with C53 = -rho g Awp (LCF - x_origin)
    assert C[2, 4] == C[4, 2] == pytest.approx(-RHO * G * hs.awp * (hs.lcf - hs.lcb))
    assert C[2, 4] > 0
    gm_l = hs.kb + hs.bm_l - kg
    assert C[4, 4] == pytest.approx(RHO * G * hs.volume * gm_l + RHO * G * hs.awp * (hs.lcf - hs.lcb) ** 2)
    # about the LCF the pitch restoring is exactly rho g vol GM_L and heave-pitch decouple
    Cf = restoring_matrix(hs, kg=kg, x_origin=hs.lcf, g=G)
    assert Cf[4, 4] == pytest.approx(RHO * G * hs.volume * gm_l) and Cf[2, 4] == pytest.approx(0.0, abs=1e-3)
    assert C[3, 3] == pytest.approx(RHO * G * hs.volume * (hs.km_t - kg))


# ------------------------------------------------------------------------------------------ ship files
def test_builtin_s175_loading_condition():
    s = load_ship("s175")
    assert load_ship("S-175").mass == s.mass
    assert s.mass == 24_801_000.0 and not s.mass_from_displacement
    assert s.xg == -2.55 and s.gm == 1.25
    assert s.kg == pytest.approx(s.hydrostatics.km_t - 1.25) and s.kg == pytest.approx(9.294, abs=1e-3)
    assert s.kyy == pytest.approx(0.272 * 175) and s.kzz == s.kyy
    c44 = RHO * G * s.hydrostatics.volume * 1.25
    assert s.kxx == pytest.approx(17.2 / (2 * math.pi) * math.sqrt(c44 / s.mass))
    assert 2 * math.pi * math.sqrt(s.mass * s.kxx**2 / s.restoring_matrix()[3, 3]) == pytest.approx(17.2)
    assert s.bilge_keels is None
    eq = s.equilibrium_offset()
    assert eq.volume_excess == pytest.approx(s.mass / RHO - s.hydrostatics.volume)
    assert eq.sinkage == pytest.approx((24_801_000.0 / RHO - 24015.7) / 3152.24, rel=1e-3)
    assert 0.05 < eq.sinkage < 0.065 and eq.pitch < 0 and 0.0 < eq.trim < 0.05  # slightly by the bow


def test_mass_matrix_about_lcb():
    s = load_ship("s175")
    M = s.mass_matrix(s.hydrostatics.lcb)
    assert M[2, 2] == s.mass and np.allclose(M, M.T)
    # sway-roll coupling: v_G,y = v_y - omega_x zG (z down) -> M24 = -m zG; pitch-surge M15 = +m zG
    assert M[1, 3] == pytest.approx(-s.mass * s.zg) and M[0, 4] == pytest.approx(s.mass * s.zg)
    assert M[4, 4] == pytest.approx(s.mass * (s.kyy**2 + (s.xg - s.hydrostatics.lcb) ** 2 + s.zg**2))


GOOD = """
name = "test barge"
offsets = "offsets.csv"
lpp = 20.0
draft = 3.0
[loading]
mass = "from displacement"
xg = 0.0
KG = 1.0
kxx_over_beam = 0.35
kyy = 5.0
kzz_over_lpp = 0.25
[bilge_keels]
width = 0.3
x_centre = 0.0
length = 10.0
"""


def _ship_dir(tmp_path, text):
    _write(tmp_path, _box_rows(n=3, dx=10.0, b=2.0, d=5.0))
    shutil.move(tmp_path / "bad.csv", tmp_path / "offsets.csv")
    f = tmp_path / "ship.toml"
    f.write_text(text)
    return f


def test_good_ship_file(tmp_path):
    s = load_ship(_ship_dir(tmp_path, GOOD))
    assert s.name == "test barge" and s.rho == 1025.0 and s.g == 9.81
    assert s.mass == pytest.approx(RHO * 20 * 4 * 3)
    assert s.kxx == pytest.approx(0.35 * 4.0) and s.kyy == 5.0 and s.kzz == pytest.approx(5.0)
    assert s.kg == 1.0 and s.gm == pytest.approx(1.5 + 16 / 36 - 1.0)  # KB + B^2/(12 T) - KG
    assert s.bilge_keels.x_start == -5.0 and s.bilge_keels.length == 10.0
    assert s.equilibrium_offset().sinkage == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize(
    "edit,match",
    [
        (lambda t: t.replace("lpp = 20.0\n", ""), "missing key 'lpp'"),
        (lambda t: t.replace("KG = 1.0\n", ""), "give exactly one of 'KG', 'GM'"),
        (lambda t: t.replace("KG = 1.0\n", "KG = 1.0\nGM = 1.0\n"), "both 'KG', 'GM' given"),
        (lambda t: t.replace("lpp = 20.0", "lpp = nan"), "'lpp' is nan"),
        (lambda t: t.replace("kyy = 5.0", "kyy = -5.0"), "'kyy' must be positive"),
        (lambda t: t.replace("lpp = 20.0", 'lpp = "20"'), "'lpp' must be a number"),
        (lambda t: t.replace("xg = 0.0", "xg = true"), "'xg' must be a number"),
        (lambda t: t.replace('mass = "from displacement"', 'mass = "heavy"'), "'mass' must be a number"),
        (lambda t: t.replace("kyy = 5.0", "kyy = 5.0\nkg = 3.0"), "unknown key(s) ['kg']"),
        (lambda t: t.replace("kxx_over_beam = 0.35", "kxx = 1.0\nroll_period = 8.0"), "more than one of"),
        (lambda t: t.replace("KG = 1.0", "KG = 3.0"), "unstable in roll"),
        (lambda t: t.replace('offsets.csv', 'missing.csv'), "key 'offsets'"),
        (lambda t: t.replace("length = 10.0", "length = 30.0"), "beyond the perpendiculars"),
        (lambda t: t.replace("length = 10.0", "length = 10.0\nx_end = 3.0"), "not both"),
        (lambda t: t.replace("xg = 0.0", "xg = 50.0"), "'xg'"),
        (lambda t: t.replace("[loading]", "[loading\n"), "not valid TOML"),
    ],
    ids=["missing-lpp", "missing-kg-gm", "kg-and-gm", "nan", "negative", "string", "bool", "mass-string",
         "unknown-key", "kxx-and-period", "unstable", "offsets-missing", "bk-outside", "bk-both", "xg-outside",
         "toml-syntax"],
)
def test_ship_file_errors_name_the_key(tmp_path, edit, match):
    f = _ship_dir(tmp_path, edit(GOOD))
    with pytest.raises(ShipFileError) as exc:
        load_ship(f)
    assert match in str(exc.value)
    assert isinstance(exc.value, ValueError)


def test_missing_loading_table_and_unknown_ship(tmp_path):
    f = _ship_dir(tmp_path, GOOD.split("[loading]")[0])
    with pytest.raises(ShipFileError, match=r"missing table \[loading\]"):
        read_ship_file(f)
    with pytest.raises(ShipFileError, match="neither a built-in ship"):
        load_ship("no-such-ship")


def test_roll_period_gives_kxx_with_added_inertia_fraction(tmp_path):
    text = GOOD.replace("kxx_over_beam = 0.35", "roll_period = 8.0\nroll_added_inertia_fraction = 0.2")
    s = load_ship(_ship_dir(tmp_path, text))
    c44 = s.restoring_matrix()[3, 3]
    assert s.kxx == pytest.approx(kxx_from_roll_period(8.0, c44, s.mass, 0.2))
    ixx = s.mass * s.kxx**2
    assert 2 * math.pi * math.sqrt(1.2 * ixx / c44) == pytest.approx(8.0)


def test_ship_file_names_its_manoeuvring_model(tmp_path):
    s = load_ship("s175")
    assert s.manoeuvring == {"coefficients": "container_son_nomoto", "loading": "ship"}
    src = (DATA / "s175.toml").read_text().replace('offsets = "s175_offsets.csv"', f'offsets = "{S175_CSV}"')
    bad = src.replace('loading = "ship"', 'loading = "trial"')
    (tmp_path / "bad.toml").write_text(bad)
    with pytest.raises(ShipFileError, match="loading"):
        read_ship_file(tmp_path / "bad.toml")
    missing = src.replace('coefficients = "container_son_nomoto"', 'coefficients = "nowhere/set.toml"')
    (tmp_path / "missing.toml").write_text(missing)
    with pytest.raises(ShipFileError, match="not found"):
        read_ship_file(tmp_path / "missing.toml")
