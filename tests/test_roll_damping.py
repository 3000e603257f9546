"""Ikeda's roll damping components (hydro/roll_damping.py): limits, scalings, derivation checks, published values.

Reference values used here and where they come from
---------------------------------------------------
* IKEDA_2D: Ikeda, Y. (1978) On eddy making component of roll damping force on naked hull. J. Soc. Naval Arch.
  Japan 142 (Univ. Osaka Prefecture report 00403), Table 1 and figures: forced-roll tests of 2-D cylinders A-L,
  as digitised by M. Alexandersson, "Ikeda two-dimensional cylinders", Mendeley Data V1 (2021),
  doi:10.17632/p3r9nmtvyj.1 (CC BY 4.0; file ``ikeda_sections.csv`` of the public repository
  martinlarsalbert/Prediction-of-roll-motion-using-fully-nonlinear-potential-flow-and-Ikedas-method). Columns
  kept: phi_a, measured total B*_hat, omega_hat, model, B_W + B_F read from Ikeda's plots, L, beam, T, volume,
  sigma, bilge radius R (blank = not given), experimental C_r. The digitiser's definitions, followed here:
  B_E0_hat = (8 / 3 pi) B*_E_hat (Ikeda's eq. 6) and C_r = B_E0_hat 3 pi V B^2 / (4 L T^4 omega_hat phi_a).
* KMI09: Kawahara, Y., Maekawa, K., Ikeda, Y. (2009) A simple prediction formula of roll damping of conventional
  cargo ships on the basis of Ikeda's method and its limitation (Proc. STAB 2009; J. Shipping and Ocean Eng. 2
  (2012) 201-210) and the authors' program Roll_Damping.for (2009-07-08): regression formulas of Ikeda's method
  for the friction, eddy and bilge-keel components, re-implemented below from the published formulas. Used as
  a published *prediction* of Ikeda's method, not as measured data.
* S-175 strips: derived from the project's offsets hydro/data/s175_offsets.csv (ITTC S-175, SEAWAY / MSS
  offsets) - see s175_sections(); loading of the seed paper's Table 1 (KG 9.25 m, GM 1.25 m, T_phi 17.2 s).

No published S-175 roll damping number could be found in the material searched (Himeno 1981 and the ITTC
procedure were available only as title pages); the S-175 checks therefore use KMI09 for the same particulars
and physics, and say so.
"""

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from hydro.ship import roll_damping as rd
from hydro.ship.roll_damping import (BilgeKeel, RollDampingShip, RollSection, bilge_keel_damping,
                                bilge_keel_pressure_integrals, bilge_radius, eddy_coefficient, eddy_damping,
                                eddy_quadratic_coefficient, eddy_speed_factor, equivalent_linear_coefficient,
                                equivalent_linear_damping, fraction_of_critical, friction_damping, friction_radius,
                                lewis_coefficients, lift_damping, nondimensional_damping, solve_roll_amplitude)

G = 9.81
DEG = math.pi / 180.0

# ----------------------------------------------------------------------------------------------- S-175 data
# (x from midship [m], waterline (or, for the two bulb stations, maximum) half-breadth [m], section draft [m],
#  area coefficient, strip length [m]) from hydro/data/s175_offsets.csv by s175_sections_from_offsets() below.
S175_STRIPS = [
    (-89.1250, 0.8500, 0.4800, 0.5029, 0.8125),
    (-87.5000, 1.5500, 0.7800, 0.5185, 3.0000),
    (-83.1250, 3.0700, 1.3000, 0.5719, 4.3750),
    (-78.7500, 4.4600, 9.5000, 0.2766, 6.5625),
    (-70.0000, 7.0200, 9.5000, 0.4608, 8.7500),
    (-61.2500, 9.0950, 9.5000, 0.5634, 8.7500),
    (-52.5000, 10.6500, 9.5000, 0.6554, 8.7500),
    (-43.7500, 11.6800, 9.5000, 0.7428, 8.7500),
    (-35.0000, 12.3550, 9.5000, 0.8182, 8.7500),
    (-26.2500, 12.6400, 9.5000, 0.8850, 8.7500),
    (-17.5000, 12.7000, 9.5000, 0.9370, 8.7500),
    (-8.7500, 12.7000, 9.5000, 0.9626, 8.7500),
    (0.0000, 12.7000, 9.5000, 0.9662, 8.7500),
    (8.7500, 12.6800, 9.5000, 0.9479, 8.7500),
    (17.5000, 12.4250, 9.5000, 0.9101, 8.7500),
    (26.2500, 11.6900, 9.5000, 0.8619, 8.7500),
    (35.0000, 10.5300, 9.5000, 0.8120, 8.7500),
    (43.7500, 8.9350, 9.5000, 0.7668, 8.7500),
    (52.5000, 7.0250, 9.5000, 0.7310, 8.7500),
    (61.2500, 5.0300, 9.5000, 0.7151, 8.7500),
    (70.0000, 3.0750, 9.5000, 0.7602, 8.7500),
    (78.7500, 1.7700, 9.5000, 0.8076, 6.5625),
    (83.1250, 1.5700, 9.5000, 0.6986, 4.3750),
    (87.5000, 1.3400, 9.3700, 0.5527, 2.1875),
]
OFFSETS = Path(__file__).resolve().parents[1] / "hydro" / "data" / "s175_offsets.csv"

S175_OMEGA = 2 * math.pi / 17.2            # roll natural frequency of the seed paper's loading
S175_U = 0.15 * math.sqrt(G * 175.0)       # Fn = 0.15


def s175_ship(bilge_keels=()):
    return RollDampingShip(lpp=175.0, beam=25.4, draft=9.5, cb=0.57, cm=0.97, kg=9.25, rho=1025.0, g=G,
                           bilge_keels=bilge_keels)


def s175_sections():
    return [RollSection(x=x, half_breadth=b, draft=d, sigma=s, dx=dx) for x, b, d, s, dx in S175_STRIPS]


