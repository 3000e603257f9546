"""Sea states (hydro/waves.py): spectra and spreading normalisation, discretisation (energy, no repetition),
simulated records (std, Welch spectrum), seeds, direction conventions against the strip theory, ramps, cross-fades,
input checks. Theory: docs/theory/waves.md."""

import math

import numpy as np
import pytest
from scipy import integrate, signal, special

from hydro.timedomain import waves as W

HS, TP = 4.0, 10.0
DT, T3H = 0.5, 3 * 3600.0


def _integral(f, wp):
    opts = dict(epsabs=0.0, epsrel=1e-12, limit=400)
    return sum(integrate.quad(f, a, b, **opts)[0] for a, b in ((0.0, wp), (wp, 3 * wp), (3 * wp, 40 * wp),
                                                                (40 * wp, np.inf)))


def _acf(z):
    """Normalised (unbiased) autocorrelation of a record, lags 0 .. n-1."""
    z = z - z.mean()
    n = z.size
    f = np.fft.rfft(z, 2 * n)
    r = np.fft.irfft(f * np.conj(f))[:n] / np.arange(n, 0, -1)
    return r / r[0]


@pytest.fixture(scope="module")
def record():
    """3-hour record at the origin of the default long-crested JONSWAP sea (hs 4 m, tp 10 s, 200 components)."""
    sea = W.IrregularSea(hs=HS, tp=TP, gamma=3.3, seed=2024)
    t = np.arange(0.0, T3H, DT)
    return sea, t, sea.elevation(0.0, 0.0, t)


# ---------------------------------------------------------------------------------------------------- spectra


@pytest.mark.parametrize("gamma", [1.0, 3.3, 7.0])
def test_jonswap_integral_is_hs2_over_16(gamma):
    wp = 2 * math.pi / TP
    m0 = _integral(lambda w: W.jonswap(np.array([w]), HS, TP, gamma)[0], wp)
    assert m0 == pytest.approx(HS**2 / 16, rel=1e-6)  # brief: 1e-3; the quadrature normalisation is exact
    # the DNV closed-form factor is only approximate (a check that the exact normalisation is doing something)
    m0_dnv = _integral(lambda w: W.jonswap(np.array([w]), HS, TP, gamma, normalisation="dnv")[0], wp)
    assert m0_dnv == pytest.approx(HS**2 / 16, rel=0.02)
    if gamma == 7.0:
        assert abs(m0_dnv / (HS**2 / 16) - 1) > 0.01


@pytest.mark.parametrize("gamma", [1.0, 3.3, 7.0])
def test_jonswap_peak_at_2pi_over_tp(gamma):
    wp = 2 * math.pi / TP
    w = np.linspace(0.5 * wp, 2 * wp, 150001)
    S = W.jonswap(w, HS, TP, gamma)
    assert w[np.argmax(S)] == pytest.approx(wp, abs=2 * (w[1] - w[0]))
    d = 1e-4 * wp
    assert W.jonswap(wp - d, HS, TP, gamma) < W.jonswap(wp, HS, TP, gamma) > W.jonswap(wp + d, HS, TP, gamma)


def test_pm_equals_jonswap_gamma_1_and_the_ittc_form():
    w = np.linspace(0.0, 4.0, 2001)
    np.testing.assert_allclose(W.pierson_moskowitz(w, HS, TP), W.jonswap(w, HS, TP, gamma=1.0), rtol=1e-14, atol=0)
    # ITTC two-parameter: 173 hs^2 / T1^4 w^-5 exp(-691 / (T1^4 w^4)), T1 = 0.7718 tp (rounded constants: 0.3 %)
    t1 = TP / (special.gamma(0.75) * 1.25**0.25)
    assert t1 / TP == pytest.approx(0.7718, abs=1e-4)
    w = np.linspace(0.3, 3.0, 500)
    ittc = 173 * HS**2 / t1**4 * w**-5 * np.exp(-691 / (t1**4 * w**4))
    S = W.pierson_moskowitz(w, HS, TP)
    np.testing.assert_allclose(S, ittc, rtol=0, atol=3e-3 * S.max())
    assert np.trapezoid(ittc, w) == pytest.approx(np.trapezoid(S, w), rel=3e-3)
    assert W.pierson_moskowitz(0.0, HS, TP) == 0.0


