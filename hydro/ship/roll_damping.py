"""Viscous roll damping of a ship by Ikeda's component method, equivalent-linearised.

Theory, sources and derivations: ``docs/theory/roll_damping.md``. Every component function returns the
*equivalent linear* roll damping coefficient B44 [N m s/rad] of the whole ship at roll frequency omega [rad/s]
(the encounter frequency when the ship has speed), roll amplitude phi_a [rad] and ship speed U >= 0 [m/s]:
the roll damping moment is ``-B44 * dphi/dt`` and B44 dissipates, per cycle of phi = phi_a sin(omega t), the same
energy as the nonlinear component it replaces (a moment B1 phi' + B2 |phi'| phi' gives
B44 = B1 + (8 / 3 pi) omega phi_a B2).

Conventions (the project's, ``hydro/hull.py``): ship axes x forward, y to starboard, z **down**, origin on the
calm waterline. ``og`` = OG = z of the roll axis (taken at G) = distance from the waterline **down** to G:
OG > 0 when G is below the waterline, OG = d - KG. This is the sign used by Kawahara, Maekawa & Ikeda (2009)
("Downward direction is positive") and, on physical grounds (docs, section 2), the one for which the formulas
below are written; ITTC 7.5-02-07-04.5 transcriptions and some codes print the friction and lift terms with the
opposite sign of OG.

Sources (abbreviations used in the docstrings)
----------------------------------------------
[H81]   Himeno, Y. (1981) Prediction of ship roll damping - state of the art. Report No. 239, Dept. of Naval
        Architecture and Marine Engineering, University of Michigan.
[IHT78] Ikeda, Y., Himeno, Y., Tanaka, N. (1978) A prediction method for ship roll damping. Report No. 00405,
        Dept. of Naval Architecture, University of Osaka Prefecture.
[I78]   Ikeda, Y. (1978) On eddy making component of roll damping force on naked hull. J. Soc. Naval Arch. Japan
        142 (Univ. Osaka Prefecture report 00403).
[IKHT77] Ikeda, Y., Komatsu, K., Himeno, Y., Tanaka, N. (1977) On roll damping force of ship - effects of hull
        surface pressure created by bilge keels. J. Kansai Soc. Naval Arch. 165.
[K58]   Kato, H. (1958) On the frictional resistance to the rolling of ships. J. Soc. Naval Arch. Japan 102.
[TK72]  Tamiya, S., Komura, T. (1972) Topics on ship rolling characteristics with advance speed. J. Soc. Naval
        Arch. Japan 132 (speed correction of friction).
[ITTC]  ITTC Recommended Procedure 7.5-02-07-04.5, Numerical Estimation of Roll Damping (2011).
[KMI09] Kawahara, Y., Maekawa, K., Ikeda, Y. (2009) A simple prediction formula of roll damping of conventional
        cargo ships on the basis of Ikeda's method and its limitation. Proc. STAB 2009 (also J. Shipping and
        Ocean Engineering 2 (2012) 201-210), with the authors' program Roll_Damping.for (2009-07-08).

The primary texts [H81], [ITTC] could not be read in full here; the formulas were taken from several public
transcriptions, which disagree in places, and every disputed term was settled by re-deriving it (docs,
"provenance" column). Where a term is re-derived the docstring says so.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

__all__ = [
    "RollSection",
    "section_from_contour",
    "BilgeKeel",
    "RollDampingShip",
    "RollDamping",
    "BilgeKeelDamping",
    "AmplitudeSolution",
    "lewis_coefficients",
    "bilge_radius",
    "wetted_surface",
    "friction_radius",
    "friction_damping",
    "eddy_coefficient",
    "eddy_quadratic_coefficient",
    "eddy_speed_factor",
    "eddy_damping",
    "lift_damping",
    "bilge_keel_distance",
    "bilge_keel_pressure_integrals",
    "bilge_keel_damping",
    "equivalent_linear_coefficient",
    "equivalent_linear_damping",
    "nondimensional_damping",
    "dimensional_damping",
    "fraction_of_critical",
    "solve_roll_amplitude",
    "NU_SEA",
]

#: kinematic viscosity of sea water at 15 deg C [m^2/s] (ITTC 7.5-02-01-03 fresh/sea water tables: 1.1883e-6)
NU_SEA = 1.19e-6
_SQRT2 = math.sqrt(2.0)
_Q = 1.0 - math.pi / 4.0          # 0.2146: girth deficit of a quarter-circle bilge, printed as 0.215 in [ITTC]


def _check_positive(name: str, value: float, allow_zero: bool = False) -> float:
    v = float(value)
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise ValueError(f"roll damping: {name} must be a {'non-negative' if allow_zero else 'positive'} "
                         f"finite number, got {value!r}")
    return v


# ============================================================================================ input data
@dataclass(frozen=True)
class RollSection:
    """One strip of the hull.

    x: longitudinal position of the strip centre [m] (any origin, + forward; only used to locate bilge keels);
    half_breadth: waterline half-breadth b [m]; draft: section draft d_s [m] (waterline to the lowest point of the
    section); sigma: section area coefficient A / (2 b d_s) [-]; dx: strip length [m];
    bilge_radius: R [m]; None = estimated from (b, d_s, sigma) by :func:`bilge_radius`.
    """

    x: float
    half_breadth: float
    draft: float
    sigma: float
    dx: float
    bilge_radius: float | None = None

    def __post_init__(self):
        if not math.isfinite(self.x):
            raise ValueError(f"roll damping: section x must be finite, got {self.x!r}")
        _check_positive("section half_breadth", self.half_breadth)
        _check_positive("section draft", self.draft)
        _check_positive("section dx", self.dx)
        s = float(self.sigma)
        if not (math.isfinite(s) and 0 < s <= 1):
            raise ValueError(f"roll damping: section sigma must be in (0, 1], got {self.sigma!r} (x = {self.x:g})")
        if self.bilge_radius is not None:
            _check_positive("section bilge_radius", self.bilge_radius, allow_zero=True)

    @property
    def radius(self) -> float:
        """The bilge radius used: the given one or the estimate of :func:`bilge_radius`."""
        if self.bilge_radius is not None:
            return float(self.bilge_radius)
        return bilge_radius(self.half_breadth, self.draft, self.sigma)


def section_from_contour(contour, x: float, dx: float, bilge_radius: float | None = None) -> RollSection:
    """A :class:`RollSection` from a ``hydro.section.geometry.SectionContour`` (z down from the waterline): draft = lowest
    point, sigma = area / (2 b d). b is the waterline half-breadth, or the largest half-breadth where the section is
    wider below the waterline (a bulb: sigma would exceed 1, and no Lewis form represents it)."""
    fy, _ = contour.full_polyline()
    b = max(float(contour.half_breadth), 0.5 * float(np.max(fy) - np.min(fy)))
    d = float(contour.draft)
    sigma = min(float(contour.area) / (2.0 * b * d), 1.0)
    return RollSection(x=float(x), half_breadth=b, draft=d, sigma=sigma, dx=float(dx), bilge_radius=bilge_radius)


@dataclass(frozen=True)
class BilgeKeel:
    """A **pair** of bilge keels (port and starboard), mounted at the 45-degree point of the bilge.

    x_start < x_end [m] in the same axis as :attr:`RollSection.x`; breadth: b_BK, the keel's height normal to the
    hull [m].
    """

    x_start: float
    x_end: float
    breadth: float

    def __post_init__(self):
        if not (math.isfinite(self.x_start) and math.isfinite(self.x_end) and self.x_end > self.x_start):
            raise ValueError(f"roll damping: bilge keel needs finite x_start < x_end, got "
                             f"{self.x_start!r}, {self.x_end!r}")
        _check_positive("bilge keel breadth", self.breadth)

    @property
    def length(self) -> float:
        return self.x_end - self.x_start


@dataclass(frozen=True)
class RollDampingShip:
    """Ship data for the roll damping.

    lpp, beam, draft [m] (midship, even keel); cb, cm: block and midship-section coefficients [-];
    give exactly one of kg (G above the base line [m]) or og (G below the waterline [m], OG = draft - KG);
    rho [kg/m^3], nu (kinematic viscosity [m^2/s], default 1.19e-6), g [m/s^2];
    volume: displaced volume [m^3] (default cb * lpp * beam * draft); bilge_keels: sequence of
    :class:`BilgeKeel`; wetted_surface: S_f [m^2] for the friction component (default: Kato's estimate
    lpp (1.7 draft + cb beam), :func:`wetted_surface`).
    """

    lpp: float
    beam: float
    draft: float
    cb: float
    cm: float
    kg: float | None = None
    og: float | None = None
    rho: float = 1025.0
    nu: float = NU_SEA
    g: float = 9.81
    volume: float | None = None
    bilge_keels: tuple = ()
    wetted_surface: float | None = None

    def __post_init__(self):
        for nm in ("lpp", "beam", "draft", "rho", "nu", "g"):
            _check_positive(nm, getattr(self, nm))
        for nm in ("cb", "cm"):
            v = float(getattr(self, nm))
            if not (math.isfinite(v) and 0 < v <= 1):
                raise ValueError(f"roll damping: {nm} must be in (0, 1], got {v!r}")
        if (self.kg is None) == (self.og is None):
            raise ValueError("roll damping: give exactly one of kg (G above base) or og (G below waterline)")
        if self.kg is not None:
            if not math.isfinite(self.kg):
                raise ValueError(f"roll damping: kg must be finite, got {self.kg!r}")
            object.__setattr__(self, "og", float(self.draft) - float(self.kg))
        else:
            if not math.isfinite(self.og):
                raise ValueError(f"roll damping: og must be finite, got {self.og!r}")
            object.__setattr__(self, "kg", float(self.draft) - float(self.og))
        if self.volume is not None:
            _check_positive("volume", self.volume)
        if self.wetted_surface is not None:
            _check_positive("wetted_surface", self.wetted_surface)
        bk = tuple(self.bilge_keels)
        for k in bk:
            if not isinstance(k, BilgeKeel):
                raise TypeError(f"roll damping: bilge_keels must hold BilgeKeel objects, got {type(k).__name__}")
        object.__setattr__(self, "bilge_keels", bk)

    @property
    def displacement_volume(self) -> float:
        """Displaced volume [m^3]: the given one, else C_B L B d."""
        return float(self.volume) if self.volume is not None else self.cb * self.lpp * self.beam * self.draft

    @property
    def nondimensional_scale(self) -> float:
        """rho V B^2 / sqrt(B / 2g): B44 = B44_hat * this [N m s/rad] ([H81], [ITTC] nomenclature)."""
        return self.rho * self.displacement_volume * self.beam ** 2 / math.sqrt(self.beam / (2.0 * self.g))


# ============================================================================================ geometry
def lewis_coefficients(h0: float, sigma: float) -> tuple[float, float, float]:
    """Lewis-form coefficients (a1, a3) of a section with half-breadth/draft ratio h0 = b/d and area coefficient
    sigma; returns (a1, a3, sigma_used).

    Classical closed form (Lewis 1929; as in ``docs/theory/section_solver.md``):
    c1 = (3 + 4 sigma/pi) + (1 - 4 sigma/pi) ((h0 - 1)/(h0 + 1))^2, a3 = (-c1 + 3 + sqrt(9 - 2 c1)) / c1,
    a1 = (h0 - 1)(1 + a3)/(h0 + 1); the contour is y = M[(1 + a1) sin psi - a3 sin 3psi],
    z = M[(1 - a1) cos psi + a3 cos 3psi], M = b/(1 + a1 + a3), psi = 0 at the keel.

    Combinations without a usable Lewis form (no real root, a mapping that folds - |dw/ds| = 0 somewhere - or a
    contour crossing the centre line or the waterline by more than 0.1 % of the draft) are replaced by the nearest valid sigma towards pi/4 (the
    ellipse, always valid), found by bisection; sigma_used reports it. Full forms (sigma -> 1) are kept although
    their contour bulges a few per cent beyond the b x d box (a keel or bilge bump, e.g. +2.9 % at H0 = 1.37,
    sigma = 1): Ikeda's eddy formula only uses r_max and the surface velocity of the form. This is the usual
    practice of strip-theory codes for the sectional eddy formula, which needs a1, a3 at every station.
    """
    h0 = _check_positive("h0", h0)
    sigma = float(sigma)
    if not math.isfinite(sigma) or sigma <= 0:
        raise ValueError(f"roll damping: sigma must be positive, got {sigma!r}")

    def coeffs(s):
        k = ((h0 - 1.0) / (h0 + 1.0)) ** 2
        c1 = (3.0 + 4.0 * s / math.pi) + (1.0 - 4.0 * s / math.pi) * k
        disc = 9.0 - 2.0 * c1
        if disc < 0:
            return None
        a3 = (-c1 + 3.0 + math.sqrt(disc)) / c1
        a1 = (h0 - 1.0) * (1.0 + a3) / (h0 + 1.0)
        return a1, a3

    psi = np.linspace(0.0, 0.5 * math.pi, 181)

    def valid(s):
        c = coeffs(s)
        if c is None:
            return False
        a1, a3 = c
        jac = 1 + a1 ** 2 + 9 * a3 ** 2 + 2 * a1 * (1 - 3 * a3) * np.cos(2 * psi) - 6 * a3 * np.cos(4 * psi)
        if np.any(jac <= 1e-9):
            return False
        m = h0 / (1 + a1 + a3)                      # contour scaled to d = 1 at psi = 0 -> b = h0
        y = m * ((1 + a1) * np.sin(psi) - a3 * np.sin(3 * psi))
        z = m * ((1 - a1) * np.cos(psi) + a3 * np.cos(3 * psi))
        tol = 1e-3                                   # tolerated centre-line / waterline crossing (of d)
        return bool(np.all(y >= -tol) and np.all(z >= -tol))

    s_used = sigma
    if not valid(sigma):
        lo, hi = math.pi / 4.0, sigma                # lo valid (ellipse), hi invalid
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if valid(mid):
                lo = mid
            else:
                hi = mid
        s_used = lo
    a1, a3 = coeffs(s_used)
    return a1, a3, s_used


def bilge_radius(half_breadth: float, draft: float, sigma: float) -> float:
    """Bilge radius R [m] of a section idealised as a rectangle b x d (half section) with one quarter-circle bilge.

    Area balance (re-derived; the same formula as [ITTC] / [H81]): sigma b d = b d - (1 - pi/4) R^2, i.e.
    R = 2 d sqrt(H0 (1 - sigma) / (4 - pi)) with H0 = b/d, limited to R <= min(b, d) (the limits of [H81]:
    R = d when H0 >= 1 and R/d > 1, R = b when H0 < 1 and R/d > H0). sigma >= 1 gives R = 0 (square bilge).
    """
    b = _check_positive("half_breadth", half_breadth)
    d = _check_positive("draft", draft)
    s = float(sigma)
    if s >= 1.0:
        return 0.0
    r = 2.0 * d * math.sqrt((b / d) * (1.0 - s) / (4.0 - math.pi))
    return min(r, b, d)


# ============================================================================================ friction
def wetted_surface(ship: RollDampingShip) -> float:
    """Wetted surface S_f [m^2]: the given one or Kato's estimate L (1.7 d + C_B B) ([K58] via [H81], [ITTC])."""
    if ship.wetted_surface is not None:
        return float(ship.wetted_surface)
    return ship.lpp * (1.7 * ship.draft + ship.cb * ship.beam)