def s175_sections_from_offsets(path, draft=9.5):
    """Strips from the offsets table: section draft from the lowest point, area below the waterline by the
    trapezoidal rule, b = waterline half-breadth, or the maximum half-breadth where a bulb makes the section
    wider below the waterline (Lewis forms cannot represent a bulb); strip lengths = trapezoidal weights."""
    st = {}
    with open(path) as f:
        r = csv.reader(f)
        next(r)
        for row in r:
            st.setdefault(float(row[0]), (float(row[2]), []))[1].append((float(row[4]), float(row[5])))
    data = []
    for no in sorted(st):
        xm, pts = st[no]
        pts.sort()
        z = np.array([p[0] for p in pts])
        y = np.array([p[1] for p in pts])
        if z[0] >= draft:
            continue
        b = float(np.interp(draft, z, y))
        zz = np.r_[z[z < draft], draft]
        yy = np.r_[y[z < draft], b]
        area = float(np.trapezoid(yy, zz))
        bmax = max(b, float(y[z < draft].max()))
        ds = draft - z[0]
        data.append((xm, bmax, ds, area / (bmax * ds)))
    x = np.array([d[0] for d in data])
    w = np.empty_like(x)
    w[1:-1] = 0.5 * (x[2:] - x[:-2])
    w[0], w[-1] = 0.5 * (x[1] - x[0]), 0.5 * (x[-1] - x[-2])
    return [(xm, b, ds, min(s, 1.0), dx) for (xm, b, ds, s), dx in zip(data, w) if b > 0.05]


# ----------------------------------------------------------------------------------------------- KMI09
def kmi_friction_hat(ship, omega, phi_a, nu):
    """KMI09 frictional component (Kato's laminar formula as printed in Roll_Damping.for)."""
    L, B, d, cb = ship.lpp, ship.beam, ship.draft, ship.cb
    rf = d * ((0.887 + 0.145 * cb) * (1.7 + cb * B / d) - 2.0 * ship.og / d) / math.pi
    sf = L * (1.75 * d + cb * B)
    tw = 2 * math.pi / omega
    cf = 1.328 * ((3.22 * rf ** 2 * phi_a ** 2) / (tw * nu)) ** -0.5
    bf = 4.0 / 3.0 / math.pi * ship.rho * sf * rf ** 3 * phi_a * omega * cf
    return bf / ship.nondimensional_scale, sf


def kmi_eddy_hat(cb, bd, cm, ogd, omega_hat, phi_a):
    """KMI09 eddy component: C_R = A_E exp(B_E1 + B_E2 C_m^B_E3), B_E_hat = 4 w_hat phi_a C_R/(3 pi C_b (B/d)^3)."""
    ae = ((-0.0182 * cb + 0.0155) * (bd - 1.8) ** 3
          - 79.414 * cb ** 4 + 215.695 * cb ** 3 - 215.883 * cb ** 2 + 93.894 * cb - 14.848)
    be1 = ((3.98 * cb - 5.1525) * (-0.2 * bd + 1.6) * ogd
           * ((0.9717 * cb ** 2 - 1.55 * cb + 0.723) * ogd + 0.04567 * cb + 0.9408))
    be2 = (0.25 * ogd + 0.95) * ogd - 219.2 * cb ** 3 + 443.7 * cb ** 2 - 283.3 * cb + 59.6
    be3 = -15.0 * cb * bd + 46.5 * cb + 11.2 * bd - 28.6
    cr = ae * math.exp(be1 + be2 * cm ** be3)
    return 4.0 * omega_hat * phi_a / (3.0 * math.pi * cb * bd ** 3) * cr


def kmi_bilge_keel_hat(cb, bd, cm, ogd, omega_hat, phi_a, bbk_b, lbk_l):
    """KMI09 bilge-keel component B_BK_hat = A_BK exp(B_BK1 + B_BK2 C_m^B_BK3) omega_hat (phi in degrees)."""
    phi = math.degrees(phi_a)
    f1 = (-0.3651 * cb + 0.3907) * (bd - 2.83) ** 2 - 2.21 * cb + 2.632
    f2 = 0.00255 * phi ** 2 + 0.122 * phi + 0.4794
    f3 = ((-0.8913 * bbk_b ** 2 - 0.0733 * bbk_b) * lbk_l ** 2
          + (5.2857 * bbk_b ** 2 - 0.01185 * bbk_b + 0.00189) * lbk_l)
    b1 = (5.0 * bbk_b + 0.3 * bd - 0.2 * lbk_l + 0.00125 * phi ** 2 - 0.0425 * phi - 1.86) * ogd
    b2 = -15.0 * bbk_b + 1.2 * cb - 0.1 * bd - 0.0657 * ogd ** 2 + 0.0586 * ogd + 1.6164
    b3 = 2.5 * ogd + 15.75
    return f1 * f2 * f3 * math.exp(b1 + b2 * cm ** b3) * omega_hat


# ----------------------------------------------------------------------------------------------- Ikeda 1978
# model, phi_a, B*_hat (measured total), omega_hat, B_W+B_F, L, beam, T, volume, sigma, R (None), C_r (exp.)
IKEDA_2D = [
    ("A", 0.23, 0.041169, 0.751, 0.0036358, 0.8, 0.280, 0.112, 0.02509, 1.000, 0.00, 6.7911),
    ("A", 0.24, 0.029803, 0.507, 0.0013908, 0.8, 0.280, 0.112, 0.02509, 1.000, 0.00, 7.2975),
    ("B", 0.30, 0.023966, 0.751, 0.0032654, 0.8, 0.280, 0.112, 0.02501, 0.997, 0.01, 2.8623),
    ("B", 0.30, 0.014438, 0.536, 0.0011107, 0.8, 0.280, 0.112, 0.02501, 0.997, 0.01, 2.5821),
    ("C", 0.27, 0.0082652, 0.751, 0.0021147, 0.8, 0.280, 0.112, 0.02495, 0.995, 0.02, 0.94269),
    ("C", 0.21, 0.0054867, 0.625, 0.0015000, 0.8, 0.280, 0.112, 0.02495, 0.995, 0.02, 0.94399),
    ("D", 0.31, 0.0095043, 0.939, 0.0020386, 0.8, 0.280, 0.112, 0.02475, 0.988, 0.03, 0.79068),
    ("D", 0.31, 0.0076450, 0.751, 0.0015003, 0.8, 0.280, 0.112, 0.02475, 0.988, 0.03, 0.81369),
    ("G", 0.24, 0.099861, 0.814, 0.088356, 0.8, 0.185, 0.192, 0.02321, 0.799, None, 0.086061),
    ("H", 0.30, 0.0020399, 0.560, 0.0014000, 0.8, 0.398, 0.193, 0.05490, 0.893, None, 0.059677),
    ("H", 0.30, 0.0034143, 0.889, 0.0022900, 0.8, 0.398, 0.193, 0.05490, 0.893, None, 0.066051),
    ("I", 0.25, 0.0027691, 0.580, 0.0010000, 0.8, 0.237, 0.096, 0.01775, 0.977, None, 0.35804),
    ("I", 0.25, 0.0044549, 0.861, 0.0025048, 0.8, 0.237, 0.096, 0.01775, 0.977, None, 0.26588),
    ("J", 0.23, 0.0074583, 1.030, 0.0027616, 0.8, 0.343, 0.192, 0.03163, 0.593, None, 0.13572),
    ("K", 0.29, 0.018963, 0.780, 0.0013035, 1.0, 0.193, 0.125, 0.01228, 0.541, None, 0.29255),
    ("L", 0.26, 0.16310, 0.551, 0.028802, 1.0, 0.151, 0.144, 0.00933, 0.430, None, 0.92760),
]
# Lewis coefficients the digitiser lists for the same cylinders (A, B, C, D, G, H, I, J, K, L)
IKEDA_2D_LEWIS = {"A": (0.095721, -0.138514), "B": (0.095950, -0.136454), "C": (0.096102, -0.135084),
                  "D": (0.096632, -0.130314), "G": (-0.347078, -0.007600), "H": (0.014252, -0.068862),
                  "I": (0.091987, -0.123059), "J": (-0.063366, 0.123590), "K": (-0.148721, 0.155846),
                  "L": (-0.377793, 0.210592)}


