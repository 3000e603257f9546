"""Array kernels of the strip theory's 2D scattering step: which grid frequencies each wave needs, one 2D pass that
solves radiation and scattering together, and the interpolation of the per-section results back to the waves.

The drift-extended exciting force (hydro.strip.drift_strip) interpolates the 2D scattering quantities of every wet
section in frequency with a cubic Lagrange stencil on the section database's grid: wave m (wave number nu_m,
transverse wave number nu0_m, encounter frequency omega_e0,m) needs the 2D scattering problem at the four grid
frequencies idx[m] around omega_e0,m, solved for its own (nu_m, nu0_m). The scattering problem at a grid frequency
uses the same influence matrices and the same least-squares factorisation as the radiation problem there, so when the
waves are known before the section database is built (a table: every speed, frequency and heading is given up front)
both are solved in one pass (``scattering_waves`` of SectionDatabase) and the second factorisation of every section
at every grid frequency is saved. The stored results are looked up by the exact (nu, nu0) of each wave; any wave not
found is solved as before, so the stored pass can only save time, never change which problem is solved.
"""

from __future__ import annotations

import numpy as np

from hydro.section.solver import SectionSolver

__all__ = ["stencil_needs", "accumulate_stencil", "table_scattering_waves", "solve_section_with_scattering",
           "stored_scattering"]

N_SCATTERING_PARTS = 5  # Froude-Krylov, diffraction force, diffraction integral, their O(tau) changes (force, integral)


def stencil_needs(idx: np.ndarray, weights: np.ndarray):
    """Invert a stencil: idx, weights (n, order) (wave m uses grid points idx[m] with weights[m]) ->
    {grid k: (waves m using k (increasing), their weights at k)}."""
    n, order = idx.shape
    k_flat = idx.ravel()
    m_flat = np.repeat(np.arange(n), order)
    w_flat = weights.ravel()
    o = np.argsort(k_flat, kind="stable")  # stable: waves in increasing m within each k
    k_sorted = k_flat[o]
    bounds = np.flatnonzero(np.diff(k_sorted)) + 1
    out = {}
    for seg in np.split(np.arange(k_sorted.size), bounds):
        if seg.size:
            out[int(k_sorted[seg[0]])] = (m_flat[o[seg]], w_flat[o[seg]])
    return out


def accumulate_stencil(needs: dict, section_results: dict, n: int) -> list[np.ndarray]:
    """sum_k weight_{m,k} value_k[m] for each scattering part: section_results {k: tuple of (n_waves_k, 3) arrays in
    the order of needs[k][0]} -> list of (n, 3) complex arrays, one per part."""
    ks = sorted(needs)
    rows = np.concatenate([needs[k][0] for k in ks])
    wts = np.concatenate([needs[k][1] for k in ks])[:, None]
    out = []
    for q in range(N_SCATTERING_PARTS):
        vals = np.concatenate([np.asarray(section_results[k][q]) for k in ks], axis=0)
        acc = np.zeros((n, 3), complex)
        np.add.at(acc, rows, wts * vals)
        out.append(acc)
    return out


def table_scattering_waves(grid: np.ndarray, speeds, omega: np.ndarray, chi: np.ndarray, g: float, stencil):
    """{grid k: (n_k, 2) array of (nu, nu0)}: every 2D scattering problem the drift-extended exciting force will ask
    for on the grid `grid` for waves (omega, chi) (flat arrays) at each ship speed in `speeds`; `stencil` is
    hydro.strip.drift_strip.lagrange_stencil. The waves are computed exactly as DriftStripModel.excitation computes
    them (following seas mapped to the positive encounter frequency); those outside the grid are left out (the
    excitation reports them)."""
    from hydro.strip.strip_theory import following_sea_map, transverse_wave_number

    per_k: dict[int, list] = {}
    for U in speeds:
        om, ch, _neg = following_sea_map(omega, chi, float(U), g)
        nu = om**2 / g
        w_e0 = om + nu * float(U) * np.cos(ch)
        nu0 = transverse_wave_number(nu, ch)
        inside = (w_e0 >= grid[0]) & (w_e0 <= grid[-1])
        if not np.any(inside):
            continue
        idx, _w = stencil(grid, w_e0[inside])
        pairs = np.c_[nu[inside], nu0[inside]]
        for k, (ms, _wk) in stencil_needs(idx, _w).items():
            per_k.setdefault(k, []).append(pairs[ms])
    out = {}
    for k, chunks in per_k.items():
        out[k] = np.unique(np.concatenate(chunks), axis=0)
    return out