def friction_radius(ship: RollDampingShip) -> float:
    """Mean radius r_f [m] of the wetted hull about the roll axis ([K58] via [H81], [KMI09]):

    r_f = [(0.887 + 0.145 C_B) S_f / L - 2 OG] / pi, OG positive downward (G below the waterline).

    [KMI09] prints ``RF = d((0.887 + 0.145 CB)(1.7 + CB B/d) - 2 OG/d)/pi`` with OG/d "downward positive": lowering
    the roll axis towards the hull's centroid of girth shortens the mean radius, as it must.
    """
    sf = wetted_surface(ship)
    rf = ((0.887 + 0.145 * ship.cb) * sf / ship.lpp - 2.0 * ship.og) / math.pi
    if rf <= 0:
        raise ValueError(f"roll damping: friction radius r_f = {rf:g} m <= 0 (roll axis OG = {ship.og:g} m "
                         f"too far below the waterline for Kato's formula)")
    return rf


def friction_damping(ship: RollDampingShip, omega: float, phi_a: float, speed: float = 0.0,
                     turbulent: bool = True) -> float:
    """Frictional roll damping B_F [N m s/rad], Kato's formula with the speed correction of Tamiya & Komura.

    Zero speed ([K58] as given in [H81]):
        B_F0 = 0.787 rho S_f r_f^2 sqrt(omega nu) [1 + 0.00814 (r_f^2 phi_a^2 omega / nu)^0.386]
    (the bracket is Kato's turbulent correction; ``turbulent=False`` keeps the laminar term only, the form used
    by [KMI09]). Equivalently B_F0 = (4/3 pi) rho S_f r_f^3 phi_a omega C_f with
    C_f = 1.328 R_n^-1/2 + 0.014 R_n^-0.114, R_n = 0.512 (r_f phi_a)^2 omega / nu ([ITTC], [KMI09]); the test
    suite checks that the two forms agree.
    Forward speed ([TK72] via [H81]): B_F = B_F0 (1 + 4.1 U / (omega L)).
    """
    omega = _check_positive("omega", omega)
    phi_a = _check_positive("phi_a", phi_a, allow_zero=True)
    speed = _check_positive("speed", speed, allow_zero=True)
    sf = wetted_surface(ship)
    rf = friction_radius(ship)
    b0 = 0.787 * ship.rho * sf * rf ** 2 * math.sqrt(omega * ship.nu)
    if turbulent and phi_a > 0:
        b0 *= 1.0 + 0.00814 * (rf ** 2 * phi_a ** 2 * omega / ship.nu) ** 0.386
    return b0 * (1.0 + 4.1 * speed / (omega * ship.lpp))