def test_jonswap_shape_is_the_dnv_formula():
    """Independent transcription of DNV-RP-C205 (3.5.5): A_g S_PM g^exp(-0.5((w - wp)/(sigma wp))^2), sigma 0.07
    below and 0.09 above the peak; the exact normalisation differs only by a constant factor."""
    wp = 2 * math.pi / TP
    w = np.linspace(0.2, 3.0, 801)
    for g in (2.0, 3.3, 7.0):
        sigma = np.where(w <= wp, 0.07, 0.09)
        s_pm = 5 / 16 * HS**2 * wp**4 * w**-5 * np.exp(-1.25 * (w / wp) ** -4)
        dnv = (1 - 0.287 * np.log(g)) * s_pm * g ** np.exp(-0.5 * ((w - wp) / (sigma * wp)) ** 2)
        np.testing.assert_allclose(W.jonswap(w, HS, TP, g, normalisation="dnv"), dnv, rtol=1e-12)
        ratio = W.jonswap(w, HS, TP, g) / dnv
        np.testing.assert_allclose(ratio, ratio[0], rtol=1e-12)


@pytest.mark.parametrize("s", [0.0, 1.0, 2.5, 10.0, 75.0])
def test_spreading_normalised_and_cdf(s):
    total = integrate.quad(lambda th: W.spreading_cos2s(th, s), -np.pi, np.pi, epsabs=0, epsrel=1e-12,
                           points=[0.0], limit=200)[0]
    assert total == pytest.approx(1.0, rel=1e-9)
    # mean of cos(theta) under cos-2s: s/(s+1)
    m1 = integrate.quad(lambda th: np.cos(th) * W.spreading_cos2s(th, s), -np.pi, np.pi, points=[0.0],
                        limit=200)[0]
    assert m1 == pytest.approx(s / (s + 1), abs=1e-9)
    th = np.linspace(-np.pi, np.pi, 41)
    num = [integrate.quad(lambda a: W.spreading_cos2s(a, s), -np.pi, x, limit=200)[0] for x in th[::8]]
    np.testing.assert_allclose(W.spreading_cdf(th[::8], s), num, atol=1e-9)
    q = W.spreading_cdf(th, s)
    ok = (th <= 0) | (1 - q > 1e-9)  # q near 1 is not representable in double precision
    np.testing.assert_allclose(W.spreading_ppf(q[ok], s), th[ok], atol=1e-7)
    assert W.spreading_ppf(0.5, s) == 0.0 and W.spreading_ppf(0.0, s) == -np.pi
    # periodic: theta and theta + 2 pi give the same density
    np.testing.assert_allclose(W.spreading_cos2s(th + 2 * np.pi, s), W.spreading_cos2s(th, s), rtol=1e-12)


# ---------------------------------------------------------------------------------------------- discretisation


@pytest.mark.parametrize("kw", [dict(), dict(spectrum="pm"), dict(gamma=7.0), dict(discretisation="equal_width"),
                                dict(spreading_s=10.0, n_directions=15)])
def test_component_energy_is_hs2_over_16(kw):
    sea = W.IrregularSea(hs=HS, tp=TP, seed=3, **kw)
    c = sea.components
    assert len(c) == sea.n_frequencies * sea.n_directions
    # exact energy of the retained range; what is missing is the tail outside omega_range = (0.5, 5) omega_p
    assert c.energy == pytest.approx(sea.energy_in_range, rel=1e-10)
    assert abs(sea.energy_error) < 3e-3
    assert c.energy == pytest.approx(HS**2 / 16, rel=3e-3)
    lo, hi = sea.omega_range
    assert lo == pytest.approx(0.5 * sea.omega_peak) and hi == pytest.approx(5 * sea.omega_peak)
    tail = _integral(lambda w: float(sea.spectral_density(np.array([w]))[0]), sea.omega_peak) - sea.energy_in_range
    assert tail / (HS**2 / 16) == pytest.approx(-sea.energy_error, abs=1e-8)
    # one component per bin, its frequency inside the bin; all frequencies distinct
    e = sea.bin_edges
    assert np.all((c.omega >= e[:-1]) & (c.omega <= e[1:]))
    assert np.unique(c.omega).size == len(c)


