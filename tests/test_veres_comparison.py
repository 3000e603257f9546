"""Code-to-code comparison with a published strip-theory computation of the S-175: the VERES 4.02.3 (ShipX,
SINTEF/MARINTEK) data set distributed with the MIT-licensed Marine Systems Simulator (T. I. Fossen,
github.com/cybergalactic/MSS, HYDRO/vessels_shipx/s175/s175.re1 and s175.hyd, commit 1bef136). Values are the
magnitudes of the tabulated complex transfer functions, transcribed in docs/references/s175_published.md.
Loading of that run: KG 9.55 m (GM_T 0.996 m), kxx 8.331 m, kyy = kzz = 42.0 m, 24 609.6 t; motions at the CG,
heading 0 = head seas. This is a check against another strip theory, not against experiments."""

import dataclasses

import numpy as np
import pytest

from hydro.ship import load_ship
from hydro.strip.seakeeping import Seakeeping

# omega [rad/s], lambda/L, then (heave/za, pitch/(k za)) at Fn 0, 0.186, 0.248 (head seas), VERES table A1
HEAD = np.array([
    [0.2513, 5.576, 0.973, 1.022, 0.997, 1.054, 1.007, 1.065],
    [0.3142, 3.569, 0.933, 1.005, 0.984, 1.079, 1.007, 1.103],
    [0.3491, 2.891, 0.896, 0.987, 0.972, 1.092, 1.009, 1.127],
    [0.3927, 2.284, 0.834, 0.953, 0.953, 1.107, 1.022, 1.159],
    [0.4189, 2.007, 0.786, 0.925, 0.943, 1.114, 1.043, 1.179],
    [0.4488, 1.749, 0.721, 0.886, 0.937, 1.118, 1.096, 1.198],
    [0.4833, 1.508, 0.633, 0.829, 0.953, 1.115, 1.222, 1.210],
    [0.5236, 1.285, 0.513, 0.748, 1.025, 1.086, 1.439, 1.190],
    [0.5464, 1.180, 0.439, 0.694, 1.082, 1.046, 1.468, 1.138],
    [0.5712, 1.080, 0.354, 0.630, 1.096, 0.967, 1.228, 0.984],
    [0.5984, 0.984, 0.261, 0.554, 0.933, 0.817, 0.731, 0.700],
    [0.6283, 0.892, 0.169, 0.463, 0.540, 0.580, 0.292, 0.413],
    [0.6614, 0.805, 0.117, 0.358, 0.151, 0.326, 0.040, 0.206],
    [0.6981, 0.723, 0.170, 0.239, 0.066, 0.137, 0.075, 0.079],
    [0.7392, 0.645, 0.266, 0.115, 0.136, 0.029, 0.104, 0.012],
    [0.7854, 0.571, 0.345, 0.027, 0.125, 0.023, 0.089, 0.021],
    [0.8378, 0.502, 0.353, 0.086, 0.079, 0.032, 0.055, 0.024],
])
# omega, sway/za, heave/za in beam seas at Fn 0 (VERES table A2)
BEAM = np.array([
    [0.2513, 0.955, 1.002], [0.3142, 0.939, 1.005], [0.3927, 0.901, 1.014], [0.4488, 0.868, 1.026],
    [0.5236, 0.818, 1.057], [0.5984, 0.763, 1.112], [0.6614, 0.713, 1.189], [0.7392, 0.648, 1.327],
    [0.7854, 0.609, 1.401], [0.8378, 0.564, 1.379], [0.8976, 0.512, 1.143],
])


@pytest.fixture(scope="module")
def veres_ship():
    ship = load_ship("s175")
    hs = ship.hydrostatics
    return dataclasses.replace(ship, kg=9.55, gm=hs.km_t - 9.55, kxx=8.331, kyy=42.0, kzz=42.0, roll_period=None,
                               mass=24609.6e3)


# maximum absolute difference of the non-dimensional RAOs allowed: the two codes agree to 0.003-0.014 at zero speed;
# with speed they differ in the details of the speed-dependent terms, mostly at the heave-pitch resonance.
@pytest.mark.parametrize("k,fn,tol", [(0, 0.0, 0.02), (1, 0.186, 0.05), (2, 0.248, 0.08)])
def test_head_sea_heave_pitch_against_veres(veres_ship, k, fn, tol):
    sk = Seakeeping(veres_ship, fn, roll_damping="none", refine_kxx=False)
    r = sk.rao(HEAD[:, 0], 0.0).nondimensional_amplitudes()
    assert np.max(np.abs(r[:, 1] - HEAD[:, 2 + 2 * k])) < tol
    assert np.max(np.abs(r[:, 3] - HEAD[:, 3 + 2 * k])) < tol
    # the heave peak is at the same tabulated wavelength
    assert np.argmax(r[:, 1][:12]) == np.argmax(HEAD[:12, 2 + 2 * k]) or fn == 0.0


def test_beam_sea_sway_heave_against_veres(veres_ship):
    sk = Seakeeping(veres_ship, 0.0, roll_damping="critical", refine_kxx=False)
    r = sk.rao(BEAM[:, 0], np.pi / 2).nondimensional_amplitudes()
    # heave agrees to 0.01 away from its resonance and to 0.05 at it (1.426 vs 1.379 at 0.838 rad/s)
    assert np.max(np.abs(r[:, 1] - BEAM[:, 2])) < 0.06
    assert np.max(np.abs(r[:6, 1] - BEAM[:6, 2])) < 0.01
    assert np.max(np.abs(r[:, 0] - BEAM[:, 1])) < 0.02