# ============================================================================================ eddy
def _lewis_r(m, a1, a3, psi):
    return m * math.hypot((1 + a1) * math.sin(psi) - a3 * math.sin(3 * psi),
                          (1 - a1) * math.cos(psi) + a3 * math.cos(3 * psi))


def eddy_coefficient(half_breadth: float, draft: float, sigma: float, og: float,
                     radius: float | None = None, details: bool = False):
    """Ikeda's sectional eddy-making coefficient C_R [-] at zero speed ([I78], as given in [H81] and [ITTC]).

    The nonlinear sectional moment is M_E = (1/2) rho d^4 C_R |phi'| phi' (per unit length), hence the
    equivalent linear sectional damping B_E0' = (4 / 3 pi) rho d^4 omega phi_a C_R.

        C_R = (r_max/d)^2 C_p {(1 - f1 R/d)(1 - OG/d - f1 R/d) + f2 (H0 - f1 R/d)^2}
        f1 = (1/2)[1 + tanh(20 (sigma - 0.7))]
        f2 = (1/2)[1 - cos(pi sigma)] - 1.5 [1 - exp(-5 (1 - sigma))] sin^2(pi sigma)
        C_p = (1/2)[0.87 exp(-gamma) - 4 exp(-0.187 gamma) + 3]
        gamma = sqrt(pi) f3 (r_max + (2M/H) sqrt(A^2 + B^2)) / (2 d' sqrt(H0' sigma'))
        f3 = 1 + 4 exp(-1.65e5 (1 - sigma)^2)

    gamma = V_max / V_mean is the ratio of the largest relative flow speed on the section (body speed at r_max plus
    the potential-flow speed of the rotating Lewis double body, (2M/H) sqrt(A^2 + B^2) per unit roll rate - checked
    against the conformal-map solution in the tests) to the speed at the radius 2 d' sqrt(H0' sigma'/pi) of the
    semicircle of equal area. The section below the roll axis is used for the flow: d' = d - OG,
    H0' = b/d', sigma' = (sigma d - OG)/d' (printed as H0/(1 - OG/d), (sigma - OG/d)/(1 - OG/d)); its Lewis
    coefficients a1, a3 (:func:`lewis_coefficients`), M = b/(1 + a1 + a3) and r_max (distance from the roll axis)
    are taken at the larger-r candidate of psi1 = 0 (keel) and psi2 = (1/2) arccos(a1 (1 + a3) / (4 a3)) (the
    bilge extremum of r); A, B, H are Ikeda's functions of psi (docs). For OG = 0 this reading and the one that
    takes a1, a3 of the whole section coincide.

    Parameters: half_breadth b, draft d (section), sigma, og (OG, + down), radius R (None: :func:`bilge_radius`).
    Returns C_R (>= 0), or (C_R, dict of intermediate values) with ``details=True``.
    A roll axis at or below the keel (d' <= 0) gives C_R = 0: the model does not apply there.
    """
    b = _check_positive("half_breadth", half_breadth)
    d = _check_positive("draft", draft)
    s = float(sigma)
    og = float(og)
    r_b = bilge_radius(b, d, s) if radius is None else float(radius)
    h0 = b / d
    dp = d - og
    info = {}
    if dp <= 1e-9 * d:
        return (0.0, info) if details else 0.0
    h0p = b / dp
    sp = (s * d - og) / dp
    a1, a3, sp_used = lewis_coefficients(h0p, max(sp, 1e-3))
    m = b / (1.0 + a1 + a3)
    psi = 0.0
    r_max = _lewis_r(m, a1, a3, 0.0)
    if abs(a3) > 1e-12:
        arg = a1 * (1.0 + a3) / (4.0 * a3)
        if abs(arg) <= 1.0:
            psi2 = 0.5 * math.acos(arg)
            r2 = _lewis_r(m, a1, a3, psi2)
            if r2 > r_max:
                psi, r_max = psi2, r2
    A = (-2 * a3 * math.cos(5 * psi) + a1 * (1 - a3) * math.cos(3 * psi)
         + ((6 - 3 * a1) * a3 ** 2 + (a1 ** 2 - 3 * a1) * a3 + a1 ** 2) * math.cos(psi))
    B = (-2 * a3 * math.sin(5 * psi) + a1 * (1 - a3) * math.sin(3 * psi)
         + ((6 + 3 * a1) * a3 ** 2 + (3 * a1 + a1 ** 2) * a3 + a1 ** 2) * math.sin(psi))
    H = 1 + a1 ** 2 + 9 * a3 ** 2 + 2 * a1 * (1 - 3 * a3) * math.cos(2 * psi) - 6 * a3 * math.cos(4 * psi)
    f3 = 1.0 + 4.0 * math.exp(-1.65e5 * (1.0 - s) ** 2)
    v_max = f3 * (r_max + 2.0 * m / H * math.hypot(A, B))     # per unit roll rate [m]
    gamma = math.sqrt(math.pi) * v_max / (2.0 * dp * math.sqrt(h0p * sp_used))
    cp = 0.5 * (0.87 * math.exp(-gamma) - 4.0 * math.exp(-0.187 * gamma) + 3.0)
    f1 = 0.5 * (1.0 + math.tanh(20.0 * (s - 0.7)))
    f2 = 0.5 * (1.0 - math.cos(math.pi * s)) - 1.5 * (1.0 - math.exp(-5.0 * (1.0 - s))) * math.sin(math.pi * s) ** 2
    rr = f1 * r_b / d
    brace = (1.0 - rr) * (1.0 - og / d - rr) + f2 * (h0 - rr) ** 2
    cr = max(0.0, (r_max / d) ** 2 * cp * brace)
    if details:
        info = dict(a1=a1, a3=a3, sigma_prime=sp, sigma_prime_used=sp_used, H0_prime=h0p, M=m, psi=psi,
                    r_max=r_max, A=A, B=B, H=H, f1=f1, f2=f2, f3=f3, gamma=gamma, Cp=cp, brace=brace, R=r_b)
        return cr, info
    return cr