def test_equal_energy_bins_and_stratified_frequencies():
    sea = W.IrregularSea(hs=HS, tp=TP, seed=5, n_frequencies=100)
    np.testing.assert_allclose(sea.bin_energy, sea.energy_in_range / 100, rtol=1e-12)
    # the bin edges really split the spectrum's energy equally (independent quadrature)
    S = lambda w: float(sea.spectral_density(np.array([w]))[0])  # noqa: E731
    e = sea.bin_edges
    for i in (0, 30, 50, 99):
        assert integrate.quad(S, e[i], e[i + 1])[0] == pytest.approx(sea.energy_in_range / 100, rel=2e-3)


def test_short_crested_directions_follow_cos2s():
    s, mu0 = 10.0, 40.0
    sea = W.IrregularSea(hs=HS, tp=TP, seed=8, spreading_s=s, n_directions=15, direction_deg=mu0)
    c = sea.components
    p = 0.5 * c.amplitude**2
    dev = W._wrap(c.direction - math.radians(mu0))
    assert np.sum(p * np.cos(dev)) / p.sum() == pytest.approx(s / (s + 1), abs=2e-3)
    assert abs(np.sum(p * np.sin(dev)) / p.sum()) < 5e-3
    # every group of n_directions consecutive frequency bins covers all direction strata once
    q = W.spreading_cdf(dev, s).reshape(sea.n_frequencies, 15)
    np.testing.assert_array_equal(np.sort(np.floor(q * 15), axis=1), np.tile(np.arange(15.0), (sea.n_frequencies, 1)))
    # long-crested: a single direction
    lc = W.IrregularSea(hs=HS, tp=TP, seed=8, direction_deg=mu0)
    np.testing.assert_allclose(lc.components.direction, math.radians(mu0))


def test_record_std_is_hs_over_4(record):
    sea, t, z = record
    assert z.std() == pytest.approx(HS / 4, rel=0.03)
    assert abs(z.mean()) < 0.02 * HS / 4


def test_welch_spectrum_matches_target_in_energetic_band(record):
    sea, t, z = record
    f, P = signal.welch(z, fs=1 / DT, nperseg=1024)
    om, Pw = 2 * np.pi * f, P / (2 * np.pi)  # one-sided per rad/s
    wp = sea.omega_peak
    edges = wp * np.arange(0.8, 1.61, 0.1)  # bands of 0.1 omega_p over the energetic band (S > ~25 % of peak)

    def band_ratios(S):
        return np.array([Pw[(om >= a) & (om < b)].sum() / S[(om >= a) & (om < b)].sum()
                         for a, b in zip(edges[:-1], edges[1:])])

    r = band_ratios(sea.spectral_density(om))
    assert np.all(np.abs(r - 1) < 0.15), r
    # the test can fail: the same record against a spectrum with a 10 % longer peak period
    wrong = band_ratios(W.jonswap(om, HS, 1.1 * TP, 3.3))
    assert np.any(np.abs(wrong - 1) > 0.15)