def ikeda_2d_case(row):
    model, phi_a, b_tot, w_hat, b_wf, L, beam, T, vol, sigma, R, cr_exp = row
    ship = RollDampingShip(lpp=L, beam=beam, draft=T, cb=min(vol / (L * beam * T), 1.0), cm=sigma, og=0.0, rho=1000.0,
                           g=G, volume=vol)
    sec = RollSection(x=0.0, half_breadth=beam / 2, draft=T, sigma=sigma, dx=L, bilge_radius=R)
    omega = w_hat * math.sqrt(2 * G / beam)
    return ship, sec, omega


# =========================================================================================== geometry
@pytest.mark.parametrize("model", sorted(IKEDA_2D_LEWIS))
def test_lewis_coefficients_match_the_digitised_values_of_ikeda_1978(model):
    row = next(r for r in IKEDA_2D if r[0] == model)
    beam, T, sigma = row[6], row[7], row[9]
    a1, a3, used = lewis_coefficients(beam / 2 / T, sigma)
    assert used == sigma
    assert a1 == pytest.approx(IKEDA_2D_LEWIS[model][0], abs=2e-3)
    assert a3 == pytest.approx(IKEDA_2D_LEWIS[model][1], abs=2e-3)


@pytest.mark.parametrize("h0,sigma", [(0.5, 0.7), (1.0, 0.6), (1.37, 0.966), (2.0, 0.9), (3.0, 0.95), (0.8, 0.99)])
def test_lewis_form_area_and_dimensions(h0, sigma):
    """The mapped contour has half-breadth h0, draft 1 and area coefficient sigma (polygon area)."""
    a1, a3, used = lewis_coefficients(h0, sigma)
    assert used == sigma
    psi = np.linspace(0, math.pi / 2, 4001)
    m = h0 / (1 + a1 + a3)
    y = m * ((1 + a1) * np.sin(psi) - a3 * np.sin(3 * psi))
    z = m * ((1 - a1) * np.cos(psi) + a3 * np.cos(3 * psi))
    assert y[-1] == pytest.approx(h0, rel=1e-12) and z[0] == pytest.approx(1.0, rel=1e-12)
    # half-section area between the contour, the centre line and the waterline (shoelace, closed via the origin)
    yc, zc = np.r_[y, 0.0], np.r_[z, 0.0]
    area = 0.5 * abs(np.sum(yc * np.roll(zc, -1) - np.roll(yc, -1) * zc))
    assert area / (h0 * 1.0) == pytest.approx(sigma, rel=2e-6)


def test_lewis_coefficients_move_impossible_forms_towards_the_ellipse():
    a1, a3, used = lewis_coefficients(3.0, 0.3)       # far too fine for B/d = 6: no Lewis form
    assert math.pi / 4 > used > 0.3
    psi = np.linspace(0, math.pi / 2, 721)
    jac = 1 + a1 ** 2 + 9 * a3 ** 2 + 2 * a1 * (1 - 3 * a3) * np.cos(2 * psi) - 6 * a3 * np.cos(4 * psi)
    assert jac.min() > 0


@pytest.mark.parametrize("b,d,sigma", [(12.7, 9.5, 0.97), (5.0, 10.0, 0.9), (10.0, 4.0, 0.99)])
def test_bilge_radius_reproduces_the_section_area(b, d, sigma):
    """Independent check by a polygon of the idealised section (rectangle with one quarter-circle bilge)."""
    R = bilge_radius(b, d, sigma)
    assert 0 < R < min(b, d)
    t = np.linspace(0, math.pi / 2, 20001)
    arc_y = (b - R) + R * np.cos(t)                         # from the side (t = 0) round to the bottom
    arc_z = (d - R) + R * np.sin(t)
    y = np.r_[0.0, b, arc_y, 0.0]
    z = np.r_[0.0, 0.0, arc_z, d]
    area = 0.5 * abs(np.sum(y * np.roll(z, -1) - np.roll(y, -1) * z))
    assert area / (b * d) == pytest.approx(sigma, rel=1e-6)


def test_section_from_contour():
    from hydro.section.geometry import lewis_form, rectangle
    sec = rd.section_from_contour(lewis_form(25.4, 9.5, 0.90), x=3.0, dx=8.75)
    assert (sec.half_breadth, sec.draft, sec.x, sec.dx) == pytest.approx((12.7, 9.5, 3.0, 8.75), rel=1e-5)
    assert sec.sigma == pytest.approx(0.90, rel=1e-4)
    assert rd.section_from_contour(rectangle(4.0, 2.0), 0.0, 1.0).sigma == pytest.approx(1.0, rel=1e-12)


def test_bilge_radius_limits():
    assert bilge_radius(10.0, 5.0, 1.0) == 0.0
    assert bilge_radius(10.0, 5.0, 0.5) == 5.0          # limited by the draft (H0 > 1)
    assert bilge_radius(3.0, 10.0, 0.5) == 3.0          # limited by the half-breadth (H0 < 1)