def eddy_quadratic_coefficient(ship: RollDampingShip, sections: Sequence[RollSection]) -> float:
    """B_E2 [N m s^2/rad^2] of the zero-speed eddy moment M_E = B_E2 |phi'| phi':
    B_E2 = (1/2) rho sum_i d_i^4 C_R,i dx_i ([I78] sectional form integrated along the hull, [H81])."""
    tot = 0.0
    for sec in sections:
        cr = _eddy_coefficient_cached(sec.half_breadth, sec.draft, sec.sigma, ship.og, sec.radius)
        tot += sec.draft ** 4 * cr * sec.dx
    return 0.5 * ship.rho * tot


@functools.lru_cache(maxsize=8192)
def _eddy_coefficient_cached(half_breadth, draft, sigma, og, radius):
    """eddy_coefficient memoised on its (float) arguments: C_R is a property of the section alone, not of the roll
    frequency, and an equivalent-linear damping per encounter frequency would otherwise repeat the Lewis-form
    search (a bisection over the contour's validity) at every station for every frequency."""
    return eddy_coefficient(half_breadth, draft, sigma, og, radius)


def eddy_speed_factor(omega: float, speed: float, lpp: float) -> float:
    """Forward-speed reduction of the eddy component ([IHT78] via [H81], [ITTC]):
    B_E / B_E0 = (0.04 K)^2 / (1 + (0.04 K)^2), K = omega L / U (= 1 at U = 0)."""
    omega = _check_positive("omega", omega)
    speed = _check_positive("speed", speed, allow_zero=True)
    k2 = (0.04 * omega * lpp) ** 2
    return k2 / (k2 + speed ** 2)