def test_no_repetition_over_three_hours(record):
    sea, t, z = record
    r = _acf(z)
    lag = np.arange(r.size) * DT
    late = (lag > 300.0) & (lag <= T3H / 2)
    assert np.abs(r[late]).max() < 0.35
    # the realisation's own (infinite-record) autocorrelation: noise floor rms 1/sqrt(2N) = 0.05
    c = sea.components
    assert c.autocorrelation_noise_rms() == pytest.approx(1 / math.sqrt(2 * len(c)), rel=1e-9)
    taus = np.arange(300.0, 6 * T3H, 1.0)
    assert np.abs(c.autocorrelation(taus)).max() < 0.35
    # control: the same energies on an equidistant grid repeat after 2 pi / d_omega (the test would catch it)
    lo, hi = sea.omega_range
    d = (hi - lo) / len(c)
    w = (round(lo / d) + np.arange(len(c))) * d  # omega_k = n_k d omega: every phase returns after 2 pi / d omega
    eq = W.WaveComponents(np.sqrt(2 * sea.spectral_density(w) * d), w, np.zeros(len(c)), c.phase)
    T_rep = 2 * math.pi / d
    assert T_rep == pytest.approx(sea.equidistant_repetition_time)
    assert T_rep < T3H / 2
    r_eq = _acf(eq.elevation(0.0, 0.0, t))
    assert r_eq[int(round(T_rep / DT))] > 0.95
    assert np.abs(r_eq[late]).max() > 0.95


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_no_repetition_equal_width_bins(seed):
    """Equal-width bins: the jitter is what removes the grid's recurrence (without it the autocorrelation of this
    sea returns to 0.96 at 2 x 444 s); few bins hold the energy, so the noise floor is higher (rms 0.13)."""
    sea = W.IrregularSea(hs=HS, tp=TP, seed=seed, discretisation="equal_width")
    c = sea.components
    floor = c.autocorrelation_noise_rms()
    assert 0.1 < floor < 0.15
    taus = np.arange(300.0, 2 * T3H, 0.5)
    assert np.abs(c.autocorrelation(taus)).max() < 5 * floor


# ---------------------------------------------------------------------------------------------------- seeds


def test_same_seed_bit_identical_different_seed_different():
    kw = dict(hs=HS, tp=TP, spreading_s=4.0, n_directions=7, n_frequencies=60)
    a, b, c = W.IrregularSea(seed=11, **kw), W.IrregularSea(seed=11, **kw), W.IrregularSea(seed=12, **kw)
    for name in ("amplitude", "omega", "direction", "phase"):
        assert np.array_equal(getattr(a.components, name), getattr(b.components, name))
    assert not np.array_equal(a.components.phase, c.components.phase)
    assert not np.array_equal(a.components.omega, c.components.omega)
    t = np.arange(0.0, 100.0, 0.5)
    assert np.array_equal(a.elevation(3.0, -2.0, t), b.elevation(3.0, -2.0, t))
    # seed=None draws fresh entropy, recorded in .seed so that the run can be reproduced
    d = W.IrregularSea(seed=None, **kw)
    e = W.IrregularSea(seed=d.seed, **kw)
    assert np.array_equal(d.components.phase, e.components.phase)
    assert not np.array_equal(d.components.phase, W.IrregularSea(seed=None, **kw).components.phase)


# ---------------------------------------------------------------------------------------------------- directions


@pytest.mark.parametrize("frame", ["ccw", "ned"])
@pytest.mark.parametrize("psi0", [0.0, 37.0, -120.0])
@pytest.mark.parametrize("chi", [0.0, 45.0, 90.0, 135.0, 180.0, -60.0])
def test_ship_frame_elevation_is_the_strip_theory_wave(psi0, chi, frame):
    """zeta = Re[a e^{i eps} e^{i(omega t + k(X0 cos mu + Y0 sin mu))} e^{i(k x cos chi - k y sin chi)}],
    chi = mu - psi0 (frame "ccw") or psi0 - mu (frame "ned", compass angles), and the y factor is e^{i nu0 y} with the
    strip theory's nu0 = transverse_wave_number(k, chi)."""
    from hydro.strip.strip_theory import transverse_wave_number

    a, T, eps = 1.3, 7.0, 0.4
    mu_deg = psi0 + chi if frame == "ccw" else psi0 - chi
    wave = W.RegularWave(a, T, direction_deg=mu_deg, phase=eps)
    k, om, mu = wave.wavenumber, wave.omega, math.radians(mu_deg)
    X0, Y0 = 120.0, -40.0
    x, y = np.meshgrid(np.linspace(-80, 80, 5), np.linspace(-15, 15, 4))
    x, y = x.ravel(), y.ravel()
    t = np.linspace(0.0, 20.0, 9)
    z = wave.elevation_at_ship(t, X0, Y0, heading_deg=psi0, x=x, y=y, frame=frame)
    c = math.radians(chi)
    nu0 = transverse_wave_number(k, c)
    ref = np.real(a * np.exp(1j * eps) * np.exp(1j * (om * t[:, None] + k * (X0 * math.cos(mu) + Y0 * math.sin(mu))))
                  * np.exp(1j * (k * x * math.cos(c) + nu0 * y))[None, :])
    np.testing.assert_allclose(z, ref, atol=1e-9)
    rel = math.radians(W.relative_direction(wave.components, psi0, frame=frame)[0])
    assert -math.pi < rel <= math.pi
    assert float(W._wrap(rel - c)) == pytest.approx(0.0, abs=1e-9)  # (+-180 deg differ only by round-off)


