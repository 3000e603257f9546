"""Section contours: input checks, built-in shapes, panelling."""

import numpy as np
import pytest

from hydro.section.geometry import GeometryError, SectionContour, lewis_form, read_contour_csv, rectangle, semicircle


def test_semicircle_area_and_centroid():
    c = semicircle(2.0)
    # the built-in contour is an inscribed 400-gon of the quarter circle: area deficit (pi/800)^2/6 = 2.6e-6
    assert c.area == pytest.approx(0.5 * np.pi * 4.0, rel=4e-6)
    assert c.area < 0.5 * np.pi * 4.0
    assert c.centroid[1] == pytest.approx(4 * 2.0 / (3 * np.pi), rel=1e-5)
    assert c.half_breadth == pytest.approx(2.0)


@pytest.mark.parametrize("sigma,bt", [(0.6, 1.0), (0.785, 1.0), (0.9, 1.0), (0.6, 2.5), (0.785, 2.5), (0.9, 2.5)])
def test_lewis_form_has_requested_dimensions(sigma, bt):
    c = lewis_form(bt, 1.0, sigma)
    assert c.half_breadth == pytest.approx(0.5 * bt, rel=1e-9)
    assert c.draft == pytest.approx(1.0, rel=1e-6)
    assert c.area == pytest.approx(sigma * bt * 1.0, rel=1e-5)


@pytest.mark.parametrize("bt,sigma", [(2.0, 0.2), (2.5, 0.95)])
def test_lewis_form_impossible_combination_is_refused(bt, sigma):
    with pytest.raises(GeometryError, match="lewis"):
        lewis_form(bt, 1.0, sigma)


@pytest.mark.parametrize("shape", [semicircle(1.0), rectangle(3.0, 1.2), lewis_form(2.0, 1.0, 0.7)])
def test_panel_normals_point_into_the_fluid_and_are_mirror_symmetric(shape):
    p = shape.panels(40)
    my, mz = p.midpoints
    ny, nz = p.normals
    cy, cz = shape.centroid
    # for these convex shapes the normal out of the body points away from the centroid
    assert np.all((my - cy) * ny + (mz - cz) * nz > 0)
    assert np.allclose(p.y, -p.y[::-1], atol=1e-12) and np.allclose(p.z, p.z[::-1], atol=1e-12)
    assert p.n == 40
    assert p.z[0] == 0 and p.z[-1] == 0


def test_rectangle_corner_is_a_node_and_refined():
    p = rectangle(2.0, 1.0).panels(40)
    assert np.any(np.isclose(p.y, 1.0) & np.isclose(p.z, 1.0))
    L = p.length
    # the panels touching the corner are shorter than the mean panel length
    k = int(np.flatnonzero(np.isclose(p.y, 1.0) & np.isclose(p.z, 1.0))[0])
    assert L[k - 1] < L.mean() and L[k] < L.mean()


@pytest.mark.parametrize(
    "y,z,match",
    [
        ([0.0, 1.0], [1.0, 0.0], "at least 3"),
        ([0.0, 0.5, 1.0], [1.0, -0.2, 0.0], "above the waterline"),
        ([0.0, np.nan, 1.0], [1.0, 0.5, 0.0], "not a finite number"),
        ([0.0, -0.3, 1.0], [1.0, 0.5, 0.0], "negative half-breadth"),
        ([0.2, 0.5, 1.0], [1.0, 0.5, 0.0], "centre line"),
        ([0.0, 1.0, 1.0, 0.5], [1.0, 1.0, 0.0, 0.5], "last point must lie on the waterline"),
        ([0.0, 1.0, 0.2, 1.2, 1.0], [1.0, 0.2, 0.6, 0.6, 0.0], "intersects itself"),
    ],
)
def test_bad_contours_are_refused_with_a_message(y, z, match):
    with pytest.raises(GeometryError, match=match):
        SectionContour(np.array(y), np.array(z), symmetric=True, name="test section")


def test_full_contour_either_direction_gives_the_same_panels():
    th = np.linspace(0, np.pi, 401)
    y = np.cos(th) + 0.3 * np.sin(th) ** 3  # asymmetric
    z = np.sin(th)
    y[0], y[-1] = 1.0, -1.0
    a = SectionContour(y, z, symmetric=False).panels(30)
    b = SectionContour(y[::-1], z[::-1], symmetric=False).panels(30)
    assert np.allclose(a.y, b.y) and np.allclose(a.z, b.z)
    assert a.y[0] > a.y[-1]


def test_bulbous_section_is_accepted():
    # wider below the waterline than at it (as the S-175's bow stations 19, 19.5)
    y = np.array([0.0, 0.8, 1.3, 1.3, 0.8, 0.5])
    z = np.array([3.0, 2.9, 2.3, 1.6, 1.0, 0.0])
    c = SectionContour(y, z, symmetric=True, name="bulb")
    p = c.panels(40)
    assert p.n == 40 and c.half_breadth == pytest.approx(0.5)


def test_contour_csv_reader(tmp_path):
    f = tmp_path / "c.csv"
    f.write_text("y,z\n0,1\n0.7,0.7\n1,0\n")
    c = read_contour_csv(str(f))
    assert c.symmetric and c.half_breadth == 1.0
    with pytest.raises(GeometryError, match="does not exist"):
        read_contour_csv(str(tmp_path / "missing.csv"))
    g = tmp_path / "bad.csv"
    g.write_text("y,z\n0,1\n0.7,abc\n1,0\n")
    with pytest.raises(GeometryError, match="line 3"):
        read_contour_csv(str(g))