def eddy_damping(ship: RollDampingShip, sections: Sequence[RollSection], omega: float, phi_a: float,
                 speed: float = 0.0) -> float:
    """Eddy-making roll damping B_E [N m s/rad] of the naked hull:
    B_E = (8 / 3 pi) omega phi_a B_E2 * eddy_speed_factor = (4 / 3 pi) rho omega phi_a sum d^4 C_R dx * factor."""
    omega = _check_positive("omega", omega)
    phi_a = _check_positive("phi_a", phi_a, allow_zero=True)
    b2 = eddy_quadratic_coefficient(ship, sections)
    return 8.0 / (3.0 * math.pi) * omega * phi_a * b2 * eddy_speed_factor(omega, speed, ship.lpp)


# ============================================================================================ lift
def lift_damping(ship: RollDampingShip, speed: float) -> float:
    """Hull lift roll damping B_L [N m s/rad] ([IHT78] via [H81]):

        B_L = (1/2) rho S_L U k_N l_0 l_R [1 - 1.4 OG/l_R + 0.7 OG^2 / (l_0 l_R)]
        S_L = L d, l_0 = 0.3 d, l_R = 0.5 d, k_N = 2 pi d / L + kappa (4.1 B / L - 0.045),
        kappa = 0 (C_M <= 0.92), 0.1 (0.92 < C_M <= 0.97), 0.3 (C_M > 0.97).

    The hull is a low-aspect-ratio wing: rolling about G at depth OG gives the attack angle (l_0 - OG) phi'/U at
    depth l_0 and the lift acts at depth l_R, so the moment about G scales as (l_0 - OG)(l_R - OG); Ikeda's
    fitted bracket has that structure with OG positive **downward** (docs). Independent of omega and phi_a,
    proportional to U.
    """
    speed = _check_positive("speed", speed, allow_zero=True)
    d, L, og = ship.draft, ship.lpp, ship.og
    if ship.cm <= 0.92:
        kappa = 0.0
    elif ship.cm <= 0.97:
        kappa = 0.1
    else:
        kappa = 0.3
    k_n = 2.0 * math.pi * d / L + kappa * (4.1 * ship.beam / L - 0.045)
    l0, lr = 0.3 * d, 0.5 * d
    bracket = 1.0 - 1.4 * og / lr + 0.7 * og ** 2 / (l0 * lr)
    return 0.5 * ship.rho * (L * d) * speed * k_n * l0 * lr * bracket