def scattering_parts(result, omega: float) -> tuple:
    """The five scattering quantities of a SectionResult solved with waves and drift=True, each (n_waves, 3)."""
    return (result.froude_krylov, result.diffraction, result.diffraction / (1j * omega), result.drift.excitation_tau,
            result.drift.scattering_integral_tau)


def solve_section_with_scattering(args):
    """Worker of the one-pass database: radiation (+ the O(tau) problem) and the scattering problems of the given
    waves at every grid frequency of one section. Returns the radiation part as the database's own worker does
    and {k: (waves (n_k, 2), scattering parts)}. With the drift extrapolation (the database's default) the O(tau)
    parts of both, radiation and scattering, are Richardson-extrapolated from n and n/1.5 panels, as the
    database's own worker and the separate scattering step do (strip_theory.richardson)."""
    from hydro.strip.strip_theory import drift_coarse_panels, richardson

    contour, n_panels, omegas, rho, g, roll_centre_z, drift, extrapolate, waves_per_k = args
    s = SectionSolver(contour, n_panels=n_panels, rho=rho, g=g, roll_centre_z=roll_centre_z)
    sc = SectionSolver(contour, n_panels=drift_coarse_panels(n_panels), rho=rho, g=g,
                       roll_centre_z=roll_centre_z) if drift and extrapolate else None
    nw = len(omegas)
    wave_sets = [waves_per_k.get(k) for k in range(nw)]
    wave_sets = [w if w is not None and len(w) else None for w in wave_sets]
    # all grid frequencies of the section at once (SectionSolver.solve_frequencies: the same equations as solve;
    # the O(tau) scattering potentials themselves are not needed, only their integrals)
    fine = s.solve_frequencies(omegas, waves=wave_sets, drift=drift, wave_potentials=False)
    a = np.array([r.added_mass for r in fine])
    b = np.array([r.damping for r in fine])
    phi = np.array([r.radiation_potential for r in fine])
    dr = None
    scat = {}
    if drift:
        dr = np.array([[r.drift.radiation_tau0, r.drift.radiation_potential_tau0, r.drift.radiation_tau1]
                       for r in fine])
        parts = [scattering_parts(r, w) if wv is not None else None for r, w, wv in zip(fine, omegas, wave_sets)]
        if sc is not None:
            coarse = sc.solve_frequencies(omegas, waves=wave_sets, drift=True, wave_potentials=False)
            dr_c = np.array([[rc.drift.radiation_tau0, rc.drift.radiation_potential_tau0, rc.drift.radiation_tau1]
                             for rc in coarse])
            dr = richardson(dr, dr_c, s.panels.n, sc.panels.n)
            for k, rc in enumerate(coarse):
                if parts[k] is not None:
                    cp = scattering_parts(rc, omegas[k])
                    parts[k] = parts[k][:3] + (richardson(parts[k][3], cp[3], s.panels.n, sc.panels.n),
                                               richardson(parts[k][4], cp[4], s.panels.n, sc.panels.n))
        for k, p in enumerate(parts):
            if p is not None:
                scat[k] = (np.asarray(wave_sets[k]), p)
    a_inf = s.infinite_frequency_added_mass()
    return (a, b, phi, a_inf, s.panels, dr), scat


def stored_scattering(db, needs: dict, nu: np.ndarray, nu0: np.ndarray):
    """Per wet section (in db._wet order) {k: parts for the waves needs[k][0], in that order} from the database's
    one-pass scattering results, or None if any needed (section, k, wave) was not stored."""
    store = getattr(db, "scattering_store", None)
    if not store:
        return None
    out = []
    for sec in db._wet:
        per_k = store.get(int(sec))
        if per_k is None:
            return None
        res = {}
        for k, (ms, _w) in needs.items():
            entry = per_k.get(k)
            if entry is None:
                return None
            waves, parts, lookup = entry
            try:
                rows = [lookup[(nu[m], nu0[m])] for m in ms]
            except KeyError:
                return None
            res[k] = tuple(p[rows] for p in parts)
        out.append(res)
    return out


def make_lookup(waves: np.ndarray) -> dict:
    """{(nu, nu0): row} of a stored wave set (exact float keys)."""
    return {(float(a), float(b)): i for i, (a, b) in enumerate(waves)}
