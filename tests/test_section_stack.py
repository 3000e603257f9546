"""SectionSolver.solve_frequencies (hydro/section/stacked.py: frequencies stacked, mirror-symmetry parity split
carried through) against the one-frequency SectionSolver.solve, which is the reference: the same equations, so the
two must agree to rounding, array by array, on random sections, frequencies and wave sets."""

import numpy as np
import pytest

from hydro.section import green
from hydro.section.geometry import SectionContour, lewis_form
from hydro.section.solver import SectionSolver
from hydro.strip import kernels
from hydro.strip.strip_theory import drift_coarse_panels, richardson

#: agreement asked of every array: max |stacked - one-frequency| / max |one-frequency| (rounding level; the two
#: paths order the same sums differently, and the least squares and the small-K wave terms amplify that)
REL = 1e-12
#: the relative least-squares residual is itself a small difference of nearly equal norms: only its leading
#: digits are meaningful
REL_RESIDUAL = 1e-6

RESULT_FIELDS = ("added_mass", "damping", "radiation_potential", "radiation_far_field", "waves", "froude_krylov",
                 "diffraction", "diffraction_haskind", "diffraction_potential")
DRIFT_FIELDS = ("radiation_tau0", "radiation_tau1", "radiation_potential_tau0", "excitation_tau",
                "scattering_integral_tau", "potential_tau0", "potential_tau1")


def _rel(a, b):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    if b.size == 0:
        return 0.0
    scale = np.max(np.abs(b))
    return float(np.max(np.abs(a - b)) / scale) if scale > 0 else float(np.max(np.abs(a)))


def _random_symmetric(rng):
    """A random Lewis form (beam/draft 1.2-3.5, area coefficient 0.6-0.95), or a random bulb-like half contour."""
    if rng.random() < 0.5:
        for _ in range(50):
            try:
                return lewis_form(2.0 * rng.uniform(0.6, 1.75), 1.0, rng.uniform(0.6, 0.95))
            except ValueError:
                continue
    y = np.array([0.0, 0.6, 1.0, 1.1, 0.9, 0.7]) * rng.uniform(0.8, 1.2, 6)
    y[0] = 0.0
    z = np.array([2.5, 2.4, 1.9, 1.2, 0.6, 0.0]) * rng.uniform(0.9, 1.1)
    return SectionContour(y, z, symmetric=True, name="random bulb")


def _random_asymmetric(rng):
    th = np.linspace(0, np.pi, 201)
    a3, tilt = rng.uniform(0.1, 0.4), rng.uniform(-0.3, 0.3)
    y = np.cos(th) + a3 * np.sin(th) ** 3
    z = rng.uniform(0.5, 1.2) * np.sin(th) * (1 + tilt * np.cos(th))
    y[0], y[-1] = 1.0, -1.0
    return SectionContour(y, z, symmetric=False, name="random asymmetric")


def _random_waves(rng, omegas, g=9.81):
    """One wave set per frequency: None, an empty set, or 1-12 random (nu, nu0) pairs (|nu0| <= nu)."""
    out = []
    for w in omegas:
        kind = rng.integers(4)
        if kind == 0:
            out.append(None)
        elif kind == 1:
            out.append(np.zeros((0, 2)))
        else:
            nu = (w**2 / g) * rng.uniform(0.3, 3.0, rng.integers(1, 13))
            out.append(np.c_[nu, nu * rng.uniform(-1, 1, nu.size)])
    return out