# =========================================================================================== friction
def test_friction_equals_an_independent_hand_calculation():
    """Himeno's 0.787 / 0.00814 form against the C_f form (4/3pi) rho S r^3 phi_a omega C_f with
    C_f = 1.328 Rn^-1/2 + 0.014 Rn^-0.114, Rn = 0.512 (r phi_a)^2 omega/nu, S = L(1.7 d + Cb B),
    r = ((0.887 + 0.145 Cb)(1.7 d + Cb B) - 2 OG)/pi, times (1 + 4.1 U/(omega L))."""
    ship = s175_ship()
    L, B, d, cb, og, nu, rho = 175.0, 25.4, 9.5, 0.57, 0.25, 1.19e-6, 1025.0
    S = L * (1.7 * d + cb * B)
    r = ((0.887 + 0.145 * cb) * (1.7 * d + cb * B) - 2 * og) / math.pi
    assert friction_radius(ship) == pytest.approx(r, rel=1e-12)
    for omega, phi_a, U in [(S175_OMEGA, 5 * DEG, 0.0), (S175_OMEGA, 10 * DEG, S175_U), (0.8, 20 * DEG, 3.0)]:
        rn = 0.512 * (r * phi_a) ** 2 * omega / nu
        cf = 1.328 * rn ** -0.5 + 0.014 * rn ** -0.114
        hand = 4 / (3 * math.pi) * rho * S * r ** 3 * phi_a * omega * cf * (1 + 4.1 * U / (omega * L))
        assert friction_damping(ship, omega, phi_a, U) == pytest.approx(hand, rel=1.5e-3)


def test_friction_laminar_part_agrees_with_kawahara_2009():
    """KMI09 prints Kato's laminar formula with S_f = L(1.75 d + Cb B) (the r_f in the same program uses 1.7 d);
    ours uses 1.7 d in both, so the two differ by exactly the wetted-surface ratio."""
    ship = s175_ship()
    for phi_a in (5 * DEG, 10 * DEG):
        ref, sf_kmi = kmi_friction_hat(ship, S175_OMEGA, phi_a, ship.nu)
        ours = friction_damping(ship, S175_OMEGA, phi_a, 0.0, turbulent=False) / ship.nondimensional_scale
        assert ours == pytest.approx(ref * rd.wetted_surface(ship) / sf_kmi, rel=1e-3)


def test_friction_scalings():
    ship = s175_ship()
    w = S175_OMEGA
    b0 = friction_damping(ship, w, 5 * DEG, turbulent=False)
    assert friction_damping(ship, w, 15 * DEG, turbulent=False) == pytest.approx(b0, rel=1e-14)  # laminar: no phi_a
    assert friction_damping(ship, 4 * w, 5 * DEG, turbulent=False) == pytest.approx(2 * b0, rel=1e-12)  # sqrt(w)
    assert friction_damping(ship, w, 10 * DEG) > friction_damping(ship, w, 5 * DEG) > b0   # turbulent term
    U = 5.0
    assert friction_damping(ship, w, 5 * DEG, U) == pytest.approx(
        friction_damping(ship, w, 5 * DEG) * (1 + 4.1 * U / (w * 175.0)), rel=1e-14)


# =========================================================================================== eddy
def test_rotating_lewis_form_velocity_is_the_potential_flow_solution():
    """Ikeda's (2M/H) sqrt(A^2 + B^2) (per unit roll rate) is the speed of the potential flow around the rotating
    Lewis double body: w(s) = M (s - a1/s + a3/s^3) maps |s| = 1 onto the contour (z + i y), and
    F(s) = i M^2 [a1 (1 + a3) s^-2 - a3 s^-4] satisfies Im F = -|w|^2/2 + const on |s| = 1 (rigid rotation)."""
    for h0, sigma in [(1.25, 0.9), (0.6, 0.7), (2.0, 0.95), (1.0, 0.55)]:
        a1, a3, _ = lewis_coefficients(h0, sigma)
        M = 1.0 / (1 - a1 + a3)
        psi = np.linspace(0.05, 1.5, 23)
        s = np.exp(1j * psi)
        w = M * (s - a1 / s + a3 / s ** 3)
        F = 1j * M ** 2 * (a1 * (1 + a3) / s ** 2 - a3 / s ** 4)
        bc = F.imag + 0.5 * np.abs(w) ** 2
        assert np.ptp(bc) < 1e-12                                 # stream function = rigid rotation on the body
        dF = 1j * M ** 2 * (-2 * a1 * (1 + a3) / s ** 3 + 4 * a3 / s ** 5)
        dw = M * (1 + a1 / s ** 2 - 3 * a3 / s ** 4)
        speed = np.abs(dF / dw)
        A = (-2 * a3 * np.cos(5 * psi) + a1 * (1 - a3) * np.cos(3 * psi)
             + ((6 - 3 * a1) * a3 ** 2 + (a1 ** 2 - 3 * a1) * a3 + a1 ** 2) * np.cos(psi))
        B = (-2 * a3 * np.sin(5 * psi) + a1 * (1 - a3) * np.sin(3 * psi)
             + ((6 + 3 * a1) * a3 ** 2 + (3 * a1 + a1 ** 2) * a3 + a1 ** 2) * np.sin(psi))
        H = 1 + a1 ** 2 + 9 * a3 ** 2 + 2 * a1 * (1 - 3 * a3) * np.cos(2 * psi) - 6 * a3 * np.cos(4 * psi)
        assert np.allclose(2 * M / H * np.hypot(A, B), speed, rtol=1e-10)


def test_eddy_vanishes_for_a_semicircle():
    """A circle rotating about its centre sheds no vortices: gamma = 1 and C_p ~ 0 (C_p(1) = 0.0018)."""
    cr, info = eddy_coefficient(1.0, 1.0, math.pi / 4, 0.0, details=True)
    assert info["gamma"] == pytest.approx(1.0, abs=1e-9)
    assert cr < 0.005


@pytest.mark.parametrize("row", IKEDA_2D, ids=[f"{r[0]}-w{r[3]}" for r in IKEDA_2D])
def test_eddy_against_ikeda_1978_two_dimensional_experiments(row):
    """Ikeda (1978) forced-roll tests of 2-D cylinders (digitised, see the module docstring): predicted eddy
    damping plus Ikeda's own B_W + B_F against the measured total, within 30 % for every cylinder."""
    ship, sec, omega = ikeda_2d_case(row)
    b_e_star = eddy_damping(ship, [sec], omega, row[1]) / ship.nondimensional_scale * 3 * math.pi / 8
    predicted_total = b_e_star + row[4]
    assert predicted_total == pytest.approx(row[2], rel=0.30)


@pytest.mark.parametrize("row", [r for r in IKEDA_2D if (r[2] - r[4]) / r[2] >= 0.7],
                         ids=lambda r: f"{r[0]}-w{r[3]}")