# ============================================================================================ bilge keels
def bilge_keel_distance(half_breadth: float, draft: float, og: float, radius: float) -> float:
    """r_b [m]: distance from the roll axis to the bilge keel's root at the 45-degree point of the bilge arc,
    r_b = d sqrt((H0 - 0.293 R/d)^2 + (1 - OG/d - 0.293 R/d)^2) ([H81], [ITTC]; 0.293 = 1 - sqrt(2)/2)."""
    d = draft
    k = (1.0 - _SQRT2 / 2.0) * radius / d
    return d * math.hypot(half_breadth / d - k, 1.0 - og / d - k)


def bilge_keel_pressure_integrals(h0: float, m1: float, m2: float, s0_over_d: float) -> tuple[float, float]:
    """Girthwise pressure-moment integrals (A0, B0) of [IKHT77] for the idealised section (vertical side, flat
    bottom, quarter-circle bilge of radius R = m1 d, roll axis at OG = m2 d, keel at 45 deg on the bilge),
    nondimensional by d^2, such that int C_p l dG = d^2 (-A0 C_p- + B0 C_p+) over both faces of the keel.

    Re-derived here (docs, section 5.3) from Ikeda's pressure model: C_p- constant over a girth length S0 on
    each side of the keel; C_p+ rising linearly with girth from 0 at the waterline and at the centre line to its
    value at the keel; levers are the signed moment arms of the normal pressure force about the roll axis. With
    m3 = 1 - m1 - m2, m4 = H0 - m1 the derivation gives

        A0 = (m3 + m4) m8 - m7^2,   m7 = S0/d - pi m1/4 (0 if S0 < pi R/4),
                                    m8 = m7 + (sqrt 2 - 1) m1   or   sqrt 2 m1 (1 - cos(S0/R)),
        B0 = m4^3 / (3 (H0 - q m1)) + (1 - m1)^2 (2 m3 - m2) / (6 (1 - q m1)) + m1 (m3 m5 + m4 m6),   q = 1 - pi/4,

    with m5, m6 the bilge-arc integrals (exact forms in the code). They reproduce the printed coefficients of
    [ITTC] / [H81] (0.414, 0.0651, 0.382, 0.0106, 0.215; tests); the first term of B0 is printed m2^2/(...) in the
    transcriptions available, which is dimensionally inconsistent with the other terms - the derivation gives the
    flat-bottom integral m4^3/(...). m7 is limited to min(1 - m1, m4) (the flat side and bottom lengths).
    """
    q = _Q
    m3 = 1.0 - m1 - m2
    m4 = h0 - m1
    # --- A0: constant C_p- over S0 each side of the keel
    if m1 > 0 and s0_over_d <= 0.25 * math.pi * m1:
        m7 = 0.0
        m8 = _SQRT2 * m1 * (1.0 - math.cos(s0_over_d / m1))
    else:
        m7 = min(s0_over_d - 0.25 * math.pi * m1, 1.0 - m1, m4)
        m8 = m7 + (_SQRT2 - 1.0) * m1
    a0 = (m3 + m4) * m8 - m7 ** 2
    # --- B0: linear C_p+ from the waterline (side) and from the centre line (bottom) to the keel
    c45 = s45 = _SQRT2 / 2.0
    u = math.pi / 4.0
    i_cos = s45                           # int_0^{pi/4} cos
    i_sin = 1.0 - c45                     # int_0^{pi/4} sin
    i_tcos = u * s45 + c45 - 1.0          # int_0^{pi/4} t cos t
    i_tsin = -u * c45 + s45               # int_0^{pi/4} t sin t
    side_girth = 1.0 - q * m1             # waterline -> keel
    bottom_girth = h0 - q * m1            # centre line -> keel
    term_bottom = m4 ** 3 / (3.0 * bottom_girth)
    term_side = (1.0 - m1) ** 2 * (2.0 * m3 - m2) / (6.0 * side_girth)
    # bilge arc, upper half (side -> keel): pressure ((1 - m1) + m1 t)/side_girth, lever m3 cos t - m4 sin t
    upper = ((1.0 - m1) * (m3 * i_cos - m4 * i_sin) + m1 * (m3 * i_tcos - m4 * i_tsin)) / side_girth
    # lower half (bottom -> keel), u = pi/2 - theta: pressure (m4 + m1 u)/bottom_girth, lever m4 cos u - m3 sin u
    lower = (m4 * (m4 * i_cos - m3 * i_sin) + m1 * (m4 * i_tcos - m3 * i_tsin)) / bottom_girth
    b0 = term_bottom + term_side + m1 * (upper + lower)
    return a0, b0