def _compare(stacked, single):
    worst = {}
    for a, b in zip(stacked, single, strict=True):
        assert a.omega == b.omega and a.K == b.K
        for f in RESULT_FIELDS:
            worst[f] = max(worst.get(f, 0.0), _rel(getattr(a, f), getattr(b, f)))
        worst["residual"] = max(worst.get("residual", 0.0), abs(a.residual - b.residual) / max(b.residual, 1e-300))
        assert (a.drift is None) == (b.drift is None)
        if b.drift is not None:
            for f in DRIFT_FIELDS:
                worst["drift." + f] = max(worst.get("drift." + f, 0.0), _rel(getattr(a.drift, f), getattr(b.drift, f)))
    bad = {k: v for k, v in worst.items() if v > (REL_RESIDUAL if k == "residual" else REL)}
    assert not bad, f"stacked and one-frequency results differ: {bad}"
    return worst


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("symmetric", [True, False])
def test_stacked_equals_one_frequency_solves(seed, symmetric):
    """Random sections and panel counts, random frequencies from very long waves (K b ~ 3e-4, where the wave terms
    are divided by a small K) to short ones (K b ~ 4), random wave sets of different sizes, with the drift problem;
    the blocks are made small so that several blocks and uneven wave counts within a block occur."""
    rng = np.random.default_rng(100 * seed + symmetric)
    contour = _random_symmetric(rng) if symmetric else _random_asymmetric(rng)
    n_panels = int(rng.integers(12, 24)) * 2
    s = SectionSolver(contour, n_panels=n_panels, roll_centre_z=rng.uniform(-0.5, 0.5))
    assert s.symmetric == symmetric
    b = s.panels.half_breadth
    omegas = np.sqrt(np.sort(10 ** rng.uniform(-3.5, 0.6, 9)) * 9.81 / b)
    waves = _random_waves(rng, omegas)
    s.STACK_ELEMENTS = 3 * s.panels.n * (s.panels.n + 1)  # a few frequencies per block
    single = [s.solve(w, waves=wv, drift=True) for w, wv in zip(omegas, waves)]
    stacked = s.solve_frequencies(omegas, waves=waves, drift=True)
    _compare(stacked, single)


def test_stacked_without_the_scattering_tau_potentials():
    """wave_potentials=False: the same results, the O(tau) potentials of the radiation modes only."""
    rng = np.random.default_rng(11)
    s = SectionSolver(lewis_form(2.4, 1.0, 0.85), n_panels=30)
    omegas = np.array([0.3, 0.9, 1.6, 2.8])
    waves = _random_waves(rng, omegas)
    single = [s.solve(w, waves=wv, drift=True) for w, wv in zip(omegas, waves)]
    stacked = s.solve_frequencies(omegas, waves=waves, drift=True, wave_potentials=False)
    for r in stacked:
        assert r.drift.potential_tau0.shape == r.drift.potential_tau1.shape == (s.panels.n, 3)
    for r, one in zip(stacked, single):
        object.__setattr__(one, "drift", type(one.drift)(**{**one.drift.__dict__,
                                                           "potential_tau0": one.drift.potential_tau0[:, :3],
                                                           "potential_tau1": one.drift.potential_tau1[:, :3]}))
    _compare(stacked, single)


def test_the_same_waves_at_several_frequencies(monkeypatch):
    """A table solves each wave at the four grid frequencies of its stencil: the stacked solver integrates each
    distinct (nu, nu0) once (stacked.incident_integrals) and still equals the one-frequency solves, in several
    blocks."""
    from hydro.section import stacked

    rng = np.random.default_rng(5)
    for symmetric in (True, False):
        contour = lewis_form(2.4, 1.0, 0.85) if symmetric else _random_asymmetric(rng)
        s = SectionSolver(contour, n_panels=24)
        omegas = np.array([0.5, 0.7, 0.9, 1.2, 1.5])
        pool = np.c_[rng.uniform(0.02, 0.3, 6), rng.uniform(-0.2, 0.2, 6)]
        waves = [pool[rng.choice(6, size=int(rng.integers(2, 6)), replace=False)] for _ in omegas]
        waves[2] = None
        integrated = []
        real_incident = stacked._incident
        monkeypatch.setattr(stacked, "_incident", lambda *a: integrated.append(a[2].shape[0]) or real_incident(*a))
        s.STACK_ELEMENTS = 2 * s.panels.n * (s.panels.n + 1)
        stacked_results = s.solve_frequencies(omegas, waves=waves, drift=True)
        distinct = np.unique(np.concatenate([w for w in waves if w is not None]), axis=0).shape[0]
        assert integrated == [distinct]
        monkeypatch.setattr(stacked, "_incident", real_incident)
        _compare(stacked_results, [s.solve(w, waves=wv, drift=True) for w, wv in zip(omegas, waves)])