def test_eddy_coefficient_against_ikeda_1978_where_eddy_dominates(row):
    """Where the eddy part is >= 70 % of the measured total (A, B, C, D, K, L) the experimental C_R is well
    defined: Ikeda's formula as implemented here reproduces it within 25 %."""
    ship, sec, omega = ikeda_2d_case(row)
    cr = eddy_coefficient(sec.half_breadth, sec.draft, sec.sigma, 0.0, sec.radius)
    assert cr == pytest.approx(row[11], rel=0.25)


def test_eddy_is_quadratic_damping_and_linearises_with_8_over_3pi():
    ship, secs = s175_ship(), s175_sections()
    w = S175_OMEGA
    b2 = eddy_quadratic_coefficient(ship, secs)
    for phi_a in (2 * DEG, 5 * DEG, 10 * DEG):
        assert eddy_damping(ship, secs, w, phi_a) == pytest.approx(8 / (3 * math.pi) * w * phi_a * b2, rel=1e-13)
    # energy per cycle of M = b2 |phi'| phi' by quadrature equals pi omega phi_a^2 B_E
    phi_a = 7 * DEG
    t = np.linspace(0, 2 * math.pi / w, 200001)
    pd = phi_a * w * np.cos(w * t)
    energy = np.trapezoid(b2 * np.abs(pd) * pd * pd, t)
    assert energy == pytest.approx(math.pi * w * phi_a ** 2 * eddy_damping(ship, secs, w, phi_a), rel=1e-6)


def test_eddy_speed_reduction_and_high_speed_limit():
    ship, secs = s175_ship(), s175_sections()
    w, L = S175_OMEGA, 175.0
    b0 = eddy_damping(ship, secs, w, 5 * DEG, 0.0)
    prev = b0
    for U in (1.0, 3.0, S175_U, 10.0, 20.0):
        k = w * L / U
        factor = (0.04 * k) ** 2 / (1 + (0.04 * k) ** 2)
        bu = eddy_damping(ship, secs, w, 5 * DEG, U)
        assert bu == pytest.approx(b0 * factor, rel=1e-12)
        assert bu < prev
        prev = bu
    assert eddy_damping(ship, secs, w, 5 * DEG, 100.0) / b0 < 1e-3
    assert eddy_speed_factor(w, 0.0, L) == 1.0


def test_eddy_is_zero_when_the_roll_axis_is_below_the_keel():
    assert eddy_coefficient(5.0, 2.0, 0.9, og=2.5) == 0.0


# =========================================================================================== lift
def test_lift_proportional_to_speed_and_zero_at_rest():
    ship = s175_ship()
    assert lift_damping(ship, 0.0) == 0.0
    b1 = lift_damping(ship, 3.0)
    assert lift_damping(ship, 6.0) == pytest.approx(2 * b1, rel=1e-14)
    assert lift_damping(ship, 3.0) > 0


def test_lift_hand_calculation_and_roll_axis_sign():
    """B_L = rho/2 (L d) U k_N l0 lR [1 - 1.4 OG/lR + 0.7 OG^2/(l0 lR)], kappa = 0.1 for C_M = 0.97."""
    L, B, d, og, rho, U = 175.0, 25.4, 9.5, 0.25, 1025.0, S175_U
    k_n = 2 * math.pi * d / L + 0.1 * (4.1 * B / L - 0.045)
    l0, lr = 0.3 * d, 0.5 * d
    hand = 0.5 * rho * L * d * U * k_n * l0 * lr * (1 - 1.4 * og / lr + 0.7 * og ** 2 / (l0 * lr))
    assert lift_damping(s175_ship(), U) == pytest.approx(hand, rel=1e-13)
    # raising G (OG more negative) lengthens both lever arms: more lift damping
    high = RollDampingShip(lpp=L, beam=B, draft=d, cb=0.57, cm=0.97, og=-2.0)
    low = RollDampingShip(lpp=L, beam=B, draft=d, cb=0.57, cm=0.97, og=+2.0)
    assert lift_damping(high, U) > lift_damping(s175_ship(), U) > lift_damping(low, U)


# =========================================================================================== bilge keels
def _printed_b0(h0, m1, m2):
    """B0 with the coefficients printed in ITTC 7.5-02-07-04.5 / Himeno (1981) for m5, m6 and the girths 0.215,
    and the flat-bottom term m4^3 of the derivation (the transcriptions print m2^2 there)."""
    m3, m4 = 1 - m1 - m2, h0 - m1
    den = (h0 - 0.215 * m1) * (1 - 0.215 * m1)
    m5 = (0.414 * h0 + 0.0651 * m1 ** 2 - (0.382 * h0 + 0.0106) * m1) / den
    m6 = (0.414 * h0 + 0.0651 * m1 ** 2 - (0.382 + 0.0106 * h0) * m1) / den
    return (m4 ** 3 / (3 * (h0 - 0.215 * m1)) + (1 - m1) ** 2 * (2 * m3 - m2) / (6 * (1 - 0.215 * m1))
            + m1 * (m3 * m5 + m4 * m6))


@pytest.mark.parametrize("h0,m1,m2", [(1.34, 0.46, 0.026), (1.0, 0.3, -0.5), (2.0, 0.2, 0.1), (1.6, 0.6, -1.0)])
def test_bilge_keel_integrals_reproduce_the_printed_coefficients(h0, m1, m2):
    a0, b0 = bilge_keel_pressure_integrals(h0, m1, m2, 0.01)
    assert b0 == pytest.approx(_printed_b0(h0, m1, m2), rel=2e-3)


def _girth_point(h0, m1, s):
    """Idealised half section (d = 1) by girth s from the waterline: side wall, quarter-circle bilge of radius m1,
    flat bottom to the centre line. Returns (y, z, n_y, n_z) with n the outward normal."""
    side = 1 - m1
    arc = m1 * math.pi / 2
    if s <= side:
        return h0, s, 1.0, 0.0
    if s <= side + arc:
        t = (s - side) / m1
        return (h0 - m1) + m1 * math.cos(t), (1 - m1) + m1 * math.sin(t), math.cos(t), math.sin(t)
    return (h0 - m1) - (s - side - arc), 1.0, 0.0, 1.0


@pytest.mark.parametrize("h0,m1,m2,s0", [(1.34, 0.46, 0.026, 0.2), (1.34, 0.46, 0.026, 0.6), (1.0, 0.3, -0.5, 0.1),
                                         (2.0, 0.2, 0.1, 0.4)])
