"""Verification: the drift's encounter-frequency shift, exact or first order, against the direct finite-tau solution
(docs/theory/drift_strip.md section 7).

Semicircle R = 1 (rho = g = 1) in beam waves (nu0 = -K0), drift tau0 = V0 omega_e0 / g. The truth is the direct
solution of tests/oracles/drift_direct.py at the true encounter frequency omega_e = omega_e0 + nu0 V0
(K_e = omega_e^2, tau_e = V0 omega_e). Compared:
    first order (the paper):  c1(K0) + tau0 [c_tau0(K0) + nu0 c_tau1(K0)]
    exact shift:              c1(K_e) + tau_e c_tau0(K_e)
with c1, c_tau0, c_tau1 from hydro's section solver (hydro.section.solver, drift=True).

    PYTHONPATH=$PWD python bench/verify_drift_encounter_2d.py [n_panels]
"""

import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from hydro.section.geometry import semicircle  # noqa: E402
from hydro.section.solver import SectionSolver  # noqa: E402
from tests.oracles import drift_direct  # noqa: E402


def main(n_panels=80):
    s = SectionSolver(semicircle(1.0), n_panels, rho=1.0, g=1.0)

    def parts(K):
        r = s.solve(np.sqrt(K), drift=True)
        return (r.added_mass - 1j * r.damping / r.omega)[:2, :2], r.drift.radiation_tau0[:2, :2], \
            r.drift.radiation_tau1[:2, :2]

    names = {(0, 0): "c22", (1, 1): "c33", (0, 1): "c23", (1, 0): "c32"}
    print(f"{n_panels} panels; error in % of |c_ij(direct)|, first order / exact shift")
    print("K0R   tau0   K_eR    " + "   ".join(f"{n:>17s}" for n in names.values()))
    for K0 in (0.75, 1.0):
        for tau0 in (0.03, 0.06, 0.09):
            nu0 = -K0
            w0 = np.sqrt(K0)
            V0 = tau0 / w0
            we = w0 + nu0 * V0
            Ke, tau_e = we**2, V0 * we
            truth = drift_direct.direct_drift_coefficients(Ke, tau_e, n_panels=n_panels)
            c1, ct0, ct1 = parts(K0)
            first = c1 + tau0 * (ct0 + nu0 * ct1)
            c1e, ct0e, _ = parts(Ke)
            exact = c1e + tau_e * ct0e
            cells = []
            for ij in names:
                ref = abs(truth[ij])
                cells.append(f"{100 * abs(first[ij] - truth[ij]) / ref:7.2f} / {100 * abs(exact[ij] - truth[ij]) / ref:6.2f}")
            print(f"{K0:4.2f}  {tau0:4.2f}  {Ke:6.4f}  " + "   ".join(cells))


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 80)