def test_stacked_without_waves_or_drift_and_beam_waves():
    s = SectionSolver(lewis_form(2.4, 1.0, 0.85), n_panels=30)
    omegas = np.array([0.4, 1.1, 2.5])
    _compare(s.solve_frequencies(omegas), [s.solve(w) for w in omegas])
    _compare(s.solve_frequencies(omegas, waves=["beam"] * 3, drift=True),
             [s.solve(w, waves="beam", drift=True) for w in omegas])
    assert s.solve_frequencies([]) == []


def test_the_comparison_can_fail():
    """A stacked result with one potential perturbed by 1e-10 of its size is caught."""
    s = SectionSolver(lewis_form(2.4, 1.0, 0.85), n_panels=30)
    single = [s.solve(1.0, waves="beam", drift=True)]
    stacked = s.solve_frequencies([1.0], waves=["beam"], drift=True)
    stacked[0].drift.potential_tau1[3, 1] *= 1 + 1e-10
    with pytest.raises(AssertionError, match="potential_tau1"):
        _compare(stacked, single)


def test_stacked_node_values_equal_one_frequency_node_values():
    """green.node_values_from_offsets on an (n_freq, rows, nodes) stack equals node_values frequency by frequency."""
    rng = np.random.default_rng(7)
    s = SectionSolver(lewis_form(2.0, 1.0, 0.9), n_panels=24)
    py, pz = s._field_y, s._field_z
    K = 10 ** rng.uniform(-4, 1, 5)
    stack = green.node_values_from_offsets(green.node_offsets(py, pz, s.panels), K[:, None, None])
    for f, k in enumerate(K):
        one = green.node_values(py, pz, s.panels, k)
        for name in ("Z", "S", "logZ", "emZ"):
            assert _rel(getattr(stack, name)[f], getattr(one, name)) < 1e-14, name
        G1, D1 = green.wave_influence_from_nodes(one, s.panels)
        Gs, Ds = green.wave_influence_from_nodes(stack, s.panels)
        assert _rel(Gs[f], G1) < 1e-13 and _rel(Ds[f], D1) < 1e-13


@pytest.mark.parametrize("K", [0.01, 0.7, 3.0])
def test_reflection_parity_of_the_kernels(K):
    """The identities the stacked solve uses (hydro/section/stacked.py): for the mirror image P' = (-y, z) of a
    field point, the panel integrals of the even kernels (G, dG/dn, G*_1, dG*_1/dn) over panel j equal those from P
    over the mirror panel n-1-j, and those of the odd kernels (G*_0, dG*_0/dn) equal minus them. Here the mirrored
    rows are evaluated directly at P'."""
    s = SectionSolver(lewis_form(2.2, 1.0, 0.8), n_panels=28)
    p = s.panels
    py, pz = s._field_y[: s._n_half_rows], s._field_z[: s._n_half_rows]
    here = green.node_values(py, pz, p, K)
    there = green.node_values(-py, pz, p, K)
    even_here = green.wave_influence_from_nodes(here, p)
    even_there = green.wave_influence_from_nodes(there, p)
    for a, b in zip(even_there, even_here):
        assert _rel(a, b[:, ::-1]) < 1e-12
    Gs0, Ds0, Gs1, Ds1 = green.drift_influence_from_nodes(here, p)
    Gs0m, Ds0m, Gs1m, Ds1m = green.drift_influence_from_nodes(there, p)
    assert _rel(Gs0m, -Gs0[:, ::-1]) < 1e-12 and _rel(Ds0m, -Ds0[:, ::-1]) < 1e-12
    assert _rel(Gs1m, Gs1[:, ::-1]) < 1e-12 and _rel(Ds1m, Ds1[:, ::-1]) < 1e-12
    # and they are not trivially so: the odd kernels are not even
    assert _rel(Gs0m, Gs0[:, ::-1]) > 0.1