def _bk_overlap(sec: RollSection, bk: BilgeKeel) -> float:
    lo = max(sec.x - 0.5 * sec.dx, bk.x_start)
    hi = min(sec.x + 0.5 * sec.dx, bk.x_end)
    return max(0.0, hi - lo)


@dataclass(frozen=True)
class BilgeKeelDamping:
    """Bilge-keel damping [N m s/rad]: normal-force and hull-surface-pressure components (both keels)."""

    normal: float
    hull_pressure: float

    @property
    def total(self) -> float:
        return self.normal + self.hull_pressure


def bilge_keel_damping(ship: RollDampingShip, sections: Sequence[RollSection], omega: float, phi_a: float,
                       speed: float = 0.0) -> BilgeKeelDamping:
    """Bilge-keel roll damping of the pair(s) of keels in ``ship.bilge_keels`` ([IKHT77], [H81], [ITTC]).

    Per unit length of keel, for a section with r_b (:func:`bilge_keel_distance`), f = 1 + 0.3 exp(-160 (1 - sigma))
    (flow speed-up at the bilge), both keels:

      normal force:   B_N' = (8 / 3 pi) rho r_b^3 omega phi_a b_BK f^2 C_D,
                      C_D = 22.5 b_BK / (pi r_b phi_a f) + 2.4         (Keulegan-Carpenter dependence)
      hull pressure:  B_S' = (4 / 3 pi) rho r_b^2 omega phi_a f^2 d^2 (-A0 C_p- + B0 C_p+),
                      C_p+ = 1.2, C_p- = -22.5 b_BK / (pi r_b phi_a f) - 1.2,
                      S0 = 0.3 pi f r_b phi_a + 1.95 b_BK            (:func:`bilge_keel_pressure_integrals`).

    Both follow from moments (1/2) rho C (f r_b phi')^2 x lever on each keel / hull face, linearised with 8/(3 pi):
    the normal force has f^2 (some transcriptions print f). Integrated over the strips, each weighted by its
    overlap with the keel's [x_start, x_end]. Because C_D and C_p- grow as 1/phi_a, B_BK -> a finite value as
    phi_a -> 0 and is affine-plus-small-terms in phi_a, not proportional to it. Speed: the keel components are
    taken as independent of forward speed, as in Ikeda's original method; the keel-lift and keel-wave terms of later
    work ([ITTC]) are not included.
    """
    omega = _check_positive("omega", omega)
    phi_a = _check_positive("phi_a", phi_a)
    _check_positive("speed", speed, allow_zero=True)
    rho, og = ship.rho, ship.og
    bn = bs = 0.0
    for bk in ship.bilge_keels:
        bbk = bk.breadth
        for sec in sections:
            w = _bk_overlap(sec, bk)
            if w <= 0:
                continue
            d = sec.draft
            r = sec.radius
            h0 = sec.half_breadth / d
            rb = bilge_keel_distance(sec.half_breadth, d, og, r)
            f = 1.0 + 0.3 * math.exp(-160.0 * (1.0 - sec.sigma))
            kc = 22.5 * bbk / (math.pi * rb * phi_a * f)
            cd = kc + 2.4
            bn += 8.0 / (3.0 * math.pi) * rho * rb ** 3 * omega * phi_a * bbk * f ** 2 * cd * w
            s0 = 0.3 * math.pi * f * rb * phi_a + 1.95 * bbk
            a0, b0 = bilge_keel_pressure_integrals(h0, r / d, og / d, s0 / d)
            cp_minus = -kc - 1.2
            cp_plus = 1.2
            integral = d ** 2 * (-a0 * cp_minus + b0 * cp_plus)
            bs += 4.0 / (3.0 * math.pi) * rho * rb ** 2 * omega * phi_a * f ** 2 * integral * w
    return BilgeKeelDamping(normal=bn, hull_pressure=max(bs, 0.0))


# ============================================================================================ assembly
def equivalent_linear_coefficient(b1: float, b2: float, omega: float, phi_a: float, b3: float = 0.0) -> float:
    """Equivalent linear damping of M = B1 phi' + B2 |phi'| phi' + B3 phi'^3 at phi = phi_a sin(omega t):
    B_eq = B1 + (8 / 3 pi) omega phi_a B2 + (3/4) omega^2 phi_a^2 B3 (equal energy per cycle; [ITTC] section 3.2,
    [H81]). Derivation: int_0^T M phi' dt = pi omega phi_a^2 B_eq with int |cos|^3 = 8/3 and int cos^4 = 3 pi/4
    over a period of omega t."""
    return b1 + 8.0 / (3.0 * math.pi) * omega * phi_a * b2 + 0.75 * omega ** 2 * phi_a ** 2 * b3


@dataclass(frozen=True)
class RollDamping:
    """Equivalent linear roll damping components [N m s/rad] at one (omega, phi_a, U), their total and
    B44_hat = B44 / (rho V B^2) sqrt(B / 2g)."""

    omega: float
    phi_a: float
    speed: float
    friction: float
    eddy: float
    lift: float
    bilge_keel_normal: float
    bilge_keel_pressure: float
    wave: float
    scale: float = field(repr=False)

    @property
    def bilge_keel(self) -> float:
        return self.bilge_keel_normal + self.bilge_keel_pressure

    @property
    def viscous(self) -> float:
        """All components except the wave (radiation) damping."""
        return self.friction + self.eddy + self.lift + self.bilge_keel

    @property
    def total(self) -> float:
        return self.viscous + self.wave

    @property
    def total_hat(self) -> float:
        return self.total / self.scale

    def hat(self, name: str) -> float:
        """B_hat of one component: 'friction', 'eddy', 'lift', 'bilge_keel', 'wave', 'viscous', 'total', ..."""
        return getattr(self, name) / self.scale

    def as_dict(self, nondimensional: bool = False) -> dict:
        keys = ("friction", "eddy", "lift", "bilge_keel_normal", "bilge_keel_pressure", "wave", "viscous", "total")
        s = self.scale if nondimensional else 1.0
        return {k: getattr(self, k) / s for k in keys}