def test_head_sea_encounter_frequency_above_wave_frequency():
    psi0, U = 30.0, 8.0
    wave = W.RegularWave(1.0, 8.0, direction_deg=psi0)  # chi = 0, head waves
    t = np.arange(0.0, 600.0, 0.05)
    X, Y = W.straight_course(t, U, psi0)
    z = wave.elevation_at_ship(t, X, Y)
    w_e = W.encounter_frequency(wave.omega, wave.wavenumber, U, 0.0)
    assert w_e == pytest.approx(wave.omega + wave.wavenumber * U) and w_e > wave.omega
    np.testing.assert_allclose(z, np.cos(w_e * t), atol=1e-9)
    # counted: up-crossings over 600 s
    n_up = np.count_nonzero((z[:-1] < 0) & (z[1:] >= 0))
    assert 2 * math.pi * n_up / 600.0 == pytest.approx(w_e, rel=0.01)
    # the same ship in following seas (chi = 180) meets them less often
    fol = W.RegularWave(1.0, 8.0, direction_deg=psi0 + 180.0)
    assert W.encounter_frequency(fol.omega, fol.wavenumber, U, math.pi) < fol.omega


def test_following_sea_negative_encounter_frequency():
    wave = W.RegularWave(1.0, 5.0, direction_deg=180.0, phase=0.7)  # heading 0: following seas; c = 7.8 m/s
    U = 12.0
    w_e = W.encounter_frequency(wave.omega, wave.wavenumber, U, math.pi)
    assert w_e < 0.0
    t = np.arange(0.0, 60.0, 0.1)
    X, Y = W.straight_course(t, U, 0.0)
    np.testing.assert_allclose(wave.elevation_at_ship(t, X, Y), np.cos(abs(w_e) * t - 0.7), atol=1e-9)


def test_beam_wave_from_port_reaches_port_side_first():
    psi0, d = -20.0, 10.0
    wave = W.RegularWave(1.0, 6.0, direction_deg=psi0 + 90.0)  # chi = 90: from port
    assert W.relative_direction(wave.components, psi0)[0] == pytest.approx(90.0)
    t = np.arange(0.0, 30.0, 0.01)
    zp = wave.elevation_at_ship(t, 0.0, 0.0, heading_deg=psi0, x=0.0, y=-d)  # port
    zs = wave.elevation_at_ship(t, 0.0, 0.0, heading_deg=psi0, x=0.0, y=+d)  # starboard
    lag = 2 * d * wave.wavenumber / wave.omega  # = 2d / c
    # the starboard side repeats the port side's elevation 2d/c later
    zs_later = wave.elevation_at_ship(t + lag, 0.0, 0.0, heading_deg=psi0, x=0.0, y=+d)
    np.testing.assert_allclose(zs_later, zp, atol=1e-9)
    # the first crest after t = 2 s arrives at port first
    def first_crest(z):
        i = np.where((z[1:-1] > z[:-2]) & (z[1:-1] >= z[2:]) & (t[1:-1] > 2.0))[0][0] + 1
        return t[i]
    assert first_crest(zp) < first_crest(zs)
    assert first_crest(zs) - first_crest(zp) == pytest.approx(lag, abs=0.02)
    # phase progression along y: zeta = cos(omega t - k y) here, so a quarter period after a crest at y = 0 the
    # elevation rises towards starboard (the crest has moved to +y)
    tq = 0.25 * wave.period
    zq = wave.elevation_at_ship(tq, 0.0, 0.0, heading_deg=psi0, x=0.0, y=np.array([-1.0, 1.0]))[0]
    assert zq[0] < 0.0 < zq[1]


