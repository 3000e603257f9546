"""The 2D free-surface Green function of a pulsating source in deep water (paper eqs. 19-22).

Conventions: field point P = (y, z), source point Q = (eta, zeta), z downward (fluid z > 0), time factor
exp(i omega t), K = omega^2 / g. With X = y - eta, Y = z + zeta and Z = K (Y + i |X|) (paper eq. 21),

    G(P; Q) = 1/(2 pi) [ ln(r / r1) - 2 F_C(X, Y) ],                               (eq. 19)
    F_C     = Re[ e^{-Z} E1(-Z) ] - i pi e^{-Z}                                      (eq. 20)
            = Re S(Z) - i pi e^{-KY} cos(KX),

    S(Z)    = e^{-Z} [ E1(-Z) - i pi ]   (Im Z >= 0, principal E1 taken from below its cut),

so that G = ln(r/r1)/(2 pi) - Re S(Z)/pi + i e^{-KY} cos KX. Re S(Z) is the principal-value integral
PV int_0^inf e^{-kY} cos(kX)/(k - K) dk; G satisfies K G + dG/dzeta = 0 on zeta = 0 (eq. 22) and radiates
outgoing waves, G -> i e^{-KY} e^{-iK|X|} for |X| -> inf. The derivation is in docs/theory/section_solver.md.

S continued analytically across the positive real Z axis is S(Z) = e^{-Z}[E1(-Z) - i pi sgn(Im Z)]; with it the
whole wave term is the real part of analytic functions of the complex source coordinate q = zeta + i eta, which
lets the panel integrals be done exactly from values at the panel ends (``panel_influence``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

try:  # fast vectorised scaled E1 (hydro/special.py); scipy as the reference fallback
    from hydro.section.special import exp1_scaled as _exp1_scaled
except ImportError:  # pragma: no cover - only while special.py is absent
    from scipy.special import exp1 as _scipy_exp1

    def _exp1_scaled(u):
        u = np.asarray(u, dtype=complex)
        return np.exp(u) * _scipy_exp1(u)

__all__ = [
    "wave_function_S",
    "green_function",
    "green_gradient",
    "panel_influence",
    "rankine_influence",
    "wave_influence",
    "NodeValues",
    "node_values",
    "node_offsets",
    "node_values_from_offsets",
    "wave_influence_from_nodes",
    "drift_influence_from_nodes",
    "green_wave_at_nodes",
    "green_dK",
    "green_star",
    "fc_k_derivatives",
    "green_star_appendix_A",
]

_TWO_PI = 2.0 * np.pi


def wave_function_S(Z: np.ndarray) -> np.ndarray:
    """S(Z) = e^{-Z}[E1(-Z) - i pi sgn(Im Z)] for Re Z >= 0 (analytic across the positive real axis).

    On Im Z = 0, S = -e^{-Z} Ei(Z) (real). S'(Z) = -S(Z) - 1/Z.
    """
    u = -np.asarray(Z, dtype=complex)
    return _wave_function_S(u, np.exp(u))


def _wave_function_S(u: np.ndarray, eu: np.ndarray) -> np.ndarray:
    """``wave_function_S`` from u = -Z and e^u = e^{-Z}."""
    upper = u.imag >= 0.0
    # evaluate E = e^u E1(u) on the upper side when Im u == 0 (signed zero +0)
    on_axis = u.imag == 0.0
    u_eval = np.where(on_axis, u.real + 0.0j, u) if on_axis.any() else u
    E = _exp1_scaled(u_eval)
    return E + np.where(upper, 1j * np.pi, -1j * np.pi) * eu


def _rankine_log_ratio(y, z, eta, zeta):
    r2 = (y - eta) ** 2 + (z - zeta) ** 2
    r12 = (y - eta) ** 2 + (z + zeta) ** 2
    return 0.5 * np.log(r2 / r12), r2, r12


def green_function(y, z, eta, zeta, K):
    """G(P; Q) at points (broadcast arrays), eq. 19. K = omega^2/g > 0."""
    y, z, eta, zeta = np.broadcast_arrays(*(np.asarray(a, float) for a in (y, z, eta, zeta)))
    logratio, _, _ = _rankine_log_ratio(y, z, eta, zeta)
    Z = K * ((z + zeta) + 1j * np.abs(y - eta))
    S = wave_function_S(Z)
    return logratio / _TWO_PI - S.real / np.pi + 1j * np.exp(-Z).real


def green_gradient(y, z, eta, zeta, K, wrt: str = "source"):
    """Gradient of G: (dG/deta, dG/dzeta) for wrt='source', (dG/dy, dG/dz) for wrt='field'."""
    y, z, eta, zeta = np.broadcast_arrays(*(np.asarray(a, float) for a in (y, z, eta, zeta)))
    X = y - eta
    sg = np.sign(X)
    Z = K * ((z + zeta) + 1j * np.abs(X))
    S = wave_function_S(Z)
    dS = -S - 1.0 / Z
    emZ = np.exp(-Z)
    r2 = X**2 + (z - zeta) ** 2
    r12 = X**2 + (z + zeta) ** 2
    if wrt == "source":
        d_eta_rank = (-X / r2 + X / r12) / _TWO_PI
        d_zeta_rank = (-(z - zeta) / r2 - (z + zeta) / r12) / _TWO_PI
        dZ_deta = -1j * K * sg
        dZ_dzeta = K
        g_eta = d_eta_rank - (dS * dZ_deta).real / np.pi + 1j * (-emZ * dZ_deta).real
        g_zeta = d_zeta_rank - (dS * dZ_dzeta).real / np.pi + 1j * (-emZ * dZ_dzeta).real
        return g_eta, g_zeta
    if wrt == "field":
        d_y_rank = (X / r2 - X / r12) / _TWO_PI
        d_z_rank = ((z - zeta) / r2 - (z + zeta) / r12) / _TWO_PI
        dZ_dy = 1j * K * sg
        dZ_dz = K
        g_y = d_y_rank - (dS * dZ_dy).real / np.pi + 1j * (-emZ * dZ_dy).real
        g_z = d_z_rank - (dS * dZ_dz).real / np.pi + 1j * (-emZ * dZ_dz).real
        return g_y, g_z
    raise ValueError(f"wrt must be 'source' or 'field', got {wrt!r}")


def green_dK(y, z, eta, zeta, K):
    """dG/dK at points (eq. 30 up to the factor -1/pi): G_K = -(1/pi) dF_C/dK... evaluated from S."""
    y, z, eta, zeta = np.broadcast_arrays(*(np.asarray(a, float) for a in (y, z, eta, zeta)))
    Z = K * ((z + zeta) + 1j * np.abs(y - eta))
    S = wave_function_S(Z)
    k1 = (Z * S + 1.0) / np.pi
    k2 = -Z * np.exp(-Z)
    return (k1.real + 1j * k2.real) / K


def fc_k_derivatives(y, z, eta, zeta, K) -> dict:
    """The K-, eta- and zeta-derivatives of F_C of the paper's Appendix A (eqs. 30-34), corrected.

    With A = Re[e^{-Z}E1(-Z)] - i pi e^{-Z} (= F_C) and B = Im[e^{-Z}E1(-Z)] - pi e^{-Z} (single complex unit):
        dF/dK           = -(z+zeta) A + |y-eta| B - 1/K                                          (eq. 30)
        d2F/deta dK     = K (y-eta) A - sgn(y-eta) {1 - K(z+zeta)} B                             (eq. 31)
        d2F/dzeta dK    = -{1 - K(z+zeta)} A - K |y-eta| B + 1                                   (eq. 32)
        d3F/deta2 dK    = -K {2 - K(z+zeta)} A - K^2 |y-eta| B - K Re[1/Z] + K                   (eq. 33)
        d3F/deta dzeta dK = -K^2 (y-eta) A + sgn(y-eta) K Im[1/Z] + sgn(y-eta) K {2 - K(z+zeta)} B (eq. 34)
    The transcription prints (z - zeta) in eq. 32 and -K{2 + K(z - zeta)} in eq. 33; finite differences of F_C
    (tests/test_drift_section.py::test_appendix_A_derivatives) show that both must read (z + zeta), and eq. 33
    {2 - K(z + zeta)}. Eqs. 30, 31 and 34 are right as printed.
    """
    y, z, eta, zeta = np.broadcast_arrays(*(np.asarray(a, float) for a in (y, z, eta, zeta)))
    X = y - eta
    Y = z + zeta
    Z = K * (Y + 1j * np.abs(X))
    u = -Z
    u = u.real + 1j * np.where(u.imag == 0.0, -0.0, u.imag)  # E1(-Z) from below its cut (eq. 20)
    f = _exp1_scaled(u)  # e^{-Z} E1(-Z)
    emZ = np.exp(-Z)
    A = f.real - 1j * np.pi * emZ
    B = f.imag - np.pi * emZ
    sg = np.sign(X)
    invZ = 1.0 / Z
    return {
        "F": A,
        "dK": -Y * A + np.abs(X) * B - 1.0 / K,
        "deta_dK": K * X * A - sg * (1 - K * Y) * B,
        "dzeta_dK": -(1 - K * Y) * A - K * np.abs(X) * B + 1.0,
        "deta2_dK": -K * (2 - K * Y) * A - K**2 * np.abs(X) * B - K * invZ.real + K,
        "deta_dzeta_dK": -(K**2) * X * A + sg * K * invZ.imag + sg * K * (2 - K * Y) * B,
    }


def green_star_appendix_A(y, z, eta, zeta, K, nu0, n_eta=None, n_zeta=None):
    """G* from eq. 27 and dG*/dN_Q from eq. 29 with the corrected eqs. 30-34 (an independent route to G*)."""
    d = fc_k_derivatives(y, z, eta, zeta, K)
    gs = -2j / np.pi * d["deta_dK"] + 2 * nu0 / np.pi * d["dK"]
    if n_eta is None:
        return gs
    dgs = (-2j / np.pi * (n_eta * d["deta2_dK"] + n_zeta * d["deta_dzeta_dK"])
           + 2 * nu0 / np.pi * (n_eta * d["deta_dK"] + n_zeta * d["dzeta_dK"]))
    return gs, dgs


def green_star(y, z, eta, zeta, K, nu0):
    """G*(P; Q) = 2 (i d/deta - nu0) dG/dK (eq. 24) at points, from the analytic form (for tests and checks)."""
    y, z, eta, zeta = np.broadcast_arrays(*(np.asarray(a, float) for a in (y, z, eta, zeta)))
    X = y - eta
    Z = K * ((z + zeta) + 1j * np.abs(X))
    S = wave_function_S(Z)
    emZ = np.exp(-Z)
    k1p = (S - Z * S - 1.0) / np.pi
    k2p = (Z - 1.0) * emZ
    # d/deta of a function of Z = K(Y + j|X|): dZ/deta = -j K sgn(X)
    sg = -np.sign(X)
    g0 = -2.0 * (1j * sg * k2p).real + 2j * (1j * sg * k1p).real
    return g0 - 2.0 * nu0 * green_dK(y, z, eta, zeta, K)


def _rankine_panel_integrals(py, pz, panels):
    """Integrals over each panel of ln r and d(ln r)/dn_Q (n_Q out of the body), field points (py, pz).

    Returns arrays (n_field, n_panels). In panel-local coordinates (s along the panel, h normal offset of the
    panel from P): int ln r ds = [s ln sqrt(s^2+h^2) - s] + h * dtheta, int d ln r/dn ds = dtheta, where dtheta
    is the angle the panel subtends at P (zero for P on the panel: principal value).
    """
    L = panels.length
    ty = (panels.yb - panels.ya) / L
    tz = (panels.zb - panels.za) / L
    ny, nz = tz, -ty
    dya = panels.ya[None, :] - py[:, None]
    dza = panels.za[None, :] - pz[:, None]
    s1 = dya * ty + dza * tz
    s2 = s1 + L[None, :]
    h = dya * ny + dza * nz
    dtheta = np.arctan2(h * (s2 - s1), h * h + s1 * s2)

    def prim(s):
        r2 = s * s + h * h
        with np.errstate(divide="ignore", invalid="ignore"):
            v = np.where(r2 > 0, 0.5 * s * np.log(np.where(r2 > 0, r2, 1.0)), 0.0)
        return v - s

    ilog = prim(s2) - prim(s1) + h * dtheta
    return ilog, dtheta


def rankine_influence(py, pz, panels, on_panel=None):
    """Frequency-independent part of the influence coefficients: integrals of ln(r/r1)/(2 pi) and its normal
    derivative over each panel, (n_field, n_panels) real arrays (see ``panel_influence``)."""
    py = np.asarray(py, float)
    pz = np.asarray(pz, float)
    ilog, dth = _rankine_panel_integrals(py, pz, panels)
    ilog1, dth1 = _rankine_panel_integrals(py, -pz, panels)  # image P' = (y, -z)
    if on_panel is not None:
        on_panel = np.asarray(on_panel)
        rows = np.flatnonzero(on_panel >= 0)
        dth[rows, on_panel[rows]] = 0.0
    return (ilog - ilog1) / _TWO_PI, (dth - dth1) / _TWO_PI


@dataclass(frozen=True)
class NodeValues:
    """Wave-term quantities at every (field point, panel node) pair; the only place where E1 is evaluated.

    Z = K[(z + zeta) + j(eta - y)] (the analytic representation, j = numpy's imaginary unit in the spatial sense),
    S = S(Z), logZ = ln Z, emZ = e^{-Z}; all (n_field, n_nodes) complex, or (n_freq, n_field, n_nodes) for a stack
    of frequencies (then K is an (n_freq, 1, 1) array). The functions of this module that take NodeValues work on
    either form: they act on the last two axes.
    """

    K: float | np.ndarray
    Z: np.ndarray
    S: np.ndarray
    logZ: np.ndarray
    emZ: np.ndarray

    def mirrored(self) -> "NodeValues":
        """Values for the mirror-image field points (y -> -y) of a mirror-symmetric panel set.

        Mirroring P and the node order together conjugates Z (S(conj Z) = conj S(Z)): no new E1 evaluations.
        """
        c = lambda a: np.conj(a[..., ::-1])
        return NodeValues(self.K, c(self.Z), c(self.S), c(self.logZ), c(self.emZ))

    def stack(self, other: "NodeValues") -> "NodeValues":
        """Field rows of self followed by those of other."""
        return NodeValues(self.K, *(np.concatenate([getattr(self, f), getattr(other, f)], axis=-2)
                                    for f in ("Z", "S", "logZ", "emZ")))


def node_offsets(py, pz, panels) -> np.ndarray:
    """Z / K = (z + zeta) + j(eta - y) for every (field point, node) pair, (n_field, n_nodes) complex: the
    frequency-independent factor of the node values."""
    py = np.asarray(py, float)
    pz = np.asarray(pz, float)
    return (pz[:, None] + panels.z[None, :]) + 1j * (panels.y[None, :] - py[:, None])


def node_values_from_offsets(offsets: np.ndarray, K) -> NodeValues:
    """``node_values`` from ``node_offsets``, K a number or an (n_freq, 1, 1) array of wave numbers (a stack of
    frequencies: (n_freq, n_field, n_nodes) arrays, one E1 evaluation for all). The same quantities, e^{-Z}
    evaluated once (``node_values`` evaluates it a second time inside S). ln Z is the same complex logarithm as
    there: at small K the wave part of G is (S + ln Z)/pi differenced along the panel and divided by K, so a
    one-ulp change of ln Z moves G by ~1e-12 relative at the lowest grid frequencies."""
    Zn = K * offsets
    u = -Zn
    emZ = np.exp(u)
    with np.errstate(divide="ignore", invalid="ignore"):
        logZ = np.log(Zn)
    S = _wave_function_S(u, emZ)
    return NodeValues(K if isinstance(K, np.ndarray) else float(K), Zn, S, logZ, emZ)


def node_values(py, pz, panels, K) -> NodeValues:
    py = np.asarray(py, float)
    pz = np.asarray(pz, float)
    Zn = K * ((pz[:, None] + panels.z[None, :]) + 1j * (panels.y[None, :] - py[:, None]))
    S = wave_function_S(Zn)
    with np.errstate(divide="ignore", invalid="ignore"):
        logZ = np.log(Zn)
    return NodeValues(float(K), Zn, S, logZ, np.exp(-Zn))


def _e_minus_itheta(panels):
    """e^{-j theta} of every panel, e^{j theta} = (d zeta + j d eta)/ds."""
    return ((panels.zb - panels.za) - 1j * (panels.yb - panels.ya)) / panels.length


def wave_influence_from_nodes(nv: NodeValues, panels):
    """Wave part of the influence coefficients from node values (see ``wave_influence``)."""
    K = nv.K
    e_mith = _e_minus_itheta(panels)[None, :]
    H1 = (nv.S + nv.logZ) / np.pi
    dH1 = H1[..., 1:] - H1[..., :-1]
    dH2 = -(nv.emZ[..., 1:] - nv.emZ[..., :-1])
    G_wave = ((e_mith * dH1).real + 1j * (e_mith * dH2).real) / K
    dS = nv.S[..., 1:] - nv.S[..., :-1]
    dE = nv.emZ[..., 1:] - nv.emZ[..., :-1]
    D_wave = dS.imag / np.pi - 1j * dE.imag
    return G_wave, D_wave


def wave_influence(py, pz, panels, K):
    """Frequency-dependent (wave) part of the influence coefficients, (n_field, n_panels) complex arrays.

    Uses Z = K[(z + zeta) + j(eta - y)] on the whole panel (analytic in q = zeta + j eta, dZ/dq = K, valid
    while Re Z > 0 where Im Z changes sign) and
        int Re h ds         = Re[e^{-j theta} (H(Z_b) - H(Z_a))] / K,     H' = h,
        int d(Re h)/dn ds   = Re[j (h(Z_b) - h(Z_a))],
    e^{j theta} = (dzeta + j deta)/ds being the panel direction in the q plane; for the normal n = (t_zeta, -t_eta)
    the factor (n_zeta + j n_eta) e^{-j theta} equals j. Here h1 = -S/pi (H1 = (S + ln Z)/pi) and h2 = e^{-Z}
    (H2 = -e^{-Z}) give the real and imaginary parts of G.
    """
    return wave_influence_from_nodes(node_values(py, pz, panels, K), panels)


def drift_influence_from_nodes(nv: NodeValues, panels):
    """Panel integrals of G* = 2(i d/deta - nu0) dG/dK (paper eq. 24) and of dG*/dn_Q, split as G* = G*_0 + nu0 G*_1.

    Returns (Gs0, Ds0, Gs1, Ds1), each (n_field, n_panels) complex (time-harmonic i in the complex part).

    With the analytic representation, dG/dK = (1/K)[Re_j k1(Z) + i Re_j k2(Z)], k1 = Z h1' = (Z S + 1)/pi,
    k2 = Z h2' = -Z e^{-Z}; d/deta of a function of Z(q) is j K d/dZ, so
        G*_0 = 2i d(G_K)/deta = -2 Re_j[j k2'] + 2i Re_j[j k1'],   k1' = (S - Z S - 1)/pi, k2' = (Z - 1) e^{-Z},
        G*_1 = -2 G_K.
    Panel integrals with the antiderivatives K1 = -((Z + 1) S + ln Z)/pi (K1' = k1) and K2 = (Z + 1) e^{-Z}:
        int G*_0 ds = [-2 Re_j(e^{-j theta} j dk2) + 2i Re_j(e^{-j theta} j dk1)] / K
        int G*_1 ds = -2 [Re_j(e^{-j theta} dK1) + i Re_j(e^{-j theta} dK2)] / K^2
        int dG*_0/dn ds = 2 Re_j(dk2') - 2i Re_j(dk1')
        int dG*_1/dn ds = 2 [Im_j(dk1) + i Im_j(dk2)] / K
    (d = value at node b minus value at node a). Derivation: docs/theory/drift_section.md.
    """
    K = nv.K
    Z, S, logZ, emZ = nv.Z, nv.S, nv.logZ, nv.emZ
    k1 = (Z * S + 1.0) / np.pi
    k2 = -Z * emZ
    k1p = (S - Z * S - 1.0) / np.pi
    k2p = (Z - 1.0) * emZ
    K1 = -((Z + 1.0) * S + logZ) / np.pi
    K2 = (Z + 1.0) * emZ
    d = lambda a: a[..., 1:] - a[..., :-1]
    e = _e_minus_itheta(panels)[None, :]
    dk1, dk2, dk1p, dk2p, dK1, dK2 = d(k1), d(k2), d(k1p), d(k2p), d(K1), d(K2)
    Gs0 = (-2.0 * (e * 1j * dk2).real + 2j * (e * 1j * dk1).real) / K
    Gs1 = -2.0 * ((e * dK1).real + 1j * (e * dK2).real) / K**2
    Ds0 = 2.0 * dk2p.real - 2j * dk1p.real
    Ds1 = 2.0 * (dk1.imag + 1j * dk2.imag) / K
    return Gs0, Ds0, Gs1, Ds1


def green_wave_at_nodes(nv: NodeValues, nodes) -> np.ndarray:
    """G(P; Q) for Q at the given node indices on the free surface (zeta = 0, where ln(r/r1) = 0)."""
    S = nv.S[..., nodes]
    return -S.real / np.pi + 1j * nv.emZ[..., nodes].real


def panel_influence(py, pz, panels, K, on_panel=None):
    """Influence coefficients of constant-strength panels at field points.

    Returns (Gmat, Dmat), complex (n_field, n_panels):
        Gmat[i, j] = int_{panel j} G(P_i; Q) ds_Q,     Dmat[i, j] = int_{panel j} dG(P_i; Q)/dn_Q ds_Q,
    with n_Q the panel normal out of the body (into the fluid). ``on_panel[i]`` = index of the panel containing
    P_i (or -1): its Rankine normal-derivative integral is set to its principal value 0.
    K = inf gives the infinite-frequency limit G = ln(r/r1)/(2 pi) (phi = 0 on z = 0).

    The Rankine part ln(r/r1) is integrated analytically (``rankine_influence``), the wave part exactly from
    complex antiderivatives (``wave_influence``).
    """
    G_rank, D_rank = rankine_influence(py, pz, panels, on_panel)
    if np.isinf(K):  # infinite frequency: phi = 0 on the free surface, G = ln(r/r1)/(2 pi)
        return G_rank.astype(complex), D_rank.astype(complex)
    G_wave, D_wave = wave_influence(py, pz, panels, K)
    return G_rank + G_wave, D_rank + D_wave