def equivalent_linear_damping(ship: RollDampingShip, sections: Sequence[RollSection], omega: float,
                              phi_a: float, speed: float = 0.0, b44_wave: float = 0.0,
                              turbulent_friction: bool = True) -> RollDamping:
    """All components at roll frequency omega [rad/s] (the encounter frequency at speed), amplitude phi_a [rad] and
    speed U [m/s]; b44_wave: the wave-radiation roll damping [N m s/rad] from the 2D solver (about the same roll
    axis, at the same omega and U), added as given. Ikeda's total: B44 = B_F + B_E + B_L + B_BK + B_W ([H81])."""
    omega = _check_positive("omega", omega)
    phi_a = _check_positive("phi_a", phi_a)
    speed = _check_positive("speed", speed, allow_zero=True)
    bw = float(b44_wave)
    if not math.isfinite(bw) or bw < 0:
        raise ValueError(f"roll damping: b44_wave must be a non-negative finite number, got {b44_wave!r}")
    secs = list(sections)
    if not secs:
        raise ValueError("roll damping: at least one section is needed")
    bk = bilge_keel_damping(ship, secs, omega, phi_a, speed) if ship.bilge_keels else BilgeKeelDamping(0.0, 0.0)
    return RollDamping(omega=omega, phi_a=phi_a, speed=speed,
                       friction=friction_damping(ship, omega, phi_a, speed, turbulent=turbulent_friction),
                       eddy=eddy_damping(ship, secs, omega, phi_a, speed),
                       lift=lift_damping(ship, speed),
                       bilge_keel_normal=bk.normal, bilge_keel_pressure=bk.hull_pressure,
                       wave=bw, scale=ship.nondimensional_scale)


def nondimensional_damping(b44: float, ship: RollDampingShip) -> float:
    """B44_hat = B44 / (rho V B^2) * sqrt(B / 2g) ([H81], [ITTC])."""
    return float(b44) / ship.nondimensional_scale


def dimensional_damping(b44_hat: float, ship: RollDampingShip) -> float:
    """Inverse of :func:`nondimensional_damping`."""
    return float(b44_hat) * ship.nondimensional_scale


def fraction_of_critical(zeta: float, c44: float, i44_total: float) -> float:
    """Linear roll damping as a fraction zeta of critical: B44 = 2 zeta sqrt(C44 (Ixx + A44)) [N m s/rad].

    c44: roll restoring [N m/rad] (rho g V GM); i44_total: Ixx + A44 [kg m^2] at the roll natural frequency.
    """
    zeta = _check_positive("zeta", zeta, allow_zero=True)
    c44 = _check_positive("c44", c44)
    i44 = _check_positive("i44_total", i44_total)
    return 2.0 * zeta * math.sqrt(c44 * i44)


# ============================================================================================ amplitude iteration
@dataclass(frozen=True)
class AmplitudeSolution:
    phi_a: float          # converged roll amplitude [rad]
    b44: float            # equivalent linear damping at phi_a [N m s/rad]
    iterations: int
    converged: bool


def solve_roll_amplitude(roll_amplitude: Callable[[float], float], damping: Callable[[float], float],
                         phi_a0: float = math.radians(5.0), relaxation: float = 0.5, tol: float = 1e-6,
                         max_iter: int = 200) -> AmplitudeSolution:
    """Self-consistent roll amplitude for amplitude-dependent (equivalent linear) damping, by relaxed fixed-point
    iteration phi <- (1 - w) phi + w roll_amplitude(damping(phi)).

    roll_amplitude(b44) -> phi_a [rad]: the linear response for the given total B44, i.e. the wave amplitude (or
    k zeta_a for a steepness) times the roll RAO computed with that damping (e.g. by the strip-theory code);
    damping(phi_a) -> B44 [N m s/rad], e.g. ``lambda p: equivalent_linear_damping(ship, secs, w, p, U, bw).total``.
    Converged when |phi_new - phi| <= tol * max(phi, 1e-12). Since B44 grows with phi_a, the map is a contraction
    near resonance for moderate relaxation; w = 0.5 is a safe default.
    """
    if not (0 < relaxation <= 1):
        raise ValueError(f"roll damping: relaxation must be in (0, 1], got {relaxation!r}")
    phi = _check_positive("phi_a0", phi_a0)
    for it in range(1, max_iter + 1):
        b = damping(phi)
        new = (1.0 - relaxation) * phi + relaxation * float(roll_amplitude(b))
        if not math.isfinite(new) or new <= 0:
            raise ValueError(f"roll damping: the amplitude iteration produced phi_a = {new!r}")
        if abs(new - phi) <= tol * max(phi, 1e-12):
            return AmplitudeSolution(phi_a=new, b44=damping(new), iterations=it, converged=True)
        phi = new
    return AmplitudeSolution(phi_a=phi, b44=damping(phi), iterations=max_iter, converged=False)