def test_relative_direction_of_sea_components():
    sea = W.IrregularSea(hs=2.0, tp=8.0, seed=1, direction_deg=200.0, n_frequencies=10)
    np.testing.assert_allclose(sea.relative_direction(170.0), 30.0)
    np.testing.assert_allclose(sea.relative_direction(10.0), -170.0)
    np.testing.assert_allclose(sea.components.relative_direction(170.0), math.radians(30.0))
    hist = sea.components.relative_direction(np.array([170.0, 200.0]), degrees=True)
    assert hist.shape == (2, 10)
    np.testing.assert_allclose(hist[1], 0.0, atol=1e-12)
    np.testing.assert_allclose(sea.relative_direction(170.0, frame="ned"), -30.0)  # compass: chi = psi0 - mu


def test_body_earth_transform_roundtrip_and_starboard_axis():
    X, Y = W.body_to_earth(0.0, 1.0, 5.0, 6.0, 90.0)  # heading +Y: starboard is -X (counter-clockwise angles)
    assert (X, Y) == pytest.approx((6.0, 6.0))  # y_hat = (sin psi, -cos psi) = (1, 0) at psi = 90
    # north-east-down with compass angles: heading east, starboard is south (-X)
    assert W.body_to_earth(0.0, 1.0, 5.0, 6.0, 90.0, frame="ned") == pytest.approx((4.0, 6.0))
    x, y = np.array([3.0, -7.0]), np.array([2.0, 5.0])
    for frame in ("ccw", "ned"):
        Xe, Ye = W.body_to_earth(x, y, 1.0, 2.0, 33.0, frame=frame)
        np.testing.assert_allclose(W.earth_to_body(Xe, Ye, 1.0, 2.0, 33.0, frame=frame), (x, y), atol=1e-12)
    with pytest.raises(ValueError, match="frame"):
        W.body_to_earth(0.0, 0.0, 0.0, 0.0, 0.0, frame="enu")


def test_elevation_vectorised_and_blocked(monkeypatch):
    sea = W.IrregularSea(hs=HS, tp=TP, seed=4, n_frequencies=50)
    c = sea.components
    t = np.linspace(0.0, 50.0, 101)
    X = np.linspace(-30, 30, 101)
    direct = np.array([np.sum(c.amplitude * np.cos(c.omega * ti + c.wavenumber * (xi * np.cos(c.direction))
                                                    + c.phase)) for ti, xi in zip(t, X)])
    np.testing.assert_allclose(W.elevation(c, X, 0.0, t), direct, atol=1e-10)
    monkeypatch.setattr(W, "_CHUNK", 64)  # many blocks
    np.testing.assert_allclose(W.elevation(c, X, 0.0, t), direct, atol=1e-10)
    assert W.elevation(c, 1.0, 2.0, 3.0).shape == ()
    assert W.elevation(c, np.zeros((3, 4)), 0.0, 1.0).shape == (3, 4)
    z = sea.elevation_at_ship(t, X, 0.0, heading_deg=10.0, x=np.array([0.0, 5.0, -5.0]), y=np.array([0.0, 1.0, 2.0]))
    assert z.shape == (101, 3)
    np.testing.assert_allclose(z[:, 0], direct, atol=1e-10)


# ---------------------------------------------------------------------------------------------------- ramps