def test_bilge_keel_integrals_by_direct_quadrature_of_ikedas_pressure_model(h0, m1, m2, s0):
    """Independent numerical integration (adaptive quadrature along the girth of the idealised contour) of the
    pressure model behind A0, B0: C_p- constant over a girth S0 on each side of the keel, C_p+ linear in girth
    from 0 at the waterline and at the centre line to the keel; lever = signed moment arm of the normal force
    about the roll axis (0, m2), with the sign that makes both faces of the keel damp."""
    from scipy.integrate import quad
    side, arc = 1 - m1, m1 * math.pi / 2
    gk = side + arc / 2
    total = side + arc + (h0 - m1)

    def face_lever(s):
        y, z, ny, nz = _girth_point(h0, m1, s)
        return (1.0 if s >= gk else -1.0) * (y * nz - (z - m2) * ny)

    def lin(s):
        return s / gk if s < gk else (total - s) / (total - gk)

    brk = [side, gk, side + arc]
    a0_num = sum(quad(face_lever, lo, hi, epsabs=1e-13, epsrel=1e-12)[0]
                 for lo, hi in zip([gk - s0] + [b for b in brk if gk - s0 < b < gk + s0],
                                   [b for b in brk if gk - s0 < b < gk + s0] + [gk + s0]))
    b0_num = sum(quad(lambda s: lin(s) * face_lever(s), lo, hi, epsabs=1e-13, epsrel=1e-12)[0]
                 for lo, hi in zip([0.0] + brk, brk + [total]))
    a0, b0 = bilge_keel_pressure_integrals(h0, m1, m2, s0)
    assert a0 == pytest.approx(a0_num, rel=1e-9)
    assert b0 == pytest.approx(b0_num, rel=1e-9)


def test_no_bilge_keels_no_bilge_keel_damping():
    r = equivalent_linear_damping(s175_ship(), s175_sections(), S175_OMEGA, 5 * DEG)
    assert r.bilge_keel_normal == 0.0 and r.bilge_keel_pressure == 0.0


def test_bilge_keel_amplitude_dependence_at_zero_speed():
    """Normal-force part: (8/3pi) rho r^3 omega b f^2 [22.5 b/(pi r f) + 2.4 phi_a] per unit length - exactly
    affine in phi_a (the Keulegan-Carpenter term of C_D cancels one phi_a): hand calculation on a prismatic
    stretch. The total keel damping grows with phi_a; it does not depend on speed."""
    bk = BilgeKeel(-20.0, 20.0, 0.45)
    ship = s175_ship((bk,))
    secs = [RollSection(x=x, half_breadth=12.7, draft=9.5, sigma=0.97, dx=2.0) for x in np.arange(-29.0, 30.0, 2.0)]
    w = S175_OMEGA
    R = bilge_radius(12.7, 9.5, 0.97)
    r = rd.bilge_keel_distance(12.7, 9.5, 0.25, R)
    f = 1 + 0.3 * math.exp(-160 * 0.03)
    for phi_a in (2 * DEG, 5 * DEG, 10 * DEG, 15 * DEG):
        hand = 8 / (3 * math.pi) * 1025.0 * r ** 3 * w * 0.45 * f ** 2 * (
            22.5 * 0.45 / (math.pi * r * f) + 2.4 * phi_a) * 40.0
        assert bilge_keel_damping(ship, secs, w, phi_a).normal == pytest.approx(hand, rel=1e-12)
    tot = [bilge_keel_damping(ship, secs, w, p * DEG).total for p in (2, 5, 10, 15)]
    assert np.all(np.diff(tot) > 0)
    assert bilge_keel_damping(ship, secs, w, 5 * DEG, S175_U).total == bilge_keel_damping(ship, secs, w, 5 * DEG).total


def test_bilge_keel_length_is_the_overlap_with_the_strips():
    """A keel covering half a strip counts half of it; two keels add."""
    secs = [RollSection(x=0.0, half_breadth=12.7, draft=9.5, sigma=0.97, dx=10.0)]
    one = bilge_keel_damping(s175_ship((BilgeKeel(-5.0, 5.0, 0.4),)), secs, S175_OMEGA, 5 * DEG).total
    half = bilge_keel_damping(s175_ship((BilgeKeel(0.0, 50.0, 0.4),)), secs, S175_OMEGA, 5 * DEG).total
    two = bilge_keel_damping(s175_ship((BilgeKeel(-5.0, 0.0, 0.4), BilgeKeel(0.0, 5.0, 0.4))), secs,
                             S175_OMEGA, 5 * DEG).total
    assert half == pytest.approx(0.5 * one, rel=1e-12)
    assert two == pytest.approx(one, rel=1e-12)


SHIPS_KMI = [(175.0, 25.4, 9.5, 0.57, 0.97, 9.25), (175.0, 25.4, 9.5, 0.57, 0.97, 11.0),
             (150.0, 25.0, 8.0, 0.70, 0.98, 8.5), (200.0, 32.0, 10.0, 0.65, 0.95, 12.0),
             (150.0, 25.0, 8.0, 0.80, 0.99, 7.0)]


@pytest.mark.parametrize("ship_data", SHIPS_KMI, ids=[f"L{s[0]:g}-Cm{s[4]}-KG{s[5]}" for s in SHIPS_KMI])
@pytest.mark.parametrize("bbk_b,lbk_l", [(0.0177, 0.25), (0.015, 0.30), (0.03, 0.20)])
def test_bilge_keel_against_kawahara_2009(ship_data, bbk_b, lbk_l):
    """KMI09's regression of Ikeda's bilge-keel component for ships whose keel region is parallel middle body
    (all strips = the midship section, sigma = C_M): ours within 35 % for phi_a = 5, 10, 15 deg (observed
    0.87-1.32; the regression and the hull forms behind it are not ours)."""
    L, B, d, cb, cm, kg = ship_data
    bk = BilgeKeel(-0.5 * lbk_l * L, 0.5 * lbk_l * L, bbk_b * B)
    ship = RollDampingShip(lpp=L, beam=B, draft=d, cb=cb, cm=cm, kg=kg, bilge_keels=(bk,))
    n = 40
    secs = [RollSection(x=-L / 2 + (i + 0.5) * L / n, half_breadth=B / 2, draft=d, sigma=cm, dx=L / n)
            for i in range(n)]
    w_hat = S175_OMEGA * math.sqrt(B / (2 * G))
    for deg in (5, 10, 15):
        ours = bilge_keel_damping(ship, secs, S175_OMEGA, deg * DEG).total / ship.nondimensional_scale
        ref = kmi_bilge_keel_hat(cb, B / d, cm, ship.og / d, w_hat, deg * DEG, bbk_b, lbk_l)
        assert ours == pytest.approx(ref, rel=0.35)