def test_table_section_worker_equals_the_one_frequency_loop():
    """kernels.solve_section_with_scattering (the table's 2D worker, now stacked) against the per-frequency loop of
    SectionSolver.solve it replaces, including the Richardson extrapolation of the O(tau) parts."""
    contour = lewis_form(2.6, 1.0, 0.9)
    omegas = np.geomspace(0.2, 2.0, 7)
    rng = np.random.default_rng(3)
    waves = {k: np.c_[nu, nu * rng.uniform(-1, 1, nu.size)]
             for k in (1, 2, 4, 5) for nu in [(omegas[k] ** 2 / 9.81) * rng.uniform(0.5, 2.0, int(rng.integers(1, 6)))]}
    n = 24
    (a, b, phi, a_inf, panels, dr), scat = kernels.solve_section_with_scattering(
        (contour, n, omegas, 1025.0, 9.81, 0.0, True, True, waves))
    s = SectionSolver(contour, n_panels=n)
    sc = SectionSolver(contour, n_panels=drift_coarse_panels(n))
    for k, w in enumerate(omegas):
        r = s.solve(w, waves=waves.get(k), drift=True)
        rc = sc.solve(w, waves=waves.get(k), drift=True)
        assert _rel(a[k], r.added_mass) < REL and _rel(b[k], r.damping) < REL
        assert _rel(phi[k], r.radiation_potential) < REL
        ref = richardson(np.stack([r.drift.radiation_tau0, r.drift.radiation_potential_tau0, r.drift.radiation_tau1]),
                         np.stack([rc.drift.radiation_tau0, rc.drift.radiation_potential_tau0,
                                   rc.drift.radiation_tau1]), s.panels.n, sc.panels.n)
        assert _rel(dr[k], ref) < REL
        if k in waves:
            got_waves, parts = scat[k]
            np.testing.assert_array_equal(got_waves, waves[k])
            ref_parts = kernels.scattering_parts(r, w)
            ref_c = kernels.scattering_parts(rc, w)
            for q in range(3):
                assert _rel(parts[q], ref_parts[q]) < REL
            for q in (3, 4):
                assert _rel(parts[q], richardson(ref_parts[q], ref_c[q], s.panels.n, sc.panels.n)) < REL
        else:
            assert k not in scat
    assert _rel(a_inf, s.infinite_frequency_added_mass()) < REL


def test_bad_input_is_refused():
    s = SectionSolver(lewis_form(2.0, 1.0, 0.9), n_panels=20)
    for bad in (0.0, -1.0, np.nan, np.inf):
        with pytest.raises(ValueError, match="omega"):
            s.solve_frequencies([1.0, bad])
    with pytest.raises(ValueError, match="waves"):
        s.solve_frequencies([1.0, 2.0], waves=[None])
    with pytest.raises(ValueError, match="waves"):
        s.solve_frequencies([1.0, 2.0], waves="beam")
    with pytest.raises(ValueError, match="waves"):
        s.solve_frequencies([1.0], waves=[[(np.nan, 0.0)]])
    with pytest.raises(ValueError, match="omegas"):
        s.solve_frequencies([[1.0, 2.0]])


def test_section_database_results_stay_with_their_stations():
    """The section database's pass in worker processes (the stacked solve in each): each station's results come
    back to that station (its panels, its added mass against a solve of that station's contour alone), and two
    processes give the same arrays as one."""
    from hydro.ship import load_ship
    from hydro.strip.strip_theory import SectionDatabase, StripSections

    ship = load_ship("s175")
    sections = StripSections(ship.hull.x_from(0.0), tuple(st.contour for st in ship.hull.stations))
    omegas = np.geomspace(0.3, 3.2, 5)  # up to the table grid's top: panel counts from 30 to ~70
    pooled = SectionDatabase(sections, omegas, rho=ship.rho, g=ship.g, workers=2)
    serial = SectionDatabase(sections, omegas, rho=ship.rho, g=ship.g, workers=1)
    wet = np.flatnonzero(sections.wet)
    assert len(set(pooled.panel_counts)) > 3  # stations of different sizes, so a mix-up would show
    for j, k in enumerate(wet):
        assert pooled.panels[k].n == pooled.panel_counts[j]
        np.testing.assert_array_equal(pooled.panels[k].y, serial.panels[k].y)
    for name in ("added_mass", "damping", "added_mass_inf"):
        assert np.array_equal(getattr(pooled, name), getattr(serial, name)), name
    for k in (wet[0], wet[len(wet) // 2], wet[-1]):
        n = pooled.panel_counts[list(wet).index(k)]
        alone = SectionSolver(sections.contours[k], n_panels=n, rho=ship.rho, g=ship.g).solve_frequencies(omegas)
        a = np.array([r.added_mass for r in alone])
        assert _rel(pooled.added_mass[k], 0.5 * (a + a.transpose(0, 2, 1))) < REL