def test_ramp_is_smooth_and_monotonic():
    T0, Tr = 5.0, 20.0
    t = np.linspace(0.0, 40.0, 40001)
    r = W.ramp(t, Tr, T0)
    assert r[0] == 0.0 and r[-1] == 1.0
    assert W.ramp(T0 + Tr / 2, Tr, T0) == pytest.approx(0.5)
    assert np.all(np.diff(r) >= 0.0)
    h = 1e-3
    for te in (T0, T0 + Tr):  # r' and r'' vanish at both ends (C^2)
        assert W.ramp_derivative(te, Tr, T0) == pytest.approx(0.0, abs=1e-15)
        d2 = (W.ramp(te + h, Tr, T0) - 2 * W.ramp(te, Tr, T0) + W.ramp(te - h, Tr, T0)) / h**2
        assert abs(d2) < 1e-3
    tm = np.linspace(T0 + 0.1, T0 + Tr - 0.1, 50)
    fd = (W.ramp(tm + 1e-6, Tr, T0) - W.ramp(tm - 1e-6, Tr, T0)) / 2e-6
    np.testing.assert_allclose(W.ramp_derivative(tm, Tr, T0), fd, rtol=1e-6, atol=1e-8)
    np.testing.assert_array_equal(W.ramp([-1.0, 0.0, 1.0], 0.0), [0.0, 1.0, 1.0])  # t_ramp = 0: a step


def test_ramped_sea_state():
    sea = W.IrregularSea(hs=HS, tp=TP, seed=6, n_frequencies=40, t_ramp=30.0, t_start=10.0)
    raw = W.elevation(sea.components, 0.0, 0.0, np.array([5.0, 25.0, 50.0]))
    z = sea.elevation(0.0, 0.0, np.array([5.0, 25.0, 50.0]))
    assert z[0] == 0.0
    assert z[1] == pytest.approx(raw[1] * float(W.ramp(25.0, 30.0, 10.0)))
    assert z[2] == pytest.approx(raw[2])


def test_cross_fade_between_sea_states():
    a = W.IrregularSea(hs=3.0, tp=9.0, seed=1, n_frequencies=40, direction_deg=0.0)
    b = W.IrregularSea(hs=5.0, tp=12.0, seed=2, n_frequencies=40, direction_deg=60.0)
    t = np.linspace(0.0, 400.0, 801)
    za, zb = a.elevation(10.0, 5.0, t), b.elevation(10.0, 5.0, t)
    for mode in ("power", "linear"):
        cf = W.CrossFade(a, b, t_start=100.0, duration=200.0, mode=mode)
        z = cf.elevation(10.0, 5.0, t)
        wa, wb = cf.weights(t)
        np.testing.assert_allclose(z, wa * za + wb * zb, atol=1e-10)
        np.testing.assert_allclose(z[t <= 100.0], za[t <= 100.0], atol=1e-12)
        np.testing.assert_allclose(z[t >= 300.0], zb[t >= 300.0], atol=1e-12)
        if mode == "power":
            np.testing.assert_allclose(wa**2 + wb**2, 1.0, atol=1e-14)  # variance of independent seas kept
        else:
            np.testing.assert_allclose(wa + wb, 1.0, atol=1e-14)
        # per-component gains reproduce the elevation (what a force superposition needs)
        c, g = cf.components, cf.component_gain(t)
        assert g.shape == (t.size, len(c))
        phase = np.multiply.outer(t, c.omega) + c.wavenumber * (10.0 * np.cos(c.direction)
                                                               + 5.0 * np.sin(c.direction)) + c.phase
        np.testing.assert_allclose(np.sum(g * c.amplitude * np.cos(phase), axis=1), z, atol=1e-10)
    # chains: a -> b -> regular wave
    reg = W.RegularWave(1.0, 8.0, 90.0)
    chain = W.CrossFade(W.CrossFade(a, b, 100.0, 200.0), reg, 350.0, 20.0)
    zc = chain.elevation(10.0, 5.0, t)
    np.testing.assert_allclose(zc[t <= 300.0], W.CrossFade(a, b, 100.0, 200.0).elevation(10.0, 5.0, t[t <= 300.0]),
                               atol=1e-12)
    np.testing.assert_allclose(zc[t >= 370.0], reg.elevation(10.0, 5.0, t[t >= 370.0]), atol=1e-12)
    zs = chain.elevation_at_ship(t, 10.0, 5.0)
    np.testing.assert_allclose(zs, zc, atol=1e-10)