# =========================================================================================== linearisation
def test_equivalent_linearisation_energy_identity():
    """int_0^T M(phi') phi' dt = pi omega phi_a^2 B_eq for M = B1 phi' + B2 |phi'| phi' + B3 phi'^3."""
    b1, b2, b3 = 2.0e6, 3.0e8, 5.0e9
    for omega, phi_a in [(0.37, 5 * DEG), (0.37, 10 * DEG), (1.3, 20 * DEG)]:
        t = np.linspace(0, 2 * math.pi / omega, 400001)
        pd = phi_a * omega * np.cos(omega * t)
        m = b1 * pd + b2 * np.abs(pd) * pd + b3 * pd ** 3
        energy = np.trapezoid(m * pd, t)
        beq = equivalent_linear_coefficient(b1, b2, omega, phi_a, b3)
        assert energy == pytest.approx(math.pi * omega * phi_a ** 2 * beq, rel=1e-8)


def test_fraction_of_critical_gives_the_logarithmic_decrement():
    """Free decay of I phi'' + B phi' + C phi = 0 with B from fraction_of_critical: successive peaks decay by
    exp(-2 pi zeta / sqrt(1 - zeta^2))."""
    from scipy.integrate import solve_ivp
    c44, i44, zeta = 3.0e8, 2.3e9, 0.08
    b = fraction_of_critical(zeta, c44, i44)
    assert b == pytest.approx(2 * zeta * math.sqrt(c44 * i44), rel=1e-15)
    sol = solve_ivp(lambda t, x: [x[1], -(b * x[1] + c44 * x[0]) / i44], (0, 120), [0.1, 0.0],
                    rtol=1e-10, atol=1e-12, dense_output=True)
    t = np.linspace(0, 120, 240001)
    phi = sol.sol(t)[0]
    peaks = phi[1:-1][(phi[1:-1] > phi[:-2]) & (phi[1:-1] > phi[2:])]
    dec = np.log(peaks[:-1] / peaks[1:])
    assert np.allclose(dec, 2 * math.pi * zeta / math.sqrt(1 - zeta ** 2), rtol=1e-4)


def test_nondimensional_damping_definition():
    ship = s175_ship()
    vol = 0.57 * 175 * 25.4 * 9.5
    assert nondimensional_damping(1.0e7, ship) == pytest.approx(1.0e7 / (1025 * vol * 25.4 ** 2)
                                                                * math.sqrt(25.4 / (2 * G)), rel=1e-14)
    assert rd.dimensional_damping(nondimensional_damping(1.0e7, ship), ship) == pytest.approx(1.0e7, rel=1e-14)


def test_total_is_the_sum_of_the_components_plus_the_given_wave_damping():
    ship, secs = s175_ship((BilgeKeel(-20, 20, 0.45),)), s175_sections()
    r = equivalent_linear_damping(ship, secs, S175_OMEGA, 8 * DEG, S175_U, b44_wave=3.0e6)
    parts = (friction_damping(ship, S175_OMEGA, 8 * DEG, S175_U) + eddy_damping(ship, secs, S175_OMEGA, 8 * DEG, S175_U)
             + lift_damping(ship, S175_U) + bilge_keel_damping(ship, secs, S175_OMEGA, 8 * DEG).total + 3.0e6)
    assert r.total == pytest.approx(parts, rel=1e-14)
    assert r.total_hat == pytest.approx(nondimensional_damping(parts, ship), rel=1e-14)


# =========================================================================================== amplitude iteration
@pytest.mark.parametrize("omega_ratio", [1.0, 0.9, 1.15])
def test_self_consistent_amplitude_of_a_one_dof_roll_model(omega_ratio):
    """B44(phi) = B1 + c phi_a (eddy-like). At resonance phi = M/(omega B44(phi)) is the positive root of
    c phi^2 + B1 phi - M/omega = 0; off resonance the converged phi must reproduce the linear RAO."""
    c44, i44, b1, c, m = 3.0e8, 2.27e9, 5.0e6, 6.0e7, 1.1e7
    w0 = math.sqrt(c44 / i44)
    w = omega_ratio * w0

    def amplitude(b):
        return m / abs(c44 - i44 * w ** 2 + 1j * w * b)

    sol = solve_roll_amplitude(amplitude, lambda p: b1 + c * p, phi_a0=0.05, tol=1e-10)
    assert sol.converged
    assert sol.phi_a == pytest.approx(amplitude(b1 + c * sol.phi_a), rel=1e-8)
    if omega_ratio == 1.0:
        root = (-b1 + math.sqrt(b1 ** 2 + 4 * c * m / w)) / (2 * c)
        assert sol.phi_a == pytest.approx(root, rel=1e-8)


def test_amplitude_iteration_rejects_bad_relaxation():
    with pytest.raises(ValueError, match="relaxation"):
        solve_roll_amplitude(lambda b: 0.1, lambda p: 1.0, relaxation=0.0)


# =========================================================================================== input checks
def test_input_checks():
    with pytest.raises(ValueError, match="exactly one"):
        RollDampingShip(lpp=100, beam=20, draft=8, cb=0.6, cm=0.98)
    with pytest.raises(ValueError, match="exactly one"):
        RollDampingShip(lpp=100, beam=20, draft=8, cb=0.6, cm=0.98, kg=8, og=0)
    with pytest.raises(ValueError, match="sigma"):
        RollSection(x=0, half_breadth=5, draft=4, sigma=1.2, dx=1)
    with pytest.raises(ValueError, match="x_start < x_end"):
        BilgeKeel(10.0, 5.0, 0.4)
    with pytest.raises(ValueError, match="speed"):
        lift_damping(s175_ship(), -1.0)
    with pytest.raises(ValueError, match="omega"):
        friction_damping(s175_ship(), 0.0, 0.1)
    with pytest.raises(ValueError, match="b44_wave"):
        equivalent_linear_damping(s175_ship(), s175_sections(), 0.4, 0.1, b44_wave=-1.0)
    assert s175_ship().og == pytest.approx(0.25, rel=1e-14)        # OG = d - KG, positive downward


# =========================================================================================== S-175
@pytest.mark.skipif(not OFFSETS.exists(), reason="hydro/data/s175_offsets.csv not present")
def test_s175_strip_table_matches_the_project_offsets():
    derived = s175_sections_from_offsets(OFFSETS)
    assert len(derived) == len(S175_STRIPS)
    assert np.allclose(np.array(derived), np.array(S175_STRIPS), atol=6e-5)