# ---------------------------------------------------------------------------------------------------- input checks


@pytest.mark.parametrize("call, word", [
    (lambda: W.jonswap(1.0, 0.0, 10.0), "hs"),
    (lambda: W.jonswap(1.0, -1.0, 10.0), "hs"),
    (lambda: W.jonswap(1.0, float("nan"), 10.0), "hs"),
    (lambda: W.jonswap(1.0, 2.0, 0.0), "tp"),
    (lambda: W.jonswap(1.0, 2.0, float("inf")), "tp"),
    (lambda: W.jonswap(1.0, 2.0, 10.0, gamma=0.5), "gamma"),
    (lambda: W.jonswap(1.0, 2.0, 10.0, gamma=float("nan")), "gamma"),
    (lambda: W.jonswap([1.0, -0.1], 2.0, 10.0), "omega"),
    (lambda: W.pierson_moskowitz(float("nan"), 2.0, 10.0), "omega"),
    (lambda: W.pierson_moskowitz(1.0, 2.0, -3.0), "tp"),
    (lambda: W.spreading_cos2s(0.0, -1.0), "spreading exponent s"),
    (lambda: W.spreading_cos2s(float("nan"), 2.0), "theta"),
    (lambda: W.IrregularSea(hs=0.0, tp=10.0), "hs"),
    (lambda: W.IrregularSea(hs=2.0, tp=-1.0), "tp"),
    (lambda: W.IrregularSea(hs=2.0, tp=10.0, gamma=0.9), "gamma"),
    (lambda: W.IrregularSea("pm", hs=2.0, tp=10.0, gamma=3.3), "gamma"),
    (lambda: W.IrregularSea("bretschneider", hs=2.0, tp=10.0), "spectrum"),
    (lambda: W.IrregularSea(hs=2.0, tp=10.0, spreading_s=-2.0), "spreading exponent s"),
    (lambda: W.IrregularSea(hs=2.0, tp=10.0, n_frequencies=0), "n_frequencies"),
    (lambda: W.IrregularSea(hs=2.0, tp=10.0, n_directions=5), "n_directions"),
    (lambda: W.IrregularSea(hs=2.0, tp=10.0, spreading_s=4.0, n_directions=1), "n_directions"),
    (lambda: W.IrregularSea(hs=2.0, tp=10.0, omega_range=(1.0, 0.5)), "omega_range"),
    (lambda: W.IrregularSea(hs=2.0, tp=10.0, omega_range=(0.0, 2.0)), "omega_range"),
    (lambda: W.IrregularSea(hs=2.0, tp=10.0, direction_deg=float("nan")), "direction_deg"),
    (lambda: W.IrregularSea(hs=2.0, tp=10.0, seed=-1), "seed"),
    (lambda: W.IrregularSea(hs=2.0, tp=10.0, discretisation="linear"), "discretisation"),
    (lambda: W.RegularWave(-1.0, 8.0), "amplitude"),
    (lambda: W.RegularWave(1.0, 0.0), "period"),
    (lambda: W.ramp(1.0, -2.0), "t_ramp"),
    (lambda: W.CrossFade(W.RegularWave(1, 8), W.RegularWave(1, 9), 0.0, 0.0), "duration"),
    (lambda: W.elevation(W.RegularWave(1, 8).components, 0.0, 0.0, float("nan")), "t"),
])
def test_invalid_inputs_name_the_input(call, word):
    with pytest.raises(ValueError, match=word):
        call()


def test_type_errors():
    with pytest.raises(TypeError, match="n_frequencies"):
        W.IrregularSea(hs=2.0, tp=10.0, n_frequencies=20.5)
    with pytest.raises(TypeError, match="hs"):
        W.jonswap(1.0, "2", 10.0)