def test_s175_strips_reproduce_the_displacement():
    vol = sum(2 * s.half_breadth * s.draft * s.sigma * s.dx for s in s175_sections())
    assert vol == pytest.approx(s175_ship().displacement_volume, rel=0.01)


def test_s175_zero_speed_viscous_damping_against_kawahara_2009():
    """Friction + eddy of the naked S-175 at Fn = 0, T = 17.2 s, phi_a = 5 and 10 deg, against KMI09's formulas
    for the same particulars (B/d = 2.67, Cb = 0.57, Cm = 0.97, omega_hat = 0.415, inside the formula's ranges),
    for the actual OG/d = 0.026 and a sweep over the formula's OG/d range [-1.5, 0.2] (the damping changes 30-fold
    over it): every ratio within a factor 2 (observed 0.52-0.77; the regression's hull series has neither the
    S-175's skeg nor its bulb) and the ratio nearly constant over the sweep (max/min < 1.6)."""
    secs = s175_sections()
    w_hat = S175_OMEGA * math.sqrt(25.4 / (2 * G))
    ratios = []
    for ogd in (0.2, 0.25 / 9.5, -0.25, -0.5, -1.0, -1.5):
        ship = RollDampingShip(lpp=175.0, beam=25.4, draft=9.5, cb=0.57, cm=0.97, og=ogd * 9.5)
        for deg in (5, 10):
            r = equivalent_linear_damping(ship, secs, S175_OMEGA, deg * DEG, 0.0)
            ref = (kmi_friction_hat(ship, S175_OMEGA, deg * DEG, ship.nu)[0]
                   + kmi_eddy_hat(0.57, 25.4 / 9.5, 0.97, ogd, w_hat, deg * DEG))
            ratios.append((r.hat("friction") + r.hat("eddy")) / ref)
    ratios = np.array(ratios)
    assert np.all((ratios > 0.5) & (ratios < 2.0)), ratios
    assert ratios.max() / ratios.min() < 1.6, ratios


def s175_wave_damping(og=0.25, omega=S175_OMEGA):
    """Zero-speed wave-radiation roll damping by strip summation of the project's 2D solver on Lewis sections
    (the ellipse sigma = pi/4 where no Lewis form of the strip exists: bulb and skeg stations)."""
    from hydro.section.geometry import GeometryError, lewis_form
    from hydro.section.solver import SectionSolver
    tot = 0.0
    for s in s175_sections():
        try:
            c = lewis_form(2 * s.half_breadth, s.draft, s.sigma)
        except GeometryError:
            c = lewis_form(2 * s.half_breadth, s.draft, math.pi / 4)
        tot += SectionSolver(c, n_panels=40, roll_centre_z=og).solve(omega).damping[2, 2] * s.dx
    return tot


def test_s175_total_damping_is_physically_plausible():
    """Naked S-175 (no bilge keel data found), T = 17.2 s, phi_a = 5-10 deg, Fn 0 and 0.15, wave damping from the
    project's 2D solver. Criteria (ranges and their sources):
      * Fn 0: total B44_hat in [0.5, 2] x KMI09's friction + eddy + our B_W (see the test above for KMI09);
      * Fn 0.15: larger than at Fn 0, the increase dominated by hull lift (Ikeda, Himeno & Tanaka 1978: lift grows
        with U, eddy is suppressed by (0.04K)^2/(1 + (0.04K)^2), here 0.145);
      * the damping ratio zeta = B44/(2 C44/omega_0) (C44 = rho g V GM, I + A44 = C44/omega_0^2 from T = 17.2 s)
        between 0.3 % and 10 % - our own sanity band (a naked hull at full scale is lightly damped; more than
        10 % would need large keels), not a published number."""
    ship, secs = s175_ship(), s175_sections()
    bw = s175_wave_damping()
    assert 0.0 < nondimensional_damping(bw, ship) < 0.002
    c44 = 1025.0 * G * ship.displacement_volume * 1.25
    crit = 2 * c44 / S175_OMEGA
    w_hat = S175_OMEGA * math.sqrt(25.4 / (2 * G))
    for deg in (5, 10):
        r0 = equivalent_linear_damping(ship, secs, S175_OMEGA, deg * DEG, 0.0, b44_wave=bw)
        r1 = equivalent_linear_damping(ship, secs, S175_OMEGA, deg * DEG, S175_U, b44_wave=bw)
        kmi = (kmi_friction_hat(ship, S175_OMEGA, deg * DEG, ship.nu)[0]
               + kmi_eddy_hat(0.57, 25.4 / 9.5, 0.97, ship.og / 9.5, w_hat, deg * DEG)
               + nondimensional_damping(bw, ship))
        assert 0.5 < r0.total_hat / kmi < 2.0
        assert r1.total > r0.total
        assert r1.lift > 0.8 * (r1.total - r0.total + (r0.eddy - r1.eddy))
        assert r1.eddy == pytest.approx(r0.eddy * eddy_speed_factor(S175_OMEGA, S175_U, 175.0), rel=1e-12)
        for r in (r0, r1):
            assert 0.003 < r.total / crit < 0.10


def test_s175_beam_sea_roll_peak_is_finite_and_self_consistent():
    """1-DOF illustration at the natural period (omega = omega_0): long-wave beam-sea roll moment C44 k zeta_a
    (wall-sided Froude-Krylov, no diffraction), zeta_a = 1 m. The amplitude-dependent Ikeda damping bounds the
    resonant roll; the converged amplitude satisfies phi = M/(omega B44(phi)) and lies between 5 and 45 deg."""
    ship, secs = s175_ship(), s175_sections()
    bw = s175_wave_damping()
    c44 = 1025.0 * G * ship.displacement_volume * 1.25
    k = S175_OMEGA ** 2 / G
    m = c44 * k * 1.0
    for U in (0.0, S175_U):
        def damping(p):
            return equivalent_linear_damping(ship, secs, S175_OMEGA, p, U, b44_wave=bw).total
        sol = solve_roll_amplitude(lambda b: m / (S175_OMEGA * b), damping, phi_a0=5 * DEG, tol=1e-9)
        assert sol.converged
        assert sol.phi_a == pytest.approx(m / (S175_OMEGA * damping(sol.phi_a)), rel=1e-7)
        assert 5 * DEG < sol.phi_a < 45 * DEG
